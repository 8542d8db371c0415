"""The parts of the result documents (:mod:`strongarm.files.schema`): the start counts,
the certificate, the scene, the tracking check, the payload interval, the level walk, the
spline ladder and the anytime request's phases. Units: SI (s, rad, N*m, kg, m)."""

from __future__ import annotations

from typing import Annotated, Any

from msgspec import UNSET, Meta, Struct, UnsetType

FLOAT_MAX = 1.7976931348623157e308
# A finite number: the writers store null where there is no value (inf and NaN become
# null), so a non-finite number in one of these fields is a damaged or hand-made file.
Finite = Annotated[float, Meta(ge=-FLOAT_MAX, le=FLOAT_MAX, description="a finite number")]
Object = dict[str, Any]  # a part with its own reader (robot, task, limits: from_dict)


class Part(Struct, kw_only=True):
    """A part of a document (keyword construction, fields in the order written)."""


class FamilyCount(Part):
    tried: int = 0
    feasible: int = 0


class Starts(Part):
    """The starts of a solve: how many were tried, converged, feasible."""

    tried: int = 0
    converged: int = 0
    succeeded: int = 0
    seed: int | None = None
    init: str | None = None
    winner_family: str | None = None
    families: dict[str, FamilyCount] = {}


class Clearance(Part):
    """The certified clearance in a scene (:class:`ClearanceCheck`), m and s."""

    passed: bool = False
    clearance_m: float | None = None
    pair: list[str] | None = None
    time_s: float | None = None
    sampled_min_m: float | None = None
    margin_m: float = 0.0
    samples: int = 0
    extra_samples: int = 0
    pairs: int | None = None
    exact_distances: int | None = None
    self_collision: bool | None = None
    method: str | None = None
    reason: str | None = None
    notes: list[str] = []


class GeometricLine(Part):
    """A tool line certified between samples (m, rad, s)."""

    interval_s: list[float] | None = None
    max_distance_m: float | None = None
    distance_bound_m: float | None = None
    max_angle_rad: float | None = None
    angle_bound_rad: float | None = None
    tolerance_m: float | None = None
    angle_tolerance_rad: float | None = None
    samples: int | None = None


class Via(Part):
    time_s: float | None = None
    posture_error_rad: float | None = None


class Geometry(Part):
    """Poses, lines and via points as forward kinematics found them."""

    passed: bool | None = None
    pose_errors: dict[str, list[float]] = {}
    lines: dict[str, GeometricLine] = {}
    vias: list[Via] = []
    reasons: list[str] = []


class Verification(Part):
    """The certificate (:class:`VerificationReport`): its numbers stay nullable and may be
    non-finite in a fresh result (the file's are checked by the reader as finite)."""

    passed: bool = False
    boundary_error: float | None = None
    max_violation: float | None = None
    violation_by_kind: dict[str, float | None] = {}
    max_torque_violation_nm: float | None = None
    worst_time: float | None = None
    final_state_error: float | None = None
    max_tracking_error: float | None = None
    dense_points: int | None = None
    reasons: list[str] = []
    tolerances: Object | None = None
    simulation_defect_rate: float | None = None
    simulation_windows: int | None = None
    simulation_window_s: float | None = None
    growth_rate_per_s: float | None = None
    inverse_dynamics_error_nm: float | None = None
    open_loop_horizon_s: float | None = None
    rule: int | None = None
    clearance: Clearance | None = None
    geometry: Geometry | None = None


class SceneGeometry(Part):
    """The arm's geometry in a scene: its bodies, the pairs kept apart (m)."""

    bodies: dict[str, str] = {}
    pairs: list[list[str]] = []
    margin_m: float | None = None
    srdf: str | None = None
    notes: list[str] = []
    self_collision: bool | None = None


class SceneDoc(Part):
    """The scene a plan was certified in (:meth:`Scene.to_dict`; the obstacles are
    checked when rebuilt, :func:`strongarm.files.results.scene_of`) and the arm's geometry
    in it (m)."""

    floor_m: float | None = None
    margin_m: float | None = None
    mount: Any = None
    allow: list[list[str]] = []
    obstacles: list[Object] = []
    payload_shape: Object | None = None
    self_collision: bool | None = None
    width_m: float | None = None
    widths_m: dict[str, float] = {}
    geometry: SceneGeometry | None = None


class Tracking(Part):
    """One entry of the tracking check (``robustness``): the plan tracked with its payload
    ``mass_error`` off."""

    mass_error: float = 0.0
    mass_kg: float = 0.0
    feed_forward_mass_kg: float = 0.0
    end: str | None = None
    max_tracking_error_rad: float | None = None
    max_tracking_error_joint: str | None = None
    saturated_fraction: float | None = None
    saturated_joint: str | None | UnsetType = UNSET
    peak_torque_use: float | None = None
    samples: int = 0
    bandwidth_hz: float = 0.0
    success: bool = False
    message: str = ""
    clearance_m: float | None | UnsetType = UNSET
    clearance_sampled_min_m: float | None | UnsetType = UNSET
    clearance_pair: list[str] | UnsetType = UNSET
    clearance_time_s: float | None | UnsetType = UNSET
    clearance_margin_m: float | None | UnsetType = UNSET


class IntervalEnd(Part):
    mass_kg: float = 0.0
    passed: bool = False
    rnea_error_nm: float | None = None
    verification: Verification | None = None


class Margin(Part):
    mass_kg: float = 0.0
    torque_margin: float = 0.0


class PayloadInterval(Part):
    """A plan certified for every payload mass in ``interval_kg``."""

    ends: dict[str, IntervalEnd] = {}
    interval_kg: list[float] = []
    holds_kg: list[float] = []
    units: dict[str, str] = {}
    at: list[Margin] = []


class WalkStep(Part):
    scale: float = 0.0
    feasible: bool = False
    iterations: int = 0
    wall_time_s: float = 0.0
    status: str = ""


class Walk(Part):
    """The level walk from certified limits towards the requested ones."""

    start: float | None = None
    target: float | None = None
    lowest: float | None = None
    reached: bool = False
    stopped: str = ""
    bound: float | None = None
    wall_time_s: float = 0.0
    lowest_x: list[float] | None = None
    steps: list[WalkStep] = []


class LadderStep(Part):
    n_splines: int = 0
    why: str = ""


class Ladder(Part):
    """The spline counts tried after a failure (n -> 2n) and the one certified."""

    tried: list[LadderStep] = []
    certified_n_splines: int | None = None


class PathAttempt(Part):
    index: int = 0
    path: str | None = None
    why: str | None = None
    certified: bool = False
    duration_s: float | None = None
    attempts: list[Any] = []


class Anytime(Part):
    """A request in clutter: the path-timed plans and the NLP, and their phases (s)."""

    time_limit_s: float | None = None
    paths_time_limit_s: float | None = None
    improve: bool | str = False  # "auto": one NLP start (the direct path), in-process
    paths: list[PathAttempt] = []
    path_timed_duration_s: float | None = None
    optimised_duration_s: float | None = None
    phases_s: dict[str, float] = {}
