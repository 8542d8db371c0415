"""The seeds of ``solve(init="seeded")``: starts that know the dynamics, beside random ones.

For a problem on n splines the seeded initialisation tries, before the random starts
(the paper's protocol, §3.2.3):

* ``"time-optimal"`` (time, energy and weighted objectives): the knots fitted to the
  time-optimal trajectory of the same task and torque limits (direct multiple shooting,
  :mod:`strongarm.baselines.timeoptimal`, cached on disk) -- from
  :data:`TIME_OPTIMAL_FROM` splines on; with fewer, only when no random start is
  feasible (:func:`time_optimal_seeds`);
* ``"effort"`` (same objectives, only when the other seeds give nothing feasible): the
  minimum-effort spline trajectory of the same problem within
  :data:`~strongarm.baselines.effortbound.DEFAULT_HORIZON` s -- when its certified limit scale is
  at most 1 it is a feasible start at the given limits (:func:`effort_seeds`);
* ``"transcription"`` (effort objective): the knots fitted to the best distinct
  minimum-effort torque histories (:mod:`strongarm.baselines.effortbound`, cached on disk);
* ``"refined"``: the seeded solution on n/p splines (p the smallest prime factor of n),
  embedded exactly on n splines (:func:`strongarm.planning.seeds.embed`), both as a start and
  as it is, so n splines never end worse than n/p.

Direct transcription is only used for arms of up to :data:`TRANSCRIPTION_MAX_DOF`
joints by default (its cost grows steeply with the joint count); the refined seeds
always are. How many guesses the transcriptions get scales with the request
(:class:`~strongarm.planning.budget.Budget`); a seed the budget cannot afford (and
no cache holds) is skipped, and the result's ``seed_info["skipped"]`` says so. Seed
problems solved here are kept in memory for the process, so a run
over many levels or spline counts solves each once.

The seeds are built from three pieces, also used by the second analysis:

* :func:`fit_knots` -- the knots whose splines follow a given trajectory best (least
  squares on positions and, weighted, velocities at its samples). The boundary
  conditions hold exactly whatever the fit, because they are built into the spline
  basis; only the interior knots are fitted. Used on the direct-transcription
  trajectories of :mod:`strongarm.baselines.transcription` (time-optimal and minimum-effort).
* :func:`embed` -- a solution on n pieces as a decision vector on m pieces. When every
  joint's m is a multiple of its n, the knot set of n pieces is a subset of that of m
  pieces, so the C2 cubic spline on n pieces *is* a spline on m pieces: sampling it at
  the new knots reproduces it exactly (to rounding), and a feasible n-spline trajectory
  is a feasible start for m splines. More splines then never need to do worse.
* :func:`refinement_chain` -- the numbers of splines that nest below n (n, n/p, n/p^2,
  ... for the smallest prime factor p), along which a solution is carried upwards.
"""

from __future__ import annotations

import hashlib
import pickle
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..baselines.effortbound import DEFAULT_HORIZON
from ..errors import InputError
from ..model.spline import fit_knots_to
from ..nlp.problem import TrajectoryProblem
from ..progress import reporter
from .budget import Budget


def fit_knots(problem: TrajectoryProblem, t: np.ndarray, q: np.ndarray,
              qd: np.ndarray | None = None, duration: float | None = None,
              velocity_weight: float = 0.3, limit_scale: float = 1.0) -> np.ndarray:
    """Decision vector of ``problem`` whose splines follow the samples ``(t, q, qd)``.

    Parameters
    ----------
    problem : TrajectoryProblem
    t : ndarray (K,)
        Sample times (s), from 0 to the trajectory's T.
    q, qd : ndarray (K, dof)
        Positions (rad) and optionally velocities (rad/s) at ``t``.
    duration : float, optional
        T of the fitted splines (s); default ``t[-1]`` (the samples are stretched in
        time to fit another T).
    velocity_weight : float
        Weight of the velocity residuals (times T, so in rad like the positions).
    limit_scale : float
        The effort objective's initial limit scale (ignored by other objectives).

    Returns
    -------
    ndarray
        Knots of every joint, T (and s). The task's boundary conditions hold exactly.
    """
    q = np.atleast_2d(np.asarray(q, float))
    if q.shape != (np.size(t), problem.robot.dof):
        raise ValueError(f"q must have shape ({np.size(t)}, {problem.robot.dof}), got {q.shape}")
    knots, T = fit_knots_to(problem.bases, problem.task, t, q, qd, duration, velocity_weight)
    return problem.join(knots, T, limit_scale)


