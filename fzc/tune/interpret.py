"""Interpretability of the tuned fuzzy sets: paper section III-C (eqs 15-18, Algorithm 1).

    layout = SetLayout.of(module, "flc2")     # which tunable slots are which Gaussian
    merger = Merger(layout)                   # a Structure (fzc/tune/structure.py)
    L = merger.initial_labels(X)              # (k, n_sets): every set its own
    X, L = merger.step(X, L, rng)             # after each M-PSO position update
    X = merger.enforce(X, L)                  # tied sets equal again (after GA moves)
    merger.groups(L[0])                       # [[SetRef, SetRef, ...], ...] merged sets

A *pool* is the sets of one term owner: an input's own terms, or a shared
`domain`'s terms (the seven lidar sectors of rules/flc1_avoid.fz group as one
pool `dist`). A pool holds the Gaussian terms (`gauss`, and `gaussian` through
its sd -> sigma = sqrt(2) sd) whose centre *and* width are tunable.
Distances and thresholds work on centres and widths normalised by the pool's
range: c' = (c - lo) / (hi - lo), s' = sigma / (hi - lo).

One step (`Merger.step`), per solution and per pool, vectorised over the
population and the pools:

1. `enforce`: sets merged earlier are made equal again (the move untied them).
2. Grouping, Algorithm 1: the sets sorted by centre (ties by label, so the
   members of a merged set are adjacent); the first set leads group 1; each
   next set joins the current group when its distance (eq 16) to the group's
   *leader* (its first, lowest-centre set) is below rho_cutoff, and otherwise
   starts a new group and becomes its leader. This is our reading of the
   algorithm's mixed indices (`p <- q; j <- j + 1`): p is the leader, q the
   set being placed, and the inner loop runs once over the sorted sets.
3. Pull, eq 17: each set's centre moves toward its group's reference centre
   (the mean centre of the group's *distinct* sets: a merged set counts once)
   by r3 ~ U[0, 1], drawn per distinct set (a merged set moves as one), from
   the generator passed in. Centres are clipped to their tuning bounds.
4. Merge, eq 18: within each group, the sets sorted by their new centres;
   each pair of neighbours whose overlap exceeds delta_th is merged
   (all pairs judged on the pulled values at once; chains merge together).
   The merged set takes the mean centre and the mean width of the sets it
   joins (each earlier-merged set counted once). Sets whose tuning bounds
   differ (or a `gauss` and a `gaussian`) are never merged: no single value
   would respect both.

A merged set stays one set for the rest of the run: the label row says so
(each set's label is the smallest layout index of its merged group) and every
later `enforce` sets the group's centre and width to the mean of its members.
`combine(a, b)` is the finest partition coarser than both (the union of the
two parents' merges): a crossover child keeps every merge of either parent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import numpy as np

from .. import ir
from ..errors import Diagnostic, FzError
from ..terms import view_range

RHO_CUTOFF = 0.1
DELTA_TH = 0.8

# width parameter -> the paper's sigma of exp(-(x - m)^2 / sigma^2)
GAUSS_SCALE = {"gauss": 1.0, "gaussian": math.sqrt(2.0)}


# ---------------------------------------------------------------- measures


def distance(c1, s1, c2, s2):
    """Eq 16: sqrt((m_p - m_q)^2 + (sigma_p - sigma_q)^2), on normalised values."""
    return np.sqrt(np.square(np.subtract(c1, c2)) + np.square(np.subtract(s1, s2)))


def gauss_membership(x, c, s):
    """Eq 15: exp(-(x - c)^2 / s^2) (s = 0: 1 at the centre, 0 elsewhere)."""
    x, c, s = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, c, s)))
    with np.errstate(all="ignore"):
        y = np.exp(-np.square(x - c) / np.square(s))
    return np.where(s == 0, (x == c).astype(float), y)


def overlap(c1, s1, c2, s2):
    """Eq 18: max(mu_p(m_q), mu_q(m_p)) for two Gaussians (any common scale)."""
    return np.maximum(gauss_membership(c2, c1, s1), gauss_membership(c1, c2, s2))


# ---------------------------------------------------------------- layout


@dataclass(frozen=True)
class SetRef:
    """One Gaussian set: its owner (input or domain) and term, and the indices of its
    centre and width in the tuned system's tunable vector."""

    owner: str
    term: str
    center: int
    width: int


