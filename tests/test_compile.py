"""The compiler's API and machinery: kernels, parameters as arrays, population
evaluation, the on-disk cache, `# fz:LINE` marks, numba callers, the standalone
export and the `fzc compile` command. (Agreement with the reference evaluator
on every construct: tests/test_differential.py.)"""

import math
import os
import subprocess
import sys
import textwrap
import threading

import re

import numpy as np
import pytest
from click.testing import CliRunner

import fzc
from fzc import FzError
from fzc.cli import main
from fzc.compile import ReferenceKernel, kernel_source
from fzc.compile import kernel as kernel_mod
from fzc.compile.kernel import Kernel
from fzc.compile.prelude import pexp32, pexp64

from conftest import GOLDEN, ROOT, RULES

SMALL = """\
system tiny: tsk 0
  input x in [0, 10]
    lo = gauss(2, 3)
    hi = gauss(8, 3)
  input y in [0, 1]
    mid = triangle(0, 0.5, 1)
  output z in [0, 1]
    default: 0.5
  rule 1: if x is lo and y is mid then z = 0.2
  rule 2: if x is hi then z = 0.9
"""


def flc2_inputs(n, seed=0):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0, 500, n), rng.uniform(0, 500, n),
                            rng.uniform(0.5, 1.5, n), rng.uniform(0.5, 1.5, n),
                            rng.uniform(-500, 0, n)])


@pytest.fixture(scope="module")
def flc2():
    m = fzc.load(RULES / "flc2.fz")
    return m, m.compile()


# ---------------------------------------------------------------- kernels


def test_compile_gives_a_compiled_kernel_and_the_reference_on_request(flc2):
    m, k = flc2
    assert isinstance(k, Kernel) and k.dtype == np.float64
    assert k.inputs == ("D1", "Dn", "v1", "vn", "dD") and k.outputs == ("alpha1", "alphan")
    assert k.param_names == tuple(p.name for p in m.parameters())
    assert np.array_equal(k.theta, [p.value for p in m.parameters()])
    assert isinstance(m.compile(backend="reference"), ReferenceKernel)
    with pytest.raises(FzError):
        m.compile(backend="gpu")
    with pytest.raises(FzError):
        m.compile(dtype="float16")


def test_wrong_shapes_are_fzerrors(flc2):
    _, k = flc2
    for bad in ([1, 2, 3], np.zeros((1, 5)), np.zeros(6)):
        with pytest.raises(FzError):
            k(bad)
    with pytest.raises(FzError):
        k.batch(np.zeros((3, 4)))
    with pytest.raises(FzError):
        k.batch(np.zeros(5))
    with pytest.raises(FzError):
        k.population(np.zeros((3, 5)), np.zeros((2, 119)))
    with pytest.raises(FzError):
        k.with_params(np.zeros(3))
    with pytest.raises(FzError):
        k.with_params({"flc2.no.such": 1.0})


def test_what_is_not_real_numbers_is_an_fzerror_not_nan(flc2):
    """numpy turns None into NaN, drops an imaginary part and refuses ragged lists
    deep inside; a kernel says what is wrong instead (and a read-only vector, from
    np.frombuffer, is taken, not refused by call_nb's signature)."""
    m, k = flc2
    x = np.array([40, 400, 1.4, 0.6, -360.0])
    ro = np.frombuffer(x.tobytes())
    assert not ro.flags.writeable and np.array_equal(k(ro), k(x))
    assert np.array_equal(k.batch(ro[None]), k.batch(x[None]))
    for kern in (k, m.compile(backend="reference")):
        for bad, message in (([], "got shape (0,)"), (None, "not None"), (1.0, "got shape ()"),
                             (["a"] * 5, "not text"), (x + 1j, "not complex numbers"),
                             ((v for v in x), "not objects"), ([1, 2, None, 4, 5], "not objects")):
            with pytest.raises(FzError, match=re.escape(message)):
                kern(bad)
        for bad in ([[1, 2, 3, 4, 5], [3]], [[None] * 5]):
            with pytest.raises(FzError, match="inputs must be"):
                kern.batch(bad)
    with pytest.raises(FzError, match="the value of 'rule.1.alpha1' must be real numbers"):
        k.with_params({"rule.1.alpha1": "x"})
    with pytest.raises(FzError, match="must be one number"):
        k.with_params({"rule.1.alpha1": [1, 2]})
    with pytest.raises(FzError, match="the parameters must be real numbers"):
        k(x, theta=[None] * len(k.theta))


