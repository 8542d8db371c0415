"""Initial guesses of the direct baselines: the straight joint-space line at an estimated
duration, then seeded scrambled-Sobol swings (:func:`guess_specs`), turned into node states
and torques (:func:`guess_trajectory`)."""

from __future__ import annotations

import math

import numpy as np

from ..model.limits import Limits
from ..model.robots.base import RobotModel
from ..model.task import Task


# ============================================================================ guesses
def _hermite(p0, p1, v0, v1, s):
    """Cubic Hermite position/derivative (w.r.t. s in [0, 1]) per joint: (K, dof)."""
    s = s[:, None]
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    d00, d10 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1
    d01, d11 = -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
    pos = h00 * p0 + h10 * v0 + h01 * p1 + h11 * v1
    der = d00 * p0 + d10 * v0 + d01 * p1 + d11 * v1
    return pos, der


def duration_estimate(robot: RobotModel, task: Task, limits: Limits,
                      max_duration: float = 20.0) -> float:
    """A rough T (s): per joint, rest-to-rest double integrator with its own inertia."""
    inertia = np.diag(robot.mass_matrix(task.start_position))
    tau = np.minimum(np.abs(limits.torque_lower), np.abs(limits.torque_upper))
    dq = np.abs(task.end_position - task.start_position) + 0.1
    t = 2.0 * np.sqrt(dq * np.maximum(inertia, 1e-12) / np.maximum(tau, 1e-12))
    return float(np.clip(np.max(t), 0.05, 0.5 * max_duration))


def guess_specs(count: int, t_est: float, dof: int, seed: int,
                t_factors: tuple[float, float] = (0.5, 2.5), harmonics: int = 1
                ) -> list[dict]:
    """The straight line at the estimated T, then seeded space-filling swings.

    The swings are scrambled-Sobol points over per-joint amplitudes in [-2, 2] rad (a
    half-sine bump added to the straight line, so the arm swings back or overshoots
    first), a log-uniform factor of the estimated T in ``t_factors`` and, with
    ``harmonics`` > 1, the number of half-swings k = 1..harmonics (``sin(k pi t/T)``:
    an arm that pumps energy into a swing goes back and forth several times).
    """
    specs = [dict(kind="straight line", T=t_est, swing=np.zeros(dof), k=1)]
    if count > 1:
        from scipy.stats import qmc  # a second of imports: only when swings are asked for

        sobol = qmc.Sobol(d=dof + 1 + (harmonics > 1), scramble=True, seed=seed)
        m = max(1, math.ceil(math.log2(count - 1)))
        pts = sobol.random_base2(m)[:count - 1]
        lo, hi = np.log(t_factors[0]), np.log(t_factors[1])
        for pt in pts:
            k = 1 + min(int(pt[-1] * harmonics), harmonics - 1) if harmonics > 1 else 1
            specs.append(dict(kind="swing" if k == 1 else f"swing x{k}",
                              T=t_est * float(np.exp(lo + pt[dof] * (hi - lo))),
                              swing=-2.0 + 4.0 * pt[:dof], k=k))
    return specs


def guess_trajectory(robot: RobotModel, task: Task, limits: Limits | None, n: int,
                     spec: dict) -> tuple[np.ndarray, np.ndarray, float]:
    """States (N+1, 2 dof), torques (N, dof) and T of one initial guess (torques clipped
    to ``limits`` unless None)."""
    T = spec["T"]
    s = np.linspace(0.0, 1.0, n + 1)
    q, dq = _hermite(task.start_position, task.end_position, task.start_velocity * T,
                     task.end_velocity * T, s)
    k = spec.get("k", 1)
    bump = np.sin(k * np.pi * s)[:, None]
    dbump = (k * np.pi * np.cos(k * np.pi * s))[:, None]
    q = q + bump * spec["swing"]
    dq = dq + dbump * spec["swing"]
    qd = dq / T
    qdd = np.gradient(qd, T / n, axis=0)
    qm, qdm, qddm = (0.5 * (a[:-1] + a[1:]) for a in (q, qd, qdd))
    tau = robot.inverse_dynamics(qm, qdm, qddm)
    if limits is not None:
        tau = np.clip(tau, limits.torque_lower, limits.torque_upper)
    return np.hstack([q, qd]), tau, T
