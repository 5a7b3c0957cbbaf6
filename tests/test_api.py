"""The Python API of the README: load, parameters, write_back, compile."""

import numpy as np
import pytest

import fzc
from fzc import FzError

from conftest import GOLDEN, RULES

TWO = (GOLDEN / "parse" / "two_systems.fz").read_text()


def test_load_and_parameters():
    m = fzc.load(RULES / "flc2.fz")
    ps = list(m.parameters())
    assert len(ps) == 120 and all(p.tunable for p in ps)
    p = ps[0]
    assert p.name == "flc2.D1.r1.center" and p.bounds == (0.0, 500.0)
    assert p.value == 50.0
    assert len(list(m.parameters("flc2"))) == 120
    with pytest.raises(FzError, match="has no system 'flc3'"):
        list(m.parameters("flc3"))  # a misspelt system is an error, as compile gives


def test_write_back_changes_one_line_and_reloads():
    m = fzc.load(RULES / "flc2.fz")
    new = m.write_back({"flc2.rule.3.alpha1": 0.9125, "flc2.D1.r2.width": 77})
    a, b = m.text.splitlines(), new.splitlines()
    changed = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
    assert len(a) == len(b) and len(changed) == 2
    m2 = fzc.load_text(new)
    vals = {p.name: p.value for p in m2.parameters()}
    assert vals["flc2.rule.3.alpha1"] == 0.9125 and vals["flc2.D1.r2.width"] == 77
    assert m.write_back({}) == m.text
    with pytest.raises(FzError) as e:
        m.write_back({"flc2.rule.3.alpha": 1})
    assert "did you mean" in str(e.value)


def test_compile_needs_a_name_when_a_file_has_several_systems():
    m = fzc.load_text(TWO)
    with pytest.raises(FzError):
        m.compile()
    with pytest.raises(FzError) as e:
        m.compile("c")
    assert "did you mean" in str(e.value) or "no system" in str(e.value)
    k = m.compile("b")
    assert k.inputs == ("x", "z") and k.outputs == ("y",)


def test_kernel_single_and_batch_agree():
    m = fzc.load(RULES / "flc2.fz")
    k = m.compile()
    assert k.inputs == ("D1", "Dn", "v1", "vn", "dD") and k.outputs == ("alpha1", "alphan")
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.uniform(0, 500, 50), rng.uniform(0, 500, 50),
                         rng.uniform(0.5, 1.5, 50), rng.uniform(0.5, 1.5, 50),
                         rng.uniform(-500, 0, 50)])
    Y = k.batch(X)
    assert Y.shape == (50, 2)
    assert np.allclose(Y[7], k(X[7]))
    assert np.all((Y >= 0.5) & (Y <= 1.5))
    with pytest.raises(FzError):
        k([1, 2, 3])
    with pytest.raises(FzError):
        k.batch(np.zeros((3, 4)))


def test_load_errors_are_fzerrors(tmp_path):
    with pytest.raises(FzError):
        fzc.load(tmp_path / "missing.fz")
    with pytest.raises(FzError) as e:
        fzc.load_text("system s: tsk 0\n  input a in [1, 0]\n", "x.fz")
    assert str(e.value).startswith("x.fz:2:")


def test_reference_kernel_gives_each_rules_firing():
    """firing(X): each rule's degree times its weight, the numbers its weighted average
    is taken over (so the outputs can be rebuilt from them)."""
    text = ("system s: tsk 0\n  and: product\n  defuzzify: weighted_average\n"
            "  input x in [0, 10]\n    lo = gauss(0, 4)\n    hi = gauss(10, 4)\n"
            "  output y in [0, 1]\n    a = constant(0.2)\n    b = constant(0.9)\n"
            "  rule: if x is lo then y is a\n  rule: if x is hi then y is b with 0.5\n")
    k = fzc.load_text(text).compile(backend="reference")
    X = np.array([[0.0], [3.0], [10.0]])
    F = k.firing(X)
    x = X[:, 0]
    assert np.allclose(F, np.c_[np.exp(-(x / 4) ** 2), 0.5 * np.exp(-((x - 10) / 4) ** 2)])
    assert np.allclose(k.batch(X)[:, 0], (F @ [0.2, 0.9]) / F.sum(axis=1))
    with pytest.raises(FzError):
        k.firing(np.zeros((2, 3)))
