"""``sa.view``: a plan in 3-D, with its clearance against time.

:func:`view` writes the self-contained HTML page (:mod:`strongarm.display.view3d`);
:func:`clearance_series` measures the exact distances along the plan on the certificate's
own geometry (:func:`strongarm.certify.certifier.certifier`), so the plot shows what was
certified. The command line (``strongarm view``, ``strongarm report``) calls these.
"""

from __future__ import annotations

import math

import numpy as np

from .view3d import FPS as VIEW_FPS

CLEARANCE_SAMPLES = 241  # times of the clearance plot (the knots are added)


def clearance_series(robot, scene, trajectory, certificate: dict | None = None,
                     samples: int = CLEARANCE_SAMPLES) -> dict | None:
    """Exact distances along a plan, for the 3-D view's clearance plot.

    At ``samples`` evenly spaced times (and every knot) the smallest distance between
    the bodies the certificate checks (:func:`strongarm.certify.clearance.check_clearance`:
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

    from ..certify.certifier import certifier
    from ..model.scene.arm import arm_geometry

    geo = arm_geometry(robot, scene)
    cert = certifier(geo)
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
    from ..files.plans import plan_of
    from .view3d import write_view

    doc = _document(result)
    plan = plan_of(result if hasattr(result, "problem") else doc, where)
    scene = _scene_of(result, doc, where)
    series = None
    if clearance and scene is not None:
        cert = (doc.get("verification") or {}).get("clearance")
        series = clearance_series(plan.robot, scene, plan.trajectory, cert)
    return write_view(doc, path, plan.robot, plan.trajectory, scene, series,
                      VIEW_FPS if fps is None else fps)


def report_clearance(data) -> dict | None:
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
