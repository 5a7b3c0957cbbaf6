"""The formulas of the language as numba source text: terms, hedges, norms, functions.

Each template takes a `Body` (where it may bind temporaries) and the source
text of its operands, and returns the source text of its value. They follow
fzc/terms.py and fzc/compile/ref_ops.py operation for operation (same
association, same degenerate cases, NaN in gives NaN out), so compiled and
reference results differ only by rounding. All literals go through `b.c()`
so a float32 kernel stays float32.

Exponential kinds (gauss, gaussian, gaussian_product, spike, and the three
sigmoids) are split in two: `exp_argument` gives the argument of the exp,
computed before the vectorised exp pass (fzc/compile/codegen.py), and
`from_exp` turns the exp's value into the membership. `exact_membership`
evaluates any kind in one expression with math.exp, for the Mamdani grids
that are computed once per parameter vector.
"""

from __future__ import annotations

from typing import Callable, List, Sequence

# kinds whose membership is exp(-q) for a q >= 0 computed from x: a product
# (or min) of them is one exp of a sum (or max) of their q
QUADRATIC = ("gauss", "gaussian", "gaussian_product", "spike")
SIGMOIDS = ("sigmoid", "sigmoid_difference", "sigmoid_product")
EXP_KINDS = QUADRATIC + SIGMOIDS
# kinds evaluated in their own loop (the formula holds a loop)
ROW_KINDS = ("discrete",)


class Body:
    """Lines of one function body at one indentation, with fresh temporaries."""

    def __init__(self, c: Callable[[float], str], indent: str, counter: List[int]):
        self.c = c
        self.indent = indent
        self.lines: List[str] = []
        self._n = counter

    def emit(self, line: str) -> None:
        self.lines.append(self.indent + line)

    def tmp(self, expr: str, prefix: str = "t") -> str:
        self._n[0] += 1
        name = f"{prefix}{self._n[0]}"
        self.emit(f"{name} = {expr}")
        return name

    def name(self, expr: str, prefix: str = "t") -> str:
        """expr itself when it is a plain name or a number, else a temporary."""
        if expr.isidentifier() or expr.replace(".", "", 1).replace("e-", "", 1).isdigit():
            return expr
        return self.tmp(expr, prefix)


# ---------------------------------------------------------------- NaN-aware min/max

def np_min(b: Body, x: str, y: str) -> str:
    """numpy.minimum: NaN when either is NaN (x if x < y or x is NaN, else y; one
    select, prelude._nmin)."""
    return f"_nmin({x}, {y})"


def np_max(b: Body, x: str, y: str) -> str:
    return f"_nmax({x}, {y})"


def _nan2(b: Body, x: str, y: str, expr: str) -> str:
    return f"({expr} if ({x} == {x} and {y} == {y}) else {x} + {y})"


# ---------------------------------------------------------------- norms

def _and(name: str, b: Body, x: str, y: str) -> str:
    c = b.c
    x, y = b.name(x), b.name(y)
    if name == "product":
        return f"{x} * {y}"
    if name == "min":
        return np_min(b, x, y)
    if name == "bounded_difference":
        return np_max(b, c(0.0), f"{x} + {y} - {c(1.0)}")
    if name == "drastic_product":
        return _nan2(b, x, y, f"({y} if {x} == {c(1.0)} else ({x} if {y} == {c(1.0)} else {c(0.0)}))")
    if name == "einstein_product":
        return f"{x} * {y} / ({c(2.0)} - ({x} + {y} - {x} * {y}))"
    if name == "hamacher_product":
        return _nan2(b, x, y, f"({c(0.0)} if {x} + {y} == {c(0.0)} else "
                              f"{x} * {y} / ({x} + {y} - {x} * {y}))")
    if name == "nilpotent_min":
        return _nan2(b, x, y, f"(({x} if {x} < {y} else {y}) if {x} + {y} > {c(1.0)} else {c(0.0)})")
    raise KeyError(name)


