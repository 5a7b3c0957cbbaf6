"""The parameter table: every number of a system that the tuner could change.

Names are stable and dotted (docs/semantics.md, "Parameters"): term
parameters `OWNER.TERM.PARAM`, consequents `rule.LABEL.OUTPUT[.X]`, weights
`rule.LABEL.weight`, each prefixed by the system's name in the table. The
`tune` section decides which are tunable and within what bounds. Mirrors own
no parameters: their rules read the source block's slots.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from typing import Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import ir
from . import terms as term_kinds
from .errors import Diagnostic, FzError, SourceMap


@dataclass(frozen=True)
class Slot:
    """A parameter as found in the IR, before tuning rules apply."""

    name: str  # local dotted name (no system prefix)
    num: ir.Num
    role: str  # position | width | shape | value | coef | weight
    owner: str  # the variable (or domain) the number belongs to
    range: Optional[Tuple[float, float]]  # the owner's range, if it has one
    kind: str = ""  # the term kind it is a parameter of ("" for rule numbers)


@dataclass(frozen=True)
class Param:
    """One entry of `module.parameters()`."""

    name: str  # SYSTEM.local.name
    value: float
    bounds: Tuple[float, float]  # (value, value) when fixed
    tunable: bool
    role: str
    system: str
    local: str
    num: ir.Num = dataclasses.field(compare=False, repr=False)


def rule_labels(system: ir.System) -> List[Tuple[ir.Rule, str]]:
    """Every written rule (blocks included, mirrors excluded) with its effective label."""
    out = []
    pos = 0
    for item in system.body:
        rules = (item,) if isinstance(item, ir.Rule) else item.rules if isinstance(item, ir.Block) else ()
        for r in rules:
            pos += 1
            out.append((r, r.label if r.label is not None else str(pos)))
    return out


def _range(r: Optional[ir.Range]):
    """(lo, hi), or None: no range, or one that gives no bounds (infinite, one point)."""
    if r is None or not (math.isfinite(r.lo.value) and math.isfinite(r.hi.value)) \
            or r.lo.value >= r.hi.value:
        return None
    return (r.lo.value, r.hi.value)


def slots(system: ir.System) -> List[Slot]:
    """All parameter slots of a system, in source order."""
    out: List[Slot] = []
    domains = {d.name: d for d in system.domains}

    def add_terms(owner, rng, tlist):
        for t in tlist:
            kind = term_kinds.get(t.kind)
            if kind is None or not kind.arity_ok(len(t.args)):
                names = [f"p{i + 1}" for i in range(len(t.args))]
                roles = ["shape"] * len(t.args)
            else:
                names = kind.param_names(len(t.args))
                roles = kind.param_roles(len(t.args))
            for pname, role, num in zip(names, roles, t.args):
                out.append(Slot(f"{owner}.{t.name}.{pname}", num, role, owner, rng, t.kind))

    labels = {id(r): lab for r, lab in rule_labels(system)}
    out_ranges = {o.name: _range(o.range) for o in system.outputs}

    def add_rule(r: ir.Rule):
        lab = labels[id(r)]
        for c in r.consequents:
            if isinstance(c, ir.Assign):
                rng = out_ranges.get(c.output)
                for lt in c.terms:
                    if lt.var is None:
                        out.append(Slot(f"rule.{lab}.{c.output}", lt.coef, "value", c.output, rng))
                    else:
                        out.append(Slot(f"rule.{lab}.{c.output}.{lt.var}", lt.coef, "coef",
                                        c.output, None))
        if r.weight is not None:
            out.append(Slot(f"rule.{lab}.weight", r.weight, "weight", "rule", (0.0, 1.0)))

    for item in system.body:
        if isinstance(item, ir.Domain):
            add_terms(item.name, _range(item.range), item.terms)
        elif isinstance(item, ir.Input):
            rng = _range(item.range)
            if rng is None and item.domain in domains:
                rng = _range(domains[item.domain].range)
            add_terms(item.names[0], rng, item.terms)
        elif isinstance(item, ir.Let):
            rng = _range(item.range)
            if rng is None and item.domain in domains:
                rng = _range(domains[item.domain].range)
            add_terms(item.name, rng, item.terms)
        elif isinstance(item, ir.Output):
            add_terms(item.name, _range(item.range), item.terms)
        elif isinstance(item, ir.Rule):
            add_rule(item)
        elif isinstance(item, ir.Block):
            for r in item.rules:
                add_rule(r)
    return out


def ordered_groups(system: ir.System) -> List[Tuple[str, ...]]:
    """The local parameter names of each term of a kind whose points are in order
    (terms.ORDERED), in order."""
    groups: Dict[str, List[str]] = {}
    for sl in slots(system):
        if sl.kind in term_kinds.ORDERED:
            groups.setdefault(sl.name.rsplit(".", 1)[0], []).append(sl.name)
    return [tuple(g) for g in groups.values()]


def names(system: ir.System) -> List[Slot]:
    """Alias of `slots` for the checker and the diff."""
    return slots(system)


# ---------------------------------------------------------------- tune


class _Pattern:
    """A dotted glob: `*` matches within one component, `**` any number of them."""

    def __init__(self, pattern: str):
        self.comps = [c if c == "**" else re.compile(
            "".join("[^.]*" if ch == "*" else re.escape(ch) for ch in c) + r"\Z")
            for c in pattern.split(".")]

    def match(self, name: str) -> bool:
        parts = name.split(".")
        n, m = len(self.comps), len(parts)
        # ok[i][j]: comps[i:] match parts[j:] (dynamic programming, no backtracking)
        ok = [[False] * (m + 1) for _ in range(n + 1)]
        ok[n][m] = True
        for i in range(n - 1, -1, -1):
            c = self.comps[i]
            for j in range(m, -1, -1):
                if c == "**":
                    ok[i][j] = ok[i + 1][j] or (j < m and ok[i][j + 1])
                else:
                    ok[i][j] = j < m and bool(c.match(parts[j])) and ok[i + 1][j + 1]
        return ok[0][0]


def pattern_regex(pattern: str) -> _Pattern:
    return _Pattern(pattern)


def _default_bounds(slot: Slot) -> Optional[Tuple[float, float]]:
    if slot.role == "position" and slot.range:
        return slot.range
    if slot.role == "width" and slot.range:
        w = slot.range[1] - slot.range[0]
        return (0.01 * w, w)
    if slot.role == "value" and slot.range:
        return slot.range
    if slot.role in ("weight", "degree"):
        return (0.0, 1.0)
    return None


def _bounds_for(slot: Slot, line: ir.TuneLine, smap: SourceMap, errors: list):
    b = line.bounds
    if b is None:
        got = _default_bounds(slot)
        if got is None:
            errors.append(smap.diag(
                f"'{slot.name}' has no default bounds ({slot.role}): write `in [lo, hi]`",
                line.span))
        return got
    if b == "range":
        if slot.role == "width" and slot.range:
            return _default_bounds(slot)
        if slot.range and slot.role in ("position", "value"):
            return slot.range
        errors.append(smap.diag(f"'{slot.name}' has no range to take bounds from", line.span))
        return None
    lo_b, hi_b = b
    vals = []
    for bd in (lo_b, hi_b):
        v = bd.value.value
        if bd.percent:
            if not slot.range or slot.role not in ("position", "width"):
                errors.append(smap.diag(
                    f"a percentage bound needs a position or width with a range; "
                    f"'{slot.name}' is a {slot.role}", bd.value.span))
                return None
            w = slot.range[1] - slot.range[0]
            v = (slot.range[0] if slot.role == "position" else 0.0) + v / 100.0 * w
        vals.append(v)
    return (vals[0], vals[1])


def resolve(system: ir.System, smap: Optional[SourceMap] = None
            ) -> Tuple[List[Param], List[Diagnostic]]:
    """Apply the tune section to the system's slots: (params, errors)."""
    smap = smap or SourceMap("", "<string>")
    sl = slots(system)
    errors: List[Diagnostic] = []
    final: Dict[int, ir.TuneLine] = {}  # each parameter's last matching line
    tune = system.tune
    if tune is not None:
        for line in tune.lines:
            if line.bounds not in (None, "range") and not any(b.percent for b in line.bounds):
                lo, hi = line.bounds[0].value.value, line.bounds[1].value.value
                if not lo < hi:
                    errors.append(smap.diag(f"empty bounds [{lo:g}, {hi:g}]", line.span))
                    continue
            for pat in line.patterns:
                rx = pattern_regex(pat)
                hits = [i for i, s in enumerate(sl) if rx.match(s.name)]
                if not hits:
                    from .errors import did_you_mean
                    errors.append(smap.diag(f"tune pattern '{pat}' matches no parameter",
                                            line.span, hint=did_you_mean(pat, [s.name for s in sl])))
                for i in hits:
                    final[i] = line
    chosen: Dict[int, Optional[Tuple[float, float]]] = {
        i: _bounds_for(sl[i], line, smap, errors) for i, line in sorted(final.items())
        if not line.fixed}
    params = []
    for i, s in enumerate(sl):
        v = s.num.value
        if i in chosen and chosen[i] is not None:
            lo, hi = chosen[i]
            if not lo < hi:
                errors.append(smap.diag(f"empty bounds [{lo:g}, {hi:g}] for '{s.name}'",
                                        s.num.span))
            elif not (lo <= v <= hi):
                errors.append(smap.diag(
                    f"bounds [{lo:g}, {hi:g}] exclude the value {v:g} of "
                    f"{system.name}.{s.name}", s.num.span))
            params.append(Param(f"{system.name}.{s.name}", v, (lo, hi), True, s.role,
                                system.name, s.name, s.num))
        else:
            params.append(Param(f"{system.name}.{s.name}", v, (v, v), False, s.role,
                                system.name, s.name, s.num))
    return params, errors


