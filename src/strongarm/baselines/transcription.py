"""Direct multiple shooting with piecewise-constant torques (unrestricted torque histories).

The spline NLP restricts the trajectory to n cubic pieces; this module solves the same
tasks over *any* piecewise-constant torque history on a uniform grid of N intervals,
which is what the arm's physics permits up to the grid. It serves three purposes:

* the time-optimal (Bang-bang) baseline (:mod:`strongarm.baselines.timeoptimal`, objective
  ``"time"``: minimise T within the torque limits);
* the minimum-effort bound (:mod:`strongarm.baselines.effortbound`, objective ``"effort"``:
  minimise the scale s such that every torque stays within s times its limits, T free
  up to a horizon);
* seeds for the spline NLP (:mod:`strongarm.planning.seeds` fits spline knots to these
  trajectories).

The NLP (:class:`ShootingNLP`): states ``X`` (2 dof x N+1) at the grid nodes, torques
``V`` (dof x N, divided by the limits' magnitudes), T and, for the effort objective, s.
Inside each interval ``substeps`` RK4 steps integrate the CasADi forward dynamics
exactly differentiated; IPOPT solves it with exact Hessians. The task's states and the
limits are NLP *parameters*, so one compiled library (CasADi's C code for the NLP,
built by the system C compiler and cached like :mod:`strongarm.nlp.compiled`'s kernels)
serves every task and limit of a robot on a grid. Joint velocities may be bounded at
the nodes (``velocity_cap``, rad/s), a guard against diverging iterates on long
horizons; it triples IPOPT's cost per iteration here, so it is off by default.

Initial guesses (:func:`guess_specs`): the straight joint-space line at an estimated T,
then seeded scrambled-Sobol swings; several run in parallel (:func:`solve_guesses`).
Results are checked by forward simulation
(:func:`strongarm.baselines.simulation.simulate_torques`, DOP853 with the robot's
reference forward dynamics, arc by arc).

All quantities are SI: s, rad, rad/s, rad/s^2, N*m.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from .._interrupt import watching
from .._pool import pool_size, process_pool
from ..model.limits import Limits
from ..model.robots.base import RobotModel
from ..model.task import Task
from .guesses import duration_estimate, guess_specs, guess_trajectory

OBJECTIVES = ("time", "effort")
MIN_DURATION = 0.01  # s, lower bound on T
MIN_SCALE, MAX_SCALE = 1e-4, 1e3  # bounds of the effort objective's limit scale
SPEED_EPS = 1e-3  # rad/s: smooths |qd| in the clearance rows' reach term
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
_NLPSOL_OPTIONS = {"print_time", "record_time", "expand", "error_on_fail", "verbose",
                   "show_eval_warnings"}


# ============================================================================ dynamics
def rk4_function(robot: RobotModel, steps: int) -> ca.Function:
    """``(x, tau, h) -> x(h)``: ``steps`` RK4 steps of the CasADi forward dynamics.

    One step is an SX function; several are its ``mapaccum`` (a loop, so the compiled
    code does not grow with the number of steps).
    """
    n = robot.dof
    x = ca.SX.sym("x", 2 * n)
    u = ca.SX.sym("tau", n)
    h = ca.SX.sym("h")

    def f(xx):
        return ca.vertcat(xx[n:], robot._fd(xx[:n], xx[n:], u))

    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    one = ca.Function("rk4_1", [x, u, h], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)],
                      ["x", "tau", "h"], ["xf"])
    if steps == 1:
        return one
    acc = one.mapaccum("rk4_acc", int(steps), [0], [0])
    xm, um, hm = ca.MX.sym("x", 2 * n), ca.MX.sym("tau", n), ca.MX.sym("h")
    out = acc(xm, ca.repmat(um, 1, steps), ca.repmat(hm / steps, 1, steps))
    return ca.Function(f"rk4_{steps}", [xm, um, hm], [out[:, -1]], ["x", "tau", "h"], ["xf"])


def ipopt_settings(extra: Mapping | None = None, max_iter: int = 3000) -> dict:
    """IPOPT settings of every direct solve; ``extra`` keys without a dot go to IPOPT."""
    # a trial point that diverges to NaN is simply rejected by IPOPT: no warning for it
    opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
            "show_eval_warnings": False, "ipopt.max_iter": max_iter, "ipopt.tol": 1e-9,
            "ipopt.mu_strategy": "adaptive"}
    for k, v in (extra or {}).items():
        opts[k if "." in k or k in _NLPSOL_OPTIONS else f"ipopt.{k}"] = v
    return opts


@dataclass
class DirectSolution:
    """One direct solve: states at the N + 1 nodes, torques per interval, T, s."""

    n: int
    duration: float
    states: np.ndarray  # (N + 1, 2 dof)
    torques: np.ndarray  # (N, dof), N*m
    limit_scale: float  # s (1 for the time objective)
    status: str
    iterations: int
    infeasibility: float

    @property
    def converged(self) -> bool:
        return self.status in CONVERGED

    @property
    def times(self) -> np.ndarray:
        """Node times (s)."""
        return np.linspace(0.0, self.duration, self.n + 1)

    def max_speed(self) -> float:
        """Largest joint speed at the nodes (rad/s)."""
        dof = self.torques.shape[1]
        return float(np.max(np.abs(self.states[:, dof:])))


class ShootingNLP:
    """Multiple-shooting NLP on a uniform grid of ``n`` intervals for one robot.

    Parameters
    ----------
    robot : RobotModel
    n : int
        Number of intervals N (piecewise-constant torques).
    substeps : int
        RK4 steps per interval.
    objective : {"time", "effort"}
    ipopt_options : mapping, optional
        Extra IPOPT options.
    compile : bool
        Compile the NLP's functions to C (cached on disk, shared by every task and limit
        of this robot and grid); False or no compiler: CasADi's VM (same results).
    max_iter : int
        IPOPT's iteration cap.
    scene : Scene, optional
        Keep every checked pair of the scene apart at the interior grid nodes (rows of
        :class:`strongarm.nlp.constraints.clearance.ClearanceConstraint`: a planar arm's CasADi
        shapes, m); each node's bound is given at :meth:`solve`.
    """

    def __init__(self, robot: RobotModel, n: int, substeps: int, objective: str = "time",
                 ipopt_options: Mapping | None = None, compile: bool = False,
                 max_iter: int = 3000, scene=None):
        if objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
        dof = robot.dof
        self.robot, self.n, self.dof, self.objective = robot, int(n), dof, objective
        self.substeps = int(substeps)
        self.step = rk4_function(robot, self.substeps)
        X = ca.MX.sym("X", 2 * dof, n + 1)
        V = ca.MX.sym("V", dof, n)  # torque / scale
        T = ca.MX.sym("T")
        p = ca.MX.sym("p", 7 * dof)  # x0, xf, scale, lower/scale, upper/scale
        x0, xf, scale = p[:2 * dof], p[2 * dof:4 * dof], p[4 * dof:5 * dof]
        lo_n, hi_n = p[5 * dof:6 * dof], p[6 * dof:]
        U = ca.repmat(scale, 1, n) * V
        nxt = self.step.map(n)(X[:, :-1], U, ca.repmat(T / n, 1, n))
        g = [ca.vec(X[:, 1:] - nxt), X[:, 0] - x0, X[:, -1] - xf]
        w = [ca.vec(X), ca.vec(V), T]
        if objective == "effort":
            s = ca.MX.sym("s")
            w.append(s)
            g += [ca.vec(V - s * ca.repmat(hi_n, 1, n)), ca.vec(V - s * ca.repmat(lo_n, 1, n))]
            f = s
        else:
            f = T
        self.n_eq = 2 * dof * (n + 2)  # continuity, start and end states
        self.clearance = None
        if scene is not None:
            from ..nlp.constraints.clearance import ClearanceConstraint

            clear = ClearanceConstraint(robot, scene)
            if clear.n_rows:
                self.clearance = clear
                # the interior nodes only (the task's end postures are checked beforehand),
                # each keeping what the arm can cover in half an interval at its speed on
                # top of the margin: at the nodes alone the optimum tunnels through an
                # obstacle between two of them (T then doubled with every doubling of N)
                d = clear.distance_function.map(n - 1)(X[:dof, 1:-1])
                speed = ca.sqrt(X[dof:, 1:-1] ** 2 + SPEED_EPS ** 2)
                reach = 0.5 * (T / n) * ca.mtimes(ca.DM(clear.levers()).T, speed)
                g.append(ca.vec(d - ca.repmat(reach, clear.n_rows, 1)))
        nlp = {"x": ca.vertcat(*w), "f": f, "g": ca.vertcat(*g), "p": p}
        opts = ipopt_settings(ipopt_options, max_iter)
        name = f"shooting_{objective}_{n}"
        if self.clearance is not None:  # the compiled library holds the scene's shapes
            name += "_scene_" + _scene_tag(scene)
        self.compiled = False
        self.solver = None
        if compile:
            from ..nlp.compiled import compile_nlpsol

            self.solver, self.compiled = compile_nlpsol(name, nlp, opts,
                                                        f"shooting_{objective}")
        if self.solver is None:
            self.solver = ca.nlpsol(name, "ipopt", nlp, opts)
        self.nw = nlp["x"].shape[0]

    @property
    def n_clearance(self) -> int:
        """Clearance rows per interior node (0 without a scene)."""
        return 0 if self.clearance is None else self.clearance.n_rows

    def solve(self, task: Task, limits: Limits, states: np.ndarray, torques: np.ndarray,
              duration: float, duration_bounds: tuple[float, float],
              limit_scale: float | None = None,
              velocity_cap: float | None = None,
              clearance_lift: np.ndarray | None = None) -> DirectSolution:
        """Solve from a guess: node states (N+1, 2 dof), torques (N, dof) N*m, T (s).

        ``duration_bounds`` (s) bound T; ``limit_scale`` is the effort objective's
        initial s (default: the guess's largest torque over its limit);
        ``velocity_cap`` (rad/s) bounds every joint speed at the nodes;
        ``clearance_lift`` (N - 1,) m raises the clearance bound of each interior node
        above the scene's margin (plus the planner's allowance).
        """
        n, dof = self.n, self.dof
        scale = limits.torque_range()
        lo_n, hi_n = limits.torque_lower / scale, limits.torque_upper / scale
        p = np.r_[task.start_position, task.start_velocity, task.end_position,
                  task.end_velocity, scale, lo_n, hi_n]
        v0 = np.asarray(torques, float) / scale
        t_lo, t_hi = float(duration_bounds[0]), float(duration_bounds[1])
        cap = np.r_[np.full(dof, np.inf),
                    np.full(dof, np.inf if velocity_cap is None else velocity_cap)]
        st0 = np.clip(np.asarray(states, float), -cap, cap)
        lbw = [np.tile(-cap, n + 1)]
        ubw = [np.tile(cap, n + 1)]
        if self.objective == "time":
            v0 = np.clip(v0, lo_n, hi_n)
            lbw.append(np.tile(lo_n, n))
            ubw.append(np.tile(hi_n, n))
        else:
            lbw.append(np.full(n * dof, -np.inf))
            ubw.append(np.full(n * dof, np.inf))
        lbw.append([t_lo])
        ubw.append([t_hi])
        w0 = [st0.ravel(), v0.ravel(), [np.clip(duration, t_lo, t_hi)]]
        ng = self.n_eq
        lbg, ubg = [np.zeros(ng)], [np.zeros(ng)]
        if self.objective == "effort":
            if limit_scale is None:
                limit_scale = float(np.max(np.maximum(v0 / hi_n, v0 / lo_n)))
            lbw.append([MIN_SCALE])
            ubw.append([MAX_SCALE])
            w0.append([np.clip(limit_scale, MIN_SCALE, MAX_SCALE)])
            lbg += [np.full(n * dof, -np.inf), np.zeros(n * dof)]
            ubg += [np.zeros(n * dof), np.full(n * dof, np.inf)]
        if self.clearance is not None:
            lift = np.zeros(n - 1) if clearance_lift is None else np.asarray(clearance_lift)
            lbg.append(np.repeat(self.clearance.lower + lift, self.n_clearance))
            ubg.append(np.full((n - 1) * self.n_clearance, np.inf))
        with watching():  # IPOPT swallows Ctrl-C: raised here instead of a failed solve
            sol = self.solver(x0=np.concatenate(w0), p=p, lbx=np.concatenate(lbw),
                              ubx=np.concatenate(ubw), lbg=np.concatenate(lbg),
                              ubg=np.concatenate(ubg))
        stats = self.solver.stats()
        w = np.asarray(sol["x"]).ravel()
        g = np.asarray(sol["g"]).ravel()[:ng]
        nx = 2 * dof * (n + 1)
        return DirectSolution(
            n=n, duration=float(w[nx + n * dof]), states=w[:nx].reshape(n + 1, 2 * dof),
            torques=w[nx:nx + n * dof].reshape(n, dof) * scale,
            limit_scale=float(w[-1]) if self.objective == "effort" else 1.0,
            status=str(stats["return_status"]), iterations=int(stats["iter_count"]),
            infeasibility=float(np.max(np.abs(g))) if g.size else 0.0)


def _scene_tag(scene) -> str:
    """A short hash of a scene's description (its compiled library's and cache's name)."""
    import hashlib
    import json

    blob = json.dumps(scene.to_dict(), sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def default_substeps(n: int, horizon: float, max_step: float | None = None) -> int:
    """RK4 steps per interval: ``ceil(200 / n)`` (at least 1), or enough that one step is
    at most ``max_step`` s over ``horizon`` s."""
    steps = max(1, math.ceil(200 / n))
    if max_step is not None:
        steps = max(steps, math.ceil(horizon / (n * max_step)))
    return steps


def refine_grid(sol: DirectSolution, step: ca.Function) -> tuple[np.ndarray, np.ndarray]:
    """Warm start on a grid twice as fine: halve every interval, same torques."""
    h = sol.duration / sol.n
    mids = np.asarray(step.map(sol.n)(sol.states[:-1].T, sol.torques.T,
                                      np.full((1, sol.n), h / 2))).T
    states = np.empty((2 * sol.n + 1, sol.states.shape[1]))
    states[0::2] = sol.states
    states[1::2] = mids
    return states, np.repeat(sol.torques, 2, axis=0)


# ============================================================================ parallel guesses
@dataclass(frozen=True)
class GuessJob:
    """What a worker needs to solve guesses of one direct problem."""

    robot: RobotModel
    task: Task
    limits: Limits
    n: int
    substeps: int
    objective: str
    duration_bounds: tuple[float, float]
    ipopt_options: dict | None
    compile: bool
    scene: object = None  # a Scene: clearance rows at the nodes (planar arms)


_NLPS: dict[tuple, ShootingNLP] = {}


def _nlp_for(job: GuessJob) -> ShootingNLP:
    key = (id(job.robot), job.robot.name, job.n, job.substeps, job.objective,
           repr(sorted((job.ipopt_options or {}).items())), job.compile,
           None if job.scene is None else _scene_tag(job.scene))
    if key not in _NLPS:
        if len(_NLPS) > 8:
            _NLPS.clear()
        _NLPS[key] = ShootingNLP(job.robot, job.n, job.substeps, job.objective,
                                 job.ipopt_options, compile=job.compile, scene=job.scene)
    return _NLPS[key]


def _solve_specs(job: GuessJob, specs: Sequence[dict]) -> list[DirectSolution]:
    nlp = _nlp_for(job)
    clip = job.limits if job.objective == "time" else None
    out = []
    for spec in specs:
        states, torques, t_guess = guess_trajectory(job.robot, job.task, clip, job.n, spec)
        out.append(nlp.solve(job.task, job.limits, states, torques, t_guess,
                             job.duration_bounds))
    return out


def solve_guesses(job: GuessJob, specs: Sequence[dict], jobs: int = 1,
                  progress: Callable[[str], None] | None = None) -> list[DirectSolution]:
    """Solve every guess of ``specs`` (in order), in ``jobs`` worker processes.

    The compiled library (if any) is built here first, so the workers only load it.
    """
    say = progress or (lambda _m: None)
    jobs = max(1, min(int(jobs), len(specs)))
    if jobs == 1:
        out = []
        for k, spec in enumerate(specs):
            out.extend(_solve_specs(job, [spec]))
            sol = out[-1]
            say(f"direct N={job.n} guess {k + 1} ({spec['kind']}, T0={spec['T']:.3f} s): "
                f"{sol.status}, T={sol.duration:.6f} s"
                + (f", s={sol.limit_scale:.4f}" if job.objective == "effort" else ""))
        return out
    _nlp_for(job)  # compile (or load) before the workers start
    jobs = pool_size(jobs, len(specs))
    chunks = [list(range(k, len(specs), jobs)) for k in range(jobs)]
    with process_pool(jobs, work=job) as pool:
        futures = [pool.submit(_solve_specs, job, [specs[i] for i in idx]) for idx in chunks]
        results: list[DirectSolution | None] = [None] * len(specs)
        for idx, fut in zip(chunks, futures, strict=True):
            for i, sol in zip(idx, fut.result(), strict=True):
                results[i] = sol
    for k, sol in enumerate(results):
        say(f"direct N={job.n} guess {k + 1} ({specs[k]['kind']}): {sol.status}, "
            f"T={sol.duration:.6f} s")
    return [r for r in results if r is not None]


def default_jobs() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


# ============================================================================ the direct stage
@dataclass
class DirectRun:
    """Outcome of :func:`solve_direct`: the best converged (or least infeasible) solution
    after mesh refinement, every guess's outcome and the refinement ladder."""

    solution: DirectSolution
    converged: bool
    guesses: list[dict]
    mesh_history: list[tuple[int, float]]
    notes: list[str]
    candidates: list[DirectSolution]  # converged first-grid solutions, best first


def solve_direct(robot: RobotModel, task: Task, limits: Limits, *, objective: str = "time",
                 n_intervals: int = 100, guesses: int = 8, seed: int = 0,
                 duration_bounds: tuple[float, float] = (MIN_DURATION, 20.0),
                 t_estimate: float | None = None,
                 t_factors: tuple[float, float] = (0.5, 2.5), harmonics: int = 1,
                 refine_mesh: bool = True,
                 rel_tol: float = 1e-3, max_intervals: int = 800,
                 substeps: int | None = None, max_step: float | None = None,
                 ipopt_options: Mapping | None = None, jobs: int = 1,
                 compile: bool = True, extra_guesses: Sequence[tuple] = (),
                 progress: Callable[[str], None] | None = None, scene=None,
                 search_step: float | None = None, polish: int = 4) -> DirectRun:
    """Solve the direct problem from ``guesses`` guesses, then double the grid.

    ``extra_guesses`` are ``(states (N+1, 2 dof), torques (N, dof) N*m, T s)`` on the
    first grid (e.g. a smooth solution resampled), solved in this process after the
    generated ones.

    The guesses run on ``n_intervals`` intervals (in ``jobs`` processes, with the NLP
    compiled); the best converged one is warm-started on grids twice as fine until the
    objective (T, or s) changes by less than ``rel_tol`` or N would exceed
    ``max_intervals``. ``max_step`` (s) caps the RK4 step over the longest T allowed.

    ``search_step`` (s, coarser than ``max_step``): the guesses run with RK4 steps of at
    most this; the best ``polish`` distinct converged ones are re-solved with the fine
    steps, and only those fine solutions are returned (:func:`polished`).

    With a ``scene`` (a planar arm's), the nodes keep every checked pair the scene's
    margin apart, and between the nodes too: where the motion integrated from a node
    dips below the margin within its interval (:func:`interval_clearance`), the bounds of
    that interval's nodes rise by the dip and the solve is repeated from its solution.
    """
    say = progress or (lambda _m: None)
    t_hi = float(duration_bounds[1])
    n = int(n_intervals)

    def steps(k: int) -> int:
        return substeps if substeps is not None else default_substeps(k, t_hi, max_step)

    t_est = duration_estimate(robot, task, limits, t_hi) if t_estimate is None else t_estimate
    specs = (guess_specs(int(guesses), t_est, robot.dof, seed, t_factors, harmonics)
             if guesses else [])
    search = steps(n) if search_step is None else default_substeps(n, t_hi, search_step)
    job = GuessJob(robot, task, limits, n, search, objective, tuple(duration_bounds),
                   dict(ipopt_options) if ipopt_options else None, compile, scene)
    sols = solve_guesses(job, specs, jobs, progress) if specs else []
    for states, torques, t_guess in extra_guesses:
        specs.append({"kind": "given", "T": float(t_guess)})
        sols.append(_nlp_for(job).solve(task, limits, states, torques, t_guess,
                                        duration_bounds))

    def value(s: DirectSolution) -> float:
        return s.duration if objective == "time" else s.limit_scale

    tried = [{"guess": spec["kind"], "initial_duration": float(spec["T"]),
              "duration": s.duration, "limit_scale": s.limit_scale, "status": s.status,
              "iterations": s.iterations} for spec, s in zip(specs, sols, strict=True)]
    good = sorted((s for s in sols if s.converged), key=value)
    notes: list[str] = []
    if search != steps(n):  # the coarse NLP only chose the minima: the fine one decides
        job = replace(job, substeps=steps(n))
        good, failed = polished(job, good, value, polish, say)
        sols = good + failed or sols
    converged = bool(good)
    current = good[0] if good else min(sols, key=lambda s: s.infeasibility)
    history = [(current.n, value(current))]
    fine: dict[int, ShootingNLP] = {}
    if converged and refine_mesh:
        while 2 * current.n <= max_intervals:
            k = 2 * current.n
            if k not in fine:  # one warm-started solve per grid: CasADi's VM suffices
                # a small initial barrier keeps IPOPT near the warm start
                warm = dict(ipopt_options or {}) | {"mu_init": 1e-6}
                fine[k] = ShootingNLP(robot, k, steps(k), objective, warm, scene=scene)
            states, torques = refine_grid(current, rk4_function(robot, steps(current.n)))
            new = fine[k].solve(task, limits, states, torques, current.duration,
                                duration_bounds, current.limit_scale)
            say(f"direct N={new.n}: {new.status}, T={new.duration:.6f} s"
                + (f", s={new.limit_scale:.6f}" if objective == "effort" else ""))
            if not new.converged:
                notes.append(f"mesh refinement stopped: N={new.n} did not converge "
                             f"({new.status})")
                break
            change = abs(value(new) - value(current)) / value(current)
            current = new
            history.append((new.n, value(new)))
            if change < rel_tol:
                break
        else:
            if len(history) > 1 and abs(history[-1][1] - history[-2][1]) / history[-1][1] \
                    >= rel_tol:
                notes.append(f"mesh refinement reached max_intervals={max_intervals} "
                             f"before the objective changed by less than {rel_tol:g}")
    nlp = fine.get(current.n) or _nlp_for(job)
    if converged and nlp.clearance is not None:
        current, ok = _clear_between_nodes(nlp, current, task, limits, duration_bounds,
                                           rk4_function(robot, steps(current.n)), say)
        converged = ok
        if not ok:
            notes.append("the scene's margin was not kept between the nodes after "
                         f"{CLEARANCE_ROUNDS} rounds of raised node bounds")
    return DirectRun(current, converged, tried, history, notes, good)


# IPOPT re-solving a coarse minimum on the fine NLP: no push off the bounds (T sits at its
# bound, and 1 % less T at 35 rad/s put IPOPT 0.16 rad off: it wandered to s = 1781 on
# T1) and a small monotone barrier, so that it stays at the minimum it starts next to
POLISH_OPTIONS = {"mu_strategy": "monotone", "mu_init": 1e-6, "bound_push": 1e-8,
                  "bound_frac": 1e-8}


def polished(job: GuessJob, good: Sequence[DirectSolution], value: Callable, count: int,
             say: Callable[[str], None]) -> tuple[list[DirectSolution], list[DirectSolution]]:
    """The best ``count`` distinct (objective or T 1 % apart) of the converged coarse
    solutions ``good`` (best first) re-solved warm on ``job``'s (fine) NLP: ``(converged,
    failed)``, each best first. Only these fine solutions are ever returned, verified or
    kept as seeds: the coarse RK4 steps only decide which minima are worth it."""
    nlp = _nlp_for(replace(job, ipopt_options=dict(job.ipopt_options or {})
                           | POLISH_OPTIONS))
    picked: list[DirectSolution] = []
    for c in (c for c in good if len(picked) < count):
        if all(abs(value(c) / value(o) - 1) > 0.01 or abs(c.duration / o.duration - 1) > 0.01
               for o in picked):
            picked.append(c)
    out = [nlp.solve(job.task, job.limits, c.states, c.torques, c.duration,
                     job.duration_bounds, c.limit_scale) for c in picked]
    say(f"direct N={job.n} polished on {job.substeps} RK4 steps per interval: "
        + ", ".join(f"{s.status} {value(s):.6g}" for s in out))
    return (sorted((s for s in out if s.converged), key=value),
            [s for s in out if not s.converged])


CLEARANCE_SAMPLES = 16  # per interval, where the motion between two nodes is checked
CLEARANCE_ROUNDS = 6  # re-solves with raised node bounds at most


def interval_clearance(nlp: ShootingNLP, sol: DirectSolution, step: ca.Function
                       ) -> np.ndarray:
    """Smallest smoothed pair distance (m; never above the true one, see
    :mod:`strongarm.nlp.constraints.clearance`) on each interval of a direct solution: at its two
    nodes and at :data:`CLEARANCE_SAMPLES` - 1 times between, the state integrated from
    the interval's first node under its torque (``step``: the NLP's RK4 steps).

    Parameters
    ----------
    nlp : ShootingNLP
        The NLP with a scene (``nlp.clearance``).
    sol : DirectSolution
        Its solution.
    step : casadi.Function
        ``(x, tau, h) -> x(h)`` (:func:`rk4_function`).

    Returns
    -------
    ndarray
        (N,) m.
    """
    n, dof = sol.n, sol.torques.shape[1]
    dist = nlp.clearance.distance_function.map(n + 1)
    node = np.asarray(dist(sol.states[:, :dof].T)).min(axis=0)
    worst = np.minimum(node[:-1], node[1:])
    h = sol.duration / n
    move = step.map(n)
    inner = nlp.clearance.distance_function.map(n)
    for frac in np.arange(1, CLEARANCE_SAMPLES) / CLEARANCE_SAMPLES:
        x = np.asarray(move(sol.states[:-1].T, sol.torques.T, np.full((1, n), frac * h)))
        worst = np.minimum(worst, np.asarray(inner(x[:dof])).min(axis=0))
    return worst


def _clear_between_nodes(nlp, current, task, limits, duration_bounds, step, say
                         ) -> tuple[DirectSolution, bool]:
    """Raise the node bounds of every interval that dips below the margin, re-solve."""
    margin = nlp.clearance.geometry.margin
    lift = np.zeros(current.n - 1)
    for _round in range(CLEARANCE_ROUNDS + 1):
        worst = interval_clearance(nlp, current, step)
        short = np.flatnonzero(worst < margin)
        if short.size == 0:
            return current, True
        if _round == CLEARANCE_ROUNDS:
            break
        deficit = nlp.clearance.lower - worst[short]
        for i, dd in zip(short, deficit, strict=True):  # interval i: nodes i and i + 1
            for node in (i, i + 1):
                if 1 <= node <= current.n - 1:
                    lift[node - 1] += dd
        new = nlp.solve(task, limits, current.states, current.torques, current.duration,
                        duration_bounds, current.limit_scale, clearance_lift=lift)
        say(f"direct N={new.n}, node clearance raised on {short.size} intervals: "
            f"{new.status}, T={new.duration:.6f} s")
        if not new.converged:
            break
        current = new
    return current, False
