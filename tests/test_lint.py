"""`fzc lint` (fzc/tune/lint.py): each finding at its place, thresholds, exit codes."""

import math

import pytest
from click.testing import CliRunner

import fzc
from fzc.cli import main
from fzc.tune.lint import KINDS, format_counts, lint_counts, lint_system

from conftest import RULES

CLEAN = """\
system s: tsk 0
  input x in [0, 10]
    lo = gauss(0, 3.2)
    mid = gauss(5, 3.2)
    hi = gauss(10, 3.2)
  output y in [0, 1]
  rule 1: if x is lo then y = 0
  rule 2: if x is mid then y = 0.5
  rule 3: if x is hi then y = 1
"""

ALL = """\
system s: tsk 0
  input x in [0, 10]
    lo = gauss(0, 3.2)
    mid = gauss(5, 3.2)
    mid2 = gauss(5.3, 3.2)
    hi = gauss(10, 3.2)
    spare = triangle(20, 25, 30)
  input g in [0, 10]
    lo = gauss(0, 2)
    hi = gauss(10, 2)
  input z in [0, 1]
    a = gauss(0.5, 0.7)
    far = gauss(5, 0.1)
    lo2 = ramp(0.4, 0)
    hi2 = ramp(0.6, 1)
  input p, q in [0, 1]
    t = gauss(0.5, 0.7)
  output y in [0, 1]
  rule 1: if x is lo or x is mid or x is mid2 or x is hi then y = 0
  rule 2: if g is lo or g is hi then y = 0
  rule 3: if z is a then y = 1
  rule 4: if z is far then y = 1
  rule 5: if z is lo2 and z is hi2 then y = 0
"""


def run(*args):
    r = CliRunner().invoke(main, ["lint", *map(str, args)], catch_exceptions=False)
    assert "Traceback" not in r.output
    return r


def write(tmp_path, text, name="f.fz"):
    p = tmp_path / name
    p.write_text(text)
    return p


def lines(r):
    return [ln for ln in r.output.splitlines() if ": warning: " in ln]


def test_clean_file_exits_0(tmp_path):
    p = write(tmp_path, CLEAN)
    r = run(p)
    assert r.exit_code == 0, r.output
    assert r.output.strip() == f"{p}: clean"
    assert lint_counts(fzc.load(p)) == {k: 0 for k in KINDS}


def test_each_finding_at_its_place(tmp_path):
    p = write(tmp_path, ALL)
    r = run(p)
    assert r.exit_code == 1
    got = lines(r)
    assert got == [
        f"{p}:5:5: warning: sets 'mid' and 'mid2' of 'x' are hard to tell apart: overlap 0.991 "
        f"(eq 18, limit 0.8), distance 0.03 (eq 16, cutoff 0.1)",
        f"{p}:7:5: warning: set 'spare' of 'x' is used by no rule",
        f"{p}:8:9: warning: no set of 'g' reaches 0.5 on [1.67, 8.33] "
        f"(the best membership falls to 0.00193)",
        f"{p}:17:5: warning: set 't' of 'p' is used by no rule",
        f"{p}:22:8: warning: rule 4 never fires: its strength stays below 1e-06 over the "
        f"ranges of its inputs (at most 0)",
        f"{p}:23:8: warning: rule 5 never fires: its strength stays below 1e-06 on a grid of "
        f"201 points over its inputs (at most 0)",
    ]
    assert "        mid2 = gauss(5.3, 3.2)\n        ^~~~" in r.output  # the source line and caret
    assert r.output.rstrip().endswith(
        f"{p}: 6 findings (1 similar pair, 1 coverage gap, 2 rules that never fire, "
        f"2 unused sets)")
    m = fzc.load(p)
    assert lint_counts(m, "s") == {"similar": 1, "gap": 1, "never_fires": 2, "unused": 2}
    assert [f.kind for f in lint_system(m)] == ["similar", "unused", "gap", "unused",
                                                "never_fires", "never_fires"]


