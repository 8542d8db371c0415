"""Second analysis (Gallant & Gosselin 2016, §3.2.5, Table 4, Fig. 6).

For each task and number of splines n, the torque limits walk down the 15 levels of
Table 4 (joint 1: 100 % .. 8 % of the static effort, joint 2: 1.5 x joint 1). At each
level random starts ``0, 1, 2, ...`` (guesses from ``default_rng([seed, i])``) are
solved until one is feasible; if ``max_failures`` (200 in the paper) fail, the walk
stops and the lowest level reached is the previous one.

Variants
--------
``second``
    The paper's procedure: random starts only.
``second-continuation``
    At every level after the first, the previous level's feasible solution is tried
    first (start index -1), then random starts as above.

Seeded initialisation (``init="seeded"``, the default)
------------------------------------------------------
Before the walks, the minimum-effort spline solution of every (task, n) is computed
once (:func:`effort_seed`; the limit scale s of 100 %/150 % with T up to ``horizon``),
each started from the minimum-effort torque histories fitted to n splines and from the
solution on n/p splines embedded exactly (p the smallest prime factor of n). At each
level two more candidates then come before the random starts:

* -2: the effort solution, at every level whose scale is at least its s (it is feasible
  there as it is, and the level's minimum-time search starts from it);
* -3: the walk on n/p splines' solution at the same level, embedded exactly on n (the
  walk on n starts once that walk is done), so that the lowest level never rises where
  n is multiplied.

Both are kept as they are when the minimum-time search from them fails. The random
starts are the paper's (plain, no continuation).

Determinism
-----------
(task, n) walks are independent and run in parallel; within a level several starts run
at once. The level's result is the *lowest* feasible index (in the order -1, 0, 1, ...),
whatever order the workers finish in: a row is written only once every lower index of
its level has been written, and results past the first feasible index are dropped. The
rows (wall times apart) are therefore the same for any number of workers, local or Dask.

The levels are run through the problem's ``torque_scale`` parameter on a problem built
at 100 % / 150 %, so one solver serves every level: each level's start is a step of
:mod:`strongarm.planning.walk` (:func:`~strongarm.planning.walk.at_scale`), the
machinery ``solve``'s own level walk uses; the analysis keeps the paper's fixed levels.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Sequence
from dataclasses import dataclass, field

from ..baselines.effortbound import DEFAULT_HORIZON
from ..model.limits import Limits
from ..model.robots import PlanarRR
from ..model.task import get_task
from ..nlp.options import ProblemOptions
from ..nlp.problem import TrajectoryProblem
from ..nlp.solvers import SolverOptions
from ..planning.multistart import StartSpec
from ..planning.seeds import embed, refinement_chain
from ..planning.walk import at_scale
from .protocol import (
    EFFORT,
    LEVELS_JOINT1,
    MAX_FAILURES_KEY,
    PAPER_SPLINES,
    PAPER_TASKS,
    REFINED,
    VARIANTS,
    RunSummary,
    candidates,
    check_common,
    level_limits,
    level_scale,
)
from .runner import Pool, Unit, UnitResult, spec_bytes
from .store import BOUND_KEY, Store, decode_x, encode_x, make_row


# Gallant & Gosselin (2016), Table 4: torque limits, % of static effort.
@dataclass(frozen=True)
class SecondConfig:
    """Options of the second analysis (defaults: the paper's protocol).

    Attributes
    ----------
    tasks, splines, seed, solver
        As in :class:`~strongarm.analysis.first.FirstConfig`.
    n_points : int or None
        N; None: the planner's default (100 up to 10 splines, 10 per spline beyond).
    init : {"seeded", "random", "continuation"}
        ``"seeded"``: the effort and refined candidates before the paper's random starts
        (see the module notes); ``"random"``: the paper's protocol.
    starts : int
        Failed random starts at one level after which the walk stops (paper: 200).
    variant : {"both", "plain", "continuation"}
        Which of ``second`` / ``second-continuation`` to run.
    horizon : float
        Seeded: the effort seeds' longest T (s).
    """

    tasks: tuple[str, ...] = PAPER_TASKS
    splines: tuple[int, ...] = PAPER_SPLINES
    starts: int = 200
    seed: int = 0
    n_points: int | None = None
    solver: str = "sqp"
    init: str = "seeded"
    variant: str = "both"
    horizon: float = DEFAULT_HORIZON

    def __post_init__(self):
        tasks, splines = check_common(self.tasks, self.splines, self.starts, self.seed,
                                      self.n_points, self.solver, self.init)
        object.__setattr__(self, "tasks", tasks)
        object.__setattr__(self, "splines", splines)
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got "
                             f"{self.variant!r}")
        if not (0.02 < self.horizon < float("inf")):
            raise ValueError(f"horizon must be a finite time > 0.02 s, got {self.horizon}")

    @property
    def analyses(self) -> tuple[str, ...]:
        """The ``analysis`` labels this configuration runs."""
        return VARIANTS[self.variant]


@dataclass
class Walk:
    """The state of one (analysis, task, n) walk down the levels."""

    analysis: str
    task: str
    n: int
    spec: StartSpec  # at torque scale 1 (100 % / 150 %)
    max_failures: int
    level: int = 0
    order: list[int] = field(default_factory=list)  # candidates of this level
    written: int = 0  # how many of ``order`` are in the database
    submitted: int = 0  # how many of ``order`` were submitted (>= written)
    results: dict[int, UnitResult] = field(default_factory=dict)
    prev_x: list[float] | None = None
    done: bool = False
    lowest: int | None = None  # lowest level passed
    init: str = "random"
    effort: tuple[float, list[float]] | None = None  # seeded: (s, x of the time problem)
    pred: Walk | None = None  # seeded: the walk on n/p splines
    solutions: dict[int, list[float]] = field(default_factory=dict)  # level -> winner x
    started: bool = False
    _blobs: dict[int, bytes] = field(default_factory=dict, repr=False)

    def applies(self, index: int, level: int) -> bool:
        """Whether a seeded candidate exists at ``level`` (random ones always do)."""
        if index == EFFORT:
            return self.effort is not None and self.effort[0] <= level_scale(level) * (
                1 + 1e-9)
        if index == REFINED:
            return self.pred is not None and level in self.pred.solutions
        return True

    def order_at(self, level: int) -> list[int]:
        """This walk's candidates at ``level``."""
        return [i for i in candidates(self.analysis, level, self.max_failures, self.init)
                if self.applies(i, level)]

    def start_level(self, level: int, rows: Sequence[dict] = ()) -> None:
        """Begin ``level`` (rows: this level's rows already in the database)."""
        self.level = level
        self.results = {}
        if level >= len(LEVELS_JOINT1):
            self.done = True
            return
        self.order = self.order_at(level)
        have = {r["start_index"] for r in rows}
        k = 0
        while k < len(self.order) and self.order[k] in have:
            k += 1
        self.written = self.submitted = k
        if k >= len(self.order):
            self.done = True

    def level_spec(self) -> tuple[StartSpec, bytes]:
        """The spec at this level's torque scale, and its pickled form."""
        # a step of the shared walk machinery: same compiled problem, the level's scale
        spec = at_scale(self.spec, LEVELS_JOINT1[self.level] / 100.0)
        if self.level not in self._blobs:
            self._blobs = {self.level: spec_bytes(spec)}
        return spec, self._blobs[self.level]

    def next_unit(self) -> Unit | None:
        """The next start to submit at this level, or None."""
        if self.done or self.submitted >= len(self.order):
            return None
        # The warm and seeded starts (< 0) usually win: do not start random guesses
        # alongside them.
        if self.order[self.written] < 0 and self.submitted > self.written:
            return None
        idx = self.order[self.submitted]
        self.submitted += 1
        spec, blob = self.level_spec()
        x0, as_is = None, False
        if idx == -1:
            x0 = self.prev_x
        elif idx == EFFORT:
            x0, as_is = self.effort[1], True
        elif idx == REFINED:
            low = self.pred.spec.problem
            x0 = embed(low, self.pred.solutions[self.level], self.spec.problem).tolist()
            as_is = True
        return Unit(spec, idx, x0, (self, self.level), blob, as_is)

    @property
    def outstanding(self) -> int:
        """Units submitted but not yet written at this level."""
        return self.submitted - self.written

    def deliver(self, level: int, res: UnitResult, write) -> tuple[int, bool]:
        """Take one result and ``write(walk, result)`` every row now due, in order.

        Returns
        -------
        (int, bool)
            Levels resolved by this result (for the progress bar) and whether one
            passed.
        """
        if self.done or level != self.level:
            return 0, False  # a start of a level already decided: past the winner
        self.results[res.outcome.index] = res
        while self.written < len(self.order) and self.order[self.written] in self.results:
            r = self.results.pop(self.order[self.written])
            write(self, r)
            self.written += 1
            if r.outcome.feasible:
                self.prev_x = list(r.outcome.x)
                self.solutions[self.level] = self.prev_x
                self.lowest = self.level
                self.start_level(self.level + 1)
                return 1, True
        if self.written >= len(self.order):
            self.done = True
            return len(LEVELS_JOINT1) - self.level, False
        return 0, False


def _problem(task: str, n: int, config: SecondConfig, **options) -> TrajectoryProblem:
    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, level_limits(0))
    return TrajectoryProblem(robot, get_task(task), limits, n,
                             ProblemOptions(n_points=config.n_points, **options))