def test_single_batch_serial_and_parallel_agree(flc2):
    _, k = flc2
    X = flc2_inputs(kernel_mod.PARALLEL_MIN + 777)
    Y = k.batch(X)
    assert Y.shape == (X.shape[0], 2)
    assert np.array_equal(Y, k.batch(X, parallel=False))
    assert np.array_equal(Y, k.batch(X, parallel=True))
    for i in (0, 1, 4096, X.shape[0] - 1):
        assert np.array_equal(k(X[i]), Y[i])
        assert np.array_equal(k(list(X[i])), Y[i])
    assert np.array_equal(k(np.asfortranarray(X)[3]), Y[3])  # a strided row
    assert k.batch(np.zeros((0, 5))).shape == (0, 2)
    x = X[7].copy()
    y1 = k(x)
    y1[:] = -1  # results are fresh arrays
    assert np.array_equal(k(x), Y[7])


def test_single_call_takes_any_array_like_and_refuses_wrong_shapes(flc2):
    m, k = flc2
    X = flc2_inputs(20)
    Y = k.batch(X)
    assert np.array_equal(k(X[3].astype(np.float32)), k.batch(X[3:4].astype(np.float32))[0])
    assert np.array_equal(k(X[4].astype(np.int64)), k.batch(X[4:5].astype(np.int64))[0])
    assert np.array_equal(k(tuple(X[5])), Y[5])
    for bad in (X[:2], X[0][:4], np.append(X[0], 1.0)):
        with pytest.raises(FzError, match="expected 5 inputs"):
            k(bad)
    k.warm()  # after calls: compiling again is a no-op, not an error
    assert np.array_equal(k.with_params(k.theta).warm()(X[2]), Y[2])
    k32 = m.compile(dtype="float32")
    y32 = k32(X[6])  # float64 input to a float32 kernel: converted
    assert y32.dtype == np.float32
    assert np.array_equal(y32, k32.batch(X[6:7].astype(np.float32))[0])


def test_no_rule_firing_gives_the_default_not_a_division_by_zero():
    m = fzc.load_text(SMALL)
    k = m.compile()
    far = np.array([1e6, 0.5])  # every membership underflows to 0
    assert k(far)[0] == 0.5
    assert np.isnan(fzc.load(RULES / "flc2.fz").compile()(np.full(5, 1e6))).all()
    assert np.isnan(k(np.array([np.nan, 0.5]))[0])  # a NaN input that rule 1 reads


def test_new_parameter_values_never_recompile(flc2):
    m, k = flc2
    X = flc2_inputs(50)
    values = {"flc2.rule.3.alpha1": 0.9125, "flc2.D1.r2.width": 77.0, "flc2.dD.r5.center": -90}
    m2 = fzc.load_text(m.write_back(values), "flc2b.fz")
    k2 = m2.compile()
    assert k2.path == k.path  # same structure: the same cached module
    k3 = k.with_params(values)
    assert np.array_equal(k3.theta, k2.theta)
    assert np.allclose(k3.batch(X), k2.batch(X), rtol=0, atol=0)
    assert np.array_equal(k(X[0], theta=k2.theta), k2(X[0]))
    assert np.array_equal(k.batch(X, theta=k2.theta), k2.batch(X))
    assert not np.array_equal(k.batch(X), k2.batch(X))


