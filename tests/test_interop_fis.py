"""MATLAB .fis import and export: mamfis and sugfis, every rule encoding."""

from __future__ import annotations

import numpy as np
import pytest

import fzc
from fzc import interop
from fzc.errors import FzError

TIPPER_FIS = """\
[System]
Name='tipper'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=3
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='service'
Range=[0 10]
NumMFs=3
MF1='poor':'gaussmf',[1.5 0]
MF2='good':'gaussmf',[1.5 5]
MF3='excellent':'gaussmf',[1.5 10]

[Input2]
Name='food'
Range=[0 10]
NumMFs=2
MF1='rancid':'trapmf',[0 0 1 3]
MF2='delicious':'trapmf',[7 9 10 10]

[Output1]
Name='tip'
Range=[0 30]
NumMFs=3
MF1='cheap':'trimf',[0 5 10]
MF2='average':'trimf',[10 15 20]
MF3='generous':'trimf',[20 25 30]

[Rules]
1 1, 1 (1) : 2
2 0, 2 (1) : 1
3 2, 3 (1) : 2
"""

# the same engine as fuzzylite ships it (mamdani/matlab/tipper.fll)
TIPPER_FLL = """\
Engine: tipper
InputVariable: service
  range: 0.000 10.000
  lock-range: false
  term: poor Gaussian 0.000 1.500
  term: good Gaussian 5.000 1.500
  term: excellent Gaussian 10.000 1.500
InputVariable: food
  range: 0.000 10.000
  lock-range: false
  term: rancid Trapezoid 0.000 0.000 1.000 3.000
  term: delicious Trapezoid 7.000 9.000 10.000 10.000
OutputVariable: tip
  range: 0.000 30.000
  lock-range: false
  aggregation: Maximum
  defuzzifier: Centroid
  default: nan
  lock-previous: false
  term: cheap Triangle 0.000 5.000 10.000
  term: average Triangle 10.000 15.000 20.000
  term: generous Triangle 20.000 25.000 30.000
RuleBlock:
  conjunction: Minimum
  disjunction: Maximum
  implication: Minimum
  activation: General
  rule: if service is poor or food is rancid then tip is cheap
  rule: if service is good then tip is average
  rule: if service is excellent or food is delicious then tip is generous
"""

VERBOSE = """\
If (service is poor) or (food is rancid) then (tip is cheap) (1)
If (service is good) then (tip is average) (1)
If (service is excellent) or (food is delicious) then (tip is generous) (1)
"""
SYMBOLIC = """\
service==poor | food==rancid => tip=cheap (1)
service==good => tip=average (1)
service==excellent | food==delicious => tip=generous (1)
"""

SUGENO = """\
[System]
Name='lin'
Type='sugeno'
NumInputs=2
NumOutputs=1
AndMethod='prod'
OrMethod='probor'
ImpMethod='prod'
AggMethod='max'
DefuzzMethod='wtsum'

[Input1]
Name='a'
Range=[0 1]
MF1='lo':'sigmf',[-10 0.5]
MF2='hi':'gbellmf',[0.2 2 1]

[Input2]
Name='b'
Range=[-1 1]
MF1='mid':'gauss2mf',[0.1 -0.2 0.3 0.2]
MF2='any':'dsigmf',[5 -0.5 5 0.5]

[Output1]
Name='y'
Range=[-5 5]
MF1='k':'constant',[2]
MF2='l':'linear',[1 -2 0.5]

[Rules]
1 -1, 1 (0.5) : 1
2.2 2, 2 (1) : 1
1 0, 2 (1) : 1
"""


def imp(text, path="t.fis"):
    return interop.import_text(text, path)


def test_a_fis_file_reads_as_fuzzylite_reads_its_fll_twin():
    assert imp(TIPPER_FIS).file == interop.import_text(TIPPER_FLL, "tipper.fll").file


@pytest.mark.parametrize("rules", [VERBOSE, SYMBOLIC], ids=["verbose", "symbolic"])
def test_every_rule_encoding_gives_the_same_system(rules):
    text = TIPPER_FIS.split("[Rules]")[0] + "[Rules]\n" + rules
    assert imp(text).file == imp(TIPPER_FIS).file


def test_sugfis_maps_matlab_parameter_orders_and_codes():
    got = imp(SUGENO).text
    assert "system lin: tsk 1" in got and "defuzzify: weighted_sum" in got
    assert "lo = sigmoid(0.5, -10)" in got          # sigmf [a c]
    assert "hi = bell(1, 0.2, 2)" in got            # gbellmf [a b c]
    assert "mid = gaussian_product(-0.2, 0.1, 0.2, 0.3)" in got  # gauss2mf [s1 c1 s2 c2]
    assert "`any` = sigmoid_difference(-0.5, 5, 5, 0.5)" in got
    assert "l = linear(0.5, 1, -2)" in got          # constant last in FIS, first in .fz
    assert "rule: if a is lo and b is not mid then y is k with 0.5" in got
    assert "rule: if a is very hi and b is `any` then y is l" in got  # 2.2: very
    assert "rule: if a is lo then y is l" in got    # 0: the input takes no part
    fzc.load_text(got).compile(backend="reference")


