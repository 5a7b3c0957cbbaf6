"""[scenario] approach = "lanes": the lanes (fzc/sim/approach.py), the world keys,
the episode with them and `fzc sim --approach`."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from fzc.errors import FzError
from fzc.repro import evaluate
from fzc.repro.arrival import kept_apart_span
from fzc.sim import Controllers, Options, approach, parse_world, run_episode
from fzc.sim.cli import sim
from fzc.sim.world_check import with_approach

from conftest import RULES

assign = approach.assign.py_func
lane_angle = approach.lane_angle.py_func
guide = approach.guide.py_func
TWO_PI = 2.0 * math.pi


@pytest.fixture(scope="module")
def ctl():
    return Controllers.from_dir(RULES)


def _lanes(bearings, delta, target=(0.0, 0.0), free=None):
    psi = np.asarray(bearings, float)
    X = target[0] + 100.0 * np.cos(psi)
    Y = target[1] + 100.0 * np.sin(psi)
    phi = np.full(len(psi), np.nan)
    free = np.ones(approach.BEARINGS, bool) if free is None else free
    assign(X, Y, np.ones(len(psi), bool), target[0], target[1], delta, free, phi)
    return phi


def _circular_gaps(angles):
    a = np.sort(np.mod(angles, TWO_PI))
    return np.diff(np.r_[a, a[0] + TWO_PI])


def test_lane_angle_keeps_the_gap_on_the_arrival_circle():
    a = lane_angle(0.5, 5.0, 0.5)
    assert 2 * 5.0 * math.sin(a / 2) == pytest.approx(1.5)  # chord = 2 radius + gap
    assert lane_angle(0.5, 5.0, 0.0) < a
    assert lane_angle(5.0, 5.0, 0.5) == math.pi  # bodies as wide as the circle


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-math.pi, math.pi), min_size=1, max_size=40),
       st.floats(0.01, 1.0), st.floats(-math.pi, math.pi))
def test_lanes_keep_the_teams_order_and_their_distance(rel, delta, centre):
    """Neighbouring lanes are at least delta apart (all round, across the wrap too),
    or the team is spread evenly round the whole circle; and the lanes go round in
    the order of the robots' bearings."""
    psi = np.asarray(rel) * 0.5 + centre  # a team within 180 degrees
    phi = _lanes(psi, delta)
    gaps = _circular_gaps(phi)
    m = len(psi)
    if m > 1:
        even = np.allclose(gaps, TWO_PI / m, atol=1e-9)
        assert even or gaps.min() >= delta - 1e-9
    mean = math.atan2(np.sin(psi).sum(), np.cos(psi).sum())
    rel_psi = np.angle(np.exp(1j * (psi - mean)))
    rel_phi = phi - mean
    before = rel_psi[:, None] < rel_psi[None, :] - 1e-9  # (ties may go either way)
    assert np.all(rel_phi[:, None] < rel_phi[None, :] + 1e-9, where=before)


def test_robots_already_apart_keep_their_bearings():
    psi = np.radians([-60.0, 0.0, 45.0, 90.0])
    assert np.allclose(np.mod(_lanes(psi, math.radians(10)), TWO_PI), np.mod(psi, TWO_PI))


def test_a_tight_team_is_spread_symmetrically_about_its_mean_bearing():
    psi = np.radians([29.0, 30.0, 31.0])
    phi = _lanes(psi, math.radians(20))
    assert np.allclose(np.degrees(phi), [10.0, 30.0, 50.0])


def test_a_team_that_needs_more_than_a_turn_goes_evenly_all_round():
    psi = np.radians(np.linspace(0.0, 5.0, 12))
    gaps = _circular_gaps(_lanes(psi, math.radians(40)))
    assert np.allclose(gaps, TWO_PI / 12)


def test_guide_seeks_the_ring_far_off_and_the_lane_once_on_it():
    lead = math.radians(20)
    # far off, its lane 90 deg round: aim at the ring 30 deg round, not the target
    ax, ay, route, inb = guide(200.0, 0.0, 0.0, 0.0, 12.0, 5.0, lead, math.pi / 2, False)
    assert not inb and math.hypot(ax, ay) == pytest.approx(12.0)
    assert math.degrees(math.atan2(ay, ax)) == pytest.approx(30.0)
    assert route > 200.0  # round the ring to the lane, then in
    # on the ring, 10 deg short of its lane: in along the lane, to inside the circle
    psi = math.pi / 2 - math.radians(10)
    x, y = 12.5 * math.cos(psi), 12.5 * math.sin(psi)
    ax, ay, route, inb = guide(x, y, 0.0, 0.0, 12.0, 5.0, lead, math.pi / 2, False)
    assert inb and route == pytest.approx(12.5)
    assert abs(ax) < 1e-9 and 2.5 <= ay < 12.0  # on the lane
    # once in, it stays in, wherever it is
    assert guide(50.0, 50.0, 0.0, 0.0, 12.0, 5.0, lead, 0.0, True)[3]


