"""A learned solution written back into the rule file's text.

`write_solution(module, system, values, merged, header)` returns the new
source text:

1. Numbers: every parameter in `values` is written where it stands, through
   the splice machinery (fzc/splice.py): only the changed numbers' characters
   change. Without merges (and with no header) nothing else changes.
2. Merges: each group in `merged` lists sets of one owner (an input, a derived
   input or a shared domain) that the tuner made one; their values in `values`
   are already equal. The first set of a group in source order stays, the
   others' definition lines go (with their trailing comments; comments on
   lines of their own stay), and every condition that tested a removed set
   (rules, blocks, named conditions, after hedges) tests the kept one.
3. Labels: the sets of every owner that had a merge (`relabel="merged"`, the
   default), of every input, derived input and domain (`"all"`) or of none
   (`"none"`) are renamed by linguistic labels in the order of their centres
   (fzc/tune/labels.py), everywhere they are named: definitions, conditions,
   and the `tune` lines that name sets (a glob such as `D1.*.center` stays
   as it is; a pattern that named a set by name or by a partial glob is
   rewritten to name the same parameters; a pattern that named only removed
   sets is dropped, the kept set keeping its own bounds).
4. Header: a comment block at the top records the algorithm, seed, phase,
   objectives, source file (never an absolute path), the fzc version and the
   merges and renames, and nothing that changes between identical runs. An
   earlier block of this kind is replaced, so re-tuning does not stack them.

The result is checked before it is returned: it must load (parse and check)
and its parameter table must be the old one with the new values, the renamed
sets and the removed sets gone (same bounds, same tunable flags). Anything
that cannot be written (a mirror whose inputs' sets would need different
names, merged sets whose values differ) raises FzError.

`solution_system(...)` is the same solution at the IR level (params.apply,
removed sets dropped, references renamed): what `parse(write_solution(...))`
must equal, and what a caller can evaluate without going through text.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from dataclasses import dataclass
from typing import Dict, Iterator, List, Mapping, Optional, Sequence, Tuple

from .. import __version__
from .. import ir
from .. import terms as term_kinds
from ..errors import FzError
from ..format import format_name
from ..params import apply, pattern_regex, slots
from ..splice import number_text
from .labels import linguistic_names, variable_kind

__all__ = ["write_solution", "solution_system", "plan_solution", "Plan", "header_block",
           "split_header", "HEADER_BEGIN", "HEADER_END", "RELABEL"]

HEADER_BEGIN = "# == fzc tune: learned parameters =="
HEADER_END = "# == end fzc tune =="
RELABEL = ("merged", "all", "none")
HEADER_ORDER = ("algorithm", "seed", "phase", "objectives", "source")
WRAP = 88

SetKey = Tuple[str, str]  # (owner, term)


# ================================================================ owners


class _Owners:
    """Who owns the terms a name tests, in one system."""

    def __init__(self, system: ir.System):
        self.system = system
        self.decls: Dict[str, object] = {}  # owner -> declaration holding its terms
        self.var: Dict[str, str] = {}  # input / derived input / output -> owner
        domains = {d.name: d for d in system.domains}
        conds = system.condition_names()
        for item in system.body:
            if isinstance(item, ir.Domain):
                self.decls[item.name] = item
            elif isinstance(item, ir.Input):
                own = item.domain if item.domain else item.names[0]
                if not item.domain:
                    self.decls[own] = item
                for n in item.names:
                    self.var[n] = own
            elif isinstance(item, ir.Let) and item.name not in conds:
                if item.domain:
                    self.var[item.name] = item.domain
                else:
                    self.decls[item.name] = item
                    self.var[item.name] = item.name
            elif isinstance(item, ir.Output):
                self.decls[item.name] = item
                self.var[item.name] = item.name
        self.domains = domains

    def info(self, owner: str) -> Tuple[Optional[str], Optional[str], float, float]:
        """(unit, doc, lo, hi) of an owner (a domain's for inputs that use one)."""
        d = self.decls[owner]
        rng = getattr(d, "range", None)
        unit, doc = getattr(d, "unit", None), getattr(d, "doc", None)
        dom = getattr(d, "domain", None)
        if rng is None and dom in self.domains:
            dd = self.domains[dom]
            rng, unit, doc = dd.range, unit or dd.unit, doc or dd.doc
        if rng is None:
            return unit, doc, math.nan, math.nan
        return unit, doc, rng.lo.value, rng.hi.value

    def membership_owners(self) -> List[str]:
        return [o for o, d in self.decls.items() if not isinstance(d, ir.Output) and d.terms]


def _walk(e) -> Iterator[ir.Is]:
    """Every `is` test of an expression."""
    if isinstance(e, ir.Is):
        yield e
    elif isinstance(e, (ir.Paren, ir.Not)):
        yield from _walk(e.inner if isinstance(e, ir.Paren) else e.operand)
    elif isinstance(e, (ir.And, ir.Or)):
        for o in e.operands:
            yield from _walk(o)
    elif isinstance(e, ir.BinOp):
        yield from _walk(e.left)
        yield from _walk(e.right)
    elif isinstance(e, ir.Neg):
        yield from _walk(e.operand)
    elif isinstance(e, ir.Call):
        for a in e.args:
            yield from _walk(a)


def _refs(system: ir.System, owners: _Owners) -> Iterator[Tuple[object, Optional[str]]]:
    """Every written reference to a term, (Is or IsTerm node, its owner)."""

    def of_rule(r: ir.Rule, alias: Mapping[str, str]):
        for t in _walk(r.condition):
            yield t, owners.var.get(alias.get(t.var, t.var))
        for c in r.consequents:
            if isinstance(c, ir.IsTerm):
                yield c, owners.var.get(c.output)

    for item in system.body:
        if isinstance(item, ir.Rule):
            yield from of_rule(item, {})
        elif isinstance(item, ir.Block):
            alias = {b.alias: b.target for b in item.params}
            for r in item.rules:
                yield from of_rule(r, alias)
        elif isinstance(item, ir.Let):
            for t in _walk(item.expr):
                yield t, owners.var.get(t.var)


# ================================================================ plan


@dataclass(frozen=True)
class Plan:
    """What changes in one system, by name (no text positions).

    kept: each removed set -> the kept set's (old) term name; names: per
    relabelled owner, old term name -> new name (surviving sets only);
    tune: tune line index -> what each of its patterns becomes (a tuple of
    patterns, empty when it named only removed sets; a line whose patterns all
    become nothing goes);
    summary: the header's lines on sets (without the leading '# ').
    """

    system: str
    kept: Mapping[SetKey, str]
    names: Mapping[str, Mapping[str, str]]
    tune: Mapping[int, Tuple[Tuple[str, ...], ...]]
    summary: Tuple[str, ...]

    def resolve(self, owner: Optional[str], term: str) -> str:
        """The name a reference to `owner`'s `term` uses in the new text."""
        if owner is None:
            return term
        k = self.kept.get((owner, term), term)
        return self.names.get(owner, {}).get(k, k)

    def local(self, name: str, index: Mapping[str, Tuple[str, str, str]]) -> Optional[str]:
        """A local parameter name in the new system (None: the set was removed)."""
        if name not in index:
            return name
        owner, term, pname = index[name]
        if (owner, term) in self.kept:
            return None
        return f"{owner}.{self.names.get(owner, {}).get(term, term)}.{pname}"


def _term_params(system: ir.System, owners: _Owners) -> Dict[str, Tuple[str, str, str]]:
    """Local parameter name of every term parameter -> (owner, term, param)."""
    out = {}
    for owner, d in owners.decls.items():
        for t in d.terms:
            kind = term_kinds.get(t.kind)
            pn = kind.param_names(len(t.args)) if kind and kind.arity_ok(len(t.args)) else [
                f"p{i + 1}" for i in range(len(t.args))]
            for p in pn:
                out[f"{owner}.{t.name}.{p}"] = (owner, t.name, p)
    return out


def _centre(t: ir.Term, lo: float, hi: float) -> float:
    a = [x.value for x in t.args]
    if t.kind in ("gauss", "gaussian", "bell", "spike", "cosine") and a:
        return a[0]
    if t.kind == "gaussian_product" and len(a) == 4:
        return (a[0] + a[2]) / 2
    if t.kind == "triangle" and len(a) == 3:
        return a[1]
    if t.kind in ("trapezoid", "pishape") and len(a) == 4:
        return (a[1] + a[2]) / 2
    try:
        import numpy as np

        x = np.linspace(lo, hi, 2001)
        m = np.asarray(term_kinds.membership(t.kind, x, a), dtype=float)
        top = np.nanmax(m)
        return float(np.mean(x[m >= top - 1e-9 * max(1.0, abs(top))]))
    except Exception:  # no evaluator, no range: the first position-like number
        return a[0] if a else 0.0


def _width(t: ir.Term) -> float:
    kind = term_kinds.get(t.kind)
    if kind is None or not kind.arity_ok(len(t.args)):
        return 0.0
    ws = [x.value for x, r in zip(t.args, kind.param_roles(len(t.args))) if r == "width"]
    return ws[0] if ws else 0.0


def _same_value(a: float, b: float, scale: float) -> bool:
    return a == b or math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12 * max(scale, 1.0))


