"""Progress for long runs: one convention, and rich bars with rate and ETA.

Every long-running function of strongarm (``solve``, ``max_payload``,
``payload_curve``, ``solve_time_optimal``, ``solve_effort_bound``, the analyses) takes
``progress``: ``False``/``None`` is silent; ``True`` shows a progress bar where there is
one and prints what is being computed on stderr; a callable receives those messages
(``progress(text)``) instead, and no bar is drawn. Where stderr is not a terminal (a log
file, a CI job), the bar is a plain line every :data:`PLAIN_EVERY` seconds instead.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from contextlib import contextmanager

PLAIN_EVERY = 5.0  # s between plain progress lines (stderr not a terminal)


def reporter(progress) -> Callable[[str], None]:
    """The message sink of a ``progress`` argument (see the module docstring)."""
    if callable(progress):
        return progress
    if progress:
        return lambda text: print(f"strongarm: {text}", file=sys.stderr, flush=True)
    return lambda text: None


def shows_bar(progress) -> bool:
    """Whether a ``progress`` argument asks for a progress bar (only ``True`` does)."""
    return progress is True


class _Bar:
    def __init__(self, progress=None, task=None):
        self._p, self._t = progress, task
        self.succeeded = 0

    def advance(self, succeeded: bool = False, n: int = 1) -> None:
        self.succeeded += int(bool(succeeded))
        if self._p is not None:
            self._p.update(self._t, advance=n, ok=self.succeeded)


class _PlainBar(_Bar):
    """Progress as plain lines on stderr, every PLAIN_EVERY s and at the end."""

    def __init__(self, total: int, label: str):
        super().__init__()
        self.total, self.label, self.done = total, label, 0
        self.t0 = time.perf_counter()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._tick, daemon=True)
        self._thread.start()

    def advance(self, succeeded: bool = False, n: int = 1) -> None:
        self.succeeded += int(bool(succeeded))
        self.done += n

    def line(self) -> None:
        print(f"strongarm: {self.label} {self.done}/{self.total} done, ok {self.succeeded}, "
              f"{time.perf_counter() - self.t0:.0f} s", file=sys.stderr, flush=True)

    def _tick(self) -> None:
        while not self._stop.wait(PLAIN_EVERY):
            self.line()

    def close(self) -> None:
        self._stop.set()
        self.line()


@contextmanager
def progress_bar(total: int, label: str, enabled: bool = True):
    """Context manager yielding an object with ``advance(succeeded)``."""
    if not enabled or total <= 0:
        yield _Bar()
        return
    if not sys.stderr.isatty():
        bar = _PlainBar(total, label)
        try:
            yield bar
        finally:
            bar.close()
        return
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        ProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.text import Text

    class Rate(ProgressColumn):
        def render(self, task):
            return Text(f"{task.speed:.2f}/s" if task.speed else "-/s")

    columns = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
               TextColumn("ok {task.fields[ok]}"), Rate(), TimeElapsedColumn(),
               TextColumn("ETA"), TimeRemainingColumn()]
    with Progress(*columns, transient=False) as p:
        task = p.add_task(label, total=total, ok=0)
        yield _Bar(p, task)


def every(seconds: float, say: Callable[[str], None]) -> Callable[[str], None]:
    """``say``, but at most once per ``seconds`` (the first message always): for loops that
    would report each of thousands of iterations."""
    last = [-float("inf")]

    def throttled(text: str) -> None:
        now = time.monotonic()
        if now - last[0] >= seconds:
            last[0] = now
            say(text)

    return throttled
