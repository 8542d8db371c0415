"""Starts begun in a forked worker beside other work (planning/multistart.py: start_early)."""

import subprocess
import sys
import threading

import pytest

import strongarm as sa
from strongarm._pool import usable_cores
from strongarm.planning.multistart import StartSpec, start_early

# In a fresh interpreter (no other thread: a test process may hold an earlier test's), start
# 0 and 1 in a forked worker while the same starts run here; the outcomes must be equal.
SAME = """
import numpy as np, strongarm as sa
from strongarm.planning.multistart import StartSpec, run_one, start_early
robot = sa.PlanarRR()
pb = sa.TrajectoryProblem(robot, sa.paper_task("T1"), sa.Limits.percent_of_static(
    robot, [50, 75]), 4)
spec = StartSpec(problem=pb, init="random", seed=3)
early = start_early(spec, [0, 1], jobs=2)
assert early is not None
here = [run_one(spec, 0), run_one(spec, 1)]
there = early.outcomes()
assert [o.index for o in there] == [0, 1]
for a, b in zip(there, here, strict=True):
    assert (a.feasible, a.iterations, a.status) == (b.feasible, b.iterations, b.status)
    np.testing.assert_array_equal(a.x, b.x)
early.close()
print("same", [o.feasible for o in there])
"""


@pytest.mark.skipif(usable_cores() < 2, reason="a second core is what the worker runs on")
def test_an_early_start_is_the_same_start_run_here():
    proc = subprocess.run([sys.executable, "-c", SAME], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.startswith("same [")


def test_no_early_start_on_one_job_or_beside_other_threads():
    robot = sa.PlanarRR()
    spec = StartSpec(problem=sa.TrajectoryProblem(
        robot, sa.paper_task("T1"), sa.Limits.percent_of_static(robot, [50, 75]), 4))
    assert start_early(spec, [0], jobs=1) is None
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:  # a fork beside a running thread is unsafe: none is made
        assert start_early(spec, [0], jobs=2) is None
    finally:
        stop.set()
        other.join()
