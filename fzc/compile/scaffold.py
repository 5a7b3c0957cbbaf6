"""The fixed parts of a generated kernel module: the header, the helpers (an
import, or their source for a standalone module), the generic loops over the
Gaussian tables and the entry points around the kernel's body. codegen.py
writes the part that depends on the system."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import List

def float_text(v: float) -> str:
    if math.isnan(v):
        return "math.nan"
    if math.isinf(v):
        return "math.inf" if v > 0 else "-math.inf"
    return repr(float(v))


_PRELUDE = Path(__file__).parent / "prelude.py"
_HELPERS = ("_fma", "_nmin", "_nmax", "_sel", "pexp64", "pexp32", "interp", "sort_points",
            "agg_flags", "defuzz_centroid", "defuzz_bisector", "defuzz_maxima")


def prelude_text() -> str:
    """The helpers' source, for a standalone module."""
    text = _PRELUDE.read_text(encoding="utf-8")
    return text.split("# ---- EMBED: everything below is copied into generated modules ----\n", 1)[1]


def prelude_import() -> str:
    """The import of the helpers for a kernel in fzc's cache; the hash of their
    source is part of the text, so changed helpers give new kernel files."""
    digest = hashlib.sha256(_PRELUDE.read_bytes()).hexdigest()[:16]
    return (f"# helpers: fzc/compile/prelude.py, sha256 {digest}\n"
            f"from fzc.compile.prelude import {', '.join(_HELPERS)}\n")


# the exponentials of a chunk: one at a time for a single input, else vectorised
EXP_LOOP = ["    if m == 1:",
            "        for k in range(_EXP_ROWS.shape[0]):",
            "            W[_EXP_ROWS[k]] = _exp(W[_EXP_ROWS[k]])",
            "    else:",
            "        for k in range(_EXP_ROWS.shape[0]):",
            "            es = W[_EXP_ROWS[k]:_EXP_ROWS[k] + m]",
            "            for i in range(m):", "                es[i] = _exp(es[i])"]


def zero_loop(zero: str) -> List[str]:
    """The rows that accumulate a sum start at `zero`."""
    return ["    for k in range(_ZERO_ROWS.shape[0]):",
            "        W[_ZERO_ROWS[k]:_ZERO_ROWS[k] + m] = " + zero]


def table_loop(name: str, how: str) -> List[str]:
    """W[exp row] -= q for every entry (x row, centre, scales, exp row) of table
    `name`: one sample at a time for a single input, else vectorised over the
    chunk through row views (a computed signed index would defeat that)."""
    def sub(e):  # e - q, one rounding for t * t (an explicit fma: no fast-math)
        return f"_fma(-t, t, {e})" if how == "square" else f"{e} - abs(t)"

    head = [f"        c = theta[{name}[k, 1]]", f"        s1 = aux[{name}[k, 2]]",
            f"        s2 = aux[{name}[k, 2] + 1]"]
    return [
        "    if m == 1:", f"        for k in range({name}.shape[0]):"] + [
        "    " + h for h in head] + [
        f"            t = (W[{name}[k, 0]] - c) * s1 * s2",
        f"            W[{name}[k, 3]] = {sub('W[' + name + '[k, 3]]')}",
        "    else:", f"        for k in range({name}.shape[0]):"] + ["    " + h for h in head] + [
        f"            xs = W[{name}[k, 0]:{name}[k, 0] + m]",
        f"            es = W[{name}[k, 3]:{name}[k, 3] + m]",
        "            for i in range(m):", "                t = (xs[i] - c) * s1 * s2",
        f"                es[i] = {sub('es[i]')}"]