@dataclass(frozen=True)
class Pool:
    """The tunable Gaussian sets of one term owner, with its normalisation range."""

    owner: str
    lo: float
    hi: float
    sets: Tuple[SetRef, ...]
    kinds: Tuple[str, ...]  # each set's term kind (gauss | gaussian)


@dataclass(frozen=True)
class SetLayout:
    """Every pool of a system; sets numbered 0.. in pool order (the label index)."""

    system: str
    pools: Tuple[Pool, ...]
    n_params: int  # length of the tunable vector
    names: Tuple[str, ...] = ()  # full names of the tunable parameters, vector order
    lower: Tuple[float, ...] = ()  # their tuning bounds
    upper: Tuple[float, ...] = ()

    @property
    def sets(self) -> Tuple[SetRef, ...]:
        return tuple(s for p in self.pools for s in p.sets)

    def __len__(self) -> int:
        return sum(len(p.sets) for p in self.pools)

    @classmethod
    def of(cls, module, system_name: Optional[str] = None) -> "SetLayout":
        """The layout of one system of a loaded module (fzc.Module)."""
        system = module.system(system_name)
        params = [p for p in module.parameters(system.name) if p.tunable]
        index = {p.local: i for i, p in enumerate(params)}
        pools: List[Pool] = []
        domains = {d.name: d for d in system.domains}

        def add(owner, rng, tlist):
            sets, kinds = [], []
            for t in tlist:
                if t.kind not in GAUSS_SCALE or len(t.args) != 2:
                    continue
                a, b = (f"{owner}.{t.name}.{n}" for n in
                        (("center", "width") if t.kind == "gauss" else ("mean", "sd")))
                if a in index and b in index:
                    sets.append(SetRef(owner, t.name, index[a], index[b]))
                    kinds.append(t.kind)
            if sets:
                if rng is not None:  # a range with an infinite end: a finite window
                    rng = view_range(rng[0], rng[1], tlist)
                if rng is None or not rng[0] < rng[1]:
                    raise FzError(Diagnostic(f"'{owner}' has no range to normalise its sets by",
                                             module.path))
                pools.append(Pool(owner, float(rng[0]), float(rng[1]), tuple(sets),
                                  tuple(kinds)))

        def rng_of(decl):
            if decl.range is not None:
                return (decl.range.lo.value, decl.range.hi.value)
            d = domains.get(decl.domain) if decl.domain else None
            return (d.range.lo.value, d.range.hi.value) if d is not None else None

        conditions = system.condition_names()
        for item in system.body:
            if isinstance(item, ir.Domain):
                add(item.name, (item.range.lo.value, item.range.hi.value), item.terms)
            elif isinstance(item, ir.Input):
                add(item.names[0], rng_of(item), item.terms)
            elif isinstance(item, ir.Let) and item.name not in conditions:
                add(item.name, rng_of(item), item.terms)
        return cls(system.name, tuple(pools), len(params), tuple(p.name for p in params),
                   tuple(p.bounds[0] for p in params), tuple(p.bounds[1] for p in params))


# ---------------------------------------------------------------- helpers


def _row_offsets(k: int, n: int) -> np.ndarray:
    return (np.arange(k) * n)[:, None]


def _group_mean(values: np.ndarray, labels: np.ndarray, weights: Optional[np.ndarray] = None,
                n: Optional[int] = None):
    """values (k, S) averaged within each row's groups (labels in [0, n), n = S by
    default), optionally weighted, broadcast back to (k, S)."""
    k, S = labels.shape
    if n is None:
        # labels are set indices: average the deviations from the representative,
        # so a group whose members are already equal keeps its value exactly
        n, base = S, np.take_along_axis(values, labels, axis=1)
    else:
        base = np.zeros_like(values)
    flat = (labels + _row_offsets(k, n)).ravel()
    w = np.ones(k * S) if weights is None else weights.ravel()
    sums = np.bincount(flat, weights=(values - base).ravel() * w, minlength=k * n)
    cnts = np.bincount(flat, weights=w, minlength=k * n)
    with np.errstate(all="ignore"):
        mean = sums / cnts
    return base + mean[flat].reshape(k, S)


