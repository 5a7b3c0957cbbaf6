"""FLL import: the reader, the mapping to .fz, and what it refuses (and where)."""

from __future__ import annotations

import numpy as np
import pytest

import fzc
from fzc import interop
from fzc.errors import FzError
from fzc.interop.fll import read_fll, write_fll
from fll_checks import fuzzylite_rows

fl = pytest.importorskip("fuzzylite")

HEAD = """\
Engine: e
InputVariable: x
  enabled: true
  range: 0.000 1.000
  lock-range: false
  term: lo Triangle 0.000 0.000 1.000
  term: hi Triangle 0.000 1.000 1.000
"""
OUT = """\
OutputVariable: y
  enabled: true
  range: 0.000 1.000
  lock-range: false
  aggregation: Maximum
  defuzzifier: Centroid 100
  default: nan
  lock-previous: false
  term: a Triangle 0.000 0.250 0.500
  term: b Triangle 0.500 0.750 1.000
"""
BLOCK = """\
RuleBlock:
  enabled: true
  conjunction: Minimum
  disjunction: Maximum
  implication: Minimum
  activation: General
  rule: if x is lo then y is a
  rule: if x is hi then y is b
"""
FLL = HEAD + OUT + BLOCK


def fz(text: str, path: str = "e.fll") -> str:
    return interop.import_text(text, path).text


def error(text: str, path: str = "e.fll") -> FzError:
    with pytest.raises(FzError) as e:
        interop.import_text(text, path)
    return e.value


def where(e: FzError, k: int = 0):
    d = e.diagnostics[k]
    return d.path, d.line, d.col


def test_a_small_engine_becomes_a_formatted_checked_system():
    text = fz(FLL)
    assert text == fzc.format.format_text(text)
    assert "system e: mamdani" in text
    assert "resolution: 100" in text
    assert "  input x in [0, 1]\n    clip: no\n    lo = triangle(0, 0, 1)" in text
    assert "    default: nan\n    clip: no" in text
    assert "  rule: if x is lo then y is a" in text
    k = fzc.load_text(text).compile(backend="reference")
    assert k.inputs == ("x",) and k.outputs == ("y",)


def test_names_that_are_fz_keywords_are_backquoted_and_kept():
    text = FLL.replace(": x", ": input").replace("if x ", "if input ").replace(": y", ": output")
    text = text.replace("then y ", "then output ")
    out = fz(text)
    assert "input `input` in [0, 1]" in out and "output `output` in [0, 1]" in out
    assert "rule: if `input` is lo then `output` is a" in out
    k = fzc.load_text(out).compile(backend="reference")
    assert k.inputs == ("input",) and k.outputs == ("output",)


def test_variables_terms_and_rules_keep_their_names_and_order():
    text = (HEAD.replace("Engine: e", "Engine: e\n  description: two inputs")
            + HEAD.split("\n", 1)[1].replace(": x", ": z") + OUT
            + BLOCK.replace("RuleBlock:", "RuleBlock: first\n  description: the first")
            + BLOCK.replace("RuleBlock:", "RuleBlock: second").replace("x is", "z is"))
    out = fz(text)
    assert out.index("input x") < out.index("input z") < out.index("output y")
    assert "  # two inputs" in out.split("\n")[1]
    assert "  # the first\n  block first\n" in out and "  block second\n" in out
    k = fzc.load_text(out).compile(backend="reference")
    assert k.inputs == ("x", "z")
    # the descriptions come back on export
    back = interop.export_text(out, "fll").text
    assert "  description: two inputs" in back and "  description: the first" in back


def test_lock_range_is_clip_and_a_locked_default_is_clipped():
    text = FLL.replace("lock-range: false", "lock-range: true").replace("default: nan",
                                                                      "default: 7")
    out = fz(text)
    assert out.count("clip: yes") == 2
    assert "default: 1" in out


def test_linear_keeps_its_constant_first_and_binary_infinity_becomes_a_side():
    text = HEAD.replace("term: hi Triangle 0.000 1.000 1.000", "term: hi Binary 0.5 inf") + """\
OutputVariable: y
  range: -10 10
  lock-range: false
  aggregation: none
  defuzzifier: WeightedAverage TakagiSugeno
  default: nan
  lock-previous: false
  term: a Linear 2 3
  term: b Linear 4
""" + BLOCK.replace("implication: Minimum", "implication: none")
    out = fz(text)
    assert "system e: tsk 1" in out
    assert "a = linear(3, 2)" in out and "b = linear(0, 4)" in out
    assert "hi = binary(0.5, 1.5)" in out
    k = fzc.load_text(out).compile(backend="reference")
    eng = fzc.interop.read_engine(text, "e.fll")
    assert eng.outputs[0].terms[0].params == [2.0, 3.0]
    assert np.isclose(k.batch(np.array([[0.25]]))[0, 0], 3 + 2 * 0.25)


