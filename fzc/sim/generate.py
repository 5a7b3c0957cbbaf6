"""Seeded random clutter for [[generate]] entries.

One `numpy.random.Generator(PCG64(seed))` per world, consumed entry by entry in
file order, so a world file and a seed always give the same obstacles. Each
obstacle is a convex polygon with its vertices on a circle of a random radius
(angles evenly spread, jittered by up to +-35 % of the spacing: never
degenerate) or a disc. Placement is by rejection (giving up after 3000 misses in a row): fully inside the region and
the box, `gap` metres from every other obstacle's bounding disc, `clearance`
metres (plus the robot's radius) from every start, and `clearance` plus d_miss
from every target.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from . import geometry as geo
from .world import Obstacle, World

ATTEMPTS_PER_OBSTACLE = 200
GIVE_UP_AFTER = 3000  # consecutive failed placements: the region is full


def generate(world: World, src) -> World:
    rng = np.random.default_rng(world.seed)
    obstacles = list(world.obstacles)
    discs = [(*ob.reference, geo.bounding_radius(ob)) for ob in obstacles]
    sc, r = world.scenario, world.robot.radius
    W, H = world.size
    targets = [sc.target] + [p for _, p in sc.retarget]
    for i, c in enumerate(world.clutter):
        x0, y0, x1, y1 = c.region if c.region is not None else (0.0, 0.0, W, H)
        keep = [(x, y, c.clearance + r) for x, y, _ in sc.starts]
        keep += [(x, y, c.clearance + sc.d_miss) for x, y in targets]
        placed = misses = 0
        for _ in range(ATTEMPTS_PER_OBSTACLE * c.count):
            if placed == c.count or misses >= GIVE_UP_AFTER:
                break
            misses += 1
            rad = float(rng.uniform(c.radius[0], c.radius[1]))
            cx = float(rng.uniform(x0 + rad, x1 - rad)) if x1 - x0 > 2 * rad else math.nan
            cy = float(rng.uniform(y0 + rad, y1 - rad)) if y1 - y0 > 2 * rad else math.nan
            nv = int(rng.integers(c.vertices[0], c.vertices[1] + 1))
            jitter = rng.uniform(-0.35, 0.35, nv)
            phase = float(rng.uniform(0.0, 2 * math.pi))
            if math.isnan(cx) or math.isnan(cy):
                continue
            if not (rad <= cx <= W - rad and rad <= cy <= H - rad):
                continue
            if any(math.hypot(cx - x, cy - y) < rad + rr for x, y, rr in keep):
                continue
            if any(math.hypot(cx - x, cy - y) < rad + rr + c.gap for x, y, rr in discs):
                continue
            if c.shape == "circle":
                ob = Obstacle("circle", center=(cx, cy), radius=rad)
            else:
                step = 2 * math.pi / nv
                pts = tuple((cx + rad * math.cos(phase + (k + jitter[k]) * step),
                             cy + rad * math.sin(phase + (k + jitter[k]) * step))
                            for k in range(nv))
                ob = Obstacle("polygon", pts)
            obstacles.append(ob)
            discs.append((cx, cy, rad))
            placed += 1
            misses = 0
        if placed < c.count:
            raise src.error(f"[[generate]] {i + 1}: placed only {placed} of {c.count} "
                            f"obstacles (the region is too full: fewer, smaller, or a "
                            f"smaller gap/clearance)", c.line)
    return replace(world, obstacles=tuple(obstacles))
