"""The semantic checker (fzc/check.py): golden diagnostics, the API, and robustness on random IR.

Golden cases live in tests/golden/errors: `NAME.fz` next to `NAME.expected`,
the exact rendered diagnostics (syntax errors included). Regenerate with
`FZC_UPDATE_GOLDEN=1 python3 -m pytest tests/test_check.py`, then read the diff.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

from fzc import ir, params
from fzc.check import check, check_or_raise, load_checked
from fzc.check_tune import match
from fzc.errors import Diagnostic, FzError
from fzc.parse import decode, parse

from conftest import GOLDEN, RULES, UPDATE

ERRORS = GOLDEN / "errors"
CASES = sorted(ERRORS.glob("*.fz"))


def diagnose(path: Path) -> list:
    """decode -> parse -> check, as `fzc check` does: every diagnostic of one file."""
    name = path.name
    try:
        text = decode(path.read_bytes(), name)
        return check(parse(text, name), text, name)
    except FzError as e:
        return e.diagnostics


def render(diags) -> str:
    return "".join(d.render() + "\n" for d in diags)


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_golden(path):
    got = render(diagnose(path))
    expected = path.with_suffix(".expected")
    if UPDATE:
        expected.write_text(got, encoding="utf-8")
    assert expected.exists(), f"no {expected.name}; run with FZC_UPDATE_GOLDEN=1"
    assert got == expected.read_text(encoding="utf-8")


def test_golden_coverage():
    """At least 40 error cases and 5 warning-only cases; each file's expectation is its own."""
    errors = warnings = 0
    for p in CASES:
        diags = diagnose(p)
        if any(d.severity == "error" for d in diags):
            errors += 1
        elif diags:
            warnings += 1
            assert p.stem.startswith("warn_"), p.name
    assert errors >= 40 and warnings >= 5, (errors, warnings)
    assert not [p for p in ERRORS.glob("*.expected") if not p.with_suffix(".fz").exists()]


# ---------------------------------------------------------------- the API

GOOD = """\
system s: tsk 0
  input a in [0, 10]
    lo = gauss(0, 4)
    hi = gauss(10, 4)
    mid = gauss(5, 4)
  output y in [0, 1]
  rule 1: if a is lo then y = 0
  rule 2: if a is hi then y = 1
"""


def test_check_returns_warnings_and_errors_in_source_order():
    text = GOOD.replace("rule 2: if a is hi", "rule 2: if b is hi")
    diags = check(parse(text), text, "x.fz")
    assert [(d.severity, d.line) for d in diags] == [
        ("warning", 4), ("warning", 5), ("error", 8)]
    assert diags[2].message == "undefined input 'b'"
    assert diags[2].path == "x.fz" and diags[2].col == 14


def test_check_or_raise_raises_only_the_errors():
    with pytest.raises(FzError) as e:
        check_or_raise(parse(GOOD + "  rule 3: if a is lo then z = 1\n"), GOOD, "x.fz")
    assert [d.severity for d in e.value.diagnostics] == ["error"]
    warnings = check_or_raise(parse(GOOD), GOOD, "x.fz")
    assert [d.message for d in warnings] == ["term 'mid' of 'a' is never used"]
    assert all(isinstance(d, Diagnostic) and d.severity == "warning" for d in warnings)


def test_load_checked():
    f, warnings = load_checked(GOOD, "x.fz")
    assert isinstance(f, ir.File) and f.systems[0].name == "s"
    assert len(warnings) == 1
    with pytest.raises(FzError) as e:
        load_checked(GOOD.replace("[0, 10]", "[10, 0]"), "x.fz")
    assert str(e.value).startswith("x.fz:2:")
    with pytest.raises(FzError):
        load_checked("system s: tsk 0\n  input\n", "x.fz")


@pytest.mark.parametrize("path", sorted(RULES.glob("*.fz")), ids=lambda p: p.stem)
def test_paper_rule_files_check_clean(path):
    text = path.read_text(encoding="utf-8")
    assert check(parse(text, path.name), text, path.name) == []


def test_did_you_mean_hints():
    text = GOOD.replace("rule 2: if a is hi", "rule 2: if a is hgi")
    (d,) = [d for d in check(parse(text), text) if d.severity == "error"]
    assert d.message == "'a' has no term 'hgi'" and d.hint == "did you mean 'hi'?"
    assert d.render().splitlines()[-2].endswith("^~~")


def test_every_diagnostic_has_a_place():
    """Each golden diagnostic points at a line of its file (a caret under real text)."""
    for p in CASES:
        for d in diagnose(p):
            assert d.line >= 1 and d.col >= 1, (p.name, d.message)
            assert d.source_line is not None, (p.name, d.message)


def test_three_systems_are_checked_apart():
    text = GOOD + GOOD.replace("system s", "system t") + GOOD.replace("system s", "system u") \
        .replace("then y = 1", "then q = 1")
    diags = [d for d in check(parse(text), text) if d.severity == "error"]
    assert [d.message for d in diags] == ["undefined output 'q'"]


# ---------------------------------------------------------------- parameters and patterns


def test_parameter_names_come_from_params():
    text = (RULES / "flc2.fz").read_text()
    system = parse(text).systems[0]
    names = [s.name for s in params.names(system)]
    assert "D1.r1.center" in names and "rule.10.alphan" in names
    assert len(names) == 5 * 10 * 2 + 20