def test_the_gap_ends_are_where_coverage_crosses_the_level(tmp_path):
    m = fzc.load(write(tmp_path, ALL))
    # gauss(0, 2) reaches 0.5 up to 2 sqrt(ln 2) = 1.665; gauss(10, 2) from 8.335
    gap = [f for f in lint_system(m) if f.kind == "gap"][0].diagnostic.message
    assert f"[{2 * math.sqrt(math.log(2)):.3g}, {10 - 2 * math.sqrt(math.log(2)):.3g}]" in gap
    r = run(write(tmp_path, ALL), "--coverage", "0.001")
    assert not [ln for ln in lines(r) if "reaches" in ln]


def test_thresholds_are_options(tmp_path):
    p = write(tmp_path, ALL)
    # overlap 0.991 under 0.995, but the distance 0.03 is still under 0.1
    assert [ln for ln in lines(run(p, "--delta-th", "0.995")) if "apart" in ln]
    assert not [ln for ln in lines(run(p, "--delta-th", "0.995", "--rho-cutoff", "0.02"))
                if "apart" in ln]
    assert len([ln for ln in lines(run(p, "--delta-th", "0.99", "--rho-cutoff", "0.02"))
                if "apart" in ln]) == 1


def test_distance_alone_flags_two_narrow_neighbours(tmp_path):
    # normalised distance 0.05 < 0.1 while the overlap of two narrow sets is ~0
    narrow = "    n1 = gauss(7, 0.1)\n    n2 = gauss(7.5, 0.1)\n"
    text = CLEAN.replace("    hi = gauss(10, 3.2)\n", "    hi = gauss(10, 3.2)\n" + narrow)
    text += "  rule 4: if x is n1 then y = 1\n  rule 5: if x is n2 then y = 1\n"
    m = fzc.load_text(text, "n.fz")
    msgs = [f.diagnostic.message for f in lint_system(m) if f.kind == "similar"]
    assert msgs == ["sets 'n1' and 'n2' of 'x' are hard to tell apart: overlap 1.39e-11 "
                    "(eq 18, limit 0.8), distance 0.05 (eq 16, cutoff 0.1)"]


def test_other_kinds_use_peak_and_half_height_width():
    text = """\
system s: tsk 0
  input x in [0, 1]
    t1 = triangle(0, 0.5, 1)
    t2 = triangle(0, 0.5, 1)
    g = gauss(0.5, 0.6005612)
  output y in [0, 1]
  rule 1: if x is t1 or x is t2 or x is g then y = 0
"""
    m = fzc.load_text(text, "k.fz")
    msgs = [f.diagnostic.message for f in lint_system(m) if f.kind == "similar"]
    # a triangle's half-height cut is [0.25, 0.75]: sigma 0.25 / sqrt(ln 2) = 0.3003;
    # the gauss has twice that sigma, so the distance is 0.3003 and the overlap 1
    assert msgs[0].startswith("sets 't1' and 't2' of 'x' are hard to tell apart: overlap 1 ")
    assert "distance 0 " in msgs[0]
    assert "distance 0.3 " in msgs[1] and "overlap 1 " in msgs[1]


def test_shared_domain_is_linted_once(tmp_path):
    text = """\
system s: tsk 0
  domain d in [0, 10]
    a = gauss(2, 3)
    b = gauss(2.2, 3)
  input u, v: d
  output y in [0, 1]
  rule 1: if u is a and v is b then y = 0
"""
    r = run(write(tmp_path, text))
    got = lines(r)
    assert len(got) == 2 and ":2:10: warning: no set of 'd' reaches 0.5 on [4.7, 10]" in got[0]
    assert ":4:5: warning: sets 'a' and 'b' of 'd'" in got[1]


