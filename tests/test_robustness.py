"""Inputs found by fuzzing: each gets a one-line located error (or a click usage
error), a non-zero exit and never a traceback or an internal error; files are
written atomically, through symbolic links."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from fzc.cli import main

from conftest import ROOT, RULES


def run(*args, input=None):
    r = CliRunner().invoke(main, [str(a) for a in args], input=input, catch_exceptions=False)
    out = r.output + (r.stderr if r.stderr_bytes is not None else "")
    assert "Traceback" not in out and "internal error" not in out, out
    return r.exit_code, out


TSK = """\
system s: tsk {order}
  input x in [0, 10]
    lo = ramp(10, 0)
  output y in [0, 10]
  rule 1: if x is lo then y = {cons}
"""


# ---------------------------------------------------------------- 1: fmt and empty backquotes


EMPTYQ = TSK.format(order=0, cons="5") + "  tune\n    rule.``.y in [0, 10]\n"


def test_fmt_keeps_an_empty_backquoted_pattern_component(tmp_path):
    p = tmp_path / "emptyq.fz"
    p.write_text(EMPTYQ)
    code, out = run("check", p)
    assert code == 1 and f"{p}:7:5: error: no parameter matches 'rule..y'" in out
    code, out = run("fmt", p)
    assert code == 0, out
    assert "rule.``.y in [0, 10]" in p.read_text()
    code, out = run("check", p)  # the same error as before, not a parse error
    assert code == 1 and f"{p}:7:5: error: no parameter matches" in out
    assert "unexpected character" not in out


def test_fmt_refuses_output_that_would_not_parse(tmp_path, monkeypatch):
    import fzc.format as F

    monkeypatch.setattr(F, "_pattern", lambda p: p)  # the printer's old bug
    p = tmp_path / "emptyq.fz"
    p.write_text(EMPTYQ)
    code, out = run("fmt", p)
    assert code == 1
    assert f"{p}:7:5: error: cannot format: the formatted text would not parse" in out
    assert p.read_text() == EMPTYQ


# ---------------------------------------------------------------- 2: write through symlinks


def test_fmt_writes_through_a_symlink(tmp_path):
    real = tmp_path / "real.fz"
    real.write_text(TSK.format(order=0, cons="1").replace("ramp(10, 0)", "ramp(10,0)"))
    link = tmp_path / "link.fz"
    link.symlink_to("real.fz")
    code, out = run("fmt", link)
    assert code == 0, out
    assert link.is_symlink() and os.readlink(link) == "real.fz"
    assert "ramp(10, 0)" in real.read_text()
    assert sorted(x.name for x in tmp_path.iterdir()) == ["link.fz", "real.fz"]


def test_compile_output_through_a_symlink(tmp_path):
    target = tmp_path / "kernel.py"
    target.write_text("old")
    link = tmp_path / "k.py"
    link.symlink_to(target)
    code, out = run("compile", RULES / "flc2.fz", "-o", link)
    assert code == 0, out
    assert link.is_symlink() and "old" != target.read_text()


def test_write_atomic_errors_name_the_destination(tmp_path):
    from fzc.cliutil import write_atomic

    dest = tmp_path / "nope" / "x.png"
    with pytest.raises(FileNotFoundError) as e:
        write_atomic(dest, b"x")
    assert e.value.filename == str(dest) and ".tmp" not in str(e.value)


# ---------------------------------------------------------------- 3: nan/inf consequents


@pytest.mark.parametrize("order, cons, col, shown", [
    (0, "nan", 31, "constant must be a finite number, not nan"),
    (0, "inf", 31, "constant must be a finite number, not inf"),
    (0, "-inf", 31, "constant must be a finite number, not -inf"),
    (1, "1 + inf*x", 33, "coefficient must be a finite number, not +inf"),
    (1, "nan*x", 31, "coefficient must be a finite number, not nan"),
])
def test_non_finite_tsk_consequents_are_refused(tmp_path, order, cons, col, shown):
    p = tmp_path / "c.fz"
    p.write_text(TSK.format(order=order, cons=cons))
    code, out = run("check", p)
    assert code == 1 and f"{p}:5:{col}: error: a consequent's {shown}" in out, out


# ---------------------------------------------------------------- 4: resolution


def test_an_absurd_resolution_is_refused(tmp_path):
    p = tmp_path / "r.fz"
    p.write_text("system s: mamdani\n  resolution: 999999999999\n  input x in [0, 10]\n"
                 "    lo = ramp(10, 0)\n  output y in [0, 10]\n    t = triangle(0, 5, 10)\n"
                 "  rule 1: if x is lo then y is t\n  expect x = 1 -> y in [0, 10]\n")
    for cmd in ("check", "test"):
        code, out = run(cmd, p)
        assert code == 1 and f"{p}:2:15: error: resolution must be at most 1,000,000" in out
    p.write_text(p.read_text().replace("999999999999", "1000000"))
    assert run("check", p)[0] == 0


# ---------------------------------------------------------------- 5: lint options


@pytest.mark.parametrize("opt", [
    ["--delta-th", "nan"], ["--delta-th", "-5"], ["--delta-th", "1.5"],
    ["--coverage", "nan"], ["--coverage", "2"], ["--epsilon", "-1"], ["--epsilon", "nan"],
    ["--rho-cutoff", "inf"], ["--rho-cutoff", "-0.1"], ["--grid", "100000000"],
])
def test_lint_refuses_nonsense_options(opt):
    code, out = run("lint", RULES / "flc2.fz", *opt)
    assert code == 2 and f"Invalid value for '{opt[0]}'" in out, out


# ---------------------------------------------------------------- 6: eval CSV


@pytest.mark.parametrize("csv, line, message", [
    ("x\n1_0\n", 2, "'1_0' in column x is not a number"),
    ("x\n2\n\u0661\n", 3, "'\u0661' in column x is not a number"),  # float() reads it as 1
    ("x,z\n1,2\n3,4,5\n", 3, "row has 3 fields, header has 2"),
    ("x,z\n1\n", 2, "row has 1 field, header has 2"),
    ("x,x\n1,2\n", 1, "the CSV header names column(s) x more than once"),
])
def test_eval_csv_mistakes_are_located(tmp_path, csv, line, message):
    p = tmp_path / "s.fz"
    p.write_text(TSK.format(order=0, cons="1"))
    c = tmp_path / "in.csv"
    c.write_text(csv)
    code, out = run("eval", p, "-i", c)
    assert code == 1 and f"{c}:{line}: error: {message}" in out, out
    code, out = run("eval", p, "-i", "-", input=csv)
    assert code == 1 and f"<stdin>:{line}: error: {message}" in out, out


# ---------------------------------------------------------------- 7-9: tune


def tune_args(out, *more, pop=4, iters=1):
    return ["tune", RULES / "flc2.fz", "--phase", "coordinate", "--world",
            ROOT / "worlds" / "phase3.toml", "--rules", RULES, "--pop", pop, "--iters", iters,
            "--seed", 1, "--out", out, "--quiet", *more]


@pytest.mark.parametrize("pop, iters, message", [
    (4, 0, "Invalid value for '--iters'"),
    (4, -1, "Invalid value for '--iters'"),
    ("99999999999999999999", 1, "Invalid value for '--pop'"),
    (100001, 1, "Invalid value for '--pop'"),
])
def test_tune_bounds_pop_and_iters(tmp_path, pop, iters, message):
    code, out = run(*tune_args(tmp_path / "o.fz", pop=pop, iters=iters))
    assert code == 2 and message in out, out
    assert not (tmp_path / "o.fz").exists()


def test_the_cli_and_the_run_loop_agree_on_the_population_bound():
    from fzc.tune import cli, run as r

    assert cli.MAX_POP == r.MAX_POP


def test_the_tune_cli_and_the_world_check_agree_on_the_step_cap():
    from fzc.sim import world_check
    from fzc.tune import cli

    assert cli.MAX_STEPS == world_check.MAX_STEPS


def _damage(path, how):
    doc = json.loads(path.read_text())
    st = doc["state"]
    if how == "algorithm-int":
        st["algorithm"] = 5
    elif how == "history-row":
        st["history"] = [{}]
    elif how == "history-number":
        st["history"][0]["front_size"] = "many"
    elif how == "settings-null":
        st["algorithm"]["settings"] = None
    elif how == "iteration":
        st["iteration"] = -5
    elif how == "iteration-mismatch":
        st["iteration"] = 0
    elif how == "no-state":
        del doc["state"]
    elif how == "objectives-nan":
        from fzc.tune.checkpoint import decode, encode

        a = decode(st["algorithm"]["BF"])
        a[0, 0] = np.nan
        st["algorithm"]["BF"] = encode(a)
    elif how.startswith(("labels", "positions")):
        from fzc.tune.checkpoint import decode, encode

        key = "L" if how.startswith("labels") else "X"
        a = decode(st["algorithm"][key])
        if how == "labels-high":
            a[:] = 99
        elif how == "labels-negative":
            a[:] = -3
        elif how == "labels-not-first":
            a[0, 2], a[0, 1] = 1, 0  # set 2 in the group of set 1, which is in set 0's
        elif how == "labels-across":
            a[0, :] = 0  # every set of the layout in one group, D1's and v1's alike
        elif how == "positions-nan":
            a[0, 0] = np.nan
        else:
            a[0, 0] = 1e9
        st["algorithm"][key] = encode(a)
    else:
        st["algorithm"]["X"]["shape"] = [-4, st["algorithm"]["X"]["shape"][1]]
    path.write_text(json.dumps(doc))


@pytest.fixture(scope="module")
def tuned_once(tmp_path_factory):
    """A finished one-iteration run and its checkpoint (each damage test copies them:
    the run takes seconds, fifteen of them a minute or two)."""
    d = tmp_path_factory.mktemp("tuned")
    code, text = run(*tune_args(d / "o.fz"))
    assert code == 0, text
    return d


@pytest.mark.parametrize("how, message", [
    ("algorithm-int", ""),
    ("history-row", "history row 1 is not a row of iteration, evaluations, front_size"),
    ("history-number", "history row 1: front_size 'many' is not a number"),
    ("settings-null", ""),
    ("iteration", "iteration -5 is not a whole number >= 0"),
    ("iteration-mismatch", "iteration 0, but 1 history rows"),
    ("shape", "an array's shape is a list of sizes >= 0, not [-4, 120]"),
    ("labels-high", "set labels that do not name their group's first set"),
    ("labels-negative", "set labels that do not name their group's first set"),
    ("labels-not-first", "set labels that do not name their group's first set"),
    ("labels-across", "set labels that group sets which cannot merge"),
    ("positions-nan", "positions that are not finite or lie outside the parameter bounds"),
    ("positions-outside", "positions that are not finite or lie outside the parameter bounds"),
    ("objectives-nan", "objectives that are NaN"),
    ("no-state", "no 'state'"),
])
def test_a_damaged_checkpoint_is_refused(tuned_once, tmp_path, how, message):
    for f in tuned_once.iterdir():  # the run's files, in a folder of this test's own
        shutil.copy2(f, tmp_path / f.name)
    out = tmp_path / "o.fz"
    ck = tmp_path / "o.checkpoint.json"
    _damage(ck, how)
    before = ck.read_bytes()
    code, text = run(*tune_args(out, "--resume", iters=2))
    assert code == 1 and f"{ck}: error: damaged checkpoint: {message}" in text, text
    assert ck.read_bytes() == before


def test_a_checkpoint_nested_too_deeply_is_refused_naming_it(tmp_path):
    out = tmp_path / "o.fz"
    code, text = run(*tune_args(out))
    assert code == 0, text
    ck = tmp_path / "o.checkpoint.json"
    doc = json.loads(ck.read_text())
    head = json.dumps({k: v for k, v in doc.items() if k != "state"})
    ck.write_text(head[:-1] + ', "state": ' + "[" * 100_000 + "]" * 100_000 + "}")
    code, text = run(*tune_args(out, "--resume", iters=2))
    assert code == 1 and f"{ck}: error: not a checkpoint (its JSON nests too deeply)" in text, text


@pytest.mark.parametrize("address, message", [
    ("garbage", "missing port number"),
    ("tcp://host:notaport", "invalid literal"),
    ("foo://host:1", "unknown protocol 'foo'"),
    ("tcp://host:0", "port 0 is not from 1 to 65535"),
])
def test_a_malformed_scheduler_address_fails_fast(tmp_path, address, message):
    pytest.importorskip("distributed")
    import time

    t = time.perf_counter()
    code, out = run(*tune_args(tmp_path / "o.fz", "--scheduler", address))
    assert code == 1 and f"error: --scheduler {address}: not a scheduler address" in out
    assert message in out and time.perf_counter() - t < 10


# ---------------------------------------------------------------- 10: plot errors


def test_plot_write_error_names_the_destination(tmp_path):
    dest = tmp_path / "nope" / "x.png"
    code, out = run("plot", RULES / "flc2.fz", "-o", dest)
    assert code == 1
    assert f"{dest}: error: cannot write the figure: No such file or directory" in out
    assert ".tmp" not in out


# ---------------------------------------------------------------- 11: what a fuzz run found


def test_fmt_that_cannot_write_says_so(tmp_path, monkeypatch):
    import fzc.cli

    p = tmp_path / "a.fz"
    p.write_text(TSK.format(order=0, cons="5") + "\n\n\n")  # fmt drops the blank lines
    before = p.read_text()

    def refuse(path, data):
        raise PermissionError(1, "Operation not permitted", str(path))

    monkeypatch.setattr(fzc.cli, "write_atomic", refuse)
    code, out = run("fmt", p)
    assert code == 1 and f"{p}: error: cannot write: Operation not permitted" in out, out
    assert p.read_text() == before


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes")
def test_output_to_a_named_pipe_is_written_into_it_not_replaced(tmp_path):
    import stat
    import threading

    from fzc.cliutil import write_atomic

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    link = tmp_path / "link"
    link.symlink_to(fifo)
    for dest in (fifo, link):
        got = []
        reader = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()))
        reader.start()
        write_atomic(dest, b"through the pipe")
        reader.join(10)
        assert got == [b"through the pipe"]
        assert stat.S_ISFIFO(os.stat(fifo).st_mode) and link.is_symlink()


def test_output_to_dev_stdout_sent_to_a_file_appends_not_replaces(tmp_path):
    # `fzc compile -o /dev/stdout >> log`: the shell's file must keep what it had and
    # must not be swapped for a new one (the shell would write on into the old)
    log = tmp_path / "log.txt"
    log.write_text("before\n")
    link = tmp_path / "out"
    link.symlink_to("/dev/stdout")
    for dest in ("/dev/stdout", str(link)):
        inode = os.stat(log).st_ino
        with open(log, "a") as fh:
            r = subprocess.run([sys.executable, "-m", "fzc", "compile", "-o", dest,
                                str(RULES / "flc2.fz")], stdout=fh, stderr=subprocess.PIPE)
        assert r.returncode == 0, r.stderr
        assert os.stat(log).st_ino == inode and link.is_symlink()
    text = log.read_text()
    assert text.startswith("before\n\"\"\"fzc kernels for system flc2")
    assert text.count("fzc kernels for system flc2") == 2


def test_an_output_that_is_an_input_is_refused(tmp_path):
    a = tmp_path / "a.fz"
    a.write_text((RULES / "flc2.fz").read_text())
    before = a.read_bytes()
    for args in (("compile", "-o", a, a), ("export", "--to", "fll", "-o", a, a),
                 ("plot", "-o", a, a)):
        code, out = run(*args)
        assert code == 1 and f"{a}: error: -o would overwrite the input file {a}" in out, out
        assert a.read_bytes() == before
    w = tmp_path / "w.toml"
    w.write_text("[scenario]\ntarget = [50, 50]\nstarts = [[10, 10, 0]]\n")
    code, out = run("sim", w, "--json", w, "--rules", RULES)
    assert code == 1 and f"{w}: error: --json would overwrite the input file {w}" in out, out
    assert "[scenario]" in w.read_text()


@pytest.mark.parametrize("data, shown", [
    (b"[scenario]\ntarget = [100, 100]\nstarts = [[10, 10, 0],\n",
     ":3: error: TOML: invalid value at the end of the file"),
    (b"[scenario]\ntarget = [100, 100] # caf\xe9\n",
     ":2:26: error: this file is not UTF-8 text (byte 0xe9)"),
    (b"[scenario]\ntarget = [100, 100]\nx = " + b"[" * 3000 + b"]" * 3000 + b"\n",
     ":3: error: TOML: arrays or tables nest too deeply"),
])
def test_world_file_errors_have_a_line(tmp_path, data, shown):
    w = tmp_path / "w.toml"
    w.write_bytes(data)
    code, out = run("sim", w, "--rules", RULES)
    assert code == 1 and f"{w}{shown}" in out, out


def test_a_long_source_line_is_quoted_round_its_column():
    from fzc.errors import Diagnostic

    line = "a" * 150 + "X" + "b" * 150
    text = Diagnostic("here", "f.fz", 3, 151, source_line=line).render().split("\n")
    quoted, caret = text[1][4:], text[2][4:]
    assert quoted.startswith("...") and quoted.endswith("...") and len(quoted) == 126
    assert quoted[caret.index("^")] == "X"


def test_classic_mac_line_ends_are_refused_not_read_as_one_comment(tmp_path):
    p = tmp_path / "mac.fz"
    p.write_bytes(b"# a comment\rsystem s: tsk 0\r  input x in [0, 1]\r")
    for cmd in ("check", "compile"):
        code, out = run(cmd, p)
        assert code == 1 and f"{p}:1:12: error: a carriage return (CR) that ends no CRLF" in out


def test_standard_input_is_read_as_files_are(tmp_path):
    text = TSK.format(order=0, cons="5")
    code, out = run("fmt", "-", input="\ufeff" + text)
    assert code == 0 and out.startswith("system s: tsk 0"), out
    code, out = run("eval", RULES / "flc2.fz", input="\ufeffD1,Dn,v1,vn,dD\n"
                                                  "10,300,1,1,50\n")
    assert code == 0 and out.startswith("alpha1,alphan"), out


def test_the_crossing_check_finds_what_the_double_loop_finds():
    import random

    from fzc.sim import geometry as g

    def brute(pts):
        n = len(pts)
        for i in range(n):
            for j in range(i + 2, n):
                if not (i == 0 and j == n - 1) and g._segments_touch(
                        pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n]):
                    return i, j
        return None

    rng = random.Random(7)
    found = 0
    for _ in range(2000):
        pts = [(float(rng.randint(0, 6)), float(rng.randint(0, 6)))
               for _ in range(rng.randint(3, 12))]
        assert g._first_crossing(pts) == brute(pts), pts
        found += brute(pts) is not None
    assert 200 < found < 1900  # both kinds well represented


def test_a_polygon_of_many_points_loads_and_too_many_are_refused(tmp_path):
    import math

    def ring(n):
        pts = ", ".join(f"[{50 + 20 * math.cos(2 * math.pi * k / n):.6f}, "
                        f"{50 + 20 * math.sin(2 * math.pi * k / n):.6f}]" for k in range(n))
        return ("[world]\nsize = [100, 100]\nmax_steps = 5\n[[obstacle]]\ntype = \"polygon\"\n"
                f"points = [{pts}]\n[scenario]\ntarget = [95, 95]\nstarts = [[5, 5, 0]]\n")

    w = tmp_path / "w.toml"
    w.write_text(ring(5000))
    code, out = run("sim", w, "--rules", RULES)
    assert code == 0, out
    w.write_text(ring(20001))
    code, out = run("sim", w, "--rules", RULES)
    assert code == 1 and "a polygon has at most 20000 points, got 20001" in out, out


def test_a_long_condition_exports_and_a_far_too_long_one_is_located(tmp_path):
    def rule_file(n):
        terms = " or ".join(["x is a"] * n)
        return (f"system s: tsk 0\n  input x in [0, 1]\n    a = gauss(0, 1)\n"
                f"  output y in [0, 1]\n  rule 1: if {terms} then y = 1\n")

    p = tmp_path / "long.fz"
    p.write_text(rule_file(1500))
    code, out = run("export", "--to", "fll", p)
    assert code == 0 and out.count("x is a") == 1500
    fll = tmp_path / "long.fll"
    fll.write_text(out)
    code, back = run("import", fll)
    assert code == 0 and back.count("x is a") == 1500
    p.write_text(rule_file(20000))
    code, out = run("export", "--to", "fll", p)
    assert code == 1 and f"{p}:5:3: error: a rule condition is too long to export" in out


def test_a_condition_of_a_thousand_terms_compiles_to_the_reference():
    """numpy.minimum / maximum in the kernels are one select each (prelude._nmin,
    _nmax): as ternaries, 1000 `or` terms gave numba so many basic blocks that its SSA
    pass ran out of recursion, and 2000 ate more than 8 GB."""
    import numpy as np

    from fzc.compile.reference import evaluate
    from fzc.module import load_text

    sets = "".join(f"    a{k} = gauss({k / 4}, 0.1)\n" for k in range(5))
    terms = " or ".join(f"x is a{k % 5}" for k in range(1000))
    m = load_text(f"system s: tsk 0\n  input x in [0, 1]\n{sets}  output y in [0, 1]\n"
                  f"  rule 1: if {terms} then y = 0.25\n"
                  f"  rule 2: if x is not a2 and x is not a3 then y = 0.75\n", "long.fz")
    X = np.linspace(0.0, 1.0, 101)[:, None]
    got = m.compile().batch(X)
    np.testing.assert_allclose(got, evaluate(m.systems[0], X), rtol=1e-12)  # exps: ulps
    assert 0.25 <= got.min() < got.max() <= 0.75 and np.ptp(got) > 0.1
