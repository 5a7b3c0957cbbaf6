"""The semantic checker: everything docs/semantics.md demands that the grammar cannot say.

`check` returns every problem it finds (errors and warnings) in source order;
`check_or_raise` raises the errors as one FzError; `load_checked` parses and checks.
This module holds the entry points, the per-system symbol table (`Scope`) and
the checks on declarations (kinds, settings, names, ranges, terms); rules and
blocks live in fzc/check_rules.py, expectations and tuning in fzc/check_tune.py.
The checker never raises anything but FzError, whatever IR the parser builds.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass
from typing import Dict, Iterable, List, Optional, Tuple

from . import ir, terms as term_kinds
from .errors import Diagnostic, FzError, SourceMap, did_you_mean

SYSTEM_KINDS = ("tsk", "mamdani", "classify")

AND_NORMS = ("product", "min", "bounded_difference", "drastic_product", "einstein_product",
             "hamacher_product", "nilpotent_min")
OR_NORMS = ("max", "probor", "bounded_sum", "drastic_sum", "einstein_sum", "hamacher_sum",
            "nilpotent_max", "normalized_sum", "unbounded_sum")
DEFUZZIFIERS = {
    "tsk": ("weighted_average", "weighted_sum"),
    "mamdani": ("centroid", "bisector", "mean_of_maximum", "smallest_of_maximum",
                "largest_of_maximum"),
}
# Tsukamoto's: the points' weighted average, their weighted sum
TSUKAMOTO = ("tsukamoto", "tsukamoto_sum")
# what a system's `defuzzify:` may say: a mamdani system's may also be tsukamoto
SYSTEM_DEFUZZIFIERS = {
    "tsk": DEFUZZIFIERS["tsk"],
    "mamdani": DEFUZZIFIERS["mamdani"] + TSUKAMOTO,
}
# what an output's own `defuzzify:` may say, by system kind (a mamdani system
# may hold TSK and Tsukamoto outputs: fuzzylite's hybrid engines)
OUTPUT_DEFUZZIFIERS = {
    "tsk": DEFUZZIFIERS["tsk"],
    "mamdani": SYSTEM_DEFUZZIFIERS["mamdani"] + DEFUZZIFIERS["tsk"],
}


def output_kind_of(system_kind: Optional[str], defuzzify: Optional[str]) -> Optional[str]:
    """A numeric output's kind ("tsk", "mamdani", "tsukamoto") from the system's kind
    and the defuzzifier that applies to it (its own or the system's)."""
    if system_kind not in ("tsk", "mamdani"):
        return system_kind
    if defuzzify in DEFUZZIFIERS["tsk"]:
        return "tsk"
    if defuzzify in TSUKAMOTO:
        return "tsukamoto"
    if defuzzify in DEFUZZIFIERS["mamdani"]:
        return "mamdani"
    return system_kind

# system settings: key -> (the kinds it applies to, what it means in messages)
SYSTEM_SETTINGS = {
    "and": (("tsk", "mamdani", "classify"), "'and' norm"),
    "or": (("tsk", "mamdani", "classify"), "'or' norm"),
    "defuzzify": (("tsk", "mamdani"), "defuzzifier"),
    "implication": (("mamdani",), "implication"),
    "aggregation": (("mamdani", "classify"), "aggregation"),
    "resolution": (("mamdani",), "resolution"),
    "classify": (("classify",), "classify mode"),
    "hedges": (("mamdani",), "'hedges' value"),
}
CLASSIFY_MODES = ("winner", "weighted")
# `hedges:` where a Mamdani conclusion's hedges apply: the term's membership
# (the default) or the rule's strength (fuzzylite's)
HEDGE_MEANINGS = ("membership", "strength")
YES_NO = ("yes", "no")

_NUMBER = re.compile(r"(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
_TOKEN = re.compile(r'(?P<c>#[^\n]*)|(?P<s>"(?:[^"\\\n]|\\.)*")|(?P<q>`[^`\n]+`)'
                    r"|(?P<num>(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)"
                    r"|(?P<n>[A-Za-z_][A-Za-z0-9_]*)")


def fmt(x) -> str:
    """A number as a message shows it: its source text if it has one, else short."""
    if isinstance(x, ir.Num):
        if x.raw and not x.implicit:
            return "".join(x.raw.split())
        x = x.value
    if isinstance(x, float) and x.is_integer():
        return str(int(x))
    return repr(x) if isinstance(x, float) else str(x)


def quote_list(names: Iterable[str]) -> str:
    return ", ".join(f"'{n}'" for n in names)


# ---------------------------------------------------------------- diagnostics


class Ctx:
    """Collects the diagnostics of one text; builds spans for names the IR keeps none for."""

    def __init__(self, text: str, path: str):
        self.text = text
        self.smap = SourceMap(text, path)
        self.diags: List[Diagnostic] = []

    def error(self, msg: str, span: Optional[ir.Span], hint: Optional[str] = None,
              width: Optional[int] = None) -> None:
        self.diags.append(self.smap.diag(msg, span, hint=hint, width=width))

    def warn(self, msg: str, span: Optional[ir.Span], hint: Optional[str] = None) -> None:
        self.diags.append(self.smap.diag(msg, span, severity="warning", hint=hint))

    @property
    def n_errors(self) -> int:
        return sum(1 for d in self.diags if d.severity == "error")

    def sorted(self) -> List[Diagnostic]:
        key = lambda d: (d.line if d.line else float("inf"), d.col)
        return sorted(self.diags, key=key)

    # -------------------------------------------------------- spans
    def at(self, start: int, end: int) -> ir.Span:
        """The span of text[start:end] (offsets), with lark's 1-based lines and columns."""
        t = self.text
        line = t.count("\n", 0, start) + 1
        col = start - (t.rfind("\n", 0, start) + 1) + 1
        eline = line + t.count("\n", start, end)
        ecol = end - (t.rfind("\n", 0, end) + 1) + 1
        return ir.Span(start, end, line, col, eline, ecol)

    def head(self, span: Optional[ir.Span], width: int) -> Optional[ir.Span]:
        """The first `width` characters of span (a keyword at its start)."""
        if span is None:
            return None
        return self.at(span.start, min(span.end, span.start + width))

    def names_in(self, span: Optional[ir.Span], start: Optional[int] = None
                 ) -> List[Tuple[str, ir.Span]]:
        """The names written in span (from offset start), skipping comments, text and numbers."""
        if span is None:
            return []
        out = []
        pos = span.start if start is None else max(start, span.start)
        for m in _TOKEN.finditer(self.text, pos, span.end):
            if m.group("q"):
                out.append((m.group("q")[1:-1], self.at(m.start(), m.end())))
            elif m.group("n"):
                out.append((m.group("n"), self.at(m.start(), m.end())))
        return out


# ---------------------------------------------------------------- the symbol table


@dataclass
class Sym:
    """A name in a system's one namespace (inputs, lets, outputs, domains)."""

    name: str
    kind: str  # "input" | "derived" | "condition" | "output" | "domain"
    decl: object
    span: Optional[ir.Span]
    pos: int  # index of the declaration in the system body

    @property
    def the(self) -> str:
        return "the " + self.what.split(" ", 1)[1]

    @property
    def what(self) -> str:
        return {"input": "an input", "derived": "a derived input", "condition": "a condition",
                "output": "an output", "domain": "a domain"}[self.kind]


def condition_lets(system: ir.System) -> set:
    """Names of lets that are named conditions; `let C4 = C1` is one wherever C1 is."""
    lets = system.lets
    names = {l.name for l in lets if ir.is_condition(l.expr)}
    changed = True
    while changed:
        changed = False
        for l in lets:
            e = ir.strip_parens(l.expr) if l.expr is not None else None
            if l.name not in names and isinstance(e, ir.Var) and e.name in names:
                names.add(l.name)
                changed = True
    return names


class Scope:
    """What one system declares, and what its rules use (for the unused-name warnings)."""

    def __init__(self, ctx: Ctx, system: ir.System, kind: Optional[str], order: Optional[int]):
        self.ctx = ctx
        self.system = system
        self.kind = kind
        self.order = order
        self.syms: Dict[str, Sym] = {}
        self.inputs: List[str] = []  # real inputs, declaration order
        self.input_decl: Dict[str, ir.Input] = {}
        self.lets: Dict[str, ir.Let] = {}
        self.let_pos: Dict[str, int] = {}
        self.conditions = condition_lets(system)
        self.outputs: Dict[str, ir.Output] = {}
        self.domains: Dict[str, ir.Domain] = {}
        self.bad_outputs: set = set()  # outputs whose declaration is wrong for the kind
        self.bad_terms: set = set()  # id() of terms with an error (no unused warning for them)
        # usage, filled by the rule checks
        self.used_names: set = set()
        self.used_terms: set = set()  # (id(declaration), term name)
        self.concluded: set = set()
        self.n_rules = 0
        self._collect()

    def _add(self, name: str, kind: str, decl, span, pos: int) -> bool:
        old = self.syms.get(name)
        if old is not None:
            where = f" on line {old.span.line}" if old.span else ""
            self.ctx.error(f"'{name}' is already defined as {old.what}{where}", span)
            return False
        self.syms[name] = Sym(name, kind, decl, span, pos)
        return True

    def _collect(self) -> None:
        for pos, item in enumerate(self.system.body):
            if isinstance(item, ir.Domain):
                if self._add(item.name, "domain", item, item.name_span, pos):
                    self.domains[item.name] = item
            elif isinstance(item, ir.Input):
                spans = list(item.name_spans) + [item.span] * len(item.names)
                for name, sp in zip(item.names, spans):
                    if self._add(name, "input", item, sp, pos):
                        self.inputs.append(name)
                        self.input_decl[name] = item
            elif isinstance(item, ir.Let):
                kind = "condition" if item.name in self.conditions else "derived"
                if self._add(item.name, kind, item, item.name_span, pos):
                    self.lets[item.name] = item
                    self.let_pos[item.name] = pos
            elif isinstance(item, ir.Output):
                if self._add(item.name, "output", item, item.name_span, pos):
                    self.outputs[item.name] = item

    # -------------------------------------------------------- lookups
    def kind_of(self, name: str) -> Optional[str]:
        s = self.syms.get(name)
        return s.kind if s else None

    def readable(self) -> List[str]:
        """Names a condition may test: inputs and derived inputs."""
        return [n for n, s in self.syms.items() if s.kind in ("input", "derived")]

    def term_owner(self, name: str):
        """The declaration whose terms the input or derived input `name` has (None: unknown)."""
        s = self.syms.get(name)
        if s is None or s.kind not in ("input", "derived"):
            return None
        decl = s.decl
        if decl.domain is not None:
            return self.domains.get(decl.domain)
        return decl

    def terms_of(self, name: str) -> Optional[Dict[str, ir.Term]]:
        """The terms of input/derived input `name` by name, or None when they cannot be known."""
        owner = self.term_owner(name)
        if owner is None:
            return None
        out: Dict[str, ir.Term] = {}
        for t in owner.terms:
            out.setdefault(t.name, t)
        return out

    def use_term(self, name: str, term: str) -> None:
        owner = self.term_owner(name)
        if owner is not None:
            self.used_terms.add((id(owner), term))

    def output_kind(self, name: str) -> Optional[str]:
        """"tsk", "mamdani", "tsukamoto" or "classify" for output `name`, by its
        `defuzzify:` (else the system's); None when the kind is unknown."""
        o = self.outputs.get(name)
        if o is None or self.kind is None:
            return self.kind
        if o.classes:
            return "classify"
        own = next((st.value for st in o.settings if st.key == "defuzzify"
                    and isinstance(st.value, str)), None)
        if own in OUTPUT_DEFUZZIFIERS.get(self.kind, ()):
            return output_kind_of(self.kind, own)
        return output_kind_of(self.kind, self._system_defuzzify)

    @functools.cached_property
    def _system_defuzzify(self) -> Optional[str]:
        """The system's `defuzzify:` where it is one of its kind's (read once: an output
        asks for it per rule)."""
        sys_d = next((st.value for st in self.system.settings if st.key == "defuzzify"
                      and isinstance(st.value, str)), None)
        if sys_d not in SYSTEM_DEFUZZIFIERS.get(self.kind, ()):
            sys_d = None  # reported with the system's settings
        return sys_d

    def output_terms(self, name: str) -> Dict[str, ir.Term]:
        o = self.outputs.get(name)
        out: Dict[str, ir.Term] = {}
        for t in (o.terms if o else ()):
            out.setdefault(t.name, t)
        return out


# ---------------------------------------------------------------- entry points


def check(file: ir.File, text: str, path: str = "<string>") -> List[Diagnostic]:
    """All problems in `file` (parsed from `text`), errors and warnings, in source order."""
    ctx = Ctx(text, path)
    try:
        first: Dict[str, ir.System] = {}
        for system in file.systems:
            if system.name in first:
                old = first[system.name]
                where = f" (first on line {old.name_span.line})" if old.name_span else ""
                ctx.error(f"duplicate system name '{system.name}'{where}", system.name_span)
            else:
                first[system.name] = system
            check_system(ctx, system)
    except RecursionError:
        ctx.diags.append(ctx.smap.diag("this file nests too deeply to check", line=1, col=1))
    return ctx.sorted()


def check_or_raise(file: ir.File, text: str, path: str = "<string>") -> List[Diagnostic]:
    """Check `file`: raise FzError with the errors if there are any, else return the warnings."""
    diags = check(file, text, path)
    errors = [d for d in diags if d.severity == "error"]
    if errors:
        raise FzError(errors)
    return diags


def load_checked(text: str, path: str) -> Tuple[ir.File, List[Diagnostic]]:
    """Parse and check `text`: the IR and its warnings (raises FzError on any error)."""
    from .parse import parse

    file = parse(text, path)
    return file, check_or_raise(file, text, path)


def check_system(ctx: Ctx, system: ir.System) -> None:
    """Every check on one system, declarations first, then rules, expectations and tuning."""
    from . import check_rules, check_tune

    kind, order = check_kind(ctx, system)
    scope = Scope(ctx, system, kind, order)
    check_settings(ctx, system, kind)
    check_declarations(ctx, scope)
    check_rules.check_lets(ctx, scope)
    check_rules.check_rules(ctx, scope)
    check_tune.check_expects(ctx, scope)
    check_tune.check_tune(ctx, scope)
    check_rules.warn_unused(ctx, scope)


# ---------------------------------------------------------------- kind and settings


def check_kind(ctx: Ctx, s: ir.System) -> Tuple[Optional[str], Optional[int]]:
    """`tsk 0|1`, `mamdani` or `classify`: the kind and order to check the rest against."""
    kind_span = s.kind_span
    name_sp = ctx.head(kind_span, len(s.kind))
    order_sp = None
    if kind_span is not None:
        nums = list(_NUMBER.finditer(ctx.text, kind_span.start + len(s.kind), kind_span.end))
        if nums:
            order_sp = ctx.at(nums[-1].start(), nums[-1].end())
    if s.kind not in SYSTEM_KINDS:
        ctx.error(f"unknown system kind '{s.kind}'", name_sp,
                  hint=did_you_mean(s.kind, SYSTEM_KINDS) or "a system is tsk 0, tsk 1, "
                  "mamdani or classify")
        return None, None
    if s.kind == "tsk":
        if s.order is None:
            ctx.error("a tsk system needs its order: 'tsk 0' or 'tsk 1'", name_sp)
            return "tsk", None
        if s.order not in (0, 1):
            ctx.error(f"the order of a TSK system is 0 or 1, not {s.order}", order_sp)
            return "tsk", None
        return "tsk", s.order
    if s.order is not None:
        ctx.error(f"a {s.kind} system has no order", order_sp)
    return s.kind, None


def _word(ctx: Ctx, st: ir.Setting, allowed: Tuple[str, ...], what: str) -> Optional[str]:
    """The setting's value when it is one of `allowed` words; else report it."""
    if isinstance(st.value, str) and not st.quoted:
        if st.value in allowed:
            return st.value
        ctx.error(f"unknown {what} '{st.value}'", st.value_span,
                  hint=did_you_mean(st.value, allowed) or f"one of: {', '.join(allowed)}")
        return None
    shown = f'"{st.value}"' if st.quoted else fmt(st.value)
    ctx.error(f"'{st.key}' takes a name, not {shown}", st.value_span,
              hint=f"one of: {', '.join(allowed)}")
    return None


def check_settings(ctx: Ctx, s: ir.System, kind: Optional[str]) -> None:
    """System settings: known keys, for this kind, given once, with good values."""
    seen: Dict[str, ir.Setting] = {}
    for st in s.settings:
        spec = SYSTEM_SETTINGS.get(st.key)
        if spec is None:
            keys = [k for k, (kinds, _) in SYSTEM_SETTINGS.items() if kind is None or kind in kinds]
            hint = did_you_mean(st.key, keys) or did_you_mean(st.key, SYSTEM_SETTINGS)
            if st.key == "activation":
                hint = "'activation' is a setting of a block: indent it under one"
            if st.key in ("default", "clip", "hold", "nan_default"):
                whose = "an input or output" if st.key == "clip" else "an output"
                hint = f"'{st.key}' is a setting of {whose}: indent it under one"
            ctx.error(f"unknown setting '{st.key}'", st.key_span, hint=hint)
            continue
        if not _first_time(ctx, st, seen):
            continue
        kinds, what = spec
        if kind is not None and kind not in kinds:
            ctx.error(f"'{st.key}' does not apply to a {kind} system", st.key_span,
                      hint=f"it is a setting of {' and '.join(k for k in kinds)} systems")
            continue
        _check_setting_value(ctx, st, kind, what)


BLOCK_SETTINGS = ("and", "or", "implication", "activation", "enabled")
MAX_ACTIVATION_RULES = 2**31 - 1  # fuzzylite (C++) keeps the count in an int
# activation methods (fuzzylite's): name -> the numbers of parameters it takes
ACTIVATIONS = {"general": (0,), "first": (0, 1, 2), "last": (0, 1, 2), "highest": (0, 1),
               "lowest": (0, 1), "proportional": (0,), "threshold": (2,)}
COMPARATORS = ("lt", "le", "eq", "ne", "ge", "gt")


def _check_activation(ctx: Ctx, st: ir.Setting) -> None:
    name = st.value if not st.quoted and isinstance(st.value, str) else None
    if name not in ACTIVATIONS:
        shown = st.value if not isinstance(st.value, ir.Num) else fmt(st.value)
        ctx.error(f"unknown activation '{shown}'", st.value_span,
                  hint=did_you_mean(str(shown), ACTIVATIONS) or
                  "one of: " + ", ".join(ACTIVATIONS))
        return
    args = st.args
    usage = {"general": "activation: general", "proportional": "activation: proportional",
             "first": "activation: first [RULES [THRESHOLD]]",
             "last": "activation: last [RULES [THRESHOLD]]",
             "highest": "activation: highest [RULES]", "lowest": "activation: lowest [RULES]",
             "threshold": "activation: threshold lt|le|eq|ne|ge|gt THRESHOLD"}[name]
    ok = len(args) in ACTIVATIONS[name]
    if ok and name == "threshold":
        ok = isinstance(args[0], str) and args[0] in COMPARATORS and isinstance(args[1], ir.Num)
    elif ok and args:
        ok = all(isinstance(a, ir.Num) for a in args)
        if ok and not (args[0].value.is_integer() and args[0].value >= 1
                       and math.isfinite(args[0].value)):
            ctx.error(f"activation {name}: the number of rules is a whole number >= 1, "
                      f"not {fmt(args[0])}", st.value_span)
            return
        if ok and args[0].value > MAX_ACTIVATION_RULES:
            ctx.error(f"activation {name}: the number of rules is at most "
                      f"{MAX_ACTIVATION_RULES} (fuzzylite's int), not {fmt(args[0])}",
                      st.value_span, hint="a count above the block's rules means all of them")
            return
    if ok and name in ("first", "last", "threshold") and len(args) == 2 \
            and not math.isfinite(args[1].value):
        ok = False
    if not ok:
        takes = "no parameters" if name in ("general", "proportional") else \
            "parameters: " + usage.split(": ", 1)[1]
        ctx.error(f"activation {name} takes {takes}", st.value_span, hint=f"write {usage}")


def check_block_settings(ctx: Ctx, b: ir.Block, kind: Optional[str]) -> None:
    """A block's own norms (`and:`, `or:`, `implication:`) and `activation:`:
    known, once, good values."""
    seen: Dict[str, ir.Setting] = {}
    for st in b.settings:
        if st.key not in BLOCK_SETTINGS:
            hint = did_you_mean(st.key, BLOCK_SETTINGS)
            if hint is None and st.key in SYSTEM_SETTINGS:
                hint = f"'{st.key}' is a setting of the system or an output"
            ctx.error(f"unknown block setting '{st.key}'", st.key_span,
                      hint=hint or "a block may set and, or, implication, activation, "
                      "enabled")
            continue
        if not _first_time(ctx, st, seen):
            continue
        if st.key == "activation":
            _check_activation(ctx, st)
            continue
        if st.key == "enabled":  # `enabled: no`: the block's rules are not evaluated
            _word(ctx, st, YES_NO, "'enabled' value")
            continue
        kinds, what = SYSTEM_SETTINGS[st.key]
        if kind is not None and kind not in kinds:
            ctx.error(f"'{st.key}' does not apply to a {kind} system", st.key_span,
                      hint=f"it is a setting of {' and '.join(k for k in kinds)} systems")
            continue
        _check_setting_value(ctx, st, kind, what)


def _first_time(ctx, st: ir.Setting, seen: dict) -> bool:
    """Record a setting; a second one of the same key is an error (False), and so
    are values after the first but for a block's `activation:`."""
    if st.args and st.key != "activation":
        ctx.error(f"'{st.key}' takes one value", st.value_span,
                  hint="only a block's 'activation:' takes parameters")
        return False
    if st.key in seen:
        ctx.error(f"setting '{st.key}' is given twice", st.key_span,
                  hint=_first_line(seen[st.key]))
        return False
    seen[st.key] = st
    return True


def _first_line(node) -> Optional[str]:
    sp = getattr(node, "span", None)
    return f"the first is on line {sp.line}" if sp else None


def _check_setting_value(ctx: Ctx, st: ir.Setting, kind: Optional[str], what: str) -> None:
    key = st.key
    if key in ("and", "implication"):
        _word(ctx, st, AND_NORMS, "'and' norm" if key == "and" else "implication (an 'and' norm)")
    elif key in ("or", "aggregation"):
        _word(ctx, st, OR_NORMS, "'or' norm" if key == "or" else "aggregation (an 'or' norm)")
    elif key == "classify":
        _word(ctx, st, CLASSIFY_MODES, what)
    elif key == "hedges":
        _word(ctx, st, HEDGE_MEANINGS, what)
    elif key == "defuzzify":
        _check_defuzzify(ctx, st, kind)
    elif key == "resolution":
        v = st.value
        if not isinstance(v, ir.Num) or not math.isfinite(v.value) or not v.value.is_integer() \
                or v.value < 2:
            shown = f'"{v}"' if st.quoted else (fmt(v) if isinstance(v, ir.Num) else v)
            ctx.error(f"resolution must be a whole number >= 2, not {shown}", st.value_span)
        elif v.value > MAX_RESOLUTION:
            ctx.error(f"resolution must be at most {MAX_RESOLUTION:,}, not {fmt(v)}",
                      st.value_span, hint="a few hundred points are usually plenty")


def _check_defuzzify(ctx: Ctx, st: ir.Setting, kind: Optional[str]) -> None:
    allowed = SYSTEM_DEFUZZIFIERS.get(kind) if kind else None
    if allowed is None:
        allowed = SYSTEM_DEFUZZIFIERS["tsk"] + SYSTEM_DEFUZZIFIERS["mamdani"]
    v = st.value
    if isinstance(v, str) and not st.quoted and v not in allowed:
        for other, names in SYSTEM_DEFUZZIFIERS.items():
            if v in names:
                ctx.error(f"'{v}' is a {other} defuzzifier; a {kind} system uses "
                          f"{' or '.join(allowed)}", st.value_span)
                return
    _word(ctx, st, allowed, "defuzzifier")


# ---------------------------------------------------------------- declarations


def check_declarations(ctx: Ctx, scope: Scope) -> None:
    """Domains, inputs, lets and outputs: ranges, domain references, terms and settings."""
    for item in scope.system.body:
        if isinstance(item, ir.Domain):
            check_range(ctx, item.range)
            check_terms(ctx, scope, item.terms, "input", item.name)
            for st in item.settings:
                ctx.error(f"unknown setting '{st.key}': a domain has no settings", st.key_span)
        elif isinstance(item, ir.Input):
            check_range(ctx, item.range)
            _check_domain_ref(ctx, scope, item)
            check_terms(ctx, scope, item.terms, "input", item.names[0] if item.names else "")
            check_var_settings(ctx, item.settings, {"clip": YES_NO, "enabled": YES_NO},
                               "an input")
        elif isinstance(item, ir.Let):
            _check_let_decl(ctx, scope, item)
        elif isinstance(item, ir.Output):
            _check_output(ctx, scope, item)


MAX_END = 1e150  # a finite range end: (x - c)^2 of any two points in range stays finite


def check_range(ctx: Ctx, r: Optional[ir.Range], empty_ok: bool = False) -> bool:
    """A range is two numbers (either end may be infinite, as fuzzylite's: `[0, inf]`),
    not empty (lo < hi; an output's may be one point, `empty_ok`)."""
    if r is None or r.lo is None or r.hi is None:
        return False
    for n in (r.lo, r.hi):
        if math.isnan(n.value):
            ctx.error(f"a range's ends are numbers, not {fmt(n)}", n.span)
            return False
    for n in (r.lo, r.hi):
        if math.isfinite(n.value) and abs(n.value) > MAX_END:
            ctx.error(f"a range's finite ends lie within +-1e150, not {fmt(n)} (its "
                      "memberships' squares would overflow a float; write inf for an end "
                      "without bound)", n.span)
            return False
    if r.lo.value == r.hi.value and empty_ok and math.isfinite(r.lo.value):
        return True
    if r.lo.value >= r.hi.value:
        word = "empty" if r.lo.value == r.hi.value else "inverted"
        ctx.error(f"{word} range [{fmt(r.lo)}, {fmt(r.hi)}]: the low end must be below "
                  "the high end", r.span)
        return False
    return True


def _check_domain_ref(ctx: Ctx, scope: Scope, decl) -> None:
    if decl.domain is None:
        return
    if decl.domain not in scope.domains:
        s = scope.syms.get(decl.domain)
        if s is not None:
            ctx.error(f"'{decl.domain}' is {s.what}, not a domain", decl.domain_span)
        else:
            ctx.error(f"undefined domain '{decl.domain}'", decl.domain_span,
                      hint=did_you_mean(decl.domain, scope.domains))
    if decl.terms:
        ctx.error("an input that uses a domain takes its terms from it",
                  decl.terms[0].name_span,
                  hint=f"add the term to domain '{decl.domain}', or give a range instead")


def _check_let_decl(ctx: Ctx, scope: Scope, let: ir.Let) -> None:
    if let.name in scope.conditions:
        extra = [("a range", let.range), ("a domain", let.domain), ("a unit", let.unit)]
        for what, x in extra:
            if x is not None:
                ctx.error(f"a named condition has no range, domain or unit; '{let.name}' "
                          f"gives {what}", let.name_span)
                break
        if let.terms:
            ctx.error("a named condition has no terms", let.terms[0].name_span)
        for st in let.settings:
            ctx.error(f"unknown setting '{st.key}': a named condition has no settings",
                      st.key_span)
        return
    check_range(ctx, let.range)
    _check_domain_ref(ctx, scope, let)
    check_terms(ctx, scope, let.terms, "input", let.name)
    check_var_settings(ctx, let.settings, {"clip": YES_NO}, "a derived input")


def _check_output(ctx: Ctx, scope: Scope, o: ir.Output) -> None:
    kind = scope.kind
    if o.classes:
        _check_classes(ctx, o)
        if kind in ("tsk", "mamdani"):
            ctx.error(f"a {kind} system has numeric outputs; class labels belong to a "
                      "classify system", o.name_span,
                      hint=f"declare it 'output {o.name} in [lo, hi]'")
            scope.bad_outputs.add(o.name)
        if o.terms:
            ctx.error("a classification output has no terms: its classes are its labels",
                      o.terms[0].name_span)
        for st in o.settings:
            if st.key == "hold":
                ctx.error("'hold' is for numeric outputs: a classification output has no "
                          "previous value to keep", st.key_span,
                          hint="give it a 'default:' for rows where no rule fires")
            if st.key == "nan_default":
                ctx.error("'nan_default' is for numeric outputs (fuzzylite's default, "
                          "which also replaces a NaN value)", st.key_span,
                          hint="a classification output's 'default:' is for rows where no "
                          "rule fires")
        check_var_settings(ctx, [st for st in o.settings
                                 if st.key not in ("hold", "nan_default")],
                           {"default": None}, "a classification output")
        return
    okind = scope.output_kind(o.name)
    if o.range is None:
        if kind == "classify" or okind in ("mamdani", "tsukamoto"):
            what = {"mamdani": "a mamdani", "tsukamoto": "a tsukamoto"}.get(okind, "a numeric")
            ctx.error(f"{what} output needs a range", o.name_span,
                      hint=f"declare it 'output {o.name} in [lo, hi]'"
                      + ("" if kind == "classify" else "; only TSK outputs may leave it out"))
            scope.bad_outputs.add(o.name)
        for st in o.settings:
            if st.key == "clip" and st.value == "yes":
                ctx.error(f"'{o.name}' has no range to clip to", st.value_span)
    check_range(ctx, o.range, empty_ok=True)
    if kind == "classify":
        ctx.error("a classify system's outputs are class labels", o.name_span,
                  hint=f"declare it 'output {o.name}: label | label ...'")
        scope.bad_outputs.add(o.name)
    where = {"tsk": "tsk_output", "mamdani": "mamdani_output",
             "tsukamoto": "tsukamoto_output"}.get(okind, "any")
    check_terms(ctx, scope, o.terms, where, o.name)
    own = [st for st in o.settings if st.key in OUTPUT_OWN]
    check_var_settings(ctx, [st for st in o.settings if st.key not in OUTPUT_OWN],
                       {"default": None, "clip": YES_NO, "hold": YES_NO, "enabled": YES_NO,
                        "nan_default": YES_NO},
                       "an output")
    _check_output_own(ctx, scope, o, own, okind)


MAX_RESOLUTION = 1_000_000  # points of a Mamdani output's range (docs/language.md)

# settings an output may give for itself, overriding the system's
OUTPUT_OWN = ("defuzzify", "aggregation", "resolution")


def _check_output_own(ctx: Ctx, scope: Scope, o: ir.Output, own, okind) -> None:
    """An output's own defuzzify (any of its system kind's, and in a mamdani system
    the TSK ones too), aggregation (a TSK or Tsukamoto output's joins the shares of
    a term) and resolution (Mamdani outputs)."""
    seen: Dict[str, ir.Setting] = {}
    kind = scope.kind
    for st in own:
        if not _first_time(ctx, st, seen):
            continue
        if kind not in ("tsk", "mamdani"):
            continue
        if st.key == "defuzzify":
            allowed = OUTPUT_DEFUZZIFIERS[kind]
            v = st.value
            if kind == "tsk" and isinstance(v, str) and not st.quoted and \
                    v in DEFUZZIFIERS["mamdani"]:
                ctx.error(f"'{v}' is a mamdani defuzzifier; an output of a tsk system uses "
                          f"{' or '.join(allowed)}", st.value_span,
                          hint="a mamdani system may hold TSK outputs, not the other way round")
                continue
            _word(ctx, st, allowed, "defuzzifier")
        elif st.key == "aggregation":  # a TSK or Tsukamoto output's joins a term's shares
            _word(ctx, st, OR_NORMS, "aggregation (an 'or' norm)")
        elif okind != "mamdani":
            ctx.error(f"'{st.key}' applies to a Mamdani output; '{o.name}' is "
                      f"{'a TSK' if okind == 'tsk' else 'a Tsukamoto'} output", st.key_span)
        else:
            _check_setting_value(ctx, st, kind, "resolution")


def _check_classes(ctx: Ctx, o: ir.Output) -> None:
    seen = set()
    start = o.name_span.end if o.name_span else None
    spans = [sp for _, sp in ctx.names_in(o.span, start)]
    for i, c in enumerate(o.classes):
        if c in seen:
            ctx.error(f"duplicate class '{c}'", spans[i] if i < len(spans) else o.name_span)
        seen.add(c)


def check_var_settings(ctx: Ctx, settings, allowed: Dict[str, Optional[Tuple[str, ...]]],
                       what: str) -> None:
    """Settings of a variable: known keys (`allowed`: key -> words, None for a number), once each."""
    seen: Dict[str, ir.Setting] = {}
    for st in settings:
        if st.key not in allowed:
            hint = did_you_mean(st.key, allowed) or (
                f"{what} takes {', '.join(allowed)}" if allowed else None)
            if st.key in SYSTEM_SETTINGS:
                hint = f"'{st.key}' is a system setting: write it at the system's level"
            elif st.key in ("hold", "nan_default"):
                hint = f"'{st.key}' is a setting of an output: indent it under one"
            ctx.error(f"unknown setting '{st.key}' for {what}", st.key_span, hint=hint)
            continue
        if not _first_time(ctx, st, seen):
            continue
        words = allowed[st.key]
        if words is None:
            if not isinstance(st.value, ir.Num) or st.quoted:
                shown = f'"{st.value}"' if st.quoted else st.value
                ctx.error(f"'{st.key}' takes a number or nan, not {shown}", st.value_span)
        else:
            _word(ctx, st, words, f"'{st.key}' value")


# ---------------------------------------------------------------- terms


def _infinite_hint(kind: str, k) -> Optional[str]:
    """Which of a kind's parameters may be infinite, if any."""
    ok = term_kinds.INFINITE.get(kind)
    if not ok:
        return None
    names = [f"{'' if s > 0 else '-' if s < 0 else '±'}inf {k.params[i]}" for i, s in ok.items()]
    return f"a {kind} may have: {', '.join(names)}"


MEMBERSHIP_KINDS = tuple(k for k in term_kinds.KINDS if k not in term_kinds.OUTPUT_ONLY)


def check_terms(ctx: Ctx, scope: Scope, terms, where: str, owner: str) -> None:
    """Terms of one variable or domain: unique names, known kinds fit for `where`, right arity.

    where: "input" (membership functions), "tsk_output" (constant/linear),
    "mamdani_output" (membership functions) or "any" (kind unknown).
    """
    seen: Dict[str, ir.Term] = {}
    for t in terms:
        if t.name in seen:
            ctx.error(f"duplicate term '{t.name}' in '{owner}'", t.name_span,
                      hint=_first_line(seen[t.name]))
        else:
            seen[t.name] = t
        n = ctx.n_errors
        _check_term(ctx, scope, t, where)
        if ctx.n_errors > n:
            scope.bad_terms.add(id(t))


def _term_call_span(ctx: Ctx, t: ir.Term) -> Optional[ir.Span]:
    """`kind(arg, ...)` of a term, for arity messages."""
    if t.kind_span is None:
        return t.span
    end = t.args[-1].span.end if t.args and t.args[-1].span else t.kind_span.end
    close = ctx.text.find(")", end)
    if close >= 0 and (t.span is None or close < t.span.end):
        end = close + 1
    return ctx.at(t.kind_span.start, end)


def _check_formula(ctx: Ctx, scope: Scope, t: ir.Term, where: str) -> None:
    """A formula term: arithmetic over x (an input's or a Mamdani output's own
    value, a TSK output's rule strength), the inputs and derived inputs, and the
    numeric outputs (docs/semantics.md *Terms*: of this evaluation where declared
    before the term's output, else of the evaluation before)."""
    from .check_rules import FUNCTIONS

    if where == "tsukamoto_output":
        ctx.error("a tsukamoto output's terms are monotonic kinds; a formula has no "
                  "inverse", t.kind_span)
        return
    def walk(e) -> None:
        e = ir.strip_parens(e)
        if isinstance(e, (ir.Is, ir.Not, ir.And, ir.Or)):
            ctx.error("a formula is arithmetic, not a condition", e.span)
        elif isinstance(e, ir.BinOp):
            walk(e.left)
            walk(e.right)
        elif isinstance(e, ir.Neg):
            walk(e.operand)
        elif isinstance(e, ir.Call):
            spec = FUNCTIONS.get(e.func)
            sp = ctx.head(e.span, len(e.func))
            if spec is None:
                ctx.error(f"unknown function '{e.func}'", sp,
                          hint=did_you_mean(e.func, FUNCTIONS)
                          or f"the functions are {', '.join(FUNCTIONS)}")
            elif len(e.args) < spec[0] or (spec[1] is not None and len(e.args) > spec[1]):
                ctx.error(f"'{e.func}' takes {spec[0]}{' or more' if spec[1] is None else ''} "
                          f"argument(s), not {len(e.args)}", sp)
            for a in e.args:
                walk(a)
        elif isinstance(e, ir.Var):
            name(e)

    def name(e: ir.Var) -> None:
        s = scope.syms.get(e.name)
        if e.name == "x" and where != "tsk_output":
            if s is not None and s.kind in ("input", "derived", "output") and not any(
                    x is t for x in getattr(s.decl, "terms", ())):
                ctx.error(f"'x' in a formula is the value of the term's own variable, but "
                          f"this system also has {s.what} named 'x'", e.span,
                          hint="rename that variable")
            return
        if e.name == "x":  # a TSK output's: the rule's strength (fuzzylite's degree)
            if s is not None:
                ctx.error(f"'x' in a TSK output's formula is the rule's strength, but this "
                          f"system also has {s.what} named 'x'", e.span,
                          hint="rename that variable")
            return
        if s is not None and s.kind in ("input", "derived"):
            scope.used_names.add(e.name)
            return
        if s is not None and s.kind == "output" and s.decl.classes:
            ctx.error(f"'{e.name}' is a classification output; a formula reads numbers",
                      e.span)
            return
        if s is not None and s.kind == "output":
            # on an input: its value of the evaluation before (fuzzylite's; *Terms*); on
            # an output: of this evaluation where declared before its own, else before
            return
        what = f"'{e.name}' is {s.what}" if s is not None else f"undefined name '{e.name}'"
        pool = scope.readable() + (["x"] if where != "tsk_output" else [])
        ctx.error(f"{what}; a formula reads "
                  f"{'x and the inputs' if where != 'tsk_output' else 'inputs and earlier TSK outputs'}",
                  e.span, hint=did_you_mean(e.name, pool))

    walk(t.formula)


def _check_term(ctx: Ctx, scope: Scope, t: ir.Term, where: str) -> None:
    if t.kind == term_kinds.FORMULA and t.formula is not None:
        _check_formula(ctx, scope, t, where)
        return
    k = term_kinds.get(t.kind)
    output_only = term_kinds.OUTPUT_ONLY
    if k is None:
        pool = sorted(output_only) if where == "tsk_output" else (
            MEMBERSHIP_KINDS if where != "any" else tuple(term_kinds.KINDS))
        ctx.error(f"unknown term kind '{t.kind}'", t.kind_span, hint=did_you_mean(t.kind, pool))
        return
    if where in ("input", "mamdani_output", "tsukamoto_output") and t.kind in output_only:
        whose = {"input": "an input's", "mamdani_output": "a mamdani output's"}.get(
            where, "a tsukamoto output's")
        ctx.error(f"'{t.kind}' is a TSK output term; {whose} terms are membership functions",
                  t.kind_span)
        return
    if where == "tsukamoto_output" and t.kind not in term_kinds.MONOTONIC:
        ctx.error(f"a tsukamoto output's terms are monotonic "
                  f"({', '.join(sorted(term_kinds.MONOTONIC))}), not '{t.kind}'", t.kind_span)
        return
    n = len(t.args)
    if t.kind == "linear" and where == "tsk_output":
        if scope.order == 0:
            ctx.error("a linear term needs a tsk 1 system", t.kind_span,
                      hint="a tsk 0 system's output terms are constant(...)")
            return
        want = len(scope.inputs) + 1
        if n != want:
            ins = ", ".join(scope.inputs) or "none"
            ctx.error(f"'linear' takes {want} arguments here (c0, then one per input: {ins}), "
                      f"not {n}", _term_call_span(ctx, t))
            return
    elif not k.arity_ok(n):
        ctx.error(f"'{t.kind}' takes {k.arity_text()}, not {n}", _term_call_span(ctx, t))
        return
    for i, a in enumerate(t.args):
        if math.isinf(a.value) and term_kinds.infinite_ok(t.kind, i, a.value):
            continue  # an open shoulder: trapezoid(-inf, -inf, 2, 4)
        if not math.isfinite(a.value):
            ctx.error(f"a term parameter must be a finite number, not {fmt(a)}", a.span,
                      hint=_infinite_hint(t.kind, k))
    h = t.height
    if h is not None:
        if t.kind in output_only:
            ctx.error(f"a height scales a membership function; '{t.kind}' is a TSK output "
                      "term", h.span)
        elif not (math.isfinite(h.value) and h.value >= 0):
            ctx.error(f"a term's height is a finite number >= 0, not {fmt(h)}", h.span)
    if t.kind in term_kinds.ORDERED:
        names = k.param_names(n)
        for i in range(n - 1):
            a, b = t.args[i], t.args[i + 1]
            if a.value > b.value and math.isfinite(a.value) and math.isfinite(b.value):
                # (an infinite point is fuzzylite's arithmetic, allowed above)
                ctx.warn(f"the points of '{t.kind}' are out of order: {names[i]} {fmt(a)} "
                         f"lies past {names[i + 1]} {fmt(b)}", b.span,
                         hint=f"{t.kind}({', '.join(names)}) takes them in order; out of "
                              f"order the set is not a {t.kind}")
                break
