"""A certified plan, as the robot's side needs it: spline, robot, task, limits, payload.

:func:`plan_of` takes a fresh result (``strongarm.solve``), a result read back
(:class:`~strongarm.files.results.SavedResult`) or a result document (the JSON of
``strongarm solve --out``, or of ``strongarm payload``, whose trajectory is taken) and
returns a :class:`Plan`: the spline itself (evaluated exactly at any time, not
interpolated from stored samples) and the robot that realises it, rebuilt from the
document's description and checked against the document's own samples. Export
(:mod:`strongarm.files.exports`) and the tracking check
(:mod:`strongarm.certify.tracking`) both start here.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model.limits import Limits
from ..model.robots.base import RobotModel
from ..model.robots.payload import payload_mass, with_payload_mass
from ..model.spline import SplineTrajectory
from ..model.task import Task
from .validate import brief, check_numbers, json_entry, number

TRAJECTORY_FORMAT = "strongarm.trajectory/1"
QUESTION_FORMATS = "strongarm.questions."  # payload, payload_interval: a "trajectory" inside
# rebuilt robot vs the document's own torques: N*m, relative to the largest of them
REBUILD_REL = 1e-9


@dataclass
class Plan:
    """A verified spline plan with the robot that realises it (SI units).

    Attributes
    ----------
    trajectory : SplineTrajectory
        The plan itself.
    robot : RobotModel
        The arm carrying the planned payload (an interval's midpoint).
    task : Task
    limits : Limits or None
    verified : bool
        The plan passed :func:`strongarm.verify` when it was made.
    payload_range : (float, float) or None
        The payload interval (kg) the plan is certified for, if any.
    where : str
        Names the plan in messages.
    scene : Scene or None
        The scene a fresh result was certified in (None: none; a document's is
        :func:`strongarm.files.results.scene_of`'s).
    """

    trajectory: SplineTrajectory
    robot: RobotModel
    task: Task
    limits: Limits | None
    verified: bool
    payload_range: tuple[float, float] | None = None
    where: str = "result"
    scene: object = None

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints, in the order of ``q``."""
        return tuple(self.robot.joint_names)

    @property
    def payload_kg(self) -> float:
        """The planned payload mass (kg)."""
        return payload_mass(self.robot)

    def robots_at_ends(self) -> tuple[RobotModel, RobotModel] | None:
        """The arm at the payload interval's lower and upper mass (None without one)."""
        if self.payload_range is None:
            return None
        return tuple(with_payload_mass(self.robot, m) for m in self.payload_range)

    def with_duration(self, duration: float) -> Plan:
        """The same knots stretched (or shrunk) to another duration T (s): boundary
        positions and velocities kept; every limit must be checked again."""
        tr = self.trajectory
        breaks = [None if b.uniform else tuple(b.knot_s) for b in tr.bases]
        traj = SplineTrajectory(tr.start_position, tr.start_velocity, tr.end_position,
                                tr.end_velocity, tr.knots, duration, breaks)
        return Plan(traj, self.robot, self.task, self.limits, False, self.payload_range,
                    self.where, self.scene)


def plan_of(result, where: str = "result") -> Plan:
    """The plan of a result, checked to be a verified spline plan.

    Parameters
    ----------
    result : TrajectoryResult, SavedResult or dict
        A fresh result, one read back with :func:`~strongarm.files.results.load_result`,
        or a result document (``strongarm solve --out``; a ``strongarm payload`` document,
        with or without ``--around``, gives its trajectory).
    where : str
        Names the result in error messages.

    Returns
    -------
    Plan

    Raises
    ------
    InputError
        If the result has no trajectory, did not pass verification, is not a spline plan
        (a time-optimal or effort-bound baseline), or its robot cannot be rebuilt (the
        message names the field).
    """
    if hasattr(result, "problem") and hasattr(result, "x"):  # a fresh TrajectoryResult
        return _plan_of_result(result, where)
    data = getattr(result, "data", result)
    where = getattr(result, "path", None) and f"result file {result.path!r}" or where
    if not isinstance(data, dict):
        raise InputError(f"{where}: not a strongarm result (got {type(data).__name__})")
    if str(data.get("format", "")).startswith(QUESTION_FORMATS):
        if not isinstance(data.get("trajectory"), dict):
            raise InputError(f"{where}: the payload result has no trajectory (no payload "
                             "was found)")
        data, where = data["trajectory"], f"{where} (trajectory)"
    return _plan_of_document(data, where)


def _plan_of_result(result, where: str) -> Plan:
    if result.trajectory is None:
        raise InputError(f"{where}: has no trajectory ({result.message})")
    pb = result.problem
    return Plan(result.trajectory, pb.robot_at(result.x), pb.task, pb.limits,
                bool(result.success), getattr(pb.options, "payload_range", None), where,
                getattr(pb.options, "scene", None))


def _stored(data: dict, where: str) -> dict:
    """The document's own samples ``t``, ``q``, ``qd``, ``qdd``, ``tau`` (those present), as
    arrays."""
    out = {}
    for key in ("t", "q", "qd", "qdd", "tau"):
        if data.get(key):
            try:
                a = np.asarray(data[key], dtype=float)
            except (TypeError, ValueError, OverflowError):
                raise InputError(f"{where}: field {key!r} must hold numbers only") from None
            if not np.all(np.isfinite(a)):
                raise InputError(f"{where}: field {key!r} holds NaN or infinite values")
            out[key] = a
    return out


def _plan_of_document(data: dict, where: str) -> Plan:
    fmt = data.get("format")
    if fmt != TRAJECTORY_FORMAT:
        what = ("a time-optimal (bang-bang) baseline" if "switch_times" in data
                else f"format {fmt!r}" if fmt else "a document without a format")
        raise InputError(f"{where}: is not a spline plan ({what}); give the JSON of "
                         f"strongarm solve (format {TRAJECTORY_FORMAT!r})")
    arrays = _stored(data, where)
    if not data.get("knots") or not data.get("duration"):
        raise InputError(f"{where}: has no trajectory (fields 'knots' and 'duration' are "
                         f"empty: the solve found none)")
    ver = data.get("verification")
    passed = bool(data.get("success")) and isinstance(ver, dict) and ver.get("passed") is True
    try:
        task = Task.from_dict(data["task"])
        limits = Limits.from_dict(data["limits"]) if isinstance(data.get("limits"), dict) \
            else None
    except (KeyError, TypeError, ValueError) as err:
        raise InputError(f"{where}: fields 'task'/'limits': {err}") from None
    duration = number(data["duration"], f"{where}: field 'duration'", unit="s")
    breaks = None
    kt = data.get("knot_times")
    if isinstance(kt, list) and len(kt) == len(data["knots"]):
        try:
            s = [np.asarray(k, float) / duration for k in kt]
        except (TypeError, ValueError, OverflowError):
            raise InputError(f"{where}: field 'knot_times' must hold numbers (s)") from None
        uniform = [np.allclose(si, np.arange(1, si.size + 1) / (si.size + 1), atol=1e-12)
                   for si in s]
        breaks = None if all(uniform) else [None if u else tuple(si) for u, si in
                                             zip(uniform, s, strict=True)]
    try:
        traj = SplineTrajectory(task.start_position, task.start_velocity, task.end_position,
                                task.end_velocity, data["knots"], duration, breaks)
    except (TypeError, ValueError, OverflowError) as err:
        raise InputError(f"{where}: fields 'knots'/'duration' do not describe a trajectory "
                         f"of its task ({err})") from None
    robot = robot_from_description(data.get("robot"), where)
    try:  # its joints, and its poses, lines and vias against the arm's frames
        task.check_robot(robot)
    except ValueError as err:
        raise InputError(f"{where}: field 'task' does not fit field 'robot': {err}") from None
    _check_rebuilt(robot, traj, arrays, where)
    return Plan(traj, robot, task, limits, passed, _payload_range(data, where), where)


def _payload_range(data: dict, where: str) -> tuple[float, float] | None:
    """The document's ``payload_range_kg``: two masses 0 <= lower <= upper (kg), or None."""
    rng = data.get("payload_range_kg")
    if rng is None:
        return None
    ok = isinstance(rng, list) and len(rng) == 2 and all(
        isinstance(m, int | float) and not isinstance(m, bool) and math.isfinite(m)
        for m in rng)
    if not (ok and 0 <= rng[0] <= rng[1]):
        raise InputError(f"{where}: field 'payload_range_kg' must be two masses [lower, upper] "
                         f"with 0 <= lower <= upper (kg), got {brief(rng)}")
    return float(rng[0]), float(rng[1])


def robot_from_description(d, where: str = "result") -> RobotModel:
    """Rebuild the robot of a result document from its ``robot`` field
    (:meth:`RobotModel.describe`).

    Parameters
    ----------
    d : dict
        The ``robot`` field: a planar arm (``links``) or a URDF arm (``urdf``).
    where : str
        Names the document in error messages.

    Returns
    -------
    RobotModel

    Raises
    ------
    InputError
        If the description is missing or names a URDF file that does not exist here.
    """
    from ..model.robots.planar import Payload, PlanarArm, PlanarLink, PlanarRR

    if not isinstance(d, dict):
        raise InputError(f"{where}: field 'robot' is missing (the robot cannot be rebuilt)")
    pay = d.get("payload") or None
    # a NaN in its gravity or a link's mass would make every torque of an export NaN
    check_numbers(d, where, lambda path: json_entry(("robot", *path)), max_nodes=None)
    try:
        gravity = np.asarray(d.get("gravity_m_s2", [0.0, 0.0, -9.81]), dtype=float)
        if gravity.shape != (3,):
            raise ValueError(f"'gravity_m_s2' must be 3 numbers (m/s^2), got {gravity.tolist()}")
        if d.get("links"):
            links = [PlanarLink(float(k["length"]), float(k["mass"]), float(k["com"]),
                                float(k["inertia"])) for k in d["links"]]
            g = float(-gravity[1])
            mass = float(pay["mass_kg"]) if pay else 0.0
            inertia = float(np.asarray((pay or {}).get("inertia_kg_m2", 0.0)).ravel()[-1])
            if d.get("name") == "planar_rr" and len(links) == 2:
                rr = PlanarRR(mass, links[1].length, g, inertia)
                if list(rr.links) == links:  # the paper's arm (its closed-form dynamics)
                    return rr
            payload = None if not pay else Payload(
                mass, tuple(pay.get("offset_m") or (0.0, 0.0, 0.0)), inertia, None)
            return PlanarArm(links, payload, g, d.get("joint_names"), d.get("name", "planar"))
        path = d.get("urdf")
        if not path:
            raise InputError(f"{where}: field 'robot' has neither planar 'links' nor a "
                             "'urdf' path")
        if not os.path.isfile(path):
            raise InputError(f"{where}: the robot's URDF {path!r} does not exist on this "
                             "machine")
        from ..model.robots.urdf import URDFRobot

        payload = None if not pay else Payload(
            float(pay["mass_kg"]), tuple(pay.get("offset_m") or (0.0, 0.0, 0.0)),
            pay.get("inertia_kg_m2") or 0.0, pay.get("frame"))
        return URDFRobot(path, d.get("joint_names") or None, d.get("fixed_positions") or None,
                         payload, gravity.tolist(), d.get("name"))
    except (KeyError, TypeError, ValueError, IndexError) as err:
        raise InputError(f"{where}: field 'robot' does not describe a robot ({err})") from None


def _check_rebuilt(robot: RobotModel, traj: SplineTrajectory, arrays: dict, where: str) -> None:
    """The rebuilt robot and spline must give the document's own samples: else the export
    would not be the plan that was certified."""
    t = arrays.get("t")
    if t is None or t.ndim != 1 or t.size == 0:
        return
    if robot.dof != traj.dof:
        raise InputError(f"{where}: the robot has {robot.dof} joints, the trajectory "
                         f"{traj.dof}")
    q, qd, qdd = traj.states(np.clip(t, 0.0, traj.duration))
    for key, mine, what, unit in (("q", q, "positions", "rad"), ("qd", qd, "velocities",
                                                                  "rad/s"),
                                  ("qdd", qdd, "accelerations", "rad/s^2")):
        if key in arrays and arrays[key].shape == mine.shape:
            d = float(np.max(np.abs(mine - arrays[key])))
            if not d <= 1e-9 * max(1.0, float(np.max(np.abs(mine)))):  # NaN fails too
                raise InputError(f"{where}: the knots do not reproduce the stored {what} "
                                 f"{key!r} (off by {d:.3g} {unit})")
    if "tau" in arrays and arrays["tau"].shape == q.shape:
        tau = robot.inverse_dynamics(q, qd, qdd)
        scale = max(1.0, float(np.max(np.abs(arrays["tau"]))))
        dt = float(np.max(np.abs(tau - arrays["tau"])))
        if not dt <= REBUILD_REL * scale:  # NaN fails too
            raise InputError(f"{where}: the robot rebuilt from field 'robot' does not "
                             f"reproduce the stored torques 'tau' (off by {dt:.3g} N*m)")
