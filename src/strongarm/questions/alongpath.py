"""The heaviest payload along one path: the first phase of the ``path`` method.

The task starts and ends at rest, so no plan carries more than both end postures hold at
rest (:func:`~strongarm.questions.capacity.end_capacity`, ``top``). A collision-free path
whose postures hold ``top`` at rest (planned with the holding filter at that mass) is
planned once; then the mass is probed *along that path* -- TOPP-RA with the torque limits
at the mass, the fit, the retiming and the certificate
(:func:`~strongarm.paths.pathtimed.path_timed`), no new path per probe -- going down from
``top`` in steps that double (``top * (1 - resolution * 2**k)``) until a plan is
certified, then bisecting up to the resolution. Near the top, where the answer usually
is, that is one to three probes of about a second each; a probe that fails costs one
timing, not a path search.

Every mass it reports is a certified plan's. When no path holds ``top``, or nothing is
certified along it, the caller goes on with its bisection on whole requests from what
was found (:func:`~strongarm.questions.search.max_payload_paths`).
"""

from __future__ import annotations

import math
import time

from .. import _deadline
from ..model.robots.payload import with_payload_mass
from ..nlp.problem import TrajectoryProblem
from ..progress import reporter

# the path's postures hold ``top`` within this share of the torque limits (the planner's
# holding filter; the first share of the anytime loop's)
HOLD_SHARE = 0.98
PATH_TIME_LIMIT = 2.0  # s for the path at ``top`` (most are found in 0.05-0.6 s)
PATHS = 2  # paths tried at ``top`` (the second: through a random via posture)


def along_path(robot, task, limits, n_splines, options, seed: int, top: float,
               resolution: float, progress=False):
    """Bisection on the mass along one path that holds ``top`` (see the module).

    Parameters
    ----------
    robot : RobotModel
        The arm; the payload mass goes where
        :func:`~strongarm.model.robots.payload.with_payload_mass` puts it.
    task : Task
    limits : Limits
    n_splines : int or tuple of int
    options : ProblemOptions
        Its scene and ``max_duration`` (s).
    seed : int
        Seeds the path (as the requests' path ``i`` uses ``(seed, i)``).
    top : float
        The heaviest mass the end postures hold at rest (kg).
    resolution : float
        Relative width of the final bracket (0.01 = 1 %).
    progress : bool or callable

    Returns
    -------
    best : tuple (float, TrajectoryProblem, PathTimedPlan) or None
        The heaviest certified mass (kg), its problem and its plan.
    failed : float
        The lightest mass that failed along the path (kg; ``top`` if none did).
    probes : list of dict
        One per probe: mass, outcome, T, wall time.
    """
    from ..paths.pathtimed import path_timed
    from ..paths.types import PathNotFound
    from ..planning.seeds import start_path

    say = reporter(progress)
    probes: list[dict] = []
    if not (math.isfinite(top) and top > 0):
        return None, top, probes
    pb_top = TrajectoryProblem(with_payload_mass(robot, top), task, limits, n_splines, options)
    W = None
    for i in range(PATHS):
        if _deadline.expired():
            break
        t0 = time.perf_counter()
        try:
            W, how, _ = start_path(pb_top, seed, i, time_limit=min(
                PATH_TIME_LIMIT, max(0.05, 0.5 * _deadline.remaining())), hold=HOLD_SHARE)
            say(f"payload: a path holding {top:.4g} kg at rest ({how}, "
                f"{time.perf_counter() - t0:.2f} s); the mass probed along it")
            break
        except PathNotFound as err:
            say(f"payload: no path holding {top:.4g} kg at rest ({err})")
    if W is None:
        return None, top, probes

    def probe(m: float):
        t0 = time.perf_counter()
        pb = TrajectoryProblem(with_payload_mass(robot, m), task, limits, n_splines, options)
        plan = path_timed(pb.robot, pb.task, limits, options.scene, W,
                          max_duration=options.max_duration, deadline=_deadline.current())
        probes.append({"mass_kg": m, "success": plan.certified,
                       "duration": plan.duration if plan.certified else None,
                       "plan": "path-timed" if plan.certified else None,
                       "wall_time_s": time.perf_counter() - t0, "along_path": True})
        say(f"payload {m:.6g} kg along the path: " + (
            f"certified, T = {plan.duration:.4f} s" if plan.certified else plan.summary()))
        return (m, pb, plan) if plan.certified else None

    best, failed, k = None, top, 0
    while best is None and not _deadline.expired():  # down from the top, steps doubling
        m = top * (1.0 - resolution * 2.0**k)
        if m <= 0.5 * top:  # far below what the ends hold: the whole-request search's
            break
        best = probe(m)
        if best is None:
            failed, k = m, k + 1
    while best is not None and failed - best[0] > resolution * failed \
            and not _deadline.expired():
        mid = 0.5 * (best[0] + failed)
        hit = probe(mid)
        if hit is None:
            failed = mid
        else:
            best = hit
    return best, failed, probes
