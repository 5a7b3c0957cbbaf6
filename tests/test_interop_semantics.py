"""fuzzylite's rule and inference semantics that `.fz` now expresses (issue 4):
hedges in Mamdani conclusions on the rule's degree (`hedges: strength`), a
TSK or Tsukamoto output's aggregation of one term's activations (its own
`aggregation:`), Tsukamoto with WeightedSum (`defuzzify: tsukamoto_sum`),
activation `none` (General, as fuzzylite reads it) and conditions on an
output concluded in a block with its own norms.

Each builds a small FLL engine, imports it, compares the reference evaluator
and the compiled kernel with pyfuzzylite's own evaluation of that FLL on a
grid of inputs, then exports it to FLL again: pyfuzzylite reading the export
and fzc importing it back give the same outputs.
"""

from __future__ import annotations

import numpy as np
import pytest

import fzc
from fzc import interop
from fzc.diff import diff_files
from fzc.errors import FzError
from fzc.format import format_text
from fzc.parse import parse

fl = pytest.importorskip("fuzzylite")

from fll_checks import two_inputs, mamdani_abc  # noqa: E402
from fll_checks import close, fuzzylite_rows, pair_grid, rule_block  # noqa: E402
from fll_checks import conforms as fll_conforms  # noqa: E402

HEAD = two_inputs('x', mid=True)


mamdani = mamdani_abc


def tsk(name: str, agg: str, defuzz: str = "WeightedAverage") -> str:
    return f"""\
OutputVariable: {name}
  enabled: true
  range: -1.000 2.000
  lock-range: false
  aggregation: {agg}
  defuzzifier: {defuzz} TakagiSugeno
  default: nan
  lock-previous: false
  term: a Constant 0.200
  term: b Linear 0.500 -0.300 0.100
  term: c Constant 0.900
"""


def tsukamoto(name: str, agg: str, defuzz: str = "WeightedAverage") -> str:
    return f"""\
OutputVariable: {name}
  enabled: true
  range: 0.000 1.000
  lock-range: false
  aggregation: {agg}
  defuzzifier: {defuzz} Tsukamoto
  default: nan
  lock-previous: false
  term: up Ramp 0.000 1.000
  term: dn Ramp 1.000 0.000
  term: s SShape 0.200 0.800
"""


block = rule_block


def grid() -> np.ndarray:
    return pair_grid(21)


def fuzzylite(text: str, X) -> np.ndarray:
    return fuzzylite_rows(text, X)


def conforms(text: str, X=None, kernel: bool = True) -> str:
    """Import `text`, check both backends (kernel=False: the reference alone) and
    the FLL round trip against pyfuzzylite (fll_checks.conforms) on X, by default
    grid(); the .fz text."""
    return fll_conforms(text, grid() if X is None else X, kernel=kernel)


# ---------------------------------------------------------------- 1. Mamdani hedges


def test_mamdani_conclusion_hedges_apply_to_the_rules_degree():
    rules = ["if x is lo then y is very a and z is c",          # z gets very too
             "if x is mid and v is hi then y is somewhat b and z is extremely b",
             "if x is hi or v is lo then y is seldom c",
             "if x is mid then y is not a and z is any c"]
    got = conforms(HEAD + mamdani("y") + mamdani("z") + block(rules))
    assert "  hedges: strength\n" in got
    assert "then y is very a, z is very c" in got
    assert "then y is somewhat b, z is extremely somewhat b" in got
    assert "then y is not a, z is any not c" in got


def test_mamdani_conclusion_hedges_with_an_activation_and_a_block_implication():
    rules = ["if x is lo then y is very a", "if x is mid then y is extremely b",
             "if x is hi then y is somewhat c and z is a"]
    text = HEAD + mamdani("y", "AlgebraicSum") + mamdani("z") + \
        block(rules, "one", "Highest 2", "AlgebraicProduct")
    got = conforms(text)
    assert "hedges: strength" in got and "activation: highest 2" in got


def test_hybrid_hedges_carry_from_a_tsk_conclusion_to_a_mamdani_one():
    rules = ["if x is lo then t is very a and y is b", "if x is hi then y is somewhat c"]
    got = conforms(HEAD + mamdani("y") + tsk("t", "none") + block(rules))
    assert "then t is very a, y is very b" in got


