"""Tool poses, straight lines of the tool and via points: a task as a shop floor states it.

* :class:`Pose`: where a frame of the arm (``tool0``, ``panda_hand_tcp``) must be, in the
  base frame (m); its orientation as roll, pitch, yaw (rad, the URDF convention
  ``R = Rz(y) Ry(p) Rx(r)``, as the scene's) or as a unit quaternion ``[x, y, z, w]``.
* :class:`Line`: a straight move of the tool at the start (a *retreat*: it leaves the
  fixture) or at the end (an *approach*: it is set down), ``distance`` metres along
  ``direction`` (the way the tool travels, base frame), within ``tolerance`` m of the
  line and ``angle_tolerance`` rad of the pose's orientation.
* :class:`Via`: a posture (rad) or a pose the motion must pass through.

These are plain values; :mod:`strongarm.model.posetask` turns poses into postures,
:mod:`strongarm.nlp.constraints.geometric` holds the NLP to lines and vias and
:mod:`strongarm.certify.geometric` checks them with Pinocchio's forward kinematics.
"""

from __future__ import annotations

import math
import reprlib
import sys
from dataclasses import dataclass, field

import numpy as np

from ..defaults import MAX_LENGTH_M
from ..errors import InputError
from .scene.primitives import rpy_matrix

FLOAT_MAX = sys.float_info.max

POSE_TOL = 1e-6  # m and rad: what "the pose is met" means
DIRECTION_TOL = 1e-6  # how far from 1 a line's direction's norm may be
QUATERNION_TOL = 1e-3  # how far from 1 a quaternion's norm may be (it is then normalised)


def _vector3(value, label: str, bound: float | None = None) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an integer like 10**400
        raise ValueError(f"{label} must be 3 numbers, got {_show(value)}") from None
    if isinstance(value, str | bool) or arr.shape != (3,):
        raise ValueError(f"{label} must be 3 numbers, got {_show(value)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{label} must be finite, got {arr.tolist()}")
    if bound is not None and np.max(np.abs(arr)) > bound:
        raise ValueError(f"{label} {arr.tolist()} m is beyond the {bound:g} m an input may "
                         "have (strongarm.defaults.MAX_LENGTH_M)")
    return arr


def _norm(v: np.ndarray) -> float:
    """Euclidean norm, scaled first: components of 1e300 give 1.4e300, not an overflow."""
    big = float(np.max(np.abs(v))) if v.size else 0.0
    return big * math.hypot(*(v / big)) if big > 0 else 0.0


def _show(v) -> str:
    """A value for a message, shortened."""
    try:
        return reprlib.repr(v)
    except ValueError:  # an integer of more than 4300 digits
        return f"a {type(v).__name__}"


