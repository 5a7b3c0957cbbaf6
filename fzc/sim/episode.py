"""The compiled episode: the paper's two-layer control stack stepping every robot.

This file is a template. The fuzzy kernels are bound as module globals
(`avoid_call`, ...): numba freezes global dispatchers into the caller and
caches the result, which it cannot do for dispatchers passed as arguments
(they make "dynamic globals"). fzc/sim/scenario.py writes a copy of this text
with the bindings of three compiled kernels, keyed by the kernels and by the
source of every fzc/sim module, and imports it: so tuning (new theta arrays)
never recompiles, and an edited simulator never runs stale machine code.
Imported as it is, the module binds nothing and must not be called.

One step, all robots seeing the poses of the step's start:
  1. sense: lidar at each pose (robot_contacts / collisions counted at poses
     1..T_i, the results of the moves; the start is checked by the loader);
     with [scenario] lane_hold the robots waiting on their hold points are left
     out of the others' scans (not out of the contact count);
  2. stop rule (phase 1): any clearance min(L) - radius <= stop_clear ends it;
  3. FLC2 (if on): rank, (alpha_1, alpha_n), eq 3, heading offsets eqs 4-5;
  4. per robot: the switch (fuzzy selector, hand-coded, avoid-only,
     seek-only; with seek_clear, the selector's avoid is seek while the way to
     the seek point is clear, with seek_ahead as far as that) picks seek (turn
     toward theta_tgt, or theta_adj with FLC2; with [scenario] approach =
     "lanes", toward the point of the robot's lane, approach.py, which also
     gives FLC2's D_i and the selector's d_tgt; with lane_hold and guard_robots,
     lanes too close for a robot between two waiting ones are turned into no
     earlier than halfway from the neighbour's, `LEAD_SHARE`) or
     avoid (the avoidance controller's heading change, degrees -> radians;
     with the fuzzy selector and escape_after, on the mirrored scan with the
     turn negated while the robot's side is swapped); its speed alpha_i v0
     (FLC2) or v0, and 0.5 v0 while it gives way (give_way) to a robot ahead,
     and at most v0 while it avoids with something within slow_within ahead;
     with guard, a move that would end within guard of an obstacle or wall
     (nearer than the robot is) is not made: the robot turns in place (`_guarded`),
     and with guard_robots one that would end within guard of a robot ahead it sees,
     or touching any robot (the bumper: no two robots ever overlap);
     with [scenario] lane_hold, bounded by the hold (`_hold_speed`): off its lane
     never within a diameter of the hold circle, in it onto its hold point, 0 while it waits
     there for the team, and once the team goes in (`_release`) timed so that
     those that waited arrive together (FLC2 reads the speed the stack asked for);
     a robot the hold stops while it avoids seeks instead;
     a controller's held outputs (`hold: yes`) keep each robot's own last value
     (FLC2's: the team's), from the output's default at the start;
  5. move (robots.step), arrival by interpolation, leave the map.
"""

import math

import numpy as np
from numba import njit

from fzc.sim import approach, baseline, coordinator, lidar, robots
from fzc.sim.steps import (  # the parts compiled once, see steps.py
    FUZZY, HANDCODED, AVOID_ONLY, B_AVOID, B_SEEK, B_AVOID_MIRRORED, F_ARRIVAL,
    F_FINAL_DIST, F_PATH, F_L7DEV, F_MIN_CLEAR, I_COLLISIONS, I_CONTACTS, I_STEPS,
    I_SCANS, I_BLOCKED, _hold_state, _pack, _held, _keep, BACK_STEADY, _escape, _front,
    _clear_to, _turning_back, _guarded, _gives_way, HOLD_TOL, LEAD_SHARE, _lane_gap,
    _hold_point, _release, _hold_speed, _hold_edge, _count_pose)

# -- bindings: scenario.py replaces this block in the generated copy --
avoid_call = avoid_prep = select_call = select_prep = flc2_call = flc2_prep = None
AVOID_W = SELECT_W = FLC2_W = 1
AVOID_HOLD_OUT = AVOID_HOLD_AUX = SELECT_HOLD_OUT = SELECT_HOLD_AUX = None
FLC2_HOLD_OUT = FLC2_HOLD_AUX = None
# -- end of bindings --

_nb = njit(cache=True, error_model="numpy")


