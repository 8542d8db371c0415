"""A plan certified for a payload interval: both ends verified, the margins beyond.

With the part's centre of mass and inertia shape fixed, the inverse dynamics are affine
in its mass (:mod:`strongarm.model.robots.payload`), so every torque (and torque-speed)
limit holds for every mass of ``[lower, upper]`` exactly when it holds at both ends.
The NLP imposes the limits at both ends (``ProblemOptions.payload_range``);
:func:`verify_ends` re-checks each end independently -- :func:`strongarm.verify` with the
arm at that mass (dense grid, forward simulation) and its inverse dynamics against
Pinocchio's RNEA -- and :func:`payload_margins` says how far the mass may go beyond the
interval: the torque margin at masses outside it, and the masses at which a limit breaks
on the dense grid (exact there, by the same affinity).
"""

from __future__ import annotations

import numpy as np

from ..model.robots.payload import with_payload_mass
from .verification import Tolerances, VerificationReport, verify_trajectory

RNEA_REL = 1e-9  # inverse dynamics vs Pinocchio's RNEA, relative to the torque limits


def _limits(problem, x):
    lim = problem.limits
    return lim.scaled(problem.limit_scale_of(x)) if problem.effort else lim


def rnea_error(robot, t: np.ndarray, trajectory) -> float:
    """Largest difference (N*m) between ``robot``'s inverse dynamics and Pinocchio's RNEA
    of its own model along ``trajectory`` at times ``t`` (nan without a Pinocchio model).

    Parameters
    ----------
    robot : RobotModel
    t : ndarray
        Times (s).
    trajectory : SplineTrajectory

    Returns
    -------
    float
    """
    make = getattr(robot, "pinocchio_model", None)
    if make is None:
        return float("nan")
    import pinocchio as pin

    model = make()
    data = model.createData()
    q, qd, qdd = trajectory.states(t)
    ref = np.array([pin.rnea(model, data, *row) for row in zip(q, qd, qdd, strict=True)])
    return float(np.max(np.abs(robot.inverse_dynamics(q, qd, qdd) - ref)))


def verify_ends(problem, x: np.ndarray, tolerances: Tolerances | None = None,
                report: VerificationReport | None = None) -> tuple[VerificationReport, dict]:
    """Verify a payload-interval plan at both ends of its interval.

    Parameters
    ----------
    problem : TrajectoryProblem
        With ``payload_range``.
    x : ndarray
        Its decision vector.
    tolerances : Tolerances, optional
    report : VerificationReport, optional
        The plan's own report (at the midpoint); its ``passed`` and ``reasons`` are
        updated with the ends'.

    Returns
    -------
    report : VerificationReport
        ``report`` (or a new one of the lower end) with the ends' failures added.
    ends : dict
        ``lower`` and ``upper``: mass (kg), the report, the RNEA difference (N*m).
    """
    tol = tolerances or Tolerances()
    traj = problem.trajectory(x)
    lim = _limits(problem, x)
    t = np.linspace(0.0, traj.duration, 201)
    ends, reasons = {}, []
    for label, m in zip(("lower", "upper"), problem.payload_range, strict=True):
        robot = with_payload_mass(problem.robot, m)
        rep = verify_trajectory(robot, problem.task, lim, traj, tolerances=tol,
                                constraints=problem.options.constraints)  # the added kinds too
        err = rnea_error(robot, t, traj)
        ok = rep.passed and not err > RNEA_REL * float(np.max(lim.torque_range()))
        ends[label] = {"mass_kg": m, "passed": bool(ok), "rnea_error_nm": err,
                       "verification": rep.to_dict()}
        reasons += [f"at the {label} payload {m:g} kg: {r}" for r in rep.reasons]
        if not err <= RNEA_REL * float(np.max(lim.torque_range())):
            reasons.append(f"at the {label} payload {m:g} kg: inverse dynamics differ from "
                           f"pinocchio.rnea by {err:.3g} N*m")
    if report is None:
        report = rep
    report.reasons = list(report.reasons) + reasons
    report.passed = bool(report.passed and not reasons)
    return report, ends


