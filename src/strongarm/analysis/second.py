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

Determinism
-----------
(task, n) walks are independent and run in parallel; within a level several starts run
at once. The level's result is the *lowest* feasible index (in the order -1, 0, 1, ...),
whatever order the workers finish in: a row is written only once every lower index of
its level has been written, and results past the first feasible index are dropped. The
rows (wall times apart) are therefore the same for any number of workers, local or Dask.

The levels are run through the problem's ``torque_scale`` parameter on a problem built
at 100 % / 150 %, so one solver serves every level.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Sequence
from dataclasses import dataclass, field

from ..limits import Limits
from ..multistart import StartSpec
from ..problem import ProblemOptions, TrajectoryProblem
from ..robots import PlanarRR
from ..solve import SolverOptions
from ..task import get_task
from .first import PAPER_SPLINES, PAPER_TASKS, RunSummary, check_common
from .runner import Pool, Unit, UnitResult, spec_bytes
from .store import Store, decode_x, make_row

# Gallant & Gosselin (2016), Table 4: torque limits, % of static effort.
LEVELS_JOINT1: tuple[float, ...] = (100, 90, 80, 70, 60, 50, 40, 34, 28, 24, 20, 16, 12,
                                    10, 8)
LEVELS_JOINT2: tuple[float, ...] = tuple(1.5 * p for p in LEVELS_JOINT1)
VARIANTS = {"plain": ("second",), "continuation": ("second-continuation",),
            "both": ("second", "second-continuation")}
MAX_FAILURES_KEY = "second.max_failures"


def level_limits(level: int) -> tuple[float, float]:
    """Torque limits (% of static effort) of joints 1 and 2 at ``level`` (0 = loosest)."""
    return float(LEVELS_JOINT1[level]), float(LEVELS_JOINT2[level])


@dataclass(frozen=True)
class SecondConfig:
    """Options of the second analysis (defaults: the paper's protocol).

    Attributes
    ----------
    tasks, splines, seed, n_points, solver, init
        As in :class:`~strongarm.analysis.first.FirstConfig`.
    starts : int
        Failed random starts at one level after which the walk stops (paper: 200).
    variant : {"both", "plain", "continuation"}
        Which of ``second`` / ``second-continuation`` to run.
    """

    tasks: tuple[str, ...] = PAPER_TASKS
    splines: tuple[int, ...] = PAPER_SPLINES
    starts: int = 200
    seed: int = 0
    n_points: int = 100
    solver: str = "sqp"
    init: str = "random"
    variant: str = "both"

    def __post_init__(self):
        tasks, splines = check_common(self.tasks, self.splines, self.starts, self.seed,
                                      self.n_points, self.solver, self.init)
        object.__setattr__(self, "tasks", tasks)
        object.__setattr__(self, "splines", splines)
        if self.variant not in VARIANTS:
            raise ValueError(f"--variant must be one of {', '.join(VARIANTS)}, got "
                             f"{self.variant!r}")

    @property
    def analyses(self) -> tuple[str, ...]:
        """The ``analysis`` labels this configuration runs."""
        return VARIANTS[self.variant]


def candidates(analysis: str, level: int, max_failures: int) -> list[int]:
    """Start indices tried at ``level``, in the order that decides the winner."""
    warm = [-1] if analysis == "second-continuation" and level > 0 else []
    return warm + list(range(max_failures))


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
    _blobs: dict[int, bytes] = field(default_factory=dict, repr=False)

    def start_level(self, level: int, rows: Sequence[dict] = ()) -> None:
        """Begin ``level`` (rows: this level's rows already in the database)."""
        self.level = level
        self.results = {}
        if level >= len(LEVELS_JOINT1):
            self.done = True
            return
        self.order = candidates(self.analysis, level, self.max_failures)
        have = {r["start_index"] for r in rows}
        k = 0
        while k < len(self.order) and self.order[k] in have:
            k += 1
        self.written = self.submitted = k
        if k >= len(self.order):
            self.done = True

    def level_spec(self) -> tuple[StartSpec, bytes]:
        """The spec at this level's torque scale, and its pickled form."""
        scale = LEVELS_JOINT1[self.level] / 100.0
        s = self.spec
        spec = StartSpec(problem=s.problem, solver=s.solver, tolerances=s.tolerances,
                         init=s.init, seed=s.seed, torque_scale=scale)
        if self.level not in self._blobs:
            self._blobs = {self.level: spec_bytes(spec)}
        return spec, self._blobs[self.level]

    def next_unit(self) -> Unit | None:
        """The next start to submit at this level, or None."""
        if self.done or self.submitted >= len(self.order):
            return None
        # The warm start (-1) usually wins: do not start random guesses alongside it.
        if self.order[self.written] == -1 and self.submitted > self.written:
            return None
        idx = self.order[self.submitted]
        self.submitted += 1
        spec, blob = self.level_spec()
        return Unit(spec, idx, self.prev_x if idx == -1 else None, (self, self.level), blob)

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
                self.lowest = self.level
                self.start_level(self.level + 1)
                return 1, True
        if self.written >= len(self.order):
            self.done = True
            return len(LEVELS_JOINT1) - self.level, False
        return 0, False


