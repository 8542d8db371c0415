"""Constraint kinds as parts of the trajectory NLP, behind one interface
(:mod:`~strongarm.nlp.constraints.base`): torque (with a payload interval's ends),
torque-speed, position / velocity / acceleration, jerk, torque rate, clearance, tool lines
and vias, boundary accelerations. :func:`problem_constraints` lists a problem's parts in
the order of its rows; the NLP, the certificate's dense check and a failure's explanation iterate
that list.
"""

from __future__ import annotations

from .base import (
    BOUNDARY,
    EXTERNAL,
    MOTION,
    PLAIN,
    Q_ONLY,
    Constraint,
    MotionConstraint,
    Point,
    PointConstraint,
    Rows,
)
from .boundary import BoundaryAcceleration
from .geometric import GeometricConstraint
from .jerk import JerkLimit
from .limits import AccelerationLimit, PositionLimit, VelocityLimit
from .torque import TorqueLimit
from .torque_rate import TorqueRateLimit
from .torque_speed import TorqueSpeedLimit

__all__ = ["BOUNDARY", "EXTERNAL", "MOTION", "PLAIN", "Q_ONLY", "AccelerationLimit",
           "BoundaryAcceleration", "Constraint", "GeometricConstraint", "JerkLimit",
           "MotionConstraint", "Point", "PointConstraint", "PositionLimit", "Rows",
           "TorqueLimit", "TorqueRateLimit", "TorqueSpeedLimit", "VelocityLimit",
           "limit_constraints",
           "problem_constraints", "ordered"]


def limit_constraints(limits, ends=None) -> list[Constraint]:
    """The parts of a set of limits: torque (held at ``ends``, the robot at a payload
    interval's two masses, when given), then torque-speed, position, velocity,
    acceleration, jerk and torque rate where ``limits`` has them.

    Parameters
    ----------
    limits : Limits
    ends : (RobotModel, RobotModel), optional
    """
    parts: list[Constraint] = [TorqueLimit(limits, ends)]
    for has, kind in ((limits.has_torque_speed, TorqueSpeedLimit),
                      (limits.has_position, PositionLimit),
                      (limits.has_velocity, VelocityLimit),
                      (limits.has_acceleration, AccelerationLimit),
                      (limits.has_jerk, JerkLimit),
                      (limits.has_torque_rate, TorqueRateLimit)):
        if has:
            parts.append(kind(limits))
    return parts


def ordered(parts) -> list[Constraint]:
    """``parts`` in the order of their rows: by :attr:`~Constraint.stage`, given order
    within a stage."""
    return sorted(parts, key=lambda c: c.stage)


def problem_constraints(problem, extra=()) -> list[Constraint]:
    """Every part of ``problem``, in the order of its rows: its limits'
    (:func:`limit_constraints`, torque at its payload interval's ends), clearance with a
    scene, the task's lines and vias, its boundary accelerations, then ``extra``'s in
    their stages.

    Parameters
    ----------
    problem : TrajectoryProblem
        Its limits, payload ends, scene and task.
    extra : sequence of Constraint
        More kinds (``ProblemOptions.constraints``).
    """
    from .clearance import point_constraints

    parts = limit_constraints(problem.limits, problem._ends) + point_constraints(problem)
    if GeometricConstraint.applies(problem):
        parts.append(GeometricConstraint())
    task = problem.task
    if task.start_acceleration is not None or task.end_acceleration is not None:
        parts.append(BoundaryAcceleration(task))
    return ordered([*parts, *extra])
