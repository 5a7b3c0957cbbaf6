"""`fzc tune` end to end: a tiny real run per phase, byte-identical outputs
(same seed, --workers 1 or 2), a run killed with SIGKILL or stopped with Ctrl-C
and resumed, and bad arguments (a clear message, no traceback)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
from click.testing import CliRunner

from fzc.cli import main

from conftest import ROOT, RULES

WORLDS = ROOT / "worlds"
FILES = {"avoid": "flc1_avoid.fz", "select": "flc1_select.fz", "coordinate": "flc2.fz"}
WORLD = {"avoid": "phase1.toml", "select": "phase2.toml", "coordinate": "phase3.toml"}


def args(phase, out, *more, pop=4, iters=2, seed=1):
    return ["tune", str(RULES / FILES[phase]), "--phase", phase, "--world",
            str(WORLDS / WORLD[phase]), "--rules", str(RULES), "--pop", str(pop), "--iters",
            str(iters), "--seed", str(seed), "--out", str(out), *more]


def edited_world(tmp_path, name, source, old, new):
    """A copy of worlds/SOURCE with OLD replaced by NEW, as tmp_path/NAME."""
    w = tmp_path / name
    w.write_text((WORLDS / source).read_text(encoding="utf-8").replace(old, new))
    return w


def args_on(world, phase, out, *more, **kw):
    """args() with --world WORLD instead of the phase's own."""
    argv = args(phase, out, *more, **kw)
    argv[argv.index("--world") + 1] = str(world)
    return argv


def run(argv):
    r = CliRunner().invoke(main, argv, catch_exceptions=False)
    out = r.output + (r.stderr if r.stderr_bytes is not None else "")
    return r.exit_code, out


def outputs(d):
    """Every file under d (the checkpoint too) -> bytes; png left out."""
    return {p.relative_to(d).as_posix(): p.read_bytes() for p in sorted(d.rglob("*"))
            if p.is_file() and p.suffix != ".png"}


@pytest.mark.parametrize("phase", ["avoid", "select", "coordinate"])
def test_a_tiny_run_of_each_phase(phase, tmp_path):
    code, out = run(args(phase, tmp_path / "out.fz", "--front", str(tmp_path / "front")))
    assert code == 0, out
    assert "chosen (smallest eq-24 sum" in out and "lint (" in out
    text = (tmp_path / "out.fz").read_text(encoding="utf-8")
    assert f"phase: {phase}" in text and f"source: {FILES[phase]}" in text
    assert str(tmp_path) not in text
    hist = (tmp_path / "out.history.csv").read_text(encoding="utf-8").splitlines()
    assert len(hist) == 3 and hist[0].startswith("iteration,evaluations,front_size,best_")
    front = sorted(p.name for p in (tmp_path / "front").iterdir())
    assert "front.csv" in front and "front.png" in front
    n = sum(name.startswith("solution-") for name in front)
    assert n >= 1 and len((tmp_path / "front" / "front.csv").read_text().splitlines()) == n + 1
    assert (tmp_path / "out.checkpoint.json").is_file()


def test_same_seed_same_bytes_with_one_or_two_workers(tmp_path):
    runs = []
    for k, w in (("a", "1"), ("b", "2"), ("c", "2")):
        d = tmp_path / k
        d.mkdir()
        code, out = run(args("coordinate", d / "out.fz", "--front", str(d / "front"),
                             "--workers", w, "--quiet", pop=6, iters=3, seed=11))
        assert code == 0 and out == "", out
        runs.append(outputs(d))
    assert runs[0] == runs[1] == runs[2]
    assert set(runs[0]) >= {"out.fz", "out.history.csv", "out.checkpoint.json", "front/front.csv"}
    d = tmp_path / "other-seed"
    d.mkdir()
    run(args("coordinate", d / "out.fz", "--quiet", pop=6, iters=3, seed=12))
    assert outputs(d)["out.fz"] != runs[0]["out.fz"]


# ---------------------------------------------------------------- SIGKILL, Ctrl-C

