"""Whole episodes through the compiled loop: kinematics as recorded, arrival
interpolation, collisions and contacts, stop rule, moving things, FLC2's eqs 3-5,
determinism across threads and seeds, population == individual runs."""

import math

import numba
import numpy as np
import pytest

from fzc.sim import Controllers, Options, parse_world, run_episode, run_population

from conftest import RULES


@pytest.fixture(scope="module")
def ctl():
    return Controllers.from_dir(RULES)


def world(body="", scenario="target = [60, 50]\nstarts = [[10.2, 50, 0]]", head=""):
    return parse_world(f"[world]\nsize = [100, 100]\nmax_steps = 200\n{head}\n{body}\n"
                       f"[scenario]\n{scenario}\n")


SEEK = Options(switch="seek", coordination=False)


def test_straight_run_arrives_at_the_interpolated_step(ctl):
    r = run_episode(world(), ctl, SEEK).robots[0]
    # 44.8 m to the d_miss circle at 0.5 m a step: 89.6 steps
    assert r.arrived_step == pytest.approx(89.6, abs=1e-9)
    assert r.steps == 90 and r.trajectory.shape == (91, 3) and r.lidar.shape == (90, 7)
    assert r.trajectory[-1, :2] == pytest.approx([55.0, 50.0])  # the crossing point
    assert r.path_length == pytest.approx(44.8)
    assert r.final_distance == pytest.approx(5.0)
    assert np.all(r.speed == 1.0) and np.all(r.behaviour == 1)
    assert r.collisions == 0 and r.robot_contacts == 0


def test_turns_are_clipped_to_omega_max_dt(ctl):
    w = world(scenario="target = [90, 50]\nstarts = [[10, 50, 1.5707963267948966]]")
    tr = run_episode(w, ctl, SEEK).robots[0].trajectory
    dh = np.diff(tr[:6, 2])
    assert dh == pytest.approx([-math.radians(10)] * 5)  # 20 deg/s * 0.5 s, clockwise


def test_collisions_with_a_wall_are_counted_per_step(ctl):
    wall = "[[obstacle]]\ntype = \"segment\"\na = [30, 40]\nb = [30, 60]\n"
    r = run_episode(world(wall), ctl, SEEK).robots[0]
    # centres at x = 29.7 and 30.2 are within the 0.5 m radius of the wall
    assert r.collisions == 2 and r.arrived_step == pytest.approx(89.6)
    assert r.min_clearance == pytest.approx(0.2, abs=1e-9)


def test_stop_on_clearance_ends_the_episode(ctl):
    wall = "[[obstacle]]\ntype = \"segment\"\na = [30, 40]\nb = [30, 60]\n"
    opts = Options(switch="seek", coordination=False, stop_on_clearance=0.1)
    res = run_episode(world(wall), ctl, opts)
    # min(L) - 0.5 <= 0.1 first at x = 29.7 (pose 39): 39 steps ran
    assert res.steps == 39 and res.robots[0].arrived_step is None
    assert res.robots[0].collisions == 1  # 0.5 m steps: that pose already overlaps


def test_robot_contacts_are_separate_from_collisions(ctl):
    w = world(scenario="target = [60, 50]\nstarts = [[10, 49.4, 0.012], [10, 50.6, -0.012]]")
    res = run_episode(w, ctl, SEEK)
    assert all(r.robot_contacts > 0 for r in res.robots)
    assert all(r.collisions == 0 for r in res.robots)


def test_moving_obstacle_is_seen_where_it_is(ctl):
    body = ("[[obstacle]]\ntype = \"circle\"\ncenter = [60, 50]\nradius = 2\n"
            "velocity = [-1, 0]\n")
    r = run_episode(world(body, "target = [95, 50]\nstarts = [[10, 50, 0]]"), ctl, SEEK).robots[0]
    t = np.arange(30)
    assert r.lidar[:30, 3] == pytest.approx(48.0 - t)  # both close in at 0.5 m a step
    assert r.collisions > 0  # it runs over the robot in the end


def test_target_change(ctl):
    w = world(scenario="target = [90, 50]\nstarts = [[10, 50, 0]]\n"
                       "[[scenario.retarget]]\nstep = 20\ntarget = [10, 90]")
    r = run_episode(w, ctl, SEEK).robots[0]
    assert np.all(np.abs(r.trajectory[:21, 2]) < 1e-12)  # straight on until step 20
    assert r.trajectory[21, 2] > 0.1  # then it turns toward the new target
    assert r.arrived_step is not None
    assert math.hypot(r.trajectory[-1, 0] - 10, r.trajectory[-1, 1] - 90) == pytest.approx(5.0)


def test_start_inside_d_miss_arrives_at_zero(ctl):
    r = run_episode(world(scenario="target = [60, 50]\nstarts = [[57, 50, 0]]"), ctl).robots[0]
    assert r.arrived_step == 0.0 and r.steps == 0 and r.trajectory.shape == (1, 3)


