"""IEC 61131-7 FCL import and export: the standard, jFuzzyLogic's and fuzzylite's dialects."""

from __future__ import annotations

import numpy as np
import pytest

import fzc
from fzc import interop
from fzc.errors import FzError

# the standard's example: points, singletons, COGS (a TSK system of order 0)
STANDARD = """\
FUNCTION_BLOCK Fuzzy_FB
VAR_INPUT
    temp : REAL;
    pressure : REAL;
END_VAR
VAR_OUTPUT
    valve : REAL;
END_VAR
FUZZIFY temp
    TERM cold := (3, 1) (27, 0);
    TERM hot := (3, 0) (27, 1);
END_FUZZIFY
FUZZIFY pressure
    TERM low := (55, 1) (95, 0);
    TERM high := (55, 0) (95, 1);
END_FUZZIFY
DEFUZZIFY valve
    TERM drainage := -100;
    TERM closed := 0;
    TERM inlet := 100;
    ACCU := MAX;
    METHOD := COGS;
    DEFAULT := 0;
END_DEFUZZIFY
RULEBLOCK No1
    AND := MIN;
    RULE 1: IF temp IS cold AND pressure IS low THEN valve IS inlet;
    RULE 2: IF temp IS cold AND pressure IS high THEN valve IS closed WITH 0.8;
    RULE 3: IF temp IS hot AND pressure IS low THEN valve IS closed;
    RULE 4: IF temp IS hot AND pressure IS high THEN valve IS drainage;
END_RULEBLOCK
END_FUNCTION_BLOCK
"""

# jFuzzyLogic's tipper: lower-case kinds, ACCU in the RULEBLOCK, OR implied by AND
JFL = """\
/* jFuzzyLogic's example */
FUNCTION_BLOCK tipper
VAR_INPUT service : REAL; food : REAL; END_VAR
VAR_OUTPUT tip : REAL; END_VAR
FUZZIFY service
    TERM poor := gauss 0 1.5;
    TERM good := gbell 2 4 5;
    TERM excellent := sigm 2 8;
    RANGE := (0 .. 10);
END_FUZZIFY
FUZZIFY food
    TERM rancid := trian 0 1 3;
    TERM delicious := trape 7 9 10 10;
    RANGE := (0 .. 10);
END_FUZZIFY
DEFUZZIFY tip
    TERM cheap := (0,0) (5,1) (10,0);
    TERM average := (10,0) (15,1) (20,0);
    TERM generous := (20,0) (25,1) (30,0);
    METHOD : COG;
    DEFAULT := 0;
    RANGE := (0 .. 30);
END_DEFUZZIFY
RULEBLOCK No1
    AND : MIN;   // and so OR : MAX
    ACT : MIN;
    ACCU : MAX;
    RULE 1 : IF service IS poor OR food IS rancid THEN tip IS cheap;
    RULE 2 : IF service IS good THEN tip IS average;
    RULE 3 : IF service IS excellent AND food IS delicious
             THEN tip IS generous WITH 0.5;
END_RULEBLOCK
END_FUNCTION_BLOCK
"""

JFL_AS_FLL = """\
Engine: tipper
InputVariable: service
  range: 0 10
  lock-range: false
  term: poor Gaussian 0 1.5
  term: good Bell 5 2 4
  term: excellent Sigmoid 8 2
InputVariable: food
  range: 0 10
  lock-range: false
  term: rancid Triangle 0 1 3
  term: delicious Trapezoid 7 9 10 10
OutputVariable: tip
  range: 0 30
  lock-range: false
  aggregation: Maximum
  defuzzifier: Centroid
  default: 0
  lock-previous: false
  term: cheap Discrete 0 0 5 1 10 0
  term: average Discrete 10 0 15 1 20 0
  term: generous Discrete 20 0 25 1 30 0
RuleBlock: No1
  conjunction: Minimum
  disjunction: Maximum
  implication: Minimum
  activation: General
  rule: if service is poor or food is rancid then tip is cheap
  rule: if service is good then tip is average
  rule: if service is excellent and food is delicious then tip is generous with 0.5
"""


def imp(text, path="t.fcl"):
    return interop.import_text(text, path)


