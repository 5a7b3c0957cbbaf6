"""The episode's parts that do not call the controllers: the switch's and the
guard's tests, the escape from seek-avoid cycles, giving way, the lane hold and the
rendezvous, the per-pose counts, and the codes and columns of the results.

They live apart from fzc/sim/episode.py, the template that fzc/sim/scenario.py copies
for each set of controllers (binding their kernels as globals), so that they are
compiled once and cached here, not again in every copy: a new controller structure
(a tuned file whose sets were merged) compiles only the episode's loop. See
episode.py for what each part does in a step.
"""

import math

import numpy as np
from numba import njit

from fzc.sim import coordinator, lidar, robots

_nb = njit(cache=True, error_model="numpy")

FUZZY, HANDCODED, AVOID_ONLY, SEEK_ONLY = 0, 1, 2, 3
# behaviour codes in the record
B_AVOID, B_SEEK, B_AVOID_MIRRORED = 0, 1, 2
# per-robot result columns: floats, ints
F_ARRIVAL, F_FINAL_DIST, F_PATH, F_L7DEV, F_MIN_CLEAR, N_F = 0, 1, 2, 3, 4, 5
I_COLLISIONS, I_CONTACTS, I_STEPS, I_SCANS, I_BLOCKED, N_I = 0, 1, 2, 3, 4, 5


@_nb
def _hold_state(aux, hold_aux, n):
    """Held outputs' values (`hold: yes`), one row per robot: their defaults at the start."""
    s = np.empty((n, hold_aux.shape[0]))
    for i in range(n):
        for j in range(hold_aux.shape[0]):
            s[i, j] = aux[hold_aux[j]]
    return s


@_nb
def _pack(theta, aux, nw):
    """theta | aux | a workspace of nw values: the one array a kernel's call_nb takes
    (its single-row path: the batch path's operations in its order, so the same bits,
    without the batch's loops and array views)."""
    na, nx = theta.shape[0], aux.shape[0]
    s = np.empty(na + nx + nw)
    s[:na] = theta
    s[na:na + nx] = aux
    return s


@_nb
def _held(s, at, hold_aux, state, i):
    """Before a call for robot i: where nothing fires, its held outputs give state[i]
    (into the aux part of s, which starts at `at`)."""
    for j in range(hold_aux.shape[0]):
        s[at + hold_aux[j]] = state[i, j]


@_nb
def _keep(out, hold_out, state, i):
    """After the call: robot i's held outputs are what it just got."""
    for j in range(hold_out.shape[0]):
        state[i, j] = out[hold_out[j]]


BACK_CLEAR = 20.0  # m: escape_after turns a robot back with its scan this clear toward the target
BACK_FRONT = 10.0  # m: ... and its turning back ends with something this near ahead
BACK_STEADY = 0.5  # ... only after it avoided throughout this share of the stall (its end)


