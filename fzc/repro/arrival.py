"""Where round the target a team comes in, and how far round it must come in.

A team meets issue 7's spread target when every robot crosses the arrival circle
(radius d_miss round the target) within one step of the first. Robots that keep
apart (centres at least two radii apart, no robot contact) cannot all do that
from one side:

At the first robot's arrival time every other robot is still out (not arrived)
and at most one step's travel s = alpha_max v0 dt from the circle, so every
centre lies in the annulus d_miss <= r <= d_miss + s. Two centres there at radii
r1 <= r2 and bearings (from the target) theta apart are

    |p1 - p2|^2 = (r2 - r1)^2 + 2 r1 r2 (1 - cos theta).

With s < 2 radius, keeping |p1 - p2| >= 2 radius needs theta of at least
`kept_apart_angle`. For a radial gap d = r2 - r1 the need falls as r1 grows, so
its least is at r2 = d_miss + s, where it goes as (c^2 - d^2) / (d_miss + s - d)
(c = 2 radius), whose only turning point on [0, s] is a maximum: the least is at
d = s (r1 = d_miss) or d = 0 (r1 = r2 = d_miss + s). n bearings pairwise that far apart span
at least (n - 1) times it, and more than 360 / angle robots cannot be there at
all. Robots that overlap (or do not see each other) are bound by none of it.

With the paper-gaps.md defaults (radius 0.5 m, d_miss 5 m, v0 1 m/s, dt 0.5 s,
alpha_max 1.5): 7.07 deg, so 64 / 134 / 205 deg for 10 / 20 / 30 robots.
"""

from __future__ import annotations

import math
from typing import List, Optional, Sequence


def kept_apart_angle(radius: float, d_miss: float, travel: float) -> float:
    """The least bearing (deg) between two robots of that radius, both between d_miss and
    d_miss + travel from the target, that do not touch; 0 when travel >= 2 radius (one
    can then be straight behind the other)."""
    c = 2.0 * radius
    if travel >= c:
        return 0.0
    lo, hi = d_miss, d_miss + travel

    def angle(r1, r2):
        cos_t = 1.0 - (c * c - (r2 - r1) ** 2) / (2.0 * r1 * r2)
        return math.degrees(math.acos(max(-1.0, min(1.0, cos_t))))

    return min(angle(lo, hi), angle(hi, hi))


def kept_apart_span(n: int, radius: float, d_miss: float, travel: float) -> Optional[float]:
    """The least span (deg) of the bearings of n robots crossing the circle within one
    `travel` of each other without touching; None when n of them cannot fit at all."""
    a = kept_apart_angle(radius, d_miss, travel)
    if n < 2:
        return 0.0
    if n * a > 360.0:
        return None
    return (n - 1) * a


def span(bearings: Sequence[float]) -> Optional[float]:
    """The smallest arc (deg) holding every bearing (deg): 360 less the widest gap
    between neighbours round the circle. None for fewer than two."""
    if len(bearings) < 2:
        return None
    b = sorted(x % 360.0 for x in bearings)
    gaps = [b[k + 1] - b[k] for k in range(len(b) - 1)] + [b[0] + 360.0 - b[-1]]
    return 360.0 - max(gaps)


def arrival_bearings(res, world) -> List[float]:
    """Each arrived robot's bearing (deg, counter-clockwise from +x) from the target in
    force at its arrival, at its last pose (the first inside d_miss); needs records."""
    out = []
    for r in res.robots:
        if r.arrived_step is None or r.trajectory is None or len(r.trajectory) == 0:
            continue
        tx, ty = world.target_at(int(math.ceil(r.arrived_step)))
        x, y = r.trajectory[-1][0], r.trajectory[-1][1]
        out.append(math.degrees(math.atan2(y - ty, x - tx)))
    return out


def start_bearings(world) -> List[float]:
    """Each start's bearing (deg) from the world's first target."""
    tx, ty = world.scenario.target
    return [math.degrees(math.atan2(y - ty, x - tx)) for x, y, _ in world.scenario.starts]


def world_span(world, n: Optional[int] = None) -> Optional[float]:
    """`kept_apart_span` for n robots (default: the world's starts) of the world's radius,
    d_miss, and one step of travel at FLC2's top speed, alpha_max v0 dt."""
    from ..sim.coordinator import ALPHA_HI

    return kept_apart_span(world.n_robots if n is None else n, world.robot.radius,
                           world.scenario.d_miss, ALPHA_HI * world.robot.speed * world.dt)
