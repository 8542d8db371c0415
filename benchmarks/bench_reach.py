"""Reach on request: a direct ``solve`` of one level against the seeded second analysis.

For each case (task, n, level of paper Table 4), side by side in one run:

* ``direct``: ``strongarm.solve`` at that level with the default settings and
  ``--starts`` random starts (the level walk of :mod:`strongarm.planning.walk` takes
  over when the direct starts find nothing feasible); its wall time and whether it
  certified the level (and from which family of starts);
* ``analysis``: the seeded second analysis (``strongarm analysis second --init seeded``,
  the plain variant) on the refinement chain of n (e.g. 5, 10, 20 for n = 20), run from
  an empty directory; the wall time from its start until the row that certified the
  level for this n was written (the part of the run that reached the same level).

Usage::

    .venv/bin/python benchmarks/bench_reach.py [--cases T2:10:10,T4:10:12] [--starts 40]
                                               [--jobs 1] [--analysis-starts 10]

Cases are TASK:N:PERCENT (joint 1 in % of the static effort; joint 2 gets 1.5 x). The
issue's done-when table is T3:40:24,T2:40:10,T4:40:12,T1:40:16 (hours on 2 cores).
Prints the ratio direct / analysis (<= 1: the direct request takes no longer).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

DEFAULT_CASES = "T2:10:24,T4:10:20"


def _direct(task: str, n: int, pct: float, starts: int, jobs: int) -> dict:
    from strongarm import solve
    from strongarm.model.limits import Limits
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task

    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, (pct, 1.5 * pct))
    t0 = time.perf_counter()
    res = solve(robot, get_task(task), limits, n_splines=n, starts=starts, jobs=jobs)
    return {"wall": time.perf_counter() - t0, "success": bool(res.success),
            "family": res.seed_family, "walk": (res.get("walk") or {}).get("stopped")}


def _analysis(task: str, n: int, pct: float, starts: int, jobs: int) -> dict:
    from strongarm.analysis.second import SecondConfig, run_second
    from strongarm.analysis.store import Store
    from strongarm.model.paper import LEVELS_JOINT1
    from strongarm.planning.seeds import refinement_chain

    chain = tuple(refinement_chain(n))
    cfg = SecondConfig(tasks=(task,), splines=chain, starts=starts, variant="plain",
                       init="seeded")
    with tempfile.TemporaryDirectory(prefix="bench-reach-") as out:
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
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args()
    os.environ.setdefault("STRONGARM_CACHE", tempfile.mkdtemp(prefix="bench-reach-cache-"))
    print(f"cache {os.environ['STRONGARM_CACHE']}; load average {os.getloadavg()[0]:.2f}")
    print(f"{'case':<12} {'direct s':>9} {'ok':>3} {'family':<13} {'analysis s':>10} "
          f"{'ok':>3} {'ratio':>6}")
    for case in args.cases.split(","):
        task, n, pct = case.split(":")
        n, pct = int(n), float(pct)
        # the analysis first: it computes the baselines the direct request also reads
        # from the cache (each side pays them once; see docs/reach_walk.md)
        a = _analysis(task, n, pct, args.analysis_starts, args.jobs)
        d = _direct(task, n, pct, args.starts, args.jobs)
        ratio = (f"{d['wall'] / a['wall']:.2f}" if a["wall"] else "-")
        aw = f"{a['wall']:.1f}" if a["wall"] is not None else f">{a['total']:.0f}"
        print(f"{case:<12} {d['wall']:>9.1f} {'yes' if d['success'] else 'no':>3} "
              f"{str(d['family']):<13} {aw:>10} {'yes' if a['reached'] else 'no':>3} "
              f"{ratio:>6}", flush=True)
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
