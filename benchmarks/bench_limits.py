"""Wall time of the four questions given a 1 s time limit on a scene request (issue 39).

The Panda between a wall and a joint box too narrow to pass it (``tests/paths/test_path.py``'s
scene): no collision-free path exists, so every question runs until its time limit and
must say so. Prints each question's wall time against the limit (the modules imported
before: the first ``sa.solve`` imports CasADi and the solvers, ~1 s that no limit covers);
a limit holds when the wall time stays within 1.5 times the limit. ``time_path`` times a
path that exists (the same wall without the narrow box), under the same limit.

    python benchmarks/bench_limits.py [--limit 1.0]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

import strongarm as sa
from strongarm.model.robots.planar import Payload
from strongarm.model.scene.scene import Box, Scene

START = np.array([0.9, 0.3, 0.0, -1.8, 0.0, 2.0, 0.785])
GOAL = np.array([-0.9, 0.3, 0.0, -1.8, 0.0, 2.0, 0.785])
FINGERS = {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}


def request():
    """The robot, task, boxed limits (no path), open limits and scene."""
    robot = sa.example_robot("panda", payload=Payload(0.5, frame="panda_hand_tcp"),
                             fixed_positions=FINGERS)
    scene = Scene(margin=0.01, boxes=[Box((0.6, 0.0, 0.25), (0.5, 0.04, 0.5), name="wall")])
    lim = robot.default_limits()
    lo, hi = lim.position_lower.copy(), lim.position_upper.copy()
    lo[1:], hi[1:] = START[1:] - 0.05, START[1:] + 0.05
    boxed = dataclasses.replace(lim, position_lower=lo, position_upper=hi)
    task = sa.Task(START, GOAL, name="wall")
    return robot, task, boxed, lim, scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit", type=float, default=1.0, help="time limit (s)")
    limit = ap.parse_args().limit
    robot, task, boxed, lim, scene = request()
    boxed_request = sa.Request(robot, task, boxed, scene=scene)
    open_request = sa.Request(robot, task, lim, scene=scene)
    path = sa.plan_path(open_request, time_limit=20.0)  # not timed
    # the questions' modules imported first: a limit starts when the question is asked
    # (the first ``sa.solve`` imports CasADi and the solvers, ~1 s)
    solve, max_payload, time_path = sa.solve, sa.max_payload, sa.time_path
    rows = []

    def run(name, fn):
        t0 = time.perf_counter()
        said = fn()
        rows.append((name, time.perf_counter() - t0, said))

    def plan():
        try:
            sa.plan_path(boxed_request, time_limit=limit)
        except sa.PathNotFound as err:
            return str(err)
        return "a path"

    run("solve", lambda: solve(boxed_request, time_limit=limit).message)
    run("plan_path", plan)
    run("time_path", lambda: "; ".join(
        time_path(open_request, path=path, time_limit=limit).notes) or "timed")
    run("max_payload", lambda: max_payload(boxed_request, jobs=1, time_limit=limit).message)
    print(f"time limit {limit:g} s; a limit holds within {1.5 * limit:g} s")
    for name, wall, said in rows:
        ok = "holds" if wall <= 1.5 * limit else "OVER"
        print(f"{name:<12} {wall:6.2f} s  {ok:<5}  ...{said[-100:]}")


if __name__ == "__main__":
    main()
