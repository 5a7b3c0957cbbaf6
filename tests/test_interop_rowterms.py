"""Function terms whose value depends on the row (docs/interop.md):

1. a Function on a Mamdani output that reads more than x (the inputs, other
   outputs): fuzzylite evaluates its membership on the axis for each row, the
   formula seeing that row's values. `.fz` computes such a term's grid row by
   row (the reference evaluator and the kernel's Mamdani function, inside the
   row loop), every other term's grid once for all rows.
2. a Function on a TakagiSugeno output that reads a Mamdani output declared
   before it: fuzzylite defuzzifies the outputs in declared order, so it reads
   the Mamdani output's value of this evaluation. The kernel then computes the
   Mamdani outputs in its per-row loop and all outputs in declared order.

An output declared before the formula's own is read as of this evaluation and its
own and the later ones as of the evaluation before (NaN before the first).
Each engine is evaluated by pyfuzzylite row by row and by fzc's reference
evaluator and compiled kernel (tests/fll_checks.py) and then exported to FLL and
read back by both.
"""

from __future__ import annotations

import numpy as np
import pytest

import fzc
from fzc import interop
from fzc.compile.codegen import generate
from fzc.compile.lower import lower
from fzc.errors import FzError

fl = pytest.importorskip("fuzzylite")

from fll_checks import two_inputs  # noqa: E402
from fll_checks import close, conforms, fuzzylite_rows, pair_grid, rule_block  # noqa: E402

HEAD = two_inputs('u')


def mamdani(name: str, terms, defuzz: str = "Centroid", default: str = "0.300",
            lock: bool = False, agg: str = "Maximum") -> str:
    return f"""\
OutputVariable: {name}
  enabled: true
  range: 0.000 1.000
  lock-range: false
  aggregation: {agg}
  defuzzifier: {defuzz} 200
  default: {default}
  lock-previous: {'true' if lock else 'false'}
""" + "".join(f"  term: {t}\n" for t in terms)


def tsk(name: str, terms, default: str = "0.500", lock: bool = False) -> str:
    return f"""\
OutputVariable: {name}
  enabled: true
  range: -1.000 2.000
  lock-range: false
  aggregation: none
  defuzzifier: WeightedAverage TakagiSugeno
  default: {default}
  lock-previous: {'true' if lock else 'false'}
""" + "".join(f"  term: {t}\n" for t in terms)


X = pair_grid(9)
ROW = ("a Triangle 0.000 0.250 0.500", "p Function x * u + 0.1",
       "q Function 1 - abs(x - v)")
RULES = ("if u is lo then z is a", "if u is hi then z is p", "if v is hi then z is q")


def _kernel_source(fz: str) -> str:
    return generate(lower(fzc.load_text(fz).systems[0]))


# ------------------------------------------------------------ 1: Mamdani rows


@pytest.mark.parametrize("defuzz", ["Centroid", "Bisector", "MeanOfMaximum",
                                    "SmallestOfMaximum", "LargestOfMaximum"])
def test_a_mamdani_function_of_the_inputs_is_evaluated_per_row(defuzz):
    text = HEAD + mamdani("z", ROW, defuzz) + rule_block(RULES)
    got = conforms(text, X)
    assert "p = formula(x*u + 0.1)" in got.replace(" * ", "*")
    src = _kernel_source(got)
    # the term of x alone keeps its grid in prep, the row terms are in the row loop
    assert "z term on the grid" in src
    assert src.count("term on the grid") == 1


def test_hedges_and_other_implications_on_a_row_term():
    rules = ("if u is lo then z is very a", "if u is hi then z is somewhat p",
             "if v is hi then z is not q")
    text = HEAD + mamdani("z", ROW, agg="AlgebraicSum") + rule_block(rules, imp="AlgebraicProduct")
    conforms(text, X)


