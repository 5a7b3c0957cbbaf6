"""The entry point behind `k(x)`: one input vector, with the fewest arguments
and no array views.

From Python, what a call costs is mostly numba's dispatch: about 55 ns per
array argument, and each view made inside (a reshape, a slice) costs atomics
on its reference count. So `call_nb(x, S, out)` takes the parameters, their
derived values and the workspace as one array S = theta | aux | W, and its
body is the kernel's own body (serial_nb's) specialised to one row: rows
`X[lo + i, j]` become `x[j]`, `theta[k]`, `aux[k]` and `W[k]` become `S[...]`
at fixed offsets, and the Gaussian tables, where short (`_UNROLL_MAX`), are
written out entry by entry.
Every operation is the one serial_nb does, in the same order, so the bits
are the same. Where the body hands whole arrays to a helper (Mamdani
outputs), call_nb calls serial_nb on views instead.

call_nb returns False, computing nothing, when an array has the wrong length
(numba does not check bounds), so the caller can raise a clear error.
"""

from __future__ import annotations

import re
from typing import List, Sequence, Tuple

from .scaffold import EXP_LOOP, table_loop, zero_loop

# Table entries written out; a longer table keeps its loop (the same operations in
# the same order, so the same bits). Written out, an entry saves a few ns a call and
# costs numba ever more compile time as the function grows: 6 inputs x 50 rules (300
# entries) compiled in 39 s written out against 8 s with the loop, 100 rules in 250 s
# against 9 s, for about 1 us more a k(x) (benchmarks/bench_compile.py). The
# paper's controllers (12-50 entries) stay written out.
_UNROLL_MAX = 64
_NAMES = re.compile(r"\b(theta|aux|W)\[")
_BARE = re.compile(r"\b(theta|aux|W|X|out)\b(?!\[)")


def _closing(text: str, start: int) -> int:
    """Index of the bracket closing the one opened just before `start`."""
    depth = 1
    for j in range(start, len(text)):
        if text[j] in "[(":
            depth += 1
        elif text[j] in "])":
            depth -= 1
            if depth == 0:
                return j
    raise ValueError(f"unbalanced brackets in generated line: {text!r}")


def _split_slice(inner: str) -> List[str]:
    """The parts of an index between top-level colons."""
    parts, depth, last = [], 0, 0
    for j, ch in enumerate(inner):
        if ch in "[(":
            depth += 1
        elif ch in "])":
            depth -= 1
        elif ch == ":" and depth == 0:
            parts.append(inner[last:j])
            last = j + 1
    return parts + [inner[last:]]


def _into_s(line: str, offsets: dict) -> str:
    """theta[...], aux[...] and W[...] as _S[offset + ...] (slices too)."""
    out, pos = [], 0
    while True:
        m = _NAMES.search(line, pos)
        if not m:
            return "".join(out) + line[pos:]
        close = _closing(line, m.end())
        inner = _into_s(line[m.end():close], offsets)
        off = offsets[m.group(1)]
        parts = [p.strip() for p in _split_slice(inner)]
        index = ":".join(f"{off} + {p}" if off and p else p for p in parts)
        out.append(line[pos:m.start()] + f"_S[{index}]")
        pos = close + 1


def _unrolled(table: Sequence[Tuple[int, int, int, int]], how: str) -> List[str]:
    lines = []
    for x_row, centre, scale, e_row in table:
        lines.append(f"    t = (W[{x_row}] - theta[{centre}]) * aux[{scale}] * aux[{scale + 1}]")
        q = f"_fma(-t, t, W[{e_row}])" if how == "square" else f"W[{e_row}] - abs(t)"
        lines.append(f"    W[{e_row}] = {q}")
    return lines


def _specialise(body: List[str], gen) -> List[str]:
    """serial_nb's chunk body for m == 1, with the tables written out."""
    blocks = []
    for name, table, how in (("_Q_SQUARE", gen.q_square, "square"), ("_Q_ABS", gen.q_abs, "abs")):
        if table and len(table) <= _UNROLL_MAX:
            blocks.append((table_loop(name, how), _unrolled(table, how)))
    if gen.exp_rows and len(gen.exp_rows) <= _UNROLL_MAX:
        blocks.append((EXP_LOOP, [f"    W[{r}] = _exp(W[{r}])" for r in gen.exp_rows]))
    if gen.zero_rows and len(gen.zero_rows) <= _UNROLL_MAX:
        blocks.append((zero_loop(gen.c(0.0)), [f"    W[{r}] = {gen.c(0.0)}" for r in gen.zero_rows]))
    out, i = [], 0
    while i < len(body):
        for old, new in blocks:
            if body[i:i + len(old)] == old:
                out += new
                i += len(old)
                break
        else:
            out.append(body[i])
            i += 1
    return out


def row_entry(gen, pre: List[str], body: List[str]) -> str:
    """The text of call_nb for a generator `gen` whose serial_nb holds the hoisted
    lines `pre` and the chunk body `body` (both indented by four spaces)."""
    n_params, n_aux = gen.low.n_params, max(gen.n_aux, 1)
    offsets = {"theta": 0, "aux": n_params, "W": n_params + n_aux}
    head = ["@_exact", "def call_nb(_x, _S, _out):",
            '    """k(x): outputs _out (N_OUT,) for one input vector _x (N_IN,), with',
            "    _S = theta | aux | W (N_PARAMS + N_AUX + N_W values); False, computing",
            '    nothing, when an array has the wrong length."""',
            "    if _x.shape[0] != N_IN or _out.shape[0] != N_OUT or "
            "_S.shape[0] != N_PARAMS + N_AUX + N_W:",
            "        return False"]
    lines = []
    for line in pre + ["    lo = 0", "    m = 1"] + _specialise(body, gen):
        if line.lstrip().startswith("#"):
            continue
        line = line.replace("X[lo + i, ", "_x[").replace("out[lo + i, ", "_out[")
        lines.append(_into_s(line, offsets))
    if any(_BARE.search(ln) for ln in lines):  # whole arrays handed on: views
        lines = ["    serial_nb(_x.reshape((1, N_IN)), _S[:N_PARAMS], "
                 "_S[N_PARAMS:N_PARAMS + N_AUX],",
                 "              _out.reshape((1, N_OUT)), _S[N_PARAMS + N_AUX:])"]
    return "\n".join(head + lines + ["    return True"])
