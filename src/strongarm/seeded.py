"""The seeds of ``solve(init="seeded")``: starts that know the dynamics, beside random ones.

For a problem on n splines the seeded initialisation tries, before the random starts
(the paper's protocol, §3.2.3):

* ``"time-optimal"`` (time, energy and weighted objectives): the knots fitted to the
  time-optimal trajectory of the same task and torque limits (direct multiple shooting,
  :mod:`strongarm.timeoptimal`, cached on disk);
* ``"effort"`` (same objectives, only when the other seeds give nothing feasible): the
  minimum-effort spline trajectory of the same problem within
  :data:`~strongarm.effortbound.DEFAULT_HORIZON` s -- when its certified limit scale is
  at most 1 it is a feasible start at the given limits (:func:`effort_seeds`);
* ``"transcription"`` (effort objective): the knots fitted to the best distinct
  minimum-effort torque histories (:mod:`strongarm.effortbound`, cached on disk);
* ``"refined"``: the seeded solution on n/p splines (p the smallest prime factor of n),
  embedded exactly on n splines (:func:`strongarm.seeding.embed`), both as a start and
  as it is, so n splines never end worse than n/p.

Direct transcription is only used for arms of up to :data:`TRANSCRIPTION_MAX_DOF`
joints by default (its cost grows steeply with the joint count); the refined seeds
always are. Seed problems solved here are kept in memory for the process, so a run
over many levels or spline counts solves each once.
"""

from __future__ import annotations

import hashlib
import pickle
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .effortbound import DEFAULT_HORIZON
from .problem import TrajectoryProblem
from .progress import reporter
from .seeding import embed, fit_knots, refinement_chain

FAMILIES = ("time-optimal", "effort", "transcription", "refined", "random")
TRANSCRIPTION_MAX_DOF = 3
# the embedded solution on fewer splines is a seed from this many splines on: below, its
# extra problem (built, compiled, solved) costs more than it finds on the paper's tasks,
# whose few-spline optima the time-optimal seed and the random starts already reach
REFINED_FROM = 8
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


def seeds_for(problem: TrajectoryProblem, solve_seeded: Callable[[TrajectoryProblem], object],
              context: tuple = (), transcription: bool | None = None, jobs: int = 1,
              progress: bool = False) -> tuple[list[Seed], dict]:
    """The seeds of ``problem`` (see module docstring), and what was learnt on the way:
    ``effort_scale`` (the certified limit scale of the minimum-effort spline solution
    with as many splines, or None), ``bound_scale`` (the minimum-effort bound's scale,
    effort problems), ``time_optimal`` (T of the direct time-optimal solution, s, or
    None). The time-optimal trajectory is not computed when the bound already shows the
    task out of reach within ``max_duration``.

    ``solve_seeded(p)`` solves a seed problem ``p`` with seeds only (no random starts)
    and returns its :class:`~strongarm.solve.TrajectoryResult`; results are memoised
    under ``p`` and ``context`` (the solver settings that change them).
    """
    from . import baselines as cache

    robot, task, limits = problem.robot, problem.task, problem.limits
    seeds: list[Seed] = []
    info: dict = {"effort_scale": None, "time_optimal": None, "effort_horizon": None,
                  "bound_scale": None}
    tx = use_transcription(problem, transcription)
    if problem.effort:
        if tx:
            _say(progress, f"minimum-effort torque histories of {task.name} within "
                           f"{problem.options.max_duration:g} s (cached after the first run)")
            data = cache.effort_bound(robot, task, limits, problem.options.max_duration,
                                      jobs=jobs)
            if data.get("success"):
                info["bound_scale"] = float(data["limit_scale"])
            for c in data.get("candidates") or []:
                seeds.append(Seed("transcription", fit_knots(
                    problem, np.asarray(c["t"]), np.asarray(c["q"]), np.asarray(c["qd"]),
                    limit_scale=c["limit_scale"])))
    elif tx:
        _say(progress, f"time-optimal trajectory of {task.name} (cached after the first run)")
        data = cache.time_optimal(robot, task, limits, jobs=jobs)
        nodes = data.get("direct") or {}  # the direct solution's nodes, verified or not
        if nodes.get("t"):
            info["time_optimal"] = float(nodes["duration"])
        if nodes.get("t") and nodes["duration"] <= problem.options.max_duration:
            seeds.append(Seed("time-optimal", fit_knots(
                problem, np.asarray(nodes["t"]), np.asarray(nodes["q"]),
                np.asarray(nodes["qd"]))))
    ns = set(problem.n_splines)
    if len(ns) == 1 and problem.n_splines[0] >= REFINED_FROM:
        chain = refinement_chain(problem.n_splines[0])
        if len(chain) > 1:
            low = problem.variant(n_splines=chain[-2])
            prev = _memo(_key("seed", low, tx, context), lambda: solve_seeded(low))
            if prev.success:
                seeds.append(Seed("refined", embed(low, prev.x, problem), as_is=True))
    return seeds, info


def effort_seeds(problem: TrajectoryProblem,
                 solve_seeded: Callable[[TrajectoryProblem], object], context: tuple = (),
                 transcription: bool | None = None) -> tuple[list[Seed], dict]:
    """The ``"effort"`` seed of a time (energy, weighted) problem: the minimum-effort
    spline solution with as many splines within min(max_duration, 5 s), a start at the
    given limits when its certified limit scale is at most 1. Computed only when the
    other seeds gave nothing feasible (it costs a chain of effort solves). Returns the
    seeds and ``{effort_scale, effort_horizon, bound_scale}``."""
    tx = use_transcription(problem, transcription)
    horizon = min(DEFAULT_HORIZON, problem.options.max_duration)
    ep = problem.variant(objective="effort", max_duration=horizon)
    eff = _memo(_key("seed", ep, tx, context), lambda: solve_seeded(ep))
    info = {"effort_horizon": horizon, "effort_scale": None,
            "bound_scale": (eff.get("seed_info") or {}).get("bound_scale")}
    seeds = []
    if eff.success:
        info["effort_scale"] = ep.limit_scale_of(eff.x)
        if ep.limit_scale_of(eff.x) <= 1.0:
            seeds.append(Seed("effort", problem.with_x_of(ep, eff.x), as_is=True))
    return seeds, info
