"""What the FLL tests share: pyfuzzylite's own outputs for an engine, row by row,
and the whole conformance check of one engine (import, both backends, the FLL
round trip through pyfuzzylite and back)."""

from __future__ import annotations

import numpy as np

import fzc
from fzc import interop
from fzc.format import format_text


def fuzzylite_rows(text: str, X) -> np.ndarray:
    """pyfuzzylite's outputs for the rows of X, one row at a time (its min and max
    take scalars; each row is evaluated after the one before, as `process()` is)."""
    import fuzzylite as fl

    eng = fl.FllImporter().from_string(text)
    out = []
    for row in np.asarray(X, dtype=float):
        for j, v in enumerate(eng.input_variables):
            v.value = float(row[j])
        eng.process()
        out.append([float(np.asarray(v.value).reshape(-1)[0]) for v in eng.output_variables])
    return np.array(out)


def close(got, want, atol: float = 1e-12) -> bool:
    return np.allclose(got, want, rtol=1e-9, atol=atol, equal_nan=True)


def conforms(text: str, X, atol: float = 1e-12, kernel: bool = True) -> str:
    """Import `text` (its .fz text formatted), check the reference and the compiled
    kernel against pyfuzzylite on X, export to FLL, have pyfuzzylite read that and
    fzc import it again, each with the same outputs. Returns the imported .fz text.
    kernel=False leaves the compiled kernel out (a kernel compiles in seconds: a sweep
    over many engines checks it on the ones that take every path)."""
    want = fuzzylite_rows(text, X)
    got = interop.import_text(text, "e.fll").text
    assert got == format_text(got)
    for backend in ("reference", "numba") if kernel else ("reference",):
        k = fzc.load_text(got).compile(backend=backend)
        np.testing.assert_allclose(k.batch(X), want, rtol=1e-9, atol=atol, equal_nan=True,
                                   err_msg=backend)
    fll = interop.export_text(got, "fll", "e.fz").text
    np.testing.assert_allclose(fuzzylite_rows(fll, X), want, rtol=1e-9, atol=atol,
                               equal_nan=True, err_msg="pyfuzzylite reading the export")
    again = interop.import_text(fll, "again.fll").text
    if again != got and kernel:  # the same text is the same kernel: compile only where it differs
        np.testing.assert_allclose(fzc.load_text(again).compile().batch(X), want,
                                   rtol=1e-9, atol=atol, equal_nan=True,
                                   err_msg="imported again")
    return got


def pair_grid(n: int) -> np.ndarray:
    """Every pair of n points in [-0.1, 1.1] (a little outside [0, 1]) and a few exact
    term vertices: inputs for two-input engines over [0, 1]."""
    t = np.linspace(-0.1, 1.1, n)
    X = np.array([(a, b) for a in t for b in t])
    return np.vstack([X, [[0, 0], [0.5, 0.5], [1, 1], [0, 1], [1, 0]]])


def rule_block(rules, name: str = "", act: str = "General", imp: str = "Minimum",
               conj: str = "Minimum", disj: str = "Maximum") -> str:
    """An FLL RuleBlock section with these rules and operators."""
    head = f"RuleBlock: {name}\n" if name else "RuleBlock:\n"
    return head + (f"  enabled: true\n  conjunction: {conj}\n  disjunction: {disj}\n"
                   f"  implication: {imp}\n  activation: {act}\n") + \
        "".join(f"  rule: {r}\n" for r in rules)


def two_inputs(first: str = "x", mid: bool = False) -> str:
    """An FLL engine's head: input `first` in [0, 1] with triangles lo, (mid,) hi, and
    input v in [0, 1] with ramps lo, hi; the tests add outputs and rule blocks."""
    m = "  term: mid Triangle 0.000 0.500 1.000\n" if mid else ""
    return f"""\
Engine: e
InputVariable: {first}
  enabled: true
  range: 0.000 1.000
  lock-range: false
  term: lo Triangle 0.000 0.000 1.000
{m}  term: hi Triangle 0.000 1.000 1.000
InputVariable: v
  enabled: true
  range: 0.000 1.000
  lock-range: false
  term: lo Ramp 1.000 0.000
  term: hi Ramp 0.000 1.000
"""


def mamdani_abc(name: str, agg: str = "Maximum") -> str:
    """A Mamdani output in [0, 1] with triangles a, b, c, Centroid 200, default nan."""
    return f"""\
OutputVariable: {name}
  enabled: true
  range: 0.000 1.000
  lock-range: false
  aggregation: {agg}
  defuzzifier: Centroid 200
  default: nan
  lock-previous: false
  term: a Triangle 0.000 0.250 0.500
  term: b Triangle 0.250 0.500 0.750
  term: c Triangle 0.500 0.750 1.000
"""
