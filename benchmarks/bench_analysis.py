"""Wall-clock time of the full first analysis (paper §3.2.4): 4 tasks x n = 2..10 x 100
starts = 3,600 optimisations, N = 100, at 50 % / 75 % of the static effort.

Usage::

    .venv/bin/python benchmarks/bench_analysis.py --jobs 2 [--out DIR] [--starts 100]

The output directory must be new (or empty) so that nothing is resumed. Prints the wall
time, the load average, the share of the machine's busy CPU time used by this run (the
rest was other processes), and the per-task, per-n table.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time


def _cpu_busy() -> tuple[float, float]:
    """(busy, total) jiffies of all CPUs from /proc/stat."""
    with open("/proc/stat") as f:
        vals = [float(v) for v in f.readline().split()[1:]]
    idle = vals[3] + (vals[4] if len(vals) > 4 else 0.0)
    return sum(vals) - idle, sum(vals)


def main(argv=None) -> int:
    from strongarm.analysis.first import FirstConfig, run_first

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", default=None, help="output directory (default: a new temp dir)")
    p.add_argument("--starts", type=int, default=100)
    p.add_argument("--splines", default="2-10")
    p.add_argument("--tasks", default="T1,T2,T3,T4")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    from strongarm.cli.analysis import parse_splines, parse_tasks

    out = args.out or tempfile.mkdtemp(prefix="strongarm-bench-first-")
    if os.path.exists(os.path.join(out, "analysis.sqlite")):
        print(f"{out} already has a database: use a new --out", file=sys.stderr)
        return 2
    cfg = FirstConfig(tasks=parse_tasks(args.tasks), splines=parse_splines(args.splines),
                      starts=args.starts)
    hz = os.sysconf("SC_CLK_TCK")
    load0 = os.getloadavg()
    busy0, _ = _cpu_busy()
    self0 = resource.getrusage(resource.RUSAGE_SELF)
    t0 = time.perf_counter()
    summary = run_first(out, cfg, jobs=args.jobs, progress=not args.no_progress)
    wall = time.perf_counter() - t0
    busy1, _ = _cpu_busy()
    load1 = os.getloadavg()
    self1 = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)  # the (joined) worker processes
    ours = (self1.ru_utime - self0.ru_utime + self1.ru_stime - self0.ru_stime
            + kids.ru_utime + kids.ru_stime)
    machine = (busy1 - busy0) / hz
    print(f"first analysis: {summary.units_run} optimisations, jobs={args.jobs}, "
          f"cores={os.cpu_count()}")
    print(f"WALL TIME {wall:.1f} s ({wall / 60:.1f} min)")
    print(f"load average at start {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}; at end "
          f"{load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    print(f"CPU time: this run {ours:.0f} s, whole machine busy {machine:.0f} s "
          f"({machine / wall:.2f} cores on average); other processes ~"
          f"{max(machine - ours, 0.0):.0f} s ({max(machine - ours, 0.0) / wall:.2f} cores)")
    print(f"outputs in {out}")
    import csv

    with open(os.path.join(out, "first.csv")) as f:
        rows = list(csv.DictReader(f))
    print(f"{'task':4} {'n':>3} {'success%':>8} {'min T':>8} {'mean T':>8} {'min/ref':>8} "
          f"{'min/paper':>9} {'cpu s':>7} {'wall s':>7}")
    for r in rows:
        print(f"{r['task']:4} {r['n_splines']:>3} {r['success_rate_pct']:>8} "
              f"{r['min_T_s']:>8} {r['mean_T_s']:>8} {r['min_T_ratio']:>8} "
              f"{r['min_T_over_paper']:>9} {float(r['cpu_time_s']):7.1f} "
              f"{float(r['wall_clock_s'] or 'nan'):7.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
