"""The minimum-effort bound: how weak may the actuators be for a task, over any torque history?

:func:`solve_effort_bound` minimises the limit scale s such that a *piecewise-constant*
torque history with every torque within s times its limits performs the task within
``max_duration`` (direct multiple shooting, :mod:`strongarm.baselines.transcription`; T is free in
(0, max_duration]). The smooth planner's ``--objective effort`` minimises the same s over
spline trajectories; since splines are a subset of all torque histories (up to the
grid), the ratio smooth s / bound s says how much the spline restriction costs.

What the number is, honestly: the best such history found from ``guesses`` seeded
guesses, refined on finer grids and verified interval by interval: DOP853 with the
robot's reference dynamics, started at each grid node under that interval's torque,
reaches the next node within 1e-4 (rad, rad/s), and the solution starts and ends at the
task's states. (A single open-loop simulation over the whole horizon is reported too,
but not required: these swinging motions are chaotic, and over several seconds the
1e-10 integration error alone grows beyond any tolerance -- executing such a
trajectory needs feedback, like any real robot.) The problem has many
local minima, so it is a *found* value, not a proven global minimum: a lower s may exist
(a smooth result below it proves one does). It also falls as ``max_duration`` grows --
with time to spare, small torques can pump energy into the swing -- so the horizon is
part of the question.

Where the time goes, and why the cheap search keeps the bound: each guess costs 30-200
IPOPT iterations through the exact derivatives of every RK4 step, so the guesses run
with steps of at most ``search_step`` (:data:`~strongarm.defaults.BOUND_SEARCH_STEP`,
10 ms: a quarter of the steps, about a third of the CPU time), and only the best
:data:`POLISHED` distinct minima they reach are solved again, warm, on the
:data:`MAX_STEP` NLP (:func:`~strongarm.baselines.transcription.polished`). The answer
is always one of those fine solutions, checked node by node by DOP853 as above: the
coarse steps only choose which local minima are polished, never the number reported,
so s is still attained by a verified torque history of the same physics, a local
minimum of exactly the fine problem. Its use as a lower bound on the spline limit scale
(:func:`strongarm.planning.seeds.effort_seeds` skips the effort seed above 1) rests, as
before, on it being the least scale found over all torque histories on the grid: only
which guesses reach which minimum changed (``search_step=None`` runs every guess on the
fine NLP; of T1-T4 at 3 s and 5 s, six bounds are the same to 6 digits, T1 at 5 s is
0.5 % and T3 0.01 % higher: docs/benchmarks/effort_bound.md).

Only the constant torque limits scale; other limits are not imposed (the message says
so). All quantities SI: s, rad, rad/s, N*m.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from scipy.optimize import OptimizeResult

from .. import defaults
from .._interrupt import interruptible
from ..files.schema import Candidate, EffortBoundDocument, to_builtins
from ..model.limits import Limits
from ..model.robots.base import RobotModel
from ..model.task import Task
from ..progress import reporter
from .simulation import (
    Simulation,
    motion_clearance,
    scene_clearance,
    simulate_torques,
)
from .transcription import (
    MIN_DURATION,
    DirectSolution,
    default_jobs,
    solve_direct,
)

DEFAULT_HORIZON = defaults.EFFORT_HORIZON  # s: the effort objective's default max_duration


def effort_horizon(request) -> float:
    """The horizon of the effort questions (s): the request's ``max_duration``, else
    :func:`~strongarm.model.request.default_horizon` of the effort objective."""
    from ..model.request import default_horizon

    return default_horizon("effort") if request.max_duration is None \
        else request.max_duration


CLEARANCE_CHECK_SAMPLES = 4001  # first grid of the motion's clearance check (then halved)
CANDIDATES = 3  # distinct local minima kept as seeds for the spline NLP
# Guesses swing back and forth up to this many times: the least effort often pumps
# energy into the swing (T1 within 5 s: 0.15 from 16 single-swing guesses, 0.07 found)
HARMONICS = 3
DEFECT_TOLERANCE = 1e-4  # rad, rad/s: allowed mismatch at a node of the interval check (the
# RK4 step below leaves 1e-6 to 1.2e-5 on the paper's tasks)
MAX_STEP = 0.0025  # s: RK4 step of the NLP (12.5 ms left 1e-3 rad errors on T1, 5 ms 1e-4)
POLISHED = CANDIDATES + 1  # coarse minima re-solved on the MAX_STEP NLP (one spare)
# IPOPT on the effort problem: most guesses converge in 30-150 iterations (50-100 ms
# each, 20 RK4 steps per interval); the rest wander (restoration phase) for minutes, so
# they are cut short -- at an iteration count, never a time, so that which guesses count
# does not depend on the machine (the 15 s wall-time cap this replaces cut them at
# 150-300 iterations here). The default constraint tolerance (1e-4) leaves node
# mismatches that the chaotic motion amplifies.
_IPOPT = {"max_iter": 200, "constr_viol_tol": 1e-9}


class EffortBoundResult(OptimizeResult):
    """Result of :func:`solve_effort_bound` (a :class:`scipy.optimize.OptimizeResult`).

    Attributes
    ----------
    success : bool
        A direct solve converged and its torques, each within ``limit_scale`` times its
        limits, carry every grid node to the next within 1e-4 (rad, rad/s) when
        simulated interval by interval (see the module notes).
    status : int
        0 success; 1 no guess converged; 2 a node mismatch too large; 3 the motion
        inside a scene's margin.
    message : str
    fun, limit_scale : float
        The scale s (fraction of the given limits; 1 = the limits themselves).
    duration : float
        T (s) of that torque history.
    max_duration : float
        The horizon (s): T was free in (0, max_duration].
    torques : ndarray (N, dof)
        Torque of each interval (N*m).
    times : ndarray (N + 1,)
        Interval boundaries (s).
    max_defect : float
        Largest node mismatch of the interval-by-interval simulation (rad, rad/s).
    open_loop_error : float
        End-state distance to the task's of one open-loop simulation over the whole
        horizon (information only; see the module notes).
    n_intervals : int
    mesh_history : list of (int, float)
        ``(N, s)`` of every grid of the refinement.
    guesses : list of dict
        Every guess's initial T, final T and s, and IPOPT status, on the search NLP
        (``search_step``; the answer is a polished minimum, see the module notes).
    candidates : list of DirectSolution
        The best solution and up to two more distinct local minima (s or T 1 % apart),
        best first: seeds for the spline NLP.
    wall_time_s : float
    clearance : dict or None
        With a scene: ``clearance_m`` (m, the planner's shapes), ``pair``, ``time_s``
        (s), ``margin_m`` and ``samples`` of the verified motion; None without one.
    """

    def sample(self, k: int = 201) -> dict:
        """``k`` samples of the verified (interval by interval simulated) trajectory:
        t, q, qd, qdd, tau.

        Parameters
        ----------
        k : int
            Number of samples (>= 2) from 0 to T inclusive.
        """
        if int(k) != k or k < 2:
            raise ValueError(f"the number of samples k must be an integer >= 2, got {k}")
        sim = self._simulation
        t = np.linspace(0.0, sim.boundaries[-1], int(k))
        q, qd, qdd, tau = sim.evaluate(t, self._robot.forward_dynamics_reference())
        return {"t": t, "q": q, "qd": qd, "qdd": qdd, "tau": tau}

    def to_dict(self, samples: int = 201) -> dict:
        """JSON-ready form (format ``strongarm.effort_bound/1``): the
        :class:`~strongarm.files.schema.EffortBoundDocument` of :meth:`document`.

        Parameters
        ----------
        samples : int
            Number of samples of the trajectory.
        """
        return to_builtins(self.document(samples))

    def document(self, samples: int = 201) -> EffortBoundDocument:
        """The result as its typed document (format ``strongarm.effort_bound/1``).

        Parameters
        ----------
        samples : int
            Number of samples of the trajectory.

        Returns
        -------
        EffortBoundDocument
        """
        dof = self._robot.dof
        return EffortBoundDocument(
            success=bool(self.success), status=int(self.status), message=str(self.message),
            limit_scale=float(self.limit_scale), duration=float(self.duration),
            max_duration_s=float(self.max_duration), max_defect=float(self.max_defect),
            open_loop_error=float(self.open_loop_error), n_intervals=int(self.n_intervals),
            mesh_history=[[int(n), float(s)] for n, s in self.mesh_history],
            guesses=self.guesses, wall_time_s=float(self.wall_time_s),
            clearance=self.get("clearance"), robot=self._robot.describe(),
            task=self._task.to_dict(), limits=self._limits.to_dict(),
            units={"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "tau": "N*m",
                   "duration": "s", "limit_scale": "fraction of the given limits"},
            **{k: np.asarray(v).tolist() for k, v in self.sample(samples).items()},
            candidates=[Candidate(limit_scale=c.limit_scale, duration=c.duration,
                                  t=c.times.tolist(), q=c.states[:, :dof].tolist(),
                                  qd=c.states[:, dof:].tolist()) for c in self.candidates])


def _resampled(robot: RobotModel, traj, n: int) -> tuple[np.ndarray, np.ndarray, float]:
    """A trajectory's states at n + 1 nodes and its torques averaged over each interval
    (Simpson's rule), as a guess of the direct problem."""
    T = traj.duration
    nodes = np.linspace(0.0, T, n + 1)
    q, qd, _ = traj.states(nodes)
    mids = 0.5 * (nodes[:-1] + nodes[1:])
    tau = [robot.inverse_dynamics(*traj.states(t)) for t in (nodes[:-1], mids, nodes[1:])]
    return np.hstack([q, qd]), (tau[0] + 4 * tau[1] + tau[2]) / 6.0, T


def exact_scale(torques: np.ndarray, limits: Limits) -> float:
    """The least s with ``s * lower <= tau <= s * upper`` for every torque (N*m)."""
    tau = np.asarray(torques, float)
    up = np.where(tau > 0, tau / limits.torque_upper, 0.0)
    lo = np.where(tau < 0, tau / limits.torque_lower, 0.0)
    return float(max(np.max(up), np.max(lo), 0.0))


@interruptible
def solve_effort_bound(request, *, n_intervals: int = defaults.INTERVALS,
                       guesses: int = defaults.BOUND_GUESSES, seed: int = defaults.SEED,
                       refine_mesh: bool = False, rel_tol: float = 1e-3,
                       max_intervals: int = 400, jobs: int | None = defaults.JOBS,
                       compile: bool = True, ipopt_options: Mapping | None = None,
                       trajectories: Sequence = (),
                       search_step: float | None = defaults.BOUND_SEARCH_STEP,
                       progress: bool | Callable[[str], None] | None = None,
                       ) -> EffortBoundResult:
    """The least limit scale at which some torque history performs the task in time.

    Parameters
    ----------
    request : Request
        The arm; the task (start and end positions, rad, and velocities, rad/s); the
        limits, whose constant torque limits (N*m) are the ones scaled (other limits are
        ignored); the horizon: T is free in (0, ``request.max_duration``], by default
        :data:`~strongarm.defaults.EFFORT_HORIZON` s whatever the request's objective;
        and the scene (below).
    n_intervals : int
        Grid of the guesses (piecewise-constant torques); refined by doubling.
    guesses : int
        Seeded initial guesses (straight line and Sobol swings, T0 spread over the
        horizon).
    seed : int
        Seed of the guesses.
    refine_mesh : bool
        Double the grid, warm-started, until s changes by less than ``rel_tol``. Off by
        default: s changes by < 0.5 % from 100 to 400 intervals on the paper's tasks, and
        IPOPT's warm starts on these chaotic motions often wander for hundreds of
        iterations.
    rel_tol : float
        Relative change of s that ends the refinement.
    max_intervals : int
        Cap on the grid size.
    jobs : int, optional
        Worker processes for the guesses (default: the cores this process may use).
    compile : bool
        Compile the direct NLP to C (cached on disk).
    ipopt_options : mapping, optional
        Extra IPOPT options.
    trajectories : sequence of SplineTrajectory
        Known trajectories of the task (e.g. a smooth solution) to start from as well,
        resampled on the grid with their torques averaged over each interval: the
        bound is then at most about their scale.
    search_step : float, optional
        RK4 step cap (s) of the guesses; the best :data:`POLISHED` distinct minima are
        re-solved with :data:`MAX_STEP` (see the module notes). None: every guess on
        the :data:`MAX_STEP` NLP (slower; the same kind of answer).
    progress : callable, optional
        Called with a short text after every solver stage.
    request.scene
        A planar arm's scene: every checked pair keeps its margin (rows at the nodes,
        raised where the motion dips between them), checked on the interval-by-interval
        simulation like a plan's (:mod:`strongarm.certify.clearance`, from
        :data:`CLEARANCE_CHECK_SAMPLES` times, halved until they clear). A URDF arm's scene is
        refused (its meshes are not CasADi expressions).

    Returns
    -------
    EffortBoundResult
    """
    t_start = time.perf_counter()
    robot, task, limits, scene = request.robot, request.task, request.limits, request.scene
    h = float(_check_options(effort_horizon(request), n_intervals=n_intervals,
                             guesses=guesses, max_intervals=max_intervals,
                             trajectories=trajectories, search_step=search_step))
    jobs = default_jobs() if jobs is None else int(jobs)
    notes = []
    extra = limits.beyond_torque()
    if extra:
        notes.append(f"only the constant torque limits are imposed; {', '.join(extra)} "
                     "limits are ignored")
    clear = scene_clearance(robot, scene, task)
    extra = [_resampled(robot, traj, n_intervals) for traj in trajectories
             if traj.duration <= h]
    run = solve_direct(robot, task, limits, objective="effort", n_intervals=n_intervals,
                       guesses=guesses, seed=seed, duration_bounds=(MIN_DURATION, h),
                       t_estimate=h / 2, t_factors=(0.2, 2.0), harmonics=HARMONICS,
                       refine_mesh=refine_mesh,
                       rel_tol=rel_tol, max_intervals=max_intervals, max_step=MAX_STEP,
                       ipopt_options=_IPOPT | dict(ipopt_options or {}), jobs=jobs,
                       compile=compile, extra_guesses=extra,
                       progress=reporter(progress), scene=scene,
                       search_step=search_step, polish=POLISHED)
    notes.extend(run.notes)
    sol: DirectSolution = run.solution
    scale = exact_scale(sol.torques, limits)
    applied = np.clip(sol.torques, scale * limits.torque_lower, scale * limits.torque_upper)
    sim, defect, open_loop = _verified(robot, task, sol, applied)
    clearance = None
    if clear is not None:
        gap, pair, t_gap = motion_clearance(robot, clear, sim, CLEARANCE_CHECK_SAMPLES)
        clearance = {"clearance_m": gap, "pair": pair, "time_s": t_gap,
                     "margin_m": clear.geometry.margin, "samples": CLEARANCE_CHECK_SAMPLES}
    status, ok = _verdict(run.converged, clearance, defect, guesses, notes)
    if ok:
        notes.insert(0, f"limit scale {scale:.6g} (T = {sol.duration:.6f} s of at most "
                     f"{h:g} s), best of {guesses} guesses, N = {sol.n}")
    notes.append(f"largest node mismatch {defect:.2e}, open-loop end-state drift "
                 f"{open_loop:.2e} (rad, rad/s)")
    res = EffortBoundResult(
        success=ok, status=status, message="; ".join(notes), fun=scale, limit_scale=scale,
        duration=sol.duration, max_duration=h, torques=applied, times=sol.times,
        max_defect=defect, open_loop_error=open_loop, n_intervals=sol.n,
        mesh_history=run.mesh_history, guesses=run.guesses,
        candidates=_distinct(sol, run.candidates, run.converged),
        wall_time_s=time.perf_counter() - t_start,
        x=np.r_[applied.ravel(), sol.duration], clearance=clearance)
    for k, v in (("_simulation", sim), ("_robot", robot), ("_task", task),
                 ("_limits", limits), ("_direct", sol)):
        object.__setattr__(res, k, v)
    return res


def _check_options(max_duration: float, *, n_intervals: int, guesses: int,
                   max_intervals: int, trajectories: Sequence,
                   search_step: float | None = None) -> float:
    """The horizon (s), after refusing an invalid one or invalid options of
    :func:`solve_effort_bound` (ValueError naming it)."""
    if not (np.isfinite(max_duration) and max_duration > 2 * MIN_DURATION):
        raise ValueError(f"max_duration must be finite and > {2 * MIN_DURATION} s, got "
                         f"{max_duration}")
    for label, v, lo in (("n_intervals", n_intervals, 4),
                         ("guesses", guesses, 0 if trajectories else 1),
                         ("max_intervals", max_intervals, 4)):
        if int(v) != v or v < lo:
            raise ValueError(f"{label} must be an integer >= {lo}, got {v}")
    if search_step is not None and not (np.isfinite(search_step) and search_step > 0):
        raise ValueError(f"search_step must be None or a finite step > 0 s, got {search_step}")
    return max_duration


def _verified(robot: RobotModel, task: Task, sol: DirectSolution, applied: np.ndarray
              ) -> tuple[Simulation, float, float]:
    """The direct solution's torques simulated: ``(sim, defect, open_loop)``, the
    interval-by-interval simulation (restarted at every node), its largest node mismatch
    (with the ends' distance to the task's states) and the end-state drift of one
    open-loop simulation over the whole horizon (rad, rad/s)."""
    x0 = np.r_[task.start_position, task.start_velocity]
    xf = np.r_[task.end_position, task.end_velocity]
    sim = simulate_torques(robot, x0, sol.times, applied, restarts=sol.states)
    ends = max(float(np.max(np.abs(sol.states[0] - x0))),
               float(np.max(np.abs(sol.states[-1] - xf))))
    defect = max(float(np.max(sim.defects)) if sim.defects.size else 0.0, ends)
    open_loop = float(np.max(np.abs(simulate_torques(robot, x0, sol.times, applied)
                                    .final_state - xf)))
    return sim, defect, open_loop


def _verdict(converged: bool, clearance: dict | None, defect: float, guesses: int,
             notes: list[str]) -> tuple[int, bool]:
    """``(status, success)`` (see :class:`EffortBoundResult`), a failure's reason first
    in ``notes``."""
    if not converged:
        notes.insert(0, f"no direct solve converged ({guesses} guesses)")
        return 1, False
    if clearance is not None and clearance["clearance_m"] < clearance["margin_m"]:
        notes.insert(0, f"the motion comes {1000 * clearance['clearance_m']:.2f} mm close "
                     f"({clearance['pair']}), inside the scene's margin "
                     f"{1000 * clearance['margin_m']:g} mm")
        return 3, False
    if not defect <= DEFECT_TOLERANCE:
        notes.insert(0, f"node mismatch {defect:.3g} exceeds {DEFECT_TOLERANCE:g} "
                     "(rad, rad/s)")
        return 2, False
    return 0, True


def _distinct(best: DirectSolution, candidates: Sequence[DirectSolution],
              converged: bool) -> list[DirectSolution]:
    """The best solution (if converged) and up to :data:`CANDIDATES` in all distinct
    local minima of ``candidates`` (s or T 1 % apart), best first."""
    distinct: list[DirectSolution] = [best] if converged else []
    for c in candidates:
        if len(distinct) >= CANDIDATES:
            break
        if all(abs(c.limit_scale - o.limit_scale) > 0.01 * o.limit_scale
               or abs(c.duration - o.duration) > 0.01 * o.duration for o in distinct):
            distinct.append(c)
    return distinct
