"""A plan at the controller's rate: CSV, a ROS 2 ``JointTrajectory`` (YAML) and a rosbag2.

The points are ``t_k = k / rate`` for ``k = 0 .. floor(T rate)``, then a last point at T
when ``T rate`` is not whole (a shorter last period, said in the file) -- or, retimed,
T stretched to the next whole period (the caller re-verifies the stretched plan). Every
value is the spline's own at its time (:class:`~strongarm.model.spline.SplineTrajectory`,
never interpolated from stored samples), the torques the planner's inverse dynamics of
that state. A plan certified for a payload interval exports the torques of the
interval's midpoint beside the envelope of both ends (the torques are affine in the
mass, so the envelope of the ends bounds every mass in between).

Formats:

* ``csv``: ``t``, then ``q``, ``qd``, ``qdd``, ``tau`` of every joint (columns
  ``q_<joint>``, ...; ``tau_min_<joint>``, ``tau_max_<joint>`` for an interval); joint
  names, units and the time grid in ``#`` header lines;
* ``ros2``: one ``trajectory_msgs/msg/JointTrajectory`` in YAML, the form
  ``ros2 topic pub --once TOPIC trajectory_msgs/msg/JointTrajectory "$(cat FILE)"`` (or
  ``--yaml-file FILE``) takes (``time_from_start`` as sec/nanosec, effort filled, header
  stamp 0 = "start now");
* ``mcap``: the same message in a rosbag2 directory (format version 8, MCAP storage,
  ROS 2 Jazzy message definitions), written with the ``rosbags`` library, for
  ``ros2 bag play DIR``.

Every file is written whole or not at all (:mod:`strongarm.files.atomic`).
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .atomic import write_text
from .outputs import check_output as check
from .plans import Plan, plan_of

FORMATS = ("csv", "ros2", "mcap")
SUFFIXES = {"csv": (".csv",), "ros2": (".yaml", ".yml"), "mcap": ()}
MAX_RATE_HZ = 10_000.0
WHOLE_REL = 1e-9  # T * rate within this (relative) of an integer counts as whole
BAG_VERSION = 8
TOPIC = "/joint_trajectory_controller/joint_trajectory"
MSGTYPE = "trajectory_msgs/msg/JointTrajectory"
UNITS = {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "tau": "N*m"}


@dataclass
class ControllerSamples:
    """A plan sampled at a controller's rate (SI units).

    Attributes
    ----------
    t : ndarray, (K,)
        Times (s): ``k / rate``, then T.
    q, qd, qdd, tau : ndarray, (K, dof)
        Positions (rad), velocities (rad/s), accelerations (rad/s^2) and torques (N*m).
    rate : float
        Hz.
    duration : float
        T (s).
    whole : bool
        T is a whole number of periods (else the last period is shorter).
    retimed : bool
        T was stretched to a whole number of periods (and the plan re-verified).
    joint_names : tuple of str
    tau_min, tau_max : ndarray or None
        For a payload interval: the torque envelope of both ends (N*m).
    payload_kg : float
        The payload of ``tau`` (kg; an interval's midpoint).
    payload_range : (float, float) or None
    robot_name, task_name : str
    original_duration : float
        T of the plan before retiming (s).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    rate: float
    duration: float
    whole: bool
    retimed: bool
    joint_names: tuple[str, ...]
    tau_min: np.ndarray | None = None
    tau_max: np.ndarray | None = None
    payload_kg: float = 0.0
    payload_range: tuple[float, float] | None = None
    robot_name: str = "robot"
    task_name: str = "task"
    original_duration: float = field(default=float("nan"))

    def as_dict(self) -> dict:
        """``t, q, qd, qdd, tau`` (and ``tau_min``, ``tau_max`` for an interval)."""
        d = {k: getattr(self, k) for k in ("t", "q", "qd", "qdd", "tau")}
        if self.tau_min is not None:
            d |= {"tau_min": self.tau_min, "tau_max": self.tau_max}
        return d


def check_rate(rate) -> float:
    """``rate`` (Hz) as a float in (0, 10 kHz]; ``ValueError`` naming it otherwise.

    Parameters
    ----------
    rate : float
        Controller rate (Hz).

    Returns
    -------
    float
    """
    try:
        r = float(rate)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"rate must be a number of Hz, got {rate!r}") from None
    if isinstance(rate, bool) or not math.isfinite(r) or r <= 0 or r > MAX_RATE_HZ:
        raise ValueError(f"rate must be in (0, {MAX_RATE_HZ:g}] Hz, got {rate!r}")
    return r


