"""Cache of time-optimal (Bang-bang) baselines, keyed by robot, task and limits.

A baseline is stored as its JSON form under ``$STRONGARM_CACHE`` (default
``~/.cache/strongarm``)/``timeoptimal/<key>.json``. The key hashes the full description
of the robot (including payload), the task and the limits, so changing any of them
means a new baseline is computed.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from .jsonio import _clean, write_json


def cache_dir() -> Path:
    root = Path(os.environ.get("STRONGARM_CACHE", Path.home() / ".cache" / "strongarm"))
    return root / "timeoptimal"


def key(robot, task, limits) -> str:
    blob = json.dumps(_clean([robot.describe(), task.to_dict(), limits.to_dict()]),
                      sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:32]


def store(robot, task, limits, data: dict) -> Path:
    """Keep a verified baseline's JSON (ignored unless ``data["success"]``)."""
    d = cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{key(robot, task, limits)}.json"
    if data.get("success"):
        write_json(str(path), data)
    return path


def load(robot, task, limits) -> dict | None:
    """The cached baseline JSON for exactly this robot, task and limits, if any."""
    path = cache_dir() / f"{key(robot, task, limits)}.json"
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, json.JSONDecodeError):
        return None
    return data if data.get("success") else None


def lookup(robot, task, limits) -> float | None:
    """Cached time-optimal duration (s), or None."""
    data = load(robot, task, limits)
    return None if data is None else float(data["duration"])
