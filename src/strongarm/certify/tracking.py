"""The tracking check: does the plan survive a payload that is not the planned one?

:func:`track` simulates the arm under the controller a robot would run:

    tau = sat( tau_ff(t) + Kp (q_d(t) - q) + Kd (qd_d(t) - qd) )

where ``tau_ff`` is the planned torque (the inverse dynamics of the plan with the
*planned* payload), ``Kp``, ``Kd`` diagonal PD gains, and ``sat`` the actuators: the
constant torque limits and, where given, the torque-speed line. The simulated arm
carries a payload heavier than planned by ``mass_error`` times the planned mass
(negative: lighter), same centre of mass and inertia shape
(:func:`~strongarm.model.robots.payload.with_payload_mass`), and moves by its *reference*
forward dynamics (Pinocchio's ABA, not the planner's equations). It reports the largest
tracking error (rad) and the peak torque use (fraction of the limit) over [0, T].

:func:`robustness` is the short form that ``strongarm solve`` and ``strongarm payload``
run after every verified plan: the default controller at -5 % and +5 % of the planned
mass (at the two ends of a payload interval), reporting each case's largest tracking
error and saturated fraction; :func:`fragility` judges them (:data:`FRAGILE_CRITERION`).

The controller saturates at the actuators' own torque limits
(:meth:`~strongarm.model.limits.Limits.actuator`): a plan made with a torque reserve
(:meth:`~strongarm.model.limits.Limits.reserved`) leaves that reserve to the feedback.

Default gains come from the arm's inertia at the start posture: joint ``j`` gets
``Kp = A_jj(q0) w^2`` and ``Kd = 2 A_jj(q0) w`` (critically damped, ``w = 2 pi f``,
``f`` = :data:`DEFAULT_BANDWIDTH_HZ`), so every joint responds alike.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import OptimizeResult

from ..files.plans import Plan, plan_of
from ..files.schema import TrackingDocument, to_builtins
from ..model.limits import Limits
from ..model.robots.base import RobotModel
from ..model.robots.payload import with_payload_mass
from .tracked import clearance_entry, tracked_clearance

DEFAULT_BANDWIDTH_HZ = 5.0  # Hz: a position loop an industrial arm's servo drives manage
DAMPING = 1.0  # critical
MAX_MASS_ERROR = 10.0  # +-1000 % of the planned mass
# robustness(): what solve and payload check after every plan
ROBUSTNESS_MASS_ERROR = 0.05  # +-5 % of the planned payload mass
ROBUSTNESS_LIMIT_RAD = 0.01  # a larger error at +5 %: the plan rides its torque limits
ROBUSTNESS_SAMPLES = 201  # the errors and saturation measured there (and at the knots)
ROBUSTNESS_TOL = 1e-6  # DOP853 rtol = atol: within 2e-5 rad of 1e-10 (measured), 3-4x faster
FRAGILE_CRITERION = (
    "fragile: at some mass of the tracking check (-5 % and +5 %, or a payload interval's "
    f"ends) the simulation fails, some joint's command saturates at any sample, the "
    f"tracked motion collides with the scene (an exact distance below 0 at a sample), or "
    f"the tracking error exceeds {ROBUSTNESS_LIMIT_RAD:g} rad")


def _python(value):
    """A numpy scalar as its Python value (other values as they are)."""
    return value.item() if isinstance(value, np.generic) else value


class TrackingResult(OptimizeResult):
    """Outcome of :func:`track` (a :class:`scipy.optimize.OptimizeResult`; SI units).

    Attributes
    ----------
    success : bool
        The simulation reached T (it does not judge the errors: that is the user's).
    message : str
    max_tracking_error : float
        Largest ``|q - q_d|`` over [0, T] and the joints (rad).
    max_tracking_error_joint : str
    max_tracking_error_time : float
        When (s).
    peak_torque_use : float
        Largest commanded torque as a fraction of its limit (1: saturated).
    peak_torque_joint : str
    saturated_fraction : float
        Fraction of the samples at which some joint's command was saturated.
    saturated_joint : str or None
        The joint saturated at the most samples (None: none was).
    final_state_error : float
        ``max |q - q_d|, |qd - qd_d|`` at T (rad, rad/s).
    mass_planned_kg, mass_true_kg, mass_error : float
        The payload planned for, simulated, and their relative difference.
    kp, kd : ndarray
        PD gains per joint (N*m/rad, N*m*s/rad).
    gains : str
        Where the gains came from, in words.
    t : ndarray (K,)
        Sample times (s).
    q, q_desired, qd, qd_desired, error, tau_command, torque_use : ndarray (K, dof)
        Simulated and planned positions (rad) and velocities (rad/s), ``q - q_d`` (rad),
        the saturated command (N*m) and its use of the limit (fraction).
    joint_names : list of str
    states : callable
        ``t -> (q, qd, qdd)`` of the simulated motion at any times up to
        ``simulated_to`` (s): its clearance is measured from it
        (:func:`strongarm.certify.tracked.tracked_clearance`).
    """

    def __repr__(self) -> str:
        return (f"<TrackingResult: mass {100 * self.mass_error:+.3g} %: max tracking error "
                f"{self.max_tracking_error:.3g} rad, peak torque use "
                f"{self.peak_torque_use:.3g}>")

    def to_dict(self) -> dict:
        """JSON-ready form (format ``strongarm.tracking/1``): the
        :class:`~strongarm.files.schema.TrackingDocument` of :meth:`document`.

        Returns
        -------
        dict
        """
        return to_builtins(self.document())

    def document(self) -> TrackingDocument:
        """The result as its typed document (format ``strongarm.tracking/1``).

        Returns
        -------
        TrackingDocument
        """
        arrays = ("t", "q", "q_desired", "qd", "qd_desired", "error", "tau_command",
                  "torque_use")
        scalars = ("max_tracking_error", "max_tracking_error_joint",
                   "max_tracking_error_time", "peak_torque_use", "peak_torque_joint",
                   "saturated_fraction", "final_state_error", "mass_planned_kg",
                   "mass_true_kg", "mass_error", "gains", "joint_names", "robot", "task")
        return TrackingDocument(
            units={"t": "s", "q": "rad", "qd": "rad/s", "error": "rad",
                   "tau_command": "N*m", "torque_use": "fraction of the torque limit",
                   "kp": "N*m/rad", "kd": "N*m*s/rad", "mass": "kg",
                   "mass_error": "fraction of the planned mass"},
            success=bool(self.success), message=str(self.message),
            **{k: _python(self.get(k)) for k in scalars},
            kp=np.asarray(self.kp).tolist(), kd=np.asarray(self.kd).tolist(),
            **{k: np.asarray(self[k]).tolist() for k in arrays})

    def save(self, path: str) -> None:
        """Write :meth:`to_dict` as JSON, atomically.

        Parameters
        ----------
        path : str
            Output file (``.json``).
        """
        from ..files.atomic import write_json

        write_json(str(path), self.to_dict())


def default_gains(robot: RobotModel, q0, bandwidth_hz: float = DEFAULT_BANDWIDTH_HZ
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Critically damped PD gains from the inertia at posture ``q0``.

    Parameters
    ----------
    robot : RobotModel
    q0 : array_like
        Posture (rad).
    bandwidth_hz : float
        Natural frequency of each joint's loop (Hz).

    Returns
    -------
    kp, kd : ndarray
        N*m/rad and N*m*s/rad per joint: ``A_jj w^2`` and ``2 A_jj w``, ``w = 2 pi f``.
    """
    w = 2.0 * math.pi * float(bandwidth_hz)
    a = np.diag(robot.mass_matrix(np.asarray(q0, dtype=float))).copy()
    return a * w * w, 2.0 * DAMPING * a * w


def _vector(value, dof: int, label: str) -> np.ndarray:
    v = np.asarray(value, dtype=float).ravel()
    if v.size == 1:
        v = np.full(dof, v[0])
    if v.size != dof:
        raise ValueError(f"{label} needs 1 or {dof} values (one per joint), got {v.size}")
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ValueError(f"{label} must be finite and >= 0, got {v.tolist()}")
    return v


def _saturation(limits: Limits):
    """``(tau, qd) -> tau`` clipped to what the actuators give at speed ``qd``."""
    lo, hi = limits.torque_lower, limits.torque_upper
    if not limits.has_torque_speed:
        return lambda tau, qd: np.clip(tau, lo, hi)
    st, w0 = limits.stall_torque, limits.no_load_speed
    fin = np.isfinite(st)
    k = np.where(fin, np.where(fin, st, 0.0) / np.where(fin, w0, 1.0), 0.0)
    st_f = np.where(fin, st, np.inf)

    def sat(tau, qd):
        top = np.minimum(hi, st_f - k * qd)
        bottom = np.minimum(np.maximum(lo, -st_f - k * qd), top)
        return np.clip(tau, bottom, top)

    return sat


def _use(tau: np.ndarray, limits: Limits) -> np.ndarray:
    """``tau`` as a fraction of the limit on its side (1: at the limit)."""
    lo, hi = limits.torque_lower, limits.torque_upper
    span = np.maximum(np.abs(lo), np.abs(hi))
    up = np.where(hi > 0, tau / np.where(hi > 0, hi, 1.0), np.abs(tau) / span)
    down = np.where(lo < 0, tau / np.where(lo < 0, lo, -1.0), np.abs(tau) / span)
    return np.where(tau >= 0, up, down)


def track(result, mass_error: float = 0.05, kp=None, kd=None,
          bandwidth_hz: float = DEFAULT_BANDWIDTH_HZ, samples: int = 1001,
          rtol: float = 1e-10, atol: float = 1e-10) -> TrackingResult:
    """Simulate a plan under feed-forward plus PD control with a wrong payload mass.

    Parameters
    ----------
    result : TrajectoryResult, SavedResult or dict
        A verified plan (:func:`strongarm.files.plans.plan_of`).
    mass_error : float
        The simulated payload is ``(1 + mass_error)`` times the planned one (0.05: 5 %
        heavier; negative: lighter; at least -1).
    kp, kd : float or array_like, optional
        PD gains (N*m/rad, N*m*s/rad), one value or one per joint; default
        :func:`default_gains` at the start posture.
    bandwidth_hz : float
        Natural frequency of the default gains (Hz).
    samples : int
        Evenly spaced samples over [0, T] where the errors are measured and stored (the
        knots are added).
    rtol, atol : float
        Tolerances of the integration (DOP853).

    Returns
    -------
    TrackingResult

    Raises
    ------
    ValueError
        For a mass error below -100 % or beyond +-1000 %, a plan without payload and a
        non-zero mass error, bad gains, or a result that is not a verified plan.
    """
    return _track(plan_of(result), mass_error, kp, kd, bandwidth_hz, samples, rtol, atol)


def _track(plan: Plan, mass_error, kp, kd, bandwidth_hz, samples, rtol, atol
           ) -> TrackingResult:
    """:func:`track` of a plan already rebuilt (:func:`robustness` tracks one plan twice)."""
    if not plan.verified:
        raise ValueError(f"{plan.where}: did not pass verification; only a verified plan "
                         "is tracked")
    if plan.limits is None:
        raise ValueError(f"{plan.where}: has no limits (the actuators' saturation)")
    e = float(mass_error)
    if not math.isfinite(e) or e < -1.0 or abs(e) > MAX_MASS_ERROR:
        raise ValueError(f"mass error must be a fraction in [-1, {MAX_MASS_ERROR:g}] of the "
                         f"planned mass, got {mass_error!r}")
    if int(samples) != samples or samples < 2:
        raise ValueError(f"samples must be an integer >= 2, got {samples}")
    if not (math.isfinite(bandwidth_hz) and bandwidth_hz > 0):
        raise ValueError(f"bandwidth must be finite and > 0 Hz, got {bandwidth_hz}")
    m_plan = plan.payload_kg
    if m_plan == 0 and e != 0:
        raise ValueError(f"{plan.where}: the plan carries no payload (0 kg), so a mass "
                         "error of a fraction of it changes nothing")
    dof = plan.robot.dof
    q0 = plan.task.start_position
    kp0, kd0 = default_gains(plan.robot, q0, bandwidth_hz)
    given = [label for label, v in (("kp", kp), ("kd", kd)) if v is not None]
    kp = kp0 if kp is None else _vector(kp, dof, "kp")
    kd = kd0 if kd is None else _vector(kd, dof, "kd")
    gains = (f"from the inertia at the start posture: kp = A_jj(q0) w^2, kd = 2 A_jj(q0) w, "
             f"w = 2 pi x {bandwidth_hz:g} Hz (critically damped)")
    if given:
        gains = f"{' and '.join(given)} given" + (f"; the other {gains}" if len(given) < 2
                                                 else "")
    m_true = m_plan * (1.0 + e)
    true_robot = with_payload_mass(plan.robot, m_true) if m_plan > 0 else plan.robot
    sim = _simulate(plan, true_robot, kp, kd, int(samples), rtol, atol)
    return _outcome(plan, sim, kp, kd, gains, m_plan, m_true, e)


def _inverse_dynamics(robot: RobotModel):
    """A fast ``(q, qd, qdd) -> tau`` of the planned arm: Pinocchio's RNEA where the robot
    has a Pinocchio model (equal to the planner's equations to round-off; a test checks
    it), else the robot's own."""
    make = getattr(robot, "pinocchio_model", None)
    if make is None:
        f = robot.inverse_dynamics_function
        return lambda q, qd, qdd: np.asarray(f(q, qd, qdd)).ravel()
    import pinocchio as pin

    model = make()
    data = model.createData()
    return lambda q, qd, qdd: pin.rnea(model, data, q, qd, qdd).copy()


def _pieces(traj, breaks: np.ndarray) -> list[np.ndarray]:
    """Per interval between ``breaks`` (which include every knot), the plan as a cubic in
    the local time ``tau = t - a``: (4, 3 dof), the coefficients of tau^0..3 in q, qd and
    qdd side by side (the jerk is constant there)."""
    a, b = breaks[:-1], breaks[1:]
    q, qd, qdd = traj.states(a)
    jerk = traj.evaluate(0.5 * (a + b), 3)
    z = np.zeros_like(q[0])
    # rows: powers 0..3 of tau; columns: q, qd, qdd
    return [np.array([np.concatenate([q[i], qd[i], qdd[i]]),
                      np.concatenate([qd[i], qdd[i], jerk[i]]),
                      np.concatenate([0.5 * qdd[i], 0.5 * jerk[i], z]),
                      np.concatenate([jerk[i] / 6.0, z, z])]) for i in range(a.size)]


def _simulate(plan: Plan, true_robot: RobotModel, kp, kd, samples, rtol, atol) -> dict:
    traj, dof = plan.trajectory, plan.robot.dof
    T = traj.duration
    fd = true_robot.forward_dynamics_reference()
    rnea = _inverse_dynamics(plan.robot)
    sat = _saturation(plan.limits.actuator())  # the reserve is the feedback's

    def desired(c, tau):
        # c: (4, 3 dof), the powers of tau to q, qd, qdd at once (one small product: the
        # right-hand side runs some 10,000 times)
        out = np.array([1.0, tau, tau * tau, tau * tau * tau]) @ c
        return out[:dof], out[dof:2 * dof], out[2 * dof:]

    def command(c, tau, q, qd):
        qa, qda, qdda = desired(c, tau)
        return sat(rnea(qa, qda, qdda) + kp * (qa - q) + kd * (qda - qd), qd)

    # the feed-forward's jerk jumps at the knots: integrate piece by piece
    breaks = np.unique(np.concatenate([[0.0, T]] + [traj.knot_times(j) for j in range(dof)]))
    coeffs = _pieces(traj, breaks)
    grid = np.unique(np.concatenate([np.linspace(0.0, T, samples), breaks]))
    y = np.concatenate([plan.task.start_position, plan.task.start_velocity])
    ys = np.full((grid.size, 2 * dof), np.nan)
    ys[0] = y
    tau_cmd = np.full((grid.size, dof), np.nan)
    ok, msg = True, "simulated to T"
    dense = []  # (a, b, the piece's dense output, its coefficients): the motion at any t
    for k, (a, b) in enumerate(zip(breaks[:-1], breaks[1:], strict=True)):
        c = coeffs[k]

        def rhs(t, y, c=c, a=a):
            q, qd = y[:dof], y[dof:]
            return np.concatenate([qd, fd(q, qd, command(c, t - a, q, qd))])

        sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=atol,
                        dense_output=True)
        if not sol.success or not np.all(np.isfinite(sol.y)):
            ok, msg = False, f"integration failed at t = {a:.6g} s: {sol.message}"
            break
        dense.append((a, b, sol.sol, c))
        inside = np.flatnonzero((grid >= a) & (grid <= b))
        ys[inside] = sol.sol(grid[inside]).T
        ys[inside[-1]] = y = sol.y[:, -1]
        for i in inside:
            tau_cmd[i] = command(c, grid[i] - a, ys[i, :dof], ys[i, dof:])
    done = np.all(np.isfinite(ys), axis=1)
    t = grid[done]
    q, qd = ys[done, :dof], ys[done, dof:]

    def states(times):
        """The simulated motion's q, qd, qdd at ``times`` within the pieces simulated."""
        times = np.asarray(times, float)
        k = np.clip(np.searchsorted([p[1] for p in dense], times), 0, len(dense) - 1)
        y = np.array([dense[i][2](ti) for i, ti in zip(k, times, strict=True)])
        qs, qds = y[:, :dof], y[:, dof:]
        qdds = np.array([fd(qs[i], qds[i], command(dense[k[i]][3], times[i] - dense[k[i]][0],
                                                   qs[i], qds[i])) for i in range(times.size)])
        return qs, qds, qdds

    return {"ok": ok, "message": msg, "t": t, "q": q, "qd": qd,
            "q_desired": traj.evaluate(t, 0), "qd_desired": traj.evaluate(t, 1),
            "tau": tau_cmd[done], "reached": bool(ok and t[-1] == T), "states": states,
            "simulated_to": dense[-1][1] if dense else 0.0}


