"""The whole reproduction: train, evaluate, install (if the install check passes), draw, report.

    from fzc.repro.pipeline import Layout, reproduce
    results = reproduce(Layout.default(quick=False), runs=10, budget=FULL, seed=0)

`Layout` says where everything goes. The full reproduction (no --out) uses
the repository's places: work files in build/repro/ (the chosen stack in
build/repro/candidate/), the trained rules in rules/trained/ when they pass the
install check (`compare_stacks`), the report in docs/reproduction.md with its figures (and the
generated unseen worlds, unseen_K.toml) in docs/figures/. `--quick` or
`--out DIR` keeps everything inside one folder (DIR/runs, DIR/trained,
DIR/reproduction.md, DIR/figures), so a quick run never touches
rules/trained or docs/.
"""

from __future__ import annotations

import json
import os
import platform
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, Optional

from .evaluate import Plan
from .report import _g, _names, _team_ok


@dataclass(frozen=True)
class Layout:
    work: Path  # runs/, worlds/ (generated), results.json
    trained: Path  # the installed rule files
    report: Path  # the markdown
    figures: Path
    source: Path = Path("rules")  # the hand-set rule files every run starts from
    worlds: Path = Path("worlds")

    @property
    def candidate(self) -> Path:
        """The chosen stack before the install check: installed from here if it passes."""
        return self.work / "candidate"

    @classmethod
    def default(cls, quick: bool, out: Optional[str] = None, source="rules",
                worlds="worlds") -> "Layout":
        if out is None and not quick:
            return cls(Path("build/repro"), Path(source) / "trained",
                       Path("docs/reproduction.md"), Path("docs/figures"), Path(source),
                       Path(worlds))
        d = Path(out or "build/repro-quick")
        return cls(d, d / "trained", d / "reproduction.md", d / "figures", Path(source),
                   Path(worlds))


def shown(path) -> str:
    """A folder as the report names it: relative to the current folder when it lies
    inside it (the default run: rules, rules/trained, worlds), else as given."""
    p = Path(path)
    try:
        rel = Path(os.path.abspath(p)).relative_to(Path.cwd())
        p = rel if str(rel) != "." else Path(".")
    except ValueError:
        pass
    return p.as_posix().rstrip("/") or "."


def _meta(runs, budget, seed, command) -> Dict:
    import numba

    from .. import __version__

    try:
        load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        load = "-"
    from .train import code_hash

    return {"command": command, "version": __version__, "runs": runs,
            "code": code_hash(),
            "budget": budget.to_dict(), "seeds": f"{seed}..{seed + runs - 1}",
            "cores": os.cpu_count(), "threads": numba.get_num_threads(), "load": load,
            "python": platform.python_version(), "numba": numba.__version__}