def test_population_rows_are_separate_calls_with_each_theta(flc2):
    _, k = flc2
    rng = np.random.default_rng(2)
    X = flc2_inputs(3000, seed=3)
    Theta = k.theta * rng.uniform(0.8, 1.2, (5, k.theta.size))
    Y = k.population(X, Theta)
    assert Y.shape == (5, 3000, 2)
    for p in range(5):
        assert np.array_equal(Y[p], k.with_params(Theta[p]).batch(X))
    assert k.population(X, Theta[:0]).shape == (0, 3000, 2)


def test_float32_on_request(flc2):
    m, k = flc2
    k32 = m.compile(dtype="float32")
    assert k32.dtype == np.float32 and k32.theta.dtype == np.float32
    X = flc2_inputs(100)
    Y = k32.batch(X)
    assert Y.dtype == np.float32
    assert np.allclose(Y, k.batch(X), rtol=1e-5, atol=1e-5)
    assert "np.float32" in k32.source and k32.path != k.path


def test_polynomial_exp_error_bounds():
    a = np.concatenate([np.linspace(-745, 709.7, 200001), [0.0, -0.0, 1e-300, -1e-300]])
    got = np.array([pexp64(v) for v in a[::7]])
    want = np.exp(a[::7])
    ulp = np.spacing(np.maximum(want, 5e-324))
    assert np.max(np.abs(got - want) / ulp) <= 2
    for v, w in ((np.nan, np.nan), (-np.inf, 0.0), (np.inf, np.inf), (-800.0, 0.0), (710.5, np.inf)):
        assert pexp64(v) == w or (math.isnan(w) and math.isnan(pexp64(v)))
    b = np.linspace(-87, 88, 20001, dtype=np.float32)
    got32 = np.array([pexp32(v) for v in b])
    assert np.max(np.abs(got32 - np.exp(b.astype(float))) / np.exp(b.astype(float))) < 4e-7
    assert math.isnan(pexp32(np.float32("nan"))) and pexp32(np.float32(-np.inf)) == 0


def test_kernels_are_callable_from_numba_code(flc2):
    from numba import njit

    _, k = flc2
    single, into = k.single_nb, k.evaluate_into_nb

    @njit
    def loop(X, theta, aux, W):
        out = np.empty((X.shape[0], 2))
        y = np.empty(2)
        for i in range(X.shape[0]):
            into(X[i], theta, aux, y, W)
            out[i] = y
        return out, single(X[0], theta)

    X = flc2_inputs(20)
    Y, y0 = loop(X, k.theta, k.aux, np.empty(k.workspace_size))
    assert np.array_equal(Y, k.batch(X)) and np.array_equal(y0, Y[0])


# ---------------------------------------------------------------- source and cache


def test_source_is_deterministic_marked_and_free_of_parameter_values(flc2):
    m, k = flc2
    src = kernel_source(m.system())
    assert src == k.source == kernel_source(fzc.load(RULES / "flc2.fz").system())
    lines = (RULES / "flc2.fz").read_text().splitlines()
    head = next(i for i, ln in enumerate(lines, 1) if ln.startswith("system flc2"))
    rule3 = next(i for i, ln in enumerate(lines, 1) if ln.startswith("  rule 3:"))
    assert f"# fz:+{rule3 - head} rule 3" in src  # lines after the system's header
    assert "0.55" not in src and "450" not in src  # values live in theta, not in the code
    # the same system further down its file (a header comment written above it, as
    # `fzc tune` writes) is the same text: the same cached module, no new compile
    moved = fzc.load_text("# tuned\n# by hand\n\n" + (RULES / "flc2.fz").read_text(), "m.fz")
    assert kernel_source(moved.system()) == src
    assert moved.compile().path == k.path
    # a standalone export marks the file's own lines
    from fzc.compile.export import export_source

    assert f"# fz:{rule3} rule 3" in export_source(m, m.system())