def test_the_standards_example_joins_a_repeated_singleton_by_its_accu():
    # ACCU MAX over a singleton concluded twice: its weight is the larger activation
    got = imp(STANDARD)
    assert "    aggregation: max\n" in got.text
    X = np.array([[t, p] for t in np.linspace(0, 40, 17) for p in np.linspace(0, 100, 21)])
    fll = interop.export_text(got.text, "fll").text
    assert "aggregation: Maximum" in fll
    fl = pytest.importorskip("fuzzylite")
    eng = fl.FllImporter().from_string(fll)
    for j, v in enumerate(eng.input_variables):
        v.value = X[:, j]
    eng.process()
    want = np.column_stack([v.value for v in eng.output_variables])
    for backend in ("reference", "numba"):
        k = fzc.load_text(got.text).compile(backend=backend)
        assert np.allclose(k.batch(X), want, rtol=1e-9, atol=1e-12, equal_nan=True)
    summed = fzc.load_text(imp(STANDARD.replace("ACCU := MAX;", "ACCU := SUM;")).text)
    assert not np.allclose(summed.compile(backend="reference").batch(X), want, equal_nan=True)


def test_the_standards_example_is_a_tsk_system_of_singletons():
    got = imp(STANDARD.replace("ACCU := MAX;", "ACCU := SUM;"))
    assert "system Fuzzy_FB: tsk 0" in got.text
    assert "drainage = constant(-100)" in got.text and "cold = discrete(3, 1, 27, 0)" in got.text
    assert "rule: if temp is cold and pressure is high then valve is closed with 0.8" in got.text
    # no RANGE: the span of the terms, said once per variable
    assert len(got.warnings) == 3 and "has no RANGE" in got.warnings[0].message
    k = fzc.load_text(got.text).compile(backend="reference")
    assert k.batch(np.array([[3.0, 55.0]]))[0, 0] == 100


def test_jfuzzylogic_dialect_reads_as_its_fll_twin():
    assert imp(JFL).file == interop.import_text(JFL_AS_FLL, "tipper.fll").file


def test_export_to_fcl_and_back_keeps_system_labels_and_outputs():
    fz = imp(JFL).text
    fcl = interop.export_text(fz, "fcl").text
    assert "TERM poor := Gaussian 0 1.5;" in fcl and "TERM cheap := (0, 0) (5, 1) (10, 0);" in fcl
    assert "RULE 3 : IF service IS excellent AND food IS delicious THEN tip IS generous " \
           "WITH 0.5;" in fcl
    assert imp(fcl).file == imp(JFL).file
    labelled = fz.replace("rule: if service is good", "rule good: if service is good")
    back = imp(interop.export_text(labelled, "fcl").text).text
    assert "rule good: if service is good" in back
    # a keyword label travels backquoted; one .fz cannot hold (not a whole number) is left out
    keyword = fz.replace("rule: if service is good", "rule `if`: if service is good")
    back = imp(interop.export_text(keyword, "fcl").text)
    assert "rule `if`: if service is good" in back.text and not back.warnings
    fractional = interop.export_text(labelled, "fcl").text.replace("RULE good :", "RULE 2.5 :")
    back = imp(fractional)
    assert "rule 2.5" not in back.text
    assert any("labels are left out" in w.message for w in back.warnings)
    assert fzc.load_text(back.text).systems  # and it is a valid file


def test_not_of_a_condition_is_kept_in_fcl_and_pushed_inward_for_fll():
    fz = imp(JFL.replace("IF service IS good THEN",
                         "IF NOT (service IS good OR food IS rancid) THEN")).text
    assert "rule: if not (service is good or food is rancid) then tip is average" in fz
    assert "IF NOT (service IS good OR food IS rancid)" in interop.export_text(fz, "fcl").text
    fll = interop.export_text(fz, "fll").text
    assert "if (service is not good and food is not rancid) then" in fll


def test_not_is_only_pushed_inward_when_or_is_the_dual_of_and():
    fz = imp(JFL.replace("IF service IS good THEN",
                         "IF NOT (service IS good OR food IS rancid) THEN")
             .replace("AND : MIN;", "AND : PROD; OR : MAX;")).text
    with pytest.raises(FzError) as e:
        interop.export_text(fz, "fll", "t.fz")
    assert "'not' of an or (exact only when or is the dual of and" in str(e.value)


