"""The sector lidar, exact: per sector, the distance from the robot's centre to
the nearest point of any obstacle, wall or other robot inside the sector's
wedge and range (the range when there is none).

A sector j is the wedge between boundary rays u_j and u_{j+1} (u_0 the
rightmost, at heading - fov/2); narrower than 180 deg, it is the cone
cross(u_j, p) >= 0 and cross(u_{j+1}, p) <= 0 (p relative to the centre).

* A segment is clipped to each wedge it meets (two linear constraints on its
  parameter t in [0, 1], so a segment crossing a wedge edge keeps just its
  inner piece); the nearest point of the piece is the projection of the centre
  clamped to it. A sector is skipped when the whole segment is no nearer than
  what the sector already has, and the whole loop when both ends lie right of
  the right edge ray and left of the left one (behind the scan: no wedge can
  hold a point of it, whatever the fov).
* A disc (circle obstacle, other robot): the nearest point of a disc lies on
  the ray to its centre, so if that ray is in the wedge the answer is
  |c| - r; otherwise the nearest point of disc-and-wedge lies on one of the
  wedge's boundary rays (the distance grows monotonically along the circle
  away from its nearest point), i.e. the nearer ray entry.
* A centre inside a polygon or disc obstacle reads 0 everywhere: the nearest
  point of the solid is the centre itself.

`model = 1` ("rays") samples `nr` rays per sector instead (the centres of nr
equal sub-wedges): a check of the exact model, never nearer than it.
Only functions of this file are called here, so `cache=True` stays sound.
"""

from __future__ import annotations

import math

from numba import njit

_nb = njit(cache=True, error_model="numpy")


@_nb
def boundaries(h, fov, S, u):
    """u[k] = the unit vector of boundary ray k (k = 0..S), rightmost first."""
    for k in range(S + 1):
        a = h - 0.5 * fov + k * fov / S
        u[k, 0] = math.cos(a)
        u[k, 1] = math.sin(a)


@_nb
def _clip(f0, f1, lo, hi):
    """Narrow [lo, hi] to where f0 + t (f1 - f0) >= 0; lo > hi when empty."""
    if f0 >= 0.0 and f1 >= 0.0:
        return lo, hi
    if f0 < 0.0 and f1 < 0.0:
        return 1.0, 0.0
    tr = f0 / (f0 - f1)
    if f0 < 0.0:
        return max(lo, tr), hi
    return lo, min(hi, tr)


@_nb
def segment_exact(ax, ay, bx, by, u, S, L):
    """Lower L[j] to the segment's nearest point in each wedge j; returns the
    segment's distance (all directions). a, b relative to the robot's centre."""
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    tp = -(ax * dx + ay * dy) / L2
    t = min(1.0, max(0.0, tp))
    qx, qy = ax + t * dx, ay + t * dy
    d = math.sqrt(qx * qx + qy * qy)
    ca0 = u[0, 0] * ay - u[0, 1] * ax  # cross(u_k, a), cross(u_k, b) at the right edge
    cb0 = u[0, 0] * by - u[0, 1] * bx
    if ca0 < 0.0 and cb0 < 0.0:  # right of the right edge and left of the left one:
        if u[S, 0] * ay - u[S, 1] * ax > 0.0 and u[S, 0] * by - u[S, 1] * bx > 0.0:
            return d  # behind the scan (the loop would lower no sector)
    for j in range(S):
        ca1 = u[j + 1, 0] * ay - u[j + 1, 1] * ax
        cb1 = u[j + 1, 0] * by - u[j + 1, 1] * bx
        if d < L[j] and not (ca0 < 0.0 and cb0 < 0.0) and not (ca1 > 0.0 and cb1 > 0.0):
            lo, hi = _clip(ca0, cb0, 0.0, 1.0)
            lo, hi = _clip(-ca1, -cb1, lo, hi)
            if lo <= hi:
                tc = min(hi, max(lo, tp))
                ex, ey = ax + tc * dx, ay + tc * dy
                e = math.sqrt(ex * ex + ey * ey)
                if e < L[j]:
                    L[j] = e
        ca0, cb0 = ca1, cb1
    return d


