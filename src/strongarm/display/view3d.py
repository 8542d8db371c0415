"""The plan in 3-D: one self-contained HTML file that opens offline.

:func:`write_view` writes a page that shows the arm following its plan in 3-D, with
play/pause, a speed control and a time slider: the URDF's *visual* meshes (a link without
any gets the certificate's shape: its collision mesh or primitive, or the capsule along
the link), the built-in planar arms' links as boxes, the scene's floor and obstacles
(boxes, spheres, cylinders in their poses), the payload's shape (or a small sphere at
its centre of mass when the scene gives it none) and the path of the tip. When the
result carries a clearance certificate, its closest pair is marked at its time, and a
small plot shows the clearance against time (the sampled exact distances come from the
caller as plain arrays: :func:`strongarm.display.viewer.clearance_series` measures them
on the certificate's geometry).
:func:`report_section` is the same view as a section of ``strongarm report``.

How it is built
---------------
* **Kinematics in Python.** Every link pose is computed here, with Pinocchio, on the same
  kinematic model as the certificate (:func:`strongarm.model.scene.arm.arm_geometry`),
  at :data:`FPS` poses per second of plan time (:data:`MIN_FRAMES` to
  :data:`MAX_FRAMES` poses), and embedded as one little-endian float32 array (position
  and quaternion per moving joint and pose, base64). The page only interpolates between
  poses (linear, and spherical for the rotations); it does no kinematics.
* **Meshes as one GLB.** Each shape becomes a mesh in its joint's frame, written with
  ``trimesh`` into one binary glTF (no normals: the page shades the faces flat) and
  embedded base64. Meshes are thinned by vertex clustering (plain NumPy, deterministic,
  no extra dependency) to :data:`strongarm.display.scene3d.MAX_TRIANGLES` triangles in
  all, so the UR5 example's page stays near 2 MB (:mod:`strongarm.display.scene3d`).
* **three.js, inline.** ``assets/three.bundle.js`` is three.js (MIT, ``three-LICENSE.txt``
  beside it) with the ``GLTFLoader`` and ``OrbitControls`` add-ons, only the parts this
  page uses, bundled by esbuild into one classic script that defines the global
  ``THREE`` (``scripts/build-three.sh`` rebuilds it from the npm package). A classic
  script can be inlined under the report's Content-Security-Policy
  (``script-src 'unsafe-inline'``, nothing may be loaded), whereas ES modules would need
  an import map of ``data:`` URLs. ``assets/view3d.js`` is the page's own code.

Meshcat's static HTML was the alternative: it also inlines three.js and would have shown
a Pinocchio model with little code here, but its page is built for a live viewer (about
1 MB of viewer code plus the scene as msgpack commands), shows poses per recorded frame
without a time slider of our own, and offers no clean way to add the clearance plot or to
share the time with the report's plots; a small page of our own does both and stays
smaller.

The planar arms' scene lives in their plane: their obstacles are checked as slabs 2 m
thick across the plane (:data:`strongarm.model.scene.bodies.PLANAR_SLAB`), drawn here
:data:`strongarm.display.scene3d.PLANAR_THICKNESS` thick.
"""

from __future__ import annotations

import base64
import functools
import html
import json
import math
from importlib import resources

import numpy as np

from ..errors import InputError
from ..files.atomic import write_text
from .scene3d import MAX_TRIANGLES, build_rig, glb, thin

FPS = 50.0  # poses per second of plan time
MIN_FRAMES = 60
MAX_FRAMES = 1200


# ---------------------------------------------------------------------- poses
def _frame_times(T: float, fps: float) -> np.ndarray:
    k = int(min(MAX_FRAMES, max(MIN_FRAMES, math.ceil(T * fps) + 1)))
    return np.linspace(0.0, T, k)


def _poses(model, q: np.ndarray) -> np.ndarray:
    """Per pose and moving joint 1..n-1: position and quaternion (x, y, z, w)."""
    import pinocchio as pin

    data = model.createData()
    out = np.zeros((len(q), model.njoints - 1, 7))
    for k, qk in enumerate(q):
        pin.forwardKinematics(model, data, np.asarray(qk, float))
        for j in range(1, model.njoints):
            M = data.oMi[j]
            out[k, j - 1, :3] = M.translation
            out[k, j - 1, 3:] = pin.Quaternion(M.rotation).coeffs()
    return out


