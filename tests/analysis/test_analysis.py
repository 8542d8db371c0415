"""The paper's analyses (strongarm.analysis): database rows, resuming, kill -9, Dask, plots.

Runs are tiny (task T1, n = 2..3, a few starts, N = 30 points) so the file stays fast;
the full first analysis is measured by ``benchmarks/bench_analysis.py``.
"""

from __future__ import annotations

import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from strongarm.analysis import FirstConfig, SecondConfig, Store, plot_all, run_first, run_second
from strongarm.analysis.runner import UnitResult
from strongarm.analysis.second import LEVELS_JOINT1, Walk, _spec, resume_walk
from strongarm.cli import main
from strongarm.cli.analysis import parse_limits_pct, parse_splines
from strongarm.planning.start import StartOutcome

REF = {"T1": 0.7}  # s; the paper's Bang-bang time, to skip the time-optimal solve here
TINY = FirstConfig(tasks=("T1",), splines=(2, 3), starts=3, n_points=30, init="random")
TIMING = ("wall_time_s", "created_at")


def content(directory: str, analysis: str | None = None) -> list[dict]:
    """Rows without their timing columns."""
    with Store(directory, create=False) as s:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in s.rows(analysis)]


@pytest.fixture(scope="module")
def first_dir(tmp_path_factory):
    d = str(tmp_path_factory.mktemp("first"))
    s = run_first(d, TINY, jobs=1, progress=False, reference_durations_s=REF)
    assert (s.units_run, s.rows_written, s.rows_skipped) == (6, 6, 0)
    return d


# ---------------------------------------------------------------- first analysis
def test_rows_written(first_dir):
    rows = content(first_dir)
    assert len(rows) == 6
    assert {(r["n_splines"], r["start_index"]) for r in rows} == {
        (n, i) for n in (2, 3) for i in range(3)}
    for r in rows:
        assert r["analysis"] == "first" and r["task"] == "T1" and r["level"] == 0
        assert (r["limit1_pct"], r["limit2_pct"]) == (50.0, 75.0)
        assert (r["seed"], r["init"], r["solver"], r["n_points"]) == (0, "random", "sqp", 30)
        assert r["outcome"] in ("feasible", "converged-infeasible", "failed")
        assert (r["duration"] is None) == (r["outcome"] == "failed")
        assert (r["x"] is not None) == (r["outcome"] == "feasible")
    with Store(first_dir) as s:
        assert all(r["wall_time_s"] > 0 for r in s.rows("first"))
        assert s.references()[("T1", 50.0, 75.0)] == (0.7, "given")
        assert len(s.done_keys("first")) == 6
    with open(os.path.join(first_dir, "first.csv")) as f:
        lines = f.read().splitlines()
    assert len(lines) == 3 and lines[0].startswith("task,n_splines,")
    assert os.path.getsize(os.path.join(first_dir, "fig4.png")) > 1000


def test_rerun_skips_finished_rows(first_dir):
    before = content(first_dir)
    s = run_first(first_dir, TINY, jobs=1, progress=False, reference_durations_s=REF)
    assert (s.units_run, s.rows_written, s.rows_skipped) == (0, 0, 6)
    assert content(first_dir) == before


def test_more_starts_run_only_the_new_ones(first_dir, tmp_path):
    d = str(tmp_path / "copy")
    shutil.copytree(first_dir, d)
    before = content(d)
    more = FirstConfig(tasks=("T1",), splines=(2,), starts=4, n_points=30, init="random")
    s = run_first(d, more, jobs=1, progress=False, reference_durations_s=REF)
    assert (s.units_run, s.rows_written, s.rows_skipped) == (1, 1, 3)
    after = content(d)
    assert [r for r in after if r["start_index"] < 3] == before
    assert [(r["n_splines"], r["start_index"]) for r in after if r["start_index"] == 3] == [
        (2, 3)]