def _or(name: str, b: Body, x: str, y: str) -> str:
    c = b.c
    x, y = b.name(x), b.name(y)
    if name == "max":
        return np_max(b, x, y)
    if name == "probor":
        return f"{x} + {y} - {x} * {y}"
    if name == "bounded_sum":
        return np_min(b, c(1.0), f"{x} + {y}")
    if name == "drastic_sum":
        return _nan2(b, x, y, f"({y} if {x} == {c(0.0)} else ({x} if {y} == {c(0.0)} else {c(1.0)}))")
    if name == "einstein_sum":
        return f"({x} + {y}) / ({c(1.0)} + {x} * {y})"
    if name == "hamacher_sum":
        ab = b.tmp(f"{x} * {y}")
        return _nan2(b, x, y, f"({c(1.0)} if {ab} == {c(1.0)} else "
                              f"({x} + {y} - {c(2.0)} * {ab}) / ({c(1.0)} - {ab}))")
    if name == "nilpotent_max":
        return _nan2(b, x, y, f"(({x} if {x} > {y} else {y}) if {x} + {y} < {c(1.0)} else {c(1.0)})")
    if name == "normalized_sum":
        xy = b.tmp(f"{x} + {y}")
        return f"{xy} / {np_max(b, c(1.0), xy)}"
    if name == "unbounded_sum":
        return f"{x} + {y}"
    raise KeyError(name)


def norm(kind: str, name: str, b: Body, x: str, y: str) -> str:
    """kind "and" (a t-norm, also implication) or "or" (an s-norm, also aggregation)."""
    return _and(name, b, x, y) if kind == "and" else _or(name, b, x, y)


def fold(kind: str, name: str, b: Body, values: Sequence[str]) -> str:
    """norm folded left: norm(norm(v0, v1), v2) ..."""
    acc = values[0]
    for v in values[1:]:
        acc = b.name(norm(kind, name, b, acc, v))
    return acc


# ---------------------------------------------------------------- hedges

def hedge(h: str, b: Body, m: str) -> str:
    c = b.c
    m = b.name(m)
    if h == "not":
        return f"{c(1.0)} - {m}"
    if h == "very":
        return f"{m} * {m}"
    if h == "somewhat":
        return f"math.sqrt({m})"
    if h == "extremely":
        return (f"({c(2.0)} * {m} * {m} if {m} <= {c(0.5)} else "
                f"{c(1.0)} - {c(2.0)} * (({c(1.0)} - {m}) * ({c(1.0)} - {m})))")
    if h == "seldom":
        return (f"(math.sqrt({m} / {c(2.0)}) if {m} <= {c(0.5)} else "
                f"{c(1.0)} - math.sqrt(({c(1.0)} - {m}) / {c(2.0)}))")
    if h == "any":
        return f"({c(1.0)} if {m} == {m} else {m})"
    raise KeyError(h)


def hedges(hs: Sequence[str], b: Body, m: str) -> str:
    """Hedges as written, applied right to left (the one nearest the term first)."""
    for h in reversed(hs):
        m = b.name(hedge(h, b, m))
    return m


# ---------------------------------------------------------------- derived-input functions

def call(func: str, b: Body, args: Sequence[str]) -> str:
    if func in ("min", "max"):
        f = np_min if func == "min" else np_max
        acc = args[0]
        for a in args[1:]:
            acc = b.name(f(b, acc, a))
        return acc
    if func == "clip":
        return np_min(b, np_max(b, args[0], args[1]), args[2])
    if func == "pow":
        return f"{b.name(args[0])} ** {b.name(args[1])}"
    if func == "abs":
        return f"abs({args[0]})"
    if func in _COMPARE:
        x, y = b.name(args[0]), b.name(args[1])
        return f"({b.c(1.0)} if {x} {_COMPARE[func]} {y} else {b.c(0.0)})"
    if func in ("floor", "ceil"):
        return f"np.{func}({args[0]})"
    if func in _NUMPY:
        return f"np.{_NUMPY[func]}({', '.join(args)})"
    if func in _LOGICAL:
        x = [b.name(a) for a in args]
        test = _LOGICAL[func].format(*x, zero=b.c(0.0))
        return f"({b.c(1.0)} if {test} else {b.c(0.0)})"
    return f"math.{func}({', '.join(args)})"


# functions numba computes with numpy's ufuncs (the reference's own)
_NUMPY = {"round": "rint", "fmod": "fmod", "mod": "remainder", "log1p": "log1p",
          "acosh": "arccosh", "asinh": "arcsinh", "atanh": "arctanh"}
# fuzzylite's logical operators: NaN is a number other than 0 (true)
_LOGICAL = {"logical_and": "({0} != {zero} and {1} != {zero})",
            "logical_or": "({0} != {zero} or {1} != {zero})",
            "logical_not": "{0} == {zero}"}


_COMPARE = {"lt": "<", "le": "<=", "gt": ">", "ge": ">=", "eq": "==", "neq": "!="}


# ---------------------------------------------------------------- terms

def _sq(b: Body, e: str) -> str:
    t = b.name(e)
    return f"{t} * {t}"


