"""M-GA-PSO (paper section III) with ask/tell.

One iteration, after the N current solutions have been evaluated (`tell`):

1. personal bests: a slot that holds a new individual (initial or GA child) takes it
   as its personal best; a slot moved by M-PSO replaces its personal best only when
   the new point dominates it (`pbest="random"`: also on a coin flip from the run's
   rng when neither dominates);
2. the local-best bank becomes the first front of (old bank + the new feasible
   solutions), exact objective duplicates dropped (the older kept), truncated to
   `bank_cap` by iterated crowding distance;
3. the N solutions are non-dominated sorted; the top half (rank, then crowding
   distance eqs 11-12, then slot index) moves by M-PSO, the rest is replaced by M-GA
   children of bank parents;
4. the new positions are what the next `ask` returns.

docs/tuning.md gives every choice the paper leaves open, with reasons.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass, fields
from typing import Any, Dict, Optional, Tuple

import numpy as np

from ..errors import FzError
from . import pareto
from .structure import NoStructure, Structure

__all__ = ["Settings", "MGAPSO"]

_MUTATION = ("gene", "individual")
_SINGLE = ("pbest", "mixed", "asexual")
_GUIDE = ("group", "particle")
_TOPOLOGY = ("ring", "global")
_SPD = ("abs", "literal")
_PBEST = ("dominance", "random")
_WALL = ("reflect", "absorb")


@dataclass(frozen=True)
class Settings:
    """Hyper-parameters; defaults from ../shared/reference/paper-gaps.md.

    pop: population size N; groups: N_g (M-PSO groups); chi, c1, c2: constriction
    (eq 13); p_m, c_m: mutation probability and strength (eq 7; c_m also scales eq 8);
    sigma_asexual: sd of the asexual Gaussian sampling, as a fraction of each
    parameter's range; single: the children of a one-entry bank: "pbest" (eq 6
    crossover of the entry with a personal best chosen by binary tournament),
    "asexual" (the paper's: Gaussian sampling around the entry) or "mixed" (each
    child one or the other with probability 1/2; docs/tuning.md, "A constant
    objective"); mutation: "gene" (each gene mutates with probability p_m) or
    "individual" (a child mutates, every gene, with probability p_m); rc_beta: eq 6's
    r_c is drawn from Beta(rc_beta, rc_beta) on [0, 1] (1 = uniform; the default 0.1
    favours r_c near 0 or 1, i.e. children near one parent per block); bank_cap: most
    entries the bank (PSO: the archive) keeps, 0 = pop; guide: "group" (eq 9: one
    neighbourhood best per group, chosen by SPD from the group's leading particle) or
    "particle" (each particle chooses its own); spd: eq 10's denominator, "abs"
    (|‖f(s)‖ - ‖f(P)‖| + spd_eps) or "literal" (only bank entries nearer the ideal
    point than the particle count, else distance x crowding alone); pbest: "dominance"
    (replace only when the new point dominates) or "random" (also on a coin flip when
    neither dominates); wall: "reflect" (a coordinate that leaves the box is put on
    the bound and its velocity reversed and halved) or "absorb" (put on the bound,
    velocity zeroed); vmax: velocity clamp as a fraction of each parameter's range
    (0 = none); pso_topology, pso_radius: the PSO baseline's neighbourhood ("ring" of
    radius pso_radius, or "global"). docs/tuning.md gives the reasons."""

    pop: int = 50
    groups: int = 5
    chi: float = 0.7298
    c1: float = 2.05
    c2: float = 2.05
    p_m: float = 0.1
    c_m: float = 0.1
    sigma_asexual: float = 0.1
    single: str = "pbest"
    mutation: str = "gene"
    rc_beta: float = 0.1
    bank_cap: int = 0
    guide: str = "group"
    spd: str = "abs"
    spd_eps: float = 0.01
    pbest: str = "dominance"
    wall: str = "reflect"
    vmax: float = 1.0
    pso_topology: str = "ring"
    pso_radius: int = 1

    def __post_init__(self):
        bad = []
        if not (isinstance(self.pop, (int, np.integer)) and self.pop >= 4):
            bad.append(f"population must be an integer of at least 4 (got {self.pop!r})")
        if not (isinstance(self.groups, (int, np.integer)) and self.groups >= 1):
            bad.append(f"groups must be a positive integer (got {self.groups!r})")
        for name in ("chi", "c1", "c2", "c_m", "sigma_asexual", "vmax", "spd_eps"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                bad.append(f"{name} must be a non-negative number (got {v!r})")
        if not (np.isfinite(self.rc_beta) and self.rc_beta > 0):
            bad.append(f"rc_beta must be a positive number (got {self.rc_beta!r})")
        if not (0.0 <= self.p_m <= 1.0):
            bad.append(f"p_m must lie in [0, 1] (got {self.p_m!r})")
        if self.single not in _SINGLE:
            bad.append(f"single must be one of {', '.join(_SINGLE)} (got {self.single!r})")
        if self.mutation not in _MUTATION:
            bad.append(f"mutation must be one of {', '.join(_MUTATION)} (got {self.mutation!r})")
        if self.guide not in _GUIDE:
            bad.append(f"guide must be one of {', '.join(_GUIDE)} (got {self.guide!r})")
        for name, allowed in (("spd", _SPD), ("pbest", _PBEST), ("wall", _WALL)):
            if getattr(self, name) not in allowed:
                bad.append(f"{name} must be one of {', '.join(allowed)} "
                           f"(got {getattr(self, name)!r})")
        if self.pso_topology not in _TOPOLOGY:
            bad.append(f"pso_topology must be one of {', '.join(_TOPOLOGY)} "
                       f"(got {self.pso_topology!r})")
        if not (isinstance(self.bank_cap, (int, np.integer)) and self.bank_cap >= 0):
            bad.append(f"bank_cap must be a non-negative integer (got {self.bank_cap!r})")
        if not (isinstance(self.pso_radius, (int, np.integer)) and self.pso_radius >= 1):
            bad.append(f"pso_radius must be a positive integer (got {self.pso_radius!r})")
        if bad:
            raise FzError("; ".join(bad))

    @property
    def cap(self) -> int:
        return int(self.bank_cap) if self.bank_cap else int(self.pop)

    def to_dict(self) -> Dict[str, Any]:
        return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "Settings":
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})


# ---------------------------------------------------------------- shared helpers


class _Bounds:
    """Validated box bounds with the wall rules."""

    def __init__(self, lower, upper):
        lo = np.array(lower, dtype=float).ravel()
        hi = np.array(upper, dtype=float).ravel()
        if lo.shape != hi.shape or lo.size == 0:
            raise FzError(f"bounds must be two equal-length non-empty vectors "
                          f"(got {lo.size} lower and {hi.size} upper values)")
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            raise FzError("bounds must be finite")
        if (lo > hi).any():
            i = int(np.flatnonzero(lo > hi)[0])
            raise FzError(f"lower bound {lo[i]:g} exceeds upper bound {hi[i]:g} "
                          f"(parameter {i})")
        self.lower, self.upper = lo, hi
        self.span = hi - lo
        self.scale = np.where(self.span > 0, self.span, 1.0)
        self.n = lo.size

    def clip(self, X: np.ndarray) -> np.ndarray:
        return np.minimum(np.maximum(X, self.lower), self.upper)

    def move(self, X: np.ndarray, V: np.ndarray, wall: str) -> Tuple[np.ndarray, np.ndarray]:
        """Eq 14 with the wall: a coordinate that would leave the box is put on the
        bound; its velocity component is reversed and halved ("reflect") or zeroed
        ("absorb")."""
        Xn = X + V
        Xc = self.clip(Xn)
        out = Xc != Xn
        V = np.where(out, -0.5 * V if wall == "reflect" else 0.0, V)
        return Xc, V

    def clamp(self, V: np.ndarray, vmax: float) -> np.ndarray:
        if vmax <= 0:
            return V
        lim = vmax * self.span
        return np.minimum(np.maximum(V, -lim), lim)

    def uniform(self, rng: np.random.Generator, k: int) -> np.ndarray:
        return self.lower + rng.random((k, self.n)) * self.span


def _labels(structure: Structure, L, k: int) -> np.ndarray:
    L = np.asarray(L, dtype=np.int64)
    return L.reshape(k, int(structure.n_labels))


def _initial(bounds: _Bounds, structure: Structure, rng: np.random.Generator, pop: int,
             x0) -> Tuple[np.ndarray, np.ndarray]:
    """The initial population: x0 (clipped into the bounds) in slot 0, the rest uniform."""
    X = bounds.uniform(rng, pop)
    if x0 is not None:
        x0 = np.array(x0, dtype=float).ravel()
        if x0.size != bounds.n:
            raise FzError(f"x0 has {x0.size} values for {bounds.n} parameters")
        if not np.isfinite(x0).all():
            raise FzError("x0 must be finite")
        X[0] = bounds.clip(x0)
    L = _labels(structure, structure.initial_labels(X), pop)
    X = bounds.clip(np.asarray(structure.enforce(X, L), dtype=float))
    return X, L


def _objectives(F, pop: int, n_obj: int) -> Tuple[np.ndarray, np.ndarray]:
    F = np.array(F, dtype=float)
    if F.ndim == 1 and n_obj == 1:
        F = F[:, None]
    if F.shape != (pop, n_obj):
        raise ValueError(f"tell expects objectives of shape {(pop, n_obj)}, got {F.shape}")
    return pareto.feasible_rows(F)


def _front_update(X, F, L, cap: int, protect_weights=None):
    """First front of the rows (older rows first), objective duplicates dropped
    (first kept), truncated to `cap` by iterated crowding distance."""
    ff = pareto.first_front(F)
    X, F, L = X[ff], F[ff], L[ff]
    if F.shape[0] > 1:
        _, first = np.unique(F, axis=0, return_index=True)
        keep = np.sort(first)
        X, F, L = X[keep], F[keep], L[keep]
    if F.shape[0] > cap:
        protect = None
        if protect_weights is not None:
            protect = [int(np.argmin((F * protect_weights).sum(axis=1)))]
        keep = pareto.truncate(F, cap, protect=protect)
        X, F, L = X[keep], F[keep], L[keep]
    return X, F, L


def _rng_state(rng: np.random.Generator) -> Dict[str, Any]:
    return copy.deepcopy(rng.bit_generator.state)


def _set_rng_state(rng: np.random.Generator, state: Dict[str, Any]) -> None:
    want = state.get("bit_generator")
    have = type(rng.bit_generator).__name__
    if want != have:
        raise FzError(f"the checkpoint's random generator is {want}, this run's is {have}")
    rng.bit_generator.state = copy.deepcopy(state)


def _arr(v, dtype, shape) -> np.ndarray:
    a = np.asarray(v, dtype=dtype)
    return a.reshape(shape).copy()


def _saved_labels(v, shape, structure) -> np.ndarray:
    """Label rows read back from a checkpoint, refused (ValueError: "damaged
    checkpoint") where the structure has a `check_labels` and it refuses them
    (labels mean what the structure makes them mean)."""
    L = _arr(v, np.int64, shape)
    check = getattr(structure, "check_labels", None)
    if check is not None and L.size:
        check(L)
    return L


def _saved_positions(v, shape, bounds: _Bounds) -> np.ndarray:
    """Positions read back from a checkpoint: finite and within the bounds."""
    X = _arr(v, float, shape)
    if X.size and not (np.isfinite(X).all() and (X >= bounds.lower).all()
                       and (X <= bounds.upper).all()):
        raise ValueError("positions that are not finite or lie outside the parameter bounds")
    return X


def _saved_numbers(v, shape, what: str) -> np.ndarray:
    """Objectives or velocities read back from a checkpoint: no NaN (a run never
    saves one: a failed evaluation is scored, not NaN)."""
    A = _arr(v, float, shape)
    if np.isnan(A).any():
        raise ValueError(f"{what} that are NaN")
    return A


def _check_state(d: Dict[str, Any], algorithm: str, settings: Settings, bounds: _Bounds,
                 n_obj: int) -> None:
    if d.get("algorithm") != algorithm:
        raise FzError(f"the checkpoint is of algorithm {d.get('algorithm')!r}, "
                      f"not {algorithm!r}")
    if int(d.get("n", -1)) != bounds.n or int(d.get("n_obj", -1)) != n_obj:
        raise FzError(f"the checkpoint has {d.get('n')} parameters and {d.get('n_obj')} "
                      f"objectives; this run has {bounds.n} and {n_obj}")
    if not (np.array_equal(np.asarray(d["lower"], float), bounds.lower)
            and np.array_equal(np.asarray(d["upper"], float), bounds.upper)):
        raise FzError("the checkpoint's parameter bounds differ from this run's")
    theirs = Settings.from_dict(d["settings"])
    if theirs != settings:
        diff = [f"{k} {getattr(theirs, k)!r} (now {getattr(settings, k)!r})"
                for k in settings.to_dict() if getattr(theirs, k) != getattr(settings, k)]
        raise FzError("the checkpoint was written with different settings: " + ", ".join(diff))


# ---------------------------------------------------------------- the shared swarm


class _Swarm:
    """What M-GA-PSO and the PSO baseline share: the bounds, the structure hook, the
    population (positions X, labels L, velocities V), personal-best positions and
    labels, the archive of the best points seen, and the checkpoint of all of it.

    A subclass names its archive's checkpoint keys (`_archive`: "B" for the
    local-best bank, "A" for PSO's archive) and adds its own state through
    `_own_state` and `_read_own_state`."""

    algorithm = ""
    _archive = "B"

    def __init__(self, lower, upper, n_obj: int, rng: np.random.Generator,
                 settings: Settings, x0, structure: Optional[Structure]):
        if not isinstance(rng, np.random.Generator):
            raise TypeError("rng must be a numpy.random.Generator")
        if int(n_obj) < 1:
            raise FzError("there must be at least one objective")
        self.bounds = _Bounds(lower, upper)
        self.lower, self.upper = self.bounds.lower, self.bounds.upper
        self.n = self.bounds.n
        self.n_obj = int(n_obj)
        self.rng = rng
        self.settings = settings
        self.structure: Structure = structure if structure is not None else NoStructure()
        self.iteration = 0
        self.evaluations = 0
        pop = settings.pop
        nl = int(self.structure.n_labels)
        self._X, self._L = _initial(self.bounds, self.structure, rng, pop, x0)
        self._V = np.zeros((pop, self.n))
        self._PX = self._X.copy()
        self._PL = self._L.copy()
        self._BX = np.zeros((0, self.n))
        self._BF = np.zeros((0, self.n_obj))
        self._BL = np.zeros((0, nl), dtype=np.int64)

    def ask(self) -> np.ndarray:
        """The (pop, n) positions to evaluate next."""
        return self._X.copy()

    def front(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The archive: (X (k, n), F (k, n_obj), labels (k, n_labels))."""
        return self._BX.copy(), self._BF.copy(), self._BL.copy()

    # ------------------------------------------------------------ checkpoint

    def _own_state(self) -> Dict[str, Any]:
        return {}

    def _read_own_state(self, d: Dict[str, Any]) -> Dict[str, Any]:
        """A subclass's own part of a state dict, checked: {attribute: value}, set
        only once the whole state has been accepted."""
        return {}

    def state_dict(self) -> Dict[str, Any]:
        """The whole state: numpy arrays, ints, strs and the generator's state."""
        a = self._archive
        return {
            "algorithm": self.algorithm, "version": 1,
            "settings": self.settings.to_dict(),
            "n": self.n, "n_obj": self.n_obj,
            "lower": self.lower.copy(), "upper": self.upper.copy(),
            "iteration": int(self.iteration), "evaluations": int(self.evaluations),
            "X": self._X.copy(), "L": self._L.copy(), "V": self._V.copy(),
            "PX": self._PX.copy(), "PL": self._PL.copy(),
            a + "X": self._BX.copy(), a + "F": self._BF.copy(), a + "L": self._BL.copy(),
            **self._own_state(),
            "rng": _rng_state(self.rng),
        }

    def load_state_dict(self, d: Dict[str, Any]) -> None:
        """Restore a `state_dict` (arrays may come back as lists): the run continues
        with exactly the draws of an uninterrupted one. Nothing changes where the
        state is refused."""
        _check_state(d, self.algorithm, self.settings, self.bounds, self.n_obj)
        pop, n, m = self.settings.pop, self.n, self.n_obj
        nl = int(self.structure.n_labels)
        a = self._archive
        nb = len(d[a + "F"])
        st, b = self.structure, self.bounds
        X = _saved_positions(d["X"], (pop, n), b)
        L = _saved_labels(d["L"], (pop, nl), st)
        V = _saved_numbers(d["V"], (pop, n), "velocities")
        PX = _saved_positions(d["PX"], (pop, n), b)
        PL = _saved_labels(d["PL"], (pop, nl), st)
        BX = _saved_positions(d[a + "X"], (nb, n), b)
        BF = _saved_numbers(d[a + "F"], (nb, m), "objectives")
        BL = _saved_labels(d[a + "L"], (nb, nl), st)
        own = self._read_own_state(d)
        _set_rng_state(self.rng, d["rng"])
        for k, v in own.items():
            setattr(self, k, v)
        self._X, self._L, self._V = X, L, V
        self._PX, self._PL = PX, PL
        self._BX, self._BF, self._BL = BX, BF, BL
        self.iteration = int(d["iteration"])
        self.evaluations = int(d["evaluations"])


# ---------------------------------------------------------------- M-GA-PSO


class MGAPSO(_Swarm):
    """Multi-objective hybrid GA-PSO (paper section III); minimises every objective."""

    algorithm = "mgapso"

    def __init__(self, lower, upper, n_obj: int, rng: np.random.Generator,
                 settings: Settings = Settings(), x0=None,
                 structure: Optional[Structure] = None):
        super().__init__(lower, upper, n_obj, rng, settings, x0, structure)
        self._new = np.ones(settings.pop, dtype=bool)
        self._PF = np.full((settings.pop, self.n_obj), np.inf)

    # ------------------------------------------------------------ ask/tell

    def tell(self, F) -> None:
        """Objectives (pop, n_obj) of the positions of the last `ask`, minimised;
        a row with any non-finite value is infeasible (worst)."""
        s = self.settings
        pop = s.pop
        F, ok = _objectives(F, pop, self.n_obj)
        X, L = self._X, self._L
        # 1. personal bests
        take = self._new | pareto.dominates(F, self._PF)
        if s.pbest == "random":
            coin = self.rng.random(pop) < 0.5
            take |= ~pareto.dominates(self._PF, F) & coin
        self._PX[take] = X[take]
        self._PF[take] = F[take]
        self._PL[take] = L[take]
        # 2. the local-best bank
        self._BX, self._BF, self._BL = _front_update(
            np.concatenate([self._BX, X[ok]]), np.concatenate([self._BF, F[ok]]),
            np.concatenate([self._BL, L[ok]]), s.cap)
        # 3. rank the current solutions; the top half moves, the rest is bred
        rank, fronts = pareto.nondominated_sort(F)
        crowd = pareto.front_crowding(F, fronts, boundary=1.0)
        order = np.lexsort((np.arange(pop), -crowd, rank))
        n_pso = pop // 2
        top, rest = order[:n_pso], order[n_pso:]
        Xn, Vn, Ln = X.copy(), self._V.copy(), L.copy()
        Xn[top], Vn[top], Ln[top] = self._move(top, F)
        Xn[rest], Vn[rest], Ln[rest] = self._breed(rest.size)
        self._X, self._V, self._L = Xn, Vn, Ln
        self._new = np.zeros(pop, dtype=bool)
        self._new[rest] = True
        self.iteration += 1
        self.evaluations += pop

    # ------------------------------------------------------------ M-PSO

    def _groups(self, top: np.ndarray) -> np.ndarray:
        """Group of each moving particle (index into `top`, which is sorted best
        first): the N_g best particles lead one group each; every other particle joins
        the group of the leader nearest to it in normalised decision space."""
        k = top.size
        g = min(self.settings.groups, k)
        U = (self._X[top] - self.lower) / self.bounds.scale
        d = ((U[:, None, :] - U[None, :g, :]) ** 2).sum(axis=2)  # (k, g)
        member = np.argmin(d, axis=1)
        member[:g] = np.arange(g)
        return member

    def _guides(self, top: np.ndarray, F: np.ndarray) -> np.ndarray:
        """Neighbourhood best P_z^g of each moving particle (eqs 9-12), from the bank."""
        nb = self._BF.shape[0]
        if nb == 0:
            return self._PX[top]
        if nb == 1:
            return np.repeat(self._BX, top.size, axis=0)
        BF = self._BF
        Fs = F[top]
        fin = np.isfinite(Fs).all(axis=1)
        both = np.concatenate([BF, Fs[fin]])
        lo, hi = both.min(axis=0), both.max(axis=0)
        scale = np.where(hi > lo, hi - lo, 1.0)
        nb_norm = np.linalg.norm((BF - lo) / scale, axis=1)
        G = np.where(fin[:, None], (np.where(fin[:, None], Fs, 0.0) - lo) / scale, 2.0)
        ns = np.linalg.norm(G, axis=1)
        Dp = pareto.crowding_distance(BF, boundary=1.0)
        if self.settings.guide == "group":
            who = self._groups(top)  # each particle asks through its group's leader
        else:
            who = np.arange(top.size)
        U = (self._X[top] - self.lower) / self.bounds.scale
        BU = (self._BX - self.lower) / self.bounds.scale
        # broadcasting, not a matrix product: BLAS may sum in a thread-dependent
        # order, and the run must not depend on the machine's thread count
        asking, back = np.unique(who, return_inverse=True)  # group reading: N_g leaders
        dist = np.sqrt(((U[asking][:, None, :] - BU[None, :, :]) ** 2).sum(axis=2))[back]
        num = dist * Dp[None, :]
        den = ns[who][:, None] - nb_norm[None, :]
        if self.settings.spd == "abs":
            spd = num / (np.abs(den) + self.settings.spd_eps)
        else:
            pos = den > 0
            spd = np.where(pos, num / np.where(pos, den, 1.0), -np.inf)
            # no bank entry is nearer the ideal point than the particle: the
            # denominator is read as 1 (the choice falls to distance x crowding)
            none = ~pos.any(axis=1)
            spd[none] = num[none]
        return self._BX[np.argmax(spd, axis=1)]

    def _move(self, top: np.ndarray, F: np.ndarray):
        s = self.settings
        rng = self.rng
        X = self._X[top]
        guide = self._guides(top, F)
        r1 = rng.random(X.shape)
        r2 = rng.random(X.shape)
        V = s.chi * (self._V[top] + s.c1 * r1 * (self._PX[top] - X) + s.c2 * r2 * (guide - X))
        V = self.bounds.clamp(V, s.vmax)
        X, V = self.bounds.move(X, V, s.wall)
        X, L = self.structure.step(X, self._L[top], rng)
        X = self.bounds.clip(np.asarray(X, dtype=float))
        return X, V, _labels(self.structure, L, top.size)

    # ------------------------------------------------------------ M-GA

    def _crossover(self, P1, P2):
        """Eq 6, row by row: a site tau in 1..n-1 and one r_c ~ Beta(rc_beta, rc_beta)."""
        k, n = P1.shape
        rc = self.rng.beta(self.settings.rc_beta, self.settings.rc_beta, k)[:, None]
        tau = self.rng.integers(1, n, size=k) if n > 1 else np.ones(k, dtype=np.int64)
        head = np.arange(n)[None, :] < tau[:, None]
        return np.where(head, rc * P1 + (1 - rc) * P2, (1 - rc) * P1 + rc * P2)

    def _breed(self, k: int):
        s = self.settings
        rng = self.rng
        b = self.bounds
        n = self.n
        nb = self._BX.shape[0]
        if nb >= 2:  # crossover, eq 6 (paper-gaps: exactly two entries count)
            i1 = rng.integers(nb, size=k)
            i2 = rng.integers(nb - 1, size=k)
            i2 = i2 + (i2 >= i1)
            P1, P2 = self._BX[i1], self._BX[i2]
            C = self._crossover(P1, P2)
            L = _labels(self.structure, self.structure.combine(self._BL[i1], self._BL[i2]), k)
        elif nb == 1:  # one entry: asexual reproduction, Gaussian sampling around it...
            P1 = P2 = np.repeat(self._BX, k, axis=0)
            C = P1 + rng.standard_normal((k, n)) * (s.sigma_asexual * b.span)
            L = np.repeat(self._BL, k, axis=0)
            pb = np.flatnonzero(np.isfinite(self._PF).all(axis=1))  # evaluated personal bests
            if s.single != "asexual" and pb.size:
                # ...or crossover with a personal best (binary tournament by dominance)
                cross = np.ones(k, bool) if s.single == "pbest" else rng.random(k) < 0.5
                a, c = pb[rng.integers(pb.size, size=k)], pb[rng.integers(pb.size, size=k)]
                Fa, Fc = self._PF[a], self._PF[c]
                pick_c = pareto.dominates(Fc, Fa) | (~pareto.dominates(Fa, Fc)
                                                     & (rng.random(k) < 0.5))
                j = np.where(pick_c, c, a)
                X2 = self._crossover(P1, self._PX[j])
                C = np.where(cross[:, None], X2, C)
                P2 = np.where(cross[:, None], self._PX[j], P2)
                L2 = _labels(self.structure, self.structure.combine(L, self._PL[j]), k)
                L = np.where(cross[:, None], L2, L) if L.shape[1] else L
        else:  # nothing feasible yet: fresh uniform samples
            C = b.uniform(rng, k)
            P1 = P2 = None
            L = _labels(self.structure, self.structure.initial_labels(C), k)
        # mutation, eq 7
        if s.mutation == "gene":
            hit = rng.random((k, n)) < s.p_m
        else:
            hit = np.repeat((rng.random(k) < s.p_m)[:, None], n, axis=1)
        rm = rng.uniform(-1.0, 1.0, (k, n))
        C = b.clip(C + np.where(hit, s.c_m * rm * b.span, 0.0))
        C = b.clip(np.asarray(self.structure.enforce(C, L), dtype=float))
        # initial velocity, eq 8
        r1 = rng.random((k, n))
        r2 = rng.random((k, n))
        if P1 is None:
            V = np.zeros((k, n))
        else:
            V = s.c_m * (r1 * (P1 - C) + r2 * (P2 - C))
        return C, V, L

    # ------------------------------------------------------------ checkpoint

    def _own_state(self) -> Dict[str, Any]:
        return {"new": self._new.copy(), "PF": self._PF.copy()}

    def _read_own_state(self, d: Dict[str, Any]) -> Dict[str, Any]:
        pop = self.settings.pop
        return {"_new": _arr(d["new"], bool, (pop,)),
                "_PF": _saved_numbers(d["PF"], (pop, self.n_obj), "objectives")}
