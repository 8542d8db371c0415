"""Reach on request: a direct ``solve`` of one level against the seeded second analysis.

For each case (task, n, level of paper Table 4), side by side in one run:

* ``direct``: ``strongarm.solve`` at that level with the default settings and
  ``--starts`` random starts (the level walk of :mod:`strongarm.planning.walk` takes
  over when the direct starts find nothing feasible), from an empty cache of its own
  (``STRONGARM_CACHE``: baselines and compiled kernels computed in the run); its wall
  time, whether it certified the level (and from which family of starts), how many of
  its starts were feasible (all of them, and the random ones), its T, and T over the
  time-optimal T at that level (``strongarm bangbang``: 64 guesses, computed after the
  request in another cache, not timed);
* ``analysis``: the seeded second analysis (``strongarm analysis second --init seeded``,
  the plain variant) on the refinement chain of n (e.g. 5, 10, 20 for n = 20), run from
  an empty directory; the wall time from its start until the row that certified the
  level for this n was written (the part of the run that reached the same level), in
  its own empty cache too. ``--no-analysis`` leaves it out (the done-when table only).

Usage::

    .venv/bin/python benchmarks/bench_reach.py [--cases T2:10:10,T4:10:12] [--starts 40]
                                               [--jobs 2] [--analysis-starts 10]
                                               [--no-analysis]

Cases are TASK:N:PERCENT (joint 1 in % of the static effort; joint 2 gets 1.5 x). The
issue's done-when table (issue 29) is T3:40:24,T2:40:10,T4:40:12,T1:40:16.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
import time

DEFAULT_CASES = "T2:10:24,T4:10:20"


@contextlib.contextmanager
def _empty_cache():
    """A new, empty STRONGARM_CACHE for the block (and the process memos cleared)."""
    from strongarm.planning import multistart, seeds

    seeds.clear_memo()
    multistart._CACHE.clear()
    old = os.environ.get("STRONGARM_CACHE")
    with tempfile.TemporaryDirectory(prefix="bench-reach-cache-") as d:
        os.environ["STRONGARM_CACHE"] = d
        try:
            yield d
        finally:
            if old is None:
                os.environ.pop("STRONGARM_CACHE", None)
            else:
                os.environ["STRONGARM_CACHE"] = old
            seeds.clear_memo()
            multistart._CACHE.clear()


def _direct(task: str, n: int, pct: float, starts: int, jobs: int) -> dict:
    from strongarm import solve
    from strongarm.model.limits import Limits
    from strongarm.model.request import Request
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task

    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, (pct, 1.5 * pct))
    with _empty_cache():
        t0 = time.perf_counter()
        res = solve(Request(robot, get_task(task), limits, n_splines=n), starts=starts,
                    jobs=jobs)
        wall = time.perf_counter() - t0
    return {"wall": wall, "success": bool(res.success), "family": res.seed_family,
            "walk": (res.get("walk") or {}).get("stopped"),
            "feasible": sum(bool(o.feasible) for o in res.starts), "tried": len(res.starts),
            "random": sum(bool(o.feasible) for o in res.starts if o.family == "random"),
            "T": float(res.duration) if res.success else float("nan")}


def _time_optimal(task: str, pct: float, jobs: int) -> float:
    """T of ``strongarm bangbang`` at the level (64 guesses, computed: not cached)."""
    from strongarm.baselines.cache import time_optimal
    from strongarm.model.limits import Limits
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task

    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, (pct, 1.5 * pct))
    with _empty_cache():
        data = time_optimal(robot, get_task(task), limits, guesses=64, use_cache=False,
                            jobs=jobs)
    # an unverified baseline is reported too, negative (printed with a '?'): the
    # Bang-bang verification can fail at such low levels (T2 at 10 %/15 %)
    if not data.get("duration"):
        return float("nan")
    return float(data["duration"]) * (1.0 if data.get("success") else -1.0)


def _analysis(task: str, n: int, pct: float, starts: int, jobs: int) -> dict:
    from strongarm.analysis.second import SecondConfig, run_second
    from strongarm.analysis.store import Store
    from strongarm.model.paper import LEVELS_JOINT1
    from strongarm.planning.seeds import refinement_chain

    chain = tuple(refinement_chain(n))
    cfg = SecondConfig(tasks=(task,), splines=chain, starts=starts, variant="plain",
                       init="seeded")
    with tempfile.TemporaryDirectory(prefix="bench-reach-") as out, _empty_cache():
        t0 = time.time()
        run_second(out, cfg, jobs=jobs, progress=False, write_outputs=False)
        total = time.time() - t0
        store = Store(out)
        try:
            rows = store.rows("second", {"task": task, "n_splines": n})
        finally:
            store.close()
    level = LEVELS_JOINT1.index(pct) if pct in LEVELS_JOINT1 else None
    hit = [r for r in rows if r["outcome"] == "feasible" and level is not None
           and r["level"] >= level]  # a level at or below the asked one
    first = min((r["created_at"] for r in hit), default=None)
    return {"wall": None if first is None else first - t0, "total": total,
            "reached": first is not None}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default=DEFAULT_CASES)
    ap.add_argument("--starts", type=int, default=40, help="random starts of the direct "
                                                            "request (default 40)")
    ap.add_argument("--analysis-starts", type=int, default=10,
                    help="failed starts after which the analysis stops a walk (default 10, "
                         "as docs/second_seeded.csv)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--no-analysis", action="store_true",
                    help="only the direct requests and their time-optimal T")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}; jobs {args.jobs}; every side from an "
          "empty cache of its own")
    print(f"{'case':<11} {'ok':>3} {'family':<13} {'feasible':>8} {'random':>6} "
          f"{'wall s':>7} {'T s':>8} {'T_opt s':>8} {'T/T_opt':>7} {'analysis s':>10} "
          f"{'ok':>3} {'load':>5}")
    for case in args.cases.split(","):
        task, n, pct = case.split(":")
        n, pct = int(n), float(pct)
        d = _direct(task, n, pct, args.starts, args.jobs)
        load = os.getloadavg()[0]
        t_opt = _time_optimal(task, pct, args.jobs)
        if args.no_analysis:
            a = {"wall": None, "total": float("nan"), "reached": None}
        else:
            a = _analysis(task, n, pct, args.analysis_starts, args.jobs)
        aw = (f"{a['wall']:.1f}" if a["wall"] is not None
              else "-" if a["reached"] is None else f">{a['total']:.0f}")
        ok = "-" if a["reached"] is None else "yes" if a["reached"] else "no"
        mark = "?" if t_opt < 0 else " "  # ?: the baseline did not pass its verification
        t_opt = abs(t_opt)
        print(f"{case:<11} {'yes' if d['success'] else 'no':>3} {str(d['family']):<13} "
              f"{d['feasible']:>3}/{d['tried']:<4} {d['random']:>6} {d['wall']:>7.1f} "
              f"{d['T']:>8.4f} {t_opt:>7.4f}{mark} {d['T'] / t_opt:>7.3f} {aw:>10} {ok:>3} "
              f"{load:>5.2f}", flush=True)
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
