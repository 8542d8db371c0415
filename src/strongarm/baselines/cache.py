"""Cache of the direct-transcription baselines, keyed by everything that defines them.

Two kinds are kept, each as its JSON form under ``$STRONGARM_CACHE`` (default
``~/.cache/strongarm``)/``<kind>/<key>.json``:

* ``timeoptimal``: the time-optimal (Bang-bang) trajectory of a robot, task and limits
  (:func:`strongarm.baselines.timeoptimal.solve_time_optimal`);
* ``effort``: the minimum-effort bound of a robot, task, limits and horizon
  (:func:`strongarm.baselines.effortbound.solve_effort_bound`).

The key hashes the full description of the robot (including payload), the task, the
limits and the settings that change the answer, so changing any of them means a new
baseline is computed. The number of guesses is not in the key: an entry serves every
request of at most as many guesses (more guesses only find better minima), and a
request of more replaces it. Unverified results are stored too (they still make good
seeds); :func:`load` returns them only when asked (``verified=False``). Every entry
read back is checked like a result file (:func:`strongarm.files.results.check_document`:
a damaged or hand-edited entry with NaN is recomputed, never used).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable
from contextlib import contextmanager
from pathlib import Path

from .. import defaults
from ..files.atomic import _clean, write_json
from ..files.results import check_document

KINDS = ("timeoptimal", "effort")
# part of every key: raised whenever the computation changes its answers, so a result
# (verified or not) computed by older code is never read back (4: IPOPT's caps on a
# guess count iterations, not seconds; guesses left the key)
CACHE_VERSION = 4
# JSON of the time-optimal baseline, when computed here for another caller
TIME_OPTIMAL_GUESSES = defaults.TIME_OPTIMAL_GUESSES
BOUND_GUESSES = defaults.BOUND_GUESSES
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


def guesses_of(data: dict) -> int:
    """How many guesses a baseline's JSON was computed from."""
    return len(data.get("guesses") or [])


def store(robot, task, limits, data: dict, kind: str = "timeoptimal", **settings) -> Path:
    """Keep a baseline's JSON (verified or not; one without a trajectory is ignored, and
    so is one from fewer guesses than the entry it would replace)."""
    d = cache_dir(kind)
    path = d / f"{key(robot, task, limits, **settings)}.json"
    if data.get("t"):
        old = load(robot, task, limits, kind, verified=False, **settings)
        if old is not None and guesses_of(old) > guesses_of(data):
            return path
        try:
            d.mkdir(parents=True, exist_ok=True)
            write_json(str(path), data)
        except OSError:  # an unwritable cache only costs a recomputation next time
            pass
    return path


def load(robot, task, limits, kind: str = "timeoptimal", verified: bool = True,
         guesses: int = 0, **settings) -> dict | None:
    """The cached baseline JSON for exactly these inputs, if any: only a verified one
    unless ``verified`` is False, computed from at least ``guesses`` guesses, and only
    one that passes :func:`~strongarm.files.results.check_document`."""
    path = cache_dir(kind) / f"{key(robot, task, limits, **settings)}.json"
    try:
        with open(path) as f:
            data = json.load(f)
        check_document(data, f"cached baseline {path}")
    except (OSError, ValueError):  # InputError is a ValueError: recompute, never use
        return None
    if (verified and not data.get("success")) or guesses_of(data) < guesses:
        return None
    return data


def lookup(robot, task, limits, guesses: int = 0) -> float | None:
    """Cached verified time-optimal duration (s) from at least ``guesses`` guesses, or None."""
    data = load(robot, task, limits, guesses=guesses, intervals=100, seed=0)
    return None if data is None else float(data["duration"])


def baseline_scene(robot, scene):
    """The scene the direct baselines of ``robot`` can keep, and what they leave out.

    Parameters
    ----------
    robot : RobotModel
    scene : Scene or None

    Returns
    -------
    tuple
        ``(scene or None, note or None)``: a planar arm's scene is kept (CasADi shapes);
        a URDF arm's is not (its exact meshes are measured outside CasADi), and the note
        says so in words.
    """
    from ..model.robots.planar import PlanarArm

    if scene is None or isinstance(robot, PlanarArm):
        return scene, None
    return None, ("the direct baselines (time-optimal T, minimum-effort bound) ignore this "
                  "URDF arm's scene: its meshes are measured outside CasADi")


