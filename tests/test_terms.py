"""Membership formulas (fzc/terms.py): hand-computed values, edges, NaN, and a
grid comparison with fuzzylite 8's term classes when pyfuzzylite is installed."""

import math

import numpy as np
import pytest

import fzc
from fzc import terms

NAN = math.nan
E = math.exp


def mu(kind, xs, *args):
    return terms.membership(kind, np.asarray(xs, dtype=float), args)


# (kind, args, [(x, expected), ...]): every value worked out by hand
CASES = [
    ("gauss", (2.0, 3.0), [(2.0, 1.0), (5.0, E(-1.0)), (-1.0, E(-1.0)), (8.0, E(-4.0))]),
    ("gauss", (0.0, 0.0), [(0.0, 1.0), (1e-9, 0.0), (-3.0, 0.0)]),          # zero width
    ("gaussian", (2.0, 3.0), [(2.0, 1.0), (5.0, E(-0.5)), (8.0, E(-2.0))]),
    ("gaussian_product", (1.0, 2.0, 4.0, 1.0),
     [(-1.0, E(-0.5)), (1.0, 1.0), (2.5, 1.0), (4.0, 1.0), (6.0, E(-2.0))]),
    ("triangle", (0.0, 2.0, 6.0),
     [(-1.0, 0.0), (0.0, 0.0), (1.0, 0.5), (2.0, 1.0), (3.0, 0.75), (6.0, 0.0), (7.0, 0.0)]),
    ("triangle", (1.0, 1.0, 3.0),                                             # a == b
     [(0.999, 0.0), (1.0, 1.0), (2.0, 0.5), (3.0, 0.0)]),
    ("triangle", (1.0, 3.0, 3.0),                                             # b == c
     [(1.0, 0.0), (2.0, 0.5), (3.0, 1.0), (3.001, 0.0)]),
    ("triangle", (2.0, 2.0, 2.0), [(1.0, 0.0), (2.0, 1.0), (3.0, 0.0)]),      # a point
    ("triangle", (-math.inf, 0.0, 1.0), [(-1e9, 1.0), (0.0, 1.0), (0.5, 0.5)]),
    ("trapezoid", (0.0, 1.0, 3.0, 5.0),
     [(-1.0, 0.0), (0.5, 0.5), (1.0, 1.0), (2.0, 1.0), (3.0, 1.0), (4.5, 0.25), (5.0, 0.0)]),
    ("trapezoid", (0.0, 0.0, 2.0, 2.0),                                       # a rectangle
     [(-0.001, 0.0), (0.0, 1.0), (2.0, 1.0), (2.001, 0.0)]),
    ("trapezoid", (0.0, 1.0, 2.0, math.inf), [(0.5, 0.5), (5.0, 1.0), (1e12, 1.0)]),
    ("bell", (0.0, 2.0, 1.0), [(0.0, 1.0), (2.0, 0.5), (-4.0, 1.0 / 5.0), (1.0, 1.0 / 1.25)]),
    ("bell", (1.0, 0.0, 1.0), [(1.0, 1.0), (1.5, 0.0)]),                      # zero width
    ("sigmoid", (1.0, 2.0), [(1.0, 0.5), (2.0, 1.0 / (1.0 + E(-2.0))), (0.0, 1.0 / (1.0 + E(2.0))),
                             (1e6, 1.0), (-1e6, 0.0)]),
    ("sigmoid", (0.0, 0.0), [(-5.0, 0.5), (0.0, 0.5), (5.0, 0.5)]),            # no slope
    ("sigmoid_difference", (0.0, 2.0, 2.0, 4.0),
     [(0.0, abs(0.5 - 1.0 / (1.0 + E(8.0)))), (2.0, abs(1.0 / (1.0 + E(-4.0)) - 1.0 / (1.0 + E(4.0)))),
      (4.0, abs(1.0 / (1.0 + E(-8.0)) - 0.5))]),
    ("sigmoid_product", (0.0, 2.0, -2.0, 4.0),
     [(0.0, 0.5 * 1.0 / (1.0 + E(-8.0))), (2.0, (1.0 / (1.0 + E(-4.0))) ** 2),
      (4.0, 1.0 / (1.0 + E(-8.0)) * 0.5)]),
    ("ramp", (1.0, 3.0), [(0.0, 0.0), (1.0, 0.0), (2.0, 0.5), (3.0, 1.0), (9.0, 1.0)]),
    ("ramp", (3.0, 1.0), [(4.0, 0.0), (3.0, 0.0), (2.5, 0.25), (1.0, 1.0), (0.0, 1.0)]),
    ("ramp", (2.0, 2.0), [(1.0, 0.0), (2.0, 0.0), (3.0, 0.0)]),                # start == end
    ("rectangle", (1.0, 3.0), [(0.999, 0.0), (1.0, 1.0), (2.0, 1.0), (3.0, 1.0), (3.001, 0.0)]),
    ("rectangle", (3.0, 1.0), [(0.0, 0.0), (2.0, 1.0), (3.0, 1.0)]),           # reversed
    ("sshape", (0.0, 4.0), [(-1.0, 0.0), (0.0, 0.0), (1.0, 2.0 / 16.0), (2.0, 0.5),
                            (3.0, 1.0 - 2.0 / 16.0), (4.0, 1.0), (5.0, 1.0)]),
    ("sshape", (2.0, 2.0), [(1.0, 0.0), (2.0, 0.0), (2.001, 1.0)]),            # a step
    ("zshape", (0.0, 4.0), [(-1.0, 1.0), (0.0, 1.0), (1.0, 1.0 - 2.0 / 16.0), (2.0, 0.5),
                            (3.0, 2.0 / 16.0), (4.0, 0.0), (5.0, 0.0)]),
    ("zshape", (2.0, 2.0), [(2.0, 1.0), (2.001, 0.0)]),
    ("pishape", (0.0, 2.0, 4.0, 8.0),
     [(0.0, 0.0), (1.0, 0.5), (2.0, 1.0), (3.0, 1.0), (4.0, 1.0), (6.0, 0.5), (7.0, 2.0 / 16.0),
      (8.0, 0.0)]),
    ("spike", (0.0, 10.0), [(0.0, 1.0), (1.0, E(-1.0)), (-2.0, E(-2.0))]),
    ("spike", (0.0, 0.0), [(0.0, 1.0), (0.5, 0.0)]),                          # zero width
    ("cosine", (0.0, 4.0), [(0.0, 1.0), (1.0, 0.5), (-1.0, 0.5), (2.0, 0.0), (2.001, 0.0),
                            (-3.0, 0.0)]),
    ("cosine", (1.0, 0.0), [(1.0, 1.0), (1.1, 0.0)]),                         # zero width
    ("concave", (0.0, 4.0), [(4.0, 1.0), (5.0, 1.0), (0.0, 4.0 / 8.0), (2.0, 4.0 / 6.0),
                             (-4.0, 4.0 / 12.0)]),
    ("concave", (4.0, 0.0), [(0.0, 1.0), (-1.0, 1.0), (2.0, 4.0 / 6.0), (4.0, 4.0 / 8.0)]),
    ("concave", (2.0, 2.0), [(1.0, 0.0), (2.0, 1.0), (3.0, 1.0)]),             # i == e (C++ fl)
    ("semiellipse", (0.0, 4.0), [(-1.0, 0.0), (0.0, 0.0), (2.0, 1.0), (1.0, math.sqrt(3.0) / 2.0),
                                 (4.0, 0.0), (4.5, 0.0)]),
    ("semiellipse", (3.0, 3.0), [(3.0, 1.0), (3.1, 0.0)]),                    # a point
    ("arc", (0.0, 2.0), [(-1.0, 0.0), (0.0, 0.0), (1.0, math.sqrt(3.0) / 2.0), (2.0, 1.0),
                         (3.0, 1.0)]),
    ("arc", (2.0, 0.0), [(3.0, 0.0), (2.0, 0.0), (1.0, math.sqrt(3.0) / 2.0), (0.0, 1.0),
                         (-1.0, 1.0)]),
    ("arc", (1.0, 1.0), [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]),                 # start == end
    ("binary", (1.0, math.inf), [(0.0, 0.0), (1.0, 1.0), (5.0, 1.0)]),
    ("binary", (1.0, -math.inf), [(0.0, 1.0), (1.0, 1.0), (5.0, 0.0)]),
    ("binary", (1.0, 0.0), [(0.0, 1.0), (2.0, 0.0)]),                         # direction < start
    ("binary", (1.0, 1.0), [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]),              # direction == start
    ("discrete", (0.0, 0.0, 1.0, 1.0, 3.0, 0.0),
     [(-1.0, 0.0), (0.0, 0.0), (0.5, 0.5), (1.0, 1.0), (2.0, 0.5), (3.0, 0.0), (4.0, 0.0)]),
    ("discrete", (3.0, 0.2, 1.0, 0.6),                                        # unsorted points
     [(0.0, 0.6), (2.0, 0.4), (5.0, 0.2)]),
    ("constant", (0.7,), [(-1.0, 0.7), (0.0, 0.7), (1e9, 0.7)]),
]


