"""A hypothesis strategy for random, valid `.fz` systems (as text), for the
differential tests of the compiler against the reference evaluator.

Every system kind, norm, hedge, term kind, defuzzifier and classify mode can
come up, with derived inputs, named conditions, `not`/`and`/`or` trees, rule
weights, input and output clipping and output defaults. Term parameters are
drawn in the input's range so that rules do fire; the tests then also feed
inputs outside the ranges, NaN and infinities.
"""

from __future__ import annotations

from hypothesis import strategies as st

from fzc.check import AND_NORMS, DEFUZZIFIERS, OR_NORMS

HEDGES = ("not", "very", "somewhat", "extremely", "seldom", "any")
MF_KINDS = ("gauss", "gaussian", "gaussian_product", "triangle", "trapezoid", "bell",
            "sigmoid", "sigmoid_difference", "sigmoid_product", "ramp", "rectangle", "sshape",
            "zshape", "pishape", "spike", "cosine", "concave", "semiellipse", "binary",
            "discrete")


def _num(v: float) -> str:
    return repr(round(float(v), 4))


@st.composite
def membership(draw, lo: float, hi: float, kinds=MF_KINDS) -> str:
    """`kind(args)` with positions in [lo, hi] and widths a fraction of it."""
    w = hi - lo
    kind = draw(st.sampled_from(kinds))
    pos = st.floats(lo, hi, allow_nan=False)
    width = st.floats(0.05 * w, 0.6 * w, allow_nan=False)
    slope = st.floats(-20.0 / w, 20.0 / w, allow_nan=False)

    def sorted_pos(n):
        return sorted(draw(st.lists(pos, min_size=n, max_size=n)))

    if kind in ("gauss", "gaussian", "spike", "cosine"):
        args = [draw(pos), draw(width)]
    elif kind == "gaussian_product":
        a, b = sorted_pos(2)
        args = [a, draw(width), b, draw(width)]
    elif kind == "triangle":
        args = sorted_pos(3)
    elif kind in ("trapezoid", "pishape"):
        args = sorted_pos(4)
    elif kind == "bell":
        args = [draw(pos), draw(width), draw(st.floats(0.5, 4.0))]
    elif kind == "sigmoid":
        args = [draw(pos), draw(slope)]
    elif kind in ("sigmoid_difference", "sigmoid_product"):
        a, b = sorted_pos(2)
        args = [a, abs(draw(slope)), abs(draw(slope)), b]
    elif kind in ("ramp", "sshape", "zshape", "concave", "semiellipse", "rectangle"):
        args = draw(st.lists(pos, min_size=2, max_size=2, unique=True))
    elif kind == "binary":
        args = [draw(pos), draw(st.sampled_from([lo - 1.0, hi + 1.0]))]
    else:  # discrete
        xs = sorted(draw(st.lists(pos, min_size=2, max_size=4, unique=True)))
        args = [v for x in xs for v in (x, draw(st.floats(0.0, 1.0)))]
    return f"{kind}({', '.join(_num(a) for a in args)})"


@st.composite
def condition(draw, atoms, named, depth=0) -> str:
    choices = ["atom", "atom", "not", "and", "or"] + (["named"] if named else [])
    what = draw(st.sampled_from(choices if depth < 2 else ["atom"]))
    if what == "atom":
        var, term = draw(st.sampled_from(atoms))
        hedges = draw(st.lists(st.sampled_from(HEDGES), max_size=2))
        return f"{var} is {' '.join(hedges + [term])}"
    if what == "named":
        return draw(st.sampled_from(named))
    if what == "not":
        return f"not ({draw(condition(atoms, named, depth + 1))})"
    parts = draw(st.lists(condition(atoms, named, depth + 1), min_size=2, max_size=3))
    return "(" + f" {what} ".join(f"({p})" for p in parts) + ")"


@st.composite
def systems(draw) -> str:
    """The text of one random system named `r`."""
    kind = draw(st.sampled_from(["tsk 0", "tsk 1", "mamdani", "classify"]))
    lines = [f"system r: {kind}", f"  and: {draw(st.sampled_from(AND_NORMS))}",
             f"  or: {draw(st.sampled_from(OR_NORMS))}"]
    base = kind.split()[0]
    if base in DEFUZZIFIERS:
        lines.append(f"  defuzzify: {draw(st.sampled_from(DEFUZZIFIERS[base]))}")
    if base == "mamdani":
        lines += [f"  implication: {draw(st.sampled_from(AND_NORMS))}",
                  f"  resolution: {draw(st.integers(5, 40))}"]
    if base in ("mamdani", "classify"):
        lines.append(f"  aggregation: {draw(st.sampled_from(OR_NORMS))}")
    if base == "classify":
        lines.append(f"  classify: {draw(st.sampled_from(['winner', 'weighted']))}")
    atoms = []
    n_in = draw(st.integers(1, 3))
    for j in range(n_in):
        lo = draw(st.sampled_from([-10.0, 0.0, 2.5]))
        hi = lo + draw(st.sampled_from([1.0, 10.0, 80.0]))
        lines.append(f"  input x{j} in [{_num(lo)}, {_num(hi)}]")
        if draw(st.booleans()):
            lines.append("    clip: yes")
        for t in range(draw(st.integers(1, 3))):
            lines.append(f"    t{t} = {draw(membership(lo, hi))}")
            atoms.append((f"x{j}", f"t{t}"))
    if draw(st.booleans()):
        expr = draw(st.sampled_from(["x0 * 2 - 1", "abs(x0) + 0.5", "min(x0, 3) / 2",
                                     "sqrt(abs(x0)) - x0", "clip(x0, 0, 4) + 1"]))
        lines.append(f"  let d in [-20, 20] = {expr}")
        lines.append(f"    u = {draw(membership(-20.0, 20.0))}")
        atoms.append(("d", "u"))
    named = []
    if draw(st.booleans()):
        lines.append(f"  let C = {draw(condition(atoms, []))}")
        named.append("C")
    if base == "classify":
        lines.append("  output y: a | b | c")
        heads = ["y is a", "y is b", "y is c"]
    elif base == "mamdani":
        lines.append("  output y in [0, 10]")
        lines.append(f"    default: {draw(st.sampled_from(['nan', '-1']))}")
        for t in range(3):
            lines.append(f"    m{t} = {draw(membership(0.0, 10.0, MF_KINDS[:-1]))}")
        heads = [f"y is {h}m{t}" for t in range(3) for h in ("", "very ")]
    else:
        lines.append("  output y in [-5, 5]")
        lines.append(f"    default: {draw(st.sampled_from(['nan', '0.25']))}")
        if draw(st.booleans()):
            lines.append("    clip: no")
        lines.append("    k = constant(1.5)")
        coefs = ", ".join(["0.5"] + [_num(0.1 * (j + 1)) for j in range(n_in)])
        heads = ["y = -2", "y = 3.5", "y is k"]
        if kind == "tsk 1":
            lines.append(f"    lin = linear({coefs})")
            heads += ["y is lin", "y = 1 + 0.5*x0", f"y = -1 + 2*x{n_in - 1}"]
    for _ in range(draw(st.integers(1, 4))):
        cond = draw(condition(atoms, named))
        weight = draw(st.sampled_from(["", "", " with 0.5", " with 0.9"]))
        lines.append(f"  rule: if {cond} then {draw(st.sampled_from(heads))}{weight}")
    return "\n".join(lines) + "\n"
