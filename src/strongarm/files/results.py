"""Result files: reading them back, checked against their format, as result objects.

:func:`load_result` reads a JSON file written by ``TrajectoryResult.save`` (or
``strongarm solve --out``, format ``strongarm.trajectory/1``) or by the baselines
(``strongarm.effort_bound/1``, time-optimal results) and returns a :class:`SavedResult`
with the same field names as a fresh result (``success``, ``duration``, ``t``, ``q``,
``qd``, ``qdd``, ``tau``, ...). :func:`check_document` validates a result document
against its format's schema (:mod:`strongarm.files.schema`) and then what the types cannot
say, so display code never meets a malformed one: every error names the field and the
file.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
from scipy.optimize import OptimizeResult

from ..defaults import MAX_RESULT_BYTES
from ..errors import InputError
from ..model.limits import Limits
from ..model.spline import SplineTrajectory
from ..model.task import Task
from .plans import TRAJECTORY_FORMAT
from .schema import PAYLOAD_FORMAT, Baseline, typed
from .validate import check_numbers, json_entry, read_text

SAMPLE_KEYS = ("t", "q", "qd", "qdd", "tau")
ARC_KINDS = ("upper", "lower", "interior")


def read_document(path: str, label: str = "result") -> dict:
    """The JSON object in ``path``; errors name ``label`` and the file. Every number must
    be representable as a float (a JSON integer of 400 digits is not); whether every one
    is finite is :func:`check_document`'s ``all_finite``.

    Raises
    ------
    InputError
        If the file is missing, not a file, larger than
        :data:`~strongarm.defaults.MAX_RESULT_BYTES`, not valid JSON, or not an object.
    """
    if not os.path.exists(path):
        raise InputError(f"{label}: file {path!r} does not exist")
    if not os.path.isfile(path):
        raise InputError(f"{label}: {path!r} is not a file")
    text = read_text(path, f"{label}: {path!r}", "result file", MAX_RESULT_BYTES)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"{label}: {path!r} is not valid JSON ({err})") from None
    except ValueError as err:  # an integer of more than 4300 digits
        raise InputError(f"{label}: {path!r} is not valid JSON "
                         f"({str(err).splitlines()[0][:120]})") from None
    except RecursionError:
        raise InputError(f"{label}: {path!r} is nested too deeply to be a result") from None
    if not isinstance(data, dict):
        raise InputError(f"{label}: {path!r} does not hold a JSON object (a strongarm "
                         f"result)")
    check_numbers(data, f"{label}: {path!r}", json_entry, finite=False, max_nodes=None)
    return data


def _array(data: dict, key: str, where: str, ndim: int) -> np.ndarray:
    """A sample field as an array (its numbers are the schema's; the rows' lengths and
    the dimension are checked here)."""
    v = data.get(key)
    if not isinstance(v, list):
        raise InputError(f"{where}: field {key!r} must be a list of numbers"
                         + (" (one row per time)" if ndim == 2 else "")
                         + f", got {type(v).__name__}")
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{where}: field {key!r} must hold numbers only"
                         + (" in rows of equal length" if ndim == 2 else "")) from None
    if v and a.ndim != ndim:
        raise InputError(f"{where}: field {key!r} must be {ndim}-dimensional, got shape "
                         f"{a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{where}: field {key!r} holds NaN or infinite values")
    return a


def _check_baseline(doc: Baseline, data: dict, where: str) -> None:
    """What a baseline's types cannot say: switching times and arcs within
    [0, ``duration``], switching times in order, ``mesh_history`` as [N, value] pairs, the
    nodes of the direct solution and of the candidates as arrays."""
    dur = doc.duration
    top = dur * (1 + 1e-9) + 1e-12 if dur is not None else math.inf
    switches = getattr(doc, "switch_times", None)
    if switches and not any(isinstance(v, list) for v in switches):
        switches = [switches]  # one sequence for all joints (older stand-ins)
    for times in switches or []:
        times = times if isinstance(times, list) else [times]
        if np.any(np.diff(times) < 0) or any(not 0 <= t <= top for t in times):
            raise InputError(f"{where}: field 'switch_times' must hold, per joint, times "
                             f"from 0 to 'duration' ({data.get('duration')} s) in "
                             "increasing order")
    for joint in getattr(doc, "arcs", None) or []:
        if any(not 0 <= a <= b <= top for a, b, _ in joint):
            raise InputError(f"{where}: field 'arcs' must hold, per joint, [start, end, kind] "
                             f"with 0 <= start <= end <= duration (s) and kind one of "
                             f"{', '.join(ARC_KINDS)}")
    if any(len(row) != 2 for row in doc.mesh_history):
        raise InputError(f"{where}: field 'mesh_history' must hold [N, value] pairs")
    nodes = [] if getattr(doc, "direct", None) is None else [("direct", data["direct"])]
    nodes += [(f"candidates[{k}]", c) for k, c in enumerate(
        data["candidates"] if getattr(doc, "candidates", None) else [])]
    for key, d in nodes:
        for sub in ("t", "q", "qd"):
            if sub in d:
                _array(d, sub, f"{where}, field {key!r}", 1 if sub == "t" else 2)


def _samples(data: dict, doc, where: str, need_samples: bool) -> tuple[dict, int | None]:
    """The sample arrays of a typed document and its joint count: ``t`` from 0 to
    ``duration``, strictly increasing, one row per time and one column per joint."""
    out = {}
    t = _array(data, "t", where, 1) if ("t" in data or need_samples) else None
    if t is not None:
        out["t"] = t
        if need_samples and t.size < 2:
            raise InputError(f"{where}: result has no trajectory samples (t is empty: the "
                             "solve found no trajectory)")
        if t.size >= 2:
            if t[0] != 0.0 or np.any(np.diff(t) <= 0):
                raise InputError(f"{where}: field 't' must start at 0 s and increase "
                                 "strictly")
            dur = getattr(doc, "duration", None)
            if dur is not None:
                if dur <= 0:
                    raise InputError(f"{where}: field 'duration' must be a time > 0 s, got "
                                     f"{dur!r}")
                if abs(t[-1] - dur) > 1e-9 * max(1.0, dur):
                    raise InputError(f"{where}: field 't' must end at 'duration' "
                                     f"({dur} s), ends at {t[-1]} s")
    dof = None
    for key in SAMPLE_KEYS[1:]:
        if key not in data and not (need_samples and key == "q"):
            continue
        a = _array(data, key, where, 2)
        if t is not None and t.size and a.shape[0] != t.size:
            raise InputError(f"{where}: field {key!r} needs one row per time ({t.size}), has "
                             f"{a.shape[0]}")
        if a.size:
            dof = a.shape[1] if dof is None else dof
            if a.shape[1] != dof:
                raise InputError(f"{where}: field {key!r} has {a.shape[1]} columns, the "
                                 f"others {dof}")
        out[key] = a
    return out, dof


def check_document(data: dict, where: str = "result", need_samples: bool = True,
                   all_finite: bool = False) -> dict:
    """Check a result document against its format's schema
    (:mod:`strongarm.files.schema`), then what the types cannot say; returns the sample
    arrays ``{t, q, qd, qdd, tau}`` (those present; ``t`` and ``q`` required when
    ``need_samples``). A payload answer's own fields are checked, then its trajectory.

    Parameters
    ----------
    data : dict
        The document.
    where : str
        Names it in error messages.
    need_samples : bool
        Require ``t`` and ``q``.
    all_finite : bool
        Then every number anywhere in it must be finite (a document read from a file,
        where the writer stores null for what has no value; a fresh result's own dict
        may hold an infinity).

    Returns
    -------
    dict

    Raises
    ------
    InputError
        Naming the first field that is missing, of the wrong type or shape, non-finite,
        or inconsistent (``t`` from 0 to ``duration``, strictly increasing; each other
        sample field one row per time and one column per joint; switching times and
        arcs within [0, ``duration``]; one joint count across samples, task, limits,
        knots and robot).
    """
    if not isinstance(data, dict):
        raise InputError(f"{where}: must be a JSON object (a strongarm result)")
    if data.get("format") == PAYLOAD_FORMAT:  # its own fields, then its plan's
        typed(data | {"trajectory": None}, where)
        if not isinstance(data.get("trajectory"), dict):
            raise InputError(f"{where}: the payload result has no trajectory (no payload was "
                             "found)")
        out = check_document(data["trajectory"], f"{where} (trajectory)", need_samples,
                             all_finite)
        if all_finite:
            check_numbers(data, where, json_entry, max_nodes=None)
        return out
    doc = typed(data, where)
    out, dof = _samples(data, doc, where, need_samples)
    robot = data.get("robot")  # an object, but the tracking document's names the robot
    links = robot.get("links") if isinstance(robot, dict) else None
    if links is not None and not (isinstance(links, list) and all(
            isinstance(k, dict) and all(isinstance(k.get(f, 0.0), int | float)
                                        and not isinstance(k.get(f, 0.0), bool)
                                        for f in ("length", "mass")) for k in links)):
        raise InputError(f"{where}: field 'robot.links' must be a list of objects with "
                         f"numeric 'length' (m) and 'mass' (kg)")
    if isinstance(doc, Baseline):
        _check_baseline(doc, data, where)
    _check_dimensions(data, where, dof)
    if all_finite:  # after the checks above, which name their fields in their own terms
        check_numbers(data, where, json_entry, max_nodes=None)
    return out


def _check_dimensions(data: dict, where: str, dof: int | None) -> None:
    """One joint count across the document: the samples' columns, the task's vectors,
    the limits', the knots' rows and the robot's joints (a hand-edited file that mixes
    arms would export or be viewed as neither)."""
    counts: list[tuple[str, int]] = [] if dof is None else [("the samples 'q'", dof)]

    def add(label: str, v) -> None:
        if isinstance(v, list) and v:
            counts.append((label, len(v)))

    for part, keys in (("task", ("start_position", "end_position", "start_velocity",
                                 "end_velocity", "start_acceleration", "end_acceleration")),
                       ("limits", ("torque_lower", "torque_upper", "stall_torque",
                                   "no_load_speed", "position_lower", "position_upper",
                                   "max_velocity", "max_acceleration", "max_jerk",
                                   "max_torque_rate")),
                       ("robot", ("joint_names", "links"))):
        d = data.get(part)
        for k in keys if isinstance(d, dict) else ():
            add(f"field '{part}': {k}", d.get(k))
    if data.get("format") == TRAJECTORY_FORMAT:  # a baseline's rows are other things
        for k in ("knots", "knot_times", "n_splines"):
            add(f"field {k!r}", data.get(k))
    for label, n in counts[1:]:
        if n != counts[0][1]:
            raise InputError(f"{where}: {label} gives {n} joints, {counts[0][0]} "
                             f"{counts[0][1]}: the document does not describe one arm")


def scene_of(data: dict, where: str = "result"):
    """The scene a result was planned in: its ``scene`` field (written by ``strongarm
    solve``, :meth:`Scene.to_dict` plus the certificate's ``geometry``), rebuilt.

    Parameters
    ----------
    data : dict
        A result document; a payload answer's trajectory is looked in.
    where : str
        Names the result in error messages.

    Returns
    -------
    Scene or None
        None when the result has no scene (planned without one, or saved by a version
        that did not record it).

    Raises
    ------
    InputError
        If the field is malformed (the message names the entry).
    """
    from ..model.scene.scene import DEFAULT_MARGIN, DEFAULT_WIDTH, Box, Cylinder, Scene, Sphere

    if isinstance(data, dict) and data.get("format") == PAYLOAD_FORMAT:
        data = data.get("trajectory") or {}
    d = data.get("scene") if isinstance(data, dict) else None
    if d is None:
        return None
    label = f"{where}: field 'scene'"
    if not isinstance(d, dict):
        raise InputError(f"{label} must be an object, got {type(d).__name__}")
    kinds = {"box": Box, "sphere": Sphere, "cylinder": Cylinder}

    def shape(o, what: str):
        if not isinstance(o, dict) or o.get("shape") not in kinds:
            raise InputError(f"{label}: {what} must be an object with 'shape' one of "
                             f"{', '.join(kinds)}, got {o!r}")
        try:
            return kinds[o["shape"]](**{k: v for k, v in o.items() if k != "shape"})
        except TypeError as err:
            raise InputError(f"{label}: {what}: {err}") from None

    try:
        obstacles = [shape(o, f"obstacles[{i}]")
                     for i, o in enumerate(d.get("obstacles") or [], start=1)]
        pay = d.get("payload_shape")
        payload = None if pay is None else shape(pay, "payload_shape")
        return Scene(floor=d.get("floor_m"), margin=d.get("margin_m", DEFAULT_MARGIN),
                     mount=d.get("mount"), allow=tuple(tuple(p) for p in d.get("allow") or ()),
                     boxes=tuple(o for o in obstacles if isinstance(o, Box)),
                     spheres=tuple(o for o in obstacles if isinstance(o, Sphere)),
                     cylinders=tuple(o for o in obstacles if isinstance(o, Cylinder)),
                     payload=payload, self_collision=d.get("self_collision", True),
                     width=d.get("width_m", DEFAULT_WIDTH), widths=d.get("widths_m") or {})
    except InputError as err:
        if str(err).startswith(label):
            raise
        raise InputError(f"{label}: {err}") from None
    except TypeError as err:
        raise InputError(f"{label}: {err}") from None


class SavedResult(OptimizeResult):
    """A result read back from its JSON file by :func:`load_result`.

    Attributes
    ----------
    success, status, message, duration, fun, limit_scale
        As in the file (``fun``: the objective, when the file has it).
    t, q, qd, qdd, tau : ndarray
        The file's samples (s, rad, rad/s, rad/s^2, N*m).
    task : Task or None
    limits : Limits or None
    trajectory : SplineTrajectory or None
        Rebuilt from the knots, when the file has them (trajectory results).
    data : dict
        The document itself.
    path : str
    """

    def __repr__(self) -> str:
        state = "verified" if self.get("success") else "not verified"
        return (f"<SavedResult {state}: T = {self.get('duration')} s, "
                f"{len(self.get('t', []))} samples, from {self.get('path')!r}>")

    def to_dict(self, samples: int | None = None) -> dict:
        """The document (``samples`` is ignored: the file's samples are kept).

        Parameters
        ----------
        samples : int, optional
            Ignored.

        Returns
        -------
        dict
        """
        return self.data

    def save(self, path: str) -> None:
        """Write the document again, atomically.

        Parameters
        ----------
        path : str
            Output file (``.json``).
        """
        from .atomic import write_json

        write_json(str(path), self.data)

    def sample(self, k: int | None = None, *, rate: float | None = None,
               retime: bool = False, verify=None) -> dict:
        """The plan's samples at a controller's ``rate`` (Hz), evaluated on the spline
        itself (:mod:`strongarm.files.exports`); ``k`` evenly spaced ones otherwise.

        Parameters
        ----------
        k : int, optional
            Number of evenly spaced samples from 0 to T (>= 2).
        rate : float, optional
            Hz, in (0, 10 kHz]: t = k / rate, then a last sample at T.
        retime : bool
            Stretch T to the next whole period and re-verify (needs ``verify``).
        verify : callable, optional
            :func:`strongarm.verify`, for ``retime``.

        Returns
        -------
        dict
            ``t`` (s), ``q`` (rad), ``qd`` (rad/s), ``qdd`` (rad/s^2), ``tau`` (N*m).
        """
        from .exports import sample
        from .plans import plan_of

        if (k is None) == (rate is None):
            raise ValueError("give the number of samples k or a rate (Hz)")
        if rate is not None:
            return sample(self, rate, retime, verify).as_dict()
        if int(k) != k or k < 2:
            raise ValueError(f"samples must be an integer >= 2, got {k}")
        plan = plan_of(self)
        t = np.linspace(0.0, plan.trajectory.duration, int(k))
        q, qd, qdd = plan.trajectory.states(t)
        return {"t": t, "q": q, "qd": qd, "qdd": qdd,
                "tau": plan.robot.inverse_dynamics(q, qd, qdd)}

    def export(self, path: str, rate: float, format: str | None = None,
               retime: bool = False, verify=None, topic: str | None = None):
        """Write the verified plan at a controller's ``rate`` (Hz) as CSV, ROS 2 YAML or
        a rosbag2 (:mod:`strongarm.files.exports`).

        Parameters
        ----------
        path : str
            ``.csv`` / ``.yaml`` file, or a new bag directory (``format="mcap"``).
        rate : float
            Hz, in (0, 10 kHz].
        format : {"csv", "ros2", "mcap"}, optional
            Default: from the suffix of ``path``.
        retime : bool
            Stretch T to the next whole period and re-verify (needs ``verify``).
        verify : callable, optional
            :func:`strongarm.verify`, for ``retime``.
        topic : str, optional
            The bag's topic.

        Returns
        -------
        ControllerSamples
            What was written.
        """
        from .exports import TOPIC, export

        return export(self, path, rate, format, retime, verify, topic or TOPIC)


def as_document(result, where: str = "result") -> dict:
    """A result object's JSON form, or a result document itself, checked.

    Parameters
    ----------
    result : TrajectoryResult, SavedResult, TimeOptimalResult or dict
        Anything with ``to_dict()``, or its JSON form.
    where : str
        Names the result in error messages.

    Returns
    -------
    dict
        The document (validated by :func:`check_document`).
    """
    data = result.to_dict() if hasattr(result, "to_dict") else result
    check_document(data, where)
    return data


def load_result(path: str) -> SavedResult:
    """Read a result file (``strongarm solve --out``, ``TrajectoryResult.save``, the
    baselines' JSON) back as a result object.

    Parameters
    ----------
    path : str
        The JSON file.

    Returns
    -------
    SavedResult

    Raises
    ------
    InputError
        If the file is not a well-formed strongarm result (the message names the field).
    """
    return result_of_document(read_document(path), f"result file {path!r}", str(path))


def result_of_document(data: dict, where: str = "result", path: str | None = None
                       ) -> SavedResult:
    """A result document already in memory (a service's answer, say) as a result object,
    with :func:`load_result`'s checks.

    Parameters
    ----------
    data : dict
        The JSON object.
    where : str
        Names the document in error messages.
    path : str, optional
        Where it came from (the result's ``path``).

    Returns
    -------
    SavedResult

    Raises
    ------
    InputError
        If ``data`` is not a well-formed strongarm result (the message names the field).
    """
    if not isinstance(data, dict):
        raise InputError(f"{where}: not a JSON object (a strongarm result)")
    arrays = check_document(data, where, need_samples=False, all_finite=True)
    task = limits = traj = None
    try:
        if isinstance(data.get("task"), dict):
            task = Task.from_dict(data["task"])
        if isinstance(data.get("limits"), dict):
            limits = Limits.from_dict(data["limits"])
    except (TypeError, ValueError, OverflowError) as err:
        raise InputError(f"{where}: {err}") from None
    knots = data.get("knots")
    if task is not None and isinstance(knots, list) and data.get("duration"):
        try:
            traj = SplineTrajectory(task.start_position, task.start_velocity,
                                    task.end_position, task.end_velocity, knots,
                                    float(data["duration"]))
        except (TypeError, ValueError, OverflowError) as err:
            raise InputError(f"{where}: fields 'knots'/'duration' do not describe a "
                             f"trajectory of its task ({err})") from None
    return SavedResult(
        success=bool(data.get("success", False)), status=data.get("status"),
        message=data.get("message", ""), duration=data.get("duration"),
        fun=data.get("fun", data.get("duration")), limit_scale=data.get("limit_scale"),
        task=task, limits=limits, trajectory=traj, data=data, path=path,
        **{k: arrays.get(k, np.zeros(0)) for k in SAMPLE_KEYS})