def _spec(task: str, n: int, config: SecondConfig) -> StartSpec:
    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, level_limits(0))
    problem = TrajectoryProblem(robot, get_task(task), limits, n,
                                ProblemOptions(n_points=config.n_points))
    return StartSpec(problem=problem, solver=SolverOptions(method=config.solver),
                     init=config.init, seed=config.seed)


def resume_walk(walk: Walk, rows: Sequence[dict]) -> None:
    """Replay the database rows of a walk: set its level, warm start and lowest level."""
    by_level: dict[int, list[dict]] = {}
    for r in rows:
        by_level.setdefault(r["level"], []).append(r)
    level = 0
    while level < len(LEVELS_JOINT1):
        here = by_level.get(level, [])
        order = candidates(walk.analysis, level, walk.max_failures)
        rank = {i: k for k, i in enumerate(order)}
        wins = [r for r in here if r["outcome"] == "feasible" and r["start_index"] in rank]
        if not wins:
            break
        best = min(wins, key=lambda r: rank[r["start_index"]])
        walk.prev_x = decode_x(best["x"])
        walk.lowest = level
        level += 1
    walk.start_level(level, by_level.get(level, []))


def _resolved_before(w: Walk) -> int:
    return len(LEVELS_JOINT1) if w.done else w.level


class _SecondRun:
    """The parent-side scheduler of all walks of one run."""

    def __init__(self, store: Store, config: SecondConfig, pool: Pool, session: str):
        self.store, self.config, self.pool, self.session = store, config, pool, session
        self.written = 0

    def write(self, walk: Walk, res: UnitResult) -> None:
        cfg = self.config
        row = make_row(walk.analysis, walk.task, walk.n, level_limits(walk.level),
                       walk.level, cfg.seed, cfg.init, cfg.solver, cfg.n_points,
                       res.outcome)
        self.written += self.store.insert_rows([row])
        self.store.add_timing(self.session, {"analysis": walk.analysis, "task": walk.task,
                                             "n_splines": walk.n, "seed": cfg.seed,
                                             "init": cfg.init, "solver": cfg.solver,
                                             "n_points": cfg.n_points},
                              self.pool.jobs, res.started, res.finished)

    def run(self, walks: list[Walk], progress: bool) -> int:
        from ..progress import progress_bar

        total = len(walks) * len(LEVELS_JOINT1)
        limit = 2 * self.pool.jobs
        pending: dict = {}
        units_run = 0
        with progress_bar(total, "second analysis (levels)", progress) as bar:
            bar.advance(False, sum(_resolved_before(w) for w in walks))
            while True:
                # Fill: the walk with the fewest outstanding starts first.
                while len(pending) < limit:
                    unit = None
                    for w in sorted((w for w in walks if not w.done),
                                    key=lambda w: w.outstanding):
                        unit = w.next_unit()
                        if unit is not None:
                            break
                    if unit is None:
                        break
                    pending[self.pool.submit(unit)] = unit.tag
                if not pending:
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
        store.set_setting(MAX_FAILURES_KEY, config.starts)
        walks: list[Walk] = []
        skipped = 0
        for analysis in config.analyses:
            for t in config.tasks:
                for n in config.splines:
                    w = Walk(analysis, t, n, _spec(t, n, config), config.starts)
                    rows = store.rows(analysis, {"task": t, "n_splines": n,
                                                 "seed": config.seed, "init": config.init,
                                                 "solver": config.solver,
                                                 "n_points": config.n_points})
                    skipped += len(rows)
                    resume_walk(w, rows)
                    walks.append(w)
        with Pool(jobs, scheduler) as pool:
            run = _SecondRun(store, config, pool, uuid.uuid4().hex)
            units_run = run.run(walks, progress)
        if write_outputs:
            from .figures import write_second

            write_second(store, directory)
        return RunSummary(units_run, run.written, skipped, time.perf_counter() - t0)
    finally:
        store.close()
