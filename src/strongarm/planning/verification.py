"""Independent re-checks of a planned trajectory, after the solver has returned.

A solver's "converged" is not success. :func:`verify` checks

1. the boundary conditions of the task at t = 0 and t = T;
2. every limit on a dense grid (``dense_factor`` x the N constraint points, plus the
   knot times), with every local maximum within 1e-3 of its limit then located by a
   batched search between its grid neighbours -- so limits hold everywhere, not only at
   samples;
3. a forward simulation of the robot's dynamics (scipy ``solve_ivp``, DOP853,
   rtol = atol = 1e-10, piece by piece between knots) from the start state under the
   planned torques, using the robot's *reference* forward dynamics (Pinocchio's ABA for
   the built-in and URDF arms, i.e. not the planner's own equations).

Default tolerances (:class:`Tolerances`): boundary 1e-6 (rad, rad/s, rad/s^2); limits
1e-6 of each limit's magnitude; final state 1e-5 (rad, rad/s).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from ..model.spline import SplineTrajectory


@dataclass(frozen=True)
class Tolerances:
    """Acceptance tolerances of :func:`verify` (SI units)."""

    boundary: float = 1e-6
    limit_rel: float = 1e-6
    final_state: float = 1e-5
    dense_factor: int = 20

    def __post_init__(self):
        for label in ("boundary", "limit_rel", "final_state"):
            v = getattr(self, label)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"tolerance {label} must be finite and > 0, got {v}")
        if int(self.dense_factor) != self.dense_factor or self.dense_factor < 1:
            raise ValueError(f"dense_factor must be an integer >= 1, got {self.dense_factor}")


@dataclass
class LimitCheck:
    """Worst limit violations found on the dense grid and between its points.

    Violations are in units of each limit's magnitude (0.01 = 1 % beyond the limit);
    negative values are margins.
    """

    max_violation: float
    by_kind: dict[str, float]
    max_torque_violation_nm: float
    worst_s: list[float] = field(default_factory=list)
    worst_time: float = 0.0
    n_points: int = 0


def _refine_maxima(problem, x, s, candidates, torque_scale, rounds: int = 3,
                   samples: int = 33) -> list[tuple[float, float, int]]:
    """Search between grid points for the true maximum of each candidate's violation.

    Every candidate is a local maximum on the dense grid; its true maximum lies between
    the grid's neighbours. Each round samples every candidate's bracket at ``samples``
    evenly spaced times -- all candidates in one batched evaluation -- and narrows the
    bracket to the best sample's neighbours (1/16 of its width). Three rounds leave the
    best sample within w / 8192 of the maximum (w: the first bracket, two grid steps
    h = 1 / (20 (N - 1))), so it is missed by at most c'' (w / 8192)^2 / 2: below 1e-13
    of the limit even for a curvature c'' = 1e3 per unit normalised time^2.
    """
    if not candidates:
        return []
    lo, hi = problem.point_lower, problem.point_upper
    v0 = np.array([c[0] for c in candidates])
    s0 = np.array([c[1] for c in candidates])
    col = np.array([c[2] for c in candidates])
    i = np.searchsorted(s, s0)
    a = s[np.maximum(i - 1, 0)]
    b = s[np.minimum(i + 1, s.size - 1)]
    frac = np.linspace(0.0, 1.0, samples)
    best_f, best_s = v0.copy(), s0.copy()
    rows = np.arange(col.size)
    for _ in range(rounds):
        probe = a[:, None] + (b - a)[:, None] * frac  # (candidates, samples)
        c = problem.constraint_values(x, probe.ravel(), torque_scale)
        c = c[np.arange(probe.size), np.repeat(col, samples)].reshape(probe.shape)
        f = np.maximum(c - hi[col][:, None], lo[col][:, None] - c)
        j = np.argmax(f, axis=1)
        better = f[rows, j] > best_f
        best_f = np.where(better, f[rows, j], best_f)
        best_s = np.where(better, probe[rows, j], best_s)
        step = (b - a) / (samples - 1)
        a, b = np.maximum(probe[rows, j] - step, a), np.minimum(probe[rows, j] + step, b)
    return [(float(best_f[k]), float(best_s[k]), int(col[k])) for k in range(col.size)]


def check_limits(problem, x: np.ndarray, tolerances: Tolerances | None = None,
                 torque_scale: float = 1.0, max_refined: int | None = None,
                 quick: bool = False) -> LimitCheck:
    """Check every limit of ``problem`` for decision vector ``x`` between the samples.

    Every local maximum of a limit's violation on the dense grid that lies within 1e-3 of
    the limit is refined between its grid neighbours (all of them by default;
    ``max_refined`` caps the count, largest first). A maximum further below the limit
    than 1e-3 cannot reach it between grid points unless the curvature exceeds
    8e-3 / h^2 (about 3e4 per unit normalised time^2 for N = 100 and a 20x grid).

    ``quick``: when the grid alone already shows a clear excess (over 100 x the
    tolerance), skip the search between grid points and report the grid's values (a
    lower bound on the excess, enough to decide "infeasible" and where to add points).

    Returns the worst violation and the normalised times of violating local maxima
    (most violated first), which :mod:`strongarm.planning.planner` adds as constraint points.
    """
    tol = tolerances or Tolerances()
    s, grid_rows = problem.grid(tol.dense_factor)
    c = problem.constraint_values(x, s, torque_scale, grid_rows)
    lo, hi = problem.point_lower, problem.point_upper
    viol = np.maximum(c - hi, lo - c)  # (K, n_constraints)
    kinds = problem.point_kinds
    candidates: list[tuple[float, float, int]] = []  # (violation, s, column)
    near = -1e-3
    for col in range(viol.shape[1]):
        v = viol[:, col]
        left = np.concatenate([[-np.inf], v[:-1]])
        right = np.concatenate([v[1:], [-np.inf]])
        idx = np.where((v >= left) & (v >= right) & (v > near))[0]
        candidates.extend((float(v[i]), float(s[i]), col) for i in idx)
    candidates.sort(reverse=True)
    if quick and candidates and candidates[0][0] > 100.0 * tol.limit_rel:
        refined = candidates[:max_refined]
    else:
        refined = _refine_maxima(problem, x, s, candidates[:max_refined], torque_scale)
    grid_worst = max(candidates, default=(-np.inf, 0.0, 0))
    by_kind: dict[str, float] = {}
    for col, (kind, _j) in enumerate(kinds):
        by_kind[kind] = max(by_kind.get(kind, -np.inf), float(viol[:, col].max()))
    for vb, _sb, col in refined:
        kind = kinds[col][0]
        by_kind[kind] = max(by_kind[kind], vb)
    # Jerk is constant on each piece: checked exactly.
    lim = problem.limits
    if lim.has_jerk:
        traj = problem.trajectory(x)
        jerks = traj.segment_jerk()
        by_kind["jerk"] = max(float(np.max(np.abs(jk) / lim.max_jerk[j] - 1.0))
                              for j, jk in enumerate(jerks))
    worst = max(by_kind.values()) if by_kind else -np.inf
    scale = lim.torque_range() * torque_scale * problem.limit_scale_of(x)
    tq = [vb * scale[kinds[col][1]] for vb, _s, col in refined if kinds[col][0] == "torque"]
    tq_dense = [float(viol[:, col].max()) * scale[kinds[col][1]]
                for col in range(viol.shape[1]) if kinds[col][0] == "torque"]
    torque_nm = max(tq + tq_dense) if (tq or tq_dense) else 0.0
    bad = sorted(((vb, sb) for vb, sb, _ in refined if vb > tol.limit_rel), reverse=True)
    worst_s = [sb for _, sb in bad]
    duration = problem.duration_of(x)
    wt = max([*refined, grid_worst])[1] * duration  # time of the worst point-limit excess
    return LimitCheck(float(worst), by_kind, float(torque_nm), worst_s, wt, int(s.size))


def boundary_error(task, trajectory: SplineTrajectory) -> float:
    """Largest deviation from the task's boundary conditions (rad, rad/s, rad/s^2)."""
    ends = np.array([0.0, trajectory.duration])
    q = trajectory.evaluate(ends, 0)
    qd = trajectory.evaluate(ends, 1)
    errs = [q[0] - task.start_position, q[1] - task.end_position,
            qd[0] - task.start_velocity, qd[1] - task.end_velocity]
    qdd = trajectory.evaluate(ends, 2)
    if task.start_acceleration is not None:
        errs.append(qdd[0] - task.start_acceleration)
    if task.end_acceleration is not None:
        errs.append(qdd[1] - task.end_acceleration)
    return float(np.max(np.abs(np.concatenate(errs))))


