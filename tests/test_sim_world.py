"""World files: defaults, the shipped maps, clutter, motions, and errors with lines."""

import math
from pathlib import Path

import pytest

from fzc.errors import FzError
from fzc.sim.arrays import motion_offsets, world_arrays
from fzc.sim.toml_lines import TomlLines
from fzc.sim.world import load_world, parse_world

WORLDS = Path(__file__).resolve().parent.parent / "worlds"

MINIMAL = """\
[scenario]
target = [90, 90]
starts = [[10, 10, 0]]
"""


def error_of(text: str) -> str:
    with pytest.raises(FzError) as e:
        parse_world(text, "w.toml")
    return e.value.render()


def test_defaults_are_paper_gaps():
    w = parse_world(MINIMAL)
    assert w.size == (500.0, 500.0) and w.dt == 0.5 and w.max_steps == 1500
    assert w.robot.radius == 0.5 and w.robot.speed == 1.0
    assert w.robot.omega_max * w.dt == pytest.approx(math.radians(10))  # 10 deg a step
    lid = w.lidar
    assert (lid.range, lid.fov, lid.sectors, lid.model) == (80.0, 180.0, 7, "exact")
    assert lid.see_robots is True and w.arrays.see_robots is True
    blind = parse_world("[lidar]\nsee_robots = false\n" + MINIMAL)
    assert blind.lidar.see_robots is False and blind.arrays.see_robots is False
    assert w.scenario.d_miss == 5.0 and w.obstacles == ()


def test_integers_are_numbers():
    w = parse_world("[world]\nsize = [100, 200]\ndt = 1\n" + MINIMAL)
    assert w.size == (100.0, 200.0) and isinstance(w.dt, float)


@pytest.mark.parametrize("name", sorted(p.stem for p in WORLDS.glob("*.toml")))
def test_shipped_worlds_load(name):
    w = load_world(WORLDS / f"{name}.toml")
    assert w.name == name
    world_arrays(w)


def test_shipped_worlds_match_the_paper():
    a, b = load_world(WORLDS / "test_a.toml"), load_world(WORLDS / "test_b.toml")
    assert a.scenario.target == (100.0, 350.0) and a.n_robots == 30
    assert b.scenario.target == (400.0, 100.0) and b.n_robots == 30
    assert load_world(WORLDS / "corners.toml").n_robots == 20
    p3 = load_world(WORLDS / "phase3.toml")
    assert p3.n_robots == 4 and 25 <= len(p3.obstacles) <= 35
    assert 20 <= len(load_world(WORLDS / "phase2.toml").obstacles) <= 30
    p1 = load_world(WORLDS / "phase1.toml")
    assert len(p1.obstacles) == 1 and p1.max_steps == 300


