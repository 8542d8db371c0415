"""The server's fixed pool of worker processes and its bounded queue (asyncio side).

* **Admission**: at most ``queue`` jobs wait; past that :meth:`Pool.submit` raises
  :class:`Full` at once (the route answers 503 with ``Retry-After``), never blocks.
* **Routing**: an idle worker takes, among the next ``workers + 1`` waiting jobs, one
  whose world it holds (:func:`strongarm.serve.worker.world_key`), else the oldest; a job
  waiting longer than :data:`SKIP_WAIT` goes first regardless (no job starves behind warm
  ones). A job does not wait for a busy worker that holds its world: latency first; so
  each worker warms its own copy of a world the first time it is sent one (at most
  ``workers`` copies).
* **Time limits**: every job has a deadline (its ``time_limit``, or the server's
  ``max_time``, from admission) plus ``grace`` seconds; a job still waiting then is
  answered :class:`TimedOut`; a worker still computing is killed (SIGKILL), its job
  answered :class:`TimedOut` saying what was tried, and a new worker started.
* **Faults**: a worker that dies (killed, out of memory) fails only its own job
  (:class:`WorkerDied`, a 500 naming it) and is replaced.
* **Cancel**: :meth:`Pool.cancel` drops a waiting job, or kills the worker of a running
  one (then replaced): the only way to stop a computation in another process at once.

Workers start from a ``forkserver`` that has imported the planner once, so a replacement
is ready in a fraction of a second rather than the seconds of a fresh interpreter.
"""

from __future__ import annotations

import asyncio
import itertools
import multiprocessing
import os
import signal
import time
from collections import deque
from dataclasses import dataclass, field

PRELOAD = ["strongarm.serve.worker", "strongarm.planning.planner", "strongarm.model.request",
           "strongarm.questions.payload", "strongarm.certify.verification"]


SKIP_WAIT = 0.5  # s: a request waiting longer is not passed over for a warm world's
MAX_START_FAILURES = 3  # workers dead before ready: then the server gives up


class Full(RuntimeError):
    """The queue is full (503)."""


class TimedOut(RuntimeError):
    """A job passed its time limit (504); the message says what was tried."""


class WorkerDied(RuntimeError):
    """The worker of a job died while answering it (500)."""


class Failed(RuntimeError):
    """A worker answered an internal error (500)."""


class Refused(ValueError):
    """A worker refused the request as bad input (422): the CLI's exit-2 message."""


@dataclass(eq=False)
class Job:
    """One request in the pool."""

    kind: str
    body: dict
    world: str
    limit: float  # s from admission
    label: str  # names the request in messages: its client id, else a serial number
    admitted: float = field(default_factory=time.monotonic)
    future: asyncio.Future | None = None
    worker: Worker | None = None
    started: float | None = None
    timer: asyncio.TimerHandle | None = None
    cache_hit: bool | None = None
    compute_s: float | None = None  # the worker's time on it (s)
    pin: int | None = None  # the worker that must answer it (warm-up), else any

    @property
    def deadline(self) -> float:
        return self.admitted + self.limit


@dataclass(eq=False)
class Worker:
    """One worker process and what it holds."""

    index: int
    process: multiprocessing.process.BaseProcess
    conn: object
    pid: int | None = None
    ready: bool = False
    job: Job | None = None
    worlds: list[str] = field(default_factory=list)


