"""Ctrl-C and SIGTERM that reach through C code: every solver stops when told.

Python runs a signal's handler between bytecodes only. C code that calls back into
Python sees the handler's ``KeyboardInterrupt`` and may swallow it: CasADi's IPOPT
interface checks for signals once per iteration, catches the exception and returns a
failed solve (status ``NonIpopt_Exception_Thrown``, a ``KeyboardInterruptException``
warning) -- indistinguishable, by its status, from a guess that failed. A run then went
on with its next guess as if nothing had happened.

Worse, a signal that arrives while Python calls a CasADi function turns, inside SWIG's
argument checks, into ``NotImplementedError("Wrong number or type of arguments")``.

So every long computation (:func:`interruptible`: ``solve``, the baselines, every
command of the command line) and every call into such C code runs inside
:func:`watching`: while it runs, the Python handlers of SIGINT and SIGTERM (Python's
own ``KeyboardInterrupt`` for Ctrl-C, the command line's for SIGTERM) are wrapped so
that an interrupt they raise also sets a process-wide flag; a block that ends with the
flag set raises ``KeyboardInterrupt`` (instead of the error C code made of it, if
any), and solver loops call :func:`check` once per iteration. Handlers are only touched
in the main thread (the only one that runs them), and only where they are Python
callables: a signal left at its default action still ends the process at once. This
module imports nothing of strongarm.
"""

from __future__ import annotations

import functools
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TypeVar

_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM") if hasattr(signal, n))
_state = {"interrupted": False, "depth": 0}
F = TypeVar("F", bound=Callable)


def interrupted() -> bool:
    """Whether an interrupt arrived that C code swallowed and nobody has raised yet."""
    return _state["interrupted"]


def check() -> None:
    """Raise ``KeyboardInterrupt`` if an interrupt was swallowed (forgotten once no
    :func:`watching` block is left to see it)."""
    if _state["interrupted"]:
        if _state["depth"] == 0:
            _state["interrupted"] = False
        raise KeyboardInterrupt


def _wrap(handler):
    def noting(signum, frame):
        try:
            handler(signum, frame)
        except BaseException:
            _state["interrupted"] = True  # whatever C code does with the exception
            raise
    noting.wrapped = handler
    return noting


@contextmanager
def watching() -> Iterator[None]:
    """Run a block (a solver call, a whole computation) so that an interrupt it swallows
    is raised as ``KeyboardInterrupt``: when the block ends, or instead of the error C
    code made of it (SWIG's argument checks turn one into ``NotImplementedError``).
    Nested blocks share the outermost's handlers; outside the main thread only the flag
    is checked."""
    outer = threading.current_thread() is threading.main_thread() and _state["depth"] == 0
    previous = {}
    if outer:
        for sig in _SIGNALS:
            h = signal.getsignal(sig)
            if callable(h) and not hasattr(h, "wrapped"):
                previous[sig] = h
                signal.signal(sig, _wrap(h))
        _state["depth"] = 1
    try:
        yield
    except KeyboardInterrupt:
        if outer:
            _state["interrupted"] = False
        raise
    except BaseException as err:
        if not _state["interrupted"]:
            raise
        if outer:
            _state["interrupted"] = False
        raise KeyboardInterrupt from err
    finally:
        if outer:
            _state["depth"] = 0
            for sig, h in previous.items():
                signal.signal(sig, h)
    check()


def interruptible(fn: F) -> F:
    """Decorate a long computation: it runs in :func:`watching`."""
    @functools.wraps(fn)
    def run(*args, **kwargs):
        with watching():
            return fn(*args, **kwargs)
    return run  # type: ignore[return-value]
