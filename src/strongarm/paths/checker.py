"""The batched state checker of the path planners: a posture (or a batch, or a polyline between
postures) is valid when it keeps the scene's margin plus a padding that tapers near the ends
(exact meshes, compiled geometry), within the position bounds (narrowed first for joints that
turn more than a full turn) and, optionally, holds the payload at rest within a share of the
torque limits."""

from __future__ import annotations

import math

import numpy as np

from .. import _deadline
from ..errors import InputError
from ..model.scene.arm import arm_geometry

HOLD_ROUNDING = 1e-6  # share of a limit: an end held at exactly its limit is held
HOLD_TAPER = 0.5  # rad: near an end that needs more of the limits to hold, it is allowed


TAPER = 0.2  # rad, distance from the start or goal over which the padding grows to full


MAX_DEPTH = 24  # halvings of a segment in the certified check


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


# distances one polyline check may evaluate: beyond, its open chords are not certified. On
# MBM problems 0001-0003 of each scenario a check needs 1,900-5,100 (<= 0.04 s); a path that
# grazes an object (states checked at a margin of 0, microns from it: table_under_pick 0018
# at 5 kg, an LBKPIECE path) needed 200,000 mesh distances and more (minutes; ~40 us each)
POLYLINE_BUDGET = 25_000


def joint_vector(v, dof: int, label: str) -> np.ndarray:
    try:
        a = np.asarray(v, float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{label} must be {dof} numbers, got {v!r}") from None
    if a.size != dof or not np.all(np.isfinite(a)):
        raise InputError(f"{label} must be {dof} finite numbers (one per joint), got "
                         f"{a.tolist()}")
    return a


def joint_bounds(robot, limits, start, goal) -> tuple[np.ndarray, np.ndarray, list[str]]:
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


def narrowed_bounds(lo: np.ndarray, hi: np.ndarray, start: np.ndarray, goal: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """The first box searched: joints whose range exceeds a full turn kept within pi of
    their start-goal span (see :data:`TURN`); the others as they are."""
    wide = (hi - lo) > TURN
    nlo, nhi = lo.copy(), hi.copy()
    nlo[wide] = np.maximum(lo, np.minimum(start, goal) - math.pi)[wide]
    nhi[wide] = np.minimum(hi, np.maximum(start, goal) + math.pi)[wide]
    return nlo, nhi


# ---------------------------------------------------------------------- checking
class Checker:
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
        if any(r > 1.0 + HOLD_ROUNDING for _, r in ends):  # at the ends' capacity r is 1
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

    def held_along(self, Q: np.ndarray, resolution: float) -> bool:
        """Every posture of the polyline Q, sampled at most ``resolution`` rad apart, held
        at rest as :meth:`valid` asks (True without a hold)."""
        if self.hold is None:
            return True
        Q = np.atleast_2d(np.asarray(Q, float))
        for a, b in zip(Q[:-1], Q[1:], strict=True):
            k = max(1, math.ceil(float(np.linalg.norm(b - a)) / resolution))
            if not all(self._held(a + (b - a) * s) for s in np.linspace(0, 1, k + 1)):
                return False
        return True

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