def test_a_mirrored_rule_that_never_fires_is_reported_at_the_mirror(tmp_path):
    text = """\
system s: tsk 0
  input p in [0, 1]
    t = gauss(0.5, 0.7)
  input q in [0, 1]
    t = gauss(9, 0.1)
    u = gauss(0.5, 0.7)
  output y in [-1, 1]
  rule 0: if q is u then y = 0
  block b(w = p)
    rule 1: if w is t then y = 1
  block m = mirror b(w = q), negate y
"""
    r = run(write(tmp_path, text))
    assert lines(r) == [f"{tmp_path / 'f.fz'}:11:9: warning: rule m.1 (mirror 'm' of rule 1) "
                        f"never fires: its strength stays below 1e-06 over the ranges of its "
                        f"inputs (at most 0)"]


def test_rules_on_derived_inputs_are_sampled(tmp_path):
    text = """\
system s: tsk 0
  input a, b in [0, 1]
    lo = ramp(1, 0)
  let d in [-1, 1] = a - b
    big = gauss(3, 0.1)
    any0 = gauss(0, 1.2)
  output y in [0, 1]
  rule 1: if d is big then y = 1
  rule 2: if d is any0 and a is lo then y = 1
"""
    got = [ln for ln in lines(run(write(tmp_path, text))) if "never fires" in ln]
    assert len(got) == 1 and ":8:8: warning: rule 1 never fires" in got[0] and "grid" in got[0]


@pytest.mark.parametrize("far, width, fires", [(70, 5, False), (40, 30, True)])
def test_seven_inputs_each_tested_twice_are_sampled(far, width, fires):
    conds = " and ".join(f"L{i} is a and L{i} is b" for i in range(1, 8))
    text = f"""\
system s: tsk 0
  domain dist in [0, 80]
    a = gauss(10, {width})
    b = gauss({far}, {width})
  input L1, L2, L3, L4, L5, L6, L7: dist
  output y in [0, 1]
  rule 1: if {conds} then y = 1
"""
    dead = [f.diagnostic.message for f in lint_system(fzc.load_text(text, "s.fz"))
            if f.kind == "never_fires"]
    if fires:
        assert dead == []
    else:
        assert len(dead) == 1 and "points drawn from a grid" in dead[0]


def test_a_folder_stands_for_its_files(tmp_path):
    write(tmp_path, CLEAN, "a.fz")
    write(tmp_path, ALL, "b.fz")
    r = run(tmp_path)
    assert r.exit_code == 1
    assert f"{tmp_path / 'a.fz'}: clean" in r.output
    assert f"{tmp_path / 'b.fz'}: 6 findings" in r.output


def test_bad_input_exits_2_without_traceback(tmp_path):
    bad = write(tmp_path, "system s: tsk 0\n  input a in [1, 0]\n", "bad.fz")
    r = run(bad)
    assert r.exit_code == 2 and f"{bad}:2:" in r.output and "error:" in r.output
    assert run(tmp_path / "missing.fz").exit_code == 2
    r = run(write(tmp_path, CLEAN), "--system", "nope")
    assert r.exit_code == 2 and "has no system 'nope'" in r.output
    assert run(write(tmp_path, CLEAN), "--grid", "1").exit_code == 2


def test_the_papers_files_lint_fast_enough_and_fire():
    for name, system in (("flc1_avoid", "avoid"), ("flc2", "flc2")):
        counts = lint_counts(fzc.load(RULES / f"{name}.fz"), system)
        assert counts["never_fires"] == 0 and counts["unused"] == 0
    assert format_counts({"similar": 1, "gap": 0, "never_fires": 2, "unused": 1}) == \
        "1 similar pair, 0 coverage gaps, 2 rules that never fire, 1 unused set"


def test_the_docs_example_prints_what_the_docs_say(tmp_path, monkeypatch):
    import re

    from conftest import ROOT

    doc = (ROOT / "docs" / "interpretability.md").read_text()
    src = re.search(r"```fz\n(system pace.*?)```", doc, re.S).group(1)
    shown = re.search(r"```text\n\$ fzc lint pace.fz\n(.*?)```", doc, re.S).group(1)
    (tmp_path / "pace.fz").write_text(src)
    monkeypatch.chdir(tmp_path)
    r = run("pace.fz")
    assert r.exit_code == 1
    assert r.output == shown
    counts = lint_counts(fzc.load("pace.fz"), "pace")
    assert counts == {"similar": 1, "gap": 1, "never_fires": 1, "unused": 1}


