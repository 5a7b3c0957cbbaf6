"""Semantic diff of two `.fz` files: what changed in meaning, not in text.

Two files are compared through their IR, whose equality already ignores
layout, comments and number spelling (`60`, `60.0`, `6e1` are one number).
On top of that the diff ignores what carries no meaning: redundant
parentheses that only restate the left fold of an `and`/`or` chain, the order
of the terms of a linear consequent, the order of the values and checks of an
`expect` line, the order of settings and of labelled rules, a weight of 1
written or not (`with 1`). A block's aliases are local names: an old alias
pairs with the new one that stands for the same input, and the rules, mirrors
and tune patterns that name it compare through that pairing, so renaming
aliases is no change at all; binding one to another input is.

Tune lines pair by content first, wherever they stand. Later lines override
earlier ones, so a line that moved is a change where it crossed a line that
selects a parameter it selects too and fixes or bounds it otherwise.

Renames are told apart from edits: an entity missing on one side and one on
the other side with the same content under another name is a rename. Rules
and expressions of the old file are compared after the rename maps are
applied, so renaming a term does not make every rule that uses it "changed".

Terms (fuzzy sets) whose names and contents both changed, as in a learned
file that fzc tune wrote back (sets merged, renamed by linguistic labels,
retuned), pair through the rules that name them: rules pair by label first,
and where an old rule and its new one differ only in term names and numbers,
each old term is followed to the new term its rule now names. A term whose
references mostly go to one new term is renamed to it (its parameters
reported as changed) or, if that term already has its old one, merged into
it; without a majority it is removed (and the new terms added).

Output is a list of `Change`s in a deterministic order: per system, the
changes in the source order of the new file, then the removed items in the
source order of the old file; systems in the new file's order, removed
systems last. fzc/diff_output.py turns them into text, and holds the git
external diff driver (`fzc diff --git`).
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

from . import ir
from .params import pattern_regex, rule_labels, slots
from .format import format_check
from .format import format_consequent as _consequent
from .format import format_expr as _expr
from .format import format_name as _name
from .format import format_string as _quote
from .numbers import format_number


@dataclass(frozen=True)
class Change:
    """One difference in meaning.

    kind: system | setting | variable | term | rule | parameter | block | expect | tune
    action: added | removed | changed | renamed | merged | moved
    what: the entity, named as in the new file (the old file for `removed`
    and `merged`); old/new: its text before and after (None for the side that
    lacks it). For a rename, old and new are the old and new names; for a
    term merged into another (gone, the references to it now name the other),
    the gone term's name and the one it was merged into; for a tune line
    moved (`what` its new place, `#1`), its old place (`#5`) and its text.
    """

    system: str
    kind: str
    what: str
    old: Optional[str]
    new: Optional[str]
    action: str


# ================================================================ printing
# Expressions, names, texts and consequents print through fzc.format; the
# pieces below (terms, declarations on one line, blocks, expect and tune
# lines) are the diff's own one-line summaries.


def _num(n: ir.Num) -> str:
    return format_number(n.value)


ORDERED_ACTIVATIONS = ("first", "last", "highest", "lowest")


def _ordered(block: ir.Block) -> bool:
    """Whether a block's activation picks rules by their order."""
    return any(st.key == "activation" and st.value in ORDERED_ACTIVATIONS
               for st in getattr(block, "settings", ()))


def _stateful(system: ir.System) -> bool:
    """Whether one evaluation can depend on the one before: a held output (`hold: yes`),
    or a `formula` term, which may read the outputs of the evaluation before."""
    for d in (*system.input_decls, *system.outputs):
        if any(t.kind == "formula" for t in d.terms):
            return True
    return any(st.key == "hold" and st.value == "yes" for o in system.outputs
               for st in o.settings)


def _reads_degrees(system: ir.System) -> bool:
    """Whether a rule's condition reads an (enabled) numeric output's degree."""
    outs = {o.name for o in system.outputs if not o.classes and not any(
        st.key == "enabled" and st.value == "no" for st in o.settings)}

    def walk(e) -> bool:
        e = ir.strip_parens(e)
        if isinstance(e, ir.Is):
            return e.var in outs
        if isinstance(e, ir.Not):
            return walk(e.operand)
        if isinstance(e, (ir.And, ir.Or)):
            return any(walk(x) for x in e.operands)
        return False
    rules = [r for i in system.body for r in ((i,) if isinstance(i, ir.Rule) else
                                                i.rules if isinstance(i, ir.Block) else ())]
    return any(walk(r.condition) for r in rules)


def _rule_text(r: ir.Rule, block: Optional[str] = None) -> str:
    s = f"if {_expr(r.condition)} then {', '.join(_consequent(c) for c in r.consequents)}"
    if r.weight is not None:
        s += f" with {_num(r.weight)}"
    return f"(block {block}) {s}" if block else s


def _term_text(t: ir.Term) -> str:
    if t.formula is not None:
        from .format import format_expr
        return f"formula({format_expr(t.formula)})"
    h = "" if t.height is None else f"{_num(t.height)}*"
    return f"{h}{t.kind}({', '.join(_num(a) for a in t.args)})"


def _range_text(r: Optional[ir.Range]) -> Optional[str]:
    return None if r is None else f"[{_num(r.lo)}, {_num(r.hi)}]"


def _value_text(s: ir.Setting) -> str:
    def one(v):
        return _num(v) if isinstance(v, ir.Num) else v

    head = one(s.value) if isinstance(s.value, ir.Num) or not s.quoted else _quote(s.value)
    return " ".join([head] + [one(a) for a in s.args])


def _bindings(bs: Sequence[ir.Binding]) -> str:
    return "(" + ", ".join(f"{_name(b.alias)} = {_name(b.target)}" for b in bs) + ")" if bs else ""


def _decl_head(d) -> str:
    """The first line of a variable declaration, without its indented body."""
    if isinstance(d, ir.Input):
        parts = ["input " + ", ".join(_name(n) for n in d.names)]
    else:
        parts = [f"{_CATEGORY[type(d)]} {_name(d.name)}"]
    if isinstance(d, ir.Output) and d.classes:
        parts[0] += ": " + " | ".join(_name(c) for c in d.classes)
    if getattr(d, "domain", None):
        parts[0] += f": {_name(d.domain)}"
    if d.range is not None:
        parts.append("in " + _range_text(d.range))
    if d.unit:
        parts.append(d.unit)
    if isinstance(d, ir.Let):
        parts.append("= " + _expr(d.expr))
    if d.doc is not None:
        parts.append(_quote(d.doc))
    return " ".join(parts)


def _decl_text(d) -> str:
    """A declaration on one line: its head, then its terms and settings."""
    body = [f"{_name(t.name)} = {_term_text(t)}" for t in d.terms]
    body += [f"{s.key}: {_value_text(s)}" for s in d.settings]
    return _decl_head(d) + ("; " + ", ".join(body) if body else "")


def _block_text(b) -> str:
    if isinstance(b, ir.Mirror):
        s = f"block {_name(b.name)} = mirror {_name(b.source)}{_bindings(b.mapping)}"
        return s + (", negate " + ", ".join(_name(n) for n in b.negate) if b.negate else "")
    n = len(b.rules)
    return f"block {_name(b.name)}{_bindings(b.params)} ({n} rule{'s' * (n != 1)})"


def _expect_text(e: ir.Expect) -> str:
    given = ", ".join(f"{_name(n)} = {_num(v)}" for n, v in e.inputs)
    return f"{given} -> {', '.join(format_check(c) for c in e.checks)}"


