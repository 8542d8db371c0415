"""The result documents (:mod:`strongarm.files.schema`), one struct per format: the plan,
the payload answer and interval, the two baselines and the tracking simulation."""

from __future__ import annotations

from typing import Literal

import msgspec
from msgspec import UNSET, Struct, UnsetType

from .parts import (
    Anytime,
    Finite,
    Ladder,
    Object,
    Part,
    PayloadInterval,
    SceneDoc,
    Starts,
    Tracking,
    Verification,
    Walk,
)

TRAJECTORY_FORMAT = "strongarm.trajectory/1"
PAYLOAD_FORMAT = "strongarm.questions.payload/1"
INTERVAL_FORMAT = "strongarm.questions.payload_interval/1"
EFFORT_BOUND_FORMAT = "strongarm.effort_bound/1"
TRACKING_FORMAT = "strongarm.tracking/1"


class TrajectoryDocument(Part):
    """``strongarm.trajectory/1``: a plan, its certificate and what it came from (README,
    "JSON result"). Unset fields are absent from the file."""

    format: str = TRAJECTORY_FORMAT
    units: dict[str, str] = {}
    success: bool = False
    status: int | None = None
    message: str = ""
    robot: Object | None = None
    task: Object | None = None
    limits: Object | None = None
    objective: str | None = None
    n_splines: list[int] | None = None
    n_points: int | None = None
    solver: str | None = None
    starts: Starts = msgspec.field(default_factory=Starts)
    max_duration_s: Finite | None = None
    wall_time_s: Finite | None = None
    limit_scale: Finite | None | UnsetType = UNSET
    payload_kg: Finite | None | UnsetType = UNSET
    duration: Finite | None = None
    energy: Finite | None | UnsetType = UNSET
    knots: list[list[Finite]] | None = None
    knot_times: list[list[Finite]] | None | UnsetType = UNSET
    x: list[Finite] | None | UnsetType = UNSET
    nit: int | None | UnsetType = UNSET
    t: list[Finite] = []
    q: list[list[Finite]] = []
    qd: list[list[Finite]] | UnsetType = UNSET
    qdd: list[list[Finite]] | UnsetType = UNSET
    tau: list[list[Finite]] | UnsetType = UNSET
    verification: Verification | None = None
    max_violation: Finite | None = None
    max_torque_violation_nm: Finite | None = None
    final_state_error: Finite | None = None
    simulation_defect_rate: float | None = None
    boundary_error: Finite | None = None
    start_outcomes: list[Object] = []
    payload_range_kg: list[float] | UnsetType = UNSET
    spec: str | UnsetType = UNSET
    input_notes: list[str] | UnsetType = UNSET
    moveit: Object | UnsetType = UNSET
    scene: SceneDoc | UnsetType = UNSET
    clearance_m: float | None | UnsetType = UNSET
    clearance_pair: list[str] | None | UnsetType = UNSET
    clearance_time_s: float | None | UnsetType = UNSET
    robustness: list[Tracking] | None | UnsetType = UNSET
    robustness_wall_time_s: Finite | UnsetType = UNSET
    robustness_skipped: str | UnsetType = UNSET
    robustness_hint: str | UnsetType = UNSET
    robustness_interval_kg: list[float] | UnsetType = UNSET
    fragile: bool | UnsetType = UNSET
    fragile_reason: str | UnsetType = UNSET
    time_optimal_duration: Finite | None | UnsetType = UNSET
    time_optimal_ratio: Finite | None | UnsetType = UNSET
    effort_bound: Finite | None | UnsetType = UNSET
    effort_bound_duration: Finite | None | UnsetType = UNSET
    effort_bound_source: str | UnsetType = UNSET
    effort_bound_ratio: Finite | None | UnsetType = UNSET
    why: str | UnsetType = UNSET
    payload_interval: PayloadInterval | UnsetType = UNSET
    walk: Walk | UnsetType = UNSET
    bounds_note: str | UnsetType = UNSET
    plan_kind: str | None | UnsetType = UNSET
    anytime: Anytime | UnsetType = UNSET
    ladder: Ladder | UnsetType = UNSET


class CurvePoint(Part):
    """One bound on T of the payload trade-off curve (s, kg)."""

    max_duration_s: Finite | None = None
    max_duration_x_time_optimal: Finite | None = None
    max_payload_kg: Finite | None = None
    duration_s: Finite | None = None
    ratio_to_static: float | None = None
    verified: bool = False