def _system_values(module, system_name: str, values: Mapping[str, float]) -> Dict[str, float]:
    t = module.table()
    out = {}
    for k, v in values.items():
        p = t.params[t.index(k)]
        if p.system == system_name:
            out[p.local] = float(v)
    return out


def _set_key(x) -> SetKey:
    """(owner, term) from a pair or from anything with .owner and .term (interpret.SetRef)."""
    if hasattr(x, "owner") and hasattr(x, "term"):
        return str(x.owner), str(x.term)
    o, t = x
    return str(o), str(t)


def plan_solution(module, system_name: str, values: Mapping[str, float],
                  merged: Sequence[Sequence[Tuple[str, str]]], relabel: str = "merged") -> Plan:
    """Which sets go, which names change, how tune lines read (FzError if impossible)."""
    if relabel not in RELABEL:
        raise FzError(f"relabel is one of {', '.join(RELABEL)}, not {relabel!r}")
    system = module.system(system_name)
    applied = apply(system, _system_values(module, system.name, values))
    owners, new_owners = _Owners(system), _Owners(applied)

    kept: Dict[SetKey, str] = {}
    groups: Dict[str, List[List[str]]] = {}
    seen: Dict[SetKey, int] = {}
    for gi, group in enumerate(merged):
        members = [_set_key(x) for x in group]
        if not members:
            continue
        owner = members[0][0]
        if owner not in owners.decls or isinstance(owners.decls[owner], ir.Output):
            raise FzError(f"merged sets: system '{system.name}' has no input or domain "
                          f"'{owner}' with sets")
        order = {t.name: i for i, t in enumerate(new_owners.decls[owner].terms)}
        terms = {t.name: t for t in new_owners.decls[owner].terms}
        for o, t in members:
            if o != owner:
                raise FzError(f"merged sets {owner}.{members[0][1]} and {o}.{t} have "
                              f"different owners")
            if t not in terms:
                raise FzError(f"merged sets: '{owner}' has no set '{t}'")
            if (o, t) in seen and seen[(o, t)] != gi:
                raise FzError(f"merged sets: {o}.{t} is in two groups")
            seen[(o, t)] = gi
        names = sorted(dict.fromkeys(t for _, t in members), key=order.__getitem__)
        if len(names) < 2:
            continue
        _, _, lo, hi = owners.info(owner)
        first = terms[names[0]]
        for t in names[1:]:
            other = terms[t]
            same = other.kind == first.kind and len(other.args) == len(first.args) and all(
                _same_value(a.value, b.value, hi - lo if hi > lo else 1.0)
                for a, b in zip(first.args, other.args))
            if not same:
                raise FzError(
                    f"merged sets {owner}.{names[0]} and {owner}.{t} differ "
                    f"({first.kind}({', '.join(f'{a.value:g}' for a in first.args)}) and "
                    f"{other.kind}({', '.join(f'{a.value:g}' for a in other.args)})): "
                    f"a merged group's values must be equal")
            kept[(owner, t)] = names[0]
        groups.setdefault(owner, []).append(names)

    if relabel == "merged":
        todo = [o for o in owners.decls if o in groups]
    elif relabel == "all":
        todo = owners.membership_owners()
    else:
        todo = []
    renames: Dict[str, Dict[str, str]] = {}
    for owner in todo:
        unit, doc, lo, hi = owners.info(owner)
        live = [t for t in new_owners.decls[owner].terms if (owner, t.name) not in kept]
        if not live:
            continue
        if not (math.isfinite(lo) and math.isfinite(hi)):
            cs = [_centre(t, 0.0, 1.0) for t in live]
            lo, hi = min(cs), max(cs)
        centres = [_centre(t, lo, hi) for t in live]
        labels = linguistic_names(centres, lo, hi, variable_kind(unit, doc, lo, hi),
                                  widths=[_width(t) for t in live])
        renames[owner] = {t.name: lab for t, lab in zip(live, labels)}

    plan = Plan(system.name, kept, renames, {}, ())
    _check_mirrors(system, owners, plan)
    tune = _plan_tune(system, owners, plan)
    summary = _summary(system, owners, new_owners, plan, groups)
    return dataclasses.replace(plan, tune=tune, summary=summary)


