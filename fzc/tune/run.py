"""The tuning run: ask -> evaluate -> tell, checkpointed after every iteration,
and the outputs it leaves (the chosen solution, the front, the history).

    problem = ProblemSpec.from_files(...).build()
    result = tune(problem, RunConfig(algorithm="mgapso", pop=50, iters=100, seed=1),
                  evaluate=LocalEvaluator(problem), checkpoint="run.checkpoint.json")
    written = write_outputs(problem, result, "flc2.tuned.fz", front_dir="front")

Determinism: the algorithm is built with `numpy.random.default_rng(seed)` and
draws every random number from it; evaluation has none. The checkpoint holds
the algorithm's `state_dict` (its generator's state among it), the iteration
and the history rows, so a resumed run continues with exactly the draws of an
uninterrupted one, and its outputs are byte-identical. The run's fingerprint
(the hash of the rule texts, every world's text in order, the aggregate over
several worlds, the phase, the algorithm, its settings, the population and the
seed, but not the number of iterations)
ties a checkpoint to its run: `--resume` refuses another run's checkpoint, and
may go on past the iterations first asked for (the algorithm never sees the
total, so that equals a longer uninterrupted run).

The chosen solution is the front entry with the smallest eq-24 weighted sum
(the paper's pick for Table I), ties to the lower index.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np

from ..errors import Diagnostic, FzError
from . import checkpoint as ckpt

ALGORITHMS = ("mgapso", "mgapso-plain", "pso")
MAX_POP = 100_000  # a larger population only exhausts memory
FORMAT = 1  # bump when the run loop's state or outputs change meaning


class Interrupted(Exception):
    """Ctrl-C during a run: the checkpoint holds the last completed iteration."""

    def __init__(self, iteration: int, checkpoint: str):
        super().__init__(f"interrupted after iteration {iteration}")
        self.iteration = iteration
        self.checkpoint = checkpoint


@dataclass(frozen=True)
class RunConfig:
    algorithm: str = "mgapso"
    pop: int = 50
    iters: int = 100
    seed: int = 0

    def check(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise FzError(f"--algorithm is one of {', '.join(ALGORITHMS)}, not "
                          f"{self.algorithm!r}")
        if not 4 <= self.pop <= MAX_POP:
            raise FzError(f"--pop must be from 4 to {MAX_POP}, got {self.pop}")
        if self.iters < 1:
            raise FzError(f"--iters must be at least 1, got {self.iters}")
        if self.seed < 0:
            raise FzError(f"--seed must be >= 0, got {self.seed}")


# ---------------------------------------------------------------- algorithms


@dataclass
class Algorithm:
    """The optimiser of a run and, for mgapso, the Merger that reads its labels."""

    opt: object
    merger: Optional[object] = None
    settings: Optional[object] = None


def make_algorithm(name: str, problem, pop: int, rng: np.random.Generator) -> Algorithm:
    """mgapso: M-GA-PSO with the interpretability step (a Merger over the tuned
    system's Gaussian sets); mgapso-plain: without it; pso: the PSO baseline on
    eq 24's weighted sums."""
    from .mgapso import MGAPSO, Settings

    settings = Settings(pop=pop)
    args = (problem.lower, problem.upper, problem.n_obj, rng)
    if name == "mgapso":
        from .interpret import Merger, SetLayout

        layout = SetLayout.of(problem.module, problem.system)
        if tuple(layout.names) and tuple(layout.names) != tuple(problem.names):
            raise FzError("internal: the set layout's parameter order differs from the "
                          "problem's")
        merger = Merger(layout)
        return Algorithm(MGAPSO(*args, settings=settings, x0=problem.x0, structure=merger),
                         merger, settings)
    if name == "mgapso-plain":
        return Algorithm(MGAPSO(*args, settings=settings, x0=problem.x0), None, settings)
    if name == "pso":
        from .pso import PSO

        return Algorithm(PSO(*args, settings=settings, x0=problem.x0,
                             weights=problem.weights), None, settings)
    raise FzError(f"--algorithm is one of {', '.join(ALGORITHMS)}, not {name!r}")


def run_parts(problem, cfg: RunConfig, settings=None) -> Dict:
    """What the fingerprint depends on, part by part: texts as short hashes, never
    paths (a moved folder is the same run). The checkpoint keeps it beside the
    fingerprint, so a refused --resume can say which input differs."""
    from .phases import D_BF, D_MIN, PENALTY

    spec = problem.spec

    def h(text: str) -> str:
        return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]

    return {"format": FORMAT, "phase": spec.phase, "system": spec.system,
            "tuned": h(spec.tuned.text), "fixed": {r: h(src.text) for r, src in spec.fixed},
            "worlds": [h(w.text) for w in spec.worlds],
            "aggregate": spec.aggregate if len(spec.worlds) > 1 else None,
            "episode": {k: v for k, v in spec.episode}, "algorithm": cfg.algorithm,
            "pop": cfg.pop, "seed": cfg.seed,
            "settings": h(json.dumps(settings.to_dict() if hasattr(settings, "to_dict")
                                     else repr(settings), sort_keys=True, default=repr)),
            "constants": [D_MIN, D_BF, PENALTY]}


