"""Compiled kernels against the reference evaluator (fzc/compile/reference.py):
every rule file, hand-written systems that use every construct, and random
systems from a hypothesis strategy, on inputs in and out of range, NaN and
infinities, and under several parameter vectors (population evaluation)."""

import glob

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import fzc
from fzc.check import AND_NORMS, DEFUZZIFIERS, OR_NORMS
from fzc.compile import ref_ops, templates
from fzc.compile.kernel import load_source
from fzc.compile.reference import Reference
from fzc.params import apply

from conftest import GOLDEN, RULES
from fz_random import systems
from kernel_checks import assert_matches, probe_inputs

# the paper's controllers, and the golden files that add a Mamdani system and a
# file of two systems (the others repeat the controllers' structures)
RULE_FILES = sorted(glob.glob(str(RULES / "*.fz"))) + [
    str(GOLDEN / "parse" / "mamdani.fz"), str(GOLDEN / "parse" / "two_systems.fz")]


def check_module(m, rng, n=200, thetas=0, population=False):
    """Every system of m: batch and single calls, then `thetas` other parameter
    vectors (with_params: no new compile), through population() if asked."""
    for s in m.systems:
        k = m.compile(s.name)
        X = probe_inputs(s, rng, n, k.theta)
        ref = Reference(s)
        assert_matches(s, k.batch(X), X, ref)
        few = X[:: max(1, n // 20)]
        single = np.array([k(x) for x in few])
        assert_matches(s, single, few, ref)
        # k(x) runs its own specialised copy of the body (rowpath.py): the same bits
        assert np.array_equal(single, k.batch(few), equal_nan=True)
        if population:
            check_population(m, s, k, X[:60], rng, thetas)
        else:
            for theta in perturbed(k, rng, thetas):
                sp = apply(s, dict(zip(k.param_names, theta)))
                assert_matches(sp, k.with_params(theta).batch(X[:60]), X[:60])


def perturbed(k, rng, count):
    """Parameter vectors around k.theta (each value moved by up to 20 %)."""
    th = k.theta
    return th * (1 + rng.uniform(-0.2, 0.2, (count, th.size))) + rng.normal(0, 0.01, (count, th.size))


def check_population(m, s, k, X, rng, count):
    """Row p of population(X, Theta) is the reference under parameter vector Theta[p]."""
    Theta = perturbed(k, rng, count)
    Y = k.population(X, Theta)
    assert Y.shape == (count, X.shape[0], len(k.outputs))
    for p in range(count):
        sp = apply(s, dict(zip(k.param_names, Theta[p])))
        assert_matches(sp, Y[p], X)


@pytest.mark.parametrize("path", RULE_FILES, ids=lambda p: p.split("/")[-1])
def test_rule_files_match_the_reference(path):
    check_module(fzc.load(path), np.random.default_rng(1), n=300, thetas=2,
                 population="flc2" in path)


ALL_TERMS = """
system terms: tsk 0
  and: product
  or: max
  input x in [0, 10]
    g = gauss(5, 2)
    gn = gaussian(3, 1.5)
    gp = gaussian_product(3, 1, 6, 2)
    tri = triangle(1, 4, 8)
    trap = trapezoid(0, 2, 5, 9)
    bell = bell(5, 2, 2.5)
    sig = sigmoid(5, 1.2)
    sd = sigmoid_difference(2, 3, 2, 8)
    sp = sigmoid_product(2, 3, 2, 8)
    up = ramp(2, 7)
    down = ramp(8, 3)
    rect = rectangle(6, 2)
    s = sshape(1, 6)
    z = zshape(3, 9)
    pi = pishape(1, 3, 6, 9)
    spike = spike(5, 4)
    cos = cosine(5, 6)
    cc = concave(2, 7)
    cd = concave(8, 3)
    ell = semiellipse(2, 8)
    ar = arc(2, 7)
    al = arc(8, 3)
    bin = binary(5, 10)
    bl = binary(5, 0)
    dis = discrete(7, 0.2, 1, 0, 4, 1, 9, 0.5)
  input y in [-5, 5]
    clip: yes
    near = gauss(0, 2)
    far = triangle(2, 5, 8)
  let d in [-10, 10] = x - y
    pos = sigmoid(0, 2)
  let C = x is g and (y is near or not d is pos)
  output a in [0, 1]
    default: 0.5
    clip: no
  output b in [0, 1]
  rule 1: if x is g and y is near then a = 0.1, b = 0.9
  rule 2: if x is very gn then a = 0.2
  rule 3: if x is somewhat gp or y is far then a = 0.3
  rule 4: if x is extremely tri then a = 0.4 with 0.5
  rule 5: if x is seldom trap then b = 0.5
  rule 6: if x is any bell and not y is far then a = 0.6
  rule 7: if x is not sig then b = 0.7
  rule 8: if x is sd and x is sp then a = 0.8
  rule 9: if x is up or x is down then a = 0.9
  rule 10: if x is rect and x is s then a = 1.0
  rule 11: if x is z or x is pi then b = 1.1
  rule 12: if x is spike and y is near and d is pos then a = 1.2
  rule 13: if x is cos then a = 1.3
  rule 14: if x is cc or x is cd then a = 1.4
  rule 15: if x is ell then b = 1.5
  rule 16: if x is bin or x is bl then a = 1.6
  rule 17: if x is dis then a = 1.7
  rule 18: if C then b = 1.8
  rule 19: if not C and x is very not g then b = -0.5
  rule 20: if x is ar or x is al then a = 2.0
"""

TSK1 = """
system lin: tsk 1
  and: min
  or: probor
  defuzzify: weighted_sum
  domain dist in [0, 80] m
    near = gauss(10, 12)
    mid = spike(40, 30)
    far = gaussian(70, 15)
  input L1, L2, L3: dist
  input v in [0, 2]
    clip: yes
    slow = ramp(1, 0)
  let s in [0, 160] = L1 + L2
    clip: yes
    big = sigmoid(100, 0.1)
  output t in [-90, 90]
    default: 0
    bias = constant(5)
    lin = linear(1, 0.5, -0.25, 0.1, 2)
  output u in [-1, 1]
    clip: no
  block right(x1 = L1, x2 = L2)
    rule 1: if x1 is near and x2 is mid then t = 20 - 2*x1 + 0.5*x2, u = x1 - s
    rule 2: if x1 is far or x2 is near then t is lin with 0.8
  block left = mirror right(x1 = L3, x2 = L2), negate t
  rule 3: if s is big and v is slow then t is bias, u = 0.25
  rule 4: if L3 is mid and L3 is near and L1 is far then t = -1 + v
"""

CLASSIFY = """
system pick: classify
  and: hamacher_product
  or: einstein_sum
  aggregation: {aggregation}
  classify: {mode}
  input a in [0, 1]
    lo = triangle(0, 0, 0.6)
    hi = triangle(0.4, 1, 1)
  input b in [0, 1]
    lo = gauss(0, 0.4)
    hi = gauss(1, 0.4)
  let E = a is hi and b is hi
  output c: left | mid | right
    default: 1
  rule 1: if a is lo and b is lo then c is left
  rule 2: if E then c is right
  rule 3: if a is hi or b is lo then c is mid with 0.7
  rule 4: if not E and b is very hi then c is right
"""


def mamdani(i):
    """A Mamdani system whose norms, implication, aggregation and defuzzifier
    depend on i: i in range(5) covers every defuzzifier (every norm's formula:
    test_norms_and_hedges_are_the_reference_formulas)."""
    mfz = DEFUZZIFIERS["mamdani"]
    return f"""
system m{i}: mamdani
  and: {AND_NORMS[i % 7]}
  or: {OR_NORMS[i]}
  implication: {AND_NORMS[(i + 3) % 7]}
  aggregation: {OR_NORMS[(i + 4) % 9]}
  defuzzify: {mfz[i % 5]}
  resolution: {40 + i}
  input x in [0, 10]
    lo = trapezoid(0, 0, 2, 5)
    mid = gauss(5, 2)
    hi = sigmoid(6, 1.5)
  input y in [-1, 1]
    neg = ramp(0, -1)
    pos = gaussian_product(0.2, 0.2, 0.6, 0.3)
  output z in [0, 100]
    default: -1
    small = triangle(0, 10, 40)
    medium = trapezoid(20, 40, 60, 80)
    large = gauss(85, 10)
    top = rectangle(90, 100)
  rule 1: if x is lo and y is neg then z is small
  rule 2: if x is mid or y is pos then z is very medium with 0.8
  rule 3: if x is hi and not y is neg then z is large
  rule 4: if x is extremely hi or y is somewhat pos then z is somewhat top
  rule 5: if x is lo and x is mid then z is not small with 0.3
"""


# a hybrid: Mamdani outputs with their own settings, a TSK output (hedges in its
# conclusions weigh the rule) and a Tsukamoto output over every monotonic kind
HYBRID = """
system hy: mamdani
  and: product
  or: probor
  input service in [0, 10]
    poor = trapezoid(0, 0, 2.5, 5)
    good = 0.9*triangle(2.5, 5, 7.5)
    excellent = trapezoid(5, 7.5, 10, 10)
  output mTip in [0, 30]
    cheap = triangle(0, 5, 10)
    average = triangle(10, 15, 20)
    generous = triangle(20, 25, 30)
  output mTip2 in [0, 30]
    defuzzify: bisector
    aggregation: bounded_sum
    resolution: 300
    cheap = 0.7*triangle(0, 5, 10)
    generous = discrete(20, 0, 25, 1, 30, 0)
  output tsTip in [0, 30]
    defuzzify: weighted_sum
    cheap = constant(5)
    average = constant(15)
    top = constant(30)
  output k in [0, 1]
    defuzzify: tsukamoto
    a = 0.8*ramp(0, 0.25)
    b = sigmoid(0.5, -30)
    c = sshape(0.7, 1)
    d = zshape(0.3, 0.6)
    e = concave(0.24, 0.25)
    f = arc(0.666, 0)
  rule 1: if service is poor then mTip is cheap, mTip2 is cheap, tsTip is very cheap, k is a
  rule 2: if service is good then mTip is average, tsTip = 2 + 0.5*service, k is somewhat b
  rule 3: if service is excellent then mTip is generous, mTip2 is generous, k is c with 0.5
  rule 4: if service is good or service is excellent then k is d
  rule 5: if service is very poor then k is e
  rule 6: if service is somewhat good then k is f
  rule 7: if service is excellent then tsTip is extremely top
"""


# formula terms: of x and the inputs on inputs (and a domain, a derived input),
# of x on a Mamdani output's grid, of inputs and earlier TSK outputs on TSK ones
FORMULAS = """
system fm: mamdani
  resolution: 64
  domain d in [0, 4]
    near = formula(lt(x, 1) + ge(x, 1)*exp(1 - x))
    far = ramp(1, 3)
  input l, r: d
  input a in [-1, 1]
    pos = formula(clip(x + 0.1*l, 0, 1))
  let s in [0, 8] = l + r
    big = formula(s/8*gt(x, 2))
  output m in [0, 1]
    bump = formula(4*x*(1 - x))
    edge = ramp(0.5, 1)
  output t
    defuzzify: weighted_average
    f = formula(max(l, r, 2*l - r) + sin(a))
    one = constant(1)
  output u in [-5, 5]
    defuzzify: weighted_sum
    g = formula(t/2 - floor(a*3))
  rule: if l is near and r is far then m is bump, t is f, u is g
  rule: if a is pos or s is big then m is very edge, t is somewhat one, u is g
  rule: if not l is near then t = 0.5 + 0.25*a
"""


# `hold: yes` on TSK, Tsukamoto and Mamdani outputs (one with no rule), a formula
# reading a held output: rows depend on the rows before (docs/semantics.md)
HOLD = """
system hold: mamdani
  input u in [0, 10]
    lo = triangle(0, 2, 4)
    hi = triangle(6, 8, 10)
  input v in [-1, 1]
    neg = ramp(0, -1)
  output a in [0, 1]
    defuzzify: weighted_average
    hold: yes
    default: 0.25
    one = constant(0.8)
    lin = linear(0.1, 0.05, 0.2)
  output b
    defuzzify: weighted_sum
    f = formula(a * 2 - u)
  output m in [0, 10]
    hold: yes
    small = triangle(0, 2, 5)
  output t in [0, 1]
    defuzzify: tsukamoto
    hold: yes
    default: 2
    up = ramp(0, 1)
  output e in [0, 1]
    hold: yes
    default: 0.5
  rule: if u is lo then a is one, m is small
  rule: if u is lo and v is neg then a is lin
  rule: if u is hi and v is neg then t is up, b is f
"""


# open shoulders: infinite vertices of triangles, trapezoids and rectangles
SHOULDERS = """
system shoulders: mamdani
  input x in [0, 10]
    lo = trapezoid(-inf, -inf, 2, 4)
    lo2 = triangle(-inf, 1, 3)
    lo3 = trapezoid(-inf, 1, 2, 4)
    hi = trapezoid(6, 8, inf, inf)
    hi2 = triangle(5, 9, inf)
    mid = rectangle(-inf, 5)
    top = rectangle(7, inf)
  output y in [0, 1]
    a = trapezoid(-inf, -inf, 0.2, 0.5)
    b = trapezoid(0.5, 0.8, inf, inf)
  output t
    defuzzify: weighted_average
  rule: if x is lo or x is lo2 then y is a, t = 1
  rule: if x is lo3 and not x is mid then y is somewhat a, t = 2
  rule: if x is hi or x is hi2 or x is top then y is b, t = 3
"""


# blocks with their own norms (and, or, implication); a mirror keeps its source's,
# a named condition the system's; fusable atoms under a block's own and/or
BLOCK_NORMS = """
system bn: mamdani
  and: min
  or: max
  implication: min
  input x in [0, 10]
    lo = gauss(2, 2)
    hi = gauss(8, 2)
  input y in [0, 10]
    lo = gauss(3, 2)
    hi = triangle(4, 8, 12)
  let C = x is lo and y is hi
  output z in [0, 1]
    a = triangle(0, 0.25, 0.5)
    b = triangle(0.5, 0.75, 1)
  output t
    defuzzify: weighted_average
  block one(u = x, v = y)
    and: product
    or: probor
    implication: product
    rule: if u is lo and v is lo and u is hi then z is a, t = 1
    rule: if u is hi or v is lo or not C then z is b with 0.6
  block two
    and: einstein_product
    or: hamacher_sum
    rule: if x is lo and y is lo then z is b, t = 2
    rule: if C or x is hi and y is hi then z is a
  block three = mirror one(u = y, v = x)
  rule: if x is lo and y is lo or x is hi then z is b, t = 3
"""


# activations: each method in a block (a mirror's rules activated among themselves),
# over Mamdani, TSK (with hedged conclusions: `not` of a left-out rule is no part),
# Tsukamoto and formula outputs; and a classify system
ACTIVATIONS = """
system act: mamdani
  and: min
  input x in [0, 10]
    lo = gauss(2, 2)
    mid = triangle(2, 5, 8)
    hi = gauss(8, 2)
  input y in [0, 10]
    lo = gauss(3, 2)
    mid = triangle(3, 5, 7)
    hi = triangle(4, 8, 12)
  output z in [0, 1]
    a = triangle(0, 0.25, 0.5)
    b = triangle(0.5, 0.75, 1)
  output t
    defuzzify: weighted_average
    one = constant(1)
    two = linear(0.5, 0.1, -0.2)
  output u in [0, 1]
    defuzzify: tsukamoto
    up = ramp(0, 1)
    down = sshape(1, 0)
  block first(p = x, q = y)
    activation: first 2 0.1
    rule: if p is lo and q is lo then z is a, t is not one, u is up
    rule: if p is hi or q is lo then z is b, t is two
    rule: if p is mid then z is a, t is very two with 0.7
    rule: if q is hi or p is hi then z is b, u is down
  block high
    activation: highest 2
    rule: if x is lo then z is a, t is one, u is up
    rule: if x is mid or y is hi then z is b, t is not two
    rule: if y is lo then z is b, t = 2 * x - 1
  block low
    activation: lowest 1
    rule: if x is hi then t is one, u is down
    rule: if y is hi and x is mid then z is a, t is two
  block prop
    activation: proportional
    rule: if x is lo then z is a, t is one
    rule: if y is hi then z is b, t is somewhat two
  block thr
    activation: threshold gt 0.4
    rule: if x is hi then z is b, t is one
    rule: if y is lo then z is a, u is up
  block last = mirror first(p = y, q = x)
  rule: if x is mid and y is lo then z is b, t is two
"""
ACTIVATE_CLASSES = """
system actc: classify
  input x in [0, 10]
    lo = gauss(2, 2)
    hi = gauss(8, 2)
  output c: left | right
  block b
    activation: last 1 0.2
    rule: if x is lo then c is left
    rule: if x is hi then c is right
    rule: if not x is lo then c is left with 0.5
"""


CONSTRUCTS = {"terms": ALL_TERMS, "blocks": BLOCK_NORMS, "activations": ACTIVATIONS,
              "activate_classes": ACTIVATE_CLASSES, "hold": HOLD, "shoulders": SHOULDERS, "tsk1": TSK1, "hybrid": HYBRID, "formulas": FORMULAS,
              "winner": CLASSIFY.format(aggregation="probor", mode="winner"),
              "weighted": CLASSIFY.format(aggregation="bounded_sum", mode="weighted"),
              **{f"mamdani{i}": mamdani(i) for i in range(5)}}


ONE_BLOCK = """
system ob: mamdani
  and: {a}
  or: {o}
  implication: {i}
  input x in [0, 10]
    lo = gauss(2, 2)
    hi = gauss(8, 2)
  input y in [0, 10]
    lo = gauss(3, 2)
    hi = triangle(4, 8, 12)
  let C = x is lo and y is hi
  output z in [0, 1]
    a = triangle(0, 0.25, 0.5)
    b = triangle(0.5, 0.75, 1)
  block one
{own}    rule: if x is lo and y is lo then z is a
    rule: if x is hi or y is lo then z is b with 0.6
    rule: if {c} then z is b
"""


@pytest.mark.parametrize("backend", ["reference", "numba"])
def test_a_blocks_own_norms_are_its_rules_and_a_named_condition_keeps_the_systems(backend):
    X = np.random.default_rng(3).random((60, 2)) * 10
    own = "    and: product\n    or: probor\n    implication: product\n"

    def run(text):
        return fzc.load_text(text).compile(backend=backend).batch(X)

    # a block's own norms are the system's norms for its rules
    mine = run(ONE_BLOCK.format(a="min", o="max", i="min", own=own, c="x is hi and y is hi"))
    same = run(ONE_BLOCK.format(a="product", o="probor", i="product", own="",
                                c="x is hi and y is hi"))
    base = run(ONE_BLOCK.format(a="min", o="max", i="min", own="", c="x is hi and y is hi"))
    assert np.array_equal(mine, same) and not np.allclose(mine, base)
    # `C` (x is lo and y is hi) is evaluated with the system's and, in any block
    named = run(ONE_BLOCK.format(a="min", o="max", i="min", own=own, c="C"))
    inline = run(ONE_BLOCK.format(a="min", o="max", i="min", own=own,
                                  c="x is lo and y is hi"))
    written = run(ONE_BLOCK.format(a="min", o="max", i="min", own=own,
                                   c="x is lo and y is hi").replace(
        "    rule: if x is lo and y is hi then z is b\n",
        "  block two\n    implication: product\n    rule: if x is lo and y is hi then z is b\n"))
    assert np.array_equal(named, written) and not np.allclose(named, inline)


@pytest.mark.parametrize("name", sorted(CONSTRUCTS))
def test_every_construct_matches_the_reference(name):
    m = fzc.load_text(CONSTRUCTS[name], f"{name}.fz")
    check_module(m, np.random.default_rng(7), n=300, thetas=2,
                 population=name in ("tsk1", "hold"))


def test_held_outputs_match_the_reference_in_every_evaluation_order():
    """hold: batch (serial and over the cores: the serial pass after), k(x) call
    after call (reset() starts again), and float32."""
    m = fzc.load_text(HOLD, "hold.fz")
    s = m.system()
    rng = np.random.default_rng(11)
    X = probe_inputs(s, rng, 5000, m.compile().theta)
    k = m.compile()
    want = Reference(s).batch(X)
    assert_matches(s, k.batch(X, parallel=True), X)
    assert np.array_equal(k.batch(X, parallel=True), k.batch(X, parallel=False), equal_nan=True)
    got = np.array([k(x) for x in X[:300]])
    assert np.array_equal(got, k.batch(X[:300]), equal_nan=True)
    # held values really carry: some row differs from evaluating it alone
    alone = np.array([k.batch(x[None, :])[0] for x in X[:300]])
    assert not np.array_equal(alone, got, equal_nan=True)
    k.reset()
    assert np.array_equal(k(X[0]), alone[0], equal_nan=True)
    k32 = m.compile(dtype="float32")
    y32 = k32.batch(X[:300])
    ok = np.isclose(y32, want[:300], rtol=1e-4, atol=1e-4) | (np.isnan(y32) & np.isnan(want[:300]))
    assert ok.mean() > 0.99


def test_zero_widths_are_the_limit():
    """A zero width is 1 at the centre and 0 elsewhere, like the reference.
    (Not tested: 0 < |x - c| < 1e-154, where the reference's (x - c)^2 / 0 is
    0 / 0 = NaN and the kernel gives the limit 0.)"""
    m = fzc.load_text(ALL_TERMS)
    k = m.compile()
    th = k.theta
    for name in ("terms.x.g.width", "terms.x.gn.sd", "terms.x.spike.width", "terms.x.bell.width",
                 "terms.x.cos.width", "terms.y.near.width"):
        th[k.param_names.index(name)] = 0.0
    s = apply(m.system(), dict(zip(k.param_names, th)))
    X = np.array([[5.0, 0.0], [3.0, 0.0], [5.0 + 1e-12, 1e-100], [4.0, 1.0], [np.nan, 0.0]])
    assert_matches(s, k.with_params(th).batch(X), X)


@settings(max_examples=6, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
@given(systems())
def test_random_systems_match_the_reference(text):
    m = fzc.load_text(text, "random.fz")
    check_module(m, np.random.default_rng(3), n=150, thetas=2)


def test_float32_kernels_stay_within_their_bound():
    """float32: |y32 - y64| <= 1e-5 (|y64| + range width) for inputs in range."""
    rng = np.random.default_rng(5)
    for path in (str(RULES / "flc2.fz"), str(GOLDEN / "parse" / "mamdani.fz")):
        m = fzc.load(path)
        for s in m.systems:
            k64, k32 = m.compile(s.name), m.compile(s.name, dtype="float32")
            X = probe_inputs(s, rng, 400)[:100]  # the in-range rows
            Y32, Y64 = k32.batch(X), k64.batch(X)
            assert Y32.dtype == np.float32
            width = np.array([1.0 if o.classes else o.range.hi.value - o.range.lo.value
                              for o in s.outputs])
            assert np.all(np.isnan(Y32) == np.isnan(Y64))
            assert np.nanmax(np.abs(Y32 - Y64) / (np.abs(Y64) + width)) <= 1e-5
            assert np.allclose(k32(X[0].astype(np.float32)), Y32[0], rtol=1e-6)


def test_norms_and_hedges_are_the_reference_formulas():
    """Every norm and hedge template, on a grid of degrees with 0, 1, 1/2 and NaN,
    against ref_ops (one generated module: one compile)."""
    lines = ["import math", "import numpy as np", "from numba import njit",
             "from fzc.compile.prelude import _nmin, _nmax, _sel", ""]
    names = []
    for kind, table in (("and", ref_ops.AND_NORMS), ("or", ref_ops.OR_NORMS)):
        for name in table:
            b = templates.Body(repr, "        ", [0])
            expr = templates.norm(kind, name, b, "x", "y")
            lines += ["@njit(cache=True, error_model='numpy')", f"def {kind}_{name}(a, c, out):",
                      "    for i in range(a.shape[0]):", "        x = a[i]", "        y = c[i]"]
            lines += b.lines + [f"        out[i] = {expr}", ""]
            names.append((f"{kind}_{name}", table[name]))
    for h in ref_ops.HEDGES:
        b = templates.Body(repr, "        ", [0])
        expr = templates.hedge(h, b, "x")
        lines += ["@njit(cache=True, error_model='numpy')", f"def hedge_{h}(a, c, out):",
                  "    for i in range(a.shape[0]):", "        x = a[i]"]
        lines += b.lines + [f"        out[i] = {expr}", ""]
        names.append((f"hedge_{h}", lambda a, c, f=ref_ops.HEDGES[h]: f(a)))
    mod = load_source("\n".join(lines))
    grid = np.array([0.0, 1.0, 0.5, 0.25, 0.75, 1e-9, 1 - 1e-9, 0.3, 0.7, np.nan])
    a, c = (v.ravel() for v in np.meshgrid(grid, grid))
    rng = np.random.default_rng(0)
    a, c = np.concatenate([a, rng.random(500)]), np.concatenate([c, rng.random(500)])
    for name, want in names:
        out = np.empty_like(a)
        getattr(mod, name)(a, c, out)
        with np.errstate(all="ignore"):
            expected = want(a, c)
        assert np.allclose(out, expected, rtol=1e-15, atol=1e-15, equal_nan=True), name
