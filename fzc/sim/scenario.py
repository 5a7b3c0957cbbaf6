"""Running episodes: the three controllers bound into the compiled episode,
one episode with records (`run_episode`), or a population of parameter
vectors in one call (`run_population`, the tuner's entry point).

`Controllers` checks the kernels' interfaces (names and order of inputs and
outputs) and writes the bound copy of fzc/sim/episode.py (see its docstring)
through the kernel cache, so it is compiled once per rule structure and
machine and loaded from the cache afterwards.
"""

from __future__ import annotations

import hashlib
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Optional

import numpy as np

from ..errors import Diagnostic, FzError
from .arrays import Opts

AVOID_IO = (tuple(f"L{i}" for i in range(1, 8)), ("theta",))
SELECT_IO = (("theta_tgt",) + tuple(f"L{i}" for i in range(1, 8)) + ("d_tgt",), ("behaviour",))
FLC2_IO = (("D1", "Dn", "v1", "vn", "dD"), ("alpha1", "alphan"))
FILES = ("flc1_avoid.fz", "flc1_select.fz", "flc2.fz")
ROLES = ("avoid", "select", "flc2")
SWITCHES = {"fuzzy": 0, "handcoded": 1, "avoid": 2, "seek": 3}
_SIM_MODULES = ("episode", "steps", "lidar", "robots", "coordinator", "baseline", "approach")
_BIND_START = "# -- bindings: scenario.py replaces this block in the generated copy --"
_BIND_END = "# -- end of bindings --"


