"""Pair distances per second on one core: the Panda in a MotionBenchMaker bookshelf.

The same postures (random within the joint limits, seed 0) and the same object pairs (every
checked pair of the arm against the shelf and itself) are measured four ways in one run:

* ``python loop`` -- what strongarm did before the compiled batch: per posture Pinocchio's
  forward kinematics and geometry placements, then one ``coal.distance`` call from Python per
  pair (on the convex hulls, as the planner measures them);
* ``batch (python)`` -- :class:`strongarm.model.scene.batch.GeometryBatch` without the
  extension (its Python twin);
* ``batch (compiled)`` -- the same queries in one call to the compiled extension;
* ``planner rows`` -- :class:`strongarm.model.scene.exact.PairDistances` (the NLP's rows: broad
  phase, hulls, meshes where needed), per posture, with and without gradients.

and, with ``--before REV``, the planner rows of an earlier commit (its PairDistances, run in a
worktree of REV in a subprocess, same postures). Every way's distances are compared with the
python loop's (max difference printed). Usage::

    python benchmarks/bench_geometry.py --problems /tmp/mbm/problems [--postures 500]
        [--scenario bookshelf_small --problem 1] [--before 69ec3b5]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def world(problems: Path, scenario: str, number: int):
    import strongarm as sa
    from strongarm.model.robots.planar import Payload

    robot = sa.example_robot("panda", payload=Payload(3.0, frame="panda_hand_tcp"),
                             fixed_positions={"panda_finger_joint1": 0.04,
                                              "panda_finger_joint2": 0.04})
    folder = problems / f"{scenario}_panda"
    req = sa.read_moveit_request(folder / f"request{number:04d}.yaml", robot)
    robot = req.apply(robot)
    scene = sa.read_moveit_scene(folder / f"scene{number:04d}.yaml", robot).scene
    return robot, dataclasses.replace(scene, margin=0.0)


def postures(robot, n: int) -> np.ndarray:
    lim = robot.default_limits()
    return np.random.default_rng(0).uniform(lim.position_lower, lim.position_upper,
                                            size=(n, robot.dof))


def python_loop(batch, Q: np.ndarray) -> tuple[np.ndarray, float]:
    """Per posture: FK and placements in Pinocchio, one coal call per pair from Python."""
    import coal
    import pinocchio as pin

    model, data = batch.model, batch.model.createData()
    gm = batch.layer_models[0]
    gd = pin.GeometryData(gm)
    shapes = [o.geometry for o in gm.geometryObjects]
    a, b = batch.pair_a.tolist(), batch.pair_b.tolist()
    out = np.empty((len(Q), len(a)))
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    t0 = time.perf_counter()
    for k, q in enumerate(Q):
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, gm, gd)
        Ms = [coal.Transform3s(M.rotation, M.translation) for M in gd.oMg]
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            res.clear()
            out[k, i] = coal.distance(shapes[x], Ms[x], shapes[y], Ms[y], req, res)
    return out, time.perf_counter() - t0


def batched(batch, Q: np.ndarray) -> tuple[np.ndarray, float]:
    K, n = len(Q), batch.n_pairs
    t0 = time.perf_counter()
    P = batch.place(Q)
    d, _ = batch.distances(P, np.repeat(np.arange(K), n), np.tile(batch.pair_a, K),
                           np.tile(batch.pair_b, K), "hull")
    return d.reshape(K, n), time.perf_counter() - t0


def planner_rows(geo, Q: np.ndarray) -> dict:
    """The NLP's rows (PairDistances.evaluate) per posture: values only, and with
    gradients; returns times and the values."""
    from strongarm.model.scene.exact import PairDistances

    pd = PairDistances(geo)
    out = {}
    for grad in (False, True):
        t0 = time.perf_counter()
        for q in Q:
            pd.evaluate(q[None], grad)
        out["grad" if grad else "values"] = time.perf_counter() - t0
    out["rows"] = pd.evaluate(Q).tolist()
    return out


def before(rev: str, problems: Path, scenario: str, number: int, n: int) -> dict | None:
    """The planner rows of commit ``rev``, measured in a worktree of it."""
    tmp = Path(tempfile.mkdtemp(prefix="strongarm-before-"))
    wt = tmp / "wt"
    r = subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(wt),
                        rev], capture_output=True, text=True)
    if r.returncode != 0:
        print(f"--before {rev}: {r.stderr.strip()}")
        return None
    try:
        code = (f"import sys, json; sys.path.insert(0, {str(Path(__file__).parent)!r});"
                "import bench_geometry as b; from pathlib import Path;"
                "from strongarm.model.scene.arm import arm_geometry;"
                f"robot, scene = b.world(Path({str(problems)!r}), {scenario!r}, {number});"
                f"Q = b.postures(robot, {n}); geo = arm_geometry(robot, scene);"
                "print(json.dumps(b.planner_rows(geo, Q)))")
        env = dict(os.environ, PYTHONPATH=str(wt / "src"), STRONGARM_NATIVE="0")
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env=env)
        if p.returncode != 0:
            print(f"--before {rev}: {p.stderr.strip().splitlines()[-1:]}")
            return None
        return json.loads(p.stdout.strip().splitlines()[-1])
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)],
                       capture_output=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", type=Path, required=True)
    ap.add_argument("--scenario", default="bookshelf_small")
    ap.add_argument("--problem", type=int, default=1)
    ap.add_argument("--postures", type=int, default=500)
    ap.add_argument("--before", default=None, help="an earlier commit: its planner rows too")
    args = ap.parse_args()
    from strongarm.model.scene.arm import arm_geometry
    from strongarm.model.scene.batch import GeometryBatch

    robot, scene = world(args.problems, args.scenario, args.problem)
    geo = arm_geometry(robot, scene)
    Q = postures(robot, args.postures)
    fast, slow = GeometryBatch(geo), GeometryBatch(geo, native=False)
    if not fast.compiled:
        print("the compiled extension is not available: its row is the Python twin")
    n = fast.n_pairs
    print(f"Panda in {args.scenario} {args.problem:04d}: {geo.model.nq} joints, {fast.n_obj} "
          f"objects, {n} checked object pairs, {len(Q)} random postures\n")
    ref, t_ref = python_loop(fast, Q)
    rows = [("python loop (before)", t_ref, 0.0)]
    d, t = batched(slow, Q[: max(1, len(Q) // 5)])
    rows.append(("batch (python)", t * 5, float(np.abs(d - ref[: len(d)]).max())))
    d, t = batched(fast, Q)
    rows.append(("batch (compiled)", t, float(np.abs(d - ref).max())))
    print(f"{'hull distances, all pairs':<28}{'pairs/s':>12}{'us/pair':>10}{'x before':>10}"
          f"{'max diff m':>12}")
    for label, secs, diff in rows:
        rate = len(Q) * n / secs
        print(f"{label:<28}{rate:>12.4g}{1e6 / rate:>10.3g}{t_ref / secs:>10.1f}{diff:>12.2g}")
    print(f"\n{'planner rows (NLP), per posture':<34}{'values ms':>10}{'+grad ms':>10}")
    now = planner_rows(geo, Q)
    print(f"{'this commit':<34}{1e3 * now['values'] / len(Q):>10.3g}"
          f"{1e3 * now['grad'] / len(Q):>10.3g}")
    if args.before:
        old = before(args.before, args.problems, args.scenario, args.problem, len(Q))
        if old is not None:
            diff = float(np.abs(np.asarray(old["rows"]) - np.asarray(now["rows"])).max())
            print(f"{'commit ' + args.before:<34}{1e3 * old['values'] / len(Q):>10.3g}"
                  f"{1e3 * old['grad'] / len(Q):>10.3g}   (rows differ by {diff:.2g} m at "
                  f"most; x{old['values'] / now['values']:.1f} / "
                  f"x{old['grad'] / now['grad']:.1f} faster now)")


if __name__ == "__main__":
    main()