def _b64(a: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")


def _num(x, digits: int = 6):
    if x is None:
        return None
    x = float(x)
    return float(f"{x:.{digits}g}") if math.isfinite(x) else None


def _camera(points: np.ndarray, up: np.ndarray, planar: bool) -> dict:
    """Where the camera looks from, at what, and the size of the scene (m)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.05)
    if planar:  # at the arm's plane, a little from above and aside
        d = np.array([0.2, 0.0, 1.0]) + 0.3 * up
    else:  # from the front right, a little above
        a = np.array([1.0, -1.3, 0.0]) if abs(up[2]) > 0.5 else np.array([1.0, 0.0, 1.3])
        d = a - (a @ up) * up
        d = d / np.linalg.norm(d) + 0.6 * up
    d = d / np.linalg.norm(d)
    eye = centre + d * radius * 3.1  # the scene's sphere fills a 40-degree view
    return {"target": [_num(v) for v in centre], "eye": [_num(v) for v in eye],
            "radius": _num(radius)}


def _check_clearance_data(c: dict, T: float) -> dict:
    """The caller's sampled clearance (plain arrays), checked."""
    try:
        t = np.asarray(c["t"], float)
        d = np.asarray(c["distance_m"], float)
    except (KeyError, TypeError, ValueError):
        raise ValueError("clearance: needs 't' (s) and 'distance_m' (m) arrays") from None
    if t.ndim != 1 or d.shape != t.shape or t.size < 2:
        raise ValueError("clearance: 't' and 'distance_m' must be 1-D arrays of one length "
                         ">= 2")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(d))) or np.any(np.diff(t) <= 0):
        raise ValueError("clearance: 't' must increase, and both be finite")
    out = {"t": [_num(v) for v in t], "distance_m": [_num(v) for v in d]}
    pairs = c.get("pairs")
    idx = c.get("pair")
    if pairs is not None and idx is not None:
        out["pairs"] = [[str(a), str(b)] for a, b in pairs]
        out["pair"] = [int(i) for i in idx]
        if len(out["pair"]) != t.size or any(not 0 <= i < len(pairs) for i in out["pair"]):
            raise ValueError("clearance: 'pair' must index 'pairs', one per time")
    for key in ("margin_m", "clearance_m"):
        if c.get(key) is not None:
            out[key] = _num(c[key])
    return out


def _closest(data: dict, given: dict | None) -> dict | None:
    """The certificate's closest pair and time (and the nearest points, when given)."""
    ver = data.get("verification") or {}
    cl = ver.get("clearance") if isinstance(ver, dict) else None
    src = given if given is not None else cl
    if not isinstance(src, dict) or not src.get("pair"):
        return None
    out = {"pair": [str(n) for n in src["pair"]][:2], "time_s": _num(src.get("time_s")),
           "distance_m": _num(src.get("distance_m", src.get("sampled_min_m"))),
           "clearance_m": _num(src.get("clearance_m", (cl or {}).get("clearance_m"))),
           "margin_m": _num(src.get("margin_m", (cl or {}).get("margin_m")))}
    pts = src.get("points")
    if pts is not None:
        out["points"] = [[_num(v) for v in p] for p in pts]
    if out["time_s"] is None:
        return None
    return out