def _spec(task: str, n: int, config: SecondConfig) -> StartSpec:
    return StartSpec(problem=_problem(task, n, config),
                     solver=SolverOptions(method=config.solver),
                     init="random" if config.init == "seeded" else config.init,
                     seed=config.seed)


def claim_failure_cap(store: Store, config: SecondConfig) -> None:
    """Claim the directory's failure cap (atomically): a run, concurrent or later, with
    another cap would mix walks that stop by different rules, so it is refused."""
    held = store.claim_setting(MAX_FAILURES_KEY, int(config.starts))
    if int(held) != int(config.starts):
        raise ValueError(f"--starts: {store.directory} holds (or is running) a second analysis "
                         f"that stops a walk after {held} failed starts; use another --out "
                         f"for {config.starts}")


def predecessor(n: int, splines: Sequence[int]) -> int | None:
    """The n/p of :func:`strongarm.planning.seeds.refinement_chain` if it is among ``splines``."""
    chain = refinement_chain(n)
    return chain[-2] if len(chain) > 1 and chain[-2] in splines else None


def effort_seed(task: str, n: int, config: SecondConfig,
                lower: tuple[int, list[float]] | None) -> dict:
    """The minimum-effort spline solution of ``task`` on ``n`` splines (at 100 %/150 %,
    T up to ``config.horizon``), started from the fitted minimum-effort torque histories
    and ``lower = (n_low, x_low)``, the effort solution on n_low splines (embedded).
    Runs in a worker; returns the ``effort_seeds`` row."""
    import numpy as np

    from ..planning.planner import solve
    from ..planning.seeds import Seed, fit_knots

    t0 = time.time()
    pe = _problem(task, n, config, objective="effort", max_duration=config.horizon)
    data = _bound(pe, config, 1) or {}
    seeds = [Seed("transcription", fit_knots(pe, np.asarray(c["t"]), np.asarray(c["q"]),
                                             np.asarray(c["qd"]),
                                             limit_scale=c["limit_scale"]))
             for c in data.get("candidates") or []]
    if lower is not None:
        low = pe.variant(n_splines=lower[0])
        seeds.append(Seed("refined", embed(low, np.asarray(lower[1]), pe), as_is=True))
    res = solve(pe, starts=0, jobs=1, solver=SolverOptions(method=config.solver),
                init="seeded", seeds=seeds)
    return {"task": task, "n_splines": n, "seed": config.seed, "solver": config.solver,
            "n_points": pe.options.n_points, "horizon": config.horizon,
            "success": int(bool(res.success)),
            "limit_scale": float(res.limit_scale) if res.success else None,
            "duration": float(res.duration) if res.success else None,
            "x": encode_x(res.x) if res.success else None, "family": res.seed_family,
            "wall_time_s": time.time() - t0, "created_at": time.time()}


