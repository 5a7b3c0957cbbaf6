"""fuzzylite's outputs that `.fz` could not say before (docs/interop.md), now
imported with pyfuzzylite's results:

1. a default that is a number where the value is NaN: fuzzylite's
   `OutputVariable.defuzzify` replaces a NaN value by the default (after
   lock-previous), so an infinite Constant or Linear value, whose 0 * inf at a
   rule of strength 0 makes the weighted average NaN, gives the default there.
   `.fz`'s `default:` is for rows where no rule fires; the output setting
   `nan_default: yes` makes a NaN value the default too, and import writes it
   where an output's terms can make its value NaN.
2. infinite (and other out-of-[0, 1]) Constants on a Mamdani output under every
   defuzzifier: fuzzylite's `Aggregated` starts from 0 (`max(0, -inf)` is 0),
   its Smallest/LargestOfMaximum give NaN where no point is a positive maximum,
   and its Bisector's total is the running sum's last; `.fz` now does the same
   (the same results as before wherever memberships lie in [0, 1]). fuzzylite's
   DrasticProduct, DrasticSum and NilpotentMaximum are not `.fz`'s outside
   [0, 1] or on NaN: there such a Constant stays refused.
4. an Automatic weighted defuzzifier over membership functions that are not
   all monotonic (fuzzylite's "inverse Tsukamoto"): fuzzylite infers the type
   from the terms the rules conclude and, for these, concludes each term's
   membership of its degree, z = T(w): `.fz`'s membership terms on a TSK output.
   Terms of two types concluded together are a TypeError in fuzzylite, an
   import error here.

Each engine is evaluated by pyfuzzylite row by row and by fzc's reference
evaluator and compiled kernel (tests/fll_checks.py), then exported to FLL and
read back by both.
"""

from __future__ import annotations

import numpy as np
import pytest

import fzc
from fzc import interop
from fzc.errors import FzError

fl = pytest.importorskip("fuzzylite")

from fll_checks import two_inputs  # noqa: E402
from fll_checks import close, conforms, fuzzylite_rows, pair_grid, rule_block  # noqa: E402

HEAD = two_inputs('u')

FINITE = ("a Triangle 0.000 0.250 0.500", "b Triangle 0.250 0.500 0.750")


def mamdani(defuzz="Centroid", agg="Maximum", default="0.3", terms=("c Constant inf",
            "d Constant -inf"), lock=False) -> str:
    return f"""\
OutputVariable: z
  enabled: true
  range: 0.000 1.000
  lock-range: {'true' if lock else 'false'}
  aggregation: {agg}
  defuzzifier: {defuzz} 200
  default: {default}
  lock-previous: false
""" + "".join(f"  term: {t}\n" for t in FINITE + tuple(terms))


def tsk(defuzz="WeightedAverage", default="0.5", lock=False) -> str:
    return f"""\
OutputVariable: t
  enabled: true
  range: -1.000 2.000
  lock-range: {'true' if lock else 'false'}
  aggregation: none
  defuzzifier: {defuzz} TakagiSugeno
  default: {default}
  lock-previous: false
  term: a Constant inf
  term: m Constant -inf
  term: b Linear inf -0.300 0.100
  term: c Constant 0.400
"""


def block(rules, imp="Minimum") -> str:
    return rule_block(rules, imp=imp)


def grid() -> np.ndarray:
    return pair_grid(11)


# rules where a rule of strength 0 implies an infinite set, alone or with others
INF_RULES = [["if u is lo then z is a", "if v is hi then z is c",
              "if u is hi and v is lo then z is d"],
             ["if u is hi then z is d"], ["if u is hi then z is c"],
             ["if u is lo then z is c", "if v is hi then z is d"]]

# ---------------------------------------------------------------- 1. NaN -> default


