"""Training chains: phase 1 (avoid) -> phase 2 (select) -> phase 3 (coordinate).

A chain is one algorithm and one seed. Its phase 2 tunes the selector with
the avoidance controller its own phase 1 chose fixed, and its phase 3 tunes
FLC2 with its own phases 1 and 2 fixed (paper section IV). Each phase is one
`fzc.tune.run.tune` call; its chosen solution (smallest eq-24 weighted sum,
as `fzc tune` picks) is written back twice:

- ``CHAIN/flc1_avoid.fz`` ...: the reviewed file, as `fzc tune --out` writes
  it (for M-GA-PSO: merged sets, linguistic labels), with the history CSV;
- ``CHAIN/sim/flc1_avoid.fz`` ...: the same values in the source file's
  structure (no merging: merged sets are written with their equal values).
  Later phases use these as their fixed controllers (``CHAIN/fixed-PHASE/``:
  the earlier phases' sim/ files and the source files of the others). The two files compute
  the same outputs, but the second has the source's structure, so the
  compiled simulator is reused from the kernel cache instead of compiled
  anew (10-20 s) for every chain's merged structure.

Each finished phase leaves ``CHAIN/phase-NAME.json`` (objectives, front size,
distinct sets, time). A phase whose record exists with the same settings and
inputs (algorithm, seed, budget, rule texts, world) is not run again: an
interrupted reproduction resumes phase by phase. A phase interrupted in its
iterations goes on from its checkpoint (``CHAIN/PHASE.checkpoint.json``, saved
after every iteration) when the tuner accepts it as this run's, as `fzc tune
--resume` does, and ends as an uninterrupted run would; a checkpoint of other
settings or inputs (or any, with ``retrain``) is removed and the phase starts over.

Each phase trains on several worlds (WORLDS), its objectives the mean over them
(AGGREGATE); the worlds' texts, in order, are part of the key. The tuner's code is not part
of that key (its hash is recorded): after changing the tuner, retrain
(``retrain=True``, `fzc repro --retrain`).
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence

ALGORITHMS = ("mgapso", "mgapso-plain", "pso")
PHASES = ("avoid", "select", "coordinate")
FILES = {"avoid": "flc1_avoid.fz", "select": "flc1_select.fz", "coordinate": "flc2.fz"}
# The training worlds of each phase, scored together (`ProblemSpec.from_files` with a
# list; fzc tune's repeated --world). One world per phase overfits it: the first full
# run trained phase 1 on one convex polygon and phase 2 on one route, and its FLC1
# collided thousands of times on maps where the hand-set rules/ collide 0-6 times.
# Phase 1 sees five obstacle shapes (convex ~60 m, concave L, a thin wall, a small and
# a large convex polygon), phase 2 three routes through clutter of other headings,
# densities and sizes. None of them is a test map (test_a, test_b, corners) or one of
# the report's generated unseen maps.
WORLDS = {"avoid": ("phase1.toml", "train_avoid_concave.toml", "train_avoid_wall.toml",
                    "train_avoid_small.toml", "train_avoid_large.toml"),
          "select": ("phase2.toml", "train_select_dense.toml", "train_select_large.toml"),
          "coordinate": ("phase3.toml",)}
# How a phase's per-world objectives become one: the mean, objective by objective. All
# of f1..f4 are >= 0 and f2, f3 are 0 (no contact, no collision) at their best, so a
# mean of 0 is a 0 in every world, the same optimum as the max's "nowhere"; unlike the
# max, the mean keeps every world in the gradient (the max scores only the worst world
# of each objective), and in the tuner's check (docs/tune-cli.md, "Several worlds") it
# varied less between seeds.
AGGREGATE = "mean"
FORMAT = 2  # 2: several worlds per phase, mean objectives; bump when a phase record's meaning changes


@dataclass(frozen=True)
class Budget:
    """Population and iterations per phase (the paper's N = 50; its iteration counts
    are not given; paper-gaps.md's defaults are 200 / 200 / 100)."""

    pop: int = 50
    iters: Dict[str, int] = field(default_factory=lambda: {"avoid": 150, "select": 20,
                                                           "coordinate": 100})
    name: str = "full"

    def of(self, phase: str) -> int:
        return int(self.iters[phase])

    def to_dict(self) -> dict:
        return {"name": self.name, "pop": self.pop, "iters": dict(self.iters)}


# Chosen by measurement (docs/reproduction.md prints each run's numbers). With one
# world per phase, one iteration of a population of 50 took 0.02-0.03 s in phase 1,
# 0.05-0.075 s in phase 2 and 0.3-0.47 s in phase 3 on 2 shared cores. With WORLDS
# (five worlds in phase 1, three in phase 2) the second full run measured 0.06 s in
# phase 1, 0.21 s in phase 2 and 0.28 s in phase 3. Phase 1 runs 150 of paper-gaps.md's
# 200 iterations, phase 2 20 of 200 (with one world it stopped improving within its
# first 20: its best eq-24 sum fell 0.0% over the last quarter of 50 in every run),
# phase 3 its 100: a chain took 42 s on average and the 30 chains 20.9 min (21.6 min
# with evaluation and figures) on 2 cores shared with other work.
FULL = Budget()
QUICK = Budget(pop=12, iters={"avoid": 4, "select": 3, "coordinate": 4}, name="quick")


@dataclass
class PhaseRecord:
    algorithm: str
    seed: int
    phase: str
    pop: int
    iters: int
    objectives: List[str]
    F: List[float]  # the chosen solution's objectives
    weighted: float  # eq 24
    start_F: List[float]  # the source file's values, evaluated the same way
    front_size: int
    evaluations: int
    seconds: float
    fitness_seconds: float
    n_params: int
    n_sets: int = 0  # Gaussian sets of the tuned system (the Merger's layout)
    distinct: Optional[Dict[str, int]] = None  # distinct sets per owner and "total"
    lint: Optional[Dict[str, int]] = None
    failures: int = 0
    key: str = ""
    files: Dict[str, str] = field(default_factory=dict)
    worlds: List[str] = field(default_factory=list)  # training worlds' file names, in order
    aggregate: str = ""
    code: str = ""  # hash of fzc/tune and fzc/sim sources when it ran

    def to_dict(self) -> dict:
        return asdict(self)


def _sha(*texts: str) -> str:
    h = hashlib.sha256()
    for t in texts:
        h.update(t.encode("utf-8"))
        h.update(b"\0")
    return h.hexdigest()[:16]


_CODE: Dict[str, str] = {}


def code_hash() -> str:
    """The tuner's and simulator's sources as this process first saw them (recorded with
    each phase; a reused phase keeps the hash of the code that ran it, so the report can
    tell). Computed once per process: a source edited on disk during a run is not what
    the running process executes."""
    if "h" in _CODE:
        return _CODE["h"]
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent.parent
    for d in ("tune", "sim"):
        for f in sorted((here / d).glob("*.py")):
            h.update(f.name.encode() + b"\0" + f.read_bytes())
    _CODE["h"] = h.hexdigest()[:12]
    return _CODE["h"]


def chain_dir(root, algorithm: str, seed: int) -> Path:
    return Path(root) / algorithm / f"seed-{seed}"


def _key(algorithm, seed, phase, pop, iters, spec) -> str:
    return _sha(json.dumps({"format": FORMAT, "algorithm": algorithm, "seed": seed,
                            "phase": phase, "pop": pop, "iters": iters,
                            "problem": spec.key}, sort_keys=True))


def _count_sets(problem, labels_row, merger) -> (int, Optional[Dict[str, int]]):
    from ..tune.interpret import SetLayout, distinct_sets
    import numpy as np

    layout = merger.layout if merger is not None else SetLayout.of(problem.module,
                                                                  problem.system)
    n = len(layout.sets)
    if merger is not None and labels_row is not None and len(labels_row):
        return n, distinct_sets(layout, labels_row)
    # no merging: every set is its own (the count the paper compares against)
    return n, distinct_sets(layout, np.arange(n))


def world_paths(worlds_dir, overrides: Optional[Dict[str, object]] = None
                ) -> Dict[str, List[Path]]:
    """The training worlds of each phase (WORLDS, in worlds_dir) unless overridden (a
    path or a list of paths per phase)."""
    w = {p: [Path(worlds_dir) / f for f in fs] for p, fs in WORLDS.items()}
    for p, f in (overrides or {}).items():
        w[p] = [Path(x) for x in ([f] if isinstance(f, (str, Path)) else f)]
    return w


def _as_list(w) -> List[Path]:
    return [Path(w)] if isinstance(w, (str, Path)) else [Path(x) for x in w]


def phase_spec(phase: str, source_dir, fixed_dir, worlds: Dict[str, object]):
    """The problem of a chain's phase: the source file of its controller tuned, the other
    two controllers from fixed_dir, on the phase's worlds with AGGREGATE."""
    from ..tune.phases import ProblemSpec

    return ProblemSpec.from_files(phase, Path(source_dir) / FILES[phase],
                                  _as_list(worlds[phase]), fixed_dir, aggregate=AGGREGATE)


def check_phases(source_dir, worlds) -> None:
    """Before any training: every phase's problem built as run_phase builds it, from the
    hand-set files (the earlier phases' results that a chain fixes instead have their
    structure), so that what would stop phase 3 (a flc2.fz with nothing to tune, a
    phase-3 world without a team) is found before phases 1 and 2 have trained."""
    source_dir = Path(source_dir)
    worlds = world_paths(worlds) if not isinstance(worlds, dict) else worlds
    for phase in PHASES:
        phase_spec(phase, source_dir, source_dir, worlds).build()


def run_phase(phase: str, algorithm: str, seed: int, budget: Budget, source_dir: Path,
              cdir: Path, worlds: Dict[str, Path], workers: Optional[int] = None,
              log: Callable[[str], None] = lambda s: None,
              retrain: bool = False) -> PhaseRecord:
    """One phase of a chain: tune the source file's controller with the chain's
    earlier results fixed (CHAIN/sim/), write both versions of the chosen solution."""
    from ..cliutil import write_atomic
    from ..errors import FzError
    from ..tune.dist import LocalEvaluator
    from ..tune.run import RunConfig, header, solution_text, tune, write_outputs

    sim = cdir / "sim"
    fname = FILES[phase]
    # the fixed controllers: earlier phases' results (sim/), later phases' source files
    fixed = cdir / f"fixed-{phase}"
    fixed.mkdir(parents=True, exist_ok=True)
    k = PHASES.index(phase)
    for j, p in enumerate(PHASES):
        src = sim / FILES[p] if j < k else source_dir / FILES[p]
        if j < k and not src.is_file():
            raise FzError(f"{cdir}: phase {p} has not run ({src} is missing)")
        write_atomic(fixed / FILES[p], src.read_bytes())
    spec = phase_spec(phase, source_dir, fixed, worlds)
    pop, iters = budget.pop, budget.of(phase)
    key = _key(algorithm, seed, phase, pop, iters, spec)
    rec_path = cdir / f"phase-{phase}.json"
    if not retrain and rec_path.is_file() and (cdir / fname).is_file():
        try:
            old = json.loads(rec_path.read_text(encoding="utf-8"))
            if old.get("key") == key:
                log(f"{algorithm} seed {seed} {phase}: done before, reused")
                rec = PhaseRecord(**old)
                rec.reused = True
                return rec
        except (ValueError, TypeError):
            pass
    problem = spec.build()
    cfg = RunConfig(algorithm=algorithm, pop=pop, iters=iters, seed=seed)
    ck = cdir / f"{phase}.checkpoint.json"
    if retrain and ck.exists():  # --retrain: from iteration 0, whatever was saved
        ck.unlink()
    ev = LocalEvaluator(problem, workers)
    t0 = time.perf_counter()
    try:
        start_F = [float(v) for v in problem.evaluate(problem.x0[None, :])[0]]
        res = _resume(problem, cfg, ev, ck, f"{algorithm} seed {seed} {phase}", log)
        if res is None:
            res = tune(problem, cfg, evaluate=ev, checkpoint=str(ck))
    finally:
        ev.close()
    secs = time.perf_counter() - t0
    out = cdir / fname
    written = write_outputs(problem, res, cfg, str(out))
    i = res.chosen
    plain = solution_text(problem, res.X[i], None, None, header(problem, cfg, res.F[i]))
    write_atomic(sim / fname, plain)
    labels = res.labels[i] if res.labels is not None and len(res.labels) else None
    n_sets, distinct = _count_sets(problem, labels, res.merger)
    Fi = [float(v) for v in res.F[i]]
    rec = PhaseRecord(algorithm=algorithm, seed=seed, phase=phase, pop=pop, iters=iters,
                      objectives=list(problem.objectives), F=Fi,
                      weighted=float(problem.weighted(res.F[i][None, :])[0]),
                      start_F=start_F, front_size=int(len(res.F)),
                      evaluations=int(res.evaluations), seconds=secs,
                      fitness_seconds=float(res.timing.get("fitness", 0.0)),
                      n_params=len(problem.names), n_sets=n_sets, distinct=distinct,
                      lint=written.lint, failures=int(getattr(problem, "failures", 0)),
                      key=key, code=code_hash(),
                      worlds=[Path(w).name for w in _as_list(worlds[phase])],
                      aggregate=AGGREGATE, files={"written": fname, "sim": f"sim/{fname}",
                                      "history": Path(written.history).name})
    write_atomic(rec_path, json.dumps(rec.to_dict(), indent=1, sort_keys=True) + "\n")
    if ck.exists():
        ck.unlink()
    log(f"{algorithm} seed {seed} {phase}: "
        + ", ".join(f"{n} = {v:.4g}" for n, v in zip(rec.objectives, Fi))
        + (f", {distinct['total']}/{n_sets} sets" if distinct else "") + f" ({secs:.1f} s)")
    return rec


def _resume(problem, cfg, evaluate, ck: Path, what: str, log):
    """The phase's run resumed from its checkpoint (an interrupted invocation's), or None
    when there is none or it is not this run's. `tune(resume=True)` checks it as `fzc
    tune --resume` does (the fingerprint: rule texts, worlds, phase, algorithm, settings,
    population, seed; a sane state; not past cfg.iters), and a resumed run ends with the
    outputs of an uninterrupted one. A checkpoint it refuses (other settings or inputs,
    a damaged file) is removed, and the phase starts from iteration 0."""
    from ..errors import FzError
    from ..tune.run import tune

    if not ck.is_file():
        return None
    ready = []
    try:
        res = tune(problem, cfg, evaluate=evaluate, checkpoint=str(ck), resume=True,
                   on_ready=ready.append)
    except FzError as e:
        if ready:  # the checkpoint was taken: an error of the run itself
            raise
        log(f"{what}: checkpoint not resumed ({e.diagnostics[0].message}); from iteration 0")
        ck.unlink(missing_ok=True)
        return None
    log(f"{what}: resumed from iteration {res.resumed_from} of its checkpoint")
    return res


def train_chain(algorithm: str, seed: int, budget: Budget, source_dir, root, worlds,
                workers: Optional[int] = None,
                log: Callable[[str], None] = lambda s: None,
                retrain: bool = False) -> List[PhaseRecord]:
    """Phases 1, 2, 3 of one algorithm and seed; the chain's folder under root."""
    source_dir = Path(source_dir)
    worlds = world_paths(worlds) if not isinstance(worlds, dict) else worlds
    cdir = chain_dir(root, algorithm, seed)
    (cdir / "sim").mkdir(parents=True, exist_ok=True)
    return [run_phase(p, algorithm, seed, budget, source_dir, cdir, worlds, workers, log,
                      retrain) for p in PHASES]


def train_all(runs: int, budget: Budget, source_dir, root, worlds, base_seed: int = 0,
              algorithms: Sequence[str] = ALGORITHMS, workers: Optional[int] = None,
              log: Callable[[str], None] = lambda s: None, retrain: bool = False) -> Dict:
    """Every chain (algorithms x runs seeds base_seed .. base_seed + runs - 1), in the
    order run 1 of every algorithm, then run 2, ... (so a reproduction cut short still
    compares the algorithms on equal footing). Returns {"chains": [...], "seconds"}."""
    from ..cliutil import write_atomic

    t0 = time.perf_counter()
    code_hash()  # the sources as training starts
    chains = []
    for k in range(runs):
        for alg in algorithms:
            seed = base_seed + k
            t = time.perf_counter()
            recs = train_chain(alg, seed, budget, source_dir, root, worlds, workers, log,
                               retrain)
            wall = time.perf_counter() - t
            keys = [r.key for r in recs]
            cj = chain_dir(root, alg, seed) / "chain.json"
            if not any(getattr(r, "reused", False) for r in recs):
                write_atomic(cj, json.dumps({"wall": wall, "keys": keys}) + "\n")
            else:  # the wall time of the invocation that ran the phases, if it ran them all
                wall = sum(r.seconds for r in recs)  # else the phases' own times
                try:
                    old = json.loads(cj.read_text())
                    if old.get("keys") == keys:
                        wall = float(old["wall"])
                except (OSError, ValueError, KeyError, TypeError):
                    pass
            chains.append({"algorithm": alg, "seed": seed,
                           "dir": str(chain_dir(root, alg, seed)),
                           "seconds": sum(r.seconds for r in recs),
                           "wall": wall,
                           "reused": sum(bool(getattr(r, "reused", False)) for r in recs),
                           "phases": {r.phase: r.to_dict() for r in recs}})
    return {"chains": chains, "seconds": time.perf_counter() - t0, "budget": budget.to_dict(),
            "runs": runs, "base_seed": base_seed,
            "recorded_seconds": sum(c["wall"] for c in chains),
            "reused": sum(c["reused"] for c in chains)}


def pick_chain(chains: Sequence[dict], algorithm: str = "mgapso",
               validation: Optional[Dict[int, Dict]] = None) -> dict:
    """The chain whose controllers become rules/trained, of the algorithm's chains.

    With `validation` (seed -> the chain's stack on the validation maps,
    `evaluate.validate`): the fewest obstacle collisions, then the most arrivals, then
    the smallest summed arrival spread, then the smallest phase-3 eq-24 sum. Without:
    the smallest phase-3 eq-24 weighted sum on the training world (the tuner's own
    criterion). The test maps and the unseen maps play no part in either."""
    cands = [c for c in chains if c["algorithm"] == algorithm]
    if not cands:
        raise ValueError(f"no {algorithm} chain")

    def key(c):
        w = c["phases"]["coordinate"]["weighted"]
        v = (validation or {}).get(c["seed"])
        if v is None:
            return (0, 0, 0.0, w, c["seed"]) if not validation else (
                float("inf"), 0, 0.0, w, c["seed"])
        return (v["collisions"], -v["arrived"], v["spread"], w, c["seed"])
    return min(cands, key=key)


def retarget_expects(text: str, path: str = "<trained>") -> str:
    """The file's `expect` lines rewritten to what this file computes.

    A trained file inherits the hand-set source's `expect` lines, and those record the
    hand-set behaviour (in the first full run's candidate files 8 of their 15 expect
    lines' 18 checks failed). Each line keeps its inputs; its checks become the trained
    file's own outputs (a number ``~ v +- 0.001``, a class ``is label``), so `fzc test`
    on rules/ checks that the installed files still compute what the reproduction
    measured; a trailing comment keeps the hand-set check and says whether the trained
    file still meets it."""
    from ..expect import check_passes, evaluated, label_of
    from ..format import format_check
    from ..module import load_text
    from ..numbers import format_number

    m = load_text(text, path)
    lines = text.split("\n")
    checks: Dict[int, list] = {}  # expect line (0-based) -> [(check, value, classes)]
    for _, e, c, val, classes in evaluated(m):
        checks.setdefault(e.span.line - 1, []).append((c, val, classes))
    for i, cs in checks.items():
        new, old, held = [], [], True
        for c, val, classes in cs:
            label = label_of(val, classes)
            new.append(f"{c.output} is {label}" if label is not None
                       else f"{c.output} ~ {format_number(round(val, 4))} +- 0.001")
            old.append(format_check(c))
            held = held and bool(check_passes(c, val, classes))
        head = lines[i][:lines[i].index("->")]
        lines[i] = (head + "-> " + ", ".join(new) + "  # trained output; the hand-set "
                    "file expects " + ", ".join(old)
                    + (" (met)" if held else " (not met)"))
    return "\n".join(lines)


def install(chain: dict, dest) -> List[Path]:
    """The chain's three written files, formatted (fzc fmt), their `expect` lines
    rewritten to the trained outputs (retarget_expects), into dest."""
    from ..cliutil import write_atomic
    from ..format import format_text

    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    out = []
    for f in FILES.values():
        src = Path(chain["dir"]) / f
        text = format_text(src.read_text(encoding="utf-8"), str(src))
        text = format_text(retarget_expects(text, str(dest / f)), str(dest / f))
        write_atomic(dest / f, text)
        out.append(dest / f)
    return out
