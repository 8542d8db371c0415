"""``strongarm animate``, ``strongarm report`` and ``strongarm view``: look at a saved result.

Registered into the main parser by :func:`strongarm.cli.build_parser` through
:func:`register`. Every command checks its input (files exist and hold JSON results,
output suffix and directory) before any work, raising :class:`ValueError` with a
message naming the argument; ``strongarm``'s ``main`` turns that into exit code 2 and no
output file is written.

:func:`view` (``sa.view``) lives here because its clearance plot needs the certificate's
exact distances (:mod:`strongarm.planning.clearance`), which the display layer may not
import: :func:`clearance_series` computes them and hands plain arrays to
:mod:`strongarm.display.view3d`.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..display.animation import FORMATS, PROJECTIONS
from ..display.view3d import FPS as VIEW_FPS
from ..files.outputs import check_output, writing

REPORT_SUFFIXES = (".html",)
VIEW_SUFFIXES = (".html",)
CLEARANCE_SAMPLES = 241  # times of the clearance plot (the knots are added)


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
    clearance = _report_clearance(data) if view3d else None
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


def clearance_series(robot, scene, trajectory, certificate: dict | None = None,
                     samples: int = CLEARANCE_SAMPLES) -> dict | None:
    """Exact distances along a plan, for the 3-D view's clearance plot.

    At ``samples`` evenly spaced times (and every knot) the smallest distance between
    the bodies the certificate checks (:func:`strongarm.planning.clearance.check_clearance`:
    the URDF's collision meshes, the payload's shape, the obstacles), measured with coal
    on the certificate's own geometry, and which pair it is. A pair's exact distance is
    measured only where its bounding spheres could beat the closest pair so far, so the
    minimum is exact.

    Parameters
    ----------
    robot : RobotModel
        The arm (with its payload).
    scene : Scene
        The scene it was planned in.
    trajectory : SplineTrajectory
        The plan.
    certificate : dict, optional
        The result's clearance check (``verification.clearance``): its closest pair and
        time get their nearest points.
    samples : int
        Evenly spaced times from 0 to T.

    Returns
    -------
    dict or None
        ``t`` (s), ``distance_m`` (m), ``pairs`` (names), ``pair`` (index per time),
        ``margin_m``, ``clearance_m`` (certified, if known) and ``closest`` (``pair``,
        ``time_s``, ``distance_m``, ``points``: the nearest points in the world, m);
        None when the scene checks no pair.
    """
    import coal

    from ..model.scene.arm import arm_geometry
    from ..planning.clearance import _certifier

    geo = arm_geometry(robot, scene)
    cert = _certifier(geo)
    pairs = cert.object_pairs()
    if not pairs:
        return None
    T = float(trajectory.duration)
    knots = np.concatenate([trajectory.knot_times(j) for j in range(trajectory.dof)])
    t = np.unique(np.concatenate([np.linspace(0.0, T, int(samples)), knots]))
    t = t[(t >= 0.0) & (t <= T)]
    q = trajectory.states(t)[0]
    dist = np.empty(t.size)
    which = np.zeros(t.size, dtype=int)
    for i, qi in enumerate(q):
        Ms = cert.place(qi)
        order = sorted((cert.sphere_bound(a, b, Ms), k, a, b) for k, a, b in pairs)
        best, best_k = math.inf, order[0][1]
        for bound, k, a, b in order:
            if bound >= best:
                break
            d = cert.exact(a, b, Ms)
            if d < best:
                best, best_k = d, k
        dist[i], which[i] = best, best_k
    out = {"t": t, "distance_m": dist, "pairs": [list(geo.pair_names(k))
                                                 for k in range(len(geo.pairs))],
           "pair": which, "margin_m": geo.margin}
    cert_d = certificate if isinstance(certificate, dict) else {}
    if cert_d.get("clearance_m") is not None:
        out["clearance_m"] = cert_d["clearance_m"]
    names = cert_d.get("pair")
    time = cert_d.get("time_s")
    if not names or time is None or not 0 <= float(time) <= T:
        i = int(np.argmin(dist))
        names, time = out["pairs"][which[i]], float(t[i])
    Ms = cert.place(trajectory.states([float(time)])[0][0])
    near = None
    for k, a, b in pairs:
        if list(geo.pair_names(k)) != list(names):
            continue
        res = coal.DistanceResult()
        d = coal.distance(cert.shapes[a], Ms[a], cert.shapes[b], Ms[b],
                          coal.DistanceRequest(), res)
        if near is None or d < near[0]:
            near = (float(d), [np.asarray(res.getNearestPoint1(), float).tolist(),
                               np.asarray(res.getNearestPoint2(), float).tolist()])
    out["closest"] = {"pair": list(names), "time_s": float(time),
                      "distance_m": None if near is None else near[0],
                      "clearance_m": cert_d.get("clearance_m"), "margin_m": geo.margin}
    if near is not None:
        out["closest"]["points"] = near[1]
    return out


def _scene_of(result, doc: dict, where: str):
    """The scene of a fresh result (its problem's) or of a document (its ``scene``)."""
    from ..files.results import scene_of

    pb = getattr(result, "problem", None)
    scene = getattr(getattr(pb, "options", None), "scene", None)
    return scene if scene is not None else scene_of(doc, where)


def _document(result) -> dict:
    from ..files.results import PAYLOAD_FORMAT

    doc = result.to_dict() if hasattr(result, "to_dict") else result
    if not isinstance(doc, dict):
        raise ValueError(f"result must be a strongarm result or its JSON form, got "
                         f"{type(result).__name__}")
    if doc.get("format") == PAYLOAD_FORMAT:
        doc = doc.get("trajectory") or {}
    return doc


def view(result, path: str, fps: float | None = None, clearance: bool = True,
         where: str = "result") -> str:
    """Write the plan in 3-D: one self-contained HTML file that opens offline.

    The arm (its URDF's visual meshes, or the planar arm's links) follows the plan with
    play/pause, a speed control and a time slider, in its scene (floor, obstacles, the
    payload's shape); the clearance certificate's closest pair is marked at its time,
    and the clearance against time is plotted (exact distances on the certificate's
    geometry). See :mod:`strongarm.display.view3d`.

    Parameters
    ----------
    result : TrajectoryResult, SavedResult, PayloadResult or dict
        A plan: fresh, read back with :func:`strongarm.load_result`, or its JSON form
        (``strongarm solve --out``).
    path : str
        Output ``.html`` file, written atomically (no partial file on error).
    fps : float, optional
        Poses per second of plan time (default
        :data:`strongarm.display.view3d.FPS`).
    clearance : bool
        Plot the clearance against time when the plan has a scene (default True).
    where : str
        Names the result in error messages.

    Returns
    -------
    str
        ``path``.

    Raises
    ------
    InputError
        If the result has no trajectory, or its robot or scene cannot be rebuilt.
    """
    from ..display.view3d import write_view
    from ..files.plans import plan_of

    doc = _document(result)
    plan = plan_of(result if hasattr(result, "problem") else doc, where)
    scene = _scene_of(result, doc, where)
    series = None
    if clearance and scene is not None:
        cert = (doc.get("verification") or {}).get("clearance")
        series = clearance_series(plan.robot, scene, plan.trajectory, cert)
    return write_view(doc, path, plan.robot, plan.trajectory, scene, series,
                      VIEW_FPS if fps is None else fps)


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


def _report_clearance(data: dict) -> dict | None:
    """The 3-D view's clearance plot for the report of a URDF arm planned in a scene (None
    otherwise, or when the plan cannot be rebuilt: the report then says why)."""
    from ..errors import InputError
    from ..files.plans import plan_of
    from ..files.results import scene_of

    doc = _document(data)
    if not (doc.get("robot") or {}).get("urdf"):
        return None
    try:
        scene = scene_of(doc, "RESULT")
        if scene is None:
            return None
        plan = plan_of(doc, "RESULT")
    except InputError:
        return None
    cert = (doc.get("verification") or {}).get("clearance")
    return clearance_series(plan.robot, scene, plan.trajectory, cert)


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
