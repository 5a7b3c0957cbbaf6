"""Line numbers for values of a TOML file, which `tomllib` does not keep.

The world loader validates the parsed data and then asks this index where a
table, a key or an element of an array value was written, so errors can say
`path:line: error: ...`. The scanner knows headers (`[a.b]`, `[[a]]`), keys
(`key = ...`, bare or quoted) and the nesting of arrays; it skips strings and
comments. It answers 0 ("unknown") rather than guessing when the text does
something it does not follow (dotted keys, inline tables, multi-line strings).
"""

from __future__ import annotations

import re
from typing import Dict, List, Optional, Tuple

_HEADER = re.compile(r"^\s*(\[\[?)\s*([^\]]+?)\s*(\]\]?)\s*(#.*)?$")
_KEY = re.compile(r"""^\s*("(?:[^"\\]|\\.)*"|'[^']*'|[A-Za-z0-9_\-]+)\s*=""")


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
        self._keys: Dict[Tuple[str, int, str], int] = {}
        self._count: Dict[str, int] = {}
        self._scan()

    def _scan(self) -> None:
        table, occ = "", 0
        depth = 0  # bracket depth carried over lines (a multi-line array)
        for i, ln in enumerate(self._lines, start=1):
            if depth == 0:
                m = _HEADER.match(ln)
                if m and m.group(1) == m.group(3)[::-1].replace("]", "["):
                    name = ".".join(_unquote(p) for p in m.group(2).split("."))
                    if m.group(1) == "[[":
                        occ = self._count.get(name, 0)
                        self._count[name] = occ + 1
                    else:
                        occ = 0
                    table = name
                    self._tables.setdefault((table, occ), i)
                    continue
                k = _KEY.match(ln)
                if k:
                    self._keys.setdefault((table, occ, _unquote(k.group(1))), i)
            depth = max(0, depth + self._bracket_delta(ln))

    @staticmethod
    def _bracket_delta(ln: str) -> int:
        d, q = 0, None
        for ch in ln:
            if q:
                if ch == q:
                    q = None
            elif ch in "\"'":
                q = ch
            elif ch == "#":
                break
            elif ch == "[":
                d += 1
            elif ch == "]":
                d -= 1
        return d

    # ------------------------------------------------------------ queries
    def line_text(self, line: int) -> Optional[str]:
        return self._lines[line - 1] if 1 <= line <= len(self._lines) else None

    def table(self, name: str, index: int = 0) -> int:
        return self._tables.get((name, index), 0)

    def key(self, table: str, index: int, key: str) -> int:
        """The line of `key = ...` in a table (its header's line if the key is not found)."""
        return self._keys.get((table, index, key)) or self.table(table, index)

    def element(self, table: str, index: int, key: str, path: Tuple[int, ...]) -> int:
        """The line where element path[0] (then its element path[1], ...) of an array
        value starts; the key's line when the scanner cannot follow."""
        line = self._keys.get((table, index, key))
        if not line:
            return self.table(table, index)
        text, pos = self.text, self._starts[line - 1]
        pos = text.find("=", pos)
        if pos < 0:
            return line
        found = self._walk(pos + 1, path)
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
                end = text.find(ch, pos + 1)
                pos = n if end < 0 else end
            elif depth == 0:
                return 0  # the value is not an array
            pos += 1
        return 0