@_nb
def _episode(w, o, thA, auxA, thS, auxS, th2, aux2, resf, resi, traj, scan, spd_rec, beh_rec):
    n = w.starts.shape[0]
    S = w.sectors
    T = w.max_steps
    record = traj.shape[0] > 0
    noisy = w.noise.shape[0] > 0
    coord = o.coordination
    X = w.starts[:, 0].copy()
    Y = w.starts[:, 1].copy()
    H = w.starts[:, 2].copy()
    active = np.ones(n, np.bool_)
    v = np.full(n, w.v0)
    alpha = np.ones(n)
    adj = np.zeros(n)
    D = np.empty(n)
    brg = np.empty(n)
    turn = np.empty(n)
    spd = np.empty(n)
    asked = np.empty(n)
    beh = np.zeros(n, np.int64)
    order = np.empty(n, np.int64)
    L = np.empty((n, S))
    Ls = np.empty(S)
    u = np.empty((S + 1, 2))
    xa = np.empty(S)
    xs = np.empty(S + 2)
    x2 = np.empty(5)
    out1 = np.empty(1)
    out2 = np.empty(2)
    KA = _pack(thA, auxA, AVOID_W)  # each kernel's theta | aux | workspace
    KS = _pack(thS, auxS, SELECT_W)
    K2 = _pack(th2, aux2, FLC2_W)
    left = np.zeros(n, np.bool_)  # arrived in this step
    blk = np.zeros(n, np.int64)  # guard: the side a blocked robot turns to in place (+1 left)
    # escape_after: each robot's nearest D so far, steps since, avoidance side
    best = np.full(n, np.inf)
    stall = np.zeros(n, np.int64)
    side = np.zeros(n, np.bool_)
    back = np.zeros(n, np.bool_)  # ... turning back to its target
    sought = np.zeros(n, np.int64)  # ... the last step it sought
    # [scenario] approach = "lanes": each robot's lane round the target, whether it is in it
    lanes = w.lane_ring > 0.0
    lane_angle = approach.lane_angle(w.radius, w.d_miss, w.lane_gap)
    lane_lead = 0.0
    lead_t = 0.0
    if lanes:  # turn in a turning radius (at the top speed) before the lane (lane_hold
        # with guard_robots and tight lanes: at most LEAD_SHARE of their least gap, `lead_t`),
        # and no less than a step: a robot that turns on the spot (omega_max dt > 1 rad)
        # would step past so narrow a window on the ring, and rock about it for ever
        top = coordinator.ALPHA_HI * w.v0 * w.dt
        lane_lead = min(math.pi / 4, max(top / w.max_turn, top) / w.lane_ring)
    phi = np.zeros(n)
    inb = np.zeros(n, np.bool_)
    free = np.ones(approach.BEARINGS, np.bool_)
    Dsel = np.empty(n)
    # lane_hold: who waits in its lane for the team, and whether the team has gone in
    holds = lanes and w.lane_hold > 0.0
    waiting = np.zeros(n, np.bool_)  # after the team goes in: those that went together
    hid = np.zeros(n, np.bool_)  # left out of the others' scans: those waiting, until they go
    released = False
    first_wait = -1  # the step the first robot began to wait
    gain = -1  # the last step a robot on its way came nearer than its nearest so far
    hbest = np.full(n, np.inf)  # ... that nearest (its route's length)
    arrive = 0.0  # ... once it has gone in, the step it is to cross the arrival circle
    # ... and the last step it may wait to: those waiting still arrive by max_steps
    hold_deadline = T - int(math.ceil((w.lane_hold - w.d_miss) / (w.v0 * w.dt))) - 2
    # ... off their lanes, no nearer (with guard_robots half a radius further out)
    hold_edge = _hold_edge(w.lane_hold, w.lane_ring, w.radius,
                           0.5 * w.radius if o.guard_robots else 0.0)
    # held outputs (hold: yes): each robot's own last values, FLC2's one team's
    hA = _hold_state(auxA, AVOID_HOLD_AUX, n)
    hS = _hold_state(auxS, SELECT_HOLD_AUX, n)
    h2 = _hold_state(aux2, FLC2_HOLD_AUX, 1)
    resf[:, :] = 0.0
    resi[:, :] = 0
    resf[:, F_ARRIVAL] = np.nan
    resf[:, F_MIN_CLEAR] = np.inf
    n_active = n
    for i in range(n):
        if record:
            traj[0, i, 0], traj[0, i, 1], traj[0, i, 2] = X[i], Y[i], H[i]
        if robots.crossing(X[i], Y[i], X[i], Y[i], w.targets[0, 0], w.targets[0, 1],
                           w.d_miss) == 0.0:
            active[i] = False
            n_active -= 1
            resf[i, F_ARRIVAL] = 0.0
            resf[i, F_FINAL_DIST] = math.sqrt((X[i] - w.targets[0, 0]) ** 2
                                              + (Y[i] - w.targets[0, 1]) ** 2)
    t = 0
    stopped = False
    while t < T and n_active > 0:
        tx, ty = w.targets[t, 0], w.targets[t, 1]
        if lanes and (t == 0 or tx != w.targets[t - 1, 0] or ty != w.targets[t - 1, 1]):
            approach.free_bearings(w, t, tx, ty, free)  # a new target: new lanes
            approach.assign(X, Y, active, tx, ty, lane_angle, free, phi)
            lead_t = lane_lead
            if holds and o.guard_robots:  # no turning in across a waiting neighbour's lane
                g = _lane_gap(phi, active)  # ... where no robot fits between two waiting
                if 2.0 * w.lane_hold * math.sin(0.5 * g) < 4.0 * w.radius:
                    lead_t = min(lane_lead, LEAD_SHARE * g)
            inb[:] = False
            waiting[:] = False
            released = False
            first_wait = -1
            gain = -1
            hbest[:] = np.inf
        # 1. sense
        for i in range(n):  # lane_hold: a robot waiting on its hold point is out of the scans
            hid[i] = waiting[i] and not released
        for i in range(n):
            if not active[i]:
                continue
            c, near = lidar.sense(w, t, X[i], Y[i], H[i], i, X, Y, active, u, L[i],
                                  hid if holds else None)
            if noisy:
                for j in range(S):
                    L[i, j] = min(w.lidar_range, max(0.0, L[i, j] + w.noise[t, i, j]))
            if t > 0:
                if c < w.radius:
                    resi[i, I_COLLISIONS] += 1
                if near < 2.0 * w.radius:
                    resi[i, I_CONTACTS] += 1
            if c < resf[i, F_MIN_CLEAR]:
                resf[i, F_MIN_CLEAR] = c
        # 2. stop rule
        if o.stop_clear == o.stop_clear:
            for i in range(n):
                if active[i] and L[i].min() - w.radius <= o.stop_clear:
                    stopped = True
            if stopped:
                break
        for i in range(n):
            if active[i]:
                if lanes:
                    ax, ay, D[i], inb[i] = approach.guide(
                        X[i], Y[i], tx, ty, w.lane_ring, w.d_miss, lead_t, phi[i], inb[i],
                        w.lane_hold if holds and not released and not waiting[i] else 0.0)
                    brg[i], Dsel[i] = robots.bearing(X[i], Y[i], H[i], ax, ay)
                else:
                    brg[i], D[i] = robots.bearing(X[i], Y[i], H[i], tx, ty)
                    Dsel[i] = D[i]
                resi[i, I_SCANS] += 1
                if o.d_bf == o.d_bf:
                    resf[i, F_L7DEV] += abs(L[i, S - 1] - o.d_bf)
                if record:
                    for j in range(S):
                        scan[t, i, j] = L[i, j]
        if holds:
            released, first_wait, gain, arrive = _release(
                t, X, Y, brg, D, phi, inb, active, waiting, released, first_wait, gain, hbest,
                arrive, tx, ty, w.lane_hold, w.lane_wait, w.d_miss, hold_deadline, w.v0 * w.dt)
        # 3. coordination
        if coord:
            m = coordinator.rank(D, active, order)
            coordinator.inputs(D, v, order, m, x2)
            _held(K2, th2.shape[0], FLC2_HOLD_AUX, h2, 0)
            flc2_call(x2, K2, out2)
            _keep(out2, FLC2_HOLD_OUT, h2, 0)
            coordinator.factors(out2[0], out2[1], D, order, m, o.theta_max_adj, o.adj_sign,
                                alpha, adj)
        # 4. behaviour and control
        for i in range(n):
            if not active[i]:
                continue
            seek = True
            mirrored = False
            if o.switch == FUZZY:
                if o.escape_after > 0:
                    _escape(D[i], best, stall, side, back, i, o.escape_after, o.escape_margin,
                            brg[i], L[i], t - sought[i] > BACK_STEADY * o.escape_after)
                xs[0] = brg[i] / math.pi
                for j in range(S):
                    xs[j + 1] = L[i, j]
                xs[S + 1] = Dsel[i]
                _held(KS, thS.shape[0], SELECT_HOLD_AUX, hS, i)
                select_call(xs, KS, out1)
                _keep(out1, SELECT_HOLD_OUT, hS, i)
                seek = not (out1[0] < 0.5)  # 0 avoid, 1 seek; NaN (nothing fired): seek
                if not seek and o.seek_clear > 0.0:  # its way to its seek point is clear
                    seek = _clear_to(brg[i], L[i], Dsel[i], w.fov, w.lidar_range, o.seek_clear,
                                     o.seek_ahead)
                if back[i]:  # escape_after turned it back to its target
                    back[i] = _turning_back(brg[i], L[i])
                    seek = seek or back[i]
                mirrored = side[i]  # escape_after: the other side once stalled
            elif o.switch == HANDCODED:
                av, mirrored = baseline.decide(L[i], D[i], o.switch_dist)
                seek = not av
            elif o.switch == AVOID_ONLY:
                seek = False
            if seek:
                # eqs 4-5's offset, but not off a lane (approach = "lanes", inbound), nor
                # (lane_hold) on the way round the ring to it: the team waits for it there,
                # and an offset that turns it in would hold it at the hold circle
                offset = coord and not inb[i]
                if offset and holds:
                    offset = ((X[i] - tx) ** 2 + (Y[i] - ty) ** 2
                              > (w.lane_ring + approach.RING_MARGIN) ** 2)
                turn[i] = brg[i] + adj[i] if offset else brg[i]
                beh[i] = B_SEEK
                sought[i] = t
            else:
                if mirrored:
                    baseline.mirror(L[i], xa)
                else:
                    for j in range(S):
                        xa[j] = L[i, j]
                _held(KA, thA.shape[0], AVOID_HOLD_AUX, hA, i)
                avoid_call(xa, KA, out1)
                _keep(out1, AVOID_HOLD_OUT, hA, i)
                turn[i] = -out1[0] * o.avoid_scale if mirrored else out1[0] * o.avoid_scale
                beh[i] = B_AVOID_MIRRORED if mirrored else B_AVOID
            spd[i] = alpha[i] * w.v0 if coord else w.v0
            if o.slow_within > 0.0 and beh[i] != B_SEEK and _front(L[i]) < o.slow_within:
                spd[i] = min(spd[i], w.v0)  # slow_within: avoiding at the speed FLC1 learnt at
            if o.give_way > 0.0 and _gives_way(i, X, Y, H, active, o.give_way,
                                                o.give_way_angle):
                spd[i] = min(spd[i], coordinator.ALPHA_LO * w.v0)
            asked[i] = spd[i]
            if holds:
                bumped = o.guard_robots and blk[i] != 0  # the guard stopped its last move
                s_h = _hold_speed(spd[i], X[i], Y[i], H[i], turn[i], D[i], phi[i], inb[i],
                                  waiting[i], released, arrive - t, w.lane_hold, hold_edge, tx, ty,
                                  w.d_miss, w.v0, w.dt, w.max_turn, bumped)
                if s_h == 0.0 and not released and beh[i] != B_SEEK:
                    # held (waiting, its move into the hold circle, or a turn away from
                    # its hold point) while it avoids: it seeks instead, or the selector's
                    # avoid and seek would turn it back and forth where it stands (and a
                    # waiting robot turns to face in along its lane)
                    turn[i] = brg[i]
                    beh[i] = B_SEEK
                    s_h = _hold_speed(spd[i], X[i], Y[i], H[i], turn[i], D[i], phi[i], inb[i],
                                      waiting[i], released, arrive - t, w.lane_hold, hold_edge,
                                      tx, ty, w.d_miss, w.v0, w.dt, w.max_turn, bumped)
                if s_h == 0.0 and inb[i] and not waiting[i] and not released:
                    # in its lane within a step of its hold point, it moves only facing the
                    # point (FACE_TOL), but it steers for the pursuit point, which a robot
                    # beside its lane sees degrees away: it would stand facing that for
                    # ever. It turns for the hold point itself (on its lane the two agree).
                    hx, hy = _hold_point(tx, ty, phi[i], w.lane_hold)
                    hb, gap = robots.bearing(X[i], Y[i], H[i], hx, hy)
                    if gap <= spd[i] * w.dt:
                        turn[i] = hb
                        s_h = _hold_speed(spd[i], X[i], Y[i], H[i], turn[i], D[i], phi[i],
                                          inb[i], waiting[i], released, arrive - t, w.lane_hold,
                                          hold_edge, tx, ty, w.d_miss, w.v0, w.dt, w.max_turn,
                                          bumped)
                if s_h == 0.0 and not inb[i] and not waiting[i] and not released:
                    # off its lane on the hold edge, making for a point of the ring ahead
                    # (inside the ring, the chord to it dips across the edge): it would
                    # stand facing that point for ever. It turns along the edge, the way
                    # round to its lane, and goes on round it.
                    r0 = math.sqrt((X[i] - tx) ** 2 + (Y[i] - ty) ** 2)
                    if w.lane_hold - HOLD_TOL <= r0 <= hold_edge + HOLD_TOL:
                        psi = math.atan2(Y[i] - ty, X[i] - tx)
                        way = 0.5 * math.pi if robots.wrap(phi[i] - psi) >= 0.0 else -0.5 * math.pi
                        turn[i] = robots.wrap(psi + way - H[i])
                        s_h = _hold_speed(spd[i], X[i], Y[i], H[i], turn[i], D[i], phi[i],
                                          inb[i], waiting[i], released, arrive - t,
                                          w.lane_hold, hold_edge, tx, ty, w.d_miss, w.v0,
                                          w.dt, w.max_turn, bumped)
                spd[i] = s_h
        # 5. move and arrive
        any_left = False
        for i in range(n):
            left[i] = False
            if not active[i]:
                continue
            x1, y1, h1, ds = robots.step(X[i], Y[i], H[i], turn[i], spd[i], w.dt, w.max_turn)
            if o.guard > 0.0 and ds > 0.0:
                x1, y1, h1, ds = _guarded(w, t, i, X, Y, H, turn[i], L[i], x1, y1, h1, ds,
                                          o.guard, blk, u, Ls,
                                          o.guard_robots and w.see_robots and not inb[i],
                                          o.guard_robots, active, hid, D, tx, ty)
                if ds == 0.0:
                    resi[i, I_BLOCKED] += 1
            s = robots.crossing(X[i], Y[i], x1, y1, tx, ty, w.d_miss)
            if s >= 0.0:
                x1 = X[i] + s * (x1 - X[i])
                y1 = Y[i] + s * (y1 - Y[i])
                ds *= s
                resf[i, F_ARRIVAL] = t + s
                resf[i, F_FINAL_DIST] = math.sqrt((x1 - tx) ** 2 + (y1 - ty) ** 2)
                left[i] = True
                any_left = True
            X[i], Y[i], H[i] = x1, y1, h1
            v[i] = asked[i]  # FLC2 reads the speed the stack asked for (lane_hold may stop it)
            resf[i, F_PATH] += ds
            resi[i, I_STEPS] = t + 1
            if record:
                traj[t + 1, i, 0], traj[t + 1, i, 1], traj[t + 1, i, 2] = x1, y1, h1
                spd_rec[t, i] = spd[i]
                beh_rec[t, i] = beh[i]
        if any_left:
            for i in range(n):
                if left[i]:
                    active[i] = False
                    n_active -= 1
            for i in range(n):  # the crossing pose, against the world after the step
                if left[i]:
                    _count_pose(w, t + 1, i, X, Y, H, active, u, Ls, resf, resi)
        t += 1
    if not stopped:
        for i in range(n):  # the last pose of robots still on the map
            if active[i]:
                _count_pose(w, t, i, X, Y, H, active, u, Ls, resf, resi)
    for i in range(n):  # final distance of those that did not arrive
        if active[i]:
            resf[i, F_FINAL_DIST] = math.sqrt((X[i] - w.targets[t, 0]) ** 2
                                              + (Y[i] - w.targets[t, 1]) ** 2)
    return t


@njit(cache=True, error_model="numpy", nogil=True)
def serial(w, o, ThA, ThS, Th2, resf, resi, steps, traj, scan, spd_rec, beh_rec):
    """Episode p under (ThA[p], ThS[p], Th2[p]) into resf[p], resi[p], steps[p] (and
    the records [p] when their time axis is not empty), one after another. It
    releases the GIL: fzc/sim/scenario.py runs a population's candidates on the
    cores by calling it from threads, a candidate at a time (`_in_threads`). No
    parfor: numba's parallel lowering compiled the whole episode a second time,
    about 15 s for every set of controllers."""
    for p in range(ThA.shape[0]):
        auxA = avoid_prep(ThA[p])
        auxS = select_prep(ThS[p])
        aux2 = flc2_prep(Th2[p])
        steps[p] = _episode(w, o, ThA[p], auxA, ThS[p], auxS, Th2[p], aux2, resf[p], resi[p],
                            traj[p], scan[p], spd_rec[p], beh_rec[p])
