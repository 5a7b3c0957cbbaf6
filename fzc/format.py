"""The canonical printer: IR (+ comments) -> `.fz` text, used by `fzc fmt`.

Two promises, tested on every golden file, every rules/*.fz and random IR:
`format(format(x)) == format(x)` and `parse(format(x)) == parse(x)`.

Canonical layout
----------------
- Two spaces per level: `system` at 0, its body at 1, terms and settings of a
  variable, rules of a block and tune lines at 2. One statement per line
  (a rule is one line however long, like a row of the paper's Table II); the
  one exception: a named condition (`let C = a or b or c`) longer than WRAP
  columns breaks before each top-level `or`, aligned under its first operand.
  Single spaces between tokens.
- A system body keeps its source order (IR equality depends on it). A
  variable's body prints its settings first, then its terms (the IR keeps them
  apart). Terms are not aligned: renaming one never touches its neighbours.
- Systems are separated by one blank line. With the source text at hand
  (`format_text`), a run of blank lines between two statements becomes one;
  blank lines at the start of a block or the file are dropped. Without it,
  no other blank lines are made.
- `input a, b in [lo, hi] unit "doc"`, `input a: dist`, `output y: a | b`,
  `let x in [lo, hi] unit = EXPR "doc"`, `name = kind(a, b)`,
  `rule LABEL: if COND then y = c0 + c1*x1 - c2*x2, z is very T with 0.5`,
  `block b(x1 = L1)`, `block m = mirror b(x1 = L2), negate y`,
  `expect a = 1 -> y ~ 0.5 +- 0.01, c is seek, y in [0, 1]`,
  `fix a.b`, `D1.*.center in range`, `dist.*.width in [2%, 60%] of range`
  (`of range` is printed where it was written, and whenever a bound is a
  percentage).
- Numbers (`format_number`): the shortest text that reads back to the same
  float: `60`, `0.1`, `1e-7`, `1e16`, `-20`, `nan`, `inf`, `-inf`.
- Linear sums: `c0 + c1*x1 - 0.3*x2`: a negative coefficient prints as `- |c|`;
  a coefficient written as nothing (`+ x1`, `Num.implicit`) stays unwritten,
  every other coefficient is printed, `1*x1` included.
- Expressions: `+ -` spaced, `* /` not (`a*b - c/2`); `Paren` nodes print
  exactly as they are. An operand that would change meaning without
  parentheses (an `or` inside an `and`, `a - (b - c)`, a condition as a call
  argument) gets them; such IR does not come from the parser, and it then reads
  back with a `Paren` more, so generators of IR should write the `Paren`
  (tests/strategies.py does).
- Names that are not plain identifiers, and every keyword of the grammar
  (`input`, `if`, `is`, `very`, `nan`, ...), print in backquotes (always
  allowed where a name stands; positions that take only a plain NAME -- setting
  keys, term kinds, functions, labels, units -- print as they are). Strings are
  re-escaped (`\\\\`, `\\"`, `\\n`, `\\t`).

Comments
--------
Each comment belongs to a statement (a line of output): one on its own line
goes before the statement that follows it, at that statement's level; one at
the end of a statement's line stays there, two spaces after it; comments inside
a multi-line statement move before it. Where a block ends (the next statement
is less indented) a comment indented deeper than the next statement stays at
the end of the block: at the level of the statement above if it is indented as
far, else one level deeper than the next statement; never deeper than the
comment above it in the same gap, so comments keep their order. Comments after
the last statement stay at the end of the file.
"""

from __future__ import annotations

import re
from bisect import bisect_right
from typing import List, Optional, Sequence

from . import ir
from .errors import FzError, SourceMap
from .numbers import format_number
from .layout import _CONT_NEXT
from .parse import Comment, grammar_text, parse_with_comments

__all__ = ["format_file", "format_text", "format_expr", "format_number", "format_name",
           "format_string", "format_linear", "format_consequent", "KEYWORDS"]

INDENT = "  "

# every word the grammar spells: a name equal to one is always backquoted
KEYWORDS = frozenset(re.findall(r'"([A-Za-z_][A-Za-z0-9_]*)"', grammar_text()))
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


# ---------------------------------------------------------------- pieces


def format_name(name: str) -> str:
    """A name as written: bare when a plain identifier, else in backquotes."""
    if _IDENT.match(name) and name not in KEYWORDS:
        return name
    if not name or "`" in name or "\n" in name:
        raise ValueError(f"the name {name!r} cannot be written in a .fz file")
    return f"`{name}`"


