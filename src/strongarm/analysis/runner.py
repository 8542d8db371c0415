"""Running single optimisations on local worker processes or a Dask cluster.

A *unit* is one start of one problem: a :class:`~strongarm.planning.multistart.StartSpec`, a
start index and optionally an explicit initial guess. Workers run
:func:`strongarm.planning.multistart.run_one` and return the outcome with its start and end
times; only the parent process writes to the database. Start ``i`` draws its random
guess from ``numpy.random.default_rng([seed, i])``, so a unit's result does not depend
on which worker runs it, in which order, or whether the workers are local processes
(:class:`concurrent.futures.ProcessPoolExecutor`) or Dask workers
(``dask.distributed.Client(address)``).
"""

from __future__ import annotations

import hashlib
import pickle
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor
from concurrent.futures import wait as _futures_wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._pool import BROKEN, WorkerError, abort_pool, new_pool, usable_cores
from ..planning.multistart import StartSpec, run_one
from ..planning.start import StartOutcome


@dataclass
class Unit:
    """One optimisation: start ``index`` of ``spec`` (``x0``: explicit initial guess).

    ``tag`` is the caller's label for the unit; it is not sent to the worker.
    """

    spec: StartSpec
    index: int
    x0: Sequence[float] | None = None
    tag: Any = None
    _blob: bytes | None = field(default=None, repr=False, compare=False)
    as_is: bool = False  # keep a feasible x0 if the optimisation loses it

    def payload(self) -> tuple[bytes, int, list[float] | None, bool]:
        """What is sent to a worker: the pickled spec, the index, the guess, as-is."""
        if self._blob is None:
            self._blob = spec_bytes(self.spec)
        x0 = None if self.x0 is None else [float(v) for v in self.x0]
        return self._blob, int(self.index), x0, bool(self.as_is)


@dataclass
class UnitResult:
    """A unit's outcome and the wall-clock span (Unix time, s) it ran in on its worker."""

    outcome: StartOutcome
    started: float
    finished: float


def spec_bytes(spec: StartSpec) -> bytes:
    """The pickled ``spec`` as sent to workers (share it among units of one spec)."""
    return pickle.dumps(spec)


def units_for(spec: StartSpec, indices: Iterable[int], tags: Iterable[Any] | None = None,
              blob: bytes | None = None) -> list[Unit]:
    """Units for starts ``indices`` of ``spec``, sharing one pickled spec."""
    blob = blob or spec_bytes(spec)
    indices = list(indices)
    tags = list(tags) if tags is not None else [None] * len(indices)
    return [Unit(spec, i, None, t, blob) for i, t in zip(indices, tags, strict=True)]


# ---------------------------------------------------------------- worker side
_SPECS: dict[str, StartSpec] = {}
_LOCK = threading.Lock()  # one solve at a time per process (cached solvers are shared)


def work(blob: bytes, index: int, x0: list[float] | None, as_is: bool = False) -> UnitResult:
    """Run one unit (in a worker process, a Dask worker or this process)."""
    key = hashlib.sha1(blob).hexdigest()
    with _LOCK:
        spec = _SPECS.get(key)
        if spec is None:
            if len(_SPECS) > 64:
                _SPECS.clear()
            spec = _SPECS[key] = pickle.loads(blob)
        started = time.time()
        out = run_one(spec, index, None if x0 is None else np.asarray(x0, dtype=float),
                      as_is)
        finished = time.time()
    out.x0 = []  # the guess is reproducible from (seed, index); do not ship it back
    return UnitResult(out, started, finished)


def call(fn: Callable, *args) -> Any:
    """Run ``fn(*args)`` in a worker (module-level functions only)."""
    return fn(*args)