@pytest.mark.parametrize("kind,args,points", CASES,
                         ids=[f"{c[0]}{c[1]}" for c in CASES])
def test_hand_values(kind, args, points):
    xs = [p[0] for p in points]
    want = [p[1] for p in points]
    got = mu(kind, xs, *args)
    assert got.shape == (len(xs),)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)


def test_every_kind_has_a_formula_and_hand_values():
    covered = {c[0] for c in CASES} | {"linear"}
    assert covered == set(terms.KINDS)
    for k in terms.KINDS.values():
        assert k.fn is not None, k.name


def _some_args(kind):
    for c in CASES:
        if c[0] == kind:
            return c[1]
    raise AssertionError(kind)


@pytest.mark.parametrize("kind", sorted(set(terms.KINDS) - {"linear"}))
def test_nan_in_nan_out(kind):
    x = np.array([NAN, 0.0, NAN, 1.0])
    y = mu(kind, x, *_some_args(kind))
    assert np.isnan(y[0]) and np.isnan(y[2])
    assert not np.isnan(y[1]) and not np.isnan(y[3])


def test_nan_in_nan_out_at_degenerate_parameters():
    """A bell of slope 0 is 1/2 everywhere, a NaN input still NaN (NaN ** 0 is 1)."""
    t = ("system s: tsk 0\n  input x in [0, 1]\n    b = bell(0.5, 0.2, 0)\n  output y\n"
         "    clip: no\n  rule: if x is b then y = 1\n  rule: if not x is b then y = 0\n")
    m = fzc.load_text(t)
    for k in (m.compile(), m.compile(backend="reference")):
        assert np.isnan(k([NAN])[0]) and k([0.9])[0] == 0.5
    assert np.isnan(mu("bell", np.array([NAN]), 0.5, 0.2, 0.0)[0])