@pytest.mark.parametrize("defuzz", ["WeightedAverage", "WeightedSum"])
@pytest.mark.parametrize("lock", [False, True])
def test_infinite_tsk_values_with_a_default_take_it_where_the_value_is_nan(defuzz, lock):
    rules = ["if u is lo then t is a", "if u is hi and v is lo then t is b",
             "if v is hi then t is m", "if u is hi then t is c"]
    got = conforms(HEAD + tsk(defuzz, lock=lock) + block(rules), grid())
    assert "a = formula(inf)" in got and "b = formula(inf*u + -0.3*v + 0.1)" in got
    assert "    default: 0.5\n" in got and "    nan_default: yes\n" in got


def test_a_default_of_nan_needs_no_nan_default():
    got = conforms(HEAD + tsk(default="nan") + block(["if u is lo then t is a",
                                                       "if v is hi then t is c"]), grid())
    assert "nan_default" not in got


@pytest.mark.parametrize("defuzz", ["Centroid", "MeanOfMaximum"])
@pytest.mark.parametrize("imp", ["Minimum", "AlgebraicProduct", "BoundedDifference"])
def test_infinite_mamdani_constants_with_a_default(defuzz, imp):
    for rules in INF_RULES[:2]:  # the kernel on the first, fullest set of rules
        got = conforms(HEAD + mamdani(defuzz) + block(rules, imp), grid(),
                       kernel=rules is INF_RULES[0])
        assert "c = formula(inf)" in got and "nan_default: yes" in got


def test_nan_default_in_fz():
    text = """\
system s: tsk 0
  input a in [0, 1]
    lo = ramp(1, 0)
    hi = ramp(0, 1)
  output y in [0, 1]
    big = formula(inf)
    default: 0.3
    nan_default: yes
  output h in [0, 1]
    big = formula(inf)
    default: 0.3
    hold: yes
    nan_default: yes
  rule 1: if a is lo then y is big, h is big
  rule 2: if a is hi then y = 0.5, h = 0.5
"""
    X = np.array([[0.0], [1.0], [0.5], [np.nan], [1.0]])
    ref = fzc.load_text(text).compile(backend="reference").batch(X)
    assert close(fzc.load_text(text).compile(backend="numba").batch(X), ref)
    # rule 1 at strength 0 gives 0 * inf: NaN, the default (a held output holds)
    assert close(ref[:, 0], [1.0, 0.3, 1.0, 0.3, 0.3])
    assert close(ref[:, 1], [1.0, 1.0, 1.0, 1.0, 1.0])
    plain = fzc.load_text(text.replace("nan_default: yes", "nan_default: no"))
    assert close(plain.compile(backend="reference").batch(X)[:, 0],
                 [1.0, np.nan, 1.0, np.nan, np.nan])
    assert close(plain.compile(backend="numba").batch(X)[:, 0],
                 [1.0, np.nan, 1.0, np.nan, np.nan])
    # every format's default is fuzzylite's: a NaN value becomes it too
    free = text.replace("    hold: yes\n", "")
    for fmt in ("fll", "fis", "fcl"):
        assert "0.3" in interop.export_text(free, fmt, "s.fz").text
    fll = interop.export_text(free, "fll", "s.fz").text
    want = fzc.load_text(free).compile(backend="reference").batch(X[:3])
    assert close(want[:, 1], [1.0, 0.3, 1.0]) and close(fuzzylite_rows(fll, X[:3]), want)
    again = interop.import_text(fll, "s.fll").text
    assert again.count("nan_default: yes") == 2


def test_nan_default_is_checked_and_formatted():
    from fzc.format import format_text
    text = """\
system s: mamdani
  input a in [0, 1]
    lo = ramp(1, 0)
  output y in [0, 1]
    A = triangle(0, 0.5, 1)
    nan_default: yes
    default: 0.5
  rule 1: if a is lo then y is A
"""
    out = format_text(text)
    assert "nan_default: yes" in out and format_text(out) == out
    assert fzc.load_text(out).system().outputs[0].settings == \
        fzc.load_text(text).system().outputs[0].settings
    with pytest.raises(FzError) as e:
        fzc.load_text(text.replace("nan_default: yes", "nan_default: maybe"))
    assert "unknown 'nan_default' value 'maybe'" in str(e.value)
    with pytest.raises(FzError) as e:
        fzc.load_text(text.replace("  output y", "  nan_default: yes\n  output y"))
    assert "'nan_default' is a setting of an output" in str(e.value)