_NUMBER_LABEL = re.compile(r"(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?")


def _format_label(label: str) -> str:
    """A rule label as written: a number bare (only a whole one is valid, but
    fmt keeps what it read), a name as format_name writes it."""
    return label if _NUMBER_LABEL.fullmatch(label) else format_name(label)


def format_string(s: str) -> str:
    """A "text" literal that the parser unescapes back to `s`."""
    body = s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\t", "\\t")
    return f'"{body}"'


def _quote_head(p: str) -> str:
    head, dot, rest = p.partition(".")
    return f"`{head}`{dot}{rest}"


# precedence, loosest first; an operand needs at least its slot's level
_OR, _AND, _NOT, _IS, _SUM, _PROD, _UNARY, _ATOM = range(1, 9)


def _prec(e) -> int:
    if isinstance(e, ir.Or):
        return _OR
    if isinstance(e, ir.And):
        return _AND
    if isinstance(e, ir.Not):
        return _NOT
    if isinstance(e, ir.Is):
        return _IS
    if isinstance(e, ir.BinOp):
        return _SUM if e.op in "+-" else _PROD
    if isinstance(e, ir.Neg):
        return _UNARY
    if isinstance(e, ir.Lit) and e.value.value < 0:
        return _UNARY
    return _ATOM


def _sub(e, need: int) -> str:
    s = format_expr(e)
    return f"({s})" if _prec(e) < need else s


def format_expr(e) -> str:
    """An expression (arithmetic or condition) with minimal parentheses."""
    if isinstance(e, ir.Paren):
        return f"({format_expr(e.inner)})"
    if isinstance(e, ir.Or):
        return " or ".join(_sub(o, _AND) for o in e.operands)
    if isinstance(e, ir.And):
        return " and ".join(_sub(o, _NOT) for o in e.operands)
    if isinstance(e, ir.Not):
        return "not " + _sub(e.operand, _NOT)
    if isinstance(e, ir.Is):
        return " ".join([format_name(e.var), "is", *e.hedges, format_name(e.term)])
    if isinstance(e, ir.BinOp):
        if e.op in "+-":
            return f"{_sub(e.left, _SUM)} {e.op} {_sub(e.right, _PROD)}"
        return f"{_sub(e.left, _PROD)}{e.op}{_sub(e.right, _UNARY)}"
    if isinstance(e, ir.Neg):
        return "-" + _sub(e.operand, _UNARY)
    if isinstance(e, ir.Call):
        return f"{e.func}({', '.join(_sub(a, _SUM) for a in e.args)})"
    if isinstance(e, ir.Lit):
        v = e.value.value
        return "0" if v == 0 else format_number(v)  # -0.0 would read back as Neg
    if isinstance(e, ir.Var):
        return format_name(e.name)
    raise TypeError(f"not an expression: {e!r}")


def format_linear(terms: Sequence[ir.LinTerm]) -> str:
    """`c0 + c1*x1 - 0.3*x2 + x3`: the right side of a TSK consequent."""
    out = []
    for i, t in enumerate(terms):
        v = t.coef.value
        neg = v < 0
        mag = abs(v)  # -0.0 too: `-0*x` would be a negative coefficient
        if t.var is None:
            body = format_number(mag)
        elif t.coef.implicit and mag == 1:
            body = format_name(t.var)
        else:
            body = f"{format_number(mag)}*{format_name(t.var)}"
        if i == 0:
            out.append(("-" if neg else "") + body)
        else:
            out.append(("- " if neg else "+ ") + body)
    return " ".join(out)


def format_consequent(c) -> str:
    """`y = c0 + c1*x1` (Assign) or `y is very T` (IsTerm)."""
    if isinstance(c, ir.Assign):
        return f"{format_name(c.output)} = {format_linear(c.terms)}"
    return " ".join([format_name(c.output), "is", *c.hedges, format_name(c.term)])


def _range(r: ir.Range) -> str:
    return f"in [{format_number(r.lo)}, {format_number(r.hi)}]"


def _names(names) -> str:
    return ", ".join(format_name(n) for n in names)


def _unit_doc(unit, doc) -> str:
    s = f" {unit}" if unit else ""
    return s + (f" {format_string(doc)}" if doc is not None else "")


def _where(range_, domain) -> str:
    if range_ is not None:
        return " " + _range(range_)
    if domain is not None:
        return ": " + format_name(domain)
    return ""