def _call_nb_text(src):
    start = src.index("def call_nb(")
    return src[start:src.index("\n\n\n", start)]


def test_k_of_x_writes_out_short_tables_and_loops_over_long_ones(flc2):
    """The row path (rowpath.py) writes out flc2's 50 Gaussian entries but keeps the
    loop over a table longer than 64 (3 inputs x 22 rules: 66), which numba would
    otherwise take minutes to compile for a large rule base; either way k(x) gives
    k.batch's bits."""
    m, k = flc2
    short = _call_nb_text(k.source)
    assert "_Q_SQUARE[k" not in short and short.count("t = (") == 50
    rng = np.random.default_rng(3)
    lines = ["system wide: tsk 0", "  and: product"]
    for i in range(3):
        lines += [f"  input x{i} in [0, 10]"] + [f"    s{j} = gauss({2.5 * j}, 2)" for j in range(5)]
    lines.append("  output y in [0, 1]")
    lines += [f"  rule {r + 1}: if " + " and ".join(f"x{i} is s{r // 5 ** i % 5}" for i in range(3))
              + f" then y = {rng.uniform():.3f}" for r in range(22)]  # 22 different rules
    wide = fzc.load_text("\n".join(lines) + "\n", "wide.fz")
    kw = wide.compile()
    long_ = _call_nb_text(kw.source)
    assert "for k in range(_Q_SQUARE.shape[0]):" in long_ and long_.count("t = (") == 2
    X = rng.uniform(0, 10, (40, 3))
    single = np.array([kw(x) for x in X])
    assert np.array_equal(single, kw.batch(X))
    assert np.allclose(single, ReferenceKernel(wide.system()).batch(X), rtol=1e-12, atol=1e-12)


def test_cache_hit_and_atomic_shared_files(tmp_path, monkeypatch):
    """A second process loads the machine code from the cache; new parameter values
    make no new file; two processes compiling at once share one file."""
    monkeypatch.setenv("FZC_CACHE_DIR", str(tmp_path))
    src = tmp_path / "tiny.fz"
    src.write_text(SMALL)
    script = textwrap.dedent("""
        import sys, numpy as np, fzc
        k = fzc.load(sys.argv[1]).compile()
        y = k(np.array([2.0, 0.5]))
        hits = sum(f.stats.cache_hits.get(s, 0) for f, _ in k.signatures()[:5]
                   for s in f.signatures)
        print(repr(float(y[0])), hits)
    """)
    run = lambda path: subprocess.Popen([sys.executable, "-c", script, str(path)],
                                        stdout=subprocess.PIPE, text=True, cwd=str(ROOT))
    a, b = run(src), run(src)  # at once
    out_a, out_b = a.communicate(timeout=300)[0].split(), b.communicate(timeout=300)[0].split()
    assert a.returncode == 0 and b.returncode == 0 and out_a[0] == out_b[0]
    files = sorted(p.name for p in tmp_path.glob("k_*.py"))
    assert len(files) == 1 and not list(tmp_path.glob(".k_*"))  # no temporary left over
    m = fzc.load(src)
    (tmp_path / "tiny2.fz").write_text(m.write_back({"tiny.rule.2.z": 0.7, "tiny.x.lo.center": 3}))
    c = run(tmp_path / "tiny2.fz")
    out_c = c.communicate(timeout=300)[0].split()
    assert int(out_c[1]) >= 2, out_c  # loaded, not compiled
    assert sorted(p.name for p in tmp_path.glob("k_*.py")) == files


