"""FuzzyLite Language (FLL) text <-> the engine model (model.py).

FLL is line based: `key: value`, sections `Engine:`, `InputVariable:`,
`OutputVariable:` and `RuleBlock:` holding the keys below them, `#` starts a
comment (fuzzylite's FllImporter). `read_fll` is strict where fuzzylite is:
an unknown key, a bad number or boolean, an unknown term kind, norm or
defuzzifier is an FzError at its line and column. `write_fll` prints what
`read_fll` reads back, numbers in their shortest exact spelling (fuzzylite's
own exporter rounds to 3 decimals; this one does not).
"""

from __future__ import annotations

import re
from typing import Dict, List, Optional

from ..errors import FzError, SourceMap
from ..numbers import format_number
from . import model as m
from .model import Pos
from .rules import RuleSyntaxError, parse_number, parse_rule, print_rule

SECTIONS = ("Engine", "InputVariable", "OutputVariable", "RuleBlock")
KEYS = {
    "Engine": ("description",),
    "InputVariable": ("description", "enabled", "range", "lock-range", "term"),
    "OutputVariable": ("description", "enabled", "range", "lock-range", "term", "default",
                       "lock-previous", "defuzzifier", "aggregation"),
    "RuleBlock": ("description", "enabled", "conjunction", "disjunction", "implication",
                  "activation", "rule"),
}


def as_identifier(name: str) -> str:
    """fuzzylite's Op.as_identifier: letters, digits and `_`; `_` before a digit."""
    name = "".join(x for x in name if x.isalnum() or x == "_") or "_"
    return "_" + name if name[0].isnumeric() else name


