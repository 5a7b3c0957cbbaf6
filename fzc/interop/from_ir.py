"""A checked `.fz` system as an engine model (model.py), for the writers.

What `.fz` says and an engine cannot is either expanded with the same
meaning or recorded as a `Dropped` item (the construct, where it is in the
`.fz` file, and what dropping it loses); `export_text` (exports.py) stops on
those unless asked to be lossy. Expansions, all exact:

- blocks with aliases and mirrors: their rules written out, aliases replaced,
  a mirror's negated outputs through negated copies of the terms;
- named conditions: written inline (in parentheses);
- `not (...)` around a compound condition: pushed inward (De Morgan) when
  `or` is the dual of `and` (product/probor, min/max, ...), the only case the
  two agree (in real arithmetic; the last bits may round differently; not for
  the drastic and nilpotent pairs, whose branches a rounding can flip);
  `not (x is T)` is `x is not T` always; nots are counted, never cancelled;
- a domain or an input declaration with several names: each input gets its
  own copy of the terms;
- `gauss(c, w)` is fuzzylite's Gaussian(c, w / sqrt(2)); a Gaussian or bell of
  width 0 (1 at its centre only) is Rectangle(c, c), as fuzzylite's would be NaN there;
- `discrete` points are written sorted by x, the order .fz reads them in;
- a TSK consequent written out (`y = 0.5 + 2*x`) becomes a Constant or Linear
  term of its own, named after the rule (`rule_3`).

Rule order is kept; consecutive rules of one block (or of no block) form one
rule block, named after the block.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from typing import Dict, List, Optional, Set, Tuple

from .. import ir
from ..compile.ref_rules import ExpandedRule, enabled, expand_rules
from ..compile.ref_tables import Tables
from ..errors import FzError
from ..numbers import format_number
from . import model as m

# De Morgan pairs that agree in floating point up to rounding. The drastic and
# nilpotent pairs are dual in real arithmetic too, but they branch on exact
# values (a == 1, a + b > 1): 1 - a rounds a degree of 1e-20 to exactly 1 and
# flips the branch, so for them `not (...)` is refused rather than rewritten.
DUALS = {("product", "probor"), ("min", "max"), ("bounded_difference", "bounded_sum"),
         ("einstein_product", "einstein_sum"), ("hamacher_product", "hamacher_sum")}

FL_TNORM = m.invert(m.TNORMS)
FL_SNORM = m.invert(m.SNORMS)


@dataclass
class Dropped:
    """Something the target cannot carry: what it is, and where it is in the .fz file."""

    what: str
    span: Optional[ir.Span] = None
    changes_outputs: bool = True  # False for what only documents (units, docs, checks)


class _Skip(Exception):
    """A rule that cannot be written; the reason is already recorded."""


_CONCLUSION_HEDGES = ("FuzzyLite applies a conclusion's hedge to the rule's degree, not "
                      "to the term",
                      "MATLAB applies a conclusion's not to the output set, not to the "
                      "rule's degree")


class Builder:
    """ir.System -> model.Engine, with every loss recorded in `dropped`."""

    def __init__(self, system: ir.System, fmt: str = "fll", smap=None):
        self.system = system
        self.smap = smap
        self.nots = fmt == "fcl"  # the target has NOT (...) and rule labels (FCL)
        self.fmt = fmt
        self.t = Tables(system)
        self.dropped: List[Dropped] = []
        self.kind = system.kind
        if self.kind == "classify" or any(o.classes for o in system.outputs):
            msg = (f"system '{system.name}' classifies (class-label outputs): FuzzyLite, "
                   f"FIS and FCL engines have numeric outputs only")
            raise smap.error(msg, system.span) if smap is not None else FzError(msg)
        self.eng = m.Engine(name=system.name)
        self.inputs = list(system.input_names)
        self.derived = {l.name for l in self.t.derived}
        self.extra_terms: Dict[str, List[m.Term]] = {}
        self.negated: Dict[Tuple[str, str], str] = {}  # (output, term) -> its negated copy
        self.norms: Dict[str, str] = {}  # the current rule's block's own norms

    def drop(self, what: str, node=None, changes_outputs: bool = True) -> None:
        self.dropped.append(Dropped(what, getattr(node, "span", None), changes_outputs))

    # ------------------------------------------------------------ variables
    def build(self) -> m.Engine:
        s = self.system
        decl_of = {n: d for d in s.input_decls for n in d.names}
        for name in self.inputs:
            d = decl_of[name]
            v = self.t.vars[name]
            mv = m.Variable(name, "input", v.range[0], v.range[1], description=d.doc,
                            lock_range=v.clip, origin=d, enabled=v.enabled)
            mv.terms = [self.term(t, v.range) for t in v.terms.values()]
            self._unit(d, name)
            self.eng.inputs.append(mv)
        for let in self.t.derived:
            self.drop(f"derived input '{let.name}' (and the rules that use it)", let)
        for o in s.outputs:
            self.eng.outputs.append(self.output(o))
        self.rules()
        for o in self.eng.outputs:
            o.terms.extend(self.extra_terms.get(o.name, []))
        for e in s.expects:
            self.drop("an expect line (a check, not part of the controller)", e, False)
        if s.tune is not None:
            self.drop("the tune section (which parameters may be tuned)", s.tune, False)
        return self.eng

    def _unit(self, decl, name: str) -> None:
        unit = decl.unit
        dom = getattr(decl, "domain", None)
        if unit is None and dom is not None and dom in self.t.domains:
            unit = self.t.domains[dom].unit
        if unit:
            self.drop(f"the unit '{unit}' of '{name}'", decl, False)

    def output(self, o: ir.Output) -> m.Variable:
        t = self.t.outputs[o.name]
        lo, hi = t.range if t.range is not None else (-math.inf, math.inf)  # a free TSK output
        default, hold = (t.default, t.hold) if t.enabled else _declared(o)
        mv = m.Variable(o.name, "output", lo, hi, description=o.doc, lock_range=t.clip,
                        default=default, lock_previous=hold, origin=o, enabled=t.enabled)
        self._unit(o, o.name)
        if t.clip and not math.isnan(t.default) and not lo <= t.default <= hi:
            self.drop(f"the default {t.default:g} of '{o.name}', outside its range while it "
                      f"clips (the engine clips the default too; .fz does not)", o)
        if t.kind == "mamdani":
            mv.aggregation = FL_SNORM[t.aggregation]
            mv.defuzzifier = m.invert(m.INTEGRAL)[t.defuzzify]
            mv.resolution = t.resolution
        elif t.kind == "tsukamoto":
            mv.defuzzifier = "WeightedSum" if t.defuzzify == "tsukamoto_sum" else "WeightedAverage"
            mv.weighted_type = "Tsukamoto"
        else:
            mv.defuzzifier = m.invert(m.WEIGHTED)[t.defuzzify]
            mv.weighted_type = "TakagiSugeno"
        if t.kind != "mamdani" and t.aggregation is not None:  # joins a term's activations
            mv.aggregation = FL_SNORM[t.aggregation]
        mv.terms = [self.term(x, t.range, t.kind == "mamdani") for x in t.terms.values()]
        return mv

    def term(self, t: ir.Term, rng, axis: bool = False) -> m.Term:
        """`axis`: a Mamdani output's term, a membership on its axis."""
        mt = self._term(t, rng, axis)
        mt.origin = t
        return mt

    def _term(self, t: ir.Term, rng, axis: bool = False) -> m.Term:
        if t.kind == "formula":
            from .formula import names_in, write_formula
            bad = [n for n in names_in(t.formula) if n in self.derived]
            if bad:  # the derived input is not written, so the formula could not read it
                msg = (f"the formula term '{t.name}' reads the derived input '{bad[0]}', "
                       f"which an engine cannot carry")
                raise self.smap.error(msg, t.span) if self.smap is not None else FzError(msg)
            e, sign = ir.strip_parens(t.formula), 1.0
            while isinstance(e, ir.Neg):
                e, sign = ir.strip_parens(e.operand), -sign
            if isinstance(e, ir.Lit):  # a number: fuzzylite's Constant (its value at every x;
                # pyfuzzylite's Function of no x gives one number, not one per point)
                return m.Term(t.name, "Constant", [sign * float(e.value.value)])
            text = write_formula(t.formula)
            if axis and "x" not in names_in(t.formula):  # reads the row's values, not x:
                # pyfuzzylite's Function of no x gives one number, not one per point
                text = f"({text}) + (0 * x)"
            return m.Term(t.name, "Function", [], formula=text)
        args = [float(a.value) for a in t.args]
        h = 1.0 if t.height is None else float(t.height.value)
        if t.kind in ("gauss", "gaussian", "bell") and args[1] == 0.0:
            # 1 at the centre, 0 elsewhere in .fz; fuzzylite's Gaussian and Bell give
            # 0/0 = NaN there. Its Rectangle(c, c) is the same set
            return m.Term(t.name, "Rectangle", [args[0], args[0]], height=h)
        if t.kind == "gauss":
            return m.Term(t.name, "Gaussian", [args[0], args[1] / math.sqrt(2.0)], height=h)
        if t.kind == "discrete":  # .fz sorts the points by x; fuzzylite reads them as written
            pairs = sorted(zip(args[0::2], args[1::2]), key=lambda p: p[0])  # stable, as .fz
            args = [v for p in pairs for v in p]
        if t.kind == "linear":
            return m.Term(t.name, "Linear", args[1:] + args[:1])
        return m.Term(t.name, m.FZ_KINDS[t.kind], args, height=h)

    # ------------------------------------------------------------ rules
    def rules(self) -> None:
        t = self.t
        mamdani = self.kind == "mamdani"
        current = None
        written = 0
        for r in expand_rules(self.system, disabled=True):
            if r.block is None or r.block not in {m_.name for m_ in self.system.blocks
                                                  if isinstance(m_, ir.Mirror)}:
                written += 1
                if r.rule.label is not None and r.rule.label != str(written) and not self.nots:
                    self.drop(f"the label '{r.rule.label}' of a rule (rules are numbered "
                              f"in order)", r.rule, False)
            self.norms = dict(r.norms)
            try:
                cond = self.node(r.rule.condition, r, 0)
                groups = self.consequents(r)
                self._split_reads(r, cond, groups)
            except _Skip:
                continue
            weight = None if r.rule.weight is None else float(r.rule.weight.value)
            if current is None or current.name != (r.block or ""):
                # a block's own norms (a mirror's rules keep their source block's)
                current = m.RuleBlock(name=r.block or "",
                                      conjunction=FL_TNORM[r.norm("and", t.and_)],
                                      disjunction=FL_SNORM[r.norm("or", t.or_)],
                                      implication=(FL_TNORM[r.norm("implication", t.implication)]
                                                   if mamdani else None),
                                      origin=self._block_node(r.block))
                if r.activation is not None:  # the block's (a mirror: its source's)
                    current.activation, current.activation_params = fl_activation(r.activation)
                current.enabled = enabled(getattr(self._block_node(r.block), "settings", ()))
                self.eng.blocks.append(current)
            base = r.label if r.label[:1].isalpha() else f"r{r.label}"
            for k, props in enumerate(groups):
                current.rules.append(m.Rule(cond if k == 0 else copy.deepcopy(cond), props,
                                            weight, label=r.label if k == 0 else f"{base}_{k + 1}",
                                            origin=r.rule))

    def _split_reads(self, r: ExpandedRule, cond: m.Node, groups) -> None:
        """A rule written as several (its conclusions' hedges do not nest) whose
        condition reads a degree one of the first ones concludes: the later
        ones would read it after those (fuzzylite's order), not before."""
        if len(groups) < 2:
            return
        on = {n for n, o in self.t.outputs.items() if o.enabled}
        reads = {(p.var, p.term) for p in _props(cond) if p.var in on}
        early = sorted({f"{p.var} is {p.term}" for g in groups[:-1] for p in g
                        if (p.var, p.term) in reads})
        if early:
            self.drop(f"rule {r.label}: its conclusions are written as rules of their own "
                      f"(their hedges do not nest), and its condition reads "
                      f"'{early[0]}', which the first of them concludes (the others "
                      f"would read it after that)", r.rule)
            raise _Skip()

    def _block_node(self, name):
        return next((b for b in self.system.blocks if b.name == name), None)

    def _var(self, name: str, r: ExpandedRule, node) -> str:
        v = r.resolve(name)
        if v in self.derived:
            self.drop(f"rule {r.label}: it reads the derived input '{v}'", r.rule)
            raise _Skip()
        return v

    def node(self, e: ir.Expr, r: ExpandedRule, negated: int) -> m.Node:
        """A condition as a model tree; `negated` nots pushed inward. They are
        counted, not cancelled: 1 - (1 - m) is not always m in floating point."""
        if isinstance(e, ir.Paren):
            inner = self.node(e.inner, r, negated)
            return inner if isinstance(inner, (m.Prop, m.Group, m.Not)) else m.Group(inner)
        if isinstance(e, ir.Is):
            v = r.resolve(e.var)
            off = self.t.vars.get(v) or self.t.outputs.get(v)
            if negated % 2 and off is not None and not off.enabled:
                # `not x is T` on a disabled variable is 1 in .fz; fuzzylite's
                # `x is not T` is 0 (it hedges nothing there)
                self.drop(f"rule {r.label}: 'not' over a condition on the disabled "
                          f"variable '{v}' (1 in .fz, 0 in fuzzylite)", r.rule)
                raise _Skip()
            return m.Prop(self._var(e.var, r, e), ("not",) * negated + tuple(e.hedges), e.term)
        if isinstance(e, ir.Var):  # a named condition, inline (global scope)
            let = self.t.conditions[e.name]
            inner = self.node(let.expr, ExpandedRule(r.label, r.rule), negated)
            return inner if isinstance(inner, (m.Prop, m.Group, m.Not)) else m.Group(inner)
        if isinstance(e, ir.Not):
            if self.nots and not isinstance(ir.strip_parens(e.operand), (ir.Is, ir.Not)):
                node = self.node(e.operand, r, 0)
                for _ in range(negated + 1):
                    node = m.Not(node if isinstance(node, m.Group) else m.Group(node))
                return node
            return self.node(e.operand, r, negated + 1)
        if isinstance(e, (ir.And, ir.Or)):
            op = "and" if isinstance(e, ir.And) else "or"
            system = self.t.and_ if op == "and" else self.t.or_
            mine, block = r.norm(op, system), self.norms.get(op, system)
            if mine != block:  # a named condition (the system's norms) in a block with its own
                self.drop(f"rule {r.label}: a named condition's '{op}' ({mine}, the "
                          f"system's) inline in a block whose '{op}' is {block}", r.rule)
                raise _Skip()
            and_, or_ = r.norm("and", self.t.and_), r.norm("or", self.t.or_)
            if negated:
                if (and_, or_) not in DUALS:
                    self.drop(f"rule {r.label}: 'not' of an {op} (exact only when or is the "
                              f"dual of and; here and is {and_}, or is {or_})",
                              r.rule)
                    raise _Skip()
                if negated % 2:
                    op = "or" if op == "and" else "and"
            parts = [self.node(x, r, negated) for x in e.operands]
            parts = [p if not isinstance(p, m.Op) or p.op == op and i == 0 else m.Group(p)
                     for i, p in enumerate(parts)]
            acc = parts[0]
            for p in parts[1:]:
                acc = m.Op(op, acc, p)
            return acc
        raise FzError(f"rule {r.label}: not a condition")

    def consequents(self, r: ExpandedRule) -> List[List[m.Prop]]:
        """The conclusions, in groups that each make one engine rule. fuzzylite
        hedges the rule's degree in place, conclusion after conclusion, which is
        what a TSK or Tsukamoto conclusion's hedges mean in .fz (and a Mamdani
        one's under `hedges: strength`) when each one's
        hedges end with those before it; where they do not, the conclusions go
        to rules of their own (same condition and weight)."""
        groups: List[List[m.Prop]] = []
        carried: Optional[Tuple[str, ...]] = None  # None: no group open
        own: Optional[int] = None  # the group of conclusions whose hedges are their own
        for c in r.rule.consequents:
            o = self.t.outputs[c.output]
            neg = c.output in r.negate
            if isinstance(c, ir.Assign):
                want: Tuple[str, ...] = ()
                term = self._assign(c, r, neg)
            else:
                want = tuple(c.hedges)
                if want and o.kind == "mamdani" and \
                        (self.t.hedges == "strength") == (self.fmt == "fis"):
                    self.drop(f"rule {r.label}: the hedge '{' '.join(want)}' in its "
                              f"conclusion ({_CONCLUSION_HEDGES[self.fmt == 'fis']})", r.rule)
                    raise _Skip()
                term = c.term
                if neg:
                    term = self._negated(c.output, o.terms[c.term])
            if self.fmt == "fis" and o.kind == "mamdani":
                # MATLAB: a Mamdani conclusion's hedges (not) are its own, on its set
                if own is None:
                    own = len(groups)
                    groups.append([])
                groups[own].append(m.Prop(c.output, want, term))
                continue
            if carried is not None and want[len(want) - len(carried):] == carried \
                    and len(want) >= len(carried):
                written = want[:len(want) - len(carried)]
            else:
                groups.append([])
                written = want
            carried = want
            groups[-1].append(m.Prop(c.output, written, term))
        return groups

    def _fresh(self, output: str, base: str) -> str:
        base = re.sub(r"\W", "_", base)
        have = set(self.t.outputs[output].terms) | {t.name for t in
                                                    self.extra_terms.get(output, [])}
        name, k = base, 2
        while name in have:
            name, k = f"{base}_{k}", k + 1
        return name

    def _negated(self, output: str, t: ir.Term) -> str:
        """The name of t's negated copy (one per term: fuzzylite joins the
        activations of one term as `.fz` joins a term's negated conclusions)."""
        if (output, t.name) in self.negated:
            return self.negated[(output, t.name)]
        mt = self.term(t, None)
        mt.params = [0.0 - x for x in mt.params]
        mt.name = self._fresh(output, f"{t.name}_neg")
        self.extra_terms.setdefault(output, []).append(mt)
        self.negated[(output, t.name)] = mt.name
        return mt.name

    def _assign(self, c: ir.Assign, r: ExpandedRule, neg: bool) -> str:
        const = 0.0
        coef = {n: 0.0 for n in self.inputs}
        for lt in c.terms:
            v = float(lt.coef.value)
            if lt.var is None:
                const += v
            else:
                coef[self._var(lt.var, r, lt)] += v
        sign = -1.0 if neg else 1.0
        name = self._fresh(c.output, f"rule_{r.label}")
        if any(coef.values()) or self.system.order == 1:
            t = m.Term(name, "Linear", [0.0 + sign * coef[n] for n in self.inputs]
                       + [0.0 + sign * const])
        else:
            t = m.Term(name, "Constant", [0.0 + sign * const])
        self.extra_terms.setdefault(c.output, []).append(t)
        return name


