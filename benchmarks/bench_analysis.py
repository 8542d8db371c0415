"""Wall-clock time of the full first analysis (paper §3.2.4): 4 tasks x n = 2..10 x 100
starts = 3,600 optimisations, N = 100, at 50 % / 75 % of the static effort.

Usage::

    .venv/bin/python benchmarks/bench_analysis.py --jobs 2 [--out DIR] [--starts 100]
    .venv/bin/python benchmarks/bench_analysis.py --empty-cache --against main

The output directory must be new (or empty) so that nothing is resumed. Prints the wall
time, the load average, the share of the machine's busy CPU time used by this run (the
rest was other processes), and the per-task, per-n table. ``--empty-cache`` runs from a
new ``STRONGARM_CACHE`` (compiled libraries, time-optimal baselines and effort bounds all
computed), and lists the effort bounds it computed. ``--against REV`` runs git revision
REV (a temporary worktree) first and this checkout second, in one run with the same
options, then compares their rows (feasible share and min T).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _cpu_busy() -> tuple[float, float]:
    """(busy, total) jiffies of all CPUs from /proc/stat."""
    with open("/proc/stat") as f:
        vals = [float(v) for v in f.readline().split()[1:]]
    idle = vals[3] + (vals[4] if len(vals) > 4 else 0.0)
    return sum(vals) - idle, sum(vals)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", default=None, help="output directory (default: a new temp dir)")
    p.add_argument("--starts", type=int, default=100)
    p.add_argument("--splines", default="2-10")
    p.add_argument("--tasks", default="T1,T2,T3,T4")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--empty-cache", action="store_true",
                   help="run from a new, empty STRONGARM_CACHE")
    p.add_argument("--against", metavar="REV", default=None,
                   help="also run git revision REV (first), and compare the rows")
    return p


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.against:
        return _against(args)
    if args.empty_cache:
        os.environ["STRONGARM_CACHE"] = tempfile.mkdtemp(prefix="strongarm-bench-cache-")
    from strongarm.analysis.first import FirstConfig, run_first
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
    if args.empty_cache:
        _print_bounds(Path(os.environ["STRONGARM_CACHE"]) / "effort")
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


def _print_bounds(folder: Path) -> None:
    """The effort bounds a run computed (scale of the unit limits, T s, its wall time s)."""
    for path in sorted(folder.glob("*.json")):
        d = json.loads(path.read_text())
        print(f"EFFORT BOUND {d['task'].get('name', '?')}: s {d['limit_scale']:.6f} of the "
              f"unit limits, T {d['duration']:.4f} s, success {d['success']}, "
              f"{len(d['guesses'])} guesses, wall {d['wall_time_s']:.1f} s")


def _against(args) -> int:
    """Run revision ``args.against`` then this checkout, each in its own process with
    the same options, and compare their rows."""
    base = Path(tempfile.mkdtemp(prefix="strongarm-bench-rev-"))
    tree = base / "tree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree),
                    args.against], check=True, capture_output=True)
    passed = ["--jobs", str(args.jobs), "--starts", str(args.starts), "--splines",
              args.splines, "--tasks", args.tasks, "--no-progress"]
    passed += ["--empty-cache"] if args.empty_cache else []
    tables = {}
    try:
        for label, src in ((args.against, tree / "src"), ("this checkout", ROOT / "src")):
            out = base / f"out-{len(tables)}"
            print(f"=== {label} ({src})", flush=True)
            env = dict(os.environ, PYTHONPATH=str(src))
            subprocess.run([sys.executable, __file__, "--out", str(out), *passed], env=env,
                           check=True)
            with open(out / "first.csv") as f:
                tables[label] = {(r["task"], r["n_splines"]): r for r in csv.DictReader(f)}
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                       capture_output=True)
    old, new = tables.values()
    print(f"=== rows: {args.against} -> this checkout (feasible of starts, min T s)")
    worse = 0
    for k, a in old.items():
        b = new.get(k, {})
        ta, tb = a.get("min_T_s") or "", b.get("min_T_s") or ""
        flag = ""
        if int(b.get("feasible") or 0) < int(a["feasible"]):
            flag += " FEWER FEASIBLE"
        if ta and (not tb or abs(float(tb) / float(ta) - 1) > 0.01):
            flag += " MIN T OFF BY > 1 %"
        worse += bool(flag)
        fa, fb = f"{a['feasible']}/{a['starts']}", f"{b.get('feasible')}/{b.get('starts')}"
        print(f"{k[0]:4} {k[1]:>3} {fa:>8} {fb:>8} {ta:>9} {tb:>9}{flag}")
    print(f"{worse} rows worse")
    return 0


if __name__ == "__main__":
    sys.exit(main())
