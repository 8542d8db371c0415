"""Poses, lines and via points checked independently: Pinocchio's forward kinematics on
the planned trajectory, not the NLP's expressions.

* Poses: the frame's placement at t = 0 and t = T against the task's poses
  (``pose_tol``: 1e-6 m and 1e-6 rad).
* Lines, by their definition rather than by the NLP's pieces: a retreat lasts from t = 0
  until the frame has first travelled ``distance`` along the direction (found on a grid
  of :data:`LINE_SAMPLES` times over [0, T] and then by bisection); over that time its
  origin stays within ``tolerance`` of the line and its orientation within
  ``angle_tolerance`` of the pose's. An approach is the same backwards from T. Both are
  certified *between* the samples too: with ``v`` a bound on the frame's speed over a
  sample interval of length h (:meth:`FrameKinematics.speed_bound` of the joint speeds,
  themselves bounded between the samples by the accelerations), a distance or angle that
  is a and b at its ends stays below ``(a + b + v h) / 2`` in between. The retreat must
  end before the approach begins (the swing happens between).
* Via postures: the trajectory passes each within ``pose_tol`` rad (max over joints) at
  some time, found on the grid and refined by a bounded search; a via given as a pose
  is also checked as a pose there.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar

from ..model.frames import FrameKinematics
from ..model.pose import rotation_angle

LINE_SAMPLES = 4001  # samples over [0, T] for finding a line's end, then its own grid
POSE_TOL = 1e-6  # m, rad


@dataclass
class GeometricCheck:
    """Outcome of :func:`check_geometry` (m, rad, s)."""

    passed: bool
    pose_errors: dict[str, tuple[float, float]] = field(default_factory=dict)
    lines: dict[str, dict] = field(default_factory=dict)
    vias: list[dict] = field(default_factory=list)
    reasons: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready form.

        Returns
        -------
        dict
        """
        return asdict(self)


def _progress(kin: FrameKinematics, traj, pose, line, t: np.ndarray, sign: float):
    """Distance travelled along the line (m) at times ``t`` (signed: towards the line's
    far end), the distance off the line (m) and the angle to the pose's orientation."""
    Q = traj.evaluate(t, 0)
    R, p = kin.placements(Q)
    off = p - pose.position
    along = sign * off @ line.direction
    perp = np.linalg.norm(off - np.outer(off @ line.direction, line.direction), axis=1)
    ang = np.array([rotation_angle(pose.rotation, Rk) for Rk in R])
    return along, perp, ang


def _line_end(kin, traj, pose, line, sign: float, forward: bool) -> float | None:
    """The first time (from t = 0 forward, or from T backward) the frame is ``distance``
    along the line; None if never."""
    T = traj.duration
    t = np.linspace(0.0, T, LINE_SAMPLES)
    if not forward:
        t = t[::-1]
    along = _progress(kin, traj, pose, line, t, sign)[0]
    hit = np.flatnonzero(along >= line.distance)
    if not hit.size:
        return None
    k = int(hit[0])
    a, b = float(t[k - 1]), float(t[k])  # along(a) < distance <= along(b)
    for _ in range(60):
        m = 0.5 * (a + b)
        if _progress(kin, traj, pose, line, np.array([m]), sign)[0][0] >= line.distance:
            b = m
        else:
            a = m
    return b


def _certify_line(kin, traj, pose, line, t0: float, t1: float, sign: float) -> dict:
    """Grid values and the between-samples bound of a line's distance and angle over
    [t0, t1] (s)."""
    t = np.linspace(t0, t1, LINE_SAMPLES)
    _, perp, ang = _progress(kin, traj, pose, line, t, sign)
    h = float(t[1] - t[0]) if t.size > 1 else 0.0
    qd = np.abs(traj.evaluate(t, 1))
    qdd = np.abs(traj.evaluate(t, 2))
    # joint speeds between samples: at most the larger end's plus what the larger
    # acceleration adds over half an interval (the acceleration's own change over h is a
    # jerk term, bounded the same way from the piece's constant jerk)
    jerk = np.max([np.max(np.abs(j)) for j in traj.segment_jerk()])
    qd_max = np.maximum(qd[:-1], qd[1:]) + (np.maximum(qdd[:-1], qdd[1:]) + jerk * h) * h / 2
    v_lin, v_ang = kin.speed_bound(qd_max)
    perp_bound = float(np.max((perp[:-1] + perp[1:] + v_lin * h) / 2)) if t.size > 1 \
        else float(perp[0])
    ang_bound = float(np.max((ang[:-1] + ang[1:] + v_ang * h) / 2)) if t.size > 1 \
        else float(ang[0])
    return {"interval_s": [t0, t1], "max_distance_m": float(perp.max()),
            "distance_bound_m": perp_bound, "max_angle_rad": float(ang.max()),
            "angle_bound_rad": ang_bound, "tolerance_m": line.tolerance,
            "angle_tolerance_rad": line.angle_tolerance, "samples": int(t.size)}