class ParamTable:
    """The parameters of one or more systems, flattened to vectors and back."""

    def __init__(self, params: Sequence[Param]):
        self.params: Tuple[Param, ...] = tuple(params)
        self._index = {p.name: i for i, p in enumerate(self.params)}

    @classmethod
    def of(cls, systems: Iterable[ir.System], smap: Optional[SourceMap] = None) -> "ParamTable":
        out, errs = [], []
        for s in systems:
            p, e = resolve(s, smap)
            out += p
            errs += e
        if errs:
            raise FzError(errs)
        return cls(out)

    def __len__(self):
        return len(self.params)

    def __iter__(self):
        return iter(self.params)

    def index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            from .errors import did_you_mean
            raise FzError(Diagnostic(f"no parameter named '{name}'",
                                     hint=did_you_mean(name, self._index)))

    @property
    def names(self) -> List[str]:
        return [p.name for p in self.params]

    def vector(self) -> np.ndarray:
        return np.array([p.value for p in self.params], dtype=float)

    @property
    def tunable(self) -> np.ndarray:
        return np.array([p.tunable for p in self.params], dtype=bool)

    def bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        lo = np.array([p.bounds[0] for p in self.params], dtype=float)
        hi = np.array([p.bounds[1] for p in self.params], dtype=float)
        return lo, hi

    def to_dict(self, vector) -> Dict[str, float]:
        v = np.asarray(vector, dtype=float)
        if v.shape != (len(self.params),):
            raise FzError(f"expected a vector of {len(self.params)} parameters, got shape {v.shape}")
        return {p.name: float(x) for p, x in zip(self.params, v)}

    def from_dict(self, values: Mapping[str, float]) -> np.ndarray:
        v = self.vector()
        for k, x in values.items():
            v[self.index(k)] = float(x)
        return v


