"""Signed distances on the arm's own geometry, with their gradients in the joint positions.

The planner's clearance rows of a URDF arm
(:class:`strongarm.nlp.constraints.clearance.MeshClearance`) are evaluated here,
numerically, on the geometry objects of
:attr:`strongarm.model.scene.arm.ArmGeometry.geometry` -- the URDF's collision meshes and
primitives, the payload's shape and the obstacles -- with coal, in the manner of TrajOpt
(Schulman et al., "Motion planning with sequential convex optimization and convex
collision checking", IJRR 2014): the distance of a pair and the gradient of that distance
from its witness points, ``dd/dq = n . (J_b(p_b) - J_a(p_a))`` (n the unit normal from a to
b, J the translational Jacobian of a point fixed on each body, from Pinocchio).

Which shape of a mesh is measured:

* a **convex** mesh (its convex hull lies within :data:`CONVEX_TOL` of it: the Panda's
  collision meshes) is measured as its hull: coal's GJK/EPA gives the signed distance,
  penetration included, equal to the mesh distance;
* a **non-convex** mesh (the UR5's upper arm: its hull bridges the elbow by 37 mm) is
  measured on the mesh itself while its hull is apart from the other body but within
  :data:`CUTOFF` of it (coal's exact mesh distance, >= 0), by its hull's distance beyond
  that (a lower bound, far from any margin), and by its hull's signed distance when the
  hull penetrates (a negative number, as the mesh may be touching: a direction out of
  contact, never an overstatement of the distance).

So the planner's distance never exceeds coal's on the meshes, and equals it when the
bodies are apart. A cheap broad phase comes first: bounding spheres give a lower bound of
every object pair's distance, and only pairs whose bound is below :data:`CUTOFF` get
coal's distance. Every value is capped at the cutoff, far above any margin: a pair is
then continuous where the broad phase hands it over, and a far pair is an inactive
constant. The cost therefore grows with the pairs that come near, not with the clutter.
"""

from __future__ import annotations

import math

import numpy as np

from .shapes import CONVEX_TOL, ObjectShape, object_shapes  # noqa: F401 - re-exported

CUTOFF = 0.06  # m: object pairs whose cheap bound exceeds this are not measured (> 50 mm)


