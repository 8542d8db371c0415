"""What a request body may be, checked in the server before any worker sees it.

Every refusal is a :class:`BadBody` carrying the HTTP status and the message, which names
the field (``request.robot.urdf``, ``options.time_limit``); the texts are those of the
library's :class:`~strongarm.errors.InputError` where it has one.

The server never reads its own disk for a request (issue 41, "Access"): a robot is a
built-in planar arm, an example robot by name (``example:panda``) or a URDF's text
(``request.robot.urdf_text``), whose meshes may only be ``package://`` files of the
installed packages (example-robot-data). A file path, ``../``, ``file://`` or a
``package://`` outside those packages is a 400 naming it, refused by its form (nothing
it names is opened; a ``package://`` name is resolved inside the installed roots only).
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping
from pathlib import Path

from ..defaults import MAX_INPUT_BYTES
from ..files.inline import URDF_TEXT

MAX_ID = 200  # characters of a client's request id
ID_PATTERN = re.compile(r"[A-Za-z0-9._:@/-]{1,200}")
MAX_SAMPLES = 100_000
MAX_STARTS = 10_000
TOP_FIELDS = {"plan": {"request", "moveit", "options", "id"},
              "payload": {"request", "options", "id"},
              "verify": {"request", "document", "id"}}
OPTIONS = {"plan": {"time_limit", "improve", "seed", "samples", "starts", "robustness"},
           "payload": {"time_limit", "seed", "samples", "starts"}, "verify": set()}
_MESH = re.compile(r"""filename\s*=\s*["']([^"']*)["']""")


class BadBody(ValueError):
    """A body refused: ``status`` (400, 413 or 422) and the message naming the field."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status


def parse(raw: bytes, max_bytes: int = MAX_INPUT_BYTES) -> dict:
    """The JSON object of a body, or :class:`BadBody` (413 past ``max_bytes``; 400 for
    what is not JSON, not an object, NaN, or numbers no float holds)."""
    from ..files.validate import check_numbers, json_entry

    if len(raw) > max_bytes:
        raise BadBody(413, f"body: {len(raw)} bytes, more than the {max_bytes} accepted")

    def constant(name):
        raise ValueError(f"{name} is not a JSON number")

    try:
        data = json.loads(raw.decode("utf-8"), parse_constant=constant)
    except UnicodeDecodeError:
        raise BadBody(400, "body: not UTF-8 text") from None
    except RecursionError:
        raise BadBody(400, "body: nested too deeply") from None
    except ValueError as err:
        raise BadBody(400, f"body: not valid JSON ({str(err).splitlines()[0][:160]})") from None
    if not isinstance(data, dict):
        raise BadBody(400, f"body: must be a JSON object, got {type(data).__name__}")
    try:
        check_numbers(data, "body", json_entry, finite=True)
    except ValueError as err:  # InputError is a ValueError
        raise BadBody(400, str(err)) from None
    return data


def check(kind: str, body: Mapping, max_time_limit: float) -> dict:
    """``body`` of a ``kind`` route ("plan", "payload", "verify") checked: fields, options
    and access. Returns the body with its options normalised."""
    unknown = sorted(set(body) - TOP_FIELDS[kind])
    if unknown:
        raise BadBody(422, f"body: unknown field(s) {unknown}; expected "
                           f"{sorted(TOP_FIELDS[kind])}")
    rid = body.get("id")
    if rid is not None and not (isinstance(rid, str) and ID_PATTERN.fullmatch(rid)):
        raise BadBody(422, f"id: must be 1 to {MAX_ID} characters of letters, digits and "
                           f"._:@/- , got {str(rid)[:60]!r}")
    if "moveit" in body:
        check_moveit(body)
    elif not isinstance(body.get("request"), Mapping):
        raise BadBody(422, "request: field 'request' is missing or not an object (the JSON "
                           "form of sa.Request, format 'strongarm.request/1')")
    if kind == "verify" and not isinstance(body.get("document"), Mapping):
        raise BadBody(422, "document: field 'document' is missing or not an object (a "
                           "strongarm.trajectory/1 result)")
    check_robot((body["moveit"] if "moveit" in body else body["request"]).get("robot"))
    out = dict(body)
    out["options"] = options(kind, body.get("options"), max_time_limit)
    return out