def differences(problem, now: Dict, then) -> List[str]:
    """What differs between this run's parts and a checkpoint's (named by this run's
    files); empty when the checkpoint has none (written before they were kept) or
    nothing recorded tells the two apart."""
    if not isinstance(then, dict):
        return []
    spec = problem.spec
    out = []

    def value(key, flag):
        if then.get(key) != now[key]:
            out.append(f"{flag} is {now[key]} here, {then.get(key)} in that run")

    value("phase", "--phase")
    if then.get("system") != now["system"]:
        out.append(f"the system tuned differs (--system {now['system'] or '(none)'} here)")
    if then.get("tuned") != now["tuned"]:
        out.append(f"the rule file {spec.tuned.path} differs")
    fixed = then.get("fixed") if isinstance(then.get("fixed"), dict) else {}
    for role, src in spec.fixed:
        if fixed.get(role) != now["fixed"][role]:
            out.append(f"the fixed {role} controller {src.path} differs")
    worlds = then.get("worlds") if isinstance(then.get("worlds"), list) else []
    if len(worlds) != len(now["worlds"]):
        out.append(f"the worlds differ ({len(now['worlds'])} here, {len(worlds)} in that run)")
    elif sorted(map(str, worlds)) == sorted(now["worlds"]) and worlds != now["worlds"]:
        out.append("the worlds are in another order")
    else:
        out += [f"the world {w.path} differs" for w, a, b in
                zip(spec.worlds, now["worlds"], worlds) if a != b]
    if then.get("aggregate") != now["aggregate"] and len(worlds) == len(now["worlds"]):
        out.append(f"the aggregate over the worlds is {now['aggregate']} here, "
                   f"{then.get('aggregate')} in that run")
    if then.get("episode") != now["episode"]:
        def say(ep):
            if not isinstance(ep, dict) or not ep:
                return "none"
            return ", ".join(f"--{k.replace('_', '-')}" + ("" if isinstance(v, bool) else
                                                          f" {v:g}" if isinstance(v, float)
                                                          else f" {v}")
                             for k, v in sorted(ep.items()))
        out.append(f"the episode options differ ({say(now['episode'])} here, "
                   f"{say(then.get('episode'))} in that run)")
    value("algorithm", "--algorithm")
    value("pop", "--pop")
    value("seed", "--seed")
    for key, what in (("settings", "the algorithm's settings"),
                      ("format", "the checkpoint's format (another fzc version)"),
                      ("constants", "the phases' constants (another fzc version)")):
        if then.get(key) != now[key]:
            out.append(f"{what} differ" + "s" * (key == "format"))
    return out


def fingerprint(problem, cfg: RunConfig, settings=None) -> str:
    """The identity of a run: what its results depend on (not the iterations)."""
    s = settings.to_dict() if hasattr(settings, "to_dict") else repr(settings)
    doc = {"format": FORMAT, "problem": problem.spec.key, "algorithm": cfg.algorithm,
           "pop": cfg.pop, "seed": cfg.seed, "settings": s}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=repr).encode()).hexdigest()


# ---------------------------------------------------------------- history