# ------------------------------------------------------------------ the episode


def _team_world(approach_kind="point", see="false", n=10, extra=""):
    starts = [[20 + 8 * c, 20 + 8 * r, 0.785] for r in range(2) for c in range(5)][:n]
    return parse_world(
        f"[world]\nsize = [300, 300]\nmax_steps = 1500\n[lidar]\nsee_robots = {see}\n"
        f"[scenario]\ntarget = [250, 250]\napproach = \"{approach_kind}\"\n"
        f"starts = {starts}\n{extra}")


def test_lanes_bring_a_team_in_round_the_target(ctl):
    """An empty map, ten robots unseen by each other in a block, FLC2 on: seeking the
    point they cross the arrival circle on top of each other; along lanes they come in
    spread round it at least as far as robots kept apart must (fzc/repro/arrival.py),
    without touching there, and still together."""
    out = {}
    for kind in ("point", "lanes"):
        w = _team_world(kind)
        res = run_episode(w, ctl, Options(), record=True)
        s = evaluate.summary(res, w)
        assert s["arrived"] == 10
        ends = np.array([r.trajectory[-1, :2] for r in res.robots])
        d = np.hypot(*(ends[:, None] - ends[None]).transpose(2, 0, 1))
        np.fill_diagonal(d, np.inf)
        out[kind] = (s, d.min())
    point, lanes = out["point"], out["lanes"]
    bound = kept_apart_span(10, 0.5, 5.0, 0.75)
    assert point[0]["arrival_span"] < bound and point[1] < 1.0
    assert lanes[0]["arrival_span"] >= bound and lanes[1] >= 1.0
    assert lanes[0]["spread"] < 2.0


def test_lanes_are_given_again_when_the_target_moves(ctl):
    extra = "[[scenario.retarget]]\nstep = 60\ntarget = [60, 250]\n"
    w = _team_world("lanes", extra=extra)
    res = run_episode(w, ctl, Options(), record=True)
    assert all(r.arrived_step is not None for r in res.robots)
    ends = np.array([r.trajectory[-1, :2] for r in res.robots])
    assert np.allclose(np.hypot(ends[:, 0] - 60, ends[:, 1] - 250), 5.0)
    bearings = np.degrees(np.arctan2(ends[:, 1] - 250, ends[:, 0] - 60))
    assert np.ptp(bearings) >= kept_apart_span(10, 0.5, 5.0, 0.75)


def test_the_point_approach_is_the_paper_stack_unchanged(ctl):
    """approach = "point" (the default) runs exactly as a world without the key."""
    body = "[scenario]\ntarget = [250, 250]\nstarts = [[20, 20, 0.7], [40, 20, 0.7]]\n"
    plain = run_episode(parse_world(body), ctl, Options(), record=True)
    point = run_episode(parse_world(body.replace("[scenario]\n",
                                                 "[scenario]\napproach = \"point\"\n")),
                        ctl, Options(), record=True)
    for a, b in zip(plain.robots, point.robots):
        assert np.array_equal(a.trajectory, b.trajectory)


# ------------------------------------------------------------------ the world keys

SC = "[scenario]\ntarget = [90, 90]\nstarts = [[10, 10, 0]]\n"


def test_world_keys_and_defaults():
    w = parse_world(SC)
    assert w.scenario.approach == "point" and w.arrays.lane_ring == 0.0
    w = parse_world(SC + 'approach = "lanes"\nlane_ring = 20\nlane_gap = 1\n')
    assert (w.scenario.approach, w.scenario.lane_ring, w.scenario.lane_gap) == ("lanes", 20, 1)
    assert w.arrays.lane_ring == 20.0 and w.warnings == ()


@pytest.mark.parametrize("extra, message", [
    ('approach = "ring"\n', 'w.toml:4: error: [scenario] approach: expected "point" | "lanes", got "ring"'),
    ("lane_ring = 20\n", "w.toml:4: error: [scenario] lane_ring: 'lane_ring' goes with "
                         "approach = \"lanes\""),
    ('approach = "lanes"\nlane_ring = 5\n',
     "w.toml:5: error: [scenario] lane_ring: the lanes' ring (5 m) must be wider than the "
     "arrival circle (d_miss 5 m)"),
    ('approach = "lanes"\nd_miss = 15\n', "w.toml:5: error: [scenario] d_miss: the lanes' ring"),
    ('approach = "lanes"\nlane_gap = -1\n', "w.toml:5: error: [scenario] lane_gap: must be >= 0"),
    ('approach = "lanes"\nlane_ring = 800\n',
     "w.toml:5: error: [scenario] lane_ring: the lanes' ring (800 m) is wider than the box's "
     "diagonal (707.1 m)"),
])
def test_bad_lane_keys_are_refused_at_their_line(extra, message):
    with pytest.raises(FzError) as e:
        parse_world(SC + extra, "w.toml")
    assert message in e.value.render()


