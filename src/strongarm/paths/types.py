"""What a path question answers: a collision-free joint path (:class:`JointPath`: its
waypoints, how it was found and certified) and a path timed under the limits
(:class:`TimedPath`), and the error when none is found (:class:`PathNotFound`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

SPLINE_STEP = 0.01  # rad, spacing of the spline's checked postures in time_path


class PathNotFound(RuntimeError):
    """No collision-free path was found (in the time, or none certified).

    Attributes
    ----------
    stats : dict
        What was tried: ``time_limit_s``, ``plan_s``, ``states_checked``, ...
    """

    def __init__(self, message: str, stats: dict | None = None):
        super().__init__(message)
        self.stats = dict(stats or {})


@dataclass
class JointPath:
    """A collision-free joint path (a polyline in joint space) and how it was found.

    Attributes
    ----------
    waypoints : ndarray (K, dof)
        The simplified path, from the start to the goal (rad, m); every segment between
        consecutive waypoints is certified clear at ``margin_m``.
    planned : ndarray (L, dof)
        The planner's path before simplification.
    margin_m : float
        Clearance every segment keeps (certified).
    padding_m : float
        Extra clearance asked of the checked postures away from the ends (0 if the
        planner had to do without it).
    resolution_rad : float
        Joint-space distance between the postures checked on a motion.
    seed : int
    planner : str
    phases : dict
        Per phase (``setup``: geometry and the end postures; ``direct``: the straight
        line's certified check; ``plan``; ``simplify``; ``certify``: the certified check
        of the result and any repairs), ``{"s": wall time, "states": postures the
        validity checker was asked about, "exact": exact-mesh evaluations}``.
    total_s : float
        Wall time of the whole call (s).
    repairs : int
        Segments planned again because the certified check failed on them.
    direct : bool
        The straight joint-space line was certified clear (no planner call).
    notes : list of str
    """

    waypoints: np.ndarray
    planned: np.ndarray
    margin_m: float
    padding_m: float
    resolution_rad: float
    seed: int
    planner: str
    phases: dict
    total_s: float
    repairs: int = 0
    direct: bool = False
    notes: list = field(default_factory=list)
    _checker: object = field(default=None, repr=False, compare=False)

    def _phase(self, name: str, what: str):
        return self.phases.get(name, {}).get(what, 0)

    @property
    def plan_s(self) -> float:
        """Wall time of the planner (s)."""
        return float(self._phase("plan", "s"))

    @property
    def simplify_s(self) -> float:
        """Wall time of the simplification (s)."""
        return float(self._phase("simplify", "s"))

    @property
    def certify_s(self) -> float:
        """Wall time of the certified checks (the straight line's, the result's, repairs)."""
        return float(self._phase("direct", "s") + self._phase("certify", "s"))

    @property
    def states_checked(self) -> int:
        """Postures the validity checker was asked about, in all."""
        return int(sum(p["states"] for p in self.phases.values()))

    @property
    def exact_distances(self) -> int:
        """Exact-mesh evaluations (collision tests and certified distances), in all."""
        return int(sum(p["exact"] for p in self.phases.values()))

    @property
    def length(self) -> float:
        """Joint-space length of :attr:`waypoints` (L2, rad)."""
        return path_length(self.waypoints)

    @property
    def planned_length(self) -> float:
        """Joint-space length of :attr:`planned` (L2, rad)."""
        return path_length(self.planned)

    def resample(self, step: float = SPLINE_STEP) -> np.ndarray:
        """Postures along the polyline, at most ``step`` apart (rad), waypoints included.

        Parameters
        ----------
        step : float
            Largest joint-space distance between consecutive postures.
        """
        return densify(self.waypoints, step)

    def summary(self) -> str:
        """One paragraph for the output."""
        if self.direct:
            found = f"the straight joint-space line is clear (checked in {self.certify_s:.2f} s)"
        else:
            found = (f"path found in {self.plan_s:.2f} s ({self.planner}, "
                     f"{self._phase('plan', 'states')} postures checked), shortened from "
                     f"{self.planned_length:.3g} to {self.length:.3g} rad "
                     f"({len(self.planned)} -> {len(self.waypoints)} waypoints) in "
                     f"{self.simplify_s:.2f} s, certified clear in {self.certify_s:.2f} s")
            if self.repairs:
                found += f" after {self.repairs} segment(s) planned again"
        return f"{found}; {self.total_s:.2f} s in all, margin {1000 * self.margin_m:g} mm"

    def to_dict(self) -> dict:
        """JSON-ready form (rad, m, s)."""
        d = {f.name: getattr(self, f.name) for f in fields(self) if not f.name.startswith("_")}
        d["phases"] = {k: dict(v) for k, v in self.phases.items()}
        d["notes"] = list(self.notes)
        d["waypoints"] = self.waypoints.tolist()
        d["planned"] = self.planned.tolist()
        d["length_rad"], d["planned_length_rad"] = self.length, self.planned_length
        d["states_checked"], d["exact_distances"] = self.states_checked, self.exact_distances
        return d


@dataclass
class TimedPath:
    """Samples of a trajectory along a path (a seed for :func:`~strongarm.planning.seeds.
    fit_knots`), at rest at both ends.

    Attributes
    ----------
    t : ndarray (K,)
        Times (s), from 0 to :attr:`duration`.
    q, qd, qdd : ndarray (K, dof)
        Positions, velocities, accelerations.
    duration : float
        T (s).
    max_velocity, max_acceleration : ndarray (dof,)
        The limits the timing respects (rad/s, rad/s^2; defaults where the limits give
        none).
    torque : bool
        Torque limits were imposed too.
    knots : ndarray (M, dof)
        The spline's interpolation points (the path's waypoints and any added to keep it
        near the certified polyline), or the waypoints when the spline would not stay
        clear and the polyline was timed instead, at rest at each of them (a note says
        so).
    clear : bool or None
        The chords between postures of the spline :data:`SPLINE_STEP` rad apart are
        certified clear at the margin (as the path's segments are) and the postures within
        the position limits; None if no scene was known (the limits hold then too, unless
        a note says otherwise).
    time_s : float
        Wall time (s).
    notes : list of str
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    duration: float
    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    torque: bool
    knots: np.ndarray
    clear: bool | None
    time_s: float
    notes: list = field(default_factory=list)

    def samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, q, qd)``, as :func:`~strongarm.planning.seeds.fit_knots` takes them."""
        return self.t, self.q, self.qd

    def summary(self) -> str:
        """One line for the output."""
        what = "velocity, acceleration" + (" and torque" if self.torque else "") + " limits"
        clear = {True: "clear", False: "NOT clear", None: "not checked"}[self.clear]
        return (f"timed along the path by TOP-RA under {what}: T = {self.duration:.3g} s "
                f"({len(self.knots)} spline points, {clear}) in {self.time_s:.2f} s")


# ---------------------------------------------------------------------- helpers
def path_length(Q: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(Q, axis=0), axis=1).sum()) if len(Q) > 1 else 0.0


def densify(Q: np.ndarray, step: float) -> np.ndarray:
    out = [Q[:1]]
    for a, b in zip(Q[:-1], Q[1:], strict=True):
        n = max(1, math.ceil(np.linalg.norm(b - a) / step))
        s = np.arange(1, n + 1)[:, None] / n
        out.append(a + s * (b - a))
    return np.vstack(out)
