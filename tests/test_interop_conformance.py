"""Conformance with fuzzylite's own examples (issue 4's measure of done).

pyfuzzylite ships each example engine (`examples/**/*.fll`) with the outputs
fuzzylite recorded for it (`.fld`: a header of variable names, then one row
of input and output values per line, every row independent of the others).
Each example must import, compile, and give the recorded outputs row by row
(|difference| <= 1e-4 + 1e-6 |value|, NaN exactly where fuzzylite has NaN),
through the compiled kernel and through the reference evaluator; exported
to FLL and imported again it must give them still, and pyfuzzylite itself
must read the exported FLL.

The files are read from the installed pyfuzzylite (a test extra), never
copied here. An example that needs what fzc lacks is a strict xfail naming
the gap, so it fails loudly (XPASS) when the gap closes: then delete its
entry (none is left). docs/interop.md lists the gaps still open; each is an
import error at its place (GAP_EDITS writes them into an example).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fzc
from fzc import interop
from fzc.errors import FzError

fl = pytest.importorskip("fuzzylite")

EXAMPLES = Path(fl.__file__).resolve().parent / "examples"
FILES = sorted(str(p.relative_to(EXAMPLES)) for p in EXAMPLES.rglob("*.fll")
               if p.with_suffix(".fld").exists())

# examples whose import stops: what .fz lacks (each a core-language change)
# (none left: takagi_sugeno/approximation's lock-previous is `hold: yes`)
IMPORT_GAPS: dict = {}
# examples that import but the compiled kernel cannot run yet (the reference can)
COMPILER_GAPS: dict = {}


def _params(gaps):
    out = []
    for f in FILES:
        reason = IMPORT_GAPS.get(f) or gaps.get(f)
        marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
        out.append(pytest.param(f, marks=marks, id=f))
    return out


def recorded(rel: str):
    """(header, inputs X, outputs Y) of an example's .fld table."""
    fld = (EXAMPLES / rel).with_suffix(".fld")
    header = fld.read_text().split("\n", 1)[0].split()
    rows = np.loadtxt(fld, skiprows=1, ndmin=2)
    return header, rows


def imported(rel: str) -> str:
    return interop.import_text((EXAMPLES / rel).read_text(), rel).text


def assert_matches(kernel, rel: str) -> None:
    header, rows = recorded(rel)
    assert list(kernel.inputs) + list(kernel.outputs) == header
    n = len(kernel.inputs)
    got, want = kernel.batch(rows[:, :n]), rows[:, n:]
    ok = ((np.abs(got - want) <= 1e-4 + 1e-6 * np.abs(want)) | (np.isnan(got) & np.isnan(want))
          | (got == want))  # the same infinity
    bad = np.argwhere(~ok)
    assert not len(bad), (f"{len(bad)} values differ; first at row {bad[0][0]}: "
                          f"got {got[tuple(bad[0])]}, fuzzylite {want[tuple(bad[0])]}")


def test_there_are_61_examples():
    assert len(FILES) == 61


@pytest.mark.parametrize("rel", _params({}))
def test_reference_reproduces_fuzzylite(rel):
    assert_matches(fzc.load_text(imported(rel)).compile(backend="reference"), rel)


@pytest.mark.parametrize("rel", _params(COMPILER_GAPS))
def test_compiled_kernel_reproduces_fuzzylite(rel):
    assert_matches(fzc.load_text(imported(rel)).compile(), rel)


@pytest.mark.parametrize("rel", _params({}))
def test_fll_round_trip_reproduces_fuzzylite(rel):
    fz = imported(rel)
    fll = interop.export_text(fz, "fll", rel + ".fz").text
    again = interop.import_text(fll, rel)
    # the reference evaluator: what is checked is the text read back (the compiled
    # kernel of the same system is test_compiled_kernel_reproduces_fuzzylite's)
    assert_matches(fzc.load_text(again.text).compile(backend="reference"), rel)
    # and fuzzylite reads what was written, with the same results
    eng = fl.FllImporter().from_string(fll)
    header, rows = recorded(rel)
    for j, v in enumerate(eng.input_variables):
        v.value = rows[:, j]
    eng.process()
    got = np.column_stack([v.value for v in eng.output_variables])
    want = rows[:, len(eng.input_variables):]
    assert np.allclose(got, want, rtol=1e-6, atol=1e-4, equal_nan=True)


