"""Terms and variables that fuzzylite has and .fz now says too (issue 4): each
built into a small FLL engine, imported, and compared row by row with
pyfuzzylite's own evaluation of the same FLL, through the reference and the
compiled kernel; then exported to FLL, read by pyfuzzylite and imported again.
"""

from __future__ import annotations

import numpy as np
import pytest

import fzc
from fzc import interop
from fzc.errors import FzError
from fll_checks import conforms
from kernel_checks import assert_matches
from test_interop_fll import HEAD, OUT, TSK_OUT, TSUKA_OUT

fl = pytest.importorskip("fuzzylite")

TSK = """\
Engine: e
InputVariable: a
  enabled: true
  range: 0.000 1.000
  lock-range: false
  term: lo Triangle 0.000 0.000 1.000
  term: hi Function {fi}
InputVariable: z
  enabled: true
  range: 0.000 1.000
  lock-range: false
  term: lo Ramp 1 0
OutputVariable: y
  enabled: true
  range: -5.000 5.000
  lock-range: false
  aggregation: none
  defuzzifier: WeightedAverage TakagiSugeno
  default: nan
  lock-previous: false
  term: c Constant 0.5
  term: f Function {fo}
RuleBlock:
  enabled: true
  conjunction: Minimum
  disjunction: Maximum
  implication: none
  activation: General
  rule: if a is lo then y is c
  rule: if a is hi or z is lo then y is f
"""


def grid(n_inputs, rng, lo=0.0, hi=1.0, n=60):
    X = rng.uniform(lo, hi, (n, n_inputs))
    edges = np.array([lo, hi, 0.5 * (lo + hi), 0.25])
    return np.vstack([X, np.stack([np.roll(edges, k)[:n_inputs] for k in range(4)])])


def assert_like_fuzzylite(text, X, atol=1e-9):
    """Import `text`, compare both backends with pyfuzzylite on X, export to FLL and
    compare again (pyfuzzylite reading the export, and fzc importing it). The .fz text."""
    return conforms(text, X, atol)


# ---------------------------------------------------------------- 1. formulas

FORMULAS = [
    ("x ^ 2 * 0.5 + (x % 0.3)", "a ^ z ^ 2 - (z % 0.25) + round(a * 4) / 4",
     "pow(x, 2)*0.5 + mod(x, 0.3)", "pow(a, pow(z, 2)) - mod(z, 0.25) + round(a*4)/4"),
    ("x * (x and 1) + 0", "(a and z) + (a or z) * 0.5 - !z",
     "x*logical_and(x, 1) + 0", "logical_and(a, z) + logical_or(a, z)*0.5 - logical_not(z)"),
    ("~x ^ 2 and x or 0.1", ".- a ** 2 + fmod(a - 0.5, 0.3) + log1p(z) + asinh(a) + "
     "acosh(1 + z) + atanh(z * 0.5)",
     "logical_or(logical_and(pow(-x, 2), x), 0.1)",
     "-pow(a, 2) + fmod(a - 0.5, 0.3) + log1p(z) + asinh(a) + acosh(1 + z) + atanh(z*0.5)"),
    ("gt(x, 0.5) or lt(x, 0.1) and !eq(x, 0)", "(a - 0.5) % .- 0.3 + max(a, z) ^ 0.5 * pi",
     "logical_or(gt(x, 0.5), logical_and(lt(x, 0.1), logical_not(eq(x, 0))))",
     "mod(a - 0.5, -0.3) + pow(max(a, z), 0.5)*3.141592653589793"),
]


@pytest.mark.parametrize("fi, fo, want_i, want_o", FORMULAS)
def test_formula_operators_are_fz_functions_with_fuzzylites_values(fi, fo, want_i, want_o):
    text = TSK.format(fi=fi, fo=fo)
    out = assert_like_fuzzylite(text, grid(2, np.random.default_rng(3)))
    assert f"hi = formula({want_i})" in out and f"f = formula({want_o})" in out


