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
    # a key above every table: whose it is, not "unknown table"
    ("seed = 5\n" + MINIMAL, "w.toml:1: error: 'seed' is outside every table\n    seed = 5\n"
     "    hint: put it under [world]"),
    ("target = [5, 5]\n" + MINIMAL, "hint: put it under [scenario]"),
    (MINIMAL + "[[scenario.retarget]]\nstep = 5\ntarget = [1, 1]\n[[scenario.retarget]]\nstep = 5\n"
     "target = [2, 2]\n", "w.toml:8: error: [[scenario.retarget]] 2 step: steps must increase"),
    ("[[obstacle]]\ntype = \"circle\"\ncenter = [50, 50]\nradius = 2\nspeed = 1\n" + MINIMAL,
     "w.toml:5: error: [[obstacle]] 1 speed: speed needs waypoints"),
    ("[[generate]]\ncount = 100\nradius = [20, 30]\n" + MINIMAL,
     "w.toml:1: error: [[generate]] 1: placed only"),
    ("[world]\nsize = [100, 100\n" + MINIMAL, "w.toml:3:1: error: TOML: unclosed array"),
    ("[world]\nname = 3\n" + MINIMAL, "w.toml:2: error: [world] name: expected a string"),
    ("[world]\nsize = [100, 100]\n[[generate]]\ncount = 3\nregion = [200, 200, 300, 300]\n"
     + MINIMAL, "w.toml:5: error: [[generate]] 1 region: lies outside the box [0, 100] x [0, 100]"),
    ("[world]\nsize = [100, 100]\n[scenario]\ntarget = [90, 90]\nd_miss = 1e5\nstarts = [[10, 10, 0]]\n",
     "w.toml:5: error: [scenario] d_miss: the arrival circle (100000 m) is wider than"),
    # a misspelt required key is the typo, not "missing key": its line, and the key meant
    ("[[obstacle]]\ntype = \"circle\"\ncentre = [50, 50]\nradius = 2\n" + MINIMAL,
     "w.toml:3: error: [[obstacle]] 1: unknown key 'centre'\n    centre = [50, 50]\n"
     "    hint: did you mean 'center'?"),
    ("[scenario]\ntarget = [90, 90]\nstart = [[10, 10, 0]]\n",
     "w.toml:3: error: [scenario]: unknown key 'start'"),
    # ... but a key of the table's own is no typo of the missing one ('starts' is as near
    # to 'target' as difflib's cutoff)
    ("[scenario]\nstarts = [[10, 10, 0]]\n", "w.toml:1: error: [scenario]: missing key 'target'"),
    ("[scenario]\nstarts = [[10, 10, 0]]\ntargt = [5, 5]\n",
     "w.toml:3: error: [scenario]: unknown key 'targt'\n    targt = [5, 5]\n"
     "    hint: did you mean 'target'?"),
    # values shown as TOML writes them, the whole point where one element is bad
    ("[[obstacle]]\ntype = \"polygon\"\npoints = [[30, 30], [50, \"a\"], [50, 50]]\n" + MINIMAL,
     'w.toml:3: error: [[obstacle]] 1 points: expected [x, y] (element 2), got [50, "a"]'),
    ("[[obstacle]]\ntype = \"circle\"\ncenter = {x = 5}\nradius = 2\n" + MINIMAL,
     "center: expected [x, y], got a table {x = 5}"),
    ("[[obstacle]]\ntype = \"circle\"\nradius = 2\ncenter.x = 5\n" + MINIMAL,
     "w.toml:4: error: [[obstacle]] 1 center: expected [x, y], got a table {x = 5}"),
    (MINIMAL + "\n[scenario.retarget]\nstep = 5\ntarget = [1, 1]\n",
     "w.toml:5: error: [scenario] retarget: must be an array of tables"),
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


# ---------------------------------------------------------------- fuzzing's finds
BOX = "[world]\nsize = [200, 200]\n"
TRI = "[[obstacle]]\ntype = \"polygon\"\npoints = [[100, 100], [140, 100], [120, 150]]\n"
SC = "[scenario]\ntarget = [180, 180]\nstarts = [[20, 20, 0]]\n"