def _outcome(plan: Plan, sim: dict, kp, kd, gains, m_plan, m_true, e) -> TrackingResult:
    names = list(plan.joint_names)
    err = sim["q"] - sim["q_desired"]
    use = _use(sim["tau"], plan.limits.actuator())
    i, j = np.unravel_index(np.argmax(np.abs(err)), err.shape)
    pi, pj = np.unravel_index(np.argmax(use), use.shape)
    at_limit = use >= 1.0 - 1e-12
    sat = np.any(at_limit, axis=1)
    counts = at_limit.sum(axis=0)
    final = (float(np.max(np.abs(np.concatenate([err[-1], sim["qd"][-1]
                                                 - sim["qd_desired"][-1]]))))
             if sim["reached"] else float("inf"))
    msg = (f"payload {m_true:.6g} kg for a plan of {m_plan:.6g} kg ({100 * e:+.3g} %): "
           f"max tracking error {float(np.abs(err[i, j])):.3g} rad ({names[j]}, t = "
           f"{sim['t'][i]:.4g} s), peak torque use {float(use[pi, pj]):.3g} ({names[pj]})"
           if sim["ok"] else sim["message"])
    return TrackingResult(
        success=bool(sim["ok"]), message=msg,
        max_tracking_error=float(np.abs(err[i, j])), max_tracking_error_joint=names[j],
        max_tracking_error_time=float(sim["t"][i]),
        peak_torque_use=float(use[pi, pj]), peak_torque_joint=names[pj],
        saturated_fraction=float(np.mean(sat)), final_state_error=final,
        saturated_joint=names[int(np.argmax(counts))] if counts.max() > 0 else None,
        mass_planned_kg=float(m_plan), mass_true_kg=float(m_true), mass_error=float(e),
        kp=np.asarray(kp), kd=np.asarray(kd), gains=gains, t=sim["t"], q=sim["q"],
        q_desired=sim["q_desired"], qd=sim["qd"], qd_desired=sim["qd_desired"], error=err,
        tau_command=sim["tau"], torque_use=use, joint_names=names,
        robot=plan.robot.name, task=plan.task.name, states=sim["states"],
        simulated_to=float(sim["simulated_to"]))


