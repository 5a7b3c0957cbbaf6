"""fuzzylite constructs that `.fz` could not express before (docs/interop.md,
"What .fz cannot express yet"), now imported with pyfuzzylite's outputs:

- a condition on a disabled output: pyfuzzylite's `Antecedent.activation_degree`
  gives a proposition on a disabled variable 0 before it looks at the term or
  the hedges (`y is not A`, `y is any` are 0 too). `.fz` reads `y is T` on an
  output that says `enabled: no` the same way (as on a disabled input), so the
  proposition is imported as it is, and exported back as it is.

Each builds a small FLL engine, imports it, compares the reference evaluator
and the compiled kernel with pyfuzzylite's own evaluation on a grid, then
exports to FLL: pyfuzzylite reading the export and fzc importing it back give
the same outputs.
"""

from __future__ import annotations

import numpy as np
import pytest

import fzc
from fzc import interop
from fzc.errors import FzError

fl = pytest.importorskip("fuzzylite")

from fll_checks import two_inputs  # noqa: E402
from fll_checks import close, fuzzylite_rows, pair_grid, rule_block  # noqa: E402
from fll_checks import conforms as fll_conforms  # noqa: E402

HEAD = two_inputs('x')


def mamdani(name: str, enabled: bool = True) -> str:
    return f"""\
OutputVariable: {name}
  enabled: {'true' if enabled else 'false'}
  range: 0.000 1.000
  lock-range: false
  aggregation: Maximum
  defuzzifier: Centroid 200
  default: 0.300
  lock-previous: false
  term: a Triangle 0.000 0.250 0.500
  term: b Triangle 0.250 0.500 0.750
  term: c Triangle 0.500 0.750 1.000
"""


def tsk(name: str, enabled: bool = True) -> str:
    return f"""\
OutputVariable: {name}
  enabled: {'true' if enabled else 'false'}
  range: -1.000 2.000
  lock-range: false
  aggregation: none
  defuzzifier: WeightedAverage TakagiSugeno
  default: nan
  lock-previous: false
  term: a Constant 0.200
  term: b Linear 0.500 -0.300 0.100
"""


block = rule_block


def grid() -> np.ndarray:
    return pair_grid(13)


def fuzzylite(text: str, X) -> np.ndarray:
    return fuzzylite_rows(text, X)


def conforms(text: str, X=None, kernel: bool = True) -> str:
    """Import `text`, check both backends (kernel=False: the reference alone) and
    the FLL round trip against pyfuzzylite (fll_checks.conforms) on X, by default
    grid(); the .fz text."""
    return fll_conforms(text, grid() if X is None else X, kernel=kernel)


# ---------------------------------------------------------------- 1. disabled outputs


def test_a_condition_on_a_disabled_output_is_0_hedges_and_all():
    rules = ["if x is lo then y is a",
             "if y is a or x is hi then z is c",
             "if y is not b or v is lo then z is a",      # `not` is a hedge: still 0
             "if y is very a and x is lo then z is b",
             "if y is any or v is hi then z is b",         # `any` too
             "if (y is c or x is lo) and v is lo then z is c"]
    got = conforms(HEAD + mamdani("y", enabled=False) + mamdani("z") + block(rules))
    assert "if y is a or x is hi then z is c" in got
    assert "if y is not b or v is lo then z is a" in got
    assert "if y is any a or v is hi then z is b" in got


def test_a_condition_on_a_disabled_tsk_output_in_a_tsk_engine():
    rules = ["if x is lo then t is a", "if t is b or v is hi then u is a",
             "if v is lo and t is somewhat a then u is b"]
    conforms(HEAD + tsk("t", enabled=False) + tsk("u") + block(rules, conj="AlgebraicProduct"))


