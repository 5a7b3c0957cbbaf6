"""Runtime helpers that every generated kernel module carries with it.

Kernels compiled into fzc's cache import these helpers from here, so they are
compiled once per machine (numba's disk cache beside this file) and not once
per system: that is most of a small system's compile time. A standalone
export (`fzc compile -o`) carries a copy of the text below the EMBED marker
instead, so it needs only numpy and numba.

Why each helper exists (docs/performance-notes.md):
- numba's exp is a scalar libm call, so a kernel is bound by it; `pexp64` /
  `pexp32` are polynomial exps that LLVM vectorises. pexp64: range reduction
  by ln 2 (Cody-Waite), a degree-13 Taylor polynomial on |r| <= ln2/2, 2^k
  assembled from bits in two halves (so subnormal results and overflow to inf
  come out right); at most 2 ulp from libm over the whole double range.
  pexp32: the same with a degree-7 polynomial, relative error below 4e-7.
  NaN gives NaN, -inf gives 0, +inf gives inf.
- `interp` is numpy.interp's algorithm for one point (`discrete` terms).
- The Mamdani defuzzifiers work on one aggregate (the grid values of one
  sample); the bisector's total is numpy's pairwise sum, so ties are decided
  as the reference evaluator decides them.
- `_fma` is an explicit fused multiply-add for the exps' polynomials: no
  fast-math anywhere, so the same input gives the same bits in scalar code,
  vector code and a numba caller's loop.
"""

import math

import numpy as np
from llvmlite import ir as _llir
from numba import njit, types
from numba.extending import intrinsic

_exact = njit(cache=True, error_model="numpy")  # no fast-math: see codegen.HEADER

# ---- EMBED: everything below is copied into generated modules ----


@intrinsic
def _f64_from_bits(typingctx, bits):
    """Reinterpret an int64 as the float64 with the same bits."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], _llir.DoubleType())
    return types.float64(types.int64), codegen


@intrinsic
def _f32_from_bits(typingctx, bits):
    """Reinterpret an int32 as the float32 with the same bits."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], _llir.FloatType())
    return types.float32(types.int32), codegen


@intrinsic
def _fma(typingctx, a, b, c):
    """a * b + c with one rounding (llvm.fma): the same bits in scalar and vector code."""
    def codegen(context, builder, signature, args):
        t = args[0].type
        fn = builder.module.declare_intrinsic("llvm.fma", [t], _llir.FunctionType(t, [t, t, t]))
        return builder.call(fn, args)
    return a(a, a, a), codegen


def _common_float(*vs):
    """The float type two numbers are chosen between in (the wider float of them,
    float64 for two integers), or None when one is not a number."""
    if not all(isinstance(v, (types.Float, types.Integer)) for v in vs):
        return None
    floats = [v for v in vs if isinstance(v, types.Float)]
    return max(floats, key=lambda v: v.bitwidth) if floats else types.float64


def _select_by(op):
    """An intrinsic for numpy.minimum (op "<") or numpy.maximum (">") of two numbers:
    x if x op y or x is NaN, else y, as one fcmp-fcmp-select. Written as a ternary the
    generated kernels gave numba two basic blocks each, and a rule condition of a
    thousand terms so many blocks that numba's SSA pass ran out of recursion (and a
    few thousand out of memory); a select is no block at all."""
    def typer(typingctx, x, y):
        t = _common_float(x, y)
        if t is None:
            return None

        def codegen(context, builder, signature, args):
            a = context.cast(builder, args[0], signature.args[0], t)
            b = context.cast(builder, args[1], signature.args[1], t)
            take = builder.or_(builder.fcmp_ordered(op, a, b), builder.fcmp_unordered("uno", a, a))
            return builder.select(take, a, b)
        return t(x, y), codegen
    return typer


_nmin = intrinsic(_select_by("<"))
_nmax = intrinsic(_select_by(">"))


@intrinsic
def _sel(typingctx, c, x, y):
    """x if c else y, both already computed, as one select (no basic blocks for numba,
    see _select_by): for choices between cheap values that are safe to compute either
    way (the kernels run with numpy's error model: 1 / 0 is inf, not an error)."""
    t = _common_float(x, y)
    if not isinstance(c, types.Boolean) or t is None:
        return None

    def codegen(context, builder, signature, args):
        a = context.cast(builder, args[1], signature.args[1], t)
        b = context.cast(builder, args[2], signature.args[2], t)
        return builder.select(args[0], a, b)
    return t(c, x, y), codegen


