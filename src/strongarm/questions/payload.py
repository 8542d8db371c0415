"""The maximum-payload question: how heavy a part can this arm move through this task?

:func:`max_payload` -- the largest mass for which a verified smooth trajectory exists, to
a relative resolution (default 1 %), bounded first by what the arm holds at rest
(:mod:`strongarm.questions.capacity`) and found by one of the ways of
:mod:`strongarm.questions.search`. Its siblings: :func:`strongarm.questions.interval.
max_payload_interval` (the widest interval around a mass that one verified plan holds
for) and :func:`strongarm.questions.curve.payload_curve` (payload against duration)."""

from __future__ import annotations

import numpy as np

from .. import _deadline, defaults
from .._deadline import Deadline
from ..errors import InputError
from ..model.request import Request
from ..nlp.options import ProblemOptions
from ..nlp.solvers import SolverOptions
from .answers import PayloadResult
from .search import METHODS, max_payload_bisect, max_payload_nlp, max_payload_paths


def max_payload(request: Request, *, solver: SolverOptions | None = None,
                starts: int = defaults.PAYLOAD_STARTS, seed: int = defaults.SEED,
                jobs: int | None = defaults.JOBS, resolution: float = defaults.RESOLUTION,
                max_mass: float = defaults.MAX_MASS, progress=False,
                method: str | None = defaults.PAYLOAD_METHOD,
                init: str = defaults.INIT,
                time_limit: float | None = None) -> PayloadResult:
    """Largest verified payload mass (kg) for a request's task under its limits.

    Parameters
    ----------
    request : Request
        The arm, whose payload (frame, offset, inertia per kg) is where the mass goes
        (:func:`~strongarm.model.robots.payload.with_payload_mass`: the tip, or the URDF
        robot's payload frame; its own payload mass, and the request's, are ignored); the
        task (rad, rad/s); absolute limits (N*m: percentages of static effort would change
        with the mass); the splines, points and horizon (``max_duration`` bounds T, s;
        the objective is set here); and the scene every plan tried keeps clear by its
        margin (the answer's plan is certified clear of it; the static capacity is along
        the straight joint-space path, which the scene does not constrain).
    solver : SolverOptions, optional
        The NLP solver.
    starts : int
        ``"nlp"``: random starts of the unloaded time problem whose feasible solutions
        start the payload NLP (besides the seeds), and random starts of the payload NLP
        itself. ``"bisect"``: random starts per probe when the warm start fails.
    seed : int
        Seed of the random starts.
    jobs : int, optional
        Worker processes (default: the cores this process may use).
    resolution : float
        ``"bisect"``: relative bracket width at which bisection stops (0.01 = 1 %);
        ``"nlp"``: only reported (the mass is a decision variable, certified as is).
    max_mass : float
        Upper bound of the search (kg).
    progress : bool or callable
        Report each stage or probe (``True``: on stderr; a callable receives the
        messages; :mod:`strongarm.progress`).
    method : {"nlp", "bisect", "path"}, optional
        Default ``"path"`` for a URDF arm in a scene, else ``"nlp"``
        (:func:`default_method`). ``"nlp"``: the payload mass joins the knots and T as a
        decision variable and is maximised (one optimisation per start, warm-started
        from feasible unloaded trajectories). ``"bisect"``: bracketing then bisection on
        the mass, one feasibility search per probe. ``"path"`` (a URDF arm in a scene): the
        mass probed down from what the end postures hold at rest along one collision-free
        path whose postures hold that much (:mod:`strongarm.questions.alongpath`: each
        probe the path timed under the torque limits with the mass, fitted, slowed and
        certified), then, if the bracket is still wider than ``resolution``, bisection
        with a request in clutter per probe
        (:func:`strongarm.planning.anytime.solve_in_clutter`: new paths each time) --
        every probe's answer is certified.
    init : {"seeded", "random", "continuation"}
        Initialisation of the unloaded time problem (``"nlp"``).
    time_limit : float, optional
        Seconds the whole question may take (> 0; default none). Every probe and
        optimisation stops at it (:mod:`strongarm._deadline`); the answer is then the
        largest mass certified by that time, and the message says the limit ran out.

    Returns
    -------
    PayloadResult
        The trajectory at the answer is certified with the payload attached (dense grid
        and forward simulation at that mass).
    """
    robot, task, limits, n_splines, options = request_inputs(request)
    jobs = job_count(jobs)
    if method is None:
        method = default_method(request)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if not 0 < resolution < 1:
        raise ValueError(f"resolution must be in (0, 1), got {resolution}")
    if not (np.isfinite(max_mass) and max_mass > 0):
        raise ValueError(f"max_mass must be finite and > 0 kg, got {max_mass}")
    if time_limit is not None and not (isinstance(time_limit, int | float)
                                       and np.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time_limit must be a number of seconds > 0, got {time_limit!r}")
    deadline = None if time_limit is None else Deadline.after(time_limit)
    with _deadline.until(deadline):
        if method == "path":
            res = max_payload_paths(robot, task, limits, n_splines, options, solver, seed,
                                     jobs, resolution, max_mass, progress)
        elif method == "nlp":
            res = max_payload_nlp(robot, task, limits, n_splines, options, solver, starts,
                                   seed, jobs, resolution, max_mass, progress, init)
        else:
            res = max_payload_bisect(robot, task, limits, n_splines, options, solver, starts,
                                      seed, jobs, resolution, max_mass, progress)
    if deadline is not None and deadline.expired():
        res.message += (f"; the time limit ({time_limit:g} s) ran out: "
                        + ("the largest mass certified by then" if res.trajectory is not None
                           else "nothing was certified by then"))
    return res


def default_method(request: Request) -> str:
    """``"path"`` for a URDF arm in a scene (bisection on path-timed plans), else
    ``"nlp"`` (:data:`strongarm.defaults.PAYLOAD_METHOD`)."""
    urdf = getattr(request.robot, "urdf_path", None) is not None
    return "path" if urdf and request.scene is not None else "nlp"


def request_inputs(request: Request):
    """Robot, task, limits, splines and the problem options (points, horizon, scene) of
    a payload question's request."""
    if not isinstance(request, Request):
        raise InputError(f"request must be a strongarm.Request (sa.Request(robot, task, "
                         f"limits, ...)), got {type(request).__name__}")
    opts = ProblemOptions(n_points=request.n_points, max_duration=request.horizon,
                          scene=request.scene)
    return request.robot, request.task, request.limits, request.n_splines, opts


def job_count(jobs: int | None) -> int:
    from ..planning.multistart import default_jobs

    return default_jobs() if jobs is None else jobs


