"""Export: what each format carries, what it cannot (an error naming it, or
--lossy), and the rule files in rules/ round-tripped through each format
they fit with the same outputs."""

from __future__ import annotations

import numpy as np
import pytest

import fzc
from fzc import interop
from fzc.compile.ref_tables import Tables
from fzc.errors import FzError
from fzc.interop.exports import plan

from conftest import RULES

FORMATS = ("fll", "fis", "fcl")
# which formats each rule file fits: exported (--lossy for what only documents:
# units, docs, expect lines, tune) with nothing dropped that changes an output
FITS = {"flc2.fz": FORMATS, "flc1_avoid.fz": FORMATS, "flc1_select.fz": ()}


def sample(module, n=400, seed=0):
    t = Tables(module.system())
    names = [x for d in module.system().input_decls for x in d.names]
    lo = [t.vars[x].range[0] for x in names]
    hi = [t.vars[x].range[1] for x in names]
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, len(names)))


def fits(text: str, fmt: str) -> bool:
    try:
        _, dropped, _ = plan(text, fmt)
    except FzError:
        return False
    return not any(d.changes_outputs for d in dropped)


@pytest.mark.parametrize("name", sorted(FITS))
@pytest.mark.parametrize("fmt", FORMATS)
def test_rule_files_round_trip_through_each_format_they_fit(name, fmt):
    text = (RULES / name).read_text()
    assert fits(text, fmt) == (fmt in FITS[name])
    if fmt not in FITS[name]:
        with pytest.raises(FzError):
            interop.export_text(text, fmt, name, lossy=True)
        return
    out = interop.export_text(text, fmt, name, lossy=True)
    assert all(not d.severity == "error" for d in out.warnings)
    again = fzc.load_text(interop.import_text(out.text, name + "." + fmt).text)
    before = fzc.load_text(text)
    k1, k2 = before.compile(backend="reference"), again.compile(backend="reference")
    assert k1.inputs == k2.inputs and k1.outputs == k2.outputs
    X = sample(before)
    a, b = k1.batch(X), k2.batch(X)
    # equal but for gauss(c, w) = Gaussian(c, w / sqrt 2): rounding in the last bits
    assert np.allclose(a, b, rtol=1e-12, atol=1e-12) and (np.isnan(a) == np.isnan(b)).all()


@pytest.mark.parametrize("name", ["flc2.fz", "flc1_avoid.fz"])
def test_fuzzylite_reads_the_exported_fll_with_the_same_outputs(name):
    fl = pytest.importorskip("fuzzylite")
    text = (RULES / name).read_text()
    eng = fl.FllImporter().from_string(interop.export_text(text, "fll", name, lossy=True).text)
    mod = fzc.load_text(text)
    X = sample(mod)
    for j, v in enumerate(eng.input_variables):
        v.value = X[:, j]
    eng.process()
    got = np.column_stack([v.value for v in eng.output_variables])
    assert np.allclose(got, mod.compile(backend="reference").batch(X), rtol=1e-12, atol=1e-12)


def test_what_only_documents_is_named_and_dropped_only_when_asked():
    text = (RULES / "flc2.fz").read_text()
    with pytest.raises(FzError) as e:
        interop.export_text(text, "fll", "flc2.fz")
    msgs = [d.message for d in e.value.diagnostics]
    assert "FLL cannot carry: the unit 'm' of 'D1'" in msgs
    assert any("expect line" in m for m in msgs) and any("tune section" in m for m in msgs)
    assert all(d.path == "flc2.fz" and d.line > 0 for d in e.value.diagnostics)
    got = interop.export_text(text, "fll", "flc2.fz", lossy=True)
    assert len(got.warnings) == len(msgs)
    assert all(w.severity == "warning" and w.message.startswith("dropped: ")
               for w in got.warnings)


MIRRORED = """\
system m: tsk 1
  input a, b in [0, 1]
    lo = gauss(0, 0.5)
    hi = gauss(1, 0.5)
  let both = a is hi and b is hi
  output y in [-5, 5]
    clip: no
  block side(x = a)
    rule: if x is lo then y = 1 + 2*x
    rule: if x is hi and not both then y = -1
  block other = mirror side(x = b), negate y
"""


