"""From IR to kernels: lower (lower.py) -> generate source (codegen.py) -> cached
numba module (kernel.py). `module.compile(system)` returns a compiled
`Kernel`; `backend="reference"` gives one that runs on the reference evaluator
(fzc/compile/reference.py), the oracle the compiled kernels are tested against.
"""

from __future__ import annotations

import numpy as np

from ..errors import FzError


class ReferenceKernel:
    """A kernel backed by the reference evaluator: same interface as compiled ones."""

    def __init__(self, system):
        from .reference import Reference

        self.system = system
        self._ref = Reference(system)
        self.inputs = tuple(self._ref.inputs)
        self.outputs = tuple(self._ref.outputs)
        self._state = self._ref.initial_state()  # held outputs (`hold: yes`) across calls

    def reset(self):
        """Forget the held outputs' previous values (k(x) starts again from the defaults)."""
        self._state = self._ref.initial_state()

    def __call__(self, x):
        from .kernel import _numbers

        x = _numbers(x, float, self.system.name)
        if x.shape != (len(self.inputs),):
            raise FzError(f"{self.system.name}: expected {len(self.inputs)} inputs "
                          f"({', '.join(self.inputs)}), got shape {x.shape}")
        if self._ref.holds:
            return self._ref.batch(x[None, :], self._state)[0]
        return self._ref(x)

    def batch(self, X):
        return self._ref.batch(self._rows(X))

    def firing(self, X):
        """(N, n_inputs) -> (N, n_rules): each rule's firing degree times its weight."""
        return self._ref.firing(self._rows(X))

    def _rows(self, X):
        from .kernel import _numbers

        X = _numbers(X, float, self.system.name)
        if X.ndim != 2 or X.shape[1] != len(self.inputs):
            raise FzError(f"{self.system.name}: expected an (N, {len(self.inputs)}) array, "
                          f"got shape {X.shape}")
        return X


def _dtype_name(dtype) -> str:
    try:
        name = np.dtype(dtype).name
    except TypeError:
        name = str(dtype)
    if name not in ("float64", "float32"):
        raise FzError(f"dtype is float64 or float32, not {dtype!r}")
    return name


def kernel_source(system, dtype="float64", file_lines: bool = False) -> str:
    """The generated module text for `system` (structure only: no parameter values).
    file_lines: mark the rule file's own lines (`# fz:35`, as `fzc compile
    --emit-source` shows it), not the cached text's lines after the system's header."""
    from .codegen import generate
    from .lower import lower

    return generate(lower(system), _dtype_name(dtype), file_lines=file_lines)


def compile_system(system, param_names, theta, dtype="float64"):
    """A compiled Kernel of `system` with parameter vector theta (names in order)."""
    from .kernel import kernel_class, load_source

    text = kernel_source(system, dtype)
    mod = load_source(text)
    return kernel_class(mod)(mod, system.name, param_names, theta, text, _dtype_name(dtype))


def kernel_for(module, system, backend: str = "numba", dtype="float64"):
    """module.compile's worker: the numba kernel, or the reference-backed one."""
    if backend == "reference":
        return ReferenceKernel(system)
    if backend != "numba":
        raise FzError(f"backend is 'numba' or 'reference', not {backend!r}")
    params = list(module.parameters(system.name))
    return compile_system(system, [p.name for p in params], [p.value for p in params], dtype)