DRIVER = r"""
import signal, sys, time
# Ctrl-C as at a terminal, even where the test runs in a background job, whose
# children inherit SIGINT ignored (Python then installs no handler of its own)
signal.signal(signal.SIGINT, signal.default_int_handler)
STOP = int(sys.argv[1])
from fzc.tune import checkpoint
_save = checkpoint.save
def save(path, fp, state, *more):
    _save(path, fp, state, *more)
    print("saved", state["iteration"], flush=True)
    if state["iteration"] == STOP:  # hold here until the test's signal arrives
        time.sleep(120)
checkpoint.save = save
from fzc.cli import main
sys.argv = ["fzc"] + sys.argv[2:]
main()
"""


def _start(argv, stop):
    """fzc with `argv`, pausing after it saves iteration `stop` (however loaded the
    machine, the signal then always lands mid-run, not after the run has ended)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable, "-c", DRIVER, str(stop), *argv],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=str(ROOT))


def _wait_for(proc, iteration):
    for line in proc.stdout:
        if line.strip() == f"saved {iteration}":
            return
    raise AssertionError(f"the run ended before iteration {iteration}: {proc.stderr.read()}")


@pytest.mark.parametrize("how", ["sigkill", "sigint"])
def test_killed_or_interrupted_then_resumed_equals_uninterrupted(how, tmp_path):
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    ref.mkdir()
    cut.mkdir()
    iters = 6
    code, out = run(args("select", ref / "out.fz", "--front", str(ref / "front"), "--quiet",
                         pop=6, iters=iters, seed=21))
    assert code == 0, out
    argv = args("select", cut / "out.fz", "--front", str(cut / "front"), "--quiet", pop=6,
                iters=iters, seed=21)
    proc = _start(argv, 2)
    try:
        _wait_for(proc, 2)
        proc.send_signal(signal.SIGKILL if how == "sigkill" else signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    if how == "sigkill":
        assert proc.returncode == -signal.SIGKILL
        assert not (cut / "out.fz").exists()
    else:
        assert proc.returncode == 130, err
        assert "interrupted after iteration" in err and "--resume" in err
        assert "Traceback" not in err
    code, out = run(argv + ["--resume"])
    assert code == 0, out
    assert outputs(cut) == outputs(ref)


def test_naming_the_system_tuned_anyway_is_the_same_run(tmp_path):
    """--system NAME of the file's only system: the same checkpoint, so a run started
    without it resumes with it (and the bytes are the same)."""
    a, b = tmp_path / "a", tmp_path / "b"
    code, out = run(args("select", a / "out.fz", "--quiet", iters=1))
    assert code == 0, out
    code, out = run(args("select", b / "out.fz", "--quiet", "--system", "select", iters=1))
    assert code == 0, out
    assert outputs(a) == outputs(b)
    code, out = run(args("select", a / "out.fz", "--quiet", "--resume", "--system", "select"))
    assert code == 0, out


def _interrupt(monkeypatch, where):
    """Ctrl-C inside `where` (module, name): the first call raises KeyboardInterrupt."""
    mod, name = where
    real = getattr(mod, name)
    calls = []

    def hit(*a, **k):
        calls.append(1)
        if len(calls) == 1:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(mod, name, hit)


def test_ctrl_c_before_the_first_iteration_says_there_is_nothing_to_resume(tmp_path,
                                                                           monkeypatch):
    from fzc.tune.phases import ProblemSpec

    _interrupt(monkeypatch, (ProblemSpec, "build"))
    code, out = run(args("select", tmp_path / "out.fz", "--quiet"))
    assert code == 130 and "nothing to resume; run the command again" in out, out
    assert "Traceback" not in out and not (tmp_path / "out.checkpoint.json").exists()


def test_ctrl_c_while_the_file_values_are_scored_leaves_a_run_to_resume(tmp_path, monkeypatch):
    from fzc.tune.phases import Problem

    ref, cut = tmp_path / "ref", tmp_path / "cut"
    code, out = run(args("select", ref / "out.fz"))
    assert code == 0, out
    _interrupt(monkeypatch, (Problem, "evaluate"))  # the start's figures (not --quiet)
    code, out = run(args("select", cut / "out.fz"))
    assert code == 130 and "interrupted after iteration 0" in out and "--resume" in out, out
    monkeypatch.undo()
    code, out = run(args("select", cut / "out.fz", "--quiet", "--resume"))
    assert code == 0, out
    assert outputs(cut) == outputs(ref)


def test_ctrl_c_while_writing_the_outputs_says_how_to_write_them(tmp_path, monkeypatch):
    from fzc.tune import run as tune_run

    ref, cut = tmp_path / "ref", tmp_path / "cut"
    code, out = run(args("select", ref / "out.fz", "--quiet", "--front", str(ref / "front")))
    assert code == 0, out
    _interrupt(monkeypatch, (tune_run, "write_outputs"))
    argv = args("select", cut / "out.fz", "--quiet", "--front", str(cut / "front"))
    code, out = run(argv)
    assert code == 130 and "interrupted while writing the outputs; the run is complete" in out
    assert "--resume" in out and not (cut / "out.fz").exists(), out
    monkeypatch.undo()
    code, out = run(argv + ["--resume"])
    assert code == 0, out
    assert outputs(cut) == outputs(ref)


def test_a_ctrl_c_while_the_front_is_drawn_waits_for_the_figure(monkeypatch):
    """matplotlib's clean-up callbacks swallow a KeyboardInterrupt; the figure is drawn
    with Ctrl-C held back, and it comes after."""
    import threading

    from fzc.tune import run as tune_run

    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers are set in the main thread only")
    drawn = []

    def draw(*a):
        os.kill(os.getpid(), signal.SIGINT)
        drawn.append(1)

    monkeypatch.setattr(tune_run, "plot_front", draw)
    old = signal.signal(signal.SIGINT, signal.default_int_handler)  # a worker may ignore it
    try:
        with pytest.raises(KeyboardInterrupt):
            tune_run._drawing(None, None, 0, "x.png", "t")
    finally:
        signal.signal(signal.SIGINT, old)
    assert drawn == [1]


def test_resume_with_another_seed_is_refused(tmp_path):
    code, _ = run(args("select", tmp_path / "out.fz", "--quiet", seed=1))
    assert code == 0
    code, out = run(args("select", tmp_path / "out.fz", "--quiet", "--resume", seed=2))
    assert code == 1 and "different run" in out and "Traceback" not in out


# ---------------------------------------------------------------- bad arguments


def _bad_cases(tmp_path):
    notune = tmp_path / "notune.fz"
    text = (RULES / "flc2.fz").read_text(encoding="utf-8")
    notune.write_text(text[: text.index("  tune\n")], encoding="utf-8")
    notune_front = tmp_path / "front" / "solution-000.fz"  # a front's name
    notune_front.parent.mkdir()
    notune_front.write_text(text, encoding="utf-8")
    out = str(tmp_path / "o.fz")
    base = ["--rules", str(RULES), "--out", out, "--iters", "1", "--pop", "4"]
    f2, w3 = str(RULES / "flc2.fz"), str(WORLDS / "phase3.toml")
    return [
        (["tune", f2, "--phase", "coordinate", "--world", str(tmp_path / "none.toml"), *base],
         1, "world file not found"),
        (["tune", f2, "--phase", "avoid", "--world", str(WORLDS / "phase1.toml"), *base],
         1, "phase avoid tunes"),
        (["tune", str(notune), "--phase", "coordinate", "--world", w3, *base], 1,
         "no tunable parameters"),
        (["tune", str(tmp_path / "none.fz"), "--phase", "coordinate", "--world", w3, *base], 1,
         "rule file not found"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--pop", "2"], 2,
         "Invalid value for '--pop'"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--seed", "-1"], 2,
         "Invalid value for '--seed'"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--workers", "0"], 2,
         "Invalid value for '--workers'"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--give-way", "nan"], 2,
         "Invalid value for '--give-way'"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--slow-within", "inf"],
         2, "Invalid value for '--slow-within'"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--workers", "999"], 1,
         "--workers 999"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--workers", "1",
          "--scheduler", "tcp://127.0.0.1:1"], 1, "not both"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--resume",
          "--checkpoint", str(tmp_path / "none.json")], 1, "no checkpoint"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, "--rules", str(RULES), "--out", f2],
         1, "overwrite the file being tuned"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, "--rules", str(tmp_path), "--out",
          out], 1, "is not in this folder"),
        # outputs that would replace an input or each other, or cannot be written
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--checkpoint", w3], 1,
         f"{w3}: error: --checkpoint would overwrite the input file {w3}"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--checkpoint", out], 1,
         f"{out}: error: --out and --checkpoint name the same file"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, "--rules", str(RULES), "--out",
          str(RULES / "flc1_select.fz")], 1, "--out would overwrite the input file"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--front",
          str(tmp_path / "notune.fz")], 2, "Invalid value for '--front'"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, "--rules", str(RULES), "--out",
          str(tmp_path / "notune.fz" / "o.fz")], 1, "notune.fz is a file, not a folder"),
        (["tune", str(notune_front), "--phase", "coordinate", "--world", w3, *base,
          "--front", str(tmp_path / "front")], 1, "--front would replace or remove the input"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, "--rules", str(RULES), "--out",
          str(tmp_path / "fr" / "solution-000.fz"), "--front", str(tmp_path / "fr")], 1,
         "--out is named like a file of the front"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, *base, "--checkpoint",
          str(tmp_path / "fr" / "front.png"), "--front", str(tmp_path / "fr")], 1,
         "--checkpoint is named like a file of the front"),
        (["tune", f2, "--phase", "fly", "--world", w3], 2, "Invalid value for '--phase'"),
        (["tune", f2, "--world", w3], 2, "Missing option '--phase'"),
        (["tune", f2, "--phase", "coordinate", "--algorithm", "ga"], 2,
         "Invalid value for '--algorithm'"),
    ]


def test_bad_arguments_fail_clearly_without_a_traceback(tmp_path):
    before = {f: (RULES / f).read_bytes() for f in ("flc1_select.fz", "flc2.fz")}
    for argv, code, message in _bad_cases(tmp_path):
        got, out = run(argv)
        assert got == code and message in out and "Traceback" not in out, (argv, got, out)
    assert {f: (RULES / f).read_bytes() for f in before} == before
    assert not (tmp_path / "o.fz").exists()  # every case refused before the run


def test_the_cascade_may_write_the_tuned_roles_file_in_its_rules_folder(tmp_path):
    """docs/tune-cli.md's cascade: --rules rules/trained --out rules/trained/flc2.fz.
    The tuned role's file in --rules is not read, so writing it is no overwrite."""
    trained = tmp_path / "trained"
    trained.mkdir()
    for f in ("flc1_avoid.fz", "flc1_select.fz", "flc2.fz"):
        (trained / f).write_bytes((RULES / f).read_bytes())
    code, out = run(["tune", str(RULES / "flc2.fz"), "--phase", "coordinate", "--rules",
                     str(trained), "--out", str(trained / "flc2.fz"), "--pop", "4", "--iters",
                     "1", "-q"])
    assert code == 0, out
    assert (trained / "flc2.fz").read_text() != (RULES / "flc2.fz").read_text()  # tuned
    code, out = run(["tune", str(RULES / "flc2.fz"), "--phase", "coordinate", "--rules",
                     str(trained), "--out", str(trained / "flc1_select.fz"), "--pop", "4",
                     "--iters", "1", "-q"])
    assert code == 1 and "--out would overwrite the input file" in out, out


