"""A learned solution written back as text: numbers, merged sets, labels, header."""

import re

import numpy as np
import pytest

import fzc
from fzc import FzError
from fzc.compile import ReferenceKernel
from fzc.diff import diff_files
from fzc.format import KEYWORDS, format_text
from fzc.params import apply
from fzc.parse import parse
from fzc.tune.labels import (SCALES, linguistic_names, variable_kind, word_positions)
from fzc.tune.writeback import (HEADER_BEGIN, HEADER_END, header_block, solution_system,
                                split_header, write_solution)

from conftest import RULES

HEADER = {"algorithm": "mgapso", "seed": "7", "phase": "coordinate",
          "objectives": "f5 = 12.5, f6 = 0.031"}


def load(name):
    return fzc.load(RULES / name)


def random_solution(m, system, rng, merged=()):
    """Values inside the bounds for every tunable parameter, merged groups made equal."""
    values = {}
    for p in m.parameters(system):
        if p.tunable:
            values[p.name] = float(rng.uniform(*p.bounds))
    for group in merged:
        (o0, t0) = group[0]
        for o, t in group[1:]:
            for k in list(values):
                if k.startswith(f"{system}.{o}.{t}."):
                    values[k] = values[k.replace(f".{o}.{t}.", f".{o0}.{t0}.")]
    return values


def term_names(text, system, owner):
    s = parse(text).system(system)
    for d in s.body:
        if getattr(d, "name", None) == owner or owner in getattr(d, "names", ()):
            return [t.name for t in d.terms]
    raise KeyError(owner)


def same_outputs(old_module, system, values, merged, new_text, rng, low, high, n=200):
    """The new text evaluates like the IR-level substitution (reference evaluator)."""
    expected = ReferenceKernel(apply(old_module.system(system), {
        k: v for k, v in values.items() if k.startswith(system + ".")}))
    got = fzc.load_text(new_text, "new.fz").compile(system, backend="reference")
    assert got.inputs == expected.inputs
    X = rng.uniform(low, high, size=(n, len(got.inputs)))
    a, b = expected.batch(X), got.batch(X)
    np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)
    # and the IR-level solution (merged sets dropped, references renamed) is what it parses to
    ir_sol = solution_system(old_module, system, values, merged)
    assert parse(new_text).system(system) == ir_sol
    np.testing.assert_allclose(ReferenceKernel(ir_sol).batch(X), a, rtol=1e-12, atol=1e-12)


# ------------------------------------------------------------------ numbers only


@pytest.mark.parametrize("name,system", [("flc2.fz", "flc2"), ("flc1_avoid.fz", "avoid"),
                                         ("flc1_select.fz", "select")])
def test_numbers_only_write_back_is_the_splice(name, system):
    m = load(name)
    values = random_solution(m, system, np.random.default_rng(1))
    new = write_solution(m, system, values, [], None)
    assert new == m.write_back(values)
    old_lines, new_lines = m.text.splitlines(), new.splitlines()
    assert len(old_lines) == len(new_lines)
    number = re.compile(r"(?:[-+]\s*)?\d+(?:\.\d*)?(?:e[-+]?\d+)?")
    for a, b in zip(old_lines, new_lines):
        if a != b:  # a changed line differs only in its numbers
            assert number.sub("N", a) == number.sub("N", b)
    # with a header: the header, a blank line, then the same text
    with_header = write_solution(m, system, values, [], HEADER)
    assert with_header == header_block({**HEADER, "source": m.path}) + "\n" + new


# ------------------------------------------------------------------ merging in flc2

FLC2_MERGED = [[("D1", "r1"), ("D1", "r5")], [("D1", "r9"), ("D1", "r10")]]


