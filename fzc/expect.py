"""Running a file's `expect` lines (`fzc test`) against its compiled kernels."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterator, Optional, Tuple

import numpy as np

from . import ir
from .errors import Diagnostic, SourceMap
from .format import format_check
from .numbers import format_number


@dataclass(frozen=True)
class Result:
    ok: bool
    where: str
    text: str
    diagnostic: Optional[Diagnostic] = None


def check_passes(c: ir.Check, y: float, classes) -> bool:
    """Whether output value y satisfies check c (see docs/semantics.md, Expectations)."""
    if c.op == "is":
        return not math.isnan(y) and classes and y == classes.index(c.label)
    if c.op == "in":
        return not math.isnan(y) and c.value.value <= y <= c.tol.value
    want = c.value.value
    if math.isnan(want):
        return math.isnan(y)
    if math.isnan(y):
        return False
    tol = c.tol.value if c.tol is not None else 1e-6 + 1e-6 * abs(want)
    return abs(y - want) <= tol


def evaluated(module) -> Iterator[Tuple[ir.System, ir.Expect, ir.Check, float, list]]:
    """(system, expect line, check, the checked output's value, its classes) for every
    check of every `expect` line, the lines of a system in order on one kernel (so a
    held output carries from one line to the next)."""
    for system in module.systems:
        if not system.expects:
            continue
        k = module.compile(system.name)
        outputs = {o.name: o for o in system.outputs}
        for e in system.expects:
            given = dict((n, v.value) for n, v in e.inputs)
            y = k(np.array([given[n] for n in k.inputs], dtype=float))
            for c in e.checks:
                yield (system, e, c, float(y[k.outputs.index(c.output)]),
                       list(outputs[c.output].classes))


def label_of(val: float, classes) -> Optional[str]:
    """The class label a classify output's value names (None: not a class index)."""
    if classes and not math.isnan(val) and float(val).is_integer() and 0 <= val < len(classes):
        return classes[int(val)]
    return None


def run_expects(module) -> Iterator[Result]:
    smap = SourceMap(module.text, module.path)
    for system, e, c, val, classes in evaluated(module):
        where = f"{module.path}:{c.span.line}:{c.span.col}" if c.span else module.path
        text = format_check(c)
        if check_passes(c, val, classes):
            yield Result(True, where, text)
        else:
            label = label_of(val, classes)
            got = label if label is not None else format_number(val)
            d = smap.diag(f"expect failed in system {system.name}: {c.output} is {got}, "
                          f"expected {text}", c.span)
            yield Result(False, where, text, d)
