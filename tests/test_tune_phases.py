"""The training phases as problems: objectives (eqs 19-24) from crafted arrays,
validation of the phase against the rule file, the tunable-vector mapping, and
the retry-then-infeasible rule."""

from __future__ import annotations

import shutil
from types import SimpleNamespace

import numpy as np
import pytest

from fzc.errors import FzError
from fzc.sim.steps import F_ARRIVAL, F_FINAL_DIST, F_L7DEV, F_PATH, I_COLLISIONS, I_SCANS, N_F, N_I
from fzc.sim.results import PopulationResult
from fzc.tune import phases
from fzc.tune.phases import PHASES, ProblemSpec, avoid_objectives, coordinate_objectives, \
    select_objectives

from conftest import ROOT, RULES

WORLDS = ROOT / "worlds"


def spec(name, rules_file=None, world=None, rules_dir=RULES):
    ph = PHASES[name]
    f = rules_file or RULES / {"avoid": "flc1_avoid.fz", "select": "flc1_select.fz",
                               "flc2": "flc2.fz"}[ph.role]
    return ProblemSpec.from_files(name, f, world or WORLDS / ph.world, rules_dir)


@pytest.fixture(scope="module")
def problems():
    return {n: spec(n).build() for n in PHASES}


# ---------------------------------------------------------------- objectives by hand


def _result(arrival, final, path=None, collisions=None, l7sum=None, scans=None,
            steps=None, max_steps=1500, v0=1.0, dt=0.5):
    """A PopulationResult from (P, n) arrays, as run_population would give."""
    arrival = np.asarray(arrival, dtype=float)
    P, n = arrival.shape
    resf = np.zeros((P, n, N_F))
    resi = np.zeros((P, n, N_I), dtype=np.int64)
    resf[:, :, F_ARRIVAL] = arrival
    resf[:, :, F_FINAL_DIST] = final
    resf[:, :, F_PATH] = 0 if path is None else path
    resf[:, :, F_L7DEV] = 0 if l7sum is None else l7sum
    resi[:, :, I_COLLISIONS] = 0 if collisions is None else collisions
    resi[:, :, I_SCANS] = 1 if scans is None else scans
    world = SimpleNamespace(max_steps=max_steps, robot=SimpleNamespace(speed=v0), dt=dt)
    st = np.full(P, max_steps) if steps is None else np.asarray(steps)
    return PopulationResult(world, resf, resi, st)


def test_avoid_objectives_are_mean_l7_deviation_and_inverse_steps():
    # candidate 0: 300 scans summing 1500 m of |L7 - D_BF| over 300 steps (f1 = 5, f2 = 1/300)
    # candidate 1: stopped at step 40 after 40 scans summing 80 m (f1 = 2, f2 = 1/40)
    r = _result([[np.nan], [np.nan]], [[0], [0]], l7sum=[[1500.0], [80.0]], scans=[[300], [40]],
                steps=[300, 40], max_steps=300)
    F = avoid_objectives(r)
    assert F.tolist() == [[5.0, 1 / 300], [2.0, 1 / 40]]


def test_avoid_objectives_of_a_run_that_never_scanned_are_not_finite():
    r = _result([[np.nan]], [[0]], l7sum=[[0.0]], scans=[[0]], steps=[0], max_steps=300)
    assert not np.isfinite(avoid_objectives(r)).all()


def test_select_penalty_applies_only_when_the_robot_ends_outside_d_miss():
    # 0: arrived (final distance on the d_miss circle, rounded a hair above it): no penalty
    # 1: never arrived, 20 m away: P = 1000 * 20 on both objectives
    # 2: never arrived but within d_miss (4 m): no penalty (eq 22: D_final <= D_miss)
    r = _result([[610.1], [np.nan], [np.nan]], [[5.0 + 1e-12], [20.0], [4.0]],
                path=[[305.0], [750.0], [300.0]], collisions=[[0], [3], [1]])
    F = select_objectives(r, d_miss=5.0)
    assert F.tolist() == [[0.0, 305.0], [3.0 + 20000.0, 750.0 + 20000.0], [1.0, 300.0]]