def test_flc2_merge_keeps_one_set_per_group_and_renames_by_centre():
    m = load("flc2.fz")
    rng = np.random.default_rng(2)
    values = random_solution(m, "flc2", rng, FLC2_MERGED)
    new = write_solution(m, "flc2", values, FLC2_MERGED, HEADER)
    s = parse(new).system("flc2")
    d1 = next(d for d in s.input_decls if d.names == ("D1",))
    assert len(d1.terms) == 8
    # labels follow the centres: sorted by centre, the words run along the scale
    scale = SCALES["distance"]
    by_centre = sorted(d1.terms, key=lambda t: (t.args[0].value, t.args[1].value))
    idx = [scale.index(re.sub(r"_\d+$", "", t.name)) for t in by_centre]
    assert idx == sorted(idx)
    assert all(t.name in scale or re.fullmatch(r"[a-z_]+_\d+", t.name) for t in d1.terms)
    # the merged groups: rules 1 and 5 name one set, rules 9 and 10 another
    conds = {r.label: r.condition.operands[0].term for r in s.body if hasattr(r, "condition")}
    assert conds["1"] == conds["5"] and conds["9"] == conds["10"]
    assert len(set(conds.values())) == 8
    # the kept set is the first of its group, in its place, with the group's values
    names = [t.name for t in d1.terms]
    assert names[0] == conds["1"] and conds["9"] == names[7]
    # the other inputs are untouched (only owners with a merge are renamed)
    for owner in ("Dn", "v1", "vn", "dD"):
        assert term_names(new, "flc2", owner) == [f"r{i}" for i in range(1, 11)]
    # nothing else moved: the comments are all there, in order
    assert [l for l in m.text.splitlines() if l.lstrip().startswith("#")] == [
        l for l in new.split(HEADER_END + "\n\n", 1)[1].splitlines() if l.lstrip().startswith("#")]
    assert "    D1.*.center, Dn.*.center" in new  # glob patterns stay as they are
    same_outputs(m, "flc2", values, FLC2_MERGED, new, rng, [0, 0, 0.5, 0.5, -500],
                 [500, 500, 1.5, 1.5, 0])


def test_flc2_merge_of_equal_sets_reads_as_renames_in_fzc_diff():
    m = load("flc2.fz")  # D1.r1 and D1.r5 are both gauss(50, 90) already
    new = write_solution(m, "flc2", {}, [[("D1", "r1"), ("D1", "r5")]], HEADER)
    changes = diff_files(parse(m.text), parse(new))
    renamed = {c.old: c.new for c in changes if c.action == "renamed"}
    assert set(renamed) == {f"D1.r{i}" for i in (1, 2, 3, 4, 6, 7, 8, 9, 10)}
    # r5 reads as merged into the kept set; rule 5, which now names it, is no change
    (merged,) = [c for c in changes if c.action == "merged"]
    assert merged.what == "D1.r5" and merged.new == renamed["D1.r1"]
    assert not [c for c in changes if c.action == "removed" or c.kind == "rule"]
    assert {c.kind for c in changes} == {"term"}


def test_formatted_input_stays_formatted_and_checks():
    for name, system, merged in [("flc2.fz", "flc2", FLC2_MERGED),
                                 ("flc1_avoid.fz", "avoid", [[("dist", "r5a"), ("dist", "r5b")]])]:
        m = load(name)
        assert format_text(m.text) == m.text
        values = random_solution(m, system, np.random.default_rng(3), merged)
        new = write_solution(m, system, values, merged, HEADER)
        assert format_text(new) == new
        back = fzc.load_text(new, name)  # parses and checks (errors raise)
        assert not [w for w in back.warnings if "unused" in str(w)]


