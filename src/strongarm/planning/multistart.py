"""Many starts in parallel: local worker processes or a Dask cluster.

The unit of work is one start ``(StartSpec, index)``. A worker builds the problem and
its solver once per distinct spec and keeps them, so a batch of starts pays the solver
construction once per process. Start ``i`` draws its guess from
``numpy.random.default_rng([seed, i])``: results are the same whatever the number of
workers or the order they finish in.
"""

from __future__ import annotations

import hashlib
import pickle
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass, field

import numpy as np

from .. import _deadline
from .._deadline import Deadline
from .._pool import pool_size, process_pool, usable_cores
from ..certify.verification import Tolerances
from ..nlp.problem import TrajectoryProblem
from ..nlp.solvers import NLPSolver, SolverOptions
from ..progress import progress_bar
from .start import StartOutcome, evaluate_as_is, optimise_start

INITS = ("seeded", "random", "continuation")
# how a start draws its guess: the paper's random knots (optionally with continuation), or
# a collision-free path (a URDF arm in a scene under "seeded": strongarm.planning.seeds)
START_KINDS = ("random", "continuation", "path")
CONTINUATION_FACTORS = (2.0, 1.5, 1.2)
KNOT_RANGE = np.pi  # paper §3.2.3: knots uniform in [-pi, pi] rad
PROGRESS_EVERY = 5.0  # s between a start's progress lines
INITIAL_DURATION = 1.0  # s


@dataclass
class StartSpec:
    """Everything a worker needs to run starts of one problem."""

    problem: TrajectoryProblem
    solver: SolverOptions = field(default_factory=SolverOptions)
    tolerances: Tolerances = field(default_factory=Tolerances)
    init: str = "random"
    seed: int = 0
    torque_scale: float = 1.0
    deadline: Deadline | None = None  # the request's: starts stop there (None: no limit)
    progress: bool = False  # each start says its phase on stderr (every few seconds)

    def __post_init__(self):
        if self.init not in START_KINDS:  # "seeded" runs its starts as one of these
            raise ValueError(f"init must be one of {START_KINDS}, got {self.init!r}")

    def key(self) -> str:
        """Identity of the problem + solver (what a worker caches on)."""
        blob = pickle.dumps((self.problem, self.solver))  # not the deadline: same solver
        return hashlib.sha1(blob).hexdigest()


def initial_guess(problem: TrajectoryProblem, seed: int, index: int) -> np.ndarray:
    """The paper's random guess for start ``index`` of run ``seed``."""
    rng = np.random.default_rng([int(seed), int(index)])
    return problem.random_guess(rng, KNOT_RANGE, INITIAL_DURATION)


_CACHE: dict[str, tuple[TrajectoryProblem, NLPSolver]] = {}


def _built(spec: StartSpec) -> tuple[TrajectoryProblem, NLPSolver]:
    key = spec.key()
    if key not in _CACHE:
        if len(_CACHE) > 16:
            _CACHE.clear()
        _CACHE[key] = (spec.problem, NLPSolver(spec.problem, spec.solver))
    return _CACHE[key]


def run_one(spec: StartSpec, index: int, x0: np.ndarray | None = None,
            as_is: bool = False) -> StartOutcome:
    """Run start ``index`` of ``spec`` (in whatever process this is).

    ``as_is``: when the optimised start is not feasible, the guess ``x0`` itself is
    returned if it satisfies every limit (a known feasible seed is never lost).
    """
    with _deadline.until(spec.deadline):
        return _run_one(spec, index, x0, as_is)


