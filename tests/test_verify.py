"""verify() must reject what is not feasible, whatever the solver said."""

import numpy as np
import pytest
from paper_cases import T1At50_75

from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import get_task
from strongarm.nlp.problem import ProblemOptions, TrajectoryProblem
from strongarm.nlp.solvers import NLPSolver, SolverOptions
from strongarm.planning.verification import Tolerances, check_limits, simulate, verify_x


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
