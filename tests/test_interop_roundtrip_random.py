"""Random valid systems exported to each format and imported again mean the same.

For every system of tests/fz_random.py that a format carries without
dropping anything that changes an output, the re-imported system gives the
same outputs (the reference evaluator, on inputs inside, outside and at the
edges of the ranges). `gauss(c, w)` is written as fuzzylite's
Gaussian(c, w / sqrt 2), exact but for rounding in the last bits, so those
systems are compared with a tolerance and keep away from maxima-based
defuzzifiers, where a rounding can move a tie, and from the drastic operators,
which switch at a membership of exactly 1: probor(b, 1) = b + 1 - b is 1 or an
ulp off it as b's last bit (a Gaussian's rounded width) falls, and drastic_product
of a and that is then a or 0. Systems with hamacher_sum are
left out: its formula (a + b - 2ab) / (1 - ab) cancels catastrophically as
ab nears 1 (hamacher_sum(1 - 2e-16, 1) comes out 2), so the rounding of a
Gaussian's width or of `not` pushed inward (De Morgan) can move it anywhere.
Inputs where no rule fires above 1e-9 are left out of the comparison: there a
rounding decides between a rule's output and the default.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import fzc
from fzc import interop
from fzc.compile.ref_tables import Tables
from fzc.errors import FzError
from fzc.interop.exports import plan

from fz_random import systems

TIES = ("mean_of_maximum", "smallest_of_maximum", "largest_of_maximum", "bisector")
SWITCH_AT_ONE = ("drastic_product", "drastic_sum")  # discontinuous where a membership is 1


def inputs(system, n=64):
    t = Tables(system)
    rng = np.random.default_rng(7)
    cols = []
    for name in system.input_names:
        lo, hi = t.vars[name].range
        w = hi - lo
        cols.append(np.concatenate([rng.uniform(lo - 0.2 * w, hi + 0.2 * w, n - 2), [lo, hi]]))
    return np.stack(cols, axis=1)


@pytest.mark.parametrize("fmt", ["fll", "fis", "fcl"])
@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=systems())
def test_export_then_import_keeps_the_outputs(fmt, text):
    if ("gauss(" in text and any(t in text for t in TIES + SWITCH_AT_ONE)
            or "hamacher_sum" in text):
        return
    mod = fzc.load_text(text)
    try:
        _, dropped, _ = plan(text, fmt)
    except FzError:
        return  # classify: no format has class outputs
    if any(d.changes_outputs for d in dropped):
        return
    out = interop.export_text(text, fmt, lossy=True)
    again = fzc.load_text(interop.import_text(out.text, "r." + fmt).text)
    X = inputs(mod.system())
    ref = mod.compile(backend="reference")
    # Inputs where every rule is all but off are ill-conditioned: there a rounding
    # in the last bit (not pushed inward by De Morgan: 1 - probor(1 - 4e-44, 1e-11)
    # is 0, its rewrite 4e-44 * (1 - 1e-11) is not) decides between a rule's output
    # and the default. They are left out; everywhere else the outputs must agree.
    well = ref.firing(X).max(axis=1, initial=0.0) >= 1e-9
    a = ref.batch(X)[well]
    b = again.compile(backend="reference").batch(X)[well]
    assert (np.isnan(a) == np.isnan(b)).all()
    assert np.allclose(a, b, rtol=1e-9, atol=1e-9, equal_nan=True)