def _via_time(traj, q_via: np.ndarray) -> tuple[float, float]:
    """The time (s) the trajectory comes nearest ``q_via`` (max norm) and that error."""
    t = np.linspace(0.0, traj.duration, LINE_SAMPLES)
    err = np.max(np.abs(traj.evaluate(t, 0) - q_via), axis=1)
    k = int(np.argmin(err))
    a, b = float(t[max(k - 1, 0)]), float(t[min(k + 1, t.size - 1)])

    def f(tt):
        return float(np.max(np.abs(traj.evaluate([tt], 0)[0] - q_via)))

    res = minimize_scalar(f, bounds=(a, b), method="bounded", options={"xatol": 1e-12})
    best_t, best = (float(res.x), float(res.fun)) if res.fun < err[k] else (float(t[k]),
                                                                             float(err[k]))
    return best_t, best


def check_geometry(robot, task, trajectory, pose_tol: float = POSE_TOL) -> GeometricCheck:
    """Check a trajectory's poses, lines and via points (see the module notes).

    Parameters
    ----------
    robot : URDFRobot
    task : Task
        With ``start_pose``, ``end_pose``, ``retreat``, ``approach``, ``via``.
    trajectory : SplineTrajectory
    pose_tol : float
        Tolerance of the poses (m and rad) and of the via postures (rad).

    Returns
    -------
    GeometricCheck
    """
    traj = getattr(trajectory, "trajectory", trajectory)
    out = GeometricCheck(True)
    T = traj.duration
    ends = {"start_pose": 0.0, "end_pose": T}
    for label, t in ends.items():
        pose = getattr(task, label)
        if pose is None:
            continue
        kin = FrameKinematics(robot, pose.frame)
        R, p = kin.placement(traj.evaluate([t], 0)[0])
        dp, da = pose.error(R, p)
        out.pose_errors[label] = (dp, da)
        if not (dp <= pose_tol and da <= pose_tol):
            out.reasons.append(f"{label} ({pose.label()}) missed by {dp:.3g} m and {da:.3g} "
                               f"rad (tolerance {pose_tol:g})")
    spans = {}
    for label, line, pose, sign, forward in (("retreat", task.retreat, task.start_pose, 1.0,
                                              True),
                                             ("approach", task.approach, task.end_pose, -1.0,
                                              False)):
        if line is None:
            continue
        kin = FrameKinematics(robot, pose.frame)
        te = _line_end(kin, traj, pose, line, sign, forward)
        if te is None:
            out.reasons.append(f"{label}: the {pose.frame} frame never gets {line.distance:g} "
                               f"m along the line")
            out.lines[label] = {"interval_s": None}
            continue
        t0, t1 = (0.0, te) if forward else (te, T)
        spans[label] = (t0, t1)
        c = _certify_line(kin, traj, pose, line, t0, t1, sign)
        out.lines[label] = c
        if not c["distance_bound_m"] <= line.tolerance:
            out.reasons.append(
                f"{label}: {pose.frame} leaves the line by up to {1000 * c['max_distance_m']:.3g}"
                f" mm on the grid, {1000 * c['distance_bound_m']:.3g} mm certified between "
                f"samples (tolerance {1000 * line.tolerance:g} mm) in [{t0:.4g}, {t1:.4g}] s")
        if not c["angle_bound_rad"] <= line.angle_tolerance:
            out.reasons.append(
                f"{label}: {pose.frame} turns by up to {c['max_angle_rad']:.3g} rad on the "
                f"grid, {c['angle_bound_rad']:.3g} rad certified between samples (tolerance "
                f"{line.angle_tolerance:g} rad)")
    if "retreat" in spans and "approach" in spans and spans["retreat"][1] > spans["approach"][0]:
        out.reasons.append("the retreat ends after the approach begins: no swing between them")
    for i, v in enumerate(task.via):
        t, err = _via_time(traj, v.position)
        entry = {"time_s": t, "posture_error_rad": err}
        if not err <= pose_tol:
            out.reasons.append(f"via {i + 1}: the motion passes its posture only within "
                               f"{err:.3g} rad (tolerance {pose_tol:g})")
        if v.pose is not None:
            kin = FrameKinematics(robot, v.pose.frame)
            R, p = kin.placement(traj.evaluate([t], 0)[0])
            dp, da = v.pose.error(R, p)
            entry["pose_error"] = (dp, da)
            if not (dp <= pose_tol and da <= pose_tol):
                out.reasons.append(f"via {i + 1}: pose {v.pose.label()} missed by {dp:.3g} m "
                                   f"and {da:.3g} rad")
        out.vias.append(entry)
    out.passed = not out.reasons
    return out
