"""The torque-speed line of each motor: ``|tau + k qd| <= stall torque``, ``k`` the stall
torque over the no-load speed.

Rows ``(tau_j + s k_j qd_j) / (s * shrink * stall_j)`` within [-1, 1] (``s`` the
``torque_scale``: the line's stall torque scales with the actuator), for the joints with a
finite stall torque, at every torque the torque limits hold
(:meth:`~strongarm.nlp.constraints.torque.TorqueLimit.torques`).
"""

from __future__ import annotations

import numpy as np

from .base import Point, PointConstraint, Rows, joint_name


def _line(limits):
    """Per joint: whether it has a line, its stall torque (1 where none) and its k."""
    st, w0 = limits.stall_torque, limits.no_load_speed
    fin = np.isfinite(st)
    st_f = np.where(fin, st, 1.0)
    k = np.where(fin, st_f / np.where(fin, w0, 1.0), 0.0)
    return fin, st_f, k


class TorqueSpeedLimit(PointConstraint):
    """The torque-speed rows.

    Parameters
    ----------
    limits : Limits
        With ``has_torque_speed``.
    """

    kinds = ("torque_speed",)

    def __init__(self, limits):
        self.limits = limits

    def rows(self, point: Point) -> Rows:
        fin, st_f, k = _line(self.limits)
        ks, sh = point.torque_scale, point.shrink
        out = Rows.empty()
        for tq in point.taus:
            out.per_joint((tq + ks * k * point.qd) / (ks * sh * st_f),
                          np.where(fin, -1.0, -np.inf), np.where(fin, 1.0, np.inf),
                          "torque_speed")
        return out

    def values(self, point: Point) -> Rows:
        fin, st_f, k = _line(self.limits)
        out = Rows.empty()
        for tq in point.taus:
            out.per_joint(((tq + k * point.qd) / st_f).T, np.where(fin, -1.0, -np.inf),
                          np.where(fin, 1.0, np.inf), "torque_speed")
        return out

    def name(self, kind, label, robot) -> str:
        return f"torque-speed curve at {joint_name(robot, label)}"
