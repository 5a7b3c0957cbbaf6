"""Parser: golden IR dumps, layout rules (indentation, continuation lines), spans."""

import pprint

import pytest

from fzc import ir
from fzc.errors import FzError
from fzc.format import format_file
from fzc.parse import parse, parse_with_comments

from conftest import GOLDEN, RULES, UPDATE

CASES = sorted((GOLDEN / "parse").glob("*.fz"))


def dump(f: ir.File) -> str:
    return pprint.pformat(f, width=100, sort_dicts=False) + "\n"


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_parse_golden(path):
    got = dump(parse(path.read_text(), path.name))
    exp = path.with_suffix(".ir")
    if UPDATE or not exp.exists():
        exp.write_text(got)
    assert got == exp.read_text()


def test_there_are_parse_goldens():
    assert len(CASES) >= 4


@pytest.mark.parametrize("path", sorted(RULES.glob("*.fz")), ids=lambda p: p.name)
def test_rule_files_parse(path):
    f = parse(path.read_text(), str(path))
    assert f.systems


def one_system(body: str) -> ir.System:
    return parse("system s: tsk 0\n" + body).systems[0]


def test_continuation_lines_join_a_rule():
    s = one_system(
        "  input a in [0, 1]\n    lo = gauss(0, 1)\n"
        "  output y in [0, 1]\n"
        "  rule 1: if a is lo\n"
        "          and a is lo\n"
        "    then y = 1\n")
    (rule,) = [i for i in s.body if isinstance(i, ir.Rule)]
    assert isinstance(rule.condition, ir.And) and len(rule.condition.operands) == 2
    assert rule.consequents[0].terms[0].coef.value == 1.0


def test_continuation_after_operator_and_inside_brackets():
    s = parse("system s: tsk 1\n  input a in [0, 1]\n    lo = gauss(0,\n 1)\n"
              "  output y in [0, 1]\n  rule 1: if a is lo then y = 1 +\n 2*a\n").systems[0]
    (rule,) = [i for i in s.body if isinstance(i, ir.Rule)]
    assert [t.var for t in rule.consequents[0].terms] == [None, "a"]


def test_comments_are_collected_with_positions():
    f, comments = parse_with_comments("# head\nsystem s: tsk 0  # tail\n  and: min\n")
    assert [(c.text, c.line, c.own_line) for c in comments] == [("# head", 1, True), ("# tail", 2, False)]
    assert f.systems[0].setting("and") == "min"


def test_keywords_are_names_where_a_name_is_expected():
    s = parse("system s: classify\n  input input in [0, 1]\n    rule = gauss(0, 1)\n"
              "  output output: a | b\n  rule 1: if input is rule then output is a\n").systems[0]
    assert s.input_names == ("input",)
    assert s.input_decls[0].terms[0].name == "rule"


def test_backquoted_names():
    s = parse("system s: tsk 0\n  input `if` in [0, 1]\n    `then` = gauss(0, 1)\n").systems[0]
    assert s.input_names == ("if",) and s.input_decls[0].terms[0].name == "then"


def test_backquoted_rule_labels():
    text = ("system s: classify\n  input x in [0, 1]\n    lo = ramp(1, 0)\n  output y: a | b\n"
            "  rule `if`: if x is lo then y is a\n  rule `7`: if x is lo then y is b\n")
    rules = [i for i in parse(text).systems[0].body if isinstance(i, ir.Rule)]
    assert [r.label for r in rules] == ["if", "7"]
    assert text[rules[0].label_span.start:rules[0].label_span.end] == "`if`"
    assert format_file(parse(text)).count("rule `if`:") == 1
    assert "rule 7:" in format_file(parse(text))


def test_numbers_keep_raw_text_and_spans():
    text = "system s: tsk 0\n  input a in [0, 1]\n    t = gauss(-2.50, 1e1)\n"
    t = parse(text).systems[0].input_decls[0].terms[0]
    assert [a.value for a in t.args] == [-2.5, 10.0]
    assert [a.raw for a in t.args] == ["-2.50", "1e1"]
    assert [text[a.span.start:a.span.end] for a in t.args] == ["-2.50", "1e1"]
    assert t.args[0].span.line == 3 and t.args[0].span.col == 15