class Pool:
    """Worker processes answering jobs (see the module notes).

    Parameters
    ----------
    workers : int
        Processes (>= 1).
    queue : int
        Jobs that may wait for a worker (>= 0).
    worlds : int
        Worlds each worker keeps (LRU).
    urdf_dir : str
        The server's private folder for URDF texts.
    max_time : float
        Time limit (s) of a job that asks none.
    grace : float
        Seconds past a deadline before a worker is stopped.
    """

    def __init__(self, workers: int, queue: int, worlds: int, urdf_dir: str,
                 max_time: float, grace: float = 1.0):
        self.size, self.queue_size, self.worlds = max(1, workers), max(0, queue), worlds
        self.urdf_dir, self.max_time, self.grace = urdf_dir, max_time, grace
        self.waiting: deque[Job] = deque()
        self.workers: list[Worker] = []
        self.closing = False
        self.replaced = 0
        self._start_failures = 0
        self._serial = itertools.count(1)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._ctx = multiprocessing.get_context("forkserver")
        self._ctx.set_forkserver_preload(PRELOAD)
        self._ready = asyncio.Event()

    # ------------------------------------------------------------ workers
    async def start(self) -> None:
        """Start every worker; returns once all are ready."""
        self._loop = asyncio.get_running_loop()
        for i in range(self.size):
            self.workers.append(self._spawn(i))
        while not all(w.ready for w in self.workers):
            self._ready.clear()
            await self._ready.wait()
            if self.closing:  # workers that die before they are ready, again and again
                raise WorkerDied(f"the workers could not start ({self._start_failures} "
                                 f"died before they were ready)")

    def _spawn(self, index: int) -> Worker:
        from .worker import main

        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(target=main, args=(child, self.worlds, self.urdf_dir),
                                 name=f"strongarm-serve-worker-{index}", daemon=True)
        proc.start()
        child.close()
        w = Worker(index, proc, parent)
        self._loop.add_reader(parent.fileno(), self._on_message, w)
        self._loop.add_reader(proc.sentinel, self._on_exit, w)
        return w

    def _forget(self, w: Worker) -> None:
        for fd in (w.conn.fileno(), w.process.sentinel):
            try:
                self._loop.remove_reader(fd)
            except (ValueError, OSError):
                pass

    def _replace(self, w: Worker) -> None:
        self._forget(w)
        if w.process.is_alive():
            w.process.kill()
        w.process.join(2.0)
        w.conn.close()
        if not self.closing:
            self.workers[w.index] = self._spawn(w.index)
            self.replaced += 1

    def _on_message(self, w: Worker) -> None:
        try:
            message = w.conn.recv()
        except (EOFError, OSError):
            self._on_exit(w)
            return
        self._handle(w, *message)

    def _handle(self, w: Worker, job_id, status, payload) -> None:
        if job_id == "ready":
            w.pid, w.ready = status, True
            self._ready.set()
            self._dispatch()
            return
        job, w.job = w.job, None
        w.worlds = list(payload.get("worlds", ()))
        if job is not None and job.future is not None and not job.future.done():
            self._settle(job, status, payload)
        self._dispatch()

    def _settle(self, job: Job, status: str, payload: dict) -> None:
        if job.timer is not None:
            job.timer.cancel()
        job.cache_hit = payload.get("cache_hit")
        job.compute_s = payload.get("compute_s")
        if status == "ok":
            job.future.set_result(payload["answer"])
        elif status == "bad":
            job.future.set_exception(Refused(payload["message"]))
        else:
            job.future.set_exception(Failed(f"request {job.label}: internal error in worker "
                                            f"{job.worker.index}: {payload['message']}"))

    def _on_exit(self, w: Worker) -> None:
        if self.workers[w.index] is not w:
            return
        w.ready = False  # nothing more is sent to it
        while w.job is not None and _poll(w.conn):  # an answer sent just before dying
            try:
                message = w.conn.recv()
            except (EOFError, OSError):
                break
            self._handle(w, *message)
        w.process.join(0.5)
        code = w.process.exitcode
        how = (f"killed by {signal.Signals(-code).name}" if code is not None and code < 0
               else f"exit code {code}")
        if w.pid is None:  # it never said ready: do not respawn without end
            self._start_failures += 1
            if self._start_failures >= MAX_START_FAILURES:
                self.closing = True
                self._ready.set()
        job, w.job = w.job, None
        if job is not None and job.future is not None and not job.future.done():
            if job.timer is not None:
                job.timer.cancel()
            job.future.set_exception(WorkerDied(
                f"request {job.label}: worker {w.index} (pid {w.pid}) died ({how}) while "
                f"answering it; the worker was replaced"))
        self._replace(w)

    # ------------------------------------------------------------ jobs
    def submit(self, kind: str, body: dict, world: str, label: str | None = None,
               pin: int | None = None) -> Job:
        """Admit a job or raise :class:`Full` (also while the server drains); ``pin``: the
        index of the worker that must answer it."""
        if self.closing:
            raise Full("the server is shutting down")
        idle = sum(1 for w in self.workers if w.job is None)  # a starting one counts
        if len(self.waiting) >= self.queue_size + idle:
            raise Full(f"all {self.size} workers are busy and {len(self.waiting)} requests "
                       f"wait (the queue holds {self.queue_size})")
        limit = (body.get("options") or {}).get("time_limit") or self.max_time
        job = Job(kind, body, world, float(limit), label or f"#{next(self._serial)}",
                  future=self._loop.create_future(), pin=pin)
        job.timer = self._loop.call_at(_loop_time(self._loop, job.deadline + self.grace),
                                       self._expire, job)
        self.waiting.append(job)
        self._dispatch()
        return job

    def _dispatch(self) -> None:
        for w in self.workers:
            if not self.waiting:
                return
            if not w.ready or w.job is not None:
                continue
            mine = [j for j in self.waiting if j.pin in (None, w.index)]
            if not mine:
                continue
            job = mine[0]  # the oldest; another of the next few if its world is held here,
            if time.monotonic() - job.admitted < SKIP_WAIT:  # unless the oldest has waited
                job = next((j for j in mine[:self.size + 1] if j.world in w.worlds), job)
            self.waiting.remove(job)
            job.worker, job.started, w.job = w, time.monotonic(), job
            left = job.deadline - time.monotonic()
            try:
                w.conn.send((id(job), job.kind, job.body, left))
            except (BrokenPipeError, OSError):
                self._on_exit(w)

    def _expire(self, job: Job) -> None:
        if job.future.done():
            return
        waited = (job.started or time.monotonic()) - job.admitted
        if job in self.waiting:
            self.waiting.remove(job)
            job.future.set_exception(TimedOut(
                f"request {job.label}: its time limit of {job.limit:g} s passed while it "
                f"waited {waited:.2f} s for a worker; nothing was planned"))
            return
        w = job.worker
        ran = time.monotonic() - (job.started or job.admitted)
        world = "its world cached" if job.world in w.worlds else "building its world"
        job.future.set_exception(TimedOut(
            f"request {job.label}: time limit of {job.limit:g} s (+{self.grace:g} s grace) "
            f"passed; worker {w.index} had run {job.kind} for {ran:.2f} s ({world}, after "
            f"{waited:.2f} s in the queue, options {job.body.get('options') or {}}) and "
            f"was stopped and replaced"))
        w.job = None
        self._replace(w)

    def cancel(self, job: Job) -> None:
        """Stop ``job``: drop it if waiting, else stop its worker (replaced)."""
        if job.future.done():
            return
        if job.timer is not None:
            job.timer.cancel()
        job.future.cancel()
        if job in self.waiting:
            self.waiting.remove(job)
        elif job.worker is not None and job.worker.job is job:
            job.worker.job = None
            self._replace(job.worker)
            self._dispatch()

    # ------------------------------------------------------------ state
    @property
    def busy(self) -> int:
        """Workers computing."""
        return sum(1 for w in self.workers if w.job is not None)

    def state(self) -> dict:
        """The pool for ``/v1/health``."""
        return {"workers": self.size, "ready": sum(w.ready for w in self.workers),
                "busy": self.busy, "queued": len(self.waiting), "queue": self.queue_size,
                "replaced": self.replaced,
                "worker_pids": [w.pid for w in self.workers],
                "worker_busy": [w.job is not None for w in self.workers],
                "worlds": [len(w.worlds) for w in self.workers]}

    async def drain(self, timeout: float) -> None:
        """Wait (at most ``timeout`` s) until nothing waits or runs."""
        end = time.monotonic() + timeout
        while (self.waiting or self.busy) and time.monotonic() < end:
            await asyncio.sleep(0.05)

    def close(self) -> None:
        """Stop every worker (the pipe's end tells an idle one to go; kill what stays)."""
        self.closing = True
        for w in self.workers:
            self._forget(w)
            w.conn.close()
        for w in self.workers:
            w.process.join(1.0)
            if w.process.is_alive():
                w.process.kill()
                w.process.join(1.0)


def _poll(conn) -> bool:
    try:
        return conn.poll(0)
    except (EOFError, OSError):
        return False


def _loop_time(loop: asyncio.AbstractEventLoop, at: float) -> float:
    """A :func:`time.monotonic` instant on ``loop``'s clock."""
    return loop.time() + (at - time.monotonic())


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)