def test_a_start_that_ends_every_episode_at_once_is_refused_before_the_run(tmp_path):
    """Phase avoid ends an episode whose scan reads within D_MIN of an obstacle (eq
    19): a start that close makes every candidate inf, so it is said at the start's
    line before any iteration, not after the budget as "no feasible solution"."""
    w = tmp_path / "close.toml"
    w.write_text("[world]\nsize = [100, 100]\nmax_steps = 30\n[[obstacle]]\n"
                 "type = \"circle\"\ncenter = [50, 50]\nradius = 5\n[scenario]\n"
                 "target = [90, 90]\nstarts = [[55.55, 50, 1.57]]\n")
    argv = ["tune", str(RULES / "flc1_avoid.fz"), "--phase", "avoid", "--world", str(w),
            "--rules", str(RULES), "--out", str(tmp_path / "o.fz"), "--iters", "1", "--pop", "4"]
    code, out = run(argv)
    assert code == 1 and f"{w}:10: error: [scenario] starts: start 1 (55.55, 50) reads an " \
        "obstacle within 0.1 m" in out and "iteration" not in out, out
    w.write_text(w.read_text().replace("[[55.55, 50, 1.57]]", "[[88, 88, 0]]"))
    code, out = run(argv)
    assert code == 1 and "start 1 (88, 88) is within d_miss (5 m) of the target" in out, out
    assert not (tmp_path / "o.fz").exists()