# ---------------------------------------------------------------- heights and formula terms


def msgs(text, kind=None):
    m = fzc.load_text(text, "h.fz")
    return [f.diagnostic.message for f in lint_system(m) if kind in (None, f.kind)]


HEIGHTS = """\
system s: tsk 0
  input x in [0, 10]
    lo = H*gauss(0, 3.2)
    mid = H*gauss(1.5, 3.2)
  input w in [0, 10]
    all = H*trapezoid(-1, 0, 10, 11)
  output y in [0, 1]
  rule 1: if x is lo then y = 0
  rule 2: if x is mid then y = 0.5
  rule 3: if w is all then y = 1
"""


def test_heights_scale_overlap_and_coverage():
    def similar(text):
        return msgs(text, "similar")

    def w_gaps(text):
        return [m for m in msgs(text, "gap") if "'w'" in m]

    # eq 18 without heights: exp(-(1.5/3.2)^2) = 0.803 > 0.8 (distance 0.15, over the cutoff)
    full = HEIGHTS.replace("H*", "")
    assert similar(full) == ["sets 'lo' and 'mid' of 'x' are hard to tell apart: overlap "
                             "0.803 (eq 18, limit 0.8), distance 0.15 (eq 16, cutoff 0.1)"]
    assert w_gaps(full) == []
    # at height 0.9 the overlap is 0.9 * 0.803 = 0.722: not similar; the trapezoid,
    # 1 over the whole range at height 1, reaches 0.9 (still above 0.5)
    assert similar(HEIGHTS.replace("H*", "0.9*")) == []
    assert w_gaps(HEIGHTS.replace("H*", "0.9*")) == []
    assert lint_counts(fzc.load_text(HEIGHTS.replace("H*", "0.9*"), "h.fz"))["similar"] == 0
    # at height 0.45 it reaches the coverage level nowhere
    assert w_gaps(HEIGHTS.replace("H*", "0.45*")) == [
        "no set of 'w' reaches 0.5 on [0, 10] (the best membership falls to 0.45)"]
    # one set lower: the overlap is read off the other (its membership at the low one's
    # centre); both lower: under the limit
    assert similar(HEIGHTS.replace("lo = H*", "lo = 0.5*").replace("H*", "")) == similar(full)
    assert similar(HEIGHTS.replace("lo = H*", "lo = 0.5*").replace("mid = H*", "mid = 0.5*")
                   .replace("H*", "")) == []


def test_heights_of_other_kinds_scale_overlap_and_firing():
    text = """\
system s: tsk 0
  input x in [0, 10]
    a = triangle(2, 5, 8)
    b = H*triangle(2.5, 5.5, 8.5)
    z = 0*gauss(5, 2)
    all = ramp(0, 10)
  output y in [0, 1]
  rule 1: if x is a or x is all then y = 0
  rule 2: if x is b then y = 1
  rule 3: if x is z then y = 1
"""
    # b's peak 5.5 is 5/6 up a's falling side at height 1, a's peak 5 is 5/6 up b's rise
    assert msgs(text.replace("H*", ""), "similar")[0].startswith(
        "sets 'a' and 'b' of 'x' are hard to tell apart: overlap 0.833 ")
    assert msgs(text.replace("H*", "0.5*"), "similar")[0].startswith(
        "sets 'a' and 'b' of 'x' are hard to tell apart: overlap 0.833 ")  # a's own
    # z has height 0: never above 0.01, so compared with none, and its rule never fires
    assert msgs(text.replace("H*", ""), "never_fires") == [
        "rule 3 never fires: its strength stays below 1e-06 over the ranges of its inputs "
        "(at most 0)"]


