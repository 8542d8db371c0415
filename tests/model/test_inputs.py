"""Validation of tasks and limits: errors name the quantity."""

import numpy as np
import pytest

from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import PAPER_TASKS, Task, get_task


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
