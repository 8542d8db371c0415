"""MotionBenchMaker: success and wall time per problem, cold (a process each) and warm.

Each problem of ``--problems DIR`` (``DIR/<scenario>_panda/requestNNNN.yaml`` +
``sceneNNNN.yaml``, as the archive in ``shared/benchmarks/motionbenchmaker`` unpacks) is
posed as a user would: a spec file that names the two MoveIt files (``[task] moveit``,
``[scene] moveit``), the example-robot-data Panda with its fingers locked (the request's
0.065 m clamped to the URDF's 0.04 m), a payload of ``--mass`` kg (3 kg, the Panda's rating,
by default) at ``panda_hand_tcp``, its default limits (below), margin 0 (the benchmark's own meaning
of collision-free; the SRDF's and the scene's allowed pairs excepted) and **default settings
otherwise** -- one set for every scenario and problem. Two modes:

* ``cold``: ``strongarm solve SPEC --out R.json`` in its own process, timed from outside
  (process start, imports and the result file included);
* ``warm``: one Python process; one problem of warm-up (not counted), then every problem
  through the Python API (``sa.load_spec`` + ``sa.solve``), timed around those two calls.

A problem is *invalid* when its start or goal posture penetrates (exact mesh distance < 0)
for a checked pair or lies outside the model's joint limits, and *unholdable* when its start
or goal posture cannot hold the payload at rest within the torque limits (gravity alone
needs more than a joint's limit there): both counted apart, never as solved (an
unholdable problem is still run, and its outcome shown).
Outcomes: ``certified`` (exit 0 / ``success``: limits, forward simulation and clearance
between samples on the exact meshes), ``failed`` (exit 1, or exit 2 on a valid problem, or
the per-problem time limit).

Usage::

    python benchmarks/bench_mbm.py --problems /tmp/mbm/problems [--mode cold|warm|both]
        [--robot panda|ur5] [--mass 3] [--only box,cage] [--first 1 --last 20] [--timeout 300]
        [--profile auto|none] [--improve auto|true|false] [--time-limit S] [--starts N]
        [--reference F] [--write-reference F] [--csv docs/bench_mbm.csv] [--keep DIR]

``--robot ur5`` poses the same scenes for a second arm: the example-robot-data UR5 (no
gripper model; the payload, ``--mass`` kg, 0.15 m beyond ``tool0``, where a Robotiq 2F-85
holds a part), its task the two tool poses of the Panda problem (the Panda's
``panda_hand_tcp`` placements at its start and goal postures, ``tool0`` 0.15 m behind
them) given as ``start_pose`` / ``end_pose`` and turned into postures by strongarm's own
inverse kinematics. These are not the benchmark's UR5 problems (its UR5 + Robotiq model
and scenes are not in the shared set): a pose no UR5 branch reaches clear of the scene
(most cage problems: the UR5's wrist does not fit inside the cage) is counted invalid.

The Panda is posed with its default limits: the URDF's and the libfranka profile's
acceleration, jerk and torque-rate limits (``--profile none``: the URDF's alone). Each row also
gives the cycle time (:mod:`mbm_cycle`): the first (path-timed) plan's T, the returned plan's,
the reference T (``--reference``, default ``docs/bench/mbm_reference.csv``; a long run
``--improve true --time-limit 120 --write-reference FILE`` writes it) and their ratio, and the
plan's acceleration, jerk and torque-rate peaks as fractions of libfranka's limits. Each mode
starts with a warm-up problem in the benchmark's own process, which waits for the NLP kernels
compiled in the background (in the run's fresh cache): cold then means a process each with
the kernels on disk, as on a user's machine after a first run.

With ``--csv``, finished problems are appended as they end and skipped on a rerun (a long
run loses nothing and resumes).
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mbm_cycle import COLUMNS, cycle, read_reference, with_ratio, write_reference
from mbm_cycle import summary as cycle_summary

ARM = [f"panda_joint{i}" for i in range(1, 8)]
SPEC = """[robot]
urdf = "example:panda"
joints = {joints}
fixed = {{ panda_finger_joint1 = 0.04, panda_finger_joint2 = 0.04 }}