# ---------------------------------------------------------------- 2. Mamdani searches


@pytest.mark.parametrize("defuzz", ["Bisector", "SmallestOfMaximum", "LargestOfMaximum"])
@pytest.mark.parametrize("imp, agg", [("Minimum", "Maximum"), ("AlgebraicProduct", "UnboundedSum"),
                                      ("BoundedDifference", "BoundedSum")])
def test_infinite_constants_under_the_searching_defuzzifiers(defuzz, imp, agg):
    for rules in (INF_RULES[0], INF_RULES[3]):
        got = conforms(HEAD + mamdani(defuzz, agg) + block(rules, imp), grid(),
                       kernel=rules is INF_RULES[0])
        assert "d = formula(-inf)" in got


@pytest.mark.parametrize("defuzz", ["SmallestOfMaximum", "LargestOfMaximum", "MeanOfMaximum",
                                    "Bisector"])
def test_infinite_constants_with_a_default_of_nan(defuzz):
    got = conforms(HEAD + mamdani(defuzz, default="nan") + block(INF_RULES[1]), grid())
    assert "nan_default" not in got


@pytest.mark.parametrize("defuzz, agg", [
    ("Centroid", "BoundedSum"), ("Centroid", "AlgebraicSum"), ("Bisector", "Maximum"),
    ("Bisector", "NormalizedSum"), ("SmallestOfMaximum", "AlgebraicSum"),
    ("SmallestOfMaximum", "Maximum"), ("LargestOfMaximum", "BoundedSum"),
    ("MeanOfMaximum", "AlgebraicSum")])
def test_constants_outside_0_1_start_the_aggregate_at_0(defuzz, agg):
    # -0.5 alone is 0 under Maximum (fuzzylite's max(0, -0.5)), a set with no positive
    # maximum under AlgebraicSum (NaN: the default); 2 is clipped to 1 by BoundedSum
    terms = ("c Constant -0.5", "d Constant 2")
    sets = (["if u is hi then z is c"], ["if u is lo then z is a", "if v is hi then z is d"],
            ["if u is lo then z is c", "if v is hi then z is d", "if u is hi then z is b"])
    for rules in sets:  # the kernel on the last, which concludes all three
        got = conforms(HEAD + mamdani(defuzz, agg, terms=terms) + block(rules), grid(),
                       kernel=rules is sets[-1])
        assert "c = formula(-0.5)" in got and "d = 2*rectangle(-inf, inf)" in got


def test_the_aggregate_starts_at_0_in_fz():
    text = """\
system s: mamdani
  aggregation: {agg}
  defuzzify: {d}
  input a in [0, 1]
    lo = ramp(1, 0)
    hi = ramp(0, 1)
  output y in [0, 1]
    neg = formula(-0.5 + 0*x)
    two = 2*triangle(0, 0.2, 0.6)
    A = triangle(0.4, 0.7, 1)
    default: 0.25
  rule 1: if a is lo then y is neg
  rule 2: if a is hi then y is two
  rule 3: if a is hi then y is A with 0.5
"""
    X = np.linspace(0, 1, 11)[:, None]
    # the kernel for each aggregation and each defuzzifier once (a kernel compiles
    # in seconds; the reference, which the FLL tests above hold to fuzzylite, for all)
    kernel = {("max", "centroid"), ("bounded_sum", "bisector"),
              ("unbounded_sum", "smallest_of_maximum"), ("probor", "largest_of_maximum"),
              ("max", "mean_of_maximum")}
    for agg in ("max", "bounded_sum", "unbounded_sum", "probor"):
        for d in ("centroid", "bisector", "smallest_of_maximum", "largest_of_maximum",
                  "mean_of_maximum"):
            m = fzc.load_text(text.format(agg=agg, d=d))
            ref = m.compile(backend="reference").batch(X)
            if (agg, d) in kernel:
                assert close(m.compile(backend="numba").batch(X), ref), (agg, d)
            if agg == "max":  # -0.5 is below the 0 it starts from: row 0 is the default
                assert ref[0, 0] == 0.25
            if (agg, d) == ("unbounded_sum", "smallest_of_maximum"):
                assert np.isnan(ref[0, 0])  # no positive maximum: NaN


