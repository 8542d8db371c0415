"""Collision-free joint paths that seed the optimisation, and their timing along the path.

The path planner stays behind this module (OMPL today) so that it can be swapped:

* :func:`plan_path` -- RRT-Connect (OMPL) in the box of the joint position limits, on
  the certificate's own geometry (:attr:`~strongarm.model.scene.arm.ArmGeometry.geometry`:
  the URDF's exact collision meshes, the obstacles) and its pairs (arm against scene,
  self-collision pairs minus the SRDF's and the scene's ``allow``). A posture is valid when
  every pair is at least ``margin + padding`` apart, decided cheaply first: the bounding
  spheres of :class:`~strongarm.certify.certifier.Certifier` against each other or an
  obstacle's box, for every pair at once, then coal collision tests with that security
  margin on the certifier's convex hulls and then on the exact meshes, only for the pairs
  the bounds leave (in C++ through Pinocchio). The padding (5 mm) gives the path room
  that sampling alone does not prove; it fades to nothing within :data:`TAPER` rad of the
  start and goal, since grasp postures sit millimetres from their object, and it is
  dropped for the rest of the time limit when no padded path was found in a tenth of it
  (passages narrower than that exist: a tall bookshelf of MotionBenchMaker's). Motions
  are checked every ``resolution`` rad of joint-space distance; the path is then shortened by
  OMPL's ``PathSimplifier`` (vertex reduction and partial shortcuts, not its B-spline
  smoothing, which :func:`time_path` replaces), and every segment of the result is
  *certified* clear at the margin: along a straight joint-space segment a body's points
  move, relative to the other body of a pair, by at most ``sum_i |dq_i| R_i`` (the
  clearance check's speed coefficients), so the distance between two checked postures
  is at least ``(da + db - sum_i |dq_i| R_i) / 2``; segments are halved where that bound
  is below the margin (sphere and hull bounds first, exact distances where needed). Where
  a segment fails, a window about the failure is planned again at a finer resolution.
* :func:`time_path` -- a cubic spline through the waypoints (chord-length parameter),
  pulled towards the certified polyline where it would collide, timed by TOPP-RA
  (``toppra``) under the velocity, acceleration and torque limits, at rest at both ends.

Both are seeds: :func:`strongarm.planning.seeds.fit_knots` turns the timed samples into
spline knots, which the NLP re-optimises and the certificate checks again; neither is
ever returned as the plan itself.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields

import numpy as np

from .. import _deadline, defaults
from .._deadline import Deadline, expired
from .._interrupt import interrupted, interruptible
from ..errors import InputError
from ..model.scene.arm import arm_geometry

TIME_LIMIT = defaults.PATH_TIME_LIMIT  # s, for the planner (simplification and repairs: their own)
# rad, joint-space (L2) distance between the postures checked on a motion: about MoveIt's
# default for the Panda (0.005 of the joint box's diagonal, 0.06 rad); what it misses
# between them the certified check of the result catches
RESOLUTION = defaults.PATH_RESOLUTION
PADDING = defaults.PATH_PADDING  # m, extra clearance asked of checked postures away from the ends
HOLD_TAPER = 0.5  # rad: near an end that needs more of the limits to hold, it is allowed
TAPER = 0.2  # rad, distance from the start or goal over which the padding grows to full
MAX_DEPTH = 24  # halvings of a segment in the certified check
REPAIRS = 3  # rounds of re-planning uncertified segments
PADDED_SHARE = 0.1  # of the time limit, searched with the padding before without it
SIMPLIFY_ROUNDS = 5
# A joint that may turn more than a full turn (a UR arm's +-2 pi) first searched within pi
# of its start-goal span: in the whole box RRT-Connect's path winds the wrists through
# 10-16 rad where 1-2 suffice (MotionBenchMaker box scenes with a UR5), and TOPP-RA then
# times 7 s where the NLP finds 0.75 s. The whole box is searched after NARROW_SHARE.
TURN = 2 * math.pi
NARROW_SHARE = 0.5
# rad, RRT-Connect's longest step. OMPL's default (a fifth of the box's diagonal, 2.5 rad
# for the Panda) fails most extensions out of a grasp posture millimetres from its object:
# on MotionBenchMaker's Panda problems 0.3 rad found paths 3-30x sooner, and in cages and
# tall shelves where the default found none in 30 s.
RANGE = 0.3
DEFAULT_VELOCITY = (2.0, 1.0)  # rad/s, m/s (revolute, prismatic) where limits give none
DEFAULT_ACCELERATION = (10.0, 5.0)  # rad/s^2, m/s^2
LIMIT_SHARE = 0.98  # TOPP-RA enforces limits at grid points only: aim a little below
SPLINE_STEP = 0.01  # rad, spacing of the spline's checked postures in time_path
SPLINE_ROUNDS = 4  # then the polyline itself, at rest at each waypoint
# distances one polyline check may evaluate: beyond, its open chords are not certified. On
# MBM problems 0001-0003 of each scenario a check needs 1,900-5,100 (<= 0.04 s); a path that
# grazes an object (states checked at a margin of 0, microns from it: table_under_pick 0018
# at 5 kg, an LBKPIECE path) needed 200,000 mesh distances and more (minutes; ~40 us each)
POLYLINE_BUDGET = 25_000
PLANNER = "RRT-Connect (OMPL)"
# OMPL planners plan_path may use: RRT-Connect first (fastest on most MotionBenchMaker
# problems); KPIECE's lazy bidirectional variant where RRT-Connect finds no path (under the
# tables of table_under_pick 0013 it needs 0.3-0.7 s, RRT-Connect 0.9-4.3 s, same checker)
PLANNERS = {"RRT-Connect": "RRTConnect", "LBKPIECE": "LBKPIECE1"}


class PathNotFound(RuntimeError):
    """No collision-free path was found (in the time, or none certified).

    Attributes
    ----------
    stats : dict
        What was tried: ``time_limit_s``, ``plan_s``, ``states_checked``, ...
    """

    def __init__(self, message: str, stats: dict | None = None):
        super().__init__(message)
        self.stats = dict(stats or {})


@dataclass
class JointPath:
    """A collision-free joint path (a polyline in joint space) and how it was found.

    Attributes
    ----------
    waypoints : ndarray (K, dof)
        The simplified path, from the start to the goal (rad, m); every segment between
        consecutive waypoints is certified clear at ``margin_m``.
    planned : ndarray (L, dof)
        The planner's path before simplification.
    margin_m : float
        Clearance every segment keeps (certified).
    padding_m : float
        Extra clearance asked of the checked postures away from the ends (0 if the
        planner had to do without it).
    resolution_rad : float
        Joint-space distance between the postures checked on a motion.
    seed : int
    planner : str
    phases : dict
        Per phase (``setup``: geometry and the end postures; ``direct``: the straight
        line's certified check; ``plan``; ``simplify``; ``certify``: the certified check
        of the result and any repairs), ``{"s": wall time, "states": postures the
        validity checker was asked about, "exact": exact-mesh evaluations}``.
    total_s : float
        Wall time of the whole call (s).
    repairs : int
        Segments planned again because the certified check failed on them.
    direct : bool
        The straight joint-space line was certified clear (no planner call).
    notes : list of str
    """

    waypoints: np.ndarray
    planned: np.ndarray
    margin_m: float
    padding_m: float
    resolution_rad: float
    seed: int
    planner: str
    phases: dict
    total_s: float
    repairs: int = 0
    direct: bool = False
    notes: list = field(default_factory=list)
    _checker: object = field(default=None, repr=False, compare=False)

    def _phase(self, name: str, what: str):
        return self.phases.get(name, {}).get(what, 0)

    @property
    def plan_s(self) -> float:
        """Wall time of the planner (s)."""
        return float(self._phase("plan", "s"))

    @property
    def simplify_s(self) -> float:
        """Wall time of the simplification (s)."""
        return float(self._phase("simplify", "s"))

    @property
    def certify_s(self) -> float:
        """Wall time of the certified checks (the straight line's, the result's, repairs)."""
        return float(self._phase("direct", "s") + self._phase("certify", "s"))

    @property
    def states_checked(self) -> int:
        """Postures the validity checker was asked about, in all."""
        return int(sum(p["states"] for p in self.phases.values()))

    @property
    def exact_distances(self) -> int:
        """Exact-mesh evaluations (collision tests and certified distances), in all."""
        return int(sum(p["exact"] for p in self.phases.values()))

    @property
    def length(self) -> float:
        """Joint-space length of :attr:`waypoints` (L2, rad)."""
        return _length(self.waypoints)

    @property
    def planned_length(self) -> float:
        """Joint-space length of :attr:`planned` (L2, rad)."""
        return _length(self.planned)

    def resample(self, step: float = SPLINE_STEP) -> np.ndarray:
        """Postures along the polyline, at most ``step`` apart (rad), waypoints included.

        Parameters
        ----------
        step : float
            Largest joint-space distance between consecutive postures.
        """
        return _densify(self.waypoints, step)

    def summary(self) -> str:
        """One paragraph for the output."""
        if self.direct:
            found = f"the straight joint-space line is clear (checked in {self.certify_s:.2f} s)"
        else:
            found = (f"path found in {self.plan_s:.2f} s ({self.planner}, "
                     f"{self._phase('plan', 'states')} postures checked), shortened from "
                     f"{self.planned_length:.3g} to {self.length:.3g} rad "
                     f"({len(self.planned)} -> {len(self.waypoints)} waypoints) in "
                     f"{self.simplify_s:.2f} s, certified clear in {self.certify_s:.2f} s")
            if self.repairs:
                found += f" after {self.repairs} segment(s) planned again"
        return f"{found}; {self.total_s:.2f} s in all, margin {1000 * self.margin_m:g} mm"

    def to_dict(self) -> dict:
        """JSON-ready form (rad, m, s)."""
        d = {f.name: getattr(self, f.name) for f in fields(self) if not f.name.startswith("_")}
        d["phases"] = {k: dict(v) for k, v in self.phases.items()}
        d["notes"] = list(self.notes)
        d["waypoints"] = self.waypoints.tolist()
        d["planned"] = self.planned.tolist()
        d["length_rad"], d["planned_length_rad"] = self.length, self.planned_length
        d["states_checked"], d["exact_distances"] = self.states_checked, self.exact_distances
        return d


@dataclass
class TimedPath:
    """Samples of a trajectory along a path (a seed for :func:`~strongarm.planning.seeds.
    fit_knots`), at rest at both ends.

    Attributes
    ----------
    t : ndarray (K,)
        Times (s), from 0 to :attr:`duration`.
    q, qd, qdd : ndarray (K, dof)
        Positions, velocities, accelerations.
    duration : float
        T (s).
    max_velocity, max_acceleration : ndarray (dof,)
        The limits the timing respects (rad/s, rad/s^2; defaults where the limits give
        none).
    torque : bool
        Torque limits were imposed too.
    knots : ndarray (M, dof)
        The spline's interpolation points (the path's waypoints and any added to keep it
        near the certified polyline), or the waypoints when the spline would not stay
        clear and the polyline was timed instead, at rest at each of them (a note says
        so).
    clear : bool or None
        The chords between postures of the spline :data:`SPLINE_STEP` rad apart are
        certified clear at the margin (as the path's segments are) and the postures within
        the position limits; None if no scene was known (the limits hold then too, unless
        a note says otherwise).
    time_s : float
        Wall time (s).
    notes : list of str
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    duration: float
    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    torque: bool
    knots: np.ndarray
    clear: bool | None
    time_s: float
    notes: list = field(default_factory=list)

    def samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, q, qd)``, as :func:`~strongarm.planning.seeds.fit_knots` takes them."""
        return self.t, self.q, self.qd

    def summary(self) -> str:
        """One line for the output."""
        what = "velocity, acceleration" + (" and torque" if self.torque else "") + " limits"
        clear = {True: "clear", False: "NOT clear", None: "not checked"}[self.clear]
        return (f"timed along the path by TOP-RA under {what}: T = {self.duration:.3g} s "
                f"({len(self.knots)} spline points, {clear}) in {self.time_s:.2f} s")


# ---------------------------------------------------------------------- helpers
def _length(Q: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(Q, axis=0), axis=1).sum()) if len(Q) > 1 else 0.0


def _densify(Q: np.ndarray, step: float) -> np.ndarray:
    out = [Q[:1]]
    for a, b in zip(Q[:-1], Q[1:], strict=True):
        n = max(1, math.ceil(np.linalg.norm(b - a) / step))
        s = np.arange(1, n + 1)[:, None] / n
        out.append(a + s * (b - a))
    return np.vstack(out)


def _vector(v, dof: int, label: str) -> np.ndarray:
    try:
        a = np.asarray(v, float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{label} must be {dof} numbers, got {v!r}") from None
    if a.size != dof or not np.all(np.isfinite(a)):
        raise InputError(f"{label} must be {dof} finite numbers (one per joint), got "
                         f"{a.tolist()}")
    return a


def _bounds(robot, limits, start, goal) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The joint box: the limits' position bounds, else the URDF's; a joint without
    either gets start/goal +- pi."""
    notes = []
    if limits is not None:
        lo, hi = np.array(limits.position_lower, float), np.array(limits.position_upper, float)
    elif hasattr(robot, "urdf_limits"):
        u = robot.urdf_limits()
        lo, hi = np.array(u["position_lower"], float), np.array(u["position_upper"], float)
    else:
        lo, hi = np.full(robot.dof, -np.inf), np.full(robot.dof, np.inf)
    free = ~(np.isfinite(lo) & np.isfinite(hi))
    if free.any():
        lo[free] = np.minimum(start, goal)[free] - math.pi
        hi[free] = np.maximum(start, goal)[free] + math.pi
        names = [robot.joint_names[j] for j in np.flatnonzero(free)]
        notes.append(f"no position limits for {', '.join(names)}: searched start/goal +- pi")
    for label, q in (("start", start), ("goal", goal)):
        out = np.flatnonzero((q < lo - 1e-9) | (q > hi + 1e-9))
        if out.size:
            j = int(out[0])
            raise InputError(f"the {label} posture is outside the position limits: "
                             f"{robot.joint_names[j]} = {q[j]:.6g}, limits [{lo[j]:.6g}, "
                             f"{hi[j]:.6g}]")
    # a posture on a limit to rounding is inside OMPL's box (else "invalid start")
    ends = np.vstack([start, goal])
    return np.minimum(lo, ends.min(axis=0)), np.maximum(hi, ends.max(axis=0)), notes


