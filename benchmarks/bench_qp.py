"""DAQP and ProxQP side by side on the elastic SQP's own subproblems.

The subproblems are captured from a real request (default: issue 29's hardest cheap one, T4
at 12 %/18 % of the static effort on 40 splines, two starts, the walk included): every QP the
SQP hands to DAQP is recorded, then solved again by each solver in one run. Printed per
solver: how many it solved (its own flag), how many of those lie within the QP's box (1e-7 of
1 + |bound|) and rows (1e-3 of the row's scale, the SQP's acceptance test), the worst misses
and the median and total time; then how many of those DAQP misses its own proximal retry (the
SQP's second try, ``strongarm.nlp.sqp.checked_qp``) and ProxQP answer. ``--save F`` writes the
smallest ``--save-most`` missed ones to F (npz, the keys of ``tests/data/qp/README.md``).
Usage::

    python benchmarks/bench_qp.py [--task T4 --pct 12 --splines 40] [--max 300] [--save F]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

BIG = 1e30  # DAQP's "no bound"


def capture(task: str, pct: float, splines: int, most: int) -> list[tuple]:
    """The QPs (H, f, A, bu, bl) DAQP is asked to solve while ``strongarm`` plans."""
    import daqp

    import strongarm as sa
    from strongarm.model.limits import Limits
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task

    real, seen, count = daqp.solve, [], [0]
    rng = np.random.default_rng(0)

    def spy(H, f, A, bu, bl, **kw):
        if "eps_prox" not in kw:  # a uniform sample of ``most`` of them (reservoir)
            count[0] += 1
            qp = (H.copy(), f.copy(), A.copy(), bu.copy(), bl.copy())
            if len(seen) < most:
                seen.append(qp)
            elif (k := rng.integers(count[0])) < most:
                seen[k] = qp
        return real(H, f, A, bu, bl, **kw)

    daqp.solve = spy
    try:
        robot = PlanarRR()
        pb = sa.TrajectoryProblem(robot, get_task(task),
                                  Limits.percent_of_static(robot, (pct, 1.5 * pct)), splines)
        sa.solve(pb, starts=2, jobs=1)
    finally:
        daqp.solve = real
    print(f"{count[0]} subproblems in the request, {len(seen)} of them kept at random")
    return seen


def misses(z, A, bl, bu) -> tuple[float, float]:
    """Worst box miss (relative to 1 + |bound|) and worst row miss (to the row's scale)."""
    n = z.size
    near = np.minimum(np.abs(bl), np.abs(bu))
    box = np.maximum(bl[:n] - z, z - bu[:n]) / (1 + near[:n])
    rows = A @ z
    scale = 1 + near[n:] + np.abs(A) @ np.abs(z)
    row = np.maximum(bl[n:] - rows, rows - bu[n:]) / scale
    return float(max(box.max(), 0.0)), float(max(row.max(initial=0.0), 0.0))


def by_daqp(H, f, A, bu, bl):
    import daqp

    z, _, flag, _ = daqp.solve(H, f, A, bu, bl, primal_tol=1e-11)
    return flag >= 1, np.asarray(z, float)


def by_daqp_prox(H, f, A, bu, bl):
    import daqp

    z, _, flag, _ = daqp.solve(H, f, A, bu, bl, primal_tol=1e-11, eps_prox=1e-8, cycle_tol=50)
    return flag >= 1, np.asarray(z, float)


def save(path: str, qps: list[tuple], most: int) -> None:
    """The ``most`` smallest of ``qps`` (by the size of A) to ``path``, compressed."""
    keep = sorted(qps, key=lambda q: q[2].size)[:most]
    arrays = {}
    for i, (H, f, A, bu, bl) in enumerate(keep):
        arrays |= {f"{i}_H": H, f"{i}_f": f, f"{i}_A": A, f"{i}_bu": bu, f"{i}_bl": bl,
                   f"{i}_primal_tol": np.float64(1e-11)}
    np.savez_compressed(path, **arrays)
    print(f"{len(keep)} of them saved to {path}")


def by_proxqp(H, f, A, bu, bl, max_iter=1000):
    import proxsuite

    n = H.shape[0]
    lo = np.where(np.abs(bl) >= BIG, -np.inf, bl)
    hi = np.where(np.abs(bu) >= BIG, np.inf, bu)
    qp = proxsuite.proxqp.dense.QP(n, 0, A.shape[0], True)
    qp.settings.eps_abs, qp.settings.eps_rel, qp.settings.max_iter = 1e-10, 0.0, max_iter
    qp.init(H, f, None, None, A, lo[n:], hi[n:], lo[:n], hi[:n])
    qp.solve()
    ok = qp.results.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
    return ok, np.asarray(qp.results.x, float)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="T4")
    ap.add_argument("--pct", type=float, default=12.0, help="first joint's limit, %% of static")
    ap.add_argument("--splines", type=int, default=40)
    ap.add_argument("--max", type=int, default=300, help="subproblems kept (a uniform sample)")
    ap.add_argument("--save", help="write the subproblems DAQP misses to this .npz file")
    ap.add_argument("--save-most", type=int, default=6)
    a = ap.parse_args()
    qps = capture(a.task, a.pct, a.splines, a.max)
    sizes = [q[0].shape[0] for q in qps]
    print(f"{len(qps)} subproblems of {a.task} at {a.pct:g} %/{1.5 * a.pct:g} % on "
          f"{a.splines} splines ({min(sizes)}-{max(sizes)} variables)")
    print(f"{'solver':8} {'solved':>7} {'within':>7} {'worst box':>10} {'worst row':>10} "
          f"{'median ms':>10} {'total s':>8}")
    good = {}
    for name, fn in (("DAQP", by_daqp), ("DAQP-prox", by_daqp_prox), ("ProxQP", by_proxqp)):
        box_w = row_w = 0.0
        solved, good[name], times = 0, [], []
        for H, f, A, bu, bl in qps:
            t0 = time.perf_counter()
            ok, z = fn(H, f, A, bu, bl)
            times.append(time.perf_counter() - t0)
            ok = ok and bool(np.all(np.isfinite(z)))
            b, r = misses(z, A, bl, bu) if ok else (np.inf, np.inf)
            if ok:
                solved += 1
                box_w, row_w = max(box_w, b), max(row_w, r)
            good[name].append(ok and b <= 1e-7 and r <= 1e-3)
        print(f"{name:8} {solved:7d} {sum(good[name]):7d} {box_w:10.2g} {row_w:10.2g} "
              f"{1e3 * np.median(times):10.2f} {sum(times):8.2f}")
    missed = [i for i, g in enumerate(good["DAQP"]) if not g]
    for name in ("DAQP-prox", "ProxQP"):
        print(f"{name} answers {sum(good[name][i] for i in missed)} of the {len(missed)} "
              "that DAQP does not answer within their bounds")
    if a.save:
        save(a.save, [qps[i] for i in missed], a.save_most)

if __name__ == "__main__":
    main()