def test_write_once_keeps_the_first_file(tmp_path):
    path = tmp_path / "k_x.py"
    threads = [threading.Thread(target=kernel_mod._write_once, args=(path, "x = 1\n"))
               for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert path.read_text() == "x = 1\n" and [p.name for p in tmp_path.iterdir()] == ["k_x.py"]


# ---------------------------------------------------------------- the command line


def run_cli(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_compile_command_emits_source_and_writes_a_standalone_module(tmp_path):
    src = tmp_path / "tiny.fz"
    src.write_text(SMALL)
    r = run_cli("compile", str(src), "--emit-source")
    assert r.exit_code == 0, r.output
    assert "def serial_nb(" in r.output and "# fz:9 rule 1" in r.output
    out = tmp_path / "ship" / "tiny_kernel.py"
    out.parent.mkdir()
    r = run_cli("compile", str(src), "-o", str(out))
    assert r.exit_code == 0, r.output
    imports = [ln.split()[1] for ln in out.read_text().splitlines()
               if ln.startswith(("import ", "from "))]
    assert not [i for i in imports if i.startswith("fzc")]
    probe = textwrap.dedent("""
        import sys
        sys.modules["fzc"] = None  # importing fzc now fails: the kernel must not need it
        import numpy as np, tiny_kernel as k
        X = np.array([[2.0, 0.5], [8.0, 0.1], [np.nan, 0.5], [1e6, 0.5]])
        np.savez("out.npz", batch=k.batch(X), one=k.evaluate(X[0]),
                 pop=k.population(X, np.stack([k.THETA, k.THETA * 1.1])), theta=k.THETA)
    """)
    env = {key: v for key, v in os.environ.items() if key != "PYTHONPATH"}
    env["PYTHONPATH"] = str(out.parent)  # the kernel's folder only, not the repository
    p = subprocess.run([sys.executable, "-c", probe], cwd=str(out.parent), env=env,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    got = np.load(out.parent / "out.npz")
    k = fzc.load(src).compile()
    X = np.array([[2.0, 0.5], [8.0, 0.1], [np.nan, 0.5], [1e6, 0.5]])
    assert np.array_equal(got["theta"], k.theta)
    assert np.array_equal(got["batch"], k.batch(X), equal_nan=True)
    assert np.array_equal(got["one"], k(X[0]))
    Theta = np.stack([k.theta, k.theta * 1.1])
    assert np.array_equal(got["pop"], k.population(X, Theta), equal_nan=True)


def test_compile_command_needs_one_system_for_o_and_emit_source(tmp_path):
    two = str(GOLDEN / "parse" / "two_systems.fz")
    r = run_cli("compile", two, "--emit-source")
    assert r.exit_code == 1 and "name one" in r.output
    r = run_cli("compile", two, str(RULES / "flc2.fz"), "-o", str(tmp_path / "k.py"))
    assert r.exit_code == 1 and "one FILE" in r.output
    r = run_cli("compile", two, "--system", "b", "--emit-source")
    assert r.exit_code == 0 and "system b" in r.output
    r = run_cli("compile", two)
    assert r.exit_code == 0 and r.output.count("tunable parameters") == 2


def test_eval_and_test_commands_run_on_compiled_kernels(tmp_path, monkeypatch):
    calls = []
    real = Kernel.batch
    monkeypatch.setattr(Kernel, "batch", lambda self, *a, **kw: calls.append(1) or real(self, *a, **kw))
    csv = tmp_path / "in.csv"
    csv.write_text("x,y\n2,0.5\n8,0.1\n")
    src = tmp_path / "tiny.fz"
    src.write_text(SMALL)
    r = run_cli("eval", str(src), "-i", str(csv))
    assert r.exit_code == 0 and r.output.splitlines()[0] == "z" and calls
    r = run_cli("test", str(GOLDEN / "parse" / "mamdani.fz"))
    assert r.exit_code == 0, r.output


# ---------------------------------------------------------------- hold: yes

HELD = """\
system held: tsk 0
  input x in [0, 10]
    lo = triangle(0, 2, 4)
    hi = triangle(6, 8, 10)
  output z in [0, 1]
    default: 0.5
    hold: yes
  output w in [0, 1]
  rule 1: if x is lo then z = 0.2
  rule 2: if x is hi then z = 0.9, w = 0.3
"""
HELD_X = np.array([[5.0], [2.0], [5.0], [np.nan], [8.0], [5.0]])
HELD_Y = np.array([[0.5, np.nan], [0.2, np.nan], [0.2, np.nan], [0.2, np.nan],
                   [0.9, 0.3], [0.9, np.nan]])


def test_held_outputs_carry_along_batch_calls_and_population():
    m = fzc.load_text(HELD)
    k = m.compile()
    assert type(k).__name__ == "HoldKernel"
    assert type(m.compile(backend="reference")) is ReferenceKernel
    np.testing.assert_array_equal(k.batch(HELD_X), HELD_Y)
    np.testing.assert_array_equal(k.batch(HELD_X, parallel=True), HELD_Y)
    np.testing.assert_array_equal(np.array([k(x) for x in HELD_X]), HELD_Y)
    assert k(np.array([5.0]))[0] == 0.9  # the state goes on from call to call
    k.reset()
    assert k(np.array([5.0]))[0] == 0.5
    ref = m.compile(backend="reference")
    np.testing.assert_array_equal(np.array([ref(x) for x in HELD_X]), HELD_Y)
    ref.reset()
    assert ref(np.array([5.0]))[0] == 0.5
    # population: along the rows, per parameter vector
    th = k.theta
    th2 = th.copy()
    th2[k.param_names.index("held.rule.1.z")] = 0.4
    P = k.population(HELD_X, np.stack([th, th2]))
    np.testing.assert_array_equal(P[0], HELD_Y)
    assert P[1][1:4, 0].tolist() == [0.4, 0.4, 0.4]
    k2 = k.with_params(th2)
    assert type(k2) is type(k) and k2.batch(HELD_X)[3, 0] == 0.4
    assert np.array_equal(k.batch(HELD_X, theta=th2), P[1], equal_nan=True)
    k.warm(everything=True)
    # the raw numba functions hold nothing: each row as the first (the default)
    out = np.empty(2)
    k.evaluate_into_nb(np.array([5.0]), k.theta, k.aux, out, np.empty(k.workspace_size))
    assert out[0] == 0.5


def test_hold_adds_a_serial_pass_only_where_a_system_has_it(flc2):
    text = kernel_source(fzc.load_text(HELD).system())
    assert "def hold_nb(" in text and "HOLD_OUT" in text
    for path in sorted(RULES.glob("*.fz")):
        for s in fzc.load(path).systems:
            assert "hold_nb" not in kernel_source(s) and "HOLD_" not in kernel_source(s)
    assert type(flc2[1]) is Kernel


def test_a_standalone_module_holds_like_the_kernel(tmp_path):
    src = tmp_path / "held.fz"
    src.write_text(HELD)
    out = tmp_path / "held_kernel.py"
    r = run_cli("compile", str(src), "-o", str(out))
    assert r.exit_code == 0, r.output
    probe = textwrap.dedent("""
        import numpy as np, held_kernel as k
        X = np.array([[5.0], [2.0], [5.0], [np.nan], [8.0], [5.0]])
        one = np.array([k.evaluate(x) for x in X])
        k.reset()
        np.savez("out.npz", batch=k.batch(X), one=one, again=k.evaluate(X[0]),
                 pop=k.population(X, np.stack([k.THETA, k.THETA])))
    """)
    env = {key: v for key, v in os.environ.items() if key != "PYTHONPATH"}
    env["PYTHONPATH"] = str(out.parent)
    p = subprocess.run([sys.executable, "-c", probe], cwd=str(out.parent), env=env,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    got = np.load(out.parent / "out.npz")
    np.testing.assert_array_equal(got["batch"], HELD_Y)
    np.testing.assert_array_equal(got["one"], HELD_Y)
    np.testing.assert_array_equal(got["pop"][1], HELD_Y)
    assert got["again"][0] == 0.5
