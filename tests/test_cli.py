"""The command line: exit codes, messages, files left intact on error."""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

import fzc
from fzc.cli import main

from conftest import RULES

GOOD = """\
system s: tsk 0
  input a in [0, 10]
    lo = gauss(0, 4)
    hi = gauss(10, 4)
  output y in [0, 1]
  rule 1: if a is lo then y = 0
  rule 2: if a is hi then y = 1
  expect a = 0 -> y ~ 0.00192673 +- 1e-8
  expect a = 5 -> y ~ 0.5
"""


def run(*args, input=None):
    r = CliRunner().invoke(main, list(args), input=input, catch_exceptions=False)
    assert "Traceback" not in r.output
    return r


@pytest.fixture
def good(tmp_path):
    p = tmp_path / "good.fz"
    p.write_text(GOOD)
    return p


def test_compile_prints_the_papers_parameter_counts():
    r = run("compile", str(RULES / "flc2.fz"))
    assert r.exit_code == 0, r.output
    assert "120 tunable parameters" in r.output
    r = run("compile", str(RULES / "flc1_avoid.fz"))
    assert r.exit_code == 0, r.output
    assert "100 tunable parameters" in r.output
    assert "15 rules" in r.output


def test_check_many_files_reports_each_and_exits_1(tmp_path, good):
    bad = tmp_path / "bad.fz"
    bad.write_text(GOOD.replace("a is hi", "b is hi"))
    r = run("check", str(good), str(bad))
    assert r.exit_code == 1
    assert f"{bad}:7:14: error:" in r.output
    assert f"{good}: ok" in r.output


def test_check_rule_folder_is_clean():
    r = run("check", str(RULES))
    assert r.exit_code == 0, r.output


@pytest.mark.parametrize("data", [b"\x00\x01\x02\xff\xfe", b"\xff\xfesystem", b"system s: tsk 0\n\x00",
                                  b"", b"\n\n", "system é: tsk 0\n".encode()])
def test_binary_garbage_is_an_error_not_a_crash(tmp_path, data):
    p = tmp_path / "junk.fz"
    p.write_bytes(data)
    r = run("check", str(p))
    assert r.exit_code in (0, 1)
    if r.exit_code:
        assert f"{p}:" in r.output and "error:" in r.output


def test_missing_file_is_a_clear_error(tmp_path):
    r = run("check", str(tmp_path / "nope.fz"))
    assert r.exit_code == 1 and "cannot read" in r.output


def test_fmt_check_and_rewrite(tmp_path, good):
    messy = tmp_path / "messy.fz"
    messy.write_text(GOOD.replace("  input a in [0, 10]", "  input   a in [0,10]   # the input"))
    r = run("fmt", "--check", str(good))
    assert r.exit_code == 0, r.output
    before = messy.read_text()
    r = run("fmt", "--check", str(messy))
    assert r.exit_code == 1 and messy.read_text() == before
    r = run("fmt", str(messy))
    assert r.exit_code == 0
    assert "  input a in [0, 10]  # the input" in messy.read_text()
    assert run("fmt", "--check", str(messy)).exit_code == 0


def test_fmt_check_of_stdin_checks(good):
    """`fzc fmt --check -` writes nothing and exits 1 when stdin is not formatted
    (it printed the formatted text and exited 0: a CI check that always passed)."""
    messy = GOOD.replace("  input a in [0, 10]", "  input   a in [0,10]")
    r = run("fmt", "--check", "-", input=messy)
    assert r.exit_code == 1 and r.stdout == "" and "would reformat <stdin>" in r.stderr
    r = run("fmt", "--check", "-", input=good.read_text())
    assert r.exit_code == 0 and r.output == ""
    r = run("fmt", "-", input=messy)
    assert r.exit_code == 0 and "  input a in [0, 10]" in r.stdout
    r = run("fmt", "-", "-", input=messy)
    assert r.exit_code == 1 and "given more than once" in r.output


def test_fmt_leaves_a_broken_file_alone(tmp_path):
    p = tmp_path / "broken.fz"
    p.write_text("system s: tsk 0\n  input a in [0, \n")
    r = run("fmt", str(p))
    assert r.exit_code == 1 and "error:" in r.output
    assert p.read_text() == "system s: tsk 0\n  input a in [0, \n"


