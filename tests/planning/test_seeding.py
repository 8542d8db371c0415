"""Seeds that know the dynamics: fitted knots and exact refinement n -> k n."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from strongarm.certify.verification import boundary_error
from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import Task, get_task
from strongarm.nlp.options import ProblemOptions
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.planning.seeds import embed, fit_knots, nests, refinement_chain

ROBOT = PlanarRR()
LIMITS = Limits.percent_of_static(ROBOT, [50, 75])


def _problem(n, task=None):
    return TrajectoryProblem(ROBOT, task or get_task("T3"), LIMITS, n)


@settings(max_examples=25, deadline=None)
@given(n=st.integers(2, 12), factor=st.integers(2, 4), seed=st.integers(0, 10_000),
       duration=st.floats(0.2, 5.0))
def test_refinement_reproduces_the_trajectory(n, factor, seed, duration):
    # Knots on n pieces are a subset of those on k n pieces: the same C2 cubic spline.
    rng = np.random.default_rng(seed)
    coarse, fine = _problem(n), _problem(n * factor)
    x = np.r_[rng.uniform(-3, 3, coarse.n_x - 1), duration]
    x_fine = embed(coarse, x, fine)
    a, b = coarse.trajectory(x), fine.trajectory(x_fine)
    t = np.linspace(0.0, duration, 997)
    for order in (0, 1, 2):
        scale = max(1.0, float(np.max(np.abs(a.evaluate(t, order)))))
        assert np.max(np.abs(a.evaluate(t, order) - b.evaluate(t, order))) <= 1e-12 * scale


def test_refinement_keeps_feasibility_and_the_objective():
    coarse, fine = _problem(5), _problem(10)
    x = coarse.straight_line_guess(2.0)
    x_fine = embed(coarse, x, fine)
    assert fine.duration_of(x_fine) == coarse.duration_of(x)
    # the same torques everywhere, so the same limit check
    s = np.linspace(0, 1, 301)
    tau_a = coarse.constraint_values(x, s)
    tau_b = fine.constraint_values(x_fine, s)
    assert np.max(np.abs(tau_a - tau_b)) < 1e-10


@settings(max_examples=25, deadline=None)
@given(n=st.integers(2, 15), seed=st.integers(0, 10_000))
def test_fitted_seed_satisfies_the_boundary_conditions_exactly(n, seed):
    rng = np.random.default_rng(seed)
    task = Task([0.1, -0.4], [1.3, 0.7], start_velocity=[0.5, -1.0],
                end_velocity=[2.0, -1.5])
    pb = _problem(n, task)
    t = np.linspace(0.0, 1.7, 53)
    q = rng.normal(size=(t.size, 2))  # anything: the boundary conditions are built in
    qd = rng.normal(size=(t.size, 2))
    x = fit_knots(pb, t, q, qd)
    assert boundary_error(task, pb.trajectory(x)) <= 1e-12


def test_fit_of_a_spline_recovers_its_knots():
    pb = _problem(7)
    rng = np.random.default_rng(3)
    x = np.r_[rng.uniform(-2, 2, pb.n_x - 1), 1.3]
    traj = pb.trajectory(x)
    t = np.linspace(0.0, 1.3, 200)
    q, qd, _ = traj.states(t)
    np.testing.assert_allclose(fit_knots(pb, t, q, qd), x, atol=1e-10)


def test_fit_stretches_time_and_keeps_the_effort_scale():
    pe = TrajectoryProblem(ROBOT, get_task("T1"), LIMITS, 6,
                           ProblemOptions(objective="effort", max_duration=5.0))
    t = np.linspace(0.0, 1.0, 30)
    q = np.linspace(get_task("T1").start_position, get_task("T1").end_position, 30)
    x = fit_knots(pe, t, q, duration=2.5, limit_scale=0.4)
    assert pe.duration_of(x) == 2.5 and pe.limit_scale_of(x) == 0.4


def test_fit_rejects_bad_samples():
    pb = _problem(4)
    with pytest.raises(ValueError, match="q must have shape"):
        fit_knots(pb, np.linspace(0, 1, 5), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="t must start at 0 s"):
        fit_knots(pb, np.linspace(0.1, 1, 5), np.zeros((5, 2)))


def test_refinement_chain():
    assert refinement_chain(40) == [5, 10, 20, 40]
    assert refinement_chain(9) == [3, 9]
    assert refinement_chain(7) == [7]
    assert refinement_chain(6) == [3, 6]
    assert refinement_chain(4) == [4]
    assert nests([5, 5], [10, 20]) and not nests([4], [6])