# ---------------------------------------------------------------- substitution


def _replace(node, table: Dict[int, float]):
    if isinstance(node, ir.Num):
        if id(node) in table:
            return dataclasses.replace(node, value=table[id(node)])
        return node
    if isinstance(node, tuple):
        new = tuple(_replace(x, table) for x in node)
        return node if all(a is b for a, b in zip(new, node)) else new
    if dataclasses.is_dataclass(node) and not isinstance(node, type):
        changes = {}
        for f in dataclasses.fields(node):
            if not f.compare:
                continue
            old = getattr(node, f.name)
            new = _replace(old, table)
            if new is not old:
                changes[f.name] = new
        return dataclasses.replace(node, **changes) if changes else node
    return node


def apply(system: ir.System, values: Mapping[str, float]) -> ir.System:
    """A copy of `system` with the named parameters (local or full names) set."""
    by_local = {s.name: s for s in slots(system)}
    table: Dict[int, float] = {}
    for k, v in values.items():
        local = k[len(system.name) + 1:] if k.startswith(system.name + ".") else k
        if local not in by_local:
            from .errors import did_you_mean
            raise FzError(Diagnostic(f"system '{system.name}' has no parameter '{k}'",
                                     hint=did_you_mean(local, by_local)))
        table[id(by_local[local].num)] = float(v)
    return _replace(system, table)
