"""Interrupts that C code swallows, worker start methods, request budgets (issue 20).

The command-line cases (real signals to real commands) are in
hostile/test_hostile_signals.py; here the pieces they rest on, each against what it
guards against."""

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from locations import ROOT

from strongarm import _interrupt
from strongarm.planning.budget import FULL_STARTS, MIN_BOUND_GUESSES, Budget

SRC = str(ROOT / "src")


def _python(code: str, cwd, timeout: float = 120.0, env=None) -> subprocess.CompletedProcess:
    path = Path(cwd) / "script.py"
    path.write_text(textwrap.dedent(code))
    env = dict(os.environ, PYTHONPATH=SRC, MPLBACKEND="Agg", **(env or {}))
    return subprocess.run([sys.executable, str(path)], cwd=cwd, env=env, text=True,
                          capture_output=True, timeout=timeout)


# A direct time-optimal solve at torques far too small for T1: IPOPT iterates for
# minutes (max_iter is huge), a signal arrives after 1 s.
SLOW_IPOPT = """
import os, signal, sys, threading, time
from strongarm.baselines.guesses import guess_specs, guess_trajectory
from strongarm.baselines.transcription import ShootingNLP
from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import get_task
robot, task, limits = PlanarRR(), get_task("T1"), Limits.symmetric([1e-3, 1e-3])
nlp = ShootingNLP(robot, 100, 2, "time", {"max_iter": 10**6}, compile=False)
states, torques, t0 = guess_trajectory(robot, task, limits, 100, guess_specs(1, 0.5, 2, 0)[0])
threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT)).start()
start = time.time()
"""


def test_ipopt_swallows_ctrl_c_and_watching_raises_it(tmp_path):
    # CasADi 3.8 turns the KeyboardInterrupt of an IPOPT iteration into a failed solve;
    # the raw call shows it (reference behaviour), the library call raises it.
    raw = _python(SLOW_IPOPT + """
sol = nlp.solver(x0=0, p=0)  # not through strongarm: the interrupt is swallowed
print("returned", nlp.solver.stats()["return_status"], round(time.time() - start))
""", tmp_path)
    assert "returned NonIpopt_Exception_Thrown" in raw.stdout, raw.stdout + raw.stderr
    ours = _python(SLOW_IPOPT + """
try:
    nlp.solve(task, limits, states, torques, t0, (0.01, 20.0))
    print("returned")
except KeyboardInterrupt:
    print("interrupted after", round(time.time() - start), "s")
""", tmp_path)
    assert "interrupted after" in ours.stdout, ours.stdout + ours.stderr


def _swig_like():
    """What SWIG's argument check does with an interrupt raised inside it."""
    try:
        signal.raise_signal(signal.SIGINT)
    except KeyboardInterrupt:
        raise NotImplementedError("Wrong number or type of arguments") from None


def test_an_interrupt_turned_into_another_error_is_an_interrupt():
    with pytest.raises(NotImplementedError):  # unwatched: the error C code made of it
        _swig_like()
    with pytest.raises(KeyboardInterrupt), _interrupt.watching():
        _swig_like()
    assert not _interrupt.interrupted()  # raised once, then forgotten
    with pytest.raises(ValueError), _interrupt.watching():  # a plain error stays one
        raise ValueError("bad input")
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored


def test_a_swallowed_interrupt_is_raised_when_the_block_ends():
    seen = []
    with pytest.raises(KeyboardInterrupt), _interrupt.watching():
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:  # what IPOPT's interface does
            seen.append("swallowed")
        seen.append("went on")
    assert seen == ["swallowed", "went on"] and not _interrupt.interrupted()


def test_a_user_handler_that_does_not_raise_is_no_interrupt():
    calls = []
    old = signal.signal(signal.SIGINT, lambda *a: calls.append(a[0]))
    try:
        with _interrupt.watching():
            signal.raise_signal(signal.SIGINT)
        assert calls == [signal.SIGINT] and not _interrupt.interrupted()
    finally:
        signal.signal(signal.SIGINT, old)


START_METHODS = """
import multiprocessing, sys, threading
import numpy as np
from strongarm import _pool
print("alone", _pool.worker_context().get_start_method())
class ScriptRobot:  # defined in __main__, as in a user's script
    pass
stop = threading.Event()
threading.Thread(target=stop.wait).start()
print("threads", type(_pool.worker_context(np.zeros(3))).__name__)
print("main", type(_pool.worker_context([ScriptRobot()])).__name__,
      _pool._refers_to_main(ScriptRobot()))
stop.set()
"""


