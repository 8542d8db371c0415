"""A certified plan straight from a collision-free path: timed, fitted, slowed, certified.

The first answer of a request in clutter (:func:`strongarm.planning.planner.solve`) needs no
optimisation: the collision-free path (:func:`strongarm.paths.path.plan_path`) is timed
along itself under the velocity, acceleration and torque limits *with the payload*
(TOPP-RA's joint-torque constraint through the robot's inverse dynamics,
:func:`~strongarm.paths.timing.time_path`), the spline of ``n`` equal pieces that follows that
timing best is fitted (:func:`~strongarm.model.spline.fit_spline`) -- its time stretched
locally where the fit exceeds a limit, a few rounds (:func:`~strongarm.paths.retime.
retime_locally`) --, and the fit is then slowed down uniformly by the least factor that
brings it within every limit (:func:`~strongarm.paths.retime.slow_down_factor`):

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
from dataclasses import dataclass, field, replace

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
from .retime import ROUNDS, retime_locally, slow_down_factor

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


def slowed(traj: SplineTrajectory, factor: float) -> SplineTrajectory:
    """``traj`` slowed uniformly: the same knots over ``factor`` times its T (exact for a
    motion at rest at both ends)."""
    return SplineTrajectory(traj.start_position, traj.start_velocity, traj.end_position,
                            traj.end_velocity, traj.knots, traj.duration * factor)


def path_timed(robot, task, limits, scene, path, *, tolerances: Tolerances | None = None,
               ladder: tuple[int, ...] = LADDER, max_duration: float = math.inf,
               timed=None, deadline: Deadline | None = None,
               rounds: int = ROUNDS) -> PathTimedPlan:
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
    rounds : int
        Rounds of the local retiming before the uniform slow-down
        (:func:`~strongarm.paths.retime.retime_locally`; 0: the fit as TOPP-RA timed it).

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
    if limits.continuous_acceleration:  # from rest and to rest without a jump (a direct
        task = task.from_rest_smoothly()  # caller's task as a Request would make it)
    if timed is None:  # the spline through the waypoints kept clear of the scene
        timed = time_joint_path(robot, path, limits, torque=True,
                          scene=None if hasattr(path, "_checker") else scene)
    attempts: list[dict] = []
    report = None
    # the retiming rounds' grid a quarter of the certificate's: the final check is on the full one
    coarse = replace(tol, dense_factor=max(1, tol.dense_factor // 4))
    for n in ladder:
        if _deadline.current().earlier(deadline).expired():
            attempts.append({"n": n, "outcome": "time limit",
                             "why": "the request's time limit ran out first"})
            break
        fit, retimed = retime_locally(robot, task, limits, timed, n, lambda f: _grid(
            f, coarse, limits.continuous_acceleration), rounds=rounds)
        # the fit's clearance first (slowing keeps it): cheap, and it stops at a collision
        cc = check_clearance(robot, scene, fit, quick=True)
        if not cc.passed and retimed:  # the retimed fit strays: the plain one
            fit = fit_spline(task, timed.t, timed.q, n, timed.qd)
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