def options(kind: str, opts, max_time_limit: float) -> dict:
    """The options checked (messages as the command line's for its flags)."""
    if opts is None:
        return {}
    if not isinstance(opts, Mapping):
        raise BadBody(422, f"options: must be an object, got {type(opts).__name__}")
    unknown = sorted(set(opts) - OPTIONS[kind])
    if unknown:
        raise BadBody(422, f"options: unknown field(s) {unknown}; expected "
                           f"{sorted(OPTIONS[kind])}")
    out = dict(opts)
    t = opts.get("time_limit")
    if t is not None:
        if isinstance(t, bool) or not isinstance(t, int | float) or not (
                math.isfinite(t) and 0 < t <= max_time_limit):
            raise BadBody(422, f"options.time_limit must be a number of seconds > 0 and at "
                               f"most {max_time_limit:g} (this server's bound), got {t!r}")
        out["time_limit"] = float(t)
    if "improve" in opts and opts["improve"] not in (True, False, "auto"):
        raise BadBody(422, f"options.improve must be true, false or \"auto\", got "
                           f"{opts['improve']!r}")
    if "robustness" in opts and not isinstance(opts["robustness"], bool):
        raise BadBody(422, f"options.robustness must be true or false, got "
                           f"{opts['robustness']!r}")
    for name, lo, hi in (("seed", 0, 2**63 - 1), ("samples", 2, MAX_SAMPLES),
                         ("starts", 0, MAX_STARTS)):
        v = opts.get(name)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int)
                              or not lo <= v <= hi):
            raise BadBody(422, f"options.{name} must be an integer from {lo} to {hi}, "
                               f"got {v!r}")
    return out


MOVEIT_FIELDS = {"robot", "motion_plan_request", "planning_scene", "margin", "payload"}


def check_moveit(body: Mapping) -> None:
    """A MoveIt body: ``moveit`` = {robot, motion_plan_request, planning_scene?, margin?,
    payload?}, instead of ``request``."""
    m = body["moveit"]
    if "request" in body:
        raise BadBody(422, "body: give 'request' (sa.Request's JSON) or 'moveit' (a "
                           "MotionPlanRequest and PlanningScene), not both")
    if not isinstance(m, Mapping):
        raise BadBody(422, f"moveit: must be an object, got {type(m).__name__}")
    unknown = sorted(set(m) - MOVEIT_FIELDS)
    if unknown:
        raise BadBody(422, f"moveit: unknown field(s) {unknown}; expected "
                           f"{sorted(MOVEIT_FIELDS)}")
    for name in ("robot", "motion_plan_request"):
        if not isinstance(m.get(name), Mapping):
            raise BadBody(422, f"moveit.{name}: missing or not an object")
    if m.get("planning_scene") is not None and not isinstance(m["planning_scene"], Mapping):
        raise BadBody(422, "moveit.planning_scene: must be an object (a PlanningScene)")


# ---------------------------------------------------------------------- access
def check_robot(robot) -> None:
    """Refuse a robot that would make the server read a file (see the module notes)."""
    if not isinstance(robot, Mapping) or robot.get("kind") != "urdf":
        return  # the built-in arms are numbers; a malformed robot is the worker's 422
    from ..model.robots.urdf import EXAMPLE_ROBOTS

    text, src = robot.get(URDF_TEXT), robot.get("urdf")
    if text is not None:
        if not isinstance(text, str):
            raise BadBody(422, f"request.robot.{URDF_TEXT} must be the URDF's text (a "
                               f"string), got {type(text).__name__}")
        if src is not None:
            raise BadBody(422, f"request.robot: give 'urdf' (an example robot) or "
                               f"'{URDF_TEXT}' (a URDF's text), not both")
        check_meshes(text)
        return
    if not isinstance(src, str) or not src.startswith("example:"):
        raise BadBody(400, f"request.robot.urdf: {str(src)[:200]!r} names a file on the "
                           f"server, which reads no paths for a request: send the URDF's "
                           f"text as request.robot.{URDF_TEXT}, or an example robot "
                           f"('example:panda')")
    name = src.split(":", 1)[1]
    if name not in EXAMPLE_ROBOTS:
        raise BadBody(422, f"request.robot.urdf: unknown example robot {name!r}; choose "
                           f"from {sorted(EXAMPLE_ROBOTS)}")


def package_roots() -> list[Path]:
    """The folders ``package://`` names resolve in: the installed packages' share dirs."""
    from ..model.robots.urdf import _example_robot_data_roots

    return list(dict.fromkeys(r.parent.parent.resolve() for r in _example_robot_data_roots()
                              if r.is_dir()))


def check_meshes(text: str) -> None:
    """Every ``filename`` of a URDF text must be a ``package://`` file of an installed
    package; anything else is a 400 naming it (and nothing it names is opened)."""
    if re.search(r"<!\s*(DOCTYPE|ENTITY)", text, re.IGNORECASE):
        raise BadBody(400, f"request.robot.{URDF_TEXT}: a DOCTYPE or ENTITY declaration "
                           f"(which could name a file) is not accepted in a URDF")
    roots = None
    for name in _MESH.findall(text):
        where = f"request.robot.{URDF_TEXT}: mesh {name[:200]!r}"
        if not name.startswith("package://"):
            raise BadBody(400, f"{where} is not a package:// file of an installed package "
                               f"(the server reads no other file for a request)")
        rel = name[len("package://"):]
        if not rel or rel.startswith("/") or ".." in Path(rel).parts or "\0" in rel:
            raise BadBody(400, f"{where} leaves the installed packages")
        roots = package_roots() if roots is None else roots
        if not any(_inside(root, rel) for root in roots):
            raise BadBody(400, f"{where} is not a file of the installed packages")


def _inside(root: Path, rel: str) -> bool:
    path = Path(os.path.realpath(root / rel))
    return path.is_relative_to(root) and path.is_file()
