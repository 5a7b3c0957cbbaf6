"""Unicycle kinematics: turn, move, arrive.

A robot never stops before it arrives (but where [scenario] lane_hold has it wait
for the team: fzc/sim/episode.py). Each step it turns by the asked-for
heading change clipped to +-omega_max * dt, then moves forward speed * dt
along its new heading (semi-implicit Euler: the step's control acts in the
step; the position update is the Euler step of the new heading). A robot
arrives when its path comes within d_miss of the target: the crossing is
found on the straight move of the step, and the arrival time is t + s
(fractional steps, s in [0, 1]); its last pose is the crossing point.
"""

from __future__ import annotations

import math

from numba import njit

_nb = njit(cache=True, error_model="numpy")


@_nb
def wrap(a):
    """a in (-pi, pi]."""
    if -math.pi < a <= math.pi:
        return a
    r = a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))  # [-pi, pi)
    return math.pi if r <= -math.pi else r


@_nb
def clip_turn(turn, max_turn):
    """The heading change actually made: turn clipped to [-max_turn, max_turn]
    (a NaN request, a controller with nothing to say, goes straight)."""
    if turn != turn:
        return 0.0
    return min(max_turn, max(-max_turn, turn))


@_nb
def bearing(px, py, h, tx, ty):
    """(bearing of the target in the body frame, in (-pi, pi], CCW positive; distance)."""
    dx, dy = tx - px, ty - py
    return wrap(math.atan2(dy, dx) - h), math.sqrt(dx * dx + dy * dy)


@_nb
def crossing(x0, y0, x1, y1, tx, ty, d_miss):
    """The first s in [0, 1] where the move (x0, y0) -> (x1, y1) comes within
    d_miss of the target; -1 when it does not."""
    ex, ey = x0 - tx, y0 - ty
    c = ex * ex + ey * ey - d_miss * d_miss
    if c <= 0.0:
        return 0.0
    dx, dy = x1 - x0, y1 - y0
    a = dx * dx + dy * dy
    if a == 0.0:
        return -1.0
    b = 2.0 * (ex * dx + ey * dy)
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return -1.0
    s = (-b - math.sqrt(disc)) / (2.0 * a)
    if 0.0 <= s <= 1.0:
        return s
    return -1.0


@_nb
def step(x, y, h, turn, speed, dt, max_turn):
    """The pose after one step: (x', y', h', distance moved)."""
    h1 = wrap(h + clip_turn(turn, max_turn))
    ds = speed * dt
    return x + ds * math.cos(h1), y + ds * math.sin(h1), h1, ds