def test_start_method_follows_threads_and_main_module_references(tmp_path):
    # fork only while no other thread runs (Linux); else spawn without the caller's main
    # module, unless the work names something of __main__ (then plain spawn). In a
    # fresh process: this one may run threads of earlier tests.
    proc = _python(START_METHODS, tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    assert lines == [f"alone {'fork' if sys.platform.startswith('linux') else 'spawn'}",
                     "threads _OwnSpawnContext", "main SpawnContext True"], lines


UNGUARDED = """
import threading, time
print("MAIN RAN", flush=True)  # no `if __name__ == "__main__":` on purpose
threading.Thread(target=time.sleep, args=(60,), daemon=True).start()  # like a notebook
from strongarm._pool import process_pool
import math
with process_pool(2) as pool:
    print("roots", sorted(pool.map(math.sqrt, [4.0, 9.0, 16.0])))
"""


def test_workers_do_not_rerun_an_unguarded_script(tmp_path):
    proc = _python(UNGUARDED, tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "roots [2.0, 3.0, 4.0]" in proc.stdout
    assert proc.stdout.count("MAIN RAN") == 1, proc.stdout  # plain spawn prints it thrice


BROKEN = """
import os
from strongarm._pool import WorkerError, process_pool
try:
    with process_pool(1) as pool:
        pool.submit(os._exit, 3).result()
except WorkerError as err:
    print("clear:", err)
"""


def test_a_broken_pool_is_a_clear_error(tmp_path):
    proc = _python(BROKEN, tmp_path)
    assert "clear: strongarm's worker processes stopped abruptly" in proc.stdout, proc.stderr
    assert 'if __name__ == "__main__":' in proc.stdout and "jobs=1" in proc.stdout


def _sleep(seconds: float) -> float:
    import time

    time.sleep(seconds)
    return seconds


def test_an_aborted_pool_leaves_no_manager_thread_for_the_exit_hook():
    # Python 3.11's exit hook writes to the manager thread's wakeup pipe without a lock;
    # a thread still closing it then printed "Bad file descriptor" and a traceback after
    # SIGTERM (CI, test_hostile's SIGTERM case). abort_pool waits for the thread.
    from strongarm._pool import abort_pool, new_pool

    pool = new_pool(2)
    futures = [pool.submit(_sleep, 30.0) for _ in range(4)]
    manager = pool._executor_manager_thread
    abort_pool(pool)
    assert not manager.is_alive()
    assert all(f.cancelled() or f.done() for f in futures[2:])


def test_budgets_scale_with_the_starts_and_are_full_from_the_default_on():
    def work(b):
        return b.time_optimal_guesses, b.bound_guesses

    assert work(Budget.full()) == work(Budget.for_request(10 * FULL_STARTS)) == (64, 32)
    small = Budget.for_request(2)
    assert small.time_optimal_guesses >= 1 and not small.computes_bound
    first = Budget.bound_from()
    assert Budget.for_request(first).bound_guesses >= MIN_BOUND_GUESSES
    assert not Budget.for_request(first - 1).computes_bound
    guesses = [Budget.for_request(s).time_optimal_guesses for s in range(0, 150)]
    assert guesses == sorted(guesses)  # more starts never get fewer guesses
    with pytest.raises(ValueError, match="starts must be an integer >= 0"):
        Budget.for_request(-1)


def test_cached_baselines_serve_requests_of_at_most_their_guesses(tmp_path, monkeypatch):
    from strongarm.baselines import cache
    from strongarm.model.limits import Limits
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task

    monkeypatch.setenv("STRONGARM_CACHE", str(tmp_path))
    robot, task = PlanarRR(), get_task("T1")
    limits = Limits.percent_of_static(robot, [50, 75])
    doc = {"success": True, "duration": 1.0, "t": [0.0, 1.0], "q": [[0, 0], [1, 1]],
           "guesses": [{}] * 8}
    cache.store(robot, task, limits, doc, intervals=100, seed=0)
    assert cache.load(robot, task, limits, guesses=8, intervals=100, seed=0) is not None
    assert cache.load(robot, task, limits, guesses=9, intervals=100, seed=0) is None
    cache.store(robot, task, limits, dict(doc, guesses=[{}] * 4, duration=2.0,
                                          t=[0.0, 2.0]), intervals=100, seed=0)
    kept = cache.load(robot, task, limits, intervals=100, seed=0)
    assert kept["duration"] == 1.0  # fewer guesses never replace more
    bad = dict(doc, guesses=[{}] * 16, switch_times=[[float("nan")]])
    cache.store(robot, task, limits, bad, intervals=100, seed=0)
    assert cache.load(robot, task, limits, intervals=100, seed=0) is None  # NaN: never used