def _tune_text(t: ir.TuneLine) -> str:
    s = ("fix " if t.fixed else "") + ", ".join(t.patterns)
    if t.bounds == "range":
        s += " in range"
    elif t.bounds is not None:
        lo, hi = t.bounds
        pct = lambda b: _num(b.value) + ("%" if b.percent else "")
        s += f" in [{pct(lo)}, {pct(hi)}]" + (" of range" if lo.percent or hi.percent else "")
    return s


def _system_kind(s: ir.System) -> str:
    return f"{s.kind} {s.order}" if s.order is not None else s.kind


def _system_text(s: ir.System) -> str:
    def count(n, word):
        return f"{n} {word}{'s' * (n != 1)}"
    return (f"{_system_kind(s)}; {count(len(s.input_names), 'input')}, "
            f"{count(len(s.outputs), 'output')}, {count(len(rule_labels(s)), 'rule')}")


# ================================================================ normalising

_CATEGORY = {ir.Domain: "domain", ir.Input: "input", ir.Let: "let", ir.Output: "output"}


def _map_nums(x, f):
    """A copy of an IR value (node, tuple, str) with every Num replaced by f(num)."""
    if isinstance(x, ir.Num):
        return f(x)
    if isinstance(x, tuple):
        return tuple(_map_nums(i, f) for i in x)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        kw = {fl.name: _map_nums(getattr(x, fl.name), f)
              for fl in dataclasses.fields(x) if fl.compare}
        return dataclasses.replace(x, **kw)
    return x


def _skeleton(x):
    """x with every number blanked: equal skeletons differ in numbers only."""
    zero = ir.Num(0.0)
    return _map_nums(x, lambda n: zero)


def _nums(x) -> List[ir.Num]:
    """The Nums of x in a fixed traversal order (pairs up equal skeletons)."""
    out: List[ir.Num] = []
    _map_nums(x, lambda n: out.append(n) or n)
    return out


class _Side:
    """What one system declares, indexed for lookups: names, owners, rules, slots."""

    def __init__(self, system: ir.System):
        self.system = system
        self.decl: Dict[str, object] = {}  # variable name -> its declaration
        self.pos: Dict[str, Tuple[int, ...]] = {}  # name -> (body index, 0, name index)
        for i, item in enumerate(system.body):
            if isinstance(item, ir.Input):
                for j, n in enumerate(item.names):
                    self.decl.setdefault(n, item)
                    self.pos.setdefault(n, (i, 0, j))
            elif isinstance(item, (ir.Domain, ir.Let, ir.Output)):
                self.decl.setdefault(item.name, item)
                self.pos.setdefault(item.name, (i, 0, 0))
        self.domains = {d.name: d for d in reversed(system.domains)}
        self.index = {id(x): i for i, x in enumerate(system.body)}  # item -> body index
        self._names_of: Dict[int, frozenset] = {}  # id(declaration) -> its term names
        self.slot_name = {id(s.num): s.name for s in slots(system)}
        labels = {id(r): lab for r, lab in rule_labels(system)}
        # (rule, label, block or None, position)
        self.rules: List[Tuple[ir.Rule, str, Optional[ir.Block], Tuple[int, int]]] = []
        for i, item in enumerate(system.body):
            if isinstance(item, ir.Rule):
                self.rules.append((item, labels[id(item)], None, (i, 0)))
            elif isinstance(item, ir.Block):
                for j, r in enumerate(item.rules):
                    self.rules.append((r, labels[id(r)], item, (i, j)))
        self.blocks: Dict[str, Tuple[object, int]] = {}
        for i, item in enumerate(system.body):
            if isinstance(item, (ir.Block, ir.Mirror)):
                self.blocks.setdefault(item.name, (item, i))

    def primary(self, name: str) -> str:
        """The owner name of a variable's terms: the first name of its declaration."""
        d = self.decl.get(name)
        return d.names[0] if isinstance(d, ir.Input) else name

    def owners(self) -> List[Tuple[str, object, int]]:
        """Every declaration that owns terms, as (owner name, declaration, body index)."""
        return [(item.names[0] if isinstance(item, ir.Input) else item.name, item, i)
                for i, item in enumerate(self.system.body) if type(item) in _CATEGORY]

    def term_owner(self, var: str, term: str) -> str:
        """Which declaration's term `var is term` reads: its own, else its domain's."""
        d = self.decl.get(var)
        if d is None:
            return var
        if term in self._term_names(d):
            return self.primary(var)
        dom = self.domains.get(getattr(d, "domain", None) or "")
        if dom is not None and term in self._term_names(dom):
            return dom.name
        return self.primary(var)

    def _term_names(self, decl) -> frozenset:
        got = self._names_of.get(id(decl))
        if got is None:
            got = self._names_of[id(decl)] = frozenset(t.name for t in decl.terms)
        return got


_ALIAS = "\x00alias"  # cannot occur in a name (a NUL stops the parser)


class _Names:
    """Rename maps from the old system's names to the new one's.

    An empty instance is the identity, used to normalise the new side.
    """

    def __init__(self):
        self.var: Dict[str, str] = {}  # old variable/domain name -> new
        self.term: Dict[Tuple[str, str], str] = {}  # (old owner, old term) -> new term
        self.owner: Dict[str, str] = {}  # old term owner -> new term owner
        self.block: Dict[str, str] = {}
        self.label: Dict[str, str] = {}  # old rule label -> new
        # old block -> old alias -> (what it compares as, the new alias's name)
        self.alias: Dict[str, Dict[str, Tuple[str, str]]] = {}
        self.alias_of_rule: Dict[str, Dict[str, str]] = {}  # old label -> old alias -> new

    def v(self, name: str) -> str:
        return self.var.get(name, name)


class _Canon:
    """Normal forms of one side's expressions and rules, in the new side's names."""

    def __init__(self, side: _Side, names: _Names):
        self.side = side
        self.names = names

    def _var(self, name: str, aliases: Dict[str, Tuple[int, str]]) -> str:
        if name in aliases:
            return f"{_ALIAS}{aliases[name][0]}"
        return self.names.v(name)

    def _term(self, var: str, term: str, aliases) -> str:
        target = aliases[var][1] if var in aliases else var
        owner = self.side.term_owner(target, term)
        return self.names.term.get((owner, term), term)

    def expr(self, e, aliases=None):
        """Parentheses dropped, left-nested `and`/`or` chains flattened, names mapped."""
        aliases = aliases or {}
        e = ir.strip_parens(e)
        if isinstance(e, ir.Var):
            return ir.Var(self._var(e.name, aliases))
        if isinstance(e, ir.Lit):
            return ir.Lit(e.value)
        if isinstance(e, ir.BinOp):
            return ir.BinOp(e.op, self.expr(e.left, aliases), self.expr(e.right, aliases))
        if isinstance(e, ir.Neg):
            return ir.Neg(self.expr(e.operand, aliases))
        if isinstance(e, ir.Call):
            return ir.Call(e.func, tuple(self.expr(a, aliases) for a in e.args))
        if isinstance(e, ir.Is):
            return ir.Is(self._var(e.var, aliases), self._term(e.var, e.term, aliases), e.hedges)
        if isinstance(e, ir.Not):
            return ir.Not(self.expr(e.operand, aliases))
        if isinstance(e, (ir.And, ir.Or)):
            ops = [self.expr(x, aliases) for x in e.operands]
            if type(ops[0]) is type(e):  # (a and b) and c == a and b and c (left fold)
                ops[:1] = ops[0].operands
            return type(e)(tuple(ops))
        return e

    def consequent(self, c, aliases):
        out = self.names.v(c.output)
        if isinstance(c, ir.Assign):
            terms = [ir.LinTerm(t.coef, None if t.var is None else self._var(t.var, aliases))
                     for t in c.terms]
            terms.sort(key=lambda t: (t.var is not None, t.var or ""))
            return ir.Assign(out, tuple(terms))
        return ir.IsTerm(out, self.names.term.get((c.output, c.term), c.term), c.hedges)

    def alias_ids(self, block: ir.Block) -> Dict[str, str]:
        """A block's aliases -> what they compare as: a position in the new header.

        An alias's name carries no meaning, so the old side's aliases take the
        place of the new ones they pair with (see _SystemDiff._pair_aliases);
        one that pairs with none gets a place no new alias has. Before blocks
        pair, and for a block that pairs with none, aliases compare by position.
        """
        paired = self.names.alias.get(block.name)
        if paired is None:
            return {b.alias: str(i) for i, b in enumerate(block.params)}
        return {b.alias: paired[b.alias][0] if b.alias in paired else f"old{i}"
                for i, b in enumerate(block.params)}

    def aliases(self, block: Optional[ir.Block]) -> Dict[str, Tuple[str, str]]:
        """A block's aliases -> (what they compare as, bound input)."""
        if block is None:
            return {}
        ids = self.alias_ids(block)
        return {b.alias: (ids[b.alias], b.target) for b in block.params}

    def rule(self, r: ir.Rule, block: Optional[ir.Block]):
        """A rule's meaning without its label or block: (condition, consequents, weight).

        No weight is a weight of 1 (`with 1` means what no `with` means).
        """
        al = self.aliases(block)
        return (self.expr(r.condition, al),
                tuple(self.consequent(c, al) for c in r.consequents),
                _ONE if r.weight is None else r.weight)

    def block_of(self, block: Optional[ir.Block]) -> Optional[str]:
        return None if block is None else self.names.block.get(block.name, block.name)


