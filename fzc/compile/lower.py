"""Lowering: an `ir.System` to the flat, resolved form the code generator reads.

Names are gone here: variables are indices (the system's inputs in
declaration order, then its derived inputs), parameters are indices into the
theta vector (every parameter of the system, tunable or not, in
`module.parameters(system)` order), mirrors are expanded into ordinary rules
(aliases rebound, negated outputs carried as a sign), and named conditions
are trees of their own that rules refer to by name.

What is resolved how (settings and their defaults, term tables, mirror
expansion and labels) is read with the reference evaluator's own helpers
(ref_tables.Tables, ref_rules.expand_rules), so the compiler and the oracle
cannot disagree on names; only the arithmetic is written twice.

Nothing here holds a parameter's value: a Lowered system is pure structure,
so it (and the source generated from it) is the same for every theta.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Optional, Tuple, Union

from .. import ir
from ..params import slots
from ..terms import OUTPUT_ONLY
from .ref_ops import FUNCTIONS, HEDGES
from .ref_rules import expand_rules
from .ref_tables import Tables, err


# ---------------------------------------------------------------- structure

@dataclass(frozen=True)
class MF:
    """A term: its kind and the theta indices of its arguments."""

    kind: str
    params: Tuple[int, ...]
    line: int = 0
    formula: Optional[tuple] = None  # kind "formula": its Expr (with ("x",) for x)
    height: Optional[float] = None  # `H*kind(...)`: the membership times H


@dataclass(frozen=True)
class Atom:
    """`var is [hedges] term` with the variable resolved (aliases applied)."""

    var: int
    mf: MF
    hedges: Tuple[str, ...] = ()


@dataclass(frozen=True)
class Zero:
    """`var is [hedges] term` on a disabled input (`enabled: no`): 0, NaN or not."""


@dataclass(frozen=True)
class Degree:
    """`y is [hedges] T` on a numeric output: the degree the rules before this one
    concluded T with (docs/semantics.md, *Rules*), hedged."""

    out: int
    term: str
    hedges: Tuple[str, ...] = ()


@dataclass(frozen=True)
class Not:
    operand: "Cond"


@dataclass(frozen=True)
class And:
    operands: Tuple["Cond", ...]
    norm: Optional[str] = None  # the rule's block's own `and:`; None: the system's


@dataclass(frozen=True)
class Or:
    operands: Tuple["Cond", ...]
    norm: Optional[str] = None  # the rule's block's own `or:`; None: the system's


@dataclass(frozen=True)
class Named:
    name: str


Cond = Union[Atom, Zero, Degree, Not, And, Or, Named]

# derived-input arithmetic: ("var", i) | ("num", v) | ("bin", op, a, b) | ("neg", a)
# | ("call", name, (args...)); in formula terms also ("x",) (the term's own
# variable) and ("out", k) (output k, computed before)
Expr = tuple


@dataclass(frozen=True)
class Var:
    name: str
    clip: Optional[Tuple[float, float]]
    expr: Optional[Expr] = None  # derived inputs only
    line: int = 0


@dataclass(frozen=True)
class Linear:
    """A TSK value: the sum of (theta index, variable index or None for the
    constant) in written order, times sign."""

    terms: Tuple[Tuple[int, Optional[int]], ...]
    sign: float = 1.0


@dataclass(frozen=True)
class TermValue:
    """`y is T` for a TSK output term: constant(v) or linear(c0, c1, ...) over the inputs."""

    kind: str
    params: Tuple[int, ...]
    sign: float = 1.0
    hedges: Tuple[str, ...] = ()  # applied to the rule's strength
    formula: Optional[tuple] = None  # kind "formula": its Expr (("out", k) reads output k)
    term: Optional[str] = None  # T's name: an output's `aggregation:` joins T's shares
    mf: Optional[MF] = None  # a membership kind: T's membership of the strength (fuzzylite)


@dataclass(frozen=True)
class Inverse:
    """`y is [hedges] T` for a Tsukamoto output: the point where T's membership is
    the (hedged) rule strength."""

    mf: MF
    hedges: Tuple[str, ...] = ()
    term: Optional[str] = None  # T's name: an output's `aggregation:` joins T's shares
    sign: float = 1.0


@dataclass(frozen=True)
class Fuzzy:
    """`y is [hedges] T` for a Mamdani output."""

    mf: MF
    hedges: Tuple[str, ...] = ()  # applied to T's membership
    strength: Tuple[str, ...] = ()  # `hedges: strength`: applied to the rule's strength
    term: Optional[str] = None  # T's name (a condition may read its degree)


@dataclass(frozen=True)
class Label:
    index: int


Consequent = Union[Linear, TermValue, Inverse, Fuzzy, Label]


@dataclass(frozen=True)
class Rule:
    label: str
    cond: Cond
    weight: Optional[int]  # theta index, None for weight 1
    consequents: Tuple[Tuple[int, Consequent], ...]  # (output index, consequent)
    line: int = 0
    implication: Optional[str] = None  # the rule's block's own; None: the system's
    block: Optional[str] = None  # the block (or mirror) it came from
    activation: Optional[tuple] = None  # its block's (method, rules, comparator, threshold)


@dataclass(frozen=True)
class Output:
    name: str
    kind: str  # "tsk" | "tsukamoto" | "mamdani" | "class"
    range: Optional[Tuple[float, float]]
    clip: bool
    default: float
    classes: Tuple[str, ...] = ()
    line: int = 0
    defuzzify: Optional[str] = None
    aggregation: Optional[str] = None
    resolution: int = 200
    hold: bool = False  # `hold: yes`: NaN where no rule fires, filled from the previous row
    nan_default: bool = False  # `nan_default: yes`: a NaN value is the default too


@dataclass(frozen=True)
class Lowered:
    name: str
    kind: str
    n_inputs: int
    n_params: int
    vars: Tuple[Var, ...]  # inputs, then derived inputs
    conditions: Tuple[Tuple[str, Cond, int], ...]  # (name, tree, line)
    rules: Tuple[Rule, ...]
    outputs: Tuple[Output, ...]
    and_: str
    or_: str
    implication: str
    aggregation: str
    defuzzify: Optional[str]
    resolution: int
    classify: str
    line: int = 0

    @property
    def inputs(self) -> Tuple[str, ...]:
        return tuple(v.name for v in self.vars[:self.n_inputs])

    def condition(self, name: str) -> Cond:
        for n, c, _ in self.conditions:
            if n == name:
                return c
        raise KeyError(name)


# ---------------------------------------------------------------- lowering

def _line(node) -> int:
    sp = getattr(node, "span", None)
    return sp.line if sp is not None else 0


class _Lowerer:
    def __init__(self, system: ir.System):
        self.system = system
        self.t = Tables(system)
        self.index: Dict[int, int] = {id(s.num): i for i, s in enumerate(slots(system))}
        self.n_params = len(self.index)
        names = list(system.input_names) + [d.name for d in self.t.derived]
        self.var_index = {n: i for i, n in enumerate(names)}
        self.n_inputs = len(system.input_names)

    def param(self, num: ir.Num) -> int:
        try:
            return self.index[id(num)]
        except KeyError:  # a number the parameter table does not know: a bug of ours
            raise err(f"internal: a number on line {_line(num)} is not a parameter slot")

    def mf(self, term: ir.Term, before=()) -> MF:
        """`before`: the outputs a formula reads as of this evaluation (a Mamdani
        output's: those declared before its own); any other its value before."""
        if term.kind == "formula":
            return MF("formula", (), _line(term), self.arith(term.formula, True, before))
        h = None if term.height is None else float(term.height.value)
        return MF(term.kind, tuple(self.param(a) for a in term.args), _line(term), None, h)

    # ------------------------------------------------------------ variables
    def variables(self) -> Tuple[Var, ...]:
        out = []
        for name in self.var_index:
            v = self.t.vars[name]
            clip = v.range if v.clip else None
            if v.derived is None:
                out.append(Var(name, clip, None, 0))
            else:
                out.append(Var(name, clip, self.arith(v.derived.expr), _line(v.derived)))
        return tuple(out)

    def arith(self, e, formula: bool = False, before=None) -> Expr:
        """`before`: in a formula, the outputs computed before it (None: all); it
        reads any other's value of the evaluation before, ("prev", k)."""
        e = ir.strip_parens(e)
        if isinstance(e, ir.Lit):
            return ("num", float(e.value.value))
        if isinstance(e, ir.Var):
            if formula and e.name == "x":
                return ("x",)
            if formula and e.name in self.system.output_names:
                k = list(self.system.output_names).index(e.name)
                return ("out", k) if before is None or e.name in before else ("prev", k)
            if e.name not in self.var_index:
                raise err(f"'{e.name}' is not a number here", e.span)
            return ("var", self.var_index[e.name])
        if isinstance(e, ir.BinOp):
            return ("bin", e.op, self.arith(e.left, formula, before),
                    self.arith(e.right, formula, before))
        if isinstance(e, ir.Neg):
            return ("neg", self.arith(e.operand, formula, before))
        if isinstance(e, ir.Call):
            f, arity = FUNCTIONS.get(e.func, (None, -1))
            if f is None or (arity is None and not e.args) or (arity not in (None, len(e.args))):
                raise err(f"bad call of '{e.func}'", e.span)
            return ("call", e.func, tuple(self.arith(a, formula, before) for a in e.args))
        raise err("a derived input is arithmetic, not a condition", getattr(e, "span", None))

    # ------------------------------------------------------------ conditions
    def cond(self, e, resolve, stack=(), norms=()) -> Cond:
        e = ir.strip_parens(e)
        if isinstance(e, ir.Is):
            name = resolve(e.var)
            var = self.t.vars.get(name)
            out = self.t.outputs.get(name) if var is None else None
            if out is not None and not out.enabled and e.term in out.terms:
                return Zero()  # a disabled output: 0, hedges and all (fuzzylite)
            if out is not None and out.kind != "class" and e.term in out.terms:
                for h in e.hedges:
                    if h not in HEDGES:
                        raise err(f"unknown hedge '{h}'", e.span)
                if stack:
                    raise err(f"a named condition cannot read output '{name}'", e.span)
                return Degree(list(self.t.outputs).index(name), e.term, tuple(e.hedges))
            if var is None or e.term not in var.terms:
                raise err(f"'{name}' has no term '{e.term}'", e.span)
            for h in e.hedges:
                if h not in HEDGES:
                    raise err(f"unknown hedge '{h}'", e.span)
            if not var.enabled:
                return Zero()
            return Atom(self.var_index[name], self.mf(var.terms[e.term]), tuple(e.hedges))
        if isinstance(e, ir.Not):
            return Not(self.cond(e.operand, resolve, stack, norms))
        if isinstance(e, ir.And):
            return And(tuple(self.cond(x, resolve, stack, norms) for x in e.operands),
                       dict(norms).get("and"))
        if isinstance(e, ir.Or):
            return Or(tuple(self.cond(x, resolve, stack, norms) for x in e.operands),
                      dict(norms).get("or"))
        if isinstance(e, ir.Var) and e.name in self.t.conditions:
            if e.name in stack:
                raise err(f"condition '{e.name}' refers to itself", e.span)
            return Named(e.name)
        raise err("expected a condition", getattr(e, "span", None))

    def conditions(self):
        out = []
        for name, let in self.t.conditions.items():
            out.append((name, self.cond(let.expr, lambda n: n, (name,)), _line(let)))
        return tuple(out)

    # ------------------------------------------------------------ rules
    def consequent(self, r, c, outputs) -> Tuple[int, Consequent]:
        names = [o.name for o in outputs]
        if c.output not in names:
            raise err(f"rule {r.label}: '{c.output}' is not an output", c.span)
        k = names.index(c.output)
        o = self.t.outputs[c.output]
        sign = -1.0 if c.output in r.negate else 1.0
        if sign < 0 and o.kind != "tsk":
            raise err(f"mirror '{r.block}' negates '{c.output}', which is not a TSK output")
        if isinstance(c, ir.Assign):
            if o.kind != "tsk":
                raise err(f"rule {r.label}: '{c.output} = ...' is for TSK outputs", c.span)
            terms = []
            for lt in c.terms:
                if lt.var is None:
                    terms.append((self.param(lt.coef), None))
                else:
                    name = r.resolve(lt.var)
                    if name not in self.var_index:
                        raise err(f"rule {r.label}: '{lt.var}' is not an input", lt.span)
                    terms.append((self.param(lt.coef), self.var_index[name]))
            return k, Linear(tuple(terms), sign)
        if o.kind == "class":
            if c.term not in o.classes or c.hedges:
                raise err(f"rule {r.label}: '{c.term}' is not a class of '{o.name}'", c.span)
            return k, Label(o.classes.index(c.term))
        t = o.terms.get(c.term)
        if t is None:
            raise err(f"rule {r.label}: output '{o.name}' has no term '{c.term}'", c.span)
        for h in c.hedges:
            if h not in HEDGES:
                raise err(f"unknown hedge '{h}'", c.span)
        if o.kind == "tsukamoto":
            return k, Inverse(self.mf(t), tuple(c.hedges), c.term)
        if o.kind == "tsk":
            if t.kind == "linear" and len(t.args) != self.n_inputs + 1:
                raise err(f"output '{o.name}', term '{t.name}' needs {self.n_inputs + 1} "
                          f"coefficients", t.span)
            return k, TermValue(t.kind, tuple(self.param(a) for a in t.args), sign,
                                tuple(c.hedges),
                                self.arith(t.formula, True, names[:k]) if t.kind == "formula"
                                else None,
                                c.term, None if t.kind in OUTPUT_ONLY or t.kind == "formula"
                                else self.mf(t))
        mf = self.mf(t, names[:k])
        if self.t.hedges == "strength":
            return k, Fuzzy(mf, (), tuple(c.hedges), c.term)
        return k, Fuzzy(mf, tuple(c.hedges), (), c.term)

    def lower(self) -> Lowered:
        s, t = self.system, self.t
        outputs = tuple(
            Output(o.name, o.kind, o.range, o.clip, o.default, o.classes, _line(o.decl),
                   o.defuzzify, o.aggregation, o.resolution, o.hold, o.nan_default)
            for o in t.outputs.values())
        rules = []
        for r in expand_rules(s):
            cond = self.cond(r.rule.condition, r.resolve, (), r.norms)
            w = None if r.rule.weight is None else self.param(r.rule.weight)
            cons = tuple(self.consequent(r, c, outputs) for c in r.rule.consequents)
            rules.append(Rule(r.label, cond, w, cons, _line(r.rule),
                              dict(r.norms).get("implication"), r.block, r.activation))
        return Lowered(
            name=s.name, kind=s.kind, n_inputs=self.n_inputs, n_params=self.n_params,
            vars=self.variables(), conditions=self.conditions(), rules=tuple(rules),
            outputs=outputs, and_=t.and_, or_=t.or_, implication=t.implication,
            aggregation=t.aggregation, defuzzify=t.defuzzify, resolution=t.resolution,
            classify=t.classify, line=_line(s))


def lower(system: ir.System) -> Lowered:
    """The lowered form of `system` (raises FzError on what cannot be resolved)."""
    return _Lowerer(system).lower()