def periods(duration: float, rate: float) -> tuple[int, bool]:
    """Whole periods of ``rate`` in ``duration`` (floor) and whether T is whole."""
    n = duration * rate
    k = round(n)
    if abs(n - k) <= WHOLE_REL * max(1.0, n):
        return int(k), True
    return int(math.floor(n)), False


def controller_times(duration: float, rate: float) -> tuple[np.ndarray, bool]:
    """The export's times (s): ``k / rate`` for ``k = 0 .. floor(T rate)``, then T when
    ``T rate`` is not whole (a whole T ends on T itself).

    Parameters
    ----------
    duration : float
        T (s).
    rate : float
        Hz.

    Returns
    -------
    t : ndarray
    whole : bool
    """
    rate = check_rate(rate)
    n, whole = periods(duration, rate)
    t = np.arange(n + 1) / rate
    if whole:
        t[-1] = duration
    else:
        t = np.append(t, duration)
    return t, whole


def retimed_duration(duration: float, rate: float) -> float:
    """T stretched to the next whole number of periods (s); a whole T is kept."""
    n, whole = periods(duration, check_rate(rate))
    return duration if whole else (n + 1) / rate


def sample_plan(plan: Plan, rate: float, retimed: bool = False,
                original_duration: float | None = None) -> ControllerSamples:
    """Sample ``plan`` at ``rate`` Hz: the spline's exact values and their torques.

    Parameters
    ----------
    plan : Plan
    rate : float
        Hz, in (0, 10 kHz].
    retimed : bool
        Say in the output that T was stretched to whole periods.
    original_duration : float, optional
        T before retiming (s).

    Returns
    -------
    ControllerSamples
    """
    rate = check_rate(rate)
    traj = plan.trajectory
    t, whole = controller_times(traj.duration, rate)
    q, qd, qdd = traj.states(t)
    tau = plan.robot.inverse_dynamics(q, qd, qdd)
    lo = hi = None
    ends = plan.robots_at_ends()
    if ends is not None:
        ta, tb = (r.inverse_dynamics(q, qd, qdd) for r in ends)
        lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
    return ControllerSamples(t, q, qd, qdd, tau, rate, traj.duration, whole, retimed,
                             plan.joint_names, lo, hi, plan.payload_kg, plan.payload_range,
                             plan.robot.name, plan.task.name,
                             traj.duration if original_duration is None
                             else float(original_duration))


# ---------------------------------------------------------------- output paths
def format_of(path: str, fmt: str | None) -> str:
    """The format asked for, or the one ``path``'s suffix names (``.csv``, ``.yaml``)."""
    if fmt is not None:
        if fmt not in FORMATS:
            raise ValueError(f"format must be one of {list(FORMATS)}, got {fmt!r}")
        return fmt
    low = str(path).lower()
    for f, suffixes in SUFFIXES.items():
        if suffixes and low.endswith(suffixes):
            return f
    raise ValueError(f"format: cannot tell it from {path!r}; give one of {list(FORMATS)}")


def check_output(path: str, fmt: str, label: str = "out") -> None:
    """Refuse an output ``path`` that cannot be written in ``fmt`` (``InputError`` naming
    ``label``; :func:`strongarm.files.outputs.check_output`): a bag is a new directory,
    the other formats a file with their suffix."""
    check(path, label, SUFFIXES[fmt], kind="bag" if fmt == "mcap" else "file",
          required=True, noun=fmt)


