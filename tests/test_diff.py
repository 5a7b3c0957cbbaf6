"""The semantic diff: meaning, not text; renames told apart from edits."""

import dataclasses
import random
import re
import shlex
import shutil
import subprocess
import sys

import pytest
from hypothesis import given, settings, strategies as st

import numpy as np

import fzc
from fzc import ir
from fzc.diff import Change, diff_files
from fzc.diff_output import git_driver, main_diff, render
from fzc.format import format_file
from fzc.params import apply, rule_labels, slots
from fzc.parse import parse
from fzc.splice import format_number
from fzc.tune.writeback import write_solution

import strategies
from conftest import GOLDEN, RULES

BASE = """\
# a test
system flc2: tsk 0
  and: product   # the paper
  defuzzify: weighted_average

  domain dist in [0, 80] m "lidar"
    near = gauss(5, 10)
    far = gauss(60, -20.5e1)

  input D1 in [0, 500] m   "distance of the closest robot"
    reaching    = gauss(10, 60)
    middle_near = gauss(120, 60)
  input L1, L2, `input`: dist "sectors"
  let dL1 in [-500, 80] m = L1 - D1 "diff"
    z_d = sigmoid(0, -2)
  let C1 = (L1 is near and dL1 is z_d) or `input` is not very far
  output alpha1 in [0.5, 1.5] "speed factor"
    default: nan
  output b: avoid | seek

  rule 1: if D1 is reaching and not C1 then alpha1 = 0.8635
  rule 2: if D1 is middle_near
          and L1 is far then alpha1 = -0.1 + 0.2*L1 - L2
            + 3e-2 * D1 with 0.5
  block right(x1 = L1, x2 = L2)
    rule 3: if x1 is near then alpha1 = 1
  block left = mirror right(x1 = L2, x2 = L1), negate alpha1
  expect D1=40, L1=3, L2=4, input=-5 -> alpha1 ~ 0.86 +- 0.01, b is seek, alpha1 in [0, 1]
  tune
    D1.*.center in range
    dist.*.width in [2%, 60%] of range
    rule.*.alpha1 in [0, 2]
    fix dist.near.*
"""

# BASE by hand: other spacing, comments, number spellings (60 / 60.0 / 6e1),
# settings and expect values in another order, redundant parentheses in the
# left fold, linear terms reordered.
REFORMATTED = """\
system flc2 : tsk 0      # reformatted
  defuzzify:   weighted_average
  and:product
  domain dist in [ 0.0 , 8e1 ] m "lidar"
    near=gauss(5.0,1e1)   # near
    far = gauss( 6e1 , -205 )
  input D1 in [0, 5e2] m "distance of the closest robot"
    reaching = gauss(10.0, 60)
    middle_near = gauss(120, 60.000)
  input L1, L2, `input` : dist "sectors"
  let dL1 in [-500, 80] m = (L1 - D1) "diff"
    z_d = sigmoid(0, -2.0)
  let C1 = ((L1 is near) and dL1 is z_d) or `input` is not very far
  output alpha1 in [.5, 1.50] "speed factor"
    default: nan


  rule 1: if (D1 is reaching and not C1) then alpha1 = 0.8635
  output b: avoid | seek
  rule 2: if D1 is middle_near and L1 is far
     then alpha1 = - L2 + 0.2*L1 - 0.1 + 0.03 * D1 with 0.50
  block right(x1 = L1, x2 = L2)
    rule 3: if x1 is near then alpha1 = 1.0
  block left = mirror right(x2 = L1, x1 = L2), negate alpha1
  expect L1=3, D1=4e1, input=-5, L2=4 -> b is seek, alpha1 ~ 0.86 +- 1e-2, alpha1 in [0, 1]
  tune
    D1.*.center in range
    dist.*.width in [2.0%, 6e1%] of range
    rule.*.alpha1 in [0, 2]
    fix dist.near.*
"""


def _random_solution(m, system, rng, merged=()):
    """Values inside the bounds for every tunable parameter, merged groups made equal."""
    values = {p.name: float(rng.uniform(*p.bounds)) for p in m.parameters(system) if p.tunable}
    for (o0, t0), *rest in merged:
        for o, t in rest:
            for k in list(values):
                if k.startswith(f"{system}.{o}.{t}."):
                    values[k] = values[k.replace(f".{o}.{t}.", f".{o0}.{t0}.")]
    return values


def diff(a_text, b_text):
    return diff_files(parse(a_text), parse(b_text))


def rows(a_text, b_text):
    """The changes as (kind, what, old, new, action) tuples, for short asserts."""
    return [(c.kind, c.what, c.old, c.new, c.action) for c in diff(a_text, b_text)]


def edit(*pairs, text=BASE):
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new)
    return text


# ---------------------------------------------------------------- no change


def test_same_file_has_no_change():
    assert diff(BASE, BASE) == []


def test_reformatting_alone_is_no_change():
    assert diff(BASE, REFORMATTED) == []
    assert diff(REFORMATTED, BASE) == []


@pytest.mark.parametrize("path", sorted(RULES.glob("*.fz")) + sorted(
    (GOLDEN / "parse").glob("*.fz")), ids=lambda p: p.name)
def test_real_files_equal_themselves(path):
    text = path.read_text()
    assert diff(text, text) == []
    # comments gone and every line's trailing blanks changed: still the same meaning
    stripped = "\n".join(l.split("#")[0].rstrip() + "  " for l in text.splitlines()) + "\n"
    assert diff(text, stripped) == []


def test_left_fold_parentheses_are_layout_but_right_nesting_is_not():
    a = edit(("if x1 is near then", "if x1 is near and x2 is far and x1 is far then"))
    same = edit(("if x1 is near then", "if (x1 is near and x2 is far) and x1 is far then"))
    other = edit(("if x1 is near then", "if x1 is near and (x2 is far and x1 is far) then"))
    assert diff(a, same) == []
    assert [r[:2] + r[4:] for r in rows(a, other)] == [("rule", "3", "changed")]


# ---------------------------------------------------------------- parameters


def test_one_parameter_change_is_reported_exactly():
    b = edit(("reaching    = gauss(10, 60)", "reaching    = gauss(12, 60)"))
    assert diff(BASE, b) == [
        Change("flc2", "parameter", "D1.reaching.center", "10", "12", "changed")]


def test_consequent_and_weight_values_are_parameter_changes():
    b = edit(("alpha1 = 0.8635", "alpha1 = 0.9"), ("3e-2 * D1 with 0.5", "0.25 * D1 with 0.75"))
    assert rows(BASE, b) == [
        ("parameter", "rule.1.alpha1", "0.8635", "0.9", "changed"),
        ("parameter", "rule.2.alpha1.D1", "0.03", "0.25", "changed"),
        ("parameter", "rule.2.weight", "0.5", "0.75", "changed"),
    ]


def test_number_printing_uses_format_number():
    b = edit(("far = gauss(60, -20.5e1)", "far = gauss(60, -1e-07)"))
    assert rows(BASE, b) == [("parameter", "dist.far.width", "-205", "-1e-7", "changed")]


@pytest.mark.parametrize("path", sorted(RULES.glob("*.fz")), ids=lambda p: p.name)
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_applied_parameter_values_are_exactly_the_reported_changes(path, data):
    f = parse(path.read_text())
    s = f.systems[0]
    names = [x.name for x in slots(s)]
    picked = data.draw(st.lists(st.sampled_from(names), max_size=6, unique=True))
    values = {n: data.draw(st.floats(-1e3, 1e3, allow_nan=False)) for n in picked}
    b = ir.File((apply(s, values),) + f.systems[1:])
    old = {x.name: x.num.value for x in slots(s)}
    want = {(n, format_number(old[n]), format_number(v)) for n, v in values.items()
            if v != old[n]}
    got = diff_files(f, b)
    assert all(c.kind == "parameter" and c.action == "changed" for c in got)
    assert {(c.what, c.old, c.new) for c in got} == want
    assert len(got) == len(want)


# ---------------------------------------------------------------- terms


def test_term_rename_is_a_rename_and_rules_using_it_are_unchanged():
    b = edit(("reaching    = gauss", "close = gauss"), ("D1 is reaching", "D1 is close"))
    assert rows(BASE, b) == [("term", "D1.close", "D1.reaching", "D1.close", "renamed")]


def test_domain_term_rename_follows_inputs_aliases_conditions_and_tune():
    b = edit(("    near = gauss", "    close = gauss"), ("L1 is near", "L1 is close"),
             ("x1 is near", "x1 is close"), ("fix dist.near.*", "fix dist.close.*"))
    assert rows(BASE, b) == [("term", "dist.close", "dist.near", "dist.close", "renamed")]


def test_term_renamed_and_edited_pairs_through_its_rule():
    b = edit(("reaching    = gauss(10, 60)", "close = gauss(11, 60)"),
             ("D1 is reaching", "D1 is close"))
    assert rows(BASE, b) == [("term", "D1.close", "D1.reaching", "D1.close", "renamed"),
                             ("parameter", "D1.close.center", "10", "11", "changed")]


