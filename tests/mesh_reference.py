"""Body-pair distances of a URDF arm in a scene, computed without strongarm's scene code.

The tests of the planner's exact distances (``test_exact_geometry.py``) and of planned
MotionBenchMaker motions (``test_mbm.py``) compare against this: Pinocchio's geometry
model of the URDF's ``<collision>`` elements (``pin.buildGeomFromUrdf``; meshes as coal
BVH models, primitives as coal shapes), reduced to the actuated joints with the others
locked at their positions (``pin.buildReducedModel``), the obstacles added as coal shapes
built here from the scene's numbers, and ``coal.distance`` on the meshes themselves
(exact triangle distances while apart; 0 or below in contact, where ``coal.collide`` and a
containment test tell contact apart).

Nothing here imports ``strongarm.model.scene`` or ``strongarm.nlp``: only the scene's
description (``strongarm.Scene``: floor height, boxes, spheres, cylinders) is read.

Links without collision geometry get what strongarm's documentation says they get
(``strongarm.model.scene.arm``): a capsule along the link, from its origin to each child
joint's origin (as the URDF gives it), ``width`` in diameter.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin


def z_to(u: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is the unit vector ``u``."""
    u = np.asarray(u, float) / np.linalg.norm(u)
    return pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), u).matrix()


def scene_obstacles(scene, up=(0.0, 0.0, 1.0)) -> list[tuple[str, object, pin.SE3]]:
    """(name, coal shape, world placement) of the floor and every obstacle of a
    ``strongarm.Scene`` (a URDF arm's: 3-D vectors, rpy = roll, pitch, yaw)."""
    out = []
    up = np.asarray(up, float) / np.linalg.norm(up)
    if scene.floor is not None:  # the half-space below the floor: up . x <= floor
        out.append(("floor", coal.Halfspace(up, float(scene.floor)), pin.SE3.Identity()))
    for o in scene.obstacles:
        R = np.eye(3) if getattr(o, "rpy", None) is None else pin.rpy.rpyToMatrix(*o.rpy)
        M = pin.SE3(R, np.asarray(o.center, float))
        kind = type(o).__name__
        if kind == "Box":
            g = coal.Box(*map(float, o.size))
        elif kind == "Sphere":
            g = coal.Sphere(float(o.radius))
        elif kind == "Cylinder":
            g = coal.Cylinder(float(o.radius), float(o.length))
        else:  # pragma: no cover
            raise TypeError(kind)
        out.append((o.name, g, M))
    return out