class MirrorConflict(FzError):
    """A mirror would read a set under a name its target input does not give it:
    the merges or renames of the solution cannot be written (the values can)."""


def _check_mirrors(system: ir.System, owners: _Owners, plan: Plan) -> None:
    """A mirror reads its source's term names on other inputs: they must still agree."""
    blocks = {b.name: b for b in system.blocks if isinstance(b, ir.Block)}
    for m in system.blocks:
        if not isinstance(m, ir.Mirror) or m.source not in blocks:
            continue
        src = blocks[m.source]
        alias = {b.alias: b.target for b in src.params}
        mapping = {b.alias: b.target for b in m.mapping}
        for r in src.rules:
            for t in _walk(r.condition):
                a = alias.get(t.var, t.var)
                b = mapping.get(t.var, a)
                oa, ob = owners.var.get(a), owners.var.get(b)
                if oa == ob:
                    continue
                na, nb = plan.resolve(oa, t.term), plan.resolve(ob, t.term)
                if na != nb:
                    raise MirrorConflict(
                        f"block '{m.name}' mirrors '{src.name}' from {a} onto {b}, whose sets "
                        f"are not the same: '{t.term}' would be '{na}' on {a} but '{nb}' on "
                        f"{b}; merge and rename the sets of {oa} and {ob} alike, or give the "
                        f"inputs one domain")


