"""MoveIt's YAML messages in: a planning scene as a :class:`Scene`, a motion-plan request as a
:class:`Task` (MotionBenchMaker's problems are such pairs).

* :func:`read_moveit_scene` reads a ``moveit_msgs/PlanningScene``: every collision object's
  box, cylinder and sphere primitives become obstacles at the composed pose
  ``object pose * primitive pose`` (a cylinder's ``dimensions`` are ``[height, radius]``, its
  axis along the primitive's z; a box's are its full edges), named after the object's ``id``
  (``id/1``, ``id/2``, ... when an object has several primitives); the allowed-collision
  matrix's true entries become ``Scene.allow`` pairs.
* :func:`read_moveit_request` reads a ``moveit_msgs/MotionPlanRequest``: the start state's and
  the first goal's joint positions, ordered as the robot's joints, at rest; the start state's
  other joints are the locked joints' positions (clamped to the URDF's limits).

Both take a file or the message already loaded as a mapping. Every error is an
:class:`~strongarm.errors.InputError` naming the file and the entry, for instance
``scene0001.yaml: collision_objects[3] 'side_cap' primitives[1]: a box needs 3 dimensions,
got 2`` (indices count from 0, as in the YAML lists). What the reader changed or left out
(ACM pairs naming links the robot does not have, a clamped finger) is said in ``notes``.
A file is read by :func:`strongarm.files.validate.load_yaml` (at most 20 MB, no YAML
alias, a malformed file one line with its line and column); every number must be a
finite float, lengths at most 1e6 m, joint positions at most 1e6 rad or m, a scene at
most 10,000 obstacles (:mod:`strongarm.defaults`).

These are functions of the files layer rather than ``Scene.from_moveit`` /
``Task.from_moveit`` class methods: ``Scene`` and ``Task`` live in ``model/``, which parses no
file format and may not import ``files/`` (not even lazily; ``tests/test_layers.py``), so a
class method there could take neither a path nor this module's conversion.

Coordinates are the robot's base frame (m, rad): MoveIt's planning frame is taken as the
robot's root link (MotionBenchMaker's Panda stands at the world origin); a frame transform
that is not the identity is refused rather than guessed.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..defaults import MAX_SCENE_OBJECTS
from ..errors import InputError
from ..model.scene.scene import Box, Cylinder, Scene, Sphere
from ..model.task import Task
from .messages import (
    WORLD_FRAMES,
    all_finite,
    as_list,
    check_identity_transform,
    field_number,
    joint_value,
    link_names,
    load_message,
    pose_of,
    root_link,
    rpy_of_matrix,
    urdf_model,
)
from .validate import brief

__all__ = ["MoveItRequest", "MoveItScene", "read_moveit_request", "read_moveit_scene"]

# moveit_msgs/SolidPrimitive type constants
_PRIMITIVE_TYPES = {1: "box", 2: "sphere", 3: "cylinder", 4: "cone"}
_DIMENSIONS = {"box": (3, "[x, y, z] (full edges, m)"), "cylinder": (2, "[height, radius] (m)"),
               "sphere": (1, "[radius] (m)")}


# ---------------------------------------------------------------------- the scene
@dataclass(frozen=True)
class MoveItScene:
    """A MoveIt planning scene read as a :class:`~strongarm.Scene`.

    Attributes
    ----------
    scene : Scene
        The obstacles (base frame, m, rad) and the allowed pairs; margin, floor and
        self-collision at the defaults of :class:`~strongarm.Scene`.
    notes : tuple of str
        What was dropped or ignored (ACM pairs naming unknown links, ...).
    source : str
        The file read, or ``"PlanningScene"`` for a mapping.
    """

    scene: Scene
    notes: tuple[str, ...] = ()
    source: str = "PlanningScene"


def read_moveit_scene(source, robot=None) -> MoveItScene:
    """Read a ``moveit_msgs/PlanningScene`` (YAML) as a scene of obstacles and allowed pairs.

    Parameters
    ----------
    source : str, Path or mapping
        The YAML file, or the message already loaded (``yaml.safe_load``).
    robot : URDFRobot, optional
        The arm: ACM pairs naming links it does not have are dropped (with a note), and an
        object's ``header.frame_id`` may name its root link. Without it every pair is kept.

    Returns
    -------
    MoveItScene
        ``.scene`` (a :class:`~strongarm.Scene`) and ``.notes``.

    Raises
    ------
    InputError
        Naming the file and the entry: a mesh, plane or cone, an unknown primitive type, a
        wrong number of dimensions, a zero or non-finite quaternion, lists of different
        lengths, NaN, an attached object, a frame transform that is not the identity.
    """
    msg, where = load_message(source, "PlanningScene")
    notes: list[str] = []
    world = msg.get("world") or {}
    if not isinstance(world, Mapping):
        raise InputError(f"{where}: world must be a mapping with collision_objects, got "
                         f"{brief(world)}")
    frames = set(WORLD_FRAMES)
    root = root_link(robot)
    if root is not None:
        frames.add(root)
    for i, t in enumerate(as_list(msg.get("fixed_frame_transforms"),
                                f"{where}: fixed_frame_transforms")):
        label = f"{where}: fixed_frame_transforms[{i}]"
        if not isinstance(t, Mapping):
            raise InputError(f"{label} must be a mapping, got {brief(t)}")
        check_identity_transform(t.get("transform"), label)
        if t.get("child_frame_id"):
            frames.add(str(t["child_frame_id"]))
    state = msg.get("robot_state") or {}
    if isinstance(state, Mapping) and as_list(state.get("attached_collision_objects"),
                                            f"{where}: robot_state attached_collision_objects"):
        raise InputError(f"{where}: robot_state attached_collision_objects: objects held by "
                         "the robot are not supported")
    octomap = world.get("octomap") or {}
    tree = octomap.get("octomap") if isinstance(octomap, Mapping) else None
    if isinstance(tree, Mapping) and tree.get("data"):
        raise InputError(f"{where}: world octomap: an octree of the world is not supported "
                         "(box, cylinder and sphere primitives only)")
    kinds: dict[str, list] = {"box": [], "cylinder": [], "sphere": []}
    by_id: dict[str, list[str]] = {}
    objects = as_list(world.get("collision_objects"), f"{where}: world collision_objects")
    prims = sum(len(o["primitives"]) for o in objects
                if isinstance(o, Mapping) and isinstance(o.get("primitives"), list))
    if max(len(objects), prims) > MAX_SCENE_OBJECTS:  # before any is built
        raise InputError(f"{where}: world collision_objects: {len(objects):,} objects with "
                         f"{prims:,} primitives; a scene may have at most "
                         f"{MAX_SCENE_OBJECTS:,} obstacles (strongarm.defaults)")
    for i, obj in enumerate(objects):
        made = _collision_object(obj, f"{where}: collision_objects[{i}]", frames, notes)
        oid = obj["id"]
        if oid in by_id:
            raise InputError(f"{where}: collision_objects[{i}]: id {brief(oid)} repeats an earlier "
                             "object's")
        by_id[oid] = [o.name for o in made]
        for o in made:
            kinds[type(o).__name__.lower()].append(o)
    allow = _allowed_pairs(msg.get("allowed_collision_matrix"), where, by_id,
                           link_names(robot), notes)
    try:
        scene = Scene(allow=allow, boxes=kinds["box"], cylinders=kinds["cylinder"],
                      spheres=kinds["sphere"])
    except InputError as err:
        raise InputError(f"{where}: {err}") from None
    all_finite(msg, where)
    return MoveItScene(scene, tuple(notes), where)


def _collision_object(obj, label: str, frames: set[str], notes: list[str]) -> list:
    """The obstacles of one ``moveit_msgs/CollisionObject``."""
    if not isinstance(obj, Mapping):
        raise InputError(f"{label} must be a mapping (a CollisionObject), got {brief(obj)}")
    oid = obj.get("id")
    if not isinstance(oid, str) or not oid:
        raise InputError(f"{label}: id must be a non-empty string, got {brief(oid)}")
    label = f"{label} {brief(oid)}"
    op = obj.get("operation", 0)
    if op not in (0, "0", "add", "ADD", b"\x00"):
        raise InputError(f"{label}: operation {brief(op)}: only ADD (0) is supported in a scene")
    header = obj.get("header")
    if header is not None and not isinstance(header, Mapping):
        raise InputError(f"{label}: header must be a mapping with frame_id, got {brief(header)}")
    frame = (header or {}).get("frame_id") or ""
    if str(frame) not in frames:
        raise InputError(f"{label}: header frame_id {brief(frame)} is unknown; strongarm places "
                         f"objects in the robot's base frame, known frames: {sorted(frames)}")
    for key, what in (("meshes", "meshes"), ("mesh_poses", "meshes"), ("planes", "planes"),
                      ("plane_poses", "planes")):
        if as_list(obj.get(key), f"{label} {key}"):
            hint = "; a horizontal floor is [scene] floor" if what == "planes" else ""
            raise InputError(f"{label}: {what} are not supported (box, cylinder and sphere "
                             f"primitives only){hint}")
    R0, p0 = pose_of(obj.get("pose"), f"{label} pose")
    prims = as_list(obj.get("primitives"), f"{label} primitives")
    poses = as_list(obj.get("primitive_poses"), f"{label} primitive_poses")
    if len(poses) != len(prims):
        raise InputError(f"{label}: {len(prims)} primitives but {len(poses)} primitive_poses "
                         "(one pose per primitive)")
    if not prims:
        notes.append(f"{label} has no primitives: nothing to avoid")
    out = []
    for k, (prim, pose) in enumerate(zip(prims, poses, strict=True)):
        plabel = f"{label} primitives[{k}]"
        name = oid if len(prims) == 1 else f"{oid}/{k + 1}"
        R1, p1 = pose_of(pose, f"{label} primitive_poses[{k}]")
        R, p = R0 @ R1, p0 + R0 @ p1
        out.append(_primitive(prim, plabel, name, R, p))
    return out


def _primitive(prim, label: str, name: str, R: np.ndarray, p: np.ndarray):
    """One ``shape_msgs/SolidPrimitive`` at (R, p) in the base frame."""
    if not isinstance(prim, Mapping):
        raise InputError(f"{label} must be a mapping with type and dimensions, got {brief(prim)}")
    t = prim.get("type")
    kind = _PRIMITIVE_TYPES.get(t) if isinstance(t, int) and not isinstance(t, bool) else \
        (t.lower() if isinstance(t, str) else None)
    if kind not in _DIMENSIONS:
        what = "a cone is not supported" if kind == "cone" else f"unknown primitive type {brief(t)}"
        raise InputError(f"{label}: {what}; box, cylinder or sphere")
    dims = prim.get("dimensions")
    if not isinstance(dims, list | tuple):
        raise InputError(f"{label}: dimensions must be a list of numbers, got {brief(dims)}")
    n, meaning = _DIMENSIONS[kind]
    if len(dims) != n:
        raise InputError(f"{label}: a {kind} needs {n} dimension{'s' if n > 1 else ''} "
                         f"{meaning}, got {len(dims)}")
    d = [field_number(a, f"{label} dimensions[{j}]") for j, a in enumerate(dims)]
    center = tuple(float(a) for a in p)
    rpy = rpy_of_matrix(R)
    try:
        if kind == "box":
            return Box(center, d, rpy, name=name)
        if kind == "cylinder":
            return Cylinder(center, radius=d[1], length=d[0], rpy=rpy, name=name)
        return Sphere(center, d[0], name=name)
    except InputError as err:
        raise InputError(f"{label}: {err}") from None


def _allowed_pairs(acm, where: str, by_id: dict[str, list[str]], links: set[str] | None,
                   notes: list[str]) -> list[tuple[str, str]]:
    """The true entries of a ``moveit_msgs/AllowedCollisionMatrix`` as pairs of body names."""
    if acm is None:
        return []
    label = f"{where}: allowed_collision_matrix"
    if not isinstance(acm, Mapping):
        raise InputError(f"{label} must be a mapping with entry_names and entry_values")
    names = as_list(acm.get("entry_names"), f"{label} entry_names")
    values = as_list(acm.get("entry_values"), f"{label} entry_values")
    for k, n in enumerate(names):
        if not isinstance(n, str) or not n:
            raise InputError(f"{label} entry_names[{k}] must be a name, got {brief(n)}")
    if len(set(names)) != len(names):
        dup = sorted(n for n, c in Counter(names).items() if c > 1)
        raise InputError(f"{label} entry_names: {brief(dup)} repeat")
    if len(values) != len(names):
        raise InputError(f"{label}: {len(names)} entry_names but {len(values)} rows of "
                         "entry_values")
    rows = []
    for i, row in enumerate(values):
        if isinstance(row, Mapping):  # the ROS message form {enabled: [...]}
            row = row.get("enabled")
        if not isinstance(row, list) or len(row) != len(names):
            got = len(row) if isinstance(row, list) else repr(row)
            raise InputError(f"{label} entry_values[{i}] ({names[i]!r}) needs {len(names)} "
                             f"true/false values, got {got}")
        for j, v in enumerate(row):
            if not isinstance(v, bool) and v not in (0, 1):
                raise InputError(f"{label} entry_values[{i}][{j}] must be true or false, got "
                                 f"{brief(v)}")
        rows.append([bool(v) for v in row])
    defaults = as_list(acm.get("default_entry_values"), f"{label} default_entry_values")
    if any(bool(v) for v in defaults):
        notes.append(f"{label}: default_entry_values ignored (those bodies are checked "
                     "against everything)")
    pairs, unknown, asymmetric, dropped = [], set(), 0, 0
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if rows[i][j] != rows[j][i]:
                asymmetric += 1
            if not (rows[i][j] and rows[j][i]):
                continue
            a, b = names[i], names[j]
            missing = [n for n in (a, b) if n not in by_id and links is not None
                       and n not in links]
            if missing:
                unknown |= set(missing)
                dropped += 1
                continue
            for x in by_id.get(a, [a]):
                for y in by_id.get(b, [b]):
                    pairs.append((x, y))
    if asymmetric:
        notes.append(f"{label}: {asymmetric} pair(s) true one way only are checked")
    if dropped:
        notes.append(f"{label}: {dropped} allowed pair(s) dropped: they name links the robot "
                     f"does not have ({', '.join(sorted(unknown))})")
    if links is None and pairs:
        notes.append(f"{label}: link names not checked (no robot given)")
    return pairs


# ---------------------------------------------------------------------- the request
@dataclass(frozen=True)
class MoveItRequest:
    """A MoveIt motion-plan request read as a :class:`~strongarm.Task`.

    Attributes
    ----------
    task : Task
        Start and goal postures (rad or m) in the order of the robot's ``joint_names``, at
        rest (zero velocities).
    fixed : dict of str to float
        The start state's positions (rad or m) of the robot's locked joints (the URDF's
        joints that are not actuated, e.g. a gripper's fingers), clamped to the URDF's
        position limits.
    notes : tuple of str
        What was clamped, replaced or ignored.
    source : str
        The file read, or ``"MotionPlanRequest"`` for a mapping.
    """

    task: Task
    fixed: dict[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    source: str = "MotionPlanRequest"

    def apply(self, robot):
        """The robot with its locked joints at the request's positions.

        Parameters
        ----------
        robot : URDFRobot
            The arm the request was read for; its other locked positions are kept.

        Returns
        -------
        URDFRobot
            ``robot`` itself when nothing changes, else a new robot with the same URDF,
            joints, payload, gravity and name.
        """
        if not self.fixed:
            return robot
        merged = {**dict(getattr(robot, "fixed_positions", {}) or {}), **self.fixed}
        if merged == dict(getattr(robot, "fixed_positions", {}) or {}):
            return robot
        return type(robot)(robot.urdf_path, joints=list(robot.joint_names),
                           fixed_positions=merged, payload=robot.payload,
                           gravity=[float(g) for g in robot.gravity], name=robot.name)


def read_moveit_request(source, robot, name: str | None = None) -> MoveItRequest:
    """Read a ``moveit_msgs/MotionPlanRequest`` (YAML) as a point-to-point task.

    Parameters
    ----------
    source : str, Path or mapping
        The YAML file, or the message already loaded (``yaml.safe_load``).
    robot : RobotModel
        The arm (a :class:`~strongarm.URDFRobot` for locked joints): the start state and the
        first goal's joint constraints must give every one of its ``joint_names``; the start
        state's other joints of its URDF are its locked joints (see
        :meth:`MoveItRequest.apply`).
    name : str, optional
        The task's name; default the file's stem (``request0001``), or ``"moveit"``.

    Returns
    -------
    MoveItRequest
        ``.task``, ``.fixed`` (locked joints' positions) and ``.notes``.

    Raises
    ------
    InputError
        Naming the file and the entry: a joint of the robot missing from the start state or
        the goal, a goal joint the robot does not actuate, lists of different lengths,
        repeated names, NaN, a goal with position or orientation constraints.
    """
    msg, where = load_message(source, "MotionPlanRequest")
    if name is None:
        name = Path(where).stem if not isinstance(source, Mapping) else "moveit"
    notes: list[str] = []
    start = _joint_state(msg.get("start_state"), f"{where}: start_state", notes)
    goal = _goal(msg.get("goal_constraints"), f"{where}: goal_constraints", notes)
    joints = list(robot.joint_names)
    model = urdf_model(robot)
    urdf_joints = set(model.names[1:]) if model is not None else set()
    missing = [j for j in joints if j not in start]
    if missing:
        raise InputError(f"{where}: start_state joint_state has no position for {missing} "
                         f"(the robot's joints are {joints})")
    missing = [j for j in joints if j not in goal]
    if missing:
        raise InputError(f"{where}: goal_constraints[0] joint_constraints give no position for "
                         f"{missing} (the robot's joints are {joints})")
    fixed, ignored = {}, []
    for j, value in start.items():
        if j in joints:
            continue
        if j not in urdf_joints:
            ignored.append(j)
            continue
        fixed[j], unit = _locked(model, j, value, f"{where}: start_state", notes)
        old = (getattr(robot, "fixed_positions", None) or {}).get(j)
        if old is not None and float(old) != fixed[j]:
            notes.append(f"{where}: start_state: locked joint {j} at {fixed[j]:g} {unit} "
                         f"replaces the robot's fixed position {float(old):g} {unit}")
    if ignored:
        notes.append(f"{where}: start_state joints not in the robot's URDF ignored: {ignored}")
    for j, value in goal.items():
        if j in joints:
            continue
        if j in fixed and abs(value - start[j]) <= 1e-9:
            continue  # a locked joint asked to stay where it starts
        what = (f"is locked in the robot (not one of its joints {joints}) and its goal "
                f"{value:g} differs from its start {start[j]:g}" if j in start and
                j in urdf_joints else f"is not one of the robot's joints {joints}")
        raise InputError(f"{where}: goal_constraints[0] joint {brief(j)} {what}")
    task = Task(start_position=[start[j] for j in joints], end_position=[goal[j] for j in joints],
                name=name)
    all_finite(msg, where)
    for key, kind in (("max_velocity_scaling_factor", "max_velocity"),
                      ("max_acceleration_scaling_factor", "max_acceleration")):
        f = msg.get(key)
        # MoveIt reads 0 (or anything outside (0, 1)) as 1: only a real scaling is said
        if isinstance(f, int | float) and 0 < f < 1:
            notes.append(f"{where}: {key} {f:g} not applied: strongarm plans to the spec's "
                         f"limits (scale [limits] {kind} to slow the plan)")
    return MoveItRequest(task, fixed, tuple(notes), where)


def _joint_state(state, label: str, notes: list[str]) -> dict[str, float]:
    """``start_state.joint_state`` as {name: position}."""
    if not isinstance(state, Mapping):
        raise InputError(f"{label} is missing (a RobotState with joint_state)")
    _multi_dof_is_identity(state.get("multi_dof_joint_state"), f"{label} multi_dof_joint_state")
    js = state.get("joint_state")
    if not isinstance(js, Mapping):
        raise InputError(f"{label} joint_state is missing (lists name and position)")
    label = f"{label} joint_state"
    names = as_list(js.get("name"), f"{label} name")
    positions = as_list(js.get("position"), f"{label} position")
    if len(names) != len(positions):
        raise InputError(f"{label}: {len(names)} names but {len(positions)} positions")
    for k, n in enumerate(names):
        if not isinstance(n, str) or not n:
            raise InputError(f"{label} name[{k}] must be a joint name, got {brief(n)}")
    dup = sorted(n for n, c in Counter(names).items() if c > 1)  # linear: a long list
    if dup:
        raise InputError(f"{label} name: {brief(dup)} repeat")
    out = {n: joint_value(v, f"{label} position[{k}] ({n})")
           for k, (n, v) in enumerate(zip(names, positions, strict=True))}
    vel = as_list(js.get("velocity"), f"{label} velocity")
    if vel and any(field_number(v, f"{label} velocity[{k}]") != 0 for k, v in enumerate(vel)):
        notes.append(f"{label} velocity ignored: the task starts at rest")
    return out


def _multi_dof_is_identity(m, label: str) -> None:
    """The virtual joint that places the robot in the world must leave it at the origin."""
    if m is None:
        return
    if not isinstance(m, Mapping):
        raise InputError(f"{label} must be a mapping, got {brief(m)}")
    names = as_list(m.get("joint_names"), f"{label} joint_names")
    for k, t in enumerate(as_list(m.get("transforms"), f"{label} transforms")):
        j = f" ({names[k]})" if k < len(names) else ""
        check_identity_transform(t, f"{label} transforms[{k}]{j}")


def _goal(goals, label: str, notes: list[str]) -> dict[str, float]:
    """``goal_constraints[0].joint_constraints`` as {name: position}."""
    goals = as_list(goals, label)
    if not goals:
        raise InputError(f"{label} is missing or empty (a goal of joint constraints)")
    if len(goals) > 1:
        notes.append(f"{label}: {len(goals)} alternative goals, the first used")
    g = goals[0]
    label = f"{label}[0]"
    if not isinstance(g, Mapping):
        raise InputError(f"{label} must be a mapping (Constraints), got {brief(g)}")
    for key in ("position_constraints", "orientation_constraints", "visibility_constraints"):
        if as_list(g.get(key), f"{label} {key}"):
            raise InputError(f"{label}: {key} are not supported (joint goals only)")
    cons = as_list(g.get("joint_constraints"), f"{label} joint_constraints")
    if not cons:
        raise InputError(f"{label} has no joint_constraints (joint goals only)")
    out: dict[str, float] = {}
    for k, c in enumerate(cons):
        clabel = f"{label} joint_constraints[{k}]"
        if not isinstance(c, Mapping) or "joint_name" not in c or "position" not in c:
            raise InputError(f"{clabel} needs joint_name and position, got {brief(c)}")
        j = c["joint_name"]
        if not isinstance(j, str) or not j:
            raise InputError(f"{clabel} joint_name must be a name, got {brief(j)}")
        if j in out:
            raise InputError(f"{clabel}: joint {brief(j)} has an earlier constraint")
        out[j] = joint_value(c["position"], f"{clabel} ({j}) position")
    return out


def _locked(model, joint: str, value: float, label: str, notes: list[str]
            ) -> tuple[float, str]:
    """A locked joint's position, clamped to its URDF position limits (with a note), and
    its unit."""
    jm = model.joints[model.getJointId(joint)]
    unit = "m" if jm.shortname().startswith("JointModelP") else "rad"  # PX.., PrismaticUnal..
    if jm.nq != 1:  # continuous (cos, sin): no limits
        return value, unit
    lo = float(model.lowerPositionLimit[jm.idx_q])
    hi = float(model.upperPositionLimit[jm.idx_q])
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi and max(abs(lo), abs(hi))
            < 1e300):
        return value, unit
    clamped = min(max(value, lo), hi)
    if clamped != value:
        notes.append(f"{label}: locked joint {joint} at {value:g} {unit} lies outside its URDF "
                     f"limits [{lo:g}, {hi:g}] {unit}: clamped to {clamped:g} {unit}")
    return clamped, unit
