"""Parsing and checking the command line's values (argparse types, shared options).

Every command validates its input before any work with these helpers; they raise
:class:`strongarm.errors.InputError` with a message naming the option.
"""

from __future__ import annotations

import argparse
import os
import reprlib
from collections.abc import Sequence

import numpy as np

from .. import defaults
from ..errors import InputError

EXIT_BAD_INPUT = 2
EXIT_NOT_FOUND = 1  # valid request, but no verified trajectory was found

# Upper bounds on sizes, so that no request can run until the machine gives out; stated
# in the help texts and the README ("Bad input").
MAXIMA = {"--splines": 200, "--points": 20_000, "--samples": 100_001, "--starts": 100_000,
          "--intervals": 5_000, "--guesses": 1_000, "--jobs": 1_024, "--fps": 120,
          "--frames": 20_000}

__all__ = ["EXIT_BAD_INPUT", "EXIT_NOT_FOUND", "InputError"]


# ---------------------------------------------------------------- parsing helpers
def floats(text: str, label: str) -> list[float]:
    """Parse ``"1, 2.5,3"`` into floats; errors name ``label``."""
    fields = text.split(",")
    empty = [k + 1 for k, f in enumerate(fields) if not f.strip()]
    if empty and len(fields) > 1:  # "1,,2" is not "1,2": a value is missing
        raise InputError(f"{label}: value {empty[0]} of {len(fields)} is empty in {text!r}")
    try:
        vals = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise InputError(f"{label}: expected numbers separated by commas, got "
                         f"{reprlib.repr(text)}") from None
    if not vals:
        raise InputError(f"{label}: no values given")
    if not all(np.isfinite(vals)):  # "1e400" and a 400-digit integer are inf as floats
        bad = next(k for k, v in enumerate(vals) if not np.isfinite(v))
        raise InputError(f"{label} must be finite, got {reprlib.repr(text)} (value {bad + 1} "
                         f"is {vals[bad]} as a float)")
    return vals


def parse_limits(tokens: Sequence[str], robot):
    """``50% 75%`` (percent of static effort) or ``0.409 0.121`` (N*m), one per joint."""
    from ..model.limits import Limits

    if len(tokens) != robot.dof:
        raise InputError(f"--limits needs {robot.dof} values (one per joint of "
                         f"{robot.name}), got {len(tokens)}: {' '.join(tokens)}")
    pct = [t.endswith("%") for t in tokens]
    if any(pct) and not all(pct):
        raise InputError("--limits: give every joint as a percentage (50%) or every joint "
                         "in N*m, not a mix")
    try:
        vals = [float(t.rstrip("%")) for t in tokens]
    except ValueError:
        raise InputError(f"--limits: not a number in {' '.join(tokens)}") from None
    if not all(np.isfinite(vals)) or any(v <= 0 for v in vals):
        raise InputError(f"--limits must be finite and > 0, got {' '.join(tokens)}")
    if all(pct):
        return Limits.percent_of_static(robot, vals)
    return Limits.symmetric(vals)


def build_robot(args):
    from ..model.robots import PlanarRR

    payload = getattr(args, "payload", None) or 0.0
    if not np.isfinite(payload) or not 0 <= payload <= defaults.MAX_PAYLOAD_KG:
        raise InputError(f"--payload must be >= 0 kg and at most {defaults.MAX_PAYLOAD_KG:g} "
                         f"kg, got {payload}")
    length = args.link2_length
    if not (np.isfinite(length) and 0 < length <= defaults.MAX_LENGTH_M):
        raise InputError(f"--link2-length must be > 0 m and at most "
                         f"{defaults.MAX_LENGTH_M:g} m, got {length}")
    return PlanarRR(payload_mass=payload, link2_length=length)


