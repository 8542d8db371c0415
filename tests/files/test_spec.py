"""Spec files (strongarm.files.spec) for URDF arms: bad entries refused naming the key (exit 2,
no file), the [solve] section applied, a UR5 spec solved and checked with Pinocchio."""

import json

import numpy as np
import pinocchio as pin
import pytest

from strongarm.cli import main
from strongarm.files.spec import load_spec


def write(tmp_path, text, name="spec.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


GOOD = """
[robot]
urdf = "example:ur5"
[robot.payload]
mass = 2.0
frame = "tool0"
[limits]
torque = [150, 150, 150, 28, 28, 28]
[task]
start_position = [0, -1.57, 1.57, -1.57, -1.57, 0]
end_position = [0.3, -1.4, 1.4, -1.57, -1.57, 0]
"""


@pytest.mark.parametrize("old, new, match", [
    ('frame = "tool0"', 'frame = "gripper"', "gripper"),
    ("mass = 2.0", "mass = -2.0", "mass must be >= 0 kg"),
    ('urdf = "example:ur5"', 'urdf = "example:ur5"\njoints = ["shoulder_pan_joint", "hand"]',
     "hand"),
    ("torque = [150, 150, 150, 28, 28, 28]", "torque = [150, 150]", "must have 6 values"),
    ("torque = [150, 150, 150, 28, 28, 28]", "torque = [150, 150, 150, 28, 28, -28]",
     "max_torque must be > 0"),
    ("[task]", "[task]\nspeed = 3", "unknown key"),
    ('urdf = "example:ur5"', 'urdf = "missing.urdf"', "does not exist"),
    ("end_position = [0.3, -1.4, 1.4, -1.57, -1.57, 0]", "end_position = [0.3, nan, 1.4, -1.57, "
     "-1.57, 0]", "end_position must be finite"),
])
def test_bad_spec_files(tmp_path, old, new, match):
    p = write(tmp_path, GOOD.replace(old, new))
    with pytest.raises((ValueError, KeyError), match=match):
        load_spec(p)


def test_bad_toml_and_missing_section(tmp_path):
    with pytest.raises(ValueError, match="not valid TOML"):
        load_spec(write(tmp_path, "[robot\n"))
    # a URDF arm may leave out [limits] (its URDF's serve); the built-in arm may not
    with pytest.raises(ValueError, match=r"section \[limits\] is missing"):
        load_spec(write(tmp_path, '[robot]\nbuiltin = "planar_rr"\n[task]\n'
                        'start_position = [0, 0]\nend_position = [1, 1]\n'))
    with pytest.raises(ValueError, match=r"section \[task\] is missing"):
        load_spec(write(tmp_path, '[robot]\nurdf = "example:ur5"\n'))
    bad = tmp_path / "robot.urdf"
    bad.write_text("<robot name='x'><link name=")
    with pytest.raises(ValueError, match="URDF"):
        load_spec(write(tmp_path, GOOD.replace('"example:ur5"', '"robot.urdf"')))


def test_cli_bad_spec_exits_2_and_writes_nothing(tmp_path, capsys):
    p = write(tmp_path, GOOD.replace("mass = 2.0", "mass = -1.0"))
    out = tmp_path / "out.json"
    assert main(["solve", str(p), "--out", str(out), "--no-progress"]) == 2
    assert "mass" in capsys.readouterr().err
    assert not out.exists()


def test_ur5_spec_solve_matches_pinocchio(tmp_path):
    p = write(tmp_path, GOOD + "\n[solve]\nsplines = 3\npoints = 30\nstarts = 2\n"
              "init = \"random\"\nmax_duration = 10.0\n")
    out = tmp_path / "ur5.json"
    code = main(["solve", str(p), "--samples", "101", "--out", str(out), "--jobs", "1",
                 "--no-progress"])
    d = json.loads(out.read_text())
    assert code == 0 and d["success"], d["message"]
    spec = load_spec(p)
    model = spec.robot.pinocchio_model()
    data = model.createData()
    q, qd, qdd, tau = (np.array(d[k]) for k in ("q", "qd", "qdd", "tau"))
    ref = np.array([pin.rnea(model, data, q[i], qd[i], qdd[i]) for i in range(len(q))])
    assert np.max(np.abs(ref - tau)) < 1e-8  # includes the 2 kg payload on tool0
    assert np.all(np.abs(tau) <= np.array(d["limits"]["upper"]) * (1 + 1e-6))
    assert d["robot"]["payload"]["mass_kg"] == 2.0
    assert d["robot"]["joint_names"][0] == "shoulder_pan_joint"


@pytest.mark.parametrize("line, match", [
    ('points = "abc"', r"\[solve\] points must be an integer >= 2, got 'abc'"),
    ("seed = 1.5", r"\[solve\] seed must be an integer >= 0"),
    ("starts = true", r"\[solve\] starts must be an integer >= 0, got True"),
    ('init = "warm"', r"\[solve\] init must be one of"),
    ("max_duration = -1", r"\[solve\] max_duration must be a finite number > 0 s"),
    ("splines = [3, 0]", r"\[solve\] splines must be an integer >= 1"),
])
def test_bad_solve_section_values(tmp_path, line, match):
    with pytest.raises(ValueError, match=match):
        load_spec(write(tmp_path, GOOD + "\n[solve]\n" + line + "\n"))


def test_spec_solve_section_is_applied(tmp_path):
    from strongarm.cli._args import SOLVE_DEFAULTS, spec_inputs

    p = write(tmp_path, GOOD + '\n[solve]\ninit = "random"\nsplines = 4\npoints = 30\n')

    class Args:
        spec, task, start_position, limits = str(p), None, None, None

    args = Args()
    for k, v in SOLVE_DEFAULTS.items():
        setattr(args, k, v)
    spec_inputs(args)
    assert (args.init, args.splines, args.points) == ("random", "4", 30)