def embed(source: TrajectoryProblem, x: np.ndarray, target: TrajectoryProblem,
          limit_scale: float | None = None) -> np.ndarray:
    """``source``'s solution ``x`` as a decision vector of ``target`` (same task).

    The target's knots are the source trajectory's positions at the target's knot
    times; exact when every source knot is a target knot (equal-length pieces: every
    joint's target spline count a multiple of the source's, :func:`nests`), an
    interpolation otherwise. ``limit_scale`` defaults to the source's.
    """
    traj = source.trajectory(x)
    knots = []
    for j, b in enumerate(target.bases):
        times = traj.duration * b.knot_s
        knots.append(traj.evaluate(times, 0)[:, j] if times.size else np.zeros(0))
    scale = source.limit_scale_of(x) if limit_scale is None else limit_scale
    return target.join(knots, traj.duration, scale, end=source.end_of(x))


def nests(n_from: Sequence[int], n_to: Sequence[int]) -> bool:
    """Whether splines on ``n_from`` pieces per joint are splines on ``n_to`` pieces."""
    return all(b % a == 0 for a, b in zip(n_from, n_to, strict=True))


def refinement_chain(n: int, smallest: int = 3) -> list[int]:
    """Spline counts that nest up to ``n``, smallest first: ``[.., n/p, n]``.

    ``p`` is n's smallest prime factor at each step; the chain stops below ``smallest``
    (40 -> [5, 10, 20, 40]; 9 -> [3, 9]; 7 -> [7]).
    """
    chain = [int(n)]
    m = int(n)
    while True:
        p = next((k for k in range(2, m + 1) if m % k == 0), m)
        if m // p < smallest or p == m:
            break
        m //= p
        chain.append(m)
    return chain[::-1]


FAMILIES = ("time-optimal", "effort", "transcription", "refined", "random", "walk", "path")
PATH_TIME_LIMIT = 10.0  # s the collision-free path planner may search, per start
TRANSCRIPTION_MAX_DOF = 3
# the embedded solution on fewer splines is a seed from this many splines on: below, its
# extra problem (built, compiled, solved) costs more than it finds on the paper's tasks,
# whose few-spline optima the time-optimal seed and the random starts already reach
REFINED_FROM = 8
# Below this many splines the time-optimal seed is only computed when no other start is
# feasible: with 6 splines on T1-T4 it never changed the best T, while its one-off
# direct transcription was most of a first run (benchmarks/bench_init.py, README).
TIME_OPTIMAL_FROM = 8
_MEMO: dict[str, object] = {}
_MEMO_SIZE = 256


@dataclass
class Seed:
    """One seeded start: its family, decision vector, and whether it is also to be
    taken as it is (no optimisation) when it already satisfies every limit."""

    family: str
    x0: np.ndarray
    as_is: bool = False


def _key(*parts) -> str:
    return hashlib.sha1(pickle.dumps(parts)).hexdigest()


def _memo(key: str, compute: Callable[[], object]):
    if key not in _MEMO:
        if len(_MEMO) >= _MEMO_SIZE:
            _MEMO.clear()
        _MEMO[key] = compute()
    return _MEMO[key]


def clear_memo() -> None:
    """Forget the seed problems solved in this process."""
    _MEMO.clear()