def test_an_output_read_in_a_condition_becomes_a_named_condition():
    text = FLL.replace(BLOCK, "") + OUT.replace(": y", ": w") + BLOCK + """\
  rule: if y is a then w is b
  rule: if y is not b then w is a
"""
    out = fz(text)
    assert "let y_is_a = x is lo" in out
    assert "rule: if y_is_a then w is b" in out and "rule: if not y_is_b then w is a" in out


def test_an_output_concluded_by_two_rules_joins_them_by_its_aggregation():
    text = FLL.replace("if x is hi then y is b", "if x is hi then y is a") + \
        "  rule: if y is a then y is b\n"
    assert "let y_is_a = x is lo or x is hi" in fz(text)
    probor = text.replace("aggregation: Maximum", "aggregation: AlgebraicSum")
    assert "or: probor" in fz(probor)  # no rule uses `or`: it can be the aggregation
    # `or` used, max, not probor: no named condition says it, the output's degree does
    bad = probor.replace("if x is lo then y is a", "if x is lo or x is hi then y is a")
    assert "rule: if y is a then y is b" in fz(bad)


def test_settings_must_agree_only_where_they_are_used():
    two = BLOCK + BLOCK.replace("conjunction: Minimum", "conjunction: AlgebraicProduct")
    text = fz(HEAD + OUT + two)
    assert "and: min" in text and "and: product" not in text  # no rule uses `and`
    used = two.replace("if x is hi then", "if x is hi and x is lo then")
    text = fz(HEAD + OUT + used)  # the second block uses its own: a block setting
    assert "  and: min\n" in text
    assert "  block block2\n    and: product\n    rule:" in text


# two blocks with their own norms, each used (and, or, implication), TSK and Mamdani
NORM_BLOCKS = """RuleBlock: first
  enabled: true
  conjunction: Minimum
  disjunction: Maximum
  implication: Minimum
  activation: General
  rule: if x is lo and z is hi then y is a
  rule: if x is hi or z is lo then y is b
RuleBlock: second
  enabled: true
  conjunction: AlgebraicProduct
  disjunction: AlgebraicSum
  implication: AlgebraicProduct
  activation: General
  rule: if x is lo and z is lo then y is b
  rule: if x is hi or z is hi then y is a
  rule: if x is not hi and z is very lo then y is a with 0.5
RuleBlock: third
  enabled: true
  conjunction: BoundedDifference
  disjunction: BoundedSum
  implication: Minimum
  activation: General
  rule: if (x is hi and z is hi) or x is lo then y is b
"""
Z = HEAD.replace("Engine: e\n", "").replace("InputVariable: x", "InputVariable: z").replace(
    "Triangle 0.000 0.000 1.000", "Ramp 1.000 0.000")
NORM_TSK_OUT = OUT.replace("Centroid 100", "WeightedAverage TakagiSugeno").replace(
    "aggregation: Maximum", "aggregation: none").replace(
    "term: a Triangle 0.000 0.250 0.500", "term: a Constant 0.2").replace(
    "term: b Triangle 0.500 0.750 1.000", "term: b Linear 1.0 -0.5 0.3")


def _fuzzylite(text, X):
    eng = fl.FllImporter().from_string(text)
    for j, v in enumerate(eng.input_variables):
        v.value = X[:, j]
    eng.process()
    return np.column_stack([v.value for v in eng.output_variables])


