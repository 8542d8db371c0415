"""Answers by client request id: a retry gets the same answer, never a second plan.

Kept: the final answers -- a 200 (the document) and a 422 (bad input, which stays bad);
not a 503, 504 or 500, after which nothing was answered and a retry may run again. A
retry while the first is still running waits for that same job. An id sent again with a
different body is a 409 (the id names one request). Bounded in count and bytes (256 MB:
a plan's document is 50-200 kB): the least recently used answer goes first.
"""

from __future__ import annotations

import hashlib
import json
from collections import OrderedDict


def fingerprint(route: str, body: dict) -> str:
    """SHA-256 of a route and its body (the id left out)."""
    rest = {k: v for k, v in body.items() if k != "id"}
    text = json.dumps([route, rest], sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


class Answers:
    """The LRU of answers (``(status, body)``) and of jobs still running, by id.

    Parameters
    ----------
    size : int
        Answers kept at most.
    max_bytes : int
        Their bytes at most.
    """

    def __init__(self, size: int = 1024, max_bytes: int = 256_000_000):
        self.size, self.max_bytes = max(1, int(size)), int(max_bytes)
        self._done: OrderedDict[str, tuple[str, int, object]] = OrderedDict()
        self._running: dict[str, tuple[str, object]] = {}
        self._bytes = 0

    def get(self, rid: str, print_: str):
        """``("done", status, body)``, ``("running", job)``, ``("conflict",)`` or None."""
        if rid in self._done:
            fp, status, body = self._done[rid]
            self._done.move_to_end(rid)
            return ("done", status, body) if fp == print_ else ("conflict",)
        if rid in self._running:
            fp, job = self._running[rid]
            return ("running", job) if fp == print_ else ("conflict",)
        return None

    def running(self, rid: str, print_: str, job) -> None:
        """Record the job answering ``rid``."""
        self._running[rid] = (print_, job)

    def finish(self, rid: str, print_: str, status: int | None, body) -> None:
        """The job of ``rid`` ended: keep its answer when final (``status`` 200 or 422)."""
        self._running.pop(rid, None)
        if status in (200, 422) and rid not in self._done:
            self._done[rid] = (print_, status, body)
            self._bytes += len(body)
            while len(self._done) > self.size or (self._bytes > self.max_bytes
                                                  and len(self._done) > 1):
                _, (_, _, old) = self._done.popitem(last=False)
                self._bytes -= len(old)
