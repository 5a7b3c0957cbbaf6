"""`fzc repro`: the reproduction pipeline end to end on a tiny budget (one run of
each algorithm, one or two iterations, small teams, capped episodes), and the
pieces that decide what the report says (targets, Table I, unseen maps)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest
from click.testing import CliRunner

from fzc.repro.cli import repro
from fzc.repro.evaluate import Plan, n_unseen, unseen_world_text, validation_world_text
from fzc.repro.pipeline import Layout, reproduce, shown
from fzc.sim.stack import AHEAD, CLEAR, ESCAPE, GUARD, HOLD, SLOW
from fzc.repro.report import table_one, targets
from fzc.repro.train import (AGGREGATE, FILES, Budget, pick_chain, retarget_expects,
                             train_chain, world_paths)
from fzc.repro.train import WORLDS as TRAIN_WORLDS

from conftest import ROOT, RULES

WORLDS = ROOT / "worlds"
TINY = Budget(pop=6, iters={"avoid": 1, "select": 1, "coordinate": 1}, name="test")
SMALL_PLAN = Plan(teams=(2, 3), noise=(2.0,), unseen=1, fig8_robots=3, max_steps=250,
                  validation=(2, 3))


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("repro")
    layout = Layout(d / "work", d / "trained", d / "report" / "reproduction.md",
                    d / "report" / "figures", RULES, WORLDS)
    res = reproduce(layout, runs=1, budget=TINY, seed=3, plan=SMALL_PLAN,
                    command="fzc repro (test)")
    return layout, res


def test_report_and_figures_are_written(tiny_run):
    layout, res = tiny_run
    text = layout.report.read_text(encoding="utf-8")
    for heading in ("## Targets", "## Table I", "## Fig 8", "## Figs 9-10",
                    "## Robustness: lidar noise", "## Maps nobody tuned on", "## Table II",
                    "## Figs 11-12", "## Where our results differ", "## What is left",
                    "## Which trained part",
                    "### The same teams, the robots left out of each other's scans"):
        assert heading in text, heading
    assert "**This is a reduced run**" in text
    # every figure the report links exists, is a PNG and is not empty
    links = [ln.split("](", 1)[1].rstrip(")") for ln in text.splitlines()
             if ln.startswith("![")]
    assert len(links) >= 10
    for rel in links:
        p = layout.report.parent / rel
        assert p.is_file(), rel
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert p.stat().st_size > 5000
    # the paper's Table I numbers sit beside ours
    assert "4.205 +- 0.976" in text and "0.63 +- 0.097" in text



def test_report_names_the_folders_the_run_used(tiny_run, tmp_path):
    """The report names --rules, the trained rules and --worlds as the run had them
    (relative to the current folder where they lie in it); with the default folders,
    or a results.json that predates the record, its text is what it always was."""
    import copy

    from fzc.repro.pipeline import notes
    from fzc.repro.report import differences, write_report

    layout, res = tiny_run
    assert res["meta"]["paths"] == {"rules": shown(layout.source),
                                    "trained": shown(layout.trained),
                                    "worlds": shown(layout.worlds)}

    def report(paths):
        r = copy.deepcopy(res)
        if paths is None:
            del r["meta"]["paths"]
        else:
            r["meta"]["paths"] = paths
        r["notes"] = notes(r)  # before differences(), which ends with them
        r["differences"], r["targets"] = differences(r), targets(r)
        return write_report(r, tmp_path / "r.md", {})

    default = {"rules": "rules", "trained": "rules/trained", "worlds": "worlds"}
    text = report(default)
    assert report(None) == text
    assert "rules/trained/flc2.fz" in text and "hand-set rule files in rules/ " in text
    assert "worlds/corners.toml" in text
    other = report({"rules": "my/hand", "trained": "out/trained", "worlds": "maps"})
    for old in ("rules/trained", "rules/ ", "rules/)", "worlds/"):
        assert old not in other, old
    assert "out/trained/flc2.fz" in other and "hand-set rule files in my/hand/ " in other
    assert "maps/corners.toml" in other and "maps/test_a.toml" in other


def test_shown_is_relative_inside_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert shown(Path("rules")) == "rules" and shown(tmp_path / "rules" / "trained") == \
        "rules/trained"
    assert shown(Path("/elsewhere/w")) == "/elsewhere/w" and shown(tmp_path) == "."

def test_results_are_sane(tiny_run):
    layout, res = tiny_run
    saved = json.loads((layout.work / "results.json").read_text(encoding="utf-8"))
    assert saved["meta"]["runs"] == 1
    chains = saved["train"]["chains"]
    assert sorted(c["algorithm"] for c in chains) == ["mgapso", "mgapso-plain", "pso"]
    for c in chains:
        assert set(c["phases"]) == {"avoid", "select", "coordinate"}
        for ph in c["phases"].values():
            assert len(ph["F"]) == 2 and all(math.isfinite(v) for v in ph["F"])
            assert ph["iters"] == 1 and ph["pop"] == 6
    t1 = table_one(chains)
    assert t1["mgapso"]["runs"] == 1 and t1["pso"]["f5"][0] is not None
    groups = {c["group"] for c in saved["eval"]["cases"]}
    assert groups == {"fig8", "teams", "noise", "baseline", "unseen", "baseline_unseen",
                      "ablation", "teams_blind", "unseen_blind", "teams_held", "noise_held",
                      "unseen_held", "teams_held_seen", "unseen_held_seen"}
    teams = [c for c in saved["eval"]["cases"] if c["group"] == "teams"]
    assert sorted((c["world"], c["robots"]) for c in teams) == [
        ("test_a", 2), ("test_a", 3), ("test_b", 2), ("test_b", 3)]
    for c in saved["eval"]["cases"]:
        assert 0 <= c["arrived"] <= c["robots"] and c["collisions"] >= 0
        assert c["steps"] <= 250
    # the paper's sensing: the same teams, the robots out of each other's scans
    cases = saved["eval"]["cases"]
    for seen, other in (("teams", "teams_blind"), ("unseen", "unseen_blind"),
                        ("teams", "teams_held"), ("noise", "noise_held"),
                        ("unseen", "unseen_held"), ("teams", "teams_held_seen"),
                        ("unseen", "unseen_held_seen")):
        a = sorted((c["world"], c["robots"], c["noise"]) for c in cases if c["group"] == seen)
        assert a == sorted((c["world"], c["robots"], c["noise"]) for c in cases
                           if c["group"] == other)
    for c in cases:
        unseen = c["group"].endswith(("_blind", "_held"))
        assert c["see_robots"] is (not unseen), c["group"]
        # ... and waiting for the team in their lanes (evaluate.HOLD m out)
        assert c["lane_hold"] == (HOLD if "_held" in c["group"] else 0.0)
        assert c["escape_after"] == (ESCAPE if "_held" in c["group"] else 0)
        assert c["slow_within"] == (SLOW if "_held" in c["group"] else 0.0)
        assert c["seek_clear"] == (CLEAR if "_held" in c["group"] else 0.0)
        assert c["seek_ahead"] == (AHEAD if "_held" in c["group"] else 0.0)
        assert c["guard"] == (GUARD if "_held" in c["group"] else 0.0)
        assert c["blocked"] == 0 or "_held" in c["group"]  # guard stops: the guard's only
    # the installed files reproduce the tuner's phase-3 objectives
    assert saved["check"]["same"]
    assert {t["target"][:12] for t in saved["targets"]} >= {"Fig 8: the f"}
    assert any(t["target"].startswith(f"{shown(layout.trained)}: every team")  # its folder
               for t in saved["targets"])
    assert all(isinstance(t["met"], bool) for t in saved["targets"])


def test_trained_files_formatted_with_provenance(tiny_run):
    import fzc
    from fzc.format import format_text

    layout, res = tiny_run
    inst = res["installed"]
    dirs = [Path(inst["candidate"])] + ([layout.trained] if inst["ok"] else [])
    for d in dirs:
        for f in FILES.values():
            p = d / f
            text = p.read_text(encoding="utf-8")
            assert format_text(text, str(p)) == text
            assert "# algorithm: mgapso" in text and "# seed: 3" in text
            fzc.load(p).compile()
    if inst["ok"]:  # the installed files are the candidate's
        for f in FILES.values():
            assert (layout.trained / f).read_bytes() == (Path(inst["candidate"]) / f).read_bytes()


def test_the_install_check_decides_what_is_installed(tiny_run, tmp_path, monkeypatch):
    """The candidate reaches the trained folder only if compare_stacks says so; a failing
    one leaves the folder's files as they were, and the report says it was not installed."""
    import shutil

    import fzc.repro.pipeline as P

    layout, res = tiny_run
    saved = json.loads((layout.work / "results.json").read_text(encoding="utf-8"))
    gate = P.compare_stacks(saved["eval"]["cases"])
    assert res["installed"]["ok"] is gate["ok"]
    assert all((layout.trained / f).is_file() for f in FILES.values()) is gate["ok"]
    # the same run again (its finished phases reused), the check forced to fail
    work = tmp_path / "work"
    shutil.copytree(layout.work / "runs", work / "runs")
    trained = tmp_path / "trained"
    trained.mkdir()
    (trained / "flc2.fz").write_text("# an earlier install\n", encoding="utf-8")
    real = P.compare_stacks
    monkeypatch.setattr(P, "compare_stacks", lambda cases: {**real(cases), "ok": False})
    lay = Layout(work, trained, tmp_path / "report" / "reproduction.md",
                 tmp_path / "report" / "figures", RULES, WORLDS)
    r2 = reproduce(lay, runs=1, budget=TINY, seed=3, plan=SMALL_PLAN, command="fzc repro (t)")
    assert r2["installed"]["ok"] is False
    assert sorted(p.name for p in trained.iterdir()) == ["flc2.fz"]
    assert (trained / "flc2.fz").read_text(encoding="utf-8") == "# an earlier install\n"
    assert all((work / "candidate" / f).is_file() for f in FILES.values())
    text = lay.report.read_text(encoding="utf-8")
    assert f"Installed into `{trained}`: **no**" in text
    assert "**not met**, not installed" in text


