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
            convex = excess <= CONVEX_TOL
            tris = None if convex else V[np.array(
                [[t[0], t[1], t[2]] for t in (g.tri_indices(i) for i in range(g.num_tris))],
                int)]
            out.append(ObjectShape(hull, None if convex else g, joint, c, r, excess, tris,
                                   bvh=True))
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
        Object pairs whose cheap lower bound exceeds this (m) are not measured; the bound
        stands in (an arm object's bounding sphere against an obstacle's exact shape, or
        two bounding spheres).

    Attributes
    ----------
    n_rows : int
        Body pairs (one row each).
    shapes : list of ObjectShape
    exact_calls : int
        coal distance evaluations so far.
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
        static = np.zeros(len(self.shapes), bool)
        for body in geo.bodies:
            if body.obstacle:
                static[body.objects] = True
        rows, a_, b_ = [], [], []
        for k, (i, j) in enumerate(geo.pairs):
            for a in geo.bodies[i].objects:
                for b in geo.bodies[j].objects:
                    rows.append(k)
                    a_.append(a)
                    b_.append(b)
        self.n_rows = len(geo.pairs)
        self.row, self.a, self.b = np.array(rows, int), np.array(a_, int), np.array(b_, int)
        objs = list(self.gm.geometryObjects)
        # bounding-sphere centres in their joint's frame, and their joints
        self.joint = np.array([s.joint for s in self.shapes], int)
        self.local_centre = np.array([o.placement.act(s.centre) for o, s in
                                      zip(objs, self.shapes, strict=True)]).reshape(-1, 3)
        self.radius = np.array([s.radius for s in self.shapes])
        # pairs with an obstacle: the arm object's sphere against the obstacle's own shape
        self._static_pairs = {}
        st = static[self.b] & ~static[self.a]
        for kind, cls in (("box", coal.Box), ("sphere", coal.Sphere),
                          ("cylinder", coal.Cylinder), ("plane", coal.Halfspace)):
            sel = np.flatnonzero(st & np.array([isinstance(self.shapes[b].shape, cls)
                                                for b in self.b], bool))
            if sel.size:
                self._static_pairs[kind] = (sel, self._static_data(kind, objs, self.b[sel]))
        done = np.concatenate([v[0] for v in self._static_pairs.values()]) \
            if self._static_pairs else np.zeros(0, int)
        self._sphere_pairs = np.setdiff1d(np.arange(self.row.size), done)
        self._fn = {}
        self._req = coal.DistanceRequest()
        self._req.gjk_tolerance = 1e-9  # curved shapes: witness points (the gradient) to ~1e-9 m
        self._res = coal.DistanceResult()
        self.exact_calls = 0

    def _static_data(self, kind: str, objs, b: np.ndarray) -> dict:
        """World placement and dimensions of obstacle objects ``b`` of one kind."""
        R = np.array([objs[i].placement.rotation for i in b])
        t = np.array([objs[i].placement.translation for i in b])
        g = [self.shapes[i].shape for i in b]
        if kind == "box":
            return {"R": R, "t": t, "half": np.array([np.asarray(x.halfSide) for x in g])}
        if kind == "sphere":
            return {"t": t, "r": np.array([x.radius for x in g])}
        if kind == "cylinder":
            return {"R": R, "t": t, "r": np.array([x.radius for x in g]),
                    "h": np.array([x.halfLength for x in g])}
        n = np.array([np.asarray(x.n, float) for x in g])  # half-space n.x <= d
        n_w = np.einsum("kij,kj->ki", R, n)
        return {"n": n_w, "d": np.array([x.d for x in g]) + np.einsum("ki,ki->k", n_w, t)}

    @staticmethod
    def _to_static(kind: str, data: dict, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance from points p (k, 3) to obstacle shapes, and their closest
        points (k, 3; meaningful when outside)."""
        if kind == "sphere":
            u = p - data["t"]
            r = np.linalg.norm(u, axis=1)
            close = data["t"] + u * (data["r"] / np.maximum(r, 1e-12))[:, None]
            return r - data["r"], close
        if kind == "plane":
            h = np.einsum("ki,ki->k", data["n"], p) - data["d"]
            return h, p - h[:, None] * data["n"]
        local = np.einsum("kji,kj->ki", data["R"], p - data["t"])  # R^T (p - t)
        if kind == "box":
            half = data["half"]
            c = np.clip(local, -half, half)
            inside = np.max(np.abs(local) - half, axis=1)
        else:  # cylinder along its z
            rho = np.hypot(local[:, 0], local[:, 1])
            scale = np.minimum(1.0, data["r"] / np.maximum(rho, 1e-12))
            c = np.column_stack([local[:, 0] * scale, local[:, 1] * scale,
                                 np.clip(local[:, 2], -data["h"], data["h"])])
            inside = np.maximum(rho - data["r"], np.abs(local[:, 2]) - data["h"])
        out = np.linalg.norm(local - c, axis=1)
        d = np.where(inside < 0, inside, out)
        return d, np.einsum("kij,kj->ki", data["R"], c) + data["t"]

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

    def _measure(self, x: int, y: int, Tx, Ty, witness: bool):
        """distance, and with ``witness`` (point on x, point on y, normal x -> y) in the
        world frame."""
        sx, sy = self.shapes[x], self.shapes[y]
        res = self._res
        res.clear()
        d = self._functor(x, y, "hh")(Tx, Ty, self._req, res)
        self.exact_calls += 1
        # the mesh itself near contact (beyond the cutoff the hull's distance, a lower
        # bound, stands in as the far pairs' bounds do); where the mesh is apart its own
        # distance holds even if the hull penetrates (no jump while apart), where it
        # touches the hull's signed distance says how deep
        if d <= self.cutoff and (sx.mesh is not None or sy.mesh is not None):
            hull = (d, np.array([res.getNearestPoint1(), res.getNearestPoint2(),
                                 res.normal])) if witness and d <= 0 else None
            res.clear()
            dm = self._functor(x, y, ("m" if sx.mesh is not None else "h")
                               + ("m" if sy.mesh is not None else "h"))(Tx, Ty, self._req, res)
            self.exact_calls += 1
            if d <= 0 < dm and self._inside(x, y, Tx, Ty, res):
                dm = d  # one wholly inside the other: no surface touches, the hull says how deep
            if dm > 0 or d > 0:
                d = dm
            elif hull is not None:
                return self._witness(*hull)
            else:
                return float(d), None
        if not witness:
            return float(d), None
        return self._witness(d, np.array([res.getNearestPoint1(), res.getNearestPoint2(),
                                          res.normal]))

    def _inside(self, x: int, y: int, Tx, Ty, res) -> bool:
        """Whether one object lies wholly inside the other's non-convex mesh, given that
        their surfaces are apart (``res``: the mesh distance's witness points)."""
        for mesh, T, point in ((x, Tx, res.getNearestPoint2()), (y, Ty, res.getNearestPoint1())):
            shape = self.shapes[mesh]
            if shape.triangles is not None:
                R, t = np.asarray(T.getRotation()), np.asarray(T.getTranslation())
                if shape.contains(R.T @ (np.asarray(point, float) - t)):
                    return True
        return False

    @staticmethod
    def _witness(d: float, w: np.ndarray):
        """(d, [point on x, point on y, unit normal x -> y])."""
        nn = np.linalg.norm(w[2])
        if not nn > 0:  # coincident witness points: any unit direction between them
            u = w[1] - w[0]
            nn = np.linalg.norm(u)
            w[2] = u / nn if nn > 0 else (0.0, 0.0, 1.0)
        else:
            w[2] /= nn
        return float(d), w

    @staticmethod
    def _gradients(J, origin, px, py, n) -> np.ndarray:
        """d/dq of n . (p_y - p_x) for points p_x, p_y fixed to the joints whose Jacobians
        (world-aligned at their origins) are J = (Jx, Jy), each (r, 6, dof), with origins
        (ox, oy): n . Jv + (r x n) . Jw at each point."""
        def term(Jj, o, p):
            rn = np.cross(p - o, n)
            return np.einsum("ri,rij->rj", n, Jj[:, :3]) + np.einsum("ri,rij->rj", rn, Jj[:, 3:])

        return term(J[1], origin[1], py) - term(J[0], origin[0], px)

    def _kinematics(self, Q: np.ndarray, gradient: bool):
        """Joint placements (K, nj, 3, 3), (K, nj, 3) and, with ``gradient``, the joints'
        world-aligned Jacobians (K, nj, 6, dof) at every posture."""
        import pinocchio as pin

        K, nj = Q.shape[0], self.model.njoints
        R = np.empty((K, nj, 3, 3))
        t = np.empty((K, nj, 3))
        J = np.zeros((K, nj, 6, self.dof)) if gradient else None
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for k in range(K):
            if gradient:
                pin.computeJointJacobians(self.model, self.data, Q[k])
                for j in range(1, nj):
                    J[k, j] = pin.getJointJacobian(self.model, self.data, j, frame)
            else:
                pin.forwardKinematics(self.model, self.data, Q[k])
            for j, M in enumerate(self.data.oMi):
                R[k, j] = M.rotation
                t[k, j] = M.translation
        return R, t, J

    def _bounds(self, cw: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cheap lower bounds (K, P) of every object pair's distance from the objects'
        world sphere centres ``cw`` (K, n_obj, 3), with the two points whose separation
        gives them (for their gradient), (K, P, 3) each."""
        K = cw.shape[0]
        lb = np.empty((K, self.row.size))
        pa, pb = cw[:, self.a], cw[:, self.b].copy()
        e = self._sphere_pairs
        lb[:, e] = (np.linalg.norm(pa[:, e] - pb[:, e], axis=2) - self.radius[self.a[e]]
                    - self.radius[self.b[e]])
        for kind, (sel, data) in self._static_pairs.items():
            tiled = {k: np.broadcast_to(v, (K, *v.shape)).reshape(-1, *v.shape[1:])
                     for k, v in data.items()}
            d, close = self._to_static(kind, tiled, pa[:, sel].reshape(-1, 3))
            lb[:, sel] = d.reshape(K, sel.size) - self.radius[self.a[sel]]
            pb[:, sel] = close.reshape(K, sel.size, 3)
        return lb, pa, pb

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

        Q = np.atleast_2d(np.asarray(Q, float))
        K, m, P = Q.shape[0], self.n_rows, self.row.size
        D = np.full((K, m), math.inf)
        G = np.zeros((K, m, self.dof)) if gradient else None
        if not m or not K:
            return (D, G) if gradient else D
        Rj, tj, Jj = self._kinematics(Q, gradient)
        jo = self.joint
        cw = np.einsum("kaij,aj->kai", Rj[:, jo], self.local_centre) + tj[:, jo]
        lb, pa, pb = self._bounds(cw)
        # every object pair's value: its bound, replaced by coal's distance near contact
        val = lb.copy()
        near_k, near_e = np.nonzero(lb <= self.cutoff)
        wit = np.empty((near_k.size, 3, 3)) if gradient else None
        if near_k.size:
            objs = np.unique(np.concatenate([self.a[near_e], self.b[near_e]]))
            Rp = np.array([o.placement.rotation for o in self.gm.geometryObjects])[objs]
            tp = np.array([o.placement.translation for o in self.gm.geometryObjects])[objs]
            slot = np.full(len(self.shapes), -1)
            slot[objs] = np.arange(objs.size)
            Rg = np.einsum("koij,ojl->koil", Rj[:, jo[objs]], Rp)
            tg = np.einsum("koij,oj->koi", Rj[:, jo[objs]], tp) + tj[:, jo[objs]]
            Ts: dict = {}
            for i, (k, e) in enumerate(zip(near_k.tolist(), near_e.tolist(), strict=True)):
                x, y = int(self.a[e]), int(self.b[e])
                for o in (x, y):
                    if (k, o) not in Ts:
                        Ts[k, o] = coal.Transform3s(Rg[k, slot[o]], tg[k, slot[o]])
                d, w = self._measure(x, y, Ts[k, x], Ts[k, y], gradient)
                val[k, e] = d
                if gradient:
                    wit[i] = w
        # each row: its smallest object pair
        order = np.lexsort((val, np.broadcast_to(self.row, (K, P))), axis=1)
        rows_sorted = self.row[order]
        first = np.ones((K, P), bool)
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
        px, py = pa[kk, src], pb[kk, src]
        u = py - px
        n = u / np.maximum(np.linalg.norm(u, axis=1), 1e-12)[:, None]
        if near_k.size:  # where coal measured it: its witness points and normal
            at = np.full((K, P), -1)
            at[near_k, near_e] = np.arange(near_k.size)
            hit = at[kk, src]
            got = hit >= 0
            px[got], py[got], n[got] = wit[hit[got], 0], wit[hit[got], 1], wit[hit[got], 2]
        ja, jb = jo[self.a[src]], jo[self.b[src]]
        G[kk, rr] = self._gradients((Jj[kk, ja], Jj[kk, jb]), (tj[kk, ja], tj[kk, jb]),
                                    px, py, n) * ~far[:, None]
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
