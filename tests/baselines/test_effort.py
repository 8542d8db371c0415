"""The effort objective (least limit scale s) and its bound over any torque history."""

import math

import numpy as np
import pytest

import strongarm as sa
from strongarm import defaults
from strongarm.baselines import cache
from strongarm.baselines.effortbound import MAX_STEP, exact_scale, solve_effort_bound
from strongarm.baselines.transcription import default_substeps, rk4_function
from strongarm.certify.verification import check_limits
from strongarm.model.limits import Limits
from strongarm.model.robots.planar import PlanarArm, PlanarLink, PlanarRR
from strongarm.model.task import Task, get_task
from strongarm.nlp.options import ProblemOptions
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.nlp.sqp import CasadiFunctions
from strongarm.planning.planner import solve

INERTIA, TAU_MAX, DQ, HORIZON = 0.02, 0.5, 1.2, 1.0  # kg m^2, N m, rad, s

# Second analysis with the paper's protocol (docs/second.csv, `strongarm analysis second`,
# 200 failed random starts per level): lowest Table 4 level reached with 6 splines, as a
# fraction of 100 %/150 % of static effort; the trajectories took at most 2.4 s.
WALK_N6 = {"T1": 0.34, "T2": 0.34, "T3": 0.50, "T4": 0.28}


def _effort_problem(robot, task, limits, n, horizon, **kw):
    return TrajectoryProblem(robot, task, limits, n,
                             ProblemOptions(objective="effort", max_duration=horizon, **kw))


def test_effort_layout_and_pointwise_functions_equal_casadi():
    robot = PlanarRR()
    pb = _effort_problem(robot, get_task("T3"), Limits.percent_of_static(robot, [50, 75]), 5,
                         5.0)
    assert pb.n_x == 2 * 4 + 2 and pb.t_index == 8
    x = np.r_[np.linspace(-1, 1, 8), 2.0, 0.7]
    assert pb.duration_of(x) == 2.0 and pb.limit_scale_of(x) == 0.7
    ref = CasadiFunctions(pb.nlp())
    p = pb.parameters()
    f, grad, g, J = pb.pointwise().first(x, p)
    f2, grad2, g2, J2 = (np.asarray(a, float) for a in ref.first(x, p))
    assert float(f) == pytest.approx(0.7) and grad[-1] == 1.0 and np.sum(grad) == 1.0
    np.testing.assert_allclose(g, g2.ravel(), atol=1e-12)
    np.testing.assert_allclose(J, J2, atol=1e-10)


@pytest.fixture(scope="module")
def double_integrator():
    robot = PlanarArm([PlanarLink(length=0.3, mass=0.0, com=0.0, inertia=INERTIA)],
                      gravity=0.0, name="single")
    task = Task(start_position=[0.0], end_position=[DQ], name="rest-to-rest")
    return robot, task, Limits.symmetric([TAU_MAX])


def test_bound_of_a_double_integrator_is_the_closed_form(double_integrator):
    # Within T <= H, the least |tau| moving I qdd = tau by DQ from rest to rest is
    # bang-bang with the switch at H/2: DQ = (tau/I) H^2/4, so s = 4 DQ I / (H^2 tau_max).
    robot, task, limits = double_integrator
    expected = 4 * DQ * INERTIA / (HORIZON**2 * TAU_MAX)
    res = solve_effort_bound(sa.Request(robot, task, limits, max_duration=HORIZON), guesses=3,
                             jobs=1)
    assert res.success, res.message
    assert res.limit_scale == pytest.approx(expected, rel=2e-3)
    assert res.duration == pytest.approx(HORIZON, rel=1e-6)
    assert exact_scale(res.torques, limits) == pytest.approx(res.limit_scale)
    assert res.max_defect <= 1e-5


def test_coarse_search_returns_the_fine_answer():
    # A pendulum (gravity: the RK4 steps matter) swung through 3 rad within 1 s at a
    # weak torque. The independent computation: every guess on the fine (2.5 ms) NLP,
    # search_step=None (the code before the coarse search). The cheap search must report
    # the same minimum, and its nodes must be those of the fine NLP: the fine RK4 steps
    # join them to 1e-9 (IPOPT's constraint tolerance), the coarse ones (5 ms here) miss
    # by 4.7e-8, so an unpolished coarse solution would fail the first check.
    robot = PlanarArm([PlanarLink(length=0.1, mass=1.0, com=0.1, inertia=0.001)],
                      gravity=9.81, name="pendulum")
    task = Task(start_position=[-1.5], end_position=[1.5], name="swing")
    req = sa.Request(robot, task, Limits.symmetric([1.0]), max_duration=1.0)
    new = solve_effort_bound(req, guesses=2, jobs=1, compile=False)
    fine = solve_effort_bound(req, guesses=2, jobs=1, compile=False, search_step=None)
    assert new.success and fine.success, (new.message, fine.message)
    assert new.limit_scale == pytest.approx(fine.limit_scale, rel=1e-6)
    assert new.duration == pytest.approx(fine.duration, rel=1e-6)
    sol = new._direct
    h = sol.duration / sol.n

    def mismatch(steps):
        ends = rk4_function(robot, steps).map(sol.n)(sol.states[:-1].T, sol.torques.T,
                                                      np.full((1, sol.n), h))
        return float(np.max(np.abs(np.asarray(ends).T - sol.states[1:])))

    fine_steps = default_substeps(sol.n, 1.0, MAX_STEP)
    coarse_steps = default_substeps(sol.n, 1.0, defaults.BOUND_SEARCH_STEP)
    assert (fine_steps, coarse_steps) == (4, 2)
    assert mismatch(fine_steps) <= 1e-9 < 1e-8 < mismatch(coarse_steps)
    assert new.max_defect <= 1e-6