def test_flc2_speeds_and_heading_offsets_follow_eqs_3_to_5(ctl):
    k2 = ctl.kernels[2]
    w = parse_world("[world]\nsize = [500, 500]\nmax_steps = 3\n[scenario]\ntarget = [250, 250]\n"
                    "starts = [[150, 250, 0], [250, 50, 1.5707963267948966], [450, 250, 3.141592653589793]]")
    res = run_episode(w, ctl, Options(switch="seek"))
    D = np.array([100.0, 200.0, 200.0])
    a1, an = np.clip(k2(np.array([100.0, 200.0, 1.0, 1.0, -100.0])), 0.5, 1.5)
    alpha = [a1, (an - a1) / 2 + a1, an]  # ranks: robot 0, robot 1 (tie: lower index), robot 2
    for i, r in enumerate(res.robots):
        assert r.speed[0] == pytest.approx(alpha[i])
    beta0 = math.sqrt((1 - D[0] / D[2]) / a1)
    assert res.robots[0].trajectory[1, 2] == pytest.approx(
        min(math.radians(10), beta0 * math.radians(30)))  # bearing 0 + offset, clipped
    assert res.robots[2].trajectory[1, 2] == pytest.approx(math.pi, abs=1e-12)  # farthest: none


POP_WORLD = """\
[world]
size = [120, 120]
max_steps = 150
seed = 3
[lidar]
noise_std = 0.5
[[obstacle]]
type = "polygon"
points = [[50, 45], [65, 50], [60, 70], [45, 62]]
[scenario]
target = [100, 100]
starts = [[15, 15, 0.8], [30, 10, 1.0], [10, 35, 0.6]]
"""


def _thetas(k, P, seed):
    rng = np.random.default_rng(seed)
    return k.theta[None, :] * rng.uniform(0.85, 1.15, (P, k.theta.shape[0]))


def test_population_is_thread_count_independent_and_equals_single_runs(ctl):
    w = parse_world(POP_WORLD)
    Th = _thetas(ctl.kernels[1], 4, 0)
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = run_population(w, ctl, Th, "select")
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = run_population(w, ctl, Th, "select")
    finally:
        numba.set_num_threads(old)
    for name in ("arrival", "final_distance", "path_length", "min_clearance", "collisions",
                 "robot_contacts", "robot_steps", "steps"):
        assert np.array_equal(getattr(one, name), getattr(two, name), equal_nan=True), name
    for p in range(len(Th)):
        r = run_episode(w, ctl, thetas={"select": Th[p]}, record=p % 2 == 0)
        a = np.array([np.nan if x is None else x for x in r.arrivals])
        assert np.array_equal(a, one.arrival[p], equal_nan=True)
        assert np.array_equal([x.path_length for x in r.robots], one.path_length[p])
        assert r.steps == one.steps[p]


def test_noise_is_seeded(ctl):
    a = run_episode(parse_world(POP_WORLD), ctl)
    b = run_episode(parse_world(POP_WORLD), ctl)
    c = run_episode(parse_world(POP_WORLD, seed=4), ctl)
    assert np.array_equal(a.robots[0].lidar, b.robots[0].lidar)
    assert not np.array_equal(a.robots[0].lidar[:20], c.robots[0].lidar[:20])


def test_population_objectives_for_the_tuner(ctl):
    w = parse_world("[world]\nsize = [100, 100]\nmax_steps = 120\n"
                    "[[obstacle]]\ntype = \"polygon\"\npoints = [[40, 40], [60, 40], [60, 60], [40, 60]]\n"
                    "[scenario]\ntarget = [95, 50]\nstarts = [[50, 70, 0]]\n")
    k = ctl.kernels[0]
    pop = run_population(w, ctl, np.stack([k.theta, k.theta]), "avoid",
                         Options(switch="avoid", stop_on_clearance=0.1, d_bf=10.0))
    r = run_episode(w, ctl, Options(switch="avoid", stop_on_clearance=0.1, d_bf=10.0))
    L7 = r.robots[0].lidar[:, 6]
    assert pop.l7_deviation[0, 0] == pytest.approx(np.mean(np.abs(L7 - 10.0)))
    assert pop.scans[0, 0] == len(L7) and pop.steps[0] == r.steps
    filled = pop.arrival_filled()
    assert np.all(np.isfinite(filled))
    with pytest.raises(Exception, match="expected a"):
        run_population(w, ctl, k.theta, "avoid")


def test_compiled_episode_matches_the_plain_numpy_version(ctl):
    """benchmarks/sim_numpy.py implements the same step vectorised in numpy (no
    culling, other code paths): the trajectories must agree."""
    import sys

    sys.path.insert(0, str(RULES.parent / "benchmarks"))
    import sim_numpy

    body = POP_WORLD.replace("noise_std = 0.5", "noise_std = 0.0").replace(
        "[scenario]", "[[obstacle]]\ntype = \"circle\"\ncenter = [80, 40]\nradius = 5\n"
                      "velocity = [0, 0.5]\n[scenario]")
    w = parse_world(body)
    rec = run_episode(w, ctl)
    poses, arrival = sim_numpy.episode(w.arrays, Options().numbers(ctl.avoid_scale),
                                       *[k.batch for k in ctl.kernels], steps=100)
    for i, r in enumerate(rec.robots):
        m = min(100, r.steps) + 1
        assert np.allclose(poses[:m, i], r.trajectory[:m], atol=1e-8, rtol=0)


