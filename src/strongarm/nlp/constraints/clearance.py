"""Clearance as a point-constraint kind: every checked pair keeps ``margin`` apart.

One row per pair of bodies (:mod:`strongarm.model.scene.arm`) at every constraint point:
the smooth minimum (never above the minimum, :func:`~strongarm.model.scene.distance.smooth_min`)
of the signed distances between the two bodies' primitives, exact for spheres, capsules
and the floor and a conservative bound for boxes and cylinders
(:mod:`strongarm.model.scene.distance`), in metres, bounded below by ``margin +
ALLOWANCE``. The allowance leaves the exact-mesh certificate
(:mod:`strongarm.certify.clearance`) room to close its bound between samples.

Both classes are point parts (:class:`~strongarm.nlp.constraints.base.PointConstraint`):
:class:`ClearanceConstraint` symbolic rows that depend on x through q only,
:class:`MeshClearance` rows measured outside CasADi (bounds only, last of every point).

Rows go through the same machinery as the torque rows: the dense check
(:func:`strongarm.certify.verification.check_limits`) finds where a pair comes closer
than the bound between constraint points and refinement adds those times. The
``shrink`` safety factor tightens the bound by ``(1 - shrink)`` metres.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...errors import InputError
from ...model.scene.arm import ArmGeometry, arm_geometry
from ...model.scene.distance import distance_terms, smooth_min
from ...model.scene.kinematics import joint_poses
from .base import EXTERNAL, Q_ONLY, Point, PointConstraint, Rows

KIND = "clearance"
ALLOWANCE = 5e-4  # m kept beyond the margin by the planner (room for the certificate)
# MeshClearance's rows are in mm: the SQP's merit weighs every row's violation alike (its
# largest), so in metres a penetration of 0.3 m would cost what a torque 30 % over its
# limit costs, and the iterates of a start far from the torque limits went through
# obstacles for free; in mm a 1 mm penetration weighs like a 100 % torque excess
ROW_UNIT = 1e-2  # m


class ClearanceConstraint(PointConstraint):
    """The clearance rows of one robot in one scene.

    Parameters
    ----------
    robot : RobotModel
    scene : Scene

    Attributes
    ----------
    geometry : ArmGeometry
    kind : str
        ``"clearance"``.
    lower : float
        Bound of every row (m): the scene's margin plus :data:`ALLOWANCE`.
    """

    kind = KIND
    kinds = (KIND,)
    stage = Q_ONLY  # its Jacobian in q, its curvature left out (strongarm.nlp.pointwise)

    def __init__(self, robot, scene):
        self.geometry: ArmGeometry = arm_geometry(robot, scene)
        self.lower = self.geometry.margin + ALLOWANCE
        q = ca.SX.sym("q", robot.dof)
        self._distances = ca.Function("pair_distances", [q], [self.distances_sym(q)])

    @property
    def n_rows(self) -> int:
        """Rows per point: one per pair."""
        return len(self.geometry.pairs)

    @property
    def distance_function(self) -> ca.Function:
        """``q -> d``: the smoothed pair distances (m) as a CasADi function of the joint
        positions (rad), for other transcriptions (the direct baselines)."""
        return self._distances

    def levers(self) -> np.ndarray:
        """Per joint, a bound (m per rad; 1 for a prismatic joint) on how fast any point
        of the arm's checked bodies moves per unit of that joint's speed, whatever the
        posture: the chain of joint offsets down to the body plus the reach of its
        shapes. ``sum(levers * |qd|)`` bounds how fast any pair distance changes (m/s)."""
        model = self.geometry.model
        out = np.zeros(model.njoints - 1)
        for b in self.geometry.bodies:
            if b.obstacle or b.joint == 0:
                continue
            reach = max((float(np.linalg.norm(pr.p)) + pr.radius() for pr in b.prims),
                        default=0.0)
            k, chain = b.joint, 0.0
            while k > 0:
                prismatic = "P" in model.joints[k].shortname()
                out[k - 1] = max(out[k - 1], 1.0 if prismatic else chain + reach)
                chain += float(np.linalg.norm(model.jointPlacements[k].translation))
                k = int(model.parents[k])
        return out

    def distances_sym(self, q) -> ca.SX:
        """The smoothed signed distance (m) of every pair at symbolic positions ``q``."""
        geo = self.geometry
        poses = joint_poses(geo.model, q)
        placed = []
        for b in geo.bodies:
            R, p = poses[b.joint] if not b.obstacle else (np.eye(3), np.zeros(3))
            placed.append([pr.placed(R, p) for pr in b.prims])
        rows = []
        for i, j in geo.pairs:
            terms = [t for A in placed[i] for B in placed[j] for t in distance_terms(A, B)]
            rows.append(smooth_min(terms))
        return ca.vertcat(*rows) if rows else ca.SX(0, 1)

    def rows(self, point: Point) -> Rows:
        """Expressions, lower and upper bounds and kinds of the rows at one point: the
        pair distances (m) at ``point.q``, less ``1 - point.shrink`` m (the safety factor
        refinement lowers).

        Parameters
        ----------
        point : Point
            The point's symbolic positions and safety factor.
        """
        d = self._distances(point.q)
        n = self.n_rows
        return Rows([d[k] + point.shrink - 1.0 for k in range(n)], [self.lower] * n,
                    [np.inf] * n, [(KIND, k) for k in range(n)])

    def values(self, point: Point) -> Rows:
        """The numeric twin of :meth:`rows`: the smoothed pair distances (m) at the
        postures ``point.q`` (K, dof), one column per pair."""
        d = self.distances(point.q) + (point.shrink - 1.0)
        n = self.n_rows
        return Rows(list(d.T), [self.lower] * n, [np.inf] * n, [(KIND, k) for k in range(n)])

    def name(self, kind, label, robot) -> str:
        return f"clearance pair {label}"

    def q_function(self, q):
        """The rows' x-dependent part as an expression of symbolic positions ``q`` (the
        pair distances, m): what :mod:`strongarm.nlp.pointwise` differentiates."""
        return self._distances(q)

    def distances(self, q: np.ndarray) -> np.ndarray:
        """Smoothed pair distances (m) at postures ``q``: (K, pairs) for (K, dof)."""
        q = np.atleast_2d(np.asarray(q, float))
        f = self._distances.map(q.shape[0])
        return np.asarray(f(q.T)).T.reshape(q.shape[0], self.n_rows)

    def pair_label(self, k: int) -> str:
        """``"a / b"`` for pair ``k``.

        Parameters
        ----------
        k : int
            Pair index (the second item of the row's kind).
        """
        a, b = self.geometry.pair_names(k)
        return f"{a} / {b}"

    def check_postures(self, task) -> None:
        """Refuse a task whose start or end posture is already closer than the planner's
        bound (the planner could never satisfy its own rows there).

        Parameters
        ----------
        task : Task
            Start and end positions.

        Raises
        ------
        InputError
            Naming the posture, the pair and its distance.
        """
        for label, q in task_postures(task):
            d = self.distances(q)[0]
            if d.size and d.min() < self.lower:
                k = int(np.argmin(d))
                raise InputError(
                    f"the {label} posture leaves {self.pair_label(k)} {1000 * d[k]:.1f} mm "
                    f"apart in the planner's shapes, less than the margin "
                    f"{1000 * self.geometry.margin:g} mm (+ {1000 * ALLOWANCE:g} mm); lower "
                    "[scene] margin, allow the pair or move the posture")


class MeshClearance(PointConstraint):
    """The clearance rows of a URDF arm in a scene, measured on its own geometry.

    One row per pair of bodies at every constraint point, like
    :class:`ClearanceConstraint`, but evaluated numerically rather than as CasADi
    expressions: coal's signed distance on the URDF's collision meshes (convex ones as
    their hulls, others as themselves while apart) and primitives, its gradient from the
    witness points (:class:`~strongarm.model.scene.exact.PairDistances`). The rows depend on
    x through the positions q only; :mod:`strongarm.nlp.pointwise` maps their q-gradient
    through the constant dq/dx of each point. Their curvature is left out of the Hessian.

    Parameters
    ----------
    robot : URDFRobot
    scene : Scene

    Attributes
    ----------
    geometry : ArmGeometry
    kind : str
        ``"clearance"``.
    lower : float
        Bound of a row (m): the scene's margin plus :data:`ALLOWANCE` (the rows themselves
        are in :data:`ROW_UNIT`).
    """

    kind = KIND
    kinds = (KIND,)
    stage = EXTERNAL
    external = True  # measured outside CasADi: see TrajectoryProblem._build

    def __init__(self, robot, scene):
        from ...model.scene.exact import CUTOFF, PairDistances

        self.geometry: ArmGeometry = arm_geometry(robot, scene)
        self.lower = self.geometry.margin + ALLOWANCE
        # measured exactly up to 5 cm beyond the margin at least (capped beyond)
        self.pairs = PairDistances(self.geometry, max(CUTOFF, self.geometry.margin + 0.05))

    @property
    def n_rows(self) -> int:
        """Rows per point: one per pair."""
        return len(self.geometry.pairs)

    @property
    def distance_function(self) -> ca.Function:
        """``q -> d``: the smoothed pair distances (m) as a CasADi function of the joint
        positions (rad), for other transcriptions (the direct baselines)."""
        return self._distances

    def bounds(self, task=None) -> tuple[list[float], list[float], list[tuple[str, int]]]:
        """Lower and upper bounds and kinds of the rows at one point (m).

        A pair that the task's start or end posture holds closer than ``margin +
        ALLOWANCE`` (but not closer than the margin: :meth:`check_postures`) is bounded by
        that distance: at rest there the certificate needs no room.

        Parameters
        ----------
        task : Task, optional
            The task whose postures may lower a pair's bound.
        """
        n = self.n_rows
        lower = np.full(n, self.lower)
        self.room = np.full(n, np.inf)  # how far the ends let refinement tighten a row (m)
        if task is not None and n:
            ends = self.distances(np.stack([task.start_position, task.end_position]))
            ends = ends.min(axis=0)
            lower = np.maximum(self.geometry.margin, np.minimum(lower, ends))
            self.room = np.maximum(ends - lower, 0.0)
        return (lower / ROW_UNIT).tolist(), [np.inf] * n, [(KIND, k) for k in range(n)]

    def tightening(self, shrink: float) -> np.ndarray:
        """Metres each row's distance is reduced by at safety factor ``shrink`` (<= 1):
        ``(1 - shrink)`` rows (:data:`ROW_UNIT`: a 5 % tighter torque limit goes with
        0.5 mm more clearance), but never more than the start and end postures leave above
        the row's bound (near them the motion cannot get further away)."""
        room = getattr(self, "room", None)
        cut = max(1.0 - float(shrink), 0.0) * ROW_UNIT
        return np.full(self.n_rows, cut) if room is None else np.minimum(cut, room)

    def evaluate(self, q: np.ndarray, shrink: float = 1.0, gradient: bool = False):
        """The rows (K, pairs), in :data:`ROW_UNIT`, at postures ``q`` (K, dof) and, with
        ``gradient``, their derivatives in q (K, pairs, dof).

        Parameters
        ----------
        q : ndarray
            Joint positions, one posture per row.
        shrink : float
            The refinement's safety factor (:meth:`tightening`).
        gradient : bool
            Also return the derivatives.
        """
        out = self.pairs.evaluate(q, gradient)
        d, G = out if gradient else (out, None)
        rows = (d - self.tightening(shrink)) / ROW_UNIT
        return (rows, G / ROW_UNIT) if gradient else rows

    def distances(self, q: np.ndarray) -> np.ndarray:
        """Pair distances (m) at postures ``q``: (K, pairs) for (K, dof).

        Parameters
        ----------
        q : ndarray
            Joint positions.
        """
        return self.pairs.evaluate(q)

    def rows(self, point: Point) -> Rows:
        """None symbolic: measured numerically (:meth:`evaluate`, :meth:`bounds`)."""
        raise NotImplementedError("MeshClearance rows are measured outside CasADi "
                                  "(evaluate, bounds)")

    def values(self, point: Point) -> Rows:
        """The numeric twin: the rows of :meth:`evaluate` (in :data:`ROW_UNIT`) at the
        postures ``point.q`` (K, dof), with the bounds of :meth:`bounds` without a task."""
        v = self.evaluate(np.atleast_2d(point.q), float(point.shrink))
        n = self.n_rows
        return Rows(list(v.T), [self.lower / ROW_UNIT] * n, [np.inf] * n,
                    [(KIND, k) for k in range(n)])

    pair_label = ClearanceConstraint.pair_label

    def name(self, kind, label, robot) -> str:
        return f"clearance {self.pair_label(label)}"

    def check_postures(self, task) -> None:
        """Refuse a task whose start or end posture is closer than the margin on the exact
        geometry (the planner's rows could not hold at t = 0 or T).

        Parameters
        ----------
        task : Task
            Start and end positions.

        Raises
        ------
        InputError
            Naming the posture, the pair and its distance.
        """
        margin = self.geometry.margin
        for label, q in task_postures(task):
            d = self.distances(q)[0]
            if d.size and d.min() < margin:
                k = int(np.argmin(d))
                raise InputError(
                    f"the {label} posture leaves {self.pair_label(k)} {1000 * d[k]:.1f} mm "
                    f"apart (coal, on the URDF's collision geometry), less than the margin "
                    f"{1000 * margin:g} mm; lower [scene] margin, allow the pair or move the "
                    "posture")

    def describe(self) -> dict:
        """Per arm body, how far the measured shape can stand off its mesh (m; a hull's
        excess, only where the hull penetrates: 0 when apart)."""
        return {"method": "coal signed distances with witness-point gradients",
                "hull_excess_m": self.pairs.excess_by_body()}


def point_constraints(problem) -> list:
    """The extra point-constraint kinds of ``problem`` (today: clearance, with a scene):
    exact mesh distances for a URDF arm, CasADi distances of capsules for the built-in
    planar arms (their shapes are capsules, so those distances are exact too)."""
    scene = getattr(problem.options, "scene", None)
    if scene is None:
        return []
    geo = arm_geometry(problem.robot, scene)
    c = ClearanceConstraint(problem.robot, scene) if geo.planar else \
        MeshClearance(problem.robot, scene)
    if not c.n_rows:
        return []
    return [c]


def task_postures(task) -> list[tuple[str, np.ndarray]]:
    """The task's postures that must be clear: start, end and every via posture."""
    vias = [(f"via {i + 1}", v.position) for i, v in enumerate(getattr(task, "via", ()))]
    return [("start", task.start_position), ("end", task.end_position), *vias]