@pytest.mark.parametrize("out", [OUT, NORM_TSK_OUT], ids=["mamdani", "tsk"])
def test_blocks_with_their_own_norms_give_fuzzylites_results(out):
    text = HEAD + Z + out + NORM_BLOCKS
    if out is NORM_TSK_OUT:  # no implication in a TSK engine
        text = text.replace("  implication: AlgebraicProduct\n", "  implication: none\n")
    got = fz(text)
    assert "block second\n    and: product\n    or: probor\n" in got
    assert "block third\n    and: bounded_difference\n    or: bounded_sum\n" in got
    assert ("implication: product" in got) == (out is OUT)
    rng = np.random.default_rng(4)
    X = np.vstack([rng.random((200, 2)), [[0, 0], [1, 1], [0, 1], [1, 0], [0.5, 0.5]]])
    want = _fuzzylite(text, X)
    for backend in ("reference", "numba"):
        k = fzc.load_text(got).compile(backend=backend)
        assert np.allclose(k.batch(X), want, rtol=1e-9, atol=1e-12, equal_nan=True)
    # exported to FLL (and FCL) each block says its own, and fuzzylite agrees
    fll = interop.export_text(got, "fll").text
    assert "RuleBlock: second\n  enabled: true\n  conjunction: AlgebraicProduct\n" in fll
    assert np.allclose(_fuzzylite(fll, X), want, rtol=1e-9, atol=1e-12, equal_nan=True)
    back = interop.import_text(fll, "again.fll").text
    assert back == got
    fcl = interop.export_text(got.replace("resolution: 100", "resolution: 1000"), "fcl",
                              lossy=True).text
    assert "RULEBLOCK second\n  AND : PROD;\n  OR : ASUM;\n" in fcl
    again = interop.import_text(fcl, "again.fcl").text
    assert "block second\n    and: product\n    or: probor\n" in again


def test_fis_has_one_and_method_its_blocks_must_agree():
    got = fz(HEAD + Z + OUT.replace("Centroid 100", "Centroid 1000") + NORM_BLOCKS)
    with pytest.raises(FzError) as e:
        interop.export_text(got, "fis")
    msg = str(e.value)
    assert "the conjunction AlgebraicProduct of rule block 'second', other than Minimum of " \
           "rule block 'first' (FIS has one AndMethod per file)" in msg
    line = got.splitlines().index("  block second") + 1
    assert any(d.line == line and "AndMethod" in d.message for d in e.value.diagnostics)
    lossy = interop.export_text(got, "fis", lossy=True).text
    assert "AndMethod='min'" in lossy and "OrMethod='max'" in lossy


def test_a_chained_condition_from_a_block_with_its_own_norms_reads_the_degree():
    two = BLOCK + BLOCK.replace("conjunction: Minimum", "conjunction: AlgebraicProduct")
    text = HEAD + OUT + two.replace("if x is hi then", "if x is hi and x is lo then") + \
        "  rule: if y is b then y is a\n"
    assert "rule: if y is b then y is a" in fz(text)  # test_interop_conditions.py


def test_and_with_conjunction_none_is_an_error_at_the_and():
    text = FLL.replace("conjunction: Minimum", "conjunction: none").replace(
        "if x is hi then", "if x is hi and x is lo then")
    e = error(text)
    assert where(e) == ("e.fll", 25, 20)
    assert "has conjunction: none" in e.message


@pytest.mark.parametrize("change, needle, line", [
    (("term: hi Triangle 0.000 1.000 1.000", "term: hi Function y < x"), "operator '<'", 7),
])
def test_what_fz_lacks_is_an_error_naming_it_at_its_place(change, needle, line):
    e = error(FLL.replace(*change))
    assert needle in str(e) and "cannot express this yet" in str(e)
    assert e.diagnostics[0].line == line


@pytest.mark.parametrize("text, message, line, col", [
    ("Engine: e\nInputVariable: x\n  colour: red\n", "'colour' is not a key", 3, 3),
    ("Engine: e\nInputVariable: x\n  range: 0 one\n", "expected a number", 3, 10),
    ("Engine: e\nInputVariable: x\n  lock-range: yes\n", "expected true or false", 3, 15),
    ("Engine: e\nInputVariable: x\n  term: a Blob 1 2\n", "unknown term kind 'Blob'", 3, 9),
    ("  range: 0 1\n", "before any section", 1, 3),
    ("Engine: e\nRuleBlock:\n  conjunction: Min\n", "unknown conjunction", 3, 16),
    ("Engine: e\nRuleBlock:\n  rule: if x is then y is a\n", "a term of 'x'", 3, 17),
    ("Engine: e\nRuleBlock:\n  rule: if x is a y is b\n", "expected 'then'", 3, 19),
    ("Engine: e\nOutputVariable: y\n  defuzzifier: Centroid fine\n", "resolution", 3, 16),
    ("Engine: e\nInputVariable: x\n  term: a Triangle 1 2\n", "takes 3 parameters", 3, 9),
    ("Engine: e\nInputVariable: x\n  something\n", "expected 'key: value'", 3, 3),
])
def test_a_bad_file_is_an_error_at_path_line_col(text, message, line, col):
    e = error(text, "bad.fll")
    assert message in e.message
    assert where(e) == ("bad.fll", line, col)
    assert str(e).startswith(f"bad.fll:{line}:{col}: error:")