def test_the_start_blamed_for_a_stop_at_once_is_the_one_whose_scan_reads_the_obstacle(
        tmp_path):
    """With several starts, the one named is the one whose own first scan ends the
    episode (eq 19), not the first start in the list."""
    w = tmp_path / "two.toml"
    w.write_text("[world]\nsize = [100, 100]\nmax_steps = 30\n[[obstacle]]\n"
                 "type = \"circle\"\ncenter = [50, 50]\nradius = 5\n[scenario]\n"
                 "target = [90, 90]\nstarts = [\n  [20, 20, 0],\n  [55.55, 50, 1.57],\n]\n")
    code, out = run(["tune", str(RULES / "flc1_avoid.fz"), "--phase", "avoid", "--world",
                     str(w), "--rules", str(RULES), "--out", str(tmp_path / "o.fz"),
                     "--iters", "1", "--pop", "4"])
    assert code == 1 and f"{w}:12: error: [scenario] starts: start 2 (55.55, 50) reads " \
        "an obstacle within 0.1 m" in out, out
    assert "start 1" not in out


def test_a_team_that_all_starts_at_the_target_is_refused_as_nothing_to_learn(tmp_path):
    """Phase coordinate with every start within d_miss: every candidate scores f5 =
    f6 = 0 (not inf), so the refusal says there is nothing to learn, at the starts'
    line. One robot at the target of several: a warning at its start, and the run
    goes on. Phase avoid with one of two at the target: that robot never scans (f1
    undefined), refused before the run instead of ending in "no feasible solution"."""
    team = "starts = [\n  [60, 80, 0.7532],\n  [150, 60, 0.9476],\n"
    w = edited_world(tmp_path, "at.toml", "phase3.toml", team + "  [70, 200, 0.5261],\n"
                     "  [200, 120, 0.9653],\n", "starts = [\n  [380, 381, 0.75],\n"
                     "  [379, 380, 0.9],\n")  # the target is (380, 380)
    line = w.read_text().splitlines().index("starts = [") + 1
    code, out = run(args_on(w, "coordinate", tmp_path / "o.fz", iters=1))
    assert code == 1 and f"{w}:{line}: error: [scenario] starts: every robot starts at the " \
        "target" in out and "f5 = f6 = 0: there is nothing to learn" in out, out
    assert "would score inf" not in out and not (tmp_path / "o.fz").exists()
    w = edited_world(tmp_path, "one.toml", "phase3.toml", team,
                     "starts = [\n  [380, 381, 0.75],\n  [150, 60, 0.9476],\n")
    code, out = run(args_on(w, "coordinate", tmp_path / "o.fz", iters=1))
    assert code == 0 and f"{w}:{line + 1}: warning: [scenario] starts: start 1 (380, 381) " \
        "is within d_miss (5 m) of the target" in out, out
    p1 = edited_world(tmp_path, "p1.toml", "phase1.toml", "starts = [[290, 250, 1.5708]]",
                      "starts = [[290, 250, 1.5708], [480, 479, 0]]")  # target (480, 480)
    code, out = run(args_on(p1, "avoid", tmp_path / "a.fz", iters=1))
    assert code == 1 and "start 2 (480, 479) is within d_miss (5 m) of the target" in out \
        and "f1" in out and "iteration" not in out, out