def _say(progress, text: str) -> None:
    reporter(progress)(text)


def use_transcription(problem: TrajectoryProblem, transcription: bool | None) -> bool:
    """Whether direct-transcription seeds are used (default: up to 3 joints)."""
    if transcription is None:
        return problem.robot.dof <= TRANSCRIPTION_MAX_DOF
    return bool(transcription)


def bound_hint(horizon: float, robot) -> str:
    """How to get a minimum-effort bound a budget skipped (it is then read from the
    cache): the command for the built-in arm, the library call for any other."""
    from ..model.robots.planar import PlanarRR

    if isinstance(robot, PlanarRR):
        return (f"strongarm bangbang --objective effort --max-duration {horizon:g} "
                "computes the bound for the next run")
    return (f"strongarm.baselines.cache.effort_bound(robot, task, limits, {horizon:g}) "
            "computes it for the next run")


def seeds_for(problem: TrajectoryProblem, solve_seeded: Callable[[TrajectoryProblem], object],
              context: tuple = (), transcription: bool | None = None, jobs: int = 1,
              progress: bool = False, budget: Budget | None = None
              ) -> tuple[list[Seed], dict]:
    """The seeds of ``problem`` (see module docstring), and what was learnt on the way:
    ``effort_scale`` (the certified limit scale of the minimum-effort spline solution
    with as many splines, or None), ``bound_scale`` (the minimum-effort bound's scale,
    effort problems), ``time_optimal`` (T of the converged direct time-optimal
    solution, s, or None), ``skipped`` (what the budget did not afford, in words: the
    failure explanation says it).

    ``solve_seeded(p)`` solves a seed problem ``p`` with seeds only (no random starts)
    and returns its :class:`~strongarm.solve.TrajectoryResult`; results are memoised
    under ``p`` and ``context`` (the solver settings that change them). ``budget``
    (default: a full one) sets the transcriptions' guesses.
    """
    from ..baselines import cache

    budget = budget or Budget.full()
    robot, task, limits = problem.robot, problem.task, problem.limits
    seeds: list[Seed] = []
    info: dict = {"effort_scale": None, "time_optimal": None, "effort_horizon": None,
                  "bound_scale": None, "skipped": []}
    tx = use_transcription(problem, transcription)
    scene = cache.baseline_scene(robot, problem.options.scene)[0]
    if problem.effort:
        if tx:
            h = problem.options.max_duration
            _say(progress, f"minimum-effort torque histories of {task.name} within {h:g} s "
                           f"({budget.bound_guesses} guesses; cached after the first run)")
            data = (cache.effort_bound(robot, task, limits, h, budget.bound_guesses,
                                       jobs=jobs, scene=scene) if budget.computes_bound
                    else cache.cached_effort_bound(robot, task, limits, h, scene=scene))
            if data is None:
                info["skipped"].append(f"the seeds from the minimum-effort bound within "
                                       f"{h:g} s")
                data = {}
            if data.get("success"):
                info["bound_scale"] = float(data["limit_scale"])
            for c in data.get("candidates") or []:
                seeds.append(Seed("transcription", fit_knots(
                    problem, np.asarray(c["t"]), np.asarray(c["q"]), np.asarray(c["qd"]),
                    limit_scale=c["limit_scale"])))
    elif tx and min(problem.n_splines) >= TIME_OPTIMAL_FROM:
        more, extra = time_optimal_seeds(problem, jobs, progress, budget)
        seeds += more
        info |= extra
    elif tx:
        info["time_optimal_deferred"] = True  # planner: only if no other start is feasible
    if not problem.external_constraints and _has_waypoints(task):
        # lines or via points: random knots know nothing of them; this seed goes through
        # the lines' far ends and the vias (with a scene, every path start already does)
        seeds.append(Seed("path", waypoint_guess(problem)))
    ns = set(problem.n_splines)
    if len(ns) == 1 and problem.n_splines[0] >= REFINED_FROM:
        chain = refinement_chain(problem.n_splines[0])
        if len(chain) > 1:
            low = problem.variant(n_splines=chain[-2])
            prev = _memo(_key("seed", low, tx, context), lambda: solve_seeded(low))
            if prev.success:
                seeds.append(Seed("refined", embed(low, prev.x, problem), as_is=True))
    return seeds, info