def test_a_mamdani_function_reads_the_outputs_before_it_and_after_it():
    # t (TSK, declared before z): this evaluation's; w (Mamdani, declared after)
    # and z itself: the evaluation before's (NaN before the first row)
    t = tsk("t", ("lo Constant 0.200", "hi Linear 0.500 0.500 0.000"))
    z = mamdani("z", ("a Triangle 0.000 0.250 0.500", "p Function 1 - abs(x - t)",
                      "q Function x * w + 0.05", "r Function x * (z + 0.2)"))
    w = mamdani("w", ("a Triangle 0.000 0.500 1.000", "b Function x * x * u"))
    rules = ("if u is lo then t is lo and z is a and w is a", "if u is hi then t is hi and z is p",
             "if v is hi then z is q and w is b", "if v is lo then z is r")
    text = HEAD + t + z + w + rule_block(rules)
    got = conforms(text, X)
    k = fzc.load_text(got).compile()
    # rows depend on the rows before: the batch is pyfuzzylite's only in order
    Y = k.batch(X)
    assert close(Y, fuzzylite_rows(text, X))
    assert not close(k.batch(X[::-1])[::-1], Y)


def test_a_held_mamdani_output_with_a_row_term():
    z = mamdani("z", ("a Triangle 0.000 0.250 0.500", "p Function x * u"), lock=True,
                default="nan")
    rules = ("if u is hi and v is hi then z is p", "if u is lo and v is lo then z is a")
    conforms(HEAD + z + rule_block(rules, conj="AlgebraicProduct"), X)


def test_a_single_call_and_population_agree_with_the_batch():
    text = HEAD + mamdani("z", ROW) + rule_block(RULES)
    fz = interop.import_text(text, "e.fll").text
    m = fzc.load_text(fz)
    k = m.compile()
    ref = m.compile(backend="reference")
    Y = k.batch(X)
    assert close(Y, ref.batch(X))
    assert close(np.array([k(x) for x in X]), Y)
    theta = np.array([p.value for p in m.parameters()])
    P = k.population(X, np.stack([theta, theta]))
    assert close(P[0], Y) and close(P[1], Y)


def test_float32_kernel_of_a_row_term():
    text = HEAD + mamdani("z", ROW) + rule_block(RULES)
    fz = interop.import_text(text, "e.fll").text
    m = fzc.load_text(fz)
    want = m.compile(backend="reference").batch(X)
    got = m.compile(dtype="float32").batch(X)
    np.testing.assert_allclose(got, want, atol=1e-4, equal_nan=True)


def test_a_mamdani_formula_of_x_alone_keeps_its_grid():
    fz = """\
system s: mamdani
  input u in [0, 1]
    lo = triangle(0, 0, 1)
  output z in [0, 1]
    p = formula(x*x)
  rule 1: if u is lo then z is p
"""
    src = _kernel_source(fz)
    assert "z term on the grid" in src and "grid[g]" not in src.split("def serial_nb")[0] \
        .split("def _mamdani_0")[1]


def test_fz_row_terms_check_and_compile():
    fz = """\
system s: mamdani
  input u in [0, 1]
    lo = triangle(0, 0, 1)
    hi = triangle(0, 1, 1)
  let du = u*u
  output t in [0, 1]
    defuzzify: weighted_average
    a = constant(0.2)
    b = constant(0.8)
  output z in [0, 1]
    p = formula(x*du)
    r = formula(1 - abs(x - t))
    s = formula(x*z)
  rule 1: if u is lo then z is p, t is a
  rule 2: if u is hi then z is r, t is b
  rule 3: if u is hi then z is s
"""
    m = fzc.load_text(fz)
    U = np.linspace(-0.1, 1.1, 41)[:, None]
    a = m.compile(backend="reference").batch(U)
    assert close(m.compile().batch(U), a)
    # p reads the derived input: the membership of row u at x is x*u*u
    one = fzc.load_text(fz.replace("  rule 2:", "  # rule 2:").replace("  rule 3:", "  # r3:"))
    k = one.compile(backend="reference")
    y = (np.arange(200) + 0.5) / 200
    for u in (0.3, 0.6):
        mu = np.minimum(1 - u, y * u * u)
        assert np.isclose(k([u])[1], (y * mu).sum() / mu.sum())


def test_fz_what_stays_invalid_in_a_mamdani_formula():
    bad = """\
system s: mamdani
  input u in [0, 1]
    lo = triangle(0, 0, 1)
  output c: yes | no
  output z in [0, 1]
    p = formula(x*c + nope)
  rule 1: if u is lo then z is p, c is yes
"""
    with pytest.raises(FzError) as e:
        fzc.load_text(bad, "bad.fz")
    text = str(e.value)
    assert "bad.fz:6:19: error: 'c' is a classification output; a formula reads numbers" in text
    assert "bad.fz:6:23: error: undefined name 'nope'" in text


