"""Fitness on a dask.distributed cluster (a LocalCluster of 2 worker processes):
the same result as in-process, bit for bit, even when a worker is killed in
the middle of a run. Slowest file of the tune tests (~15-25 s: the cluster
starts and each worker process loads the compiled simulator)."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from fzc.errors import FzError  # noqa: E402
from fzc.tune.dist import DaskEvaluator, LocalEvaluator, evaluate_chunk  # noqa: E402
from fzc.tune.phases import ProblemSpec  # noqa: E402
from fzc.tune.run import RunConfig, tune  # noqa: E402

from conftest import ROOT, RULES  # noqa: E402

CFG = RunConfig("mgapso", pop=6, iters=3, seed=8)


@pytest.fixture(scope="module")
def spec():
    return ProblemSpec.from_files("coordinate", RULES / "flc2.fz", ROOT / "worlds" / "phase3.toml",
                                  RULES)


@pytest.fixture(scope="module")
def reference(spec):
    problem = spec.build()
    return problem, tune(problem, CFG, evaluate=LocalEvaluator(problem))


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=40)
    c = distributed.Client(cluster, set_as_default=False)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def _same(a, b):
    assert a.X.tobytes() == b.X.tobytes() and a.F.tobytes() == b.F.tobytes()
    assert a.labels.tobytes() == b.labels.tobytes() and a.history == b.history


def test_the_task_is_picklable_and_carries_texts_only(spec):
    import pickle

    back = pickle.loads(pickle.dumps((evaluate_chunk, spec)))
    assert back[1] == spec and back[1].key == spec.key
    assert spec.tuned.text.startswith("#") and spec.world.text


def test_dask_gives_the_in_process_result(spec, reference, client):
    problem, ref = reference
    ev = DaskEvaluator(spec, client=client)
    assert ev.chunks == 2
    got = tune(problem, CFG, evaluate=ev)
    _same(got, ref)
    assert ev.failures == 0


class _KillAWorker(DaskEvaluator):
    """Kills one worker process right after the first chunks are submitted (the
    workers are still building the problem then: the kill lands mid-task)."""

    killed = None

    def _submit(self, Xc):
        fut = super()._submit(Xc)
        if self.killed is None:
            pids = self.client.run(os.getpid)
            addr = sorted(pids)[0]
            self.killed = pids[addr]
            os.kill(self.killed, signal.SIGKILL)
        return fut


def test_a_worker_killed_mid_run_changes_nothing(spec, reference, client):
    problem, ref = reference
    ev = _KillAWorker(spec, client=client, chunks=3)
    got = tune(problem, CFG, evaluate=ev)
    assert ev.killed is not None
    _same(got, ref)
    assert ev.failures == 0
    client.wait_for_workers(2, timeout=60)  # the nanny brings the worker back


def test_a_chunk_that_keeps_failing_is_scored_infeasible(spec, client):
    class Broken(DaskEvaluator):
        def _submit(self, Xc):
            return self.client.submit(_always_fails, Xc, pure=False)

    problem = spec.build()
    ev = Broken(spec, client=client)
    F = ev(np.tile(problem.x0, (4, 1)))
    assert F.shape == (4, 2) and np.isinf(F).all() and ev.failures == 4


def _always_fails(X):
    raise RuntimeError("simulated crash")


try:  # the workers cannot import this test module: send its functions by value
    import sys

    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
except (ImportError, AttributeError, ValueError):
    pass


def test_an_unreachable_scheduler_is_a_clear_error(spec):
    with pytest.raises(FzError, match="cannot connect"):
        DaskEvaluator(spec, "tcp://127.0.0.1:9", connect_timeout=1)


def test_fzc_tune_with_a_scheduler_writes_the_same_bytes(client, tmp_path):
    from click.testing import CliRunner

    from fzc.cli import main

    files = {}
    for k, more in (("local", []), ("dask", ["--scheduler", client.scheduler.address])):
        d = tmp_path / k
        d.mkdir()
        argv = ["tune", str(RULES / "flc2.fz"), "--phase", "coordinate", "--world",
                str(ROOT / "worlds" / "phase3.toml"), "--rules", str(RULES), "--pop", "4",
                "--iters", "2", "--seed", "3", "--out", str(d / "out.fz"), "--quiet", *more]
        r = CliRunner().invoke(main, argv, catch_exceptions=False)
        assert r.exit_code == 0, r.output
        files[k] = {p.name: p.read_bytes() for p in sorted(d.iterdir())}
    assert files["local"] == files["dask"] and len(files["local"]) == 3


def test_a_cluster_left_without_workers_stops_the_run_with_a_clear_error(spec):
    """With every worker gone, each chunk waited out its timeout twice and the
    population scored infeasible, without a word (the run seemed to stall)."""
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                       dashboard_address=None, silence_logs=40)
    c = distributed.Client(cluster, set_as_default=False)
    try:
        ev = DaskEvaluator(spec, client=c, worker_wait=1)
        cluster.scale(0)
        deadline = time.monotonic() + 30
        while c.scheduler_info().get("workers") and time.monotonic() < deadline:
            time.sleep(0.1)
        with pytest.raises(FzError, match=r"has no workers \(none joined in 1 s\).*--resume"):
            ev(np.zeros((2, 3)))  # refused before any row is looked at
    finally:
        c.close()
        cluster.close()