HEADER = '''\
"""{title}

{about}
Inputs: {inputs}.
Outputs: {outputs}.
theta: the system's {n_params} parameters in `module.parameters()` order.

numba functions (call them from numba code too; arrays C-contiguous, dtype {dtype}):
  prep_nb(theta) -> aux                    what the kernel derives from theta, once
  prep_into_nb(theta, aux)                 the same into aux (N_AUX,)
  evaluate_nb(x, theta, aux) -> y          one input vector (N_IN,) -> (N_OUT,)
  evaluate_into_nb(x, theta, aux, out, W)  the same into out; W = np.empty(N_W): no allocation
  single_nb(x, theta) -> y                 prep_nb + evaluate_nb
  batch_serial_nb(X, theta, aux, out)      out (N, N_OUT) from X (N, N_IN), one thread
  serial_nb(X, theta, aux, out, W)         the same in workspace W
  batch_parallel_nb(X, theta, aux, out)    the same over all cores
  population_nb(X, Theta, out)             out (P, N, N_OUT) for Theta (P, N_PARAMS)
  jobs_nb(X, Theta, A, out)                the same with A[p] = prep_nb(Theta[p]) given
"""

import math

import numpy as np
from llvmlite import ir as _llir
from numba import njit, prange, types
from numba.extending import intrinsic

# No fast-math: it would let NaN vanish (nnan) and make results depend on where
# the code is inlined (contract, arcp, reassoc), so k(x), batch and a numba
# caller's loop would differ in the last bits. Speed comes from vectorisation.
_exact = njit(cache=True, error_model="numpy")
_par = njit(cache=True, parallel=True, error_model="numpy")
'''


DRIVERS = '''\
# The Python API uses prep_into_nb, evaluate_into_nb, serial_nb and jobs_nb.
# serial_nb holds the kernel's body: numba re-optimises a callee's code in every
# caller's module, so the body is in one function that the others call.


@_exact
def prep_into_nb(theta, aux):
    """Fill aux (N_AUX,) with what the kernel derives from theta."""
    _prep_into(theta, aux)


_GROUP = 8  # chunks per parallel task


@_par
def jobs_nb(X, Theta, A, out):
    """out[p] (N, N_OUT) = outputs of the rows of X with Theta[p] and A[p] (its aux),
    for every p, over all cores."""
    n = X.shape[0]
    ng = (n + CH * _GROUP - 1) // (CH * _GROUP)
    for job in prange(Theta.shape[0] * ng):
        p = job // ng
        t = job - p * ng
        lo = t * CH * _GROUP
        hi = min(lo + CH * _GROUP, n)
        serial_nb(X[lo:hi], Theta[p], A[p], out[p][lo:hi], np.empty(N_W, _DT))


@_exact
def evaluate_into_nb(x, theta, aux, out, W):
    """out (N_OUT,) = outputs for x, in workspace W (N_W values): no allocation."""
    serial_nb(x.reshape((1, N_IN)), theta, aux, out.reshape((1, N_OUT)), W)


@_exact
def prep_nb(theta):
    """aux for theta: what the kernel derives from the parameters once."""
    aux = np.empty(N_AUX, _DT)
    _prep_into(theta, aux)
    return aux


@_exact
def evaluate_nb(x, theta, aux):
    """Outputs (N_OUT,) for one input vector x (N_IN,)."""
    out = np.empty(N_OUT, _DT)
    evaluate_into_nb(x, theta, aux, out, np.empty(N_W, _DT))
    return out


@_exact
def single_nb(x, theta):
    """Outputs for one input vector, from theta alone (prep_nb + evaluate_nb)."""
    return evaluate_nb(x, theta, prep_nb(theta))


@_exact
def batch_serial_nb(X, theta, aux, out):
    """out (N, N_OUT) = outputs of the rows of X (N, N_IN), on this thread."""
    serial_nb(X, theta, aux, out, np.empty(N_W, _DT))


@_exact
def batch_parallel_nb(X, theta, aux, out):
    """batch_serial_nb spread over the cores."""
    jobs_nb(X, theta.reshape((1, theta.shape[0])), aux.reshape((1, aux.shape[0])),
            out.reshape((1, out.shape[0], out.shape[1])))


@_exact
def population_nb(X, Theta, out):
    """out (P, N, N_OUT): the rows of X under each parameter vector Theta[p]."""
    A = np.empty((Theta.shape[0], N_AUX), _DT)
    for p in range(Theta.shape[0]):
        _prep_into(Theta[p], A[p])
    jobs_nb(X, Theta, A, out)
'''
