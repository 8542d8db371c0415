"""Plans for the Panda within what its controller enforces, checked the controller's way.

libfranka (``src/command_saturation.cpp``, ``limitRate``; ``include/franka/rate_limiting.h``)
differentiates what it is sent at 1 kHz by finite differences, ``(value_k - value_{k-1}) /
1e-3``, and refuses joint velocities, accelerations, jerks and torque rates beyond its
limits (Panda: 2.175/2.61 rad/s, 15/7.5/10/12.5/15/20/20 rad/s^2,
7500/3750/5000/6250/7500/10000/10000 rad/s^3, 1000 N*m/s). Here a plan is exported at
1 kHz (:func:`strongarm.files.exports.sample_plan`) and differentiated the same way from
its positions alone -- velocity, then acceleration, then jerk, each from the one before --
with the arm at rest before and after the motion (the positions held, the holding torque
before and after), the torques likewise: nothing of the planner's own limit checks is used.
The numbers are written here from libfranka's header, not read from strongarm's profile.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from locations import DATA

import strongarm as sa
from strongarm.files.exports import sample_plan
from strongarm.files.plans import plan_of
from strongarm.model.robots.planar import Payload

pytest.importorskip("pinocchio")

# libfranka include/franka/rate_limiting.h (Panda)
VELOCITY = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])  # kSoftMax..., = URDF
ACCELERATION = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
JERK = np.array([7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0])
TORQUE_RATE = np.full(7, 1000.0)
EPS = 1e-3  # libfranka's kLimitEps
FINGERS = {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}


def _rest_padded(t, values, before, after, steps: int = 3):
    """``values`` (K, dof) at times ``t`` with ``steps`` samples of ``before`` ahead of the
    motion and of ``after`` past it, 1 ms apart (the arm at rest around the motion)."""
    dt = 1e-3
    tt = np.r_[t[0] - dt * np.arange(steps, 0, -1), t, t[-1] + dt * np.arange(1, steps + 1)]
    vv = np.vstack([np.tile(before, (steps, 1)), values, np.tile(after, (steps, 1))])
    return tt, vv


def _differences(t, v):
    return np.diff(v, axis=0) / np.diff(t)[:, None], 0.5 * (t[1:] + t[:-1])


def controller_peaks(result) -> dict[str, np.ndarray]:
    """Per joint, the peak of each finite-difference quantity as a fraction of its limit."""
    plan = plan_of(result)
    s = sample_plan(plan, 1000.0)
    q = s.q[:, :7]
    tt, qq = _rest_padded(s.t, q, q[0], q[-1])
    v, tv = _differences(tt, qq)
    a, ta = _differences(tv, v)
    j, _ = _differences(ta, a)
    robot = plan.robot
    z = np.zeros((1, robot.dof))
    hold0 = robot.inverse_dynamics(s.q[:1], z, z)[0]
    hold1 = robot.inverse_dynamics(s.q[-1:], z, z)[0]
    tt2, tau = _rest_padded(s.t, s.tau, hold0, hold1)
    rate, _ = _differences(tt2, tau)
    return {"velocity": np.abs(v).max(0) / VELOCITY,
            "acceleration": np.abs(a).max(0) / ACCELERATION,
            "jerk": np.abs(j).max(0) / JERK,
            "torque_rate": np.abs(rate[:, :7]).max(0) / TORQUE_RATE}


def _within(peaks: dict[str, np.ndarray]) -> None:
    limits = {"velocity": VELOCITY, "acceleration": ACCELERATION, "jerk": JERK,
              "torque_rate": TORQUE_RATE}
    for kind, frac in peaks.items():
        assert np.all(frac <= 1.0 + EPS / limits[kind]), (kind, frac.round(4).tolist())


def test_the_panda_gets_libfranka_limits_by_default_and_can_turn_them_off():
    robot = sa.example_robot("panda", fixed_positions=FINGERS)
    lim = robot.default_limits()
    np.testing.assert_array_equal(lim.max_acceleration, ACCELERATION)
    np.testing.assert_array_equal(lim.max_jerk, JERK)
    np.testing.assert_array_equal(lim.max_torque_rate, TORQUE_RATE)
    assert "libfranka" in lim.sources["torque-rate"]
    off = sa.Limits.from_urdf(robot, profile="none")
    assert not (off.has_acceleration or off.has_jerk or off.has_torque_rate)
    with pytest.raises(ValueError, match="limit profile must be one of"):
        sa.Limits.from_urdf(robot, profile="franka")
    ur5 = sa.example_robot("ur5")
    assert not ur5.default_limits().has_torque_rate  # no published profile shipped
    with pytest.raises(ValueError, match="is for joints"):
        sa.Limits.from_urdf(ur5, profile="libfranka-panda")


def test_a_plan_in_clutter_is_within_libfranka_limits_at_1_khz():
    robot = sa.example_robot("panda", payload=Payload(3.0, frame="panda_hand_tcp"),
                             fixed_positions=FINGERS)
    folder = DATA / "mbm" / "box_panda"
    req = sa.read_moveit_request(folder / "request0001.yaml", robot)
    robot = req.apply(robot)
    scene = dataclasses.replace(sa.read_moveit_scene(folder / "scene0001.yaml", robot).scene,
                                margin=0.0)
    request = sa.Request(robot, req.task, scene=scene)
    # the ends at rest get zero acceleration: a jerk limit holds across them
    np.testing.assert_array_equal(request.task.start_acceleration, np.zeros(7))
    np.testing.assert_array_equal(request.task.end_acceleration, np.zeros(7))
    res = sa.solve(request)
    assert res.success, res.message
    traj = res.trajectory
    ends = traj.evaluate([0.0, traj.duration], 1), traj.evaluate([0.0, traj.duration], 2)
    assert np.abs(np.concatenate(ends)).max() < 1e-9  # starts and ends at rest
    _within(controller_peaks(res))


def test_an_optimised_plan_is_within_libfranka_limits_at_1_khz():
    robot = sa.example_robot("panda", payload=Payload(3.0, frame="panda_hand_tcp"),
                             fixed_positions=FINGERS)
    start = np.array([0.0, -0.6, 0.0, -2.2, 0.0, 1.6, 0.8])
    end = np.array([1.2, 0.1, -0.4, -1.6, 0.5, 2.2, 0.2])
    res = sa.solve(sa.Request(robot, sa.Task(start, end)), starts=4, seed=1, jobs=1)
    assert res.success, res.message
    peaks = controller_peaks(res)
    _within(peaks)
    # the NLP rides a controller limit somewhere (else this test would not test them)
    assert max(float(p.max()) for k, p in peaks.items() if k != "velocity") > 0.5
