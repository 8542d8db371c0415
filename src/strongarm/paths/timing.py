"""A joint path timed under the limits: a natural cubic spline through the waypoints kept
clear of the scene (rebuilt nearer the certified polyline where it strays), parametrised
by TOPP-RA under the velocity, acceleration and torque limits (:func:`time_joint_path`)."""

from __future__ import annotations

import math
import time

import numpy as np

from .. import _deadline, defaults
from .._deadline import Deadline, expired
from .._interrupt import interruptible
from .checker import Checker
from .types import SPLINE_STEP, TimedPath, densify

DEFAULT_VELOCITY = (2.0, 1.0)  # rad/s, m/s (revolute, prismatic) where limits give none


DEFAULT_ACCELERATION = (10.0, 5.0)  # rad/s^2, m/s^2


LIMIT_SHARE = 0.98  # TOPP-RA enforces limits at grid points only: aim a little below


SPLINE_ROUNDS = 4  # then the polyline itself, at rest at each waypoint


# ---------------------------------------------------------------------- timing
def _defaults(robot, value, kind: str) -> tuple[np.ndarray, bool]:
    """Finite per-joint limits, defaults where ``value`` has none; whether any was
    defaulted."""
    from ..model.scene.kinematics import joint_axes

    rev, pri = DEFAULT_VELOCITY if kind == "velocity" else DEFAULT_ACCELERATION
    kinds = [k for k, _ in joint_axes(robot.pinocchio_model())]
    base = np.array([pri if k == "P" else rev for k in kinds], float)
    v = np.full(robot.dof, np.inf) if value is None else np.asarray(value, float)
    free = ~np.isfinite(v)
    return np.where(free, base, v), bool(free.any())


def _toppra():
    """toppra, imported without matplotlib.pyplot: two of its modules import pyplot at
    module level for plotting helpers strongarm never calls (0.4 s of a cold request).
    While toppra loads, ``matplotlib.pyplot`` is a stand-in that imports the real module on
    first use; it is gone from ``sys.modules`` afterwards, so ``import matplotlib.pyplot``
    elsewhere gets the real one."""
    import importlib
    import sys
    import types

    if "toppra" in sys.modules or "matplotlib.pyplot" in sys.modules:
        import toppra

        return toppra

    class _LazyPyplot(types.ModuleType):
        def __getattr__(self, name):
            return getattr(importlib.import_module("matplotlib.pyplot"), name)

    sys.modules["matplotlib.pyplot"] = _LazyPyplot("matplotlib.pyplot")
    try:
        import toppra
        import toppra.algorithm  # noqa: F401 - the other module that imports pyplot
    finally:
        if isinstance(sys.modules.get("matplotlib.pyplot"), _LazyPyplot):
            del sys.modules["matplotlib.pyplot"]
    return toppra


def _spline(W: np.ndarray):
    toppra = _toppra()

    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
    return toppra.SplineInterpolator(s, W, bc_type="natural" if len(W) > 2 else "not-a-knot")


@interruptible
def time_path(request, *, path, margin: float | None = None, torque: bool = True,
              samples: int = defaults.SAMPLES, time_limit: float | None = None) -> TimedPath:
    """Time a path for a request with TOP-RA under its limits (the velocity, acceleration
    and, with ``torque``, torque limits), at rest at both ends.

    Parameters
    ----------
    request : Request
        The arm, its limits and the scene the spline is checked in (None: the one
        ``path`` was planned in).
    path : JointPath or ndarray (K, dof)
        Waypoints (e.g. :func:`plan_path` of the request).
    margin, torque, samples, time_limit
        As for :func:`time_joint_path`.

    Returns
    -------
    TimedPath
    """
    return time_joint_path(request.robot, path, request.limits, scene=request.scene,
                           margin=margin, torque=torque, samples=samples,
                           time_limit=time_limit)


