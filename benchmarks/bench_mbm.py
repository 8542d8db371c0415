"""MotionBenchMaker through ``strongarm solve``: success and wall time per problem.

Each problem of ``--problems DIR`` (``DIR/<scenario>_panda/requestNNNN.yaml`` +
``sceneNNNN.yaml``, as the archive in ``shared/benchmarks/motionbenchmaker`` unpacks) is
posed as a user would: a spec file that names the two MoveIt files (``[task] moveit``,
``[scene] moveit``), the example-robot-data Panda with its fingers locked (the request's
0.065 m clamped to the URDF's 0.04 m), a 3 kg payload at ``panda_hand_tcp``, the URDF's
limits, margin 0 (the benchmark's own meaning of collision-free; the SRDF's and the
scene's allowed pairs excepted) and **default settings otherwise** -- one set for every
scenario and problem. Each is run as ``strongarm solve SPEC --out R.json`` in its own
process and timed from outside.

A problem is *invalid* when its start or goal posture penetrates (exact mesh distance < 0)
for a checked pair: counted apart, never as solved. Outcomes: ``certified`` (exit 0: limits,
forward simulation and clearance between samples on the exact meshes), ``failed`` (exit 1,
or exit 2 on a valid problem, or the per-problem time limit), ``invalid``.

Usage::

    python benchmarks/bench_mbm.py --problems /tmp/mbm/problems [--only box,cage]
        [--first 1 --last 20] [--timeout 300] [--csv docs/bench_mbm.csv] [--keep DIR]

With ``--csv``, finished problems are appended as they end and skipped on a rerun (a long
run loses nothing and resumes).
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ARM = [f"panda_joint{i}" for i in range(1, 8)]
SPEC = """[robot]
urdf = "example:panda"
joints = {joints}
fixed = {{ panda_finger_joint1 = 0.04, panda_finger_joint2 = 0.04 }}

[robot.payload]
mass = 3.0                 # kg
frame = "panda_hand_tcp"
offset = [0.0, 0.0, 0.0]   # m

[task]
moveit = "{request}"

