"""Starts begun in a forked worker beside other work (planning/multistart.py: start_early)."""

import threading

import numpy as np
import pytest

import strongarm as sa
from strongarm._pool import usable_cores
from strongarm.planning.multistart import StartSpec, run_one, start_early


@pytest.fixture(scope="module")
def spec():
    robot = sa.PlanarRR()
    pb = sa.TrajectoryProblem(robot, sa.paper_task("T1"), sa.Limits.percent_of_static(
        robot, [50, 75]), 4)
    return StartSpec(problem=pb, init="random", seed=3)


@pytest.mark.skipif(usable_cores() < 2, reason="a second core is what the worker runs on")
def test_an_early_start_is_the_same_start_run_here(spec):
    for t in threading.enumerate():  # an earlier test's compiler threads (no fork beside them)
        if t is not threading.current_thread() and t.daemon:
            t.join(120.0)
    if threading.active_count() > 1:
        pytest.skip("other threads still run in this process: no fork")
    early = start_early(spec, [0, 1], jobs=2)
    assert early is not None
    here = [run_one(spec, 0), run_one(spec, 1)]  # meanwhile, in this process
    there = early.outcomes()
    assert [o.index for o in there] == [0, 1]
    for a, b in zip(there, here, strict=True):
        assert (a.feasible, a.iterations, a.status) == (b.feasible, b.iterations, b.status)
        np.testing.assert_array_equal(a.x, b.x)
    early.close()  # again: nothing left to stop


def test_no_early_start_on_one_job_or_beside_other_threads(spec):
    assert start_early(spec, [0], jobs=1) is None
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:  # a fork beside a running thread is unsafe: none is made
        assert start_early(spec, [0], jobs=2) is None
    finally:
        stop.set()
        other.join()
