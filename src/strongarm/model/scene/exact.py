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
  measured on the mesh itself while its hull is apart from the other body (coal's exact
  mesh distance, >= 0), and by its hull's signed distance when the hull penetrates (a
  negative number, as the mesh may be touching: a direction out of contact, never an
  overstatement of the distance).

So the planner's distance never exceeds coal's on the meshes, and equals it when the
bodies are apart. A cheap broad phase comes first: bounding spheres give a lower bound of
every object pair's distance, and only pairs whose bound is below :data:`CUTOFF` get
coal's distance; the others contribute that bound (with its gradient), which is far above
any margin, so the rows it sets are inactive. The cost therefore grows with the pairs that
come near, not with the clutter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InputError

CUTOFF = 0.1  # m: object pairs whose bounding spheres are this far apart are not measured
CONVEX_TOL = 2e-4  # m: a mesh whose hull is this close to it is measured as its hull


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
            c = 0.5 * (V.min(axis=0) + V.max(axis=0))
            r = float(np.max(np.linalg.norm(V - c, axis=1)))
            g.buildConvexHull(True, "Qt")
            hull = g.convex
            excess = _hull_excess(g, hull)
            out.append(ObjectShape(hull, None if excess <= CONVEX_TOL else g, joint, c, r,
                                   excess))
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
    gradient in q (see the module docstring).

    Parameters
    ----------
    geo : ArmGeometry
        Bodies, pairs and the geometry objects.
    cutoff : float
        Object pairs whose bounding spheres are farther apart than this (m) are not
        measured; their bound stands in.

    Attributes
    ----------
    n_rows : int
        Body pairs (one row each).
    shapes : list of ObjectShape
    """

    def __init__(self, geo, cutoff: float = CUTOFF):
        import coal
        import pinocchio as pin

        self.geo = geo
        self.cutoff = float(cutoff)
        self.model = geo.model
        self.data = geo.model.createData()
        self.gm = geo.geometry
        self.gdata = pin.GeometryData(self.gm)
        self.shapes = object_shapes(self.gm)
        self.dof = self.model.nv
        rows, a_, b_ = [], [], []
        for k, (i, j) in enumerate(geo.pairs):
            for a in geo.bodies[i].objects:
                for b in geo.bodies[j].objects:
                    rows.append(k)
                    a_.append(a)
                    b_.append(b)
        self.n_rows = len(geo.pairs)
        self.row, self.a, self.b = np.array(rows, int), np.array(a_, int), np.array(b_, int)
        self.centre = np.array([s.centre for s in self.shapes]).reshape(-1, 3)
        self.radius = np.array([s.radius for s in self.shapes])
        planes = [isinstance(s.shape, coal.Halfspace) for s in self.shapes]
        self.plane = np.array(planes, bool)
        self.plane_n = np.array([np.asarray(s.shape.n, float) if p else np.zeros(3)
                                 for s, p in zip(self.shapes, planes, strict=True)]
                                ).reshape(-1, 3)
        self.plane_d = np.array([float(s.shape.d) if p else 0.0
                                 for s, p in zip(self.shapes, planes, strict=True)])
        self._fn = {}
        self._req = coal.DistanceRequest()
        self._res = coal.DistanceResult()
        self.exact_calls = 0

    # ------------------------------------------------------------------ pieces
    def _functor(self, x, y, which: str):
        import coal

        key = (x, y, which)
        fn = self._fn.get(key)
        if fn is None:
            sx = self.shapes[x].mesh if which[0] == "m" else self.shapes[x].shape
            sy = self.shapes[y].mesh if which[1] == "m" else self.shapes[y].shape
            fn = self._fn[key] = coal.ComputeDistance(sx, sy)
        return fn

    def _measure(self, x: int, y: int, Tx, Ty):
        """(distance, point on x, point on y, normal x -> y), world frame."""
        sx, sy = self.shapes[x], self.shapes[y]
        res = self._res
        res.clear()
        d = self._functor(x, y, "hh")(Tx, Ty, self._req, res)
        self.exact_calls += 1
        if d > 0 and (sx.mesh is not None or sy.mesh is not None):
            res.clear()
            d = self._functor(x, y, ("m" if sx.mesh is not None else "h")
                              + ("m" if sy.mesh is not None else "h"))(Tx, Ty, self._req, res)
            self.exact_calls += 1
        p1, p2 = np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2())
        n = np.array(res.normal)
        nn = np.linalg.norm(n)
        if not nn > 0:  # coincident witness points: any unit direction between them
            n = p2 - p1
            nn = np.linalg.norm(n)
            n = n / nn if nn > 0 else np.array([0.0, 0.0, 1.0])
        else:
            n = n / nn
        return float(d), p1, p2, n

    def _joint_jacobians(self) -> tuple[np.ndarray, np.ndarray]:
        """Every joint's Jacobian (njoints, 6, dof), world-aligned at its origin, and the
        origins (njoints, 3); joint 0 (the base) has none. After computeJointJacobians."""
        import pinocchio as pin

        nj = self.model.njoints
        J = np.zeros((nj, 6, self.dof))
        for j in range(1, nj):
            J[j] = pin.getJointJacobian(self.model, self.data, j,
                                        pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return J, np.array([M.translation for M in self.data.oMi])

    def _gradients(self, J, origin, jx, jy, px, py, n) -> np.ndarray:
        """d/dq of n . (p_y - p_x) for points p_x, p_y fixed to joints jx, jy (arrays over
        rows): n . Jv + (r x n) . Jw at each point, r from the joint's origin."""
        def term(j, p):
            r = p - origin[j]
            rn = np.cross(r, n)
            return np.einsum("ri,rij->rj", n, J[j, :3]) + np.einsum("ri,rij->rj", rn, J[j, 3:])

        return term(jy, py) - term(jx, px)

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
        import coal
        import pinocchio as pin

        Q = np.atleast_2d(np.asarray(Q, float))
        K, m = Q.shape[0], self.n_rows
        D = np.full((K, m), math.inf)
        G = np.zeros((K, m, self.dof)) if gradient else None
        if not m:
            return (D, G) if gradient else D
        pl_a, pl_b = self.plane[self.a], self.plane[self.b]
        for k in range(K):
            q = Q[k]
            if gradient:
                pin.computeJointJacobians(self.model, self.data, q)
            else:
                pin.forwardKinematics(self.model, self.data, q)
            pin.updateGeometryPlacements(self.model, self.data, self.gm, self.gdata)
            oMg = self.gdata.oMg
            R = np.array([M.rotation for M in oMg])
            t = np.array([M.translation for M in oMg])
            cw = np.einsum("kij,kj->ki", R, self.centre) + t
            ca_, cb_ = cw[self.a], cw[self.b]
            lb = np.linalg.norm(ca_ - cb_, axis=1) - self.radius[self.a] - self.radius[self.b]
            # half-spaces: the signed height of the other sphere's centre, less its radius
            if pl_b.any():
                nb, db = self.plane_n[self.b], self.plane_d[self.b]
                lb = np.where(pl_b, np.einsum("ij,ij->i", nb, ca_) - db - self.radius[self.a],
                              lb)
            if pl_a.any():
                na, da = self.plane_n[self.a], self.plane_d[self.a]
                lb = np.where(pl_a, np.einsum("ij,ij->i", na, cb_) - da - self.radius[self.b],
                              lb)
            near = lb <= self.cutoff
            best = np.full(m, math.inf)
            arg: list = [None] * m
            for e in np.flatnonzero(~near):  # far: the sphere bound stands in
                r = self.row[e]
                if lb[e] < best[r]:
                    best[r] = lb[e]
                    arg[r] = ("far", e)
            Ts = {}
            for e in np.flatnonzero(near):
                x, y, r = int(self.a[e]), int(self.b[e]), int(self.row[e])
                for o in (x, y):
                    if o not in Ts:
                        Ts[o] = coal.Transform3s(R[o], t[o])
                d, p1, p2, n = self._measure(x, y, Ts[x], Ts[y])
                if d < best[r]:
                    best[r] = d
                    arg[r] = ("near", e, p1, p2, n)
            D[k] = best
            if not gradient:
                continue
            rows = [r for r in range(m) if arg[r] is not None]
            if not rows:
                continue
            jac, origin = self._joint_jacobians()
            px, py, nn, ix, iy = [], [], [], [], []
            for r in rows:
                info = arg[r]
                e = info[1]
                x, y = int(self.a[e]), int(self.b[e])
                if info[0] == "near":
                    a_pt, b_pt, n = info[2], info[3], info[4]
                elif pl_b[e]:  # the normal from a towards the half-space is -n
                    n, a_pt, b_pt = -self.plane_n[y], ca_[e], ca_[e]
                elif pl_a[e]:
                    n, a_pt, b_pt = self.plane_n[x], cb_[e], cb_[e]
                else:
                    u = cb_[e] - ca_[e]
                    n, a_pt, b_pt = u / max(np.linalg.norm(u), 1e-12), ca_[e], cb_[e]
                px.append(a_pt)
                py.append(b_pt)
                nn.append(n)
                ix.append(self.shapes[x].joint)
                iy.append(self.shapes[y].joint)
            G[k, rows] = self._gradients(jac, origin, np.array(ix), np.array(iy),
                                         np.array(px), np.array(py), np.array(nn))
        return (D, G) if gradient else D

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
