"""FLC2's bookkeeping around the fuzzy kernel (paper section II-C, eqs 3-5).

Each step the active robots are ranked by their straight-line distance D_i to
the target (ties by robot index); FLC2 reads (D_1, D_n, v_1, v_n, D_1 - D_n)
of the closest and the farthest and answers (alpha_1, alpha_n), clipped to
[0.5, 1.5] (a NaN answer, no rule firing, counts as 1). The others get eq 3,
alpha_i = (i-1)/(n-1) (alpha_n - alpha_1) + alpha_1 by rank i; a robot alone
takes alpha_n (it is the one the team waits for). Speeds are alpha_i * v0
(+-50 % of the nominal speed, never compounding). Eqs 4-5 offset the seek
heading: theta_adj,i = theta_tgt,i + sign * beta_i * theta_max_adj with
beta_i = sqrt((1 - D_i / D_n) / alpha_i), D measured at the start of the step
(the poses step t-1 produced). sign = +1 (eq 4 as written: the offset turns
the robot counter-clockwise of the target bearing; any offset lengthens the
path, which is what lets a near robot lose time); -1 is an episode option.
"""

from __future__ import annotations

import math

from numba import njit

_nb = njit(cache=True, error_model="numpy")

ALPHA_LO, ALPHA_HI = 0.5, 1.5


@_nb
def rank(D, active, order):
    """order[:n] = the active robots by ascending D (ties: lower index first); n."""
    n = 0
    for i in range(D.shape[0]):
        if not active[i]:
            continue
        k = n
        while k > 0 and D[order[k - 1]] > D[i]:
            order[k] = order[k - 1]
            k -= 1
        order[k] = i
        n += 1
    return n


@_nb
def inputs(D, v, order, n, x):
    """FLC2's input vector (D1, Dn, v1, vn, dD) for a ranking of n robots."""
    first, last = order[0], order[n - 1]
    x[0] = D[first]
    x[1] = D[last]
    x[2] = v[first]
    x[3] = v[last]
    x[4] = D[first] - D[last]


@_nb
def _clip_alpha(a):
    if a != a:
        return 1.0
    return min(ALPHA_HI, max(ALPHA_LO, a))


@_nb
def factors(a1, an, D, order, n, theta_max_adj, sign, alpha, adj):
    """alpha[i] (eq 3) and the heading offset adj[i] (eqs 4-5) of each ranked robot."""
    a1 = _clip_alpha(a1)
    an = _clip_alpha(an)
    Dn = D[order[n - 1]]
    for r in range(n):
        i = order[r]
        if n == 1:
            a = an
        else:
            a = r / (n - 1) * (an - a1) + a1
        alpha[i] = a
        beta = 0.0
        if Dn > 0.0:
            beta = math.sqrt(max(0.0, 1.0 - D[i] / Dn) / a)
        adj[i] = sign * beta * theta_max_adj
