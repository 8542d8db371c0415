"""MoveIt's YAML in: PlanningScene -> Scene, MotionPlanRequest -> Task (strongarm.files.moveit),
the spec keys ``[scene] moveit`` / ``[task] moveit`` and ``solve --moveit-scene/--moveit-request``.

The MotionBenchMaker problems under tests/data/mbm/ are copied unchanged (see NOTICE there);
the expected values below are read off those files by hand.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from locations import DATA

import strongarm as sa
from strongarm.errors import InputError
from strongarm.files.messages import quaternion_matrix, rpy_of_matrix
from strongarm.model.scene.primitives import rpy_matrix

MBM = DATA / "mbm"
BOX_SCENE = MBM / "box_panda" / "scene0001.yaml"
BOX_REQUEST = MBM / "box_panda" / "request0001.yaml"
H = math.sqrt(0.5)


@pytest.fixture(scope="module")
def panda():
    return sa.example_robot("panda")


def _load(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


def _write(tmp_path: Path, name: str, msg: dict) -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(msg))
    return path


def _scene_msg(*objects, acm=None) -> dict:
    msg = {"world": {"collision_objects": list(objects)}}
    if acm is not None:
        msg["allowed_collision_matrix"] = acm
    return msg


def _box(oid="thing", dims=(0.1, 0.2, 0.3), pose=None, **extra) -> dict:
    d = {"id": oid, "primitives": [{"type": "box", "dimensions": list(dims)}],
         "primitive_poses": [{"position": [0.5, 0, 0.2], "orientation": [0, 0, 0, 1]}]}
    if pose is not None:
        d["pose"] = pose
    return d | extra


# ---------------------------------------------------------------------- rotations
def test_quaternion_to_rpy_round_trips_through_the_scene_rpy_matrix():
    rng = np.random.default_rng(26)
    qs = [q / np.linalg.norm(q) for q in rng.normal(size=(200, 4))]
    # gimbal lock (pitch +-90 deg) and the identity
    qs += [np.array([0, math.sin(a / 2), 0, math.cos(a / 2)]) for a in (math.pi / 2, -math.pi / 2)]
    qs += [np.array([0.3, H, 0.3, H]), np.array([0, 0, 0, 1.0])]
    for q in qs:
        R = quaternion_matrix(q)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        np.testing.assert_allclose(rpy_matrix(rpy_of_matrix(R)), R, atol=1e-9)


def test_quaternions_by_hand():
    # (x, y, z, w): a turn a about z is yaw a; about x, roll; not normalised: scaled first
    a = 0.7
    np.testing.assert_allclose(quaternion_matrix([0, 0, math.sin(a / 2), math.cos(a / 2)]),
                               rpy_matrix((0, 0, a)), atol=1e-15)
    np.testing.assert_allclose(quaternion_matrix([3 * math.sin(a / 2), 0, 0, 3 * math.cos(a / 2)]),
                               rpy_matrix((a, 0, 0)), atol=1e-15)
    assert rpy_of_matrix(quaternion_matrix([0, 0, H, H])) == pytest.approx((0, 0, math.pi / 2))
    for q in ([0, 0, 0, 0], [0, 0, 1e-14, 0]):
        with pytest.raises(InputError, match="zero length"):
            quaternion_matrix(q)
    with pytest.raises(InputError, match="finite"):
        quaternion_matrix([0, 0, math.nan, 1])


# ---------------------------------------------------------------------- scenes
def test_mbm_box_scene(panda):
    read = sa.read_moveit_scene(BOX_SCENE, panda)
    scene = read.scene
    assert isinstance(read, sa.MoveItScene) and isinstance(scene, sa.Scene)
    assert read.notes == () and read.source == str(BOX_SCENE)
    assert [b.name for b in scene.boxes] == ["base", "side_back", "side_cap", "side_front",
                                             "side_left", "side_right"]
    assert [c.name for c in scene.cylinders] == ["Can1"] and scene.spheres == ()
    # Can1: cylinder [height 0.14, radius 0.03] turned 2 atan2(0.0740684, 0.9972532) about z
    can = scene.cylinders[0]
    assert can.center == pytest.approx((0.5408380884576693, 0.3580155146897772,
                                        -0.3762264457751537))
    assert (can.length, can.radius) == (0.14, 0.03)
    assert can.rpy == pytest.approx((0, 0, 0.14827267259505492), abs=1e-12)
    base = scene.boxes[0]
    assert base.size == (0.7, 0.7, 0.04)
    assert base.center == pytest.approx((0.5699634262116842, 0.1630262043531711,
                                         -0.4862264457751538))
    # side_cap: a box tilted about every axis; its thin side (z) along the quaternion's
    # third column (2(xz + yw), 2(yz - xw), 1 - 2(x^2 + y^2))
    cap = scene.boxes[2]
    x, y, z, w = (-0.0283616206065852, 0.3818591884381666, 0.06842333535374601,
                  0.9212477548743235)
    assert cap.center == pytest.approx((0.6688661993428116, 0.1777992022538258,
                                        0.4237735542248464))
    axis = rpy_matrix(cap.rpy) @ [0, 0, 1]
    np.testing.assert_allclose(axis, [2 * (x * z + y * w), 2 * (y * z - x * w),
                                      1 - 2 * (x * x + y * y)], atol=1e-12)
    assert axis[0] == pytest.approx(0.6997, abs=1e-4)  # leaning 44 deg towards +x


def test_mbm_acm_becomes_allow_pairs(panda):
    scene = sa.read_moveit_scene(BOX_SCENE, panda).scene
    acm = _load(BOX_SCENE)["allowed_collision_matrix"]
    names, vals = acm["entry_names"], acm["entry_values"]
    expected = {(names[i], names[j]) for i in range(len(names))
                for j in range(i + 1, len(names)) if vals[i][j]}
    assert set(scene.allow) == expected and len(scene.allow) == 34
    assert ("panda_hand", "panda_leftfinger") in scene.allow
    assert ("panda_link0", "panda_link1") in scene.allow
    assert not {("panda_hand", "panda_link0"), ("panda_link0", "panda_hand")} & set(scene.allow)


@pytest.mark.parametrize("scenario, obstacles", [("table_pick", 12), ("bookshelf_small", 7),
                                                 ("cage", 8)])
def test_other_mbm_scenes(panda, scenario, obstacles):
    scene = sa.read_moveit_scene(MBM / f"{scenario}_panda" / "scene0001.yaml", panda).scene
    assert len(scene.obstacles) == obstacles
    msg = _load(MBM / f"{scenario}_panda" / "scene0001.yaml")
    first = msg["world"]["collision_objects"][0]
    found = next(o for o in scene.obstacles if o.name == first["id"])
    assert found.center == pytest.approx(tuple(first["primitive_poses"][0]["position"]))


def test_object_pose_composes_with_primitive_poses():
    # object: at (1, 0, 0) turned 90 deg about z; its two primitives (relative to it):
    # a box at (0.5, 0, 0) turned 90 deg about x, a cylinder at (0, 0, 0.2), unturned.
    # R = Rz(90) Rx(90) = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]: rpy (90, 0, 90) deg
    obj = {"id": "crate", "pose": {"position": [1, 0, 0], "orientation": [0, 0, H, H]},
           "primitives": [{"type": "box", "dimensions": [0.1, 0.2, 0.3]},
                          {"type": "cylinder", "dimensions": [0.4, 0.05]},
                          {"type": "sphere", "dimensions": [0.02]}],
           "primitive_poses": [{"position": [0.5, 0, 0], "orientation": [H, 0, 0, H]},
                               {"position": {"x": 0, "y": 0, "z": 0.2},
                                "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}},
                               {"position": [0, 0.1, 0]}]}
    scene = sa.read_moveit_scene(_scene_msg(obj)).scene
    (box,), (cyl,), (sph,) = scene.boxes, scene.cylinders, scene.spheres
    assert (box.name, cyl.name, sph.name) == ("crate/1", "crate/2", "crate/3")
    assert box.center == pytest.approx((1, 0.5, 0), abs=1e-12)
    np.testing.assert_allclose(rpy_matrix(box.rpy), [[0, 0, 1], [1, 0, 0], [0, 1, 0]],
                               atol=1e-12)
    assert box.rpy == pytest.approx((math.pi / 2, 0, math.pi / 2), abs=1e-12)
    assert cyl.center == pytest.approx((1, 0, 0.2), abs=1e-12)
    assert (cyl.length, cyl.radius) == (0.4, 0.05)  # [height, radius]
    assert cyl.rpy == pytest.approx((0, 0, math.pi / 2), abs=1e-12)
    assert sph.center == pytest.approx((0.9, 0, 0), abs=1e-12) and sph.radius == 0.02
    # SolidPrimitive's integer types, a non-unit quaternion (normalised)
    obj = _box(oid="b", pose={"orientation": [0, 0, 2, 2]})
    obj["primitives"][0]["type"] = 1
    (b,) = sa.read_moveit_scene(_scene_msg(obj)).scene.boxes
    assert b.center == pytest.approx((0, 0.5, 0.2), abs=1e-12)


def test_acm_pairs_with_unknown_links_are_dropped_with_a_note(panda):
    acm = {"entry_names": ["panda_hand", "r_gripper_link", "thing", "panda_link0"],
           "entry_values": [[False, True, True, True], [True, False, True, False],
                            [True, True, False, False], [True, False, False, False]]}
    read = sa.read_moveit_scene(_scene_msg(_box(), acm=acm), panda)
    assert set(read.scene.allow) == {("panda_hand", "thing"), ("panda_hand", "panda_link0")}
    assert any("2 allowed pair(s) dropped" in n and "r_gripper_link" in n for n in read.notes)
    # several primitives: the pair names each
    obj = _box()
    obj["primitives"] *= 2
    obj["primitive_poses"] *= 2
    allow = sa.read_moveit_scene(_scene_msg(obj, acm=acm), panda).scene.allow
    assert {("panda_hand", "thing/1"), ("panda_hand", "thing/2")} <= set(allow)
    # without a robot nothing can be checked: every pair is kept, and said so
    read = sa.read_moveit_scene(_scene_msg(_box(), acm=acm))
    assert ("panda_hand", "r_gripper_link") in read.scene.allow
    assert any("not checked (no robot given)" in n for n in read.notes)


def test_scene_objects_in_the_robot_root_frame(panda):
    obj = _box(header={"frame_id": "panda_link0"})
    assert len(sa.read_moveit_scene(_scene_msg(obj), panda).scene.boxes) == 1
    with pytest.raises(InputError, match="header frame_id 'panda_link0' is unknown"):
        sa.read_moveit_scene(_scene_msg(obj))


def _bad(path_or_msg, edit):
    msg = copy.deepcopy(path_or_msg if isinstance(path_or_msg, dict) else _load(path_or_msg))
    edit(msg)
    return msg


def _objects(msg):
    return msg["world"]["collision_objects"]


SCENE_ERRORS = [
    (lambda m: _objects(m)[3]["primitives"][0].update(dimensions=[0.7, 0.7]),
     r"scene0001\.yaml: collision_objects\[3\] 'side_cap' primitives\[0\]: a box needs 3 "
     r"dimensions \[x, y, z\] \(full edges, m\), got 2"),
    (lambda m: _objects(m)[0]["primitives"][0].update(dimensions=[0.14]),
     r"collision_objects\[0\] 'Can1' primitives\[0\]: a cylinder needs 2 dimensions "
     r"\[height, radius\]"),
    (lambda m: _objects(m)[0]["primitives"][0].update(type="sphere"),
     r"'Can1' primitives\[0\]: a sphere needs 1 dimension \[radius\] \(m\), got 2"),
    (lambda m: _objects(m)[1]["primitives"][0].update(type="torus"),
     r"collision_objects\[1\] 'base' primitives\[0\]: unknown primitive type 'torus'; box, "
     r"cylinder or sphere"),
    (lambda m: _objects(m)[1]["primitives"][0].update(type="cone"),
     r"'base' primitives\[0\]: a cone is not supported"),
    (lambda m: _objects(m)[1]["primitives"][0].update(dimensions=[0.7, -0.7, 0.04]),
     r"'base' primitives\[0\]: box size must be > 0 m"),
    (lambda m: _objects(m)[1]["primitives"][0].update(dimensions=[0.7, "wide", 0.04]),
     r"'base' primitives\[0\] dimensions\[1\] must be a number, got 'wide'"),
    (lambda m: _objects(m)[2].update(meshes=[{"vertices": [], "triangles": []}],
                                     mesh_poses=[{}]),
     r"collision_objects\[2\] 'side_back': meshes are not supported"),
    (lambda m: _objects(m)[2].update(planes=[{"coef": [0, 0, 1, 0]}], plane_poses=[{}]),
     r"'side_back': planes are not supported .*\[scene\] floor"),
    (lambda m: _objects(m)[4]["primitive_poses"][0].update(orientation=[0, 0, 0, 0]),
     r"collision_objects\[4\] 'side_front' primitive_poses\[0\] orientation: quaternion "
     r"\[x, y, z, w\] = \[0.0, 0.0, 0.0, 0.0\] has zero length"),
    (lambda m: _objects(m)[4]["primitive_poses"][0].update(orientation=[0, 0, 1]),
     r"'side_front' primitive_poses\[0\] orientation needs 4 numbers, got 3"),
    (lambda m: _objects(m)[4]["primitive_poses"][0]["position"].__setitem__(1, math.nan),
     r"'side_front' primitive_poses\[0\] position\[1\] must be finite, got nan"),
    (lambda m: _objects(m)[4].update(pose={"position": [0, 0, 0],
                                           "orientation": [0, math.inf, 0, 1]}),
     r"'side_front' pose orientation\[1\] must be finite"),
    (lambda m: _objects(m)[5]["primitive_poses"].append({"position": [0, 0, 0]}),
     r"collision_objects\[5\] 'side_left': 1 primitives but 2 primitive_poses"),
    (lambda m: _objects(m)[5].update(id="side_right"),
     r"collision_objects\[6\]: id 'side_right' repeats an earlier object's"),
    (lambda m: _objects(m)[5].pop("id"), r"collision_objects\[5\]: id must be a non-empty "
                                         r"string, got None"),
    (lambda m: _objects(m)[5].update(header={"frame_id": "camera"}),
     r"'side_left': header frame_id 'camera' is unknown"),
    (lambda m: _objects(m)[5].update(operation=1), r"'side_left': operation 1: only ADD"),
    (lambda m: m["allowed_collision_matrix"]["entry_values"][2].pop(),
     r"allowed_collision_matrix entry_values\[2\] \('panda_link0'\) needs 11 true/false "
     r"values, got 10"),
    (lambda m: m["allowed_collision_matrix"]["entry_values"].pop(),
     r"allowed_collision_matrix: 11 entry_names but 10 rows of entry_values"),
    (lambda m: m["allowed_collision_matrix"]["entry_values"][0].__setitem__(1, "yes please"),
     r"allowed_collision_matrix entry_values\[0\]\[1\] must be true or false"),
    (lambda m: m["fixed_frame_transforms"][0]["transform"].update(translation=[0, 0, 0.1]),
     r"fixed_frame_transforms\[0\]: only the identity is supported"),
    (lambda m: m["robot_state"].update(attached_collision_objects=[{"object": {}}]),
     r"attached_collision_objects: objects held by the robot are not supported"),
    (lambda m: m.update(world=[1, 2]), r"scene0001\.yaml: world must be a mapping"),
]


@pytest.mark.parametrize("edit, match", SCENE_ERRORS)
def test_scene_errors_name_file_and_entry(tmp_path, panda, edit, match):
    path = _write(tmp_path, "scene0001.yaml", _bad(BOX_SCENE, edit))
    with pytest.raises(InputError, match=match):
        sa.read_moveit_scene(path, panda)


def test_scene_file_errors(tmp_path):
    with pytest.raises(InputError, match="PlanningScene file .*nowhere.yaml' does not exist"):
        sa.read_moveit_scene(tmp_path / "nowhere.yaml")
    bad = tmp_path / "scene0002.yaml"
    bad.write_text("world: [unclosed\n")
    with pytest.raises(InputError, match=r"scene0002\.yaml: not valid YAML"):
        sa.read_moveit_scene(bad)
    bad.write_text("- just\n- a list\n")
    with pytest.raises(InputError, match=r"scene0002\.yaml: expected a PlanningScene"):
        sa.read_moveit_scene(bad)
    with pytest.raises(InputError, match="must be a YAML file"):
        sa.read_moveit_scene(42)
    # an error raised by the Scene itself is prefixed with the file
    with pytest.raises(InputError, match=r"PlanningScene: .*may not be named 'floor'"):
        sa.read_moveit_scene(_scene_msg(_box(oid="floor")))


# ---------------------------------------------------------------------- requests
def test_mbm_request(panda):
    req = sa.read_moveit_request(BOX_REQUEST, panda)
    assert isinstance(req, sa.MoveItRequest)
    task = req.task
    assert task.name == "request0001"
    np.testing.assert_array_equal(task.start_position,
                                  [0, -0.785, 0, -2.356, 0, 1.571, 0.785])
    np.testing.assert_array_equal(task.end_position,
                                  [0.4534448383669427, 1.7628, 0.1941262264518609,
                                   -0.8667848896139277, -0.3798524112731043, 2.606927984171601,
                                   -0.1898611792470702])
    assert not task.start_velocity.any() and not task.end_velocity.any()
    # the fingers: 0.065 m in the request, the example-robot-data Panda's limit 0.04 m
    assert req.fixed == {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}
    clamped = [n for n in req.notes if "clamped" in n]
    assert len(clamped) == 2
    assert "request0001.yaml: start_state: locked joint panda_finger_joint1 at 0.065 m lies " \
           "outside its URDF limits [0, 0.04] m: clamped to 0.04 m" in clamped[0]
    robot = req.apply(panda)
    assert robot is not panda and robot.fixed_positions == req.fixed
    assert robot.joint_names == panda.joint_names and robot.name == panda.name
    assert req.apply(robot) is robot  # nothing left to change


def test_request_joint_order_within_limits_and_overrides(panda):
    msg = _load(BOX_REQUEST)
    js = msg["start_state"]["joint_state"]
    js["name"].reverse()
    js["position"].reverse()
    js["position"][0] = js["position"][1] = 0.02  # fingers, within [0, 0.04] m
    msg["goal_constraints"][0]["joint_constraints"].reverse()
    req = sa.read_moveit_request(msg, panda, name="mine")
    assert req.task.name == "mine" and req.source == "MotionPlanRequest"
    assert req.task.start_position[-1] == 0.785 and req.task.end_position[1] == 1.7628
    assert req.fixed == {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}
    assert req.notes == ()
    # a robot with fixed fingers: the request's positions replace them, with a note
    closed = sa.example_robot("panda", fixed_positions={"panda_finger_joint1": 0.0})
    req = sa.read_moveit_request(msg, closed)
    assert any("panda_finger_joint1 at 0.02 m replaces the robot's fixed position 0 m" in n
               for n in req.notes)
    assert req.apply(closed).fixed_positions == {"panda_finger_joint1": 0.02,
                                                 "panda_finger_joint2": 0.02}
    # a start-state joint that the URDF does not have is ignored, and said so
    js["name"].append("virtual_wheel")
    js["position"].append(1.0)
    assert any("not in the robot's URDF ignored: ['virtual_wheel']" in n
               for n in sa.read_moveit_request(msg, panda).notes)
    # a goal that keeps a locked joint where it starts is fine
    msg["goal_constraints"][0]["joint_constraints"].append(
        {"joint_name": "panda_finger_joint1", "position": 0.02})
    assert sa.read_moveit_request(msg, panda).task.dof == 7


def _gc(m):
    return m["goal_constraints"][0]["joint_constraints"]


def _js(m):
    return m["start_state"]["joint_state"]


REQUEST_ERRORS = [
    (lambda m: _gc(m).pop(4), r"request0001\.yaml: goal_constraints\[0\] joint_constraints "
                              r"give no position for \['panda_joint5'\]"),
    (lambda m: _gc(m).append({"joint_name": "panda_joint8", "position": 0.1}),
     r"goal_constraints\[0\] joint 'panda_joint8' is not one of the robot's joints"),
    (lambda m: _gc(m).append({"joint_name": "panda_finger_joint1", "position": 0.01}),
     r"joint 'panda_finger_joint1' is locked in the robot .* its goal 0.01 differs from its "
     r"start 0.065"),
    (lambda m: _gc(m).append({"joint_name": "panda_joint1", "position": 0.1}),
     r"goal_constraints\[0\] joint_constraints\[7\]: joint 'panda_joint1' has an earlier"),
    (lambda m: _gc(m)[2].update(position=math.nan),
     r"goal_constraints\[0\] joint_constraints\[2\] \(panda_joint3\) position must be finite"),
    (lambda m: _gc(m)[2].pop("position"),
     r"goal_constraints\[0\] joint_constraints\[2\] needs joint_name and position"),
    (lambda m: m["goal_constraints"][0].update(position_constraints=[{"link_name": "x"}]),
     r"goal_constraints\[0\]: position_constraints are not supported \(joint goals only\)"),
    (lambda m: m.update(goal_constraints=[]), r"goal_constraints is missing or empty"),
    (lambda m: _js(m)["position"].pop(),
     r"start_state joint_state: 9 names but 8 positions"),
    (lambda m: _js(m)["position"].__setitem__(3, math.nan),
     r"start_state joint_state position\[3\] \(panda_joint4\) must be finite, got nan"),
    (lambda m: _js(m).update(name=["panda_joint1"] * 9),
     r"start_state joint_state name: \['panda_joint1'\] repeat"),
    (lambda m: (_js(m)["name"].pop(2), _js(m)["position"].pop(2)),
     r"start_state joint_state has no position for \['panda_joint3'\]"),
    (lambda m: m["start_state"]["multi_dof_joint_state"]["transforms"][0].update(
        translation=[0.5, 0, 0]),
     r"multi_dof_joint_state transforms\[0\] \(virtual_joint\): only the identity"),
    (lambda m: m.pop("start_state"), r"request0001\.yaml: start_state is missing"),
]


@pytest.mark.parametrize("edit, match", REQUEST_ERRORS)
def test_request_errors_name_file_and_entry(tmp_path, panda, edit, match):
    path = _write(tmp_path, "request0001.yaml", _bad(BOX_REQUEST, edit))
    with pytest.raises(InputError, match=match):
        sa.read_moveit_request(path, panda)


# ---------------------------------------------------------------------- specs
SPEC = """
[robot]
urdf = "example:panda"
joints = ["panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5",
          "panda_joint6", "panda_joint7"]
