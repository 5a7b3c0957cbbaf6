"""The trained controllers on the paper's tests, and on maps nobody tuned on.

- Fig 8: 20 robots on worlds/corners.toml, FLC1's behaviour selector against
  the hand-coded switch (`Options(switch="handcoded")`), with FLC2 off (the
  switches alone, as the world file suggests) and on (the full stack).
- Figs 9-10: teams of 10, 20 and 30 robots (`World.with_robots(n)`: the first
  n starts, nearest first) on worlds/test_a.toml and test_b.toml with one
  set of controllers, no retraining; the hand-set rules/ as a baseline.
- Robustness: the same teams with lidar noise sigma 0.5 m and 2 m
  (`[lidar] noise_std`, the world's seed drawing it).
- Unseen maps: `unseen_world_text(k)` writes worlds with `[[generate]]`
  clutter of other seeds, densities and sizes, other targets and other start
  formations; teams of 10, 20 and 30 there.
- The paper's sensing: the teams of the test and unseen maps again with
  `[lidar] see_robots = false` (groups "teams_blind", "unseen_blind"). The
  paper does not say whether its robots see each other; 30 robots arriving at
  one point within a step (Figs 9-10) says they do not. fzc's worlds default
  to robots that do (paper-gaps.md); docs/tuning.md ("Teammates in the scan")
  measures what that costs.
- Waiting for the team: the teams of the test maps (with and without noise) and
  of the unseen maps once more unseen by each other, each along its own lane
  and waiting 9 m out (`HOLD`) until the team is there (`[scenario] approach =
  "lanes"`, `lane_hold`; docs/worlds.md, "Waiting for the team"), with
  `escape_after` = `ESCAPE` (200 steps) against seek-avoid loops and
  `slow_within` = `SLOW` (8 m: avoiding at v0, the speed FLC1 trains at) and
  `seek_clear` = `CLEAR` (8 m: seeking where the way is clear), `seek_ahead` =
  `AHEAD` (25 m: clear that far ahead is clear enough) and `guard` =
  `GUARD` (0.5 m: a move that would end that near an obstacle is not made; the
  robot turns in place), fzc's stack (fzc/sim/stack.py, `fzc sim`'s default): groups
  "teams_held", "noise_held", "unseen_held"; and the same without noise with
  the robots seeing each other (fzc's default): "teams_held_seen",
  "unseen_held_seen".

Every case is one `run_episode` with records; `summary` turns a result into
the numbers the report prints (arrivals, spread, completion, collisions,
robot contacts). Collisions are robot-obstacle (and wall) overlaps; robot
contacts, robot-robot overlaps, are counted separately, as the simulator does.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple


@dataclass(frozen=True)
class Plan:
    """What the evaluation runs (the defaults: everything the issue asks for)."""

    teams: Tuple[int, ...] = (10, 20, 30)
    noise: Tuple[float, ...] = (0.5, 2.0)
    unseen: int = 3  # generated maps
    fig8_robots: int = 20
    baseline: bool = True  # the hand-set rules/ on the test maps too
    max_steps: Optional[int] = None  # cap the episodes (tests only)
    ablation: bool = True  # hand-set / trained controllers in every combination
    validation: Tuple[int, ...] = (10, 20)  # team sizes on the validation maps (choosing rules/trained)
    blind: bool = True  # the test and unseen teams again, robots left out of each other's scans
    held: bool = True  # ... and along lanes, waiting for the team (HOLD m out), both ways


# the "held" groups run fzc's stack (fzc/sim/stack.py, `fzc sim`'s default): lane_hold
# HOLD and the episode options OPTIONS["fzc"] (escape_after, slow_within, seek_clear,
# seek_ahead, guard, guard_robots), each chosen on the development maps (docs/tuning.md)
from ..sim.stack import HOLD, OPTIONS  # noqa: E402  (one place for the numbers)
# the episode options a case's record carries (the "held" groups set them)
SHOWN_OPTIONS = tuple(OPTIONS["fzc"])


def summary(res, world=None) -> Dict:
    """The report's numbers of one episode; with its world (and records) also how far
    round the target the team started ("start_span", deg) and came in ("arrival_span"),
    and the least span robots that keep apart would need for a 1-step spread
    ("kept_apart_span"; fzc/repro/arrival.py)."""
    arr = [r.arrived_step for r in res.robots]
    d = {"robots": len(res.robots), "arrived": sum(a is not None for a in arr),
         "collisions": sum(r.collisions for r in res.robots),
         "robots_colliding": sum(r.collisions > 0 for r in res.robots),
         "arrived_clean": sum(r.arrived_step is not None and r.collisions == 0
                              for r in res.robots),
         "robot_contacts": sum(r.robot_contacts for r in res.robots),
         "blocked": sum(r.blocked for r in res.robots),  # guard stops
         "spread": res.arrival_spread, "completion": res.completion_step,
         "steps": res.steps,
         "first": min((a for a in arr if a is not None), default=None),
         "arrivals": arr,
         "mean_path": sum(r.path_length for r in res.robots) / max(1, len(res.robots)),
         "min_clearance": min((r.min_clearance for r in res.robots
                               if math.isfinite(r.min_clearance)), default=None)}
    if world is not None:
        from .arrival import arrival_bearings, span, start_bearings, world_span

        d["start_span"] = span(start_bearings(world))
        d["arrival_span"] = span(arrival_bearings(res, world))
        d["kept_apart_span"] = world_span(world)
    return d


# ---------------------------------------------------------------- unseen maps

# (target, formation, clutter) of the generated maps: other corners of the box,
# other formations (block, line, arc), denser and sparser clutter, other seeds.
_UNSEEN = [
    dict(name="unseen_1", target=(420, 430), seed=101, count=32, radius=(8, 18),
         region=(70, 70, 440, 400), form="block", origin=(60, 60)),
    dict(name="unseen_2", target=(70, 420), seed=102, count=40, radius=(6, 14),
         region=(90, 60, 440, 440), form="line_x", origin=(460, 40)),
    dict(name="unseen_3", target=(250, 460), seed=103, count=26, radius=(10, 22),
         region=(40, 90, 460, 410), form="line_y", origin=(30, 30)),
    dict(name="unseen_4", target=(440, 250), seed=104, count=36, radius=(7, 16),
         region=(80, 40, 420, 460), form="arc", origin=(60, 250)),
    dict(name="unseen_5", target=(250, 250), seed=105, count=24, radius=(8, 16),
         region=(120, 120, 380, 380), form="ring", origin=(250, 250)),
]


def _starts(form: str, origin, target, n: int = 30) -> List[Tuple[float, float, float]]:
    ox, oy = origin
    pts = []
    if form == "block":  # 6 x 5, 10 m apart
        pts = [(ox + 10 * i, oy + 10 * j) for j in range(5) for i in range(6)]
    elif form == "line_x":  # a vertical line at x = ox, 10 m apart
        pts = [(ox, oy + 10 * j) for j in range(n)]
    elif form == "line_y":  # a horizontal line at y = oy, 14 m apart
        pts = [(ox + 15 * i, oy) for i in range(n)]
    elif form == "arc":  # an arc of radius 40 m around the origin, facing +x
        pts = [(ox + 40 * math.cos(a) - 20, oy + 40 * math.sin(a))
               for a in [math.radians(-75 + 150 * k / (n - 1)) for k in range(n)]]
    elif form == "ring":  # robots on a ring of 215 m around a central target
        pts = [(ox + 215 * math.cos(a), oy + 215 * math.sin(a))
               for a in [2 * math.pi * k / n for k in range(n)]]
    tx, ty = target
    pts = [(round(x, 1), round(y, 1)) for x, y in pts[:n]]  # as the TOML writes them
    out = [(x, y, round(math.atan2(ty - y, tx - x), 4)) for x, y in pts]
    out.sort(key=lambda s: (math.hypot(tx - s[0], ty - s[1]), s[1], s[0]))  # nearest first
    return out


# The validation maps: generated like the unseen maps, with their own seeds, targets and
# formations. Only the choice of rules/trained among the trained chains looks at them
# (`validate`); no phase trains on them, and the report's results come from the test
# maps and the unseen maps, which play no part in any choice.
_VALIDATION = [
    dict(name="val_1", target=(430, 400), seed=201, count=34, radius=(7, 16),
         region=(60, 60, 430, 380), form="block", origin=(50, 50)),
    dict(name="val_2", target=(60, 60), seed=202, count=36, radius=(6, 15),
         region=(80, 80, 440, 440), form="line_x", origin=(450, 150)),
    dict(name="val_3", target=(460, 120), seed=203, count=28, radius=(9, 20),
         region=(60, 60, 440, 440), form="arc", origin=(60, 380)),
]


def unseen_world_text(k: int) -> str:
    """The k-th generated map (0-based) as world TOML."""
    return _map_text(_UNSEEN[k], "a map nobody tuned on")


def validation_world_text(k: int) -> str:
    """The k-th validation map (0-based) as world TOML."""
    return _map_text(_VALIDATION[k], "a validation map (it chooses rules/trained)")


def _map_text(u: Dict, what: str) -> str:
    starts = _starts(u["form"], u["origin"], u["target"])
    x0, y0, x1, y1 = u["region"]
    lines = [
        f"# {u['name']}: {what} (fzc repro, fzc/repro/evaluate.py).",
        f"# {u['count']} generated convex polygons (radius {list(u['radius'])}, seed "
        f"{u['seed']}); target {list(u['target'])}; 30 starts, formation {u['form']},",
        "# nearest first, each heading at the target.",
        "",
        "[world]", f'name = "{u["name"]}"', "size = [500, 500]", "dt = 0.5",
        "max_steps = 1500", f"seed = {u['seed']}", "",
        "[[generate]]", f"count = {u['count']}", f"radius = [{u['radius'][0]}, {u['radius'][1]}]",
        "vertices = [4, 8]", f"region = [{x0}, {y0}, {x1}, {y1}]", "gap = 4",
        "clearance = 12", "",
        "[scenario]", f"target = [{u['target'][0]}, {u['target'][1]}]", "d_miss = 5",
        "starts = [",
    ]
    lines += [f"  [{x:.1f}, {y:.1f}, {h:.4f}]," for x, y, h in starts]
    lines += ["]", ""]
    return "\n".join(lines)


def n_unseen() -> int:
    return len(_UNSEEN)


# ---------------------------------------------------------------- running


def _world(path_or_text, name: Optional[str] = None, noise: float = 0.0,
           robots: Optional[int] = None, max_steps: Optional[int] = None,
           see_robots: bool = True, hold: float = 0.0):
    from ..sim.world import load_world, parse_world
    from ..sim.world_check import with_approach

    if name is None:
        w = load_world(path_or_text)
    else:
        w = parse_world(path_or_text, name)
    if robots is not None:  # never fewer than asked for (`robots_needed`: checked up front)
        w = w.with_robots(robots)
    if noise:
        w = replace(w, lidar=replace(w.lidar, noise_std=float(noise)))
    if not see_robots:
        w = replace(w, lidar=replace(w.lidar, see_robots=False))
    if max_steps is not None:
        w = replace(w, max_steps=min(w.max_steps, int(max_steps)))
    if hold:  # along lanes, waiting for the team
        w = with_approach(w, "lanes", hold)
    return w


def _run(w, ctl, options):
    from ..sim.scenario import run_episode

    return run_episode(w, ctl, options, record=True)


@dataclass
class Case:
    group: str  # fig8 | teams | noise | unseen | baseline
    world: str
    label: str
    robots: int
    noise: float
    switch: str
    coordination: bool
    rules: str  # "trained" | "hand-set"
    stats: Dict
    result: object = None  # EpisodeResult (records), not serialised
    world_obj: object = None
    options: object = None  # the episode's Options (None: the paper's)

    def to_dict(self) -> Dict:
        from ..sim.scenario import Options

        o = self.options or Options()
        return {"group": self.group, "world": self.world, "label": self.label,
                "robots": self.robots, "noise": self.noise, "switch": self.switch,
                "coordination": self.coordination, "rules": self.rules,
                "see_robots": self.world_obj is None or self.world_obj.lidar.see_robots,
                "lane_hold": 0.0 if self.world_obj is None else
                self.world_obj.scenario.lane_hold,
                **{k: getattr(o, k) for k in SHOWN_OPTIONS}, **self.stats}


TEST_MAPS = ("test_a", "test_b")  # Figs 9-10: plan.teams on each


def robots_needed(plan: Plan = Plan()) -> Dict[str, Tuple[int, str]]:
    """The largest team `evaluate` and `ablation` take from each map of the worlds
    folder: {file name: (starts it needs, what for)}. A map with fewer starts would run
    a smaller team under the larger team's name, so fzc repro refuses it up front."""
    need: Dict[str, Tuple[int, str]] = {}

    def want(name, n, why):
        if n and n > need.get(f"{name}.toml", (0, ""))[0]:
            need[f"{name}.toml"] = (int(n), why)

    want("corners", plan.fig8_robots, f"Fig 8 runs {plan.fig8_robots} robots")
    if plan.ablation:
        for wname, n in ABLATION_WORLDS:
            want(wname, n, f"the ablation runs {n} robots")
    teams = "/".join(str(n) for n in plan.teams)
    for m in TEST_MAPS:
        want(m, max(plan.teams, default=0), f"Figs 9-10 run teams of {teams} robots")
    return need