@dataclass
class Simulation:
    """Forward simulation under the planned torques."""

    final_state_error: float
    max_tracking_error: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    success: bool
    message: str


def simulate(robot, task, trajectory: SplineTrajectory, rtol: float = 1e-10,
             atol: float = 1e-10) -> Simulation:
    """Integrate the dynamics from the start state under the planned torques.

    The torques are tau(t) = inverse dynamics of the planned state at t, fed to the
    robot's reference forward dynamics. Integration restarts at every knot, where the
    jerk (hence d tau/dt) jumps.
    """
    fd = robot.forward_dynamics_reference()
    dof = robot.dof
    T = trajectory.duration

    def planned_tau(t):
        q, qd, qdd = trajectory.states([t])
        return robot.inverse_dynamics(q[0], qd[0], qdd[0])

    def rhs(t, y):
        tau = planned_tau(min(max(t, 0.0), T))
        return np.concatenate([y[dof:], fd(y[:dof], y[dof:], tau)])

    breaks = np.unique(np.concatenate([[0.0, T]] + [trajectory.knot_times(j)
                                                    for j in range(dof)]))
    y = np.concatenate([task.start_position, task.start_velocity])
    ts, ys = [0.0], [y]
    ok, msg = True, "ok"
    for a, b in zip(breaks[:-1], breaks[1:], strict=True):
        sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=atol)
        if not sol.success or not np.all(np.isfinite(sol.y)):
            ok, msg = False, f"integration failed at t = {a:.6g} s: {sol.message}"
            break
        y = sol.y[:, -1]
        ts.append(b)
        ys.append(y)
    ys_arr = np.array(ys)
    tt = np.array(ts)
    q_plan, qd_plan = trajectory.evaluate(tt, 0), trajectory.evaluate(tt, 1)
    track = float(np.max(np.abs(np.hstack([ys_arr[:, :dof] - q_plan,
                                           ys_arr[:, dof:] - qd_plan]))))
    target = np.concatenate([task.end_position, task.end_velocity])
    final = float(np.max(np.abs(y - target))) if ok else float("inf")
    return Simulation(final, track, tt, ys_arr[:, :dof], ys_arr[:, dof:], ok, msg)