@_nb
def _ray_disc(ux, uy, cx, cy, r):
    """Distance along ray u to the disc (c, r) from outside it; inf when missed."""
    s = ux * cx + uy * cy
    h2 = r * r - (cx * cx + cy * cy - s * s)
    if s <= 0.0 or h2 < 0.0:
        return math.inf
    return max(0.0, s - math.sqrt(h2))


@_nb
def disc_exact(cx, cy, r, u, S, L):
    """Lower L[j] to the disc's nearest point in each wedge; returns |c| - r
    (<= 0: the centre is inside, and every sector reads 0)."""
    dc = math.sqrt(cx * cx + cy * cy)
    d = dc - r
    if d <= 0.0:
        for j in range(S):
            L[j] = 0.0
        return d
    c0 = u[0, 0] * cy - u[0, 1] * cx
    for j in range(S):
        c1 = u[j + 1, 0] * cy - u[j + 1, 1] * cx
        if d < L[j]:
            if c0 >= 0.0 and c1 <= 0.0:
                e = d
            else:
                e = min(_ray_disc(u[j, 0], u[j, 1], cx, cy, r),
                        _ray_disc(u[j + 1, 0], u[j + 1, 1], cx, cy, r))
            if e < L[j]:
                L[j] = e
        c0 = c1
    return d


@_nb
def _ray_segment(ux, uy, ax, ay, bx, by):
    dx, dy = bx - ax, by - ay
    den = ux * dy - uy * dx
    if den == 0.0:
        return math.inf  # parallel: a grazing ray has measure zero
    s = (ax * dy - ay * dx) / den
    q = (ax * uy - ay * ux) / den
    if s >= 0.0 and 0.0 <= q <= 1.0:
        return s
    return math.inf


@_nb
def segment_rays(ax, ay, bx, by, h, fov, S, nr, L):
    for j in range(S):
        for k in range(nr):
            a = h - 0.5 * fov + (j + (k + 0.5) / nr) * fov / S
            s = _ray_segment(math.cos(a), math.sin(a), ax, ay, bx, by)
            if s < L[j]:
                L[j] = s


@_nb
def disc_rays(cx, cy, r, h, fov, S, nr, L):
    if cx * cx + cy * cy <= r * r:
        for j in range(S):
            L[j] = 0.0
        return
    for j in range(S):
        for k in range(nr):
            a = h - 0.5 * fov + (j + (k + 0.5) / nr) * fov / S
            s = _ray_disc(math.cos(a), math.sin(a), cx, cy, r)
            if s < L[j]:
                L[j] = s


@_nb
def segment_distance(ax, ay, bx, by):
    """Distance from the origin to segment ab."""
    dx, dy = bx - ax, by - ay
    t = min(1.0, max(0.0, -(ax * dx + ay * dy) / (dx * dx + dy * dy)))
    qx, qy = ax + t * dx, ay + t * dy
    return math.sqrt(qx * qx + qy * qy)


@_nb
def group_gap(w, t, g, px, py):
    """Obstacle group g at step t: its displacement (ox, oy) and the gaps (gx, gy)
    from (px, py) to its bounding box along x and y (0 inside it)."""
    own = w.grp[g, 2]
    ox = w.offs[t, own, 0] if own >= 0 else 0.0
    oy = w.offs[t, own, 1] if own >= 0 else 0.0
    gx = max(w.gbox[g, 0] + ox - px, 0.0, px - w.gbox[g, 2] - ox)
    gy = max(w.gbox[g, 1] + oy - py, 0.0, py - w.gbox[g, 3] - oy)
    return ox, oy, gx, gy


@_nb
def disc_centre(w, t, c):
    """Circle obstacle c's centre at step t (its motion's displacement added)."""
    own = w.cown[c]
    if own < 0:
        return w.circ[c, 0], w.circ[c, 1]
    return w.circ[c, 0] + w.offs[t, own, 0], w.circ[c, 1] + w.offs[t, own, 1]


