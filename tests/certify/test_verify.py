"""verify() must reject what is not feasible, whatever the solver said."""

import numpy as np
import pytest
from paper_cases import T1At50_75

from strongarm.certify.dynamics import simulate
from strongarm.certify.verification import Tolerances, check_limits, verify_x
from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import get_task
from strongarm.nlp.options import ProblemOptions
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.nlp.solvers import NLPSolver, SolverOptions


@pytest.fixture(scope="module")
def t1():
    robot = PlanarRR()
    lim = Limits.percent_of_static(robot, T1At50_75.percent)
    # the paper's problem: constraints at the N = 100 even points only (no knot points)
    return TrajectoryProblem(robot, get_task("T1"), lim, T1At50_75.n_splines,
                             ProblemOptions(knot_points=False))


@pytest.fixture(scope="module")
def sampled_optimum(t1):
    """T1 solved with the limits enforced at the N = 100 points only (the paper's way),
    reached by continuation from the straight line. IPOPT: this fine continuation path
    goes through every level with it; the SQP stalls at one of them."""
    solver = NLPSolver(t1, SolverOptions(method="ipopt"))
    x = t1.straight_line_guess(1.0)
    for factor in (8, 6, 4, 3, 2.5, 2, 1.7, 1.5, 1.3, 1.15, 1.0):
        raw = solver(x, t1.parameters((), factor))
        assert raw.converged, factor
        x = raw.x
    return x


def test_too_fast_trajectory_is_rejected(t1):
    x = t1.straight_line_guess(0.3)  # far too fast for 50 %/75 % of static effort
    rep = verify_x(t1, x)
    assert not rep.passed
    assert any("torque limit exceeded" in r for r in rep.reasons)
    assert rep.max_torque_violation_nm > 0.1


def test_sampled_optimum_breaks_limits_between_points(t1, sampled_optimum):
    # Paper §3.3 reports 0.7578 s for this case; our N = 100 optimum is within 0.1 %.
    assert sampled_optimum[-1] == pytest.approx(T1At50_75.paper_duration, rel=1e-3)
    g = np.asarray(t1.constraint_function(sampled_optimum, t1.parameters())).ravel()
    assert np.all(g <= t1.ubg + 1e-8) and np.all(g >= t1.lbg - 1e-8)  # fine at samples
    check = check_limits(t1, sampled_optimum)
    assert 1e-4 < check.max_violation < 0.02  # a fraction of a percent between them
    rep = verify_x(t1, sampled_optimum)
    assert not rep.passed and "torque limit exceeded" in rep.reasons[0]


def test_simulation_catches_a_wrong_model(t1, sampled_optimum):
    heavy = PlanarRR(payload_mass=0.05)
    traj = t1.trajectory(sampled_optimum)

    class Mismatched:
        dof = 2
        inverse_dynamics = t1.robot.inverse_dynamics
        forward_dynamics_reference = heavy.forward_dynamics_reference

    sim = simulate(Mismatched(), t1.task, traj)
    assert sim.final_state_error > 1e-2
    own = simulate(t1.robot, t1.task, traj)
    assert own.final_state_error < 1e-7  # same model: integration error only


def test_boundary_error_is_zero_by_construction(t1, sampled_optimum):
    rep = verify_x(t1, sampled_optimum, simulate_dynamics=False)
    assert rep.boundary_error < 1e-12
    assert "forward simulation not run" in rep.reasons


def test_tolerances_validation():
    with pytest.raises(ValueError, match="tolerance limit_rel"):
        Tolerances(limit_rel=0)
    with pytest.raises(ValueError, match="dense_factor"):
        Tolerances(dense_factor=0)


def test_extra_limits_are_checked(t1, sampled_optimum):
    robot = t1.robot
    lim = Limits.symmetric([1.0, 1.0], max_velocity=[1.0, 1.0])
    pb = TrajectoryProblem(robot, t1.task, lim, 6, ProblemOptions())
    check = check_limits(pb, sampled_optimum)
    assert check.by_kind["velocity"] > 1.0  # this fast swing far exceeds 1 rad/s


def test_quick_check_agrees_on_a_clear_excess(t1, sampled_optimum):
    # quick mode skips the search between grid points only when the grid already shows
    # an excess > 100 x tolerance: same verdict, same places, a lower bound on the excess.
    full = check_limits(t1, sampled_optimum)
    quick = check_limits(t1, sampled_optimum, quick=True)
    assert quick.max_violation > 100 * Tolerances().limit_rel
    assert quick.max_violation <= full.max_violation + 1e-15
    assert quick.max_violation == pytest.approx(full.max_violation, rel=1e-2)
    assert quick.worst_s and full.worst_s
    assert min(abs(quick.worst_s[0] - s) for s in full.worst_s) < 1e-3


# ---------------------------------------------------------------- windowed simulation
def _torque_error(robot, traj, joint: int, size_nm: float, start: float, length: float):
    """The planned torques plus ``size_nm`` on ``joint`` for t in [start, start + length]."""
    def torque(t):
        q, qd, qdd = traj.states([t])
        tau = robot.inverse_dynamics(q[0], qd[0], qdd[0]).copy()
        if start <= t <= start + length:
            tau[joint] += size_nm
        return tau
    return torque


@pytest.fixture(scope="module")
def t1_plan(t1, sampled_optimum):
    return t1.trajectory(sampled_optimum)


def test_windowed_simulation_of_a_consistent_plan_passes(t1, t1_plan):
    sim = simulate(t1.robot, t1.task, t1_plan)
    assert sim.success and sim.max_defect_rate < 1e-9  # integration error only
    assert sim.growth_rate is not None and sim.growth_rate > 0  # the RR arm hangs unstably
    assert sim.longest_window_s <= 1.0 / sim.growth_rate + 1e-12
    assert sim.windows >= 6  # at least the knot intervals


