"""Diagnostics: `path:line:col: error: message`, the source line and a caret."""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Iterable, List, Optional, Sequence


@dataclass(frozen=True)
class Diagnostic:
    """One error or warning at a place in a file. line/col are 1-based; 0 = unknown."""

    message: str
    path: str = "<string>"
    line: int = 0
    col: int = 0
    severity: str = "error"  # "error" | "warning"
    hint: Optional[str] = None
    source_line: Optional[str] = None
    width: int = 1

    def render(self) -> str:
        where = self.path  # "": about no file (a bad option): "error: ..." alone
        if self.line:
            where += f":{self.line}"
            if self.col:
                where += f":{self.col}"
        out = [f"{where}: {self.severity}: {self.message}" if where
               else f"{self.severity}: {self.message}"]
        if self.source_line is not None and self.line:
            text = self.source_line.rstrip("\r\n").expandtabs(1)
            col = self.col
            if len(text) > SHOWN:  # a long line: the part round the column, marked cut
                start = max(0, min(col - 1 - SHOWN // 3, len(text) - SHOWN)) if col else 0
                pre = "..." if start else ""
                post = "..." if start + SHOWN < len(text) else ""
                text = pre + text[start:start + SHOWN] + post
                col = col - start + len(pre) if col else 0
            out.append("    " + text)
            if col:
                w = max(1, min(self.width, len(text) - col + 1))
                out.append("    " + " " * (col - 1) + "^" + "~" * (w - 1))
        if self.hint:
            out.append(f"    hint: {self.hint}")
        return "\n".join(out)

    def __str__(self) -> str:
        return self.render()


SHOWN = 120  # characters of a source line a diagnostic quotes at most


class FzError(Exception):
    """Raised for any bad input: carries one or more diagnostics."""

    def __init__(self, diagnostics, *more):
        if isinstance(diagnostics, str):  # a message about no particular file
            diagnostics = [Diagnostic(diagnostics, path="")]
        elif isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: List[Diagnostic] = list(diagnostics) + list(more)
        super().__init__(self.render())

    def render(self) -> str:
        return "\n".join(d.render() for d in self.diagnostics)

    @property
    def message(self) -> str:
        return self.diagnostics[0].message if self.diagnostics else ""


class SourceMap:
    """Turns spans into diagnostics for one source text."""

    def __init__(self, text: str, path: str = "<string>"):
        self.text = text
        self.path = path
        self._lines = text.split("\n")  # as lark counts lines: only at \n

    def line_text(self, line: int) -> Optional[str]:
        if 1 <= line <= len(self._lines):
            return self._lines[line - 1]
        return None

    def diag(self, message: str, span=None, *, line: int = 0, col: int = 0,
             severity: str = "error", hint: Optional[str] = None,
             width: Optional[int] = None) -> Diagnostic:
        if span is not None:
            line, col = span.line, span.col
            if width is None:
                width = (span.end_col - span.col) if span.end_line == span.line else 1
        return Diagnostic(message, self.path, line, col, severity, hint,
                          self.line_text(line) if line else None, max(1, width or 1))

    def error(self, message: str, span=None, **kw) -> FzError:
        return FzError(self.diag(message, span, **kw))


def did_you_mean(name: str, candidates: Iterable[str]) -> Optional[str]:
    """A 'did you mean' hint for a misspelt name, or None."""
    cands: Sequence[str] = sorted(set(candidates))
    m = difflib.get_close_matches(name, cands, n=1, cutoff=0.6)
    if not m:
        low = {c.lower(): c for c in cands}
        if name.lower() in low:
            m = [low[name.lower()]]
    return f"did you mean '{m[0]}'?" if m else None