def quaternion_matrix(quaternion) -> np.ndarray:
    """Rotation matrix of a unit quaternion ``[x, y, z, w]`` (normalised first).

    Parameters
    ----------
    quaternion : sequence of 4 float
        ``[x, y, z, w]``, norm within :data:`QUATERNION_TOL` of 1.

    Returns
    -------
    ndarray (3, 3)
    """
    q = np.asarray(quaternion, float).ravel()
    big = float(np.max(np.abs(q))) if q.size else 0.0
    if q.size != 4 or not (math.isfinite(big) and big > 0):
        raise ValueError(f"quaternion [x, y, z, w] must be 4 finite numbers, not all zero, "
                         f"got {q.tolist()}")
    # divided by its largest component before squaring: components of 1e200 normalise
    # instead of overflowing to inf (which turned the rotation silently into none)
    q = q / big
    x, y, z, w = q / math.hypot(*q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """The angle (rad) of the rotation taking ``Ra`` to ``Rb``, accurate near 0 (from the
    skew part, not the trace's arccos, whose slope is infinite there)."""
    D = np.asarray(Ra).T @ np.asarray(Rb)
    s = 0.5 * np.linalg.norm([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
    c = 0.5 * (np.trace(D) - 1.0)
    return float(np.arctan2(s, c))


@dataclass(frozen=True, eq=False)  # arrays inside: compared by to_dict()
class Pose:
    """A pose of one frame of the arm in its base frame.

    Parameters
    ----------
    frame : str
        A frame of the robot's URDF (a link or joint name), e.g. ``"tool0"``.
    position : sequence of 3 float
        Origin of the frame (m, base frame).
    rpy : sequence of 3 float, optional
        Roll, pitch, yaw (rad): ``R = Rz(y) Ry(p) Rx(r)``, the URDF convention.
    quaternion : sequence of 4 float, optional
        ``[x, y, z, w]`` instead of ``rpy`` (normalised; its norm must be within 1e-3
        of 1).

    Attributes
    ----------
    rotation : ndarray (3, 3)
        The frame's axes in the base frame.
    """

    frame: str
    position: np.ndarray
    rpy: np.ndarray | None = None
    quaternion: np.ndarray | None = None
    rotation: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        set_ = object.__setattr__
        if not isinstance(self.frame, str) or not self.frame:
            raise ValueError(f"pose frame must be a frame name (str), got {self.frame!r}")
        set_(self, "position", _vector3(self.position, f"pose of {self.frame!r}: position",
                                        MAX_LENGTH_M))
        if (self.rpy is None) == (self.quaternion is None):
            raise ValueError(f"pose of {self.frame!r}: give its orientation as rpy (rad) or "
                             "as quaternion [x, y, z, w], exactly one of the two")
        if self.rpy is not None:
            rpy = _vector3(self.rpy, f"pose of {self.frame!r}: rpy")
            set_(self, "rpy", rpy)
            set_(self, "rotation", rpy_matrix(rpy))
        else:
            try:
                qn = np.asarray(self.quaternion, dtype=float)
            except (TypeError, ValueError, OverflowError):
                qn = np.zeros(0)
            if qn.shape != (4,) or not np.all(np.isfinite(qn)):
                raise ValueError(f"pose of {self.frame!r}: quaternion must be 4 finite numbers "
                                 f"[x, y, z, w], got {self.quaternion!r}")
            norm = _norm(qn)
            if abs(norm - 1.0) > QUATERNION_TOL:
                raise ValueError(f"pose of {self.frame!r}: quaternion must have norm 1 (within "
                                 f"{QUATERNION_TOL:g}), got norm {norm:.6g}")
            set_(self, "quaternion", qn / norm)
            set_(self, "rotation", quaternion_matrix(qn))

    @classmethod
    def from_dict(cls, d, where: str = "pose") -> Pose:
        """A pose from ``{frame, position, rpy}`` or ``{frame, position, quaternion}``.

        Parameters
        ----------
        d : dict
            The table (a spec's ``start_pose``, say).
        where : str
            Its name in error messages.

        Returns
        -------
        Pose
        """
        if isinstance(d, Pose):
            return d
        if not isinstance(d, dict):
            raise ValueError(f"{where} must be a table {{ frame, position, rpy or quaternion "
                             f"}}, got {d!r}")
        unknown = set(d) - {"frame", "position", "rpy", "quaternion"}
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: frame, "
                             "position (m), rpy (rad) or quaternion [x, y, z, w]")
        for key in ("frame", "position"):
            if key not in d:
                raise ValueError(f"{where}: {key} is required")
        try:
            return cls(d["frame"], d["position"], d.get("rpy"), d.get("quaternion"))
        except ValueError as err:
            raise ValueError(f"{where}: {err}") from None

    def to_dict(self) -> dict:
        """JSON-ready form (as given: rpy or quaternion).

        Returns
        -------
        dict
        """
        d = {"frame": self.frame, "position": self.position.tolist()}
        if self.rpy is not None:
            d["rpy"] = self.rpy.tolist()
        else:
            d["quaternion"] = self.quaternion.tolist()
        return d

    def error(self, rotation: np.ndarray, position: np.ndarray) -> tuple[float, float]:
        """How far a placement of the frame is from this pose: (m, rad).

        Parameters
        ----------
        rotation : ndarray (3, 3)
            The frame's axes in the base frame.
        position : ndarray (3,)
            Its origin (m).

        Returns
        -------
        float, float
            Distance of the origins (m) and angle of the relative rotation (rad).
        """
        return (float(np.linalg.norm(np.asarray(position) - self.position)),
                rotation_angle(self.rotation, rotation))

    def label(self) -> str:
        """A short text naming the pose in messages."""
        p = ", ".join(f"{v:.4g}" for v in self.position)
        return f"{self.frame} at [{p}] m"


@dataclass(frozen=True, eq=False)  # arrays inside: compared by to_dict()
class Line:
    """A straight move of the tool frame: a retreat after the start, an approach before
    the end.

    Parameters
    ----------
    direction : sequence of 3 float
        The way the tool travels, base frame: a unit vector (its norm within 1e-6 of 1).
    distance : float
        How far it travels along the line (m), > 0.
    tolerance : float
        How far (m, > 0) the frame's origin may leave the line; default 1 mm.
    angle_tolerance : float
        How far (rad, > 0) its orientation may turn from the end pose's; default 0.0175.
    """

    direction: np.ndarray
    distance: float
    tolerance: float = 1e-3
    angle_tolerance: float = 0.0175

    def __post_init__(self):
        d = _vector3(self.direction, "line direction")
        norm = _norm(d)
        if abs(norm - 1.0) > DIRECTION_TOL:
            raise ValueError(f"line direction must be a unit vector (norm 1 within "
                             f"{DIRECTION_TOL:g}), got {d.tolist()} of norm {norm:.6g}")
        object.__setattr__(self, "direction", d / norm)
        for label, unit in (("distance", "m"), ("tolerance", "m"), ("angle_tolerance", "rad")):
            v = getattr(self, label)
            if isinstance(v, bool) or not isinstance(v, int | float | np.floating
                                                     | np.integer) \
                    or not abs(v) <= FLOAT_MAX or not np.isfinite(v) or v <= 0:
                raise ValueError(f"line {label} must be a finite number > 0 {unit}, got "
                                 f"{_show(v)}")
            if unit == "m" and v > MAX_LENGTH_M:
                raise ValueError(f"line {label} {v:g} m is beyond the {MAX_LENGTH_M:g} m an "
                                 "input may have (strongarm.defaults.MAX_LENGTH_M)")
            object.__setattr__(self, label, float(v))
        if self.distance < self.tolerance:  # every posture meets it: neither a line nor met
            raise ValueError(f"line distance {self.distance:g} m is shorter than its "
                             f"tolerance {self.tolerance:g} m: leave the line out, or make it "
                             "longer")

    @classmethod
    def from_dict(cls, d, where: str = "line") -> Line:
        """A line from ``{direction, distance, tolerance?, angle_tolerance?}``.

        Parameters
        ----------
        d : dict
            The table (a spec's ``retreat`` or ``approach``).
        where : str
            Its name in error messages.

        Returns
        -------
        Line
        """
        if isinstance(d, Line):
            return d
        if not isinstance(d, dict):
            raise ValueError(f"{where} must be a table {{ direction, distance }}, got {d!r}")
        allowed = {"direction", "distance", "tolerance", "angle_tolerance"}
        unknown = set(d) - allowed
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: direction "
                             "(unit, base frame), distance (m), tolerance (m), "
                             "angle_tolerance (rad)")
        for key in ("direction", "distance"):
            if key not in d:
                raise ValueError(f"{where}: {key} is required")
        try:
            return cls(**d)
        except (ValueError, TypeError) as err:
            raise ValueError(f"{where}: {err}") from None

    def to_dict(self) -> dict:
        """JSON-ready form.

        Returns
        -------
        dict
        """
        return {"direction": self.direction.tolist(), "distance": self.distance,
                "tolerance": self.tolerance, "angle_tolerance": self.angle_tolerance}


@dataclass(frozen=True, eq=False)  # arrays inside: compared by to_dict()
class Via:
    """A point the motion passes through, at a time the optimiser chooses: a posture or
    a pose.

    Parameters
    ----------
    position : sequence of float, optional
        Joint positions (rad), one per joint.
    pose : Pose, optional
        A pose instead, turned into a posture by inverse kinematics before the solve
        (:mod:`strongarm.model.posetask`); with both, ``position`` is that posture and the
        pose is what the verification checks.
    """

    position: np.ndarray | None = None
    pose: Pose | None = None

    def __post_init__(self):
        if self.position is None and self.pose is None:
            raise ValueError("a via point needs a posture (position, rad) or a pose")
        if self.position is not None:  # its length is checked by the task (one per joint)
            try:
                q = np.atleast_1d(np.asarray(self.position, dtype=float))
            except (TypeError, ValueError, OverflowError):
                raise ValueError(f"via position must be numbers (rad, one per joint), got "
                                 f"{self.position!r}") from None
            if q.ndim != 1 or not np.all(np.isfinite(q)):
                raise ValueError(f"via position must be a finite vector (rad, one per joint), "
                                 f"got {self.position!r}")
            object.__setattr__(self, "position", q)
        if self.pose is not None:
            object.__setattr__(self, "pose", Pose.from_dict(self.pose, "via pose"))

    @classmethod
    def from_dict(cls, d, where: str = "via") -> Via:
        """A via point from ``{position = [...]}`` or ``{pose = {...}}`` (or a pose's keys).

        Parameters
        ----------
        d : dict
            The table (one ``[[task.via]]``).
        where : str
            Its name in error messages.

        Returns
        -------
        Via
        """
        if isinstance(d, Via):
            return d
        if not isinstance(d, dict):
            raise ValueError(f"{where} must be a table (position = [...] rad, or pose = "
                             f"{{...}}), got {d!r}")
        unknown = set(d) - {"position", "pose"}
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: position "
                             "(rad, one per joint) or pose { frame, position, rpy }")
        try:
            pose = None if d.get("pose") is None else Pose.from_dict(d["pose"], f"{where} pose")
            return cls(d.get("position"), pose)
        except ValueError as err:
            msg = str(err)
            raise ValueError(msg if msg.startswith(where) else f"{where}: {msg}") from None

    def to_dict(self) -> dict:
        """JSON-ready form.

        Returns
        -------
        dict
        """
        d = {} if self.position is None else {"position": self.position.tolist()}
        return d | ({} if self.pose is None else {"pose": self.pose.to_dict()})


