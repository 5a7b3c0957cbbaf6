"""`fzc tune`: learn a rule file's tunable parameters in one training phase.

    fzc tune RULES.fz --phase avoid|select|coordinate [--world WORLD.toml ...]
             [--aggregate mean|max] [--rules DIR] [--algorithm mgapso|mgapso-plain|pso] [--pop N]
             [--iters N] [--seed S] [--out OUT.fz] [--front DIR]
             [--checkpoint FILE] [--resume] [--workers N] [--scheduler ADDRESS]
             [--give-way M] [--escape-after N] [--slow-within M] [--seek-clear M]
             [--seek-ahead M] [--guard M] [--guard-robots] [--quiet]

Exit codes: 0 done; 1 bad input (a missing world, a phase that does not fit
the rule file, no tunable parameters, another run's checkpoint, ...), printed
as `path:line:col: error: ...`; 2 bad usage (click's own); 3 an internal
error in one line (FZC_DEBUG=1 shows the traceback); 130 interrupted (Ctrl-C:
the checkpoint holds the last completed iteration). docs/tune-cli.md has the
whole story.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Optional

import click

from ..cliutil import FiniteFloatRange, echo_diags, guarded, refuse_empty, same_file
from ..errors import Diagnostic, FzError

MAX_POP = 100_000  # as fzc/tune/run.py (not imported here: it pulls in numpy)
MAX_STEPS = 1_000_000  # as fzc/sim/world_check.py: the most steps a world runs

PHASE_NAMES = ("avoid", "select", "coordinate")


def default_world(phase_name: str, rules_file: str) -> str:
    """worlds/phase{1,2,3}.toml in the current folder, else beside the rule file's
    folder (rules/ and worlds/ are siblings in the repository)."""
    from .phases import phase

    name = phase(phase_name).world
    for base in (Path.cwd(), Path(rules_file).resolve().parent.parent):
        p = base / "worlds" / name
        if p.is_file():
            return str(p if base != Path.cwd() else Path("worlds") / name)
    raise FzError(Diagnostic(f"no world given and no worlds/{name} found: give --world "
                             f"WORLD.toml", rules_file))


def default_out(rules_file: str) -> str:
    p = Path(rules_file)
    stem = p.name[:-3] if p.name.endswith(".fz") else p.name
    return str(p.with_name(stem + ".tuned.fz"))


def default_checkpoint(out: str) -> str:
    p = Path(out)
    stem = p.name[:-3] if p.name.endswith(".fz") else p.name
    return str(p.with_name(stem + ".checkpoint.json"))


def _check_outputs(rules_file, worlds, rdir, role, out, checkpoint, front_dir) -> None:
    """Before the run: no file it writes (--out, the history beside it, the
    checkpoint, the front) replaces one it reads (the rule file, the worlds, the
    fixed controllers: not the tuned role's file in --rules, which is not read,
    so the cascade may write it) or another it writes, and each can be written;
    the folders are made (--out results/flc2.fz makes results/, as a user expects)."""
    import re

    from ..cliutil import check_writes
    from ..sim.scenario import FILES, ROLES
    from .run import history_path

    inputs = [rules_file, *worlds, *(rdir / f for r, f in zip(ROLES, FILES) if r != role)]
    writes = [("--out", out), ("the history (beside --out)", history_path(out)),
              ("--checkpoint", checkpoint)]
    if front_dir:
        d = Path(front_dir)
        if d.exists() and not d.is_dir():
            raise FzError(Diagnostic("--front names a file, not a folder", front_dir))
        ours = re.compile(r"solution-[0-9]{3}.*\.fz|front\.csv|front\.png")

        def in_front(f) -> bool:
            """f is named as a file of the front in d: written, or (an older solution)
            removed, after the run."""
            return bool(ours.fullmatch(Path(f).name)) and same_file(Path(f).parent, d)

        for f in inputs:
            if in_front(f):
                raise FzError(Diagnostic(f"--front would replace or remove the input file {f}",
                                         str(f)))
        for what, f in writes:
            if in_front(f):
                raise FzError(Diagnostic(
                    f"{what} is named like a file of the front in {d} (front.csv, front.png, "
                    f"solution-NNN.fz), which would replace or remove it", str(f)))
        writes += [("--front", d / "front.csv")]
    check_writes(writes, inputs)


def _phase_warnings(phase: str, worlds) -> list:
    """What a training world makes of the phase: one that waits for the team
    ([scenario] lane_hold) leaves FLC2's phase nothing to learn from f5."""
    from ..sim.toml_lines import TomlLines

    out = []
    if phase == "coordinate":
        for w in worlds:
            if w.scenario.approach == "lanes" and w.scenario.lane_hold:
                out.append(Diagnostic(
                    "the world waits for the team ([scenario] lane_hold): a team that all "
                    "arrives crosses the circle together whatever FLC2 does, so f5 (the "
                    "spread) is 0 and the phase chooses by f6 (the arrival time) alone",
                    w.path, TomlLines(w.text).find_key("scenario", 0, "lane_hold"),
                    severity="warning"))
    return out