def scene_key(scene) -> dict:
    """The scene's part of a key's settings: nothing without one (older entries stay
    valid).

    Parameters
    ----------
    scene : Scene or None

    Returns
    -------
    dict
    """
    # "clearance": entries in a scene whose clearance was checked with certify's check (an
    # entry without it sampled the planner's shapes and is not read back)
    return {} if scene is None else {"scene": scene.to_dict(), "clearance": "certified"}


def time_optimal(robot, task, limits, intervals: int = 100,
                 guesses: int = TIME_OPTIMAL_GUESSES, seed: int = 0,
                 samples: int = TIME_OPTIMAL_SAMPLES, use_cache: bool = True,
                 jobs: int | None = None, progress=None, refine: bool = True,
                 scene=None) -> dict:
    """The time-optimal result as JSON (verified or not: see ``success``), from the cache
    (an entry of at least ``guesses`` guesses) or computed (and cached).

    ``refine=False`` (a seed's need): the best direct solution of the guesses, without
    mesh doubling and Bang-bang switching times (they cost more than a few guesses);
    kept apart from the refined baselines, and a refined entry serves it too.
    ``scene``: a planar arm's scene, kept clear by the margin (part of the key).
    """
    from ..model.request import Request
    from .timeoptimal import solve_time_optimal

    settings = {"intervals": int(intervals), "seed": int(seed)} | scene_key(scene)
    kinds = [settings] if refine else [settings, settings | {"refine": False}]
    if use_cache:
        for kind in kinds:
            hit = load(robot, task, limits, verified=False, guesses=guesses, **kind)
            if hit is not None and len(hit.get("t", [])) >= samples:
                return hit
    res = solve_time_optimal(Request(robot, task, limits, scene=scene), n_intervals=intervals,
                             guesses=guesses, seed=seed, jobs=jobs, progress=progress,
                             refine_mesh=refine, bangbang=refine)
    data = res.to_dict(samples)
    store(robot, task, limits, data, **kinds[-1])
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


def _effort_settings(max_duration: float, seed: int, intervals: int, scene) -> dict:
    """The key settings of an effort bound (beside robot, task and the unit limits)."""
    # "search_step": the guesses' RK4 step (s; entries from fine steps throughout have none)
    return {"max_duration": float(max_duration), "seed": int(seed),
            "intervals": int(intervals),
            "search_step": defaults.BOUND_SEARCH_STEP} | scene_key(scene)


# effort-bound key -> guesses: bounds that a cache miss computes (see bounds_on_demand)
_ON_DEMAND: dict[str, int] = {}


@contextmanager
def bounds_on_demand(wanted: Iterable[tuple], guesses: int = BOUND_GUESSES):
    """Within this block, a cache miss on one of the ``wanted`` minimum-effort bounds
    computes it (in this process, one job) instead of returning None.

    For a caller that would otherwise compute every bound up front so that every
    reader finds it cached (the first analysis: most of its rows never read one): the
    readers get the same bound, computed only when one of them needs it, and once per
    cache even when several processes need it at the same time (see
    :func:`effort_bound`). Other bounds (other horizons, limit shapes) stay cached-only.

    Parameters
    ----------
    wanted : iterable of tuple
        ``(robot, task, limits, max_duration)`` of each bound (seed 0, 100 intervals,
        no scene: the defaults of :func:`effort_bound`); limits of the same shape share
        one bound.
    guesses : int
        Guesses of a bound computed here (a reader asking for more gets more).
    """
    keys = []
    for robot, task, limits, horizon in wanted:
        keys.append(key(robot, task, unit_limits(limits)[1],
                        **_effort_settings(horizon, 0, 100, None)))
    before = dict(_ON_DEMAND)
    _ON_DEMAND.update(dict.fromkeys(keys, int(guesses)))
    try:
        yield
    finally:
        _ON_DEMAND.clear()
        _ON_DEMAND.update(before)