def test_without_the_setting_a_mamdani_hedge_is_on_the_membership():
    text = """\
system m: mamdani
  input x in [0, 1]
    lo = triangle(0, 0, 1)
  output y in [0, 1]
    a = triangle(0, 0.2, 1)
  rule: if x is lo then y is very a
"""
    X = np.linspace(0, 1, 11)[:, None]
    member = fzc.load_text(text).compile(backend="reference").batch(X)
    strength_text = text.replace("  input", "  hedges: strength\n  input")
    strength = fzc.load_text(strength_text).compile(backend="reference").batch(X)
    assert not close(member, strength)
    with pytest.raises(FzError) as e:  # FLL has only the degree's meaning
        interop.export_text(text, "fll")
    assert "the hedge 'very' in its conclusion" in str(e.value)
    assert "is very a" in interop.export_text(strength_text, "fll").text
    with pytest.raises(FzError) as e:  # FIS has no hedged conclusions
        interop.export_text(strength_text, "fis")
    change = diff_files(parse(text), parse(strength_text))
    assert [(c.kind, c.action, c.what) for c in change] == [("setting", "added", "hedges")]


def test_a_condition_on_a_hedged_conclusion_hedges_its_proposition():
    rules = ["if x is lo then y is very a", "if y is a then z is c"]
    got = conforms(HEAD + mamdani("y") + mamdani("z") + block(rules))
    assert "let y_is_a = x is very lo" in got


# ---------------------------------------------------------------- 2. TSK aggregation

SNORMS = ["Maximum", "AlgebraicSum", "BoundedSum", "DrasticSum", "EinsteinSum", "HamacherSum",
          "NilpotentMaximum", "NormalizedSum", "UnboundedSum", "none"]
REPEATED = ["if x is lo then y is a", "if v is hi then y is a",
            "if x is mid then y is very b", "if x is hi and v is lo then y is b",
            "if x is hi then y is c", "if v is lo or x is lo then y is somewhat a"]


@pytest.mark.parametrize("defuzz", ["WeightedAverage", "WeightedSum"])
@pytest.mark.parametrize("agg", SNORMS)
def test_tsk_aggregation_joins_the_activations_of_one_term(agg, defuzz):
    # the kernel: every norm under one defuzzifier (each is its own expression in
    # the generated code), the other defuzzifier (its own output code) on two
    kernel = defuzz == "WeightedAverage" or agg in ("Maximum", "none")
    got = conforms(HEAD + tsk("y", agg, defuzz) + block(REPEATED, imp="none"), kernel=kernel)
    if agg in ("none", "UnboundedSum"):  # the sum of the shares: as without one
        assert "aggregation" not in got
    else:
        assert f"    aggregation: {interop.model.SNORMS[agg]}\n" in got


@pytest.mark.parametrize("act", ["Highest 2", "First 2 0.1", "Proportional", "Threshold > 0.3"])
def test_tsk_aggregation_with_an_activation(act):
    rules = REPEATED[:4]
    text = HEAD + tsk("y", "Maximum") + block(rules[:2], imp="none") + \
        block(rules[2:] + ["if x is lo then y is b"], "two", act, "none")
    got = conforms(text)
    assert "    aggregation: max\n" in got


def test_tsk_aggregation_in_a_hybrid_engine_and_fcl_and_fis():
    text = HEAD + mamdani("m") + tsk("y", "AlgebraicSum") + \
        block(REPEATED + ["if x is lo then m is a"])
    got = conforms(text)
    assert "  output y in [-1, 2]\n    defuzzify: weighted_average\n    aggregation: probor\n" \
        in got
    fcl = interop.export_text(got.replace("resolution: 200", "resolution: 1000"), "fcl").text
    assert "ACCU : ASUM;" in fcl
    back = interop.import_text(fcl, "e.fcl").text
    assert "    aggregation: probor\n" in back
    X = grid()
    want = fzc.load_text(got.replace("resolution: 200", "resolution: 1000")).compile(
        backend="reference").batch(X)
    assert close(fzc.load_text(back).compile(backend="reference").batch(X), want)
    tsk_only = HEAD + tsk("y", "AlgebraicSum") + block(REPEATED, imp="none")
    with pytest.raises(FzError) as e:  # a FIS sugeno system sums every share
        interop.export_text(interop.import_text(tsk_only, "e.fll").text, "fis")
    assert "a FIS sugeno system sums every rule's share" in str(e.value)


def test_a_mirrors_negated_conclusions_of_one_term_are_one_share():
    text = """\
system s: tsk 0
  input x, w in [0, 1]
    lo = triangle(0, 0, 1)
    hi = triangle(0, 1, 1)
  output y
    aggregation: max
    a = constant(0.3)
  block left(p = x)
    rule: if p is lo then y is a
    rule: if p is hi then y is a
  block right = mirror left(p = w), negate y
"""
    X = grid()
    ref = fzc.load_text(text).compile(backend="reference").batch(X)
    assert close(fzc.load_text(text).compile().batch(X), ref)
    fll = interop.export_text(text, "fll").text
    assert fll.count("term: a_neg Constant") == 1
    assert close(fuzzylite(fll, X), ref)