def test_robots_that_do_not_see_each_other(ctl):
    """[lidar] see_robots = false: a robot 2 m behind another on the line to the
    target scans and drives as if it were alone; with robots seen, it turns
    away. The numpy version agrees on the blind run."""
    import sys

    sys.path.insert(0, str(RULES.parent / "benchmarks"))
    import sim_numpy

    body = "target = [90, 50]\nstarts = [[10, 50, 0], [12, 50, 0]]"
    opts = Options(coordination=False)
    seen = run_episode(world("", body), ctl, opts).robots[0]
    w = world("[lidar]\nsee_robots = false\n", body)
    blind = run_episode(w, ctl, opts)
    r0 = blind.robots[0]
    alone = run_episode(world("", "target = [90, 50]\nstarts = [[10, 50, 0]]"), ctl,
                        opts).robots[0]
    assert np.array_equal(r0.lidar, alone.lidar)  # the walls only: as if alone
    assert np.array_equal(r0.trajectory, alone.trajectory)
    assert np.all(r0.behaviour == 1) and np.allclose(r0.trajectory[:, 1], 50.0)
    assert r0.arrived_step is not None and r0.robot_contacts == 0
    assert seen.lidar[0, 3] == pytest.approx(1.5)  # robot 1 ahead, 2 m - 0.5 m
    assert not np.allclose(seen.trajectory[:, 1], 50.0)
    poses, _ = sim_numpy.episode(w.arrays, opts.numbers(ctl.avoid_scale),
                                 *[k.batch for k in ctl.kernels], steps=60)
    for i, r in enumerate(blind.robots):
        m = min(60, r.steps) + 1
        assert np.allclose(poses[:m, i], r.trajectory[:m], atol=1e-8, rtol=0)


def test_handcoded_switch_in_an_episode_follows_its_rule(ctl):
    from fzc.sim import baseline

    body = ("[[obstacle]]\ntype = \"segment\"\na = [40, 20]\nb = [40, 80]\n"
            "[[obstacle]]\ntype = \"polygon\"\npoints = [[25, 56], [35, 56], [35, 64], [25, 64]]\n")
    w = world(body, "target = [90, 50]\nstarts = [[10, 45, 0]]")
    r = run_episode(w, ctl, Options(switch="handcoded", coordination=False)).robots[0]
    codes = set(r.behaviour.tolist())
    assert 1 in codes and codes & {0, 2}  # it seeks and it avoids
    for t in range(r.steps):
        x, y, _ = r.trajectory[t]
        avoid, mirrored = baseline.decide(r.lidar[t], math.hypot(90 - x, 50 - y), 20.0)
        assert r.behaviour[t] == (1 if not avoid else 2 if mirrored else 0)
    d = r.to_json()
    assert set(d["behaviour"]) <= {"seek", "avoid", "avoid-mirrored"}


def test_the_json_in_pieces_is_the_json_whole(ctl):
    """fzc sim --json streams the text, records a few rows at a time: it must be
    json.dumps of to_json() exactly, whatever the piece size, non-finite numbers null."""
    import json

    w = world("", "target = [90, 50]\nstarts = [[10, 45, 0], [10, 60, 0]]")
    res = run_episode(w, ctl, Options(), record=True)
    whole = json.dumps(res.to_json(), allow_nan=False)
    for rows in (1, 7, 4096):
        assert "".join(res.json_pieces(rows)) == whole
    assert res.dumps() == whole
    res.robots[0].lidar[3, 2] = float("nan")  # not from a checked world, but never NaN text
    res.robots[1].speed[0] = float("inf")
    d = json.loads(res.dumps())
    assert d["robots"][0]["lidar"][3][2] is None and d["robots"][1]["speed"][0] is None
    assert d["robots"][0]["lidar"][4] == res.robots[0].lidar[4].tolist()
    assert "".join(res.json_pieces(5)) == res.dumps()


HELD_AVOID = """\
system avoid: tsk 0
  domain dist in [0, 80] m
    near = trapezoid(0, 0, 15, 25)
  input L1, L2, L3, L4, L5, L6, L7: dist
  output theta in [-90, 90] deg
    default: 0
{hold}  rule 1: if L4 is near then theta = 20
"""


def _held_stack(tmp_path, hold: bool):
    import shutil

    d = tmp_path / ("held" if hold else "plain")
    d.mkdir()
    (d / "flc1_avoid.fz").write_text(HELD_AVOID.format(hold="    hold: yes\n" if hold else ""))
    for f in ("flc1_select.fz", "flc2.fz"):
        shutil.copyfile(RULES / f, d / f)
    return Controllers.from_dir(d)