def _plan_tune(system: ir.System, owners: _Owners, plan: Plan
               ) -> Dict[int, Tuple[Tuple[str, ...], ...]]:
    """For each tune line whose matches the renames or removals change: what each
    of its patterns becomes (itself, other patterns, or nothing)."""
    if system.tune is None or (not plan.kept and not plan.names):
        return {}
    index = _term_params(system, owners)
    old = [s.name for s in slots(system)]
    new_of = {n: plan.local(n, index) for n in old}
    new_names = [x for x in (new_of[n] for n in old) if x is not None]
    out: Dict[int, Tuple[Tuple[str, ...], ...]] = {}
    for li, line in enumerate(system.tune.lines):
        per: List[Tuple[str, ...]] = []
        changed = False
        emitted: set = set()
        for p in line.patterns:
            rx = pattern_regex(p)
            hits = [n for n in old if rx.match(n)]
            want = [new_of[n] for n in hits if new_of[n] is not None]
            got = [n for n in new_names if rx.match(n)]
            if want == got and (want or not hits):
                pats = [p]
            else:
                changed = True
                pats = _rewrite(p, want, index, plan, new_names) if want else []
            per.append(tuple(x for x in pats if not (x in emitted or emitted.add(x))))
        if changed:
            out[li] = tuple(per)
    lines = system.tune.lines
    if out and all(li in out and not any(out[li]) for li in range(len(lines))):
        raise FzError(f"system '{system.name}': every tune line names only merged sets")
    return out


