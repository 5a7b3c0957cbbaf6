"""Simulator speed: the issue's budgets, and the compiled step against plain numpy.

    python benchmarks/bench_sim.py [--quick] [--parts 1,2,3,4]

1. one phase-3 episode (worlds/phase3.toml: 4 robots, 30 obstacles) on one
   core, fuzzy controllers included (budget 15 ms for ~900 steps);
2. a 30-robot episode capped at 900 steps (worlds/test_a.toml; budget 0.4 s);
3. a population of 50 FLC2 candidates on phase 3 with 1 and 2 threads
   (budget: near 2x; `numba.set_num_threads` sets how many threads run the
   candidates), checking the results are bitwise the same;
4. the same steps in plain numpy (benchmarks/sim_numpy.py), with fzc's numpy
   reference evaluator and with the compiled kernels' batch for the fuzzy
   part, per step, and the ratio to the compiled episode; the numpy run's
   trajectories are checked against the compiled ones;
5. the episode's fuzzy calls, one input row each, on the scans of a recorded
   phase-3 episode: through the kernel's single-row path (call_nb, what the
   episode calls) against its batch path with one row (evaluate_into_nb, what
   it called before), checking they give the same bits.

Times are the minimum of several runs (other work on the machine only ever
adds time); compile and cache loading happen before timing.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from fzc.sim import Controllers, Options, load_world, run_episode, run_population  # noqa: E402


def best(f, repeat):
    f()
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--parts", default="1,2,3,4,5", help="which measurements (1-5)")
    args = ap.parse_args(argv)
    parts = {int(p) for p in args.parts.split(",")}
    rep = 3 if args.quick else 9

    ctl = Controllers.from_dir(ROOT / "rules")
    p3 = load_world(ROOT / "worlds" / "phase3.toml")
    opts = Options()
    r = run_episode(p3, ctl, opts, record=False)
    print(f"numba {numba.__version__}, {numba.config.NUMBA_NUM_THREADS} cores")

    numba.set_num_threads(1)
    t = best(lambda: run_episode(p3, ctl, opts, record=False), rep)
    if 1 in parts:
        part1(p3, ctl, r, t, rep)
    ta = dataclasses.replace(load_world(ROOT / "worlds" / "test_a.toml"), max_steps=900)
    ra = run_episode(ta, ctl, opts, record=False)
    t30 = best(lambda: run_episode(ta, ctl, opts, record=False), max(3, rep // 3))
    if 2 in parts:
        print(f"\n2. 30 robots (test_a), {ra.steps} steps, one core: {t30 * 1e3:.1f} ms "
              f"({t30 * 1e6 / sum(x.steps for x in ra.robots):.2f} us per robot-step; "
              f"budget 400 ms)")
        # fzc's stack (`fzc sim`'s default): lanes and the hold (world keys) and the
        # episode options; the same team, so the ratio is what the stack costs a step
        from fzc.sim.stack import OPTIONS, apply

        tf = apply(ta, "fzc")
        of = dataclasses.replace(opts, **OPTIONS["fzc"])
        rf = run_episode(tf, ctl, of, record=False)
        tff = best(lambda: run_episode(tf, ctl, of, record=False), max(3, rep // 3))
        per, per_f = (t30 / sum(x.steps for x in ra.robots),
                      tff / sum(x.steps for x in rf.robots))
        print(f"   fzc's stack (fzc sim's default), {rf.steps} steps: {tff * 1e3:.1f} ms "
              f"({per_f * 1e6:.2f} us per robot-step, {per_f / per:.2f}x the paper's)")
    if 3 in parts:
        part3(p3, ctl, rep)
    if 4 in parts:
        part4(p3, ta, ctl, opts, r, t, ra, t30, rep, args.quick)
    if 5 in parts:
        part5(p3, ctl, rep)


def part5(p3, ctl, rep):
    """Per-call cost of the two single-row entry points, same process, same rows."""
    from numba import njit

    rec = run_episode(p3, ctl, Options())
    scans = np.concatenate([x.lidar for x in rec.robots])  # (robot-steps, sectors)
    rows = {"avoid": scans,  # the scan, as FLC1's avoidance controller reads it
            "select": np.column_stack([scans, scans.min(axis=1),  # 9 inputs of scan scale
                                       scans.max(axis=1)]),
            "flc2": np.random.default_rng(0).uniform(0, 400, (len(scans), 5))}
    print(f"\n5. one fuzzy call per row ({len(scans)} rows from a phase-3 episode), one core:")
    numba.set_num_threads(1)
    for role, k in zip(rows, ctl.kernels):
        mod = sys.modules[k.evaluate_into_nb.py_func.__module__]
        X = np.ascontiguousarray(rows[role][:, :len(k.inputs)])
        th = np.ascontiguousarray(k.theta)
        aux = k.prep_nb(th)
        nw = int(k.workspace_size)
        S = np.concatenate([th, aux, np.empty(nw)])
        ev, cn = mod.evaluate_into_nb, mod.call_nb

        @njit
        def batch_path(X, th, aux, out, W):
            for i in range(X.shape[0]):
                ev(X[i], th, aux, out[i], W)

        @njit
        def row_path(X, S, out):
            for i in range(X.shape[0]):
                cn(X[i], S, out[i])

        o1 = np.empty((len(X), len(k.outputs)))
        o2 = np.empty_like(o1)
        W = np.empty(nw)
        tb = best(lambda: batch_path(X, th, aux, o1, W), rep)
        tr = best(lambda: row_path(X, S, o2), rep)
        same = np.array_equal(o1, o2, equal_nan=True)
        print(f"   {role:<8} evaluate_into_nb {tb / len(X) * 1e9:6.0f} ns, call_nb "
              f"{tr / len(X) * 1e9:6.0f} ns a call: {tb / tr:.1f}x; the same bits: {same}")


def part1(p3, ctl, r, t, rep):
    robot_steps = sum(x.steps for x in r.robots)
    per900 = t / r.steps * 900
    print(f"\n1. phase 3 (4 robots, {len(p3.obstacles)} obstacles), one core: {r.steps} steps, "
          f"{t * 1e3:.2f} ms ({t * 1e6 / robot_steps:.2f} us per robot-step); "
          f"scaled to 900 steps: {per900 * 1e3:.2f} ms (budget 15 ms)")
    p3_900 = dataclasses.replace(p3, max_steps=900)
    r9 = run_episode(p3_900, ctl, Options(coordination=False), record=False)
    t9 = best(lambda: run_episode(p3_900, ctl, Options(coordination=False), record=False), rep)
    print(f"   the same map without FLC2 (runs longer): {r9.steps} steps, {t9 * 1e3:.2f} ms")


def part3(p3, ctl, rep):
    k2 = ctl.kernels[2]
    Th = k2.theta[None, :] * np.random.default_rng(0).uniform(0.8, 1.2, (50, k2.theta.size))
    numba.set_num_threads(1)
    one = run_population(p3, ctl, Th, "flc2")
    t1 = best(lambda: run_population(p3, ctl, Th, "flc2"), max(3, rep // 3))
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    two = run_population(p3, ctl, Th, "flc2")
    t2 = best(lambda: run_population(p3, ctl, Th, "flc2"), max(3, rep // 3))
    same = all(np.array_equal(getattr(one, k), getattr(two, k), equal_nan=True)
               for k in ("arrival", "path_length", "collisions", "steps"))
    print(f"\n3. population of 50 (phase 3, FLC2 candidates): 1 thread {t1 * 1e3:.0f} ms, "
          f"{numba.get_num_threads()} threads {t2 * 1e3:.0f} ms: {t1 / t2:.2f}x; "
          f"bitwise the same: {same} (threads calling the episode, the GIL released)")


def part4(p3, ta, ctl, opts, r, t, ra, t30, rep, quick):
    import sim_numpy

    numba.set_num_threads(1)
    w = p3.arrays
    o = opts.numbers(ctl.avoid_scale)
    refs = [ctl_ref(f) for f in ("flc1_avoid.fz", "flc1_select.fz", "flc2.fz")]
    kb = [k.batch for k in ctl.kernels]
    steps = 60 if quick else 200
    poses, _ = sim_numpy.episode(w, o, *kb, steps=steps)
    rec = run_episode(p3, ctl, opts)
    dev = max(float(np.nanmax(np.abs(poses[: min(steps, x.steps) + 1, i, :2]
                                     - x.trajectory[: min(steps, x.steps) + 1, :2])))
              for i, x in enumerate(rec.robots))
    tk = best(lambda: sim_numpy.episode(w, o, *kb, steps=steps), max(2, rep // 4)) / steps
    tr = best(lambda: sim_numpy.episode(w, o, *refs, steps=steps), 2) / steps
    tn = t / r.steps
    print(f"\n4. plain numpy step, phase 3 (per step, {steps} steps; trajectories within "
          f"{dev:.1e} m of the compiled ones):")
    print(f"   compiled episode          {tn * 1e6:9.1f} us")
    print(f"   numpy + compiled kernels  {tk * 1e6:9.1f} us  ({tk / tn:.0f}x slower)")
    print(f"   numpy + numpy reference   {tr * 1e6:9.1f} us  ({tr / tn:.0f}x slower)")
    wa = ta.arrays
    tka = best(lambda: sim_numpy.episode(wa, o, *kb, steps=40), 2) / 40
    tna = t30 / ra.steps
    print(f"   30 robots: compiled {tna * 1e6:.1f} us, numpy + compiled kernels "
          f"{tka * 1e6:.1f} us per step ({tka / tna:.0f}x)")


def ctl_ref(name):
    from fzc import load

    return load(ROOT / "rules" / name).compile(backend="reference").batch


if __name__ == "__main__":
    main()
