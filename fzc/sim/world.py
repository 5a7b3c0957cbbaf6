"""Worlds as data: a TOML file -> a checked `World` (docs/worlds.md is the reference).

A world is a box of walls with obstacles (polygons, circles, segments; fixed or
moving), robots of one kind with a lidar, and a scenario (target, arrival
radius, starts, target changes). Every key has a default from
/work/shared/reference/paper-gaps.md except the scenario's target and starts.
A bad file raises `FzError` as `path:line: error: ...` (the line of the key or
table at fault where it can be found), never a traceback.
"""

from __future__ import annotations

import re

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Optional, Tuple

from ..errors import Diagnostic, FzError
from ..parse import decode
from ._toml import tomllib
from .reader import Source

Point = Tuple[float, float]

# paper-gaps.md defaults: dt 0.5 s and v0 1 m/s (0.5 m a step); 10 deg a step
# of turn (20 deg/s); a 0.5 m disc; lidar 80 m, 180 deg, 7 sectors; D_miss 5 m;
# 500 x 500 m maps; a step cap of 1500 (phases 2, 3 and the tests).
DEFAULT_OMEGA = math.radians(20.0)


@dataclass(frozen=True)
class Motion:
    """How an obstacle moves: a constant velocity, or a closed loop of waypoints.

    A loop starts where the obstacle is drawn: its reference point (a circle's
    centre, a polygon's vertex mean, a segment's midpoint) runs ref -> w1 ->
    ... -> wk -> ref at `speed`, for ever.
    """

    velocity: Optional[Point] = None
    waypoints: Tuple[Point, ...] = ()
    speed: float = 0.0


@dataclass(frozen=True)
class Obstacle:
    kind: str  # "polygon" | "circle" | "segment"
    points: Tuple[Point, ...] = ()  # polygon vertices; a segment's (a, b)
    center: Point = (0.0, 0.0)
    radius: float = 0.0
    motion: Optional[Motion] = None
    line: int = 0  # where it is written (0: generated)

    @property
    def reference(self) -> Point:
        if self.kind == "circle":
            return self.center
        n = len(self.points)
        return (sum(p[0] for p in self.points) / n, sum(p[1] for p in self.points) / n)


@dataclass(frozen=True)
class Robot:
    radius: float = 0.5  # m, a disc
    speed: float = 1.0  # m/s, nominal (v0); FLC2 scales it by alpha in [0.5, 1.5]
    omega_max: float = DEFAULT_OMEGA  # rad/s


@dataclass(frozen=True)
class Lidar:
    range: float = 80.0  # m
    fov: float = 180.0  # deg, centred on the heading
    sectors: int = 7  # L1 rightmost .. Ln leftmost
    model: str = "exact"  # "exact" | "rays" (a check mode)
    rays_per_sector: int = 32
    noise_std: float = 0.0  # m, Gaussian, added per sector and step
    see_robots: bool = True  # the other robots show in the scan (as discs)


@dataclass(frozen=True)
class Clutter:
    """A [[generate]] entry: `count` random obstacles placed from the world's seed."""

    count: int
    radius: Tuple[float, float] = (5.0, 15.0)
    vertices: Tuple[int, int] = (3, 8)
    region: Optional[Tuple[float, float, float, float]] = None  # x0, y0, x1, y1
    shape: str = "polygon"  # "polygon" | "circle"
    gap: float = 2.0  # m between obstacles
    clearance: float = 10.0  # m kept free around starts and targets
    line: int = 0


@dataclass(frozen=True)
class Scenario:
    target: Point
    starts: Tuple[Tuple[float, float, float], ...]  # x, y, heading (rad, CCW from +x)
    d_miss: float = 5.0
    retarget: Tuple[Tuple[int, Point], ...] = ()  # (step, new target), steps increasing
    # how the team comes in: "point" (the paper's: every robot seeks the target) or
    # "lanes" (each robot to its own bearing round it, fzc/sim/approach.py)
    approach: str = "point"
    lane_ring: float = 12.0  # m: the ring the lanes start from
    lane_gap: float = 0.5  # m kept between neighbours on the arrival circle
    lane_hold: float = 0.0  # m: robots wait in their lanes this far out for the team (0: none)
    lane_wait: int = 300  # steps the team waits once no robot on its way gains (0: no limit)


