"""One BLAS thread for the small dense linear algebra of strongarm's own solvers.

NumPy and SciPy ship OpenBLAS, which splits a LAPACK call over every core from a
matrix size of a few dozen on. strongarm's matrices are small (the SQP's Hessian is
n x n with n about twice the splines: 42 x 42 at 20 splines), and on a machine whose
cores are busy -- the other workers of a multi-start, other programs -- the threads
wait for each other: measured on a 2-core VM at load 2-5, ``numpy.linalg.eigh`` of a
42 x 42 matrix took 9.3 ms with OpenBLAS's threads and 0.18 ms with one, and it was
53 % of a 20-spline ``solve`` (``benchmarks/bench_solvers.py``, README "Solvers and
speed").

:func:`single_threaded` sets OpenBLAS's thread count *of the calling thread only*
(``openblas_set_num_threads_local``, OpenBLAS >= 0.3.27) for the duration of a block
and restores it after, so a caller's own NumPy work elsewhere keeps its threads. Where
that function is not found (another BLAS, an older OpenBLAS, no ``/proc``) it does
nothing: only speed depends on it, never a result.
"""

from __future__ import annotations

import ctypes
from collections.abc import Iterator
from contextlib import contextmanager

_SETTERS: list | None = None  # openblas_set_num_threads_local of each loaded OpenBLAS


def _setters() -> list:
    """``openblas_set_num_threads_local`` of every OpenBLAS this process has loaded."""
    global _SETTERS
    if _SETTERS is None:
        import numpy  # noqa: F401  (their OpenBLAS libraries are loaded on import)
        import scipy.linalg  # noqa: F401

        found = []
        try:
            with open("/proc/self/maps") as f:
                paths = sorted({line.split()[-1] for line in f
                                if "openblas" in line.lower() and ".so" in line})
        except OSError:
            paths = []
        for path in paths:
            try:
                fn = ctypes.CDLL(path).openblas_set_num_threads_local
            except (OSError, AttributeError):
                continue
            fn.argtypes, fn.restype = [ctypes.c_int], ctypes.c_int
            found.append(fn)
        _SETTERS = found
    return _SETTERS


@contextmanager
def single_threaded() -> Iterator[None]:
    """Run the block with one OpenBLAS thread in this thread (restored after)."""
    setters = _setters()
    old = [fn(1) for fn in setters]
    try:
        yield
    finally:
        for fn, n in zip(setters, old, strict=True):
            fn(n)
