"""Conditions on outputs (issue 4, "interoperability"): `y is T` in a rule's
condition, where y is a numeric output, is the degree the rules before that
rule concluded T with, as fuzzylite reads it. pyfuzzylite's
`Antecedent.activation_degree` takes `node.variable.fuzzy.activation_degree(term)`
for an output: the degrees of the activated terms of that name, joined by the
output's aggregation (none: UnboundedSum) from the first one's
(`Aggregated.grouped_terms`), 0 when none is. A term is activated when its
rule is triggered: in a General, First or Threshold block rule after rule,
each before the next one's condition is read; in a Last block from the last
rule backwards; in a Highest, Lowest or Proportional block after every rule
of the block has been read. The degree is the rule's (weight included),
hedged in place by the conclusion's hedges.

Before, import wrote such a condition as a named condition (or inline) where
that was exact and refused it elsewhere: a concluding block with an
activation, or with its own and/or read in a block with other norms, several
rules whose aggregation is not the system's `or` (item 1), a hedged
conclusion of a compound condition (item 2), conclusions with a weight,
hedges other than `not` on the condition. Each is now the output's degree,
`y is T`, and each is tested here: a small FLL engine evaluated by
pyfuzzylite row by row and by fzc's reference evaluator and compiled kernel,
then exported to FLL (pyfuzzylite reading the export, fzc importing it back).

Item 3 (section 3 below): Function formulas that read outputs, on an input (the
values of the evaluation before) and on a TakagiSugeno output (its own and
later outputs: the evaluation before's); a TSK formula reading a Mamdani output
declared before it stays refused.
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
from fll_checks import close, conforms as fll_conforms, fuzzylite_rows  # noqa: E402
from fll_checks import pair_grid, rule_block as block  # noqa: E402

HEAD = two_inputs('x', mid=True)


mamdani = mamdani_abc


def tsk(name: str, agg: str = "none") -> str:
    return f"""\
OutputVariable: {name}
  enabled: true
  range: -1.000 2.000
  lock-range: false
  aggregation: {agg}
  defuzzifier: WeightedAverage TakagiSugeno
  default: nan
  lock-previous: false
  term: a Constant 0.200
  term: b Linear 0.500 -0.300 0.100
  term: c Constant 0.900
"""


def tsukamoto(name: str, agg: str = "none") -> str:
    return f"""\
OutputVariable: {name}
  enabled: true
  range: 0.000 1.000
  lock-range: false
  aggregation: {agg}
  defuzzifier: WeightedAverage Tsukamoto
  default: nan
  lock-previous: false
  term: up Ramp 0.000 1.000
  term: dn Ramp 1.000 0.000