def test_operators_are_written_back_as_fuzzylites():
    out = interop.import_text(TSK.format(fi="x % 2 and !x or x ^ 2", fo="a"), "e.fll").text
    fll = interop.export_text(out, "fll", "e.fz").text
    assert "term: hi Function ((((x % 2) and !(x)) or pow(x, 2)))" not in fll
    assert "term: hi Function (((x % 2) and !(x)) or pow(x, 2))" in fll


def test_a_formula_with_an_operator_fuzzylite_lacks_is_still_refused():
    with pytest.raises(FzError) as e:
        interop.import_text(TSK.format(fi="x < 2", fo="a"), "e.fll")
    assert "the operator '<'" in str(e.value) and e.value.diagnostics[0].line == 7


NEW_FUNCTIONS = """
system newf: tsk 0
  input a in [-2, 2]
    lo = formula(logical_or(lt(x, -1), logical_and(x, logical_not(gt(x, 1)))))
    m = formula(clip(mod(x, 0.7) + fmod(x, 0.3) + round(x*2)/4, 0, 1))
  input b in [-1, 1]
    h = formula(clip(abs(atanh(x*0.9)) + log1p(abs(x)) + asinh(x) + acosh(1 + abs(x)), 0, 1))
  let d = mod(a, b) + fmod(a, b) + round(a - b) + logical_and(a, b)
  output y in [-10, 10]
    f = formula(d + mod(a, 0) + logical_or(a, b))
  rule: if a is lo then y = 1
  rule: if a is m and b is h then y is f
  rule: if b is h then y = -2
"""


def test_the_new_functions_compile_to_the_references_values():
    """The kernel against the reference on rows with NaN, infinities, zeros,
    halves (round to even) and divisions by zero."""
    m = fzc.load_text(NEW_FUNCTIONS, "newf.fz")
    rng = np.random.default_rng(8)
    X = np.vstack([rng.uniform(-3, 3, (200, 2)), [[0.5, 0.5], [1.5, -0.5], [2.5, 0], [0, 0],
                                                  [np.nan, 0.5], [0.5, np.nan], [np.inf, 1],
                                                  [-np.inf, -1], [1, np.inf], [-0.5, 0.25]]])
    assert_matches(m.system(), m.compile().batch(X), X)


# ---------------------------------------------------------------- 2. disabled

DISABLED = """Engine: e
InputVariable: a
  enabled: true
  range: 0.000 1.000
  lock-range: false
  term: lo Triangle 0.000 0.000 1.000
  term: hi Triangle 0.000 1.000 1.000
InputVariable: z
  enabled: false
  range: 0.000 1.000
  lock-range: false
  term: lo Ramp 1 0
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
OutputVariable: w
  enabled: false
  range: 0.000 1.000
  lock-range: false
  aggregation: Maximum
  defuzzifier: Centroid 100
  default: 0.3
  lock-previous: false
  term: a Triangle 0.000 0.250 0.500
OutputVariable: t
  enabled: true
  range: 0.000 1.000
  lock-range: false
  aggregation: none
  defuzzifier: WeightedAverage TakagiSugeno
  default: nan
  lock-previous: false
  term: c Constant 0.2
  term: f Function a * 2 + z
RuleBlock: one
  enabled: true
  conjunction: Minimum
  disjunction: Maximum
  implication: Minimum
  activation: General
  rule: if a is lo then y is a and w is a and t is c
  rule: if a is hi or z is lo then y is b and t is f
  rule: if a is very hi and z is not lo then y is a and t is c
RuleBlock: two
  enabled: false
  conjunction: Minimum
  disjunction: Maximum
  implication: Minimum
  activation: General
  rule: if a is hi then y is a and t is f
"""


def test_disabled_inputs_outputs_and_blocks_give_fuzzylites_results():
    """A disabled input's conditions are 0 (hedges, not and NaN alike) while formulas
    read its value; a disabled output is NaN (no default) and concludes nothing; a
    disabled block's rules never fire."""
    X = np.vstack([grid(2, np.random.default_rng(2)), [[np.nan, 0.5], [0.5, np.nan]]])
    out = assert_like_fuzzylite(DISABLED, X)
    assert "  input z in [0, 1]\n    clip: no\n    enabled: no\n" in out
    assert "    default: 0.3\n    clip: no\n    enabled: no\n" in out
    assert "  block two\n    enabled: no\n    rule:" in out
    fll = interop.export_text(out, "fll", "e.fz").text
    assert fll.count("enabled: false") == 3 and "default: 0.3" in fll
    assert interop.import_text(fll, "again.fll").text == out


