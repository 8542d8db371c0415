"""A request with its files inline: its JSON form with a URDF file's text in it.

What is sent to a planning service (``strongarm serve``), which reads no path a request
names; so a client sends what its files say: a URDF arm that is not an example robot goes
as its text (``robot.urdf_text``); an example robot by its name; the MoveIt files a spec
names are already read into the request's task and scene by
:func:`strongarm.files.spec.load_spec`.
"""

from __future__ import annotations

from pathlib import Path

from ..defaults import MAX_INPUT_BYTES
from ..errors import InputError

URDF_TEXT = "urdf_text"  # the robot field that carries a URDF's text


def request_body(request) -> dict:
    """The JSON form of ``request`` (a :class:`~strongarm.model.request.Request` or its
    dict) with a URDF file replaced by its text.

    Parameters
    ----------
    request : Request or dict

    Returns
    -------
    dict

    Raises
    ------
    InputError
        If the URDF file cannot be read or is larger than the service accepts.
    """
    d = request.to_dict() if hasattr(request, "to_dict") else dict(request)
    robot = dict(d.get("robot") or {})
    src = robot.get("urdf")
    if robot.get("kind") == "urdf" and isinstance(src, str) and not src.startswith("example:"):
        path = Path(src)
        try:
            size = path.stat().st_size
            if size > MAX_INPUT_BYTES:
                raise InputError(f"robot URDF {src!r}: {size} bytes, more than the "
                                 f"{MAX_INPUT_BYTES} a request may carry")
            robot[URDF_TEXT] = path.read_text()
        except (OSError, UnicodeDecodeError) as err:
            raise InputError(f"robot URDF {src!r} cannot be read ({err})") from None
        robot.pop("urdf")
    d["robot"] = robot
    return d
