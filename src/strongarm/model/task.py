"""Tasks: start and end states of every joint (paper section 2.1, Table 3)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ..defaults import MAX_JOINT_STATE
from .pose import Line, Pose, Via, check_task_geometry


def as_vector(value, dof: int | None, label: str, allow_none: bool = False,
              bound: float | None = None) -> np.ndarray | None:
    """Validate a per-joint vector: finite, right length, within ``bound`` in magnitude
    if given. Errors name ``label``."""
    if value is None:
        if allow_none:
            return None
        raise ValueError(f"{label} is required")
    items = value if isinstance(value, list | tuple) else [value]
    if isinstance(value, str | bool) or any(isinstance(v, str | bool | dict) for v in items):
        raise ValueError(f"{label} must be numbers (one per joint), got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{label} must be numbers (one per joint), got {value!r}") from None
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ValueError(f"{label} must be a vector with one value per joint, got shape "
                         f"{arr.shape}")
    if dof is not None and arr.size != dof:
        raise ValueError(f"{label} must have {dof} values (one per joint), got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{label} must be finite, got {arr.tolist()}")
    if bound is not None and np.any(np.abs(arr) > bound):
        raise ValueError(f"{label} {arr.tolist()} is beyond the {bound:g} (rad or m, per s, "
                         "per s^2) a task may have (strongarm.defaults.MAX_JOINT_STATE)")
    return arr


@dataclass(frozen=True)
class Task:
    """A point-to-point task: the state of every joint at t = 0 and at t = T.

    Attributes
    ----------
    start_position, end_position : ndarray (dof,)
        Joint positions (rad).
    start_velocity, end_velocity : ndarray (dof,)
        Joint velocities (rad/s); default zero.
    start_acceleration, end_acceleration : ndarray (dof,) or None
        Joint accelerations (rad/s^2); ``None`` leaves them free.
    name : str
        Label used in outputs.
    start_pose, end_pose : Pose or None
        The tool poses the start and end postures were solved for
        (:func:`strongarm.pose_task`); the verification checks them (1e-6 m, 1e-6 rad).
    retreat, approach : Line or None
        A straight move of the start pose's frame after t = 0 (retreat) and of the end
        pose's frame before t = T (approach); each needs the pose at its end.
    via : tuple of Via
        Postures (rad), each with the pose it was solved for if any, that the motion
        passes through, in order.

    See Also
    --------
    strongarm.read_moveit_request : a task from a MoveIt MotionPlanRequest (YAML), in the
        files layer since model/ parses no file format.
    """

    start_position: np.ndarray
    end_position: np.ndarray
    start_velocity: np.ndarray = field(default=None)  # type: ignore[assignment]
    end_velocity: np.ndarray = field(default=None)  # type: ignore[assignment]
    start_acceleration: np.ndarray | None = None
    end_acceleration: np.ndarray | None = None
    name: str = "custom"
    start_pose: Pose | None = None
    end_pose: Pose | None = None
    retreat: Line | None = None
    approach: Line | None = None
    via: tuple = ()

    def __post_init__(self):
        top = MAX_JOINT_STATE  # 1e300 rad: no error, but an optimisation that never ends
        sp = as_vector(self.start_position, None, "start_position", bound=top)
        dof = sp.size
        set_ = object.__setattr__
        set_(self, "start_position", sp)
        set_(self, "end_position", as_vector(self.end_position, dof, "end_position", bound=top))
        for label in ("start_velocity", "end_velocity"):
            v = getattr(self, label)
            set_(self, label, np.zeros(dof) if v is None else as_vector(v, dof, label,
                                                                         bound=top))
        for label in ("start_acceleration", "end_acceleration"):
            set_(self, label, as_vector(getattr(self, label), dof, label, allow_none=True,
                                        bound=top))
        for label in ("start_pose", "end_pose"):
            if getattr(self, label) is not None:
                set_(self, label, Pose.from_dict(getattr(self, label), label))
        for label, end in (("retreat", "start"), ("approach", "end")):
            if getattr(self, label) is None:
                continue
            set_(self, label, Line.from_dict(getattr(self, label), label))
            if getattr(self, f"{end}_pose") is None:
                raise ValueError(f"{label} needs {end}_pose: the line starts from that pose "
                                 "and moves its frame")
            if np.any(getattr(self, f"{end}_velocity")):  # the line leaves from rest
                raise ValueError(f"{label}: the arm must be at rest at the line's end (zero "
                                 f"{end}_velocity)")
        vias = self.via if isinstance(self.via, list | tuple) else [self.via]
        vias = tuple(Via.from_dict(v, f"via {i + 1}") for i, v in enumerate(vias))
        for i, v in enumerate(vias):
            if v.position is None:
                raise ValueError(f"via {i + 1}: a via pose must be turned into a posture "
                                 "first (strongarm.pose_task)")
            as_vector(v.position, dof, f"via {i + 1} position", bound=top)
        set_(self, "via", vias)

    def from_rest_smoothly(self) -> Task:
        """This task with zero acceleration at each end that is at rest and leaves its
        acceleration free: what a jerk or torque-rate limit implies (the arm at rest
        before the motion has no acceleration, and the acceleration cannot jump).

        A task with tool poses, lines or vias (:attr:`geometric`) keeps its accelerations
        free: with the pose's rows (a redundant arm's free end posture, a straight
        approach) and libfranka's limits, zero accelerations left the NLP no feasible
        point on ``examples/panda_hand_pose.toml`` (none on 6, 12 or 24 pieces in 600 s;
        with them free, T = 0.919 s in 8 s) -- a known limit, to be lifted.

        Returns
        -------
        Task
        """
        changes = {}
        for end in ("start", "end"):
            if not self.geometric and getattr(self, f"{end}_acceleration") is None \
                    and not np.any(getattr(self, f"{end}_velocity")):
                changes[f"{end}_acceleration"] = np.zeros(self.start_position.size)
        return replace(self, **changes) if changes else self

    @property
    def geometric(self) -> bool:
        """Whether the task has poses, lines or via points (checked with forward
        kinematics)."""
        return bool(self.start_pose or self.end_pose or self.retreat or self.approach
                    or self.via)

    @property
    def dof(self) -> int:
        return self.start_position.size

    def check_robot(self, robot) -> None:
        """Raise ``ValueError`` if the task does not fit ``robot``: its joint count, and
        for poses, lines and vias what they contradict
        (:func:`strongarm.model.posetask.check_task_geometry`).

        Parameters
        ----------
        robot : RobotModel
            The arm.
        """
        if robot.dof != self.dof:
            raise ValueError(f"task {self.name!r} has {self.dof} joints, robot "
                             f"{robot.name!r} has {robot.dof} ({list(robot.joint_names)})")
        if self.start_pose is not None or self.end_pose is not None \
                or any(v.pose is not None for v in self.via):
            check_task_geometry(robot, self)

    def to_dict(self) -> dict:
        """JSON-ready form (lists of floats, ``None`` for absent accelerations).

        Returns
        -------
        dict
        """
        d = {"name": self.name}
        for label in ("start_position", "start_velocity", "end_position", "end_velocity",
                      "start_acceleration", "end_acceleration"):
            v = getattr(self, label)
            d[label] = None if v is None else v.tolist()
        for label in ("start_pose", "end_pose", "retreat", "approach"):
            if getattr(self, label) is not None:
                d[label] = getattr(self, label).to_dict()
        if self.via:
            d["via"] = [v.to_dict() for v in self.via]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> Task:
        """Rebuild a task from its :meth:`to_dict` form.

        Parameters
        ----------
        d : dict
            The :meth:`to_dict` form.
        """
        keys = ("start_position", "end_position", "start_velocity", "end_velocity",
                "start_acceleration", "end_acceleration", "start_pose", "end_pose",
                "retreat", "approach", "via")
        unknown = set(d) - set(keys) - {"name"}
        if unknown:
            raise ValueError(f"unknown task fields {sorted(unknown)}; expected {list(keys)}")
        return cls(**{k: d.get(k) for k in keys if k != "via"}, via=d.get("via") or (),
                   name=d.get("name", "custom"))


def _paper(name, q10, q20, q1T, qd1T, q2T, qd2T) -> Task:
    return Task(start_position=[q10, q20], end_position=[q1T, q2T],
                start_velocity=[0.0, 0.0], end_velocity=[qd1T, qd2T], name=name)


# Gallant & Gosselin (2016), Table 3: q1(0), q2(0), q1(T), qd1(T), q2(T), qd2(T); all
# tasks start at rest. T2 uses -4.01 rather than the equivalent 2.27 on purpose (§3.2.1).
PAPER_TASKS: dict[str, Task] = {
    "T1": _paper("T1", -2.09, 0.0, 1.01, 0.0, 0.26, 0.0),
    "T2": _paper("T2", -4.01, 0.0, -0.29, 0.0, 0.17, 0.0),
    "T3": _paper("T3", -1.57, 0.0, 0.87, 4.20, -1.61, 3.20),
    "T4": _paper("T4", 0.79, -0.79, -1.57, 10.74, 0.0, -5.49),
}


def get_task(name: str) -> Task:
    """A built-in task by name (``T1`` .. ``T4``, case-insensitive).

    Parameters
    ----------
    name : str
        ``T1`` .. ``T4`` (case-insensitive).

    Returns
    -------
    Task
    """
    key = name.strip().upper()
    if key not in PAPER_TASKS:
        raise KeyError(f"unknown task {name!r}; built-in tasks are {sorted(PAPER_TASKS)}")
    return PAPER_TASKS[key]


def task_names() -> Sequence[str]:
    return sorted(PAPER_TASKS)
