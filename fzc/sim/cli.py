"""`fzc sim` and `fzc plot`, as plain click commands (fzc/cli.py attaches them).

`fzc sim` exits 0 whenever the simulation ran, whatever its outcome (robots
that do not arrive are a result); 1 for bad input (a bad world, bad rules, an
unwritable output), printed as `path:line: error: ...`; 2 for bad usage
(click's own); 3 for an internal error, in one line (FZC_DEBUG=1 shows the
traceback).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import click

from ..cliutil import (FiniteFloatRange, check_writes, echo_diags, guarded, refuse_empty,
                       refuse_overwrite, write_atomic)
from ..errors import Diagnostic, FzError
from .stack import AHEAD, CLEAR, DEFAULT_STACK, ESCAPE, GUARD, HOLD, OPTIONS, SLOW, STACKS
from .stack import apply as apply_stack
from .world_check import APPROACHES, MAX_STEPS


def default_rules(world_path: str) -> Path:
    """rules/trained if it has the three files, else rules/ (in the current folder,
    else beside the world's folder: worlds/ and rules/ are siblings in the repository)."""
    from .scenario import FILES

    bases = [Path(), Path(world_path).resolve().parent.parent]
    for base in bases:
        for d in (base / "rules" / "trained", base / "rules"):
            if all((d / f).is_file() for f in FILES):
                return d  # relative to the current folder when found there
    raise FzError(Diagnostic("no rules folder with flc1_avoid.fz, flc1_select.fz and "
                             "flc2.fz found (rules/trained, rules/): give --rules DIR",
                             world_path))


def _write(path: str, text) -> None:
    """Write text (a str, or an iterable of str pieces) to path, atomically."""
    if path == "-":  # --json -: the JSON on standard output (the summary went to stderr)
        for piece in ((text,) if isinstance(text, str) else text):
            click.echo(piece, nl=False)
        click.echo()
        return
    import itertools

    pieces = (text,) if isinstance(text, str) else text
    try:
        write_atomic(Path(path), itertools.chain(pieces, ("\n",)))  # a text file's last \n
    except OSError as e:
        raise FzError(Diagnostic(f"cannot write: {e.strerror or e}", path))


@click.command()
@click.argument("world", type=click.Path(dir_okay=False))
@click.option("--rules", "rules_dir", type=click.Path(file_okay=False), default=None,
              help="folder with flc1_avoid.fz, flc1_select.fz, flc2.fz "
                   "(default: rules/trained if it has the three files, else rules/)")
@click.option("--robots", type=click.IntRange(min=1), default=None, help="use the first N starts")
@click.option("--switch", type=click.Choice(["fuzzy", "handcoded"]), default="fuzzy",
              show_default=True, help="FLC1's behaviour selector, or Fig 8's hand-coded switch")
@click.option("--no-coordination", is_flag=True, help="FLC2 off: every robot at nominal speed")
@click.option("--json", "json_out", type=click.Path(dir_okay=False), default=None,
              help="write the episode (trajectories, scans, speeds) as JSON (-: to "
                   "standard output, the summary then to standard error)")
@click.option("--plot", "plot_out", type=click.Path(dir_okay=False), default=None,
              help="draw the map and the trajectories (PNG)")
@click.option("--seed", type=click.IntRange(min=0, max=2**63 - 1), default=None,
              help="replace [world] seed (clutter, noise; a 64-bit integer, as the key)")
@click.option("--stack", type=click.Choice(STACKS), default=DEFAULT_STACK, show_default=True,
              help="fzc: lanes with the team waiting 9 m out, --escape-after 200, "
                   "--slow-within 8, --seek-clear 8, --seek-ahead 25, --guard 0.5, "
                   "--guard-robots wherever the world file and the flags are silent; "
                   "paper: the world file as it stands, every option off")
@click.option("--escape-after", type=click.IntRange(min=0, max=MAX_STEPS), default=None,
              help="a robot no nearer the target for N steps swaps its avoidance side, "
                   "or turns back to the target from a wall that leads away "
                   f"(0: off, the paper's selector; at most {MAX_STEPS}, the most steps "
                   f"a world runs; default: {ESCAPE} with --stack fzc, 0 with paper)")
@click.option("--give-way", type=FiniteFloatRange(min=0), default=0.0, show_default=True,
              help="a robot with another within M metres ahead (60 deg either side) moves "
                   "at 0.5 v0 (0: off)", metavar="M")
@click.option("--slow-within", type=FiniteFloatRange(min=0), default=None,
              help="a robot avoiding with something within M metres ahead moves at no "
                   "more than v0, the speed its avoidance was trained at (0: off; "
                   f"default: {SLOW:g} with --stack fzc, 0 with paper)",
              metavar="M")
@click.option("--seek-clear", type=FiniteFloatRange(min=0), default=None,
              help="a robot the selector sends to avoid seeks instead while the sector "
                   "toward its target is clear to it and the sectors beside it beyond M "
                   f"metres (0: off; default: {CLEAR:g} with --stack fzc, 0 with paper)",
              metavar="M")
@click.option("--seek-ahead", type=FiniteFloatRange(min=0), default=None,
              help="with --seek-clear, the sector toward the target need be clear no "
                   "further than M metres (0: to the target or the lidar's range; "
                   f"default: {AHEAD:g} with --stack fzc, 0 with paper)",
              metavar="M")
@click.option("--guard", type=FiniteFloatRange(min=0), default=None, metavar="M",
              help="a move that would end within M metres of an obstacle is not made: the "
                   "robot turns in place until it is free (0: off; default: "
                   f"{GUARD:g} with --stack fzc, 0 with paper)")
@click.option("--guard-robots/--no-guard-robots", default=None,
              help="the guard stops a move for robots too: one that would end within the "
                   "guard distance of a robot ahead in the mover's scan (not in its lane), "
                   "or overlapping any robot (the bumper: no two robots ever overlap; "
                   "default: on with --stack fzc and a guard, off with paper)")
@click.option("--see-robots/--no-see-robots", default=None,
              help="replace [lidar] see_robots: whether the robots show in each other's "
                   "scans (default: the world's, true unless it says otherwise)")
@click.option("--approach", type=click.Choice(APPROACHES), default=None,
              help="replace [scenario] approach: every robot seeks the target (point, the "
                   "paper's) or each comes in along its own lane round it (lanes; the "
                   "default with --stack fzc where the world does not say)")
@click.option("--lane-hold", type=FiniteFloatRange(min=0), default=None, metavar="M",
              help="replace [scenario] lane_hold: with lanes, each robot waits in its lane "
                   "M metres from the target until the team is there, then all go in "
                   "together (0: no wait; default with --stack fzc where the world does "
                   f"not say: {HOLD:g})")
@guarded(1)
def sim(world, rules_dir, robots, switch, no_coordination, json_out, plot_out, seed, stack,
        escape_after, give_way, slow_within, seek_clear, seek_ahead, guard, guard_robots,
        see_robots, approach, lane_hold):
    """Run WORLD.toml with fzc's control stack (--stack paper: the paper's); print
    per-robot results. WORLD - reads the world from standard input."""
    from .scenario import FILES, Controllers, Options, run_episode
    from .world import load_world

    for path, option in ((json_out, "--json"), (plot_out, "--plot"), (rules_dir, "--rules")):
        refuse_empty(path, option)  # '' names no file: not "not given"
    if world == "-":  # the world from standard input, its errors at <stdin>:LINE
        from ..cliutil import read_text
        from .world import parse_world

        w = parse_world(read_text("-"), "<stdin>", seed=seed)
    else:
        w = load_world(world, seed=seed)
    rdir = Path(rules_dir) if rules_dir else default_rules(world)
    if plot_out:
        from ..plot import check_format

        check_format(plot_out)
    check_writes([("--json", json_out), ("--plot", plot_out)],  # before the episode
                 [world] + [rdir / f for f in FILES])
    say = (lambda s: click.echo(s, err=True)) if json_out == "-" else click.echo
    if robots is not None:
        w = w.with_robots(robots)
    w = apply_stack(w, stack, approach, lane_hold, see_robots)
    given = {"escape_after": escape_after, "slow_within": slow_within,
             "seek_clear": seek_clear, "guard": guard}  # None: the stack's
    opts = Options(switch=switch, coordination=not no_coordination, give_way=give_way,
                   **{k: OPTIONS[stack][k] if v is None else v for k, v in given.items()})
    if guard_robots is None:  # the stack's, where a guard is left to stop moves by
        guard_robots = OPTIONS[stack]["guard_robots"] and opts.guard > 0
    opts = replace(opts, guard_robots=guard_robots)
    if seek_ahead is None:  # the stack's, where seek_clear is left to cap
        seek_ahead = OPTIONS[stack]["seek_ahead"] if opts.seek_clear > 0 else 0.0
    elif seek_ahead and not opts.seek_clear:
        raise FzError("--seek-ahead needs a seek_clear to cap: --seek-clear M"
                      + (" (the paper's stack has none)" if seek_clear is None else ""))
    opts = replace(opts, seek_ahead=seek_ahead)
    if guard_robots and not opts.guard:
        raise FzError("--guard-robots needs a guard to stop moves by: --guard M"
                      + (" (the paper's stack has none)" if guard is None else ""))
    echo_diags(w.warnings)
    ctl = Controllers.from_dir(rdir)
    res = run_episode(w, ctl, opts, record=bool(json_out or plot_out))
    say(f"{w.name}: {w.n_robots} robot{'' if w.n_robots == 1 else 's'}, rules {rdir}, "
               f"stack {stack}, switch {switch}, FLC2 {'off' if no_coordination else 'on'}, "
               f"seed {w.seed}"
               + (f", escape after {opts.escape_after} steps" if opts.escape_after else "")
               + (f", giving way within {give_way:g} m" if give_way else "")
               + (f", avoiding at v0 within {opts.slow_within:g} m" if opts.slow_within
                  else "")
               + (f", seeking where the way is clear ({opts.seek_clear:g} m beside"
                  + (f", {opts.seek_ahead:g} m ahead" if opts.seek_ahead else "") + ")"
                  if opts.seek_clear else "")
               + (f", stopping {opts.guard:g} m short of obstacles" if opts.guard else "")
               + (" and of robots (never overlapping)" if opts.guard_robots else "")
               + ("" if w.lidar.see_robots else ", robots unseen by each other")
               + (f", lanes from a {w.scenario.lane_ring:g} m ring"
                  if w.scenario.approach == "lanes" else "")
               + (f", waiting for the team {w.scenario.lane_hold:g} m out"
                  if w.scenario.approach == "lanes" and w.scenario.lane_hold else ""))
    say(res.summary())
    if json_out:
        _write(json_out, res.json_pieces())
    if plot_out:
        from ..plot import plot_world

        plot_world(w, res, plot_out)


@click.command(name="plot")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="PNG to write (default: FILE with .png)")
@guarded(1)
def plot(file, output):
    """Draw each input's membership functions of a rule file (Figs 11-12)."""
    from ..module import load
    from ..plot import plot_memberships

    refuse_empty(output, "-o")
    m = load(file)
    out = output or str(Path(file).with_suffix(".png"))
    refuse_overwrite(out, [file])
    n = plot_memberships(m, out)
    click.echo(f"{out}: {n} panel{'s' * (n != 1)}")
