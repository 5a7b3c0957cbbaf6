"""Write-back: put new parameter values into the source text.

The contract is small on purpose (tomlkit's special cases warn against more):
only the characters of the changed numbers change; comments, layout and
every other byte stay. A number whose value is unchanged keeps its spelling.
New values print in the shortest form that reads back to the same float.
"""

from __future__ import annotations

import math
import re
from typing import Iterable, Tuple

from . import ir
from .errors import FzError
from .numbers import format_number  # noqa: F401  (re-exported)


_LEAD = re.compile(r"([+-])(\s*)")


def number_text(num: ir.Num, value: float) -> str:
    """The replacement text for `num` holding `value`, keeping its role in a sum."""
    neg = value < 0 or (value == 0 and math.copysign(1.0, value) < 0)
    mag = format_number(abs(value)) if not math.isnan(value) else "nan"
    if num.binary:
        m = _LEAD.match(num.raw)
        sep = m.group(2) if m else " "
        op = "-" if neg else "+"
        if num.implicit and abs(value) == 1.0:
            return op + sep
        return op + sep + mag + ("*" if num.implicit else "")
    if num.implicit:
        if value == 1.0:
            return ""
        if value == -1.0:
            return "-"
        return format_number(value) + "*"
    return format_number(value)


def _same(a: float, b: float) -> bool:
    return a == b and math.copysign(1, a) == math.copysign(1, b) or (math.isnan(a) and math.isnan(b))


def splice(text: str, changes: Iterable[Tuple[ir.Num, float]]) -> str:
    """Replace each Num's source region with its new value (unchanged ones stay)."""
    edits = []
    for num, value in changes:
        if _same(num.value, float(value)):
            continue
        if num.span is None:
            raise FzError("cannot write back a number that has no place in the source")
        edits.append((num.span.start, num.span.end, number_text(num, float(value))))
    edits.sort()
    out, pos = [], 0
    for start, end, new in edits:
        if start < pos:
            raise FzError("overlapping write-back edits")
        out.append(text[pos:start])
        out.append(new)
        pos = end
    out.append(text[pos:])
    return "".join(out)