# what .fz still lacks (docs/interop.md), written into an example: an error at its place
GAP_EDITS = {
    # (old text, new text, what the error points at)
    # (an input's formula reading an output is one now: test_interop_conditions.py)
    "a comparison in a formula": (
        "term: NEAR_9 Triangle 8.000 9.000 10.000", "term: NEAR_9 Function x < 9", "NEAR_9"),
}


@pytest.mark.parametrize("what", sorted(GAP_EDITS))
def test_a_construct_fz_lacks_is_an_error_at_its_place(what):
    rel = "takagi_sugeno/approximation.fll"
    old, new, at = GAP_EDITS[what]
    text = (EXAMPLES / rel).read_text()
    assert old in text
    text = text.replace(old, new, 1)
    with pytest.raises(FzError) as e:
        interop.import_text(text, rel)
    d = e.value.diagnostics[0]
    line = text.splitlines()[d.line - 1]
    assert d.path == rel and line[d.col - 1:].startswith(at)
    assert str(e.value).startswith(f"{rel}:{d.line}:{d.col}: error:")


def test_approximation_without_lock_previous_reproduces_fuzzylite():
    """approximation needs lock-previous (`hold: yes`) for one row only: its Function
    terms (one reading other outputs) and `x is any` give fuzzylite's results
    once lock-previous is off, in fuzzylite and in fzc alike."""
    rel = "takagi_sugeno/approximation.fll"
    text = (EXAMPLES / rel).read_text().replace("lock-previous: true", "lock-previous: false")
    header, rows = recorded(rel)
    eng = fl.FllImporter().from_string(text)
    eng.input_variables[0].value = rows[:, 0]
    eng.process()
    want = np.column_stack([v.value for v in eng.output_variables])
    fz = interop.import_text(text, rel).text
    for backend in ("reference", "numba"):
        got = fzc.load_text(fz).compile(backend=backend).batch(rows[:, :1])
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-4, equal_nan=True)
    # and the recorded table differs from that only where lock-previous held a value
    held = np.isnan(want[:, 0]) & ~np.isnan(rows[:, 1])
    assert held.sum() == 1 and np.allclose(got[~held], rows[~held, 1:], atol=1e-4, equal_nan=True)


def test_approximation_holds_the_row_before_as_fuzzylite_does():
    """lock-previous is `hold: yes`: the last row, where no rule of outputFx fires,
    keeps the row before's value, and diffFx (a Function of outputFx) reads the held
    value, in the reference, the kernel (batch, k(x) call after call, population)
    and the FLL written back."""
    rel = "takagi_sugeno/approximation.fll"
    fz = imported(rel)
    assert fz.count("hold: yes") == 2
    header, rows = recorded(rel)
    X, want = rows[:, :1], rows[:, 1:]
    m = fzc.load_text(fz)
    k = m.compile()
    np.testing.assert_allclose(k.batch(X[-2:]), want[-2:], atol=1e-4)
    # a batch starts from the defaults (nan): the last row alone is NaN where it holds
    alone = k.batch(X[-1:])[0]
    assert np.isnan(alone[0]) and not np.isnan(alone[1]) and np.isnan(alone[2])
    # k(x) carries the held value from call to call; reset() forgets it
    got = np.array([k(x) for x in X])
    np.testing.assert_allclose(got, want, atol=1e-4)
    k.reset()
    assert np.isnan(k(X[-1])[0])
    P = k.population(X, np.stack([k.theta, k.theta]))
    np.testing.assert_allclose(P[1], want, atol=1e-4)
    assert "lock-previous: true" in interop.export_text(fz, "fll", rel + ".fz").text
