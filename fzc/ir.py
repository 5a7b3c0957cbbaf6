"""The intermediate representation of a `.fz` file: frozen, slotted dataclasses.

Every node that came from source text keeps its `span` (and numbers their raw
text), but these fields are excluded from equality, so two files that mean the
same thing compare equal whatever their layout: `parse(format(ir)) == ir`.

Source order is kept: a `System` holds its declarations as one ordered tuple
(`body`); the convenience properties (`inputs`, `outputs`, ...) filter it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional, Tuple, Union


@dataclass(frozen=True, slots=True)
class Span:
    """A region of source text: offsets [start, end), 1-based line and column."""

    start: int
    end: int
    line: int
    col: int
    end_line: int
    end_col: int


def _nospan():
    return field(default=None, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Num:
    """A number as written.

    `raw` is the exact source text of the replaceable region (sign included);
    `lead` is the operator text that belongs to the number in a linear sum
    ("+ ", "- ", "-") and `binary` says whether that operator joins it to a
    preceding term (then a write-back must keep an operator in front).
    `implicit` marks a coefficient of 1 that was not written (`+ x1`).
    """

    value: float
    raw: str = field(default="", compare=False, repr=False)
    span: Optional[Span] = _nospan()
    binary: bool = field(default=False, compare=False, repr=False)
    implicit: bool = field(default=False, compare=False, repr=False)

    def __eq__(self, other):  # NaN == NaN for IR equality
        if not isinstance(other, Num):
            return NotImplemented
        a, b = self.value, other.value
        return a == b or (math.isnan(a) and math.isnan(b))

    def __hash__(self):
        return hash("nan") if math.isnan(self.value) else hash(self.value)


@dataclass(frozen=True, slots=True)
class Range:
    lo: Num
    hi: Num
    span: Optional[Span] = _nospan()


# ---------------------------------------------------------------- variables


@dataclass(frozen=True, slots=True)
class Setting:
    """`key: value` inside a system or a variable: a word, a Num or a "text"."""

    key: str
    value: Union[str, Num]
    quoted: bool = False
    span: Optional[Span] = _nospan()
    key_span: Optional[Span] = _nospan()
    value_span: Optional[Span] = _nospan()
    args: Tuple[Union[str, "Num"], ...] = ()  # words and numbers after the value (`activation: highest 2`)


@dataclass(frozen=True, slots=True)
class Term:
    """`name = kind(arg, ...)`: a membership function (or an output term)."""

    name: str
    kind: str
    args: Tuple[Num, ...]
    span: Optional[Span] = _nospan()
    name_span: Optional[Span] = _nospan()
    kind_span: Optional[Span] = _nospan()
    formula: Optional["Expr"] = None  # kind "formula": its arithmetic (args are empty)
    height: Optional[Num] = None  # `H*kind(...)`: the membership times H (not a parameter)


@dataclass(frozen=True, slots=True)
class Domain:
    """A shared universe with its terms: inputs declared `: name` use them."""

    name: str
    range: Range
    unit: Optional[str] = None
    doc: Optional[str] = None
    terms: Tuple[Term, ...] = ()
    settings: Tuple[Setting, ...] = ()
    span: Optional[Span] = _nospan()
    name_span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Input:
    """`input a, b in [lo, hi] unit "doc"` or `input a, b: domain`.

    Several names in one declaration share the declaration (and its terms,
    which then are one set of parameters for all of them).
    """

    names: Tuple[str, ...]
    range: Optional[Range] = None
    domain: Optional[str] = None
    unit: Optional[str] = None
    doc: Optional[str] = None
    terms: Tuple[Term, ...] = ()
    settings: Tuple[Setting, ...] = ()
    span: Optional[Span] = _nospan()
    name_spans: Tuple[Span, ...] = field(default=(), compare=False, repr=False)
    domain_span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Output:
    """`output y in [lo, hi]` (numeric) or `output y: a | b` (class labels)."""

    name: str
    range: Optional[Range] = None
    classes: Tuple[str, ...] = ()
    unit: Optional[str] = None
    doc: Optional[str] = None
    terms: Tuple[Term, ...] = ()
    settings: Tuple[Setting, ...] = ()
    span: Optional[Span] = _nospan()
    name_span: Optional[Span] = _nospan()


# ---------------------------------------------------------------- expressions


@dataclass(frozen=True, slots=True)
class Var:
    name: str
    span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Lit:
    value: Num
    span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class BinOp:
    op: str  # + - * /
    left: "Expr"
    right: "Expr"
    span: Optional[Span] = _nospan()
    op_span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Neg:
    operand: "Expr"
    span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Call:
    func: str
    args: Tuple["Expr", ...]
    span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Is:
    """`var is [hedge ...] term`; hedges are applied innermost-last as written."""

    var: str
    term: str
    hedges: Tuple[str, ...] = ()
    span: Optional[Span] = _nospan()
    var_span: Optional[Span] = _nospan()
    term_span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Not:
    operand: "Expr"
    span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class And:
    operands: Tuple["Expr", ...]
    span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Or:
    operands: Tuple["Expr", ...]
    span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Paren:
    """Parentheses as written; kept so the formatter can reproduce them."""

    inner: "Expr"
    span: Optional[Span] = _nospan()


Expr = Union[Var, Lit, BinOp, Neg, Call, Is, Not, And, Or, Paren]


def strip_parens(e: Expr) -> Expr:
    while isinstance(e, Paren):
        e = e.inner
    return e


def names_in(e: Expr) -> List[str]:
    """The variable names an arithmetic expression reads, in order, once each."""
    out: List[str] = []

    def walk(e):
        e = strip_parens(e)
        if isinstance(e, Var):
            if e.name not in out:
                out.append(e.name)
        elif isinstance(e, BinOp):
            walk(e.left)
            walk(e.right)
        elif isinstance(e, Neg):
            walk(e.operand)
        elif isinstance(e, Call):
            for a in e.args:
                walk(a)
    walk(e)
    return out


def is_condition(e: Expr) -> bool:
    """True when e is a fuzzy condition (uses `is`, `and`, `or`, `not`)."""
    e = strip_parens(e)
    return isinstance(e, (Is, Not, And, Or))


# ---------------------------------------------------------------- declarations


@dataclass(frozen=True, slots=True)
class Let:
    """`let name [in range | : domain] [unit] = expr ["doc"]`.

    A derived input when `expr` is arithmetic, a named condition when it is a
    fuzzy condition. A derived input may carry terms of its own (indented).
    """

    name: str
    expr: Expr
    range: Optional[Range] = None
    domain: Optional[str] = None
    unit: Optional[str] = None
    doc: Optional[str] = None
    terms: Tuple[Term, ...] = ()
    settings: Tuple[Setting, ...] = ()
    span: Optional[Span] = _nospan()
    name_span: Optional[Span] = _nospan()
    domain_span: Optional[Span] = _nospan()

    @property
    def is_condition(self) -> bool:
        return is_condition(self.expr)


@dataclass(frozen=True, slots=True)
class LinTerm:
    """One term of a linear consequent: `coef * var`, or the constant (var None)."""

    coef: Num
    var: Optional[str] = None
    span: Optional[Span] = _nospan()
    var_span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Assign:
    """`output = c0 + c1*x1 + ...` (TSK). Terms keep the written order."""

    output: str
    terms: Tuple[LinTerm, ...]
    span: Optional[Span] = _nospan()
    output_span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class IsTerm:
    """`output is [hedge ...] term` (Mamdani, TSK output term, or a class label)."""

    output: str
    term: str
    hedges: Tuple[str, ...] = ()
    span: Optional[Span] = _nospan()
    output_span: Optional[Span] = _nospan()
    term_span: Optional[Span] = _nospan()


Consequent = Union[Assign, IsTerm]


@dataclass(frozen=True, slots=True)
class Rule:
    label: Optional[str]
    condition: Expr
    consequents: Tuple[Consequent, ...]
    weight: Optional[Num] = None
    span: Optional[Span] = _nospan()
    label_span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Binding:
    """`alias = input` in a block header or a mirror's mapping."""

    alias: str
    target: str
    span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Block:
    """A named group of rules; `params` bind local aliases to inputs."""

    name: str
    params: Tuple[Binding, ...]
    rules: Tuple[Rule, ...]
    span: Optional[Span] = _nospan()
    name_span: Optional[Span] = _nospan()
    settings: Tuple["Setting", ...] = ()  # `and:`, `or:`, `implication:` of its rules

    def setting(self, key: str) -> Optional[str]:
        """The block's own word for `key` (and, or, implication), or None."""
        for s in self.settings:
            if s.key == key:
                return str(s.value)
        return None


