"""The widest payload interval around a nominal mass that one certified plan holds at both ends
(:func:`max_payload_interval`)."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .. import defaults
from ..model.request import Request
from ..nlp.problem import TrajectoryProblem
from ..nlp.solvers import SolverOptions
from ..planning.planner import solve
from ..progress import reporter
from .answers import PayloadIntervalResult
from .payload import job_count, request_inputs


def max_payload_interval(request: Request, *, nominal: float,
                         solver: SolverOptions | None = None,
                         starts: int = defaults.PAYLOAD_STARTS, seed: int = defaults.SEED,
                         jobs: int | None = defaults.JOBS,
                         resolution: float = defaults.RESOLUTION, progress=False,
                         init: str = defaults.INIT) -> PayloadIntervalResult:
    """The widest payload interval ``[nominal - w, nominal + w]`` one plan is certified
    for: the dual of the payload-interval plan (``ProblemOptions.payload_range``).

    Bracketing then bisection on the half-width ``w``; every probe is a plan whose torque
    limits are imposed at both ends of its interval (so they hold for every mass between),
    warm-started from the last certified one, and verified at both ends.

    Parameters
    ----------
    request : Request
        The arm (its payload gives the frame, offset and inertia shape; its mass is
        ignored), the task, absolute limits (N*m), the splines, points and horizon
        (``max_duration`` bounds T, s) and the scene the plan keeps clear by its margin.
    nominal : float
        The nominal payload mass (kg, > 0).
    solver : SolverOptions, optional
    starts : int
        Random starts per probe (besides the warm start).
    seed : int
    jobs : int, optional
        Worker processes (default: the cores this process may use).
    resolution : float
        Bisection stops when the bracket on ``w`` is narrower than ``resolution`` times
        the nominal mass.
    progress : bool or callable
        Report each probe (:mod:`strongarm.progress`).
    init : {"seeded", "random", "continuation"}
        Initialisation of the first probe (the nominal mass); later probes start from
        the last certified plan and random starts.

    Returns
    -------
    PayloadIntervalResult
        ``half_width_kg`` 0 and a plan for the nominal mass alone when no wider interval
        is found; no plan at all when even the nominal mass has none.
    """
    from ..certify.payloadrange import payload_margins

    robot, task, limits, n_splines, opts = request_inputs(request)
    jobs = job_count(jobs)
    m0 = float(nominal)
    if not (np.isfinite(m0) and m0 > 0):
        raise ValueError(f"nominal payload must be finite and > 0 kg, got {nominal}")
    if not 0 < resolution < 1:
        raise ValueError(f"resolution must be in (0, 1), got {resolution}")
    t0 = time.perf_counter()
    probes: list[dict] = []
    best: dict = {}

    def probe(w: float) -> bool:
        rng = (max(0.0, m0 - w), m0 + w)
        pb = TrajectoryProblem(robot, task, limits, n_splines,
                               replace(opts, objective="time", payload_range=rng))
        guesses = [] if not best else [pb.with_x_of(best["res"].problem, best["res"].x)]
        res = solve(pb, starts=starts, seed=seed, jobs=jobs, solver=solver,
                    init="random" if guesses else init, guesses=guesses,
                    progress=False, explain=False)
        probes.append({"half_width_kg": w, "interval_kg": list(rng),
                       "success": bool(res.success),
                       "duration": res.duration if res.success else None,
                       "wall_time_s": res.wall_time_s})
        if progress:
            reporter(progress)(f"payload {rng[0]:.6g} .. {rng[1]:.6g} kg: "
                               f"{'certified' if res.success else 'not found'}")
        if res.success:
            best["w"], best["res"] = w, res
        return bool(res.success)

    if not probe(0.0):
        return PayloadIntervalResult(m0, 0.0, None, resolution, None, probes,
                                     time.perf_counter() - t0,
                                     f"no verified plan even for the nominal {m0:g} kg")
    # the nominal plan's own margins (on its dense grid) say where to start looking
    holds = payload_margins(best["res"].problem, best["res"].x)["holds_kg"]
    lo = 0.0
    w = min(m0, max(0.1 * m0, 2.0 * min(m0 - holds[0], holds[1] - m0)))
    hi = None
    while hi is None:
        if probe(w):
            lo = w
            if w >= m0:
                break  # the lower end reached 0 kg: the interval cannot widen symmetrically
            w = min(m0, 2.0 * w)
        else:
            hi = w
    while hi is not None and hi - lo > resolution * m0:
        mid = 0.5 * (lo + hi)
        if probe(mid):
            lo = mid
        else:
            hi = mid
    w = best["w"]
    rng = (max(0.0, m0 - w), m0 + w)
    msg = (f"widest certified interval {rng[0]:.4g} .. {rng[1]:.4g} kg around {m0:g} kg"
           + (f" (next probe +-{hi:.4g} kg failed)" if hi is not None
              else " (the lower end reached 0 kg)"))
    return PayloadIntervalResult(m0, float(w), rng, resolution, best["res"], probes,
                                 time.perf_counter() - t0, msg)
