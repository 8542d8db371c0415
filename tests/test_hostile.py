"""Hostile but realistic input: exit 2 with a message naming the quantity, no traceback,
no file written, read-only commands that never write (issue: hostile input)."""

import json
import os
import sqlite3
from pathlib import Path

import pytest

from strongarm.analysis.first import FirstConfig, _check_existing_limits
from strongarm.analysis.store import Store
from strongarm.cli import main
from strongarm.files.spec import load_spec
from strongarm.model.robots import URDFRobot

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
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
