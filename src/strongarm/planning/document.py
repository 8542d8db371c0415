"""The parts of a result document that are not the trajectory itself, written by the library.

A result's JSON (:meth:`strongarm.planning.result.TrajectoryResult.to_dict`, the same for
``result.save(path)`` and ``strongarm solve --out path``) holds, beside the plan and its
certificate:

* the **inputs** the problem came from (:attr:`TrajectoryProblem.inputs`: the spec file, the
  MoveIt files read, what reading them changed) -- :func:`input_fields`;
* the **scene** (its objects, the arm's checked pairs and their geometry) and the certified
  clearance with its closest pair and time -- :func:`scene_fields`, so that ``strongarm view``
  of any saved result shows the obstacles;
* the **robustness** of a plan with a payload: the default tracking check with the payload
  5 % lighter and 5 % heavier (:func:`strongarm.certify.tracking.robustness`), and, where
  the heavier one leaves the path by more than
  :data:`~strongarm.certify.tracking.ROBUSTNESS_LIMIT_RAD`, the payload interval that would
  certify one plan for both -- :func:`robustness_fields`; and whether the check finds the
  plan **fragile** (``fragile``, ``fragile_reason``: the criterion is
  :data:`~strongarm.certify.tracking.FRAGILE_CRITERION`). A fragile plan is still a
  certified one (``success``): fragility is the controller's headroom, not the plan's
  limits.

No flag names here: the command line adds its own words when it prints these fields.
"""

from __future__ import annotations

import time

ROBUSTNESS_UNITS = ("mass_error: fraction of the feed-forward mass; mass_kg, "
                    "feed_forward_mass_kg: kg; max_tracking_error_rad: rad; "
                    "saturated_fraction: fraction of the samples; peak_torque_use: fraction "
                    "of the actuator's limit; bandwidth_hz: Hz; clearance_m (certified), "
                    "clearance_sampled_min_m, clearance_margin_m: m, of the tracked motion; "
                    "clearance_time_s: s")


def input_fields(problem) -> dict:
    """``spec``, ``input_notes`` and ``moveit`` of the problem's inputs (those given); the
    notes end with the end postures the arm cannot hold at rest
    (:func:`strongarm.model.limits.unheld_notes`)."""
    from ..model.limits import unheld_notes

    inputs = getattr(problem, "inputs", None) or {}
    out = {}
    if inputs.get("spec") is not None:
        out["spec"] = str(inputs["spec"])
    notes = [*inputs.get("notes", ()), *unheld_notes(problem.robot, problem.task,
                                                     problem.limits)]
    if notes:
        out["input_notes"] = notes
    if inputs.get("moveit"):
        out["moveit"] = dict(inputs["moveit"])
    return out


def scene_fields(robot, scene, verification: dict | None) -> dict:
    """The scene (its description and the arm's geometry) and the certified clearance of a
    plan whose verification report (as a dict) is ``verification``; {} without a scene."""
    if scene is None:
        return {}
    from ..model.scene.arm import arm_geometry

    cc = (verification or {}).get("clearance") or {}
    return {"scene": scene.to_dict() | {"geometry": arm_geometry(robot, scene).describe()},
            "clearance_m": cc.get("clearance_m"), "clearance_pair": cc.get("pair"),
            "clearance_time_s": cc.get("time_s")}


def robustness_fields(result, skip: str | None = None, heaviest: bool = False) -> dict:
    """``robustness`` (the tracking check's entries, or None), ``robustness_wall_time_s``,
    ``robustness_skipped`` (why not run), ``robustness_hint`` (words), and where the check
    ran, ``fragile`` (bool) and ``fragile_reason`` (words, "" when not) of a plan.

    Parameters
    ----------
    result : TrajectoryResult
        The plan (unverified: skipped).
    skip : str, optional
        Why the check is not run (the caller's words); None: run it.
    heaviest : bool
        The plan carries the heaviest payload found (the interval is then suggested below
        it).
    """
    from ..certify import tracking
    from ..errors import InputError

    if skip is None and (result is None or not result.success):
        skip = "no verified plan"
    rob = None
    t0 = time.perf_counter()
    if skip is None:
        try:
            rob = tracking.robustness(result)
        except (ValueError, InputError, RuntimeError) as err:  # never fails a plan
            skip = f"the tracking check failed: {err}"
        if rob is None and skip is None:
            skip = "the plan carries no payload"
    out: dict = {"robustness": rob, "robustness_wall_time_s": time.perf_counter() - t0}
    if skip:
        out["robustness_skipped"] = skip
    if rob:
        out["fragile"], out["fragile_reason"] = tracking.fragility(rob)
        hint, interval = robustness_hint(rob, tracking.ROBUSTNESS_LIMIT_RAD, heaviest)
        if hint:
            out["robustness_hint"] = hint
        if interval is not None:
            out["robustness_interval_kg"] = list(interval)
    return out


def robustness_hint(rob: list[dict], limit: float, heaviest: bool
                    ) -> tuple[str | None, tuple[float, float] | None]:
    """What the tracking check suggests, in words, and the payload interval (kg) it
    suggests (None where none)."""
    heavy = rob[-1]
    err = heavy["max_tracking_error_rad"]
    if heavy["success"] and err <= limit:
        return None, None
    if heavy["end"] is not None:  # already an interval: its upper end is within the limits
        return (f"the error at the interval's upper end ({heavy['mass_kg']:.4g} kg) exceeds "
                f"{limit:g} rad although the torque limits hold there: the default 5 Hz "
                "feedback is too soft for this plan (strongarm track with other gains tries "
                "others)"), None
    m = heavy["feed_forward_mass_kg"]
    e = heavy["mass_error"]
    beyond = (f"{100 * e:+.3g} % of the payload puts the plan {err:.3g} rad off its path "
              f"(more than {limit:g} rad): it rides its torque limits. ")
    if heaviest:  # nothing heavier is feasible: a range below the heaviest payload
        lo, hi = m * (1 - e) / (1 + e), m
        how = (f"For a part whose mass is uncertain, plan for a range below the heaviest: "
               f"[robot.payload] mass = [{lo:.4g}, {hi:.4g}] in a spec for strongarm solve "
               f"(nominal {m / (1 + e):.4g} kg {100 * e:.3g} % either way), or the widest "
               "range one plan holds around a nominal mass (strongarm payload around it)")
    else:
        lo, hi = m * (1 - e), m * (1 + e)
        how = (f"Plan for a payload interval instead: [robot.payload] mass = [{lo:.4g}, "
               f"{hi:.4g}] in a spec (payload_range in Python) certifies one plan for every "
               "mass between")
    return beyond + how, (float(f"{lo:.4g}"), float(f"{hi:.4g}"))