"""


def grid() -> np.ndarray:
    return pair_grid(13)


def conforms(text: str, X=None) -> str:
    return fll_conforms(text, grid() if X is None else X)


def rules_of(fz: str):
    return [ln.strip() for ln in fz.splitlines() if ln.strip().startswith("rule")]


# ---------------------------------------------------------------- 1. every activation

ACTIVATIONS = ["General", "First 2 0.1", "Last 2 0", "Highest 2", "Lowest 2", "Proportional",
               "Threshold >= 0.3", "Threshold < 0.6"]
CHAIN = ["if x is lo then y is a",
         "if v is hi and y is a then y is very b",   # reads a, in the same block
         "if x is hi or v is lo then y is a",
         "if y is b or x is mid then z is c",
         "if y is a then z is a with 0.7"]


@pytest.mark.parametrize("act", ACTIVATIONS)
def test_a_condition_on_an_output_concluded_in_a_block_with_an_activation(act):
    text = HEAD + mamdani("y") + mamdani("z", "AlgebraicSum") + block(CHAIN, "one", act) + \
        block(["if y is somewhat a and z is c then z is b", "if z is not a then y is c"],
              "two", conj="AlgebraicProduct")
    got = conforms(text)
    if act != "General":  # (General: `let y_is_a = x is lo`, exact, as before)
        assert "rule: if v is hi and y is a then y is very b" in got
    assert "rule: if y is somewhat a and z is c then z is b" in got


def test_last_reads_the_rules_after_it_and_highest_none_of_its_own():
    # in a Last block the first rule is read after the second is concluded; in a
    # Highest one every rule is read before any is concluded (y's degree 0)
    rules = ["if y is a then z is c", "if x is lo then y is a"]
    last = conforms(HEAD + mamdani("y") + mamdani("z") + block(rules, "one", "Last 2 0"))
    high = conforms(HEAD + mamdani("y") + mamdani("z") + block(rules, "one", "Highest 2"))
    X = grid()
    zl = fzc.load_text(last).compile().batch(X)[:, 1]
    zh = fzc.load_text(high).compile().batch(X)[:, 1]
    assert np.isnan(zh).all()  # z is never concluded with a degree above 0
    assert not np.isnan(zl[(X[:, 0] >= 0) & (X[:, 0] < 0.9)]).any()


def test_a_block_with_its_own_norms_read_in_a_block_with_other_norms():
    text = HEAD + mamdani("y") + mamdani("z") + \
        block(["if x is lo and v is lo then z is a"], "one") + \
        block(["if x is mid and v is hi then y is b", "if x is hi or v is lo then y is b"],
              "two", conj="AlgebraicProduct", disj="BoundedSum") + \
        block(["if y is b then z is c", "if y is not b and x is lo then z is b"], "three")
    got = conforms(text)
    assert "rule: if y is b then z is c" in got
    assert "rule: if y is not b and x is lo then z is b" in got


@pytest.mark.parametrize("agg", ["AlgebraicSum", "BoundedSum", "DrasticSum", "EinsteinSum",
                                 "HamacherSum", "NilpotentMaximum", "NormalizedSum",
                                 "UnboundedSum"])
def test_several_rules_whose_aggregation_is_not_the_systems_or(agg):
    # the rules use `or` (max): a named condition `... or ...` would join them by max
    text = HEAD + mamdani("y", agg) + mamdani("z") + block(
        ["if x is lo or v is lo then y is a", "if x is hi then y is a",
         "if x is mid then y is a with 0.5",
         "if y is a then z is c", "if v is hi or x is mid then z is a"])
    got = conforms(text)
    assert "rule: if y is a then z is c" in got and "let " not in got


def test_the_rewriting_is_kept_where_it_is_exact():
    rules = ["if x is lo then y is a", "if x is hi then y is a", "if y is a then z is c"]
    got = conforms(HEAD + mamdani("y") + mamdani("z") + block(rules))
    assert "let y_is_a = x is lo or x is hi" in got and "rule: if y_is_a then z is c" in got


# ---------------------------------------------------------------- 2. hedged compound conditions


def test_a_hedged_conclusion_of_a_compound_condition():
    text = HEAD + mamdani("y") + mamdani("z") + block(
        ["if x is lo and v is hi then y is very a", "if y is a then z is c",
         "if x is hi then z is a", "if x is mid or v is lo then y is somewhat b",
         "if y is not b then z is b"])
    got = conforms(text)
    assert "rule: if y is a then z is c" in got and "rule: if y is not b then z is b" in got


def test_a_hedged_tsk_conclusion_read_by_a_tsk_rule():
    text = HEAD + tsk("t") + tsk("u", "Maximum") + block(
        ["if x is lo or v is hi then t is a and u is extremely c",
         "if t is seldom a and u is c then u is b", "if u is very c then t is c"],
        conj="AlgebraicProduct", disj="AlgebraicSum")
    conforms(text)


# ---------------------------------------------------------------- the rest of what was refused


def test_weights_hedges_and_before_any_rule_concludes_it():
    text = HEAD + mamdani("y") + mamdani("z") + block(
        ["if y is c or x is hi then z is b",         # before any rule: 0
         "if x is lo then y is a with 0.6",          # a weight
         "if y is very a then z is c",               # a hedge other than not
         "if y is any and v is hi then z is a",      # any: 1
         "if v is lo then y is c"])
    got = conforms(text)
    assert "rule: if y is c or x is hi then z is b" in got
    assert "rule: if y is any a and v is hi then z is a" in got
    warned = [d.message for d in interop.import_text(text, "w.fll").warnings]
    assert ("'y is any' is written 'y is any a': the same (1) but for a NaN degree of "
            "'y is a', which .fz propagates") in warned


def test_tsk_and_tsukamoto_outputs_with_and_without_aggregation():
    text = HEAD + tsk("t") + tsk("u", "Maximum") + tsukamoto("s") + block(
        ["if x is lo then t is a", "if v is hi then t is a with 0.5",
         "if t is a and x is mid then u is c", "if t is very a or v is lo then u is c",
         "if u is c then s is up", "if x is hi then s is up", "if s is up then t is b",
         "if s is dn or u is not c then u is a"], "one", "Last 3 0")
    conforms(text)


def test_a_condition_on_an_output_in_fcl():
    fcl_out = lambda n, agg="Maximum": mamdani(n, agg).replace("Centroid 200", "Centroid 1000")  # noqa: E731
    text = HEAD + fcl_out("y", "AlgebraicSum") + fcl_out("z") + block(
        ["if x is lo or v is lo then y is a", "if x is hi then y is very a",
         "if y is a and v is hi then z is c", "if x is mid then z is a"])
    fz = conforms(text)
    want = fuzzylite_rows(text, grid())
    fcl = interop.export_text(fz, "fcl").text
    assert "y IS a AND v IS hi" in fcl
    again = interop.import_text(fcl, "e.fcl").text
    assert close(fzc.load_text(again).compile().batch(grid()), want)


# ---------------------------------------------------------------- the language

FZ = """\
system s: mamdani
  hedges: strength

  input a in [0, 1]
    lo = triangle(0, 0, 1)
    hi = triangle(0, 1, 1)

  output y in [0, 1]
    small = triangle(0, 0, 0.5)
    big = triangle(0.5, 1, 1)

  output t
    defuzzify: weighted_average
    aggregation: probor
    low = constant(0.2)
    high = linear(0.9, 0.1)

  output z in [0, 1]
    aggregation: bounded_sum
    no = triangle(0, 0, 1)
    yes = triangle(0, 1, 1)

  rule 1: if a is lo then y is small, t is very low
  rule 2: if a is hi or y is small then y is big, t is high

  block later(u = a)
    and: product
    activation: proportional
    rule 3: if y is very small and u is hi then z is yes with 0.8
    rule 4: if t is not low or y is big then z is no

  block again = mirror later(u = a)
