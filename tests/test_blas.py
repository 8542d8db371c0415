"""strongarm._blas: one OpenBLAS thread inside a block, results unchanged."""

import numpy as np

from strongarm._blas import _setters, single_threaded


def test_single_threaded_same_answer_and_nests():
    A = np.random.default_rng(0).standard_normal((60, 60))
    A = A + A.T
    w0 = np.linalg.eigvalsh(A)
    with single_threaded():
        with single_threaded():  # nested: restores the outer block's setting
            w1 = np.linalg.eigvalsh(A)
        w2 = np.linalg.eigvalsh(A)
    w3 = np.linalg.eigvalsh(A)
    for w in (w1, w2, w3):
        np.testing.assert_allclose(w, w0, rtol=0, atol=1e-10)


def test_restores_the_thread_count():
    setters = _setters()  # empty where no OpenBLAS is found: then nothing is changed
    before = [fn(1) for fn in setters]  # read (and set) ...
    for fn, n in zip(setters, before, strict=True):
        fn(n)  # ... and put back
    with single_threaded():
        pass
    after = [fn(1) for fn in setters]
    for fn, n in zip(setters, after, strict=True):
        fn(n)
    assert after == before
