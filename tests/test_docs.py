"""The examples in the README and docs/language.md are real: they load, and their
expect lines hold."""

import re

import pytest

import fzc
from fzc.expect import run_expects

from conftest import ROOT


def fz_blocks(path, fence):
    text = path.read_text()
    return [b for b in re.findall(r"```" + fence + r"\n(.*?)```", text, re.S)
            if re.search(r"^system ", b, re.M)]


README = fz_blocks(ROOT / "README.md", "")
GUIDE = fz_blocks(ROOT / "docs" / "language.md", "fz")


def test_docs_have_examples():
    assert len(README) >= 1 and len(GUIDE) >= 10


@pytest.mark.parametrize("text", README + GUIDE, ids=lambda t: t.split("\n", 1)[0][:40])
def test_example_loads_and_its_expectations_hold(text):
    m = fzc.load_text(text, "example.fz")
    failed = [r.diagnostic.render() for r in run_expects(m) if not r.ok]
    assert not failed, "\n".join(failed)
