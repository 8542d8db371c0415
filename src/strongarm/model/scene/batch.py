"""Geometry queries over many postures and object pairs, each one call into compiled code.

:class:`GeometryBatch` holds an :class:`~strongarm.model.scene.arm.ArmGeometry`'s objects in
two *layers* of Pinocchio ``GeometryModel`` sharing their placements:

* ``"hull"`` -- what is measured first: primitives as they are, every mesh as its convex
  hull (GJK/EPA: a signed distance, never above the mesh's);
* ``"exact"`` -- the objects themselves: primitives, and meshes as meshes (coal's BVH
  distance, >= 0).

and answers, for a batch of postures, the objects' world placements, the joints' placements
and Jacobians, the distances or collision tests of any list of (posture, object, object)
entries, and the first checked pair closer than a threshold at each posture (world boxes
first, then the hull, then the mesh where the mesh is not convex). The work is done by the
compiled extension (:mod:`strongarm._native`, ``native/geometry.cpp``) where it can be built,
else by the same loops in Python (:class:`_PythonBatch`), which a test compares with it.

Placements travel as ``P`` (K, n_obj * 12): per object its rotation (row-major) then its
translation, in the world frame.
"""

from __future__ import annotations

import math

import numpy as np

from ... import _native

LAYERS = ("hull", "exact")
GJK_TOLERANCE = 1e-9  # m: witness points (a gradient's lever) of curved shapes to ~1e-9 m


class _PythonBatch:
    """The extension's ``Batch`` written with Pinocchio's and coal's Python bindings (the
    fallback, and the reference of a test)."""

    def __init__(self, model, layers: list):
        self.model, self.data = model, model.createData()
        self.layers = layers
        self.n_obj = layers[0].ngeoms
        self.boxes = []
        for o in layers[0].geometryObjects:
            o.geometry.computeLocalAABB()
            box = o.geometry.aabb_local
            self.boxes.append((0.5 * (np.asarray(box.min_) + np.asarray(box.max_)),
                               0.5 * (np.asarray(box.max_) - np.asarray(box.min_))))

    def _objects(self, q):
        import pinocchio as pin

        pin.forwardKinematics(self.model, self.data, q)
        return [self.data.oMi[o.parentJoint] * o.placement
                for o in self.layers[0].geometryObjects]

    def placements(self, Q):
        out = np.empty((Q.shape[1], self.n_obj * 12))
        for k in range(Q.shape[1]):
            for o, M in enumerate(self._objects(Q[:, k])):
                out[k, o * 12:o * 12 + 9] = M.rotation.ravel()
                out[k, o * 12 + 9:o * 12 + 12] = M.translation
        return out

    def joints(self, Q, jacobian):
        import pinocchio as pin

        K, nj, nv = Q.shape[1], self.model.njoints, self.model.nv
        placed = np.empty((K, nj * 12))
        jac = np.zeros((K, nj * 6 * nv)) if jacobian else np.zeros((0, 0))
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for k in range(K):
            if jacobian:
                pin.computeJointJacobians(self.model, self.data, Q[:, k])
            else:
                pin.forwardKinematics(self.model, self.data, Q[:, k])
            for j in range(nj):
                M = self.data.oMi[j]
                placed[k, j * 12:j * 12 + 9] = M.rotation.ravel()
                placed[k, j * 12 + 9:j * 12 + 12] = M.translation
                if jacobian and j > 0:
                    J = pin.getJointJacobian(self.model, self.data, j, frame)
                    jac[k, j * 6 * nv:(j + 1) * 6 * nv] = J.ravel()
        return placed, jac

    @staticmethod
    def _tf(P, k, o):
        import coal

        row = P[k, o * 12:o * 12 + 12]
        return coal.Transform3s(row[:9].reshape(3, 3), row[9:])

    def distances(self, P, k, a, b, layer, witness, gjk_tolerance):
        import coal

        objs = list(self.layers[layer].geometryObjects)
        k, a, b = k.tolist(), a.tolist(), b.tolist()
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        req.gjk_tolerance = gjk_tolerance
        d = np.empty(len(k))
        W = np.empty((len(k), 9)) if witness else np.empty((0, 9))
        for i in range(len(k)):
            res.clear()
            d[i] = coal.distance(objs[a[i]].geometry, self._tf(P, k[i], a[i]),
                                 objs[b[i]].geometry, self._tf(P, k[i], b[i]), req, res)
            if witness:
                W[i] = np.concatenate([res.getNearestPoint1(), res.getNearestPoint2(),
                                       res.normal])
        return d, W

    def collide(self, P, k, a, b, layer, margin):
        import coal

        objs = list(self.layers[layer].geometryObjects)
        k, a, b = k.tolist(), a.tolist(), b.tolist()
        hit = np.empty(len(k), np.int32)
        for i in range(len(k)):
            req, res = coal.CollisionRequest(), coal.CollisionResult()
            req.security_margin = float(margin[i])
            hit[i] = coal.collide(objs[a[i]].geometry, self._tf(P, k[i], a[i]),
                                  objs[b[i]].geometry, self._tf(P, k[i], b[i]), req, res) > 0
        return hit

    def cheap_bounds(self, P, a, b, c, r, box_c, box_e):
        X = P.reshape(P.shape[0], -1, 12)
        R, t = X[..., :9].reshape(P.shape[0], -1, 3, 3), X[..., 9:]
        centre = np.einsum("koij,oj->koi", R, box_c) + t
        half = np.einsum("koij,oj->koi", np.abs(R), box_e)
        with np.errstate(invalid="ignore"):
            gap = (np.abs(centre[:, a] - centre[:, b]) - half[:, a] - half[:, b]).max(axis=-1)
        gap = np.where(np.isfinite(gap), gap, -math.inf)
        sc = np.einsum("koij,oj->koi", R, c) + t
        with np.errstate(invalid="ignore"):
            sph = np.linalg.norm(sc[:, a] - sc[:, b], axis=-1) - r[a] - r[b]
        sph = np.where(np.isfinite(r[a]) & np.isfinite(r[b]), sph, -math.inf)
        return np.maximum(gap, sph)

    def first_collision(self, Q, a, b, exact, thr):
        import coal

        g0, g1 = list(self.layers[0].geometryObjects), list(self.layers[-1].geometryObjects)
        out = np.full(Q.shape[1], -1, np.int32)
        for k in range(Q.shape[1]):
            Ms = self._objects(Q[:, k])
            tf = [coal.Transform3s(M.rotation, M.translation) for M in Ms]
            centre = [M.rotation @ c + M.translation for M, (c, _) in zip(Ms, self.boxes,
                                                                            strict=True)]
            half = [np.abs(M.rotation) @ e for M, (_, e) in zip(Ms, self.boxes, strict=True)]
            for i in range(a.size):
                x, y = int(a[i]), int(b[i])
                gap = np.abs(centre[x] - centre[y]) - half[x] - half[y]
                if np.all(np.isfinite(gap)) and gap.max() > thr[k]:
                    continue
                req, res = coal.CollisionRequest(), coal.CollisionResult()
                req.security_margin = float(thr[k])
                if not coal.collide(g0[x].geometry, tf[x], g0[y].geometry, tf[y], req, res):
                    continue
                if exact[i] and len(self.layers) > 1:
                    res = coal.CollisionResult()
                    if not coal.collide(g1[x].geometry, tf[x], g1[y].geometry, tf[y], req,
                                        res):
                        continue
                out[k] = i
                break
        return out