def test_relabel_all_and_none():
    m = load("flc2.fz")
    values = random_solution(m, "flc2", np.random.default_rng(4), FLC2_MERGED)
    every = write_solution(m, "flc2", values, FLC2_MERGED, HEADER, relabel="all")
    for owner, kind in [("Dn", "distance"), ("v1", "speed"), ("dD", "negative")]:
        names = term_names(every, "flc2", owner)
        assert all(re.sub(r"_\d+$", "", n) in SCALES[kind] for n in names), names
    # groups may hold anything with .owner and .term (fzc.tune.interpret's SetRef)
    from collections import namedtuple
    Ref = namedtuple("Ref", "term owner")  # not in (owner, term) order: read by name
    refs = [[Ref(t, o) for o, t in g] for g in FLC2_MERGED]
    assert write_solution(m, "flc2", values, refs, HEADER) == write_solution(
        m, "flc2", values, FLC2_MERGED, HEADER)
    none = write_solution(m, "flc2", values, FLC2_MERGED, HEADER, relabel="none")
    assert term_names(none, "flc2", "D1") == ["r1", "r2", "r3", "r4", "r6", "r7", "r8", "r9"]
    assert "rule 10: if D1 is r9 and Dn is r10" in none
    select = write_solution(load("flc1_select.fz"), "select", {}, [], None, relabel="all")
    assert term_names(select, "select", "theta_tgt") == ["right", "zero", "left"]
    with pytest.raises(FzError, match="relabel"):
        write_solution(m, "flc2", values, FLC2_MERGED, HEADER, relabel="some")


# ------------------------------------------------------------------ shared domain, blocks, mirror


def test_avoid_merge_in_shared_domain_reaches_both_blocks_and_the_mirror():
    m = load("flc1_avoid.fz")
    merged = [[("dist", "r5a"), ("dist", "r5b"), ("dist", "f8a"), ("dist", "f9c")],
              [("dist", "r3a"), ("dist", "r3b")]]
    rng = np.random.default_rng(5)
    values = random_solution(m, "avoid", rng, merged)
    new = write_solution(m, "avoid", values, merged, HEADER)
    for gone in ("r5b", "f8a", "f9c", "r3b"):
        assert not re.search(rf"\b{gone}\b", new.split(HEADER_END)[1]), gone
    s = parse(new).system("avoid")
    assert len(s.domains[0].terms) == 26
    right, front = s.blocks[0], s.blocks[1]
    a = right.rules[4].condition.operands  # rule 5: x1 is r5a and x2 is r5b
    assert a[0].term == a[1].term
    assert front.rules[2].condition.operands[0].term == a[0].term  # rule 8: f8a
    assert front.rules[3].condition.operands[2].term == a[0].term  # rule 9: f9c
    # the mirror (rules 11-15) reads the block's text: it evaluates like the solution
    same_outputs(m, "avoid", values, merged, new, rng, 0, 80)
    assert "block left = mirror right(x1 = L7, x2 = L6, x3 = L5), negate theta" in new


MIRROR = """\
system m: tsk 0
  input R in [0, 10] m
    near = gauss(0, 3)
    far = gauss(10, 3)
    mid = gauss(0, 3)
  input L in [0, 10] m
    near = gauss(0, 3)
    far = gauss(10, 3)
    mid = gauss(0, 3)
  output y in [-1, 1]
  block right(x = R)
    rule 1: if x is near then y = 1
    rule 2: if x is mid then y = 0.5
    rule 3: if x is far then y = 0
  block left = mirror right(x = L), negate y
  tune
    R.*.center, L.*.center in range
"""


def test_mirror_onto_inputs_with_their_own_sets():
    m = fzc.load_text(MIRROR, "mirror.fz")
    for relabel in ("merged", "none"):
        with pytest.raises(FzError, match="mirrors 'right' from R onto L"):
            write_solution(m, "m", {}, [[("R", "near"), ("R", "mid")]], None, relabel=relabel)
    both = [[("R", "near"), ("R", "mid")], [("L", "near"), ("L", "mid")]]
    new = write_solution(m, "m", {}, both, None)
    assert term_names(new, "m", "R") == term_names(new, "m", "L") == ["very_near", "very_far"]
    same_outputs(m, "m", {}, both, new, np.random.default_rng(6), 0, 10)


