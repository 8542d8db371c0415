"""``strongarm analysis first|second|plot``: the paper's analyses from the command line.

Every optimisation is committed to ``DIR/analysis.sqlite`` as it finishes, so an
interrupted run (Ctrl-C, or even ``kill -9``) keeps its finished rows and a re-run with
the same options resumes where it stopped.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence

from ._args import MAXIMA, positive_int


def parse_tasks(text: str) -> tuple[str, ...]:
    """``"T1,T2"`` -> ``("T1", "T2")`` (validated later by the analysis config)."""
    names = tuple(t for t in text.replace(",", " ").split() if t)
    if not names:
        raise ValueError("--tasks: no task given (e.g. --tasks T1,T2)")
    return names


def parse_splines(text: str) -> tuple[int, ...]:
    """``"2-10"``, ``"6"`` or ``"2,4,6"`` -> numbers of splines (integers >= 2)."""
    out: list[int] = []
    for part in text.replace(",", " ").split():
        try:
            if "-" in part.strip("-"):
                a, b = part.split("-", 1)
                lo, hi = int(a), int(b)
                if hi < lo:
                    raise ValueError(f"--splines: empty range {part!r}")
                if hi > MAXIMA["--splines"]:
                    raise ValueError(f"--splines: at most 100 values, each at most "
                                     f"{MAXIMA['--splines']}, got {text!r}")
                out.extend(range(lo, hi + 1))
            else:
                out.append(int(part))
        except ValueError as err:
            if str(err).startswith("--splines"):
                raise
            raise ValueError(f"--splines: expected an integer or a range like 2-10, got "
                             f"{part!r}") from None
    if not out:
        raise ValueError("--splines: no value given (e.g. --splines 2-10)")
    if any(n < 2 for n in out):
        raise ValueError(f"--splines: numbers of splines must be integers >= 2, got {text!r}")
    if max(out) > MAXIMA["--splines"] or len(out) > 100:
        raise ValueError(f"--splines: at most 100 values, each at most {MAXIMA['--splines']}, "
                         f"got {text!r}")
    return tuple(out)


def parse_limits_pct(tokens: Sequence[str]) -> tuple[float, float]:
    """``["50%", "75%"]`` -> ``(50.0, 75.0)`` (percent of the static effort)."""
    if len(tokens) != 2:
        raise ValueError(f"--limits needs 2 values (joints 1 and 2, % of static effort), "
                         f"got {len(tokens)}: {' '.join(tokens)}")
    if not all(t.strip().endswith("%") for t in tokens):
        raise ValueError(f"--limits: give percentages of the static effort with a % sign "
                         f"(e.g. 50% 75%), got {' '.join(tokens)}")
    try:
        vals = tuple(float(t.strip().rstrip("%")) for t in tokens)
    except ValueError:
        raise ValueError(f"--limits: not a percentage in {' '.join(tokens)}") from None
    if not all(0 < v < float("inf") for v in vals):
        raise ValueError(f"--limits must be finite percentages > 0, got {' '.join(tokens)}")
    return vals[0], vals[1]


def _jobs(args) -> int:
    from ..planning.multistart import default_jobs

    if args.jobs is None:
        return default_jobs()
    return positive_int("--jobs", args.jobs)


def _sizes(args) -> None:
    positive_int("--seed", args.seed, 0)
    if args.starts is not None:
        positive_int("--starts", args.starts)
    if args.points is not None:
        positive_int("--points", args.points, 2)


def _check_out(path: str) -> str:
    from ..files.outputs import check_output

    check_output(path, "--out", kind="directory", required=True)
    return path


def _made(path: str) -> str:
    """The output directory, made now: one the file system refuses is bad input."""
    from ..files.outputs import make_directory

    make_directory(path, "--out")
    return path


def _scheduler(args) -> str | None:
    if args.scheduler is None:
        return None
    if not args.scheduler.strip():
        raise ValueError("--scheduler: empty address (e.g. tcp://127.0.0.1:8786)")
    return args.scheduler.strip()


def _report(summary, out: str, files: Sequence[str]) -> None:
    print(f"{summary.units_run} optimisations run, {summary.rows_written} rows written, "
          f"{summary.rows_skipped} already done; {summary.wall_time_s:.1f} s")
    for f in files:
        p = os.path.join(out, f)
        if os.path.exists(p):
            print(f"  {p}")


def cmd_first(args) -> int:
    """``strongarm analysis first``."""
    from ..analysis.first import FirstConfig, run_first

    _sizes(args)
    cfg = FirstConfig(tasks=parse_tasks(args.tasks), splines=parse_splines(args.splines),
                      starts=args.starts if args.starts is not None else 100,
                      limits_pct=parse_limits_pct(args.limits), seed=args.seed,
                      n_points=args.points, solver=args.solver, init=args.init,
                      reference=args.reference)
    out, jobs, sched = _check_out(args.out), _jobs(args), _scheduler(args)
    s = run_first(_made(out), cfg, jobs=jobs, scheduler=sched, progress=not args.no_progress)
    _report(s, out, ("analysis.sqlite", "first.csv", "fig4.png"))
    return 0


def cmd_second(args) -> int:
    """``strongarm analysis second``."""
    from ..analysis.second import SecondConfig, run_second

    _sizes(args)
    cfg = SecondConfig(tasks=parse_tasks(args.tasks), splines=parse_splines(args.splines),
                       starts=args.starts if args.starts is not None else 200,
                       seed=args.seed, n_points=args.points, solver=args.solver,
                       init=args.init, variant=args.variant,
                       **({} if args.horizon is None else {"horizon": args.horizon}))
    out, jobs, sched = _check_out(args.out), _jobs(args), _scheduler(args)
    s = run_second(_made(out), cfg, jobs=jobs, scheduler=sched, progress=not args.no_progress)
    _report(s, out, ("analysis.sqlite", "second.csv", "fig6.png"))
    return 0


def cmd_plot(args) -> int:
    """``strongarm analysis plot DIR``."""
    from ..analysis.figures import plot_all

    if not os.path.isdir(args.dir):
        raise ValueError(f"DIR: {args.dir!r} is not a directory")
    for p in plot_all(args.dir):
        print(p)
    return 0


def _common(p: argparse.ArgumentParser, starts_help: str) -> None:
    p.add_argument("--out", required=True, help="output directory (database, CSV, figure)")
    p.add_argument("--tasks", default="T1,T2,T3,T4", help="tasks, comma separated "
                                                          "(default T1,T2,T3,T4)")
    p.add_argument("--splines", default="2-10",
                   help="numbers of splines per joint: 6, 2-10 or 2,4,6 (default 2-10)")
    p.add_argument("--starts", type=int, default=None, help=starts_help)
    p.add_argument("--seed", type=int, default=0,
                   help="seed; start i uses default_rng([seed, i]) (default 0)")
    p.add_argument("--points", type=int, default=None,
                   help="N, constraint points on [0, T] (default: 100 up to 10 splines, 10 "
                        "per spline beyond)")
    p.add_argument("--solver", choices=("sqp", "ipopt", "casadi-sqp"), default="sqp",
                   help="NLP solver (default sqp; see README, 'Solvers')")
    p.add_argument("--init", choices=("seeded", "random", "continuation"), default="seeded",
                   help="seeded (default): seeded starts (fitted to direct transcriptions, "
                        "refined from fewer splines), then the paper's random starts; "
                        "random: the paper's protocol; continuation: each random guess "
                        "solved first at looser torque limits")
    p.add_argument("--jobs", type=int, default=None,
                   help="local worker processes (default: cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on a Dask cluster (e.g. tcp://127.0.0.1:8786) instead")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def register(subparsers) -> None:
    """Add ``analysis`` with sub-commands ``first``, ``second`` and ``plot``."""
    a = subparsers.add_parser(
        "analysis", help="the paper's first and second analyses (resumable)",
        description="Gallant & Gosselin (2016) §3.2.4-3.3: the first analysis (Fig. 4) "
                    "and the second analysis (Table 4, Fig. 6). One database row per "
                    "optimisation; re-running resumes.")
    sub = a.add_subparsers(dest="analysis_command", required=True)
    f = sub.add_parser("first", help="success rate and T vs time-optimal (Fig. 4)")
    _common(f, "random starts per task and n (default 100)")
    f.add_argument("--limits", nargs="+", default=["50%", "75%"], metavar="L",
                   help="torque limits of joints 1 and 2, %% of static effort "
                        "(default 50%% 75%%)")
    f.add_argument("--reference", choices=("computed", "paper"), default="computed",
                   help="time-optimal T: computed by strongarm.baselines.timeoptimal (default; the "
                        "paper's values if it fails) or the paper's 0.7/0.64/0.9/0.85 s")
    f.set_defaults(func=cmd_first)
    s = sub.add_parser("second", help="lowest torque limits reached (Table 4, Fig. 6)")
    from ..planning.budget import Budget

    _common(s, "failed random starts per level before stopping (default 200); with "
               "--init seeded it also sizes the minimum-effort bound the seeds start from "
               f"({Budget.full().bound_guesses} guesses per 100; computed from "
               f"{Budget.bound_from()} on, else only read from the cache)")
    s.add_argument("--variant", choices=("both", "plain", "continuation"), default="both",
                   help="plain: random starts (paper); continuation: warm start from the "
                        "previous level first; both (default)")
    s.add_argument("--horizon", type=float, default=None,
                   help="seeded: longest T of the minimum-effort seeds, s (default 5)")
    s.set_defaults(func=cmd_second)
    p = sub.add_parser("plot", help="redraw every CSV and figure from DIR's database")
    p.add_argument("dir", metavar="DIR")
    p.set_defaults(func=cmd_plot)
