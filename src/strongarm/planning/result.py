"""The result of planning: :class:`TrajectoryResult`, and how the winner is picked.

:func:`finish` sorts the feasible starts by objective and returns the first that passes
:func:`strongarm.certify.verification.verify` -- success is never the solver's word.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.optimize import OptimizeResult

from ..certify.dynamics import open_loop_drift
from ..certify.tracking import FRAGILE_CRITERION
from ..certify.verification import (
    Tolerances,
    VerificationReport,
    check_limits,
    verify,
    verify_x,
)
from ..files.schema import Starts, TrajectoryDocument, to_builtins
from ..nlp.problem import TrajectoryProblem
from .document import ROBUSTNESS_UNITS, input_fields, robustness_fields, scene_fields
from .start import StartOutcome


def _family_counts(starts: Sequence[StartOutcome]) -> dict:
    out: dict[str, dict[str, int]] = {}
    for o in starts:
        c = out.setdefault(o.family, {"tried": 0, "feasible": 0})
        c["tried"] += 1
        c["feasible"] += int(o.feasible)
    return out


class TrajectoryResult(OptimizeResult):
    """Result of :func:`solve` (a :class:`scipy.optimize.OptimizeResult`).

    Attributes
    ----------
    success : bool
        True only if the returned trajectory passed :func:`strongarm.certify.verification.verify`.
    status : int
        0 verified; 1 no start converged to a feasible point; 2 candidates found but
        none passed verification.
    message : str
    x : ndarray
        Decision vector (knots of every joint, then T).
    nit : int
        NLP iterations of the returned start (all its solves).
    trajectory : SplineTrajectory or None
    duration : float
        T (s).
    verification : VerificationReport or None
    starts : list of StartOutcome
    problem : TrajectoryProblem
    wall_time_s : float
    fun : float
        The objective at ``x`` (T in s, the limit scale, or the energy objective).
    limit_scale : float
        The effort objective's certified limit scale (1 otherwise).
    payload_kg : float
        The payload (kg) the trajectory was certified with (the payload objective's
        answer, or the robot's own payload).
    payload_interval : dict
        Only for a plan certified for a payload interval (``payload_range``): both ends'
        verification, the masses for which the torque limits hold on the dense grid and
        the torque margin at masses beyond the interval
        (:mod:`strongarm.certify.payloadrange`).
    seed_family : str or None
        Which family of starts gave the returned trajectory
        (:data:`strongarm.planning.seeds.FAMILIES`).
    t, q, qd, qdd, tau : ndarray
        :data:`SAMPLES` evenly spaced samples of the trajectory: times (s), positions
        (rad), velocities (rad/s), accelerations (rad/s^2) and the torques that realise
        them (N*m), one row per time (empty without a trajectory). :meth:`sample` gives
        any other number.
    """

    SAMPLES = 201

    def __repr__(self) -> str:
        state = "verified" if self.success else f"not verified (status {self.status})"
        what = (f"T = {self.duration:.6g} s" if self.trajectory is not None else "no trajectory")
        if self.get("problem") is not None and self.problem.effort and self.trajectory:
            what += f", limit scale {self.limit_scale:.6g}"
        if self.get("problem") is not None and self.problem.payload and self.trajectory:
            what += f", payload {self.payload_kg:.6g} kg"
        return (f"<TrajectoryResult {state}: {what}; {len(self.get('starts', []))} starts, "
                f"{self.get('wall_time_s', float('nan')):.2f} s>")

    def _samples(self) -> dict:
        if self.trajectory is None:
            dof = self.problem.robot.dof
            return {k: np.zeros((0, dof)) if k != "t" else np.zeros(0)
                    for k in ("t", "q", "qd", "qdd", "tau")}
        cache = self.__dict__.get("_sampled")
        if cache is None or cache[0] is not self.trajectory:
            cache = (self.trajectory, self.sample(self.SAMPLES))
            self.__dict__["_sampled"] = cache
        return cache[1]

    @property
    def t(self) -> np.ndarray:
        """Sample times (s)."""
        return self._samples()["t"]

    @property
    def q(self) -> np.ndarray:
        """Positions at :attr:`t` (rad), one row per time."""
        return self._samples()["q"]

    @property
    def qd(self) -> np.ndarray:
        """Velocities at :attr:`t` (rad/s)."""
        return self._samples()["qd"]

    @property
    def qdd(self) -> np.ndarray:
        """Accelerations at :attr:`t` (rad/s^2)."""
        return self._samples()["qdd"]

    @property
    def tau(self) -> np.ndarray:
        """Torques at :attr:`t` (N*m), from the robot's inverse dynamics."""
        return self._samples()["tau"]

    def save(self, path: str, samples: int = SAMPLES) -> None:
        """Write the JSON form (:meth:`to_dict`) atomically.

        Parameters
        ----------
        path : str
            Output file (``.json``).
        samples : int
            Number of samples of the trajectory in the file.
        """
        from ..files.atomic import write_json

        write_json(str(path), self.to_dict(samples))

    def sample(self, k: int | None = None, *, rate: float | None = None,
               retime: bool = False) -> dict:
        """``k`` evenly spaced samples from 0 to T inclusive, or the samples at a
        controller's ``rate``: t, q, qd, qdd, tau.

        Parameters
        ----------
        k : int, optional
            Number of samples (>= 2).
        rate : float, optional
            Instead of ``k``: a controller's rate (Hz, at most 10 kHz), t = k / rate and
            a last sample at T (:mod:`strongarm.files.exports`); only for a verified
            result.
        retime : bool
            With ``rate``: stretch T to the next whole period and re-verify.

        Returns
        -------
        dict
            ``t`` (k,) s; ``q``, ``qd``, ``qdd`` (k, dof) rad, rad/s, rad/s^2; ``tau``
            (k, dof) N*m (with ``rate`` for a payload interval: the midpoint's, and
            ``tau_min``, ``tau_max`` the envelope of both ends).
        """
        if rate is not None:
            from ..files.exports import sample

            if k is not None:
                raise ValueError("give the number of samples k or a rate, not both")
            return sample(self, rate, retime, verify).as_dict()
        if k is None or int(k) != k or k < 2:
            raise ValueError(f"samples must be an integer >= 2, got {k}")
        if self.trajectory is None:
            raise ValueError("no trajectory to sample")
        t = np.linspace(0.0, self.trajectory.duration, int(k))
        q, qd, qdd = self.trajectory.states(t)
        tau = self.problem.robot_at(self.x).inverse_dynamics(q, qd, qdd)
        return {"t": t, "q": q, "qd": qd, "qdd": qdd, "tau": tau}

    def export(self, path: str, rate: float, format: str | None = None,
               retime: bool = False, topic: str | None = None):
        """Write the verified plan at a controller's ``rate`` (Hz) as CSV, ROS 2 YAML or
        a rosbag2 (:mod:`strongarm.files.exports`).

        Parameters
        ----------
        path : str
            ``.csv`` / ``.yaml`` file, or a new bag directory (``format="mcap"``).
        rate : float
            Hz, in (0, 10 kHz].
        format : {"csv", "ros2", "mcap"}, optional
            Default: from the suffix of ``path``.
        retime : bool
            Stretch T to the next whole period and re-verify the stretched plan.
        topic : str, optional
            The bag's topic.

        Returns
        -------
        ControllerSamples
            What was written.
        """
        from ..files.exports import TOPIC, export

        return export(self, path, rate, format, retime, verify, topic or TOPIC)

    def skip_robustness(self, reason: str) -> None:
        """Leave the tracking check out of the document.

        Parameters
        ----------
        reason : str
            Why, as the document says it (``robustness_skipped``).
        """
        self["robustness_skip"] = str(reason)
        self.__dict__.pop("_robustness", None)

    def robustness_fields(self) -> dict:
        """The tracking check of the plan with its payload 5 % off either way
        (:func:`strongarm.planning.document.robustness_fields`): run once, on first use
        (the document's ``robustness``)."""
        cached = self.__dict__.get("_robustness")
        if cached is None:
            cached = robustness_fields(self, self.get("robustness_skip"),
                                       bool(self.get("robustness_heaviest")))
            self.__dict__["_robustness"] = cached
        return cached

    def to_dict(self, samples: int = 201) -> dict:
        """JSON-ready result (see README, "JSON result"): the
        :class:`~strongarm.files.schema.TrajectoryDocument` of :meth:`document`.

        Parameters
        ----------
        samples : int
            Number of samples of the trajectory (``t``, ``q``, ...).
        """
        return to_builtins(self.document(samples))

    def document(self, samples: int = 201) -> TrajectoryDocument:
        """The result as its typed document (format ``strongarm.trajectory/1``).

        Parameters
        ----------
        samples : int
            Number of samples of the trajectory (``t``, ``q``, ...).

        Returns
        -------
        TrajectoryDocument
            The parts made elsewhere (the certificate, the start outcomes, the walk, ...)
            are kept as their JSON-ready dicts; :func:`strongarm.files.schema.typed` of
            :meth:`to_dict` types them too.
        """
        pb: TrajectoryProblem = self.problem
        units = {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "tau": "N*m",
                 "duration": "s", "energy": "N^2*m^2*s", "knots": "rad",
                 "final_state_error": "rad, rad/s (open-loop drift, information)",
                 "simulation_defect_rate": "(rad, rad/s) per s of window"}
        d: dict = {
            "units": units, "success": bool(self.success), "status": int(self.status),
            "message": str(self.message),
            "robot": (pb.robot if self.x is None else pb.robot_at(self.x)).describe(),
            "task": (pb.task if self.x is None else pb.task_at(self.x)).to_dict(),
            "limits": pb.limits.to_dict(), "objective": pb.options.objective,
            "n_splines": pb.n_splines, "n_points": pb.options.n_points,
            "solver": self.get("solver", "ipopt"),
            "starts": Starts(tried=len(self.starts),
                             converged=sum(s.converged for s in self.starts),
                             succeeded=sum(s.feasible for s in self.starts),
                             seed=self.get("seed"), init=self.get("init"),
                             winner_family=self.get("seed_family"),
                             families=_family_counts(self.starts)),
            "max_duration_s": pb.options.max_duration,
            "wall_time_s": float(self.wall_time_s),
        }
        if pb.effort:
            d["limit_scale"] = (None if self.trajectory is None
                                else float(pb.limit_scale_of(self.x)))
            units["limit_scale"] = "fraction of the given limits"
        if pb.payload:
            d["payload_kg"] = None if self.trajectory is None else float(pb.payload_of(self.x))
            units["payload_kg"] = "kg"
        if self.trajectory is not None:
            traj = self.trajectory
            d |= {"duration": traj.duration, "energy": float(pb.energy(self.x)),
                  "knots": [k.tolist() for k in traj.knots],
                  "knot_times": [traj.knot_times(j).tolist() for j in range(traj.dof)],
                  "x": np.asarray(self.x).tolist(), "nit": int(self.nit)}
            d |= {k: np.asarray(v).tolist() for k, v in self.sample(samples).items()}
        else:
            d |= {"duration": None, "knots": None, "t": [], "q": [], "qd": [], "qdd": [],
                  "tau": []}
        ver: VerificationReport | None = self.verification
        d["verification"] = None if ver is None else ver.to_dict()
        for key in ("max_violation", "max_torque_violation_nm", "final_state_error",
                    "simulation_defect_rate", "boundary_error"):
            d[key] = None if ver is None else getattr(ver, key)
        d["start_outcomes"] = [s.to_dict() for s in self.starts]
        if pb.payload_range is not None:
            d["payload_range_kg"] = list(pb.payload_range)
        d |= input_fields(pb)
        if pb.options.scene is not None:
            d |= scene_fields(pb.robot, pb.options.scene, d["verification"])
            units["clearance_m"] = "m"
        d |= self.robustness_fields()
        if d.get("robustness"):
            units["robustness"] = ROBUSTNESS_UNITS
            units["fragile"] = FRAGILE_CRITERION
        # what the planner, the bounds and the anytime request added to the result
        d |= {key: self[key] for key in ADDED_FIELDS if key in self}
        return TrajectoryDocument(**d)


# The document's fields that the planner (why, walk, ladder), the bounds (time-optimal and
# effort bound) and the anytime request (plan_kind, anytime) set on the result
ADDED_FIELDS = ("time_optimal_duration", "time_optimal_ratio", "effort_bound",
                "effort_bound_duration", "effort_bound_source", "effort_bound_ratio", "why",
                "payload_interval", "walk", "bounds_note", "plan_kind", "anytime", "ladder")


def _tightest_scale(problem: TrajectoryProblem, x: np.ndarray, report: VerificationReport,
                    tol: Tolerances) -> tuple[np.ndarray, VerificationReport]:
    """Effort objective: the least limit scale at which ``x``'s trajectory (which does not
    depend on it) still passes verification -- the solver's s keeps the refinement's
    safety margin. Returns ``x`` with that scale and its report (or the input's)."""
    margin = max(report.violation_by_kind.get(k, -np.inf) for k in ("torque", "torque_speed"))
    if not np.isfinite(margin) or margin >= 0:
        return x, report
    tight = x.copy()
    tight[-1] = x[-1] * (1.0 + margin + 0.5 * tol.limit_rel)
    again = verify_x(problem, tight, tol)
    return (tight, again) if again.passed else (x, report)


def _heaviest_payload(problem: TrajectoryProblem, x: np.ndarray, report: VerificationReport,
                      tol: Tolerances, steps: int = 8) -> tuple[np.ndarray, VerificationReport]:
    """Payload objective: the heaviest payload with which ``x``'s trajectory still passes
    verification (the solver's mass keeps the refinement's safety margin) -- bisection on
    the mass with the trajectory fixed, the last passing one fully re-verified."""
    margin = max(report.violation_by_kind.get(k, -np.inf) for k in ("torque", "torque_speed"))
    if not np.isfinite(margin) or margin >= 0:
        return x, report
    lo, hi = float(x[-1]), float(x[-1]) * (1.0 + 4.0 * abs(margin)) + 1e-9
    top = problem.options.max_payload / problem.options.payload_scale
    hi = min(hi, top)
    trial = x.copy()
    for _ in range(steps):
        trial[-1] = 0.5 * (lo + hi)
        if check_limits(problem, trial, tol).max_violation <= tol.limit_rel:
            lo = trial[-1]
        else:
            hi = trial[-1]
    if lo <= x[-1]:
        return x, report
    trial[-1] = lo
    again = verify_x(problem, trial, tol)
    return (trial, again) if again.passed else (x, report)


def finish(problem: TrajectoryProblem, outcomes: list[StartOutcome], tol: Tolerances,
           wall: float, simulate: bool = True, shorter_than: float = math.inf,
           **extra) -> TrajectoryResult:
    """Pick the best feasible start and fully verify it (next best if it fails).

    ``simulate=False`` skips the forward simulation: only for results that serve as
    seeds of another problem (whose own result is then fully verified), never for a
    result a user gets. ``shorter_than`` (s): starts whose T is not below it are not
    verified (a plan that short is already in hand)."""
    feasible = sorted((o for o in outcomes if o.feasible and o.duration < shorter_than),
                      key=lambda o: o.objective)
    if feasible:  # a tie (within 1e-9) goes to the earliest start: seeds come first
        best = feasible[0].objective
        tied = [o for o in feasible if o.objective <= best + 1e-9 * max(1.0, abs(best))]
        first = min(tied, key=lambda o: outcomes.index(o))
        feasible.remove(first)
        feasible.insert(0, first)
    res = TrajectoryResult(success=False, status=1, x=None, nit=0, trajectory=None,
                           duration=float("nan"), verification=None, starts=outcomes,
                           seed_family=None, limit_scale=float("nan"), payload_kg=float("nan"),
                           fun=float("nan"),
                           problem=problem, wall_time_s=wall,
                           message=f"no start out of {len(outcomes)} reached a feasible "
                                   "trajectory" + ("" if math.isinf(shorter_than) else
                                                   f" shorter than {shorter_than:.6g} s"),
                           **extra)
    first_report = None
    for o in feasible:
        x = np.asarray(o.x)
        report = verify_x(problem, x, tol, simulate_dynamics=simulate, open_loop=False)
        if not simulate and report.reasons == ["forward simulation not run"]:
            report.passed = True  # a seed: limits and boundary checked, simulated later
        first_report = first_report or (o, report)
        if report.passed and problem.effort:
            x, report = _tightest_scale(problem, x, report, tol)
        if report.passed and problem.payload:
            x, report = _heaviest_payload(problem, x, report, tol)
        if report.passed and simulate and problem.payload_range is not None:
            from ..certify.payloadrange import payload_margins, verify_ends

            report, ends = verify_ends(problem, x, tol, report)
            if report.passed:
                res["payload_interval"] = {"ends": ends} | payload_margins(problem, x, tol)
        if report.passed:
            if simulate:  # the winner's open-loop drift: information for the controller
                (report.final_state_error, report.max_tracking_error,
                 report.open_loop_horizon_s) = open_loop_drift(
                    problem.robot_at(x), problem.task_at(x), problem.trajectory(x))
            best = (f"best limit scale = {problem.limit_scale_of(x):.6g} (T = "
                    f"{problem.duration_of(x):.6g} s)" if problem.effort
                    else f"heaviest payload = {problem.payload_of(x):.6g} kg (T = "
                    f"{problem.duration_of(x):.6g} s)" if problem.payload
                    else f"best T = {problem.duration_of(x):.6g} s")
            res.update(success=True, status=0, x=x, nit=o.iterations,
                       trajectory=problem.trajectory(x), duration=problem.duration_of(x),
                       verification=report, seed_family=o.family,
                       limit_scale=problem.limit_scale_of(x), payload_kg=problem.payload_of(x),
                       fun=problem.objective(x),
                       message=f"verified: {len(feasible)} of {len(outcomes)} starts feasible; "
                               f"{best} (start {o.index})")
            break
    else:
        if first_report is not None:
            o, report = first_report
            x = np.asarray(o.x)
            res.update(status=2, x=x, nit=o.iterations, trajectory=problem.trajectory(x),
                       duration=problem.duration_of(x), verification=report,
                       seed_family=o.family, limit_scale=problem.limit_scale_of(x),
                       payload_kg=problem.payload_of(x), fun=problem.objective(x),
                       message="no candidate passed verification: " + "; ".join(report.reasons))
    res.wall_time_s = wall
    return res
