"""Planning in clutter as an anytime request: a certified plan first, a better one next.

For a URDF arm in a scene (``solve(init="seeded")``), :func:`solve_in_clutter`

1. plans collision-free paths (:func:`strongarm.planning.seeds.start_path`: path 0 the shortest
   the planner finds, path i > 0 through a random clear via posture of its own) and turns
   each into a certified plan without optimisation (:func:`strongarm.paths.pathtimed.
   path_timed`: TOPP-RA with the payload's torques, the fitted spline slowed to its limits,
   certified) -- the first that certifies is the answer so far; a path that gives none is
   followed by another, until ``time_limit``;
2. then the paper's NLP (:func:`strongarm.planning.multistart.run_starts`) in what is left of
   the time limit: with ``improve="auto"`` (the default) one start from the direct path
   (start 0 of :func:`~strongarm.planning.seeds.start_path`, timed by the NLP's own first
   guess) and, if it neither beats the path-timed plan nor converges, one from that plan
   fitted with the problem's splines, in this process (no workers to start: the answer
   comes when they converge), for :data:`AUTO_NLP_S` in all at most; with
   ``improve=True`` (or when no path gave a certified plan) from both and further paths,
   in worker processes; every
   start stopped at the deadline with its best feasible iterate. Whatever it certifies
   replaces the answer when its T is lower.

The result says which plan was returned (``plan_kind``: ``"path-timed"`` or ``"optimised"``),
the T each reached and the phases' times (``anytime``). A result is only ever a certified
plan or an honest failure whose reason names what the last attempt ran out of.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .. import _deadline, defaults
from .._deadline import Deadline
from ..certify.verification import Tolerances
from ..model.limits import fixed_end_excess, unheld_notes
from ..paths.pathtimed import PathTimedPlan, path_timed
from ..progress import reporter
from .result import TrajectoryResult, finish
from .start import StartOutcome

MAX_PATHS = 8  # paths tried for a path-timed plan before the NLP alone is left
PLANNER_ORDER = ("RRT-Connect", "LBKPIECE")  # a path not found: the other planner next
FIRST_PLANNER_S = 2.0  # s, RRT-Connect's first try (most problems: 0.01-0.5 s)
NLP_RESERVE = 0.15  # of the time limit, kept for verifying what the NLP returns
NLP_LEAST_S = 2.0  # s: with less left the NLP is not started (it would return nothing)
# s the default NLP (improve="auto", its one or two starts) may take: on MotionBenchMaker's 125
# Panda problems (warm, 2 cores) the 49 it improved took 0.9-3.6 s in all, median 1.8 s,
# while the 9 it did not improve spent the whole request (8.7 s) getting nowhere
AUTO_NLP_S = 4.0
AUTO_LEAST_S = 0.5  # s left of it below which the second auto start is not begun
# of the time left, what one path's planning may take at most: a first path that is not found
# in that time seldom is by another seed in the rest, one that is found usually certifies
PATH_SHARE = 0.8
# the paths' postures are held at rest within this share of the torque limits; a path whose
# fit could not be held (it strays from the path a little) makes the next one stricter
HOLD_SHARES = (0.98, 0.95, 0.9)


def solve_in_clutter(problem, *, starts: int, seed: int, jobs: int, solver, tolerances,
                     progress, time_limit: float | None, deadline: Deadline, improve: bool,
                     t0: float, budget=None) -> TrajectoryResult:
    """Plan ``problem`` (a URDF arm in a scene) by ``deadline`` (see the module).

    Long because it is the anytime loop: paths tried in turn, each outcome kept as the
    best so far, the NLP in the time left; the steps share the best plan, the notes and
    the deadline.

    Parameters
    ----------
    problem : TrajectoryProblem
    starts : int
        NLP starts from further paths in the improvement phase.
    seed : int
        Seeds the paths (path i uses ``(seed, i)``).
    jobs : int
        Worker processes of the NLP starts.
    solver : SolverOptions
    tolerances : Tolerances
    progress : bool or callable
        Where the phases are said.
    time_limit : float or None
        The request's time limit as given (s; None:
        :data:`strongarm.defaults.SCENE_TIME_LIMIT`), for the record and for the share of
        it kept back to verify the NLP's result.
    deadline : Deadline
        When the whole request ends (its time limit from its start).
    improve : bool or "auto"
        After the first certified plan: the NLP from it alone (``"auto"``), from further
        paths too (True), or not at all (False).
    t0 : float
        ``time.perf_counter()`` at the request's start (for the wall times reported).
    budget : Budget, optional

    Returns
    -------
    TrajectoryResult
    """
    from ..paths.types import PathNotFound
    from .multistart import StartSpec
    from .seeds import start_path

    say = reporter(progress)
    tol = tolerances or Tolerances()
    given = time_limit is not None
    time_limit = scene_time_limit(time_limit)
    robot, task, limits = problem.robot, problem.task, problem.limits
    scene = problem.options.scene
    plans: list[tuple[int, str, PathTimedPlan | None, str]] = []  # index, path, plan, why
    best: tuple[int, PathTimedPlan] | None = None
    phases = {"paths_s": 0.0, "path_timed_s": 0.0, "nlp_s": 0.0}
    held = "; ".join(unheld_notes(robot, task, limits))
    if held:
        say(held)
    fixed = fixed_end_excess(robot, task, limits, tol.limit_rel)  # no plan can: none tried
    if fixed:
        held = f"{held}; {fixed}" if held else fixed
    found_any = False
    with _deadline.until(deadline):
        i, k = 0, 0  # the path (0: direct, i > 0 through a via posture), planner attempts
        unheld = 0  # paths whose fit could not be held at rest
        for _ in range(0 if fixed else MAX_PATHS):
            left = _deadline.remaining()
            if left <= 0:
                break
            planner = PLANNER_ORDER[k % len(PLANNER_ORDER)]
            share = FIRST_PLANNER_S if k == 0 else PATH_SHARE * left
            t1 = time.perf_counter()
            try:
                W, how, _ = start_path(problem, seed, i, time_limit=max(0.05, min(
                    share, PATH_SHARE * left)), hold=HOLD_SHARES[min(unheld, 2)],
                    planner=planner)
            except PathNotFound as err:
                phases["paths_s"] += time.perf_counter() - t1
                plans.append((i, "", None, f"no collision-free path ({err})"))
                say(f"path {i}: no collision-free path with {planner} ({err}); "
                    + ("another planner next" if len(PLANNER_ORDER) > 1 else "again"))
                k += 1  # the same path asked of the other planner
                continue
            found_any = True
            i += 1
            phases["paths_s"] += time.perf_counter() - t1
            say(f"path {i - 1}: {how}, found in {time.perf_counter() - t1:.2f} s by {planner}; "
                "timing it along the path with the torque limits, fitting, certifying")
            t2 = time.perf_counter()
            pt = path_timed(robot, task, limits, scene, W, tolerances=tol,
                            max_duration=problem.options.max_duration,
                            deadline=_deadline.current())
            phases["path_timed_s"] += time.perf_counter() - t2
            plans.append((i - 1, how, pt, pt.summary()))
            unheld += any(a["outcome"] == "not held" for a in pt.attempts)
            say(f"path {i - 1}: {pt.summary()}")
            if pt.certified:
                best = (i - 1, pt)
                break
    nlp = None
    # its result is verified after its deadline: that time kept back from the request's
    nlp_deadline = deadline.before(NLP_RESERVE * time_limit)
    with _deadline.until(nlp_deadline):
        # the NLP starts from collision-free paths too: none found, none to start from
        # "auto": start 0 (the direct path, the NLP's own first timing), then the path-timed
        # plan's shape if that did not beat the plan (MotionBenchMaker, 125 problems side by
        # side: each alone reached the shorter T on 20 and 15 problems where the other did not)
        warm_only = improve == "auto" and best is not None
        if warm_only:
            starts, jobs = 1, 1  # then, if it does not beat the plan, from the plan's shape
            nlp_deadline = nlp_deadline.earlier(Deadline.after(AUTO_NLP_S))
        if (improve or best is None) and _deadline.remaining() > NLP_LEAST_S \
                and (starts or best) and found_any:
            t3 = time.perf_counter()
            left = f"for {max(0.0, nlp_deadline.remaining()):.1f} s at most"
            say(f"optimising with the NLP ({max(problem.n_splines)} splines) {left}"
                + (f" (T = {best[1].duration:.4g} s to beat)" if best else ""))
            spec = StartSpec(problem=problem, solver=solver, tolerances=tol, init="path",
                             seed=seed, deadline=nlp_deadline, progress=bool(progress))
            outcomes = _nlp_starts(problem, spec, best, int(starts), jobs, warm_only)
            nlp = finish(problem, outcomes, tol, time.perf_counter() - t0, solver=solver.method,
                         seed=seed, init="seeded",
                         shorter_than=best[1].duration if best else math.inf)
            phases["nlp_s"] = time.perf_counter() - t3
            say(f"NLP: {nlp.message}")
    wall = time.perf_counter() - t0
    res = _choose(problem, best, nlp, plans, wall, tol, solver, seed, held, deadline)
    res["anytime"] = {"time_limit_s": float(time_limit) if given else None,
                      "paths_time_limit_s": float(time_limit), "improve": improve,
                      "paths": [{"index": i, "path": how, "why": why,
                                 "certified": bool(pt is not None and pt.certified),
                                 "duration_s": (pt.duration if pt is not None and pt.certified
                                                else None),
                                 "attempts": [] if pt is None else pt.attempts}
                                for i, how, pt, why in plans],
                      "path_timed_duration_s": best[1].duration if best else None,
                      "optimised_duration_s": (nlp.duration if nlp is not None and nlp.success
                                               else None),
                      "phases_s": phases}
    return res


def _nlp_starts(problem, spec, best, starts: int, jobs: int, auto: bool) -> list:
    """The NLP's starts: ``range(starts)`` from paths and, with a certified plan ``best``,
    one from its shape (the path-timed plan fitted with the problem's splines). ``auto``
    (improve="auto"): start 0 first, then the plan's shape only if start 0 neither beat
    the plan nor converged, in what is left of the deadline -- start 0 fails fast where
    it fails (MotionBenchMaker: about a second), and each wins where the other does not."""
    from .multistart import run_starts
    from .seeds import fit_knots

    def shape() -> list:
        if best is None:
            return []
        traj = best[1].trajectory
        t = np.linspace(0.0, traj.duration, 201)
        q, qd, _ = traj.states(t)
        return [fit_knots(problem, t, q, qd)]

    if not auto:
        outcomes = run_starts(spec, range(starts), jobs=jobs, guesses=shape())
    else:
        outcomes = run_starts(spec, range(starts), jobs=1)
        beaten = any(o.feasible and o.duration < best[1].duration for o in outcomes)
        # start 0 at a feasible local optimum no shorter than the plan: the plan's shape
        # converged to that same T on every such MotionBenchMaker problem measured (5 of 5)
        settled = any(o.feasible and o.converged for o in outcomes)
        if not beaten and not settled and spec.deadline.remaining() > AUTO_LEAST_S:
            outcomes += run_starts(spec, [], jobs=1, guesses=shape())
    for o in outcomes:
        if o.index < 0:
            o.family = "path-timed"
    return outcomes


def _choose(problem, best, nlp, plans, wall, tol, solver, seed, held,
            deadline: Deadline) -> TrajectoryResult:
    """The lower certified T of the path-timed plan and the NLP's result."""
    if nlp is not None and nlp.success and (best is None or nlp.duration < best[1].duration):
        nlp["plan_kind"] = "optimised"
        nlp.message += (f"; optimised by the NLP from T = {best[1].duration:.6g} s (path-timed)"
                        if best else "; optimised by the NLP")
        nlp.wall_time_s = wall
        return nlp
    if best is not None:
        res = result_of_plan(problem, best[1], wall, solver=solver.method, seed=seed,
                             init="seeded")
        res["plan_kind"] = "path-timed"
        res.starts = _plan_outcomes(plans) + (list(nlp.starts) if nlp is not None else [])
        reached = [o.duration for o in (nlp.starts if nlp is not None else []) if o.feasible]
        if reached and min(reached) < best[1].duration:  # a shorter one failed verification
            res.message += f"; the NLP's T = {min(reached):.6g} s failed verification"
        elif reached:  # not verified: finish() skips what the plan in hand beats
            res.message += f"; the NLP reached T = {min(reached):.6g} s, no shorter"
        elif nlp is not None:
            res.message += "; the NLP found nothing better in the time left"
        return res
    # nothing certified: say what the last attempts ran out of
    out = nlp if nlp is not None else finish(problem, [], tol, wall, solver=solver.method,
                                            seed=seed, init="seeded")
    why = [why for _, _, _, why in plans][-3:]
    if deadline.expired():
        why.append("the time limit ran out")
    if held:
        why.insert(0, held)
    out["plan_kind"] = None
    out.message = ("no certified plan: " + "; ".join(why)) if why else out.message
    out.starts = _plan_outcomes(plans) + list(out.starts)
    out.wall_time_s = wall
    return out


def _plan_outcomes(plans) -> list[StartOutcome]:
    """The path-timed attempts as start outcomes (for the result's ``starts``)."""
    out = []
    for i, how, pt, why in plans:
        ok = pt is not None and pt.certified
        T = pt.duration if ok else math.nan
        out.append(StartOutcome(-(i + 1), ok, ok, T, T, 0, 0.0 if pt is None else pt.time_s,
                                why if not how else f"{why} ({how})", math.nan, 0,
                                family="path-timed"))
    return out


def result_of_plan(problem, plan: PathTimedPlan, wall: float, **extra) -> TrajectoryResult:
    """A :class:`TrajectoryResult` holding a certified path-timed plan (its own spline
    count: the problem's variant on ``plan.n_splines`` pieces)."""
    from ..certify.dynamics import open_loop_drift

    traj = plan.trajectory
    pb = problem.variant(n_splines=plan.n_splines)
    x = pb.join(traj.knots, traj.duration)
    report = plan.report  # the winner's open-loop drift: information, as finish() adds it
    report.final_state_error, report.max_tracking_error, report.open_loop_horizon_s = \
        open_loop_drift(problem.robot, problem.task, traj)
    return TrajectoryResult(
        success=True, status=0, x=x, nit=0, trajectory=traj, duration=traj.duration,
        verification=plan.report, starts=[], seed_family="path-timed", limit_scale=1.0,
        payload_kg=pb.payload_of(x), fun=traj.duration, problem=pb, wall_time_s=wall,
        message=f"verified: path-timed plan, T = {traj.duration:.6g} s on {plan.n_splines} "
                f"splines (TOPP-RA along the collision-free path, slowed "
                f"x{plan.slow_down:.4g} to the limits)", **extra)


def scene_time_limit(time_limit: float | None) -> float:
    """The time limit of a request in clutter (s): the given one, else the default."""
    return defaults.SCENE_TIME_LIMIT if time_limit is None else float(time_limit)
