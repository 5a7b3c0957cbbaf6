"""How a set of controllers does in teams: arrivals, collisions and arrival spread.

    python benchmarks/teams.py rules                  # the hand-set stack
    python benchmarks/teams.py rules build/candidate  # several folders, side by side
    python benchmarks/teams.py DIR --only val         # the validation maps alone
    python benchmarks/teams.py DIR --no-see-robots    # robots left out of each other's scans
    python benchmarks/teams.py DIR --no-see-robots --give-way 3   # ... slowing for each other
    python benchmarks/teams.py DIR --lane-hold 9      # along lanes, waiting for the team
    python benchmarks/teams.py DIR --only dev --lane-hold 9   # on the 20 development maps
    python benchmarks/teams.py DIR --lane-hold 9 --escape-after 200 --slow-within 8 \
        --seek-clear 8 --seek-ahead 25 --guard 0.5 --guard-robots  # the report's "held" groups

Each folder holds flc1_avoid.fz, flc1_select.fz and flc2.fz. The cases are the 17
teams docs/tuning.md ("Training for teams") reports: the three validation maps of
fzc/repro/evaluate.py (`_VALIDATION`, the maps that choose rules/trained) with 10, 20
and 30 robots, test_a and test_b with 10, 20 and 30, and worlds/corners.toml's 20
robots with FLC2 off and on. A team meets issue 7's target ("OK") when every robot
arrives, none collides with an obstacle and the arrival spread is at most 1 step.
The report's unseen maps are left out on purpose: they judge, and nothing here
should be tuned on them. Group "dev" (not in the default set) is twenty more maps of
the unseen maps' five kinds with other seeds (each seed plus 1000, 2000, 3000,
4000), 60 teams: the development maps docs/tuning.md ("Waiting for the team")
reports. Group "fresh" is sixty more (seeds plus 5000, 6000, 7000, 8000), kept out
of every choice: they check a choice made on "dev" (docs/tuning.md, "Avoiding at
the speed FLC1 learnt at"). Group "wide" is 120 more (seeds plus 9000 to 16000),
for checks that need more teams than "fresh" has: a failure that hits one team in
fifty (docs/tuning.md, "Looking only so far ahead"). Prints the figures; asserts
nothing.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

GROUPS = ("val", "test", "corners")
DEV_OFFSETS = (1000, 2000, 3000, 4000)  # seeds of the development maps: unseen seed + these
FRESH_OFFSETS = (5000, 6000, 7000, 8000)  # ... and of the maps that check a choice
WIDE_OFFSETS = tuple(range(9000, 17000, 1000))  # ... and more of them


def cases(only=GROUPS, teams=(10, 20, 30), see_robots=True, give_way=0.0, lane_hold=0.0,
          escape_after=0, lane_wait=None, slow_within=0.0, seek_clear=0.0, seek_ahead=0.0,
          guard=0.0, guard_robots=False):
    """(label, world, Options) for each team (see_robots: [lidar] see_robots;
    give_way, escape_after, slow_within, seek_clear: the episode options; lane_hold: along lanes,
    waiting that far out; lane_wait: the hold's limit, None for the world's)."""
    from dataclasses import replace

    from fzc.sim.world_check import with_approach

    out = []
    for label, w, o in _cases(only, teams):
        w = replace(w, lidar=replace(w.lidar, see_robots=see_robots))
        if lane_hold:
            w = with_approach(w, "lanes", lane_hold)
            if lane_wait is not None:
                w = replace(w, scenario=replace(w.scenario, lane_wait=lane_wait))
        out.append((label, w, replace(o, give_way=give_way, escape_after=escape_after,
                                      slow_within=slow_within, seek_clear=seek_clear,
                                      seek_ahead=seek_ahead,
                                      guard=guard, guard_robots=guard_robots)))
    return out


def _cases(only, teams):
    from fzc.repro import evaluate as E
    from fzc.sim.scenario import Options

    out = []
    if "val" in only:
        for k, u in enumerate(E._VALIDATION):
            text = E.validation_world_text(k)
            for n in teams:
                out.append((f"{u['name']} {n}", E._world(text, f"{u['name']}.toml", robots=n),
                            Options()))
    if "test" in only:
        for m in ("test_a", "test_b"):
            for n in teams:
                out.append((f"{m} {n}", E._world(ROOT / "worlds" / f"{m}.toml", robots=n),
                            Options()))
    for group, offsets in (("dev", DEV_OFFSETS), ("fresh", FRESH_OFFSETS),
                           ("wide", WIDE_OFFSETS)):
        if group not in only:
            continue
        for off in offsets:
            for u in E._UNSEEN:
                name = f"{u['name']}+{off}"
                text = E._map_text(dict(u, seed=u["seed"] + off, name=name), "a development map")
                for n in teams:
                    out.append((f"{name} {n}", E._world(text, f"{name}.toml", robots=n),
                                Options()))
    if "corners" in only:
        for coord in (False, True):
            out.append((f"corners FLC2 {'on' if coord else 'off'}",
                        E._world(ROOT / "worlds" / "corners.toml", robots=20),
                        Options(coordination=coord)))
    return out


def run(folder, team_cases):
    from fzc.repro import evaluate as E
    from fzc.repro.report import _team_ok
    from fzc.sim.scenario import Controllers

    ctl = Controllers.from_dir(folder)
    rows = []
    for label, w, opts in team_cases:
        s = E.summary(E._run(w, ctl, opts))
        rows.append((label, s, _team_ok(s)))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--only", default=",".join(GROUPS),
                    help="comma-separated groups: " + ", ".join(GROUPS + ("dev", "fresh", "wide")))
    ap.add_argument("--no-see-robots", action="store_true",
                    help="[lidar] see_robots = false: the robots are not in each other's scans")
    ap.add_argument("--give-way", type=float, default=0.0, metavar="M",
                    help="Options(give_way=M): slow to 0.5 v0 with a robot within M m ahead")
    ap.add_argument("--lane-hold", type=float, default=0.0, metavar="M",
                    help="approach lanes, each robot waiting M m out for the team (lane_hold)")
    ap.add_argument("--lane-wait", type=int, default=None, metavar="N",
                    help="with --lane-hold: lane_wait = N (0: no limit but the deadline)")
    ap.add_argument("--escape-after", type=int, default=0, metavar="N",
                    help="Options(escape_after=N): a stalled robot swaps sides or turns back")
    ap.add_argument("--slow-within", type=float, default=0.0, metavar="M",
                    help="Options(slow_within=M): avoiding with something within M m ahead, "
                         "at most v0")
    ap.add_argument("--seek-clear", type=float, default=0.0, metavar="M",
                    help="Options(seek_clear=M): seek where the way is clear, M m beside")
    ap.add_argument("--seek-ahead", type=float, default=0.0, metavar="M",
                    help="Options(seek_ahead=M): with --seek-clear, the way ahead need be "
                         "clear no further than M m")
    ap.add_argument("--guard", type=float, default=0.0, metavar="M",
                    help="Options(guard=M): a move ending within M m of an obstacle is not "
                         "made; the robot turns in place")
    ap.add_argument("--guard-robots", action="store_true",
                    help="Options(guard_robots=True): the guard stops moves for robots ahead "
                         "that the mover sees, too")
    args = ap.parse_args(argv)
    only = tuple(g for g in args.only.split(",") if g)
    from fzc.errors import FzError

    try:
        team_cases = cases(only, see_robots=not args.no_see_robots, give_way=args.give_way,
                           lane_hold=args.lane_hold, escape_after=args.escape_after,
                           lane_wait=args.lane_wait, slow_within=args.slow_within,
                           seek_clear=args.seek_clear, seek_ahead=args.seek_ahead,
                           guard=args.guard,
                           guard_robots=args.guard_robots)
    except FzError as e:
        print(e, file=sys.stderr)
        return 1
    for folder in args.folders:
        t0 = time.perf_counter()
        try:
            rows = run(folder, team_cases)
        except (FzError, OSError) as e:
            print(e, file=sys.stderr)
            return 1
        print(f"== {folder}")
        for label, s, ok in rows:
            sp = "-" if s["spread"] is None else f"{s['spread']:.1f}"
            print(f"  {label:18s} {s['arrived']:2d}/{s['robots']:2d} arrived, "
                  f"{s['collisions']:5d} collisions, spread {sp:>6s}, "
                  f"{s['robot_contacts']} robot contacts{'  OK' if ok else ''}")
        arrived = sum(s["arrived"] for _, s, _ in rows)
        robots = sum(s["robots"] for _, s, _ in rows)
        coll = sum(s["collisions"] for _, s, _ in rows)
        contacts = sum(s["robot_contacts"] for _, s, _ in rows)
        print(f"  total: {sum(ok for *_, ok in rows)}/{len(rows)} teams meet the target, "
              f"{arrived}/{robots} arrived, {coll} collision steps, {contacts} robot contacts "
              f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
