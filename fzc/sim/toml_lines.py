"""Line numbers for values of a TOML file, which `tomllib` does not keep.

The world loader validates the parsed data and then asks this index where a
table, a key or an element of an array value was written, so errors can say
`path:line: error: ...`. The scanner knows headers (`[a.b]`, `[[a]]`), keys
(`key = ...`, bare, quoted or dotted), inline tables (`t = {k = v}`, and arrays
of them, `t = [{...}, {...}]`, whose entries count as [[t]] entries) and the
nesting of arrays; it skips strings (multi-line ones too, whose lines are
never read as headers or keys) and comments. It answers 0 ("unknown") rather
than guessing when the text does something it does not follow.
"""

from __future__ import annotations

import re
from typing import Dict, List, Optional, Tuple

_HEADER = re.compile(r"^\s*(\[\[?)\s*([^\]]+?)\s*(\]\]?)\s*(#.*)?$")
_PART = r"""(?:"(?:[^"\\]|\\.)*"|'[^']*'|[A-Za-z0-9_\-]+)"""
_KEY = re.compile(rf"[ \t]*({_PART}(?:[ \t]*\.[ \t]*{_PART})*)[ \t]*=")
_SPLIT = re.compile(rf"{_PART}")


def _parts(dotted: str) -> List[str]:
    return [_unquote(p) for p in _SPLIT.findall(dotted)]


def _unquote(name: str) -> str:
    name = name.strip()
    if len(name) >= 2 and name[0] == name[-1] and name[0] in "\"'":
        return name[1:-1]
    return name


class TomlLines:
    """Where tables, keys and array elements of one TOML text are (1-based lines)."""

    def __init__(self, text: str):
        self.text = text
        self._lines = text.split("\n")
        self._starts: List[int] = []  # offset of each line
        pos = 0
        for ln in self._lines:
            self._starts.append(pos)
            pos += len(ln) + 1
        # (table name, occurrence) -> header line; "" is the root table
        self._tables: Dict[Tuple[str, int], int] = {("", 0): 1}
        # (table, occurrence, key) -> (line, offset just after its '=')
        self._keys: Dict[Tuple[str, int, str], Tuple[int, int]] = {}
        self._count: Dict[str, int] = {}
        self._scan()

    def _scan(self) -> None:
        table, occ = "", 0
        depth = 0  # bracket depth carried over lines (a multi-line array)
        quote = ""  # the delimiter of a multi-line string still open
        for i, ln in enumerate(self._lines, start=1):
            opened_in_string = bool(quote)
            d, quote = _line_delta(ln, quote)
            if depth == 0 and not opened_in_string:
                m = _HEADER.match(ln)
                if m and m.group(1) == m.group(3)[::-1].replace("]", "["):
                    name = ".".join(_parts(m.group(2)))
                    if m.group(1) == "[[":
                        occ = self._count.get(name, 0)
                        self._count[name] = occ + 1
                    else:  # a sub-table of the last [[parent]] entry counts as its entry
                        occ = self._count.get(name.rpartition(".")[0], 1) - 1
                    table = name
                    self._tables.setdefault((table, occ), i)
                    continue
                self._key_at(table, occ, self._starts[i - 1])
            depth = max(0, depth + d)

    def _line_of(self, pos: int) -> int:
        return self.text.count("\n", 0, pos) + 1

    def _key_at(self, table: str, occ: int, pos: int) -> int:
        """Record the `key = value` at pos (dotted keys name sub-tables; an inline
        table's keys are followed); the offset after its value's start, or -1."""
        k = _KEY.match(self.text, pos)
        if not k:
            return -1
        parts = _parts(k.group(1))
        line = self._line_of(pos + len(k.group(0)) - 1)
        for j in range(1, len(parts)):
            sub = ".".join(([table] if table else []) + parts[:j])
            self._tables.setdefault((sub, 0), line)
        if len(parts) > 1:
            table, occ = ".".join(([table] if table else []) + parts[:-1]), 0
        self._keys.setdefault((table, occ, parts[-1]), (line, k.end()))
        self._inline(".".join(([table] if table else []) + parts[-1:]), k.end())
        return k.end()

    def _inline(self, name: str, pos: int) -> None:
        """A value at pos that is an inline table (the table `name`) or an array
        whose elements are inline tables (entries 0, 1, ... of `name`)."""
        text, n = self.text, len(self.text)
        while pos < n and text[pos] in " \t":
            pos += 1
        if pos >= n:
            return
        if text[pos] == "{":
            self._inline_table(name, 0, pos)
        elif text[pos] == "[":
            idx, depth = 0, 0
            while pos < n:
                ch = text[pos]
                if ch in "\"'":
                    pos = _string_end(text, pos)
                    continue
                elif ch == "#":
                    nl = text.find("\n", pos)
                    pos = n if nl < 0 else nl
                    continue
                elif ch == "[":
                    depth += 1
                elif ch == "]":
                    depth -= 1
                    if depth == 0:
                        return
                elif ch == "{" and depth == 1:
                    pos = self._inline_table(name, idx, pos)
                    idx += 1
                    continue
                pos += 1

    def _inline_table(self, name: str, occ: int, pos: int) -> int:
        """The inline table opening at pos: its keys recorded; the offset after its '}'."""
        text, n = self.text, len(self.text)
        self._tables.setdefault((name, occ), self._line_of(pos))
        pos += 1
        depth, expect_key = 0, True
        while pos < n:
            ch = text[pos]
            if expect_key and depth == 0 and ch not in " \t\r\n,}":
                end = self._key_at(name, occ, pos)
                expect_key = False
                if end < 0:
                    return pos
                pos = end
                continue
            elif ch in "\"'":
                pos = _string_end(text, pos)
                continue
            elif ch in "[{":
                depth += 1
            elif ch in "]}":
                if depth == 0:
                    return pos + 1
                depth -= 1
            elif ch == "," and depth == 0:
                expect_key = True
            pos += 1
        return pos

    # ------------------------------------------------------------ queries
    def line_text(self, line: int) -> Optional[str]:
        return self._lines[line - 1] if 1 <= line <= len(self._lines) else None

    def table(self, name: str, index: int = 0) -> int:
        return self._tables.get((name, index), 0)

    def find_key(self, table: str, index: int, key: str) -> int:
        """The line of `key = ...` in a table; 0 if it is not found."""
        return self._keys.get((table, index, key), (0, 0))[0]

    def key(self, table: str, index: int, key: str) -> int:
        """The line of `key = ...` in a table (its header's line if the key is not found)."""
        return self.find_key(table, index, key) or self.table(table, index)

    def element(self, table: str, index: int, key: str, path: Tuple[int, ...]) -> int:
        """The line where element path[0] (then its element path[1], ...) of an array
        value starts; the key's line when the scanner cannot follow."""
        line, pos = self._keys.get((table, index, key), (0, 0))
        if not line:
            return self.table(table, index)
        found = self._walk(pos, path)
        return found or line

    def _walk(self, pos: int, path: Tuple[int, ...]) -> int:
        """Follow array nesting from pos to the element named by path; its line or 0."""
        text, n = self.text, len(self.text)
        target = list(path)
        depth, want_depth = 0, 1
        count = [0] * (len(path) + 2)
        expecting = False  # inside an array, before the next element
        while pos < n:
            ch = text[pos]
            if ch == "#":
                nl = text.find("\n", pos)
                pos = n if nl < 0 else nl
                continue
            if ch in " \t\r\n,":
                if ch == "," and depth >= 1:
                    expecting = True
                pos += 1
                continue
            if expecting and depth == want_depth and ch != "]":
                k = count[depth]
                count[depth] += 1
                if k == target[depth - 1]:
                    if depth == len(target):
                        return text.count("\n", 0, pos) + 1
                    want_depth += 1
                    count[depth + 1] = 0
                elif k > target[depth - 1]:
                    return 0
            expecting = False
            if ch == "[":
                depth += 1
                expecting = True
            elif ch == "]":
                depth -= 1
                if depth < want_depth:
                    return 0  # the array (or the element followed) ended first
            elif ch in "\"'":
                pos = _string_end(text, pos)
                continue
            elif depth == 0:
                return 0  # the value is not an array
            pos += 1
        return 0