def _props(n: m.Node) -> List[m.Prop]:
    """The propositions of a condition, in order."""
    if isinstance(n, m.Prop):
        return [n]
    if isinstance(n, m.Op):
        return _props(n.left) + _props(n.right)
    if isinstance(n, (m.Not, m.Group)):
        return _props(n.operand if isinstance(n, m.Not) else n.inner)
    return []


_FL_CMP = {"lt": "<", "le": "<=", "eq": "==", "ne": "!=", "ge": ">=", "gt": ">"}


def fl_activation(act) -> Tuple[str, str]:
    """fuzzylite's (class, parameters) for a block's activation_of(...)."""
    name, n, cmp, thr = act
    num = lambda x: format_number(float(x))  # noqa: E731
    params = {"first": f"{n} {num(thr)}", "last": f"{n} {num(thr)}", "highest": str(n),
              "lowest": str(n), "proportional": "", "threshold": f"{_FL_CMP[cmp]} {num(thr)}"}
    return name.capitalize(), params[name]


def unsupported_activation(eng: m.Engine, fmt: str) -> List["Dropped"]:
    """Blocks with an activation other than General: FIS and FCL have none (each is
    set back to General and returned)."""
    out = []
    for b in eng.blocks:
        if b.activation != "General":
            act = f"{b.activation} {b.activation_params}".strip()
            out.append(Dropped(f"the activation '{act}' of rule block '{b.name}' ({fmt} "
                               f"activates every rule)", origin_span(b)))
            b.activation, b.activation_params = "General", ""
    return out