def test_held_outputs_keep_each_robots_last_value(tmp_path):
    """`hold: yes` in the simulator: where no rule fires a robot keeps its own last
    output (the held kernel's k(x), call after call, on that robot's scans)."""
    from fzc.module import load_text

    wall = "[[obstacle]]\ntype = \"segment\"\na = [40, 30]\nb = [40, 70]\n"
    # two robots heading at the wall, the second 20 m behind: each sees it at its own time
    w = world(wall, scenario="target = [90, 50]\nstarts = [[10, 45, 0], [10, 20, 0]]")
    opts = Options(switch="avoid", coordination=False)
    held = run_episode(w, _held_stack(tmp_path, True), opts)
    plain = run_episode(w, _held_stack(tmp_path, False), opts)
    k = load_text(HELD_AVOID.format(hold="    hold: yes\n")).compile()
    turned_on = False
    for r in held.robots:
        k.reset()
        want = np.array([k(L)[0] for L in r.lidar])  # the robot's own sequence of calls
        got = (np.degrees(np.diff(r.trajectory[:, 2])) + 180.0) % 360.0 - 180.0  # wrapped
        step = np.clip(want, -10.0, 10.0)  # 20 deg/s * 0.5 s
        assert got == pytest.approx(step, abs=1e-9)
        # once it turned, it keeps turning after the wall leaves the `near` band
        fired = np.flatnonzero(r.lidar[:, 3] < 25)
        if fired.size:
            after = np.flatnonzero(r.lidar[fired[0]:, 3] >= 25) + fired[0]
            assert after.size and np.all(want[after] == 20.0)
            turned_on = True
    assert turned_on
    # without hold the default 0 applies there: straight on, another path
    p = plain.robots[0]
    assert np.any(np.diff(p.trajectory[:, 2]) == 0.0)
    assert not np.allclose(p.trajectory[-1], held.robots[0].trajectory[-1])


def _pocket_world():
    """A U-shaped pocket 40 m deep, open toward the robot, the target behind it:
    the paper's selector seeks into it, avoids out of it and seeks back."""
    def seg(a, b):
        return f'[[obstacle]]\ntype = "segment"\na = {a}\nb = {b}\n'
    body = seg([50, 70], [80, 70]) + seg([50, 30], [80, 30]) + seg([80, 30], [80, 70])
    return parse_world(f"[world]\nsize = [150, 100]\nmax_steps = 1500\n{body}\n"
                       "[scenario]\ntarget = [110, 50]\nstarts = [[10, 50, 0]]\n")


def test_escape_after_breaks_the_seek_avoid_cycle_of_a_pocket(ctl):
    w = _pocket_world()
    paper = run_episode(w, ctl, Options(coordination=False)).robots[0]
    assert paper.arrived_step is None and paper.final_distance > 20  # trapped to the cap
    assert 2 not in paper.behaviour  # the fuzzy selector never mirrors by itself
    esc = run_episode(w, ctl, Options(coordination=False, escape_after=60)).robots[0]
    assert esc.arrived_step is not None and esc.collisions == 0
    b = esc.behaviour
    first = int(np.argmax(b == 2))  # the first mirrored avoidance...
    assert b[first] == 2 and first >= 60  # ...after 60 steps at the least
    d = np.hypot(*(esc.trajectory[: first + 1, :2] - [110, 50]).T)
    assert d[first] > d[:first].min() - 1.0  # no metre nearer than its nearest before
    # the same steps as the paper's stack until then
    assert np.array_equal(esc.trajectory[: first + 1], paper.trajectory[: first + 1])


def test_escape_after_turns_a_robot_back_from_a_wall_that_leads_away(ctl):
    """A robot beside the map's top wall, heading along it, the target behind it on
    its right: the selector keeps it on the wall, away from the target, to the far end
    of the map. Swapping the avoidance side would follow the wall on; escape_after
    turns it back to its target (it seeks over the clear half of its scan) instead."""
    w = parse_world("[world]\nsize = [600, 100]\nmax_steps = 1500\n[scenario]\n"
                    "target = [40, 40]\nstarts = [[60, 90, 0]]\n")
    paper = run_episode(w, ctl, Options(coordination=False)).robots[0]
    assert paper.arrived_step is None and paper.trajectory[:, 0].max() > 500
    esc = run_episode(w, ctl, Options(coordination=False, escape_after=60)).robots[0]
    assert esc.arrived_step is not None and esc.collisions == 0
    assert 2 not in esc.behaviour  # no side swapped: it turned back
    assert esc.trajectory[:, 0].max() < 100  # within 40 m of where it started
    # the paper's steps until it had stalled for 60 (seeking from there on)
    assert np.array_equal(esc.trajectory[:61], paper.trajectory[:61])
    assert np.all(esc.behaviour[:60] == 0) and esc.behaviour[60] == 1


@pytest.mark.parametrize("bad", [-1, 2.5])
def test_escape_after_is_a_whole_number_of_steps(ctl, bad):
    from fzc.errors import FzError

    with pytest.raises(FzError, match="escape_after is a whole number of steps"):
        run_episode(_pocket_world(), ctl, Options(escape_after=bad))


