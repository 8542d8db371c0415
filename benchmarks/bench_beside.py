"""The default NLP's first start beside the paths (``jobs=2``) or after them (``jobs=1``).

Each valid MotionBenchMaker problem of ``--problems DIR`` in range, posed as
:mod:`bench_mbm` poses it (the Panda, ``--mass`` kg at ``panda_hand_tcp``, libfranka's
profile, default settings otherwise), is planned warm in this one process twice: with
``jobs=1`` (start 0 of the default NLP after the paths and their timing, in this process)
and with ``jobs=2`` (start 0 in a worker forked at the request's start, beside them), in
alternating order so that both see the same machine. Printed: per problem the wall time (s)
and T (s) of each; then the medians, the median ratio of walls and the problems whose T
differ (the NLP is bounded by time, so a start that ends at its deadline may differ).

Usage::

    python benchmarks/bench_beside.py --problems /tmp/mbm/problems [--only box,cage]
        [--first 1 --last 20] [--mass 3] [--csv docs/bench/beside.csv]

Run it on a quiet machine: the worker's gain is a core nothing else uses.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from bench_mbm import _kernels_built, _spec, problems, validity


def _plan(spec, jobs: int) -> tuple[float, float, bool, bool]:
    import strongarm as sa

    t0 = time.perf_counter()
    res = sa.solve(sa.Request(spec.robot, spec.task, spec.limits, scene=spec.scene), jobs=jobs)
    wall = time.perf_counter() - t0
    beside = bool((res.get("anytime") or {}).get("nlp_beside_paths"))
    return wall, (res.duration if res.success else float("nan")), res.success, beside


def main() -> None:
    import strongarm as sa

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", required=True, type=Path)
    ap.add_argument("--only", default="")
    ap.add_argument("--first", type=int, default=1)
    ap.add_argument("--last", type=int, default=10**6)
    ap.add_argument("--mass", type=float, default=3.0, help="payload (kg)")
    ap.add_argument("--csv", type=Path, default=None)
    args = ap.parse_args()
    only = set(args.only.split(",")) - {""}
    work = Path(tempfile.mkdtemp(prefix="bench-beside-"))
    rows, warm = [], False
    print(f"load {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores", flush=True)
    for k, (scenario, num, req, scene) in enumerate(problems(args.problems, only, args.first,
                                                              args.last)):
        if validity(req, scene, args.mass)[0]:
            continue
        spec = sa.load_spec(_spec(work, req, scene, args.mass))
        if not warm:  # warm-up: kernels compiled and loaded, not counted
            _plan(spec, 1)
            _kernels_built()
            _plan(spec, 2)
            warm = True
        order = (1, 2) if k % 2 == 0 else (2, 1)
        out = {jobs: _plan(spec, jobs) for jobs in order}
        row = {"scenario": scenario, "problem": num,
               "wall_1": out[1][0], "T_1": out[1][1], "wall_2": out[2][0], "T_2": out[2][1],
               "beside": out[2][3]}
        rows.append(row)
        print(f"{scenario}/{num}: jobs=1 {out[1][0]:.2f} s T {out[1][1]:.4f} | jobs=2 "
              f"{out[2][0]:.2f} s T {out[2][1]:.4f} (beside: {out[2][3]})", flush=True)
        if args.csv:
            new = not args.csv.exists()
            with args.csv.open("a", newline="") as f:
                w = csv.DictWriter(f, list(row))
                if new:
                    w.writeheader()
                w.writerow(row)
    if not rows:
        sys.exit("no valid problem in range")
    med = statistics.median
    ratio = med(r["wall_2"] / r["wall_1"] for r in rows)
    differ = [r for r in rows if not (abs(r["T_1"] - r["T_2"]) <= 1e-9 * r["T_1"])]
    print(f"{len(rows)} problems; wall median jobs=1 {med(r['wall_1'] for r in rows):.2f} s, "
          f"jobs=2 {med(r['wall_2'] for r in rows):.2f} s; median ratio {ratio:.3f}; "
          f"T median {med(r['T_1'] for r in rows):.4f} / {med(r['T_2'] for r in rows):.4f} s; "
          f"T differs on {len(differ)} (shorter with jobs=2 on "
          f"{sum(r['T_2'] < r['T_1'] for r in differ)}); load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
