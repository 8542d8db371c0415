"""The certificate's exact geometry of an arm in its scene: every body placed with Pinocchio's
kinematics and measured with coal (bounding spheres, convex hulls, exact meshes and
penetration depth), and the joint-speed coefficients of a pair's relative motion. Built once
per :class:`~strongarm.model.scene.arm.ArmGeometry` (:func:`certifier`)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..model.scene.arm import ArmGeometry


# ---------------------------------------------------------------------- geometry
class Certifier:
    """Coal objects, bounding spheres, hulls and speed coefficients of one geometry."""

    def __init__(self, geo: ArmGeometry):
        import coal
        import pinocchio as pin

        self.geo = geo
        self.model = geo.model
        self.data = geo.model.createData()
        self.gm = geo.geometry
        self.gdata = pin.GeometryData(self.gm)
        objs = list(self.gm.geometryObjects)
        self.n_obj = len(objs)
        self.shapes = [o.geometry for o in objs]
        self.joint = [int(o.parentJoint) for o in objs]
        self.centre = np.zeros((self.n_obj, 3))  # bounding sphere, in the object's frame
        self.radius = np.zeros(self.n_obj)
        self.hull: list = [None] * self.n_obj
        self.plane: list = [None] * self.n_obj  # (normal, offset) of a half-space
        extent = np.zeros(self.n_obj)  # max distance of the object's points from its joint
        for k, (o, g) in enumerate(zip(objs, self.shapes, strict=True)):
            M = o.placement
            if isinstance(g, coal.Halfspace):
                self.plane[k] = (np.asarray(g.n, float), float(g.d))
                self.radius[k] = math.inf
                continue
            if isinstance(g, coal.BVHModelBase):
                V = np.asarray(g.vertices(), float)
                lo, hi = V.min(axis=0), V.max(axis=0)
                c = 0.5 * (lo + hi)
                self.centre[k], self.radius[k] = c, float(np.max(np.linalg.norm(V - c, axis=1)))
                try:
                    g.buildConvexHull(True, "Qt")
                    self.hull[k] = g.convex
                except Exception:  # no hull: the sphere bound, then the exact distance
                    self.hull[k] = None
                world = V @ M.rotation.T + M.translation
                extent[k] = float(np.max(np.linalg.norm(world, axis=1)))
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
                                 "supported by the clearance check")
            self.radius[k] = r
            extent[k] = float(np.linalg.norm(M.translation)) + r
        self.extent = extent
        # link length between each joint's origin and its parent's (revolute: constant)
        self.parent = [int(self.model.parents[i]) for i in range(self.model.njoints)]
        self.step = [0.0] + [float(np.linalg.norm(self.model.jointPlacements[i].translation))
                             for i in range(1, self.model.njoints)]
        from ..model.scene.kinematics import joint_axes

        self.kinds = ["-"] + [k for k, _ in joint_axes(self.model)]

    def chain(self, j: int) -> list[int]:
        """Joints from j up to (not including) the base, j first."""
        out = []
        while j > 0:
            out.append(j)
            j = self.parent[j]
        return out

    def coefficients(self, a: int, b: int, q_max: np.ndarray) -> np.ndarray:
        """Per joint (index 0..dof-1), the factor on |qd_i| in the bound on the speed of
        object b's points relative to object a (m/rad, or 1 for a prismatic joint)."""
        coef = np.zeros(self.model.njoints - 1)
        ca_, cb = self.chain(self.joint[a]), self.chain(self.joint[b])
        common = set(ca_) & set(cb)
        for obj, ch in ((a, ca_), (b, cb)):
            reach = self.extent[obj]  # from the object's own joint outwards
            for i in ch:  # j first, walking towards the base
                if i in common:
                    break
                coef[i - 1] += 1.0 if self.kinds[i] == "P" else reach
                # moving to the parent joint's origin: the link between them
                reach += self.step[i] + (q_max[i - 1] if self.kinds[i] == "P" else 0.0)
        return coef

    def place(self, q: np.ndarray) -> list:
        """coal transforms of every object at posture q."""
        import coal
        import pinocchio as pin

        pin.forwardKinematics(self.model, self.data, np.asarray(q, float))
        pin.updateGeometryPlacements(self.model, self.data, self.gm, self.gdata)
        return [coal.Transform3s(M.rotation.copy(), M.translation.copy())
                for M in self.gdata.oMg]

    def centres(self, Q: np.ndarray) -> np.ndarray:
        """World centres (K, n_obj, 3) of every object's bounding sphere at postures Q."""
        import pinocchio as pin

        Q = np.atleast_2d(np.asarray(Q, float))
        out = np.empty((Q.shape[0], self.n_obj, 3))
        for k, q in enumerate(Q):
            pin.forwardKinematics(self.model, self.data, q)
            pin.updateGeometryPlacements(self.model, self.data, self.gm, self.gdata)
            R = np.array([M.rotation for M in self.gdata.oMg])
            t = np.array([M.translation for M in self.gdata.oMg])
            out[k] = np.einsum("oij,oj->oi", R, self.centre) + t
        return out

    def sphere_bounds(self, a: int, b: int, C: np.ndarray) -> np.ndarray:
        """:meth:`sphere_bound` at many postures at once, from :meth:`centres` ``C``."""
        if self.plane[b] is not None:
            n, d = self.plane[b]
            return C[:, a] @ n - d - self.radius[a]
        if self.plane[a] is not None:
            n, d = self.plane[a]
            return C[:, b] @ n - d - self.radius[b]
        return np.linalg.norm(C[:, a] - C[:, b], axis=1) - self.radius[a] - self.radius[b]

    def sphere_bound(self, a: int, b: int, Ms: list) -> float:
        """A lower bound of the distance from bounding spheres (or a half-space)."""
        ca_ = Ms[a].transform(self.centre[a]) if self.plane[a] is None else None
        cb = Ms[b].transform(self.centre[b]) if self.plane[b] is None else None
        if self.plane[b] is not None:
            n, d = self.plane[b]
            return float(n @ ca_ - d - self.radius[a])
        if self.plane[a] is not None:
            n, d = self.plane[a]
            return float(n @ cb - d - self.radius[b])
        return float(np.linalg.norm(ca_ - cb) - self.radius[a] - self.radius[b])

    def hull_bound(self, a: int, b: int, Ms: list) -> float:
        """Distance between the convex hulls (never above the meshes' distance)."""
        import coal

        ga = self.hull[a] if self.hull[a] is not None else self.shapes[a]
        gb = self.hull[b] if self.hull[b] is not None else self.shapes[b]
        return float(coal.distance(ga, Ms[a], gb, Ms[b], coal.DistanceRequest(),
                                   coal.DistanceResult()))

    def exact(self, a: int, b: int, Ms: list) -> float:
        """coal's distance between the objects themselves (negative: penetrating)."""
        import coal

        return float(coal.distance(self.shapes[a], Ms[a], self.shapes[b], Ms[b],
                                   coal.DistanceRequest(), coal.DistanceResult()))

    def depth(self, a: int, b: int, Ms: list) -> float:
        """Penetration depth (m, >= 0) of two objects in contact."""
        import coal

        req = coal.CollisionRequest()
        req.enable_contact = True
        req.num_max_contacts = 100
        res = coal.CollisionResult()
        coal.collide(self.shapes[a], Ms[a], self.shapes[b], Ms[b], req, res)
        depths = [abs(c.penetration_depth) for c in res.getContacts()]
        return max(depths, default=0.0)

    def object_pairs(self) -> list[tuple[int, int, int]]:
        """(body pair index, object a, object b) for every checked pair."""
        out = []
        for k, (i, j) in enumerate(self.geo.pairs):
            for a in self.geo.bodies[i].objects:
                for b in self.geo.bodies[j].objects:
                    out.append((k, a, b))
        return out