FORMULAS = """\
system s: tsk 0
  input a in [0, 1]
    lo = formula(1 - x)
    hi = formula(x)
    dead = formula(x*0)
    spare = formula(4*x*(1 - x))
  input u in [0, 1]
    dep = formula(x*a)
    off = formula(x*a*0)
  output y in [0, 1]
  rule 1: if a is lo then y = 0
  rule 2: if a is hi then y = 1
  rule 3: if a is dead then y = 1
  rule 4: if u is dep then y = 1
  rule 5: if u is off then y = 1
"""


def test_formula_terms_of_x_are_measured_others_are_sampled(tmp_path):
    p = write(tmp_path, FORMULAS)
    r = run(p)
    assert r.exit_code == 1
    assert lines(r) == [
        f"{p}:6:5: warning: set 'spare' of 'a' is used by no rule",
        # a formula of x alone is evaluated by the reference evaluator: exact bounds
        f"{p}:13:8: warning: rule 3 never fires: its strength stays below 1e-06 over the "
        f"ranges of its inputs (at most 0)",
        # one that reads another input: its rule evaluated on a grid over both inputs
        f"{p}:15:8: warning: rule 5 never fires: its strength stays below 1e-06 on a grid of "
        f"40401 points over its inputs (at most 0)",
    ]
    # 1 - x and x cover [0, 1] (at 0.5 exactly); lo, hi and spare are told apart
    # u is not checked for gaps nor similar sets (its sets depend on a, not x alone)
    assert not [m for m in msgs(FORMULAS) if "reaches" in m or "apart" in m]


def test_formula_gap_and_similar_sets():
    text = FORMULAS.replace("hi = formula(x)", "hi = formula(x*0.8)").replace(
        "spare = formula(4*x*(1 - x))", "spare = formula(1 - x*0.99)")
    got = msgs(text)
    # 1 - 0.99x falls under 0.5 after 0.505, 0.8x reaches it from 0.625
    assert got[0] == ("no set of 'a' reaches 0.5 on [0.505, 0.625] (the best membership falls "
                      "to 0.448)")
    # 1 - x and 1 - 0.99x: one peak, nearly one width
    assert got[1] == ("sets 'lo' and 'spare' of 'a' are hard to tell apart: overlap 1 (eq 18, "
                      "limit 0.8), distance 0.003 (eq 16, cutoff 0.1)")


INFINITE = """\
system s: tsk 0
  input x in [0, inf]
    lo = gauss(0, 4)
    hi = gauss(9, 3)
  output y in [0, 1]
  rule 1: if x is lo then y = 0
  rule 2: if x is hi then y = 1
"""


def test_an_infinite_range_is_linted_over_a_finite_window(tmp_path):
    import warnings

    p = write(tmp_path, INFINITE)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no inf - inf or NaN on the way
        r = run(p)
    assert r.exit_code == 1, r.output
    # the window is [0, 18]: the sets' centres 0 and 9 and one spread beyond
    assert lines(r) == [f"{p}:2:9: warning: no set of 'x' reaches 0.5 on [3.33, 6.5] "
                        f"(the best membership falls to 0.193)",
                        f"{p}:2:9: warning: no set of 'x' reaches 0.5 on [11.5, 18] "
                        f"(the best membership falls to 0.000123)"]


def _never(text):
    """The labels of the rules lint says never fire."""
    import re

    return [re.match(r"rule (\S+)", f.diagnostic.message).group(1)
            for f in lint_system(fzc.load_text(text, "s.fz")) if f.kind == "never_fires"]


NORMS = """\
system bn: tsk 0
  and: SYS
  input a, b in [0, 10]
    lo = ramp(6, 0)
    hi = ramp(4, 10)
    mid = 0.4*triangle(3, 5, 7)
  output y in [0, 1]
  rule 1: if a is lo then y = 0
  rule 2: if b is hi then y = 1
  block soft
    and: BLK
    rule 3: if a is mid and b is mid then y = 0.5
"""