def test_term_renamed_and_edited_with_its_rule_edited_too_is_removed_and_added():
    b = edit(("reaching    = gauss(10, 60)", "close = gauss(11, 60)"),
             ("D1 is reaching", "D1 is very close"))  # the rule no longer lines up
    got = rows(BASE, b)
    assert got[0] == ("term", "D1.close", None, "gauss(11, 60)", "added")
    assert got[1][:2] == ("rule", "1") and got[1][4] == "changed"
    assert got[-1] == ("term", "D1.reaching", "gauss(10, 60)", None, "removed")


def test_term_kind_change_and_added_removed_terms():
    b = edit(("middle_near = gauss(120, 60)", "middle_near = trimf(60, 120, 180)"),
             ("    z_d = sigmoid(0, -2)\n", "    z_d = sigmoid(0, -2)\n    z_p = sigmoid(0, 2)\n"))
    assert rows(BASE, b) == [
        ("term", "D1.middle_near", "gauss(120, 60)", "trimf(60, 120, 180)", "changed"),
        ("term", "dL1.z_p", None, "sigmoid(0, 2)", "added"),
    ]
    assert rows(b, BASE)[1] == ("term", "dL1.z_p", "sigmoid(0, 2)", None, "removed")


def test_output_and_condition_renames_follow_rules_expect_and_tune():
    b = BASE.replace("alpha1", "a1").replace("C1", "Cfront")
    assert rows(BASE, b) == [("variable", "Cfront", "C1", "Cfront", "renamed"),
                             ("variable", "a1", "alpha1", "a1", "renamed")]


def test_variable_renamed_with_its_terms():
    b = BASE.replace("D1", "Dc").replace("reaching", "close")
    assert rows(BASE, b) == [("variable", "Dc", "D1", "Dc", "renamed"),
                             ("term", "Dc.close", "Dc.reaching", "Dc.close", "renamed")]


def test_class_label_rename_follows_expect():
    b = edit(("avoid | seek", "avoid | pursue"), ("b is seek", "b is pursue"))
    assert rows(BASE, b) == [("term", "b.pursue", "b.seek", "b.pursue", "renamed")]
    c = edit(("avoid | seek", "avoid | seek | wait"))
    assert rows(BASE, c) == [
        ("variable", "b.classes", "avoid | seek", "avoid | seek | wait", "changed")]
    d = edit(("avoid | seek", "seek | avoid"))  # reordered: label indices change
    assert rows(BASE, d) == [
        ("variable", "b.classes", "avoid | seek", "seek | avoid", "changed")]


# ---------------------------------------------------------------- terms paired through rules

SMALL = """\
system s: tsk 0
  input x in [0, 10] m
    a = gauss(1, 1)
    b = gauss(5, 1)
    c = gauss(9, 1)
  input y in [0, 10]
    lo = gauss(0, 2)
    hi = gauss(10, 2)
  output z in [0, 1]
  rule 1: if x is a and y is lo then z = 0
  rule 2: if x is a and y is hi then z = 0.2
  rule 3: if x is b and y is lo then z = 0.5
  rule 4: if x is c and y is hi then z = 1
"""


def small(*pairs):
    return edit(*pairs, text=SMALL)


def test_renamed_and_retuned_set_pairs_through_all_its_rules():
    b = small(("a = gauss(1, 1)", "near = gauss(1.5, 0.8)"), ("x is a", "x is near"))
    assert rows(SMALL, b) == [
        ("term", "x.near", "x.a", "x.near", "renamed"),
        ("parameter", "x.near.center", "1", "1.5", "changed"),
        ("parameter", "x.near.width", "1", "0.8", "changed"),
    ]
    assert render(diff(SMALL, b), "a", "b").splitlines()[3:] == [
        "  renamed term x.a -> x.near, center 1 -> 1.5, width 1 -> 0.8"]


def test_split_references_without_a_majority_are_removed_and_added():
    b = small(("a = gauss(1, 1)", "p = gauss(2, 1)\n    q = gauss(1.5, 1)"),
              ("rule 1: if x is a", "rule 1: if x is p"),
              ("rule 2: if x is a", "rule 2: if x is q"))
    assert rows(SMALL, b) == [
        ("term", "x.p", None, "gauss(2, 1)", "added"),
        ("term", "x.q", None, "gauss(1.5, 1)", "added"),
        ("rule", "1", "if x is a and y is lo then z = 0", "if x is p and y is lo then z = 0",
         "changed"),
        ("rule", "2", "if x is a and y is hi then z = 0.2", "if x is q and y is hi then z = 0.2",
         "changed"),
        ("term", "x.a", "gauss(1, 1)", None, "removed"),
    ]


def test_split_references_follow_the_majority():
    three = SMALL + "  rule 5: if x is a and y is hi then z = 0.3\n"
    b = edit(("a = gauss(1, 1)", "p = gauss(2, 1)\n    q = gauss(1.5, 1)"),
             ("rule 1: if x is a", "rule 1: if x is p"), ("rule 2: if x is a", "rule 2: if x is q"),
             ("rule 5: if x is a", "rule 5: if x is p"), text=three)
    assert rows(three, b) == [
        ("term", "x.p", "x.a", "x.p", "renamed"),
        ("parameter", "x.p.center", "1", "2", "changed"),
        ("term", "x.q", None, "gauss(1.5, 1)", "added"),
        ("rule", "2", "if x is a and y is hi then z = 0.2", "if x is q and y is hi then z = 0.2",
         "changed"),
    ]  # rules 1 and 5 name the renamed set: unchanged


def test_set_merged_into_a_kept_set_of_the_same_name():
    b = small(("    b = gauss(5, 1)\n", ""), ("c = gauss(9, 1)", "c = gauss(8, 1.5)"),
              ("x is b", "x is c"))
    assert rows(SMALL, b) == [
        ("parameter", "x.c.center", "9", "8", "changed"),
        ("parameter", "x.c.width", "1", "1.5", "changed"),
        ("term", "x.b", "x.b", "x.c", "merged"),
    ]  # rule 3 now names c: reported by the merge, not as a changed rule
    assert render(diff(SMALL, b), "a", "b").splitlines()[3:] == [
        "  changed parameter x.c.center: 9 -> 8",
        "  changed parameter x.c.width: 1 -> 1.5",
        "  merged term x.b into x.c",
    ]


def test_two_sets_merged_and_renamed_keep_the_first_in_source_order():
    b = small(("    a = gauss(1, 1)\n    b = gauss(5, 1)\n", "    near = gauss(3, 2)\n"),
              ("x is a", "x is near"), ("x is b", "x is near"))
    assert rows(SMALL, b) == [
        ("term", "x.near", "x.a", "x.near", "renamed"),
        ("parameter", "x.near.center", "1", "3", "changed"),
        ("parameter", "x.near.width", "1", "2", "changed"),
        ("term", "x.b", "x.b", "x.near", "merged"),
    ]
    assert render(diff(SMALL, b), "a", "b").splitlines()[3:] == [
        "  renamed term x.a -> x.near, center 1 -> 3, width 1 -> 2",
        "  merged term x.b into x.near",
    ]
    # and back: the split of one set into two named sets is a rename and an added set
    assert rows(b, SMALL) == [
        ("term", "x.a", "x.near", "x.a", "renamed"),
        ("parameter", "x.a.center", "3", "1", "changed"),
        ("parameter", "x.a.width", "2", "1", "changed"),
        ("term", "x.b", None, "gauss(5, 1)", "added"),
        ("rule", "3", "if x is near and y is lo then z = 0.5", "if x is b and y is lo then z = 0.5",
         "changed"),
    ]


def test_equal_sets_renamed_pair_as_their_rules_say():
    twins = small(("b = gauss(5, 1)", "b = gauss(1, 1)"))  # a and b alike
    b = edit(("a = gauss(1, 1)", "q = gauss(1, 1)"), ("b = gauss(1, 1)", "p = gauss(1, 1)"),
             ("x is a", "x is p"), ("x is b", "x is q"), text=twins)
    assert rows(twins, b) == [("term", "x.q", "x.b", "x.q", "renamed"),
                              ("term", "x.p", "x.a", "x.p", "renamed")]


def test_swapped_labels_are_two_renames():
    b = small(("a = gauss(1, 1)\n    b = gauss(5, 1)", "a = gauss(5, 1)\n    b = gauss(1, 1)"),
              ("x is a", "x is B"), ("x is b", "x is a"), ("x is B", "x is b"))
    assert rows(SMALL, b) == [("term", "x.a", "x.b", "x.a", "renamed"),
                              ("term", "x.b", "x.a", "x.b", "renamed")]


def test_shifted_labels_with_new_numbers_are_renames():
    b = small(("a = gauss(1, 1)\n    b = gauss(5, 1)\n    c = gauss(9, 1)",
               "b = gauss(2, 1)\n    c = gauss(6, 1)\n    d = gauss(9.5, 1)"),
              ("x is c", "x is d"), ("x is b", "x is c"), ("x is a", "x is b"))
    assert render(diff(SMALL, b), "a", "b").splitlines()[3:] == [
        "  renamed term x.a -> x.b, center 1 -> 2",
        "  renamed term x.b -> x.c, center 5 -> 6",
        "  renamed term x.c -> x.d, center 9 -> 9.5",
    ]