def _nan_in(b: Body, x: str, expr: str) -> str:
    return f"({expr} if {x} == {x} else {x})"


def _at_centre(b: Body, x: str, centre: str, width: str, expr: str) -> str:
    c = b.c
    return f"({c(1.0)} if ({width} == {c(0.0)} and {x} == {centre}) else {expr})"


def _sshape(b: Body, x: str, s: str, e: str) -> str:
    c = b.c
    t1 = b.tmp(f"({x} - {s}) / ({e} - {s})")
    t2 = b.tmp(f"({x} - {e}) / ({e} - {s})")
    return (f"({c(0.0)} if {x} <= {s} else ({c(2.0)} * ({t1} * {t1}) if {x} <= {c(0.5)} * ({s} + {e}) "
            f"else ({c(1.0)} - {c(2.0)} * ({t2} * {t2}) if {x} < {e} else {c(1.0)})))")


def _zshape(b: Body, x: str, s: str, e: str) -> str:
    c = b.c
    t1 = b.tmp(f"({x} - {s}) / ({e} - {s})")
    t2 = b.tmp(f"({x} - {e}) / ({e} - {s})")
    return (f"({c(1.0)} if {x} <= {s} else ({c(1.0)} - {c(2.0)} * ({t1} * {t1}) if "
            f"{x} < {c(0.5)} * ({s} + {e}) else ({c(2.0)} * ({t2} * {t2}) if {x} < {e} else {c(0.0)})))")


def _sig_exact(b: Body, x: str, i: str, s: str) -> str:
    c = b.c
    return f"{c(1.0)} / ({c(1.0)} + math.exp(-{s} * ({x} - {i})))"


def _gaussian_exact(b: Body, x: str, m: str, sd: str) -> str:
    c = b.c
    return _at_centre(b, x, m, sd, f"math.exp(-({_sq(b, f'{x} - {m}')}) / ({c(2.0)} * {sd} * {sd}))")


def plain_membership(kind: str, b: Body, x: str, P: Sequence[str]) -> str:
    """A non-exponential kind's membership of x (x a name; P the parameter texts)."""
    c = b.c
    inf = c(float("inf"))
    if kind == "triangle":
        a, t, r = P
        return (f"({c(0.0)} if ({x} < {a} or {x} > {r}) else ({c(1.0)} if ({x} == {t} or "
                f"({a} == -{inf} and {x} < {t}) or ({r} == {inf} and {x} > {t})) else "
                f"(({x} - {a}) / ({t} - {a}) if {x} < {t} else ({r} - {x}) / ({r} - {t}))))")
    if kind == "trapezoid":
        a, p, q, d = P
        return (f"({c(0.0)} if ({x} < {a} or {x} > {d}) else ({c(1.0)} if (({p} <= {x} and {x} <= {q}) or "
                f"({a} == -{inf} and {x} < {p}) or ({d} == {inf} and {x} > {q})) else "
                f"(({x} - {a}) / ({p} - {a}) if {x} < {p} else ({d} - {x}) / ({d} - {q}))))")
    if kind == "bell":
        m, w, s = P
        return _nan_in(b, x, _at_centre(b, x, m, w, f"{c(1.0)} / ({c(1.0)} + abs(({x} - {m}) / "
                                                    f"{w}) ** ({c(2.0)} * {s}))"))
    if kind == "ramp":
        s, e = P
        up = f"({c(0.0)} if {x} <= {s} else ({c(1.0)} if {x} >= {e} else ({x} - {s}) / ({e} - {s})))"
        down = f"({c(0.0)} if {x} >= {s} else ({c(1.0)} if {x} <= {e} else ({s} - {x}) / ({s} - {e})))"
        return _nan_in(b, x, f"({c(0.0)} if {s} == {e} else ({up} if {s} < {e} else {down}))")
    if kind == "rectangle":
        s, e = P
        return _nan_in(b, x, f"({c(1.0)} if (min({s}, {e}) <= {x} and {x} <= max({s}, {e})) "
                             f"else {c(0.0)})")
    if kind == "sshape":
        return _nan_in(b, x, _sshape(b, x, *P))
    if kind == "zshape":
        return _nan_in(b, x, _zshape(b, x, *P))
    if kind == "pishape":
        a, p, q, d = P
        return _nan_in(b, x, f"{b.name(_sshape(b, x, a, p))} * {b.name(_zshape(b, x, q, d))}")
    if kind == "cosine":
        m, w = P
        half = f"{c(0.5)} * {w}"
        inside = f"({x} >= {m} - {half} and {x} <= {m} + {half} and abs({x}) < {inf})"
        y = (f"({c(0.5)} * ({c(1.0)} + math.cos({c(2.0)} / {w} * {c(3.141592653589793)} * "
             f"({x} - {m}))) if {inside} else {c(0.0)})")
        return _nan_in(b, x, _at_centre(b, x, m, w, y))
    if kind == "concave":
        i, e = P
        return _nan_in(b, x, f"((({e} - {i}) / ({c(2.0)} * {e} - {i} - {x}) if {x} < {e} else {c(1.0)}) "
                             f"if {i} <= {e} else (({i} - {e}) / ({i} - {c(2.0)} * {e} + {x}) "
                             f"if {x} > {e} else {c(1.0)}))")
    if kind == "semiellipse":
        s, e = P
        lo = b.tmp(f"min({s}, {e})")
        hi = b.tmp(f"max({s}, {e})")
        r = b.tmp(f"{c(0.5)} * ({hi} - {lo})")
        m = b.tmp(f"{lo} + {r}")
        q = _sq(b, f"{x} - {m}")  # below: NaN stays NaN (an infinite end), as numpy's
        y = (f"(math.sqrt({np_max(b, c(0.0), f'{r} * {r} - {q}')}) / {r} "
             f"if ({x} >= {lo} and {x} <= {hi}) else {c(0.0)})")
        return _nan_in(b, x, _at_centre(b, x, m, r, y))
    if kind == "arc":
        s, e = P
        r = b.tmp(f"{e} - {s}")
        k = b.tmp(f"{s} + {r}")  # fuzzylite's centre: NaN for an infinite start
        q = _sq(b, f"{x} - {k}")
        y = (f"(math.sqrt({np_max(b, c(0.0), f'{r} * {r} - {q}')}) / abs({r}) if "
             f"(({s} <= {x} and {x} <= {k}) if {s} < {e} else ({k} <= {x} and {x} <= {s})) else "
             f"({c(1.0)} if (({x} > {e}) if {s} < {e} else ({x} < {e})) else {c(0.0)}))")
        return _nan_in(b, x, f"({c(0.0)} if {s} == {e} else {y})")
    if kind == "binary":
        s, d = P
        return _nan_in(b, x, f"({c(1.0)} if (({d} > {s} and {x} >= {s}) or ({d} < {s} and {x} <= {s})) "
                             f"else {c(0.0)})")
    raise KeyError(kind)


