"""The certificate's dynamics checks, independent of the planner's model.

The planned torques integrated forward with Pinocchio's ABA in windows no longer than 1/λ
of the open-loop dynamics' growth rate (:func:`simulate`), the open-loop drift at T
(:func:`open_loop_drift`, information), and the planned torques against
``pinocchio.rnea`` (:func:`inverse_dynamics_error`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .._interrupt import check as check_interrupt
from ..model.spline import SplineTrajectory


def reference_model(robot):
    """The robot's Pinocchio model (payload included), or None for a robot without one."""
    get = getattr(robot, "pinocchio_model", None)
    if get is None:
        return None
    try:
        return get()
    except Exception:  # noqa: BLE001 - a model that cannot be built is "no reference"
        return None


def growth_rate(robot, trajectory: SplineTrajectory, samples: int = 41) -> float | None:
    """The fastest growth rate (1/s) of the open-loop dynamics linearised along the plan.

    The largest real part of the eigenvalues of [[0, I], [d qdd/d q, d qdd/d qd]] (from
    ``pinocchio.computeABADerivatives`` under the planned torques) over ``samples``
    times; 0 for a stable or neutral arm, None without a Pinocchio model.
    """
    model = reference_model(robot)
    if model is None:
        return None
    import pinocchio as pin

    data = model.createData()
    dof = robot.dof
    t = np.linspace(0.0, trajectory.duration, samples)
    q, qd, qdd = trajectory.states(t)
    tau = robot.inverse_dynamics(q, qd, qdd)
    rate = 0.0
    jac = np.zeros((2 * dof, 2 * dof))
    jac[:dof, dof:] = np.eye(dof)
    for k in range(t.size):
        pin.computeABADerivatives(model, data, q[k], qd[k], tau[k])
        jac[dof:, :dof] = data.ddq_dq
        jac[dof:, dof:] = data.ddq_dv
        rate = max(rate, float(np.max(np.linalg.eigvals(jac).real)))
    return rate


def simulation_windows(trajectory: SplineTrajectory, rate: float | None,
                       fallback: int = 100) -> np.ndarray:
    """Window boundaries (s): the knot times, each interval cut into pieces of at most
    1 / ``rate`` (at most T / ``fallback`` without a rate)."""
    T = trajectory.duration
    breaks = np.unique(np.concatenate([[0.0, T]] + [trajectory.knot_times(j)
                                                    for j in range(trajectory.dof)]))
    longest = T / fallback if rate is None else (1.0 / rate if rate > 0 else np.inf)
    out = [breaks[:1]]
    for lo, hi in zip(breaks[:-1], breaks[1:], strict=True):
        pieces = max(1, int(np.ceil((hi - lo) / longest)))
        out.append(np.linspace(lo, hi, pieces + 1)[1:])
    return np.concatenate(out)


@dataclass
class Simulation:
    """Forward simulation under the planned torques, by windows (see the module notes).

    ``max_defect_rate`` is the worst window's end-state defect (rad, rad/s) divided by its
    length (s); ``final_state_error``, ``max_tracking_error`` and ``open_loop_horizon_s``
    are the open-loop drift (:func:`open_loop_drift`; NaN where not run): information,
    not a criterion.
    """

    max_defect_rate: float
    worst_window: tuple[float, float]
    windows: int
    longest_window_s: float
    growth_rate: float | None
    final_state_error: float
    max_tracking_error: float
    open_loop_horizon_s: float
    success: bool
    message: str


def _planned_rhs(robot, trajectory: SplineTrajectory, torque=None):
    """``(t, y) -> dy/dt`` of the reference dynamics under the planned torques (or under
    ``torque(t)``, N*m, where given)."""
    fd = robot.forward_dynamics_reference()
    dof = robot.dof
    if torque is not None:
        return lambda t, y: np.concatenate([y[dof:], fd(y[:dof], y[dof:], torque(t))])
    at = trajectory.state_at()
    from ..model.robots.base import RobotModel
    from ..nlp._casadi import Buffered

    if getattr(type(robot), "inverse_dynamics", None) is RobotModel.inverse_dynamics:
        f = Buffered(robot.inverse_dynamics_function)  # the same function, without copies

        def planned_tau(q, qd, qdd):
            return f(q, qd, qdd)[0].ravel()
    else:
        planned_tau = robot.inverse_dynamics

    def rhs(t, y):
        q, qd, qdd = at(t)
        return np.concatenate([y[dof:], fd(y[:dof], y[dof:], planned_tau(q, qd, qdd))])

    return rhs


def _integrate(rhs, a: float, b: float, y: np.ndarray, rtol: float, atol: float):
    sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=atol)
    check_interrupt()  # one the C dynamics swallowed
    if not sol.success or not np.all(np.isfinite(sol.y)):
        return None, f"integration failed at t = {a:.6g} s: {sol.message}"
    return sol.y[:, -1], "ok"


