"""Hostile input on the surfaces added after issue 14 (issue 36): MoveIt files, poses, lines,
vias, saved results for ``view``/``export``/``track``. Each case is one that once gave a wrong
answer; the expected behaviour is a clear error (exit 2 from the CLI) or the right answer."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

import strongarm as sa
from strongarm.cli import main
from strongarm.errors import InputError
from strongarm.files.moveit import quaternion_matrix
from strongarm.model.frames import FrameKinematics
from strongarm.model.scene.primitives import rpy_matrix

DATA = Path(__file__).parent / "data" / "t1_result.json"  # a verified planar RR plan (T1)


# ---------------------------------------------------------------------- silent wrong answers
@pytest.mark.parametrize("big", [1e200, 1e300, 1.7e308])
def test_huge_quaternion_is_the_rotation_it_names(big):
    # [s, 0, 0, s] is 90 degrees about x for any s > 0; squaring 1e200 overflows to inf, and
    # the old normalisation turned it into no rotation at all
    R = quaternion_matrix([big, 0.0, 0.0, big])
    np.testing.assert_allclose(R, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)


def test_huge_quaternion_in_a_moveit_scene_turns_the_plate(tmp_path):
    import yaml

    robot = sa.example_robot("panda")
    plate = {"id": "plate", "primitives": [{"type": "box", "dimensions": [0.4, 0.02, 0.3]}],
             "primitive_poses": [{"position": [0.6, 0.0, 0.4],
                                  "orientation": [1e200, 0.0, 0.0, 1e200]}]}
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump({"world": {"collision_objects": [plate]}}))
    box = sa.read_moveit_scene(path, robot).scene.obstacles[0]
    # turned 90 degrees about x: the thin (y) side now stands along z
    R = rpy_matrix(box.rpy)
    np.testing.assert_allclose(np.abs(R @ [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0], atol=1e-12)


def test_saved_result_with_nan_gravity_is_refused_by_export_and_view(tmp_path, capsys):
    t1 = json.loads(DATA.read_text())
    robot = t1["robot"] | {"gravity_m_s2": [0.0, float("nan"), 0.0]}
    src = tmp_path / "in.json"
    src.write_text(json.dumps(t1 | {"robot": robot}))
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["export", str(src), "--rate", "500", "--out", str(tmp_path / "o.csv")]) == 2
    assert re.search(r"field 'robot'.*gravity_m_s2\[1\] must be finite", capsys.readouterr().err)
    assert main(["view", str(src), "--out", str(tmp_path / "o.html")]) == 2
    assert "gravity_m_s2[1] must be finite" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_saved_result_whose_torques_are_nan_is_refused(tmp_path, capsys):
    t1 = json.loads(DATA.read_text())
    tau = np.asarray(t1["tau"], float)
    tau[3, 0] = float("nan")
    src = tmp_path / "in.json"
    doc = json.dumps(t1 | {"tau": tau.tolist()})
    src.write_text(doc)
    assert main(["export", str(src), "--rate", "500", "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert "tau" in err and ("finite" in err or "reproduce" in err)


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


def test_quaternion_of_zero_or_nan_is_refused():
    for q in ([0.0, 0.0, 0.0, 0.0], [math.nan, 0.0, 0.0, 1.0], [math.inf, 0.0, 0.0, 1.0]):
        with pytest.raises(InputError, match="quaternion"):
            quaternion_matrix(q)


def test_nan_free_copy_of_the_data_still_exports(tmp_path):
    src = tmp_path / "ok.json"
    shutil.copy(DATA, src)
    assert main(["export", str(src), "--rate", "500", "--out", str(tmp_path / "o.csv")]) == 0
