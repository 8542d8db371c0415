"""Atomic result files (JSON, CSV, figures, animations): written whole or not at all."""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator

import numpy as np


def _clean(obj):
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, np.generic):
        return _clean(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None  # JSON has no inf/NaN
    return obj


def json_values(obj):
    """``obj`` with the values JSON holds: numpy arrays and scalars as lists and numbers,
    tuples as lists, inf and NaN as None (what :func:`write_json` writes).

    Parameters
    ----------
    obj : dict, list or value

    Returns
    -------
    dict, list or value
    """
    return _clean(obj)


@contextlib.contextmanager
def atomic_path(path: str, suffix: str | None = None, mode: int = 0o644) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success it becomes ``path`` (``mode``),
    on any error it is removed, so ``path`` is never left half-written."""
    d = os.path.dirname(os.path.abspath(path))
    ext = os.path.splitext(path)[1] if suffix is None else suffix
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=ext)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, mode)  # mkstemp makes 0600; results are ordinary files
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_text(path: str, text: str) -> None:
    """Write ``text`` to ``path`` atomically (temp file + rename), mode 0644."""
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise ValueError(f"output directory {d!r} does not exist")
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(text)


def write_json(path: str, data: dict) -> None:
    """Write ``data`` as JSON to ``path`` atomically (no partial file on failure)."""
    write_text(path, json.dumps(_clean(data), indent=1))


def read_json(path: str) -> dict:
    """Read a JSON result, with a clear error for a missing or malformed file."""
    try:
        with open(path) as f:
            return json.load(f)
    except FileNotFoundError:
        raise ValueError(f"result file {path!r} does not exist") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"result file {path!r} is not valid JSON: {err}") from None
