"""Time-optimal (Bang-bang) baseline under constant torque limits (paper §1, §3.3).

The paper compares its smooth spline trajectories with the *optimal Bang-bang*
trajectories of the same tasks (Gallant & Gosselin 2016, §3.3, Fig. 4c-d): every joint
torque is at its lower or upper limit at all times and the optimisation vector is the
set of switching times. This module computes that baseline in three stages:

1. **Direct method.** Multiple shooting with piecewise-constant torques on a uniform
   grid of ``N`` intervals over [0, T], T a decision variable in [0.01, 20] s, RK4
   substeps of the CasADi forward dynamics inside every interval, solved by IPOPT with
   exact (CasADi AD) first and second derivatives. Several seeded initial guesses
   (straight line at several T, swings, random perturbations); the best converged one
   is kept and the grid is doubled until T changes by less than ``rel_tol``.
2. **Bang-bang refinement.** The switching structure of the direct solution (per joint,
   arcs at the upper or lower limit) fixes the torque pattern; the decision variables are
   then the arc durations (equivalently the switch times of every joint) and T, the end
   state is reached by many fixed RK4 steps per arc (step = arc duration / steps), and
   IPOPT minimises T warm-started from the direct solution. Interior (singular) arcs
   cannot be written in this form, in which case the direct solution is kept. The
   structure, its merging and the refinement live in :mod:`strongarm.baselines.bangbang`.
3. **Verification.** The final torques are simulated from the start state with
   :func:`scipy.integrate.solve_ivp` (DOP853, ``rtol = atol = 1e-10``), arc by arc so the
   torque discontinuities fall on integration boundaries, using the robot's independent
   :meth:`~strongarm.model.robots.base.RobotModel.forward_dynamics_reference` (Pinocchio ABA for
   the built-in arms). ``success`` requires solver convergence, every end position and
   velocity within 1e-3 (rad, rad/s) of the task, and torques within the limits.

All quantities are SI: s, rad, rad/s, rad/s^2, N*m.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from scipy.optimize import OptimizeResult

from .. import defaults
from .._interrupt import interruptible
from ..files.schema import Nodes, TimeOptimalDocument, to_builtins
from ..model.limits import Limits
from ..model.paper import BANGBANG_DURATIONS as PAPER_BANGBANG_DURATIONS  # noqa: E402
from ..model.paper import PERCENT_OF_STATIC as PAPER_PERCENT_OF_STATIC  # noqa: E402
from ..model.robots.base import RobotModel
from ..model.task import Task
from ..progress import reporter
from .bangbang import (
    Arc,
    Segments,
    Structure,
    extract_structure,
    merge,
    refine_switch_times,
    structures_from_segments,
)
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

MAX_DURATION = 20.0  # s, upper bound on T
STATE_TOLERANCE = 1e-3  # rad and rad/s: allowed end-state error of the verified simulation
TORQUE_TOLERANCE = 1e-9  # relative to the torque range: allowed limit excess
MIN_ARC = 1e-7  # s: Bang-bang arcs that shrink below this are dropped
CLEARANCE_CHECK_SAMPLES = 4001  # first grid of the motion's clearance check (then halved)
# The direct solves converge in 30-300 iterations (0.1-2 s) when they converge; a guess
# for limits that cannot do the task wanders until IPOPT's cap, so the cap is kept low.
# It counts iterations, never seconds: which guesses converge must not depend on the
# machine (the 15 s wall-time cap this replaces rarely bound at 10 ms per iteration).
_GUESS_IPOPT = {"max_iter": 1000}

__all__ = ["Arc", "TimeOptimalResult", "extract_structure", "paper_duration",
           "solve_time_optimal"]


# ============================================================================ result
class TimeOptimalResult(OptimizeResult):
    """Result of :func:`solve_time_optimal` (a :class:`scipy.optimize.OptimizeResult`).

    Attributes
    ----------
    success : bool
        Solver converged, the verified end state is within 1e-3 rad (rad/s) of the task's
        in every coordinate and the torques are within the limits.
    status : int
        0 success; 1 no solver run converged; 2 verified end-state error too large;
        3 torques outside the limits; 4 the motion inside a scene's margin.
    message : str
        What was done (Bang-bang refinement or direct solution, and why) and any failure.
    x : ndarray
        Final decision vector. Bang-bang: the switch times of joint 1, then of joint 2,
        ..., then T (s), the paper's optimisation vector. Direct fallback: the torques of
        every interval (row-major, ``N x dof``, N*m), then T.
    nit : int
        IPOPT iterations of the final solve.
    fun : float
        The objective, equal to ``duration``.
    duration : float
        Trajectory time T (s).
    method : str
        ``"bang-bang"`` (switch-time refinement) or ``"direct"`` (fallback).
    switch_times : list of list of float
        Per joint, the times (s) at which its torque switches limit.
    arcs : list of list of (float, float, str)
        Per joint, ``(t_start, t_end, kind)`` with kind ``"upper"``, ``"lower"`` or
        ``"interior"`` (a singular arc, torque strictly inside the limits).
    final_state_error : float
        Max abs difference between the verified simulated end state and the task's end
        state, over positions (rad) and velocities (rad/s).
    final_state : ndarray
        Simulated end state ``[q, qd]``.
    torque_excess : float
        Largest limit excess of the applied torques, relative to the torque range.
    direct_duration : float
        T (s) of the (mesh-refined) direct method.
    n_intervals : int
        Grid size N of the final direct solve.
    mesh_history : list of (int, float)
        ``(N, T)`` of every direct solve on the refinement ladder.
    guesses : list of dict
        Per initial guess: its description, initial T, final T, IPOPT status.
    wall_time_s : float
        Wall-clock time of the whole computation (s; same name as in
        :class:`~strongarm.planning.result.TrajectoryResult`).
    clearance : dict or None
        With a scene: the smallest pair distance of the verified motion
        (``clearance_m``, m; the planner's shapes), its ``pair`` and ``time_s`` (s), the
        scene's ``margin_m`` and the number of ``samples`` checked; None without one.
    """

    def __repr__(self) -> str:
        state = "verified" if self.get("success") else "not verified"
        return (f"<TimeOptimalResult {state}: T = {self.get('duration', float('nan')):.6g} s; "
                f"{len(self.get('guesses', []))} guesses, "
                f"{self.get('wall_time_s', float('nan')):.2f} s>")

    def sample(self, k: int = 200) -> dict[str, list]:
        """Samples of the verified (simulated) trajectory at ``k`` equally spaced times.

        Parameters
        ----------
        k : int
            Number of samples, >= 2, from t = 0 to t = T inclusive.

        Returns
        -------
        dict
            ``t`` (k,) in s; ``q`` rad, ``qd`` rad/s, ``qdd`` rad/s^2 and ``tau`` N*m,
            each a ``k x dof`` nested list. At a switch time the torque after the switch
            is reported (right-continuous), at t = T the last arc's.
        """
        if int(k) != k or k < 2:
            raise ValueError(f"the number of samples k must be an integer >= 2, got {k}")
        sim: Simulation = self._simulation
        t = np.linspace(0.0, sim.boundaries[-1], int(k))
        q, qd, qdd, tau = sim.evaluate(t, self._robot.forward_dynamics_reference())
        return {"t": t.tolist(), "q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(),
                "tau": tau.tolist()}

    def to_dict(self, samples: int = 200) -> dict:
        """JSON-ready summary with ``samples`` points of the verified trajectory: the
        :class:`~strongarm.files.schema.TimeOptimalDocument` of :meth:`document`.

        Parameters
        ----------
        samples : int
            Number of time samples (see :meth:`sample`).

        Returns
        -------
        dict
            Keys ``success, message, duration, t, q, qd, qdd, tau, switch_times, arcs,
            final_state_error, direct_duration, limits, task, robot, paper_duration,
            units`` and a few diagnostics (``method``, ``status``, ``n_intervals``,
            ``mesh_history``, ``guesses``: one entry per guess, ``wall_time_s``).
            ``paper_duration`` is the paper's Bang-bang time (s) when robot, task and
            limits are the paper's, else ``None``.
        """
        return to_builtins(self.document(samples))

    def document(self, samples: int = 200) -> TimeOptimalDocument:
        """The result as its typed document (no ``format`` field).

        Parameters
        ----------
        samples : int
            Number of time samples (see :meth:`sample`).

        Returns
        -------
        TimeOptimalDocument
        """
        return TimeOptimalDocument(
            success=bool(self.success), status=int(self.status), message=str(self.message),
            method=self.method, duration=float(self.duration), **self.sample(samples),
            switch_times=[[float(v) for v in ts] for ts in self.switch_times],
            arcs=[[[float(a), float(b), kind] for a, b, kind in arcs] for arcs in self.arcs],
            final_state_error=float(self.final_state_error),
            direct_duration=float(self.direct_duration), n_intervals=int(self.n_intervals),
            mesh_history=[[int(n), float(t)] for n, t in self.mesh_history],
            guesses=self.guesses, direct=self._direct_nodes(),
            wall_time_s=float(self.wall_time_s), limits=self._limits.to_dict(),
            task=self._task.to_dict(), robot=self._robot.describe(),
            paper_duration=paper_duration(self._robot, self._task, self._limits),
            clearance=self.get("clearance"),
            units={"t": "s", "duration": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2",
                   "tau": "N*m", "switch_times": "s", "arcs": "s",
                   "final_state_error": "rad (positions), rad/s (velocities)",
                   "paper_duration": "s"})

    def _direct_nodes(self) -> Nodes:
        """The direct solution's node states (what seeds are fitted to): its times (s),
        positions (rad) and velocities (rad/s)."""
        d, dof = self._direct, self._robot.dof
        return Nodes(t=d.times.tolist(), q=d.states[:, :dof].tolist(),
                     qd=d.states[:, dof:].tolist(), duration=float(d.duration))


def paper_duration(robot: RobotModel, task: Task, limits: Limits) -> float | None:
    """The paper's Bang-bang time (s) if this is one of its cases, else ``None``.

    A case is the paper's when the robot is the unloaded :class:`PlanarRR`, the task is
    one of T1..T4 with Table 3's states, and the limits are 50 %/75 % of static effort.
    """
    from ..model.robots.planar import PlanarRR
    from ..model.task import PAPER_TASKS

    ref = PAPER_TASKS.get(task.name)
    if ref is None or not isinstance(robot, PlanarRR) or robot.payload_mass != 0.0:
        return None
    same_task = all(np.allclose(getattr(task, f), getattr(ref, f)) for f in
                    ("start_position", "end_position", "start_velocity", "end_velocity"))
    paper_limits = Limits.percent_of_static(PlanarRR(), PAPER_PERCENT_OF_STATIC)
    same_limits = (np.allclose(limits.torque_lower, paper_limits.torque_lower, rtol=1e-9)
                   and np.allclose(limits.torque_upper, paper_limits.torque_upper, rtol=1e-9))
    return PAPER_BANGBANG_DURATIONS[task.name] if same_task and same_limits else None


# ============================================================================ main
@interruptible
def solve_time_optimal(request, *, n_intervals: int = defaults.INTERVALS,
                       guesses: int = defaults.TIME_OPTIMAL_GUESSES, seed: int = defaults.SEED,
                       refine_mesh: bool = True, rel_tol: float = 1e-3,
                       max_intervals: int = 800, substeps: int | None = None,
                       switch_tol: float = 1e-3, bangbang: bool = True,
                       bangbang_steps: int = 1000,
                       ipopt_options: Mapping | None = None, jobs: int | None = defaults.JOBS,
                       compile: bool = True,
                       progress: bool | Callable[[str], None] | None = None,
                       ) -> TimeOptimalResult:
    """Minimum-time trajectory under constant torque limits (the paper's Bang-bang baseline).

    Parameters
    ----------
    request : Request
        The arm (its CasADi forward dynamics are used by the optimiser and its
        :meth:`~strongarm.model.robots.base.RobotModel.forward_dynamics_reference` for the
        verification), the task (start and end positions, rad, and velocities, rad/s;
        prescribed accelerations are not imposed, Bang-bang torques fix them, and the
        message says so), the limits (only the constant torque limits, N*m, apply; the
        message names the others) and the scene (below).
    n_intervals : int
        Grid size N of the first direct solve (>= 2).
    guesses : int
        Number of initial guesses of the direct method (>= 1): the straight joint-space
        line (cubic Hermite between the task's states) at an estimated T, then seeded
        scrambled-Sobol (quasi-random) perturbations of it: a half-sine swing of
        -2..2 rad per joint and T from 0.5 to 2.5 times the estimate. The task has
        several local minima (see the module notes); more guesses find better ones.
    seed : int
        Seed of the quasi-random initial guesses.
    refine_mesh : bool
        Double N (warm-started from the best solution) until T changes by less than
        ``rel_tol`` or N would exceed ``max_intervals``.
    rel_tol : float
        Relative change of T (> 0) that ends the mesh refinement (1e-3 = 0.1 %).
    max_intervals : int
        Cap on N during refinement.
    substeps : int, optional
        RK4 steps per grid interval; default ``max(1, ceil(200 / N))``.
    switch_tol : float
        A torque within ``switch_tol`` times its range of a limit is on that limit.
    bangbang : bool
        Refine the switch times in Bang-bang form (otherwise keep the direct solution).
    bangbang_steps : int
        Total RK4 steps over [0, T] in the Bang-bang refinement (shared among arcs in
        proportion to their durations, at least 4 per arc).
    ipopt_options : mapping, optional
        Extra IPOPT options (e.g. ``{"print_level": 5}``).
    jobs : int, optional
        Worker processes for the guesses (default: the cores this process may use).
    compile : bool
        Compile the direct NLP to C (cached on disk, shared by every task and limit of the
        robot); False: CasADi's VM (same results, slower).
    progress : callable, optional
        Called with a short text after every solver stage.
    request.scene
        A planar arm's scene: the trajectory keeps every checked pair its margin apart
        (rows at the grid nodes, raised where the motion dips between them; the Bang-bang
        form is kept only if its simulated motion keeps the margin too). The verified
        motion's clearance is checked like a plan's (:mod:`strongarm.certify.clearance`,
        from :data:`CLEARANCE_CHECK_SAMPLES` times, halved between them until they clear).
        A URDF arm's scene (exact meshes,
        not CasADi expressions) is refused: its time-optimal baseline ignores the scene.

    Returns
    -------
    TimeOptimalResult
        See :class:`TimeOptimalResult`.

    Raises
    ------
    ValueError
        If task or limits do not match the robot's joint count, or for invalid options.
    """
    start_time = time.perf_counter()
    robot, task, limits, scene = request.robot, request.task, request.limits, request.scene
    _check_options(n_intervals=n_intervals, guesses=guesses, max_intervals=max_intervals,
                   bangbang_steps=bangbang_steps, rel_tol=rel_tol, switch_tol=switch_tol,
                   substeps=substeps)
    say = reporter(progress)
    jobs = default_jobs() if jobs is None else int(jobs)
    if jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs}")
    notes = _ignored(task, limits)
    x0 = np.r_[task.start_position, task.start_velocity]
    xf = np.r_[task.end_position, task.end_velocity]
    clear = scene_clearance(robot, scene, task)

    # ---- 1. direct method
    run = solve_direct(robot, task, limits, objective="time", n_intervals=n_intervals,
                       guesses=guesses, seed=seed, duration_bounds=(MIN_DURATION, MAX_DURATION),
                       refine_mesh=refine_mesh, rel_tol=rel_tol, max_intervals=max_intervals,
                       substeps=substeps,
                       ipopt_options=_GUESS_IPOPT | dict(ipopt_options or {}), jobs=jobs,
                       compile=compile, progress=say, scene=scene)
    notes.extend(run.notes)
    direct = run.solution
    # ---- 2. switching structure and Bang-bang refinement
    structures = [extract_structure(direct.torques[:, j], direct.duration,
                                    limits.torque_lower[j], limits.torque_upper[j],
                                    switch_tol) for j in range(robot.dof)]
    segments, nit = _bang_bang(robot, structures, direct, limits, x0, xf, notes,
                               converged=run.converged, guesses=guesses, bangbang=bangbang,
                               steps=bangbang_steps, ipopt_options=ipopt_options, say=say)
    if segments is not None and not _keeps_margin(robot, clear, x0, segments, notes):
        segments, nit = None, direct.iterations
    # ---- 3. verification
    motion = (_direct_motion(direct, structures, limits) if segments is None else
              _bang_bang_motion(segments, structures, direct, limits, rel_tol, notes))
    sim = simulate_torques(robot, x0, motion.boundaries, motion.torques)
    final_error = float(np.max(np.abs(sim.final_state - xf)))
    excess = _torque_excess(motion.torques, limits)
    clearance = _clearance(robot, clear, sim)
    status, ok = _verdict(run.converged, clearance, final_error, excess, notes)
    notes.append(f"T = {motion.duration:.6f} s, verified end-state error {final_error:.2e}")
    if clearance is not None:
        notes.append(_clearance_note(clearance, ok))
    result = TimeOptimalResult(
        success=ok, status=status, message="; ".join(notes), x=motion.x, nit=nit,
        fun=motion.duration, duration=motion.duration, method=motion.method,
        switch_times=[list(st.switch_times) for st in motion.structures],
        arcs=[list(st.arcs) for st in motion.structures], final_state_error=final_error,
        final_state=sim.final_state, torque_excess=excess,
        direct_duration=direct.duration, n_intervals=direct.n, mesh_history=run.mesh_history,
        guesses=run.guesses, wall_time_s=time.perf_counter() - start_time, clearance=clearance)
    for name, value in (("_direct", direct), ("_simulation", sim), ("_robot", robot),
                        ("_task", task), ("_limits", limits)):
        object.__setattr__(result, name, value)
    return result


def _check_options(*, n_intervals: int, guesses: int, max_intervals: int,
                   bangbang_steps: int, rel_tol: float, switch_tol: float,
                   substeps: int | None) -> None:
    """Refuse invalid options of :func:`solve_time_optimal` (ValueError naming one)."""
    for label, v, lo in (("n_intervals", n_intervals, 2), ("guesses", guesses, 1),
                         ("max_intervals", max_intervals, 2), ("bangbang_steps",
                                                               bangbang_steps, 1)):
        if int(v) != v or v < lo:
            raise ValueError(f"{label} must be an integer >= {lo}, got {v}")
    if not (np.isfinite(rel_tol) and rel_tol > 0):
        raise ValueError(f"rel_tol must be > 0, got {rel_tol}")
    if not (0 < switch_tol < 0.5):
        raise ValueError(f"switch_tol must be in (0, 0.5), got {switch_tol}")
    if substeps is not None and (int(substeps) != substeps or substeps < 1):
        raise ValueError(f"substeps must be an integer >= 1, got {substeps}")


def _ignored(task: Task, limits: Limits) -> list[str]:
    """The notes on what the baseline does not impose: task accelerations, limits beyond
    the constant torque limits."""
    notes = []
    if task.start_acceleration is not None or task.end_acceleration is not None:
        notes.append("task accelerations are not imposed (Bang-bang torques fix them)")
    extra = limits.beyond_torque()
    if extra:
        notes.append(f"only the constant torque limits are imposed; {', '.join(extra)} "
                     "limits are ignored")
    return notes


def _bang_bang(robot: RobotModel, structures: list[Structure], direct: DirectSolution,
               limits: Limits, x0: np.ndarray, xf: np.ndarray, notes: list[str], *,
               converged: bool, guesses: int, bangbang: bool, steps: int,
               ipopt_options: Mapping | None, say: Callable[[str], None]
               ) -> tuple[Segments | None, int]:
    """The Bang-bang form of the direct solution, if it has one: ``(segments, nit)``, the
    refined segments (None: the direct solution is kept, and ``notes`` says why first)
    and the iterations of the final solve."""
    interior = [j for j, st in enumerate(structures) if st.interior]
    if not converged:
        notes.insert(0, f"no direct solve converged ({guesses} guesses); returning the "
                     "least infeasible one")
    elif interior:
        where = ", ".join(f"{robot.joint_names[j]} {a:.4f}-{b:.4f} s"
                          for j in interior for a, b, kind in structures[j].arcs
                          if kind == "interior")
        notes.insert(0, f"direct solution has interior (singular) arcs ({where}); not a "
                     "Bang-bang solution, the direct solution is kept")
    elif not bangbang:
        notes.insert(0, "Bang-bang refinement disabled; direct solution kept")
    else:
        segments, status, nit = refine_switch_times(
            robot, structures, direct, limits, x0, xf, steps, ipopt_options, MAX_DURATION, say)
        if segments is None:
            notes.insert(0, f"Bang-bang refinement did not converge ({status}); direct "
                         "solution kept")
        return segments, nit
    return None, direct.iterations


def _keeps_margin(robot: RobotModel, clear, x0: np.ndarray, segments: Segments,
                  notes: list[str]) -> bool:
    """Whether the Bang-bang form's simulated motion keeps the scene's margin (True
    without a scene); if not, ``notes`` says so first."""
    if clear is None:
        return True
    sim = simulate_torques(robot, x0, segments.boundaries, segments.torques)
    gap, _pair, _t = motion_clearance(robot, clear, sim, CLEARANCE_CHECK_SAMPLES)
    if gap >= clear.geometry.margin:
        return True
    notes.insert(0, f"the Bang-bang form comes {1000 * gap:.2f} mm close in the "
                 f"scene (margin {1000 * clear.geometry.margin:g} mm): its switch "
                 "times ignore the scene; the direct solution is kept")
    return False


@dataclass
class _Motion:
    """The torques verified: piecewise constant between ``boundaries`` (s), N*m."""

    method: str  # "bang-bang" or "direct"
    duration: float
    boundaries: np.ndarray
    torques: np.ndarray
    x: np.ndarray  # the decision vector reported (see TimeOptimalResult.x)
    structures: list[Structure]


def _bang_bang_motion(segments: Segments, direct_structures: list[Structure],
                      direct: DirectSolution, limits: Limits, rel_tol: float,
                      notes: list[str]) -> _Motion:
    """The refined Bang-bang torques (vanished arcs dropped), with the note saying what
    was refined first in ``notes``."""
    dof = len(direct_structures)
    duration = float(segments.durations.sum())
    structures = structures_from_segments(segments, dof, limits, min_arc=MIN_ARC)
    segments = merge(structures, duration, limits)  # without vanished arcs
    x = np.r_[[t for st in structures for t in st.switch_times], duration]
    n_switches = sum(len(st.switch_times) for st in structures)
    n_direct_switches = sum(len(st.switch_times) for st in direct_structures)
    plural = "" if n_switches == 1 else "es"
    text = (f"Bang-bang: {n_switches} switch{plural} refined from the direct solution "
            f"(N={direct.n}, T={direct.duration:.6f} s)")
    if duration > direct.duration * (1 + rel_tol):
        text += (f"; note: longer than the direct solution by "
                 f"{duration / direct.duration - 1:.2%}")
    if n_switches < n_direct_switches:
        text += f"; {n_direct_switches - n_switches} switches vanished (arcs < {MIN_ARC:g} s)"
    notes.insert(0, text)
    return _Motion("bang-bang", duration, segments.boundaries, segments.torques, x,
                   structures)


def _direct_motion(direct: DirectSolution, structures: list[Structure],
                   limits: Limits) -> _Motion:
    """The direct solution's torques (clipped to the limits) on its grid, and its
    switching ``structures``."""
    applied = np.clip(direct.torques, limits.torque_lower, limits.torque_upper)
    return _Motion("direct", direct.duration, np.linspace(0.0, direct.duration, direct.n + 1),
                   applied, np.r_[applied.ravel(), direct.duration], structures)


def _torque_excess(torques: np.ndarray, limits: Limits) -> float:
    """Largest limit excess of ``torques`` (N*m), relative to the torque range."""
    span = limits.torque_upper - limits.torque_lower
    return float(max(0.0, np.max((torques - limits.torque_upper) / span),
                     np.max((limits.torque_lower - torques) / span)))


def _clearance(robot: RobotModel, clear, sim: Simulation) -> dict | None:
    """The verified motion's clearance entry (m, s; None without a scene)."""
    if clear is None:
        return None
    gap, pair, t_gap = motion_clearance(robot, clear, sim, CLEARANCE_CHECK_SAMPLES)
    return {"clearance_m": gap, "pair": pair, "time_s": t_gap,
            "margin_m": clear.geometry.margin, "samples": CLEARANCE_CHECK_SAMPLES}


def _clearance_note(clearance: dict, ok: bool) -> str:
    """The message's last note: the verified motion's clearance (mm)."""
    gap, margin = 1000 * clearance["clearance_m"], 1000 * clearance["margin_m"]
    if ok:
        return (f"clearance {gap:.2f} mm >= margin {margin:g} mm over the simulated motion "
                "(exact shapes, between samples too)")
    return f"clearance {gap:.2f} mm over the simulated motion"


def _verdict(converged: bool, clearance: dict | None, final_error: float, excess: float,
             notes: list[str]) -> tuple[int, bool]:
    """``(status, success)`` of the verified motion (see :class:`TimeOptimalResult`), the
    reason of a failure first in ``notes``."""
    if not converged:
        return 1, False
    if clearance is not None and clearance["clearance_m"] < clearance["margin_m"]:
        notes.insert(0, f"the motion comes {1000 * clearance['clearance_m']:.2f} mm close "
                     f"({clearance['pair']}), inside the scene's margin "
                     f"{1000 * clearance['margin_m']:g} mm")
        return 4, False
    if final_error > STATE_TOLERANCE:
        notes.insert(0, f"verified end-state error {final_error:.3g} exceeds "
                     f"{STATE_TOLERANCE:g} (rad, rad/s)")
        return 2, False
    if excess > TORQUE_TOLERANCE:
        notes.insert(0, f"torques exceed the limits by {excess:.3g} of their range")
        return 3, False
    return 0, True