def test_label_taken_over_by_another_set_while_its_set_merged():
    """a merged into b, and c renamed to the freed name a (a label shift on re-tuning)."""
    b = small(("a = gauss(1, 1)\n    b = gauss(5, 1)\n    c = gauss(9, 1)",
               "a = gauss(8, 1)\n    b = gauss(5, 1)"),
              ("x is a", "x is b"), ("x is c", "x is a"))
    assert render(diff(SMALL, b), "a", "b").splitlines()[3:] == [
        "  renamed term x.c -> x.a, center 9 -> 8",
        "  merged term x.a into x.b",
    ]


def test_retuned_set_whose_rule_now_names_another_keeps_its_name():
    b = small(("c = gauss(9, 1)", "c = gauss(8, 1)"), ("rule 4: if x is c", "rule 4: if x is b"))
    assert rows(SMALL, b) == [
        ("parameter", "x.c.center", "9", "8", "changed"),
        ("rule", "4", "if x is c and y is hi then z = 1", "if x is b and y is hi then z = 1",
         "changed"),
    ]


def test_unreferenced_set_renamed_and_retuned_is_removed_and_added():
    b = small(("c = gauss(9, 1)", "far = gauss(8, 1)"),
              ("  rule 4: if x is c and y is hi then z = 1\n", ""))  # its one rule gone too
    assert rows(SMALL, b) == [
        ("term", "x.far", None, "gauss(8, 1)", "added"),
        ("term", "x.c", "gauss(9, 1)", None, "removed"),
        ("rule", "4", "if x is c and y is hi then z = 1", None, "removed"),
    ]
    # a set that is gone while its rule now names another is merged into that one,
    # even with another set added beside it
    c = small(("c = gauss(9, 1)", "far = gauss(8, 1)"), ("rule 4: if x is c", "rule 4: if x is b"))
    assert rows(SMALL, c) == [("term", "x.c", "x.c", "x.b", "merged"),
                              ("term", "x.far", None, "gauss(8, 1)", "added")]


def test_set_retuned_and_renamed_through_a_named_condition():
    b = edit(("z_d = sigmoid(0, -2)", "negative = sigmoid(0.5, -2)"),
             ("dL1 is z_d", "dL1 is negative"))
    assert rows(BASE, b) == [("term", "dL1.negative", "dL1.z_d", "dL1.negative", "renamed"),
                             ("parameter", "dL1.negative.inflection", "0", "0.5", "changed")]


def test_domain_set_renamed_and_retuned_follows_block_rules_mirror_and_tune():
    b = edit(("    near = gauss(5, 10)", "    close = gauss(6, 10)"), ("L1 is near", "L1 is close"),
             ("x1 is near", "x1 is close"), ("fix dist.near.*", "fix dist.close.*"))
    assert rows(BASE, b) == [("term", "dist.close", "dist.near", "dist.close", "renamed"),
                             ("parameter", "dist.close.center", "5", "6", "changed")]


@pytest.mark.skipif("formula" not in getattr(ir.Term, "__dataclass_fields__", {}),
                    reason="no formula terms")
def test_formula_terms_pair_by_their_formulas():
    old = """\
system s: tsk 0
  input x in [0, 1]
    hi = gauss(1, 1)
  output y in [0, 1]
    a = formula(x*2)
    b = formula(x*3)
  rule 1: if x is hi then y = 1
"""
    new = old.replace("a = formula(x*2)\n    b = formula(x*3)",
                      "q = formula(x*3)\n    p = formula(x*2)")
    assert rows(old, new) == [("term", "y.q", "y.b", "y.q", "renamed"),
                              ("term", "y.p", "y.a", "y.p", "renamed")]


HF = """\
system s: tsk 0
  input x in [0, 1]
    a = 0.8*triangle(0, 1, 2)
    r = formula(x*2)
  input u in [0, 1]
    lo = triangle(0, 1, 2)
  output y in [0, 1]
    k = formula(u*2)
  rule 1: if x is a and u is lo then y = 1
  rule 2: if x is r then y is k
"""


def test_height_edits_are_term_changes():
    assert rows(HF, edit(("0.8*", "0.9*"), text=HF)) == [
        ("term", "x.a", "0.8*triangle(0, 1, 2)", "0.9*triangle(0, 1, 2)", "changed")]
    assert rows(HF, edit(("0.8*", ""), text=HF)) == [
        ("term", "x.a", "0.8*triangle(0, 1, 2)", "triangle(0, 1, 2)", "changed")]
    assert rows(HF, edit(("= triangle(0, 1, 2)\n  output", "= 0*triangle(0, 1, 2)\n  output"),
                         text=HF)) == [
        ("term", "u.lo", "triangle(0, 1, 2)", "0*triangle(0, 1, 2)", "changed")]
    # a height of 1 is no height
    assert diff(HF, edit(("lo = triangle", "lo = 1*triangle"), text=HF)) == []


def test_formula_edits_are_term_changes_but_parentheses_are_not():
    assert rows(HF, edit(("x*2", "x*3"), text=HF)) == [
        ("term", "x.r", "formula(x*2)", "formula(x*3)", "changed")]
    assert rows(HF, edit(("x*2", "x*u"), text=HF)) == [
        ("term", "x.r", "formula(x*2)", "formula(x*u)", "changed")]
    assert diff(HF, edit(("x*2", "((x)*2)"), ("u*2", "(u*2)"), text=HF)) == []


def test_formula_follows_a_renamed_input_but_its_x_is_no_variable():
    both = edit(("x*2", "x*u"), text=HF)
    renamed = edit(("input u", "input v"), ("u is", "v is"), ("u*2", "v*2"), ("x*u", "x*v"),
                   text=both)
    assert rows(both, renamed) == [("variable", "v", "u", "v", "renamed")]
    # the input named x renamed: `x` in its formula is still the value, unchanged
    assert rows(both, edit(("input x", "input w"), ("x is", "w is"), text=both)) == [
        ("variable", "w", "x", "w", "renamed")]


def test_main_diff_of_heights_and_formulas_reformatted_is_exit_0(tmp_path):
    a = write(tmp_path, "a.fz", HF)
    messy = format_file(parse(HF)).replace("x*2", "(x) * 2").replace("0.8*", "8e-1 * ")
    assert main_diff(a, write(tmp_path, "b.fz", messy)) == (
        f"--- {a}\n+++ {tmp_path / 'b.fz'}\n(no semantic change)\n", 0)
    text, code = main_diff(a, write(tmp_path, "c.fz", edit(("0.8*", "0.7*"), text=HF)))
    assert code == 1 and "changed term x.a: 0.8*triangle(0, 1, 2) -> 0.7*triangle(0, 1, 2)" in text


def test_terms_differing_only_in_height_or_formula_are_not_a_pure_rename():
    # a pure rename (equal contents) needs the same height and formula
    assert rows(HF, edit(("a = 0.8*", "b = 0.8*"), text=HF))[0] == (
        "term", "x.b", "x.a", "x.b", "renamed")
    assert rows(HF, edit(("a = 0.8*", "b = 0.9*"), ("x is a", "x is z"), text=HF))[:2] == [
        ("term", "x.b", None, "0.9*triangle(0, 1, 2)", "added"),
        ("rule", "1", "if x is a and u is lo then y = 1", "if x is z and u is lo then y = 1",
         "changed")]
    assert rows(HF, edit(("r = formula(x*2)", "q = formula(x*5)"), ("x is r", "x is z"),
                         text=HF))[0] == ("term", "x.q", None, "formula(x*5)", "added")
    # nor does a variable renamed with its terms: a height or formula edit is not a rename
    for old, new in (("0.8*", "0.7*"), ("x*2", "x*4")):
        got = rows(HF, edit(("input x", "input w"), ("x is", "w is"), (old, new), text=HF))
        assert [(k, w, a) for k, w, _, _, a in got if k == "variable"] == [
            ("variable", "w", "added"), ("variable", "x", "removed")]


# ---------------------------------------------------------------- learned files (fzc tune)


FLC2_MERGED = [[("D1", "r1"), ("D1", "r5")], [("D1", "r9"), ("D1", "r10")]]


def _is_terms(rule):
    """The (input, term) tests of a rule's condition, in order."""
    out = []

    def walk(e):
        e = ir.strip_parens(e)
        if isinstance(e, ir.Is):
            out.append((e.var, e.term))
        for o in getattr(e, "operands", ()):
            walk(o)
    walk(rule.condition)
    return out


def _new_names(old_text, new_text, system):
    """Old (variable, set) -> new set name, read off the rules (same labels both sides)."""
    def by_label(text):
        return {lab: r for r, lab in rule_labels(parse(text).system(system))}
    old, new = by_label(old_text), by_label(new_text)
    out = {}
    for lab, r in old.items():
        for (v, t), (v2, t2) in zip(_is_terms(r), _is_terms(new[lab])):
            assert v == v2
            out.setdefault((v, t), t2)
    return out


def _flc2_values(merged_value):
    values = {"flc2.rule.2.alpha1": 0.6, "flc2.rule.7.alphan": 1.35,
              "flc2.D1.r3.center": 310.0, "flc2.Dn.r3.center": 440.0}
    for t, (c, w) in merged_value.items():
        values[f"flc2.D1.{t}.center"], values[f"flc2.D1.{t}.width"] = c, w
    return values


