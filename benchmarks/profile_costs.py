"""Where the time of a start and of a minimum-effort bound goes (cProfile, one process).

``starts``: T1-T4 at 50 %/75 % of the static effort on ``--splines`` splines, ``--starts``
random starts each (start i from ``initial_guess(problem, 0, i)``, the protocol of
``bench_solvers.py``), after a 4 s untimed warm-up, through
:func:`strongarm.planning.start.optimise_start` (the SQP, then refinement and the
dense-grid checks). Printed: ms per start, SQP iterations per start, us per iteration
(under the profiler) and the share of the wall time spent in DAQP, in the compiled
point functions, in the dense-grid checks, in the convexification and in the QP's
assembly.

``bound``: one guess of the minimum-effort bound of ``--task`` (the effort shooting NLP
that ``strongarm.baselines.effortbound`` solves, 100 intervals, 5 s horizon) with IPOPT's
timing statistics: its own time against the NLP function evaluations and, per
function, the time per call.

Usage::

    .venv/bin/python benchmarks/profile_costs.py starts [--splines 6] [--starts 20]
    .venv/bin/python benchmarks/profile_costs.py bound [--task T2]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

# (label, file suffix, function name) of the cProfile entries whose cumulative time is shown
GROUPS = (("DAQP (the QP closure)", "nlp/sqp.py", "solve", "tottime"),
          ("compiled point functions", "nlp/_casadi.py", "__call__", "tottime"),
          ("dense-grid checks", "certify/verification.py", "check_limits", "cumtime"),
          ("convexification", "nlp/sqp.py", "_convexify", "cumtime"),
          ("QP assembly", "nlp/sqp.py", "_subproblem", "tottime"))


def profile_starts(splines: int, starts: int) -> None:
    from bench_solvers import _warm_up

    from strongarm.model.limits import Limits
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task
    from strongarm.nlp.problem import TrajectoryProblem
    from strongarm.nlp.solvers import NLPSolver, SolverOptions
    from strongarm.planning.multistart import initial_guess
    from strongarm.planning.start import optimise_start

    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, [50, 75])
    problems = {t: TrajectoryProblem(robot, get_task(t), limits, splines)
                for t in ("T1", "T2", "T3", "T4")}
    solvers = {t: NLPSolver(pb, SolverOptions(method="sqp")) for t, pb in problems.items()}
    for t, pb in problems.items():  # build and compile outside the profile
        optimise_start(pb, solvers[t], initial_guess(pb, 99, 0), 0)
    _warm_up(4.0)
    prof = cProfile.Profile()
    feasible = iterations = 0
    t0 = time.perf_counter()
    prof.enable()
    for t, pb in problems.items():
        for i in range(starts):
            o = optimise_start(pb, solvers[t], initial_guess(pb, 0, i), i)
            feasible += o.feasible
            iterations += o.iterations
    prof.disable()
    wall = time.perf_counter() - t0
    count = starts * len(problems)
    print(f"{count} starts on {splines} splines: {1e3 * wall / count:.1f} ms a start, "
          f"{iterations / count:.1f} SQP iterations a start, "
          f"{1e6 * wall / max(iterations, 1):.0f} us an iteration (under the profiler), "
          f"{feasible} feasible")
    stats = pstats.Stats(prof).stats
    for label, suffix, name, kind in GROUPS:
        rows = [(tottime, cumtime) for (path, _, func), (_, _, tottime, cumtime, _)
                in stats.items() if func == name and path.replace("\\", "/").endswith(suffix)]
        if suffix == "nlp/sqp.py" and name == "solve":
            # two functions of that name: ElasticSQP.solve (the largest cumulative time)
            # and the QP closure it calls, whose own time is DAQP's call
            rows = sorted(rows, key=lambda r: r[1])[:-1]
        total = sum(r[0] if kind == "tottime" else r[1] for r in rows)
        print(f"  {label:28s} {100 * total / wall:5.1f} %")


def profile_bound(task_name: str) -> None:
    from strongarm.baselines.effortbound import solve_effort_bound
    from strongarm.model.limits import Limits
    from strongarm.model.request import Request
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task

    robot = PlanarRR()
    solve_effort_bound(Request(robot, get_task(task_name),
                               Limits.percent_of_static(robot, [50, 75]), max_duration=5.0),
                       guesses=1, jobs=1,
                       ipopt_options={"print_timing_statistics": "yes", "print_level": 3,
                                      "print_time": True})


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("what", choices=("starts", "bound"))
    p.add_argument("--splines", type=int, default=6)
    p.add_argument("--starts", type=int, default=20)
    p.add_argument("--task", default="T2")
    args = p.parse_args()
    if args.what == "starts":
        profile_starts(args.splines, args.starts)
    else:
        profile_bound(args.task)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
