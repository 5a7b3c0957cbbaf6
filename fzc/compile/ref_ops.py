"""The numeric building blocks of the reference evaluator, in plain numpy.

Norms, hedges, the functions of derived inputs and the Mamdani defuzzifiers,
each written as the formula in docs/semantics.md and nothing cleverer, so the
reference can be read against the spec line by line.

NaN: every norm and hedge returns NaN where an operand is NaN. IEEE arithmetic
does that by itself for most formulas, but not for the ones with a comparison
(drastic, nilpotent, hamacher: `NaN == 1` is false, so `drastic_product(NaN,
0.3)` would be 0); the spec wants "any rule that reads a NaN input fires NaN",
so `_nan2` forces it. `any` of NaN is NaN for the same reason.
"""

from __future__ import annotations

import numpy as np


def _nan2(a, b, y):
    """y, with NaN wherever a or b is NaN."""
    return np.where(np.isnan(a) | np.isnan(b), np.nan, y)


# ---------------------------------------------------------------- t-norms (and)

def _product(a, b):
    return a * b


def _min(a, b):
    return np.minimum(a, b)


def _bounded_difference(a, b):
    return np.maximum(0.0, a + b - 1.0)


def _drastic_product(a, b):
    return _nan2(a, b, np.where(a == 1.0, b, np.where(b == 1.0, a, 0.0)))


def _einstein_product(a, b):
    return a * b / (2.0 - (a + b - a * b))


def _hamacher_product(a, b):
    return _nan2(a, b, np.where(a + b == 0.0, 0.0, a * b / (a + b - a * b)))


def _nilpotent_min(a, b):
    return _nan2(a, b, np.where(a + b > 1.0, np.minimum(a, b), 0.0))


AND_NORMS = {
    "product": _product,
    "min": _min,
    "bounded_difference": _bounded_difference,
    "drastic_product": _drastic_product,
    "einstein_product": _einstein_product,
    "hamacher_product": _hamacher_product,
    "nilpotent_min": _nilpotent_min,
}


# ---------------------------------------------------------------- s-norms (or)

def _max(a, b):
    return np.maximum(a, b)


def _probor(a, b):
    return a + b - a * b


def _bounded_sum(a, b):
    return np.minimum(1.0, a + b)


def _drastic_sum(a, b):
    return _nan2(a, b, np.where(a == 0.0, b, np.where(b == 0.0, a, 1.0)))


def _einstein_sum(a, b):
    return (a + b) / (1.0 + a * b)


def _hamacher_sum(a, b):
    ab = a * b
    return _nan2(a, b, np.where(ab == 1.0, 1.0, (a + b - 2.0 * ab) / (1.0 - ab)))


def _nilpotent_max(a, b):
    return _nan2(a, b, np.where(a + b < 1.0, np.maximum(a, b), 1.0))


def _normalized_sum(a, b):
    # fuzzylite 8's NormalizedSum: (a + b) / max(1, a + b)
    return (a + b) / np.maximum(1.0, a + b)


def _unbounded_sum(a, b):
    return a + b


OR_NORMS = {
    "max": _max,
    "probor": _probor,
    "bounded_sum": _bounded_sum,
    "drastic_sum": _drastic_sum,
    "einstein_sum": _einstein_sum,
    "hamacher_sum": _hamacher_sum,
    "nilpotent_max": _nilpotent_max,
    "normalized_sum": _normalized_sum,
    "unbounded_sum": _unbounded_sum,
}


def fold(norm, values):
    """norm folded left over a non-empty sequence: norm(norm(v0, v1), v2) ..."""
    values = list(values)
    acc = values[0]
    for v in values[1:]:
        acc = norm(acc, v)
    return acc


# ---------------------------------------------------------------- hedges

def _extremely(m):
    return np.where(m <= 0.5, 2.0 * m * m, 1.0 - 2.0 * (1.0 - m) ** 2)


def _seldom(m):
    return np.where(m <= 0.5, np.sqrt(m / 2.0), 1.0 - np.sqrt((1.0 - m) / 2.0))


HEDGES = {
    "not": lambda m: 1.0 - m,
    "very": lambda m: m * m,
    "somewhat": np.sqrt,
    "extremely": _extremely,
    "seldom": _seldom,
    "any": lambda m: np.where(np.isnan(m), np.nan, 1.0),
}


def apply_hedges(hedges, m):
    """Hedges as written (`very not T` is ("very", "not")) applied right to left:
    the one nearest the term first."""
    for h in reversed(hedges):
        m = HEDGES[h](m)
    return m