@dataclass(frozen=True)
class Options:
    """How an episode runs (the paper's choices are the defaults).

    switch: "fuzzy" (FLC1's behaviour selector), "handcoded" (Fig 8's
    baseline), "avoid" (the avoidance controller alone: phase 1) or "seek".
    coordination: FLC2 on. theta_max_adj (deg) and adj_sign: eqs 4-5.
    switch_dist (m): the hand-coded switch's threshold. stop_on_clearance:
    end the episode when a robot's min(L) - radius <= this (phase 1: 0.1).
    d_bf: accumulate |L_last - d_bf| per scan (phase 1's f1; None: off).
    escape_after (steps; 0, the paper's, is off): with the fuzzy selector, a robot
    that has not come escape_margin (m) nearer the target than its nearest so far
    for this many steps swaps the side its avoidance controller keeps the
    boundary on, as the hand-coded switch's mirrored avoidance does. It breaks
    the seek-avoid cycles that trap robots in pockets (docs/tuning.md, "Escaping
    the seek-avoid cycles"). A robot that avoided all the stall's last half,
    its target behind it and the scan clear on the target's side, turns back to
    the target instead (docs/worlds.md, "Behaviour").
    give_way (m; 0, the paper's, is off): a robot with another robot's centre
    within this distance and within give_way_angle (deg) of its heading moves
    at 0.5 v0 (the slowest FLC2 asks for) in that step, whatever its speed
    would be; the poses are the step's start. Meant with `[lidar] see_robots =
    false`, the robots keeping their distance by speed instead of steering
    round each other (docs/tuning.md, "Teammates in the scan").
    slow_within (m; 0, the paper's, is off): a robot that avoids with anything within
    this distance in its three middle lidar sectors moves at no more than v0, the
    speed the avoidance controller and the selector train at (phases 1 and 2 run
    without FLC2), however fast FLC2 asks it to go (docs/tuning.md, "Avoiding at the
    speed FLC1 learnt at").
    seek_clear (m; 0, the paper's, is off): with the fuzzy selector, a robot the
    selector sends to avoid seeks instead while its way to its seek point is clear:
    the lidar sector that holds the point's bearing reads the point's distance or
    more (nothing at all for a point beyond the lidar's range), and the sectors
    either side of it read at least this much. It leaves an obstacle's boundary once
    the obstacle is no longer in the way, as a Bug algorithm does, where the trained
    selector, which reads "very near" out to some 25 m, would follow it on round
    (docs/tuning.md, "Leaving the boundary when the way is clear").
    seek_ahead (m; 0 is off: to the point or the lidar's range): with seek_clear, the
    sector that holds the seek point's bearing need read no more than this, so a robot
    leaves the boundary once nothing lies within seek_ahead toward its point, however
    cluttered the map is beyond. In clutter some obstacle nearly always lies within
    the lidar's 80 m range toward a far target, so without it seek_clear seldom fires
    there, and a robot can go round a small obstacle again and again (docs/tuning.md,
    "Looking only so far ahead").
    guard (m; 0, the paper's, is off): a move that would end within this distance of
    an obstacle or wall, nearer than the robot is now, is not made; the robot turns
    in place at its most, to the side its controller asked for (the side with more
    room when it asked for no turn), until the move is free, as a bumper or a laser
    scanner's protective field stops a real one. It reads the world's geometry at
    the move's end, not the 7-sector scan, and no lidar noise reaches it. With
    guard >= 0.5 m and a step of at most 0.75 m (1.5 v0 dt) a robot that starts that
    clear never touches a fixed obstacle, between poses either (docs/worlds.md,
    "Stopping short of obstacles"). The steps it stops a robot are counted
    (`blocked`).
    guard_robots (off in this dataclass and in the paper's stack, on in fzc's; needs
    guard): the guard stops a move for robots too, in two ways.
      - Right of way: a move that would end within guard of another robot, nearer
        than the mover is now, for a robot the mover's lidar shows (`[lidar]
        see_robots`, and not one waiting on its hold point, which the others' scans
        leave out) that is nearer the target than the mover (by D_i, the index
        breaking ties: two never stop for each other), and not while the mover is in
        its lane (`approach = "lanes"`), where the rendezvous times the team.
      - The bumper: a move that would end within a robot's diameter of ANY active
        robot, nearer than now, seen or not, ahead or behind, in its lane or not
        (checked where the move crosses the arrival circle when it does), so that no
        two robots ever overlap, as a real one's bumper stops it.
    With it, lane_hold's robots go round the hold circle half a radius further out
    (so they pass the waiting robots with room rather than exactly touching), and a
    robot in its lane whose last move the guard stopped may move whichever way it
    faces (no further than its hold point), to get round what stopped it. It reads
    the other robots' poses at the step's start, as the scan does (those that moved
    before it in the step, at their new ones). See docs/tuning.md, "Stopping short
    of robots".
    """

    switch: str = "fuzzy"
    coordination: bool = True
    theta_max_adj: float = 30.0
    adj_sign: int = 1
    switch_dist: float = 20.0
    stop_on_clearance: Optional[float] = None
    d_bf: Optional[float] = None
    escape_after: int = 0
    escape_margin: float = 1.0
    give_way: float = 0.0
    give_way_angle: float = 60.0
    slow_within: float = 0.0
    seek_clear: float = 0.0
    seek_ahead: float = 0.0
    guard: float = 0.0
    guard_robots: bool = False

    def numbers(self, avoid_scale: float) -> Opts:
        if self.switch not in SWITCHES:
            raise FzError(f"switch is one of {', '.join(SWITCHES)}, not {self.switch!r}")
        if self.adj_sign not in (1, -1):
            raise FzError(f"adj_sign is 1 or -1, not {self.adj_sign!r}")
        from .world_check import MAX_STEPS

        if (int(self.escape_after) != self.escape_after
                or not 0 <= self.escape_after <= MAX_STEPS):
            raise FzError(f"escape_after is a whole number of steps in [0, {MAX_STEPS}] "
                          f"(0: off), not {self.escape_after!r}")
        if not self.escape_margin >= 0:
            raise FzError(f"escape_margin is a distance >= 0, not {self.escape_margin!r}")
        if not self.give_way >= 0:
            raise FzError(f"give_way is a distance >= 0 (0: off), not {self.give_way!r}")
        if not 0 < self.give_way_angle <= 180:
            raise FzError(f"give_way_angle is in (0, 180] degrees, not {self.give_way_angle!r}")
        if not self.slow_within >= 0:
            raise FzError(f"slow_within is a distance >= 0 (0: off), not {self.slow_within!r}")
        if not self.seek_clear >= 0:
            raise FzError(f"seek_clear is a distance >= 0 (0: off), not {self.seek_clear!r}")
        if not self.seek_ahead >= 0:
            raise FzError(f"seek_ahead is a distance >= 0 (0: off), not {self.seek_ahead!r}")
        if self.seek_ahead and not self.seek_clear > 0:
            raise FzError("seek_ahead needs seek_clear > 0 (it caps how far ahead "
                          "seek_clear reads the way)")
        if not self.guard >= 0:
            raise FzError(f"guard is a distance >= 0 (0: off), not {self.guard!r}")
        if self.guard_robots not in (True, False):
            raise FzError(f"guard_robots is true or false, not {self.guard_robots!r}")
        if self.guard_robots and not self.guard > 0:
            raise FzError("guard_robots needs a guard distance > 0 (it stops moves for "
                          "robots as the guard does for obstacles)")
        nan = math.nan
        return Opts(switch=SWITCHES[self.switch], coordination=bool(self.coordination),
                    theta_max_adj=math.radians(self.theta_max_adj),
                    adj_sign=float(self.adj_sign), switch_dist=float(self.switch_dist),
                    stop_clear=nan if self.stop_on_clearance is None
                    else float(self.stop_on_clearance),
                    d_bf=nan if self.d_bf is None else float(self.d_bf),
                    avoid_scale=float(avoid_scale), escape_after=int(self.escape_after),
                    escape_margin=float(self.escape_margin),
                    give_way=float(self.give_way),
                    give_way_angle=math.radians(self.give_way_angle),
                    slow_within=float(self.slow_within), seek_clear=float(self.seek_clear),
                    seek_ahead=float(self.seek_ahead),
                    guard=float(self.guard), guard_robots=bool(self.guard_robots))