def test_give_way_slows_the_robot_behind_only(ctl):
    """give_way: robots unseen by each other, 2 m apart on one line to the
    target. The one behind moves at 0.5 v0 while the other is within 3 m
    ahead, then at v0 again; the one ahead never slows; off, nobody slows."""
    body = "target = [90, 50]\nstarts = [[10, 50, 0], [12, 50, 0]]"
    w = world("[lidar]\nsee_robots = false\n", body)
    opts = Options(coordination=False, give_way=3.0)
    behind, ahead = run_episode(w, ctl, opts).robots
    assert np.all(ahead.speed == 1.0)
    m = len(ahead.speed)  # the one ahead arrives first and leaves
    gap = ahead.trajectory[:m, 0] - behind.trajectory[:m, 0]
    slow = behind.speed == 0.5
    assert slow[0] and not slow.all()
    assert np.array_equal(slow[:m], gap < 3.0)  # exactly while within 3 m
    assert not slow[m:].any() and np.all(behind.speed[~slow] == 1.0)
    assert behind.robot_contacts == 0
    free = run_episode(w, ctl, Options(coordination=False)).robots[0]
    assert np.all(free.speed == 1.0)
    # beside, not ahead: 2 m to the left of the heading is outside 60 degrees
    side = world("[lidar]\nsee_robots = false\n",
                 "target = [90, 50]\nstarts = [[10, 50, 0], [10, 52, 0]]")
    assert np.all(run_episode(side, ctl, opts).robots[0].speed[:5] == 1.0)


@pytest.mark.parametrize("bad", [dict(give_way=-1.0), dict(give_way=3.0, give_way_angle=0.0),
                                 dict(give_way=3.0, give_way_angle=200.0)])
def test_give_way_options_are_checked(ctl, bad):
    from fzc.errors import FzError

    with pytest.raises(FzError, match="give_way"):
        run_episode(world(), ctl, Options(**bad))


def _two_discs_world():
    """Six robots in a line, FLC2 on, two discs between them and the target."""
    starts = [[20 + 25 * k, 20 + 10 * (k % 2), 0.785] for k in range(6)]
    disc = '[[obstacle]]\ntype = "circle"\ncenter = [{}, {}]\nradius = {}\n'
    return parse_world("[world]\nsize = [300, 300]\nmax_steps = 1500\n"
                       + disc.format(140, 140, 20) + disc.format(190, 120, 12)
                       + f"[scenario]\ntarget = [250, 250]\nstarts = {starts}\n", "w.toml")


def test_slow_within_avoids_at_v0_near_something_ahead(ctl):
    """slow_within: FLC2 runs robots above v0 while they avoid the discs; with 10 m,
    no robot that avoids with something within 10 m in its three middle sectors goes
    faster than v0 (1 m/s), and the rest of the time it keeps FLC2's speeds."""
    from fzc.sim.steps import B_SEEK

    w = _two_discs_world()

    def steps(opts):
        res = run_episode(w, ctl, opts, record=True)
        assert res.all_arrived and not any(r.collisions for r in res.robots)
        near, fast = 0, 0
        for r in res.robots:
            m = r.lidar.shape[1] // 2
            close = (r.behaviour != B_SEEK) & (r.lidar[:, m - 1:m + 2].min(axis=1) < 10.0)
            near += close.sum()
            fast += (close & (r.speed > 1.0)).sum()
            if opts.slow_within:
                assert np.any(r.speed[~close] > 1.0)  # FLC2 still sets the speed elsewhere
        return near, fast

    near, fast = steps(Options())
    assert near > 0 and fast > 0.5 * near  # the paper's stack: mostly above v0 there
    near, fast = steps(Options(slow_within=10.0))
    assert near > 0 and fast == 0


@pytest.mark.parametrize("bad", [-1.0, math.nan])
def test_slow_within_is_a_distance(ctl, bad):
    from fzc.errors import FzError

    with pytest.raises(FzError, match=r"slow_within is a distance >= 0 \(0: off\)"):
        run_episode(world(), ctl, Options(slow_within=bad))


def test_clear_to_reads_the_sector_toward_the_seek_point():
    """seek_clear's test (parts._clear_to): 7 sectors over 180 deg, range 80 m."""
    from fzc.sim import steps as parts

    f = parts._clear_to.py_func
    fov, rng = math.pi, 80.0
    L = np.full(7, 80.0)
    assert f(0.0, L, 30.0, fov, rng, 8.0, 0.0)
    assert f(0.0, L, 300.0, fov, rng, 8.0, 0.0)  # beyond the range: nothing seen there
    assert not f(math.radians(95), L, 30.0, fov, rng, 8.0, 0.0)  # outside the scan
    near = L.copy()
    near[3] = 29.0  # the middle sector: something short of the point
    assert not f(0.0, near, 30.0, fov, rng, 8.0, 0.0)
    assert f(0.0, near, 20.0, fov, rng, 8.0, 0.0)  # ... but beyond a nearer one
    far = L.copy()
    far[3] = 79.0
    assert not f(0.0, far, 300.0, fov, rng, 8.0, 0.0)  # a point out of range needs nothing seen
    beside = L.copy()
    beside[4] = 5.0  # the sector to the left of the middle one: too near beside the way
    assert not f(0.0, beside, 30.0, fov, rng, 8.0, 0.0)
    assert f(0.0, beside, 30.0, fov, rng, 4.0, 0.0)
    assert f(math.radians(-80), beside, 30.0, fov, rng, 8.0, 0.0)  # the rightmost: 0 and 1