def cached_effort_bound(robot, task, limits, max_duration: float, guesses: int = 0,
                        seed: int = 0, intervals: int = 100, samples: int = 201,
                        scene=None) -> dict | None:
    """The cached minimum-effort bound (see :func:`effort_bound`) from at least
    ``guesses`` guesses, or None: never computed here, except inside
    :func:`bounds_on_demand` for the bounds it names."""
    m, unit = unit_limits(limits)
    settings = _effort_settings(max_duration, seed, intervals, scene)
    hit = _cached_unit_bound(robot, task, unit, guesses, samples, settings)
    if hit is not None:
        return _relative(hit, limits, m)
    more = _ON_DEMAND.get(key(robot, task, unit, **settings))
    if more is None:
        return None
    return effort_bound(robot, task, limits, max_duration, max(int(guesses), more), seed,
                        intervals, samples, jobs=1, scene=scene)


def _cached_unit_bound(robot, task, unit, guesses: int, samples: int,
                       settings: dict) -> dict | None:
    """The cached bound of the unit limits ``unit`` (as stored), or None."""
    hit = load(robot, task, unit, "effort", verified=False, guesses=guesses, **settings)
    if hit is None or len(hit.get("t", [])) < samples:
        return None
    return hit


def _relative(data: dict, limits, m: float) -> dict:
    """A bound computed for ``limits / m``, relative to ``limits``."""
    out = dict(data, limits=limits.to_dict(), limit_scale=data["limit_scale"] / m)
    out["candidates"] = [dict(c, limit_scale=c["limit_scale"] / m)
                         for c in data.get("candidates") or []]
    return out


@contextmanager
def _exclusive(path: Path):
    """Hold an exclusive lock on ``path`` (created) for the block: processes computing
    the same baseline take turns, the later ones then find it cached. Without a lock
    (no ``fcntl``, an unwritable cache) the block just runs: a duplicate computation
    only costs time."""
    try:
        import fcntl

        path.parent.mkdir(parents=True, exist_ok=True)
        f = open(path, "a")  # noqa: SIM115 - closed below, after the lock is released
    except (ImportError, OSError):
        yield
        return
    try:
        try:
            fcntl.flock(f, fcntl.LOCK_EX)
        except OSError:
            pass
        yield
    finally:
        f.close()  # releases the lock


def effort_bound(robot, task, limits, max_duration: float, guesses: int = BOUND_GUESSES,
                 seed: int = 0, intervals: int = 100, samples: int = 201,
                 use_cache: bool = True, jobs: int | None = None, progress=None,
                 scene=None) -> dict:
    """The minimum-effort bound as JSON (with its best distinct direct solutions under
    ``candidates``), from the cache (an entry of at least ``guesses`` guesses) or
    computed (and cached).

    The bound is computed for the limits divided by their largest magnitude m (its
    answer scales: s times the given limits is s / m times those), so limits of the
    same shape -- 50 %/75 % and 100 %/150 % of static effort, every level of the second
    analysis -- share one computation and one answer. ``limit_scale`` values returned
    are relative to ``limits``. ``scene``: a planar arm's scene, kept clear by the
    margin (part of the key). Processes that need the same missing bound at the same
    time compute it once: the others wait for it (a lock file beside the entry).
    """
    from ..model.request import Request
    from .effortbound import solve_effort_bound

    m, unit = unit_limits(limits)
    settings = _effort_settings(max_duration, seed, intervals, scene)
    if use_cache:
        hit = _cached_unit_bound(robot, task, unit, guesses, samples, settings)
        if hit is not None:
            return _relative(hit, limits, m)
    name = key(robot, task, unit, **settings)
    with _exclusive(cache_dir("effort") / f"{name}.lock"):
        if use_cache:  # computed by another process while this one waited
            hit = _cached_unit_bound(robot, task, unit, guesses, samples, settings)
            if hit is not None:
                return _relative(hit, limits, m)
        res = solve_effort_bound(Request(robot, task, unit, scene=scene,
                                         max_duration=max_duration),
                                 n_intervals=intervals, guesses=guesses, seed=seed,
                                 jobs=jobs, progress=progress,
                                 search_step=settings["search_step"])
        data = res.to_dict(samples)
        store(robot, task, unit, data, "effort", **settings)
    return _relative(data, limits, m)