def test_gaussians_are_scaled_not_squared_first():
    """exp(-((x - c) / w)^2), not exp(-(x - c)^2 / w^2): the squares under- and
    overflow at scales a range may have (1e-200 or 1e200 m) while the ratio does not."""
    for scale in (1e-200, 1e-160, 1.0, 1e100, 1e200):
        x = np.array([0.0, 1.0, 2.0]) * scale
        np.testing.assert_allclose(mu("gauss", x, 0.0, scale), np.exp(-np.array([0, 1, 4.0])),
                                   rtol=1e-14)
        np.testing.assert_allclose(mu("gaussian", x, 0.0, scale),
                                   np.exp(-0.5 * np.array([0, 1, 4.0])), rtol=1e-14)


def test_shapes_and_scalars():
    x = np.zeros((2, 3))
    assert mu("gauss", x, 0.0, 1.0).shape == (2, 3)
    assert float(mu("triangle", 1.0, 0.0, 1.0, 2.0)) == 1.0


def test_arity_is_checked():
    with pytest.raises(ValueError):
        mu("gauss", [0.0], 1.0)
    with pytest.raises(ValueError):
        mu("discrete", [0.0], 1.0, 2.0, 3.0)


def test_linear_value():
    # c0 + c1*x1 + c2*x2 with c = (1, 2, -3)
    assert terms.linear_value([1.0, 2.0, -3.0], [4.0, 5.0]) == 1.0 + 8.0 - 15.0
    got = terms.linear_value([1.0, 2.0, -3.0], [[0.0, 0.0], [1.0, 1.0], [NAN, 0.0]])
    np.testing.assert_array_equal(got[:2], [1.0, 0.0])
    assert np.isnan(got[2])
    # the registered fn takes the input matrix
    np.testing.assert_array_equal(terms.KINDS["linear"].fn(np.array([[2.0]]), 0.5, 2.0), [4.5])
    with pytest.raises(ValueError):
        terms.linear_value([1.0, 2.0], [1.0, 2.0])


