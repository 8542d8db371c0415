"""Clearance certified independently: exact meshes, and the motion between samples.

:func:`check_clearance` does not reuse the planner's shapes or distances. It takes the
certificate's geometry (:attr:`strongarm.model.scene.arm.ArmGeometry.geometry`: the URDF's
own collision meshes and primitives as a Pinocchio ``GeometryModel``, the payload's
shape, the obstacles), places it with ``pinocchio.updateGeometryPlacements`` and measures
distances with coal, on the dense grid (the verification's, knots included) and between
its points:

* **Between samples.** Over an interval [ta, tb] every point of a body moves, relative
  to the other body of a pair, no faster than ``V = sum_i |qd_i|max * R_i``: the largest
  joint speed of each joint i on the path between the two bodies *within the interval*
  (exact: qd is quadratic on a spline piece, and the grid holds every knot) times a
  bound on the distance of the body's points from joint i's axis (the link lengths
  along the chain plus the body's extent about its own joint: independent of the
  posture; 1 for a prismatic joint). The distance is then at least ``(da + db - V (tb -
  ta)) / 2`` everywhere on the interval. Where that bound is below the best distance
  seen so far (less ``accuracy``), the interval is bisected, and its end points get
  exact distances, until the bound closes or ``max_depth`` halvings are spent.
* **Cheap first.** A sample starts with the bound from the bodies' bounding spheres,
  then their convex hulls (both never above the exact distance), and gets coal's exact
  mesh distance only where the bound matters.

The reported ``clearance_m`` is the certified lower bound of the smallest distance over
the whole continuous motion (within ``accuracy`` of the truth up to ``margin + TIGHT``;
beyond that only certified); ``sampled_min_m`` the smallest exact distance at a sample
(so the truth lies between them), with its pair and time. ``passed`` when the certified
clearance is at least the scene's margin.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..errors import InputError
from ..model.scene.arm import ArmGeometry, arm_geometry
from ..model.spline import SplineTrajectory
from ..nlp.clearance import task_postures

ACCURACY = 1e-4  # m: the certified bound is refined to within this of the sampled minimum
MAX_DEPTH = 16  # halvings of a grid interval
TIGHT = 0.02  # m: clearances beyond margin + TIGHT are certified, not refined further
EXACT = "coal distances on the URDF's collision meshes and primitives"


@dataclass
class ClearanceCheck:
    """Outcome of :func:`check_clearance` (m, s).

    Attributes
    ----------
    passed : bool
        The certified clearance is at least the margin.
    clearance_m : float
        Certified lower bound of the smallest distance over the continuous motion.
    pair : list of str
        The two bodies that come closest (at a sample).
    time_s : float
        When.
    sampled_min_m : float
        Smallest exact distance at a sample (the true minimum lies between it and
        ``clearance_m``).
    margin_m : float
        The scene's margin.
    samples : int
        Grid samples.
    extra_samples : int
        Samples added between grid points.
    pairs : int
        Pairs checked.
    exact_distances : int
        Exact (coal) distance evaluations.
    self_collision : bool
        Whether the arm's own pairs were checked.
    method : str
    reason : str
        Why it did not pass ("" if it did).
    """

    passed: bool
    clearance_m: float
    pair: list
    time_s: float
    sampled_min_m: float
    margin_m: float
    samples: int
    extra_samples: int
    pairs: int
    exact_distances: int
    self_collision: bool
    method: str = EXACT
    reason: str = ""
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return asdict(self)


# ---------------------------------------------------------------------- geometry
class _Certifier:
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


def _certifier(geo: ArmGeometry) -> _Certifier:
    cert = getattr(geo, "_certifier", None)
    if cert is None:
        cert = _Certifier(geo)
        geo._certifier = cert
    return cert


def _speed_max(qd_a, qd_b, qdd_a, qdd_b, h) -> np.ndarray:
    """Largest |qd| per joint on intervals where qdd is linear (one spline piece):
    at the ends or where qdd crosses zero. Arrays (..., dof)."""
    out = np.maximum(np.abs(qd_a), np.abs(qd_b))
    cross = (qdd_a * qdd_b) < 0
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(cross, h[..., None] * qdd_a / (qdd_a - qdd_b), 0.0)
        slope = np.where(cross, (qdd_b - qdd_a) / h[..., None], 0.0)
    peak = qd_a + qdd_a * tau + 0.5 * slope * tau * tau
    out = np.where(cross, np.maximum(out, np.abs(peak)), out)
    return out * (1.0 + 1e-9) + 1e-12


# ---------------------------------------------------------------------- the check
def check_clearance(problem_or_robot, scene=None, trajectory=None, x=None,
                    dense_factor: int = 20, accuracy: float = ACCURACY,
                    max_depth: int = MAX_DEPTH, times: np.ndarray | None = None
                    ) -> ClearanceCheck:
    """Certify the clearance of a trajectory in a scene (see the module docstring).

    Parameters
    ----------
    problem_or_robot : TrajectoryProblem or RobotModel
        A problem (its scene, grid and, with ``x``, trajectory are used), or a robot.
    scene : Scene, optional
        Default: the problem's.
    trajectory : SplineTrajectory or result, optional
        Default: the problem's trajectory of ``x``.
    x : ndarray, optional
        The problem's decision vector.
    dense_factor : int
        Grid density (x the problem's N points), as the verification's.
    accuracy : float
        The certified bound is refined to within this of the smallest sampled distance
        (m).
    max_depth : int
        Halvings of a grid interval at most.
    times : ndarray, optional
        Grid times (s) instead of the problem's grid (must include every knot time).

    Returns
    -------
    ClearanceCheck
    """
    problem = problem_or_robot if hasattr(problem_or_robot, "grid") else None
    robot = problem.robot if problem is not None else problem_or_robot
    if scene is None:
        scene = getattr(getattr(problem, "options", None), "scene", None)
    if scene is None:
        raise ValueError("check_clearance needs a scene")
    traj = getattr(trajectory, "trajectory", trajectory)
    if traj is None:
        if problem is None or x is None:
            raise ValueError("check_clearance needs a trajectory, or a problem and x")
        traj = problem.trajectory(x)
    if not isinstance(traj, SplineTrajectory):
        raise TypeError(f"trajectory must be a SplineTrajectory, got {type(traj).__name__}")
    geo = arm_geometry(robot, scene)
    cert = _certifier(geo)
    T = traj.duration
    if times is None:
        if problem is not None:
            t = problem.grid(dense_factor)[0] * T
        else:
            n = 100 * dense_factor + 1
            knots = np.concatenate([traj.knot_times(j) for j in range(traj.dof)])
            t = np.unique(np.concatenate([np.linspace(0.0, T, n), knots]))
    else:
        t = np.unique(np.asarray(times, float))
    q, qd, qdd = traj.states(t)
    pairs = cert.object_pairs()
    if not pairs:
        return ClearanceCheck(True, math.inf, [], 0.0, math.inf, geo.margin, int(t.size), 0,
                              0, 0, scene.self_collision, notes=list(geo.notes))
    # joint range (prismatic link lengths), rigorous: grid values plus what speed adds
    h_grid = np.diff(t)
    vmax_grid = _speed_max(qd[:-1], qd[1:], qdd[:-1], qdd[1:], h_grid)
    q_max = np.abs(q).max(axis=0) + (vmax_grid * h_grid[:, None]).max(axis=0)
    coefs = {(a, b): cert.coefficients(a, b, q_max) for _, a, b in pairs}
    placements: dict[float, list] = {}

    grid_q = {float(tt): qk for tt, qk in zip(t, q, strict=True)}

    def placed(tt: float) -> list:
        if tt not in placements:
            if len(placements) > 50_000:
                placements.clear()
            qq = grid_q[tt] if tt in grid_q else traj.states([tt])[0][0]
            placements[tt] = cert.place(qq)
        return placements[tt]

    centres = cert.centres(q)  # the cheap bounds of every pair at every grid sample
    n_exact = 0
    extra = 0

    def exact_at(a, b, tt):
        nonlocal n_exact
        n_exact += 1
        return cert.exact(a, b, placed(tt))

    # per object pair: sample times, lower bounds, levels (0 sphere, 1 hull, 2 exact)
    state = []
    best = (math.inf, 0.0, pairs[0])  # smallest exact distance: (d, t, pair)
    for pr in pairs:
        _, a, b = pr
        ell = cert.sphere_bounds(a, b, centres)
        state.append({"t": t.copy(), "ell": ell, "lvl": np.zeros(t.size, int),
                      "depth": np.zeros(t.size - 1, int), "qd": qd.copy(), "qdd": qdd.copy()})

    def upgrade(st, idx, pr) -> None:
        nonlocal best
        _, a, b = pr
        for i in idx:
            lvl = st["lvl"][i]
            if lvl >= 2:
                continue
            tt = float(st["t"][i])
            M = placed(tt)
            if lvl == 0 and (cert.hull[a] is not None or cert.hull[b] is not None):
                st["ell"][i] = max(st["ell"][i], cert.hull_bound(a, b, M))
                st["lvl"][i] = 1
            else:
                d = exact_at(a, b, tt)
                st["ell"][i], st["lvl"][i] = d, 2
                if d < best[0]:
                    best = (d, tt, pr)

    def bounds(st, pr) -> np.ndarray:
        _, a, b = pr
        h = np.diff(st["t"])
        qda, qdda = st["qd"], st["qdd"]
        vm = _speed_max(qda[:-1], qda[1:], qdda[:-1], qdda[1:], h)
        V = vm @ coefs[(a, b)]
        e = st["ell"]
        return 0.5 * (e[:-1] + e[1:] - V * h)

    # a first exact distance per pair, where its cheap bound is smallest
    for st, pr in zip(state, pairs, strict=True):
        i = int(np.argmin(st["ell"]))
        upgrade(st, [i], pr)
        upgrade(st, [i], pr)
    rounds = 0
    while True:
        rounds += 1
        # tight to `accuracy` near the smallest distance; far above the margin, only
        # certified above margin + TIGHT
        goal = min(best[0] - accuracy, geo.margin + TIGHT)
        worked = False
        for st, pr in zip(state, pairs, strict=True):
            B = bounds(st, pr)
            bad = np.flatnonzero((B < goal) & (st["depth"] < max_depth))
            if bad.size == 0:
                continue
            worked = True
            ends = np.unique(np.concatenate([bad, bad + 1]))
            todo = ends[st["lvl"][ends] < 2]
            if todo.size:
                upgrade(st, todo, pr)
                continue
            # both ends exact and still not closed: halve those intervals
            mids = 0.5 * (st["t"][bad] + st["t"][bad + 1])
            depth = st["depth"][bad] + 1
            _, a, b = pr
            vals = np.array([exact_at(a, b, float(m)) for m in mids])
            extra += mids.size
            for m, v in zip(mids, vals, strict=True):
                if v < best[0]:
                    best = (float(v), float(m), pr)
            pos = bad + 1
            st["t"] = np.insert(st["t"], pos, mids)
            st["ell"] = np.insert(st["ell"], pos, vals)
            st["lvl"] = np.insert(st["lvl"], pos, 2)
            _, qd_m, qdd_m = traj.states(mids)
            st["qd"] = np.insert(st["qd"], pos, qd_m, axis=0)
            st["qdd"] = np.insert(st["qdd"], pos, qdd_m, axis=0)
            dep = st["depth"].copy()
            dep[bad] = depth
            st["depth"] = np.insert(dep, pos, depth)
        if not worked or rounds > 10_000:
            break
    # the certified bound and where it is smallest
    worst = (math.inf, pairs[0])
    for st, pr in zip(state, pairs, strict=True):
        B = bounds(st, pr)
        v = float(min(B.min(), st["ell"].min()))
        if v < worst[0]:
            worst = (v, pr)
    clearance = worst[0]
    names = list(geo.pair_names(best[2][0]))  # where the closest sample is
    time = best[1]
    passed = bool(clearance >= geo.margin)
    reason = ""
    if not passed:
        if best[0] < 0:
            bn = list(geo.pair_names(best[2][0]))
            reason = (f"collision: {bn[0]} and {bn[1]} penetrate by {1000 * -best[0]:.3g} mm "
                      f"at t = {best[1]:.6g} s (exact meshes)")
        elif best[0] < geo.margin:
            bn = list(geo.pair_names(best[2][0]))
            reason = (f"clearance {1000 * best[0]:.3g} mm between {bn[0]} and {bn[1]} at "
                      f"t = {best[1]:.6g} s, below the margin {1000 * geo.margin:g} mm "
                      "(exact meshes)")
        else:
            wn = list(geo.pair_names(worst[1][0]))
            reason = (f"clearance not certified: between samples {wn[0]} and {wn[1]} "
                      f"may come within {1000 * clearance:.3g} mm (margin "
                      f"{1000 * geo.margin:g} mm)")
    return ClearanceCheck(passed, float(clearance), names, time, float(best[0]), geo.margin,
                          int(t.size), int(extra), len(geo.pairs), int(n_exact),
                          scene.self_collision, reason=reason, notes=list(geo.notes))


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


def _contained(cert, a: int, b: int, M: list) -> bool:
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


def check_postures(robot, scene, task) -> None:
    """Refuse a task whose start or end posture is in collision (exact meshes): surfaces
    that touch or cross, or one body wholly inside another's mesh (which no continuous
    motion from a clear posture can reach without touching, so the certificate needs it
    checked only here).

    Parameters
    ----------
    robot : RobotModel
    scene : Scene
    task : Task

    Raises
    ------
    InputError
        Naming the posture, the pair and the penetration depth.
    """
    geo = arm_geometry(robot, scene)
    cert = _certifier(geo)
    for label, q in task_postures(task):
        M = cert.place(q)
        for k, a, b in cert.object_pairs():
            d = cert.exact(a, b, M)
            na, nb = geo.pair_names(k)
            if d < 0 or (d == 0 and cert.depth(a, b, M) > 0):
                depth = max(cert.depth(a, b, M), -d)
                raise InputError(f"the {label} posture is in collision: {na} and {nb} "
                                 f"penetrate by {1000 * depth:.3g} mm (exact meshes); move "
                                 "the posture, change the scene or allow the pair")
            if cert.hull_bound(a, b, M) <= 0 and _contained(cert, a, b, M):
                raise InputError(f"the {label} posture is in collision: {na} and {nb}: one "
                                 "lies inside the other's mesh (exact meshes); move the "
                                 "posture, change the scene or allow the pair")