# ------------------------------------------------------------ 2: TSK reads Mamdani


def test_a_tsk_formula_reads_a_mamdani_output_declared_before_it():
    z = mamdani("z", ("a Triangle 0.000 0.250 0.500", "b Triangle 0.250 0.500 0.750",
                      "c Triangle 0.500 0.750 1.000"))
    t = tsk("t", ("lo Function z * 2 - x", "hi Function z + u * v"))
    rules = ("if u is lo then z is a and t is lo", "if u is hi then z is c and t is hi",
             "if v is hi then z is b")
    text = HEAD + z + t + rule_block(rules)
    got = conforms(text, X)
    src = _kernel_source(got)
    assert "_mamdani_0(W, aux, out, lo, i)" in src  # computed in the row loop


def test_declared_order_with_row_terms_both_ways():
    # z1 (Mamdani, a row term) -> t (TSK, reads z1) -> z2 (Mamdani, reads t and z1)
    # -> s (TSK, reads z2 and, declared after it, nothing)
    z1 = mamdani("z1", ("a Triangle 0.000 0.250 0.500", "p Function x * u"))
    t = tsk("t", ("lo Function z1 + 0.1", "hi Constant 0.900"))
    z2 = mamdani("z2", ("a Triangle 0.000 0.500 1.000", "p Function 1 - abs(x - t * z1)"),
                 defuzz="Bisector")
    s = tsk("s", ("k Function z2 - z1 + t",))
    rules = ("if u is lo then z1 is a and t is lo and z2 is a and s is k",
             "if u is hi then z1 is p and t is hi and z2 is p", "if v is hi then s is k")
    text = HEAD + z1 + t + z2 + s + rule_block(rules)
    got = conforms(text, X)
    k = fzc.load_text(got).compile()
    want = fuzzylite_rows(text, X)
    assert close(np.array([k(x) for x in X]), want)  # k(x), row by row


def test_a_tsk_formula_reading_a_held_mamdani_output():
    z = mamdani("z", ("a Triangle 0.000 0.250 0.500", "c Triangle 0.500 0.750 1.000"),
                lock=True, default="nan")
    t = tsk("t", ("k Function z * 3",))
    rules = ("if u is hi and v is hi then z is c", "if u is lo and v is lo then z is a",
             "if v is hi then t is k")
    conforms(HEAD + z + t + rule_block(rules, conj="AlgebraicProduct"), X)


def test_fz_a_tsk_output_reads_a_mamdani_output_declared_before():
    fz = """\
system s: mamdani
  input u in [0, 1]
    lo = triangle(0, 0, 1)
    hi = triangle(0, 1, 1)
  output z in [0, 1]
    a = triangle(0, 0.25, 0.5)
    c = triangle(0.5, 0.75, 1)
  output t in [-1, 2]
    defuzzify: weighted_average
    k = formula(z*2)
  rule 1: if u is lo then z is a
  rule 2: if u is hi then z is c, t is k
"""
    m = fzc.load_text(fz)
    U = np.linspace(0.05, 0.95, 19)[:, None]
    ref = m.compile(backend="reference").batch(U)
    assert close(ref[:, 1], np.clip(2 * ref[:, 0], -1, 2))
    assert close(m.compile().batch(U), ref)


# ------------------------------------------------------------ kept refused


@pytest.mark.parametrize("term, per_point", [
    ("p Function u * 0.5", "p Function u * 0.5 + 0 * x"),
    ("p Function 0.4", "p Function 0.4 + 0 * x"),
    ("p Linear 0.5 0.25 0.1", "p Function 0.5 * u + 0.25 * v + 0.1 + 0 * x")])