def test_a_ring_too_tight_to_go_round_warns():
    w = parse_world(SC + 'approach = "lanes"\nlane_ring = 8\n', "w.toml")
    (d,) = w.warnings
    assert d.severity == "warning" and d.line == 5
    assert "less than d_miss plus the turning radius" in d.render()
    assert "lane_ring = 10 or more" in d.render()


def test_with_approach_checks_like_the_key():
    w = parse_world(SC, "w.toml")
    assert with_approach(w, "lanes").scenario.approach == "lanes"
    wide = parse_world(SC.replace("[scenario]\n", "[scenario]\nd_miss = 20\n"), "w.toml")
    with pytest.raises(FzError, match="must be wider than the arrival circle"):
        with_approach(wide, "lanes")
    assert with_approach(wide, "point").scenario.approach == "point"
    tight = parse_world(SC.replace("[scenario]\n", "[scenario]\nd_miss = 10\n"), "w.toml")
    (d,) = with_approach(tight, "lanes").warnings
    assert d.severity == "warning" and "turning radius" in d.message


def test_sim_approach_flag_replaces_the_worlds_key(tmp_path):
    p = tmp_path / "team.toml"
    starts = [[20 + 8 * c, 20, 0.785] for c in range(4)]
    p.write_text("[world]\nsize = [300, 300]\n[lidar]\nsee_robots = false\n"
                 f"[scenario]\ntarget = [250, 250]\nstarts = {starts}\n")
    out = tmp_path / "team.json"
    args = [str(p), "--rules", str(RULES), "--json", str(out), "--stack", "paper"]

    def ends(extra):
        r = CliRunner().invoke(sim, args + extra)
        assert r.exit_code == 0, r.output
        rob = json.loads(out.read_text())["robots"]
        return r.output, np.array([x["trajectory"][-1][:2] for x in rob])

    text, point = ends([])
    assert "lanes" not in text
    text, lanes = ends(["--approach", "lanes"])
    assert "lanes from a 12 m ring" in text
    span = lambda e: np.ptp(np.degrees(np.arctan2(e[:, 1] - 250, e[:, 0] - 250)))
    assert span(lanes) > span(point) + 20
    r = CliRunner().invoke(sim, args + ["--approach", "spiral"])
    assert r.exit_code == 2 and "Traceback" not in r.output
    p.write_text(p.read_text().replace("[scenario]\n", "[scenario]\nd_miss = 30\n"))
    r = CliRunner().invoke(sim, args + ["--approach", "lanes"])
    assert r.exit_code == 1 and "error: approach lanes" in r.output


# ------------------------------------------------------------------ blocked bearings


def test_lanes_keep_off_blocked_bearings():
    """With bearings 0-120 deg blocked, a team whose lanes would reach into them is
    given lanes on the open ones only: still in order and delta apart."""
    free = np.ones(approach.BEARINGS, bool)
    free[:120] = False  # 1 deg bins: 0 <= bearing < 120 deg
    psi = np.radians([100.0, 102.0, 104.0, 106.0, 108.0])
    phi = _lanes(psi, math.radians(15), free=free)
    deg = np.mod(np.degrees(phi), 360.0)
    assert np.all(deg >= 120.0 - 1e-9)
    assert np.all(np.diff(deg) >= 15.0 - 1e-9)  # the team's order, 15 deg apart
    # a team that needs more than the open arc spreads evenly over it, and only it
    phi = _lanes(np.radians(np.linspace(150, 160, 30)), math.radians(15), free=free)
    deg = np.sort(np.mod(np.degrees(phi), 360.0))
    assert deg.min() >= 120.0 and deg.max() < 360.0
    assert np.allclose(np.diff(deg), (240.0 - 1.0) / 30)  # half a bin in from each end


def test_free_bearings_close_the_lanes_through_a_wall():
    """A target 8 m from the east wall: lanes whose line to 1 m past the 12 m ring
    meets the wall, or passes within radius + gap of it, are closed; the rest open."""
    w = parse_world("[world]\nsize = [300, 300]\n[scenario]\ntarget = [292, 150]\n"
                    "approach = \"lanes\"\nstarts = [[50, 150, 0]]\n").arrays
    free = np.ones(approach.BEARINGS, bool)
    approach.free_bearings.py_func(w, 0, 292.0, 150.0, free)
    deg = np.arange(approach.BEARINGS) * 360.0 / approach.BEARINGS
    reach = 13.0  # the ring plus 1 m
    off = np.abs((deg + 180.0) % 360.0 - 180.0)  # from east
    # x of the lane's far end, and of its nearest approach to the wall
    x_end = 292.0 + reach * np.cos(np.radians(deg))
    assert not free[x_end >= 300.0 - 1.0].any()  # crosses, or within 1 m of, the wall
    assert free[off > 60.0].all()  # pointing well away from the wall: open