@pytest.mark.parametrize("joint", [0, 1])
def test_one_percent_torque_error_for_five_percent_of_the_motion_fails(t1, t1_plan, joint):
    T = t1_plan.duration
    size = 0.01 * float(t1.limits.torque_range()[joint])  # 1 % of the limit
    torque = _torque_error(t1.robot, t1_plan, joint, size, 0.40 * T, 0.05 * T)
    sim = simulate(t1.robot, t1.task, t1_plan, torque=torque, open_loop=False)
    assert sim.max_defect_rate > 100 * Tolerances().defect_rate
    a, b = sim.worst_window
    assert b > 0.40 * T and a < 0.45 * T  # found where the error was


def test_a_payload_one_percent_off_in_the_simulated_model_fails():
    # plan with 0.05 kg at the tip, simulate with 1.01 x 0.05 kg (Pinocchio's ABA)
    planned, heavier = PlanarRR(payload_mass=0.05), PlanarRR(payload_mass=0.0505)
    lim = Limits.percent_of_static(planned, [100, 150])
    pb = TrajectoryProblem(planned, get_task("T1"), lim, 6)
    traj = pb.trajectory(pb.straight_line_guess(1.0))

    class Mismatched:
        dof = 2
        inverse_dynamics = planned.inverse_dynamics
        forward_dynamics_reference = heavier.forward_dynamics_reference
        pinocchio_model = heavier.pinocchio_model

    bad = simulate(Mismatched(), pb.task, traj, open_loop=False)
    assert bad.max_defect_rate > 100 * Tolerances().defect_rate
    good = simulate(planned, pb.task, traj, open_loop=False)
    assert good.max_defect_rate < 1e-9


@pytest.mark.slow
def test_long_slow_heavy_swing_passes_where_open_loop_diverges():
    # A UR5 carrying 14.3 kg (the payload) for 8 s near the upright posture,
    # where the open-loop dynamics grow ~16-fold per second: the plan is exactly
    # consistent, so the windows pass although the open-loop state leaves it by > 1.
    import strongarm as sa

    robot = sa.example_robot("ur5", payload=sa.Payload(14.3, frame="tool0"))
    task = sa.Task(start_position=[0, -1.45, 0.1, -1.57, 0, 0],
                   end_position=[1.0, -1.75, -0.2, -1.4, 0.5, 0])
    pb = TrajectoryProblem(robot, task, Limits.from_urdf(robot), 6)
    traj = pb.trajectory(pb.straight_line_guess(8.0))
    sim = simulate(robot, task, traj)
    assert sim.success and sim.max_defect_rate < 1e-8
    assert sim.growth_rate > 5.0
    assert sim.final_state_error > 1e-5 and sim.open_loop_horizon_s < 8.0  # drifts away
    rep = verify_x(pb, pb.join(traj.knots, traj.duration), simulate_dynamics=True)
    assert not any("simulation" in r for r in rep.reasons)
    assert rep.inverse_dynamics_error_nm < 1e-9  # own RNEA vs pinocchio.rnea


def test_planned_torques_are_checked_against_pinocchio_rnea(t1, sampled_optimum):
    rep = verify_x(t1, sampled_optimum, simulate_dynamics=False)
    assert rep.inverse_dynamics_error_nm < 1e-12

    class Wrong(PlanarRR):  # the planner's equations with a 1e-3 N*m error on joint 2
        def _inverse_dynamics_expr(self, q, qd, qdd):
            tau = super()._inverse_dynamics_expr(q, qd, qdd)
            tau[1] += 1e-3
            return tau

    pb = TrajectoryProblem(Wrong(), t1.task, t1.limits, t1.n_splines,
                           ProblemOptions(knot_points=False))
    rep = verify_x(pb, sampled_optimum, simulate_dynamics=False)
    assert rep.inverse_dynamics_error_nm == pytest.approx(1e-3, rel=1e-6)
    assert any("pinocchio.rnea" in r for r in rep.reasons)


def test_tolerances_name_the_defect_rate():
    with pytest.raises(ValueError, match="tolerance defect_rate"):
        Tolerances(defect_rate=float("nan"))


def test_an_acceleration_step_from_rest_is_refused_under_a_jerk_or_rate_limit():
    """Under a jerk or torque-rate limit the arm at rest before t = 0 cannot start with an
    acceleration: the samples inside [0, T] never show that step, the certificate says it."""
    from strongarm.certify.verification import acceleration_steps, verify_trajectory

    robot = PlanarRR(2.0)
    task = get_task("T1")
    lim = Limits.symmetric([1e4, 1e4], max_torque_rate=[1e9, 1e9])
    pb = TrajectoryProblem(robot, task, Limits.symmetric([1e4, 1e4]), 6)
    traj = pb.trajectory(pb.straight_line_guess(1.0))
    assert abs(traj.evaluate([0.0], 2)).max() > 1.0  # it starts accelerating at once
    steps = acceleration_steps(task, lim, traj)
    assert len(steps) == 2 and "jumps by" in steps[0] and "at the start" in steps[0]
    rep = verify_trajectory(robot, task, lim, traj, simulate_dynamics=False)
    assert not rep.passed and any("where the arm is at rest" in r for r in rep.reasons)
    assert acceleration_steps(task, Limits.symmetric([1e4, 1e4]), traj) == []  # no such limit
    moving = type(task)(task.start_position, task.end_position, start_velocity=[1.0, 0.0],
                        end_velocity=[0.0, 1.0])
    assert acceleration_steps(moving, lim, traj) == []  # not at rest there: no step
