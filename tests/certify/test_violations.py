"""A failed request names the constraint kinds its closest iterate still broke."""

import numpy as np
import pytest

import strongarm as sa
from strongarm.certify.violations import stayed_violated
from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import get_task
from strongarm.planning.start import StartOutcome


def _failed(x, pct=50):
    """A result of T1 at pct %/1.5 pct % on 3 splines whose only start stopped at ``x``."""
    robot = PlanarRR()
    pb = sa.TrajectoryProblem(robot, get_task("T1"),
                              Limits.percent_of_static(robot, (pct, 1.5 * pct)), 3)
    res = sa.TrajectoryResult.__new__(sa.TrajectoryResult)
    res.update(problem=pb, starts=[StartOutcome(0, False, False, 0.1, 0.1, 9, 0.0, "stopped",
                                                float("nan"), 0, x=list(x))])
    return pb, res


def test_a_too_short_motion_breaks_the_torque_limits():
    # T = 0.05 s, far below T1's time-optimal 0.6475 s (strongarm bangbang): the straight
    # line through the knots needs many times the torque limits at both joints
    pb, _ = _failed([0.0])
    x = pb.straight_line_guess(duration=0.05)
    _, res = _failed(x)
    why = stayed_violated(res)
    names = PlanarRR().joint_names
    assert why.startswith("the closest iterate still broke")
    assert f"torque at {names[0]}" in why and f"torque at {names[1]}" in why


def test_a_slow_motion_breaks_nothing_and_says_nothing():
    # 3 s for T1 at 150 %/225 % of the static effort: the slow straight line needs little
    # more than gravity's torque, within every limit at the samples (at 50 % it is not: the
    # arm cannot hold itself there, the paper's reason to swing)
    pb, _ = _failed([0.0], 150)
    _, res = _failed(pb.straight_line_guess(duration=3.0), 150)
    assert stayed_violated(res) == ""


@pytest.mark.parametrize("x", [[], [np.nan] * 3, [1.0, 2.0]])
def test_no_usable_iterate_gives_no_phrase(x):
    _, res = _failed(x)
    assert stayed_violated(res) == ""
