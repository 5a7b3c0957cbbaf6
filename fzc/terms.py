"""The registry of membership-function (term) kinds.

Each kind has named parameters, in the order they are written; each parameter
has a role that decides its default tuning bounds and what a percentage bound
means (see fzc/params.py):

  position  a point on the variable's axis (default bounds: the range)
  width     a spread along the axis (default bounds: 1%..100% of the range width)
  shape     a slope or exponent (no default bounds: write them)
  value     an output value (`constant`; default: the output range)
  coef      a coefficient of `linear` (no default bounds)
  degree    a membership degree (`discrete`'s y values; default: [0, 1])

`fn(x, *params)` evaluates the membership degree on a numpy array x; the
formulas follow fuzzylite 8 except `gauss`, which is the paper's
exp(-(x - c)^2 / w^2) (no factor 1/2; `gaussian` is the usual one). NaN in
gives NaN out; degenerate parameters (zero width, start == end) give limits,
never NaN (see "formulas" below). `constant` and `linear` are TSK output
terms, not memberships: `linear`'s fn takes the input matrix, and
`linear_value(coefs, xs)` computes c0 + c1 x1 + ... + cn xn.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, Optional, Tuple

import numpy as np


@dataclass(frozen=True)
class TermKind:
    name: str
    params: Tuple[str, ...]
    roles: Tuple[str, ...]
    doc: str
    variadic: Optional[str] = None  # None | "pairs" (discrete) | "any" (linear)
    fn: Optional[Callable] = None

    def param_names(self, nargs: int) -> Tuple[str, ...]:
        if self.variadic == "pairs":
            return tuple(f"{'xy'[i % 2]}{i // 2 + 1}" for i in range(nargs))
        if self.variadic == "any":
            return tuple(f"c{i}" for i in range(nargs))
        return self.params

    def param_roles(self, nargs: int) -> Tuple[str, ...]:
        if self.variadic == "pairs":
            return tuple("position" if i % 2 == 0 else "degree" for i in range(nargs))
        if self.variadic == "any":
            return ("coef",) * nargs
        return self.roles

    def arity_ok(self, nargs: int) -> bool:
        if self.variadic == "pairs":
            return nargs >= 2 and nargs % 2 == 0
        if self.variadic == "any":
            return nargs >= 1
        return nargs == len(self.params)

    def arity_text(self) -> str:
        if self.variadic == "pairs":
            return "an even number of arguments (x1, y1, x2, y2, ...)"
        if self.variadic == "any":
            return "one or more arguments"
        n = len(self.params)
        return f"{n} argument{'s' if n != 1 else ''} ({', '.join(self.params)})"


P, W, S, V = "position", "width", "shape", "value"

_KINDS = [
    TermKind("gauss", ("center", "width"), (P, W),
             "the paper's Gaussian exp(-(x - center)^2 / width^2)"),
    TermKind("gaussian", ("mean", "sd"), (P, W),
             "the usual Gaussian exp(-(x - mean)^2 / (2 sd^2)) (fuzzylite Gaussian, MATLAB gaussmf)"),
    TermKind("gaussian_product", ("mean_a", "sd_a", "mean_b", "sd_b"), (P, W, P, W),
             "left half of one Gaussian, 1 between the means, right half of another"),
    TermKind("triangle", ("left", "top", "right"), (P, P, P), "triangle with peak at top"),
    TermKind("trapezoid", ("left", "top_left", "top_right", "right"), (P, P, P, P),
             "trapezoid, 1 between top_left and top_right"),
    TermKind("bell", ("center", "width", "slope"), (P, W, S),
             "generalised bell 1 / (1 + |(x - center) / width|^(2 slope))"),
    TermKind("sigmoid", ("inflection", "slope"), (P, S),
             "1 / (1 + exp(-slope (x - inflection)))"),
    TermKind("sigmoid_difference", ("left", "rising", "falling", "right"), (P, S, S, P),
             "|sigmoid(left, rising) - sigmoid(right, falling)|"),
    TermKind("sigmoid_product", ("left", "rising", "falling", "right"), (P, S, S, P),
             "sigmoid(left, rising) * sigmoid(right, falling)"),
    TermKind("ramp", ("start", "end"), (P, P),
             "0 at start, 1 at end (falling when end < start)"),
    TermKind("rectangle", ("start", "end"), (P, P), "1 on [start, end], else 0"),
    TermKind("sshape", ("start", "end"), (P, P), "smooth S-curve from 0 at start to 1 at end"),
    TermKind("zshape", ("start", "end"), (P, P), "smooth Z-curve from 1 at start to 0 at end"),
    TermKind("pishape", ("bottom_left", "top_left", "top_right", "bottom_right"), (P, P, P, P),
             "S-shape then Z-shape"),
    TermKind("spike", ("center", "width"), (P, W), "exp(-|10 (x - center) / width|)"),
    TermKind("cosine", ("center", "width"), (P, W),
             "0.5 (1 + cos(2 pi (x - center) / width)) on [center - width/2, center + width/2]"),
    TermKind("concave", ("inflection", "end"), (P, P),
             "(end - inflection) / (2 end - inflection - x), mirrored when end < inflection"),
    TermKind("semiellipse", ("start", "end"), (P, P), "upper half of an ellipse over [start, end]"),
    TermKind("arc", ("start", "end"), (P, P),
             "a quarter circle from 0 at start to 1 at end (falling when end < start), "
             "0 before start and 1 past end (fuzzylite Arc)"),
    TermKind("binary", ("start", "direction"), (P, S),
             "1 for x >= start when direction > start (e.g. inf), for x <= start when "
             "direction < start (e.g. -inf), else 0 (fuzzylite Binary)"),
    TermKind("discrete", (), (), "piecewise linear through the points (x1, y1), (x2, y2), ...",
             variadic="pairs"),
    TermKind("constant", ("value",), (V,), "a constant (TSK output term)"),
    TermKind("linear", (), (), "c0 + c1 x1 + ... + cn xn over the system's inputs (TSK output term)",
             variadic="any"),
]

KINDS: Dict[str, TermKind] = {k.name: k for k in _KINDS}

# kinds usable only as TSK output terms (they are not membership functions)
OUTPUT_ONLY = {"constant", "linear"}

# kinds whose parameters are points in order (left <= top <= right, start <= end):
# out of order, the set is not the one its name says (an empty or broken triangle)
ORDERED = frozenset({"triangle", "trapezoid", "pishape", "rectangle", "semiellipse"})

# fuzzylite's open shoulders: kind -> {index: the sign (0: either)}; the formulas
# below give the limit there (1 on that whole side). Any other parameter of a
# membership function may be infinite too (infinite_ok), with fuzzylite's values.
INFINITE: Dict[str, Dict[int, int]] = {
    "triangle": {0: -1, 2: 1},
    "trapezoid": {0: -1, 1: -1, 2: 1, 3: 1},
    "rectangle": {0: 0, 1: 0},
}


def infinite_ok(kind: str, index: int, value: float) -> bool:
    """True when parameter `index` of `kind` may be the infinite `value`: any
    parameter of a membership function (the open shoulders above give the limit;
    elsewhere the formulas' IEEE arithmetic gives fuzzylite's values, e.g.
    `triangle(0, inf, 1)` is 0 everywhere); not those of constant and linear."""
    return kind in KINDS and kind not in OUTPUT_ONLY

# `NAME = formula(EXPR)` (fuzzylite's Function) is not a registered kind: it
# takes an arithmetic expression, not numbers (ir.Term.formula; its args are
# empty, so it has no parameters). The reference evaluator and the kernels
# evaluate the expression (docs/semantics.md, "Terms").
FORMULA = "formula"


def get(name: str) -> Optional[TermKind]:
    return KINDS.get(name)


def view_range(lo: float, hi: float, terms=()) -> Tuple[float, float]:
    """A finite window over a range that may have infinite ends (`[0, inf]`), for
    what samples or normalises a range (plots, lint's grids, the Merger's scale).
    A finite range is itself. An infinite end moves beyond the extreme finite
    position among the terms' parameters and the finite end, by the spread of those
    positions (at least 1; 10 when there is only one); with none at all the window is
    [-10, 10]."""
    import math

    if math.isfinite(lo) and math.isfinite(hi):
        return float(lo), float(hi)
    pts = []
    for term in terms:
        kind = KINDS.get(term.kind)
        if kind is None:
            continue
        roles = kind.param_roles(len(term.args))
        for role, num in zip(roles, term.args):
            if role == "position" and math.isfinite(num.value):
                pts.append(float(num.value))
    pts += [float(v) for v in (lo, hi) if math.isfinite(v)]
    if not pts:
        return -10.0, 10.0
    a, b = min(pts), max(pts)
    pad = max(b - a, 1.0) if len(set(pts)) > 1 else 10.0
    return (float(lo) if math.isfinite(lo) else a - pad,
            float(hi) if math.isfinite(hi) else b + pad)


def _register(name):
    def deco(f):
        KINDS[name] = _with_fn(KINDS[name], f)
        return f
    return deco


def _with_fn(kind: TermKind, f) -> TermKind:
    from dataclasses import replace
    return replace(kind, fn=f)


def membership(kind: str, x, args):
    """Membership degrees of `x` (array) for a term of `kind` with `args`."""
    k = KINDS[kind]
    if k.fn is None:
        raise NotImplementedError(f"term kind '{kind}' has no evaluator yet")
    args = [float(getattr(a, "value", a)) for a in args]
    if not k.arity_ok(len(args)):
        raise ValueError(f"term kind '{kind}' takes {k.arity_text()}, got {len(args)}")
    return k.fn(np.asarray(x, dtype=float), *args)


# ---------------------------------------------------------------- formulas
#
# Each `fn(x, *params)` takes a float numpy array and returns an array of the
# same shape. The formulas are fuzzylite 8's (pyfuzzylite term.py, C++
# src/term/*.cpp), height 1, except `gauss` (the paper's, no 1/2). Shared rules:
#
# * NaN in, NaN out, for every kind (`_nan_in`), whatever branch x falls in.
# * A degenerate term never invents a NaN for a number: where fuzzylite's
#   formula would give 0/0, we give its limit. Zero width: 1 at the centre and
#   0 elsewhere (gauss, gaussian, bell, spike, cosine, semiellipse); a ramp
#   with start == end is 0 everywhere (C++ fuzzylite; pyfuzzylite says NaN);
#   a concave with inflection == end is the increasing limit, 0 below end and
#   1 from end on (C++ fuzzylite; pyfuzzylite gives 0 above end too).
# * Divisions by zero in branches that np.where discards are silenced.


def _nan_in(x, y):
    """y, with NaN wherever x is NaN."""
    return np.where(np.isnan(x), np.nan, y)


def _at_centre(x, c, w, y):
    """y, except 1 at x == c when the width w is 0 (the degenerate limit)."""
    if w == 0:
        return np.where(x == c, 1.0, y)
    return y


def _fn(name):
    """Register `f` as the evaluator of kind `name`, with NaN propagation and
    floating-point warnings silenced around it."""
    def deco(f):
        def fn(x, *params):
            x = np.asarray(x, dtype=float)
            params = [np.float64(p) for p in params]  # x / 0 is inf, not an exception
            with np.errstate(all="ignore"):
                return _nan_in(x, np.asarray(f(x, *params), dtype=float))
        fn.__name__ = fn.__qualname__ = f"{name}_membership"
        fn.__doc__ = f.__doc__
        _register(name)(fn)
        return fn
    return deco


@_fn("gauss")
def _gauss(x, c, w):
    """exp(-(x - c)^2 / w^2): the paper's Gaussian."""
    return _at_centre(x, c, w, np.exp(-np.square((x - c) / w)))  # scaled: no under/overflow


