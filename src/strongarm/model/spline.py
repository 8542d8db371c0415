"""Series of equal-length cubic splines (paper section 2.2).

One joint's trajectory over [0, T] is ``n`` cubic pieces of length T/n, continuous in
position, velocity and acceleration at the n - 1 interior knots, with the task's start
and end position and velocity. Given T, the n - 1 knot positions fix it completely,
and every quantity is *linear* in the vector

    v = [q(0), z_1, ..., z_{n-1}, q(T), T*qd(0), T*qd(T)]

once time is normalised to s = t/T in [0, 1]. :class:`SplineBasis` is that linear map,
computed once per n; the optimiser then only multiplies constant matrices.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache

import numpy as np


class SplineBasis:
    """Linear map from ``v`` to the piecewise-cubic coefficients in normalised time.

    Parameters
    ----------
    n_splines : int
        Number of cubic pieces (>= 1); there are ``n_splines - 1`` free knots.
    breaks : sequence of float, optional
        The n - 1 interior knot times, normalised (strictly increasing in (0, 1));
        default ``k / n``, the paper's equal-length pieces.

    Attributes
    ----------
    coefficients : ndarray, shape (n, 4, n + 3)
        ``coefficients[k, m] @ v`` is the coefficient of ``u**m`` on piece ``k``, where
        ``u = s - s_k`` is the local normalised time (``s_k`` the piece's start).
    starts : ndarray, shape (n + 1,)
        The pieces' normalised start times, then 1.
    """

    def __init__(self, n_splines: int, breaks=None):
        n = int(n_splines)
        if n < 1 or n != n_splines:
            raise ValueError(f"n_splines must be an integer >= 1, got {n_splines}")
        self.n = n
        if breaks is None:
            self.uniform = True
            self.starts = np.arange(n + 1) / n
            hs = np.full(n, 1.0 / n)
        else:
            b = np.asarray(breaks, dtype=float).ravel()
            if b.size != n - 1 or not np.all(np.isfinite(b)) or np.any(np.diff(
                    np.r_[0.0, b, 1.0]) <= 1e-9):
                raise ValueError(f"breaks must be {n - 1} increasing knot times inside "
                                 f"(0, 1), got {b.tolist()}")
            self.uniform = False
            self.starts = np.r_[0.0, b, 1.0]
            hs = np.diff(self.starts)
        size = 4 * n
        nv = n + 3
        a = np.zeros((size, size))
        r = np.zeros((size, nv))

        def knot(j):  # column of v holding the position at knot j (0..n)
            return j if j < n else n  # v[0]=q0, v[1..n-1]=z, v[n]=qT

        def powers(h):
            return (np.array([1.0, h, h * h, h**3]), np.array([0.0, 1.0, 2 * h, 3 * h * h]),
                    np.array([0.0, 0.0, 2.0, 6 * h]))

        row = 0
        a[row, 1] = 1.0  # p'(0) = T qd(0)
        r[row, n + 1] = 1.0
        row += 1
        for k in range(n):
            powers_h, dpowers_h, ddpowers_h = powers(hs[k])
            a[row, 4 * k] = 1.0  # start of piece k at knot k
            r[row, knot(k)] = 1.0
            row += 1
            a[row, 4 * k:4 * k + 4] = powers_h  # end of piece k at knot k + 1
            r[row, knot(k + 1)] = 1.0
            row += 1
            if k + 1 < n:  # C1 and C2 at interior knot k + 1
                a[row, 4 * k:4 * k + 4] = dpowers_h
                a[row, 4 * (k + 1) + 1] = -1.0
                row += 1
                a[row, 4 * k:4 * k + 4] = ddpowers_h
                a[row, 4 * (k + 1) + 2] = -2.0
                row += 1
        a[row, 4 * (n - 1):4 * n] = powers(hs[-1])[1]  # p'(1) = T qd(T)
        r[row, n + 2] = 1.0
        row += 1
        assert row == size
        self.coefficients = np.linalg.solve(a, r).reshape(n, 4, nv)

    @property
    def n_knots(self) -> int:
        """Number of free interior knots (optimisation variables per joint)."""
        return self.n - 1

    @property
    def knot_s(self) -> np.ndarray:
        """Normalised times of the interior knots."""
        return self.starts[1:-1]

    def segment(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Piece index and local normalised time for each ``s`` in [0, 1]."""
        s = np.asarray(s, dtype=float)
        if self.uniform:
            k = np.clip(np.floor(s * self.n).astype(int), 0, self.n - 1)
            return k, s - k / self.n
        k = np.clip(np.searchsorted(self.starts, s, side="right") - 1, 0, self.n - 1)
        return k, s - self.starts[k]

    def rows(self, s: Sequence[float] | np.ndarray, order: int = 0) -> np.ndarray:
        """Rows mapping ``v`` to the ``order``-th derivative w.r.t. ``s`` at each ``s``.

        Returns
        -------
        ndarray, shape (len(s), n + 3)
        """
        if order not in (0, 1, 2, 3):
            raise ValueError(f"order must be 0..3, got {order}")
        k, u = self.segment(s)
        return np.einsum("km,kmv->kv", _power_weights(u, order), self.coefficients[k])

    def rows_012(self, s: Sequence[float] | np.ndarray) -> np.ndarray:
        """``[rows(s, 0), rows(s, 1), rows(s, 2)]`` side by side: (len(s), 3 (n + 3))."""
        k, u = self.segment(s)
        w = np.stack([_power_weights(u, o) for o in range(3)], axis=1)  # (K, 3, 4)
        return np.einsum("kom,kmv->kov", w, self.coefficients[k]).reshape(len(u), -1)

    def jerk_rows(self) -> np.ndarray:
        """Rows mapping ``v`` to the (constant) third s-derivative of each piece: (n, n + 3)."""
        return 6.0 * self.coefficients[:, 3, :]


def _power_weights(u: np.ndarray, order: int) -> np.ndarray:
    """(K, 4): the ``order``-th derivative of [1, u, u^2, u^3] at each local time u."""
    one, zero = np.ones_like(u), np.zeros_like(u)
    cols = ((one, u, u * u, u**3), (zero, one, 2 * u, 3 * u * u),
            (zero, zero, 2 * one, 6 * u), (zero, zero, zero, 6 * one))[order]
    return np.stack(cols, axis=1)


@lru_cache(maxsize=256)
def spline_basis(n_splines: int, breaks: tuple[float, ...] | None = None) -> SplineBasis:
    """Cached :class:`SplineBasis` (it depends on ``n_splines`` and ``breaks`` only)."""
    return SplineBasis(n_splines, breaks)


def boundary_vector(q0: float, knots: np.ndarray, qT: float, qd0: float, qdT: float,
                    duration: float) -> np.ndarray:
    """Assemble ``v`` for one joint (see module docstring)."""
    return np.concatenate([[q0], np.asarray(knots, dtype=float).ravel(), [qT],
                           [duration * qd0, duration * qdT]])


class SplineTrajectory:
    """A joint trajectory of equal-length cubic splines, evaluable at any time.

    Parameters
    ----------
    start_position, start_velocity, end_position, end_velocity : array_like, (dof,)
        Boundary conditions (rad, rad/s).
    knots : sequence of array_like
        Interior knot positions per joint (rad); joint ``j`` has ``n_j - 1`` of them.
    duration : float
        Total time T (s), > 0.
    breaks : sequence, optional
        Per joint, the normalised knot times (None: equal-length pieces).
    """

    def __init__(self, start_position, start_velocity, end_position, end_velocity,
                 knots: Sequence[Sequence[float]], duration: float,
                 breaks: Sequence | None = None):
        self.start_position = np.asarray(start_position, dtype=float)
        self.start_velocity = np.asarray(start_velocity, dtype=float)
        self.end_position = np.asarray(end_position, dtype=float)
        self.end_velocity = np.asarray(end_velocity, dtype=float)
        self.knots = [np.asarray(k, dtype=float).ravel() for k in knots]
        if len(self.knots) != self.start_position.size:
            raise ValueError(f"knots given for {len(self.knots)} joints, "
                             f"task has {self.start_position.size}")
        if not (np.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be finite and > 0 s, got {duration}")
        self.duration = float(duration)
        if breaks is None:
            breaks = [None] * len(self.knots)
        self.bases = [spline_basis(len(k) + 1, None if b is None else tuple(map(float, b)))
                      for k, b in zip(self.knots, breaks, strict=True)]
        self._v = [boundary_vector(self.start_position[j], self.knots[j], self.end_position[j],
                                   self.start_velocity[j], self.end_velocity[j], self.duration)
                   for j in range(self.dof)]

    @property
    def dof(self) -> int:
        return len(self.knots)

    @property
    def n_splines(self) -> list[int]:
        return [b.n for b in self.bases]

    def knot_times(self, joint: int = 0) -> np.ndarray:
        """Times (s) of the interior knots of a joint."""
        return self.duration * self.bases[joint].knot_s

    def evaluate(self, t: np.ndarray | Sequence[float], order: int = 0) -> np.ndarray:
        """The ``order``-th time derivative at times ``t`` (s): shape (len(t), dof).

        order 0, 1, 2, 3 give position (rad), velocity (rad/s), acceleration (rad/s^2)
        and jerk (rad/s^3). Times outside [0, T] are rejected.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        eps = 1e-12 * max(1.0, self.duration)
        if np.any(~np.isfinite(t)) or np.any(t < -eps) or np.any(t > self.duration + eps):
            raise ValueError(f"times must lie in [0, {self.duration}] s")
        s = np.clip(t / self.duration, 0.0, 1.0)
        scale = self.duration ** (-order)
        out = np.empty((t.size, self.dof))
        for j, (b, v) in enumerate(zip(self.bases, self._v, strict=True)):
            out[:, j] = b.rows(s, order) @ v * scale
        return out

    def states(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times ``t``."""
        return self.evaluate(t, 0), self.evaluate(t, 1), self.evaluate(t, 2)

    def polynomials(self, joint: int) -> tuple[np.ndarray, np.ndarray]:
        """Joint ``joint`` as pieces in time: (starts (n + 1,) in s, coefficients (n, 4)).

        On piece k, q(t) = sum_m c[k, m] (t - starts[k])^m (rad, t in s) -- the form a
        one-time-at-a-time evaluation (an ODE right-hand side) needs, without the
        batched machinery of :meth:`evaluate`.
        """
        b = self.bases[joint]
        c = np.einsum("kmv,v->km", b.coefficients, self._v[joint])
        return self.duration * b.starts, c / self.duration ** np.arange(4)

    def state_at(self) -> Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """A fast ``t -> (q, qd, qdd)`` for one time t in [0, T] (s; clipped to it)."""
        pieces = [self.polynomials(j) for j in range(self.dof)]
        dof, T = self.dof, self.duration
        if all(b.uniform for b in self.bases) and len(set(self.n_splines)) == 1:
            # every joint on the same pieces: one lookup, the joints at once (an ODE's
            # right-hand side calls this thousands of times)
            n = self.n_splines[0]
            C = np.stack([c for _, c in pieces], axis=1)  # (n, dof, 4)
            starts = pieces[0][0]
            h = T / n

            def at_all(t: float):
                t = min(max(float(t), 0.0), T)
                k = min(int(t / h), n - 1)
                u = t - starts[k]
                c0, c1, c2, c3 = C[k].T
                return (c0 + u * (c1 + u * (c2 + u * c3)), c1 + u * (2.0 * c2 + 3.0 * u * c3),
                        2.0 * c2 + 6.0 * u * c3)

            return at_all

        def at(t: float):
            t = min(max(float(t), 0.0), T)
            q, qd, qdd = np.empty(dof), np.empty(dof), np.empty(dof)
            for j, (starts, c) in enumerate(pieces):
                k = min(max(int(np.searchsorted(starts, t, side="right")) - 1, 0),
                        c.shape[0] - 1)
                u = t - starts[k]
                c0, c1, c2, c3 = c[k]
                q[j] = c0 + u * (c1 + u * (c2 + u * c3))
                qd[j] = c1 + u * (2.0 * c2 + 3.0 * u * c3)
                qdd[j] = 2.0 * c2 + 6.0 * u * c3
            return q, qd, qdd

        return at

    def segment_jerk(self) -> list[np.ndarray]:
        """Constant jerk (rad/s^3) on each piece, per joint."""
        return [b.jerk_rows() @ v / self.duration**3 for b, v in zip(self.bases, self._v,
                                                                      strict=True)]


def fit_spline(task, t: np.ndarray, q: np.ndarray, n_splines: int,
               qd: np.ndarray | None = None, duration: float | None = None,
               velocity_weight: float = 0.3) -> SplineTrajectory:
    """The spline trajectory of ``n_splines`` equal pieces per joint that follows samples
    ``(t, q, qd)`` best (least squares on positions and, weighted, velocities), with the
    task's boundary positions and velocities exactly, and its boundary accelerations
    where it gives them.

    Parameters
    ----------
    task : Task
        Start and end positions (rad) and velocities (rad/s).
    t : ndarray (K,)
        Sample times (s), from 0, increasing.
    q, qd : ndarray (K, dof)
        Positions (rad), velocities (rad/s; optional).
    n_splines : int
        Pieces per joint.
    duration : float, optional
        T of the result (s); default ``t[-1]`` (samples stretched in time otherwise).
    velocity_weight : float
        Weight of the velocity residuals (times T, so in rad like the positions).

    Returns
    -------
    SplineTrajectory
    """
    knots, T = fit_knots_to(spline_basis(int(n_splines)), task, t, q, qd, duration,
                            velocity_weight)
    return SplineTrajectory(task.start_position, task.start_velocity, task.end_position,
                            task.end_velocity, knots, T)


def fit_knots_to(bases, task, t: np.ndarray, q: np.ndarray, qd: np.ndarray | None = None,
                 duration: float | None = None, velocity_weight: float = 0.3
                 ) -> tuple[list[np.ndarray], float]:
    """Interior knots per joint (and T) of :func:`fit_spline` on given bases (one
    :class:`SplineBasis`, or one per joint)."""
    t = np.asarray(t, float).ravel()
    q = np.atleast_2d(np.asarray(q, float))
    dof = q.shape[1]
    if q.shape[0] != t.size:
        raise ValueError(f"q must have one row per time ({t.size}), got {q.shape[0]}")
    if t.size < 2 or not np.all(np.diff(t) > 0) or t[0] != 0.0:
        raise ValueError("t must start at 0 s and increase strictly")
    if isinstance(bases, SplineBasis):
        bases = [bases] * dof
    T_samples = float(t[-1])
    T = T_samples if duration is None else float(duration)
    s = t / T_samples
    knots = []
    for j, b in enumerate(bases):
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
        A, y = np.vstack(blocks), np.concatenate(rhs)
        # the task's end accelerations, when given, exactly: rows(s, 2) v = T^2 qdd
        eq = [(s_end, a[j]) for s_end, a in ((0.0, task.start_acceleration),
                                            (1.0, task.end_acceleration)) if a is not None]
        if eq:
            r2 = b.rows(np.array([e[0] for e in eq]), 2)
            z = _constrained_lstsq(A, y, r2[:, 1:n],
                                   np.array([T * T * e[1] for e in eq]) - r2 @ fixed)
        else:
            z, *_ = np.linalg.lstsq(A, y, rcond=None)
        knots.append(z)
    return knots, T


def _constrained_lstsq(A: np.ndarray, y: np.ndarray, C: np.ndarray, d: np.ndarray
                       ) -> np.ndarray:
    """``argmin |A z - y|`` subject to ``C z = d`` (its KKT system, least squares so that a
    rank-deficient A still gives an answer)."""
    n, m = A.shape[1], C.shape[0]
    K = np.block([[A.T @ A, C.T], [C, np.zeros((m, m))]])
    sol, *_ = np.linalg.lstsq(K, np.concatenate([A.T @ y, d]), rcond=None)
    return sol[:n]