class Lifted(Part):
    """A question's plan's scene, clearance and tracking check, lifted to the answer's top
    level (where ``strongarm view`` and the summaries read them)."""

    scene: SceneDoc | UnsetType = UNSET
    clearance_m: float | None | UnsetType = UNSET
    clearance_pair: list[str] | None | UnsetType = UNSET
    clearance_time_s: float | None | UnsetType = UNSET
    robustness: list[Tracking] | None | UnsetType = UNSET
    robustness_wall_time_s: Finite | UnsetType = UNSET
    robustness_skipped: str | UnsetType = UNSET
    robustness_hint: str | UnsetType = UNSET
    robustness_interval_kg: list[float] | UnsetType = UNSET
    fragile: bool | UnsetType = UNSET
    fragile_reason: str | UnsetType = UNSET
    input_notes: list[str] | UnsetType = UNSET
    spec: str | UnsetType = UNSET
    moveit: Object | UnsetType = UNSET


class _PayloadAnswer(Part):

    format: str = PAYLOAD_FORMAT
    units: dict[str, str] = {}
    success: bool = False
    max_payload_kg: Finite | None = None
    static_capacity_kg: Finite | None = None
    ratio: Finite | None = None
    static_capacity_reason: str = ""
    resolution: Finite | None = None
    message: str = ""
    probes: list[Object] = []
    wall_time_s: Finite | None = None
    trajectory: TrajectoryDocument | None = None
    method: str | UnsetType = UNSET
    curve: list[CurvePoint] | UnsetType = UNSET
    curve_time_optimal_duration_s: float | None | UnsetType = UNSET
    curve_time_optimal_note: str | UnsetType = UNSET


def _joined(name: str, doc: str, *parts: type[Struct]) -> type[Struct]:
    """A struct with the fields of ``parts`` in their order (msgspec structs inherit from
    one base only): a question's own fields, then its plan's lifted ones."""
    fields = []
    for part in parts:
        for f in msgspec.structs.fields(part):
            default = (f.default if f.default is not msgspec.NODEFAULT
                       else msgspec.field(default_factory=f.default_factory))
            fields.append((f.name, f.type, default))
    return msgspec.defstruct(name, fields, bases=(Part,), kw_only=True, module=__name__,
                             namespace={"__doc__": doc})


PayloadDocument = _joined(
    "PayloadDocument", """``strongarm.questions.payload/1``: the heaviest certified payload
    (kg), its probes, its plan (``trajectory``) and, with ``--durations``, the trade-off
    ``curve``; then its plan's scene and tracking check (:class:`Lifted`).""",
    _PayloadAnswer, Lifted)


class _PayloadInterval(Part):

    format: str = INTERVAL_FORMAT
    units: dict[str, str] = {}
    success: bool = False
    nominal_kg: Finite | None = None
    half_width_kg: Finite | None = None
    interval_kg: list[Finite] | None = None
    resolution_kg: Finite | None = None
    message: str = ""
    probes: list[Object] = []
    wall_time_s: Finite | None = None
    trajectory: TrajectoryDocument | None = None


PayloadIntervalDocument = _joined(
    "PayloadIntervalDocument", """``strongarm.questions.payload_interval/1``: the widest
    payload interval (kg) one plan is certified for, around ``nominal_kg``; then its plan's
    scene and tracking check (:class:`Lifted`).""", _PayloadInterval, Lifted)


Arc = tuple[Finite, Finite, Literal["upper", "lower", "interior"]]


class Nodes(Part):
    """A direct solution's nodes: ``t`` (s), ``q`` (rad), ``qd`` (rad/s)."""

    t: list[Finite] | UnsetType = UNSET
    q: list[list[Finite]] | UnsetType = UNSET
    qd: list[list[Finite]] | UnsetType = UNSET
    duration: Finite | None = None


class Baseline(Part):
    """A baseline document (:class:`TimeOptimalDocument`, :class:`EffortBoundDocument`):
    the samples of a torque history and its problem. The two declare their fields
    themselves, in the order their writers write them (a struct's inherited fields would
    come first)."""


