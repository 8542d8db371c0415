"""Level walks: a warm-started solve at a torque scale, and the homotopy of ``solve``.

A *step* (:func:`step`) is one start of a problem solved at a factor ``scale`` on its
torque limits, through the compiled problem's ``torque_scale`` parameter (no rebuild),
from a given decision vector: the previous level's solution. Its bookkeeping
(:class:`Step`: outcome, scale, iterations, wall time) is what both walks record.

* The seeded second analysis (:mod:`strongarm.analysis.second`) steps down the paper's
  fixed levels of Table 4, its steps (:func:`at_scale` specs, the previous level's
  solution as start -1) run as units on its workers.
* ``solve`` (:func:`walk_down`), when its direct starts found nothing feasible, walks
  from a level where a feasible smooth trajectory is at hand to the requested limits
  (scale 1), each step warm-started from the last solution, the step adapted: grown on
  success, halved on failure. It walks first from the time-optimal seed at x2 (x4, x8)
  -- no bound is needed for it, and it keeps the time-optimal motion's shape -- and only
  when that walk does not reach the request, from the certified points: the
  minimum-effort solution's limit scale and the lowest level the first walk certified
  (:func:`starting_points`), with what is left of one budget. The walk ends at the requested level
  (its solution is then a start of the request, verified there like any other), when
  the step falls below :data:`MIN_STEP`, when its solves (:func:`walk_solves`, in
  proportion to the random starts asked for) are spent, or at once when the
  minimum-effort bound shows the requested level out of reach.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ..certify.verification import verify_x
from .multistart import StartSpec, run_one
from .start import StartOutcome

WALK_SOLVES_PER_START = 2  # a warm-started step costs a fraction of a random start
FIRST_STEP = math.log(1.25)  # the first step down: scale / 1.25
GROW = 1.5  # factor on the (log) step after a success
MIN_STEP = math.log(1.005)  # below this the walk has stalled
FAMILY = "walk"  # seed_family of a start the walk produced


@dataclass
class Step:
    """One warm-started solve at a torque scale.

    Attributes
    ----------
    scale : float
        Factor on the problem's torque limits the solve was run at.
    outcome : StartOutcome
        What the solve did (``feasible``: every limit held at ``scale``).
    """

    scale: float
    outcome: StartOutcome

    @property
    def feasible(self) -> bool:
        """Whether the solution satisfies every limit at :attr:`scale`."""
        return bool(self.outcome.feasible)

    @property
    def iterations(self) -> int:
        """NLP iterations of the solve."""
        return int(self.outcome.iterations)

    @property
    def wall_time_s(self) -> float:
        """Wall time of the solve (s)."""
        return float(self.outcome.wall_time_s)

    def to_dict(self) -> dict:
        """JSON-ready summary (no vectors)."""
        return {"scale": float(self.scale), "feasible": self.feasible,
                "iterations": self.iterations, "wall_time_s": self.wall_time_s,
                "status": self.outcome.status}


def at_scale(spec: StartSpec, scale: float) -> StartSpec:
    """``spec`` solved at ``scale`` x its torque limits (same problem, same compiled
    solver: only the ``torque_scale`` parameter differs).

    Parameters
    ----------
    spec : StartSpec
    scale : float
        Factor (> 0) on the torque limits.

    Returns
    -------
    StartSpec
    """
    if not scale > 0:
        raise ValueError(f"torque scale must be > 0, got {scale}")
    return replace(spec, torque_scale=float(scale))


def step(spec: StartSpec, scale: float, x0, index: int = -1, as_is: bool = False,
         family: str | None = None) -> Step:
    """Solve start ``index`` of ``spec`` at ``scale`` x its torque limits from ``x0``.

    Parameters
    ----------
    spec : StartSpec
        The problem and solver (its own ``torque_scale`` is replaced by ``scale``).
    scale : float
        Factor (> 0) on the torque limits.
    x0 : array_like or None
        Initial guess (the previous level's solution); None: the random guess ``index``.
    index : int
        Start index recorded in the outcome.
    as_is : bool
        Keep ``x0`` itself when the solve loses it but it satisfies every limit.
    family : str, optional
        Family recorded in the outcome.

    Returns
    -------
    Step
    """
    x = None if x0 is None else np.asarray(x0, float)
    out = run_one(at_scale(spec, scale), index, x, as_is)
    if family is not None:
        out.family = family
    return Step(float(scale), out)


def walk_solves(starts: int) -> int:
    """The solves a request of ``starts`` random starts may spend on its walk.

    Parameters
    ----------
    starts : int
        Random starts asked for (>= 0).

    Returns
    -------
    int
    """
    return math.ceil(WALK_SOLVES_PER_START * int(starts))


def rule() -> str:
    """The walk's budget in words (for help texts and the README)."""
    return (f"when no start is feasible, a walk down the torque limits (from a level where "
            f"a feasible trajectory is at hand) may spend {WALK_SOLVES_PER_START:g} solves "
            f"per random start")


@dataclass
class LevelWalk:
    """What :func:`walk_down` did.

    Attributes
    ----------
    start : float
        The level (torque scale) the walk started from.
    target : float
        The level it walked to.
    steps : list of Step
        Every solve, in order.
    lowest : float or None
        The lowest level whose solution passed verification there (None: none did).
    reached : Step or None
        The feasible step at ``target``.
    stopped : str
        Why the walk ended: "reached", "stalled", "budget" or "bound".
    bound : float or None
        The minimum-effort bound's scale it was given.
    """

    start: float
    target: float
    steps: list[Step] = field(default_factory=list)
    lowest: float | None = None
    reached: Step | None = None
    stopped: str = "stalled"
    bound: float | None = None
    wall_time_s: float = 0.0
    lowest_x: list[float] | None = None  # the decision vector certified at ``lowest``

    def message(self) -> str:
        """The walk in words: what it certified, and why it ended."""
        n = len(self.steps)
        if self.reached is not None:
            return (f"level walk from {self.start:.3g} x the torque limits reached the "
                    f"requested limits in {n} solves")
        got = ("nothing was certified on the way" if self.lowest is None
               else f"certified at {self.lowest:.3g} x the limits")
        why = {"stalled": f"the walk stalled after {n} solves",
               "budget": f"its {n} solves are spent (more random starts buy more)",
               "bound": (f"the minimum-effort bound needs {self.bound:.3g} x the limits"
                         if self.bound is not None else "out of reach")}[self.stopped]
        return (f"level walk from {self.start:.3g} x: {got}; the requested "
                f"{self.target:.3g} x was not reached ({why})")

    def to_dict(self) -> dict:
        """The walk as JSON-ready data (levels, why it ended, every step; no vectors
        except the one certified at ``lowest``)."""
        return {"start": self.start, "target": self.target, "lowest": self.lowest,
                "reached": self.reached is not None, "stopped": self.stopped,
                "bound": self.bound, "wall_time_s": self.wall_time_s,
                "lowest_x": self.lowest_x, "steps": [s.to_dict() for s in self.steps]}


def walk_down(spec: StartSpec, x0, start: float, solves: int, target: float = 1.0,
              bound: float | None = None, tolerances=None,
              on_step: Callable[[Step], None] | None = None) -> LevelWalk:
    """Walk from ``x0`` (feasible at ``start`` x the torque limits) down to ``target``.

    Each step solves at a lower scale from the last feasible solution; the (log) step
    grows by :data:`GROW` after a success and halves after a failure, never past
    ``target``.

    Parameters
    ----------
    spec : StartSpec
        The problem (at its own limits) and solver.
    x0 : array_like
        A decision vector feasible at ``start`` (taken as it is there if its own solve
        there loses it).
    start : float
        Its level (torque scale >= ``target``).
    solves : int
        Solves the walk may spend (the first, at ``start``, included).
    target : float
        The level to reach (1: the problem's limits).
    bound : float, optional
        The minimum-effort bound's scale: above ``target``, the walk does not start.
    tolerances : Tolerances, optional
        For the verification of the lowest level on failure.
    on_step : callable, optional
        Called with every :class:`Step`.

    Returns
    -------
    LevelWalk
    """
    t0 = time.perf_counter()
    walk = LevelWalk(float(start), float(target), bound=bound)
    start = max(float(start), float(target))

    def run(scale: float, x, as_is: bool = False) -> Step:
        s = step(spec, scale, x, -(len(walk.steps) + 1), as_is, FAMILY)
        walk.steps.append(s)
        if on_step:
            on_step(s)
        return s

    if bound is not None and bound > target * (1 + 1e-9):
        walk.stopped = "bound"
        return walk
    if solves < 1:
        walk.stopped = "budget"
        return walk
    first = run(start, x0, as_is=True)
    if not first.feasible:
        walk.stopped = "stalled"
        walk.wall_time_s = time.perf_counter() - t0
        return walk
    good = [first]  # feasible steps, highest level first
    h = FIRST_STEP
    while good[-1].scale > target * (1 + 1e-12):
        if len(walk.steps) >= solves:
            walk.stopped = "budget"
            break
        if h < MIN_STEP:
            walk.stopped = "stalled"
            break
        cur = good[-1]
        h = min(h, math.log(cur.scale / target))  # never past the target
        trial = max(target, cur.scale * math.exp(-h))
        s = run(trial, cur.outcome.x)
        if s.feasible:
            good.append(s)
            h *= GROW
        else:
            h /= 2
    if good[-1].scale <= target * (1 + 1e-12):
        walk.reached, walk.stopped = good[-1], "reached"
        walk.lowest = good[-1].scale
    else:
        # the lowest level certified: fully verified at its scale (lowest first)
        for s in reversed(good):
            rep = verify_x(spec.problem, np.asarray(s.outcome.x), tolerances or spec.tolerances,
                           torque_scale=s.scale, open_loop=False)
            if rep.passed:
                walk.lowest, walk.lowest_x = s.scale, list(s.outcome.x)
                break
    walk.wall_time_s = time.perf_counter() - t0
    return walk


def starting_points(outcomes, info: dict) -> list[tuple[float, np.ndarray, str]]:
    """Where ``solve``'s walk may start: ``(scale, x, family)``, best first.

    The time-optimal seed (the initial guess of the request's time-optimal start in
    ``outcomes``) at each of :data:`LOOSE` x the limits: its walk keeps the time-optimal
    motion's shape, so the plan it reaches is close to the minimum time (T4 at 12 %/18 %
    of the static effort, 40 splines: 1.03 x the time-optimal T). Then the certified
    points, lowest level first (feasible there as they are): the minimum-effort solution
    at its limit scale, and the lowest level an earlier walk certified
    (``info["walk_scale"]``, ``info["walk_x"]``), which the next walk continues from.
    """
    out = []
    for o in outcomes or ():
        if o.family == "time-optimal" and o.x0 and o.status != "taken as given":
            out += [(scale, np.asarray(o.x0), "time-optimal") for scale in LOOSE]
            break
    certified = []
    if info.get("effort_x") is not None and (info.get("effort_scale") or 0) > 1.0:
        certified.append((float(info["effort_scale"]), np.asarray(info["effort_x"]), "effort"))
    if info.get("walk_x") is not None and (info.get("walk_scale") or 0) > 1.0:
        certified.append((float(info["walk_scale"]), np.asarray(info["walk_x"]), FAMILY))
    return out + sorted(certified, key=lambda p: p[0])


# the levels a seed not known to be feasible starts the walk from, tried in order until
# its solve there is feasible (each try is one of the walk's solves)
LOOSE = (2.0, 4.0, 8.0)


def walk_request(spec: StartSpec, outcomes, info: dict, budget, progress=False,
                 families: tuple[str, ...] | None = None, spent: int = 0,
                 before: LevelWalk | None = None) -> LevelWalk | None:
    """``solve``'s walk (see the module notes) for a request whose direct starts found
    nothing feasible: from the first starting point whose first solve is feasible, down
    to the requested limits, within :func:`walk_solves` of ``budget.starts``. None when
    the budget affords no walk or no starting point is at hand.

    ``families`` keeps only the starting points of those families; ``spent`` solves of
    the budget went to an earlier walk of the request, ``before`` (its record, merged
    into the one returned: every step, the lowest level either certified)."""
    from ..progress import reporter

    solves = walk_solves(budget.starts) if budget is not None else 0
    points = [p for p in starting_points(outcomes, info)
              if families is None or p[2] in families]
    if solves - spent < 1 or not points:
        return before
    say = reporter(progress)
    bound = info.get("bound_scale")
    walk = before
    for scale, x0, family in points:
        say(f"level walk from the {family} solution at {scale:.3g} x the torque limits "
            f"(at most {solves - spent} solves)")
        w = walk_down(spec, x0, scale, solves - spent, bound=bound)
        spent += len(w.steps)
        if walk is not None:  # one record of both walks: the steps, the lowest level
            w.steps = walk.steps + w.steps
            w.wall_time_s += walk.wall_time_s
            if walk.lowest is not None and (w.lowest is None or walk.lowest <= w.lowest):
                # the earlier walk certified the lower level: its level and start
                w.lowest, w.lowest_x, w.start = walk.lowest, walk.lowest_x, walk.start
        walk = w
        if w.stopped == "bound" or w.reached is not None or w.lowest is not None \
                or spent >= solves:
            break
    return walk
