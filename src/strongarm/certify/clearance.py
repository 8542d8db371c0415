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

from .._deadline import Deadline
from ..errors import InputError
from ..model.scene.arm import ArmGeometry, arm_geometry
from ..model.scene.batch import cheap_lower_bounds
from ..model.spline import SplineTrajectory
from ..nlp.constraints.clearance import task_postures
from .certifier import certifier, contained
from .motions import SplineMotion, StateMotion, speed_max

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

    Long because its rounds share one state (each sample's bound and level, the open
    intervals, the best distance so far, the budget and deadline) that closures read and
    update; split, every piece would take and return all of it.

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
    vmax_grid = speed_max(qd[:-1], qd[1:], qdd[:-1], qdd[1:], h_grid)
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
            if cert.hull_bound(a, b, M) <= 0 and contained(cert, a, b, M):
                raise InputError(f"the {label} posture is in collision: {na} and {nb}: one "
                                 "lies inside the other's mesh (exact meshes); move the "
                                 "posture, change the scene or allow the pair")

