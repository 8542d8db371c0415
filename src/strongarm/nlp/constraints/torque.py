"""Torque limits, held at the robot's payload or at both ends of a payload interval.

Rows ``tau_j / r_j`` within ``[tau_lower_j, tau_upper_j] / r_j``, ``r_j`` the limit's range
(:meth:`~strongarm.model.limits.Limits.torque_range`), the torque divided by
``torque_scale * shrink`` (continuation, the effort objective's limit scale, the
refinement's safety factor). With a payload interval ``(lower, upper)`` kg the rows hold
at both end masses: the torques are affine in the mass, so they then hold for every mass
between (the robot itself carries the midpoint).
"""

from __future__ import annotations

from .base import Point, PointConstraint, Rows, joint_name


class TorqueLimit(PointConstraint):
    """The torque rows of every joint with a finite torque bound.

    Parameters
    ----------
    limits : Limits
    ends : (RobotModel, RobotModel), optional
        The robot at the payload interval's lower and upper mass: the rows hold at both.
    """

    kinds = ("torque",)

    def __init__(self, limits, ends=None):
        self.limits, self.ends = limits, ends

    def torques(self, q, qd, qdd, tau) -> tuple:
        """The symbolic torques the rows hold for: ``(tau,)``, or the two end masses'
        inverse dynamics (also what the torque-speed rows hold)."""
        if self.ends is None:
            return (tau,)
        return tuple(r.inverse_dynamics_sym(q, qd, qdd) for r in self.ends)

    def rows(self, point: Point) -> Rows:
        lim, out = self.limits, Rows.empty()
        scale = lim.torque_range()
        for tq in point.taus:
            out.per_joint(tq / (scale * point.torque_scale * point.shrink),
                          lim.torque_lower / scale, lim.torque_upper / scale, "torque")
        return out

    def values(self, point: Point) -> Rows:
        lim, out = self.limits, Rows.empty()
        scale = lim.torque_range()
        for tq in point.taus:
            out.per_joint((tq / scale).T, lim.torque_lower / scale, lim.torque_upper / scale,
                          "torque")
        return out

    def name(self, kind, label, robot) -> str:
        return f"torque at {joint_name(robot, label)}"