def evaluate(trained_dir, baseline_dir, worlds_dir, out_worlds: Optional[Path] = None,
             plan: Plan = Plan(), log: Callable[[str], None] = lambda s: None) -> Dict:
    """Every case of the plan; returns {"cases": [Case], "seconds", "unseen": [paths]}."""
    from ..sim.scenario import Controllers, Options

    t0 = time.perf_counter()
    worlds_dir = Path(worlds_dir)
    ctl = Controllers.from_dir(trained_dir)
    # the episode options of "*_held*"
    held = Options(**OPTIONS["fzc"])
    cases: List[Case] = []

    def add(group, wname, w, label, ctl_, opts, rules, noise=0.0):
        res = _run(w, ctl_, opts)
        c = Case(group, wname, label, w.n_robots, noise, opts.switch, opts.coordination, rules,
                 summary(res, w), res, w, opts)
        cases.append(c)
        s = c.stats
        log(f"  {group:8s} {wname:9s} {label:24s} arrived {s['arrived']}/{s['robots']}, "
            f"spread {_f(s['spread'])}, completion {_f(s['completion'])}, collisions "
            f"{s['collisions']}, contacts {s['robot_contacts']}")
        return c

    ms = plan.max_steps
    # Fig 8
    corners = worlds_dir / "corners.toml"
    for coord in (False, True):
        for sw in ("fuzzy", "handcoded"):
            w = _world(corners, robots=plan.fig8_robots, max_steps=ms)
            add("fig8", "corners", w, f"{sw}, FLC2 {'on' if coord else 'off'}", ctl,
                Options(switch=sw, coordination=coord), "trained")
    # Figs 9-10, noise, baseline
    tests = [(m, worlds_dir / f"{m}.toml") for m in TEST_MAPS]
    for wname, p in tests:
        for n in plan.teams:
            add("teams", wname, _world(p, robots=n, max_steps=ms), f"{n} robots", ctl,
                Options(), "trained")
    if plan.blind:
        for wname, p in tests:
            for n in plan.teams:
                add("teams_blind", wname, _world(p, robots=n, max_steps=ms, see_robots=False),
                    f"{n} robots, unseen by each other", ctl, Options(), "trained")
    for sigma in plan.noise:
        for wname, p in tests:
            for n in plan.teams:
                add("noise", wname, _world(p, robots=n, noise=sigma, max_steps=ms),
                    f"{n} robots, sigma {sigma:g} m", ctl, Options(), "trained", sigma)
    if plan.held:
        for see, sigmas in ((False, (0.0,) + tuple(plan.noise)), (True, (0.0,))):
            for sigma in sigmas:
                for wname, p in tests:
                    for n in plan.teams:
                        w = _world(p, robots=n, noise=sigma, max_steps=ms, see_robots=see,
                                   hold=HOLD)
                        add(("noise_held" if sigma else "teams_held") + ("_seen" if see else ""),
                            wname, w, f"{n} robots" + (f", sigma {sigma:g} m" if sigma else ""),
                            ctl, held, "trained", sigma)
    if plan.baseline:
        base = Controllers.from_dir(baseline_dir)
        for wname, p in tests:
            for n in plan.teams:
                add("baseline", wname, _world(p, robots=n, max_steps=ms), f"{n} robots",
                    base, Options(), "hand-set")
    # unseen maps
    unseen_paths = []
    for k in range(min(plan.unseen, n_unseen())):
        text = unseen_world_text(k)
        name = _UNSEEN[k]["name"]
        path = f"{name}.toml"
        if out_worlds is not None:
            from ..cliutil import write_atomic

            out_worlds.mkdir(parents=True, exist_ok=True)
            write_atomic(out_worlds / path, text)
            path = str(out_worlds / path)
            unseen_paths.append(path)
        for n in plan.teams:
            add("unseen", name, _world(text, path, robots=n, max_steps=ms), f"{n} robots",
                ctl, Options(), "trained")
        if plan.blind:
            for n in plan.teams:
                add("unseen_blind", name,
                    _world(text, path, robots=n, max_steps=ms, see_robots=False),
                    f"{n} robots, unseen by each other", ctl, Options(), "trained")
        if plan.held:
            for see in (False, True):
                for n in plan.teams:
                    add("unseen_held" + ("_seen" if see else ""), name,
                        _world(text, path, robots=n, max_steps=ms, see_robots=see, hold=HOLD),
                        f"{n} robots", ctl, held, "trained")
        if plan.baseline:  # the hand-set rules/ on the same maps, for comparison
            for n in plan.teams:
                add("baseline_unseen", name, _world(text, path, robots=n, max_steps=ms),
                    f"{n} robots", base, Options(), "hand-set")
    return {"cases": cases, "seconds": time.perf_counter() - t0, "unseen": unseen_paths}


