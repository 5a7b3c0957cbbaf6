"""Hand-written numba kernels of the paper's two TSK controllers, the yardstick
for fzc's generated ones (docs/performance-notes.md: "a straightforward
hand-written numba kernel (prange, fastmath)").

Each takes its parameters as arrays (centres C and widths S per (input, rule),
consequents Z) so it can be fed the same values as fzc's kernel; `arrays_*`
builds them from a loaded module's parameter vector. Output clipping and the
NaN default for "no rule fires" are done as the .fz files say.
"""

import math

import numpy as np
from numba import njit, prange


@njit(fastmath=True, cache=True)
def _flc2_one(x, C, S, Z, out):
    n0 = 0.0
    n1 = 0.0
    den = 0.0
    for r in range(C.shape[1]):
        w = 1.0
        for j in range(5):
            t = (x[j] - C[j, r]) / S[j, r]
            w *= math.exp(-t * t)
        n0 += w * Z[r, 0]
        n1 += w * Z[r, 1]
        den += w
    if den == 0.0:
        out[0] = np.nan
        out[1] = np.nan
    else:
        out[0] = min(max(n0 / den, 0.5), 1.5)
        out[1] = min(max(n1 / den, 0.5), 1.5)


@njit(fastmath=True, cache=True)
def flc2_single(x, C, S, Z):
    out = np.empty(2)
    _flc2_one(x, C, S, Z, out)
    return out


@njit(parallel=True, fastmath=True, cache=True)
def flc2_batch(X, C, S, Z, out):
    for i in prange(X.shape[0]):
        _flc2_one(X[i], C, S, Z, out[i])


def arrays_flc2(theta):
    """flc2's parameter vector (module order) as (C, S, Z)."""
    terms = np.asarray(theta[:100]).reshape(5, 10, 2)
    return (np.ascontiguousarray(terms[:, :, 0]), np.ascontiguousarray(terms[:, :, 1]),
            np.ascontiguousarray(np.asarray(theta[100:120]).reshape(10, 2)))


# avoid: rules 1-5 read (L1, L2, L3), 6-10 (L3, L4, L5), 11-15 mirror 1-5 on
# (L7, L6, L5) with the consequent negated. Terms: 30 gauss on one domain.
_READS = np.array([[0, 1, 2]] * 5 + [[2, 3, 4]] * 5 + [[6, 5, 4]] * 5)
_SOURCE = np.array(list(range(10)) + list(range(5)))  # rule -> written rule
_SIGN = np.array([1.0] * 10 + [-1.0] * 5)


@njit(fastmath=True, cache=True)
def _avoid_one(x, C, S, K, reads, source, sign):
    num = 0.0
    den = 0.0
    for r in range(15):
        q = source[r]
        w = 1.0
        z = K[q, 0]
        for j in range(3):
            v = x[reads[r, j]]
            t = (v - C[q, j]) / S[q, j]
            w *= math.exp(-t * t)
            z += K[q, j + 1] * v
        num += w * z * sign[r]
        den += w
    if den == 0.0:
        return np.nan
    return min(max(num / den, -90.0), 90.0)


@njit(fastmath=True, cache=True)
def avoid_single(x, C, S, K):
    out = np.empty(1)
    out[0] = _avoid_one(x, C, S, K, _READS, _SOURCE, _SIGN)
    return out


@njit(parallel=True, fastmath=True, cache=True)
def avoid_batch(X, C, S, K, out):
    for i in prange(X.shape[0]):
        out[i, 0] = _avoid_one(X[i], C, S, K, _READS, _SOURCE, _SIGN)


def arrays_avoid(theta):
    """avoid's parameter vector (module order) as (C, S, K): 30 terms then 10 x 4 coefficients."""
    terms = np.asarray(theta[:60]).reshape(10, 3, 2)
    return (np.ascontiguousarray(terms[:, :, 0]), np.ascontiguousarray(terms[:, :, 1]),
            np.ascontiguousarray(np.asarray(theta[60:100]).reshape(10, 4)))
