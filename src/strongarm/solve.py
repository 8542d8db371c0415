"""NLP solvers and the one-call planner.

:class:`NLPSolver` wraps strongarm's trust-region SQP (:mod:`strongarm.sqp`, the default),
IPOPT, or CasADi's own SQP method, built once per problem; exact first and second
derivatives come from CasADi in every case.
:func:`optimise_start` runs one start: optional continuation over looser torque limits,
the solve, then *refinement* -- the trajectory is checked between the N points and,
where it breaks a limit, those times become extra constraint points and the NLP is
solved again (warm-started). :func:`solve` runs many starts (see
:mod:`strongarm.multistart`) and returns a :class:`TrajectoryResult` whose ``success``
comes from :func:`strongarm.verify.verify`, never from the solver.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np
from scipy.optimize import OptimizeResult

from .problem import TrajectoryProblem
from .sqp import ElasticSQP
from .verify import Tolerances, VerificationReport, check_limits, verify

METHODS = ("sqp", "ipopt", "casadi-sqp")


@dataclass(frozen=True)
class SolverOptions:
    """Options of :class:`NLPSolver`.

    Attributes
    ----------
    method : {"sqp", "ipopt", "casadi-sqp"}
        ``"sqp"``: :class:`strongarm.sqp.ElasticSQP` (dense elastic trust-region SQP with
        DAQP subproblems); ``"ipopt"``: IPOPT with MUMPS; ``"casadi-sqp"``: CasADi's
        ``sqpmethod`` with qpOASES (kept for comparison: it fails from random guesses).
    max_iter : int
        Iteration cap per NLP solve.
    tol : float
        Optimality tolerance: IPOPT's ``tol``; CasADi sqpmethod's ``tol_du``; for
        ``"sqp"`` the step-length tolerance (see :class:`strongarm.sqp.ElasticSQP`).
    constr_viol_tol : float
        Constraint violation tolerance on the scaled constraints (fraction of a limit).
    jit : bool
        Compile the NLP functions with the system C compiler (faster iterations, a few
        seconds to build).
    """

    method: str = "sqp"
    max_iter: int = 300
    tol: float = 1e-8
    constr_viol_tol: float = 1e-9
    jit: bool = False

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"solver method must be one of {METHODS}, got {self.method!r}")
        if int(self.max_iter) != self.max_iter or self.max_iter < 1:
            raise ValueError(f"max_iter must be an integer >= 1, got {self.max_iter}")


@dataclass
class RawSolution:
    x: np.ndarray
    converged: bool
    status: str
    iterations: int
    wall_time_s: float
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None


class NLPSolver:
    """A CasADi NLP solver for a :class:`~strongarm.problem.TrajectoryProblem`."""

    def __init__(self, problem: TrajectoryProblem, options: SolverOptions | None = None):
        self.problem = problem
        self.options = opt = options or SolverOptions()
        common: dict = {"print_time": False}
        if opt.jit:
            common |= {"jit": True, "compiler": "shell",
                       "jit_options": {"flags": ["-O1"], "verbose": False}}
        else:
            common["expand"] = True
        self._sqp = None
        if opt.method == "sqp":
            # linear objectives: the point-by-point (compiled) functions; else CasADi's
            funcs = (problem.pointwise() if problem.options.objective in ("time", "effort")
                     else problem.nlp())
            self._sqp = ElasticSQP(funcs, max_iter=opt.max_iter, tol=opt.tol,
                                   constr_viol_tol=opt.constr_viol_tol)
        elif opt.method == "ipopt":
            settings = common | {
                "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": opt.max_iter,
                "ipopt.tol": opt.tol, "ipopt.constr_viol_tol": opt.constr_viol_tol,
                "ipopt.mu_strategy": "adaptive"}
            self._solver = ca.nlpsol("strongarm_ipopt", "ipopt", problem.nlp(), settings)
        else:
            settings = common | {
                "qpsol": "qpoases",
                "qpsol_options": {"printLevel": "none", "error_on_fail": False,
                                  "sparse": False},
                "hessian_approximation": "exact", "convexify_strategy": "eigen-clip",
                "max_iter": opt.max_iter, "tol_pr": opt.constr_viol_tol, "tol_du": opt.tol,
                "print_header": False, "print_iteration": False, "print_status": False,
                "error_on_fail": False}
            self._solver = ca.nlpsol("strongarm_sqp", "sqpmethod", problem.nlp(), settings)

    @property
    def warm_starts_duals(self) -> bool:
        """Whether passing the previous multipliers helps (the SQP's Hessian uses them)."""
        return self._sqp is not None

    def __call__(self, x0: np.ndarray, params: np.ndarray, lam_x0=None, lam_g0=None
                 ) -> RawSolution:
        pb = self.problem
        if self._sqp is not None:
            r = self._sqp.solve(x0, params, pb.lbx, pb.ubx, pb.lbg, pb.ubg, lam_g0=lam_g0,
                                warm=lam_g0 is not None)
            return RawSolution(r.x, r.success, r.status, r.iterations, r.wall_time_s,
                               None, r.lam_g)
        args = {"x0": x0, "p": params, "lbx": pb.lbx, "ubx": pb.ubx, "lbg": pb.lbg,
                "ubg": pb.ubg}
        if lam_x0 is not None:
            args["lam_x0"] = lam_x0
        if lam_g0 is not None:
            args["lam_g0"] = lam_g0
        t0 = time.perf_counter()
        try:
            sol = self._solver(**args)
        except RuntimeError as err:  # the SQP's QP solver can throw on a bad subproblem
            return RawSolution(np.asarray(x0, float), False, f"error: {err}".splitlines()[0],
                               0, time.perf_counter() - t0)
        wall = time.perf_counter() - t0
        try:
            st = self._solver.stats()
            status = str(st.get("return_status", "unknown"))
            converged = bool(st.get("success", False))
            nit = int(st.get("iter_count", 0))
        except RuntimeError:  # CasADi's SQP cannot always report stats after a QP failure
            status, converged, nit = "unknown", False, 0
        x = np.asarray(sol["x"], dtype=float).ravel()
        return RawSolution(x, converged and bool(np.all(np.isfinite(x))), status, nit, wall,
                           np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())


@dataclass
class StartOutcome:
    """What one start of a multi-start run did (JSON-ready through ``to_dict``)."""

    index: int
    converged: bool
    feasible: bool
    duration: float
    objective: float
    iterations: int
    wall_time_s: float
    status: str
    max_violation: float
    refinements: int
    x: list[float] = field(repr=False, default_factory=list)
    x0: list[float] = field(repr=False, default_factory=list)
    family: str = "random"  # where the initial guess came from (strongarm.seeded.FAMILIES)

    def to_dict(self, with_vectors: bool = False) -> dict:
        d = asdict(self)
        if not with_vectors:
            d.pop("x")
            d.pop("x0")
        return d


def optimise_start(problem: TrajectoryProblem, solver: NLPSolver, x0: np.ndarray,
                   index: int = 0, tolerances: Tolerances | None = None,
                   continuation: Sequence[float] = (), max_refinements: int = 8,
                   torque_scale: float = 1.0) -> StartOutcome:
    """Solve from one initial guess, then refine until limits hold between samples.

    Parameters
    ----------
    continuation : sequence of float
        Factors > 1 on the torque limits to solve first, in order, each warm-started
        from the last (e.g. ``(2.0, 1.5, 1.2)``); empty for the paper's plain protocol.
    max_refinements : int
        Rounds of "add the violating times as constraint points and re-solve".
    torque_scale : float
        Factor on the torque limits of the final solve (1: the problem's limits).
    """
    tol = tolerances or Tolerances()
    t0 = time.perf_counter()
    x0 = np.asarray(x0, dtype=float)
    x = x0
    iters = 0
    stage_note = ""
    lam = None  # multipliers of the last stage, for solvers that warm-start on them
    if problem.effort:
        continuation = ()  # looser limits only rescale the limit scale s being minimised
    for factor in continuation:
        raw = solver(x, problem.parameters((), factor * torque_scale), None, lam)
        iters += raw.iterations
        if not raw.converged:
            stage_note = f" (continuation stopped at x{factor:g}: {raw.status})"
            lam = None
            break
        x = raw.x
        lam = raw.lam_g if solver.warm_starts_duals else None
    slots: list[float] = []
    refinements = 0
    margin = 0.0  # extra relative tightening of the torque limits, when points are not enough
    raw = solver(x, problem.parameters(slots, torque_scale), None, lam)
    iters += raw.iterations
    if not raw.converged and continuation and x is not x0:
        # The looser limits led to a basin without a feasible point: fall back to the
        # plain protocol from the original guess, so continuation never loses a start.
        raw = solver(np.asarray(x0, dtype=float), problem.parameters(slots, torque_scale))
        iters += raw.iterations
        stage_note += "; fell back to the original guess"
    viol = float("nan")
    while raw.converged:
        check = check_limits(problem, raw.x, tol, torque_scale, quick=True)
        viol = check.max_violation
        if viol <= tol.limit_rel or refinements >= max_refinements:
            break
        room = problem.options.refine_slots - len(slots)
        # A point at a violating maximum alone just pushes the maximum aside by up to half
        # the gap to the next point (so the excess falls only ~4x per round); flanking
        # points at a quarter of the sample spacing shrink that gap 4x (excess ~16x).
        h = 0.25 / (problem.options.n_points - 1)
        new = []
        for s0 in check.worst_s:
            for s in (s0, s0 - h, s0 + h):
                if 0.0 <= s <= 1.0 and all(abs(s - o) > 1e-7 for o in slots + new):
                    new.append(s)
        new = new[:max(room, 0)]
        slots.extend(new)
        # Each round moves the maxima a little; from the second round (or with no room left)
        # also shrink the limits by 1.5 x what is still violated.
        if not new or refinements >= 1:
            margin += 1.5 * viol
        if margin >= 0.5:
            break
        refinements += 1
        raw = solver(raw.x, problem.parameters(slots, torque_scale, 1.0 - margin),
                     raw.lam_x, raw.lam_g if solver.warm_starts_duals else None)
        iters += raw.iterations
    if not raw.converged:
        viol = float("nan")
    feasible = bool(raw.converged and viol <= tol.limit_rel)
    obj = problem.objective(raw.x) if raw.converged else float("nan")
    return StartOutcome(index, raw.converged, feasible, problem.duration_of(raw.x), obj, iters,
                        time.perf_counter() - t0, raw.status + stage_note, float(viol),
                        refinements,
                        raw.x.tolist(), list(map(float, x0)))


def _family_counts(starts: Sequence[StartOutcome]) -> dict:
    out: dict[str, dict[str, int]] = {}
    for o in starts:
        c = out.setdefault(o.family, {"tried": 0, "feasible": 0})
        c["tried"] += 1
        c["feasible"] += int(o.feasible)
    return out


def evaluate_as_is(problem: TrajectoryProblem, x: np.ndarray, index: int, family: str,
                   tolerances: Tolerances | None = None,
                   torque_scale: float = 1.0) -> StartOutcome:
    """A start taken as it is, without optimisation: feasible if every limit holds
    between the samples (used for exact embeddings of known feasible solutions)."""
    tol = tolerances or Tolerances()
    t0 = time.perf_counter()
    x = np.asarray(x, dtype=float)
    viol = check_limits(problem, x, tol, torque_scale).max_violation
    return StartOutcome(index, True, bool(viol <= tol.limit_rel), problem.duration_of(x),
                        problem.objective(x), 0, time.perf_counter() - t0, "taken as given",
                        float(viol), 0, x.tolist(), x.tolist(), family)


class TrajectoryResult(OptimizeResult):
    """Result of :func:`solve` (a :class:`scipy.optimize.OptimizeResult`).

    Attributes
    ----------
    success : bool
        True only if the returned trajectory passed :func:`strongarm.verify.verify`.
    status : int
        0 verified; 1 no start converged to a feasible point; 2 candidates found but
        none passed verification.
    message : str
    x : ndarray
        Decision vector (knots of every joint, then T).
    nit : int
        NLP iterations of the returned start (all its solves).
    trajectory : SplineTrajectory or None
    duration : float
        T (s).
    verification : VerificationReport or None
    starts : list of StartOutcome
    problem : TrajectoryProblem
    wall_time_s : float
    """

    def sample(self, k: int) -> dict:
        """``k`` evenly spaced samples from 0 to T inclusive: t, q, qd, qdd, tau."""
        if int(k) != k or k < 2:
            raise ValueError(f"samples must be an integer >= 2, got {k}")
        if self.trajectory is None:
            raise ValueError("no trajectory to sample")
        t = np.linspace(0.0, self.trajectory.duration, int(k))
        q, qd, qdd = self.trajectory.states(t)
        tau = self.problem.robot.inverse_dynamics(q, qd, qdd)
        return {"t": t, "q": q, "qd": qd, "qdd": qdd, "tau": tau}

    def to_dict(self, samples: int = 201) -> dict:
        """JSON-ready result (see README, "JSON result")."""
        pb: TrajectoryProblem = self.problem
        d: dict = {
            "format": "strongarm.trajectory/1",
            "units": {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "tau": "N*m",
                      "duration": "s", "energy": "N^2*m^2*s", "knots": "rad"},
            "success": bool(self.success), "status": int(self.status),
            "message": str(self.message),
            "robot": pb.robot.describe(), "task": pb.task.to_dict(),
            "limits": pb.limits.to_dict(), "objective": pb.options.objective,
            "n_splines": pb.n_splines, "n_points": pb.options.n_points,
            "solver": self.get("solver", "ipopt"),
            "starts": {"tried": len(self.starts),
                       "converged": sum(s.converged for s in self.starts),
                       "succeeded": sum(s.feasible for s in self.starts),
                       "seed": self.get("seed"), "init": self.get("init"),
                       "winner_family": self.get("seed_family"),
                       "families": _family_counts(self.starts)},
            "max_duration_s": pb.options.max_duration,
            "wall_time_s": float(self.wall_time_s),
        }
        if pb.effort:
            d["limit_scale"] = (None if self.trajectory is None
                                else float(pb.limit_scale_of(self.x)))
            d["units"]["limit_scale"] = "fraction of the given limits"
        if self.trajectory is not None:
            traj = self.trajectory
            smp = self.sample(samples)
            d |= {"duration": traj.duration,
                  "energy": float(pb.energy(self.x)),
                  "knots": [k.tolist() for k in traj.knots],
                  "knot_times": [traj.knot_times(j).tolist() for j in range(traj.dof)],
                  "x": np.asarray(self.x).tolist(), "nit": int(self.nit)}
            d |= {k: np.asarray(v).tolist() for k, v in smp.items()}
        else:
            d |= {"duration": None, "knots": None, "t": [], "q": [], "qd": [], "qdd": [],
                  "tau": []}
        ver: VerificationReport | None = self.verification
        d["verification"] = None if ver is None else ver.to_dict()
        d["max_violation"] = None if ver is None else ver.max_violation
        d["max_torque_violation_nm"] = None if ver is None else ver.max_torque_violation_nm
        d["final_state_error"] = None if ver is None else ver.final_state_error
        d["boundary_error"] = None if ver is None else ver.boundary_error
        d["start_outcomes"] = [s.to_dict() for s in self.starts]
        for key in ("time_optimal_duration", "time_optimal_ratio", "effort_bound",
                    "effort_bound_duration", "effort_bound_source", "effort_bound_ratio",
                    "why"):
            if key in self:
                d[key] = self[key]
        return d


def solve(problem: TrajectoryProblem, starts: int = 100, seed: int = 0, jobs: int = 1,
          solver: SolverOptions | None = None, init: str = "seeded",
          tolerances: Tolerances | None = None, progress: bool = False,
          guesses: Sequence[np.ndarray] | None = None,
          transcription: bool | None = None, seeds: Sequence | None = None
          ) -> TrajectoryResult:
    """Plan a verified trajectory from seeded and random starts.

    Parameters
    ----------
    problem : TrajectoryProblem
    starts : int
        Number of random starts (the paper's guesses, §3.2.3), >= 0.
    seed : int
        Seed; random start ``i`` uses ``numpy.random.default_rng([seed, i])``, so
        results do not depend on ``jobs``.
    jobs : int
        Worker processes (1: run in this process).
    solver : SolverOptions, optional
    init : {"seeded", "random", "continuation"}
        ``"seeded"``: starts that know the dynamics first (see :mod:`strongarm.seeded`:
        fitted to the time-optimal or minimum-effort trajectories, and the solution on
        fewer splines embedded exactly), then the random starts of the paper's protocol.
        ``"random"``: the paper's protocol only (knots uniform in [-pi, pi] rad,
        T0 = 1 s). ``"continuation"``: the same random guesses, each solved first at
        looser torque limits (x2, x1.5, x1.2) and warm-started down to the real ones.
    tolerances : Tolerances, optional
    progress : bool
        Show a progress bar (and what the seeds are computing, on stderr).
    guesses : sequence of ndarray, optional
        Extra initial guesses (e.g. a previous solution), tried before the others.
    transcription : bool, optional
        Whether ``"seeded"`` uses direct-transcription seeds (default: for arms of up
        to 3 joints; they cost a one-off computation per task and limits, cached).
    seeds : sequence of strongarm.seeded.Seed, optional
        With ``"seeded"``: these seeds instead of the computed ones (a caller that
        schedules the seed problems itself, like the analyses).

    Returns
    -------
    TrajectoryResult
        ``seed_family`` says which family of starts produced the returned trajectory.
    """
    from .multistart import INITS, StartSpec, run_starts
    from .seeded import seeds_for

    if init not in INITS:
        raise ValueError(f"init must be one of {INITS}, got {init!r}")
    if int(starts) != starts or starts < 0:
        raise ValueError(f"starts must be an integer >= 0, got {starts}")
    solver = solver or SolverOptions()
    tol = tolerances or Tolerances()
    t0 = time.perf_counter()
    explicit = [("given", np.asarray(g, float)) for g in (guesses or [])]
    as_is: list[tuple[str, np.ndarray]] = []
    info: dict = {}
    if init == "seeded":
        def seeded_only(p: TrajectoryProblem) -> TrajectoryResult:
            return solve(p, starts=0, jobs=1, solver=solver, init="seeded", tolerances=tol,
                         progress=progress, transcription=transcription)

        if seeds is None:
            seeds, info = seeds_for(problem, seeded_only, (solver, tol), transcription, jobs,
                                    progress)
        for sd in seeds:
            explicit.append((sd.family, sd.x0))
            if sd.as_is:
                as_is.append((sd.family, sd.x0))
    spec = StartSpec(problem=problem, solver=solver, tolerances=tol,
                     init="random" if init == "seeded" else init, seed=seed)
    outcomes = run_starts(spec, range(int(starts)), jobs=jobs, progress=progress,
                          guesses=[x for _, x in explicit])
    for o in outcomes:
        if o.index < 0:
            o.family = explicit[-o.index - 1][0]
    for k, (family, x) in enumerate(as_is):
        outcomes.append(evaluate_as_is(problem, x, -(len(explicit) + k + 1), family, tol))
    return finish(problem, outcomes, tol, time.perf_counter() - t0, solver=solver.method,
                  seed=seed, init=init, seed_info=info)


def _tightest_scale(problem: TrajectoryProblem, x: np.ndarray, report: VerificationReport,
                    tol: Tolerances) -> tuple[np.ndarray, VerificationReport]:
    """Effort objective: the least limit scale at which ``x``'s trajectory (which does not
    depend on it) still passes verification -- the solver's s keeps the refinement's
    safety margin. Returns ``x`` with that scale and its report (or the input's)."""
    margin = max(report.violation_by_kind.get(k, -np.inf) for k in ("torque", "torque_speed"))
    if not np.isfinite(margin) or margin >= 0:
        return x, report
    tight = x.copy()
    tight[-1] = x[-1] * (1.0 + margin + 0.5 * tol.limit_rel)
    again = verify(problem, tight, tol)
    return (tight, again) if again.passed else (x, report)


def finish(problem: TrajectoryProblem, outcomes: list[StartOutcome], tol: Tolerances,
           wall: float, **extra) -> TrajectoryResult:
    """Pick the best feasible start and fully verify it (next best if it fails)."""
    feasible = sorted((o for o in outcomes if o.feasible), key=lambda o: o.objective)
    res = TrajectoryResult(success=False, status=1, x=None, nit=0, trajectory=None,
                           duration=float("nan"), verification=None, starts=outcomes,
                           seed_family=None, limit_scale=float("nan"),
                           problem=problem, wall_time_s=wall,
                           message=f"no start out of {len(outcomes)} reached a feasible "
                                   f"trajectory", **extra)
    first_report = None
    for o in feasible:
        x = np.asarray(o.x)
        report = verify(problem, x, tol)
        first_report = first_report or (o, report)
        if report.passed and problem.effort:
            x, report = _tightest_scale(problem, x, report, tol)
        if report.passed:
            best = (f"best limit scale = {problem.limit_scale_of(x):.6g} (T = "
                    f"{problem.duration_of(x):.6g} s)" if problem.effort
                    else f"best T = {problem.duration_of(x):.6g} s")
            res.update(success=True, status=0, x=x, nit=o.iterations,
                       trajectory=problem.trajectory(x), duration=problem.duration_of(x),
                       verification=report, seed_family=o.family,
                       limit_scale=problem.limit_scale_of(x),
                       message=f"verified: {len(feasible)} of {len(outcomes)} starts feasible; "
                               f"{best} (start {o.index})")
            break
    else:
        if first_report is not None:
            o, report = first_report
            x = np.asarray(o.x)
            res.update(status=2, x=x, nit=o.iterations, trajectory=problem.trajectory(x),
                       duration=problem.duration_of(x), verification=report,
                       seed_family=o.family, limit_scale=problem.limit_scale_of(x),
                       message="no candidate passed verification: " + "; ".join(report.reasons))
    res.wall_time_s = wall
    return res
