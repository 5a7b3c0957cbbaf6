"""`.fz` text -> engine model -> FLL, FIS or FCL text, saying what is lost.

`export_text(text, fmt)` checks the `.fz` file, builds the engine (from_ir.py,
which expands what can be expanded exactly), asks the target format what it
cannot carry (`fis.limits`, `fcl.limits`, `fll_limits` here), and then either
stops with one error per construct that would be lost (at its place in the
`.fz` file, all at once) or, with `lossy=True`, drops them and returns one
warning each. Names a format cannot spell are always errors: dropping a
variable is not an option.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

from .. import ir
from ..errors import Diagnostic, FzError, SourceMap
from . import model as m
from .from_ir import Dropped, blank_unused_operators, system_to_engine
from .fll import as_identifier, write_fll

FLL_WORDS = {"if", "then", "is", "and", "or", "with"} | set(m.HEDGES)


@dataclass
class Exported:
    text: str
    warnings: List[Diagnostic] = field(default_factory=list)


def _name_span(node, name: str):
    """Where the .fz node (a declaration, term, block, system) spells `name`, else
    where the node is; None where neither is known."""
    if isinstance(node, ir.Input):
        spans = dict(zip(node.names, node.name_spans))
        return spans.get(name) or node.span
    return getattr(node, "name_span", None) or getattr(node, "span", None)


def check_identifiers(eng: m.Engine, fmt: str, reserved=frozenset(), upper=False,
                      system=None) -> List[Tuple[str, Optional[ir.Span]]]:
    """Names the format cannot spell (fatal): not identifiers, or reserved words;
    (message, the span of the name in the .fz file or None) each. `system`: the
    ir.System the engine was built from, for the span of its name."""
    bad = []

    def look(name: str, what: str, node=None, label: bool = False):
        key = name.upper() if upper else name
        span = _name_span(node, name) if node is not None else None
        if label and fmt != "FCL":  # FLL's and FIS's engine and block names are text
            if name != name.strip() or re.search(r"[\n\r#']|//", name):
                bad.append((f"the {what} name '{name}' cannot be written in {fmt} "
                            f"(spaces at its ends, a line break, #, // or ')", span))
        elif as_identifier(name) != name:
            bad.append((f"the {what} name '{name}' is not an identifier, which {fmt} needs",
                        span))
        elif key in reserved:
            bad.append((f"the {what} name '{name}' is a reserved word in {fmt}", span))

    look(eng.name, "system", system, label=True)
    for v in eng.inputs + eng.outputs:
        look(v.name, "variable", v.origin)
        for t in v.terms:
            look(t.name, f"term (of '{v.name}')", t.origin or v.origin)
    for b in eng.blocks:
        if b.name:
            look(b.name, "block", b.origin, label=True)
    return bad


def _function_x(eng: m.Engine, fmt: str) -> List[Tuple[str, Optional[ir.Span]]]:
    """fuzzylite's Function terms keep the name `x` for their own variable: an engine
    with one may not have a variable named x (pyfuzzylite refuses to run it)."""
    if not any(t.kind == "Function" for v in eng.inputs + eng.outputs for t in v.terms):
        return []
    return [(f"the variable name 'x' is kept by {fmt}'s Function terms (a formula term "
             f"reads its own input as x), so an engine with one cannot name a variable x",
             _name_span(v.origin, v.name))
            for v in eng.inputs + eng.outputs if v.name == "x"]


def describe(eng: m.Engine, system, text: str, path: str) -> None:
    """Engine and rule block descriptions from the comments import writes for
    them: the comment line right below `system`, the one right above `block`."""
    from ..parse import parse_with_comments

    _, comments = parse_with_comments(text, path)
    own = {c.line: c.text.lstrip("#").strip() for c in comments if c.own_line}
    if system.span is not None and own.get(system.span.line + 1):
        eng.description = own[system.span.line + 1]
    spans = {b.name: b.span for b in system.blocks if isinstance(b, ir.Block)}
    for b in eng.blocks:
        sp = spans.get(b.name)
        if sp is not None and own.get(sp.line - 1):
            b.description = own[sp.line - 1]


def fll_limits(eng: m.Engine) -> List[Dropped]:
    blank_unused_operators(eng)
    out = []
    for v in eng.inputs + eng.outputs:
        if v.description and ("#" in v.description or "\n" in v.description):
            out.append(Dropped(f"the doc of '{v.name}' (FLL cannot write '#' or a line break "
                               f"in a description)", getattr(v.origin, "span", None), False))
            v.description = None
    return out


def _limits(fmt: str, eng: m.Engine) -> List[Dropped]:
    if fmt == "fll":
        return fll_limits(eng)
    if fmt == "fis":
        from .fis import limits
    else:
        from .fcl import limits
    return limits(eng)


def _write(fmt: str, eng: m.Engine) -> str:
    if fmt == "fll":
        return write_fll(eng)
    if fmt == "fis":
        from .fis import write_fis
        return write_fis(eng)
    from .fcl import write_fcl
    return write_fcl(eng)


def _reserved(fmt: str):
    if fmt == "fll":
        return FLL_WORDS, False
    if fmt == "fis":
        return frozenset(), False
    from .fcl import KEYWORDS
    return KEYWORDS, True


def plan(text: str, fmt: str, path: str = "<string>", system: Optional[str] = None):
    """(engine, dropped, source map) for exporting `text` to `fmt`: the engine
    as the format will hold it and every Dropped item (from_ir.py and the
    format's own limits). FzError for what no export can do."""
    from ..module import load_text

    fmt = fmt.lower()
    if fmt not in ("fll", "fis", "fcl"):
        raise FzError(Diagnostic(f"unknown format '{fmt}': fll, fis or fcl", path))
    mod = load_text(text, path)
    sysm = mod.system(system)
    smap = SourceMap(text, path)
    eng, dropped = system_to_engine(sysm, fmt, smap=smap)
    describe(eng, sysm, text, path)
    dropped += _limits(fmt, eng)
    words, upper = _reserved(fmt)
    bad = check_identifiers(eng, fmt.upper(), words, upper, system=sysm)
    if fmt in ("fll", "fis"):  # the formats that carry Function terms
        bad += _function_x(eng, fmt.upper())
    if bad:
        raise FzError([smap.diag(msg, span) for msg, span in bad])
    return eng, dropped, smap


def export_text(text: str, fmt: str, path: str = "<string>", system: Optional[str] = None,
                lossy: bool = False) -> Exported:
    """`.fz` text as `fmt` ("fll", "fis" or "fcl") text (see the module doc)."""
    from .model import room_to_nest

    try:
        with room_to_nest():
            return _export_text(text, fmt, path, system, lossy)
    except RecursionError:
        raise _too_deep(text, path, system) from None


def _too_deep(text: str, path: str, system: Optional[str]) -> FzError:
    """The error for a condition too long to export, at the rule with the most terms."""
    from ..module import load_text

    import dataclasses

    from .. import ir

    def nodes(root):  # every IR node under root, without recursion
        todo = [root]
        while todo:
            x = todo.pop()
            yield x
            for f in dataclasses.fields(x):
                v = getattr(x, f.name)
                for c in (v if isinstance(v, tuple) else (v,)):
                    if dataclasses.is_dataclass(c) and not isinstance(c, type):
                        todo.append(c)

    smap = SourceMap(text, path)
    rules = [x for x in nodes(load_text(text, path).system(system)) if isinstance(x, ir.Rule)]
    worst = max(rules, key=lambda r: sum(1 for _ in nodes(r.condition)), default=None)
    msg = "a rule condition is too long to export: the formats nest one level per term"
    hint = "split the rule into several rules with the same consequent"
    if worst is None:
        return FzError(Diagnostic(msg, path, hint=hint))
    return FzError(smap.diag(msg, worst.span, hint=hint))


def _export_text(text: str, fmt: str, path: str, system: Optional[str],
                 lossy: bool) -> Exported:
    fmt = fmt.lower()
    eng, dropped, smap = plan(text, fmt, path, system)

    def diag(d: Dropped, severity: str) -> Diagnostic:
        verb = "dropped" if severity == "warning" else f"{fmt.upper()} cannot carry"
        return smap.diag(f"{verb}: {d.what}", d.span, severity=severity,
                         hint=None if lossy else "export with --lossy to drop it")

    if dropped and not lossy:
        raise FzError([diag(d, "error") for d in dropped])
    return Exported(_write(fmt, eng), [diag(d, "warning") for d in dropped])