class _BlindCanon(_Canon):
    """Normal forms with every term name blanked, the references kept aside.

    Two rules whose blind forms are equal differ at most in the terms they
    name, and their references (`refs`: (owner, term) in traversal order, the
    owner as that side names it) line up one for one. That is the evidence
    for pairing terms through the rules that use them.
    """

    def __init__(self, side: _Side, names: _Names):
        super().__init__(side, names)
        self.refs: List[Tuple[str, str]] = []

    def _term(self, var: str, term: str, aliases) -> str:
        target = aliases[var][1] if var in aliases else var
        self.refs.append((self.side.term_owner(target, term), term))
        return ""

    def consequent(self, c, aliases):
        if isinstance(c, ir.IsTerm):
            self.refs.append((c.output, c.term))
            return ir.IsTerm(self.names.v(c.output), "", c.hedges)
        return super().consequent(c, aliases)

    def rule_refs(self, r: ir.Rule, block: Optional[ir.Block]):
        """(blind key, references) of a rule; the key holds its block's bound inputs."""
        self.refs = []
        bound = None if block is None else tuple(self.names.v(p.target) for p in block.params)
        return (bound, self.rule(r, block)), tuple(self.refs)

    def expr_refs(self, e):
        self.refs = []
        return self.expr(e), tuple(self.refs)


def _pair_rules(la: Sequence[str], lb: Sequence[str], ka: Sequence, kb: Sequence,
                label_first: bool = False) -> Dict[int, int]:
    """Pair rules by label and meaning, most certain first: new index -> old index.

    la/lb: labels; ka/kb: normal forms. 1. same label, same meaning; 2. same
    meaning (relabelled); 3. same label, numbers differ; 4. numbers differ
    (relabelled); 5. same label, structure differs. label_first: 3 before 2,
    for forms without term names, where equal numbers say little (flc2's
    rules all read alike but for their sets and consequents).
    """
    sa, sb = [_skeleton(k) for k in ka], [_skeleton(k) for k in kb]
    keys = [  # most certain first
        lambda k, lab, skel: (lab, k),
        lambda k, lab, skel: k,
        lambda k, lab, skel: (lab, skel),
        lambda k, lab, skel: skel,
        lambda k, lab, skel: lab,
    ]
    if label_first:
        keys[1], keys[2] = keys[2], keys[1]
    pair: Dict[int, int] = {}
    for key in keys:
        used = set(pair.values())
        free_a = [i for i in range(len(ka)) if i not in used]
        free_b = [j for j in range(len(kb)) if j not in pair]
        for x, y in _pair_by(free_a, free_b, lambda i, side: key(
                *((ka[i], la[i], sa[i]) if side == "old" else (kb[i], lb[i], sb[i])))):
            pair[free_b[y]] = free_a[x]
    return pair


def _weight_written(old: ir.Rule, new: ir.Rule) -> bool:
    """Whether a weight other than 1 was written or taken away: a change of the rule.

    Not a parameter change: a written weight is a parameter, no weight is not.
    """
    if (old.weight is None) == (new.weight is None):
        return False
    return (new.weight if old.weight is None else old.weight) != _ONE


def _by_key(items: Iterable, key) -> Dict[tuple, object]:
    """Items by (key, n), n counting repeats: duplicates (an error) pair in order."""
    out: Dict[tuple, object] = {}
    seen: Dict[object, int] = {}
    for x in items:
        k = key(x)
        out[(k, seen.get(k, 0))] = x
        seen[k] = seen.get(k, 0) + 1
    return out


def _term_name(t: ir.Term) -> str:
    return t.name


_ONE = ir.Num(1.0)


def _content(t: ir.Term, canon: Optional["_Canon"] = None, reads_x: bool = True) -> tuple:
    """A term without its name: equal contents mean a pure rename.

    Its kind and arguments, its height (none is 1: `1*gauss(..)` is
    `gauss(..)`) and its formula, in normal form (parentheses dropped,
    variables renamed) when a canon is given. reads_x: the formula's `x` is
    the value whose membership it gives (every owner but a TSK output), not
    a variable to rename.
    """
    formula = t.formula
    if formula is not None and canon is not None:
        formula = canon.expr(formula, {"x": (-1, "x")} if reads_x else None)
    return t.kind, t.args, _ONE if t.height is None else t.height, formula


def _reads_x(side: "_Side", decl) -> bool:
    """Whether formula terms of decl read `x` (all but a TSK output's)."""
    return not (isinstance(decl, ir.Output) and side.system.kind == "tsk")


def _pair_by(old: Sequence, new: Sequence, key) -> List[Tuple[int, int]]:
    """Pair items of old and new whose keys are equal, first come first served.

    key(item, "old" | "new") must be hashable.
    """
    free: Dict[object, List[int]] = {}
    for i, o in enumerate(old):
        free.setdefault(key(o, "old"), []).append(i)
    pairs = []
    for j, n in enumerate(new):
        waiting = free.get(key(n, "new"))
        if waiting:
            pairs.append((waiting.pop(0), j))
    return pairs


# ================================================================ system diff


