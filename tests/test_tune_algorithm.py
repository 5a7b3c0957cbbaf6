"""fzc.tune.mgapso and fzc.tune.pso: ask/tell behaviour, the Structure hook,
checkpoint continuation, and a little optimisation."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fzc.errors import FzError
from fzc.tune import pareto
from fzc.tune.mgapso import MGAPSO, Settings
from fzc.tune.pso import PSO
from fzc.tune.structure import NoStructure, Structure


def zdt1(X):
    f1 = X[:, 0]
    g = 1.0 + 9.0 * X[:, 1:].sum(axis=1) / (X.shape[1] - 1)
    return np.column_stack([f1, g * (1.0 - np.sqrt(f1 / g))])


def run(opt, f, iters):
    for _ in range(iters):
        opt.tell(f(opt.ask()))
    return opt


def jsonable(d):
    """What a checkpoint writer does: arrays to lists, through JSON text and back."""
    def conv(v):
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, dict):
            return {k: conv(x) for k, x in v.items()}
        return v
    return json.loads(json.dumps(conv(d)))


class TieTwo:
    """Ties coordinates 0 and 1 (both take their mean) and records every call.
    Labels count the M-PSO steps of a lineage; crossover children get max + 100."""

    n_labels = 1

    def __init__(self):
        self.calls = []
        self.seen = {}  # position row -> label the structure gave it

    def _note(self, X, L):
        for x, l in zip(X, L):
            self.seen[tuple(x)] = int(l[0])

    def _tie(self, X):
        X = np.array(X, dtype=float)
        m = (X[:, 0] + X[:, 1]) / 2
        X[:, 0] = X[:, 1] = m
        return X

    def initial_labels(self, X):
        self.calls.append(("initial", X.shape))
        return np.zeros((X.shape[0], 1), dtype=np.int64)

    def enforce(self, X, labels):
        self.calls.append(("enforce", X.shape))
        X = self._tie(X)
        self._note(X, labels)
        return X

    def step(self, X, labels, rng):
        self.calls.append(("step", X.shape))
        X = self._tie(X)
        rng.random()  # a draw: checkpoints must carry it
        L = labels + 1
        self._note(X, L)
        return X, L

    def combine(self, a, b):
        self.calls.append(("combine", a.shape))
        assert a.shape == b.shape
        return np.maximum(a, b) + 100


LO4, HI4 = np.zeros(4), np.ones(4)


# ---------------------------------------------------------------- basics


def test_structure_protocol_and_no_structure():
    s = NoStructure()
    assert isinstance(s, Structure) and isinstance(TieTwo(), Structure)
    X = np.ones((3, 5))
    assert s.initial_labels(X).shape == (3, 0)
    assert s.enforce(X, s.initial_labels(X)) is X
    assert s.step(X, s.initial_labels(X), np.random.default_rng(0))[0] is X


def test_settings_are_validated():
    assert Settings().pop == 50 and Settings().chi == 0.7298 and Settings().groups == 5
    for bad in (dict(pop=2), dict(mutation="x"), dict(p_m=1.5), dict(guide="x"),
                dict(c1=-1.0), dict(pso_topology="x")):
        with pytest.raises(FzError):
            Settings(**bad)
    with pytest.raises(FzError):
        MGAPSO([0, 1], [1, 0], 2, np.random.default_rng(0))


def test_x0_seeds_one_individual_and_the_rest_is_uniform_in_bounds():
    lo, hi = np.array([-1.0, 0, 5]), np.array([1.0, 2, 6])
    opt = MGAPSO(lo, hi, 2, np.random.default_rng(1), Settings(pop=8), x0=[0.5, 9.0, 5.5])
    X = opt.ask()
    assert X.shape == (8, 3)
    np.testing.assert_array_equal(X[0], [0.5, 2.0, 5.5])  # clipped into the bounds
    assert ((X >= lo) & (X <= hi)).all()
    assert len(np.unique(X[1:], axis=0)) == 7


def test_tell_checks_the_shape():
    opt = MGAPSO(LO4, HI4, 2, np.random.default_rng(0), Settings(pop=6))
    with pytest.raises(ValueError):
        opt.tell(np.zeros((5, 2)))
    with pytest.raises(ValueError):
        opt.tell(np.zeros((6, 3)))


@pytest.mark.parametrize("cls", [MGAPSO, PSO])
def test_same_seed_same_run_and_other_seeds_differ(cls):
    f = zdt1
    a = run(cls(LO4, HI4, 2, np.random.default_rng(3), Settings(pop=10)), f, 15)
    b = run(cls(LO4, HI4, 2, np.random.default_rng(3), Settings(pop=10)), f, 15)
    c = run(cls(LO4, HI4, 2, np.random.default_rng(4), Settings(pop=10)), f, 15)
    for x, y in zip(a.front(), b.front()):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(a.ask(), b.ask())
    assert not np.array_equal(a.ask(), c.ask())
    assert a.iteration == 15 and a.evaluations == 150


# ---------------------------------------------------------------- checkpoints


@pytest.mark.parametrize("cls", [MGAPSO, PSO])
def test_checkpoint_continuation_is_bit_identical(cls):
    kw = {"weights": [1.0, 2.0]} if cls is PSO else {}
    mk = lambda seed, st: cls(LO4, HI4, 2, np.random.default_rng(seed), Settings(pop=10),
                              structure=st, **kw)
    whole = run(mk(7, TieTwo()), zdt1, 20)
    first = run(mk(7, TieTwo()), zdt1, 8)
    state = jsonable(first.state_dict())
    resumed = mk(999, TieTwo())  # another seed: the state must bring the generator's
    resumed.load_state_dict(state)
    assert resumed.iteration == 8 and resumed.evaluations == 80
    run(resumed, zdt1, 12)
    for x, y in zip(whole.front(), resumed.front()):
        assert x.dtype == y.dtype
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(whole.ask(), resumed.ask())
    assert json.dumps(jsonable(whole.state_dict())) == json.dumps(jsonable(resumed.state_dict()))


def test_checkpoint_from_other_settings_or_algorithm_is_refused():
    a = run(MGAPSO(LO4, HI4, 2, np.random.default_rng(0), Settings(pop=10)), zdt1, 2)
    d = a.state_dict()
    with pytest.raises(FzError, match="settings"):
        MGAPSO(LO4, HI4, 2, np.random.default_rng(0), Settings(pop=10, p_m=0.2)).load_state_dict(d)
    with pytest.raises(FzError, match="bounds"):
        MGAPSO(LO4, HI4 * 2, 2, np.random.default_rng(0), Settings(pop=10)).load_state_dict(d)
    with pytest.raises(FzError, match="algorithm"):
        PSO(LO4, HI4, 2, np.random.default_rng(0), Settings(pop=10)).load_state_dict(d)


# ---------------------------------------------------------------- behaviour


@pytest.mark.parametrize("cls", [MGAPSO, PSO])
def test_positions_stay_inside_the_bounds(cls):
    lo = np.array([0.0, -1.0, 2.0, 3.0])
    hi = np.array([1.0, 1.0, 2.5, 3.0])  # the last parameter is fixed

    def outward(X):  # pulls every coordinate to a wall
        return np.column_stack([-X.sum(axis=1), (X ** 2).sum(axis=1) - X[:, 1]])

    opt = cls(lo, hi, 2, np.random.default_rng(2), Settings(pop=12))
    for _ in range(40):
        X = opt.ask()
        assert ((X >= lo) & (X <= hi)).all()
        opt.tell(outward(X))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 3), st.floats(0.0, 0.5))
def test_bank_is_never_dominated_by_a_told_point_without_truncation(seed, m, p_bad):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(4, m))  # random linear objectives, some of them conflicting
    opt = MGAPSO(LO4, HI4, m, np.random.default_rng(seed), Settings(pop=8, bank_cap=10 ** 6))
    told = []
    for _ in range(12):
        X = opt.ask()
        F = np.round(X @ A, 2)  # rounding makes ties and duplicates
        F[rng.random(8) < p_bad] = np.nan
        opt.tell(F)
        told.append(F[np.isfinite(F).all(axis=1)])
        BX, B, _ = opt.front()
        T = np.concatenate(told)
        assert np.isfinite(B).all() and len(B) == len(np.unique(B, axis=0))
        assert not pareto.dominance_matrix(B).any()
        assert not (pareto.dominance_matrix(np.concatenate([T, B]))[:len(T), len(T):]).any()
        # and the bank holds every non-dominated objective vector told so far
        ff = np.unique(T[pareto.first_front(T)], axis=0)
        np.testing.assert_array_equal(np.unique(B, axis=0), ff)


def test_bank_is_a_capped_front():
    opt = MGAPSO(LO4, HI4, 2, np.random.default_rng(6), Settings(pop=10, bank_cap=7))
    for _ in range(30):
        X = opt.ask()
        F = zdt1(X)
        opt.tell(F)
        BX, B, _ = opt.front()
        assert 1 <= len(B) <= 7
        assert not pareto.dominance_matrix(B).any()
        assert not (pareto.dominance_matrix(np.concatenate([F, B]))[:10, 10:]).any()
        np.testing.assert_array_equal(zdt1(BX), B)  # entries keep their own objectives


def test_infeasible_rows_never_enter_the_bank():
    opt = MGAPSO(LO4, HI4, 2, np.random.default_rng(8), Settings(pop=10))
    opt.tell(np.full((10, 2), np.nan))  # nothing feasible at all
    assert len(opt.front()[1]) == 0
    for it in range(10):
        X = opt.ask()
        F = zdt1(X)
        F[::2] = [np.inf, 0.0] if it % 2 else [np.nan, np.nan]
        opt.tell(F)
        B = opt.front()[1]
        assert len(B) > 0 and np.isfinite(B).all()


def test_structure_hook_is_called_as_specified():
    st = TieTwo()
    pop = 10
    opt = MGAPSO(LO4, HI4, 2, np.random.default_rng(9), Settings(pop=pop), structure=st)
    assert st.calls == [("initial", (pop, 4)), ("enforce", (pop, 4))]
    for _ in range(15):
        st.calls.clear()
        X = opt.ask()
        assert (X[:, 0] == X[:, 1]).all()  # tied in every asked position
        opt.tell(zdt1(X))
        names = [c[0] for c in st.calls]
        # one step on the moved half, one enforce on the bred half
        assert ("step", (pop // 2, 4)) in st.calls and names.count("step") == 1
        assert ("enforce", (pop - pop // 2, 4)) in st.calls and names.count("enforce") == 1
        if len(opt.front()[0]) >= 2:
            assert ("combine", (pop - pop // 2, 1)) in st.calls
    # labels travel with positions into the bank
    BX, _, BL = opt.front()
    assert BL.shape == (len(BX), 1) and BL.dtype == np.int64
    assert [st.seen[tuple(x)] for x in BX] == BL[:, 0].tolist()
    assert BL.max() > 0


def test_two_bank_entries_breed_by_crossover():
    pop = 12
    opt = MGAPSO(np.full(3, -5.0), np.full(3, 5.0), 2, np.random.default_rng(11),
                 Settings(pop=pop, p_m=0.0))
    F = np.tile([[0.0, 1.0], [1.0, 0.0]], (pop // 2, 1))  # two distinct objective vectors
    X = opt.ask()
    opt.tell(F)
    BX = opt.front()[0]
    assert len(BX) == 2
    assert all(any(np.array_equal(b, x) for x in X) for b in BX)  # two asked points
    C = opt.ask()[opt._new]
    assert len(C) == pop - pop // 2
    lo, hi = BX.min(axis=0), BX.max(axis=0)
    assert ((C >= lo - 1e-12) & (C <= hi + 1e-12)).all()  # eq 6 blends, no mutation


def _one_entry_children(single):
    """The GA children of a one-entry bank (x0 = 0), no mutation, and the personal
    bests they may have been bred with (the first population, all evaluated)."""
    pop, n = 40, 20
    opt = MGAPSO(np.full(n, -10.0), np.full(n, 10.0), 2, np.random.default_rng(12),
                 Settings(pop=pop, p_m=0.0, single=single), x0=np.zeros(n))
    X0 = opt.ask()
    opt.tell(np.ones((pop, 2)))  # all equal: the bank keeps one (the oldest: x0)
    np.testing.assert_array_equal(opt.front()[0], np.zeros((1, n)))
    return opt.ask()[opt._new], X0


def _bred_with_a_pbest(C, PX):
    """Per child: does some personal best p hold every gene between 0 (the entry) and
    p's gene, as eq 6's blends of the two do?"""
    lo, hi = np.minimum(PX, 0.0), np.maximum(PX, 0.0)
    inside = (C[:, None, :] >= lo[None] - 1e-12) & (C[:, None, :] <= hi[None] + 1e-12)
    return inside.all(axis=2).any(axis=1)


def test_one_bank_entry_breeds_asexually_in_the_papers_reading():
    C, X0 = _one_entry_children("asexual")
    assert 0.8 * 2.0 < C.std() < 1.2 * 2.0  # sd 0.1 of the range (20)
    assert not _bred_with_a_pbest(C, X0).any()


def test_one_bank_entry_crosses_with_personal_bests():
    C, X0 = _one_entry_children("pbest")  # the default
    assert _bred_with_a_pbest(C, X0).all()
    assert C.std() > 0.5  # a blend with points spread over the box, not copies of 0
    C, X0 = _one_entry_children("mixed")  # half and half
    frac = _bred_with_a_pbest(C, X0).mean()
    assert 0.2 < frac < 0.8
    assert Settings().single == "pbest"
    with pytest.raises(FzError, match="single must be one of"):
        Settings(single="clone")


def test_mgapso_reaches_a_decent_front_on_zdt1():
    lo, hi = np.zeros(30), np.ones(30)
    opt = run(MGAPSO(lo, hi, 2, np.random.default_rng(0), Settings(pop=40)), zdt1, 150)
    hv = pareto.hypervolume(opt.front()[1], [1.1, 1.1])
    # the optimum is ~0.877 (0.8695 for NSGA-II with 25,000 evaluations); seeds 0-5
    # reach 0.60-0.76 here; random search with 6,000 points: 0
    assert hv > 0.5


def test_pso_converges_on_a_sphere():
    lo, hi = np.full(5, -5.0), np.full(5, 5.0)
    sphere = lambda X: (X ** 2).sum(axis=1)[:, None]
    for topo in ("ring", "global"):
        opt = run(PSO(lo, hi, 1, np.random.default_rng(1), Settings(pop=20, pso_topology=topo),
                      weights=[1.0]), sphere, 150)
        x, val, _ = opt.best()
        assert val < 1e-6 and np.abs(x).max() < 1e-2


def test_pso_minimises_the_weighted_sum_and_keeps_an_archive():
    lo, hi = np.full(2, -2.0), np.full(2, 2.0)
    f = lambda X: np.column_stack([(X ** 2).sum(1), ((X - 1) ** 2).sum(1)])
    opt = run(PSO(lo, hi, 2, np.random.default_rng(2), Settings(pop=16, bank_cap=10),
                  weights=[1.0, 3.0]), f, 80)
    x, val, _ = opt.best()
    np.testing.assert_allclose(x, [0.75, 0.75], atol=1e-3)  # argmin of f1 + 3 f2
    AX, AF, AL = opt.front()
    assert len(AF) == 10 and AL.shape == (10, 0)
    assert not pareto.dominance_matrix(AF).any()
    assert np.min(AF @ [1.0, 3.0]) == pytest.approx(val)  # the best is always kept
