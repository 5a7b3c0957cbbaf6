"""Typed reading of one parsed TOML table, with errors that point at the text.

`Table` wraps one table (or one entry of an array of tables) of a world file:
each accessor checks a key's type and range, takes the default when the key is
missing, and raises `FzError` as `path:line: error: [table] key: ...`. `done()`
refuses the keys nobody asked for (a misspelt key must not silently fall back
to its default).
"""

from __future__ import annotations

import difflib
import json
import math
from typing import Any, Dict, Optional, Sequence, Tuple

from ..errors import Diagnostic, FzError, did_you_mean
from .toml_lines import TomlLines

REQUIRED = object()
# The most any non-integer number of a world may be, in size (m, s, m/s, ...): far
# beyond any map, and small enough that no product of two of them overflows.
MAX_MAGNITUDE = 1e6  # the messages say 1e6


class Source:
    """A world file's path and its line index: makes the diagnostics."""

    def __init__(self, path: str, text: str):
        self.path = path
        self.lines = TomlLines(text)

    def error(self, message: str, line: int = 0, hint: Optional[str] = None) -> FzError:
        return FzError(Diagnostic(message, self.path, line, 0, hint=hint,
                                  source_line=self.lines.line_text(line) if line else None))


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _toml(v) -> str:
    """v as TOML writes it (a string quoted, true/false, [a, b], {k = v})."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + "}"
    return str(v)


def _show(v) -> str:
    s = _toml(v)
    if isinstance(v, dict):
        s = "a table " + s
    return s if len(s) <= 40 else s[:37] + "..."


class Table:
    """One table of the world file (`name`, `index` for arrays of tables)."""

    def __init__(self, src: Source, data: Any, name: str, index: int = 0, label: str = "",
                 keys: Sequence[str] = ()):
        """keys: the table's keys, where a missing one must not be taken for a typo of
        another (a [scenario] without `target` but with `starts`)."""
        self.src, self.name, self.index = src, name, index
        self.keys = frozenset(keys)
        self.label = label or f"[{name}]"
        if not isinstance(data, dict):
            got = (f"an array of tables (write [{name}], not [[{name}]])"
                   if isinstance(data, list) and data and all(isinstance(d, dict) for d in data)
                   else _show(data))
            raise src.error(f"{self.label}: expected a table, got {got}",
                            src.lines.find_key("", 0, name) or src.lines.table(name, index)
                            or src.lines.table(name, 0))
        self.data: Dict[str, Any] = data
        self._used = set()

    # ------------------------------------------------------------ places
    def line(self, key: Optional[str] = None, path: Tuple[int, ...] = ()) -> int:
        L = self.src.lines
        if key is None:
            return L.table(self.name, self.index)
        if path:
            return L.element(self.name, self.index, key, path)
        # a key written as a table of its own ([scenario.retarget] for an array of
        # them, or dotted: center.x = 5) is at that table's line, not the parent's
        return (L.find_key(self.name, self.index, key) or L.table(self._sub(key), self.index)
                or L.table(self.name, self.index))

    def fail(self, key: Optional[str], message: str, path: Tuple[int, ...] = (),
             hint: Optional[str] = None) -> FzError:
        where = f"{self.label} {key}" if key else self.label
        return self.src.error(f"{where}: {message}", self.line(key, path), hint)

    # ------------------------------------------------------------ accessors
    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default=REQUIRED):
        self._used.add(key)
        if key not in self.data:
            if default is REQUIRED:
                near = difflib.get_close_matches(
                    key, [k for k in self.data if k not in self._used and k not in self.keys],
                    n=1, cutoff=0.6)
                if near:  # `centre = ...` for center: the typo, not "missing center"
                    raise self.src.error(f"{self.label}: unknown key '{near[0]}'",
                                         self.src.lines.find_key(self.name, self.index, near[0])
                                         or self.line(None), f"did you mean '{key}'?")
                raise self.fail(None, f"missing key '{key}'")
            return default
        return self.data[key]

    def num(self, key: str, default=REQUIRED, *, lo=None, hi=None, lo_open=False,
            integer=False, unit: str = ""):
        v = self.raw(key, default)
        if key not in self.data:
            return v
        return self.check_num(key, v, lo=lo, hi=hi, lo_open=lo_open, integer=integer, unit=unit)

    def check_num(self, key, v, *, lo=None, hi=None, lo_open=False, integer=False,
                  unit="", path: Tuple[int, ...] = (), what: str = ""):
        what = what or ("an integer" if integer else "a number")
        if integer:
            if not isinstance(v, int) or isinstance(v, bool):
                raise self.fail(key, f"expected {what}, got {_show(v)}", path)
        elif not _is_num(v) or (isinstance(v, float) and not math.isfinite(v)):
            raise self.fail(key, f"expected {what}, got {_show(v)}", path)
        if isinstance(v, int) and not -2 ** 63 <= v < 2 ** 63:  # tomllib reads any size
            raise self.fail(key, f"{_show(v)} is beyond a 64-bit integer, the most TOML "
                                 f"allows", path)
        u = f" {unit}" if unit else ""
        if lo is not None and (v <= lo if lo_open else v < lo):
            raise self.fail(key, f"must be {'>' if lo_open else '>='} {lo}{u}, got {_show(v)}", path)
        if hi is not None and v > hi:
            raise self.fail(key, f"must be <= {hi}{u}, got {_show(v)}", path)
        if not integer and abs(v) > MAX_MAGNITUDE:
            raise self.fail(key, f"must be within +-1e6{u} (the bound on "
                                 f"every number of a world), got {_show(v)}", path)
        return int(v) if integer else float(v)

    def vec(self, key: str, n: int, default=REQUIRED, *, integer=False, what: str = ""):
        """An array of n numbers (a point, a size, a [lo, hi] pair)."""
        v = self.raw(key, default)
        if key not in self.data:
            return v
        return self.check_vec(key, v, n, integer=integer, what=what)

    def check_vec(self, key, v, n, *, integer=False, path: Tuple[int, ...] = (), what=""):
        what = what or f"an array of {n} {'integers' if integer else 'numbers'}"
        if not isinstance(v, list) or len(v) != n or not all(
                _is_num(x) and not (integer and isinstance(x, float)) for x in v):
            raise self.fail(key, f"expected {what}, got {_show(v)}", path)
        return tuple(self.check_num(key, x, integer=integer, path=path + (i,), what=what)
                     for i, x in enumerate(v))

    def points(self, key: str, dim: int = 2, min_count: int = 1, default=REQUIRED,
               what: str = "") -> Tuple[Tuple[float, ...], ...]:
        """An array of points, each an array of `dim` numbers."""
        v = self.raw(key, default)
        if key not in self.data:
            return v
        what = what or f"an array of [{', '.join('xyh'[:dim])}] points"
        if not isinstance(v, list):
            raise self.fail(key, f"expected {what}, got {_show(v)}")
        if len(v) < min_count:
            raise self.fail(key, f"needs at least {min_count} point{'s' * (min_count != 1)}, "
                                 f"got {len(v)}")
        return tuple(self.check_vec(key, p, dim, path=(i,),
                                    what=f"[{', '.join('xyh'[:dim])}] (element {i + 1})")
                     for i, p in enumerate(v))

    def choice(self, key: str, options: Sequence[str], default=REQUIRED) -> str:
        v = self.raw(key, default)
        if key not in self.data:
            return v
        if not isinstance(v, str) or v not in options:
            opts = " | ".join(f'"{o}"' for o in options)
            hint = did_you_mean(v, options) if isinstance(v, str) else None
            raise self.fail(key, f"expected {opts}, got {_show(v)}", hint=hint)
        return v

    def boolean(self, key: str, default=REQUIRED) -> bool:
        v = self.raw(key, default)
        if key in self.data and not isinstance(v, bool):
            raise self.fail(key, f"expected true or false, got {_show(v)}")
        return v

    def string(self, key: str, default=REQUIRED) -> str:
        v = self.raw(key, default)
        if key in self.data and not isinstance(v, str):
            raise self.fail(key, f"expected a string, got {_show(v)}")
        return v

    def done(self, known: Sequence[str] = ()) -> None:
        """Refuse keys that were neither read nor listed in known (the table's schema)."""
        names = self._used | set(known)
        for k in self.data:
            if k not in names:
                raise self.src.error(f"{self.label}: unknown key '{k}'",
                                     self.src.lines.find_key(self.name, self.index, k)
                                     or self.src.lines.table(self._sub(k), self.index)
                                     or self.line(None), did_you_mean(k, sorted(names)))

    def _sub(self, key: str) -> str:
        return f"{self.name}.{key}" if self.name else key
