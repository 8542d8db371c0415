"""The options of a trajectory problem (:class:`ProblemOptions`, SI units), validated when made,
and the defaults they fall back on."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import defaults
from . import objectives

OBJECTIVES = tuple(objectives.OBJECTIVES)


@dataclass(frozen=True)
class ProblemOptions:
    """Options of :class:`TrajectoryProblem` (SI units).

    ``n_points`` is N, the evenly spaced constraint points (None: :func:`default_points`,
    the paper's 100 up to 10 splines, 10 per spline beyond); ``knot_points`` adds every
    joint's interior knot times to them (False: the paper's N points only);
    ``refine_slots`` is the number of extra points refinement may add without a rebuild
    (default 24; 60 for a URDF arm in a scene, whose clearance dips between the points
    in clutter need more of them).
    """

    n_points: int | None = None
    objective: str = defaults.OBJECTIVE
    time_weight: float = defaults.TIME_WEIGHT
    energy_weight: float = defaults.ENERGY_WEIGHT
    min_duration: float = 0.01
    max_duration: float = defaults.MAX_DURATION
    refine_slots: int | None = None
    knot_points: bool = True
    breaks: tuple | None = None  # normalised knot times: one tuple for all joints, or one per joint
    payload_scale: float = 1.0  # kg per unit of the payload objective's variable (conditioning)
    max_payload: float = 1e3  # kg, upper bound of the payload objective's mass
    # (lower, upper) kg: torque limits imposed at both masses, so they hold for every mass
    # between (the torques are affine in it); the robot then carries the midpoint
    payload_range: tuple[float, float] | None = None
    scene: object = None  # strongarm.Scene: clearance rows (strongarm.nlp.constraints.clearance)
    # the end posture as variables held to the task's end pose (its null space the
    # optimiser's); None: when the task has an end pose and the arm more than 6 joints
    free_end: bool | None = None
    # more constraint kinds (strongarm.nlp.constraints.Constraint parts): their rows join
    # the problem's in their stage, the dense check and the failure explanation see them
    constraints: tuple = ()

    def __post_init__(self):
        if self.n_points is not None and (int(self.n_points) != self.n_points
                                          or self.n_points < 2):
            raise ValueError(f"n_points must be an integer >= 2, got {self.n_points}")
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if not (0 < self.min_duration < self.max_duration and np.isfinite(self.max_duration)):
            raise ValueError("duration bounds must satisfy 0 < min_duration < max_duration < "
                             f"inf (s), got {self.min_duration}, {self.max_duration}")
        for label in ("time_weight", "energy_weight"):
            v = getattr(self, label)
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"{label} must be finite and >= 0, got {v}")
        if self.objective == "weighted" and self.time_weight == 0 and self.energy_weight == 0:
            raise ValueError("weighted objective needs time_weight or energy_weight > 0")
        for label in ("payload_scale", "max_payload"):
            v = getattr(self, label)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{label} must be finite and > 0 kg, got {v}")
        if self.refine_slots is not None and (int(self.refine_slots) != self.refine_slots
                                              or self.refine_slots < 0):
            raise ValueError(f"refine_slots must be an integer >= 0, got {self.refine_slots}")
        from .constraints.base import Constraint

        if not (isinstance(self.constraints, tuple | list)
                and all(isinstance(c, Constraint) for c in self.constraints)):
            raise ValueError("constraints must be a tuple of strongarm.nlp.constraints."
                             f"Constraint parts, got {self.constraints!r}")
        if self.payload_range is not None:
            check_payload_range(self.payload_range)
            if self.objective == "payload":
                raise ValueError("payload_range fixes the payload; the payload objective "
                                 "varies it: give one or the other")


def check_payload_range(rng) -> tuple[float, float]:
    """``(lower, upper)`` payload masses (kg): finite, 0 <= lower <= upper; ``ValueError``
    naming ``payload_range`` otherwise."""
    try:
        lo, hi = (float(v) for v in rng)
    except (TypeError, ValueError):
        raise ValueError(f"payload_range must be two masses (lower, upper) in kg, got "
                         f"{rng!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo <= hi):
        raise ValueError(f"payload_range must satisfy 0 <= lower <= upper (kg, finite), got "
                         f"{rng!r}")
    return lo, hi


def default_points(n_splines: int | Sequence[int]) -> int:
    """N when none is given: the paper's 100 (§3.3) up to 10 splines, then 10 per spline
    of the joint with the most (so every piece keeps about as many points as at n = 10;
    with 100 points a 40-spline trajectory broke its limits between them by up to 2.6 %,
    with 400 by 0.1-1 %, refined from there)."""
    return max(100, 10 * int(np.max(np.atleast_1d(n_splines))))
