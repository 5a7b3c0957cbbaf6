"""`fzc import` / `fzc export` as click commands (the lead attaches them to `fzc`)."""

from __future__ import annotations

from click.testing import CliRunner

from fzc.interop.cli import export_cmd, import_cmd

from conftest import RULES
from test_interop_fll import FLL


def run(cmd, *args):
    r = CliRunner().invoke(cmd, list(args), catch_exceptions=False)
    assert "Traceback" not in r.output
    return r


def test_import_writes_fz_to_stdout_or_a_file(tmp_path):
    src = tmp_path / "e.fll"
    src.write_text(FLL)
    r = run(import_cmd, str(src))
    assert r.exit_code == 0 and r.stdout.startswith("system e: mamdani\n")
    out = tmp_path / "e.fz"
    r = run(import_cmd, str(src), "-o", str(out))
    assert r.exit_code == 0 and r.stdout == ""
    assert out.read_text().startswith("system e: mamdani\n")


def test_import_error_is_path_line_col_and_exit_1(tmp_path):
    src = tmp_path / "bad.fll"
    src.write_text(FLL.replace("lock-range: false", "lock-range: maybe", 1))
    r = run(import_cmd, str(src), "-o", str(tmp_path / "out.fz"))
    assert r.exit_code == 1
    assert f"{src}:5:15: error: expected true or false, found 'maybe'" in r.stderr
    assert not (tmp_path / "out.fz").exists()


def test_import_needs_a_known_format_or_from(tmp_path):
    src = tmp_path / "e.txt"
    src.write_text(FLL)
    r = run(import_cmd, str(src))
    assert r.exit_code == 1 and "should end in .fll, .fis or .fcl" in r.stderr
    assert run(import_cmd, str(src), "--from", "fll").exit_code == 0
    assert run(import_cmd, str(tmp_path / "missing.fll")).exit_code == 1


def test_export_stops_names_what_is_lost_and_lossy_warns(tmp_path):
    src = str(RULES / "flc2.fz")
    r = run(export_cmd, src, "--to", "fll")
    assert r.exit_code == 1 and r.stdout == ""
    assert "flc2.fz:13:3: error: FLL cannot carry: the unit 'm' of 'D1'" in r.stderr
    assert "hint: export with --lossy to drop it" in r.stderr
    out = tmp_path / "flc2.fll"
    r = run(export_cmd, src, "--to", "fll", "--lossy", "-o", str(out))
    assert r.exit_code == 0 and "warning: dropped: the tune section" in r.stderr
    assert out.read_text().startswith("Engine: flc2\n")
    back = run(import_cmd, str(out))
    assert back.exit_code == 0 and "system flc2: tsk 0" in back.stdout


def test_export_to_each_format(tmp_path):
    src = tmp_path / "e.fz"
    src.write_text(run(import_cmd, str(_fll(tmp_path))).stdout)
    for fmt, head in (("fll", "Engine: e"), ("fis", "[System]"), ("fcl", "FUNCTION_BLOCK e")):
        r = run(export_cmd, str(src), "--to", fmt, "--lossy")
        assert r.exit_code == 0 and r.stdout.startswith(head), r.stderr
        # FLL keeps `Centroid 100`; FIS and FCL have no resolution: said, then dropped
        assert ("resolution 100" in r.stderr) == (fmt != "fll")


def _fll(tmp_path):
    p = tmp_path / "e.fll"
    p.write_text(FLL)
    return p
