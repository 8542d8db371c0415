"""CPU time of the minimum-effort bound, one bound per process, from an empty cache.

Usage::

    .venv/bin/python benchmarks/bench_effort_bound.py [--tasks T1,T2,T3,T4] \
        [--horizon 5] [--limits 50 75] [--guesses 32] [--against REV]

Each bound is :func:`strongarm.baselines.effortbound.solve_effort_bound` of the built-in
RR arm on one task, at the limits divided by their largest magnitude (as the cache
stores it), with the default guesses, one job, in its own process with a new
``STRONGARM_CACHE`` per revision (so the first bound of a revision compiles its NLP
libraries: the compiler's CPU time is counted apart). ``--against REV`` runs git
revision REV (a temporary worktree) too, alternating REV and this checkout task by task,
and prints both side by side. Prints the load average before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def one(task: str, horizon: float, limits: list[float], guesses: int) -> dict:
    """Compute one bound here: its scale (of the unit limits), T (s), CPU (s)."""
    import strongarm as sa
    from strongarm.baselines.cache import unit_limits
    from strongarm.baselines.effortbound import solve_effort_bound
    from strongarm.model.limits import Limits
    from strongarm.model.robots.planar import PlanarRR
    from strongarm.model.task import get_task

    robot = PlanarRR()
    _, unit = unit_limits(Limits.percent_of_static(robot, limits))
    c0, w0 = time.process_time(), time.perf_counter()
    res = solve_effort_bound(sa.Request(robot, get_task(task), unit, max_duration=horizon),
                             guesses=guesses, jobs=1)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return {"task": task, "limit_scale": float(res.limit_scale),
            "duration": float(res.duration), "success": bool(res.success),
            "max_defect": float(res.max_defect), "cpu_s": time.process_time() - c0,
            "compiler_cpu_s": kids.ru_utime + kids.ru_stime,
            "wall_s": time.perf_counter() - w0,
            "iterations": sum(g["iterations"] for g in res.guesses)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", default="T1,T2,T3,T4")
    p.add_argument("--horizon", type=float, default=5.0, help="max_duration (s)")
    p.add_argument("--limits", type=float, nargs=2, default=[50.0, 75.0],
                   help="torque limits, %% of static effort (only their shape matters)")
    p.add_argument("--guesses", type=int, default=32, help="guesses per bound (default 32)")
    p.add_argument("--against", metavar="REV", default=None)
    p.add_argument("--one", default=None, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.one:
        print(json.dumps(one(args.one, args.horizon, args.limits, args.guesses)))
        return 0
    base = Path(tempfile.mkdtemp(prefix="strongarm-bench-bound-"))
    trees = []
    if args.against:
        tree = base / "tree"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree),
                        args.against], check=True, capture_output=True)
        trees.append((args.against, tree / "src"))
    trees.append(("this checkout", ROOT / "src"))
    print(f"load average at start {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(f"{'task':4} {'code':>14} {'s (unit)':>10} {'T s':>7} {'ok':>5} {'defect':>8} "
          f"{'iters':>6} {'cpu s':>7} {'cc cpu s':>8} {'wall s':>7}")
    try:
        for task in args.tasks.split(","):
            for k, (label, src) in enumerate(trees):
                env = dict(os.environ, PYTHONPATH=str(src),
                           STRONGARM_CACHE=str(base / f"cache-{k}"))
                out = subprocess.run(
                    [sys.executable, __file__, "--one", task, "--horizon", str(args.horizon),
                     "--limits", *map(str, args.limits), "--guesses", str(args.guesses)],
                    env=env, check=True,
                    capture_output=True, text=True).stdout
                r = json.loads(out.strip().splitlines()[-1])
                print(f"{task:4} {label[:14]:>14} {r['limit_scale']:10.6f} "
                      f"{r['duration']:7.4f} {r['success']!s:>5} {r['max_defect']:8.1e} "
                      f"{r['iterations']:6d} {r['cpu_s']:7.1f} {r['compiler_cpu_s']:8.1f} "
                      f"{r['wall_s']:7.1f}", flush=True)
    finally:
        if args.against:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(base / "tree")], capture_output=True)
    print(f"load average at end {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
