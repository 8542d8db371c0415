"""The result formats, declared once as typed schemas (:mod:`msgspec` structs).

Every JSON document strongarm writes has a schema here: the plan
(``strongarm.trajectory/1``, :class:`TrajectoryDocument`), the payload answer
(``strongarm.questions.payload/1``, with its trade-off ``curve``), the payload interval
(``strongarm.questions.payload_interval/1``), the baselines (the time-optimal result, which
has no ``format`` field, and ``strongarm.effort_bound/1``) and the tracking simulation
(``strongarm.tracking/1``). From them come

* the writers: :meth:`TrajectoryResult.to_dict` and the payload results build their
  document as these structs and :func:`to_builtins` makes the JSON-ready dict (a field
  that is not declared cannot be written; :data:`msgspec.UNSET` fields are left out);
* the reader's validation (:func:`typed`, used by
  :func:`strongarm.files.results.check_document`): every field's type, the finite numbers,
  named in the message when wrong;
* the published JSON Schema (:func:`json_schemas`, ``docs/schema/*.json``);
* the typed document the command line's summary prints from (``strongarm.cli.summary``).

The structs accept what the writers wrote before (every field has a default: older files
lack newer fields; fields they do not declare are ignored). What the types cannot say
-- ``t`` from 0 to ``duration``, one joint count across the document, switching times
within the motion -- :func:`strongarm.files.results.check_document` checks after them.
Units: SI (s, rad, N*m, kg, m), as each document's ``units`` says.
"""

from __future__ import annotations

import re
from typing import Annotated, Any, Literal

import msgspec
from msgspec import UNSET, Meta, Struct, UnsetType

from ..errors import InputError

FLOAT_MAX = 1.7976931348623157e308
# A finite number: the writers store null where there is no value (inf and NaN become
# null), so a non-finite number in one of these fields is a damaged or hand-made file.
Finite = Annotated[float, Meta(ge=-FLOAT_MAX, le=FLOAT_MAX, description="a finite number")]
Rows = list[list[float]]  # one row per time (or per joint), numbers checked by the reader
Object = dict[str, Any]  # a part with its own reader (robot, task, limits: from_dict)

TRAJECTORY_FORMAT = "strongarm.trajectory/1"
PAYLOAD_FORMAT = "strongarm.questions.payload/1"
INTERVAL_FORMAT = "strongarm.questions.payload_interval/1"
EFFORT_BOUND_FORMAT = "strongarm.effort_bound/1"
TRACKING_FORMAT = "strongarm.tracking/1"


class Part(Struct, kw_only=True):
    """A part of a document (keyword construction, fields in the order written)."""


# ------------------------------------------------------------------ the plan's parts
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
    distance_bound_m: float | None = None
    angle_bound_rad: float | None = None
    tolerance_m: float | None = None
    angle_tolerance_rad: float | None = None


class Via(Part):
    time_s: float | None = None
    posture_error_rad: float | None = None


class Geometry(Part):
    """Poses, lines and via points as forward kinematics found them."""

    pose_errors: dict[str, list[float]] = {}
    lines: dict[str, GeometricLine] = {}
    vias: list[Via] = []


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
    peak_torque_use: float | None = None
    samples: int = 0
    bandwidth_hz: float = 0.0
    success: bool = False
    message: str = ""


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
    improve: bool = False
    paths: list[PathAttempt] = []
    path_timed_duration_s: float | None = None
    optimised_duration_s: float | None = None
    phases_s: dict[str, float] = {}


# ------------------------------------------------------------------ the documents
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
    """What the two baselines share: the samples of a torque history and its problem."""

    success: bool = False
    status: int | None = None
    message: str = ""
    duration: Finite | None = None
    t: list[Finite] = []
    q: list[list[Finite]] = []
    qd: list[list[Finite]] | UnsetType = UNSET
    qdd: list[list[Finite]] | UnsetType = UNSET
    tau: list[list[Finite]] | UnsetType = UNSET
    n_intervals: int | None = None
    mesh_history: list[list[Finite]] = []  # [N, value] pairs
    guesses: list[Object] = []
    wall_time_s: Finite | None = None
    clearance: Object | None = None
    robot: Object | None = None
    task: Object | None = None
    limits: Object | None = None
    units: dict[str, str] = {}


class TimeOptimalDocument(Baseline, kw_only=True):
    """The time-optimal (Bang-bang) baseline, ``strongarm bangbang --out`` (no ``format``
    field): switching times and arcs per joint, the direct solution it was refined from."""

    format: str | UnsetType = UNSET
    method: str | None = None
    switch_times: list[Finite | list[Finite]] | None = None  # flat: older stand-ins
    arcs: list[list[Arc]] | None = None
    final_state_error: Finite | None = None
    direct_duration: Finite | None = None
    direct: Nodes | None = None
    paper_duration: Finite | None = None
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


class Candidate(Nodes, kw_only=True):
    limit_scale: Finite