class TimeOptimalDocument(Baseline, kw_only=True):
    """The time-optimal (Bang-bang) baseline, ``strongarm bangbang --out`` (no ``format``
    field): switching times and arcs per joint, the direct solution it was refined from."""

    success: bool = False
    status: int | None = None
    message: str = ""
    method: str | None = None
    duration: Finite | None = None
    t: list[Finite] = []
    q: list[list[Finite]] = []
    qd: list[list[Finite]] | UnsetType = UNSET
    qdd: list[list[Finite]] | UnsetType = UNSET
    tau: list[list[Finite]] | UnsetType = UNSET
    switch_times: list[Finite | list[Finite]] | None = None  # flat: older stand-ins
    arcs: list[list[Arc]] | None = None
    final_state_error: Finite | None = None
    direct_duration: Finite | None = None
    n_intervals: int | None = None
    mesh_history: list[list[Finite]] = []  # [N, T] pairs
    guesses: list[Object] = []
    direct: Nodes | None = None
    wall_time_s: Finite | None = None
    limits: Object | None = None
    task: Object | None = None
    robot: Object | None = None
    paper_duration: Finite | None = None
    clearance: Object | None = None
    scene_note: str | UnsetType = UNSET  # strongarm bangbang: what of the scene was left out
    units: dict[str, str] = {}
    format: str | UnsetType = UNSET
    # numbers a hand-made document of another kind may carry, checked as finite
    time_optimal_duration: Finite | None | UnsetType = UNSET
    energy: Finite | None | UnsetType = UNSET
    fun: Finite | None | UnsetType = UNSET
    limit_scale: Finite | None | UnsetType = UNSET
    max_duration_s: Finite | None | UnsetType = UNSET
    max_violation: Finite | None | UnsetType = UNSET
    max_torque_violation_nm: Finite | None | UnsetType = UNSET
    boundary_error: Finite | None | UnsetType = UNSET
    knots: list[list[Finite]] | None | UnsetType = UNSET
    knot_times: list[list[Finite]] | None | UnsetType = UNSET
    x: list[Finite] | None | UnsetType = UNSET
    nit: int | None | UnsetType = UNSET


# A distinct local minimum of the effort bound: its scale, T (s) and nodes (no docstring:
# the published schema's Candidate has no description)
class Candidate(Part):
    limit_scale: Finite
    duration: Finite | None = None
    t: list[Finite] | UnsetType = UNSET
    q: list[list[Finite]] | UnsetType = UNSET
    qd: list[list[Finite]] | UnsetType = UNSET


class EffortBoundDocument(Baseline, kw_only=True):
    """``strongarm.effort_bound/1``: the least limit scale any torque history within
    ``max_duration_s`` needs, with its candidates."""

    format: str = EFFORT_BOUND_FORMAT
    success: bool = False
    status: int | None = None
    message: str = ""
    objective: str = "effort"
    limit_scale: Finite | None = None
    duration: Finite | None = None
    max_duration_s: Finite | None = None
    max_defect: Finite | None = None
    open_loop_error: Finite | None = None
    n_intervals: int | None = None
    mesh_history: list[list[Finite]] = []  # [N, s] pairs
    guesses: list[Object] = []
    wall_time_s: Finite | None = None
    clearance: Object | None = None
    scene_note: str | UnsetType = UNSET  # strongarm bangbang: what of the scene was left out
    robot: Object | None = None
    task: Object | None = None
    limits: Object | None = None
    units: dict[str, str] = {}
    t: list[Finite] = []
    q: list[list[Finite]] = []
    qd: list[list[Finite]] | UnsetType = UNSET
    qdd: list[list[Finite]] | UnsetType = UNSET
    tau: list[list[Finite]] | UnsetType = UNSET
    candidates: list[Candidate] | None = None


class TrackingDocument(Part):
    """``strongarm.tracking/1``: a plan simulated under feed-forward + PD control with a
    payload of the wrong mass (rad, N*m, kg, s)."""

    format: str = TRACKING_FORMAT
    units: dict[str, str] = {}
    success: bool = False
    message: str = ""
    max_tracking_error: Finite | None = None
    max_tracking_error_joint: str | None = None
    max_tracking_error_time: Finite | None = None
    peak_torque_use: Finite | None = None
    peak_torque_joint: str | None = None
    saturated_fraction: Finite | None = None
    final_state_error: Finite | None = None
    mass_planned_kg: Finite | None = None
    mass_true_kg: Finite | None = None
    mass_error: Finite | None = None
    gains: str | None = None
    joint_names: list[str] = []
    robot: str | None = None
    task: str | None = None
    kp: list[Finite] = []
    kd: list[Finite] = []
    t: list[Finite] = []
    q: list[list[Finite]] = []
    q_desired: list[list[Finite]] = []
    qd: list[list[Finite]] = []
    qd_desired: list[list[Finite]] = []
    error: list[list[Finite]] = []
    tau_command: list[list[Finite]] = []
    torque_use: list[list[Finite]] = []
    result: str | UnsetType = UNSET  # the plan's file (strongarm track)