ABLATION_WORLDS = (("phase3", None), ("test_a", 10), ("test_b", 10), ("corners", 20))


def ablation(chain_sim, source, worlds_dir, work: Path, plan: Plan = Plan(),
             log: Callable[[str], None] = lambda s: None) -> List[Case]:
    """Which trained controller helps or hurts: every combination of hand-set (rules/)
    and trained (the chain's sim/ files: the chosen solution in the source's structure,
    the same outputs as the installed files) avoidance controller, selector and FLC2,
    on phase 3's training world and on the test maps. All combinations share the
    source's structure, so the compiled simulator is reused."""
    import itertools
    import shutil

    from ..sim.scenario import FILES, Controllers, Options

    out: List[Case] = []
    for combo in itertools.product((False, True), repeat=3):
        code = "".join("T" if t else "H" for t in combo)
        d = work / "ablation" / code
        d.mkdir(parents=True, exist_ok=True)
        for f, t in zip(FILES, combo):
            shutil.copyfile(Path(chain_sim if t else source) / f, d / f)
        ctl = Controllers.from_dir(d)
        label = ", ".join(f"{n} {'trained' if t else 'hand-set'}"
                          for n, t in zip(("avoid", "select", "FLC2"), combo))
        for wname, n in ABLATION_WORLDS:
            w = _world(Path(worlds_dir) / f"{wname}.toml", robots=n, max_steps=plan.max_steps)
            res = _run(w, ctl, Options())
            c = Case("ablation", wname, label, w.n_robots, 0.0, "fuzzy", True, code,
                     summary(res))
            out.append(c)
        log(f"  ablation {code}: " + "; ".join(
            f"{c.world} {c.stats['arrived']}/{c.stats['robots']} arr, {c.stats['collisions']} col"
            for c in out[-len(ABLATION_WORLDS):]))
    return out


