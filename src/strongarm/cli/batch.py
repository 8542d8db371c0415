"""``strongarm batch DIR --out OUT``: plan a folder of requests, resumably.

The engine is :func:`strongarm.analysis.batch.solve_batch`; this module only reads the
options, checks them before any work and prints the summary table (rich).
"""

from __future__ import annotations

import os
import sys

from ._args import (
    EXIT_BAD_INPUT,
    EXIT_NOT_FOUND,
    InputError,
    add_answer_args,
    positive_int,
    time_limit_of,
)

LISTED = 50  # rows listed in the table; beyond, only those not certified
RULE = ("exit code: 0 if every request is certified; 1 if some valid requests have no "
        "verified trajectory; 2 if some request files are bad input (each recorded with "
        "its message; the batch goes on) or the options are (nothing planned); 3 if a "
        "request met an internal error (its row says which; the next run retries it); "
        "the highest that applies. 130: interrupted, every answer written is kept")


def register(sub) -> None:
    p = sub.add_parser(
        "batch", help="plan a folder of requests (resumable, local or on Dask)",
        description="Plan every request file of DIR (not its sub-folders): TOML specs "
                    "(*.toml, as strongarm solve SPEC reads them, [solve] included) and "
                    "JSON requests (*.json, format strongarm.request/1: sa.Request."
                    "to_json). Each answer, the result document strongarm.trajectory/1 "
                    "as strongarm solve --out writes it, is written atomically as "
                    "OUT/<name>.json, then its row (outcome, T in s, wall time in s, "
                    "message) into the index OUT/batch.sqlite. A bad request file is a "
                    "row naming what is wrong, no answer file. Re-running with the same "
                    "options skips every request whose file has not changed.",
        epilog=RULE)
    p.add_argument("dir", metavar="DIR", help="the folder of request files")
    p.add_argument("--out", required=True, metavar="OUT",
                   help="output directory (made if missing, in an existing parent; not DIR)")
    add_answer_args(p, "each request", "each answer")
    p.add_argument("--seed", type=int, default=None,
                   help="random seed of every request (default: a spec's [solve] seed, "
                        "else 0)")
    p.add_argument("--starts", type=int, default=None,
                   help="random starts of every request (default: a spec's [solve] starts, "
                        "else strongarm solve's)")
    p.add_argument("--jobs", type=int, default=None,
                   help="local worker processes, one request each at a time (default: "
                        "cores; 1: this process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="plan on a Dask cluster (e.g. tcp://127.0.0.1:8786) instead; its "
                        "workers must see DIR at the same path for specs (one thread each: "
                        "dask worker ADDRESS --nthreads 1)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_batch)


def cmd_batch(args) -> int:
    from ..analysis.batch import solve_batch
    from ..files.outputs import check_output

    time_limit = time_limit_of(args.time_limit)
    if args.seed is not None:
        positive_int("--seed", args.seed, 0)
    if args.starts is not None:
        positive_int("--starts", args.starts)
    positive_int("--samples", args.samples, 2)
    jobs = positive_int("--jobs", args.jobs) if args.jobs is not None else None
    scheduler = None
    if args.scheduler is not None:
        scheduler = args.scheduler.strip()
        if not scheduler:
            raise InputError("--scheduler: empty address (e.g. tcp://127.0.0.1:8786)")
    if not os.path.isdir(args.dir):
        raise InputError(f"DIR: {args.dir!r} is not a directory")
    _no_file_above(args.out)
    check_output(args.out, "--out", kind="directory", required=True)
    if os.path.isdir(args.out) and os.path.samefile(args.dir, args.out):
        raise InputError(f"--out {args.out!r} is DIR: its answers (*.json) would be read "
                         "as requests; give another directory")
    from .._pool import WorkerError
    from . import EXIT_INTERNAL

    try:
        summary = solve_batch(args.dir, args.out, time_limit=time_limit,
                              improve=args.improve, seed=args.seed, starts=args.starts,
                              samples=args.samples, jobs=jobs, scheduler=scheduler,
                              progress=not args.no_progress)
    except WorkerError as err:  # a worker killed (out of memory, kill -9): say so, once
        print(f"strongarm batch: {err}; every answer written is kept and a re-run "
              "resumes", file=sys.stderr)
        return EXIT_INTERNAL
    print_summary(summary)
    return exit_code(summary)


def _no_file_above(out: str) -> None:
    """Refuse an ``--out`` inside a path that is a file, naming the file."""
    path = os.path.dirname(os.path.abspath(out))
    while path and not os.path.exists(path):
        path = os.path.dirname(path)
    if path and not os.path.isdir(path):
        raise InputError(f"--out {out!r}: {path!r} is a file, not a directory")


def exit_code(summary) -> int:
    """The batch's exit code (:data:`RULE`)."""
    from . import EXIT_INTERNAL

    if summary.count("error"):
        return EXIT_INTERNAL
    if summary.count("bad-input"):
        return EXIT_BAD_INPUT
    return EXIT_NOT_FOUND if summary.count("not-found") else 0


OUTCOME_TEXT = {"certified": "certified", "not-found": "no verified trajectory",
                "bad-input": "bad input", "error": "internal error"}


def print_summary(summary, file=None) -> None:
    """The table of every request (beyond :data:`LISTED`, those not certified) and the
    counts."""
    from rich.console import Console
    from rich.table import Table

    file = file or sys.stdout
    wide = None if file.isatty() else 160  # a log keeps whole messages on a line
    console = Console(file=file, highlight=False, soft_wrap=False, width=wide)
    rows = summary.rows if len(summary.rows) <= LISTED else \
        [r for r in summary.rows if r.outcome != "certified"][:LISTED]
    table = Table(title=f"strongarm batch: {len(summary.rows)} requests")
    for col, justify in (("request", "left"), ("outcome", "left"), ("T (s)", "right"),
                         ("wall (s)", "right"), ("message", "left")):
        table.add_column(col, justify=justify, overflow="fold")
    for r in rows:
        table.add_row(r.name, OUTCOME_TEXT[r.outcome],
                      "" if r.duration is None else f"{r.duration:.6g}",
                      "" if r.wall_time_s is None else f"{r.wall_time_s:.2f}",
                      "" if r.outcome == "certified" else r.message)
    console.print(table)
    counts = ", ".join(f"{summary.count(k)} {v}" for k, v in OUTCOME_TEXT.items()
                       if summary.count(k) or k == "certified")
    unlisted = len(summary.rows) - len(rows)
    console.print(f"{counts}; {summary.ran} planned now, {summary.skipped} already done; "
                  f"{summary.wall_time_s:.1f} s"
                  + (f" ({unlisted} rows not listed: see the index)" if unlisted else ""))
    console.print(f"  answers              {os.path.join(summary.out, '<name>.json')}")
    console.print(f"  index                {os.path.join(summary.out, 'batch.sqlite')}")
