"""docs/reproduction.md from a reproduction's results (results.json's content).

Everything numeric in the report comes from the results; the prose around it
says what the paper fixes, what was chosen where it is silent, and why our
numbers differ. `targets(results)` decides each of the issue's targets
(met, not met) from the numbers, and the report prints them as they are.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

ALG_NAMES = {"mgapso": "M-GA-PSO", "mgapso-plain": "M-GA-PSO no interpret.", "pso": "PSO"}
OBJ_PHASE = {"f1": "avoid", "f2": "avoid", "f3": "select", "f4": "select", "f5": "coordinate",
             "f6": "coordinate"}
OBJ_INDEX = {"f1": 0, "f2": 1, "f3": 0, "f4": 1, "f5": 0, "f6": 1}
# Table I of the paper (mean, sd over 10 runs)
PAPER = {
    "mgapso": {"f1": (4.2051, 0.976), "f2": (0.0033, 0.0), "f3": (0.0, 0.0),
               "f4": (186.83, 3.14), "f5": (0.41, 0.053), "f6": (432.9, 35.3)},
    "mgapso-plain": {"f1": (4.0651, 0.7247), "f2": (0.0033, 0.0), "f3": (0.0, 0.0),
                     "f4": (185.24, 2.58), "f5": (0.48, 0.045), "f6": (430.62, 32.6)},
    "pso": {"f1": (5.4971, 0.708), "f2": (0.0036, 0.0005), "f3": (0.0, 0.0),
            "f4": (187.57, 1.56), "f5": (0.63, 0.097), "f6": (458.6, 30.8)},
}
PHASE_ORDER = ("avoid", "select", "coordinate")
PAPER_SETS = {"D1": 5, "Dn": 4, "v1": 4, "vn": 3, "dD": 4, "total": 20}


def _g(v, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and not math.isfinite(v):
        return "inf"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    a = abs(v)
    if a < 1e-12:
        return "0"
    if a >= 1000:
        return f"{v:.0f}"
    if a >= 100:
        return f"{v:.1f}"
    return f"{v:.{digits}g}"


def objective_values(chains: Sequence[dict], alg: str, obj: str) -> List[float]:
    ph, j = OBJ_PHASE[obj], OBJ_INDEX[obj]
    return [float(c["phases"][ph]["F"][j]) for c in chains if c["algorithm"] == alg
            and ph in c["phases"]]


def mean_sd(xs: Sequence[float]):
    xs = np.asarray(xs, dtype=float)
    if len(xs) == 0:
        return None, None
    sd = float(np.std(xs, ddof=1)) if len(xs) > 1 else 0.0
    return float(np.mean(xs)), sd


def iteration_seconds(chains: Sequence[dict]) -> Dict[str, float]:
    """Mean seconds per iteration of each phase (the phase's time over its iterations+1:
    the initial population is one more evaluation)."""
    from .train import PHASES

    out = {}
    for ph in PHASES:
        v = [c["phases"][ph]["seconds"] / (c["phases"][ph]["iters"] + 1) for c in chains
             if ph in c["phases"]]
        out[ph] = float(np.mean(v)) if v else float("nan")
    return out


def late_gain(chains: Sequence[dict]) -> List[float]:
    """Per phase: the relative fall of the best eq-24 sum over the last quarter of the
    iterations, mean over chains (history CSVs beside each chain's files)."""
    import csv

    from .train import FILES, PHASES

    out = []
    for ph in PHASES:
        g = []
        for c in chains:
            p = Path(c["dir"]) / (FILES[ph][:-3] + ".history.csv")
            if not p.is_file():
                continue
            with open(p, newline="") as f:
                h = [float(r["best_weighted"]) for r in csv.DictReader(f)]
            if len(h) >= 4 and math.isfinite(h[-1]):
                q = h[len(h) - 1 - len(h) // 4]
                if math.isfinite(q) and q > 0:
                    g.append((q - h[-1]) / q)
        out.append(float(np.mean(g)) if g else float("nan"))
    return out


def table_one(chains: Sequence[dict]) -> Dict:
    out = {}
    for alg in ALG_NAMES:
        out[alg] = {o: mean_sd(objective_values(chains, alg, o)) for o in OBJ_PHASE}
        sets = [c["phases"]["coordinate"]["distinct"]["total"] for c in chains
                if c["algorithm"] == alg and c["phases"].get("coordinate", {}).get("distinct")]
        out[alg]["sets"] = mean_sd(sets)
        out[alg]["runs"] = sum(c["algorithm"] == alg for c in chains)
    return out


def _cases(results, group: str, rules: Optional[str] = None) -> List[dict]:
    return [c for c in results["eval"]["cases"] if c["group"] == group
            and (rules is None or c["rules"] == rules)]


def _span_range(cases, key: str = "arrival_span") -> str:
    s = [c[key] for c in cases if c.get(key) is not None]
    return "-" if not s else f"{min(s):.0f}-{max(s):.0f} deg"


def _span_note(seen: List[dict], blind: List[dict]) -> str:
    """What a 1-step spread asks of robots that keep apart, beside where these teams came
    in (the cases' "kept_apart_span" and "arrival_span", fzc/repro/arrival.py)."""
    # one entry per team size, or more where the worlds' robots or circles differ
    need = {(c["robots"], c["kept_apart_span"]) for c in seen + blind if "kept_apart_span" in c}
    if not need:  # results from before the bound was recorded
        return ""
    parts = [("no room for " if s is None else f"{s:.0f} deg for ") + f"{n} robots"
             for n, s in sorted(need, key=lambda p: (p[0], p[1] is None, p[1] or 0.0))]
    ok = [c for c in blind if _team_ok(c)]
    out = ("How far round the target a team must come in: robots that keep apart (no "
           "robot contact) and all cross the arrival circle within one step of the first "
           "must come in spread round the target, their bearings from it spanning at least "
           + ", ".join(parts) + " (at the first arrival every other robot is within one "
           "step's travel of the circle; fzc/repro/arrival.py has the bound). Seen from "
           f"the target, the teams started within {_span_range(seen + blind, 'start_span')} "
           f"of each other and came in over {_span_range(seen)} seeing each other and "
           f"{_span_range(blind)} unseen")
    if ok:
        out += f" ({_span_range(ok)} for those meeting the target, through each other)"
    return out + (". The paper's robots all seek the target, and so do these; the world key "
                  "`[scenario] approach = \"lanes\"` gives each robot its own bearing round "
                  "it instead (docs/worlds.md; what that changes, and what it does not: "
                  "docs/tuning.md, \"Lanes round the target\").")


def _names(results: Dict) -> Dict[str, str]:
    """The folders the report names, as the run had them (`meta["paths"]`: --rules,
    the trained rules, --worlds); a results.json from before they were recorded, and
    the default run, name rules, rules/trained and worlds."""
    p = (results.get("meta") or {}).get("paths") or {}
    return {"rules": p.get("rules", "rules"), "trained": p.get("trained", "rules/trained"),
            "worlds": p.get("worlds", "worlds")}


def _team_ok(c: dict) -> bool:
    return (c["arrived"] == c["robots"] and c["collisions"] == 0 and c["spread"] is not None
            and c["spread"] <= 1.0)


def targets(results: Dict) -> List[Dict]:
    """The issue's targets, each {"target", "met", "detail"}."""
    T = []
    nm = _names(results)
    teams = _cases(results, "teams")
    if teams:
        T.append(_team_target(teams, f"{nm['trained']}: every team of 10/20/30 on test_a and "
                                     "test_b arrives, no collisions, arrival spread <= 1 step"))
    T.extend(_blind_target(results, "teams_blind", "the same teams with the robots left out "
                                                   "of each other's lidar scans"))
    T.extend(_held_target(results, "teams_held", "the same teams"))
    T.extend(_held_target(results, "teams_held_seen", "the same teams"))
    f8 = [c for c in _cases(results, "fig8") if c["switch"] == "fuzzy"]
    if f8:
        T.append({"target": "Fig 8: the fuzzy selector has no collisions on the corners map",
                  "met": all(c["collisions"] == 0 for c in f8),
                  "detail": "; ".join(f"{c['label']}: {c['collisions']} collisions "
                                      f"({c['robots_colliding']} robots), {c['arrived']}/"
                                      f"{c['robots']} arrived" for c in f8)})
    t1 = table_one(results["train"]["chains"])
    if t1["mgapso"]["runs"] and t1["pso"]["runs"]:
        parts, ok = [], True
        for o in ("f1", "f5", "f6"):
            a, b = t1["mgapso"][o][0], t1["pso"][o][0]
            better = a < b
            ok &= better
            parts.append(f"{o}: {_g(a)} vs {_g(b)} ({'better' if better else 'not better'})")
        T.append({"target": "M-GA-PSO's means of f1, f5, f6 better than PSO's", "met": ok,
                  "detail": "; ".join(parts)})
    if t1["mgapso"]["runs"] and t1["mgapso-plain"]["runs"]:
        s_mg, s_pl = t1["mgapso"]["sets"][0], t1["mgapso-plain"]["sets"][0]
        f5_mg, f5_pl = t1["mgapso"]["f5"][0], t1["mgapso-plain"]["f5"][0]
        half = s_mg is not None and s_pl is not None and s_mg <= 0.5 * s_pl
        within = f5_mg is not None and f5_pl is not None and f5_mg <= 1.1 * f5_pl
        T.append({"target": "interpretability: at most half as many distinct FLC2 sets, f5 "
                            "within 10% of the variant without it",
                  "met": bool(half and within),
                  "detail": f"distinct sets {_g(s_mg)} vs {_g(s_pl)} (mean over runs; "
                            f"{'<=' if half else '>'} half); f5 {_g(f5_mg)} vs {_g(f5_pl)} "
                            f"({'within' if within else 'not within'} +10%)"})
    un = _cases(results, "unseen")
    if un:
        T.append(_team_target(un, "the team claims on maps nobody tuned on (generated "
                                  "clutter, other starts and targets)"))
    T.extend(_blind_target(results, "unseen_blind", "the same unseen-map teams with the robots "
                                                    "left out of each other's lidar scans"))
    T.extend(_held_target(results, "unseen_held", "the same unseen-map teams"))
    T.extend(_held_target(results, "unseen_held_seen", "the same unseen-map teams"))
    tt = results.get("times", {})
    if "total" in tt:
        T.append({"target": "the whole reproduction within 30 minutes on 2 cores",
                  "met": tt["total"] <= 1800 and results["meta"]["runs"] >= 10,
                  "detail": f"{tt['total'] / 60:.1f} min for {results['meta']['runs']} runs "
                            f"x 3 algorithms x 3 phases, training {tt['train'] / 60:.1f} min, "
                            f"evaluation and figures {tt['evaluate'] / 60:.1f} min, on "
                            f"{results['meta']['cores']} cores"
                            + ("" if results["meta"]["runs"] >= 10 else
                               " (fewer than 10 runs: not the full reproduction)")})
    return T


BLIND_MODEL = ("`[lidar] see_robots = false`, the paper's model as its Figs 9-10 imply; "
               "the robots then drive through each other")


def _team_target(cases: Sequence[dict], target: str, extra: str = "") -> Dict:
    """A team target: met when every case meets all three (_team_ok)."""
    bad = [c for c in cases if not _team_ok(c)]
    return {"target": target, "met": not bad,
            "detail": f"{len(cases) - len(bad)} of {len(cases)} teams meet all three{extra}"
                      + (": failing " + ", ".join(f"{c['world']} {c['robots']} ({_why(c)})"
                                                  for c in bad) if bad else "")}


def _blind_target(results: Dict, group: str, what: str) -> List[Dict]:
    cases = _cases(results, group)
    if not cases:
        return []
    return [_team_target(cases, f"{what} ({BLIND_MODEL}): arrival, no collisions, spread "
                                "<= 1 step",
                         f", {sum(c['robot_contacts'] for c in cases)} robot contacts in all")]


HELD_MODEL = ("{sensing}, each along its own lane and waiting in it until the team is there "
              "(`approach = \"lanes\"`, `lane_hold = {hold:g}`{escape}; ours, not the "
              "paper's: the last metres are timed by the rendezvous, not by FLC2)")


def _held_target(results: Dict, group: str, what: str) -> List[Dict]:
    """The team target of a group that waits for the team (`lane_hold`), with either
    sensing model."""
    cases = _cases(results, group)
    if not cases:
        return []
    hold = cases[0].get("lane_hold") or 0.0
    sensing = ("seeing each other (fzc's default)" if cases[0].get("see_robots")
               else "unseen by each other")
    esc = cases[0].get("escape_after") or 0
    slow = cases[0].get("slow_within") or 0.0
    clear = cases[0].get("seek_clear") or 0.0
    ahead = cases[0].get("seek_ahead") or 0.0
    guard = cases[0].get("guard") or 0.0
    bump = bool(cases[0].get("guard_robots"))
    model = HELD_MODEL.format(sensing=sensing, hold=hold,
                              escape=(f", `--escape-after {esc}`" if esc else "")
                              + (f", `--slow-within {slow:g}`" if slow else "")
                              + (f", `--seek-clear {clear:g}`" if clear else "")
                              + (f", `--seek-ahead {ahead:g}`" if ahead else "")
                              + (f", `--guard {guard:g}`" if guard else "")
                              + (", `--guard-robots`" if bump else ""))
    stops = (f", {sum(c.get('blocked', 0) for c in cases)} guard stops (steps a robot was "
             f"stopped short of an obstacle{' or a robot' if bump else ''})" if guard else "")
    return [_team_target(cases, f"{what}, {model}: arrival, no collisions, spread <= 1 step",
                         f", {sum(c['robot_contacts'] for c in cases)} robot contacts in "
                         f"all{stops}")]


def _why(c: dict) -> str:
    w = []
    if c["arrived"] != c["robots"]:
        w.append(f"{c['arrived']}/{c['robots']} arrived")
    if c["collisions"]:
        w.append(f"{c['collisions']} collisions")
    if c["spread"] is not None and c["spread"] > 1:
        w.append(f"spread {c['spread']:.1f}")
    return ", ".join(w)


def _rel(path, base) -> str:
    return os.path.relpath(str(path), str(base)).replace(os.sep, "/")


def _spread(v) -> str:
    """A spread to a millionth of a step: a team that crosses together reads 0, not the
    rounding of its arrival times."""
    return _g(None if v is None else round(float(v), 6))


def _block(L: List[str], intro: str, cases: Sequence[dict], extra: Sequence[str] = ()):
    """A paragraph and the cases' table under it, into the report's lines L (nothing
    when there are no cases)."""
    if cases:
        L.extend([intro, "", *_case_table(cases, extra), ""])


def _case_table(cases: Sequence[dict], extra: Sequence[str] = ()) -> List[str]:
    head = ["map", "case", *extra, "arrived", "spread (steps)", "completion (step)",
            "first arrival", "collisions (robots)", "robot contacts"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in cases:
        ex = [str(c.get(e, "")) for e in extra]
        rows.append("| " + " | ".join([
            c["world"], c["label"], *ex, f"{c['arrived']}/{c['robots']}", _spread(c["spread"]),
            _g(c["completion"]), _g(c["first"]), f"{c['collisions']} ({c['robots_colliding']})",
            str(c["robot_contacts"])]) + " |")
    return rows


def _rules_of(text: str) -> List[str]:
    return [ln.strip() for ln in text.splitlines() if re.match(r"\s*rule\s+\S+\s*:", ln)]


def _sets_of(text: str) -> Dict[str, List[tuple]]:
    """input name -> [(set name, centre, width)] for gauss sets, in source order."""
    out: Dict[str, List[tuple]] = {}
    cur = None
    for ln in text.splitlines():
        m = re.match(r"\s*input\s+(\w+)\s+in\s", ln)
        if m:
            cur = m.group(1)
            out[cur] = []
            continue
        if re.match(r"\s*(output|rule|domain|let|expect|tune)\b", ln):
            cur = None
            continue
        m = re.match(r"\s*(\w+)\s*=\s*gauss\(\s*([-0-9.eE+]+)\s*,\s*([-0-9.eE+]+)\s*\)", ln)
        if m and cur:
            out[cur].append((m.group(1), float(m.group(2)), float(m.group(3))))
    return out


def _rule_table(rules: Sequence[str]) -> List[str]:
    """Table II's layout: one row per rule, the set each input tests, the consequents."""
    rows, inputs, outs = [], [], []
    for r in rules:
        m = re.match(r"rule\s+(\S+)\s*:\s*if\s+(.*)\s+then\s+(.*)$", r)
        if not m or " or " in m.group(2) or "(" in m.group(2):
            return []
        conds = [c.strip() for c in m.group(2).split(" and ")]
        pairs = []
        for c in conds:
            mm = re.match(r"(\w+)\s+is\s+(\w+)$", c)
            if not mm:
                return []
            pairs.append((mm.group(1), mm.group(2)))
        cons = []
        for c in m.group(3).split(","):
            mm = re.match(r"\s*(\w+)\s*=\s*([-0-9.eE+]+)\s*$", c)
            if not mm:
                return []
            cons.append((mm.group(1), float(mm.group(2))))
        for n, _ in pairs:
            if n not in inputs:
                inputs.append(n)
        for n, _ in cons:
            if n not in outs:
                outs.append(n)
        rows.append((m.group(1), dict(pairs), dict(cons)))
    if not rows:
        return []
    out = ["| rule | " + " | ".join(inputs + outs) + " |", "|" + "---|" * (1 + len(inputs)
                                                                           + len(outs))]
    for name, conds, cons in rows:
        out.append(f"| {name} | " + " | ".join(conds.get(i, "-") for i in inputs) + " | "
                   + " | ".join(f"{cons[o]:.4f}" if o in cons else "-" for o in outs) + " |")
    return out


def _choice(results: Dict) -> str:
    """How rules/trained was chosen, with every M-GA-PSO chain's validation figures."""
    seed = results["chosen"]["seed"]
    trained = _names(results)["trained"]
    val = results.get("validation")
    if not val or not val.get("by_seed"):
        return (f"- **{trained}** is the M-GA-PSO chain with the smallest phase-3 weighted "
                "sum on the training world (the tuner's own criterion; the test maps play no "
                f"part in the choice): seed {seed}.")
    rows = "; ".join(f"seed {s}: {v['collisions']} collisions, {v['arrived']}/{v['robots']} "
                     f"arrived, spread sum {v['spread']:.0f}"
                     for s, v in sorted(val["by_seed"].items(), key=lambda kv: int(kv[0])))
    teams = "/".join(str(n) for n in val["teams"])
    return (f"- **{trained}** is the M-GA-PSO chain whose stack does best on three "
            f"validation maps ({', '.join(val['maps'])}: generated clutter, other seeds, "
            f"targets and formations; teams of {teams}, FLC2 on): the fewest obstacle "
            "collisions, then the most arrivals, then the smallest summed arrival spread (a "
            "team that did not all arrive counts the step cap), then the phase-3 eq-24 sum. "
            "No phase trains on these maps, and the test maps and the unseen maps play no "
            "part in the choice. Why not the tuner's own criterion alone: every chain's "
            "phase-3 sum is measured on the four robots of phase 3's training world, while "
            "the chains' controllers differ most in how they do off their training maps "
            "(the second full run's ten avoidance controllers, each with the hand-set "
            "selector and FLC2, collided on 116 to 7839 steps over the 17 teams of "
            "benchmarks/teams.py; docs/tuning.md). Seed "
            f"{seed} was chosen ({val['seconds']:.0f} s); every chain: {rows}.")


def _world_names(meta, ph) -> List[str]:
    w = meta["worlds"][ph]
    return [Path(x).name for x in ([w] if isinstance(w, str) else w)]


def write_report(results: Dict, path, figures: Dict[str, str]) -> str:
    """The report's markdown; also written to path."""
    from ..cliutil import write_atomic

    path = Path(path)
    base = path.parent
    meta = results["meta"]
    nm = _names(results)
    hand, trained, worlds = nm["rules"] + "/", nm["trained"], nm["worlds"]
    chains = results["train"]["chains"]
    t1 = table_one(chains)
    L: List[str] = []
    a = L.append
    a("# Reproduction of the paper: training, Table I, Figs 8-12, Table II")
    a("")
    a(f"Generated by `{meta['command']}` (fzc {meta['version']}; tuner and simulator sources "
      f"{meta.get('code', '-')}, training run by {', '.join(meta.get('trained_by', ['-']))}): "
      f"{meta['runs']} run(s) x 3 "
      f"algorithms x 3 phases, budget `{meta['budget']['name']}`, seeds {meta['seeds']}, on "
      f"{meta['cores']} cores ({meta['threads']} numba threads; load average "
      f"{meta['load']} at the start, the machine shared with other work). Every number below "
      f"comes from that run's `results.json`; rerun the command to regenerate this page.")
    a("")
    if meta["budget"]["name"] != "full" or meta["runs"] < 10:
        a("**This is a reduced run** (`--quick` or fewer than 10 runs): the numbers show that "
          "the pipeline works end to end, not what the tuner achieves.")
        a("")
    tt = results["times"]
    a(f"Wall time: **{tt['total'] / 60:.1f} min** in all: training {tt['train'] / 60:.1f} min "
      f"({len(chains)} chains, {tt['train'] / max(1, len(chains)):.0f} s each on average), "
      f"evaluation {tt['evaluate']:.0f} s, figures and report {tt['figures']:.0f} s."
      + (f" ({tt['reused_phases']} finished phases were reused from an earlier invocation "
         f"with the same settings; the training time is the time those phases took when "
         f"they ran, this invocation spent {tt['train_wall_now']:.0f} s on training.)"
         if tt.get("reused_phases") else ""))
    a("")
    inst = results.get("installed")
    if inst:
        a(f"Installed into `{inst['dir']}`: **yes** (the install check is met; below)."
          if inst["ok"] else
          f"Installed into `{inst['dir']}`: **no**, the candidate fails the install check "
          f"(below) and stays in `{inst['candidate']}`; where this page says {trained} "
          "it means that candidate, and `fzc sim` keeps whatever that folder held before.")
        a("")
    # ---------------------------------------------------------------- targets
    a("## Targets")
    a("")
    a("| target | met | measured |")
    a("|---|---|---|")
    for t in results["targets"]:
        a(f"| {t['target']} | {'yes' if t['met'] else '**no**'} | {t['detail']} |")
    a("")
    # ---------------------------------------------------------------- budget / choices
    a("## What was run, and what was chosen where the paper is silent")
    a("")
    b = meta["budget"]
    a("| phase | tunes | worlds (objectives: their mean) | population | iterations | "
      "evaluations per run |")
    a("|---|---|---|---|---|---|")
    for ph, what, n in (("avoid", "FLC1 avoidance (flc1_avoid.fz)", 1),
                        ("select", "FLC1 behaviour selector (flc1_select.fz)", 2),
                        ("coordinate", "FLC2 (flc2.fz)", 3)):
        ws = _world_names(meta, ph)
        a(f"| {n} ({ph}) | {what} | {', '.join(ws)} | {b['pop']} | "
          f"{b['iters'][ph]} | {b['pop'] * (b['iters'][ph] + 1)} x {len(ws)} episodes |")
    a("")
    agg = meta.get("aggregate", "mean")
    a(f"- **Several training worlds.** A phase scores every candidate on each of its worlds "
      f"(one population call per world) and takes the {agg} of the per-world objectives, "
      "objective by objective (`fzc tune --world A --world B --aggregate "
      f"{agg}`). Phase 1's worlds are five obstacle shapes (phase1.toml's convex polygon, "
      "an L-shaped concave polygon, a 100 m wall, a 16 m and a 120 m polygon, each with "
      "the robot 10 m off it, the obstacle on its left); phase 2's three routes of other "
      "headings through clutter of other densities and sizes. Why the mean rather than the "
      "max: f1..f4 are >= 0 and the collision terms f2, f3 are 0 at best, so a mean of 0 "
      "is 0 in every world, the max's optimum; the mean keeps every world in the search "
      "(the max scores only each objective's worst world), and in the tuner's own check "
      "(docs/tune-cli.md) it varied less between seeds. No test map and no unseen map is "
      f"among the training worlds ({worlds}/train_*.toml, docs/worlds.md).")
    per_it = iteration_seconds(chains)
    dflt = {"avoid": 200, "select": 200, "coordinate": 100}
    at_default = sum(per_it[p] * dflt[p] for p in per_it) * len(chains)
    gains = late_gain(chains)
    cut = [(i, p) for i, p in enumerate(PHASE_ORDER) if b["iters"][p] < dflt[p]]
    a("- **Budgets.** The paper gives N = 50 and no iteration counts; paper-gaps.md's defaults "
      "are 200 / 200 / 100 iterations. Measured in this run, one iteration (a population of "
      f"{b['pop']}) takes "
      + ", ".join(f"{per_it[p]:.2f} s in phase {i + 1}" for i, p in enumerate(per_it))
      + " (phase 1's episodes stop at D_min or 300 steps; phase 3 runs four robots up to "
      "1500 steps, slowest when robots do not arrive; the machine's load changes these by up "
      f"to ~1.5x between runs), so the defaults would take ~{at_default / 60:.0f} min of "
      f"training for these {len(chains)} chains."
      + (" Phases run below the default: " + ", ".join(
          f"phase {i + 1} ({b['iters'][p]} of {dflt[p]})" for i, p in cut)
         + ", to keep the 30 chains well inside 30 minutes on 2 shared cores."
         if cut else " Every phase runs its default.")
      + " Over the last quarter of each phase's iterations the best eq-24 sum still fell "
      + ", ".join(f"{v * 100:.1f}% (phase {i + 1})" for i, v in enumerate(gains))
      + ", mean over runs and algorithms (a phase near 0% had stopped improving; the "
        "convergence figure shows the curves).")
    a("- **Chains.** Each algorithm's phase 2 runs with its own phase-1 result fixed and its "
      "phase 3 with its own phases 1 and 2 (run k of every algorithm uses seed "
      f"{meta['seeds'].split('..')[0]} + k - 1, the same seed in its three phases). The "
      "solution carried forward, and reported in Table I, is the final front's entry with the "
      "smallest eq-24 weighted sum (the paper's pick; for PSO its best particle).")
    a(f"- **Initial solutions.** Every run starts from the hand-set rule files in {hand} "
      "(the tuner seeds its population with the file's values).")
    a("- **The fixed controllers of later phases** are the chosen solution written in the "
      "source file's structure (merged sets written with their equal values): the same "
      "outputs as the merged, relabelled file (checked), and the compiled simulator is reused "
      "instead of recompiled for every chain's merged structure.")
    a(_choice(results) + " The installed files are `fzc fmt`-formatted and keep "
      "the tuner's provenance header. Reloaded and rerun on phase 3's world they give "
      f"f5 = {_g(results['check']['f5'])}, f6 = {_g(results['check']['f6'])} (recorded: "
      f"{', '.join(_g(v) for v in results['check']['recorded'])}; "
      f"{'the same' if results['check']['same'] else '**different**'}).")
    a("- **Collisions** are robot-obstacle (and wall) overlaps, counted per step; robot-robot "
      "overlaps are *robot contacts*, counted separately (the paper does not say whether its "
      "'no collisions' includes them; the targets use obstacle collisions, and contacts are "
      "reported beside them). fzc's stack never lets two robots overlap (`guard_robots`, "
      "a bumper: a move that would is not made), so its rows hold no robot contacts.")
    a(f"- **Fig 8** runs the 20 robots of {worlds}/corners.toml with FLC2 off (the switches "
      "alone) and on (the whole stack); the hand-coded switch is fzc/sim/baseline.py "
      "(`Options(switch=\"handcoded\")`, switch distance 20 m).")
    a(f"- **Figs 9-10** take the first n starts of {worlds}/test_a.toml and test_b.toml "
      "(`--robots n`: nearest first), the paper's targets (100, 350) and (400, 100).")
    a("- **Robustness**: the same teams with Gaussian lidar noise per sector and step, "
      "sigma 0.5 m and 2 m (`[lidar] noise_std`, drawn from the world's seed).")
    a("- **Unseen maps**: worlds generated by `[[generate]]` with other seeds, densities and "
      "obstacle sizes, other targets and other start formations (a block, lines, an arc, a "
      "ring around a central target); written to "
      + ", ".join(f"`{_rel(p, base)}`" for p in results["eval"].get("unseen", []))
      + ". Nobody tuned on them, and they were fixed before any trained controller was run "
        "on them.")
    a("")
    # ---------------------------------------------------------------- Table I
    a("## Table I: M-GA-PSO, M-GA-PSO without interpretability, PSO")
    a("")
    a("Mean +- standard deviation over the runs of the chosen solution's objectives (f1, f2: "
      f"phase 1, the {meta.get('aggregate', 'mean')} over "
      f"{', '.join(_world_names(meta, 'avoid'))}; f3, f4: phase 2, over "
      f"{', '.join(_world_names(meta, 'select'))}; f5, f6: phase 3 on "
      f"{', '.join(_world_names(meta, 'coordinate'))}), ours beside the paper's (one "
      "world per phase).")
    a("")
    a("| algorithm | | " + " | ".join(OBJ_PHASE) + " | distinct FLC2 sets |")
    a("|---|---|" + "---|" * (len(OBJ_PHASE) + 1))
    for alg, name in ALG_NAMES.items():
        row = t1[alg]
        ours = [f"{_g(row[o][0])} +- {_g(row[o][1], 3)}" if row[o][0] is not None else "-"
                for o in OBJ_PHASE]
        s = row["sets"]
        tail = f" | {_g(s[0])} +- {_g(s[1], 3)} of 50 |" if s[0] is not None else " | - |"
        a(f"| {name} ({row['runs']} runs) | ours | " + " | ".join(ours) + tail)
        pap = [f"{_g(PAPER[alg][o][0])} +- {_g(PAPER[alg][o][1], 3)}" for o in OBJ_PHASE]
        a("| | paper | " + " | ".join(pap) + (" | 20 of 50 |" if alg == "mgapso" else " | 50 |"))
    a("")
    a("Per run (seed: f1 f2 / f3 f4 / f5 f6, distinct FLC2 sets):")
    a("")
    a("```")
    for c in chains:
        ph = c["phases"]
        s = ph["coordinate"].get("distinct") or {}
        a(f"{c['algorithm']:13s} seed {c['seed']:2d}: "
          + " / ".join(" ".join(_g(v) for v in ph[p]["F"]) for p in ("avoid", "select",
                                                                     "coordinate"))
          + f", {s.get('total', '-')} sets, {c['seconds']:.0f} s")
    a("```")
    a("")
    if "convergence" in figures:
        a(f"![convergence]({_rel(figures['convergence'], base)})")
        a("")
    # ---------------------------------------------------------------- Fig 8
    a("## Fig 8: the fuzzy behaviour selector against the hand-coded switch")
    a("")
    a(f"20 robots on {worlds}/corners.toml, {trained}.")
    a("")
    L.extend(_case_table(_cases(results, "fig8")))
    a("")
    for k in ("fig8", "fig8_flc2"):
        if k in figures:
            a(f"![{k}]({_rel(figures[k], base)})")
            a("")
    # ---------------------------------------------------------------- Figs 9-10
    a("## Figs 9-10: teams of 10, 20 and 30 robots, one set of controllers")
    a("")
    a(f"{trained}, no retraining; the hand-set {hand} below for comparison. The paper: "
      "spread 0-1 steps; completion 786-788 (target (100, 350)) and 795-924 steps "
      "(target (400, 100)).")
    a("")
    L.extend(_case_table(_cases(results, "teams")))
    a("")
    _block(L, f"The hand-set {hand} (the training's starting point) on the same teams:",
           _cases(results, "baseline"))
    for k in ("fig9", "fig10", "fig9_distance", "fig10_distance", "arrivals"):
        if k in figures:
            a(f"![{k}]({_rel(figures[k], base)})")
            a("")
    blind = _cases(results, "teams_blind")
    if blind:
        a("### The same teams, the robots left out of each other's scans")
        a("")
        a("The paper does not say whether its robots see each other. Its Figs 9-10 have "
          "30 robots reaching one point within a step, which bodies that avoid each other "
          "cannot do, so it reads as if they did not. fzc's worlds default to robots that "
          "see each other as discs (paper-gaps.md): this section's first table. Here the "
          "same controllers run with `[lidar] see_robots = false`: each robot's scan holds the "
          "obstacles and walls only, and the robot contacts count the overlaps that "
          "follow. docs/tuning.md (\"Teammates in the scan\") has the measurements "
          "behind this.")
        a("")
        note = _span_note(_cases(results, "teams", "trained"), blind)
        if note:
            a(note)
            a("")
        L.extend(_case_table(blind))
        a("")
        for k in ("teams_blind", "arrivals_blind"):
            if k in figures:
                a(f"![{k}]({_rel(figures[k], base)})")
                a("")
    held = _cases(results, "teams_held")
    if held:
        hold = held[0].get("lane_hold") or 0.0
        a("### The same teams, unseen by each other, waiting for the team")
        a("")
        a("Robots that do not see each other, as above, but each along its own lane round "
          "the target (`[scenario] approach = \"lanes\"`) and waiting in it "
          f"{hold:g} m out until the whole team waits there (`lane_hold = {hold:g}`; or "
          "until none of the rest has come nearer for `lane_wait`, 300 steps). Then they "
          "go in together, each timed to cross the arrival circle when the farthest one "
          "would at v0. This is fzc's, not the paper's: whatever "
          "the team lost on the way it waits out at the lanes, and the last metres are "
          "timed by that rendezvous rather than by FLC2 (docs/worlds.md, \"Waiting for "
          "the team\"; measurements in docs/tuning.md). FLC2 still sets the speeds on the "
          "way, and with them how long the first robots wait. The robots also escape "
          "seek-avoid loops (`escape_after`"
          + (f", {held[0].get('escape_after')} steps" if held[0].get("escape_after") else "")
          + ": a robot no nearer the target for that long swaps its avoidance side), so "
          "that fewer are trapped on the way"
          + (f", and a robot avoiding with something within {held[0]['slow_within']:g} m "
             "ahead moves at no more than v0, the speed its avoidance controller was "
             "trained at (`slow_within`)" if held[0].get("slow_within") else "")
          + (", and a robot the selector sends to avoid seeks instead while its way to "
             f"the target is clear, {held[0]['seek_clear']:g} m beside (`seek_clear`)"
             + (f" and {held[0]['seek_ahead']:g} m ahead (`seek_ahead`: clear that far, "
                "however cluttered the map is beyond)" if held[0].get("seek_ahead") else "")
             if held[0].get("seek_clear") else "")
          + (f", and a move that would end within {held[0]['guard']:g} m of an obstacle "
             "is not made: the robot turns in place instead (`guard`, a bumper's stop; "
             f"{sum(c.get('blocked', 0) for c in held)} such steps in these teams, "
             + ("for obstacles and robots (below), each a collision or a robot contact"
                if held[0].get("guard_robots") else "each a collision")
             + " the controllers would have made)" if held[0].get("guard") else "")
          + (", and no move is made that would make two robots overlap, nor one that "
             f"would end within {held[0]['guard']:g} m of a robot ahead in the mover's "
             "scan (`guard_robots`, the bumper; robot contacts are counted as everywhere "
             f"else: {sum(c['robot_contacts'] for c in held)} in these teams)"
             if held[0].get("guard_robots") else "")
          + ". This is fzc's stack, `fzc sim`'s default (docs/worlds.md, \"Two stacks\")"
          + ("." if held[0].get("guard_robots") else ". Robot contacts are still counted; "
             "they are the overlaps of robots that drive through each other on the way in."))
        a("")
        L.extend(_case_table(held))
        a("")
        _block(L, "The same teams waiting for the team in their lanes, the robots seeing "
                  "each other (fzc's default sensing). A robot's selector then turns it away "
                  "from teammates beside its way in; the ones waiting on their hold points "
                  "are left out of the scans, and a robot the hold stops while it avoids "
                  "seeks instead (docs/worlds.md).",
               _cases(results, "teams_held_seen"))
        if "teams_held" in figures:
            a(f"![teams_held]({_rel(figures['teams_held'], base)})")
            a("")
    # ---------------------------------------------------------------- robustness
    nz = _cases(results, "noise")
    if nz:
        a("## Robustness: lidar noise")
        a("")
        a("The teams of Figs 9-10 with Gaussian noise on every lidar sector reading.")
        a("")
        L.extend(_case_table(nz, extra=("noise",)))
        a("")
        if "noise" in figures:
            a(f"![noise]({_rel(figures['noise'], base)})")
            a("")
        _block(L, "The same noisy teams unseen by each other and waiting for the team in "
                  "their lanes, as in the last section of Figs 9-10:",
               _cases(results, "noise_held"), extra=("noise",))
    # ---------------------------------------------------------------- unseen
    un = _cases(results, "unseen")
    if un:
        a("## Maps nobody tuned on")
        a("")
        L.extend(_case_table(un))
        a("")
        _block(L, f"The hand-set {hand} on the same maps:", _cases(results, "baseline_unseen"))
        _block(L, f"{trained} on the same maps, the robots left out of each other's scans "
                  "(`[lidar] see_robots = false`, as in the Figs 9-10 section):",
               _cases(results, "unseen_blind"))
        _block(L, f"{trained} on the same maps, unseen by each other and waiting for the "
                  "team in their lanes (as in the Figs 9-10 section):",
               _cases(results, "unseen_held"))
        _block(L, f"{trained} on the same maps, seeing each other and waiting for the team "
                  "in their lanes:",
               _cases(results, "unseen_held_seen"))
        if "unseen" in figures:
            a(f"![unseen]({_rel(figures['unseen'], base)})")
            a("")
    # ---------------------------------------------------------------- ablation
    ab = _cases(results, "ablation")
    if ab:
        a("## Which trained part helps or hurts: hand-set and trained controllers combined")
        a("")
        a(f"Every combination of the hand-set (H, {hand}) and trained (T, {trained}'s "
          "values) avoidance controller, selector and FLC2 (in that order), FLC2 on; each cell "
          "is arrived/robots, obstacle collisions, arrival spread. phase3 is phase 3's "
          "training map (4 robots); test_a, test_b with 10 robots; corners with 20.")
        a("")
        ws = list(dict.fromkeys(c["world"] for c in ab))
        a("| avoid, select, FLC2 | " + " | ".join(ws) + " |")
        a("|---|" + "---|" * len(ws))
        for code in dict.fromkeys(c["rules"] for c in ab):
            cells = []
            for w in ws:
                c = next(x for x in ab if x["rules"] == code and x["world"] == w)
                cells.append(f"{c['arrived']}/{c['robots']}, {c['collisions']}, "
                             f"{_g(c['spread'])}")
            a(f"| {', '.join(code)} | " + " | ".join(cells) + " |")
        a("")
    # ---------------------------------------------------------------- Table II
    t2 = results.get("table2")
    if t2:
        a(f"## Table II: the learned FLC2 rules, as they read in {trained}/flc2.fz")
        a("")
        a("Each input's sets after merging, named by linguistic labels in the order of their "
          "centres (the tuner's write-back), then the rules verbatim. The consequents are "
          "alpha_1, alpha_n (the defuzzified outputs are clipped to [0.5, 1.5]).")
        a("")
        a("| input | sets (centre, width) | distinct | paper |")
        a("|---|---|---|---|")
        for inp, sets in t2["sets"].items():
            a(f"| {inp} | " + ", ".join(f"{n} ({_g(c, 3)}, {_g(w, 3)})" for n, c, w in sets)
              + f" | {len(sets)} | {PAPER_SETS.get(inp, '-')} |")
        a(f"| total | | {t2['distinct']} of {t2['n_sets']} | 20 of 50 |")
        a("")
        tab = _rule_table(t2["rules"])
        if tab:
            L.extend(tab)
            a("")
            a("The rules as written:")
            a("")
        a("```")
        L.extend(t2["rules"])
        a("```")
        a("")
    # ---------------------------------------------------------------- Figs 11-12
    if "fig11" in figures or "fig12" in figures:
        a("## Figs 11-12: FLC2's membership functions with and without interpretability")
        a("")
        s = results.get("sets", {})
        a(f"With the interpretability step ({trained}/flc2.fz, M-GA-PSO seed "
          f"{results['chosen']['seed']}): {s.get('with', '-')} distinct sets of 50; without "
          f"it (the best M-GA-PSO no-interpret. chain, seed {s.get('plain_seed', '-')}): "
          f"{s.get('without', '-')} of 50. Over all runs: "
          f"{_g(t1['mgapso']['sets'][0])} +- {_g(t1['mgapso']['sets'][1], 3)} with, "
          f"{_g(t1['mgapso-plain']['sets'][0])} without. The paper: 20 of 50 (5/4/4/3/4).")
        a("")
        for k in ("fig11", "fig12"):
            if k in figures:
                a(f"![{k}]({_rel(figures[k], base)})")
                a("")
    # ---------------------------------------------------------------- differences
    a("## Where our results differ from the paper's, and why")
    a("")
    for line in results.get("differences", []):
        a(f"- {line}")
    a("")
    a("## What is left")
    a("")
    for line in results.get("left", []):
        a(f"- {line}")
    a("")
    text = "\n".join(L)
    write_atomic(path, text)
    return text


def differences(results: Dict) -> List[str]:
    """The differences, measured where they can be."""
    chains = results["train"]["chains"]
    t1 = table_one(chains)
    D = ["**The maps.** The paper's training and test maps (Fig 7) are not published; "
         f"{_names(results)['worlds']}/ holds stand-ins (paper-gaps.md), so absolute values (f4, f6, completion "
         "steps) are not comparable, only orderings and the team-size claims."]
    f1 = t1["mgapso"]["f1"][0]
    f1_0 = [c["phases"]["avoid"]["start_F"][0] for c in chains
            if c["phases"].get("avoid", {}).get("start_F")]
    if f1 is not None:
        D.append(f"**f1** (mean |L7 - D_BF|, D_BF = 10 m): ours {_g(f1)} (M-GA-PSO) against "
                 "the paper's 4.2: the hand-set avoidance controller every run starts from "
                 f"already scores {_g(f1_0[0]) if f1_0 else '-'} (the mean over phase 1's "
                 f"{len(_world_names(results['meta'], 'avoid'))} worlds); the paper's D_BF "
                 "and obstacle are unknown.")
    med = {alg: {o: (float(np.median(objective_values(chains, alg, o)))
                     if objective_values(chains, alg, o) else None) for o in ("f1", "f5", "f6")}
           for alg in ALG_NAMES}
    if all(med[a]["f5"] is not None for a in ALG_NAMES):
        D.append("**Means and medians**: phase 3's f5, f6 have a long tail (a chain whose "
                 "phases 1-2 gave an FLC1 with which some robots never arrive scores at the step "
                 "cap), so the means are decided by a few runs. Medians over the runs: "
                 + "; ".join(f"{ALG_NAMES[a]} f1 {_g(med[a]['f1'])}, f5 {_g(med[a]['f5'])}, "
                             f"f6 {_g(med[a]['f6'])}" for a in ALG_NAMES) + ".")
    f2s = [v for alg in ALG_NAMES for v in objective_values(chains, alg, "f2")]
    if f2s and all(abs(v - 1 / 300) < 1e-12 for v in f2s):
        D.append("**f2** is 1/300 in every run of every algorithm (the paper: 0.0033, sd 0, "
                 "and 0.0036 for PSO): the chosen solutions never come within D_min of the "
                 "obstacle, so the episode runs to the 300-step cap.")
    elif f2s:
        D.append(f"**f2** ranges over {_g(min(f2s))}..{_g(max(f2s))} (1/300 = 0.00333 means "
                 "the episode ran to the 300-step cap without coming within D_min).")
    f4 = t1["mgapso"]["f4"][0]
    f3 = t1["mgapso"]["f3"][0]
    so = results.get("seek_only") or {}
    if f4 is not None:
        D.append(f"**f3, f4**: f3 {_g(f3)} (the paper: 0); f4 {_g(f4)} m against 186.8 m: "
                 "our f4 is the mean path length over phase 2's "
                 f"{len(_world_names(results['meta'], 'select'))} routes (phase2.toml's "
                 f"straight line less D_miss alone is {so.get('floor', float('nan')):.1f} m); "
                 "the paper's route is unknown.")
    b = results["meta"]["budget"]
    D.append(f"**Budgets**: population {b['pop']}, iterations {b['iters']} instead of "
             "paper-gaps.md's 200/200/100 (the paper gives none); the convergence figure "
             "shows where each phase stands at the end.")
    return D + list(results.get("notes", []))