def exact_membership(kind: str, b: Body, x: str, P: Sequence[str]) -> str:
    """Any membership kind in one expression (exp kinds with math.exp), as terms.py has it."""
    c = b.c
    if kind == "gauss":
        m, w = P
        return _at_centre(b, x, m, w, f"math.exp(-({_sq(b, f'{x} - {m}')}) / ({w} * {w}))")
    if kind == "gaussian":
        return _gaussian_exact(b, x, *P)
    if kind == "gaussian_product":
        ma, sa, mb, sb = P
        a = b.tmp(f"({_gaussian_exact(b, x, ma, sa)} if {x} < {ma} else {c(1.0)})")
        z = b.tmp(f"({_gaussian_exact(b, x, mb, sb)} if {x} > {mb} else {c(1.0)})")
        return f"{a} * {z}"
    if kind == "spike":
        m, w = P
        return _at_centre(b, x, m, w, f"math.exp(-abs({c(10.0)} / {w} * ({x} - {m})))")
    if kind == "sigmoid":
        return _sig_exact(b, x, *P)
    if kind == "sigmoid_difference":
        left, rising, falling, right = P
        return f"abs({b.name(_sig_exact(b, x, left, rising))} - {b.name(_sig_exact(b, x, right, falling))})"
    if kind == "sigmoid_product":
        left, rising, falling, right = P
        return f"{b.name(_sig_exact(b, x, left, rising))} * {b.name(_sig_exact(b, x, right, falling))}"
    return plain_membership(kind, b, x, P)


# ---------------------------------------------------------------- the exp pass

def scale_count(kind: str) -> int:
    """How many precomputed scales (aux entries) a quadratic kind needs."""
    return 4 if kind == "gaussian_product" else 2 if kind in QUADRATIC else 0


