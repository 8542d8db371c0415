"""Progress for long runs: one convention, and rich bars with rate and ETA.

Every long-running function of strongarm (``solve``, ``max_payload``,
``payload_curve``, ``solve_time_optimal``, ``solve_effort_bound``, the analyses) takes
``progress``: ``False``/``None`` is silent; ``True`` shows a progress bar where there is
one and prints what is being computed on stderr; a callable receives those messages
(``progress(text)``) instead, and no bar is drawn.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from contextlib import contextmanager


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


@contextmanager
def progress_bar(total: int, label: str, enabled: bool = True):
    """Context manager yielding an object with ``advance(succeeded)``."""
    if not enabled or total <= 0:
        yield _Bar()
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