def _gate_case(group, world, robots, arrived, collisions, colliding, clean):
    return {"group": group, "world": world, "robots": robots, "arrived": arrived,
            "collisions": collisions, "robots_colliding": colliding, "arrived_clean": clean}


def test_install_check_counts_clean_teams_and_robots():
    from fzc.repro.pipeline import compare_stacks

    # trained: one robot grinds along a wall for 40 steps, but every other team is clean;
    # hand-set: few collision steps, and a team that does not arrive
    cases = [_gate_case("teams", "a", 10, 10, 0, 0, 10), _gate_case("baseline", "a", 10, 10, 0, 0, 10),
             _gate_case("teams", "b", 20, 20, 40, 1, 19), _gate_case("baseline", "b", 20, 12, 2, 1, 11),
             _gate_case("unseen", "u", 10, 10, 0, 0, 10),
             _gate_case("baseline_unseen", "u", 10, 9, 0, 0, 9)]
    g = compare_stacks(cases)
    assert g["n"] == 3 and g["ok"]
    assert g["trained"]["clean_teams"] == 2 and g["hand"]["clean_teams"] == 1
    assert g["trained"]["clean_robots"] == 39 and g["hand"]["clean_robots"] == 30
    assert g["trained"]["collisions"] == 40 > g["hand"]["collisions"] == 2
    # fewer clean robots fails it, however few the collision steps
    cases[2] = _gate_case("teams", "b", 20, 20, 3, 3, 17)
    cases[4] = _gate_case("unseen", "u", 10, 8, 0, 0, 8)
    g = compare_stacks(cases)
    assert g["trained"]["clean_robots"] == 35 and g["hand"]["clean_robots"] == 30
    cases[0] = _gate_case("teams", "a", 10, 3, 0, 0, 3)
    assert not compare_stacks(cases)["ok"]  # 28 clean robots against 30
    # fewer clean teams fails it too
    cases = [_gate_case("teams", "a", 10, 10, 1, 1, 9), _gate_case("baseline", "a", 10, 10, 0, 0, 10),
             _gate_case("teams", "b", 10, 10, 0, 0, 10), _gate_case("baseline", "b", 10, 5, 0, 0, 5)]
    g = compare_stacks(cases)
    assert g["trained"]["clean_robots"] == 19 > g["hand"]["clean_robots"] == 15
    assert g["trained"]["clean_teams"] == 1 == g["hand"]["clean_teams"] and g["ok"]
    cases[2] = _gate_case("teams", "b", 10, 10, 2, 1, 9)
    assert not compare_stacks(cases)["ok"]
    assert compare_stacks([]) is None


