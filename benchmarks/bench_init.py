"""Initialisations side by side: wall time per *verified* trajectory, and the best T.

For each of the paper's tasks (6 splines, 50 %/75 % of static effort, 100 random starts,
seed 0, --jobs 2) the same problem is solved three ways in this one process, one after
the other:

  seeded        the default: seeds fitted to the time-optimal and minimum-effort
                direct transcriptions and the solution on n/p splines, then the 100
                random starts (paper protocol);
  random        the paper's protocol only;
  continuation  the previous default: each random start solved at looser torque
                limits first (x2, x1.5, x1.2).

"per verified" is wall time / verified starts (a start is verified when it passes the
check between the points; the returned one is also forward-simulated). The problem's
point functions are compiled before the timed runs. The seeded runs read their direct
transcriptions from a cache filled before the timed runs; that
one-off cost per task and limits (time-optimal trajectory and minimum-effort bound,
cached on disk afterwards) is printed separately, and "per verified, incl. one-off"
adds it.

Usage: python benchmarks/bench_init.py [--starts 100] [--tasks T1,T2,T3,T4] [--splines 6]
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--starts", type=int, default=100)
    ap.add_argument("--tasks", default="T1,T2,T3,T4")
    ap.add_argument("--splines", type=int, default=6)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    cache = tempfile.mkdtemp(prefix="strongarm-bench-init-")
    os.environ["STRONGARM_CACHE"] = cache  # fresh: compile and transcription caches
    from strongarm.baselines import cache as baselines
    from strongarm.baselines.effortbound import DEFAULT_HORIZON
    from strongarm.model.limits import Limits
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task
    from strongarm.nlp.problem import TrajectoryProblem
    from strongarm.planning.planner import solve
    from strongarm.planning.seeds import clear_memo

    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, [50, 75])
    rows = []
    # one untimed solve first: the process's first pool, imports and solver set-up would
    # otherwise be charged to the first timed run
    solve(TrajectoryProblem(robot, get_task("T1"), limits, 2), starts=2 * args.jobs, seed=0,
          jobs=args.jobs, init="random")
    try:
        for name in args.tasks.split(","):
            task = get_task(name)
            t0 = time.perf_counter()
            bb = baselines.time_optimal(robot, task, limits, jobs=args.jobs)
            baselines.effort_bound(robot, task, limits, DEFAULT_HORIZON,
                                           jobs=args.jobs)
            one_off = time.perf_counter() - t0
            problem = TrajectoryProblem(robot, task, limits, args.splines)
            # compile the point functions before the timed runs: whichever init ran first
            # would otherwise pay the C compilation (an earlier version of this benchmark
            # charged it to "seeded")
            problem.pointwise()
            for init in ("seeded", "random", "continuation"):
                clear_memo()
                t0 = time.perf_counter()
                res = solve(problem, starts=args.starts, seed=0, jobs=args.jobs, init=init)
                wall = time.perf_counter() - t0
                ok = sum(o.feasible for o in res.starts)
                rows.append((name, init, len(res.starts), ok, res.duration if res.success
                             else float("nan"), res.duration / bb["duration"]
                             if res.success else float("nan"), res.seed_family, wall,
                             wall / ok if ok else float("inf"),
                             (wall + one_off) / ok if ok and init == "seeded" else None,
                             one_off if init == "seeded" else None))
                print(*rows[-1], flush=True)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    print()
    print(f"{args.splines} splines, 50 %/75 %, {args.starts} random starts, seed 0, "
          f"jobs {args.jobs}")
    print(f"{'task':5} {'init':13} {'starts':>6} {'verified':>8} {'best T s':>9} "
          f"{'T/T_opt':>7} {'winner':>12} {'wall s':>7} {'ms/verified':>11} "
          f"{'incl. one-off':>13} {'one-off s':>9}")
    for r in rows:
        extra = (f"{1000 * r[9]:13.0f} {r[10]:9.1f}" if r[9] is not None else "")
        print(f"{r[0]:5} {r[1]:13} {r[2]:6d} {r[3]:8d} {r[4]:9.5f} {r[5]:7.4f} "
              f"{str(r[6]):>12} {r[7]:7.1f} {1000 * r[8]:11.0f} {extra}")
    by = {(r[0], r[1]): r[8] for r in rows}
    for name in args.tasks.split(","):
        s, c = by[(name, "seeded")], by[(name, "continuation")]
        print(f"{name}: seeded / continuation per verified trajectory = "
              f"{s / c if np.isfinite(c) else float('nan'):.2f}")


if __name__ == "__main__":
    main()