# ---------------------------------------------------------------- 3. Tsukamoto sums

TSUKA_RULES = ["if x is lo then k is up", "if x is mid then k is very dn",
               "if x is hi and v is hi then k is s", "if v is lo then k is up"]


@pytest.mark.parametrize("agg", ["none", "Maximum", "AlgebraicSum"])
@pytest.mark.parametrize("defuzz", ["WeightedAverage", "WeightedSum"])
def test_tsukamoto_with_weighted_sum_and_aggregation(defuzz, agg):
    got = conforms(HEAD + tsukamoto("k", agg, defuzz) + block(TSUKA_RULES))
    word = "tsukamoto_sum" if defuzz == "WeightedSum" else "tsukamoto"
    assert f"  defuzzify: {word}\n" in got
    # `up` is concluded twice: a Tsukamoto point of the joined degree, even for the sum
    joined = {"none": "unbounded_sum", "Maximum": "max", "AlgebraicSum": "probor"}[agg]
    assert f"    aggregation: {joined}\n" in got


# ---------------------------------------------------------------- 4. activation none


def test_activation_none_is_general_as_fuzzylite_reads_it():
    rules = ["if x is lo then y is a", "if x is hi or v is hi then y is c"]
    text = HEAD + mamdani("y") + block(rules, "one", "none")
    eng = fl.FllImporter().from_string(text)
    with pytest.raises(ValueError, match="expected an activation method"):
        eng.process()  # pyfuzzylite cannot; fuzzylite (C++) activates with General
    imported = interop.import_text(text, "e.fll")
    assert "activation" not in imported.text
    assert any("activation 'none' is read as General" in w.message
               for w in imported.warnings)
    general = text.replace("activation: none", "activation: General")
    assert imported.text == interop.import_text(general, "e.fll").text
    X = grid()
    want = fuzzylite(general, X)
    for backend in ("reference", "numba"):
        assert close(fzc.load_text(imported.text).compile(backend=backend).batch(X), want)


# ---------------------------------------------------------------- 5. conditions on outputs


def test_a_condition_on_an_output_from_a_block_with_its_own_norms_in_that_block():
    first = ["if x is lo and v is lo then z is a"]
    own = ["if x is mid and v is hi then y is b", "if y is b then z is c"]
    text = HEAD + mamdani("y") + mamdani("z") + block(first, "one") + \
        block(own, "two", conj="AlgebraicProduct")
    got = conforms(text)
    assert "rule: if (x is mid and v is hi) then z is c" in got


def test_a_condition_on_an_output_from_a_block_with_other_norms_reads_its_degree():
    # no condition rewritten says it: the output's degree itself (test_interop_conditions.py)
    text = HEAD + mamdani("y") + mamdani("z") + \
        block(["if x is lo and v is lo then z is a"], "one") + \
        block(["if x is mid and v is hi then y is b"], "two", conj="AlgebraicProduct") + \
        block(["if y is b then z is c"], "three")
    assert "rule: if y is b then z is c" in conforms(text)


def test_a_condition_on_an_output_from_a_block_with_an_activation_reads_its_degree():
    text = HEAD + mamdani("y") + mamdani("z") + \
        block(["if x is lo then y is a", "if y is a then z is c"], "one", "Highest 1")
    assert "rule: if y is a then z is c" in conforms(text)


# ---------------------------------------------------------------- the language


def test_the_new_settings_check_format_and_diff():
    text = """\
system h: mamdani
  hedges: strength
  defuzzify: tsukamoto_sum

  input x in [0, 1]
    lo = triangle(0, 0, 1)
    hi = triangle(0, 1, 1)

  output k in [0, 1]
    aggregation: max
    up = ramp(0, 1)

  output y in [0, 2]
    defuzzify: weighted_sum
    aggregation: probor
    a = constant(1)

  output m in [0, 1]
    defuzzify: centroid
    a = triangle(0, 0.5, 1)

  rule: if x is lo then k is up, y is very a, m is very a
  rule: if x is hi then k is up, y is a
"""
    assert format_text(text) == text
    m = fzc.load_text(text)
    X = np.linspace(0, 1, 41)[:, None]
    ref = m.compile(backend="reference").batch(X)
    assert close(m.compile().batch(X), ref)
    lo, hi = np.interp(X[:, 0], [0, 1], [1, 0]), np.interp(X[:, 0], [0, 1], [0, 1])
    w = np.maximum(lo, hi)  # k's one share: max of the two, its point w (ramp 0 1)
    assert close(ref[:, 0], np.where(w > 0, w * w, np.nan))
    wy = lo ** 2 + hi - lo ** 2 * hi  # y: probor of very(lo) and hi, times 1
    assert close(ref[:, 1], np.where(wy > 0, wy, np.nan))
    renamed = text.replace("tsukamoto_sum", "tsukamoto").replace("aggregation: max",
                                                                  "aggregation: min")
    with pytest.raises(FzError):
        fzc.load_text(renamed)
    got = {(c.kind, c.action, c.what) for c in diff_files(
        parse(text), parse(text.replace("aggregation: probor", "aggregation: max")))}
    assert got and all(k == "setting" for k, _, _ in got)


