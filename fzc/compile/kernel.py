"""Generated source -> cached numba kernels, and the `Kernel` object around them.

numba caches only functions that live in real files (numba issue 3501), so the
generated text is written to `<cache>/k_<hash>.py` and imported from there;
`njit(cache=True)` then keeps the machine code beside it (`__pycache__`). The
hash covers the generated text and the fzc version, and the text depends only
on the system's structure: new parameter values reuse the same file and the
same machine code. The cache folder is `$FZC_CACHE_DIR`, else
`~/.cache/fzc/kernels`. Files are written once, atomically (temporary file,
then a hard link or rename), so two processes compiling at once are safe.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import tempfile
import threading
from pathlib import Path
from typing import Mapping, Optional, Sequence

import numpy as np

from ..errors import FzError

PARALLEL_MIN = 4096  # rows from which batch() spreads over the cores
_ENTRY_POINTS = ("call_nb", "prep_into_nb", "evaluate_into_nb", "serial_nb", "jobs_nb", "prep_nb",
                 "evaluate_nb", "single_nb", "batch_serial_nb", "batch_parallel_nb",
                 "population_nb")
_lock = threading.Lock()
_ndarray, _empty = np.ndarray, np.empty
_loaded = {}  # path -> module


def _numbers(x, dtype, system: str, what: str = "inputs") -> np.ndarray:
    """x as a C-contiguous, writable array of dtype, its shape as given (a number
    stays 0-d); FzError for what is not real numbers (None, text, complex, ragged
    lists), which numpy would otherwise turn into NaN, truncate or refuse deep down."""
    try:
        raw = np.asarray(x)
    except (TypeError, ValueError) as e:
        raise FzError(f"{system}: the {what} must be an array of numbers ({e})") from None
    if raw.dtype.kind not in "biuf":
        shown = "None" if x is None else {"U": "text", "S": "bytes", "c": "complex numbers",
                                          "O": "objects (None, text or a generator)"
                                          }.get(raw.dtype.kind, f"{raw.dtype} values")
        raise FzError(f"{system}: the {what} must be real numbers, not {shown}")
    a = np.asarray(raw, dtype=dtype, order="C")
    return a if a.flags.writeable else a.copy()  # the kernels take writable arrays


def cache_dir() -> Path:
    d = os.environ.get("FZC_CACHE_DIR")
    return Path(d) if d else Path.home() / ".cache" / "fzc" / "kernels"


def source_key(text: str) -> str:
    from .. import __version__

    return hashlib.sha256(f"fzc {__version__}\n{text}".encode("utf-8")).hexdigest()[:32]


def _write_once(path: Path, text: str) -> None:
    """Create path with text unless it exists, atomically (readers never see a part)."""
    if path.exists():
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".tmp", dir=str(path.parent))
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; a cache folder may be shared
        try:
            os.link(tmp, path)  # fails if another process got there first: fine
        except FileExistsError:
            pass
        except OSError:  # no hard links here: a rename is atomic too
            if not path.exists():
                os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _array_type(dtype, ndim: int = 1):
    from numba import types

    return types.Array(types.float32 if dtype == np.float32 else types.float64, ndim, "C")


def load_source(text: str):
    """The module of generated `text`, written to (or found in) the cache and imported."""
    key = source_key(text)
    path = cache_dir() / f"k_{key}.py"
    with _lock:
        mod = _loaded.get(str(path))
        if mod is not None:
            return mod
        _write_once(path, text)
        if path.read_text(encoding="utf-8") != text:  # a damaged file: replace it
            path.unlink()
            _write_once(path, text)
        name = f"fzc_kernel_{key}"
        spec = importlib.util.spec_from_file_location(name, str(path))
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        try:
            spec.loader.exec_module(mod)
        except BaseException:
            sys.modules.pop(name, None)
            raise
        _loaded[str(path)] = mod
        return mod


class Kernel:
    """Compiled kernels of one system with one parameter vector.

    k(x) -> (n_outputs,)        one input vector (the simulator's case)
    k.batch(X) -> (N, n_out)    rows of X; serial for small N, all cores for large
    k.population(X, Theta)      (P, N, n_out): every row of Theta (P, n_params) as theta
    k.with_params(theta)        the same kernels with other parameter values
    k.theta, k.param_names      the parameter vector (module.parameters() order)

    For numba callers the raw functions are attributes (signatures in the
    generated module's docstring, `k.source`): single_nb(x, theta) -> y,
    evaluate_nb(x, theta, aux) -> y, evaluate_into_nb(x, theta, aux, out, W)
    (W a workspace of k.workspace_size values: no allocation), prep_nb(theta)
    -> aux, batch_serial_nb(X, theta, aux, out), batch_parallel_nb(...),
    population_nb(X, Theta, out), and the cores serial_nb, jobs_nb and
    prep_into_nb. k.aux is prep_nb(k.theta). Arrays must be C-contiguous and
    of k.dtype. Only what is called gets compiled: `warm()` compiles what k(x),
    batch and population use, `warm(everything=True)` the rest. float32
    kernels: see docs/kernels.md for their error bound.
    """

    def __init__(self, module, system_name: str, param_names: Sequence[str], theta,
                 source: str, dtype, aux=None):
        """module: the loaded generated module; theta: the parameter values, in
        the order of param_names; aux: prep_nb(theta) if already known."""
        self._mod = module
        self.system = system_name
        self.source = source
        self.path = getattr(module, "__file__", None)
        self.dtype = np.dtype(dtype)
        self.inputs = tuple(module.INPUTS)
        self.outputs = tuple(module.OUTPUTS)
        self.param_names = tuple(param_names)
        self._n_in, self._n_out = len(self.inputs), len(self.outputs)
        self._dt = np.empty(0, self.dtype).dtype  # the dtype object arrays carry (an identity test)
        self._xshape = (self._n_in,)
        for name in _ENTRY_POINTS:
            setattr(self, name, getattr(module, name))
        # theta | aux | workspace in one array: k(x) hands call_nb three arrays
        n_p, n_a = len(self.param_names), int(module.N_AUX)
        self._S = np.empty(n_p + n_a + int(module.N_W), dtype=self.dtype)
        self._theta = self._S[:n_p]
        self._theta[:] = self._vector(theta)
        self.aux = self._S[n_p:n_p + n_a]
        if aux is None:
            self.prep_into_nb(self._theta, self.aux)
        else:
            self.aux[:] = aux
        self._work = self._S[n_p + n_a:]
        # what a call needs, in one tuple: one attribute lookup instead of four;
        # the first call compiles call_nb for exactly this signature (see _first)
        self._fast = (self._first, self._S, self._n_out, self._dt)

    @property
    def workspace_size(self) -> int:
        return int(self._mod.N_W)

    # ------------------------------------------------------------ parameters
    @property
    def theta(self) -> np.ndarray:
        return self._theta.copy()

    def _vector(self, theta) -> np.ndarray:
        if isinstance(theta, Mapping):
            v = np.array(self._theta, dtype=float)
            index = {n: i for i, n in enumerate(self.param_names)}
            for k, x in theta.items():
                full = k if k in index else f"{self.system}.{k}"
                if full not in index:
                    raise FzError(f"{self.system}: no parameter named '{k}'")
                val = _numbers(x, float, self.system, f"value of '{k}'")
                if val.shape != ():
                    raise FzError(f"{self.system}: the value of '{k}' must be one number, "
                                  f"got shape {val.shape}")
                v[index[full]] = val
            theta = v
        v = _numbers(theta, self.dtype, self.system, "parameters")
        if v.shape != (len(self.param_names),):
            raise FzError(f"{self.system}: expected {len(self.param_names)} parameters, "
                          f"got shape {v.shape}")
        return v

    def with_params(self, theta) -> "Kernel":
        """The same compiled kernels with parameter vector (or {name: value}) theta."""
        return type(self)(self._mod, self.system, self.param_names, self._vector(theta),
                      self.source, self.dtype)

    def _prep(self, theta) -> np.ndarray:
        aux = np.empty(self._mod.N_AUX, dtype=self.dtype)
        self.prep_into_nb(theta, aux)
        return aux

    def _theta_aux(self, theta):
        if theta is None:
            return self._theta, self.aux
        v = self._vector(theta)
        return v, self._prep(v)

    # ------------------------------------------------------------ evaluation
    def __call__(self, x, theta=None) -> np.ndarray:
        if theta is None:  # the simulator's case: no conversion, no copy
            call, S, n_out, dt = self._fast
            out = _empty(n_out, dt)
            try:
                if call(x, S, out):
                    return out
            except (TypeError, ValueError):  # not a C-contiguous 1-D array of the dtype
                pass
        return self._call_slow(x, theta)

    def _first(self, x, S, out) -> bool:
        """Compile call_nb for C-contiguous 1-D arrays of the kernel's dtype and
        nothing else, so that other arguments raise TypeError (and take the slow
        path) instead of compiling a specialisation per type."""
        call = self._ready_call()
        self._fast = (call,) + self._fast[1:]
        return call(x, S, out)

    def _ready_call(self):
        """call_nb, compiled (or loaded from the cache) for its one signature."""
        mod = self._mod
        with _lock:
            if not getattr(mod, "_call_ready", False):
                mod.call_nb.compile((_array_type(self.dtype),) * 3)
                mod.call_nb.disable_compile()
                mod._call_ready = True
        return mod.call_nb

    def _call_slow(self, x, theta) -> np.ndarray:
        x = _numbers(x, self.dtype, self.system)
        if x.shape != self._xshape:
            raise FzError(f"{self.system}: expected {self._n_in} inputs "
                          f"({', '.join(self.inputs)}), got shape {x.shape}")
        out = _empty(self._n_out, self._dt)
        if theta is None:
            self._fast[0](x, self._S, out)
        else:
            th, aux = self._theta_aux(theta)
            self.evaluate_into_nb(x, th, aux, out, np.empty(self._mod.N_W, self.dtype))
        return out

    def _rows(self, X) -> np.ndarray:
        X = _numbers(X, self.dtype, self.system)
        if X.ndim != 2 or X.shape[1] != self._n_in:
            raise FzError(f"{self.system}: expected an (N, {self._n_in}) array, "
                          f"got shape {X.shape}")
        return X

    def batch(self, X, theta=None, parallel: Optional[bool] = None) -> np.ndarray:
        X = self._rows(X)
        th, aux = self._theta_aux(theta)
        return self._rows_into(X, th, aux, parallel, self._work)

    def _rows_into(self, X, th, aux, parallel: Optional[bool], W) -> np.ndarray:
        """Outputs of the rows of X: serial for small N, all cores for large."""
        out = np.empty((X.shape[0], self._n_out), dtype=self.dtype)
        if parallel is None:
            parallel = X.shape[0] >= PARALLEL_MIN
        if parallel:
            self.jobs_nb(X, th[None, :], aux[None, :], out[None, :, :])
        else:
            self.serial_nb(X, th, aux, out, W)
        return out

    def population(self, X, Theta) -> np.ndarray:
        X = self._rows(X)
        T, A = self._prepared(Theta)
        out = np.empty((T.shape[0], X.shape[0], self._n_out), dtype=self.dtype)
        self.jobs_nb(X, T, A, out)
        return out

    def _prepared(self, Theta):
        """Theta (P, n_params) checked, and the aux of every row."""
        T = _numbers(Theta, self.dtype, self.system, "parameters")
        if T.ndim != 2 or T.shape[1] != len(self.param_names):
            raise FzError(f"{self.system}: expected a (P, {len(self.param_names)}) array of "
                          f"parameter vectors, got shape {T.shape}")
        A = np.empty((T.shape[0], self._mod.N_AUX), dtype=self.dtype)
        for p in range(T.shape[0]):
            self.prep_into_nb(T[p], A[p])
        return T, A

    # ------------------------------------------------------------ compiling
    def signatures(self):
        """(function, signature) of every entry point, for eager compilation."""
        a1 = _array_type(self.dtype)
        a2, a3 = a1.copy(ndim=2), a1.copy(ndim=3)
        return [(self.prep_into_nb, (a1, a1)), (self.evaluate_into_nb, (a1,) * 5),
                (self.serial_nb, (a2, a1, a1, a2, a1)), (self.jobs_nb, (a2, a2, a2, a3)),
                (self._mod.call_nb, (a1,) * 3),
                (self.prep_nb, (a1,)), (self.evaluate_nb, (a1, a1, a1)),
                (self.single_nb, (a1, a1)), (self.batch_serial_nb, (a2, a1, a1, a2)),
                (self.batch_parallel_nb, (a2, a1, a1, a2)), (self.population_nb, (a2, a2, a3))]

    def warm(self, everything: bool = False) -> "Kernel":
        """Compile (or load from the cache) now what k(x), batch and population
        use; everything: the numba-facing wrappers too (each takes ~0.5 s cold)."""
        for f, sig in self.signatures()[: None if everything else 5]:
            if f is self._mod.call_nb:
                self._ready_call()
            else:
                f.compile(sig)
        return self

    def __repr__(self):
        return (f"<fzc.Kernel {self.system} {self.dtype.name}: {', '.join(self.inputs)} -> "
                f"{', '.join(self.outputs)}, {len(self.param_names)} parameters>")


class HoldKernel(Kernel):
    """The Kernel of a system with held outputs (`hold: yes`, docs/semantics.md).

    Where a held output's rules fire none (or it is NaN), it keeps the value it
    took last, in evaluation order: in batch(X) the row before (the first row:
    the default), in population(X, Theta) the row before under the same
    parameter vector, in k(x) the value of the previous call on this object
    (reset() forgets it). The rows are computed as by any kernel (all cores
    for large batches) with the held outputs NaN where they hold; then one
    serial pass (hold_nb) computes again, in order, the rows where one held.
    The raw numba functions (evaluate_into_nb, ...) hold nothing: with k.aux
    each row is as the first (the default where nothing fires).
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        mod = self._mod
        self._hold_out = np.array(mod.HOLD_OUT, dtype=np.int64)
        self._hold_aux = np.array(mod.HOLD_AUX, dtype=np.int64)
        self.hold_nb = mod.hold_nb
        self._state = self.aux[self._hold_aux].copy()

    def reset(self) -> None:
        """Forget the held outputs' previous values: k(x) starts again from the defaults."""
        self._state = self.aux[self._hold_aux].copy()

    def __call__(self, x, theta=None) -> np.ndarray:
        x = _numbers(x, self.dtype, self.system)
        if x.shape != self._xshape:
            raise FzError(f"{self.system}: expected {self._n_in} inputs "
                          f"({', '.join(self.inputs)}), got shape {x.shape}")
        th, aux = self._theta_aux(theta)
        aux = aux.copy()
        aux[self._hold_aux] = self._state
        out = _empty(self._n_out, self._dt)
        self.evaluate_into_nb(x, th, aux, out, np.empty(self._mod.N_W, self.dtype))
        self._state = out[self._hold_out].copy()
        return out

    def batch(self, X, theta=None, parallel: Optional[bool] = None) -> np.ndarray:
        X = self._rows(X)
        th, aux = self._theta_aux(theta)
        state = aux[self._hold_aux].copy()  # before the first row: the defaults
        a = aux.copy()
        a[self._hold_aux] = np.nan
        W = np.empty(self._mod.N_W, self.dtype)
        out = self._rows_into(X, th, a, parallel, W)
        self.hold_nb(X, th, a, out, W, state)
        return out

    def population(self, X, Theta) -> np.ndarray:
        X = self._rows(X)
        T, A = self._prepared(Theta)
        states = A[:, self._hold_aux].copy()
        A[:, self._hold_aux] = np.nan
        out = np.empty((T.shape[0], X.shape[0], self._n_out), dtype=self.dtype)
        self.jobs_nb(X, T, A, out)
        W = np.empty(self._mod.N_W, self.dtype)
        for p in range(T.shape[0]):
            self.hold_nb(X, T[p], A[p], out[p], W, states[p].copy())
        return out

    def signatures(self):
        a1 = _array_type(self.dtype)
        a2 = a1.copy(ndim=2)
        sigs = super().signatures()
        return sigs[:5] + [(self.hold_nb, (a2, a1, a1, a2, a1, a1))] + sigs[5:]

    def warm(self, everything: bool = False) -> "Kernel":
        for f, sig in self.signatures()[: None if everything else 6]:
            if f is self._mod.call_nb:
                self._ready_call()
            else:
                f.compile(sig)
        return self


def kernel_class(module):
    """HoldKernel for a module with held outputs, else Kernel."""
    return HoldKernel if hasattr(module, "HOLD_OUT") else Kernel
