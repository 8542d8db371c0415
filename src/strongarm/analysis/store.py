"""SQLite store of an analysis directory: ``DIR/analysis.sqlite`` (stdlib :mod:`sqlite3`).

Tables
------
``runs``
    One row per single optimisation (one start of one problem). Columns: ``analysis``
    (``'first'``, ``'second'`` or ``'second-continuation'``), ``task``, ``n_splines``,
    ``limit1_pct``/``limit2_pct`` (torque limits, % of static effort), ``level`` (index
    into paper Table 4 for the second analyses, 0 for the first), ``seed``,
    ``start_index`` (-1: warm start from the previous level's solution), ``init``,
    ``solver``, ``n_points``, ``outcome`` (``'feasible'``, ``'converged-infeasible'`` or
    ``'failed'``), ``duration`` (T, s; NULL unless the solver converged), ``objective``,
    ``iterations``, ``wall_time_s``, ``max_violation`` (fraction of a limit),
    ``status``, ``x`` (JSON decision vector, feasible rows only: the warm start of the
    continuation variant), ``created_at`` (Unix time, s). Primary key
    ``(analysis, task, n_splines, level, seed, start_index, init, solver, n_points)``.
``meta``
    Time-optimal (Bang-bang) reference duration per task and limits, and its source.
``effort_seeds``
    The seeded second analysis' minimum-effort spline solution per task and n (limit
    scale s of 100 %/150 % of static effort, T, decision vector): a start at every level
    at or above s.
``settings``
    Key/value (JSON) settings needed to redraw the outputs (the second analysis'
    failure cap).
``timings``
    Per session and (analysis, task, n, ...) group: earliest start and latest end of
    its optimisations (Unix time, s), from which the wall-clock time of a group is
    summed over sessions.

Every write is its own transaction (WAL journal), so a process killed with SIGKILL
leaves only whole rows; rows are inserted with ``INSERT OR IGNORE``, so a re-run
never duplicates or overwrites a finished row.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
import time
from collections.abc import Iterable, Mapping, Sequence

DB_NAME = "analysis.sqlite"
ANALYSES = ("first", "second", "second-continuation")
OUTCOMES = ("feasible", "converged-infeasible", "failed")
KEY_COLUMNS = ("analysis", "task", "n_splines", "level", "seed", "start_index", "init",
               "solver", "n_points")
ROW_COLUMNS = KEY_COLUMNS[:3] + ("limit1_pct", "limit2_pct") + KEY_COLUMNS[3:] + (
    "outcome", "duration", "objective", "iterations", "wall_time_s", "max_violation",
    "status", "x", "created_at")
BOUND_KEY = "second.bound."  # + task: a setting, the minimum-effort bound of the task
GROUP_COLUMNS = ("analysis", "task", "n_splines", "seed", "init", "solver", "n_points")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    analysis TEXT NOT NULL CHECK (analysis IN ('first', 'second', 'second-continuation')),
    task TEXT NOT NULL,
    n_splines INTEGER NOT NULL,
    limit1_pct REAL NOT NULL,
    limit2_pct REAL NOT NULL,
    level INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    start_index INTEGER NOT NULL,
    init TEXT NOT NULL,
    solver TEXT NOT NULL,
    n_points INTEGER NOT NULL,
    outcome TEXT NOT NULL CHECK (outcome IN ('feasible', 'converged-infeasible', 'failed')),
    duration REAL,
    objective REAL,
    iterations INTEGER,
    wall_time_s REAL,
    max_violation REAL,
    status TEXT,
    x TEXT,
    created_at REAL NOT NULL,
    PRIMARY KEY (analysis, task, n_splines, level, seed, start_index, init, solver, n_points)
);
CREATE TABLE IF NOT EXISTS meta (
    task TEXT NOT NULL,
    limit1_pct REAL NOT NULL,
    limit2_pct REAL NOT NULL,
    reference_duration REAL NOT NULL,
    source TEXT NOT NULL,
    created_at REAL NOT NULL,
    PRIMARY KEY (task, limit1_pct, limit2_pct)
);
CREATE TABLE IF NOT EXISTS effort_seeds (
    task TEXT NOT NULL,
    n_splines INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    solver TEXT NOT NULL,
    n_points INTEGER NOT NULL,
    horizon REAL NOT NULL,
    success INTEGER NOT NULL,
    limit_scale REAL,
    duration REAL,
    x TEXT,
    family TEXT,
    wall_time_s REAL,
    created_at REAL NOT NULL,
    PRIMARY KEY (task, n_splines, seed, solver, n_points, horizon)
);
CREATE TABLE IF NOT EXISTS settings (
    key TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS timings (
    session TEXT NOT NULL,
    analysis TEXT NOT NULL,
    task TEXT NOT NULL,
    n_splines INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    init TEXT NOT NULL,
    solver TEXT NOT NULL,
    n_points INTEGER NOT NULL,
    jobs INTEGER NOT NULL,
    first_start REAL NOT NULL,
    last_end REAL NOT NULL,
    PRIMARY KEY (session, analysis, task, n_splines, seed, init, solver, n_points)
);
"""


