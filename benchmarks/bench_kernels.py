"""fzc's kernels against a hand-written numba kernel, plain numpy, pyfuzzylite 8
and simpful, for the paper's coordinator (rules/flc2.fz: 5 inputs, 10 rules, 2
outputs) and its avoidance controller (rules/flc1_avoid.fz: 7 inputs, 15 rules,
first order), in one process and on the same inputs.

    pip install -e .[benchmark]
    python benchmarks/bench_kernels.py                 # everything (a few minutes)
    python benchmarks/bench_kernels.py --quick         # smaller sizes, no compile timing

Prints evaluations per second for one call at a time (--single calls of k(x))
and for a batch (--batch rows), the ratios the goals are stated in, the largest
difference of each implementation from fzc's outputs (they compute the same
function), and the time of `fzc compile rules/flc2.fz` in a fresh process,
cold and with the kernel cache warm. Timings are the best of --repeat runs
(medians alongside); on a shared machine, compare ratios from one run.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import fzc  # noqa: E402
import handwritten as H  # noqa: E402
import peers  # noqa: E402

CONTROLLERS = {
    "flc2": (ROOT / "rules" / "flc2.fz", peers.FLC2_RANGES, H.arrays_flc2, H.flc2_batch,
             H.flc2_single, peers.numpy_flc2, peers.fuzzylite_flc2, peers.simpful_flc2),
    "avoid": (ROOT / "rules" / "flc1_avoid.fz", peers.AVOID_RANGES, H.arrays_avoid, H.avoid_batch,
              H.avoid_single, peers.numpy_avoid, peers.fuzzylite_avoid, peers.simpful_avoid),
}


def rate(f, n, repeat):
    """(best, median) calls of f per second, f doing n evaluations."""
    f()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return n / min(times), n / float(np.median(times))


def single_rate(f, xs, repeat):
    def loop():
        for x in xs:
            f(x)
    return rate(loop, len(xs), repeat)


def implementations(name, n_batch, n_single, n_slow, repeat):
    """Rows (implementation, batch rates, single rates, max |difference| from fzc)."""
    path, ranges, arrays, hand_batch, hand_single, np_f, fl_f, sf_f = CONTROLLERS[name]
    m = fzc.load(path)
    k = m.compile()
    k32 = m.compile(dtype="float32")
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.uniform(lo, hi, n_batch) for lo, hi in ranges])
    X32 = X.astype(np.float32)
    xs = [x.copy() for x in X[:n_single]]
    theta = k.theta
    hand_args = arrays(theta)
    out = np.empty((n_batch, len(k.outputs)))
    ref = k.batch(X)
    with contextlib.redirect_stdout(io.StringIO()):  # simpful talks
        numpy_f, fl_kernel, sf_kernel = np_f(theta), fl_f(theta), sf_f(theta)

    def diff(Y):
        Y = np.asarray(Y, dtype=float).reshape(-1, ref.shape[1])
        return float(np.nanmax(np.abs(Y - ref[: Y.shape[0]])))

    hand_batch(X, *hand_args, out)
    rows = [
        ("fzc", rate(lambda: k.batch(X), n_batch, repeat), single_rate(k, xs, repeat), 0.0),
        ("fzc float32", rate(lambda: k32.batch(X32), n_batch, repeat),
         single_rate(k32, [x.astype(np.float32) for x in xs], repeat), diff(k32.batch(X32))),
        ("hand-written numba", rate(lambda: hand_batch(X, *hand_args, out), n_batch, repeat),
         single_rate(lambda x: hand_single(x, *hand_args), xs, repeat), diff(out)),
        ("numpy", rate(lambda: numpy_f(X), n_batch, repeat),
         single_rate(numpy_f, xs[:n_slow], repeat), diff(numpy_f(X))),
        ("pyfuzzylite 8", rate(lambda: fl_kernel(X), n_batch, max(1, repeat // 2)),
         single_rate(fl_kernel, xs[: n_slow], max(1, repeat // 2)), diff(fl_kernel(X[:20000]))),
    ]
    with contextlib.redirect_stdout(io.StringIO()):
        few = X[: max(1, n_slow // 10)]
        rows.append(("simpful", rate(lambda: sf_kernel(few), len(few), 1),
                     single_rate(sf_kernel, xs[: max(1, n_slow // 10)], 1), diff(sf_kernel(few))))
    return rows


def report(name, rows):
    by = {r[0]: r for r in rows}
    print(f"\n{name}: evaluations per second (best of runs; median in brackets)")
    print(f"  {'implementation':<20} {'batch':>22} {'one call at a time':>28} {'max |diff|':>11}")
    for impl, (b, bm), (s, sm), d in rows:
        print(f"  {impl:<20} {b / 1e6:>9.2f} M/s ({bm / 1e6:6.2f}) {1e6 / s:>10.2f} us/call "
              f"({1e6 / sm:7.2f}) {d:>11.2g}")
    fz, hand, fl = by["fzc"], by["hand-written numba"], by["pyfuzzylite 8"]
    print(f"  batch: fzc / hand-written = {fz[1][0] / hand[1][0]:.2f}x, fzc / pyfuzzylite = "
          f"{fz[1][0] / fl[1][0]:.0f}x, fzc float32 / fzc = {by['fzc float32'][1][0] / fz[1][0]:.2f}x")
    print(f"  one call: fzc time / hand-written time = {hand[2][0] / fz[2][0]:.2f}, "
          f"pyfuzzylite time / fzc time = {fz[2][0] / fl[2][0]:.0f}x")


def compile_times():
    """Seconds of `fzc compile rules/flc2.fz` in fresh processes."""
    tmp = Path(tempfile.mkdtemp(prefix="fzc-bench-"))
    env = dict(os.environ, FZC_CACHE_DIR=str(tmp / "kernels"), NUMBA_CACHE_DIR=str(tmp / "numba"))
    cmd = [sys.executable, "-m", "fzc", "compile", str(ROOT / "rules" / "flc2.fz")]

    def run(e):
        t = time.perf_counter()
        subprocess.run(cmd, env=e, check=True, capture_output=True)
        return time.perf_counter() - t

    cold_all = run(env)  # nothing cached: fzc's helpers and the kernel
    warm = min(run(env) for _ in range(3))
    cold_kernel = run(dict(env, FZC_CACHE_DIR=str(tmp / "kernels2")))  # helpers cached
    print(f"\nfzc compile rules/flc2.fz in a fresh process: cold {cold_all:.2f} s (nothing cached), "
          f"{cold_kernel:.2f} s (new kernel, fzc's helpers cached), warm {warm:.2f} s")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--batch", type=int, default=1_000_000, help="rows of the batch")
    ap.add_argument("--single", type=int, default=10_000, help="single calls timed")
    ap.add_argument("--slow", type=int, default=200, help="single calls for the slow peers")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="100k rows, 2000 calls, no compile timing")
    ap.add_argument("--controllers", default="flc2,avoid")
    a = ap.parse_args(argv)
    if a.quick:
        a.batch, a.single, a.repeat = 100_000, 2000, 3
    import numba

    print(f"numba {numba.__version__}, {numba.config.NUMBA_NUM_THREADS} threads; "
          f"batch {a.batch} rows, {a.single} single calls")
    for name in a.controllers.split(","):
        report(name, implementations(name, a.batch, a.single, a.slow, a.repeat))
    if not a.quick:
        compile_times()


if __name__ == "__main__":
    main()
