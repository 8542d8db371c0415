"""Actuator and joint limits.

Torque limits are per joint, lower and upper (N*m). Optional limits, each per joint and
``inf`` where absent:

* a linear torque-speed line (DC-motor model) given by ``stall_torque`` (N*m) and
  ``no_load_speed`` (rad/s): ``-stall (1 + qd/w0) <= tau <= stall (1 - qd/w0)``,
  i.e. ``|tau + stall * qd / w0| <= stall``, on top of the constant torque limits;
* joint positions in [``position_lower``, ``position_upper``] (rad);
* ``|qd| <= max_velocity`` (rad/s), ``|qdd| <= max_acceleration`` (rad/s^2),
  ``|qddd| <= max_jerk`` (rad/s^3);
* ``|d tau / dt| <= max_torque_rate`` (N*m/s): what a torque-controlled arm's controller
  refuses beyond (libfranka's ``kMaxTorqueRate``), the time derivative of the inverse
  dynamics along the motion.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace

import numpy as np

from .task import as_vector


def _optional(value, dof: int, label: str, positive: bool = True) -> np.ndarray:
    if value is None:
        return np.full(dof, np.inf)
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an integer like 10**400
        raise ValueError(f"{label} must be numbers (one per joint; inf for no limit)") \
            from None
    if arr.size == 1 and dof > 1:
        arr = np.full(dof, arr[0])
    if arr.size != dof:
        raise ValueError(f"{label} must have {dof} values (one per joint), got {arr.size}")
    if np.any(np.isnan(arr)):
        raise ValueError(f"{label} must not be NaN, got {arr.tolist()}")
    if positive and np.any(arr <= 0):
        raise ValueError(f"{label} must be > 0 (use inf for no limit), got {arr.tolist()}")
    return arr


@dataclass(frozen=True)
class Limits:
    """Limits of every joint, SI units.

    Attributes
    ----------
    torque_lower, torque_upper : ndarray (dof,)
        Constant torque limits (N*m); ``torque_lower < torque_upper``.
    stall_torque, no_load_speed : ndarray (dof,)
        Torque-speed line per joint (N*m, rad/s); ``inf`` disables it.
    position_lower, position_upper : ndarray (dof,)
        Joint position limits (rad); ``-inf``/``inf`` for none.
    max_velocity, max_acceleration, max_jerk : ndarray (dof,)
        Symmetric bounds (rad/s, rad/s^2, rad/s^3); ``inf`` for none.
    max_torque_rate : ndarray (dof,)
        Symmetric bound on the torque's rate of change (N*m/s); ``inf`` for none.
    description : str
        Where the limits came from, in words.
    sources : dict
        Per kind of limit (``torque``, ``velocity``, ``position``, ...), where its values
        came from (e.g. ``"URDF effort"``), and under ``absent`` the limits a source
        left out (never silently "no limit").
    torque_reserve : float
        Fraction in [0, 1) of the actuators' torque kept free for feedback: the torque
        limits above (constant and stall) are then the actuators' times
        ``1 - torque_reserve``, what a plan is made and certified within;
        :meth:`actuator` gives the actuators' own (:meth:`reserved` makes them).
    """

    torque_lower: np.ndarray
    torque_upper: np.ndarray
    stall_torque: np.ndarray | None = None
    no_load_speed: np.ndarray | None = None
    position_lower: np.ndarray | None = None
    position_upper: np.ndarray | None = None
    max_velocity: np.ndarray | None = None
    max_acceleration: np.ndarray | None = None
    max_jerk: np.ndarray | None = None
    max_torque_rate: np.ndarray | None = None
    description: str = field(default="", compare=False)
    sources: dict = field(default_factory=dict, compare=False)
    torque_reserve: float = 0.0

    def __post_init__(self):
        lo = as_vector(self.torque_lower, None, "torque_lower")
        dof = lo.size
        hi = as_vector(self.torque_upper, dof, "torque_upper")
        if np.any(lo >= hi):
            bad = [j for j in range(dof) if lo[j] >= hi[j]]
            raise ValueError(f"torque_lower must be below torque_upper for every joint; "
                             f"joints {bad} have lower {lo[bad].tolist()} >= upper "
                             f"{hi[bad].tolist()} N*m")
        set_ = object.__setattr__
        set_(self, "torque_lower", lo)
        set_(self, "torque_upper", hi)
        for label in ("stall_torque", "no_load_speed", "max_velocity", "max_acceleration",
                      "max_jerk", "max_torque_rate"):
            set_(self, label, _optional(getattr(self, label), dof, label))
        st, w0 = self.stall_torque, self.no_load_speed
        if np.any(np.isfinite(st) != np.isfinite(w0)):
            raise ValueError("stall_torque and no_load_speed must be given together for each "
                             "joint (both finite or both inf)")
        plo = _optional(self.position_lower, dof, "position_lower", positive=False)
        phi = _optional(self.position_upper, dof, "position_upper", positive=False)
        if self.position_lower is None:
            plo = -np.abs(plo)
        if np.any(plo >= phi):
            raise ValueError(f"position_lower must be below position_upper, got "
                             f"{plo.tolist()} and {phi.tolist()} rad")
        set_(self, "position_lower", plo)
        set_(self, "position_upper", phi)
        set_(self, "torque_reserve", check_reserve(self.torque_reserve, "torque_reserve"))

    # ---------------------------------------------------------------- constructors
    @classmethod
    def symmetric(cls, max_torque: Sequence[float], **kwargs) -> Limits:
        """Limits ``-max_torque <= tau <= max_torque`` (N*m, one value per joint).

        Parameters
        ----------
        max_torque : sequence of float
            Per joint, the torque magnitude (N*m, > 0).
        **kwargs
            Other :class:`Limits` fields.
        """
        m = as_vector(max_torque, None, "max_torque")
        if np.any(m <= 0):
            raise ValueError(f"max_torque must be > 0 N*m for every joint, got {m.tolist()}")
        kwargs.setdefault("description", "+/- " + ", ".join(f"{x:.6g}" for x in m) + " N*m")
        return cls(-m, m, **kwargs)

    @classmethod
    def percent_of_static(cls, robot, percent: Sequence[float], **kwargs) -> Limits:
        """Symmetric limits at ``percent`` of the robot's static effort (paper §3.2.4).

        Parameters
        ----------
        robot : RobotModel
        percent : sequence of float
            Per joint, percent of the static effort (50 means half of it). Values that
            all look like fractions (<= 1.5) get a warning: 0.5 means 0.5 %.
        **kwargs
            Other :class:`Limits` fields (velocity, position, ... limits).

        Returns
        -------
        Limits
        """
        p = as_vector(percent, robot.dof, "torque limit percentage")
        if np.any(p <= 0):
            raise ValueError(f"torque limit percentages must be > 0, got {p.tolist()}")
        if np.all(p <= 1.5):
            import warnings

            warnings.warn(f"torque limit percentages {p.tolist()} are all <= 1.5: these are "
                          f"percent (50 = half the static effort), so {p.tolist()} means "
                          f"{p.tolist()} %, not {(100 * p).tolist()} %", UserWarning,
                          stacklevel=2)
        effort = robot.static_effort()
        if np.any(effort <= 0):
            raise ValueError("the robot's static effort is zero for some joint; give torque "
                             "limits in N*m instead of percentages")
        kwargs.setdefault("description", " ".join(f"{x:g}%" for x in p) + " of static effort")
        return cls.symmetric(effort * p / 100.0, **kwargs)

    @classmethod
    def from_urdf(cls, robot, torque_scale: float = 1.0, velocity: bool = True,
                  position: bool = True, profile: str | None = "auto", **kwargs) -> Limits:
        """The limits a URDF gives its joints: effort (N*m), velocity (rad/s), position --
        and, by default, the arm's vendor profile for the kinds a URDF cannot state
        (:mod:`strongarm.model.robots.profiles`: the Panda's libfranka acceleration, jerk
        and torque-rate limits).

        Parameters
        ----------
        robot : URDFRobot
            A robot read from a URDF (with :meth:`~strongarm.model.robots.URDFRobot.urdf_limits`).
        torque_scale : float
            Factor (> 0) on the URDF's effort limits (e.g. 0.5 for half the rating).
        velocity, position : bool
            Also take the URDF's velocity and position limits.
        profile : str or None
            ``"auto"``: the vendor profile matching the arm's joints, if any; ``"none"`` or
            None: none; or a profile's name. Its limits fill the kinds ``kwargs`` leaves out.
        **kwargs
            Other :class:`Limits` fields, which replace the URDF's of the same kind.

        Returns
        -------
        Limits
            ``sources`` says which limits came from the URDF and which the URDF left out.

        Raises
        ------
        ValueError
            If the URDF gives no effort limit (absent or 0) for some joint: a torque
            limit is needed, and "none" is never assumed.
        """
        if not hasattr(robot, "urdf_limits"):
            raise ValueError(f"Limits.from_urdf needs a robot read from a URDF, got "
                             f"{type(robot).__name__}")
        if not (np.isfinite(torque_scale) and torque_scale > 0):
            raise ValueError(f"torque_scale must be finite and > 0, got {torque_scale}")
        u = robot.urdf_limits()
        names = list(robot.joint_names)
        effort = u["effort"]
        missing = [names[j] for j in range(robot.dof) if not np.isfinite(effort[j])]
        if missing and "torque_lower" not in kwargs:
            raise ValueError(f"the URDF gives no effort limit (absent or 0) for joint(s) "
                             f"{missing}: give torque limits (N*m) instead")
        sources = {"torque": f"URDF effort x {torque_scale:g}"}
        sources |= {k: "given" for k in kwargs if k not in ("description", "sources")}
        absent = []
        lo, hi = kwargs.pop("torque_lower", -effort * torque_scale), kwargs.pop(
            "torque_upper", effort * torque_scale)
        if velocity and "max_velocity" not in kwargs:
            v = u["velocity"]
            absent += [f"{names[j]}: velocity" for j in range(robot.dof) if not np.isfinite(v[j])]
            kwargs["max_velocity"] = v
            sources["velocity"] = "URDF velocity"
        if position and "position_lower" not in kwargs and "position_upper" not in kwargs:
            kwargs["position_lower"], kwargs["position_upper"] = u["position_lower"], \
                u["position_upper"]
            absent += [f"{names[j]}: position" for j in range(robot.dof)
                       if not (np.isfinite(u["position_lower"][j])
                               and np.isfinite(u["position_upper"][j]))]
            sources["position"] = "URDF lower/upper"
        if absent:
            sources["absent"] = absent
        vendor = apply_profile(kwargs, sources, names, profile)
        kwargs.setdefault("description", f"URDF limits of {robot.name}"
                          + (f" (effort x {torque_scale:g})" if torque_scale != 1 else "")
                          + (f", {vendor} profile" if vendor else ""))
        return cls(lo, hi, sources=sources, **kwargs)

    # ---------------------------------------------------------------- queries
    @property
    def dof(self) -> int:
        return self.torque_lower.size

    def check_robot(self, robot) -> None:
        """Raise ``ValueError`` unless the limits fit ``robot``'s joint count.

        Parameters
        ----------
        robot : RobotModel
            The arm.
        """
        if robot.dof != self.dof:
            raise ValueError(f"limits are given for {self.dof} joints, robot {robot.name!r} "
                             f"has {robot.dof}")

    @property
    def has_torque_speed(self) -> bool:
        return bool(np.any(np.isfinite(self.stall_torque)))

    @property
    def has_position(self) -> bool:
        return bool(np.any(np.isfinite(self.position_lower) | np.isfinite(self.position_upper)))

    @property
    def has_velocity(self) -> bool:
        return bool(np.any(np.isfinite(self.max_velocity)))

    @property
    def has_acceleration(self) -> bool:
        return bool(np.any(np.isfinite(self.max_acceleration)))

    @property
    def has_jerk(self) -> bool:
        return bool(np.any(np.isfinite(self.max_jerk)))

    @property
    def has_torque_rate(self) -> bool:
        return bool(np.any(np.isfinite(self.max_torque_rate)))

    @property
    def continuous_acceleration(self) -> bool:
        """A jerk or torque-rate limit: the acceleration (and the torque) must not jump,
        so a motion from rest starts, and one to rest ends, with zero acceleration."""
        return self.has_jerk or self.has_torque_rate

    def beyond_torque(self) -> list[str]:
        """The kinds of limit set besides the constant torque limits (``"torque-speed"``,
        ``"position"``, ``"velocity"``, ``"acceleration"``, ``"jerk"``, ``"torque-rate"``): what
        a method that imposes only constant torque limits must say it ignores.

        Returns
        -------
        list of str
        """
        return [name for name, flag in (("torque-speed", self.has_torque_speed),
                                        ("position", self.has_position),
                                        ("velocity", self.has_velocity),
                                        ("acceleration", self.has_acceleration),
                                        ("jerk", self.has_jerk),
                                        ("torque-rate", self.has_torque_rate)) if flag]

    def scaled(self, factor: float) -> Limits:
        """Torque limits (constant and stall) multiplied by ``factor`` > 0.

        Parameters
        ----------
        factor : float
            Factor (> 0) on the constant torque limits and the stall torques.
        """
        if not factor > 0:
            raise ValueError(f"factor must be > 0, got {factor}")
        return replace(self, torque_lower=self.torque_lower * factor,
                       torque_upper=self.torque_upper * factor,
                       stall_torque=self.stall_torque * factor,
                       description=f"{factor:g} x ({self.description})")

    def reserved(self, fraction: float) -> Limits:
        """These limits with ``fraction`` of the actuators' torque kept free for feedback:
        the constant torque limits and the stall torques of :meth:`actuator` times
        ``1 - fraction`` (the plan is made and certified within them); 0: the actuators'.

        Parameters
        ----------
        fraction : float
            In [0, 1) (0.05: 5 % of every torque limit kept in reserve).

        Returns
        -------
        Limits
            ``torque_reserve`` = ``fraction``; a reserve these limits already keep is
            replaced, not added to.
        """
        f = check_reserve(fraction, "torque reserve")
        if f == self.torque_reserve:
            return self
        full = self.actuator()
        if f == 0:
            return full
        return replace(full.scaled(1.0 - f), torque_reserve=f, sources=dict(full.sources),
                       description=f"{full.description}{RESERVE_WORDS % (100 * f)}")

    def actuator(self) -> Limits:
        """The actuators' own limits: these without their ``torque_reserve`` (the torques
        divided by ``1 - torque_reserve``); what a tracking controller saturates at.

        Returns
        -------
        Limits
        """
        r = self.torque_reserve
        if r == 0:
            return self
        k = 1.0 / (1.0 - r)
        return replace(self, torque_lower=self.torque_lower * k,
                       torque_upper=self.torque_upper * k, stall_torque=self.stall_torque * k,
                       torque_reserve=0.0, sources=dict(self.sources),
                       description=self.description.removesuffix(RESERVE_WORDS % (100 * r)))

    def torque_range(self) -> np.ndarray:
        """A scale per joint (N*m) for normalising torque violations."""
        return np.maximum(np.abs(self.torque_lower), np.abs(self.torque_upper))

    def to_dict(self) -> dict:
        """JSON-ready form; ``inf`` becomes ``None``."""
        out: dict = {"units": {"torque": "N*m", "position": "rad", "velocity": "rad/s",
                               "acceleration": "rad/s^2", "jerk": "rad/s^3",
                               "torque_rate": "N*m/s"},
                     "description": self.description}
        for f in fields(self):
            if f.name in ("description", "sources", "torque_reserve"):
                continue
            v = np.asarray(getattr(self, f.name), dtype=float)
            out[f.name] = [None if not np.isfinite(x) else float(x) for x in v]
        out["lower"] = out["torque_lower"]
        out["upper"] = out["torque_upper"]
        if self.sources:
            out["sources"] = self.sources
        if self.torque_reserve:  # the actuators' own beside the reduced limits above
            full = self.actuator()
            out["torque_reserve"] = float(self.torque_reserve)
            out["actuator"] = {k: [None if not np.isfinite(x) else float(x) for x in v]
                               for k, v in (("torque_lower", full.torque_lower),
                                            ("torque_upper", full.torque_upper),
                                            ("stall_torque", full.stall_torque))}
        return out

    @classmethod
    def from_dict(cls, d: dict) -> Limits:
        """Rebuild limits from their :meth:`to_dict` form.

        Parameters
        ----------
        d : dict
            The :meth:`to_dict` form (``None`` for no limit).
        """
        names = {f.name for f in fields(cls)}
        kw = {}
        for k, v in d.items():
            if k in ("units", "lower", "upper", "actuator"):  # derived
                continue
            if k not in names:
                raise ValueError(f"unknown limits field {k!r}; expected one of {sorted(names)}")
            if k in ("description", "sources", "torque_reserve"):
                kw[k] = v
                continue
            kw[k] = None if v is None else [np.inf if x is None else x for x in v]
        for k in ("position_lower",):
            if kw.get(k) is not None:
                kw[k] = [-np.inf if not np.isfinite(x) else x for x in kw[k]]
        return cls(**kw)


def apply_profile(kwargs: dict, sources: dict, joint_names, profile: str | None = "auto"
                  ) -> str | None:
    """Fill ``kwargs`` (Limits fields) with the vendor profile's limits for the kinds not
    given, saying so in ``sources`` (in place); returns the profile's name, or None.

    Parameters
    ----------
    kwargs : dict
        :class:`Limits` fields given so far; the profile never replaces one.
    sources : dict
        Per kind, where its values come from.
    joint_names : sequence of str
        The arm's moving joints.
    profile : str or None
        As :meth:`Limits.from_urdf`'s.
    """
    from .robots.profiles import profile_for

    p = profile_for(joint_names, profile)
    if p is None:
        return None
    for key, values in p.values_for(joint_names).items():
        if key not in kwargs:
            kwargs[key] = values
            sources[key.removeprefix("max_").replace("_", "-")] = f"{p.name} profile ({p.source})"
    return p.name


RESERVE_WORDS = ", %g %% torque reserve kept"  # a reserve, as a description says it


def check_reserve(value, label: str) -> float:
    """A torque reserve as a fraction in [0, 1), or ValueError naming ``label``."""
    try:
        f = float(value)
    except (TypeError, ValueError, OverflowError):
        f = math.nan
    if isinstance(value, bool) or not (math.isfinite(f) and 0 <= f < 1):
        raise ValueError(f"{label} must be a fraction in [0, 1) of the torque limits "
                         f"(0.05: 5 %), got {value!r}")
    return f


def _holding_bounds(limits: Limits) -> tuple[np.ndarray, np.ndarray]:
    """The torque bounds at zero speed: the constant limits and a torque-speed line's
    stall torque, whichever is tighter (N*m)."""
    return (np.maximum(limits.torque_lower, -limits.stall_torque),
            np.minimum(limits.torque_upper, limits.stall_torque))


def holding_ratios(robot, limits: Limits, q) -> np.ndarray:
    """Per joint, the torque that holds the arm (with its payload) at rest at posture
    ``q`` -- its inverse dynamics at zero velocity and acceleration, gravity alone -- as a
    multiple of the limit on that side (the constant limit, and the stall torque of a
    torque-speed line, which binds at zero speed): above 1 the posture cannot be held.

    Parameters
    ----------
    robot : RobotModel
    limits : Limits
    q : sequence of float
        The posture (rad).

    Returns
    -------
    ndarray (dof,)
        ``inf`` where the torque is beyond a limit of its own sign (a limit that excludes
        zero).
    """
    q = np.atleast_2d(np.asarray(q, float))
    z = np.zeros_like(q)
    tau = np.asarray(robot.inverse_dynamics(q, z, z), float).reshape(-1)
    lower, upper = _holding_bounds(limits)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(tau >= 0, tau / upper, tau / lower)
    # a limit on the wrong side of zero: the holding torque is outside it whatever it is
    return np.where((tau > upper) & (upper <= 0) | (tau < lower) & (lower >= 0), np.inf,
                    np.where(np.isfinite(ratio), np.maximum(ratio, 0.0), 0.0))


def unheld_notes(robot, task, limits: Limits) -> list[str]:
    """The ends of ``task`` at rest that the arm cannot hold within ``limits``, in words:
    ``"panda_joint2 needs 1.12x its torque limit to hold the end posture at rest"``
    (:func:`holding_ratios`). Such a task is not refused: a plan may arrive there still
    accelerating (the paper's low torque levels do), but the arm cannot stay, and a
    search that fails has that reason first.

    Parameters
    ----------
    robot : RobotModel
    task : Task
    limits : Limits

    Returns
    -------
    list of str
        One per end (start, end) that cannot be held; empty when both can, or when an
        end is not at rest.
    """
    out = []
    names = list(robot.joint_names)
    for end, q, v in (("start", task.start_position, task.start_velocity),
                      ("end", task.end_position, task.end_velocity)):
        if np.any(v):
            continue  # moving there: holding it is not asked
        r = holding_ratios(robot, limits, q)
        bad = [j for j in np.argsort(-r) if r[j] > 1.0]
        if bad:
            who = " and ".join(f"{names[j]} {r[j]:.3g}x" if k else
                               f"{names[j]} needs {r[j]:.3g}x" for k, j in enumerate(bad))
            what = "its torque limit" if len(bad) == 1 else "their torque limits"
            out.append(f"{who} {what} to hold the {end} posture at rest")
    return out


def fixed_end_excess(robot, task, limits: Limits, limit_rel: float = 1e-6) -> str:
    """Why no plan can do ``task``, if an end's state is given whole (position, velocity and
    acceleration: an end at rest under a jerk or torque-rate limit has zero acceleration,
    :meth:`~strongarm.model.task.Task.from_rest_smoothly`) and the torque it needs there,
    the robot's inverse dynamics at that state, exceeds a torque limit by more than ten
    times the certificate's relative tolerance ``limit_rel``; else ``""``. Every plan has
    exactly that torque at that instant, so such a request can be answered at once.

    Parameters
    ----------
    robot : RobotModel
    task : Task
    limits : Limits
    limit_rel : float
        The certificate's tolerance, relative to each joint's torque range.

    Returns
    -------
    str
        The reasons, one per such end, joined by "; ".
    """
    names = list(robot.joint_names)
    lower, upper = _holding_bounds(limits)
    slack = 10.0 * limit_rel * (limits.torque_upper - limits.torque_lower)
    out = []
    for end, q, v, a in (("start", task.start_position, task.start_velocity,
                          task.start_acceleration),
                         ("end", task.end_position, task.end_velocity, task.end_acceleration)):
        if a is None:
            continue  # a plan chooses its acceleration there
        tau = np.asarray(robot.inverse_dynamics(np.atleast_2d(q), np.atleast_2d(v),
                                                np.atleast_2d(a)), float).reshape(-1)
        over = np.flatnonzero((tau > upper + slack) | (tau < lower - slack))
        if over.size:
            j = int(over[np.argmax(np.abs(tau[over]))])
            how = ("at rest with zero acceleration (as a jerk or torque-rate limit makes it)"
                   if not (np.any(v) or np.any(a)) else "given whole (position, velocity, "
                   "acceleration)")
            out.append(f"the {end} state is {how} and needs {tau[j]:.4g} N*m at {names[j]}, "
                       f"beyond its limits [{lower[j]:.4g}, {upper[j]:.4g}]: no plan can "
                       f"{end} there")
    return "; ".join(out)