"""


def test_the_language_checks_formats_evaluates_and_compiles():
    m = fzc.load_text(FZ)
    assert format_text(FZ) == FZ
    from test_differential import check_module
    check_module(m, np.random.default_rng(5), n=300, thetas=2)
    # a mirror's rules read the degrees its source's rules concluded, and its own
    k = m.compile(backend="reference")
    assert not np.isnan(k.batch(np.linspace(0, 1, 11)[:, None])).all()


def test_membership_hedges_conclude_the_rules_degree():
    # under `hedges: membership` a Mamdani conclusion's hedges are on T's membership:
    # the degree it concludes is the rule's (unhedged)
    text = FZ.replace("  hedges: strength\n\n", "")
    m = fzc.load_text(text)
    from test_differential import check_module
    check_module(m, np.random.default_rng(6), n=200)
    plain = text.replace("y is very small and", "y is small and")
    X = np.linspace(0, 1, 21)[:, None]
    assert not close(m.compile().batch(X), fzc.load_text(plain).compile().batch(X))


def test_the_fll_export_reads_as_fzc_computes():
    X = np.linspace(-0.1, 1.1, 25)[:, None]
    fll = interop.export_text(FZ, "fll").text
    assert "rule: if y is very small and a is hi then z is yes with 0.8" in fll
    assert close(fuzzylite_rows(fll, X), fzc.load_text(FZ).compile().batch(X))


@pytest.mark.parametrize("change, message, at", [
    (("rule 2: if a is hi or y is small", "rule 2: if a is hi or y is smal"),
     "'y' has no term 'smal'", "smal then"),
    (("  rule 1:", "  let C = y is big\n  rule 1:"), "a named condition cannot read output 'y'",
     "y is big"),
])
def test_a_bad_condition_on_an_output_is_an_error_at_its_place(change, message, at):
    text = FZ.replace(*change)
    with pytest.raises(FzError) as e:
        fzc.load_text(text, "s.fz")
    d = e.value.diagnostics[0]
    assert message in d.message
    assert str(e.value).startswith(f"s.fz:{d.line}:{d.col}: error:")
    assert text.splitlines()[d.line - 1][d.col - 1:].startswith(at)


def test_rule_order_is_meaning_when_a_condition_reads_an_output():
    swapped = FZ.replace("  rule 1: if a is lo then y is small, t is very low\n", "").replace(
        "  block later", "  rule 1: if a is lo then y is small, t is very low\n\n  block later")
    change = diff_files(parse(FZ), parse(swapped))
    assert [(c.kind, c.what, c.old, c.new) for c in change] == [
        ("rule", "order", "1, 2, 3, 4", "2, 1, 3, 4")]
    # without such a condition, moving a labelled rule is no change
    plain = FZ.replace("a is hi or y is small", "a is hi").replace(
        "y is very small and ", "").replace("t is not low or y is big", "a is lo")
    moved = plain.replace("  rule 1: if a is lo then y is small, t is very low\n", "").replace(
        "  block later", "  rule 1: if a is lo then y is small, t is very low\n\n  block later")
    assert diff_files(parse(plain), parse(moved)) == []


def test_fis_refuses_a_condition_on_an_output_and_split_rules_that_read_it():
    with pytest.raises(FzError) as e:
        interop.export_text(FZ, "fis")
    assert "its condition reads the output 'y' (a FIS rule's conditions test inputs)" \
        in str(e.value)
    # conclusions whose hedges do not nest are written as rules of their own: a
    # condition that reads the first one's term would read it after it
    text = FZ.replace("rule 2: if a is hi or y is small then y is big, t is high",
                      "rule 2: if a is hi or y is big then y is very big, t is high")
    fzc.load_text(text)
    with pytest.raises(FzError) as e:
        interop.export_text(text, "fll")
    assert "its condition reads 'y is big', which the first of them concludes" in str(e.value)


# ---------------------------------------------------------------- 3. formulas that read outputs
# pyfuzzylite's Function reads `variable.value` of every engine variable when its
# membership is asked: an input's terms are asked while the rules are read, before
# any output is defuzzified (the values of the `process()` before: NaN before the
# first), a TakagiSugeno output's when it is defuzzified, after the outputs
# declared before it (this evaluation's) and before the others (the one before's).

FB = HEAD.replace("InputVariable: x", "InputVariable: s")  # `x` is a Function's own


def held(name: str) -> str:
    return mamdani(name).replace("lock-previous: false", "lock-previous: true").replace(
        "default: nan", "default: 0.300")


def test_an_inputs_formula_reads_the_outputs_of_the_evaluation_before():
    inp = FB.replace("  term: hi Ramp 0.000 1.000\n",
                     "  term: hi Ramp 0.000 1.000\n  term: fb Function 0.5 * x + 0.4 * y\n")
    text = inp + held("y") + block(["if s is lo then y is a", "if v is fb then y is c",
                                    "if s is hi then y is b"])
    # the first row reads y's NaN (fuzzylite's value before any): there no other rule
    # fires, so both hold the default (fuzzylite takes the NaN degree as 0, .fz
    # propagates it: a warning says so); from the second row on y is a number
    X = np.vstack([[[-0.1, -0.1]], grid()])
    got = conforms(text, X)
    assert "fb = formula(0.5*x + 0.4*y)" in got
    w = interop.import_text(text, "e.fll").warnings
    assert any("reads the output 'y': its value of the evaluation before" in d.message
               for d in w)
    # k(x) carries the value from call to call; reset() forgets it
    k = fzc.load_text(got).compile()
    want = k.batch(X[:4])
    assert close(np.array([k(x) for x in X[:4]]), want)
    k.reset()
    assert close(k(X[0]), want[0])


def test_a_tsk_formula_reads_its_own_and_later_outputs_of_the_evaluation_before():
    t = tsk("t").replace("  term: c Constant 0.900\n",
                         "  term: c Function 0.3 + 0.5 * u - 0.1 * t + 0.2 * y\n")
    text = FB + t + tsk("u") + mamdani("y") + block(
        ["if s is lo then t is a", "if v is hi then t is c", "if s is hi then u is b",
         "if v is lo then u is a", "if s is mid then y is b", "if v is hi then y is c"])
    got = conforms(text)
    assert "c = formula(0.3 + 0.5*u - 0.1*t + 0.2*y)" in got


def test_a_tsk_formula_reading_a_mamdani_output_declared_before_it():
    # this evaluation's value, as fuzzylite's (tests/test_interop_rowterms.py)
    t = tsk("t").replace("  term: c Constant 0.900\n", "  term: c Function 0.3 + 0.5 * y\n")
    text = FB + mamdani("y") + t + block(["if s is lo then t is c", "if v is hi then y is c"])
    fll_conforms(text, pair_grid(7))


FORMULAS = """\
system f: mamdani
  input a in [0, 1]
    lo = triangle(0, 0, 1)
    fb = formula(0.6*x + 0.3*y + 0.1*t)
  output t
    defuzzify: weighted_average
    default: 0.1
    hold: yes
    one = formula(0.2 + 0.5*y - 0.3*u + 0.1*t)
    two = constant(0.7)
  output u
    defuzzify: weighted_sum
    default: 0.1
    hold: yes
    one = constant(0.5)
  output y in [0, 1]
    default: 0.4
    hold: yes
    small = triangle(0, 0, 0.5)
    big = triangle(0.5, 1, 1)
  rule 1: if a is lo then y is small, t is one
  rule 2: if a is fb then y is big, t is two, u is one