def test_a_term_defined_twice_keeps_the_last_as_fuzzylite_does():
    text = FLL.replace("  term: b Triangle 0.500 0.750 1.000\n",
                       "  term: b Triangle 0.500 0.750 1.000\n  term: a Triangle 0 0.1 0.2\n")
    got = interop.import_text(text, "e.fll")
    assert "a = triangle(0, 0.1, 0.2)" in got.text and "0.25" not in got.text
    assert "fuzzylite uses the last definition" in got.warnings[0].message


def test_comments_are_ignored_and_names_made_identifiers_as_fuzzylite_does():
    text = FLL.replace("Engine: e", "# a comment\nEngine: e  # trailing").replace(
        "InputVariable: x", "InputVariable: x!")
    assert "input x in" in fz(text)


def test_writer_prints_what_the_reader_reads_with_exact_numbers():
    eng = read_fll(FLL.replace("0.250", "0.1").replace("0.750", "1e-7"), "e.fll")
    text = write_fll(eng)
    assert "term: a Triangle 0 0.1 0.5" in text and "1e-7" in text
    again = read_fll(text, "again.fll")
    assert write_fll(again) == text
    assert [t.params for t in again.outputs[0].terms] == [t.params for t in eng.outputs[0].terms]


TSK_OUT = """\
OutputVariable: t
  enabled: true
  range: 0.000 1.000
  lock-range: false
  aggregation: none
  defuzzifier: WeightedAverage TakagiSugeno
  default: nan
  lock-previous: false
  term: one Constant 1.000
  term: half Constant 0.500
"""
TSUKA_OUT = """\
OutputVariable: k
  enabled: true
  range: 0.000 1.000
  lock-range: false
  aggregation: none
  defuzzifier: WeightedAverage
  default: nan
  lock-previous: false
  term: up Ramp 0.000 1.000
  term: arc Arc 1.000 0.000
"""
HYBRID_BLOCK = BLOCK.replace("then y is a", "then y is a and t is very one and k is up").replace(
    "then y is b", "then t is extremely half and k is somewhat arc")


def test_a_hybrid_engine_is_a_mamdani_system_whose_other_outputs_say_their_kind():
    out = fz(HEAD + OUT + TSK_OUT + TSUKA_OUT + HYBRID_BLOCK)
    assert "system e: mamdani" in out and "  defuzzify: centroid" in out
    assert "  output t in [0, 1]\n    defuzzify: weighted_average\n" in out
    assert "  output k in [0, 1]\n    defuzzify: tsukamoto\n" in out
    assert "arc = arc(1, 0)" in out
    # fuzzylite hedges the degree in place: 'k is up' after 'very' gets it too
    assert "then y is a, t is very one, k is very up" in out
    assert "then t is extremely half, k is somewhat extremely arc" in out


def test_hybrid_and_conclusion_hedges_reproduce_fuzzylite_and_export_back():
    fl = pytest.importorskip("fuzzylite")
    text = HEAD + OUT + TSK_OUT + TSUKA_OUT + HYBRID_BLOCK
    X = np.linspace(-0.1, 1.1, 61)[:, None]
    eng = fl.FllImporter().from_string(text)
    eng.input_variables[0].value = X[:, 0]
    eng.process()
    want = np.column_stack([v.value for v in eng.output_variables])
    out = fz(text)
    for backend in ("reference", "numba"):
        got = fzc.load_text(out).compile(backend=backend).batch(X)
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-4, equal_nan=True)
    again = interop.export_text(out, "fll", "e.fz").text
    assert "then y is a and t is very one and k is up" in again
    eng = fl.FllImporter().from_string(again)
    eng.input_variables[0].value = X[:, 0]
    eng.process()
    np.testing.assert_allclose(np.column_stack([v.value for v in eng.output_variables]),
                               want, rtol=1e-6, atol=1e-4, equal_nan=True)


