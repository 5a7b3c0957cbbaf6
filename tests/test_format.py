"""The canonical formatter (fzc/format.py).

Golden pairs in tests/golden/format/ (`NAME.fz` messy input, `NAME.expected`
the canonical output; FZC_UPDATE_GOLDEN=1 rewrites the expected files -- check
each by eye), the two promises (idempotence and `parse(format(x)) == parse(x)`)
on every golden file, every rules/*.fz and random IR, the reusable pieces, and
xfail tests that pin down what the parser cannot read yet.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fzc import ir
from fzc.format import (KEYWORDS, format_expr, format_file, format_linear, format_name,
                        format_number, format_string, format_text)
from fzc.parse import parse, parse_with_comments

import strategies as S

HERE = Path(__file__).resolve().parent
GOLDEN = HERE / "golden" / "format"
UPDATE = bool(os.environ.get("FZC_UPDATE_GOLDEN"))
CASES = sorted(GOLDEN.glob("*.fz"))
RULES = sorted((HERE.parent / "rules").glob("*.fz"))

PROPS = settings(max_examples=200, deadline=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _comments(text):
    return Counter(c.text for c in parse_with_comments(text)[1])


# ---------------------------------------------------------------- golden files


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_golden(path):
    got = format_text(path.read_text(encoding="utf-8"), str(path))
    expected = path.with_suffix(".expected")
    if UPDATE:
        expected.write_text(got, encoding="utf-8")
    assert got == expected.read_text(encoding="utf-8")


def test_golden_folder_is_complete():
    assert len(CASES) >= 12
    assert sorted(p.stem for p in GOLDEN.glob("*.expected")) == [p.stem for p in CASES]


@pytest.mark.parametrize("path", CASES + RULES, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_idempotent_and_same_ir(path):
    src = path.read_text(encoding="utf-8")
    out = format_text(src, str(path))
    assert format_text(out) == out
    assert parse(out) == parse(src)
    assert _comments(out) == _comments(src)


@pytest.mark.parametrize("path", sorted(GOLDEN.glob("*.expected")), ids=lambda p: p.stem)
def test_expected_files_are_canonical(path):
    text = path.read_text(encoding="utf-8")
    assert format_text(text) == text


# ---------------------------------------------------------------- random IR


@PROPS
@given(S.files())
def test_random_ir_round_trips(f):
    text = format_file(f)
    assert parse(text) == f
    assert format_file(parse(text)) == text
    assert format_text(text) == text


@settings(PROPS, max_examples=100)
@given(S.files_with_comments())
def test_random_comments_and_blank_lines(case):
    f, src = case
    assert parse(src) == f
    out = format_text(src)
    assert parse(out) == f
    assert format_text(out) == out
    assert _comments(out) == _comments(src)
    assert "\n\n\n" not in out and not out.startswith("\n")


# ---------------------------------------------------------------- numbers, names, strings


@pytest.mark.parametrize("x, text", [
    (60.0, "60"), (0.1, "0.1"), (1e-07, "1e-7"), (1.5e-05, "1.5e-5"), (1e16, "1e16"),
    (-20.0, "-20"), (-0.5, "-0.5"), (0.0, "0"), (-0.0, "-0"), (1234567.0, "1234567"),
    (0.30000000000000004, "0.30000000000000004"), (5e-324, "5e-324"),
    (1.7976931348623157e308, "1.7976931348623157e308"),
    (math.nan, "nan"), (math.inf, "inf"), (-math.inf, "-inf"), (ir.Num(2.5), "2.5"), (3, "3"),
])
def test_format_number(x, text):
    assert format_number(x) == text


@given(st.floats())
def test_format_number_reads_back(x):
    text = format_number(x)
    y = float(text)
    assert y == x or (math.isnan(x) and math.isnan(y))
    assert len(text) <= len(repr(x))
    # and through the grammar's `number`
    got = parse(f"system s: tsk 0\n  k: {text}\n").systems[0].body[0].value
    assert got == ir.Num(x)


@pytest.mark.parametrize("name, text", [
    ("x1", "x1"), ("_a", "_a"), ("input", "`input`"), ("is", "`is`"), ("nan", "`nan`"),
    ("system", "`system`"), ("very", "`very`"), ("fix", "`fix`"), ("a b", "`a b`"),
    ("1a", "`1a`"), ("x-1", "`x-1`"), ("é", "`é`"), ("class", "class"),
])
def test_format_name(name, text):
    assert format_name(name) == text


@pytest.mark.parametrize("name", ["", "a`b", "a\nb"])
def test_format_name_refuses_what_cannot_be_written(name):
    with pytest.raises(ValueError):
        format_name(name)


def test_every_keyword_is_quoted():
    assert {"input", "if", "then", "and", "or", "not", "is", "nan", "inf", "tune"} <= KEYWORDS
    for k in KEYWORDS:
        assert format_name(k) == f"`{k}`"


@given(st.text(alphabet='ab "\\\n\t#`é', max_size=12))
def test_format_string_reads_back(s):
    text = f"system s: tsk 0\n  input x in [0, 1] {format_string(s)}\n"
    assert parse(text).systems[0].body[0].doc == s


# ---------------------------------------------------------------- expressions


def _is(v, t="T", *h):
    return ir.Is(v, t, h)


def test_format_expr_adds_needed_parentheses():
    a, b, c = _is("a"), _is("b"), _is("c")
    assert format_expr(ir.And((ir.Or((a, b)), c))) == "(a is T or b is T) and c is T"
    assert format_expr(ir.Or((ir.And((a, b)), c))) == "a is T and b is T or c is T"
    assert format_expr(ir.Not(ir.And((a, b)))) == "not (a is T and b is T)"
    assert format_expr(ir.Not(ir.Not(a))) == "not not a is T"
    x, y, z = ir.Var("x"), ir.Var("y"), ir.Var("z")
    assert format_expr(ir.BinOp("-", x, ir.BinOp("-", y, z))) == "x - (y - z)"
    assert format_expr(ir.BinOp("-", ir.BinOp("-", x, y), z)) == "x - y - z"
    assert format_expr(ir.BinOp("*", ir.BinOp("+", x, y), z)) == "(x + y)*z"
    assert format_expr(ir.BinOp("/", x, ir.BinOp("*", y, z))) == "x/(y*z)"
    assert format_expr(ir.Neg(ir.BinOp("+", x, y))) == "-(x + y)"
    assert format_expr(ir.Neg(ir.Neg(x))) == "--x"
    assert format_expr(ir.Call("max", (a, ir.Lit(ir.Num(2))))) == "max((a is T), 2)"
    assert format_expr(_is("input", "very", "not", "very")) == "`input` is not very `very`"


def test_format_expr_prints_parens_as_written():
    e = parse("system s: tsk 0\n  let c = ((a is T)) and (b)\n").systems[0].body[0].expr
    assert format_expr(e) == "((a is T)) and (b)"


def test_format_expr_literals():
    assert format_expr(ir.Lit(ir.Num(-0.0))) == "0"
    assert format_expr(ir.Lit(ir.Num(math.nan))) == "nan"
    assert format_expr(ir.Neg(ir.Lit(ir.Num(math.inf)))) == "-inf"


def test_format_linear():
    def t(c, v=None, implicit=False):
        return ir.LinTerm(ir.Num(c, implicit=implicit), v)
    assert format_linear([t(0.1), t(0.02, "x1"), t(-0.3, "x2")]) == "0.1 + 0.02*x1 - 0.3*x2"
    assert format_linear([t(1, "x", True), t(-1, "y", True), t(1, "z")]) == "x - y + 1*z"
    assert format_linear([t(-1, "x", True), t(-2)]) == "-x - 2"
    assert format_linear([t(-0.5)]) == "-0.5"
    assert format_linear([t(math.nan, "x"), t(-math.inf)]) == "nan*x - inf"
    assert format_linear([t(2, "is")]) == "2*`is`"


# ---------------------------------------------------------------- layout details


def test_empty_and_comment_only_files():
    assert format_text("") == ""
    assert format_text("\n\n") == ""
    assert format_text("  # a\n\n\n# b\n") == "# a\n\n# b\n"


def test_systems_are_separated_by_one_blank_line():
    f = parse("system a: tsk 0\n  k: 1\nsystem b: tsk 0\n  k: 2\n\n\n\nsystem c: tsk 0\n  k: 3\n")
    assert format_file(f) == ("system a: tsk 0\n  k: 1\n\nsystem b: tsk 0\n  k: 2\n\n"
                              "system c: tsk 0\n  k: 3\n")


def test_var_body_prints_settings_before_terms():
    src = "system a: tsk 0\n  output y in [0, 1]\n    t = constant(1)  # c\n    default: nan\n"
    assert format_text(src) == ("system a: tsk 0\n  output y in [0, 1]\n    default: nan\n"
                                "    t = constant(1)  # c\n")


def test_end_of_block_comments_keep_their_order_and_level():
    src = ("system a: tsk 0\n  input x in [0, 1]\n    t = ramp(0, 1)\n      # deep\n"
           "   # between\n  # body\n# top\n    # after top\n")
    out = format_text(src)
    assert out == ("system a: tsk 0\n  input x in [0, 1]\n    t = ramp(0, 1)\n    # deep\n"
                   "  # between\n  # body\n# top\n# after top\n")
    assert format_text(out) == out


def test_format_file_without_text_places_comments():
    src = ("# head\nsystem a: tsk 0\n\n\n  rule 1: if x is T  # inside\n    then y = 1  # end\n"
           "  # before 2\n  rule 2: if x is T then y = 2\n")
    f, comments = parse_with_comments(src)
    assert format_file(f, comments) == (
        "# head\nsystem a: tsk 0\n  # inside\n  rule 1: if x is T then y = 1  # end\n"
        "  # before 2\n  rule 2: if x is T then y = 2\n")
    assert format_file(f) == ("system a: tsk 0\n  rule 1: if x is T then y = 1\n"
                              "  rule 2: if x is T then y = 2\n")


def test_tune_patterns_that_would_continue_a_line_are_quoted():
    lines = (ir.TuneLine(("*.center",), False, "range"), ir.TuneLine(("with.x", "and"), True),
             ir.TuneLine(("fix",)), ir.TuneLine(("rule.*.y", "**")))
    f = ir.File((ir.System("s", "tsk", 0, (ir.Tune(lines),)),))
    text = format_file(f)
    assert text.splitlines()[3:] == ["    fix with.x, and", "    `fix`", "    rule.*.y, **"]
    assert parse(text) == f  # `*.center` is quoted while the layout reads it as a continuation


@pytest.mark.parametrize("written, pattern", [
    ("or.lo.*", "or.lo.*"), ("and.x", "and.x"), ("then.*.center", "then.*.center"),
    ("with.lo", "with.lo"), ("`front-left`.near.start", "front-left.near.start"),
    ("`ä x`.*", "ä x.*"), ("rule.`1 b`.y", "rule.1 b.y"), ("`or`.lo", "or.lo")])
def test_tune_patterns_naming_keywords_and_backquoted_names(written, pattern):
    # a line starting with a connective and a dot is a pattern, not a continuation;
    # a backquoted component may hold any character but a dot
    text = f"system s: tsk 0\n  rule 1: if x is T then y = 1\n  tune\n    {written}\n"
    f = parse(text)
    assert f.systems[0].body[-1].lines[0].patterns == (pattern,)
    again = format_file(f)
    assert parse(again) == f and format_file(parse(again)) == again


# ---------------------------------------------------------------- what the parser cannot read yet


def _bug(reason):
    return pytest.mark.xfail(strict=False, reason=reason)


def test_quoted_setting_value():
    f = ir.File((ir.System("s", "tsk", 0, (ir.Setting("note", 'a "b"', True),)),))
    assert parse(format_file(f)) == f


def test_approx_check_without_tolerance():
    f = ir.File((ir.System("s", "tsk", 0, (
        ir.Expect((("x", ir.Num(1)),), (ir.Check("y", "~", ir.Num(0.5)),)),)),))
    assert parse(format_file(f)) == f


def test_negative_leading_coefficient():
    f = ir.File((ir.System("s", "tsk", 1, (ir.Rule(None, ir.Is("x", "T"), (
        ir.Assign("y", (ir.LinTerm(ir.Num(-0.5), "x"), ir.LinTerm(ir.Num(1.0)))),)),)),))
    assert format_file(f).splitlines()[1] == "  rule: if x is T then y = -0.5*x + 1"
    assert parse(format_file(f)) == f


def test_unit_in_after_a_name():
    f = ir.File((ir.System("s", "tsk", 0, (ir.Input(("a",), domain="d", unit="in"),)),))
    assert parse(format_file(f)) == f


def test_setting_key_that_is_a_keyword():
    f = ir.File((ir.System("s", "tsk", 0, (ir.Setting("input", ir.Num(3)),)),))
    assert parse(format_file(f)) == f


def test_hand_written_tune_line_starting_with_star():
    parse("system s: tsk 0\n  tune\n    *.center in range\n")


def test_of_range_written_on_plain_bounds_is_kept_so_the_error_survives():
    """`x.g.center in [0, 10] of range` is an error ('of range' goes with
    percentages); formatting must not drop the words and make the file valid."""
    from fzc.check import check_or_raise
    from fzc.errors import FzError
    from fzc.format import format_text

    text = ("system s: tsk 0\n  input x in [0, 10]\n    g = gauss(5, 2)\n"
            "  output y in [0, 1]\n  rule 1: if x is g then y = 0.5\n"
            "  tune\n    x.g.center in [0,10]   of range\n")
    new = format_text(text, "t.fz")
    assert "    x.g.center in [0, 10] of range\n" in new
    for t in (text, new):
        with pytest.raises(FzError, match="'of range' goes with percentages"):
            check_or_raise(parse(t, "t.fz"), t, "t.fz")
    assert format_text(new, "t.fz") == new


def test_a_crlf_file_keeps_its_line_ends():
    """As black does: the first line's ending decides; fmt twice is fmt once, and a
    canonical CRLF file is left as it is (fmt --check passes)."""
    from fzc.format import format_text

    lf = format_text("system s: tsk 0  # c\n  input x in [0,1]\n    lo = ramp(1,0)\n")
    crlf = format_text("system s: tsk 0  # c\r\n  input x in [0,1]\r\n    lo = ramp(1,0)\r\n")
    assert "\r" not in lf and crlf == lf.replace("\n", "\r\n")
    assert format_text(crlf) == crlf
