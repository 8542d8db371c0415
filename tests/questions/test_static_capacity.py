"""The static capacity (strongarm.questions.payload.static_capacity): the heaviest payload the
arm can hold at rest along the task, against the closed form of one link."""

import numpy as np
import pytest

from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarArm, PlanarLink, PlanarRR
from strongarm.model.task import Task, get_task
from strongarm.questions.capacity import static_capacity


def test_static_capacity_of_paper_limits_is_zero():
    # At 50 %/75 % of static effort the bare arm cannot hold itself horizontally, and
    # T1's straight path passes within 0.09 rad of that posture.
    robot = PlanarRR()
    cap, why = static_capacity(robot, get_task("T1"), Limits.symmetric([0.409, 0.121]))
    assert cap == 0.0 and "unloaded arm needs" in why


def test_static_capacity_closed_form():
    # One horizontal-start link, rest to rest from -90 deg to 0 deg: the worst posture is
    # horizontal, where holding m at the tip (L = 0.3 m) with a massless link needs
    # m g L <= tau_max  ->  m = tau_max / (g L).
    arm = PlanarArm([PlanarLink(0.3, 0.0, 0.15, 0.0)])
    task = Task([-np.pi / 2], [0.0])
    cap, _ = static_capacity(arm, task, Limits.symmetric([1.0]))
    assert cap == pytest.approx(1.0 / (9.81 * 0.3), rel=1e-9)
