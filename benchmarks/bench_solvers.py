"""Solvers side by side on the paper's four tasks (6 splines, 50 %/75 % limits).

For each task and method, the same random guesses (paper §3.2.3 protocol, start i from
``default_rng([seed, i])``) are solved and every outcome is verified the same way
(dense grid between the N points). Printed per row: starts that converged and were
feasible at the N points, starts verified between the points, best verified T, median
wall time per start (one process, one core) and its ratio to IPOPT's.

Methods (all with exact CasADi derivatives and refinement between points, except the
naive baseline):
  sqp           strongarm's elastic trust-region SQP (strongarm.nlp.sqp, DAQP subproblems)
  ipopt         IPOPT (MUMPS), exact Hessian
  casadi-sqp    CasADi sqpmethod + qpOASES, exact Hessian (convexified)
  M+cont        method M with continuation over looser limits (x2, x1.5, x1.2)
  sqp@N         the SQP alone with the limits at the N points only (the paper's problem:
                no refinement; "verified" counts those that happen to hold in between)
  naive-slsqp   scipy SLSQP with finite-difference gradients, constraints at the N
                points only, no refinement: the paper's style (fmincon-like SQP)

Also printed: "build s", the time to build the cell's problem and its point functions
(strongarm.nlp.compiled; the solver's own set-up is not included). The run uses a fresh
compile cache, deleted at the end, so the first cell of a task that a worker meets pays
the compilation and later cells load the library (T1 is compiled during the warm-up).

This machine (a small VM) runs a process's first seconds of work up to 2x slower than
its steady state (measured: ~950 us per SQP iteration in the first 3 s, ~500 us after,
for the same iterations; a 4 s busy loop beforehand removes the difference), so every
worker first spends --warmup seconds on untimed starts.

``--against REV`` measures the SQP (plain protocol: ``sqp``) here and at the git revision REV
side by side in one run: REV is checked out in a temporary git worktree, and child processes
of this script alternate between the two trees (``--rounds`` each, one process and one job
per round, both trees sharing one fresh compile cache, so the first round of each compiles
and later rounds load), then one row per task prints both trees' verified starts, best T and
median ms per start (all rounds' starts pooled) and the ratio. Only ratios measured this way
mean anything on a shared machine; the load average is printed before and after.

Usage: python benchmarks/bench_solvers.py [--starts 100] [--tasks T1,T2,T3,T4]
       python benchmarks/bench_solvers.py --against 34a1b6d --starts 20 --rounds 3
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

try:
    from strongarm.certify.verification import check_limits
except ImportError:  # a revision from before certify/ (--against)
    from strongarm.planning.verification import check_limits
from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import get_task
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.nlp.solvers import NLPSolver, SolverOptions
from strongarm.planning.multistart import CONTINUATION_FACTORS, initial_guess
from strongarm.planning.start import optimise_start

METHODS = ("sqp", "sqp+cont", "sqp@N", "ipopt", "ipopt+cont", "casadi-sqp", "naive-slsqp")


def problem_for(task: str, n: int = 6) -> TrajectoryProblem:
    robot = PlanarRR()
    return TrajectoryProblem(robot, get_task(task), Limits.percent_of_static(robot, [50, 75]), n)


def naive_start(pb: TrajectoryProblem, x0: np.ndarray) -> tuple[bool, bool, float, float]:
    """SLSQP with finite differences, limits at the N points only."""
    p = pb.parameters()
    lo, hi = pb.lbg, pb.ubg

    def cons(x):
        g = np.asarray(pb.constraint_function(x, p)).ravel()
        return np.concatenate([g - lo, hi - g])

    bounds = [(None, None)] * (pb.n_x - 1) + [(pb.options.min_duration,
                                                pb.options.max_duration)]
    t0 = time.perf_counter()
    r = minimize(lambda x: x[-1], x0, method="SLSQP", bounds=bounds,
                 constraints=[{"type": "ineq", "fun": cons}],
                 options={"maxiter": 300, "ftol": 1e-8})
    wall = time.perf_counter() - t0
    at_points = bool(r.success and cons(r.x).min() >= -1e-7)
    verified = at_points and check_limits(pb, r.x).max_violation <= 1e-6
    return at_points, verified, float(r.x[-1]), wall


_WARMED = False


def _warm_up(seconds: float) -> None:
    """Untimed starts until ``seconds`` have passed (once per worker process)."""
    global _WARMED
    if _WARMED or seconds <= 0:
        return
    pb = problem_for("T1")
    solver = NLPSolver(pb, SolverOptions(method="sqp"))
    t0, i = time.perf_counter(), 0
    while time.perf_counter() - t0 < seconds:
        optimise_start(pb, solver, initial_guess(pb, 99, i), i)
        i += 1
    _WARMED = True


def run(task: str, method: str, starts: int, seed: int, warmup: float = 0.0) -> dict:
    _warm_up(warmup)
    t_build = time.perf_counter()
    pb = problem_for(task)
    pb.pointwise()  # what the SQP solves and every method's checks evaluate
    build = time.perf_counter() - t_build
    rows = []
    if method == "naive-slsqp":
        for i in range(starts):
            rows.append(naive_start(pb, initial_guess(pb, seed, i)))
    elif method == "sqp@N":
        solver = NLPSolver(pb, SolverOptions(method="sqp"))
        for i in range(starts):
            raw = solver(initial_guess(pb, seed, i), pb.parameters())
            ok = raw.converged and check_limits(pb, raw.x).max_violation <= 1e-6
            rows.append((raw.converged, ok, float(raw.x[-1]), raw.wall_time_s))
    else:
        name, _, variant = method.partition("+")
        solver = NLPSolver(pb, SolverOptions(method=name))
        cont = CONTINUATION_FACTORS if variant == "cont" else ()
        for i in range(starts):
            c0 = time.process_time()
            o = optimise_start(pb, solver, initial_guess(pb, seed, i), i, continuation=cont)
            rows.append((o.converged, o.feasible, o.duration, o.wall_time_s,
                         time.process_time() - c0))
    ok = [r for r in rows if r[1]]
    return {"task": task, "method": method, "starts": starts, "build": build,
            "at_points": sum(r[0] for r in rows), "verified": len(ok),
            "best": min((r[2] for r in ok), default=float("nan")),
            "median_ms": 1000 * float(np.median([r[3] for r in rows])),
            "walls": [r[3] for r in rows], "cpus": [r[4] for r in rows if len(r) > 4]}


def _child(tree: Path, a, cache: str) -> list[dict]:
    """This script's ``sqp`` cells for ``a.tasks`` in one child process on ``tree``'s code."""
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), STRONGARM_CACHE=cache)
    cmd = [sys.executable, str(Path(__file__).resolve()), "--json", "--keep-cache",
           "--methods", "sqp", "--tasks", a.tasks, "--starts", str(a.starts), "--seed", str(a.seed),
           "--jobs", "1", "--warmup", str(a.warmup)]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def against(a) -> None:
    """Both trees side by side (see the module's docstring)."""
    here = Path(__file__).resolve().parents[1]
    tmp = Path(tempfile.mkdtemp(prefix="strongarm-against-"))
    other = tmp / "tree"
    cache = str(tmp / "cache")
    subprocess.run(["git", "-C", str(here), "worktree", "add", "--detach", str(other),
                    a.against], check=True, capture_output=True)
    rev = subprocess.run(["git", "-C", str(other), "rev-parse", "--short", "HEAD"],
                         check=True, capture_output=True, text=True).stdout.strip()
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    runs: dict[str, list[list[dict]]] = {"this": [], rev: []}
    try:
        for _ in range(a.rounds):
            for name, tree in ((rev, other), ("this", here)):
                runs[name].append(_child(tree, a, cache))
    finally:
        subprocess.run(["git", "-C", str(here), "worktree", "remove", "--force", str(other)],
                       capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"load average after:  {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(f"sqp, {a.starts} starts per round, {a.rounds} rounds alternated ({rev} first)")
    print(f"{'task':<5}{'verified':>18}{'best T (s)':>22}{'median wall ms/start':>27}"
          f"{'ratio':>7}{'median CPU ms/start':>26}{'ratio':>7}")
    for i, task in enumerate(a.tasks.split(",")):
        cells = {k: [r[i] for r in v] for k, v in runs.items()}
        med = {(k, m): 1000 * float(np.median([w for c in v for w in c[m]]))
               for k, v in cells.items() for m in ("walls", "cpus")}
        ver = {k: "/".join(str(c["verified"]) for c in v) for k, v in cells.items()}
        best = {k: v[0]["best"] for k, v in cells.items()}
        line = f"{task:<5}{ver['this']:>9}{ver[rev]:>9}{best['this']:>11.5f}{best[rev]:>11.5f}"
        for m in ("walls", "cpus"):
            line += (f"{med['this', m]:>13.1f}{med[rev, m]:>13.1f}"
                     f"{med['this', m] / med[rev, m]:>7.2f}")
        print(line)
    print(f"(columns: this tree, then {rev}; CPU: the process's, time.process_time)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--starts", type=int, default=100)
    ap.add_argument("--tasks", default="T1,T2,T3,T4")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2, help="(task, method) cells run in parallel")
    ap.add_argument("--warmup", type=float, default=4.0,
                    help="untimed seconds of work per worker before its first cell")
    ap.add_argument("--keep-cache", action="store_true",
                    help="use the usual compile cache instead of a fresh one")
    ap.add_argument("--against", metavar="REV",
                    help="the sqp here and at git revision REV side by side, one run")
    ap.add_argument("--rounds", type=int, default=2, help="with --against: rounds per tree")
    ap.add_argument("--json", action="store_true", help="print the cells as one JSON line")
    a = ap.parse_args()
    if a.against:
        against(a)
        return
    fresh = None if a.keep_cache else tempfile.mkdtemp(prefix="strongarm-bench-cache-")
    if fresh:
        os.environ["STRONGARM_CACHE"] = fresh
    cells = [(t, m) for t in a.tasks.split(",") for m in a.methods.split(",")]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as pool:
        results = list(pool.map(run, *zip(*cells, strict=True), [a.starts] * len(cells),
                                [a.seed] * len(cells), [a.warmup] * len(cells)))
    if a.json:
        print(json.dumps(results))
    else:
        _table(a, results, time.perf_counter() - t0)
    if fresh:
        shutil.rmtree(fresh, ignore_errors=True)


def _table(a, results: list[dict], wall: float) -> None:
    print(f"{'task':<5}{'method':<13}{'starts':>7}{'ok@N':>6}{'verified':>9}{'best T (s)':>12}"
          f"{'median ms/start':>17}{'x ipopt':>9}{'build s':>9}")
    for t in a.tasks.split(","):
        base = next((r["median_ms"] for r in results if r["task"] == t
                     and r["method"] == "ipopt"), float("nan"))
        for r in (r for r in results if r["task"] == t):
            print(f"{r['task']:<5}{r['method']:<13}{r['starts']:>7}{r['at_points']:>6}"
                  f"{r['verified']:>9}{r['best']:>12.5f}{r['median_ms']:>17.1f}"
                  f"{r['median_ms'] / base:>9.2f}{r['build']:>9.2f}")
    print(f"total wall time {wall:.1f} s, {a.jobs} processes")


if __name__ == "__main__":
    main()
