"""Checks on `expect` lines and the `tune` section (see fzc/check.py).

Parameter names, roles, default bounds and bounds arithmetic come from
fzc/params.py, so the checker accepts exactly what the tuner will use.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import Dict, List, Optional, Tuple

from . import ir, params
from .check import Ctx, Scope, fmt, quote_list
from .errors import did_you_mean

_PATTERN = re.compile(r"[A-Za-z0-9_*`]+(?:\.[A-Za-z0-9_*`]+)*")


def _g(v: float) -> str:
    return f"{v:.6g}"


# ---------------------------------------------------------------- expect


def check_expects(ctx: Ctx, scope: Scope) -> None:
    for e in scope.system.expects:
        check_expect(ctx, scope, e)


def _given_spans(ctx: Ctx, e: ir.Expect) -> List[Optional[ir.Span]]:
    """The span of each given input's name: the last name written before its value."""
    out = []
    names = ctx.names_in(e.span)
    for _, num in e.inputs:
        before = [sp for n, sp in names if num.span is not None and sp.end <= num.span.start
                  and n not in ("nan", "inf")]
        out.append(before[-1] if before else e.span)
    return out


def check_expect(ctx: Ctx, scope: Scope, e: ir.Expect) -> None:
    """Every real input given once; checks on existing outputs, each with the right kind of test."""
    given: Dict[str, ir.Num] = {}
    for (name, num), sp in zip(e.inputs, _given_spans(ctx, e)):
        s = scope.syms.get(name)
        if name in given:
            ctx.error(f"'{name}' is given twice", sp)
        elif s is None:
            ctx.error(f"undefined input '{name}'", sp, hint=did_you_mean(name, scope.inputs))
        elif s.kind == "derived":
            ctx.error(f"'{name}' is a derived input; an expectation gives only the inputs", sp,
                      hint="it is computed from them")
        elif s.kind == "output":
            ctx.error(f"'{name}' is an output; its check goes after '->'", sp)
        elif s.kind != "input":
            ctx.error(f"'{name}' is {s.what}, not an input", sp)
        given.setdefault(name, num)
    missing = [n for n in scope.inputs if n not in given]
    if missing:
        what = "input" if len(missing) == 1 else "inputs"
        ctx.error(f"this expectation does not give {what} {quote_list(missing)}",
                  ctx.head(e.span, len("expect")), hint="every input must be given a value")
    for c in e.checks:
        _check_check(ctx, scope, c)


def _check_check(ctx: Ctx, scope: Scope, c: ir.Check) -> None:
    names = ctx.names_in(c.span)
    out_sp = names[0][1] if names else c.span
    s = scope.syms.get(c.output)
    if s is None:
        ctx.error(f"undefined output '{c.output}'", out_sp, hint=did_you_mean(c.output, scope.outputs))
        return
    if s.kind != "output":
        ctx.error(f"'{c.output}' is {s.what}, not an output", out_sp,
                  hint="an expectation gives inputs before '->' and checks outputs after it")
        return
    o = scope.outputs[c.output]
    if c.op == "is":
        label_sp = names[-1][1] if len(names) > 1 else c.span
        if not o.classes:
            ctx.error(f"'{c.output}' is a numeric output; check it with '~' or 'in'", out_sp)
        elif c.label not in o.classes:
            ctx.error(f"'{c.output}' has no class '{c.label}'", label_sp,
                      hint=did_you_mean(c.label, o.classes) or f"its classes are {quote_list(o.classes)}")
        return
    if o.classes:
        ctx.error(f"'{c.output}' is a classification output; check it with 'is LABEL'", out_sp)
        return
    if c.op == "~":
        if c.tol is not None and not (c.tol.value >= 0):
            ctx.error(f"a tolerance must be a number >= 0, not {fmt(c.tol)}", c.tol.span)
    elif c.op == "in" and c.value is not None and c.tol is not None:
        lo, hi = c.value, c.tol
        bad = [n for n in (lo, hi) if math.isnan(n.value)]
        if bad:
            ctx.error("an interval's ends must be numbers, not nan", bad[0].span)
        elif lo.value > hi.value:
            sp = ctx.at(lo.span.start, hi.span.end) if lo.span and hi.span else lo.span
            ctx.error(f"empty interval [{fmt(lo)}, {fmt(hi)}]: the low end is above the high end",
                      sp)