def test_export_to_fis_and_back_keeps_the_system_and_its_outputs():
    fz = imp(SUGENO).text
    fis = interop.export_text(fz, "fis").text
    assert "Type='sugeno'" in fis and "MF2='l':'linear',[1 -2 0.5]" in fis
    assert "1 -1, 1 (0.5) : 1" in fis and "2.2 2, 2 (1) : 1" in fis
    assert imp(fis).file == imp(SUGENO).file
    fz2 = imp(TIPPER_FIS).text
    assert imp(interop.export_text(fz2, "fis").text).file == imp(TIPPER_FIS).file


def test_any_is_exported_as_fuzzylites_code_and_read_back():
    """`x is any T` (what `0.99` or `1.99` imports as) goes out as `0.99` and comes
    back giving the same numbers: a file imported from FIS exports to FIS again."""
    fz = ("system s: tsk 0\n  input a in [0, 10]\n    lo = ramp(6, 0)\n    hi = ramp(4, 10)\n"
          "  output y in [0, 1]\n  rule 1: if a is hi then y = 0\n"
          "  rule 2: if a is any lo then y = 0.5\n  rule 3: if a is not very hi then y = 1\n")
    fis = interop.export_text(fz, "fis", "a.fz").text
    assert "0.99, 2 (1) : 1" in fis and "-2.2, 3 (1) : 1" in fis
    X = np.array([[1.0], [5.0], [9.0]])
    before = fzc.load_text(fz).compile(backend="reference").batch(X)
    after = fzc.load_text(imp(fis).text).compile(backend="reference").batch(X)
    assert np.array_equal(before, after)


def test_what_lossy_fis_export_says_it_dropped_is_not_in_the_file():
    """An infinite range is written as the window fzc plots (the warning says which);
    a TSK output's membership terms go, with the conclusions on them."""
    fz = ("system s: tsk 0\n  input d in [0, inf]\n    close = ramp(4, 2)\n"
          "    far = ramp(3, 6)\n  output y in [-10, 10]\n    up = constant(1)\n"
          "    mf = triangle(0, 0.5, 1)\n  rule 1: if d is close then y is up\n"
          "  rule 2: if d is far then y is mf\n  rule 3: if d is far then y = 2\n")
    got = interop.export_text(fz, "fis", "s.fz", lossy=True)
    says = [w.message for w in got.warnings]
    assert any("the range [0, inf] of input 'd'" in m and "written [0, 12]" in m for m in says)
    assert any("membership terms of the TSK output 'y'" in m for m in says)
    assert any("rule 2: it concluded only on terms FIS cannot carry" in m for m in says)
    assert "Range=[0 12]" in got.text and "inf" not in got.text
    assert "trimf" not in got.text and "NumRules=2" in got.text


def test_a_rule_fis_cannot_hold_stops_the_export_or_is_dropped():
    fz = imp(TIPPER_FIS).text.replace(
        "if service is good then",
        "if service is good and (food is rancid or food is delicious) then")
    with pytest.raises(FzError) as e:
        interop.export_text(fz, "fis", "t.fz")
    d = e.value.diagnostics[0]
    line = fz[:fz.index("rule: if service is good")].count("\n") + 1
    assert "FIS cannot carry: rule 2" in d.message and (d.path, d.line) == ("t.fz", line)
    got = interop.export_text(fz, "fis", "t.fz", lossy=True)
    assert "dropped: rule 2" in got.warnings[0].message and "NumRules=2" in got.text


@pytest.mark.parametrize("change, message", [
    (("'gaussmf',[1.5 0]", "'blobmf',[1.5 0]"), "unknown membership function type"),
    (("2 0, 2 (1) : 1", "2, 2 (1) : 1"), "expected 2 input and 1 output codes"),
    (("2 0, 2 (1) : 1", "4 0, 2 (1) : 1"), "no term number 4"),
    (("2 0, 2 (1) : 1", "2.7 0, 2 (1) : 1"), "no hedge has the code 0.7"),
    (("2 0, 2 (1) : 1", "2 0, 2 (1) : 3"), "connector 1 (and) or 2 (or)"),
    (("Range=[0 10]", "Range=0 10"), "expected a range"),
    (("NumMFs=3\nMF1", "Colour=3\nMF1"), "unknown key 'Colour'"),
    (("DefuzzMethod='centroid'", "DefuzzMethod='middle'"), "unknown DefuzzMethod"),
    (("Type='mamdani'", "Type='tsukamoto'"), "Type is 'mamdani' or 'sugeno'"),
])
def test_a_bad_fis_file_is_an_error_at_path_line_col(change, message):
    text = TIPPER_FIS.replace(*change)
    line = text[:text.index(change[1])].count("\n") + 1
    with pytest.raises(FzError) as e:
        imp(text, "bad.fis")
    d = e.value.diagnostics[0]
    assert message in d.message
    assert (d.path, d.line) == ("bad.fis", line) and d.col > 0