def test_rule_files_are_formatted():
    assert run("fmt", "--check", str(RULES)).exit_code == 0


def test_diff_exit_codes(tmp_path, good):
    same = tmp_path / "same.fz"
    same.write_text("# reformatted\n" + GOOD.replace("gauss(0, 4)", "gauss(0.0,  4e0)"))
    other = tmp_path / "other.fz"
    other.write_text(GOOD.replace("then y = 1", "then y = 0.75"))
    assert run("diff", str(good), str(same)).exit_code == 0
    r = run("diff", str(good), str(other))
    assert r.exit_code == 1
    assert "rule.2.y" in r.output and "1 -> 0.75" in r.output
    assert run("diff", str(good), str(tmp_path / "missing.fz")).exit_code == 2


def test_diff_git_with_a_count_git_never_passes_is_an_error(tmp_path, good):
    # git passes 1 (unmerged), 7 or 9 (renamed) arguments; two files typed by a
    # person after --git must not print a made-up "Unmerged path" and exit 0
    r = run("diff", "--git", str(good), str(good))
    assert r.exit_code == 2
    assert "takes the 1, 7 or 9 arguments" in r.output and "got 2" in r.output
    assert "Traceback" not in r.output
    ok = run("diff", "--git", "x.fz", str(good), "0" * 7, "100644", str(good), "0" * 7, "100644")
    assert ok.exit_code == 0 and "(no semantic change)" in ok.output
    assert run("diff", "--git", "x.fz").exit_code == 0  # unmerged: git's own call


def test_eval_reads_csv_by_header_and_matches_the_kernel(good):
    r = run("eval", str(good), input="a,extra\n0,1\n5,2\n10,3\n")
    assert r.exit_code == 0, r.output
    lines = r.output.strip().splitlines()
    assert lines[0] == "y"
    got = np.array([float(x) for x in lines[1:]])
    k = fzc.load(good).compile()
    assert np.allclose(got, k.batch(np.array([[0.0], [5.0], [10.0]]))[:, 0], rtol=1e-12)


def test_eval_errors_name_the_csv_line(good):
    r = run("eval", str(good), input="b\n1\n")
    assert r.exit_code == 1 and "<stdin>:1: error:" in r.output
    r = run("eval", str(good), input="a\n1\nx\n")
    assert r.exit_code == 1 and "<stdin>:3: error:" in r.output



def test_eval_lines_count_lines_not_records(good):
    """A quoted field may span lines: an error names the line its record starts on,
    as the csv reader counts them, not the record's index."""
    r = run("eval", str(good), input='a,note\n1,"two\nlines"\nx,c\n')
    assert r.exit_code == 1 and "<stdin>:4: error: 'x' in column a is not a number" in r.output
    r = run("eval", str(good), input='a,note\n1,"two\nlines"\n1\n')
    assert r.exit_code == 1 and "<stdin>:4: error: row has 1 field, header has 2" in r.output
    r = run("eval", str(good), input='a,note\n"x\n",1\n')  # a record of lines 2-3
    assert r.exit_code == 1 and "<stdin>:2: error:" in r.output


def test_eval_reads_the_rule_file_from_stdin(good, tmp_path):
    data = tmp_path / "in.csv"
    data.write_text("a\n0\n10\n")
    r = run("eval", "-", "-i", str(data), input=GOOD)
    assert r.exit_code == 0, r.output
    assert r.output == run("eval", str(good), input="a\n0\n10\n").output
    r = run("eval", "-", input=GOOD)  # the CSV would be stdin too
    assert r.exit_code == 1
    assert "the rule file and the CSV cannot both be standard input" in r.output


def test_eval_names_the_systems_a_file_has(tmp_path, good):
    two = tmp_path / "two.fz"
    two.write_text(GOOD + GOOD.replace("system s:", "system t:"))
    r = run("eval", str(two), "-s", "c", input="a\n1\n")
    assert r.exit_code == 1
    assert r.output.splitlines()[0] == (f"{two}: error: this file has no system 'c' (its "
                                        "systems are s, t)")
    r = run("eval", str(tmp_path), input="a\n1\n")  # a folder as FILE: said with its path
    assert r.exit_code == 1 and f"{tmp_path}: error: is a directory, not a file" in r.output
    r = run("eval", str(good), "-i", str(tmp_path))
    assert r.exit_code == 1 and f"{tmp_path}: error: is a directory, not a file" in r.output


