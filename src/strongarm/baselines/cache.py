"""Cache of the direct-transcription baselines, keyed by everything that defines them.

Two kinds are kept, each as its JSON form under ``$STRONGARM_CACHE`` (default
``~/.cache/strongarm``)/``<kind>/<key>.json``:

* ``timeoptimal``: the time-optimal (Bang-bang) trajectory of a robot, task and limits
  (:func:`strongarm.baselines.timeoptimal.solve_time_optimal`);
* ``effort``: the minimum-effort bound of a robot, task, limits and horizon
  (:func:`strongarm.baselines.effortbound.solve_effort_bound`).

The key hashes the full description of the robot (including payload), the task, the
limits and the settings that change the answer, so changing any of them means a new
baseline is computed. Unverified results are stored too (they still make good seeds);
:func:`load` returns them only when asked (``verified=False``).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from ..files.atomic import _clean, write_json

KINDS = ("timeoptimal", "effort")
# part of every key: raised whenever the computation changes its answers, so a result
# (verified or not) computed by older code is never read back
CACHE_VERSION = 3
# JSON of the time-optimal baseline, when computed here for another caller
TIME_OPTIMAL_GUESSES = 64  # the bangbang default: 8 miss the best minima of T2 and T4
TIME_OPTIMAL_SAMPLES = 501


def cache_dir(kind: str = "timeoptimal") -> Path:
    """Folder of one kind of baseline."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    root = Path(os.environ.get("STRONGARM_CACHE", Path.home() / ".cache" / "strongarm"))
    return root / kind


def key(robot, task, limits, **settings) -> str:
    """Hash of robot, task, limits and ``settings`` (JSON-able values)."""
    blob = json.dumps(_clean([CACHE_VERSION, robot.describe(), task.to_dict(),
                              limits.to_dict(), settings or None]), sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:32]


def store(robot, task, limits, data: dict, kind: str = "timeoptimal", **settings) -> Path:
    """Keep a baseline's JSON (verified or not; one without a trajectory is ignored)."""
    d = cache_dir(kind)
    path = d / f"{key(robot, task, limits, **settings)}.json"
    if data.get("t"):
        try:
            d.mkdir(parents=True, exist_ok=True)
            write_json(str(path), data)
        except OSError:  # an unwritable cache only costs a recomputation next time
            pass
    return path


def load(robot, task, limits, kind: str = "timeoptimal", verified: bool = True,
         **settings) -> dict | None:
    """The cached baseline JSON for exactly these inputs, if any (only a verified one
    unless ``verified`` is False)."""
    path = cache_dir(kind) / f"{key(robot, task, limits, **settings)}.json"
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or (verified and not data.get("success")):
        return None
    return data


def lookup(robot, task, limits) -> float | None:
    """Cached time-optimal duration (s), or None."""
    data = load(robot, task, limits)
    return None if data is None else float(data["duration"])


def time_optimal(robot, task, limits, intervals: int = 100,
                 guesses: int = TIME_OPTIMAL_GUESSES, seed: int = 0,
                 samples: int = TIME_OPTIMAL_SAMPLES, use_cache: bool = True,
                 jobs: int | None = None, progress=None) -> dict:
    """The time-optimal result as JSON (verified or not: see ``success``), from the cache
    or computed (and cached)."""
    from .timeoptimal import solve_time_optimal

    if use_cache:
        hit = load(robot, task, limits, verified=False)
        if hit is not None and len(hit.get("t", [])) >= samples:
            return hit
    res = solve_time_optimal(robot, task, limits, n_intervals=intervals, guesses=guesses,
                             seed=seed, jobs=jobs, progress=progress)
    data = res.to_dict(samples)
    store(robot, task, limits, data)
    return data


def unit_limits(limits):
    """``(m, limits / m)`` with m the largest torque magnitude (N*m), the scaled limits
    rounded to 12 digits so that limits of one shape give one cache key."""
    from dataclasses import replace

    import numpy as np

    m = float(max(limits.torque_range()))
    unit = limits.scaled(1.0 / m)

    def r(v):
        return np.where(np.isfinite(v), np.round(v, 12), v)

    return m, replace(unit, torque_lower=r(unit.torque_lower),
                      torque_upper=r(unit.torque_upper),
                      stall_torque=r(unit.stall_torque), description="normalised")


def effort_bound(robot, task, limits, max_duration: float, guesses: int = 32,
                 seed: int = 0, intervals: int = 100, samples: int = 201,
                 use_cache: bool = True, jobs: int | None = None, progress=None) -> dict:
    """The minimum-effort bound as JSON (with its best distinct direct solutions under
    ``candidates``), from the cache or computed (and cached).

    The bound is computed for the limits divided by their largest magnitude m (its
    answer scales: s times the given limits is s / m times those), so limits of the
    same shape -- 50 %/75 % and 100 %/150 % of static effort, every level of the second
    analysis -- share one computation and one answer. ``limit_scale`` values returned
    are relative to ``limits``.
    """
    from .effortbound import solve_effort_bound

    m, unit = unit_limits(limits)
    settings = {"max_duration": float(max_duration), "guesses": int(guesses),
                "seed": int(seed), "intervals": int(intervals)}
    data = None
    if use_cache:
        hit = load(robot, task, unit, "effort", verified=False, **settings)
        if hit is not None and len(hit.get("t", [])) >= samples:
            data = hit
    if data is None:
        res = solve_effort_bound(robot, task, unit, max_duration=max_duration,
                                 n_intervals=intervals, guesses=guesses, seed=seed,
                                 jobs=jobs, progress=progress)
        data = res.to_dict(samples)
        store(robot, task, unit, data, "effort", **settings)
    out = dict(data, limits=limits.to_dict(), limit_scale=data["limit_scale"] / m)
    out["candidates"] = [dict(c, limit_scale=c["limit_scale"] / m)
                         for c in data.get("candidates") or []]
    return out
