"""Per-start wall time of random starts on T1-T4 at more splines (one process).

For each task: the problem at 50 %/75 % of the static effort on ``N`` splines, one
untimed start (problem build and kernel compilation), then ``K`` random starts (the
paper's protocol, start i from ``default_rng([0, i])``), each verified between the
points. Printed per task: median wall per start, wall per SQP iteration, feasible starts
and best T -- compare two commits by running this file from each checkout in turn
(the README's "Solvers and speed" numbers alternate base, new, base, new).

Usage::

    PYTHONPATH=src .venv/bin/python benchmarks/bench_warm.py LABEL [N=20] [K=6]
"""

from __future__ import annotations

import os
import sys

import numpy as np

from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import get_task
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.planning.multistart import StartSpec, run_one


def main() -> None:
    label = sys.argv[1] if len(sys.argv) > 1 else "run"
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 20
    k = int(sys.argv[3]) if len(sys.argv) > 3 else 6
    robot = PlanarRR()
    out = []
    for t in ("T1", "T2", "T3", "T4"):
        pb = TrajectoryProblem(robot, get_task(t), Limits.percent_of_static(robot, (50, 75)),
                               n)
        spec = StartSpec(pb, init="random")
        run_one(spec, 999)  # build and compile outside the timing
        starts = [run_one(spec, i) for i in range(k)]
        wall = [o.wall_time_s for o in starts]
        its = max(1, sum(o.iterations for o in starts))
        best = min((o.duration for o in starts if o.feasible), default=float("nan"))
        out.append(f"{t}: median {np.median(wall) * 1e3:.0f} ms/start, "
                   f"{sum(wall) / its * 1e6:.0f} us/iteration, feasible "
                   f"{sum(o.feasible for o in starts)}/{k}, best T {best:.5f}")
    print(f"{label} (load {os.getloadavg()[0]:.2f}) | " + " ; ".join(out), flush=True)


if __name__ == "__main__":
    main()