def test_an_empty_path_option_is_an_error_not_absent(good, tmp_path, monkeypatch):
    """`-o ''` names no file: it is refused (exit 1) rather than taken for "not given"
    (compile then printed its summary and wrote nothing); as `fzc sim --json ''`."""
    monkeypatch.chdir(tmp_path)
    r = run("compile", str(good), "-o", "")
    assert r.exit_code == 1 and "error: -o '': an empty path names no file" in r.output
    r = run("eval", str(good), "-i", "", input="a\n1\n")
    assert r.exit_code == 1 and "error: --input '': an empty path names no file" in r.output
    from fzc.interop.cli import export_cmd, import_cmd

    for cmd, args in ((export_cmd, ["--to", "fll"]), (import_cmd, [])):
        r = CliRunner().invoke(cmd, [str(good), *args, "-o", ""])
        assert r.exit_code == 1 and "error: -o '': an empty path names no file" in r.output
    assert sorted(os.listdir(tmp_path)) == ["good.fz"]


@pytest.mark.parametrize("args, option", [
    (["tune", "FLC2", "--phase", "coordinate", "--out", ""], "--out"),
    (["tune", "FLC2", "--phase", "coordinate", "--checkpoint", ""], "--checkpoint"),
    (["tune", "FLC2", "--phase", "coordinate", "--front", ""], "--front"),
    (["tune", "FLC2", "--phase", "coordinate", "--world", ""], "--world"),
    (["tune", "FLC2", "--phase", "coordinate", "--rules", ""], "--rules"),
    (["sim", "WORLD", "--json", ""], "--json"),
    (["sim", "WORLD", "--plot", ""], "--plot"),
    (["sim", "WORLD", "--rules", ""], "--rules"),
    (["plot", "FLC2", "-o", ""], "-o")])
def test_an_empty_path_is_refused_by_tune_sim_and_plot_too(args, option, tmp_path, monkeypatch):
    """`fzc plot F -o ''` wrote F.png; tune's and sim's '' options were 'not given'."""
    flc2 = tmp_path / "flc2.fz"
    shutil.copy(RULES / "flc2.fz", flc2)
    world = RULES.parent / "worlds" / "test_a.toml"
    monkeypatch.chdir(tmp_path)
    args = [str(flc2) if a == "FLC2" else str(world) if a == "WORLD" else a for a in args]
    r = run(*args)
    assert r.exit_code == 1
    assert f"error: {option} '': an empty path names no file or folder" in r.output
    assert sorted(os.listdir(tmp_path)) == ["flc2.fz"]


def test_compile_dash_output_is_standard_output(good, tmp_path, monkeypatch):
    """`-o -` prints the kernel module (a text, as --json - prints JSON); it never makes a
    file named '-'. With --emit-source both would go to standard output: refused."""
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "k.py"
    assert run("compile", str(good), "-o", str(out)).exit_code == 0
    r = run("compile", str(good), "-o", "-")
    assert r.exit_code == 0, r.output
    assert r.stdout == out.read_text() and not (tmp_path / "-").exists()
    r = run("compile", str(good), "-o", "-", "--emit-source")
    assert r.exit_code == 1 and "both write to standard output" in r.output

def test_eval_prints_class_labels():
    cols = ["theta_tgt"] + [f"L{i}" for i in range(1, 8)] + ["d_tgt"]
    csv = ",".join(cols) + "\n" + ",".join(["0"] + ["10"] * 7 + ["300"]) + "\n" \
        + ",".join(["0"] + ["80"] * 7 + ["300"]) + "\n"
    r = run("eval", str(RULES / "flc1_select.fz"), input=csv)
    assert r.exit_code == 0, r.output
    assert r.output.splitlines() == ["behaviour", "avoid", "seek"]


def test_test_runs_expect_lines(tmp_path, good):
    r = run("test", str(good))
    assert r.exit_code == 0, r.output
    assert "2 passed, 0 failed" in r.output
    bad = tmp_path / "bad.fz"
    bad.write_text(GOOD.replace("y ~ 0.5", "y ~ 0.7 +- 0.01"))
    r = run("test", str(bad))
    assert r.exit_code == 1
    assert f"{bad}:9:" in r.output and "expect failed" in r.output