def _bound(pe: TrajectoryProblem, config: SecondConfig, jobs: int) -> dict | None:
    """The minimum-effort bound the seeds start from, as far as the run's budget affords
    (:class:`~strongarm.planning.budget.Budget` of ``config.starts``; else cached or None)."""
    from ..baselines import cache
    from ..planning.budget import Budget

    budget = Budget.for_request(config.starts)
    if budget.computes_bound:
        return cache.effort_bound(pe.robot, pe.task, pe.limits, config.horizon,
                                  budget.bound_guesses, jobs=jobs)
    return cache.cached_effort_bound(pe.robot, pe.task, pe.limits, config.horizon)


def resume_walk(walk: Walk, rows: Sequence[dict]) -> None:
    """Replay the database rows of a walk: set its level, warm start and lowest level."""
    by_level: dict[int, list[dict]] = {}
    for r in rows:
        by_level.setdefault(r["level"], []).append(r)
    level = 0
    while level < len(LEVELS_JOINT1):
        here = by_level.get(level, [])
        order = walk.order_at(level)
        rank = {i: k for k, i in enumerate(order)}
        wins = [r for r in here if r["outcome"] == "feasible" and r["start_index"] in rank]
        if not wins:
            break
        best = min(wins, key=lambda r: rank[r["start_index"]])
        walk.prev_x = decode_x(best["x"])
        walk.solutions[level] = walk.prev_x
        walk.lowest = level
        level += 1
    walk.start_level(level, by_level.get(level, []))
    walk.started = True


