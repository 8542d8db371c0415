"""Independent re-checks of a planned trajectory, after the solver has returned.

A solver's "converged" is not success. :func:`verify` checks

1. the boundary conditions of the task at t = 0 and t = T;
2. every limit on a dense grid (``dense_factor`` x the N constraint points, plus the
   knot times), with every local maximum within 1e-3 of its limit then located by a
   batched search between its grid neighbours -- so limits hold everywhere, not only at
   samples;
3. the task's poses, straight lines and via points with Pinocchio's forward kinematics
   (:mod:`strongarm.certify.geometric`), when it has any;
4. the planned torques against an independent inverse dynamics (``pinocchio.rnea``, for
   robots with a Pinocchio model) on the dense grid;
5. a forward simulation of the robot's *reference* forward dynamics (Pinocchio's ABA for
   the built-in and URDF arms, i.e. not the planner's own equations) under the planned
   torques, by *windows*: each window starts from the planned state and its end-state
   defect must stay below ``defect_rate`` x its length. The windows are the knot
   intervals, cut so that none is longer than 1 / lambda, lambda the fastest growth rate
   of the arm's linearised open-loop dynamics along the motion (``pinocchio``'s ABA
   derivatives), so that an integration error is amplified at most e-fold within one.
   An open-loop simulation over the whole motion (an unstable arm amplifies 1e-10 by
   e^(lambda T)) proves nothing about the plan; its drift is reported as information on
   how much feedback a controller needs (``final_state_error``), never as pass or fail.

Default tolerances (:class:`Tolerances`): boundary 1e-6 (rad, rad/s, rad/s^2); limits
1e-6 of each limit's magnitude; simulation defect 1e-5 (rad, rad/s) per second of window;
inverse dynamics 1e-8 of the torque limit range.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from .._blas import single_threaded
from ..errors import InputError
from ..model.spline import SplineTrajectory
from .dynamics import inverse_dynamics_error, simulate

# Which rule certified a result, written into every report: 1 was the open-loop
# final-state error over the whole motion, 2 the windowed simulation and the rnea check.
RULE = 2


@dataclass(frozen=True)
class Tolerances:
    """Acceptance tolerances of :func:`verify` (SI units)."""

    boundary: float = 1e-6
    limit_rel: float = 1e-6
    defect_rate: float = 1e-5  # (rad, rad/s) per s of window
    dynamics_rel: float = 1e-8  # planned vs reference inverse dynamics, of the torque range
    dense_factor: int = 20

    def __post_init__(self):
        for label in ("boundary", "limit_rel", "defect_rate", "dynamics_rel"):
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
    v0 = np.array([c[0] for c in candidates])
    s0 = np.array([c[1] for c in candidates])
    col = np.array([c[2] for c in candidates])
    best_f, best_s = _bracket_search(
        lambda t: problem.constraint_values(x, t, torque_scale), s, v0, s0, col,
        problem.point_lower, problem.point_upper, rounds, samples)
    return [(float(best_f[k]), float(best_s[k]), int(col[k])) for k in range(col.size)]


def _bracket_search(values_at, grid: np.ndarray, v0: np.ndarray, t0: np.ndarray,
                    col: np.ndarray, lo: np.ndarray, hi: np.ndarray, rounds: int,
                    samples: int) -> tuple[np.ndarray, np.ndarray]:
    """The largest excess of column ``col[k]`` between the grid neighbours of its local
    maximum ``(t0[k], v0[k])``: ``rounds`` rounds, each sampling every bracket at
    ``samples`` times in one batched ``values_at(times)`` (rows: times, columns: limits)
    and narrowing it to the best sample's neighbours. Returns (excess, where)."""
    i = np.searchsorted(grid, t0)
    a, b = grid[np.maximum(i - 1, 0)], grid[np.minimum(i + 1, grid.size - 1)]
    frac = np.linspace(0.0, 1.0, samples)
    best_f, best_t = v0.copy(), t0.copy()
    rows = np.arange(col.size)
    for _ in range(rounds):
        probe = a[:, None] + (b - a)[:, None] * frac  # (candidates, samples)
        c = values_at(probe.ravel())
        c = c[np.arange(probe.size), np.repeat(col, samples)].reshape(probe.shape)
        f = np.maximum(c - hi[col][:, None], lo[col][:, None] - c)
        j = np.argmax(f, axis=1)
        better = f[rows, j] > best_f
        best_f = np.where(better, f[rows, j], best_f)
        best_t = np.where(better, probe[rows, j], best_t)
        step = (b - a) / (samples - 1)
        a, b = np.maximum(probe[rows, j] - step, a), np.minimum(probe[rows, j] + step, b)
    return best_f, best_t