def reproduce(layout: Layout, runs: int, budget, seed: int = 0, plan: Plan = Plan(),
              workers: Optional[int] = None, command: Optional[str] = None,
              log: Callable[[str], None] = lambda s: None, retrain: bool = False) -> Dict:
    from . import evaluate as ev
    from .report import differences, targets, write_report
    from .train import AGGREGATE, PHASES, install, pick_chain, train_all, world_paths

    t0 = time.perf_counter()
    args = sys.argv[1:]
    args = args[1:] if args[:1] == ["repro"] else args  # `fzc repro ...`: argv[1] is "repro"
    command = command or " ".join(["fzc repro"] + [shlex.quote(a) for a in args])
    meta = _meta(runs, budget, seed, command)
    meta["paths"] = {"rules": shown(layout.source), "trained": shown(layout.trained),
                     "worlds": shown(layout.worlds)}
    worlds = world_paths(layout.worlds)
    meta["worlds"] = {p: [str(w) for w in worlds[p]] for p in PHASES}
    meta["aggregate"] = AGGREGATE
    runs_dir = layout.work / "runs"
    log(f"training: {runs} run(s) x 3 algorithms x 3 phases, budget {budget.to_dict()}, "
        f"into {runs_dir}")
    train = train_all(runs, budget, layout.source, runs_dir, worlds, seed, workers=workers,
                      log=log, retrain=retrain)
    meta["trained_by"] = sorted({ph.get("code") or "?" for c in train["chains"]
                                 for ph in c["phases"].values()})
    t_train = time.perf_counter() - t0
    log("validating the M-GA-PSO chains")
    t_val = time.perf_counter()
    validation = ev.validate({c["seed"]: Path(c["dir"]) / "sim" for c in train["chains"]
                              if c["algorithm"] == "mgapso"}, plan, log=log)
    t_val = time.perf_counter() - t_val
    from ..cliutil import write_atomic as _write

    layout.figures.mkdir(parents=True, exist_ok=True)
    for k, u in enumerate(ev._VALIDATION):  # beside the unseen maps, for the reader
        _write(layout.figures / f"{u['name']}.toml", ev.validation_world_text(k))
    chosen = pick_chain(train["chains"], "mgapso", validation)
    # The chosen stack is written as a candidate and evaluated there; it goes into
    # layout.trained only if it passes the install check (compare_stacks) against the
    # hand-set rules. A candidate that fails leaves layout.trained as it was.
    cand = layout.candidate
    install(chosen, cand)
    log(f"M-GA-PSO seed {chosen['seed']} written to {cand}")
    check = ev.check_training(cand, layout.worlds, chosen["phases"]["coordinate"]["F"])
    t1 = time.perf_counter()
    log("evaluating")
    evr = ev.evaluate(cand, layout.source, layout.worlds, layout.figures, plan, log=log)
    if plan.ablation:
        evr["cases"] += ev.ablation(Path(chosen["dir"]) / "sim", layout.source, layout.worlds,
                                    layout.work, plan, log=log)
    t_eval = time.perf_counter() - t1
    gate = compare_stacks([c.to_dict() for c in evr["cases"]])
    installed = gate is None or gate["ok"]
    if installed:
        install(chosen, layout.trained)
        log(f"installed M-GA-PSO seed {chosen['seed']} into {layout.trained}")
    else:
        log(f"not installed: the candidate fails the install check; it stays in {cand}")
    t2 = time.perf_counter()
    figs = draw(layout, evr, train, chosen, plan)
    # Table II and the set counts
    tr_text = (cand / "flc2.fz").read_text(encoding="utf-8")
    from .report import _rules_of, _sets_of

    sets = _sets_of(tr_text)
    n_sets = chosen["phases"]["coordinate"]["n_sets"]
    distinct = chosen["phases"]["coordinate"]["distinct"] or {}
    table2 = {"rules": _rules_of(tr_text), "sets": sets,
              "distinct": distinct.get("total", sum(len(v) for v in sets.values())),
              "n_sets": n_sets}
    plain = [c for c in train["chains"] if c["algorithm"] == "mgapso-plain"]
    plain_best = pick_chain(plain, "mgapso-plain") if plain else None
    sets_info = {"with": table2["distinct"],
                 "without": (plain_best["phases"]["coordinate"]["distinct"] or {}).get("total")
                 if plain_best else None,
                 "plain_seed": plain_best["seed"] if plain_best else None}
    results = {"meta": meta, "train": train, "chosen": {"seed": chosen["seed"],
                                                        "dir": chosen["dir"]},
               "validation": {"teams": list(plan.validation), "seconds": t_val,
                              "maps": [u["name"] for u in ev._VALIDATION],
                              "by_seed": {str(s): v for s, v in validation.items()}},
               "check": check,
               "installed": {"ok": installed, "dir": str(layout.trained),
                             "candidate": str(cand)},
               "eval": {"cases": [c.to_dict() for c in evr["cases"]],
                        "seconds": evr["seconds"], "unseen": evr["unseen"]},
               "table2": table2, "sets": sets_info}
    # training time: each phase's own time when it ran (a rerun that reuses finished
    # phases reports the time they took then), plus this invocation's overhead
    results["times"] = {"train": train["recorded_seconds"] + (0.0 if train["reused"] else
                                                              t_train - train["recorded_seconds"]),
                        "train_wall_now": t_train, "reused_phases": train["reused"],
                        "evaluate": t_eval}
    results["seek_only"] = seek_only(layout.worlds, layout.source)
    results["notes"] = notes(results)
    results["differences"] = differences(results)
    for _ in range(2):  # the second pass counts the first report's time
        results["times"]["figures"] = time.perf_counter() - t2
        results["times"]["total"] = (results["times"]["train"]
                                     + time.perf_counter() - (t0 + t_train))
        results["targets"] = targets(results)
        results["left"] = left(results)
        write_report(results, layout.report, figs)
    from ..cliutil import write_atomic

    write_atomic(layout.work / "results.json",
                 json.dumps(results, indent=1, sort_keys=True, default=str) + "\n")
    log(f"wrote {layout.report}, {len(figs)} figures in {layout.figures}, "
        f"{layout.work / 'results.json'} ({results['times']['total'] / 60:.1f} min)")
    return results


