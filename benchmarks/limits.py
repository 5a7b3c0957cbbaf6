"""Where fzc's stack fails: hand-written worlds of kinds no choice was made on.

    python benchmarks/limits.py                 # rules/trained, fzc's stack
    python benchmarks/limits.py --rules rules   # the hand-set controllers
    python benchmarks/limits.py --stack paper

The worlds in benchmarks/limits/ are the kinds docs/worlds.md ("Where the stack
fails") describes: walls with one gap, a corridor, U-shaped traps, a pocket and a
room round the target, a target near a wall and in a corner, moving obstacles. Each
runs with the team sizes below (the first N starts of its file). A team meets issue
7's target ("OK") when every robot arrives, none collides and the arrival spread is
at most 1 step. Prints the figures; asserts nothing: these maps record what the
reactive controllers cannot do yet, to measure a change against.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

HERE = Path(__file__).resolve().parent / "limits"
TEAMS = {  # world -> team sizes
    "slot10": (10,), "slot20": (10,), "wall_gap": (2, 10), "corridor": (3, 10),
    "u_trap_seg": (2, 10), "u_small": (10, 30), "pocket_target": (3,),
    "room_door_back": (10,), "near_wall": (10, 20, 30), "corner": (10, 20, 30),
    "moving": (10,), "moving_slow": (10, 30),
}


def run_one(world: Path, n: int, rules: str, stack: str) -> str:
    from click.testing import CliRunner

    from fzc.cli import main

    r = CliRunner().invoke(main, ["sim", str(world), "--robots", str(n), "--rules", rules,
                                  "--stack", stack])
    if r.exit_code != 0:
        return f"error: {r.output.strip().splitlines()[-1]}"
    return r.output


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rules", default="rules/trained", help="relative to the repository")
    ap.add_argument("--stack", default="fzc", choices=("fzc", "paper"))
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    ok = teams = arrived = robots = 0
    print(f"rules {a.rules}, stack {a.stack}")
    for name, sizes in TEAMS.items():
        for n in sizes:
            out = run_one(HERE / f"{name}.toml", n, str(ROOT / a.rules), a.stack)
            m = re.search(r"arrived: (\d+) of (\d+).*collisions: (\d+)", out)
            if m is None:
                print(f"  {name:15s} {n:2d}  {out}")
                continue
            got, of, coll = int(m.group(1)), int(m.group(2)), int(m.group(3))
            s = re.search(r"arrival spread: ([\d.]+)", out)
            spread = float(s.group(1)) if s else None
            good = got == of and coll == 0 and spread is not None and spread <= 1.0
            teams += 1
            ok += good
            arrived += got
            robots += of
            print(f"  {name:15s} {n:2d}  {got:2d}/{of:2d} arrived, {coll:4d} collision steps, "
                  f"spread {'-' if spread is None else f'{spread:7.2f}'}"
                  + ("  OK" if good else ""))
    print(f"  total: {ok}/{teams} teams meet the target, {arrived}/{robots} arrived "
          f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
