"""Motions as the certified clearance check sees them: postures at any parameter, and the largest
joint speed on an interval between two samples (exact on a spline piece and a polyline's
segment; to second order for a smooth motion given by its states)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..model.spline import SplineTrajectory


def speed_max(qd_a, qd_b, qdd_a, qdd_b, h) -> np.ndarray:
    """Largest |qd| per joint on intervals where qdd is linear (one spline piece):
    at the ends or where qdd crosses zero. Arrays (..., dof)."""
    out = np.maximum(np.abs(qd_a), np.abs(qd_b))
    cross = (qdd_a * qdd_b) < 0
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(cross, h[..., None] * qdd_a / (qdd_a - qdd_b), 0.0)
        slope = np.where(cross, (qdd_b - qdd_a) / h[..., None], 0.0)
    peak = qd_a + qdd_a * tau + 0.5 * slope * tau * tau
    out = np.where(cross, np.maximum(out, np.abs(peak)), out)
    return out * (1.0 + 1e-9) + 1e-12


# ---------------------------------------------------------------------- motions
class StateMotion:
    """A motion given by its states at any times, as the certified check sees it: postures,
    and the largest joint speed on an interval bounded as on a spline piece (qdd linear in
    between). Exact for a spline (:class:`SplineMotion`); for a smooth motion (a simulated
    torque history, the direct baselines') it holds to second order in the interval, so its
    samples should break at every switch of the inputs."""

    def __init__(self, states: Callable[[np.ndarray], tuple[np.ndarray, ...]]):
        self._states = states

    def states(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q, qd, qdd = self._states(np.asarray(t, float))[:3]
        return q, np.hstack([qd, qdd])

    def speed(self, ta, tb, aux_a, aux_b) -> np.ndarray:
        dof = aux_a.shape[1] // 2
        return speed_max(aux_a[:, :dof], aux_b[:, :dof], aux_a[:, dof:], aux_b[:, dof:],
                          np.asarray(tb) - np.asarray(ta))


class SplineMotion(StateMotion):
    """A spline trajectory as the certified check sees it: postures at times, and the
    largest joint speed on an interval that lies within one piece (qdd is linear there)."""

    def __init__(self, traj: SplineTrajectory):
        super().__init__(traj.states)
        self.traj = traj


class PolylineMotion:
    """A joint-space polyline parametrised by s in [0, K-1] (waypoint k at s = k): the
    speed in s on segment k is ``|q_{k+1} - q_k|``, per joint."""

    def __init__(self, Q: np.ndarray):
        self.Q = np.atleast_2d(np.asarray(Q, float))
        self.dq = np.abs(np.diff(self.Q, axis=0))

    def segment(self, s: np.ndarray) -> np.ndarray:
        return np.clip(np.floor(s).astype(int), 0, len(self.Q) - 2)

    def states(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = np.asarray(s, float)
        k = self.segment(s)
        u = (s - k)[:, None]
        return self.Q[k] + u * (self.Q[k + 1] - self.Q[k]), s[:, None]

    def speed(self, ta, tb, aux_a, aux_b) -> np.ndarray:
        return self.dq[self.segment(0.5 * (np.asarray(ta) + np.asarray(tb)))]
