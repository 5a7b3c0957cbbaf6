"""The three training phases of paper section IV as problems for the tuner.

A `Problem` maps a population of tunable vectors (P, n) to objectives
(P, 2), minimised, with ONE call per training world to the simulator's
compiled population evaluation (`fzc.sim.run_population`):

- `avoid` (eqs 19-20): the avoidance controller alone (switch "avoid", no
  FLC2), the episode ending when min(L) - radius <= D_min = 0.1 m or at the
  step cap; f1 = mean |L7 - D_BF| over the scans (D_BF = 10 m), f2 = 1/T_total.
- `select` (eqs 21-22): the behaviour selector, the avoidance controller
  fixed, no FLC2; f3 = N_c + P, f4 = L + P with P = 1000 D_final when the
  robot ends farther than D_miss from the target (0 when it arrived).
- `coordinate` (eq 23): FLC2 over the world's team (FLC1 fixed);
  f5 = T_n - T_1, f6 = (T_1 + T_n) / 2 over every robot's arrival time, a
  robot that never arrives counting as the step cap plus its remaining
  distance over v0 dt (`PopulationResult.arrival_filled`).

With more than one robot in phases `avoid` and `select`, each robot's value
is computed as above and the objectives are their means (with one robot,
the paper's definitions exactly).

A phase may be scored over several worlds (`worlds`, in order): each world
gets its own population call and its own objectives, exactly as above (the
penalty of `select` with that world's D_miss, per world), and a candidate's
objectives are their mean over the worlds (`aggregate="mean"`) or their
worst, objective by objective (`aggregate="max"`). With one world both are
that world's objectives, and the problem (and its key) is the single-world
one.

The tunable vector is the tuned system's tunable parameters in
`module.parameters(system)` order (the order of `SetLayout` indices); it is
mapped into the kernel's full theta (`kernel.param_names` order), fixed
parameters keeping their file values.

A `ProblemSpec` holds only texts (rule files, worlds) and names, so it can be
pickled to dask workers, each of which builds (and caches) its own compiled
`Problem` from it; its `key` is the hash of everything that defines the
problem, used for caching and for the checkpoint's fingerprint.
"""

from __future__ import annotations

import hashlib
import math
import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Dict, Optional, Sequence, Tuple, Union

import numpy as np

from ..errors import Diagnostic, FzError
from ..params import ordered_groups

D_MIN = 0.1  # m: the clearance that ends a phase-1 episode (eq 19)
D_BF = 10.0  # m: the phase-1 follow distance (paper-gaps.md)
PENALTY = 1000.0  # eq 22
AGGREGATES = ("mean", "max")  # how a candidate's per-world objectives combine
SNAP = 1e-12  # relative: a written value this near the file's own is the file's (values)


@dataclass(frozen=True)
class Phase:
    name: str
    role: str  # the simulator's controller being tuned: avoid | select | flc2
    world: str  # default world file (worlds/...)
    objectives: Tuple[str, str]
    weights: Tuple[float, float]  # eq 24
    iters: int  # default iterations (paper-gaps.md)
    what: str

    def options(self):
        from ..sim.scenario import Options

        if self.name == "avoid":
            return Options(switch="avoid", coordination=False, stop_on_clearance=D_MIN, d_bf=D_BF)
        if self.name == "select":
            return Options(switch="fuzzy", coordination=False)
        return Options(switch="fuzzy", coordination=True)


PHASES: Dict[str, Phase] = {
    "avoid": Phase("avoid", "avoid", "phase1.toml", ("f1", "f2"), (0.1, 10.0), 200,
                   "the obstacle avoidance controller (FLC1-AC)"),
    "select": Phase("select", "select", "phase2.toml", ("f3", "f4"), (10.0, 0.1), 200,
                    "the behaviour selector (FLC1-BS)"),
    "coordinate": Phase("coordinate", "flc2", "phase3.toml", ("f5", "f6"), (10.0, 0.1), 100,
                        "the arrival-time coordinator (FLC2)"),
}