[robot.payload]
mass = {mass}                 # kg
frame = "panda_hand_tcp"
offset = [0.0, 0.0, 0.0]   # m

[limits]
profile = "{profile}"      # the URDF's limits and (auto) the Panda's libfranka profile

[task]
moveit = "{request}"

[scene]
moveit = "{scene}"
margin = 0.0               # m
"""
SPEC_UR5 = """[robot]
urdf = "example:ur5"

[robot.payload]
mass = {mass}                 # kg
frame = "tool0"
offset = [0.0, 0.0, {grip}]   # m: a gripper's length beyond the flange

[limits]
profile = "{profile}"

[task]
start_pose = {{ frame = "tool0", position = {p0}, quaternion = {q0} }}   # m, [x y z w]
end_pose = {{ frame = "tool0", position = {p1}, quaternion = {q1} }}

[scene]
moveit = "{scene}"
margin = 0.0               # m
"""
REFERENCE = Path(__file__).resolve().parent.parent / "docs" / "bench" / "mbm_reference.csv"
PROFILE = ["auto"]  # the specs' [limits] profile (--profile)
UR5_GRIP = 0.15  # m, tool0 to the part (a Robotiq 2F-85's fingertips)
FIELDS = ["mode", "robot", "mass_kg", "scenario", "problem", "outcome", "holdable", "wall_s",
          "duration_s", "plan", "exit", *COLUMNS, "detail"]
SOLVE = {"improve": "auto", "time_limit": None, "starts": None}  # --improve, --time-limit, --starts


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


def _robot(mass: float):
    import strongarm as sa
    from strongarm.model.robots.planar import Payload

    return sa.example_robot("panda", payload=Payload(mass, frame="panda_hand_tcp"),
                            fixed_positions={"panda_finger_joint1": 0.04,
                                             "panda_finger_joint2": 0.04})


def validity(request: Path, scene: Path, mass: float, robot: str = "panda"
             ) -> tuple[str, bool]:
    """("" for a valid problem, else why its start or goal posture is in collision), and
    whether both postures can hold ``mass`` at rest within the torque limits."""
    import numpy as np

    import strongarm as sa
    from strongarm.certify.clearance import check_postures
    from strongarm.errors import InputError

    if robot == "ur5":
        return _ur5_validity(request, scene, mass)
    robot = _robot(mass)
    req = sa.read_moveit_request(request, robot)
    robot = req.apply(robot)
    sc = sa.read_moveit_scene(scene, robot).scene
    lim = robot.default_limits()
    for label, q in (("start", req.task.start_position), ("goal", req.task.end_position)):
        out = np.flatnonzero((q < lim.position_lower - 1e-9) | (q > lim.position_upper + 1e-9))
        if out.size:  # a posture this model cannot take: invalid for it, as a collision is
            j = int(out[0])
            return (f"the {label} posture is outside the joint limits: {robot.joint_names[j]} "
                    f"= {q[j]:.4g} rad, limits [{lim.position_lower[j]:.4g}, "
                    f"{lim.position_upper[j]:.4g}]"), True
    holdable = True
    for q in (req.task.start_position, req.task.end_position):
        g = robot.inverse_dynamics(q, np.zeros_like(q), np.zeros_like(q))
        holdable &= bool(np.all((g <= lim.torque_upper) & (g >= lim.torque_lower)))
    try:
        check_postures(robot, sc, req.task)
    except InputError as err:
        return str(err), holdable
    return "", holdable


def _ur5_poses(request: Path) -> list[tuple[list[float], list[float]]]:
    """(position m, quaternion [x y z w]) of ``tool0`` at the Panda problem's two ends."""
    import strongarm as sa
    from strongarm.model.frames import FrameKinematics
    from strongarm.model.posetask import _quaternion

    panda = _robot(0.0)
    tcp = FrameKinematics(panda, "panda_hand_tcp")
    req = sa.read_moveit_request(request, panda)
    out = []
    for q in (req.task.start_position, req.task.end_position):
        R, p = tcp.placement(q)
        out.append(([float(x) for x in p - R[:, 2] * UR5_GRIP],
                    [float(x) for x in _quaternion(R)]))
    return out