def test_a_run_whose_merges_a_mirror_cannot_say_is_written_all_the_same():
    """fzc tune writes what it can instead of losing the run: the merges with the
    old names, else no merges (the merged sets' values are equal: same outputs)."""
    from types import SimpleNamespace as NS

    from fzc.tune.run import solution_text

    def groups(*gs):
        return NS(groups=lambda L: [[NS(owner=o, term=t) for o, t in g] for g in gs])

    m = fzc.load_text(MIRROR, "mirror.fz")
    notes: list = []
    text = solution_text(NS(module=m, system="m", values=lambda x: {}), None, [0],
                         groups([("R", "near"), ("R", "mid")]), {"tuned by": "test"}, notes)
    assert term_names(text, "m", "R") == ["near", "far", "mid"]  # unmerged
    assert "# merges: the sets are written unmerged" in text and "from R onto L" in text
    assert len(notes) == 1 and notes[0].startswith("the sets are written unmerged")
    same_outputs(m, "m", {}, [], text, np.random.default_rng(7), 0, 10)
    # both sides merged alike but named apart by their centres: merged, old names
    shifted = MIRROR.replace("  input L in [0, 10] m\n    near = gauss(0, 3)\n    far = gauss(10, 3)"
                             "\n    mid = gauss(0, 3)", "  input L in [0, 10] m\n    near = gauss(4, 3)"
                             "\n    far = gauss(10, 3)\n    mid = gauss(4, 3)")
    m2 = fzc.load_text(shifted, "mirror.fz")
    both = [[("R", "near"), ("R", "mid")], [("L", "near"), ("L", "mid")]]
    notes = []
    text = solution_text(NS(module=m2, system="m", values=lambda x: {}), None, [0],
                         groups(*both), {"tuned by": "test"}, notes)
    assert term_names(text, "m", "R") == term_names(text, "m", "L") == ["near", "far"]
    assert "# merges: the merged sets keep their old names" in text and len(notes) == 1
    X = np.random.default_rng(8).uniform(0, 10, size=(200, 2))
    np.testing.assert_allclose(fzc.load_text(text, "new.fz").compile("m").batch(X),
                               m2.compile("m").batch(X), rtol=1e-12, atol=1e-12)


# ------------------------------------------------------------------ conditions, hedges, tune lines

SMALL = """\
# a small system with named conditions, hedges and a derived input
system s: tsk 0
  input a in [0, 10] m "distance"
    p = gauss(1, 2)  # the first
    # about q
    q = gauss(1, 2)  # the second
    r = gauss(9, 2)
  let d in [-10, 10] = a - 5 "a - 5"
    lo = gauss(-5, 3)
    hi = gauss(5, 3)
  let C = a is very q or not a is p
  output y in [0, 1]
  rule 1: if C then y = 0.2
  rule 2: if a is somewhat `q` and d is hi then y = 0.8
  rule 3: if a is not very r then y = 0.5
  tune
    a.*.center in range
    a.*.width in [1, 5]
    a.q.center in [0, 5]  # only q
    a.q.width, a.r.width in [0.5, 6]
    a.p*.center, rule.*.y
    a.*r*.width in [1, 5]
    d.*.center in range
"""


def test_named_conditions_hedges_and_tune_lines():
    m = fzc.load_text(SMALL, "small.fz")
    merged = [[("a", "q"), ("a", "p")]]  # the kept set is the first in source order: p
    new = write_solution(m, "s", {}, merged, None)
    assert term_names(new, "s", "a") == ["near", "far"]
    assert term_names(new, "s", "d") == ["lo", "hi"]  # no merge there
    assert "let C = a is very near or not a is near" in new
    assert "rule 2: if a is somewhat near and d is hi then y = 0.8" in new
    assert "rule 3: if a is not very far then y = 0.5" in new
    # comments: q's line goes with its trailing comment; own-line comments stay
    assert "    near = gauss(1, 2)  # the first\n    # about q\n    far =" in new
    assert "# the second" not in new and "# only q" not in new
    # tune lines: globs stay, names follow the renames, a line naming only q goes
    tune = new[new.index("  tune\n"):]
    assert tune == ("  tune\n"
                    "    a.*.center in range\n"
                    "    a.*.width in [1, 5]\n"
                    "    a.far.width in [0.5, 6]\n"
                    "    a.near.center, rule.*.y\n"
                    "    a.far.width in [1, 5]\n"
                    "    d.*.center in range\n")
    # the parameters keep their bounds under the new names
    old = {p.local: p.bounds for p in m.parameters()}
    new_params = {p.local: p.bounds for p in fzc.load_text(new).parameters()}
    assert new_params == {k.replace(".p.", ".near.").replace(".r.", ".far."): v
                          for k, v in old.items() if ".q." not in k}
    same_outputs(m, "s", {}, merged, new, np.random.default_rng(8), [0], [10])