@pytest.mark.parametrize("tuned", [False, True])
def test_a_bad_avoidance_output_unit_says_where_as_fzc_sim_does(tuned, tmp_path):
    """The avoidance controller's unit (deg or rad) is checked at the unit in the file,
    whether that file is a fixed controller of --rules or the one being tuned."""
    rd = tmp_path / "rules"
    rd.mkdir()
    for f in FILES.values():
        (rd / f).write_text((RULES / f).read_text())
    av = rd / "flc1_avoid.fz"
    src = av.read_text()
    line = next(i for i, ln in enumerate(src.splitlines(), 1) if ln.strip().startswith("output"))
    col = src.splitlines()[line - 1].index("deg") + 1
    av.write_text(src.replace("] deg", "] m", 1))
    phase = "avoid" if tuned else "coordinate"
    rule = av if tuned else RULES / FILES[phase]
    code, out = run(["tune", str(rule), "--phase", phase, "--world", str(WORLDS / WORLD[phase]),
                     "--rules", str(rd), "--pop", "4", "--iters", "1",
                     "--out", str(tmp_path / "o.fz")])
    assert code == 1 and f"{av}:{line}:{col}: error: the avoidance controller's output unit " \
        "is deg or rad, not 'm'" in out, out


def test_the_help_says_the_rules_default_as_the_lookup_makes_it():
    """rules/trained is the default only with all three files in it (else rules/)."""
    code, out = run(["tune", "--help"])
    assert code == 0 and "rules/trained if it has the three files" in " ".join(out.split())
    assert "if it exists" not in out