# ---------------------------------------------------------------- parent side
class Pool:
    """Workers for units: inline (``jobs == 1``), local processes, or a Dask cluster.

    Parameters
    ----------
    jobs : int
        Local worker processes (1: run in this process). Ignored with ``scheduler``.
    scheduler : str or distributed.Client, optional
        Address of a Dask scheduler (``tcp://host:8786``), or a connected client. The
        workers need ``strongarm`` installed; a worker process solves one unit at a
        time (its cached solvers are not shared between threads), so start workers with
        one thread each (``dask worker ADDRESS --nthreads 1 --nworkers K``).

    Notes
    -----
    Local workers start as every pool of strongarm does (:mod:`strongarm._pool`: no
    fork of a parent that runs threads, no re-run of the caller's main module) and
    ignore SIGINT: Ctrl-C or SIGTERM reaches the parent only, which cancels what is
    queued and terminates its workers; rows already written stay. On Dask, an
    interrupted run cancels the tasks it submitted; a cluster it did not start is left
    running, a client it connected is closed.
    """

    def __init__(self, jobs: int = 1, scheduler=None):
        if int(jobs) != jobs or jobs < 1:
            raise ValueError(f"jobs must be an integer >= 1, got {jobs}")
        self._client = self._own_client = None
        self._pool: ProcessPoolExecutor | None = None
        self._submitted: set = set()  # Dask futures of this pool, cancelled on abort
        if scheduler is not None:
            from dask.distributed import Client

            if isinstance(scheduler, str):
                try:
                    self._client = self._own_client = Client(scheduler, timeout="20s")
                except (OSError, TimeoutError) as err:
                    raise ValueError(f"--scheduler: cannot connect to {scheduler!r}: "
                                     f"{err}") from None
            else:
                self._client = scheduler
            self.jobs = max(1, sum(self._client.nthreads().values()))
        else:
            self.jobs = min(int(jobs), usable_cores())
            if self.jobs > 1:
                self._pool = new_pool(self.jobs)

    @property
    def kind(self) -> str:
        """``"dask"``, ``"processes"`` or ``"inline"``."""
        return "dask" if self._client else "processes" if self._pool else "inline"

    def submit_call(self, fn: Callable, *args):
        """Submit ``fn(*args)``; returns a future (``.result()``, ``.cancel()``)."""
        if self._client is not None:
            fut = self._client.submit(call, fn, *args, pure=False)
            self._submitted = {f for f in self._submitted if not f.done()} | {fut}
            return fut
        if self._pool is not None:
            return self._pool.submit(call, fn, *args)
        fut: Future = Future()
        try:
            fut.set_result(fn(*args))
        except Exception as err:  # noqa: BLE001 - delivered through the future
            fut.set_exception(err)
        return fut

    def submit(self, unit: Unit):
        """Submit one unit; the future's result is a :class:`UnitResult`."""
        return self.submit_call(work, *unit.payload())

    def wait(self, futures: Iterable, timeout: float | None = None) -> tuple[set, set]:
        """Block until at least one future is done: ``(done, not_done)``."""
        futures = list(futures)
        if self._client is not None:
            from dask.distributed import wait

            res = wait(futures, timeout=timeout, return_when="FIRST_COMPLETED")
            return set(res.done), set(res.not_done)
        done, pending = _futures_wait(futures, timeout=timeout, return_when=FIRST_COMPLETED)
        if any(not f.cancelled() and isinstance(f.exception(), BrokenProcessPool)
               for f in done):
            raise WorkerError(BROKEN)
        return set(done), set(pending)

    def close(self, abort: bool = False) -> None:
        """Shut down; ``abort`` cancels pending work and stops the local workers now."""
        if self._pool is not None:
            if abort:
                abort_pool(self._pool)
            else:
                self._pool.shutdown(wait=True)
            self._pool = None
        if self._client is not None and abort and self._submitted:
            self._client.cancel(list(self._submitted))  # this run's tasks, not the cluster
        self._submitted = set()
        if self._own_client is not None:
            self._own_client.close()
            self._own_client = None

    def __enter__(self) -> Pool:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(abort=exc_type is not None)


def run_units(units: Sequence[Unit], jobs: int = 1, scheduler=None, progress: bool = True,
              on_row: Callable[[Unit, UnitResult], None] | None = None,
              label: str = "optimisations", pool: Pool | None = None,
              in_flight: int | None = None) -> list[UnitResult]:
    """Run ``units``; ``on_row(unit, result)`` is called in this process as each ends.

    Parameters
    ----------
    units : sequence of Unit
        Submitted in order, at most ``in_flight`` at a time (default ``2 * jobs``), so
        an interrupted run has finished a prefix-like set of units.
    jobs : int
        Local worker processes (1: in this process).
    scheduler : str or distributed.Client, optional
        Dask scheduler address; workers then run the units.
    progress : bool
        Show a progress bar (count, feasible, rate, ETA).
    on_row : callable, optional
        Called with each unit and its :class:`UnitResult` as it arrives (e.g. to write
        the row).
    label : str
        What the progress bar counts.
    pool : Pool, optional
        An open pool to use instead of ``jobs``/``scheduler``.
    in_flight : int, optional
        Units submitted at once (default ``2 * jobs``).

    Returns
    -------
    list of UnitResult
        In the order of ``units``.
    """
    from ..progress import progress_bar

    units = list(units)
    own = pool is None
    pool = pool or Pool(jobs, scheduler)
    results: dict[int, UnitResult] = {}
    try:
        limit = in_flight or 2 * pool.jobs
        pending: dict[Any, int] = {}
        nxt = 0
        with progress_bar(len(units), label, progress) as bar:
            while nxt < len(units) or pending:
                while nxt < len(units) and len(pending) < limit:
                    pending[pool.submit(units[nxt])] = nxt
                    nxt += 1
                done, _ = pool.wait(pending)
                for fut in sorted(done, key=lambda f: pending[f]):
                    k = pending.pop(fut)
                    res = fut.result()
                    results[k] = res
                    if on_row is not None:
                        on_row(units[k], res)
                    bar.advance(res.outcome.feasible)
    except BaseException:
        if own:
            pool.close(abort=True)
        raise
    if own:
        pool.close()
    return [results[k] for k in range(len(units))]