def time_optimal_seeds(problem: TrajectoryProblem, jobs: int = 1, progress: bool = False,
                       budget: Budget | None = None) -> tuple[list[Seed], dict]:
    """The ``"time-optimal"`` seed: the knots fitted to the direct time-optimal solution
    of the same task and torque limits (cached on disk; ``budget`` sets its guesses).
    Returns the seeds and ``{time_optimal}`` (T of the converged direct solution, s, or
    None)."""
    from ..baselines import cache

    budget = budget or Budget.full()
    _say(progress, f"time-optimal trajectory of {problem.task.name} "
                   f"({budget.time_optimal_guesses} guesses; cached after the first run)")
    data = cache.time_optimal(problem.robot, problem.task, problem.limits,
                              guesses=budget.time_optimal_guesses, jobs=jobs,
                              refine=budget.refine,
                              scene=cache.baseline_scene(problem.robot,
                                                         problem.options.scene)[0])
    nodes = data.get("direct") or {}  # the direct solution's nodes, verified or not
    info = {"time_optimal": None}
    if nodes.get("t") and data.get("status") != 1:  # 1: no direct solve converged
        info["time_optimal"] = float(nodes["duration"])
    seeds = []
    if nodes.get("t") and nodes["duration"] <= problem.options.max_duration:
        seeds.append(Seed("time-optimal", fit_knots(
            problem, np.asarray(nodes["t"]), np.asarray(nodes["q"]), np.asarray(nodes["qd"]))))
    return seeds, info


def effort_seeds(problem: TrajectoryProblem,
                 solve_seeded: Callable[[TrajectoryProblem], object], context: tuple = (),
                 transcription: bool | None = None, budget: Budget | None = None
                 ) -> tuple[list[Seed], dict]:
    """The ``"effort"`` seed of a time (energy, weighted) problem: the minimum-effort
    spline solution with as many splines within min(max_duration, 5 s), a start at the
    given limits when its certified limit scale is at most 1. Computed only when the
    other seeds gave nothing feasible (it costs a chain of effort solves), and not when
    the cached minimum-effort bound already needs more than the limits, or the
    ``budget`` cannot afford the bound it starts from. Returns the seeds and
    ``{effort_scale, effort_horizon, bound_scale, skipped}``."""
    from ..baselines import cache

    budget = budget or Budget.full()
    tx = use_transcription(problem, transcription)
    horizon = min(DEFAULT_HORIZON, problem.options.max_duration)
    if tx:  # the cheap answers first: a cached bound, or none affordable
        pb = problem
        bound = cache.cached_effort_bound(pb.robot, pb.task, pb.limits, horizon,
                                          scene=cache.baseline_scene(pb.robot,
                                                                     pb.options.scene)[0])
        if bound is not None and bound.get("success") and bound["limit_scale"] > 1.0:
            # no torque history found does the task within the limits: no spline will
            return [], {"effort_horizon": horizon, "effort_scale": None,
                        "bound_scale": float(bound["limit_scale"]), "skipped": []}
        if bound is None and not budget.computes_bound:
            return [], {"effort_horizon": horizon, "effort_scale": None, "bound_scale": None,
                        "skipped": [f"the minimum-effort seed (within {horizon:g} s)"]}
    ep = problem.variant(objective="effort", max_duration=horizon)
    eff = _memo(_key("seed", ep, tx, context), lambda: solve_seeded(ep))
    info = {"effort_horizon": horizon, "effort_scale": None,
            "bound_scale": (eff.get("seed_info") or {}).get("bound_scale"), "skipped": []}
    seeds = []
    if eff.success:
        info["effort_scale"] = ep.limit_scale_of(eff.x)
        info["effort_x"] = problem.with_x_of(ep, eff.x)  # the level walk may start there
        if ep.limit_scale_of(eff.x) <= 1.0:
            seeds.append(Seed("effort", problem.with_x_of(ep, eff.x), as_is=True))
    return seeds, info