@pytest.mark.parametrize("text, want", [
    ("[world]\nsize = [100, \"a\"]\n" + MINIMAL, "w.toml:2: error: [world] size: expected"),
    ("[world]\nsed = 3\n" + MINIMAL, "w.toml:2: error: [world]: unknown key 'sed'"),
    ("[wrld]\n" + MINIMAL, "w.toml:1: error: unknown table [wrld]"),
    ("[world]\ndt = -1\n" + MINIMAL, "w.toml:2: error: [world] dt: must be > 0 s, got -1"),
    ("[world]\nmax_steps = 2.5\n" + MINIMAL, "w.toml:2: error: [world] max_steps: expected an integer"),
    ("[lidar]\nmodel = \"ray\"\n" + MINIMAL, "w.toml:2: error: [lidar] model: expected"),
    ("[lidar]\nsectors = 1\n" + MINIMAL, "w.toml:2: error: [lidar] sectors: each sector must be narrower"),
    ("[[obstacle]]\ntype = \"polygon\"\npoints = [\n  [0, 0],\n  [10, 0],\n  [10, 0],\n]\n"
     + MINIMAL, "w.toml:6: error: [[obstacle]] 1 points: degenerate polygon: points 2 and 3 coincide"),
    ("[[obstacle]]\ntype = \"polygon\"\npoints = [[0, 0], [10, 0], [20, 0]]\n" + MINIMAL,
     "w.toml:3: error: [[obstacle]] 1 points: degenerate polygon: zero area"),
    ("[[obstacle]]\ntype = \"polygon\"\npoints = [[0, 0], [10, 10], [10, 0], [0, 5]]\n" + MINIMAL,
     "w.toml:3: error: [[obstacle]] 1 points: degenerate polygon: edges 1 and 3 cross"),
    ("[[obstacle]]\ntype = \"polygon\"\npoints = [[0, 0], [1, 0]]\n" + MINIMAL,
     "w.toml:3: error: [[obstacle]] 1 points: needs at least 3 points"),
    ("[[obstacle]]\ntype = \"circle\"\ncenter = [5, 5]\nradius = 0\n" + MINIMAL,
     "w.toml:4: error: [[obstacle]] 1 radius: must be > 0"),
    ("[[obstacle]]\ntype = \"circle\"\ncenter = [50, 50]\nradius = 2\npoints = [[1, 1]]\n" + MINIMAL,
     "w.toml:5: error: [[obstacle]] 1 points: 'points' does not apply to a circle obstacle"),
    ("[[obstacle]]\ntype = \"segment\"\na = [1, 1]\nb = [1, 1]\n" + MINIMAL,
     "w.toml:4: error: [[obstacle]] 1 b: degenerate segment"),
    ("[lidar]\nsee_robots = 0\n" + MINIMAL,
     "w.toml:2: error: [lidar] see_robots: expected true or false, got 0"),
    ("[lidar]\nsee_robots = \"no\"\n" + MINIMAL,
     "w.toml:2: error: [lidar] see_robots: expected true or false"),
    ("[[obstacle]]\ntype = \"square\"\n" + MINIMAL, "w.toml:2: error: [[obstacle]] 1 type: expected"),
    ("[[obstacle]]\ntype = \"circle\"\ncenter = [10, 10]\nradius = 3\n" + MINIMAL,
     "w.toml:7: error: [scenario] starts: start 1 (10, 10) is inside a circle obstacle (line 1)"),
    ("[[obstacle]]\ntype = \"circle\"\ncenter = [13.2, 10]\nradius = 3\n" + MINIMAL,
     "closer than the radius"),
    ("[scenario]\ntarget = [90, 90]\nstarts = [\n  [10, 10, 0],\n  [600, 10, 0],\n]\n",
     "w.toml:5: error: [scenario] starts: start 2 (600, 10) is outside the box"),
    ("[scenario]\ntarget = [90, 90]\nstarts = [[10, 10, 0], [10.5, 10, 0]]\n",
     "start 2 (10.5, 10) overlaps start 1"),
    ("[scenario]\ntarget = [900, 90]\nstarts = [[10, 10, 0]]\n",
     "w.toml:2: error: [scenario] target (900, 90) is outside the box"),
    ("[scenario]\ntarget = [90, 90]\nstarts = [[10, 10]]\n",
     "w.toml:3: error: [scenario] starts: expected [x, y, h] (element 1)"),
    ("[scenario]\ntarget = [90, 90]\n", "w.toml:1: error: [scenario]: missing key 'starts'"),
    ("[world]\nname = \"x\"\n", "missing table [scenario]"),
    (MINIMAL + "[[scenario.retarget]]\nstep = 5\ntarget = [1, 1]\n[[scenario.retarget]]\nstep = 5\n"
     "target = [2, 2]\n", "w.toml:8: error: [[scenario.retarget]] 2 step: steps must increase"),
    ("[[obstacle]]\ntype = \"circle\"\ncenter = [50, 50]\nradius = 2\nspeed = 1\n" + MINIMAL,
     "w.toml:5: error: [[obstacle]] 1 speed: speed needs waypoints"),
    ("[[generate]]\ncount = 100\nradius = [20, 30]\n" + MINIMAL,
     "w.toml:1: error: [[generate]] 1: placed only"),
    ("[world]\nsize = [100, 100\n" + MINIMAL, "w.toml:3:1: error: TOML: unclosed array"),
    ("[world]\nname = 3\n" + MINIMAL, "w.toml:2: error: [world] name: expected a string"),
])
def test_bad_worlds_say_where(text, want):
    assert want in error_of(text)


def test_unreadable_and_not_utf8(tmp_path):
    with pytest.raises(FzError, match="cannot read"):
        load_world(tmp_path / "missing.toml")
    p = tmp_path / "bad.toml"
    p.write_bytes(b"\xff\xfe[world]\n")
    with pytest.raises(FzError, match="not UTF-8"):
        load_world(p)


GEN = """\
[world]
size = [200, 200]
seed = 4
[[generate]]
count = 12
radius = [4, 9]
vertices = [3, 7]
region = [20, 20, 180, 180]
[scenario]
target = [180, 180]
starts = [[20, 20, 0.7], [40, 20, 0.7]]
"""