def test_search_step_is_in_the_cache_key_and_checked(monkeypatch):
    robot = PlanarRR()
    task, unit = get_task("T1"), Limits.percent_of_static(robot, [50, 75])

    def name():
        return cache.key(robot, task, unit, **cache._effort_settings(5.0, 0, 100, None))

    before = name()
    monkeypatch.setattr(defaults, "BOUND_SEARCH_STEP", 0.005)
    assert name() != before  # a bound from other search steps is computed anew
    with pytest.raises(ValueError, match="search_step must be None or a finite step"):
        solve_effort_bound(sa.Request(robot, task, unit), search_step=0.0)


def test_smooth_effort_of_a_double_integrator_is_above_the_bound(double_integrator):
    # A C2 spline cannot switch its torque instantly, so it needs more than bang-bang;
    # with 10 pieces not much more.
    robot, task, limits = double_integrator
    bound = 4 * DQ * INERTIA / (HORIZON**2 * TAU_MAX)
    res = solve(_effort_problem(robot, task, limits, 10, HORIZON), starts=4, jobs=1)
    assert res.success, res.message
    assert bound < res.limit_scale < 1.6 * bound
    # a smooth rest-to-rest move, symmetric in time: the peak torque is the limit
    assert res.duration == pytest.approx(HORIZON, rel=1e-6)


def test_certified_scale_is_an_independent_feasibility_check(double_integrator):
    # Re-check through a different problem: the time objective at limits scaled by s.
    robot, task, limits = double_integrator
    pe = _effort_problem(robot, task, limits, 6, HORIZON)
    res = solve(pe, starts=3, jobs=1)
    assert res.success
    s = res.limit_scale
    pt = TrajectoryProblem(robot, task, limits.scaled(s), 6)
    x = pt.with_x_of(pe, res.x)
    assert check_limits(pt, x).max_violation <= 1e-6
    # and 1 % less torque is not enough for this trajectory
    tight = TrajectoryProblem(robot, task, limits.scaled(0.99 * s), 6)
    assert check_limits(tight, x).max_violation > 1e-3


EFFORT_HORIZON = 3.0  # s: the walk's trajectories below took at most 2.4 s


@pytest.fixture(scope="module")
def paper_efforts():
    """Bound (32 guesses, T <= 3 s) and smooth effort (6 splines, seeded) of T1..T4 at
    100 %/150 % of static effort."""
    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, [100, 150])
    out = {}
    for name in ("T1", "T2", "T3", "T4"):
        task = get_task(name)
        bound = cache.effort_bound(robot, task, limits, EFFORT_HORIZON, jobs=2)
        smooth = solve(_effort_problem(robot, task, limits, 6, EFFORT_HORIZON), starts=10,
                       jobs=2)
        out[name] = (bound, smooth)
    return out


@pytest.mark.parametrize("name", ["T1", "T2", "T3", "T4"])
def test_smooth_scale_is_at_or_above_the_bound(paper_efforts, name):
    bound, smooth = paper_efforts[name]
    assert bound["success"] and smooth.success, smooth.message
    assert bound["limit_scale"] <= smooth.limit_scale


@pytest.mark.parametrize("name", ["T1", "T2", "T3", "T4"])
def test_smooth_scale_is_at_or_below_the_walk(paper_efforts, name):
    # one optimisation finds at least what the paper's walk over 15 levels found
    _, smooth = paper_efforts[name]
    assert smooth.limit_scale <= WALK_N6[name] + 1e-9


def test_effort_result_json(paper_efforts):
    _, smooth = paper_efforts["T3"]
    d = smooth.to_dict(samples=11)
    assert d["objective"] == "effort" and d["limit_scale"] == pytest.approx(smooth.limit_scale)
    assert d["max_duration_s"] == EFFORT_HORIZON and d["units"]["limit_scale"]
    assert d["starts"]["winner_family"] in ("transcription", "refined", "random")
    assert sum(c["tried"] for c in d["starts"]["families"].values()) == d["starts"]["tried"]
    assert math.isfinite(d["duration"]) and d["duration"] <= EFFORT_HORIZON
