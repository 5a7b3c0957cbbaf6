"""The single-objective PSO baseline (Table I): constriction PSO minimising the weighted
sum F @ weights (eq 24), with the same ask/tell/checkpoint interface as MGAPSO.

Personal best: replaced when the new weighted sum is strictly smaller. Neighbourhood
best: the best personal best in a ring of radius `pso_radius` (lbest; the default) or
of the whole swarm ("global"). Velocity and position: eqs 13-14 with chi, c1, c2 of
the Settings, the velocity clamp and the wall rule of MGAPSO. The
Structure hook's `step` runs after every position update, as in M-PSO.

`front()` is the non-dominated archive of every feasible point evaluated, truncated
to `bank_cap` (0: pop) by iterated crowding distance, always keeping the point of the
smallest weighted sum.
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Tuple

import numpy as np

from ..errors import FzError
from . import pareto
from .mgapso import (Settings, _Bounds, _check_state, _front_update, _initial, _labels,
                     _objectives, _rng_state, _saved_labels, _saved_numbers, _saved_positions,
                     _set_rng_state)
from .structure import NoStructure, Structure

__all__ = ["PSO"]


class PSO:
    algorithm = "pso"

    def __init__(self, lower, upper, n_obj: int, rng: np.random.Generator,
                 settings: Settings = Settings(), x0=None,
                 structure: Optional[Structure] = None, weights=None):
        if not isinstance(rng, np.random.Generator):
            raise TypeError("rng must be a numpy.random.Generator")
        if int(n_obj) < 1:
            raise FzError("there must be at least one objective")
        self.bounds = _Bounds(lower, upper)
        self.lower, self.upper = self.bounds.lower, self.bounds.upper
        self.n = self.bounds.n
        self.n_obj = int(n_obj)
        w = np.ones(self.n_obj) if weights is None else np.array(weights, dtype=float).ravel()
        if w.size != self.n_obj or not np.isfinite(w).all():
            raise FzError(f"PSO needs {self.n_obj} finite weights, got {w.size}")
        self.weights = w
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
        self._Pg = np.full(pop, np.inf)
        self._PL = self._L.copy()
        self._AX = np.zeros((0, self.n))
        self._AF = np.zeros((0, self.n_obj))
        self._AL = np.zeros((0, nl), dtype=np.int64)

    def ask(self) -> np.ndarray:
        return self._X.copy()

    def scalar(self, F) -> np.ndarray:
        """Eq 24's weighted sum of each row; +inf for infeasible rows."""
        F, ok = pareto.feasible_rows(F)
        out = np.full(F.shape[0], np.inf)
        out[ok] = (F[ok] * self.weights).sum(axis=1)
        return out

    def tell(self, F) -> None:
        s = self.settings
        pop = s.pop
        F, ok = _objectives(F, pop, self.n_obj)
        X, L = self._X, self._L
        g = self.scalar(F)
        imp = g < self._Pg
        self._PX[imp] = X[imp]
        self._Pg[imp] = g[imp]
        self._PL[imp] = L[imp]
        self._AX, self._AF, self._AL = _front_update(
            np.concatenate([self._AX, X[ok]]), np.concatenate([self._AF, F[ok]]),
            np.concatenate([self._AL, L[ok]]), s.cap, protect_weights=self.weights)
        # neighbourhood best
        if s.pso_topology == "global":
            nbest = np.full(pop, int(np.argmin(self._Pg)))
        else:
            r = min(s.pso_radius, (pop - 1) // 2)
            offs = np.array([0] + [o for k in range(1, r + 1) for o in (-k, k)])
            cand = (np.arange(pop)[:, None] + offs[None, :]) % pop
            nbest = cand[np.arange(pop), np.argmin(self._Pg[cand], axis=1)]
        rng = self.rng
        r1 = rng.random(X.shape)
        r2 = rng.random(X.shape)
        V = s.chi * (self._V + s.c1 * r1 * (self._PX - X) + s.c2 * r2 * (self._PX[nbest] - X))
        V = self.bounds.clamp(V, s.vmax)
        Xn, V = self.bounds.move(X, V, s.wall)
        Xn, Ln = self.structure.step(Xn, L, rng)
        self._X = self.bounds.clip(np.asarray(Xn, dtype=float))
        self._L = _labels(self.structure, Ln, pop)
        self._V = V
        self.iteration += 1
        self.evaluations += pop

    def front(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The non-dominated archive of all evaluated points: (X, F, labels)."""
        return self._AX.copy(), self._AF.copy(), self._AL.copy()

    def best(self) -> Tuple[np.ndarray, float, np.ndarray]:
        """The best personal best by weighted sum: (x, value, labels)."""
        i = int(np.argmin(self._Pg))
        return self._PX[i].copy(), float(self._Pg[i]), self._PL[i].copy()

    def state_dict(self) -> Dict[str, Any]:
        return {
            "algorithm": self.algorithm, "version": 1,
            "settings": self.settings.to_dict(),
            "n": self.n, "n_obj": self.n_obj,
            "lower": self.lower.copy(), "upper": self.upper.copy(),
            "weights": self.weights.copy(),
            "iteration": int(self.iteration), "evaluations": int(self.evaluations),
            "X": self._X.copy(), "L": self._L.copy(), "V": self._V.copy(),
            "PX": self._PX.copy(), "Pg": self._Pg.copy(), "PL": self._PL.copy(),
            "AX": self._AX.copy(), "AF": self._AF.copy(), "AL": self._AL.copy(),
            "rng": _rng_state(self.rng),
        }

    def load_state_dict(self, d: Dict[str, Any]) -> None:
        _check_state(d, self.algorithm, self.settings, self.bounds, self.n_obj)
        if not np.array_equal(np.asarray(d["weights"], float), self.weights):
            raise FzError("the checkpoint's objective weights differ from this run's")
        pop, n, m = self.settings.pop, self.n, self.n_obj
        nl = int(self.structure.n_labels)
        na = len(d["AF"])
        st, b = self.structure, self.bounds
        X = _saved_positions(d["X"], (pop, n), b)
        L = _saved_labels(d["L"], (pop, nl), st)
        V = _saved_numbers(d["V"], (pop, n), "velocities")
        PX = _saved_positions(d["PX"], (pop, n), b)
        Pg = _saved_numbers(d["Pg"], (pop,), "objectives")
        PL = _saved_labels(d["PL"], (pop, nl), st)
        AX = _saved_positions(d["AX"], (na, n), b)
        AF = _saved_numbers(d["AF"], (na, m), "objectives")
        AL = _saved_labels(d["AL"], (na, nl), st)
        _set_rng_state(self.rng, d["rng"])
        self._X, self._L, self._V = X, L, V
        self._PX, self._Pg, self._PL = PX, Pg, PL
        self._AX, self._AF, self._AL = AX, AF, AL
        self.iteration = int(d["iteration"])
        self.evaluations = int(d["evaluations"])
