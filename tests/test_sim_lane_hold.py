"""[scenario] lane_hold and lane_wait: robots wait in their lanes for the team, then go
in together (fzc/sim/steps.py's `_release` and `_hold_speed`), the keys, and
`fzc sim --lane-hold`."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fzc.errors import FzError
from fzc.sim import Controllers, Options, parse_world, run_episode
from fzc.sim import steps as parts
from fzc.sim.cli import sim
from fzc.sim.world_check import with_approach

from conftest import RULES

TARGET = (250.0, 250.0)
# six robots in a line, 25 m apart: with nothing to time them they arrive far apart
STARTS = [[20 + 25 * k, 20 + 10 * (k % 2), 0.785] for k in range(6)]


@pytest.fixture(scope="module")
def ctl():
    return Controllers.from_dir(RULES)


def _world(extra="", starts=STARTS, approach='"lanes"', max_steps=1500):
    return parse_world(
        f"[world]\nsize = [300, 300]\nmax_steps = {max_steps}\n[lidar]\nsee_robots = false\n"
        f"[scenario]\ntarget = [250, 250]\napproach = {approach}\nstarts = {starts}\n{extra}",
        "w.toml")


def _rho(res):
    return [np.hypot(r.trajectory[:, 0] - TARGET[0], r.trajectory[:, 1] - TARGET[1])
            for r in res.robots]


def test_the_team_waits_in_its_lanes_and_goes_in_together(ctl):
    """FLC2 off, so nothing times the robots: in their lanes alone they arrive over
    a hundred steps; waiting 9 m out for the last, within a thousandth of a step. None
    comes inside the hold circle before the last is there, and each waits standing."""
    free = run_episode(_world(), ctl, Options(coordination=False), record=True)
    assert free.all_arrived and free.arrival_spread > 100.0
    res = run_episode(_world("lane_hold = 9\n"), ctl, Options(coordination=False),
                      record=True)
    assert res.all_arrived and res.arrival_spread < 1e-3
    rho = _rho(res)
    # the step the last robot reached the hold circle: the team goes in from there
    last = max(int(np.argmax(r <= 9.0 + parts.HOLD_TOL)) for r in rho)
    for r, rob in zip(rho, res.robots):
        assert r[:last].min() >= 9.0 - 1e-9
        reached = int(np.argmax(r <= 9.0 + parts.HOLD_TOL))
        if reached < last - 1:  # an early one waited, standing still
            assert np.all(rob.speed[reached:last - 1] == 0.0)
            assert np.allclose(rob.trajectory[reached + 1:last, :2],
                               rob.trajectory[reached + 1, :2])


def test_with_flc2_on_the_hold_closes_what_is_left(ctl):
    on = run_episode(_world(), ctl, Options(), record=False)
    held = run_episode(_world("lane_hold = 9\n"), ctl, Options(), record=False)
    assert on.arrival_spread > 1e-3 and held.arrival_spread < 1e-6
    assert held.completion_step - on.completion_step < 10  # little time lost


def test_robots_that_see_each_other_still_go_in_together(ctl):
    """Robots in each other's scans, a 5 x 2 block, FLC2 on: the selector turns them
    away from the waiting ones. A robot the hold stops while it avoids seeks instead
    (else avoid and seek turn it back and forth on the hold circle, and the team goes
    in 73 steps apart when lane_wait runs out)."""
    block = [[20 + 8 * c, 20 + 8 * r, 0.785] for r in range(2) for c in range(5)]
    text = ("[world]\nsize = [300, 300]\nmax_steps = 1500\n[scenario]\n"
            f"target = [250, 250]\napproach = \"lanes\"\nstarts = {block}\n")
    lanes = run_episode(parse_world(text), ctl, Options(), record=False)
    assert lanes.all_arrived and lanes.arrival_spread > 50.0
    held = run_episode(parse_world(text + "lane_hold = 9\n"), ctl, Options(), record=True)
    assert held.all_arrived and held.arrival_spread < 1e-3
    # and none that moves comes within touching (a diameter, 1 m) of one standing on its
    # hold point: off their lanes they keep that far outside the hold circle (6 such
    # contacts when they went up to the circle itself)
    T = max(r.steps for r in held.robots)
    P = np.full((len(held.robots), T + 1, 2), np.nan)
    still = np.zeros((len(held.robots), T + 1), bool)
    for i, r in enumerate(held.robots):
        P[i, :r.steps + 1] = r.trajectory[:, :2]
        still[i, 1:r.steps + 1] = r.speed == 0.0
    for t in range(1, T + 1):
        standing, moving = P[still[:, t], t], P[~still[:, t], t]
        d = np.hypot(*(standing[:, None, :] - moving[None, :, :]).transpose(2, 0, 1))
        assert not np.any(d < 1.0), t


def test_a_waiting_robot_is_out_of_the_others_scans(ctl):
    """Robots that see each other: while one waits on its hold point, it is left out of
    the scan of another coming in behind it (the recorded scan is the one with it
    hidden, and differs from the one with it seen), and still counts for contacts."""
    from fzc.sim import lidar

    w = parse_world("[world]\nsize = [300, 300]\nmax_steps = 1500\n[scenario]\n"
                    "target = [250, 250]\napproach = \"lanes\"\nlane_hold = 9\n"
                    "starts = [[200, 200, 0.785], [60, 60, 0.785]]\n")
    res = run_episode(w, ctl, Options(coordination=False), record=True)
    a, b = res.robots
    assert res.all_arrived and res.arrival_spread < 1e-3
    rho_a, rho_b = _rho(res)
    waits = np.flatnonzero(a.speed == 0.0)
    checked = 0
    for t in waits[::10]:
        if t >= b.steps or rho_b[t] > 60.0:
            continue
        X = np.array([b.trajectory[t, 0], a.trajectory[t, 0]])
        Y = np.array([b.trajectory[t, 1], a.trajectory[t, 1]])
        L = {}
        for hide in (False, True):
            L[hide] = np.empty(w.lidar.sectors)
            lidar.sense(w.arrays, t, X[0], Y[0], b.trajectory[t, 2], 0, X, Y,
                        np.ones(2, bool), np.empty((w.lidar.sectors + 1, 2)), L[hide],
                        np.array([False, hide]))
        if not np.allclose(L[False], L[True]):  # the waiting robot is in view
            assert np.allclose(b.lidar[t], L[True])
            checked += 1
    assert checked > 0


def test_lane_wait_does_not_give_up_on_a_late_robot(ctl):
    """Five robots near the target and one 170 m behind them: it keeps coming nearer,
    so the team waits for it however short lane_wait is, and all go in together."""
    five = [[150 + 6 * k, 150 + 6 * (k % 2), 0.785] for k in range(5)]
    late = run_episode(_world("lane_hold = 9\nlane_wait = 30\n", five + [[20, 20, 0.785]]),
                       ctl, Options(coordination=False), record=True)
    assert late.all_arrived and late.arrival_spread < 1e-3
    first = min(int(np.argmax(r <= 9.0 + parts.HOLD_TOL)) for r in _rho(late)[:5])
    assert late.arrivals[0] > first + 100  # they waited far longer than 30 steps


def _release_run(D_of, steps, wait, waiting_from=0, deadline=10 ** 9):
    """parts._release over `steps` steps for robot 0 waiting on its hold point (from
    step waiting_from) and robot 1 on its way at distance D_of(t); the step the team
    goes in, or None."""
    f = parts._release.py_func
    X, Y = np.array([9.0, 100.0]), np.array([0.0, 0.0])
    phi = np.zeros(2)
    inb = np.array([True, False])
    active = np.ones(2, bool)
    waiting = np.zeros(2, bool)
    best = np.full(2, np.inf)
    released, first, gain, arrive = False, -1, -1, 0.0
    for t in range(steps):
        X[0] = 9.0 if t >= waiting_from else 20.0
        D = np.array([np.hypot(X[0], Y[0]), D_of(t)])
        released, first, gain, arrive = f(t, X, Y, np.zeros(2), D, phi, inb, active, waiting,
                                          released, first, gain, best, arrive, 0.0, 0.0, 9.0,
                                          wait, 5.0, deadline, 0.5)
        if released:
            # those that went in are to cross the arrival circle together: the
            # farthest's 4 m left at v0, 0.5 m a step
            assert arrive == t + 8.0
            return t
    return None


def test_lane_wait_counts_from_the_last_gain_of_a_robot_on_its_way():
    def coming(t):  # 1 m nearer every two steps
        return 300.0 - 0.5 * t

    def stuck(t):  # in, then round a loop 140-160 m out
        return 300.0 - 4.0 * t if t <= 40 else 150.0 + 10.0 * math.sin(t / 20.0)

    assert _release_run(coming, 500, wait=30) is None  # it keeps coming: no release
    t = _release_run(stuck, 500, wait=30)
    # its last gain, 1 m nearer than ever: on its way down to the loop's 140 m
    best, last = np.inf, -1
    for s in range(500):
        if stuck(s) < best - parts.HOLD_GAIN:
            best, last = stuck(s), s
    assert t == last + 30
    assert _release_run(stuck, 500, wait=0) is None  # no limit
    # nobody waiting yet: no release, however long the stall
    assert _release_run(stuck, 500, wait=30, waiting_from=10 ** 6) is None


def test_the_team_goes_in_by_the_last_step_that_still_arrives():
    """A robot on its way keeps the team waiting, but never past the deadline: the
    last step from which those waiting still cross the arrival circle by max_steps."""
    def coming(t):
        return 300.0 - 0.5 * t

    assert _release_run(coming, 500, wait=30, deadline=420) == 420
    assert _release_run(coming, 500, wait=0, deadline=420) == 420  # no limit but this
    # nobody waiting: the deadline alone sends nobody in
    assert _release_run(coming, 500, wait=30, waiting_from=10 ** 6, deadline=420) is None


def test_a_team_waiting_for_a_robot_that_cannot_come_in_time_goes_in_before_the_end(ctl):
    """Five robots near the target and one 325 m out with 400 steps to go: it gains all
    the way, so lane_wait never runs out, and the five go in at the deadline and cross
    together by the last step, where the sixth is still on its way."""
    five = [[150 + 6 * k, 150 + 6 * (k % 2), 0.785] for k in range(5)]
    w = _world("lane_hold = 9\n", five + [[20, 20, 0.785]], max_steps=400)
    res = run_episode(w, ctl, Options(coordination=False), record=True)
    a = np.array(res.arrivals[:5])
    assert res.arrivals[5] is None and np.all(a <= 400) and np.ptp(a) < 1e-3
    deadline = 400 - math.ceil((9 - 5) / (w.robot.speed * w.dt)) - 2
    assert np.all(a > deadline)  # they went in no earlier


def test_the_team_waits_again_for_a_new_target(ctl):
    extra = "lane_hold = 9\n[[scenario.retarget]]\nstep = 60\ntarget = [60, 250]\n"
    res = run_episode(_world(extra), ctl, Options(coordination=False), record=True)
    assert res.all_arrived and res.arrival_spread < 1e-3
    ends = np.array([r.trajectory[-1, :2] for r in res.robots])
    assert np.allclose(np.hypot(ends[:, 0] - 60, ends[:, 1] - 250), 5.0)


def test_the_hold_speed_brings_a_robot_onto_its_hold_point():
    """Its lane along +x, so its hold point is (9, 0); at most 1.5 m/s, 0.75 m a step."""
    f = parts._hold_speed.py_func

    def speed(x, y, h, inbound=True, **kw):
        a = dict(d=0.0, phi=0.0, inbound=inbound, waiting=False, released=False, left=0.0,
                 hold=9.0, edge=parts._hold_edge.py_func(9.0, 12.0, 0.5, 0.0), tx=0.0,
                 ty=0.0, d_miss=5.0, v0=1.0, dt=0.5, max_turn=0.1, bumped=False)
        a.update(kw)
        return f(1.5, x, y, h, 0.0, **a)

    # in its lane: onto the point, not past it; turning where it stands when it does
    # not face it (within a step: 1 deg; further: 60 deg)
    assert speed(9.5, 0.0, math.pi) == pytest.approx(1.0)  # 0.5 m left
    assert speed(12.0, 0.0, math.pi) == 1.5
    assert speed(9.5, 0.3, math.pi) == 0.0  # 31 deg off, within a step
    assert speed(12.0, 2.0, math.pi) == 1.5  # 34 deg off, 3.6 m away
    assert speed(12.0, 0.0, 0.0) == 0.0  # facing away
    # off its lane: never within a robot's diameter (1 m) of the hold circle, so never
    # touching a robot waiting on it
    assert speed(10.5, 0.0, math.pi, inbound=False) == pytest.approx(1.0)
    assert speed(10.0, 0.0, math.pi, inbound=False) == 0.0  # on that circle, heading in
    assert speed(9.5, 0.0, math.pi, inbound=False) == 0.0  # pushed inside it, heading in
    assert speed(9.5, 0.0, 0.0, inbound=False) == 1.5  # heading out
    assert speed(3.0, 0.0, 0.0, inbound=False) == 1.5  # inside the hold circle (a new target)
    # ... but no further out than halfway to the lane ring it goes round on
    assert parts._hold_edge.py_func(11.0, 12.0, 0.5, 0.0) == 11.5
    # guard_robots widens it by its margin, so a robot goes round the waiting ones with
    # room, rather than exactly touching them, which its bumper would stop
    assert parts._hold_edge.py_func(9.0, 12.0, 0.5, 0.25) == 10.25
    # bumped (the guard stopped its last move), a robot in its lane moves whichever way
    # it faces, to get round what stopped it, but no further than its hold point
    assert speed(12.0, 0.0, 0.0, bumped=True) == 1.5  # facing away
    assert speed(9.5, 0.3, math.pi, bumped=True) == pytest.approx(math.hypot(0.5, 0.3) / 0.5)
    assert speed(9.0, 0.0, math.pi, waiting=True) == 0.0
    # once the team goes in: its distance left over the steps to the team's arrival
    # step, at most 1.5 v0
    go = dict(released=True, waiting=True, left=8.0, d=7.0)
    assert speed(7.0, 0.0, math.pi, **go) == pytest.approx(0.5)  # 2 m in 8 steps
    assert speed(7.0, 0.0, math.pi, **dict(go, left=2.0)) == 1.5  # late: as fast as it goes
    assert speed(7.0, 0.0, math.pi, **dict(go, left=-1.0)) == 1.5
    assert f(0.7, 7.0, 0.0, math.pi, 0.0, 7.0, 0.0, True, False, True, 8.0, 9.0, 10.0, 0.0,
             0.0, 5.0, 1.0, 0.5, 0.1, False) == 0.7  # one that was not waiting goes on as it was


# ------------------------------------------------------------------ the keys


def test_keys_and_defaults():
    w = _world()
    assert w.scenario.lane_hold == 0.0 and w.arrays.lane_hold == 0.0
    w = _world("lane_hold = 9\n")
    assert (w.scenario.lane_hold, w.scenario.lane_wait) == (9.0, 300)
    assert (w.arrays.lane_hold, w.arrays.lane_wait) == (9.0, 300)
    assert _world("lane_hold = 9\nlane_wait = 30\n").arrays.lane_wait == 30
    assert _world("lane_hold = 0\n").arrays.lane_hold == 0.0  # written out: no hold


@pytest.mark.parametrize("extra, message", [
    ("lane_hold = 3\n", "w.toml:10: error: [scenario] lane_hold: lane_hold (3 m) must lie "
                        "between d_miss (5 m) and lane_ring (12 m)"),
    ("lane_hold = 12\n", "w.toml:10: error: [scenario] lane_hold: lane_hold (12 m)"),
    ("lane_hold = -1\n", "w.toml:10: error: [scenario] lane_hold: must be >= 0"),
    ("lane_wait = 30\n", "w.toml:10: error: [scenario] lane_wait: 'lane_wait' goes with "
                         "lane_hold"),
    ("lane_hold = 9\nlane_wait = 2.5\n", "w.toml:11: error: [scenario] lane_wait: expected "
                                         "an integer"),
    ("lane_hold = 9\nlane_wait = 5000\n", "w.toml:11: error: [scenario] lane_wait: must be "
                                          "<= 1500"),
])
def test_bad_keys_are_refused_at_their_line(extra, message):
    with pytest.raises(FzError) as e:
        _world(extra)
    assert message in e.value.render()


def test_the_hold_goes_with_lanes_only():
    with pytest.raises(FzError) as e:
        _world("lane_hold = 9\n", approach='"point"')
    assert "w.toml:10: error: [scenario] lane_hold: 'lane_hold' goes with approach" \
        in e.value.render()
    w = _world(approach='"point"')
    with pytest.raises(FzError, match="needs approach lanes"):
        with_approach(w, hold=9.0)
    assert with_approach(w, "lanes", 9.0).scenario.lane_hold == 9.0
    with pytest.raises(FzError, match="must lie between d_miss"):
        with_approach(w, "lanes", 20.0)
    held = _world("lane_hold = 9\n")
    assert with_approach(held, "point").scenario.lane_hold == 0.0  # no lanes, no hold
    assert with_approach(held, hold=0.0).scenario.lane_hold == 0.0


def test_replaced_keys_keep_only_the_lane_warnings_that_still_hold():
    """A tight ring warns at its line; replacing the approach (`fzc sim --approach`)
    drops the warning with the lanes, and keeping them does not add it twice. A hold
    with robots that see each other does not warn: it is fzc's default sensing, and
    the hold works with it (docs/tuning.md, "Waiting for the team")."""
    text = ("[world]\nsize = [300, 300]\n[scenario]\ntarget = [250, 250]\n"
            f"approach = \"lanes\"\nlane_ring = 8\nstarts = {STARTS}\nlane_hold = 7\n")
    w = parse_world(text, "w.toml")
    (d,) = w.warnings
    assert d.line == 6 and "lane_ring 8 m is less than" in d.message
    assert with_approach(w, "point").warnings == ()
    assert len(with_approach(w, "lanes", 7.0).warnings) == 1
    assert len(with_approach(w, see_robots=False).warnings) == 1


def test_sim_lane_hold_flag(tmp_path):
    p = tmp_path / "team.toml"
    p.write_text("[world]\nsize = [300, 300]\n[lidar]\nsee_robots = false\n"
                 f"[scenario]\ntarget = [250, 250]\nstarts = {STARTS}\n")
    out = tmp_path / "team.json"
    args = [str(p), "--rules", str(RULES), "--no-coordination", "--json", str(out),
            "--stack", "paper"]

    def spread(extra):
        r = CliRunner().invoke(sim, args + extra)
        assert r.exit_code == 0, r.output
        arr = [x["arrived_step"] for x in json.loads(out.read_text())["robots"]]
        return r.output, max(arr) - min(arr)

    text, free = spread(["--approach", "lanes"])
    assert "waiting" not in text and free > 100.0
    text, held = spread(["--approach", "lanes", "--lane-hold", "9"])
    assert "waiting for the team 9 m out" in text and held < 1e-3
    r = CliRunner().invoke(sim, args + ["--lane-hold", "9"])
    assert r.exit_code == 1 and "needs approach lanes" in r.output
    assert "Traceback" not in r.output
    # a tight ring's warning goes with the lanes: replaced by the point approach
    p.write_text(p.read_text().replace("[scenario]\n", "[scenario]\napproach = \"lanes\"\n"
                                                       "lane_ring = 8\n"))
    r = CliRunner().invoke(sim, args)
    assert r.exit_code == 0 and "warning: [scenario] lane_ring 8 m" in r.output
    r = CliRunner().invoke(sim, args + ["--approach", "point"])
    assert r.exit_code == 0 and "warning" not in r.output


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.integers(0, 12), st.integers(0, 12), st.floats(0, 6),
                          st.floats(0, 6), st.floats(-3.1, 3.1)),
                min_size=1, max_size=8, unique_by=lambda p: (p[0], p[1])),
       st.booleans())
def test_any_team_on_an_open_map_arrives_together(ctl, starts, coord):
    """Wherever a team starts on an open map (its walls out of the lidar's reach), facing
    anywhere, FLC2 on or off: every robot arrives, within a thousandth of a step of the
    others. Each start lies in its own 12 m cell of a grid (jittered by up to 6 m),
    so no two bodies overlap."""
    pts = [[150 + 12 * i + dx, 100 + 12 * j + dy, h] for i, j, dx, dy, h in starts]
    w = parse_world(
        "[world]\nsize = [700, 700]\nmax_steps = 1500\n[lidar]\nsee_robots = false\n"
        "[scenario]\ntarget = [450, 450]\napproach = \"lanes\"\nlane_hold = 9\n"
        f"lane_wait = 0\nstarts = {pts}\n")
    res = run_episode(w, ctl, Options(coordination=coord), record=False)
    assert res.all_arrived
    assert res.arrival_spread < 1e-3


def test_lane_gap_is_the_least_angle_between_active_lanes():
    f = parts._lane_gap.py_func
    phi = np.radians([-90.0, -78.0, -66.0, 170.0, -175.0])
    active = np.ones(5, np.bool_)
    assert math.degrees(f(phi, active)) == pytest.approx(12.0)  # -90 / -78, -78 / -66
    active[1] = False
    assert math.degrees(f(phi, active)) == pytest.approx(15.0)  # 170 / -175, across pi
    active[:] = [True, False, False, False, False]
    assert f(phi, active) == pytest.approx(2 * math.pi)  # one robot: nothing to cross


def test_a_robot_going_round_does_not_turn_in_across_a_waiting_neighbour():
    """30 robots in clutter under fzc's stack (a development map: teams.py's group
    "wide"): lanes 12 deg apart, a robot going round the ring to its lane. Turning in as
    far ahead as its turning radius allows (20 deg), it crossed the lane of the
    neighbour waiting there and stood wedged between two waiting robots, the bumper
    stopping it, 219 steps, and the team went in without it (spread 3.7 steps). With
    lanes that close (no robot fits between two neighbours waiting 9 m out) it turns in
    no earlier than halfway from the neighbour's lane: the team arrives together and no
    robot is stopped more than a few steps."""
    from fzc.repro import evaluate as E
    from fzc.sim.stack import HOLD, OPTIONS

    u = dict(E._UNSEEN[3], seed=E._UNSEEN[3]["seed"] + 13000, name="unseen_4+13000")
    w = with_approach(E._world(E._map_text(u, "a development map"), "m.toml", robots=30),
                      "lanes", HOLD)
    res = run_episode(w, Controllers.from_dir(RULES / "trained"), Options(**OPTIONS["fzc"]))
    assert res.all_arrived and res.arrival_spread <= 1.0
    assert max(r.blocked for r in res.robots) < 50
    assert sum(r.robot_contacts for r in res.robots) == 0


def test_a_robot_beside_its_lane_near_its_hold_point_turns_for_the_point():
    """Within a step of its hold point a robot moves only facing the point within
    FACE_TOL, but it steered for the pursuit point on its lane. Beside its lane (here
    0.6 m, a step of 1.5 m at dt = 1) that point lay 5 deg from the hold point as it
    saw them: it stood facing the one, waiting to face the other, until lane_wait sent
    the team in 300 steps later. It turns for the hold point now."""
    from fzc.sim.stack import OPTIONS

    w = parse_world("[world]\nsize = [100, 100]\ndt = 1.0\n[[obstacle]]\ntype = \"segment\"\n"
                    "a = [40, 0]\nb = [40, 70]\n[scenario]\ntarget = [80, 80]\n"
                    "approach = \"lanes\"\nlane_hold = 9\nstarts = [[10, 10, 0], [10, 30, 0]]\n",
                    "w.toml")
    res = run_episode(w, Controllers.from_dir(RULES / "trained"), Options(**OPTIONS["fzc"]),
                      record=True)
    assert res.all_arrived and res.arrival_spread <= 1.0
    assert res.completion_step < 150  # 404 while it stood
    for r in res.robots:  # nobody stands still for long, bar the wait for the last one
        still = np.all(np.diff(r.trajectory[:, :3], axis=0) == 0.0, axis=1)
        runs = np.diff(np.flatnonzero(np.diff(np.r_[0, still.astype(int), 0])))[::2]
        assert runs.max(initial=0) < 60


def test_a_robot_off_its_lane_on_the_hold_edge_goes_round_it():
    """Off its lane a robot may come no nearer than the hold edge, and it makes for a
    point of the lane ring ahead. Inside the ring (d_miss 15: ring 20 m, hold 17.5 m,
    edge 18.75 m) the chord to that point dips across the edge: the robot stood on
    the edge facing the point, for hundreds of steps, until lane_wait sent the team in
    without it (spread 35 steps for this team of 10). It goes round along the edge."""
    from fzc.sim import stack
    from fzc.sim.stack import OPTIONS

    starts = [[90, 80, 0.8013], [80, 80, 0.7854], [90, 70, 0.8166], [80, 70, 0.8008],
              [70, 80, 0.77], [90, 60, 0.8315], [70, 70, 0.7854], [80, 60, 0.8157],
              [60, 80, 0.7551], [90, 50, 0.8459]]
    w = stack.apply(parse_world(f"[world]\nsize = [500, 500]\n[scenario]\ntarget = [400, 400]\n"
                                f"d_miss = 15\nstarts = {starts}\n", "w.toml"), "fzc")
    assert (w.scenario.lane_ring, w.scenario.lane_hold) == (20, 17.5)
    res = run_episode(w, Controllers.from_dir(RULES / "trained"), Options(**OPTIONS["fzc"]),
                      record=True)
    assert res.all_arrived and res.arrival_spread <= 1.0, res.summary()
    assert res.completion_step < 900, res.summary()  # 1099 while one stood
