"""`fzc sim` and `fzc plot` (the click commands, through CliRunner): exit codes,
what they print, the JSON shape, the figures."""

import json
import math

import pytest
from click.testing import CliRunner

from fzc.sim.cli import plot, sim

from conftest import RULES

SMALL = """\
[world]
name = "small"
size = [120, 120]
max_steps = {steps}
[[obstacle]]
type = "polygon"
points = [[50, 45], [65, 50], [60, 70], [45, 62]]
[[obstacle]]
type = "circle"
center = [90, 30]
radius = 4
waypoints = [[90, 60]]
speed = 1
[scenario]
target = [100, 100]
starts = [[15, 15, 0.8], [30, 10, 1.0], [10, 35, 0.6]]
"""


@pytest.fixture
def small(tmp_path):
    p = tmp_path / "small.toml"
    p.write_text(SMALL.format(steps=600))
    return p


def run(*args):
    return CliRunner().invoke(sim, [str(a) for a in args] + ["--rules", str(RULES)])


def test_sim_prints_per_robot_and_team_results(small):
    r = run(small)
    assert r.exit_code == 0, r.output
    assert "robot" in r.output and "arrival spread" in r.output and "completion step" in r.output
    assert len([ln for ln in r.output.splitlines() if ln.strip()[:1].isdigit()]) == 3


def test_json_shape(small, tmp_path):
    out = tmp_path / "o.json"
    r = run(small, "--json", out, "--robots", 2)
    assert r.exit_code == 0, r.output
    assert out.read_text().endswith("}\n")  # a text file: its last line ends, as --json -'s
    d = json.loads(out.read_text())
    assert {"dt", "steps", "arrival_spread", "completion_step", "robots"} <= set(d)
    assert d["dt"] == 0.5 and len(d["robots"]) == 2
    for rb in d["robots"]:
        assert {"start", "trajectory", "lidar", "speed", "arrived_step", "collisions",
                "robot_contacts", "path_length"} <= set(rb)
        T = len(rb["trajectory"]) - 1
        assert len(rb["lidar"]) == T and len(rb["speed"]) == T
        assert all(len(p) == 3 and -math.pi < p[2] <= math.pi for p in rb["trajectory"])
        assert all(len(s) == 7 for s in rb["lidar"])
        assert rb["trajectory"][0] == rb["start"]
        if rb["arrived_step"] is not None:
            assert T - 1 < rb["arrived_step"] <= T
    if all(rb["arrived_step"] is not None for rb in d["robots"]):
        a = [rb["arrived_step"] for rb in d["robots"]]
        assert d["arrival_spread"] == pytest.approx(max(a) - min(a))
        assert d["completion_step"] == pytest.approx(max(a))


def test_robots_that_do_not_arrive_are_a_result(tmp_path):
    p = tmp_path / "short.toml"
    p.write_text(SMALL.format(steps=20))
    out = tmp_path / "o.json"
    r = run(p, "--json", out, "--switch", "handcoded", "--no-coordination")
    assert r.exit_code == 0, r.output
    d = json.loads(out.read_text())
    assert d["steps"] == 20 and d["completion_step"] is None and d["arrival_spread"] is None
    assert all(rb["arrived_step"] is None for rb in d["robots"])
    assert "not every robot arrived" in r.output


def test_plot_writes_a_png(small, tmp_path):
    out = tmp_path / "map.png"
    r = run(small, "--plot", out, "--seed", 3)
    assert r.exit_code == 0, r.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_of_a_long_thin_box(tmp_path):
    """The figure keeps to 1:4 proportions: a 1e6 x 200 m box used to give a figure of
    no height and 'cannot write empty image'."""
    import warnings

    from PIL import Image

    w = tmp_path / "thin.toml"
    w.write_text("[world]\nsize = [1000000, 200]\n[scenario]\ntarget = [180, 180]\n"
                 "starts = [[20, 20, 0]]\n")
    out = tmp_path / "thin.png"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = run(w, "--plot", out)
    assert r.exit_code == 0, r.output
    width, height = Image.open(out).size
    assert width >= 4 * height * 0.9 and height > 50


