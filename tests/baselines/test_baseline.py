"""The time-optimal baseline bounds every smooth trajectory; the CLI links the two."""

import json

import pytest

from strongarm.baselines.timeoptimal import solve_time_optimal
from strongarm.cli import main
from strongarm.model.limits import Limits
from strongarm.model.request import Request
from strongarm.model.robots import PlanarRR
from strongarm.model.task import get_task
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.planning.planner import solve


@pytest.fixture(scope="module")
def t2():
    robot = PlanarRR()
    return robot, get_task("T2"), Limits.percent_of_static(robot, [50, 75])


def test_time_optimal_is_never_slower_than_a_feasible_smooth_trajectory(t2):
    robot, task, limits = t2
    bb = solve_time_optimal(Request(robot, task, limits), guesses=8)
    assert bb.success
    for n in (4, 6):
        res = solve(TrajectoryProblem(robot, task, limits, n), starts=3, seed=1,
                    init="continuation")
        feasible = [o.duration for o in res.starts if o.feasible]
        assert feasible, f"no feasible smooth start for n = {n}"
        assert all(bb.duration <= d for d in feasible)


def test_solve_reports_cached_time_optimal_duration(tmp_path):
    bb_json, out = tmp_path / "bb.json", tmp_path / "s.json"
    args = ["--task", "T2", "--limits", "50%", "75%"]
    assert main(["bangbang", *args, "--guesses", "8", "--samples", "51", "--out",
                 str(bb_json)]) == 0
    bb = json.loads(bb_json.read_text())
    assert bb["success"] and bb["final_state_error"] <= 1e-3
    assert main(["solve", *args, "--starts", "2", "--seed", "1", "--jobs", "1", "--out",
                 str(out), "--no-progress", "--init", "continuation"]) == 0
    d = json.loads(out.read_text())
    assert d["time_optimal_duration"] == pytest.approx(bb["duration"])
    assert d["time_optimal_ratio"] == pytest.approx(d["duration"] / bb["duration"])
    # Different limits: a different problem, so no stale baseline is reported.
    assert main(["solve", "--task", "T2", "--limits", "60%", "90%", "--starts", "1",
                 "--jobs", "1", "--out", str(out), "--no-progress", "--init", "random"]) in (0, 1)
    assert "time_optimal_duration" not in json.loads(out.read_text())


def test_bangbang_bad_input(capsys):
    assert main(["bangbang", "--task", "T1", "--limits", "50%"]) == 2
    assert "--limits needs 2 values" in capsys.readouterr().err
    assert main(["bangbang", "--task", "T1", "--limits", "50%", "75%", "--intervals",
                 "2"]) == 2
    assert "--intervals must be an integer >= 4" in capsys.readouterr().err