def _sim_hash() -> str:
    import numba

    h = hashlib.sha256(numba.__version__.encode())
    here = Path(__file__).parent
    for m in _SIM_MODULES:
        h.update((here / f"{m}.py").read_bytes())
    return h.hexdigest()[:16]


def _module_of(k):
    name = k.evaluate_into_nb.py_func.__module__
    return name, sys.modules[name]


class Controllers:
    """The three kernels (avoid, select, flc2) bound into the compiled episode.

    avoid_unit: the unit of the avoidance controller's output ("deg" or "rad").
    """

    def __init__(self, avoid, select, flc2, avoid_unit: str = "deg", names=("", "", "")):
        self.kernels = (avoid, select, flc2)
        for k, io, role, where in zip(self.kernels, (AVOID_IO, SELECT_IO, FLC2_IO), ROLES, names):
            label = where or role
            if np.dtype(getattr(k, "dtype", None) or "float64") != np.float64:
                raise FzError(f"{label}: the simulator needs float64 kernels")
            if not hasattr(k, "evaluate_into_nb") or not hasattr(_module_of(k)[1], "call_nb"):
                raise FzError(f"{label}: the simulator needs a compiled (numba) kernel")
            if tuple(k.inputs) != io[0] or tuple(k.outputs) != io[1]:
                raise FzError(Diagnostic(
                    f"system {k.system}: the simulator's {role} controller takes inputs "
                    f"{', '.join(io[0])} and gives {', '.join(io[1])} (in this order); this "
                    f"one takes {', '.join(k.inputs)} and gives {', '.join(k.outputs)}",
                    where or "<controllers>"))
        if avoid_unit not in ("deg", "rad"):
            raise FzError(f"the avoidance controller's output unit is deg or rad, "
                          f"not {avoid_unit!r}")
        self.avoid_scale = math.pi / 180.0 if avoid_unit == "deg" else 1.0
        self.episode = self._bind()

    @classmethod
    def from_dir(cls, rules_dir) -> "Controllers":
        """flc1_avoid.fz, flc1_select.fz and flc2.fz of a folder, compiled."""
        from ..module import load

        d = Path(rules_dir)
        mods = [load(d / f) for f in FILES]
        systems = [role_system(m, role) for m, role in zip(mods, ROLES)]
        ks = [m.compile(s.name) for m, s in zip(mods, systems)]
        unit = avoid_unit(mods[0], systems[0])
        return cls(*ks, avoid_unit=unit, names=tuple(str(d / f) for f in FILES))

    def _bind(self):
        from ..compile.kernel import load_source
        from . import episode

        template = Path(episode.__file__).read_text(encoding="utf-8")
        a, b = template.index(_BIND_START), template.index(_BIND_END) + len(_BIND_END)
        lines = [f"# generated by fzc.sim.scenario from fzc/sim/episode.py; sim {_sim_hash()}",
                 "import sys as _sys"]
        for role, k in zip(ROLES, self.kernels):
            name, _ = _module_of(k)
            lines += [f"_{role} = _sys.modules[{name!r}]",
                      f"{role}_call = _{role}.call_nb",
                      f"{role}_prep = _{role}.prep_nb",
                      f"{role.upper()}_W = {int(k.workspace_size)}"]
            for what in ("OUT", "AUX"):  # held outputs (hold: yes); none: empty
                idx = [int(v) for v in getattr(_module_of(k)[1], f"HOLD_{what}", ())]
                lines.append(f"{role.upper()}_HOLD_{what} = np.array({idx!r}, dtype=np.int64)")
        return load_source(template[:a] + "\n".join(lines) + template[b:])


