"""`fzc repro`: reproduce the paper end to end (fzc/repro/pipeline.py).

    fzc repro [--runs 10] [--quick] [--out DIR] [--seed S] [--workers N] [--retrain]

Without --out (and without --quick) it writes the repository's places:
rules/trained/ (the chosen M-GA-PSO chain's three files, if they pass the install
check against the hand-set rules; else they stay in build/repro/candidate/ and
rules/trained is left as it was), docs/reproduction.md and docs/figures/, with its
work files in build/repro/. `--quick` (tiny
budgets, 1 run unless --runs says otherwise; a few minutes) and `--out DIR`
keep everything inside one folder (default for --quick: build/repro-quick).
Finished phases are reused from the work folder when their settings and inputs
are the same, and a phase cut short resumes from its checkpoint, so an
interrupted reproduction goes on where it stopped (the
tuner's code is not compared: `--retrain` after changing it).

Exit codes: 0 done (whether or not the targets are met: the report says);
1 bad input; 2 bad usage; 3 internal error; 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import sys

import click

from ..cliutil import guarded, refuse_empty
from ..errors import FzError


MAX_RUNS = 1000  # seeds; each trains 3 chains (one per algorithm) of ~30 s at the full budget


@click.command()
@click.option("--runs", type=int, default=None,
              help="runs (seeds) per algorithm [default: 10; 1 with --quick]")
@click.option("--quick", is_flag=True, help="tiny budgets: checks the pipeline in minutes")
@click.option("--out", type=click.Path(file_okay=False), default=None,
              help="put everything (runs, trained rules, report, figures) in DIR")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="the first run's seed (run k uses seed + k - 1)")
@click.option("--rules", "source", type=click.Path(file_okay=False), default="rules",
              show_default=True, help="the hand-set rule files every run starts from")
@click.option("--worlds", type=click.Path(file_okay=False), default="worlds",
              show_default=True,
              help="folder with the training worlds (phase1-3, train_*), test_a, test_b, "
                   "corners .toml")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="threads evaluating a population (default: every core)")
@click.option("--retrain", is_flag=True,
              help="run every phase again, even those finished before with the same settings")
@click.option("-q", "--quiet", is_flag=True, help="print nothing but errors")
@guarded(1)
def repro(runs, quick, out, seed, source, worlds, workers, retrain, quiet):
    """Train all three controllers (3 algorithms x RUNS seeds), evaluate, write the report."""
    from pathlib import Path

    from .pipeline import Layout, reproduce
    from .train import FILES, FULL, QUICK

    refuse_empty(out, "--out")
    runs = (1 if quick else 10) if runs is None else runs
    if not 1 <= runs <= MAX_RUNS:
        raise FzError(f"--runs must be from 1 to {MAX_RUNS}, got {runs}")
    if seed < 0:
        raise FzError(f"--seed must be >= 0, got {seed}")
    for f in FILES.values():
        if not (Path(source) / f).is_file():
            raise FzError(f"{source}: no {f} here (--rules names the folder of the hand-set "
                          f"rule files)")
    from .train import WORLDS

    needed = [f for fs in WORLDS.values() for f in fs] + ["test_a.toml", "test_b.toml",
                                                          "corners.toml"]
    for w in needed:
        if not (Path(worlds) / w).is_file():
            raise FzError(f"{worlds}: no {w} here (--worlds names the worlds folder)")
    _check_inputs(source, worlds, FILES, needed)
    layout = Layout.default(quick, out, source, worlds)
    _check_outputs(layout, out)
    budget = QUICK if quick else FULL
    say = (lambda s: None) if quiet else (lambda s: click.echo(s, err=True))
    from ..tune.run import Interrupted

    try:
        res = reproduce(layout, runs, budget, seed, workers=workers, log=say, retrain=retrain)
    except Interrupted as e:  # Ctrl-C in a phase's iterations: the tuner's own exception
        click.echo(f"fzc: interrupted (a phase after iteration {e.iteration}); the same "
                   "command goes on from there (finished phases reused, this one resumed "
                   f"from {e.checkpoint})", err=True)
        sys.exit(130)
    if not quiet:
        for t in res["targets"]:
            click.echo(f"{'met    ' if t['met'] else 'NOT MET'}  {t['target']}: {t['detail']}")
        where = (f"trained rules: {layout.trained}" if res["installed"]["ok"] else
                 f"trained rules NOT installed (install check): candidate in {layout.candidate}")
        click.echo(f"report: {layout.report}; {where}; {res['times']['total'] / 60:.1f} min")


def _check_inputs(source, worlds, files, needed) -> None:
    """Every world and hand-set rule file read and checked before the first of the
    training's 20 minutes, so that a typo in test_a.toml is not found after them: each
    world loads and has the starts of the largest team the evaluation runs on it
    (`robots_needed`), each rule file has its controller, and each phase's problem
    builds as the phase builds it (`check_phases`: something to tune, a team in
    phase 3's world)."""
    from pathlib import Path

    from ..errors import Diagnostic
    from ..module import load
    from ..sim.scenario import role_system
    from ..sim.toml_lines import TomlLines
    from ..sim.world import load_world
    from .evaluate import robots_needed
    from .train import check_phases

    need = robots_needed()
    for w in dict.fromkeys(needed):
        world = load_world(str(Path(worlds) / w))
        n, why = need.get(w, (0, ""))
        if world.n_robots < n:
            lines = TomlLines(world.text)
            line = lines.key("scenario", 0, "starts")
            raise FzError(Diagnostic(
                f"[scenario] starts: {world.n_robots} start{'s' * (world.n_robots != 1)}, "
                f"but fzc repro needs {n} here ({why})", world.path, line,
                source_line=lines.line_text(line) if line else None,
                hint=f"give the map at least {n} starts (a team takes the first N)"))
    for role, f in files.items():
        role_system(load(str(Path(source) / f)), {"coordinate": "flc2"}.get(role, role))
    check_phases(source, worlds)


def _check_outputs(layout, out) -> None:
    """Before any work: every folder the run writes into is (or can be made) a folder
    where a file can be written (`--out /dev/null`, `--out a_file/sub`), so that the
    run does not stop at its first write, after training."""
    from pathlib import Path

    from ..cliutil import probe_writable
    from ..errors import Diagnostic

    if out is not None:
        d = Path(out)
        for up in [d, *d.parents]:
            if up.exists():
                if not up.is_dir():
                    raise FzError(Diagnostic("--out names a file, not a folder" if up == d
                                             else f"--out: {up} is a file, not a folder", out))
                break
    option = "--out" if out is not None else "fzc repro"
    for f in (layout.work / "results.json", layout.candidate / "flc2.fz",
              layout.trained / "flc2.fz", layout.report, layout.figures / "fig8_corners.png"):
        probe_writable(f, option)


if __name__ == "__main__":  # python -m fzc.repro.cli
    repro()
