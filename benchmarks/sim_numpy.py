"""The simulator's step in plain numpy: the yardstick for the compiled episode.

Vectorised over robots, segments and sectors at once (no culling: numpy pays
per call, not per element, so doing everything is its best case), with the
same semantics as fzc/sim/episode.py: exact sector lidar (segments clipped to
wedges, discs by centre ray or edge rays, 0 inside a solid), FLC2's eqs 3-5,
the fuzzy selector, turn clipping, interpolated arrival. The fuzzy
controllers are called through a `batch(X)` callable per step: fzc's numpy
reference evaluator (all numpy) or a compiled kernel's batch (to see the
simulator's own share). Used by bench_sim.py, which also checks that it
follows the compiled trajectories.
"""

from __future__ import annotations

import math

import numpy as np


def _clip(f0, f1, lo, hi):
    """Vectorised robots._clip: narrow [lo, hi] to f0 + t (f1 - f0) >= 0."""
    both_out = (f0 < 0) & (f1 < 0)
    cross = (f0 < 0) != (f1 < 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        tr = f0 / (f0 - f1)
    lo = np.where(cross & (f0 < 0), np.maximum(lo, tr), lo)
    hi = np.where(cross & (f0 >= 0), np.minimum(hi, tr), hi)
    lo = np.where(both_out, 1.0, lo)
    hi = np.where(both_out, 0.0, hi)
    return lo, hi


def _ray_disc(ux, uy, cx, cy, r):
    s = ux * cx + uy * cy
    h2 = r * r - (cx * cx + cy * cy - s * s)
    ok = (s > 0) & (h2 >= 0)
    return np.where(ok, np.maximum(0.0, s - np.sqrt(np.where(ok, h2, 0.0))), np.inf)


def sense(w, t, P, H, others, orad):
    """(L (m, S), clearance (m,), nearest other robot (m,)) for poses P (m, 2), H (m,);
    others (k, 2) the discs of all active robots (a robot does not see itself)."""
    S, R = w.sectors, w.lidar_range
    own = w.grp[:, 2]
    seg_grp = np.repeat(np.arange(len(w.grp)), w.grp[:, 1] - w.grp[:, 0])
    off = np.zeros((len(w.grp), 2))
    if w.offs.shape[1]:
        m = own >= 0
        off[m] = w.offs[t, own[m]]
    so = off[seg_grp]
    a = w.seg[None, :, :2] + so[None] - P[:, None]  # (m, G, 2)
    b = w.seg[None, :, 2:] + so[None] - P[:, None]
    d = b - a
    L2 = (d * d).sum(-1)
    tp = -(a * d).sum(-1) / L2
    t0 = np.clip(tp, 0.0, 1.0)
    dist = np.hypot(a[..., 0] + t0 * d[..., 0], a[..., 1] + t0 * d[..., 1])
    ang = H[:, None] - w.fov / 2 + np.arange(S + 1)[None] * w.fov / S
    ux, uy = np.cos(ang), np.sin(ang)  # (m, S+1)
    ca = ux[:, :, None] * a[:, None, :, 1] - uy[:, :, None] * a[:, None, :, 0]  # (m, S+1, G)
    cb = ux[:, :, None] * b[:, None, :, 1] - uy[:, :, None] * b[:, None, :, 0]
    one = np.ones((P.shape[0], S, tp.shape[1]))
    lo, hi = _clip(ca[:, :-1], cb[:, :-1], 0.0 * one, one)  # all sectors at once: (m, S, G)
    lo, hi = _clip(-ca[:, 1:], -cb[:, 1:], lo, hi)
    tc = np.clip(tp[:, None], lo, np.maximum(lo, hi))
    e = np.hypot(a[:, None, :, 0] + tc * d[:, None, :, 0], a[:, None, :, 1] + tc * d[:, None, :, 1])
    e = np.where(lo <= hi, e, np.inf)
    L = np.minimum(R, e.min(axis=2)) if e.shape[2] else np.full((P.shape[0], S), R)
    clear = dist.min(axis=1) if dist.shape[1] else np.full(P.shape[0], np.inf)
    # solids: crossing number at each robot's centre, per polygon
    solid = w.grp[seg_grp, 3] == 1
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = a[..., 0] + (0.0 - a[..., 1]) * (b[..., 0] - a[..., 0]) / (b[..., 1] - a[..., 1])
    crosses = ((a[..., 1] > 0) != (b[..., 1] > 0)) & (xi > 0) & solid[None]
    starts = w.grp[:, 0]
    counts = np.add.reduceat(crosses.astype(np.int64), starts, axis=1) if crosses.size else \
        np.zeros((P.shape[0], 0), dtype=np.int64)
    inside = (counts % 2 == 1).any(axis=1)

    def discs(C, r, skip_self):
        cx = C[None, :, 0] - P[:, None, 0]
        cy = C[None, :, 1] - P[:, None, 1]
        dc = np.hypot(cx, cy)
        dd = dc - r
        if skip_self:
            dd = np.where(dc == 0.0, np.inf, dd)  # the robot itself
        cx3, cy3, dd3 = cx[:, None], cy[:, None], dd[:, None]  # (m, 1, C) against (m, S, 1)
        c0 = ux[:, :-1, None] * cy3 - uy[:, :-1, None] * cx3
        c1 = ux[:, 1:, None] * cy3 - uy[:, 1:, None] * cx3
        e = np.where((c0 >= 0) & (c1 <= 0), dd3,
                     np.minimum(_ray_disc(ux[:, :-1, None], uy[:, :-1, None], cx3, cy3, r),
                                _ray_disc(ux[:, 1:, None], uy[:, 1:, None], cx3, cy3, r)))
        e = np.where(dd3 <= 0, 0.0, e)
        if e.shape[2]:
            L[:] = np.minimum(L, e.min(axis=2))
        return dd, dc

    if len(w.circ):
        co = np.zeros((len(w.circ), 2))
        if w.offs.shape[1]:
            m = w.cown >= 0
            co[m] = w.offs[t, w.cown[m]]
        dd, _ = discs(w.circ[:, :2] + co, w.circ[:, 2], False)
        clear = np.minimum(clear, dd.min(axis=1))
    near = np.full(P.shape[0], np.inf)
    if len(others) > 1:
        if w.see_robots:
            _, dc = discs(others, orad, True)
        else:  # measured for the contact count, not in the scan
            dc = np.hypot(others[None, :, 0] - P[:, None, 0], others[None, :, 1] - P[:, None, 1])
        near = np.where(dc == 0.0, np.inf, dc).min(axis=1)
    L[inside] = 0.0
    clear = np.where(inside, 0.0, np.maximum(clear, 0.0))
    return L, clear, near


def episode(w, o, avoid, select, flc2, steps=None):
    """Run the episode (options o: scenario.Options numbers, `Opts`) with batch
    callables for the three controllers; returns the poses (T + 1, n, 3), NaN
    after a robot left, and the arrival times. The paper's stack only: no escape_after,
    no give_way, no lanes."""
    if o.escape_after or o.give_way:
        raise ValueError("sim_numpy has no escape_after or give_way: compare with them off")
    if w.lane_ring:
        raise ValueError("sim_numpy has no lanes: compare with approach = \"point\"")
    n = w.starts.shape[0]
    T = w.max_steps if steps is None else steps
    X = w.starts.copy()
    active = np.ones(n, bool)
    v = np.full(n, w.v0)
    arrival = np.full(n, np.nan)
    poses = np.full((T + 1, n, 3), np.nan)
    poses[0] = X
    for t in range(T):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        P, H = X[idx, :2], X[idx, 2]
        L, clear, near = sense(w, t, P, H, P, w.radius)
        tx, ty = w.targets[t]
        dx, dy = tx - P[:, 0], ty - P[:, 1]
        D = np.hypot(dx, dy)
        brg = np.angle(np.exp(1j * (np.arctan2(dy, dx) - H)))
        alpha = np.ones(idx.size)
        adj = np.zeros(idx.size)
        if o.coordination:
            order = np.lexsort((idx, D))
            m = idx.size
            x2 = np.array([[D[order[0]], D[order[-1]], v[idx[order[0]]], v[idx[order[-1]]],
                            D[order[0]] - D[order[-1]]]])
            a1, an = flc2(x2)[0]
            a1 = 1.0 if a1 != a1 else min(1.5, max(0.5, a1))
            an = 1.0 if an != an else min(1.5, max(0.5, an))
            r = np.empty(m)
            r[order] = np.arange(m)
            alpha = an if m == 1 else r / max(m - 1, 1) * (an - a1) + a1
            alpha = np.broadcast_to(alpha, (m,)).astype(float)
            Dn = D[order[-1]]
            beta = np.sqrt(np.maximum(0.0, 1 - D / Dn) / alpha) if Dn > 0 else np.zeros(m)
            adj = o.adj_sign * beta * o.theta_max_adj
        b = select(np.c_[brg / math.pi, L, D])[:, 0]
        seek = ~(b < 0.5)
        turn = np.where(seek, brg + adj if o.coordination else brg, 0.0)
        if (~seek).any():
            th = avoid(L[~seek])[:, 0] * o.avoid_scale
            turn[~seek] = th
        turn = np.where(np.isnan(turn), 0.0, np.clip(turn, -w.max_turn, w.max_turn))
        spd = alpha * w.v0 if o.coordination else np.full(idx.size, w.v0)
        h1 = np.angle(np.exp(1j * (H + turn)))
        x1 = P[:, 0] + spd * w.dt * np.cos(h1)
        y1 = P[:, 1] + spd * w.dt * np.sin(h1)
        ex, ey = P[:, 0] - tx, P[:, 1] - ty
        ddx, ddy = x1 - P[:, 0], y1 - P[:, 1]
        qa = ddx * ddx + ddy * ddy
        qb = 2 * (ex * ddx + ey * ddy)
        qc = ex * ex + ey * ey - w.d_miss ** 2
        disc = qb * qb - 4 * qa * qc
        s = np.where(disc >= 0, (-qb - np.sqrt(np.maximum(disc, 0))) / (2 * qa), -1.0)
        hit = (s >= 0) & (s <= 1)
        x1 = np.where(hit, P[:, 0] + s * ddx, x1)
        y1 = np.where(hit, P[:, 1] + s * ddy, y1)
        X[idx, 0], X[idx, 1], X[idx, 2] = x1, y1, h1
        v[idx] = spd
        poses[t + 1, idx] = X[idx]
        arrival[idx[hit]] = t + s[hit]
        active[idx[hit]] = False
    return poses, arrival
