"""What an arm holds at rest: the static capacity along the straight joint-space path
(:func:`static_capacity`) and at the task's ends (:func:`end_capacity`), the bounds the
payload questions start from."""

from __future__ import annotations

import numpy as np

from ..model.limits import Limits
from ..model.robots.base import RobotModel
from ..model.robots.payload import with_payload_mass
from ..model.task import Task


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


def capacity_ratio(mass: float, cap: float) -> float | None:
    return None if cap == 0 else (mass / cap if np.isfinite(cap) else None)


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


def mass_scale(robot: RobotModel) -> float:
    """A rough arm mass (kg) to start bracketing from."""
    d = robot.describe()
    links = d.get("links")
    if links:
        return float(sum(link["mass"] for link in links))
    return 1.0
