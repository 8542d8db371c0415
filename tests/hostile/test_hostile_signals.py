"""Hostile but realistic input: exit 2 with a message naming the quantity, no traceback,
no file written, read-only commands that never write (issue: hostile input)."""

import json
import os
import sqlite3
from pathlib import Path

import pytest
from locations import EXAMPLES, ROOT

from strongarm.analysis.first import FirstConfig, _check_existing_limits
from strongarm.analysis.store import Store
from strongarm.cli import main
from strongarm.files.spec import load_spec
from strongarm.model.robots import URDFRobot

SOLVE = ["solve", "--task", "T1", "--limits", "50%", "75%", "--no-progress"]


def _run(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = sorted(os.listdir(tmp_path))
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    if code != 0:
        assert sorted(os.listdir(tmp_path)) == before  # nothing left behind
    return code, err


@pytest.mark.parametrize("extra, match", [
    (["--splines", "1e20"], "--splines must be at most 200 per joint"),
    (["--splines", "1000"], "--splines must be at most 200"),
    (["--points", "1000000"], "--points must be at most 20000"),
    (["--samples", "10000000"], "--samples must be at most 100001"),
    (["--starts", "10000000"], "--starts must be at most 100000"),
    (["--out", "."], "is a directory"),
])
def test_sizes_and_outputs_are_bounded(extra, match, capsys, tmp_path, monkeypatch):
    code, err = _run(SOLVE + extra, capsys, tmp_path, monkeypatch)
    assert code == 2 and match in err


def test_bangbang_intervals_bounded(capsys, tmp_path, monkeypatch):
    code, err = _run(["bangbang", "--task", "T1", "--limits", "50%", "75%", "--intervals",
                      "100000"], capsys, tmp_path, monkeypatch)
    assert code == 2 and "--intervals must be at most 5000" in err


@pytest.mark.parametrize("argv, match", [
    (["--start-position", "0,0", "--end-position", "1,1", "--end-velocity", "nan,0"],
     "--end-velocity must be finite"),
    (["--start-position", "0,0,0", "--end-position", "1,1"], "--start-position needs 2 values"),
    (["--start-position", "0,abc", "--end-position", "1,1"], "--start-position: expected numbers"),
    # found by test_fuzz: an empty --task beside explicit positions reached the planner
    (["--start-position", "0,0", "--end-position", "1,0.5", "--task", ""], "--task is empty"),
])
def test_task_messages_name_the_option(argv, match, capsys, tmp_path, monkeypatch):
    code, err = _run(["solve", "--limits", "1", "1", "--no-progress", *argv], capsys,
                     tmp_path, monkeypatch)
    assert code == 2 and match in err


def test_analysis_limits_need_percent_signs(capsys, tmp_path, monkeypatch):
    code, err = _run(["analysis", "first", "--out", "d", "--limits", "0.4", "0.1"], capsys,
                     tmp_path, monkeypatch)
    assert code == 2 and "with a % sign" in err


def test_animation_of_an_endless_result_is_refused(capsys, tmp_path, monkeypatch):
    doc = {"t": [0.0, 5e301], "q": [[0.0, 0.0], [1.0, 1.0]], "duration": 5e301,
           "robot": {"name": "planar_rr"}}
    (tmp_path / "r.json").write_text(json.dumps(doc))
    code, err = _run(["animate", "r.json", "--out", "a.gif"], capsys, tmp_path, monkeypatch)
    assert code == 2 and "give --duration" in err


@pytest.mark.parametrize("content", [b"\x00garbage\xff" * 300, b"just text\n" * 50])
def test_analysis_plot_refuses_non_databases_and_writes_nothing(content, capsys, tmp_path,
                                                                monkeypatch):
    (tmp_path / "analysis.sqlite").write_bytes(content)
    code, err = _run(["analysis", "plot", "."], capsys, tmp_path, monkeypatch)
    assert code == 2 and "analysis database" in err
    assert (tmp_path / "analysis.sqlite").read_bytes() == content


def test_analysis_plot_never_writes_into_a_foreign_database(capsys, tmp_path, monkeypatch):
    db = tmp_path / "analysis.sqlite"
    conn = sqlite3.connect(db)
    conn.execute("CREATE TABLE customers (id INTEGER, name TEXT)")
    conn.commit()
    conn.close()
    before = db.read_bytes()
    code, err = _run(["analysis", "plot", "."], capsys, tmp_path, monkeypatch)
    assert code == 2 and "not a strongarm analysis database" in err
    assert db.read_bytes() == before  # no tables added, journal mode unchanged
    code, err = _run(["analysis", "first", "--out", ".", "--tasks", "T1", "--splines", "2"],
                     capsys, tmp_path, monkeypatch)
    assert code == 2 and "not a strongarm analysis database" in err
    assert db.read_bytes() == before


def test_a_second_configuration_on_one_directory_is_refused(tmp_path):
    a = FirstConfig(tasks=("T1",), splines=(2,), starts=1, limits_pct=(50.0, 75.0))
    b = FirstConfig(tasks=("T1",), splines=(2,), starts=1, limits_pct=(40.0, 60.0))
    with Store(str(tmp_path)) as s1, Store(str(tmp_path)) as s2:  # two runs at once
        _check_existing_limits(s1, a)
        with pytest.raises(ValueError, match="holds \\(or is running\\) a first analysis at "
                                             "50% 75%"):
            _check_existing_limits(s2, b)
        _check_existing_limits(s2, a)  # the same configuration may join


def test_a_second_failure_cap_on_one_directory_is_refused(tmp_path):
    from strongarm.analysis.second import SecondConfig, claim_failure_cap

    with Store(str(tmp_path)) as s1, Store(str(tmp_path)) as s2:
        claim_failure_cap(s1, SecondConfig(tasks=("T1",), splines=(2,), starts=10))
        with pytest.raises(ValueError, match="stops a walk after 10 failed starts"):
            claim_failure_cap(s2, SecondConfig(tasks=("T1",), splines=(2,), starts=20))


@pytest.mark.parametrize("old, new, match", [
    ('<mass value="0.5"/>', '<mass value="nan"/>', "mass must be finite and >= 0 kg"),
    ('<mass value="0.5"/>', '<mass value="-0.5"/>', "mass must be finite and >= 0 kg"),
    ('<mass value="0.5"/>', '<mass value="heavy"/>', "mass is not a number"),
    ('ixx="1e-4" ixy="0"', 'ixx="-1" ixy="0"', "inertia must be positive semi-definite"),
    ('ixx="1e-4" ixy="0"', 'ixx="inf" ixy="0"', "inertia must be finite"),
])
def test_physically_impossible_urdf_is_refused(tmp_path, old, new, match):
    text = (EXAMPLES / "planar3.urdf").read_text()
    assert old in text
    bad = tmp_path / "bad.urdf"
    bad.write_text(text.replace(old, new, 1))
    with pytest.raises(ValueError, match=match):
        URDFRobot(bad)


@pytest.mark.parametrize("doc, match", [
    ('[robot]\nbuiltin = "planar_rr"\ntask = "T1"\n', r"section \[task\] is missing"),
    ('task = "T1"\n[robot]\nbuiltin = "planar_rr"\n', r"\[task\] must be a table"),
    ('[robot]\nbuiltin = "planar_rr"\n[limits]\ntorque = [1, 1]\n[task]\n'
     'start_position = ["a", 0]\nend_position = [1, 1]\n',
     r"\[task\] start_position must be numbers"),
    ('[robot]\nbuiltin = "planar_rr"\n[limits]\ntorque = [1, 1]\n[task]\n'
     'start_position = [0, 0, 0]\nend_position = [1, 1]\n',
     r"\[task\] start_position must have 2 values"),
])
def test_spec_messages_name_the_key(tmp_path, doc, match):
    p = tmp_path / "s.toml"
    p.write_text(doc)
    with pytest.raises(ValueError, match=match):
        load_spec(p)


@pytest.mark.slow
@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_interrupt_with_workers_stops_and_leaves_nothing(tmp_path, sig):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "r.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "strongarm.cli", "solve", "--task", "T1", "--limits", "50%",
         "75%", "--starts", "3000", "--jobs", "2", "--init", "random", "--out", str(out),
         "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(8.0)  # into the multi-start (compiled kernels are cached by the session)
    proc.send_signal(getattr(signal, sig))
    try:
        _, err = proc.communicate(timeout=60)  # a hang check, not a timing assertion
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail(f"{sig} did not stop the run with --jobs 2 within 60 s")
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- issue 20: stop when told
# Every case runs the command line in a process group of its own, with real signals, and
# a wall-clock ceiling as the subprocess's timeout (a hang check, not a speed test).
STOP_CEILING_S = 5.0  # after the signal (the contract: 130 within 2 s)
ANSWER_CEILING_S = 30.0  # the four requests below (they answer in under 10 s here)
REPO = ROOT


def _cli(args, cache, **kw):
    import subprocess
    import sys

    env = dict(os.environ, STRONGARM_CACHE=str(cache), MPLBACKEND="Agg")
    return subprocess.Popen([sys.executable, "-m", "strongarm.cli", *map(str, args)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, **kw)


def _group(pgid: int) -> list[str]:
    """Live (not zombie) processes of process group ``pgid``, from /proc."""
    out = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
            cmd = Path(f"/proc/{pid}/cmdline").read_text().replace("\0", " ")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(f"{pid} {cmd[:100]}")
    return out


def _solving(pgid: int) -> bool:
    """Whether a process of the group has a compiled kernel loaded: solver work has begun
    (kernels are mapped right before the first solve)."""
    for entry in _group(pgid):
        try:
            if "/kernels/" in Path(f"/proc/{entry.split()[0]}/maps").read_text():
                return True
        except OSError:
            pass
    return False


@pytest.fixture(scope="module")
def session_cache(tmp_path_factory):
    """The test session's cache (tests/conftest.py): kernels compiled once serve all."""
    return Path(os.environ.get("STRONGARM_CACHE") or tmp_path_factory.mktemp("cache"))


SIGNAL_COMMANDS = {
    "solve": lambda out: ["solve", "--task", "T1", "--limits", "50%", "75%", "--starts",
                          "3000", "--out", out / "r.json", "--no-progress"],
    "solve-random": lambda out: ["solve", "--task", "T1", "--limits", "50%", "75%",
                                 "--starts", "3000", "--init", "random", "--out",
                                 out / "r.json"],
    "bangbang": lambda out: ["bangbang", "--task", "T2", "--limits", "50%", "75%",
                             "--guesses", "1000", "--out", out / "bb.json"],
    "payload": lambda out: ["payload", "--task", "T1", "--limits", "2", "1", "--starts",
                            "3000", "--out", out / "p.json", "--no-progress"],
    "analysis-second": lambda out: ["analysis", "second", "--tasks", "T1", "--splines", "3",
                                    "--starts", "200", "--out", out / "an",
                                    "--no-progress"],
}


@pytest.mark.slow
@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("jobs", [1, 2])
@pytest.mark.parametrize("command", sorted(SIGNAL_COMMANDS))
def test_a_signal_stops_every_command_at_once(command, jobs, sig, session_cache, tmp_path):
    import signal
    import subprocess
    import time

    out = tmp_path / "out"
    out.mkdir()
    proc = _cli([*SIGNAL_COMMANDS[command](out), "--jobs", jobs], session_cache)
    deadline = time.monotonic() + 180  # a cold cache compiles its kernels first
    while not _solving(proc.pid) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    assert proc.poll() is None, f"{command} ended before the signal: {proc.stderr.read()}"
    time.sleep(0.5)  # into the solvers (IPOPT, the SQP, a pool, the effort bound ...)
    proc.send_signal(getattr(signal, sig))
    try:
        _, err = proc.communicate(timeout=STOP_CEILING_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail(f"{sig} did not stop {command} --jobs {jobs} within {STOP_CEILING_S} s")
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "internal error" not in err
    left = _group(proc.pid)
    for _ in range(20):  # the resource tracker of spawned workers ends on its own
        if not left:
            break
        time.sleep(0.1)
        left = _group(proc.pid)
    assert left == [], left
    written = sorted(p.name for p in out.rglob("*"))
    # an analysis keeps its finished rows (the database), nothing else; no partial file
    assert set(written) <= {"an", "analysis.sqlite", "analysis.sqlite-wal",
                            "analysis.sqlite-shm"}, written


@pytest.mark.slow
@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_an_interrupted_dask_run_cancels_its_tasks_and_keeps_the_cluster(sig, session_cache,
                                                                         tmp_path):
    import signal
    import subprocess
    import time

    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        def queued() -> int:
            return sum(len(v) for v in client.processing().values()) + len(client.who_has())

        proc = _cli(["analysis", "second", "--tasks", "T1", "--splines", "3", "--starts",
                     "200", "--init", "random", "--scheduler", cluster.scheduler_address,
                     "--out", tmp_path / "an", "--no-progress"], session_cache)
        deadline = time.monotonic() + 120
        while not queued() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        assert proc.poll() is None and queued(), "no task reached the cluster"
        time.sleep(0.5)
        proc.send_signal(getattr(signal, sig))
        try:
            _, err = proc.communicate(timeout=STOP_CEILING_S)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            pytest.fail(f"{sig} did not stop a Dask run within {STOP_CEILING_S} s")
        assert proc.returncode == 130, err[-2000:]
        for _ in range(50):  # the scheduler forgets the cancelled tasks
            if not queued():
                break
            time.sleep(0.1)
        assert queued() == 0
        assert len(client.scheduler_info()["workers"]) == 1  # not its cluster to stop


# The four requests of issue 20 that took minutes once the seeds came (150-570 s here):
# each answers as its input deserves, within the ceiling, once its kernels are compiled
# (a warm-up run compiles them; the answer is timed with an empty baseline cache).
SPEC_D = """
[robot]
urdf = "{urdf}"
gravity = [0.0, -9.81, 0.0]
[robot.payload]
mass = 0.3
frame = "tip"
[limits]
percent_of_static = [50, 50, 50]
[task]
start_position = [-1.5707963267948966, 0.0, 0.0]
end_position = [1.5707963267948966, 0.0, 0.0]
[solve]
splines = 4
points = 40
starts = 2
max_duration = 10
"""

REQUESTS = {
    "tiny-limits": (["solve", "--task", "T1", "--limits", "1e-300", "1e-300", "--points",
                     "50", "--starts", "2", "--jobs", "1"], (1,)),
    "second-small": (["analysis", "second", "--tasks", "T1", "--splines", "3", "--starts",
                      "2", "--variant", "plain", "--points", "50", "--jobs", "1", "--out",
                      "{tmp}/an"], (0,)),
    "empty-field": (["solve", "--task", "T1", "--limits", "50%", "75%", "--points", "40",
                     "--starts", "2", "--jobs", "1", "--task", "", "--start-position",
                     "1,,2", "--end-position", "0,0"], (2,)),
    "urdf-arm": (["solve", "{tmp}/arm.toml", "--jobs", "1"], (0, 1)),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(REQUESTS))
def test_small_requests_answer_in_seconds(name, tmp_path, session_cache):
    import shutil
    import subprocess

    (tmp_path / "arm.toml").write_text(SPEC_D.format(urdf=EXAMPLES / "planar3.urdf"))
    args, codes = REQUESTS[name]
    args = [a.replace("{tmp}", str(tmp_path)) for a in args] + ["--no-progress"]
    _cli(args, session_cache).communicate(timeout=600)  # compiles the kernels
    shutil.rmtree(tmp_path / "an", ignore_errors=True)
    cold = tmp_path / "cache"  # the compiled kernels, no baselines: those are computed
    (session_cache / "kernels").mkdir(parents=True, exist_ok=True)
    cold.mkdir()
    (cold / "kernels").symlink_to(session_cache / "kernels")
    proc = _cli(args, cold)
    try:
        out, err = proc.communicate(timeout=ANSWER_CEILING_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, 9)
        proc.communicate()
        pytest.fail(f"{name} took more than {ANSWER_CEILING_S} s")
    assert proc.returncode in codes, err[-2000:]
    assert "Traceback" not in err
    if name == "empty-field":
        assert "--start-position: value 2 of 3 is empty in '1,,2'" in err
    if name == "tiny-limits":  # what was skipped is said, with how to get it
        assert "not computed, over budget (2 random starts" in out, out
        assert "strongarm bangbang --objective effort" in out


def test_empty_fields_in_a_vector_are_refused(capsys, tmp_path, monkeypatch):
    code, err = _run(["solve", "--limits", "1", "1", "--no-progress", "--start-position",
                      "1,,2", "--end-position", "0,0"], capsys, tmp_path, monkeypatch)
    assert code == 2 and "--start-position: value 2 of 3 is empty in '1,,2'" in err
    code, err = _run(["solve", "--limits", "1", "1", "--no-progress", "--start-position",
                      "1,2,", "--end-position", "0,0"], capsys, tmp_path, monkeypatch)
    assert code == 2 and "value 3 of 3 is empty" in err


def _bangbang_doc(**changes) -> dict:
    """A time-optimal result document (the fields strongarm bangbang --out writes)."""
    t = [0.0, 0.25, 0.5]
    doc = {"success": True, "status": 0, "message": "", "method": "bang-bang",
           "duration": 0.5, "t": t, "q": [[0.0, 0.0], [0.5, 0.1], [1.0, 0.2]],
           "qd": [[0.0, 0.0]] * 3, "qdd": [[0.0, 0.0]] * 3, "tau": [[0.4, 0.1]] * 3,
           "switch_times": [[0.2], [0.3]], "arcs": [[[0.0, 0.2, "upper"],
                                                      [0.2, 0.5, "lower"]],
                                                     [[0.0, 0.3, "upper"],
                                                      [0.3, 0.5, "lower"]]],
           "final_state_error": 1e-9, "direct_duration": 0.5, "n_intervals": 100,
           "mesh_history": [[100, 0.5]], "robot": {"name": "planar_rr"}}
    return doc | changes


@pytest.mark.parametrize("changes, match", [
    ({"switch_times": [[float("nan")], [0.3]]}, "'switch_times' must be a finite number"),
    ({"switch_times": [[None], [0.3]]}, "'switch_times' must be a finite number"),
    ({"switch_times": [[0.9], [0.3]]}, "times from 0 to 'duration'"),
    ({"arcs": [[[0.0, float("inf"), "upper"]], []]}, "'arcs' must be a finite number"),
    ({"direct_duration": float("nan")}, "'direct_duration' must be a finite number"),
    ({"mesh_history": [[100, float("nan")]]}, "'mesh_history' must be a finite number"),
])
@pytest.mark.parametrize("role", ["RESULT", "--bangbang"])
def test_report_refuses_time_optimal_results_with_nan(changes, match, role, capsys, tmp_path,
                                                      monkeypatch):
    (tmp_path / "bb.json").write_text(json.dumps(_bangbang_doc(**changes)))
    (tmp_path / "ok.json").write_text(json.dumps(_bangbang_doc()))
    argv = (["report", "bb.json"] if role == "RESULT"
            else ["report", "ok.json", "--bangbang", "bb.json"]) + ["--out", "r.html"]
    code, err = _run(argv, capsys, tmp_path, monkeypatch)
    assert code == 2 and match in err and role in err, err
    assert not (tmp_path / "r.html").exists()


def test_a_clean_time_optimal_result_still_reports(capsys, tmp_path, monkeypatch):
    (tmp_path / "bb.json").write_text(json.dumps(_bangbang_doc()))
    code, err = _run(["report", "bb.json", "--out", "r.html"], capsys, tmp_path, monkeypatch)
    assert code == 0, err  # the check refuses damage, not the format


@pytest.mark.slow
def test_the_readme_snippet_runs_as_a_script(tmp_path):
    # The README's "From Python" block, saved as plan.py and run with `python plan.py`
    # (no `if __name__ == "__main__":`): its workers must not re-run it (they died with
    # BrokenProcessPool when they were spawned). Fewer starts keep it quick; 4 still
    # give the time-optimal seed 3 guesses on 2 workers and the random starts a pool.
    import re
    import subprocess
    import sys

    text = (REPO / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text[text.index("## From Python"):], re.S)
    code = block.group(1)
    assert "starts=20" in code and "__main__" not in code
    (tmp_path / "plan.py").write_text("print('script ran', flush=True)\n"
                                      + code.replace("starts=20", "starts=4, jobs=2"))
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "plan.py"], cwd=tmp_path, env=env, text=True,
                          capture_output=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr and proc.stdout.count("script ran") == 1
    assert json.loads((tmp_path / "t1.json").read_text())["format"] == "strongarm.trajectory/1"