class MeshReference:
    """A URDF arm's collision geometry and obstacles, and coal's body-pair distances.

    Parameters
    ----------
    urdf : path-like
        The URDF.
    joints : sequence of str
        Actuated joints, in the order of ``q``.
    fixed : dict of str to float, optional
        Positions of the other (locked) joints; unlisted ones at 0.
    obstacles : list of (name, coal shape, pin.SE3)
        World-fixed bodies (:func:`scene_obstacles`).
    width : float
        Diameter of the capsule along a link without collision geometry (m).
    """

    def __init__(self, urdf, joints, fixed=None, obstacles=(), width=0.04):
        path = Path(urdf)
        share = str(path).split("example-robot-data")[0]
        full = pin.buildModelFromUrdf(str(path))
        gm_full = pin.buildGeomFromUrdf(full, str(path), pin.GeometryType.COLLISION,
                                        package_dirs=[share, str(path.parent.parent)])
        q_ref = pin.neutral(full)
        for name, v in (fixed or {}).items():
            q_ref[full.joints[full.getJointId(name)].idx_q] = v
        keep = {full.getJointId(j) for j in joints}
        lock = [i for i in range(1, full.njoints) if i not in keep]
        if lock:
            self.model, (self.gm,) = pin.buildReducedModel(full, [gm_full], lock, q_ref)
        else:
            self.model, self.gm = full, gm_full
        assert list(self.model.names)[1:] == list(joints)
        self.body = [self.model.frames[o.parentFrame].name for o in self.gm.geometryObjects]
        self.capsules = self._link_capsules(path, 0.5 * width)
        for name, g, M in obstacles:
            self.gm.addGeometryObject(pin.GeometryObject(name, 0, 0, M, g))
            self.body.append(name)
        self.data = self.model.createData()
        self.gdata = pin.GeometryData(self.gm)
        self._spheres()
        self.pairs: list[tuple[str, str]] = []

    def _link_capsules(self, path: Path, radius: float) -> list[str]:
        """Capsules along the links that have no collision geometry (their names)."""
        root = ET.parse(path).getroot()
        bare = [link.get("name") for link in root.findall("link")
                if link.find("collision") is None]
        added = []
        for link in bare:
            if not self.model.existFrame(link):
                continue
            frame = self.model.frames[self.model.getFrameId(link)]
            for j in root.findall("joint"):  # not <transmission>s' joints
                if j.find("parent").get("link") != link:
                    continue
                origin = j.find("origin")
                xyz = np.zeros(3) if origin is None or not origin.get("xyz") else \
                    np.array([float(v) for v in origin.get("xyz").split()])
                length = float(np.linalg.norm(xyz))
                if length <= 1e-9:
                    continue
                local = pin.SE3(z_to(xyz), 0.5 * xyz)  # the segment 0 -> xyz, centred
                go = pin.GeometryObject(f"{link}_capsule_{j.get('name')}",
                                        int(frame.parentJoint), self.model.getFrameId(link),
                                        frame.placement * local, coal.Capsule(radius, length))
                self.gm.addGeometryObject(go)
                self.body.append(link)
                added.append(link)
        return sorted(set(added))

    def _spheres(self) -> None:
        """Each object's bounding sphere, in its own frame (centre, radius; inf for a
        half-space)."""
        centre, radius = [], []
        for o in self.gm.geometryObjects:
            g = o.geometry
            c, r = np.zeros(3), np.inf  # a half-space: always measured
            if isinstance(g, coal.BVHModelBase):
                V = np.asarray(g.vertices(), float)
                c = 0.5 * (V.min(axis=0) + V.max(axis=0))
                r = float(np.max(np.linalg.norm(V - c, axis=1)))
            elif isinstance(g, coal.Box):
                r = float(np.linalg.norm(g.halfSide))
            elif isinstance(g, coal.Sphere):
                r = float(g.radius)
            elif isinstance(g, coal.Capsule):
                r = float(g.radius + g.halfLength)
            elif isinstance(g, coal.Cylinder):
                r = float(np.hypot(g.radius, g.halfLength))
            centre.append(c)
            radius.append(r)
        self.centre, self.radius = np.array(centre), np.array(radius)

    def set_pairs(self, pairs) -> None:
        """The body pairs to measure, by name (each: every object of one body against every
        object of the other)."""
        self.pairs = [tuple(p) for p in pairs]
        rows, a_, b_ = [], [], []
        for k, (a, b) in enumerate(self.pairs):
            ia = [i for i, n in enumerate(self.body) if n == a]
            ib = [i for i, n in enumerate(self.body) if n == b]
            assert ia and ib, (a, b, sorted(set(self.body)))
            for i in ia:
                for j in ib:
                    rows.append(k)
                    a_.append(i)
                    b_.append(j)
        self.rows, self.a, self.b = np.array(rows, int), np.array(a_, int), np.array(b_, int)

    def place(self, q) -> list:
        """World placements (coal.Transform3s) of every object at posture ``q``."""
        pin.updateGeometryPlacements(self.model, self.data, self.gm, self.gdata,
                                     np.asarray(q, float))
        return [coal.Transform3s(M.rotation, M.translation) for M in self.gdata.oMg]

    def distances(self, Q, within: float = np.inf) -> np.ndarray:
        """coal's distance (m) of every body pair (the smallest of its object pairs) at
        each posture: (K, pairs) for Q (K, dof).

        With ``within``, object pairs whose bounding spheres are more than ``within``
        apart are not measured: that sphere distance (a lower bound, > ``within``)
        stands in.
        """
        Q = np.atleast_2d(np.asarray(Q, float))
        out = np.full((Q.shape[0], len(self.pairs)), np.inf)
        req = coal.DistanceRequest()
        req.gjk_tolerance = 1e-9
        res = coal.DistanceResult()
        shapes = [o.geometry for o in self.gm.geometryObjects]
        for k, q in enumerate(Q):
            T = self.place(q)
            cw = np.array([M.rotation @ c + M.translation
                           for M, c in zip(self.gdata.oMg, self.centre, strict=True)])
            with np.errstate(invalid="ignore"):
                val = (np.linalg.norm(cw[self.a] - cw[self.b], axis=1)
                       - self.radius[self.a] - self.radius[self.b])
            for e in np.flatnonzero(~(val > within)):
                i, j = int(self.a[e]), int(self.b[e])
                res.clear()
                val[e] = coal.distance(shapes[i], T[i], shapes[j], T[j], req, res)
            np.minimum.at(out[k], self.rows, val)
        return out

    def touching(self, q, pair: int) -> bool:
        """Whether coal's collision test finds any object pair of ``pair`` in contact at
        ``q`` (the distance of two meshes in contact is 0, not their depth)."""
        T = self.place(q)
        objs = self.gm.geometryObjects
        req = coal.CollisionRequest()
        for e in np.flatnonzero(self.rows == pair):
            i, j = int(self.a[e]), int(self.b[e])
            if coal.collide(objs[i].geometry, T[i], objs[j].geometry, T[j], req,
                            coal.CollisionResult()):
                return True
        return False

    def contained(self, q, pair: int) -> bool:
        """Whether one body of ``pair`` lies inside the other at ``q`` with no surfaces
        touching (coal then gives the positive distance between the surfaces): a point
        of one object (a mesh's vertex, a primitive's centre) inside an object of the
        other (:meth:`inside`)."""
        T = self.place(q)
        objs = self.gm.geometryObjects
        for x, y in ((self.a, self.b), (self.b, self.a)):
            for e in np.flatnonzero(self.rows == pair):
                i, j = int(x[e]), int(y[e])
                if isinstance(objs[i].geometry, coal.Halfspace):
                    continue
                local = self._mesh(i)[0][0] if self._mesh(i) is not None else np.zeros(3)
                if self.inside(j, T[j], T[i].getRotation() @ local + T[i].getTranslation()):
                    return True
        return False

    def inside(self, j: int, T, p: np.ndarray) -> bool:
        """Whether world point ``p`` lies inside object ``j`` placed at ``T``: a primitive
        by coal's signed distance of a dot, a (closed) mesh by the parity of a ray's
        crossings, the majority of three directions."""
        local = T.getRotation().T @ (p - T.getTranslation())
        if np.linalg.norm(local - self.centre[j]) > self.radius[j]:
            return False  # outside its bounding sphere
        mesh = self._mesh(j)
        if mesh is not None:
            votes = sum(_crossings(mesh[1], local, d) % 2 for d in _RAYS)
            return votes >= 2
        res = coal.DistanceResult()
        d = coal.distance(coal.Sphere(1e-9), coal.Transform3s(np.eye(3), p),
                          self.gm.geometryObjects[j].geometry, T, coal.DistanceRequest(), res)
        return d < 0

    def _mesh(self, i: int):
        """(vertices, (first corners, edges 1, edges 2)) of object ``i`` if it is a mesh
        (cached: the Z1's meshes have 43,000 triangles), else None."""
        cache = self.__dict__.setdefault("_meshes", {})
        if i not in cache:
            g = self.gm.geometryObjects[i].geometry
            if not isinstance(g, coal.BVHModelBase):
                cache[i] = None
            else:
                V = np.asarray(g.vertices(), float)
                F = np.array([[t[0], t[1], t[2]]
                              for t in (g.tri_indices(k) for k in range(g.num_tris))])
                a = V[F[:, 0]]
                cache[i] = (V, (a, V[F[:, 1]] - a, V[F[:, 2]] - a))
        return cache[i]


_RAYS = (np.array([0.5377, 0.8339, 0.1237]), np.array([-0.2817, 0.3101, -0.9080]),
         np.array([0.7071, -0.6124, 0.3536]))


def _crossings(tris, o, d) -> int:
    """Triangles (first corners, edges 1, edges 2) that the ray o + s d (s > 0) crosses
    (Moller-Trumbore)."""
    a, e1, e2 = tris
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = o - a
    u = inv * np.einsum("ij,ij->i", s, h)
    qv = np.cross(s, e1)
    v = inv * (qv @ d)
    t = inv * np.einsum("ij,ij->i", e2, qv)
    return int(np.sum(ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)))
