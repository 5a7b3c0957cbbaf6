"""Plane geometry for loading worlds: polygon sanity, distances to obstacles,
and obstacles as segments and discs (what the compiled simulator works on).

Plain Python: it runs once per world, and keeping numba out of loading means
`fzc sim` reports a bad world before any compilation. The per-step geometry
(lidar wedges, rays, clearance) is numba code in lidar.py.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple

Pt = Tuple[float, float]


def cross(ax: float, ay: float, bx: float, by: float) -> float:
    return ax * by - ay * bx


def segment_distance(px: float, py: float, a: Pt, b: Pt) -> float:
    """Distance from p to the segment ab."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    L2 = dx * dx + dy * dy
    t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((px - a[0]) * dx + (py - a[1]) * dy) / L2))
    return math.hypot(a[0] + t * dx - px, a[1] + t * dy - py)


def point_in_polygon(px: float, py: float, pts: Sequence[Pt]) -> bool:
    """Crossing-number test (boundary points may go either way)."""
    inside = False
    n = len(pts)
    for i in range(n):
        (x0, y0), (x1, y1) = pts[i], pts[(i + 1) % n]
        if (y0 > py) != (y1 > py):
            x = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
            if px < x:
                inside = not inside
    return inside


def _segments_touch(a: Pt, b: Pt, c: Pt, d: Pt) -> bool:
    """Do the closed segments ab and cd share a point?"""
    def orient(p, q, r):
        v = cross(q[0] - p[0], q[1] - p[1], r[0] - p[0], r[1] - p[1])
        return 0 if v == 0 else (1 if v > 0 else -1)

    def on(p, q, r):  # r on segment pq, given collinear
        return (min(p[0], q[0]) <= r[0] <= max(p[0], q[0])
                and min(p[1], q[1]) <= r[1] <= max(p[1], q[1]))

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if o1 != o2 and o3 != o4:
        return True
    return ((o1 == 0 and on(a, b, c)) or (o2 == 0 and on(a, b, d))
            or (o3 == 0 and on(c, d, a)) or (o4 == 0 and on(c, d, b)))


def polygon_area(pts: Sequence[Pt]) -> float:
    n = len(pts)
    return 0.5 * sum(cross(pts[i][0], pts[i][1], pts[(i + 1) % n][0], pts[(i + 1) % n][1])
                     for i in range(n))


def _collinear(pts: Sequence[Pt], scale: float) -> bool:
    """Are all points on one line (to rounding)?"""
    x0, y0 = pts[0]
    far = max(pts, key=lambda p: math.hypot(p[0] - x0, p[1] - y0))
    dx, dy = far[0] - x0, far[1] - y0
    return all(abs(cross(dx, dy, x - x0, y - y0)) <= 1e-12 * scale * scale for x, y in pts)


def polygon_problem(pts: Sequence[Pt]) -> Optional[Tuple[int, str]]:
    """Why pts is not a simple polygon with area, as (point index or -1, message)."""
    n = len(pts)
    for i in range(n):
        j = (i + 1) % n
        if pts[i] == pts[j]:
            return j, f"points {i + 1} and {j + 1} coincide (a zero-length edge)"
    scale = max(max(abs(p[0]), abs(p[1])) for p in pts) or 1.0
    if abs(polygon_area(pts)) <= 1e-12 * scale * scale and _collinear(pts, scale):
        return -1, "zero area (the points are collinear)"
    # a zero signed area with points off one line: lobes that cancel, found below
    for i in range(n):
        a, b, c = pts[i - 1], pts[i], pts[(i + 1) % n]
        if (cross(b[0] - a[0], b[1] - a[1], c[0] - b[0], c[1] - b[1]) == 0
                and (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]) < 0):
            return i, f"the edges at point {i + 1} fold back on each other"
    hit = _first_crossing(pts)
    if hit:
        i, j = hit
        return j, f"edges {i + 1} and {j + 1} cross (the polygon is not simple)"
    return None


def _first_crossing(pts: Sequence[Pt]) -> Optional[Tuple[int, int]]:
    """The first pair (i, j), i < j, of non-adjacent edges that touch (edge k runs from
    point k to point k + 1), in the order of a double loop over i then j. Edges whose
    bounding boxes do not meet are passed over with numpy, a whole row at a time, so a
    polygon of thousands of points takes a fraction of a second; only the few pairs
    left get the exact test."""
    import numpy as np

    n = len(pts)
    a = np.asarray(pts, dtype=float)
    b = np.roll(a, -1, axis=0)
    xlo, xhi = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    ylo, yhi = np.minimum(a[:, 1], b[:, 1]), np.maximum(a[:, 1], b[:, 1])
    for i in range(n - 2):
        j0 = i + 2
        meet = ((xlo[j0:] <= xhi[i]) & (xhi[j0:] >= xlo[i])
                & (ylo[j0:] <= yhi[i]) & (yhi[j0:] >= ylo[i]))
        if i == 0:
            meet[-1] = False  # edge n - 1 is adjacent through the closing edge
        for j in np.flatnonzero(meet) + j0:
            j = int(j)
            if _segments_touch(pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n]):
                return i, j
    return None


def obstacle_distance(ob, px: float, py: float) -> float:
    """Distance from p to an obstacle as drawn (its solid: 0 inside)."""
    if ob.kind == "circle":
        return max(0.0, math.hypot(px - ob.center[0], py - ob.center[1]) - ob.radius)
    if ob.kind == "segment":
        return segment_distance(px, py, ob.points[0], ob.points[1])
    if point_in_polygon(px, py, ob.points):
        return 0.0
    pts = ob.points
    return min(segment_distance(px, py, pts[i], pts[(i + 1) % len(pts)])
               for i in range(len(pts)))


def bounding_radius(ob) -> float:
    """Radius of a disc around the obstacle's reference point that holds it."""
    if ob.kind == "circle":
        return ob.radius
    cx, cy = ob.reference
    return max(math.hypot(x - cx, y - cy) for x, y in ob.points)


def edges(ob):
    """The obstacle's boundary as segments ((ax, ay), (bx, by)); none for a circle."""
    if ob.kind == "segment":
        return [ob.points]
    if ob.kind == "polygon":
        p = ob.points
        return [(p[i], p[(i + 1) % len(p)]) for i in range(len(p))]
    return []


def walls(size) -> list:
    """The box's four edges, counter-clockwise from the origin."""
    W, H = size
    c = [(0.0, 0.0), (W, 0.0), (W, H), (0.0, H)]
    return [(c[i], c[(i + 1) % 4]) for i in range(4)]