def view_data(data: dict, robot, trajectory=None, scene=None, clearance: dict | None = None,
              fps: float = FPS) -> dict:
    """What the page shows, as JSON-ready data (see the module docstring).

    Parameters
    ----------
    data : dict
        The result document (its task, robot and clearance certificate are shown).
    robot : RobotModel
        The arm, rebuilt (a URDF arm or a built-in planar arm).
    trajectory : SplineTrajectory, optional
        The plan; default: the document's samples ``t``, ``q``, interpolated linearly.
    scene : Scene, optional
        The scene it was planned in.
    clearance : dict, optional
        Sampled exact distances: ``t`` (s), ``distance_m`` (m), optionally ``pairs`` (the
        body pairs' names), ``pair`` (index of the closest pair per time), ``margin_m``,
        ``clearance_m`` (certified) and ``closest`` (``pair``, ``time_s``,
        ``distance_m``, ``points``: the two nearest points in the world, m).
    fps : float
        Poses per second of plan time.

    Returns
    -------
    dict
    """
    if not (isinstance(fps, int | float) and math.isfinite(fps) and 0 < fps <= 1000):
        raise ValueError(f"fps must be in (0, 1000] poses per second, got {fps!r}")
    if trajectory is not None:
        T = float(trajectory.duration)
        t = _frame_times(T, fps)
        q = trajectory.states(t)[0]
    else:
        ts = np.asarray(data.get("t") or [], float)
        qs = np.asarray(data.get("q") or [], float)
        if ts.size < 2 or qs.ndim != 2 or qs.shape[0] != ts.size:
            raise ValueError("result has no trajectory samples (t, q) to show")
        T = float(ts[-1])
        t = _frame_times(T, fps)
        q = np.column_stack([np.interp(t, ts, qs[:, j]) for j in range(qs.shape[1])])
    if q.shape[1] != robot.dof:
        raise ValueError(f"the robot has {robot.dof} joints, the trajectory {q.shape[1]}")
    rig = build_rig(robot, scene)
    thin([p for p in rig.parts], MAX_TRIANGLES)
    poses = _poses(rig.model, q)
    pay = robot.payload_position(q) if hasattr(robot, "payload_position") else None
    tip = pay if pay is not None else robot.joint_positions(q)[:, -1]
    pts = [tip, poses[:, :, :3].reshape(-1, 3), np.zeros((1, 3))]
    for p in rig.parts:
        if p.group == 0:
            pts.append(p.vertices)
    cam = _camera(np.vstack(pts), rig.up, rig.planar)
    given = None if clearance is None else clearance.get("closest")
    page = {
        "format": "strongarm.view3d/1",
        "robot": str(getattr(robot, "name", "arm")),
        "task": str((data.get("task") or {}).get("name", "")),
        "duration": _num(T), "t": [_num(v, 7) for v in t],
        "joints": rig.model.njoints - 1, "poses": _b64(poses), "tip": _b64(tip),
        "parts": [{"name": p.name, "group": p.group, "role": p.role, "colour": p.colour,
                   "opacity": p.opacity, "node": f"p{k}", "source": p.source}
                  for k, p in enumerate(rig.parts)],
        "glb": base64.b64encode(glb(rig.parts)).decode("ascii"),
        "up": [_num(v) for v in rig.up], "floor": _num(rig.floor), "planar": rig.planar,
        "camera": cam, "notes": rig.notes,
        "closest": _closest(data, given),
        "clearance": None if clearance is None else _check_clearance_data(clearance, T),
        "triangles": int(sum(len(p.faces) for p in rig.parts)),
    }
    return page


# ---------------------------------------------------------------------- HTML
@functools.cache
def _asset(name: str) -> str:
    """A script, style sheet or page template shipped as package data (``assets/``)."""
    return (resources.files("strongarm.display") / "assets" / name).read_text(encoding="utf-8")


def _script_safe(js: str, name: str) -> str:
    if "</script" in js.lower() or "<!--" in js:
        raise RuntimeError(f"assets/{name} cannot be inlined in a <script> element")
    return js


