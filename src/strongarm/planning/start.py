"""One start: optional continuation, the NLP solve, and refinement between the points.

:func:`optimise_start` runs one start: optional continuation over looser torque limits,
the solve, then *refinement* -- the trajectory is checked between the N points and,
where it breaks a limit, those times become extra constraint points and the NLP is
solved again (warm-started). :func:`evaluate_as_is` takes a known trajectory without
optimising it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from .._deadline import expired
from ..certify.verification import Tolerances, check_limits
from ..nlp.problem import TrajectoryProblem
from ..nlp.solvers import NLPSolver


@dataclass
class StartOutcome:
    """What one start of a multi-start run did (JSON-ready through ``to_dict``)."""

    index: int
    converged: bool
    feasible: bool
    duration: float
    objective: float
    iterations: int
    wall_time_s: float
    status: str
    max_violation: float
    refinements: int
    x: list[float] = field(repr=False, default_factory=list)
    x0: list[float] = field(repr=False, default_factory=list)
    family: str = "random"  # where the initial guess came from (strongarm.planning.seeds.FAMILIES)

    def to_dict(self, with_vectors: bool = False) -> dict:
        d = asdict(self)
        if not with_vectors:
            d.pop("x")
            d.pop("x0")
        return d


def optimise_start(problem: TrajectoryProblem, solver: NLPSolver, x0: np.ndarray,
                   index: int = 0, tolerances: Tolerances | None = None,
                   continuation: Sequence[float] = (), max_refinements: int = 8,
                   torque_scale: float = 1.0, say=None) -> StartOutcome:
    """Solve from one initial guess, then refine until limits hold between samples.

    Parameters
    ----------
    problem : TrajectoryProblem
        The spline NLP.
    solver : NLPSolver
        The NLP solver (with its options).
    x0 : ndarray
        Initial decision vector (knots, T and, for the effort objective, the scale).
    index : int
        Start index, recorded in the outcome (negative for seeds).
    tolerances : Tolerances, optional
        Verification tolerances (default :class:`Tolerances`).
    continuation : sequence of float
        Factors > 1 on the torque limits to solve first, in order, each warm-started
        from the last (e.g. ``(2.0, 1.5, 1.2)``); empty for the paper's plain protocol.
    max_refinements : int
        Rounds of "add the violating times as constraint points and re-solve".
    torque_scale : float
        Factor on the torque limits of the final solve (1: the problem's limits).
    say : callable, optional
        Receives where the start is (checking between the points, each refinement round).
    """
    tol = tolerances or Tolerances()
    t0 = time.perf_counter()
    x0 = np.asarray(x0, dtype=float)
    x = x0
    iters = 0
    stage_note = ""
    lam = None  # multipliers of the last stage, for solvers that warm-start on them
    if problem.effort or problem.payload:
        continuation = ()  # looser limits only rescale the limit scale s being minimised
    for factor in continuation:
        raw = solver(x, problem.parameters((), factor * torque_scale), None, lam)
        iters += raw.iterations
        if not raw.converged:
            stage_note = f" (continuation stopped at x{factor:g}: {raw.status})"
            lam = None
            break
        x = raw.x
        lam = raw.lam_g if solver.warm_starts_duals else None
    slots: list[float] = []
    refinements = 0
    margin = 0.0  # extra relative tightening of the torque limits, when points are not enough
    raw = solver(x, problem.parameters(slots, torque_scale), None, lam)
    iters += raw.iterations
    if not raw.converged and continuation and x is not x0:
        # The looser limits led to a basin without a feasible point: fall back to the
        # plain protocol from the original guess, so continuation never loses a start.
        raw = solver(np.asarray(x0, dtype=float), problem.parameters(slots, torque_scale))
        iters += raw.iterations
        stage_note += "; fell back to the original guess"
    viol = float("nan")
    while raw.converged:
        if expired():  # the request's time limit: what is converged is kept and checked
            break
        if say is not None:
            say(f"start {index}: NLP converged (T = {problem.duration_of(raw.x):.4g} s); "
                f"checking between the points, refinement round {refinements}")
        check = check_limits(problem, raw.x, tol, torque_scale, quick=True)
        viol = check.max_violation
        if viol <= tol.limit_rel or refinements >= max_refinements:
            break
        room = problem.options.refine_slots - len(slots)
        # A point at a violating maximum alone just pushes the maximum aside by up to half
        # the gap to the next point (so the excess falls only ~4x per round); flanking
        # points at a quarter of the sample spacing shrink that gap 4x (excess ~16x).
        h = 0.25 / (problem.options.n_points - 1)
        new = []
        for s0 in check.worst_s:
            for s in (s0, s0 - h, s0 + h):
                if 0.0 <= s <= 1.0 and all(abs(s - o) > 1e-7 for o in slots + new):
                    new.append(s)
        new = new[:max(room, 0)]
        slots.extend(new)
        # Each round moves the maxima a little; from the second round (or with no room left)
        # also shrink the limits by 1.5 x what is still violated -- a relative excess: a
        # mesh clearance dip (in cm) is left to the points added where it is
        if not new or refinements >= 1:
            margin += 1.5 * (max([v for k, v in check.by_kind.items() if k != "clearance"]
                                 + [0.0]) if problem.external_constraints else viol)
        if margin >= 0.5:
            break
        refinements += 1
        raw = solver(raw.x, problem.parameters(slots, torque_scale, 1.0 - margin),
                     raw.lam_x, raw.lam_g if solver.warm_starts_duals else None)
        iters += raw.iterations
    if not raw.converged:
        viol = float("nan")
    feasible = bool(raw.converged and viol <= tol.limit_rel)
    obj = problem.objective(raw.x) if raw.converged else float("nan")
    return StartOutcome(index, raw.converged, feasible, problem.duration_of(raw.x), obj, iters,
                        time.perf_counter() - t0, raw.status + stage_note, float(viol),
                        refinements,
                        raw.x.tolist(), list(map(float, x0)))


def evaluate_as_is(problem: TrajectoryProblem, x: np.ndarray, index: int, family: str,
                   tolerances: Tolerances | None = None,
                   torque_scale: float = 1.0) -> StartOutcome:
    """A start taken as it is, without optimisation: feasible if every limit holds
    between the samples (used for exact embeddings of known feasible solutions)."""
    tol = tolerances or Tolerances()
    t0 = time.perf_counter()
    x = np.asarray(x, dtype=float)
    viol = check_limits(problem, x, tol, torque_scale).max_violation
    return StartOutcome(index, True, bool(viol <= tol.limit_rel), problem.duration_of(x),
                        problem.objective(x), 0, time.perf_counter() - t0, "taken as given",
                        float(viol), 0, x.tolist(), x.tolist(), family)