def validate(stacks: Dict[int, Path], plan: Plan = Plan(),
             log: Callable[[str], None] = lambda s: None) -> Dict[int, Dict]:
    """Each trained stack (seed -> a folder with the three rule files) on the validation
    maps with teams of plan.validation robots, FLC2 on: {seed: {"collisions",
    "arrived", "robots", "spread", "teams"}}, spread summed over the teams (a team
    that did not all arrive counts its episode's step cap)."""
    from ..sim.scenario import Controllers, Options

    out: Dict[int, Dict] = {}
    maps = [(_VALIDATION[k]["name"], validation_world_text(k)) for k in range(len(_VALIDATION))]
    for seed, d in sorted(stacks.items()):
        ctl = Controllers.from_dir(d)
        tot = {"collisions": 0, "arrived": 0, "robots": 0, "spread": 0.0, "teams": 0}
        for name, text in maps:
            for n in plan.validation:
                w = _world(text, f"{name}.toml", robots=n, max_steps=plan.max_steps)
                s = summary(_run(w, ctl, Options()))
                tot["collisions"] += s["collisions"]
                tot["arrived"] += s["arrived"]
                tot["robots"] += s["robots"]
                tot["spread"] += s["spread"] if s["spread"] is not None else w.max_steps
                tot["teams"] += 1
        out[seed] = tot
        log(f"  validation seed {seed}: {tot['arrived']}/{tot['robots']} arrived, "
            f"{tot['collisions']} collisions, spread sum {tot['spread']:.1f}")
    return out


def check_training(trained_dir, worlds_dir, recorded: Sequence[float]) -> Dict:
    """The installed files on phase 3's world: f5, f6 as the tuner recorded them?"""
    import numpy as np

    from ..sim.scenario import Controllers, Options, run_episode
    from ..sim.world import load_world

    w = load_world(Path(worlds_dir) / "phase3.toml")
    res = run_episode(w, Controllers.from_dir(trained_dir), Options(), record=False)
    a = np.array([r.arrived_step if r.arrived_step is not None
                  else w.max_steps + r.final_distance / (w.robot.speed * w.dt)
                  for r in res.robots], dtype=float)
    f = [float(a.max() - a.min()), float((a.max() + a.min()) / 2)]
    return {"f5": f[0], "f6": f[1], "recorded": list(recorded),
            "same": bool(np.allclose(f, recorded, rtol=1e-9, atol=1e-9))}


def _f(v) -> str:
    return "-" if v is None else f"{v:.2f}"