def test_conclusion_hedges_that_do_not_nest_export_as_rules_of_their_own():
    fz_text = """\
system h: tsk 0
  input a in [0, 1]
    lo = triangle(0, 0, 1)
  output y in [0, 1]
    one = constant(1)
  output z in [0, 1]
    two = constant(0.5)
  rule: if a is lo then y is very one, z is somewhat two with 0.5
"""
    fll = interop.export_text(fz_text, "fll", "h.fz").text
    assert "rule: if a is lo then y is very one with 0.5" in fll
    assert "rule: if a is lo then z is somewhat two with 0.5" in fll
    back = fzc.load_text(fz(fll, "h.fll")).compile(backend="reference")
    X = np.linspace(0, 1, 11)[:, None]
    np.testing.assert_allclose(back.batch(X), fzc.load_text(fz_text).compile(
        backend="reference").batch(X), rtol=1e-12, equal_nan=True)


def test_x_is_any_without_a_term_is_any_of_a_term_with_a_warning():
    got = interop.import_text(FLL.replace("if x is lo", "if x is any"), "e.fll")
    assert "rule: if x is any lo then y is a" in got.text
    assert "the same (1) but for a NaN 'x'" in got.warnings[0].message


def test_function_terms_become_formulas_and_reproduce_fuzzylite():
    fl = pytest.importorskip("fuzzylite")
    text = FLL.replace("InputVariable: x", "InputVariable: a").replace("if x is", "if a is")
    text = text.replace("term: hi Triangle 0.000 1.000 1.000",
                       "term: hi Function gt(x, 0.2) * (x - 0.2) / 0.8").replace(
        "term: b Triangle 0.500 0.750 1.000", "term: b Function gt(x, 0.5) * ~(0.5 - x) * 2")
    out = fz(text)
    assert "hi = formula(gt(x, 0.2)*(x - 0.2)/0.8)" in out
    assert "b = formula(gt(x, 0.5)*-(0.5 - x)*2)" in out
    X = np.linspace(-0.1, 1.1, 61)[:, None]
    eng = fl.FllImporter().from_string(text)
    eng.input_variables[0].value = X[:, 0]
    eng.process()
    want = eng.output_variables[0].value[:, None]
    for backend in ("reference", "numba"):
        got = fzc.load_text(out).compile(backend=backend).batch(X)
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-4, equal_nan=True)
    back = interop.export_text(out, "fll", "e.fz").text
    assert "term: b Function ((gt(x, 0.5) * ~((0.5 - x))) * 2)" in back


@pytest.mark.parametrize("formula, needle", [
    ("x < 2", "the operator '<'"),
    ("erf(x)", "the function 'erf'"),
    ("2 * z", "reads 'z'"),
    ("x", "has the name of the variable 'x' too"),
])
def test_a_formula_fz_cannot_hold_is_an_error_naming_it(formula, needle):
    e = error(FLL.replace("term: b Triangle 0.500 0.750 1.000", f"term: b Function {formula}"))
    assert needle in str(e) and e.diagnostics[0].line == 17


def test_term_heights_are_written_h_times_the_kind_and_reproduce_fuzzylite():
    fl = pytest.importorskip("fuzzylite")
    text = (HEAD.replace("term: hi Triangle 0.000 1.000 1.000", "term: hi Gaussian 1 0.3 0.75")
            + OUT.replace("term: a Triangle 0.000 0.250 0.500", "term: a Triangle 0 0.25 0.5 0.8")
            + TSUKA_OUT.replace("term: up Ramp 0.000 1.000", "term: up Ramp 0 1 0.6")
            + BLOCK.replace("then y is a", "then y is a and k is up").replace(
                "then y is b", "then y is b and k is arc"))
    out = fz(text)
    assert "hi = 0.75*gaussian(1, 0.3)" in out and "a = 0.8*triangle(0, 0.25, 0.5)" in out
    assert "up = 0.6*ramp(0, 1)" in out
    X = np.linspace(-0.1, 1.1, 61)[:, None]
    eng = fl.FllImporter().from_string(text)
    eng.input_variables[0].value = X[:, 0]
    eng.process()
    want = np.column_stack([v.value for v in eng.output_variables])
    for backend in ("reference", "numba"):
        got = fzc.load_text(out).compile(backend=backend).batch(X)
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-4, equal_nan=True)
    back = interop.export_text(out, "fll", "e.fz").text
    assert "term: a Triangle 0 0.25 0.5 0.8" in back and "term: up Ramp 0 1 0.6" in back


