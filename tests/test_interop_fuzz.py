"""Whatever a foreign file holds, import raises nothing but FzError.

Random edits (insert a token, delete a span, copy a span elsewhere) of
fuzzylite's example FLL files and of FIS and FCL files made from them, run
through the whole import (read, convert, format, check).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fzc import interop
from fzc.errors import FzError

fl = pytest.importorskip("fuzzylite")

EXAMPLES = Path(fl.__file__).resolve().parent / "examples"
FLL = [p.read_text() for p in sorted(EXAMPLES.rglob("*.fll"))[::4]]
TOKENS = [" ", "\n", ":", "#", "(", ")", ",", ";", "..", ":=", "and", "or", "not", "very",
          "any", "is", "if", "then", "with", "nan", "inf", "-inf", "1e309", "0", "-1", "2.2",
          "'", "[", "]", "=", "|", "Triangle", "Linear", "Discrete", "Function", "term:",
          "rule:", "RULE", "TERM", "END_FUZZIFY", "RANGE", "(*", "*)", "\t", "\x00", "`", "é"]
SETTINGS = settings(max_examples=250, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _others(fmt):
    out = []
    for text in FLL:
        try:
            fz = interop.import_text(text, "x.fll").text
            out.append(interop.export_text(fz, fmt, lossy=True).text)
        except FzError:
            pass
    return out


SEEDS = {"fll": FLL, "fis": _others("fis"), "fcl": _others("fcl")}

edit = st.tuples(st.sampled_from(["insert", "delete", "copy"]), st.floats(0, 1),
                 st.floats(0, 1), st.sampled_from(TOKENS))


def mutate(text, edits):
    for op, a, b, tok in edits:
        i = int(a * len(text))
        j = min(len(text), i + 1 + int(b * 30))
        if op == "insert":
            text = text[:i] + tok + text[i:]
        elif op == "delete":
            text = text[:i] + text[j:]
        else:
            k = int(b * len(text))
            text = text[:i] + text[k:k + 25] + text[i:]
    return text


@pytest.mark.parametrize("fmt", ["fll", "fis", "fcl"])
@SETTINGS
@given(data=st.data())
def test_mutated_foreign_files_raise_only_fzerror(fmt, data):
    seed = data.draw(st.sampled_from(SEEDS[fmt]))
    text = mutate(seed, data.draw(st.lists(edit, min_size=1, max_size=6)))
    try:
        got = interop.import_text(text, "x." + fmt)
    except FzError as e:
        assert e.diagnostics and e.render()
    else:
        assert got.text.startswith("system ")