def test_disabled_goes_to_fcl_and_fis_and_back():
    text = DISABLED.split("OutputVariable: t")[0] + "RuleBlock: one" + \
        DISABLED.split("RuleBlock: one")[1].replace(" and t is c", "").replace(" and t is f", "")
    out = interop.import_text(text.replace("Centroid 100", "Centroid 1000"), "e.fll").text
    X = grid(2, np.random.default_rng(4))
    want = fzc.load_text(out).compile(backend="reference").batch(X)
    fcl = interop.export_text(out, "fcl", "e.fz").text
    assert fcl.count("ENABLED : FALSE;") == 3
    fis = interop.export_text(out, "fis", "e.fz", lossy=True)  # FIS has no blocks
    assert fis.text.count("Enabled=0") == 2
    assert "the disabled rule block 'two'" in fis.warnings[0].message
    for fmt, t in (("fcl", fcl), ("fis", fis.text)):
        back = interop.import_text(t, "b." + fmt).text
        np.testing.assert_allclose(fzc.load_text(back).compile().batch(X), want,
                                   equal_nan=True, atol=1e-12)


def test_enabled_formats_back_and_diffs_as_a_setting():
    from fzc.diff import diff_files
    from fzc.format import format_file
    from fzc.parse import parse
    out = interop.import_text(DISABLED, "e.fll").text
    assert parse(format_file(parse(out))) == parse(out)
    assert "enabled: no" in format_file(parse(out))
    on = out.replace("    enabled: no\n", "")
    changes = diff_files(parse(on), parse(out))
    assert len(changes) == 3 and all(c.kind == "setting" and c.action == "added"
                                     for c in changes), changes


def test_a_condition_on_a_disabled_output_imports_as_it_is():
    # its degree is 0, as in fuzzylite (more in tests/test_interop_gaps.py)
    text = DISABLED.replace("rule: if a is hi then y is a and t is f",
                            "rule: if w is a then y is a").replace(
        "RuleBlock: two\n  enabled: false", "RuleBlock: two\n  enabled: true")
    assert "if w is a then y is a" in interop.import_text(text, "e.fll").text


DISABLED_FZ = """
system dis: mamdani
  input a in [0, 1]
    lo = triangle(0, 0, 1)
    hi = triangle(0, 1, 1)
  input z in [0, 1]
    enabled: no
    lo = ramp(1, 0)
    hi = ramp(0, 1)
  output y in [0, 1]
    a = triangle(0, 0.25, 0.5)
    b = triangle(0.5, 0.75, 1)
  output w in [0, 1]
    enabled: no
    hold: yes
    default: 0.5
    a = triangle(0, 0.25, 0.5)
  output t in [-1, 3]
    defuzzify: weighted_average
    f = formula(a*2 + z)
  block one
    activation: highest 1
    rule: if a is lo or z is very lo then w is a
    rule: if a is hi or not z is lo then y is b, t is f
  block two
    enabled: no
    rule: if a is hi then y is a, t = 3
  block three = mirror two(a = z)
"""


def test_disabled_compiles_to_the_references_values():
    from kernel_checks import probe_inputs
    m = fzc.load_text(DISABLED_FZ, "dis.fz")
    X = probe_inputs(m.system(), np.random.default_rng(5), 300)
    got = m.compile().batch(X)
    want = assert_matches(m.system(), got, X)
    assert np.isnan(want[:, 1]).all()


# ---------------------------------------------------------------- 3. infinities

