"""The exact sector lidar: against brute-force dense rays, and hand-made cases."""

import math

import numpy as np
import pytest

from fzc.sim import lidar
from fzc.sim.arrays import Arrays

S, FOV, R = 7, math.pi, 80.0
W_SECTOR = FOV / S


def make(segs=(), circs=(), solid=False, model=0, rays=16, radius=0.5, see_robots=True):
    """Arrays for a bare world: each segment its own group (or one solid polygon)."""
    segs = np.array(segs, dtype=float).reshape(-1, 4)
    if solid:
        grp = np.array([[0, len(segs), -1, 1]], dtype=np.int64)
        box = [[segs[:, [0, 2]].min(), segs[:, [1, 3]].min(),
                segs[:, [0, 2]].max(), segs[:, [1, 3]].max()]]
    else:
        grp = np.array([[k, k + 1, -1, 0] for k in range(len(segs))], dtype=np.int64).reshape(-1, 4)
        box = [[min(a, c), min(b, d), max(a, c), max(b, d)] for a, b, c, d in segs]
    circs = np.array(circs, dtype=float).reshape(-1, 3)
    return Arrays(seg=segs, grp=grp, gbox=np.array(box, dtype=float).reshape(-1, 4),
                  circ=circs, cown=np.full(len(circs), -1, dtype=np.int64),
                  offs=np.zeros((2, 0, 2)), targets=np.zeros((2, 2)),
                  noise=np.zeros((0, 1, S)), starts=np.zeros((1, 3)), dt=0.5, v0=1.0,
                  radius=radius, max_turn=0.17, lidar_range=R, fov=FOV, sectors=S,
                  model=model, rays=rays, see_robots=see_robots, d_miss=5.0, max_steps=1)


def scan(w, px, py, h, others=(), hidden=None):
    X = np.array([px] + [o[0] for o in others], dtype=float)
    Y = np.array([py] + [o[1] for o in others], dtype=float)
    act = np.ones(len(X), dtype=np.bool_)
    L = np.empty(S)
    clear, near = lidar.sense(w, 0, px, py, h, 0, X, Y, act, np.empty((S + 1, 2)), L,
                              None if hidden is None else np.asarray(hidden, np.bool_))
    return L, clear, near


def brute(px, py, h, segs, circs, nr):
    """Independent check: nr rays per sector, both wedge edges included."""
    L = np.full(S, R)
    for j in range(S):
        a = h - FOV / 2 + (j + np.linspace(0.0, 1.0, nr)) * W_SECTOR
        ux, uy = np.cos(a), np.sin(a)
        for ax, ay, bx, by in segs:
            ax, ay, bx, by = ax - px, ay - py, bx - px, by - py
            dx, dy = bx - ax, by - ay
            den = ux * dy - uy * dx
            with np.errstate(all="ignore"):
                s = (ax * dy - ay * dx) / den
                q = (ax * uy - ay * ux) / den
            ok = (den != 0) & (s >= 0) & (q >= 0) & (q <= 1)
            if ok.any():
                L[j] = min(L[j], s[ok].min())
        for cx, cy, r in circs:
            cx, cy = cx - px, cy - py
            sp = ux * cx + uy * cy
            h2 = r * r - (cx * cx + cy * cy - sp * sp)
            ok = (sp > 0) & (h2 >= 0)
            if ok.any():
                L[j] = min(L[j], (sp[ok] - np.sqrt(h2[ok])).min())
    return L


def test_exact_against_dense_rays_on_random_worlds():
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(60):
        segs = rng.uniform(0, 120, (10, 4))
        circs = np.c_[rng.uniform(0, 120, (4, 2)), rng.uniform(1, 10, 4)]
        px, py = rng.uniform(30, 90, 2)
        h = rng.uniform(-math.pi, math.pi)
        if any(math.hypot(cx - px, cy - py) <= r for cx, cy, r in circs):
            continue
        L, _, _ = scan(make(segs, circs), px, py, h)
        B = brute(px, py, h, segs, circs, 3000)
        assert np.all(L <= B + 1e-9), (L, B)  # never farther than any ray's hit
        assert np.all(B - L <= 0.05), (L, B)  # and the densest rays come close
        checked += 1
    assert checked > 40