def fragment(page: dict) -> str:
    """The view as an HTML fragment: its elements, data and scripts (inline).

    Parameters
    ----------
    page : dict
        :func:`view_data`.

    Returns
    -------
    str
    """
    blob = json.dumps(page, separators=(",", ":"), allow_nan=False)
    blob = blob.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    info = ""
    c = page.get("closest")
    if c:
        info = (f"Closest pair of the clearance certificate: {html.escape(c['pair'][0])} and "
                f"{html.escape(c['pair'][-1])} at t = {c['time_s']:.4g} s"
                + (f" ({1000 * c['distance_m']:.3g} mm)" if c.get("distance_m") is not None
                   else "") + "; marked in red at that time.")
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in page.get("notes") or [])
    plot = ""
    if page.get("clearance"):
        plot = ('<div class="v3d-plot"><div class="v3d-ptitle">Clearance (mm) against t '
                '(s): smallest exact distance between the checked pairs; dashed: the '
                'margin; dotted: the certified lower bound over the whole motion</div>'
                '<canvas id="v3d-plot" width="900" height="160"></canvas>'
                '<div class="v3d-readout" id="v3d-readout"></div></div>')
    return (
        f"<style>{_asset('view3d.css')}</style>"
        '<div class="v3d" id="v3d">'
        '<div class="v3d-stage"><canvas id="v3d-canvas" width="900" height="520"></canvas>'
        '<div class="v3d-msg" id="v3d-msg">Loading the 3-D view…</div></div>'
        '<div class="v3d-controls"><button id="v3d-play" type="button">Pause</button> '
        '<label>speed <select id="v3d-speed"></select></label> '
        '<input id="v3d-time" type="range" min="0" max="1000" value="0" '
        'aria-label="time"> <span id="v3d-label"></span> '
        + ('<button id="v3d-closest" type="button">closest pair</button> ' if c else "")
        + '<button id="v3d-reset" type="button">reset view</button></div>'
        f'<p class="v3d-note">{info} Drag to turn, scroll to zoom, right-drag to move. '
        f'The orange line is the path of the tip.</p>'
        + (f'<ul class="v3d-note">{notes}</ul>' if notes else "") + plot + "</div>"
        f'<script type="application/json" id="sa-view3d-data">{blob}</script>'
        f"<script>{_script_safe(_asset('three.bundle.js'), 'three.bundle.js')}</script>"
        f"<script>{_script_safe(_asset('view3d.js'), 'view3d.js')}</script>")


def page_html(page: dict) -> str:
    """The standalone page (see :func:`write_view`).

    Parameters
    ----------
    page : dict
        :func:`view_data`.

    Returns
    -------
    str
    """
    title = f"strongarm 3-D view: {page['robot']} {page['task']}".strip()
    body = f"<h1>{html.escape(title)}</h1>" + fragment(page)
    return (_asset("view3d.html").replace("%TITLE%", html.escape(title))
            .replace("%BODY%", body))


def report_section(data: dict, clearance: dict | None = None) -> str:
    """The 3-D view as a section of the report (``<section id="view3d">``), or a note
    saying why the arm cannot be shown.

    Parameters
    ----------
    data : dict
        The result document (a trajectory result).
    clearance : dict, optional
        Sampled exact distances, as for :func:`view_data`.

    Returns
    -------
    str
    """
    from ..files.plans import plan_of
    from ..files.results import scene_of

    try:
        plan = plan_of(data)
        page = view_data(data, plan.robot, plan.trajectory, scene_of(data), clearance)
        inner = fragment(page)
    except (InputError, ValueError, KeyError, TypeError) as err:
        inner = (f'<p class="note" id="view3d-missing">The arm cannot be shown in 3-D: '
                 f"{html.escape(str(err))}</p>")
    return f'<section id="view3d"><h2>3-D view</h2>{inner}</section>'


def write_view(data, out: str, robot=None, trajectory=None, scene=None,
               clearance: dict | None = None, fps: float = FPS) -> str:
    """Write the 3-D view of a plan as one self-contained, offline HTML file.

    Parameters
    ----------
    data : dict
        The result document (``strongarm solve --out``).
    out : str
        Output ``.html`` file, written atomically (temp file + rename).
    robot : RobotModel, optional
        The arm; default: rebuilt from the document (with its spline).
    trajectory : SplineTrajectory, optional
        The plan; default: the document's spline (or its samples).
    scene : Scene, optional
        Default: the document's ``scene`` field, if any.
    clearance : dict, optional
        Sampled exact distances and the closest pair (see :func:`view_data`).
    fps : float
        Poses per second of plan time.

    Returns
    -------
    str
        ``out``.
    """
    from ..files.plans import plan_of, robot_from_description
    from ..files.results import scene_of

    if robot is None:
        try:
            plan = plan_of(data)
            robot, trajectory = plan.robot, trajectory or plan.trajectory
        except InputError:
            robot = robot_from_description(data.get("robot"))
    if scene is None:
        scene = scene_of(data)
    page = view_data(data, robot, trajectory, scene, clearance, fps)
    write_text(out, page_html(page))
    return out