def draw(layout: Layout, evr: Dict, train: Dict, chosen: Dict, plan: Plan) -> Dict[str, str]:
    from ..module import load
    from . import figures as fg

    F = layout.figures
    F.mkdir(parents=True, exist_ok=True)
    cases = evr["cases"]
    figs: Dict[str, str] = {}

    def sel(group, world=None, **kw):
        out = [c for c in cases if c.group == group and (world is None or c.world == world)]
        for k, v in kw.items():
            out = [c for c in out if getattr(c, k) == v]
        return out

    f8 = sel("fig8", coordination=False)
    if f8:
        figs["fig8"] = str(F / "fig8_corners.png")
        fg.trajectories(f8, figs["fig8"], cols=2)
    f8b = sel("fig8", coordination=True)
    if f8b:
        figs["fig8_flc2"] = str(F / "fig8_corners_flc2.png")
        fg.trajectories(f8b, figs["fig8_flc2"], cols=2)
    for key, world in (("fig9", "test_a"), ("fig10", "test_b")):
        t = sel("teams", world)
        if t:
            figs[key] = str(F / f"{key}_{world}.png")
            fg.trajectories(t, figs[key])
            figs[key + "_distance"] = str(F / f"{key}_{world}_distance.png")
            fg.distance_time(t, figs[key + "_distance"])
    groups = {f"{w}: arrival steps": sel("teams", w) for w in ("test_a", "test_b")}
    groups = {k: v for k, v in groups.items() if v}
    if groups:
        figs["arrivals"] = str(F / "arrivals.png")
        fg.arrivals(groups, figs["arrivals"])
    tb = sel("teams_blind")
    if tb:
        figs["teams_blind"] = str(F / "teams_blind.png")
        fg.trajectories(tb, figs["teams_blind"], cols=min(len(tb), 3))
        groups = {f"{w}, unseen by each other: arrival steps": sel("teams_blind", w)
                  for w in ("test_a", "test_b")}
        figs["arrivals_blind"] = str(F / "arrivals_blind.png")
        fg.arrivals({k: v for k, v in groups.items() if v}, figs["arrivals_blind"])
    th = sel("teams_held")
    if th:
        figs["teams_held"] = str(F / "teams_held.png")
        fg.trajectories(th, figs["teams_held"], cols=min(len(th), 3))
    nz = [c for c in sel("noise") if c.robots == max(plan.teams)]
    if nz:
        figs["noise"] = str(F / "noise.png")
        fg.trajectories(nz, figs["noise"], cols=min(len(nz), 4))
    un = [c for c in sel("unseen") if c.robots == max(plan.teams)]
    if un:
        figs["unseen"] = str(F / "unseen.png")
        fg.trajectories(un, figs["unseen"], cols=min(len(un), 3))
    figs["fig11"] = str(F / "fig11_flc2_interpretable.png")
    fg.memberships(load(layout.candidate / "flc2.fz"), figs["fig11"])
    from .train import pick_chain

    plain = [c for c in train["chains"] if c["algorithm"] == "mgapso-plain"]
    if plain:
        pb = pick_chain(plain, "mgapso-plain")
        figs["fig12"] = str(F / "fig12_flc2_no_interpretability.png")
        fg.memberships(load(Path(pb["dir"]) / "flc2.fz"), figs["fig12"])
    figs["convergence"] = str(F / "convergence.png")
    fg.convergence(train["chains"], figs["convergence"])
    return figs