def test_default_world_comes_from_the_phase(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    code, out = run(["tune", str(RULES / "flc1_select.fz"), "--phase", "select", "--rules",
                     str(RULES), "--pop", "4", "--iters", "1", "--out", str(tmp_path / "o.fz")])
    assert code == 0, out
    assert "world worlds/phase2.toml" in out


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


def _small(tmp_path):
    p = tmp_path / "small.toml"
    p.write_text(SMALL, encoding="utf-8")
    return p


def test_two_worlds_write_a_header_naming_both_and_resume_with_them(tmp_path):
    small = _small(tmp_path)
    argv = args("select", tmp_path / "out.fz", "--world", str(small), pop=4, iters=2)
    code, out = run(argv)
    assert code == 0, out
    assert f"worlds {WORLDS / 'phase2.toml'}, {small} (mean over the 2)" in out
    text = (tmp_path / "out.fz").read_text(encoding="utf-8")
    assert "# worlds: phase2.toml, small.toml\n" in text
    assert "# aggregate: mean of each objective over the 2 worlds\n" in text
    assert str(tmp_path) not in text and str(WORLDS) not in text
    hist = (tmp_path / "out.history.csv").read_text(encoding="utf-8").splitlines()
    assert hist[0] == "iteration,evaluations,front_size,best_f3,best_f4,best_weighted"
    assert len(hist) == 3
    # the same worlds resume; one world, or the other order, is another run
    code, out = run(args("select", tmp_path / "out.fz", "--world", str(small), "--quiet",
                         "--resume", pop=4, iters=3))
    assert code == 0, out
    for other in (args("select", tmp_path / "out.fz", "--quiet", "--resume", pop=4, iters=4),
                  ["tune", str(RULES / FILES["select"]), "--phase", "select", "--world",
                   str(small), "--world", str(WORLDS / "phase2.toml"), "--rules", str(RULES),
                   "--pop", "4", "--iters", "4", "--seed", "1", "--out",
                   str(tmp_path / "out.fz"), "--quiet", "--resume"],
                  args("select", tmp_path / "out.fz", "--world", str(small), "--quiet",
                       "--aggregate", "max", "--resume", pop=4, iters=4)):
        code, out = run(other)
        assert code == 1 and "different run" in out and "Traceback" not in out, out


def test_two_worlds_same_bytes_with_one_or_two_workers_and_max_differs(tmp_path):
    small = _small(tmp_path)
    runs = {}
    for k, w, agg in (("a", "1", "mean"), ("b", "2", "mean"), ("m", "2", "max")):
        d = tmp_path / k
        d.mkdir()
        code, out = run(args("select", d / "out.fz", "--world", str(small), "--workers", w,
                             "--aggregate", agg, "--front", str(d / "front"), "--quiet",
                             pop=6, iters=2, seed=3))
        assert code == 0 and out == "", out
        runs[k] = outputs(d)
    assert runs["a"] == runs["b"]
    assert b"# aggregate: max of each" in runs["m"]["out.fz"]
    assert runs["m"]["out.checkpoint.json"] != runs["a"]["out.checkpoint.json"]


def test_a_bad_world_among_several_fails_clearly_naming_it(tmp_path):
    small = _small(tmp_path)
    base = ["--rules", str(RULES), "--out", str(tmp_path / "o.fz"), "--iters", "1", "--pop", "4"]
    f2, w3 = str(RULES / "flc2.fz"), str(WORLDS / "phase3.toml")
    line = SMALL.splitlines().index("starts = [[30, 30, 0.7854]]") + 1
    bad = tmp_path / "bad.toml"
    bad.write_text("[world]\nname = 'b'\nsize = [100, 100]\n[scenario]\ntarget = [1, 1]\n",
                   encoding="utf-8")
    cases = [
        (["tune", f2, "--phase", "coordinate", "--world", w3, "--world", str(small), *base],
         f"{small}:{line}:1: error: phase coordinate needs a team"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, "--world",
          str(tmp_path / "none.toml"), *base], f"{tmp_path / 'none.toml'}: error: world file "
                                               f"not found"),
        (["tune", str(RULES / "flc1_select.fz"), "--phase", "select", "--world",
          str(WORLDS / "phase2.toml"), "--world", str(bad), *base], f"{bad}:"),
        (["tune", f2, "--phase", "coordinate", "--world", w3, "--world", w3, *base,
          "--aggregate", "median"], "Invalid value for '--aggregate'"),
    ]
    for argv, message in cases:
        got, out = run(argv)
        assert got == (2 if "--aggregate" in argv else 1), (argv, out)
        assert message in out and "Traceback" not in out, (argv, out)
    assert not (tmp_path / "o.fz").exists()


