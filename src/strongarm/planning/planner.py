"""``solve``: plan a verified trajectory from seeded and random starts."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from .. import _deadline, defaults
from .._deadline import Deadline
from .._interrupt import interruptible
from ..certify.verification import Tolerances
from ..errors import InputError
from ..nlp.problem import TrajectoryProblem
from ..nlp.solvers import SolverOptions
from ..progress import shows_bar
from .result import TrajectoryResult, finish
from .start import evaluate_as_is


@interruptible
def solve(request, *, starts: int | None = None, seed: int = defaults.SEED,
          jobs: int | None = defaults.JOBS, solver: SolverOptions | None = None,
          init: str = defaults.INIT, tolerances: Tolerances | None = None, progress=False,
          guesses: Sequence[np.ndarray] | None = None, transcription: bool | None = None,
          seeds: Sequence | None = None, budget=None,
          time_limit: float | None = None, improve: bool | str = defaults.IMPROVE,
          explain: bool = True) -> TrajectoryResult:
    """Plan a verified smooth trajectory (paper §2) from seeded and random starts.

    Parameters
    ----------
    request : Request or TrajectoryProblem
        What is asked (:class:`~strongarm.model.request.Request`: robot, task, limits,
        scene, payload or payload interval, objective, splines, points, horizon); or the
        NLP built from one (:meth:`TrajectoryProblem.from_request`, a spec's
        :meth:`~strongarm.files.spec.Spec.problem`), whose own options then hold.
    starts : int, optional
        Number of random starts (the paper's guesses, §3.2.3), >= 0; default 100. For a
        URDF arm in a scene with ``init="seeded"``, each start is a collision-free path
        instead (planned on the exact geometry with the start's own random numbers,
        timed and fitted with the splines: :func:`strongarm.planning.seeds.path_guess`),
        and the default is 2.
    seed : int
        Seed; random start ``i`` uses ``numpy.random.default_rng([seed, i])``, so
        results do not depend on ``jobs``.
    jobs : int, optional
        Worker processes (default: the cores this process may use; 1: this process).
    solver : SolverOptions, optional
    init : {"seeded", "random", "continuation"}
        ``"seeded"``: starts that know the dynamics first (see :mod:`strongarm.planning.seeds`:
        fitted to the time-optimal trajectory -- from 8 splines on, with fewer only if
        no random start is feasible -- and the solution on fewer splines embedded
        exactly), then the random starts, solved as ``"continuation"`` does; the
        minimum-effort seed only if none of them is feasible. ``"random"``: the paper's
        protocol only (knots uniform in [-pi, pi] rad, T0 = 1 s). ``"continuation"``: the
        same random guesses, each solved first at looser torque limits (x2, x1.5, x1.2)
        and warm-started down to the real ones.
    tolerances : Tolerances, optional
    progress : bool or callable
        ``True``: a progress bar, and what the seeds are computing on stderr; a callable
        receives those messages instead (:mod:`strongarm.progress`).
    guesses : sequence of ndarray, optional
        Extra initial guesses (e.g. a previous solution), tried before the others.
    transcription : bool, optional
        Whether ``"seeded"`` uses direct-transcription seeds (default: for arms of up
        to 3 joints; they cost a one-off computation per task and limits, cached).
    seeds : sequence of strongarm.planning.seeds.Seed, optional
        With ``"seeded"``: these seeds instead of the computed ones (a caller that
        schedules the seed problems itself, like the analyses).
    budget : strongarm.planning.budget.Budget, optional
        What the seeds, bounds and failure explanation may spend (guesses, not
        seconds); default ``Budget.for_request(starts)``: in proportion to the random
        starts. Kept in the result as ``result["budget"]``.
    time_limit : float, optional
        Seconds the whole request may take (> 0). For a URDF arm in a scene with
        ``init="seeded"``, a minimum-time task from rest to rest with one payload and no
        lines or vias (:func:`path_timed_applies`), the request is anytime
        (:mod:`strongarm.planning.anytime`): the first certified plan comes from a
        collision-free path timed under the limits, without optimisation, and the whole
        request keeps within :data:`strongarm.defaults.SCENE_TIME_LIMIT` (10 s) unless a
        limit is given; if no path certifies, the NLP follows in the time left. Elsewhere
        there is no limit unless one is given (the NLP's iterations stop at it, keeping
        their best feasible point).
    improve : bool or "auto"
        In a scene, after the first certified plan: ``"auto"`` (the default,
        :data:`strongarm.defaults.IMPROVE`) runs the NLP once from the direct path and, if
        that does not beat the plan, once from the plan's shape, in this process, until
        they converge or ``time_limit`` is up (4 s at most,
        :data:`strongarm.planning.anytime.AUTO_NLP_S`); ``True`` from both and further
        paths, in ``jobs`` processes, for the rest of ``time_limit``; ``False`` returns the
        first plan.
        The lower certified T is returned, and the result says which plan it is.
    explain : bool
        Add the cached baseline of the question (``time_optimal_duration``, ...:
        :func:`strongarm.planning.bounds.attach_bounds`) and, without a verified plan, why
        (``why``: :func:`~strongarm.planning.bounds.explain_failure`, which may compute a
        minimum-effort bound for an arm of up to 3 joints within the budget); the result
        document then says what ``strongarm solve`` says. False for a search inside
        another question.
    Returns
    -------
    TrajectoryResult
        ``success`` only if the returned trajectory passed verification;
        ``seed_family`` says which family of starts produced it.
    """
    t0 = time.perf_counter()
    improve = _improve(improve)
    if time_limit is not None and not (isinstance(time_limit, int | float)
                                       and math.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time_limit must be a number of seconds > 0, got {time_limit!r}")
    # the request's deadline, from its start; in clutter the default limit applies without one
    given = None if time_limit is None else Deadline.after(time_limit)
    in_clutter = Deadline.after(defaults.SCENE_TIME_LIMIT) if given is None else given
    problem = _problem(request)
    if starts is None:
        starts = defaults.SCENE_STARTS if _path_starts(problem, init) else defaults.STARTS
    if problem.options.scene is not None:  # a posture in collision is bad input
        from ..certify.clearance import check_postures

        check_postures(problem.robot, problem.options.scene, problem.task)
        for extra in problem.extra_constraints:
            extra.check_postures(problem.task)
    if jobs is None:
        from .multistart import default_jobs

        jobs = default_jobs()
    from .budget import Budget

    budget = budget or Budget.for_request(starts)
    if _path_starts(problem, init) and seeds is None and not guesses and path_timed_applies(
            problem):
        from .anytime import solve_in_clutter

        res = solve_in_clutter(problem, starts=int(starts), seed=seed, jobs=jobs,
                               solver=solver or SolverOptions(), tolerances=tolerances,
                               progress=progress, time_limit=time_limit,
                               deadline=in_clutter.earlier(_deadline.current()),
                               improve=_improve(improve), t0=t0, budget=budget)
    else:
        with _deadline.until(given):
            res = _solve_problem(problem, starts, seed, jobs, solver, init, tolerances,
                                 progress, guesses, transcription, seeds, budget=budget)
    if not res.success and seeds is None and _ladder_applies(res.problem):
        res = _up_the_ladder(res, starts, seed, jobs, solver, init, tolerances, progress,
                             transcription, budget, given)
    if explain:
        from .bounds import attach_bounds, explain_failure

        attach_bounds(res)
        if not res.success:
            res["why"] = explain_failure(res, jobs=jobs)
    res.wall_time_s = time.perf_counter() - t0
    return res


def _improve(improve) -> bool | str:
    """``improve`` checked: True, False or "auto"."""
    if improve == "auto" or isinstance(improve, bool):
        return improve
    raise ValueError(f"improve must be True, False or 'auto', got {improve!r}")


# a task with straight lines or via points that finds no certified plan on its pieces is
# solved again on twice as many (from the best iterates, embedded exactly), up to this
LINE_LADDER_MAX = 24


def _ladder_applies(problem: TrajectoryProblem) -> bool:
    """Lines and vias need pieces enough to follow them: where they are few, more help."""
    task = problem.task
    return (task.retreat is not None or task.approach is not None or bool(task.via)) \
        and 2 * max(problem.n_splines) <= LINE_LADDER_MAX


def _up_the_ladder(res: TrajectoryResult, starts, seed, jobs, solver, init, tolerances,
                   progress, transcription, budget,
                   deadline: Deadline | None) -> TrajectoryResult:
    """``res`` failed on its pieces: the same request on twice as many, from its best
    iterates (the n -> 2n embedding is exact), while it fails, the ladder allows and the
    request's ``deadline`` (or the ambient one of :mod:`strongarm._deadline`) has not
    passed; the result's ``ladder`` says which counts were tried and why the fewer did not
    certify."""
    from ..certify.violations import stayed_violated
    from ..progress import reporter
    from .seeds import embed

    steps = []
    while not res.success and _ladder_applies(res.problem):
        pb = res.problem
        if _deadline.current().earlier(deadline).expired():
            break
        steps.append({"n_splines": max(pb.n_splines),
                      "why": stayed_violated(res) or res.message})
        bigger = pb.variant(n_splines=[2 * n for n in pb.n_splines])
        best = sorted((o for o in res.starts if o.x), key=lambda o: (
            not o.converged, o.max_violation if o.max_violation == o.max_violation else 1e9))
        guesses = [embed(pb, np.asarray(o.x), bigger) for o in best[:2]]
        reporter(progress)(f"no certified plan on {max(pb.n_splines)} splines: "
                           f"{2 * max(pb.n_splines)} next, from the best iterates")
        with _deadline.until(deadline):
            res = _solve_problem(bigger, starts, seed, jobs, solver, init, tolerances,
                                 progress, guesses, transcription, None, budget=budget)
    if steps:
        res["ladder"] = {"tried": steps, "certified_n_splines": max(res.problem.n_splines)
                         if res.success else None}
        if res.success:
            res.message += (f"; on {max(res.problem.n_splines)} splines (the ladder: "
                            + "; ".join(f"on {s['n_splines']}, {s['why']}" for s in steps)
                            + ")")
    return res


def path_timed_applies(problem: TrajectoryProblem) -> bool:
    """Whether a plan timed along a collision-free path can answer ``problem``: minimum
    time for one payload, from rest to rest, with no straight lines or via points (a path
    in joint space meets neither exactly). Else the NLP plans it alone."""
    task, opt = problem.task, problem.options
    at_rest = not (np.any(task.start_velocity) or np.any(task.end_velocity) or any(
        a is not None and np.any(a) for a in (task.start_acceleration, task.end_acceleration)))
    return (opt.objective == "time" and problem.payload_range is None and not problem.effort
            and not problem.payload and at_rest and task.retreat is None
            and task.approach is None and not task.via)


def _path_starts(problem: TrajectoryProblem, init: str) -> bool:
    """Whether the starts are collision-free paths: a URDF arm in a scene, "seeded"."""
    return init == "seeded" and bool(problem.external_constraints)


def _problem(request) -> TrajectoryProblem:
    """The problem ``solve`` was asked about (see its parameters)."""
    from ..model.request import Request

    if isinstance(request, TrajectoryProblem):
        return request
    if not isinstance(request, Request):
        raise InputError(f"solve(request): request must be a strongarm.Request (sa.Request(robot, "
                         f"task, limits, ...)), got {type(request).__name__}")
    return TrajectoryProblem.from_request(request)


def _solve_problem(problem: TrajectoryProblem, starts: int, seed: int, jobs: int,
                   solver: SolverOptions | None, init: str, tolerances: Tolerances | None,
                   progress: bool, guesses, transcription: bool | None,
                   seeds, simulate: bool = True, budget=None,
                   fallbacks: bool = True) -> TrajectoryResult:
    """Solve one problem from its starts, then its fallbacks (the seeds' families in turn).

    Long because the families of starts share one list of outcomes and one best, which
    each fallback is decided on; ``fallbacks=False``: a seed problem of another request
    (see ``seeded_only`` below).
    """
    from .multistart import INITS, StartSpec, run_one, run_starts
    from .seeds import effort_seeds, seeds_for, time_optimal_seeds

    if init not in INITS:
        raise ValueError(f"init must be one of {INITS}, got {init!r}")
    if int(starts) != starts or starts < 0:
        raise ValueError(f"starts must be an integer >= 0, got {starts}")
    solver = solver or SolverOptions()
    tol = tolerances or Tolerances()
    t0 = time.perf_counter()
    # "seeded": its random starts are the continuation protocol's (looser limits first)
    paths = _path_starts(problem, init)
    spec = StartSpec(problem=problem, solver=solver, tolerances=tol,
                     init="path" if paths else "continuation" if init == "seeded" else init,
                     seed=seed, deadline=_deadline.current())  # workers keep the request's
    outcomes: list = []

    # seeds already satisfy the dynamics nearly: solved directly, without continuation
    seed_spec = replace(spec, init="random") if init == "seeded" else spec

    def run(batch) -> None:
        """Seeded and given starts, in this process, indices -1, -2, ..."""
        for family, x0, as_is in batch:
            o = run_one(seed_spec, -(len(outcomes) + 1), np.asarray(x0, float))
            o.family = family
            outcomes.append(o)
            if as_is:
                outcomes.append(evaluate_as_is(problem, x0, -(len(outcomes) + 1), family,
                                               tol))

    run([("given", g, False) for g in (guesses or [])])
    info: dict = {}
    computed = init == "seeded" and seeds is None  # seeds found here, not given
    if init == "seeded":
        def seeded_only(p: TrajectoryProblem) -> TrajectoryResult:
            # a seed of this problem: checked, not simulated (the winner here will be); no
            # level walk, and the effort seed only from a bound already cached -- the walk
            # and computing the bound are this request's fallbacks, run once on its own
            # splines (a seed problem on n/p splines that needed them cost minutes on the
            # way to a level only n reaches: T4 at 12 %/18 %, 20 splines, 378 s on 1 core
            # before its own walk began)
            return _solve_problem(p, 0, seed, 1, solver, "seeded", tol, progress, None,
                                  transcription, None, simulate=False, budget=budget,
                                  fallbacks=False)

        if seeds is None:
            seeds, info = seeds_for(problem, seeded_only, (solver, tol, budget), transcription,
                                    jobs, progress, budget)
        run([(sd.family, sd.x0, sd.as_is) for sd in seeds])
    if paths and starts:
        from ..progress import reporter

        reporter(progress)(f"{int(starts)} starts, each from its own collision-free path "
                           "(RRT-Connect on the exact geometry, timed with TOPP-RA, fitted "
                           f"with {max(problem.n_splines)} splines), then the NLP")
    outcomes += run_starts(spec, range(int(starts)), jobs=jobs, progress=shows_bar(progress))
    if computed and info.pop("time_optimal_deferred", False) and not any(
            o.feasible for o in outcomes):
        # few splines: the time-optimal seed only where the random starts failed
        more, extra = time_optimal_seeds(problem, jobs, progress, budget)
        info |= extra
        run([(sd.family, sd.x0, sd.as_is) for sd in more])
    # the fallbacks below start from random knots, which know nothing of a scene's clutter
    walk = None
    walks = computed and fallbacks and not paths and not (problem.effort or problem.payload)
    if walks and not any(o.feasible for o in outcomes):
        from .walk import walk_request  # down the torque limits (planning.walk)

        # first from the time-optimal seed: it needs no bound, and keeps the time-optimal
        # motion's shape (its plan is close to the minimum time)
        walk = walk_request(seed_spec, outcomes, info, budget, progress,
                            families=("time-optimal",))
        if walk is not None and walk.reached is not None:
            outcomes.append(walk.reached.outcome)  # verified at the requested limits
        elif walk is not None and walk.lowest_x is not None:
            info |= {"walk_scale": walk.lowest, "walk_x": walk.lowest_x}
    if computed and not paths and not problem.effort and not any(
            o.feasible for o in outcomes):
        # the minimum-effort seed costs a chain of effort solves: only when nothing else
        # (seeded, random, the walk from the time-optimal seed) was feasible, and the
        # task is not too slow for max_duration
        if not (info.get("time_optimal") or 0.0) > problem.options.max_duration:
            # a seed problem's effort seed reads a cached bound only (see seeded_only)
            own = budget if fallbacks or budget is None else replace(budget, bound_guesses=0)
            more, extra = effort_seeds(problem, seeded_only, (solver, tol, budget),
                                       transcription, own)
            info |= extra | {"skipped": info.get("skipped", []) + extra["skipped"]}
            run([(sd.family, sd.x0, sd.as_is) for sd in more])
    if walks and not any(o.feasible for o in outcomes):
        from .walk import walk_request

        # from the certified points: the minimum-effort solution, the time-optimal walk's
        # lowest level (the lower first), with what is left of the walks' budget
        walk = walk_request(seed_spec, outcomes, info, budget, progress,
                            families=("effort", "walk"),
                            spent=len(walk.steps) if walk is not None else 0, before=walk)
        if walk is not None and walk.reached is not None:
            outcomes.append(walk.reached.outcome)
    info.pop("walk_x", None)  # a vector: the walk's record keeps it (result["walk"])
    res = finish(problem, outcomes, tol, time.perf_counter() - t0, simulate=simulate,
                 solver=solver.method, seed=seed, init=init, seed_info=info, budget=budget)
    if walk is not None:
        res["walk"] = walk.to_dict()
        if not res.success:
            res.message += "; " + walk.message()
    return res
