"""The level walk (strongarm.planning.walk): steps at a torque scale, solve's homotopy.

Every claim of the walk is re-checked independently: a returned trajectory with
``strongarm.verify`` at the requested limits (dense grid, forward simulation,
pinocchio.rnea), the "certified at s x the limits" of a stalled walk with ``verify`` at
the limits scaled by s.
"""

import json

import numpy as np
import pytest

import strongarm as sa
from strongarm.cli import main
from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import get_task
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.planning.multistart import StartSpec
from strongarm.planning.walk import (
    FAMILY,
    LevelWalk,
    at_scale,
    step,
    walk_down,
    walk_solves,
)


def _problem(task: str, pct: float, n: int) -> TrajectoryProblem:
    robot = PlanarRR()
    return TrajectoryProblem(robot, get_task(task), Limits.percent_of_static(
        robot, (pct, 1.5 * pct)), n)


def test_budget_in_proportion_to_starts():
    assert walk_solves(0) == 0  # a seed's own solve (0 starts) asks for none
    assert walk_solves(10) == 20
    assert walk_solves(40) == 2 * walk_solves(20)


@pytest.mark.parametrize("scale", [0.0, -1.0, float("nan")])
def test_scale_must_be_positive(scale):
    spec = StartSpec(problem=_problem("T1", 100, 3))
    with pytest.raises(ValueError, match="torque scale must be > 0"):
        at_scale(spec, scale)
    with pytest.raises(ValueError, match="torque scale must be > 0"):
        step(spec, scale, None)


def test_step_solves_at_its_scale():
    # T1 at 100 %/150 % of the static effort is easy (paper Table 4: every n passes)
    spec = StartSpec(problem=_problem("T1", 100, 3))
    s = step(spec, 1.3, None, index=0, family=FAMILY)
    assert s.scale == 1.3 and s.outcome.family == FAMILY and s.iterations > 0
    if s.feasible:  # feasible at 1.3 x means within 1.3 x the limits on the dense grid
        pb = spec.problem
        rep = sa.verify(sa.Request(pb.robot, pb.task, pb.limits.scaled(1.3)),
                        trajectory=pb.trajectory(s.outcome.x))
        assert rep.passed, rep.reasons


def test_walk_does_not_start_beyond_the_bound():
    spec = StartSpec(problem=_problem("T1", 100, 3))
    w = walk_down(spec, np.zeros(spec.problem.n_x), 2.0, solves=10, bound=1.2)
    assert w.stopped == "bound" and not w.steps and w.lowest is None
    assert "was not reached" in w.message() and "1.2 x" in w.message()


def test_walk_with_no_solves_spends_none():
    spec = StartSpec(problem=_problem("T1", 100, 3))
    w = walk_down(spec, np.zeros(spec.problem.n_x), 2.0, solves=0)
    assert isinstance(w, LevelWalk) and w.stopped == "budget" and not w.steps


def _cli(tmp_path, task, pct, n, starts, capsys):
    out = tmp_path / "r.json"
    code = main(["solve", "--task", task, "--splines", str(n), "--limits", f"{pct}%",
                 f"{1.5 * pct}%", "--starts", str(starts), "--jobs", "1", "--no-progress",
                 "--out", str(out)])
    return code, json.loads(out.read_text()), capsys.readouterr().out