def history_columns(problem) -> List[str]:
    return (["iteration", "evaluations", "front_size"]
            + [f"best_{n}" for n in problem.objectives] + ["best_weighted"])


def history_row(problem, iteration: int, evaluations: int, F) -> Dict:
    """One history row: the front's size, its best value of each objective and of
    eq 24's weighted sum (inf when the front is empty)."""
    F = np.asarray(F, dtype=float).reshape(-1, problem.n_obj)
    row = {"iteration": int(iteration), "evaluations": int(evaluations),
           "front_size": int(F.shape[0])}
    fin = F[np.all(np.isfinite(F), axis=1)]
    for j, n in enumerate(problem.objectives):
        row[f"best_{n}"] = float(fin[:, j].min()) if len(fin) else float("inf")
    w = problem.weighted(F)
    row["best_weighted"] = float(w.min()) if len(w) else float("inf")
    return row


def history_csv(problem, rows: Sequence[Dict]) -> str:
    """The history as CSV text: the same rows give the same bytes (no timings)."""
    cols = history_columns(problem)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([repr(float(r[c])) if isinstance(r[c], float) else r[c] for c in cols])
    return buf.getvalue()


def _checked_history(problem, rows) -> List[Dict]:
    """A checkpoint's history rows, each the table history_row makes (iteration k+1
    in row k), or ValueError."""
    if not isinstance(rows, list):
        raise ValueError("its history is not a list")
    cols = history_columns(problem)
    for k, r in enumerate(rows):
        if not isinstance(r, dict) or sorted(r) != sorted(cols):
            raise ValueError(f"history row {k + 1} is not a row of {', '.join(cols)}")
        for c in cols:
            v = r[c]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"history row {k + 1}: {c} {v!r} is not a number")
        if r["iteration"] != k + 1:
            raise ValueError(f"history row {k + 1} is iteration {r['iteration']!r}")
    return list(rows)


# ---------------------------------------------------------------- the loop


@dataclass
class RunResult:
    X: np.ndarray  # the final front (k, n)
    F: np.ndarray  # (k, n_obj)
    labels: np.ndarray  # (k, n_labels)
    chosen: int  # index into the front (smallest weighted sum)
    history: List[Dict]
    iteration: int
    evaluations: int
    merger: Optional[object] = None
    resumed_from: Optional[int] = None
    timing: Dict[str, float] = field(default_factory=dict)  # seconds, this process only


def choose(problem, F) -> int:
    """Index of the smallest eq-24 weighted sum (ties: the lower index); 0 if empty."""
    w = problem.weighted(F)
    return int(np.argmin(w)) if len(w) else 0


