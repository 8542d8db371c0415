"""The cost of a scene: the UR5 example with and without its scene, side by side.

``examples/ur5_payload.toml`` (4 splines, 60 points, seed 0, the default ``--init seeded``:
continuation starts from random knots without a scene, starts from collision-free paths
with one) is solved in this one process three ways:

  no scene        the problem as before issue 19 (nothing checked against the world);
  self only       the arm against its own links (what ``strongarm solve`` does by default
                  for a URDF arm with collision geometry);
  pedestal scene  the example's [scene]: floor, pedestal and self-collision.

For each: the one-off cost of building and compiling the NLP's point functions (cached
on disk by their C source afterwards), then the wall time of the solve itself, per start
and per verified start, how many starts were verified, the best T and, with a scene, the
certified clearance and the time the certificate took. The three are compiled before any
is timed.

Usage: python benchmarks/bench_scene.py [--starts 8] [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    os.environ.setdefault("STRONGARM_CACHE", tempfile.mkdtemp(prefix="strongarm-bench-scene-"))
    import strongarm as sa
    from strongarm.certify.clearance import check_clearance
    from strongarm.nlp.options import ProblemOptions
    from strongarm.nlp.problem import TrajectoryProblem

    spec = sa.load_spec(ROOT / "examples" / "ur5_payload.toml")
    opts = ProblemOptions(n_points=spec.solve.get("points"),
                          max_duration=spec.solve.get("max_duration", 10.0))
    splines = int(str(spec.solve.get("splines", 4)).split(",")[0])
    cases = [("no scene", None), ("self only", sa.Scene()), ("pedestal scene", spec.scene)]
    problems = []
    for label, scene in cases:
        t0 = time.perf_counter()
        pb = TrajectoryProblem(spec.robot, spec.task, spec.limits, splines,
                               replace(opts, scene=scene))
        pb.pointwise()  # compile (or load) the point functions
        problems.append((label, scene, pb, time.perf_counter() - t0))
    print(f"UR5 example, {args.starts} starts (--init seeded), seed 0, --jobs {args.jobs}")
    print(f"{'case':<16}{'rows/pt':>8}{'build s':>9}{'solve s':>9}{'s/start':>9}"
          f"{'verified':>9}{'s/verif.':>9}{'best T s':>10}{'clear. mm':>10}{'cert s':>8}")
    for label, scene, pb, build in problems:
        t0 = time.perf_counter()
        res = sa.solve(pb, starts=args.starts, seed=0, jobs=args.jobs)
        wall = time.perf_counter() - t0
        verified = sum(o.feasible for o in res.starts)
        clear, cert = "", ""
        if scene is not None and res.trajectory is not None:
            t1 = time.perf_counter()
            cc = check_clearance(pb, x=res.x)
            cert = f"{time.perf_counter() - t1:.2f}"
            clear = f"{1000 * cc.clearance_m:.1f}"
        per_v = f"{wall / verified:.2f}" if verified else "-"
        best = f"{res.duration:.4f}" if res.success else "-"
        print(f"{label:<16}{len(pb.point_kinds):>8}{build:>9.1f}{wall:>9.1f}"
              f"{wall / args.starts:>9.2f}{verified:>9}{per_v:>9}{best:>10}{clear:>10}"
              f"{cert:>8}")


if __name__ == "__main__":
    main()
