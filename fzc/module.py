"""The Python API: a loaded `.fz` file and what can be done with it."""

from __future__ import annotations

from pathlib import Path
from typing import Iterator, List, Mapping, Optional

from . import ir
from .errors import Diagnostic, FzError, SourceMap, did_you_mean
from .params import Param, ParamTable
from .parse import decode, parse
from .splice import splice


class Module:
    """A checked `.fz` file: its IR, its source text and its parameters."""

    def __init__(self, text: str, path: str = "<string>"):
        from .check import check_or_raise

        self.text = text
        self.path = path
        self.file: ir.File = parse(text, path)
        self.warnings: List[Diagnostic] = check_or_raise(self.file, text, path)
        self._smap = SourceMap(text, path)
        self._table: Optional[ParamTable] = None

    # ------------------------------------------------------------ systems
    @property
    def systems(self):
        return self.file.systems

    def system(self, name: Optional[str] = None) -> ir.System:
        """The named system, or the file's only one when no name is given."""
        if name is None:
            if len(self.systems) == 1:
                return self.systems[0]
            if not self.systems:  # at its first line: where a `system NAME: ...` would go
                raise self._smap.error("this file defines no system (a `system NAME: ...` "
                                       "block)", line=1, col=1)
            names = ", ".join(s.name for s in self.systems)
            second = self.systems[1]
            raise self._smap.error(f"this file has {len(self.systems)} systems ({names}): "
                                   "name one", second.name_span or second.span,
                                   hint="fzc: --system NAME; Python: .system(NAME)")
        s = self.file.system(name)
        if s is None:
            have = [x.name for x in self.systems]
            its = (f"its system{'s are' if len(have) > 1 else ' is'} {', '.join(have)}"
                   if have else "it defines none")
            raise FzError(Diagnostic(f"this file has no system '{name}' ({its})", self.path,
                                     hint=did_you_mean(name, have)))
        return s

    # ------------------------------------------------------------ parameters
    def table(self) -> ParamTable:
        if self._table is None:
            self._table = ParamTable.of(self.systems, self._smap)
        return self._table

    def parameters(self, system: Optional[str] = None) -> Iterator[Param]:
        """Every parameter (tunable or fixed) in source order, all systems or one
        (FzError for a system the file does not have, as compile gives)."""
        if system is not None:
            self.system(system)  # a misspelt name is an error, not an empty list
        for p in self.table():
            if system is None or p.system == system:
                yield p

    def write_back(self, values: Mapping[str, float]) -> str:
        """The source text with the named parameters set; all else byte-identical.

        FzError for a value that is not a number, or values that give a file
        fzc refuses (a NaN constant, a weight above 1): the text it returns
        always loads."""
        if not isinstance(values, Mapping):
            raise FzError(f"write_back takes {{parameter name: value}}, not "
                          f"{type(values).__name__}")
        t = self.table()
        changes = []
        for k, v in values.items():
            p = t.params[t.index(k)]
            try:
                if isinstance(v, (str, bytes)):
                    raise TypeError
                x = float(v)
            except (TypeError, ValueError):
                raise FzError(f"parameter '{k}': {v!r} is not a number") from None
            changes.append((p.num, x))
        text = splice(self.text, changes)
        try:
            Module(text, self.path)
        except FzError as e:
            d = e.diagnostics[0]
            raise FzError(f"the values given make a file fzc refuses: {d.message}"
                          + (f" (line {d.line})" if d.line else "")) from None
        return text

    # ------------------------------------------------------------ evaluation
    def compile(self, system: Optional[str] = None, backend: str = "numba",
                dtype="float64"):
        """A callable kernel for one system: k(x), k.batch(X), .inputs, .outputs.
        backend: "numba" or "reference" (the reference evaluator, float64);
        dtype: "float64" or "float32" (numba)."""
        from .compile import kernel_for

        return kernel_for(self, self.system(system), backend=backend, dtype=dtype)

    def __repr__(self):
        return f"<fzc.Module {self.path} systems={[s.name for s in self.systems]}>"


def load_text(text: str, path: str = "<string>") -> Module:
    """Parse and check `.fz` text (raises FzError)."""
    return Module(text, path)


def load(path) -> Module:
    """Read, parse and check a `.fz` file (raises FzError)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except IsADirectoryError:  # as cliutil.read_text says it
        raise FzError(Diagnostic("is a directory, not a file", str(path)))
    except OSError as e:
        raise FzError(Diagnostic(f"cannot read: {e.strerror or e}", str(path)))
    return Module(decode(data, str(path)), str(path))