def _resume_command(rules_file, phase_name, worlds, rdir, system, cfg, out, front_dir,
                    checkpoint, workers, scheduler, aggregate="mean", episode=()) -> str:
    """The command that continues this run (every choice spelt out)."""
    a = ["fzc", "tune", rules_file, "--phase", phase_name]
    for w in worlds:
        a += ["--world", w]
    if len(worlds) > 1:
        a += ["--aggregate", aggregate]
    for name, value in episode:  # str: a float written back exactly (the key holds it)
        a += ["--" + name.replace("_", "-")] + ([] if isinstance(value, bool) else [str(value)])
    a += ["--rules", str(rdir)]
    if system:
        a += ["--system", system]
    a += ["--algorithm", cfg.algorithm, "--pop", str(cfg.pop), "--iters", str(cfg.iters),
          "--seed", str(cfg.seed), "--out", out, "--checkpoint", checkpoint]
    if front_dir:
        a += ["--front", front_dir]
    if workers is not None:
        a += ["--workers", str(workers)]
    if scheduler is not None:
        a += ["--scheduler", scheduler]
    return " ".join(shlex.quote(x) for x in a + ["--resume"])


@click.command()
@click.argument("rules_file", metavar="RULES.fz", type=click.Path(dir_okay=False))
@click.option("--phase", "phase_name", type=click.Choice(PHASE_NAMES), required=True,
              help="avoid (eqs 19-20), select (eqs 21-22) or coordinate (eq 23)")
@click.option("--world", "worlds", type=click.Path(dir_okay=False), multiple=True,
              help="a training world; repeat it to score each candidate over several "
                   "(default: worlds/phase1.toml, phase2.toml or phase3.toml by phase)")
@click.option("--aggregate", type=click.Choice(["mean", "max"]), default="mean",
              show_default=True,
              help="with several --world: a candidate's objectives are the mean over the "
                   "worlds, or the worst world's (objective by objective)")
@click.option("--rules", "rules_dir", type=click.Path(file_okay=False), default=None,
              help="folder with the fixed controllers flc1_avoid.fz, flc1_select.fz, "
                   "flc2.fz (default: rules/trained if it has the three files, else rules/)")
@click.option("--system", default=None, help="the system to tune (default: the file's only "
                                             "one, or the one that fits the phase)")
@click.option("--algorithm", type=click.Choice(["mgapso", "mgapso-plain", "pso"]),
              default="mgapso", show_default=True,
              help="M-GA-PSO with interpretability, without it, or the PSO baseline")
@click.option("--pop", type=click.IntRange(4, MAX_POP), default=50, show_default=True,
              help="population size")
@click.option("--iters", type=click.IntRange(min=1), default=None,
              help="iterations (default: 200 for avoid and select, 100 for coordinate)")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="the run's random seed")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="the chosen solution (default: RULES.tuned.fz beside RULES.fz)")
@click.option("--front", "front_dir", type=click.Path(file_okay=False), default=None,
              help="write every front solution, front.csv and front.png into DIR")
@click.option("--checkpoint", type=click.Path(dir_okay=False), default=None,
              help="state after every iteration (default: OUT's name with .checkpoint.json)")
@click.option("--resume", is_flag=True, help="continue from the checkpoint")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="threads evaluating the population in this process (default: every core)")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="evaluate on a dask.distributed cluster (tcp://HOST:PORT)")
@click.option("--give-way", type=FiniteFloatRange(min=0), default=0.0, show_default=True,
              metavar="M", help="train with robots giving way (fzc sim --give-way): a robot "
                                "with another within M metres ahead moves at 0.5 v0 (phases "
                                "select and coordinate; 0: off)")
@click.option("--escape-after", type=click.IntRange(min=0, max=MAX_STEPS), default=0,
              show_default=True, metavar="N",
              help="train with robots escaping seek-avoid cycles (fzc sim --escape-after): "
                   "no nearer the target for N steps, a robot swaps its avoidance side "
                   "(phases select and coordinate; 0: off)")
@click.option("--slow-within", type=FiniteFloatRange(min=0), default=0.0, show_default=True,
              metavar="M", help="train with robots avoiding at no more than v0 with "
                                "something within M metres ahead (fzc sim --slow-within; "
                                "phase coordinate; 0: off)")
