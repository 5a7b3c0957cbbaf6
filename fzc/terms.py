"""The registry of membership-function (term) kinds.

Each kind has named parameters, in the order they are written; each parameter
has a role that decides its default tuning bounds and what a percentage bound
means (see fzc/params.py):

  position  a point on the variable's axis (default bounds: the range)
  width     a spread along the axis (default bounds: 1%..100% of the range width)
  shape     a slope or exponent (no default bounds: write them)
  value     an output value (constant, linear coefficients; default: the output range
            for `constant`, none for the others)

`fn(x, *params)` evaluates the membership degree on a numpy array x; the
formulas follow fuzzylite 8 except `gauss`, which is the paper's
exp(-(x - c)^2 / w^2) (no factor 1/2; `gaussian` is the usual one).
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
            return tuple("position" if i % 2 == 0 else "value" for i in range(nargs))
        if self.variadic == "any":
            return ("value",) * nargs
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
    TermKind("binary", ("start", "direction"), (P, S),
             "1 for x >= start when direction > 0, for x <= start when direction < 0"),
    TermKind("discrete", (), (), "piecewise linear through the points (x1, y1), (x2, y2), ...",
             variadic="pairs"),
    TermKind("constant", ("value",), (V,), "a constant (TSK output term)"),
    TermKind("linear", (), (), "c0 + c1 x1 + ... + cn xn over the system's inputs (TSK output term)",
             variadic="any"),
]

KINDS: Dict[str, TermKind] = {k.name: k for k in _KINDS}

# kinds usable only as TSK output terms (they are not membership functions)
OUTPUT_ONLY = {"constant", "linear"}


def get(name: str) -> Optional[TermKind]:
    return KINDS.get(name)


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
    return k.fn(np.asarray(x, dtype=float), *[float(a) for a in args])