# episode options a phase may train with (`fzc tune --give-way M --escape-after N`): each
# (the Options field, the phases it means something in)
EPISODE_OPTIONS = {"give_way": ("select", "coordinate"),
                   "escape_after": ("select", "coordinate"),
                   "slow_within": ("coordinate",),  # FLC2 off (phase select): always v0
                   "seek_clear": ("select", "coordinate"),
                   "seek_ahead": ("select", "coordinate"),  # with seek_clear
                   "guard": ("select", "coordinate"),  # phase avoid ends at D_min instead
                   # a choice, not a limit of the episode: the robot guard trains with
                   # FLC2, the team's phase; phase select (several robots or one) trains
                   # with the obstacle guard alone
                   "guard_robots": ("coordinate",)}


def episode_options(phase_name: str, opts: Dict) -> Tuple[Tuple[str, float], ...]:
    """The episode options of a phase as sorted (name, value) pairs, those at their
    default (0: off) left out; checked as `Options` checks them."""
    from ..sim.scenario import Options

    out = []
    for name in sorted(opts):
        if name not in EPISODE_OPTIONS:
            raise FzError(f"unknown episode option {name!r} (one of "
                          f"{', '.join(EPISODE_OPTIONS)})")
        value = opts[name]
        if value == getattr(Options(), name):
            continue
        flag = "--" + name.replace("_", "-")
        if phase_name not in EPISODE_OPTIONS[name]:
            goes = EPISODE_OPTIONS[name]
            goes = f"phase{'s' * (len(goes) > 1)} {' and '.join(goes)}"
            if name == "guard_robots" and phase_name == "select":
                raise FzError(f"{flag} is not taken in phase select: fzc tune trains the "
                              "guard for robots with FLC2 only, and phase select trains the "
                              "behaviour selector with the guard for obstacles alone "
                              f"(--guard), on a world of one robot or several: it goes with "
                              f"{goes}")
            why = ("the avoidance controller runs alone there" if phase_name == "avoid"
                   else "FLC2 is off there: every robot moves at v0")
            raise FzError(f"{flag} means nothing in phase {phase_name} ({why}): it goes "
                          f"with {goes}")
        out.append((name, value))
    Options(**dict(out)).numbers(1.0)  # its own checks (ranges)
    return tuple(out)


def phase(name: str) -> Phase:
    try:
        return PHASES[name]
    except KeyError:
        raise FzError(f"--phase is one of {', '.join(PHASES)}, not {name!r}") from None


# ---------------------------------------------------------------- objectives
# Each takes a PopulationResult (or anything with its arrays) and gives (P, 2).