def _setting(s: ir.Setting) -> str:
    if isinstance(s.value, ir.Num):
        v = format_number(s.value)
    elif s.quoted:
        v = format_string(s.value)
    else:
        v = s.value
    key = s.key if s.key in ("and", "or", "not") else format_name(s.key)  # `and: min` reads bare
    for a in s.args:  # `activation: highest 2`
        v += " " + (format_number(a) if isinstance(a, ir.Num) else a)
    return f"{key}: {v}"


def _term(t: ir.Term) -> str:
    if t.formula is not None:
        return f"{format_name(t.name)} = formula({format_expr(t.formula)})"
    h = "" if t.height is None else f"{format_number(t.height)}*"
    return f"{format_name(t.name)} = {h}{t.kind}({', '.join(format_number(a) for a in t.args)})"


def _rule(r: ir.Rule) -> str:
    head = "rule" + (f" {_format_label(r.label)}" if r.label is not None else "")
    s = f"{head}: if {format_expr(r.condition)} then "
    s += ", ".join(format_consequent(c) for c in r.consequents)
    return s + (f" with {format_number(r.weight)}" if r.weight is not None else "")


def _bindings(bs) -> str:
    if not bs:
        return ""
    return "(" + ", ".join(f"{format_name(b.alias)} = {format_name(b.target)}" for b in bs) + ")"


def format_check(c: ir.Check) -> str:
    """One check of an expect line: `y ~ 0.5 +- 0.01`, `y in [0, 1]`, `c is seek`."""
    out = format_name(c.output)
    if c.op == "~":
        tol = f" +- {format_number(c.tol)}" if c.tol is not None else ""
        return f"{out} ~ {format_number(c.value)}{tol}"
    if c.op == "in":
        return f"{out} in [{format_number(c.value)}, {format_number(c.tol)}]"
    return f"{out} is {format_name(c.label)}"


def _expect(e: ir.Expect) -> str:
    given = ", ".join(f"{format_name(n)} = {format_number(v)}" for n, v in e.inputs)
    return f"expect {given} -> " + ", ".join(format_check(c) for c in e.checks)


def _bound(b: ir.Bound) -> str:
    return format_number(b.value) + ("%" if b.percent else "")


_PLAIN_SEGMENT = re.compile(r"[A-Za-z0-9_*]+")


def _pattern(p: str) -> str:
    return ".".join(c if _PLAIN_SEGMENT.fullmatch(c) else f"`{c}`" for c in p.split("."))


def _tune_line(t: ir.TuneLine) -> str:
    """A tune line. The parser drops backquotes from patterns, so quoting is
    harmless; it is used for the pattern `fix` (else the keyword) and for a
    line that the layout would take as a continuation of the one above (a
    leading `*`, see fzc/layout.py). A component that is not letters, digits, `_`
    and `*` (a name with other characters, `front-left`) is backquoted; so is an
    empty one (a pair of backquotes, which the parser keeps as nothing):
    `rule..y` would not parse."""
    pats = [_quote_head(p) if p == "fix" else _pattern(p) for p in t.patterns]
    s = ", ".join(pats)
    if t.bounds == "range":
        s += " in range"
    elif t.bounds is not None:
        lo, hi = t.bounds
        s += f" in [{_bound(lo)}, {_bound(hi)}]"
        if lo.percent or hi.percent or t.of_range:
            s += " of range"
    if t.fixed:
        return "fix " + s
    if _CONT_NEXT.match(s + "\n") and pats:
        return _quote_head(pats[0]) + s[len(pats[0]):]
    return s


# ---------------------------------------------------------------- statements


class _Stmt:
    """One output line, with the comments that travel with it."""

    __slots__ = ("text", "level", "line", "col", "end", "children", "parent", "before",
                 "moved", "trailing", "tail")

    def __init__(self, text, level, node=None, parent=None):
        sp = getattr(node, "span", None)
        self.text, self.level, self.parent = text, level, parent
        self.line, self.col = (sp.line, sp.col) if sp is not None else (None, None)
        self.end = self.line
        self.children: List[_Stmt] = []
        self.before: List[Comment] = []  # own-line comments above it
        self.moved: List[Comment] = []  # comments from inside a multi-line statement
        self.trailing: Optional[Comment] = None
        self.tail: List[Comment] = []  # comments at the end of its block, one level deeper

    def add(self, text, node=None) -> "_Stmt":
        s = _Stmt(text, self.level + 1, node, self)
        self.children.append(s)
        return s


