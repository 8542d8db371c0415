"""``strongarm solve --server URL``: the same document and exit codes as a local run.

A real ``strongarm serve`` on a loopback port (one worker) for the module; the built-in
RR arm on the paper's T1, 2 starts, 6 splines: cheap."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("uvicorn")
pytest.importorskip("prometheus_client")

import strongarm as sa  # noqa: E402
from strongarm.cli import main  # noqa: E402

SRC = str(Path(sa.__file__).resolve().parent.parent)
ARGS = ["solve", "--task", "T1", "--splines", "6", "--limits", "50%", "75%", "--starts", "2",
        "--seed", "0", "--samples", "11", "--no-improve", "--no-progress"]
WALL = {"wall_time_s", "robustness_wall_time_s"}  # what may differ between two runs


@pytest.fixture(scope="module")
def url(tmp_path_factory):
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    spec = tmp_path_factory.mktemp("warm") / "rr.toml"
    task = sa.paper_task("T1")
    q0, q1 = ([float(x) for x in q] for q in (task.start_position, task.end_position))
    spec.write_text(f'[robot]\nbuiltin = "planar_rr"\n[limits]\npercent_of_static = [50, 75]'
                    f'\n[task]\nstart_position = {q0}\nend_position = {q1}\n[solve]\n'
                    f'splines = 6\nstarts = 2\n')
    proc = subprocess.Popen([sys.executable, "-m", "strongarm.cli", "serve", "--port", "0",
                             "--workers", "1", "--warm", str(spec)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    line = proc.stdout.readline()
    if "ready on" not in line:
        proc.kill()
        pytest.fail(f"the server did not start: {line!r} {proc.stderr.read()[-2000:]}")
    yield line.split("ready on ")[1].split()[0]
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(60) == 0


def _without_walls(d):
    if isinstance(d, dict):
        return {k: _without_walls(v) for k, v in d.items() if k not in WALL}
    if isinstance(d, list):
        return [_without_walls(v) for v in d]
    return d


def test_solve_on_a_server_writes_what_a_local_run_writes(url, tmp_path, capsys):
    remote, local = tmp_path / "remote.json", tmp_path / "local.json"
    assert main([*ARGS, "--server", url, "--out", str(remote)]) == 0
    assert "SUCCESS" in capsys.readouterr().out
    assert main([*ARGS, "--jobs", "1", "--out", str(local)]) == 0
    assert _without_walls(json.loads(remote.read_text())) == \
        _without_walls(json.loads(local.read_text()))


def test_the_warmed_world_is_held(url):
    health = sa.Client(url).health()
    assert health["worlds"] == [1]  # --warm's, built before the server said ready


def test_options_the_server_decides_are_refused_by_name(url, tmp_path, capsys):
    assert main([*ARGS, "--server", url, "--jobs", "2"]) == 2
    assert "--jobs is not sent to a server" in capsys.readouterr().err


def test_no_server_is_said_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert main([*ARGS, "--server", "http://127.0.0.1:9", "--out", str(out)]) == 3
    assert "no answer from http://127.0.0.1:9" in capsys.readouterr().err
    assert not out.exists()
