"""Helpers of the compiler tests: inputs that probe a system, and the comparison
of a compiled kernel with the reference evaluator.

Outputs must agree within 1e-9 relative (plus 1e-9 of the output's range
width, for sums that cancel). The one allowed difference is a genuine tie:
where the bisector, the maxima of a Mamdani aggregate or the winning class are
decided by a difference in the last bits, the reference's own answer depends
on numpy's summation order (it changes with the batch size), so either side
of the tie is right. `near_tie` recomputes the reference's aggregate and says
whether a row is such a case.
"""

from __future__ import annotations

import numpy as np

from fzc import terms
from fzc.compile.ref_ops import apply_hedges
from fzc.compile.ref_tables import Tables
from fzc.compile.reference import Reference

RTOL = 1e-9
TIE = 1e-9


def probe_inputs(system, rng, n=200, params=()):
    """Rows: the first quarter in range, then up to a range width outside it with
    NaN and +-inf sprinkled in, and the last ones exact parameter values."""
    t = Tables(system)
    names = system.input_names
    lo = np.array([t.vars[v].range[0] for v in names])
    hi = np.array([t.vars[v].range[1] for v in names])
    w = hi - lo
    X = rng.uniform(lo - w, hi + w, (n, len(names)))
    X[: n // 4] = rng.uniform(lo, hi, (n // 4, len(names)))  # clean rows in range first
    odd = X[n // 4:]
    odd[rng.random(odd.shape) < 0.03] = np.nan
    odd[rng.random(odd.shape) < 0.01] = np.inf
    odd[rng.random(odd.shape) < 0.01] = -np.inf
    params = [p for p in params if np.isfinite(p)]
    if params:
        m = min(40, n // 4)
        X[n - m:] = rng.choice(params, (m, len(names)))
    return X


def _aggregate(ref, o, w_row):
    """The reference's Mamdani aggregate of output o for one row of firing strengths."""
    R = ref.tables.resolution
    lo, hi = o.range
    y = lo + (np.arange(R) + 0.5) * ((hi - lo) / R)
    agg = None
    for k, _, c in ref._concluding(o.name):
        t = o.terms[c.term]
        m = terms.membership(t.kind, y, t.args)
        w = np.array([w_row[k]])
        if ref.tables.hedges == "strength":  # the hedges weigh the rule
            w = apply_hedges(c.hedges, w)
        else:
            m = apply_hedges(c.hedges, m)
        part = ref._implication(w[:, None], m[None, :])[0]
        agg = part if agg is None else ref._aggregation(agg, part)
    return agg


def near_tie(ref: Reference, x, k: int) -> bool:
    """Whether output k on input row x is decided by a last-bits tie."""
    o = ref.tables.outputs[ref.outputs[k]]
    with np.errstate(all="ignore"):
        w = ref.firing(np.asarray(x, dtype=float)[None, :])[0]
        if o.kind == "class":
            S = np.zeros(len(o.classes))
            seen = set()
            for kk, _, c in ref._concluding(o.name):
                i = o.classes.index(c.term)
                S[i] = w[kk] if i not in seen else ref._aggregation(S[i], w[kk])
                seen.add(i)
            top = np.sort(S)[::-1]
            return len(top) > 1 and abs(top[0] - top[1]) <= TIE * max(abs(top[0]), 1e-300)
        if o.kind != "mamdani" or ref.tables.defuzzify == "centroid":
            return False
        agg = _aggregate(ref, o, w)
        if agg is None or not np.all(np.isfinite(agg)) or agg.max() <= 0:
            return False
        if ref.tables.defuzzify == "bisector":
            d = np.abs(np.cumsum(agg) / agg.sum() - 0.5)
            return np.sum(d <= d.min() + TIE) > 1
        top = agg.max()
        return np.sum(agg >= top * (1 - TIE)) != np.sum(agg == top)


def scale(system):
    """Per output: the width of its range (1 for class outputs)."""
    t = Tables(system)
    out = []
    for name in system.output_names:
        r = t.outputs[name].range
        out.append(r[1] - r[0] if r else 1.0)
    return np.array(out)


def assert_matches(system, got, X, ref=None, rtol=RTOL):
    """got (N, n_out) from a kernel equals the reference on X, up to genuine ties."""
    ref = ref or Reference(system)
    want = ref.batch(X)
    assert got.shape == want.shape
    # written out rather than np.isclose: a per-output atol must broadcast over
    # rows on numpy 1.x too
    atol = rtol * scale(system)[None, :]
    with np.errstate(invalid="ignore"):
        ok = ((np.abs(got - want) <= atol + rtol * np.abs(want))
              | (got == want) | (np.isnan(got) & np.isnan(want)))
    for i, k in np.argwhere(~ok):
        assert near_tie(ref, X[i], k), (
            f"{system.name}: output {ref.outputs[k]} at x = {X[i].tolist()}: "
            f"kernel {got[i, k]!r}, reference {want[i, k]!r}")
    return want
