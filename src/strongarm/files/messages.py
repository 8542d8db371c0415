"""ROS messages as MoveIt's YAML files hold them: numbers, poses and quaternions read with
messages that name the field, the file loaded within the readers' bounds, and the robot's
link names a message may refer to. :mod:`strongarm.files.moveit` reads the scene and the
request with these."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..defaults import MAX_JOINT_STATE, MAX_LENGTH_M, MAX_SCENE_OBJECTS
from ..errors import InputError
from .validate import brief, check_numbers, load_yaml, number, yaml_entry

WORLD_FRAMES = {"", "world", "/world"}


IDENTITY_TOL = 1e-9


# ---------------------------------------------------------------------- rotations
def quaternion_matrix(q: Sequence[float], label: str = "orientation") -> np.ndarray:
    """The rotation matrix of a quaternion ``(x, y, z, w)`` (ROS order), normalised first.

    Parameters
    ----------
    q : sequence of 4 float
        ``x, y, z, w``; any non-zero length (it is normalised).
    label : str
        Names the quaternion in error messages.

    Returns
    -------
    ndarray (3, 3)

    Raises
    ------
    InputError
        For a zero or non-finite quaternion.
    """
    from ..model.pose import quaternion_matrix as unit_quaternion_matrix

    x, y, z, w = (float(a) for a in q)
    if not all(math.isfinite(a) for a in (x, y, z, w)):
        raise InputError(f"{label}: quaternion must be finite, got {[x, y, z, w]}")
    # hypot scales before squaring: [1e200, 0, 0, 1e200] is 90 degrees about x, not an
    # overflow to no rotation at all; below 1e-12 (or subnormal) there is no direction
    big = max(abs(x), abs(y), abs(z), abs(w))
    if not (big > 0 and big * math.hypot(x / big, y / big, z / big, w / big) > 1e-12):
        raise InputError(f"{label}: quaternion [x, y, z, w] = {[x, y, z, w]} has zero length "
                         "and is no rotation")
    return unit_quaternion_matrix([x, y, z, w])


def rpy_of_matrix(R) -> tuple[float, float, float]:
    """Roll, pitch, yaw (rad) of a rotation matrix, URDF convention ``R = Rz(y) Ry(p) Rx(r)``
    (the inverse of :func:`strongarm.model.scene.primitives.rpy_matrix`).

    Parameters
    ----------
    R : array_like (3, 3)
        A rotation matrix.

    Returns
    -------
    tuple of 3 float
        ``(roll, pitch, yaw)``, pitch in [-pi/2, pi/2]; at pitch = +-pi/2 (gimbal lock) the
        roll is 0 and the yaw carries the remaining turn.
    """
    R = np.asarray(R, float)
    cp = math.hypot(R[0, 0], R[1, 0])
    pitch = math.atan2(-R[2, 0], cp)
    if cp > 1e-9:
        return (math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0]))
    return (0.0, pitch, math.atan2(-R[0, 1], R[1, 1]))


# ---------------------------------------------------------------------- values
def field_number(v, label: str, bound: float | None = None, unit: str = "m") -> float:
    """A finite number; PyYAML reads ``1e-05`` (no dot) as a string, so such strings count."""
    return number(v, label, strings=True, bound=bound, unit=unit if bound else "")


def joint_value(v, label: str) -> float:
    """A joint's position (rad or m), within what a task may have."""
    return field_number(v, label, MAX_JOINT_STATE, "rad or m")


def field_numbers(v, label: str, n: int | None = None, keys: str = "xyzw",
             bound: float | None = None) -> list[float]:
    """A list of numbers, or a ROS mapping ``{x: .., y: .., z: .., w: ..}`` of ``n`` keys."""
    if isinstance(v, Mapping) and n is not None:
        want = keys[:n]
        if set(v) != set(want):
            raise InputError(f"{label} must have keys {list(want)}, got {sorted(v)}")
        v = [v[k] for k in want]
    if not isinstance(v, list | tuple):
        raise InputError(f"{label} must be a list of numbers, got {brief(v)}")
    if n is not None and len(v) != n:
        raise InputError(f"{label} needs {n} numbers, got {len(v)}")
    return [field_number(a, f"{label}[{k}]", bound) for k, a in enumerate(v)]