@single_threaded()  # small dense algebra: one BLAS thread (strongarm._blas)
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
        if kinds[col][0] in POLYNOMIAL_KINDS:
            idx = _plateau_ends(v, idx)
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
    # the motion's parts, measured exactly (jerk is constant on each piece)
    by_kind.update(_motion_excess(problem.constraints, lambda: problem.trajectory(x)))
    lim = problem.limits
    worst = max(by_kind.values()) if by_kind else -np.inf
    scale = lim.torque_range() * torque_scale * problem.limit_scale_of(x)
    tq = [vb * scale[kinds[col][1]] for vb, _s, col in refined if kinds[col][0] == "torque"]
    tq_dense = [float(viol[:, col].max()) * scale[kinds[col][1]]
                for col in range(viol.shape[1]) if kinds[col][0] == "torque"]
    torque_nm = max(tq + tq_dense) if (tq or tq_dense) else 0.0
    bad = sorted(((vb, sb, col) for vb, sb, col in refined if vb > tol.limit_rel),
                 reverse=True)
    # the worst excess of every kind first, then the others by size: the refinement's few
    # slots then serve a small position excess near a joint limit as well as many
    # clearance dips
    first: dict[str, int] = {}
    for i, (_vb, _sb, col) in enumerate(bad):
        first.setdefault(kinds[col][0], i)
    order = sorted(first.values()) + [i for i in range(len(bad)) if i not in first.values()]
    worst_s = [bad[i][1] for i in order]
    duration = problem.duration_of(x)
    wt = max([*refined, grid_worst])[1] * duration  # time of the worst point-limit excess
    return LimitCheck(float(worst), by_kind, float(torque_nm), worst_s, wt, int(s.size))


POLYNOMIAL_KINDS = frozenset({"position", "velocity", "acceleration", "jerk"})  # per piece


def _plateau_ends(v: np.ndarray, idx: np.ndarray, flat: float = 1e-12) -> np.ndarray:
    """``idx`` (local maxima of grid values ``v``) less the points inside a plateau, where
    ``v`` is the same (within ``flat``) at a point and both neighbours: a velocity riding
    its limit on a straight piece (a UR5 plan: 803 such points, 4 s a search round). A
    piece of a :data:`POLYNOMIAL_KINDS` row equal at three grid points in a row is constant
    there, so only the plateau's ends can hide a larger excess beside them: kept."""
    d = np.abs(np.diff(v))
    inner = np.zeros(v.size, bool)
    inner[1:-1] = (d[:-1] <= flat) & (d[1:] <= flat)
    return idx[~inner[idx]]


def _motion_excess(parts, trajectory) -> dict[str, float]:
    """The motion parts' exact excess per kind (:meth:`MotionConstraint.excess`);
    ``trajectory()`` builds the spline only when there is such a part."""
    from ..nlp.constraints import MotionConstraint

    motion = [c for c in parts if isinstance(c, MotionConstraint)]
    out: dict[str, float] = {}
    if motion:
        traj = trajectory()
        for c in motion:
            for kind, v in c.excess(traj).items():
                out[kind] = max(out.get(kind, -np.inf), v)
    return out