def _spec(work: Path, request: Path, scene: Path, mass: float, robot: str = "panda") -> Path:
    spec = work / "spec.toml"
    if robot == "ur5":
        (p0, q0), (p1, q1) = _ur5_poses(request)
        spec.write_text(SPEC_UR5.format(mass=mass, grip=UR5_GRIP, p0=p0, q0=q0, p1=p1, q1=q1,
                                        scene=scene.resolve(), profile=PROFILE[0]))
    else:
        spec.write_text(SPEC.format(joints=ARM, request=request.resolve(),
                                    scene=scene.resolve(), mass=mass, profile=PROFILE[0]))
    return spec


def run_cold(request: Path, scene: Path, timeout: float, work: Path, mass: float,
             keep: Path | None = None, robot: str = "panda") -> dict:
    spec = _spec(work, request, scene, mass, robot)
    out = work / "r.json"
    cmd = [str(Path(sys.executable).parent / "strongarm"), "solve", str(spec), "--out", str(out),
           "--no-progress"]
    if isinstance(SOLVE["improve"], bool):  # else strongarm's default, auto
        cmd.append("--improve" if SOLVE["improve"] else "--no-improve")
    if SOLVE["time_limit"] is not None:
        cmd += ["--time-limit", str(SOLVE["time_limit"])]
    if SOLVE["starts"] is not None:
        cmd += ["--starts", str(SOLVE["starts"])]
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
    duration, plan, extra = "", "", {}
    if code == 0 and out.is_file():
        import strongarm as sa
        from strongarm.files.plans import plan_of

        saved = sa.load_result(out)
        duration, plan = f"{saved.duration:.6g}", str(saved.data.get("plan_kind") or "")
        p = plan_of(saved)
        extra = cycle(p.robot, p.trajectory, saved.data.get("anytime"))
    first = next((ln for ln in text.splitlines() if ln.startswith(("SUCCESS", "FAILED",
                                                                   "error", "strongarm"))),
                 text.strip().splitlines()[-1] if text.strip() else "")
    return {"outcome": "certified" if code == 0 else "failed", "wall_s": f"{wall:.3f}",
            "duration_s": duration, "plan": plan, "exit": code, "detail": first[:200], **extra}


def run_warm(request: Path, scene: Path, work: Path, mass: float,
             robot: str = "panda") -> dict:
    import strongarm as sa

    spec_path = _spec(work, request, scene, mass, robot)
    t0 = time.perf_counter()
    try:
        spec = sa.load_spec(spec_path)
        more = {} if SOLVE["starts"] is None else {"starts": SOLVE["starts"]}
        res = sa.solve(sa.Request(spec.robot, spec.task, spec.limits, scene=spec.scene),
                       improve=SOLVE["improve"], time_limit=SOLVE["time_limit"], **more)
    except (ValueError, sa.InputError) as err:
        return {"outcome": "failed", "wall_s": f"{time.perf_counter() - t0:.3f}",
                "duration_s": "", "plan": "", "exit": 2, "detail": str(err)[:200]}
    wall = time.perf_counter() - t0
    extra = cycle(res.problem.robot, res.trajectory, res.get("anytime")) if res.success else {}
    return {"outcome": "certified" if res.success else "failed", "wall_s": f"{wall:.3f}",
            "duration_s": f"{res.duration:.6g}" if res.success else "",
            "plan": str(res.get("plan_kind") or ""), "exit": 0 if res.success else 1,
            "detail": res.message[:200], **extra}


def _kernels_built(timeout: float = 600.0) -> None:
    """Wait for the NLP kernels a request under a time limit compiles in the background
    (strongarm.nlp.compiled: the VM meanwhile): warm means compiled."""
    import threading

    for t in threading.enumerate():
        if t is not threading.current_thread() and t.daemon:
            t.join(timeout)