class _SystemDiff:
    """The changes between two versions of one system (matched by name or content)."""

    def __init__(self, a: ir.System, b: ir.System):
        self.a, self.b = _Side(a), _Side(b)
        self.names = _Names()
        self.ca = _Canon(self.a, self.names)  # old side, mapped to new names
        self.cb = _Canon(self.b, _Names())  # new side, as is
        self.out: List[Tuple[tuple, Change]] = []

    # ---------------------------------------------------------- output
    def emit(self, pos, kind, what, old, new, action, removed=False):
        """Record a change at a position of the new file (or of the old one if removed)."""
        key = (1 if removed else 0, tuple(pos), len(self.out))
        self.out.append((key, Change(self.b.system.name, kind, what, old, new, action)))

    def run(self) -> List[Change]:
        a, b = self.a.system, self.b.system
        if (a.kind, a.order) != (b.kind, b.order):
            self.emit((-1,), "system", b.name, _system_kind(a), _system_kind(b), "changed")
        self.settings(a.settings, b.settings, None, lambda s: self._body_pos(self.b, s),
                      lambda s: self._body_pos(self.a, s))
        self.variables()
        self.terms()
        self.input_order()
        self.blocks()
        self.rules()
        self.mirrors()
        self.expects()
        self.tune()
        return [c for _, c in sorted(self.out, key=lambda kc: kc[0])]

    @staticmethod
    def _body_pos(side: _Side, item) -> Tuple[int, ...]:
        return (side.index.get(id(item), len(side.system.body)),)

    # ---------------------------------------------------------- settings
    def settings(self, sa, sb, owner, pos_b, pos_a):
        """`key: value` lines, by key (system settings when owner is None)."""
        da, db = _by_key(sa, lambda s: s.key), _by_key(sb, lambda s: s.key)
        what = (lambda k: k) if owner is None else (lambda k: f"{owner}.{k}")
        for k, s in db.items():
            o = da.get(k)
            if o is None:
                self.emit(pos_b(s), "setting", what(s.key), None, _value_text(s), "added")
            elif (o.value, o.quoted, o.args) != (s.value, s.quoted, s.args):
                self.emit(pos_b(s), "setting", what(s.key), _value_text(o), _value_text(s),
                          "changed")
        for k, s in da.items():
            if k not in db:
                self.emit(pos_a(s), "setting", what(s.key), _value_text(s), None, "removed",
                          removed=True)

    # ---------------------------------------------------------- variables
    def _var_sig(self, side: _Side, canon: _Canon, name: str, loose: bool = False):
        """A variable's content without its name: equal signatures mean a rename.

        loose: without the names of its terms (a variable renamed along with
        some of its terms); their contents (kinds, arguments, heights,
        formulas) must still agree.
        """
        d = side.decl[name]
        dom = getattr(d, "domain", None)
        expr = canon.expr(d.expr) if isinstance(d, ir.Let) else None
        x = _reads_x(side, d)
        terms = tuple(((None if loose else t.name),) + _content(t, canon, x) for t in d.terms)
        return (type(d), d.range, canon.names.v(dom) if dom else None, d.unit, d.doc,
                getattr(d, "classes", ()), terms, d.settings, expr)

    def variables(self):
        """Match variables by name, then renames by content; report what differs."""
        a, b = self.a, self.b
        # categories in dependency order: a let's signature reads renamed inputs
        for cat in (ir.Domain, ir.Input, ir.Let, ir.Output):
            old = [n for n, d in a.decl.items() if isinstance(d, cat) and n not in b.decl]
            new = [n for n, d in b.decl.items() if isinstance(d, cat) and n not in a.decl]
            if cat is ir.Let:
                self._match_owners()  # let conditions read terms that may be renamed
            for loose in (False, True):  # then allowing its terms' names to differ too
                for i, j in _pair_by(old, new, lambda n, s: self._var_sig(
                        a if s == "old" else b, self.ca if s == "old" else self.cb, n, loose)):
                    self.names.var[old[i]] = new[j]
                old = [n for n in old if n not in self.names.var]
                new = [n for n in new if n not in self.names.var.values()]
        self._match_owners(references=True)  # every rename known: rules can pair terms
        inv = {v: k for k, v in self.names.var.items()}
        seen_decls = set()
        for n, d in b.decl.items():
            o = inv.get(n, n)
            pos = b.pos[n]
            if o not in a.decl:
                self.emit(pos, "variable", n, None, _decl_text(d), "added")
                continue
            if o != n:
                self.emit(pos, "variable", n, o, n, "renamed")
            if id(d) not in seen_decls:  # a declaration's fields, once for all its names
                seen_decls.add(id(d))
                self.fields(a.decl[o], d, b.primary(n), pos)
        for n, d in a.decl.items():
            if n not in b.decl and n not in self.names.var:
                self.emit(a.pos[n], "variable", n, _decl_text(d), None, "removed", removed=True)

    def fields(self, da, db, owner: str, pos):
        """The head of a declaration (kind, range, domain, unit, doc, classes, expr)."""
        ta, tb = _CATEGORY[type(da)], _CATEGORY[type(db)]
        rows = [("declaration", ta, tb, ta, tb)]
        rows.append(("range", da.range, db.range, _range_text(da.range), _range_text(db.range)))
        dom_a, dom_b = getattr(da, "domain", None), getattr(db, "domain", None)
        rows.append(("domain", self.names.v(dom_a) if dom_a else None, dom_b, dom_a, dom_b))
        rows.append(("unit", da.unit, db.unit, da.unit, db.unit))
        rows.append(("doc", da.doc, db.doc, da.doc and _quote(da.doc), db.doc and _quote(db.doc)))
        ca, cb = getattr(da, "classes", ()), getattr(db, "classes", ())
        mapped = tuple(self.names.term.get((getattr(da, "name", ""), x), x) for x in ca)
        rows.append(("classes", mapped, cb, " | ".join(ca) or None, " | ".join(cb) or None))
        if isinstance(da, ir.Let) or isinstance(db, ir.Let):
            ea = self.ca.expr(da.expr) if isinstance(da, ir.Let) else None
            eb = self.cb.expr(db.expr) if isinstance(db, ir.Let) else None
            rows.append(("expr", ea, eb, ea and _expr(da.expr), eb and _expr(db.expr)))
        for field, va, vb, text_a, text_b in rows:
            if va != vb:
                action = "added" if text_a is None else "removed" if text_b is None else "changed"
                self.emit(pos, "variable", f"{owner}.{field}", text_a, text_b, action)
        self.settings(da.settings, db.settings, owner, lambda s: pos, lambda s: pos)

    def input_order(self):
        """Input and output order are meaning: `linear` terms and the kernel's arguments
        follow the inputs', the kernel's results the outputs'."""
        a, b = self.a.system, self.b.system
        inv = {v: k for k, v in self.names.var.items()}
        self._order("input order", a.input_names, b.input_names, inv)
        # inputs declared together share their terms (one set of parameters, named by
        # the first): a shared set split into sets of their own, or joined, is meaning
        for n in b.input_names:
            o = inv.get(n, n)
            da, db = self.a.decl.get(o), self.b.decl.get(n)
            if o not in a.input_names or not (getattr(da, "terms", None)
                                              and getattr(db, "terms", None)):
                continue
            pa, pb = self.names.v(self.a.primary(o)), self.b.primary(n)
            if pa != pb:
                self.emit(self._body_pos(self.b, db), "variable", n,
                          "its own terms" if pa == n else f"the terms of {pa}",
                          "its own terms" if pb == n else f"the terms of {pb}", "changed")
        # output order too: the kernel's outputs and eval's columns follow it, and a
        # formula term reads the outputs declared before it at their final values
        self._order("output order", a.output_names, b.output_names, inv)

    def _order(self, what: str, names_a, names_b, inv) -> None:
        """The order of the names both sides have (old names in their new spelling)."""
        kept_old = [n for n in (self.names.v(x) for x in names_a) if n in names_b]
        kept_new = [n for n in names_b if inv.get(n, n) in names_a]
        if kept_old != kept_new:
            self.emit((-1,), "variable", what, ", ".join(kept_old), ", ".join(kept_new),
                      "changed")

    # ---------------------------------------------------------- terms
    def _match_owners(self, references: bool = False):
        """Pair each new term owner with the old one (through variable renames), then terms.

        Terms pair by name, then (renamed) by content, then (renamed and
        retuned, or merged) through the rules that name them; see _pair_terms.
        references: use the rules too (needs every variable rename known).
        """
        inv = {v: k for k, v in self.names.var.items()}
        self.owner_pairs = []
        self.names.term = {}
        self.term_renames: Dict[str, Dict[str, str]] = {}  # old owner -> old term -> new
        self.term_merges: Dict[str, Dict[str, str]] = {}  # old owner -> gone term -> kept
        pairs = self._owner_pairs(inv)
        for kb, ka in sorted(pairs.items()):
            owner, d, i = self.b_owners[kb]
            a_owner, a_decl, _ = self.a_owners[ka]
            self.names.owner[a_owner] = owner
            self.owner_pairs.append((a_owner, a_decl, owner, d, i))
        votes = self._reference_votes() if references else {}
        for a_owner, a_decl, owner, d, i in self.owner_pairs:
            renames, merges = self._pair_terms(a_owner, a_decl, owner, d, votes,
                                               self._content_keys(a_decl, d))
            self.term_renames[a_owner], self.term_merges[a_owner] = renames, merges
            for x, y in list(renames.items()) + list(merges.items()):
                self.names.term[(a_owner, x)] = y
            ca, cb = getattr(a_decl, "classes", ()), getattr(d, "classes", ())
            if len(ca) == len(cb):  # a label's index is its meaning: renamed in place
                for x, y in zip(ca, cb):
                    if x != y and x not in cb and y not in ca:
                        self.names.term[(a_owner, x)] = y

    def _owner_pairs(self, inv: Dict[str, str]) -> Dict[int, int]:
        """New term owners -> old ones, as indices into b.owners() and a.owners().

        A declaration that some name of it denotes (the first declaration of
        that name) pairs with the old declaration that its old name denotes,
        by identity: not by the old owner's name, which another declaration
        (a duplicate name, an error the checker rejects) can share, as in
        `input x, z` beside `let z`. The others, shadowed duplicates, pair
        by owner name and repeat count with an old shadowed one.
        """
        self.a_owners, self.b_owners = self.a.owners(), self.b.owners()
        a_at = {id(d): k for k, (_, d, _) in enumerate(self.a_owners)}
        pairs: Dict[int, int] = {}
        shadowed = []
        for kb, (owner, d, _) in enumerate(self.b_owners):
            names = d.names if isinstance(d, ir.Input) else (d.name,)
            real = [x for x in names if self.b.decl.get(x) is d]
            if not real:
                shadowed.append(kb)
                continue
            for x in real:
                ka = a_at.get(id(self.a.decl.get(inv.get(x, x))))
                if ka is not None and ka not in pairs.values():
                    pairs[kb] = ka
                    break

        def is_shadowed(side: _Side, d) -> bool:
            names = d.names if isinstance(d, ir.Input) else (d.name,)
            return all(side.decl.get(x) is not d for x in names)

        a_shadowed = _by_key([k for k, (_, d, _) in enumerate(self.a_owners)
                              if is_shadowed(self.a, d)], lambda k: self.a_owners[k][0])
        b_shadowed = _by_key(shadowed, lambda k: self.b_owners[k][0])
        for key, kb in b_shadowed.items():
            if key in a_shadowed:
                pairs[kb] = a_shadowed[key]
        return pairs

    def _reference_votes(self) -> Dict[Tuple[str, str], Dict[Tuple[str, str], int]]:
        """Which new terms the old terms' references became: (owner, term) -> counts.

        Rules pair much as rules() pairs them, but with term names blanked
        (renamed terms must not keep them apart) and by label before by
        numbers (nothing else tells such rules apart); a pair whose
        blind forms agree in everything but numbers lines its references up
        one for one. Named conditions (`let C = ...`) pair by variable.
        """
        ba, bb = _BlindCanon(self.a, self.names), _BlindCanon(self.b, _Names())
        ka = [ba.rule_refs(r, blk) for r, _, blk, _ in self.a.rules]
        kb = [bb.rule_refs(r, blk) for r, _, blk, _ in self.b.rules]
        pair = _pair_rules([x[1] for x in self.a.rules], [x[1] for x in self.b.rules],
                           [k for k, _ in ka], [k for k, _ in kb], label_first=True)
        lines = [(ka[i], kb[j]) for j, i in sorted(pair.items())]
        for n, d in self.a.decl.items():
            e = self.b.decl.get(self.names.v(n))
            if isinstance(d, ir.Let) and isinstance(e, ir.Let) and d.name == n:
                lines.append((ba.expr_refs(d.expr), bb.expr_refs(e.expr)))
        votes: Dict[Tuple[str, str], Dict[Tuple[str, str], int]] = {}
        for (key_a, refs_a), (key_b, refs_b) in lines:
            if len(refs_a) != len(refs_b) or _skeleton(key_a) != _skeleton(key_b):
                continue
            for x, y in zip(refs_a, refs_b):
                got = votes.setdefault(x, {})
                got[y] = got.get(y, 0) + 1
        return votes

    def _content_keys(self, da, db):
        """_content of da's terms (old, in the new names) and of db's (new)."""
        xa, xb = _reads_x(self.a, da), _reads_x(self.b, db)
        return (lambda t: _content(t, self.ca, xa)), (lambda t: _content(t, self.cb, xb))

    @staticmethod
    def _pair_terms(a_owner, da, owner, db, votes,
                    keys=(_content, _content)) -> Tuple[Dict[str, str], Dict[str, str]]:
        """One owner's terms that do not pair by name: (renames, merges), old -> new name.

        An old term's *target* is the new term that a strict majority of the
        references to it (in paired rules) now name; a split without a
        majority has none. Terms with the same name pair, except where the
        contents differ and the references went to another term: such a pair
        is undone if the old term then pairs by content or by its target (or
        merges into it) and its name is taken by another old term (sets
        whose labels swapped or shifted when a learned file was tuned
        again); see _assign.
        """
        na, nb = {t.name for t in da.terms}, {t.name for t in db.terms}
        new_of = {t.name: t for t in reversed(db.terms)}

        def target(t: ir.Term) -> Optional[str]:
            got = votes.get((a_owner, t.name), {})
            best = max(got.items(), key=lambda kv: kv[1], default=None)
            if best is None or best[0][0] != owner or best[0][1] not in nb:
                return None
            return best[0][1] if 2 * best[1] > sum(got.values()) else None

        goal = {t.name: target(t) for t in da.terms}
        soft = {t.name for t in da.terms if t.name in nb and goal[t.name] not in (None, t.name)
                and keys[0](t) != keys[1](new_of[t.name])}
        while True:
            renames, merges = _SystemDiff._assign(da, db, na, nb, goal, soft, keys)
            bad = {x for x in soft if x not in renames.values()
                   or (x not in renames and x not in merges)}
            if not bad:
                return renames, merges
            soft -= bad  # pair those by name after all

    @staticmethod
    def _assign(da, db, na, nb, goal, soft,
                keys=(_content, _content)) -> Tuple[Dict[str, str], Dict[str, str]]:
        """Pair old terms missing on the new side (or in `soft`) with new ones.

        1. Same kind and arguments: a rename, unless the old term's
        references went to another term (among equal candidates, the one
        they point to first). 2. The rest with a target that no old term
        took: the first of them in source order is renamed to it (and
        retuned), the others are merged into it. 3. With a target that has
        its old term already (same name, same content, or step 2): merged
        into it. The rest are removed, new ones added.
        """
        old = [t for t in da.terms if t.name not in nb or t.name in soft]
        new = [t for t in db.terms if t.name not in na or t.name in soft]
        renames: Dict[str, str] = {}
        waiting: Dict[tuple, List[ir.Term]] = {}
        for t in old:
            waiting.setdefault(keys[0](t), []).append(t)
        for t in new:
            ws = [o for o in waiting.get(keys[1](t), ()) if goal[o.name] in (None, t.name)]
            if ws:
                pick = next((o for o in ws if goal[o.name] == t.name), ws[0])
                waiting[keys[1](t)].remove(pick)
                renames[pick.name] = t.name
        free = {t.name for t in new} - set(renames.values())
        groups: Dict[str, List[ir.Term]] = {}
        for t in old:
            if t.name not in renames and goal[t.name] is not None:
                groups.setdefault(goal[t.name], []).append(t)
        merges: Dict[str, str] = {}
        for to, group in groups.items():
            if to in free:  # the first in source order stays, as in fzc tune's merges
                renames[group[0].name] = to
                group = group[1:]
            for t in group:
                merges[t.name] = to
        return renames, merges

    def terms(self):
        """Terms per owner: added, removed, renamed, merged, kind changed, parameters changed."""
        for a_owner, da, owner, db, i in self.owner_pairs:
            ta, tb = _by_key(da.terms, _term_name), _by_key(db.terms, _term_name)
            first = {t.name: t for t in reversed(da.terms)}
            renames = self.term_renames.get(a_owner, {})
            merges = self.term_merges.get(a_owner, {})
            from_old = {y: first[x] for x, y in renames.items()}  # new name -> old term
            content_a, content_b = self._content_keys(da, db)
            moved = set(renames) | set(merges)  # old names that do not pair by name
            paired = set()  # old keys that pair by name
            for j, (k, t) in enumerate(tb.items()):
                pos = (i, 1, j)
                what = f"{owner}.{t.name}"
                o = None
                if k[1] == 0 and t.name in from_old:
                    o = from_old[t.name]
                    self.emit(pos, "term", what, f"{owner}.{o.name}", what, "renamed")
                elif k in ta and not (k[1] == 0 and t.name in moved):
                    o = ta[k]
                    paired.add(k)
                if o is None:
                    self.emit(pos, "term", what, None, _term_text(t), "added")
                elif ((o.kind, len(o.args)) != (t.kind, len(t.args))
                      or content_a(o)[2:] != content_b(t)[2:]  # height, formula
                      or not self.parameters(pos, o.args, t.args)):
                    self.emit(pos, "term", what, _term_text(o), _term_text(t), "changed")
                if k[1] == 0:  # the terms merged into this one, after its own changes
                    gone = [x for x, y in merges.items() if y == t.name]
                    for m, x in enumerate(gone):
                        self.emit(pos + (len(t.args) + m,), "term", f"{owner}.{x}",
                                  f"{owner}.{x}", what, "merged")
            for j, (k, t) in enumerate(ta.items()):
                if k not in paired and not (k[1] == 0 and t.name in moved):
                    self.emit((i, 1, j), "term", f"{owner}.{t.name}", _term_text(t), None,
                              "removed", removed=True)
            self.classes(a_owner, da, owner, db, i)

    def classes(self, a_owner, da, owner, db, i):
        """Class labels renamed in place: a new label where an old one, gone, stood."""
        for x, y in zip(getattr(da, "classes", ()), getattr(db, "classes", ())):
            if self.names.term.get((a_owner, x)) == y:
                self.emit((i, 1, -1), "term", f"{owner}.{y}", f"{owner}.{x}", f"{owner}.{y}",
                          "renamed")

    def parameters(self, pos, nums_a: Sequence[ir.Num], nums_b: Sequence[ir.Num]) -> bool:
        """Report differing numbers as parameter changes; False if one is not a parameter."""
        diffs = [(x, y) for x, y in zip(nums_a, nums_b) if x != y]
        if any(id(y) not in self.b.slot_name for _, y in diffs):
            return False
        for k, (x, y) in enumerate(diffs):
            self.emit(tuple(pos) + (k,), "parameter", self.b.slot_name[id(y)], _num(x), _num(y),
                      "changed")
        return True

    # ---------------------------------------------------------- blocks
    def _block_sig(self, side: _Side, canon: _Canon, blk):
        """A block's content without its name: bound inputs and rules, by position."""
        if isinstance(blk, ir.Mirror):
            return ("mirror",) + self._mirror_key(side, canon, blk)
        return ("block", tuple(canon.names.v(p.target) for p in blk.params),
                tuple(canon.rule(r, blk) for r in blk.rules))

    def _mirror_key(self, side: _Side, canon: _Canon, m: ir.Mirror):
        src = side.blocks.get(m.source, (None, 0))[0]
        pos = canon.alias_ids(src) if isinstance(src, ir.Block) else {}
        mapping = tuple(sorted(
            ((pos[x.alias], "") if x.alias in pos else ("-", canon.names.v(x.alias)))
            + (canon.names.v(x.target),) for x in m.mapping))
        return (canon.names.block.get(m.source, m.source), mapping,
                tuple(sorted(canon.names.v(n) for n in m.negate)))

    def blocks(self):
        """Match blocks (and mirrors) by name, then renames by content; report blocks."""
        a, b = self.a, self.b
        old = [n for n in a.blocks if n not in b.blocks]
        new = [n for n in b.blocks if n not in a.blocks]
        for i, j in _pair_by(old, new, lambda n, s: self._block_sig(
                a if s == "old" else b, self.ca if s == "old" else self.cb,
                (a if s == "old" else b).blocks[n][0])):
            self.names.block[old[i]] = new[j]
        inv = {v: k for k, v in self.names.block.items()}
        self._alias_pairs(inv)
        for n, (blk, i) in b.blocks.items():
            o = inv.get(n, n)
            if o not in a.blocks:
                self.emit((i, -1), "block", n, None, _block_text(blk), "added")
                continue
            if o != n:
                self.emit((i, -1), "block", n, o, n, "renamed")
            ob = a.blocks[o][0]
            if type(blk) is not type(ob):  # a block became a mirror or back
                self.emit((i, -1), "block", n, _block_text(ob), _block_text(blk), "changed")
            elif isinstance(blk, ir.Block):
                self.bindings(ob, blk, (i, -1))
                self.settings(ob.settings, blk.settings, n,
                              lambda s, i=i: (i, -1), lambda s, i=i: (i, -1))
        for n, (blk, i) in a.blocks.items():
            if n not in b.blocks and n not in self.names.block:
                self.emit((i, -1), "block", n, _block_text(blk), None, "removed", removed=True)

    def _alias_pairs(self, inv: Dict[str, str]):
        """Pair the aliases of every block that kept its place (by name or rename).

        Rules, mirrors and tune patterns then read an old alias as the new
        one it pairs with (names.alias, names.alias_of_rule).
        """
        self.alias_pairs: Dict[int, Dict[int, int]] = {}  # id(new block) -> its pairs
        for n, (blk, _) in self.b.blocks.items():
            ob = self.a.blocks.get(inv.get(n, n), (None,))[0]
            if not (isinstance(blk, ir.Block) and isinstance(ob, ir.Block)):
                continue
            pairs = self.alias_pairs[id(blk)] = self._pair_aliases(ob, blk)
            new = {ob.params[i].alias: (str(j), blk.params[j].alias) for i, j in pairs.items()}
            self.names.alias.setdefault(ob.name, new)
            for _, lab, rb, _ in self.a.rules:
                if rb is ob:
                    self.names.alias_of_rule[lab] = {x: y for x, (_, y) in new.items()}

    def _pair_aliases(self, old: ir.Block, new: ir.Block) -> Dict[int, int]:
        """Old alias -> new alias, as indices into the headers: what each alias became.

        An alias is a local name for an input: its name carries no meaning,
        the input it stands for does. 1. Same name, same input. 2. Same input,
        where one of the two names is not on the other side: a rename (the
        names kept and the inputs swapped is a rebinding, not two renames).
        3. Same name: rebound. 4. The rest in order: renamed and rebound.
        """
        xs, ys = old.params, new.params
        names_x, names_y = {p.alias for p in xs}, {p.alias for p in ys}
        same_input = lambda x, y: self.names.v(x.target) == y.target
        steps = [
            lambda x, y: x.alias == y.alias and same_input(x, y),
            lambda x, y: same_input(x, y) and (x.alias not in names_y or y.alias not in names_x),
            lambda x, y: x.alias == y.alias,
            lambda x, y: True,
        ]
        pair: Dict[int, int] = {}
        for ok in steps:
            for i, x in enumerate(xs):
                taken = set(pair.values())
                j = next((j for j, y in enumerate(ys) if j not in taken and ok(x, y)), None)
                if i not in pair and j is not None:
                    pair[i] = j
        return pair

    def bindings(self, old: ir.Block, new: ir.Block, pos):
        """A block's inputs, alias by paired alias: an alias bound to another input.

        Renamed aliases are no change: an alias is local, and the rules (and
        the tune patterns that name the coefficients written with it,
        `rule.1.theta.x1`) compare through the pairing.
        """
        pairs = self.alias_pairs[id(new)]
        same = len(old.params) == len(new.params) and all(
            self.names.v(old.params[i].target) == new.params[j].target for i, j in pairs.items())
        if not same:
            self.emit(pos, "block", new.name, _bindings(old.params), _bindings(new.params),
                      "changed")

    def mirrors(self):
        """A mirror that kept its name but changed source, mapping or negated outputs."""
        for n, (m, i) in self.b.blocks.items():
            o = {v: k for k, v in self.names.block.items()}.get(n, n)
            om = self.a.blocks.get(o, (None,))[0]
            if isinstance(m, ir.Mirror) and isinstance(om, ir.Mirror) and o == n:
                if self._mirror_key(self.a, self.ca, om) != self._mirror_key(self.b, self.cb, m):
                    self.emit((i, -1), "block", n, _block_text(om), _block_text(m), "changed")

    # ---------------------------------------------------------- rules
    def rules(self):
        """Pair rules, most certain first; report relabels, value and structure changes.

        1. same label, same meaning; 2. same meaning (relabelled); 3. same label,
        numbers differ; 4. numbers differ (relabelled); 5. same label, structure
        differs; the rest are added or removed.
        """
        ra, rb = self.a.rules, self.b.rules
        ka = [(self.ca.block_of(blk), self.ca.rule(r, blk)) for r, _, blk, _ in ra]
        kb = [(self.cb.block_of(blk), self.cb.rule(r, blk)) for r, _, blk, _ in rb]
        sa, sb = [_skeleton(k) for k in ka], [_skeleton(k) for k in kb]
        pair = _pair_rules([x[1] for x in ra], [x[1] for x in rb], ka, kb)
        for j, (r, lab, blk, pos) in enumerate(rb):
            text = _rule_text(r, blk and blk.name)
            if j not in pair:
                self.emit(pos, "rule", lab, None, text, "added")
                continue
            i = pair[j]
            ro, olab, oblk, _ = ra[i]
            self.names.label[olab] = lab
            if olab != lab:
                self.emit(pos, "rule", lab, olab, lab, "renamed")
            if ka[i] == kb[j]:
                continue
            if (sa[i] != sb[j] or _weight_written(ro, r)
                    or not self.parameters(pos, _nums(ka[i]), _nums(kb[j]))):
                self.emit(pos, "rule", lab, _rule_text(ro, oblk and oblk.name), text, "changed")
        used = set(pair.values())
        for i, (r, lab, blk, pos) in enumerate(ra):
            if i not in used:
                self.emit(pos, "rule", lab, _rule_text(r, blk and blk.name), None, "removed",
                          removed=True)
        if _reads_degrees(self.a.system) or _reads_degrees(self.b.system):
            # a condition on an output reads the rules before it: their order is meaning
            new_order = [rb[j][1] for j in sorted(pair)]
            old_order = [rb[j][1] for j in sorted(pair, key=lambda j: pair[j])]
            if new_order != old_order:
                self.emit((-1,), "rule", "order", ", ".join(old_order),
                          ", ".join(new_order), "changed")
            return
        # a block that concludes its first, last, highest or lowest N rules picks them
        # in rule order (highest and lowest where strengths tie): there order is meaning
        for blk in {id(x[2]): x[2] for x in rb if x[2] is not None}.values():
            js = [j for j in sorted(pair) if rb[j][2] is blk and ra[pair[j]][2] is not None]
            olds = {id(ra[pair[j]][2]): ra[pair[j]][2] for j in js}
            if not any(_ordered(b) for b in (blk, *olds.values())):
                continue
            new_order = [rb[j][1] for j in js]
            old_order = [rb[j][1] for j in sorted(js, key=lambda j: pair[j])]
            if new_order != old_order:
                self.emit((self._body_pos(self.b, blk)[0], -1), "rule",
                          f"order in block {blk.name}", ", ".join(old_order),
                          ", ".join(new_order), "changed")

    # ---------------------------------------------------------- expect, tune
    def _expect_key(self, e: ir.Expect, side: str):
        c = self.ca if side == "old" else self.cb
        given = tuple(sorted(((c.names.v(n), v) for n, v in e.inputs), key=lambda g: g[0]))
        checks = []
        for k in e.checks:
            out = c.names.v(k.output)
            label = None
            if k.label is not None:
                label = c.names.term.get((k.output, k.label), k.label)
            checks.append((out, k.op, k.value, k.tol, label))
        return given, tuple(sorted(checks, key=repr))

    def _tune_key(self, t: ir.TuneLine, side: str):
        """A tune line's meaning: its patterns as a set (the line selects their union,
        in whatever order they are written), fix, bounds."""
        if side == "new":
            return tuple(sorted(set(t.patterns))), t.fixed, t.bounds
        return tuple(sorted({self._map_pattern(p) for p in t.patterns})), t.fixed, t.bounds

    def _map_pattern(self, pattern: str) -> str:
        """An old tune pattern in the new names: owner, term, rule label, output, input."""
        c = pattern.split(".")
        n = self.names
        if c[0] == "rule":
            label = c[1] if len(c) > 1 else ""
            if len(c) > 1:
                c[1] = n.label.get(c[1], c[1])
            if len(c) > 2:
                c[2] = n.v(c[2])
            if len(c) > 3:
                c[3] = self._map_alias(label, c[3])
        elif c:
            owner = c[0]
            c[0] = n.owner.get(owner, n.v(owner))
            if len(c) > 1:
                c[1] = n.term.get((owner, c[1]), c[1])
        return ".".join(c)

    def _map_alias(self, label: str, name: str) -> str:
        """The input of an old coefficient pattern (`rule.1.y.a`) in the new names.

        An alias follows its rename in the block of the rules that the label
        (a pattern itself) names, where those blocks all renamed it alike;
        anything else is an input, or stays as written.
        """
        rx = pattern_regex(label)
        got = {m[name] for lab, m in self.names.alias_of_rule.items()
               if name in m and rx.match(lab)}
        return got.pop() if len(got) == 1 else self.names.v(name)

    def expects(self):
        """Expect lines in order: a difflib alignment of their meanings.

        Where one evaluation can depend on the one before (`_stateful`: a held
        output carries from one line to the next) their order is meaning, so a
        line that moved is removed and added; elsewhere each line is a test of
        its own, and identical lines pair wherever they stand.
        """
        old, new = self.a.system.expects, self.b.system.expects
        ko = [self._expect_key(x, "old") for x in old]
        kn = [self._expect_key(x, "new") for x in new]
        ia, ib = list(range(len(old))), list(range(len(new)))
        if not (_stateful(self.a.system) or _stateful(self.b.system)):
            left: Dict[object, List[int]] = {}
            for i, k in enumerate(ko):
                left.setdefault(k, []).append(i)
            paired = set()
            for j, k in enumerate(kn):
                if left.get(k):
                    paired.add(left[k].pop(0))
                    ib.remove(j)
            ia = [i for i in ia if i not in paired]
        sm = difflib.SequenceMatcher(None, [ko[i] for i in ia], [kn[j] for j in ib],
                                     autojunk=False)
        for op, i1, i2, j1, j2 in sm.get_opcodes():
            if op == "equal":
                continue
            both = min(i2 - i1, j2 - j1) if op == "replace" else 0
            pairs = [(ia[i1 + k], ib[j1 + k]) for k in range(both)]
            self._lines("expect", old, new, pairs, [ib[j] for j in range(j1 + both, j2)],
                        [ia[i] for i in range(i1 + both, i2)],
                        lambda e: self._body_pos(self.b, e), lambda e: self._body_pos(self.a, e),
                        _expect_text)

    def _lines(self, kind, old, new, changed, added, removed, pos_b, pos_a, text):
        """Report numbered lines (#1 is the first): changed pairs (old, new), added, removed.

        pos_b/pos_a: a line's place in the new/old file, from the line.
        """
        for i, j in changed:
            self.emit(pos_b(new[j]) + (j,), kind, f"#{j + 1}", text(old[i]), text(new[j]),
                      "changed")
        for j in added:
            self.emit(pos_b(new[j]) + (j,), kind, f"#{j + 1}", None, text(new[j]), "added")
        for i in removed:
            self.emit(pos_a(old[i]) + (i,), kind, f"#{i + 1}", text(old[i]), None, "removed",
                      removed=True)

    def tune(self):
        """Tune lines: identical ones pair wherever they stand, the others between them.

        1. The most identical lines that keep their order (a longest common
        subsequence) pair; 2. the other identical lines pair too (moved);
        3. between two lines of 1, the lines left pair as changed: same
        patterns (bounds changed), then same bounds (patterns changed), then
        in order; the rest are added or removed. Later lines override
        earlier ones, so a moved line is a change where it crossed a line
        that selects a parameter it selects too, and no change elsewhere.
        """
        a, b = self.a.system, self.b.system
        old = a.tune.lines if a.tune else ()
        new = b.tune.lines if b.tune else ()
        ko = [self._tune_key(x, "old") for x in old]
        kn = [self._tune_key(x, "new") for x in new]
        key = lambda i, s: (ko if s == "old" else kn)[i]
        kept = _common_subsequence(ko, kn)
        free_a = sorted(set(range(len(old))) - {i for i, _ in kept})
        free_b = sorted(set(range(len(new))) - {j for _, j in kept})
        moved = [(free_a[x], free_b[y]) for x, y in _pair_by(free_a, free_b, key)]
        self._moves(moved, kept + moved, new)
        moved_a, moved_b = {i for i, _ in moved}, {j for _, j in moved}
        changed, added, removed = [], [], []
        ends = [(-1, -1)] + kept + [(len(old), len(new))]
        for (i0, j0), (i1, j1) in zip(ends, ends[1:]):  # the gaps between kept lines
            gap_a = [i for i in range(i0 + 1, i1) if i not in moved_a]
            gap_b = [j for j in range(j0 + 1, j1) if j not in moved_b]
            pairs = _pair_steps(gap_a, gap_b, [
                lambda i, s: key(i, s)[:2],  # patterns, fix: other bounds
                lambda i, s: key(i, s)[1:],  # fix, bounds: other patterns
                lambda i, s: 0])  # in order
            changed += pairs
            added += sorted(set(gap_b) - {j for _, j in pairs})
            removed += sorted(set(gap_a) - {i for i, _ in pairs})
        tune_at = lambda side: lambda line: self._body_pos(side, side.system.tune)
        self._lines("tune", old, new, changed, added, removed, tune_at(self.b), tune_at(self.a),
                    _tune_text)

    def _moves(self, moved, pairs, new):
        """Report the moved tune lines that now override, or no longer override, another.

        moved, pairs: (old index, new index) of the moved lines and of all
        paired ones. Two lines whose order changed matter where both select
        a parameter and they fix or bound it differently.
        """
        names = [s.name for s in slots(self.b.system)]
        selects: Dict[int, set] = {}

        def selected(j) -> set:
            if j not in selects:
                rxs = [pattern_regex(p) for p in new[j].patterns]
                selects[j] = {n for n in names if any(rx.match(n) for rx in rxs)}
            return selects[j]

        def effect(j):
            return new[j].fixed, new[j].bounds

        for i, j in moved:
            crossed = [j2 for i2, j2 in pairs if (i2 - i) * (j2 - j) < 0]
            if any(effect(j) != effect(j2) and selected(j) & selected(j2) for j2 in crossed):
                self.emit(self._body_pos(self.b, self.b.system.tune) + (j,), "tune", f"#{j + 1}",
                          f"#{i + 1}", _tune_text(new[j]), "moved")