def test_coordinate_objectives_fill_robots_that_never_arrive():
    # 0: all arrive at 650.5, 660, 649, 655: f5 = 11, f6 = (649 + 660) / 2
    # 1: robot 2 never arrives, 30 m short at the cap 1500: T = 1500 + 30 / (1 * 0.5) = 1560
    r = _result([[650.5, 660.0, 649.0, 655.0], [700.0, np.nan, 690.0, 710.0]],
                [[5, 5, 5, 5], [5, 30.0, 5, 5]])
    F = coordinate_objectives(r)
    assert F.tolist() == [[11.0, 654.5], [1560.0 - 690.0, (690.0 + 1560.0) / 2]]


def test_eq24_weights_and_infeasible_weighted_sums(problems):
    assert PHASES["avoid"].weights == (0.1, 10.0)
    assert PHASES["select"].weights == (10.0, 0.1)
    assert PHASES["coordinate"].weights == (10.0, 0.1)
    p = problems["coordinate"]
    w = p.weighted(np.array([[1.0, 600.0], [np.inf, 1.0], [np.nan, 2.0]]))
    assert w[0] == pytest.approx(10 * 1.0 + 0.1 * 600.0)
    assert np.isinf(w[1]) and np.isinf(w[2])


def test_phase_defaults_follow_paper_gaps():
    assert [PHASES[n].iters for n in ("avoid", "select", "coordinate")] == [200, 200, 100]
    o = PHASES["avoid"].options()
    assert (o.switch, o.coordination, o.stop_on_clearance, o.d_bf) == ("avoid", False, 0.1, 10.0)
    assert PHASES["select"].options().coordination is False
    assert PHASES["coordinate"].options().coordination is True


# ---------------------------------------------------------------- the real problems


def test_select_tunes_direction_and_distance_sets_and_keeps_z_d_fixed(problems):
    p = problems["select"]
    assert p.names and all(n.split(".")[1] in ("theta_tgt", "dist") for n in p.names)
    assert not any("z_d" in n for n in p.names)
    assert len(p.names) == 12


def test_tunable_vector_maps_into_the_full_theta(problems):
    p = problems["coordinate"]
    k = p.kernel
    assert len(p.names) <= len(k.param_names)
    X = np.vstack([p.x0, p.lower])
    T = p.thetas(X)
    assert np.array_equal(T[0], k.theta)  # the file's values throughout
    fixed = np.setdiff1d(np.arange(len(k.param_names)), p.index)
    assert np.array_equal(T[1, fixed], k.theta[fixed])
    assert np.array_equal(T[1, p.index], p.lower)
    assert [k.param_names[i] for i in p.index] == list(p.names)


def test_a_value_the_run_left_within_rounding_noise_is_written_back_as_it_was(problems):
    """Eq 6's crossover of two parents sharing a gene, r a + (1 - r) a, is a only up to
    an ulp (30 -> 29.999999999999996 with this r): the written file keeps the file's
    own number there, and a value the run moved is written as it is."""
    from fzc.tune.run import solution_text

    p = problems["select"]
    j = p.names.index("select.dist.m_front.width")
    a, r = p.x0[j], 0.04271540387174851
    noisy = r * a + (1 - r) * a
    assert a == 30.0 and noisy != a  # the noise itself
    x = p.x0.copy()
    x[j] = noisy
    x[0] = p.x0[0] + 1e-6 * (p.upper[0] - p.lower[0])  # a real (small) move
    v = p.values(x)
    assert v["select.dist.m_front.width"] == 30.0 and v[p.names[0]] == x[0]
    text = solution_text(p, x, None, None, {"tuned by": "test"})
    assert "m_front = gauss(0, 30)\n" in text and "29.99999" not in text


def test_start_values_score_like_the_simulator_says(problems):
    from fzc.sim.scenario import run_episode

    p = problems["coordinate"]
    F = p.evaluate(p.x0[None, :])
    ep = run_episode(p.world, p.controllers, p.options, record=False)
    assert ep.all_arrived
    assert F[0, 0] == pytest.approx(ep.arrival_spread, abs=1e-9)
    assert F[0, 1] == pytest.approx((min(ep.arrivals) + max(ep.arrivals)) / 2, abs=1e-9)
    a = problems["avoid"].evaluate(problems["avoid"].x0[None, :])
    assert a[0, 1] == pytest.approx(1 / 300)  # the hand-set start follows all 300 steps