def _string_end(text: str, pos: int) -> int:
    """The offset just after the string whose opening quote is at pos (a
    multi-line one if the quote is tripled): a basic string's backslash escapes
    are stepped over, a literal string has none."""
    q, n = text[pos], len(text)
    delim = q * 3 if text.startswith(q * 3, pos) else q
    pos += len(delim)
    while pos < n:
        ch = text[pos]
        if ch == "\\" and q == '"':
            pos += 2
            continue
        if text.startswith(delim, pos):
            end = pos + len(delim)
            while len(delim) == 3 and end < n and text[end] == q and end - pos < 5:
                end += 1  # up to two quotes of the content may touch a closing """
            return end
        if len(delim) == 1 and ch == "\n":
            return pos  # an unterminated one-line string ends with its line
        pos += 1
    return n


def _line_delta(ln: str, quote: str) -> Tuple[int, str]:
    """The change in bracket depth over one line, and the multi-line string
    delimiter still open at its end ("" if none); `quote` is the one open at its
    start. Strings and comments are stepped over."""
    d, i, n = 0, 0, len(ln)
    while i < n:
        if quote:
            end = ln.find(quote, i)
            while end > 0 and quote == '"""' and _escaped(ln, end):
                end = ln.find(quote, end + 1)
            if end < 0:
                return d, quote
            i = end + 3
            while i < n and ln[i] == quote[0]:
                i += 1
            quote = ""
            continue
        ch = ln[i]
        if ch in "\"'":
            if ln.startswith(ch * 3, i):
                quote, i = ch * 3, i + 3
                continue
            i = _string_end(ln, i)
            continue
        if ch == "#":
            break
        if ch == "[":
            d += 1
        elif ch == "]":
            d -= 1
        i += 1
    return d, quote


def _escaped(ln: str, pos: int) -> bool:
    """Whether the character at pos follows an odd number of backslashes."""
    k = pos
    while k > 0 and ln[k - 1] == "\\":
        k -= 1
    return (pos - k) % 2 == 1