def test_clear_to_with_seek_ahead_reads_the_way_only_that_far():
    """seek_ahead caps how far the sector toward the point must read clear: an
    obstacle 30 m toward a point 300 m out blocks the way without it and not with 25,
    but one at 20 m does; beside the way seek_clear still counts in full; and the cap
    never asks for more than the point's distance or the lidar's range."""
    from fzc.sim import steps as parts

    f = parts._clear_to.py_func
    fov, rng = math.pi, 80.0
    L = np.full(7, 80.0)
    L[3] = 30.0
    assert not f(0.0, L, 300.0, fov, rng, 8.0, 0.0)
    assert f(0.0, L, 300.0, fov, rng, 8.0, 25.0)
    assert not f(0.0, L, 300.0, fov, rng, 8.0, 31.0)
    L[3] = 20.0
    assert not f(0.0, L, 300.0, fov, rng, 8.0, 25.0)
    assert f(0.0, L, 15.0, fov, rng, 8.0, 25.0)  # a point nearer than the cap: its distance
    L[3] = 80.0
    L[2] = 5.0
    assert not f(0.0, L, 300.0, fov, rng, 8.0, 25.0)  # too near beside the way
    L[2] = 80.0
    assert f(0.0, np.full(7, 80.0), 300.0, fov, rng, 8.0, 500.0)  # at most the range


def _avoiding_with_the_way_clear(w, opts, ahead):
    """Steps in which a robot of the team avoids though its scan shows the way to the
    target clear (parts._clear_to, 8 m beside and `ahead` on); every robot must
    arrive without a collision."""
    from fzc.sim import steps as parts

    trained = Controllers.from_dir(RULES / "trained")
    fov, rng = math.radians(w.lidar.fov), w.lidar.range
    tx, ty = w.scenario.target
    res = run_episode(w, trained, opts, record=True)
    assert res.all_arrived and not any(r.collisions for r in res.robots)
    n = 0
    for r in res.robots:
        for t in range(r.steps):
            x, y, h = r.trajectory[t]
            b = math.remainder(math.atan2(ty - y, tx - x) - h, 2 * math.pi)
            if r.behaviour[t] != parts.B_SEEK and parts._clear_to.py_func(
                    b, r.lidar[t], math.hypot(tx - x, ty - y), fov, rng, 8.0, ahead):
                n += 1
    return n


def test_seek_clear_seeks_whenever_the_way_is_clear():
    """The trained selector avoids out to 25 m: it follows the discs' boundaries on
    with the way to the target clear. With seek_clear 8 m, no robot avoids in a step
    whose scan shows the way clear (the sector toward the target reading its distance,
    those beside it 8 m), and the team still arrives without a collision."""
    w = _two_discs_world()
    assert _avoiding_with_the_way_clear(w, Options(), 0.0) > 100
    assert _avoiding_with_the_way_clear(w, Options(seek_clear=8.0), 0.0) == 0


def test_seek_ahead_seeks_once_the_way_is_clear_that_far():
    """With seek_clear alone a robot with the second disc 25-80 m toward the target
    still avoids; with seek_ahead 25 none avoids in a step whose sector toward the
    target reads 25 m (those beside it 8 m), and the team still arrives cleanly."""
    w = _two_discs_world()
    assert _avoiding_with_the_way_clear(w, Options(seek_clear=8.0), 25.0) > 100
    assert _avoiding_with_the_way_clear(w, Options(seek_clear=8.0, seek_ahead=25.0),
                                        25.0) == 0


@pytest.mark.parametrize("bad", [-1.0, math.nan])
def test_seek_ahead_is_a_distance_and_needs_seek_clear(ctl, bad):
    from fzc.errors import FzError

    with pytest.raises(FzError, match=r"seek_ahead is a distance >= 0 \(0: off\)"):
        run_episode(world(), ctl, Options(seek_clear=8.0, seek_ahead=bad))
    with pytest.raises(FzError, match=r"seek_ahead needs seek_clear > 0"):
        run_episode(world(), ctl, Options(seek_ahead=25.0))


@pytest.mark.parametrize("bad", [-1.0, math.nan])
def test_seek_clear_is_a_distance(ctl, bad):
    from fzc.errors import FzError

    with pytest.raises(FzError, match=r"seek_clear is a distance >= 0 \(0: off\)"):
        run_episode(world(), ctl, Options(seek_clear=bad))


# ------------------------------------------------------------------ guard


