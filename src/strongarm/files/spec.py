"""TOML spec files: robot, payload, limits, task and solver settings, no code needed.

Example (see ``examples/``)::

    [robot]
    urdf = "example:ur5"          # a path relative to this file, or example:<name>
    joints = ["shoulder_pan_joint", ...]   # optional, default all 1-dof joints
    gravity = [0.0, 0.0, -9.81]   # m/s^2, optional
    fixed = { finger_joint = 0.0 } # rad or m, locked joints, optional
    # or: builtin = "planar_rr" (with optional link2_length, m)

    [robot.payload]               # optional
    mass = 8.0                    # kg; or [7.5, 8.5]: a plan certified for every mass
                                  # between (it carries the midpoint; inertia is its)
    frame = "tool0"               # frame name (URDF; default: the last moving joint's
                                  # link, e.g. the UR5's wrist_3_link, not tool0); the tip
                                  # for built-in arms
    offset = [0.0, 0.0, 0.05]     # m, in that frame
    inertia = 0.0                 # kg*m^2: scalar (isotropic) or 3x3
    shape = { box = [0.1, 0.1, 0.1] }   # optional, m (or { sphere = 0.05 }): checked
                                  # against the scene and the arm like a link

    [scene]                       # optional: what the arm must keep clear of (m, rad)
    moveit = "scene0001.yaml"     # optional: a MoveIt PlanningScene (path relative to this
                                  # file) whose box/cylinder/sphere objects and allowed pairs
                                  # join this table's (strongarm.files.moveit)
    floor = -0.35                 # height of the plane under the arm, along -gravity
    margin = 0.01                 # clearance every checked body keeps (default 0.01)
    mount = ["base_link", "shoulder_link"]  # not checked against the scene (default:
                                  # the root link; the first moving link skips only the
                                  # floor, what the base stands on and what it cannot reach)
    allow = [["link_a", "link_b"]]   # pairs never checked
    self_collision = true         # links two or more joints apart (default true)
    [[scene.boxes]]               # also [[scene.spheres]] (center, radius) and
    center = [0.0, 0.0, -0.18]    # [[scene.cylinders]] (center, radius, length, rpy)
    size = [0.16, 0.16, 0.34]     # full edge lengths; optional rpy, name

    [limits]                      # N*m unless noted; one value per joint. Optional for a
                                  # URDF arm: its URDF's effort, velocity and position
                                  # limits serve for every kind not given here
    torque = [150, 150, 150, 28, 28, 28]   # symmetric, or torque_lower/torque_upper,
                                           # or percent_of_static = [50, 75]
    stall_torque = [...]          # optional torque-speed line, N*m
    no_load_speed = [...]         # rad/s
    max_velocity = [...]          # rad/s;  max_acceleration rad/s^2; max_jerk rad/s^3
    max_torque_rate = [...]       # N*m/s (|d tau/dt|, e.g. libfranka's 1000)
    profile = "none"              # a URDF arm's vendor profile ("auto": the Panda's
                                  # libfranka acceleration/jerk/torque-rate limits)
    position_lower = [...]        # rad;    position_upper
    moveit = "joint_limits.yaml"  # optional, MoveIt's (files.moveit_limits; path relative to
                                  # this file): under these keys, over the URDF's

    [task]
    name = "pick"
    start_position = [...]        # rad; end_position; start_velocity, end_velocity rad/s
    # or, for a URDF arm, tool poses in place of either posture (m, rad, base frame;
    # strongarm.model.posetask finds the postures by inverse kinematics):
    # start_pose = { frame = "tool0", position = [x, y, z], rpy = [r, p, y] }
    #              (or quaternion = [x, y, z, w]); end_pose likewise
    # retreat = { direction = [0, 0, 1], distance = 0.05 }    # m, after the start
    # approach = { direction = [0, 0, -1], distance = 0.05 }  # m, before the end
    #              (optional tolerance = 0.001 m, angle_tolerance = 0.0175 rad)
    # [[task.via]] position = [...] (rad) or pose = { ... }: passed through, in order
    # or: moveit = "request0001.yaml", a MoveIt MotionPlanRequest (path relative to this
    # file) instead of start_position/end_position: its start state's other joints lock
    # the URDF's joints (replacing [robot] fixed; clamped to the URDF's limits, with a note)

    [solve]                       # optional; command-line options override these
    splines = 6
    points = 100
    starts = 20
    objective = "time"            # time | energy | weighted
    init = "continuation"
    max_duration = 10.0           # s
    reserve = 5                   # % of every torque limit kept free for feedback (0 <= P < 100)
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..defaults import MAX_LENGTH_M, MAX_PAYLOAD_KG
from ..errors import InputError
from ..model.limits import Limits
from ..model.robots.base import RobotModel
from ..model.robots.planar import Payload, PlanarRR
from ..model.scene.scene import Scene, payload_shape
from ..model.task import Task, as_vector
from .moveit_limits import spec_moveit_limits
from .speclimits import spec_limits
from .validate import brief, check_keys, check_numbers, number, read_text, toml_entry

ROBOT_KEYS = {"urdf", "joints", "gravity", "fixed", "builtin", "link2_length", "payload", "name"}
PAYLOAD_KEYS = {"mass", "frame", "offset", "inertia", "shape"}
TASK_KEYS = {"name", "start_position", "end_position", "start_velocity", "end_velocity",
             "start_acceleration", "end_acceleration", "moveit", "start_pose", "end_pose",
             "retreat", "approach", "via"}
GEOMETRIC_KEYS = {"start_pose", "end_pose", "retreat", "approach", "via"}  # not per joint
SOLVE_KEYS = {"splines", "points", "starts", "objective", "init", "max_duration", "seed",
              "solver", "time_weight", "energy_weight", "reserve"}


@dataclass
class Spec:
    """A parsed spec file."""

    path: Path
    robot: RobotModel
    limits: Limits
    task: Task
    solve: dict = field(default_factory=dict)
    payload_range: tuple[float, float] | None = None  # kg: mass = [lower, upper]
    scene: Scene | None = None  # the [scene] section (and the payload's shape)
    notes: tuple[str, ...] = ()  # what reading the MoveIt files changed or left out
    moveit: dict = field(default_factory=dict)  # the MoveIt files read: scene, request

    def inputs(self) -> dict:
        """What a result says it was read from: this file, the MoveIt files, the notes
        (:attr:`strongarm.nlp.problem.TrajectoryProblem.inputs`)."""
        return {"spec": str(self.path), "notes": list(self.notes),
                "moveit": dict(self.moveit)}

    def request(self, **changes):
        """The request this spec states: robot, task, limits, scene, payload (interval)
        and its ``[solve]`` section's splines, points, objective, max_duration and
        weights, with ``changes`` (:class:`~strongarm.model.request.Request` fields) in
        their place; it carries :meth:`inputs`, so its results write the document
        ``strongarm solve SPEC --out`` writes.

        Returns
        -------
        Request
        """
        from .. import defaults
        from ..model.request import Request

        s = self.solve
        vals = [int(v) for v in str(s.get("splines", defaults.N_SPLINES)).split(",")]
        fields = {"scene": self.scene, "payload": self.payload_range,
                  "objective": s.get("objective", defaults.OBJECTIVE),
                  "n_splines": vals[0] if len(vals) == 1 else tuple(vals),
                  "n_points": s.get("points"), "max_duration": s.get("max_duration"),
                  "time_weight": s.get("time_weight", defaults.TIME_WEIGHT),
                  "energy_weight": s.get("energy_weight", defaults.ENERGY_WEIGHT),
                  "reserve": s.get("reserve", 100 * defaults.RESERVE) / 100.0,
                  "inputs": self.inputs()} | changes
        return Request(self.robot, self.task, self.limits, **fields)

    def problem(self, **options):
        """The NLP of :meth:`request`, with ``options`` (request fields, or
        :class:`~strongarm.nlp.problem.ProblemOptions` fields) in their place.

        Returns
        -------
        TrajectoryProblem
        """
        from ..model.request import Request
        from ..nlp.problem import TrajectoryProblem

        named = {f for f in Request.__dataclass_fields__ if f not in ("robot", "task", "limits")}
        if "payload_range" in options:
            options["payload"] = options.pop("payload_range")
        request = self.request(**{k: options.pop(k) for k in list(options) if k in named})
        return TrajectoryProblem.from_request(request, **options)


def _payload(d: dict | None) -> Payload | None:
    if d is None:
        return None
    if not isinstance(d, dict):
        raise ValueError(f"[robot.payload] must be a table (mass, frame, offset, inertia), got "
                         f"{brief(d)}")
    check_keys(d, PAYLOAD_KEYS, "[robot.payload]")
    if "mass" not in d:
        raise ValueError("[robot.payload]: mass (kg) is required")
    rng = _payload_range(d)
    mass = 0.5 * (rng[0] + rng[1]) if rng else float(d["mass"])
    if not np.isfinite(mass) or not 0 <= mass <= MAX_PAYLOAD_KG:
        raise ValueError(f"[robot.payload]: mass must be >= 0 kg and at most "
                         f"{MAX_PAYLOAD_KG:g} kg, got {d['mass']}")
    offset = tuple(float(v) for v in d.get("offset", (0.0, 0.0, 0.0)))
    if len(offset) != 3:
        raise ValueError(f"[robot.payload]: offset needs 3 values (m), got {len(offset)}")
    inertia = d.get("inertia", 0.0)
    inertia = float(inertia) if np.ndim(inertia) == 0 else tuple(map(tuple, inertia))
    return Payload(mass, offset, inertia, d.get("frame"))


def _payload_range(d: dict | None) -> tuple[float, float] | None:
    """``mass = [lower, upper]`` (kg): the interval the plan must hold for, or None."""
    m = (d or {}).get("mass") if isinstance(d, dict) else None
    if not isinstance(m, list):
        return None
    try:
        lo, hi = (float(v) for v in m)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"[robot.payload]: mass must be a number (kg) or an interval "
                         f"[lower, upper] of two, got {brief(m)}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo <= hi <= MAX_PAYLOAD_KG):
        raise ValueError(f"[robot.payload]: mass interval must satisfy 0 <= lower <= upper "
                         f"<= {MAX_PAYLOAD_KG:g} (kg), got {brief(m)}")
    return lo, hi


def _robot(d: dict, base: Path) -> RobotModel:
    check_keys(d, ROBOT_KEYS, "[robot]")
    payload = _payload(d.get("payload"))
    if "builtin" in d:
        if d["builtin"] != "planar_rr":
            raise ValueError(f"[robot]: unknown builtin {brief(d['builtin'])}; available: "
                             "planar_rr")
        if payload is not None and payload.frame not in (None, "tip"):
            raise ValueError(f"[robot.payload]: unknown frame {payload.frame!r}; the built-in "
                             "arm carries its payload at the tip")
        # the paper's arm is fixed: what it cannot take is refused, never ignored
        for key, what in (("gravity", "its gravity is the paper's, -9.81 m/s^2 in its plane"),
                          ("joints", "its joints are its two"),
                          ("fixed", "it has no joints to lock")):
            if key in d:
                raise ValueError(f"[robot] {key}: not for the built-in arm ({what}); use a "
                                 "URDF arm for this")
        pd = d.get("payload") if isinstance(d.get("payload"), dict) else {}
        for key in ("offset", "inertia"):
            if key in pd and np.any(np.asarray(pd[key], dtype=float) != 0):
                raise ValueError(f"[robot.payload] {key}: the built-in arm carries a point "
                                 "mass at its tip (no offset, no inertia of its own); use a "
                                 "URDF arm for this")
        length = number(d.get("link2_length", 0.286), "[robot] link2_length", bound=MAX_LENGTH_M,
                        unit="m")
        return PlanarRR(payload.mass if payload else 0.0, length)
    if "urdf" not in d:
        raise ValueError("[robot]: give urdf = \"path\" (or example:<name>) or builtin = "
                         "\"planar_rr\"")
    from ..model.robots.urdf import URDFRobot, example_robot_urdf

    src = str(d["urdf"])
    if src.startswith("example:"):
        path = example_robot_urdf(src.split(":", 1)[1])
    else:
        path = (base / src).resolve()
        if not path.is_file():
            raise ValueError(f"[robot]: URDF file {str(path)!r} does not exist")
    gravity = d.get("gravity")
    if gravity is not None:
        gravity = as_vector(gravity, 3, "[robot] gravity").tolist()
    return URDFRobot(path, joints=d.get("joints"), fixed_positions=d.get("fixed"),
                     payload=payload, gravity=gravity, name=d.get("name"))


def load_spec(path: str | Path, moveit_scene: str | Path | None = None,
              moveit_request: str | Path | None = None,
              task_overrides: dict | None = None, limit_overrides: dict | None = None,
              moveit_limits: str | Path | None = None) -> Spec:
    """Parse and validate a spec file; errors name the file, the section and the key.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    moveit_scene : str or Path, optional
        A MoveIt PlanningScene (YAML) that replaces the spec's ``[scene] moveit`` (its
        objects join the ``[scene]`` table's, which gives margin, floor and self-collision).
    moveit_request : str or Path, optional
        A MoveIt MotionPlanRequest (YAML) that replaces the spec's ``[task]`` section.
    task_overrides : dict, optional
        ``[task]`` entries that replace the file's (``start_pose`` replaces
        ``start_position`` too, ``end_pose`` ``end_position``): the command line's poses.
    limit_overrides : dict, optional
        ``[limits]`` entries that replace the file's (``profile``): the command line's.
    moveit_limits : str or Path, optional
        A MoveIt joint_limits.yaml that replaces the spec's ``[limits] moveit``.

    Returns
    -------
    Spec
    """
    p = Path(path)
    try:
        return _load_spec(p, moveit_scene, moveit_request, task_overrides, limit_overrides,
                          moveit_limits)
    except ValueError as err:  # InputError too: every message names the file
        msg = str(err)
        first = msg.split(":", 1)[0]
        if msg.startswith(("spec file", "PlanningScene file", "MotionPlanRequest file")) \
                or os.path.isfile(first):  # a MoveIt file's own message names it
            raise
        raise type(err)(f"spec file {str(p)!r}: {msg}") from None


def _load_spec(p: Path, moveit_scene, moveit_request, task_overrides,
               limit_overrides=None, moveit_limits=None) -> Spec:
    text = read_text(p, str(p), "spec file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"spec file {str(p)!r} is not valid TOML: {err}") from None
    except (ValueError, RecursionError) as err:  # a 5000-digit integer, arrays 1000 deep
        raise ValueError(f"spec file {str(p)!r} is not valid TOML: "
                         f"{str(err).splitlines()[0][:200] or type(err).__name__}") from None
    # every number a finite float before any is used (10**400 is a TOML integer)
    check_numbers(data, f"spec file {str(p)!r}", toml_entry, index_after=True)
    check_keys(data, {"robot", "limits", "task", "solve", "scene"}, str(p))
    if moveit_request is not None:  # the request replaces the [task] section
        data["task"] = {"moveit": Path(moveit_request).resolve()}
    if isinstance(data.get("task"), dict) and "moveit" in data["task"]:
        _request_and_poses(data["task"], task_overrides or {})
    if task_overrides:
        table = dict(data.get("task", {})) if isinstance(data.get("task", {}), dict) else {}
        for end in ("start", "end"):
            if f"{end}_pose" in task_overrides:
                table.pop(f"{end}_position", None)
        data["task"] = table | task_overrides
    for section in ("robot", "task"):
        if section not in data:
            raise ValueError(f"spec file {str(p)!r}: section [{section}] is missing")
    for section in ("robot", "limits", "task", "solve", "scene"):
        if section in data and not isinstance(data[section], dict):
            raise ValueError(f"spec file {str(p)!r}: [{section}] must be a table (a section "
                             f"with keys), got {type(data[section]).__name__} "
                             f"{brief(data[section])}")
    try:
        robot = _robot(data["robot"], p.parent)
    except (TypeError, AttributeError, OverflowError) as err:  # a value of the wrong type
        raise ValueError(f"[robot]: a value has the wrong type ({err}); see the spec "
                         f"format in strongarm.files.spec") from None
    notes: list[str] = []
    files: dict[str, str] = {}
    request = _moveit_request(data["task"], robot, p.parent, notes)
    if request is not None:  # the locked joints at the request's positions
        files["request"] = request.source
        robot = request.apply(robot)
    if limit_overrides:
        data["limits"] = dict(data.get("limits") or {}) | limit_overrides
    try:
        limits = spec_limits(data.get("limits"), robot)
        table = data.get("limits", {})
        if moveit_limits is not None or {"moveit", "moveit_scaling"} & set(table):
            limits = spec_moveit_limits(table, limits, robot, p.parent, moveit_limits, notes, files)
    except (TypeError, AttributeError, OverflowError) as err:
        raise ValueError(f"[limits]: a value has the wrong type ({err})") from None
    check_keys(data["task"], TASK_KEYS, "[task]")
    for key in TASK_KEYS - {"name", "moveit"} - GEOMETRIC_KEYS:
        if key in data["task"]:
            as_vector(data["task"][key], robot.dof, f"[task] {key}")
    table = {k: v for k, v in data["task"].items() if k != "moveit"}
    if request is not None:
        table = {"start_position": request.task.start_position.tolist(),
                 "end_position": request.task.end_position.tolist(),
                 "name": request.task.name} | table
    scene = _scene(data, robot, p.parent, moveit_scene, notes, files)
    task = _task(table, robot, limits, scene)
    task.check_robot(robot)
    solve = data.get("solve", {})
    if not isinstance(solve, dict):
        raise ValueError("[solve] must be a table")
    check_keys(solve, SOLVE_KEYS, "[solve]")
    solve = {k: _solve_value(k, v) for k, v in solve.items()}
    _check_reachable(task, limits)
    return Spec(p, robot, limits, task, solve, _payload_range(data["robot"].get("payload")),
                scene, tuple(notes), files)


def _request_and_poses(task: dict, overrides: dict) -> None:
    """A MoveIt request gives both postures (its start state, its goal): a start or end
    pose beside it, from the command line or the ``[task]`` table, contradicts it."""
    name = Path(str(task["moveit"])).name
    for end, state in (("start", "start state"), ("end", "goal")):
        key = f"{end}_pose"
        given = f"--{end}-pose" if key in overrides else f"[task] {key}" if key in task \
            else None
        if given:
            raise ValueError(f"{given} and the {state} of the MoveIt request {name!r} both "
                             f"give the {end} of the motion; give one of them")


def _task(table: dict, robot: RobotModel, limits: Limits, scene: Scene | None) -> Task:
    """The ``[task]`` table: postures as given, poses turned into postures by inverse
    kinematics among the branches the limits and the scene allow
    (:func:`strongarm.model.posetask.pose_task`)."""
    for end in ("start", "end"):
        if f"{end}_pose" in table and f"{end}_position" in table:
            raise ValueError(f"[task]: give {end}_position (rad) or {end}_pose (a tool pose), "
                             "not both")
        if f"{end}_pose" not in table and f"{end}_position" not in table:
            raise ValueError(f"[task]: {end}_position (rad) or {end}_pose is required")
    via = table.get("via", [])
    if not isinstance(via, list):
        raise ValueError("[task] via must be an array of tables ([[task.via]]), each with "
                         f"position (rad) or pose, got {brief(via)}")
    for i, v in enumerate(via):
        if not isinstance(v, dict):
            raise ValueError(f"[[task.via]] {i + 1} must be a table (position = [...] rad or "
                             f"pose = {{...}}), got {brief(v)}")
    poses = "start_pose" in table or "end_pose" in table or any("pose" in v for v in via)
    if not poses:
        return Task.from_dict(table)
    from ..model.posetask import pose_task

    if not hasattr(robot, "pinocchio_model"):
        raise ValueError("[task]: poses need a URDF robot ([robot] urdf)")
    lines = {k: table[k] for k in ("retreat", "approach") if k in table}
    try:
        task = pose_task(robot, table.get("start_pose", table.get("start_position")),
                         table.get("end_pose", table.get("end_position")), limits=limits,
                         scene=scene, via=via, start_velocity=table.get("start_velocity"),
                         end_velocity=table.get("end_velocity"),
                         name=table.get("name", "pose-task"), **lines)
    except InputError:
        raise
    except ValueError as err:
        raise ValueError(f"[task]: {err}") from None
    acc = {k: table[k] for k in ("start_acceleration", "end_acceleration") if k in table}
    return replace(task, **acc) if acc else task


def _moveit_path(value, base: Path, where: str) -> Path:
    if isinstance(value, Path):
        return value
    if not isinstance(value, str) or not value:
        raise ValueError(f"{where} must be the path of a YAML file (relative to the spec), "
                         f"got {brief(value)}")
    return (base / value).resolve()


def _moveit_request(task: dict, robot: RobotModel, base: Path, notes: list[str]):
    """``[task] moveit``: the request read for ``robot`` (None without the key)."""
    if not isinstance(task, dict) or "moveit" not in task:
        return None
    both = sorted({"start_position", "end_position"} & set(task))
    if both:
        raise ValueError(f"[task]: give moveit (a MotionPlanRequest) or start_position and "
                         f"end_position, not both (got moveit and {both})")
    if not hasattr(robot, "urdf_path"):
        raise ValueError("[task] moveit: a MoveIt request needs a URDF robot ([robot] urdf)")
    from .moveit import read_moveit_request

    path = _moveit_path(task["moveit"], base, "[task] moveit")
    request = read_moveit_request(path, robot, name=task.get("name"))
    notes += request.notes
    return request


def _scene(data: dict, robot: RobotModel, base: Path, moveit: str | Path | None = None,
           notes: list[str] | None = None, files: dict | None = None) -> Scene | None:
    """The ``[scene]`` section with the payload's shape and the objects of its MoveIt
    scene (``moveit``: the command line's file, else the table's ``moveit`` key), checked
    against the robot."""
    from dataclasses import replace

    from ..model.scene.arm import arm_geometry

    shape = (data["robot"].get("payload") or {}).get("shape")
    shape = None if shape is None else payload_shape(shape)
    table = data.get("scene", {})
    if isinstance(table, dict) and "moveit" in table:
        if moveit is None:
            moveit = _moveit_path(table["moveit"], base, "[scene] moveit")
        table = {k: v for k, v in table.items() if k != "moveit"}
    if "scene" not in data and shape is None and moveit is None:
        return None
    scene = Scene.from_dict(table, "[scene]", payload=shape)
    if moveit is not None:
        if not hasattr(robot, "urdf_path"):
            raise ValueError("[scene] moveit: a MoveIt scene needs a URDF robot ([robot] urdf)")
        from .moveit import read_moveit_scene

        read = read_moveit_scene(Path(moveit), robot)
        if notes is not None:
            notes += read.notes
        if files is not None:
            files["scene"] = read.source
        ms = read.scene
        try:
            scene = replace(scene, boxes=(*scene.boxes, *ms.boxes),
                            spheres=(*scene.spheres, *ms.spheres),
                            cylinders=(*scene.cylinders, *ms.cylinders),
                            allow=(*scene.allow, *ms.allow))
        except ValueError as err:
            raise ValueError(f"[scene] with {read.source}: {err}") from None
    try:
        arm_geometry(robot, scene)  # vector lengths, link names: errors name the entry
    except ValueError as err:
        raise ValueError(f"[scene]: {err}") from None
    return scene


_CHOICES = {"objective": ("time", "energy", "weighted", "effort"),
            "init": ("seeded", "random", "continuation"),
            "solver": ("sqp", "ipopt", "casadi-sqp")}
_INT_MIN = {"points": 2, "starts": 0, "seed": 0}


def _solve_value(key: str, v):
    """One ``[solve]`` value, checked for its type and range (errors name the key)."""
    where = f"[solve] {key}"
    if key in _CHOICES:
        if not isinstance(v, str) or v not in _CHOICES[key]:
            raise ValueError(f"{where} must be one of {list(_CHOICES[key])}, got {brief(v)}")
        return v
    if key in _INT_MIN:
        if isinstance(v, bool) or not isinstance(v, int) or v < _INT_MIN[key]:
            raise ValueError(f"{where} must be an integer >= {_INT_MIN[key]}, got {brief(v)}")
        return v
    if key == "splines":
        items = v if isinstance(v, list) else [v]
        if not items or any(isinstance(n, bool) or not isinstance(n, int) or n < 1
                            for n in items):
            raise ValueError(f"{where} must be an integer >= 1 or a list of them (one per "
                             f"joint), got {brief(v)}")
        return ",".join(str(n) for n in items)
    # max_duration (s), time_weight, energy_weight: numbers
    try:
        finite = math.isfinite(float(v)) and not isinstance(v, bool)
    except (TypeError, ValueError, OverflowError):
        finite = False
    if not finite or not isinstance(v, int | float) or v < 0 \
            or (key == "max_duration" and v <= 0) or (key == "reserve" and v >= 100):
        need = {"max_duration": "> 0 s", "reserve": "in [0, 100) (% of the torque "
                "limits)"}.get(key, ">= 0")
        raise ValueError(f"{where} must be a finite number {need}, got {brief(v)}")
    return float(v)


def _check_reachable(task: Task, limits: Limits) -> None:
    """Boundary states outside the position/velocity limits are unreachable requests."""
    vias = [(f"via {i + 1} position", v.position) for i, v in enumerate(task.via)]
    for label, q in (("start_position", task.start_position),
                     ("end_position", task.end_position), *vias):
        bad = (q < limits.position_lower) | (q > limits.position_upper)
        if np.any(bad):
            raise ValueError(f"task {label} {q[bad].tolist()} rad lies outside the joint "
                             f"position limits")
    for label, v in (("start_velocity", task.start_velocity),
                     ("end_velocity", task.end_velocity)):
        bad = np.abs(v) > limits.max_velocity
        if np.any(bad):
            raise ValueError(f"task {label} {v[bad].tolist()} rad/s exceeds max_velocity")
