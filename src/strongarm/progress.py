"""Progress bars for long runs (rich), with rate and ETA; silent when disabled."""

from __future__ import annotations

from contextlib import contextmanager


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