def _limit_values(robot, parts, traj: SplineTrajectory, t: np.ndarray):
    """Every point part's numeric twin at times ``t`` (:meth:`PointConstraint.values`: the
    rows as the NLP normalises them, torque / torque range, ...; finite bounds only):
    columns, their bounds and kinds."""
    from ..nlp.constraints import Point, PointConstraint, Rows

    q, qd, qdd = traj.states(t)
    tau = robot.inverse_dynamics(q, qd, qdd)
    jerk = traj.evaluate(t, 3) if any(c.needs_jerk for c in parts) else None
    point = Point(q, qd, qdd, tau, (tau,), qddd=jerk,
                  dynamics=lambda q_, qd_, qdd_: (robot.inverse_dynamics(q_, qd_, qdd_),))
    rows = Rows.empty()
    for c in parts:
        if isinstance(c, PointConstraint):
            rows.extend(c.values(point))
    cols, lo, hi, kinds = rows
    c = np.column_stack(cols) if cols else np.zeros((t.size, 0))
    return c, np.array(lo, float), np.array(hi, float), kinds


def limit_parts(limits, constraints=()) -> list:
    """The parts a trajectory's limit check iterates: those of ``limits``
    (:func:`strongarm.nlp.constraints.limit_constraints`) and ``constraints``, in the order
    of their rows."""
    from ..nlp.constraints import limit_constraints, ordered

    return ordered([*limit_constraints(limits), *constraints])


def trajectory_times(traj: SplineTrajectory, dense_factor: int = 20,
                     points: int = 100, knot_sides: bool = False) -> np.ndarray:
    """The dense grid of a trajectory without a problem: ``points x dense_factor + 1`` even
    times and every knot time (s); with ``knot_sides``, also times just before and after
    every knot (where the jerk, so the torque rate, jumps)."""
    knots = np.concatenate([traj.knot_times(j) for j in range(traj.dof)])
    if knot_sides:
        from ..nlp.problem import KNOT_SIDE  # the problem's grid takes the same sides

        side = KNOT_SIDE * traj.duration
        knots = np.clip(np.r_[knots, knots - side, knots + side], 0.0, traj.duration)
    return np.unique(np.concatenate([np.linspace(0.0, traj.duration,
                                                 points * dense_factor + 1), knots]))