def seek_only(worlds_dir, source) -> Dict:
    """Phase 2's world with the robot always seeking (never avoiding): does the straight
    line collide? (How much the phase-2 map asks of the selector.)"""
    from ..sim.scenario import Controllers, Options, run_episode
    from ..sim.world import load_world

    w = load_world(Path(worlds_dir) / "phase2.toml")
    r = run_episode(w, Controllers.from_dir(source), Options(switch="seek", coordination=False),
                    record=False)
    (x, y, _), (tx, ty) = w.scenario.starts[0], w.scenario.target
    return {"collisions": sum(q.collisions for q in r.robots),
            "path": r.robots[0].path_length,
            "floor": ((tx - x) ** 2 + (ty - y) ** 2) ** 0.5 - w.scenario.d_miss}


def _abl(cases, code):
    got = [c for c in cases if c["group"] == "ablation" and c["rules"] == code]
    return (sum(c["arrived"] for c in got), sum(c["robots"] for c in got),
            sum(c["collisions"] for c in got))


def _team_line(cases) -> str:
    ok = sum(_team_ok(c) for c in cases)
    col = sum(c["collisions"] for c in cases)
    return (f"{ok} team{'' if ok == 1 else 's'} meet{'s' if ok == 1 else ''} the target, "
            f"{sum(c['arrived'] for c in cases)}/{sum(c['robots'] for c in cases)} robots "
            f"arrive, {col} collision step{'' if col == 1 else 's'}, "
            f"{sum(c['robot_contacts'] for c in cases)} robot contacts")