@interruptible
def time_joint_path(robot, path, limits=None, *, scene=None, margin: float | None = None,
                    torque: bool = True, samples: int = 201,
                    time_limit: float | None = None) -> TimedPath:
    """Time a path with TOP-RA: a trajectory at rest at both ends that respects the
    velocity, acceleration and (with ``torque``) torque limits; :func:`time_path` of a
    request.

    Long because TOP-RA's constraints are built here around one closure of the robot's
    inverse dynamics and the limits, which the rounds that keep the spline clear reuse.

    The geometric path is a natural cubic spline through the waypoints, parametrised by
    joint-space chord length. Where it strays into an obstacle (its chords
    :data:`SPLINE_STEP` rad long are certified at the path's margin) or out of the
    position limits, points of the certified polyline near there join the waypoints and
    the spline is rebuilt, so that it follows the polyline more closely
    (:data:`SPLINE_ROUNDS` times at most); if it still strays, the polyline itself is
    timed, at rest at each waypoint.

    Parameters
    ----------
    robot : RobotModel
    path : JointPath or ndarray (K, dof)
        Waypoints.
    limits : Limits, optional
        Default the robot's (``robot.default_limits()``). Joints without a velocity
        limit get 2 rad/s (1 m/s prismatic), without an acceleration limit 10 rad/s^2
        (5 m/s^2): a seed needs finite ones, and the NLP re-optimises it. The torque
        limits are imposed through Pinocchio's inverse dynamics (``rnea`` on
        ``robot.pinocchio_model()``, payload included); a torque-speed line is not.
    scene : Scene, optional
        For the collision check of the spline; default the one ``path`` was planned in
        (a plain array of waypoints is not checked without it).
    margin : float, optional
        Default the path's (or the scene's).
    torque : bool
        Impose the torque limits (falls back to velocity and acceleration alone, with a
        note, when TOP-RA finds no parametrisation with them).
    samples : int
        Samples of the result (>= 2), evenly spaced in time (per straight piece, about
        as many in all, when the polyline is timed instead of the spline).
    time_limit : float, optional
        Seconds the spline's following of the polyline may take (> 0; default none but the
        request's, :mod:`strongarm._deadline`): when they run out, the certified polyline
        is timed instead, at rest at each waypoint, and a note says so.

    Returns
    -------
    TimedPath

    Raises
    ------
    ValueError
        If the path has zero length or TOP-RA finds no parametrisation.
    """
    toppra = _toppra()
    algo, constraint = toppra.algorithm, toppra.constraint

    t_start = time.perf_counter()
    W = np.atleast_2d(np.asarray(getattr(path, "waypoints", path), float))
    if W.ndim != 2 or W.shape[1] != robot.dof or len(W) < 2:
        raise ValueError(f"path must have at least 2 waypoints of {robot.dof} values")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(W, axis=0), axis=1) > 1e-12])
    W = W[keep]
    if len(W) < 2:
        raise ValueError("the path has zero length: start and goal are the same posture")
    if not (isinstance(samples, int) and samples >= 2):
        raise ValueError(f"samples must be an integer >= 2, got {samples!r}")
    if time_limit is not None and not (isinstance(time_limit, int | float)
                                       and math.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time_limit must be a finite number > 0, got {time_limit!r}")
    deadline = None if time_limit is None else Deadline.after(time_limit)
    if limits is None:
        limits = robot.default_limits()
    notes = []
    vmax, dv = _defaults(robot, limits.max_velocity, "velocity")
    amax, da = _defaults(robot, limits.max_acceleration, "acceleration")
    if dv or da:
        notes.append("defaults for joints without limits: "
                     + ", ".join(w for w, d in (("velocity 2 rad/s (1 m/s)", dv),
                                                ("acceleration 10 rad/s^2 (5 m/s^2)", da))
                                 if d))
    if np.any(np.isfinite(limits.stall_torque)):
        notes.append("the torque-speed line is not imposed on the seed")

    checker = getattr(path, "_checker", None)
    if scene is not None:
        checker = Checker(robot, scene, margin if margin is not None else
                           getattr(path, "margin_m", None), 0.0)
    elif checker is not None and margin is not None and margin != checker.margin:
        checker = Checker(robot, checker.geo.scene, margin, 0.0)
    with _deadline.until(deadline):
        knots, clear = _follow(checker, W, limits.position_lower, limits.position_upper)
    # the rounds stop at the deadline (or, a little past it, at their last one)
    stopped = clear is False and _deadline.current().earlier(deadline).expired()
    pieces = [knots]
    if clear is False:  # the polyline itself, at rest at every waypoint
        notes.append(("the time limit ran out before the spline through the waypoints was "
                      "certified clear (and within the position limits)" if stopped else
                      "the spline through the waypoints would not stay clear (or within the "
                      "position limits)")
                     + ": timed along the certified polyline, at rest at each waypoint")
        pieces, knots = [W[k:k + 2] for k in range(len(W) - 1)], W
        clear = None if checker is None else True

    model = robot.pinocchio_model()
    data = model.createData()

    def inv_dyn(q, qd, qdd):
        import pinocchio as pin

        return pin.rnea(model, data, q, qd, qdd)

    base = [constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax]) * LIMIT_SHARE),
            constraint.JointAccelerationConstraint(np.column_stack([-amax, amax])
                                                   * LIMIT_SHARE)]
    tau = [constraint.JointTorqueConstraint(
        inv_dyn, np.column_stack([limits.torque_lower, limits.torque_upper]) * LIMIT_SHARE,
        np.zeros(robot.dof))] if torque else []
    trajs, used_torque = [], bool(tau)
    for P in pieces:
        spline = _spline(P)
        s_end = float(spline.path_interval[1])
        grid = np.linspace(0.0, s_end, int(min(2000, max(101, math.ceil(s_end / 0.01) + 1))))
        traj = None
        for cons in ([base + tau, base] if used_torque else [base]):
            traj = algo.TOPPRA(cons, spline, gridpoints=grid,
                               parametrizer="ParametrizeConstAccel").compute_trajectory(0, 0)
            if traj is not None:
                used_torque = len(cons) > len(base)
                break
        if traj is None:
            raise ValueError("TOP-RA found no timing of the path within the velocity and "
                             "acceleration limits")
        trajs.append(traj)
    if tau and not used_torque:
        notes.append("no timing within the torque limits along (part of) this path "
                     "(TOP-RA): velocity and acceleration limits only there")
    durations = [float(tr.path_interval[1]) for tr in trajs]
    T = sum(durations)
    t, q, qd, qdd = [], [], [], []
    offset = 0.0
    for k, (tr, d) in enumerate(zip(trajs, durations, strict=True)):
        n = max(2, round(samples * d / T)) if len(trajs) > 1 else samples
        tk = np.linspace(0.0, d, n)[(1 if k else 0):]
        t.append(tk + offset)
        q.append(tr(tk))
        qd.append(tr(tk, 1))
        qdd.append(tr(tk, 2))
        offset += d
    t, q, qd, qdd = (np.concatenate(a) for a in (t, q, qd, qdd))
    q[0], q[-1] = W[0], W[-1]
    qd[0], qd[-1] = 0.0, 0.0
    # between grid points TOP-RA's speed can exceed its limits a little: stretch time
    ratio = max(float(np.max(np.abs(qd) / vmax)),
                math.sqrt(float(np.max(np.abs(qdd) / amax))), 1.0)
    if ratio > 1.0:
        t, qd, qdd = t * ratio, qd / ratio, qdd / ratio ** 2
        T *= ratio
    return TimedPath(t, q, qd, qdd, T, vmax, amax, used_torque, knots, clear,
                     time.perf_counter() - t_start, notes)