def test_fis_outputs_match_fuzzylite_semantics():
    k = fzc.load_text(imp(TIPPER_FIS).text).compile(backend="reference")
    x = np.array([[5.0, 5.0], [2.0, 8.0]])
    y = k.batch(x)
    assert np.all(np.isfinite(y)) and 14 < y[0, 0] < 16


def test_a_sugeno_fis_with_a_mamdani_defuzzifier_is_an_error_at_it():
    """It said 'concludes a Mamdani output but has implication: none' at a line that
    reads ImpMethod='prod'."""
    text = SUGENO.replace("DefuzzMethod='wtsum'", "DefuzzMethod='centroid'")
    with pytest.raises(FzError) as e:
        imp(text, "bad.fis")
    d = e.value.diagnostics[0]
    line = text[:text.index("DefuzzMethod")].count("\n") + 1
    assert len(e.value.diagnostics) == 1 and (d.line, d.col) == (line, 14)
    assert "a sugeno FIS defuzzifies by 'wtaver' or 'wtsum', not 'centroid'" in d.message


NEGATED = """\
[System]
Name='neg'
Type='mamdani'
NumInputs=1
NumOutputs=1
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='x'
Range=[0 10]
MF1='lo':'trimf',[0 0 10]
MF2='hi':'trimf',[0 10 10]

[Output1]
Name='y'
Range=[0 1]
MF1='a':'trimf',[0 0 1]
MF2='b':'trimf',[0 1 1]

[Rules]
1, -1 (1) : 1
2, 2 (0.5) : 1
"""


def _matlab_negated(x):
    """MATLAB's reading of NEGATED, by hand: rule 1 clips the complement of a's set
    (1 - a(y)) at lo(x); rule 2 clips b at 0.5 hi(x); max; centroid over fzc's 1000
    midpoints of [0, 1] (the one sampling difference docs/interop.md lists)."""
    y = (np.arange(1000) + 0.5) / 1000
    lo, hi = 1 - x / 10, x / 10
    agg = np.maximum(np.minimum(lo, 1 - (1 - y)), np.minimum(0.5 * hi, y))
    return (agg * y).sum() / agg.sum()


def test_a_negated_mamdani_conclusion_complements_the_output_set_as_matlab_does():
    """`1, -1` concluded `y is not a` under `hedges: strength` (fuzzylite's
    reading, min(1 - w, a(y))), which gave NaN at x = 0 where MATLAB gives 2/3."""
    fz = imp(NEGATED).text
    assert "then y is not a" in fz and "hedges" not in fz
    xs = np.array([0.0, 2.5, 5.0, 10.0])
    got = fzc.load_text(fz).compile(backend="reference").batch(xs[:, None])[:, 0]
    np.testing.assert_allclose(got, [_matlab_negated(x) for x in xs], rtol=1e-9)


def test_a_negated_mamdani_conclusion_exports_to_fis_and_reads_back():
    fz = imp(NEGATED).text
    out = interop.export_text(fz, "fis", "neg.fz").text
    assert "1, -1 (1) : 1" in out
    xs = np.linspace(0, 10, 21)[:, None]
    a = fzc.load_text(fz).compile(backend="reference").batch(xs)
    b = fzc.load_text(imp(out).text).compile(backend="reference").batch(xs)
    np.testing.assert_array_equal(a, b)
    # fuzzylite hedges a conclusion's degree: FLL cannot say "the set's complement"
    with pytest.raises(FzError, match="FLL cannot carry: rule 1: the hedge 'not'"):
        interop.export_text(fz, "fll", "neg.fz")


def test_a_strength_hedged_mamdani_conclusion_is_not_exported_to_fis():
    """`hedges: strength` (an FLL file's reading) hedges the rule's degree: MATLAB's
    negated conclusion means the set's complement, so FIS cannot carry it."""
    fz = imp(NEGATED).text.replace("  resolution: 1000\n", "  resolution: 1000\n"
                                   "  hedges: strength\n")
    assert "hedges: strength" in fz
    with pytest.raises(FzError, match="FIS cannot carry: rule 1: the hedge 'not' in its "
                       "conclusion .MATLAB applies a conclusion's not to the output set"):
        interop.export_text(fz, "fis", "neg.fz")


