"""MotionBenchMaker: the heaviest payload, first valid problem of each scenario, warm.

Each problem is posed as :mod:`bench_mbm` poses it (the Panda, libfranka's limits by
default, margin 0); in one process per scenario it is solved once (warm-up: the world and
the kernels), then ``sa.max_payload(request)`` (the ``path`` method's defaults, resolution
1 %) is timed. Printed per scenario: the certified mass (kg), the wall time (s), the probes,
and what the end postures hold at rest (kg; no plan from rest to rest carries more).

Usage::

    python benchmarks/bench_mbm_payload.py --problems DIR [--only box,cage]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCENARIOS = ("bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick",
             "table_under_pick")


def one(problems: Path, scenario: str) -> str:
    """The row of ``scenario`` (run in this process)."""
    sys.path.insert(0, str(HERE))
    import bench_mbm as B

    import strongarm as sa
    from strongarm.questions.capacity import end_capacity
    from strongarm.questions.payload import request_inputs

    valid = [(num, req, scene) for _, num, req, scene in B.problems(problems, {scenario}, 1,
                                                                      10**6)
             if not B.validity(req, scene, 3.0)[0]]
    if not valid:
        return f"{scenario:<18} no valid problem"
    num, req, scene = valid[0]
    request = sa.load_spec(B._spec(Path(tempfile.mkdtemp()), req, scene, 3.0)).request()
    sa.solve(request)  # warm-up, not timed
    B._kernels_built()
    robot, task, limits, _, _ = request_inputs(request)
    top = end_capacity(robot, task, limits)[0]
    t0 = time.perf_counter()
    ans = sa.max_payload(request)
    wall = time.perf_counter() - t0
    ok = ans.trajectory is not None and ans.trajectory.success
    word = "certified" if ok else "FAILED"
    return (f"{scenario:<18}{num:>4}  {ans.max_payload_kg:8.4f} kg  {word:<10}"
            f"{wall:7.2f} s  {len(ans.probes):>3} probes  ends hold {top:.4f} kg "
            f"({ans.max_payload_kg / top:.4f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", required=True, type=Path)
    ap.add_argument("--only", default="", help="comma-separated scenarios (default: all)")
    ap.add_argument("--scenario", default=None, help=argparse.SUPPRESS)  # one, in a child
    args = ap.parse_args()
    if args.scenario:
        print(one(args.problems, args.scenario), flush=True)
        return
    print(f"{'scenario':<18}{'#':>4}  {'payload':>11}  {'':<10}{'wall':>9}")
    for sc in [s for s in args.only.split(",") if s] or SCENARIOS:
        out = subprocess.run([sys.executable, __file__, "--problems", str(args.problems),
                              "--scenario", sc], capture_output=True, text=True, timeout=900)
        print(out.stdout.strip() or f"{sc}: {out.stderr.strip()[-300:]}", flush=True)


if __name__ == "__main__":
    main()
