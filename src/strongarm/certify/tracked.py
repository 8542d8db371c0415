"""The clearance of a tracked motion: the arm as the tracking check simulated it (a payload
of the wrong mass, feed-forward plus PD, saturated actuators), not as planned, measured
against the plan's scene by the certified clearance check.

The simulated motion is smooth between the plan's knots (where the feed-forward's jerk
jumps; the simulation integrates piece by piece there), so it is given to
:func:`~strongarm.certify.clearance.check_motion_clearance` as a
:class:`~strongarm.certify.motions.StateMotion` sampled on the plan's own clearance grid
(every knot included): its bound between samples holds to second order in the interval,
as for any motion given by its states.
"""

from __future__ import annotations

import numpy as np

from .clearance import ClearanceCheck, check_motion_clearance, default_times
from .motions import StateMotion


def tracked_clearance(plan, tracked) -> ClearanceCheck | None:
    """Clearance of the motion :func:`strongarm.certify.tracking.track` simulated.

    Parameters
    ----------
    plan : Plan
        The plan tracked (:func:`strongarm.files.plans.plan_of`), with its scene.
    tracked : TrackingResult
        Its simulation (``states`` and ``simulated_to``).

    Returns
    -------
    ClearanceCheck or None
        None when the plan has no scene (or the simulation reached no time).
    """
    if plan.scene is None or not tracked.get("simulated_to"):
        return None
    from ..model.scene.arm import arm_geometry

    geo = arm_geometry(plan.robot, plan.scene)
    t = default_times(plan.trajectory)
    t = t[t <= tracked.simulated_to]
    if t.size < 2:
        return None
    return check_motion_clearance(geo, np.asarray(t), StateMotion(tracked.states))


def clearance_entry(check: ClearanceCheck | None) -> dict:
    """The tracking check entry's clearance fields (m, s): ``clearance_m`` (certified lower
    bound over the tracked motion), ``clearance_sampled_min_m`` (the smallest exact
    distance at a sample: below 0, a collision seen), ``clearance_pair`` and
    ``clearance_time_s`` (that sample's), ``clearance_margin_m`` (the scene's); {} without
    a scene."""
    if check is None:
        return {}
    return {"clearance_m": float(check.clearance_m),
            "clearance_sampled_min_m": float(check.sampled_min_m),
            "clearance_pair": list(check.pair),
            "clearance_time_s": float(check.time_s),
            "clearance_margin_m": float(check.margin_m)}
