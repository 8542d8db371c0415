"""The same arm with another payload mass: what the payload question varies.

The inverse dynamics are affine in the payload's inertial parameters, and the payload's
inertia (about its centre of mass) is scaled with its mass, so ``tau(m) = tau(0) + m *
(tau(1) - tau(0))`` exactly: :func:`with_payload_mass` at 0 and 1 kg is all the payload
objective of :class:`~strongarm.nlp.problem.TrajectoryProblem` needs.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .base import RobotModel
from .planar import Payload, PlanarArm, PlanarRR


def _scaled(payload: Payload | None, mass: float) -> Payload:
    """``payload`` at ``mass`` kg, its inertia scaled with the mass (0 from a 0 kg one)."""
    if payload is None:
        return Payload(float(mass))
    ratio = mass / payload.mass if payload.mass > 0 else 0.0
    inertia = np.asarray(payload.inertia, dtype=float) * ratio
    inertia = float(inertia) if inertia.ndim == 0 else tuple(map(tuple, inertia))
    return replace(payload, mass=float(mass), inertia=inertia)


def with_payload_mass(robot: RobotModel, mass: float) -> RobotModel:
    """The same robot carrying a payload of ``mass`` kg.

    Same frame and offset; the payload's own inertia is scaled with its mass (a part of
    the same shape and density), so the dynamics stay affine in the mass.

    Parameters
    ----------
    robot : RobotModel
        A :class:`~strongarm.model.robots.PlanarRR`, :class:`~strongarm.model.robots.PlanarArm` or
        :class:`~strongarm.model.robots.URDFRobot` (with or without a payload).
    mass : float
        Payload mass (kg, finite, >= 0).

    Returns
    -------
    RobotModel
    """
    if not np.isfinite(mass) or mass < 0:
        raise ValueError(f"payload mass must be finite and >= 0 kg, got {mass}")
    if isinstance(robot, PlanarRR):
        m0, length, gravity, inertia = robot._init_args
        return PlanarRR(mass, length, gravity, inertia * mass / m0 if m0 > 0 else 0.0)
    if isinstance(robot, PlanarArm):
        links, payload, gravity, names, name = robot._init_args
        return PlanarArm(links, _scaled(payload, mass), gravity, names, name)
    from .urdf import URDFRobot

    if isinstance(robot, URDFRobot):
        path, joints, fixed, payload, gravity, name = robot._init_args
        return URDFRobot(path, joints, fixed, _scaled(payload, mass), gravity, name)
    raise ValueError(f"robot {robot.name!r} does not support a payload")


def payload_mass(robot: RobotModel) -> float:
    """The payload mass (kg) ``robot`` carries (0 without one).

    Parameters
    ----------
    robot : RobotModel
        The arm.

    Returns
    -------
    float
    """
    if isinstance(robot, PlanarRR):
        return float(robot.payload_mass)
    args = getattr(robot, "_init_args", None)
    for a in args or ():
        if isinstance(a, Payload):
            return float(a.mass)
    return 0.0
