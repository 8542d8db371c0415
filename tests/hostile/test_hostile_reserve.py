"""Hostile torque reserves (issue 40 item 3): ``--reserve`` on solve and payload, the spec's
``[solve] reserve`` (%) and ``Request(reserve=)`` -- NaN, negative, 100 % or more, not a
number: refused naming the option or key (exit 2), no file left behind."""

from __future__ import annotations

import math
import re

import pytest
from hostile_helpers import _refused, _write

import strongarm as sa
from strongarm.cli import main
from strongarm.errors import InputError

SOLVE = ["solve", "--task", "T1", "--limits", "50%", "75%", "--starts", "1", "--no-progress"]
SPEC = """[robot]
builtin = "planar_rr"
[limits]
percent_of_static = [50, 75]
[task]
start_position = [-2.09, 0.0]
end_position = [1.01, 0.26]
[solve]
starts = 1
"""
PAYLOAD = ["payload", "--task", "T1", "--limits", "0.409", "0.121", "--starts", "1",
           "--no-progress"]


@pytest.mark.parametrize("value, match", [
    ("nan", "--reserve must be at least 0 % and below 100 %"),
    ("nan%", "--reserve must be at least 0 % and below 100 %"),
    ("-5%", "--reserve must be at least 0 % and below 100 %"),
    ("-0.01", "--reserve must be at least 0 % and below 100 %"),
    ("100%", "--reserve must be at least 0 % and below 100 %"),
    ("1", "--reserve must be at least 0 % and below 100 %"),  # a fraction: 100 %
    ("inf%", "--reserve must be at least 0 % and below 100 %"),
    ("five", r"--reserve: expected a percentage \(5%\) or a fraction \(0.05\)"),
    ("", r"--reserve: expected a percentage"),
])
@pytest.mark.parametrize("command", [SOLVE, PAYLOAD], ids=["solve", "payload"])
def test_bad_reserve_is_refused_naming_the_option(command, value, match, capsys, tmp_path):
    out = tmp_path / "r.json"
    assert main([*command, f"--reserve={value}", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert re.search(match, err), err
    assert "Traceback" not in err and not out.exists()


@pytest.mark.parametrize("value, match", [
    ("-5", "[solve] reserve must be a finite number in [0, 100) (% of the torque limits)"),
    ("100", "[solve] reserve must be a finite number in [0, 100)"),
    ("nan", "[solve] reserve must be finite, got nan"),
    ('"5%"', "[solve] reserve must be a finite number in [0, 100)"),
    ("true", "[solve] reserve must be a finite number in [0, 100)"),
])
def test_bad_spec_reserve_is_refused_naming_the_key(value, match, tmp_path, capsys):
    _refused(_write(tmp_path, SPEC + f"reserve = {value}\n"), capsys, match)


@pytest.mark.parametrize("value", [math.nan, -0.05, 1.0, 5.0, math.inf, "5%", True])
def test_bad_request_reserve_is_refused(value):
    robot = sa.PlanarRR()
    task = sa.Task(start_position=[-2.09, 0.0], end_position=[1.01, 0.26])
    limits = sa.Limits.symmetric([1.0, 0.5])
    with pytest.raises(InputError, match=r"Request: torque reserve must be a fraction in "
                                         r"\[0, 1\) of the torque limits"):
        sa.Request(robot, task, limits, reserve=value)
    with pytest.raises(ValueError, match=r"torque_reserve must be a fraction in \[0, 1\)"):
        sa.Limits.symmetric([1.0, 0.5], torque_reserve=value)