# ---------------------------------------------------------------------- against a robot
def check_reach(kin, position, what: str, robot: str = "the arm") -> None:
    """``InputError`` naming ``what`` when ``position`` (m, base frame) lies outside the
    ball the frame's origin never leaves (:meth:`FrameKinematics.workspace`): a cheap
    proof that no posture reaches it.

    Parameters
    ----------
    kin : FrameKinematics
        The frame.
    position : sequence of 3 float
        The point (m).
    what : str
        Names the point in the message.
    robot : str
        Names the robot in the message.
    """
    centre, radius, joint = kin.workspace()
    position = np.asarray(position, float)
    dist = float(np.linalg.norm(position - centre))
    if dist > radius * (1 + 1e-9):
        p = ", ".join(f"{v:.4g}" for v in position)
        c = ", ".join(f"{v:.4g}" for v in centre)
        raise InputError(f"{what} at [{p}] m is out of reach of {robot!r}: it lies {dist:.4g} m "
                         f"from {joint} (at [{c}] m), and the links take {kin.frame} at most "
                         f"{radius:.4g} m from there")


def check_via(kin, via: Via, label: str) -> None:
    """``InputError`` when a via's posture does not put its frame at its own pose (within
    :data:`POSE_TOL`): the verification would fail it after the whole solve.

    Parameters
    ----------
    kin : FrameKinematics
        The via pose's frame.
    via : Via
        With both ``position`` and ``pose``.
    label : str
        Names the via in the message.
    """
    dp, da = via.pose.error(*kin.placement(via.position))
    if max(dp, da) > POSE_TOL:
        raise InputError(f"{label}: its posture does not meet its own pose "
                         f"{via.pose.label()}: forward kinematics puts {via.pose.frame} "
                         f"{dp:.3g} m and {da:.3g} rad from it (at most {POSE_TOL:g}); give "
                         "the posture or the pose alone, or a posture that meets the pose")