INF_TERMS = {  # kind: parameters with infinities fuzzylite computes (IEEE arithmetic)
    "Triangle": ["0 inf 1", "-inf 0.5 -inf", "inf 0.5 1"], "Trapezoid": ["0 inf inf 1"],
    "Gaussian": ["0 inf", "inf 0.3", "0.5 inf"], "GaussianProduct": ["-inf 0.1 0.7 inf"],
    "Bell": ["0.5 inf 2", "0.5 0.2 inf"], "Sigmoid": ["inf 3", "0.5 inf"],
    "SigmoidDifference": ["0.2 inf -inf 0.8"], "SigmoidProduct": ["0.2 -inf 10 0.8"],
    "Ramp": ["-inf 1", "0 inf"], "SShape": ["0 inf"], "ZShape": ["-inf 1", "0 inf"],
    "PiShape": ["0 inf 0.7 1"], "Spike": ["0.5 inf", "inf 1"], "Cosine": ["0.5 inf", "inf 1"],
    "Concave": ["inf 1", "-inf 1"], "SemiEllipse": ["0.2 inf", "-inf 0.5"],
    "Arc": ["inf 1", "0 inf", "0 -inf"], "Binary": ["inf 1"], "Rectangle": ["0.2 inf"],
    "Discrete": ["-inf 0 0.5 1 inf 0.2", "0 inf 1 0"]}
INF_X = np.array([[v] for v in (-1e9, -1, 0, 0.1, 0.2, 0.25, 0.5, 0.7, 0.8, 0.9, 1, 2,
                                1e9)])


def _one_term(kind, params):
    """An engine whose output is the membership of x in the term (a weighted sum
    with an always-firing rule of value 0)."""
    return (HEAD.replace("term: hi Triangle 0.000 1.000 1.000",
                         f"term: hi {kind} {params}\n  term: one Rectangle -inf inf")
            + TSK_OUT.replace("WeightedAverage", "WeightedSum").replace(
                "term: half Constant 0.500", "term: zero Constant 0")
            + "RuleBlock:\n  enabled: true\n  conjunction: none\n  disjunction: none\n"
              "  implication: none\n  activation: General\n"
              "  rule: if x is hi then t is one\n  rule: if x is one then t is zero\n")


@pytest.mark.parametrize("kind, params", [(k, p) for k, ps in INF_TERMS.items() for p in ps])
def test_infinite_term_parameters_are_fuzzylites_values(kind, params):
    # where the membership is a number: fuzzylite's rules take a NaN or infinite one
    # as 0 or 1 (docs/interop.md)
    t = fl.TermFactory().construct(kind)
    t.configure(params)
    with np.errstate(all="ignore"):
        mu = np.array([float(np.asarray(t.membership(x)).reshape(-1)[0]) for x in INF_X[:, 0]])
    out = assert_like_fuzzylite(_one_term(kind, params), INF_X[np.isfinite(mu)])
    assert "inf" in out.split("hi = ")[1].split("\n")[0]
    # at x = +-inf (NaN memberships, inf/inf, which .fz propagates: docs/interop.md) and
    # NaN, the kernel computes the reference's values
    m = fzc.load_text(out)
    X = np.vstack([INF_X, [[np.inf], [-np.inf], [np.nan]]])
    assert_matches(m.system(), m.compile().batch(X), X)


def test_an_infinite_parameter_in_a_mamdani_output_term_and_a_check():
    text = (HEAD + OUT.replace("term: b Triangle 0.500 0.750 1.000",
                               "term: b Triangle 0.500 0.750 inf\n  term: c Gaussian 0.6 inf")
            + "RuleBlock:\n  enabled: true\n  conjunction: Minimum\n  disjunction: Maximum\n"
              "  implication: Minimum\n  activation: General\n"
              "  rule: if x is lo then y is a\n  rule: if x is hi then y is b\n"
              "  rule: if x is very hi then y is c\n")
    assert_like_fuzzylite(text, grid(1, np.random.default_rng(6)))
    m = fzc.load_text(interop.import_text(text, "e.fll").text)
    X = np.vstack([grid(1, np.random.default_rng(7), -1, 2, 200), [[np.nan], [np.inf]]])
    assert_matches(m.system(), m.compile().batch(X), X)


