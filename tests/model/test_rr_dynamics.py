"""The paper's RR arm against Pinocchio on an equivalent model built in code."""

import numpy as np
import pinocchio as pin
import pytest
from paper_cases import PaperRR

from strongarm.model.limits import Limits
from strongarm.model.robots import PAPER_TABLE2, PlanarRR


def reference_model(payload=0.0, link2_length=0.286):
    """Independent Pinocchio model from Table 2 (built here, not by strongarm)."""
    p = PAPER_TABLE2
    model = pin.Model()
    model.gravity.linear = np.array([0.0, -9.81, 0.0])
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    model.appendBodyToJoint(j1, pin.Inertia(p["m1"], np.array([p["a1"], 0, 0]),
                                            np.diag([0, 0, p["I1"]])), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([p["L1"], 0, 0])),
                        "j2")
    model.appendBodyToJoint(j2, pin.Inertia(p["m2"], np.array([p["a2"], 0, 0]),
                                            np.diag([0, 0, p["I2"]])), pin.SE3.Identity())
    if payload:
        model.appendBodyToJoint(j2, pin.Inertia(payload, np.array([link2_length, 0, 0]),
                                                np.zeros((3, 3))), pin.SE3.Identity())
    return model


@pytest.mark.parametrize("payload", [0.0, 0.35])
def test_inverse_dynamics_matches_rnea(payload):
    robot = PlanarRR(payload_mass=payload)
    model = reference_model(payload)
    data = model.createData()
    rng = np.random.default_rng(42)
    q, qd, qdd = (rng.uniform(-4, 4, (50, 2)) for _ in range(3))
    tau = robot.inverse_dynamics(q, qd, qdd)
    for k in range(50):
        ref = pin.rnea(model, data, q[k], qd[k], qdd[k])
        assert np.max(np.abs(tau[k] - ref)) < 1e-10


def test_static_effort_is_the_papers():
    assert PlanarRR().static_effort() == pytest.approx(PaperRR.static_effort, abs=1e-6)


def test_mass_matrix_and_forward_dynamics_are_consistent():
    robot = PlanarRR()
    model = reference_model()
    data = model.createData()
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, qd, tau = rng.uniform(-3, 3, (3, 2))
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        assert robot.mass_matrix(q) == pytest.approx(m, abs=1e-12)
        ref = pin.aba(model, data, q, qd, tau)
        assert robot.forward_dynamics(q, qd, tau) == pytest.approx(ref, abs=1e-9)


def test_percent_limits():
    lim = Limits.percent_of_static(PlanarRR(), [50, 75])
    assert lim.torque_upper == pytest.approx([0.409121, 0.120994], abs=1e-6)
    assert lim.torque_lower == pytest.approx(-lim.torque_upper)


def test_bad_robot_input():
    with pytest.raises(ValueError, match="payload mass"):
        PlanarRR(payload_mass=-1.0)
    with pytest.raises(ValueError, match="link2_length"):
        PlanarRR(link2_length=0.0)
    robot = PlanarRR()
    with pytest.raises(ValueError, match="q must have 2 columns"):
        robot.inverse_dynamics(np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(KeyError, match="unknown joint"):
        robot.joint_index("elbow")
