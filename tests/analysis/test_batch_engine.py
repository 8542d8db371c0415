"""The batch engine: a run interrupted midway keeps every answer it wrote and the next
plans only the rest; a changed file or options are planned again; a Dask cluster gives
the same answers as this process."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from batch_requests import OUTCOMES, read, without_wall_times, write_requests

import strongarm as sa
from strongarm.analysis import batch
from strongarm.analysis.batchindex import BatchIndex

OPTS = {"jobs": 1, "starts": 2, "samples": 21}


@pytest.fixture
def counted(monkeypatch):
    """The request files planned (by name), in this process."""
    calls: list[str] = []
    plan = batch.plan_file

    def counting(path, text, options):
        calls.append(os.path.splitext(os.path.basename(path))[0])
        return plan(path, text, options)

    monkeypatch.setattr(batch, "plan_file", counting)
    return calls


def _no_partial_files(out: str) -> None:
    assert not [f for f in os.listdir(out) if f.startswith(".tmp-")]


def test_an_interrupted_run_resumes_without_redoing(tmp_path, counted):
    d = write_requests(tmp_path / "in", ("easy", "impossible", "pick"))
    out = str(tmp_path / "out")

    def stop_after_the_first(row):
        raise KeyboardInterrupt  # Ctrl-C once the first answer is written

    with pytest.raises(KeyboardInterrupt):
        sa.solve_batch(d, out, on_row=stop_after_the_first, **OPTS)
    assert counted == ["easy"]
    with BatchIndex(out) as index:
        first = index.rows()
    assert list(first) == ["easy.toml"] and os.path.isfile(os.path.join(out, "easy.json"))
    _no_partial_files(out)
    mtime = os.stat(os.path.join(out, "easy.json")).st_mtime_ns
    counted.clear()
    s = sa.solve_batch(d, out, **OPTS)
    assert counted == ["impossible", "pick"]  # the finished one is not planned again
    assert (s.ran, s.skipped) == (2, 1)
    assert [r.outcome for r in s.rows] == [OUTCOMES[n] for n in ("easy", "impossible", "pick")]
    assert s.rows[0] == first["easy.toml"]
    assert os.stat(os.path.join(out, "easy.json")).st_mtime_ns == mtime
    assert not s.success and s.count("certified") == 2
    counted.clear()
    assert sa.solve_batch(d, out, **OPTS).ran == 0 and counted == []
    # a changed file, other options: planned again
    with open(os.path.join(d, "easy.toml"), "a") as f:
        f.write("# changed\n")
    assert sa.solve_batch(d, out, **OPTS).ran == 1 and counted == ["easy"]
    assert sa.solve_batch(d, out, **OPTS | {"samples": 11}).ran == 3
    assert len(read(os.path.join(out, "pick.json"))["t"]) == 11


def test_an_interrupt_inside_a_request_writes_nothing_of_it(tmp_path, monkeypatch):
    d = write_requests(tmp_path / "in", ("easy", "pick"))
    out = str(tmp_path / "out")
    plan = batch.plan_file

    def interrupted_second(path, text, options):
        if path.endswith("pick.json"):
            raise KeyboardInterrupt
        return plan(path, text, options)

    monkeypatch.setattr(batch, "plan_file", interrupted_second)
    with pytest.raises(KeyboardInterrupt):
        sa.solve_batch(d, out, **OPTS)
    assert sorted(os.listdir(out)) == ["batch.sqlite", "easy.json"]


def test_a_name_taken_twice_is_bad_input(tmp_path):
    d = write_requests(tmp_path / "in", ("easy",))
    os.rename(os.path.join(d, "easy.toml"), os.path.join(d, "pick.toml"))
    write_requests(d, ("pick",))
    s = sa.solve_batch(d, str(tmp_path / "out"), **OPTS)
    assert [(r.request, r.outcome) for r in s.rows] == [
        ("pick.json", "certified"), ("pick.toml", "bad-input")]
    assert "would replace that of" in s.rows[1].message
    assert os.path.isfile(str(tmp_path / "out" / "pick.json"))


def test_a_json_file_not_utf8_is_bad_input(tmp_path):
    d = write_requests(tmp_path / "in", ("easy",))
    with open(os.path.join(d, "latin.json"), "wb") as f:
        f.write(b'{"format": "strongarm.request/1", "task": "\xe9"}')
    s = sa.solve_batch(d, str(tmp_path / "out"), **OPTS)
    assert [r.outcome for r in s.rows] == ["certified", "bad-input"]
    assert "latin.json" in s.rows[1].message and "UTF-8" in s.rows[1].message


def test_dask_gives_the_same_answers(tmp_path):
    from dask.distributed import Client, LocalCluster

    d = write_requests(tmp_path / "in", ("easy", "impossible", "pick", "bad"))
    local = sa.solve_batch(d, str(tmp_path / "local"), **OPTS)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        remote = sa.solve_batch(d, str(tmp_path / "dask"), scheduler=client,
                                **OPTS | {"jobs": None})
    same = ("name", "outcome", "duration", "message", "answer", "sha256", "options")
    assert [[getattr(r, k) for k in same] for r in remote.rows] == \
        [[getattr(r, k) for k in same] for r in local.rows]
    for r in local.rows:
        if r.answer:
            assert without_wall_times(read(str(tmp_path / "dask" / r.answer))) == \
                without_wall_times(read(str(tmp_path / "local" / r.answer)))


@pytest.mark.slow
def test_sigterm_midway_then_resume(tmp_path):
    """The command line in its own process, local workers, SIGTERM once an answer is in."""
    d = write_requests(tmp_path / "in", ("easy", "impossible", "pick", "bad"))
    out = str(tmp_path / "out")
    cmd = [sys.executable, "-m", "strongarm.cli", "batch", d, "--out", out, "--jobs", "2",
           "--starts", "2", "--no-progress"]
    env = os.environ | {"PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None and not (
            os.path.isdir(out) and any(f.endswith(".json") for f in os.listdir(out))):
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    if proc.returncode == 130:  # stopped midway (not already through)
        assert "finished work was kept" in err
    with BatchIndex(out) as index:
        kept = index.rows()
    _no_partial_files(out)
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr
    assert f"{4 - len(kept)} planned now, {len(kept)} already done" in done.stdout
    with BatchIndex(out) as index:
        after = index.rows()
    assert len(after) == 4 and all(after[k] == row for k, row in kept.items())