def _common_subsequence(xs: Sequence, ys: Sequence) -> List[Tuple[int, int]]:
    """The pairs (i, j) of a longest common subsequence of xs and ys, in order.

    Not difflib's alignment, which grows the longest contiguous run first
    and so can miss lines that kept their order (a line removed from among
    repeated ones). Among equal lengths, the earliest lines pair.
    """
    n, m = len(xs), len(ys)
    after = [[0] * (m + 1) for _ in range(n + 1)]  # after[i][j]: LCS of xs[i:], ys[j:]
    for i in range(n - 1, -1, -1):
        for j in range(m - 1, -1, -1):
            after[i][j] = (after[i + 1][j + 1] + 1 if xs[i] == ys[j]
                           else max(after[i + 1][j], after[i][j + 1]))
    out, i, j = [], 0, 0
    while i < n and j < m:
        if xs[i] == ys[j]:
            out.append((i, j))
            i, j = i + 1, j + 1
        elif after[i + 1][j] >= after[i][j + 1]:
            i += 1
        else:
            j += 1
    return out


def _pair_steps(old: Sequence[int], new: Sequence[int], keys) -> List[Tuple[int, int]]:
    """Pair the items old and new (indices) by each key in turn: [(old, new)]."""
    pairs: List[Tuple[int, int]] = []
    for key in keys:
        free_a = [i for i in old if i not in {x for x, _ in pairs}]
        free_b = [j for j in new if j not in {y for _, y in pairs}]
        pairs += [(free_a[x], free_b[y]) for x, y in _pair_by(free_a, free_b, key)]
    return pairs