def _rewrite(pattern: str, want: List[str], index, plan: Plan, new_names: List[str]
             ) -> List[str]:
    """Patterns that match exactly `want` in the new system (in its order)."""
    new_index = {}
    for name, (owner, term, pname) in index.items():
        nl = plan.local(name, index)
        if nl is not None:
            new_index[nl] = (owner, plan.names.get(owner, {}).get(term, term), pname)
    comps = pattern.split(".")
    last = comps[-1] if len(comps) == 3 and "**" not in comps else None
    out: List[str] = []
    wanted = set(want)
    done = set()
    for n in want:
        if n in done:
            continue
        if n not in new_index:  # not a term parameter: named as it is
            cands = [n]
        else:
            owner, term, _ = new_index[n]
            head = f"{owner}.{term}"
            cands = ([f"{head}.{last}"] if last else []) + [f"{head}.*", n]
        for c in cands:
            hits = {x for x in new_names if pattern_regex(c).match(x)}
            if hits <= wanted and n in hits:
                out.append(c)
                done |= hits
                break
        else:  # pragma: no cover - a literal name always matches itself alone
            raise FzError(f"cannot rewrite the tune pattern '{pattern}' for the renamed sets")
    return out


def _wrap(head: str, items: Sequence[str]) -> List[str]:
    lines, cur = [], head
    for k, it in enumerate(items):
        piece = it + ("," if k < len(items) - 1 else "")
        if cur != head and len(cur) + 1 + len(piece) > WRAP - 2:
            lines.append(cur)
            cur = "  " + piece
        else:
            cur = f"{cur} {piece}" if cur else piece
    lines.append(cur)
    return lines


def _summary(system, owners: _Owners, new_owners: _Owners, plan: Plan, groups) -> Tuple[str, ...]:
    out: List[str] = []
    for owner, d in new_owners.decls.items():
        if owner not in groups and owner not in plan.names:
            continue
        merged_into: Dict[str, List[str]] = {}
        for (o, t), k in plan.kept.items():
            if o == owner:
                merged_into.setdefault(k, []).append(t)
        order = {t.name: i for i, t in enumerate(d.terms)}
        live = [t for t in d.terms if (owner, t.name) not in plan.kept]
        if owner in plan.names:
            _, _, lo, hi = owners.info(owner)
            if not (math.isfinite(lo) and math.isfinite(hi)):
                lo, hi = 0.0, 1.0
            live.sort(key=lambda t: (_centre(t, lo, hi), _width(t), order[t.name]))
        items = []
        for t in live:
            olds = [t.name] + sorted(merged_into.get(t.name, []), key=order.__getitem__)
            new = plan.resolve(owner, t.name)
            if olds == [new]:
                continue
            items.append(f"{new} = {' + '.join(olds)}")
        if items:
            out.extend(_wrap(f"sets {owner}:", items))
    return tuple(out)


# ================================================================ IR


def _rename_terms(d, owner: str, plan: Plan):
    terms = tuple(dataclasses.replace(t, name=plan.resolve(owner, t.name)) for t in d.terms
                  if (owner, t.name) not in plan.kept)
    return dataclasses.replace(d, terms=terms)


