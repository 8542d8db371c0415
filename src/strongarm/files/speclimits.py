"""The ``[limits]`` section of a spec file (:mod:`strongarm.files.spec`): torques (N*m, or
percent of the static effort), the optional kinds, a URDF arm's own limits and its vendor
profile for what the section leaves out; a MoveIt ``joint_limits.yaml`` is applied after
(:mod:`strongarm.files.moveit_limits`)."""

from __future__ import annotations

from ..model.limits import Limits, apply_profile
from ..model.robots.base import RobotModel
from ..model.robots.profiles import CHOICES
from ..model.task import as_vector
from .validate import check_keys

LIMIT_KEYS = {"torque", "torque_lower", "torque_upper", "percent_of_static", "stall_torque",
              "no_load_speed", "max_velocity", "max_acceleration", "max_jerk",
              "max_torque_rate", "position_lower", "position_upper", "profile", "moveit",
              "moveit_scaling"}

def spec_limits(d: dict | None, robot: RobotModel) -> Limits:
    """The spec's ``[limits]`` table (None: absent) as limits; a URDF robot's own limits,
    and its vendor profile, for every kind the table leaves out.

    Parameters
    ----------
    d : dict or None
    robot : RobotModel

    Returns
    -------
    Limits
    """
    urdf = hasattr(robot, "urdf_limits")
    profile = "auto" if d is None else d.get("profile", "auto")
    if not isinstance(profile, str) or profile not in CHOICES:
        raise ValueError(f"[limits] profile must be one of {list(CHOICES)}, got {profile!r}")
    if not urdf and profile not in ("auto", "none"):
        raise ValueError(f"[limits] profile {profile!r} needs a URDF arm ([robot] urdf = ...): "
                         "the built-in planar arm has no vendor profile")
    if d is not None and set(d) <= {"profile"}:  # a profile alone: the robot's own limits
        d = None
    if d is None:
        if not urdf:
            raise ValueError("section [limits] is missing (the built-in arm has no limits "
                             "of its own)")
        return Limits.from_urdf(robot, profile=profile)
    check_keys(d, LIMIT_KEYS, "[limits]")
    extra = {k: d[k] for k in ("stall_torque", "no_load_speed", "max_velocity",
                               "max_acceleration", "max_jerk", "max_torque_rate",
                               "position_lower", "position_upper") if k in d}
    if "torque_upper" in d and "torque_lower" not in d:  # else dropped for a URDF's efforts
        raise ValueError("[limits]: torque_upper needs torque_lower (N*m); for symmetric "
                         "limits give torque")
    given = [k for k in ("torque", "percent_of_static", "torque_lower") if k in d]
    if len(given) > 1 or (not given and not urdf):
        raise ValueError("[limits]: give exactly one of torque (symmetric, N*m), "
                         "percent_of_static (%) or torque_lower + torque_upper (N*m)")
    for k, v in list(extra.items()):
        extra[k] = as_vector(v, robot.dof, f"[limits] {k}")
    if urdf:  # the URDF's limits for every kind the spec does not give
        u = robot.urdf_limits()
        sources = {k: "spec" for k in (*given, *extra)}
        apply_profile(extra, sources, robot.joint_names, profile)
        if "max_velocity" not in extra:
            extra["max_velocity"] = u["velocity"]
            sources["velocity"] = "URDF velocity"
        if "position_lower" not in extra and "position_upper" not in extra:
            extra["position_lower"], extra["position_upper"] = (u["position_lower"],
                                                                u["position_upper"])
            sources["position"] = "URDF lower/upper"
        else:  # one side given: the other stays the URDF's (not "none")
            for side in ("position_lower", "position_upper"):
                if side not in extra:
                    extra[side] = u[side]
                    sources[side] = f"URDF {side.removeprefix('position_')}"
        if not given:
            base = Limits.from_urdf(robot, velocity=False, position=False)
            sources["torque"] = "URDF effort"
            lim = Limits(base.torque_lower, base.torque_upper, sources=sources,
                         description=f"URDF limits of {robot.name}, spec overrides "
                                     f"{sorted(k for k, v in sources.items() if v == 'spec')}",
                         **extra)
            lim.check_robot(robot)
            return lim
        extra["sources"] = sources
    if "torque" in d:
        lim = Limits.symmetric(as_vector(d["torque"], robot.dof, "[limits] torque"), **extra)
    elif "percent_of_static" in d:
        lim = Limits.percent_of_static(robot, d["percent_of_static"], **extra)
    else:
        if "torque_upper" not in d:
            raise ValueError("[limits]: torque_lower needs torque_upper")
        lim = Limits(as_vector(d["torque_lower"], robot.dof, "[limits] torque_lower"),
                     as_vector(d["torque_upper"], robot.dof, "[limits] torque_upper"), **extra)
    lim.check_robot(robot)
    return lim