def test_walk_reaches_the_requested_level_from_the_effort_solution():
    # T3 on 5 splines: the minimum-effort spline solution (random starts only, no
    # transcription: seconds) needs s_e x 100 %/150 %; asked for s_e / 1.015 of it, the
    # walk starts from that solution at 1.015 x the request and steps down to it
    from strongarm.nlp.options import ProblemOptions

    robot, task = PlanarRR(), get_task("T3")
    base = Limits.percent_of_static(robot, (100, 150))
    pe = TrajectoryProblem(robot, task, base, 5, ProblemOptions(objective="effort",
                                                                max_duration=5.0))
    eff = sa.solve(pe, starts=6, jobs=1, transcription=False)
    assert eff.success
    pt = TrajectoryProblem(robot, task, base.scaled(eff.limit_scale / 1.015), 5)
    w = walk_down(StartSpec(problem=pt), pt.with_x_of(pe, eff.x), 1.015, solves=20)
    assert w.reached is not None and w.stopped == "reached" and w.lowest == 1.0
    assert [s.scale for s in w.steps][0] == 1.015 and w.steps[-1].scale == 1.0
    levels = [s.scale for s in w.steps if s.feasible]  # each level below the last
    assert levels == sorted(levels, reverse=True) and len(set(levels)) == len(levels)
    assert "reached the requested limits" in w.message()
    # independent re-check at the REQUESTED limits, not a looser level
    rep = sa.verify(sa.Request(robot, task, pt.limits),
                    trajectory=pt.trajectory(w.reached.outcome.x))
    assert rep.passed, rep.reasons


def test_stalled_walk_reports_the_lowest_level_and_exits_1(tmp_path, capsys):
    # T1 at 8 %/12 %: below the minimum-effort bound of T1 (8.67 %/13 % for any torque
    # history within 5 s: docs/second_seeded.csv, bound_pct), so no trajectory reaches
    # it; the walk (from the time-optimal seed at 8 x) certifies what it can and says so
    # (the document's walk is the library result's own: res["walk"] = walk.to_dict())
    code, data, out = _cli(tmp_path, "T1", 8, 5, 10, capsys)
    assert code == 1 and not data["success"] and data["t"] == []
    assert "the requested 1 x was not reached" in out and "certified at" in out
    pb = _problem("T1", 8, 5)
    w = data["walk"]
    assert not w["reached"] and w["lowest"] is not None
    assert f"certified at {w['lowest']:.3g} x the limits" in data["message"]
    assert 1.0 < w["lowest"] < w["start"]
    # independent re-check of "certified at s x": the limits scaled by s
    rep = sa.verify(sa.Request(pb.robot, pb.task, pb.limits.scaled(w["lowest"])),
                    trajectory=pb.trajectory(np.asarray(w["lowest_x"])))
    assert rep.passed, rep.reasons


def test_starting_points_time_optimal_first_then_certified_lowest_first():
    from strongarm.planning.start import StartOutcome
    from strongarm.planning.walk import LOOSE, starting_points

    to = StartOutcome(-1, True, False, 1.0, 1.0, 5, 0.1, "converged", 0.2, 0,
                      x=[0.0], x0=[1.0, 2.0], family="time-optimal")
    info = {"effort_x": [3.0], "effort_scale": 1.4, "walk_x": [4.0], "walk_scale": 1.05}
    pts = starting_points([to], info)
    assert [(s, f) for s, _, f in pts] == [(s, "time-optimal") for s in LOOSE] + [
        (1.05, FAMILY), (1.4, "effort")]
    # a point certified at or below the request is no walk's start (it is a start itself)
    assert starting_points([], {"effort_x": [3.0], "effort_scale": 0.9}) == []


@pytest.mark.slow
def test_low_level_request_certifies_close_to_the_minimum_time():
    # issue 29's cheapest request: T4 at 12 %/18 % of the static effort on 40 splines
    # (the seeded second analysis' lowest level there, docs/second_seeded.csv). The
    # time-optimal trajectory at that level, fitted to the splines, is the start that
    # certifies; T within 1.15 x the time-optimal T at that level (T_OPT: strongarm
    # bangbang --task T4 --limits 12% 18%, 64 guesses, benchmarks/bench_reach.py)
    T_OPT = 1.1086
    pb = _problem("T4", 12, 40)
    res = sa.solve(pb, starts=2, jobs=1)
    assert res.success, res.message
    rep = sa.verify(sa.Request(pb.robot, pb.task, pb.limits), trajectory=res.trajectory)
    assert rep.passed, rep.reasons
    assert res.duration <= 1.15 * T_OPT