def check_trajectory_limits(robot, limits, trajectory: SplineTrajectory,
                            tolerances: Tolerances | None = None, rounds: int = 3,
                            samples: int = 33, constraints=()) -> LimitCheck:
    """Every limit of ``limits`` for a spline trajectory, between the samples: on the dense
    grid (:func:`trajectory_times`), then every local maximum within 1e-3 of its limit
    located between its grid neighbours (``rounds`` batched rounds of ``samples`` samples,
    each narrowing the bracket 16x), as :func:`check_limits` does for a problem's rows --
    without a problem: the robot's own inverse dynamics (the planned torques) and the
    spline, nothing compiled for it. The limits' parts and ``constraints`` (more
    :class:`~strongarm.nlp.constraints.Constraint` kinds) are checked by their numeric twins.

    Returns
    -------
    LimitCheck
        Violations in the rows' units (negative: margins).
    """
    tol = tolerances or Tolerances()
    traj = trajectory
    T = traj.duration
    parts = limit_parts(limits, constraints)
    t = trajectory_times(traj, tol.dense_factor,
                         knot_sides=any(c.needs_jerk for c in parts))
    c, lo, hi, kinds = _limit_values(robot, parts, traj, t)
    viol = np.maximum(c - hi, lo - c)
    by_kind: dict[str, float] = {}
    for col, (kind, _j) in enumerate(kinds):
        by_kind[kind] = max(by_kind.get(kind, -np.inf), float(viol[:, col].max()))
    cand_t, cand_col, cand_v = [], [], []
    for col in range(viol.shape[1]):
        v = viol[:, col]
        left = np.concatenate([[-np.inf], v[:-1]])
        right = np.concatenate([v[1:], [-np.inf]])
        idx = np.flatnonzero((v >= left) & (v >= right) & (v > -1e-3))
        if kinds[col][0] in POLYNOMIAL_KINDS:
            idx = _plateau_ends(v, idx)
        cand_t += t[idx].tolist()
        cand_col += [col] * idx.size
        cand_v += v[idx].tolist()
    best_v, best_t = np.array(cand_v, float), np.array(cand_t, float)
    if best_v.size:
        col = np.array(cand_col, int)
        best_v, best_t = _bracket_search(
            lambda tt: _limit_values(robot, parts, traj, np.clip(tt, 0.0, T))[0], t, best_v,
            best_t, col, lo, hi, rounds, samples)
        for k in range(col.size):
            kind = kinds[col[k]][0]
            by_kind[kind] = max(by_kind[kind], float(best_v[k]))
    by_kind.update(_motion_excess(parts, lambda: traj))
    worst = max(by_kind.values()) if by_kind else -np.inf
    scale = limits.torque_range()
    torque_nm = 0.0
    worst_t = 0.0
    if best_v.size:
        tq = [best_v[k] * scale[kinds[cand_col[k]][1]] for k in range(best_v.size)
              if kinds[cand_col[k]][0] == "torque"]
        torque_nm = max(tq) if tq else 0.0
        worst_t = float(best_t[int(np.argmax(best_v))])
    tq_dense = [float(viol[:, col].max()) * scale[kinds[col][1]]
                for col in range(viol.shape[1]) if kinds[col][0] == "torque"]
    torque_nm = max([torque_nm, *tq_dense]) if tq_dense else torque_nm
    bad = np.flatnonzero(best_v > tol.limit_rel) if best_v.size else np.zeros(0, int)
    worst_s = (best_t[bad[np.argsort(-best_v[bad])]] / T).tolist()
    return LimitCheck(float(worst), by_kind, float(torque_nm), worst_s, worst_t, int(t.size))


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


def acceleration_steps(task, limits, trajectory: SplineTrajectory,
                       tolerances: Tolerances | None = None) -> list[str]:
    """Under a jerk or torque-rate limit, an end at rest whose acceleration is not zero: the
    arm at rest before t = 0 (or after T) would see its acceleration, and its torque, jump
    there -- unbounded jerk and torque rate, which the samples inside [0, T] never show.
    Returns the reasons (empty: none).

    Parameters
    ----------
    task : Task
    limits : Limits
    trajectory : SplineTrajectory
    tolerances : Tolerances, optional
        ``boundary`` (rad/s^2) is the tolerance.
    """
    tol = tolerances or Tolerances()
    if not limits.continuous_acceleration:
        return []
    ends = np.array([0.0, trajectory.duration])
    qdd = trajectory.evaluate(ends, 2)
    out = []
    for k, (end, v) in enumerate((("start", task.start_velocity), ("end", task.end_velocity))):
        step = float(np.max(np.abs(qdd[k])))
        if not np.any(v) and step > tol.boundary:
            out.append(f"the acceleration jumps by {step:.3g} rad/s^2 at the {end}, where the "
                       "arm is at rest: a jerk or torque-rate limit cannot hold there (give "
                       f"{end}_acceleration = 0, or plan without those limits)")
    return out