def notes(results: Dict) -> list:
    """Measured observations for the differences section."""
    N = []
    nm = _names(results)
    hand, trained = nm["rules"] + "/", nm["trained"]
    cases = results["eval"]["cases"]
    tr = [c for c in cases if c["group"] == "teams"]
    bs = [c for c in cases if c["group"] == "baseline"]
    if any(c["group"] == "ablation" for c in cases):
        parts = []
        for code, what in (("HHH", "all hand-set"), ("THH", "trained avoidance controller"),
                           ("HTH", "trained selector"), ("HHT", "trained FLC2"),
                           ("TTT", "all trained")):
            a, n, col = _abl(cases, code)
            parts.append(f"{what} ({code}): {a}/{n} robots arrive, {col} collision steps")
        N.append("**Which part fails** (the ablation table, phase 3's map and the test maps "
                 "together): " + "; ".join(parts) + ".")
    t2 = results.get("table2") or {}
    if t2.get("rules"):
        import re

        ants = [re.sub(r"^rule\s+\S+\s*:\s*if\s+", "", r).split(" then ")[0]
                for r in t2["rules"]]
        dup = len(ants) - len(set(ants))
        single = [k for k, v in t2.get("sets", {}).items() if len(v) == 1]
        if dup or single:
            N.append(f"**Merging goes further than the paper's**: {trained}/flc2.fz keeps "
                     f"{t2['distinct']} of {t2['n_sets']} sets (the paper: 20)"
                     + (f"; {', '.join(single)} keep{'s' if len(single) == 1 else ''} a "
                        f"single set, so FLC2 no longer distinguishes values of "
                        f"{'that input' if len(single) == 1 else 'those inputs'}"
                        if single else "")
                     + (f"; {dup} of its {len(ants)} rules repeat another rule's antecedent "
                        "(their consequents are averaged with equal firing)" if dup else "")
                     + ". Merging is the tuner's step (rho_cutoff 0.1, delta_th 0.8, "
                       "docs/tuning.md), run as it is.")
    p3 = [c for c in cases if c["group"] == "ablation" and c["world"] == "phase3"
          and c["rules"] == "TTT"]
    if p3 and p3[0]["collisions"]:
        N.append(f"**Phase 3 does not see collisions**: eq 23 scores arrival times only, and "
                 f"the installed stack collides on {p3[0]['collisions']} steps on phase 3's own "
                 "map while its f5 is "
                 f"{_g(results['check']['f5'])} steps; FLC2's heading offsets (eqs 4-5, up to "
                 "42 deg) push robots off the selector's paths, and nothing in phase 3 "
                 "penalises the result.")
    so = results.get("seek_only")
    if so:
        n_sel = results["train"]["chains"][0]["phases"]["select"]["n_params"]
        n_w = len(results["meta"]["worlds"]["select"])
        N.append(f"**Phase 2's worlds**: on phase2.toml alone a robot that only seeks goes "
                 f"straight ({so['path']:.1f} m) and collides on {so['collisions']} steps, so "
                 "that one route asks little of the selector (the first full run, trained "
                 "on it alone, fitted its straight line with one small detour and collided "
                 "thousands of times elsewhere); here the "
                 f"{n_sel} tunable selector parameters are scored over {n_w} routes "
                 "together (the ablation shows what the trained selector does on others).")
    f8 = {(c["switch"], c["coordination"]): c for c in cases if c["group"] == "fig8"}
    hc = [c for k, c in f8.items() if k[0] == "handcoded"]
    fz = [c for k, c in f8.items() if k[0] == "fuzzy"]
    if hc and fz:
        N.append("**Fig 8**: the hand-coded switch has "
                 + ", ".join(f"{c['collisions']} collisions ({c['label']})" for c in hc)
                 + ", the trained fuzzy selector "
                 + ", ".join(f"{c['collisions']} ({c['label']})" for c in fz)
                 + (". The paper's hand-coded switch collides at convex corners; ours "
                    "(fzc/sim/baseline.py, written from the paper's prose) does not on "
                    "corners.toml, so Fig 8's contrast is not reproduced in that direction."
                    if all(c["collisions"] == 0 for c in hc) else "."))
    nz = [c for c in cases if c["group"] == "noise"]
    if nz:
        parts = []
        for sigma in sorted({c["noise"] for c in nz}):
            g = [c for c in nz if c["noise"] == sigma]
            parts.append(f"sigma {sigma:g} m: {sum(c['arrived'] for c in g)}/"
                         f"{sum(c['robots'] for c in g)} robots arrive, "
                         f"{sum(c['collisions'] for c in g)} collision steps")
        t = [c for c in cases if c["group"] == "teams"]
        parts.insert(0, f"no noise: {sum(c['arrived'] for c in t)}/"
                        f"{sum(c['robots'] for c in t)}, {sum(c['collisions'] for c in t)}")
        N.append("**Lidar noise** (the six teams of Figs 9-10 together): " + "; ".join(parts)
                 + ".")
    teamlike = [c for c in cases if c["group"] in ("teams", "unseen")]
    if teamlike:
        sp = [c for c in teamlike if c["arrived"] == c["robots"] and c["spread"] is not None
              and c["spread"] <= 1.0]
        names = ", ".join(f"{c['world']} {c['robots']}" for c in sp)
        N.append(f"**Coordination alone**: collisions aside, {len(sp)} of {len(teamlike)} "
                 "teams (test and unseen maps) arrive with a spread of at most 1 step"
                 + (f" ({names})" if names else "")
                 + "; FLC2, trained with 4 robots, often brings 10-30 together, but not "
                   "reliably.")
    for seen, blind, where in (("teams", "teams_blind", "test maps"),
                               ("unseen", "unseen_blind", "unseen maps")):
        a = [c for c in cases if c["group"] == seen]
        b = [c for c in cases if c["group"] == blind]
        if a and b:
            N.append(f"**Teammates in the scan** ({where}, {len(a)} teams, the same "
                     "controllers): with the robots seeing each other, "
                     + _team_line(a) + "; left out of each other's scans, "
                     + _team_line(b) + ". A teammate in the scan is an obstacle to the "
                     "selector and the avoidance controller, so a team in transit keeps "
                     "turning away from itself; docs/tuning.md (\"Teammates in the scan\").")
    held = [c for c in cases if c["group"] in ("teams_held", "noise_held", "unseen_held")]
    held_seen = [c for c in cases if c["group"] in ("teams_held_seen", "unseen_held_seen")]
    if held:
        N.append(f"**Waiting for the team** (the test maps with and without noise and the "
                 f"unseen maps, {len(held)} teams unseen by each other, each along its lane "
                 f"and waiting {held[0].get('lane_hold', 0):g} m out for the rest, escaping "
                 f"seek-avoid loops after {held[0].get('escape_after', 0)} steps"
                 + (f", avoiding at no more than v0 with something within "
                    f"{held[0]['slow_within']:g} m ahead" if held[0].get("slow_within") else "")
                 + (", seeking where the way is clear"
                    + (f" {held[0]['seek_ahead']:g} m ahead" if held[0].get("seek_ahead")
                       else "") if held[0].get("seek_clear") else "")
                 + (f", stopping {held[0]['guard']:g} m short of obstacles"
                    + (" and never moving into another robot" if held[0].get("guard_robots")
                       else "")
                    + f" ({sum(c.get('blocked', 0) for c in held)} guard stops)"
                    if held[0].get("guard") else "")
                 + "): "
                 + _team_line(held) + ". The rendezvous times the last metres where FLC2 "
                 "alone does not (docs/worlds.md, \"Waiting for the team\"); the escape "
                 "frees robots trapped on the way, and "
                 + ("the bumper (`guard_robots`) keeps robots that do not see each other from "
                    "driving through each other." if held[0].get("guard_robots") else
                    "the robots still drive through each other."))
    if held_seen:
        N.append(f"**Waiting for the team, seeing each other** (the test and unseen maps, "
                 f"{len(held_seen)} teams"
                 + (f", {sum(c.get('blocked', 0) for c in held_seen)} guard stops"
                    if held_seen[0].get("guard") else "")
                 + "): " + _team_line(held_seen) + ". Seeing each other "
                 + ("the robots keep apart (and `guard_robots` stops any move that would "
                    "make two overlap)" if held_seen[0].get("guard_robots")
                    else "the robots keep apart (few contacts)")
                 + ", but a robot held up on its way in (steering round teammates, or in a "
                 "loop of obstacles that swapping its avoidance side does not break) reaches "
                 "its hold point late, and the team waits for it (while the rest come "
                 "nearer within `lane_wait` steps, and never past the last step that lets the "
                 "waiting robots arrive by the step cap).")
    if tr:
        N.append(f"**Robot contacts** (robot-robot overlaps) are frequent: "
                 f"{sum(c['robot_contacts'] for c in tr)} robot-steps over the six trained "
                 f"teams ({sum(c['robot_contacts'] for c in bs)} with the hand-set rules): "
                 "the robots of a team converge on one target with nothing in the control "
                 "stack that keeps them apart except the lidar-driven avoidance, and the "
                 "simulator lets discs pass through each other (it counts, it does not stop "
                 "them)"
                 + (f"; fzc's stack stops every move that would make two robots overlap "
                    f"(`guard_robots`): {sum(c['robot_contacts'] for c in held + held_seen)} "
                    f"contacts over its {len(held + held_seen)} teams."
                    if any(c.get("guard_robots") for c in held + held_seen) else "."))
    if tr and bs:
        ok_t = sum(c["arrived"] == c["robots"] for c in tr)
        ok_b = sum(c["arrived"] == c["robots"] for c in bs)
        N.append(f"**Trained against hand-set**: on the test maps {ok_t} of {len(tr)} trained "
                 f"teams arrive completely ({sum(c['collisions'] for c in tr)} collisions in "
                 f"all), against {ok_b} of {len(bs)} with the hand-set {hand} "
                 f"({sum(c['collisions'] for c in bs)} collisions).")
    cmp_ = compare_stacks(cases)
    if cmp_:
        a_, b_ = cmp_["trained"], cmp_["hand"]
        N.append(f"**Install check** (the candidate goes into {trained} only if, on the "
                 "test maps, the unseen maps and corners.toml with FLC2 on, at least as many "
                 "teams arrive completely without an obstacle collision as with the hand-set "
                 f"{hand}, and at least as many robots arrive without one; the team target "
                 "without its spread): trained "
                 f"{a_['clean_teams']} teams and {a_['clean_robots']}/{a_['robots']} robots "
                 f"({a_['arrived']} arrive, {a_['colliding']} robots on "
                 f"{a_['collisions']} collision steps); hand-set {b_['clean_teams']} teams and "
                 f"{b_['clean_robots']}/{b_['robots']} robots ({b_['arrived']} arrive, "
                 f"{b_['colliding']} robots on {b_['collisions']} collision steps), over "
                 f"{cmp_['n']} teams: "
                 + ("**met**, installed." if cmp_["ok"] else
                    "**not met**, not installed (the candidate stays in "
                    f"{results.get('installed', {}).get('candidate', 'the work folder')})."))
    return N