# ---------------------------------------------------------------- tune


def match(pattern: str, name: str) -> bool:
    """A dotted glob (`*` within one component, `**` any number of components); memoised, so
    even many `**` stay linear. Same meaning as fzc/params.py's patterns."""
    pc, nc = tuple(pattern.split(".")), tuple(name.split("."))

    @lru_cache(maxsize=None)
    def m(i: int, j: int) -> bool:
        if i == len(pc):
            return j == len(nc)
        if pc[i] == "**":
            return any(m(i + 1, k) for k in range(j, len(nc) + 1))
        return j < len(nc) and _component(pc[i]).fullmatch(nc[j]) is not None and m(i + 1, j + 1)

    return m(0, 0)


@lru_cache(maxsize=1024)
def _component(c: str):
    return re.compile("".join("[^.]*" if ch == "*" else re.escape(ch) for ch in c))


def _pattern_hint(pattern: str, names: List[str]) -> Optional[str]:
    """Did you mean: the parameter names re-shaped like the pattern (its globbed
    components kept as written, or widened to `*`), else a parameter's own name; only
    a suggestion other than the pattern itself that matches a parameter."""
    pc = pattern.split(".")
    shaped = set()
    for n in names:
        nc = n.split(".")
        if len(nc) == len(pc) and "**" not in pc:
            shaped.add(".".join(p if "*" in p else x for p, x in zip(pc, nc)))
            shaped.add(".".join("*" if "*" in p else x for p, x in zip(pc, nc)))
    shaped = {s for s in shaped if s != pattern and any(match(s, n) for n in names)}
    return did_you_mean(pattern, shaped) or did_you_mean(pattern,
                                                         [n for n in names if n != pattern])


def _pattern_spans(ctx: Ctx, line: ir.TuneLine) -> List[Optional[ir.Span]]:
    if line.span is None:
        return [None] * len(line.patterns)
    toks = [m for m in _PATTERN.finditer(ctx.text, line.span.start, line.span.end)]
    if line.fixed and toks and toks[0].group() == "fix":
        toks = toks[1:]
    spans = [ctx.at(m.start(), m.end()) for m in toks[:len(line.patterns)]]
    return spans + [line.span] * (len(line.patterns) - len(spans))


def check_tune(ctx: Ctx, scope: Scope) -> None:
    """The tune section: well-formed bounds, patterns that match, and every tuned parameter
    with bounds that contain its value."""
    tunes = [t for t in scope.system.body if isinstance(t, ir.Tune)]
    for t in tunes[1:]:
        ctx.error(f"a system has one tune section (the first is on line "
                  f"{tunes[0].span.line if tunes[0].span else '?'})", ctx.head(t.span, 4))
    slots = params.names(scope.system)
    _check_collisions(ctx, scope, slots)
    if not tunes:
        return
    local = [s.name for s in slots]
    chosen: Dict[int, ir.TuneLine] = {}
    for line in tunes[0].lines:
        ok = _check_line_bounds(ctx, line)
        for pat, sp in zip(line.patterns, _pattern_spans(ctx, line)):
            hits = [i for i, n in enumerate(local) if match(pat, n)]
            if not hits:
                ctx.error(f"no parameter matches '{pat}'", sp, hint=_pattern_hint(pat, local))
            for i in hits:
                if line.fixed or not ok:
                    chosen.pop(i, None)
                else:
                    chosen[i] = line
    _check_chosen(ctx, scope, slots, chosen)


def _check_line_bounds(ctx: Ctx, line: ir.TuneLine) -> bool:
    """The bounds as written: none on `fix`, numbers, both or neither percentages, lo < hi."""
    sp = line.span
    if line.fixed:
        if line.bounds is not None:
            ctx.error("a fixed parameter takes no bounds", sp,
                      hint="write 'fix PATTERN' alone")
        return True
    b = line.bounds
    if b is None or b == "range":
        return True
    lo, hi = b
    for x in (lo, hi):
        if not math.isfinite(x.value.value):
            ctx.error(f"a bound must be a finite number, not {fmt(x.value)}", x.value.span)
            return False
    if lo.percent != hi.percent:
        ctx.error("give both bounds as percentages, or neither", (hi if hi.percent else lo).value.span)
        return False
    if not lo.percent and line.of_range:
        ctx.error("'of range' goes with percentages: [a%, b%] of range", lo.value.span)
        return False
    if lo.value.value >= hi.value.value:
        pct = "%" if lo.percent else ""
        ctx.error(f"empty bounds [{fmt(lo.value)}{pct}, {fmt(hi.value)}{pct}]: the low bound "
                  "must be below the high one", lo.value.span)
        return False
    return True