@_fn("gaussian")
def _gaussian(x, m, sd):
    """exp(-(x - m)^2 / (2 sd^2)) (fuzzylite Gaussian)."""
    return _at_centre(x, m, sd, np.exp(-0.5 * np.square((x - m) / sd)))


@_fn("gaussian_product")
def _gaussian_product(x, ma, sa, mb, sb):
    """Gaussian(ma, sa) left of ma, 1 between ma and mb, Gaussian(mb, sb) right of mb."""
    a = np.where(x < ma, _gaussian(x, ma, sa), 1.0)
    b = np.where(x > mb, _gaussian(x, mb, sb), 1.0)
    return a * b


@_fn("triangle")
def _triangle(x, a, b, c):
    """0 outside [a, c], 1 at b, linear in between (a == b or b == c: a vertical side)."""
    inf = np.inf
    return np.where(
        (x < a) | (x > c), 0.0,
        np.where((x == b) | ((a == -inf) & (x < b)) | ((c == inf) & (x > b)), 1.0,
                 np.where(x < b, (x - a) / (b - a), (c - x) / (c - b))))


@_fn("trapezoid")
def _trapezoid(x, a, b, c, d):
    """0 outside [a, d], 1 on [b, c], linear on the sides."""
    inf = np.inf
    return np.where(
        (x < a) | (x > d), 0.0,
        np.where(((b <= x) & (x <= c)) | ((a == -inf) & (x < b)) | ((d == inf) & (x > c)), 1.0,
                 np.where(x < b, (x - a) / (b - a), (d - x) / (d - c))))