@dataclass
class VerificationReport:
    """Outcome of :func:`verify`; ``passed`` is the only basis for ``success``."""

    passed: bool
    boundary_error: float
    max_violation: float
    violation_by_kind: dict[str, float]
    max_torque_violation_nm: float
    worst_time: float
    final_state_error: float
    max_tracking_error: float
    dense_points: int
    reasons: list[str]
    tolerances: Tolerances
    clearance: dict | None = None  # strongarm.planning.clearance.ClearanceCheck, with a scene

    def to_dict(self) -> dict:
        """JSON-ready form of the verification report.

        Returns
        -------
        dict
        """
        d = asdict(self)
        d["tolerances"] = asdict(self.tolerances)
        return d


def verify(robot, task, limits, trajectory, tolerances: Tolerances | None = None,
           simulate_dynamics: bool = True, scene=None) -> VerificationReport:
    """Re-check a spline trajectory against a task and limits (see module docstring).

    Parameters
    ----------
    robot : RobotModel
    task : Task
    limits : Limits
    trajectory : SplineTrajectory or TrajectoryResult
        The trajectory (a result's ``trajectory`` is taken).
    tolerances : Tolerances, optional
    simulate_dynamics : bool
        Run the forward simulation (the slowest check).
    scene : Scene, optional
        Also certify the clearance in this scene
        (:func:`strongarm.planning.clearance.check_clearance`).

    Returns
    -------
    VerificationReport
        ``passed`` is the only basis for ``success``.
    """
    from ..nlp.problem import ProblemOptions, TrajectoryProblem

    traj = getattr(trajectory, "trajectory", trajectory)
    if not isinstance(traj, SplineTrajectory):
        raise TypeError("trajectory must be a SplineTrajectory or a result with one, got "
                        f"{type(trajectory).__name__}")
    breaks = tuple(tuple(b.knot_s) for b in traj.bases)
    uniform = all(b.uniform for b in traj.bases)
    problem = TrajectoryProblem(robot, task, limits, traj.n_splines, ProblemOptions(
        refine_slots=0, breaks=None if uniform else breaks,
        max_duration=max(60.0, 2 * traj.duration), scene=scene))
    return verify_x(problem, problem.join(traj.knots, traj.duration), tolerances,
                    simulate_dynamics)


