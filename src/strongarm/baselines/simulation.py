"""The direct baselines' checks: a torque history simulated forward (DOP853 with the robot's
reference forward dynamics, arc by arc) and a planar arm's scene clearance along it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .._interrupt import check as check_interrupt
from ..model.robots.base import RobotModel


# ============================================================================ simulation
@dataclass
class Simulation:
    """Verified forward simulation: constant torques on consecutive time segments."""

    boundaries: np.ndarray  # (K + 1,) s
    torques: np.ndarray  # (K, dof)
    solutions: list  # scipy OdeSolution per segment (None for zero-length segments)
    final_state: np.ndarray
    defects: np.ndarray | None = None  # per arc, with restarts: end-state mismatch

    def evaluate(self, t: np.ndarray, fd: Callable) -> tuple[np.ndarray, ...]:
        t = np.atleast_1d(np.asarray(t, float))
        k = self.torques.shape[0]
        idx = np.clip(np.searchsorted(self.boundaries, t, side="right") - 1, 0, k - 1)
        dof = self.torques.shape[1]
        x = np.empty((t.size, 2 * dof))
        for i in np.unique(idx):
            sel = idx == i
            sol = self.solutions[i]
            x[sel] = sol(t[sel]).T if sol is not None else self._start(i)
        tau = self.torques[idx]
        qdd = np.array([fd(x[m, :dof], x[m, dof:], tau[m]) for m in range(t.size)])
        return x[:, :dof], x[:, dof:], qdd.reshape(t.size, dof), tau

    def _start(self, i: int) -> np.ndarray:
        for s in self.solutions[i:]:
            if s is not None:
                return s(s.ts[0])
        return self.final_state


def simulate_torques(robot: RobotModel, x0: np.ndarray, boundaries: np.ndarray,
                     torques: np.ndarray, restarts: np.ndarray | None = None) -> Simulation:
    """DOP853 (rtol = atol = 1e-10) with the reference forward dynamics, arc by arc.

    ``restarts`` (K + 1, 2 dof): start arc i from ``restarts[i]`` instead of where arc
    i - 1 ended (an interval-by-interval check of a multiple-shooting solution);
    ``Simulation.defects`` then holds each arc's end-state distance to ``restarts[i+1]``.
    """
    fd = robot.forward_dynamics_reference()
    n = robot.dof
    x = np.asarray(x0, float).copy()
    sols = []
    defects = []
    for i in range(torques.shape[0]):
        if restarts is not None:
            x = np.asarray(restarts[i], float).copy()
        a, b = float(boundaries[i]), float(boundaries[i + 1])
        if b - a <= 0.0:
            sols.append(None)
            continue
        tau = torques[i]

        def rhs(_t, y, tau=tau):
            return np.concatenate([y[n:], fd(y[:n], y[n:], tau)])

        sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=1e-10, atol=1e-10,
                        dense_output=True)
        check_interrupt()  # the dynamics are C code: an interrupt they swallowed
        if not sol.success:
            raise RuntimeError(f"verification simulation failed on [{a}, {b}] s: "
                               f"{sol.message}")
        x = sol.y[:, -1].copy()
        sols.append(sol.sol)
        if restarts is not None:
            defects.append(float(np.max(np.abs(x - restarts[i + 1]))))
    return Simulation(boundaries=np.asarray(boundaries, float), torques=torques,
                      solutions=sols, final_state=x, defects=np.asarray(defects))


def scene_clearance(robot, scene, task):
    """The clearance rows of a planar arm's scene, for the direct baselines.

    Parameters
    ----------
    robot : RobotModel
    scene : Scene or None
    task : Task
        Its end postures must keep the planner's bound.

    Returns
    -------
    ClearanceConstraint or None
        None without a scene or without a checked pair.

    Raises
    ------
    ValueError
        For a URDF arm's scene (its meshes are not CasADi expressions), or (InputError)
        an end posture closer than the bound.
    """
    if scene is None:
        return None
    from ..model.robots.planar import PlanarArm
    from ..nlp.constraints.clearance import ClearanceConstraint

    if not isinstance(robot, PlanarArm):
        raise ValueError("the direct baselines take a planar arm's scene only: a URDF arm's "
                         "clearance is measured on its meshes, outside CasADi; solve this "
                         "baseline without the scene (and say so)")
    clear = ClearanceConstraint(robot, scene)
    if not clear.n_rows:
        return None
    clear.check_postures(task)
    return clear


def motion_clearance(robot, clear, sim: Simulation, samples: int
                     ) -> tuple[float, str, float]:
    """The clearance of a simulated motion, with the plans' own check.

    :func:`strongarm.certify.clearance.check_motion_clearance` on the arm's geometry in
    its scene (coal's distances), from ``samples`` even times and every torque switch,
    halving intervals until they clear. Between samples the speed is bounded as on a
    spline piece, which for a simulated motion holds to second order in the interval.

    Parameters
    ----------
    robot : RobotModel
    clear : ClearanceConstraint
        The baseline's clearance rows (their arm geometry is checked).
    sim : Simulation
    samples : int
        Even times from 0 to T inclusive, before the halving.

    Returns
    -------
    tuple
        The clearance (m; a lower bound over the motion), the pair closest at a sample
        (``"a / b"``) and its time (s).
    """
    from ..certify.clearance import check_motion_clearance
    from ..certify.motions import StateMotion

    fd = robot.forward_dynamics_reference()
    T = float(sim.boundaries[-1])
    t = np.unique(np.concatenate([np.linspace(0.0, T, int(samples)),
                                  np.clip(sim.boundaries, 0.0, T)]))
    check = check_motion_clearance(clear.geometry, t,
                                   StateMotion(lambda tt: sim.evaluate(tt, fd)))
    return float(check.clearance_m), " / ".join(check.pair), float(check.time_s)
