"""How far a smooth result is from what the arm's physics permits, and why a search failed.

* :func:`attach_bounds` adds to a :class:`~strongarm.solve.TrajectoryResult` the
  unrestricted baseline of the same question: the time-optimal T for the time
  objective (``time_optimal_duration``, ``time_optimal_ratio``), the minimum-effort
  bound for the effort objective (``effort_bound``, ``effort_bound_ratio``), from the
  cache or computed on request.
* :func:`explain_failure` says, for a result without a verified trajectory, what was
  tried and whether any torque history can do the task: "out of reach for any torque
  history within H s" is a different answer from "the spline search did not find one".
"""

from __future__ import annotations

from ..baselines import cache
from ..baselines.effortbound import DEFAULT_HORIZON
from ..certify.violations import stayed_violated
from ..defaults import BOUND_GUESSES  # noqa: F401 - the CLI's default --guesses
from ..model.limits import unheld_notes
from .budget import Budget
from .seeds import bound_hint


def _budget(res, budget: Budget | None) -> Budget:
    """``budget``, else the one ``res`` was solved with, else a full one."""
    return budget or res.get("budget") or Budget.full()


def effort_bound_data(robot, task, limits, max_duration: float, budget: Budget | None = None,
                      compute: bool = False, jobs: int | None = None,
                      scene=None) -> dict | None:
    """The effort bound's JSON for these inputs: cached (from at least as many guesses as
    ``budget`` affords; any, when it affords none), else computed with those guesses if
    ``compute`` and the budget affords some; else None. ``scene``: a planar arm's scene
    the bound keeps clear (:func:`strongarm.baselines.cache.baseline_scene`)."""
    guesses = (budget or Budget.full()).bound_guesses
    if compute and guesses:
        return cache.effort_bound(robot, task, limits, max_duration, guesses, jobs=jobs,
                                  scene=scene)
    return cache.cached_effort_bound(robot, task, limits, max_duration, guesses,
                                     scene=scene)


def problem_scene(problem):
    """The scene a problem's direct baselines keep (a planar arm's) and the note of what
    they leave out (a URDF arm's): :func:`strongarm.baselines.cache.baseline_scene`."""
    return cache.baseline_scene(problem.robot, problem.options.scene)


def attach_bounds(res, compute: bool = False, jobs: int | None = None,
                  polish: bool | None = None, budget: Budget | None = None) -> None:
    """Add the baseline of ``res``'s question (see module docstring) when one is known.

    Parameters
    ----------
    res : TrajectoryResult
    compute : bool
        Compute a missing baseline (a one-off of seconds to a minute, cached) within
        the budget.
    jobs : int, optional
        Worker processes for that computation.
    polish : bool, optional
        Effort objective: also start the direct problem from the smooth solution itself
        (one solve), so the bound is never above what the smooth result shows possible.
        Default: for arms of up to 3 joints, when the budget computes effort bounds.
    budget : Budget, optional
        Default: the one ``res`` was solved with (``res["budget"]``), else a full one. A
        cached baseline serves if it is from at least as many guesses as the budget's.
    """
    from .seeds import TRANSCRIPTION_MAX_DOF

    pb = res.problem
    if res.trajectory is None:
        return
    budget = _budget(res, budget)
    robot, task, limits = pb.robot, pb.task, pb.limits
    scene, left_out = problem_scene(pb)
    if left_out and pb.options.objective in ("time", "effort"):
        res["bounds_note"] = left_out
    if pb.effort:
        h = pb.options.max_duration
        found = []
        data = effort_bound_data(robot, task, limits, h, budget, compute, jobs, scene)
        if data is not None and data.get("success"):
            found.append((float(data["limit_scale"]), float(data["duration"]), "guesses"))
        if polish if polish is not None else (robot.dof <= TRANSCRIPTION_MAX_DOF
                                              and budget.computes_bound):
            from ..baselines.effortbound import solve_effort_bound
            from ..model.request import Request

            own = solve_effort_bound(Request(robot, task, limits, scene=scene, max_duration=h),
                                     guesses=0, trajectories=[res.trajectory], jobs=1)
            if own.success:
                found.append((own.limit_scale, own.duration, "smooth solution"))
        if found:
            s, t, source = min(found)
            res["effort_bound"] = s
            res["effort_bound_duration"] = t
            res["effort_bound_source"] = source
            res["effort_bound_ratio"] = float(res["limit_scale"]) / s
    elif pb.options.objective == "time":
        guesses = budget.time_optimal_guesses
        data = (cache.time_optimal(robot, task, limits, guesses=guesses, jobs=jobs,
                                   scene=scene)
                if compute else cache.load(robot, task, limits, guesses=guesses,
                                           intervals=100, seed=0, **cache.scene_key(scene)))
        if data is not None and data.get("success"):
            res["time_optimal_duration"] = float(data["duration"])
            res["time_optimal_ratio"] = res.trajectory.duration / float(data["duration"])