def test_finished_phases_are_reused(tiny_run, tmp_path):
    layout, res = tiny_run
    seen = []
    recs = train_chain("pso", 3, TINY, RULES, layout.work / "runs", WORLDS, log=seen.append)
    assert len(recs) == 3 and all("reused" in s for s in seen)
    chain = next(c for c in res["train"]["chains"] if c["algorithm"] == "pso")
    assert [r.F for r in recs] == [chain["phases"][p]["F"] for p in
                                   ("avoid", "select", "coordinate")]



def test_an_interrupted_phase_resumes_from_its_checkpoint(tmp_path, monkeypatch):
    """Ctrl-C in a phase's iterations leaves its checkpoint; the next run_phase goes on
    from it (not from iteration 0) and ends with what an uninterrupted phase writes. A
    checkpoint that is not this run's is removed and the phase starts over."""
    import fzc.tune.dist as dist
    from fzc.repro.train import run_phase
    from fzc.tune.run import Interrupted

    budget = Budget(pop=6, iters={"avoid": 3, "select": 1, "coordinate": 1}, name="test")

    def phase(cdir, log=lambda s: None):
        (cdir / "sim").mkdir(parents=True, exist_ok=True)
        return run_phase("avoid", "mgapso", 3, budget, RULES, cdir, world_paths(WORLDS),
                         workers=1, log=log)

    def outputs(cdir, rec):
        return (rec.F, rec.evaluations, (cdir / "flc1_avoid.fz").read_text(),
                (cdir / "sim" / "flc1_avoid.fz").read_text(),
                (cdir / rec.files["history"]).read_text())

    whole = tmp_path / "whole"
    expected = outputs(whole, phase(whole))
    calls = []
    real = dist.LocalEvaluator

    class Stopping(real):  # Ctrl-C during the third iteration's evaluation
        def __call__(self, X):
            calls.append(len(X))
            if len(calls) == 3:
                raise KeyboardInterrupt
            return super().__call__(X)

    cut = tmp_path / "cut"
    monkeypatch.setattr(dist, "LocalEvaluator", Stopping)
    with pytest.raises(Interrupted) as e:
        phase(cut)
    assert e.value.iteration == 2 and (cut / "avoid.checkpoint.json").is_file()
    monkeypatch.setattr(dist, "LocalEvaluator", real)
    said = []
    rec = phase(cut, said.append)
    assert any("resumed from iteration 2" in s for s in said), said
    assert outputs(cut, rec) == expected
    assert not (cut / "avoid.checkpoint.json").exists()
    # another run's (or a damaged) checkpoint: ignored and removed, not an error
    other = tmp_path / "other"
    (other).mkdir()
    (other / "avoid.checkpoint.json").write_text("{}\n")
    said = []
    rec = phase(other, said.append)
    assert any("checkpoint not resumed" in s for s in said), said
    assert outputs(other, rec) == expected