def tune(problem, cfg: RunConfig, evaluate: Optional[Callable] = None,
         checkpoint: Optional[str] = None, resume: bool = False, progress=None,
         factory: Optional[Callable] = None,
         on_iteration: Optional[Callable[[int], None]] = None,
         on_ready: Optional[Callable[[Optional[int]], None]] = None) -> RunResult:
    """Run (or resume) a tuning run to cfg.iters iterations.

    evaluate: X (P, n) -> F (P, n_obj) (default: problem.evaluate in-process);
    checkpoint: the file written after every iteration (None: none, no resume);
    factory(name, problem, pop, rng) -> Algorithm (default make_algorithm);
    on_iteration(i): called after iteration i is saved; on_ready(resumed_from): once the
    algorithm is built and any checkpoint loaded, before the first iteration.
    Ctrl-C raises Interrupted.
    """
    from .progress import QuietProgress

    cfg.check()
    evaluate = evaluate or problem.evaluate
    progress = progress or QuietProgress()
    factory = factory or make_algorithm
    rng = np.random.default_rng(cfg.seed)
    alg = factory(cfg.algorithm, problem, cfg.pop, rng)
    opt = alg.opt
    fp = fingerprint(problem, cfg, alg.settings)
    history: List[Dict] = []
    resumed_from = None
    if resume:
        if checkpoint is None:
            raise FzError("--resume needs a checkpoint file")
        parts = run_parts(problem, cfg, alg.settings)
        state = ckpt.load(checkpoint, fp, lambda then: differences(problem, parts, then))
        try:
            if not isinstance(state, dict):
                raise ValueError("its state is not a table")
            opt.load_state_dict(state["algorithm"])
            history = _checked_history(problem, state["history"])
            done = state["iteration"]
            if isinstance(done, bool) or not isinstance(done, int) or done < 0:
                raise ValueError(f"iteration {done!r} is not a whole number >= 0")
            if len(history) != done or getattr(opt, "iteration", done) != done:
                raise ValueError(f"iteration {done}, but {len(history)} history rows and the "
                                 f"algorithm at iteration {getattr(opt, 'iteration', done)}")
        except FzError as e:  # an algorithm's own check (mgapso.py): name the file
            if any(d.path for d in e.diagnostics):
                raise
            raise FzError(Diagnostic(f"cannot resume: {e.diagnostics[0].message}",
                                     str(checkpoint))) from None
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as e:
            what = f"no {e}" if isinstance(e, KeyError) else str(e)
            raise FzError(Diagnostic(f"damaged checkpoint: {what}", str(checkpoint)))
        if done > cfg.iters:
            raise FzError(Diagnostic(f"the checkpoint is at iteration {done}, past --iters "
                                     f"{cfg.iters}: resume with --iters {done} or more",
                                     str(checkpoint)))
        resumed_from = done
    else:
        done = 0

    saved = [done]
    parts = run_parts(problem, cfg, alg.settings)

    def save(i):
        if checkpoint is not None:
            ckpt.save(checkpoint, fp, {"iteration": i, "algorithm": opt.state_dict(),
                                       "history": history}, parts)
        saved[0] = i

    timing = {"ask": 0.0, "fitness": 0.0, "tell": 0.0, "front": 0.0, "checkpoint": 0.0}
    what = f"{problem.phase.name} / {cfg.algorithm}"
    try:
        if not resume:  # first, so that a Ctrl-C from here on leaves a run to resume
            t = time.perf_counter()
            save(0)
            timing["checkpoint"] += time.perf_counter() - t
        if on_ready is not None:
            on_ready(resumed_from)
        progress.start(cfg.iters, done, what)
        while done < cfg.iters:
            t0 = time.perf_counter()
            X = opt.ask()
            t1 = time.perf_counter()
            F = np.asarray(evaluate(X), dtype=float)
            t2 = time.perf_counter()
            opt.tell(F)
            t3 = time.perf_counter()
            done += 1
            _, BF, _ = opt.front()
            row = history_row(problem, done, opt.evaluations, BF)
            history.append(row)
            t4 = time.perf_counter()
            save(done)
            t5 = time.perf_counter()
            timing["ask"] += t1 - t0
            timing["fitness"] += t2 - t1
            timing["tell"] += t3 - t2
            timing["front"] += t4 - t3
            timing["checkpoint"] += t5 - t4
            progress.update(dict(row, new_evaluations=X.shape[0]), problem.objectives)
            if on_iteration is not None:
                on_iteration(done)
    except KeyboardInterrupt:
        progress.close()
        raise Interrupted(saved[0], str(checkpoint)) from None
    progress.close()
    BX, BF, BL = opt.front()
    return RunResult(BX, BF, BL, choose(problem, BF), history, done, int(opt.evaluations),
                     alg.merger, resumed_from, timing)


# ---------------------------------------------------------------- outputs


def _g(v: float) -> str:
    return f"{v:.6g}"


