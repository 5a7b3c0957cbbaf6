"""The semantic diff: meaning, not text; renames told apart from edits."""

import shlex
import shutil
import subprocess
import sys

import pytest
from hypothesis import given, settings, strategies as st

from fzc import ir
from fzc.diff import Change, diff_files
from fzc.diff_output import git_driver, main_diff, render
from fzc.params import apply, slots
from fzc.parse import parse
from fzc.splice import format_number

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


def test_term_renamed_and_edited_is_removed_and_added():
    b = edit(("reaching    = gauss(10, 60)", "close = gauss(11, 60)"),
             ("D1 is reaching", "D1 is close"))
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
    assert rows(BASE, b) == [("block", "right.y1", "right.x1", "right.y1", "renamed")]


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


def test_tune_lines():
    b = edit(("fix dist.near.*", "fix dist.far.*\n    dist.near.* in range"))
    assert rows(BASE, b) == [
        ("tune", "#4", "fix dist.near.*", "fix dist.far.*", "changed"),
        ("tune", "#5", None, "dist.near.* in range", "added"),
    ]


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
