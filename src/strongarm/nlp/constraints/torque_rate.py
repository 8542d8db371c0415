"""Torque-rate limits: ``|d tau / dt| <= max_torque_rate`` (N*m/s) along the motion.

The torque's time derivative is the inverse dynamics' derivative in the direction the state
moves: ``d tau/dt = dtau/dq qd + dtau/dqd qdd + A(q) qddd``. On a cubic spline the jerk
``qddd`` is constant on each piece and jumps at the knots, so the rate does too: a point's
rows take the jerk of the piece it lies in (the problem gives every point its piece's jerk
row, :attr:`~strongarm.nlp.constraints.base.Constraint.needs_jerk`), and the checks sample
both sides of every knot.

Symbolic rows (CasADi's forward derivative of the torques, exact) for the NLP; the numeric
twin differentiates the robot's own inverse dynamics by central differences along the same
direction (:func:`torque_rate`), independently of CasADi's derivatives. Rows are
``rate / max_torque_rate`` within [-1, 1] (divided by the refinement's ``shrink``), held at
both end masses of a payload interval (the torques are affine in the mass, so is their rate).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .base import Point, PointConstraint, Rows, joint_name

# central differences along the state's direction: a step of this size in the direction's
# largest component (rad, rad/s, rad/s^2) keeps both the truncation error (step^2) and the
# rounding error (eps / step) of the rate near 1e-9 of the torque's scale
STEP = 1e-5


def torque_rate(dynamics, q, qd, qdd, qddd) -> tuple[np.ndarray, ...]:
    """The rate of change (N*m/s) of the torques ``dynamics(q, qd, qdd)`` along a motion at
    the states ``(q, qd, qdd)`` with jerk ``qddd`` (each (K, dof)), by central differences.

    Parameters
    ----------
    dynamics : callable
        ``(q, qd, qdd) -> tuple of (K, dof)`` torques (a robot's inverse dynamics).
    q, qd, qdd, qddd : ndarray (K, dof)

    Returns
    -------
    tuple of ndarray (K, dof)
        One per torque ``dynamics`` returns.
    """
    q, qd, qdd, qddd = (np.atleast_2d(np.asarray(a, float)) for a in (q, qd, qdd, qddd))
    size = np.max(np.abs(np.concatenate([qd, qdd, qddd], axis=1)), axis=1, keepdims=True)
    h = STEP / np.maximum(size, 1.0)
    ahead = dynamics(q + h * qd, qd + h * qdd, qdd + h * qddd)
    behind = dynamics(q - h * qd, qd - h * qdd, qdd - h * qddd)
    return tuple((np.asarray(a) - np.asarray(b)) / (2.0 * h)
                 for a, b in zip(ahead, behind, strict=True))


class TorqueRateLimit(PointConstraint):
    """``|d tau / dt| <= max_torque_rate`` for every joint with a finite limit.

    Parameters
    ----------
    limits : Limits
        With ``has_torque_rate``.
    """

    kinds = ("torque_rate",)
    needs_jerk = True

    def __init__(self, limits):
        self.limits = limits

    def rows(self, point: Point) -> Rows:
        dof = self.limits.dof
        q, qd, qdd, qddd = (ca.SX.sym(n, dof) for n in ("q", "qd", "qdd", "qddd"))
        state, direction = ca.vertcat(q, qd, qdd), ca.vertcat(qd, qdd, qddd)
        given = [point.q, point.qd, point.qdd, point.qddd]
        out, rate = Rows.empty(), self.limits.max_torque_rate
        for tq in point.dynamics(q, qd, qdd):
            # d tau/dt as an expression of the point's state: CasADi's forward derivative
            # at free state symbols, then the point's own expressions put in their place
            d = ca.substitute(ca.jtimes(tq, state, direction), ca.vertcat(q, qd, qdd, qddd),
                              ca.vertcat(*given))
            out.per_joint(d / (rate * point.shrink), *self._bounds(), "torque_rate")
        return out

    def values(self, point: Point) -> Rows:
        out, rate = Rows.empty(), self.limits.max_torque_rate
        for d in torque_rate(point.dynamics, point.q, point.qd, point.qdd, point.qddd):
            out.per_joint((d / rate).T, *self._bounds(), "torque_rate")
        return out

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """[-1, 1] for a joint with a limit, no row for one without."""
        has = np.isfinite(self.limits.max_torque_rate)
        return np.where(has, -1.0, -np.inf), np.where(has, 1.0, np.inf)

    def name(self, kind, label, robot) -> str:
        return f"torque-rate limit at {joint_name(robot, label)}"