@dataclass(frozen=True)
class World:
    name: str
    size: Point
    scenario: Scenario
    dt: float = 0.5
    max_steps: int = 1500
    seed: int = 0
    robot: Robot = Robot()
    lidar: Lidar = Lidar()
    obstacles: Tuple[Obstacle, ...] = ()  # written ones, then generated ones
    clutter: Tuple[Clutter, ...] = ()
    path: str = "<string>"
    text: str = field(default="", repr=False, compare=False)
    warnings: Tuple[Diagnostic, ...] = field(default=(), repr=False, compare=False)

    @property
    def n_robots(self) -> int:
        return len(self.scenario.starts)

    def with_robots(self, n: int) -> "World":
        """The same world with its first n starts."""
        if not 1 <= n <= self.n_robots:
            raise FzError(Diagnostic(f"--robots {n}: the world has {self.n_robots} starts",
                                     self.path))
        return replace(self, scenario=replace(self.scenario, starts=self.scenario.starts[:n]))

    @cached_property
    def arrays(self):
        """The compiled view (fzc/sim/arrays.py), built once per World object."""
        from .arrays import world_arrays

        return world_arrays(self)

    def target_at(self, step: int) -> Point:
        t = self.scenario.target
        for s, p in self.scenario.retarget:
            if s <= step:
                t = p
        return t


def load_world(path, seed: Optional[int] = None) -> World:
    """Read and check a world file; `seed` replaces [world] seed (clutter, noise)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as e:
        raise FzError(Diagnostic(f"cannot read: {e.strerror or e}", str(path)))
    return parse_world(decode(data, str(path)), str(path), seed)  # UTF-8, as .fz files


def parse_world(text: str, path: str = "<string>", seed: Optional[int] = None) -> World:
    """Parse and check world TOML text (see load_world)."""
    from .world_check import build

    text = text.removeprefix("\ufeff")  # a byte-order mark, as .fz files allow
    src = Source(path, text)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise _syntax_error(e, path, src, text)
    except ValueError as e:  # int() refused a literal of more than 4300 digits
        m = re.search(r"[0-9_]{4300,}", text)
        line = text.count("\n", 0, m.start()) + 1 if m else 0
        raise FzError(Diagnostic("TOML: an integer of more than 4300 digits (TOML's "
                                 "integers are 64-bit)", path, line,
                                 source_line=src.lines.line_text(line) if line else None)) from e
    except RecursionError:
        line = _deep_line(text)
        raise FzError(Diagnostic("TOML: arrays or tables nest too deeply", path, line,
                                 source_line=src.lines.line_text(line)))
    return replace(build(data, src, seed), path=path, text=text)


def _deep_line(text: str, depth: int = 100) -> int:
    """The line where brackets (outside strings and comments, roughly) first nest
    `depth` deep, else the last line."""
    level, quote, n = 0, "", 1
    comment = False
    for ch in text:
        if ch == "\n":
            n += 1
            comment = False
        elif comment:
            continue
        elif quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            comment = True
        elif ch in "[{":
            level += 1
            if level >= depth:
                return n
        elif ch in "]}":
            level -= 1
    return n


def _syntax_error(e, path: str, src: Source, text: str) -> FzError:
    import re

    msg = str(e)
    m = re.search(r"\s*\(at line (\d+), column (\d+)\)\s*$", msg)
    line = col = 0
    if m:
        line, col = int(m.group(1)), int(m.group(2))
        msg = msg[:m.start()]
    end = re.search(r"\s*\(at end of document\)\s*$", msg)
    if end:
        msg = msg[:end.start()] + " at the end of the file"
        line = max(1, text.count("\n") + (0 if text.endswith("\n") else 1))
    return FzError(Diagnostic(f"TOML: {msg[:1].lower()}{msg[1:]}", path, line, col,
                              source_line=src.lines.line_text(line) if line else None))


__all__ = ["World", "Robot", "Lidar", "Obstacle", "Motion", "Clutter", "Scenario",
           "load_world", "parse_world"]