def test_a_population_is_scored_row_by_row_alike(problems):
    """One population call; each row's score is what it gets alone."""
    p = problems["select"]
    rng = np.random.default_rng(5)
    X = rng.uniform(p.lower, p.upper, (5, len(p.x0)))
    F = p.evaluate(X)
    assert F.shape == (5, 2)
    assert np.array_equal(F[3], p.evaluate(X[3:4])[0])


def test_a_failing_simulation_is_retried_once_then_infeasible(problems, monkeypatch):
    p = problems["select"]
    X = np.tile(p.x0, (3, 1))
    good = p.simulate(X)
    calls = []

    def flaky(Xs):
        calls.append(len(Xs))
        if len(calls) == 1:
            raise RuntimeError("a worker hiccup")
        return good[: len(Xs)]

    monkeypatch.setattr(p, "simulate", flaky)
    before = p.failures
    assert np.array_equal(p.evaluate(X), good)
    assert calls == [3, 3] and p.failures == before

    def broken(Xs):
        raise RuntimeError("always")

    monkeypatch.setattr(p, "simulate", broken)
    F = p.evaluate(X)
    assert np.isinf(F).all() and p.failures == before + 3


def test_non_finite_rows_are_run_again_then_scored_inf(problems, monkeypatch):
    p = problems["select"]
    X = np.tile(p.x0, (3, 1))
    runs = []

    def sim(Xs):
        runs.append(len(Xs))
        F = np.ones((len(Xs), 2))
        if len(runs) == 1:
            F[1, 0] = np.nan  # row 1 fails the first time only
            F[2, 1] = np.inf  # row 2 fails every time (alone it is row 1 of the retry)
        elif len(runs) == 2:
            F[1, 1] = np.inf
        return F

    monkeypatch.setattr(p, "simulate", sim)
    before = p.failures
    F = p.evaluate(X)
    assert runs == [3, 2]
    assert F[0].tolist() == [1, 1] and F[1].tolist() == [1, 1]
    assert np.isinf(F[2]).all() and p.failures == before + 1


# ---------------------------------------------------------------- validation


def test_a_phase_that_does_not_fit_the_rule_file_is_refused():
    with pytest.raises(FzError) as e:
        spec("avoid", rules_file=RULES / "flc2.fz").build()
    d = e.value.diagnostics[0]
    assert d.path.endswith("flc2.fz") and d.line > 0
    assert "phase avoid" in d.message and "L1" in d.message
    assert d.hint == "this system fits --phase coordinate"


def test_a_file_of_several_systems_names_them_and_says_how_to_pick_one(tmp_path):
    """Two systems that both fit: both named, with --system as the hint; none that fits:
    each system's own phase; --system with no such system: the file's systems; a file
    with no system: said so, at its first line."""
    flc2 = (RULES / "flc2.fz").read_text(encoding="utf-8")
    f = tmp_path / "two.fz"
    f.write_text(flc2 + "\n" + flc2.replace("system flc2:", "system other:"))
    with pytest.raises(FzError) as e:
        spec("coordinate", rules_file=f).build()
    d = e.value.diagnostics[0]
    assert "2 of this file's 2 systems fit it (flc2, other): name one" in d.message
    assert d.hint == "pick one with --system NAME, e.g. --system flc2" and d.line > 0
    with pytest.raises(FzError) as e:
        spec("avoid", rules_file=f).build()
    d = e.value.diagnostics[0]
    assert "none of this file's 2 systems (flc2, other) fits it" in d.message
    assert d.hint == "system flc2 fits --phase coordinate; system other fits --phase coordinate"
    with pytest.raises(FzError) as e:
        ProblemSpec.from_files("coordinate", f, WORLDS / "phase3.toml", RULES, "nosuch").build()
    assert "has no system 'nosuch' (its systems are flc2, other)" in str(e.value)
    empty = tmp_path / "empty.fz"
    empty.write_text("# nothing yet\n")
    with pytest.raises(FzError) as e:
        spec("coordinate", rules_file=empty).build()
    d = e.value.diagnostics[0]
    assert d.message.startswith("this file defines no system") and d.line == 1
    assert "0 systems" not in str(e.value)


