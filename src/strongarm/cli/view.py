"""``strongarm animate``, ``strongarm report`` and ``strongarm view``: look at a saved result.

Registered into the main parser by :func:`strongarm.cli.build_parser` through
:func:`register`. Every command checks its input (files exist and hold JSON results,
output suffix and directory) before any work, raising :class:`ValueError` with a
message naming the argument; ``strongarm``'s ``main`` turns that into exit code 2 and no
output file is written.

The library functions they call (:func:`strongarm.view`, the clearance series) live in
:mod:`strongarm.display.viewer`.
"""

from __future__ import annotations

import argparse
import math

from ..display.animation import FORMATS, PROJECTIONS
from ..display.view3d import FPS as VIEW_FPS
from ..display.viewer import report_clearance, view
from ..files.outputs import check_output, writing

REPORT_SUFFIXES = (".html",)
VIEW_SUFFIXES = (".html",)


MAX_PLAYBACK_S = 600.0  # s: longer animations are refused (say --duration)


def load_result(path: str, label: str, payload_ok: bool = False) -> dict:
    """A result file, checked against its format (:mod:`strongarm.files.results`); errors
    name ``label`` (the argument) and the file. With ``payload_ok``, a payload result
    (its ``trajectory`` checked) is accepted too."""
    from ..files.results import PAYLOAD_FORMAT, check_document, read_document

    data = read_document(path, label)
    if data.get("format") == PAYLOAD_FORMAT and not payload_ok:
        raise ValueError(f"{label}: a payload answer ({PAYLOAD_FORMAT}), not a trajectory "
                         "result; strongarm report shows it")
    # every number finite; a payload answer: its numbers, then its trajectory
    check_document(data, label, all_finite=True)
    return data


def cmd_animate(args: argparse.Namespace) -> int:
    """Write the animation of a result (``strongarm animate``)."""
    from ..display.animation import animate

    check_output(args.out, "--out", FORMATS)
    data = load_result(args.result, "RESULT")
    if not math.isfinite(args.fps) or not 0 < args.fps <= 120:
        raise ValueError(f"--fps must be in (0, 120] frames per second, got {args.fps}")
    if args.duration is not None and (not math.isfinite(args.duration)
                                      or not 0 < args.duration <= MAX_PLAYBACK_S):
        raise ValueError(f"--duration must be in (0, {MAX_PLAYBACK_S:g}] s, got {args.duration}")
    if args.duration is None and data["t"][-1] > MAX_PLAYBACK_S:
        raise ValueError(f"RESULT: the trajectory lasts {data['t'][-1]:.4g} s, more than the "
                         f"{MAX_PLAYBACK_S:g} s an animation may play; give --duration (s)")
    with writing(args.out, "--out"):
        animate(data, args.out, fps=args.fps, duration_s=args.duration,
                projection=args.projection)
    print(f"animation  {args.out}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """Write the HTML report of a result (``strongarm report``)."""
    from ..display.report import write_report

    check_output(args.out, "--out", REPORT_SUFFIXES)
    data = load_result(args.result, "RESULT", payload_ok=True)
    bangbang = None
    if args.bangbang is not None:
        bangbang = load_result(args.bangbang, "--bangbang")
    tracking = None
    if getattr(args, "tracking", None) is not None:
        from ..files.results import read_document

        tracking = read_document(args.tracking, "--tracking")
        from ..files.validate import check_numbers

        check_numbers(tracking, f"--tracking: {args.tracking!r}", max_nodes=None)
        if tracking.get("format") != "strongarm.tracking/1":
            raise ValueError(f"--tracking: {args.tracking!r} is not a tracking result "
                             "(strongarm track --out)")
    view3d = not getattr(args, "no_3d", False)
    clearance = report_clearance(data) if view3d else None
    try:
        with writing(args.out, "--out"):
            write_report(data, args.out, bangbang=bangbang, projection=args.projection,
                         tracking=tracking, clearance=clearance,
                         view3d=None if view3d else False)
    except ValueError as err:
        msg = str(err)
        raise ValueError("--" + msg if msg.startswith(("bangbang:", "tracking:"))
                         else msg) from None
    print(f"report  {args.out}")
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    """Write the 3-D view of a result (``strongarm view``)."""
    check_output(args.out, "--out", VIEW_SUFFIXES)
    data = load_result(args.result, "RESULT", payload_ok=True)
    if not math.isfinite(args.fps) or not 0 < args.fps <= 1000:
        raise ValueError(f"--fps must be in (0, 1000] poses per second of plan time, got "
                         f"{args.fps}")
    with writing(args.out, "--out"):
        view(data, args.out, fps=args.fps, clearance=not args.no_clearance, where="RESULT")
    print(f"view  {args.out}")
    return 0


def register(subparsers) -> None:
    """Add the ``animate`` and ``report`` sub-commands to ``strongarm``'s parser."""
    p = subparsers.add_parser(
        "animate", help="animate a saved result (GIF, or MP4 with ffmpeg)",
        description="Draw the arm following a saved trajectory: the arm, its tip path, the "
                    "payload, and each joint's torque against its limits.")
    p.add_argument("result", metavar="RESULT.json", help="a result written by strongarm solve")
    p.add_argument("--out", required=True, help="animation file (.gif, or .mp4 with ffmpeg)")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second (default 30)")
    p.add_argument("--duration", type=float, default=None,
                   help="playback length, s (default: the trajectory's, at least 2 s)")
    p.add_argument("--projection", choices=PROJECTIONS, default="xz",
                   help="drawing plane of URDF arms (default xz; planar arms use their own)")
    p.set_defaults(func=cmd_animate)

    r = subparsers.add_parser(
        "report", help="write a self-contained HTML report of a saved result",
        description="One HTML file that opens offline: summary, task, limits, interactive "
                    "plots, an animation of the arm and the time-optimal comparison.")
    r.add_argument("result", metavar="RESULT.json",
                   help="a result written by strongarm solve (or strongarm payload: adds the "
                        "payload answer and its trade-off curve)")
    r.add_argument("--out", required=True, help="report file (.html)")
    r.add_argument("--bangbang", default=None, metavar="BB.json",
                   help="a Bang-bang (time-optimal) result to compare with")
    r.add_argument("--projection", choices=PROJECTIONS, default="xz",
                   help="drawing plane of URDF arms (default xz)")
    r.add_argument("--tracking", default=None, metavar="TRACK.json",
                   help="a tracking check of this plan (strongarm track --out) to add")
    r.add_argument("--no-3d", action="store_true",
                   help="leave out the 3-D view of a URDF arm (strongarm view writes it "
                        "alone)")
    r.set_defaults(func=cmd_report)

    v = subparsers.add_parser(
        "view", help="write the plan in 3-D as one self-contained HTML file",
        description="One HTML file that opens offline: the arm (its URDF's visual meshes) "
                    "following the plan in 3-D in its scene, with play/pause, speed and a "
                    "time slider; the clearance certificate's closest pair marked at its "
                    "time and the clearance against time.")
    v.add_argument("result", metavar="RESULT.json",
                   help="a result written by strongarm solve (or strongarm payload)")
    v.add_argument("--out", required=True, help="view file (.html)")
    v.add_argument("--fps", type=float, default=VIEW_FPS,
                   help=f"poses per second of plan time in the page (default {VIEW_FPS:g})")
    v.add_argument("--no-clearance", action="store_true",
                   help="leave out the clearance plot (no exact distances computed)")
    v.set_defaults(func=cmd_view)
