"""What an episode gives back: per robot and per team, as objects, JSON and text.

Times are in steps; an arrival time is fractional (the crossing of the d_miss
circle interpolated inside its step) and None for a robot that did not
arrive. The team's arrival spread is T_n - T_1 (eq 23's f5) and its
completion step the last arrival; both are None unless every robot arrived.
Headings are radians, counter-clockwise from +x.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Iterator, List, Optional, Tuple

import numpy as np

from .steps import (F_ARRIVAL, F_FINAL_DIST, F_L7DEV, F_MIN_CLEAR, F_PATH, I_BLOCKED,
                      I_COLLISIONS, I_CONTACTS, I_SCANS, I_STEPS)

BEHAVIOURS = ("avoid", "seek", "avoid-mirrored")


def _opt(x: float) -> Optional[float]:
    return None if x != x else float(x)


def _dump(v) -> str:
    """Strict JSON of v: a non-finite float written null."""
    try:
        return json.dumps(v, allow_nan=False)
    except ValueError:
        return json.dumps(_finite(v), allow_nan=False)


def _finite(v):
    """v with every non-finite float replaced by None (JSON has no NaN or inf)."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    return v


@dataclass
class RobotResult:
    start: Tuple[float, float, float]
    arrived_step: Optional[float]
    collisions: int
    robot_contacts: int
    path_length: float
    final_distance: float
    min_clearance: float
    steps: int  # T_i: the moves made (its last pose is pose T_i)
    trajectory: Optional[np.ndarray] = None  # (T_i + 1, 3) x, y, heading
    lidar: Optional[np.ndarray] = None  # (T_i, sectors): the scan each move used
    speed: Optional[np.ndarray] = None  # (T_i,) m/s
    behaviour: Optional[np.ndarray] = None  # (T_i,) 0 avoid, 1 seek, 2 mirrored avoid
    blocked: int = 0  # steps the guard stopped it short of an obstacle (Options.guard)

    def to_json(self, arrays: bool = False) -> dict:
        """The robot's JSON object; arrays: its records as numpy arrays, not lists."""
        d = {"start": [float(v) for v in self.start]}
        if self.trajectory is not None:
            names = np.array(BEHAVIOURS)[np.asarray(self.behaviour, dtype=np.int64)]
            rec = {"trajectory": self.trajectory, "lidar": self.lidar, "speed": self.speed,
                   "behaviour": names}
            d.update(rec if arrays else {k: v.tolist() for k, v in rec.items()})
        d.update(arrived_step=self.arrived_step, collisions=self.collisions,
                 robot_contacts=self.robot_contacts, path_length=self.path_length,
                 final_distance=self.final_distance,
                 min_clearance=self.min_clearance if math.isfinite(self.min_clearance) else None,
                 steps=self.steps, blocked=self.blocked)
        return d