# ---------------------------------------------------------------- writers
def _grid_note(s: ControllerSamples) -> str:
    n = s.t.size
    if s.whole:
        how = (f"t = k/{s.rate:g} s for k = 0..{n - 1}"
               + (f" (T stretched from {s.original_duration!r} s to whole periods; the "
                  f"stretched plan re-verified)" if s.retimed else ""))
    else:
        how = (f"t = k/{s.rate:g} s for k = 0..{n - 2}, then a last row at T (a shorter "
               f"last period of {float(s.t[-1] - s.t[-2])!r} s)")
    return f"rate {s.rate:g} Hz (period {1.0 / s.rate!r} s); T = {s.duration!r} s; {n} rows: {how}"


def _payload_note(s: ControllerSamples) -> str | None:
    if s.payload_range is not None:
        lo, hi = s.payload_range
        return (f"payload certified for {lo:g} .. {hi:g} kg: tau at the midpoint "
                f"{s.payload_kg:g} kg; tau_min/tau_max the envelope of both ends (every mass "
                f"in between lies inside it)")
    if s.payload_kg:
        return f"payload {s.payload_kg:g} kg"
    return None


def csv_text(s: ControllerSamples) -> str:
    """The CSV form (header lines start with ``#``).

    Parameters
    ----------
    s : ControllerSamples

    Returns
    -------
    str
    """
    names = s.joint_names
    head = [f"# strongarm plan at the controller's rate: {s.robot_name}, task {s.task_name}",
            f"# {_grid_note(s)}"]
    note = _payload_note(s)
    if note:
        head.append(f"# {note}")
    head += ["# units: t s; q rad; qd rad/s; qdd rad/s^2; tau N*m"
             + ("; tau_min, tau_max N*m" if s.tau_min is not None else ""),
             f"# joints: {', '.join(names)}"]
    keys = ["q", "qd", "qdd", "tau"] + (["tau_min", "tau_max"] if s.tau_min is not None
                                        else [])
    cols = ["t"] + [f"{k}_{j}" for k in keys for j in names]
    data = np.column_stack([s.t] + [getattr(s, k) for k in keys])
    rows = [",".join(map(repr, row)) for row in data.tolist()]
    return "\n".join(head + [",".join(cols)] + rows) + "\n"


def _ros_time(t: float) -> tuple[int, int]:
    """(sec, nanosec) of a time >= 0 s, nanoseconds rounded to the nearest."""
    ns = round(t * 1e9)
    return int(ns // 1_000_000_000), int(ns % 1_000_000_000)


def message_dict(s: ControllerSamples) -> dict:
    """The ``trajectory_msgs/msg/JointTrajectory`` as plain data (ROS field names).

    Parameters
    ----------
    s : ControllerSamples

    Returns
    -------
    dict
        ``header``, ``joint_names``, ``points`` (``positions``, ``velocities``,
        ``accelerations``, ``effort``, ``time_from_start``: ``sec``, ``nanosec``).
    """
    pts = []
    for k in range(s.t.size):
        sec, nsec = _ros_time(float(s.t[k]))
        pts.append({"positions": s.q[k].tolist(), "velocities": s.qd[k].tolist(),
                    "accelerations": s.qdd[k].tolist(), "effort": s.tau[k].tolist(),
                    "time_from_start": {"sec": sec, "nanosec": nsec}})
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
            "joint_names": list(s.joint_names), "points": pts}


def _flow(v: list[float]) -> str:
    return "[" + ", ".join(map(repr, v)) + "]"


