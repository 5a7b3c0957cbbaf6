"""Kinematics, FLC2's bookkeeping (eqs 3-5) and the hand-coded switch, unit by unit."""

import math

import numpy as np
import pytest

from fzc.sim import baseline, coordinator, robots


def test_wrap_is_half_open_at_minus_pi():
    for a, want in [(0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi, math.pi),
                    (2 * math.pi + 0.25, 0.25), (-2 * math.pi - 0.25, -0.25)]:
        assert robots.wrap(a) == pytest.approx(want)
    for a in np.linspace(-20, 20, 101):
        w = robots.wrap(a)
        assert -math.pi < w <= math.pi
        assert math.cos(w) == pytest.approx(math.cos(a)) and math.sin(w) == pytest.approx(math.sin(a))


def test_turn_is_clipped_and_nan_goes_straight():
    m = math.radians(10)
    assert robots.clip_turn(1.0, m) == m
    assert robots.clip_turn(-1.0, m) == -m
    assert robots.clip_turn(0.05, m) == 0.05
    assert robots.clip_turn(math.nan, m) == 0.0


def test_step_turns_then_moves_at_speed():
    x, y, h, ds = robots.step(0.0, 0.0, 0.0, 1.0, 1.5, 0.5, math.radians(10))
    assert h == pytest.approx(math.radians(10))
    assert ds == 0.75
    assert (x, y) == pytest.approx((0.75 * math.cos(h), 0.75 * math.sin(h)))


def test_bearing_is_body_frame_ccw_positive():
    b, d = robots.bearing(0.0, 0.0, math.pi / 2, 10.0, 0.0)  # target to the right
    assert b == pytest.approx(-math.pi / 2) and d == pytest.approx(10.0)
    b, _ = robots.bearing(0.0, 0.0, 0.0, 0.0, 5.0)
    assert b == pytest.approx(math.pi / 2)


def test_arrival_crossing_is_interpolated():
    # moving from x=0 to x=1 toward a target at x=5.6 with d_miss 5: crossing at 0.6
    assert robots.crossing(0.0, 0.0, 1.0, 0.0, 5.6, 0.0, 5.0) == pytest.approx(0.6)
    assert robots.crossing(0.0, 0.0, 1.0, 0.0, 7.0, 0.0, 5.0) == -1.0  # not yet
    assert robots.crossing(0.0, 0.0, 1.0, 0.0, 3.0, 0.0, 5.0) == 0.0  # already inside
    assert robots.crossing(0.0, 0.0, 1.0, 0.0, 0.5, 9.0, 5.0) == -1.0  # passes by


def test_rank_ties_by_index():
    D = np.array([5.0, 1.0, 5.0, 3.0, 0.5])
    act = np.array([True, True, True, True, False])
    order = np.empty(5, np.int64)
    n = coordinator.rank(D, act, order)
    assert n == 4 and list(order[:4]) == [1, 3, 0, 2]


def test_eq3_interpolation_and_eq45_offsets():
    D = np.array([100.0, 400.0, 250.0])
    act = np.ones(3, np.bool_)
    order = np.empty(3, np.int64)
    n = coordinator.rank(D, act, order)
    alpha, adj = np.empty(3), np.empty(3)
    tmax = math.radians(30)
    coordinator.factors(0.7, 1.3, D, order, n, tmax, 1.0, alpha, adj)
    assert alpha[0] == pytest.approx(0.7) and alpha[1] == pytest.approx(1.3)
    assert alpha[2] == pytest.approx(1.0)  # rank 2 of 3: halfway (eq 3)
    assert adj[1] == 0.0  # the farthest robot is not deflected
    assert adj[0] == pytest.approx(math.sqrt((1 - 100 / 400) / 0.7) * tmax)  # eq 5
    assert adj[2] == pytest.approx(math.sqrt((1 - 250 / 400) / 1.0) * tmax)
    coordinator.factors(0.7, 1.3, D, order, n, tmax, -1.0, alpha, adj)
    assert adj[0] < 0  # the other side


def test_alphas_are_clipped_and_nan_is_one():
    D = np.array([1.0, 2.0])
    order = np.array([0, 1])
    alpha, adj = np.empty(2), np.empty(2)
    coordinator.factors(1.9476, 0.3147, D, order, 2, 0.5, 1.0, alpha, adj)
    assert list(alpha) == [1.5, 0.5]
    coordinator.factors(math.nan, 1.2, D, order, 2, 0.5, 1.0, alpha, adj)
    assert list(alpha) == [1.0, 1.2]
    coordinator.factors(0.6, 1.2, D, order, 1, 0.5, 1.0, alpha, adj)
    assert alpha[0] == 1.2  # a robot alone takes alpha_n


def test_flc2_inputs():
    D = np.array([30.0, 10.0, 20.0])
    v = np.array([1.0, 0.6, 1.4])
    order = np.array([1, 2, 0])
    x = np.empty(5)
    coordinator.inputs(D, v, order, 3, x)
    assert list(x) == [10.0, 30.0, 0.6, 1.0, -20.0]


def test_handcoded_switch():
    far = np.full(7, 80.0)
    assert baseline.decide(far, 300.0, 20.0) == (False, False)  # nothing ahead: seek
    L = far.copy()
    L[2:5] = 15.0
    assert baseline.decide(L, 300.0, 20.0)[0]  # wall ahead: avoid
    assert not baseline.decide(L, 10.0, 20.0)[0]  # the target is nearer than the wall
    L[:3] = 5.0  # crowded on the right: more room on the left -> mirrored controller
    assert baseline.decide(L, 300.0, 20.0) == (True, True)
    L = far.copy()
    L[2:5] = 15.0
    L[4:] = 5.0  # crowded on the left -> the controller as it is
    assert baseline.decide(L, 300.0, 20.0) == (True, False)
    out = np.empty(7)
    baseline.mirror(np.arange(7.0), out)
    assert list(out) == [6, 5, 4, 3, 2, 1, 0]