def test_blocks_mirrors_and_named_conditions_are_written_out():
    fll = interop.export_text(MIRRORED, "fll", lossy=True).text
    assert "RuleBlock: side" in fll and "RuleBlock: other" in fll
    assert "rule: if a is lo then y is rule_1" in fll
    assert "rule: if b is lo then y is rule_other_1" in fll
    assert "term: rule_other_1 Linear 0 -2 -1" in fll  # -(1 + 2*b), constant last
    # not (a and b) with product/max is not exact: refused, or dropped
    with pytest.raises(FzError) as e:
        interop.export_text(MIRRORED, "fll", "m.fz")
    assert "rule 2: 'not' of an and" in str(e.value)
    dual = MIRRORED.replace("system m: tsk 1", "system m: tsk 1\n  or: probor")
    fll = interop.export_text(dual, "fll").text
    assert "rule: if a is hi and (a is not hi or b is not hi) then y is rule_2" in fll
    a = fzc.load_text(dual).compile(backend="reference")
    b = fzc.load_text(interop.import_text(fll, "m.fll").text).compile(backend="reference")
    X = np.random.default_rng(3).uniform(0, 1, (300, 2))
    assert np.allclose(a.batch(X), b.batch(X), rtol=1e-12, atol=1e-12)


def test_a_derived_input_is_refused_or_dropped_with_the_rules_that_read_it():
    text = """\
system d: tsk 0
  input a in [0, 1]
    lo = gauss(0, 0.5)
  let twice in [0, 2] = 2*a
    big = ramp(0, 2)
  output y in [0, 1]
  rule: if a is lo then y = 0
  rule: if twice is big then y = 1
"""
    with pytest.raises(FzError) as e:
        interop.export_text(text, "fll", "d.fz")
    assert [d.line for d in e.value.diagnostics] == [4, 8]
    got = interop.export_text(text, "fll", "d.fz", lossy=True)
    assert "twice" not in got.text and got.text.count("rule:") == 1


def test_a_classify_system_cannot_be_exported_at_all():
    with pytest.raises(FzError) as e:
        interop.export_text((RULES / "flc1_select.fz").read_text(), "fll",
                            "flc1_select.fz", lossy=True)
    assert "classifies" in str(e.value) and e.value.diagnostics[0].line > 0


def test_names_a_format_cannot_spell_stop_the_export():
    text = "system s: tsk 0\n  input `my x` in [0, 1]\n    lo = gauss(0, 1)\n" \
           "  output y in [0, 1]\n  rule: if `my x` is lo then y = 1\n"
    with pytest.raises(FzError) as e:
        interop.export_text(text, "fll", lossy=True)
    assert "'my x' is not an identifier" in str(e.value)
    with pytest.raises(FzError) as e:
        interop.export_text(text.replace("`my x`", "TERM"), "fcl", lossy=True)
    assert "reserved word in FCL" in str(e.value)


def test_a_conclusions_hedge_is_refused_because_fuzzylite_means_something_else():
    text = """\
system h: mamdani
  input a in [0, 1]
    lo = triangle(0, 0, 1)
  output y in [0, 1]
    small = triangle(0, 0, 1)
  rule: if a is lo then y is very small
"""
    with pytest.raises(FzError) as e:
        interop.export_text(text, "fll", "h.fz")
    assert "the hedge 'very' in its conclusion" in str(e.value)


def test_several_systems_need_one_named():
    text = "system a: tsk 0\n  input x in [0, 1]\n  output y in [0, 1]\n\n" \
           "system b: tsk 0\n  input x in [0, 1]\n  output y in [0, 1]\n"
    with pytest.raises(FzError) as e:
        interop.export_text(text, "fll", "two.fz")
    assert str(e.value).startswith("two.fz:5:8: error: this file has 2 systems (a, b): "
                                   "name one")  # at the second system's name
    assert "Engine: b" in interop.export_text(text, "fll", "two.fz", system="b").text


@pytest.mark.parametrize("text", ["", "# only a comment\n", "\n\n"])
def test_a_file_with_no_system_is_an_error_at_its_first_line(text):
    with pytest.raises(FzError) as e:
        interop.export_text(text, "fll", "none.fz")
    assert str(e.value).startswith("none.fz:1:1: error: this file defines no system")


HYBRID = """\
system hy: mamdani
  resolution: 1000
  input a in [0, 1]
    lo = ramp(1, 0)
    hi = ramp(0, 1)
  output m in [0, 1]
    small = triangle(0, 0.2, 0.5)
    big = triangle(0.5, 0.8, 1)
  output t
    defuzzify: weighted_average
    one = constant(1)
    half = formula(0.5*a)
  output k in [0, 1]
    defuzzify: tsukamoto
    up = sigmoid(0.5, 20)
    down = arc(1, 0)
  rule: if a is lo then m is small, t is very one, k is very up
  rule: if a is hi then m is big, t is half, k is somewhat down
"""


def _same(a_text, b_text, X):
    a = fzc.load_text(a_text).compile(backend="reference").batch(X)
    b = fzc.load_text(b_text).compile(backend="reference").batch(X)
    np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12, equal_nan=True)


