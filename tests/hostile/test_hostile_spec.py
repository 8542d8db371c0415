"""Hostile input to the spec reader (strongarm.files.spec) and the robot files it names: keys
missing, of the wrong shape or the wrong arm, limits given by halves, URDF inertias no body
has -- refused naming the key (exit 2 from the CLI), or read as the file says."""

from __future__ import annotations

import numpy as np
import pytest
from hostile_helpers import _refused, _write
from locations import EXAMPLES

import strongarm as sa
from strongarm.files.spec import load_spec
from strongarm.model.robots import URDFRobot

PLANAR3 = (EXAMPLES / "planar3.urdf").resolve()


TASK3 = ("[task]\nstart_position = [-1.5708, 0.0, 0.0]\nend_position = [1.5708, 0.0, 0.0]\n")


def test_torque_upper_alone_is_refused_not_replaced_by_the_urdf_efforts(tmp_path, capsys):
    # it was dropped: the URDF's efforts [20, 10, 5] N*m planned a 1 N*m request
    spec = _write(tmp_path, f'[robot]\nurdf = "{PLANAR3}"\ngravity = [0.0, -9.81, 0.0]\n'
                            "[limits]\ntorque_upper = [1.0, 1.0, 1.0]\n" + TASK3)
    _refused(spec, capsys, "torque_upper needs torque_lower")


def test_a_profile_alone_keeps_the_urdfs_limits_and_their_notes(tmp_path):
    spec = _write(tmp_path, f'[robot]\nurdf = "{PLANAR3}"\ngravity = [0.0, -9.81, 0.0]\n'
                            '[limits]\nprofile = "none"\n' + TASK3)
    lim = sa.load_spec(spec).limits
    assert lim.sources == URDFRobot(PLANAR3, gravity=[0.0, -9.81, 0.0]).default_limits().sources


def test_one_position_side_keeps_the_urdf_other_side(tmp_path):
    spec = _write(tmp_path, f'[robot]\nurdf = "{PLANAR3}"\ngravity = [0.0, -9.81, 0.0]\n'
                            "[limits]\ntorque = [4.0, 2.0, 0.8]\n"
                            "position_lower = [-3.0, -3.0, -3.0]\n" + TASK3)
    lim = sa.load_spec(spec).limits
    np.testing.assert_allclose(lim.position_lower, -3.0)
    # planar3.urdf's upper limits (it was None: no upper limit at all)
    np.testing.assert_allclose(lim.position_upper, 3.14159)


@pytest.mark.parametrize("entry, match", [
    ("[robot]\nbuiltin = \"planar_rr\"\ngravity = [0.0, -1.62, 0.0]\n", "[robot] gravity"),
    ("[robot]\nbuiltin = \"planar_rr\"\njoints = [\"shoulder\", \"elbow\"]\n", "[robot] joints"),
    ("[robot]\nbuiltin = \"planar_rr\"\n[robot.payload]\nmass = 1.0\noffset = [0.0, 0.0, 0.05]\n",
     "[robot.payload] offset"),
    ("[robot]\nbuiltin = \"planar_rr\"\n[limits]\nprofile = \"libfranka-panda\"\n",
     "profile 'libfranka-panda' needs a URDF arm"),
    ("[robot]\nbuiltin = \"planar_rr\"\n[limits]\nprofile = \"franka\"\n",
     "profile must be one of"),
])
def test_what_the_built_in_arm_cannot_take_is_refused(tmp_path, capsys, entry, match):
    # each was accepted and ignored: T identical to the default run
    limits = "" if "[limits]" in entry else "[limits]\n"
    spec = _write(tmp_path, entry + limits + "percent_of_static = [50, 75]\n[task]\n"
                  "start_position = [-2.09, 0.0]\nend_position = [1.01, 0.26]\n")
    _refused(spec, capsys, match)


def test_a_locked_joint_outside_its_urdf_limits_is_refused(tmp_path, capsys):
    spec = _write(tmp_path, '[robot]\nurdf = "example:panda"\njoints = ["panda_joint1", '
                  '"panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5", '
                  '"panda_joint6", "panda_joint7"]\nfixed = { panda_finger_joint1 = 0.5, '
                  "panda_finger_joint2 = 0.04 }\n[task]\n"
                  "start_position = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]\n"
                  "end_position = [0.5, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]\n")
    _refused(spec, capsys, "fixed_positions['panda_finger_joint1'] = 0.5 is outside")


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