def _rename_expr(e, owner_of):
    if isinstance(e, ir.Is):
        return dataclasses.replace(e, term=owner_of(e))
    if isinstance(e, ir.Paren):
        return dataclasses.replace(e, inner=_rename_expr(e.inner, owner_of))
    if isinstance(e, ir.Not):
        return dataclasses.replace(e, operand=_rename_expr(e.operand, owner_of))
    if isinstance(e, (ir.And, ir.Or)):
        return dataclasses.replace(e, operands=tuple(_rename_expr(o, owner_of) for o in e.operands))
    return e


def solution_system(module, system_name: str, values: Mapping[str, float],
                    merged: Sequence[Sequence[Tuple[str, str]]], relabel: str = "merged"
                    ) -> ir.System:
    """The solution as IR: what the text `write_solution` returns parses to."""
    plan = plan_solution(module, system_name, values, merged, relabel)
    system = module.system(system_name)
    owners = _Owners(system)
    s = apply(system, _system_values(module, system.name, values))

    def rule(r: ir.Rule, alias):
        def term(t):
            return plan.resolve(owners.var.get(alias.get(t.var, t.var)), t.term)
        cons = tuple(dataclasses.replace(c, term=plan.resolve(owners.var.get(c.output), c.term))
                     if isinstance(c, ir.IsTerm) else c for c in r.consequents)
        return dataclasses.replace(r, condition=_rename_expr(r.condition, term), consequents=cons)

    body = []
    for item in s.body:
        if isinstance(item, (ir.Domain, ir.Output)):
            item = _rename_terms(item, item.name, plan)
        elif isinstance(item, ir.Input) and not item.domain:
            item = _rename_terms(item, item.names[0], plan)
        elif isinstance(item, ir.Let):
            if item.name in owners.decls:
                item = _rename_terms(item, item.name, plan)
            item = dataclasses.replace(item, expr=_rename_expr(
                item.expr, lambda t: plan.resolve(owners.var.get(t.var), t.term)))
        elif isinstance(item, ir.Rule):
            item = rule(item, {})
        elif isinstance(item, ir.Block):
            alias = {b.alias: b.target for b in item.params}
            item = dataclasses.replace(item, rules=tuple(rule(r, alias) for r in item.rules))
        elif isinstance(item, ir.Tune) and plan.tune:
            lines = []
            for i, line in enumerate(item.lines):
                if i in plan.tune:
                    pats = tuple(p for g in plan.tune[i] for p in g)
                    if not pats:
                        continue
                    line = dataclasses.replace(line, patterns=pats)
                lines.append(line)
            item = dataclasses.replace(item, lines=tuple(lines))
        body.append(item)
    return dataclasses.replace(s, body=tuple(body))


# ================================================================ header


def _clean(value) -> str:
    v = " ".join(str(value).split())
    if v and (os.path.isabs(v) or re.match(r"[A-Za-z]:[\\/]", v)):
        v = re.split(r"[\\/]", v)[-1]
    return v


def header_block(header: Mapping[str, str], summary: Sequence[str] = ()) -> str:
    """The header comment (ending in a newline): `# key: value` lines in a fixed order."""
    items = dict(header)
    keys = [k for k in HEADER_ORDER if k in items] + [k for k in items if k not in HEADER_ORDER]
    if "fzc" not in items:
        items["fzc"] = __version__
        keys.append("fzc")
    lines = [HEADER_BEGIN]
    for k in keys:
        key = _clean(k).replace(":", "")
        if not key:
            continue
        lines.extend(_wrap(f"{key}:", [_clean(items[k])]) if items[k] != "" else [f"{key}:"])
    lines = [lines[0]] + [("# " + x).rstrip() for x in lines[1:]]
    lines += [("# " + x).rstrip() for x in summary]
    lines.append(HEADER_END)
    return "\n".join(lines) + "\n"