@dataclass
class EpisodeResult:
    dt: float
    steps: int
    robots: List[RobotResult]
    world_name: str = ""

    @classmethod
    def of(cls, world, resf, resi, steps, rec=None) -> "EpisodeResult":
        robots = []
        for i, start in enumerate(world.scenario.starts):
            Ti = int(resi[i, I_STEPS])
            r = RobotResult(start=tuple(start), arrived_step=_opt(resf[i, F_ARRIVAL]),
                            collisions=int(resi[i, I_COLLISIONS]),
                            robot_contacts=int(resi[i, I_CONTACTS]),
                            path_length=float(resf[i, F_PATH]),
                            final_distance=float(resf[i, F_FINAL_DIST]),
                            min_clearance=float(resf[i, F_MIN_CLEAR]), steps=Ti,
                            blocked=int(resi[i, I_BLOCKED]))
            if rec is not None:
                traj, scan, spd, beh = rec
                r.trajectory = traj[:Ti + 1, i].copy()
                r.lidar = scan[:Ti, i].copy()
                r.speed = spd[:Ti, i].copy()
                r.behaviour = beh[:Ti, i].copy()
            robots.append(r)
        return cls(dt=float(world.dt), steps=int(steps), robots=robots, world_name=world.name)

    @property
    def arrivals(self) -> List[Optional[float]]:
        return [r.arrived_step for r in self.robots]

    @property
    def all_arrived(self) -> bool:
        return all(a is not None for a in self.arrivals)

    @property
    def arrival_spread(self) -> Optional[float]:
        a = self.arrivals
        return max(a) - min(a) if self.all_arrived else None

    @property
    def completion_step(self) -> Optional[float]:
        return max(self.arrivals) if self.all_arrived else None

    def to_json(self, robots: bool = True) -> dict:
        """The episode's JSON object (robots: False leaves the robots' list out)."""
        d = {"dt": self.dt, "steps": self.steps, "arrival_spread": self.arrival_spread,
             "completion_step": self.completion_step, "world": self.world_name,
             "arrived": sum(a is not None for a in self.arrivals),
             "collisions": sum(r.collisions for r in self.robots),
             "robot_contacts": sum(r.robot_contacts for r in self.robots),
             "blocked": sum(r.blocked for r in self.robots)}
        if robots:
            d["robots"] = [r.to_json() for r in self.robots]
        return d

    def dumps(self) -> str:
        """Strict JSON: a non-finite number is null (the text of `to_json()`)."""
        return "".join(self.json_pieces())

    def json_pieces(self, rows: int = 4096) -> Iterator[str]:
        """`dumps()` in pieces, each array of a robot's records `rows` rows at a time:
        a long episode's JSON (8 robots x 1e6 steps: 1.8 GB) is never whole in
        memory, nor its records as Python lists (which took 9 GB)."""
        d = self.to_json(robots=False)
        yield _dump(d)[:-1] + ', "robots": ['
        for k, r in enumerate(self.robots):
            yield ", " * (k > 0) + "{"
            for j, (key, v) in enumerate(r.to_json(arrays=True).items()):
                yield ", " * (j > 0) + json.dumps(key) + ": "
                if isinstance(v, np.ndarray):
                    yield "["
                    for a in range(0, len(v), rows):
                        yield ", " * (a > 0) + _dump(v[a:a + rows].tolist())[1:-1]
                    yield "]"
                else:
                    yield _dump(v)
            yield "}"
        yield "]}"

    def summary(self) -> str:
        """The table `fzc sim` prints."""
        out = [f"{'robot':>5}  {'arrived':>9}  {'collisions':>10}  {'contacts':>8}  "
               f"{'path (m)':>9}  {'final (m)':>9}"]
        for i, r in enumerate(self.robots, 1):
            arr = f"{r.arrived_step:9.2f}" if r.arrived_step is not None else f"{'-':>9}"
            out.append(f"{i:>5}  {arr}  {r.collisions:>10}  {r.robot_contacts:>8}  "
                       f"{r.path_length:>9.1f}  {r.final_distance:>9.1f}")
        n = len(self.robots)
        k = sum(a is not None for a in self.arrivals)
        out.append(f"arrived: {k} of {n}; steps run: {self.steps}; collisions: "
                   f"{sum(r.collisions for r in self.robots)}; robot contacts: "
                   f"{sum(r.robot_contacts for r in self.robots)}"
                   + (f"; guard stops: {b}" if (b := sum(r.blocked for r in self.robots))
                      else ""))
        if self.all_arrived:
            out.append(f"arrival spread: {self.arrival_spread:.2f} steps; completion step: "
                       f"{self.completion_step:.2f}")
        else:
            out.append("arrival spread: - ; completion step: - (not every robot arrived)")
        return "\n".join(out)


class PopulationResult:
    """Arrays (P candidates, n robots) from run_population, for the tuner's objectives."""

    def __init__(self, world, resf, resi, steps):
        self.max_steps = world.max_steps
        self.v0, self.dt = world.robot.speed, world.dt
        self.arrival = resf[:, :, F_ARRIVAL]  # fractional steps, NaN: did not arrive
        self.final_distance = resf[:, :, F_FINAL_DIST]
        self.path_length = resf[:, :, F_PATH]
        self.min_clearance = resf[:, :, F_MIN_CLEAR]
        self.collisions = resi[:, :, I_COLLISIONS]
        self.robot_contacts = resi[:, :, I_CONTACTS]
        self.blocked = resi[:, :, I_BLOCKED]  # steps the guard stopped each robot
        self.robot_steps = resi[:, :, I_STEPS]  # moves each robot made
        self.scans = resi[:, :, I_SCANS]  # scans each robot acted on
        self.steps = steps  # (P,) steps the episode ran
        with np.errstate(invalid="ignore", divide="ignore"):
            self.l7_deviation = resf[:, :, F_L7DEV] / self.scans  # mean |L7 - D_BF|

    def __len__(self):
        return self.steps.shape[0]

    def arrival_filled(self) -> np.ndarray:
        """Arrival times with a value for robots that never arrived (paper-gaps.md):
        the step cap plus the remaining distance at nominal speed."""
        fill = self.max_steps + self.final_distance / (self.v0 * self.dt)
        return np.where(np.isnan(self.arrival), fill, self.arrival)
