"""Source text -> IR. lark (LALR, contextual lexer, positions kept) + a Transformer.

Every error, syntax or semantic-at-parse-time, is raised as `FzError` with the
file, line and column. Comments are collected apart (`parse_with_comments`)
for the formatter; the IR itself holds none.
"""

from __future__ import annotations

import bisect
import math
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import List, Optional, Tuple

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import (UnexpectedCharacters, UnexpectedEOF, UnexpectedInput,
                             UnexpectedToken, VisitError)

from . import ir
from .errors import FzError, SourceMap
from .layout import Layout, LayoutError

# words that are never names unless backquoted (they end or join conditions)
HARD_KEYWORDS = ("if", "then", "and", "or", "not", "is", "with")
HEDGES = ("not", "very", "somewhat", "extremely", "seldom", "any")


def grammar_text() -> str:
    """The grammar, from the installed package or from a source checkout."""
    try:
        from importlib.resources import files

        return files("fzc.grammar").joinpath("fz.lark").read_text(encoding="utf-8")
    except (ModuleNotFoundError, FileNotFoundError, OSError):
        here = Path(__file__).resolve().parent.parent / "grammar" / "fz.lark"
        return here.read_text(encoding="utf-8")


def _lark_cache():
    """Where lark keeps its analysed grammar (x4 faster start); False when unwritable."""
    import hashlib
    import os

    key = hashlib.sha256(grammar_text().encode()).hexdigest()[:16]
    # the user's own cache (never a shared temp folder: lark's cache is a pickle)
    base = os.environ.get("FZC_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "fzc")
    try:
        os.makedirs(base, exist_ok=True)
    except OSError:
        return False
    return os.path.join(base, f"lark-{key}.cache")


@lru_cache(maxsize=1)
def _parser() -> Tuple[Lark, Layout, dict]:
    layout = Layout()
    comments: list = []
    lark = Lark(grammar_text(), parser="lalr", lexer="contextual", postlex=layout,
                propagate_positions=True, maybe_placeholders=True,
                lexer_callbacks={"COMMENT": lambda t: comments.append(t)}, cache=_lark_cache())
    by_value = {}
    for t in lark.terminals:
        pat = t.pattern
        if pat.type == "str":
            by_value[pat.value] = t.name
    # resolve the layout's token classes by their spelling
    after = ["and", "or", "not", "if", "then", "is", ",", "+", "-", "*", "/", "=",
             "with", "|", "~", "+-", "->", "(", "["]
    layout.cont_after = {by_value[v] for v in after if v in by_value} | {"ADD_OP", "MUL_OP"}
    layout.hard = {v: by_value[v] for v in HARD_KEYWORDS}
    names = {name: value for value, name in by_value.items()}
    return lark, comments, names, layout


@dataclass(frozen=True)
class Comment:
    text: str  # with the leading '#'
    line: int
    col: int
    own_line: bool  # nothing but whitespace before it on its line


def _span(tok: Token) -> ir.Span:
    return ir.Span(tok.start_pos, tok.end_pos, tok.line, tok.column, tok.end_line, tok.end_column)


def _mspan(meta) -> Optional[ir.Span]:
    if getattr(meta, "empty", True):
        return None
    return ir.Span(meta.start_pos, meta.end_pos, meta.line, meta.column, meta.end_line, meta.end_column)


def _join(a: Optional[ir.Span], b: Optional[ir.Span]) -> Optional[ir.Span]:
    if a is None:
        return b
    if b is None:
        return a
    return ir.Span(a.start, b.end, a.line, a.col, b.end_line, b.end_col)


class _N(str):
    """A name with its span."""

    span: ir.Span

    def __new__(cls, value, span):
        s = str.__new__(cls, value)
        s.span = span
        return s


class _Tag:
    def __init__(self, kind, value, span=None, **extra):
        self.kind, self.value, self.span, self.extra = kind, value, span, extra


def _unescape(s: str) -> str:
    body = s[1:-1]
    out, i = [], 0
    while i < len(body):
        c = body[i]
        if c == "\\" and i + 1 < len(body):
            n = body[i + 1]
            out.append({"n": "\n", "t": "\t", '"': '"', "\\": "\\"}.get(n, "\\" + n))
            i += 2
        else:
            out.append(c)
            i += 1
    return "".join(out)


def _float(text: str) -> float:
    t = re.sub(r"[\s\\]", "", text)  # a sign may stand apart from its digits
    if t.lstrip("+-") == "nan":
        return math.nan
    return float(t)


@v_args(meta=True)
class _ToIR(Transformer):
    def __init__(self, text: str, smap: SourceMap):
        super().__init__()
        self.src = text
        self._line_starts = None
        self.smap = smap

    def _err(self, msg, span, hint=None):
        return self.smap.error(msg, span, hint=hint)

    # ------------------------------------------------------------ atoms
    def name(self, meta, c):
        tok = c[0]
        v = tok.value[1:-1] if tok.type == "QUOTED_NAME" else tok.value
        return _N(v, _span(tok))

    def number(self, meta, c):
        sp = _join(_span(c[0]), _span(c[-1]))
        raw = self.src[sp.start:sp.end]
        return ir.Num(_float(raw), raw, sp)

    def lit(self, meta, c):
        tok = c[0]
        sp = _span(tok)
        return ir.Lit(ir.Num(_float(tok.value), tok.value, sp), sp)

    def var(self, meta, c):
        return ir.Var(str(c[0]), c[0].span)

    def call(self, meta, c):
        return ir.Call(c[0].value, tuple(a for a in c[1:] if a is not None), _mspan(meta))

    def paren(self, meta, c):
        return ir.Paren(c[0], _mspan(meta))

    def binop(self, meta, c):
        left, op, right = c
        return ir.BinOp(op.value, left, right, _mspan(meta), _span(op))

    def unary(self, meta, c):
        op, x = c
        if op.value == "+":
            return x
        return ir.Neg(x, _mspan(meta))

    def hedge(self, meta, c):
        return _Tag("hedge", c[0].value, _span(c[0]))

    def is_(self, meta, c):
        var, *hedges, term = c
        return ir.Is(str(var), str(term), tuple(h.value for h in hedges), _mspan(meta),
                     var.span, term.span)

    def not_(self, meta, c):
        return ir.Not(c[0], _mspan(meta))

    def and_(self, meta, c):
        return c[0] if len(c) == 1 else ir.And(tuple(c), _mspan(meta))

    def or_(self, meta, c):
        return c[0] if len(c) == 1 else ir.Or(tuple(c), _mspan(meta))

    # ------------------------------------------------------------ variables
    def range(self, meta, c):
        return ir.Range(c[0], c[1], _mspan(meta))

    def domain_ref(self, meta, c):
        return _Tag("domain", c[0], c[0].span)

    def unit(self, meta, c):
        if not c or c[0] is None:  # the anonymous "in" (inches) leaves no token
            return _Tag("unit", "in", _mspan(meta))
        return _Tag("unit", c[0].value, _span(c[0]))

    def doc(self, meta, c):
        return _Tag("doc", _unescape(c[0].value), _span(c[0]))

    def word(self, meta, c):
        return _Tag("word", c[0].value, _span(c[0]))

    def text(self, meta, c):
        return _Tag("text", _unescape(c[0].value), _span(c[0]))

    def word_arg(self, meta, c):
        return _Tag("word", c[0].value, _span(c[0]))

    def setting(self, meta, c):
        key, val = c[0], c[1]
        if isinstance(val, _Tag):
            value, sp, quoted = val.value, val.span, val.kind == "text"
        else:
            value, sp, quoted = val, val.span, False
        args = tuple(a.value if isinstance(a, _Tag) else a for a in c[2:])
        if args:
            last = c[-1].span
            sp = _join(sp, last) if sp is not None and last is not None else sp
        return ir.Setting(str(key), value, quoted, _mspan(meta), key.span, sp, args)

    def term(self, meta, c):
        name, kind, *args = c
        args = tuple(a for a in args if a is not None)
        return ir.Term(str(name), kind.value, args, _mspan(meta), name.span, _span(kind))

    def height_term(self, meta, c):
        name, height, op, kind, *args = c
        if op.value != "*":
            raise self._err("a term's height multiplies it: H*kind(...)", _span(op))
        args = tuple(a for a in args if a is not None)
        return ir.Term(str(name), kind.value, args, _mspan(meta), name.span, _span(kind),
                       None, height)

    def formula_term(self, meta, c):
        name, kind, expr = c
        return ir.Term(str(name), "formula", (), _mspan(meta), name.span, _span(kind), expr)

    def var_body(self, meta, c):
        return _Tag("body", list(c))

    def _common(self, c):
        out = {"names": [], "range": None, "domain": None, "domain_span": None, "unit": None,
               "doc": None, "terms": (), "settings": (), "classes": (), "expr": None}
        for x in c:
            if isinstance(x, _N):
                out["names"].append(x)
            elif isinstance(x, ir.Range):
                out["range"] = x
            elif isinstance(x, _Tag):
                if x.kind == "domain":
                    out["domain"], out["domain_span"] = str(x.value), x.span
                elif x.kind in ("unit", "doc"):
                    out[x.kind] = x.value
                elif x.kind == "body":
                    out["terms"] = tuple(i for i in x.value if isinstance(i, ir.Term))
                    out["settings"] = tuple(i for i in x.value if isinstance(i, ir.Setting))
                elif x.kind == "classes":
                    out["classes"] = x.value
            elif x is not None:
                out["expr"] = x
        return out

    def domain(self, meta, c):
        d = self._common(c)
        n = d["names"][0]
        return ir.Domain(str(n), d["range"], d["unit"], d["doc"], d["terms"], d["settings"],
                         _mspan(meta), n.span)

    def input(self, meta, c):
        d = self._common(c)
        return ir.Input(tuple(str(n) for n in d["names"]), d["range"], d["domain"], d["unit"],
                        d["doc"], d["terms"], d["settings"], _mspan(meta),
                        tuple(n.span for n in d["names"]), d["domain_span"])

    def classes(self, meta, c):
        return _Tag("classes", tuple(str(n) for n in c))

    def output(self, meta, c):
        d = self._common(c)
        n = d["names"][0]
        return ir.Output(str(n), d["range"], d["classes"], d["unit"], d["doc"], d["terms"],
                         d["settings"], _mspan(meta), n.span)

    def let(self, meta, c):
        d = self._common(c)
        n = d["names"][0]
        return ir.Let(str(n), d["expr"], d["range"], d["domain"], d["unit"], d["doc"],
                      d["terms"], d["settings"], _mspan(meta), n.span, d["domain_span"])

    # ------------------------------------------------------------ rules
    def label(self, meta, c):
        tok = c[0]
        text = tok.value[1:-1] if tok.type == "QUOTED_NAME" else tok.value
        return _Tag("label", text, _span(tok))

    def weight(self, meta, c):
        return _Tag("weight", c[0], c[0].span)

    def _linear(self, e, first=True, sign=1.0, lead_start=None):
        """Flatten `c0 + c1*x1 - x2 ...` into LinTerms, or raise."""
        if isinstance(e, ir.BinOp) and e.op in "+-":
            left = self._linear(e.left, first, 1.0, None)
            s = 1.0 if e.op == "+" else -1.0
            right = self._linear(e.right, False, s, e.op_span.start)
            return left + right
        return [self._lin_term(e, first, sign, lead_start)]

    def _lin_term(self, e, first, sign, lead_start):
        start = lead_start
        neg = 1.0
        if isinstance(e, ir.Neg) and isinstance(e.operand, (ir.Lit, ir.Var, ir.BinOp)):
            if first and start is None:
                start = e.span.start
            neg = -1.0
            e = e.operand
        if (isinstance(e, ir.BinOp) and e.op == "*" and isinstance(e.left, ir.Neg)
                and isinstance(e.left.operand, ir.Lit) and neg == 1.0):
            # `-0.5*b`: unary minus binds tighter than `*`
            if first and start is None:
                start = e.left.span.start
            neg = -1.0
            e = ir.BinOp("*", e.left.operand, e.right, e.span, e.op_span)
        var = None
        var_span = None
        if isinstance(e, ir.Lit):
            num = e.value
        elif isinstance(e, ir.Var):
            num = None
            var, var_span = e.name, e.span
        elif (isinstance(e, ir.BinOp) and e.op == "*" and isinstance(e.left, ir.Lit)
              and isinstance(e.right, ir.Var)):
            num = e.left.value
            var, var_span = e.right.name, e.right.span
        else:
            sp = getattr(e, "span", None)
            raise self._err("a consequent must be linear: c0 + c1*x1 + c2*x2 ... "
                            "(numbers before the names they multiply)", sp)
        binary = not first
        if num is not None:
            s0 = start if start is not None else num.span.start
            value = sign * neg * num.value
            end = num.span.end
            sp = ir.Span(s0, end, *self.smap_line_col(s0), num.span.end_line, num.span.end_col)
            coef = ir.Num(value, self.src[s0:end], sp, binary, False)
        else:
            s0 = start if start is not None else var_span.start
            end = var_span.start
            lc = self.smap_line_col(s0)
            sp = ir.Span(s0, end, lc[0], lc[1], var_span.line, var_span.col)
            coef = ir.Num(sign * neg, self.src[s0:end], sp, binary, True)
        full = ir.Span(coef.span.start, (var_span or coef.span).end, coef.span.line,
                       coef.span.col, (var_span or coef.span).end_line,
                       (var_span or coef.span).end_col)
        return ir.LinTerm(coef, var, full, var_span)

    def smap_line_col(self, offset: int):
        if self._line_starts is None:  # the offset of each line's start, found once
            self._line_starts = [0] + [m.end() for m in re.finditer("\n", self.src)]
        i = bisect.bisect_right(self._line_starts, offset) - 1
        return i + 1, offset - self._line_starts[i] + 1

    def assign(self, meta, c):
        out, e = c
        terms = tuple(self._linear(e))
        return ir.Assign(str(out), terms, _mspan(meta), out.span)

    def is_term(self, meta, c):
        out, *hedges, term = c
        return ir.IsTerm(str(out), str(term), tuple(h.value for h in hedges), _mspan(meta),
                         out.span, term.span)

    def rule(self, meta, c):
        label = None
        label_span = None
        weight = None
        cons = []
        cond = None
        for x in c:
            if isinstance(x, _Tag) and x.kind == "label":
                label, label_span = x.value, x.span
            elif isinstance(x, _Tag) and x.kind == "weight":
                weight = x.value
            elif isinstance(x, (ir.Assign, ir.IsTerm)):
                cons.append(x)
            elif x is not None:
                cond = x
        return ir.Rule(label, cond, tuple(cons), weight, _mspan(meta), label_span)

    def binding(self, meta, c):
        return ir.Binding(str(c[0]), str(c[1]), _mspan(meta))

    def bindings(self, meta, c):
        return _Tag("bindings", tuple(c))

    def negate(self, meta, c):
        return _Tag("negate", tuple(str(n) for n in c))

    def block(self, meta, c):
        name = c[0]
        params = ()
        rules, settings = [], []
        for x in c[1:]:
            if isinstance(x, _Tag):
                params = x.value
            elif isinstance(x, ir.Rule):
                rules.append(x)
            elif isinstance(x, ir.Setting):
                settings.append(x)
        return ir.Block(str(name), params, tuple(rules), _mspan(meta), name.span,
                        tuple(settings))

    def mirror(self, meta, c):
        name, source = c[0], c[1]
        mapping, negate = (), ()
        for x in c[2:]:
            if isinstance(x, _Tag) and x.kind == "bindings":
                mapping = x.value
            elif isinstance(x, _Tag) and x.kind == "negate":
                negate = x.value
        return ir.Mirror(str(name), str(source), mapping, negate, _mspan(meta), name.span,
                         source.span)

    # ------------------------------------------------------------ checks
    def given(self, meta, c):
        return _Tag("given", (str(c[0]), c[1]))

    def check_approx(self, meta, c):
        out, val, tol = c[0], c[1], (c[2] if len(c) > 2 else None)
        return ir.Check(str(out), "~", val, tol, None, _mspan(meta))

    def check_range(self, meta, c):
        out, lo, hi = c
        return ir.Check(str(out), "in", lo, hi, None, _mspan(meta))

    def check_label(self, meta, c):
        out, label = c
        return ir.Check(str(out), "is", None, None, str(label), _mspan(meta))

    def expect(self, meta, c):
        given = tuple(x.value for x in c if isinstance(x, _Tag))
        checks = tuple(x for x in c if isinstance(x, ir.Check))
        return ir.Expect(given, checks, _mspan(meta))

    # ------------------------------------------------------------ tune
    def bound(self, meta, c):
        return ir.Bound(c[0], len(c) > 1 and c[1] is not None)

    def bounds_range(self, meta, c):
        return _Tag("bounds", "range")

    def bounds_pair(self, meta, c):
        # of_range records `of range` only where it is not implied: on percentages the
        # formatter always writes it, so the IR is the same whether or not it was
        return _Tag("bounds", (c[0], c[1]),
                    of_range=len(c) > 2 and not (c[0].percent or c[1].percent))

    def tune_line(self, meta, c):
        fixed = of_range = False
        pats = []
        bounds = None
        for x in c:
            if isinstance(x, Token) and x.type == "FIX":
                fixed = True
            elif isinstance(x, Token) and x.type == "PATTERN":
                pats.append(x.value.replace("`", ""))
            elif isinstance(x, _Tag):
                bounds = x.value
                of_range = x.extra.get("of_range", False)
        return ir.TuneLine(tuple(pats), fixed, bounds, _mspan(meta), of_range)

    def tune(self, meta, c):
        return ir.Tune(tuple(c), _mspan(meta))

    # ------------------------------------------------------------ top
    def system(self, meta, c):
        name, kind, *rest = c
        order = None
        body = []
        kind_span = _span(kind)
        for x in rest:
            if isinstance(x, Token) and x.type == "NUMBER":
                try:
                    order = int(x.value)
                except ValueError:
                    raise self._err(f"the order of a TSK system is 0 or 1, not {x.value}",
                                    _span(x))
                kind_span = _join(kind_span, _span(x))
            elif x is not None:
                body.append(x)
        return ir.System(str(name), kind.value, order, tuple(body), _mspan(meta), name.span,
                         kind_span)

    def start(self, meta, c):
        return ir.File(tuple(x for x in c if x is not None))


# ---------------------------------------------------------------- errors

_HUMAN = {
    "NAME": "a name", "QUOTED_NAME": "a name", "NUMBER": "a number", "STRING": "a \"text\"",
    "_NL": "end of line", "$END": "end of file", "_INDENT": "an indented line",
    "_DEDENT": "the end of the indented block", "UNIT": "a unit", "PATTERN": "a parameter pattern",
    "ADD_OP": "'+' or '-'", "MUL_OP": "'*' or '/'", "NAN": "'nan'", "INF": "'inf'",
    "FIX": "'fix'", "RANGE_KW": "'range'", "PERCENT": "'%'",
}


def _describe_token(tok: Token) -> str:
    t = tok.type
    if t == "$END":
        return "end of file"
    if t == "_NL":
        return "end of line"
    if t == "_INDENT":
        return "indentation"
    if t == "_DEDENT":
        return "end of an indented block"
    v = tok.value
    return f"'{v}'" if len(v) < 40 else f"'{v[:37]}...'"


def _expected(exp, names) -> str:
    items = []
    for e in sorted(exp):
        if e in _HUMAN:
            h = _HUMAN[e]
        elif e in names:
            h = f"'{names[e]}'"
        else:
            continue
        if h not in items:
            items.append(h)
    if not items:
        return ""
    if len(items) > 8:
        items = items[:8] + ["..."]
    return "; expected " + (items[0] if len(items) == 1 else ", ".join(items[:-1]) + " or " + items[-1])


_DEPTH_TOKENS = re.compile(r"[-+*/(]|\b(?:and|or|not)\b")


def _deepest_line(text: str) -> Tuple[int, int]:
    """(line, column) of the line with the most operators and brackets: where a parse
    that ran out of recursion most likely did (the transformer cannot say)."""
    best, where = -1, (1, 1)
    for k, ln in enumerate(text.splitlines(), 1):
        code = ln.split("#", 1)[0]
        n = len(_DEPTH_TOKENS.findall(code))
        if n > best:
            best, where = n, (k, len(ln) - len(ln.lstrip()) + 1)
    return where


def _indented_line(text: str, line: int, col: int) -> Tuple[int, int]:
    """(line, column) of the first word of the line an indentation token at (line,
    col) opens: that line if the token is in its leading blanks, else the next line
    that is neither blank nor a comment alone."""
    lines = text.splitlines()
    if 0 < line <= len(lines) and not lines[line - 1][:col - 1].strip():
        here = lines[line - 1]
        return line, len(here) - len(here.lstrip()) + 1
    for k in range(line, len(lines)):  # lines[k] is line k + 1
        stripped = lines[k].strip()
        if stripped and not stripped.startswith("#"):
            return k + 1, len(lines[k]) - len(lines[k].lstrip()) + 1
    return line, 1


_HEADER = re.compile(r"([ \t]*)(tune|block[ \t]+(?:`[^`\n]*`|\w+))[ \t]*(?:#.*)?$")


def _empty_header(text: str, line: int, tok_type: str):
    """(line, col, message, header) where a syntax error at `line` is a `block NAME` or
    `tune` header with nothing indented under it (the line before, not counting
    comments and blank lines, is such a header and `line` is not deeper), else None."""
    lines = text.splitlines()
    if tok_type == "$END":
        line = len(lines) + 1
    elif tok_type in ("_DEDENT", "_NL"):  # the layout puts these at the header's line end
        line += 1
    k = min(line, len(lines) + 1) - 2  # the line before, 0-based
    while k >= 0 and (not lines[k].strip() or lines[k].strip().startswith("#")):
        k -= 1
    if k < 0:
        return None
    m = _HEADER.fullmatch(lines[k])
    if m is None:
        return None
    here = lines[line - 1] if 0 < line <= len(lines) else ""
    if here.strip() and _width(here) > _width(m.group(1)):
        return None  # the line under it is indented: some other error
    head = m.group(2)
    what = ("has no tune lines: indent them under it" if head == "tune"
            else "has no rules: indent its settings and rules under it")
    return k + 1, len(m.group(1)) + 1, f"'{head}' {what}", head


def _width(s: str) -> int:
    return len(s.expandtabs(8)) - len(s.expandtabs(8).lstrip())


def _syntax_error(e: UnexpectedInput, smap: SourceMap, names) -> FzError:
    if isinstance(e, UnexpectedCharacters):
        ch = smap.text[e.pos_in_stream] if e.pos_in_stream < len(smap.text) else ""
        shown = repr(ch)[1:-1] if not ch.isprintable() or ch in "'\\" else ch
        return smap.error(f"unexpected character '{shown}'", line=e.line, col=e.column)
    if isinstance(e, UnexpectedToken):
        tok = e.token
        line, col = getattr(tok, "line", None) or 0, getattr(tok, "column", None) or 0
        if tok.type == "$END" or not line:
            lines = smap.text.splitlines() or [""]
            line, col = len(lines), len(lines[-1]) + 1
        elif tok.type == "_INDENT":  # the layout emits it at the line end before it
            line, col = _indented_line(smap.text, line, col)
        empty = _empty_header(smap.text, line, tok.type)
        if empty is not None:
            return smap.error(empty[2], line=empty[0], col=empty[1],
                              width=max(1, len(empty[3])))
        what = _describe_token(tok)
        msg = f"unexpected {what}" + _expected(e.expected, names)
        width = max(1, len(tok.value)) if tok.type not in ("_NL", "$END", "_INDENT", "_DEDENT") else 1
        return smap.error(msg, line=line, col=col, width=width)
    if isinstance(e, UnexpectedEOF):
        lines = smap.text.splitlines() or [""]
        return smap.error("unexpected end of file", line=len(lines), col=len(lines[-1]) + 1)
    return smap.error(str(e).splitlines()[0], line=getattr(e, "line", 0) or 0,
                      col=getattr(e, "column", 0) or 0)


def decode(data: bytes, path: str) -> str:
    """Bytes -> text, or an FzError at the first byte that is not UTF-8."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        good = data[: e.start].decode("utf-8", "replace")
        line = good.count("\n") + 1
        col = len(good) - (good.rfind("\n") + 1) + 1
        raise FzError(SourceMap(good, path).diag(
            f"this file is not UTF-8 text (byte 0x{data[e.start]:02x})", line=line, col=col))
    if text.startswith("\ufeff"):
        text = text[1:]
    return text


def parse_with_comments(text: str, path: str = "<string>") -> Tuple[ir.File, List[Comment]]:
    """Parse text into IR; also return its comments in order."""
    smap = SourceMap(text, path)
    lark, comments, names, layout = _parser()
    comments.clear()
    layout.text = text
    if "\x00" in text:
        off = text.index("\x00")
        line = text.count("\n", 0, off) + 1
        col = off - (text.rfind("\n", 0, off) + 1) + 1
        raise smap.error("this file contains a NUL character; is it a binary file?",
                         line=line, col=col)
    lone = re.search(r"\r(?!\n)", text)
    if lone:  # classic Mac line ends: the file would read as one line (one comment)
        off = lone.start()
        line = text.count("\n", 0, off) + 1
        col = off - (text.rfind("\n", 0, off) + 1) + 1
        raise smap.error("a carriage return (CR) that ends no CRLF line: fzc reads lines "
                         "ended by LF or CRLF", line=line, col=col,
                         hint="convert the line ends to LF, e.g. with `mac2unix FILE`")
    try:
        tree = lark.parse(text)
        found = list(comments)
        result = _ToIR(text, smap).transform(tree)
    except LayoutError as e:
        raise smap.error(e.message, line=e.line, col=e.col)
    except UnexpectedInput as e:
        raise _syntax_error(e, smap, names)
    except VisitError as e:
        if isinstance(e.orig_exc, FzError):
            raise e.orig_exc
        raise
    except RecursionError:
        line, col = _deepest_line(text)
        raise smap.error("this expression is too deep to parse: it nests (brackets, `not`, "
                         "signs) or chains (`+`, `and`, ...) thousands of times", line=line,
                         col=col, hint="split it into named conditions or derived inputs "
                                       "(`let`)")
    out = []
    for t in found:
        before = text[text.rfind("\n", 0, t.start_pos) + 1: t.start_pos]
        out.append(Comment(t.value.rstrip(), t.line, t.column, before.strip() == ""))
    return result, out


def parse(text: str, path: str = "<string>") -> ir.File:
    """Parse `.fz` text into an `ir.File` (raises FzError)."""
    return parse_with_comments(text, path)[0]


def parse_file(path) -> Tuple[str, ir.File]:
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as e:
        raise FzError(f"{path}: cannot read: {e.strerror or e}")
    text = decode(data, str(path))
    return text, parse(text, str(path))