"""


def test_formulas_that_read_outputs_check_evaluate_and_compile():
    m = fzc.load_text(FORMULAS)
    assert format_text(FORMULAS) == FORMULAS
    from test_differential import check_module
    check_module(m, np.random.default_rng(7), n=200, thetas=2, population=True)
    # fuzzylite reads the export as fzc computes it: on the first row (a = -0.2,
    # rule 1 does not fire) rule 2 reads NaNs, 0 in fuzzylite, NaN in .fz: both
    # hold the defaults, read from the second row on
    X = np.linspace(-0.2, 1.2, 15)[:, None]
    fll = interop.export_text(FORMULAS, "fll").text
    want = fuzzylite_rows(fll, X)
    assert close(m.compile().batch(X), want)
    assert close(m.compile(backend="reference").batch(X), want)


def test_a_formula_reading_an_output_fzc_cannot_is_an_error():
    # a class output: a formula reads numbers
    text = FORMULAS.replace("0.3*y + 0.1*t)", "0.3*y + 0.1*c)") + "  output c: p | q\n"
    with pytest.raises(FzError) as e:
        fzc.load_text(text, "f.fz")
    assert "'c' is a classification output; a formula reads numbers" in str(e.value)
    # a TSK output's formula reading a Mamdani output declared before it is valid now
    # (its value of this evaluation, as fuzzylite's: tests/test_interop_rowterms.py)
    text = FORMULAS + "  output w\n    defuzzify: weighted_average\n    ok = formula(y)\n"
    fzc.load_text(text.replace("t is two, u is one", "t is two, u is one, w is ok"), "f.fz")