def build_task(args, robot):
    from ..model.task import Task, get_task

    explicit = [args.start_position, args.end_position, args.start_velocity, args.end_velocity]
    if args.task is not None and not args.task.strip():
        for k in ("start_position", "end_position", "start_velocity", "end_velocity"):
            if getattr(args, k) is not None:  # a malformed vector says so first
                floats(getattr(args, k), "--" + k.replace("_", "-"))
        raise InputError("--task is empty; give a built-in task T1..T4")
    if args.task and any(e is not None for e in explicit):
        raise InputError("give either --task or explicit --start-position/--end-position, "
                         "not both")
    if args.task:
        try:
            task = get_task(args.task)
        except KeyError as err:
            raise InputError(str(err).strip('"')) from None
    else:
        if args.start_position is None or args.end_position is None:
            raise InputError("a task is needed: --task T1..T4, or --start-position and "
                             "--end-position (rad, comma separated)")
        vel = {k: None if getattr(args, k) is None
               else floats(getattr(args, k), "--" + k.replace("_", "-"))
               for k in ("start_velocity", "end_velocity")}
        given = {"--start-position": floats(args.start_position, "--start-position"),
                 "--end-position": floats(args.end_position, "--end-position")}
        given |= {"--" + k.replace("_", "-"): v for k, v in vel.items() if v is not None}
        for label, v in given.items():
            if len(v) != robot.dof:
                raise InputError(f"{label} needs {robot.dof} values (one per joint of "
                                 f"{robot.name}), got {len(v)}")
        task = Task(given["--start-position"], given["--end-position"], **vel, name="custom")
    task.check_robot(robot)
    return task


def parse_splines(text: str, dof: int) -> int | list[int]:
    vals = floats(text, "--splines")
    if any(v != int(v) or v < 2 for v in vals):
        raise InputError(f"--splines must be integers >= 2, got {text}")
    if max(vals) > MAXIMA["--splines"]:
        raise InputError(f"--splines must be at most {MAXIMA['--splines']} per joint, got {text}")
    if len(vals) not in (1, dof):
        raise InputError(f"--splines needs 1 or {dof} values, got {len(vals)}")
    return int(vals[0]) if len(vals) == 1 else [int(v) for v in vals]


def positive_int(label: str, value: int, minimum: int = 1) -> int:
    """``value`` checked against ``minimum`` and the bound in :data:`MAXIMA` (``--jobs``
    above the cores is capped to them, not refused)."""
    if isinstance(value, bool) or int(value) != value or value < minimum:
        raise InputError(f"{label} must be an integer >= {minimum}, got {value}")
    top = MAXIMA.get(label)
    if top is not None and value > top:
        raise InputError(f"{label} must be at most {top}, got {value}")
    if label == "--jobs":
        from .._pool import usable_cores

        return min(int(value), usable_cores())
    return int(value)


# ---------------------------------------------------------------- commands
def add_problem_args(p: argparse.ArgumentParser, limits_default: Sequence[str] | None) -> None:
    g = p.add_argument_group("task (rad, rad/s)")
    g.add_argument("--task", help="built-in task T1..T4 (paper Table 3)")
    g.add_argument("--start-position", help="start joint positions, rad, comma separated")
    g.add_argument("--end-position", help="end joint positions, rad")
    g.add_argument("--start-velocity", help="start joint velocities, rad/s (default 0)")
    g.add_argument("--end-velocity", help="end joint velocities, rad/s (default 0)")
    r = p.add_argument_group("robot (built-in planar RR arm, paper Table 2)")
    r.add_argument("--payload", type=float, default=0.0,
                   help="extra point mass at the tip of link 2, kg (default 0)")
    r.add_argument("--link2-length", type=float, default=0.286,
                   help="distance joint 2 -> tip where the payload sits, m (default 0.286)")
    p.add_argument("--limits", nargs="+", default=limits_default, metavar="L",
                   help="torque limit per joint: percent of static effort (50%% 75%%) or "
                        "N*m (0.409 0.121); symmetric +/-")


# the options' defaults, which a spec's [solve] section replaces (strongarm.defaults)
SOLVE_DEFAULTS = {"splines": str(defaults.N_SPLINES), "points": None,
                  "starts": None, "seed": defaults.SEED, "objective": defaults.OBJECTIVE,
                  "init": defaults.INIT, "max_duration": None, "solver": defaults.SOLVER,
                  "time_weight": defaults.TIME_WEIGHT, "energy_weight": defaults.ENERGY_WEIGHT}


