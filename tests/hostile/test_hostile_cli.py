"""Command-line bad input: a clear message naming the quantity, exit code 2, no file."""

import pytest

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


def test_help_states_units(capsys):
    assert main(["solve", "--help"]) == 0
    out = capsys.readouterr().out
    for unit in ("rad", "rad/s", "N*m", "kg", " s"):
        assert unit in out


def test_argparse_errors_exit_2(capsys):
    assert main(["solve", "--limits"]) == 2
    assert "expected at least one argument" in capsys.readouterr().err


@pytest.mark.parametrize("token", ["--payload=--", "--limits=--"])
def test_option_given_dashdash_as_its_value_exits_2(token, capsys):
    # argparse reads "--payload=--" as --payload with no value ([]), which the payload's
    # default then hid: bangbang ran with 0 kg (found by tests/test_fuzz.py)
    assert main(["bangbang", "--task", "T1", "--limits", "50%", "75%", token]) == 2
    assert f"argument {token[:-3]}: expected a value, got '--'" in capsys.readouterr().err