def test_a_hybrid_system_round_trips_through_fll_and_pyfuzzylite_agrees():
    fl = pytest.importorskip("fuzzylite")
    X = np.linspace(-0.1, 1.1, 49)[:, None]
    fll = interop.export_text(HYBRID, "fll", "hy.fz").text
    assert "range: -inf inf" in fll and "WeightedAverage Tsukamoto" in fll
    assert "then m is small and t is very one and k is up" in fll
    _same(HYBRID, interop.import_text(fll, "hy.fll").text, X)
    eng = fl.FllImporter().from_string(fll)
    eng.input_variables[0].value = X[:, 0]
    eng.process()
    got = np.column_stack([v.value for v in eng.output_variables])
    want = fzc.load_text(HYBRID).compile().batch(X)
    # where a rule of a Tsukamoto output has strength 0, fuzzylite's 0 * inf (the
    # sigmoid's point at 0) is NaN; fzc leaves that rule out (docs/semantics.md)
    zero = X[:, 0] >= 1
    assert np.isnan(got[zero, 2]).all() and (want[zero, 2] == 0).all()
    got[zero, 2] = want[zero, 2]
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-4, equal_nan=True)


def test_fcl_carries_hybrids_and_tsukamoto_but_not_formulas_or_free_ranges():
    with pytest.raises(FzError) as e:
        interop.export_text(HYBRID, "fcl", "hy.fz")
    msg = str(e.value)
    assert "FCL cannot carry: output 't' has no range" in msg
    assert "the formula term 'half'" in msg
    text = HYBRID.replace("  output t\n", "  output t in [0, 1]\n").replace(
        "    half = formula(0.5*a)\n", "    half = constant(0.5)\n")
    fcl = interop.export_text(text, "fcl", "hy.fz").text
    assert "METHOD : COGS;" in fcl
    _same(text, interop.import_text(fcl, "hy.fcl").text, np.linspace(0, 1, 41)[:, None])


def test_a_dropped_formula_takes_the_rules_that_use_it_and_the_fcl_reads_back():
    text = HYBRID.replace("  output t\n", "  output t in [0, 1]\n")
    got = interop.export_text(text, "fcl", "hy.fz", lossy=True)
    assert "Function" not in got.text and "half" not in got.text
    back = interop.import_text(got.text, "hy.fcl").text  # reads back: no dangling term
    kept = text.replace("    half = formula(0.5*a)\n", "").replace(
        "  rule: if a is hi then m is big, t is half, k is somewhat down\n", "")
    _same(kept, back, np.linspace(0, 1, 41)[:, None])


def test_fis_refuses_hybrids_and_tsukamoto():
    text = HYBRID.replace("  output t\n", "  output t in [0, 1]\n")
    with pytest.raises(FzError) as e:
        interop.export_text(text, "fis", "hy.fz")
    msg = str(e.value)
    assert "the Tsukamoto output 'k'" in msg
    assert "the defuzzifier or aggregation of 't'" in msg
    # a hedged TSK conclusion is one of fuzzylite's codes (1.2: very), not refused
    assert "rule 1" not in msg


HELD_MAMDANI = """\
system held: mamdani
  resolution: 1000
  input x in [0, 10]
    lo = triangle(0, 2, 4)
    hi = triangle(6, 8, 10)
  output y in [0, 1]
    default: 0.5
    hold: yes
    small = triangle(0, 0.25, 0.5)
    big = triangle(0.5, 0.75, 1)
  output z in [0, 1]
    default: 0.1
    small = triangle(0, 0.25, 0.5)
  rule: if x is lo then y is small
  rule: if x is hi then y is big, z is small
"""


@pytest.mark.parametrize("fmt, says", [("fll", "lock-previous: true"), ("fis", "LockPrevious=1"),
                                       ("fcl", "DEFAULT := 0.5 | NC;")])
def test_hold_goes_out_to_each_format_and_back(fmt, says):
    """`hold: yes` is fuzzylite's lock-previous: FLL `lock-previous`, FIS (fuzzylite's)
    `LockPrevious=1`, FCL `DEFAULT := v | NC`; only the output that holds says it."""
    text = interop.export_text(HELD_MAMDANI, fmt, "held.fz").text
    assert text.count(says) == 1
    back = interop.import_text(text, f"held.{fmt}").text
    assert back.count("hold: yes") == 1
    X = np.array([[2.0], [5.0], [np.nan], [8.0], [5.0], [1.0]])
    want = fzc.load_text(HELD_MAMDANI).compile(backend="reference").batch(X)
    assert np.isclose(want[2, 0], want[0, 0]) and np.isclose(want[4, 0], want[3, 0])
    got = fzc.load_text(back).compile().batch(X)
    np.testing.assert_allclose(got, want, atol=1e-12, equal_nan=True)
    if fmt == "fll":
        fl = pytest.importorskip("fuzzylite")
        eng = fl.FllImporter().from_string(text)
        eng.input_variables[0].value = X[:, 0]
        eng.process()
        # fuzzylite also holds where x is NaN (.fz: NaN there, then held: the same)
        np.testing.assert_allclose(eng.output_variables[0].value, got[:, 0], atol=1e-9)