def _has_waypoints(task) -> bool:
    return task.retreat is not None or task.approach is not None or bool(task.via)


def task_waypoints(problem: TrajectoryProblem) -> list[np.ndarray]:
    """The postures a task's motion goes through in order: the start, where its retreat
    ends, its via postures, where its approach begins, the end (the lines' far ends by
    inverse kinematics from the task's own postures: :func:`line_postures`)."""
    return [q for q, _ in labelled_waypoints(problem)]


def labelled_waypoints(problem: TrajectoryProblem) -> list[tuple[np.ndarray, str]]:
    """:func:`task_waypoints` with what each one is, for messages."""
    from ..model.posetask import line_postures

    task = problem.task
    up, down = line_postures(problem.robot, task, problem.limits) if (
        task.retreat is not None or task.approach is not None) else (None, None)
    return [(task.start_position, "the start posture"),
            *([(up, "the posture where the retreat ends")] if up is not None else []),
            *((v.position, f"via {i + 1}'s posture") for i, v in enumerate(task.via)),
            *([(down, "the posture where the approach begins")] if down is not None else []),
            (task.end_position, "the goal posture")]


def waypoint_guess(problem: TrajectoryProblem) -> np.ndarray:
    """Knots fitted to the straight joint-space legs through :func:`task_waypoints`,
    timed under the velocity and acceleration limits (TOPP-RA,
    :func:`strongarm.paths.timing.time_path`): a start near a task's lines and vias."""
    from ..paths.timing import time_joint_path

    W = np.vstack(task_waypoints(problem))
    timed = time_joint_path(problem.robot, W, problem.limits, torque=False)
    T = min(timed.duration, problem.options.max_duration)
    return fit_knots(problem, timed.t, timed.q, timed.qd, duration=T)


VIA_DRAWS = 200  # random postures tried for a start's via posture
VIA_PADDING = 0.02  # m beyond the margin that a via posture keeps


def _via_posture(problem: TrajectoryProblem, rng: np.random.Generator) -> np.ndarray | None:
    """A random posture clear of the scene by the margin plus :data:`VIA_PADDING` (the
    exact geometry), uniform in the joint box clipped to [-pi, pi] rad as the paper's
    random knots are; None if :data:`VIA_DRAWS` draws find none."""
    lim = problem.limits
    lo = np.maximum(lim.position_lower, -np.pi)  # paper §3.2.3: knots in [-pi, pi] rad
    hi = np.minimum(lim.position_upper, np.pi)
    rows = problem.external_constraints[0]
    Q = rng.uniform(lo, hi, size=(VIA_DRAWS, problem.robot.dof))
    for i in range(0, VIA_DRAWS, 20):  # in batches: the first clear one wins
        d = rows.distances(Q[i:i + 20]).min(axis=1)
        ok = np.flatnonzero(d >= rows.geometry.margin + VIA_PADDING)
        if ok.size:
            return Q[i + ok[0]]
    return None


