"""Signed distances on the arm's own geometry, with their gradients in the joint positions.

The planner's clearance rows of a URDF arm (:class:`strongarm.nlp.clearance.MeshClearance`)
are evaluated here, numerically, on the geometry objects of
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

import hashlib
import math
from dataclasses import dataclass

import numpy as np

from ...errors import InputError

CUTOFF = 0.06  # m: object pairs whose cheap bound exceeds this are not measured (> 50 mm)
CONVEX_TOL = 5e-4  # m: a mesh whose hull is this close to it is measured as its hull (cheaper)


@dataclass
class ObjectShape:
    """How one geometry object is measured.

    Attributes
    ----------
    shape : coal.CollisionGeometry
        What GJK/EPA sees: the primitive, or the mesh's convex hull.
    mesh : coal.CollisionGeometry or None
        The mesh itself, when it is not convex (measured while the hull is apart).
    joint : int
        Joint the object moves with (0: fixed).
    centre : ndarray
        Centre of its bounding sphere, in the object's frame (m).
    radius : float
        Radius of that sphere (m; inf for a half-space).
    excess : float
        How far the hull stands off the mesh at most (m; 0 for primitives), measured.
    """

    shape: object
    mesh: object | None
    joint: int
    centre: np.ndarray
    radius: float
    excess: float = 0.0
    triangles: np.ndarray | None = None  # (m, 3, 3) in the object's frame, non-convex meshes
    bvh: bool = False  # a mesh (its hull is then a lower bound only, the mesh exact)

    def contains(self, p: np.ndarray) -> bool:
        """Whether the point p (object frame) lies inside the (closed) mesh: its generalised
        winding number (the triangles' solid angles seen from p, summed, over 4 pi; van
        Oosterom & Strackee 1983) is about 1 inside and 0 outside."""
        if self.triangles is None:
            return False
        a, b, c = (self.triangles[:, i] - p for i in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
        num = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc
               + np.einsum("ij,ij->i", b, c) * la + np.einsum("ij,ij->i", c, a) * lb)
        return abs(float(np.sum(2.0 * np.arctan2(num, den))) / (4.0 * math.pi)) > 0.5


def _hull_excess(mesh, hull) -> float:
    """How far the hull's faces stand off the mesh at most (m): the distance to the mesh
    of each hull face's centre and edge midpoints (its vertices are mesh vertices)."""
    import coal

    V = np.asarray(hull.points(), float)
    faces = [hull.polygons(i) for i in range(hull.num_polygons)]
    tris = np.array([[f[0], f[1], f[2]] for f in faces], int)
    probe = np.concatenate([V[tris].mean(axis=1),
                            0.5 * (V[tris[:, 0]] + V[tris[:, 1]]),
                            0.5 * (V[tris[:, 1]] + V[tris[:, 2]]),
                            0.5 * (V[tris[:, 2]] + V[tris[:, 0]])])
    dot = coal.Sphere(1e-9)
    eye = coal.Transform3s()
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    worst = 0.0
    for p in probe:
        res.clear()
        d = coal.distance(mesh, eye, dot, coal.Transform3s(np.eye(3), p), req, res)
        worst = max(worst, d)
    return float(worst)


# per mesh (its vertices and triangle count): hull, sphere, excess, triangles -- the same
# meshes come back with every scene a process plans in (a warm world's robot)
_MESHES: dict[str, tuple] = {}


def object_shapes(geometry) -> list[ObjectShape]:
    """The measured shape of every object of a Pinocchio ``GeometryModel``.

    Parameters
    ----------
    geometry : pinocchio.GeometryModel
        The certificate's geometry (:attr:`ArmGeometry.geometry`).

    Returns
    -------
    list of ObjectShape
    """
    import coal

    out = []
    for o in geometry.geometryObjects:
        g = o.geometry
        joint = int(o.parentJoint)
        if isinstance(g, coal.Halfspace):
            out.append(ObjectShape(g, None, joint, np.zeros(3), math.inf))
            continue
        if isinstance(g, coal.BVHModelBase):
            V = np.asarray(g.vertices(), float)
            key = hashlib.sha1(V.tobytes() + np.int64(g.num_tris).tobytes()).hexdigest()
            known = _MESHES.get(key)
            if known is None:  # the hull, its excess, the triangles: once per mesh
                c = 0.5 * (V.min(axis=0) + V.max(axis=0))
                r = float(np.max(np.linalg.norm(V - c, axis=1)))
                g.buildConvexHull(True, "Qt")
                hull = g.convex
                excess = _hull_excess(g, hull)
                tris = None if excess <= CONVEX_TOL else V[np.array(
                    [[t[0], t[1], t[2]] for t in (g.tri_indices(i) for i in range(g.num_tris))],
                    int)]
                known = _MESHES[key] = (hull, c, r, excess, tris)
            hull, c, r, excess, tris = known
            out.append(ObjectShape(hull, None if excess <= CONVEX_TOL else g, joint, c, r,
                                   excess, tris, bvh=True))
            continue
        if isinstance(g, coal.Box):
            r = float(np.linalg.norm(g.halfSide))
        elif isinstance(g, coal.Sphere):
            r = float(g.radius)
        elif isinstance(g, coal.Capsule):
            r = float(g.radius + g.halfLength)
        elif isinstance(g, coal.Cylinder):
            r = math.hypot(g.radius, g.halfLength)
        else:
            raise InputError(f"collision object {o.name!r}: {type(g).__name__} is not "
                             "supported by the scene (boxes, spheres, cylinders, capsules, "
                             "meshes)")
        out.append(ObjectShape(g, None, joint, np.zeros(3), r))
    return out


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