def test_a_blocks_own_norm_decides_whether_its_rule_fires():
    """0.4 and 0.4 is 0.4 by min and 0 by bounded_difference (0.4 + 0.4 - 1): the rule
    is read with its block's norm, as the evaluator reads it."""
    fires = NORMS.replace("SYS", "bounded_difference").replace("BLK", "min")
    dead = NORMS.replace("SYS", "min").replace("BLK", "bounded_difference")
    assert _never(fires) == [] and _never(dead) == ["3"]
    ref = fzc.load_text(fires, "s.fz").compile(backend="reference")
    assert ref.firing([[5.0, 5.0]])[0, 2] == pytest.approx(0.4)


def test_a_disabled_input_and_a_threshold_count_alike_however_the_rule_reads_them():
    base = ("system s: tsk 0\n  input a in [0, 10]\n    lo = ramp(6, 0)\n    hi = ramp(4, 10)\n"
            "  input b in [0, 10]\n    enabled: no\n    lo = ramp(6, 0)\n    hi = ramp(4, 10)\n"
            "  output y in [0, 1]\n  rule 1: if a is lo then y = 0\n"
            "  rule 2: if a is hi then y = 1\n")
    assert _never(base + "  rule 3: if b is lo then y = 0.2\n"
                  "  rule 4: if b is hi and b is very hi then y = 0.2\n") == ["3", "4"]
    weak = ("system s: tsk 0\n  input a in [0, 10]\n    lo = ramp(6, 0)\n    hi = ramp(4, 10)\n"
            "  output y in [0, 1]\n  rule 1: if a is lo then y = 0\n"
            "  rule 2: if a is hi then y = 1\n  block weak\n    activation: threshold ge 0.5\n"
            "    rule 3: if a is lo then y = 0.5 with 0.3\n"
            "    rule 4: if a is lo and a is very lo then y = 0.5 with 0.3\n")
    assert _never(weak) == ["3", "4"]
    assert _never(weak.replace("with 0.3", "with 0.6")) == []


def test_sets_and_gaps_narrower_than_the_grid_are_seen():
    spot = ("system s: tsk 0\n  input a in [0, 10]\n    lo = ramp(6, 0)\n    hi = ramp(4, 10)\n"
            "    spot = rectangle(7.01, 7.04)\n  output y in [0, 1]\n"
            "  rule 1: if a is lo then y = 0\n  rule 2: if a is hi then y = 1\n"
            "  rule 3: if a is spot then y = 0.5\n")
    assert _never(spot) == []  # 1 at 7.02, between two of the grid's points
    gap = ("system s: tsk 0\n  input a in [0, 100]\n    lo = rectangle(0, 50.1)\n"
           "    hi = rectangle(50.3, 100)\n  output y in [0, 1]\n"
           "  rule 1: if a is lo then y = 0\n  rule 2: if a is hi then y = 1\n")
    (f,) = [f for f in lint_system(fzc.load_text(gap, "s.fz")) if f.kind == "gap"]
    assert "on [50.1, 50.3]" in f.diagnostic.message


def test_a_gap_far_from_zero_is_placed_with_enough_digits():
    text = ("system s: tsk 0\n  input p in [1000, 1001]\n    low = gauss(1000, 0.2)\n"
            "    high = gauss(1001, 0.2)\n  output y in [0, 1]\n"
            "  rule 1: if p is low then y = 0\n  rule 2: if p is high then y = 1\n")
    (f,) = [f for f in lint_system(fzc.load_text(text, "s.fz")) if f.kind == "gap"]
    assert "on [1000.17, 1000.83]" in f.diagnostic.message, f.diagnostic.message


def test_a_distance_just_under_the_cutoff_does_not_read_as_the_cutoff():
    from fzc.tune.lint import _beside

    assert _beside(0.09996, 0.1) == "0.09996" and _beside(0.1, 0.1) == "0.1"
    assert _beside(0.1 - 2e-17, 0.1) == "just under 0.1" and _beside(0.123456, 0.1) == "0.123"