def test_phases_train_on_several_worlds(tiny_run):
    """Phases 1 and 2 are scored over several worlds (their mean); the records and the
    report's table name them; no test or unseen map is among them."""
    layout, res = tiny_run
    assert len(TRAIN_WORLDS["avoid"]) >= 4 and len(TRAIN_WORLDS["select"]) >= 3
    assert AGGREGATE in ("mean", "max")
    chain = res["train"]["chains"][0]
    for ph in ("avoid", "select", "coordinate"):
        assert chain["phases"][ph]["worlds"] == list(TRAIN_WORLDS[ph])
        assert chain["phases"][ph]["aggregate"] == AGGREGATE
    text = layout.report.read_text(encoding="utf-8")
    row = next(l for l in text.splitlines() if l.startswith("| 1 (avoid)"))
    assert all(w in row for w in TRAIN_WORLDS["avoid"])
    held_out = {"test_a.toml", "test_b.toml", "corners.toml"} | {
        f"unseen_{k + 1}.toml" for k in range(n_unseen())}
    trained_on = {w for ws in TRAIN_WORLDS.values() for w in ws}
    assert not trained_on & held_out
    for w in trained_on:  # every training world exists and loads
        from fzc.sim.world import load_world
        assert load_world(WORLDS / w).n_robots >= 1


