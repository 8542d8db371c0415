"""End-to-end planning on the paper's RR arm (paper §3.3) through the CLI and the API."""

import json

import numpy as np
import pytest
from paper_cases import T1At50_75

from strongarm.cli import main
from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import get_task
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.nlp.solvers import SolverOptions
from strongarm.planning.multistart import initial_guess
from strongarm.planning.planner import solve


@pytest.fixture(scope="module")
def t1_json(tmp_path_factory):
    out = tmp_path_factory.mktemp("t1") / "t1.json"
    code = main(["solve", "--task", "T1", "--splines", "6", "--limits", "50%", "75%",
                 "--starts", "6", "--seed", "0", "--jobs", "2", "--samples", "2001",
                 "--out", str(out), "--no-progress", "--init", "continuation"])
    assert code == 0
    return json.loads(out.read_text())


def test_t1_certified_duration(t1_json):
    d = t1_json
    assert d["success"] is True
    # Issue bound: certified optimum with 6 splines lies slightly above the paper's
    # 0.7578 s (limits enforced only at 100 points there) and at most 0.760 s.
    assert T1At50_75.paper_duration < d["duration"] <= T1At50_75.certified_bound
    assert d["final_state_error"] < 1e-5


def test_t1_samples_respect_limits_and_boundaries(t1_json):
    d = t1_json
    t = np.array(d["t"])
    assert len(t) == 2001 and t[0] == 0.0 and t[-1] == pytest.approx(d["duration"], abs=1e-12)
    q, qd, qdd = (np.array(d[k]) for k in ("q", "qd", "qdd"))
    tau = PlanarRR().inverse_dynamics(q, qd, qdd)  # recomputed, not read back
    assert np.allclose(tau, np.array(d["tau"]), atol=1e-9)
    upper, lower = np.array(d["limits"]["upper"]), np.array(d["limits"]["lower"])
    assert np.all(tau <= upper * 1.001) and np.all(tau >= lower * 1.001)
    task = get_task("T1")
    assert np.max(np.abs(q[0] - task.start_position)) < 1e-6
    assert np.max(np.abs(q[-1] - task.end_position)) < 1e-6
    assert np.max(np.abs(qd[0])) < 1e-6 and np.max(np.abs(qd[-1])) < 1e-6
    assert d["starts"]["tried"] == 6 and len(d["start_outcomes"]) == 6


def test_results_do_not_depend_on_jobs():
    robot = PlanarRR()
    pb = TrajectoryProblem(robot, get_task("T1"), Limits.percent_of_static(robot, [50, 75]), 4,
                           )
    a = solve(pb, starts=3, seed=5, jobs=1, init="random")
    b = solve(pb, starts=3, seed=5, jobs=2, init="random")
    assert [o.status for o in a.starts] == [o.status for o in b.starts]
    assert np.allclose([o.duration for o in a.starts], [o.duration for o in b.starts])
    assert np.allclose(a.starts[1].x0, initial_guess(pb, 5, 1))


def test_unsolvable_request_is_not_success():
    # 1 % of static effort cannot lift the arm through T1 within 2 s: nothing may be
    # reported as success, and the result says why.
    robot = PlanarRR()
    with pytest.warns(UserWarning, match="these are percent"):  # 1 % is meant here
        lim = Limits.percent_of_static(robot, [1, 1])
    pb = TrajectoryProblem(robot, get_task("T1"), lim, 3)
    from strongarm.nlp.options import ProblemOptions

    pb = TrajectoryProblem(robot, get_task("T1"), lim, 3, ProblemOptions(max_duration=2.0))
    res = solve(pb, starts=2, seed=0, solver=SolverOptions(max_iter=60))
    assert not res.success and res.status in (1, 2)
    assert "feasible" in res.message or "verification" in res.message
    # and why, as far as a 2-start request affords (strongarm.planning.budget): one
    # time-optimal guess (which does not converge here: no torque history found) and no
    # minimum-effort bound, which the explanation says it did not compute
    from strongarm.planning.bounds import explain_failure

    why = explain_failure(res)
    assert why.startswith("tried 2 random ("), why
    assert "not computed, over budget (2 random starts; computed from 13 on)" in why, why
    assert "the minimum-effort bound" in why and "strongarm bangbang" in why


@pytest.mark.parametrize("method", ["sqp", "ipopt", "casadi-sqp"])
def test_every_solver_runs(method):
    robot = PlanarRR()
    pb = TrajectoryProblem(robot, get_task("T1"), Limits.percent_of_static(robot, [100, 150]),
                           4)
    res = solve(pb, starts=2, seed=0, solver=SolverOptions(method=method, max_iter=100),
                init="random")
    assert len(res.starts) == 2  # it may or may not succeed; it must not crash
    assert res.success == (res.verification is not None and res.verification.passed)


def test_default_solver_succeeds_from_random_guesses():
    # 100 %/150 % of static effort, 4 splines: an easy case that the default SQP must
    # solve from the paper's random guesses (it verified 4 of 4 when this was written).
    robot = PlanarRR()
    pb = TrajectoryProblem(robot, get_task("T2"), Limits.percent_of_static(robot, [100, 150]),
                           4)
    res = solve(pb, starts=4, seed=0, init="random")
    assert res.success and res.get("solver") == "sqp"
    assert sum(o.feasible for o in res.starts) >= 2


def test_knot_times_are_constraint_points():
    robot = PlanarRR()
    lim = Limits.percent_of_static(robot, [50, 75])
    from strongarm.nlp.options import ProblemOptions

    with_knots = TrajectoryProblem(robot, get_task("T1"), lim, [3, 4])
    paper = TrajectoryProblem(robot, get_task("T1"), lim, [3, 4],
                              ProblemOptions(knot_points=False))
    knots = np.array([1 / 4, 1 / 3, 1 / 2, 2 / 3, 3 / 4])  # union over both joints
    assert np.allclose(with_knots.knot_s(), knots)
    assert all(np.min(np.abs(with_knots.sample_s - k)) < 1e-15 for k in knots)
    assert paper.sample_s.size == 100 and np.allclose(np.diff(paper.sample_s), 1 / 99)
    # the trapezoidal rule on the uneven points agrees with the even one
    x = with_knots.straight_line_guess(1.0)
    assert with_knots.energy(x) > 0 and paper.energy(x) == pytest.approx(
        with_knots.energy(x), rel=1e-3)