@dataclass
class VerificationReport:
    """Outcome of :func:`verify`; ``passed`` is the only basis for ``success``.

    ``simulation_defect_rate`` ((rad, rad/s) per s) is what passes or fails the
    simulation; ``final_state_error`` and ``max_tracking_error`` (rad, rad/s) are the
    open-loop drift over the whole motion, information only.
    """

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
    simulation_defect_rate: float = float("nan")
    simulation_windows: int = 0
    simulation_window_s: float = float("nan")
    growth_rate_per_s: float | None = None
    inverse_dynamics_error_nm: float | None = None
    open_loop_horizon_s: float = float("nan")
    rule: int = RULE
    clearance: dict | None = None  # strongarm.certify.clearance.ClearanceCheck, with a scene
    geometry: dict | None = None  # strongarm.certify.geometric.GeometricCheck: poses, lines

    def to_dict(self) -> dict:
        """JSON-ready form of the verification report.

        Returns
        -------
        dict
        """
        d = asdict(self)
        d["tolerances"] = asdict(self.tolerances)
        return d


def verify(request, *, trajectory, tolerances: Tolerances | None = None,
           simulate_dynamics: bool = True, open_loop: bool = True,
           constraints=()) -> VerificationReport:
    """Re-check a spline trajectory against a request: its robot (with its payload), task,
    limits and scene (see module docstring).

    Parameters
    ----------
    request : Request
        What the trajectory must do; with a scene, the clearance is certified in it
        (:func:`strongarm.certify.clearance.check_clearance`).
    trajectory : SplineTrajectory or TrajectoryResult
        The trajectory (a result's ``trajectory`` is taken).
    tolerances, simulate_dynamics, open_loop, constraints
        As for :func:`verify_trajectory`.

    Returns
    -------
    VerificationReport
        ``passed`` is the only basis for ``success``.
    """
    return verify_trajectory(request.robot, request.task, request.limits, trajectory,
                             tolerances=tolerances, simulate_dynamics=simulate_dynamics,
                             scene=request.scene, open_loop=open_loop,
                             constraints=constraints)


@single_threaded()  # small dense algebra: one BLAS thread (strongarm._blas)
def verify_trajectory(robot, task, limits, trajectory, *, tolerances: Tolerances | None = None,
                      simulate_dynamics: bool = True, scene=None,
                      open_loop: bool = True, constraints=()) -> VerificationReport:
    """Re-check a spline trajectory against a task and limits (see module docstring);
    :func:`verify` of a request.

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
        (:func:`strongarm.certify.clearance.check_clearance`).
    open_loop : bool
        Also measure the open-loop drift over the whole motion (information only).
    constraints : sequence of Constraint
        More constraint kinds (:class:`strongarm.nlp.constraints.Constraint` parts, as
        given to the problem), checked on the dense grid like the limits.

    Returns
    -------
    VerificationReport
        ``passed`` is the only basis for ``success``.
    """
    traj = getattr(trajectory, "trajectory", trajectory)
    if not isinstance(traj, SplineTrajectory):
        raise TypeError("trajectory must be a SplineTrajectory or a result with one, got "
                        f"{type(trajectory).__name__}")
    if getattr(task, "end_pose", None) is not None and not np.allclose(
            traj.end_position, task.end_position, rtol=0.0, atol=0.0):
        from dataclasses import replace  # a free end posture: the trajectory's is checked

        task = replace(task, end_position=traj.end_position)
    from ..model.limits import Limits

    if not isinstance(limits, Limits):
        raise InputError(f"limits must be a strongarm.Limits, got {type(limits).__name__}")
    for what, n in (("limits", limits.dof), ("trajectory", traj.dof),
                    ("task", len(task.start_position))):
        if n != robot.dof:
            raise InputError(f"{what} has {n} joints, robot {robot.name!r} has {robot.dof}")
    tol = tolerances or Tolerances()
    lc = check_trajectory_limits(robot, limits, traj, tol, constraints=constraints)
    return _report(robot, task, limits, traj, lc, tol, scene, simulate_dynamics, open_loop)