def _ops(n: m.Node, used: Set[str]) -> None:
    if isinstance(n, m.Op):
        used.add(n.op)
        _ops(n.left, used)
        _ops(n.right, used)
    elif isinstance(n, (m.Group, m.Not)):
        _ops(n.inner if isinstance(n, m.Group) else n.operand, used)


def blank_unused_operators(eng: m.Engine) -> None:
    """An operator no rule of a block uses is written `none` (as fuzzylite does)."""
    for b in eng.blocks:
        used: Set[str] = set()
        for rule in b.rules:
            _ops(rule.antecedent, used)
        b.conjunction = b.conjunction if "and" in used else None
        b.disjunction = b.disjunction if "or" in used else None


def _declared(o: ir.Output) -> Tuple[float, bool]:
    """A disabled output's `default:` and `hold:` as written (the tables' are NaN and
    no: it is never computed), for an engine to carry them."""
    d = next((st.value for st in o.settings if st.key == "default"), None)
    hold = any(st.key == "hold" and st.value == "yes" for st in o.settings)
    return (float(d.value) if isinstance(d, ir.Num) else math.nan), hold


def system_to_engine(system: ir.System, fmt: str = "fll",
                     smap=None) -> Tuple[m.Engine, List[Dropped]]:
    """The engine for `fmt` ("fll", "fis", "fcl"), and what it cannot carry."""
    b = Builder(system, fmt, smap)
    return b.build(), b.dropped


