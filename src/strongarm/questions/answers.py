"""The payload questions' answers: the heaviest payload (:class:`PayloadResult`), the widest
interval around a mass (:class:`PayloadIntervalResult`) and payload against time
(:class:`PayloadCurve`), each with its document."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..files.schema import Lifted, PayloadDocument, PayloadIntervalDocument, to_builtins
from ..planning.result import TrajectoryResult


@dataclass
class PayloadResult:
    """Outcome of :func:`max_payload` (SI: kg, s)."""

    max_payload_kg: float
    static_capacity_kg: float
    ratio: float | None
    static_reason: str
    resolution: float
    trajectory: TrajectoryResult | None
    probes: list[dict] = field(default_factory=list)
    wall_time_s: float = 0.0
    message: str = ""

    def __post_init__(self):
        if self.trajectory is not None:  # nothing heavier: its tracking check says so
            self.trajectory["robustness_heaviest"] = True

    def to_dict(self, samples: int = 201) -> dict:
        """JSON-ready form: the answer, its probes and its trajectory.

        Parameters
        ----------
        samples : int
            Number of samples of the trajectory at the answer.
        """
        return to_builtins(PayloadDocument(
            units={"mass": "kg", "duration": "s"},
            success=self.trajectory is not None and bool(self.trajectory.success),
            max_payload_kg=self.max_payload_kg, static_capacity_kg=self.static_capacity_kg,
            ratio=self.ratio, static_capacity_reason=self.static_reason,
            resolution=self.resolution, message=self.message, probes=self.probes,
            wall_time_s=self.wall_time_s,
            trajectory=None if self.trajectory is None else self.trajectory.document(samples),
            **lifted(self.trajectory)))


def lifted(trajectory) -> dict:
    """A question's plan's scene, clearance and tracking check at the answer's top level
    (where ``strongarm view`` and the summaries read them)."""
    if trajectory is None:
        return {"robustness": None, "robustness_skipped": "no verified plan"}
    plan = trajectory.document(2)  # the fields below only (cached tracking check)
    return {k: getattr(plan, k) for k in Lifted.__struct_fields__}


@dataclass
class PayloadIntervalResult:
    """Outcome of :func:`max_payload_interval` (SI: kg, s)."""

    nominal_kg: float
    half_width_kg: float
    interval_kg: tuple[float, float] | None
    resolution: float
    trajectory: TrajectoryResult | None
    probes: list[dict] = field(default_factory=list)
    wall_time_s: float = 0.0
    message: str = ""

    def to_dict(self, samples: int = 201) -> dict:
        """JSON-ready form: the interval, its probes and the plan certified for it.

        Parameters
        ----------
        samples : int
            Number of samples of the trajectory.
        """
        return to_builtins(PayloadIntervalDocument(
            units={"mass": "kg", "duration": "s"},
            success=self.trajectory is not None and bool(self.trajectory.success),
            nominal_kg=self.nominal_kg, half_width_kg=self.half_width_kg,
            interval_kg=None if self.interval_kg is None else list(self.interval_kg),
            resolution_kg=self.resolution * self.nominal_kg, message=self.message,
            probes=self.probes, wall_time_s=self.wall_time_s,
            trajectory=None if self.trajectory is None else self.trajectory.document(samples),
            **lifted(self.trajectory)))


@dataclass
class PayloadCurve:
    """The payload-time trade-off (:func:`payload_curve`): per bound on T, the heaviest
    certified payload (SI: s, kg)."""

    points: list[dict]
    static_capacity_kg: float
    static_reason: str
    time_optimal_duration: float | None
    wall_time_s: float = 0.0
    results: list[PayloadResult] = field(default_factory=list, repr=False)
    time_optimal_note: str = ""  # what the time-optimal T leaves out (a URDF arm's scene)

    def to_list(self) -> list[dict]:
        """The curve as JSON-ready rows (``max_duration_s``, ``max_payload_kg``, ...).

        Returns
        -------
        list of dict
        """
        return [dict(p) for p in self.points]