def test_rays_model_is_never_nearer_than_exact():
    rng = np.random.default_rng(6)
    for _ in range(20):
        segs = rng.uniform(0, 120, (8, 4))
        px, py, h = 60.0, 60.0, rng.uniform(-3, 3)
        Le, _, _ = scan(make(segs), px, py, h)
        Lr, _, _ = scan(make(segs, model=1, rays=64), px, py, h)
        assert np.all(Le <= Lr + 1e-9)


def test_wall_straight_ahead_at_known_distance_per_sector():
    # a long wall x = 30 across the view; robot at the origin heading +x
    L, clear, _ = scan(make([(30, -1000, 30, 1000)]), 0.0, 0.0, 0.0)
    for j in range(S):
        lo, hi = -FOV / 2 + j * W_SECTOR, -FOV / 2 + (j + 1) * W_SECTOR
        # nearest point of the wall inside the wedge: the foot of the
        # perpendicular if the wedge holds the direction 0, else its edge nearer to 0
        ang = 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))
        want = min(R, 30.0 / math.cos(ang))
        assert L[j] == pytest.approx(want, abs=1e-9)
    assert clear == pytest.approx(30.0)
    assert L[3] == pytest.approx(30.0)  # L4, the middle sector, sees the foot


def test_nothing_in_range_reads_range():
    L, clear, near = scan(make([(200, -5, 200, 5)]), 0.0, 0.0, 0.0)
    assert np.all(L == R) and clear > R and near == math.inf


def test_circle_in_one_sector_and_seen_by_edge_rays():
    # a disc dead ahead at 20 m: the middle sector reads 20 - r
    L, clear, _ = scan(make(circs=[(20, 0, 6)]), 0.0, 0.0, 0.0)
    assert L[3] == pytest.approx(14.0)
    assert clear == pytest.approx(14.0)
    # its neighbours see only the part inside their wedges: entry of the shared edge ray
    a = W_SECTOR / 2
    s = 20 * math.cos(a)
    want = s - math.sqrt(36 - (400 - s * s))
    assert L[2] == pytest.approx(want) and L[4] == pytest.approx(want)
    assert np.all(L[[0, 1, 5, 6]] == R)


def test_segment_crossing_a_sector_edge():
    # a short segment straddling the edge between L4 and L5 (angle W/2 to the left)
    e = W_SECTOR / 2
    c = np.array([25 * math.cos(e), 25 * math.sin(e)])
    t = np.array([-math.sin(e), math.cos(e)])  # perpendicular to the edge ray
    a, b = c - 2 * t, c + 2 * t
    L, _, _ = scan(make([(*a, *b)]), 0.0, 0.0, 0.0)
    # both sectors meet it where the edge ray crosses it, at 25 m
    assert L[3] == pytest.approx(25.0) and L[4] == pytest.approx(25.0)
    assert np.all(np.delete(L, [3, 4]) == R)
    # shifted along itself into L5 alone: L4 sees nothing, L5 its end nearest the edge
    L, _, _ = scan(make([(*(c + 0.5 * t), *(c + 4.5 * t))]), 0.0, 0.0, 0.0)
    assert L[3] == R
    assert L[4] == pytest.approx(math.hypot(25.0, 0.5))


def test_other_robot_is_a_disc_and_counts_as_near():
    L, clear, near = scan(make(), 0.0, 0.0, math.pi / 2, others=[(0.0, 12.0)])
    assert L[3] == pytest.approx(11.5)  # 12 m away, radius 0.5, straight ahead
    assert near == pytest.approx(12.0)
    assert clear > R  # robots are not obstacles for the collision count