def test_the_resume_command_repeats_every_world_and_the_aggregate():
    from fzc.tune.cli import _resume_command
    from fzc.tune.run import RunConfig

    cfg = RunConfig("mgapso", pop=4, iters=2, seed=1)
    two = _resume_command("r.fz", "select", ["a.toml", "b c.toml"], "rules", None, cfg, "o.fz",
                          None, "o.ck.json", None, None, "max")
    assert ("--phase select --world a.toml --world 'b c.toml' --aggregate max --rules rules"
            in two) and two.endswith("--resume")
    one = _resume_command("r.fz", "select", ["a.toml"], "rules", None, cfg, "o.fz", None,
                          "o.ck.json", None, None, "mean")
    assert "--world a.toml --rules rules" in one and "--aggregate" not in one


def test_out_into_a_new_folder_makes_it(tmp_path):
    out = tmp_path / "results" / "learned" / "flc2.fz"
    code, text = run(args("coordinate", out, "--quiet", pop=4, iters=1))
    assert code == 0, text
    assert out.is_file() and (out.parent / "flc2.checkpoint.json").is_file()
    blocked = tmp_path / "file"
    blocked.write_text("x")
    code, text = run(args("coordinate", blocked / "flc2.fz", "--quiet", pop=4, iters=1))
    assert code != 0 and f"--out: {blocked} is a file, not a folder" in text
    assert "Traceback" not in text


def test_a_world_warning_is_printed_unless_quiet(tmp_path):
    """As fzc sim: a coarse step (dt 1 s: 1.5 m a step for a 1 m robot) is said, at its
    line, and the run goes on."""
    w = edited_world(tmp_path, "coarse.toml", "phase1.toml", "dt = 0.5", "dt = 1")
    argv = args_on(w, "avoid", tmp_path / "out.fz", iters=1)
    code, out = run(argv)
    assert code == 0, out
    assert f"{w}:" in out and "warning: [world] dt: one step at the top speed" in out
    code, out = run(argv + ["--quiet", "--out", str(tmp_path / "q.fz")])
    assert code == 0 and "warning" not in out


def test_training_flc2_where_the_team_waits_warns_that_f5_says_nothing(tmp_path):
    """A coordinate-phase world with lane_hold brings every team in together whatever
    FLC2 does: the run says so (f5 is 0, f6 alone chooses) and goes on; the other
    phases, which do not score the spread, say nothing of it."""
    w = edited_world(tmp_path, "held.toml", "phase3.toml", "d_miss = 5\n",
                     "d_miss = 5\napproach = \"lanes\"\nlane_hold = 9\n")
    code, out = run(args_on(w, "coordinate", tmp_path / "out.fz", iters=1))
    assert code == 0, out
    line = w.read_text().splitlines().index("lane_hold = 9") + 1
    assert f"{w}:{line}: warning: the world waits for the team" in out
    assert "f5 (the spread) is 0" in out
    code, out = run(args_on(w, "select", tmp_path / "sel.fz", iters=1))
    assert code == 0, out
    assert "waits for the team" not in out