def _bounds(slot, line: ir.TuneLine) -> Tuple[Optional[Tuple[float, float]], Optional[str]]:
    """(lo, hi) for a tuned slot under `line`, or (None, why not); as fzc/params.py computes them."""
    b = line.bounds
    if b is None:
        got = params._default_bounds(slot)
        return (got, None) if got else (None, "default")
    if b == "range":
        if slot.role == "width" and slot.range:
            return params._default_bounds(slot), None
        if slot.range and slot.role in ("position", "value"):
            return slot.range, None
        return None, "range"
    vals = []
    for bd in b:
        v = bd.value.value
        if bd.percent:
            if not slot.range or slot.role not in ("position", "width"):
                return None, "percent"
            w = slot.range[1] - slot.range[0]
            v = (slot.range[0] if slot.role == "position" else 0.0) + v / 100.0 * w
        vals.append(v)
    return (vals[0], vals[1]), None


_WHY = {
    "default": "{n} (a {role}){more} {has} no default bounds; give them: 'in [lo, hi]'",
    "range": "{n} (a {role}){more} {has} no range to take bounds from; give them: 'in [lo, hi]'",
    "percent": "percentage bounds apply to positions and widths of a variable with a range, "
               "not to {n} (a {role}){more}",
}


def _check_chosen(ctx: Ctx, scope: Scope, slots, chosen: Dict[int, ir.TuneLine]) -> None:
    """For each tuned slot: bounds exist (one error per line and reason) and hold its value."""
    system = scope.system.name
    failed: Dict[Tuple[int, str], List[str]] = {}
    lines: Dict[int, ir.TuneLine] = {}
    for i in sorted(chosen):
        slot, line = slots[i], chosen[i]
        full = f"{system}.{slot.name}"
        got, why = _bounds(slot, line)
        if got is None:
            failed.setdefault((id(line), why), []).append(i)
            lines[id(line)] = line
            continue
        lo, hi = got
        v = slot.num.value
        where = f" (set on line {line.span.line})" if line.span else ""
        if not lo < hi:
            ctx.error(f"the bounds of {full} are empty: [{_g(lo)}, {_g(hi)}]",
                      _pat_span(ctx, line, slot.name))
        elif not (lo <= v <= hi):
            ctx.error(f"bounds [{_g(lo)}, {_g(hi)}] exclude the value {fmt(slot.num)} of {full}",
                      slot.num.span, hint=f"the bounds come from the tune section{where}")
    for (lid, why), idx in failed.items():
        line = lines[lid]
        first = slots[idx[0]]
        more = f" and {len(idx) - 1} more" if len(idx) > 1 else ""
        msg = _WHY[why].format(n=f"{system}.{first.name}", role=first.role, more=more,
                               has="have" if more else "has")
        ctx.error(msg, _pat_span(ctx, line, first.name))


def _pat_span(ctx: Ctx, line: ir.TuneLine, name: str) -> Optional[ir.Span]:
    """The span of the first pattern of `line` that matches parameter `name`."""
    for pat, sp in zip(line.patterns, _pattern_spans(ctx, line)):
        if match(pat, name):
            return sp
    return _pattern_spans(ctx, line)[0] if line.patterns else line.span


def _check_collisions(ctx: Ctx, scope: Scope, slots) -> None:
    """Two parameters of different sorts with one name (e.g. an output named 'weight')."""
    term_nums = {id(a) for item in scope.system.body for t in getattr(item, "terms", ())
                 if isinstance(t, ir.Term) for a in t.args}
    first: Dict[str, Tuple[str, object]] = {}
    for s in slots:
        sort = ("a term parameter" if id(s.num) in term_nums else
                "a rule weight" if s.role == "weight" else "a consequent")
        old = first.get(s.name)
        if old is None:
            first[s.name] = (sort, s)
        elif old[0] != sort:
            ctx.error(f"two parameters are named '{scope.system.name}.{s.name}': {old[0]} and "
                      f"{sort}", s.num.span, hint="rename a variable, term or rule label")