def explain_failure(res, compute: bool = True, jobs: int | None = None,
                    budget: Budget | None = None) -> str:
    """Why ``res`` has no verified trajectory, in words (empty for a success).

    Cheap answers first: an end at rest the arm cannot hold within the torque limits
    (:func:`strongarm.model.limits.unheld_notes`; then the scene is not blamed), a
    time-optimal duration beyond ``max_duration`` (found by the seeds), a cached
    minimum-effort bound within ``min(max_duration, 5 s)``. With
    ``compute`` that bound is computed if it is not cached, for arms of up to 3 joints,
    as far as ``budget`` affords (default: the one ``res`` was solved with); what is
    skipped is said, with how to get it.
    """
    if res.success:
        return ""
    from .seeds import TRANSCRIPTION_MAX_DOF

    pb = res.problem
    budget = _budget(res, budget)
    fams = {}
    for o in res.starts:
        c = fams.setdefault(o.family, [0, 0])
        c[0] += 1
        c[1] += int(o.converged)
    tried = ", ".join(f"{n} {f} ({c} converged)" for f, (n, c) in fams.items()) or "no start"
    n = "/".join(str(k) for k in sorted(set(pb.n_splines)))
    parts = [f"tried {tried}, with {n} splines"]
    broke = stayed_violated(res)
    if broke:
        parts.append(broke)
    info = res.get("seed_info") or {}
    skipped = list(info.get("skipped") or [])
    horizon = min(pb.options.max_duration, DEFAULT_HORIZON)
    scene, left_out = problem_scene(pb)
    kept = (f", keeping the scene's {1000 * scene.margin:g} mm" if scene is not None
            else "")
    unheld = unheld_notes(pb.robot, pb.task, pb.limits)
    if unheld:  # a likelier reason than the scene: gravity alone exceeds a limit there
        parts.append("; ".join(unheld) + ": a plan must arrive there still accelerating, "
                     "and the arm cannot stay")
    if left_out:
        others = unheld or (broke and "clearance" not in broke)  # a likelier reason named
        parts.append(left_out + ("" if others else
                                 f", and the scene, which keeps "
                                 f"{1000 * pb.options.scene.margin:g} mm between every checked "
                                 "pair, may be what blocks this task (solve without it, or "
                                 "with --no-self-collision, to tell)"))
    if pb.effort:
        if skipped:
            parts.append(budget.over(skipped, bound_hint(pb.options.max_duration, pb.robot)))
        return "; ".join(parts)
    fastest = info.get("time_optimal")
    if fastest is not None and fastest > pb.options.max_duration:
        parts.append(f"out of reach within max_duration = {pb.options.max_duration:g} s: the "
                     f"fastest torque history found within the torque limits takes "
                     f"{fastest:.4g} s (strongarm bangbang)")
        return "; ".join(parts)
    compute = compute and pb.robot.dof <= TRANSCRIPTION_MAX_DOF
    data = effort_bound_data(pb.robot, pb.task, pb.limits, horizon, budget, compute, jobs,
                             scene)
    if data is not None and data.get("success"):
        s = float(data["limit_scale"])
        if s > 1.0:
            parts.append(f"out of reach for any torque history found within {horizon:g} s"
                         f"{kept}: the least found needs {s:.3g} x the torque limits "
                         f"(strongarm bangbang --objective effort --max-duration {horizon:g})")
        else:
            smooth = info.get("effort_scale")
            why = (f"; the smoothest found with {n} splines needs {smooth:.3g} x the limits"
                   if smooth is not None else "")
            parts.append(f"physically within reach: a torque history within {horizon:g} s"
                         f"{kept} needs only {s:.3g} x the torque limits, so the spline "
                         f"search did not find one{why}: try more splines")
    elif data is not None:
        parts.append(f"no torque history within {horizon:g} s was found either "
                     f"({data.get('message', '')[:120]})")
    elif compute and not budget.computes_bound:
        skipped.append(f"whether any torque history within {horizon:g} s can do the task "
                       "(the minimum-effort bound)")
    if skipped:
        parts.append(budget.over(skipped, bound_hint(horizon, pb.robot)))
    return "; ".join(parts)