def test_a_disabled_output_in_a_condition_checks_and_evaluates_to_0():
    text = """\
system s: mamdani
  input a in [0, 1]
    lo = ramp(1, 0)
    hi = ramp(0, 1)
  output y in [0, 1]
    A = triangle(0, 0.5, 1)
    enabled: no
  output z in [0, 1]
    B = triangle(0, 0.2, 1)
    C = triangle(0, 0.8, 1)
  rule 1: if a is lo then y is A
  rule 2: if y is very A or a is hi then z is B
  rule 3: if a is lo and not y is A then z is C
"""
    X = np.linspace(0, 1, 11)[:, None]
    s = fzc.load_text(text)
    ref = s.compile(backend="reference").batch(X)
    assert close(s.compile(backend="numba").batch(X), ref)
    # `not y is A` is 1 - 0: rule 3 is `a is lo`
    plain = text.replace("y is very A or ", "").replace(" and not y is A", "")
    assert close(fzc.load_text(plain).compile(backend="reference").batch(X), ref)
    # fuzzylite's `y is not A` is 0, so FLL cannot carry `not` over it
    with pytest.raises(FzError) as e:
        interop.export_text(text, "fll")
    assert "'not' over a condition on the disabled variable 'y'" in str(e.value)
    # on an enabled output it is the degree rule 1 concluded (test_interop_conditions.py)
    on = fzc.load_text(text.replace("    enabled: no\n", ""))
    assert close(on.compile(backend="numba").batch(X), on.compile(backend="reference").batch(X))
    with pytest.raises(FzError) as e:
        fzc.load_text(text.replace("y is very A", "y is very Q"))
    assert "has no term 'Q'" in str(e.value)


# ---------------------------------------------------------------- 2. Constant and Linear


def inputs_with(*terms: str) -> str:
    """Inputs u and v, v with `terms` too (a Linear term on v reads u and v)."""
    return HEAD.replace("InputVariable: x", "InputVariable: u") + \
        "".join(f"  term: {t}\n" for t in terms)


def test_infinite_constant_and_linear_terms_on_an_input():
    text = inputs_with("big Constant inf", "neg Constant -inf", "steep Linear inf 0.5 0",
                       "down Linear 0.2 -inf") + mamdani("z") + block(
        ["if v is big and u is lo then z is a", "if v is neg or u is hi then z is c",
         "if v is steep and u is hi then z is b", "if v is down or u is lo then z is b"])
    X = grid()
    # where `inf * u` and `-inf * v` are numbers: at 0 they are nan, a degree
    # fuzzylite's rule takes as 0 and .fz's propagates
    X = X[(X[:, 0] != 0) & (X[:, 1] != 0)]
    got = conforms(text, X)
    assert "big = formula(inf)" in got and "neg = formula(-inf)" in got
    assert "steep = formula(inf*u + 0.5*v + 0)" in got


INF_OUT = mamdani("z").replace("  term: c Triangle 0.500 0.750 1.000\n",
                               "  term: c Constant inf\n  term: d Constant -inf\n").replace(
    "default: 0.300", "default: nan")


@pytest.mark.parametrize("imp", ["Minimum", "AlgebraicProduct", "BoundedDifference"])
@pytest.mark.parametrize("defuzz", ["Centroid", "MeanOfMaximum"])
def test_an_infinite_constant_on_a_mamdani_output_whose_default_is_nan(imp, defuzz):
    out = INF_OUT.replace("Centroid", defuzz)
    # the export's Function terms may not live in an engine with a variable 'x'
    for rules in (["if u is lo then z is a", "if v is hi then z is c",
                   "if u is hi and v is lo then z is d"], ["if u is hi then z is d"]):
        text = inputs_with() + out + block(rules).replace("Minimum\n  activation",
                                                          imp + "\n  activation")
        # the kernel on the first, fullest set of rules (the second concludes one of its terms)
        got = conforms(text, kernel=len(rules) > 1)
        assert "c = formula(inf)" in got and "d = formula(-inf)" in got


def test_the_warnings_say_where_infinite_values_differ():
    text = inputs_with("big Constant inf") + INF_OUT + block(["if v is big then z is c"])
    warnings = [w.message for w in interop.import_text(text, "e.fll").warnings]
    assert len(warnings) == 1 and "fuzzylite's take the degree as 0" in warnings[0]