def test_learned_flc2_reads_as_renames_merges_and_retunes(tmp_path):
    m = fzc.load(RULES / "flc2.fz")
    values = _flc2_values({"r1": (61.2, 70.4), "r5": (61.2, 70.4), "r9": (14, 80), "r10": (14, 80)})
    new = write_solution(m, "flc2", values, FLC2_MERGED, None)
    name = {t: n for (v, t), n in _new_names(m.text, new, "flc2").items() if v == "D1"}
    assert name["r1"] == name["r5"] and name["r9"] == name["r10"]
    changes = diff(m.text, new)
    assert {c.kind for c in changes} == {"term", "parameter"}  # no rule "changed"
    assert not [c for c in changes if c.action in ("added", "removed")]
    text = render(changes, "flc2.fz", "learned.fz")
    same = [f"r{i}" for i in (2, 4, 6, 7, 8)]  # renamed, numbers kept
    assert text.splitlines() == [
        "--- flc2.fz", "+++ learned.fz", "system flc2:",
        f"  renamed term D1.r1 -> D1.{name['r1']}, center 50 -> 61.2, width 90 -> 70.4",
        f"  merged term D1.r5 into D1.{name['r1']}",
        f"  renamed term D1.r2 -> D1.{name['r2']}",
        f"  renamed term D1.r3 -> D1.{name['r3']}, center 300 -> 310",
        f"  renamed term D1.r4 -> D1.{name['r4']}",
    ] + [f"  renamed term D1.{t} -> D1.{name[t]}" for t in same[2:]] + [
        f"  renamed term D1.r9 -> D1.{name['r9']}, center 20 -> 14, width 90 -> 80",
        f"  merged term D1.r10 into D1.{name['r9']}",
        "  changed parameter Dn.r3.center: 450 -> 440",
        "  changed parameter rule.2.alpha1: 0.55 -> 0.6",
        "  changed parameter rule.7.alphan: 1.5 -> 1.35",
    ]
    # fzc diff and the git driver say the same; exit code 1 (differs)
    a, b = write(tmp_path, "flc2.fz", m.text), write(tmp_path, "learned.fz", new)
    out, code = main_diff(a, b)
    assert code == 1 and out.splitlines()[2:] == text.splitlines()[2:]
    assert git_driver(git7("rules/flc2.fz", a, b)).splitlines()[3:] == text.splitlines()[2:]
    # a learned file without changes has none
    same_file = write_solution(m, "flc2", {}, [], None)
    assert main_diff(a, write(tmp_path, "same.fz", same_file))[1] == 0


def test_learned_flc2_example_of_docs_language_md():
    """docs/language.md's `fzc diff` example is what the diff says (its `...` elided)."""
    m = fzc.load(RULES / "flc2.fz")
    values = {"flc2.D1.r1.center": 61.2, "flc2.D1.r1.width": 70.4, "flc2.D1.r5.center": 61.2,
              "flc2.D1.r5.width": 70.4, "flc2.rule.2.alpha1": 0.6}
    new = write_solution(m, "flc2", values, FLC2_MERGED[:1], None)
    lines = render(diff(m.text, new), "a", "b").splitlines()[2:]
    doc = (RULES.parent / "docs" / "language.md").read_text()
    block = doc.split("```text\nsystem flc2:\n", 1)[1].split("```", 1)[0].splitlines()
    head, tail = block[:block.index("  ...")], block[block.index("  ...") + 1:]
    assert lines[0] == "system flc2:"
    assert lines[1:1 + len(head)] == head and lines[len(lines) - len(tail):] == tail
    assert len(lines) == 12  # 9 renames, 1 merge, 1 parameter
    assert "Rules 1 and 5, which now read `D1 is near_1`" in doc
    assert "rule 1: if D1 is near_1 and" in new and "rule 5: if D1 is near_1 and" in new


@pytest.mark.parametrize("relabel", ["merged", "all"])
def test_learned_flc2_every_number_changed_pairs_every_set(relabel):
    """All 120 parameters retuned (and every input relabelled with "all")."""
    m = fzc.load(RULES / "flc2.fz")
    rng = np.random.default_rng(11)
    values = _random_solution(m, "flc2", rng, FLC2_MERGED)
    new = write_solution(m, "flc2", values, FLC2_MERGED, None, relabel=relabel)
    name = _new_names(m.text, new, "flc2")
    changes = diff(m.text, new)
    merged = {c.what: c.new for c in changes if c.action == "merged"}
    assert merged == {"D1.r5": f"D1.{name['D1', 'r1']}", "D1.r10": f"D1.{name['D1', 'r9']}"}
    renamed = {c.old: c.new for c in changes if c.action == "renamed"}
    want = {f"{v}.{t}": f"{v}.{n}" for (v, t), n in name.items() if t != n
            and f"{v}.{t}" not in merged}
    assert renamed == want
    assert len(renamed) == (48 if relabel == "all" else 8)
    assert {c.kind for c in changes} == {"term", "parameter"}
    assert not [c for c in changes if c.action in ("added", "removed")]
    # the parameter changes are the learned values, under the new names
    old = {s.name: s.num.value for s in slots(m.system("flc2"))}
    expect = set()
    for k, v in values.items():
        local = k[len("flc2."):]
        var, t, p = local.split(".")
        if var == "rule":
            expect.add((local, format_number(old[local]), format_number(v)))
        elif f"{var}.{t}" not in merged:
            expect.add((f"{var}.{name[var, t]}.{p}", format_number(old[local]), format_number(v)))
    got = {(c.what, c.old, c.new) for c in changes if c.kind == "parameter"}
    assert got == {e for e in expect if e[1] != e[2]}


def test_learned_avoid_domain_merges_read_across_blocks_and_mirror():
    m = fzc.load(RULES / "flc1_avoid.fz")
    merged = [[("dist", "r5a"), ("dist", "r5b")], [("dist", "f8c"), ("dist", "f9a")]]
    rng = np.random.default_rng(5)
    values = _random_solution(m, "avoid", rng, merged)
    new = write_solution(m, "avoid", values, merged, {"algorithm": "mgapso", "seed": "5"})
    name = {t: n for (v, t), n in _new_names(m.text, new, "avoid").items()}
    changes = diff(m.text, new)
    assert {c.kind for c in changes} == {"term", "parameter"}  # blocks, mirror, rules unchanged
    assert not [c for c in changes if c.action in ("added", "removed")]
    assert [(c.what, c.new) for c in changes if c.action == "merged"] == [
        ("dist.r5b", f"dist.{name['r5a']}"), ("dist.f9a", f"dist.{name['f8c']}")]
    renamed = {c.old: c.new for c in changes if c.action == "renamed"}
    assert len(renamed) == 28
    assert all(renamed[f"dist.{t}"] == f"dist.{n}" for t, n in name.items()
               if t not in ("r5b", "f9a"))
    lines = render(changes, "a", "b").splitlines()
    r5a = values["avoid.dist.r5a.center"], values["avoid.dist.r5a.width"]
    i = lines.index(f"  renamed term dist.r5a -> dist.{name['r5a']}, center 6 -> "
                    f"{format_number(r5a[0])}, width 10 -> {format_number(r5a[1])}")
    assert lines[i + 1] == f"  merged term dist.r5b into dist.{name['r5a']}"
    theta = [l for l in lines if "rule.4.theta" in l]
    assert theta and all(l.startswith("  changed parameter rule.4.theta") for l in theta)


def test_tuning_a_learned_file_again_reads_as_renames_where_labels_moved():
    """The second run merges two sets and moves one past another: labels swap."""
    m = fzc.load(RULES / "flc2.fz")
    first = write_solution(m, "flc2", _flc2_values({"r1": (61.2, 70.4), "r5": (61.2, 70.4)}),
                           FLC2_MERGED[:1], None)
    name = {t: n for (v, t), n in _new_names(m.text, first, "flc2").items() if v == "D1"}
    m1 = fzc.load_text(first, "learned.fz")
    r2, r7, r10 = name["r2"], name["r7"], name["r10"]  # r2, r7 alike; r10 below r9
    second = write_solution(m1, "flc2", {f"flc2.D1.{r2}.center": 170, f"flc2.D1.{r7}.center": 170,
                                         f"flc2.D1.{r10}.center": 30}, [[("D1", r2), ("D1", r7)]],
                            None)
    again = {t: n for (v, t), n in _new_names(first, second, "flc2").items() if v == "D1"}
    assert again[r10] == name["r9"] and again[name["r9"]] == r10  # the swap
    changes = diff(first, second)
    assert {c.kind for c in changes} == {"term", "parameter"}  # no rule changed
    assert len([c for c in changes if c.kind == "parameter"]) == 2  # the two retunes below
    assert not [c for c in changes if c.action in ("added", "removed")]
    lines = render(changes, "a", "b").splitlines()[3:]
    assert f"  renamed term D1.{r2} -> D1.{again[r2]}, center 150 -> 170" in lines
    assert f"  merged term D1.{r7} into D1.{again[r2]}" in lines
    assert f"  renamed term D1.{name['r9']} -> D1.{r10}" in lines
    assert f"  renamed term D1.{r10} -> D1.{name['r9']}, center 10 -> 30" in lines


@pytest.mark.parametrize("name,system,seed", [("flc2.fz", "flc2", 5), ("flc1_avoid.fz", "avoid", 1),
                                              ("flc1_avoid.fz", "avoid", 35)])