def test_installed_files_expect_their_own_outputs(tiny_run):
    """Installed files' expect lines are the trained outputs (fzc test passes on them);
    on the hand-set files the rewrite keeps every check met."""
    import fzc
    from fzc.expect import run_expects

    layout, _ = tiny_run
    for f in FILES.values():
        m = fzc.load(str(layout.trained / f))
        res = list(run_expects(m))
        assert res and all(r.ok for r in res), [r.text for r in res if not r.ok]
        assert "trained output; the hand-set file expects" in m.text
        hand = retarget_expects((RULES / f).read_text(encoding="utf-8"), f)
        assert "(not met)" not in hand and hand.count("(met)") == len(
            [l for l in hand.splitlines() if l.strip().startswith("expect ")])


def test_unseen_maps_load_nearest_first():
    from fzc.sim.world import parse_world

    for k in range(n_unseen()):
        w = parse_world(unseen_world_text(k), f"unseen_{k + 1}.toml")
        assert w.n_robots == 30 and len(w.obstacles) >= 20
        tx, ty = w.scenario.target
        d = [math.hypot(tx - x, ty - y) for x, y, _ in w.scenario.starts]
        assert d == sorted(d)
        for x, y, h in w.scenario.starts:  # every robot starts facing the target
            assert abs(math.remainder(h - math.atan2(ty - y, tx - x), 2 * math.pi)) < 1e-3


def _case(group, world, robots, arrived, collisions, spread, switch="fuzzy"):
    return {"group": group, "world": world, "label": f"{robots} robots", "robots": robots,
            "arrived": arrived, "collisions": collisions, "spread": spread, "switch": switch,
            "robots_colliding": int(collisions > 0), "rules": "trained", "robot_contacts": 0}


def _chain(alg, f):
    return {"algorithm": alg, "seed": 0, "phases": {
        "avoid": {"F": [f[0], 1 / 300]}, "select": {"F": [0.0, 180.0]},
        "coordinate": {"F": [f[1], f[2]], "distinct": {"total": f[3]}}}}


def test_targets_decided_from_the_numbers():
    res = {"eval": {"cases": [
        _case("teams", "test_a", 10, 10, 0, 0.5), _case("teams", "test_b", 30, 30, 0, 1.5),
        _case("fig8", "corners", 20, 20, 0, 3.0),
        _case("unseen", "unseen_1", 10, 10, 0, 0.2),
        _case("teams_blind", "test_a", 10, 10, 0, 0.5),
        _case("teams_blind", "test_b", 30, 30, 0, 0.9),
        _case("unseen_blind", "unseen_1", 10, 9, 0, None)]},
        "train": {"chains": [_chain("mgapso", (3.0, 0.4, 430.0, 20)),
                             _chain("mgapso-plain", (3.5, 0.38, 431.0, 50)),
                             _chain("pso", (5.0, 0.6, 450.0, 50))]},
        "times": {"total": 1500.0, "train": 1400.0, "evaluate": 60.0},
        "meta": {"runs": 10, "cores": 2}}
    got = {t["target"].split(":")[0].split(" ")[0]: t["met"] for t in targets(res)}
    T = targets(res)
    assert [t["met"] for t in T] == [False, True, True, True, True, True, False, True]
    assert "test_b 30 (spread 1.5)" in T[0]["detail"]
    assert "see_robots = false" in T[1]["target"] and "2 of 2 teams" in T[1]["detail"]
    assert "unseen_1 10 (9/10 arrived)" in T[6]["detail"]
    assert got["Fig"] is True
    # f5 more than 10% worse than without interpretability: not met
    res["train"]["chains"][0] = _chain("mgapso", (3.0, 0.45, 430.0, 20))
    assert targets(res)[4]["met"] is False


