"""Richer limits and objectives in the trajectory problem: the torque-speed line and jerk
limits are kept by a solved plan and caught by the certificate; the energy objective trades
time for effort."""

import numpy as np

from strongarm.certify.verification import check_limits, verify_x
from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarArm, PlanarLink, PlanarRR
from strongarm.model.task import Task, get_task
from strongarm.nlp.options import ProblemOptions
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.planning.planner import solve


def test_torque_speed_line_rejects_fast_trajectory():
    robot = PlanarRR()
    lim = Limits.symmetric([1.0, 1.0], stall_torque=[1.0, 1.0], no_load_speed=[2.0, 2.0])
    pb = TrajectoryProblem(robot, get_task("T1"), lim, 6)
    x = pb.straight_line_guess(0.5)  # ~6 rad/s on joint 1: far past the 2 rad/s line
    check = check_limits(pb, x)
    assert check.by_kind["torque_speed"] > 0.5
    rep = verify_x(pb, x)
    assert not rep.passed and any("torque_speed limit exceeded" in r for r in rep.reasons)


def test_single_joint_with_torque_speed_and_jerk_limits_solves():
    arm = PlanarArm([PlanarLink(0.3, 0.0, 0.0, 0.01)], gravity=0.0)
    lim = Limits.symmetric([1.0], stall_torque=[1.2], no_load_speed=[6.0], max_jerk=[2000.0],
                           max_velocity=[5.0])
    pb = TrajectoryProblem(arm, Task([0.0], [1.0]), lim, 4, ProblemOptions(n_points=40))
    res = solve(pb, starts=2, seed=0, init="random")
    assert res.success, res.message
    s = res.sample(501)
    line = np.abs(s["tau"][:, 0] + 1.2 * s["qd"][:, 0] / 6.0)
    assert np.all(line <= 1.2 * (1 + 1e-6))
    assert np.all(np.abs(s["qd"]) <= 5.0 * (1 + 1e-6))
    assert np.all(np.abs(res.trajectory.segment_jerk()[0]) <= 2000.0 * (1 + 1e-9))
    # Minimum time for bang-bang torque 1 N*m on I = 0.01 kg m^2 is 2 sqrt(1 * 0.01 / 1)
    # = 0.2 s; the speed line and smoothness can only make it slower.
    assert res.duration > 0.2


def test_energy_objective_differs_from_time():
    arm = PlanarArm([PlanarLink(0.3, 0.0, 0.0, 0.01)], gravity=0.0)
    lim = Limits.symmetric([1.0])
    task = Task([0.0], [1.0])
    fast = solve(TrajectoryProblem(arm, task, lim, 3, ProblemOptions(n_points=30)), starts=1)
    slow = solve(TrajectoryProblem(arm, task, lim, 3, ProblemOptions(
        n_points=30, objective="weighted", time_weight=1.0, energy_weight=10.0)), starts=1)
    assert fast.success and slow.success
    # The effort term penalises torque, so the weighted optimum is slower and cheaper.
    assert slow.duration > fast.duration
    assert slow.problem.energy(slow.x) < fast.problem.energy(fast.x)