@pytest.mark.parametrize("change, message, at", [
    (("FUZZIFY food", "FUZZIFY drink"), "'drink' is not declared in VAR_INPUT", "drink"),
    (("TERM rancid := trian 0 1 3;", "TERM rancid := trian 0 1;"), "TRIAN takes 3", "trian"),
    (("TERM rancid := trian 0 1 3;", "TERM rancid := blob 0 1 3;"), "unknown term kind",
     "blob"),
    (("METHOD : COG;", "METHOD : MIDDLE;"), "unknown METHOD 'MIDDLE'", "MIDDLE"),
    (("ACT : MIN;", "ACT : SMALL;"), "unknown ACT operator", "SMALL"),
    (("THEN tip IS generous WITH 0.5", "THEN tip IS generous WITH lots"),
     "the weight must be a number", "lots"),
    (("AND food IS delicious\n", "AND food delicious\n"), "expected 'IS'", "delicious\n"),
    (("END_FUZZIFY\nDEFUZZIFY", "END_FUZZIFY\nTHINGS"), "expected a section", "THINGS"),
])
def test_a_bad_fcl_file_is_an_error_at_path_line_col(change, message, at):
    text = JFL.replace(*change)
    off = text.index(at, text.index(change[1]))
    line = text[:off].count("\n") + 1
    col = off - text.rfind("\n", 0, off)
    with pytest.raises(FzError) as e:
        imp(text, "bad.fcl")
    d = e.value.diagnostics[0]
    assert message in d.message
    assert (d.path, d.line, d.col) == ("bad.fcl", line, col)


SINGLETONS = """\
FUNCTION_BLOCK s
VAR_INPUT x : REAL; END_VAR
VAR_OUTPUT y : REAL; END_VAR
FUZZIFY x
    RANGE := (0 .. 10);
    TERM lo := (0, 1) (10, 0);
    TERM five := 5;
    TERM six := SINGLETON 6;
END_FUZZIFY
DEFUZZIFY y
    RANGE := (0 .. 1);
    TERM a := (0, 1) (1, 0);
    TERM b := (0, 0) (1, 1);
    METHOD : COG;
END_DEFUZZIFY
RULEBLOCK r
    AND : MIN;
    ACT : MIN;
    ACCU : MAX;
    RULE 1 : IF x IS lo THEN y IS a;
    RULE 2 : IF x IS five THEN y IS b;
    RULE 3 : IF x IS six THEN y IS b;
END_RULEBLOCK
END_FUNCTION_BLOCK
"""


def test_a_singleton_input_term_is_one_at_its_point_only():
    """`TERM five := 5;` was fuzzylite's Constant: a membership of 5 for every x."""
    fz = imp(SINGLETONS).text
    assert "five = rectangle(5, 5)" in fz and "six = rectangle(6, 6)" in fz
    k = fzc.load_text(fz).compile(backend="reference")
    lo_only = k.batch(np.array([[4.0], [5.5], [7.0]]))[:, 0]
    alone = fzc.load_text(fz.replace("rule: if x is five then y is b\n", "").replace(
        "rule: if x is six then y is b\n", "")).compile(backend="reference")
    np.testing.assert_array_equal(lo_only, alone.batch(np.array([[4.0], [5.5], [7.0]]))[:, 0])
    at5, at6 = k.batch(np.array([[5.0], [6.0]]))[:, 0]
    assert at5 > alone.batch(np.array([[5.0]]))[0, 0] and at6 > 0.5  # b (1 at 1) fires


def test_a_singleton_output_under_an_integral_method_is_an_error_at_it():
    text = SINGLETONS.replace("TERM b := (0, 0) (1, 1);", "TERM b := 0.8;")
    with pytest.raises(FzError) as e:
        imp(text, "s.fcl")
    d = e.value.diagnostics[0]
    line = text[:text.index("TERM b := 0.8")].count("\n") + 1
    assert (d.line, d.col) == (line, 10)
    assert "'b' of 'y' is a singleton, which METHOD COG cannot defuzzify" in d.message
    assert "COGS" in d.hint
    # under COGS it is the TSK constant a rule's degree weighs
    ok = imp(text.replace("TERM a := (0, 1) (1, 0);", "TERM a := 0.1;").replace(
        "METHOD : COG;", "METHOD : COGS;"), "s.fcl").text
    assert "a = constant(0.1)" in ok and "b = constant(0.8)" in ok