def test_integers_beyond_64_bits_are_errors_at_their_line():
    # tomllib reads integers of any size; float() of one past 1e308 overflowed
    huge = "1" + "0" * 400
    cases = [(SC.replace("[180, 180]", f"[50, {huge}]"), "w.toml:2: error: [scenario] target: "),
             (SC.replace("[[20, 20, 0]]", f"[[20, 20, {huge}]]"), "w.toml:3: error: [scenario] "
              "starts: "),
             (BOX + f"seed = {2 ** 63}\n" + SC, "w.toml:3: error: [world] seed: "
              "9223372036854775808 "),
             (BOX + f"max_steps = {huge}\n" + SC, "w.toml:3: error: [world] max_steps: ")]
    for text, want in cases:
        got = error_of(text)
        assert got.startswith(want) and "is beyond a 64-bit integer" in got, got
    assert "w.toml:2: error: TOML: an integer of more than 4300 digits" in error_of(
        SC.replace("[180, 180]", "[50, " + "9" * 5000 + "]"))
    parse_world(BOX + f"seed = {2 ** 63 - 1}\n" + SC, "w.toml")  # the largest is a seed


@pytest.mark.parametrize("text, want", [
    (BOX.replace("200, 200", "1e308, 1e308") + SC,
     "w.toml:2: error: [world] size: must be within +-1e6 (the bound on every number"),
    (BOX + "dt = 1e300\n" + SC, "w.toml:3: error: [world] dt: must be within +-1e6 s"),
    ("[robot]\nspeed = 1e300\n" + SC, "w.toml:2: error: [robot] speed: must be within +-1e6 m/s"),
    (BOX + TRI.replace("points = [[100, 100]", "points = [\n  [1e300, 100]") + SC,
     "w.toml:6: error: [[obstacle]] 1 points: must be within +-1e6"),
    (BOX + "[[obstacle]]\ntype = \"circle\"\ncenter = [60, 150]\nradius = 3\n"
     "waypoints = [[1e200, 1e200]]\nspeed = 1\n" + SC,
     "w.toml:7: error: [[obstacle]] 1 waypoints: must be within +-1e6"),
    (BOX + "[[obstacle]]\ntype = \"circle\"\ncenter = [60, 150]\nradius = 3\n"
     "velocity = [1e308, 0]\n" + SC, "w.toml:7: error: [[obstacle]] 1 velocity: must be within"),
    (BOX + "dt = 100\n" + SC, "w.toml:3: error: [world] dt: one step at the top speed "
     "(1.5 x 1 m/s x 100 s = 150 m) is longer than the lidar's range (80 m)"),
    (BOX + "[robot]\nspeed = 200\n" + SC, "w.toml:4: error: [robot] speed: one step at the top"),
    # the range alone written: the error is at it, not at a dt the file does not have
    (BOX + "[lidar]\nrange = 0.5\n" + SC, "w.toml:4: error: [lidar] range: one step at the top"),
    (BOX + "[[generate]]\ncount = 2\nshape = \"circle\"\nvertices = [3, 4]\n" + SC,
     "w.toml:6: error: [[generate]] 1 vertices: 'vertices' does not apply to circle clutter"),
    (BOX + TRI + SC.replace("[180, 180]", "[120, 120]"),
     "w.toml:7: error: [scenario] target (120, 120) is inside a fixed polygon obstacle (line 3)"),
    (BOX + TRI + SC + "[[scenario.retarget]]\nstep = 5\ntarget = [120, 110]\n",
     "w.toml:11: error: [[scenario.retarget]] 1 target (120, 110) is inside a fixed polygon"),
    ("world = {size = [200, -200]}\n" + SC, "w.toml:1: error: [world] size: must be positive"),
    ("world.name = \"x\"\nworld.size = [200, -200]\n" + SC,
     "w.toml:2: error: [world] size: must be positive"),
    (SC + "retarget = [{step = 5, target = [10, 10]},\n  {step = 9, target = [999, 1]}]\n",
     "w.toml:5: error: [[scenario.retarget]] 2 target (999, 1) is outside the box"),
    (SC + "retarget = [{step = 5, target = [10, 10]}, {step = 3, target = [9, 1]}]\n",
     "w.toml:4: error: [[scenario.retarget]] 2 step: steps must increase"),
    (BOX + "[[scenario]]\ntarget = [180, 180]\nstarts = [[20, 20, 0]]\n",
     "w.toml:3: error: [scenario]: expected a table, got an array of tables (write [scenario]"),
    ("[[world]]\nname = \"a\"\n" + SC, "w.toml:1: error: [world]: expected a table, got an array"),
    (BOX + "[world.extra]\nx = 1\n" + SC, "w.toml:3: error: [world]: unknown key 'extra'"),
    (BOX + "[[obstacle]]\ntype = \"polygon\"\n"
     "points = [[100, 100], [140, 140], [140, 100], [100, 140]]\n" + SC,
     "w.toml:5: error: [[obstacle]] 1 points: degenerate polygon: edges 1 and 3 cross"),
])
def test_fuzzed_worlds_say_where(text, want):
    assert want in error_of(text)