def yaml_text(s: ControllerSamples) -> str:
    """The message in YAML (block style, floats written exactly).

    Parameters
    ----------
    s : ControllerSamples

    Returns
    -------
    str
    """
    m = message_dict(s)
    lines = [f"# trajectory_msgs/msg/JointTrajectory from strongarm: {s.robot_name}, task "
             f"{s.task_name}",
             f"# {_grid_note(s)}",
             "# units: positions rad, velocities rad/s, accelerations rad/s^2, effort N*m"]
    note = _payload_note(s)
    if note:
        lines.append(f"# {note} (effort: the midpoint's)" if s.payload_range else f"# {note}")
    lines += ["header:", "  stamp:", "    sec: 0", "    nanosec: 0", "  frame_id: ''",
              "joint_names:"]
    lines += ["- '" + name.replace("'", "''") + "'" for name in m["joint_names"]]
    lines.append("points:")
    for p in m["points"]:
        lines += [f"- positions: {_flow(p['positions'])}",
                  f"  velocities: {_flow(p['velocities'])}",
                  f"  accelerations: {_flow(p['accelerations'])}",
                  f"  effort: {_flow(p['effort'])}",
                  "  time_from_start:",
                  f"    sec: {p['time_from_start']['sec']}",
                  f"    nanosec: {p['time_from_start']['nanosec']}"]
    return "\n".join(lines) + "\n"


