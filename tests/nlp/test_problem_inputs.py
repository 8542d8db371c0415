"""Validation of problems: errors name the quantity; the decision vector's layout round-trips."""

import pytest

from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import Task, get_task
from strongarm.nlp.options import ProblemOptions
from strongarm.nlp.problem import TrajectoryProblem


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