RANGES = [  # (which variable, its range, its lock-range)
    ("x", "-inf inf", "true"), ("x", "0.2 inf", "true"), ("x", "-inf 0.6", "false"),
    ("y", "-inf 1.000", "false"), ("y", "0.000 inf", "true"), ("y", "0.500 0.500", "false"),
    ("y", "0.500 0.500", "true"), ("t", "0.000 inf", "true"), ("t", "0.600 0.600", "true"),
    ("t", "-inf 0.7", "true"), ("k", "0.500 0.500", "false"), ("k", "-inf inf", "true"),
    ("k", "0.2 inf", "true")]


@pytest.mark.parametrize("var, rng, lock", RANGES)
def test_infinite_and_one_point_ranges_give_fuzzylites_results(var, rng, lock):
    """fuzzylite's range only clips (lock-range), but for a Mamdani output: an infinite
    or one-point range gives NaN (then the default)."""
    block = ("RuleBlock:\n  enabled: true\n  conjunction: Minimum\n  disjunction: Maximum\n"
             "  implication: Minimum\n  activation: General\n"
             "  rule: if x is lo then y is a and t is one and k is up\n"
             "  rule: if x is hi then y is b and t is half and k is arc\n")
    parts = {"x": HEAD, "y": OUT.replace("default: nan", "default: 0.4"), "t": TSK_OUT,
             "k": TSUKA_OUT.replace("defuzzifier: WeightedAverage",
                                    "defuzzifier: WeightedAverage Tsukamoto")}
    text = parts[var]
    start = text.index("range: ")
    end = text.index("\n", text.index("lock-range: "))
    parts[var] = text[:start] + f"range: {rng}\n  lock-range: {lock}" + text[end:]
    full = parts["x"] + parts["y"] + parts["t"] + parts["k"] + block
    X = grid(1, np.random.default_rng(9), -0.5, 1.5)  # (a NaN x: docs/interop.md)
    out = assert_like_fuzzylite(full, X)
    m = fzc.load_text(out)
    X = np.vstack([X, [[np.nan], [np.inf], [-np.inf]]])
    got = m.compile().batch(X)
    np.testing.assert_allclose(got, m.compile(backend="reference").batch(X), rtol=1e-12,
                               equal_nan=True)


# ---------------------------------------------------------------- 4. term kinds


def test_constant_and_linear_membership_functions_are_formulas():
    """fuzzylite's Constant is its value for every x, its Linear the sum of the
    inputs' values times the coefficients: `formula(...)` terms of the same value."""
    a = HEAD.replace("InputVariable: x", "InputVariable: a")  # (fuzzylite's Function
    text = (a.replace("term: hi Triangle 0.000 1.000 1.000",  # reserves the name x)
                      "term: hi Linear 0.5 -0.25 0.1\n  term: c Constant 0.3\n"
                      "  term: n Constant -0.2")
            + HEAD.replace("Engine: e\n", "").replace("InputVariable: x", "InputVariable: z")
            + OUT.replace("term: b Triangle 0.500 0.750 1.000", "term: b Constant 0.6")
            + "RuleBlock:\n  enabled: true\n  conjunction: Minimum\n  disjunction: Maximum\n"
              "  implication: Minimum\n  activation: General\n"
              "  rule: if a is lo or z is hi then y is a\n  rule: if a is hi then y is b\n"
              "  rule: if a is c and z is lo then y is b\n"
              "  rule: if a is n or z is lo then y is a\n")
    out = assert_like_fuzzylite(text, grid(2, np.random.default_rng(12), -0.5, 1.5))
    assert "hi = formula(0.5*a + -0.25*z + 0.1)" in out and "n = formula(-0.2)" in out
    assert "c = 0.3*rectangle(-inf, inf)" in out and "b = 0.6*rectangle(-inf, inf)" in out


