"""A request's time limit, seen by every loop that may run long (the SQP's iterations, the
refinement rounds, the path planner), in this process and in the workers of a pool.

:func:`until` sets the deadline for a block (an absolute ``time.monotonic()`` value, the
same clock in every process of the machine, so a worker given the number keeps to it);
:func:`expired` and :func:`remaining` read it. Nested blocks keep the earlier deadline. A
loop that sees it expired stops and says so ("time limit"); nothing is cut in the middle
of a computation, so what was finished stays valid. This module imports nothing of
strongarm.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from contextlib import contextmanager

_state = {"at": math.inf}


def now() -> float:
    """The clock of deadlines (s)."""
    return time.monotonic()


def remaining() -> float:
    """Seconds left before the deadline (inf without one)."""
    return _state["at"] - now()


def expired() -> bool:
    """Whether the deadline has passed."""
    return now() >= _state["at"]


def deadline() -> float:
    """The current deadline (a :func:`now` value; inf without one)."""
    return _state["at"]


@contextmanager
def until(at: float | None) -> Iterator[None]:
    """Run a block under the deadline ``at`` (a :func:`now` value; None: no new one)."""
    before = _state["at"]
    if at is not None:
        _state["at"] = min(before, float(at))
    try:
        yield
    finally:
        _state["at"] = before