@_nb
def _escape(d, best, stall, side, back, i, after, margin, b, Li, steady):
    """escape_after: robot i, at distance d, has come no nearer than `margin`
    inside its best so far for `after` steps. With its target behind it (bearing b
    beyond 90 deg), the half of its scan Li on the target's side clear beyond
    BACK_CLEAR and `steady` (it avoided throughout the stall's last BACK_STEADY
    share), it turns back: it seeks until it faces the target (`back`; the caller
    ends it). Its boundary then leads away from the target, and swapping sides
    would follow it on (along a straight wall both sides run on). Otherwise it swaps
    the side its avoidance keeps the boundary on (the mirrored scan, the turn
    negated). Either way it starts counting again from here."""
    if d < best[i] - margin:
        best[i] = d
        stall[i] = 0
        return
    stall[i] += 1
    if stall[i] >= after:
        S = Li.shape[0]
        clear = Li[:S // 2].min() if b < 0.0 else Li[S - S // 2:].min()
        if steady and abs(b) > math.pi / 2 and clear > BACK_CLEAR:
            back[i] = True
        else:
            side[i] = not side[i]
        stall[i] = 0
        best[i] = d


@_nb
def _front(Li):
    """The nearest thing ahead in scan Li: the least of its three middle sectors."""
    m = Li.shape[0] // 2
    return min(Li[m - 1], Li[m], Li[m + 1])


@_nb
def _clear_to(b, Li, d, fov, rng, side, ahead):
    """seek_clear: the sector of scan Li (fov wide) that holds bearing b reads at least
    d (the distance to the seek point) or, for a point beyond the lidar's range rng,
    nothing at all, or (seek_ahead > 0) at least `ahead`, whichever is least; and the
    sectors either side of it are clear beyond `side`."""
    S = Li.shape[0]
    if abs(b) >= 0.5 * fov:
        return False
    j = min(S - 1, max(0, int((b + 0.5 * fov) / (fov / S))))
    if Li[j] < min(d, rng if ahead <= 0.0 else min(rng, ahead)):
        return False
    return min(Li[max(0, j - 1)], Li[min(S - 1, j + 1)]) >= side


@_nb
def _turning_back(b, Li):
    """A robot escape_after turned back goes on seeking while its target's bearing b
    is beyond 45 deg and nothing is within BACK_FRONT in its three middle sectors."""
    return abs(b) >= math.pi / 4 and _front(Li) >= BACK_FRONT


@_nb
def _robot_near(i, X, Y, x1, y1, active, hid, D, reach, ahead_seen):
    """guard_robots: whether the move of robot i to (x1, y1) puts its centre within
    `reach` of another active robot's centre, nearer that robot than robot i is now.
    With `ahead_seen` (the right of way) only a robot it sees (not `hid`) that is
    nearer the target (D; the lower index on a tie) counts; without it (the bumper,
    `reach` a diameter: the bodies would overlap) every one does, seen or not, ahead
    or not. The robots move one after another, each against the others' poses of the
    moment, so with the bumper no move ever makes two robots overlap, or overlap more."""
    for k in range(X.shape[0]):
        if k == i or not active[k]:
            continue
        if ahead_seen and (hid[k] or not (D[k] < D[i] or (D[k] == D[i] and k < i))):
            continue  # the robot ahead has the right of way: never both stopped
        dx1, dy1 = X[k] - x1, Y[k] - y1
        d1 = math.sqrt(dx1 * dx1 + dy1 * dy1)
        if d1 < reach:
            dx0, dy0 = X[k] - X[i], Y[k] - Y[i]
            if d1 < math.sqrt(dx0 * dx0 + dy0 * dy0):
                return True
    return False


@_nb
def _guarded(w, t, i, X, Y, H, turn, Li, x1, y1, h1, ds, guard, blk, u, Ls, robots_too,
             bumper, active, hid, D, tx, ty):
    """guard: a move that would end within `guard` of an obstacle or wall (closer than
    the robot is now), with `robots_too` within it of a robot ahead, or with `bumper`
    touching any robot (both `_robot_near`; the bumper at the pose it would stop at:
    where it crosses the arrival circle, if it does), is not made; the robot turns in
    place (`_turn_aside`)."""
    reach = w.radius + guard
    c1 = lidar.clearance(w, t + 1, x1, y1, reach + ds, u, Ls)
    stop = False
    if c1 < reach:
        c0 = lidar.clearance(w, t + 1, X[i], Y[i], reach + ds, u, Ls)
        stop = c1 < c0  # else moving away, or along: let it
    if not stop and robots_too:
        stop = _robot_near(i, X, Y, x1, y1, active, hid, D, w.radius + reach, True)
    if not stop and bumper:
        ex, ey = x1, y1
        s = robots.crossing(X[i], Y[i], x1, y1, tx, ty, w.d_miss)
        if s >= 0.0:  # where it would stop, crossing the arrival circle
            ex, ey = X[i] + s * (x1 - X[i]), Y[i] + s * (y1 - Y[i])
        stop = _robot_near(i, X, Y, ex, ey, active, hid, D, 2.0 * w.radius, False)
    if not stop:
        blk[i] = 0
        return x1, y1, h1, ds
    return X[i], Y[i], _turn_aside(w, i, H, turn, Li, blk), 0.0


@_nb
def _turn_aside(w, i, H, turn, Li, blk):
    """The heading of a robot whose move is not made: turned in place at the most it
    can, but no more than a quarter turn (a robot that can turn further in a step,
    omega_max dt > pi / 2, would turn back, or past pi to the other side), to the side
    its controller turned to (the side with more room when it asked for no turn),
    keeping that side while it stays blocked."""
    if blk[i] == 0:
        if turn > 1e-9:
            blk[i] = 1
        elif turn < -1e-9:
            blk[i] = -1
        else:
            S = Li.shape[0]
            right = 0.0
            lft = 0.0
            for j in range(S // 2):
                right += Li[j]
                lft += Li[S - 1 - j]
            blk[i] = 1 if lft >= right else -1
    return robots.wrap(H[i] + blk[i] * min(w.max_turn, 0.5 * math.pi))


@_nb
def _gives_way(i, X, Y, H, active, dist, angle):
    """give_way: another active robot's centre within dist of robot i and within
    angle of its heading."""
    for k in range(X.shape[0]):
        if k == i or not active[k]:
            continue
        dx, dy = X[k] - X[i], Y[k] - Y[i]
        if dx * dx + dy * dy < dist * dist:
            rel = math.atan2(dy, dx) - H[i]
            if abs(math.atan2(math.sin(rel), math.cos(rel))) <= angle:
                return True
    return False


HOLD_TOL = 0.05  # m: a robot this near its lane's hold point waits there
FACE_TOL = math.radians(1.0)  # a robot facing its hold point (or, waiting, in) this nearly
FACE_WIDE = math.radians(60.0)  # ... and further than a step from it, this nearly
HOLD_GAIN = 1.0  # m: how much nearer than before a robot on its way must come to count


# lane_hold with guard_robots, where two neighbours' hold points are less than two
# diameters apart (no robot fits between them untouched): a robot going round the ring
# turns in no further ahead of its lane than this share of the least angle between two
# lanes (and no further than its turning radius allows), so its turn never crosses
# the lane of a neighbour that waits there, where the bumper would wedge it
LEAD_SHARE = 0.5


@_nb
def _lane_gap(phi, active):
    """The least angle between two active robots' lanes (2 pi for one robot)."""
    g = 2.0 * math.pi
    for i in range(phi.shape[0]):
        if not active[i]:
            continue
        for k in range(i + 1, phi.shape[0]):
            if active[k]:
                g = min(g, abs(robots.wrap(phi[i] - phi[k])))
    return g


@_nb
def _hold_point(tx, ty, phi, hold):
    """Where robot with lane phi waits: on its lane, `hold` from the target."""
    return tx + hold * math.cos(phi), ty + hold * math.sin(phi)


@_nb
def _release(t, X, Y, brg, D, phi, inb, active, waiting, released, first_wait, gain, best,
             arrive, tx, ty, hold, wait, d_miss, deadline, step):
    """lane_hold at step t: mark the robots now waiting (inbound, within HOLD_TOL of
    their lane's hold point), and note the last step `gain` at which a robot still on
    its way came HOLD_GAIN nearer than its nearest so far (`best`, its route's length
    D). Returns (whether the team has gone in, the step the first began to wait,
    gain, the step at which those that went in cross the arrival circle). The team
    goes in once every active robot waits facing in along its lane (its seek bearing
    brg within FACE_TOL: it turns where it stands), or, with some waiting, once no
    robot on its way has gained for `wait` steps (0: no limit): those still coming
    may be late, those that stopped gaining are trapped; and, with some waiting, at
    step `deadline` at the latest, the last from which they still arrive by the
    episode's end. Then it stays gone, and the waiting mark names those that went.
    Their arrival step is fixed as they go: the farthest's distance left at v0
    (`step`: v0 dt, m a step), so that one of them slowed on the way (turning in, or
    pushed) does not slow the others with it."""
    if not released:
        released = True
        for i in range(D.shape[0]):
            if active[i]:
                hx, hy = _hold_point(tx, ty, phi[i], hold)
                if inb[i] and (X[i] - hx) ** 2 + (Y[i] - hy) ** 2 <= HOLD_TOL * HOLD_TOL:
                    waiting[i] = True
                    if first_wait < 0:
                        first_wait = t
                if not waiting[i]:
                    if D[i] < best[i] - HOLD_GAIN:
                        best[i] = D[i]
                        gain = t
                if not waiting[i] or abs(brg[i]) > FACE_TOL:
                    released = False
        if not released and first_wait >= 0 and (
                t >= deadline or (wait > 0 and t - max(first_wait, gain) >= wait)):
            released = True
        if released:
            far = 0.0
            for i in range(D.shape[0]):
                if active[i] and waiting[i]:
                    far = max(far, D[i] - d_miss)
            arrive = t + far / step
    return released, first_wait, gain, arrive


@_nb
def _hold_speed(s, x, y, h, turn, d, phi, inbound, waiting, released, left, hold, edge, tx,
                ty, d_miss, v0, dt, max_turn, bumped):
    """A robot's speed under lane_hold: s (as the stack set it) until the team goes in,
    but
      - in its lane (inbound, making for its hold point, approach.guide's `stop`):
        no further along its heading than the hold point's foot on it, and only
        while it faces the point within FACE_WIDE, or, within a step of it, within
        FACE_TOL; otherwise it turns where it stands. So it stops on the point, and
        does not circle it (slowed to the distance left alone, a robot facing across
        its point circles it, its turning radius shrinking no faster than the gap);
        but `bumped` (the guard stopped its last move), at s whichever way it faces,
        no further than the gap, so that it can get round what stopped it;
      - out of it: never into the circle of radius `edge` round the target (tx, ty),
        the hold circle widened by a robot's diameter (`_hold_edge`), so it passes
        no waiting robot closer than touching: the move stops where it would cross
        it;
    0 while it waits; once the team goes in, its distance left d - d_miss over the
    `left` steps to the team's arrival step (`_release`), at most ALPHA_HI v0, so that
    all cross the arrival circle together (a robot that was not waiting then goes on
    at s)."""
    if released:
        if not waiting:
            return s
        if left <= 0.0:
            return coordinator.ALPHA_HI * v0
        return min(coordinator.ALPHA_HI * v0, max(0.0, d - d_miss) / (left * dt))
    if waiting:
        return 0.0
    if inbound:
        hx, hy = _hold_point(tx, ty, phi, hold)
        gap = math.sqrt((hx - x) ** 2 + (hy - y) ** 2)
        h1 = h + robots.clip_turn(turn, max_turn)
        e = robots.wrap(math.atan2(hy - y, hx - x) - h1)
        if bumped:  # guard_robots: it may turn aside to get round what stopped it
            return min(s, gap / dt)
        if abs(e) > (FACE_TOL if gap <= s * dt else FACE_WIDE):
            return 0.0
        return min(s, gap * math.cos(e) / dt)
    r0 = math.sqrt((x - tx) ** 2 + (y - ty) ** 2)
    if r0 < hold - HOLD_TOL:
        return s  # inside already (a new target): it makes for its lane
    x1, y1, _, _ = robots.step(x, y, h, turn, s, dt, max_turn)
    r1 = math.sqrt((x1 - tx) ** 2 + (y1 - ty) ** 2)
    if r1 >= edge or r1 >= r0:
        return s
    if r0 <= edge + HOLD_TOL:
        return 0.0  # on the circle (to HOLD_TOL) or inside it, heading in
    return s * max(0.0, robots.crossing(x, y, x1, y1, tx, ty, edge))


@_nb
def _hold_edge(hold, ring, radius, margin):
    """How near the target a robot off its lane may come under lane_hold: the hold
    circle widened by a robot's diameter, so that a robot going round does not touch
    the robots waiting on it, and by `margin` (guard_robots: half a radius, so that it
    passes them with room rather than exactly touching, which the bumper would stop),
    but no further than halfway out to the lane ring, which it goes round on."""
    return min(hold + 2.0 * radius + margin, 0.5 * (hold + ring))


@_nb
def _count_pose(w, t, i, X, Y, H, active, u, L, resf, resi):
    """Collision and contact counts of robot i's pose against the world at step t."""
    c, near = lidar.sense(w, t, X[i], Y[i], H[i], i, X, Y, active, u, L)
    if c < w.radius:
        resi[i, I_COLLISIONS] += 1
    if near < 2.0 * w.radius:
        resi[i, I_CONTACTS] += 1
    if c < resf[i, F_MIN_CLEAR]:
        resf[i, F_MIN_CLEAR] = c
