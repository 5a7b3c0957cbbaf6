"""Write-back: only the changed numbers' characters change."""

import math

import pytest
from hypothesis import given, settings, strategies as st

from fzc.params import slots
from fzc.parse import parse
from fzc.splice import format_number, splice

from conftest import RULES

SRC = """\
# header comment
system s: tsk 1   # trailing
  input a, b in [0, 10]  "doc"
    near = gauss(2, 3)     # aligned
    far  = gauss( 8 ,3e0 )
  output y in [0, 4]
  rule 1: if a is near
          and b is far then y = -0.5 + 0.25*a
              - b   # continued
  rule 2: if a is far then y = 2 with 0.5
"""


def nums(text):
    return {s.name: s.num for s in slots(parse(text).systems[0])}


def test_noop_write_back_is_byte_identical():
    n = nums(SRC)
    assert splice(SRC, [(x, x.value) for x in n.values()]) == SRC


@pytest.mark.parametrize("path", sorted(RULES.glob("*.fz")), ids=lambda p: p.name)
def test_noop_write_back_of_rule_files(path):
    text = path.read_text()
    f = parse(text)
    changes = [(s.num, s.num.value) for sy in f.systems for s in slots(sy)]
    assert splice(text, changes) == text


def changed_lines(a, b):
    la, lb = a.splitlines(), b.splitlines()
    assert len(la) == len(lb)
    return [i for i, (x, y) in enumerate(zip(la, lb)) if x != y]


@pytest.mark.parametrize("name,value,line", [
    ("near.center", 2.5, "    near = gauss(2.5, 3)     # aligned"),
    ("far.width", 0.1, "    far  = gauss( 8 ,0.1 )"),
    ("rule.1.y", 1.0, "          and b is far then y = 1 + 0.25*a"),
    ("rule.1.y.a", -0.75, "          and b is far then y = -0.5 - 0.75*a"),
    ("rule.1.y.b", 2.0, "              + 2*b   # continued"),
    ("rule.1.y.b", 1.0, "              + b   # continued"),
    ("rule.2.weight", 0.125, "  rule 2: if a is far then y = 2 with 0.125"),
])
def test_one_change_changes_one_line(name, value, line):
    key = {"near.center": "a.near.center", "far.width": "a.far.width"}.get(name, name)
    new = splice(SRC, [(nums(SRC)[key], value)])
    (i,) = changed_lines(SRC, new)
    assert new.splitlines()[i] == line
    assert nums(new)[key].value == value


def test_signs_flip_correctly_in_sums():
    new = splice(SRC, [(nums(SRC)["rule.1.y.a"], -3.0), (nums(SRC)["rule.1.y"], 0.5)])
    by = nums(new)
    assert by["rule.1.y"].value == 0.5 and by["rule.1.y.a"].value == -3.0
    assert by["rule.1.y.b"].value == -1.0


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False, width=64))
def test_format_number_reads_back_exactly(x):
    s = format_number(x)
    assert float(s) == x
    assert len(s) <= len(repr(x))


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False), min_size=7, max_size=7))
def test_any_values_write_back_and_read_back(values):
    n = nums(SRC)
    keys = ["a.near.center", "a.near.width", "rule.1.y", "rule.1.y.a", "rule.1.y.b",
            "rule.2.y", "a.far.center"]
    new = splice(SRC, [(n[k], v) for k, v in zip(keys, values)])
    back = nums(new)
    for k, v in zip(keys, values):
        assert back[k].value == v or (v == 0 and back[k].value == 0)
    assert new.count("\n") == SRC.count("\n")
    assert "# continued" in new and "# header comment" in new


def test_format_number_examples():
    assert [format_number(x) for x in (60.0, 0.1, -2.5, 1e-7, 1e16, math.nan, -math.inf)] == [
        "60", "0.1", "-2.5", "1e-7", "1e16", "nan", "-inf"]


def test_write_back_refuses_what_would_not_load():
    """Module.write_back's text always loads: a value that is not a number, or one
    that makes a file fzc refuses (a NaN constant, a weight above 1), is an FzError."""
    import fzc
    from fzc.errors import FzError

    m = fzc.load(RULES / "flc2.fz")
    ok = m.write_back({"flc2.rule.1.alpha1": 0.9})
    assert "alpha1" in ok and fzc.load_text(ok).systems  # it loads
    for values, message in (({"flc2.rule.1.alpha1": math.nan}, "finite number, not nan"),
                            ({"flc2.rule.1.alpha1": math.inf}, "finite number, not inf"),
                            ({"flc2.rule.1.alpha1": "0.9"}, "'0.9' is not a number"),
                            ({"flc2.rule.1.alpha1": None}, "None is not a number"),
                            ([("flc2.rule.1.alpha1", 0.9)], "not list")):
        with pytest.raises(FzError, match=message):
            m.write_back(values)
    w = fzc.load_text("system s: tsk 0\n  input x in [0, 1]\n    a = ramp(0, 1)\n  output y\n"
                      "  rule 1: if x is a then y = 1 with 0.5\n  tune\n    rule.1.weight in [0, 1]\n")
    with pytest.raises(FzError, match="weight must be in"):
        w.write_back({"s.rule.1.weight": 2.0})