def test_the_held_teams_have_their_own_targets():
    held = [dict(_case("teams_held", "test_a", 10, 10, 0, 0.0), lane_hold=9.0),
            dict(_case("teams_held", "test_b", 30, 30, 0, 0.1), lane_hold=9.0),
            dict(_case("unseen_held", "unseen_1", 10, 9, 0, None), lane_hold=9.0)]
    res = {"eval": {"cases": [_case("teams", "test_a", 10, 10, 0, 3.0)] + held},
           "train": {"chains": []}, "meta": {"runs": 1, "cores": 2}}
    res["eval"]["cases"].append(dict(_case("teams_held_seen", "test_a", 10, 10, 0, 2.0),
                                     lane_hold=9.0, see_robots=True))
    T = targets(res)
    assert [t["met"] for t in T] == [False, True, False, False]
    assert "lane_hold = 9" in T[1]["target"] and "2 of 2 teams" in T[1]["detail"]
    assert "unseen by each other" in T[1]["target"]
    assert "seeing each other (fzc's default)" in T[2]["target"]
    assert "test_a 10 (spread 2.0)" in T[2]["detail"]
    T = T[:2] + T[3:]
    assert T[2]["target"].startswith("the same unseen-map teams")
    assert "unseen_1 10 (9/10 arrived)" in T[2]["detail"]


def test_cli_refuses_bad_arguments(tmp_path):
    r = CliRunner().invoke(repro, ["--runs", "0", "--quick", "--out", str(tmp_path)])
    assert r.exit_code == 1 and "--runs must be from 1 to 1000, got 0" in r.output
    r = CliRunner().invoke(repro, ["--runs", "99999999999999999999", "--quick", "--out",
                                   str(tmp_path)])
    assert r.exit_code == 1 and "--runs must be from 1 to 1000" in r.output
    r = CliRunner().invoke(repro, ["--quick", "--rules", str(tmp_path), "--out",
                                   str(tmp_path)])
    assert r.exit_code == 1 and "flc1_avoid.fz" in r.output
    assert "Traceback" not in r.output
    r = CliRunner().invoke(repro, ["--quick", "--workers", "0", "--out", str(tmp_path / "w")])
    assert r.exit_code == 2 and "Invalid value for '--workers'" in r.output


def test_cli_checks_every_world_and_rule_file_before_training(tmp_path):
    """A typo in an evaluation world is found before the 20 minutes of training,
    and nothing is written."""
    worlds = tmp_path / "worlds"
    worlds.mkdir()
    for p in (ROOT / "worlds").glob("*.toml"):
        (worlds / p.name).write_text(p.read_text(encoding="utf-8"), encoding="utf-8")
    bad = worlds / "test_a.toml"
    text = bad.read_text(encoding="utf-8") + "bogus_key = 1\n"
    bad.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    r = CliRunner().invoke(repro, ["--quick", "--worlds", str(worlds), "--out", str(out)])
    assert r.exit_code == 1, r.output
    assert f"{bad}:{text.count(chr(10))}: error: [scenario]: unknown key 'bogus_key'" in r.output
    assert not out.exists()
    rules = tmp_path / "rules"
    rules.mkdir()
    for f in FILES.values():
        (rules / f).write_text((RULES / f).read_text(encoding="utf-8"), encoding="utf-8")
    sel = rules / FILES["select"]
    sel.write_text(sel.read_text(encoding="utf-8").replace("avoid | seek", "seek | avoid"),
                   encoding="utf-8")
    bad.write_text(text.replace("bogus_key = 1\n", ""), encoding="utf-8")
    r = CliRunner().invoke(repro, ["--quick", "--worlds", str(worlds), "--rules", str(rules),
                                   "--out", str(out)])
    assert r.exit_code == 1 and "gives the classes avoid | seek, in this order" in r.output
    assert not out.exists()



def _copies(tmp_path, src, name, pattern):
    d = tmp_path / name
    d.mkdir()
    for p in Path(src).glob(pattern):
        (d / p.name).write_text(p.read_text(encoding="utf-8"), encoding="utf-8")
    return d


