"""The run loop: ask -> evaluate -> tell, checkpoints that resume exactly, the
fingerprint that ties a checkpoint to its run, the history, the chosen solution
and the files written."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fzc.errors import FzError
from fzc.tune import checkpoint as ckpt
from fzc.tune.phases import ProblemSpec
from fzc.tune.run import (Algorithm, RunConfig, choose, header, history_csv, solution_text,
                          tune, write_outputs)

from conftest import ROOT, RULES


class RandomSearch:
    """A stand-in optimiser with the contract's interface: uniform samples, the
    non-dominated archive of everything seen as its front."""

    algorithm = "random"

    def __init__(self, lower, upper, n_obj, rng, pop):
        self.lower, self.upper, self.n_obj, self.rng, self.pop = lower, upper, n_obj, rng, pop
        self.iteration = self.evaluations = 0
        self._X = rng.uniform(lower, upper, (pop, len(lower)))
        self._AX, self._AF = np.zeros((0, len(lower))), np.zeros((0, n_obj))

    def ask(self):
        return self._X.copy()

    def tell(self, F):
        F = np.asarray(F, dtype=float)
        ok = np.all(np.isfinite(F), axis=1)
        X = np.vstack([self._AX, self._X[ok]])
        G = np.vstack([self._AF, F[ok]])
        keep = [i for i in range(len(G))
                if not any(np.all(G[j] <= G[i]) and np.any(G[j] < G[i]) for j in range(len(G)))]
        self._AX, self._AF = X[keep], G[keep]
        self._X = self.rng.uniform(self.lower, self.upper, self._X.shape)
        self.iteration += 1
        self.evaluations += self.pop

    def front(self):
        return self._AX.copy(), self._AF.copy(), np.zeros((len(self._AF), 0), dtype=np.int64)

    def state_dict(self):
        return {"X": self._X, "AX": self._AX, "AF": self._AF, "it": self.iteration,
                "ev": self.evaluations, "rng": self.rng.bit_generator.state}

    def load_state_dict(self, d):
        self._X, self._AX, self._AF = d["X"], d["AX"], d["AF"]
        self.iteration, self.evaluations = d["it"], d["ev"]
        self.rng.bit_generator.state = d["rng"]


def random_factory(name, problem, pop, rng):
    return Algorithm(RandomSearch(problem.lower, problem.upper, problem.n_obj, rng, pop))


@pytest.fixture(scope="module")
def problem():
    return ProblemSpec.from_files("select", RULES / "flc1_select.fz",
                                  ROOT / "worlds" / "phase2.toml", RULES).build()


# ---------------------------------------------------------------- checkpoint encoding


def test_checkpoint_round_trips_exact_bits_and_types():
    rng = np.random.default_rng(7)
    rng.random(3)
    state = {"a": np.array([[0.1, -np.inf], [np.nan, 1e-300]]), "i": np.arange(4, dtype=np.int64),
             "b": np.array([True, False]), "empty": np.zeros((0, 3)), "t": (1, "x", 2.5),
             "s": np.float64(0.30000000000000004), "n": None, "big": 2 ** 127 + 3,
             "inf": float("inf"), "rng": rng.bit_generator.state,
             "__dict__": {"nested": [1, (2, 3)]}}
    back = ckpt.decode(json.loads(ckpt.dumps("fp", state))["state"])
    assert back.keys() == state.keys()
    for k in ("a", "i", "b", "empty"):
        assert back[k].dtype == state[k].dtype and back[k].shape == state[k].shape
        assert back[k].tobytes() == state[k].tobytes()
    assert back["t"] == (1, "x", 2.5) and back["s"] == state["s"] and type(back["s"]) is np.float64
    assert back["big"] == 2 ** 127 + 3 and back["n"] is None and back["inf"] == float("inf")
    assert back["__dict__"] == {"nested": [1, (2, 3)]}
    r2 = np.random.default_rng()
    r2.bit_generator.state = back["rng"]
    assert np.array_equal(r2.random(5), rng.random(5))


def test_checkpoint_of_another_run_is_refused(tmp_path):
    p = tmp_path / "c.json"
    ckpt.save(p, "aaa", {"x": 1})
    assert ckpt.load(p, "aaa") == {"x": 1}
    with pytest.raises(FzError, match="different run") as e:  # no parts: what may differ
        ckpt.load(p, "bbb", lambda then: [] if then is None else ["?"])
    assert "rule files, worlds, aggregate" in e.value.diagnostics[0].message
    p.write_text("{not json", encoding="utf-8")
    with pytest.raises(FzError, match="not a checkpoint"):
        ckpt.load(p, "aaa")
    with pytest.raises(FzError, match="no checkpoint"):
        ckpt.load(tmp_path / "none.json", "aaa")


# ---------------------------------------------------------------- the loop


@pytest.mark.parametrize("algorithm", ["stand-in", "mgapso", "pso"])
def test_resumed_run_equals_uninterrupted(problem, tmp_path, algorithm):
    factory = random_factory if algorithm == "stand-in" else None
    name = "mgapso" if algorithm == "stand-in" else algorithm
    full = tune(problem, RunConfig(name, pop=6, iters=5, seed=4), factory=factory,
                checkpoint=str(tmp_path / "a.json"))
    tune(problem, RunConfig(name, pop=6, iters=2, seed=4), factory=factory,
         checkpoint=str(tmp_path / "b.json"))
    resumed = tune(problem, RunConfig(name, pop=6, iters=5, seed=4), factory=factory,
                   checkpoint=str(tmp_path / "b.json"), resume=True)
    assert resumed.resumed_from == 2 and resumed.iteration == 5
    assert full.X.tobytes() == resumed.X.tobytes() and full.F.tobytes() == resumed.F.tobytes()
    assert full.history == resumed.history and len(full.history) == 5
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def test_resume_refuses_a_different_seed_or_algorithm(problem, tmp_path):
    c = str(tmp_path / "c.json")
    tune(problem, RunConfig("mgapso-plain", pop=4, iters=1, seed=1), checkpoint=c)
    # the refusal says what differs, and only that
    with pytest.raises(FzError) as e:
        tune(problem, RunConfig("mgapso-plain", pop=4, iters=2, seed=2), checkpoint=c,
             resume=True)
    assert e.value.diagnostics[0].message.endswith("different run: --seed is 2 here, 1 in "
                                                   "that run")
    with pytest.raises(FzError, match="different run: --algorithm is mgapso here, "
                                      "mgapso-plain in that run\n"):
        tune(problem, RunConfig("mgapso", pop=4, iters=2, seed=1), checkpoint=c, resume=True)
    with pytest.raises(FzError, match="different run: --pop is 6 here, 4 in that run"):
        tune(problem, RunConfig("mgapso-plain", pop=6, iters=2, seed=1), checkpoint=c,
             resume=True)


def test_history_rows_follow_the_front(problem):
    seen = []

    def evaluate(X):
        F = problem.evaluate(X)
        seen.append(F)
        return F

    r = tune(problem, RunConfig("mgapso-plain", pop=4, iters=3, seed=9), evaluate=evaluate)
    assert [h["iteration"] for h in r.history] == [1, 2, 3]
    assert [h["evaluations"] for h in r.history] == [4, 8, 12]
    last = r.history[-1]
    assert last["front_size"] == len(r.F)
    assert last["best_f3"] == r.F[:, 0].min() and last["best_f4"] == r.F[:, 1].min()
    assert last["best_weighted"] == problem.weighted(r.F).min()
    # the bank keeps the best weighted sum ever evaluated (it holds the first front)
    allF = np.vstack(seen)
    assert last["best_weighted"] == problem.weighted(allF).min()
    text = history_csv(problem, r.history)
    assert text.splitlines()[0] == "iteration,evaluations,front_size,best_f3,best_f4,best_weighted"
    assert "/s" not in text and len(text.splitlines()) == 4


def test_choose_takes_the_smallest_weighted_sum_ties_to_the_lower_index(problem):
    # select: 10 f3 + 0.1 f4
    F = np.array([[1.0, 300.0], [0.0, 310.0], [0.0, 310.0], [np.inf, 0.0]])
    assert choose(problem, F) == 1
    assert choose(problem, np.array([[np.inf, 1.0], [2.0, 1.0]])) == 1


def test_ctrl_c_raises_interrupted_with_the_last_saved_iteration(problem, tmp_path):
    from fzc.tune.run import Interrupted

    c = str(tmp_path / "c.json")

    def hit(i):
        if i == 2:
            raise KeyboardInterrupt

    with pytest.raises(Interrupted) as e:
        tune(problem, RunConfig("mgapso-plain", pop=4, iters=5, seed=3), checkpoint=c,
             on_iteration=hit)
    assert e.value.iteration == 2
    r = tune(problem, RunConfig("mgapso-plain", pop=4, iters=5, seed=3), checkpoint=c,
             resume=True)
    ref = tune(problem, RunConfig("mgapso-plain", pop=4, iters=5, seed=3))
    assert r.F.tobytes() == ref.F.tobytes() and r.history == ref.history


def test_a_shorter_front_removes_only_the_solutions_an_earlier_front_csv_lists(problem,
                                                                             tmp_path):
    """--front DIR again with a shorter front: the earlier run's extra solution files
    go (its front.csv lists them); a file of the user's named like one (solution-999.fz)
    stays, and so does everything in a folder whose front.csv fzc did not write."""
    from dataclasses import replace

    cfg = RunConfig("mgapso-plain", pop=4, iters=1, seed=5)
    r = tune(problem, cfg)

    def front(k):
        return replace(r, X=np.repeat(r.X[:1], k, 0), F=np.repeat(r.F[:1], k, 0),
                       labels=np.repeat(r.labels[:1], k, 0), chosen=0)

    d = tmp_path / "front"
    write_outputs(problem, front(3), cfg, str(tmp_path / "out.fz"), front_dir=str(d))
    assert (d / "solution-002.fz").is_file()
    (d / "solution-999.fz").write_text("mine\n")
    write_outputs(problem, front(1), cfg, str(tmp_path / "out.fz"), front_dir=str(d))
    names = sorted(p.name for p in d.iterdir())
    assert names == ["front.csv", "front.png", "solution-000.fz", "solution-999.fz"], names
    assert (d / "solution-999.fz").read_text() == "mine\n"
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "front.csv").write_text("a,b\n1,solution-001.fz\n")
    (mine / "solution-001.fz").write_text("mine\n")
    write_outputs(problem, front(1), cfg, str(tmp_path / "out.fz"), front_dir=str(mine))
    assert (mine / "solution-001.fz").read_text() == "mine\n"


def test_outputs_are_deterministic_and_carry_no_paths(problem, tmp_path):
    cfg = RunConfig("mgapso", pop=4, iters=2, seed=5)
    outs = []
    for k in ("a", "b"):
        r = tune(problem, cfg)
        d = tmp_path / k
        d.mkdir()
        w = write_outputs(problem, r, cfg, str(d / "out.fz"), front_dir=str(d / "front"))
        outs.append(w)
    a, b = outs
    for x, y in zip([a.out, a.history] + a.front, [b.out, b.history] + b.front):
        if x.endswith(".png"):
            continue
        assert open(x, "rb").read() == open(y, "rb").read(), x
    text = open(a.out, encoding="utf-8").read()
    assert str(tmp_path) not in text and str(ROOT) not in text
    assert "algorithm: mgapso" in text and "seed: 5" in text and "phase: select" in text
    assert "source: flc1_select.fz" in text
    from fzc.module import load

    m = load(a.out)  # the written file is a valid rule file
    assert m.system("select")
    rows = open(a.front[-2], encoding="utf-8").read().splitlines()
    assert rows[0] == "index,f3,f4,weighted,chosen,file"
    assert sum(r.split(",")[4] == "1" for r in rows[1:]) == 1


def test_progress_plain_lines_off_a_terminal_and_nothing_when_quiet(problem):
    import io

    from fzc.tune import progress

    buf = io.StringIO()
    p = progress.make(quiet=False, stream=buf)
    assert isinstance(p, progress.PlainProgress)
    tune(problem, RunConfig("mgapso-plain", pop=4, iters=2, seed=1), progress=p)
    lines = buf.getvalue().splitlines()
    assert lines[0] == "select / mgapso-plain: iteration 0 of 2"
    assert lines[1].startswith("iteration 1/2: 4 evaluations (") and "/s), front " in lines[1]
    assert "best f3 " in lines[2] and "weighted " in lines[2] and len(lines) == 3
    q = io.StringIO()
    tune(problem, RunConfig("mgapso-plain", pop=4, iters=2, seed=1),
         progress=progress.make(quiet=True, stream=q))
    assert q.getvalue() == ""


# ---------------------------------------------------------------- several worlds

SMALL = """[world]
name = "small"
size = [120, 120]
max_steps = 160

