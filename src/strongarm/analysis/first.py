"""First analysis (Gallant & Gosselin 2016, §3.2.4, Fig. 4).

For every task T1..T4 and every number of splines n = 2..10, 100 random starts (the
paper's protocol: knots uniform in [-pi, pi] rad, T0 = 1 s) at torque limits of 50 %
(joint 1) and 75 % (joint 2) of the static effort, N = 100 constraint points. Measured:
computation time, success rate, and mean / minimum T of the feasible starts relative to
the time-optimal (Bang-bang) T of the same task and limits.

Each optimisation is one row of ``DIR/analysis.sqlite`` (see :mod:`.store`); the CSV
``DIR/first.csv`` and the figure ``DIR/fig4.png`` are then drawn from the database
(:mod:`.figures`).
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ..model.limits import Limits
from ..model.robots import PlanarRR
from ..model.task import get_task
from ..nlp.options import ProblemOptions
from ..nlp.problem import TrajectoryProblem
from ..nlp.solvers import SolverOptions
from ..planning.multistart import StartSpec
from .protocol import (
    PAPER_BANGBANG_DURATIONS,
    PAPER_LIMITS_PCT,
    PAPER_SPLINES,
    PAPER_TASKS,
    RunSummary,
    check_common,
)
from .runner import Pool, Unit, UnitResult, run_units, units_for
from .store import Store, make_row

REFERENCES = ("computed", "paper")


@dataclass(frozen=True)
class FirstConfig:
    """Options of the first analysis (defaults: the paper's protocol).

    Attributes
    ----------
    tasks : tuple of str
    splines : tuple of int
        Numbers of cubic splines per joint (n).
    starts : int
        Random starts per task and n.
    limits_pct : (float, float)
        Torque limits of joints 1 and 2, % of the static effort.
    seed : int
        Start ``i`` uses ``numpy.random.default_rng([seed, i])``.
    n_points : int or None
        N, constraint points on [0, T] (None: 100 up to 10 splines, 10 per spline beyond).
    solver : {"sqp", "ipopt", "casadi-sqp"}
    init : {"seeded", "random", "continuation"}
        ``"random"``: the paper's protocol. ``"seeded"`` (default): the same random
        starts, after the seeded ones of :func:`strongarm.planning.planner.solve` (rows with
        negative start indices; their status names the seed family).
    reference : {"computed", "paper"}
        Time-optimal T from :func:`strongarm.baselines.timeoptimal.solve_time_optimal` (falling
        back to the paper's values at 50 %/75 % if it fails or is unavailable), or the
        paper's values only.
    """

    tasks: tuple[str, ...] = PAPER_TASKS
    splines: tuple[int, ...] = PAPER_SPLINES
    starts: int = 100
    limits_pct: tuple[float, float] = PAPER_LIMITS_PCT
    seed: int = 0
    n_points: int | None = None
    solver: str = "sqp"
    init: str = "seeded"
    reference: str = "computed"

    def __post_init__(self):
        tasks, splines = check_common(self.tasks, self.splines, self.starts, self.seed,
                                      self.n_points, self.solver, self.init)
        object.__setattr__(self, "tasks", tasks)
        object.__setattr__(self, "splines", splines)
        lim = tuple(float(v) for v in self.limits_pct)
        if len(lim) != 2 or not all(0 < v < 1e6 for v in lim):
            raise ValueError(f"--limits needs two percentages > 0 (joint 1, joint 2), got "
                             f"{list(self.limits_pct)}")
        object.__setattr__(self, "limits_pct", lim)
        if self.reference not in REFERENCES:
            raise ValueError(f"reference must be one of {', '.join(REFERENCES)}, got "
                             f"{self.reference!r}")
        if self.reference == "paper" and not self.paper_limits:
            raise ValueError("--reference paper: the paper's Bang-bang times hold only for "
                             "--limits 50% 75%")

    @property
    def paper_limits(self) -> bool:
        """Whether the limits are the paper's 50 % / 75 %."""
        return tuple(self.limits_pct) == PAPER_LIMITS_PCT


def time_optimal_reference(task_name: str, limits_pct: Sequence[float],
                           fallback: Mapping[str, float] | None = None,
                           jobs: int | None = None) -> tuple[float | None, str]:
    """Time-optimal T (s) of a task at ``limits_pct``, and where it came from.

    Uses the cached baseline of :func:`strongarm.baselines.cache.time_optimal` (computed by
    :func:`strongarm.baselines.timeoptimal.solve_time_optimal` when absent, its guesses
    in ``jobs`` processes: default the cores this process may use); if the solve does
    not succeed, ``fallback[task]`` is used when the limits are the paper's (default: the
    paper's values).
    """
    fallback = PAPER_BANGBANG_DURATIONS if fallback is None else fallback
    paper = tuple(float(v) for v in limits_pct) == PAPER_LIMITS_PCT
    # The same baseline as `strongarm bangbang` (64 guesses), shared through its cache.
    from ..baselines.cache import time_optimal

    robot = PlanarRR()
    try:
        data = time_optimal(robot, get_task(task_name),
                            Limits.percent_of_static(robot, limits_pct), jobs=jobs)
    except Exception as err:  # noqa: BLE001 - fall back to the paper's figures below
        why = f"time-optimal solve raised {type(err).__name__}"
    else:
        if data.get("success"):
            return float(data["duration"]), "strongarm.baselines.timeoptimal"
        why = "time-optimal solve failed"
    if paper and task_name in fallback:
        return float(fallback[task_name]), f"paper §3.3 ({why})"
    return None, why


def reference_durations(store: Store, config: FirstConfig, pool: Pool,
                        given: Mapping[str, float] | None = None) -> list:
    """Make sure ``store`` has a reference T for every task; returns pending futures.

    ``given`` (task -> s) overrides everything; otherwise ``config.reference`` decides.
    Computations are submitted to ``pool``; call :func:`collect_references` after.
    """
    have = store.references()
    l1, l2 = config.limits_pct
    # one task per worker, each solving its guesses itself: a pool of its own in every
    # worker would put two processes on each core, each importing the package first
    # (the guesses' answers do not depend on the processes they run in)
    inner = None if pool.kind == "inline" else 1
    todo = []
    for t in config.tasks:
        if given is not None and t in given:
            store.set_reference(t, config.limits_pct, float(given[t]), "given")
        elif (t, l1, l2) in have:
            continue
        elif config.reference == "paper":
            store.set_reference(t, config.limits_pct, PAPER_BANGBANG_DURATIONS[t],
                                "paper §3.3")
        else:
            todo.append((t, pool.submit_call(time_optimal_reference, t,
                                             list(config.limits_pct), None, inner)))
    return todo


def collect_references(store: Store, config: FirstConfig, todo: list) -> None:
    """Store the results of :func:`reference_durations`' computations."""
    for t, fut in todo:
        duration, source = fut.result()
        if duration is not None:
            store.set_reference(t, config.limits_pct, duration, source)


def _check_existing_limits(store: Store, config: FirstConfig) -> None:
    cur = store.conn.execute("SELECT DISTINCT limit1_pct, limit2_pct FROM runs WHERE "
                             "analysis = 'first'")
    other = [tuple(r) for r in cur if tuple(r) != tuple(config.limits_pct)]
    if other:
        a, b = other[0]
        raise ValueError(f"--limits: {store.directory} already holds first-analysis rows "
                         f"at {a:g}% {b:g}%; use another --out for other limits")
    # claimed atomically, so that a concurrent run with other limits is refused too
    mine = [float(v) for v in config.limits_pct]
    held = store.claim_setting("first.limits_pct", mine)
    if [float(v) for v in held] != mine:
        raise ValueError(f"--limits: {store.directory} holds (or is running) a first analysis "
                         f"at {held[0]:g}% {held[1]:g}%; use another --out for other limits")


def _seed_transcriptions(config: FirstConfig, pool: Pool) -> None:
    """Compute (or find cached) the time-optimal transcription every seed unit reads
    (its 64 guesses, the reference's: the seeds of 8 splines and more start from it).

    The minimum-effort bounds are not computed here: a seed unit computes its task's
    only if one of its starts needs it (:func:`seed_outcomes`), and every other unit of
    the task (every level of its shape) then reads that one."""
    from ..baselines import cache

    jobs = pool.jobs if pool.kind != "dask" else 1
    for t in config.tasks:
        pb = _problem(config, t, 2)
        cache.time_optimal(pb.robot, pb.task, pb.limits, jobs=jobs)


def _bound_horizon(problem: TrajectoryProblem) -> float:
    """The horizon (s) of the minimum-effort bound the seeds of ``problem`` read."""
    from ..baselines.effortbound import DEFAULT_HORIZON

    return min(DEFAULT_HORIZON, problem.options.max_duration)


def _run_seed_units(config: FirstConfig, store: Store, pool: Pool, write,
                    progress: bool) -> None:
    """One unit per (task, n) without seed rows yet: its seeded starts, written as rows
    with negative start indices."""
    from ..progress import progress_bar

    have = {(r["task"], r["n_splines"]) for r in store.rows("first", {
        "seed": config.seed, "init": config.init, "solver": config.solver})
        if r["start_index"] < 0}
    # tasks interleaved: a unit that computes its task's effort bound (a minute of one
    # core) then rarely has a unit of the same task waiting for it on the other worker
    todo = [(t, n) for n in sorted(config.splines) for t in config.tasks
            if (t, n) not in have]
    pending = {}
    with progress_bar(len(todo), "first analysis (seeded starts)", progress) as bar:
        while todo or pending:
            while todo and len(pending) < 2 * pool.jobs:
                t, n = todo.pop(0)
                pending[pool.submit_call(_timed_seed_outcomes, t, n, config)] = (t, n)
            done, _ = pool.wait(pending)
            for fut in done:
                t, n = pending.pop(fut)
                outcomes, started, finished = fut.result()
                for o in outcomes:
                    write(t, n, o, started, finished)
                bar.advance(any(o.feasible for o in outcomes))


def _timed_seed_outcomes(t: str, n: int, config: FirstConfig):
    import time as _time

    started = _time.time()
    out = seed_outcomes(t, n, config)
    return out, started, _time.time()


def _problem(config: FirstConfig, t: str, n: int) -> TrajectoryProblem:
    robot = PlanarRR()
    return TrajectoryProblem(robot, get_task(t), Limits.percent_of_static(robot,
                                                                         config.limits_pct),
                             n, ProblemOptions(n_points=config.n_points))


def first_units(config: FirstConfig, done: set[tuple]) -> tuple[list[Unit], int]:
    """Units of the first analysis not yet in ``done`` (keys), and how many were."""
    units: list[Unit] = []
    skipped = 0
    for t in config.tasks:
        for n in config.splines:
            problem = _problem(config, t, n)
            spec = StartSpec(problem=problem, solver=SolverOptions(method=config.solver),
                             init="random" if config.init == "seeded" else config.init,
                             seed=config.seed)
            todo = [i for i in range(config.starts)
                    if ("first", t, n, 0, config.seed, i, config.init, config.solver,
                        problem.options.n_points) not in done]
            skipped += config.starts - len(todo)
            if todo:
                units.extend(units_for(spec, todo, [(t, n)] * len(todo)))
    return units, skipped


def seed_outcomes(t: str, n: int, config: FirstConfig) -> list:
    """The seeded starts of (task, n) (run in a worker): their outcomes, each status
    prefixed with its seed family."""
    from ..baselines.cache import bounds_on_demand
    from ..planning.planner import solve

    problem = _problem(config, t, n)
    # the effort bound the seeds read, computed here if no unit has yet (full guesses,
    # as strongarm bangbang computes it): the same rows as with every bound cached first
    wanted = [(problem.robot, problem.task, problem.limits, _bound_horizon(problem))]
    with bounds_on_demand(wanted):
        res = solve(problem, starts=0, jobs=1, init="seeded",
                    solver=SolverOptions(method=config.solver), explain=False)
    for o in res.starts:
        o.status = f"[{o.family}] {o.status}"
        o.x0 = []
    return list(res.starts)


def run_first(directory: str, config: FirstConfig | None = None, jobs: int = 1,
              scheduler=None, progress: bool = True,
              reference_durations_s: Mapping[str, float] | None = None,
              write_outputs: bool = True) -> RunSummary:
    """Run (or resume) the first analysis into ``directory``.

    Parameters
    ----------
    directory : str
        Output directory (``analysis.sqlite``, ``first.csv``, ``fig4.png``).
    config : FirstConfig, optional
        Defaults to the paper's protocol.
    jobs : int
        Local worker processes (1: in this process).
    scheduler : str or distributed.Client, optional
        Dask scheduler address: run the optimisations on its workers.
    progress : bool
        Show a progress bar with rate and ETA.
    reference_durations_s : mapping, optional
        Time-optimal T per task (s) to use instead of computing them.
    write_outputs : bool
        Write ``first.csv`` and ``fig4.png`` at the end.

    Returns
    -------
    RunSummary
    """
    config = config or FirstConfig()
    t0 = time.perf_counter()
    store = Store(directory)
    try:
        _check_existing_limits(store, config)
        units, skipped = first_units(config, store.done_keys("first"))
        session = uuid.uuid4().hex
        written = 0
        with Pool(jobs, scheduler) as pool:
            todo = reference_durations(store, config, pool, reference_durations_s)

            def write(t: str, n: int, outcome, started: float, finished: float) -> None:
                nonlocal written
                points = _problem(config, t, n).options.n_points
                row = make_row("first", t, n, config.limits_pct, 0, config.seed,
                               config.init, config.solver, points, outcome)
                written += store.insert_rows([row])
                store.add_timing(session, {"analysis": "first", "task": t, "n_splines": n,
                                           "seed": config.seed, "init": config.init,
                                           "solver": config.solver, "n_points": points},
                                 pool.jobs, started, finished)

            def on_row(unit: Unit, res: UnitResult) -> None:
                write(*unit.tag, res.outcome, res.started, res.finished)

            if config.init == "seeded":
                # the seeds' time-optimal transcriptions are computed once here (cached
                # on disk); the effort bounds by the seed units that need them
                collect_references(store, config, todo)
                todo = []
                _seed_transcriptions(config, pool)
                _run_seed_units(config, store, pool, write, progress)
            run_units(units, progress=progress, on_row=on_row, pool=pool,
                      label="first analysis")
            collect_references(store, config, todo)
        if write_outputs:
            from .figures import write_first

            write_first(store, directory)
        return RunSummary(len(units), written, skipped, time.perf_counter() - t0)
    finally:
        store.close()
