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

import msgspec
from msgspec import UNSET, Struct

from ...errors import InputError
from .documents import (
    EFFORT_BOUND_FORMAT,
    INTERVAL_FORMAT,
    PAYLOAD_FORMAT,
    TRACKING_FORMAT,
    TRAJECTORY_FORMAT,
    Baseline,
    Candidate,
    CurvePoint,
    EffortBoundDocument,
    Lifted,
    Nodes,
    PayloadDocument,
    PayloadIntervalDocument,
    TimeOptimalDocument,
    TrackingDocument,
    TrajectoryDocument,
)
from .parts import (
    Anytime,
    Clearance,
    Geometry,
    Ladder,
    PayloadInterval,
    SceneDoc,
    Starts,
    Tracking,
    Verification,
    Walk,
)

__all__ = ["EFFORT_BOUND_FORMAT", "INTERVAL_FORMAT", "PAYLOAD_FORMAT", "TRACKING_FORMAT",
           "TRAJECTORY_FORMAT", "UNSET", "Anytime", "Baseline", "Candidate", "Clearance",
           "CurvePoint", "EffortBoundDocument", "Geometry", "Ladder", "Lifted", "Nodes",
           "PayloadDocument",
           "PayloadInterval", "PayloadIntervalDocument", "SceneDoc", "Starts",
           "TimeOptimalDocument", "Tracking", "TrackingDocument", "TrajectoryDocument",
           "Verification", "Walk", "given", "json_schemas", "schema_of", "to_builtins",
           "typed", "write_schemas"]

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
    m = re.match(r"Expected `(.*?)`(.*)$", what)
    if m is None:
        enum = re.match(r"Invalid enum value (.*)$", what)
        if enum:
            return f"holds the invalid value {enum.group(1)}"
        if what == "Number out of range":
            return f"must be a finite number, got {value!r}"
        return what[:1].lower() + what[1:]
    expected, rest = m.groups()
    got = re.match(r", got `(.*)`$", rest)
    got = got.group(1) if got else repr(value)
    null = " or null" if "null" in expected else ""
    if expected.startswith(("float", "int")):
        kind = "an integer" if expected.startswith("int") else "a finite number"
        return f"must be {kind}{null}, got {got}"
    if rest.startswith(" of length"):  # a fixed-length entry: [start, end, kind]
        return f"must be a list{rest.split(',')[0]}, got {value!r}"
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
        missing = re.match(r"Object missing required field `(.*)`$", what)
        if missing:  # the one field without a default (a candidate's limit scale)
            raise InputError(f"{where}: field {path.lstrip('.') + '.' + missing.group(1)!r} "
                             "is missing") from None
        raise InputError(f"{where}: field {_field(path)!r} "
                         f"{_words(what, _value_at(data, path))}") from None


def given(value):
    """``value``, or None where the document leaves the field out (``UNSET``)."""
    return None if value is UNSET else value


def json_schemas() -> dict[str, dict]:
    """The JSON Schema of every format, by file name (``docs/schema/NAME.json``), with
    its format's name and version as ``$id``-like ``title``.

    Returns
    -------
    dict
        ``{"trajectory": {...}, "payload": {...}, ...}``.
    """
    out = {}
    for name, struct in SCHEMA_FILES.items():
        schema = msgspec.json.schema(struct)
        fmt = next((k for k, v in SCHEMAS.items() if v is struct), None)
        schema["title"] = fmt or "strongarm time-optimal baseline (no format field)"
        schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
        out[name] = schema
    return out


def schema_text(schema: dict) -> str:
    """A JSON Schema as its published file's text (sorted keys, one trailing newline)."""
    import json

    return json.dumps(schema, indent=1, sort_keys=True) + "\n"


def write_schemas(directory: str) -> list[str]:
    """Write :func:`json_schemas` to ``directory/NAME.json``.

    Parameters
    ----------
    directory : str
        An existing directory (the repository's ``docs/schema``).

    Returns
    -------
    list of str
        The files written.
    """
    import os

    from ..atomic import write_text

    out = []
    for name, schema in json_schemas().items():
        path = os.path.join(directory, f"{name}.json")
        write_text(path, schema_text(schema))
        out.append(path)
    return out
