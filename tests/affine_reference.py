"""q = A x + b at sample points, from CasADi's own Jacobian of the problem's q.

``PointwiseNLP._affine`` reads A and b off the spline rows (the external clearance rows
need them); the tests compare it with this, which differentiates the problem's symbolic
q instead (``TrajectoryProblem._q_point``)."""

from __future__ import annotations

import casadi as ca
import numpy as np


def casadi_affine(problem, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A (K, dof, n_x) and b (K, dof) of q at the points whose spline rows are the
    columns of ``rows``."""
    xs, rs = ca.SX.sym("x", problem.n_x), ca.SX.sym("rows", rows.shape[0])
    q = problem._q_point(xs, rs)
    affine = ca.Function("q_affine", [rs], [ca.densify(ca.jacobian(q, xs)),
                                             ca.substitute(q, xs, 0 * xs)])
    A, b = affine.map(rows.shape[1])(rows)
    A = np.asarray(A).reshape(-1, rows.shape[1], problem.n_x).transpose(1, 0, 2)
    return A, np.asarray(b).T