@_fn("bell")
def _bell(x, c, w, s):
    """1 / (1 + |(x - c) / w|^(2 s))."""
    return _at_centre(x, c, w, 1.0 / (1.0 + np.power(np.abs((x - c) / w), 2.0 * s)))


def _sig(x, i, s):
    return 1.0 / (1.0 + np.exp(-s * (x - i)))


@_fn("sigmoid")
def _sigmoid(x, i, s):
    """1 / (1 + exp(-s (x - i)))."""
    return _sig(x, i, s)


@_fn("sigmoid_difference")
def _sigmoid_difference(x, left, rising, falling, right):
    """|sigmoid(left, rising) - sigmoid(right, falling)|."""
    return np.abs(_sig(x, left, rising) - _sig(x, right, falling))


@_fn("sigmoid_product")
def _sigmoid_product(x, left, rising, falling, right):
    """sigmoid(left, rising) * sigmoid(right, falling)."""
    return _sig(x, left, rising) * _sig(x, right, falling)


@_fn("ramp")
def _ramp(x, s, e):
    """0 up to start, 1 from end, linear between; start == end: 0 (C++ fuzzylite)."""
    if s == e:
        return np.zeros_like(x)
    if s < e:
        return np.where(x <= s, 0.0, np.where(x >= e, 1.0, (x - s) / (e - s)))
    return np.where(x >= s, 0.0, np.where(x <= e, 1.0, (s - x) / (s - e)))