fixed = {{ panda_finger_joint1 = 0.0 }}

[task]
{task}

[scene]
margin = 0.02
{scene}

[[scene.boxes]]
name = "post"
center = [-0.5, 0.0, 0.2]
size = [0.1, 0.1, 0.4]
"""


def _spec(tmp_path: Path, task: str, scene: str = "") -> Path:
    path = tmp_path / "mbm.toml"
    path.write_text(SPEC.format(task=task, scene=scene))
    return path


def test_spec_moveit_keys(tmp_path):
    for f in (BOX_SCENE, BOX_REQUEST):
        (tmp_path / f.name).write_text(f.read_text())
    spec = sa.load_spec(_spec(tmp_path, 'moveit = "request0001.yaml"',
                              'moveit = "scene0001.yaml"'))
    assert spec.task.name == "request0001"
    assert spec.task.end_position[1] == 1.7628
    assert spec.robot.fixed_positions == {"panda_finger_joint1": 0.04,
                                          "panda_finger_joint2": 0.04}
    assert sum("clamped to 0.04 m" in n for n in spec.notes) == 2
    assert any("replaces the robot's fixed position 0 m" in n for n in spec.notes)
    # the table's box and margin, the MoveIt objects and pairs
    assert spec.scene.margin == 0.02
    assert [b.name for b in spec.scene.boxes][:2] == ["post", "base"]
    assert len(spec.scene.obstacles) == 8 and len(spec.scene.allow) == 34
    assert spec.moveit == {"request": str(tmp_path / "request0001.yaml"),
                           "scene": str(tmp_path / "scene0001.yaml")}
    # the call's files replace the spec's: another scene, another request
    other = MBM / "cage_panda"
    spec = sa.load_spec(_spec(tmp_path, 'moveit = "request0001.yaml"',
                              'moveit = "scene0001.yaml"'),
                        moveit_scene=other / "scene0001.yaml",
                        moveit_request=other / "request0001.yaml")
    assert len(spec.scene.obstacles) == 1 + 8
    assert spec.task.end_position[4] == 2.8973


def test_spec_moveit_errors(tmp_path):
    (tmp_path / "request0001.yaml").write_text(BOX_REQUEST.read_text())
    with pytest.raises(ValueError, match=r"\[task\]: give moveit .* not both"):
        sa.load_spec(_spec(tmp_path, 'moveit = "request0001.yaml"\nstart_position = [0]'))
    with pytest.raises(InputError, match=r"PlanningScene file .*missing.yaml' does not exist"):
        sa.load_spec(_spec(tmp_path, 'moveit = "request0001.yaml"', 'moveit = "missing.yaml"'))
    with pytest.raises(ValueError, match=r"\[task\] moveit must be the path of a YAML file"):
        sa.load_spec(_spec(tmp_path, "moveit = 3"))
    (tmp_path / "scene0001.yaml").write_text(
        yaml.safe_dump(_scene_msg(_box(oid="post"))))
    with pytest.raises(ValueError, match=r"\[scene\] with .*scene0001.yaml: .*\['post'\] repeat"):
        sa.load_spec(_spec(tmp_path, 'moveit = "request0001.yaml"', 'moveit = "scene0001.yaml"'))
    planar = tmp_path / "planar.toml"
    planar.write_text('[robot]\nbuiltin = "planar_rr"\n[limits]\ntorque = [1, 1]\n'
                      '[task]\nmoveit = "request0001.yaml"\n')
    with pytest.raises(ValueError, match=r"\[task\] moveit: a MoveIt request needs a URDF"):
        sa.load_spec(planar)


# ---------------------------------------------------------------------- command line
def test_cli_bad_moveit_file_exits_2_and_writes_nothing(tmp_path, monkeypatch, capsys):
    from strongarm.cli import main

    monkeypatch.chdir(tmp_path)
    spec = _spec(tmp_path, "start_position = [0, -0.785, 0, -2.356, 0, 1.571, 0.785]\n"
                           "end_position = [0.3, -0.785, 0, -2.356, 0, 1.571, 0.785]")
    bad = _write(tmp_path, "scene0001.yaml",
                 _bad(BOX_SCENE, lambda m: _objects(m)[3]["primitives"][0].update(
                     dimensions=[0.7, 0.7])))
    before = set(tmp_path.iterdir())
    out = ["--out", "r.json", "--plot", "r.png", "--report", "r.html", "--no-progress"]
    code = main(["solve", str(spec), "--moveit-scene", str(bad), *out])
    err = capsys.readouterr().err
    assert code == 2
    assert "scene0001.yaml: collision_objects[3] 'side_cap' primitives[0]: a box needs 3" in err
    bad_request = _write(tmp_path, "request0001.yaml",
                         _bad(BOX_REQUEST, lambda m: _gc(m).pop(0)))
    assert main(["solve", str(spec), "--moveit-request", str(bad_request), *out]) == 2
    assert "give no position for ['panda_joint1']" in capsys.readouterr().err
    assert main(["solve", str(spec), "--moveit-request", "absent.yaml", *out]) == 2
    assert "--moveit-request: file 'absent.yaml' does not exist" in capsys.readouterr().err
    # the command line's own arm is the planar one: MoveIt files need a spec
    assert main(["solve", "--task", "T1", "--limits", "50%", "75%", "--moveit-scene",
                 str(BOX_SCENE), *out]) == 2
    assert "--moveit-scene needs a spec file giving a URDF robot" in capsys.readouterr().err
    assert set(tmp_path.iterdir()) == before | {bad_request}  # no output written


def test_cli_summary_states_the_input_notes():
    from strongarm.cli.solve import summary

    class Res:
        success, message = False, "no feasible start"

    data = {"starts": {"tried": 1, "converged": 0, "succeeded": 0}, "wall_time_s": 0.1,
            "input_notes": ["r.yaml: start_state: locked joint f1 at 0.065 m lies outside "
                            "its URDF limits [0, 0.04] m: clamped to 0.04 m", "second"]}
    text = summary(Res(), data)
    assert "  input                r.yaml: start_state: locked joint f1" in text
    assert "\n                       second" in text