def test_learned_files_tuned_twice_read_as_renames_merges_and_retunes(name, system, seed):
    """Random merges, every number retuned, every set relabelled; then all again."""
    m = fzc.load(RULES / name)
    r = random.Random(seed)
    text = m.text
    for round_ in range(2):
        s = parse(text).system(system)
        owners = {getattr(d, "name", None) or d.names[0]: [t.name for t in d.terms]
                  for d in list(s.domains) + list(s.input_decls) if d.terms}
        merged = []
        for owner in r.sample(sorted(owners), min(2, len(owners))):
            group = sorted(r.sample(owners[owner], 2), key=owners[owner].index)
            merged.append([(owner, t) for t in group])
        mod = fzc.load_text(text, name)
        values = _random_solution(mod, system, np.random.default_rng([seed, round_]), merged)
        new = write_solution(mod, system, values, merged, None, relabel="all")
        changes = diff(text, new)
        assert {c.kind for c in changes} == {"term", "parameter"}
        assert not [c for c in changes if c.action in ("added", "removed", "changed")
                    and c.kind != "parameter"]
        # one merge per group, into the group's set (either old set may be the one kept
        # when the group's new name is an old name of one of them)
        got = sorted((c.what, c.new) for c in changes if c.action == "merged")
        assert len(got) == len(merged)
        for (o, kept), (_, gone) in merged:
            into = f"{o}.{_owner_names(text, new, system, o)[kept]}"
            assert (f"{o}.{gone}", into) in got or (f"{o}.{kept}", into) in got
        text = new


def _owner_names(old_text, new_text, system, owner):
    """Old set -> new set name of one owner: an input, or a domain (then every rule
    variable reads it, as in rules/flc1_avoid.fz)."""
    domain = owner in {d.name for d in parse(old_text).system(system).domains}
    return {t: n for (v, t), n in _new_names(old_text, new_text, system).items()
            if domain or v == owner}


def test_learned_avoid_merge_with_kept_numbers_is_pure_renames_and_merge():
    """Equal sets merged, nothing retuned: content pairs the renames, the rules the merge."""
    m = fzc.load(RULES / "flc1_avoid.fz")
    new = write_solution(m, "avoid", {}, [[("dist", "f6a"), ("dist", "f6c")]], None)
    changes = diff(m.text, new)
    assert {c.action for c in changes} == {"renamed", "merged"}
    (merge,) = [c for c in changes if c.action == "merged"]
    kept = _new_names(m.text, new, "avoid")[("x1", "f6a")]
    assert (merge.what, merge.new) == ("dist.f6c", f"dist.{kept}")
    assert ("dist.f6a", f"dist.{kept}") in {(c.old, c.new) for c in changes}


# ---------------------------------------------------------------- variables


def test_input_rename_is_a_rename_everywhere_it_is_used():
    b = BASE.replace("D1", "Dc")  # rules, the let, the expect and the tune line
    assert rows(BASE, b) == [("variable", "Dc", "D1", "Dc", "renamed")]


def test_one_name_of_a_shared_declaration_renamed():
    b = edit(("input L1, L2, `input`", "input L1, R2, `input`"), ("- L2", "- R2"),
             ("x2 = L2", "x2 = R2"), ("x1 = L2", "x1 = R2"), ("L2=4", "R2=4"))
    assert rows(BASE, b) == [("variable", "R2", "L2", "R2", "renamed")]


def test_domain_rename_is_one_change():
    b = edit(("domain dist", "domain lidar"), (": dist", ": lidar"),
             ("dist.*.width", "lidar.*.width"), ("fix dist.near", "fix lidar.near"))
    assert rows(BASE, b) == [("variable", "lidar", "dist", "lidar", "renamed")]


def test_renamed_and_edited_variable_is_removed_and_added():
    b = BASE.replace("D1", "Dc").replace("[0, 500]", "[0, 400]")
    got = rows(BASE, b)
    assert got[0][:2] == ("variable", "Dc") and got[0][4] == "added"
    assert got[-1][:2] == ("variable", "D1") and got[-1][4] == "removed"
    assert ("rule", "1") in [g[:2] for g in got]  # its rules now read another input


def test_variable_fields_and_settings():
    b = edit(('[0, 500] m   "distance of the closest robot"', '[0, 400] cm'),
             ("default: nan", "default: 1\n    clip: no"),
             ("= L1 - D1", "= L2 - D1"))
    assert rows(BASE, b) == [
        ("variable", "D1.range", "[0, 500]", "[0, 400]", "changed"),
        ("variable", "D1.unit", "m", "cm", "changed"),
        ("variable", "D1.doc", '"distance of the closest robot"', None, "removed"),
        ("variable", "dL1.expr", "L1 - D1", "L2 - D1", "changed"),
        ("setting", "alpha1.default", "nan", "1", "changed"),
        ("setting", "alpha1.clip", None, "no", "added"),
    ]


def test_added_and_removed_variables():
    b = edit(("input L1, L2, `input`: dist", "input L1, L2, `input`, L3: dist"),
             ("  output b:", "  output y2 in [0, 1]\n  output b:"))
    assert rows(BASE, b) == [
        ("variable", "L3", None, 'input L1, L2, `input`, L3: dist "sectors"', "added"),
        ("variable", "y2", None, "output y2 in [0, 1]", "added"),
    ]
    assert [r[1:] for r in rows(b, BASE)] == [
        ("L3", 'input L1, L2, `input`, L3: dist "sectors"', None, "removed"),
        ("y2", "output y2 in [0, 1]", None, "removed"),
    ]


def test_input_order_is_meaning():
    b = edit(("input L1, L2, `input`", "input L2, L1, `input`"))
    assert rows(BASE, b) == [
        ("variable", "input order", "D1, L1, L2, input", "D1, L2, L1, input", "changed")]


def test_inputs_that_share_terms_and_no_longer_do_are_a_change():
    # `input a, b` declares one set of terms, parameters a.lo.*, for both
    shared = """\
system s: tsk 0
  input a, b in [0, 1]
    lo = ramp(1, 0)
  output y in [0, 1]
  rule 1: if a is lo and b is lo then y = 1
  tune
    a.lo.*
"""
    split = shared.replace("  input a, b in [0, 1]\n    lo = ramp(1, 0)\n",
                           "  input a in [0, 1]\n    lo = ramp(1, 0)\n"
                           "  input b in [0, 1]\n    lo = ramp(1, 0)\n")
    assert rows(shared, split) == [
        ("variable", "b", "the terms of a", "its own terms", "changed")]
    assert rows(split, shared) == [
        ("variable", "b", "its own terms", "the terms of a", "changed")]
    # inputs that share a domain's terms share them however they are declared
    dom = "  domain d in [0, 1]\n    lo = ramp(1, 0)\n"
    one = shared.replace("  input a, b in [0, 1]\n    lo = ramp(1, 0)\n", dom + "  input a, b: d\n")
    two = shared.replace("  input a, b in [0, 1]\n    lo = ramp(1, 0)\n",
                         dom + "  input a: d\n  input b: d\n").replace("a.lo.*", "d.lo.*")
    assert rows(one.replace("a.lo.*", "d.lo.*"), two) == []


def _evaluate(text, a):
    """The outputs of a one-input system at `a`, by name (reference kernel)."""
    k = fzc.load_text(text).compile(backend="reference")
    return dict(zip(k.outputs, k.batch(np.array([[a]]))[0].tolist()))


def test_output_order_is_meaning():
    # a formula term reads the outputs declared before it at their final values
    a = """\
system s: tsk 0
  input a in [0, 1]
    lo = ramp(1, 0)
  output y in [-10, 10]
  output z in [-10, 10]
    f = formula(y + 1)
  rule 1: if a is lo then y = 2
  rule 2: if a is lo then z is f
"""
    b = a.replace("  output y in [-10, 10]\n", "").replace(
        "  rule 1:", "  output y in [-10, 10]\n  rule 1:")
    assert rows(a, b) == [("variable", "output order", "y, z", "z, y", "changed")]
    assert _evaluate(a, 0.5)["z"] == 3 and not _evaluate(b, 0.5)["z"] == 3  # meaning indeed
    renamed = b.replace(" y ", " w ").replace("(y ", "(w ")
    assert ("variable", "output order", "w, z", "z, w", "changed") in rows(a, renamed)


ORDERED = """\
system s: tsk 0
  input a in [0, 1]
    lo = ramp(1, 0)
    hi = ramp(0, 1)
  output y in [-10, 10]
  block bk
    activation: ACT
    rule 1: if a is lo then y = 1
    rule 2: if a is hi then y = 2
  rule 3: if a is lo then y = 3
"""


@pytest.mark.parametrize("act", ["first 1", "last 1", "highest 1", "lowest 1"])
def test_rule_order_in_a_block_that_picks_by_order_is_meaning(act):
    a = ORDERED.replace("ACT", act)
    b = a.replace("    rule 1: if a is lo then y = 1\n", "").replace(
        "  rule 3:", "    rule 1: if a is lo then y = 1\n  rule 3:")
    assert rows(a, b) == [("rule", "order in block bk", "1, 2", "2, 1", "changed")]
    # highest and lowest by order only where strengths tie: a = 0.5
    x = {"first 1": 0.3, "last 1": 0.3}.get(act, 0.5)
    assert _evaluate(a, x) != _evaluate(b, x)
    # the rule outside the block moved: no change; nor with activation general
    c = a.replace("  rule 3: if a is lo then y = 3\n", "").replace(
        "  block bk", "  rule 3: if a is lo then y = 3\n  block bk")
    assert rows(a, c) == []
    g = ORDERED.replace("ACT", "general")
    assert rows(g, b.replace(act, "general")) == []


