"""Local worker pools that stop at once when the caller is interrupted.

``with ProcessPoolExecutor(...)`` waits for every submitted task on the way out, even
after Ctrl-C -- a long multi-start then runs on for minutes. :func:`process_pool`
cancels what has not started and terminates the workers instead, so an interrupted
command exits within seconds. The pool never has more workers than there is work, nor
more than the cores this process may use.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager


def usable_cores() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def pool_size(jobs: int, work: int) -> int:
    """Workers for ``work`` tasks with ``jobs`` asked for: capped to the work and cores."""
    return max(1, min(int(jobs), int(work), usable_cores()))


def abort_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel pending work and terminate ``pool``'s workers now."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(5)


@contextmanager
def process_pool(workers: int, spawn: bool = False,
                 initializer: Callable[[], None] | None = None) -> Iterator[ProcessPoolExecutor]:
    """A process pool that is aborted (not waited for) if the body raises or is interrupted.

    Parameters
    ----------
    workers : int
        Worker processes (>= 1).
    spawn : bool
        Start workers with ``spawn`` instead of the platform default.
    initializer : callable, optional
        Run in every worker at start.
    """
    ctx = multiprocessing.get_context("spawn") if spawn else None
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=initializer)
    try:
        yield pool
    except BaseException:
        abort_pool(pool)
        raise
    pool.shutdown(wait=True)