def _drop_starts(path, keep):
    """The world with only its first `keep` starts."""
    lines = path.read_text(encoding="utf-8").split("\n")
    i = lines.index("starts = [")
    j = lines.index("]", i)
    path.write_text("\n".join(lines[:i + 1 + keep] + lines[j:]), encoding="utf-8")
    return i + 1  # the line of `starts = [`


def test_cli_refuses_maps_with_fewer_starts_than_its_teams(tmp_path):
    """A test map with fewer starts than the largest team would run a smaller team
    under the larger one's name ("30 robots | 12/12"): refused before training, at the
    map's starts, with the number the evaluation needs (from its plan, not a copy)."""
    from fzc.repro.evaluate import Plan, robots_needed

    need = robots_needed()
    assert need["test_a.toml"][0] == need["test_b.toml"][0] == max(Plan().teams) == 30
    assert need["corners.toml"][0] == Plan().fig8_robots == 20
    out = tmp_path / "out"
    for world, keep, n in (("test_b.toml", 12, 30), ("corners.toml", 19, 20)):
        worlds = _copies(tmp_path, WORLDS, f"worlds-{world}", "*.toml")
        line = _drop_starts(worlds / world, keep)
        r = CliRunner().invoke(repro, ["--quick", "--worlds", str(worlds), "--out", str(out)])
        assert r.exit_code == 1, r.output
        assert (f"{worlds / world}:{line}: error: [scenario] starts: {keep} starts, but fzc "
                f"repro needs {n} here") in r.output
        assert not out.exists()


def test_cli_finds_what_would_stop_a_later_phase_before_training(tmp_path):
    """Phase 3's problem is built before phase 1 trains (the same build the phase does):
    a flc2.fz with no tune section, or a phase3.toml with one start, is an error at once
    and nothing is written, not after phases 1 and 2."""
    out = tmp_path / "out"
    rules = _copies(tmp_path, RULES, "rules", "*.fz")
    text = (rules / "flc2.fz").read_text(encoding="utf-8")
    head, tail = text.split("\n  tune\n")
    body = [ln for ln in tail.split("\n") if not ln.startswith("    ")]
    (rules / "flc2.fz").write_text(head + "\n" + "\n".join(body), encoding="utf-8")
    r = CliRunner().invoke(repro, ["--quick", "--rules", str(rules), "--out", str(out)])
    assert r.exit_code == 1, r.output
    assert f"{rules / 'flc2.fz'}:" in r.output
    assert "system flc2 has no tunable parameters (it has no `tune` section)" in r.output
    assert not out.exists()
    worlds = _copies(tmp_path, WORLDS, "worlds", "*.toml")
    line = _drop_starts(worlds / "phase3.toml", 1)
    r = CliRunner().invoke(repro, ["--quick", "--worlds", str(worlds), "--out", str(out)])
    assert r.exit_code == 1, r.output
    assert (f"{worlds / 'phase3.toml'}:{line}:1: error: phase coordinate needs a team: this "
            "world has 1 start") in r.output
    assert not out.exists()


def test_cli_refuses_an_out_that_cannot_be_a_folder(tmp_path):
    """--out /dev/null, --out FILE/sub and --out '' are errors (exit 1) before any work,
    not a NotADirectoryError after training, nor (for '') the default folder."""
    f = tmp_path / "a_file"
    f.write_text("x")
    for out, msg in ((os.devnull, f"{os.devnull}: error: --out names a file, not a folder"),
                     (str(f / "sub"), f"{f / 'sub'}: error: --out: {f} is a file, not a "
                                      "folder"),
                     ("", "error: --out '': an empty path names no file or folder")):
        r = CliRunner().invoke(repro, ["--quick", "--out", out])
        assert r.exit_code == 1, r.output
        assert msg in r.output and "internal error" not in r.output
        assert "training" not in r.output