def test_episode_options_train_with_robots_giving_way(tmp_path):
    """--give-way / --escape-after reach the training episodes: the start's objectives
    change, the header and the resume command carry them, and a checkpoint of a run
    without them is another run's."""
    base = args("coordinate", tmp_path / "plain.fz", pop=4, iters=1)
    code, plain = run(base)
    assert code == 0, plain
    code, out = run(args("coordinate", tmp_path / "gw.fz", "--give-way", "3",
                         "--escape-after", "60", pop=4, iters=1))
    assert code == 0, out
    assert "give way 3, escape after 60" not in plain
    assert ", escape after 60, give way 3" in out
    start = [ln for ln in out.splitlines() if ln.startswith("start (")]
    assert start and start != [ln for ln in plain.splitlines() if ln.startswith("start (")]
    text = (tmp_path / "gw.fz").read_text(encoding="utf-8")
    assert "# episode: escape_after 60 steps, give_way 3 m\n" in text
    assert "# episode:" not in (tmp_path / "plain.fz").read_text(encoding="utf-8")
    # resuming the plain run with an option is another run; the same options resume
    code, out = run(base[:-1] + [str(tmp_path / "plain.fz"), "--give-way", "3", "--resume",
                                 "--quiet"])
    assert code == 1 and "different run" in out, out
    code, out = run(args("coordinate", tmp_path / "gw.fz", "--give-way", "3",
                         "--escape-after", "60", "--resume", "--quiet", pop=4, iters=2))
    assert code == 0, out


def test_episode_options_are_checked():
    for extra, code, message in (
            (["--phase", "avoid", "--give-way", "3"], 1,
             "--give-way means nothing in phase avoid"),
            (["--phase", "select", "--give-way", "-1"], 2, "Invalid value for '--give-way'"),
            (["--phase", "select", "--escape-after", "2.5"], 2,
             "Invalid value for '--escape-after'"),
            (["--phase", "select", "--slow-within", "8"], 1,
             "--slow-within means nothing in phase select (FLC2 is off there: every robot "
             "moves at v0): it goes with phase coordinate"),
            (["--phase", "coordinate", "--slow-within", "-1"], 2,
             "Invalid value for '--slow-within'"),
            (["--phase", "avoid", "--seek-clear", "8"], 1,
             "--seek-clear means nothing in phase avoid (the avoidance controller runs "
             "alone there): it goes with phases select and coordinate"),
            (["--phase", "select", "--guard", "0.5", "--guard-robots"], 1,
             "--guard-robots is not taken in phase select: fzc tune trains the guard for "
             "robots with FLC2 only"),
            (["--phase", "coordinate", "--guard-robots"], 1,
             "--guard-robots needs a guard to stop moves by: --guard M"),
            (["--phase", "select", "--seek-ahead", "25"], 1,
             "--seek-ahead needs a seek_clear to cap: --seek-clear M"),
            (["--phase", "avoid", "--seek-clear", "8", "--seek-ahead", "25"], 1,
             "means nothing in phase avoid"),
            (["--phase", "select", "--seek-ahead", "-1"], 2,
             "Invalid value for '--seek-ahead'")):
        phase = extra[1]
        argv = ["tune", str(RULES / FILES[phase]), "--world", str(WORLDS / WORLD[phase]),
                "--rules", str(RULES), "--pop", "4", "--iters", "1", *extra]
        got, out = run(argv)
        assert got == code and message in out and "Traceback" not in out, (extra, out)


def test_the_resume_command_repeats_the_episode_options():
    from fzc.tune.cli import _resume_command
    from fzc.tune.run import RunConfig

    cfg = RunConfig("mgapso", pop=4, iters=2, seed=1)
    cmd = _resume_command("r.fz", "coordinate", ["a.toml"], "rules", None, cfg, "o.fz", None,
                          "o.ck.json", None, None, "mean",
                          (("escape_after", 60), ("give_way", 2.123456789), ("guard", 0.5),
                           ("guard_robots", True)))
    assert ("--world a.toml --escape-after 60 --give-way 2.123456789 --guard 0.5 "
            "--guard-robots --rules rules") in cmd