# ---------------------------------------------------------------- rules

UNLABELLED = """\
system s: tsk 0
  input x in [0, 1]
    lo = gauss(0, 1)
    hi = gauss(1, 1)
  output y in [0, 1]
  rule: if x is lo then y = 0
  rule: if x is hi then y = 1
  rule: if x is not hi then y = 0.5
"""


def test_moving_a_labelled_rule_is_no_change():
    line = "  rule 1: if D1 is reaching and not C1 then alpha1 = 0.8635\n"
    b = edit((line, ""), ("  block right", line + "  block right"))
    assert diff(BASE, b) == []


def test_rule_relabelled_is_a_rename():
    b = edit(("rule 1:", "rule first:"))
    assert rows(BASE, b) == [("rule", "first", "1", "first", "renamed")]


def test_rule_relabelled_and_value_changed():
    b = edit(("rule 1:", "rule first:"), ("0.8635", "0.9"))
    assert rows(BASE, b) == [("rule", "first", "1", "first", "renamed"),
                             ("parameter", "rule.first.alpha1", "0.8635", "0.9", "changed")]


def test_rule_structure_change_shows_old_and_new_text():
    b = edit(("D1 is reaching and not C1", "D1 is reaching or not C1"))
    assert rows(BASE, b) == [(
        "rule", "1", "if D1 is reaching and not C1 then alpha1 = 0.8635",
        "if D1 is reaching or not C1 then alpha1 = 0.8635", "changed")]


def test_adding_a_weight_is_a_structure_change():
    b = UNLABELLED.replace("then y = 1", "then y = 1 with 0.5")
    assert rows(UNLABELLED, b) == [("rule", "2", "if x is hi then y = 1",
                                    "if x is hi then y = 1 with 0.5", "changed")]


def test_a_weight_of_1_is_no_weight():
    one = UNLABELLED.replace("then y = 1", "then y = 1 with 1")
    assert rows(UNLABELLED, one) == []
    assert rows(one, UNLABELLED) == []
    # a written 1 is a parameter: retuning it is a parameter change
    assert rows(one, one.replace("with 1", "with 0.5")) == [
        ("parameter", "rule.2.weight", "1", "0.5", "changed")]
    # with another number changed, only that number is reported
    assert rows(UNLABELLED, one.replace("y = 0.5", "y = 0.25")) == [
        ("parameter", "rule.3.y", "0.5", "0.25", "changed")]
    assert rows(UNLABELLED.replace("then y = 1", "then y = 1 with 0.5"), one) == [
        ("parameter", "rule.2.weight", "0.5", "1", "changed")]


def test_rule_added_and_removed():
    b = edit(("  block right", "  rule 9: if D1 is very reaching then alpha1 = 0.7\n  block right"))
    assert rows(BASE, b) == [
        ("rule", "9", None, "if D1 is very reaching then alpha1 = 0.7", "added")]
    assert rows(b, BASE) == [
        ("rule", "9", "if D1 is very reaching then alpha1 = 0.7", None, "removed")]


def test_inserting_an_unlabelled_rule_relabels_the_ones_after_it():
    b = UNLABELLED.replace("  rule: if x is lo", "  rule: if x is very hi then y = 1\n"
                                                 "  rule: if x is lo").replace("0.5", "0.7")
    assert rows(UNLABELLED, b) == [
        ("rule", "1", None, "if x is very hi then y = 1", "added"),
        ("rule", "2", "1", "2", "renamed"),
        ("rule", "3", "2", "3", "renamed"),
        ("rule", "4", "3", "4", "renamed"),
        ("parameter", "rule.4.y", "0.5", "0.7", "changed"),
    ]


def test_alias_rename_renames_no_rule():
    b = edit(("(x1 = L1, x2 = L2)", "(y1 = L1, x2 = L2)"), ("x1 is near", "y1 is near"),
             ("mirror right(x1 = L2", "mirror right(y1 = L2"))
    assert rows(BASE, b) == []


LEAD = """\
system s: tsk 1
  domain d in [0, 10]
    near = gauss(0, 3)
    far = gauss(10, 3)
  input D1, Dn, L1, Ln: d
  output y in [-10, 10]
  block lead(a = D1, b = Dn)
    rule 1: if a is near and b is far then y = 1 + 2*a - b
    rule 2: if a is far then y = 3*b
  block trail = mirror lead(a = L1, b = Ln), negate y
  tune
    rule.1.y.a in [-5, 5]
    rule.*.y.b in [-5, 5]
"""


def lead(*pairs):
    """LEAD with whole words replaced: ("a", "p") renames the alias a everywhere."""
    text = LEAD
    for old, new in pairs:
        text = re.sub(rf"\b{old}\b", new, text)
    return text


def test_alias_names_do_not_count_in_blocks_mirrors_and_tune(tmp_path):
    renamed = lead(("a", "p"), ("b", "q"))
    assert rows(LEAD, renamed) == []
    # a shift (b -> c, a -> b) and a reordered header are no change either
    assert rows(LEAD, lead(("b", "c"), ("a", "b"))) == []
    assert rows(LEAD, LEAD.replace("(a = D1, b = Dn)", "(b = Dn, a = D1)")) == []
    text, code = main_diff(write(tmp_path, "old.fz", LEAD), write(tmp_path, "new.fz", renamed))
    assert (text.splitlines()[2:], code) == (["(no semantic change)"], 0)


def test_alias_rebound_to_another_input_is_still_a_change():
    rebound = lead(("a", "p")).replace("p = D1", "p = L1")
    assert rows(LEAD, rebound) == [
        ("block", "lead", "(a = D1, b = Dn)", "(p = L1, b = Dn)", "changed")]
    # the names kept, the inputs swapped: the header changed, not the rules
    swapped = LEAD.replace("(a = D1, b = Dn)", "(a = Dn, b = D1)")
    assert rows(LEAD, swapped) == [
        ("block", "lead", "(a = D1, b = Dn)", "(a = Dn, b = D1)", "changed")]
    # the names swapped in the header only: the rules read other inputs
    names = LEAD.replace("(a = D1, b = Dn)", "(b = D1, a = Dn)")
    assert [r[:2] + r[4:] for r in rows(LEAD, names)] == [("block", "lead", "changed")]
    # a mirror that binds a renamed alias to another input
    moved = lead(("a", "p")).replace("(p = L1", "(p = D1")
    assert [r[:2] + r[4:] for r in rows(LEAD, moved)] == [("block", "trail", "changed")]


def test_alias_rebinding_changes_a_block_rule():
    b = edit(("x1 is near", "x2 is near"))
    assert rows(BASE, b) == [("rule", "3", "(block right) if x1 is near then alpha1 = 1",
                              "(block right) if x2 is near then alpha1 = 1", "changed")]


# ---------------------------------------------------------------- blocks


def test_block_rename_and_binding_change():
    b = edit(("block right", "block rt"), ("mirror right", "mirror rt"))
    assert rows(BASE, b) == [("block", "rt", "right", "rt", "renamed")]
    c = edit(("block right(x1 = L1, x2 = L2)", "block right(x1 = L1, x2 = D1)"))
    assert rows(BASE, c) == [
        ("block", "right", "(x1 = L1, x2 = L2)", "(x1 = L1, x2 = D1)", "changed")]


def test_mirror_change():
    b = edit(("negate alpha1", "negate b"))
    assert rows(BASE, b) == [
        ("block", "left", "block left = mirror right(x1 = L2, x2 = L1), negate alpha1",
         "block left = mirror right(x1 = L2, x2 = L1), negate b", "changed")]
    c = edit(("  block left = mirror right(x1 = L2, x2 = L1), negate alpha1\n", ""))
    assert rows(BASE, c) == [
        ("block", "left", "block left = mirror right(x1 = L2, x2 = L1), negate alpha1", None,
         "removed")]


# ---------------------------------------------------------------- expect, tune, system


def test_expect_lines_changed_and_added():
    b = edit(("alpha1 ~ 0.86", "alpha1 ~ 0.87"),
             ("  tune", "  expect D1=1, L1=3, L2=4, input=-5 -> b is avoid\n  tune"))
    got = rows(BASE, b)
    assert [g[:2] + g[4:] for g in got] == [("expect", "#1", "changed"), ("expect", "#2", "added")]
    assert got[0][3].startswith("D1 = 40, L1 = 3, L2 = 4, `input` = -5 -> alpha1 ~ 0.87")
    assert got[1][3] == "D1 = 1, L1 = 3, L2 = 4, `input` = -5 -> b is avoid"


