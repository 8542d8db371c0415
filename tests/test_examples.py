"""The runnable Python examples in examples/ run and print what they promise."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from locations import EXAMPLES


def _run(name: str, cwd: Path) -> str:
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(EXAMPLES / name)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr
    return proc.stdout


def test_every_example_script_is_tested():
    scripts = {p.name for p in EXAMPLES.glob("*.py")}
    assert scripts == {"plan_rr.py", "ur5_urdf_limits.py", "heaviest_payload.py",
                       "least_effort.py"}


@pytest.mark.slow
def test_plan_rr(tmp_path):
    out = _run("plan_rr.py", tmp_path)
    assert "success=True" in out or "verified" in out, out
    assert (tmp_path / "t1_api.json").stat().st_size > 0
    assert (tmp_path / "t1_api.png").stat().st_size > 0
    assert "read back" in out


@pytest.mark.slow
def test_ur5_urdf_limits(tmp_path):
    out = _run("ur5_urdf_limits.py", tmp_path)
    assert "URDF effort" in out and "URDF velocity" in out, out
    # when planned, every ratio printed is at most 1 (within the URDF's limits)
    for line in out.splitlines():
        if line.startswith("peak"):
            ratios = [float(x) for x in line.split("[")[1].rstrip("]").split()]
            assert max(ratios) <= 1.0 + 1e-6, line


@pytest.mark.slow
def test_heaviest_payload(tmp_path):
    out = _run("heaviest_payload.py", tmp_path)
    assert "max payload" in out, out


@pytest.mark.slow
def test_least_effort(tmp_path):
    out = _run("least_effort.py", tmp_path)
    smooth = float(out.split("6 splines: ")[1].split(" x")[0])
    bound = float(out.split("any torque history found: ")[1].split(" x")[0])
    assert smooth >= bound * (1 - 1e-6), out  # no smooth trajectory beats the bound