def pose_of(d, label: str) -> tuple[np.ndarray, np.ndarray]:
    """``{position, orientation}`` -> (R, p); an absent pose (or part of one) is the identity."""
    if d is None:
        return np.eye(3), np.zeros(3)
    if not isinstance(d, Mapping):
        raise InputError(f"{label} must be a mapping with position and orientation, got {brief(d)}")
    bad = set(d) - {"position", "orientation"}
    if bad:
        raise InputError(f"{label}: unknown key(s) {sorted(bad)}; a pose has position and "
                         "orientation")
    p = np.array(field_numbers(d.get("position", [0, 0, 0]), f"{label} position", 3,
                          bound=MAX_LENGTH_M))
    q = field_numbers(d.get("orientation", [0, 0, 0, 1]), f"{label} orientation", 4)
    return quaternion_matrix(q, f"{label} orientation"), p


def check_identity_transform(d, label: str) -> None:
    """A ``geometry_msgs/Transform`` that must be the identity."""
    if d is None:
        return
    if not isinstance(d, Mapping):
        raise InputError(f"{label} must be a mapping with translation and rotation, got {brief(d)}")
    t = field_numbers(d.get("translation", [0, 0, 0]), f"{label} translation", 3,
                      bound=MAX_LENGTH_M)
    R = quaternion_matrix(field_numbers(d.get("rotation", [0, 0, 0, 1]), f"{label} rotation", 4),
                          f"{label} rotation")
    if max(map(abs, t)) > IDENTITY_TOL or np.abs(R - np.eye(3)).max() > IDENTITY_TOL:
        raise InputError(f"{label}: only the identity is supported (strongarm places every "
                         f"object in the robot's base frame), got translation {t} m")


def as_list(v, label: str) -> list:
    if v is None:
        return []
    if not isinstance(v, list):
        raise InputError(f"{label} must be a list, got {brief(v)}")
    return v


def load_message(source, kind: str) -> tuple[Mapping, str]:
    """The message (a mapping) and the label its errors start with; a file is read by
    :func:`strongarm.files.validate.load_yaml` (bounded, no alias, one-line errors), and
    every number of either must be representable as a float."""
    if isinstance(source, Mapping):
        check_numbers(source, kind, yaml_entry, finite=False)
        return source, kind
    if not isinstance(source, str | Path):
        raise InputError(f"a {kind} must be a YAML file (path) or a mapping, got "
                         f"{type(source).__name__}")
    label = str(source)
    objects = ((("world", "collision_objects"), MAX_SCENE_OBJECTS, "objects")
               if kind == "PlanningScene" else None)
    data = load_yaml(source, label, f"{kind} file", objects)
    if not isinstance(data, Mapping):
        raise InputError(f"{label}: expected a {kind} (a YAML mapping), got "
                         f"{type(data).__name__}")
    check_numbers(data, label, yaml_entry, finite=False)
    return data, label


def all_finite(msg: Mapping, where: str) -> None:
    """After the reader's own checks (which name each quantity in its terms), the numbers
    it does not use must be finite too: a NaN anywhere is a damaged file."""
    check_numbers(msg, where, yaml_entry, max_nodes=None)


# ---------------------------------------------------------------------- robots
def urdf_model(robot):
    """The full (unreduced) Pinocchio model of a URDF robot, or None."""
    if robot is None or not hasattr(robot, "urdf_path"):
        return None
    import pinocchio as pin

    return pin.buildModelFromUrdf(str(robot.urdf_path))


def link_names(robot) -> set[str] | None:
    """The robot's link names (None: no robot to check against)."""
    model = urdf_model(robot)
    if model is None:
        return None
    import pinocchio as pin

    return {f.name for f in model.frames if f.type == pin.FrameType.BODY}


def root_link(robot) -> str | None:
    model = urdf_model(robot)
    if model is None:
        return None
    import pinocchio as pin

    return next((f.name for f in model.frames if f.type == pin.FrameType.BODY), None)
