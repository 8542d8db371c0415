"""The maximum-payload question: how heavy a part can this arm move through this task?

* :func:`static_capacity` -- the largest mass the arm can *hold at rest* at every posture
  of the task's straight joint-space path (gravity torque is affine in the payload mass,
  so each posture gives an interval of admissible masses; capacity is their
  intersection). It is 0 when the arm cannot hold even itself at some posture.
* :func:`max_payload` -- the largest mass for which a verified smooth trajectory exists,
  to a relative resolution (default 1 %), by bracketing then bisection, each probe
  warm-started from the last feasible solution and backed by a few random starts.
* :func:`max_payload_interval` -- the dual of a plan certified for a payload interval:
  the widest interval around a nominal mass that one verified plan holds for.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from .. import _deadline, defaults
from .._deadline import Deadline
from ..errors import InputError
from ..files.schema import Lifted, PayloadDocument, PayloadIntervalDocument, to_builtins
from ..model.limits import Limits
from ..model.request import Request
from ..model.robots.base import RobotModel
from ..model.robots.payload import with_payload_mass
from ..model.task import Task
from ..nlp.options import ProblemOptions
from ..nlp.problem import TrajectoryProblem
from ..nlp.solvers import SolverOptions
from ..planning.planner import solve
from ..planning.result import TrajectoryResult
from ..progress import reporter


def static_capacity(robot: RobotModel, task: Task, limits: Limits, samples: int = 201
                    ) -> tuple[float, str]:
    """Largest payload (kg) holdable at rest along the straight joint-space path.

    Returns
    -------
    capacity : float
        kg; 0 if even the unloaded arm cannot hold some posture of the path.
    reason : str
        What limits it (joint and posture), for the user.
    """
    s = np.linspace(0.0, 1.0, samples)[:, None]
    path = task.start_position + s * (task.end_position - task.start_position)
    bare = with_payload_mass(robot, 0.0)
    g0 = np.array([bare.gravity_torque(q) for q in path])
    unit = with_payload_mass(robot, 1.0)
    g1 = np.array([unit.gravity_torque(q) for q in path]) - g0  # N*m per kg
    lo, hi = limits.torque_lower, limits.torque_upper
    bad = (g0 < lo - 1e-12) | (g0 > hi + 1e-12)
    if np.any(bad):
        i, j = np.argwhere(bad)[0]
        return 0.0, (f"the unloaded arm needs {g0[i, j]:.4g} N*m at joint "
                     f"{robot.joint_names[j]} to hold posture {np.round(path[i], 4).tolist()} "
                     f"rad of the straight path, beyond its limits [{lo[j]:.4g}, {hi[j]:.4g}]")
    cap, why = np.inf, "no joint is loaded by the payload"
    with np.errstate(divide="ignore", invalid="ignore"):
        m_hi = np.where(g1 > 1e-12, (hi - g0) / g1, np.inf)
        m_lo = np.where(g1 < -1e-12, (lo - g0) / g1, np.inf)
    m = np.minimum(m_hi, m_lo)
    i, j = np.unravel_index(np.argmin(m), m.shape)
    if np.isfinite(m[i, j]):
        cap = float(m[i, j])
        why = (f"joint {robot.joint_names[j]} reaches its torque limit at posture "
               f"{np.round(path[i], 4).tolist()} rad")
    return cap, why


@dataclass
class PayloadResult:
    """Outcome of :func:`max_payload` (SI: kg, s)."""

    max_payload_kg: float
    static_capacity_kg: float
    ratio: float | None
    static_reason: str
    resolution: float
    trajectory: TrajectoryResult | None
    probes: list[dict] = field(default_factory=list)
    wall_time_s: float = 0.0
    message: str = ""

    def __post_init__(self):
        if self.trajectory is not None:  # nothing heavier: its tracking check says so
            self.trajectory["robustness_heaviest"] = True

    def to_dict(self, samples: int = 201) -> dict:
        """JSON-ready form: the answer, its probes and its trajectory.

        Parameters
        ----------
        samples : int
            Number of samples of the trajectory at the answer.
        """
        return to_builtins(PayloadDocument(
            units={"mass": "kg", "duration": "s"},
            success=self.trajectory is not None and bool(self.trajectory.success),
            max_payload_kg=self.max_payload_kg, static_capacity_kg=self.static_capacity_kg,
            ratio=self.ratio, static_capacity_reason=self.static_reason,
            resolution=self.resolution, message=self.message, probes=self.probes,
            wall_time_s=self.wall_time_s,
            trajectory=None if self.trajectory is None else self.trajectory.document(samples),
            **_lifted(self.trajectory)))


def _lifted(trajectory) -> dict:
    """A question's plan's scene, clearance and tracking check at the answer's top level
    (where ``strongarm view`` and the summaries read them)."""
    if trajectory is None:
        return {"robustness": None, "robustness_skipped": "no verified plan"}
    plan = trajectory.document(2)  # the fields below only (cached tracking check)
    return {k: getattr(plan, k) for k in Lifted.__struct_fields__}


METHODS = ("nlp", "bisect", "path")
POLISH_ROUNDS = 4  # re-solves of the payload NLP's best starts from where they ended
# s per probe of the "path" method: a mass the paths can carry is certified in a second or
# two, one they cannot is given up after this (a few paths tried)
PROBE_TIME_LIMIT = 4.0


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
        the mass, one feasibility search per probe. ``"path"`` (a URDF arm in a scene): bisection on
        the mass up to what the end postures can hold at rest, each probe a request in
        clutter at that mass (:func:`strongarm.planning.anytime.solve_in_clutter`:
        paths whose postures hold the part at rest, timed under the torque limits with
        it, slowed and certified) -- fast, and every probe's answer is certified.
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
    robot, task, limits, n_splines, options = _inputs(request)
    jobs = _jobs(jobs)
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
            res = _max_payload_paths(robot, task, limits, n_splines, options, solver, seed,
                                     jobs, resolution, max_mass, progress)
        elif method == "nlp":
            res = _max_payload_nlp(robot, task, limits, n_splines, options, solver, starts,
                                   seed, jobs, resolution, max_mass, progress, init)
        else:
            res = _max_payload_bisect(robot, task, limits, n_splines, options, solver, starts,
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


def _inputs(request: Request):
    """Robot, task, limits, splines and the problem options (points, horizon, scene) of
    a payload question's request."""
    if not isinstance(request, Request):
        raise InputError(f"request must be a strongarm.Request (sa.Request(robot, task, "
                         f"limits, ...)), got {type(request).__name__}")
    opts = ProblemOptions(n_points=request.n_points, max_duration=request.horizon,
                          scene=request.scene)
    return request.robot, request.task, request.limits, request.n_splines, opts


