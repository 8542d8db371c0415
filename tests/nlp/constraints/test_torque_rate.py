"""The torque-rate limit kind: |d tau/dt| <= max_torque_rate (N*m/s), certified between
samples and on both sides of every knot (the jerk, so the rate, jumps there)."""

from __future__ import annotations

import numpy as np
import pytest

import strongarm as sa
from strongarm.certify.verification import check_trajectory_limits, verify_x
from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarArm, PlanarLink, PlanarRR
from strongarm.model.task import Task, get_task
from strongarm.nlp.options import ProblemOptions
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.planning.planner import solve


def _random_x(pb: TrajectoryProblem, seed: int = 0, duration: float = 1.2) -> np.ndarray:
    x = np.zeros(pb.n_x)
    x[:pb.t_index] = np.random.default_rng(seed).normal(0.0, 0.5, pb.t_index)
    x[pb.t_index] = duration
    return x


def _piece_rate(robot, traj, k: int, t: np.ndarray) -> np.ndarray:
    """|d tau/dt| (K, dof) at times ``t`` of piece ``k``, from the piece's own polynomial in
    time (central differences in t, the polynomial continued past the piece's ends):
    nothing of the limit kind's own derivative."""
    p, h = np.polynomial.polynomial, 1e-6

    def states(tt):
        cols = []
        for j in range(traj.dof):
            s_j, c = traj.polynomials(j)
            u = tt - s_j[k]
            cols.append([p.polyval(u, p.polyder(c[k], m)) if m else p.polyval(u, c[k])
                         for m in range(3)])
        return [np.stack([cols[j][m] for j in range(traj.dof)], axis=1) for m in range(3)]

    ahead = robot.inverse_dynamics(*states(t + h))
    behind = robot.inverse_dynamics(*states(t - h))
    return np.abs(ahead - behind) / (2 * h)


def _peak(robot, traj, rate: np.ndarray, samples: int = 801) -> float:
    """The largest |d tau/dt| / rate over every piece, its ends included: sampled, then
    sampled again 1000x finer around each piece's best sample."""
    starts, _ = traj.polynomials(0)
    best = -np.inf
    for k in range(starts.size - 1):
        t = np.linspace(starts[k], starts[k + 1], samples)
        i = int(np.argmax(np.max(_piece_rate(robot, traj, k, t) / rate, axis=1)))
        fine = np.linspace(t[max(i - 1, 0)], t[min(i + 1, samples - 1)], 2001)
        best = max(best, float(np.max(_piece_rate(robot, traj, k, fine) / rate)))
    return best


def test_symbolic_rows_match_a_finite_difference_in_time():
    # the NLP's rows (CasADi's forward derivative) against tau's change along the motion
    robot = PlanarRR(2.0)
    lim = Limits.symmetric([300.0, 100.0], max_torque_rate=[400.0, 300.0])
    pb = TrajectoryProblem(robot, get_task("T1"), lim, 6)
    x = _random_x(pb)
    traj = pb.trajectory(x)
    s = (np.arange(6) + 0.37) / 6  # inside the pieces: one jerk each
    cols = [i for i, k in enumerate(pb.point_kinds) if k[0] == "torque_rate"]
    rows = pb.constraint_values(x, s)[:, cols] * lim.max_torque_rate
    t, h = s * traj.duration, 1e-6
    tau = [robot.inverse_dynamics(*traj.states(t + d)) for d in (h, -h)]
    np.testing.assert_allclose(rows, (tau[0] - tau[1]) / (2 * h), rtol=1e-6, atol=1e-6)


def test_the_certificate_finds_the_true_peak_on_either_side_of_a_knot():
    robot = PlanarRR(2.0)
    lim = Limits.symmetric([300.0, 100.0], max_torque_rate=[400.0, 300.0])
    pb = TrajectoryProblem(robot, get_task("T1"), lim, 6)
    for seed in range(4):
        traj = pb.trajectory(_random_x(pb, seed))
        peak = _peak(robot, traj, lim.max_torque_rate) - 1.0
        found = check_trajectory_limits(robot, lim, traj).by_kind["torque_rate"]
        assert found == pytest.approx(peak, abs=1e-6)


def test_a_motion_beyond_the_rate_is_refused_by_name():
    robot = PlanarRR(2.0)
    lim = Limits.symmetric([1e4, 1e4], max_torque_rate=[50.0, 50.0])
    pb = TrajectoryProblem(robot, get_task("T1"), lim, 6)
    rep = verify_x(pb, _random_x(pb))
    assert not rep.passed
    assert any("torque_rate limit exceeded" in r for r in rep.reasons), rep.reasons


def test_on_a_single_inertia_the_rate_is_a_jerk_limit():
    # tau = I qdd for one link without gravity (I = 0.01 kg m^2, no mass): |d tau/dt| <= 20
    # N*m/s is |qddd| <= 2000 rad/s^3 -- the same problem, so the same optimum
    arm = PlanarArm([PlanarLink(0.3, 0.0, 0.0, 0.01)], gravity=0.0)
    opts = ProblemOptions(n_points=40)
    task = Task([0.0], [1.0], start_acceleration=[0.0], end_acceleration=[0.0])
    rate = solve(TrajectoryProblem(arm, task, Limits.symmetric([1.0], max_torque_rate=[20.0]),
                                   5, opts), starts=3, seed=0, init="random")
    jerk = solve(TrajectoryProblem(arm, task, Limits.symmetric([1.0], max_jerk=[2000.0]), 5,
                                   opts), starts=3, seed=0, init="random")
    assert rate.success and jerk.success, (rate.message, jerk.message)
    assert np.all(np.abs(rate.trajectory.segment_jerk()[0]) * 0.01 <= 20.0 * (1 + 1e-6))
    assert rate.duration == pytest.approx(jerk.duration, rel=1e-5)


def test_a_request_with_a_rate_limit_starts_and_ends_without_acceleration():
    robot = PlanarRR(2.0)
    lim = Limits.symmetric([300.0, 100.0], max_torque_rate=[2000.0, 2000.0])
    req = sa.Request(robot, get_task("T1"), lim)
    np.testing.assert_array_equal(req.task.start_acceleration, [0.0, 0.0])
    np.testing.assert_array_equal(req.task.end_acceleration, [0.0, 0.0])
    given = sa.Request(robot, Task([0, 0], [1, 1], start_acceleration=[1.0, 0.0]), lim)
    np.testing.assert_array_equal(given.task.start_acceleration, [1.0, 0.0])  # kept
    moving = sa.Request(robot, Task([0, 0], [1, 1], end_velocity=[1.0, 0.0]), lim)
    assert moving.task.end_acceleration is None  # not at rest there: left free


def test_negative_or_nan_rates_are_refused_by_name():
    with pytest.raises(ValueError, match="max_torque_rate must be > 0"):
        Limits.symmetric([1.0, 1.0], max_torque_rate=[-1.0, 5.0])
    with pytest.raises(ValueError, match="max_torque_rate must not be NaN"):
        Limits.symmetric([1.0, 1.0], max_torque_rate=[np.nan, 5.0])