KERNEL_CASES = {
    "hybrid": """\
system g: mamdani
  hedges: strength
  input a, b in [0, 1]
    lo = triangle(0, 0, 1)
    hi = triangle(0, 1, 1)
    mid = triangle(0, 0.5, 1)
  output m in [0, 1]
    s = triangle(0, 0.25, 0.5)
    t = triangle(0.3, 0.6, 1)
  output y in [0, 1]
    defuzzify: weighted_average
    aggregation: probor
    one = constant(1)
    two = linear(0.2, 0.5, -0.1)
  output k in [0, 1]
    defuzzify: tsukamoto_sum
    aggregation: max
    up = ramp(0, 1)
    dn = ramp(1, 0)
  output q in [0, 1]
    defuzzify: tsukamoto_sum
    up = 0.8*sshape(0.1, 0.9)
  rule: if a is lo then y is one, k is up, m is very s, q is up
  rule: if a is hi and b is mid then y is very one, k is up, q is somewhat up, m is t
  rule: if a is mid then y is two, k is dn, m is extremely s with 0.7
  rule: if a is mid or b is lo then y = 0.3
  block x
    activation: highest 2
    rule: if a is hi then y is one, k is dn, m is seldom t
    rule: if b is mid then y is one, k is dn, m is very t
    rule: if b is hi then y is two, m is s
""",
    "mirror": """\
system s: tsk 1
  input x, w in [0, 1]
    lo = triangle(0, 0, 1)
    hi = triangle(0, 1, 1)
  output y
    defuzzify: weighted_sum
    aggregation: einstein_sum
    a = linear(0.3, 1, -0.5)
    c = constant(0.7)
  block left(p = x)
    rule: if p is lo then y is a
    rule: if p is hi then y is very a
    rule: if p is hi or w is lo then y is c with 0.5
  block right = mirror left(p = w), negate y
""",
}


@pytest.mark.parametrize("name", sorted(KERNEL_CASES))
def test_the_compiled_kernel_matches_the_reference(name):
    from test_differential import check_module
    m = fzc.load_text(KERNEL_CASES[name], f"{name}.fz")
    check_module(m, np.random.default_rng(11), n=300, thetas=2, population=name == "mirror")


def test_a_condition_on_an_output_from_several_rules_of_a_block_with_its_own_norms():
    first = ["if x is lo and v is lo then z is a"]
    own = ["if x is mid and v is hi then y is b", "if x is hi and v is lo then y is b",
           "if y is b and v is hi then z is c"]
    text = HEAD + mamdani("y") + mamdani("z") + block(first, "one") + \
        block(own, "two", conj="AlgebraicProduct")
    got = conforms(text)
    assert "rule: if ((x is mid and v is hi) or (x is hi and v is lo)) and v is hi then z is c" \
        in got
    # no rule uses `or`: the system's is free to be y's aggregation
    other = text.replace("aggregation: Maximum", "aggregation: AlgebraicSum", 1)
    assert "  or: probor\n" in conforms(other)
    used = other.replace("if x is lo and v is lo then z is a", "if x is lo or v is lo then z is a")
    # the system's `or` (max) is used, not probor: the degree itself
    assert "rule: if y is b and v is hi then z is c" in conforms(used)
    # a block whose own `or` is the aggregation joins them inline with it
    own_or = used.replace("if x is hi and v is lo then y is b", "if x is hi or v is lo then y is b")
    own_or = own_or.replace("conjunction: AlgebraicProduct\n  disjunction: Maximum",
                            "conjunction: AlgebraicProduct\n  disjunction: AlgebraicSum")
    got = conforms(own_or)
    assert "  block two\n    or: probor\n" in got
    assert "rule: if ((x is mid and v is hi) or (x is hi or v is lo)) and v is hi then" in got
