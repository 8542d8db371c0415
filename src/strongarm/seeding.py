"""Initial guesses for the spline NLP that already know the dynamics.

Random knots (the paper's §3.2.3) land in whatever basin they land in. The guesses here
start where a feasible or nearly feasible trajectory is already known:

* :func:`fit_knots` -- the knots whose splines follow a given trajectory best (least
  squares on positions and, weighted, velocities at its samples). The boundary
  conditions hold exactly whatever the fit, because they are built into the spline
  basis; only the interior knots are fitted. Used on the direct-transcription
  trajectories of :mod:`strongarm.transcription` (time-optimal and minimum-effort).
* :func:`embed` -- a solution on n pieces as a decision vector on m pieces. When every
  joint's m is a multiple of its n, the knot set of n pieces is a subset of that of m
  pieces, so the C2 cubic spline on n pieces *is* a spline on m pieces: sampling it at
  the new knots reproduces it exactly (to rounding), and a feasible n-spline trajectory
  is a feasible start for m splines. More splines then never need to do worse.
* :func:`refinement_chain` -- the numbers of splines that nest below n (n, n/p, n/p^2,
  ... for the smallest prime factor p), along which a solution is carried upwards.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .problem import TrajectoryProblem


def fit_knots(problem: TrajectoryProblem, t: np.ndarray, q: np.ndarray,
              qd: np.ndarray | None = None, duration: float | None = None,
              velocity_weight: float = 0.3, limit_scale: float = 1.0) -> np.ndarray:
    """Decision vector of ``problem`` whose splines follow the samples ``(t, q, qd)``.

    Parameters
    ----------
    problem : TrajectoryProblem
    t : ndarray (K,)
        Sample times (s), from 0 to the trajectory's T.
    q, qd : ndarray (K, dof)
        Positions (rad) and optionally velocities (rad/s) at ``t``.
    duration : float, optional
        T of the fitted splines (s); default ``t[-1]`` (the samples are stretched in
        time to fit another T).
    velocity_weight : float
        Weight of the velocity residuals (times T, so in rad like the positions).
    limit_scale : float
        The effort objective's initial limit scale (ignored by other objectives).

    Returns
    -------
    ndarray
        Knots of every joint, T (and s). The task's boundary conditions hold exactly.
    """
    t = np.asarray(t, float).ravel()
    q = np.atleast_2d(np.asarray(q, float))
    if q.shape != (t.size, problem.robot.dof):
        raise ValueError(f"q must have shape ({t.size}, {problem.robot.dof}), got {q.shape}")
    if t.size < 2 or not np.all(np.diff(t) > 0) or t[0] != 0.0:
        raise ValueError("t must start at 0 s and increase strictly")
    T_samples = float(t[-1])
    T = T_samples if duration is None else float(duration)
    s = t / T_samples
    task = problem.task
    knots = []
    for j, b in enumerate(problem.bases):
        n = b.n
        fixed = np.zeros(n + 3)  # v = [q0, z_1..z_{n-1}, qT, T qd0, T qdT]
        fixed[0], fixed[n] = task.start_position[j], task.end_position[j]
        fixed[n + 1], fixed[n + 2] = T * task.start_velocity[j], T * task.end_velocity[j]
        r0 = b.rows(s, 0)
        blocks, rhs = [r0[:, 1:n]], [q[:, j] - r0 @ fixed]
        if qd is not None and velocity_weight > 0:
            qd_j = np.asarray(qd, float)[:, j] * T_samples / T  # stretched in time
            r1 = b.rows(s, 1) * velocity_weight  # d/ds = T d/dt
            blocks.append(r1[:, 1:n])
            rhs.append(velocity_weight * T * qd_j - r1 @ fixed)
        z, *_ = np.linalg.lstsq(np.vstack(blocks), np.concatenate(rhs), rcond=None)
        knots.append(z)
    return problem.join(knots, T, limit_scale)


def embed(source: TrajectoryProblem, x: np.ndarray, target: TrajectoryProblem,
          limit_scale: float | None = None) -> np.ndarray:
    """``source``'s solution ``x`` as a decision vector of ``target`` (same task).

    The target's knots are the source trajectory's positions at the target's knot
    times; exact when every source knot is a target knot (equal-length pieces: every
    joint's target spline count a multiple of the source's, :func:`nests`), an
    interpolation otherwise. ``limit_scale`` defaults to the source's.
    """
    traj = source.trajectory(x)
    knots = []
    for j, b in enumerate(target.bases):
        times = traj.duration * b.knot_s
        knots.append(traj.evaluate(times, 0)[:, j] if times.size else np.zeros(0))
    scale = source.limit_scale_of(x) if limit_scale is None else limit_scale
    return target.join(knots, traj.duration, scale)


def nests(n_from: Sequence[int], n_to: Sequence[int]) -> bool:
    """Whether splines on ``n_from`` pieces per joint are splines on ``n_to`` pieces."""
    return all(b % a == 0 for a, b in zip(n_from, n_to, strict=True))


def refinement_chain(n: int, smallest: int = 3) -> list[int]:
    """Spline counts that nest up to ``n``, smallest first: ``[.., n/p, n]``.

    ``p`` is n's smallest prime factor at each step; the chain stops below ``smallest``
    (40 -> [5, 10, 20, 40]; 9 -> [3, 9]; 7 -> [7]).
    """
    chain = [int(n)]
    m = int(n)
    while True:
        p = next((k for k in range(2, m + 1) if m % k == 0), m)
        if m // p < smallest or p == m:
            break
        m //= p
        chain.append(m)
    return chain[::-1]
