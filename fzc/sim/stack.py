"""The two control stacks `fzc sim` runs: fzc's own (its default) and the paper's.

The paper's stack is what the world file says with every episode option off:
each robot seeks the target point, as in the paper. On the paper's test maps its
teams arrive with spreads of hundreds of steps (docs/reproduction.md): robots
that reach the target's neighbourhood together crowd each other out of it.

fzc's stack adds what the report's "held" groups run with, each chosen on the
development maps (docs/tuning.md) and checked on maps no choice used:

- the robots come in along lanes round the target and wait HOLD m out until the
  whole team is there (`[scenario] approach = "lanes"`, `lane_hold`);
- a robot that comes no nearer the target for ESCAPE steps swaps its avoidance
  side (`escape_after`);
- a robot that avoids with something within SLOW m ahead moves at no more than
  v0, the speed its avoidance controller trained at (`slow_within`);
- a robot the selector sends to avoid seeks while its way to the target is
  clear, CLEAR m either side and AHEAD m on (`seek_clear`, `seek_ahead`);
- a move that would end within GUARD m of an obstacle is not made: the robot
  turns in place until it is free (`guard`);
- nor is one that would end within GUARD m of a robot ahead in the mover's scan,
  or overlapping any robot: no two robots ever overlap (`guard_robots`, the bumper).

A key the world file sets is kept (`approach = "point"` runs the point approach
under either stack), and a command-line flag replaces both. The library's own
defaults (`Options()`, a world without these keys) stay the paper's, and so does
training (`fzc tune`): the stack is a choice of `fzc sim` and of the report.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional

from ._toml import tomllib

STACKS = ("fzc", "paper")
DEFAULT_STACK = "fzc"

HOLD = 9.0  # m: lane_hold (inside the default 12 m lane ring, outside d_miss 5 m)
ESCAPE = 200  # steps: escape_after
SLOW = 8.0  # m: slow_within
CLEAR = 8.0  # m: seek_clear
AHEAD = 25.0  # m: seek_ahead (the trained selector's "very near" reach)
GUARD = 0.5  # m: guard (a robot radius: no touching between poses at 1.5 v0, dt 0.5 s)

# the episode options of each stack, as `Options` fields
OPTIONS = {"fzc": {"escape_after": ESCAPE, "slow_within": SLOW, "seek_clear": CLEAR,
                   "seek_ahead": AHEAD, "guard": GUARD, "guard_robots": True},
           "paper": {"escape_after": 0, "slow_within": 0.0, "seek_clear": 0.0,
                     "seek_ahead": 0.0, "guard": 0.0, "guard_robots": False}}


def _scenario_keys(world) -> frozenset:
    """The [scenario] keys the world's own text sets (none for a world built in code)."""
    text = getattr(world, "text", None)
    if not text:
        return frozenset()
    try:
        sc = tomllib.loads(text).get("scenario", {})
    except tomllib.TOMLDecodeError:  # the world parsed once already; never here
        return frozenset()
    return frozenset(sc) if isinstance(sc, dict) else frozenset()


def hold_for(scenario) -> float:
    """fzc's lane hold for a scenario: HOLD where it lies between d_miss and the lane
    ring, else half-way between them."""
    if scenario.d_miss < HOLD < scenario.lane_ring:
        return HOLD
    return 0.5 * (scenario.d_miss + scenario.lane_ring)


def ring_for(world) -> float:
    """fzc's lane ring for a world whose file does not set one: the default (12 m),
    or wider where d_miss plus the turning radius at the top speed needs it (the
    floor below which `lane_ring` warns), rounded up to a whole metre."""
    from .world_check import lanes_turn_floor

    return float(max(world.scenario.lane_ring, math.ceil(lanes_turn_floor(world))))


def lanes_misfit(world) -> Optional[str]:
    """Why fzc's lanes (with `ring_for`'s ring) cannot run in this world, or None:
    a ring wider than the box's diagonal (the bound a written `lane_ring` is held
    to), or no lane open at the start (every lane's line from the target out past
    the ring crosses a wall or an obstacle: a box too small for the ring)."""
    import numpy as np

    from .approach import BEARINGS, free_bearings
    from .world_check import with_approach

    sc = world.scenario
    ring = ring_for(world)
    diagonal = math.hypot(*world.size)
    if ring > diagonal:
        return (f"their {ring:g} m ring round the target is wider than the box's diagonal "
                f"({diagonal:.4g} m)")
    w = with_approach(replace(world, scenario=replace(sc, lane_ring=ring)), "lanes", 0.0)
    free = np.ones(BEARINGS, np.bool_)
    free_bearings(w.arrays, 0, sc.target[0], sc.target[1], free)
    if not free.any():
        return (f"no lane from the target out past their {ring:g} m ring is clear of the "
                f"walls and obstacles")
    return None


def apply(world, stack: str, approach: Optional[str] = None, hold: Optional[float] = None,
          see_robots: Optional[bool] = None):
    """The world as `stack` runs it, with `fzc sim`'s --approach, --lane-hold and
    --see-robots (None: not given) replacing both the stack's choice and the world's
    keys. Under fzc's stack a world silent on `approach` runs lanes where they fit
    (`lanes_misfit`; else the point approach, with a warning), one silent on
    `lane_ring` gets `ring_for` (always wider than d_miss), and one silent on
    `lane_hold` waits `hold_for` out."""
    from .world_check import with_approach

    if stack == "fzc":
        keys = _scenario_keys(world)
        sc = world.scenario
        if approach is None and "approach" not in keys:
            why = lanes_misfit(world)
            if why is None:
                approach = "lanes"
            else:  # the point approach the file says, and a word on why
                from ..errors import Diagnostic

                note = Diagnostic(f"fzc's stack runs the point approach here: its lanes do "
                                  f"not fit this world ({why})", world.path,
                                  severity="warning",
                                  hint='set [scenario] approach = "point" to silence this, '
                                       'or a lane_ring that fits')
                world = replace(world, warnings=world.warnings + (note,))
        if (approach or sc.approach) == "lanes":
            if "lane_ring" not in keys:
                world = replace(world, scenario=replace(sc, lane_ring=ring_for(world)))
            if hold is None and "lane_hold" not in keys:
                hold = hold_for(world.scenario)
    if approach is not None or hold is not None or see_robots is not None:
        world = with_approach(world, approach, hold, see_robots)  # warnings as replaced
    return world
