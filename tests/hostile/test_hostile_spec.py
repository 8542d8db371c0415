"""Wrong answers found by a hostile review of the spec reader, the scene pairs and export
(2026-12-24): each was accepted (exit 0) and is now refused, or checked, as it should be."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from locations import DATA as DATA_DIR
from locations import EXAMPLES

import strongarm as sa
from strongarm.cli import main
from strongarm.model.scene.arm import arm_geometry

DATA = DATA_DIR / "t1_result.json"  # a verified planar RR plan (T1)
PLANAR3 = (EXAMPLES / "planar3.urdf").resolve()
TASK3 = ("[task]\nstart_position = [-1.5708, 0.0, 0.0]\nend_position = [1.5708, 0.0, 0.0]\n")


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "spec.toml"
    p.write_text(text)
    return p


def _refused(path: Path, capsys, match: str) -> None:
    out = path.parent / "r.json"
    code = main(["solve", str(path), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert match in err and not out.exists(), err


def test_torque_upper_alone_is_refused_not_replaced_by_the_urdf_efforts(tmp_path, capsys):
    # it was dropped: the URDF's efforts [20, 10, 5] N*m planned a 1 N*m request
    spec = _write(tmp_path, f'[robot]\nurdf = "{PLANAR3}"\ngravity = [0.0, -9.81, 0.0]\n'
                            "[limits]\ntorque_upper = [1.0, 1.0, 1.0]\n" + TASK3)
    _refused(spec, capsys, "torque_upper needs torque_lower")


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
])
def test_what_the_built_in_arm_cannot_take_is_refused(tmp_path, capsys, entry, match):
    # each was accepted and ignored: T identical to the default run
    spec = _write(tmp_path, entry + "[limits]\npercent_of_static = [50, 75]\n[task]\n"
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


def test_the_built_in_arms_first_link_is_checked_against_a_post_it_reaches():
    # with the old default mount (root and first moving link) link1 was never checked: a
    # plan through this post by 48.7 mm was certified. A post beyond link 1's reach (the
    # example's, 0.54 m from the base) is left to link 2 alone.
    robot = sa.PlanarRR()
    near = sa.Scene(spheres=[sa.Sphere((0.124, -0.085), 0.03, name="post")])
    geo = arm_geometry(robot, near)
    assert ("link1", "post") in [geo.pair_names(k) for k in range(len(geo.pairs))]
    far = sa.load_spec(EXAMPLES / "planar_obstacle.toml").scene
    geo = arm_geometry(robot, far)
    assert [geo.pair_names(k) for k in range(len(geo.pairs))] == [("link2", "post")]


def test_export_refuses_a_saved_plan_that_breaks_its_own_limits(tmp_path, capsys):
    doc = json.loads(DATA.read_text())
    doc["limits"]["torque_upper"] = [0.1 * abs(v) for v in doc["limits"]["torque_upper"]]
    doc["limits"]["torque_lower"] = [-0.1 * abs(v) for v in doc["limits"]["torque_lower"]]
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(doc))
    out = tmp_path / "x.csv"
    code = main(["export", str(path), "--rate", "125", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "does not meet its own task and limits" in err, err
    assert "torque limit exceeded" in err and not out.exists()


def test_a_moveit_requests_velocity_scaling_is_said_not_silently_ignored():
    import yaml

    path = DATA_DIR / "mbm" / "box_panda" / "request0001.yaml"
    msg = yaml.safe_load(path.read_text())
    robot = sa.example_robot("panda", fixed_positions={"panda_finger_joint1": 0.04,
                                                       "panda_finger_joint2": 0.04})
    assert not any("scaling" in n for n in sa.read_moveit_request(msg, robot).notes)  # 0: 1
    msg["max_velocity_scaling_factor"] = 0.1
    notes = sa.read_moveit_request(msg, robot).notes
    assert any("max_velocity_scaling_factor 0.1 not applied" in n for n in notes), notes


def test_the_python_api_names_a_wrong_limits_task_or_inertia():
    robot, task = sa.PlanarRR(), sa.paper_task("T1")
    with pytest.raises(ValueError, match="limits must be a strongarm.Limits"):
        sa.solve(sa.Request(robot, task, [1.0, 1.0]))  # was an AttributeError deep inside
    with pytest.raises(ValueError, match="task must be a strongarm.Task"):
        sa.solve(sa.Request(robot, {"start_position": [0, 0]}, sa.Limits.symmetric([1.0, 1.0])))
    traj = sa.load_result(DATA).trajectory
    with pytest.raises(sa.InputError, match="limits are given for 3 joints, robot 'planar_rr' "
                                            "has 2"):  # numpy broadcast
        sa.verify(sa.Request(robot, task, sa.Limits.symmetric([1.0, 1.0, 1.0])), trajectory=traj)
    with pytest.raises(sa.InputError, match="solve.request.: request must be a strongarm.Request"):
        sa.solve(robot)
    with pytest.raises(ValueError, match="payload inertia must be finite"):
        sa.Payload(1.0, inertia=float("nan"))  # was Pinocchio's "should be symmetric"


def test_a_line_shorter_than_its_tolerance_is_refused_and_numpy_numbers_are_numbers():
    # 1e-12 m: every posture meets it; it was answered "no plan" after 23 s
    with pytest.raises(ValueError, match="line distance 1e-12 m is shorter than its tolerance"):
        sa.Line([0.0, 0.0, 1.0], 1e-12)
    assert sa.Line([0.0, 0.0, 1.0], np.int64(1)).distance == 1.0


def test_what_no_plan_can_do_is_refused_before_solving():
    robot, task = sa.PlanarRR(), sa.paper_task("T1")
    slow = sa.Limits.percent_of_static(robot, [100, 100], max_velocity=[0.01, 0.01])
    # joint 1 moves 3.1 rad at 0.01 rad/s: at least 310 s, beyond max_duration
    with pytest.raises(ValueError, match=r"joint1 moves 3\.1 rad .* at least 310 s"):
        sa.solve(sa.Request(robot, task, slow, max_duration=10.0))
    tight = sa.Limits.percent_of_static(robot, [100, 100], position_lower=[-2.0, -3.0],
                                        position_upper=[3.0, 3.0])
    with pytest.raises(ValueError, match="task start_position: joint1 = -2.09 is outside"):
        sa.solve(sa.Request(robot, task, tight))


def test_a_start_pose_is_turned_towards_a_given_end_posture(tmp_path):
    # UR5 wrist 3 may take +-2 pi: the start branch at -2 pi (a needless full turn to the
    # end's 0) is the same posture at 0
    spec = _write(tmp_path, '[robot]\nurdf = "example:ur5"\n[task]\nstart_pose = { frame = '
                  '"tool0", position = [-0.364074, 0.109216, 0.301841], rpy = [0.057611, '
                  "-0.000795, -1.570842] }\nend_position = [1.6, -1.57, -2.4, -0.8, -1.57, 0.0]\n")
    task = sa.load_spec(spec).task
    assert np.all(np.abs(task.start_position - task.end_position) <= np.pi + 1e-9)


def test_a_via_posture_outside_the_position_limits_is_refused_before_solving():
    robot = sa.PlanarRR()
    lim = sa.Limits.symmetric([1.0, 1.0], position_lower=[-3, -3], position_upper=[3, 3])
    with pytest.raises(ValueError, match="via 1 position: joint1 = 3.5 is outside"):
        sa.solve(sa.Request(robot, sa.Task([-2, 0], [1, 0], via=[sa.Via([3.5, 0])]), lim))