def _narrowed(lo: np.ndarray, hi: np.ndarray, start: np.ndarray, goal: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """The first box searched: joints whose range exceeds a full turn kept within pi of
    their start-goal span (see :data:`TURN`); the others as they are."""
    wide = (hi - lo) > TURN
    nlo, nhi = lo.copy(), hi.copy()
    nlo[wide] = np.maximum(lo, np.minimum(start, goal) - math.pi)[wide]
    nhi[wide] = np.minimum(hi, np.maximum(start, goal) + math.pi)[wide]
    return nlo, nhi


# ---------------------------------------------------------------------- checking
class _Checker:
    """Validity of postures and certified clearance of straight joint-space segments, on
    the certificate's geometry and pairs, through the compiled batch
    (:class:`~strongarm.model.scene.batch.GeometryBatch`).

    A posture is valid when no checked pair is closer than the threshold: the objects'
    world boxes first, then coal's collision test with that security margin on the convex
    hulls and, where a hull is hit, on the meshes themselves. A segment is certified by
    :func:`~strongarm.certify.clearance.certify_motion` (bound on the approach between
    two postures from the speed coefficients, halving where it falls short).
    """

    def __init__(self, robot, scene, margin: float | None, padding: float,
                 ends: tuple[np.ndarray, ...] = (), taper: float = TAPER):
        from ..model.scene.batch import geometry_batch

        self.geo = geo = arm_geometry(robot, scene)
        self.batch = geometry_batch(geo)
        self.margin = geo.margin if margin is None else float(margin)
        if not (math.isfinite(self.margin) and self.margin >= 0):
            raise InputError(f"margin must be finite and >= 0 m, got {margin!r}")
        self.padding = float(padding)
        self.ends = [np.asarray(e, float) for e in ends]
        self.taper = float(taper)
        self.states = 0
        self.exact = 0
        self.coef = np.zeros((self.batch.n_pairs, geo.model.njoints - 1))
        self._q_max = None
        self.hold = None  # (model, data, lower, upper): torques that hold a posture at rest

    def hold_within(self, robot, limits, share: float) -> bool:
        """Accept only postures the arm (with its payload) holds at rest within ``share``
        of the torque limits, the ends within what they need themselves (tapered over
        :data:`HOLD_TAPER` rad); False (and no hold) where an end cannot be held at all."""
        model = robot.pinocchio_model()
        self.hold = (model, model.createData(), np.asarray(limits.torque_lower, float),
                     np.asarray(limits.torque_upper, float), (float(share), []))
        ends = [(e, self.hold_ratio(e)) for e in self.ends]
        if any(r > 1.0 for _, r in ends):
            self.hold = None
            return False
        self.hold = self.hold[:4] + ((float(share), [(e, r) for e, r in ends if r > share]),)
        return True

    def threshold(self, q: np.ndarray) -> float:
        if not self.padding:
            return self.margin
        near = min((float(np.linalg.norm(q - e)) for e in self.ends), default=math.inf)
        return self.margin + self.padding * min(1.0, near / self.taper)

    def valid(self, q: np.ndarray) -> bool:
        """No pair closer than :meth:`threshold` at q (and, with a hold, the posture held
        at rest)."""
        self.states += 1
        q = np.asarray(q, float)
        if self.batch.first_collision(q[None], self.threshold(q))[0] >= 0:
            return False
        return self.hold is None or self._held(q)

    def valid_many(self, Q: np.ndarray) -> np.ndarray:
        """:meth:`valid` at every row of Q, in one call."""
        Q = np.atleast_2d(np.asarray(Q, float))
        self.states += len(Q)
        thr = self.margin
        if self.padding:
            near = np.min([np.linalg.norm(Q - e, axis=1) for e in self.ends], axis=0) \
                if self.ends else np.full(len(Q), np.inf)
            thr = self.margin + self.padding * np.minimum(1.0, near / self.taper)
        ok = self.batch.first_collision(Q, thr) < 0
        if self.hold is not None:
            ok &= np.array([self._held(q) for q in Q])
        return ok

    def hold_ratio(self, q: np.ndarray) -> float:
        """The largest share of a torque limit that holds the arm at rest at q."""
        import pinocchio as pin

        model, data, lower, upper, _ = self.hold
        g = pin.computeGeneralizedGravity(model, data, np.asarray(q, float))
        return float(np.max(np.where(g >= 0, g / upper, g / lower)))

    def _held(self, q: np.ndarray) -> bool:
        """The arm with its payload can be held at rest at q within the hold share -- or,
        within :data:`HOLD_TAPER` rad of an end that needs more, what that end needs."""
        share, ends = self.hold[4]
        allowed = share
        for e, r in ends:
            w = 1.0 - float(np.linalg.norm(q - e)) / HOLD_TAPER
            if w > 0:
                allowed = max(allowed, share + (r - share) * w)
        return self.hold_ratio(q) <= allowed

    def closest(self, q: np.ndarray) -> tuple[float, int]:
        """Smallest exact distance at q (negative: penetration depth) and its pair (index
        into ``geo.pairs``)."""
        b = self.batch
        if not b.n_pairs:
            return math.inf, -1
        P = b.place(np.asarray(q, float)[None])
        rows = np.zeros(b.n_pairs, int)
        d, _ = b.distances(P, rows, b.pair_a, b.pair_b, "exact")
        # a mesh touching its neighbour reads 0: the hull's depth says how far
        hull, _ = b.distances(P, rows, b.pair_a, b.pair_b, "hull")
        d = np.where((d <= 0) & b.meshed, np.minimum(d, hull), d)
        self.exact += 2 * b.n_pairs
        i = int(np.argmin(d))
        return float(d[i]), int(b.pair_row[i])

    # straight segments
    def prepare(self, Q: np.ndarray) -> None:
        """Speed coefficients for segments within the range of the postures Q."""
        from ..certify.clearance import pair_coefficients

        q_max = np.abs(np.asarray(Q, float)).max(axis=0)
        if self._q_max is not None and np.all(q_max <= self._q_max):
            return
        self._q_max = q_max if self._q_max is None else np.maximum(q_max, self._q_max)
        self.coef = pair_coefficients(self.geo, self.batch, self._q_max)

    def polyline(self, Q: np.ndarray) -> list[tuple[int, float, str]]:
        """Segments of Q not certified clear at the margin: (index, where in [0, 1], why)."""
        from ..certify.clearance import certify_motion
        from ..certify.motions import PolylineMotion

        Q = np.atleast_2d(np.asarray(Q, float))
        if len(Q) < 2 or not self.batch.n_pairs:
            return []
        self.prepare(Q)
        mc = certify_motion(self.batch, self.coef, np.arange(len(Q), dtype=float),
                            PolylineMotion(Q), self.margin, accuracy=-math.inf, tight=0.0,
                            max_depth=MAX_DEPTH, failures=True, budget=POLYLINE_BUDGET,
                            deadline=_deadline.current())
        self.exact += mc.exact
        bad = {}
        for s_fail, pair, value in mc.failures:
            k = min(int(s_fail), len(Q) - 2)
            if k not in bad:
                na, nb = self.geo.pair_names(int(self.batch.pair_row[pair]))
                why = (f"{na} and {nb} {1000 * value:.3g} mm apart (exact meshes)"
                       if math.isfinite(value) else
                       f"{na} and {nb}: clearance not certified between samples")
                bad[k] = (k, float(s_fail - k), why)
        return [bad[k] for k in sorted(bad)]

    def segment(self, qa: np.ndarray, qb: np.ndarray) -> tuple[bool, float, str]:
        """Whether the straight segment qa -> qb keeps every pair at least the margin
        apart (certified), else (False, where on it in [0, 1], why)."""
        bad = self.polyline(np.vstack([qa, qb]))
        return (True, 1.0, "") if not bad else (False, bad[0][1], bad[0][2])


# ---------------------------------------------------------------------- OMPL
class _Ompl:
    """One joint box and motion resolution in OMPL: solve and simplify between postures."""

    def __init__(self, checker: _Checker, lo: np.ndarray, hi: np.ndarray, resolution: float):
        from ompl import base as ob

        self.ob = ob
        self.dof = dof = lo.size
        self.space = ob.RealVectorStateSpace(dof)
        bounds = ob.RealVectorBounds(dof)
        for j in range(dof):
            bounds.setLow(j, float(lo[j]))
            bounds.setHigh(j, float(hi[j]))
        self.space.setBounds(bounds)
        self.si = ob.SpaceInformation(self.space)

        def valid(state) -> bool:
            return checker.valid(np.array(state[0:dof]))

        class Motions(ob.MotionValidator):
            """A motion's postures every ``resolution`` rad, checked in one compiled call
            (OMPL's discrete validator calls back into Python once per posture)."""

            def checkMotion(self, s1, s2, *last) -> bool:
                a, b = np.array(s1[0:dof]), np.array(s2[0:dof])
                n = max(1, math.ceil(float(np.linalg.norm(b - a)) / resolution))
                return bool(checker.valid_many(a + (np.arange(1, n + 1) / n)[:, None]
                                               * (b - a)).all())

        self.si.setStateValidityChecker(valid)
        # OMPL's resolution is a fraction of the space's extent (largest distance in it)
        self.si.setStateValidityCheckingResolution(
            min(1.0, resolution / self.space.getMaximumExtent()))
        self._motions = Motions(self.si)  # kept: OMPL holds it by reference
        self.si.setMotionValidator(self._motions)
        self.si.setup()

    def state(self, q: np.ndarray):
        s = self.si.allocState()
        for j in range(self.dof):
            s[j] = float(q[j])
        return s

    def array(self, path) -> np.ndarray:
        return np.array([s[0:self.dof] for s in path.getStates()], float)

    def ptc(self, deadline: Deadline):
        """Stop at ``deadline``, the request's (:mod:`strongarm._deadline`) or Ctrl-C."""
        return self.ob.PlannerTerminationCondition(
            lambda: deadline.expired() or interrupted() or expired())

    def solve(self, qa: np.ndarray, qb: np.ndarray, deadline: Deadline,
              planner: str = "RRT-Connect"):
        """An OMPL path qa -> qb, or None (no exact solution by the deadline)."""
        from ompl import geometric as og

        pdef = self.ob.ProblemDefinition(self.si)
        pdef.setStartAndGoalStates(self.state(qa), self.state(qb))
        name = planner
        planner = getattr(og, PLANNERS[name])(self.si)
        if name == "RRT-Connect":
            planner.setRange(RANGE)
        planner.setProblemDefinition(pdef)
        planner.setup()
        status = planner.solve(self.ptc(deadline))
        if interrupted():
            raise KeyboardInterrupt
        exact = self.ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION
        if status.getStatus() != exact:
            return None
        return og.PathGeometric(pdef.getSolutionPath())

    def simplify(self, path, deadline: Deadline) -> None:
        """Shorten ``path`` in place: vertex reduction and partial shortcuts until neither
        helps (OMPL's simplify without its B-spline smoothing; deterministic when it ends
        before the deadline)."""
        from ompl import geometric as og

        ps = og.PathSimplifier(self.si)
        ptc = self.ptc(deadline)
        for _ in range(SIMPLIFY_ROUNDS):
            if ptc():
                break
            changed = ps.reduceVertices(path)
            changed |= ps.partialShortcutPath(path)
            changed |= ps.collapseCloseVertices(path)
            if not changed:
                break
        if interrupted():
            raise KeyboardInterrupt


# ---------------------------------------------------------------------- planning
@interruptible
def plan_path(request, *, time_limit: float = defaults.PATH_TIME_LIMIT,
              seed: int = defaults.SEED, margin: float | None = None,
              resolution: float = defaults.PATH_RESOLUTION,
              padding: float = defaults.PATH_PADDING, simplify: bool = True,
              hold: float | None = None, planner: str = defaults.PATH_PLANNER) -> JointPath:
    """A collision-free joint path for a request: from its task's start posture to its end
    posture, in its scene, within its limits' position bounds (see the module docstring).

    Parameters
    ----------
    request : Request
        The arm (a URDF arm, or a built-in planar arm, with collision geometry for the
        scene), the task (its start and end positions, rad or m), the limits and the
        scene (obstacles, pairs allowed to touch, self-collision).
    time_limit, seed, margin, resolution, padding, simplify, hold, planner
        As for :func:`plan_joint_path`.

    Returns
    -------
    JointPath
    """
    if request.scene is None:
        raise InputError("plan_path: the request has no scene (a path is planned around "
                         "the obstacles of one)")
    return plan_joint_path(request.robot, request.scene, request.task.start_position,
                           request.task.end_position, request.limits, time_limit=time_limit,
                           seed=seed, margin=margin, resolution=resolution, padding=padding,
                           simplify=simplify, hold=hold, planner=planner)


@interruptible
def plan_joint_path(robot, scene, start, goal, limits=None, *, time_limit: float = TIME_LIMIT,
                    seed: int = 0, margin: float | None = None,
                    resolution: float = RESOLUTION, padding: float = PADDING,
                    simplify: bool = True, hold: float | None = None,
                    planner: str = "RRT-Connect") -> JointPath:
    """A collision-free joint path from ``start`` to ``goal`` (see the module docstring);
    :func:`plan_path` of a request.

    Parameters
    ----------
    robot : RobotModel
        A URDF arm (or a built-in planar arm) with collision geometry for ``scene``.
    scene : Scene
        Obstacles, pairs allowed to touch, self-collision.
    start, goal : sequence of float
        Postures (rad, m), one value per joint.
    limits : Limits, optional
        Their position bounds make the joint box; default the URDF's.
    time_limit : float
        Seconds the planner may search (> 0); the simplification and any repairs get as
        much again each.
    seed : int
        Seed of OMPL's random numbers (>= 0): the same seed gives the same path when
        the planner and simplifier end before their time limits.
    margin : float, optional
        Clearance to keep (m); default the scene's.
    resolution : float
        Joint-space distance (rad, L2 over the joints) between the postures checked on a
        motion; the final certified check does not depend on it.
    padding : float
        Extra clearance (m) asked of checked postures, fading to 0 within
        :data:`TAPER` rad of the start and goal. The planner searches with it for
        :data:`PADDED_SHARE` of the time limit, then without (``notes`` say so).
    simplify : bool
        Shorten the planner's path (OMPL's shortcutting).
    hold : float, optional
        Accept only postures that the arm, with its payload, holds at rest within this
        share of ``limits``' torque limits (gravity alone; e.g. 0.98): a path along which
        slowing down always meets the torque limits (:mod:`strongarm.paths.pathtimed`).
        Ignored where the start or goal itself cannot be held so.
    planner : {"RRT-Connect", "LBKPIECE"}
        OMPL's planner (:data:`PLANNERS`): RRT-Connect, or the lazy bidirectional KPIECE,
        which finds passages RRT-Connect is slow in.

    Returns
    -------
    JointPath

    Raises
    ------
    InputError
        Postures of the wrong length, outside the joint box, or in collision (closer
        than the margin), or bad options.
    PathNotFound
        No path within ``time_limit`` s, or none that could be certified clear.
    KeyboardInterrupt
        On Ctrl-C or SIGTERM (within a fraction of a second).
    """
    t_start = time.perf_counter()
    dof = robot.dof
    q0, q1 = _vector(start, dof, "start"), _vector(goal, dof, "goal")
    for label, v in (("time_limit", time_limit), ("resolution", resolution)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise InputError(f"{label} must be a finite number > 0, got {v!r}")
    if not (isinstance(padding, int | float) and math.isfinite(padding) and padding >= 0):
        raise InputError(f"padding must be finite and >= 0 m, got {padding!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}")
    if planner not in PLANNERS:
        raise InputError(f"planner must be one of {sorted(PLANNERS)}, got {planner!r}")
    lo, hi, notes = _bounds(robot, limits, q0, q1)
    phases: dict[str, dict] = {}
    with _phase(phases, "setup") as ph:
        checker = ph.checker = _Checker(robot, scene, margin, padding, ends=(q0, q1))
        checker.prepare(np.vstack([lo, hi]))
        if hold is not None and limits is not None:
            checker.hold_within(robot, limits, hold)  # none where an end cannot be held
        for label, q in (("start", q0), ("goal", q1)):
            d, k = checker.closest(q)
            if d < checker.margin:
                na, nb = checker.geo.pair_names(k)
                what = (f"{na} and {nb} penetrate by {1000 * -d:.3g} mm" if d < 0 else
                        f"{na} and {nb} are {1000 * d:.3g} mm apart, below the margin "
                        f"{1000 * checker.margin:g} mm")
                raise InputError(f"the {label} posture is in collision: {what} (exact "
                                 "meshes); move the posture, change the scene or allow the "
                                 "pair")
    common = dict(margin_m=checker.margin, padding_m=float(padding),
                  resolution_rad=float(resolution), seed=int(seed),
                  planner=f"{planner} (OMPL)",
                  phases=phases, notes=notes + list(checker.geo.notes), _checker=checker)
    line = np.vstack([q0, q1])
    with _phase(phases, "direct", checker):
        bad = checker.polyline(line)
    if not bad:
        return JointPath(line, line.copy(), total_s=time.perf_counter() - t_start,
                         direct=True, **common)

    from ompl import util as ou

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)  # our own messages say what failed
    try:
        # OMPL seeds every generator made after this from this seed (0 means "none")
        ou.RNG.setSeed(int(seed) % (2**32 - 1) + 1)
        with _phase(phases, "plan", checker):
            nlo, nhi = _narrowed(lo, hi, q0, q1)
            narrowed = bool(np.any(nlo > lo) or np.any(nhi < hi))
            ompl = _Ompl(checker, nlo, nhi, resolution)
            end = Deadline.after(time_limit)  # the search's; the request's holds too
            path = None
            if padding > 0:
                path = ompl.solve(q0, q1, Deadline.after(PADDED_SHARE * time_limit), planner)
                if path is None:
                    common["notes"].append(
                        f"no path with {1000 * padding:g} mm padding in "
                        f"{PADDED_SHARE * time_limit:.3g} s: planned without it")
                    common["padding_m"] = checker.padding = 0.0
            if path is None:
                path = ompl.solve(q0, q1, (Deadline.after(NARROW_SHARE * time_limit)
                                           if narrowed else end), planner)
            if path is None and narrowed:
                common["notes"].append(
                    f"no path within pi of the start-goal span of the joints that turn more "
                    f"than a full turn in {NARROW_SHARE * time_limit:.3g} s: searched their "
                    "whole range")
                ompl = _Ompl(checker, lo, hi, resolution)
                path = ompl.solve(q0, q1, end, planner)
        stats = {"time_limit_s": float(time_limit), "plan_s": phases["plan"]["s"],
                 "states_checked": phases["plan"]["states"],
                 "exact_distances": phases["plan"]["exact"]}
        if path is None:
            raise PathNotFound(f"no collision-free path found in {time_limit:g} s "
                               f"({planner} (OMPL), {checker.states} postures checked, margin "
                               f"{1000 * checker.margin:g} mm)", stats)
        planned = ompl.array(path)
        with _phase(phases, "simplify", checker):
            if simplify:
                ompl.simplify(path, Deadline.after(time_limit))
        with _phase(phases, "certify", checker):
            Q, repairs = _certified(checker, ompl.array(path), lo, hi, resolution,
                                    Deadline.after(time_limit), stats)
    finally:
        ou.setLogLevel(level)
    return JointPath(Q, planned, total_s=time.perf_counter() - t_start, repairs=repairs,
                     **common)


class _phase:
    """Time a phase and count the checker's work in it, into ``phases[name]``."""

    def __init__(self, phases: dict, name: str, checker: _Checker | None = None):
        self.phases, self.name, self.checker = phases, name, checker

    def __enter__(self):
        self.t0 = time.perf_counter()
        self.counts = (0, 0) if self.checker is None else (self.checker.states,
                                                           self.checker.exact)
        return self

    def __exit__(self, *exc):
        c = self.checker
        states, exact = (0, 0) if c is None else (c.states - self.counts[0],
                                                  c.exact - self.counts[1])
        self.phases[self.name] = {"s": time.perf_counter() - self.t0, "states": states,
                                  "exact": exact}
        return False


def _certified(checker: _Checker, Q: np.ndarray, lo, hi, resolution: float,
               deadline: Deadline, stats: dict) -> tuple[np.ndarray, int]:
    """Q with every segment certified clear; raises PathNotFound if some segment cannot be.

    A failing segment is planned again at a finer resolution (a quarter, an eighth, ...),
    only over a window of a few resolutions about the failure when the rest of the segment
    certifies (the usual case: a shortcut that grazes an obstacle between two checked
    postures), at the margin alone (the window's ends need not keep the padding)."""
    repairs = 0
    padding = checker.padding
    checker.padding = 0.0
    try:
        for round_ in range(REPAIRS + 1):
            bad = checker.polyline(Q)
            if not bad:
                return Q, repairs
            if round_ == REPAIRS or deadline.expired() or expired():
                break
            step = resolution / 2 ** (round_ + 2)
            fine = _Ompl(checker, lo, hi, step)
            pieces, last = [], 0
            for k, s, _why in bad:
                qa, qb = Q[k], Q[k + 1]
                w = 4 * resolution / max(float(np.linalg.norm(qb - qa)), 1e-12)
                sa, sb = max(0.0, s - w), min(1.0, s + w)
                a, b = qa + sa * (qb - qa), qa + sb * (qb - qa)
                if (sa > 0 and not checker.segment(qa, a)[0]) or (
                        sb < 1 and not checker.segment(b, qb)[0]):
                    a, b, sa, sb = qa, qb, 0.0, 1.0
                sub = fine.solve(a, b, deadline)
                if sub is None:
                    continue
                fine.simplify(sub, deadline)
                inner = fine.array(sub)[1:-1]
                pieces += [Q[last:k + 1]] + ([a[None]] if sa > 0 else []) + [inner] + (
                    [b[None]] if sb < 1 else [])
                last = k + 1
                repairs += 1
            Q = np.vstack(pieces + [Q[last:]])
    finally:
        checker.padding = padding
    k, s, why = bad[0]
    stats = dict(stats, uncertified_segment=k)
    raise PathNotFound(f"no certified collision-free path found: segment {k + 1} of "
                       f"{len(Q) - 1} of the planned path fails at {100 * s:.3g} % ({why}), "
                       f"after {repairs} re-planned segment(s)", stats)


# ---------------------------------------------------------------------- timing
def _defaults(robot, value, kind: str) -> tuple[np.ndarray, bool]:
    """Finite per-joint limits, defaults where ``value`` has none; whether any was
    defaulted."""
    from ..model.scene.kinematics import joint_axes

    rev, pri = DEFAULT_VELOCITY if kind == "velocity" else DEFAULT_ACCELERATION
    kinds = [k for k, _ in joint_axes(robot.pinocchio_model())]
    base = np.array([pri if k == "P" else rev for k in kinds], float)
    v = np.full(robot.dof, np.inf) if value is None else np.asarray(value, float)
    free = ~np.isfinite(v)
    return np.where(free, base, v), bool(free.any())


def _toppra():
    """toppra, imported without matplotlib.pyplot: two of its modules import pyplot at
    module level for plotting helpers strongarm never calls (0.4 s of a cold request).
    While toppra loads, ``matplotlib.pyplot`` is a stand-in that imports the real module on
    first use; it is gone from ``sys.modules`` afterwards, so ``import matplotlib.pyplot``
    elsewhere gets the real one."""
    import importlib
    import sys
    import types

    if "toppra" in sys.modules or "matplotlib.pyplot" in sys.modules:
        import toppra

        return toppra

    class _LazyPyplot(types.ModuleType):
        def __getattr__(self, name):
            return getattr(importlib.import_module("matplotlib.pyplot"), name)

    sys.modules["matplotlib.pyplot"] = _LazyPyplot("matplotlib.pyplot")
    try:
        import toppra
        import toppra.algorithm  # noqa: F401 - the other module that imports pyplot
    finally:
        if isinstance(sys.modules.get("matplotlib.pyplot"), _LazyPyplot):
            del sys.modules["matplotlib.pyplot"]
    return toppra


def _spline(W: np.ndarray):
    toppra = _toppra()

    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
    return toppra.SplineInterpolator(s, W, bc_type="natural" if len(W) > 2 else "not-a-knot")


@interruptible
def time_path(request, *, path, margin: float | None = None, torque: bool = True,
              samples: int = defaults.SAMPLES, time_limit: float | None = None) -> TimedPath:
    """Time a path for a request with TOP-RA under its limits (the velocity, acceleration
    and, with ``torque``, torque limits), at rest at both ends.

    Parameters
    ----------
    request : Request
        The arm, its limits and the scene the spline is checked in (None: the one
        ``path`` was planned in).
    path : JointPath or ndarray (K, dof)
        Waypoints (e.g. :func:`plan_path` of the request).
    margin, torque, samples, time_limit
        As for :func:`time_joint_path`.

    Returns
    -------
    TimedPath
    """
    return time_joint_path(request.robot, path, request.limits, scene=request.scene,
                           margin=margin, torque=torque, samples=samples,
                           time_limit=time_limit)


@interruptible
def time_joint_path(robot, path, limits=None, *, scene=None, margin: float | None = None,
                    torque: bool = True, samples: int = 201,
                    time_limit: float | None = None) -> TimedPath:
    """Time a path with TOP-RA: a trajectory at rest at both ends that respects the
    velocity, acceleration and (with ``torque``) torque limits; :func:`time_path` of a
    request.

    The geometric path is a natural cubic spline through the waypoints, parametrised by
    joint-space chord length. Where it strays into an obstacle (its chords
    :data:`SPLINE_STEP` rad long are certified at the path's margin) or out of the
    position limits, points of the certified polyline near there join the waypoints and
    the spline is rebuilt, so that it follows the polyline more closely
    (:data:`SPLINE_ROUNDS` times at most); if it still strays, the polyline itself is
    timed, at rest at each waypoint.

    Parameters
    ----------
    robot : RobotModel
    path : JointPath or ndarray (K, dof)
        Waypoints.
    limits : Limits, optional
        Default the robot's (``robot.default_limits()``). Joints without a velocity
        limit get 2 rad/s (1 m/s prismatic), without an acceleration limit 10 rad/s^2
        (5 m/s^2): a seed needs finite ones, and the NLP re-optimises it. The torque
        limits are imposed through Pinocchio's inverse dynamics (``rnea`` on
        ``robot.pinocchio_model()``, payload included); a torque-speed line is not.
    scene : Scene, optional
        For the collision check of the spline; default the one ``path`` was planned in
        (a plain array of waypoints is not checked without it).
    margin : float, optional
        Default the path's (or the scene's).
    torque : bool
        Impose the torque limits (falls back to velocity and acceleration alone, with a
        note, when TOP-RA finds no parametrisation with them).
    samples : int
        Samples of the result (>= 2), evenly spaced in time (per straight piece, about
        as many in all, when the polyline is timed instead of the spline).
    time_limit : float, optional
        Seconds the spline's following of the polyline may take (> 0; default none but the
        request's, :mod:`strongarm._deadline`): when they run out, the certified polyline
        is timed instead, at rest at each waypoint, and a note says so.

    Returns
    -------
    TimedPath

    Raises
    ------
    ValueError
        If the path has zero length or TOP-RA finds no parametrisation.
    """
    toppra = _toppra()
    algo, constraint = toppra.algorithm, toppra.constraint

    t_start = time.perf_counter()
    W = np.atleast_2d(np.asarray(getattr(path, "waypoints", path), float))
    if W.ndim != 2 or W.shape[1] != robot.dof or len(W) < 2:
        raise ValueError(f"path must have at least 2 waypoints of {robot.dof} values")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(W, axis=0), axis=1) > 1e-12])
    W = W[keep]
    if len(W) < 2:
        raise ValueError("the path has zero length: start and goal are the same posture")
    if not (isinstance(samples, int) and samples >= 2):
        raise ValueError(f"samples must be an integer >= 2, got {samples!r}")
    if time_limit is not None and not (isinstance(time_limit, int | float)
                                       and math.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time_limit must be a finite number > 0, got {time_limit!r}")
    deadline = None if time_limit is None else Deadline.after(time_limit)
    if limits is None:
        limits = robot.default_limits()
    notes = []
    vmax, dv = _defaults(robot, limits.max_velocity, "velocity")
    amax, da = _defaults(robot, limits.max_acceleration, "acceleration")
    if dv or da:
        notes.append("defaults for joints without limits: "
                     + ", ".join(w for w, d in (("velocity 2 rad/s (1 m/s)", dv),
                                                ("acceleration 10 rad/s^2 (5 m/s^2)", da))
                                 if d))
    if np.any(np.isfinite(limits.stall_torque)):
        notes.append("the torque-speed line is not imposed on the seed")

    checker = getattr(path, "_checker", None)
    if scene is not None:
        checker = _Checker(robot, scene, margin if margin is not None else
                           getattr(path, "margin_m", None), 0.0)
    elif checker is not None and margin is not None and margin != checker.margin:
        checker = _Checker(robot, checker.geo.scene, margin, 0.0)
    with _deadline.until(deadline):
        knots, clear = _follow(checker, W, limits.position_lower, limits.position_upper)
    # the rounds stop at the deadline (or, a little past it, at their last one)
    stopped = clear is False and _deadline.current().earlier(deadline).expired()
    pieces = [knots]
    if clear is False:  # the polyline itself, at rest at every waypoint
        notes.append(("the time limit ran out before the spline through the waypoints was "
                      "certified clear (and within the position limits)" if stopped else
                      "the spline through the waypoints would not stay clear (or within the "
                      "position limits)")
                     + ": timed along the certified polyline, at rest at each waypoint")
        pieces, knots = [W[k:k + 2] for k in range(len(W) - 1)], W
        clear = None if checker is None else True

    model = robot.pinocchio_model()
    data = model.createData()

    def inv_dyn(q, qd, qdd):
        import pinocchio as pin

        return pin.rnea(model, data, q, qd, qdd)

    base = [constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax]) * LIMIT_SHARE),
            constraint.JointAccelerationConstraint(np.column_stack([-amax, amax])
                                                   * LIMIT_SHARE)]
    tau = [constraint.JointTorqueConstraint(
        inv_dyn, np.column_stack([limits.torque_lower, limits.torque_upper]) * LIMIT_SHARE,
        np.zeros(robot.dof))] if torque else []
    trajs, used_torque = [], bool(tau)
    for P in pieces:
        spline = _spline(P)
        s_end = float(spline.path_interval[1])
        grid = np.linspace(0.0, s_end, int(min(2000, max(101, math.ceil(s_end / 0.01) + 1))))
        traj = None
        for cons in ([base + tau, base] if used_torque else [base]):
            traj = algo.TOPPRA(cons, spline, gridpoints=grid,
                               parametrizer="ParametrizeConstAccel").compute_trajectory(0, 0)
            if traj is not None:
                used_torque = len(cons) > len(base)
                break
        if traj is None:
            raise ValueError("TOP-RA found no timing of the path within the velocity and "
                             "acceleration limits")
        trajs.append(traj)
    if tau and not used_torque:
        notes.append("no timing within the torque limits along (part of) this path "
                     "(TOP-RA): velocity and acceleration limits only there")
    durations = [float(tr.path_interval[1]) for tr in trajs]
    T = sum(durations)
    t, q, qd, qdd = [], [], [], []
    offset = 0.0
    for k, (tr, d) in enumerate(zip(trajs, durations, strict=True)):
        n = max(2, round(samples * d / T)) if len(trajs) > 1 else samples
        tk = np.linspace(0.0, d, n)[(1 if k else 0):]
        t.append(tk + offset)
        q.append(tr(tk))
        qd.append(tr(tk, 1))
        qdd.append(tr(tk, 2))
        offset += d
    t, q, qd, qdd = (np.concatenate(a) for a in (t, q, qd, qdd))
    q[0], q[-1] = W[0], W[-1]
    qd[0], qd[-1] = 0.0, 0.0
    # between grid points TOP-RA's speed can exceed its limits a little: stretch time
    ratio = max(float(np.max(np.abs(qd) / vmax)),
                math.sqrt(float(np.max(np.abs(qdd) / amax))), 1.0)
    if ratio > 1.0:
        t, qd, qdd = t * ratio, qd / ratio, qdd / ratio ** 2
        T *= ratio
    return TimedPath(t, q, qd, qdd, T, vmax, amax, used_torque, knots, clear,
                     time.perf_counter() - t_start, notes)