def payload_margins(problem, x: np.ndarray, tolerances: Tolerances | None = None,
                    masses=None) -> dict:
    """Torque margins of a plan at other payload masses, on the dense check grid.

    Parameters
    ----------
    problem : TrajectoryProblem
    x : ndarray
        Its decision vector.
    tolerances : Tolerances, optional
        For the grid's density.
    masses : sequence of float, optional
        Masses (kg) to report; default both ends and 1/4, 1/2 and 1 interval width (5 %
        of the midpoint for a single mass) beyond each.

    Returns
    -------
    dict
        ``holds_kg``: the masses [low, high] for which every torque limit (the torques, a
        torque-speed line, a torque-rate limit) holds on the grid, within the
        verification's tolerance (affine in the mass: exact there);
        ``at``: ``mass_kg`` and ``torque_margin`` (fraction of the limit; negative: a limit
        broken) for each mass.
    """
    tol = tolerances or Tolerances()
    lim = _limits(problem, x)
    traj = problem.trajectory(x)
    s, _ = problem.grid(tol.dense_factor)
    q, qd, qdd = traj.states(s * traj.duration)
    tau0 = with_payload_mass(problem.robot, 0.0).inverse_dynamics(q, qd, qdd)
    per_kg = with_payload_mass(problem.robot, 1.0).inverse_dynamics(q, qd, qdd) - tau0
    scale = lim.torque_range()
    rows = [(tau0, per_kg, lim.torque_lower, lim.torque_upper, scale)]  # a <= c + m g <= b
    if lim.has_torque_speed:
        fin = np.isfinite(lim.stall_torque)
        st = np.where(fin, lim.stall_torque, np.inf)
        k = np.where(fin, np.where(fin, lim.stall_torque, 0.0)
                     / np.where(fin, lim.no_load_speed, 1.0), 0.0)
        rows.append((tau0 + k * qd, per_kg, -st, st, np.where(fin, st, 1.0)))
    if lim.has_torque_rate:  # the rate is affine in the mass too: d/dt (c + m g)
        from ..nlp.constraints.torque_rate import torque_rate

        qddd = traj.evaluate(s * traj.duration, 3)
        r0, r1 = (torque_rate(lambda *a, m=m: (with_payload_mass(
            problem.robot, m).inverse_dynamics(*a),), q, qd, qdd, qddd)[0] for m in (0.0, 1.0))
        rate = np.where(np.isfinite(lim.max_torque_rate), lim.max_torque_rate, np.inf)
        rows.append((r0, r1 - r0, -rate, rate, np.where(np.isfinite(rate), rate, 1.0)))
    lo_m, hi_m = 0.0, np.inf
    for c, g, a, b, sc in rows:  # within the verification's tolerance, as the ends passed
        a, b = a - tol.limit_rel * sc, b + tol.limit_rel * sc
        with np.errstate(divide="ignore", invalid="ignore"):
            up = np.where(g > 0, (b - c) / g, np.where(g < 0, (a - c) / g, np.inf))
            down = np.where(g > 0, (a - c) / g, np.where(g < 0, (b - c) / g, -np.inf))
        hi_m = min(hi_m, float(np.nanmin(up)))
        lo_m = max(lo_m, float(np.nanmax(down)))

    def margin(m: float) -> float:
        worst = -np.inf
        for c, g, a, b, sc in rows:
            v = c + m * g
            worst = max(worst, float(np.max(np.maximum(v - b, a - v) / sc)))
        return -worst

    lo, hi = problem.payload_range or (problem.payload_of(x),) * 2
    if masses is None:
        w = (hi - lo) or 0.05 * max(hi, 1e-3)
        masses = sorted({m for m in (lo - w, lo - 0.5 * w, lo - 0.25 * w, lo, hi,
                                     hi + 0.25 * w, hi + 0.5 * w, hi + w) if m >= 0})
    return {"interval_kg": [lo, hi], "holds_kg": [lo_m, hi_m],
            "units": {"mass_kg": "kg", "torque_margin": "fraction of the torque limit "
                      "(negative: a limit is broken)"},
            "at": [{"mass_kg": float(m), "torque_margin": margin(float(m))} for m in masses]}