def test_what_stays_refused():
    # a Linear membership function of a Mamdani output imports now: its value at every
    # point, as fuzzylite's C++ reads it (tests/test_interop_rowterms.py), with a warning
    out = mamdani("z").replace("term: c Triangle 0.500 0.750 1.000", "term: c Linear 1 0")
    got = interop.import_text(inputs_with() + out + block(["if u is hi then z is c"]), "e.fll")
    assert ["at every point of the axis" in w.message for w in got.warnings] == [True]
    # infinite values with a default that is a number, and under Bisector,
    # Smallest/LargestOfMaximum: tests/test_interop_outputs.py


def test_lint_reads_a_condition_on_a_disabled_output_as_0():
    from fzc.tune.lint import lint_system
    text = """\
system s: mamdani
  input a in [0, 1]
    lo = ramp(1, 0)
    hi = ramp(0, 1)
  output y in [0, 1]
    A = triangle(0, 0.5, 1)
    enabled: no
  output z in [0, 1]
    B = triangle(0, 0.2, 1)
    C = triangle(0, 0.8, 1)
  let Y = y is A or a is lo
  rule 1: if a is lo then y is A
  rule 2: if y is very A or a is hi then z is B
  rule 3: if a is lo and y is not A then z is C
  rule 4: if (a is lo or a is hi) and y is A then z is C
  rule 5: if Y and a is hi then z is B
"""
    dead = [f.diagnostic.message for f in lint_system(fzc.load_text(text))
            if "never fires" in f.diagnostic.message]
    assert [m.split(" never")[0] for m in dead] == ["rule 3", "rule 4"]


def test_infinite_tsk_consequents_where_the_default_is_nan():
    t = tsk("t").replace("term: a Constant 0.200", "term: a Constant inf\n"
                         "  term: m Constant -inf").replace(
        "term: b Linear 0.500 -0.300 0.100", "term: b Linear inf -0.300 0.100")
    rules = ["if u is lo then t is a", "if u is hi and v is lo then t is b",
             "if v is hi then t is m", "if u is hi then t is c"]
    t = t + "  term: c Constant 0.400\n"
    for defuzz in ("WeightedAverage", "WeightedSum"):
        got = conforms(inputs_with() + t.replace("WeightedAverage", defuzz) + block(rules))
        assert "a = formula(inf)" in got and "b = formula(inf*u + -0.3*v + 0.1)" in got


# ---------------------------------------------------------------- an output concluded twice


@pytest.mark.parametrize("act", ["General", "Threshold >= 0.300"])
def test_a_rule_that_concludes_an_output_twice_is_split_as_fuzzylite_reads_it(act):
    """`then y is b and y is c` was 'a gap in fzc's importer' (a .fz rule concludes an
    output once); under General or Threshold activation it is two rules."""
    rules = ["if x is lo then y is a and y is c and z is b",
             "if v is hi then y is very b and z is a and z is c with 0.5"]
    got = conforms(HEAD + mamdani("y") + mamdani("z") + block(rules, act=act))
    assert "rule: if x is lo then y is a, z is b\n" in got
    assert "rule: if x is lo then y is c\n" in got
    tsk_rules = ["if x is lo then t is a and t is b", "if v is lo then t is b"]
    conforms(HEAD + tsk("t") + block(tsk_rules, act=act, conj="AlgebraicProduct"))
    said = interop.import_text(HEAD + mamdani("y") + mamdani("z") + block(rules, act=act),
                               "e.fll")
    assert any("concludes 'y' twice: it becomes 2 rules" in w.message for w in said.warnings)


def test_a_rule_that_concludes_an_output_twice_under_a_counting_activation_is_refused():
    rules = ["if x is lo then y is a and y is c"]
    text = HEAD + mamdani("y") + block(rules, act="Highest 1")
    with pytest.raises(FzError) as e:
        interop.import_text(text, "e.fll")
    d = e.value.diagnostics[0]
    line = text.splitlines()[d.line - 1]
    assert line[d.col - 1:].startswith("y is c")
    assert "concludes 'y' twice, in a block whose activation is Highest" in d.message
