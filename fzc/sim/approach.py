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
turn is spread evenly all round. Lanes go only where a robot can follow them in
(`free_bearings`: the lane's line clear of obstacles and walls); with some bearings
closed they keep to the run of open ones that holds the team's mean bearing, or
the nearest. The distance FLC2 ranks the robots by is the
route's length (`guide`): to the ring point, round the ring to the lane, and in
to the target. A robot in its lane takes no heading offset from eqs 4-5 (that
would steer it across its neighbours' lanes); it loses time by speed alone.
With `lane_hold`, robots wait in their lanes for the team before they go in
(fzc/sim/steps.py, `_release` and `_hold_speed`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fzc.sim import lidar, robots

_nb = njit(cache=True, error_model="numpy")

LOOKAHEAD = math.radians(30.0)
BEARINGS = 360  # the bearings round the target a lane may take (1 deg apart)
MAX_POINTS = 256  # the most points free_bearings checks along one lane
PURSUIT = 1.0  # m: the look-ahead along the lane once in it (tighter tracks it better)
RING_MARGIN = 1.0  # m: a robot this far outside the ring, or nearer, is on it


@_nb
def lane_angle(radius, d_miss, gap):
    """The least angle between two lanes: bodies of this radius on the arrival
    circle, `gap` metres apart."""
    half = (2.0 * radius + gap) / (2.0 * d_miss)
    if half >= 1.0:
        return math.pi
    return 2.0 * math.asin(half)


@_nb
def _clear_of(w, t, px, py, need):
    """Whether (px, py) is at least `need` from every obstacle and wall at step t (not
    inside a solid either)."""
    for g in range(w.grp.shape[0]):
        s0, s1, solid = w.grp[g, 0], w.grp[g, 1], w.grp[g, 3]
        ox, oy, gx, gy = lidar.group_gap(w, t, g, px, py)
        if gx >= need or gy >= need:
            continue
        odd = False
        for k in range(s0, s1):
            ax, ay = w.seg[k, 0] + ox - px, w.seg[k, 1] + oy - py
            bx, by = w.seg[k, 2] + ox - px, w.seg[k, 3] + oy - py
            if lidar.segment_distance(ax, ay, bx, by) < need:
                return False
            if solid and (ay > 0.0) != (by > 0.0):
                if 0.0 < ax + (0.0 - ay) * (bx - ax) / (by - ay):
                    odd = not odd
        if odd:
            return False
    for c in range(w.circ.shape[0]):
        cx, cy = lidar.disc_centre(w, t, c)
        if math.sqrt((cx - px) ** 2 + (cy - py) ** 2) - w.circ[c, 2] < need:
            return False
    return True


@_nb
def _crosses(w, t, x0, y0, x1, y1):
    """Whether the segment (x0, y0)-(x1, y1) crosses an obstacle's or a wall's edge at
    step t."""
    lox, hix = min(x0, x1), max(x0, x1)
    loy, hiy = min(y0, y1), max(y0, y1)
    for g in range(w.grp.shape[0]):
        s0, s1 = w.grp[g, 0], w.grp[g, 1]
        ox, oy, _, _ = lidar.group_gap(w, t, g, x0, y0)
        if (w.gbox[g, 0] + ox > hix or w.gbox[g, 2] + ox < lox
                or w.gbox[g, 1] + oy > hiy or w.gbox[g, 3] + oy < loy):
            continue
        for k in range(s0, s1):
            ax, ay = w.seg[k, 0] + ox, w.seg[k, 1] + oy
            bx, by = w.seg[k, 2] + ox, w.seg[k, 3] + oy
            d1 = (bx - ax) * (y0 - ay) - (by - ay) * (x0 - ax)
            d2 = (bx - ax) * (y1 - ay) - (by - ay) * (x1 - ax)
            d3 = (x1 - x0) * (ay - y0) - (y1 - y0) * (ax - x0)
            d4 = (x1 - x0) * (by - y0) - (y1 - y0) * (bx - x0)
            if (d1 > 0.0) != (d2 > 0.0) and (d3 > 0.0) != (d4 > 0.0):
                return True
    for c in range(w.circ.shape[0]):
        cx, cy = lidar.disc_centre(w, t, c)
        if lidar.segment_distance(x0 - cx, y0 - cy, x1 - cx, y1 - cy) < w.circ[c, 2]:
            return True
    return False


@_nb
def free_bearings(w, t, tx, ty, free):
    """free[k]: whether the lane at bearing 2 pi k / K from the target (K = free's
    length) is open at step t: its line from the target out to RING_MARGIN beyond the ring
    crosses no obstacle or wall, and its points from d_miss / 2 (where a robot in its
    lane aims) out to there, 1 m apart (evenly, `MAX_POINTS` of them, on a longer
    lane), are at least a robot's radius plus lane_gap from every obstacle and wall.
    Lanes go only where robots can follow them in."""
    K = free.shape[0]
    need = w.radius + w.lane_gap
    r0, r1 = 0.5 * w.d_miss, w.lane_ring + RING_MARGIN
    n_pts = min(int(math.ceil(r1 - r0)) + 1, MAX_POINTS)  # 1 m apart, up to a ring of ~250 m
    step = (r1 - r0) / max(1, n_pts - 1)
    for k in range(K):
        a = 2.0 * math.pi * k / K
        ca, sa = math.cos(a), math.sin(a)
        ok = not _crosses(w, t, tx, ty, tx + r1 * ca, ty + r1 * sa)
        for j in range(n_pts):
            if not ok:
                break
            r = r0 + j * step
            ok = _clear_of(w, t, tx + r * ca, ty + r * sa, need)
        free[k] = ok


@_nb
def _spread(rel, o, delta, lo, hi, lanes):
    """lanes[k] for the k-th robot in order o of rel: at least delta apart, their mean
    push zero (a team already apart keeps its places), then kept inside [lo, hi];
    evenly over [lo, hi] when they do not fit."""
    m = o.shape[0]
    for k in range(m):
        lanes[k] = rel[o[k]]
        if k > 0 and lanes[k] < lanes[k - 1] + delta:
            lanes[k] = lanes[k - 1] + delta
    if lanes[m - 1] - lanes[0] > hi - lo:
        for k in range(m):
            lanes[k] = lo + (hi - lo) * (k + 0.5) / m
        return
    shift = 0.0
    for k in range(m):
        shift += lanes[k] - rel[o[k]]
    shift /= m
    shift = max(shift, lanes[m - 1] - hi)  # the last lane at most hi
    shift = min(shift, lanes[0] - lo)  # the first at least lo
    for k in range(m):
        lanes[k] -= shift


@_nb
def _open_arc(free, c):
    """(middle, length) of the run of open bearings that holds the bearing c, or the
    run nearest it (free's bins are 2 pi / K wide; at least one open, one closed)."""
    K = free.shape[0]
    bin_w = 2.0 * math.pi / K
    k0 = 0
    while free[k0]:  # start the scan just after a closed bin
        k0 += 1
    best_mid, best_len, best_d = 0.0, 0.0, math.inf
    k = 1
    while k <= K:
        j = (k0 + k) % K
        if not free[j]:
            k += 1
            continue
        n = 0
        while n < K and free[(j + n) % K]:
            n += 1
        length = n * bin_w
        mid = (j + 0.5 * n) * bin_w
        d = max(0.0, abs(robots.wrap(c - mid)) - 0.5 * length)
        if d < best_d:
            best_mid, best_len, best_d = mid, length, d
        k += n
    return best_mid, best_len


@_nb
def assign(X, Y, active, tx, ty, delta, free, phi):
    """phi[i]: robot i's lane, its bearing from the target (active robots). With every
    bearing open (or none), the lanes go round the whole circle; otherwise they keep
    to the run of open bearings (`free_bearings`) that holds the team's mean bearing,
    or the one nearest it, and are squeezed into it when they do not fit."""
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
    n_free = 0
    for k in range(free.shape[0]):
        if free[k]:
            n_free += 1
    whole = n_free == 0 or n_free == free.shape[0]
    mid, length = c, 2.0 * math.pi
    if not whole:
        mid, length = _open_arc(free, c)
    idx = np.empty(m, np.int64)
    rel = np.empty(m)
    k = 0
    for i in range(n):
        if active[i]:
            idx[k] = i
            rel[k] = robots.wrap(psi[i] - mid)
            k += 1
    o = np.argsort(rel, kind="mergesort")
    lanes = np.empty(m)
    if whole:
        _spread(rel, o, delta, -math.inf, math.inf, lanes)
        if m * delta >= 2.0 * math.pi or lanes[m - 1] - lanes[0] > 2.0 * math.pi - delta:
            for k in range(m):  # all round, evenly, in the team's order
                lanes[k] = (k - (m - 1) / 2.0) * 2.0 * math.pi / m
    else:
        half = 0.5 * length - 0.5 * 2.0 * math.pi / free.shape[0]  # half a bin inside
        _spread(rel, o, delta, -half, half, lanes)
    for k in range(m):
        phi[idx[o[k]]] = mid + lanes[k]


@_nb
def guide(x, y, tx, ty, ring, d_miss, lead, phi, inbound, stop=0.0):
    """(aim x, aim y, route length to the target, inbound) for one robot; lead: how
    far (rad) ahead of its lane a robot on the ring turns in (its turning radius
    over the ring's); stop: once inbound, aim no nearer the target than this (the
    lane's hold point, while the team waits: lane_hold)."""
    dx, dy = x - tx, y - ty
    rho = math.sqrt(dx * dx + dy * dy)
    psi = math.atan2(dy, dx)
    d = robots.wrap(phi - psi)
    if not inbound:
        inbound = rho <= ring + RING_MARGIN and abs(d) <= lead
    if inbound:  # pure pursuit along the lane, to a point inside the arrival circle
        along = max(0.5 * d_miss, stop, rho * math.cos(d) - PURSUIT)
        return tx + along * math.cos(phi), ty + along * math.sin(phi), rho, True
    a = psi + min(LOOKAHEAD, max(-LOOKAHEAD, d))
    ax = tx + ring * math.cos(a)
    ay = ty + ring * math.sin(a)
    route = math.sqrt((x - ax) ** 2 + (y - ay) ** 2) + ring * max(0.0, abs(d) - LOOKAHEAD) + ring
    return ax, ay, route, False