def robustness(result, mass_error: float = ROBUSTNESS_MASS_ERROR,
               samples: int = ROBUSTNESS_SAMPLES, bandwidth_hz: float = DEFAULT_BANDWIDTH_HZ,
               rtol: float = ROBUSTNESS_TOL, atol: float = ROBUSTNESS_TOL,
               clearance: bool = True) -> list[dict] | None:
    """How far a plan drifts when the payload is not the planned one: :func:`track` with the
    default gains, a little lighter and a little heavier.

    A plan for one mass ``m`` is simulated carrying ``(1 - mass_error) m`` and
    ``(1 + mass_error) m``, its feed-forward the torques planned for ``m``. A plan certified
    for a payload interval ``[lo, hi]`` carries its midpoint: it is simulated at ``lo`` and
    at ``hi`` (the masses it promises to carry) with the midpoint's feed-forward, and
    ``mass_error`` is not used. A time-optimal plan rides its torque limits, so a heavier
    payload saturates the actuators and the error grows fast; an error at ``+mass_error``
    beyond :data:`ROBUSTNESS_LIMIT_RAD` says so.

    Parameters
    ----------
    result : TrajectoryResult, SavedResult or dict
        A verified plan (:func:`strongarm.files.plans.plan_of`).
    mass_error : float
        Fraction of the planned mass on each side (0.05: -5 % and +5 %), in (0, 1].
    samples : int
        Evenly spaced samples over [0, T] where errors and saturation are measured (the
        knots are added); fewer than :func:`track`'s default, since this runs after every
        solve.
    bandwidth_hz : float
        Natural frequency of the default gains (Hz; :func:`default_gains`).
    rtol, atol : float
        Tolerances of the integration (DOP853).
    clearance : bool
        Where the plan has a scene, also certify the clearance of each tracked (simulated)
        motion (:func:`strongarm.certify.tracked.tracked_clearance`).

    Returns
    -------
    list of dict or None
        None for a plan without payload (nothing to get wrong). Else one entry per
        simulated mass, lighter first: ``mass_error`` (fraction of the feed-forward
        mass), ``mass_kg`` (simulated), ``feed_forward_mass_kg``, ``end`` (``"lower"``
        or ``"upper"`` for an interval's ends, else None), ``max_tracking_error_rad``,
        ``max_tracking_error_joint``, ``saturated_fraction`` (of the samples, some
        joint's command at its limit), ``saturated_joint`` (the joint saturated at the
        most samples, or None), ``peak_torque_use`` (fraction of the actuator's limit),
        ``samples``, ``bandwidth_hz`` (Hz), ``success`` (the simulation reached T) and
        ``message``; in a scene (and ``clearance``), ``clearance_m`` (certified lower bound
        over the tracked motion, m), ``clearance_sampled_min_m`` (the smallest exact
        distance at a sample; negative: it collides), ``clearance_pair``,
        ``clearance_time_s`` (that sample's) and ``clearance_margin_m`` (the scene's).

    Raises
    ------
    ValueError
        For a plan that did not pass verification, or a ``mass_error`` outside (0, 1].

    See Also
    --------
    track : one simulation, with its time histories and your own gains.
    """
    e = float(mass_error)
    if not (math.isfinite(e) and 0 < e <= 1):
        raise ValueError(f"mass_error must be a fraction in (0, 1], got {mass_error!r}")
    plan = plan_of(result)
    if clearance and plan.scene is None and isinstance(getattr(result, "data", result), dict):
        from dataclasses import replace

        from ..files.results import scene_of

        plan = replace(plan, scene=scene_of(getattr(result, "data", result), plan.where))
    m = plan.payload_kg
    if m == 0:
        return None
    if plan.payload_range is not None:
        cases = [(end, mass / m - 1.0) for end, mass in zip(("lower", "upper"),
                                                              plan.payload_range, strict=True)]
    else:
        cases = [(None, -e), (None, e)]
    out = []
    for end, err in cases:
        tr = _track(plan, err, None, None, bandwidth_hz, samples, rtol, atol)
        out.append({"mass_error": float(err), "mass_kg": tr.mass_true_kg,
                    "feed_forward_mass_kg": float(m), "end": end,
                    "max_tracking_error_rad": tr.max_tracking_error,
                    "max_tracking_error_joint": tr.max_tracking_error_joint,
                    "saturated_fraction": tr.saturated_fraction,
                    "saturated_joint": tr.saturated_joint,
                    "peak_torque_use": tr.peak_torque_use, "samples": int(tr.t.size),
                    "bandwidth_hz": float(bandwidth_hz), "success": bool(tr.success),
                    "message": str(tr.message)}
                   | (clearance_entry(tracked_clearance(plan, tr)) if clearance else {}))
    return out


