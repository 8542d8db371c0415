"""The interface every constraint kind implements: a part of the trajectory NLP.

A part states, for one kind of constraint (torque, velocity, clearance, a tool line...):

* its **symbolic rows** and bounds for the NLP (CasADi), normalised so that a violation of
  1 is a violation of the whole limit (or 1 :data:`~strongarm.nlp.constraints.clearance.ROW_UNIT`
  for a distance);
* its **numeric twin**: the same rows as numpy values of a trajectory at any times, what
  the certificate's dense check (:mod:`strongarm.certify.verification`) measures;
* how the dense check measures its **excess**: ``max(value - upper, lower - value)`` in the
  rows' own units for a point part, an exact value per kind for a motion part;
* its **name in messages** (``"torque at joint 2"``), what a failed request's explanation
  (:mod:`strongarm.certify.violations`) says.

Two families:

* :class:`PointConstraint`: rows at every constraint point (the N samples, the knots and
  the refinement slots), functions of the point's state ``q, qd, qdd`` and torques
  (:class:`Point`). The dense check evaluates them between the points and refinement
  adds constraint points where they break.
* :class:`MotionConstraint`: rows of the whole decision vector (the jerk of every piece,
  a line's samples, a via's knot, the boundary accelerations), after every point's rows.

:meth:`strongarm.nlp.problem.TrajectoryProblem._build` iterates the problem's list of
parts (:attr:`~strongarm.nlp.problem.TrajectoryProblem.constraints`) in :attr:`Constraint.stage`
order; a new kind is a new subclass, given to a problem with
``ProblemOptions(constraints=(part, ...))``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

# the order of the parts' rows: point rows whose Hessian is exact, point rows that depend
# on x through q only (their curvature is left out: strongarm.nlp.pointwise), point rows
# measured outside CasADi (bounds only), the motion's rows, its equalities at the ends
PLAIN, Q_ONLY, EXTERNAL, MOTION, BOUNDARY = range(5)


class Rows(NamedTuple):
    """Rows of one part: expressions (CasADi) or columns (numpy), bounds and kinds.

    ``kinds`` are ``(kind, label)`` pairs: the kind (``"torque"``) and which row of it (a
    joint index, a pair index, a line sample's label).
    """

    rows: list
    lower: list
    upper: list
    kinds: list

    @classmethod
    def empty(cls) -> Rows:
        """No rows."""
        return cls([], [], [], [])

    def extend(self, other: Rows) -> None:
        """Append ``other``'s rows to these (in place)."""
        for mine, theirs in zip(self, other, strict=True):
            mine += list(theirs)

    def per_joint(self, values, lower, upper, kind: str) -> None:
        """Append one row per joint whose ``lower`` or ``upper`` bound is finite (in place).

        Parameters
        ----------
        values : indexable
            Joint j's row is ``values[j]``: a CasADi column (dof) or numpy rows (dof, K).
        lower, upper : ndarray
            Bounds per joint (in the rows' units).
        kind : str
            The rows' kind; the label is the joint index.
        """
        for j in range(len(lower)):
            if np.isfinite(lower[j]) or np.isfinite(upper[j]):
                self.rows.append(values[j])
                self.lower.append(lower[j])
                self.upper.append(upper[j])
                self.kinds.append((kind, j))


@dataclass(frozen=True)
class Point:
    """The state at one constraint point (symbolic, CasADi SX) or at K times (numeric).

    Attributes
    ----------
    q, qd, qdd : casadi.SX or ndarray
        Joint positions (rad or m), velocities, accelerations: columns (dof) symbolic,
        (K, dof) numeric.
    tau : casadi.SX or ndarray
        The robot's inverse dynamics (N*m or N) (with the payload objective, at its mass).
    taus : tuple
        The torques the torque limits hold for: ``(tau,)``, or the payload interval's two
        end masses' (:class:`~strongarm.nlp.constraints.torque.TorqueLimit`).
    torque_scale : casadi.SX or float
        Factor on every limit that scales with the actuator (continuation, and the effort
        objective's limit scale); 1 in the numeric twin.
    shrink : casadi.SX or float
        The refinement's safety factor (<= 1) on the torque, torque-speed, velocity and
        acceleration rows; 1 in the numeric twin.
    qddd : casadi.SX or ndarray, optional
        The jerk of the piece the point lies in, for a problem with a part that
        :attr:`~Constraint.needs_jerk` (None otherwise).
    dynamics : callable, optional
        ``(q, qd, qdd) -> taus``: the torques the torque limits hold for at other states
        (symbolic or numeric, like ``taus``), for a part that differentiates them.
    """

    q: Any
    qd: Any
    qdd: Any
    tau: Any
    taus: tuple
    torque_scale: Any = 1.0
    shrink: Any = 1.0
    qddd: Any = None
    dynamics: Any = None


def joint_name(robot, j) -> str:
    """Joint ``j`` of ``robot`` in words: its name, else ``"joint j"``."""
    names = getattr(robot, "joint_names", None) or []
    return names[j] if isinstance(j, int) and j < len(names) else f"joint {j}"


class Constraint:
    """One kind of constraint of the trajectory NLP (see the module notes).

    Attributes
    ----------
    kinds : tuple of str
        The row kinds this part owns (``("torque",)``).
    stage : int
        Where its rows go: :data:`PLAIN`, :data:`Q_ONLY`, :data:`EXTERNAL` (point parts),
        :data:`MOTION` or :data:`BOUNDARY` (motion parts).
    """

    kinds: tuple[str, ...] = ()
    stage: int = PLAIN
    external = False  # measured outside CasADi (strongarm.nlp.pointwise): bounds only
    needs_jerk = False  # its point rows use the point's piece's jerk (Point.qddd)

    def name(self, kind: str, label, robot) -> str:
        """Row ``(kind, label)`` in words, for messages (default ``"kind label"``).

        Parameters
        ----------
        kind : str
            One of :attr:`kinds`.
        label
            The row's label (a joint index, a pair index, ...).
        robot : RobotModel
            Its joint names.
        """
        return f"{kind} {label}"

    def check_postures(self, task) -> None:  # noqa: B027 - most kinds have nothing to refuse
        """Refuse (InputError) a task whose own postures break the rows (default: none)."""


class PointConstraint(Constraint):
    """A kind with rows at every constraint point (see the module notes).

    A part of stage :data:`Q_ONLY` also gives ``q_function(q)``: the x-dependent part of
    its rows as an expression of the positions (what :mod:`strongarm.nlp.pointwise`
    differentiates). One of stage :data:`EXTERNAL` (``external = True``) has no
    expressions: it gives ``bounds(task)`` (lower, upper, kinds of a point's rows) and
    ``evaluate(q, shrink, gradient)`` (the rows at postures, and their q-gradient), like
    :class:`~strongarm.nlp.constraints.clearance.MeshClearance`.
    """

    def rows(self, point: Point) -> Rows:
        """The symbolic rows at one point (CasADi SX) and their bounds.

        Parameters
        ----------
        point : Point
            The point's symbolic state, torques and scales.
        """
        raise NotImplementedError

    def values(self, point: Point) -> Rows:
        """The numeric twin of :meth:`rows`: one column (K,) per row at the K times of
        ``point`` (numpy; ``torque_scale`` and ``shrink`` are 1), the same bounds and
        kinds for the same robot and limits. The dense check's excess of a row is
        ``max(value - upper, lower - value)``.

        Parameters
        ----------
        point : Point
            The numeric state and torques (K, dof).
        """
        raise NotImplementedError


class MotionConstraint(Constraint):
    """A kind with rows of the whole decision vector (see the module notes)."""

    stage = MOTION

    def rows(self, problem, v, duration) -> Rows:
        """The rows as CasADi (MX) blocks of the decision vector, and their bounds.

        Parameters
        ----------
        problem : TrajectoryProblem
            Its bases, task and robot.
        v : list of casadi.MX
            Per joint, ``[q0, knots, qT, T qd0, T qdT]``.
        duration : casadi.MX
            T (s).

        Returns
        -------
        Rows
            ``rows`` are column blocks; ``lower``, ``upper`` and ``kinds`` one entry per
            row of them.
        """
        raise NotImplementedError

    def excess(self, trajectory) -> dict[str, float]:
        """The numeric twin: worst excess per kind of a spline trajectory, in the rows'
        units (negative: margin); empty where another check certifies the kind.

        Parameters
        ----------
        trajectory : SplineTrajectory
        """
        return {}