class _Reader:
    def __init__(self, text: str, path: str):
        self.smap = SourceMap(text, path)
        self.eng = m.Engine(fmt="fll")
        self.section: Optional[str] = None
        self.var: Optional[m.Variable] = None
        self.block: Optional[m.RuleBlock] = None

    def fail(self, msg: str, pos: Pos, hint: Optional[str] = None) -> FzError:
        return self.smap.error(msg, line=pos.line, col=pos.col, width=pos.width, hint=hint)

    def read(self, text: str) -> m.Engine:
        for n, raw in enumerate(text.split("\n"), start=1):
            line = raw.split("#", 1)[0].rstrip("\r")
            if not line.strip():
                continue
            col = len(line) - len(line.lstrip()) + 1
            body = line.strip()
            if ":" not in body:
                raise self.fail(f"expected 'key: value', found '{body}'", Pos(n, col, len(body)))
            key, value = body.split(":", 1)
            key = key.strip()
            vcol = col + len(body.split(":", 1)[0]) + 1
            vcol += len(value) - len(value.lstrip())
            value = value.strip()
            self.line(key, value, Pos(n, col, len(key)), Pos(n, vcol, max(1, len(value))))
        return self.eng

    # ------------------------------------------------------------ lines
    def line(self, key: str, value: str, kpos: Pos, vpos: Pos) -> None:
        if key in SECTIONS:
            self.open(key, value, kpos)
            return
        if self.section is None:
            raise self.fail(f"'{key}' before any section", kpos,
                            hint="an FLL file begins with 'Engine: NAME'")
        if key not in KEYS[self.section]:
            raise self.fail(f"'{key}' is not a key of {self.section}", kpos,
                            hint=f"{self.section} takes {', '.join(KEYS[self.section])}")
        if self.section == "Engine":
            self.eng.description = value
        elif self.section == "RuleBlock":
            self.block_key(key, value, kpos, vpos)
        else:
            self.var_key(key, value, kpos, vpos)

    def open(self, key: str, value: str, pos: Pos) -> None:
        self.section = key
        if key == "Engine":
            self.eng.name = value
            self.eng.pos = pos
        elif key == "RuleBlock":
            self.block = m.RuleBlock(name=value, pos=pos)
            self.eng.blocks.append(self.block)
        else:
            role = "input" if key == "InputVariable" else "output"
            self.var = m.Variable(as_identifier(value), role, pos=pos)
            (self.eng.inputs if role == "input" else self.eng.outputs).append(self.var)

    def boolean(self, value: str, pos: Pos) -> bool:
        if value in ("true", "false"):
            return value == "true"
        raise self.fail(f"expected true or false, found '{value}'", pos)

    def number(self, text: str, pos: Pos) -> float:
        x = parse_number(text)
        if x is None:
            raise self.fail(f"expected a number, found '{text}'", pos)
        return x

    def norm(self, value: str, table: Dict[str, str], what: str, pos: Pos) -> Optional[str]:
        if value in ("", "none"):
            return None
        if value not in table:
            raise self.fail(f"unknown {what} '{value}'", pos,
                            hint=f"one of {', '.join(table)} or none")
        return value

    def var_key(self, key: str, value: str, kpos: Pos, vpos: Pos) -> None:
        v = self.var
        v.where[key] = kpos
        if key == "description":
            v.description = value
        elif key == "enabled":
            v.enabled = self.boolean(value, vpos)
        elif key == "range":
            parts = value.split()
            if len(parts) != 2:
                raise self.fail(f"a range is two numbers, found '{value}'", vpos)
            v.lo, v.hi = (self.number(x, vpos) for x in parts)
        elif key == "lock-range":
            v.lock_range = self.boolean(value, vpos)
        elif key == "lock-previous":
            v.lock_previous = self.boolean(value, vpos)
        elif key == "default":
            v.default = self.number(value, vpos)
        elif key == "aggregation":
            v.aggregation = self.norm(value, m.SNORMS, "aggregation (S-norm)", vpos)
        elif key == "defuzzifier":
            self.defuzzifier(v, value, vpos)
        elif key == "term":
            v.terms.append(self.term(value, vpos))

    def defuzzifier(self, v: m.Variable, value: str, pos: Pos) -> None:
        parts = value.split()
        if not parts or parts[0] == "none":
            v.defuzzifier = None
            return
        name, rest = parts[0], parts[1:]
        if name in m.INTEGRAL:
            if len(rest) > 1 or (rest and not rest[0].isdigit()):
                raise self.fail(f"{name} takes a resolution (a whole number), found "
                                f"'{' '.join(rest)}'", pos)
            v.resolution = int(rest[0]) if rest else None
            if v.resolution is not None and v.resolution < 2:
                raise self.fail("the resolution must be at least 2", pos)
            from ..check import MAX_RESOLUTION

            if v.resolution is not None and v.resolution > MAX_RESOLUTION:
                raise self.fail(f"the resolution must be at most {MAX_RESOLUTION:,} (as in "
                                f".fz), not {v.resolution:,}", pos)
        elif name in m.WEIGHTED:
            types = ("Automatic", "TakagiSugeno", "Tsukamoto")
            if len(rest) > 1 or (rest and rest[0] not in types):
                raise self.fail(f"{name} takes a type ({', '.join(types)}), found "
                                f"'{' '.join(rest)}'", pos)
            v.weighted_type = rest[0] if rest else None
        else:
            raise self.fail(f"unknown defuzzifier '{name}'", pos,
                            hint=f"one of {', '.join(list(m.INTEGRAL) + list(m.WEIGHTED))}")
        v.defuzzifier = name

    def term(self, value: str, pos: Pos) -> m.Term:
        parts = value.split(None, 2)
        if len(parts) < 2:
            raise self.fail("expected 'term: NAME KIND parameters...'", pos)
        name, kind = parts[0], parts[1]
        rest = parts[2] if len(parts) > 2 else ""
        tpos = Pos(pos.line, pos.col, len(value))
        if kind not in m.TERM_KINDS:
            raise self.fail(f"unknown term kind '{kind}'", tpos,
                            hint=f"fuzzylite's kinds: {', '.join(sorted(m.TERM_KINDS))}")
        t = m.Term(as_identifier(name), kind, pos=tpos)
        if kind == "Function":
            t.formula = rest
            return t
        at = pos.col + len(value) - len(rest)  # the column of the first parameter
        values = []
        for mt in re.finditer(r"\S+", rest):
            values.append(self.number(mt.group(), Pos(pos.line, at + mt.start(),
                                                      len(mt.group()))))
        _, n = m.TERM_KINDS[kind]
        if kind == "Discrete":
            if len(values) % 2:
                t.height = values.pop()
        elif kind == "Constant":
            if len(values) != 1:
                raise self.fail(f"Constant takes 1 parameter, found {len(values)}", tpos)
        elif kind != "Linear":
            if len(values) == n + 1:
                t.height = values.pop()
            if len(values) != n:
                raise self.fail(f"{kind} takes {n} parameters (or {n + 1} with a height), "
                                f"found {len(values)}", tpos)
        t.params = values
        return t

    def block_key(self, key: str, value: str, kpos: Pos, vpos: Pos) -> None:
        b = self.block
        b.where[key] = kpos
        if key == "description":
            b.description = value
        elif key == "enabled":
            b.enabled = self.boolean(value, vpos)
        elif key == "conjunction":
            b.conjunction = self.norm(value, m.TNORMS, "conjunction (T-norm)", vpos)
        elif key == "disjunction":
            b.disjunction = self.norm(value, m.SNORMS, "disjunction (S-norm)", vpos)
        elif key == "implication":
            b.implication = self.norm(value, m.TNORMS, "implication (T-norm)", vpos)
        elif key == "activation":
            parts = value.split(None, 1)
            name = parts[0] if parts else "none"
            if name != "none" and name not in m.ACTIVATIONS:
                raise self.fail(f"unknown activation '{name}'", vpos,
                                hint=f"one of {', '.join(m.ACTIVATIONS)}")
            b.activation = None if name == "none" else name
            b.activation_params = parts[1] if len(parts) > 1 else ""
        elif key == "rule":
            try:
                b.rules.append(parse_rule(value, vpos.line, vpos.col))
            except RuleSyntaxError as e:
                raise self.fail(e.message, e.pos)