@dataclass(frozen=True, slots=True)
class Mirror:
    """`block name = mirror source(alias = input, ...), negate out, ...`.

    The rules of `source` again, with the aliases (or input names) rebound by
    `mapping` and the consequents of the `negate` outputs multiplied by -1.
    A mirror has no parameters of its own.
    """

    name: str
    source: str
    mapping: Tuple[Binding, ...]
    negate: Tuple[str, ...] = ()
    span: Optional[Span] = _nospan()
    name_span: Optional[Span] = _nospan()
    source_span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Check:
    """One `output op value` of an `expect` line.

    op: "~" (value, tol), "in" (value=lo, tol=hi) or "is" (label).
    """

    output: str
    op: str
    value: Optional[Num] = None
    tol: Optional[Num] = None
    label: Optional[str] = None
    span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Expect:
    inputs: Tuple[Tuple[str, Num], ...]
    checks: Tuple[Check, ...]
    span: Optional[Span] = _nospan()


@dataclass(frozen=True, slots=True)
class Bound:
    """One end of a tune bound: a number, or a percentage of the range."""

    value: Num
    percent: bool = False


@dataclass(frozen=True, slots=True)
class TuneLine:
    """`pattern, ... [in bounds]` or `fix pattern, ...` in a `tune` section.

    bounds: None (the default for each parameter), "range" (the variable's
    range) or a (lo, hi) pair of Bound. A percentage is of the variable's
    range: an offset from its low end for positions, a fraction of its width
    for widths (see fzc/params.py).
    """

    patterns: Tuple[str, ...]
    fixed: bool = False
    bounds: Union[None, str, Tuple[Bound, Bound]] = None
    span: Optional[Span] = _nospan()
    of_range: bool = False  # `of range` written after bounds that are no percentages
    # (an error the checker reports; kept so that formatting keeps it). Percentages
    # always print it, so for them it stays False.