def test_lock_previous_is_hold_and_goes_back_out():
    got = fz(FLL.replace("lock-previous: false", "lock-previous: true"))
    assert "    hold: yes\n" in got
    assert "hold" not in fz(FLL)
    fll = interop.export_text(got, "fll", "e.fz").text
    assert "lock-previous: true" in fll
    assert "lock-previous: false" in interop.export_text(fz(FLL), "fll", "e.fz").text
    # a Mamdani output that holds: fuzzylite and fzc alike, over rows in order
    fl = pytest.importorskip("fuzzylite")
    X = np.array([0.2, 0.0, 0.0, np.nan, 1.0, 0.7])
    lo_hi = FLL.replace("lock-previous: false", "lock-previous: true").replace(
        "term: lo Triangle 0.000 0.000 1.000", "term: lo Triangle 0.100 0.300 0.500")
    eng = fl.FllImporter().from_string(lo_hi)
    eng.input_variables[0].value = X
    eng.process()
    k = fzc.load_text(fz(lo_hi)).compile()
    np.testing.assert_allclose(k.batch(X[:, None])[:, 0], eng.output_variables[0].value,
                               atol=1e-9, equal_nan=True)


def test_x_is_any_is_written_without_a_term_for_fuzzylite():
    text = FLL.replace("if x is lo", "if x is any")
    fll = interop.export_text(fz(text), "fll", "e.fz").text
    assert "rule: if x is any then y is a" in fll
    fl = pytest.importorskip("fuzzylite")
    fl.FllImporter().from_string(fll)  # fuzzylite reads it


def test_open_shoulders_import_and_others_infinities_are_refused():
    text = HEAD.replace("Triangle 0.000 0.000 1.000", "Trapezoid -inf -inf 0.2 0.6").replace(
        "Triangle 0.000 1.000 1.000", "Triangle 0.4 0.8 inf") + OUT + BLOCK
    got = fz(text)
    assert "lo = trapezoid(-inf, -inf, 0.2, 0.6)" in got and "hi = triangle(0.4, 0.8, inf)" in got
    fl = pytest.importorskip("fuzzylite")
    eng = fl.FllImporter().from_string(text)
    X = np.linspace(-1, 2, 31)
    eng.input_variables[0].value = X
    eng.process()
    np.testing.assert_allclose(fzc.load_text(got).compile().batch(X[:, None])[:, 0],
                               eng.output_variables[0].value, atol=1e-9, equal_nan=True)
    # and back out: fuzzylite's spelling
    assert "term: lo Trapezoid -inf -inf 0.2 0.6" in interop.export_text(got, "fll", "e.fz").text
    # other infinities are fuzzylite's arithmetic (tests/test_interop_terms.py); an
    # infinite TSK value is a formula, with `nan_default: yes` where the default is a
    # number (tests/test_interop_gaps.py, tests/test_interop_outputs.py)


# activation methods: every one (and its parameters), Mamdani and TSK, against
# pyfuzzylite row by row (its activations take one row at a time)
ACT_BLOCK = """\
RuleBlock: one
  enabled: true
  conjunction: Minimum
  disjunction: Maximum
  implication: {imp}
  activation: {act}
  rule: if x is lo and z is hi then y is a
  rule: if x is hi or z is lo then y is b
  rule: if x is mid then y is a with 0.8
  rule: if z is lo then y is b
  rule: if x is hi then y is a
  rule: if x is lo then y is b with 0.5
"""
MID = "  term: mid Triangle 0.000 0.500 1.000\n"
ACTIVATIONS = {
    "First 1 0": "first 1 0", "First 2 0.3": "first 2 0.3", "Last 1 0": "last 1 0",
    "Last 3 0.2": "last 3 0.2", "Highest 1": "highest 1", "Highest 2": "highest 2",
    "Highest 5": "highest 5", "Lowest 1": "lowest 1", "Lowest 2": "lowest 2",
    "Proportional": "proportional", "Threshold > 0.3": "threshold gt 0.3",
    "Threshold <= 0.5": "threshold le 0.5", "Threshold == 0": "threshold eq 0",
    "Threshold != 0.5": "threshold ne 0.5", "Threshold < 0.25": "threshold lt 0.25",
    "Threshold >= 0.5": "threshold ge 0.5"}