WRAP = 96  # a `let` condition longer than this breaks before each top-level `or`


def _header(item) -> str:
    """The line of a system body item (its indented body comes apart)."""
    if isinstance(item, ir.Setting):
        return _setting(item)
    if isinstance(item, ir.Domain):
        head = f"domain {format_name(item.name)} {_range(item.range)}"
        return head + _unit_doc(item.unit, item.doc)
    if isinstance(item, ir.Input):
        head = f"input {_names(item.names)}{_where(item.range, item.domain)}"
        return head + _unit_doc(item.unit, item.doc)
    if isinstance(item, ir.Output):
        where = (" " + _range(item.range) if item.range is not None
                 else ": " + " | ".join(format_name(c) for c in item.classes) if item.classes
                 else "")
        return f"output {format_name(item.name)}{where}" + _unit_doc(item.unit, item.doc)
    if isinstance(item, ir.Let):
        s = f"let {format_name(item.name)}{_where(item.range, item.domain)}"
        s += f" {item.unit}" if item.unit else ""
        doc = f" {format_string(item.doc)}" if item.doc is not None else ""
        one = f"{s} = {format_expr(item.expr)}{doc}"
        if len(one) <= WRAP or not isinstance(item.expr, ir.Or):
            return one
        # a long `or` of conditions: one operand a line, `or` under the first
        pad = " " * (len(s) + 3 - 3)
        parts = [_sub(o, _AND) for o in item.expr.operands]
        return f"{s} = {parts[0]}" + "".join(f"\n{pad}or {p}" for p in parts[1:]) + doc
    if isinstance(item, ir.Rule):
        return _rule(item)
    if isinstance(item, ir.Block):
        return f"block {format_name(item.name)}{_bindings(item.params)}"
    if isinstance(item, ir.Mirror):
        s = (f"block {format_name(item.name)} = mirror {format_name(item.source)}"
             + _bindings(item.mapping))
        return s + (f", negate {_names(item.negate)}" if item.negate else "")
    if isinstance(item, ir.Expect):
        return _expect(item)
    if isinstance(item, ir.Tune):
        return "tune"
    raise TypeError(f"not a system item: {item!r}")


def _tree(file: ir.File) -> _Stmt:
    """The file as statements in output order: systems, items, their bodies."""
    root = _Stmt("", -1)
    for sys in file.systems:
        kind = sys.kind + (f" {sys.order}" if sys.order is not None else "")
        s = root.add(f"system {format_name(sys.name)}: {kind}", sys)
        for item in sys.body:
            h = s.add(_header(item), item)
            for x in getattr(item, "settings", ()):
                h.add(_setting(x), x)
            for t in getattr(item, "terms", ()):
                h.add(_term(t), t)
            for r in getattr(item, "rules", ()):
                h.add(_rule(r), r)
            for t in getattr(item, "lines", ()):
                h.add(_tune_line(t), t)
    return root


def _walk(s: _Stmt):
    for c in s.children:
        yield c
        yield from _walk(c)


def _is_code(line: str) -> bool:
    t = line.strip()
    return bool(t) and not t.startswith("#")


def _attach(root: _Stmt, comments: Sequence[Comment], lines: Optional[List[str]]) -> None:
    """Give each comment its statement (see the module docstring)."""
    located = sorted((s for s in _walk(root) if s.line is not None), key=lambda s: (s.line, s.col))
    if not located:
        root.tail.extend(comments)
        return
    starts = [s.line for s in located]
    cs = sorted(comments, key=lambda c: (c.line, c.col))
    caps: dict = {}  # per gap after statement i: the level of its last comment
    for i, s in enumerate(located):  # each statement ends before the next begins
        nxt = starts[i + 1] if i + 1 < len(located) else None
        if lines is not None:
            last = min(nxt - 1, len(lines)) if nxt is not None else len(lines)
            s.end = next((k for k in range(last, s.line, -1) if _is_code(lines[k - 1])), s.line)
        else:  # no text: a trailing comment marks a line the statement reaches
            s.end = max([s.line] + [c.line for c in cs if not c.own_line
                                    and s.line <= c.line and (nxt is None or c.line < nxt)])
    for c in cs:
        i = bisect_right(starts, c.line) - 1
        if i < 0:
            located[0].before.append(c)
            continue
        p = located[i]
        if not c.own_line and c.line == p.end and p.trailing is None:
            p.trailing = c
            continue
        if c.line <= p.end:
            p.moved.append(c)
            continue
        n = located[i + 1] if i + 1 < len(located) else None
        if n is not None and n.level >= p.level:
            n.before.append(c)
            continue
        n_level, n_col = (n.level, n.col) if n is not None else (0, 1)
        if c.col <= n_col:
            level = n_level
        else:
            level = p.level if c.col >= p.col else min(n_level + 1, p.level)
        level = caps[i] = min(level, caps.get(i, level))  # never deeper than the one above
        if level <= n_level:
            (n.before if n is not None else root.tail).append(c)
            continue
        owner = p.parent
        while owner.level >= level:
            owner = owner.parent
        owner.tail.append(c)


