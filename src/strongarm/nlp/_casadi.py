"""CasADi helpers shared by the NLP layers (imports nothing from strongarm)."""

from __future__ import annotations

import casadi as ca
import numpy as np


class Buffered:
    """Zero-copy evaluation of a CasADi function with dense inputs and outputs.

    A plain ``Function.__call__`` converts every argument to a DM and every result back,
    which costs more than evaluating these functions; ``Function.buffer`` does not. In the
    SQP's loop even the copies in and out were most of a call (a 16-point Hessian: 6 us of
    evaluation, 23 us in all), hence :meth:`bind` (an input read where the caller keeps
    it) and :meth:`views` (the results in place).
    """

    def __init__(self, fn: ca.Function):
        self._buf, self._eval = fn.buffer()
        self.inputs = [np.zeros(fn.sparsity_in(i).nnz()) for i in range(fn.n_in())]
        self._bound: list = [None] * fn.n_in()
        shapes = [fn.sparsity_out(i).shape for i in range(fn.n_out())]
        self._flat = [np.zeros(r * c) for r, c in shapes]
        # CasADi stores column-major: a Fortran-ordered view gives the matrix
        self.outputs = [o.reshape(shape, order="F")
                        for o, shape in zip(self._flat, shapes, strict=True)]
        for i, a in enumerate(self.inputs):
            self._buf.set_arg(i, memoryview(a))
        for i, o in enumerate(self._flat):
            self._buf.set_res(i, memoryview(o))

    def bind(self, i: int, array: np.ndarray) -> None:
        """Let input ``i`` read ``array`` itself (Fortran-contiguous float64, of the input's
        size, kept alive and up to date by the caller): a call that passes this very
        object copies nothing for it; any other value is copied in as usual."""
        flat = array.ravel(order="F")
        if (array.dtype != np.float64 or flat.size != self.inputs[i].size
                or not np.shares_memory(flat, array)):
            raise ValueError(f"input {i}: a Fortran-contiguous float64 array of "
                             f"{self.inputs[i].size} values is needed")
        self.inputs[i] = flat
        self._bound[i] = array
        self._buf.set_arg(i, memoryview(flat))

    def views(self, *args) -> list[np.ndarray]:
        """The results for ``args`` in this object's own buffers: valid until its next
        call (a caller that keeps them copies them, as :meth:`__call__` does)."""
        if len(args) != len(self.inputs):
            raise ValueError(f"{len(self.inputs)} inputs expected, got {len(args)}")
        for i, a in enumerate(args):
            if a is self._bound[i]:
                continue  # CasADi reads the caller's array
            dst, kind = self.inputs[i], type(a)
            if kind is np.ndarray:
                dst[:] = a if a.ndim <= 1 else a.ravel(order="F")  # column-major
            elif kind is float or kind is np.float64 or kind is int:
                dst[:] = a
            elif isinstance(a, ca.DM):
                dst[:] = np.ravel(a.full(), order="F")
            else:  # lists, other numbers and arrays
                dst[:] = np.ravel(a, order="F")
        self._eval()
        return self.outputs

    def __call__(self, *args) -> list[np.ndarray]:
        return [o.copy(order="K") for o in self.views(*args)]