def verify_x(problem, x: np.ndarray, tolerances: Tolerances | None = None,
             simulate_dynamics: bool = True, torque_scale: float = 1.0) -> VerificationReport:
    """Re-check a decision vector of ``problem`` (see module docstring).

    Parameters
    ----------
    problem : TrajectoryProblem
    x : ndarray
        Decision vector (knots, T).
    tolerances : Tolerances, optional
    simulate_dynamics : bool
        Run the forward simulation (the slowest check).
    torque_scale : float
        Factor on the torque limits (1 for the problem's own limits).

    Returns
    -------
    VerificationReport
    """
    tol = tolerances or Tolerances()
    traj = problem.trajectory(x)
    reasons = []
    be = boundary_error(problem.task, traj)
    if not be <= tol.boundary:
        reasons.append(f"boundary conditions off by {be:.3g} (tolerance {tol.boundary:g})")
    lc = check_limits(problem, x, tol, torque_scale)
    if not lc.max_violation <= tol.limit_rel:
        kind = max(lc.by_kind, key=lc.by_kind.get)
        excess = (f"{1000 * lc.max_violation:.3g} mm (planner's shapes)" if kind == "clearance"
                  else f"{100 * lc.max_violation:.3g}% of the limit")
        reasons.append(f"{kind} limit exceeded by {excess} at t = {lc.worst_time:.6g} s")
    clearance = None
    if getattr(problem.options, "scene", None) is not None:  # exact meshes, between samples
        from .clearance import check_clearance

        cc = check_clearance(problem, x=x, dense_factor=tol.dense_factor)
        clearance = cc.to_dict()
        if not cc.passed:
            reasons.append(cc.reason)
    if simulate_dynamics:
        sim = simulate(problem.robot_at(x), problem.task, traj)
        fse, track = sim.final_state_error, sim.max_tracking_error
        if not sim.success:
            reasons.append(sim.message)
        elif not fse <= tol.final_state:
            reasons.append(f"forward simulation ends {fse:.3g} from the target state "
                           f"(tolerance {tol.final_state:g})")
    else:
        fse, track = float("nan"), float("nan")
        reasons.append("forward simulation not run")
    return VerificationReport(not reasons, be, lc.max_violation, lc.by_kind,
                              lc.max_torque_violation_nm, lc.worst_time, fse, track,
                              lc.n_points, reasons, tol, clearance)
