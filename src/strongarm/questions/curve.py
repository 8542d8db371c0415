"""Payload against time: the heaviest payload certified within each duration
(:func:`payload_curve`), and the durations as the command line gives them
(:func:`parse_durations`)."""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from .. import defaults
from ..model.request import Request
from ..model.robots.payload import with_payload_mass
from ..nlp.options import ProblemOptions
from ..nlp.solvers import SolverOptions
from ..progress import reporter
from .answers import PayloadCurve, PayloadResult
from .capacity import static_capacity
from .payload import job_count, request_inputs
from .search import max_payload_nlp


def parse_durations(text: str) -> list[tuple[float, bool]]:
    """``"1,1.5,2x"`` -> ``[(1.0, False), (1.5, False), (2.0, True)]``: seconds, or with
    an ``x`` suffix multiples of the unloaded time-optimal T.

    Parameters
    ----------
    text : str
        Comma-separated positive numbers, each optionally suffixed ``x``.

    Returns
    -------
    list of (float, bool)
    """
    out = []
    for tok in str(text).split(","):
        tok = tok.strip().lower()
        rel = tok.endswith("x")
        try:
            v = float(tok[:-1] if rel else tok)
        except ValueError:
            raise ValueError(f"durations: {tok!r} is not a number of seconds (or a multiple "
                             f"of the time-optimal T with an x suffix)") from None
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"durations must be finite and > 0, got {tok!r}")
        out.append((v, rel))
    if not out or len(out) > 50:
        raise ValueError(f"durations: give 1 to 50 values, got {len(out)}")
    return out


def payload_curve(request: Request, *, durations: Sequence[float | tuple[float, bool]],
                  solver: SolverOptions | None = None, starts: int = defaults.PAYLOAD_STARTS,
                  seed: int = defaults.SEED, jobs: int | None = defaults.JOBS,
                  max_mass: float = defaults.MAX_MASS, progress=False,
                  init: str = defaults.INIT) -> PayloadCurve:
    """The heaviest certified payload for each upper bound on the duration T.

    Bounds are taken in increasing order; each payload NLP starts from the previous
    bound's answer too (still feasible with a looser bound), so the curve never falls as
    the bound grows.

    Parameters
    ----------
    request : Request
        As for :func:`max_payload` (its ``max_duration`` is replaced by each bound). With
        a URDF arm's scene the unloaded time-optimal T (for an ``x`` suffix) ignores the
        scene (``time_optimal_note`` says so).
    durations : sequence of float or (float, bool)
        Upper bounds on T (s), or ``(k, True)`` for k times the unloaded time-optimal T
        (:func:`parse_durations`).
    solver, starts, seed, jobs, max_mass, progress, init
        As for :func:`max_payload` (method ``"nlp"``).

    Returns
    -------
    PayloadCurve
    """
    t0 = time.perf_counter()
    robot, task, limits, n_splines, options = request_inputs(request)
    jobs = job_count(jobs)
    items = [d if isinstance(d, tuple) else (float(d), False) for d in durations]
    t_opt, note = None, ""
    if any(rel for _, rel in items):
        from ..baselines.cache import baseline_scene, time_optimal

        scene, left_out = baseline_scene(robot, (options or ProblemOptions()).scene)
        note = left_out or ""
        bb = time_optimal(with_payload_mass(robot, 0.0), task, limits, jobs=jobs,
                          scene=scene)
        if not bb.get("success"):
            raise ValueError("durations relative to the time-optimal T (x suffix) need the "
                             "unloaded time-optimal trajectory, which was not found: "
                             + str(bb.get("message")))
        t_opt = float(bb["duration"])
    bounds = sorted({round(v * t_opt if rel else v, 12) for v, rel in items})
    cap_why = static_capacity(robot, task, limits)
    points, results = [], []
    prev: PayloadResult | None = None
    for d in bounds:
        if progress:
            reporter(progress)(f"payload curve: T <= {d:.4g} s")
        guesses = []
        if prev is not None and prev.trajectory is not None and prev.trajectory.success:
            guesses = [np.asarray(prev.trajectory.x)]
        r = max_payload_nlp(robot, task, limits, n_splines, options, solver, starts, seed,
                             jobs, 0.01, max_mass, False, init, max_duration=d,
                             cap_why=cap_why)
        if guesses:  # the looser bound keeps the previous answer feasible: start there too
            again = max_payload_nlp(robot, task, limits, n_splines, options, solver, 0,
                                     seed, 1, 0.01, max_mass, False, init, guesses=guesses,
                                     max_duration=d, cap_why=cap_why)
            if again.max_payload_kg > r.max_payload_kg:
                again.probes = r.probes + again.probes
                r = again
        if prev is not None and prev.max_payload_kg > r.max_payload_kg:
            r = prev  # its trajectory (T <= the previous bound) is certified here too
        results.append(r)
        tr = r.trajectory
        points.append({"max_duration_s": d,
                       "max_duration_x_time_optimal": None if t_opt is None else d / t_opt,
                       "max_payload_kg": r.max_payload_kg if tr is not None else None,
                       "duration_s": tr.duration if tr is not None else None,
                       "ratio_to_static": r.ratio, "verified": bool(tr is not None
                                                                    and tr.success)})
        prev = r
    return PayloadCurve(points, float(cap_why[0]), cap_why[1], t_opt,
                        time.perf_counter() - t0, results, note)
