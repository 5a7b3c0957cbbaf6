"""Hypothesis strategies that build random, grammatically valid IR.

`files()` and `systems()` make IR that the grammar can express (not IR that
`fzc check` would accept: names need not be declared, kinds need not match),
so `parse(format_file(f)) == f` must hold for every example. To that end:

- expressions carry a `Paren` wherever precedence needs one (an `or` inside an
  `and`, `a - (b - c)`, a condition as a call argument ...), because the
  formatter adds the parentheses and the parser keeps them as `Paren`;
- `Lit` values are never negative (`-3` reads back as `Neg(Lit(3))`);
- `And`/`Or` have at least two operands (the parser never makes fewer);
- names include keywords and odd characters, which the formatter backquotes;
  positions that take only a plain NAME (setting keys and words, term kinds,
  functions) get plain non-keyword identifiers; rule labels are identifiers,
  keywords among them (backquoted), or whole numbers.

Workarounds for what the grammar cannot read yet (tests/test_format.py, the
xfail tests): no quoted setting values, and the unit `in` comes only after a
range.
"""

from __future__ import annotations

import math
import string

from hypothesis import strategies as st

from fzc import ir
from fzc.format import KEYWORDS
from fzc.terms import KINDS

_KW = sorted(KEYWORDS)
_HEDGES = ("not", "very", "somewhat", "extremely", "seldom", "any")
_FUNCS = ("abs", "min", "max", "sqrt", "exp", "log", "sin", "cos", "tan", "atan2", "pow", "clip",
          "mod", "fmod", "round", "log1p", "logical_and", "logical_or", "logical_not")
_UNITS = ("m", "deg", "m/s", "m/s^2", "%", "°C", "rad", "s", "in", "kg.m")

# ---------------------------------------------------------------- atoms

_plain = st.builds(lambda a, b: a + b, st.sampled_from(string.ascii_letters + "_"),
                   st.text(string.ascii_letters + string.digits + "_", max_size=5)
                   ).filter(lambda s: s not in KEYWORDS)
_odd = st.text(alphabet=string.ascii_letters + string.digits + " -#+.'\"()é°:%*",
               min_size=1, max_size=6)
names = st.one_of(_plain, _plain, _plain, st.sampled_from(_KW), _odd)
words = _plain

finite = st.floats(allow_nan=False, allow_infinity=False)
numbers = st.one_of(finite, finite, finite, st.sampled_from([math.nan, math.inf, -math.inf]),
                    st.sampled_from([0.0, 1.0, -1.0, 0.5, 60.0, 1e-7, 1e16, -20.0]))
nums = numbers.map(ir.Num)
nonneg = st.one_of(st.floats(min_value=0.0, allow_nan=False), st.just(math.nan)).map(abs)

_text = st.text(alphabet=string.ascii_letters + " \"\\\n\t#é`", max_size=8)


def _tuple(s, lo=0, hi=3):
    return st.lists(s, min_size=lo, max_size=hi).map(tuple)


# ---------------------------------------------------------------- expressions

_OR, _AND, _NOT, _IS, _SUM, _PROD, _UNARY, _ATOM = range(1, 9)


def _prec(e) -> int:
    return {ir.Or: _OR, ir.And: _AND, ir.Not: _NOT, ir.Is: _IS, ir.Neg: _UNARY}.get(
        type(e), (_SUM if e.op in "+-" else _PROD) if isinstance(e, ir.BinOp) else _ATOM)


def _wrap(e, need):
    """`e` in a slot that needs precedence `need`: parenthesised if looser."""
    return ir.Paren(e) if _prec(e) < need else e


lits = nonneg.map(lambda v: ir.Lit(ir.Num(v)))
variables = names.map(ir.Var)


def _arith_ext(inner):
    binop = st.builds(lambda op, a, b: ir.BinOp(op, _wrap(a, _SUM if op in "+-" else _PROD),
                                                _wrap(b, _PROD if op in "+-" else _UNARY)),
                      st.sampled_from("+-*/"), inner, inner)
    neg = inner.map(lambda a: ir.Neg(_wrap(a, _UNARY)))
    call = st.builds(lambda f, args: ir.Call(f, tuple(_wrap(a, _SUM) for a in args)),
                     st.sampled_from(_FUNCS), _tuple(inner, 0, 3))
    return st.one_of(binop, neg, call, inner.map(ir.Paren))