def test_lanes_by_a_wall_bring_the_team_in_on_the_open_side(ctl):
    starts = [[260 + 8 * c, 280 - 8 * r, -1.571] for r in range(2) for c in range(5)]
    w = parse_world("[world]\nsize = [300, 300]\n[lidar]\nsee_robots = false\n"
                    "[scenario]\ntarget = [292, 150]\napproach = \"lanes\"\n"
                    f"starts = {starts}\n")
    res = run_episode(w, ctl, Options(), record=True)
    assert res.all_arrived and sum(r.collisions for r in res.robots) == 0
    assert res.arrival_spread < 1.0
    ends = np.array([r.trajectory[-1, :2] for r in res.robots])
    deg = np.degrees(np.arctan2(ends[:, 1] - 150, ends[:, 0] - 292))
    assert np.all(np.abs(deg) > 45.0)  # none in along a lane through the wall
    # each in along its own lane: lanes given through the wall would leave the robots
    # sent there to crowd in beside the others (bearings 3 deg apart, 20 steps late)
    gaps = _circular_gaps(np.radians(deg))
    assert np.degrees(gaps.min()) > 0.98 * math.degrees(lane_angle(0.5, 5.0, 0.5))


def test_the_map_draws_the_lanes_ring():
    pytest.importorskip("matplotlib")
    from matplotlib.patches import Circle

    from fzc.plot import plot_world

    def radii(extra):
        fig = plot_world(parse_world(SC + extra))
        return sorted(p.radius for p in fig.axes[0].patches if isinstance(p, Circle))

    assert radii("") == [5.0]  # the arrival circle
    assert radii('approach = "lanes"\nlane_ring = 20\n') == [5.0, 20.0]
    assert radii('approach = "lanes"\nlane_ring = 20\nlane_hold = 9\n') == [5.0, 9.0, 20.0]


def test_a_robot_that_turns_on_the_spot_finds_its_lane(ctl):
    """omega_max dt of 15 rad (30 rad/s, or a value in deg/s written as rad/s): the
    turn-in window before the lane was the turning radius over the ring's, 0.006 rad,
    narrower than a step round the ring, and a robot stepped past it for ever, rocking
    about a ring point; the window is now at least a step wide."""
    from fzc.sim.stack import apply

    text = ("[world]\nsize = [100, 100]\nmax_steps = 400\n[robot]\nomega_max = OMEGA\n"
            "[scenario]\ntarget = [80, 80]\nstarts = [[10, 10, 0.785], [20, 10, 0.785]]\n")
    for omega in (0.349, 30.0):
        w = apply(parse_world(text.replace("OMEGA", str(omega)), "w.toml"), "fzc")
        res = run_episode(w, ctl, Options(), record=False)
        assert all(r.arrived_step is not None for r in res.robots), omega
        assert res.arrival_spread < 2.0, omega


@pytest.mark.parametrize("size, target, why", [
    (8, 6.5, "ring round the target is wider than the box's diagonal"),
    (10, 8, "no lane from the target out past their 12 m ring is clear"),
])
def test_fzcs_stack_runs_the_point_approach_where_its_lanes_do_not_fit(ctl, size, target, why):
    """A box too small for the lanes' ring: robots made for ring points outside it and
    never arrived. fzc's stack runs the point approach there, with a warning; a world
    that says approach = "lanes" keeps them (and its checks)."""
    from fzc.sim.stack import apply, lanes_misfit

    text = (f"[world]\nsize = [{size}, {size}]\nmax_steps = 200\n[scenario]\n"
            f"target = [{target}, {target}]\nstarts = [[1, 1, 0.785]]\n")
    w = parse_world(text, "w.toml")
    assert why in lanes_misfit(w)
    run = apply(w, "fzc")
    assert run.scenario.approach == "point" and run.scenario.lane_hold == 0.0
    (d,) = run.warnings
    assert d.severity == "warning" and why in d.message and "point approach" in d.message
    assert run_episode(run, ctl, Options(), record=False).robots[0].arrived_step is not None
    # a roomy box keeps the lanes, with no warning
    roomy = parse_world(text.replace(f"[{size}, {size}]", "[100, 100]"), "w.toml")
    assert lanes_misfit(roomy) is None
    assert apply(roomy, "fzc").scenario.approach == "lanes" and apply(roomy, "fzc").warnings == ()
