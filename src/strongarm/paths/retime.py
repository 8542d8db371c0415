"""How much slower a spline must run, sample by sample, and a local retiming that uses it.

TOPP-RA (:mod:`strongarm.paths.timing`) times a path under velocity, acceleration and torque
limits, but its acceleration switches at once between bounds; the spline of ``n`` pieces
fitted to it (:func:`~strongarm.model.spline.fit_spline`) rounds those corners and overshoots
them, and knows nothing of jerk or torque rate. Slowing the whole fit by the worst sample's
factor (:func:`slow_down_factor`) then costs T everywhere for an excess in a few places (on
MotionBenchMaker's Panda problems with libfranka's limits: 1.29-1.34x).

:func:`needed_slowdown` gives, per sample time, the least factor ``a >= 1`` by which the
*whole* fit would have to be slowed for that sample to be within every limit (the same
closed forms as the uniform slow-down: velocity ``1/a``, acceleration ``1/a^2``, jerk
``1/a^3``, the dynamic torque ``1/a^2`` over gravity, the torque rate
``(r - gdot)/a^3 + gdot/a``, the torque-speed line by search). :func:`retime_locally`
stretches the samples' time locally by that factor, smoothed over a window, and fits again,
a few rounds: the fit's time is spent where the limits bind. The uniform slow-down of what
is left, and the certificate, follow as before (:func:`strongarm.paths.pathtimed.path_timed`).
"""

from __future__ import annotations

import math

import numpy as np

from ..model.spline import SplineTrajectory, fit_spline

ROUNDS = 4  # local retiming rounds (each: a fit, its per-sample factors)
WINDOW = 0.04  # of T: the stretch of a sample reaches this far either side (corners' width)
SCAN = 16  # grid steps of the search in u = 1/a for the non-monotone kinds, then bisection


def _first_violation(ok, u_hi: np.ndarray) -> np.ndarray:
    """Per sample, the largest ``u`` in ``(0, u_hi]`` with every ``u'`` below it feasible
    (``ok(x, rows) -> bool`` per sample of ``rows`` at (len(rows),) values ``x``): a scan
    upward from 0 in :data:`SCAN` steps, all at once, then bisection in the first
    infeasible step of the samples that have one."""
    u = np.asarray(u_hi, float)
    rows = np.arange(u.size)
    steps = np.arange(1, SCAN + 1) / SCAN
    good = ok((u[:, None] * steps).ravel(), np.repeat(rows, SCAN)).reshape(u.size, SCAN)
    first = np.where(good.all(axis=1), SCAN, np.argmin(good, axis=1))  # first failing step
    out = u.copy()
    bad = first < SCAN
    if bad.any():
        r = rows[bad]
        lo = u[r] * first[bad] / SCAN
        hi = u[r] * (first[bad] + 1) / SCAN
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            g = ok(mid, r)
            lo, hi = np.where(g, mid, lo), np.where(g, hi, mid)
        out[r] = lo
    return out


def needed_slowdown(robot, limits, traj: SplineTrajectory, t: np.ndarray
                    ) -> tuple[np.ndarray, str]:
    """Per time of ``t``, the least factor ``a >= 1`` on the whole spline's T that would
    bring that sample within its velocity, acceleration, jerk, torque, torque-rate and
    torque-speed limits (see the module notes), and "" -- or an ``inf`` sample and why
    where the path cannot be held at rest there.

    Parameters
    ----------
    robot : RobotModel
    limits : Limits
    traj : SplineTrajectory
        At rest at both ends.
    t : ndarray (K,)
        Times (s).

    Returns
    -------
    ndarray (K,), str
    """
    q, qd, qdd = traj.states(t)
    tau = robot.inverse_dynamics(q, qd, qdd)
    zero = np.zeros_like(qd)
    g = robot.inverse_dynamics(q, zero, zero)
    D = tau - g
    lo, hi = limits.torque_lower, limits.torque_upper
    bad = (g < lo - 1e-12) | (g > hi + 1e-12)
    if bad.any():
        k, j = np.argwhere(bad)[0]
        need = g[k, j] / (hi[j] if g[k, j] > 0 else lo[j])
        return np.full(t.size, math.inf), (
            f"the path cannot be held at rest: {robot.joint_names[j]} needs {need:.3g}x its "
            f"torque limit against gravity at t = {t[k]:.3g} s of the fit")
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(D > 0, (hi - g) / D, np.where(D < 0, (lo - g) / D, np.inf))
        u = np.sqrt(np.clip(np.min(room, axis=1), 0.0, None))  # tau = D u^2 + g
        if limits.has_velocity:
            u = np.minimum(u, 1.0 / np.max(np.abs(qd) / limits.max_velocity, axis=1))
        if limits.has_acceleration:
            u = np.minimum(u, 1.0 / np.sqrt(np.max(np.abs(qdd) / limits.max_acceleration,
                                                   axis=1)))
        jerk = traj.evaluate(t, 3) if limits.continuous_acceleration else None
        if limits.has_jerk:
            u = np.minimum(u, np.max(np.abs(jerk) / limits.max_jerk, axis=1) ** (-1.0 / 3.0))
    u = np.minimum(u, 1.0)  # never faster than the fit
    if limits.has_torque_rate:
        u = _torque_rate_u(robot, limits, q, qd, qdd, jerk, u)
    if limits.has_torque_speed:
        st, w0 = limits.stall_torque, limits.no_load_speed
        fin = np.isfinite(st)
        if not np.all(np.abs(g[:, fin]) <= st[fin]):
            return np.full(t.size, math.inf), ("the path cannot be held at rest within the "
                                               "torque-speed lines")
        kq = (st / np.where(fin, w0, 1.0))[fin] * qd[:, fin]
        Df, gf = D[:, fin], g[:, fin]

        def ok(x: np.ndarray, r: np.ndarray) -> np.ndarray:
            x = x[:, None]
            return np.all(np.abs(Df[r] * x * x + gf[r] + kq[r] * x) <= st[fin], axis=1)

        u = _first_violation(ok, u)
    with np.errstate(divide="ignore"):
        a = np.where(u > 0, 1.0 / u, np.inf)
    if not np.all(np.isfinite(a)):
        return a, "no slowing brings the fit within its limits"
    return np.maximum(a, 1.0), ""