arith = st.recursive(st.one_of(lits, variables), _arith_ext, max_leaves=6)

is_exprs = st.builds(ir.Is, names, names, _tuple(st.sampled_from(_HEDGES), 0, 3))


def _cond_ext(inner):
    and_ = _tuple(inner, 2, 3).map(lambda xs: ir.And(tuple(_wrap(x, _NOT) for x in xs)))
    or_ = _tuple(inner, 2, 3).map(lambda xs: ir.Or(tuple(_wrap(x, _AND) for x in xs)))
    not_ = inner.map(lambda x: ir.Not(_wrap(x, _NOT)))
    return st.one_of(and_, or_, not_, inner.map(ir.Paren))


conditions = st.recursive(st.one_of(is_exprs, is_exprs, variables, arith), _cond_ext,
                          max_leaves=6)

# ---------------------------------------------------------------- declarations

ranges = st.builds(ir.Range, nums, nums)
units = st.one_of(st.none(), st.sampled_from(_UNITS))
# after a name (`input a: dist in`, `output y: a | b in`, `let x in = ...`) the
# unit `in` reads as the keyword: only a range may come before it
units_after_name = st.one_of(st.none(), st.sampled_from([u for u in _UNITS if u != "in"]))
docs = st.one_of(st.none(), _text)


_kinds = st.sampled_from(sorted(KINDS))
_one_to_three, _one_to_four = st.integers(1, 3), st.integers(1, 4)


@st.composite
def terms(draw):
    """A term of a registered kind with the right number of arguments."""
    kind = KINDS[draw(_kinds)]
    if kind.variadic == "pairs":
        n = 2 * draw(_one_to_three)
    elif kind.variadic == "any":
        n = draw(_one_to_four)
    else:
        n = len(kind.params)
    return ir.Term(draw(names), kind.name, tuple(draw(nums) for _ in range(n)))


settings = st.builds(ir.Setting, words, st.one_of(words, nums))
_terms = _tuple(terms(), 0, 3)
_where = st.sampled_from(["range", "domain", None])
_booleans = st.booleans()
_exprs = st.one_of(arith, conditions)
_class_names = _tuple(names, 1, 3)
_input_names = _tuple(names, 1, 3)
_maybe_name = st.one_of(st.none(), names)
_settings = _tuple(settings, 0, 2)

domains = st.builds(ir.Domain, names, ranges, units, docs, _terms, _settings)


@st.composite
def inputs(draw):
    ns = draw(_input_names)
    if draw(_booleans):
        rng, dom, unit = draw(ranges), None, draw(units)
    else:
        rng, dom, unit = None, draw(names), draw(units_after_name)
    return ir.Input(ns, rng, dom, unit, draw(docs), draw(_terms), draw(_settings))


@st.composite
def lets(draw):
    where = draw(_where)
    rng = draw(ranges) if where == "range" else None
    dom = draw(names) if where == "domain" else None
    unit = draw(units if where == "range" else units_after_name)
    expr = draw(_exprs)
    return ir.Let(draw(names), expr, rng, dom, unit, draw(docs), draw(_terms), draw(_settings))


@st.composite
def outputs(draw):
    if draw(_booleans):
        rng, classes, unit = draw(ranges), (), draw(units)
    else:
        rng, classes, unit = None, draw(_class_names), draw(units_after_name)
    return ir.Output(draw(names), rng, classes, unit, draw(docs), draw(_terms),
                     draw(_settings))


# ---------------------------------------------------------------- rules


@st.composite
def linear_sums(draw):
    n = draw(_one_to_four)
    out = []
    for i in range(n):
        var = draw(_maybe_name)
        coef = draw(numbers)
        num = ir.Num(coef)
        if abs(coef) == 1 and var is not None and draw(_booleans):
            num = ir.Num(coef, implicit=True)  # written `x` / `- x`
        out.append(ir.LinTerm(num, var))
    return tuple(out)