def test_rule_files_pass_their_expectations():
    r = run("test", str(RULES))
    assert r.exit_code == 0, r.output


def test_console_script_runs():
    exe = shutil.which("fzc")
    cmd = [exe] if exe else [sys.executable, "-m", "fzc"]
    out = subprocess.run(cmd + ["--version"], capture_output=True, text=True)
    assert out.returncode == 0 and fzc.__version__ in out.stdout


@pytest.mark.parametrize("args", [["check", str(RULES / "flc2.fz")],
                                  ["sim", str(RULES.parent / "worlds" / "phase3.toml"),
                                   "--robots", "1", "--rules", str(RULES)]])
def test_a_reader_that_goes_away_stops_fzc_quietly(args):
    """`fzc ... | head`: the pipe closes before fzc writes; exit 141 (as SIGPIPE) with
    nothing on stderr, not an internal error."""
    p = subprocess.Popen([sys.executable, "-m", "fzc"] + args, cwd=RULES.parent,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # the reader is gone before the first line
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 141
    assert err == "", err


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("args", [["compile", str(RULES / "flc2.fz")], ["fmt", "-"]])
def test_a_full_stdout_is_an_error_not_a_bug(args):
    """`fzc ... > /dev/full`: the disk took no more; one line and exit 1, not an
    internal error (exit 3), and nothing from the interpreter's last flush."""
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "fzc"] + args, cwd=RULES.parent,
                           input=(RULES / "flc2.fz").read_text(), stdout=full,
                           stderr=subprocess.PIPE, text=True, timeout=120)
    assert r.returncode == 1, r.stderr
    assert r.stderr == "fzc: error: cannot write: No space left on device\n", r.stderr


def test_files_written_atomically_get_an_ordinary_mode(tmp_path):
    from fzc.cliutil import write_atomic

    mask = os.umask(0o022)
    try:
        new = tmp_path / "new.fz"
        write_atomic(new, "x\n")  # a new file: as open() would make it, not mkstemp's 0600
        assert new.stat().st_mode & 0o777 == 0o644
        old = tmp_path / "old.fz"
        old.write_text("y\n")
        old.chmod(0o640)
        write_atomic(old, "z\n")  # an existing file keeps its mode
        assert old.stat().st_mode & 0o777 == 0o640 and old.read_text() == "z\n"
    finally:
        os.umask(mask)


def test_an_error_about_no_file_names_no_file():
    r = run("tune", str(RULES / "flc2.fz"), "--phase", "coordinate", "--seek-ahead", "5")
    assert r.exit_code != 0
    assert (r.output.strip().splitlines()[-1]
            == "error: --seek-ahead needs a seek_clear to cap: --seek-clear M")


def test_the_entry_point_turns_an_early_ctrl_c_into_a_line(monkeypatch, capsys):
    """Ctrl-C while the modules load (before any command's own handler) prints
    `fzc: interrupted` and exits 130, as during a command: no traceback."""
    import fzc.cli
    from fzc.entry import main as entry

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(fzc.cli.main, "main", interrupted)
    with pytest.raises(SystemExit) as e:
        entry(["check", "x.fz"])
    assert e.value.code == 130
    err = capsys.readouterr().err
    assert err == "fzc: interrupted\n"


def test_the_fzc_command_runs_through_the_entry_point():
    r = subprocess.run([sys.executable, "-m", "fzc", "check", str(RULES / "flc2.fz")],
                       capture_output=True, text=True)
    assert r.returncode == 0 and "ok (1 system)" in r.stdout, r.stdout + r.stderr


def test_an_atomic_write_sweeps_the_temporary_files_a_kill_left(tmp_path):
    """A SIGKILL mid-write leaves `.NAME.xxxx.tmp`; the next write of NAME removes
    those older than cliutil.STALE_S and leaves fresh ones (a write in progress) alone."""
    from fzc.cliutil import STALE_S, write_atomic

    target = tmp_path / "run.checkpoint.json"
    old = tmp_path / ".run.checkpoint.json.abc123.tmp"
    fresh = tmp_path / ".run.checkpoint.json.def456.tmp"
    other = tmp_path / ".other.json.abc123.tmp"
    for p in (old, fresh, other):
        p.write_text("half")
    past = os.path.getmtime(old) - STALE_S - 5
    os.utime(old, (past, past))
    os.utime(other, (past, past))
    write_atomic(target, "{}")
    assert target.read_text() == "{}" and not old.exists()
    assert fresh.exists() and other.exists()