def header(problem, cfg: RunConfig, F_row, index: Optional[int] = None) -> Dict[str, str]:
    """The provenance comment of a written solution: nothing that differs between
    identical runs (no dates, no absolute paths)."""
    objs = ", ".join(f"{n} = {_g(v)}" for n, v in zip(problem.objectives, F_row))
    w = float(problem.weighted(np.asarray(F_row, dtype=float)[None, :])[0])
    ws = " + ".join(f"{_g(c)} {n}" for c, n in zip(problem.weights, problem.objectives))
    worlds = [Path(s.path).name for s in problem.spec.worlds]
    h = {"tuned by": "fzc tune", "source": Path(problem.spec.tuned.path).name,
         "system": problem.system, "phase": problem.phase.name}
    if len(worlds) == 1:
        h["world"] = worlds[0]
    else:
        h["worlds"] = ", ".join(worlds)
        h["aggregate"] = (f"{problem.spec.aggregate} of each objective over the "
                          f"{len(worlds)} worlds")
    if problem.spec.episode:
        units = {"give_way": "m", "escape_after": "steps", "slow_within": "m", "seek_clear": "m",
                 "seek_ahead": "m", "guard": "m"}
        h["episode"] = ", ".join(
            n if isinstance(v, bool) else f"{n} {v:g} {units.get(n, '')}".rstrip()
            for n, v in problem.spec.episode)
    h.update({"algorithm": cfg.algorithm,
              "seed": str(cfg.seed), "population": str(cfg.pop), "iterations": str(cfg.iters),
              "objectives": objs, "weighted sum (eq 24)": f"{ws} = {_g(w)}"})
    if index is not None:
        h["front entry"] = str(index)
    return h


def solution_text(problem, x, labels_row, merger, head: Dict[str, str],
                  notes: Optional[List[str]] = None) -> str:
    """One solution written back into the tuned file's text.

    Where a mirror reads sets on inputs that own them and the merges or names
    differ between the two sides (docs/learned-rules.md), no text says the
    merged solution: it is written with its merges but the old names, else
    without its merges (the merged sets apart, with their equal values: the
    same outputs). What was given up goes into the header and into notes, so
    a run never ends without its result."""
    from .writeback import MirrorConflict, write_solution

    merged = []
    if merger is not None and labels_row is not None and len(labels_row):
        merged = [[(r.owner, r.term) for r in g] for g in merger.groups(labels_row)]
    values = problem.values(x)
    try:
        return write_solution(problem.module, problem.system, values, merged, head)
    except MirrorConflict as e:
        if not merged:
            raise
        why = e.message
    for groups, relabel, gave_up in ((merged, "none", "the merged sets keep their old names"),
                                     ([], "merged", "the sets are written unmerged, the merged "
                                                    "ones with their equal values")):
        try:
            text = write_solution(problem.module, problem.system, values, groups,
                                  {**head, "merges": f"{gave_up}: {why}"}, relabel=relabel)
        except MirrorConflict:
            continue
        if notes is not None and f"{gave_up}: {why}" not in notes:
            notes.append(f"{gave_up}: {why}")
        return text
    raise AssertionError("a solution without merges always has a text")  # pragma: no cover


def lint_of(problem, text: str, path: str) -> Optional[Dict[str, int]]:
    """lint_counts of a written file (None when fzc.tune.lint is not there)."""
    from ..module import load_text

    try:
        from .lint import lint_counts
    except ImportError:
        return None
    return dict(lint_counts(load_text(text, path), problem.system))


@dataclass
class Written:
    out: str
    history: str
    front: List[str] = field(default_factory=list)
    lint: Optional[Dict[str, int]] = None
    notes: List[str] = field(default_factory=list)  # what the text could not say (merges)


def history_path(out: str) -> str:
    p = Path(out)
    stem = p.name[:-3] if p.name.endswith(".fz") else p.name
    return str(p.with_name(stem + ".history.csv"))


def _write(path: str, data) -> None:
    from ..cliutil import write_atomic

    try:
        write_atomic(Path(path), data)
    except OSError as e:
        raise FzError(Diagnostic(f"cannot write: {e.strerror or e}", str(path)))


def front_csv(problem, F, files: Sequence[str], chosen: int) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["index", *problem.objectives, "weighted", "chosen", "file"])
    ws = problem.weighted(F)
    for i, (row, f) in enumerate(zip(F, files)):
        w.writerow([i, *(repr(float(v)) for v in row), repr(float(ws[i])), int(i == chosen), f])
    return buf.getvalue()


