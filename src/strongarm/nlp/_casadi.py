"""CasADi helpers shared by the NLP layers (imports nothing from strongarm)."""

from __future__ import annotations

import casadi as ca
import numpy as np


class Buffered:
    """Zero-copy evaluation of a CasADi function with dense inputs and outputs.

    A plain ``Function.__call__`` converts every argument to a DM and every result back,
    which costs more than evaluating these functions; ``Function.buffer`` does not.
    """

    def __init__(self, fn: ca.Function):
        self._buf, self._eval = fn.buffer()
        self.inputs = [np.zeros(fn.sparsity_in(i).nnz()) for i in range(fn.n_in())]
        shapes = [fn.sparsity_out(i).shape for i in range(fn.n_out())]
        self._flat = [np.zeros(r * c) for r, c in shapes]
        # CasADi stores column-major: a Fortran-ordered view gives the matrix
        self.outputs = [o.reshape(shape, order="F")
                        for o, shape in zip(self._flat, shapes, strict=True)]
        for i, a in enumerate(self.inputs):
            self._buf.set_arg(i, memoryview(a))
        for i, o in enumerate(self._flat):
            self._buf.set_res(i, memoryview(o))

    def __call__(self, *args) -> list[np.ndarray]:
        for dst, a in zip(self.inputs, args, strict=True):
            if isinstance(a, float | int) or (isinstance(a, np.ndarray) and a.ndim <= 1):
                dst[:] = a  # scalar or vector: no reordering needed
            else:  # matrices (and DM, lists): column-major
                dst[:] = np.ravel(a.full() if isinstance(a, ca.DM) else a, order="F")
        self._eval()
        return [o.copy(order="K") for o in self.outputs]