def test_param_names_roles():
    assert terms.get("discrete").param_names(4) == ("x1", "y1", "x2", "y2")
    assert terms.get("linear").param_names(3) == ("c0", "c1", "c2")
    assert terms.get("gauss").params == ("center", "width")


# ---------------------------------------------------------------- fuzzylite

# our kind -> (fuzzylite class name, argument sets to compare; fuzzylite takes
# the same parameters in the same order). `gauss` is compared with fuzzylite's
# Gaussian at sd = w / sqrt(2). Degenerate sets (where we choose a limit that
# fuzzylite leaves as NaN) are left out here; their values are tested above.
FL_TERMS = {
    "gaussian": ("Gaussian", [(2.0, 3.0), (-1.0, 0.5)]),
    "gaussian_product": ("GaussianProduct", [(1.0, 2.0, 4.0, 1.0), (3.0, 0.5, 3.0, 2.0)]),
    "triangle": ("Triangle", [(0.0, 2.0, 6.0), (1.0, 1.0, 3.0), (1.0, 3.0, 3.0), (-math.inf, 0.0, 1.0)]),
    "trapezoid": ("Trapezoid", [(0.0, 1.0, 3.0, 5.0), (0.0, 0.0, 2.0, 2.0), (-1.0, 0.0, 2.0, math.inf)]),
    "bell": ("Bell", [(0.0, 2.0, 1.0), (3.0, 1.5, 2.5)]),
    "sigmoid": ("Sigmoid", [(1.0, 2.0), (0.0, -4.0)]),
    "sigmoid_difference": ("SigmoidDifference", [(0.0, 2.0, 2.0, 4.0)]),
    "sigmoid_product": ("SigmoidProduct", [(0.0, 2.0, -2.0, 4.0)]),
    "ramp": ("Ramp", [(1.0, 3.0), (3.0, 1.0)]),
    "rectangle": ("Rectangle", [(1.0, 3.0), (3.0, 1.0)]),
    "sshape": ("SShape", [(0.0, 4.0), (-2.0, 3.0)]),
    "zshape": ("ZShape", [(0.0, 4.0), (-2.0, 3.0)]),
    "pishape": ("PiShape", [(0.0, 2.0, 4.0, 8.0), (-4.0, 0.0, 0.0, 3.0)]),
    "spike": ("Spike", [(0.0, 10.0), (2.0, 3.0)]),
    "cosine": ("Cosine", [(0.0, 4.0), (1.0, 7.0)]),
    "concave": ("Concave", [(0.0, 4.0), (4.0, 0.0)]),
    "semiellipse": ("SemiEllipse", [(0.0, 4.0), (4.0, -2.0)]),
    "arc": ("Arc", [(0.0, 4.0), (4.0, -2.0), (0.333, 1.0)]),
    "binary": ("Binary", [(1.0, math.inf), (1.0, -math.inf), (1.0, 0.0), (1.0, 5.0)]),
}