def plot_front(problem, F, chosen: int, path: str, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    F = np.asarray(F, dtype=float)
    ok = np.all(np.isfinite(F), axis=1)
    fig, ax = plt.subplots(figsize=(5.5, 4.2), dpi=100)
    order = np.argsort(F[ok, 0], kind="stable")
    ax.plot(F[ok, 0][order], F[ok, 1][order], "o-", ms=4, lw=0.8, color="tab:blue",
            label="final front")
    if len(F) and ok[chosen]:
        ax.plot([F[chosen, 0]], [F[chosen, 1]], "*", ms=14, color="tab:red",
                label="chosen (smallest eq-24 sum)")
    ax.set_xlabel(problem.objectives[0])
    ax.set_ylabel(problem.objectives[1])
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()  # written atomically, as every file fzc writes
    try:
        fig.savefig(buf, format="png", metadata={"Software": None})
    finally:
        plt.close(fig)
    _write(path, buf.getvalue())


def _drawing(problem, F, chosen: int, path: str, title: str) -> None:
    """plot_front with Ctrl-C held back until the figure is written: matplotlib's
    clean-up callbacks swallow a KeyboardInterrupt ("Exception ignored in ..."), and
    the run would go on as if none had come. While it draws, SIGINT's handler only
    notes the Ctrl-C; after, the old handler takes it."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        plot_front(problem, F, chosen, path, title)
        return
    came = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: came.append(signum))
    try:
        plot_front(problem, F, chosen, path, title)
    finally:
        signal.signal(signal.SIGINT, old)
    if came:
        if callable(old):  # Python's own (default_int_handler) raises KeyboardInterrupt
            old(signal.SIGINT, None)
        elif old == signal.SIG_DFL:
            import os

            os.kill(os.getpid(), signal.SIGINT)
        elif old is None:  # a handler not set from Python: taken as Ctrl-C's usual
            raise KeyboardInterrupt


_SOLUTION = re.compile(r"solution-[0-9]{3,}\.fz")


def _earlier_front(d: Path) -> set:
    """The solution files an earlier run wrote into front folder d, as its front.csv
    lists them: only those are removed when the new front is shorter, never a file
    of the folder that no front.csv of fzc tune names (whatever its name)."""
    try:
        rows = list(csv.reader(io.StringIO((d / "front.csv").read_text(encoding="utf-8"))))
    except (OSError, UnicodeDecodeError, csv.Error):
        return set()
    if not rows or len(rows[0]) < 5 or rows[0][:1] != ["index"] \
            or rows[0][-3:] != ["weighted", "chosen", "file"]:
        return set()  # not a front.csv fzc tune wrote
    return {r[-1] for r in rows[1:] if r and _SOLUTION.fullmatch(r[-1])}


def write_outputs(problem, result: RunResult, cfg: RunConfig, out: str,
                  front_dir: Optional[str] = None) -> Written:
    """The chosen solution (out), the history CSV beside it, and with front_dir
    every front solution (solution-000.fz ...), front.csv and front.png."""
    if len(result.F) == 0:
        raise FzError("no feasible solution was found (every simulation failed)")
    i = result.chosen
    L = result.labels[i] if result.labels is not None and len(result.labels) else None
    notes: List[str] = []
    text = solution_text(problem, result.X[i], L, result.merger,
                         header(problem, cfg, result.F[i]), notes)
    _write(out, text)
    hist = history_path(out)
    _write(hist, history_csv(problem, result.history))
    w = Written(out, hist, lint=lint_of(problem, text, out), notes=notes)
    if front_dir:
        d = Path(front_dir)
        try:
            d.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise FzError(Diagnostic(f"cannot create the folder: {e.strerror or e}", str(d)))
        names = [f"solution-{j:03d}.fz" for j in range(len(result.F))]
        for old in sorted(_earlier_front(d) - set(names)):  # an earlier, longer front's
            try:
                (d / old).unlink()
            except OSError:
                pass
        for j, name in enumerate(names):
            Lj = result.labels[j] if result.labels is not None and len(result.labels) else None
            t = solution_text(problem, result.X[j], Lj, result.merger,
                              header(problem, cfg, result.F[j], index=j), notes)
            _write(str(d / name), t)
        _write(str(d / "front.csv"), front_csv(problem, result.F, names, i))
        _drawing(problem, result.F, i, str(d / "front.png"),
                 f"{problem.phase.name}: {cfg.algorithm}, seed {cfg.seed}, "
                 f"{len(result.F)} solutions")
        w.front = [str(d / n) for n in names] + [str(d / "front.csv"), str(d / "front.png")]
    return w