@pytest.mark.parametrize("model", [0, 1])
def test_robots_left_out_of_the_scan_still_count_as_near(model):
    """[lidar] see_robots = false: another robot straight ahead is not in the
    scan, an obstacle behind it is, and the nearest-robot distance (for the
    contact count) is the same as when robots are seen."""
    wall = [(-5.0, 30.0, 5.0, 30.0)]
    seen, _, near_seen = scan(make(wall, model=model), 0.0, 0.0, math.pi / 2,
                              others=[(0.0, 12.0)])
    blind, clear, near = scan(make(wall, model=model, see_robots=False), 0.0, 0.0,
                              math.pi / 2, others=[(0.0, 12.0)])
    tol = 0.0 if model == 0 else 0.1  # sampled rays: never nearer, a little farther
    assert 11.5 - 1e-9 <= seen[3] <= 11.5 + tol + 1e-9
    assert 30.0 - 1e-9 <= blind[3] <= 30.0 + tol + 1e-9
    assert near == near_seen == pytest.approx(12.0)
    assert clear == pytest.approx(30.0)


def test_a_hidden_robot_is_left_out_of_the_scan_but_still_near():
    """lane_hold hides robots waiting on their hold points from the others' scans:
    that robot alone is left out (another is still seen), and it still counts as
    near (the contact count)."""
    wall = [(-5.0, 30.0, 5.0, 30.0)]
    w = make(wall)
    L, _, near = scan(w, 0.0, 0.0, math.pi / 2, others=[(0.0, 12.0), (0.0, 20.0)],
                      hidden=[False, True, False])
    assert L[3] == pytest.approx(19.5)  # the second robot, not the hidden first
    assert near == pytest.approx(12.0)
    L, _, near = scan(w, 0.0, 0.0, math.pi / 2, others=[(0.0, 12.0), (0.0, 20.0)],
                      hidden=[False, True, True])
    assert L[3] == pytest.approx(30.0) and near == pytest.approx(12.0)


def test_behind_the_robot_is_not_seen():
    L, clear, _ = scan(make([(-10, -5, -10, 5)]), 0.0, 0.0, 0.0)
    assert np.all(L == R)
    assert clear == pytest.approx(10.0)  # the clearance looks all round


def test_centre_inside_a_polygon_reads_zero():
    sq = [(-5, -5, 5, -5), (5, -5, 5, 5), (5, 5, -5, 5), (-5, 5, -5, -5)]
    L, clear, _ = scan(make(sq, solid=True), 0.0, 0.0, 0.3)
    assert np.all(L == 0.0) and clear == 0.0
    L, clear, _ = scan(make(sq, solid=True), 20.0, 0.0, 0.0)  # outside, facing away
    assert np.all(L == R) and clear == pytest.approx(15.0)


def test_centre_inside_a_circle_reads_zero():
    L, clear, _ = scan(make(circs=[(1, 0, 3)]), 0.0, 0.0, 0.0)
    assert np.all(L == 0.0) and clear == 0.0


SCRATCH = (np.empty((S + 1, 2)), np.empty(S))  # clearance's unused scan arrays


def test_clearance_is_sense_clearance_without_the_scan():
    """lidar.clearance (the guard's check) measures what sense's first return does,
    obstacles and walls only, 0 inside a solid polygon; `within` only skips what is
    farther than it."""
    rng = np.random.default_rng(5)
    square = [(40, 40, 60, 40), (60, 40, 60, 60), (60, 60, 40, 60), (40, 60, 40, 40)]
    for w in (make(square, [(20, 70, 4)], solid=True), make(square, [(20, 70, 4)])):
        for _ in range(200):
            px, py = rng.uniform(0, 100, 2)
            _, clear, _ = scan(w, px, py, rng.uniform(-math.pi, math.pi))
            assert lidar.clearance(w, 0, px, py, 200.0, *SCRATCH) == pytest.approx(clear, abs=1e-12)
            near = lidar.clearance(w, 0, px, py, 3.0, *SCRATCH)
            assert near == pytest.approx(clear, abs=1e-12) or (clear > 3.0 and near > 3.0)
    inside = make(square, solid=True)
    assert lidar.clearance(inside, 0, 50.0, 50.0, 200.0, *SCRATCH) == 0.0
    assert lidar.clearance(make(square), 0, 50.0, 50.0, 200.0, *SCRATCH) == pytest.approx(10.0)