def compare_stacks(cases) -> Optional[Dict]:
    """The install check: the trained and hand-set stacks on the same teams (test maps,
    unseen maps, corners with FLC2 on). "ok" when the trained stack has at least as many
    clean teams (every robot arrives, none collides with an obstacle: the team target
    without its spread) and at least as many clean robots (arrived, never collided).
    Arrivals, colliding robots and collision steps are summed beside them. A sum of
    collision steps alone would weigh one robot grinding along a wall for 30 steps
    like 30 robots that each touch one; the check counts what the target counts."""
    pairs = [("teams", "baseline"), ("unseen", "baseline_unseen")]
    tr, hs = [], []
    for g_t, g_h in pairs:
        t = {(c["world"], c["robots"]): c for c in cases if c["group"] == g_t}
        h = {(c["world"], c["robots"]): c for c in cases if c["group"] == g_h}
        for k in sorted(set(t) & set(h)):
            tr.append(t[k])
            hs.append(h[k])
    f8 = [c for c in cases if c["group"] == "fig8" and c["switch"] == "fuzzy"
          and c["coordination"]]
    hhh = [c for c in cases if c["group"] == "ablation" and c.get("rules") == "HHH"
           and c["world"] == "corners"]
    if f8 and hhh:
        tr.append(f8[0])
        hs.append(hhh[0])
    if not tr:
        return None

    def tot(cs):
        return {"arrived": sum(c["arrived"] for c in cs), "robots": sum(c["robots"] for c in cs),
                "collisions": sum(c["collisions"] for c in cs),
                "colliding": sum(c["robots_colliding"] for c in cs),
                "clean_teams": sum(c["arrived"] == c["robots"] and c["collisions"] == 0
                                   for c in cs),
                "clean_robots": sum(c["arrived_clean"] for c in cs)}

    a, b = tot(tr), tot(hs)
    return {"trained": a, "hand": b, "n": len(tr),
            "ok": a["clean_teams"] >= b["clean_teams"] and a["clean_robots"] >= b["clean_robots"]}


