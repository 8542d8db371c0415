"""How each geometry object is measured: its hull or primitive, its mesh if not convex, its
bounding sphere (:func:`object_shapes`), shared by the planner's distances
(:mod:`strongarm.model.scene.exact`) and the batched queries (:mod:`strongarm.model.scene.
batch`).

A mesh whose convex hull lies within :data:`CONVEX_TOL` of it (every Panda link) is measured
as its hull (GJK/EPA: a signed distance); another (the UR5's upper arm) keeps its mesh for
the exact layer, and its triangles for the inside test. A mesh's hull, excess and triangles
are computed once per process (the same meshes come back with every scene).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np

from ...errors import InputError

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