def test_coarse_steps_warn_and_fine_ones_do_not():
    w = parse_world("[world]\nsize = [100, 200]\ndt = 1\n" + MINIMAL, "w.toml")
    (d,) = w.warnings
    assert d.severity == "warning" and d.line == 3
    assert "1.5 m) is at least the robot's diameter (1 m)" in d.render()
    assert parse_world(MINIMAL).warnings == ()
    assert parse_world("[world]\nsize = [100, 200]\n" + MINIMAL.replace(
        "[scenario]", "[robot]\nspeed = 2\n[scenario]")).warnings[0].line == 4
    # a radius alone made too small: the warning is at it
    (d,) = parse_world("[robot]\nradius = 0.3\n" + MINIMAL, "w.toml").warnings
    assert d.line == 2 and "[robot] radius: one step" in d.render()
    assert "or a larger radius" in d.render()


def test_an_obstacle_wholly_outside_the_box_is_a_warning():
    poly = TRI.replace("[[100, 100], [140, 100], [120, 150]]", "[[300, 300], [340, 300], [320, 350]]")
    w = parse_world(BOX + poly + SC, "w.toml")
    (d,) = w.warnings
    assert d.severity == "warning" and d.line == 3
    assert "[[obstacle]] 1: a fixed polygon obstacle wholly outside the box" in d.render()
    assert len(w.obstacles) == 1  # kept: harmless, the world runs
    circle = "[[obstacle]]\ntype = \"circle\"\ncenter = [-20, 50]\nradius = 5\n"
    assert "fixed circle obstacle wholly outside" in parse_world(BOX + circle + SC).warnings[0].render()
    # a moving one may drive into the box: no warning; one inside: none either
    moving = circle.replace("radius = 5\n", "radius = 5\nvelocity = [1, 0]\n")
    assert parse_world(BOX + moving + SC).warnings == ()
    assert parse_world(BOX + TRI + SC).warnings == ()


def test_a_byte_order_mark_is_accepted(tmp_path):
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + ("[world]\nsize = [100, -1]\n" + MINIMAL).encode())
    with pytest.raises(FzError) as e:
        load_world(p)
    assert f"{p}:2: error: [world] size: must be positive" in e.value.render()
    p.write_bytes(b"\xef\xbb\xbf" + MINIMAL.encode())
    assert load_world(p).scenario.target == (90.0, 90.0)


def test_toml_lines_inline_and_dotted():
    L = TomlLines('a.b = [1,\n  2]\nt = {x = 1, y = [3, 4]}\n[[s]]\nr = [{k = 1},\n {k = [5, 6]}]\n')
    assert L.key("a", 0, "b") == 1 and L.element("a", 0, "b", (1,)) == 2
    assert L.key("t", 0, "x") == 3 and L.key("t", 0, "y") == 3
    assert L.key("s.r", 1, "k") == 6 and L.element("s.r", 1, "k", (1,)) == 6
    # brackets, braces and escaped quotes inside strings do not end a table
    L = TomlLines('r = [{k = "a]\\"}", m = \'}]\'},\n  {k = 2}]\n')
    assert L.key("r", 0, "m") == 1 and L.key("r", 1, "k") == 2


_MULTILINE = "\n".join([
    '[world]',
    'name = """a',
    '[scenario]',
    'target = 1',
    'x = [',
    '"""',
    'size = [1, 2]',
    '[scenario]',
    r'note = """\""" [',
    r']] \\"""',
    'target = [5, 6]',
    "lit = '''",
    '[world]',
    "''' # c",
    'starts = [["""q',
    ']""", 1], [2,',
    ' 3]]',
    '',
])


def test_toml_lines_skip_multiline_strings():
    # a multi-line string's lines are text: no header, key or bracket in them counts
    from fzc.sim._toml import tomllib
    data = tomllib.loads(_MULTILINE)  # the text is valid TOML
    assert data["scenario"]["target"] == [5, 6] and "[world]" in data["scenario"]["lit"]
    L = TomlLines(_MULTILINE)
    assert L.table("world") == 1 and L.key("world", 0, "size") == 7
    assert L.table("scenario") == 8 and L.key("scenario", 0, "target") == 11
    assert L.key("scenario", 0, "starts") == 15
    assert L.element("scenario", 0, "starts", (1,)) == 16
    assert L.element("scenario", 0, "starts", (1, 1)) == 17


def test_world_errors_point_past_multiline_strings(tmp_path):
    p = tmp_path / "w.toml"
    p.write_text('[world]\nname = """x\n[scenario]\ntarget = [1, 1]\n"""\nsize = [100, 100]\n'
                 "[scenario]\ntarget = [50, 500]\nstarts = [[10, 10, 0]]\n")
    with pytest.raises(FzError) as e:
        load_world(p)
    assert f"{p}:8: error: [scenario] target" in e.value.render()
