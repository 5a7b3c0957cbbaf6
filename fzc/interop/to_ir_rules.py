"""An engine's rule blocks as `.fz` rules, and what they use.

`Uses.of(engine)` finds which blocks use `and`, `or` and implication, which
outputs are concluded, and which TSK terms are concluded more than once: the
settings (to_ir.py) only have to agree where they are used.

`RuleConverter` turns rules into `ir.Rule`s in fuzzylite's activation order
(blocks in order, rules in order). A condition on an *output*
(`if Power is LOW then ...`, an engine whose outputs feed other rules) means,
in fuzzylite, the degree to which the rules activated before it concluded that
term; it becomes a named condition (`let Power_is_LOW = Ambient is BRIGHT`)
when that is exactly expressible: the contributing rules have weight 1, read
no output themselves, and several contributors are combined by the output's
aggregation, which must then be the system's `or` (or inline, in a block with
the concluding block's own norms). Otherwise it is `.fz`'s own condition on
the output, `Power is LOW`: that degree itself (docs/semantics.md,
*Conditions on outputs*).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Set, Tuple

from .. import ir
from ..check_rules import LABEL
from ..numbers import format_number
from . import model as m
from .model import Pos
from .to_ir import Problems, check_name, num


@dataclass
class Uses:
    blocks_using: Dict[str, Set[int]] = field(default_factory=lambda: {
        "conjunction": set(), "disjunction": set(), "implication": set()})
    first_use: Dict[Tuple[int, str], Pos] = field(default_factory=dict)
    concluded: Set[str] = field(default_factory=set)
    repeated: Dict[str, Tuple[str, Pos]] = field(default_factory=dict)

    @classmethod
    def of(cls, eng: m.Engine, kinds: Dict[str, Optional[str]]) -> "Uses":
        """`kinds`: each output's kind ("mamdani", "tsk" or None)."""
        u = cls()
        count: Dict[Tuple[str, str], int] = {}
        for b in eng.blocks:
            for r in b.rules:
                u._walk(b, r.antecedent)
                if any(kinds.get(c.var) == "mamdani" for c in r.consequents):
                    u.blocks_using["implication"].add(id(b))
                for c in r.consequents:
                    u.concluded.add(c.var)
                    key = (c.var, c.term)
                    count[key] = count.get(key, 0) + 1
                    if count[key] == 2 and c.var not in u.repeated:
                        u.repeated[c.var] = (c.term, c.term_pos if c.term_pos.line else c.pos)
        return u

    def _walk(self, b: m.RuleBlock, n: m.Node) -> None:
        if isinstance(n, m.Op):
            what = "conjunction" if n.op == "and" else "disjunction"
            self.blocks_using[what].add(id(b))
            self.first_use.setdefault((id(b), what), n.pos)
            self._walk(b, n.left)
            self._walk(b, n.right)
        elif isinstance(n, m.Group):
            self._walk(b, n.inner)
        elif isinstance(n, m.Not):
            self._walk(b, n.operand)


def _hedged(cond: ir.Expr, hedges: Tuple[str, ...]) -> Optional[ir.Expr]:
    """The degree `hedges` of a rule's condition, as a condition: the condition
    itself, or with the hedges in front of its one proposition's (None: it is
    not one proposition, so a named condition cannot hedge it)."""
    if not hedges:
        return cond
    e = ir.strip_parens(cond)
    if isinstance(e, ir.Is):
        return ir.Is(e.var, e.term, tuple(hedges) + tuple(e.hedges))
    return None