def split_header(text: str) -> int:
    """The offset where the text after an earlier fzc-tune header (and its blank lines) starts.

    0 when the text does not start with one (a begin line without its end
    line, or with other lines than comments inside, is not a header).
    """
    if not text.startswith(HEADER_BEGIN):
        return 0
    pos = 0
    while pos < len(text):
        nl = text.find("\n", pos)
        end = len(text) if nl < 0 else nl + 1
        line = text[pos:end].rstrip("\r\n")
        if not line.startswith("#"):
            return 0
        pos = end
        if line.rstrip() == HEADER_END:
            while pos < len(text):
                nl = text.find("\n", pos)
                end = len(text) if nl < 0 else nl + 1
                if text[pos:end].strip():
                    break
                pos = end
            return pos
    return 0


# ================================================================ text


def _mask_comments(s: str) -> str:
    """s with each comment blanked out (offsets kept); tune lines hold no strings."""
    return re.sub(r"#[^\n]*", lambda m: " " * len(m.group(0)), s)


def _line_region(text: str, start: int, code_end: int) -> Tuple[int, int]:
    """Whole lines from the one holding `start` to the one holding `code_end`, newline included."""
    a = text.rfind("\n", 0, start) + 1
    nl = text.find("\n", code_end)
    return a, (len(text) if nl < 0 else nl + 1)


def _term_code_end(text: str, t: ir.Term) -> int:
    pos = t.args[-1].span.end if t.args else t.kind_span.end
    masked = _mask_comments(text[pos:t.span.end])
    k = masked.find(")")
    return pos + (k + 1 if k >= 0 else 0)


_PAT = re.compile(r"[A-Za-z0-9_*`]+(?:\.[A-Za-z0-9_*`]+)*")


def _tune_tokens(text: str, line: ir.TuneLine) -> Tuple[List[Tuple[int, int]], int]:
    """Source spans of a tune line's patterns, and the end of its code."""
    s0 = line.span.start
    masked = _mask_comments(text[s0:line.span.end])
    toks = [(m.start() + s0, m.end() + s0, m.group(0)) for m in _PAT.finditer(masked)]
    code_end = max((e for _, e, _ in toks), default=s0)
    close = masked.rfind("]")
    if close >= 0:
        code_end = max(code_end, s0 + close + 1)
    if line.fixed:
        toks = toks[1:]
    spans = []
    for p, (a, b, raw) in zip(line.patterns, toks):
        if raw.replace("`", "") != p:
            raise FzError(f"cannot find the tune pattern '{p}' in its line")
        spans.append((a, b))
    if len(spans) != len(line.patterns):
        raise FzError("cannot find a tune line's patterns in the text")
    return spans, code_end


def _tune_edits(text: str, system: ir.System, plan: Plan) -> List[Tuple[int, int, str]]:
    """Text edits of the tune lines the plan changes (separators and comments kept)."""
    edits: List[Tuple[int, int, str]] = []
    for li, per in sorted(plan.tune.items()):
        line = system.tune.lines[li]
        spans, code_end = _tune_tokens(text, line)
        kept = [i for i, g in enumerate(per) if g]
        if not kept:
            edits.append((*_line_region(text, line.span.start, code_end), ""))
            continue
        out = ""
        for j, i in enumerate(kept):
            if j:
                out += text[spans[i - 1][1]:spans[i][0]] if i - 1 == kept[j - 1] else ", "
            out += ", ".join(per[i])
        edits.append((spans[0][0], spans[-1][1], out))
    return edits


def _same_num(a: float, b: float) -> bool:
    if math.isnan(a) and math.isnan(b):
        return True
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


def _apply_edits(text: str, edits: List[Tuple[int, int, str]]) -> str:
    out, pos = [], 0
    for start, end, new in sorted(edits, key=lambda e: (e[0], e[1])):
        if start < pos:
            raise FzError("overlapping write-back edits")
        out.append(text[pos:start])
        out.append(new)
        pos = end
    out.append(text[pos:])
    return "".join(out)