def avoid_objectives(res) -> np.ndarray:
    """f1 = mean |L7 - D_BF| per scan, f2 = 1 / T_total (eq 20)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        f1 = np.mean(np.asarray(res.l7_deviation, dtype=float), axis=1)
        f2 = 1.0 / np.asarray(res.steps, dtype=float)
    return np.column_stack([f1, f2])


def penalty(final_distance, arrival, d_miss: float) -> np.ndarray:
    """Eq 22: 1000 D_final when the robot ends farther than D_miss, else 0 (a robot
    that arrived ends on the D_miss circle: no penalty, whatever the rounding)."""
    d = np.asarray(final_distance, dtype=float)
    arrived = ~np.isnan(np.asarray(arrival, dtype=float))
    return np.where(arrived | (d <= d_miss), 0.0, PENALTY * d)


def select_objectives(res, d_miss: float) -> np.ndarray:
    """f3 = N_c + P, f4 = L + P (eqs 21-22), means over robots."""
    P = penalty(res.final_distance, res.arrival, d_miss)
    f3 = np.mean(np.asarray(res.collisions, dtype=float) + P, axis=1)
    f4 = np.mean(np.asarray(res.path_length, dtype=float) + P, axis=1)
    return np.column_stack([f3, f4])


def coordinate_objectives(res) -> np.ndarray:
    """f5 = T_n - T_1, f6 = (T_1 + T_n) / 2 (eq 23) over filled arrival times."""
    A = np.asarray(res.arrival_filled(), dtype=float)
    t1, tn = A.min(axis=1), A.max(axis=1)
    return np.column_stack([tn - t1, (t1 + tn) / 2.0])


# ---------------------------------------------------------------- the spec


@dataclass(frozen=True)
class Source:
    """A text and the name it is reported under (a path as given, never resolved)."""

    path: str
    text: str

    @classmethod
    def read(cls, path, what: str) -> "Source":
        from ..cliutil import read_text

        p = Path(path)
        if not p.exists():
            raise FzError(Diagnostic(f"{what} not found", str(path)))
        if p.is_dir():
            raise FzError(Diagnostic(f"{what} is a folder, not a file", str(path)))
        if what == "world file":
            try:
                return cls(str(path), p.read_bytes().decode("utf-8"))
            except UnicodeDecodeError as e:
                raise FzError(Diagnostic(f"not UTF-8 text (byte {e.start})", str(path)))
            except OSError as e:
                raise FzError(Diagnostic(f"cannot read: {e.strerror or e}", str(path)))
        return cls(str(path), read_text(str(path)))


def aggregate(F, how: str = "mean") -> np.ndarray:
    """Per-world objectives (W, P, k) as one (P, k): their mean over the worlds, or
    their maximum (the worst world, objective by objective). A non-finite value in
    any world leaves the candidate's objective non-finite (inf or nan)."""
    F = np.asarray(F, dtype=float)
    if how == "mean":
        # summed world by world in order: a candidate's value depends on its own rows
        # only, never on the population (or chunk) it was evaluated in
        s = F[0].copy()
        with np.errstate(invalid="ignore", over="ignore"):
            for Fw in F[1:]:
                s += Fw
            return s / F.shape[0]
    if how == "max":
        # np.max propagates nan, so a failed world is never hidden by a worse one
        return np.max(F, axis=0)
    raise FzError(f"--aggregate is one of {', '.join(AGGREGATES)}, not {how!r}")


def _world_list(world_file) -> list:
    if isinstance(world_file, (str, bytes, Path)) or hasattr(world_file, "__fspath__"):
        return [world_file]
    return list(world_file)


