"""The hand-coded switch of Fig 8 (Juang et al. [10], as the paper describes it).

Avoid when something in the front sectors (the middle three) is nearer than
both the target and `switch_dist` (ours: 20 m by default, an episode option;
the paper gives no number); else seek. While avoiding, compare the left and the right readings
every step (the minimum of the three leftmost and of the three rightmost
sectors) and avoid toward the side with more room: more room on the left
means "right-side avoidance" (keep the obstacle on the right, turn left),
which is the avoidance controller run on the mirrored scan with its answer
negated; otherwise the controller as it is (it keeps a boundary on its left
and turns right at an obstacle ahead). Nothing damps the choice, so near a
convex corner seen head-on, where left and right read alike, it flips from
step to step: the flaw Fig 8(b) shows.
"""

from __future__ import annotations

from numba import njit

_nb = njit(cache=True, error_model="numpy")


@_nb
def decide(L, d_tgt, switch_dist):
    """(avoid?, mirrored?) for one scan L (sectors right to left)."""
    S = L.shape[0]
    mid = S // 2
    lo, hi = max(0, mid - 1), min(S, mid + 2)
    front = L[lo]
    for j in range(lo, hi):
        front = min(front, L[j])
    k = min(3, S)
    right, left = L[0], L[S - 1]
    for j in range(k):
        right = min(right, L[j])
        left = min(left, L[S - 1 - j])
    avoid = front < min(d_tgt, switch_dist)
    return avoid, left > right


@_nb
def mirror(L, out):
    """out = L read from the other side (L7..L1 as L1..L7)."""
    S = L.shape[0]
    for j in range(S):
        out[j] = L[S - 1 - j]