def origin_span(x):
    """The source span an engine item came from, if any."""
    return getattr(getattr(x, "origin", None), "span", None)


def _finite_range(v: m.Variable) -> Tuple[float, float]:
    """A finite range for a variable whose range has an infinite end: the window that
    fzc plot and lint use (`terms.view_range`: beyond the terms' positions)."""
    from ..terms import view_range

    return view_range(v.lo, v.hi, [t.origin for t in v.terms if getattr(t, "origin", None)])


def variable_limits(eng: m.Engine, a_file: str, fmt: str, lock: str) -> List[Dropped]:
    """What FIS and FCL alike cannot carry of the variables: docs, input clipping and
    a resolution other than the default; each is removed from `eng` and returned."""
    out: List[Dropped] = []
    for v in eng.inputs + eng.outputs:
        if v.description:
            out.append(Dropped(f"the doc of '{v.name}' ({fmt} has no descriptions)",
                               origin_span(v), False))
            v.description = None
    for v in eng.inputs:
        if v.lock_range:
            out.append(Dropped(f"'clip: yes' of input '{v.name}' ({fmt} inputs have no "
                               f"{lock})", origin_span(v)))
            v.lock_range = False
    for v in eng.inputs:
        if not (math.isfinite(v.lo) and math.isfinite(v.hi)):
            was = f"[{format_number(v.lo)}, {format_number(v.hi)}]"
            v.lo, v.hi = _finite_range(v)
            out.append(Dropped(f"the range {was} of input '{v.name}' ({fmt} ranges are "
                               f"finite; written [{format_number(v.lo)}, "
                               f"{format_number(v.hi)}], the window fzc plot and lint use)",
                               origin_span(v)))
    for v in eng.outputs:
        if not (math.isfinite(v.lo) and math.isfinite(v.hi)):
            was = ("has no range" if v.lo == -math.inf and v.hi == math.inf else
                   f"has the range [{format_number(v.lo)}, {format_number(v.hi)}]")
            v.lo, v.hi = _finite_range(v)
            out.append(Dropped(f"output '{v.name}' {was} ({fmt} ranges are finite; written "
                               f"[{format_number(v.lo)}, {format_number(v.hi)}], the window "
                               f"fzc plot and lint use)", origin_span(v)))
        if v.resolution not in (None, m.DEFAULT_RESOLUTION):
            out.append(Dropped(f"resolution {v.resolution} ({a_file} is read with "
                               f"{m.DEFAULT_RESOLUTION})", origin_span(v)))
    return out