def test_guard_stops_a_robot_short_of_a_wall_and_turns_it_in_place(ctl):
    """Seeking straight through a wall, the robot passes through it without the guard
    (2 collision steps); with guard 0.5 it never comes within radius + 0.5 m of it,
    the steps it is stopped are counted, and in those it turns in place at the most."""
    wall = "[[obstacle]]\ntype = \"segment\"\na = [30, 30]\nb = [30, 70]\n"
    free = run_episode(world(wall), ctl, SEEK).robots[0]
    assert free.collisions == 2 and free.blocked == 0
    r = run_episode(world(wall), ctl, Options(switch="seek", coordination=False,
                                              guard=0.5)).robots[0]
    assert r.collisions == 0 and r.blocked > 0
    assert r.min_clearance >= 1.0 - 1e-9
    tr = r.trajectory
    still = np.all(np.diff(tr[:, :2], axis=0) == 0.0, axis=1)
    assert still.sum() == r.blocked
    turned = np.abs(np.angle(np.exp(1j * np.diff(tr[:, 2]))))[still]
    assert turned == pytest.approx(np.full(still.sum(), math.radians(10)))
    # the paper's stack: the same run as before, bit for bit
    again = run_episode(world(wall), ctl, Options(switch="seek", coordination=False))
    assert np.array_equal(again.robots[0].trajectory, free.trajectory)


@pytest.mark.parametrize("bad", [-0.5, math.nan])
def test_guard_is_a_distance(ctl, bad):
    from fzc.errors import FzError

    with pytest.raises(FzError, match=r"guard is a distance >= 0 \(0: off\)"):
        run_episode(world(), ctl, Options(guard=bad))


def test_guard_keeps_every_robot_clear_in_clutter():
    """Teams of 6 in generated clutter, the trained stack with FLC2 on: with guard
    0.5 no robot that starts clear comes nearer than radius + 0.5 m to a fixed
    obstacle at any pose (so, with steps of at most 0.75 m, not between poses
    either); without it some do and collide. Seeds are drawn, not chosen."""
    trained = Controllers.from_dir(RULES / "trained")
    seeds = np.random.default_rng(11).integers(0, 10_000, 4)
    hits = 0
    for seed in seeds:
        starts = [[20 + 9 * k, 20 + 7 * (k % 2), 0.785] for k in range(6)]
        w = parse_world(
            f"[world]\nsize = [250, 250]\nmax_steps = 1500\nseed = {seed}\n"
            "[[generate]]\ncount = 40\nradius = [3, 9]\nregion = [40, 40, 210, 210]\n"
            f"[scenario]\ntarget = [220, 220]\nstarts = {starts}\n")
        plain = run_episode(w, trained, Options(), record=False)
        hits += sum(r.collisions for r in plain.robots)
        res = run_episode(w, trained, Options(guard=0.5), record=False)
        for r in res.robots:
            assert r.collisions == 0 and r.min_clearance >= 1.0 - 1e-9, (seed, r)
    assert hits > 0  # the check bites: without the guard, robots touch obstacles


def _tailing(see=True):
    """Two robots seeking one target along one line, the rear one 4 m behind: FLC2
    speeds the farther one up, and seeking alone (no avoidance) it runs into the other."""
    return parse_world("[world]\nsize = [300, 100]\nmax_steps = 800\n"
                       + ("" if see else "[lidar]\nsee_robots = false\n")
                       + "[scenario]\ntarget = [250, 50]\nstarts = [[10, 50, 0], [14, 50, 0]]\n")


def _gaps(res):
    a, b = (r.trajectory for r in res.robots)
    m = min(len(a), len(b))
    return np.hypot(*(a[:m, :2] - b[:m, :2]).T), a[:m], b[:m]


def test_guard_robots_keeps_robots_apart_giving_the_one_ahead_the_way(ctl):
    """Seek only, FLC2 on: without guard_robots the robots overlap (contacts) and the
    obstacle guard does nothing about it; with it neither robot's centre comes within
    a diameter of the other's, both arrive, and the two are never stopped in one
    step (the one nearer the target has the right of way)."""
    seek = Options(switch="seek")
    plain = run_episode(_tailing(), ctl, seek)
    assert all(r.robot_contacts > 0 for r in plain.robots)
    obst = run_episode(_tailing(), ctl, Options(switch="seek", guard=0.5))
    assert np.array_equal(obst.robots[0].trajectory, plain.robots[0].trajectory)
    res = run_episode(_tailing(), ctl, Options(switch="seek", guard=0.5, guard_robots=True))
    gap, a, b = _gaps(res)
    assert gap.min() >= 1.0 and all(r.robot_contacts == 0 for r in res.robots)
    assert all(r.arrived_step is not None for r in res.robots)
    assert sum(r.blocked for r in res.robots) > 0
    still_a = np.all(np.diff(a[:, :2], axis=0) == 0.0, axis=1)
    still_b = np.all(np.diff(b[:, :2], axis=0) == 0.0, axis=1)
    assert still_a.any() and still_b.any()  # each is behind at some point
    assert not (still_a & still_b).any()


