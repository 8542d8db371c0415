"""A request's time limit, seen by every loop that may run long (the SQP's iterations, the
refinement rounds, the path planner), in this process and in the workers of a pool.

A time limit (``time_limit``, seconds) becomes a :class:`Deadline` once, in the question
that receives it (:meth:`Deadline.after`), and is passed down as that instant, never
rebuilt from a start time. A deadline is an absolute ``time.monotonic()`` value: the
same clock in every process of the machine, so a worker given one (it pickles as its
number) keeps to it.

:func:`until` also sets a deadline for a block, for the loops that are not handed one
(the SQP's iterations, the choice between compiled and interpreted kernels, the OMPL
planner's termination condition); :func:`current`, :func:`expired` and :func:`remaining`
read it. Nested blocks keep the earlier deadline. A loop that sees it expired stops and
says so ("time limit"); nothing is cut in the middle of a computation, so what was
finished stays valid. This module imports nothing of strongarm.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass


def now() -> float:
    """The clock of deadlines (s)."""
    return time.monotonic()


@dataclass(frozen=True, order=True)
class Deadline:
    """An absolute instant on the clock of deadlines (:func:`now`, s; inf: never).

    Attributes
    ----------
    at : float
        The instant (a :func:`now` value).
    """

    at: float

    @classmethod
    def after(cls, seconds: float) -> Deadline:
        """The instant ``seconds`` from now."""
        return cls(now() + float(seconds))

    @classmethod
    def never(cls) -> Deadline:
        """No deadline."""
        return cls(math.inf)

    def remaining(self) -> float:
        """Seconds left (inf for :meth:`never`; negative once passed)."""
        return self.at - now()

    def expired(self) -> bool:
        """Whether the instant has passed."""
        return now() >= self.at

    def earlier(self, other: Deadline | None) -> Deadline:
        """The earlier of this deadline and ``other`` (None: this one)."""
        return self if other is None or self.at <= other.at else other

    def before(self, seconds: float) -> Deadline:
        """The instant ``seconds`` before this one (time kept back for what follows)."""
        return Deadline(self.at - float(seconds))

    @property
    def finite(self) -> bool:
        """Whether there is a deadline at all."""
        return math.isfinite(self.at)


NEVER = Deadline.never()
_state = {"deadline": NEVER}


def current() -> Deadline:
    """The deadline of the block being run (:data:`NEVER` outside every :func:`until`)."""
    return _state["deadline"]


def remaining() -> float:
    """Seconds left before the current deadline (inf without one)."""
    return current().remaining()


def expired() -> bool:
    """Whether the current deadline has passed."""
    return current().expired()


@contextmanager
def until(deadline: Deadline | None) -> Iterator[None]:
    """Run a block under ``deadline`` (None: no new one); an earlier one already set holds."""
    before = _state["deadline"]
    _state["deadline"] = before.earlier(deadline)
    try:
        yield
    finally:
        _state["deadline"] = before