def path_guess(problem: TrajectoryProblem, seed: int, index: int,
               time_limit: float = PATH_TIME_LIMIT) -> tuple[np.ndarray, str]:
    """Start ``index`` of a problem in a scene: the knots fitted to a collision-free path.

    Start 0 takes the shortest way the planner finds from the start to the goal; every
    other start goes through a *via posture* of its own, drawn at random (from ``(seed,
    index)``) among the postures clear of the scene -- the paper's random guesses, made
    collision-free, so that the starts explore different ways round the clutter and the
    swings (folding the arm, going over or under) that torque limits may need. Each leg
    is planned on the exact geometry (:func:`strongarm.paths.path.plan_path`), the
    path is timed along its waypoints under the velocity and acceleration limits
    (:func:`~strongarm.paths.timing.time_path`; the torque limits are the NLP's) and
    fitted with the problem's splines (:func:`fit_knots`). The path itself is never the
    plan.

    Parameters
    ----------
    problem : TrajectoryProblem
        A problem with a scene measured on the exact geometry (a URDF arm).
    seed, index : int
        The run's seed and the start's index.
    time_limit : float
        Seconds the planner may search (shared by the legs).

    Returns
    -------
    ndarray, str
        The decision vector, and what was done (for the start's status).

    Raises
    ------
    strongarm.paths.types.PathNotFound
        When no collision-free path was found in ``time_limit`` s.
    """
    from ..paths.timing import time_joint_path

    W, how, spent = start_path(problem, seed, index, time_limit)
    # timed along the spline through the waypoints as it is: the fit with the problem's
    # few splines departs from it more than any polyline-following would correct, and the
    # NLP's clearance rows take the motion out of whatever it then touches
    timed = time_joint_path(problem.robot, W, problem.limits, torque=False)
    T = min(timed.duration, problem.options.max_duration)
    x0 = fit_knots(problem, timed.t, timed.q, timed.qd, duration=T)
    return x0, (f"from a collision-free path ({how}, {spent:.2f} s; timed "
                f"T = {timed.duration:.3g} s)")


def start_path(problem: TrajectoryProblem, seed: int, index: int,
               time_limit: float = PATH_TIME_LIMIT, hold: float | None = None,
               planner: str = "RRT-Connect") -> tuple[np.ndarray, str, float]:
    """The collision-free path of start ``index`` (see :func:`path_guess`): its waypoints
    (K, dof), what it is (for the output) and the planner's wall time (s). ``hold``: its
    postures held at rest within that share of the torque limits; ``planner``: OMPL's
    (:func:`~strongarm.paths.path.plan_path`).

    Raises
    ------
    strongarm.paths.types.PathNotFound
        When no collision-free path was found in ``time_limit`` s.
    """
    from ..paths.path import plan_joint_path

    scene = problem.options.scene
    rng = np.random.default_rng([int(seed), int(index) & 0xFFFFFFFF])
    via = _via_posture(problem, rng) if index > 0 else None
    named = labelled_waypoints(problem)  # start, the lines' far ends and the vias, end
    if via is not None:
        named.insert(len(named) // 2, (via, "a random via posture"))
    ends = [q for q, _ in named]
    waypoints, spent, direct = [], 0.0, True
    for k, (a, b) in enumerate(zip(ends[:-1], ends[1:], strict=True)):
        try:
            path = plan_joint_path(problem.robot, scene, a, b, problem.limits,
                             time_limit=time_limit / (len(ends) - 1),
                             seed=int(rng.integers(0, 2**31 - 1)), hold=hold, planner=planner)
        except InputError as err:  # name the posture the leg really starts or ends at
            msg = str(err)
            for word, label in (("the start posture", named[k][1]),
                                ("the goal posture", named[k + 1][1])):
                if msg.startswith(word) and label != word:
                    line = next((w for w in ("retreat", "approach") if w in label), None)
                    if line is not None:
                        msg = msg.replace("move the posture", f"shorten or turn the {line}")
                    raise InputError(label + msg[len(word):]) from None
            raise
        waypoints.append(path.waypoints if not waypoints else path.waypoints[1:])
        spent += path.total_s
        direct &= path.direct
    W = np.vstack(waypoints)
    how = ("straight line" if direct else f"{len(W)} waypoints") + \
        (" through a random via posture" if via is not None else "")
    return W, how, spent
