"""Collision-free joint paths that seed the optimisation (and, timed, give the anytime
request's first plan).

The path planner stays behind :mod:`strongarm.paths.ompl` (the only module that imports
OMPL) so that it can be swapped; the state checker is :mod:`strongarm.paths.checker`, the
timing :mod:`strongarm.paths.timing`, the answers' types :mod:`strongarm.paths.types`:

* :func:`plan_path` -- RRT-Connect (OMPL) in the box of the joint position limits, on the
  certificate's own geometry (:attr:`~strongarm.model.scene.arm.ArmGeometry.geometry`: the
  URDF's exact collision meshes, the obstacles) and its pairs (arm against scene,
  self-collision pairs minus the SRDF's and the scene's ``allow``). A posture is valid when
  every pair is at least ``margin + padding`` apart, decided cheaply first: the bounding
  spheres of :class:`~strongarm.certify.certifier.Certifier` against each other or an
  obstacle's box, for every pair at once, then coal collision tests with that security
  margin on the certifier's convex hulls and then on the exact meshes, only for the pairs
  the bounds leave (in C++ through Pinocchio). The padding (5 mm) gives the path room that
  sampling alone does not prove; it fades to nothing near the start and goal
  (:data:`strongarm.paths.checker.TAPER`), since grasp postures sit millimetres from their
  object, and it is dropped for the rest of the time limit when no padded path was found in
  a tenth of it (passages narrower than that exist: a tall bookshelf of MotionBenchMaker's).
  Motions are checked every ``resolution`` rad of joint-space distance; the path is then
  shortened by OMPL's ``PathSimplifier`` (vertex reduction and partial shortcuts, not its
  B-spline smoothing, which :func:`~strongarm.paths.timing.time_path` replaces), and every
  segment of the result is *certified* clear at the margin: along a straight joint-space
  segment a body's points move, relative to the other body of a pair, by at most
  ``sum_i |dq_i| R_i`` (the clearance check's speed coefficients), so the distance between
  two checked postures is at least ``(da + db - sum_i |dq_i| R_i) / 2``; segments are halved
  where that bound is below the margin (sphere and hull bounds first, exact distances where
  needed). Where a segment fails, a window about the failure is planned again at a finer
  resolution.
* :func:`~strongarm.paths.timing.time_path` -- a cubic spline through the waypoints
  (chord-length parameter), pulled towards the certified polyline where it would collide,
  timed by TOPP-RA (``toppra``) under the velocity, acceleration and torque limits, at rest
  at both ends.

Both are seeds: :func:`strongarm.planning.seeds.fit_knots` turns the timed samples into
spline knots, which the NLP re-optimises and the certificate checks again; neither is
ever returned as the plan itself.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .. import defaults
from .._deadline import Deadline, expired
from .._interrupt import interruptible
from ..errors import InputError
from .checker import NARROW_SHARE, Checker, joint_bounds, joint_vector, narrowed_bounds
from .ompl import PLANNERS, Ompl
from .ompl import session as ompl_session
from .types import JointPath, PathNotFound

TIME_LIMIT = defaults.PATH_TIME_LIMIT  # s, for the planner (simplification and repairs: their own)
# rad, joint-space (L2) distance between the postures checked on a motion: about MoveIt's
# default for the Panda (0.005 of the joint box's diagonal, 0.06 rad); what it misses
# between them the certified check of the result catches
RESOLUTION = defaults.PATH_RESOLUTION
PADDING = defaults.PATH_PADDING  # m, extra clearance asked of checked postures away from the ends
REPAIRS = 3  # rounds of re-planning uncertified segments
# postures checked with the padding before planning without it: a count, not a time, so that
# the path (and the plan) does not change with the machine's load; on MotionBenchMaker's Panda
# problems a padded path takes 130-2300 of them, about 0.2 s on 2 quiet cores for this many
PADDED_STATES = 5000
PLANNER = "RRT-Connect (OMPL)"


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
        :data:`PADDED_STATES` postures checked, then without (``notes`` say so).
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
    q0, q1 = joint_vector(start, dof, "start"), joint_vector(goal, dof, "goal")
    for label, v in (("time_limit", time_limit), ("resolution", resolution)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise InputError(f"{label} must be a finite number > 0, got {v!r}")
    if not (isinstance(padding, int | float) and math.isfinite(padding) and padding >= 0):
        raise InputError(f"padding must be finite and >= 0 m, got {padding!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}")
    if planner not in PLANNERS:
        raise InputError(f"planner must be one of {sorted(PLANNERS)}, got {planner!r}")
    lo, hi, notes = joint_bounds(robot, limits, q0, q1)
    phases: dict[str, dict] = {}
    with _phase(phases, "setup") as ph:
        checker = ph.checker = Checker(robot, scene, margin, padding, ends=(q0, q1))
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
        # the straight line skips OMPL, whose motion check would apply the hold filter
        bad = checker.polyline(line) or not checker.held_along(line, resolution)
    if not bad:
        return JointPath(line, line.copy(), total_s=time.perf_counter() - t_start,
                         direct=True, **common)

    with ompl_session(seed):
        with _phase(phases, "plan", checker):
            nlo, nhi = narrowed_bounds(lo, hi, q0, q1)
            narrowed = bool(np.any(nlo > lo) or np.any(nhi < hi))
            ompl = Ompl(checker, nlo, nhi, resolution)
            end = Deadline.after(time_limit)  # the search's; the request's holds too
            path = ompl.solve(q0, q1, end, planner, states=PADDED_STATES) if padding else None
            if padding > 0 and path is None:
                common["notes"].append(f"no path with {1000 * padding:g} mm padding in "
                                       f"{PADDED_STATES} postures checked: planned without it")
                common["padding_m"] = checker.padding = 0.0
            if path is None:
                path = ompl.solve(q0, q1, (Deadline.after(NARROW_SHARE * time_limit)
                                           if narrowed else end), planner)
            if path is None and narrowed:
                common["notes"].append(
                    f"no path within pi of the start-goal span of the joints that turn more "
                    f"than a full turn in {NARROW_SHARE * time_limit:.3g} s: searched their "
                    "whole range")
                ompl = Ompl(checker, lo, hi, resolution)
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
    return JointPath(Q, planned, total_s=time.perf_counter() - t_start, repairs=repairs,
                     **common)


class _phase:
    """Time a phase and count the checker's work in it, into ``phases[name]``."""

    def __init__(self, phases: dict, name: str, checker: Checker | None = None):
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


def _certified(checker: Checker, Q: np.ndarray, lo, hi, resolution: float,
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
            fine = Ompl(checker, lo, hi, step)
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


