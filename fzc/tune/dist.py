"""Where a population's fitness is computed: in this process over local cores,
or on a dask.distributed cluster.

Both give the same numbers bit for bit: the simulator evaluates every
candidate with the same compiled code whatever the population it runs in and
whatever the number of threads (`fzc.sim.run_population`), and the algorithm
draws every random number from its own generator, never from the order in
which evaluations complete.

- `LocalEvaluator(problem, workers)`: one `run_population` call per
  population and training world, parallel over candidates with numba
  threads; `workers` sets their number (`numba.set_num_threads`; at most
  NUMBA_NUM_THREADS, by default the machine's cores). Threads, not
  processes: the candidates share one compiled simulator and nothing is
  copied.
- `DaskEvaluator(spec, address)`: the population split into one chunk per
  worker, each chunk a task running `evaluate_chunk(spec, X)` on a worker:
  the chunk on every training world in turn (one `run_population` call per
  world), aggregated there exactly as in-process (a candidate's per-world
  objectives do not depend on the rows around it, and the aggregate is taken
  row by row, so any chunking gives the same bits).
  The spec carries texts only (rule files, worlds), never paths, so a worker
  needs nothing but fzc installed; each worker process builds the compiled
  problem once and keeps it (`_PROBLEMS`, keyed by the spec's hash). dask
  itself resubmits the tasks of a worker that died; a chunk whose task still
  fails (or runs past `timeout` seconds) is submitted once more, and scored
  infeasible (inf) if that fails too. A cluster left with no worker (none
  joins within `worker_wait` seconds) stops the run with an error: the
  checkpoint holds it, and --resume goes on once workers are back.
"""

from __future__ import annotations

from typing import Dict, Optional

import numpy as np

from ..errors import FzError

_PROBLEMS: Dict[str, object] = {}


def _problem(spec):
    pr = _PROBLEMS.get(spec.key)
    if pr is None:
        pr = spec.build()
        _PROBLEMS.clear()  # one problem per worker process at a time
        _PROBLEMS[spec.key] = pr
    return pr


def evaluate_chunk(spec, X) -> np.ndarray:
    """The task a dask worker runs: objectives of the rows X of the spec's problem."""
    return _problem(spec).evaluate(np.asarray(X, dtype=float))


def max_workers() -> int:
    import numba

    return int(numba.config.NUMBA_NUM_THREADS)


class LocalEvaluator:
    """In this process; `workers` numba threads (None: numba's default, every core)."""

    def __init__(self, problem, workers: Optional[int] = None):
        import numba

        self.problem = problem
        self.workers = workers
        self._old = None
        if workers is not None:
            top = max_workers()
            if not 1 <= workers <= top:
                raise FzError(f"--workers {workers}: between 1 and {top} here (numba runs at "
                              f"most NUMBA_NUM_THREADS = {top} threads; set that variable "
                              f"to allow more)")
            self._old = numba.get_num_threads()
            numba.set_num_threads(workers)

    def __call__(self, X) -> np.ndarray:
        return self.problem.evaluate(X)

    @property
    def failures(self) -> int:
        return self.problem.failures

    def close(self) -> None:
        if self._old is not None:
            import numba

            numba.set_num_threads(self._old)
            self._old = None

    def describe(self) -> str:
        return f"in-process, {self.workers or max_workers()} thread(s)"


def _need_distributed():
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise FzError("--scheduler needs dask.distributed: pip install 'fzc[cluster]' "
                      "(or pip install distributed)") from None
    return distributed


def check_address(address: str):
    """A scheduler address dask can dial (tcp://HOST:PORT, HOST:PORT, tls://...), or
    an FzError. Checked before connecting: a Client made from a malformed address
    fails, and then hangs the exit while it closes itself at garbage collection."""
    distributed = _need_distributed()
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import backends

    try:
        scheme, loc = parse_address(address)
        if scheme not in backends:
            raise ValueError(f"unknown protocol {scheme!r}: one of {', '.join(sorted(backends))}")
        if scheme != "inproc":
            host, port = parse_host_port(loc)
            if not 1 <= port <= 65535:
                raise ValueError(f"port {port} is not from 1 to 65535")
    except (ValueError, TypeError) as e:
        raise FzError(f"--scheduler {address}: not a scheduler address ({e}); "
                      "write tcp://HOST:PORT") from None
    return distributed


class DaskEvaluator:
    """Chunks of each population as tasks on a dask.distributed cluster.

    address: the scheduler (tcp://HOST:PORT), or client: a connected Client
    (tests pass a LocalCluster's). chunks: tasks per population (default: the
    number of workers when connecting). timeout: seconds a chunk may take
    before it counts as failed (None: no limit; the default leaves room for a
    worker that must compile the simulator first).
    """

    def __init__(self, spec, address: Optional[str] = None, client=None,
                 chunks: Optional[int] = None, timeout: Optional[float] = 600.0,
                 connect_timeout: float = 20.0, worker_wait: float = 60.0):
        distributed = _need_distributed() if client is not None else check_address(address)
        self.spec = spec
        self.timeout = timeout
        self._own = client is None
        self.address = address
        if client is None:
            try:
                client = distributed.Client(address, timeout=connect_timeout,
                                            set_as_default=False)
            except (OSError, TimeoutError, ValueError) as e:
                raise FzError(f"--scheduler {address}: cannot connect ({e})") from None
        self.client = client
        self.worker_wait = worker_wait
        n = len(client.scheduler_info().get("workers", {}))
        self.chunks = max(1, chunks or n or 1)
        self.failures = 0

    def _submit(self, Xc):
        return self.client.submit(evaluate_chunk, self.spec, Xc, pure=False)

    def _need_workers(self) -> None:
        """An FzError where the cluster has no worker, and none joins within
        `worker_wait` seconds: its tasks would wait out their timeouts and the whole
        population would score infeasible, without a word. The run's checkpoint
        holds every finished iteration."""
        try:
            if self.client.scheduler_info().get("workers"):
                return
            self.client.wait_for_workers(1, timeout=self.worker_wait)
            return
        except Exception:
            pass
        where = self.address or self.client.scheduler.address
        raise FzError(f"the dask cluster at {where} has no workers (none joined in "
                      f"{self.worker_wait:g} s): start some (dask worker {where}), then "
                      f"run the same command with --resume")

    def _result(self, fut):
        try:
            return np.asarray(fut.result(timeout=self.timeout), dtype=float)
        except FzError:
            raise
        except Exception:
            try:
                fut.cancel()
            except Exception:
                pass
            return None

    def __call__(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        parts = [p for p in np.array_split(np.arange(X.shape[0]), min(self.chunks, max(1, len(X))))
                 if len(p)]
        self._need_workers()
        futs = [self._submit(X[p]) for p in parts]
        F = np.full((X.shape[0], len(self.spec_objectives())), np.inf)
        for p, fut in zip(parts, futs):
            r = self._result(fut)
            if r is None:  # a second chance: resubmitted as a new task
                self._need_workers()
                r = self._result(self._submit(X[p]))
            if r is None or r.shape != (len(p), F.shape[1]):
                self.failures += len(p)
                continue
            F[p] = r
        return F

    def spec_objectives(self):
        from .phases import phase

        return phase(self.spec.phase).objectives

    def close(self) -> None:
        if self._own:
            try:
                self.client.close()
            except Exception:
                pass

    def describe(self) -> str:
        return f"dask scheduler {self.address or self.client.scheduler.address}, " \
               f"{self.chunks} chunk(s) per population"
