"""Turns newlines and indentation into _NL, _INDENT and _DEDENT tokens.

Like Python's tokenizer, with one addition that lets a long rule run over
several lines without brackets: a newline is not a statement end when the line
before ends with an operator or connective, or the line after starts with one
(`and`, `or`, `then`, `,`, `+`, ...). See the grammar's header comment.
"""

from __future__ import annotations

import re

from lark import Token


class LayoutError(Exception):
    def __init__(self, message, line, col):
        super().__init__(message)
        self.message, self.line, self.col = message, line, col


OPEN = {"LPAR", "LSQB"}
CLOSE = {"RPAR", "RSQB"}

# token types after which a newline continues the statement
CONT_AFTER = {
    "AND", "OR", "NOT", "IF", "THEN", "IS", "COMMA", "ADD_OP", "MUL_OP",
    "EQUAL", "__ANON_0", "WITH", "VBAR", "TILDE", "PLUSMINUS", "ARROW",
}


def _at_line_start(kind: str, value: str, nl: Token) -> Token:
    """An indentation token placed where the new line's first token starts."""
    return Token(kind, value, start_pos=nl.end_pos, line=nl.end_line, column=nl.end_column,
                 end_line=nl.end_line, end_column=nl.end_column, end_pos=nl.end_pos)


def _width(indent: str) -> int:
    return len(indent.expandtabs(8))


# `*` or `/` continue only when a space, a digit or `(` follows, so that a
# tune line may start with a pattern such as `*.center` or `**`; a connective
# followed by `.` and a name is a tune pattern too (`or.lo.*` for an input `or`)
_CONT_NEXT = re.compile(r"(?:and|or|then|with)\b(?!\s*:|\.[A-Za-z_*`])|[,+\-|~]|[*/](?=[\s0-9(])|->")


_SETTING_KEY = re.compile(r"[ \t]*:")  # `and: product` is a setting, not a connective


class Layout:
    """lark postlexer: `Lark(..., postlex=Layout())`; set `.text` before parsing.

    It never pulls a token ahead of the parser (the contextual lexer lexes in
    the parser's state): what the next line starts with is read from the text.
    """

    always_accept = ("_NL",)

    def __init__(self):
        self.cont_after = set(CONT_AFTER)
        self.hard = {}  # keyword spelling -> token type, filled in by fzc.parse
        self.text = ""

    def process(self, stream):
        text = self.text
        stack = [0]
        depth = 0
        prev = None  # last significant token emitted
        for tok in stream:
            if tok.type == "_NL":
                if depth > 0 or prev is None:
                    continue
                e = tok.end_pos
                if e < len(text) and text[e] == "#":
                    continue  # a comment line follows: the run's last newline decides
                if e >= len(text):
                    continue  # end of file: handled below
                if prev.type in self.cont_after or _CONT_NEXT.match(text, e):
                    continue  # continuation line
                yield tok
                indent = tok.value.rsplit("\n", 1)[-1]
                w = _width(indent)
                if w > stack[-1]:
                    stack.append(w)
                    yield Token.new_borrow_pos("_INDENT", indent, tok)
                else:
                    while w < stack[-1]:
                        stack.pop()
                        yield Token.new_borrow_pos("_DEDENT", "", tok)
                    if w != stack[-1]:
                        raise LayoutError(
                            "this line's indentation matches no enclosing block",
                            tok.end_line, 1)
                prev = tok
                continue
            if (tok.type == "NAME" and tok.value in self.hard
                    and not _SETTING_KEY.match(text, tok.end_pos)):
                # hard keywords are never names (backquote them to use them so)
                tok = Token.new_borrow_pos(self.hard[tok.value], tok.value, tok)
            if prev is None and tok.column and tok.column > 1:
                raise LayoutError("the first statement must not be indented",
                                  tok.line, tok.column)
            if tok.type in OPEN:
                depth += 1
            elif tok.type in CLOSE and depth > 0:
                depth -= 1
            prev = tok
            yield tok
        if prev is not None:
            if prev.type != "_NL":
                yield Token.new_borrow_pos("_NL", "\n", prev)
            while len(stack) > 1:
                stack.pop()
                yield Token.new_borrow_pos("_DEDENT", "", prev)