def test_no_tunable_parameters_is_refused(tmp_path):
    text = (RULES / "flc2.fz").read_text(encoding="utf-8")
    cut = text[: text.index("  tune\n")]
    f = tmp_path / "flc2.fz"
    f.write_text(cut, encoding="utf-8")
    with pytest.raises(FzError) as e:
        spec("coordinate", rules_file=f).build()
    d = e.value.diagnostics[0]
    assert "no tunable parameters" in d.message and d.line > 0


def test_bounds_that_exclude_the_value_are_refused_with_their_line(tmp_path):
    text = (RULES / "flc2.fz").read_text(encoding="utf-8")
    text = text.replace("rule.*.alpha1, rule.*.alphan in [0, 2]",
                        "rule.*.alpha1, rule.*.alphan in [0, 0.2]")
    f = tmp_path / "flc2.fz"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(FzError) as e:
        spec("coordinate", rules_file=f).build()
    assert any("exclude the value" in d.message and d.line > 0 for d in e.value.diagnostics)


def test_missing_and_bad_worlds_are_refused(tmp_path):
    with pytest.raises(FzError, match="world file not found"):
        spec("select", world=tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[world]\nnmae = 'x'\n", encoding="utf-8")
    with pytest.raises(FzError) as e:
        spec("select", world=bad).build()
    assert e.value.diagnostics[0].path == str(bad)


def test_coordinate_needs_a_team():
    with pytest.raises(FzError, match="needs a team"):
        spec("coordinate", world=WORLDS / "phase2.toml").build()


def test_the_fixed_controllers_must_be_in_the_rules_folder(tmp_path):
    shutil.copy(RULES / "flc2.fz", tmp_path / "flc2.fz")
    with pytest.raises(FzError, match="flc1_avoid.fz is not in this folder"):
        spec("coordinate", rules_dir=tmp_path)


def test_spec_key_depends_on_texts_not_paths(tmp_path):
    a = spec("coordinate")
    shutil.copytree(RULES, tmp_path / "r")
    b = spec("coordinate", rules_file=tmp_path / "r" / "flc2.fz", rules_dir=tmp_path / "r")
    assert a.key == b.key
    (tmp_path / "r" / "flc1_select.fz").write_text(
        (RULES / "flc1_select.fz").read_text(encoding="utf-8") + "\n# edited\n",
        encoding="utf-8")
    c = spec("coordinate", rules_file=tmp_path / "r" / "flc2.fz", rules_dir=tmp_path / "r")
    assert c.key != a.key
    assert spec("select").key != a.key


def test_unknown_phase_is_refused():
    with pytest.raises(FzError, match="--phase is one of"):
        phases.phase("fly")


# ---------------------------------------------------------------- several worlds

# a small second world for phases avoid and select: a square obstacle between a
# start and a target 60 m apart, a short cap, its own d_miss (the penalty is per world)
SMALL = """# a small world: one square between start and target
[world]
name = "small"
size = [120, 120]
dt = 0.5
max_steps = 160
seed = 3

[[obstacle]]
type = "polygon"
points = [[50, 50], [62, 50], [62, 62], [50, 62]]

[scenario]
target = [90, 90]
d_miss = 3
starts = [[30, 30, 0.7854]]
"""


@pytest.fixture(scope="module")
def small_world(tmp_path_factory):
    p = tmp_path_factory.mktemp("worlds") / "small.toml"
    p.write_text(SMALL, encoding="utf-8")
    return p


def _rows(p, n, seed):
    rng = np.random.default_rng(seed)
    return np.vstack([p.x0, rng.uniform(p.lower, p.upper, (n, len(p.x0)))])


@pytest.mark.parametrize("name", ["avoid", "select"])
def test_objectives_over_two_worlds_are_the_mean_or_max_of_the_single_world_ones(
        name, small_world):
    a = WORLDS / PHASES[name].world
    pa = spec(name, world=a).build()
    pb = spec(name, world=small_world).build()
    X = _rows(pa, 5, seed=13)
    Fa, Fb = pa.evaluate(X), pb.evaluate(X)
    assert np.isfinite(Fa).all() and np.isfinite(Fb).all()
    assert not np.array_equal(Fa, Fb)  # the worlds score differently
    mean = phases.problem(name, pa.spec.tuned.path, [a, small_world], RULES)
    worst = phases.problem(name, pa.spec.tuned.path, [a, small_world], RULES, aggregate="max")
    assert [w.name for w in mean.worlds] == ["phase1" if name == "avoid" else "phase2", "small"]
    assert mean.evaluate(X).tolist() == ((Fa + Fb) / 2).tolist()
    assert worst.evaluate(X).tolist() == np.maximum(Fa, Fb).tolist()
    assert np.array_equal(mean.per_world(X), np.stack([Fa, Fb]))
    # the order of the worlds does not change a mean of two, nor a max
    ba = phases.problem(name, pa.spec.tuned.path, [small_world, a], RULES)
    assert ba.evaluate(X).tolist() == mean.evaluate(X).tolist()


def test_the_select_penalty_is_taken_per_world_with_its_own_d_miss(small_world, monkeypatch):
    """Robots ending 4 m short: no penalty in a d_miss = 5 world, 4000 in the small
    world's d_miss = 3; the mean carries half of it."""
    p = phases.problem("select", RULES / "flc1_select.fz", [WORLDS / "phase2.toml", small_world],
                       RULES)
    assert [w.scenario.d_miss for w in p.worlds] == [5.0, 3.0]
    r = _result([[np.nan]], [[4.0]], path=[[100.0]], collisions=[[2]])
    from fzc.sim import scenario

    monkeypatch.setattr(scenario, "run_population", lambda *a, **k: r)
    assert p.per_world(p.x0[None, :]).tolist() == [[[2.0, 100.0]], [[4002.0, 4100.0]]]
    assert p.evaluate(p.x0[None, :]).tolist() == [[2002.0, 2100.0]]


def test_aggregate_by_hand_and_non_finite_worlds():
    F = np.array([[[1.0, 2.0], [np.inf, 1.0]], [[3.0, 1.0], [0.0, np.nan]]])
    assert phases.aggregate(F, "mean")[0].tolist() == [2.0, 1.5]
    assert phases.aggregate(F, "max")[0].tolist() == [3.0, 2.0]
    for how in ("mean", "max"):
        assert not np.isfinite(phases.aggregate(F, how)[1]).any()
    with pytest.raises(FzError, match="--aggregate is one of mean, max"):
        phases.aggregate(F, "median")


def test_one_world_keeps_the_single_world_problem_and_key(small_world):
    one = spec("select")
    assert one.worlds == (one.world,)
    listed = ProblemSpec.from_files("select", RULES / "flc1_select.fz",
                                    [WORLDS / "phase2.toml"], RULES)
    assert listed == one and listed.key == one.key
    assert ProblemSpec.from_files("select", RULES / "flc1_select.fz", WORLDS / "phase2.toml",
                                  RULES, aggregate="max").key == one.key  # max of one = mean
    # a spec built the old way, with one Source, is the same
    assert ProblemSpec(one.phase, one.tuned, one.fixed, one.world, one.system) == one


def test_the_key_holds_every_world_in_order_and_the_aggregate(small_world):
    f = RULES / "flc1_select.fz"
    a, b = WORLDS / "phase2.toml", small_world
    ab = ProblemSpec.from_files("select", f, [a, b], RULES)
    keys = {ab.key, ProblemSpec.from_files("select", f, [b, a], RULES).key,
            ProblemSpec.from_files("select", f, [a, b], RULES, aggregate="max").key,
            ProblemSpec.from_files("select", f, [a, b, b], RULES).key, spec("select").key}
    assert len(keys) == 5
    moved = small_world.parent / "moved.toml"
    moved.write_text(SMALL, encoding="utf-8")
    assert ProblemSpec.from_files("select", f, [a, moved], RULES).key == ab.key  # texts, not paths


def test_a_bad_world_in_the_list_is_refused_naming_it(tmp_path, small_world):
    f2 = RULES / "flc2.fz"
    w3 = WORLDS / "phase3.toml"
    with pytest.raises(FzError) as e:
        ProblemSpec.from_files("coordinate", f2, [w3, small_world], RULES).build()
    d = e.value.diagnostics[0]
    assert "needs a team" in d.message and d.path == str(small_world)
    assert d.line == SMALL.splitlines().index("starts = [[30, 30, 0.7854]]") + 1
    assert d.source_line.startswith("starts") and f"{small_world}:{d.line}:1:" in d.render()
    bad = tmp_path / "bad.toml"
    bad.write_text("[world]\nnmae = 'x'\n", encoding="utf-8")
    with pytest.raises(FzError) as e:
        phases.problem("select", RULES / "flc1_select.fz", [WORLDS / "phase2.toml", bad], RULES)
    assert e.value.diagnostics[0].path == str(bad) and e.value.diagnostics[0].line == 2
    with pytest.raises(FzError, match="world file not found") as e:
        phases.problem("select", RULES / "flc1_select.fz",
                       [WORLDS / "phase2.toml", tmp_path / "none.toml"], RULES)
    assert e.value.diagnostics[0].path == str(tmp_path / "none.toml")
    with pytest.raises(FzError, match="at least one world"):
        phases.problem("select", RULES / "flc1_select.fz", [], RULES)
    with pytest.raises(FzError, match="--aggregate is one of"):
        phases.problem("select", RULES / "flc1_select.fz", [WORLDS / "phase2.toml"], RULES,
                       aggregate="min")


TRIANGLES = """\
system flc2: tsk 0
  input D1 in [0, 500] m
    near = triangle(0, 0, 250)
    far = triangle(250, 500, 500)
  input Dn in [0, 500] m
    near = triangle(0, 0, 250)
    far = trapezoid(200, 300, 500, 500)
  input v1 in [0.5, 1.5] m/s
    low = triangle(0.5, 0.5, 1.5)
  input vn in [0.5, 1.5] m/s
    low = triangle(0.5, 0.5, 1.5)
  input dD in [0, 500] m
    small = rectangle(0, 100)
  output alpha1 in [0.5, 1.5]
  output alphan in [0.5, 1.5]
  rule: if D1 is near and Dn is near then alpha1 = 1, alphan = 1
  rule: if D1 is far and Dn is far and v1 is low and vn is low and dD is small then alpha1 = 1.2, alphan = 0.8
  tune
    D1.*.* in range
    Dn.far.top_left in [100, 400]
    dD.small.* in range
"""


def test_a_triangles_vertices_are_evaluated_and_written_in_order(tmp_path):
    """Every parameter moves on its own, so a run wrote triangle(1.499, 0.61, 1.05)
    (no set at all) into a rule file; the vertices of triangles, trapezoids and
    rectangles are now scored and written in order, fixed vertices kept."""
    from fzc.tune.run import solution_text

    f = tmp_path / "flc2.fz"
    f.write_text(TRIANGLES)
    p = spec("coordinate", rules_file=f).build()
    x = p.x0.copy()
    at = {n.split(".", 1)[1]: i for i, n in enumerate(p.names)}
    x[at["D1.near.left"]], x[at["D1.near.top"]], x[at["D1.near.right"]] = 400, 10, 200
    x[at["Dn.far.top_left"]] = 100  # below the fixed left vertex 200: held at it
    x[at["dD.small.start"]], x[at["dD.small.end"]] = 300, 50
    T = p.thetas(x[None, :])[0]
    v = p.values(x)
    theta = dict(zip(p.kernel.param_names, T))
    assert [theta[f"flc2.D1.near.{k}"] for k in ("left", "top", "right")] == [10, 200, 400]
    assert [v[f"flc2.D1.near.{k}"] for k in ("left", "top", "right")] == [10, 200, 400]
    assert theta["flc2.Dn.far.left"] == 200 and v["flc2.Dn.far.top_left"] == 200
    assert (v["flc2.dD.small.start"], v["flc2.dD.small.end"]) == (50, 300)
    text = solution_text(p, x, None, None, {"tuned by": "test"})
    assert "near = triangle(10, 200, 400)" in text and "small = rectangle(50, 300)" in text
    assert np.array_equal(p.thetas(p.x0[None, :])[0], p.kernel.theta)  # in order: as is