@click.option("--seek-clear", type=FiniteFloatRange(min=0), default=0.0, show_default=True,
              metavar="M", help="train with robots seeking where the way to the target is "
                                "clear (fzc sim --seek-clear; phases select and "
                                "coordinate; 0: off)")
@click.option("--seek-ahead", type=FiniteFloatRange(min=0), default=0.0, show_default=True,
              metavar="M", help="with --seek-clear, the way toward the target need be clear "
                                "no further than M metres (fzc sim --seek-ahead; phases "
                                "select and coordinate; 0: off)")
@click.option("--guard", type=FiniteFloatRange(min=0), default=0.0, show_default=True,
              metavar="M", help="train with robots that stop short of obstacles and turn in "
                                "place (fzc sim --guard; phases select and coordinate; "
                                "0: off)")
@click.option("--guard-robots", is_flag=True,
              help="train with the guard stopping moves for robots too: a robot ahead "
                   "in the mover's scan, and any move that would make two robots overlap "
                   "(fzc sim's --guard-robots, on in its fzc stack; needs --guard; phase "
                   "coordinate)")
@click.option("-q", "--quiet", is_flag=True, help="print nothing but errors")
@guarded(1)
def tune(rules_file, phase_name, worlds, aggregate, rules_dir, system, algorithm, pop, iters,
         seed, out, front_dir, checkpoint, resume, workers, scheduler, give_way, escape_after,
         slow_within, seek_clear, seek_ahead, guard, guard_robots, quiet):
    """Tune RULES.fz's parameters in one training phase (paper section IV)."""
    stage = Stage(resume)
    try:
        _tune(stage, rules_file, phase_name, worlds, aggregate, rules_dir, system, algorithm,
              pop, iters, seed, out, front_dir, checkpoint, resume, workers, scheduler,
              give_way, escape_after, slow_within, seek_clear, seek_ahead, guard, guard_robots,
              quiet)
    except KeyboardInterrupt:  # outside the iterations (those end in Interrupted)
        click.echo(stage.interrupted(), err=True)
        sys.exit(130)


class Stage:
    """Where a tune command is, for what a Ctrl-C there leaves: before the run (only
    with --resume a checkpoint to go on from), or writing the outputs of a finished
    run (its checkpoint holds it all; --resume writes them)."""

    def __init__(self, resume: bool):
        self.resume = resume
        self.at = "setup"
        self.checkpoint: Optional[str] = None
        self.command = None  # () -> the command that resumes

    def interrupted(self) -> str:
        if self.at == "done":
            return "fzc: interrupted; the run is complete and its outputs are written"
        if self.at == "write":
            return (f"fzc: interrupted while writing the outputs; the run is complete and "
                    f"{self.checkpoint} holds it. Write them with:\n    {self.command()}")
        if self.resume and self.command is not None:
            return (f"fzc: interrupted before the run went on; {self.checkpoint} is as it "
                    f"was. Resume with:\n    {self.command()}")
        if self.resume:
            return "fzc: interrupted before the run went on; its checkpoint is as it was"
        return ("fzc: interrupted before the first iteration was saved: there is nothing to "
                "resume; run the command again")