def test_expect_lines_in_another_order_are_no_change_unless_one_evaluation_feeds_the_next():
    a = TUNE.split("  tune\n")[0] + ("  expect x = 0 -> y ~ 0.2 +- 0.1\n"
                                     "  expect x = 1 -> y ~ 0.8 +- 0.1\n")
    swapped = TUNE.split("  tune\n")[0] + ("  expect x = 1 -> y ~ 0.8 +- 0.1\n"
                                           "  expect x = 0 -> y ~ 0.2 +- 0.1\n")
    assert rows(a, swapped) == []
    # one line more, one changed: reported at their places
    more = swapped + "  expect x = 0.5 -> y ~ 0.5\n"
    assert [r[1:] for r in rows(a, more)] == [("#3", None, "x = 0.5 -> y ~ 0.5", "added")]
    changed = swapped.replace("y ~ 0.2 +- 0.1", "y ~ 0.3 +- 0.1")
    assert [r[1:] for r in rows(a, changed)] == [
        ("#2", "x = 0 -> y ~ 0.2 +- 0.1", "x = 0 -> y ~ 0.3 +- 0.1", "changed")]
    # a held output carries from one line to the next: there order is meaning
    held = a.replace("  output y in [0, 1]\n", "  output y in [0, 1]\n    hold: yes\n")
    held_swapped = swapped.replace("  output y in [0, 1]\n",
                                   "  output y in [0, 1]\n    hold: yes\n")
    assert [r[4] for r in rows(held, held_swapped)] == ["added", "removed"]


def test_tune_lines():
    b = edit(("fix dist.near.*", "fix dist.far.*\n    dist.near.* in range"))
    assert rows(BASE, b) == [
        ("tune", "#4", "fix dist.near.*", "fix dist.far.*", "changed"),
        ("tune", "#5", None, "dist.near.* in range", "added"),
    ]


TUNE = """\
system s: tsk 0
  input x in [0, 1]
    lo = gauss(0, 0.5)
    hi = gauss(1, 0.5)
  output y in [0, 1]
  rule 1: if x is lo then y = 0.2
  rule 2: if x is hi then y = 0.8 with 0.5
  tune
    x.*.center in range
    x.*.width in [5%, 60%] of range
    rule.*.y in [0, 1]
    rule.*.weight
    fix x.lo.*
"""


def tune_lines(*lines):
    return TUNE.split("  tune\n")[0] + "  tune\n" + "".join(f"    {l}\n" for l in lines)


TUNE_LINES = ["x.*.center in range", "x.*.width in [5%, 60%] of range", "rule.*.y in [0, 1]",
              "rule.*.weight", "fix x.lo.*"]


def test_tune_line_removed_from_the_middle_is_one_removal():
    for k, line in enumerate(TUNE_LINES):
        b = tune_lines(*(TUNE_LINES[:k] + TUNE_LINES[k + 1:]))
        assert rows(TUNE, b) == [("tune", f"#{k + 1}", line, None, "removed")]
        assert rows(b, TUNE) == [("tune", f"#{k + 1}", None, line, "added")]


def test_tune_lines_pair_by_content_before_position():
    # a line removed before one whose bounds changed: the edit pairs with its old line
    b = tune_lines(TUNE_LINES[0], "rule.*.y in [0, 0.9]", *TUNE_LINES[3:])
    assert rows(TUNE, b) == [
        ("tune", "#2", "rule.*.y in [0, 1]", "rule.*.y in [0, 0.9]", "changed"),
        ("tune", "#2", "x.*.width in [5%, 60%] of range", None, "removed")]
    # repeated lines: one of them removed is one removal
    rep = tune_lines("fix x.lo.*", "rule.*.y in [0, 1]", "fix x.lo.*", "rule.*.y in [0, 1]")
    gone = tune_lines("fix x.lo.*", "fix x.lo.*", "rule.*.y in [0, 1]")
    assert rows(rep, gone) == [("tune", "#2", "rule.*.y in [0, 1]", None, "removed")]


def test_moved_tune_line_is_a_change_only_where_order_is_meaning():
    # x.*.center and rule.*.y select different parameters: their order is no meaning
    swapped = tune_lines(TUNE_LINES[2], *TUNE_LINES[:2], *TUNE_LINES[3:])
    assert rows(TUNE, swapped) == []
    # `fix x.lo.*` last overrides the lines before it; first, they override it
    first = tune_lines(TUNE_LINES[4], *TUNE_LINES[:4])
    assert rows(TUNE, first) == [("tune", "#1", "#5", "fix x.lo.*", "moved")]
    assert render(diff(TUNE, first), "a", "b").splitlines()[2:] == [
        "system s:", "  moved tune #5 -> #1: fix x.lo.*"]
    # two lines that bound x.lo.center alike: their order is no meaning either
    alike = tune_lines("x.*.center in range", "x.lo.center in range", "rule.*.y in [0, 1]")
    assert rows(alike, tune_lines("x.lo.center in range", "x.*.center in range",
                                  "rule.*.y in [0, 1]")) == []


def test_the_patterns_of_one_tune_line_in_another_order_are_no_change():
    a = tune_lines("x.*.center, rule.*.y in [0, 1]", "fix x.lo.*")
    assert rows(a, tune_lines("rule.*.y, x.*.center in [0, 1]", "fix x.lo.*")) == []
    assert rows(a, tune_lines("rule.*.y, x.*.center, rule.*.y in [0, 1]", "fix x.lo.*")) == []
    # a pattern more or less is a change
    assert [r[0] for r in rows(a, tune_lines("x.*.center in [0, 1]", "fix x.lo.*"))] == ["tune"]


def test_tune_pattern_follows_a_rule_relabel():
    b = edit(("rule 1:", "rule one:"), ("rule.*.alpha1", "rule.one.alpha1, rule.2.alpha1"))
    assert rows(BASE, b) == [
        ("rule", "one", "1", "one", "renamed"),
        ("tune", "#3", "rule.*.alpha1 in [0, 2]", "rule.one.alpha1, rule.2.alpha1 in [0, 2]",
         "changed"),
    ]


def test_system_setting_kind_and_name():
    assert rows(BASE, edit(("and: product", "and: min"))) == [
        ("setting", "and", "product", "min", "changed")]
    assert rows(BASE, edit(("  and: product   # the paper\n", ""))) == [
        ("setting", "and", "product", None, "removed")]
    assert rows(UNLABELLED, UNLABELLED.replace("tsk 0", "tsk 1")) == [
        ("system", "s", "tsk 0", "tsk 1", "changed")]
    assert rows(UNLABELLED, UNLABELLED.replace("system s", "system t")) == [
        ("system", "t", "s", "t", "renamed")]


def test_systems_added_and_removed_in_order():
    two = BASE + UNLABELLED
    assert rows(BASE, two) == [("system", "s", None, "tsk 0; 1 input, 1 output, 3 rules",
                                "added")]
    assert rows(two, BASE) == [("system", "s", "tsk 0; 1 input, 1 output, 3 rules", None,
                                "removed")]


def test_order_is_new_file_source_order_then_removed():
    b = edit(("  rule 1: if D1 is reaching and not C1 then alpha1 = 0.8635\n", ""),
             ("far = gauss(60", "far = gauss(61"), ("and: product", "and: min"),
             ("alpha1 = 1\n", "alpha1 = 2\n"), ("middle_near = gauss", "mn = gauss"),
             ("D1 is middle_near", "D1 is mn"))
    assert [(c.kind, c.what, c.action) for c in diff(BASE, b)] == [
        ("setting", "and", "changed"),
        ("parameter", "dist.far.center", "changed"),
        ("term", "D1.mn", "renamed"),
        ("parameter", "rule.3.alpha1", "changed"),
        ("rule", "1", "removed"),
    ]
    assert diff(BASE, b) == diff(BASE, b)


def test_render_groups_per_system():
    b = edit(("and: product", "and: min"), ("reaching    = gauss", "close = gauss"),
             ("D1 is reaching and not C1", "D1 is close or not C1")) + UNLABELLED
    assert render(diff(BASE, b), "a/x.fz", "b/x.fz") == """\
--- a/x.fz
+++ b/x.fz
system flc2:
  changed setting and: product -> min
  renamed term D1.reaching -> D1.close
  changed rule 1:
      - if D1 is reaching and not C1 then alpha1 = 0.8635
      + if D1 is close or not C1 then alpha1 = 0.8635
system s:
  added system s: tsk 0; 1 input, 1 output, 3 rules
"""
    assert render([], "a", "b") == "--- a\n+++ b\n(no semantic change)\n"


@settings(max_examples=60, deadline=None)
@given(f=strategies.files(), g=strategies.files())
def test_random_files_diff_without_error(f, g):
    """Any IR the grammar can express (checked or not): never raises, f == f."""
    assert diff_files(f, f) == []
    assert diff_files(g, g) == []
    text = render(diff_files(f, g), "a", "b") + render(diff_files(g, f), "a", "b")
    assert text.startswith("--- a\n")


@st.composite
def files_with_heights_and_formulas(draw):
    """strategies.files() with some terms given a height (`H*kind(...)`) or made
    `formula(EXPR)` terms, the two term forms its terms() does not draw."""
    f = draw(strategies.files())

    def term(t):
        pick = draw(st.integers(0, 3))
        if pick == 1:
            return dataclasses.replace(t, height=ir.Num(draw(strategies.nonneg)))
        if pick == 2:
            return ir.Term(t.name, "formula", (), formula=draw(strategies.arith))
        return t

    def item(x):
        if isinstance(x, (ir.Domain, ir.Input, ir.Let, ir.Output)):
            return dataclasses.replace(x, terms=tuple(term(t) for t in x.terms))
        return x

    return ir.File(tuple(dataclasses.replace(s, body=tuple(item(x) for x in s.body))
                         for s in f.systems))