class EffortBoundDocument(Baseline, kw_only=True):
    """``strongarm.effort_bound/1``: the least limit scale any torque history within
    ``max_duration_s`` needs, with its candidates."""

    format: str = EFFORT_BOUND_FORMAT
    objective: str = "effort"
    limit_scale: Finite | None = None
    max_duration_s: Finite | None = None
    max_defect: Finite | None = None
    open_loop_error: Finite | None = None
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


SCHEMAS: dict[str | None, type[Struct]] = {
    TRAJECTORY_FORMAT: TrajectoryDocument, PAYLOAD_FORMAT: PayloadDocument,
    INTERVAL_FORMAT: PayloadIntervalDocument, EFFORT_BOUND_FORMAT: EffortBoundDocument,
    TRACKING_FORMAT: TrackingDocument, None: TimeOptimalDocument}
# The published JSON Schema files (docs/schema/NAME.json) and the struct each is made from
SCHEMA_FILES = {"trajectory": TrajectoryDocument, "payload": PayloadDocument,
                "payload_interval": PayloadIntervalDocument,
                "time_optimal": TimeOptimalDocument, "effort_bound": EffortBoundDocument,
                "tracking": TrackingDocument}


def schema_of(data: dict) -> type[Struct]:
    """The struct of a document's ``format`` (the time-optimal baseline's, which has none,
    for any other: hand-made documents are checked as generally as before)."""
    return SCHEMAS.get(data.get("format"), TimeOptimalDocument)


def _numpy(obj):
    """Encode numpy scalars and arrays (the writers' numbers) as their Python values."""
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise NotImplementedError(f"cannot write {type(obj).__name__} in a result document")


def to_builtins(doc: Struct) -> dict:
    """The JSON-ready dict of a document (unset fields left out; numpy values as Python
    numbers and lists; an infinity stays one: the file writer turns it into null).

    Parameters
    ----------
    doc : Struct
        One of the documents above.

    Returns
    -------
    dict
    """
    return msgspec.to_builtins(doc, enc_hook=_numpy)


_LOCATION = re.compile(r"^(.*?) - at `\$(.*)`$")


def _field(path: str) -> str:
    """``.switch_times[0][1]`` -> ``switch_times``; ``.candidates[0].limit_scale`` ->
    ``candidates[0].limit_scale``: the field named as the hand-written checks named it."""
    path = re.sub(r"(\[\d+\])+$", "", path.lstrip("."))
    return path or "(the document)"


def _words(what: str, value) -> str:
    """msgspec's ``Expected `float | null`, got `str``` in the reader's words."""
    m = re.match(r"Expected `(.*?)`(?:, got `(.*)`| (>=|<=) .*)?$", what)
    if m is None:
        return what[:1].lower() + what[1:]
    expected, got = m.group(1), m.group(2)
    null = " or null" if "null" in expected else ""
    if m.group(3) or expected.startswith(("float", "int")):
        kind = "an integer" if expected.startswith("int") else "a finite number"
        return f"must be {kind}{null}, got {got if got else repr(value)}"
    kinds = {"bool": "true or false", "str": "a string", "array": "a list",
             "object": "an object"}
    said = " or ".join(kinds.get(k.strip(), f"{k.strip()}") for k in expected.split("|")
                       if k.strip() != "null")
    return f"must be {said}{null}, got {got}"


def _value_at(data, path: str):
    """The value at a msgspec error path (for the message), or None."""
    for key, index in re.findall(r"\.([^.\[]+)|\[(\d+)\]", path):
        try:
            data = data[key] if key else data[int(index)]
        except (KeyError, IndexError, TypeError):
            return None
    return data


def typed(data: dict, where: str = "result", schema: type[Struct] | None = None) -> Struct:
    """``data`` validated against its format's schema, as the typed document.

    Parameters
    ----------
    data : dict
        A result document (its ``format`` chooses the schema, :func:`schema_of`).
    where : str
        Names it in error messages.
    schema : type, optional
        The struct to read it as (default: by its format).

    Returns
    -------
    Struct
        A :class:`TrajectoryDocument`, :class:`PayloadDocument`, ...

    Raises
    ------
    InputError
        Naming the first field of the wrong type, or a number that must be finite and is
        not (``field 'duration' must be a finite number or null, got nan``).
    """
    try:
        return msgspec.convert(data, schema or schema_of(data))
    except msgspec.ValidationError as err:
        m = _LOCATION.match(str(err))
        if m is None:
            raise InputError(f"{where}: {err}") from None
        what, path = m.groups()
        raise InputError(f"{where}: field {_field(path)!r} "
                         f"{_words(what, _value_at(data, path))}") from None


def given(value):
    """``value``, or None where the document leaves the field out (``UNSET``)."""
    return None if value is UNSET else value


def json_schemas() -> dict[str, dict]:
    """The JSON Schema of every format, by file name (``docs/schema/NAME.json``).

    Returns
    -------
    dict
        ``{"trajectory": {...}, "payload": {...}, ...}``.
    """
    return {name: msgspec.json.schema(struct) for name, struct in SCHEMA_FILES.items()}
