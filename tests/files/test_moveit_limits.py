"""MoveIt's joint_limits.yaml in (strongarm.files.moveit_limits), the spec keys ``[limits] moveit``
/ ``moveit_scaling`` and ``solve --moveit-limits``.

The two files under tests/data/moveit/ are the Panda's joint_limits.yaml as the two
panda_moveit_config packages publish them (see NOTICE there): MoveIt 1's, written by the Setup
Assistant (velocities 2.175 and 2.61 rad/s, no acceleration limits, default scaling 0.1), and
moveit_resources' for MoveIt 2 (accelerations 3.75, 1.875, 2.5, 3.125, 3.75, 5, 5 rad/s^2, jerk
500 rad/s^3). The Panda URDF's (example-robot-data): velocity 2.175 (joints 1-4) and 2.61 rad/s
(5-7), effort 87 and 12 N*m, no acceleration or jerk limit.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from locations import DATA

import strongarm as sa

MOVEIT = DATA / "moveit"
NOETIC = MOVEIT / "panda_moveit_config_joint_limits.yaml"
RESOURCES = MOVEIT / "moveit_resources_panda_joint_limits.yaml"
JOINTS = [f"panda_joint{k}" for k in range(1, 8)]
URDF_VELOCITY = [2.175] * 4 + [2.61] * 3  # rad/s, the Panda URDF's
URDF_EFFORT = [87.0] * 4 + [12.0] * 3  # N*m


@pytest.fixture(scope="module")
def panda():
    return sa.example_robot("panda")


@pytest.fixture(scope="module")
def urdf_only(panda):
    """The URDF's limits without the Panda's libfranka profile: what the file falls back to
    in these tests (the profile's part is tested on its own below)."""
    return sa.Limits.from_urdf(panda, profile="none")


def _file(tmp_path, joints: dict, **top) -> object:
    path = tmp_path / "joint_limits.yaml"
    path.write_text(yaml.safe_dump({**top, "joint_limits": joints}))
    return path


# ---------------------------------------------------------------------- the published files
def test_the_setup_assistants_file_reads_as_published(panda, urdf_only):
    read = sa.read_moveit_limits(NOETIC, panda, base=urdf_only)
    np.testing.assert_array_equal(read.values["max_velocity"], URDF_VELOCITY)
    assert np.isnan(read.values["max_acceleration"]).all()  # has_acceleration_limits: false
    assert (read.velocity_scaling, read.acceleration_scaling, read.scaled) == (0.1, 0.1, False)
    lim = read.limits
    np.testing.assert_array_equal(lim.max_velocity, URDF_VELOCITY)
    assert not lim.has_acceleration and not lim.has_jerk
    assert lim.sources["velocity"] == "MoveIt panda_moveit_config_joint_limits.yaml"
    assert lim.sources["torque"].startswith("URDF effort")
    assert "MoveIt panda_moveit_config_joint_limits.yaml" in lim.description
    notes = " | ".join(read.notes)
    assert "ignored: ['panda_finger_joint1', 'panda_finger_joint2']" in notes
    assert "default_velocity_scaling_factor 0.1 and default_acceleration_scaling_factor 0.1 " \
           "not applied" in notes


def test_moveit_resources_file_gives_accelerations_and_jerks(panda):
    # under robot_description_planning: (the ROS 2 parameter namespace)
    lim = sa.read_moveit_limits(RESOURCES, panda).limits
    np.testing.assert_array_equal(lim.max_acceleration, [3.75, 1.875, 2.5, 3.125, 3.75, 5.0, 5.0])
    np.testing.assert_array_equal(lim.max_jerk, [500.0] * 7)
    np.testing.assert_array_equal(lim.max_velocity, URDF_VELOCITY)
    np.testing.assert_array_equal(lim.torque_upper, URDF_EFFORT)
    for kind in ("velocity", "acceleration", "jerk"):
        assert lim.sources[kind] == "MoveIt moveit_resources_panda_joint_limits.yaml", kind


def test_the_scaling_factors_apply_only_when_asked(panda, urdf_only):
    read = sa.read_moveit_limits(NOETIC, panda, base=urdf_only, scaling=True)
    np.testing.assert_allclose(read.limits.max_velocity, 0.1 * np.array(URDF_VELOCITY))
    assert read.limits.sources["velocity"].endswith("x 0.1 (default_velocity_scaling_factor)")
    assert any("scales no acceleration limit" in n for n in read.notes)
    lim = sa.read_moveit_limits(RESOURCES, panda, scaling=True).limits  # no factors in it
    np.testing.assert_array_equal(lim.max_velocity, URDF_VELOCITY)


def test_over_the_vendor_profile_the_file_only_tightens(panda):
    # the Panda's default limits carry libfranka's accelerations (15, 7.5, 10, 12.5, 15, 20,
    # 20 rad/s^2) and jerks; moveit_resources' are tighter, so they hold
    lim = sa.read_moveit_limits(RESOURCES, panda).limits
    np.testing.assert_array_equal(lim.max_acceleration, [3.75, 1.875, 2.5, 3.125, 3.75, 5.0, 5.0])
    np.testing.assert_array_equal(lim.max_jerk, [500.0] * 7)
    np.testing.assert_array_equal(lim.max_torque_rate[:7], [1000.0] * 7)  # the profile's
    read = sa.read_moveit_limits(NOETIC, panda)  # no accelerations in it: the profile's hold
    np.testing.assert_array_equal(read.limits.max_acceleration[:7],
                                  [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])


# ---------------------------------------------------------------------- what falls back
def test_has_false_an_absent_key_and_an_absent_joint_keep_the_urdfs(panda, urdf_only, tmp_path):
    path = _file(tmp_path, {
        "panda_joint1": {"has_velocity_limits": False, "max_velocity": 1.0},
        "panda_joint2": {"has_acceleration_limits": True, "max_acceleration": 2.0},
        "panda_joint4": {"has_velocity_limits": True},  # no value: the URDF's
        "panda_joint5": {"max_velocity": 1.0},  # no has_*: counts (MoveIt's RobotModelLoader)
        "panda_joint6": {"has_velocity_limits": True, "max_velocity": 1.5},
        "panda_joint7": None})
    read = sa.read_moveit_limits(path, panda, base=urdf_only)
    lim = read.limits
    np.testing.assert_array_equal(lim.max_velocity, [2.175, 2.175, 2.175, 2.175, 1.0, 1.5, 2.61])
    assert lim.sources["velocity"] == (f"MoveIt {path.name} (URDF velocity for panda_joint1, "
                                       "panda_joint2, panda_joint3, panda_joint4, panda_joint7)")
    np.testing.assert_array_equal(lim.max_acceleration, [np.inf, 2.0] + [np.inf] * 5)
    assert lim.sources["acceleration"].startswith(f"MoveIt {path.name} (none for panda_joint1, ")
    assert any("switched off (has_*: false) for ['panda_joint1']: URDF velocity holds" in n
               for n in read.notes), read.notes
    assert np.isnan(read.values["max_velocity"][[0, 1, 2, 3, 6]]).all()


def test_a_looser_file_never_widens_the_urdfs_limits(panda, tmp_path):
    path = _file(tmp_path, {
        "panda_joint1": {"has_velocity_limits": True, "max_velocity": 3.0,
                         "has_effort_limits": True, "max_effort": 100.0,
                         "has_position_limits": True, "min_position": -4.0, "max_position": 1.0},
        "panda_joint5": {"has_effort_limits": True, "max_effort": 6.0}})
    read = sa.read_moveit_limits(path, panda)
    lim, urdf = read.limits, panda.urdf_limits()
    assert lim.max_velocity[0] == 2.175 and lim.torque_upper[0] == 87.0
    assert lim.position_lower[0] == urdf["position_lower"][0] and lim.position_upper[0] == 1.0
    assert (lim.torque_lower[4], lim.torque_upper[4]) == (-6.0, 6.0)  # tighter: taken
    notes = " | ".join(read.notes)
    assert "max_velocity looser than the limit it would tighten for panda_joint1 (3 vs 2.175)" \
        in notes
    assert "max_effort looser than the limit it would tighten for panda_joint1 (100 vs 87)" in notes
    assert "min_position looser than the limit it would tighten for panda_joint1 (4 vs 2.8973)" \
        in notes
    assert lim.sources["velocity"] == "URDF velocity"  # no joint took the file's
    assert lim.sources["torque"].startswith(f"MoveIt {path.name} (URDF effort")


def test_an_explicit_base_is_tightened_not_replaced(panda, tmp_path):
    # a vendor's acceleration limits, say: the file's looser one is not taken
    base = sa.Limits.from_urdf(panda, max_acceleration=[10.0] * 7)
    path = _file(tmp_path, {"panda_joint1": {"max_acceleration": 12.0},
                            "panda_joint2": {"max_acceleration": 4.0,
                                             "has_deceleration_limits": True,
                                             "max_deceleration": -3.0}})
    lim = sa.read_moveit_limits(path, panda, base=base).limits
    np.testing.assert_array_equal(lim.max_acceleration, [10.0, 3.0] + [10.0] * 5)


# ---------------------------------------------------------------------- the spec
def _spec(tmp_path, limits: str) -> object:
    spec = tmp_path / "panda.toml"
    spec.write_text(f'[robot]\nurdf = "example:panda"\njoints = {json.dumps(JOINTS)}\n'
                    f'[limits]\nprofile = "none"\n{limits}\n'
                    "[task]\nstart_position = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]\n"
                    "end_position = [0.5, -0.6, 0.0, -2.356, 0.0, 1.571, 0.785]\n"
                    "[solve]\nstarts = 1\n")
    return spec


def test_spec_moveit_key_under_the_specs_own_keys(tmp_path):
    (tmp_path / "jl.yaml").write_text(RESOURCES.read_text())
    spec = sa.load_spec(_spec(tmp_path, 'moveit = "jl.yaml"\nmax_velocity = [1, 1, 1, 1, 1, 1, 1]'))
    lim = spec.limits
    np.testing.assert_array_equal(lim.max_velocity, [1.0] * 7)  # the spec's key holds
    np.testing.assert_array_equal(lim.max_acceleration, [3.75, 1.875, 2.5, 3.125, 3.75, 5.0, 5.0])
    assert lim.sources["max_velocity"] == "spec"
    assert lim.sources["acceleration"] == "MoveIt jl.yaml"
    assert any("its velocity limits not used: the spec's [limits] max_velocity holds" in n
               for n in spec.notes), spec.notes
    assert spec.moveit == {"limits": str(tmp_path / "jl.yaml")}
    # the call's file replaces the spec's; moveit_scaling applies its factors
    spec = sa.load_spec(_spec(tmp_path, 'moveit = "jl.yaml"\nmoveit_scaling = true'),
                        moveit_limits=NOETIC)
    np.testing.assert_allclose(spec.limits.max_velocity, 0.1 * np.array(URDF_VELOCITY))
    assert spec.moveit == {"limits": str(NOETIC)}
    # without a [limits] table: the command line's file over the URDF's
    bare = tmp_path / "bare.toml"
    bare.write_text(_spec(tmp_path, "").read_text().replace('[limits]\nprofile = "none"\n', ""))
    lim = sa.load_spec(bare, moveit_limits=RESOURCES).limits
    assert lim.sources["jerk"] == "MoveIt moveit_resources_panda_joint_limits.yaml"


# ---------------------------------------------------------------------- a plan holds it
def test_a_tighter_file_is_held_at_every_sample_of_a_solved_plan(tmp_path, monkeypatch,
                                                                 capsys):
    from strongarm.cli import main

    vmax = [0.4, 0.4, 2.175, 0.4, 0.4, 0.4, 2.61]  # rad/s: joints 1, 2, 4-6 tighter than the URDF
    amax = [1.0, 1.0] + [np.inf] * 5  # rad/s^2
    jmax = [20.0] + [np.inf] * 6  # rad/s^3
    _file(tmp_path, {
        "panda_joint1": {"has_velocity_limits": True, "max_velocity": 0.4,
                         "has_acceleration_limits": True, "max_acceleration": 1.0,
                         "has_jerk_limits": True, "max_jerk": 20.0},
        "panda_joint2": {"has_velocity_limits": True, "max_velocity": 0.4,
                         "has_acceleration_limits": True, "max_acceleration": 1.0},
        "panda_joint3": {"has_velocity_limits": False, "max_velocity": 0},
        **{f"panda_joint{k}": {"has_velocity_limits": True, "max_velocity": 0.4}
           for k in (4, 5, 6)}}, default_velocity_scaling_factor=0.1)
    spec = _spec(tmp_path, "")
    monkeypatch.chdir(tmp_path)
    code = main(["solve", str(spec), "--moveit-limits", "joint_limits.yaml", "--out", "r.json",
                 "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0, out
    line = next(ln for ln in out.splitlines() if ln.startswith("  limits "))
    assert "velocity from MoveIt joint_limits.yaml (URDF velocity for panda_joint3, " \
           "panda_joint7)" in line and "jerk from MoveIt joint_limits.yaml" in line, line
    saved = sa.load_result(tmp_path / "r.json")
    assert saved.data["moveit"] == {"limits": str(tmp_path / "joint_limits.yaml")}
    sources = saved.data["limits"]["sources"]  # the document says it too
    assert sources["acceleration"].startswith("MoveIt joint_limits.yaml (none for panda_joint3")
    assert any("default_velocity_scaling_factor 0.1 not applied" in n
               for n in saved.data["input_notes"])
    traj = saved.trajectory
    t = np.linspace(0.0, traj.duration, 20_001)
    for order, bound in ((1, vmax), (2, amax), (3, jmax)):
        peak = np.abs(traj.evaluate(t, order)).max(axis=0)
        assert np.all(peak <= np.array(bound) * (1 + 1e-9)), (order, peak)
    # the file's limits bound the plan (it is not merely slow): joint 1 nears its velocity and
    # acceleration limits from the file, far below the URDF's 2.175 rad/s and none
    assert np.abs(traj.evaluate(t, 1)[:, 0]).max() > 0.5 * vmax[0]
    assert np.abs(traj.evaluate(t, 2)[:, 0]).max() > 0.5 * amax[0]


TWO_JOINTS_URDF = """<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/>
  </joint>
  <link name="l1"><inertial><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0.2 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="5" velocity="0"/>
  </joint>
  <link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="tool_joint" type="fixed"><parent link="l2"/><child link="tool"/></joint>
  <link name="tool"/>
</robot>
"""


def test_a_velocity_the_urdf_leaves_out_comes_from_the_file(tmp_path):
    # the URDF's velocity="0" is no limit (Limits.sources["absent"]); the file gives one
    (tmp_path / "two.urdf").write_text(TWO_JOINTS_URDF)
    robot = sa.URDFRobot(tmp_path / "two.urdf")
    assert robot.default_limits().sources["absent"] == ["j2: velocity"]
    read = sa.read_moveit_limits(_file(tmp_path, {"j2": {"max_velocity": 1.5},
                                                  "tool_joint": {"max_velocity": 1.0}}), robot)
    lim = read.limits
    np.testing.assert_array_equal(lim.max_velocity, [1.0, 1.5])
    assert "absent" not in lim.sources
    assert lim.sources["velocity"] == "MoveIt joint_limits.yaml (URDF velocity for j1)"
    assert any("does not plan ignored: ['tool_joint']" in n for n in read.notes), read.notes