class RuleConverter:
    """Rules of an engine as `.fz` (see the module doc)."""

    def __init__(self, p: Problems, eng: m.Engine, taken: Set[str],
                 kinds: Optional[Dict[str, Optional[str]]] = None,
                 norms: Optional[Dict[int, List[ir.Setting]]] = None):
        self.p = p
        self.norms = norms or {}  # id(block) -> its own and/or/implication settings
        self.block: Optional[m.RuleBlock] = None  # the block being converted
        self.kinds = kinds or {}
        self.eng = eng
        self.inputs = {v.name: v for v in eng.inputs}
        self.outputs = {v.name: v for v in eng.outputs}
        self.taken = set(taken)
        self.lets: List[ir.Let] = []
        self.let_for: Dict[Tuple[str, str, int], str] = {}
        self.contrib: Dict[Tuple[str, str], List[Tuple[ir.Expr, Optional[float], Pos]]] = {}
        self.own_norms: Dict[Tuple[str, str], str] = {}  # (output, term) -> a block's own and/or
        # (output, term) -> the own and/or/activation of each block that concludes it
        self.norm_sets: Dict[Tuple[str, str], Set[tuple]] = {}
        self.needs_or: List[Tuple[str, Pos]] = []  # (aggregation word, where) of chained lets
        self.system_or = "max"  # the system's `or` (imports.py sets it), and whether no
        self.or_free = False    # rule uses one (then a chained let may choose it)
        self.position = 0
        self.plan: Dict[int, str] = {}
        self.strength_hedges = False  # a Mamdani conclusion is hedged (`hedges: strength`)

    # ------------------------------------------------------------ conditions
    def condition(self, n: m.Node) -> Optional[ir.Expr]:
        if isinstance(n, m.Group):  # parentheses around one proposition mean nothing
            inner = self.condition(n.inner)
            if inner is None or isinstance(inner, (ir.Is, ir.Var, ir.Not, ir.Paren)):
                return inner
            return ir.Paren(inner)
        if isinstance(n, m.Not):
            inner = self.condition(n.operand)
            return None if inner is None else ir.Not(inner)
        if isinstance(n, m.Op):
            left, right = self.condition(n.left), self.condition(n.right)
            if left is None or right is None:
                return None
            cls = ir.And if n.op == "and" else ir.Or
            ops = left.operands if isinstance(left, cls) else (left,)
            return cls(ops + (right,))
        return self._prop(n)

    def _prop(self, n: m.Prop) -> Optional[ir.Expr]:
        if n.var in self.outputs:
            return self._chained(n)
        v = self.inputs.get(n.var)
        if v is None:
            self.p.error(f"unknown variable '{n.var}'", n.pos)
            return None
        if n.term is None:
            # `x is any` (no term) is 1 in fuzzylite; `x is any T` is 1 too, but for
            # a NaN x, where .fz gives NaN as it does for every condition on a NaN input
            return self._no_term(n, v.terms, "x", lambda term: f"a NaN '{n.var}'")
        if n.term not in {t.name for t in v.terms}:
            self.p.error(f"input '{n.var}' has no term '{n.term}'", n.term_pos)
            return None
        return ir.Is(n.var, n.term, tuple(n.hedges))

    def _no_term(self, n: m.Prop, terms, letter: str, nan_case) -> Optional[ir.Expr]:
        """`v is any` with no term: written `v is any T`, T the variable's first term
        (a warning names what differs: nan_case(T)); other hedges with no term, or a
        variable with no terms, cannot be said in .fz."""
        if not terms or tuple(n.hedges[-1:]) != ("any",):
            self.p.missing(f"'{n.var} is {' '.join(n.hedges)}' with no term (written "
                           f"'{letter} is any T' in .fz, T one of {letter}'s terms)", n.pos)
            return None
        term = terms[0].name
        self.p.warn(f"'{n.var} is any' is written '{n.var} is any {term}': the same (1) but "
                    f"for {nan_case(term)}, which .fz propagates", n.pos)
        return ir.Is(n.var, term, tuple(n.hedges))

    def _chained(self, n: m.Prop) -> Optional[ir.Expr]:
        o = self.outputs[n.var]
        if not o.enabled and (n.term is None and o.terms or
                              n.term in {t.name for t in o.terms}):
            # fuzzylite: a proposition on a disabled variable is 0, whatever its
            # hedges (`not` too); in .fz too (`x is any` names a term, as for inputs)
            return ir.Is(n.var, n.term or o.terms[0].name, tuple(n.hedges))
        if n.term is None:
            # `y is any` is 1 in fuzzylite; `y is any T` is 1 too, but for a NaN degree
            return self._no_term(n, o.terms, "y",
                                 lambda term: f"a NaN degree of '{n.var} is {term}'")
        if n.term not in {t.name for t in o.terms}:
            self.p.error(f"output '{n.var}' has no term '{n.term}'", n.term_pos)
            return None
        # `y is T` in .fz is fuzzylite's degree itself (docs/semantics.md, *Rules*);
        # where the rules that concluded it say it exactly, as before, their
        # conditions (a named condition, or inline), else the output's degree
        direct = ir.Is(n.var, n.term, tuple(n.hedges))
        hedges = tuple(n.hedges)
        got = self.contrib.get((n.var, n.term), [])
        if (hedges and hedges != ("not",)) or not got or any(
                e is None or (w is not None and w != 1.0) or self._reads_output(e)
                for e, w, _ in got):
            return direct
        if (n.var, n.term) in self.own_norms:
            here = self._own_key()
            if self.norm_sets[(n.var, n.term)] == {here} and \
                    all(k != "activation" for k, _, _ in here):
                # its rules' conditions, inline: read with this block's norms, their own
                e = self._inline(o, [e for e, _, _ in got], dict((k, v) for k, v, _ in here), n)
                if e is not None:
                    return ir.Not(e) if hedges else e
            return direct
        if len(got) > 1:
            word = m.SNORMS[o.aggregation or "UnboundedSum"]
            if not self._or_is(word):
                return direct
            self.needs_or.append((word, n.pos))
        name = self._let(n.var, n.term, [e for e, _, _ in got])
        ref: ir.Expr = ir.Var(name)
        return ir.Not(ref) if hedges else ref

    def _reads_output(self, e: ir.Expr) -> bool:
        """Whether condition e reads an (enabled) output's degree itself: then it
        cannot be read again elsewhere (the degree is the one at its rule)."""
        e = ir.strip_parens(e)
        if isinstance(e, ir.Is):
            return e.var in self.outputs and self.outputs[e.var].enabled
        if isinstance(e, ir.Not):
            return self._reads_output(e.operand)
        if isinstance(e, (ir.And, ir.Or)):
            return any(self._reads_output(x) for x in e.operands)
        return False

    def _or_is(self, word: str) -> bool:
        """Whether the system's `or` is (or may be made) `word`: it is free when no
        rule uses `or` (the first named condition that joins several rules sets it)."""
        if self.or_free:
            return not self.needs_or or self.needs_or[0][0] == word
        return word == self.system_or

    def _inline(self, o: m.Variable, parts: List[ir.Expr], own: Dict[str, str],
                n: m.Prop) -> Optional[ir.Expr]:
        """The contributing conditions written inline (in parentheses), several
        joined by `or`, which must then be the output's aggregation: the block's
        own `or`, else the system's (checked with the named conditions')."""
        wrapped = [e if isinstance(e, (ir.Is, ir.Var, ir.Paren, ir.Not)) else ir.Paren(e)
                   for e in parts]
        if len(parts) == 1:
            return wrapped[0]
        word = m.SNORMS[o.aggregation or "UnboundedSum"]
        if "or" not in own:
            if not self._or_is(word):
                return None
            self.needs_or.append((word, n.pos))
        elif own["or"] != word:
            return None
        return ir.Paren(ir.Or(tuple(wrapped)))

    def _own_key(self) -> tuple:
        """The current block's own and/or/activation, comparable."""
        return tuple((st.key, str(st.value), st.args) for st in self.norms.get(id(self.block), ())
                     if st.key in ("and", "or", "activation"))

    def _let(self, out: str, term: str, parts: List[ir.Expr]) -> str:
        key = (out, term, len(parts))
        if key in self.let_for:
            return self.let_for[key]
        base = f"{out}_is_{term}"
        name, k = base, 2
        while name in self.taken:
            name, k = f"{base}_{k}", k + 1
        self.taken.add(name)
        wrapped = [e if isinstance(e, (ir.Is, ir.Var, ir.Paren, ir.Not)) else ir.Paren(e)
                   for e in parts]
        expr = ir.strip_parens(parts[0]) if len(parts) == 1 else ir.Or(tuple(wrapped))
        doc = f"'{out} is {term}' as the rules above conclude it (fuzzylite)"
        self.lets.append(ir.Let(name, expr, doc=doc))
        self.let_for[key] = name
        return name

    # ------------------------------------------------------------ rules
    def rule(self, r: m.Rule) -> Optional[List[ir.Rule]]:
        cond = self.condition(r.antecedent)
        cons = []
        ok = cond is not None
        # fuzzylite hedges the rule's degree in place, one conclusion after the
        # other: a conclusion's degree carries the hedges of those before it too
        carried: Tuple[str, ...] = ()
        for c in r.consequents:
            o = self.outputs.get(c.var)
            if o is None:
                what = "an input" if c.var in self.inputs else "not a variable"
                self.p.error(f"'{c.var}' is {what}: a rule concludes an output", c.pos)
                ok = False
                continue
            if c.term not in {t.name for t in o.terms}:
                self.p.error(f"output '{c.var}' has no term '{c.term}'", c.term_pos)
                ok = False
                continue
            weighed = self.kinds.get(c.var) in ("tsk", "tsukamoto")
            if self.eng.fmt == "fis" and not weighed:
                # MATLAB complements a negated Mamdani conclusion's output set: the
                # hedges are the conclusion's own, on the term's membership
                cons.append(ir.IsTerm(c.var, c.term, tuple(c.hedges)))
                continue
            if o.enabled:  # fuzzylite hedges no degree for a disabled output
                carried = tuple(c.hedges) + carried
            if carried and not weighed:
                self.strength_hedges = True  # the system says `hedges: strength`
            cons.append(ir.IsTerm(c.var, c.term, carried))
        if r.weight is not None and r.weight != r.weight:
            self.p.error("the rule weight is nan", r.weight_pos)
            ok = False
        elif r.weight is not None and not 0.0 <= r.weight <= 1.0:
            self.p.error(f"a rule weight must be in [0, 1], not {format_number(r.weight)}",
                         r.weight_pos)
            ok = False
        if not ok:
            return None
        own = [st.key for st in self.norms.get(id(self.block), ())
               if st.key in ("and", "or", "activation")]
        for c, got in zip(r.consequents, cons):
            if not (self.block is None or self.block.enabled) or \
                    not self.outputs[c.var].enabled:
                continue  # concludes nothing: a disabled block or output
            self.contrib.setdefault((c.var, c.term), []).append(
                (_hedged(cond, got.hedges), r.weight, r.pos))
            if own:
                self.own_norms.setdefault((c.var, c.term), f"'{self.block.name}'")
            self.norm_sets.setdefault((c.var, c.term), set()).add(self._own_key())
        weight = None if r.weight is None or r.weight == 1.0 else num(r.weight)
        groups: List[List[ir.IsTerm]] = []  # a .fz rule concludes an output once
        for c in cons:
            g = next((g for g in groups if all(x.output != c.output for x in g)), None)
            if g is None:
                groups.append([c])
            else:
                g.append(c)
        if len(groups) > 1:
            act = self.block.activation if self.block is not None else None
            twice = next(c for c in r.consequents[1:]
                         if [x.var for x in r.consequents].count(c.var) > 1)
            if act not in (None, "General", "Threshold"):
                # First, Last, Highest, Lowest and Proportional count rules: a split
                # rule would count twice
                self.p.missing(f"a rule that concludes '{twice.var}' twice, in a block "
                               f"whose activation is {act}", twice.pos)
                return []
            self.p.warn(f"the rule concludes '{twice.var}' twice: it becomes "
                        f"{len(groups)} rules with its condition and weight (the same "
                        f"under {act or 'General'} activation)", twice.pos)
        label = self._label(r)
        return [ir.Rule(label if k == 0 else None, cond, tuple(g), weight)
                for k, g in enumerate(groups or [[]])]

    def _label(self, r: m.Rule) -> Optional[str]:
        self.position += 1
        return self.plan.get(self.position)

    def plan_labels(self) -> None:
        """FCL rule labels, kept where they are .fz labels, unique among the
        labels of the system (a rule without one is labelled by its position)."""
        rules = [r for b in self.eng.blocks for r in b.rules]
        final = [r.label or str(k) for k, r in enumerate(rules, start=1)]
        if any(r.label for r in rules):
            if len(set(final)) == len(final) and all(LABEL.fullmatch(x) for x in final):
                self.plan = {k: x for k, x in enumerate(final, start=1) if x != str(k)}
            else:
                first = next(r for r in rules if r.label)
                self.p.warn("the rule labels are left out: .fz labels are names or numbers, "
                            "unique in a system", first.pos)

    def blocks(self) -> List[ir.Item]:
        """Rules as body items: one unnamed block's rules stand alone; else blocks."""
        eng = self.eng
        items: List[ir.Item] = []
        alone = len(eng.blocks) == 1 and not eng.blocks[0].name and eng.blocks[0].enabled \
            and not self.norms.get(id(eng.blocks[0]))  # an activation needs its block
        names: Set[str] = set()
        self.plan_labels()
        for i, b in enumerate(eng.blocks):
            self.block = b
            rules = [x for r in b.rules for x in (self.rule(r) or ())]
            if alone:
                items.extend(rules)
                continue
            name = b.name or f"block{i + 1}"
            if not check_name(self.p, name, b.pos, "rule block"):
                continue
            if name in names:
                self.p.error(f"two rule blocks are named '{name}'", b.pos)
                continue
            names.add(name)
            if not b.rules:
                self.p.warn(f"rule block '{name}' has no rules: it is left out", b.pos)
                continue
            off = () if b.enabled else (ir.Setting("enabled", "no"),)  # its rules never fire
            items.append(ir.Block(name, (), tuple(rules),
                                  settings=tuple(self.norms.get(id(b), ())) + off))
        return items
