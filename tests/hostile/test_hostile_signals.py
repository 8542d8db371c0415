"""Hostile conditions for a running command (issue 20): SIGINT and SIGTERM stop every command
at once with exit 130 and leave no process and no partial file, a Dask run is cancelled
without its cluster, small requests answer within a ceiling, and the README's script is
not re-run by its spawned workers."""

import json
import os
from pathlib import Path

import pytest
from locations import EXAMPLES, ROOT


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