@dataclass(frozen=True)
class ProblemSpec:
    """Everything that defines a phase's problem, as texts (picklable, hashable).

    worlds: the training worlds, in order (one or more); `world` is the first.
    aggregate: how the per-world objectives combine ("mean" or "max").
    episode: episode options the phase's own `Options` take on top, as sorted
    (name, value) pairs of `EPISODE_OPTIONS` (`fzc tune --give-way`, `--escape-after`):
    the tuned controllers then learn with robots that give way or escape.
    """

    phase: str
    tuned: Source  # the rule file being tuned
    fixed: Tuple[Tuple[str, Source], ...]  # (role, source) of the two fixed controllers
    worlds: Tuple[Source, ...]
    system: Optional[str] = None  # the tuned system (None: the file's only, or the one that fits)
    aggregate: str = "mean"
    episode: Tuple[Tuple[str, float], ...] = ()

    def __post_init__(self):
        w = self.worlds
        if isinstance(w, Source):  # a single world, as before
            object.__setattr__(self, "worlds", (w,))
        else:
            object.__setattr__(self, "worlds", tuple(w))
        if not self.worlds:
            raise FzError("a phase needs at least one world")
        if self.aggregate not in AGGREGATES:
            raise FzError(f"--aggregate is one of {', '.join(AGGREGATES)}, not "
                          f"{self.aggregate!r}")
        object.__setattr__(self, "episode", episode_options(self.phase, dict(self.episode)))

    @property
    def world(self) -> Source:
        """The first (with one world: the only) training world."""
        return self.worlds[0]

    @classmethod
    def from_files(cls, phase_name: str, rules_file,
                   world_file: Union[str, Path, Sequence[Union[str, Path]]], rules_dir,
                   system: Optional[str] = None, aggregate: str = "mean",
                   episode=()) -> "ProblemSpec":
        """world_file: one world file or a sequence of them (scored together)."""
        from ..sim.scenario import FILES, ROLES

        ph = phase(phase_name)
        if aggregate not in AGGREGATES:
            raise FzError(f"--aggregate is one of {', '.join(AGGREGATES)}, not {aggregate!r}")
        tuned = Source.read(rules_file, "rule file")
        files = _world_list(world_file)
        if not files:
            raise FzError(f"phase {ph.name} needs at least one world")
        worlds = tuple(Source.read(w, "world file") for w in files)
        fixed = []
        for role, f in zip(ROLES, FILES):
            if role == ph.role:
                continue
            p = Path(rules_dir) / f
            if not p.is_file():
                raise FzError(Diagnostic(
                    f"the fixed {role} controller {f} is not in this folder (--rules DIR needs "
                    f"{', '.join(FILES)})", str(rules_dir)))
            fixed.append((role, Source.read(p, "rule file")))
        return cls(ph.name, tuned, tuple(fixed), worlds, system, aggregate,
                   tuple(dict(episode).items()))

    @property
    def key(self) -> str:
        """Hash of the phase, the texts and the system (paths left out: a moved folder
        is the same problem). Several worlds enter in order with the aggregate; one
        world gives the key it always had (mean and max of one world are the same)."""
        h = hashlib.sha256()
        parts = {"phase": self.phase, "system": self.system, "tuned": self.tuned.text,
                 "fixed": [[r, s.text] for r, s in self.fixed],
                 "d_min": D_MIN, "d_bf": D_BF, "penalty": PENALTY}
        if len(self.worlds) == 1:
            parts["world"] = self.worlds[0].text
        else:
            parts["worlds"] = [w.text for w in self.worlds]
            parts["aggregate"] = self.aggregate
        if self.episode:  # a run without them keeps the key it always had
            parts["episode"] = dict(self.episode)
        h.update(json.dumps(parts, sort_keys=True).encode("utf-8"))
        return h.hexdigest()

    def build(self) -> "Problem":
        return Problem(self)


def problem(phase_name: str, rules_file, worlds, rules_dir, system: Optional[str] = None,
            aggregate: str = "mean") -> "Problem":
    """The compiled problem of a phase: `ProblemSpec.from_files(...).build()`; worlds is
    one world file or a sequence of them."""
    return ProblemSpec.from_files(phase_name, rules_file, worlds, rules_dir, system,
                                  aggregate).build()


# ---------------------------------------------------------------- the problem


def _system_line(module, system) -> Diagnostic:
    sp = system.name_span or system.span
    line = sp.line if sp is not None else 0
    col = sp.col if sp is not None else 0
    return module._smap.diag("", line=line, col=col) if line else Diagnostic("", module.path)


def _diag(module, system, message: str, hint: Optional[str] = None) -> Diagnostic:
    base = _system_line(module, system)
    return Diagnostic(message, base.path, base.line, base.col, hint=hint,
                      source_line=base.source_line, width=len(system.name))


def _io(system) -> Tuple[Tuple[str, ...], Tuple[str, ...]]:
    return tuple(system.input_names), tuple(system.output_names)


def _default_system(module, ph: Phase) -> Optional[str]:
    """The name of the system tuned without --system, None where there is none."""
    try:
        return _pick_system(module, ph, None).name
    except FzError:
        return None


