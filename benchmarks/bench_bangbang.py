"""The time-optimal baseline before and after compiling and parallelising its direct stage.

For each of the paper's tasks at 50 %/75 % of static effort, `strongarm bangbang`'s
computation (64 guesses, mesh refinement, Bang-bang refinement, verification) runs
twice in this process, each from an empty cache (a fresh STRONGARM_CACHE per run, so the
"after" run pays its compilation):

  before   the previous pipeline: the direct NLP in CasADi's VM, guesses one by one;
  after    the default: the direct NLP compiled to C (task and limits as parameters,
           so one library serves every task), guesses in --jobs processes.

Printed: wall time, the minimum found, and the ratio before / after.

Usage: python benchmarks/bench_bangbang.py [--tasks T1,T2,T3,T4] [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", default="T1,T2,T3,T4")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--guesses", type=int, default=64)
    args = ap.parse_args()
    from strongarm.baselines.timeoptimal import solve_time_optimal
    from strongarm.model.limits import Limits
    from strongarm.model.request import Request
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task

    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, [50, 75])
    rows = []
    for name in args.tasks.split(","):
        out = {}
        for label, kw in (("before", {"compile": False, "jobs": 1}),
                          ("after", {"compile": True, "jobs": args.jobs})):
            cache = tempfile.mkdtemp(prefix="strongarm-bench-bb-")
            os.environ["STRONGARM_CACHE"] = cache  # empty: the compilation is timed too
            try:
                t0 = time.perf_counter()
                res = solve_time_optimal(Request(robot, get_task(name), limits),
                                         guesses=args.guesses, **kw)
                out[label] = (time.perf_counter() - t0, res.duration, res.success)
            finally:
                shutil.rmtree(cache, ignore_errors=True)
            print(name, label, *out[label], flush=True)
        rows.append((name, out))
    print()
    print(f"{args.guesses} guesses, 50 %/75 %, jobs {args.jobs} (after), empty caches")
    print(f"{'task':5} {'before s':>9} {'after s':>8} {'before/after':>12} "
          f"{'T before s':>11} {'T after s':>10}")
    for name, out in rows:
        b, a = out["before"], out["after"]
        print(f"{name:5} {b[0]:9.1f} {a[0]:8.1f} {b[0] / a[0]:12.2f} {b[1]:11.6f} "
              f"{a[1]:10.6f}")


if __name__ == "__main__":
    main()