[[obstacle]]
type = "polygon"
points = [[50, 50], [62, 50], [62, 62], [50, 62]]

[scenario]
target = [90, 90]
d_miss = 3
starts = [[30, 30, 0.7854]]
"""


@pytest.fixture(scope="module")
def two_worlds(tmp_path_factory):
    d = tmp_path_factory.mktemp("w")
    (d / "small.toml").write_text(SMALL, encoding="utf-8")
    return [ROOT / "worlds" / "phase2.toml", d / "small.toml"]


def _select(worlds, aggregate="mean"):
    return ProblemSpec.from_files("select", RULES / "flc1_select.fz", worlds, RULES,
                                  aggregate=aggregate).build()


def test_resume_refuses_another_world_list(two_worlds, tmp_path):
    c = str(tmp_path / "c.json")
    cfg = RunConfig("mgapso-plain", pop=4, iters=1, seed=1)
    both = _select(two_worlds)
    tune(both, cfg, checkpoint=c)
    more = RunConfig("mgapso-plain", pop=4, iters=2, seed=1)
    for other, why in ((_select(two_worlds[:1]), "the worlds differ (1 here, 2 in that run)"),
                       (_select(two_worlds[::-1]), "the worlds are in another order"),
                       (_select(two_worlds, aggregate="max"),
                        "the aggregate over the worlds is max here, mean in that run"),
                       (_select(two_worlds + two_worlds[1:]),
                        "the worlds differ (3 here, 2 in that run)")):
        with pytest.raises(FzError, match="different run") as e:
            tune(other, more, checkpoint=c, resume=True)
        assert e.value.diagnostics[0].message.endswith(f"different run: {why}")
    edited = two_worlds[1].parent / "edited.toml"
    edited.write_text(two_worlds[1].read_text() + "# edited\n")
    with pytest.raises(FzError) as e:
        tune(_select([two_worlds[0], edited]), more, checkpoint=c, resume=True)
    assert e.value.diagnostics[0].message.endswith(f"different run: the world {edited} differs")
    r = tune(_select(two_worlds), more, checkpoint=c, resume=True)  # the same list resumes
    assert r.resumed_from == 1 and r.iteration == 2


def test_the_header_names_every_world_by_file_name(two_worlds, tmp_path):
    p = _select(two_worlds, aggregate="max")
    cfg = RunConfig("mgapso-plain", pop=4, iters=1, seed=2)
    w = write_outputs(p, tune(p, cfg), cfg, str(tmp_path / "out.fz"))
    text = open(w.out, encoding="utf-8").read()
    assert "# worlds: phase2.toml, small.toml\n" in text
    assert "# aggregate: max of each objective over the 2 worlds\n" in text
    assert str(tmp_path) not in text and str(ROOT) not in text and "# world:" not in text
    hist = open(w.history, encoding="utf-8").read().splitlines()
    assert hist[0] == "iteration,evaluations,front_size,best_f3,best_f4,best_weighted"
    one = _select(two_worlds[:1])
    text1 = solution_text(one, one.x0, None, None, header(one, cfg, [0.0, 1.0]))
    assert "# world: phase2.toml\n" in text1 and "aggregate" not in text1


def test_chunks_of_a_population_score_as_the_whole_on_every_world(two_worlds):
    """What a dask task does (its chunk on every world) gives the in-process bits."""
    from fzc.tune.dist import evaluate_chunk

    p = _select(two_worlds)
    rng = np.random.default_rng(3)
    X = rng.uniform(p.lower, p.upper, (5, len(p.x0)))
    whole = p.evaluate(X)
    parts = np.vstack([evaluate_chunk(p.spec, X[:2]), evaluate_chunk(p.spec, X[2:])])
    assert parts.tobytes() == whole.tobytes()


def test_an_edited_checkpoint_is_refused_naming_its_file(problem, tmp_path):
    """The algorithm's own check of its state (another algorithm's, say) names the
    checkpoint, as every other damaged-checkpoint error does."""
    c = tmp_path / "c.json"
    tune(problem, RunConfig("mgapso", pop=4, iters=1, seed=1), checkpoint=str(c))
    text = c.read_text(encoding="utf-8")
    assert text.count('"mgapso"') >= 1
    c.write_text(text.replace('"mgapso"', '"pso"'), encoding="utf-8")
    with pytest.raises(FzError) as e:
        tune(problem, RunConfig("mgapso", pop=4, iters=2, seed=1), checkpoint=str(c),
             resume=True)
    d = e.value.diagnostics[0]
    assert d.path == str(c) and d.message.startswith("cannot resume: the checkpoint is of "
                                                      "algorithm 'pso'"), d.render()
