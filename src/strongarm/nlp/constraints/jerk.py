"""Jerk limits: the jerk is constant on each spline piece, so one row per piece is exact.

Rows ``jerk / max_jerk`` within [-1, 1] for every joint with a finite limit (a row per
piece), after the points' rows; the certificate checks the same pieces exactly
(:meth:`JerkLimit.excess`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .base import MotionConstraint, Rows, joint_name


class JerkLimit(MotionConstraint):
    """``|jerk| <= max_jerk`` on every piece.

    Parameters
    ----------
    limits : Limits
        With ``has_jerk``.
    """

    kinds = ("jerk",)

    def __init__(self, limits):
        self.limits = limits

    def rows(self, problem, v, duration) -> Rows:
        out = Rows.empty()
        jerk = self.limits.max_jerk
        for j, (b, vj) in enumerate(zip(problem.bases, v, strict=True)):
            if np.isfinite(jerk[j]):
                out.rows.append(ca.mtimes(ca.DM(b.jerk_rows()), vj) / duration**3 / jerk[j])
                out.lower.extend([-1.0] * b.n)
                out.upper.extend([1.0] * b.n)
                out.kinds.extend([("jerk", j)] * b.n)
        return out

    def excess(self, trajectory) -> dict[str, float]:
        jerk = self.limits.max_jerk
        return {"jerk": max(float(np.max(np.abs(jk) / jerk[j] - 1.0))
                            for j, jk in enumerate(trajectory.segment_jerk()))}

    def name(self, kind, label, robot) -> str:
        return f"jerk limit at {joint_name(robot, label)}"
