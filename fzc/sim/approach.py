"""Approach lanes: each robot of a team to its own part of the arrival circle.

Robots that keep apart cannot cross one arrival circle within a step while they
all seek its centre: a team of n needs bearings spread round the target
(fzc/repro/arrival.py). With `[scenario] approach = "lanes"` each robot gets a
lane, a bearing phi_i from the target, and seeks, instead of the target itself:

  - while it is not in its lane, a point on the ring of radius `lane_ring`
    round the target, at most `LOOKAHEAD` round from its own bearing towards
    phi_i. Far off that is almost the target's direction; near the ring the
    robot goes round it;
  - once on the ring (within 1 m outside it, or inside) and `lead` or less short
    of phi_i, its lane, by pure pursuit: a point on the lane `PURSUIT` metres
    nearer the target than the robot, never nearer than d_miss / 2, so that it
    crosses the arrival circle on its lane. `lead` is the turning radius at the
    top speed over the ring's radius (the episode computes it): a robot going
    round the ring turns in that far ahead of its lane.

The lanes (`assign`) keep the team's order round the target: the robots sorted
by their bearing from the target when lanes are given (the start, and each
change of target), spread symmetrically about the team's mean bearing so that
neighbouring lanes are at least `lane_angle` apart, the angle at which two
bodies on the arrival circle keep `lane_gap` metres between them. Robots
already further apart keep their bearings; a team that needs more than a full
turn is spread evenly all round. The distance FLC2 ranks the robots by is the
route's length (`guide`): to the ring point, round the ring to the lane, and in
to the target. A robot in its lane takes no heading offset from eqs 4-5 (that
would steer it across its neighbours' lanes); it loses time by speed alone.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fzc.sim import robots

_nb = njit(cache=True, error_model="numpy")

LOOKAHEAD = math.radians(30.0)
PURSUIT = 1.0  # m: the look-ahead along the lane once in it (tighter tracks it better)


@_nb
def lane_angle(radius, d_miss, gap):
    """The least angle between two lanes: bodies of this radius on the arrival
    circle, `gap` metres apart."""
    half = (2.0 * radius + gap) / (2.0 * d_miss)
    if half >= 1.0:
        return math.pi
    return 2.0 * math.asin(half)


@_nb
def _evenly(idx, o, c, phi):
    """All round the target, evenly, in the team's order about the bearing c."""
    m = idx.shape[0]
    step = 2.0 * math.pi / m
    for k in range(m):
        phi[idx[o[k]]] = c + (k - (m - 1) / 2.0) * step


@_nb
def assign(X, Y, active, tx, ty, delta, phi):
    """phi[i]: robot i's lane, its bearing from the target (active robots)."""
    n = X.shape[0]
    m = 0
    sx = 0.0
    sy = 0.0
    psi = np.zeros(n)
    for i in range(n):
        if active[i]:
            psi[i] = math.atan2(Y[i] - ty, X[i] - tx)
            sx += math.cos(psi[i])
            sy += math.sin(psi[i])
            m += 1
    if m == 0:
        return
    c = math.atan2(sy, sx)
    idx = np.empty(m, np.int64)
    rel = np.empty(m)
    k = 0
    for i in range(n):
        if active[i]:
            idx[k] = i
            rel[k] = robots.wrap(psi[i] - c)
            k += 1
    o = np.argsort(rel, kind="mergesort")
    if m * delta >= 2.0 * math.pi:
        _evenly(idx, o, c, phi)
        return
    lanes = np.empty(m)
    for k in range(m):
        lanes[k] = rel[o[k]]
        if k > 0 and lanes[k] < lanes[k - 1] + delta:
            lanes[k] = lanes[k - 1] + delta
    if lanes[m - 1] - lanes[0] > 2.0 * math.pi - delta:  # pushed past a full turn
        _evenly(idx, o, c, phi)
        return
    shift = 0.0
    for k in range(m):
        shift += lanes[k] - rel[o[k]]
    shift /= m
    for k in range(m):
        phi[idx[o[k]]] = c + lanes[k] - shift


@_nb
def guide(x, y, tx, ty, ring, d_miss, lead, phi, inbound):
    """(aim x, aim y, route length to the target, inbound) for one robot; lead: how
    far (rad) ahead of its lane a robot on the ring turns in (its turning radius
    over the ring's)."""
    dx, dy = x - tx, y - ty
    rho = math.sqrt(dx * dx + dy * dy)
    psi = math.atan2(dy, dx)
    d = robots.wrap(phi - psi)
    if not inbound:
        inbound = rho <= ring + 1.0 and abs(d) <= lead
    if inbound:  # pure pursuit along the lane, to a point inside the arrival circle
        along = max(0.5 * d_miss, rho * math.cos(d) - PURSUIT)
        return tx + along * math.cos(phi), ty + along * math.sin(phi), rho, True
    a = psi + min(LOOKAHEAD, max(-LOOKAHEAD, d))
    ax = tx + ring * math.cos(a)
    ay = ty + ring * math.sin(a)
    route = math.sqrt((x - ax) ** 2 + (y - ay) ** 2) + ring * max(0.0, abs(d) - LOOKAHEAD) + ring
    return ax, ay, route, False
