"""Lines and via points as NLP rows: the tool's straight retreat and approach, and the
postures the motion passes through.

Where they sit in time. A task with a retreat gets a knot of every joint at
``s = LINE_SHARE`` (normalised time t/T), one with an approach at ``1 - LINE_SHARE``, the
other knots evenly between (:func:`line_breaks`): the first piece of every joint's spline
is the retreat, the last the approach, and the swing happens between. T is the
optimiser's, so the time of the lift is too.

Rows (CasADi, exact derivatives, among the NLP's rows after the points'), at
:data:`LINE_POINTS` times evenly spread over the line's piece (t = 0 itself is the pose):

* ``line``: the two components of the frame origin's offset normal to the line, each
  within ``LINE_ROOM * tolerance / sqrt(2)`` (the square inside the round tube: smooth
  rows, where a norm's kink at 0 defeats a linearised step);
* ``line_angle``: the three components of the skew part of ``R0^T R`` (a vector of
  length ``sin theta``, theta the angle between the frame's orientation and the pose's),
  each within ``sin(LINE_ROOM * angle_tolerance) / sqrt(3)``, and ``cos theta >= 0`` so
  that the sine speaks for the angle;
* ``line_progress``: at the piece's end the frame has travelled at least ``distance``
  along the line (over ``distance``, >= 1).

The remaining ``1 - LINE_ROOM`` of each tolerance is the verification's room between its
samples (:mod:`strongarm.certify.geometric`).

With ``free_end`` (a redundant arm's end pose: :class:`~strongarm.nlp.problem.ProblemOptions`),
the end posture is a variable and ``end_pose`` rows (equalities, in mm and mrad) hold the
frame at the pose: position and the skew part of ``R*^T R``, with ``cos theta >= 0``.
The pose's null space is then the optimiser's.

A via posture holds one interior knot of every joint to it (``via``: linear equalities,
rad): the i-th of m vias takes the knot at about ``(i + 1) / (m + 1)`` of the knots left
between the lines (:func:`via_knots`), so its time is ``s_k T``, T the optimiser's.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .base import MotionConstraint, Rows

LINE_SHARE = 0.15  # normalised time of the retreat's (and the approach's) piece
LINE_POINTS = 6  # rows of each kind per line
LINE_ROOM = 0.5  # of each tolerance, what the NLP's rows may use
POSE_UNIT = 1e-3  # m and rad: the end pose's rows with a free end posture, in mm and mrad


def line_breaks(task, n_splines: int) -> tuple[float, ...] | None:
    """Interior knot times (normalised) for a task with lines: one at
    :data:`LINE_SHARE` after the start (retreat), one before the end (approach), the
    rest evenly between; None without lines."""
    if task.retreat is None and task.approach is None:
        return None
    a = LINE_SHARE if task.retreat is not None else 0.0
    b = 1.0 - LINE_SHARE if task.approach is not None else 1.0
    need = 1 + (task.retreat is not None) + (task.approach is not None)
    if n_splines < need:
        raise ValueError(f"a retreat and an approach need a spline piece each and one "
                         f"between: n_splines >= {need}, got {n_splines}")
    inner = n_splines - need  # knots strictly between the lines' knots
    mids = list(np.linspace(a, b, inner + 2)[1:-1]) if inner else []
    ks = ([a] if task.retreat is not None else []) + mids + \
        ([b] if task.approach is not None else [])
    return tuple(float(v) for v in ks)


def via_knots(task, knot_s: np.ndarray) -> list[int]:
    """Index of the knot (into ``knot_s``, the common interior knot times) that holds
    each via posture: evenly among the knots between the lines'."""
    m = len(task.via)
    if not m:
        return []
    lo = 1 if task.retreat is not None else 0
    hi = len(knot_s) - (1 if task.approach is not None else 0)
    free = list(range(lo, hi))
    if len(free) < m:
        raise ValueError(f"{m} via point(s) need as many knots between the lines, there are "
                         f"{len(free)}: raise n_splines to at least "
                         f"{len(knot_s) + 1 + m - len(free)}")
    return [free[int(np.floor((i + 1) * len(free) / (m + 1)))] if m < len(free)
            else free[i] for i in range(m)]


