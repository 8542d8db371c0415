"""How many C libraries a run compiles, before and after levels and payloads became
parameters/variables instead of constants baked into the generated code.

Side by side, each from an empty kernel cache of its own:

* second analysis, limits *baked in* (one problem per Table 4 level, as before) against
  one problem per (task, n) at 100 %/150 % with the level as the NLP's ``torque_scale``
  parameter (what ``strongarm analysis second`` does now);
* payload question, one problem per probed mass (``--method bisect``: every probe
  compiles) against the payload as a decision variable (``--method nlp``: one problem).

Only the point functions are built (``problem.pointwise()``), no optimisation runs.

    python benchmarks/bench_compiles.py [--tasks T1,T3] [--splines 4,6]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path


def _count(cache: str) -> int:
    return len(list((Path(cache) / "kernels").glob("*.so")))


def _build(problems) -> None:
    for pb in problems:
        pb.pointwise()


def _measure(label: str, make) -> tuple[int, float]:
    with tempfile.TemporaryDirectory(prefix="strongarm-bench-compiles-") as cache:
        os.environ["STRONGARM_CACHE"] = cache
        t0 = time.perf_counter()
        _build(make())
        wall = time.perf_counter() - t0
        n = _count(cache)
    print(f"  {label:<58} {n:4d} libraries  {wall:7.1f} s")
    return n, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="T1,T3")
    ap.add_argument("--splines", default="4,6")
    args = ap.parse_args()
    import strongarm as sa
    from strongarm.model.paper import LEVELS_JOINT1, LEVELS_JOINT2
    from strongarm.model.robots.payload import with_payload_mass
    from strongarm.questions.search import payload_problem as _payload_problem

    LEVELS = list(zip(LEVELS_JOINT1, LEVELS_JOINT2, strict=True))
    tasks = args.tasks.split(",")
    ns = [int(v) for v in args.splines.split(",")]
    robot = sa.PlanarRR()

    def baked():
        return [sa.TrajectoryProblem(robot, sa.paper_task(t),
                                     sa.Limits.percent_of_static(robot, list(lv)), n)
                for t in tasks for n in ns for lv in LEVELS]

    def parametrised():
        return [sa.TrajectoryProblem(robot, sa.paper_task(t),
                                     sa.Limits.percent_of_static(robot, [100, 150]), n)
                for t in tasks for n in ns]

    lim = sa.Limits.symmetric([0.409, 0.121])
    masses = [0.0, 0.01, 0.02, 0.04, 0.08, 0.06, 0.05, 0.055, 0.0575, 0.0588, 0.0594, 0.0597]

    def probes():
        return [sa.TrajectoryProblem(with_payload_mass(robot, m), sa.paper_task("T1"), lim, 6)
                for m in masses]

    def variable():
        return [sa.TrajectoryProblem(robot, sa.paper_task("T1"), lim, 6),
                _payload_problem(robot, sa.paper_task("T1"), lim, 6, None, 1e3, 0.0)]

    print(f"second analysis, tasks {tasks}, n = {ns}, {len(LEVELS)} levels:")
    b = _measure("before: limits baked in, one problem per level", baked)
    a = _measure("after: one problem per (task, n), level = torque_scale", parametrised)
    print(f"  ratio {b[0] / max(a[0], 1):.1f}x fewer libraries, {b[1] / max(a[1], 1e-9):.1f}x "
          f"less build time")
    print(f"payload on T1 (0.409, 0.121 N*m, 6 splines), {len(masses)} bisection probes:")
    b = _measure("before: bisection, one problem per probed mass", probes)
    a = _measure("after: mass as a decision variable (+ the unloaded problem)", variable)
    print(f"  ratio {b[0] / max(a[0], 1):.1f}x fewer libraries, {b[1] / max(a[1], 1e-9):.1f}x "
          f"less build time")


if __name__ == "__main__":
    main()