def test_fuzzylite_table_covers_every_shared_kind():
    ours_only = {"gauss", "discrete", "constant", "linear"}  # compared separately
    assert set(FL_TERMS) == set(terms.KINDS) - ours_only


@pytest.mark.parametrize("kind", sorted(FL_TERMS))
def test_against_fuzzylite(kind):
    fl = pytest.importorskip("fuzzylite")
    cls_name, arg_sets = FL_TERMS[kind]
    grid = np.concatenate([np.linspace(-10.0, 10.0, 2001), [NAN, -1e6, 1e6]])
    for args in arg_sets:
        term = getattr(fl, cls_name)("t", *args)
        with np.errstate(all="ignore"):  # fuzzylite's own overflow warnings
            want = np.asarray(term.membership(grid), dtype=float)
        got = mu(kind, grid, *args)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15, equal_nan=True,
                                   err_msg=f"{kind}{args}")


def test_gauss_against_fuzzylite_gaussian():
    fl = pytest.importorskip("fuzzylite")
    grid = np.linspace(-10.0, 10.0, 2001)
    for c, w in [(2.0, 3.0), (-1.0, 0.5)]:
        want = fl.Gaussian("t", c, w / math.sqrt(2.0)).membership(grid)
        np.testing.assert_allclose(mu("gauss", grid, c, w), want, rtol=1e-12, atol=1e-15)


def test_discrete_and_constant_against_fuzzylite():
    fl = pytest.importorskip("fuzzylite")
    grid = np.concatenate([np.linspace(-2.0, 5.0, 701), [NAN]])
    xy = (0.0, 0.0, 1.0, 1.0, 3.0, 0.25)
    want = fl.Discrete.create("t", list(xy)).membership(grid)
    np.testing.assert_allclose(mu("discrete", grid, *xy), want, rtol=1e-12, equal_nan=True)
    want = fl.Constant("t", 0.7).membership(grid[:-1])
    np.testing.assert_allclose(mu("constant", grid[:-1], 0.7), want)


def test_formula_terms_are_their_expression():
    """`formula(...)` (not a registered kind: an expression, not numbers): the
    expression's value of x (NaN for a NaN x), on inputs and on a Mamdani output's
    grid; reference and kernel alike."""
    assert terms.FORMULA not in terms.KINDS
    import fzc
    text = """
system f: mamdani
  resolution: 100
  input a in [0, 2]
    up = formula(lt(x, 1)*x + ge(x, 1))
    down = formula(1 - min(x, 1))
  output y in [0, 1]
    hi = formula(x*x)
    lo = ramp(1, 0)
  rule: if a is up then y is hi
  rule: if a is down then y is lo
"""
    X = np.array([[0.0], [0.25], [0.5], [1.0], [1.5], [NAN]])
    ref = fzc.load_text(text).compile(backend="reference")
    k = fzc.load_text(text).compile()
    np.testing.assert_allclose(k.batch(X), ref.batch(X), rtol=1e-12, equal_nan=True)
    m = ref._ref
    b = m._variables(X)
    up = m._membership("a", next(iter(m.rules)).rule.condition, b)
    np.testing.assert_array_equal(up, [0.0, 0.25, 0.5, 1.0, 1.0, NAN])
    grid = (np.arange(100) + 0.5) / 100
    agg = np.maximum(np.minimum(0.5, grid**2), np.minimum(0.5, 1 - grid))  # a = 0.5: both 0.5
    np.testing.assert_allclose(ref.batch(np.array([[0.5]]))[0, 0],
                               np.sum(grid * agg) / np.sum(agg), rtol=1e-12)