def test_bad_input_exits_non_zero_without_a_traceback(small, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.format(steps=600).replace("radius = 4", "radius = -4"))
    r = run(bad)
    assert r.exit_code == 1
    assert f"{bad}:11: error: [[obstacle]] 2 radius: must be > 0" in r.output
    assert "Traceback" not in r.output
    r = run(small, "--robots", 9)
    assert r.exit_code == 1 and "the world has 3 starts" in r.output
    r = run(tmp_path / "missing.toml")
    assert r.exit_code == 1 and "cannot read" in r.output
    r = run(small, "--switch", "magic")
    assert r.exit_code == 2
    r = CliRunner().invoke(sim, [str(small), "--rules", str(tmp_path)])
    assert r.exit_code == 1 and "flc1_avoid.fz" in r.output


def test_fzc_plot_draws_memberships(tmp_path):
    out = tmp_path / "flc2.png"
    r = CliRunner().invoke(plot, [str(RULES / "flc2.fz"), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "5 panels" in r.output and out.read_bytes()[:4] == b"\x89PNG"
    r = CliRunner().invoke(plot, [str(RULES / "flc1_avoid.fz"), "-o", str(tmp_path / "a.png")])
    assert r.exit_code == 0 and "1 panel" in r.output  # L1..L7 share one domain
    r = CliRunner().invoke(plot, [str(tmp_path / "none.fz")])
    assert r.exit_code == 1


def test_sectors_must_match_the_controllers(small, tmp_path):
    p = tmp_path / "s5.toml"
    p.write_text(SMALL.format(steps=50).replace("[scenario]", "[lidar]\nsectors = 5\n[scenario]"))
    r = run(p)
    assert r.exit_code == 1 and f"{p}:15: error: [lidar] sectors: the controllers read 7" in r.output


def test_escape_after_reaches_the_episode(tmp_path):
    seg = 'type = "segment"\n'
    p = tmp_path / "pocket.toml"
    p.write_text("[world]\nsize = [150, 100]\nmax_steps = 1500\n"
                 f"[[obstacle]]\n{seg}a = [50, 70]\nb = [80, 70]\n"
                 f"[[obstacle]]\n{seg}a = [50, 30]\nb = [80, 30]\n"
                 f"[[obstacle]]\n{seg}a = [80, 30]\nb = [80, 70]\n"
                 "[scenario]\ntarget = [110, 50]\nstarts = [[10, 50, 0]]\n")
    args = [str(p), "--rules", str(RULES), "--no-coordination", "--stack", "paper"]
    paper = CliRunner().invoke(sim, args)
    esc = CliRunner().invoke(sim, args + ["--escape-after", "60"])
    assert paper.exit_code == 0 and esc.exit_code == 0
    assert "arrived: 0 of 1" in paper.output and "escape" not in paper.output
    assert "arrived: 1 of 1" in esc.output and "escape after 60 steps" in esc.output
    bad = CliRunner().invoke(sim, args + ["--escape-after", "-3"])
    assert bad.exit_code == 2 and "Traceback" not in bad.output


def test_see_robots_flag_replaces_the_worlds_key(tmp_path):
    """--no-see-robots / --see-robots override [lidar] see_robots: a robot 2 m
    behind another drives straight only when it does not see it."""
    def straight(args, lidar=""):
        p = tmp_path / "line.toml"
        p.write_text(f"[world]\nsize = [100, 100]\nmax_steps = 200\n{lidar}"
                     "[scenario]\ntarget = [90, 50]\nstarts = [[10, 50, 0], [12, 50, 0]]\n")
        out = tmp_path / "line.json"
        r = CliRunner().invoke(sim, [str(p), "--rules", str(RULES), "--no-coordination",
                                     "--stack", "paper", "--json", str(out), *args])
        assert r.exit_code == 0, r.output
        ys = [y for _, y, _ in json.loads(out.read_text())["robots"][0]["trajectory"]]
        return r.output, all(abs(y - 50.0) < 1e-9 for y in ys)

    out, line = straight([])
    assert not line and "unseen by each other" not in out
    out, line = straight(["--no-see-robots"])
    assert line and "robots unseen by each other" in out
    out, line = straight([], "[lidar]\nsee_robots = false\n")
    assert line and "robots unseen by each other" in out
    out, line = straight(["--see-robots"], "[lidar]\nsee_robots = false\n")
    assert not line


def test_give_way_reaches_the_episode(tmp_path):
    p = tmp_path / "line.toml"
    p.write_text("[world]\nsize = [100, 100]\nmax_steps = 200\n"
                 "[scenario]\ntarget = [90, 50]\nstarts = [[10, 50, 0], [12, 50, 0]]\n")
    out = tmp_path / "line.json"
    args = [str(p), "--rules", str(RULES), "--no-coordination", "--no-see-robots",
            "--json", str(out)]
    r = CliRunner().invoke(sim, args + ["--give-way", "3"])
    assert r.exit_code == 0 and "giving way within 3 m" in r.output
    assert json.loads(out.read_text())["robots"][0]["speed"][0] == 0.5
    r = CliRunner().invoke(sim, args)
    assert r.exit_code == 0 and "giving way" not in r.output
    assert json.loads(out.read_text())["robots"][0]["speed"][0] == 1.0
    bad = CliRunner().invoke(sim, args + ["--give-way", "-1"])
    assert bad.exit_code == 2 and "Traceback" not in bad.output


def _disc_world(tmp_path, rules):
    """Six robots in a line, FLC2 on, a disc across their way: the JSON file and the
    `fzc sim` arguments that write it."""
    p = tmp_path / "disc.toml"
    starts = [[20 + 25 * k, 20 + 10 * (k % 2), 0.785] for k in range(6)]
    p.write_text("[world]\nsize = [300, 300]\nmax_steps = 1500\n"
                 '[[obstacle]]\ntype = "circle"\ncenter = [140, 140]\nradius = 20\n'
                 f"[scenario]\ntarget = [250, 250]\nstarts = {starts}\n")
    out = tmp_path / "disc.json"
    return out, [str(p), "--rules", str(rules), "--json", str(out), "--stack", "paper"]


def _team_world(tmp_path, scenario=""):
    p = tmp_path / "team.toml"
    starts = [[20 + 12 * k, 20 + 9 * (k % 3), 0.785] for k in range(8)]
    p.write_text("[world]\nsize = [300, 300]\nmax_steps = 1500\n"
                 '[[obstacle]]\ntype = "circle"\ncenter = [150, 140]\nradius = 15\n'
                 f"[scenario]\ntarget = [240, 240]\nstarts = {starts}\n{scenario}")
    return p


def _spread(output):
    line = next(s for s in output.splitlines() if s.startswith("arrival spread:"))
    return float(line.split()[2])


def test_fzc_stack_is_the_default_and_paper_turns_it_off(tmp_path):
    """Without --stack: lanes, the hold at 9 m and the three options, and the team
    arrives together; --stack paper: the world as it stands, every option off."""
    w = _team_world(tmp_path)
    base = [str(w), "--rules", str(RULES / "trained")]
    fzc = CliRunner().invoke(sim, base)
    paper = CliRunner().invoke(sim, base + ["--stack", "paper"])
    assert fzc.exit_code == 0 and paper.exit_code == 0, fzc.output + paper.output
    head = fzc.output.splitlines()[0]
    for said in ("stack fzc", "escape after 200 steps", "avoiding at v0 within 8 m",
                 "seeking where the way is clear (8 m beside, 25 m ahead)",
                 "stopping 0.5 m short of obstacles", "lanes from a 12 m ring",
                 "waiting for the team 9 m out"):
        assert said in head, head
    head = paper.output.splitlines()[0]
    assert "stack paper" in head
    assert not any(s in head for s in ("escape", "avoiding at v0", "lanes", "waiting",
                                       "stopping"))
    assert "arrived: 8 of 8" in fzc.output and _spread(fzc.output) <= 1.0
    assert _spread(paper.output) > 1.0  # the point approach: robots crowd round the target
    # a flag replaces the stack's value; 0 turns an option off
    off = CliRunner().invoke(sim, base + ["--escape-after", "0", "--seek-clear", "3"])
    head = off.output.splitlines()[0]
    assert "escape" not in head and "(3 m beside, 25 m ahead)" in head and "9 m out" in head


def test_seek_ahead_flag(tmp_path):
    """--seek-ahead: fzc's stack caps seek_clear's look ahead at 25 m, a flag replaces
    it, 0 turns it off; with no seek_clear it is off by default and an error that names
    the flag it needs when given."""
    w = _team_world(tmp_path)
    base = [str(w), "--rules", str(RULES / "trained"), "--robots", "2"]

    def head(*extra, code=0):
        r = CliRunner().invoke(sim, base + list(extra))
        assert r.exit_code == code and "Traceback" not in r.output, r.output
        return r.output.splitlines()[0] if code == 0 else r.output

    assert "(8 m beside, 40 m ahead)" in head("--seek-ahead", "40")
    assert "(8 m beside)" in head("--seek-ahead", "0")
    assert "seeking where" not in head("--seek-clear", "0")  # nothing to cap: off
    assert "(8 m beside)" in head("--stack", "paper", "--seek-clear", "8")
    bad = head("--stack", "paper", "--seek-ahead", "25", code=1)
    assert ("--seek-ahead needs a seek_clear to cap: --seek-clear M (the paper's stack "
            "has none)") in bad
    assert "Invalid value for '--seek-ahead'" in head("--seek-ahead", "-1", code=2)


def test_guard_robots_flag(tmp_path):
    """--guard-robots is on with fzc's stack (it has a guard), off with the paper's, can
    be turned off, says so in the header, and where there is no guard is an error that
    names the flag it needs."""
    w = _team_world(tmp_path)
    base = [str(w), "--rules", str(RULES / "trained")]
    fzc = CliRunner().invoke(sim, base)
    assert fzc.exit_code == 0, fzc.output
    assert "stopping 0.5 m short of obstacles and of robots (never overlapping)" in fzc.output
    off = CliRunner().invoke(sim, base + ["--no-guard-robots"])
    assert off.exit_code == 0, off.output
    assert "stopping 0.5 m short of obstacles," in off.output.splitlines()[0]
    assert "never overlapping" not in off.output
    paper = CliRunner().invoke(sim, base + ["--stack", "paper"])
    assert "never overlapping" not in paper.output
    no_guard = CliRunner().invoke(sim, base + ["--guard", "0"])  # nothing to stop by
    assert no_guard.exit_code == 0 and "never overlapping" not in no_guard.output
    bad = CliRunner().invoke(sim, base + ["--guard-robots", "--stack", "paper"])
    assert bad.exit_code == 1 and "Traceback" not in bad.output
    assert "--guard-robots needs a guard to stop moves by: --guard M" in bad.output


def test_fzc_stack_keeps_what_the_world_file_says(tmp_path):
    base = ["--rules", str(RULES / "trained"), "--robots", "2"]

    def head(scenario, *extra):
        r = CliRunner().invoke(sim, [str(_team_world(tmp_path, scenario)), *base, *extra])
        assert r.exit_code == 0, r.output
        return r.output.splitlines()[0]

    h = head('approach = "point"\n')  # the world asks for the point approach
    assert "lanes" not in h and "escape after 200" in h
    lanes = 'approach = "lanes"\n'
    assert "waiting for the team 7 m out" in head(lanes + "lane_hold = 7\n")
    assert "waiting" not in head(lanes + "lane_hold = 0\n")  # no wait: as the world says
    assert "waiting for the team 9 m out" in head(lanes)  # silent on the hold: fzc's
    # d_miss 10: the ring widens to d_miss plus the turning radius at 1.5 v0 (14.3 m,
    # rounded up), 9 m is inside the arrival circle: the hold is half-way, 12.5 m
    h = head("d_miss = 10\n")
    assert "lanes from a 15 m ring, waiting for the team 12.5 m out" in h
    # the world sets a ring: kept (and warned about, as the world's key)
    r = CliRunner().invoke(sim, [str(_team_world(tmp_path, lanes + "d_miss = 10\n"
                                                 "lane_ring = 12\n")), *base])
    assert r.exit_code == 0 and "lane_ring 12 m is less than" in r.output
    assert "lanes from a 12 m ring, waiting for the team 11 m out" in r.output
    assert "lanes from" in head("", "--approach", "lanes", "--stack", "paper")
    assert "waiting" not in head("", "--approach", "lanes", "--stack", "paper")
    assert "lanes" not in head("", "--approach", "point")


def test_slow_within_reaches_the_episode(tmp_path):
    """Six robots, FLC2 on, a disc across their way: with --slow-within 10 the header
    says so and no step in avoidance with the disc within 10 m ahead is above v0."""
    out, args = _disc_world(tmp_path, RULES)

    def fast_near(extra):
        r = CliRunner().invoke(sim, args + extra)
        assert r.exit_code == 0, r.output
        n = 0
        for rob in json.loads(out.read_text())["robots"]:
            for L, v, b in zip(rob["lidar"], rob["speed"], rob["behaviour"]):
                n += b != "seek" and min(L[2:5]) < 10.0 and v > 1.0
        return r.output, n

    plain, n = fast_near([])
    assert "avoiding at v0" not in plain and n > 0
    slow, n = fast_near(["--slow-within", "10"])
    assert "avoiding at v0 within 10 m" in slow and n == 0
    bad = CliRunner().invoke(sim, args + ["--slow-within", "-1"])
    assert bad.exit_code == 2 and "Traceback" not in bad.output


def test_seek_clear_reaches_the_episode(tmp_path):
    """--seek-clear 8 with the trained selector: the header says so, and the robots
    seek in more steps than without it (where the way to the target is clear)."""
    out, args = _disc_world(tmp_path, RULES / "trained")

    def share_seeking(extra):
        r = CliRunner().invoke(sim, args + extra)
        assert r.exit_code == 0, r.output
        b = [x for rob in json.loads(out.read_text())["robots"] for x in rob["behaviour"]]
        return r.output, b.count("seek") / len(b)

    plain, before = share_seeking([])
    clear, after = share_seeking(["--seek-clear", "8"])
    assert "seeking where" not in plain
    assert "seeking where the way is clear (8 m beside)" in clear
    assert after > before + 0.1
    ahead, further = share_seeking(["--seek-clear", "8", "--seek-ahead", "25"])
    assert "(8 m beside, 25 m ahead)" in ahead
    assert further > after  # the disc beyond 25 m no longer keeps them avoiding
    bad = CliRunner().invoke(sim, args + ["--seek-clear", "-1"])
    assert bad.exit_code == 2 and "Traceback" not in bad.output


def test_escape_after_is_bounded(small):
    r = run(small, "--escape-after", "99999999999999999999999")
    assert r.exit_code == 2 and "0<=x<=1000000" in r.output
    assert "Traceback" not in r.output and "internal error" not in r.output
    from fzc.sim.scenario import Options

    with pytest.raises(Exception, match=r"escape_after is a whole number of steps in \[0, "):
        Options(escape_after=10**30).numbers(1.0)


def test_json_never_holds_non_finite_numbers():
    from fzc.sim.results import EpisodeResult, RobotResult

    rb = RobotResult(start=(1.0, 2.0, 0.0), arrived_step=None, collisions=0, robot_contacts=0,
                     path_length=math.inf, final_distance=math.nan, min_clearance=1.0, steps=0)
    d = json.loads(EpisodeResult(dt=0.5, steps=0, robots=[rb]).dumps())
    assert d["robots"][0]["path_length"] is None and d["robots"][0]["final_distance"] is None


def test_absurd_worlds_are_refused_with_a_line(tmp_path):
    p = tmp_path / "huge.toml"
    p.write_text(SMALL.format(steps=50).replace("[scenario]", "[robot]\nspeed = 1e300\n[scenario]"))
    r = run(p, "--json", tmp_path / "o.json")
    assert r.exit_code == 1, r.output
    assert f"{p}:15: error: [robot] speed: must be within +-1e6 m/s" in r.output
    assert "Traceback" not in r.output and "internal error" not in r.output
    p.write_text(SMALL.format(steps=50).replace("size = [120, 120]", "size = [120, 120]\ndt = 100"))
    r = run(p)
    assert r.exit_code == 1 and f"{p}:4: error: [world] dt: one step at the top speed" in r.output
    p.write_text(SMALL.format(steps=20).replace("size = [120, 120]", "size = [120, 120]\ndt = 1"))
    r = run(p)
    assert r.exit_code == 0 and f"{p}:4: warning: [world] dt: one step at the top speed" in r.output


def test_a_bad_output_unit_says_where(tmp_path):
    rd = tmp_path / "rules"
    rd.mkdir()
    for f in ("flc1_avoid.fz", "flc1_select.fz", "flc2.fz"):
        (rd / f).write_text((RULES / f).read_text())
    src = (rd / "flc1_avoid.fz").read_text()
    line = next(i for i, ln in enumerate(src.splitlines(), 1) if ln.strip().startswith("output"))
    (rd / "flc1_avoid.fz").write_text(src.replace("] deg", "] furlong", 1))
    p = tmp_path / "w.toml"
    p.write_text(SMALL.format(steps=10))
    r = CliRunner().invoke(sim, [str(p), "--rules", str(rd)])
    assert r.exit_code == 1, r.output
    col = src.splitlines()[line - 1].index("deg") + 1
    assert (f"{rd / 'flc1_avoid.fz'}:{line}:{col}: error: the avoidance controller's output "
            f"unit is deg or rad, not 'furlong'") in r.output
    assert "Traceback" not in r.output


def test_the_default_rules_folder(tmp_path, monkeypatch):
    """rules/trained, else rules/, in the current folder (named as found there), else
    beside the world's folder; neither: an error that says --rules."""
    import shutil

    from fzc.errors import FzError
    from fzc.sim.cli import default_rules

    here, repo = tmp_path / "here", tmp_path / "repo"
    (repo / "worlds").mkdir(parents=True)
    world = repo / "worlds" / "w.toml"
    world.write_text("")
    here.mkdir()
    monkeypatch.chdir(here)
    with pytest.raises(FzError) as e:
        default_rules(str(world))
    assert "give --rules DIR" in e.value.render()
    shutil.copytree(RULES, repo / "rules", ignore=shutil.ignore_patterns("trained"))
    assert default_rules(str(world)) == repo.resolve() / "rules"
    shutil.copytree(RULES, here / "rules", ignore=shutil.ignore_patterns("trained"))
    assert str(default_rules(str(world))) == "rules"
    shutil.copytree(RULES, here / "rules" / "trained", ignore=shutil.ignore_patterns("trained"))
    assert str(default_rules(str(world))) == "rules/trained"


def _rules_copy(tmp_path):
    rd = tmp_path / "rules"
    rd.mkdir()
    for f in ("flc1_avoid.fz", "flc1_select.fz", "flc2.fz"):
        (rd / f).write_text((RULES / f).read_text())
    return rd


def test_outputs_are_checked_before_the_episode(small, tmp_path):
    """--json and --plot may not replace the world, a rule file or each other, and a
    figure format matplotlib does not write is refused before the episode runs."""
    rd = _rules_copy(tmp_path)
    before = (rd / "flc2.fz").read_text()
    r = CliRunner().invoke(sim, [str(small), "--rules", str(rd), "--json", str(rd / "flc2.fz")])
    assert r.exit_code == 1 and "--json would overwrite the input file" in r.output, r.output
    assert (rd / "flc2.fz").read_text() == before
    both = tmp_path / "o.svg"
    r = run(small, "--json", both, "--plot", both)
    assert r.exit_code == 1 and f"{both}: error: --json and --plot name the same file" in r.output
    r = run(small, "--plot", tmp_path / "p.xyz")
    assert r.exit_code == 1 and "--plot: cannot write a .xyz figure" in r.output
    assert "robot" not in r.output  # no episode ran
    r = run(small, "--json", small / "o.json")
    assert r.exit_code == 1 and "is a file, not a folder" in r.output
    assert not both.exists()
    r = run(small, "--robots", 0)
    assert r.exit_code == 2 and "Invalid value for '--robots'" in r.output
    r = run(small, "--guard", "inf")
    assert r.exit_code == 2 and "not a finite number" in r.output


def test_a_selector_with_its_classes_swapped_is_refused_where_it_says_so(small, tmp_path):
    """The episode reads the selector's class index (0 avoid, 1 seek): `seek | avoid`
    would swap the behaviours silently, so it is an error at the output's line."""
    rd = _rules_copy(tmp_path)
    src = (rd / "flc1_select.fz").read_text()
    line = next(i for i, ln in enumerate(src.splitlines(), 1)
                if ln.strip().startswith("output behaviour"))
    (rd / "flc1_select.fz").write_text(src.replace("behaviour: avoid | seek",
                                                   "behaviour: seek | avoid"))
    r = CliRunner().invoke(sim, [str(small), "--rules", str(rd)])
    assert r.exit_code == 1, r.output
    assert (f"{rd / 'flc1_select.fz'}:{line}:3: error: output behaviour: the simulator's "
            "selector gives the classes avoid | seek, in this order; this one gives "
            "seek | avoid") in r.output
    (rd / "flc1_select.fz").write_text(src)
    flc2 = (rd / "flc2.fz").read_text()
    (rd / "flc2.fz").write_text(flc2.replace("D1", "D0"))
    r = CliRunner().invoke(sim, [str(small), "--rules", str(rd)])
    line = next(i for i, ln in enumerate(flc2.splitlines(), 1) if ln.startswith("system"))
    assert r.exit_code == 1 and f"{rd / 'flc2.fz'}:{line}:8: error: system flc2: the " \
        "simulator's flc2 controller takes inputs D1, Dn" in r.output, r.output


def test_dash_reads_the_world_from_stdin_and_writes_json_to_stdout(small):
    r = CliRunner().invoke(sim, ["-", "--rules", str(RULES), "--robots", "1"],
                           input=small.read_text())
    assert r.exit_code == 0 and "arrived:" in r.output, r.output
    r = CliRunner().invoke(sim, ["-", "--rules", str(RULES)], input="[world]\n")
    assert r.exit_code == 1 and "<stdin>:1: error: missing table [scenario]" in r.output
    r = CliRunner().invoke(sim, [str(small), "--rules", str(RULES), "--robots", "1",
                                 "--json", "-"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)  # nothing but the JSON on stdout: the summary went to stderr
    assert len(d["robots"]) == 1 and "arrived:" in r.stderr


def test_a_controller_file_may_hold_other_systems_and_a_numeric_selector_is_refused(small,
                                                                                    tmp_path):
    """With a second system in flc1_avoid.fz, the one that fits is the avoidance
    controller, its output unit read from it (not from a file-wide `system()` that
    would refuse two systems); a TSK selector with a numeric `behaviour` is an error
    at its output, not an internal error."""
    rd = _rules_copy(tmp_path)
    avoid = (rd / "flc1_avoid.fz").read_text()
    (rd / "flc1_avoid.fz").write_text(avoid + "\nsystem extra: tsk 0\n  input q in [0, 1]\n"
                                      "    a = ramp(0, 1)\n  output z in [0, 1]\n"
                                      "  rule 1: if q is a then z = 1\n")
    r = CliRunner().invoke(sim, [str(small), "--rules", str(rd), "--robots", "1"])
    assert r.exit_code == 0 and "arrived:" in r.output, r.output
    (rd / "flc1_avoid.fz").write_text(avoid)
    names = ["theta_tgt"] + [f"L{k}" for k in range(1, 8)] + ["d_tgt"]
    (rd / "flc1_select.fz").write_text(
        "system select: tsk 0\n"
        + "".join(f"  input {n} in [-10, 1000]\n    wide = ramp(-10, 1000)\n" for n in names)
        + "  output behaviour in [0, 1]\n  rule 1: if d_tgt is wide then behaviour = 1\n")
    r = CliRunner().invoke(sim, [str(small), "--rules", str(rd)])
    line = 2 + 2 * len(names)
    assert r.exit_code == 1 and "internal error" not in r.output, r.output
    assert (f"{rd / 'flc1_select.fz'}:{line}:3: error: output behaviour: the simulator's "
            "selector gives the classes avoid | seek, in this order; this one gives a number "
            "in [0, 1]") in r.output, r.output