def _ur5_validity(request: Path, scene: Path, mass: float) -> tuple[str, bool]:
    """As :func:`validity` for the UR5 posing: invalid when a tool pose has no branch clear
    of the scene; unholdable when the branches strongarm keeps cannot hold ``mass``."""
    import tempfile

    import numpy as np

    import strongarm as sa
    from strongarm.errors import InputError

    with tempfile.TemporaryDirectory() as tmp:
        try:
            spec = sa.load_spec(_spec(Path(tmp), request, scene, mass, "ur5"))
        except (InputError, ValueError) as err:
            return str(err), True
    lim, robot = spec.limits, spec.robot
    holdable = True
    for q in (spec.task.start_position, spec.task.end_position):
        g = robot.inverse_dynamics(q, np.zeros_like(q), np.zeros_like(q))
        holdable &= bool(np.all((g <= lim.torque_upper) & (g >= lim.torque_lower)))
    return "", holdable


def _percentile(v: list[float], p: float) -> float:
    if not v:
        return float("nan")
    v = sorted(v)
    k = (len(v) - 1) * p / 100.0
    lo = int(k)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def summary(rows: list[dict]) -> None:
    """Per mode and scenario: certified of the valid and holdable problems, median, 95th
    percentile and slowest wall time (s) over them; invalid and unholdable counted apart."""
    def line(label, rs):
        valid = [r for r in rs if r["outcome"] != "invalid"]
        held = [r for r in valid if r.get("holdable", "True") == "True"]
        ok = [r for r in held if r["outcome"] == "certified"]
        walls = [float(r["wall_s"]) for r in held]
        pct = 100.0 * len(ok) / len(held) if held else float("nan")
        other = [r for r in valid if r not in held]
        other_ok = sum(r["outcome"] == "certified" for r in other)
        print(f"{label:<22}{len(ok):>5}/{len(held):<5}{pct:>7.1f}{_percentile(walls, 50):>9.2f}"
              f"{_percentile(walls, 95):>9.2f}{max(walls, default=float('nan')):>9.2f}"
              f"{len(rs) - len(valid):>8}{len(other):>7} ({other_ok})")

    for mode in sorted({r["mode"] for r in rows}):
        mr = [r for r in rows if r["mode"] == mode]
        arm = mr[0].get("robot") or "panda"
        print(f"\n{mode} mode, {arm}, {mr[0]['mass_kg']} kg: certified of the valid holdable "
              "problems; wall s over them")
        print(f"{'scenario':<22}{'certified':>11}{'%':>7}{'median':>9}{'p95':>9}{'slowest':>9}"
              f"{'invalid':>8}{'unheld (certified)':>19}")
        for sc in sorted({r["scenario"] for r in mr}):
            line(sc, [r for r in mr if r["scenario"] == sc])
        line("all", mr)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", required=True, type=Path,
                    help="folder of <scenario>_panda/ folders (the unpacked archive's problems/)")
    ap.add_argument("--mode", choices=("cold", "warm", "both"), default="both")
    ap.add_argument("--robot", choices=("panda", "ur5"), default="panda",
                    help="the benchmark's Panda, or a UR5 given the Panda problems' tool poses")
    ap.add_argument("--mass", type=float, default=3.0,
                    help="payload (kg) at panda_hand_tcp (ur5: 0.15 m beyond tool0)")
    ap.add_argument("--profile", choices=("auto", "none"), default="auto",
                    help="the vendor limit profile (auto: the Panda's libfranka acceleration, "
                         "jerk and torque-rate limits; none: the URDF's limits alone)")
    ap.add_argument("--improve", choices=("auto", "true", "false"), default="auto",
                    help="the NLP after the first plan (strongarm solve's default: auto)")
    ap.add_argument("--time-limit", type=float, default=None,
                    help="s per request (default: strongarm's, 10 s in a scene)")
    ap.add_argument("--starts", type=int, default=None,
                    help="NLP starts from further paths with --improve true (default: "
                         "strongarm's); a reference run asks more")
    ap.add_argument("--reference", type=Path, default=REFERENCE,
                    help="best known T per problem (default docs/bench/mbm_reference.csv): "
                         "ratios divide by min(it, the run's own T)")
    ap.add_argument("--write-reference", type=Path, default=None,
                    help="merge this run's certified T into this reference file (min)")
    ap.add_argument("--only", default="", help="comma-separated scenarios (default: all)")
    ap.add_argument("--first", type=int, default=1)
    ap.add_argument("--last", type=int, default=10**6)
    ap.add_argument("--timeout", type=float, default=300.0, help="s per problem (cold)")
    ap.add_argument("--csv", type=Path, default=None, help="append rows here; resume from it")
    ap.add_argument("--keep", type=Path, default=None,
                    help="folder for each problem's result JSON and output (cold)")
    args = ap.parse_args()
    PROFILE[0] = args.profile
    SOLVE["improve"] = {"auto": "auto", "true": True, "false": False}[args.improve]
    SOLVE["time_limit"] = args.time_limit
    SOLVE["starts"] = args.starts
    reference = read_reference(args.reference)
    if not args.problems.is_dir():
        ap.error(f"--problems {args.problems}: not a folder")
    os.environ.setdefault("STRONGARM_CACHE", tempfile.mkdtemp(prefix="strongarm-bench-mbm-"))
    done: dict[tuple, dict] = {}
    if args.csv and args.csv.is_file():
        with args.csv.open() as f:
            for r in csv.DictReader(f):
                done[(r["mode"], r.get("robot") or "panda", float(r["mass_kg"]), r["scenario"],
                      int(r["problem"]))] = r
    only = {s for s in args.only.split(",") if s} or None
    todo = list(problems(args.problems, only, args.first, args.last))
    modes = ("cold", "warm") if args.mode == "both" else (args.mode,)
    rows = []
    writer = None
    if args.csv:
        new = not args.csv.is_file()
        fields = FIELDS
        if not new:  # a file of an earlier version keeps its own columns
            with args.csv.open() as f:
                fields = next(csv.reader(f), FIELDS)
        fh = args.csv.open("a", newline="")
        writer = csv.DictWriter(fh, fields, extrasaction="ignore")
        if new:
            writer.writeheader()
    checked = {}
    for mode in modes:
        print(f"\n{mode} mode, {args.robot}, {args.mass:g} kg\n{'scenario':<18}{'#':>5}  "
              f"{'outcome':<10}{'wall s':>8}{'T s':>10}  {'plan':<11}detail")
        # warm mode: one problem of warm-up in this process; cold mode too, so that the
        # processes find the NLP kernels compiled in the run's cache, as a user's second
        # run finds them in ~/.cache/strongarm (a process under a time limit never waits
        # for the compiler: it would plan every request on CasADi's VM)
        warmed = False
        for scenario, num, req, scene in todo:
            key = (mode, args.robot, args.mass, scenario, num)
            if key in done:
                rows.append(done[key])
                continue
            if (scenario, num) not in checked:
                checked[(scenario, num)] = validity(req, scene, args.mass, args.robot)
            why, holdable = checked[(scenario, num)]
            if why:
                row = {"outcome": "invalid", "wall_s": "0", "duration_s": "", "plan": "",
                       "exit": "", "detail": why[:200]}
            else:
                with tempfile.TemporaryDirectory() as tmp:
                    if not warmed:  # one problem of warm-up, not counted
                        run_warm(req, scene, Path(tmp), args.mass, args.robot)
                        _kernels_built()
                        warmed = True
                    row = (run_cold(req, scene, args.timeout, Path(tmp), args.mass, args.keep,
                                    args.robot)
                           if mode == "cold" else
                           run_warm(req, scene, Path(tmp), args.mass, args.robot))
            row = with_ratio({"mode": mode, "robot": args.robot, "mass_kg": args.mass,
                              "scenario": scenario, "problem": num, "holdable": str(holdable),
                              **row}, reference)
            rows.append(row)
            print(f"{scenario:<18}{num:>5}  {row['outcome']:<10}{float(row['wall_s']):>8.2f}"
                  f"{row['duration_s']:>10}  {row['plan']:<11}"
                  f"{'' if holdable else '(unheld) '}{row['detail'][:80]}", flush=True)
            if writer:
                writer.writerow(row)
                fh.flush()
    rows = [{k: str(v) for k, v in r.items()} for r in rows]
    summary(rows)
    cycle_summary(rows)
    if args.write_reference:
        write_reference(args.write_reference, rows)


if __name__ == "__main__":
    main()