TSK_KERNEL = {"First 2 0.3", "Last 3 0.2", "Highest 2", "Lowest 2", "Proportional",
              "Threshold > 0.3", "Threshold == 0"}


_fuzzylite_rows = fuzzylite_rows


@pytest.mark.parametrize("kind", ["mamdani", "tsk"])
@pytest.mark.parametrize("act", sorted(ACTIVATIONS))
def test_every_activation_gives_fuzzylites_results(act, kind):
    out = OUT if kind == "mamdani" else NORM_TSK_OUT
    text = (HEAD + MID + Z + out +
            ACT_BLOCK.format(act=act, imp="Minimum" if kind == "mamdani" else "none"))
    got = fz(text)
    assert f"  block one\n    activation: {ACTIVATIONS[act]}\n    rule:" in got
    rng = np.random.default_rng(5)
    # ties (quarters: equal degrees, zeros) and NaN inputs too
    X = np.vstack([rng.random((60, 2)), np.round(rng.random((40, 2)) * 4) / 4,
                   [[0, 0], [1, 1]]])
    if act != "Threshold != 0.5":  # NaN degrees: never activated (NaN != 0.5 is, and is
        X = np.vstack([X, [[np.nan, 0.5], [0.5, np.nan]]])  # then NaN, as general's)
    want = _fuzzylite_rows(text, X)
    # the kernel computes an activation the same way for either kind of output and
    # each kind consumes its (degree, on) pairs one way: every activation on the
    # Mamdani output, one of each method on the TSK output
    kernel = kind == "mamdani" or act in TSK_KERNEL
    for backend in ("reference", "numba") if kernel else ("reference",):
        k = fzc.load_text(got).compile(backend=backend)
        assert np.allclose(k.batch(X), want, rtol=1e-9, atol=1e-12, equal_nan=True), backend
    fll = interop.export_text(got, "fll").text
    assert f"  activation: {act}\n" in fll
    assert interop.import_text(fll, "again.fll").text == got
    for fmt in ("fis", "fcl"):  # they activate every rule
        with pytest.raises(FzError) as e:
            interop.export_text(got.replace("resolution: 100", "resolution: 1000"), fmt)
        assert f"the activation '{act}' of rule block 'one'" in str(e.value)


def test_a_chained_condition_from_a_block_with_an_activation_reads_the_degree():
    text = FLL.replace("activation: General", "activation: Highest 1") + \
        "  rule: if y is b then y is a\n"
    assert "rule: if y is b then y is a" in fz(text)  # test_interop_conditions.py


def test_a_bad_term_parameter_is_an_error_at_the_parameter():
    text = ("Engine: e\nInputVariable: x\n  range: 0 1\n"
            "  term: a   Triangle  0 0.5 1 extra\n")
    with pytest.raises(FzError) as e:
        interop.import_text(text, "e.fll")
    d = e.value.diagnostics[0]
    assert d.message == "expected a number, found 'extra'"
    assert (d.line, d.col, d.width) == (4, text.splitlines()[3].index("extra") + 1, 5)


@pytest.mark.parametrize("formula, message", [
    ("1 +", "the formula ends too early"), ("(v", "a ')' is missing in the formula"),
    ("v v", "unexpected 'v' in the formula")])
def test_a_formula_that_is_not_one_is_an_error_not_a_gap(formula, message):
    """A broken formula was '.fz cannot express this yet', with a hint to that table."""
    text = ("Engine: e\nInputVariable: v\n  range: 0 1\n  term: a Triangle 0 0.5 1\n"
            f"OutputVariable: y\n  range: 0 1\n  term: f Function {formula}\n"
            "  defuzzifier: WeightedAverage\nRuleBlock:\n  rule: if v is a then y is f\n")
    with pytest.raises(FzError) as e:
        interop.import_text(text, "e.fll")
    d = e.value.diagnostics[0]
    assert message in d.message and "is not a formula" in d.message
    assert "cannot express" not in str(e.value)


def test_a_prefix_minus_binds_looser_than_a_power_as_in_mathematics():
    from fzc.interop.formula import parse_formula
    from fzc.format import format_expr

    assert format_expr(parse_formula("-a^2")) == format_expr(parse_formula(".-a^2"))
    assert format_expr(parse_formula("-a^2")) != format_expr(parse_formula("~a^2"))
