"""The NLP functions the SQP calls: compiled point functions against CasADi's VM.

For one problem (default: the paper's T1, 6 splines, 50 %/75 %, N = 100), at random
iterates with three refinement points in use, prints microseconds per call of

* CasADi's functions of the whole NLP (``strongarm.nlp.sqp.CasadiFunctions``, expanded SX in
  CasADi's virtual machine) -- what the SQP called before ``strongarm.nlp.pointwise``;
* ``PointwiseNLP`` with the point functions in the VM (``compile=False``);
* ``PointwiseNLP`` compiled (``strongarm.nlp.compiled``), and the time to build it (with a
  fresh cache: code generation and compilation);

for f, g and dg/dx (``first``), f and g (``values``), the Lagrangian's Hessian with four
points carrying multipliers, and the point constraints on the 20x dense check grid. All
three are measured side by side in this one run.

Usage: python benchmarks/bench_kernels.py [--task T1] [--splines 6] [--repeat 2000]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np


def per_call_us(fn, repeat: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - t0) / repeat * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--task", default="T1")
    ap.add_argument("--splines", type=int, default=6)
    ap.add_argument("--repeat", type=int, default=2000)
    a = ap.parse_args()
    os.environ["STRONGARM_CACHE"] = tempfile.mkdtemp(prefix="strongarm-bench-kernels-")

    from strongarm.model.limits import Limits
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task
    from strongarm.nlp.pointwise import PointwiseNLP
    from strongarm.nlp.problem import TrajectoryProblem
    from strongarm.nlp.sqp import CasadiFunctions

    robot = PlanarRR()
    pb = TrajectoryProblem(robot, get_task(a.task), Limits.percent_of_static(robot, [50, 75]),
                           a.splines)
    t0 = time.perf_counter()
    fast = PointwiseNLP(pb, compile=True)
    build = time.perf_counter() - t0
    vm = PointwiseNLP(pb, compile=False)
    whole = CasadiFunctions(pb.nlp())
    rng = np.random.default_rng(0)
    x = np.r_[rng.uniform(-2, 2, pb.n_x - 1), 0.9]
    p = pb.parameters([0.1, 0.37, 0.8])
    mu = np.zeros(pb.lbg.size)
    mu[[3, 50, 101, 180]] = 1.0
    _, rows = pb.grid(20)
    cases = [
        ("first: f, g, dg/dx", lambda f: (lambda: f.first(x, p))),
        ("values: f, g", lambda f: (lambda: f.values(x, p))),
        ("Hessian, 4 points with multipliers", lambda f: (lambda: f.hessian(x, p, mu))),
    ]
    print(f"{a.task}, n = {a.splines}: {pb.n_x} variables, {pb.lbg.size} rows of g; "
          f"compiled build {build:.2f} s (compiled: {fast.compiled})")
    print(f"{'us per call':<38}{'whole NLP, VM':>15}{'points, VM':>12}{'compiled':>10}"
          f"{'x VM':>7}")
    for label, make in cases:
        t_whole = per_call_us(make(whole), a.repeat)
        t_vm = per_call_us(make(vm), a.repeat)
        t_c = per_call_us(make(fast), a.repeat)
        print(f"{label:<38}{t_whole:>15.1f}{t_vm:>12.1f}{t_c:>10.1f}{t_vm / t_c:>7.1f}")
    k = rows.shape[1]
    t_vm = per_call_us(lambda: vm.values_at(x, rows), a.repeat // 10)
    t_c = per_call_us(lambda: fast.values_at(x, rows), a.repeat // 10)
    print(f"{f'dense check grid, {k} points':<38}{'':>15}{t_vm:>12.1f}{t_c:>10.1f}"
          f"{t_vm / t_c:>7.1f}")


if __name__ == "__main__":
    main()
