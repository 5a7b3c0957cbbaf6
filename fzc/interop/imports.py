"""Foreign file -> engine model -> `.fz` IR -> formatted `.fz` text.

`import_text(text, path)` reads FLL, FIS or FCL (by the file's extension,
or `fmt`), converts the engine to one system (to_ir.py, to_ir_rules.py),
prints it with the canonical formatter (fzc/format.py) plus blank lines
between declarations and the descriptions `.fz` has no field for as
comments, and checks the result as any `.fz` file is checked.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional

from .. import ir
from ..errors import Diagnostic, FzError, SourceMap
from ..format import format_file, format_text
from . import model as m
from .to_ir import (Problems, check_name, check_outside_norms, convert_input, convert_output,
                    system_kind, system_settings)
from .to_ir_rules import RuleConverter, Uses

FORMATS = ("fll", "fis", "fcl")


def detect_format(path: str, fmt: Optional[str] = None) -> str:
    if fmt:
        f = fmt.lower()
    else:
        f = Path(path).suffix.lower().lstrip(".")
    if f not in FORMATS:
        raise FzError(Diagnostic(f"cannot tell the format of this file ('{Path(path).suffix}'): "
                                 f"it should end in .fll, .fis or .fcl", path))
    return f


def read_engine(text: str, path: str, fmt: Optional[str] = None) -> m.Engine:
    """The foreign file as an engine model (FzError at path:line:col)."""
    f = detect_format(path, fmt)
    if f == "fll":
        from .fll import read_fll
        return read_fll(text, path)
    if f == "fis":
        from .fis import read_fis
        return read_fis(text, path)
    from .fcl import read_fcl
    return read_fcl(text, path)


@dataclass
class Imported:
    """What `import_text` gives: the `.fz` text, its IR, and warnings."""

    text: str
    file: ir.File
    engine: m.Engine
    warnings: List[Diagnostic] = field(default_factory=list)


def _system_name(p: Problems, eng: m.Engine, path: str) -> str:
    name = eng.name.strip()
    if not name:
        stem = re.sub(r"\W", "_", Path(path).stem) or "engine"
        name = "_" + stem if stem[0].isdigit() else stem
    check_name(p, name, eng.pos, "engine")
    return name


def engine_to_system(eng: m.Engine, smap: SourceMap):
    """(ir.System, {block or None: description}, warnings); FzError listing
    every construct `.fz` cannot express."""
    p = Problems(smap)
    if not eng.inputs and not eng.outputs:
        where = eng.pos if eng.pos.line else m.Pos(1, 1)
        p.error("the file declares no variables: there is nothing to import", where)
        p.raise_if_any()
    name = _system_name(p, eng, smap.path)
    seen = {}
    for v in eng.inputs + eng.outputs:
        if v.name in seen:
            p.error(f"two variables are named '{v.name}'", v.pos)
        seen[v.name] = v
        check_name(p, v.name, v.pos, "variable")
    if len(seen) < len(eng.inputs) + len(eng.outputs):
        p.raise_if_any()  # what follows goes by the names: stop at a duplicate
    kind, order, kinds = system_kind(p, eng)
    check_outside_norms(p, eng, kinds)
    uses = Uses.of(eng, kinds)
    n = len(eng.inputs)
    own = {}
    norms: dict = {}
    settings = system_settings(p, eng, kind, uses, kinds, own, norms)
    decls = []
    inputs = tuple(v.name for v in eng.inputs)
    earlier: list = []  # the outputs declared so far (an output's formulas read them)
    ordered = sorted(eng.inputs + eng.outputs, key=lambda v: (v.pos.line, v.pos.col))
    outs = [v.name for v in ordered if v.role == "output"]
    for v in ordered:
        # an input's formula may read every output (the evaluation before's values), an
        # output's the outputs before it (this evaluation's) and from its own on (before)
        names = (inputs, tuple(outs) if v.role == "input" else
                 tuple(earlier) + tuple(outs[outs.index(v.name):]))
        d = (convert_input(p, v, n, names) if v.role == "input"
             else convert_output(p, v, kinds.get(v.name) or kind, n, tuple(own.get(v.name, ())),
                                 names))
        if v.role == "output":
            earlier.append(v.name)
        if d is not None:
            decls.append(d)
    rc = RuleConverter(p, eng, set(seen) | {name}, kinds, norms)
    rc.system_or = next((s.value for s in settings if s.key == "or"), "max")
    rc.or_free = not uses.blocks_using["disjunction"]
    rules = rc.blocks()
    if rc.strength_hedges:  # fuzzylite hedges a conclusion's degree, not its term
        settings = list(settings) + [ir.Setting("hedges", "strength")]
    or_word = next((s.value for s in settings if s.key == "or"), "max")
    if rc.needs_or and not uses.blocks_using["disjunction"]:
        # no rule uses `or`: the system's `or` is free to be the aggregation
        or_word = rc.needs_or[0][0]
        settings = [s for s in settings if s.key != "or"]
        at = 1 if settings and settings[0].key == "and" else 0
        settings.insert(at, ir.Setting("or", or_word))
    for word, pos in rc.needs_or:
        if word != or_word:
            p.missing(f"a condition on an output concluded by several rules combines them "
                      f"with its aggregation ({word}), which is not the system's or "
                      f"({or_word})", pos)
            break
    p.raise_if_any()
    body = tuple(settings) + tuple(decls) + tuple(rc.lets) + tuple(rules)
    system = ir.System(name, kind, order, body)
    notes = {}
    if eng.description:
        notes[None] = eng.description
    for b in eng.blocks:
        if b.description and b.rules:
            notes[b.name or ""] = b.description
    return system, notes, p.warnings


def _comment(text: str) -> str:
    return "# " + " ".join(text.split())


def layout(text: str, notes: dict, alone: bool) -> str:
    """Blank lines between declarations; descriptions as comments."""
    out: List[str] = []
    begun = set()
    for line in text.rstrip("\n").split("\n"):
        top = line.startswith("  ") and not line.startswith("   ")
        head = line[2:].split(" ", 1)[0].rstrip(":") if top else ""
        if head in ("input", "output", "block") or (head in ("let", "rule") and head not in begun):
            out.append("")
        if head == "block":
            desc = notes.get(line[2:].split(" ", 2)[1].strip("`"))
            if desc:
                out.append("  " + _comment(desc))
        if head == "rule" and "rule" not in begun and alone and notes.get(""):
            out.append("  " + _comment(notes[""]))
        begun.add(head)
        out.append(line)
        if line.startswith("system ") and notes.get(None):
            out.append("  " + _comment(notes[None]))
    return "\n".join(out) + "\n"


def import_text(text: str, path: str = "<string>", fmt: Optional[str] = None) -> Imported:
    """Read a foreign file and give it as checked, formatted `.fz` text."""
    from .model import room_to_nest

    try:
        with room_to_nest():
            return _import_text(text, path, fmt)
    except RecursionError:
        lines = text.split("\n")
        line = max(range(len(lines)), key=lambda k: len(lines[k])) + 1  # the longest
        raise FzError(Diagnostic("a rule nests too deeply to import (one level per term)",
                                 path, line, hint="split the rule into several rules")) from None


def _import_text(text: str, path: str, fmt: Optional[str]) -> Imported:
    from ..module import load_text

    text = re.sub(r"\r(?!\n)", "\n", text)  # old Mac line ends: a line each
    eng = read_engine(text, path, fmt)
    smap = SourceMap(text, path)
    system, notes, warnings = engine_to_system(eng, smap)
    warnings = [smap.diag(msg, line=p.line, col=p.col, width=p.width, severity="warning")
                for msg, p in eng.notes] + warnings
    file = ir.File((system,))
    alone = len(eng.blocks) == 1 and not eng.blocks[0].name
    try:
        fz = format_text(layout(format_file(file), notes, alone), path + ".fz")
        load_text(fz, path + ".fz")
    except FzError as e:
        raise FzError([Diagnostic(f"the .fz text made from this file does not check "
                                  f"(a gap in fzc's importer): {d.render()}", path)
                       for d in e.diagnostics])
    return Imported(fz, file, eng, warnings)