@pytest.mark.parametrize("pattern,name,ok", [
    ("D1.*.center", "D1.r1.center", True),
    ("D1.*", "D1.r1.center", False),
    ("D1.**", "D1.r1.center", True),
    ("**", "D1.r1.center", True),
    ("**.center", "D1.r1.center", True),
    ("D1.**.r1.center", "D1.r1.center", True),
    ("r*.*.alpha*", "rule.3.alpha1", True),
    ("rule.*.alpha1", "rule.3.alpha1.D1", False),
    ("rule.*.alpha1.*", "rule.3.alpha1.D1", True),
    ("*1", "D1", True),
])
def test_match_agrees_with_params(pattern, name, ok):
    assert match(pattern, name) is ok
    assert params.pattern_regex(pattern).match(name) is ok


def test_many_double_stars_stay_fast():
    t = time.perf_counter()
    assert not match(".".join(["**"] * 60 + ["x"]), "a.b.c.d.e.f")
    assert time.perf_counter() - t < 1.0


def test_tuned_value_outside_its_bounds_names_the_parameter():
    text = GOOD + "  tune\n    rule.*.y in [0, 0.5]\n"
    (d,) = [d for d in check(parse(text), text) if d.severity == "error"]
    assert d.message == "bounds [0, 0.5] exclude the value 1 of s.rule.2.y"
    assert d.line == 8


def test_later_tune_lines_override_earlier_ones():
    # rule.*.y alone would exclude 1; the later line widens the bounds of rule.2.y
    text = GOOD + "  tune\n    rule.*.y in [0, 0.5]\n    rule.2.y in [0, 1]\n    fix rule.1.*\n"
    assert [d for d in check(parse(text), text) if d.severity == "error"] == []


# ---------------------------------------------------------------- robustness on random IR


def test_checker_survives_deep_nesting():
    cond = "not " * 300 + "a is lo"
    text = GOOD.replace("if a is lo then y = 0", f"if {cond} then y = 0")
    try:
        f = parse(text)
    except FzError:
        return
    check(f, text)


try:
    from strategies import files as ir_files
except Exception:  # pragma: no cover - the strategies module belongs to the formatter's tests
    ir_files = None


@pytest.mark.skipif(ir_files is None, reason="tests/strategies.py not available")
@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(f=ir_files() if ir_files is not None else None)
def test_checker_never_raises_on_random_ir(f):
    """IR the grammar can express, without spans or text: the checker still only reports."""
    for d in check(f, "", "x.fz"):
        assert d.severity in ("error", "warning")


def test_inputs_read_by_a_linear_output_term_are_used():
    text = ("system s: tsk 1\n  input a in [0, 1]\n    lo = gauss(0, 1)\n  input b in [0, 1]\n"
            "  output y in [0, 1]\n    l = linear(1, 2, 3)\n  rule 1: if a is lo then y is l\n")
    _, warnings = load_checked(text, "f.fz")
    assert warnings == []
    _, warnings = load_checked(text.replace("then y is l", "then y = 1"), "f.fz")
    assert any("input 'b' is never used" in w.message for w in warnings)


def _let_chain(n, rule_extra=""):
    lines = ["system s: tsk 0", "  input x in [0, 10]", "    lo = ramp(10, 0)",
             "  output y in [0, 1]", "  let c0 = x is lo"]
    lines += [f"  let c{i} = c{i - 1} and x is lo" for i in range(1, n)]
    lines += [f"  rule 1: if c{n - 1}{rule_extra} then y = 1",
              "  expect x = 1 -> y ~ 1 +- 0.01"]
    return "\n".join(lines) + "\n"


def test_named_conditions_nested_too_deep_are_an_error_at_the_let(tmp_path):
    """Each named condition is written out where it is read, so a chain of them nests
    as deep as it is long: past MAX_NEST (200) the compiler and lint would run out of
    recursion with no line; the checker says where instead. At the limit it all runs."""
    from fzc.check_rules import MAX_NEST

    text = _let_chain(MAX_NEST + 50)
    with pytest.raises(FzError) as e:
        check_or_raise(parse(text, "t.fz"), text, "t.fz")
    d = e.value.diagnostics[0]
    assert (d.line, d.col) == (5 + MAX_NEST, 7) and f"'c{MAX_NEST}' nests {MAX_NEST + 1}" \
        in d.message and len(e.value.diagnostics) == 1, e.value.render()
    text = _let_chain(MAX_NEST, " and x is lo")  # the lets at the limit, the rule past it
    with pytest.raises(FzError) as e:
        check_or_raise(parse(text, "t.fz"), text, "t.fz")
    assert "this rule's condition nests 201" in e.value.render()
    p = tmp_path / "ok.fz"
    p.write_text(_let_chain(MAX_NEST - 1, " and x is lo"))  # 200 deep: compiles and runs
    from click.testing import CliRunner

    from fzc.cli import main
    for cmd in (["test", str(p)], ["lint", str(p)]):
        r = CliRunner().invoke(main, cmd)
        assert r.exit_code in (0, 1) and "nests too deeply" not in r.output, (cmd, r.output)
    assert "1 passed" in CliRunner().invoke(main, ["test", str(p)]).output