def test_the_bisector_total_is_the_running_sum():
    # a plateau, where which of two points is nearer one half depends on the last bit
    # of the total: fuzzylite's is the running sum's last (numpy's pairwise sum is not)
    terms = ("c Constant 0.7", "d Constant 0.1")
    text = HEAD + mamdani("Bisector", "UnboundedSum", default="nan", terms=terms) + block(
        ["if u is lo then z is a", "if v is hi then z is c"])
    conforms(text, grid())


@pytest.mark.parametrize("norms", [("DrasticProduct", "Maximum"), ("Minimum", "DrasticSum"),
                                   ("AlgebraicProduct", "NilpotentMaximum")])
def test_what_stays_refused(norms):
    imp, agg = norms
    text = HEAD + mamdani("Centroid", agg) + block(INF_RULES[0], imp)
    with pytest.raises(FzError) as e:
        interop.import_text(text, "e.fll")
    msg = str(e.value)
    assert "a Constant outside [0, 1] (inf) on a Mamdani output whose" in msg
    assert ("implication is DrasticProduct" if imp == "DrasticProduct" else
            f"aggregation is {agg}") in msg
    assert "e.fll:25:9" in msg  # at the term
    # the same norms over memberships in [0, 1] are fine
    ok = HEAD + mamdani("Centroid", agg, terms=("c Constant 0.6",)) + block(
        ["if u is lo then z is a", "if v is hi then z is c"], imp)
    conforms(ok, grid())


# ---------------------------------------------------------------- 4. inverse Tsukamoto


def weighted(defuzz: str, terms, agg: str = "none", default: str = "nan") -> str:
    return f"""\
OutputVariable: t
  enabled: true
  range: -1.000 2.000
  lock-range: false
  aggregation: {agg}
  defuzzifier: {defuzz}
  default: {default}
  lock-previous: false
""" + "".join(f"  term: {t}\n" for t in terms)


MEMBERSHIPS = ("tri Triangle 0 0.5 1", "gau Gaussian 0.3 0.2", "bel Bell 0.5 0.2 2",
               "up Ramp 0 1", "k Constant 0.4")


@pytest.mark.parametrize("defuzz", ["WeightedAverage", "WeightedSum"])
@pytest.mark.parametrize("agg", ["none", "Maximum"])
def test_inverse_tsukamoto_is_the_membership_of_the_degree(defuzz, agg):
    # Automatic over membership functions not all monotonic: fuzzylite infers no
    # Tsukamoto type and concludes each term's membership of its (joined) degree
    rules = ["if u is lo then t is tri", "if v is hi then t is gau",
             "if u is hi and v is lo then t is bel", "if v is lo then t is tri"]
    got = conforms(HEAD + weighted(defuzz, MEMBERSHIPS, agg) + block(rules), grid())
    assert "tri = triangle(0, 0.5, 1)" in got and "up = ramp(0, 1)" in got
    assert ("aggregation: max" in got) == (agg == "Maximum")


def test_the_type_is_inferred_from_the_concluded_terms():
    # only Constant concluded: TakagiSugeno, whatever else the output declares
    got = conforms(HEAD + weighted("WeightedAverage", MEMBERSHIPS) + block(
        ["if u is lo then t is k", "if v is hi then t is k"]), grid())
    assert "k = constant(0.4)" in got
    # terms of two types concluded: fuzzylite raises TypeError; refused, at the defuzzifier
    for other in ("up", "k"):
        text = HEAD + weighted("WeightedAverage", MEMBERSHIPS) + block(
            ["if u is lo then t is tri", f"if v is hi then t is {other}"])
        with pytest.raises(TypeError):
            fuzzylite_rows(text, grid()[:1])
        with pytest.raises(FzError) as e:
            interop.import_text(text, "e.fll")
        assert "e.fll:19:3: error: output 't': its weighted defuzzifier's type is Automatic" \
            in str(e.value) and "fuzzylite cannot infer one" in str(e.value)