_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10


@_exact
def pexp64(a):
    """exp(a) in float64 that vectorises: <= 2 ulp from libm, NaN and +-inf kept."""
    t = a * _LOG2E
    t = t if t > -1100.0 else -1100.0  # keeps NaN and inf out of the integer part
    t = t if t < 1100.0 else 1100.0
    kf = math.floor(t + 0.5)
    r = (a - kf * _LN2_HI) - kf * _LN2_LO
    p = 1.0 / 6227020800.0
    p = _fma(p, r, 1.0 / 479001600.0)
    p = _fma(p, r, 1.0 / 39916800.0)
    p = _fma(p, r, 1.0 / 3628800.0)
    p = _fma(p, r, 1.0 / 362880.0)
    p = _fma(p, r, 1.0 / 40320.0)
    p = _fma(p, r, 1.0 / 5040.0)
    p = _fma(p, r, 1.0 / 720.0)
    p = _fma(p, r, 1.0 / 120.0)
    p = _fma(p, r, 1.0 / 24.0)
    p = _fma(p, r, 1.0 / 6.0)
    p = _fma(p, r, 0.5)
    p = _fma(p, r, 1.0)
    p = _fma(p, r, 1.0)
    k = np.int64(kf)
    k1 = k >> 1
    y = (p * _f64_from_bits((k1 + 1023) << 52)) * _f64_from_bits((k - k1 + 1023) << 52)
    y = 0.0 if a < -746.0 else y
    y = math.inf if a > 710.0 else y
    return y


_F32_LOG2E = np.float32(1.4426950408889634)
_F32_LN2_HI = np.float32(0.693359375)
_F32_LN2_LO = np.float32(-2.12194440e-4)
_F32_LIM = np.float32(200.0)
_F32_HALF = np.float32(0.5)
_F32_ONE = np.float32(1.0)
_F32_ZERO = np.float32(0.0)
_F32_INF = np.float32(np.inf)
_F32_UNDER = np.float32(-104.0)
_F32_OVER = np.float32(89.0)
_F32_C = tuple(np.float32(1.0 / math.factorial(n)) for n in range(8))
_I32_ONE = np.int32(1)
_I32_BIAS = np.int32(127)
_I32_SHIFT = np.int32(23)


@_exact
def pexp32(a):
    """exp(a) in float32 that vectorises: relative error below 4e-7."""
    t = a * _F32_LOG2E
    t = t if t > -_F32_LIM else -_F32_LIM
    t = t if t < _F32_LIM else _F32_LIM
    kf = np.floor(t + _F32_HALF)
    r = (a - kf * _F32_LN2_HI) - kf * _F32_LN2_LO
    p = _F32_C[7]
    p = _fma(p, r, _F32_C[6])
    p = _fma(p, r, _F32_C[5])
    p = _fma(p, r, _F32_C[4])
    p = _fma(p, r, _F32_C[3])
    p = _fma(p, r, _F32_C[2])
    p = _fma(p, r, _F32_C[1])
    p = _fma(p, r, _F32_C[0])
    k = np.int32(kf)
    k1 = k >> _I32_ONE
    y = ((p * _f32_from_bits((k1 + _I32_BIAS) << _I32_SHIFT))
         * _f32_from_bits((k - k1 + _I32_BIAS) << _I32_SHIFT))
    y = _F32_ZERO if a < _F32_UNDER else y
    y = _F32_INF if a > _F32_OVER else y
    return y


@_exact
def interp(x, pts, base, n):
    """numpy.interp(x, xp, fp) for one x; xp = pts[base:base+n], fp = pts[base+n:base+2n]
    (xp sorted). NaN gives NaN."""
    if x != x:
        return x
    if n == 1 or x < pts[base]:
        return pts[base + n]
    if x >= pts[base + n - 1]:
        return pts[base + 2 * n - 1]
    j = 0
    while pts[base + j + 1] <= x:
        j += 1
    xj = pts[base + j]
    fj = pts[base + n + j]
    if xj == x:
        return fj
    fj1 = pts[base + n + j + 1]
    slope = (fj1 - fj) / (pts[base + j + 1] - xj)
    y = slope * (x - xj) + fj
    if y != y:
        y = slope * (x - pts[base + j + 1]) + fj1
        if y != y and fj1 == fj:
            y = fj
    return y