[scene]
moveit = "{scene}"
margin = 0.0               # m
"""
FIELDS = ["scenario", "problem", "outcome", "wall_s", "duration_s", "exit", "detail"]


def problems(root: Path, only: set[str] | None, first: int, last: int):
    """(scenario, number, request, scene) of every problem in range."""
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        scenario = folder.name.removesuffix("_panda")
        if only and scenario not in only:
            continue
        for req in sorted(folder.glob("request*.yaml")):
            num = int(req.stem.removeprefix("request"))
            scene = folder / f"scene{num:04d}.yaml"
            if first <= num <= last and scene.is_file():
                yield scenario, num, req, scene


def validity(request: Path, scene: Path) -> str:
    """"" for a valid problem, else why its start or goal posture is in collision."""
    import strongarm as sa
    from strongarm.errors import InputError
    from strongarm.model.robots.planar import Payload
    from strongarm.planning.clearance import check_postures

    robot = sa.example_robot("panda", payload=Payload(3.0, frame="panda_hand_tcp"),
                             fixed_positions={"panda_finger_joint1": 0.04,
                                              "panda_finger_joint2": 0.04})
    req = sa.read_moveit_request(request, robot)
    robot = req.apply(robot)
    sc = sa.read_moveit_scene(scene, robot).scene
    try:
        check_postures(robot, sc, req.task)
    except InputError as err:
        return str(err)
    return ""


def run_one(request: Path, scene: Path, timeout: float, work: Path,
            keep: Path | None = None) -> dict:
    spec = work / "spec.toml"
    spec.write_text(SPEC.format(joints=ARM, request=request.resolve(), scene=scene.resolve()))
    out = work / "r.json"
    cmd = [str(Path(sys.executable).parent / "strongarm"), "solve", str(spec), "--out", str(out),
           "--no-progress"]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        code, text = p.returncode, (p.stdout + p.stderr)
    except subprocess.TimeoutExpired as exc:
        code = -1
        text = f"time limit {timeout:g} s " + str(exc.stdout or "")[-300:]
    wall = time.perf_counter() - t0
    if keep is not None:  # the result and the output, for a look at what happened
        keep.mkdir(parents=True, exist_ok=True)
        stem = f"{request.parent.name}_{request.stem}"
        (keep / f"{stem}.txt").write_text(text)
        if out.is_file():
            (keep / f"{stem}.json").write_text(out.read_text())
    duration = ""
    if code == 0 and out.is_file():
        import json

        duration = f"{json.loads(out.read_text())['duration']:.6g}"
    first = next((ln for ln in text.splitlines() if ln.startswith(("SUCCESS", "FAILED",
                                                                   "error", "strongarm"))),
                 text.strip().splitlines()[-1] if text.strip() else "")
    return {"outcome": "certified" if code == 0 else "failed", "wall_s": f"{wall:.2f}",
            "duration_s": duration, "exit": code, "detail": first[:200]}


def summary(rows: list[dict]) -> None:
    def line(label, rs):
        valid = [r for r in rs if r["outcome"] != "invalid"]
        ok = [r for r in valid if r["outcome"] == "certified"]
        walls = [float(r["wall_s"]) for r in valid]
        med = statistics.median(walls) if walls else float("nan")
        worst = max(walls) if walls else float("nan")
        pct = 100.0 * len(ok) / len(valid) if valid else float("nan")
        print(f"{label:<18}{len(ok):>9}{len(valid) - len(ok):>8}{len(rs) - len(valid):>9}"
              f"{pct:>9.1f}{med:>10.2f}{worst:>10.2f}")

    print(f"\n{'scenario':<18}{'certified':>9}{'failed':>8}{'invalid':>9}{'% valid':>9}"
          f"{'median s':>10}{'slowest s':>10}")
    for sc in sorted({r["scenario"] for r in rows}):
        line(sc, [r for r in rows if r["scenario"] == sc])
    line("all", rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", required=True, type=Path,
                    help="folder of <scenario>_panda/ folders (the unpacked archive's problems/)")
    ap.add_argument("--only", default="", help="comma-separated scenarios (default: all)")
    ap.add_argument("--first", type=int, default=1)
    ap.add_argument("--last", type=int, default=10**6)
    ap.add_argument("--timeout", type=float, default=300.0, help="s per problem")
    ap.add_argument("--csv", type=Path, default=None, help="append rows here; resume from it")
    ap.add_argument("--keep", type=Path, default=None,
                    help="folder for each problem's result JSON and output")
    args = ap.parse_args()
    if not args.problems.is_dir():
        ap.error(f"--problems {args.problems}: not a folder")
    os.environ.setdefault("STRONGARM_CACHE", tempfile.mkdtemp(prefix="strongarm-bench-mbm-"))
    done: dict[tuple[str, int], dict] = {}
    if args.csv and args.csv.is_file():
        with args.csv.open() as f:
            for r in csv.DictReader(f):
                done[(r["scenario"], int(r["problem"]))] = r
    only = {s for s in args.only.split(",") if s} or None
    rows = []
    writer = None
    if args.csv:
        new = not args.csv.is_file()
        fh = args.csv.open("a", newline="")
        writer = csv.DictWriter(fh, FIELDS)
        if new:
            writer.writeheader()
    print(f"{'scenario':<18}{'#':>5}  {'outcome':<10}{'wall s':>8}{'T s':>10}  detail")
    for scenario, num, req, scene in problems(args.problems, only, args.first, args.last):
        if (scenario, num) in done:
            rows.append(done[(scenario, num)])
            continue
        why = validity(req, scene)
        if why:
            row = {"outcome": "invalid", "wall_s": "0", "duration_s": "", "exit": "",
                   "detail": why[:200]}
        else:
            with tempfile.TemporaryDirectory() as tmp:
                row = run_one(req, scene, args.timeout, Path(tmp), args.keep)
        row = {"scenario": scenario, "problem": num, **row}
        rows.append(row)
        print(f"{scenario:<18}{num:>5}  {row['outcome']:<10}{float(row['wall_s']):>8.2f}"
              f"{row['duration_s']:>10}  {row['detail'][:90]}", flush=True)
        if writer:
            writer.writerow(row)
            fh.flush()
    summary(rows)


if __name__ == "__main__":
    main()