def certifier(geo: ArmGeometry) -> Certifier:
    """The exact-distance certifier of an arm's geometry (built once, kept on ``geo``):
    what :func:`check_clearance` measures with, for a display that plots the same distances."""
    cert = getattr(geo, "_certifier", None)
    if cert is None:
        cert = Certifier(geo)
        geo._certifier = cert
    return cert


_RAYS = np.array([[0.5773, 0.5774, 0.5773], [-0.2672, 0.5345, 0.8018],
                  [0.8729, -0.2182, 0.4364]])  # oblique directions, no symmetry of a mesh


def _inside_mesh(mesh, point: np.ndarray) -> bool:
    """Whether ``point`` (mesh frame) lies inside a closed triangle mesh: the parity of
    the triangles a ray from it crosses (Moller & Trumbore 1997), the majority of three
    rays (a ray grazing an edge counts wrongly; three rarely all do). The planner tests the
    same with winding numbers (:mod:`strongarm.model.scene.exact`): two methods, so that
    one's blind spot is not the other's."""
    V = np.asarray(mesh.vertices(), float)
    T = np.array([[t[0], t[1], t[2]] for t in (mesh.tri_indices(i)
                                               for i in range(mesh.num_tris))], int)
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    e1, e2 = b - a, c - a
    votes = 0
    for d in _RAYS:
        h = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, h)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = point - a
        u = np.einsum("ij,ij->i", s, h) * inv
        qv = np.cross(s, e1)
        v = (qv @ d) * inv
        t = np.einsum("ij,ij->i", e2, qv) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        votes += int(np.count_nonzero(hit) % 2)
    return votes >= 2


def contained(cert, a: int, b: int, M: list) -> bool:
    """Whether object a lies wholly inside mesh b or b inside mesh a (their surfaces are
    apart: coal's distance is positive, and would say so even then)."""
    import coal

    for inner, outer in ((a, b), (b, a)):
        shape = cert.shapes[outer]
        if not isinstance(shape, coal.BVHModelBase):
            continue
        # any point of the inner object: its placement's origin, or its first vertex
        g = cert.shapes[inner]
        p = np.asarray(g.vertices(), float)[0] if isinstance(g, coal.BVHModelBase) \
            else np.zeros(3)
        if cert.plane[inner] is not None:
            continue
        world = M[inner].transform(p)
        R, t = np.asarray(M[outer].getRotation()), np.asarray(M[outer].getTranslation())
        if _inside_mesh(shape, R.T @ (np.asarray(world) - t)):
            return True
    return False
