"""Hostile input on the command line: options out of range, of the wrong length, empty or
missing, conflicting, and output names the file system refuses -- exit 2 with a message
naming the option, no traceback, no file left behind."""

from __future__ import annotations

import re
import shutil

import pytest
from hostile_helpers import DATA, MBM, _cli, _one_line, _panda_spec, _run
from locations import EXAMPLES

from strongarm.cli import main

BASE = ["solve", "--task", "T1", "--starts", "1", "--no-progress"]


@pytest.mark.parametrize("extra, match", [
    (["--limits", "50%"], "--limits needs 2 values"),
    (["--limits", "50%", "0.1"], "not a mix"),
    (["--limits", "0%", "75%"], "--limits must be finite and > 0"),
    (["--limits", "nan", "0.1"], "--limits must be finite"),
    (["--limits", "50%", "75%", "--splines", "1"], "--splines must be integers >= 2"),
    (["--limits", "50%", "75%", "--splines", "2,3,4"], "--splines needs 1 or 2 values"),
    (["--limits", "50%", "75%", "--payload", "-1"], "--payload must be >= 0 kg"),
    (["--limits", "50%", "75%", "--points", "1"], "--points must be an integer >= 2"),
    (["--limits", "50%", "75%", "--samples", "1"], "--samples must be an integer >= 2"),
    (["--limits", "50%", "75%", "--jobs", "0"], "--jobs must be an integer >= 1"),
    (["--limits", "50%", "75%", "--out", "/nonexistent/dir/x.json"], "does not exist"),
    (["--limits", "50%", "75%", "--out", "result.txt"], "must end with .json"),
    ([], "--limits is required"),
])
def test_bad_solve_input(extra, match, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main(BASE + extra + ["--plot", "fig.png"] if "--out" not in extra
                else BASE + extra)
    assert code == 2
    err = capsys.readouterr().err
    assert match in err
    assert list(tmp_path.iterdir()) == []  # no partial files


@pytest.mark.parametrize("argv, match", [
    (["solve", "--task", "T7", "--limits", "50%", "75%"], "unknown task 'T7'"),
    (["solve", "--start-position", "0,0", "--limits", "50%", "75%"], "a task is needed"),
    (["solve", "--start-position", "0,0,0", "--end-position", "1,1,1", "--limits", "1",
      "1"], "--start-position needs 2 values"),
    (["solve", "--start-position", "0,x", "--end-position", "1,1", "--limits", "1", "1"],
     "--start-position: expected numbers"),
    (["solve", "--task", "T1", "--end-position", "1,1", "--limits", "1", "1"],
     "not both"),
])
def test_bad_task_input(argv, match, capsys):
    assert main(argv) == 2
    assert match in capsys.readouterr().err


def test_argparse_errors_exit_2(capsys):
    assert main(["solve", "--limits"]) == 2
    assert "expected at least one argument" in capsys.readouterr().err


@pytest.mark.parametrize("token", ["--payload=--", "--limits=--"])
def test_option_given_dashdash_as_its_value_exits_2(token, capsys):
    # argparse reads "--payload=--" as --payload with no value ([]), which the payload's
    # default then hid: bangbang ran with 0 kg (found by tests/hostile/test_fuzz.py)
    assert main(["bangbang", "--task", "T1", "--limits", "50%", "75%", token]) == 2
    assert f"argument {token[:-3]}: expected a value, got '--'" in capsys.readouterr().err


SOLVE = ["solve", "--task", "T1", "--limits", "50%", "75%", "--no-progress"]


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


def test_empty_fields_in_a_vector_are_refused(capsys, tmp_path, monkeypatch):
    code, err = _run(["solve", "--limits", "1", "1", "--no-progress", "--start-position",
                      "1,,2", "--end-position", "0,0"], capsys, tmp_path, monkeypatch)
    assert code == 2 and "--start-position: value 2 of 3 is empty in '1,,2'" in err
    code, err = _run(["solve", "--limits", "1", "1", "--no-progress", "--start-position",
                      "1,2,", "--end-position", "0,0"], capsys, tmp_path, monkeypatch)
    assert code == 2 and "value 3 of 3 is empty" in err


def test_option_vectors_of_the_wrong_length_exit_2(tmp_path, capsys):
    spec = EXAMPLES / "ur5_pick_place_poses.toml"
    for argv, match in (
            (["solve", spec, "--retreat", "0,0,1"], "--retreat must be DX,DY,DZ,DIST"),
            (["solve", spec, "--start-pose", "tool0:1,2:0,0,0"], "3 position values"),
            (["solve", spec, "--box", "1,2,3"], "--box needs 6 values"),
            (["solve", spec, "--splines", "3,3"], "--splines needs 1 or 6 values"),
            (["solve", "--task", "T1", "--limits", "50%"], "--limits needs 2 values")):
        code, _, err = _cli([*argv, "--out", tmp_path / "r.json"], capsys, tmp_path)
        assert code == 2 and match in err, (argv, err)


def test_a_moveit_request_beside_start_pose_says_what_conflicts(tmp_path, capsys):
    spec = _panda_spec(tmp_path, MBM / "request0001.yaml")
    code, _, err = _cli(["solve", spec, "--start-pose", "panda_hand_tcp:0.5,0,0.4:3.14,0,0",
                         "--out", tmp_path / "r.json"], capsys, tmp_path)
    line = _one_line(err)
    assert code == 2 and "--start-pose and the start state of the MoveIt request " \
        "'request0001.yaml' both give the start of the motion" in line, err
    assert "start_position" not in line  # the user gave none


@pytest.mark.parametrize("command", ["solve", "export", "view", "track", "bag"])
def test_an_output_name_too_long_for_the_file_system_exits_2(command, tmp_path, capsys):
    shutil.copy(DATA, tmp_path / "t1.json")
    name = str(tmp_path / ("a" * 300))
    argv = {"solve": ["solve", "--task", "T1", "--limits", "50%", "75%", "--out",
                      name + ".json"],
            "export": ["export", tmp_path / "t1.json", "--rate", "500", "--out", name + ".csv"],
            "view": ["view", tmp_path / "t1.json", "--out", name + ".html"],
            "track": ["track", tmp_path / "t1.json", "--out", name + ".json"],
            "bag": ["export", tmp_path / "t1.json", "--rate", "500", "--format", "mcap",
                    "--out", str(tmp_path / ("b" * 252))]}[command]
    code, _, err = _cli(argv, capsys, tmp_path)
    assert code == 2 and re.search(r"--out: the file name is \d+ bytes long.*; the file "
                                   r"system takes at most 255", _one_line(err)), err


def test_a_payload_beyond_any_arm_exits_2(tmp_path, capsys):
    for argv, match in ((["--payload", "1e300"], "--payload must be >= 0 kg and at most 10000"),
                        (["--payload-range", "1,1e300"], "--payload-range needs two masses"),
                        (["--link2-length", "1e300"], "--link2-length must be > 0 m")):
        code, _, err = _cli(["solve", "--task", "T1", "--limits", "50%", "75%", *argv],
                            capsys, tmp_path)
        assert code == 2 and match in err, (argv, err)
