"""Local worker pools that any script can start and that stop at once when interrupted.

``with ProcessPoolExecutor(...)`` waits for every submitted task on the way out, even
after Ctrl-C -- a long multi-start then runs on for minutes. :func:`process_pool`
cancels what has not started and terminates the workers instead (killing those that do
not go), so an interrupted command exits within seconds and leaves no process behind.
The pool never has more workers than there is work, nor more than the cores this
process may use.

How workers start (:func:`worker_context`, the one choice for every pool of strongarm):

* ``fork`` on Linux while this process runs no other thread: a worker is a copy,
  nothing is imported again, solvers built here are inherited. Fork is unsafe only once
  other threads run: a lock one of them holds (stdout's, a logger's) stays locked in the
  copy.
* otherwise (a notebook kernel's threads, a progress bar's, Dask's): ``spawn`` whose
  workers do not import the caller's main module. Plain ``spawn`` and ``forkserver``
  re-run the main module of the caller in every worker; a script without an
  ``if __name__ == "__main__":`` guard then runs again there, tries to start its own
  pool and the workers die (``BrokenProcessPool``). These workers import strongarm's
  modules and what the work names, nothing else.
* work that refers to objects defined in the main module (a robot class written in the
  script) cannot be found by such workers; it gets plain ``spawn``, which needs the
  guard, and a pool that breaks then raises :class:`WorkerError` saying so.

Workers ignore SIGINT (Ctrl-C in a terminal reaches the whole process group; the parent
decides) and die on SIGTERM (a fork would otherwise inherit the command line's SIGTERM
handler, which unwinds instead of ending the process).
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from multiprocessing import context as _mp_context
from multiprocessing import spawn as _spawn

_MAIN_KEYS = ("init_main_from_name", "init_main_from_path")
_launching = threading.local()


class WorkerError(RuntimeError):
    """Worker processes stopped before they could return their work."""


def usable_cores() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def pool_size(jobs: int, work: int) -> int:
    """Workers for ``work`` tasks with ``jobs`` asked for: capped to the work and cores."""
    return max(1, min(int(jobs), int(work), usable_cores()))


# ---------------------------------------------------------------- start method
def _preparation_data(name):
    """``multiprocessing.spawn.get_preparation_data``, without the main module while
    strongarm launches one of its own workers (this thread only)."""
    data = _preparation_data.original(name)
    if getattr(_launching, "own", False):
        for key in _MAIN_KEYS:
            data.pop(key, None)
    return data


def _install() -> None:
    if getattr(_spawn.get_preparation_data, "original", None) is None:
        _preparation_data.original = _spawn.get_preparation_data
        _spawn.get_preparation_data = _preparation_data


class _OwnPopen:
    """Launches a spawn worker with strongarm's preparation data (see the module notes)."""

    @staticmethod
    def launch(process_obj):
        from multiprocessing.popen_spawn_posix import Popen

        _install()
        _launching.own = True
        try:
            return Popen(process_obj)
        finally:
            _launching.own = False


class _OwnProcess(_mp_context.SpawnProcess):
    _start_method = "spawn"

    @staticmethod
    def _Popen(process_obj):
        return _OwnPopen.launch(process_obj)


class _OwnSpawnContext(_mp_context.SpawnContext):
    """``spawn``, minus the caller's main module."""

    Process = _OwnProcess


def _refers_to_main(work) -> bool:
    """Whether pickled ``work`` names something of ``__main__`` (crude, never wrong the
    safe way: a false alarm only means plain spawn)."""
    try:
        return b"__main__" in pickle.dumps(work)
    except Exception:  # noqa: BLE001 - unpicklable work fails later, with its own error
        return False


def worker_context(work=None) -> multiprocessing.context.BaseContext:
    """The start method of strongarm's workers for ``work`` (see the module notes)."""
    if sys.platform.startswith("linux") and threading.active_count() == 1:
        # single-threaded: a copy is safe (not on macOS, whose system frameworks are not)
        return multiprocessing.get_context("fork")
    if os.name != "posix" or _refers_to_main(work):
        return multiprocessing.get_context("spawn")
    return _OwnSpawnContext()


def _worker_start(initializer: Callable[[], None] | None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if initializer is not None:
        initializer()


# ---------------------------------------------------------------- pools
def new_pool(workers: int, work=None, initializer: Callable[[], None] | None = None
             ) -> ProcessPoolExecutor:
    """A :class:`ProcessPoolExecutor` of strongarm's workers (module notes); end it with
    ``shutdown`` or :func:`abort_pool`."""
    from functools import partial

    return ProcessPoolExecutor(max_workers=workers, mp_context=worker_context(work),
                               initializer=partial(_worker_start, initializer))


def abort_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel pending work and end ``pool``'s workers now (terminate; kill what stays)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    manager = getattr(pool, "_executor_manager_thread", None)  # shutdown forgets it
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(1.0)
        if p.is_alive():
            p.kill()
            p.join(1.0)
    # The executor's manager thread closes its wakeup pipe when it sees the workers go;
    # Python 3.11's exit hook writes to that pipe unlocked, and a close racing with it
    # prints "Bad file descriptor" at exit: let the thread finish first.
    if manager is not None and manager is not threading.current_thread():
        manager.join(2.0)


BROKEN = ("strongarm's worker processes stopped abruptly (killed, out of memory, or "
          "unable to load the work: objects defined in a script's main module need its "
          "main code under `if __name__ == \"__main__\":`); jobs=1 runs in this process")


@contextmanager
def process_pool(workers: int, work=None,
                 initializer: Callable[[], None] | None = None
                 ) -> Iterator[ProcessPoolExecutor]:
    """A process pool that is aborted (not waited for) if the body raises or is interrupted.

    Parameters
    ----------
    workers : int
        Worker processes (>= 1).
    work : object, optional
        A sample of what is sent to the workers (it decides the start method: see the
        module notes).
    initializer : callable, optional
        Run in every worker at start.

    Raises
    ------
    WorkerError
        If the workers died (instead of ``BrokenProcessPool``).
    """
    pool = new_pool(workers, work, initializer)
    try:
        yield pool
    except BrokenProcessPool as err:
        abort_pool(pool)
        raise WorkerError(BROKEN) from err
    except BaseException:
        abort_pool(pool)
        raise
    pool.shutdown(wait=True)