def _cli_first(out: str, starts: int) -> list[str]:
    return [sys.executable, "-m", "strongarm.cli", "analysis", "first", "--out", out,
            "--tasks", "T1", "--splines", "2-3", "--starts", str(starts), "--points", "30",
            "--jobs", "2", "--reference", "paper", "--no-progress", "--init", "random"]


def _count(out: str) -> int:
    path = os.path.join(out, "analysis.sqlite")
    if not os.path.exists(path):
        return 0
    try:
        with sqlite3.connect(path, timeout=5) as c:
            return int(c.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
    except sqlite3.OperationalError:  # schema not created yet
        return 0


def test_killed_run_resumes_to_the_same_rows(tmp_path):
    starts = 12
    killed, clean = str(tmp_path / "killed"), str(tmp_path / "clean")
    proc = subprocess.Popen(_cli_first(killed, starts), start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while _count(killed) < 3 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its worker processes
    proc.wait()
    n_killed = _count(killed)
    assert 0 < n_killed < 2 * starts, "the run should be killed partway"
    with sqlite3.connect(os.path.join(killed, "analysis.sqlite")) as c:
        assert c.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    done = subprocess.run(_cli_first(killed, starts), capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{n_killed} already done" in done.stdout
    cfg = FirstConfig(tasks=("T1",), splines=(2, 3), starts=starts, n_points=30, init="random",
                      reference="paper")
    run_first(clean, cfg, jobs=1, progress=False)  # uninterrupted, in this process
    assert len(content(clean)) == 2 * starts
    assert content(killed) == content(clean)


def test_dask_gives_the_same_rows(first_dir, tmp_path):
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        s = run_first(str(tmp_path), TINY, scheduler=cluster.scheduler_address,
                      progress=False, reference_durations_s=REF)
        assert s.units_run == 6
        # The second analysis too: walks, warm starts and the winner logic.
        cfg = SecondConfig(tasks=("T1",), splines=(3,), starts=2, n_points=30, init="random")
        run_second(str(tmp_path / "second-dask"), cfg, scheduler=cluster.scheduler_address,
                   progress=False)
    assert content(str(tmp_path)) == content(first_dir)
    run_second(str(tmp_path / "second-local"), cfg, jobs=1, progress=False)
    assert content(str(tmp_path / "second-dask")) == content(str(tmp_path / "second-local"))


def test_plot_regenerates_from_database(first_dir, capsys):
    csv_path = os.path.join(first_dir, "first.csv")
    png = os.path.join(first_dir, "fig4.png")
    with open(csv_path) as f:
        before = f.read()
    os.unlink(csv_path)
    os.unlink(png)
    assert main(["analysis", "plot", first_dir]) == 0
    with open(csv_path) as f:
        assert f.read() == before
    assert os.path.getsize(png) > 1000
    assert "first.csv" in capsys.readouterr().out


# ---------------------------------------------------------------- second analysis
def test_second_analysis_walk(tmp_path):
    cfg = SecondConfig(tasks=("T1",), splines=(3,), starts=2, n_points=30, init="random")
    d = str(tmp_path)
    s = run_second(d, cfg, jobs=2, progress=False)
    assert s.units_run >= 2
    rows = content(d)
    for analysis in ("second", "second-continuation"):
        mine = [r for r in rows if r["analysis"] == analysis]
        levels = sorted({r["level"] for r in mine})
        assert levels == list(range(len(levels)))
        for r in mine:
            assert r["limit1_pct"] == LEVELS_JOINT1[r["level"]]
            assert r["limit2_pct"] == pytest.approx(1.5 * r["limit1_pct"])
        for lv in levels[:-1]:  # every passed level ends at its first feasible start
            here = sorted((r for r in mine if r["level"] == lv), key=lambda r: r["start_index"])
            assert [r["outcome"] == "feasible" for r in here] == [False] * (len(here) - 1) + [True]
        if analysis == "second-continuation":
            assert all(r["start_index"] == -1 for r in mine if r["level"] > 0
                       and r["outcome"] == "feasible" and r["start_index"] < 0)
    with open(os.path.join(d, "second.csv")) as f:
        assert len(f.read().splitlines()) == 3
    assert os.path.exists(os.path.join(d, "fig6.png"))
    again = run_second(d, cfg, jobs=1, progress=False)
    assert (again.units_run, again.rows_written) == (0, 0)
    assert content(d) == rows
    os.unlink(os.path.join(d, "second.csv"))
    assert any(p.endswith("second.csv") for p in plot_all(d))


def _fake(index: int, feasible: bool) -> UnitResult:
    o = StartOutcome(index, feasible, feasible, 1.0, 1.0, 1, 0.1, "x", -1.0, 0,
                     [0.0, 1.0] if feasible else [])
    return UnitResult(o, 0.0, 1.0)


@pytest.mark.parametrize("arrival", [[0, 1, 2, 3], [3, 2, 1, 0], [2, 0, 3, 1]])
def test_level_winner_is_the_lowest_feasible_index(arrival):
    feasible = {0: False, 1: True, 2: True, 3: False}
    cfg = SecondConfig(tasks=("T1",), splines=(2,), starts=5, n_points=10, init="random")
    w = Walk("second", "T1", 2, _spec("T1", 2, cfg), 5)
    w.start_level(0)
    units = [w.next_unit() for _ in range(4)]
    assert [u.index for u in units] == [0, 1, 2, 3]
    written: list[int] = []
    for i in arrival:
        w.deliver(0, _fake(i, feasible[i]), lambda walk, r: written.append(r.outcome.index))
    assert written == [0, 1] and w.level == 1 and w.lowest == 0
    # Replaying those rows resumes at level 1 with the winner's solution.
    w2 = Walk("second-continuation", "T1", 2, w.spec, 5)
    resume_walk(w2, [{"level": 0, "start_index": 0, "outcome": "failed", "x": None},
                     {"level": 0, "start_index": 1, "outcome": "feasible",
                      "x": "[0.0, 1.0]"}])
    assert (w2.level, w2.lowest, w2.prev_x) == (1, 0, [0.0, 1.0])
    assert w2.next_unit().index == -1 and w2.next_unit() is None  # warm start runs alone


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs, match", [
    ({"tasks": ("T9",)}, "--tasks: unknown task 'T9'"),
    ({"splines": (1, 2)}, "--splines: numbers of splines must be integers >= 2"),
    ({"starts": 0}, "--starts must be an integer >= 1"),
    ({"seed": -1}, "--seed must be an integer >= 0"),
    ({"n_points": 1}, "--points must be an integer >= 2"),
    ({"solver": "newton"}, "solver must be one of"),
    ({"init": "zeros"}, "init must be one of"),
    ({"limits_pct": (50.0, 0.0)}, "--limits needs two percentages > 0"),
    ({"limits_pct": (40.0, 60.0), "reference": "paper"}, "--reference paper"),
])
def test_bad_first_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FirstConfig(**kwargs)


def test_bad_second_config():
    with pytest.raises(ValueError, match="variant must be one of"):
        SecondConfig(variant="sideways")


@pytest.mark.parametrize("text, match", [
    ("x", "--splines: expected an integer or a range"), ("5-3", "--splines: empty range"),
    ("1-3", "--splines: numbers of splines must be integers >= 2"), ("", "no value")])
def test_bad_splines(text, match):
    with pytest.raises(ValueError, match=match):
        parse_splines(text)


def test_parse_ok():
    assert parse_splines("2-4") == (2, 3, 4)
    assert parse_splines("6") == (6,)
    assert parse_splines("2,6") == (2, 6)
    assert parse_limits_pct(["50%", "75%"]) == (50.0, 75.0)
    with pytest.raises(ValueError, match="--limits needs 2 values"):
        parse_limits_pct(["50%"])
    with pytest.raises(ValueError, match="--limits: not a percentage"):
        parse_limits_pct(["50%", "lots%"])
    # bare numbers are not guessed to be percent (they would be N*m elsewhere)
    with pytest.raises(ValueError, match="with a % sign"):
        parse_limits_pct(["0.4", "0.1"])
    with pytest.raises(ValueError, match="at most 100 values, each at most 200"):
        parse_splines("2-1000000")


@pytest.mark.parametrize("argv, match", [
    (["first", "--tasks", "T7"], "--tasks: unknown task 'T7'"),
    (["first", "--splines", "0-3"], "--splines"),
    (["first", "--limits", "50%"], "--limits needs 2 values"),
    (["first", "--jobs", "0"], "--jobs must be an integer >= 1"),
    (["second", "--starts", "0"], "--starts must be an integer >= 1"),
    (["second", "--scheduler", " "], "--scheduler: empty address"),
])
def test_bad_cli_input_exits_2(tmp_path, capsys, argv, match):
    out = str(tmp_path / "out")
    assert main(["analysis", *argv, "--out", out, "--no-progress"]) == 2
    assert match in capsys.readouterr().err
    assert not os.path.exists(out)  # nothing was written


def test_plot_needs_a_database(tmp_path, capsys):
    assert main(["analysis", "plot", str(tmp_path)]) == 2
    assert "no analysis database" in capsys.readouterr().err


def test_other_limits_need_another_directory(first_dir):
    cfg = FirstConfig(tasks=("T1",), splines=(2,), starts=1, n_points=30, init="random",
                      limits_pct=(40.0, 60.0))
    with pytest.raises(ValueError, match="--limits: .* already holds first-analysis rows"):
        run_first(first_dir, cfg, jobs=1, progress=False, reference_durations_s=REF)


def test_bounds_on_demand_computes_a_wanted_bound_once(tmp_path, monkeypatch):
    # The first analysis's seed units read the effort bound through bounds_on_demand:
    # a miss on a wanted bound computes it (once; then cached, for every limit of its
    # shape), any other bound stays cached-only. The solver is a stand-in here.
    import numpy as np

    from strongarm.baselines import cache, effortbound
    from strongarm.model.limits import Limits
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task

    monkeypatch.setenv("STRONGARM_CACHE", str(tmp_path))
    calls = []

    class Fake:
        def to_dict(self, samples):
            t = np.linspace(0.0, 1.0, samples)
            return {"success": True, "limit_scale": 0.5, "duration": 1.0, "t": t.tolist(),
                    "q": np.zeros((samples, 2)).tolist(), "guesses": [{}] * 3,
                    "candidates": []}

    def fake(request, **kw):
        calls.append((request.task.name, kw["guesses"], kw["jobs"]))
        return Fake()

    monkeypatch.setattr(effortbound, "solve_effort_bound", fake)
    robot = PlanarRR()
    half = Limits.percent_of_static(robot, (50, 75))
    full = Limits.percent_of_static(robot, (100, 150))
    t1, t2 = get_task("T1"), get_task("T2")
    assert cache.cached_effort_bound(robot, t1, half, 5.0) is None
    with cache.bounds_on_demand([(robot, t1, half, 5.0)], guesses=3):
        assert cache.cached_effort_bound(robot, t2, half, 5.0) is None  # not wanted
        assert cache.cached_effort_bound(robot, t1, half, 4.0) is None  # other horizon
        a = cache.cached_effort_bound(robot, t1, half, 5.0)
        b = cache.cached_effort_bound(robot, t1, full, 5.0)  # same shape: same bound
    assert calls == [("T1", 3, 1)]
    assert a["limit_scale"] == pytest.approx(2 * b["limit_scale"])
    assert cache.cached_effort_bound(robot, t1, half, 5.0)["limit_scale"] == a["limit_scale"]
    with cache.bounds_on_demand([(robot, t2, half, 5.0)], guesses=3):
        pass
    assert cache.cached_effort_bound(robot, t2, half, 5.0) is None  # the block is over