def test_merged_sets_must_be_equal_and_belong_to_one_owner():
    m = load("flc2.fz")
    with pytest.raises(FzError, match="differ"):
        write_solution(m, "flc2", {}, [[("D1", "r1"), ("D1", "r2")]], None)
    with pytest.raises(FzError, match="different owners"):
        write_solution(m, "flc2", {}, [[("D1", "r1"), ("Dn", "r1")]], None)
    with pytest.raises(FzError, match="no set 'r11'"):
        write_solution(m, "flc2", {}, [[("D1", "r1"), ("D1", "r11")]], None)
    with pytest.raises(FzError, match="no input or domain 'alpha1'"):
        write_solution(m, "flc2", {}, [[("alpha1", "r1"), ("alpha1", "r2")]], None)
    with pytest.raises(FzError, match="no parameter"):
        write_solution(m, "flc2", {"flc2.D1.r99.center": 1.0}, [], None)


# ------------------------------------------------------------------ header


def test_header_is_deterministic_replaced_and_relative():
    m = load("flc2.fz")
    values = random_solution(m, "flc2", np.random.default_rng(9), FLC2_MERGED)
    h = {**HEADER, "source": "/home/someone/work/rules/flc2.fz"}
    a = write_solution(m, "flc2", values, FLC2_MERGED, h)
    b = write_solution(m, "flc2", dict(reversed(list(values.items()))), FLC2_MERGED, h)
    assert a == b  # same inputs, byte-identical
    # ... whatever the order of the groups and of the sets in them
    shuffled = [list(reversed(g)) for g in reversed(FLC2_MERGED)]
    assert write_solution(m, "flc2", values, shuffled, h) == a
    head = a[:a.index(HEADER_END)]
    assert a.startswith(HEADER_BEGIN + "\n# algorithm: mgapso\n# seed: 7\n# phase: coordinate\n"
                        "# objectives: f5 = 12.5, f6 = 0.031\n# source: flc2.fz\n"
                        f"# fzc: {fzc.__version__}\n# sets D1: ")
    assert "/home" not in a and "r9 + r10" in head and "r1 + r5" in head
    # re-tuning the tuned file replaces the header instead of stacking another
    tuned = fzc.load_text(a, "flc2.fz")
    again = write_solution(tuned, "flc2", {}, [], {**HEADER, "seed": "8"})
    assert again.count(HEADER_BEGIN) == 1 and again.count(HEADER_END) == 1
    assert "# seed: 8\n" in again and "# sets D1" not in again
    assert again[split_header(again):] == a[split_header(a):]
    assert write_solution(tuned, "flc2", {}, [], None) == a  # no header given: kept as it is
    assert format_text(again) == again


def test_a_crlf_file_is_written_back_with_crlf_throughout():
    m = load("flc2.fz")
    crlf = fzc.load_text(m.text.replace("\n", "\r\n"), "flc2.fz")
    values = random_solution(m, "flc2", np.random.default_rng(9), FLC2_MERGED)
    a = write_solution(crlf, "flc2", values, FLC2_MERGED, HEADER)
    assert a.count("\n") == a.count("\r\n") and a.startswith(HEADER_BEGIN + "\r\n")
    assert a.replace("\r\n", "\n") == write_solution(m, "flc2", values, FLC2_MERGED, HEADER)
    again = write_solution(fzc.load_text(a, "flc2.fz"), "flc2", {}, [], HEADER)
    assert again.count(HEADER_BEGIN) == 1  # its header is found and replaced, not stacked
    assert again[split_header(again):] == a[split_header(a):] and "\r\n\r\nsystem" in again