def _multiplicity(labels: np.ndarray) -> np.ndarray:
    """For each set, the number of sets sharing its label (k, S)."""
    k, S = labels.shape
    flat = (labels + _row_offsets(k, S)).ravel()
    cnt = np.bincount(flat, minlength=k * S)
    return cnt[flat].reshape(k, S)


# ---------------------------------------------------------------- merger


class Merger:
    """Grouping, pulling and merging of a layout's sets: the `Structure` of the tuner.

    X rows are tunable vectors of the layout's system (length layout.n_params);
    label rows have one entry per set of the layout (n_labels).
    """

    def __init__(self, layout: SetLayout, rho_cutoff: float = RHO_CUTOFF,
                 delta_th: float = DELTA_TH):
        self.layout = layout
        self.rho_cutoff = float(rho_cutoff)
        self.delta_th = float(delta_th)
        sets = layout.sets
        self.sets = sets
        self.n_labels = S = len(sets)
        self._cidx = np.array([s.center for s in sets], dtype=np.int64)
        self._widx = np.array([s.width for s in sets], dtype=np.int64)
        kinds = [k for p in layout.pools for k in p.kinds]
        self._scale = np.array([GAUSS_SCALE[k] for k in kinds])
        lo = np.array([p.lo for p in layout.pools for _ in p.sets])
        hi = np.array([p.hi for p in layout.pools for _ in p.sets])
        self._off, self._span = lo, hi - lo
        if layout.lower:
            low, up = np.asarray(layout.lower, float), np.asarray(layout.upper, float)
        else:
            low = np.full(layout.n_params, -np.inf)
            up = np.full(layout.n_params, np.inf)
        self._clo, self._chi = low[self._cidx], up[self._cidx]
        self._wlo, self._whi = low[self._widx], up[self._widx]
        # padded (P, R) table of set indices, for per-pool work
        P = len(layout.pools)
        R = max((len(p.sets) for p in layout.pools), default=0)
        self._P, self._R = P, R
        pad = np.full((P, R), -1, dtype=np.int64)
        start = 0
        merge_class = []
        for i, p in enumerate(layout.pools):
            pad[i, :len(p.sets)] = np.arange(start, start + len(p.sets))
            start += len(p.sets)
        self._pad = pad
        self._valid = pad >= 0
        self._padi = np.where(self._valid, pad, 0)
        # sets that may merge: same pool, same kind, same tuning bounds
        keys: Dict[tuple, int] = {}
        pool_of = np.repeat(np.arange(P), [len(p.sets) for p in layout.pools]) if P else \
            np.zeros(0, dtype=np.int64)
        for s in range(S):
            key = (int(pool_of[s]), float(self._scale[s]), self._clo[s], self._chi[s],
                   self._wlo[s], self._whi[s])
            merge_class.append(keys.setdefault(key, len(keys)))
        self._mclass = np.array(merge_class, dtype=np.int64)

    # ------------------------------------------------------------ Structure
    def check_labels(self, labels: np.ndarray) -> None:
        """Refuse (ValueError) label rows that are not groupings as this class makes
        them: each set labelled by its group's smallest index, in its own merge class."""
        L = np.asarray(labels, dtype=np.int64)
        idx = np.arange(self.n_labels)
        if not ((L >= 0).all() and (L <= idx).all()
                and (np.take_along_axis(L, L, axis=1) == L).all()):
            raise ValueError("set labels that do not name their group's first set")
        if not (self._mclass[L] == self._mclass[idx]).all():
            raise ValueError("set labels that group sets which cannot merge")

    def initial_labels(self, X: np.ndarray) -> np.ndarray:
        k = np.asarray(X).shape[0]
        return np.tile(np.arange(self.n_labels, dtype=np.int64), (k, 1))

    def _read(self, X):
        """Centres and widths (k, S) in parameter units."""
        return X[:, self._cidx], X[:, self._widx]

    def _write(self, X, C, W):
        X = X.copy()
        X[:, self._cidx] = np.clip(C, self._clo, self._chi)
        X[:, self._widx] = np.clip(W, self._wlo, self._whi)
        return X

    def enforce(self, X: np.ndarray, labels: np.ndarray) -> np.ndarray:
        """Each merged group's centre and width set to the mean of its members."""
        X = np.asarray(X, dtype=float)
        labels = np.asarray(labels, dtype=np.int64)
        if self.n_labels == 0:
            return X.copy()
        C, W = self._read(X)
        return self._write(X, _group_mean(C, labels), _group_mean(W, labels))

    def combine(self, labels_a: np.ndarray, labels_b: np.ndarray) -> np.ndarray:
        """The union of two partitions: sets merged in either parent are merged."""
        a = np.atleast_2d(np.asarray(labels_a, dtype=np.int64))
        b = np.atleast_2d(np.asarray(labels_b, dtype=np.int64))
        a, b = np.broadcast_arrays(a, b)
        k, S = a.shape
        # b's partition is the components of the edges i ~ b[i]: add them to a's
        out = _union_rows(a, np.broadcast_to(np.arange(S), (k, S)), b, np.ones((k, S), bool))
        return out if np.ndim(labels_a) == 2 or np.ndim(labels_b) == 2 else out[0]

    def _normalised(self, C, W):
        """Centres and the paper's sigmas on the pool's range scaled to [0, 1]."""
        return (C - self._off) / self._span, W * self._scale / self._span

    def _grouping(self, Cn, Sn, L) -> np.ndarray:
        """Algorithm 1 on every pool of every row: group ids (k, S), pool p's groups
        numbered p * R + 0, 1, ... in the order of their centres."""
        k = Cn.shape[0]
        P, R, pad, valid = self._P, self._R, self._padi, self._valid
        Cp, Sp, Lp = Cn[:, pad], Sn[:, pad], L[:, pad]   # (k, P, R)
        order = np.lexsort((Lp, np.where(valid, Cp, np.inf)), axis=-1)
        Cs = np.take_along_axis(Cp, order, -1)
        Ss = np.take_along_axis(Sp, order, -1)
        # sequential leader grouping along the sorted sets
        G = np.zeros((k, P, R), dtype=np.int64)
        lc, ls, g = Cs[..., 0], Ss[..., 0], np.zeros((k, P), dtype=np.int64)
        for q in range(1, R):
            new = ~(distance(Cs[..., q], Ss[..., q], lc, ls) < self.rho_cutoff)
            g = g + new
            lc = np.where(new, Cs[..., q], lc)
            ls = np.where(new, Ss[..., q], ls)
            G[..., q] = g
        # back to set order
        Gp = np.take_along_axis(G, np.argsort(order, axis=-1), -1)
        gid = np.zeros((k, self.n_labels), dtype=np.int64)
        gid[:, self._pad[valid]] = (Gp + (np.arange(P) * R)[None, :, None])[:, valid]
        return gid

    def grouping(self, X: np.ndarray, labels: Optional[np.ndarray] = None) -> np.ndarray:
        """Algorithm 1's groups (k, S): each set's group number within its pool
        (0 for the group of the lowest centre, then 1, 2, ...). Changes nothing."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        L = self.initial_labels(X) if labels is None else np.atleast_2d(labels)
        Cn, Sn = self._normalised(*self._read(X))
        pool = np.repeat(np.arange(self._P), [len(p.sets) for p in self.layout.pools])
        return self._grouping(Cn, Sn, L) - pool * self._R

    def step(self, X: np.ndarray, labels: np.ndarray, rng: np.random.Generator):
        """Eqs 16-18 on every solution: (X, labels) -> (X', labels')."""
        X = np.asarray(X, dtype=float)
        L = np.asarray(labels, dtype=np.int64)
        k = X.shape[0]
        if self.n_labels == 0 or k == 0:
            return X.copy(), L.copy()
        X = self.enforce(X, L)
        C, W = self._read(X)
        Cn, Sn = self._normalised(C, W)
        P, R, pad, valid = self._P, self._R, self._padi, self._valid
        Lp = L[:, pad]
        gid = self._grouping(Cn, Sn, L)
        # eq 17: reference centre of each group (distinct sets count once)
        wt = 1.0 / _multiplicity(L)
        ref = _group_mean(Cn, gid, wt, n=max(P * R, self.n_labels))
        U = rng.random((k, self.n_labels))
        r3 = np.take_along_axis(U, L, axis=1)
        Cn = Cn + r3 * (ref - Cn)
        C = np.clip(Cn * self._span + self._off, self._clo, self._chi)
        Cn = (C - self._off) / self._span
        # eq 18: neighbours (by the new centres) inside one group
        Cp = Cn[:, pad]
        key = np.where(valid, Cp, np.inf)
        Gk = np.where(valid, gid[:, pad], np.iinfo(np.int64).max)
        order = np.lexsort((Lp, key, Gk), axis=-1)
        ids = np.take_along_axis(np.broadcast_to(self._pad, Cp.shape), order, -1)  # (k,P,R)
        a, b = ids[..., :-1], ids[..., 1:]
        ok = (a >= 0) & (b >= 0)
        a0, b0 = np.where(ok, a, 0), np.where(ok, b, 0)
        rows = np.arange(k)[:, None, None]
        same_g = gid[rows, a0] == gid[rows, b0]
        same_c = self._mclass[a0] == self._mclass[b0]
        dl = overlap(Cn[rows, a0], Sn[rows, a0], Cn[rows, b0], Sn[rows, b0])
        on = ok & same_g & same_c & (dl > self.delta_th)
        if on.any():
            L2 = _union_rows(L, a0.reshape(k, -1), b0.reshape(k, -1), on.reshape(k, -1))
            # the merged set: mean centre and width of the sets it joins
            C = _group_mean(C, L2, wt)
            W = _group_mean(W, L2, wt)
            L = L2
        X = self._write(X, C, W)
        return X, L

    # ------------------------------------------------------------ reading labels
    def groups(self, labels_row) -> List[List[SetRef]]:
        """The merged sets of one solution: groups of two or more SetRefs, by first member."""
        labels_row = np.asarray(labels_row, dtype=np.int64)
        out: Dict[int, List[SetRef]] = {}
        for i, lab in enumerate(labels_row):
            out.setdefault(int(lab), []).append(self.sets[i])
        return [g for _, g in sorted(out.items()) if len(g) >= 2]

    def merged(self, labels_row) -> List[List[Tuple[str, str]]]:
        """`groups` as (owner, term) pairs: what fzc.tune.writeback's `merged` takes."""
        return [[(r.owner, r.term) for r in g] for g in self.groups(labels_row)]

    def distinct(self, labels_row) -> int:
        """How many distinct sets a solution has (the paper: 20 of 50 for FLC2)."""
        return distinct_sets(self.layout, labels_row)["total"]