def _pick_system(module, ph: Phase, name: Optional[str]):
    from ..sim.scenario import AVOID_IO, FLC2_IO, ROLES, SELECT_IO

    want = dict(zip(ROLES, (AVOID_IO, SELECT_IO, FLC2_IO)))[ph.role]
    if name is not None or len(module.systems) <= 1:
        s = module.system(name)  # the named one, or the only one (none: said at line 1)
    else:
        fits = [s for s in module.systems if _io(s) == want]
        if len(fits) == 1:
            s = fits[0]
        else:
            names = ", ".join(x.name for x in (fits or module.systems))
            n = len(module.systems)
            if fits:
                what = f"{len(fits)} of this file's {n} systems fit it ({names}): name one"
                hint = f"pick one with --system NAME, e.g. --system {fits[0].name}"
            else:
                what = f"none of this file's {n} systems ({names}) fits it"
                other = [h.replace("this system", f"system {x.name}") for x in module.systems
                         for h in [_hint_for(_io(x))] if h]
                hint = ("; ".join(other) if other
                        else "--system NAME says what a system takes and gives")
            raise FzError(_diag(module, (fits or module.systems)[-1],
                                f"phase {ph.name} tunes {ph.what}: {what}", hint=hint))
    got = _io(s)
    if got != want:
        raise FzError(_diag(
            module, s,
            f"phase {ph.name} tunes {ph.what}, which takes inputs {', '.join(want[0])} and "
            f"gives {', '.join(want[1])} (in this order); system {s.name} takes "
            f"{', '.join(got[0]) or 'none'} and gives {', '.join(got[1]) or 'none'}",
            hint=_hint_for(got)))
    return s


def _hint_for(got) -> Optional[str]:
    from ..sim.scenario import AVOID_IO, FLC2_IO, SELECT_IO

    for io, name in ((AVOID_IO, "avoid"), (SELECT_IO, "select"), (FLC2_IO, "coordinate")):
        if got == io:
            return f"this system fits --phase {name}"
    return None


def _key_line(text: str, key: str) -> int:
    """The line of `key = ...` in a TOML text (0: not written)."""
    import re

    m = re.search(rf"^[ \t]*{re.escape(key)}[ \t]*=", text, re.M)
    return text.count("\n", 0, m.start()) + 1 if m else 0


def _fit_world(ph: Phase, src: Source, world):
    """The world, if it fits the phase (else an error naming the world's file:line)."""
    if ph.name == "coordinate" and world.n_robots < 2:
        line = _key_line(src.text, "starts")
        lines = src.text.splitlines()
        text = lines[line - 1] if 0 < line <= len(lines) else None
        col = len(text) - len(text.lstrip()) + 1 if text is not None else 0
        raise FzError(Diagnostic(
            f"phase coordinate needs a team: this world has {world.n_robots} start "
            f"(the paper trains FLC2 with 4)", src.path, line, col, source_line=text,
            width=len("starts")))
    return world