def _clean(v):
    """NaN/inf floats become NULL."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def outcome_of(converged: bool, feasible: bool) -> str:
    """The ``outcome`` label of one optimisation."""
    if feasible:
        return "feasible"
    return "converged-infeasible" if converged else "failed"


class Store:
    """The analysis database of one directory.

    Parameters
    ----------
    directory : str
        Output directory; created if missing. The database is ``directory/analysis.sqlite``.
    create : bool
        Create the database if it does not exist (otherwise ``FileNotFoundError``).
    """

    def __init__(self, directory: str, create: bool = True, read_only: bool = False):
        self.directory = os.path.abspath(directory)
        self.path = os.path.join(self.directory, DB_NAME)
        if (read_only or not create) and not os.path.exists(self.path):
            raise FileNotFoundError(f"no analysis database {self.path!r}")
        if os.path.exists(self.path) and not os.path.isfile(self.path):
            raise ValueError(f"{self.path!r} is not a file")
        if not read_only:
            os.makedirs(self.directory, exist_ok=True)
        try:
            if read_only:  # never writes: no schema, no journal-mode change
                self.conn = sqlite3.connect(f"file:{self.path}?mode=ro", uri=True,
                                            timeout=60.0, isolation_level=None)
            else:
                self.conn = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
            self._check_schema(read_only)
            if not read_only:
                self.conn.execute("PRAGMA journal_mode=WAL")
                self.conn.execute("PRAGMA synchronous=NORMAL")
                self.conn.executescript(_SCHEMA)
        except sqlite3.DatabaseError as err:
            conn = getattr(self, "conn", None)
            if conn is not None:
                conn.close()
            raise ValueError(f"{self.path!r} is not a readable strongarm analysis database "
                             f"({err})") from None

    def _check_schema(self, read_only: bool) -> None:
        """Refuse a database that is not strongarm's (foreign tables or columns)."""
        if self.conn.execute("PRAGMA quick_check").fetchone()[0] != "ok":
            raise sqlite3.DatabaseError("the database is corrupted")
        tables = {r[0] for r in self.conn.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table'")}
        ours = {"runs", "meta", "effort_seeds", "settings", "timings"}
        foreign = tables - ours - {"sqlite_sequence"}
        if foreign or (tables and "runs" not in tables) or (read_only and not tables):
            raise ValueError(f"{self.path!r} is not a strongarm analysis database (tables "
                             f"{sorted(tables)})")
        if "runs" in tables:
            cols = {r[1] for r in self.conn.execute("PRAGMA table_info(runs)")}
            if not set(ROW_COLUMNS) <= cols:
                raise ValueError(f"{self.path!r} is not a strongarm analysis database (table "
                                 f"runs lacks {sorted(set(ROW_COLUMNS) - cols)})")

    def close(self) -> None:
        """Close the connection."""
        self.conn.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ runs
    def insert_rows(self, rows: Iterable[Mapping]) -> int:
        """Insert rows (dicts with :data:`ROW_COLUMNS`) in one transaction.

        Returns
        -------
        int
            Rows actually inserted (rows whose key exists already are ignored).
        """
        rows = list(rows)
        if not rows:
            return 0
        cols = ", ".join(ROW_COLUMNS)
        marks = ", ".join("?" for _ in ROW_COLUMNS)
        before = self.conn.total_changes
        with _transaction(self.conn):
            self.conn.executemany(
                f"INSERT OR IGNORE INTO runs ({cols}) VALUES ({marks})",
                [tuple(_clean(r.get(c)) for c in ROW_COLUMNS) for r in rows])
        return self.conn.total_changes - before

    def done_keys(self, analysis: str | None = None) -> set[tuple]:
        """Primary keys (tuples in :data:`KEY_COLUMNS` order) of the finished rows."""
        q = f"SELECT {', '.join(KEY_COLUMNS)} FROM runs"
        args: tuple = ()
        if analysis is not None:
            q += " WHERE analysis = ?"
            args = (analysis,)
        return {tuple(r) for r in self.conn.execute(q, args)}

    def rows(self, analysis: str | None = None, where: Mapping | None = None) -> list[dict]:
        """Rows as dicts (ordered by key), optionally filtered by equality on columns."""
        cond = dict(where or {})
        if analysis is not None:
            cond["analysis"] = analysis
        q = f"SELECT {', '.join(ROW_COLUMNS)} FROM runs"
        if cond:
            q += " WHERE " + " AND ".join(f"{k} = ?" for k in cond)
        q += " ORDER BY " + ", ".join(KEY_COLUMNS)
        cur = self.conn.execute(q, tuple(cond.values()))
        return [dict(zip(ROW_COLUMNS, r, strict=True)) for r in cur]

    def count(self, analysis: str | None = None) -> int:
        """Number of rows (of one analysis, or all)."""
        if analysis is None:
            return int(self.conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
        return int(self.conn.execute("SELECT COUNT(*) FROM runs WHERE analysis = ?",
                                     (analysis,)).fetchone()[0])

    # ------------------------------------------------------------------ effort seeds
    EFFORT_COLUMNS = ("task", "n_splines", "seed", "solver", "n_points", "horizon", "success",
                      "limit_scale", "duration", "x", "family", "wall_time_s", "created_at")

    def insert_effort_seed(self, row: Mapping) -> None:
        """Store one minimum-effort seed (a dict with :attr:`EFFORT_COLUMNS`)."""
        cols = self.EFFORT_COLUMNS
        with _transaction(self.conn):
            self.conn.execute(f"INSERT OR IGNORE INTO effort_seeds ({', '.join(cols)}) VALUES "
                              f"({', '.join('?' for _ in cols)})",
                              tuple(_clean(row.get(c)) for c in cols))

    def effort_seeds(self) -> dict[tuple, dict]:
        """``{(task, n_splines, seed, solver, n_points, horizon): row}``."""
        cols = self.EFFORT_COLUMNS
        cur = self.conn.execute(f"SELECT {', '.join(cols)} FROM effort_seeds")
        out = {}
        for r in cur:
            d = dict(zip(cols, r, strict=True))
            out[tuple(d[c] for c in cols[:6])] = d
        return out

    # ------------------------------------------------------------------ meta
    def set_reference(self, task: str, limits_pct: Sequence[float], duration: float,
                      source: str) -> None:
        """Store the time-optimal duration (s) of ``task`` at ``limits_pct`` (%)."""
        with _transaction(self.conn):
            self.conn.execute("INSERT OR REPLACE INTO meta VALUES (?, ?, ?, ?, ?, ?)",
                              (task, float(limits_pct[0]), float(limits_pct[1]),
                               float(duration), source, time.time()))

    def references(self) -> dict[tuple[str, float, float], tuple[float, str]]:
        """``{(task, limit1_pct, limit2_pct): (duration_s, source)}``."""
        cur = self.conn.execute("SELECT task, limit1_pct, limit2_pct, reference_duration, "
                                "source FROM meta")
        return {(t, a, b): (d, s) for t, a, b, d, s in cur}

    def set_setting(self, key: str, value) -> None:
        """Store a JSON-serialisable setting of the analyses (e.g. the failure cap)."""
        with _transaction(self.conn):
            self.conn.execute("INSERT OR REPLACE INTO settings VALUES (?, ?)",
                              (key, json.dumps(value)))

    def claim_setting(self, key: str, value):
        """Store ``value`` under ``key`` unless a value is there already (atomically);
        returns the value that holds."""
        with _transaction(self.conn):
            self.conn.execute("INSERT OR IGNORE INTO settings VALUES (?, ?)",
                              (key, json.dumps(value)))
        return self.setting(key)

    def setting(self, key: str, default=None):
        """A stored setting, or ``default``."""
        r = self.conn.execute("SELECT value FROM settings WHERE key = ?", (key,)).fetchone()
        return default if r is None else json.loads(r[0])

    # ------------------------------------------------------------------ timings
    def add_timing(self, session: str, group: Mapping, jobs: int, start: float,
                   end: float) -> None:
        """Widen the [first_start, last_end] span of ``group`` in this session."""
        key = tuple(group[c] for c in GROUP_COLUMNS)
        with _transaction(self.conn):
            self.conn.execute(
                "INSERT INTO timings VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) "
                "ON CONFLICT (session, analysis, task, n_splines, seed, init, solver, n_points) "
                "DO UPDATE SET first_start = MIN(first_start, excluded.first_start),"
                " last_end = MAX(last_end, excluded.last_end)",
                (session, *key, int(jobs), float(start), float(end)))

    def wall_clock(self, analysis: str) -> dict[tuple, float]:
        """Wall-clock seconds per group (:data:`GROUP_COLUMNS` minus analysis), summed
        over sessions."""
        cur = self.conn.execute(
            "SELECT task, n_splines, seed, init, solver, n_points, "
            "SUM(last_end - first_start) FROM timings WHERE analysis = ? "
            "GROUP BY task, n_splines, seed, init, solver, n_points", (analysis,))
        return {tuple(r[:6]): float(r[6]) for r in cur}

    def jobs_used(self, analysis: str) -> list[int]:
        """Distinct worker counts recorded for an analysis."""
        cur = self.conn.execute("SELECT DISTINCT jobs FROM timings WHERE analysis = ?",
                                (analysis,))
        return sorted(int(r[0]) for r in cur)


class _transaction:
    """``BEGIN IMMEDIATE`` ... ``COMMIT`` (``ROLLBACK`` on error) on an autocommit
    connection."""

    def __init__(self, conn: sqlite3.Connection):
        self.conn = conn

    def __enter__(self):
        self.conn.execute("BEGIN IMMEDIATE")
        return self.conn

    def __exit__(self, exc_type, exc, tb):
        self.conn.execute("ROLLBACK" if exc_type else "COMMIT")
        return False


def encode_x(x: Sequence[float] | None) -> str | None:
    """A decision vector as JSON text (exact float round trip)."""
    if x is None:
        return None
    return json.dumps([float(v) for v in x])


def decode_x(text: str | None) -> list[float] | None:
    """Inverse of :func:`encode_x`."""
    return None if text is None else [float(v) for v in json.loads(text)]


def make_row(analysis: str, task: str, n_splines: int, limits_pct: Sequence[float],
             level: int, seed: int, init: str, solver: str, n_points: int,
             outcome, created_at: float | None = None) -> dict:
    """A ``runs`` row from one :class:`~strongarm.solve.StartOutcome`.

    ``duration`` and ``objective`` are kept only when the solver converged (a failed
    solve's last iterate means nothing); ``x`` only for feasible rows.
    """
    label = outcome_of(outcome.converged, outcome.feasible)
    conv = outcome.converged
    return {
        "analysis": analysis, "task": task, "n_splines": int(n_splines),
        "limit1_pct": float(limits_pct[0]), "limit2_pct": float(limits_pct[1]),
        "level": int(level), "seed": int(seed), "start_index": int(outcome.index),
        "init": init, "solver": solver, "n_points": int(n_points), "outcome": label,
        "duration": float(outcome.duration) if conv else None,
        "objective": float(outcome.objective) if conv else None,
        "iterations": int(outcome.iterations), "wall_time_s": float(outcome.wall_time_s),
        "max_violation": float(outcome.max_violation) if conv else None,
        "status": str(outcome.status),
        "x": encode_x(outcome.x) if outcome.feasible else None,
        "created_at": time.time() if created_at is None else float(created_at),
    }
