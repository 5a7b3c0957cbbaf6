"""A `World` as the arrays the compiled episode reads (`Arrays`), and the
episode's options as numbers (`Opts`).

Obstacles become segments grouped per obstacle (a polygon's edges, a lone
segment, each wall) with a bounding box for culling, and discs. A moving
obstacle's displacement is tabulated for steps 0..max_steps up front
(`offs[t, m]`), as is the target of every step, so the compiled loop does no
bookkeeping of motions or target changes. Lidar noise is drawn here too, from
the world's seed (a stream per robot), once for all candidates of a population (common random
numbers: candidates differ by their parameters only).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from . import geometry as geo

Arrays = namedtuple("Arrays", [
    "seg", "grp", "gbox", "circ", "cown", "offs", "targets", "noise", "starts",
    "dt", "v0", "radius", "max_turn", "lidar_range", "fov", "sectors", "model", "rays",
    "see_robots", "d_miss", "max_steps", "lane_ring", "lane_gap", "lane_hold", "lane_wait"],
    defaults=(0.0, 0.5, 0.0, 0))  # lane_ring 0: approach = "point" (no lanes); lane_hold 0: none

Opts = namedtuple("Opts", [
    "switch", "coordination", "theta_max_adj", "adj_sign", "switch_dist", "stop_clear",
    "d_bf", "avoid_scale", "escape_after", "escape_margin", "give_way", "give_way_angle",
    "slow_within", "seek_clear", "seek_ahead", "guard", "guard_robots"])

NOISE_STREAM = 1  # SeedSequence([seed, NOISE_STREAM]): apart from the clutter's stream


def motion_offsets(ob, steps: int, dt: float) -> np.ndarray:
    """(steps + 1, 2): the obstacle's displacement from where it is drawn, per step."""
    out = np.zeros((steps + 1, 2))
    m = ob.motion
    t = np.arange(steps + 1) * dt
    if m is None:
        return out
    if m.velocity is not None:
        out[:, 0] = m.velocity[0] * t
        out[:, 1] = m.velocity[1] * t
        return out
    ref = np.array(ob.reference)
    loop = np.array([ref] + [list(p) for p in m.waypoints] + [ref])
    seg = np.hypot(*np.diff(loop, axis=0).T)
    total = float(seg.sum())
    if total == 0.0:
        return out
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.mod(m.speed * t, total)
    out[:, 0] = np.interp(s, cum, loop[:, 0]) - ref[0]
    out[:, 1] = np.interp(s, cum, loop[:, 1]) - ref[1]
    return out


def world_arrays(world) -> Arrays:
    """The compiled view of a world (its starts as they are: slice them first)."""
    segs, grp, gbox, circ, cown, moving = [], [], [], [], [], []
    for ob in world.obstacles:
        own = -1
        if ob.motion is not None:
            own = len(moving)
            moving.append(motion_offsets(ob, world.max_steps, world.dt))
        if ob.kind == "circle":
            circ.append((*ob.center, ob.radius))
            cown.append(own)
            continue
        es = geo.edges(ob)
        s0 = len(segs)
        segs += [(a[0], a[1], b[0], b[1]) for a, b in es]
        xs = [p[0] for p in ob.points]
        ys = [p[1] for p in ob.points]
        grp.append((s0, len(segs), own, 1 if ob.kind == "polygon" else 0))
        gbox.append((min(xs), min(ys), max(xs), max(ys)))
    for a, b in geo.walls(world.size):
        grp.append((len(segs), len(segs) + 1, -1, 0))
        segs.append((a[0], a[1], b[0], b[1]))
        gbox.append((min(a[0], b[0]), min(a[1], b[1]), max(a[0], b[0]), max(a[1], b[1])))
    T = world.max_steps
    offs = np.stack(moving, axis=1) if moving else np.zeros((T + 1, 0, 2))
    targets = np.empty((T + 1, 2))
    targets[:] = world.scenario.target
    for step, p in world.scenario.retarget:
        targets[step:] = p
    lid = world.lidar
    n = world.n_robots
    starts = np.array(world.scenario.starts, dtype=float).reshape(-1, 3)
    h = starts[:, 2]
    out = (h <= -np.pi) | (h > np.pi)  # headings into (-pi, pi], those inside untouched
    h[out] = np.mod(h[out] + np.pi, 2 * np.pi) - np.pi
    h[h <= -np.pi] = np.pi
    if lid.noise_std > 0:
        noise = np.empty((T, n, lid.sectors))
        for k in range(n):  # a stream per robot: robot k's noise is the same for any team size
            rng = np.random.default_rng(np.random.SeedSequence([world.seed, NOISE_STREAM, k]))
            noise[:, k, :] = rng.normal(0.0, lid.noise_std, (T, lid.sectors))
    else:
        noise = np.zeros((0, n, lid.sectors))
    return Arrays(
        seg=np.array(segs, dtype=float).reshape(-1, 4),
        grp=np.array(grp, dtype=np.int64).reshape(-1, 4),
        gbox=np.array(gbox, dtype=float).reshape(-1, 4),
        circ=np.array(circ, dtype=float).reshape(-1, 3),
        cown=np.array(cown, dtype=np.int64),
        offs=np.ascontiguousarray(offs, dtype=float), targets=targets,
        noise=np.ascontiguousarray(noise),
        starts=starts,
        dt=float(world.dt), v0=float(world.robot.speed), radius=float(world.robot.radius),
        max_turn=float(world.robot.omega_max * world.dt),
        lidar_range=float(lid.range), fov=math.radians(lid.fov), sectors=int(lid.sectors),
        model=0 if lid.model == "exact" else 1, rays=int(lid.rays_per_sector),
        see_robots=bool(lid.see_robots),
        d_miss=float(world.scenario.d_miss), max_steps=int(T),
        lane_ring=float(world.scenario.lane_ring) if world.scenario.approach == "lanes" else 0.0,
        lane_gap=float(world.scenario.lane_gap),
        lane_hold=float(world.scenario.lane_hold) if world.scenario.approach == "lanes" else 0.0,
        lane_wait=int(world.scenario.lane_wait))
