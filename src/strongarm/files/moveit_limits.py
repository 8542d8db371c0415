"""MoveIt's ``joint_limits.yaml`` in: the velocity, acceleration, jerk, effort and position
limits a ``*_moveit_config`` package gives its joints, applied to a robot's limits.

The format (MoveIt 1 and 2, as the Setup Assistant writes it and ``moveit_resources``'
``panda_moveit_config`` ships it)::

    default_velocity_scaling_factor: 0.1      # top level
    default_acceleration_scaling_factor: 0.1
    joint_limits:
      panda_joint1:
        has_velocity_limits: true
        max_velocity: 2.175                   # rad/s (m/s for a prismatic joint)
        has_acceleration_limits: true
        max_acceleration: 3.75                # rad/s^2
        has_jerk_limits: true
        max_jerk: 500.0                       # rad/s^3
        has_effort_limits: true               # ros2_control's; MoveIt ignores it
        max_effort: 87.0                      # N*m (N)
        has_position_limits: true
        min_position: -2.8973                 # rad (m)
        max_position: 2.8973

The same under a top-level ``robot_description_planning:`` (the ROS 2 parameter
namespace) is read too.

What is read
------------
* A value counts unless its ``has_*`` key is ``false``: MoveIt's ``RobotModelLoader`` takes
  a ``max_velocity`` without ``has_velocity_limits`` (and ``has_velocity_limits: true``
  without a value keeps the URDF's). ``max_deceleration`` (ros2_control) tightens the
  symmetric acceleration bound (its magnitude; either sign).
* **has_*: false, an absent key, a joint the file leaves out: the URDF's limit holds**
  (``Limits.sources`` names those joints). MoveIt would plan such a joint with no limit
  of that kind; strongarm never drops a limit the URDF gives.
* **The file tightens, never widens.** MoveIt lets ``joint_limits.yaml`` replace the URDF's
  velocity and position bounds outright, looser ones included (``RobotModelLoader``
  overwrites them; so does ros2_control's ``get_joint_limits``). strongarm certifies its
  plans against the hardware, so where the file is looser than the limits it is applied
  to (the URDF's velocity, effort and position, a vendor's acceleration) those stay, with
  a note naming the joint and both values; give the value in the spec's ``[limits]`` to
  widen deliberately (explicit spec keys override the file).
* Joints of the URDF the robot does not plan (locked fingers, fixed joints) are ignored
  with a note; a name that is no joint of the URDF (a typo) is refused. Soft limits and
  ``angle_wraparound`` are ignored with a note; any other key is refused.
* ``default_velocity_scaling_factor`` / ``default_acceleration_scaling_factor`` (the Setup
  Assistant writes 0.1): MoveIt's MoveGroupInterface and RViz put them in a request that
  sets no scaling, and its time parameterisation then plans at that fraction of the
  velocity and acceleration limits. strongarm reads them, in (0, 1], and says them in a
  note, but plans at the full limits (it is asked for the hardware's cycle time), unless
  asked (``scaling=True``; spec ``[limits] moveit_scaling = true``): then the velocity
  and acceleration limits in effect, whatever their source, are multiplied by them (jerk
  is not scaled).

Every error is an :class:`~strongarm.errors.InputError` naming the file, the joint and the
key (``jl.yaml: joint_limits panda_joint2: max_velocity must be > 0 rad/s (m/s), got -1``).
The file is read by :func:`strongarm.files.validate.load_yaml` (at most 20 MB, no alias).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..defaults import MAX_JOINT_STATE
from ..errors import InputError
from ..model.limits import Limits
from .messages import field_number, load_message, urdf_model
from .validate import brief

__all__ = ["MoveItLimits", "read_moveit_limits"]

KIND = "joint_limits.yaml"
# kind: (has key, value key, unit)
_RATES = {"velocity": ("has_velocity_limits", "max_velocity", "rad/s (m/s)"),
          "acceleration": ("has_acceleration_limits", "max_acceleration", "rad/s^2 (m/s^2)"),
          "deceleration": ("has_deceleration_limits", "max_deceleration", "rad/s^2 (m/s^2)"),
          "jerk": ("has_jerk_limits", "max_jerk", "rad/s^3 (m/s^3)"),
          "effort": ("has_effort_limits", "max_effort", "N*m (N)")}
_POSITION = ("has_position_limits", "min_position", "max_position")
_IGNORED = {"angle_wraparound", "has_soft_limits", "k_position", "k_velocity",
            "soft_lower_limit", "soft_upper_limit"}
_JOINT_KEYS = ({k for has, key, _ in _RATES.values() for k in (has, key)} | set(_POSITION)
               | _IGNORED)
_SCALING = ("default_velocity_scaling_factor", "default_acceleration_scaling_factor")
_TOP_KEYS = {"joint_limits", *_SCALING, "cartesian_limits"}
# per Limits field, the spec's [limits] keys that hold it whatever the file says
_TORQUE_KEYS = {"torque", "percent_of_static", "torque_lower", "torque_upper"}
_KEEP = {"max_velocity": {"max_velocity"}, "max_acceleration": {"max_acceleration"},
         "max_jerk": {"max_jerk"}, "torque_upper": _TORQUE_KEYS, "torque_lower": _TORQUE_KEYS,
         "position_lower": {"position_lower"}, "position_upper": {"position_upper"}}


@dataclass(frozen=True)
class MoveItLimits:
    """A MoveIt ``joint_limits.yaml`` read for a robot and applied to its limits.

    Attributes
    ----------
    limits : Limits
        The limits it was applied to (the URDF's by default) with the file's where it
        gives them and is not looser; ``sources`` says per kind which joints took the
        file's and which kept the former limit.
    values : dict of str to ndarray (dof,)
        The file's own values per joint of the robot (NaN where it gives none or its
        ``has_*`` is false): ``max_velocity`` (rad/s), ``max_acceleration`` (rad/s^2; the
        tighter of acceleration and deceleration), ``max_jerk`` (rad/s^3), ``max_effort``
        (N*m), ``min_position``, ``max_position`` (rad); m, N for a prismatic joint.
    velocity_scaling, acceleration_scaling : float or None
        ``default_velocity_scaling_factor`` / ``default_acceleration_scaling_factor``.
    scaled : bool
        Whether they were applied to ``limits``.
    notes : tuple of str
        What was ignored, kept or not applied.
    source : str
        The file read, or ``"joint_limits.yaml"`` for a mapping.
    """

    limits: Limits
    values: dict = field(default_factory=dict)
    velocity_scaling: float | None = None
    acceleration_scaling: float | None = None
    scaled: bool = False
    notes: tuple[str, ...] = ()
    source: str = KIND


def read_moveit_limits(source, robot, base: Limits | None = None, keep=(),
                       scaling: bool = False) -> MoveItLimits:
    """Read a MoveIt ``joint_limits.yaml`` and apply it to ``robot``'s limits.

    Parameters
    ----------
    source : str, Path or mapping
        The YAML file, or its content already loaded (``yaml.safe_load``).
    robot : URDFRobot
        The arm: the file's entries for its ``joint_names`` are used, those for the
        URDF's other joints ignored (with a note), other names refused.
    base : Limits, optional
        The limits the file applies to (default ``robot.default_limits()``, the URDF's).
        The file tightens them, never widens them (see the module).
    keep : iterable of str
        ``[limits]`` keys whose kinds hold whatever the file says (the spec's own:
        ``max_velocity``, ``max_acceleration``, ``max_jerk``, ``torque``,
        ``percent_of_static``, ``torque_lower``, ``torque_upper``, ``position_lower``,
        ``position_upper``).
    scaling : bool
        Multiply the velocity and acceleration limits in effect by the file's default
        scaling factors (MoveIt's default request speed); default False: the full limits.

    Returns
    -------
    MoveItLimits
        ``.limits``, ``.values``, the scaling factors and ``.notes``.

    Raises
    ------
    InputError
        Naming the file, the joint and the key: not YAML, not a mapping, no
        ``joint_limits``, an unknown key or joint name, a ``has_*`` that is not true or
        false, a value that is not a number, NaN, negative (or zero where it is used), a
        scaling factor outside (0, 1], a position range that does not meet the URDF's.
    """
    if not hasattr(robot, "urdf_path"):
        raise InputError(f"a MoveIt {KIND} needs a URDF robot, got {type(robot).__name__}")
    msg, where = load_message(source, KIND)
    name = Path(where).name if not isinstance(source, Mapping) else KIND
    if "joint_limits" not in msg and isinstance(msg.get("robot_description_planning"), Mapping):
        msg = msg["robot_description_planning"]  # the ROS 2 parameter namespace
    unknown = sorted(map(str, set(msg) - _TOP_KEYS))
    if unknown:
        raise InputError(f"{where}: unknown top-level key(s) {brief(unknown)}; a MoveIt "
                         f"{KIND} has {sorted(_TOP_KEYS)}")
    table = msg.get("joint_limits")
    if not isinstance(table, Mapping):
        raise InputError(f"{where}: joint_limits must be a mapping of joint names to their "
                         f"limits, got {brief(table)}")
    notes: list[str] = []
    if "cartesian_limits" in msg:
        notes.append(f"{where}: cartesian_limits ignored (Pilz's tool-speed limits)")
    factors = [_factor(msg.get(k), f"{where}: {k}") for k in _SCALING]
    values, off = _values(table, robot, where, notes)
    base = robot.default_limits() if base is None else base
    base.check_robot(robot)
    limits = _apply(base, values, off, set(keep), list(robot.joint_names), name, where, notes)
    limits = _scale(limits, factors, scaling, where, notes)
    return MoveItLimits(limits, values, factors[0], factors[1], scaling, tuple(notes), where)


# ---------------------------------------------------------------------- reading
def _factor(v, label: str) -> float | None:
    if v is None:
        return None
    x = field_number(v, label)
    if not 0 < x <= 1:
        raise InputError(f"{label} must be in (0, 1] (a fraction of the limits), got {x:g}")
    return x


def _urdf_joints(robot) -> set[str]:
    """Every joint name of the robot's URDF, fixed joints too."""
    import pinocchio as pin

    model = urdf_model(robot)
    return set(model.names[1:]) | {f.name for f in model.frames
                                   if f.type == pin.FrameType.FIXED_JOINT}


def _values(table: Mapping, robot, where: str, notes: list[str]
            ) -> tuple[dict[str, np.ndarray], dict[str, list[str]]]:
    """The file's values per joint of the robot (NaN: not given or switched off), and per
    kind the joints whose ``has_*`` is false."""
    names = list(robot.joint_names)
    out = {k: np.full(len(names), np.nan) for k in
           ("max_velocity", "max_acceleration", "max_jerk", "max_effort", "min_position",
            "max_position")}
    off: dict[str, list[str]] = {}
    others, ignored = [], set()
    urdf = None
    for joint, entry in table.items():
        label = f"{where}: joint_limits {brief(joint)}"
        if joint in _SCALING:
            raise InputError(f"{label}: a scaling factor belongs at the top level of the file "
                             "(MoveIt reads it only there), not under joint_limits")
        if not isinstance(joint, str) or joint not in names:
            urdf = _urdf_joints(robot) if urdf is None else urdf
            if isinstance(joint, str) and joint in urdf:
                others.append(joint)
                continue
            near = difflib.get_close_matches(str(joint), sorted(urdf), n=1)
            raise InputError(f"{label} is no joint of the robot's URDF"
                             + (f" (did you mean {near[0]!r}?)" if near else "")
                             + f"; its joints are {names}")
        if entry is None:
            continue
        if not isinstance(entry, Mapping):
            raise InputError(f"{label} must be a mapping of limits, got {brief(entry)}")
        j = names.index(joint)
        for key, x in _joint(entry, label, ignored, off, joint).items():
            out[key][j] = x
    if others:
        notes.append(f"{where}: limits of the URDF's joints the robot does not plan "
                     f"ignored: {others}")
    if ignored:
        notes.append(f"{where}: {sorted(ignored)} ignored (soft limits and wrap-around are "
                     "not limits strongarm plans to)")
    return out, off


def _joint(entry: Mapping, label: str, ignored: set, off: dict, joint: str
           ) -> dict[str, float]:
    """One joint's entry: the values it uses (has_* not false), every value checked."""
    bad = sorted(map(str, set(entry) - _JOINT_KEYS))
    if bad:
        raise InputError(f"{label}: unknown key(s) {brief(bad)}; a joint's limits are "
                         f"{sorted(_JOINT_KEYS - _IGNORED)}")
    ignored |= _IGNORED & set(entry)
    for k in _IGNORED & set(entry):
        if k.startswith(("has_", "angle")) and not isinstance(entry[k], bool):
            raise InputError(f"{label}: {k} must be true or false, got {brief(entry[k])}")
    out: dict[str, float] = {}
    for kind, (has_key, key, unit) in _RATES.items():
        used = _has(entry, has_key, label)
        if not used and kind != "deceleration":
            off.setdefault("torque" if kind == "effort" else kind, []).append(joint)
        if key not in entry:
            continue
        x = field_number(entry[key], f"{label}: {key}")
        if kind == "deceleration":
            x = abs(x)  # a magnitude: either sign
        if x < 0 or (used and x == 0):
            raise InputError(f"{label}: {key} must be > 0 {unit}, got {brief(entry[key])}"
                             + ("" if used else f" (or 0 with {has_key}: false)"))
        if used:
            field_ = "max_acceleration" if kind == "deceleration" else key
            out[field_] = min(x, out.get(field_, math.inf))
    used = _has(entry, _POSITION[0], label)
    if not used:
        off.setdefault("position", []).append(joint)
    for key in _POSITION[1:]:
        if key in entry:
            x = field_number(entry[key], f"{label}: {key}", MAX_JOINT_STATE, "rad or m")
            if used:
                out[key] = x
    if out.get("min_position", -math.inf) >= out.get("max_position", math.inf):
        raise InputError(f"{label}: min_position {out['min_position']:g} must be below "
                         f"max_position {out['max_position']:g} (rad or m)")
    return out


def _has(entry: Mapping, key: str, label: str) -> bool:
    """``has_*``: absent counts as true (the value decides), else a bool."""
    v = entry.get(key, True)
    if not isinstance(v, bool):
        raise InputError(f"{label}: {key} must be true or false, got {brief(v)}")
    return v


# ---------------------------------------------------------------------- applying
# kind (a key of Limits.sources): (the file's value, the Limits field, the side: +1 upper)
_GROUPS = {"velocity": (("max_velocity", "max_velocity", 1),),
           "acceleration": (("max_acceleration", "max_acceleration", 1),),
           "jerk": (("max_jerk", "max_jerk", 1),),
           "torque": (("max_effort", "torque_upper", 1), ("max_effort", "torque_lower", -1)),
           "position": (("min_position", "position_lower", -1),
                        ("max_position", "position_upper", 1))}


def _apply(base: Limits, values: dict, off: dict, keep: set, names: list[str], name: str,
           where: str, notes: list[str]) -> Limits:
    """``base`` with the file's values where they are tighter; ``sources`` and the notes
    say which joints took them and which kept ``base``'s."""
    changes: dict = {}
    sources = dict(base.sources)
    for kind, fields in _GROUPS.items():
        held = [f for _, f, _ in fields if _KEEP[f] & keep]
        took = np.zeros(len(names), bool)
        for key, fld, side in fields:
            v = values[key] * (side if kind == "torque" else 1)
            given = ~np.isnan(v)
            if not given.any() or fld in held:
                continue
            old = np.asarray(getattr(base, fld), float)
            looser = given & (side * v > side * old)
            changes[fld] = np.where(given & ~looser, v, old)
            took |= given & ~looser
            if looser.any() and fld != "torque_lower":
                notes.append(f"{where}: {key} looser than the limit it would tighten for "
                             + ", ".join(f"{names[j]} ({abs(v[j]):g} vs {abs(old[j]):g})"
                                         for j in np.flatnonzero(looser))
                             + ": that limit kept (strongarm does not widen the hardware's "
                             "limits; give the value in [limits] to)")
        _say_off(base, kind, off, names, where, notes)
        if held and any(~np.isnan(values[k]).any() for k, _, _ in fields):
            spec = sorted(set().union(*(_KEEP[f] for f in held)) & keep)
            notes.append(f"{where}: its {kind} limits not used: the spec's [limits] "
                         f"{' / '.join(spec)} hold{'s' if len(spec) == 1 else ''}")
        if not took.any():
            continue
        rest = ", ".join(names[j] for j in np.flatnonzero(~took))
        for key_ in [kind] if not held else [f for _, f, _ in fields if f not in held]:
            former = base.sources.get(key_) or base.sources.get(kind) or \
                ("none" if not np.isfinite(getattr(base, fields[0][1])).any()
                 else "the former limit")
            sources[key_] = f"MoveIt {name}" + (f" ({former} for {rest})" if rest else "")
        if kind == "position" and not held:
            sources.pop("position_lower", None), sources.pop("position_upper", None)
    lo = changes.get("position_lower", base.position_lower)
    hi = changes.get("position_upper", base.position_upper)
    if np.any(lo >= hi):
        j = int(np.flatnonzero(lo >= hi)[0])
        raise InputError(f"{where}: joint_limits {names[j]!r}: its position range does not meet "
                         f"the limits it applies to ([{base.position_lower[j]:g}, "
                         f"{base.position_upper[j]:g}] rad or m)")
    if not changes:
        notes.append(f"{where}: gives no limit of the robot's joints that applies")
        return base
    vel = changes.get("max_velocity", base.max_velocity)
    bounded = {f"{n}: velocity" for n, v in zip(names, vel, strict=True) if np.isfinite(v)}
    bounded |= {f"{n}: position" for n, a, b in zip(names, lo, hi, strict=True)
                if np.isfinite(a) and np.isfinite(b)}
    if sources.get("absent"):  # what the URDF left out and the file gave is no longer absent
        sources["absent"] = [a for a in sources["absent"] if a not in bounded]
        if not sources["absent"]:
            sources.pop("absent")
    return replace(base, **changes, sources=sources,
                   description=f"{base.description}; MoveIt {name}".lstrip("; "))


def _say_off(base: Limits, kind: str, off: dict, names: list[str], where: str,
             notes: list[str]) -> None:
    """``has_*: false`` where ``base`` has a limit: MoveIt would drop it, strongarm keeps it."""
    fld = _GROUPS[kind][0][1]
    bound = np.isfinite(np.asarray(getattr(base, fld), float))
    joints = [j for j in off.get(kind, ()) if bound[names.index(j)]]
    if joints:
        former = base.sources.get(kind) or "the limits it applies to"
        notes.append(f"{where}: {kind} limits switched off (has_*: false) for {joints}: "
                     f"{former} holds there (MoveIt would plan them without)")


def _scale(limits: Limits, factors, scaling: bool, where: str, notes: list[str]) -> Limits:
    """The default scaling factors: said, and applied only when asked."""
    given = [(k, f) for k, f in zip(_SCALING, factors, strict=True) if f is not None]
    if not scaling:
        if given:
            notes.append(f"{where}: " + " and ".join(f"{k} {f:g}" for k, f in given)
                         + " not applied: MoveIt plans a request that sets no scaling at "
                         "that fraction of the limits; strongarm plans at the full limits "
                         "([limits] moveit_scaling = true applies them)")
        return limits
    changes, sources = {}, dict(limits.sources)
    for (k, f), fld, kind in zip(zip(_SCALING, factors, strict=True),
                                 ("max_velocity", "max_acceleration"),
                                 ("velocity", "acceleration"), strict=True):
        if f is None:
            notes.append(f"{where}: no {k}: {kind} not scaled")
            continue
        arr = np.asarray(getattr(limits, fld), float)
        if not np.isfinite(arr).any():
            notes.append(f"{where}: {k} {f:g} scales no {kind} limit (there is none)")
            continue
        changes[fld] = arr * f
        sources[kind] = f"{sources.get(kind, 'limits')} x {f:g} ({k})"
    if not changes:
        return limits
    return replace(limits, **changes, sources=sources)


# ---------------------------------------------------------------------- the spec
def spec_moveit_limits(table: Mapping, limits: Limits, robot, base_dir: Path, path=None,
                       notes: list | None = None, files: dict | None = None) -> Limits:
    """A spec's ``[limits] moveit`` (``path``: the command line's file in its place) applied
    to the limits the rest of ``[limits]`` gave: the file under the table's own keys,
    over the URDF's; ``moveit_scaling = true`` applies its scaling factors.

    Parameters
    ----------
    table : mapping
        The ``[limits]`` table (empty if the spec has none).
    limits : Limits
        What the table gives without the file.
    robot : URDFRobot
    base_dir : Path
        The spec's folder: a relative ``moveit`` path is relative to it.
    path : str or Path, optional
        A file that replaces the table's ``moveit`` (``--moveit-limits``).
    notes, files : list and dict, optional
        Get the reader's notes and ``files["limits"]`` (the file read).

    Returns
    -------
    Limits
    """
    path = table.get("moveit") if path is None else Path(path).resolve()
    if path is None:
        raise InputError("[limits] moveit_scaling needs moveit (a MoveIt joint_limits.yaml)")
    if isinstance(path, str) and path:
        path = (Path(base_dir) / path).resolve()
    elif not isinstance(path, Path):
        raise InputError(f"[limits] moveit must be the path of a YAML file (relative to the "
                         f"spec), got {brief(path)}")
    if not hasattr(robot, "urdf_path"):
        raise InputError("[limits] moveit: MoveIt joint limits need a URDF robot ([robot] urdf)")
    scaling = table.get("moveit_scaling", False)
    if not isinstance(scaling, bool):
        raise InputError(f"[limits] moveit_scaling must be true or false, got {brief(scaling)}")
    read = read_moveit_limits(path, robot, limits, set(table) - {"moveit", "moveit_scaling"},
                              scaling)
    if notes is not None:
        notes += read.notes
    if files is not None:
        files["limits"] = read.source
    return read.limits