# ---------------------------------------------------------------- functions

def _clip(x, lo, hi):
    return np.minimum(np.maximum(x, lo), hi)


# name -> (function, number of arguments or None for one or more)
FUNCTIONS = {
    "abs": (np.abs, 1),
    "min": (lambda *a: fold(np.minimum, a), None),
    "max": (lambda *a: fold(np.maximum, a), None),
    "sqrt": (np.sqrt, 1),
    "exp": (np.exp, 1),
    "log": (np.log, 1),
    "sin": (np.sin, 1),
    "cos": (np.cos, 1),
    "tan": (np.tan, 1),
    "atan2": (np.arctan2, 2),
    "pow": (np.power, 2),
    "clip": (_clip, 3),
    # fuzzylite's (for formula terms, and derived inputs alike)
    "lt": (lambda a, b: np.where(a < b, 1.0, 0.0), 2),
    "le": (lambda a, b: np.where(a <= b, 1.0, 0.0), 2),
    "gt": (lambda a, b: np.where(a > b, 1.0, 0.0), 2),
    "ge": (lambda a, b: np.where(a >= b, 1.0, 0.0), 2),
    "eq": (lambda a, b: np.where(a == b, 1.0, 0.0), 2),
    "neq": (lambda a, b: np.where(a != b, 1.0, 0.0), 2),
    "floor": (np.floor, 1),
    "ceil": (np.ceil, 1),
    "acos": (np.arccos, 1),
    "asin": (np.arcsin, 1),
    "atan": (np.arctan, 1),
    "sinh": (np.sinh, 1),
    "cosh": (np.cosh, 1),
    "tanh": (np.tanh, 1),
    "log10": (np.log10, 1),
    "round": (np.round, 1),  # half to even, as numpy (fuzzylite's round)
    "log1p": (np.log1p, 1),
    "acosh": (np.arccosh, 1),
    "asinh": (np.arcsinh, 1),
    "atanh": (np.arctanh, 1),
    "fmod": (np.fmod, 2),  # the sign of the dividend (C's fmod)
    "mod": (np.remainder, 2),  # the sign of the divisor (fuzzylite's %)
    # fuzzylite's logical operators: 1 or 0, any number but 0 true (NaN too)
    "logical_and": (lambda a, b: np.where((a != 0) & (b != 0), 1.0, 0.0), 2),
    "logical_or": (lambda a, b: np.where((a != 0) | (b != 0), 1.0, 0.0), 2),
    "logical_not": (lambda a: np.where(a == 0, 1.0, 0.0), 1),
}


# ---------------------------------------------------------------- defuzzifiers

def _centroid(y, agg):
    return np.sum(y * agg, axis=1) / np.sum(agg, axis=1)


def _bisector(y, agg):
    """The grid point whose running area (as a fraction of the whole: the running
    sum's last, added in grid order) is nearest one half; the mean of those points
    on a tie (fuzzylite 8's Bisector)."""
    area = np.cumsum(agg, axis=1)
    frac = area / area[:, -1:]
    dist = np.abs(frac - 0.5)
    best = dist == np.min(dist, axis=1, keepdims=True)
    return np.sum(np.where(best, y, 0.0), axis=1) / np.sum(best, axis=1)


def _maxima(agg):
    return (agg > 0.0) & (agg == np.max(agg, axis=1, keepdims=True))


def _mean_of_maximum(y, agg):
    best = _maxima(agg)
    return np.sum(np.where(best, y, 0.0), axis=1) / np.sum(best, axis=1)


def _smallest_of_maximum(y, agg):
    """NaN where no point is a positive maximum (an aggregate below 0: fuzzylite's)."""
    best = _maxima(agg)
    return np.where(best.any(axis=1), np.min(np.where(best, y, np.inf), axis=1), np.nan)


def _largest_of_maximum(y, agg):
    best = _maxima(agg)
    return np.where(best.any(axis=1), np.max(np.where(best, y, -np.inf), axis=1), np.nan)


# defuzzify(y, agg): y the (R,) grid, agg the (N, R) aggregate -> (N,). Rows
# that are all zero or hold a NaN are the caller's to replace.
DEFUZZIFIERS = {
    "centroid": _centroid,
    "bisector": _bisector,
    "mean_of_maximum": _mean_of_maximum,
    "smallest_of_maximum": _smallest_of_maximum,
    "largest_of_maximum": _largest_of_maximum,
}

TSK_DEFUZZIFIERS = ("weighted_average", "weighted_sum")
