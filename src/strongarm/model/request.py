"""The request: one frozen statement of a planning problem (SI units).

Robot, task, limits, scene, payload (one mass or an interval), objective, splines and
horizon, validated once, whoever builds it -- the spec reader
(:meth:`strongarm.files.spec.Spec.request`), the command line, or Python::

    request = sa.Request(robot, task, limits, scene=scene, payload=8.0)
    sa.solve(request)

Every question (``solve``, ``max_payload``, ``verify``, ``plan_path`` ...) takes it as
its only positional parameter. It writes and reads itself as JSON (:meth:`to_json`,
:meth:`from_json`); :attr:`key` is the SHA-256 of its canonical JSON, the same after a
round trip, on which caches key. The rules of the defaults live here: the horizon
(:func:`default_horizon`) and the robot's own limits when none are given.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from .. import defaults
from ..errors import InputError
from .limits import Limits
from .robots.base import RobotModel
from .robots.planar import Payload, PlanarArm, PlanarLink, PlanarRR
from .scene.scene import Box, Cylinder, Scene, Sphere
from .task import Task

FORMAT = "strongarm.request/1"
OBJECTIVES = ("time", "energy", "weighted", "effort")
MIN_DURATION = 0.02  # s: the least horizon accepted (the NLP's T starts at 0.01 s)


def default_horizon(objective: str) -> float:
    """The upper bound on T (s) when none is given: :data:`~strongarm.defaults.
    EFFORT_HORIZON` for the effort objective (the effort needed keeps falling as the time
    allowed grows), else :data:`~strongarm.defaults.MAX_DURATION`."""
    return defaults.EFFORT_HORIZON if objective == "effort" else defaults.MAX_DURATION


@dataclass(frozen=True, eq=False)
class Request:
    """What is asked: an arm, a motion, its limits and what surrounds it.

    Parameters
    ----------
    robot : RobotModel
        The arm (a built-in planar arm or a URDF arm).
    task : Task
        Start and end states (rad, rad/s), and any tool poses, lines or vias. With a jerk
        or torque-rate limit, an end at rest gets zero acceleration unless given, in a task
        without poses, lines or vias (:meth:`~strongarm.model.task.Task.from_rest_smoothly`).
    limits : Limits, optional
        Actuator and joint limits (N*m, rad, rad/s, ...); default the robot's own
        (:meth:`~strongarm.model.robots.urdf.URDFRobot.default_limits`: a URDF's, and its
        vendor profile, e.g. the Panda's libfranka limits).
    scene : Scene, optional
        What the arm keeps clear of (m); None: nothing is checked.
    payload : float or (float, float), optional
        Payload mass (kg) the robot carries (at its payload frame), replacing its own; or
        an interval ``(lower, upper)`` one plan must hold for (the robot carries the
        midpoint; the torque limits hold at both ends). None: the robot's own.
    objective : {"time", "energy", "weighted", "effort"}
        What the plan minimises (:data:`strongarm.defaults.OBJECTIVE`).
    n_splines : int or sequence of int
        Cubic pieces per joint (>= 2), one value or one per joint.
    n_points : int, optional
        Constraint points on [0, T] (>= 2); default by the spline count.
    max_duration : float, optional
        Upper bound on T (s); None: :func:`default_horizon` of the objective
        (:attr:`horizon`).
    time_weight, energy_weight : float
        Weights of the ``"weighted"`` objective (>= 0).
    reserve : float, optional
        Fraction in [0, 1) of every torque limit (constant and stall) kept free for
        feedback: the plan is made and certified within ``1 - reserve`` times the
        actuators' torque limits (:meth:`Limits.reserved`), and the tracking check
        saturates at the actuators' own (0.05: 5 %). None: the reserve ``limits`` keep
        (:attr:`Limits.torque_reserve`; 0 for limits not made with one, as
        ``strongarm solve`` without ``--reserve``). After validation, :attr:`limits` are
        the reduced limits and ``reserve`` a float; ``limits.actuator()`` the full ones.
    inputs : mapping, optional
        Where the request was read from (spec file, MoveIt files, notes); carried into
        result documents, not part of :attr:`key`.

    Raises
    ------
    InputError
        For a value of the wrong type, length, sign or range (the message names it).
    """

    robot: RobotModel
    task: Task
    limits: Limits | None = None
    scene: Scene | None = field(default=None, kw_only=True)
    payload: float | tuple[float, float] | None = field(default=None, kw_only=True)
    objective: str = field(default=defaults.OBJECTIVE, kw_only=True)
    n_splines: int | tuple[int, ...] = field(default=defaults.N_SPLINES, kw_only=True)
    n_points: int | None = field(default=None, kw_only=True)
    max_duration: float | None = field(default=None, kw_only=True)
    time_weight: float = field(default=defaults.TIME_WEIGHT, kw_only=True)
    energy_weight: float = field(default=defaults.ENERGY_WEIGHT, kw_only=True)
    reserve: float | None = field(default=None, kw_only=True)
    inputs: Mapping | None = field(default=None, kw_only=True, repr=False)

    def __post_init__(self):
        set_ = object.__setattr__  # frozen: normalised once, here
        if not isinstance(self.robot, RobotModel):
            raise InputError(f"Request: robot must be a strongarm robot (sa.PlanarRR(), "
                             f"sa.example_robot(...)), got {type(self.robot).__name__}")
        if not isinstance(self.task, Task):
            raise InputError(f"Request: task must be a strongarm.Task (or sa.pose_task(...)), "
                             f"got {type(self.task).__name__}")
        if self.payload is not None:
            set_(self, "payload", _payload_value(self.payload))
            from .robots.payload import with_payload_mass

            m = self.payload if isinstance(self.payload, float) else 0.5 * sum(self.payload)
            try:
                set_(self, "robot", with_payload_mass(self.robot, m))
            except ValueError as err:
                raise InputError(f"Request: payload: {err}") from None
        if self.limits is None:
            if not hasattr(self.robot, "default_limits"):
                raise InputError(f"Request: limits are needed (robot {self.robot.name!r} has "
                                 "no limits of its own)")
            set_(self, "limits", self.robot.default_limits())
        if not isinstance(self.limits, Limits):
            raise InputError(f"Request: limits must be a strongarm.Limits (e.g. "
                             f"Limits.symmetric(torques N*m)), got {type(self.limits).__name__}")
        if self.limits.continuous_acceleration:  # no jump from rest: zero acceleration
            set_(self, "task", self.task.from_rest_smoothly())
        try:
            self.task.check_robot(self.robot)
            self.limits.check_robot(self.robot)
        except InputError:
            raise
        except ValueError as err:  # a vector of the wrong length: bad input
            raise InputError(f"Request: {err}") from None
        try:
            set_(self, "limits", self.limits if self.reserve is None
                 else self.limits.reserved(self.reserve))
        except ValueError as err:
            raise InputError(f"Request: {err}") from None
        set_(self, "reserve", float(self.limits.torque_reserve))
        if self.scene is not None and not isinstance(self.scene, Scene):
            raise InputError(f"Request: scene must be a strongarm.Scene, got "
                             f"{type(self.scene).__name__}")
        if self.objective not in OBJECTIVES:
            raise InputError(f"Request: objective must be one of {OBJECTIVES}, got "
                             f"{self.objective!r}")
        set_(self, "n_splines", _splines(self.n_splines, self.robot.dof))
        if self.n_points is not None:
            set_(self, "n_points", _integer(self.n_points, "n_points", 2))
        if self.max_duration is not None:
            v = _number(self.max_duration, "max_duration")
            if not v > MIN_DURATION:
                raise InputError(f"Request: max_duration must be a finite time > "
                                 f"{MIN_DURATION:g} s, got {self.max_duration}")
            set_(self, "max_duration", v)
        for label in ("time_weight", "energy_weight"):
            v = _number(getattr(self, label), label)
            if v < 0:
                raise InputError(f"Request: {label} must be finite and >= 0, got {v}")
            set_(self, label, v)
        if self.objective == "weighted" and self.time_weight == 0 == self.energy_weight:
            raise InputError("Request: the weighted objective needs time_weight or "
                             "energy_weight > 0")

    # ------------------------------------------------------------------ derived
    @property
    def horizon(self) -> float:
        """The upper bound on T (s): ``max_duration``, or :func:`default_horizon`."""
        return default_horizon(self.objective) if self.max_duration is None \
            else self.max_duration

    @property
    def payload_range(self) -> tuple[float, float] | None:
        """``(lower, upper)`` kg when the payload is an interval, else None."""
        return self.payload if isinstance(self.payload, tuple) else None

    def replace(self, **changes) -> Request:
        """A copy with ``changes``, validated again.

        Parameters
        ----------
        **changes
            Fields of this class and their new values.

        Returns
        -------
        Request
        """
        return replace(self, **changes)

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict:
        """JSON-ready form (``format`` :data:`FORMAT`), read back by :meth:`from_dict`.

        Returns
        -------
        dict
        """
        pr = self.payload
        return {"format": FORMAT, "robot": robot_to_dict(self.robot),
                "task": self.task.to_dict(), "limits": _plain(self.limits.to_dict()),
                "scene": None if self.scene is None else scene_to_dict(self.scene),
                "payload": list(pr) if isinstance(pr, tuple) else pr,
                "objective": self.objective,
                "n_splines": list(self.n_splines) if isinstance(self.n_splines, tuple)
                else self.n_splines,
                "n_points": self.n_points, "max_duration": self.max_duration,
                "time_weight": self.time_weight, "energy_weight": self.energy_weight,
                **({"reserve": self.reserve} if self.reserve else {}),
                "inputs": None if self.inputs is None else _plain(dict(self.inputs))}

    @classmethod
    def from_dict(cls, d: Mapping, *, robot: RobotModel | None = None,
                  scene: Scene | None = None) -> Request:
        """The request of a :meth:`to_dict` form.

        Parameters
        ----------
        d : mapping
        robot, scene : optional
            Objects already built from ``d["robot"]`` and ``d["scene"]`` (a cache's), used
            instead of building them again.

        Returns
        -------
        Request

        Raises
        ------
        InputError
            Naming the field that is missing or malformed.
        """
        if not isinstance(d, Mapping) or d.get("format") != FORMAT:
            got = d.get("format") if isinstance(d, Mapping) else type(d).__name__
            raise InputError(f"request: format must be {FORMAT!r}, got {got!r}")
        known = {f.name for f in fields(cls)} | {"format"}
        unknown = sorted(set(d) - known)
        if unknown:
            raise InputError(f"request: unknown field(s) {unknown}; expected {sorted(known)}")
        for key in ("robot", "task"):
            if key not in d:
                raise InputError(f"request: field {key!r} is missing")
        try:
            robot = robot_from_dict(d["robot"]) if robot is None else robot
            task = Task.from_dict(d["task"])
            limits = None if d.get("limits") is None else Limits.from_dict(d["limits"])
            if scene is None and d.get("scene") is not None:
                scene = scene_from_dict(d["scene"])
        except InputError:
            raise
        except KeyError as err:
            raise InputError(f"request: a field is missing: {err}") from None
        except (TypeError, ValueError, AttributeError) as err:
            raise InputError(f"request: {err}") from None
        payload = d.get("payload")
        n = d.get("n_splines", defaults.N_SPLINES)
        return cls(robot, task, limits, scene=scene,
                   payload=tuple(payload) if isinstance(payload, list) else payload,
                   objective=d.get("objective", defaults.OBJECTIVE),
                   n_splines=tuple(n) if isinstance(n, list) else n,
                   n_points=d.get("n_points"), max_duration=d.get("max_duration"),
                   time_weight=d.get("time_weight", defaults.TIME_WEIGHT),
                   energy_weight=d.get("energy_weight", defaults.ENERGY_WEIGHT),
                   reserve=d.get("reserve"), inputs=d.get("inputs"))

    def to_json(self, indent: int | None = None) -> str:
        """This request as JSON text (:meth:`to_dict`).

        Parameters
        ----------
        indent : int, optional
            As for :func:`json.dumps`; None: one line.

        Returns
        -------
        str
        """
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    @classmethod
    def from_json(cls, text: str) -> Request:
        """The request of :meth:`to_json` text.

        Parameters
        ----------
        text : str

        Returns
        -------
        Request
        """
        try:
            data = json.loads(text)
        except (ValueError, RecursionError) as err:
            raise InputError(f"request: not valid JSON ({err})") from None
        return cls.from_dict(data)

    @property
    def key(self) -> str:
        """SHA-256 (hex) of the canonical JSON of everything that states the problem
        (:meth:`to_dict` but ``inputs``; a URDF by its text): equal requests, equal keys,
        across a JSON round trip."""
        d = self.to_dict()
        d.pop("inputs")
        urdf = d["robot"].get("urdf")
        if urdf is not None and not str(urdf).startswith("example:"):
            d["robot"]["urdf"] = hashlib.sha256(Path(urdf).read_bytes()).hexdigest()
        text = json.dumps(d, sort_keys=True, separators=(",", ":"), allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()

    def __eq__(self, other) -> bool:
        if not isinstance(other, Request):
            return NotImplemented
        try:
            return self.key == other.key
        except InputError:  # a robot that cannot be written: the same object only
            return self is other

    __hash__ = None  # mutable members (arrays): compare by key, never hash in a set


# ---------------------------------------------------------------------- checks
def _number(v, label: str) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError, OverflowError):
        x = math.nan
    if isinstance(v, bool) or not math.isfinite(x):
        raise InputError(f"Request: {label} must be a finite number, got {v!r}")
    return x


def _integer(v, label: str, minimum: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < minimum:
        raise InputError(f"Request: {label} must be an integer >= {minimum}, got {v!r}")
    return int(v)


def _splines(n, dof: int) -> int | tuple[int, ...]:
    if isinstance(n, Sequence | np.ndarray) and not isinstance(n, str):
        vals = tuple(_integer(v, "n_splines", 2) for v in n)
        if len(vals) not in (1, dof):
            raise InputError(f"Request: n_splines needs 1 or {dof} values (one per joint), "
                             f"got {len(vals)}")
        return vals[0] if len(vals) == 1 else vals
    return _integer(n, "n_splines", 2)


def _payload_value(p) -> float | tuple[float, float]:
    top = defaults.MAX_PAYLOAD_KG
    if isinstance(p, Sequence | np.ndarray) and not isinstance(p, str):
        if len(p) != 2:
            raise InputError(f"Request: payload must be a mass (kg) or an interval (lower, "
                             f"upper), got {len(p)} values")
        lo, hi = (_number(v, "payload") for v in p)
        if not 0 <= lo <= hi <= top:
            raise InputError(f"Request: payload interval must satisfy 0 <= lower <= upper "
                             f"<= {top:g} kg, got {list(p)}")
        return lo, hi
    m = _number(p, "payload")
    if not 0 <= m <= top:
        raise InputError(f"Request: payload must be >= 0 kg and at most {top:g} kg, got {p}")
    return m


def _plain(v) -> Any:
    """``v`` with arrays and tuples as lists, numpy scalars as Python ones."""
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, list | tuple | np.ndarray):
        return [_plain(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, Path):
        return str(v)
    return v


# ---------------------------------------------------------------------- robots
def _payload_dict(p: Payload | None) -> dict | None:
    if p is None:
        return None
    return {"mass": float(p.mass), "offset": _plain(p.offset), "inertia": _plain(p.inertia),
            "frame": p.frame}


def _payload_of(d: Mapping | None) -> Payload | None:
    if d is None:
        return None
    inertia = d.get("inertia", 0.0)
    inertia = float(inertia) if np.ndim(inertia) == 0 else tuple(map(tuple, inertia))
    return Payload(float(d["mass"]), tuple(d.get("offset", (0.0, 0.0, 0.0))), inertia,
                   d.get("frame"))


def _urdf_source(path: str) -> str:
    """``example:<name>`` for an example-robot-data URDF (the same on every machine),
    else the path."""
    from .robots.urdf import EXAMPLE_ROBOTS

    for name, rel in EXAMPLE_ROBOTS.items():
        if path.endswith("/" + rel) and "example-robot-data" in path:
            return f"example:{name}"
    return path


def robot_to_dict(robot: RobotModel) -> dict:
    """A built-in planar arm by its parameters, a URDF arm by its source (example name
    or path), joints, locked joints, payload, gravity and name.

    Parameters
    ----------
    robot : RobotModel

    Returns
    -------
    dict

    Raises
    ------
    InputError
        For a robot class of neither kind.
    """
    if type(robot) is PlanarRR:
        m, length, gravity, inertia = robot._init_args
        return {"kind": "planar_rr", "payload_mass": float(m), "link2_length": float(length),
                "gravity": float(gravity), "payload_inertia": float(inertia)}
    if type(robot) is PlanarArm:
        links, payload, gravity, names, name = robot._init_args
        return {"kind": "planar", "links": [vars(link) | {} for link in links],
                "payload": _payload_dict(payload), "gravity": float(gravity),
                "joint_names": None if names is None else list(names), "name": name}
    from .robots.urdf import URDFRobot

    if type(robot) is URDFRobot:
        path, joints, fixed, payload, gravity, name = robot._init_args
        return {"kind": "urdf", "urdf": _urdf_source(path),
                "joints": None if joints is None else list(joints),
                "fixed": None if fixed is None else {k: float(v) for k, v in fixed.items()},
                "payload": _payload_dict(payload),
                "gravity": None if gravity is None else list(gravity), "name": name}
    raise InputError(f"robot {robot.name!r} ({type(robot).__name__}) cannot be written in a "
                     "request: only the built-in planar arms and URDF arms can")


def robot_from_dict(d: Mapping) -> RobotModel:
    """The robot of a :func:`robot_to_dict` form.

    Parameters
    ----------
    d : mapping

    Returns
    -------
    RobotModel
    """
    kind = d.get("kind") if isinstance(d, Mapping) else None
    if kind == "planar_rr":
        return PlanarRR(d["payload_mass"], d["link2_length"], d["gravity"],
                        d["payload_inertia"])
    if kind == "planar":
        return PlanarArm([PlanarLink(**link) for link in d["links"]],
                         _payload_of(d.get("payload")), d["gravity"], d.get("joint_names"),
                         d.get("name", "planar"))
    if kind == "urdf":
        from .robots.urdf import URDFRobot, example_robot_urdf

        src = str(d["urdf"])
        path = example_robot_urdf(src.split(":", 1)[1]) if src.startswith("example:") \
            else Path(src)
        if not Path(path).is_file():
            raise InputError(f"request robot: URDF file {str(path)!r} does not exist")
        return URDFRobot(path, d.get("joints"), d.get("fixed"), _payload_of(d.get("payload")),
                         d.get("gravity"), d.get("name"))
    raise InputError(f"request robot: kind must be 'planar_rr', 'planar' or 'urdf', got "
                     f"{kind!r}")


# ---------------------------------------------------------------------- scenes
_SHAPES = {"box": Box, "sphere": Sphere, "cylinder": Cylinder}


def _shape_dict(o) -> dict:
    return {"shape": type(o).__name__.lower()} | {
        f.name: _plain(getattr(o, f.name)) for f in fields(o)}


def _shape_of(d: Mapping):
    kind = d.get("shape")
    if kind not in _SHAPES:
        raise InputError(f"request scene: object shape must be one of {sorted(_SHAPES)}, got "
                         f"{kind!r}")
    args = {k: tuple(v) if isinstance(v, list) else v for k, v in d.items() if k != "shape"}
    return _SHAPES[kind](**args)


def scene_to_dict(scene: Scene) -> dict:
    """A scene by its objects and settings (m, rad), read back by :func:`scene_from_dict`.

    Parameters
    ----------
    scene : Scene

    Returns
    -------
    dict
    """
    widths = scene.widths.items() if isinstance(scene.widths, Mapping) else scene.widths
    return {"floor": scene.floor, "margin": scene.margin,
            "mount": None if scene.mount is None else list(scene.mount),
            "allow": [list(p) for p in scene.allow],
            "boxes": [_shape_dict(o) for o in scene.boxes],
            "spheres": [_shape_dict(o) for o in scene.spheres],
            "cylinders": [_shape_dict(o) for o in scene.cylinders],
            "payload": None if scene.payload is None else _shape_dict(scene.payload),
            "self_collision": scene.self_collision, "width": scene.width,
            "widths": [[k, float(v)] for k, v in widths]}


def scene_from_dict(d: Mapping) -> Scene:
    """The scene of a :func:`scene_to_dict` form.

    Parameters
    ----------
    d : mapping

    Returns
    -------
    Scene
    """
    return Scene(floor=d.get("floor"), margin=d["margin"],
                 mount=None if d.get("mount") is None else tuple(d["mount"]),
                 allow=tuple(tuple(p) for p in d.get("allow", ())),
                 boxes=tuple(_shape_of(o) for o in d.get("boxes", ())),
                 spheres=tuple(_shape_of(o) for o in d.get("spheres", ())),
                 cylinders=tuple(_shape_of(o) for o in d.get("cylinders", ())),
                 payload=None if d.get("payload") is None else _shape_of(d["payload"]),
                 self_collision=bool(d.get("self_collision", True)),
                 width=d["width"], widths=tuple((k, v) for k, v in d.get("widths", ())))