SELECT_CLASSES = ("avoid", "seek")  # the episode reads the selector's class index: 0, 1


def role_system(mod, role: str, name: Optional[str] = None):
    """The system of module `mod` that plays the simulator's `role` (avoid, select,
    flc2): the named one, the file's only one, or the only one whose inputs and
    outputs fit; an FzError at the file's line where it does not fit, or, for the
    selector, where its output's classes are not `avoid | seek` in this order (the
    episode reads the class index: a file declaring `seek | avoid` would swap the
    behaviours without a word)."""
    io = dict(zip(ROLES, (AVOID_IO, SELECT_IO, FLC2_IO)))[role]

    def fits(s):
        return (tuple(s.input_names), tuple(s.output_names)) == io

    if name is not None or len(mod.systems) <= 1:
        s = mod.system(name)
    else:
        ok = [s for s in mod.systems if fits(s)]
        if len(ok) != 1:
            second = mod.systems[1]
            raise mod._smap.error(
                f"this file has {len(mod.systems)} systems "
                f"({', '.join(x.name for x in mod.systems)}) and {len(ok) or 'none'} of them "
                f"fit{'s' if len(ok) == 1 else ''} the simulator's {role} controller (inputs "
                f"{', '.join(io[0])}; outputs {', '.join(io[1])}): keep one in the file",
                second.name_span or second.span)
        s = ok[0]
    if not fits(s):
        raise mod._smap.error(
            f"system {s.name}: the simulator's {role} controller takes inputs "
            f"{', '.join(io[0])} and gives {', '.join(io[1])} (in this order); this one "
            f"takes {', '.join(s.input_names) or 'none'} and gives "
            f"{', '.join(s.output_names) or 'none'}", s.name_span or s.span)
    if role == "select":
        out = s.outputs[0]
        if tuple(out.classes) != SELECT_CLASSES:
            got = (" | ".join(out.classes) if out.classes else
                   "a number" + (f" in [{out.range.lo.value:g}, {out.range.hi.value:g}]"
                                 if out.range is not None else ""))
            raise mod._smap.error(
                f"output {out.name}: the simulator's selector gives the classes "
                f"{' | '.join(SELECT_CLASSES)}, in this order; this one gives {got}",
                out.span, hint=f"declare `output {out.name}: {' | '.join(SELECT_CLASSES)}`")
    return s