@_exact
def agg_flags(agg, R):
    """(any NaN, all zero) of an aggregate."""
    nan = False
    zero = True
    for g in range(R):
        a = agg[g]
        if a != a:
            nan = True
        if a != 0.0:
            zero = False
    return nan, zero


@_exact
def defuzz_centroid(agg, grid, R):
    num = 0.0
    den = 0.0
    for g in range(R):
        num += grid[g] * agg[g]
        den += agg[g]
    return num / den


@_exact
def _pairwise_block(a, lo, n):
    """numpy's pairwise sum of a[lo:lo+n] for n <= 128 (8 accumulators)."""
    if n < 8:
        s = 0.0
        for i in range(n):
            s += a[lo + i]
        return s
    r0 = a[lo]
    r1 = a[lo + 1]
    r2 = a[lo + 2]
    r3 = a[lo + 3]
    r4 = a[lo + 4]
    r5 = a[lo + 5]
    r6 = a[lo + 6]
    r7 = a[lo + 7]
    i = 8
    while i < n - (n % 8):
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    s = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        s += a[lo + i]
        i += 1
    return s


@_exact
def _pairwise(a, n):
    """numpy's pairwise sum of a[:n]: blocks of <= 128, halves split at a multiple
    of 8, left + right. Written as a walk with an explicit stack because numba
    cannot load a cached recursive function."""
    los = np.empty(64, np.int64)
    ns = np.empty(64, np.int64)
    phase = np.zeros(64, np.int64)
    left = np.empty(64)
    los[0] = 0
    ns[0] = n
    top = 0
    value = 0.0
    while top >= 0:
        m = ns[top]
        if m <= 128:
            value = _pairwise_block(a, los[top], m)
            top -= 1
            continue
        half = m // 2
        half -= half % 8
        if phase[top] == 0:
            phase[top] = 1
            top += 1
            los[top] = los[top - 1]
            ns[top] = half
            phase[top] = 0
        elif phase[top] == 1:
            left[top] = value
            phase[top] = 2
            top += 1
            los[top] = los[top - 1] + half
            ns[top] = m - half
            phase[top] = 0
        else:
            value = left[top] + value
            top -= 1
    return value


@_exact
def defuzz_bisector(agg, grid, R):
    """The grid point whose running area fraction is nearest 1/2 (mean on ties)."""
    total = _pairwise(agg, R)
    acc = 0.0
    best = math.inf
    s = 0.0
    c = 0
    for g in range(R):
        acc += agg[g]
        d = abs(acc / total - 0.5)
        if d < best:
            best = d
            s = grid[g]
            c = 1
        elif d == best:
            s += grid[g]
            c += 1
    return s / c


@_exact
def defuzz_maxima(agg, grid, R, mode):
    """mode 0: mean, 1: smallest, 2: largest of the grid points where the
    aggregate is positive and at its maximum."""
    top = -math.inf
    for g in range(R):
        if agg[g] > top:
            top = agg[g]
    s = 0.0
    c = 0
    first = math.inf
    last = -math.inf
    if top > 0.0:
        for g in range(R):
            if agg[g] == top:
                y = grid[g]
                s += y
                c += 1
                if y < first:
                    first = y
                if y > last:
                    last = y
    if mode == 1:
        return first
    if mode == 2:
        return last
    return s / c if c > 0 else math.nan


@_exact
def sort_points(pts, base, n):
    """Sort the points (pts[base:base+n], pts[base+n:base+2n]) by x, stably
    (insertion sort: a discrete term has a handful of points)."""
    for i in range(1, n):
        x = pts[base + i]
        y = pts[base + n + i]
        j = i - 1
        while j >= 0 and pts[base + j] > x:
            pts[base + j + 1] = pts[base + j]
            pts[base + n + j + 1] = pts[base + n + j]
            j -= 1
        pts[base + j + 1] = x
        pts[base + n + j + 1] = y
