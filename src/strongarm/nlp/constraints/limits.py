"""Position, velocity and acceleration limits: one row per joint with a finite bound.

Positions in rad (or m) as they are; velocities and accelerations divided by the
refinement's safety factor ``shrink`` (<= 1), bounded by ``+-max_velocity`` and
``+-max_acceleration``.
"""

from __future__ import annotations

from .base import Point, PointConstraint, Rows, joint_name


class PositionLimit(PointConstraint):
    """``position_lower <= q <= position_upper``.

    Parameters
    ----------
    limits : Limits
    """

    kinds = ("position",)

    def __init__(self, limits):
        self.limits = limits

    def rows(self, point: Point) -> Rows:
        out = Rows.empty()
        out.per_joint(point.q, self.limits.position_lower, self.limits.position_upper,
                      "position")
        return out

    def values(self, point: Point) -> Rows:
        out = Rows.empty()
        out.per_joint(point.q.T, self.limits.position_lower, self.limits.position_upper,
                      "position")
        return out

    def name(self, kind, label, robot) -> str:
        return f"position limit at {joint_name(robot, label)}"


class VelocityLimit(PointConstraint):
    """``|qd| <= max_velocity``.

    Parameters
    ----------
    limits : Limits
    """

    kinds = ("velocity",)

    def __init__(self, limits):
        self.limits = limits

    def rows(self, point: Point) -> Rows:
        out = Rows.empty()
        v = self.limits.max_velocity
        out.per_joint(point.qd / point.shrink, -v, v, "velocity")
        return out

    def values(self, point: Point) -> Rows:
        out = Rows.empty()
        v = self.limits.max_velocity
        out.per_joint(point.qd.T, -v, v, "velocity")
        return out

    def name(self, kind, label, robot) -> str:
        return f"velocity limit at {joint_name(robot, label)}"


class AccelerationLimit(PointConstraint):
    """``|qdd| <= max_acceleration``.

    Parameters
    ----------
    limits : Limits
    """

    kinds = ("acceleration",)

    def __init__(self, limits):
        self.limits = limits

    def rows(self, point: Point) -> Rows:
        out = Rows.empty()
        a = self.limits.max_acceleration
        out.per_joint(point.qdd / point.shrink, -a, a, "acceleration")
        return out

    def values(self, point: Point) -> Rows:
        out = Rows.empty()
        a = self.limits.max_acceleration
        out.per_joint(point.qdd.T, -a, a, "acceleration")
        return out

    def name(self, kind, label, robot) -> str:
        return f"acceleration limit at {joint_name(robot, label)}"
