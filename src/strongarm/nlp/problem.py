"""The nonlinear program of paper eq. (4), built symbolically with CasADi.

Decision vector (paper eq. 1): the interior knot positions of every joint, then T::

    x = [z_11 .. z_(n1-1)1, z_12 .. z_(n2-1)2, ..., T]

Constraints, at N sample times ``t_i = T * i / (N - 1)`` (i = 0 .. N-1, paper eq. 3),
at the interior knot times (``knot_points``, default on: the jerk jumps there, so the
torque has a corner whose peak an even grid misses by a first-order amount), and at up
to ``refine_slots`` extra times supplied as *parameters* (so that points can be added
where a solution breaks a limit between samples without rebuilding the solver):

* torque ``tau_lower <= tau_j(t_i) <= tau_upper`` (scaled by the limit magnitude),
* optional torque-speed line, position, velocity and acceleration limits,
* jerk limits per spline piece (jerk is constant on a piece, so these are exact),
* optional start/end accelerations as linear equalities.

Each kind is a part (:mod:`strongarm.nlp.constraints`: its rows, bounds, numeric twin and
name); :meth:`TrajectoryProblem._build` iterates the problem's list of them
(:attr:`TrajectoryProblem.constraints`), and ``ProblemOptions(constraints=...)`` adds more.

Objectives (all exact, CasADi-differentiated; parts in :mod:`strongarm.nlp.objectives`):

* ``"time"``: T (s), the paper's objective;
* ``"energy"``: E = integral over [0, T] of sum_j tau_j(t)^2 dt (N^2 m^2 s), the
  actuators' resistive (copper) loss up to a constant per motor, by the trapezoidal rule
  on the N samples;
* ``"weighted"``: ``time_weight * T + energy_weight * E``;
* ``"effort"``: the *limit scale* s, a decision variable appended to x: every limit kind
  that scales with the actuator (constant torque limits and the torque-speed line's
  stall torque) becomes s times its given value, and s is minimised. s answers "how weak
  may the actuators be for this task within ``max_duration``?"; position, velocity,
  acceleration and jerk limits are kept as given.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import casadi as ca
import numpy as np

from ..model.limits import Limits
from ..model.robots.base import RobotModel
from ..model.spline import spline_basis
from ..model.task import Task
from . import objectives
from .layout import DecisionVector, merge_times
from .objectives import MAX_LIMIT_SCALE, MIN_LIMIT_SCALE  # noqa: F401 - their old home
from .options import ProblemOptions, check_payload_range, default_points

SLOTS = 24  # refinement points (NLP parameters)
SCENE_SLOTS = 60  # for a URDF arm in a scene
KNOT_SIDE = 1e-9  # normalised time: a point just before a knot, on its left piece


def _reachable(robot, task, limits, max_duration: float) -> None:
    """``ValueError`` for what no plan can do, said before any solving: an end posture
    outside the position limits, a move no joint can make within ``max_duration`` at its
    velocity limit (|dq| / max_velocity is a lower bound on T)."""
    names = robot.joint_names
    vias = [(f"via {i + 1} position", v.position) for i, v in enumerate(task.via or ())
            if getattr(v, "position", None) is not None]
    for label, q in (("start_position", task.start_position),
                     ("end_position", task.end_position), *vias):
        q = np.asarray(q, float)
        bad = np.flatnonzero((q < limits.position_lower - 1e-9)
                             | (q > limits.position_upper + 1e-9))
        if bad.size:
            j = int(bad[0])
            raise ValueError(f"task {label}: {names[j]} = {q[j]:.6g} is outside the position "
                             f"limits [{limits.position_lower[j]:.6g}, "
                             f"{limits.position_upper[j]:.6g}] (rad or m)")
    dq = np.abs(np.asarray(task.end_position, float) - np.asarray(task.start_position, float))
    with np.errstate(divide="ignore", invalid="ignore"):
        t_min = np.where(dq > 0, dq / limits.max_velocity, 0.0)
    j = int(np.argmax(t_min))
    if t_min[j] > max_duration:
        raise ValueError(f"{names[j]} moves {dq[j]:.6g} rad (or m) at most "
                         f"{limits.max_velocity[j]:.6g} per s: at least {t_min[j]:.6g} s, "
                         f"beyond max_duration {max_duration:g} s")


class TrajectoryProblem(DecisionVector):
    """Paper eq. (4) for one robot, task and set of limits.

    The decision vector is ``[knots of joint 1, ..., knots of joint M, T]``, followed by
    the limit scale ``s`` for the ``"effort"`` objective, or by the payload mass over
    ``options.payload_scale`` for the ``"payload"`` objective, which maximises the mass
    of the robot's payload (its frame, offset and inertia per kg; :attr:`t_index` is T's
    index).

    Parameters
    ----------
    robot : RobotModel
    task : Task
        With a jerk or torque-rate limit, an end at rest gets zero acceleration unless given
        (:meth:`~strongarm.model.task.Task.from_rest_smoothly`: the certificate refuses an
        acceleration step from rest).
    limits : Limits
    n_splines : int or sequence of int
        Cubic pieces per joint (>= 2 for at least one free knot); one value for all joints
        or one per joint.
    options : ProblemOptions, optional
    """

    def __init__(self, robot: RobotModel, task: Task, limits: Limits,
                 n_splines: int | Sequence[int] = 6, options: ProblemOptions | None = None):
        task.check_robot(robot)
        limits.check_robot(robot)
        if limits.continuous_acceleration:  # from rest without a jump, as a Request makes it
            task = task.from_rest_smoothly()
        self.robot, self.task, self.limits = robot, task, limits
        self.options = options or ProblemOptions()
        _reachable(robot, task, limits, self.options.max_duration)
        # what the problem was read from (spec file, MoveIt files, notes): results write it
        self.inputs: dict = {}
        ns = np.atleast_1d(np.asarray(n_splines))
        if ns.size == 1:
            ns = np.full(robot.dof, ns[0])
        if ns.size != robot.dof:
            raise ValueError(f"n_splines needs 1 or {robot.dof} values, got {ns.size}")
        if np.any(ns != np.round(ns)) or np.any(ns < 1):
            raise ValueError(f"n_splines must be integers >= 1, got {ns.tolist()}")
        self.n_splines = [int(n) for n in ns]
        if task.start_acceleration is not None or task.end_acceleration is not None:
            need = 1 + (task.start_acceleration is not None) + (task.end_acceleration is not None)
            if min(self.n_splines) < need:
                raise ValueError(f"acceleration boundary conditions need n_splines >= {need} "
                                 "(the task's, or zero end accelerations that a jerk or "
                                 "torque-rate limit implies: Task.from_rest_smoothly)")
        if self.options.refine_slots is None:
            from ..model.robots.planar import PlanarArm

            meshes = self.options.scene is not None and not isinstance(robot, PlanarArm)
            self.options = replace(self.options, refine_slots=SCENE_SLOTS if meshes else SLOTS)
        if self.options.breaks is None and (task.retreat is not None
                                            or task.approach is not None):
            from .constraints.geometric import line_breaks  # the lines' pieces

            self.options = replace(self.options, breaks=tuple(
                line_breaks(task, n) for n in self.n_splines))
        self.auto_points = self.options.n_points is None
        if self.auto_points:
            self.options = replace(self.options, n_points=default_points(self.n_splines))
        self.bases = [spline_basis(n, b) for n, b in zip(self.n_splines, self._breaks(),
                                                           strict=True)]
        self.n_knots = [b.n_knots for b in self.bases]
        # a redundant arm's end posture: variables after the knots, held to the end pose
        free_end = self.options.free_end
        if free_end is None:
            free_end = task.end_pose is not None and robot.dof > 6
        if free_end and task.end_pose is None:
            raise ValueError("free_end needs a task with an end_pose")
        self.free_end = bool(free_end)
        self.end_index = sum(self.n_knots)
        self.t_index = self.end_index + (robot.dof if self.free_end else 0)
        self.effort = self.options.objective == "effort"
        self.payload = self.options.objective == "payload"
        # the objective's part: its variables after T, their bounds, f
        self.objective_part = objectives.objective(self.options, robot)
        self.payload_range = self._ends = None
        if self.options.payload_range is not None:
            from ..model.robots.payload import with_payload_mass

            lo, hi = check_payload_range(self.options.payload_range)
            self.payload_range = (lo, hi)
            self.robot = robot = with_payload_mass(robot, 0.5 * (lo + hi))
            self._ends = (with_payload_mass(robot, lo), with_payload_mass(robot, hi))
        self.n_x = self.t_index + 1 + self.objective_part.n_variables
        self.sample_s = merge_times(np.linspace(0.0, 1.0, self.options.n_points),
                                     self.knot_s() if self.options.knot_points else [])
        self._build()

    @classmethod
    def from_request(cls, request, **options) -> TrajectoryProblem:
        """The NLP of a :class:`~strongarm.model.request.Request`: its robot, task, limits,
        splines, points, objective, horizon, weights, scene and payload interval, with
        ``options`` in their place; it carries the request's ``inputs``.

        Parameters
        ----------
        request : Request
        **options
            :class:`ProblemOptions` fields.

        Returns
        -------
        TrajectoryProblem
        """
        fields = {"n_points": request.n_points, "objective": request.objective,
                  "time_weight": request.time_weight, "energy_weight": request.energy_weight,
                  "max_duration": request.horizon, "payload_range": request.payload_range,
                  "scene": request.scene} | options
        problem = cls(request.robot, request.task, request.limits, request.n_splines,
                      ProblemOptions(**fields))
        problem.inputs = dict(request.inputs or {})
        return problem

    def variant(self, n_splines: int | Sequence[int] | None = None, limits: Limits | None = None,
                **options) -> TrajectoryProblem:
        """The same problem with other spline counts, limits or options (``objective=``,
        ``max_duration=``, ...); N follows the spline count if it was not given.

        Parameters
        ----------
        n_splines : int or sequence of int, optional
            Other spline counts.
        limits : Limits, optional
            Other limits.
        **options
            :class:`ProblemOptions` fields to change.
        """
        if self.auto_points and n_splines is not None:
            options.setdefault("n_points", None)
        if n_splines is not None and (self.task.retreat is not None
                                      or self.task.approach is not None):
            options.setdefault("breaks", None)  # the lines' knots for the new count
        out = TrajectoryProblem(self.robot, self.task, limits or self.limits,
                                self.n_splines if n_splines is None else n_splines,
                                replace(self.options, **options))
        out.inputs = dict(self.inputs)
        return out

    def _breaks(self) -> list[tuple[float, ...] | None]:
        """Per joint, the normalised knot times (None: equal-length pieces)."""
        b = self.options.breaks
        if b is None:
            return [None] * len(self.n_splines)
        per_joint = b if len(b) and isinstance(b[0], tuple | list | np.ndarray) else \
            [b] * len(self.n_splines)
        if len(per_joint) != len(self.n_splines):
            raise ValueError(f"breaks: give one tuple of knot times for all joints or one per "
                             f"joint ({len(self.n_splines)}), got {len(per_joint)}")
        return [tuple(float(v) for v in t) for t in per_joint]

    def __reduce__(self):
        # Rebuilt from its definition: CasADi expressions are not sent between processes.
        return (type(self), (self.robot, self.task, self.limits, self.n_splines, self.options))

    @property
    def n_params_per_slot(self) -> int:
        """Entries of a point's rows: the spline rows, the task's boundary values, then
        (for a part that needs it) the jerk rows of the point's piece."""
        m = sum(n + 3 for n in self.n_splines)
        return 3 * m + 4 * self.robot.dof + (m if self.needs_jerk else 0)

    def parameters(self, refine_s: Sequence[float] = (), torque_scale: float = 1.0,
                   shrink: float = 1.0) -> np.ndarray:
        """The NLP parameter vector.

        Parameters
        ----------
        refine_s : sequence of float
            Normalised times (t/T in [0, 1]) of extra constraint points, at most
            ``options.refine_slots``; unused slots repeat s = 0, adding no new constraint.
        torque_scale : float
            Factor (> 0) applied to every torque limit, for continuation.
        shrink : float
            Safety factor in (0, 1] on the torque, torque-speed, velocity and acceleration
            limits (used when refinement points alone do not remove a tiny excess).
        """
        if not torque_scale > 0:
            raise ValueError(f"torque_scale must be > 0, got {torque_scale}")
        if not 0 < shrink <= 1:
            raise ValueError(f"shrink must be in (0, 1], got {shrink}")
        return np.concatenate([[float(torque_scale), float(shrink)],
                               self._slot_parameters(refine_s)])

    def _slot_parameters(self, s: Sequence[float]) -> np.ndarray:
        s = list(np.clip(np.asarray(s, dtype=float).ravel(), 0.0, 1.0))
        r = self.options.refine_slots
        if len(s) > r:
            raise ValueError(f"at most {r} refinement points, got {len(s)}")
        on = np.r_[np.ones(len(s)), np.zeros(r - len(s))]
        s = s + [0.0] * (r - len(s))
        if not s:
            return np.zeros(0)
        # column-major: one column of rows per slot, as reshaped in _build
        return np.concatenate([self._point_rows(np.asarray(s)).ravel(), on])

    # ------------------------------------------------------------------ build
    def _point_rows(self, s: np.ndarray) -> np.ndarray:
        """Rows of the points at normalised times ``s``: (R, 3 sum(n+3) + 4 dof), the
        spline rows of every joint and order, then the task's start and end positions
        and velocities. The boundary values are inputs of the compiled point functions,
        not constants in them, so that every task of a robot, its limits and spline
        counts shares one compiled library."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        jerk = [b.jerk_rows()[b.segment(s)[0]] for b in self.bases] if self.needs_jerk else []
        return np.concatenate([b.rows_012(s) for b in self.bases]
                              + [np.tile(self._boundary(), (s.size, 1))] + jerk, axis=1)

    def _boundary(self) -> np.ndarray:
        """The task's [q0, qT, qd0, qdT] (rad, rad/s): the tail of every point's rows."""
        t = self.task
        return np.concatenate([t.start_position, t.end_position, t.start_velocity,
                               t.end_velocity])

    def _build(self) -> None:
        """The NLP from the problem's parts (:attr:`constraints`, listed by
        :func:`strongarm.nlp.constraints.problem_constraints` in the order of their rows):
        every point part's rows at each fixed point and refinement slot, then every motion
        part's rows, and the objective part's f."""
        from .constraints import problem_constraints

        self.constraints = problem_constraints(self, self.options.constraints)
        # a part's rows that use the jerk (torque rate): every point's rows carry it
        self.needs_jerk = any(c.needs_jerk for c in self.constraints)
        self._build_point()
        self._build_nlp()

    def _build_point(self) -> None:
        """The rows of one sample point as a small SX function of ``(x, rows, torque_scale,
        shrink)``: mapped over all points as MX, the derivatives are then maps of small
        functions (cheap, compact) instead of one huge expanded expression graph."""
        from .constraints import EXTERNAL, PLAIN, Q_ONLY, Point, PointConstraint, Rows
        from .constraints.torque import TorqueLimit

        robot, task, dof = self.robot, self.task, self.robot.dof
        xs = ca.SX.sym("x", self.n_x)
        rs = ca.SX.sym("rows", self.n_params_per_slot)
        ks_in = ks = ca.SX.sym("torque_scale")  # multiplies every torque limit (continuation)
        sh = ca.SX.sym("shrink")  # <= 1: safety factor on torque/velocity/acceleration rows
        m_all = sum(b.n + 3 for b in self.bases)
        vs = self._v_expr(xs, rs[3 * m_all:3 * m_all + 4 * dof])  # the boundary values
        T = xs[self.t_index]
        ks = self.objective_part.torque_scale(ks, xs)  # the effort's limit scale
        q, qd, qdd, i = [], [], [], 0
        for b, v in zip(self.bases, vs, strict=True):
            m = b.n + 3
            q.append(ca.dot(rs[i:i + m], v))
            qd.append(ca.dot(rs[i + m:i + 2 * m], v) / T)
            qdd.append(ca.dot(rs[i + 2 * m:i + 3 * m], v) / T**2)
            i += 3 * m
        qddd, i = None, 3 * m_all + 4 * dof
        if self.needs_jerk:  # the jerk of the point's piece: its rows after the boundary's
            qddd = []
            for b, v in zip(self.bases, vs, strict=True):
                qddd.append(ca.dot(rs[i:i + b.n + 3], v) / T**3)
                i += b.n + 3
            qddd = ca.vertcat(*qddd)
        q, qd, qdd = ca.vertcat(*q), ca.vertcat(*qd), ca.vertcat(*qdd)
        tau = self.objective_part.torque(robot, q, qd, qdd, xs)
        # a payload interval: the torque rows at both end masses (affine in the mass, so
        # they bound every mass between); the midpoint's tau stays for the energy
        torque = next(c for c in self.constraints if isinstance(c, TorqueLimit))

        def dynamics(q_, qd_, qdd_):  # the torques held, at other states (torque rate)
            return torque.torques(q_, qd_, qdd_, self.objective_part.torque(
                robot, q_, qd_, qdd_, xs))

        point = Point(q, qd, qdd, tau, torque.torques(q, qd, qdd, tau), ks, sh, qddd, dynamics)
        parts = [c for c in self.constraints if isinstance(c, PointConstraint)]
        rows = Rows.empty()
        for c in parts:
            if c.stage == PLAIN:
                rows.extend(c.rows(point))
        self.n_plain_rows = len(rows.rows)  # the rows after these depend on x through q only
        self._q_point = ca.Function("q_point", [xs, rs], [q])
        # symbolic kinds become expressions; external ones (exact mesh distances, measured
        # numerically by strongarm.nlp.pointwise) come last and have bounds only
        for c in parts:
            if c.stage == Q_ONLY:
                rows.extend(c.rows(point))
        self.n_symbolic_rows = len(rows.rows)
        external = [c for c in parts if c.stage == EXTERNAL]
        for extra in external:
            lo_, hi_, k_ = extra.bounds(task)
            rows.extend(Rows([], lo_, hi_, k_))
        self.extra_constraints = [c for c in parts if c.stage in (Q_ONLY, EXTERNAL)]
        self.external_constraints = external
        self.point_kinds = rows.kinds
        self.point_lower, self.point_upper = np.array(rows.lower), np.array(rows.upper)
        self._c_point = ca.Function("c_point", [xs, rs, ks_in, sh], [ca.vertcat(*rows.rows)])
        self._grids: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._pointwise = None
        self._slot_centre = np.zeros(len(rows.kinds))
        self.point_function = ca.Function("point", [xs, rs, ks_in, sh],
                                          [ca.vertcat(*rows.rows), tau, q, qd, qdd],
                                          ["x", "rows", "torque_scale", "shrink"],
                                          ["c", "tau", "q", "qd", "qdd"])
        self._point_symbols = (xs, rs, ks_in, sh)

    def _slot_rows(self, x, p, k_torque, shrink):
        """The point rows at the refinement slots (their rows and on/off flags in p), one
        column per slot, stacked."""
        r_, n_sym = self.options.refine_slots, self.n_symbolic_rows
        pr = ca.reshape(p[2:2 + r_ * self.n_params_per_slot], self.n_params_per_slot, r_)
        on = p[2 + r_ * self.n_params_per_slot:].T  # 1 x R: slot in use
        cr = self.point_function.map(r_)(x, pr, k_torque, shrink)[0]
        # An unused slot must not duplicate a constraint (degenerate for the solver):
        # it is replaced by a constant strictly inside the bounds.
        lo_, hi_ = self.point_lower, self.point_upper
        centre = np.where(np.isfinite(lo_) & np.isfinite(hi_), 0.5 * (lo_ + hi_),
                          np.where(np.isfinite(lo_), lo_ + 1.0, hi_ - 1.0))
        centre = np.where(np.isfinite(centre), centre, 0.0)
        self._slot_centre = centre
        # the CasADi graph holds the symbolic rows of each point (n_sym)
        cr = cr * ca.repmat(on, n_sym, 1) + ca.mtimes(ca.DM(centre[:n_sym]), 1 - on)
        return ca.vec(cr)

    def _build_nlp(self) -> None:
        """The NLP over x and p: the point rows at the fixed points and the refinement
        slots, the motion parts' rows, the bounds of x (the objective part's variables
        after T) and the objective."""
        from .constraints import BOUNDARY, MotionConstraint

        opt, lim = self.options, self.limits
        x = ca.MX.sym("x", self.n_x)
        p = ca.MX.sym("p", 2 + opt.refine_slots * (self.n_params_per_slot + 1))
        k_torque, shrink = p[0], p[1]
        base_rows = ca.DM(self._point_rows(self.sample_s).T)  # columns are points
        n_base = self.sample_s.size
        kinds = self.point_kinds
        n_pc = len(kinds)
        cb, taub = self.point_function.map(n_base)(x, base_rows, k_torque, shrink)[:2]
        g = [ca.vec(cb)]
        lbg = [np.tile(self.point_lower, n_base)]
        ubg = [np.tile(self.point_upper, n_base)]
        all_kinds = kinds * n_base
        if opt.refine_slots:
            g.append(self._slot_rows(x, p, k_torque, shrink))
            lbg.append(np.tile(self.point_lower, opt.refine_slots))
            ubg.append(np.tile(self.point_upper, opt.refine_slots))
            all_kinds += kinds * opt.refine_slots
        vx = self._v_expr(x)
        Tx = x[self.t_index]
        self.n_inequalities = None
        for c in self.constraints:  # the motion's rows (jerk, lines, vias), its equalities
            if not isinstance(c, MotionConstraint):
                continue
            if c.stage == BOUNDARY and self.n_inequalities is None:
                self.n_inequalities = len(all_kinds)
            r = c.rows(self, vx, Tx)
            if r.kinds:
                g += r.rows
                lbg.append(np.array(r.lower, dtype=float))
                ubg.append(np.array(r.upper, dtype=float))
                all_kinds += r.kinds
        if self.n_inequalities is None:
            self.n_inequalities = len(all_kinds)
        self.n_point_constraints = n_pc

        # trapezoidal weights on the (not necessarily even) sample times
        ss = self.sample_s
        w = np.zeros(n_base)
        w[1:] += 0.5 * np.diff(ss)
        w[:-1] += 0.5 * np.diff(ss)
        energy = Tx * ca.mtimes(ca.sum1(taub**2), ca.DM(w))
        f = self.objective_part.value(x, Tx, energy)

        self.x_sym, self.p_sym, self.f_sym = x, p, f
        self.g_sym = ca.vertcat(*g)
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self.constraint_kinds = all_kinds
        free = np.full(self.end_index, np.inf)
        if self.free_end:  # the end posture within the joint limits
            free_lo = np.concatenate([-free, lim.position_lower])
            free_hi = np.concatenate([free, lim.position_upper])
        else:
            free_lo, free_hi = -free, free
        obj = self.objective_part
        self.lbx = np.concatenate([free_lo, [opt.min_duration], obj.lower])
        self.ubx = np.concatenate([free_hi, [opt.max_duration], obj.upper])
        self._base_rows = np.asarray(base_rows)
        # the rows after the base and slot points (jerk, lines, boundary accelerations)
        rest_rows = g[1 + bool(opt.refine_slots):]
        rest = ca.vertcat(*rest_rows) if rest_rows else ca.MX(0, 1)
        # what strongarm.nlp.pointwise builds its functions from, on first use
        self._point_symbols = (*self._point_symbols, x, p, rest)
        self._energy = ca.Function("energy", [x, p], [energy])
        self._objective = ca.Function("f", [x, p], [f])
        self.constraint_function = ca.Function("g", [x, p], [self.g_sym])

    # ------------------------------------------------------------------ point by point
    def pointwise(self):
        """The :class:`~strongarm.nlp.pointwise.PointwiseNLP` of this problem (built once,
        compiled unless ``STRONGARM_COMPILE=0``)."""
        if self._pointwise is None:
            from .pointwise import PointwiseNLP

            self._pointwise = PointwiseNLP(self)
        return self._pointwise

    def _v_expr(self, x, boundary=None):
        """Per-joint v = [q0, z.., qT, T qd0, T qdT] as CasADi expressions of x.

        ``boundary``: the task's [q0, qT, qd0, qdT] as symbols (a point's rows' tail,
        see :meth:`_point_rows`); default the task's numbers."""
        T, dof = x[self.t_index], self.robot.dof
        if boundary is None:
            boundary = self._boundary()
        q0, qT = boundary[:dof], boundary[dof:2 * dof]
        qd0, qdT = boundary[2 * dof:3 * dof], boundary[3 * dof:]
        out, i = [], 0
        for j, nk in enumerate(self.n_knots):
            end = x[self.end_index + j] if self.free_end else qT[j]
            out.append(ca.vertcat(q0[j], x[i:i + nk], end, T * qd0[j], T * qdT[j]))
            i += nk
        return out

    def constraint_values(self, x: np.ndarray, s: np.ndarray, torque_scale: float = 1.0,
                          rows: np.ndarray | None = None) -> np.ndarray:
        """Scaled point-constraint values at normalised times ``s``: (K, n_point_constraints).

        ``rows`` (from :meth:`grid`) skips rebuilding the spline rows of a fixed grid.

        Parameters
        ----------
        x : ndarray
            Decision vector: knots of every joint, T (s) and, for the effort objective,
            the limit scale.
        s : ndarray
            Normalised times (t / T).
        torque_scale : float
            Factor on the torque limits.
        rows : ndarray, optional
            The spline rows of ``s`` from :meth:`grid`.
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        r = self._point_rows(s).T if rows is None else rows
        return self.pointwise().values_at(np.asarray(x, float), r, torque_scale)

    def grid(self, factor: int) -> tuple[np.ndarray, np.ndarray]:
        """The dense check grid (``factor`` x denser than N, plus the knots) and its rows
        (one column per time).

        Parameters
        ----------
        factor : int
            How many times denser than the N constraint points.
        """
        if factor not in self._grids:
            n = self.options.n_points
            s = merge_times(np.linspace(0.0, 1.0, factor * (n - 1) + 1), self.knot_s())
            if self.needs_jerk:  # the jerk jumps at a knot: both of its sides
                ks = self.knot_s()
                s = np.union1d(s, np.clip(np.r_[ks - KNOT_SIDE, ks + KNOT_SIDE], 0.0, 1.0))
            self._grids[factor] = (s, np.ascontiguousarray(self._point_rows(s).T))
        return self._grids[factor]

    def nlp(self) -> dict:
        """The CasADi NLP dict ``{x, p, f, g}``.

        Raises
        ------
        ValueError
            When the problem has rows measured outside CasADi (a URDF arm's scene: exact
            mesh distances), which only strongarm's SQP evaluates.
        """
        if self.external_constraints:
            raise ValueError("a URDF arm's scene is measured on its exact meshes, which only "
                             "strongarm's SQP takes (solver 'sqp') with the time, effort or "
                             "payload objective")
        return {"x": self.x_sym, "p": self.p_sym, "f": self.f_sym, "g": self.g_sym}

    def energy(self, x: np.ndarray) -> float:
        """Quadrature energy (N^2 m^2 s) of a decision vector, as used by the objective.

        Parameters
        ----------
        x : ndarray
            Decision vector: knots of every joint, T (s) and, for the effort objective,
            the limit scale.
        """
        return float(self._energy(x, self.parameters()))

    def objective(self, x: np.ndarray) -> float:
        """Objective value of a decision vector (s, N^2 m^2 s, or their weighted sum).

        Parameters
        ----------
        x : ndarray
            Decision vector: knots of every joint, T (s) and, for the effort objective,
            the limit scale.
        """
        return float(self._objective(x, self.parameters()))


