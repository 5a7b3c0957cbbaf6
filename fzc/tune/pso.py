"""The single-objective PSO baseline (Table I): constriction PSO minimising the weighted
sum F @ weights (eq 24), with the same ask/tell/checkpoint interface as MGAPSO (both are mgapso._Swarm).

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
from .mgapso import Settings, _front_update, _labels, _objectives, _saved_numbers, _Swarm
from .structure import Structure

__all__ = ["PSO"]


class PSO(_Swarm):
    algorithm = "pso"
    _archive = "A"

    def __init__(self, lower, upper, n_obj: int, rng: np.random.Generator,
                 settings: Settings = Settings(), x0=None,
                 structure: Optional[Structure] = None, weights=None):
        super().__init__(lower, upper, n_obj, rng, settings, x0, structure)
        w = np.ones(self.n_obj) if weights is None else np.array(weights, dtype=float).ravel()
        if w.size != self.n_obj or not np.isfinite(w).all():
            raise FzError(f"PSO needs {self.n_obj} finite weights, got {w.size}")
        self.weights = w
        self._Pg = np.full(settings.pop, np.inf)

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
        self._BX, self._BF, self._BL = _front_update(
            np.concatenate([self._BX, X[ok]]), np.concatenate([self._BF, F[ok]]),
            np.concatenate([self._BL, L[ok]]), s.cap, protect_weights=self.weights)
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

    def best(self) -> Tuple[np.ndarray, float, np.ndarray]:
        """The best personal best by weighted sum: (x, value, labels)."""
        i = int(np.argmin(self._Pg))
        return self._PX[i].copy(), float(self._Pg[i]), self._PL[i].copy()

    # ------------------------------------------------------------ checkpoint

    def _own_state(self) -> Dict[str, Any]:
        return {"weights": self.weights.copy(), "Pg": self._Pg.copy()}

    def _read_own_state(self, d: Dict[str, Any]) -> Dict[str, Any]:
        if not np.array_equal(np.asarray(d["weights"], float), self.weights):
            raise FzError("the checkpoint's objective weights differ from this run's")
        return {"_Pg": _saved_numbers(d["Pg"], (self.settings.pop,), "objectives")}
