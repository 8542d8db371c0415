"""``strongarm batch`` on MotionBenchMaker problems: local workers against a Dask
``LocalCluster`` of as many worker processes, and the resume of a finished run.

Usage::

    .venv/bin/python benchmarks/bench_batch.py --problems DIR [--scenario box_panda]
        [--first 1] [--last 10] [--jobs 2] [--mass 3] [--no-improve]

``DIR`` is where ``../shared/benchmarks/motionbenchmaker/panda-0001-0020.tar.bz2`` was
unpacked (it holds ``problems/<scenario>/request0001.yaml``, ...). Each problem becomes a
spec as ``benchmarks/bench_mbm.py`` poses it (the Panda, the payload at
``panda_hand_tcp``, the URDF's and libfranka's limits); the folder is planned three
times into fresh output directories of a temporary folder: on ``--jobs`` local
processes, again there (the resume: nothing should be planned), and on a Dask
``LocalCluster`` of ``--jobs`` worker processes with one thread each. Prints the wall
time of each run, the outcomes, and how many answers are the same plan on both engines
(success, T and the decision vector equal; the documents' timings and the messages that
quote them aside). A path-timed plan may differ between runs under load: the anytime
request's path search has time-bounded steps (the differing requests are listed with
their T both ways).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_mbm import ARM, SPEC  # noqa: E402 - the problems as bench_mbm poses them


def _specs(problems: Path, scenario: str, first: int, last: int, mass: float,
           folder: Path) -> int:
    folder.mkdir()
    n = 0
    for k in range(first, last + 1):
        request = problems / "problems" / scenario / f"request{k:04d}.yaml"
        scene = problems / "problems" / scenario / f"scene{k:04d}.yaml"
        if request.is_file() and scene.is_file():
            (folder / f"{scenario}-{k:04d}.toml").write_text(SPEC.format(
                joints=ARM, request=request.resolve(), scene=scene.resolve(), mass=mass,
                profile="auto"))
            n += 1
    return n


PLAN = ("success", "duration", "x", "n_splines")


def _plan(doc: dict) -> tuple:
    return tuple(doc.get(k) for k in PLAN)


def _timed(label: str, **kw):
    import strongarm as sa

    t0 = time.perf_counter()
    s = sa.solve_batch(**kw)
    wall = time.perf_counter() - t0
    counts = {k: s.count(k) for k in ("certified", "not-found", "bad-input", "error")}
    print(f"{label:<28} {wall:8.1f} s  planned {s.ran:3d}, skipped {s.skipped:3d}  {counts}",
          flush=True)
    return s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", required=True, type=Path)
    ap.add_argument("--scenario", default="box_panda")
    ap.add_argument("--first", type=int, default=1)
    ap.add_argument("--last", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--mass", type=float, default=3.0, help="kg (default 3)")
    ap.add_argument("--no-improve", dest="improve", action="store_const", const=False,
                    default="auto")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench-batch-"))
    n = _specs(args.problems, args.scenario, args.first, args.last, args.mass,
               work / "requests")
    print(f"{n} problems of {args.scenario}, {args.mass:g} kg, improve={args.improve}, "
          f"{args.jobs} workers; load average {os.getloadavg()[0]:.2f}; in {work}")
    common = {"directory": str(work / "requests"), "improve": args.improve}
    local = _timed(f"local, --jobs {args.jobs}", out=str(work / "local"), jobs=args.jobs,
                   **common)
    _timed("local again (resume)", out=str(work / "local"), jobs=args.jobs, **common)
    from dask.distributed import Client, LocalCluster

    t0 = time.perf_counter()
    with LocalCluster(n_workers=args.jobs, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        print(f"{'Dask cluster start':<28} {time.perf_counter() - t0:8.1f} s", flush=True)
        remote = _timed(f"Dask, {args.jobs} workers", out=str(work / "dask"),
                        scheduler=client, **common)
    same = 0
    for a, b in zip(local.rows, remote.rows, strict=True):
        if a.answer and b.answer:
            da = json.loads((work / "local" / a.answer).read_text())
            db = json.loads((work / "dask" / b.answer).read_text())
            if _plan(da) == _plan(db):
                same += 1
            else:
                print(f"  {a.name}: local T = {da.get('duration')} s, Dask T = "
                      f"{db.get('duration')} s")
        else:
            same += a.outcome == b.outcome and a.message == b.message
    print(f"same plan on both engines: {same} of {len(local.rows)}; load average "
          f"{os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