def test_generated_clutter_is_seeded_and_keeps_clear():
    a, b = parse_world(GEN), parse_world(GEN)
    assert a.obstacles == b.obstacles and len(a.obstacles) == 12
    c = parse_world(GEN, seed=5)
    assert c.obstacles != a.obstacles
    from fzc.sim import geometry as geo

    for ob in a.obstacles:
        assert geo.polygon_problem(ob.points) is None
        for x, y, _ in a.scenario.starts:
            assert geo.obstacle_distance(ob, x, y) >= 10.0  # clearance
        assert geo.obstacle_distance(ob, 180, 180) >= 10.0 + 5.0 - 1e-9
        xs, ys = zip(*ob.points)
        assert 20 <= min(xs) and max(xs) <= 180 and 20 <= min(ys) and max(ys) <= 180


def test_motions_are_tabulated():
    w = parse_world("[world]\ndt = 0.5\nmax_steps = 40\n"
                    "[[obstacle]]\ntype = \"circle\"\ncenter = [50, 50]\nradius = 2\n"
                    "velocity = [1, -2]\n"
                    "[[obstacle]]\ntype = \"polygon\"\npoints = [[100, 100], [110, 100], [105, 110]]\n"
                    "waypoints = [[105, 150]]\nspeed = 2\n" + MINIMAL)
    v = motion_offsets(w.obstacles[0], 40, 0.5)
    assert v[10] == pytest.approx([5.0, -10.0])
    lp = motion_offsets(w.obstacles[1], 40, 0.5)
    ref = w.obstacles[1].reference  # (105, 103.33): 46.67 m to the waypoint and back
    leg = 150 - ref[1]
    assert lp[10] == pytest.approx([0.0, 10.0])  # 2 m/s for 5 s
    k = 57  # 57 m along the loop: at the waypoint, then 57 - leg metres back
    assert motion_offsets(w.obstacles[1], 200, 0.5)[k] == \
        pytest.approx([0.0, leg - (k - leg)], abs=1e-9)
    arr = world_arrays(w)
    assert arr.offs.shape == (41, 2, 2) and arr.cown.tolist() == [0]


def test_retarget_table():
    w = parse_world(MINIMAL + "[[scenario.retarget]]\nstep = 3\ntarget = [50, 50]\n"
                    "[world]\nmax_steps = 6\n")
    t = world_arrays(w).targets
    assert t[:3].tolist() == [[90, 90]] * 3 and t[3:].tolist() == [[50, 50]] * 4


def test_toml_lines():
    text = ("# c\n[world]\nsize = [1, 2]\n[[obstacle]]\npoints = [\n  [0, 0],  # a\n  [1, 0],\n]\n"
            "[[obstacle]]\ntype = \"x\"\n")
    L = TomlLines(text)
    assert L.table("world") == 2 and L.key("world", 0, "size") == 3
    assert L.table("obstacle", 1) == 9 and L.key("obstacle", 1, "type") == 10
    assert L.element("obstacle", 0, "points", (1,)) == 7
    assert L.element("obstacle", 0, "points", (1, 1)) == 7
    assert L.element("obstacle", 0, "points", (5,)) == 5  # no such element: the key's line
    assert L.key("world", 0, "nothing") == 2


def test_the_documented_example_world_is_valid():
    doc = (WORLDS.parent / "docs" / "worlds.md").read_text()
    text = doc.split("```toml\n", 1)[1].split("```", 1)[0]
    w = parse_world(text, "docs/worlds.md")
    assert len(w.obstacles) == 3 + 20 and w.scenario.retarget == ((600, (450.0, 100.0)),)
    arr = world_arrays(w)
    assert arr.offs.shape[1] == 2  # two moving obstacles


from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_SEED_TEXTS = [(WORLDS / "corners.toml").read_text(), (WORLDS.parent / "docs" / "worlds.md")
               .read_text().split("```toml\n", 1)[1].split("```", 1)[0]]
_PIECES = ["[", "]", "[[", "]]", ",", "=", "\"", "-", "0", "1e9", "-1", "3.5", "nan", "inf",
           "true", "\n", "[obstacle]", "[[obstacle]]", "type = \"circle\"", "speed = 1",
           "points = [[0, 0]]", "{a = 1}", "x", "#", "'"]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(_SEED_TEXTS), st.lists(st.tuples(
    st.sampled_from(["delete", "insert", "replace"]), st.floats(0, 1), st.integers(1, 12),
    st.sampled_from(_PIECES)), min_size=1, max_size=4))
def test_edited_worlds_fail_only_with_fzerror(text, edits):
    for op, where, n, piece in edits:
        i = int(where * len(text))
        if op == "delete":
            text = text[:i] + text[i + n:]
        elif op == "insert":
            text = text[:i] + piece + text[i:]
        else:
            text = text[:i] + piece + text[i + n:]
    try:
        parse_world(text, "w.toml")
    except FzError as e:
        assert e.render().startswith("w.toml")
