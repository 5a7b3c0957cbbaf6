"""The parameter table: names, counts, tune selectors, bounds, vectors."""

import numpy as np
import pytest


from fzc.errors import FzError, SourceMap
from fzc.params import ParamTable, apply, pattern_regex, resolve, slots
from fzc.parse import parse

from conftest import RULES

SRC = """\
system s: tsk 1
  domain d in [0, 10]
    near = gauss(2, 3)
    far = gauss(8, 3)
  input a, b: d
  input c in [-1, 1]
    lo = triangle(-1, -0.5, 0)
  output y in [0, 4]
  block blk(x = a)
    rule 1: if x is near then y = 1 + 0.5*x - c
  block m = mirror blk(x = b), negate y
  rule 2: if c is lo then y = 2 with 0.25
  tune
    d.*.center in range
    d.*.width in [10%, 50%] of range
    rule.*.y in [0, 4]
    rule.1.y.* in [-2, 2]
    fix d.far.center
"""


def table(text):
    f = parse(text)
    return resolve(f.systems[0], SourceMap(text))


def test_names_in_source_order_and_mirror_owns_none():
    names = [s.name for s in slots(parse(SRC).systems[0])]
    assert names == ["d.near.center", "d.near.width", "d.far.center", "d.far.width",
                     "c.lo.left", "c.lo.top", "c.lo.right",
                     "rule.1.y", "rule.1.y.x", "rule.1.y.c", "rule.2.y", "rule.2.weight"]


def test_tune_lines_select_and_bound():
    ps, errs = table(SRC)
    assert errs == []
    by = {p.local: p for p in ps}
    assert by["d.near.center"].tunable and by["d.near.center"].bounds == (0, 10)
    assert by["d.near.width"].bounds == pytest.approx((1.0, 5.0))
    assert not by["d.far.center"].tunable and by["d.far.center"].bounds == (8, 8)
    assert by["rule.1.y.c"].bounds == (-2, 2) and by["rule.1.y.c"].value == -1
    assert not by["c.lo.left"].tunable
    assert not by["rule.2.weight"].tunable
    assert all(p.name == "s." + p.local for p in ps)


def test_percent_of_range_for_positions_is_offset_from_low_end():
    text = SRC.replace("d.*.center in range", "d.*.center in [10%, 90%] of range")
    by = {p.local: p for p in table(text)[0]}
    assert by["d.near.center"].bounds == pytest.approx((1.0, 9.0))


@pytest.mark.parametrize("line,msg", [
    ("nosuch.*", "matches no parameter"),
    ("rule.1.y.x", "no default bounds"),
    ("rule.1.y in [3, 4]", "exclude the value 1"),
    ("rule.1.y in [2, 1]", "empty bounds"),
    ("rule.1.y.x in [10%, 20%]", "percentage"),
])
def test_tune_errors(line, msg):
    text = SRC.split("  tune\n")[0] + "  tune\n    " + line + "\n"
    ps, errs = table(text)
    assert errs and msg in errs[0].message, [e.message for e in errs]
    assert errs[0].line > 0


def test_glob_patterns():
    assert pattern_regex("rule.**").match("rule.1.y.x")
    assert not pattern_regex("rule.**").match("ruler.1")
    assert pattern_regex("**.width").match("d.near.width")
    assert not pattern_regex("*.width").match("d.near.width")
    assert pattern_regex("d.n*.c*").match("d.near.center")


def test_vector_round_trip_and_apply():
    f = parse(SRC)
    t = ParamTable.of(f.systems)
    v = t.vector()
    assert len(v) == 12 and t.tunable.sum() == 7
    d = t.to_dict(v * 2)
    assert np.array_equal(t.from_dict(d), v * 2)
    s2 = apply(f.systems[0], {"s.rule.2.y": 3.5, "d.near.center": 4})
    by = {s.name: s.num.value for s in slots(s2)}
    assert by["rule.2.y"] == 3.5 and by["d.near.center"] == 4
    assert f.systems[0] != s2
    with pytest.raises(FzError):
        apply(f.systems[0], {"rule.9.y": 1})
    with pytest.raises(FzError):
        t.to_dict(v[:3])


def test_paper_controllers_have_the_papers_parameter_counts():
    counts = {}
    for name in ("flc1_avoid.fz", "flc1_select.fz", "flc2.fz"):
        f = parse((RULES / name).read_text())
        ps, errs = resolve(f.systems[0])
        assert errs == []
        counts[name] = sum(p.tunable for p in ps)
    assert counts["flc1_avoid.fz"] == 100
    assert counts["flc2.fz"] == 120
    assert counts["flc1_select.fz"] == 12