def avoid_unit(mod, system) -> str:
    """The unit of the avoidance system's output ("deg" when it names none); an FzError
    at the unit in the file when it is neither deg nor rad."""
    out = system.outputs[0]  # the avoidance system's, of a file that may hold more
    unit = out.unit or "deg"
    if unit not in ("deg", "rad"):
        raise FzError(_unit_diag(mod, out, f"the avoidance controller's output unit is deg "
                                           f"or rad, not {unit!r}"))
    return unit


def _unit_diag(mod, out, message: str) -> Diagnostic:
    """A diagnostic at the unit of an output declaration (else at the declaration)."""
    import re

    sp = out.span
    if sp is None:
        return Diagnostic(message, mod.path)
    end = mod.text.find("\n", sp.start)
    decl = mod.text[sp.start:end if end >= 0 else len(mod.text)]
    m = re.search(rf"\]\s*({re.escape(out.unit)})\b", decl)
    if not m:
        return mod._smap.diag(message, sp, width=1)
    return mod._smap.diag(message, line=sp.line, col=sp.col + m.start(1),
                          width=len(out.unit))


def _available_memory() -> Optional[int]:
    """Bytes of memory free for a new allocation (Linux's MemAvailable), or None."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _records(P: int, T: int, n: int, S: int, record: bool, world=None):
    """The episode's records (poses, scans, speeds, behaviours), sized for the step cap:
    refused with an error at [world] max_steps where they would not fit in memory."""
    T1, T0 = (T + 1, T) if record else (0, 0)
    need = 8 * P * (T1 * n * 3 + T0 * n * (S + 2))
    free = _available_memory() if record else None
    if free is not None and need > free:
        _too_big(world, need, free)
    try:
        return (np.full((P, T1, n, 3), np.nan), np.full((P, T0, n, S), np.nan),
                np.full((P, T0, n), np.nan), np.full((P, T0, n), -1, dtype=np.int64))
    except MemoryError:
        _too_big(world, need, None)


def _too_big(world, need: int, free: Optional[int]):
    from .toml_lines import TomlLines

    text = getattr(world, "text", None)
    line = (TomlLines(text).key("world", 0, "max_steps") if text else 0) or 0
    have = f", and {free / 2**30:.3g} GiB are free" if free is not None else ""
    raise FzError(Diagnostic(
        f"[world] max_steps: recording the episode ({world.n_robots} robots, up to "
        f"{world.max_steps} steps) needs {need / 2**30:.3g} GiB of memory{have}",
        getattr(world, "path", None), line,
        hint="fewer max_steps, or run it without --json and --plot (nothing recorded)"))


def _run(world, ctl: Controllers, ThA, ThS, Th2, options: Optional[Options], record: bool):
    from .steps import N_F, N_I

    ep = ctl.episode
    if world.lidar.sectors != len(AVOID_IO[0]):
        from .toml_lines import TomlLines

        line = TomlLines(world.text).key("lidar", 0, "sectors") if world.text else 0
        raise FzError(Diagnostic(f"[lidar] sectors: the controllers read {len(AVOID_IO[0])} "
                                 f"sectors (L1..L7), the world has {world.lidar.sectors}",
                                 world.path, line))
    w = world.arrays
    o = (options or Options()).numbers(ctl.avoid_scale)
    P, n = ThA.shape[0], world.n_robots
    resf = np.zeros((P, n, N_F))
    resi = np.zeros((P, n, N_I), dtype=np.int64)
    steps = np.zeros(P, dtype=np.int64)
    rec = _records(P, world.max_steps, n, world.lidar.sectors, record, world)
    per = (ThA, ThS, Th2, resf, resi, steps, *rec)
    if P == 1:
        ep.serial(w, o, *per)
    else:
        _in_threads(ep.serial, P, (w, o), per)
    return resf, resi, steps, rec


def _in_threads(fn, P: int, fixed: tuple, per: tuple) -> None:
    """fn(*fixed, *(a[p:p + 1] for a in per)) for p in 0..P-1, on numba's number of
    threads (`numba.set_num_threads`, `fzc tune --workers`): the calling thread and
    the others take the next candidate as they finish one (episodes differ in
    length). fn releases the GIL; each candidate writes only its own rows, so the
    results are bitwise the same on one thread or many. An error, or a Ctrl-C in the
    calling thread, stops the others after the candidate each is running."""
    import itertools
    import threading

    import numba

    nxt = itertools.count()
    take = threading.Lock()
    stop = threading.Event()
    errors: list = []

    def work():
        while not stop.is_set():
            with take:
                p = next(nxt)
            if p >= P:
                return
            try:
                fn(*fixed, *(a[p:p + 1] for a in per))
            except Exception as e:  # raised again in the calling thread
                errors.append(e)
                stop.set()

    others = [threading.Thread(target=work, name=f"fzc-episode-{k}", daemon=True)
              for k in range(min(P, numba.get_num_threads()) - 1)]
    for t in others:
        t.start()
    try:
        work()
    except BaseException:  # a Ctrl-C: the others stop after their candidates too
        stop.set()
        raise
    finally:
        for t in others:
            t.join()
    if errors:
        raise errors[0]


def _stack(theta, P, k, role):
    """theta (n,) or (P, n) as a fresh, writable, C-ordered (P, n) float64 array (one
    array type for every call, so the compiled code is never specialised twice)."""
    a = np.asarray(theta, dtype=float)
    n = len(k.param_names)
    if a.shape not in ((n,), (P, n)):
        raise FzError(f"{role}: expected {n} parameters (or ({P}, {n})), got shape {a.shape}")
    return np.array(np.broadcast_to(a, (P, n)), dtype=np.float64, order="C", copy=True)


def run_population(world, controllers: Controllers, thetas, which: str,
                   options: Optional[Options] = None, fixed: Optional[Mapping] = None):
    """Evaluate P parameter vectors of one controller (`which`: "avoid",
    "select" or "flc2"), thetas (P, n_params), each in a full episode; the other
    two controllers keep `fixed[role]` (default: their kernels' theta). Returns
    a `PopulationResult`. Candidates run in parallel; the results are bitwise
    the same whatever the number of threads."""
    from .results import PopulationResult

    if which not in ROLES:
        raise FzError(f"which is one of {', '.join(ROLES)}, not {which!r}")
    fixed = dict(fixed or {})
    i = ROLES.index(which)
    k = controllers.kernels[i]
    Th = np.asarray(thetas, dtype=float)
    if Th.ndim != 2 or Th.shape[1] != len(k.param_names):
        raise FzError(f"{which}: expected a (P, {len(k.param_names)}) array of parameter "
                      f"vectors, got shape {Th.shape}")
    P = Th.shape[0]
    all_th = [_stack(Th if j == i else fixed.get(r, kj.theta), P, kj, r)
              for j, (r, kj) in enumerate(zip(ROLES, controllers.kernels))]
    resf, resi, steps, _ = _run(world, controllers, *all_th, options, record=False)
    return PopulationResult(world, resf, resi, steps)


def run_episode(world, controllers: Controllers, options: Optional[Options] = None,
                thetas: Optional[Mapping] = None, record: bool = True):
    """One episode (the controllers' own parameters unless `thetas[role]` says
    otherwise), with trajectories, scans, speeds and behaviours when `record`.
    The same episode code as run_population, on this thread (episode.serial):
    its results equal a population entry's bit for bit."""
    from .results import EpisodeResult

    thetas = dict(thetas or {})
    th = [_stack(thetas.get(r, k.theta), 1, k, r) for r, k in zip(ROLES, controllers.kernels)]
    resf, resi, steps, rec = _run(world, controllers, *th, options, record)
    return EpisodeResult.of(world, resf[0], resi[0], int(steps[0]),
                            tuple(a[0] for a in rec) if record else None)