def simulate(robot, task, trajectory: SplineTrajectory, rtol: float = 1e-10,
             atol: float = 1e-10, open_loop: bool = True, torque=None) -> Simulation:
    """Integrate the reference dynamics under the planned torques, window by window.

    The torques are tau(t) = inverse dynamics of the planned state at t, fed to the
    robot's reference forward dynamics. Each window (:func:`simulation_windows`) starts
    from the planned state; its defect is the distance of its end state from the planned
    one. ``open_loop`` also integrates once from the start state to T (restarting at the
    knots, where the jerk jumps), for the drift.

    Parameters
    ----------
    robot : RobotModel
    task : Task
    trajectory : SplineTrajectory
    rtol, atol : float
        ``solve_ivp`` (DOP853) tolerances.
    open_loop : bool
        Also measure the open-loop drift over the whole motion.
    torque : callable, optional
        ``t -> tau`` (s -> N*m): the torques applied instead of the planned ones (to
        check what another torque history does to the plan).

    Returns
    -------
    Simulation
    """
    rhs = _planned_rhs(robot, trajectory, torque)
    rate = growth_rate(robot, trajectory)
    bounds = simulation_windows(trajectory, rate)
    q_plan, qd_plan = trajectory.evaluate(bounds, 0), trajectory.evaluate(bounds, 1)
    planned = np.hstack([q_plan, qd_plan])
    worst, where, ok, msg = 0.0, (0.0, 0.0), True, "ok"
    for k in range(bounds.size - 1):
        a, b = float(bounds[k]), float(bounds[k + 1])
        y, why = _integrate(rhs, a, b, planned[k], rtol, atol)
        if y is None:
            worst, where, ok, msg = float("inf"), (a, b), False, why
            break
        r = float(np.max(np.abs(y - planned[k + 1]))) / (b - a)
        if r > worst:
            worst, where = r, (a, b)
    final, track, horizon = (open_loop_drift(robot, task, trajectory, rtol, atol, rhs)
                             if open_loop else (float("nan"),) * 3)
    longest = float(np.max(np.diff(bounds)))
    return Simulation(worst, where, int(bounds.size - 1), longest, rate, final, track,
                      horizon, ok, msg)


DRIFT_CAP = 1.0  # (rad, rad/s): the open-loop simulation stops this far from the plan


def open_loop_drift(robot, task, trajectory: SplineTrajectory, rtol: float = 1e-10,
                    atol: float = 1e-10, rhs=None) -> tuple[float, float, float]:
    """The open-loop simulation from the start state under the planned torques.

    How far the arm drifts without feedback -- information for the controller, not a
    test of the plan. Integrates knot interval by knot interval and stops where the
    state leaves the plan by :data:`DRIFT_CAP`.

    Returns
    -------
    final_state_error : float
        Distance from the task's end state at T (rad, rad/s); inf if stopped before.
    max_deviation : float
        Largest distance from the plan at the knots (rad, rad/s), capped.
    horizon_s : float
        Time (s) until which the state stays within :data:`DRIFT_CAP` of the plan (T if
        it always does).
    """
    rhs = rhs or _planned_rhs(robot, trajectory)
    at = trajectory.state_at()
    dof = robot.dof

    def leaves(t, y):
        q, qd, _ = at(t)
        return DRIFT_CAP - max(float(np.max(np.abs(y[:dof] - q))),
                               float(np.max(np.abs(y[dof:] - qd))))

    leaves.terminal = True
    knots = simulation_windows(trajectory, 0.0)  # the knot times alone
    y = np.concatenate([task.start_position, task.start_velocity])
    worst = 0.0
    for a, b in zip(knots[:-1], knots[1:], strict=True):
        sol = solve_ivp(rhs, (float(a), float(b)), y, method="DOP853", rtol=rtol, atol=atol,
                        events=leaves)
        check_interrupt()
        if sol.status != 0 or not np.all(np.isfinite(sol.y)):
            end = float(sol.t[-1]) if sol.t.size else float(a)
            return float("inf"), DRIFT_CAP, end
        y = sol.y[:, -1]
        worst = max(worst, DRIFT_CAP - leaves(float(b), y))
    target = np.concatenate([task.end_position, task.end_velocity])
    return float(np.max(np.abs(y - target))), worst, trajectory.duration


def inverse_dynamics_error(robot, trajectory: SplineTrajectory,
                           samples: int = 201) -> float | None:
    """Largest difference (N*m) between the planned torques (the robot's own inverse
    dynamics, the planner's equations) and ``pinocchio.rnea`` on its model, over
    ``samples`` times; None for a robot without a Pinocchio model."""
    model = reference_model(robot)
    if model is None:
        return None
    import pinocchio as pin

    data = model.createData()
    t = np.linspace(0.0, trajectory.duration, samples)
    q, qd, qdd = trajectory.states(t)
    tau = robot.inverse_dynamics(q, qd, qdd)
    ref = np.array([pin.rnea(model, data, q[k], qd[k], qdd[k]) for k in range(t.size)])
    return float(np.max(np.abs(tau - ref)))