def _union_rows(labels, a, b, on):
    """Labels (k, S) after joining sets a[r, e] and b[r, e] of each row r where on[r, e].

    Labels stay "the smallest index of the group": each pass maps the larger root of
    every joined pair to the smaller (np.minimum.at), follows the pointers to their
    roots and relabels; it repeats until every joined pair shares a label.
    """
    L = labels.copy()
    k, S = L.shape
    if not on.any():
        return L
    rows = np.broadcast_to(np.arange(k)[:, None], on.shape)[on]
    ea, eb = np.asarray(a)[on], np.asarray(b)[on]
    off = rows * S
    base = np.tile(np.arange(S), (k, 1)).ravel()
    for _ in range(S + 1):
        Lf = L.ravel()
        la, lb = Lf[off + ea], Lf[off + eb]
        if np.array_equal(la, lb):
            break
        T = base.copy()
        np.minimum.at(T, off + np.maximum(la, lb), np.minimum(la, lb))
        T = T.reshape(k, S)
        for _ in range(S):
            nxt = np.take_along_axis(T, T, axis=1)
            if np.array_equal(nxt, T):
                break
            T = nxt
        L = np.take_along_axis(T, L, axis=1)
    return L


def distinct_sets(layout: SetLayout, labels_row) -> Dict[str, int]:
    """Distinct sets per pool owner of one solution, and their total ("total")."""
    labels_row = np.asarray(labels_row, dtype=np.int64)
    out: Dict[str, int] = {}
    start = 0
    for p in layout.pools:
        n = len(p.sets)
        out[p.owner] = len(set(labels_row[start:start + n].tolist()))
        start += n
    out["total"] = sum(out.values())
    return out