def typestore():
    """The ROS 2 (Jazzy) type store of ``rosbags``: its own message definitions."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def ros_message(s: ControllerSamples, store=None):
    """The message as a ``rosbags`` object of its ROS 2 type store.

    Parameters
    ----------
    s : ControllerSamples
    store : rosbags Typestore, optional
        Default :func:`typestore`.

    Returns
    -------
    trajectory_msgs__msg__JointTrajectory
    """
    store = store or typestore()
    ty = store.types
    point, duration = (ty["trajectory_msgs/msg/JointTrajectoryPoint"],
                       ty["builtin_interfaces/msg/Duration"])
    header, stamp = ty["std_msgs/msg/Header"], ty["builtin_interfaces/msg/Time"]
    pts = []
    for k in range(s.t.size):
        sec, nsec = _ros_time(float(s.t[k]))
        pts.append(point(positions=np.ascontiguousarray(s.q[k], dtype=np.float64),
                         velocities=np.ascontiguousarray(s.qd[k], dtype=np.float64),
                         accelerations=np.ascontiguousarray(s.qdd[k], dtype=np.float64),
                         effort=np.ascontiguousarray(s.tau[k], dtype=np.float64),
                         time_from_start=duration(sec=sec, nanosec=nsec)))
    return ty[MSGTYPE](header=header(stamp=stamp(sec=0, nanosec=0), frame_id=""),
                       joint_names=list(s.joint_names), points=pts)


def write_bag(s: ControllerSamples, path: str, topic: str = TOPIC) -> None:
    """Write the message into a new rosbag2 directory ``path`` (MCAP storage), whole or
    not at all: the bag is built beside it and moved into place when complete.

    Parameters
    ----------
    s : ControllerSamples
    path : str
        The bag directory (must not exist).
    topic : str
        Topic of the message.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = typestore()
    data = store.serialize_cdr(ros_message(s, store), MSGTYPE)
    parent = os.path.dirname(os.path.abspath(path))
    tmp = tempfile.mkdtemp(dir=parent, prefix=".tmp-bag-")
    try:
        staged = os.path.join(tmp, os.path.basename(os.path.abspath(path)))
        with Writer(staged, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP) as w:
            conn = w.add_connection(topic, MSGTYPE, typestore=store)
            w.write(conn, 0, data)
        os.rename(staged, path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def write(s: ControllerSamples, path: str, fmt: str, topic: str = TOPIC) -> None:
    """Write ``s`` to ``path`` in ``fmt`` (:data:`FORMATS`), atomically."""
    if fmt == "csv":
        write_text(path, csv_text(s))
    elif fmt == "ros2":
        write_text(path, yaml_text(s))
    else:
        write_bag(s, path, topic)


# ---------------------------------------------------------------- the entry point
Verifier = Callable  # strongarm.verify: (request, *, trajectory) -> report with .passed, .reasons


class RetimeError(ValueError):
    """The plan stretched to whole periods fails verification (a valid request without a
    verified result: a plan that rides its torque limits may break them when slowed)."""


def retime(plan: Plan, rate: float, verify: Verifier) -> Plan:
    """``plan`` stretched to whole periods of ``rate`` and re-verified with ``verify``
    (:func:`strongarm.verify`) -- at the interval's ends too for a payload interval.

    Raises
    ------
    RetimeError
        If the stretched plan fails verification (the message says why).
    """
    T = plan.trajectory.duration
    new = plan.with_duration(retimed_duration(T, rate))
    if new.trajectory.duration == T:
        new.verified = plan.verified
        return new
    if plan.limits is None:
        raise InputError(f"{plan.where}: has no limits, so the retimed plan cannot be "
                         "re-verified")
    from ..model.request import Request

    robots = [plan.robot, *(plan.robots_at_ends() or ())]
    for robot in robots:
        report = verify(Request(robot, plan.task, plan.limits), trajectory=new.trajectory)
        if not report.passed:
            from ..model.robots.payload import payload_mass

            raise RetimeError(f"retime: T stretched from {T:.9g} s to "
                              f"{new.trajectory.duration:.9g} s fails verification at "
                              f"{payload_mass(robot):g} kg: " + "; ".join(report.reasons)
                              + " (export without retiming: the last period is shorter)")
    new.verified = True
    return new


def _recheck(plan: Plan, verify: Verifier) -> None:
    """``InputError`` when a saved plan breaks its own file's limits (a file edited by
    hand says "verified" of a plan that is not): boundary conditions, the limits on the
    verifier's dense grid and the forward simulation, as after a solve."""
    from ..model.request import Request

    for robot in [plan.robot, *(plan.robots_at_ends() or ())]:
        report = verify(Request(robot, plan.task, plan.limits), trajectory=plan.trajectory)
        if not report.passed:
            raise InputError(f"{plan.where}: the saved plan does not meet its own task and "
                             "limits (" + "; ".join(report.reasons) + "); not exported")


def sample(result, rate: float, retimed: bool = False,
           verify: Verifier | None = None) -> ControllerSamples:
    """A verified result's plan at ``rate`` Hz (optionally retimed to whole periods).

    Parameters
    ----------
    result : TrajectoryResult, SavedResult or dict
    rate : float
        Hz, in (0, 10 kHz].
    retimed : bool
        Stretch T to the next whole period and re-verify (needs ``verify``).
    verify : callable, optional
        :func:`strongarm.verify` (the files layer does not plan or verify itself).

    Returns
    -------
    ControllerSamples

    Raises
    ------
    InputError
        If the result is not a verified spline plan.
    ValueError
        For a rate outside (0, 10 kHz]; :class:`RetimeError` for a retimed plan that fails
        verification.
    """
    rate = check_rate(rate)
    plan = plan_of(result)
    if not plan.verified:
        raise InputError(f"{plan.where}: did not pass verification; only a verified plan "
                         "is exported")
    if verify is not None and plan.limits is not None:
        _recheck(plan, verify)
    if retimed:
        if verify is None:
            raise ValueError("retime re-verifies the stretched plan: pass verify="
                             "strongarm.verify")
        T = plan.trajectory.duration
        return sample_plan(retime(plan, rate, verify), rate, True, T)
    return sample_plan(plan, rate)


def export(result, path: str, rate: float, fmt: str | None = None, retimed: bool = False,
           verify: Verifier | None = None, topic: str = TOPIC) -> ControllerSamples:
    """Write a verified result's plan at ``rate`` Hz as CSV, ROS 2 YAML or a rosbag2.

    Parameters
    ----------
    result : TrajectoryResult, SavedResult or dict
    path : str
        Output file (``.csv``, ``.yaml``) or bag directory (mcap; must not exist).
    rate : float
        Hz, in (0, 10 kHz].
    fmt : {"csv", "ros2", "mcap"}, optional
        Default: from the suffix of ``path``.
    retimed : bool
        Stretch T to the next whole period and re-verify (needs ``verify``).
    verify : callable, optional
        :func:`strongarm.verify`, for ``retimed``.
    topic : str
        The bag's topic (mcap).

    Returns
    -------
    ControllerSamples
        What was written.
    """
    fmt = format_of(path, fmt)
    check_output(path, fmt)
    s = sample(result, rate, retimed, verify)
    write(s, str(path), fmt, topic)
    return s