_NAME_FIELDS = {"name", "names", "domain", "classes", "var", "term", "output", "alias",
                "target", "source", "negate"}
_FEW_NAMES = st.sampled_from(["a", "b", "x", "z", "and"])


@st.composite
def files_with_few_names(draw):
    """files_with_heights_and_formulas() with every name (variables, terms,
    blocks, labels of classes and checks) drawn from five, so that duplicates
    (a term or variable name repeated, an input name that is also a let's or a
    domain's) and rules naming declared terms come up all the time."""
    f = draw(files_with_heights_and_formulas())
    pick = {}

    def name(n):
        return pick.setdefault(n, draw(_FEW_NAMES))

    def walk(x, field=None):
        if isinstance(x, str):
            return name(x) if field in _NAME_FIELDS else x
        if isinstance(x, tuple):
            return tuple(walk(i, field) for i in x)
        if isinstance(x, ir.Expect):
            return ir.Expect(tuple((name(n), v) for n, v in x.inputs), walk(x.checks))
        if isinstance(x, ir.Check) and x.label is not None:
            return dataclasses.replace(x, output=name(x.output), label=name(x.label))
        if dataclasses.is_dataclass(x) and not isinstance(x, (ir.Num, ir.Setting)):
            return dataclasses.replace(x, **{
                fl.name: walk(getattr(x, fl.name), fl.name)
                for fl in dataclasses.fields(x) if fl.compare})
        return x

    return walk(f)


@settings(max_examples=150, deadline=None)
@given(f=st.one_of(files_with_heights_and_formulas(), files_with_few_names()))
def test_random_file_and_its_reformatted_copy_mean_the_same(f):
    """Against itself or a reformatted copy (other objects, spans, number
    spellings), a file is always "same meaning": duplicate names included."""
    assert diff_files(f, f) == []
    copy = parse(format_file(f))
    assert copy == f
    assert diff_files(f, copy) == [] and diff_files(copy, f) == []


@settings(max_examples=60, deadline=None)
@given(case=strategies.files_with_comments())
def test_random_file_with_comments_and_blank_lines_means_the_same(case):
    f, src = case
    assert diff_files(f, parse(src)) == [] and diff_files(parse(src), f) == []


def test_duplicate_variable_name_does_not_pair_another_declaration():
    """`let z` repeats the second name of `input x, z`: its (empty) term list
    was paired with the input's terms, so a file differed from itself."""
    text = """\
system s: tsk 0
  input x, z in [0, 1]
    a = triangle(0, 1, 2)
    a = triangle(0, 1, 2)
  let z = 0
  output y in [0, 1]
  rule: if z is a then y = 1
"""
    assert diff(text, text) == []
    assert rows(text, text.replace("(0, 1, 2)\n  let", "(0, 1, 3)\n  let")) == [
        ("parameter", "x.a.right", "2", "3", "changed")]


# ---------------------------------------------------------------- main_diff, git


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def test_main_diff_exit_codes(tmp_path):
    a = write(tmp_path, "a.fz", BASE)
    same = write(tmp_path, "same.fz", REFORMATTED)
    other = write(tmp_path, "other.fz", edit(("0.8635", "0.9")))
    bad = write(tmp_path, "bad.fz", BASE.replace("rule 2:", "rule 2 if"))
    assert main_diff(a, same)[1] == 0
    text, code = main_diff(a, other)
    assert code == 1 and "changed parameter rule.1.alpha1: 0.8635 -> 0.9" in text
    text, code = main_diff(a, bad)
    assert code == 2 and text.startswith(f"{bad}:22:10: error:")
    text, code = main_diff(a, str(tmp_path / "missing.fz"))
    assert code == 2 and "cannot read" in text


def git7(path, old, new):
    return [path, old, "1" * 40, "100644", new, "2" * 40, "100644"]


def test_git_driver_modified_and_unchanged(tmp_path):
    a = write(tmp_path, "old.fz", BASE)
    b = write(tmp_path, "new.fz", edit(("0.8635", "0.9")))
    assert git_driver(git7("rules/x.fz", a, b)) == (
        "diff --fz a/rules/x.fz b/rules/x.fz\n--- a/rules/x.fz\n+++ b/rules/x.fz\n"
        "system flc2:\n  changed parameter rule.1.alpha1: 0.8635 -> 0.9\n")
    same = write(tmp_path, "same.fz", REFORMATTED)
    assert git_driver(git7("x.fz", a, same)).endswith("+++ b/x.fz\n(no semantic change)\n")


def test_git_driver_dev_null_sides(tmp_path):
    a = write(tmp_path, "old.fz", BASE)
    added = git_driver(git7("x.fz", "/dev/null", a))
    assert added.splitlines()[:4] == ["diff --fz a/x.fz b/x.fz", "--- /dev/null", "+++ b/x.fz",
                                      "system flc2:"]
    assert "  added system flc2: tsk 0; 4 inputs, 2 outputs, 3 rules" in added
    removed = git_driver(git7("x.fz", a, "/dev/null"))
    assert "+++ /dev/null" in removed and "removed system flc2:" in removed


def test_git_driver_unparseable_side_never_raises(tmp_path):
    a = write(tmp_path, "old.fz", BASE)
    bad = write(tmp_path, "bad.fz", BASE.replace("rule 2:", "rule 2 if"))
    out = git_driver(git7("x.fz", a, bad))
    assert out.splitlines()[3] == (
        "b/x.fz: cannot parse: 22:10: error: unexpected 'if'; expected ':' or end of line")
    assert "-  rule 2: if D1 is middle_near\n+  rule 2 if if D1 is middle_near\n" in out
    binary = tmp_path / "bin.fz"
    binary.write_bytes(b"system s: tsk 0\n\xff\xfe\x00")
    out = git_driver(git7("x.fz", str(binary), a))
    assert "a/x.fz: cannot parse:" in out


def test_git_driver_other_argument_counts(tmp_path):
    a = write(tmp_path, "old.fz", BASE)
    assert git_driver(["x.fz"]) == "diff --fz a/x.fz b/x.fz\n* Unmerged path x.fz\n"
    renamed = git_driver(git7("x.fz", a, a) + ["y.fz", "similarity index 100%\n"])
    assert renamed.startswith("diff --fz a/x.fz b/y.fz\n--- a/x.fz\n+++ b/y.fz\n")
    assert git_driver([]).startswith("diff --fz")


@pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")
def test_real_git_diff_uses_the_driver(tmp_path):
    repo = tmp_path / "repo"
    repo.mkdir()
    env_git = ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t",
               "-c", "commit.gpgsign=false"]

    def git(*args):
        return subprocess.run(env_git + list(args), capture_output=True, text=True,
                              check=True).stdout

    git("init", "-q")
    git("config", "diff.fz.command", f"{shlex.quote(sys.executable)} -m fzc diff --git")
    (repo / ".gitattributes").write_text("*.fz diff=fz\n")
    (repo / "flc.fz").write_text(BASE)
    git("add", ".")
    git("commit", "-q", "-m", "base")
    (repo / "flc.fz").write_text(edit(("reaching    = gauss", "close = gauss"),
                                      ("D1 is reaching", "D1 is close"), ("0.8635", "0.9")))
    (repo / "new.fz").write_text(UNLABELLED)
    git("add", "-N", "new.fz")
    out = git("diff", "--ext-diff")
    assert "diff --fz a/flc.fz b/flc.fz" in out
    assert "  renamed term D1.reaching -> D1.close\n" in out
    assert "  changed parameter rule.1.alpha1: 0.8635 -> 0.9\n" in out
    assert "diff --fz a/new.fz b/new.fz\n--- /dev/null\n+++ b/new.fz\n" in out
    assert "  added system s: tsk 0; 1 input, 1 output, 3 rules" in out
    (repo / "flc.fz").write_text(REFORMATTED)
    assert "(no semantic change)" in git("diff", "--ext-diff", "flc.fz")


BLOCK_SETTINGS = """\
system s: tsk 0
  input x in [0, 1]
    a = gauss(0.2, 0.2)
    b = gauss(0.8, 0.2)
  output y in [0, 1]
  block one(u = x)
    and: min
    activation: highest 1
    rule 1: if u is a then y = 0.1
    rule 2: if u is b then y = 0.9
"""


def test_a_blocks_own_settings_are_changes():
    new = BLOCK_SETTINGS.replace("and: min", "and: product").replace("highest 1", "highest 2")
    got = {(c.action, c.what, c.old, c.new) for c in diff_files(parse(BLOCK_SETTINGS), parse(new))}
    assert got == {("changed", "one.and", "min", "product"),
                   ("changed", "one.activation", "highest 1", "highest 2")}
    gone = BLOCK_SETTINGS.replace("    activation: highest 1\n", "")
    (c,) = diff_files(parse(BLOCK_SETTINGS), parse(gone))
    assert (c.action, c.what, c.old) == ("removed", "one.activation", "highest 1")
    assert diff_files(parse(BLOCK_SETTINGS), parse(BLOCK_SETTINGS)) == []