def prep_scales(kind: str, b: Body, P: Sequence[str], big: str) -> List[str]:
    """Scales s1, s2 with q = ((x - centre) * s1 * s2)^2 (|.| for spike): s1 the
    reciprocal width, s2 = 1; for a zero width s1 = s2 = big, so q is 0 at the
    centre and past any exp underflow everywhere else, as the limit says."""
    c = b.c

    def pair(w: str, num: str) -> List[str]:  # selects, not ternaries (prelude._sel)
        wa = b.tmp(f"abs({w})")
        return [f"_sel({wa} != {c(0.0)}, {num} / {wa}, {big})",
                f"_sel({wa} != {c(0.0)}, {c(1.0)}, {big})"]

    sqrt2 = c(1.4142135623730951)
    if kind == "gauss":
        return pair(P[1], c(1.0))
    if kind == "gaussian":
        return pair(f"{P[1]} * {sqrt2}", c(1.0))
    if kind == "spike":
        return pair(P[1], c(10.0))
    if kind == "gaussian_product":
        return pair(f"{P[1]} * {sqrt2}", c(1.0)) + pair(f"{P[3]} * {sqrt2}", c(1.0))
    return []


def exp_arguments(kind: str, b: Body, x: str, P: Sequence[str], S: Sequence[str]) -> List[str]:
    """The exp arguments a kind needs: [-q] for quadratic kinds (S its scales),
    one per sigmoid for the sigmoid kinds."""
    if kind in QUADRATIC:
        return [f"-{b.name(quadratic(kind, b, x, P, S))}"]
    if kind == "sigmoid":
        return [f"-{P[1]} * ({x} - {P[0]})"]
    left, rising, falling, right = P
    return [f"-{rising} * ({x} - {left})", f"-{falling} * ({x} - {right})"]


def quadratic(kind: str, b: Body, x: str, P: Sequence[str], S: Sequence[str]) -> str:
    """q >= 0 with membership exp(-q), for the quadratic kinds."""
    c = b.c
    if kind in ("gauss", "gaussian"):
        t = b.tmp(f"({x} - {P[0]}) * {S[0]} * {S[1]}")
        return f"({t} * {t})"
    if kind == "spike":
        return f"abs(({x} - {P[0]}) * {S[0]} * {S[1]})"
    ma, _, mb, _ = P
    ta = b.tmp(f"({x} - {ma}) * {S[0]} * {S[1]}")
    tb = b.tmp(f"({x} - {mb}) * {S[2]} * {S[3]}")
    q = b.tmp(f"({ta} * {ta} if {x} < {ma} else {c(0.0)}) + ({tb} * {tb} if {x} > {mb} else {c(0.0)})")
    return _nan_in(b, x, q)


def from_exp(kind: str, b: Body, E: Sequence[str]) -> str:
    """The membership from the exp values of `exp_arguments`."""
    c = b.c
    if kind in QUADRATIC:
        return E[0]
    if kind == "sigmoid":
        return f"{c(1.0)} / ({c(1.0)} + {E[0]})"
    s1 = b.tmp(f"{c(1.0)} / ({c(1.0)} + {E[0]})")
    s2 = b.tmp(f"{c(1.0)} / ({c(1.0)} + {E[1]})")
    return f"abs({s1} - {s2})" if kind == "sigmoid_difference" else f"{s1} * {s2}"



# ---------------------------------------------------------------- Tsukamoto

def tsukamoto(kind: str, b: Body, w: str, P: Sequence[str]) -> str:
    """The point where a monotonic term's membership is w (terms.tsukamoto)."""
    c = b.c
    w = b.name(w)
    if kind == "ramp":
        s, e = P
        return f"{s} + ({e} - {s}) * {w}"
    if kind == "sigmoid":
        i, s = P
        return f"{i} + math.log({c(1.0)} / {w} - {c(1.0)}) / -{s}"
    if kind in ("sshape", "zshape"):
        s, e = P
        lo = f"{s} + ({e} - {s}) * math.sqrt({w} / {c(2.0)})" if kind == "sshape" else \
            f"{e} - ({e} - {s}) * math.sqrt({w} / {c(2.0)})"
        hi = f"{e} - ({e} - {s}) * math.sqrt(({c(1.0)} - {w}) / {c(2.0)})" if kind == "sshape" \
            else f"{s} + ({e} - {s}) * math.sqrt(({c(1.0)} - {w}) / {c(2.0)})"
        return f"(({lo}) if {w} <= {c(0.5)} else ({hi}))"
    if kind == "concave":
        i, e = P
        return f"({i} - {e}) / {w} + {c(2.0)} * {e} - {i}"
    if kind == "arc":
        s, e = P
        r = b.tmp(f"{e} - {s}")
        wr = b.tmp(f"{w} * {r}")
        return (f"{e} + ({c(-1.0)} if {s} < {e} else {c(1.0)}) * "
                f"math.sqrt({r} * {r} - {wr} * {wr})")
    raise KeyError(kind)