def fragility(rob: list[dict]) -> tuple[bool, str]:
    """Whether the tracking check's entries (:func:`robustness`) say the plan is fragile
    (:data:`FRAGILE_CRITERION`), and why in words (the worst case; "" when not).

    Parameters
    ----------
    rob : list of dict
        :func:`robustness`'s entries (or the document's).

    Returns
    -------
    fragile : bool
    reason : str
    """
    reasons = []
    for r in rob:
        pct = f"{100 * r['mass_error']:+.3g} %"
        who = (f"the interval's {r['end']} end ({r['mass_kg']:.4g} kg, {pct})" if r.get("end")
               else f"{pct} mass")
        err, frac = r.get("max_tracking_error_rad"), r.get("saturated_fraction") or 0.0
        if not r.get("success"):
            reasons.append((3.0, f"{who}: the tracking simulation fails"))
        elif frac > 0:
            joint = r.get("saturated_joint")
            most = f" ({joint} most)" if joint else ""
            off = r.get("max_tracking_error_joint")
            reasons.append((2.0 + frac, f"{who} saturates on {100 * frac:.3g} % of the "
                                        f"samples{most}, {err:.3g} rad off the plan"
                                        + (f" ({off})" if off else "")))
        elif (r.get("clearance_sampled_min_m") is not None
              and r["clearance_sampled_min_m"] < 0):
            reasons.append((1.5, f"{who}: the tracked motion collides ("
                                 f"{' / '.join(r.get('clearance_pair') or ())} at t = "
                                 f"{r.get('clearance_time_s', 0.0):.4g} s)"))
        elif err is not None and err > ROBUSTNESS_LIMIT_RAD:
            reasons.append((1.0, f"{who} puts the plan {err:.3g} rad off its path (more "
                                 f"than {ROBUSTNESS_LIMIT_RAD:g} rad)"))
    if not reasons:
        return False, ""
    return True, max(reasons, key=lambda x: x[0])[1]