def _follow(checker: Checker | None, W: np.ndarray, lo: np.ndarray,
            hi: np.ndarray) -> tuple[np.ndarray, bool | None]:
    """Interpolation points whose spline stays clear and within the position limits, from
    the polyline W: where the spline of the current points is not, the polyline's points
    near there join. Clear is None without a checker (and the spline within the limits);
    False when the rounds ran out, or the deadline (:mod:`strongarm._deadline`) passed."""
    dense = densify(W, 4 * SPLINE_STEP)  # candidate points on the certified polyline
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    chosen = {int(np.argmin(np.linalg.norm(dense - w, axis=1))) for w in W}
    chosen |= {0, len(dense) - 1}
    P = W
    for _ in range(SPLINE_ROUNDS + 1):
        if expired():  # the request's time is up: the certified polyline, at rest
            return P, False
        P = dense[sorted(chosen)]
        spline = _spline(P)
        s_end = float(spline.path_interval[1])
        s = np.linspace(0.0, s_end, max(2, math.ceil(s_end / SPLINE_STEP) + 1))
        Qs = spline(s)
        out = np.any((Qs < lo) | (Qs > hi), axis=1)
        bad = set(np.flatnonzero(out[:-1] | out[1:]).tolist())
        if checker is not None:  # every chord at once
            bad |= {k for k, _, _ in checker.polyline(Qs)}
        bad = sorted(bad)
        if not bad:
            return P, None if checker is None else True
        # the polyline's points about each offending place (by fraction of the way)
        for k in bad:
            j = int(np.searchsorted(along, s[k] / s_end * along[-1]))
            chosen.update(range(max(0, j - 2), min(len(dense), j + 3)))
    return P, False