def _tune(stage, rules_file, phase_name, worlds, aggregate, rules_dir, system, algorithm, pop,
          iters, seed, out, front_dir, checkpoint, resume, workers, scheduler, give_way,
          escape_after, slow_within, seek_clear, seek_ahead, guard, guard_robots, quiet):
    from ..sim.cli import default_rules
    from . import progress as prog
    from .phases import ProblemSpec, phase
    from .run import Interrupted, RunConfig, tune as run_tune, write_outputs

    ph = phase(phase_name)
    if guard_robots and not guard:
        raise FzError("--guard-robots needs a guard to stop moves by: --guard M")
    if seek_ahead and not seek_clear:
        raise FzError("--seek-ahead needs a seek_clear to cap: --seek-clear M")
    if workers is not None and scheduler is not None:
        raise FzError("give --workers or --scheduler, not both")
    if scheduler is not None:
        from .dist import check_address

        check_address(scheduler)  # before the problem is built: a bad address fails fast
    for path, option in ((out, "--out"), (checkpoint, "--checkpoint"), (front_dir, "--front"),
                         (rules_dir, "--rules"), *((w, "--world") for w in worlds)):
        refuse_empty(path, option)  # '' names no file: not "not given"
    if not Path(rules_file).exists():
        raise FzError(Diagnostic("rule file not found", rules_file))
    cfg = RunConfig(algorithm=algorithm, pop=pop, iters=ph.iters if iters is None else iters,
                    seed=seed)
    cfg.check()
    worlds = list(worlds) or [default_world(phase_name, rules_file)]
    for w in worlds:
        if not Path(w).exists():
            raise FzError(Diagnostic("world file not found", w))
    rdir = Path(rules_dir) if rules_dir else default_rules(worlds[0])
    if rules_dir and not Path(rules_dir).is_dir():
        raise FzError(Diagnostic("no such folder (--rules)", rules_dir))
    out = out or default_out(rules_file)
    if same_file(out, rules_file):
        raise FzError(Diagnostic("--out would overwrite the file being tuned", out))
    checkpoint = checkpoint or default_checkpoint(out)
    _check_outputs(rules_file, worlds, rdir, ph.role, out, checkpoint, front_dir)

    spec = ProblemSpec.from_files(phase_name, rules_file, worlds, rdir, system, aggregate,
                                  {"give_way": give_way, "escape_after": escape_after,
                                   "slow_within": slow_within, "seek_clear": seek_clear,
                                   "seek_ahead": seek_ahead,
                                   "guard": guard, "guard_robots": guard_robots})
    stage.checkpoint = checkpoint
    stage.command = lambda: _resume_command(rules_file, phase_name, worlds, rdir, system, cfg,
                                            out, front_dir, checkpoint, workers, scheduler,
                                            aggregate, spec.episode)
    problem = spec.build()
    problem.check_worlds()  # a start that ends every episode at once: say so now
    if not quiet:  # as fzc sim does: a coarse step, an obstacle outside the box
        echo_diags([d for w in problem.worlds for d in w.warnings]
                   + problem.start_warnings() + _phase_warnings(ph.name, problem.worlds))
    if scheduler is not None:
        from .dist import DaskEvaluator

        evaluator = DaskEvaluator(spec, scheduler)
    else:
        from .dist import LocalEvaluator

        evaluator = LocalEvaluator(problem, workers)

    say = (lambda *a, **k: None) if quiet else click.echo
    try:
        def ready(resumed_from):
            start = problem.evaluate(problem.x0[None, :])[0]
            say(f"tuning {problem.system} ({len(problem.names)} parameters) of {rules_file}: "
                f"phase {ph.name}, "
                + (f"world {worlds[0]}" if len(worlds) == 1 else
                   f"worlds {', '.join(worlds)} ({aggregate} over the {len(worlds)})")
                + f", fixed controllers from {rdir}"
                + "".join(f", {n.replace('_', ' ')} {v:g}" for n, v in spec.episode))
            say(f"{algorithm}, population {cfg.pop}, {cfg.iters} iterations, seed {cfg.seed}, "
                f"{evaluator.describe()}"
                + (f"; resumed after iteration {resumed_from}" if resumed_from is not None
                   else ""))
            say("start (the file's values): " + ", ".join(
                f"{n} = {v:.6g}" for n, v in zip(problem.objectives, start)))

        try:
            result = run_tune(problem, cfg, evaluate=evaluator, checkpoint=checkpoint,
                              resume=resume, progress=prog.make(quiet),
                              on_ready=None if quiet else ready)
        except Interrupted as e:
            click.echo(f"fzc: interrupted after iteration {e.iteration}; {e.checkpoint} holds "
                       f"it. Resume with:\n    {stage.command()}", err=True)
            sys.exit(130)
        failures = getattr(evaluator, "failures", 0)
    finally:
        evaluator.close()
    stage.at = "write"
    written = write_outputs(problem, result, cfg, out, front_dir)
    stage.at = "done"
    i = result.chosen
    Fi = result.F[i]
    say(f"chosen (smallest eq-24 sum of {len(result.F)} on the front): " + ", ".join(
        f"{n} = {v:.6g}" for n, v in zip(problem.objectives, Fi))
        + f"; weighted {float(problem.weighted(Fi[None, :])[0]):.6g}")
    if result.merger is not None and len(result.labels):
        groups = result.merger.groups(result.labels[i])
        say(f"merged sets: {len(groups)} group(s); {result.merger.distinct(result.labels[i])} "
            f"distinct of {result.merger.n_labels} sets")
    if failures:
        say(f"warning: {failures} evaluation(s) failed twice and were scored infeasible")
    for note in written.notes:  # even with --quiet: the file is not what the run merged
        click.echo(f"{written.out}: warning: {note}", err=True)
    say(f"wrote {written.out}, {written.history}"
        + (f", {len(written.front) - 2} front solutions + front.csv + front.png in {front_dir}"
           if front_dir else ""))
    if written.lint is not None:
        from .lint import format_counts

        say(f"lint ({written.out}): {format_counts(written.lint)}")
