"""What both analyses share: the paper's protocol, option checks, levels, candidates.

Imported by :mod:`.first`, :mod:`.second` and :mod:`.figures` (which draws from the
database alone and so needs the same candidate order as the runs).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..model.paper import BANGBANG_DURATIONS as PAPER_BANGBANG_DURATIONS
from ..model.paper import LEVELS_JOINT1, LEVELS_JOINT2
from ..model.paper import PERCENT_OF_STATIC as PAPER_LIMITS_PCT
from ..model.paper import SPLINES as PAPER_SPLINES
from ..model.paper import TASKS as PAPER_TASKS
from ..model.task import get_task
from ..nlp.solvers import METHODS
from ..planning.multistart import INITS

__all__ = ["LEVELS_JOINT1", "LEVELS_JOINT2", "PAPER_BANGBANG_DURATIONS", "PAPER_LIMITS_PCT",
           "PAPER_SPLINES", "PAPER_TASKS", "RunSummary", "candidates", "check_common",
           "level_limits", "level_scale"]

VARIANTS = {"plain": ("second",), "continuation": ("second-continuation",),
            "both": ("second", "second-continuation")}
MAX_FAILURES_KEY = "second.max_failures"
EFFORT, REFINED = -2, -3  # start indices of the seeded candidates


def level_limits(level: int) -> tuple[float, float]:
    """Torque limits (% of static effort) of joints 1 and 2 at ``level`` (0 = loosest)."""
    return float(LEVELS_JOINT1[level]), float(LEVELS_JOINT2[level])



def candidates(analysis: str, level: int, max_failures: int, init: str = "random"
               ) -> list[int]:
    """Start indices tried at ``level``, in the order that decides the winner (the
    seeded ones, -2 and -3, only where they apply: see the module notes)."""
    warm = [-1] if analysis == "second-continuation" and level > 0 else []
    seeded = [EFFORT, REFINED] if init == "seeded" else []
    return warm + seeded + list(range(max_failures))


def level_scale(level: int) -> float:
    """Torque scale of ``level`` on the 100 %/150 % problem."""
    return LEVELS_JOINT1[level] / 100.0



def check_common(tasks: Sequence[str], splines: Sequence[int], starts: int, seed: int,
                 n_points: int, solver: str, init: str) -> tuple[tuple[str, ...],
                                                                 tuple[int, ...]]:
    """Validate the options shared by both analyses; errors name the CLI option.

    Returns
    -------
    tuple
        Canonical task names and spline counts.
    """
    if not tasks:
        raise ValueError("--tasks: no task given")
    names = []
    for t in tasks:
        try:
            names.append(get_task(t).name)
        except KeyError:
            raise ValueError(f"--tasks: unknown task {t!r}; built-in tasks are "
                             f"{', '.join(PAPER_TASKS)}") from None
    if len(set(names)) != len(names):
        raise ValueError(f"--tasks: a task is repeated in {', '.join(tasks)}")
    if not splines:
        raise ValueError("--splines: no value given")
    for n in splines:
        if int(n) != n or n < 2:
            raise ValueError(f"--splines: numbers of splines must be integers >= 2, got {n}")
    if len(set(splines)) != len(splines):
        raise ValueError("--splines: a value is repeated")
    for label, v, lo in (("--starts", starts, 1), ("--seed", seed, 0),
                         ("--points", 2 if n_points is None else n_points, 2)):
        if int(v) != v or v < lo:
            raise ValueError(f"{label} must be an integer >= {lo}, got {v}")
    if solver not in METHODS:
        raise ValueError(f"solver must be one of {', '.join(METHODS)}, got {solver!r}")
    if init not in INITS:
        raise ValueError(f"init must be one of {', '.join(INITS)}, got {init!r}")
    return tuple(names), tuple(int(n) for n in splines)



@dataclass
class RunSummary:
    """What a run did: units run now, rows written, rows already done, wall time (s)."""

    units_run: int
    rows_written: int
    rows_skipped: int
    wall_time_s: float
