"""The three ways to the heaviest payload: the payload NLP from several starts, polished
(``nlp``), bisection on the mass with a plan certified at every probe (``bisect``), and
bisection on path-timed plans in a scene (``path``: along one path first,
:mod:`~strongarm.questions.alongpath`)."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .. import _deadline
from ..model.robots.payload import with_payload_mass
from ..nlp.options import ProblemOptions
from ..nlp.problem import TrajectoryProblem
from ..planning.anytime import result_of_plan
from ..planning.planner import solve
from ..planning.result import TrajectoryResult
from ..progress import reporter
from .alongpath import along_path
from .answers import PayloadResult
from .capacity import capacity_ratio, end_capacity, mass_scale, static_capacity

METHODS = ("nlp", "bisect", "path")


POLISH_ROUNDS = 4  # re-solves of the payload NLP's best starts from where they ended


# s per probe of the "path" method: a mass the paths can carry is certified in a second or
# two, one they cannot is given up after this (a few paths tried)
PROBE_TIME_LIMIT = 4.0


def payload_problem(robot, task, limits, n_splines, options, max_mass, cap, max_duration=None):
    """The payload NLP, its variable scaled so that the answer is of order 1."""
    ref = cap if 0 < cap < np.inf else 0.05 * max(1.0, mass_scale(robot))
    opts = replace(options or ProblemOptions(), objective="payload",
                   payload_scale=float(min(ref, max_mass)), max_payload=float(max_mass))
    if max_duration is not None:
        opts = replace(opts, max_duration=float(max_duration))
    return TrajectoryProblem(robot, task, limits, n_splines, opts)


def max_payload_nlp(robot, task, limits, n_splines, options, solver, starts, seed, jobs,
                     resolution, max_mass, progress, init, guesses=(), max_duration=None,
                     cap_why=None) -> PayloadResult:
    t0 = time.perf_counter()
    cap, why = cap_why or static_capacity(robot, task, limits)
    probes: list[dict] = []
    opts = options or ProblemOptions()
    if max_duration is not None:
        opts = replace(opts, max_duration=float(max_duration))
    pp = payload_problem(robot, task, limits, n_splines, opts, max_mass, cap)
    starts_x = [np.asarray(g, float) for g in guesses]
    if not starts_x:
        bare = TrajectoryProblem(with_payload_mass(robot, 0.0), task, limits, n_splines,
                                 replace(opts, objective="time"))
        if progress:
            kind = ("starts from collision-free paths" if bare.external_constraints
                    and init == "seeded" else f"random starts ({init})")
            reporter(progress)(f"unloaded time problem: {starts} {kind}")
        r0 = solve(bare, starts=starts, seed=seed, jobs=jobs, solver=solver, init=init,
                   progress=False, explain=False)
        probes.append({"stage": "unloaded", "mass_kg": 0.0, "success": bool(r0.success),
                       "duration": r0.duration if r0.success else None,
                       "wall_time_s": r0.wall_time_s})
        if not r0.success:
            return PayloadResult(0.0, cap, capacity_ratio(0.0, cap), why, resolution, None, probes,
                                 time.perf_counter() - t0,
                                 "no verified trajectory even without payload")
        feas = sorted((o for o in r0.starts if o.feasible), key=lambda o: o.objective)
        # distinct feasible unloaded trajectories (fastest first) start the payload NLP
        seen: list[float] = []
        for o in feas:
            if all(abs(o.objective - v) > 1e-6 * max(1.0, v) for v in seen):
                seen.append(o.objective)
                starts_x.append(pp.with_x_of(bare, np.asarray(o.x)))
            if len(starts_x) >= max(4, starts // 2):
                break
    # random knots in a mesh scene's clutter start in collision and almost never leave it:
    # there the payload NLP starts from the unloaded plans (collision-free paths) only
    own = 0 if pp.external_constraints and starts_x else starts
    if progress:
        reporter(progress)(f"payload NLP: {len(starts_x)} warm starts + {own} random "
                           f"starts")
    res = solve(pp, starts=own, seed=seed, jobs=jobs, solver=solver, init="random",
                guesses=starts_x, progress=False, explain=False)
    # polish: the best few re-solved from where they ended (the refinement's extra points
    # and margins of their first solve are dropped), while that still gains
    pool = [o for o in res.starts if o.feasible]
    for _ in range(POLISH_ROUNDS if res.success else 0):
        if _deadline.expired():
            break
        best = sorted(pool, key=lambda o: o.objective)[:3]
        again = solve(pp, starts=0, seed=seed, jobs=min(jobs, len(best)), solver=solver,
                      init="random", guesses=[np.asarray(o.x) for o in best], progress=False,
                      explain=False)
        pool = [o for o in again.starts if o.feasible]
        if not (again.success and again.payload_kg > res.payload_kg * (1 + 1e-4)):
            break
        again.starts = res.starts + again.starts
        again.wall_time_s += res.wall_time_s
        res = again
    m = float(res.payload_kg) if res.success else 0.0
    probes.append({"stage": "payload NLP", "mass_kg": m, "success": bool(res.success),
                   "duration": res.duration if res.success else None,
                   "wall_time_s": res.wall_time_s,
                   "feasible_starts": sum(o.feasible for o in res.starts),
                   "starts": len(res.starts)})
    if not res.success:
        return PayloadResult(0.0, cap, capacity_ratio(0.0, cap), why, resolution, None, probes,
                             time.perf_counter() - t0,
                             "the payload NLP found no verified trajectory: "
                             + str(res.message))
    msg = (f"largest verified payload {m:.4g} kg (payload mass as a decision variable, "
           f"{sum(o.feasible for o in res.starts)} of {len(res.starts)} starts feasible)")
    if m >= max_mass * (1 - 1e-6):
        msg += f"; at the search cap {max_mass} kg"
    if cap == 0:
        msg += ("; static capacity is 0 (the arm cannot hold itself at some posture of the "
                "straight path), so the ratio is null")
    return PayloadResult(m, float(cap), capacity_ratio(m, cap), why, resolution, res, probes,
                         time.perf_counter() - t0, msg)


def max_payload_paths(robot, task, limits, n_splines, options, solver, seed, jobs,
                       resolution, max_mass, progress) -> PayloadResult:
    """Along one path that holds the ends' capacity, then bisection on the mass with a
    request in clutter per probe where that left the bracket wide (see
    :func:`max_payload`)."""
    t0 = time.perf_counter()
    cap, why = static_capacity(robot, task, limits)
    ends, ends_why = end_capacity(robot, task, limits)
    top = min(ends, max_mass)
    probes: list[dict] = []
    best: dict = {}
    say = reporter(progress)

    def feasible(m: float) -> bool:
        pb = TrajectoryProblem(with_payload_mass(robot, m), task, limits, n_splines, options)
        # a probe asks whether the mass is carried: the first certified plan answers it
        res = solve(pb, jobs=jobs, solver=solver, seed=seed, time_limit=PROBE_TIME_LIMIT,
                    explain=False, improve=False)
        probes.append({"mass_kg": m, "success": bool(res.success),
                       "duration": res.duration if res.success else None,
                       "plan": res.get("plan_kind"), "wall_time_s": res.wall_time_s})
        say(f"payload {m:.6g} kg: " + (f"certified, T = {res.duration:.4f} s" if res.success
                                        else "no certified plan"))
        if res.success and m >= best.get("m", -1.0):
            best["m"], best["res"] = m, res
        return bool(res.success)

    lo, hi = 0.0, top
    # first along one path that holds the top mass: a probe there is a timing, not a search
    found, failed, along = along_path(robot, task, limits, n_splines, options, seed, top,
                                      resolution, progress)
    probes.extend(along)
    if found is not None:
        m, pb, plan = found
        res = result_of_plan(pb, plan, time.perf_counter() - t0, seed=seed, init="seeded")
        res["plan_kind"] = "path-timed"
        best["m"], best["res"] = m, res
        lo, hi = m, failed  # what failed along that path, other paths may still carry
    else:
        if not feasible(0.0):
            return PayloadResult(0.0, cap, capacity_ratio(0.0, cap), why, resolution, None,
                                 probes, time.perf_counter() - t0,
                                 "no verified trajectory even without payload")
        if np.isfinite(top) and top > 0 and feasible(top * (1.0 - 1e-6)):
            lo = hi = top * (1.0 - 1e-6)
    while np.isfinite(hi) and hi - lo > resolution * hi and not _deadline.expired():
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    m = best["m"]
    how = "bisection on the mass, each probe a path-timed request in the scene"
    if found is not None:
        how = ("bisection on the mass along a path planned to hold the ends' capacity at rest"
               + (", then on path-timed requests in the scene"
                  if any(not p.get("along_path") for p in probes) else ""))
    msg = f"largest verified payload {m:.4g} kg ({how}; {ends_why})"
    if any(not p["success"] and p["mass_kg"] == hi for p in probes):
        msg += f"; {hi:.4g} kg found no certified plan" + (
            " along that path" if found is not None and hi == failed else "")
    return PayloadResult(float(m), float(cap), capacity_ratio(m, cap), why, resolution, best["res"],
                         probes, time.perf_counter() - t0, msg)


def max_payload_bisect(robot, task, limits, n_splines, options, solver, starts, seed, jobs,
                        resolution, max_mass, progress) -> PayloadResult:
    t0 = time.perf_counter()
    cap, why = static_capacity(robot, task, limits)
    probes: list[dict] = []
    best: dict = {}

    def feasible(m: float, guess: np.ndarray | None) -> TrajectoryResult:
        pb = TrajectoryProblem(with_payload_mass(robot, m), task, limits, n_splines, options)
        guesses = [guess] if guess is not None else []
        # a mesh scene's starts are collision-free paths (init "seeded")
        init = "seeded" if pb.external_constraints else "continuation"
        res = solve(pb, starts=starts, seed=seed, jobs=jobs, solver=solver,
                    init=init, guesses=guesses, progress=False, explain=False)
        probes.append({"mass_kg": m, "success": bool(res.success),
                       "duration": res.duration if res.success else None,
                       "wall_time_s": res.wall_time_s})
        if progress:
            reporter(progress)(f"payload {m:.6g} kg: "
                               f"{'feasible' if res.success else 'not found'}"
                               + (f", T = {res.duration:.4f} s" if res.success else ""))
        if res.success:
            best["m"], best["res"] = m, res
        return res

    r0 = feasible(0.0, None)
    if not r0.success:
        return PayloadResult(0.0, cap, None if cap == 0 else 0.0, why, resolution, None, probes,
                             time.perf_counter() - t0,
                             "no verified trajectory even without payload")
    lo, hi = 0.0, None
    m = max(cap if 0 < cap < np.inf else 0.0, 0.01 * max(1.0, mass_scale(robot)))
    while hi is None:
        if _deadline.expired():  # the time limit: nothing heavier was probed
            hi = np.nan
            break
        r = feasible(m, best["res"].x)
        if r.success:
            lo = m
            m *= 2.0
            if m > max_mass:
                hi = np.inf
                break
        else:
            hi = m
    while np.isfinite(hi) and (hi - lo) > resolution * hi and not _deadline.expired():
        mid = 0.5 * (lo + hi)
        r = feasible(mid, best["res"].x)
        if r.success:
            lo = mid
        else:
            hi = mid
    res = best["res"]
    ratio = capacity_ratio(lo, cap)
    msg = (f"largest verified payload {lo:.4g} kg (next probe {hi:.4g} kg failed)"
           if np.isfinite(hi) else f"largest verified payload {lo:.4g} kg (none heavier "
           "probed)" if np.isnan(hi) else f"feasible up to the search cap {max_mass} kg")
    if cap == 0:
        msg += "; static capacity is 0 (the arm cannot hold itself at some posture of the "\
               "straight path), so the ratio is null"
    return PayloadResult(float(lo), float(cap), ratio, why, resolution, res, probes,
                         time.perf_counter() - t0, msg)