def _as_int(v) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(v).ravel(), dtype=np.int32)


class GeometryBatch:
    """Batched geometry queries of one :class:`ArmGeometry` (see the module docstring).

    Parameters
    ----------
    geo : ArmGeometry
        Bodies, pairs and the certificate's geometry objects.
    native : bool, optional
        Use the compiled extension (default: when it can be built); False for the Python
        loops.

    Attributes
    ----------
    shapes : list of strongarm.model.scene.shapes.ObjectShape
        Per object: its hull or primitive, its mesh if not convex, its bounding sphere.
    pair_row, pair_a, pair_b : ndarray of int
        Every checked object pair: its body pair (index into ``geo.pairs``) and objects.
    convex : ndarray of bool
        Per object pair: both objects are measured exactly by the hull layer (primitives, or
        meshes whose hull lies within :data:`~strongarm.model.scene.shapes.CONVEX_TOL`).
    meshed : ndarray of bool
        Per object pair: one of them is a mesh (the hull layer gives a lower bound, the
        exact layer the distance).
    compiled : bool
        The compiled extension answers the queries.
    queries : int
        Distance and collision entries answered so far.
    """

    def __init__(self, geo, native: bool | None = None):
        import pinocchio as pin

        from .shapes import object_shapes

        self.geo = geo
        self.model = geo.model
        self.shapes = object_shapes(geo.geometry)
        objs = list(geo.geometry.geometryObjects)
        hull = pin.GeometryModel()
        for o, s in zip(objs, self.shapes, strict=True):
            hull.addGeometryObject(pin.GeometryObject(o.name, o.parentJoint, o.parentFrame,
                                                      o.placement, s.shape))
        self.layer_models = [hull, pin.GeometryModel(geo.geometry)]
        module = _native.geometry_module() if native is not False else None
        self.compiled = module is not None
        impl = module.Batch if module is not None else _PythonBatch
        self._impl = impl(self.model, list(self.layer_models))
        rows, a_, b_ = [], [], []
        for k, (i, j) in enumerate(geo.pairs):
            for a in geo.bodies[i].objects:
                for b in geo.bodies[j].objects:
                    rows.append(k)
                    a_.append(a)
                    b_.append(b)
        self.pair_row = np.array(rows, int)
        self.pair_a, self.pair_b = np.array(a_, int), np.array(b_, int)
        meshy = np.array([s.mesh is not None for s in self.shapes], bool)
        self.convex = ~(meshy[self.pair_a] | meshy[self.pair_b]) if rows else np.zeros(0, bool)
        bvh = np.array([s.bvh for s in self.shapes], bool)
        self.meshed = (bvh[self.pair_a] | bvh[self.pair_b]) if rows else np.zeros(0, bool)
        boxes = [(o.geometry.computeLocalAABB(), o.geometry.aabb_local)[1] for o in objs]
        lo = np.array([np.asarray(x.min_, float) for x in boxes]).reshape(-1, 3)
        hi = np.array([np.asarray(x.max_, float) for x in boxes]).reshape(-1, 3)
        # a half-space's box spans the largest doubles: no box at all
        bounded = np.all((np.abs(lo) < 1e100) & (np.abs(hi) < 1e100), axis=1)[:, None]
        lo, hi = np.where(bounded, lo, 0.0), np.where(bounded, hi, 0.0)
        self.box_centre = 0.5 * (lo + hi)
        self.box_half = np.where(bounded, 0.5 * (hi - lo), np.inf)
        self.joint = np.array([s.joint for s in self.shapes], int)
        # bounding-sphere centres in each object's own frame (with P) and in its joint's
        self.centre = np.array([s.centre for s in self.shapes], float).reshape(-1, 3)
        self.local_centre = np.array([o.placement.act(s.centre) for o, s in
                                      zip(objs, self.shapes, strict=True)]).reshape(-1, 3)
        self.radius = np.array([s.radius for s in self.shapes], float)
        self.obstacle = np.zeros(len(objs), bool)
        for body in geo.bodies:
            if body.obstacle:
                self.obstacle[body.objects] = True
        self.queries = 0
        self._pairs32 = None
        if self.compiled:
            self._impl.set_spheres(np.ascontiguousarray(self.centre),
                                   np.ascontiguousarray(self.radius))

    @property
    def n_obj(self) -> int:
        """Geometry objects."""
        return len(self.shapes)

    @property
    def n_pairs(self) -> int:
        """Checked object pairs."""
        return int(self.pair_a.size)

    # ------------------------------------------------------------------ kinematics
    def _Q(self, Q) -> np.ndarray:
        Q = np.atleast_2d(np.asarray(Q, float))
        if Q.shape[1] != self.model.nq:
            raise ValueError(f"postures must have {self.model.nq} values, got {Q.shape[1]}")
        return np.asfortranarray(Q.T)

    def place(self, Q) -> np.ndarray:
        """World placements ``P`` (K, n_obj * 12) of every object at postures ``Q`` (K, dof)."""
        Qf = self._Q(Q)
        return np.asarray(self._impl.placements(Qf), float).reshape(Qf.shape[1], -1)

    @staticmethod
    def rotations(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``P`` as rotations (K, n, 3, 3) and translations (K, n, 3)."""
        X = P.reshape(P.shape[0], -1, 12)
        return X[..., :9].reshape(P.shape[0], -1, 3, 3), X[..., 9:]

    def centres(self, P: np.ndarray) -> np.ndarray:
        """World centres (K, n_obj, 3) of the objects' bounding spheres."""
        R, t = self.rotations(P)
        return np.einsum("koij,oj->koi", R, self.centre) + t

    def joints(self, Q, jacobian: bool = False):
        """Joint placements ``(R (K, nj, 3, 3), t (K, nj, 3))`` and, with ``jacobian``, the
        joints' world-aligned Jacobians at their origins (K, nj, 6, nv)."""
        Qf = self._Q(Q)
        placed, jac = self._impl.joints(Qf, bool(jacobian))
        R, t = self.rotations(np.asarray(placed, float).reshape(Qf.shape[1], -1))
        if not jacobian:
            return R, t, None
        K, nj, nv = R.shape[0], self.model.njoints, self.model.nv
        return R, t, np.asarray(jac).reshape(K, nj, 6, nv)

    # ------------------------------------------------------------------ queries
    def distances(self, P: np.ndarray, k, a, b, layer: str = "hull",
                  witness: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """Signed distances (m) of objects ``a[i]``, ``b[i]`` placed as in row ``k[i]`` of
        ``P``; with ``witness``, also (M, 3, 3): the nearest point on a, on b, and the unit
        normal from a to b (world frame)."""
        k, a, b = _as_int(k), _as_int(a), _as_int(b)
        if k.size == 0:
            return np.zeros(0), (np.zeros((0, 3, 3)) if witness else None)
        self.queries += k.size
        d, W = self._impl.distances(np.ascontiguousarray(P), k, a, b, LAYERS.index(layer),
                                    bool(witness), GJK_TOLERANCE)
        d = np.asarray(d, float).ravel()
        return d, (np.asarray(W, float).reshape(-1, 3, 3) if witness else None)

    def collide(self, P: np.ndarray, k, a, b, margin, layer: str = "hull") -> np.ndarray:
        """Whether objects ``a[i]`` and ``b[i]`` (row ``k[i]`` of ``P``) are closer than
        ``margin[i]`` (m): coal's collision test with that security margin."""
        k, a, b = _as_int(k), _as_int(a), _as_int(b)
        if k.size == 0:
            return np.zeros(0, bool)
        self.queries += k.size
        m = np.ascontiguousarray(np.broadcast_to(np.asarray(margin, float), k.shape))
        return np.asarray(self._impl.collide(np.ascontiguousarray(P), k, a, b, LAYERS.index(layer),
                                             m), bool).ravel()

    def cheap_bounds(self, P: np.ndarray, a, b) -> np.ndarray:
        """See :func:`cheap_lower_bounds`."""
        a, b = _as_int(a), _as_int(b)
        radius = np.ascontiguousarray(self.radius, float)
        out = self._impl.cheap_bounds(
            np.ascontiguousarray(P, float), a, b, np.ascontiguousarray(self.centre), radius,
            np.ascontiguousarray(self.box_centre), np.ascontiguousarray(self.box_half))
        return np.asarray(out, float).reshape(P.shape[0], a.size)

    def first_collision(self, Q, threshold) -> np.ndarray:
        """Per posture, the first checked object pair (index into :attr:`pair_a`) closer
        than ``threshold`` (m; one value, or one per posture), or -1: world boxes first,
        then the hull layer, then, where a hull is hit, the mesh itself (:attr:`meshed`)."""
        Qf = self._Q(Q)
        thr = np.full(Qf.shape[1], threshold, float) if np.ndim(threshold) == 0 else \
            np.ascontiguousarray(threshold, float)
        if not np.isfinite(thr).all():
            raise ValueError("threshold must be finite")
        self.queries += Qf.shape[1]
        if self._pairs32 is None:
            self._pairs32 = (_as_int(self.pair_a), _as_int(self.pair_b), _as_int(self.meshed))
        return np.asarray(self._impl.first_collision(Qf, *self._pairs32, thr), int).ravel()


def geometry_batch(geo) -> GeometryBatch:
    """The :class:`GeometryBatch` of ``geo``, built once and kept on it."""
    batch = getattr(geo, "_batch", None)
    if batch is None:
        batch = GeometryBatch(geo)
        geo._batch = batch
    return batch


def cheap_lower_bounds(batch: GeometryBatch, P: np.ndarray, a: np.ndarray,
                      b: np.ndarray) -> np.ndarray:
    """Lower bounds (K, len(a)) of the signed distances of object pairs ``(a, b)`` at the
    placements ``P`` (K rows), without coal: the larger of the bounding spheres' (two
    spheres can be pulled apart by their overlap) and the world boxes' (the boxes of the
    objects' local boxes; pulled apart along the axis of least overlap); -inf where a
    half-space is involved."""
    return batch.cheap_bounds(P, a, b)


def sphere_lower_bounds(batch: GeometryBatch, centres: np.ndarray, a: np.ndarray,
                        b: np.ndarray) -> np.ndarray:
    """Lower bounds (m) of the distances of object pairs ``(a, b)`` (broadcast against the
    postures of ``centres`` (K, n_obj, 3)) from their bounding spheres: -inf where a
    half-space is involved (no sphere bounds it)."""
    r = batch.radius
    lb = np.linalg.norm(centres[:, a] - centres[:, b], axis=-1) - r[a] - r[b]
    return np.where(np.isfinite(r[a]) & np.isfinite(r[b]), lb, -math.inf)