def left(results: Dict) -> list:
    out = []
    if results["meta"]["budget"]["name"] != "full":
        out.append("This page comes from a reduced run; `fzc repro` (10 runs, the full "
                   "budget) writes the real one.")
    for t in results.get("targets", []):
        if not t["met"]:
            out.append(f"Not met: {t['target']}.")
    cases = results["eval"]["cases"]
    if any(c["group"] == "ablation" for c in cases):
        a_h, n_h, c_h = _abl(cases, "HHH")
        worse = []
        ws = results["meta"].get("worlds", {})
        names = {ph: ", ".join(Path(w).name for w in ([ws[ph]] if isinstance(ws.get(ph), str)
                                                        else ws.get(ph, [])))
                 for ph in ("avoid", "select")}
        for code, what, fix in (
                ("THH", "avoidance controller", f"phase 1 trains on {names['avoid']} and "
                 "scores only the left-hand following distance and the time to D_min"),
                ("HTH", "behaviour selector", f"phase 2 trains on {names['select']}")):
            a_x, n_x, c_x = _abl(cases, code)
            if a_x < a_h or c_x > c_h:
                worse.append(f"the trained {what} ({code}: {a_x}/{n_x} arrive, {c_x} collision "
                             f"steps against {a_h}/{n_h} and {c_h} hand-set; {fix})")
        if worse:
            out.append("Off their training maps some trained FLC1 parts are still worse than "
                       "the hand-set ones: " + "; ".join(worse) + ". What is left to try: "
                       "more training worlds (starts, obstacles across the line of sight), "
                       "the max aggregate instead of the mean, and an objective in phase 1 "
                       "that sees collisions after the 300-step cap.")
    return out
