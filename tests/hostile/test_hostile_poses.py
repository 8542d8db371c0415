"""Hostile tool poses, lines and vias (strongarm.model.pose, posetask, frames): quaternions of
zero, nan or huge entries, frames no joint moves, approaches and retreats out of reach, vias
whose posture misses their pose -- refused before solving, naming the pose."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hostile_helpers import _cli, _one_line, _write
from locations import EXAMPLES

import strongarm as sa
from strongarm.cli import main
from strongarm.errors import InputError
from strongarm.files.messages import quaternion_matrix
from strongarm.model.frames import FrameKinematics


@pytest.mark.parametrize("big", [1e200, 1e300, 1.7e308])
def test_huge_quaternion_is_the_rotation_it_names(big):
    # [s, 0, 0, s] is 90 degrees about x for any s > 0; squaring 1e200 overflows to inf, and
    # the old normalisation turned it into no rotation at all
    R = quaternion_matrix([big, 0.0, 0.0, big])
    np.testing.assert_allclose(R, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)


def test_quaternion_of_zero_or_nan_is_refused():
    for q in ([0.0, 0.0, 0.0, 0.0], [math.nan, 0.0, 0.0, 1.0], [math.inf, 0.0, 0.0, 1.0]):
        with pytest.raises(InputError, match="quaternion"):
            quaternion_matrix(q)


def test_pose_of_a_frame_no_joint_moves_is_refused():
    ur5 = sa.example_robot("ur5")
    with pytest.raises(ValueError, match="frame 'base_link' of robot 'ur5' is not moved by any"):
        FrameKinematics(ur5, "base_link")
    FrameKinematics(ur5, "tool0")  # the arm's own tool frame is fine


def test_pose_on_the_built_in_arm_says_it_needs_a_urdf():
    with pytest.raises(ValueError, match="needs a URDF robot.*'planar_rr' has no frames"):
        FrameKinematics(sa.PlanarRR(), "tip")


def test_start_pose_of_base_link_exits_2(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text("""[robot]
urdf = "example:ur5"

[task]
start_pose = { frame = "base_link", position = [0.0, 0.0, 0.0], rpy = [0.0, 0.0, 0.0] }
end_position = [0.0, -1.2, 1.0, -1.4, -1.57, 0.0]
""")
    assert main(["solve", str(spec), "--out", str(tmp_path / "r.json")]) == 2
    assert "is not moved by any of its joints" in capsys.readouterr().err
    assert not (tmp_path / "r.json").exists()


@pytest.mark.parametrize("line, match", [
    ("0,0,1,3", r"the retreat's far end \(tool0 moved 3 m along \[0.0, 0.0, 1.0\].* is out "
                r"of reach of 'ur5': it lies 3.\d+ m from shoulder_pan_joint.*at most 1.24 m"),
    ("0,0,1,1e9", r"retreat: line distance 1e\+09 m is beyond the 1e\+06 m"),
    ("0,0,1,0.9", r"the retreat's far end .* is out of reach with the pose's orientation: "
                  r"inverse kinematics from 49 seeds .* comes no nearer than"),
])
def test_a_retreat_out_of_reach_exits_2_before_solving(line, match, tmp_path, capsys):
    spec = EXAMPLES / "ur5_pick_place_poses.toml"
    code, _, err = _cli(["solve", spec, "--retreat", line, "--out", tmp_path / "r.json"],
                        capsys, tmp_path)
    assert code == 2 and re.search(match, _one_line(err)), err


def test_a_2_m_approach_of_the_panda_exits_2(tmp_path, capsys):
    spec = EXAMPLES / "panda_hand_pose.toml"
    code, _, err = _cli(["solve", spec, "--approach", "0,0,-1,2", "--out", tmp_path / "r.json"],
                        capsys, tmp_path)
    assert code == 2 and re.search(r"the approach's far end \(panda_hand_tcp moved 2 m back "
                                   r"against \[0.0, 0.0, -1.0\] from its end pose\) at .* is "
                                   r"out of reach of 'panda'", err), err


def test_a_via_whose_posture_misses_its_own_pose_exits_2(tmp_path, capsys):
    spec = tmp_path / "via.toml"
    spec.write_text('[robot]\nurdf = "example:ur5"\n[task]\n'
                    "start_position = [0.0, -1.2, 1.0, -1.4, -1.57, 0.0]\n"
                    "end_position = [1.0, -1.2, 1.0, -1.4, -1.57, 0.0]\n[[task.via]]\n"
                    "position = [0.5, -1.2, 1.0, -1.4, -1.57, 0.0]\n"
                    'pose = { frame = "tool0", position = [0.3, 0.3, 0.3], rpy = [0.0, 0.0, '
                    "0.0] }\n")
    code, _, err = _cli(["solve", spec, "--out", tmp_path / "r.json"], capsys, tmp_path)
    assert code == 2 and re.search(r"via 1: its posture does not meet its own pose tool0 at "
                                   r"\[0.3, 0.3, 0.3\] m: forward kinematics puts tool0 "
                                   r"0.\d+ m and \d.\d+ rad from it", err), err


def test_a_task_built_in_python_is_checked_against_the_arm():
    ur5 = sa.example_robot("ur5")
    q = np.array([0.0, -1.2, 1.0, -1.4, -1.57, 0.0])
    far = sa.Pose("tool0", [0.3, 0.3, 0.3], rpy=[0.0, 0.0, 0.0])
    task = sa.Task(q, q + 0.5, via=[sa.Via(q + 0.2, far)])
    with pytest.raises(InputError, match="via 1: its posture does not meet its own pose"):
        task.check_robot(ur5)
    task = sa.Task(q, q + 0.5, start_pose=far)
    with pytest.raises(InputError, match="task start_position does not meet its pose"):
        task.check_robot(ur5)


def test_a_line_shorter_than_its_tolerance_is_refused_and_numpy_numbers_are_numbers():
    # 1e-12 m: every posture meets it; it was answered "no plan" after 23 s
    with pytest.raises(ValueError, match="line distance 1e-12 m is shorter than its tolerance"):
        sa.Line([0.0, 0.0, 1.0], 1e-12)
    assert sa.Line([0.0, 0.0, 1.0], np.int64(1)).distance == 1.0


def test_a_start_pose_is_turned_towards_a_given_end_posture(tmp_path):
    # UR5 wrist 3 may take +-2 pi: the start branch at -2 pi (a needless full turn to the
    # end's 0) is the same posture at 0
    spec = _write(tmp_path, '[robot]\nurdf = "example:ur5"\n[task]\nstart_pose = { frame = '
                  '"tool0", position = [-0.364074, 0.109216, 0.301841], rpy = [0.057611, '
                  "-0.000795, -1.570842] }\nend_position = [1.6, -1.57, -2.4, -0.8, -1.57, 0.0]\n")
    task = sa.load_spec(spec).task
    assert np.all(np.abs(task.start_position - task.end_position) <= np.pi + 1e-9)