def _render(root: _Stmt, lines: Optional[List[str]], where: Optional[list] = None) -> str:
    """Statements and comments as lines, with the blank lines decided here.
    `where`, if given, gets the source line of each output line (None if unknown)."""
    # rows: [level, text, first source line, last source line, opens a block]
    rows: list = []
    system_heads: list = []  # (first row of a system's leading comments, its header row)

    def emit(s: _Stmt):
        first = len(rows)
        for c in sorted(s.before, key=lambda c: c.line):
            rows.append([s.level, c.text, c.line, c.line, False])
        for c in s.moved:
            rows.append([s.level, c.text, s.line, s.line, False])
        text = s.text + (f"  {s.trailing.text}" if s.trailing is not None else "")
        rows.append([s.level, text, s.line, s.end, bool(s.children)])
        if s.level == 0:
            system_heads.append((first, len(rows) - 1))
        for ch in s.children:
            emit(ch)
        for c in s.tail:
            rows.append([s.level + 1, c.text, c.line, c.line, False])

    for ch in root.children:
        emit(ch)
    for c in root.tail:
        rows.append([0, c.text, c.line, c.line, False])

    blank = [False] * len(rows)
    if lines is not None:
        empty = [0]
        for ln in lines:
            empty.append(empty[-1] + (ln.strip() == ""))
        for k in range(1, len(rows)):
            prev, cur = rows[k - 1], rows[k]
            if prev[4] or prev[3] is None or cur[2] is None or cur[2] <= prev[3] + 1:
                continue
            blank[k] = empty[cur[2] - 1] - empty[prev[3]] > 0  # lines prev+1 .. cur-1
    for first, head in system_heads[1:]:
        if not any(blank[first:head + 1]):
            blank[first] = True
    out = []
    for b, row in zip(blank, rows):
        if b:
            out.append("")
        out.append("\n".join(INDENT * row[0] + part for part in row[1].split("\n")))
        if where is not None:
            where += [None] * b + [row[2]] * (row[1].count("\n") + 1)
    return "\n".join(out) + "\n" if out else ""


def format_file(file: ir.File, comments: Sequence[Comment] = (), text: Optional[str] = None,
                where: Optional[list] = None) -> str:
    """The canonical text of `file`, with `comments` placed by their lines.

    `text`, the source the IR and comments came from, lets blank lines be kept
    and multi-line statements be recognised exactly; without it only the
    canonical blank lines (between systems) are made.
    """
    root = _tree(file)
    lines = text.split("\n") if text is not None else None
    if comments:
        _attach(root, comments, lines)
    return _render(root, lines, where)


def format_text(text: str, path: str = "<string>") -> str:
    """Parse `text` and print it canonically, comments and blank lines kept.

    The result is parsed again: text that would not read back (a bug of the
    printer) is an error located at the source statement, never returned. Lines
    end as the text's first line does: LF, or CRLF."""
    f, comments = parse_with_comments(text, path)
    where: list = []
    out = format_file(f, comments, text, where)
    try:
        parse_with_comments(out, path)
    except FzError as e:
        d = e.diagnostics[0]
        src = where[d.line - 1] if 1 <= d.line <= len(where) else None
        sm = SourceMap(text, path)
        col = 0
        if src:
            ln = sm.line_text(src) or ""
            col = len(ln) - len(ln.lstrip()) + 1
        raise sm.error(f"cannot format: the formatted text would not parse ({d.message}); "
                       "the file is left as it is", line=src or 0, col=col)
    first = text.find("\n")
    if first > 0 and text[first - 1] == "\r":  # a file that ends its lines with CRLF keeps
        out = out.replace("\n", "\r\n")      # them (its first line decides, as black's)
    return out