def test_validation_maps_choose_the_installed_chain(tiny_run):
    layout, res = tiny_run
    val = res["validation"]
    assert val["teams"] == [2, 3] and len(val["maps"]) == 3
    by_seed = val["by_seed"]
    assert list(by_seed) == ["3"]  # the one M-GA-PSO chain of the tiny run
    v = by_seed["3"]
    assert v["teams"] == 6 and v["robots"] == 3 * (2 + 3)
    assert 0 <= v["arrived"] <= v["robots"] and v["collisions"] >= 0
    # the maps are written beside the unseen ones, and they are not the unseen maps
    for name in val["maps"]:
        text = (layout.figures / f"{name}.toml").read_text(encoding="utf-8")
        assert "validation map" in text
    assert validation_world_text(0) != unseen_world_text(0)
    text = layout.report.read_text(encoding="utf-8")
    assert "validation maps" in text and "seed 3:" in text


def _picked(seed, weighted):
    return {"algorithm": "mgapso", "seed": seed,
            "phases": {"coordinate": {"weighted": weighted}}}


def test_pick_chain_prefers_fewest_collisions_then_arrivals_then_spread():
    chains = [_picked(0, 1.0), _picked(1, 5.0), _picked(2, 9.0), _picked(3, 0.5)]
    # without validation: the tuner's own criterion, the smallest phase-3 sum
    assert pick_chain(chains)["seed"] == 3

    def v(coll, arr, spread):
        return {"collisions": coll, "arrived": arr, "robots": 60, "spread": spread,
                "teams": 6}
    val = {0: v(10, 60, 1.0), 1: v(0, 55, 9.0), 2: v(0, 58, 50.0), 3: v(3, 60, 0.0)}
    assert pick_chain(chains, validation=val)["seed"] == 2  # 0 collisions, most arrived
    val[1] = v(0, 58, 20.0)
    assert pick_chain(chains, validation=val)["seed"] == 1  # tie on both: smaller spread
    val[2] = v(0, 58, 20.0)
    assert pick_chain(chains, validation=val)["seed"] == 1  # full tie: the phase-3 sum
    # a chain without validation figures is never preferred to one with them
    del val[1], val[2]
    assert pick_chain(chains, validation=val)["seed"] == 3


def test_cli_ctrl_c_in_a_phase_exits_130(tmp_path, monkeypatch):
    """Ctrl-C inside a phase's iterations reaches the command as the tuner's own
    Interrupted, not as KeyboardInterrupt: it is an interrupt all the same (exit 130),
    never an internal error."""
    from fzc.repro import pipeline
    from fzc.tune.run import Interrupted

    def interrupted(*a, **kw):
        raise Interrupted(137, str(tmp_path / "avoid.checkpoint.json"))

    monkeypatch.setattr(pipeline, "reproduce", interrupted)
    r = CliRunner().invoke(repro, ["--quick", "--out", str(tmp_path / "o")])
    assert r.exit_code == 130, r.output
    assert r.output.startswith("fzc: interrupted") and "internal error" not in r.output


def test_chain_record_is_written_atomically(tmp_path, monkeypatch):
    """chain.json goes through write_atomic (temporary file, rename), as every file
    fzc writes: a kill while writing it leaves the old record, never half of one."""
    import fzc.cliutil
    from fzc.repro import train
    from fzc.repro.train import PhaseRecord, train_all

    def fake_chain(alg, seed, *a, **kw):
        return [PhaseRecord(alg, seed, p, 6, 1, ["f"], [0.0], 0.0, [0.0], 1, 6, 0.5, 0.1, 1,
                            key=f"k-{p}") for p in ("avoid", "select", "coordinate")]

    written = []
    real = fzc.cliutil.write_atomic
    monkeypatch.setattr(train, "train_chain", fake_chain)
    monkeypatch.setattr(fzc.cliutil, "write_atomic",
                        lambda p, d: (written.append(Path(p)), real(p, d)))
    (tmp_path / "pso" / "seed-0").mkdir(parents=True)
    res = train_all(1, TINY, RULES, tmp_path, WORLDS, algorithms=("pso",))
    cj = tmp_path / "pso" / "seed-0" / "chain.json"
    assert written == [cj]
    assert json.loads(cj.read_text())["keys"] == ["k-avoid", "k-select", "k-coordinate"]
    assert res["chains"][0]["reused"] == 0