@_fn("rectangle")
def _rectangle(x, s, e):
    """1 on [min(s, e), max(s, e)], else 0."""
    lo, hi = min(s, e), max(s, e)
    return ((lo <= x) & (x <= hi)).astype(float)


@_fn("sshape")
def _sshape(x, s, e):
    """0 up to s, 2((x-s)/(e-s))^2 to the midpoint, 1 - 2((x-e)/(e-s))^2 to e, then 1."""
    return np.where(x <= s, 0.0,
                    np.where(x <= 0.5 * (s + e), 2.0 * np.square((x - s) / (e - s)),
                             np.where(x < e, 1.0 - 2.0 * np.square((x - e) / (e - s)), 1.0)))


@_fn("zshape")
def _zshape(x, s, e):
    """1 up to s, 1 - 2((x-s)/(e-s))^2 to the midpoint, 2((x-e)/(e-s))^2 to e, then 0."""
    return np.where(x <= s, 1.0,
                    np.where(x < 0.5 * (s + e), 1.0 - 2.0 * np.square((x - s) / (e - s)),
                             np.where(x < e, 2.0 * np.square((x - e) / (e - s)), 0.0)))


@_fn("pishape")
def _pishape(x, a, b, c, d):
    """sshape(a, b) * zshape(c, d)."""
    return _sshape(x, a, b) * _zshape(x, c, d)


@_fn("spike")
def _spike(x, c, w):
    """exp(-|10 (x - c) / w|)."""
    return _at_centre(x, c, w, np.exp(-np.abs(10.0 / w * (x - c))))


@_fn("cosine")
def _cosine(x, c, w):
    """0.5 (1 + cos(2 pi (x - c) / w)) on [c - w/2, c + w/2], else 0."""
    inside = (x >= c - 0.5 * w) & (x <= c + 0.5 * w) & np.isfinite(x)
    y = np.where(inside, 0.5 * (1.0 + np.cos(2.0 / w * np.pi * (x - c))), 0.0)
    return _at_centre(x, c, w, y)


@_fn("concave")
def _concave(x, i, e):
    """(e - i) / (2e - i - x) below e when i <= e; (i - e) / (i - 2e + x) above e
    when i > e; 1 elsewhere."""
    if i <= e:
        return np.where(x < e, (e - i) / (2.0 * e - i - x), 1.0)
    return np.where(x > e, (i - e) / (i - 2.0 * e + x), 1.0)


@_fn("semiellipse")
def _semiellipse(x, s, e):
    """sqrt(r^2 - (x - c)^2) / r on [s, e] (r the half width, c the middle), else 0."""
    lo, hi = min(s, e), max(s, e)
    r = 0.5 * (hi - lo)
    c = lo + r
    y = np.where((x >= lo) & (x <= hi), np.sqrt(np.maximum(0.0, r * r - np.square(x - c))) / r, 0.0)
    return _at_centre(x, c, r, y)