@_nb
def _obstacles(w, t, px, py, h, within, fill, u, L):
    """One pass over the obstacles and walls at step t from (px, py): (clearance in all
    directions, whether the point is inside a solid one). Those farther than `within`
    along x or y are skipped. With `fill`, the sectors L take each one's nearest
    reading as well (the sector boundaries u from `boundaries`, for the exact model)."""
    S = L.shape[0]
    exact = w.model == 0
    clear = math.inf
    inside = False
    for g in range(w.grp.shape[0]):
        s0, s1, solid = w.grp[g, 0], w.grp[g, 1], w.grp[g, 3]
        ox, oy, gx, gy = group_gap(w, t, g, px, py)
        if gx > within or gy > within:
            continue
        odd = False
        for s in range(s0, s1):
            ax, ay = w.seg[s, 0] + ox - px, w.seg[s, 1] + oy - py
            bx, by = w.seg[s, 2] + ox - px, w.seg[s, 3] + oy - py
            if fill and exact:
                d = segment_exact(ax, ay, bx, by, u, S, L)
            else:
                if fill:
                    segment_rays(ax, ay, bx, by, h, w.fov, S, w.rays, L)
                d = segment_distance(ax, ay, bx, by)
            if d < clear:
                clear = d
            if solid and (ay > 0.0) != (by > 0.0):  # crossing number at the point
                if 0.0 < ax + (0.0 - ay) * (bx - ax) / (by - ay):
                    odd = not odd
        if odd:
            inside = True
    for c in range(w.circ.shape[0]):
        cx, cy = disc_centre(w, t, c)
        cx -= px
        cy -= py
        r = w.circ[c, 2]
        if abs(cx) - r > within or abs(cy) - r > within:
            continue
        if fill and exact:
            d = disc_exact(cx, cy, r, u, S, L)
        else:
            if fill:
                disc_rays(cx, cy, r, h, w.fov, S, w.rays, L)
            d = math.sqrt(cx * cx + cy * cy) - r
        if d < clear:
            clear = d
    return clear, inside


@_nb
def clearance(w, t, px, py, within, u, L):
    """The clearance of the point (px, py) to the obstacles and walls at step t (0
    inside a solid one), as `sense` measures it, without a scan (u and L are only
    passed through); obstacles farther than `within` along x or y are skipped (the
    result is then at least min(it, within))."""
    clear, inside = _obstacles(w, t, px, py, 0.0, within, False, u, L)
    if inside:
        return 0.0
    return max(clear, 0.0)


@_nb
def sense(w, t, px, py, h, me, X, Y, active, u, L, hidden=None):
    """Fill L (sectors) for a robot at (px, py, h) at step t, with the world w
    (see scenario.Arrays) and the other active robots as discs (unless the
    world's lidar has see_robots off: then they are only measured, for the
    contact count; so are the robots marked in `hidden`, those waiting on their
    hold points under lane_hold). Returns (clearance to obstacles and walls in all
    directions, >= 0; nearest other robot's centre distance)."""
    S = L.shape[0]
    rng = w.lidar_range
    cull = max(rng, w.radius)
    exact = w.model == 0
    for j in range(S):
        L[j] = rng
    if exact:
        boundaries(h, w.fov, S, u)
    clear, inside = _obstacles(w, t, px, py, h, cull, True, u, L)
    near = math.inf
    for k in range(X.shape[0]):
        if k == me or not active[k]:
            continue
        cx, cy = X[k] - px, Y[k] - py
        if abs(cx) - w.radius > cull or abs(cy) - w.radius > cull:
            continue
        dk = math.sqrt(cx * cx + cy * cy)
        if dk < near:
            near = dk
        if not w.see_robots or (hidden is not None and hidden[k]):
            continue
        if exact:
            disc_exact(cx, cy, w.radius, u, S, L)
        else:
            disc_rays(cx, cy, w.radius, h, w.fov, S, w.rays, L)
    if inside:
        clear = 0.0
        for j in range(S):
            L[j] = 0.0
    return max(clear, 0.0), near