def _text_edits(module, system: ir.System, values: Mapping[str, float], plan: Plan
                ) -> List[Tuple[int, int, str]]:
    text = module.text
    owners = _Owners(system)
    edits: List[Tuple[int, int, str]] = []
    gone: List[Tuple[int, int]] = []
    for owner, d in owners.decls.items():
        for t in d.terms:
            if (owner, t.name) in plan.kept:
                a, b = _line_region(text, t.span.start, _term_code_end(text, t))
                gone.append((a, b))
                edits.append((a, b, ""))
            else:
                new = plan.resolve(owner, t.name)
                if new != t.name:
                    edits.append((t.name_span.start, t.name_span.end, format_name(new)))
    for node, owner in _refs(system, owners):
        new = plan.resolve(owner, node.term)
        if new != node.term:
            edits.append((node.term_span.start, node.term_span.end, format_name(new)))
    edits += _tune_edits(text, system, plan)
    table = module.table()
    for k, v in values.items():
        num = table.params[table.index(k)].num
        v = float(v)
        if _same_num(num.value, v):
            continue
        if num.span is None:
            raise FzError(f"cannot write back '{k}': it has no place in the source")
        if any(a <= num.span.start < b for a, b in gone):
            continue
        edits.append((num.span.start, num.span.end, number_text(num, v)))
    return edits


def _verify(module, new_text: str, system_name: str, values: Mapping[str, float],
            plan: Plan) -> None:
    """The new text loads, and its parameters are the old ones, renamed, with the values."""
    from ..module import Module

    new = Module(new_text, module.path)
    system = module.system(system_name)
    index = _term_params(system, _Owners(system))
    got = {p.name: p for p in new.table()}
    want = {}
    for p in module.table():
        name = p.name
        if p.system == system.name:
            local = plan.local(p.local, index)
            if local is None:
                continue
            name = f"{p.system}.{local}"
        want[name] = (p, float(values.get(p.name, p.value)))
    problems = sorted(set(got) ^ set(want))
    for name in sorted(set(got) & set(want)):
        p, v = want[name]
        q = got[name]
        bounds = p.bounds if p.tunable else (v, v)
        if q.tunable != p.tunable or not _same_num(q.value, v) or tuple(q.bounds) != tuple(bounds):
            problems.append(name)
    if problems:
        raise FzError(f"internal error: the written solution's parameters differ from the "
                      f"solution's: {', '.join(problems[:5])}")


def write_solution(module, system_name: str, values: Mapping[str, float],
                   merged: Sequence[Sequence[Tuple[str, str]]] = (),
                   header: Optional[Mapping[str, str]] = None, *, relabel: str = "merged") -> str:
    """The source text with the solution written in (see the module docstring).

    module: the loaded rule file; system_name: the tuned system; values: full
    parameter names -> values (any system of the file); merged: groups of
    (owner, term) made one by the tuner; header: key -> value lines for the
    provenance comment (None: no header, an earlier one is kept); relabel:
    "merged" (rename the sets of owners with a merge), "all" or "none".
    Deterministic: the same arguments give the same text, byte for byte.
    """
    system = module.system(system_name)
    plan = plan_solution(module, system.name, values, merged, relabel)
    edits = _text_edits(module, system, values, plan)
    if header is not None:
        h = dict(header)
        if "source" not in h and not module.path.startswith("<"):
            h["source"] = module.path
        edits.append((0, split_header(module.text), header_block(h, plan.summary) + "\n"))
    if module.text.count("\r\n") * 2 > module.text.count("\n"):  # a CRLF file stays one
        edits = [(a, b, re.sub(r"(?<!\r)\n", "\r\n", t)) for a, b, t in edits]
    new_text = _apply_edits(module.text, edits)
    _verify(module, new_text, system.name, values, plan)
    return new_text
