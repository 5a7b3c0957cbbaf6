"""fzc/repro/arrival.py: where round the target a team comes in, and the bound on how far
round robots that keep apart must come in for a 1-step spread."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fzc.repro.arrival import (arrival_bearings, kept_apart_angle, kept_apart_span, span,
                               world_span)
from fzc.repro.evaluate import summary
from fzc.repro.report import _span_note
from fzc.sim.scenario import Controllers, Options, run_episode
from fzc.sim.world import parse_world

from conftest import RULES


def _dist(r1, t1, r2, t2):
    return math.hypot(r1 * math.cos(t1) - r2 * math.cos(t2), r1 * math.sin(t1) - r2 * math.sin(t2))


def test_the_angle_is_the_least_over_the_annulus():
    for radius, d_miss, travel in ((0.5, 5.0, 0.75), (0.3, 2.0, 0.5), (1.0, 10.0, 0.2)):
        a = kept_apart_angle(radius, d_miss, travel)
        # brute force: for every pair of radii in the annulus, the bearing at which the
        # two discs just touch; the least of those
        brute = math.inf
        k = 200
        for i in range(k + 1):
            for j in range(i, k + 1):
                r1, r2 = d_miss + travel * i / k, d_miss + travel * j / k
                c = 1 - ((2 * radius) ** 2 - (r2 - r1) ** 2) / (2 * r1 * r2)
                brute = min(brute, math.degrees(math.acos(c)))
        assert a == pytest.approx(brute, rel=1e-9)
        # the pair that realises it just touches there; at any smaller bearing both
        # candidate pairs overlap
        lo, hi = d_miss, d_miss + travel
        t = math.radians(a)
        assert max(_dist(lo, 0, hi, t), _dist(hi, 0, hi, t)) == pytest.approx(2 * radius)
        assert max(_dist(lo, 0, hi, 0.99 * t), _dist(hi, 0, hi, 0.99 * t)) < 2 * radius


def test_the_paper_defaults():
    a = kept_apart_angle(0.5, 5.0, 0.75)
    assert a == pytest.approx(7.0724, abs=1e-4)
    assert [round(kept_apart_span(n, 0.5, 5.0, 0.75)) for n in (10, 20, 30)] == [64, 134, 205]
    assert kept_apart_span(1, 0.5, 5.0, 0.75) == 0.0
    assert kept_apart_span(50, 0.5, 5.0, 0.75) < 360
    assert kept_apart_span(51, 0.5, 5.0, 0.75) is None  # 51 x 7.07 > 360


def test_a_step_longer_than_a_body_gives_no_bound():
    # one robot can then sit straight behind another and still cross within the step
    assert kept_apart_angle(0.5, 5.0, 1.0) == 0.0
    assert kept_apart_span(30, 0.5, 5.0, 1.2) == 0.0


@settings(max_examples=300, deadline=None)
@given(st.floats(0, 1), st.floats(0, 1), st.floats(0, math.pi))
def test_no_two_discs_in_the_annulus_closer_in_bearing_without_touching(u, v, theta):
    radius, d_miss, travel = 0.5, 5.0, 0.75
    r1, r2 = d_miss + travel * u, d_miss + travel * v
    if _dist(r1, 0.0, r2, theta) >= 2 * radius:
        assert math.degrees(theta) >= kept_apart_angle(radius, d_miss, travel) - 1e-9


@pytest.mark.parametrize("bearings, want", [
    ([350.0, 10.0], 20.0), ([-10.0, 10.0], 20.0), ([0.0, 90.0, 180.0], 180.0),
    ([0.0, 120.0, 240.0], 240.0), ([45.0, 45.0], 0.0), ([30.0], None), ([], None)])
def test_span_is_the_smallest_arc(bearings, want):
    assert span(bearings) == (None if want is None else pytest.approx(want))


WORLD = """
[world]
name = "two"
size = [200, 200]

[scenario]
target = [100, 100]
starts = [[30, 100, 0.0], [100, 20, 1.5708]]
"""


def test_arrival_bearings_of_an_episode():
    w = parse_world(WORLD, "two.toml")
    res = run_episode(w, Controllers.from_dir(RULES), Options(), record=True)
    assert all(r.arrived_step is not None for r in res.robots)
    b = arrival_bearings(res, w)
    # one comes in from the west, one from the south
    assert b[0] == pytest.approx(180.0, abs=15) or b[0] == pytest.approx(-180.0, abs=15)
    assert b[1] == pytest.approx(-90.0, abs=15)
    s = summary(res, w)
    assert s["arrival_span"] == pytest.approx(span(b)) and 60 < s["arrival_span"] < 120
    assert s["kept_apart_span"] == pytest.approx(world_span(w)) == pytest.approx(7.0724, abs=1e-3)
    assert s["start_span"] == pytest.approx(90.0)  # west and south of the target
    assert "arrival_span" not in summary(res)  # no world, no bearings


def test_world_span_follows_the_world():
    w = parse_world(WORLD.replace('name = "two"', 'name = "two"\ndt = 0.25'), "two.toml")
    # half the step: a smaller annulus, a wider angle between neighbours
    assert world_span(w) > kept_apart_angle(0.5, 5.0, 0.75)
    assert world_span(w, n=3) == pytest.approx(2 * kept_apart_angle(0.5, 5.0, 0.375))


def _c(group, n, span_, ok=True):
    return {"group": group, "robots": n, "arrived": n, "collisions": 0,
            "spread": 0.5 if ok else 40.0, "arrival_span": span_, "start_span": n / 2,
            "kept_apart_span": kept_apart_span(n, 0.5, 5.0, 0.75)}


def test_the_report_states_the_bound_beside_the_measured_spans():
    seen = [_c("teams", 10, 40.0, ok=False), _c("teams", 30, 70.0, ok=False)]
    blind = [_c("teams_blind", 10, 12.0), _c("teams_blind", 30, 25.0, ok=False)]
    note = _span_note(seen, blind)
    assert "at least 64 deg for 10 robots, 205 deg for 30 robots (" in note
    assert "started within 5-15 deg of each other" in note
    assert "came in over 40-70 deg seeing each other and 12-25 deg unseen" in note
    assert "(12-12 deg for those meeting the target" in note
    # results written before the bound was recorded: no note
    assert _span_note([{"robots": 10}], []) == ""