def _torque_rate_u(robot, limits, q, qd, qdd, jerk, u: np.ndarray) -> np.ndarray:
    """Per sample, the largest ``u <= u`` from 0 up to which the slowed torque rate
    ``(r - gdot) u^3 + gdot u`` stays within its limits (``r`` the rate at u = 1,
    ``gdot`` the gravity torque's along the path)."""
    from ..nlp.constraints.torque_rate import torque_rate

    (r,) = torque_rate(lambda a, b, c: (robot.inverse_dynamics(a, b, c),), q, qd, qdd, jerk)
    zero = np.zeros_like(qd)
    (gdot,) = torque_rate(lambda a, b, c: (robot.inverse_dynamics(a, zero, zero),), q, qd,
                          qdd, jerk)
    rate = limits.max_torque_rate
    fin = np.isfinite(rate)
    A, B = (r - gdot)[:, fin], gdot[:, fin]

    def ok(x: np.ndarray, r: np.ndarray) -> np.ndarray:
        x = x[:, None]
        return np.all(np.abs(A[r] * x**3 + B[r] * x) <= rate[fin], axis=1)

    return _first_violation(ok, u)


def slow_down_factor(robot, limits, traj: SplineTrajectory, t: np.ndarray
                     ) -> tuple[float, str]:
    """The least factor ``a >= 1`` on T that brings the whole spline within its limits at
    times ``t`` (the worst sample's :func:`needed_slowdown`), and "" -- or ``(inf, why)``.

    Parameters
    ----------
    robot : RobotModel
    limits : Limits
    traj : SplineTrajectory
    t : ndarray (K,)
        Times (s).
    """
    a, why = needed_slowdown(robot, limits, traj, t)
    if why:
        return math.inf, why
    return float(np.max(a)) if a.size else 1.0, ""


def retime_locally(robot, task, limits, timed, n: int, grid_of, rounds: int = ROUNDS
                   ) -> tuple[SplineTrajectory, list[float]]:
    """The spline of ``n`` pieces fitted to ``timed`` (a :class:`TimedPath`) after its time
    has been stretched, locally, where the fit needs it: each round fits, measures
    :func:`needed_slowdown` on ``grid_of(fit)``, takes each sample time's largest need
    within :data:`WINDOW` of T either side, and stretches the samples' intervals by it
    (velocities divided by it). Stops when the fit needs no slowing, or after ``rounds``.

    Parameters
    ----------
    robot, task, limits
        The arm (payload included), the task (at rest at both ends), the limits.
    timed : TimedPath
        TOPP-RA's timing along the path.
    n : int
        Pieces per joint.
    grid_of : callable
        ``fit -> times`` (s) of the dense check.
    rounds : int
        Rounds at most (0: the plain fit).

    Returns
    -------
    SplineTrajectory, bool
        The fit that needs the least T once slowed uniformly, and whether it is a retimed
        one (False: the plain fit did best, or no round ran).
    """
    t, q, qd = np.asarray(timed.t, float), np.asarray(timed.q, float), np.asarray(timed.qd,
                                                                                    float)
    plain = fit = fit_spline(task, t, q, n, qd)
    best = (math.inf, fit)  # (T once uniformly slowed, the fit): a round may make it worse
    for k in range(rounds + 1):
        grid = grid_of(fit)
        a, why = needed_slowdown(robot, limits, fit, grid)
        if why:
            break
        if fit.duration * a.max() < best[0]:
            best = (fit.duration * float(a.max()), fit)
        if a.max() <= 1.0 + 1e-3 or k == rounds:
            break
        # the need at each sample: the largest within the window around its time
        w = WINDOW * fit.duration
        lo = np.minimum(np.searchsorted(grid, t - w), grid.size - 1)
        hi = np.maximum(np.searchsorted(grid, t + w, side="right"), lo + 1)
        need = np.array([a[i:k].max() for i, k in zip(lo, hi, strict=True)])
        dt = np.diff(t) * 0.5 * (need[1:] + need[:-1])
        t = np.concatenate([[0.0], np.cumsum(dt)])
        qd = qd / need[:, None]
        fit = fit_spline(task, t, q, n, qd)
    return best[1], best[1] is not plain