def test_an_atomic_write_sweeps_at_once_what_a_killed_writer_of_this_host_left(tmp_path):
    """A resume right after a SIGKILL: the dead writer's temporary file goes at once,
    whatever its age; a live writer's stays (its write is in progress)."""
    from fzc.cliutil import _writer_tag, write_atomic

    host = _writer_tag().split("-")[0]
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()  # its pid names no process now
    dead = tmp_path / f".run.checkpoint.json.{host}-{child.pid}.k2j8x1.tmp"
    live = tmp_path / f".run.checkpoint.json.{host}-{os.getppid()}.q9z0aa.tmp"
    elsewhere = tmp_path / f".run.checkpoint.json.zzzzzz-{child.pid}.q9z0ab.tmp"
    for p in (dead, live, elsewhere):
        p.write_text("half")
    write_atomic(tmp_path / "run.checkpoint.json", "{}")
    assert not dead.exists() and live.exists() and elsewhere.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [live.name, elsewhere.name, "run.checkpoint.json"])


def test_an_atomic_write_takes_its_text_in_pieces(tmp_path):
    """A long episode's JSON comes as pieces; a failure midway leaves the old file."""
    from fzc.cliutil import write_atomic

    target = tmp_path / "o.json"
    write_atomic(target, (f"{k}\r\n" for k in range(3)))
    assert target.read_bytes() == b"0\r\n1\r\n2\r\n"

    def broken():
        yield "half"
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match=str(target)):
        write_atomic(target, broken())
    assert target.read_bytes() == b"0\r\n1\r\n2\r\n"
    assert [p.name for p in tmp_path.iterdir()] == ["o.json"]  # no temporary file left


def test_ctrl_c_while_click_loads_a_command_is_an_interrupt_not_aborted(monkeypatch, capsys):
    """click turns Ctrl-C into Abort ('Aborted!', exit 1); the entry point says
    `fzc: interrupted` and exits 130, as for an interrupt anywhere else."""
    import fzc.cli
    from fzc.entry import main as entry

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(type(fzc.cli.main), "get_command", interrupted)
    with pytest.raises(SystemExit) as e:
        entry(["sim", "w.toml"])
    assert e.value.code == 130 and "fzc: interrupted" in capsys.readouterr().err


@pytest.mark.parametrize("argv, code, out", [
    (["--version"], 0, "fzc, version"),
    (["check", "--nope"], 2, "No such option"),
    (["nosuchcommand"], 2, "No such command"),
])
def test_the_entry_point_keeps_clicks_exit_codes(argv, code, out, capsys):
    from fzc.entry import main as entry

    with pytest.raises(SystemExit) as e:
        entry(argv)
    got = capsys.readouterr()
    assert e.value.code == code and out in got.out + got.err


def test_check_compile_test_and_diff_read_standard_input_for_a_dash():
    text = (RULES / "flc2.fz").read_text()
    r = run("check", "-", input=text)
    assert r.exit_code == 0 and r.output == "<stdin>: ok (1 system)\n", r.output
    r = run("compile", "-", input=text)
    assert r.exit_code == 0 and r.output.startswith("<stdin>: system flc2 (tsk 0)"), r.output
    r = run("check", "-", input="system s: tsk 0\n  input x in [1, 0]\n")
    assert r.exit_code == 1 and "<stdin>:2:11: error: inverted range" in r.output, r.output
    r = run("diff", "-", str(RULES / "flc2.fz"), input=text)
    assert r.exit_code == 0 and "(no semantic change)" in r.output, r.output
    r = run("diff", str(RULES / "flc2.fz"), "-", input=text.replace("0.55", "0.6"))
    assert r.exit_code == 1 and "parameter" in r.output, r.output
    for args in (["check", "-", "-"], ["diff", "-", "-"]):
        r = run(*args, input=text)
        assert r.exit_code != 0 and "given" in r.output, r.output