class PairDistances:
    """Signed distance (m) of every checked body pair of an :class:`ArmGeometry`, and its
    gradient in q (see the module docstring), batched through
    :class:`~strongarm.model.scene.batch.GeometryBatch` (compiled).

    Parameters
    ----------
    geo : ArmGeometry
        Bodies, pairs and the geometry objects.
    cutoff : float
        Object pairs whose cheap lower bound exceeds this (m) are not measured; the value
        is capped there (bounding spheres, world boxes).

    Attributes
    ----------
    n_rows : int
        Body pairs (one row each).
    shapes : list of ObjectShape
    exact_calls : int
        coal distance evaluations so far.
    """

    def __init__(self, geo, cutoff: float = CUTOFF):
        from .batch import geometry_batch

        self.geo = geo
        self.cutoff = float(cutoff)
        self.batch = batch = geometry_batch(geo)
        self.shapes = batch.shapes
        self.model = geo.model
        self.dof = self.model.nv
        self.n_rows = len(geo.pairs)
        self.row, self.a, self.b = batch.pair_row, batch.pair_a, batch.pair_b
        self.joint = batch.joint
        # pairs with a non-convex mesh: measured on the mesh itself near contact
        self.nonconvex = ~batch.convex
        self.exact_calls = 0

    def _measure(self, P, k, e, witness: bool):
        """Distances (and witnesses (M, 3, 3)) of object pairs ``e`` at rows ``k`` of P:
        the hull layer, and for a non-convex mesh within the cutoff the mesh itself while
        apart (the hull when both touch, or one lies wholly inside the other)."""
        b = self.batch
        d, W = b.distances(P, k, self.a[e], self.b[e], "hull", witness)
        self.exact_calls += d.size
        sel = np.flatnonzero(self.nonconvex[e] & (d <= self.cutoff))
        if sel.size:
            # the mesh's witness points always: the inside test needs them
            dm, Wm = b.distances(P, k[sel], self.a[e[sel]], self.b[e[sel]], "exact", True)
            self.exact_calls += sel.size
            for n, i in enumerate(sel.tolist()):
                if d[i] <= 0 < dm[n] and self._inside(int(self.a[e[i]]), int(self.b[e[i]]),
                                                      P[k[i]], Wm[n]):
                    dm[n] = d[i]  # wholly inside: no surface touches, the hull says how deep
                    if witness:
                        Wm[n] = W[i]
            use = (dm > 0) | (d[sel] > 0)  # the mesh while apart; the hull in contact
            d[sel[use]] = dm[use]
            if witness:
                W[sel[use]] = Wm[use]
        if witness:
            W = self._normalised(W)
        return d, W

    def _inside(self, x: int, y: int, placed: np.ndarray, w: np.ndarray) -> bool:
        """Whether one object lies wholly inside the other's non-convex mesh, given that
        their surfaces are apart (``w``: the mesh distance's witness points)."""
        from .batch import GeometryBatch

        R, t = GeometryBatch.rotations(placed[None])
        for mesh, point in ((x, w[1]), (y, w[0])):
            shape = self.shapes[mesh]
            if shape.triangles is not None:
                Rm, tm = R[0, mesh], t[0, mesh]
                if shape.contains(Rm.T @ (np.asarray(point, float) - tm)):
                    return True
        return False

    @staticmethod
    def _normalised(W: np.ndarray) -> np.ndarray:
        """Unit normals from a to b; coincident witness points: any unit direction."""
        n = np.linalg.norm(W[:, 2], axis=1)
        bad = ~(n > 0)
        if bad.any():
            u = W[bad, 1] - W[bad, 0]
            nu = np.linalg.norm(u, axis=1)
            W[bad, 2] = np.where(nu[:, None] > 0, u / np.maximum(nu, 1e-300)[:, None],
                                 [0.0, 0.0, 1.0])
            n[bad] = 1.0
        W[:, 2] /= n[:, None]
        return W

    @staticmethod
    def _gradients(J, origin, px, py, n) -> np.ndarray:
        """d/dq of n . (p_y - p_x) for points p_x, p_y fixed to the joints whose Jacobians
        (world-aligned at their origins) are J = (Jx, Jy), each (r, 6, dof), with origins
        (ox, oy): n . Jv + (r x n) . Jw at each point."""
        def term(Jj, o, p):
            rn = np.cross(p - o, n)
            return np.einsum("ri,rij->rj", n, Jj[:, :3]) + np.einsum("ri,rij->rj", rn, Jj[:, 3:])

        return term(J[1], origin[1], py) - term(J[0], origin[0], px)

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, Q: np.ndarray, gradient: bool = False):
        """Row values (K, n_rows) at postures ``Q`` (K, dof) and, with ``gradient``, their
        derivatives (K, n_rows, dof).

        Parameters
        ----------
        Q : ndarray
            Joint positions (rad or m), one posture per row.
        gradient : bool
            Also return d(row)/dq.
        """
        Q = np.atleast_2d(np.asarray(Q, float))
        K, m, Pn = Q.shape[0], self.n_rows, self.row.size
        D = np.full((K, m), math.inf)
        G = np.zeros((K, m, self.dof)) if gradient else None
        if not m or not K:
            return (D, G) if gradient else D
        b = self.batch
        P = b.place(Q)
        val = b.cheap_bounds(P, self.a, self.b)  # (K, object pairs)
        near_k, near_e = np.nonzero(val <= self.cutoff)
        wit = None
        if near_k.size:
            d, wit = self._measure(P, near_k, near_e, gradient)
            val[near_k, near_e] = d
        # each row: its smallest object pair
        order = np.lexsort((val, np.broadcast_to(self.row, (K, Pn))), axis=1)
        rows_sorted = self.row[order]
        first = np.ones((K, Pn), bool)
        first[:, 1:] = rows_sorted[:, 1:] != rows_sorted[:, :-1]
        kk, pos = np.nonzero(first)
        src = order[kk, pos]  # object pair giving row rows_sorted[kk, pos] at posture kk
        rr = rows_sorted[kk, pos]
        # capped at the cutoff: a pair's value is continuous where the broad phase hands it
        # from its bound to coal's distance (or the mesh's to its hull's), and far pairs
        # are constants (inactive rows)
        far = val[kk, src] >= self.cutoff
        D[kk, rr] = np.minimum(val[kk, src], self.cutoff)
        if not gradient:
            return D
        at = np.full((K, Pn), -1)
        if near_k.size:
            at[near_k, near_e] = np.arange(near_k.size)
        hit = at[kk, src]
        use = (hit >= 0) & ~far  # measured by coal: its witness points and normal
        if use.any():
            _, tj, Jj = b.joints(Q, True)
            w = wit[hit[use]]
            k_, s_ = kk[use], src[use]
            ja, jb = self.joint[self.a[s_]], self.joint[self.b[s_]]
            G[k_, rr[use]] = self._gradients((Jj[k_, ja], Jj[k_, jb]), (tj[k_, ja], tj[k_, jb]),
                                             w[:, 0], w[:, 1], w[:, 2])
        return D, G

    def excess_by_body(self) -> dict[str, float]:
        """Per arm body with meshes, how far its convex hull stands off the mesh (m): the
        planner's distance error where a hull penetrates (0 when apart)."""
        out = {}
        for body in self.geo.bodies:
            if body.obstacle:
                continue
            ex = [self.shapes[o].excess for o in body.objects]
            if ex:
                out[body.name] = max(ex)
        return out