def _resolved_before(w: Walk) -> int:
    return len(LEVELS_JOINT1) if w.done else w.level


class _SecondRun:
    """The parent-side scheduler of all walks of one run."""

    def __init__(self, store: Store, config: SecondConfig, pool: Pool, session: str):
        self.store, self.config, self.pool, self.session = store, config, pool, session
        self.written = 0

    def write(self, walk: Walk, res: UnitResult) -> None:
        cfg = self.config
        n_points = walk.spec.problem.options.n_points
        row = make_row(walk.analysis, walk.task, walk.n, level_limits(walk.level),
                       walk.level, cfg.seed, cfg.init, cfg.solver, n_points,
                       res.outcome)
        self.written += self.store.insert_rows([row])
        self.store.add_timing(self.session, {"analysis": walk.analysis, "task": walk.task,
                                             "n_splines": walk.n, "seed": cfg.seed,
                                             "init": cfg.init, "solver": cfg.solver,
                                             "n_points": n_points},
                              self.pool.jobs, res.started, res.finished)

    def rows_of(self, walk: Walk) -> list[dict]:
        """The database rows of one walk."""
        cfg = self.config
        return self.store.rows(walk.analysis, {
            "task": walk.task, "n_splines": walk.n, "seed": cfg.seed, "init": cfg.init,
            "solver": cfg.solver, "n_points": walk.spec.problem.options.n_points})

    def effort_seeds(self, tasks_n: list[tuple[str, int]], progress: bool) -> dict:
        """Seeded: the effort seed of every (task, n), computed (in the pool, each after
        the one on n/p splines) or read from the database; ``{(task, n): row}``."""
        from ..progress import progress_bar

        cfg = self.config
        stored = self.store.effort_seeds()

        def key(task, n):
            points = _problem(task, n, cfg).options.n_points
            return (task, n, cfg.seed, cfg.solver, points, float(cfg.horizon))

        out = {tn: stored[key(*tn)] for tn in tasks_n if key(*tn) in stored}
        todo = [tn for tn in tasks_n if tn not in out]
        pending: dict = {}
        with progress_bar(len(todo), "second analysis (effort seeds)", progress) as bar:
            while todo or pending:
                for tn in list(todo):
                    if len(pending) >= 2 * self.pool.jobs:
                        break
                    low = predecessor(tn[1], cfg.splines)
                    if low is not None and (tn[0], low) not in out:
                        continue  # waits for the seed on n/p splines
                    lower = None
                    if low is not None and out[(tn[0], low)]["success"]:
                        lower = (low, decode_x(out[(tn[0], low)]["x"]))
                    pending[self.pool.submit_call(effort_seed, *tn, cfg, lower)] = tn
                    todo.remove(tn)
                if not pending:
                    break
                done, _ = self.pool.wait(pending)
                for fut in done:
                    tn = pending.pop(fut)
                    row = fut.result()
                    self.store.insert_effort_seed(row)
                    out[tn] = row
                    bar.advance(bool(row["success"]))
        return out

    def run(self, walks: list[Walk], progress: bool) -> int:
        from ..progress import progress_bar

        total = len(walks) * len(LEVELS_JOINT1)
        limit = 2 * self.pool.jobs
        pending: dict = {}
        units_run = 0
        with progress_bar(total, "second analysis (levels)", progress) as bar:
            while True:
                # Walks start once the walk they build on is done (seeded: n/p splines).
                for w in walks:
                    if not w.started and (w.pred is None or w.pred.done):
                        resume_walk(w, self.rows_of(w))
                        bar.advance(False, _resolved_before(w))
                # Fill: the walk with the fewest outstanding starts first.
                while len(pending) < limit:
                    unit = None
                    for w in sorted((w for w in walks if w.started and not w.done),
                                    key=lambda w: w.outstanding):
                        unit = w.next_unit()
                        if unit is not None:
                            break
                    if unit is None:
                        break
                    pending[self.pool.submit(unit)] = unit.tag
                if not pending:
                    if any(not w.started for w in walks):
                        continue  # a walk just finished: start those that wait for it
                    break
                done, _ = self.pool.wait(pending)
                for fut in done:
                    if fut not in pending:
                        continue
                    walk, level = pending.pop(fut)
                    res = fut.result()
                    units_run += 1
                    n, ok = walk.deliver(level, res, self.write)
                    if n:
                        bar.advance(ok, n)
                    if walk.done or walk.level != level:
                        # Starts of a decided level are not needed: cancel those still
                        # queued (a running one finishes and is dropped).
                        for f, (w, lv) in list(pending.items()):
                            if w is walk and lv == level and f not in done:
                                f.cancel()
                                del pending[f]
        return units_run


