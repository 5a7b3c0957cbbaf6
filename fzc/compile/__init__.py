"""From IR to kernels. Until the numba code generator lands, kernels run on
the reference evaluator (fzc/compile/reference.py), which stays afterwards as
the oracle the compiled kernels are tested against."""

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

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        if x.shape != (len(self.inputs),):
            raise FzError(f"{self.system.name}: expected {len(self.inputs)} inputs "
                          f"({', '.join(self.inputs)}), got shape {x.shape}")
        return self._ref(x)

    def batch(self, X):
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != len(self.inputs):
            raise FzError(f"{self.system.name}: expected an (N, {len(self.inputs)}) array, "
                          f"got shape {X.shape}")
        return self._ref.batch(X)


def kernel_for(module, system, **options):
    return ReferenceKernel(system)