@dataclass(frozen=True, slots=True)
class Tune:
    lines: Tuple[TuneLine, ...]
    span: Optional[Span] = _nospan()


Item = Union[Setting, Domain, Input, Let, Output, Rule, Block, Mirror, Expect, Tune]


@dataclass(frozen=True, slots=True)
class System:
    """`system name: kind` with its declarations in source order.

    kind: "tsk" (with order 0 or 1), "mamdani" or "classify".
    """

    name: str
    kind: str
    order: Optional[int]
    body: Tuple[Item, ...]
    span: Optional[Span] = _nospan()
    name_span: Optional[Span] = _nospan()
    kind_span: Optional[Span] = _nospan()

    def _of(self, cls):
        return tuple(i for i in self.body if isinstance(i, cls))

    @property
    def settings(self) -> Tuple[Setting, ...]:
        return self._of(Setting)

    def setting(self, key: str, default=None):
        for s in self.settings:
            if s.key == key:
                return s.value
        return default

    @property
    def domains(self) -> Tuple[Domain, ...]:
        return self._of(Domain)

    @property
    def input_decls(self) -> Tuple[Input, ...]:
        return self._of(Input)

    @property
    def input_names(self) -> Tuple[str, ...]:
        return tuple(n for d in self.input_decls for n in d.names)

    @property
    def lets(self) -> Tuple[Let, ...]:
        return self._of(Let)

    def condition_names(self) -> frozenset:
        """Names of lets that are conditions; `let C4 = C1` is one if C1 is."""
        names: set = set()
        for l in self.lets:
            e = strip_parens(l.expr)
            if is_condition(e) or (isinstance(e, Var) and e.name in names):
                names.add(l.name)
        return frozenset(names)

    @property
    def derived(self) -> Tuple[Let, ...]:
        c = self.condition_names()
        return tuple(l for l in self.lets if l.name not in c)

    @property
    def conditions(self) -> Tuple[Let, ...]:
        c = self.condition_names()
        return tuple(l for l in self.lets if l.name in c)

    @property
    def outputs(self) -> Tuple[Output, ...]:
        return self._of(Output)

    @property
    def output_names(self) -> Tuple[str, ...]:
        return tuple(o.name for o in self.outputs)

    @property
    def blocks(self) -> Tuple[Union[Block, Mirror], ...]:
        return tuple(i for i in self.body if isinstance(i, (Block, Mirror)))

    @property
    def expects(self) -> Tuple[Expect, ...]:
        return self._of(Expect)

    @property
    def tune(self) -> Optional[Tune]:
        t = self._of(Tune)
        return t[0] if t else None


@dataclass(frozen=True, slots=True)
class File:
    """A whole `.fz` file: its systems in order."""

    systems: Tuple[System, ...]

    def system(self, name: str) -> Optional[System]:
        for s in self.systems:
            if s.name == name:
                return s
        return None
