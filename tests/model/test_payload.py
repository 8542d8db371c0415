"""A payload changes the arm's dynamics as Pinocchio says (strongarm.model.robots.payload)."""

import numpy as np
import pinocchio as pin
import pytest

from strongarm.model.robots import PlanarRR
from strongarm.model.robots.payload import with_payload_mass


def test_payload_changes_dynamics_like_pinocchio():
    robot = with_payload_mass(PlanarRR(), 0.2)
    model = robot.pinocchio_model()
    data = model.createData()
    q, qd, qdd = np.array([0.3, -0.7]), np.array([1.0, 2.0]), np.array([-3.0, 4.0])
    assert robot(q, qd, qdd) == pytest.approx(pin.rnea(model, data, q, qd, qdd), abs=1e-10)
    assert robot.gravity_torque([0, 0])[1] == pytest.approx(
        9.81 * (0.115 * 0.143 + 0.2 * 0.286), rel=1e-12)