def _normals(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors normal to ``d`` and to each other."""
    a = np.eye(3)[int(np.argmin(np.abs(d)))]
    e1 = np.cross(d, a)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(d, e1)


def _line_rows(problem, fk_fn, q_at, pose, line, end: str):
    """Rows, bounds and kinds of one line (see the module notes)."""
    d = line.direction
    p0, R0 = pose.position, pose.rotation
    tol = LINE_ROOM * line.tolerance
    ang = LINE_ROOM * line.angle_tolerance
    if end == "start":
        s = LINE_SHARE * np.arange(1, LINE_POINTS + 1) / LINE_POINTS
        s_end, sign = s[-1], 1.0
    else:
        s = 1.0 - LINE_SHARE * np.arange(1, LINE_POINTS + 1) / LINE_POINTS
        s_end, sign = s[-1], -1.0  # the approach arrives along d: before it, behind p0
    rows, lo, hi, kinds = [], [], [], []
    label = "retreat" if end == "start" else "approach"
    # the offset's components along two axes normal to the line, and the rotation's
    # skew vector: smooth rows (a norm has a kink at 0 that a linearised step cannot
    # follow), each held to the box inscribed in the round bound
    e1, e2 = _normals(d)
    box_p = tol / np.sqrt(2.0)
    box_a = np.sin(ang) / np.sqrt(3.0)
    for k, sk in enumerate(s):
        R, p = fk_fn(q_at(sk))
        off = p - ca.DM(p0)
        for axis in (e1, e2):
            rows.append(ca.dot(ca.DM(axis), off) / box_p)
            lo.append(-1.0)
            hi.append(1.0)
            kinds.append(("line", f"{label} {k}"))
        D = ca.mtimes(ca.DM(R0.T), R)
        w = ca.vertcat(D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]) / 2
        for i in range(3):  # |w| = sin(theta)
            rows.append(w[i] / box_a)
            lo.append(-1.0)
            hi.append(1.0)
            kinds.append(("line_angle", f"{label} {k}"))
        rows.append((ca.trace(D) - 1.0) / 2.0)  # cos(theta) >= 0: sin is the angle's
        lo.append(0.0)
        hi.append(np.inf)
        kinds.append(("line_angle", f"{label} {k} side"))
        if sk == s_end:
            rows.append(sign * ca.dot(ca.DM(d), p - ca.DM(p0)) / line.distance)
            lo.append(1.0)
            hi.append(np.inf)
            kinds.append(("line_progress", label))
    return rows, lo, hi, kinds


def geometric_rows(problem, vx, T) -> tuple[list, list, list, list]:
    """The line and via rows of ``problem`` as CasADi expressions of the decision vector.

    Parameters
    ----------
    problem : TrajectoryProblem
        Its task's retreat, approach and via points.
    vx : list of casadi.MX
        Per joint, ``v = [q0, knots, qT, T qd0, T qdT]`` (see the problem's ``_v_expr``).
    T : casadi.MX
        The duration (s).

    Returns
    -------
    rows, lower, upper, kinds : lists
        One entry per row (``kinds``: ``(kind, label)``).
    """
    task = problem.task
    rows, lo, hi, kinds = [], [], [], []
    free_end = getattr(problem, "free_end", False)
    if task.retreat is None and task.approach is None and not task.via and not free_end:
        return rows, lo, hi, kinds

    def q_at(s: float):
        return ca.vertcat(*[ca.mtimes(ca.DM(b.rows([s], 0)), v)
                            for b, v in zip(problem.bases, vx, strict=True)])

    from ...model.frames import FrameKinematics

    for line, pose, end in ((task.retreat, task.start_pose, "start"),
                            (task.approach, task.end_pose, "end")):
        if line is None:
            continue
        kin = FrameKinematics(problem.robot, pose.frame)
        qs = ca.SX.sym("q", problem.robot.dof)
        fk = ca.Function("frame_pose", [qs], list(kin.symbolic(qs)))
        r, lo_, hi_, k_ = _line_rows(problem, fk, q_at, pose, line, end)
        rows += r
        lo += lo_
        hi += hi_
        kinds += k_
    if free_end:  # the end posture's variables held to the end pose
        pose = task.end_pose
        kin = FrameKinematics(problem.robot, pose.frame)
        qs = ca.SX.sym("q", problem.robot.dof)
        R, p = (ca.Function("frame_pose", [qs], list(kin.symbolic(qs)))(q_at(1.0)))
        for i in range(3):
            rows.append((p[i] - float(pose.position[i])) / POSE_UNIT)
            lo.append(0.0)
            hi.append(0.0)
            kinds.append(("end_pose", f"position {'xyz'[i]}"))
        D = ca.mtimes(ca.DM(pose.rotation.T), R)
        w = ca.vertcat(D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]) / 2
        for i in range(3):
            rows.append(w[i] / POSE_UNIT)
            lo.append(0.0)
            hi.append(0.0)
            kinds.append(("end_pose", f"rotation {'xyz'[i]}"))
        rows.append((ca.trace(D) - 1.0) / 2.0)  # the branch with theta = 0, not pi
        lo.append(0.0)
        hi.append(np.inf)
        kinds.append(("end_pose", "side"))
    if task.via:
        common = problem.knot_s()
        for i, k in enumerate(via_knots(task, common)):
            s = float(common[k])
            q = q_at(s)
            for j in range(problem.robot.dof):
                rows.append(q[j] - float(task.via[i].position[j]))
                lo.append(0.0)
                hi.append(0.0)
                kinds.append(("via", f"via {i + 1} joint {j}"))
    return rows, lo, hi, kinds


class GeometricConstraint(MotionConstraint):
    """The task's lines, via postures and (with ``free_end``) end pose as rows of the
    decision vector (see the module notes). Their certificate is Pinocchio's forward
    kinematics on a dense grid (:func:`strongarm.certify.geometric.check_geometry`), not
    these rows: :meth:`excess` is empty."""

    kinds = ("line", "line_angle", "line_progress", "via", "end_pose")

    @staticmethod
    def applies(problem) -> bool:
        """Whether ``problem``'s task (or its free end posture) has any such rows."""
        task = problem.task
        return bool(task.retreat is not None or task.approach is not None or task.via
                    or getattr(problem, "free_end", False))

    def rows(self, problem, v, duration) -> Rows:
        rows, lo, hi, kinds = geometric_rows(problem, v, duration)
        # one block: the rows as the NLP has always stacked them
        return Rows([ca.vertcat(*rows)] if rows else [], lo, hi, kinds)

    def name(self, kind, label, robot) -> str:
        if kind == "via":
            return " ".join(str(label).split()[:2])
        if kind == "end_pose":
            return "the end pose"
        which = str(label).split()[0]
        return f"the {which} line" + (" (its orientation)" if kind == "line_angle" else "")


def via_times(problem) -> list[float]:
    """Normalised times of the knots that hold the via postures (in order)."""
    return [float(problem.knot_s()[k]) for k in via_knots(problem.task, problem.knot_s())]
