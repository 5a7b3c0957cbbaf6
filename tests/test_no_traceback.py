"""Whatever bytes come in, decode -> parse -> check raises nothing but FzError.

Random bytes, random text, token soup in the shape of a .fz file, and random
edits (delete, insert, replace, truncate) of valid files.
"""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fzc.check import check
from fzc.errors import FzError
from fzc.parse import decode, parse

from conftest import GOLDEN, RULES

SEEDS = [
    (GOLDEN / "errors" / "clean_with_everything.fz").read_text(encoding="utf-8"),
    (GOLDEN / "parse" / "mamdani.fz").read_text(encoding="utf-8"),
    (GOLDEN / "parse" / "two_systems.fz").read_text(encoding="utf-8"),
    (RULES / "flc1_select.fz").read_text(encoding="utf-8"),
]

TOKENS = [
    "system", "s", ":", "tsk", "0", "1", "mamdani", "classify", "input", "output", "domain",
    "let", "rule", "block", "mirror", "negate", "expect", "tune", "fix", "if", "then", "is",
    "and", "or", "not", "very", "with", "in", "of", "range", "[", "]", "(", ")", ",", "=",
    "|", "->", "~", "+-", "+", "-", "*", "/", "%", "nan", "inf", "1.5", "-2e3", "a", "b",
    "lo", "hi", "gauss", "linear", "constant", "discrete", "abs", "min", "clip", "x1",
    "\"doc\"", "`q n`", "#c", "m/s", "**", "a.*.center", "rule.*.y", "default", "yes",
    "\n", "\n  ", "\n    ", "\n      ", "\t", "\\\n",
]

SETTINGS = settings(max_examples=300, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def run(data: bytes) -> None:
    """decode, parse and check; FzError is the only way to say no."""
    try:
        text = decode(data, "fuzz.fz")
        f = parse(text, "fuzz.fz")
        for d in check(f, text, "fuzz.fz"):
            assert d.severity in ("error", "warning")
            d.render()
    except FzError as e:
        assert e.diagnostics and e.render()


@SETTINGS
@given(st.binary(max_size=400))
def test_random_bytes(data):
    run(data)


@SETTINGS
@given(st.text(max_size=300))
def test_random_text(text):
    run(_utf8(text))


def _utf8(text: str) -> bytes:
    return text.encode("utf-8", "replace")


@SETTINGS
@given(st.lists(st.sampled_from(TOKENS), max_size=80))
def test_token_soup(tokens):
    run(" ".join(tokens).encode("utf-8"))


_edit = st.tuples(st.sampled_from(["delete", "insert", "replace", "truncate"]),
                  st.floats(0, 1), st.integers(1, 12),
                  st.one_of(st.sampled_from(TOKENS), st.text(max_size=4)))


def _mutate(text: str, edits) -> str:
    for op, where, n, piece in edits:
        i = int(where * len(text))
        if op == "delete":
            text = text[:i] + text[i + n:]
        elif op == "insert":
            text = text[:i] + piece + text[i:]
        elif op == "replace":
            text = text[:i] + piece + text[i + n:]
        else:
            text = text[:i]
    return text


@SETTINGS
@given(st.sampled_from(SEEDS), st.lists(_edit, min_size=1, max_size=4))
def test_mutations_of_valid_files(seed, edits):
    run(_utf8(_mutate(seed, edits)))


def test_signed_number_over_two_lines_parses():
    text = "system s: tsk 0\n  input a in [-\n    2, 1]\n"
    f = parse(text)
    assert f.systems[0].input_decls[0].range.lo.value == -2


def test_quoted_setting_value_parses():
    f = parse('system s: tsk 0\n  and: "product"\n')
    assert f.systems[0].settings[0].quoted