def test_linear_terms_carry_signs_and_binary_roles():
    text = ("system s: tsk 1\n  input a, b in [0, 1]\n  output y in [0, 1]\n"
            "  rule 1: if a is a then y = -0.1 + 0.2*a - b\n")
    r = [i for i in parse(text).systems[0].body if isinstance(i, ir.Rule)][0]
    terms = r.consequents[0].terms
    assert [(t.coef.value, t.var, t.coef.binary, t.coef.implicit) for t in terms] == [
        (-0.1, None, False, False), (0.2, "a", True, False), (-1.0, "b", True, True)]
    assert [t.coef.raw for t in terms] == ["-0.1", "+ 0.2", "- "]


def test_equality_ignores_layout_and_spelling():
    a = parse("system s: tsk 0\n  input a in [0, 1]\n    t = gauss(60, 0.5)\n")
    b = parse("# c\nsystem   s :  tsk 0\n\n  input a in [0.0,1]   # x\n    t=gauss( 6e1 ,.5 )\n")
    assert a == b


def test_nonlinear_consequent_is_an_error_at_its_place():
    with pytest.raises(FzError) as e:
        parse("system s: tsk 1\n  input a in [0, 1]\n  output y in [0, 1]\n"
              "  rule 1: if a is t then y = a*a\n", "f.fz")
    assert str(e.value).startswith("f.fz:4:")
    assert "linear" in str(e.value)


@pytest.mark.parametrize("text,where", [
    ("system s: tsk 0\n  rule 1: if a is then y = 1\n", "2:19"),
    ("system s: tsk 0\n    input a in [0, 1]\n  output y in [0, 1]\n", "3:"),
    ("system s: tsk 0\n  input a in [0, 1\n", "2:18"),
    ("  system s: tsk 0\n", "1:3"),
    ("system s: tsk 0\n  input a in [0, 1] $\n", "2:21"),
])
def test_syntax_errors_point_at_the_place(text, where):
    with pytest.raises(FzError) as e:
        parse(text, "f.fz")
    assert str(e.value).startswith(f"f.fz:{where}"), str(e.value)


@pytest.mark.parametrize("text, where", [
    # an over-indented set, after a comment and a blank line: at the set, not at the
    # end of the line before
    ("system s: tsk 0\n  input x in [0, 10]\n    lo = ramp(10, 0)  # c\n\n      hi = ramp(0, 10)\n"
     "  output y in [0, 1]\n  rule 1: if x is lo then y = 0\n", (5, 7)),
    ("system s: tsk 0\n  input x in [0, 10]\n    lo = ramp(10, 0)\n  output y in [0, 1]\n"
     "  rule 1: if x is lo then y = 0\n    rule 2: if x is lo then y = 1\n", (6, 5)),
])
def test_unexpected_indentation_points_at_the_indented_line(text, where):
    with pytest.raises(FzError) as e:
        parse(text, "t.fz")
    d = e.value.diagnostics[0]
    assert d.message.startswith("unexpected indentation") and (d.line, d.col) == where, d.render()


@pytest.mark.parametrize("expr, line", [
    ("let d = " + " + ".join(["x"] * 20000), 5),  # flat, but a left-deep tree
    ("rule 1: if " + "not " * 3000 + "x is lo then y = 1", 5),
])
def test_an_expression_too_deep_to_parse_is_reported_at_its_line(expr, line):
    text = ("system s: tsk 0\n  input x in [0, 10]\n    lo = ramp(10, 0)\n"
            f"  output y in [0, 1]\n  {expr}\n  rule 9: if x is lo then y = 0\n")
    with pytest.raises(FzError) as e:
        parse(text, "t.fz")
    d = e.value.diagnostics[0]
    assert d.message.startswith("this expression is too deep to parse") and d.line == line


@pytest.mark.parametrize("digits", ["\u0661", "\uff11", "\u0967"])  # Arabic-Indic, fullwidth, Devanagari one
def test_numbers_are_ascii_digits_only(digits):
    """Python's \\d and float() take any script's digits; fzc's numbers, as its CSV
    reader's, are 0-9 (a look-alike digit is an error at its place, not a value)."""
    text = f"system s: tsk 0\n  input a in [0, {digits}]\n"
    with pytest.raises(FzError) as e:
        parse(text, "d.fz")
    assert str(e.value).startswith("d.fz:2:18: error: unexpected character"), str(e.value)