def _jobs(jobs: int | None) -> int:
    from ..planning.multistart import default_jobs

    return default_jobs() if jobs is None else jobs


def _ratio(mass: float, cap: float) -> float | None:
    return None if cap == 0 else (mass / cap if np.isfinite(cap) else None)


def _payload_problem(robot, task, limits, n_splines, options, max_mass, cap, max_duration=None):
    """The payload NLP, its variable scaled so that the answer is of order 1."""
    ref = cap if 0 < cap < np.inf else 0.05 * max(1.0, _mass_scale(robot))
    opts = replace(options or ProblemOptions(), objective="payload",
                   payload_scale=float(min(ref, max_mass)), max_payload=float(max_mass))
    if max_duration is not None:
        opts = replace(opts, max_duration=float(max_duration))
    return TrajectoryProblem(robot, task, limits, n_splines, opts)


def _max_payload_nlp(robot, task, limits, n_splines, options, solver, starts, seed, jobs,
                     resolution, max_mass, progress, init, guesses=(), max_duration=None,
                     cap_why=None) -> PayloadResult:
    t0 = time.perf_counter()
    cap, why = cap_why or static_capacity(robot, task, limits)
    probes: list[dict] = []
    opts = options or ProblemOptions()
    if max_duration is not None:
        opts = replace(opts, max_duration=float(max_duration))
    pp = _payload_problem(robot, task, limits, n_splines, opts, max_mass, cap)
    starts_x = [np.asarray(g, float) for g in guesses]
    if not starts_x:
        bare = TrajectoryProblem(with_payload_mass(robot, 0.0), task, limits, n_splines,
                                 replace(opts, objective="time"))
        if progress:
            kind = ("starts from collision-free paths" if bare.external_constraints
                    and init == "seeded" else f"random starts ({init})")
            reporter(progress)(f"unloaded time problem: {starts} {kind}")
        r0 = solve(bare, starts=starts, seed=seed, jobs=jobs, solver=solver, init=init,
                   progress=False, explain=False)
        probes.append({"stage": "unloaded", "mass_kg": 0.0, "success": bool(r0.success),
                       "duration": r0.duration if r0.success else None,
                       "wall_time_s": r0.wall_time_s})
        if not r0.success:
            return PayloadResult(0.0, cap, _ratio(0.0, cap), why, resolution, None, probes,
                                 time.perf_counter() - t0,
                                 "no verified trajectory even without payload")
        feas = sorted((o for o in r0.starts if o.feasible), key=lambda o: o.objective)
        # distinct feasible unloaded trajectories (fastest first) start the payload NLP
        seen: list[float] = []
        for o in feas:
            if all(abs(o.objective - v) > 1e-6 * max(1.0, v) for v in seen):
                seen.append(o.objective)
                starts_x.append(pp.with_x_of(bare, np.asarray(o.x)))
            if len(starts_x) >= max(4, starts // 2):
                break
    # random knots in a mesh scene's clutter start in collision and almost never leave it:
    # there the payload NLP starts from the unloaded plans (collision-free paths) only
    own = 0 if pp.external_constraints and starts_x else starts
    if progress:
        reporter(progress)(f"payload NLP: {len(starts_x)} warm starts + {own} random "
                           f"starts")
    res = solve(pp, starts=own, seed=seed, jobs=jobs, solver=solver, init="random",
                guesses=starts_x, progress=False, explain=False)
    # polish: the best few re-solved from where they ended (the refinement's extra points
    # and margins of their first solve are dropped), while that still gains
    pool = [o for o in res.starts if o.feasible]
    for _ in range(POLISH_ROUNDS if res.success else 0):
        if _deadline.expired():
            break
        best = sorted(pool, key=lambda o: o.objective)[:3]
        again = solve(pp, starts=0, seed=seed, jobs=min(jobs, len(best)), solver=solver,
                      init="random", guesses=[np.asarray(o.x) for o in best], progress=False,
                      explain=False)
        pool = [o for o in again.starts if o.feasible]
        if not (again.success and again.payload_kg > res.payload_kg * (1 + 1e-4)):
            break
        again.starts = res.starts + again.starts
        again.wall_time_s += res.wall_time_s
        res = again
    m = float(res.payload_kg) if res.success else 0.0
    probes.append({"stage": "payload NLP", "mass_kg": m, "success": bool(res.success),
                   "duration": res.duration if res.success else None,
                   "wall_time_s": res.wall_time_s,
                   "feasible_starts": sum(o.feasible for o in res.starts),
                   "starts": len(res.starts)})
    if not res.success:
        return PayloadResult(0.0, cap, _ratio(0.0, cap), why, resolution, None, probes,
                             time.perf_counter() - t0,
                             "the payload NLP found no verified trajectory: "
                             + str(res.message))
    msg = (f"largest verified payload {m:.4g} kg (payload mass as a decision variable, "
           f"{sum(o.feasible for o in res.starts)} of {len(res.starts)} starts feasible)")
    if m >= max_mass * (1 - 1e-6):
        msg += f"; at the search cap {max_mass} kg"
    if cap == 0:
        msg += ("; static capacity is 0 (the arm cannot hold itself at some posture of the "
                "straight path), so the ratio is null")
    return PayloadResult(m, float(cap), _ratio(m, cap), why, resolution, res, probes,
                         time.perf_counter() - t0, msg)


def end_capacity(robot: RobotModel, task: Task, limits: Limits) -> tuple[float, str]:
    """The heaviest payload (kg) both end postures can hold at rest (gravity alone within
    the torque limits), and which end and joint bind it."""
    from ..model.limits import holding_ratios

    best, why = np.inf, "no joint is loaded by the payload at the end postures"
    for label, q in (("start", task.start_position), ("end", task.end_position)):
        g0 = with_payload_mass(robot, 0.0).gravity_torque(q)
        g1 = with_payload_mass(robot, 1.0).gravity_torque(q) - g0  # N*m per kg
        if np.any(holding_ratios(with_payload_mass(robot, 0.0), limits, q) > 1.0):
            return 0.0, f"the unloaded arm cannot hold the {label} posture at rest"
        with np.errstate(divide="ignore", invalid="ignore"):
            m = np.minimum(np.where(g1 > 1e-12, (limits.torque_upper - g0) / g1, np.inf),
                           np.where(g1 < -1e-12, (limits.torque_lower - g0) / g1, np.inf))
        j = int(np.argmin(m))
        if m[j] < best:
            best = float(m[j])
            why = f"{robot.joint_names[j]} holds at most {best:.4g} kg at the {label} posture"
    return best, why


def _max_payload_paths(robot, task, limits, n_splines, options, solver, seed, jobs,
                       resolution, max_mass, progress) -> PayloadResult:
    """Bisection on the mass, each probe a request in clutter (see :func:`max_payload`)."""
    t0 = time.perf_counter()
    cap, why = static_capacity(robot, task, limits)
    ends, ends_why = end_capacity(robot, task, limits)
    top = min(ends, max_mass)
    probes: list[dict] = []
    best: dict = {}
    say = reporter(progress)

    def feasible(m: float) -> bool:
        pb = TrajectoryProblem(with_payload_mass(robot, m), task, limits, n_splines, options)
        res = solve(pb, jobs=jobs, solver=solver, seed=seed, time_limit=PROBE_TIME_LIMIT,
                    explain=False)
        probes.append({"mass_kg": m, "success": bool(res.success),
                       "duration": res.duration if res.success else None,
                       "plan": res.get("plan_kind"), "wall_time_s": res.wall_time_s})
        say(f"payload {m:.6g} kg: " + (f"certified, T = {res.duration:.4f} s" if res.success
                                        else "no certified plan"))
        if res.success and m >= best.get("m", -1.0):
            best["m"], best["res"] = m, res
        return bool(res.success)

    lo, hi = 0.0, top
    if not feasible(0.0):
        return PayloadResult(0.0, cap, _ratio(0.0, cap), why, resolution, None, probes,
                             time.perf_counter() - t0,
                             "no verified trajectory even without payload")
    if np.isfinite(top) and top > 0 and feasible(top * (1.0 - 1e-6)):
        lo = hi = top * (1.0 - 1e-6)
    while np.isfinite(hi) and hi - lo > resolution * hi and not _deadline.expired():
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    m = best["m"]
    msg = (f"largest verified payload {m:.4g} kg (bisection on the mass, each probe a "
           f"path-timed request in the scene; {ends_why})")
    if m < hi:
        msg += f"; {hi:.4g} kg found no certified plan"
    return PayloadResult(float(m), float(cap), _ratio(m, cap), why, resolution, best["res"],
                         probes, time.perf_counter() - t0, msg)


def _max_payload_bisect(robot, task, limits, n_splines, options, solver, starts, seed, jobs,
                        resolution, max_mass, progress) -> PayloadResult:
    t0 = time.perf_counter()
    cap, why = static_capacity(robot, task, limits)
    probes: list[dict] = []
    best: dict = {}

    def feasible(m: float, guess: np.ndarray | None) -> TrajectoryResult:
        pb = TrajectoryProblem(with_payload_mass(robot, m), task, limits, n_splines, options)
        guesses = [guess] if guess is not None else []
        # a mesh scene's starts are collision-free paths (init "seeded")
        init = "seeded" if pb.external_constraints else "continuation"
        res = solve(pb, starts=starts, seed=seed, jobs=jobs, solver=solver,
                    init=init, guesses=guesses, progress=False, explain=False)
        probes.append({"mass_kg": m, "success": bool(res.success),
                       "duration": res.duration if res.success else None,
                       "wall_time_s": res.wall_time_s})
        if progress:
            reporter(progress)(f"payload {m:.6g} kg: "
                               f"{'feasible' if res.success else 'not found'}"
                               + (f", T = {res.duration:.4f} s" if res.success else ""))
        if res.success:
            best["m"], best["res"] = m, res
        return res

    r0 = feasible(0.0, None)
    if not r0.success:
        return PayloadResult(0.0, cap, None if cap == 0 else 0.0, why, resolution, None, probes,
                             time.perf_counter() - t0,
                             "no verified trajectory even without payload")
    lo, hi = 0.0, None
    m = max(cap if 0 < cap < np.inf else 0.0, 0.01 * max(1.0, _mass_scale(robot)))
    while hi is None:
        if _deadline.expired():  # the time limit: nothing heavier was probed
            hi = np.nan
            break
        r = feasible(m, best["res"].x)
        if r.success:
            lo = m
            m *= 2.0
            if m > max_mass:
                hi = np.inf
                break
        else:
            hi = m
    while np.isfinite(hi) and (hi - lo) > resolution * hi and not _deadline.expired():
        mid = 0.5 * (lo + hi)
        r = feasible(mid, best["res"].x)
        if r.success:
            lo = mid
        else:
            hi = mid
    res = best["res"]
    ratio = _ratio(lo, cap)
    msg = (f"largest verified payload {lo:.4g} kg (next probe {hi:.4g} kg failed)"
           if np.isfinite(hi) else f"largest verified payload {lo:.4g} kg (none heavier "
           "probed)" if np.isnan(hi) else f"feasible up to the search cap {max_mass} kg")
    if cap == 0:
        msg += "; static capacity is 0 (the arm cannot hold itself at some posture of the "\
               "straight path), so the ratio is null"
    return PayloadResult(float(lo), float(cap), ratio, why, resolution, res, probes,
                         time.perf_counter() - t0, msg)


@dataclass
class PayloadIntervalResult:
    """Outcome of :func:`max_payload_interval` (SI: kg, s)."""

    nominal_kg: float
    half_width_kg: float
    interval_kg: tuple[float, float] | None
    resolution: float
    trajectory: TrajectoryResult | None
    probes: list[dict] = field(default_factory=list)
    wall_time_s: float = 0.0
    message: str = ""

    def to_dict(self, samples: int = 201) -> dict:
        """JSON-ready form: the interval, its probes and the plan certified for it.

        Parameters
        ----------
        samples : int
            Number of samples of the trajectory.
        """
        return to_builtins(PayloadIntervalDocument(
            units={"mass": "kg", "duration": "s"},
            success=self.trajectory is not None and bool(self.trajectory.success),
            nominal_kg=self.nominal_kg, half_width_kg=self.half_width_kg,
            interval_kg=None if self.interval_kg is None else list(self.interval_kg),
            resolution_kg=self.resolution * self.nominal_kg, message=self.message,
            probes=self.probes, wall_time_s=self.wall_time_s,
            trajectory=None if self.trajectory is None else self.trajectory.document(samples),
            **_lifted(self.trajectory)))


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

    robot, task, limits, n_splines, opts = _inputs(request)
    jobs = _jobs(jobs)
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


@dataclass
class PayloadCurve:
    """The payload-time trade-off (:func:`payload_curve`): per bound on T, the heaviest
    certified payload (SI: s, kg)."""

    points: list[dict]
    static_capacity_kg: float
    static_reason: str
    time_optimal_duration: float | None
    wall_time_s: float = 0.0
    results: list[PayloadResult] = field(default_factory=list, repr=False)
    time_optimal_note: str = ""  # what the time-optimal T leaves out (a URDF arm's scene)

    def to_list(self) -> list[dict]:
        """The curve as JSON-ready rows (``max_duration_s``, ``max_payload_kg``, ...).

        Returns
        -------
        list of dict
        """
        return [dict(p) for p in self.points]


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
    robot, task, limits, n_splines, options = _inputs(request)
    jobs = _jobs(jobs)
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
        r = _max_payload_nlp(robot, task, limits, n_splines, options, solver, starts, seed,
                             jobs, 0.01, max_mass, False, init, max_duration=d,
                             cap_why=cap_why)
        if guesses:  # the looser bound keeps the previous answer feasible: start there too
            again = _max_payload_nlp(robot, task, limits, n_splines, options, solver, 0,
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


def _mass_scale(robot: RobotModel) -> float:
    """A rough arm mass (kg) to start bracketing from."""
    d = robot.describe()
    links = d.get("links")
    if links:
        return float(sum(link["mass"] for link in links))
    return 1.0