def _follow(checker: _Checker | None, W: np.ndarray, lo: np.ndarray,
            hi: np.ndarray) -> tuple[np.ndarray, bool | None]:
    """Interpolation points whose spline stays clear and within the position limits, from
    the polyline W: where the spline of the current points is not, the polyline's points
    near there join. Clear is None without a checker (and the spline within the limits);
    False when the rounds ran out, or the deadline (:mod:`strongarm._deadline`) passed."""
    dense = _densify(W, 4 * SPLINE_STEP)  # candidate points on the certified polyline
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    chosen = {int(np.argmin(np.linalg.norm(dense - w, axis=1))) for w in W}
    chosen |= {0, len(dense) - 1}
    P = W
    for _ in range(SPLINE_ROUNDS + 1):
        if expired():  # the request's time is up: the certified polyline, at rest
            return P, False
        P = dense[sorted(chosen)]
        spline = _spline(P)
        s_end = float(spline.path_interval[1])
        s = np.linspace(0.0, s_end, max(2, math.ceil(s_end / SPLINE_STEP) + 1))
        Qs = spline(s)
        out = np.any((Qs < lo) | (Qs > hi), axis=1)
        bad = set(np.flatnonzero(out[:-1] | out[1:]).tolist())
        if checker is not None:  # every chord at once
            bad |= {k for k, _, _ in checker.polyline(Qs)}
        bad = sorted(bad)
        if not bad:
            return P, None if checker is None else True
        # the polyline's points about each offending place (by fraction of the way)
        for k in bad:
            j = int(np.searchsorted(along, s[k] / s_end * along[-1]))
            chosen.update(range(max(0, j - 2), min(len(dense), j + 3)))
    return P, False