def test_a_mamdani_term_of_no_x_is_its_value_at_every_point(term, per_point):
    # fuzzylite's C++ takes a membership point by point: a term that does not read x
    # is its one value everywhere on the axis. pyfuzzylite's Function and Linear give
    # one number for the whole axis instead, so the check against pyfuzzylite reads x
    # times 0, which makes it evaluate point by point as well
    def engine(t):
        z = mamdani("z", ("a Triangle 0.000 0.250 0.500", t))
        return HEAD + z + rule_block(("if u is lo then z is a", "if u is hi then z is p"))

    got = interop.import_text(engine(term), "e.fll")
    msgs = [w.message for w in got.warnings]
    assert len(msgs) == 1 and "term 'p'" in msgs[0] and "at every point" in msgs[0]
    assert "+ 0 * x" in msgs[0]
    want = fuzzylite_rows(engine(per_point), X)
    m = fzc.load_text(got.text)
    assert close(m.compile(backend="reference").batch(X), want)
    assert close(m.compile().batch(X), want)
    # pyfuzzylite's own reading of the term without x, where no term of x is concluded
    # beside it, is not that (it integrates one number as one point's)
    alone = engine(term).replace("  rule: if u is lo then z is a\n", "")
    fzc_alone = fzc.load_text(interop.import_text(alone, "e.fll").text).compile().batch(X)
    assert close(fzc_alone, fuzzylite_rows(alone.replace(term, per_point), X))
    assert not close(fuzzylite_rows(alone, X), fzc_alone)
    # and the export writes it so that pyfuzzylite reads it as .fz does
    fll = interop.export_text(got.text, "fll", "e.fz").text
    assert ("(0 * x)" in fll or "term: p Constant 0.4" in fll)  # a number: a Constant
    assert close(fuzzylite_rows(fll, X), want)
    assert close(fzc.load_text(interop.import_text(fll, "e.fll").text).compile().batch(X), want)


def test_a_fz_mamdani_formula_of_no_x_exports_one_value_per_point():
    # .fz's formula(u*0.5) is that number at every point; the export reads x (times 0)
    # so that pyfuzzylite's Function gives one value per point too
    fz = """\
system s: mamdani
  input u in [0, 1]
    lo = triangle(0, 0, 1)
    hi = triangle(0, 1, 1)
  input v in [0, 1]
    hi = ramp(0, 1)
  output z in [0, 1]
    default: 0.3
    p = formula(u*0.5 + v)
  rule 1: if u is hi then z is p
  rule 2: if v is hi then z is p
"""
    U = pair_grid(7)
    want = fzc.load_text(fz).compile(backend="reference").batch(U)
    fll = interop.export_text(fz, "fll", "s.fz").text
    assert "(0 * x)" in fll
    assert close(fuzzylite_rows(fll, U), want)
    again = interop.import_text(fll, "s.fll").text
    assert close(fzc.load_text(again).compile().batch(U), want)


def test_row_terms_and_declared_order_against_the_reference_for_other_parameters():
    # kernel and reference, other theta vectors and population(), single calls too
    from test_differential import check_module

    fz = """\
system s: mamdani
  input u in [0, 1]
    lo = triangle(0, 0, 1)
    hi = triangle(0, 1, 1)
  input v in [0, 1]
    hi = ramp(0, 1)
  output z in [0, 1]
    a = triangle(0, 0.25, 0.5)
    p = formula(x*u + 0.1)
  output t in [-1, 2]
    defuzzify: weighted_average
    k = formula(z*2 - v)
    c = constant(0.4)
  output w in [0, 1]
    defuzzify: bisector
    b = gaussian(0.5, 0.2)
    q = formula(1 - abs(x - t*z))
  rule 1: if u is lo then z is a, t is c, w is b
  rule 2: if u is hi then z is p, t is k
  rule 3: if v is hi then w is q, z is very p
"""
    check_module(fzc.load_text(fz), np.random.default_rng(3), n=120, thetas=2, population=True)
    check_module(fzc.load_text(fz.replace("z*2 - v", "w*2 - v")), np.random.default_rng(4),
                 n=60, thetas=1, population=True)


def test_locked_inputs_conditions_on_outputs_and_activations_with_row_terms():
    t = tsk("t", ("lo Function z * 2 - x + u", "hi Constant 0.300"))
    locked = HEAD.replace("lock-range: false", "lock-range: true")  # formulas read u clipped
    conforms(locked + mamdani("z", ROW) + t + rule_block(RULES + ("if v is lo then t is lo",)), X)
    # a condition reads z's degrees; then a block of its own with First
    rules = RULES + ("if z is p and v is lo then t is lo", "if z is q then t is hi")
    conforms(HEAD + mamdani("z", ROW) + t + rule_block(rules), X)
    conforms(HEAD + mamdani("z", ROW) + t + rule_block(RULES) + rule_block(
        ("if u is lo then t is lo", "if v is hi then t is hi"), name="b2", act="First"), X)
