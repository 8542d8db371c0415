"""Vendor limit profiles: what an arm's own controller enforces beyond its URDF.

A URDF gives effort, velocity and position limits. A real controller enforces more: the
Franka Emika Panda's (libfranka, ``include/franka/rate_limiting.h`` and the Panda's control
parameters page, frankaemika.github.io/docs/control_parameters.html) aborts a joint
motion whose acceleration, jerk or torque rate exceeds its limits (a "reflex"): a plan
certified against the URDF alone is one the arm may refuse. A profile holds those limits
per joint name, with their source; :meth:`strongarm.model.limits.Limits.from_urdf` applies
the matching one by default (``profile="auto"``) to every kind the caller leaves unset, and
the limits' ``sources`` name it.

Only published numbers are shipped. The FR3 has its own (lower) limits; they are not here.

What the torque rate bounds: strongarm's torque-rate kind bounds the rate of the plan's whole
inverse-dynamics torque, gravity included. libfranka applies ``kMaxTorqueRate`` to the torque
a torque controller commands, which leaves gravity to the robot; neither bound implies the
other. A joint motion generator (the usual way to run a planned trajectory) is held to the
velocity, acceleration and jerk limits, which the plan holds exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LimitProfile:
    """A vendor's limits per joint (SI units), with where they come from.

    Attributes
    ----------
    name : str
        The profile's name (``"libfranka-panda"``).
    source : str
        Where the numbers are published.
    joints : tuple of str
        The joints' names, in the order of the values.
    limits : dict
        ``Limits`` field -> one value per joint (``max_acceleration`` rad/s^2,
        ``max_jerk`` rad/s^3, ``max_torque_rate`` N*m/s, ...).
    """

    name: str
    source: str
    joints: tuple[str, ...]
    limits: dict

    def matches(self, joint_names) -> bool:
        """Whether an arm has joints of this profile (by name; its other joints, a
        gripper's fingers, have no limit of the profile).

        Parameters
        ----------
        joint_names : sequence of str
            The arm's moving joints.
        """
        return any(n in self.joints for n in joint_names)

    def values_for(self, joint_names) -> dict[str, np.ndarray]:
        """The profile's limits for the joints ``joint_names`` (any order; ``inf`` for a
        joint the profile does not know).

        Parameters
        ----------
        joint_names : sequence of str
        """
        out = {}
        for key, values in self.limits.items():
            table = dict(zip(self.joints, values, strict=True))
            out[key] = np.array([table.get(n, np.inf) for n in joint_names], float)
        return out


# libfranka 0.9-0.13, include/franka/rate_limiting.h: kMaxJointAcceleration, kMaxJointJerk,
# kMaxTorqueRate (the same on the Panda's control parameters page). Velocity and position
# limits equal the URDF's (example-robot-data's panda: 2.175 / 2.61 rad/s), so they stay
# the URDF's.
PANDA = LimitProfile(
    name="libfranka-panda",
    source="libfranka rate_limiting.h (Panda): kMaxJointAcceleration, kMaxJointJerk, "
           "kMaxTorqueRate",
    joints=tuple(f"panda_joint{i}" for i in range(1, 8)),
    limits={"max_acceleration": (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
            "max_jerk": (7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0),
            "max_torque_rate": (1000.0,) * 7})

PROFILES = {p.name: p for p in (PANDA,)}
CHOICES = ("auto", "none", *PROFILES)


def profile_for(joint_names, profile: str | None = "auto") -> LimitProfile | None:
    """The profile to apply to an arm with moving joints ``joint_names``.

    Parameters
    ----------
    joint_names : sequence of str
    profile : str or None
        ``"auto"``: the shipped profile whose joints the arm's are, if any; ``"none"``
        (or None): no profile; a profile's name (:data:`PROFILES`): that one, which must
        match the arm's joints.

    Returns
    -------
    LimitProfile or None

    Raises
    ------
    ValueError
        An unknown profile name, or a named profile whose joints the arm does not have.
    """
    if profile is None or profile == "none":
        return None
    if profile == "auto":
        return next((p for p in PROFILES.values() if p.matches(joint_names)), None)
    if profile not in PROFILES:
        raise ValueError(f"limit profile must be one of {list(CHOICES)}, got {profile!r}")
    p = PROFILES[profile]
    if not p.matches(joint_names):
        raise ValueError(f"limit profile {profile!r} is for joints {list(p.joints)}; the arm "
                         f"has {list(joint_names)}")
    return p