def test_fuzzylites_constant_membership_is_written_by_class_and_reads_back():
    """A constant membership (an input's, or a Mamdani output's) exports as
    `Constant 0.3`, which reads back the same; a bare 0.3 would be a singleton."""
    fz = """\
system c: mamdani
  resolution: 1000
  input x in [0, 1]
    lo = ramp(1, 0)
    some = formula(0.3)
  output y in [0, 1]
    a = triangle(0, 0, 1)
    flat = formula(0.4)
  rule: if x is lo then y is a
  rule: if x is some then y is flat
"""
    out = interop.export_text(fz, "fcl", "c.fz").text
    assert "TERM some := Constant 0.3;" in out and "TERM flat := Constant 0.4;" in out
    X = np.linspace(0, 1, 21)[:, None]
    a = fzc.load_text(fz).compile(backend="reference").batch(X)
    b = fzc.load_text(imp(out).text).compile(backend="reference").batch(X)
    np.testing.assert_allclose(b, a, rtol=1e-12, equal_nan=True)


MINIMAL = """\
FUNCTION_BLOCK minimal
VAR_INPUT x : REAL; END_VAR
VAR_OUTPUT y : REAL; END_VAR
FUZZIFY x
  RANGE := (0 .. 10);
  TERM lo := (0, 1) (10, 0);
  TERM hi := (0, 0) (10, 1);
END_FUZZIFY
DEFUZZIFY y
  RANGE := (0 .. 1);
  TERM a := (0, 1) (1, 0);
  TERM b := (0, 0) (1, 1);
  METHOD : COG;
END_DEFUZZIFY
RULEBLOCK one
  RULE 1 : IF x IS lo THEN y IS a;
END_RULEBLOCK
RULEBLOCK two
  RULE 2 : IF x IS hi THEN y IS b;
END_RULEBLOCK
END_FUNCTION_BLOCK
"""


def test_a_block_without_act_and_an_output_without_accu_take_jfuzzylogics_min_and_max():
    """Both were errors ('implication: none', 'aggregation: none')."""
    got = imp(MINIMAL, "m.fcl")
    said = [w.message for w in got.warnings]
    assert "RULEBLOCK one has no ACT: MIN, jFuzzyLogic's default" in said
    assert "'y' has no ACCU: MAX, jFuzzyLogic's default" in said
    full = MINIMAL.replace("RULEBLOCK one\n", "RULEBLOCK one\n  ACT : MIN;\n  ACCU : MAX;\n")
    full = full.replace("RULEBLOCK two\n", "RULEBLOCK two\n  ACT : MIN;\n")
    assert got.text == imp(full, "m.fcl").text


def test_a_second_accu_for_one_output_is_warned_of_at_it():
    """An output has one ACCU: the second block's was dropped silently."""
    text = MINIMAL.replace("RULEBLOCK one\n", "RULEBLOCK one\n  ACT : MIN;\n  ACCU : MAX;\n")
    text = text.replace("RULEBLOCK two\n", "RULEBLOCK two\n  ACT : MIN;\n  ACCU : SUM;\n")
    got = imp(text, "m.fcl")
    w = next(w for w in got.warnings if "ACCU SUM" in w.message)
    assert w.message == ("'y' aggregates by RULEBLOCK one's ACCU MAX; the ACCU SUM of "
                         "RULEBLOCK two is not used (an output has one ACCU)")
    assert w.line == text.splitlines().index("  ACCU : SUM;") + 1
    assert "aggregation: max" in got.text


@pytest.mark.parametrize("end, before", [("END_RULEBLOCK\nEND_FUNCTION_BLOCK",
                                          "END_FUNCTION_BLOCK"),
                                         ("END_DEFUZZIFY\nRULEBLOCK one", "RULEBLOCK")])
def test_a_section_without_its_end_is_an_error_at_what_follows(end, before):
    """A missing END_RULEBLOCK said "expected ':' or ':=', found the end of the file"."""
    text = MINIMAL.replace(end, end.split("\n")[1])
    with pytest.raises(FzError) as e:
        imp(text, "m.fcl")
    d = e.value.diagnostics[0]
    assert d.message == f"expected {end.split(chr(10))[0]} before '{before}'"
    assert text.splitlines()[d.line - 1].startswith(before) and d.col == 1