def test_split_header_only_takes_a_whole_header():
    h = header_block({"algorithm": "pso"})
    assert split_header(h + "\n\nsystem s: tsk 0\n") == len(h) + 2
    assert split_header("# plain comment\nsystem s: tsk 0\n") == 0
    assert split_header(HEADER_BEGIN + "\n# algorithm: pso\nsystem s: tsk 0\n") == 0
    assert header_block({"objectives": "f1 = 1\nf2 = 2"}).count("\n") == 4  # one line each


# ------------------------------------------------------------------ labels


def test_variable_kinds():
    assert variable_kind("m", "distance", 0, 500) == "distance"
    assert variable_kind("m/s", None, 0.5, 1.5) == "speed"
    assert variable_kind("deg/s", None, 0, 90) == "speed"
    assert variable_kind("s", None, 0, 60) == "time"
    assert variable_kind("deg", None, 0, 180) == "size"
    assert variable_kind("deg", "heading change, counter-clockwise positive", -90, 90) == "bearing"
    assert variable_kind(None, "bearing / pi, counter-clockwise positive", -1, 1) == "bearing"
    assert variable_kind("m", "D1 - Dn", -500, 0) == "negative"
    assert variable_kind(None, None, -1, 1) == "signed"
    assert variable_kind("%", None, 0, 100) == "level"


def test_linguistic_names_examples():
    L = linguistic_names
    assert L([0, 125, 250, 375, 500], 0, 500, "distance") == [
        "very_near", "near", "middle", "far", "very_far"]
    assert L([400, 100], 0, 500, "distance") == ["far", "near"]
    assert L([0.5, 1.5, 1.0], 0.5, 1.5, "speed") == ["very_slow", "very_fast", "medium"]
    assert L([-0.5, 0, 0.5], -1, 1, "bearing") == ["right", "zero", "left"]
    assert L([-60, 0, 60], -90, 90, "signed") == ["negative", "zero", "positive"]
    # nearly equal centres share a word, numbered by width then order
    assert L([0, 0, 0.1], 0, 80, "distance", widths=[30, 20, 20]) == [
        "very_near_2", "very_near_1", "very_near_3"]
    assert word_positions("signed", -90, 30)[3] == 0


@pytest.mark.parametrize("kind", sorted(SCALES))
def test_linguistic_names_are_ordered_unique_and_valid(kind):
    rng = np.random.default_rng(abs(hash(kind)) % 1000)
    lo, hi = {"bearing": (-1, 1), "signed": (-5, 10), "negative": (-500, 0)}.get(kind, (0, 80))
    scale = SCALES[kind]
    for n in (1, 2, 3, 5, 7, 9, 30):
        c = rng.uniform(lo, hi, n)
        names = linguistic_names(c, lo, hi, kind, widths=rng.uniform(1, 5, n))
        assert len(set(names)) == n
        assert all(re.fullmatch(r"[a-z_]+(_\d+)?", x) and x not in KEYWORDS for x in names)
        words = [scale.index(re.sub(r"_\d+$", "", names[i])) for i in np.argsort(c, kind="stable")]
        assert words == sorted(words)
        assert linguistic_names(list(c), lo, hi, kind) == linguistic_names(list(c), lo, hi, kind)


# ------------------------------------------------------------------ the documentation's example


def test_the_documented_example_is_what_write_solution_writes():
    from conftest import ROOT

    doc = (ROOT / "docs" / "learned-rules.md").read_text()
    before, after = re.findall(r"```fz\n(.*?)```", doc, re.S)[:2]
    call = re.findall(r"```python\n(.*?)```", doc, re.S)[0]
    assert 'fzc.load("pace.fz")' in call
    scope = {"fzc": fzc}
    exec(call.replace('fzc.load("pace.fz")', "fzc.load_text(BEFORE, 'pace.fz')"),
         {**scope, "BEFORE": before}, scope)
    assert scope["text"] == after.replace("# fzc: 0.1.0", f"# fzc: {fzc.__version__}")
    assert format_text(after) == after and format_text(before) == before
