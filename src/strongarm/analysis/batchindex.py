"""The index of a batch's output directory: ``OUT/batch.sqlite`` (stdlib :mod:`sqlite3`).

One row per request file, keyed by its file name in the folder (``request``). Columns:
``request``, ``name`` (the file name without its suffix: the answer is
``OUT/<name>.json``), ``file`` (the request file's path as found), ``sha256`` (of its
bytes), ``options`` (the options every request ran with, canonical JSON), ``outcome``
(:data:`OUTCOMES`), ``duration`` (T, s; NULL without a certified plan), ``wall_time_s``
(reading, planning and writing the document, s), ``message`` (the answer's first line,
or the bad input's message), ``answer`` (the answer file's name in OUT, NULL for bad
input and internal errors), ``finished_at`` (Unix time, s).

A row is written after its answer file is in place (atomically,
:mod:`strongarm.files.atomic`) and each write is its own transaction (WAL journal): a run
killed at any moment leaves whole rows whose answers exist, and a re-run skips exactly
the requests whose row has the same file bytes and the same options (and is not an
internal error).
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass

INDEX_NAME = "batch.sqlite"
# certified: a plan that passed verification; not-found: a valid request without one (the
# document says why); bad-input: the request file was refused (the message names the
# quantity); error: an internal error (redone by the next run)
OUTCOMES = ("certified", "not-found", "bad-input", "error")
COLUMNS = ("request", "name", "file", "sha256", "options", "outcome", "duration", "wall_time_s",
           "message", "answer", "finished_at")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS requests (
    request TEXT PRIMARY KEY,
    name TEXT NOT NULL,
    file TEXT NOT NULL,
    sha256 TEXT NOT NULL,
    options TEXT NOT NULL,
    outcome TEXT NOT NULL CHECK (outcome IN ('certified', 'not-found', 'bad-input', 'error')),
    duration REAL,
    wall_time_s REAL,
    message TEXT,
    answer TEXT,
    finished_at REAL NOT NULL
);
"""


@dataclass
class BatchRow:
    """The outcome of one request file (one row of the index).

    Attributes
    ----------
    request : str
        The request file's name in its folder (the row's key).
    name : str
        The request's name: its file name without the suffix (the answer's).
    file : str
        The request file.
    sha256 : str
        SHA-256 (hex) of the file's bytes when it was planned.
    options : str
        The options it ran with (canonical JSON).
    outcome : str
        One of :data:`OUTCOMES`.
    duration : float or None
        T of the certified plan, s.
    wall_time_s : float or None
        Reading, planning and writing the document, s.
    message : str
        The answer's message, or what was wrong with the input.
    answer : str or None
        The answer file's name in the output directory.
    finished_at : float
        Unix time, s.
    """

    request: str
    name: str
    file: str
    sha256: str
    options: str
    outcome: str
    duration: float | None = None
    wall_time_s: float | None = None
    message: str = ""
    answer: str | None = None
    finished_at: float = 0.0

    def __post_init__(self):
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {OUTCOMES}, got {self.outcome!r}")


def _clean(v):
    return None if isinstance(v, float) and not math.isfinite(v) else v


class BatchIndex:
    """The index of one output directory (created with the directory's first row).

    Parameters
    ----------
    directory : str
        The batch's output directory (it must exist).
    """

    def __init__(self, directory: str):
        self.path = os.path.join(os.path.abspath(directory), INDEX_NAME)
        if os.path.exists(self.path) and not os.path.isfile(self.path):
            raise ValueError(f"{self.path!r} is not a file")
        try:
            self.conn = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
            self._check()
            self.conn.execute("PRAGMA journal_mode=WAL")
            self.conn.execute("PRAGMA synchronous=NORMAL")
            self.conn.executescript(_SCHEMA)
        except sqlite3.DatabaseError as err:
            conn = getattr(self, "conn", None)
            if conn is not None:
                conn.close()
            raise ValueError(f"{self.path!r} is not a readable strongarm batch index "
                             f"({err})") from None

    def _check(self) -> None:
        """Refuse a database that is not a batch index (other tables or columns)."""
        if self.conn.execute("PRAGMA quick_check").fetchone()[0] != "ok":
            raise sqlite3.DatabaseError("the database is corrupted")
        tables = {r[0] for r in self.conn.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table'")}
        cols = {r[1] for r in self.conn.execute("PRAGMA table_info(requests)")}
        if tables - {"requests"} or (tables and not set(COLUMNS) <= cols):
            raise ValueError(f"{self.path!r} is not a strongarm batch index (tables "
                             f"{sorted(tables)})")

    def close(self) -> None:
        """Close the connection."""
        self.conn.close()

    def __enter__(self) -> BatchIndex:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def record(self, row: BatchRow) -> None:
        """Write ``row`` (replacing the row of the same request file), in its own
        transaction."""
        values = asdict(row)
        values["finished_at"] = values["finished_at"] or time.time()
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            self.conn.execute(
                f"INSERT OR REPLACE INTO requests ({', '.join(COLUMNS)}) VALUES "
                f"({', '.join('?' for _ in COLUMNS)})",
                tuple(_clean(values[c]) for c in COLUMNS))
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise
        self.conn.execute("COMMIT")

    def rows(self) -> dict[str, BatchRow]:
        """Every row, by request file name."""
        cur = self.conn.execute(f"SELECT {', '.join(COLUMNS)} FROM requests ORDER BY request")
        return {r[0]: BatchRow(**dict(zip(COLUMNS, r, strict=True))) for r in cur}


def options_text(options: Mapping) -> str:
    """``options`` as the canonical JSON an index row keeps."""
    return json.dumps(dict(options), sort_keys=True, separators=(",", ":"))


def finished(row: BatchRow | None, sha256: str, options: str) -> bool:
    """Whether ``row`` answers the request file of ``sha256`` under ``options`` already
    (an internal error does not: it is tried again)."""
    return row is not None and row.outcome != "error" and row.sha256 == sha256 \
        and row.options == options
