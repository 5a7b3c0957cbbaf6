"""Numbers as `.fz` text: the shortest spelling that reads back exactly."""

from __future__ import annotations

import math


def format_number(x: float) -> str:
    """Shortest text that reads back to exactly x: 60.0 -> '60', 0.1 -> '0.1'."""
    x = float(getattr(x, "value", x))
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    r = repr(x)
    if r.endswith(".0"):
        r = r[:-2]
    if "e" in r:
        mant, exp = r.split("e")
        if mant.endswith(".0"):
            mant = mant[:-2]
        sign = "-" if exp.startswith("-") else ""
        r = f"{mant}e{sign}{exp.lstrip('+-').lstrip('0') or '0'}"
    return r
