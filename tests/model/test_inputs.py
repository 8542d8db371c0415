"""Validation of tasks, limits and problems: errors name the quantity."""

import numpy as np
import pytest

from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import PAPER_TASKS, Task, get_task
from strongarm.nlp.options import ProblemOptions
from strongarm.nlp.problem import TrajectoryProblem


def test_paper_tasks_table3():
    # Gallant & Gosselin 2016, Table 3.
    t4 = get_task("t4")
    assert t4.start_position.tolist() == [0.79, -0.79]
    assert t4.end_position.tolist() == [-1.57, 0.0]
    assert t4.end_velocity.tolist() == [10.74, -5.49]
    assert get_task("T2").start_position[0] == -4.01
    assert sorted(PAPER_TASKS) == ["T1", "T2", "T3", "T4"]


@pytest.mark.parametrize("kwargs, match", [
    ({"start_position": [0, np.nan], "end_position": [0, 0]}, "start_position must be finite"),
    ({"start_position": [0, 0], "end_position": [0]}, "end_position must have 2 values"),
    ({"start_position": [[0, 0]], "end_position": [0, 0]}, "start_position must be a vector"),
    ({"start_position": [0, 0], "end_position": [0, 0], "end_velocity": [1, np.inf]},
     "end_velocity must be finite"),
])
def test_bad_tasks(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Task(**kwargs)


def test_unknown_task():
    with pytest.raises(KeyError, match="unknown task 'T9'"):
        get_task("T9")


@pytest.mark.parametrize("kwargs, match", [
    ({"torque_lower": [-1, -1], "torque_upper": [1, -2]}, "torque_lower must be below"),
    ({"torque_lower": [-1, np.nan], "torque_upper": [1, 1]}, "torque_lower must be finite"),
    ({"torque_lower": [-1, -1], "torque_upper": [1, 1], "max_velocity": [-1, 1]},
     "max_velocity must be > 0"),
    ({"torque_lower": [-1, -1], "torque_upper": [1, 1], "max_jerk": [1, 2, 3]},
     "max_jerk must have 2 values"),
    ({"torque_lower": [-1, -1], "torque_upper": [1, 1], "stall_torque": [1, 1]},
     "stall_torque and no_load_speed"),
    ({"torque_lower": [-1, -1], "torque_upper": [1, 1], "position_lower": [1, 0],
      "position_upper": [0, 1]}, "position_lower must be below"),
])
def test_bad_limits(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Limits(**kwargs)


def test_bad_symmetric_and_percent_limits():
    with pytest.raises(ValueError, match="max_torque must be > 0"):
        Limits.symmetric([0.4, -0.1])
    with pytest.raises(ValueError, match="percentage must have 2 values"):
        Limits.percent_of_static(PlanarRR(), [50])


def test_limits_round_trip():
    lim = Limits.symmetric([0.4, 0.1], max_velocity=[3, np.inf], stall_torque=[0.5, 0.2],
                           no_load_speed=[10, 12])
    again = Limits.from_dict(lim.to_dict())
    for name in ("torque_upper", "max_velocity", "stall_torque", "position_lower"):
        assert np.array_equal(getattr(again, name), getattr(lim, name))


def test_problem_rejects_mismatches():
    robot = PlanarRR()
    lim = Limits.percent_of_static(robot, [50, 75])
    task3 = Task([0, 0, 0], [1, 1, 1])
    with pytest.raises(ValueError, match="task 'custom' has 3 joints"):
        TrajectoryProblem(robot, task3, lim)
    with pytest.raises(ValueError, match="n_splines needs 1 or 2 values"):
        TrajectoryProblem(robot, get_task("T1"), lim, [3, 4, 5])
    with pytest.raises(ValueError, match="n_points"):
        ProblemOptions(n_points=1)
    with pytest.raises(ValueError, match="objective must be one of"):
        ProblemOptions(objective="speed")
    with pytest.raises(ValueError, match="duration bounds"):
        ProblemOptions(min_duration=0.0)


def test_problem_layout_round_trip():
    robot = PlanarRR()
    pb = TrajectoryProblem(robot, get_task("T3"), Limits.percent_of_static(robot, [50, 75]),
                           [3, 5])
    x = pb.join([[1, 2], [3, 4, 5, 6]], 0.9)
    knots, t = pb.split(x)
    assert t == 0.9 and knots[1].tolist() == [3, 4, 5, 6]
    traj = pb.trajectory(x)
    assert traj.evaluate([0.9], 1)[0] == pytest.approx([4.20, 3.20])
    with pytest.raises(ValueError, match="joint 0 needs 2 knots"):
        pb.join([[1], [3, 4, 5, 6]], 0.9)
