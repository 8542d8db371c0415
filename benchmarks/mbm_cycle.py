"""Cycle-time columns of ``bench_mbm.py``: T of the first and of the returned plan, the
reference T and the ratio, and the plan's acceleration, jerk and torque-rate peaks as
fractions of the Panda controller's limits (libfranka's, whatever limits the run planned
under: a run with ``--profile none`` shows how far past them a URDF-only plan goes).

The peaks are measured by strongarm's own certificate check
(:func:`strongarm.certify.verification.check_trajectory_limits`: the dense grid, both sides
of every knot, the search between samples) against libfranka's numbers, on the returned
trajectory and the robot that carries the payload.

The reference (``docs/bench/mbm_reference.csv``) is the best certified T known per problem:
written by a long run (``--improve true --time-limit 120 --write-reference FILE``), and a
later run's ratio divides by ``min(reference, its own T)`` -- never by a larger one.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

KEY = ("robot", "mass_kg", "scenario", "problem")
COLUMNS = ["first_s", "ref_s", "ratio", "acc_frac", "jerk_frac", "torque_rate_frac"]


def peaks(robot, trajectory) -> dict[str, str]:
    """The acceleration, jerk and torque-rate peaks of ``trajectory`` (the Panda's first 7
    joints) as fractions of libfranka's limits; empty for another arm."""
    import numpy as np

    import strongarm as sa
    from strongarm.certify.verification import check_trajectory_limits
    from strongarm.model.robots.profiles import PANDA

    names = list(robot.joint_names)
    if not PANDA.matches(names):
        return {}
    v = PANDA.values_for(names)
    big = np.full(robot.dof, 1e9)  # torques are not asked here
    lim = sa.Limits(-big, big, max_acceleration=v["max_acceleration"],
                    max_jerk=v["max_jerk"], max_torque_rate=v["max_torque_rate"])
    by = check_trajectory_limits(robot, lim, trajectory).by_kind
    return {"acc_frac": f"{1 + by['acceleration']:.4f}", "jerk_frac": f"{1 + by['jerk']:.4f}",
            "torque_rate_frac": f"{1 + by['torque_rate']:.4f}"}


def cycle(robot, trajectory, anytime: dict | None) -> dict[str, str]:
    """The columns of a certified plan but the reference's: ``robot`` carries the payload,
    ``anytime`` is the result's record of the anytime request (its first plan's T)."""
    first = (anytime or {}).get("path_timed_duration_s")
    return {"first_s": f"{first:.6g}" if first else ""} | peaks(robot, trajectory)


def read_reference(path: Path | None) -> dict[tuple, float]:
    """Best known T (s) per (robot, mass_kg, scenario, problem)."""
    if path is None or not path.is_file():
        return {}
    with path.open() as f:
        return {(r["robot"], float(r["mass_kg"]), r["scenario"], int(r["problem"])):
                float(r["reference_s"]) for r in csv.DictReader(f) if r.get("reference_s")}


def with_ratio(row: dict, reference: dict[tuple, float]) -> dict:
    """``row`` with ``ref_s`` = min(reference, its own T) and ``ratio`` = T / ref_s; without a
    reference for the problem, neither (a ratio to itself would read 1)."""
    key = (row["robot"], float(row["mass_kg"]), row["scenario"], int(row["problem"]))
    if not row.get("duration_s") or key not in reference:
        return row
    T = float(row["duration_s"])
    ref = min(reference[key], T)
    return row | {"ref_s": f"{ref:.6g}", "ratio": f"{T / ref:.4f}"}


def write_reference(path: Path, rows: list[dict]) -> None:
    """Merge the certified rows' T into the reference file at ``path``: min(kept, new)."""
    known = read_reference(path)
    for r in rows:
        if r.get("outcome") == "certified" and r.get("duration_s"):
            key = (r["robot"], float(r["mass_kg"]), r["scenario"], int(r["problem"]))
            known[key] = min(known.get(key, math.inf), float(r["duration_s"]))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    with tmp.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow([*KEY, "reference_s"])
        for key in sorted(known):
            w.writerow([*key, f"{known[key]:.6g}"])
    tmp.replace(path)


def summary(rows: list[dict]) -> None:
    """Per mode and scenario: the median and largest ratio to the reference, the median T
    of the first plan over the returned one, the largest peaks."""
    def num(r, k):
        return float(r[k]) if r.get(k) else math.nan

    def med(v):
        v = sorted(x for x in v if not math.isnan(x))
        return v[len(v) // 2] if v else math.nan

    for mode in sorted({r["mode"] for r in rows}):
        mr = [r for r in rows if r["mode"] == mode and r.get("outcome") == "certified"]
        print(f"\n{mode} mode: cycle time of the certified plans (T / reference; first: "
              "path-timed T / returned T; peaks: fractions of libfranka's limits)")
        print(f"{'scenario':<22}{'median':>8}{'max':>8}{'first':>8}{'optimised':>11}"
              f"{'acc':>7}{'jerk':>7}{'dtau':>7}")
        for sc in [*sorted({r["scenario"] for r in mr}), "all"]:
            rs = [r for r in mr if sc in ("all", r["scenario"])]
            ratios = [num(r, "ratio") for r in rs]
            firsts = [num(r, "first_s") / num(r, "duration_s") for r in rs]
            opt = sum(r.get("plan") == "optimised" for r in rs)
            peak = [max((num(r, k) for r in rs), default=math.nan)
                    for k in ("acc_frac", "jerk_frac", "torque_rate_frac")]
            print(f"{sc:<22}{med(ratios):>8.3f}{max(ratios, default=math.nan):>8.3f}"
                  f"{med(firsts):>8.3f}{opt:>6}/{len(rs):<4}"
                  + "".join(f"{p:>7.2f}" for p in peak))