assigns = st.builds(ir.Assign, names, linear_sums())
is_terms = st.builds(ir.IsTerm, names, names, _tuple(st.sampled_from(_HEDGES), 0, 2))
labels = st.one_of(st.none(), words, st.sampled_from(sorted(KEYWORDS)), st.integers(0, 99).map(str))


def rules(kind="tsk"):
    cons = assigns if kind == "tsk" else is_terms
    if kind == "tsk":
        cons = st.one_of(assigns, assigns, is_terms)
    return st.builds(ir.Rule, labels, conditions, _tuple(cons, 1, 3), st.one_of(st.none(), nums))


bindings = st.builds(ir.Binding, names, names)


def blocks(kind="tsk"):
    return st.builds(ir.Block, names, _tuple(bindings, 0, 3), _tuple(rules(kind), 1, 3))


mirrors = st.builds(ir.Mirror, names, names, _tuple(bindings, 0, 3), _tuple(names, 0, 2))

checks = st.one_of(
    st.builds(lambda o, v, t: ir.Check(o, "~", v, t), names, nums, st.one_of(st.none(), nums)),
    st.builds(lambda o, lo, hi: ir.Check(o, "in", lo, hi), names, nums, nums),
    st.builds(lambda o, lab: ir.Check(o, "is", label=lab), names, names),
)
expects = st.builds(ir.Expect, _tuple(st.tuples(names, nums), 1, 3), _tuple(checks, 1, 3))

_component = st.one_of(st.text(string.ascii_letters + string.digits + "_*", min_size=1, max_size=4),
                       st.sampled_from(["*", "**"]),
                       st.sampled_from(_KW))
patterns = _tuple(_component, 1, 3).map(".".join)
bounds = st.one_of(st.none(), st.just("range"),
                   st.tuples(st.builds(ir.Bound, nums, st.booleans()),
                             st.builds(ir.Bound, nums, st.booleans())))
tune_lines = st.builds(ir.TuneLine, _tuple(patterns, 1, 3), st.booleans(), bounds)
tunes = st.builds(ir.Tune, _tuple(tune_lines, 1, 3))

# ---------------------------------------------------------------- systems

_KINDS = [("tsk", 0), ("tsk", 1), ("mamdani", None), ("classify", None)]


def _body(kind):
    item = st.one_of(settings, domains, inputs(), lets(), outputs(), rules(kind), blocks(kind),
                     mirrors, expects, tunes)
    return _tuple(item, 1, 6)


_BODIES = {kind: _body(kind) for kind in ("tsk", "mamdani", "classify")}
_system_kinds = st.sampled_from(_KINDS)


@st.composite
def systems(draw):
    """A system of a random kind whose rules have consequents of that kind."""
    kind, order = draw(_system_kinds)
    return ir.System(draw(names), kind, order, draw(_BODIES[kind]))


def files():
    """Zero to two systems."""
    return st.lists(systems(), min_size=0, max_size=2).map(lambda s: ir.File(tuple(s)))


_comment_text = st.text(alphabet=string.ascii_letters + string.digits + " #`\"'-:", max_size=10)


@st.composite
def files_with_comments(draw):
    """(IR, text): a random file printed canonically, then messed up with
    own-line comments at random indentation, trailing comments and blank
    lines; the text still parses to the same IR."""
    f = draw(files())
    from fzc.format import format_file

    out = []
    for line in format_file(f).split("\n")[:-1]:
        if draw(_booleans):
            while draw(st.integers(0, 3)) == 0:
                out.append("")
            if draw(_booleans):
                out.append(" " * draw(st.integers(0, 6)) + "#" + draw(_comment_text))
        if draw(_booleans):
            line += " " * draw(st.integers(0, 3)) + "#" + draw(_comment_text)
        out.append(line)
    for _ in range(draw(st.integers(0, 2))):
        out.append(" " * draw(st.integers(0, 6)) + "#" + draw(_comment_text))
    return f, "\n".join(out) + "\n"