def test_fis_names_become_identifiers_and_the_import_exports_again():
    """MATLAB names may hold spaces and signs; they stayed in backquotes, and the
    import could not be exported to any format. A # inside quotes is no comment."""
    text = (TIPPER_FIS.replace("Name='service'", "Name='service level'")
            .replace("'poor':", "'very poor':").replace("Name='food'", "Name='food#1'")
            .replace("Name='tipper'", "Name='tipper 2'"))
    fz = imp(text).text
    assert "input servicelevel in [0, 10]" in fz and "verypoor = gaussian(0, 1.5)" in fz
    assert "input food1 in [0, 10]" in fz and "system `tipper 2`:" in fz
    out = interop.export_text(fz, "fis", "t.fz").text
    assert "Name='tipper 2'" in out and "Name='servicelevel'" in out
    X = np.array([[1.0, 2.0], [5.0, 5.0], [9.0, 8.0]])
    a = fzc.load_text(imp(TIPPER_FIS).text).compile(backend="reference").batch(X)
    b = fzc.load_text(imp(out).text).compile(backend="reference").batch(X)
    np.testing.assert_array_equal(a, b)
    verbose = text.replace(
        "[Rules]\n1 1, 1 (1) : 2\n",
        "[Rules]\nIf (service level is very poor) or (food#1 is rancid) then (tip is cheap) (1)\n")
    with pytest.raises(FzError):  # a name with a space cannot be read in a verbose rule
        imp(verbose)
    ok = text.replace("[Rules]\n1 1, 1 (1) : 2\n",
                      "[Rules]\nIf (food1 is rancid) then (tip is cheap) (1)\n")
    assert "if food1 is rancid then tip is cheap" in imp(ok).text


@pytest.mark.parametrize("rule, at, message", [
    ("service==poor & food~=zz => tip=cheap (1)", "zz", "input 'food' has no term 'zz'"),
    ("service==poor & food~=rancid => tip=zz (1)", "zz", "output 'tip' has no term 'zz'"),
    ("service==xyz | food==rancid => tip=cheap (1)", "xyz", "no term 'xyz'"),
    ("service==poor && food==rancid => tip=cheap (1)", "&", "found '&'"),
])
def test_a_symbolic_rule_error_is_at_its_column_in_the_file(rule, at, message):
    """The symbolic form was rewritten to words (`~=` to ` is not `) and the
    columns counted in the rewritten text: 'zz' at column 20 was shown at 42."""
    text = TIPPER_FIS.replace("1 1, 1 (1) : 2", rule)
    with pytest.raises(FzError) as e:
        imp(text, "s.fis")
    d = e.value.diagnostics[0]
    line = text.splitlines()[d.line - 1]
    assert line == rule and message in d.message
    assert d.col == rule.rindex(at) + 1  # the last: the second & of &&


def test_showrules_numbered_verbose_rules_read_as_verbose_ones():
    numbered = TIPPER_FIS.replace("[Rules]\n1 1, 1 (1) : 2\n2 0, 2 (1) : 1\n3 2, 3 (1) : 2\n",
                                  "[Rules]\n" + "".join(f"{k}. {r}\n" for k, r in enumerate(
                                      VERBOSE.splitlines(), start=1)))
    assert "1. If (service is poor)" in numbered
    assert imp(numbered).text == imp(TIPPER_FIS).text


def test_a_mamdani_fis_with_a_sugeno_defuzzifier_is_an_error_at_it():
    """It became a TSK system of membership terms (fuzzylite's inverse reading),
    which MATLAB refuses to build."""
    text = TIPPER_FIS.replace("DefuzzMethod='centroid'", "DefuzzMethod='wtaver'")
    with pytest.raises(FzError) as e:
        imp(text, "bad.fis")
    d = e.value.diagnostics[0]
    assert d.line == text[:text.index("DefuzzMethod")].count("\n") + 1 and d.col == 14
    assert "a mamdani FIS defuzzifies by 'centroid'" in d.message and "'wtaver'" in d.message


def test_an_inverted_range_is_an_error_at_the_range():
    text = TIPPER_FIS.replace("Range=[0 30]", "Range=[30 0]")
    with pytest.raises(FzError) as e:
        imp(text, "bad.fis")
    d = e.value.diagnostics[0]
    assert text.splitlines()[d.line - 1] == "Range=[30 0]" and d.col == 7
    assert d.message == "'tip' has an empty or inverted range [30, 0]"


def test_a_file_with_old_mac_line_ends_reads_as_lines():
    assert imp(TIPPER_FIS.replace("\n", "\r")).text == imp(TIPPER_FIS).text