def run_second(directory: str, config: SecondConfig | None = None, jobs: int = 1,
               scheduler=None, progress: bool = True, write_outputs: bool = True
               ) -> RunSummary:
    """Run (or resume) the second analysis into ``directory``.

    Parameters
    ----------
    directory : str
        Output directory (``analysis.sqlite``, ``second.csv``, ``fig6.png``).
    config : SecondConfig, optional
        Defaults to the paper's protocol, both variants.
    jobs : int
        Local worker processes (1: in this process).
    scheduler : str or distributed.Client, optional
        Dask scheduler address.
    progress : bool
        Progress bar over (walk, level) pairs, with rate and ETA.
    write_outputs : bool
        Write ``second.csv`` and ``fig6.png`` at the end.

    Returns
    -------
    RunSummary
        ``rows_skipped`` counts the rows that were already in the database.
    """
    config = config or SecondConfig()
    t0 = time.perf_counter()
    store = Store(directory)
    try:
        claim_failure_cap(store, config)
        walks: list[Walk] = []
        by_key: dict[tuple, Walk] = {}
        for analysis in config.analyses:
            for t in config.tasks:
                for n in sorted(config.splines):
                    w = Walk(analysis, t, n, _spec(t, n, config), config.starts,
                             init=config.init)
                    low = predecessor(n, config.splines)
                    if config.init == "seeded" and low is not None:
                        w.pred = by_key[(analysis, t, low)]
                    by_key[(analysis, t, n)] = w
                    walks.append(w)
        with Pool(jobs, scheduler) as pool:
            run = _SecondRun(store, config, pool, uuid.uuid4().hex)
            skipped = sum(len(run.rows_of(w)) for w in walks)
            if config.init == "seeded":
                for t in config.tasks:  # the bounds first: every effort seed reads one
                    b = _bound(_problem(t, 2, config), config,
                               pool.jobs if pool.kind != "dask" else 1)
                    if b is not None and b.get("success"):
                        store.set_setting(BOUND_KEY + t, {
                            "limit_scale": b["limit_scale"], "duration": b["duration"],
                            "horizon": config.horizon})
                seeds = run.effort_seeds([(t, n) for t in config.tasks
                                          for n in config.splines], progress)
                for w in walks:
                    row = seeds.get((w.task, w.n))
                    if row is not None and row["success"]:
                        pe = _problem(w.task, w.n, config, objective="effort",
                                      max_duration=config.horizon)
                        x = w.spec.problem.with_x_of(pe, decode_x(row["x"]))
                        w.effort = (float(row["limit_scale"]), x.tolist())
            units_run = run.run(walks, progress)
        if write_outputs:
            from .figures import write_second

            write_second(store, directory)
        return RunSummary(units_run, run.written, skipped, time.perf_counter() - t0)
    finally:
        store.close()
