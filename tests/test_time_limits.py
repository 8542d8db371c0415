"""One clock (issue 39): every deadline is a ``strongarm._deadline.Deadline``, and the four
questions given a time limit on a scene request stop at it and say so.

The scene is tests/paths/test_path.py's: the Panda on either side of a wall, its joints boxed
so narrowly about the start that no collision-free path exists, so every question runs
until its limit. No wall time is asserted but a generous bound (10 s for a 1 s limit,
against hangs); ``benchmarks/bench_limits.py`` measures the walls (about 1.0 s each).
"""

from __future__ import annotations

import dataclasses
import math
import pickle
import time

import numpy as np
import pytest

pytest.importorskip("ompl")

import strongarm as sa  # noqa: E402
from strongarm import _deadline  # noqa: E402
from strongarm._deadline import Deadline  # noqa: E402
from strongarm.model.robots.planar import Payload  # noqa: E402
from strongarm.model.scene.scene import Box, Scene  # noqa: E402
from strongarm.planning.multistart import StartSpec  # noqa: E402

START = np.array([0.9, 0.3, 0.0, -1.8, 0.0, 2.0, 0.785])
GOAL = np.array([-0.9, 0.3, 0.0, -1.8, 0.0, 2.0, 0.785])
FINGERS = {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}
LIMIT = 1.0  # s
HANG = 10.0  # s: far beyond the limit, only against a question that never stops


# ---------------------------------------------------------------------- the type
def test_a_deadline_is_an_instant_that_pickles():
    d = Deadline.after(60.0)
    assert 59.0 < d.remaining() <= 60.0 and not d.expired() and d.finite
    assert Deadline.after(-1.0).expired()
    never = Deadline.never()
    assert never.remaining() == math.inf and not never.expired() and not never.finite
    assert pickle.loads(pickle.dumps(d)) == d  # a pool worker keeps the same instant
    assert d.earlier(never) is d and never.earlier(d) is d and d.earlier(None) is d
    assert d.before(10.0).at == pytest.approx(d.at - 10.0)


def test_until_keeps_the_earlier_deadline_and_restores_the_outer():
    assert _deadline.current() == Deadline.never()
    soon, late = Deadline.after(5.0), Deadline.after(50.0)
    with _deadline.until(soon):
        with _deadline.until(late):
            assert _deadline.current() is soon
        with _deadline.until(None):
            assert _deadline.current() is soon
        assert 0 < _deadline.remaining() <= 5.0 and not _deadline.expired()
    assert _deadline.current() == Deadline.never() and not _deadline.expired()


def test_start_spec_carries_a_deadline_to_its_workers():
    problem = sa.TrajectoryProblem(sa.PlanarRR(), sa.paper_task("T1"),
                                   sa.Limits.percent_of_static(sa.PlanarRR(), [50, 75]), 4)
    d = Deadline.after(30.0)
    spec = pickle.loads(pickle.dumps(StartSpec(problem=problem, deadline=d)))
    assert spec.deadline == d
    # the deadline is not the worker's cache key: the same solver serves every request
    assert spec.key() == StartSpec(problem=problem).key()


# ---------------------------------------------------------------------- the questions
@pytest.fixture(scope="module")
def request_():
    """The robot, task, limits with no path between the ends, the open limits, the scene."""
    robot = sa.example_robot("panda", payload=Payload(0.5, frame="panda_hand_tcp"),
                             fixed_positions=FINGERS)
    scene = Scene(margin=0.01, boxes=[Box((0.6, 0.0, 0.25), (0.5, 0.04, 0.5), name="wall")])
    lim = robot.default_limits()
    lo, hi = lim.position_lower.copy(), lim.position_upper.copy()
    lo[1:], hi[1:] = START[1:] - 0.05, START[1:] + 0.05
    boxed = dataclasses.replace(lim, position_lower=lo, position_upper=hi)
    return robot, sa.Task(START, GOAL, name="wall"), boxed, lim, scene


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def test_solve_stops_at_its_time_limit_and_says_so(request_):
    robot, task, boxed, _, scene = request_
    request = sa.Request(robot, task, boxed, scene=scene)
    res, wall = _timed(lambda: sa.solve(request, time_limit=LIMIT))
    assert not res.success
    assert res.message.startswith("no certified plan: no collision-free path")
    assert res.message.endswith("the time limit ran out")
    assert res["anytime"]["time_limit_s"] == LIMIT
    assert wall < HANG


def test_plan_path_stops_at_its_time_limit_and_says_so(request_):
    robot, task, boxed, _, scene = request_
    t0 = time.perf_counter()
    with pytest.raises(sa.PathNotFound, match=r"no collision-free path found in 1 s") as err:
        sa.plan_path(sa.Request(robot, task, boxed, scene=scene), time_limit=LIMIT)
    assert time.perf_counter() - t0 < HANG
    assert err.value.stats["time_limit_s"] == LIMIT


def test_max_payload_stops_at_its_time_limit_and_says_so(request_):
    robot, task, boxed, _, scene = request_
    ans, wall = _timed(lambda: sa.max_payload(sa.Request(robot, task, boxed, scene=scene), jobs=1,
                                              time_limit=LIMIT))
    assert ans.trajectory is None and ans.max_payload_kg == 0.0
    assert ans.message == ("no verified trajectory even without payload; the time limit "
                           "(1 s) ran out: nothing was certified by then")
    assert wall < HANG


def test_time_path_keeps_to_its_time_limit_and_says_when_it_ran_out(request_):
    robot, task, _, lim, scene = request_
    open_request = sa.Request(robot, task, lim, scene=scene)
    path = sa.plan_path(open_request, seed=0, time_limit=20.0)
    timed, wall = _timed(lambda: sa.time_path(open_request, path=path, time_limit=LIMIT))
    assert timed.clear and wall < HANG
    assert not any("time limit" in n for n in timed.notes)  # 1 s is enough here
    # a limit that passes before the first round: the certified polyline, at rest, said so
    rushed = sa.time_path(open_request, path=path, time_limit=1e-9)
    assert rushed.clear  # the polyline's segments are the path's, certified by plan_path
    assert any(n.startswith("the time limit ran out before the spline") and
               n.endswith("at rest at each waypoint") for n in rushed.notes)
    np.testing.assert_array_equal(rushed.knots, path.waypoints)


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_bad_time_limits_are_refused(request_, value):
    robot, task, boxed, lim, scene = request_
    with pytest.raises(ValueError, match="time_limit must be a number of seconds > 0"):
        sa.max_payload(sa.Request(robot, task, boxed, scene=scene), time_limit=value)
    with pytest.raises(ValueError, match="time_limit must be a finite number > 0"):
        sa.time_path(sa.Request(robot, task, lim, scene=scene), path=np.vstack([START, GOAL]),
                     time_limit=value)
    with pytest.raises(ValueError, match="time_limit must be a number of seconds > 0"):
        sa.solve(sa.Request(robot, task, boxed, scene=scene), time_limit=value)