@single_threaded()  # small dense algebra: one BLAS thread (strongarm._blas)
def verify_x(problem, x: np.ndarray, tolerances: Tolerances | None = None,
             simulate_dynamics: bool = True, torque_scale: float = 1.0,
             open_loop: bool = True) -> VerificationReport:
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
    open_loop : bool
        Also measure the open-loop drift over the whole motion (information only).

    Returns
    -------
    VerificationReport
    """
    tol = tolerances or Tolerances()
    traj = problem.trajectory(x)
    task_x = problem.task_at(x)  # a free end posture (a redundant arm's pose): its own
    lc = check_limits(problem, x, tol, torque_scale)
    return _report(problem.robot_at(x), task_x, problem.limits, traj, lc, tol,
                   getattr(problem.options, "scene", None), simulate_dynamics, open_loop,
                   clearance_of=(problem, x))


def _report(robot, task, limits, traj: SplineTrajectory, lc: LimitCheck, tol: Tolerances,
            scene, simulate_dynamics: bool, open_loop: bool = True,
            clearance_of=None) -> VerificationReport:
    """The verification report of a trajectory whose limits were checked (``lc``): boundary
    conditions, clearance (``clearance_of``: the problem and x whose grid it starts from),
    the task's poses and lines, the planned torques against Pinocchio, the simulation."""
    reasons = []
    be = boundary_error(task, traj)
    if not be <= tol.boundary:
        reasons.append(f"boundary conditions off by {be:.3g} (tolerance {tol.boundary:g})")
    reasons += acceleration_steps(task, limits, traj, tol)
    if not lc.max_violation <= tol.limit_rel:
        kind = max(lc.by_kind, key=lc.by_kind.get)
        excess = (f"{1000 * lc.max_violation:.3g} mm (planner's shapes)" if kind == "clearance"
                  else f"{100 * lc.max_violation:.3g}% of the limit")
        reasons.append(f"{kind} limit exceeded by {excess} at t = {lc.worst_time:.6g} s")
    clearance = None
    if scene is not None:  # exact meshes, between samples
        from .clearance import check_clearance

        cc = (check_clearance(clearance_of[0], x=clearance_of[1]) if clearance_of is not None
              else check_clearance(robot, scene, traj))
        clearance = cc.to_dict()
        if not cc.passed:
            reasons.append(cc.reason)
    geometry = None
    if getattr(task, "geometric", False):  # poses, lines, vias: Pinocchio's FK
        from .geometric import check_geometry

        gc = check_geometry(robot, task, traj)
        geometry = gc.to_dict()
        reasons += gc.reasons
    sim = None
    id_err = inverse_dynamics_error(robot, traj)
    if id_err is not None:
        allowed = tol.dynamics_rel * max(1.0, float(np.max(limits.torque_range())))
        if not id_err <= allowed:
            reasons.append(f"planned torques differ from pinocchio.rnea by {id_err:.3g} N*m "
                           f"(tolerance {allowed:.3g})")
    if simulate_dynamics:
        sim = simulate(robot, task, traj, open_loop=open_loop)
        if not sim.success:
            reasons.append(sim.message)
        elif not sim.max_defect_rate <= tol.defect_rate:
            a, b = sim.worst_window
            reasons.append(f"forward simulation leaves the plan by {sim.max_defect_rate:.3g} "
                           f"(rad, rad/s) per s in [{a:.6g}, {b:.6g}] s (tolerance "
                           f"{tol.defect_rate:g})")
    else:
        reasons.append("forward simulation not run")
    extra = {} if sim is None else dict(
        simulation_defect_rate=sim.max_defect_rate, simulation_windows=sim.windows,
        simulation_window_s=sim.longest_window_s, growth_rate_per_s=sim.growth_rate,
        open_loop_horizon_s=sim.open_loop_horizon_s)
    fse = float("nan") if sim is None else sim.final_state_error
    track = float("nan") if sim is None else sim.max_tracking_error
    return VerificationReport(not reasons, be, lc.max_violation, lc.by_kind,
                              lc.max_torque_violation_nm, lc.worst_time, fse, track,
                              lc.n_points, reasons, tol, clearance=clearance,
                              geometry=geometry,
                              inverse_dynamics_error_nm=id_err, **extra)