# ================================================================ files


def diff_systems(a: ir.System, b: ir.System) -> List[Change]:
    """The changes from system a to system b (reported under b's name)."""
    return _SystemDiff(a, b).run()


def diff_files(a: ir.File, b: ir.File) -> List[Change]:
    """The changes in meaning from file a to file b, in a deterministic order."""
    sa: Dict[str, ir.System] = {}
    sb: Dict[str, ir.System] = {}
    for d, f in ((sa, a), (sb, b)):
        for s in f.systems:  # the first of a duplicated name (the checker rejects those)
            d.setdefault(s.name, s)
    old = [n for n in sa if n not in sb]
    new = [n for n in sb if n not in sa]
    renamed: Dict[str, str] = {}  # new name -> old: same meaning under another name
    used = set()
    for n in new:
        for o in old:
            if o not in used and not diff_systems(sa[o], sb[n]):
                renamed[n] = o
                used.add(o)
                break
    out: List[Change] = []
    for n, s in sb.items():
        if n in renamed:
            out.append(Change(n, "system", n, renamed[n], n, "renamed"))
        elif n in sa:
            out += diff_systems(sa[n], s)
        else:
            out.append(Change(n, "system", n, None, _system_text(s), "added"))
    for o in old:
        if o not in used:
            out.append(Change(o, "system", o, _system_text(sa[o]), None, "removed"))
    return out