BLOCK_NORM_LET = """\
system S: mamdani
  and: min
  input a in [0, 1]
    lo = ramp(1, 0)
    hi = ramp(0, 1)
  let C = a is lo and a is hi
  output y in [0, 1]
    lo = triangle(0, 0.25, 0.5)
  block one
    and: product
    rule: if C then y is lo
    rule: if a is lo and a is hi then y is lo
"""


def test_a_named_condition_inline_in_a_block_with_its_own_and_is_refused():
    with pytest.raises(FzError) as e:
        interop.export_text(BLOCK_NORM_LET, "fll")
    d = e.value.diagnostics[0]
    assert d.line == 11 and "a named condition's 'and' (min, the system's) inline in a " \
        "block whose 'and' is product" in d.message
    assert len(e.value.diagnostics) == 1  # the block's own rule is written
    out = interop.export_text(BLOCK_NORM_LET, "fll", lossy=True).text
    assert "conjunction: AlgebraicProduct" in out and "rule: if C" not in out
    assert out.count("  rule: ") == 1


POINT_SETS = """\
system P: tsk 0
  defuzzify: weighted_sum
  input v in [0, 10]
    a = gauss(3, 0)
    b = gaussian(3, 0)
    c = bell(3, 0, 2)
    d = discrete(6, 0.2, 1, 0, 3, 1, 8, 0.5)
  output p in [0, 1]
    default: 0
  output q in [0, 1]
    default: 0
  output r in [0, 1]
    default: 0
  output s in [0, 1]
    default: 0
  rule 1: if v is a then p = 1
  rule 2: if v is b then q = 1
  rule 3: if v is c then r = 1
  rule 4: if v is d then s = 1
"""


def test_zero_width_sets_and_unsorted_points_mean_in_fuzzylite_what_they_mean_in_fz():
    # a Gaussian or bell of width 0 is 1 at its centre only (fuzzylite's own would
    # be 0/0 there); discrete points are read sorted by x (fuzzylite's as written)
    fll = interop.export_text(POINT_SETS, "fll", "p.fz").text
    assert fll.count("Rectangle 3 3") == 3 and "Discrete 1 0 3 1 6 0.2 8 0.5" in fll
    X = np.array([[3.0], [2.9], [0.0], [2.0], [4.0], [7.0]])
    _same(POINT_SETS, interop.import_text(fll, "p.fll").text, X)
    fl = pytest.importorskip("fuzzylite")
    eng = fl.FllImporter().from_string(fll)
    eng.input_variables[0].value = X[:, 0]
    eng.process()
    got = np.column_stack([v.value for v in eng.output_variables])
    np.testing.assert_allclose(got, fzc.load_text(POINT_SETS).compile().batch(X), atol=1e-12)


def test_an_unsorted_discrete_import_is_warned_of():
    fll = interop.export_text(POINT_SETS, "fll", "p.fz").text
    fll = fll.replace("Discrete 1 0 3 1 6 0.2 8 0.5", "Discrete 6 0.2 1 0 3 1 8 0.5")
    out = interop.import_text(fll, "p.fll")
    w = [d for d in out.warnings if "not sorted by x" in d.message]
    assert len(w) == 1 and "'d'" in w[0].message
    assert not any("not sorted" in d.message
                   for d in interop.import_text(fll.replace("6 0.2 1 0 3 1", "1 0 3 1 6 0.2"),
                                                "p.fll").warnings)


def test_an_input_named_x_beside_a_formula_term_cannot_go_to_fll():
    text = ("system xs: tsk 0\n  input x in [0, 10]\n    f = formula(x/10)\n"
            "  output y in [0, 1]\n    default: 0\n  rule 1: if x is f then y = 1\n")
    for fmt in ("fll", "fis"):
        with pytest.raises(FzError) as e:
            interop.export_text(text, fmt, "xs.fz")
        d = e.value.diagnostics[0]
        assert (d.line, d.col) == (2, 9) and f"kept by {fmt.upper()}'s Function terms" in d.message
    # without a formula term the name is fine
    plain = text.replace("formula(x/10)", "ramp(0, 10)")
    assert "InputVariable: x" in interop.export_text(plain, "fll", "xs.fz").text
