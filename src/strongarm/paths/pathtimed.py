"""A certified plan straight from a collision-free path: timed, fitted, slowed, certified.

The first answer of a request in clutter (:func:`strongarm.planning.planner.solve`) needs no
optimisation: the collision-free path (:func:`strongarm.paths.path.plan_path`) is timed
along itself under the velocity, acceleration and torque limits *with the payload*
(TOPP-RA's joint-torque constraint through the robot's inverse dynamics,
:func:`~strongarm.paths.timing.time_path`), the spline of ``n`` equal pieces that follows that
timing best is fitted (:func:`~strongarm.model.spline.fit_spline`), and the fit is then slowed
down uniformly by the least factor that brings it within every limit:

* slowing by ``a`` (q(t) -> q(t / a), at rest at both ends) keeps the geometric path -- so its
  certified clearance and the position limits do not change -- and divides the velocities by
  ``a``, the accelerations by ``a^2``, the jerks by ``a^3`` and the dynamic part of the torques
  by ``a^2``: tau = (tau_1 - g) / a^2 + g, with tau_1 the torques at a = 1 and g the gravity
  torques. The least ``a`` is therefore known in closed form on the dense grid (a
  torque-speed line by bisection), wherever the path can be held at rest (|g| within the
  torque limits all along it; where it cannot, no slowing helps: the swing the NLP finds is
  needed, or another path).
* a torque-rate limit: the rate is ``(r - gdot) / a^3 + gdot / a`` (``r`` the rate at a = 1,
  ``gdot`` the gravity torque's along the path), bounded on the grid by a search in ``1/a``;
* the slowed spline is then certified like every plan (:func:`strongarm.certify.verification.
  verify`: limits between samples, clearance on the exact meshes, the planned torques against
  Pinocchio, the forward simulation), and where the check finds a limit still exceeded
  between grid points the factor grows by that excess and the check runs again.

Where the fit leaves the path's clearance (few pieces cut corners near obstacles), twice the
pieces are fitted (:data:`LADDER`). The returned :class:`PathTimedPlan` says which n
certified, what T each reached and why the others did not.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import _deadline
from .._deadline import Deadline
from ..certify.clearance import check_clearance
from ..certify.verification import (
    Tolerances,
    VerificationReport,
    check_trajectory_limits,
    verify_trajectory,
)
from ..model.spline import SplineTrajectory, fit_spline

LADDER = (16, 32, 64)  # pieces per joint tried for the fit, in order
SAFETY = 1e-3  # relative: the factor's margin over the dense grid's requirement
RETRIES = 4  # re-certifications with a larger factor when a limit is exceeded between samples


@dataclass
class PathTimedPlan:
    """What :func:`path_timed` did (s, rad).

    Attributes
    ----------
    trajectory : SplineTrajectory or None
        The certified plan (None if none certified).
    report : VerificationReport or None
        Its certificate (or the last failed one).
    n_splines : int
        Pieces per joint of ``trajectory`` (0 if none).
    duration : float
        Its T (s; nan if none).
    timed_duration : float
        T of the TOPP-RA timing along the path (s).
    slow_down : float
        The factor on the fit's T (>= 1 where the fit needed slowing).
    attempts : list of dict
        Per spline count tried: ``n``, ``outcome`` and ``why``.
    time_s : float
        Wall time (s).
    """

    trajectory: SplineTrajectory | None
    report: VerificationReport | None
    n_splines: int
    duration: float
    timed_duration: float
    slow_down: float
    attempts: list = field(default_factory=list)
    time_s: float = 0.0

    @property
    def certified(self) -> bool:
        """A certified plan was found."""
        return self.trajectory is not None and self.report is not None and self.report.passed

    def summary(self) -> str:
        """One line for the output."""
        if self.certified:
            return (f"path-timed plan: T = {self.duration:.4g} s on {self.n_splines} splines "
                    f"(TOPP-RA {self.timed_duration:.4g} s along the path, fit slowed "
                    f"x{self.slow_down:.4g}), certified in {self.time_s:.2f} s")
        why = "; ".join(f"n = {a['n']}: {a['why']}" for a in self.attempts) or "not tried"
        return f"no path-timed plan ({why})"


def slow_down_factor(robot, limits, traj: SplineTrajectory, t: np.ndarray
                     ) -> tuple[float, str]:
    """The least factor ``a >= 1`` on T that brings the spline within its velocity,
    acceleration, jerk, torque and torque-speed limits at times ``t`` (see the module
    docstring), and "" -- or ``(inf, why)`` where the path cannot be held at rest."""
    q, qd, qdd = traj.states(t)
    tau = robot.inverse_dynamics(q, qd, qdd)
    g = robot.inverse_dynamics(q, np.zeros_like(qd), np.zeros_like(qdd))
    D = tau - g
    lo, hi = limits.torque_lower, limits.torque_upper
    bad = (g < lo - 1e-12) | (g > hi + 1e-12)
    if bad.any():
        k, j = np.argwhere(bad)[0]
        need = g[k, j] / (hi[j] if g[k, j] > 0 else lo[j])
        return math.inf, (f"the path cannot be held at rest: {robot.joint_names[j]} needs "
                          f"{need:.3g}x its torque limit against gravity at t = {t[k]:.3g} s "
                          "of the fit")
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(D > 0, (hi - g) / D, np.where(D < 0, (lo - g) / D, np.inf))
    u2 = float(np.min(room)) if room.size else math.inf  # u = 1 / a: tau = D u^2 + g
    u = math.sqrt(u2) if u2 > 0 else 0.0
    if limits.has_velocity:
        v = np.max(np.abs(qd) / limits.max_velocity)
        u = min(u, 1.0 / v) if v > 0 else u
    if limits.has_acceleration:
        acc = np.max(np.abs(qdd) / limits.max_acceleration)
        u = min(u, 1.0 / math.sqrt(acc)) if acc > 0 else u
    if limits.has_jerk:
        jerk = max(float(np.max(np.abs(jk) / limits.max_jerk[j]))
                   for j, jk in enumerate(traj.segment_jerk()))
        u = min(u, jerk ** (-1.0 / 3.0)) if jerk > 0 else u
    if limits.has_torque_rate:
        u = min(u, _torque_rate_factor(robot, limits, traj, t, q, qd, qdd, u))
    if limits.has_torque_speed:  # |tau + k qd| <= stall: by bisection on u
        st, w0 = limits.stall_torque, limits.no_load_speed
        fin = np.isfinite(st)
        k = np.where(fin, st / np.where(fin, w0, 1.0), 0.0)

        def ok(x: float) -> bool:
            val = np.abs(D * x * x + g + k * qd * x)
            return bool(np.all(val[:, fin] <= st[fin]))

        if not np.all(np.abs(g[:, fin]) <= st[fin]):
            return math.inf, "the path cannot be held at rest within the torque-speed lines"
        if not ok(min(u, 1.0)):
            a, b = 0.0, min(u, 1.0)
            for _ in range(60):
                m = 0.5 * (a + b)
                a, b = (m, b) if ok(m) else (a, m)
            u = a
    if not u > 0:
        return math.inf, "no slowing brings the fit within its limits"
    return max(1.0, 1.0 / u), ""


def _torque_rate_factor(robot, limits, traj: SplineTrajectory, t, q, qd, qdd,
                        u_max: float) -> float:
    """The largest ``u = 1/a <= u_max`` at which the slowed spline's torque rate is within
    its limits at times ``t``: slowed by ``a``, ``d tau/dt = (r - gdot) u^3 + gdot u`` with
    ``r`` the rate at a = 1 and ``gdot`` the gravity torque's rate (the gravity torque
    follows the path, not the speed). Not monotone in ``u``: the largest grid value of ``u``
    that holds, then bisection towards the next one above."""
    from ..nlp.constraints.torque_rate import torque_rate

    jerk = traj.evaluate(t, 3)
    (r,) = torque_rate(lambda a, b, c: (robot.inverse_dynamics(a, b, c),), q, qd, qdd, jerk)
    zero = np.zeros_like(qd)
    (gdot,) = torque_rate(lambda a, b, c: (robot.inverse_dynamics(a, zero, zero),), q, qd,
                          qdd, jerk)
    rate = limits.max_torque_rate
    fin = np.isfinite(rate)
    A, B = (r - gdot)[:, fin], gdot[:, fin]

    def ok(x: float) -> bool:
        return bool(np.all(np.abs(A * x**3 + B * x) <= rate[fin]))

    if ok(u_max):
        return u_max
    grid = np.linspace(u_max, 0.0, 401)[1:]
    k = next(i for i, x in enumerate(grid) if ok(x) or i == grid.size - 1)
    lo, hi = grid[k], (grid[k - 1] if k else u_max)
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def slowed(traj: SplineTrajectory, factor: float) -> SplineTrajectory:
    """``traj`` slowed uniformly: the same knots over ``factor`` times its T (exact for a
    motion at rest at both ends)."""
    return SplineTrajectory(traj.start_position, traj.start_velocity, traj.end_position,
                            traj.end_velocity, traj.knots, traj.duration * factor)


def path_timed(robot, task, limits, scene, path, *, tolerances: Tolerances | None = None,
               ladder: tuple[int, ...] = LADDER, max_duration: float = math.inf,
               timed=None, deadline: Deadline | None = None) -> PathTimedPlan:
    """A certified plan from a collision-free path (see the module docstring).

    Parameters
    ----------
    robot : RobotModel
        The arm, its payload included.
    task : Task
        Start and end at rest (rad).
    limits : Limits
    scene : Scene
    path : JointPath or ndarray (K, dof)
        The collision-free path (:func:`~strongarm.paths.path.plan_path`).
    tolerances : Tolerances, optional
    ladder : tuple of int
        Pieces per joint to fit, in order.
    max_duration : float
        Longest T accepted (s).
    timed : TimedPath, optional
        The path's timing, if already computed.
    deadline : Deadline, optional
        After it no further spline count is tried (None: the ambient one of
        :mod:`strongarm._deadline`, if any).

    Returns
    -------
    PathTimedPlan
    """
    from .timing import time_joint_path

    t0 = time.perf_counter()
    tol = tolerances or Tolerances()
    if np.any(task.start_velocity != 0) or np.any(task.end_velocity != 0) or any(
            a is not None and np.any(np.asarray(a) != 0)
            for a in (task.start_acceleration, task.end_acceleration)):
        return PathTimedPlan(None, None, 0, math.nan, math.nan, math.nan,
                             [{"n": 0, "outcome": "skipped",
                               "why": "the task does not start and end at rest"}],
                             time.perf_counter() - t0)
    if timed is None:  # the spline through the waypoints kept clear of the scene
        timed = time_joint_path(robot, path, limits, torque=True,
                          scene=None if hasattr(path, "_checker") else scene)
    attempts: list[dict] = []
    report = None
    for n in ladder:
        if _deadline.current().earlier(deadline).expired():
            attempts.append({"n": n, "outcome": "time limit",
                             "why": "the request's time limit ran out first"})
            break
        fit = fit_spline(task, timed.t, timed.q, n, timed.qd)
        # the fit's clearance first (slowing keeps it): cheap, and it stops at a collision
        cc = check_clearance(robot, scene, fit, quick=True)
        if not cc.passed:
            attempts.append({"n": n, "outcome": "not clear", "why": cc.reason})
            continue
        grid = _grid(fit, tol, limits.continuous_acceleration)
        factor, why = slow_down_factor(robot, limits, fit, grid)
        if not math.isfinite(factor):
            attempts.append({"n": n, "outcome": "not held", "why": why})
            continue
        factor *= 1.0 + SAFETY
        if fit.duration * factor > max_duration:
            attempts.append({"n": n, "outcome": "too slow",
                             "why": f"T = {fit.duration * factor:.4g} s exceeds the longest "
                                    f"allowed, {max_duration:g} s"})
            continue
        for _ in range(RETRIES):
            traj = slowed(fit, factor)
            lc = check_trajectory_limits(robot, limits, traj, tol)
            excess = max((v for k, v in lc.by_kind.items() if k != "position"), default=-1.0)
            if excess > tol.limit_rel:  # between grid points: a little slower
                factor *= 1.0 + 2.0 * excess + SAFETY
                continue
            break
        report = verify_trajectory(robot, task, limits, traj, tolerances=tol, scene=scene,
                                   open_loop=False)
        if report.passed:
            attempts.append({"n": n, "outcome": "certified", "why": ""})
            return PathTimedPlan(traj, report, n, traj.duration, timed.duration,
                                 traj.duration / fit.duration, attempts,
                                 time.perf_counter() - t0)
        attempts.append({"n": n, "outcome": "not certified", "why": "; ".join(report.reasons)})
    return PathTimedPlan(None, report, 0, math.nan, timed.duration, math.nan, attempts,
                         time.perf_counter() - t0)


def _grid(traj: SplineTrajectory, tol: Tolerances, knot_sides: bool = False) -> np.ndarray:
    from ..certify.verification import trajectory_times

    return trajectory_times(traj, tol.dense_factor, knot_sides=knot_sides)