def test_a_linear_membership_function_of_a_mamdani_output_warns_at_its_line():
    # its value at every point of the axis (tests/test_interop_rowterms.py); here the
    # engine's input is called x, which a formula on the output would read as the axis
    text = HEAD + OUT.replace("term: b Triangle 0.500 0.750 1.000", "term: b Linear 1 0") + \
        "RuleBlock:\n  enabled: true\n  conjunction: Minimum\n  disjunction: Maximum\n" \
        "  implication: Minimum\n  activation: General\n  rule: if x is hi then y is b\n"
    with pytest.raises(FzError) as e:
        interop.import_text(text, "e.fll")
    assert "reading the input 'x'" in str(e.value)
    assert e.value.diagnostics[0].line == 17


TSK_MF = """\
OutputVariable: t
  enabled: true
  range: -1.000 2.000
  lock-range: false
  aggregation: {agg}
  defuzzifier: {defuzz} TakagiSugeno
  default: nan
  lock-previous: false
  term: one Constant 1.000
  term: tri Triangle 0.000 0.500 1.000
  term: up Ramp 0.2 0.9 0.8
  term: steps Discrete 0 1 0.5 0.2 1 0.7
"""
TSK_MF_BLOCK = """\
RuleBlock:
  enabled: true
  conjunction: AlgebraicProduct
  disjunction: Maximum
  implication: none
  activation: General
  rule: if x is lo then t is tri
  rule: if x is hi then t is up
  rule: if x is very hi then t is tri
  rule: if x is lo and x is hi then t is steps
  rule: if x is somewhat lo then t is somewhat one
"""


@pytest.mark.parametrize("agg, defuzz", [("none", "WeightedAverage"),
                                         ("Maximum", "WeightedAverage"),
                                         ("AlgebraicSum", "WeightedSum")])
def test_membership_terms_on_a_tsk_output_conclude_the_membership_of_the_degree(agg, defuzz):
    """fuzzylite's TakagiSugeno z = T(w), w the degree of T's activations joined by the
    aggregation (none: their sum): `y is T` for such a term, one share per term."""
    text = HEAD + TSK_MF.format(agg=agg, defuzz=defuzz) + TSK_MF_BLOCK
    out = assert_like_fuzzylite(text, grid(1, np.random.default_rng(13), -0.2, 1.2))
    assert "tri = triangle(0, 0.5, 1)" in out and "up = 0.8*ramp(0.2, 0.9)" in out
    assert "    aggregation: " in out  # the shares of a term are joined
    m = fzc.load_text(out)
    X = np.vstack([grid(1, np.random.default_rng(14), -1, 2, 200), [[np.nan]]])
    assert_matches(m.system(), m.compile().batch(X), X)


def test_membership_terms_on_a_tsk_output_do_not_go_to_fis_or_fcl():
    out = interop.import_text(HEAD + TSK_MF.format(agg="none", defuzz="WeightedAverage")
                              + TSK_MF_BLOCK, "e.fll").text
    for fmt, needle in (("fis", "the membership terms of the TSK output 't'"),
                        ("fcl", "the membership term 'tri' of the TSK output 't'")):
        with pytest.raises(FzError) as e:
            interop.export_text(out, fmt, "e.fz")
        assert needle in str(e.value)


def test_a_tsk_formula_reads_x_as_the_degree():
    """fuzzylite's Function on a TakagiSugeno output is a function of the activation
    degree x (and the variables): `formula(...)` with x the (joined) strength."""
    text = HEAD.replace("InputVariable: x", "InputVariable: a").replace(
        "term: hi Triangle 0.000 1.000 1.000", "term: hi Triangle 0.000 1.000 1.000") + \
        TSK_MF.format(agg="none", defuzz="WeightedAverage").replace(
            "term: tri Triangle 0.000 0.500 1.000", "term: tri Function x ^ 2 + a * x") + \
        TSK_MF_BLOCK.replace("x is", "a is")
    out = assert_like_fuzzylite(text, grid(1, np.random.default_rng(15), -0.2, 1.2))
    assert "tri = formula(pow(x, 2) + a*x)" in out and "aggregation: unbounded_sum" in out
    m = fzc.load_text(out)
    X = np.vstack([grid(1, np.random.default_rng(16), -1, 2, 100), [[np.nan]]])
    assert_matches(m.system(), m.compile().batch(X), X)