def check_task_geometry(robot, task) -> None:
    """What a task's poses, lines and vias contradict, found before any optimisation
    (``InputError`` naming it): a posture that does not meet its own pose (the start's,
    a via's) and a line's far end outside the ball its frame never leaves. Forward
    kinematics only, so cheap: :meth:`Task.check_robot` calls it for every problem;
    :func:`strongarm.model.posetask.pose_task` also tries the far ends by inverse
    kinematics. The end posture is not compared with the end pose: a redundant arm's
    is the optimiser's (``ProblemOptions.free_end``), and the verification, which builds
    a problem of the posture a plan reached, reports a miss rather than raising.

    Parameters
    ----------
    robot : URDFRobot
    task : Task
    """
    from .frames import FrameKinematics

    kins: dict[str, FrameKinematics] = {}

    def kin(frame: str) -> FrameKinematics:
        if frame not in kins:
            kins[frame] = FrameKinematics(robot, frame)
        return kins[frame]

    pose = task.start_pose
    if pose is not None:
        dp, da = pose.error(*kin(pose.frame).placement(task.start_position))
        if max(dp, da) > POSE_TOL:
            raise InputError(f"task start_position does not meet its pose {pose.label()}: "
                             f"forward kinematics puts {pose.frame} {dp:.3g} m and {da:.3g} "
                             f"rad from it (at most {POSE_TOL:g})")
    if task.end_pose is not None:  # its frame must exist, and the approach is checked
        kin(task.end_pose.frame)
    for i, v in enumerate(task.via):
        if v.pose is not None:
            check_via(kin(v.pose.frame), v, f"via {i + 1}")
    for label, line, pose, sign in (("retreat", task.retreat, task.start_pose, 1.0),
                                    ("approach", task.approach, task.end_pose, -1.0)):
        if line is not None:
            check_reach(kin(pose.frame), pose.position + sign * line.distance * line.direction,
                        f"the {label}'s far end", robot.name)
