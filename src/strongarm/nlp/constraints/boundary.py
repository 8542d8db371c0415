"""The task's start and end accelerations, as linear equalities: ``T^2 qdd(0) = a0``
(and at s = 1), the last rows of the NLP. The certificate's boundary check
(:func:`strongarm.certify.verification.boundary_error`) measures them."""

from __future__ import annotations

import casadi as ca

from .base import BOUNDARY, MotionConstraint, Rows, joint_name

LABELS = {"start_acceleration": "start acceleration", "end_acceleration": "end acceleration"}


class BoundaryAcceleration(MotionConstraint):
    """The task's given start and end accelerations.

    Parameters
    ----------
    task : Task
        Its ``start_acceleration`` and ``end_acceleration`` (None: free).
    """

    kinds = tuple(LABELS)
    stage = BOUNDARY

    def __init__(self, task):
        self.task = task

    def rows(self, problem, v, duration) -> Rows:
        out = Rows.empty()
        for label, acc, s in (("start_acceleration", self.task.start_acceleration, 0.0),
                              ("end_acceleration", self.task.end_acceleration, 1.0)):
            if acc is None:
                continue
            for j, (b, vj) in enumerate(zip(problem.bases, v, strict=True)):
                out.rows.append(ca.mtimes(ca.DM(b.rows([s], 2)), vj) - acc[j] * duration**2)
                out.lower.append(0.0)
                out.upper.append(0.0)
                out.kinds.append((label, j))
        return out

    def name(self, kind, label, robot) -> str:
        return f"{LABELS[kind]} at {joint_name(robot, label)}"