def add_solver_args(p: argparse.ArgumentParser) -> None:
    d = SOLVE_DEFAULTS
    p.add_argument("--splines", default=d["splines"], help="cubic splines per joint (one value "
                   f"or one per joint; default {d['splines']})")
    p.add_argument("--points", type=int, default=None,
                   help="N, constraint points on [0, T] (default: 100 up to 10 splines, 10 "
                        "per spline beyond)")
    from ..planning.budget import rule

    starts = d["starts"] if d["starts"] is not None else \
        f"{defaults.STARTS}; a URDF arm in a scene with --init seeded: {defaults.SCENE_STARTS} " \
        "starts, each from its own collision-free path"
    p.add_argument("--starts", type=int, default=d["starts"],
                   help=f"random starts, after the seeded ones (default {starts}); {rule()}")
    p.add_argument("--seed", type=int, default=d["seed"], help="random seed (default 0)")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: cores)")
    p.add_argument("--objective", choices=("time", "energy", "weighted", "effort"),
                   default=d["objective"],
                   help="minimise T (s), energy (integral of sum tau^2 dt, N^2 m^2 s), "
                        "time-weight*T + energy-weight*energy, or effort: the scale s of the "
                        "torque limits (and torque-speed lines) with which the task is still "
                        "done within --max-duration ('how weak may the actuators be?')")
    p.add_argument("--time-weight", type=float, default=d["time_weight"])
    p.add_argument("--energy-weight", type=float, default=d["energy_weight"])
    p.add_argument("--solver", choices=("sqp", "ipopt", "casadi-sqp"), default=d["solver"],
                   help="NLP solver: sqp (strongarm's trust-region SQP, default), ipopt, or "
                        "casadi-sqp (see README, 'Solvers', for the measurements)")
    p.add_argument("--init", choices=("seeded", "random", "continuation"), default=d["init"],
                   help="seeded (default): starts fitted to the time-optimal torque history "
                        "and the solution on fewer splines, then the random starts as "
                        "continuation solves them (and the minimum-effort seed if nothing "
                        "is feasible); random: the paper's protocol only; continuation: "
                        "random starts solved first at looser torque limits")
    p.add_argument("--transcription", choices=("auto", "on", "off"), default="auto",
                   help="seeded starts from direct transcription (auto: for arms of up to 3 "
                        "joints; a one-off computation per task and limits, cached)")
    p.add_argument("--max-duration", type=float, default=None,
                   help="upper bound on T, s (default 60; 5 for --objective effort, since "
                        "the effort needed keeps falling as the time allowed grows)")
    p.add_argument("--jit", action="store_true",
                   help="compile the NLP with the C compiler (faster on long runs)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_scene_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("scene (m, base frame; added to a spec's [scene])")
    g.add_argument("--floor", type=float, default=None, metavar="Z",
                   help="height of the floor under the arm along -gravity, m")
    g.add_argument("--box", action="append", default=None, metavar="CX,CY,CZ,SX,SY,SZ",
                   help="a box obstacle: centre and full edge lengths, m (a planar arm: "
                        "CX,CY,SX,SY); repeatable; write --box=-0.1,... when the first "
                        "value is negative")
    g.add_argument("--sphere", action="append", default=None, metavar="CX,CY,CZ,R",
                   help="a sphere obstacle: centre and radius, m (a planar arm: CX,CY,R); "
                        "repeatable")
    g.add_argument("--margin", type=float, default=None,
                   help="clearance every checked body keeps, m (default 0.01)")
    g.add_argument("--no-self-collision", action="store_true",
                   help="do not check the arm against itself (checked by default for URDF "
                        "arms with collision geometry; the output then says unchecked)")


def add_moveit_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("MoveIt files (YAML; with a spec file giving a URDF robot)")
    g.add_argument("--moveit-scene", metavar="SCENE.yaml",
                   help="a moveit_msgs/PlanningScene: its box, cylinder and sphere objects "
                        "(m, base frame) join the spec's [scene] (margin, floor and "
                        "self-collision stay the spec's), its allowed-collision matrix the "
                        "pairs never checked; replaces the spec's [scene] moveit")
    g.add_argument("--moveit-request", metavar="REQUEST.yaml",
                   help="a moveit_msgs/MotionPlanRequest: start state and joint goal (rad or "
                        "m), at rest; replaces the spec's [task]; the start state's other "
                        "joints lock the URDF's (e.g. the fingers, m), clamped to its limits")
    g.add_argument("--moveit-limits", metavar="JOINT_LIMITS.yaml",
                   help="a MoveIt joint_limits.yaml: its velocity (rad/s), acceleration "
                        "(rad/s^2), jerk (rad/s^3), effort (N*m) and position (rad) limits "
                        "where tighter than the URDF's (the spec's own [limits] keys still "
                        "hold); replaces the spec's [limits] moveit")


def add_limit_args(p: argparse.ArgumentParser) -> None:
    from ..model.robots.profiles import CHOICES

    g = p.add_argument_group("controller limits (with a spec file giving a URDF robot)")
    g.add_argument("--limit-profile", choices=CHOICES, default=None,
                   help="the vendor profile of limits the URDF cannot state (auto, the "
                        "default: the Panda's libfranka acceleration rad/s^2, jerk rad/s^3 "
                        "and torque-rate N*m/s limits for an arm with Panda joints; none: "
                        "the URDF's limits alone); replaces the spec's [limits] profile")


def limit_overrides(args) -> dict:
    """The ``[limits]`` entries the limit options replace (none given: empty)."""
    out = {}
    if getattr(args, "limit_profile", None) is not None:
        out["profile"] = args.limit_profile
    if out and not getattr(args, "spec", None):
        raise InputError("--limit-profile needs a spec file giving a URDF robot ([robot] "
                         "urdf = ...): the built-in planar arm has no vendor profile")
    return out


def add_pose_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("tool poses (with a spec file giving a URDF robot; m and rad, "
                             "base frame); each replaces the spec's [task] entry")
    g.add_argument("--start-pose", metavar="FRAME:X,Y,Z:R,P,Y",
                   help="the start as a pose of a URDF frame: its origin (m) and roll, "
                        "pitch, yaw (rad, R = Rz(y) Ry(p) Rx(r)) or a quaternion X,Y,Z,W; "
                        "the posture is found by inverse kinematics (exit 2 if no branch "
                        "reaches it or every branch is in collision)")
    g.add_argument("--end-pose", metavar="FRAME:X,Y,Z:R,P,Y", help="the end as a pose, as "
                                                                  "--start-pose")
    g.add_argument("--retreat", metavar="DX,DY,DZ,DIST",
                   help="after the start, the tool moves DIST m straight along the unit "
                        "direction DX,DY,DZ (base frame) within 1 mm and 0.0175 rad")
    g.add_argument("--approach", metavar="DX,DY,DZ,DIST",
                   help="before the end, the tool moves DIST m straight along DX,DY,DZ "
                        "onto the end pose")


def parse_pose(text: str, flag: str) -> dict:
    """``FRAME:X,Y,Z:R,P,Y`` (or ``...:QX,QY,QZ,QW``) as a spec's pose table."""
    parts = text.split(":")
    if len(parts) != 3 or not parts[0]:
        raise InputError(f"{flag} must be FRAME:X,Y,Z:R,P,Y (m, rad) or FRAME:X,Y,Z:QX,QY,QZ,QW,"
                         f" got {text!r}")
    position = floats(parts[1], flag)
    angles = floats(parts[2], flag)
    if len(position) != 3 or len(angles) not in (3, 4):
        raise InputError(f"{flag}: 3 position values (m) and 3 rpy angles (rad) or 4 "
                         f"quaternion values, got {len(position)} and {len(angles)}")
    key = "rpy" if len(angles) == 3 else "quaternion"
    return {"frame": parts[0], "position": position, key: angles}


def parse_line(text: str, flag: str) -> dict:
    """``DX,DY,DZ,DIST`` as a spec's line table."""
    v = floats(text, flag)
    if len(v) != 4:
        raise InputError(f"{flag} must be DX,DY,DZ,DIST (a unit direction and metres), got "
                         f"{text!r}")
    return {"direction": v[:3], "distance": v[3]}


def pose_overrides(args) -> dict:
    """The ``[task]`` entries the pose options replace (none given: empty)."""
    out = {}
    for flag, key, parse in (("--start-pose", "start_pose", parse_pose),
                             ("--end-pose", "end_pose", parse_pose),
                             ("--retreat", "retreat", parse_line),
                             ("--approach", "approach", parse_line)):
        value = getattr(args, key, None)
        if value is not None:
            out[key] = parse(value, flag)
    if out and not getattr(args, "spec", None):
        raise InputError(f"{', '.join('--' + k.replace('_', '-') for k in out)} need a spec "
                         "file giving a URDF robot ([robot] urdf = ...): the command line's "
                         "own arm is the built-in planar one")
    return out


def check_moveit_args(args) -> None:
    """``--moveit-scene`` / ``--moveit-request`` / ``--moveit-limits`` need a spec (a URDF
    robot) and files."""
    flags = (("--moveit-scene", "moveit_scene"), ("--moveit-request", "moveit_request"),
             ("--moveit-limits", "moveit_limits"))
    given = [f for f, k in flags if getattr(args, k, None) is not None]
    if given and not getattr(args, "spec", None):
        raise InputError(f"{' and '.join(given)} need{'s' if len(given) == 1 else ''} a "
                         "spec file giving a URDF robot "
                         "([robot] urdf = ...): the command line's own arm is the built-in "
                         "planar one")
    for flag, key in flags:
        path = getattr(args, key, None)
        if path is not None and not os.path.isfile(path):
            raise InputError(f"{flag}: file {path!r} does not exist")


def build_scene(args, robot, scene=None):
    """The scene of ``strongarm solve``: the spec's (``scene``) with the command line's
    obstacles added; for a URDF arm with collision geometry, self-collision alone when
    nothing else is given. None: nothing is checked."""
    from dataclasses import replace

    from ..model.scene.arm import has_collision_geometry
    from ..model.scene.scene import Box, Scene, Sphere

    planar = not hasattr(robot, "urdf_path")
    dim = 2 if planar else 3
    boxes, spheres = [], []
    for text in getattr(args, "box", None) or ():
        v = floats(text, "--box")
        if len(v) != 2 * dim:
            raise InputError(f"--box needs {2 * dim} values (centre, full edge lengths, m) "
                             f"for this arm, got {len(v)}: {text}")
        boxes.append(Box(v[:dim], v[dim:], name=f"box{len(boxes) + 1}"))
    for text in getattr(args, "sphere", None) or ():
        v = floats(text, "--sphere")
        if len(v) != dim + 1:
            raise InputError(f"--sphere needs {dim + 1} values (centre, radius, m) for this "
                             f"arm, got {len(v)}: {text}")
        spheres.append(Sphere(v[:dim], v[dim], name=f"sphere{len(spheres) + 1}"))
    floor, margin = getattr(args, "floor", None), getattr(args, "margin", None)
    for label, v in (("--floor", floor), ("--margin", margin)):
        if v is not None and not np.isfinite(v):
            raise InputError(f"{label} must be finite, got {v}")
    given = boxes or spheres or floor is not None or margin is not None
    if scene is None and not given:
        if planar or getattr(args, "no_self_collision", False) or \
                not has_collision_geometry(robot):
            return None
        scene = Scene()
    elif scene is None:
        scene = Scene()
    names = {o.name for o in scene.obstacles}
    boxes = [replace(b, name=b.name if b.name not in names else f"cli_{b.name}") for b in boxes]
    spheres = [replace(b, name=b.name if b.name not in names else f"cli_{b.name}")
               for b in spheres]
    changes = {"boxes": (*scene.boxes, *boxes), "spheres": (*scene.spheres, *spheres)}
    if floor is not None:
        changes["floor"] = floor
    if margin is not None:
        changes["margin"] = margin
    if getattr(args, "no_self_collision", False):
        changes["self_collision"] = False
    scene = replace(scene, **changes)
    from ..model.scene.arm import arm_geometry

    arm_geometry(robot, scene)  # lengths and names checked now: exit 2 before any work
    return scene


def make_request(args, robot, task, limits, scene=None, inputs=None, reserve=None):
    """The request of ``strongarm solve`` (and ``compare``): the splines, points,
    objective, horizon, weights and payload interval of the options, checked under their
    flags' names first; the rules (the horizon's default) are the request's."""
    from ..model.request import MIN_DURATION, Request

    if args.points is not None:
        positive_int("--points", args.points, 2)
    max_duration = args.max_duration
    if max_duration is not None and not (np.isfinite(max_duration)
                                         and max_duration > MIN_DURATION):
        raise InputError(f"--max-duration must be a finite time > {MIN_DURATION:g} s, got "
                         f"{max_duration}")
    splines = parse_splines(str(args.splines), robot.dof)
    return Request(robot, task, limits, scene=scene,
                   payload=getattr(args, "payload_range", None), objective=args.objective,
                   n_splines=tuple(splines) if isinstance(splines, list) else splines,
                   n_points=args.points, max_duration=max_duration,
                   time_weight=args.time_weight, energy_weight=args.energy_weight,
                   reserve=reserve, inputs=inputs)


def add_reserve_arg(p: argparse.ArgumentParser, more: str) -> None:
    """``--reserve P%`` (solve, payload)."""
    p.add_argument("--reserve", metavar="P%",
                   help="torque reserve per joint kept free for feedback: the plan is made "
                        "and certified within the torque limits (constant and torque-speed) "
                        "reduced by P %% (5%% or 0.05; 0 <= P < 100), the tracking check "
                        "saturating at the full ones; " + more + " (default: the spec's "
                        f"[solve] reserve, in %%, else {100 * defaults.RESERVE:g})")


def reserve_of(text: str | None, spec=None) -> float:
    """``--reserve`` (``"5%"`` or ``"0.05"``), else the spec's ``[solve] reserve`` (%),
    else :data:`~strongarm.defaults.RESERVE`: a fraction in [0, 1); errors name the
    option."""
    if text is None:
        pct = (spec.solve if spec is not None else {}).get("reserve")
        return defaults.RESERVE if pct is None else pct / 100.0
    t = str(text).strip()
    try:
        v = float(t[:-1]) / 100.0 if t.endswith("%") else float(t)
    except ValueError:
        raise InputError(f"--reserve: expected a percentage (5%) or a fraction (0.05) of "
                         f"the torque limits, got {text!r}") from None
    if not (np.isfinite(v) and 0 <= v < 1):
        raise InputError(f"--reserve must be at least 0 % and below 100 % of the torque "
                         f"limits (finite), got {text!r}")
    return v


def problem_inputs(args):
    """Robot, task and limits from the command-line options (built-in arm)."""
    robot = build_robot(args)
    task = build_task(args, robot)
    if not args.limits:
        raise InputError("--limits is required (e.g. --limits 50% 75%)")
    return robot, task, parse_limits(args.limits, robot)


# the task and robot options, which a spec file replaces: given with one, they are refused
SPEC_REPLACES = {"task": None, "start_position": None, "end_position": None,
                 "start_velocity": None, "end_velocity": None, "limits": None,
                 "payload": 0.0, "link2_length": 0.286, "payload_frame": None}


def refuse_with_spec(args) -> None:
    """Raise if a task, limits or robot option is given beside a spec file."""
    given = [k for k, d in SPEC_REPLACES.items() if hasattr(args, k) and getattr(args, k) != d]
    if given:
        flags = ", ".join("--" + k.replace("_", "-") for k in given)
        raise InputError(f"with a spec file, give {flags} in the file, not as options")


def spec_inputs(args, option_defaults: dict | None = None):
    """``strongarm solve SPEC.toml`` (and ``payload``): load the spec and apply its
    ``[solve]`` settings to ``args`` wherever the command line left the option at its
    default (``option_defaults``, default :data:`SOLVE_DEFAULTS`; keys not in it are
    the spec's to ignore). ``--moveit-scene`` / ``--moveit-request``, where the command
    has them, replace the spec's MoveIt scene and its ``[task]``; ``--moveit-limits`` its
    ``[limits] moveit``."""
    from ..files.spec import load_spec

    refuse_with_spec(args)
    spec = load_spec(args.spec, moveit_scene=getattr(args, "moveit_scene", None),
                     moveit_request=getattr(args, "moveit_request", None),
                     task_overrides=pose_overrides(args), limit_overrides=limit_overrides(args),
                     moveit_limits=getattr(args, "moveit_limits", None))
    given = SOLVE_DEFAULTS if option_defaults is None else option_defaults
    for key, value in spec.solve.items():  # the spec's value wherever the option was not given
        if key in given and getattr(args, key, None) == given[key]:
            setattr(args, key, value)
    return spec


# ---------------------------------------------------------------- what every answer uses
def add_answer_args(p: argparse.ArgumentParser, what: str = "the whole request",
                    where: str = "the JSON") -> None:
    """``--time-limit``, ``--improve`` / ``--no-improve`` and ``--samples``, with
    ``strongarm solve``'s names and defaults (``what`` may take the time, ``where`` the
    samples go)."""
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help=f"seconds {what} may take (default: "
                        f"{defaults.SCENE_TIME_LIMIT:g} s for a URDF arm in a scene, where the "
                        "first certified plan comes from a collision-free path timed under "
                        "the limits; none elsewhere)")
    p.add_argument("--improve", action="store_const", const=True, default=defaults.IMPROVE,
                   help="in a scene: after the first certified plan, spend the rest of "
                        "--time-limit minimising T with the NLP from it and from further "
                        "paths (--starts, in --jobs processes); by default the NLP starts "
                        "once from the direct path, then from that plan if that did not "
                        "beat it, in this process, until they converge or 4 s have passed; "
                        "the lower certified T is returned")
    p.add_argument("--no-improve", dest="improve", action="store_const", const=False,
                   help="in a scene: return the first certified plan (path-timed), no NLP")
    p.add_argument("--samples", type=int, default=201,
                   help=f"K evenly spaced samples from 0 to T written to {where} (default 201)")


def time_limit_of(value: float | None) -> float | None:
    """``--time-limit`` checked: seconds > 0, or None."""
    if value is not None and not (value > 0 and value < 1e9):
        raise InputError(f"--time-limit must be a number of seconds > 0, got {value}")
    return value