class Problem:
    """A phase's problem, built (compiled) from a ProblemSpec.

    lower, upper, x0: (n,) bounds and the file's values of the tunable vector;
    names: the tunable parameters' full names; objectives, weights (eq 24);
    worlds: the parsed training worlds (world: the first); aggregate: "mean" or "max";
    evaluate(X (P, n)) -> F (P, 2), the aggregate over the worlds of the per-world
    objectives (`per_world`). failures counts candidates scored infeasible after a
    failed (raised or non-finite) simulation and its retry.
    """

    def __init__(self, spec: ProblemSpec):
        from ..module import load_text
        from ..sim.scenario import ROLES, Controllers, avoid_unit, role_system
        from ..sim.world import parse_world

        self.spec = spec
        self.phase = ph = phase(spec.phase)
        self.module = load_text(spec.tuned.text, spec.tuned.path)
        sysir = _pick_system(self.module, ph, spec.system)
        self.system = sysir.name
        if spec.system is not None and _default_system(self.module, ph) == sysir.name:
            # `--system NAME` of the system picked without it: the same run, the same key
            self.spec = spec = replace(spec, system=None)
        params = list(self.module.parameters(self.system))
        tun = [p for p in params if p.tunable]
        if not tun:
            raise FzError(_diag(
                self.module, sysir,
                f"system {self.system} has no tunable parameters"
                + ("" if sysir.tune is not None else " (it has no `tune` section)"),
                hint="declare what to tune in a `tune` section, e.g. `x.*.center in range`"))
        for p in tun:  # the checker refuses these already; kept for modules built otherwise
            lo, hi = p.bounds
            if not lo <= p.value <= hi:
                sp = p.num.span
                raise FzError(self.module._smap.diag(
                    f"bounds [{lo:g}, {hi:g}] exclude the value {p.value:g} of {p.name}", sp))
        self.names = tuple(p.name for p in tun)
        self.lower = np.array([p.bounds[0] for p in tun], dtype=float)
        self.upper = np.array([p.bounds[1] for p in tun], dtype=float)
        self.x0 = np.array([p.value for p in tun], dtype=float)
        self.objectives = ph.objectives
        self.weights = np.array(ph.weights, dtype=float)
        self.n_obj = len(self.objectives)

        mods = {ph.role: self.module}
        for role, src in spec.fixed:
            mods[role] = load_text(src.text, src.path)
        systems = [role_system(mods[role], role, self.system if role == ph.role else None)
                   for role in ROLES]
        unit = avoid_unit(mods["avoid"], systems[0])  # at the file's unit where it is wrong
        kernels = [mods[role].compile(s.name) for role, s in zip(ROLES, systems)]
        names = tuple(mods[r].path for r in ROLES)
        self.controllers = Controllers(*kernels, avoid_unit=unit, names=names)
        self.kernel = kernels[ROLES.index(ph.role)]
        index = {n: i for i, n in enumerate(self.kernel.param_names)}
        self.index = np.array([index[n] for n in self.names], dtype=np.int64)
        self.theta0 = self.kernel.theta
        tuned = set(self.names)
        self.ordered = tuple(  # (kernel indices in vertex order, which of them are tuned)
            (np.array([index[f"{self.system}.{n}"] for n in g], dtype=np.int64),
             np.array([f"{self.system}.{n}" in tuned for n in g]))
            for g in ordered_groups(sysir)
            if any(f"{self.system}.{n}" in tuned for n in g))
        self.worlds = tuple(_fit_world(ph, src, parse_world(src.text, src.path))
                            for src in spec.worlds)
        self.world = self.worlds[0]
        self.aggregate = spec.aggregate
        self.options = replace(ph.options(), **dict(spec.episode))
        self.failures = 0

    @property
    def objective_names(self) -> Tuple[str, ...]:
        return self.objectives

    # ------------------------------------------------------------ vectors
    def thetas(self, X) -> np.ndarray:
        """Tunable vectors (P, n) as the kernel's full parameter vectors (P, n_params)."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != len(self.names):
            raise FzError(f"expected a (P, {len(self.names)}) population, got shape {X.shape}")
        T = np.tile(self.theta0, (X.shape[0], 1))
        T[:, self.index] = X
        return self._in_order(T)

    def _in_order(self, T: np.ndarray) -> np.ndarray:
        """The vertices of each triangle, trapezoid, pishape, rectangle and semiellipse
        put in order (terms.ORDERED), in place: the tuned ones sorted among
        their own slots, then each tuned one held between its fixed neighbours. Every
        parameter moves on its own in the search, so a candidate may hold
        triangle(1.5, 0.6, 1.05), which is not a triangle; the candidate is scored,
        and written back, as the set its numbers span. The positions the algorithm
        keeps are its own: only what is evaluated and written is ordered."""
        for idx, tuned in self.ordered:
            V = T[:, idx]
            V[:, tuned] = np.sort(V[:, tuned], axis=1)
            for i in range(1, len(idx)):
                if tuned[i]:
                    V[:, i] = np.maximum(V[:, i], V[:, i - 1])
            for i in range(len(idx) - 2, -1, -1):
                if tuned[i]:
                    V[:, i] = np.minimum(V[:, i], V[:, i + 1])
            T[:, idx] = V
        return T

    def values(self, x) -> Dict[str, float]:
        """One tunable vector as {full parameter name: value} (for write-back).

        A value within rounding noise of the file's own (SNAP of the larger of its
        magnitude and its bounds') is the file's own, so a parameter the run never
        moved is written back as it was: eq 6's crossover of two parents that share
        a gene gives r a + (1 - r) a, which is a only up to an ulp or two, and such
        children breed on. The run itself (its positions, objectives and choices)
        is untouched: only the number written changes, by those ulps."""
        x = np.asarray(x, dtype=float)
        scale = np.maximum(np.abs(self.x0), np.maximum(np.abs(self.lower), np.abs(self.upper)))
        x = np.where(np.abs(x - self.x0) <= SNAP * scale, self.x0, x)
        if self.ordered:  # written as evaluated: the vertices in order (_in_order)
            T = self.theta0[None, :].copy()
            T[0, self.index] = x
            x = self._in_order(T)[0, self.index]
        return {n: float(v) for n, v in zip(self.names, x)}

    def weighted(self, F) -> np.ndarray:
        """Eq 24's weighted sums (inf for an infeasible row)."""
        F = np.asarray(F, dtype=float)
        with np.errstate(invalid="ignore", over="ignore"):
            s = F @ self.weights
        return np.where(np.isfinite(s), s, np.inf)

    # ------------------------------------------------------------ evaluation
    def _at_target(self, w) -> Tuple[int, ...]:
        """The starts (indices) within d_miss of the target: those robots have arrived
        before they move."""
        d_miss, (tx, ty) = w.scenario.d_miss, w.target_at(0)
        return tuple(i for i, (x, y, _) in enumerate(w.scenario.starts)
                     if math.hypot(x - tx, y - ty) <= d_miss)

    def check_worlds(self) -> None:
        """Before a run: an FzError at a world's starts when no candidate can score there
        whatever the parameters: every start already at the target (nothing to learn;
        in phase avoid every candidate would score inf), in phase avoid any start at
        the target (its robot never scans: f1 is undefined) or one whose first scan
        reads within D_MIN of an obstacle (eq 19's stop). The run would otherwise end,
        after its whole budget, in "no feasible solution" or in the file's own values."""
        from ..sim.scenario import run_population
        from ..sim.toml_lines import TomlLines

        T = self.thetas(self.x0[None, :])
        avoid = self.phase.name == "avoid"

        def run(w):
            return run_population(w, self.controllers, T, self.phase.role, self.options)

        for src, w in zip(self.spec.worlds, self.worlds):
            lines = TomlLines(src.text)
            starts, d_miss = w.scenario.starts, w.scenario.d_miss
            at = self._at_target(w)
            if len(at) == len(starts):
                if len(starts) == 1:
                    (x, y, _), = starts
                    what = (f"start 1 ({x:g}, {y:g}) is within d_miss ({d_miss:g} m) of the "
                            "target: it has arrived before it moves")
                else:
                    what = (f"every robot starts at the target (all {len(starts)} starts "
                            f"are within d_miss, {d_miss:g} m, of it): they have arrived "
                            "before they move")
                score = ("every candidate would score inf (f2 = 1 / 0 steps)" if avoid
                         else f"every candidate scores {' = '.join(self.objectives)} = 0: "
                         "there is nothing to learn")
                raise FzError(Diagnostic(
                    f"[scenario] starts: {what}; {score}", src.path,
                    lines.key("scenario", 0, "starts"),
                    hint="move the start" + "s" * (len(starts) > 1) + ", or the target"))
            if avoid and at:
                i = at[0]
                x, y, _ = starts[i]
                raise FzError(Diagnostic(
                    f"[scenario] starts: start {i + 1} ({x:g}, {y:g}) is within d_miss "
                    f"({d_miss:g} m) of the target: it has arrived before it moves and "
                    "never scans, so f1 (its mean |L7 - D_BF|) is undefined; every "
                    "candidate would score inf", src.path,
                    lines.element("scenario", 0, "starts", (i,)),
                    hint="move the start, or the target"))
            if run(w).steps[0] > 0:
                continue
            clear = self.options.stop_on_clearance
            if clear is not None:
                why = (f"reads an obstacle within {clear:g} m of the robot's edge in its "
                       f"first scan, which ends a phase-{self.phase.name} episode at once "
                       "(eq 19); every candidate would score inf")
                for i, start in enumerate(starts):
                    alone = replace(w, scenario=replace(w.scenario, starts=(start,)))
                    if len(starts) > 1 and run(alone).steps[0] > 0:
                        continue
                    x, y, _ = start
                    raise FzError(Diagnostic(
                        f"[scenario] starts: start {i + 1} ({x:g}, {y:g}) {why}", src.path,
                        lines.element("scenario", 0, "starts", (i,)),
                        hint="move the start, or the obstacle"))
                raise FzError(Diagnostic(
                    f"[scenario] starts: a robot's first scan reads within {clear:g} m of "
                    f"its edge (no start does alone: the robots read each other), which "
                    f"ends a phase-{self.phase.name} episode at once (eq 19); every "
                    "candidate would score inf", src.path,
                    lines.key("scenario", 0, "starts"), hint="move the starts apart"))
            raise FzError(Diagnostic("the episode ends at step 0 whatever the parameters",
                                     src.path))

    def start_warnings(self) -> list:
        """Warnings for starts that leave part of a run's objectives fixed: in phases
        select and coordinate a robot that starts at the target (not every one: that is
        an error) arrives at step 0 whatever the parameters."""
        from ..sim.toml_lines import TomlLines

        out = []
        for src, w in zip(self.spec.worlds, self.worlds):
            at = self._at_target(w)
            if not at or len(at) == len(w.scenario.starts):
                continue
            lines = TomlLines(src.text)
            for i in at:
                x, y, _ = w.scenario.starts[i]
                out.append(Diagnostic(
                    f"[scenario] starts: start {i + 1} ({x:g}, {y:g}) is within d_miss "
                    f"({w.scenario.d_miss:g} m) of the target: that robot arrives at step "
                    "0 whatever the parameters"
                    + (", so T_1 = 0 in every episode" if self.phase.name == "coordinate"
                       else ""), src.path, lines.element("scenario", 0, "starts", (i,)),
                    severity="warning"))
        return out

    def objectives_of(self, res, world=None) -> np.ndarray:
        """A population result's objectives (P, 2) in `world` (default: the first)."""
        world = self.world if world is None else world
        if self.phase.name == "avoid":
            return avoid_objectives(res)
        if self.phase.name == "select":
            return select_objectives(res, world.scenario.d_miss)
        return coordinate_objectives(res)

    def per_world(self, X) -> np.ndarray:
        """Objectives (W, P, 2) per world: one population call per world, no retries."""
        from ..sim.scenario import run_population

        T = self.thetas(X)
        return np.stack([self.objectives_of(run_population(w, self.controllers, T,
                                                           self.phase.role, self.options), w)
                         for w in self.worlds])

    def simulate(self, X) -> np.ndarray:
        """One population call per world, no retries: the aggregate objectives (P, 2),
        maybe non-finite."""
        F = self.per_world(X)
        return F[0] if len(self.worlds) == 1 else aggregate(F, self.aggregate)

    def _attempt(self, X):
        try:
            return self.simulate(X)
        except FzError:
            raise
        except Exception:
            return None

    def evaluate(self, X) -> np.ndarray:
        """Objectives (P, 2) of a population in one simulator call per world. A call that raises
        is retried once, then each candidate runs alone; a candidate whose objectives
        are not finite is run once more; what still fails scores inf (infeasible)."""
        X = np.asarray(X, dtype=float)
        P = X.shape[0]
        if P == 0:
            return np.zeros((0, self.n_obj))
        F = self._attempt(X)
        if F is None:
            F = self._attempt(X)
        if F is None:
            F = np.full((P, self.n_obj), np.nan)
            for i in range(P):
                Fi = self._attempt(X[i:i + 1])
                if Fi is not None:
                    F[i] = Fi[0]
        bad = ~np.all(np.isfinite(F), axis=1)
        if bad.any():
            rows = np.flatnonzero(bad)
            again = self._attempt(X[rows])
            if again is not None:
                F[rows] = again
            bad = ~np.all(np.isfinite(F), axis=1)
            self.failures += int(bad.sum())
            F[bad] = np.inf
        return F