@_fn("arc")
def _arc(x, s, e):
    """sqrt(r^2 - (x - e)^2) / |r| between start and end (r = e - s), 0 on start's side,
    1 past end; start == end: 0 (as fuzzylite)."""
    r = e - s
    if s == e:
        return np.zeros_like(x)
    c = s + r  # fuzzylite's centre (NaN for an infinite start: then 0 or 1)
    inside = (s <= x) & (x <= c) if s < e else (c <= x) & (x <= s)
    past = x > e if s < e else x < e
    return np.where(inside, np.sqrt(np.maximum(0.0, r * r - np.square(x - c))) / abs(r),
                    np.where(past, 1.0, 0.0))


@_fn("binary")
def _binary(x, s, d):
    """1 for x >= s when d > s, for x <= s when d < s; 0 otherwise (fuzzylite Binary)."""
    return (((d > s) & (x >= s)) | ((d < s) & (x <= s))).astype(float)


@_fn("discrete")
def _discrete(x, *xy):
    """Linear interpolation through (x1, y1), (x2, y2), ... (sorted by x); the end
    values beyond the first and last points (fuzzylite Discrete, numpy.interp)."""
    px = np.asarray(xy[0::2], dtype=float)
    py = np.asarray(xy[1::2], dtype=float)
    order = np.argsort(px, kind="stable")
    return np.interp(x, px[order], py[order])


@_fn("constant")
def _constant(x, v):
    """The value v wherever x is a number (a TSK output term, not a membership)."""
    return np.full_like(x, v)


def linear_value(coefs, xs):
    """c0 + c1 x1 + ... + cn xn for a `linear(c0, c1, ..., cn)` output term.

    `xs` holds the system's inputs (derived excluded) in declaration order:
    shape (n,) for one input vector or (N, n) for a batch; the result has
    shape () or (N,). NaN inputs give NaN.
    """
    c = np.asarray([float(getattr(v, "value", v)) for v in coefs], dtype=float)
    xs = np.asarray(xs, dtype=float)
    if c.size < 1 or xs.shape[-1] != c.size - 1:
        raise ValueError(f"linear term has {c.size} coefficients; the system has "
                         f"{xs.shape[-1]} inputs, so it needs {xs.shape[-1] + 1} (c0 first)")
    with np.errstate(all="ignore"):
        return c[0] + np.sum(xs * c[1:], axis=-1)


def _linear(xs, *coefs):
    """`linear`'s fn: x is the input matrix (N, n) (or vector), not one variable."""
    return linear_value(coefs, xs)


_register("linear")(_linear)


# ---------------------------------------------------------------- Tsukamoto
#
# A Tsukamoto output's terms are monotonic; a rule of strength w concludes the
# point z where its term's membership is w (fuzzylite 8's `tsukamoto`, height 1).

MONOTONIC = frozenset({"ramp", "sigmoid", "sshape", "zshape", "concave", "arc"})


def tsukamoto(kind: str, w, args, height: float = 1.0):
    """The z with membership w (array) of a monotonic term of `kind` with `args`
    and `height` (fuzzylite's formulas with h: the membership is h times the kind's)."""
    a = [float(getattr(v, "value", v)) for v in args]
    w = np.asarray(w, dtype=float) / height  # the kind's own degree
    with np.errstate(all="ignore"):
        if kind == "ramp":
            s, e = a
            return s + (e - s) * w
        if kind == "sigmoid":
            i, s = a
            return i + np.log(1.0 / w - 1.0) / -s
        if kind == "sshape":
            s, e = a
            return np.where(w <= 0.5, s + (e - s) * np.sqrt(w / 2.0),
                            e - (e - s) * np.sqrt((1.0 - w) / 2.0))
        if kind == "zshape":
            s, e = a
            return np.where(w <= 0.5, e - (e - s) * np.sqrt(w / 2.0),
                            s + (e - s) * np.sqrt((1.0 - w) / 2.0))
        if kind == "concave":
            i, e = a
            return (i - e) / w + 2.0 * e - i
        if kind == "arc":
            s, e = a
            r = e - s
            sign = -1.0 if s < e else 1.0
            return e + sign * np.sqrt(r * r - np.square(w * r))
    raise ValueError(f"term kind '{kind}' is not monotonic: it has no Tsukamoto value")
