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
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from .._deadline import Deadline
from ..errors import InputError
from ..model.scene.arm import ArmGeometry, arm_geometry
from ..model.scene.batch import cheap_lower_bounds
from ..model.spline import SplineTrajectory
from ..nlp.constraints.clearance import task_postures

ACCURACY = 1e-4  # m: the certified bound is refined to within this of the sampled minimum
# The check starts on the N points and the knots (DENSE_FACTOR x N) and halves intervals
# where the bound needs it: adaptive refinement measures a pair where it comes near, and
# only there (a 20x grid measured every close pair at 2,000 samples: 5-10x the work for the
# same certified values on MotionBenchMaker's Panda problems)
DENSE_FACTOR = 1
MAX_DEPTH = 21  # halvings of a grid interval: 1/20 of an interval of the 20x grid, 16 times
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


def certifier(geo: ArmGeometry) -> _Certifier:
    """The exact-distance certifier of an arm's geometry (built once, kept on ``geo``):
    what :func:`check_clearance` measures with, for a display that plots the same distances."""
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


# ---------------------------------------------------------------------- motions
class StateMotion:
    """A motion given by its states at any times, as the certified check sees it: postures,
    and the largest joint speed on an interval bounded as on a spline piece (qdd linear in
    between). Exact for a spline (:class:`SplineMotion`); for a smooth motion (a simulated
    torque history, the direct baselines') it holds to second order in the interval, so its
    samples should break at every switch of the inputs."""

    def __init__(self, states: Callable[[np.ndarray], tuple[np.ndarray, ...]]):
        self._states = states

    def states(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q, qd, qdd = self._states(np.asarray(t, float))[:3]
        return q, np.hstack([qd, qdd])

    def speed(self, ta, tb, aux_a, aux_b) -> np.ndarray:
        dof = aux_a.shape[1] // 2
        return _speed_max(aux_a[:, :dof], aux_b[:, :dof], aux_a[:, dof:], aux_b[:, dof:],
                          np.asarray(tb) - np.asarray(ta))


class SplineMotion(StateMotion):
    """A spline trajectory as the certified check sees it: postures at times, and the
    largest joint speed on an interval that lies within one piece (qdd is linear there)."""

    def __init__(self, traj: SplineTrajectory):
        super().__init__(traj.states)
        self.traj = traj


class PolylineMotion:
    """A joint-space polyline parametrised by s in [0, K-1] (waypoint k at s = k): the
    speed in s on segment k is ``|q_{k+1} - q_k|``, per joint."""

    def __init__(self, Q: np.ndarray):
        self.Q = np.atleast_2d(np.asarray(Q, float))
        self.dq = np.abs(np.diff(self.Q, axis=0))

    def segment(self, s: np.ndarray) -> np.ndarray:
        return np.clip(np.floor(s).astype(int), 0, len(self.Q) - 2)

    def states(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = np.asarray(s, float)
        k = self.segment(s)
        u = (s - k)[:, None]
        return self.Q[k] + u * (self.Q[k + 1] - self.Q[k]), s[:, None]

    def speed(self, ta, tb, aux_a, aux_b) -> np.ndarray:
        return self.dq[self.segment(0.5 * (np.asarray(ta) + np.asarray(tb)))]


@dataclass
class MotionClearance:
    """What :func:`certify_motion` found (m; times in the motion's own parameter)."""

    clearance: float  # certified lower bound over the whole motion
    best: float  # smallest exact distance at a sample
    best_time: float
    best_pair: int  # object pair (index into the batch's pairs) of ``best``
    worst_pair: int  # object pair of ``clearance``
    worst_time: float
    exact: int  # exact (final-level) distance evaluations
    extra: int  # samples added between the given ones
    uncertified: bool  # some interval reached max_depth without closing
    failures: list = field(default_factory=list)  # (time, pair, distance or inf), if asked


def certify_motion(batch, coef: np.ndarray, t: np.ndarray, motion, margin: float,
                   accuracy: float = ACCURACY, tight: float = TIGHT,
                   max_depth: int = MAX_DEPTH, stop_below: float | None = None,
                   failures: bool = False, budget: int | None = None,
                   deadline: Deadline | None = None) -> MotionClearance:
    """Certified clearance of a continuous motion, every object pair at once.

    Between two samples every point of a pair's bodies moves relative to the other body
    no faster than ``V = coef . speed`` (``coef`` (pairs, dof): m per unit joint speed), so
    the distance stays above ``(da + db - V h) / 2`` on the interval. Each sample starts with
    a cheap bound (bounding spheres, world boxes), then gets the hull layer's distance and
    then the exact one where the interval's bound falls short of the goal -- within
    ``accuracy`` of the smallest exact distance seen, or above ``margin + tight`` -- and
    intervals whose ends are both exact and still fall short are halved (``max_depth``
    times at most). Every round is one batched query of the compiled geometry
    (:class:`~strongarm.model.scene.batch.GeometryBatch`).

    Parameters
    ----------
    batch : GeometryBatch
    coef : ndarray (pairs, dof)
        Speed coefficients of every object pair of the batch.
    t : ndarray (S,)
        Sample times, increasing; every piece boundary of the motion among them.
    motion : SplineMotion or PolylineMotion
    margin : float
        Clearance to certify (m).
    accuracy, tight : float
        The goal above (m).
    max_depth : int
        Halvings of an interval.
    stop_below : float, optional
        Stop as soon as an exact distance below this is seen (the motion fails anyway).
    failures : bool
        Keep where the margin is not certified (:attr:`MotionClearance.failures`: a sample
        closer than the margin, with its distance, or an interval that did not close at
        ``max_depth``, with inf).
    budget : int, optional
        Distances the halving may evaluate at most: the intervals still open then are not
        certified (failures, with inf). A path that grazes an object (a planner's states
        checked at a margin of 0 may lie microns from it) would otherwise need ~V L / eps
        halvings along its whole grazing stretch; a certificate sets none. Counted over
        every distance beyond the first cheap bounds.
    deadline : Deadline, optional
        After it what is still open is not certified, as for ``budget`` (a planner's
        check; a certificate sets none).

    Returns
    -------
    MotionClearance
    """
    t = np.asarray(t, float)
    Q, aux = motion.states(t)
    P = batch.place(Q)
    a, b = batch.pair_a, batch.pair_b
    n_pairs = a.size
    ell = cheap_lower_bounds(batch, P, a, b)  # (S, pairs)
    lvl = np.zeros(ell.shape, np.int8)  # 0 cheap, 1 hull, 2 exact
    # primitives, and meshes whose hull lies within CONVEX_TOL of them (the Panda's): the
    # hull layer's distance stands for the exact one, except where it would decide the
    # margin (there the mesh is measured); a non-convex mesh always gets its own distance
    final_at_hull = batch.convex
    h = np.diff(t)
    V = motion.speed(t[:-1], t[1:], aux[:-1], aux[1:]) @ coef.T  # (S-1, pairs)
    state = {"best": (math.inf, 0.0, 0), "exact": 0}
    failed: list = []

    def note(d, tt, pr) -> None:
        if failures and d.size and len(failed) < 10_000:
            low = np.flatnonzero(d < margin)
            failed.extend(zip(tt[low].tolist(), pr[low].tolist(), d[low].tolist(),
                              strict=True))
        if d.size:
            i = int(np.argmin(d))
            if d[i] < state["best"][0]:
                state["best"] = (float(d[i]), float(tt[i]), int(pr[i]))

    def upgrade(si: np.ndarray, pj: np.ndarray) -> None:
        """One level up for grid samples si of pairs pj."""
        zero = lvl[si, pj] == 0
        if zero.any():
            s0, p0 = si[zero], pj[zero]
            d, _ = batch.distances(P, s0, a[p0], b[p0], "hull")
            d = _mesh_where_it_decides(batch, P, s0, p0, d, margin)
            ell[s0, p0] = np.maximum(ell[s0, p0], d)
            fin = final_at_hull[p0]
            ell[s0[fin], p0[fin]] = d[fin]
            lvl[s0, p0] = np.where(fin, 2, 1)
            state["exact"] += int(fin.sum())
            note(d[fin], t[s0[fin]], p0[fin])
        one = ~zero
        if one.any():
            s1, p1 = si[one], pj[one]
            d, _ = batch.distances(P, s1, a[p1], b[p1], "exact")
            ell[s1, p1], lvl[s1, p1] = d, 2
            state["exact"] += d.size
            note(d, t[s1], p1)

    def goal() -> float:
        return min(state["best"][0] - accuracy, margin + tight)

    def stopped() -> bool:
        return stop_below is not None and state["best"][0] < stop_below

    # a first exact distance per pair where its cheap bound is smallest: "best" early
    first = np.argmin(ell, axis=0)
    pairs = np.arange(n_pairs)
    near = ell[first, pairs] < margin + tight
    for _ in range(2):
        upgrade(first[near], pairs[near])
    delegated = np.zeros(V.shape, bool)

    def over(more: int) -> bool:  # a planner's check out of budget or time: rest uncertified
        return (budget is not None and state["exact"] + more > budget) or (
            deadline is not None and deadline.expired())

    cut = False
    while not stopped():
        B = 0.5 * (ell[:-1] + ell[1:] - V * h[:, None])
        bad = (B < goal()) & ~delegated
        if not bad.any():
            break
        if over(2 * int(bad.sum())):
            cut = True
            delegated |= bad
            break
        i, j = np.nonzero(bad)
        ends_s = np.concatenate([i, i + 1])
        ends_p = np.concatenate([j, j])
        todo = lvl[ends_s, ends_p] < 2
        if not todo.any():  # both ends exact: halve those intervals
            delegated[i, j] = True
            continue
        key = np.unique(ends_s[todo] * n_pairs + ends_p[todo])
        upgrade(key // n_pairs, key % n_pairs)
    # intervals whose ends are exact and still short of the goal: halved, all at once
    i, j = np.nonzero(delegated)
    B = 0.5 * (ell[:-1] + ell[1:] - V * h[:, None])
    # B bounds the distance on its whole interval, ends included (d(ta) >= ea and
    # d(ta) >= eb - V h, so d(ta) >= their mean >= B): the certified clearance is its minimum
    done = np.where(delegated, np.inf, B)
    worst_grid = np.unravel_index(int(np.argmin(done)), done.shape) if done.size else (0, 0)
    worst = (float(done[worst_grid]) if done.size else math.inf, int(worst_grid[1]),
             float(t[worst_grid[0]]) if done.size else 0.0)
    ta, tb = t[i], t[i + 1]
    ea, eb = ell[i, j], ell[i + 1, j]
    xa, xb = aux[i], aux[i + 1]
    pj = j
    depth = np.zeros(i.size, int)
    extra = 0
    uncertified = False
    while pj.size and not stopped():
        Vi = np.einsum("md,md->m", motion.speed(ta, tb, xa, xb), coef[pj])
        Bi = 0.5 * (ea + eb - Vi * (tb - ta))
        g = goal()
        # an end below the goal can never close its interval (B tends to the ends' mean):
        # it is a failure already noted, not a reason to halve it 2^max_depth times
        split = (Bi < g) & (depth < max_depth) & (np.minimum(ea, eb) >= g)
        closed = ~split
        if closed.any():
            v = Bi[closed]
            k = int(np.argmin(v))
            if v[k] < worst[0]:
                worst = (float(v[k]), int(pj[closed][k]), float(ta[closed][k]))
            open_ = (depth[closed] >= max_depth) & (Bi[closed] < margin)
            uncertified |= bool(open_.any())
            if failures and open_.any():
                failed.extend((float(x), int(y), math.inf) for x, y in
                              zip(ta[closed][open_], pj[closed][open_], strict=True))
        if not split.any():
            break
        if cut or over(int(split.sum())):  # the rest: not certified
            uncertified = True
            if failures:
                failed.extend((float(x), int(y), math.inf) for x, y in
                              zip(ta[split], pj[split], strict=True))
            break
        ta, tb, ea, eb, xa, xb, pj, depth = (x[split] for x in (ta, tb, ea, eb, xa, xb, pj,
                                                                depth))
        tm = 0.5 * (ta + tb)
        Qm, xm = motion.states(tm)
        Pm = batch.place(Qm)
        rows = np.arange(tm.size)
        dm = np.empty(tm.size)
        for layer, sel in (("hull", final_at_hull[pj]), ("exact", ~final_at_hull[pj])):
            if sel.any():
                dm[sel], _ = batch.distances(Pm, rows[sel], a[pj[sel]], b[pj[sel]], layer)
        dm = _mesh_where_it_decides(batch, Pm, rows, pj, dm, margin)
        state["exact"] += dm.size
        extra += dm.size
        note(dm, tm, pj)
        ta, tb = np.concatenate([ta, tm]), np.concatenate([tm, tb])
        ea, eb = np.concatenate([ea, dm]), np.concatenate([dm, eb])
        xa, xb = np.concatenate([xa, xm]), np.concatenate([xm, xb])
        pj, depth = np.concatenate([pj, pj]), np.concatenate([depth, depth]) + 1
    if stopped():
        worst = (min(worst[0], state["best"][0]), state["best"][2], state["best"][1])
    d, tt, pr = state["best"]
    return MotionClearance(float(min(worst[0], d)), d, tt, pr, worst[1], worst[2],
                           state["exact"], extra, uncertified, sorted(failed))


def _mesh_where_it_decides(batch, P, rows, pairs, d, margin) -> np.ndarray:
    """Hull distances ``d`` of convex mesh pairs replaced by the meshes' own where they fall
    below the margin (the hull may touch where the mesh does not)."""
    sel = batch.meshed[pairs] & batch.convex[pairs] & (d < margin)
    if sel.any():
        d = d.copy()
        d[sel], _ = batch.distances(P, rows[sel], batch.pair_a[pairs[sel]],
                                    batch.pair_b[pairs[sel]], "exact")
    return d


# ---------------------------------------------------------------------- the check
def pair_coefficients(geo: ArmGeometry, batch, q_max: np.ndarray) -> np.ndarray:
    """Speed coefficients (pairs, dof) of every object pair of ``batch`` for joint
    positions up to ``q_max`` in magnitude (prismatic link lengths)."""
    cert = certifier(geo)
    return np.array([cert.coefficients(int(x), int(y), q_max)
                     for x, y in zip(batch.pair_a, batch.pair_b, strict=True)]
                    ).reshape(batch.n_pairs, -1)


def check_clearance(problem_or_robot, scene=None, trajectory=None, x=None,
                    dense_factor: int = DENSE_FACTOR, accuracy: float = ACCURACY,
                    max_depth: int = MAX_DEPTH, times: np.ndarray | None = None,
                    quick: bool = False) -> ClearanceCheck:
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
        Initial grid density (x the problem's N points); the bisection refines it.
    accuracy : float
        The certified bound is refined to within this of the smallest sampled distance
        (m).
    max_depth : int
        Halvings of a grid interval at most.
    times : ndarray, optional
        Grid times (s) instead of the problem's grid (must include every knot time).
    quick : bool
        Stop at the first sample closer than the margin (the check fails: its clearance
        and closest sample are then only what was seen so far).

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
    T = traj.duration
    if times is None:
        if problem is not None:
            t = problem.grid(dense_factor)[0] * T
        else:
            t = default_times(traj, dense_factor)
    else:
        t = np.unique(np.asarray(times, float))
    return check_motion_clearance(geo, t, SplineMotion(traj), accuracy, max_depth, quick)


def check_motion_clearance(geo: ArmGeometry, t: np.ndarray, motion: StateMotion,
                           accuracy: float = ACCURACY, max_depth: int = MAX_DEPTH,
                           quick: bool = False) -> ClearanceCheck:
    """Certify the clearance of any motion of an arm in its scene (see
    :func:`check_clearance`, which calls this for a spline).

    Parameters
    ----------
    geo : ArmGeometry
        The arm in its scene (:func:`strongarm.model.scene.arm.arm_geometry`).
    t : ndarray
        Sample times (s), increasing, with every piece boundary of the motion.
    motion : StateMotion
        The motion (:class:`SplineMotion` for a plan).
    accuracy, max_depth, quick
        As for :func:`check_clearance`.

    Returns
    -------
    ClearanceCheck
    """
    from ..model.scene.batch import geometry_batch

    t = np.asarray(t, float)
    batch = geometry_batch(geo)
    if not batch.n_pairs:
        return ClearanceCheck(True, math.inf, [], 0.0, math.inf, geo.margin, int(t.size), 0,
                              0, 0, geo.scene.self_collision, notes=list(geo.notes))
    q, aux = motion.states(t)
    dof = q.shape[1]
    qd, qdd = aux[:, :dof], aux[:, dof:]
    # joint range (prismatic link lengths), rigorous: grid values plus what speed adds
    h_grid = np.diff(t)
    vmax_grid = _speed_max(qd[:-1], qd[1:], qdd[:-1], qdd[1:], h_grid)
    q_max = np.abs(q).max(axis=0) + (vmax_grid * h_grid[:, None]).max(axis=0)
    coef = pair_coefficients(geo, batch, q_max)
    mc = certify_motion(batch, coef, t, motion, geo.margin, accuracy, TIGHT,
                        max_depth, stop_below=geo.margin if quick else None)
    return _report(geo, batch, mc, int(t.size), geo.scene)


def default_times(traj: SplineTrajectory, dense_factor: int = DENSE_FACTOR) -> np.ndarray:
    """The check's grid without a problem: 100 x ``dense_factor`` + 1 even times and every
    knot time (s)."""
    n = 100 * dense_factor + 1
    knots = np.concatenate([traj.knot_times(j) for j in range(traj.dof)])
    return np.unique(np.concatenate([np.linspace(0.0, traj.duration, n), knots]))


def _report(geo: ArmGeometry, batch, mc: MotionClearance, samples: int, scene
            ) -> ClearanceCheck:
    body = batch.pair_row
    names = list(geo.pair_names(int(body[mc.best_pair])))  # where the closest sample is
    margin = geo.margin
    passed = bool(mc.clearance >= margin)
    reason = ""
    if not passed:
        if mc.best < 0:
            reason = (f"collision: {names[0]} and {names[1]} penetrate by "
                      f"{1000 * -mc.best:.3g} mm at t = {mc.best_time:.6g} s (exact meshes)")
        elif mc.best < margin:
            reason = (f"clearance {1000 * mc.best:.3g} mm between {names[0]} and {names[1]} "
                      f"at t = {mc.best_time:.6g} s, below the margin {1000 * margin:g} mm "
                      "(exact meshes)")
        else:
            wn = list(geo.pair_names(int(body[mc.worst_pair])))
            reason = (f"clearance not certified: between samples {wn[0]} and {wn[1]} "
                      f"may come within {1000 * mc.clearance:.3g} mm (margin "
                      f"{1000 * margin:g} mm)")
    return ClearanceCheck(passed, float(mc.clearance), names, mc.best_time, float(mc.best),
                          margin, samples, int(mc.extra), len(geo.pairs), int(mc.exact),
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
    cert = certifier(geo)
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