def read_fll(text: str, path: str = "<string>") -> m.Engine:
    """FLL text -> Engine (raises FzError at path:line:col)."""
    return _Reader(text, path).read(text)


# ---------------------------------------------------------------- writing


def _n(x: float) -> str:
    return format_number(x)


def term_params(t: m.Term) -> str:
    if t.kind == "Function":
        return t.formula or ""
    vals = list(t.params) + ([] if t.height == 1.0 else [t.height])
    return " ".join(_n(x) for x in vals)


def write_fll(eng: m.Engine) -> str:
    """Engine -> FLL text, in the layout fuzzylite writes."""
    out: List[str] = [f"Engine: {eng.name}"]
    if eng.description:
        out.append(f"  description: {eng.description}")

    def var(v: m.Variable, head: str):
        out.append(f"{head}: {v.name}")
        if v.description:
            out.append(f"  description: {v.description}")
        out.append(f"  enabled: {'true' if v.enabled else 'false'}")
        out.append(f"  range: {_n(v.lo)} {_n(v.hi)}")
        out.append(f"  lock-range: {'true' if v.lock_range else 'false'}")
        if v.role == "output":
            out.append(f"  aggregation: {v.aggregation or 'none'}")
            d = v.defuzzifier or "none"
            if v.defuzzifier in m.INTEGRAL and v.resolution:
                d += f" {v.resolution}"
            elif v.defuzzifier in m.WEIGHTED and v.weighted_type:
                d += f" {v.weighted_type}"
            out.append(f"  defuzzifier: {d}")
            out.append(f"  default: {_n(v.default)}")
            out.append(f"  lock-previous: {'true' if v.lock_previous else 'false'}")
        for t in v.terms:
            params = term_params(t)
            out.append(f"  term: {t.name} {t.kind}" + (f" {params}" if params else ""))

    for v in eng.inputs:
        var(v, "InputVariable")
    for v in eng.outputs:
        var(v, "OutputVariable")
    for b in eng.blocks:
        out.append(f"RuleBlock: {b.name}".rstrip())
        if b.description:
            out.append(f"  description: {b.description}")
        out.append(f"  enabled: {'true' if b.enabled else 'false'}")
        out.append(f"  conjunction: {b.conjunction or 'none'}")
        out.append(f"  disjunction: {b.disjunction or 'none'}")
        out.append(f"  implication: {b.implication or 'none'}")
        act = (b.activation or "none") + (f" {b.activation_params}" if b.activation_params else "")
        out.append(f"  activation: {act}")
        for r in b.rules:
            out.append(f"  rule: {print_rule(r, number=_n)}")
    return "\n".join(out) + "\n"