def _run_one(spec: StartSpec, index: int, x0: np.ndarray | None, as_is: bool) -> StartOutcome:
    problem, solver = _built(spec)
    note = ""
    if x0 is None and spec.init == "path":
        from ..paths.types import PathNotFound
        from .seeds import path_guess

        t0 = time.perf_counter()
        try:
            x0, note = path_guess(problem, spec.seed, index)
        except PathNotFound as exc:
            nan = float("nan")
            return StartOutcome(index, False, False, nan, nan, 0, time.perf_counter() - t0,
                                f"no collision-free path: {exc}", nan, 0, family="path")
    elif x0 is None:
        x0 = initial_guess(problem, spec.seed, index)
    cont = CONTINUATION_FACTORS if spec.init == "continuation" else ()
    say = None
    if spec.progress:
        from ..progress import every, reporter

        say = every(PROGRESS_EVERY, reporter(True))
        if note:
            reporter(True)(f"start {index}: {note}; the NLP next")
        solver.monitor(lambda it, viol, f: say(f"start {index}: NLP iteration {it}, worst "
                                               f"violation {viol:.3g}, objective {f:.5g}"))
    try:
        out = optimise_start(problem, solver, x0, index, spec.tolerances, continuation=cont,
                             torque_scale=spec.torque_scale, say=say)
    finally:
        solver.monitor(None)
    if note:
        out.family, out.status = "path", f"{out.status} ({note})"
    if as_is and not out.feasible:
        kept = evaluate_as_is(problem, x0, index, out.family, spec.tolerances,
                              spec.torque_scale)
        if kept.feasible:
            kept.wall_time_s += out.wall_time_s
            kept.status = f"taken as given ({out.status})"
            return kept
    return out


def _run_batch(spec_bytes: bytes, indices: Sequence[int]) -> list[StartOutcome]:
    spec = pickle.loads(spec_bytes)
    return [run_one(spec, i) for i in indices]


def default_jobs() -> int:
    """Worker processes to use by default: the cores this process may run on."""
    return usable_cores()


def run_starts(spec: StartSpec, indices: Iterable[int], jobs: int = 1, progress: bool = False,
               guesses: Sequence[np.ndarray] = (),
               on_result: Callable[[StartOutcome], None] | None = None) -> list[StartOutcome]:
    """Run starts locally, in ``jobs`` processes; returns outcomes sorted by index.

    Explicit ``guesses`` run first in this process, with indices -1, -2, ...
    """
    indices = list(indices)
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    total = len(indices) + len(guesses)
    label = f"{spec.problem.task.name}: starts"
    if jobs == 1 or len(indices) <= 1:
        with progress_bar(total, label, progress) as bar:
            return _run_here(spec, indices, guesses, on_result, bar)
    blob = pickle.dumps(spec)
    # Small batches keep workers busy to the end and the progress bar moving.
    size = max(1, min(8, len(indices) // (4 * jobs) or 1))
    batches = [indices[i:i + size] for i in range(0, len(indices), size)]
    # the workers start at the first submit, before the bar's thread runs (_pool: a
    # process without other threads may fork)
    with process_pool(pool_size(jobs, len(batches)), work=spec) as pool:
        futures = [pool.submit(_run_batch, blob, b) for b in batches]
        with progress_bar(total, label, progress) as bar:
            out = _run_here(spec, [], guesses, None, bar)
            for fut in as_completed(futures):
                for o in fut.result():
                    out.append(o)
                    if on_result:
                        on_result(o)
                    bar.advance(o.feasible)
    return sorted(out, key=lambda o: o.index)


def _run_here(spec: StartSpec, indices: Sequence[int], guesses: Sequence[np.ndarray],
              on_result, bar) -> list[StartOutcome]:
    """The explicit guesses (indices -1, -2, ...) and ``indices``, in this process."""
    out: list[StartOutcome] = []
    for k, g in enumerate(guesses):
        o = run_one(spec, -(k + 1), np.asarray(g, float))
        out.append(o)
        bar.advance(o.feasible)
    for i in indices:
        o = run_one(spec, i)
        out.append(o)
        if on_result:
            on_result(o)
        bar.advance(o.feasible)
    return sorted(out, key=lambda o: o.index)
