"""The grammar ships inside the wheel and loads the same way from it."""

import subprocess
import sys
import zipfile

import pytest

from conftest import ROOT


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        pytest.fail(f"building the wheel failed:\n{r.stdout}\n{r.stderr}")
    (whl,) = out.glob("fzc-*.whl")
    return whl


def test_wheel_contains_the_grammar(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    assert "fzc/grammar/fz.lark" in names
    packaged = zipfile.ZipFile(wheel).read("fzc/grammar/fz.lark").decode()
    assert packaged == (ROOT / "grammar" / "fz.lark").read_text()


def test_parser_loads_the_grammar_from_the_unpacked_wheel(wheel, tmp_path):
    zipfile.ZipFile(wheel).extractall(tmp_path)
    code = ("import fzc, fzc.parse as p; assert fzc.__file__.startswith(%r); "
            "print(p.parse('system s: tsk 0\\n  input a in [0, 1]\\n').systems[0].name)"
            % str(tmp_path))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=tmp_path, env={"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "s"