def test_guard_robots_bumper_keeps_apart_robots_unseen_by_each_other(ctl):
    """With [lidar] see_robots = false the robots are not in each other's scans, so
    the guard does not stop the rear one at the guard distance from the one ahead (it
    does with them seen); its bumper still never lets the two overlap, where without
    guard_robots they drive through each other, and both arrive."""
    plain = run_episode(_tailing(see=False), ctl, Options(switch="seek", guard=0.5))
    assert all(r.robot_contacts > 0 for r in plain.robots)
    o = Options(switch="seek", guard=0.5, guard_robots=True)
    unseen, seen = run_episode(_tailing(see=False), ctl, o), run_episode(_tailing(), ctl, o)
    gap_unseen, gap_seen = _gaps(unseen)[0].min(), _gaps(seen)[0].min()
    assert 1.0 <= gap_unseen < 1.0 + 0.25 < gap_seen  # touching, not overlapping
    for res in (unseen, seen):
        assert all(r.robot_contacts == 0 and r.arrived_step is not None for r in res.robots)


def _clutter_team(see):
    """Ten robots in a 5 x 2 block, 1.5 m apart, crossing generated clutter to one target."""
    starts = [[20 + 1.5 * (k % 5), 20 + 1.5 * (k // 5), 0.785] for k in range(10)]
    return parse_world("[world]\nsize = [250, 250]\nmax_steps = 1500\nseed = 2\n"
                       + ("" if see else "[lidar]\nsee_robots = false\n")
                       + "[[generate]]\ncount = 40\nradius = [3, 9]\n"
                       "region = [40, 40, 210, 210]\n"
                       f"[scenario]\ntarget = [220, 220]\nstarts = {starts}\n")


@pytest.mark.parametrize("see", [True, False])
def test_guard_robots_no_two_robots_ever_overlap_under_fzcs_stack(see):
    """fzc's stack (lanes, the rendezvous, the guard) with rules/trained on a tight
    block of ten robots in clutter, seen by each other or not: without guard_robots
    robots overlap on the way; with it no two centres are ever within a diameter at
    any pose, and every robot arrives within a step of the first."""
    from fzc.sim import stack

    ctl = Controllers.from_dir(RULES / "trained")
    w = stack.apply(_clutter_team(see), "fzc")
    fzc = dict(stack.OPTIONS["fzc"])
    without = run_episode(w, ctl, Options(**dict(fzc, guard_robots=False)))
    assert sum(r.robot_contacts for r in without.robots) > 0
    res = run_episode(w, ctl, Options(**dict(fzc, guard_robots=True)), record=True)
    assert res.all_arrived and res.arrival_spread <= 1.0
    tr = [r.trajectory for r in res.robots]
    for i in range(len(tr)):
        for j in range(i + 1, len(tr)):
            m = min(len(tr[i]), len(tr[j]))
            gap = np.hypot(*(tr[i][:m, :2] - tr[j][:m, :2]).T)
            assert gap.min() >= 2 * w.robot.radius, (i, j, gap.argmin())


def test_guard_robots_needs_a_guard(ctl):
    from fzc.errors import FzError

    with pytest.raises(FzError, match="guard_robots needs a guard distance > 0"):
        run_episode(world(), ctl, Options(guard_robots=True))


def test_a_recording_that_would_not_fit_in_memory_is_an_error_at_max_steps(ctl, monkeypatch):
    """The records are sized for the step cap before the episode runs: where they would
    not fit, an error at [world] max_steps names the size, instead of a MemoryError (or
    the kernel's out-of-memory killer); without records the episode runs."""
    from fzc.errors import FzError
    from fzc.sim import scenario

    text = ("[world]\nsize = [100, 100]\nmax_steps = 50\n"
            "[scenario]\ntarget = [80, 80]\nstarts = [[10, 10, 0.785], [20, 10, 0.785]]\n")
    w = parse_world(text, "w.toml")
    monkeypatch.setattr(scenario, "_available_memory", lambda: 1000)
    with pytest.raises(FzError) as e:
        run_episode(w, ctl)
    msg = str(e.value)
    assert msg.startswith("w.toml:3: error: [world] max_steps: recording the episode "
                          "(2 robots, up to 50 steps) needs"), msg
    assert "GiB are free" in msg
    assert run_episode(w, ctl, record=False).steps > 0
    monkeypatch.setattr(scenario, "_available_memory", lambda: None)  # not known: tried
    assert run_episode(w, ctl).robots[0].trajectory.shape[1] == 3

    def no_memory(*a, **k):
        raise MemoryError

    with monkeypatch.context() as m:  # not known, and the allocation fails
        m.setattr(scenario.np, "full", no_memory)
        with pytest.raises(FzError) as e:
            run_episode(w, ctl)
    msg = str(e.value)
    assert msg.startswith("w.toml:3: error: [world] max_steps: recording the episode "
                          "(2 robots, up to 50 steps) needs"), msg
    assert "GiB" in msg and "free" not in msg, msg
