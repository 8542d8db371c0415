"""The plan in 3-D: one self-contained HTML file that opens offline.

:func:`write_view` writes a page that shows the arm following its plan in 3-D, with
play/pause, a speed control and a time slider: the URDF's *visual* meshes (a link without
any gets the certificate's shape: its collision mesh or primitive, or the capsule along
the link), the built-in planar arms' links as boxes, the scene's floor and obstacles
(boxes, spheres, cylinders in their poses), the payload's shape (or a small sphere at
its centre of mass when the scene gives it none) and the path of the tip. When the
result carries a clearance certificate, its closest pair is marked at its time, and a
small plot shows the clearance against time (the sampled exact distances come from the
caller: this layer may not import :mod:`strongarm.planning`; ``strongarm view`` computes
them with the certificate's geometry and passes plain arrays).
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
  no extra dependency) to :data:`MAX_TRIANGLES` triangles in all, so the UR5 example's
  page stays near 2 MB.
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
thick across the plane (:data:`strongarm.model.scene.arm.PLANAR_SLAB`), drawn here
:data:`PLANAR_THICKNESS` thick.
"""

from __future__ import annotations

import base64
import functools
import html
import io
import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..files.atomic import write_text

FPS = 50.0  # poses per second of plan time
MIN_FRAMES = 60
MAX_FRAMES = 1200
MAX_TRIANGLES = 60_000  # all meshes of a page together
MIN_MESH_TRIANGLES = 400  # a mesh is not thinned below this
PLANAR_THICKNESS = 0.06  # m: drawn thickness of a planar arm's obstacles across its plane
PAYLOAD_MARK = 0.03  # m: radius of the sphere at a payload without a shape
LINK_COLOURS = ("#c9ced6", "#7f9bbf")  # alternating, for links without a URDF material
PAYLOAD_COLOUR = "#9467bd"
OBSTACLE_COLOUR = "#c8a46e"
CERTIFICATE_COLOUR = "#a9b4a0"  # a link drawn with the certificate's shape
JOINT_COLOUR = "#4a4f57"


@dataclass
class _Part:
    name: str  # the body: link, "payload" or obstacle name
    group: int  # joint of the kinematic model (0: the world)
    role: str  # "link", "payload", "obstacle"
    vertices: np.ndarray  # (n, 3), in the joint's frame
    faces: np.ndarray  # (m, 3)
    colour: str
    opacity: float = 1.0
    source: str = ""


# ---------------------------------------------------------------------- meshes
def _box(half) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    m = trimesh.creation.box(extents=2 * np.asarray(half, float))
    return np.asarray(m.vertices), np.asarray(m.faces)


def _shape_mesh(g) -> tuple[np.ndarray, np.ndarray, str]:
    """Vertices and triangles of a coal shape (in its own frame) and what it is."""
    import coal
    import trimesh

    if isinstance(g, coal.BVHModelBase):
        V = np.array(g.vertices(), dtype=float)
        F = np.array([[t[0], t[1], t[2]] for t in (g.tri_indices(i) for i in range(g.num_tris))],
                     dtype=np.int64).reshape(-1, 3)
        return V, F, "mesh"
    if isinstance(g, coal.Box):
        return (*_box(g.halfSide), "box")
    if isinstance(g, coal.Sphere):
        m = trimesh.creation.icosphere(subdivisions=3, radius=float(g.radius))
        return np.asarray(m.vertices), np.asarray(m.faces), "sphere"
    if isinstance(g, coal.Capsule):
        m = trimesh.creation.capsule(height=2 * float(g.halfLength), radius=float(g.radius),
                                     count=[24, 12])
        return np.asarray(m.vertices), np.asarray(m.faces), "capsule"
    if isinstance(g, coal.Cylinder):
        m = trimesh.creation.cylinder(radius=float(g.radius), height=2 * float(g.halfLength),
                                      sections=40)
        return np.asarray(m.vertices), np.asarray(m.faces), "cylinder"
    if isinstance(g, coal.ConvexBase):
        V = np.array(g.points(), dtype=float) if callable(getattr(g, "points", None)) \
            else np.zeros((0, 3))
        if len(V) >= 4:
            m = trimesh.convex.convex_hull(V)
            return np.asarray(m.vertices), np.asarray(m.faces), "convex"
    raise InputError(f"cannot draw a {type(g).__name__} shape")


def _placed(V: np.ndarray, M) -> np.ndarray:
    """Vertices moved by a Pinocchio SE3 (``M.rotation``, ``M.translation``)."""
    return V @ np.asarray(M.rotation).T + np.asarray(M.translation)


def cluster_decimate(vertices: np.ndarray, faces: np.ndarray, target: int
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Thin a triangle mesh to at most ``target`` triangles by vertex clustering.

    Vertices in one cell of a cubic grid become their mean; triangles that collapse or
    repeat are dropped. The cell is the smallest (bisected) whose mesh fits ``target``.

    Parameters
    ----------
    vertices : ndarray, ``(n, 3)``
        Vertex positions (m).
    faces : ndarray, ``(m, 3)``
        Vertex indices of the triangles.
    target : int
        Most triangles wanted (>= 1).

    Returns
    -------
    vertices, faces : ndarray
        The thinned mesh (unchanged if it already fits).
    """
    V = np.asarray(vertices, float)
    F = np.asarray(faces, np.int64).reshape(-1, 3)
    if len(F) <= target or len(V) == 0:
        return V, F

    def cluster(h: float) -> tuple[np.ndarray, np.ndarray]:
        keys = np.floor((V - V.min(axis=0)) / h).astype(np.int64)
        _, inv = np.unique(keys, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        n = int(inv.max()) + 1
        counts = np.bincount(inv, minlength=n).astype(float)
        W = np.zeros((n, 3))
        np.add.at(W, inv, V)
        W /= counts[:, None]
        G = inv[F]
        keep = (G[:, 0] != G[:, 1]) & (G[:, 1] != G[:, 2]) & (G[:, 0] != G[:, 2])
        G = G[keep]
        if len(G):
            _, first = np.unique(np.sort(G, axis=1), axis=0, return_index=True)
            G = G[np.sort(first)]
        used, G = np.unique(G, return_inverse=True)
        return W[used], G.reshape(-1, 3)

    span = float(np.max(V.max(axis=0) - V.min(axis=0))) or 1.0
    lo, hi = 0.0, span / 2.0
    best = cluster(hi)
    for _ in range(24):
        mid = 0.5 * (lo + hi)
        W, G = cluster(mid)
        if len(G) <= target:
            hi, best = mid, (W, G)
        else:
            lo = mid
        if hi - lo < 1e-4 * span:
            break
    return best


def _thin(parts: list[_Part], budget: int) -> None:
    """Thin the meshes of ``parts`` (in place) to ``budget`` triangles in all."""
    total = sum(len(p.faces) for p in parts)
    if total <= budget:
        return
    for p in parts:
        share = max(MIN_MESH_TRIANGLES, int(budget * len(p.faces) / total))
        p.vertices, p.faces = cluster_decimate(p.vertices, p.faces, share)


def _glb(parts: list[_Part]) -> bytes:
    """One binary glTF: mesh node ``p{k}`` per part, in its joint's frame."""
    import trimesh

    scene = trimesh.Scene()
    for k, p in enumerate(parts):
        mesh = trimesh.Trimesh(np.asarray(p.vertices, np.float32), np.asarray(p.faces),
                               process=False)
        scene.add_geometry(mesh, node_name=f"p{k}", geom_name=f"m{k}")
    buf = io.BytesIO()
    buf.write(scene.export(file_type="glb", include_normals=False))
    return buf.getvalue()


# ---------------------------------------------------------------------- the arm
def _colour(rgba) -> str:
    r, g, b = (int(round(255 * min(1.0, max(0.0, float(c))))) for c in rgba[:3])
    return f"#{r:02x}{g:02x}{b:02x}"


def _visual_parts(robot, notes: list[str]) -> tuple[list[_Part], set[str]]:
    """The URDF's visual geometry, reduced like the robot's model (links in joint frames);
    none, and a note, when its meshes cannot be read."""
    import pinocchio as pin

    from ..model.scene.arm import _package_dirs, reduced_geometry

    path = Path(robot.urdf_path)
    full = pin.buildModelFromUrdf(str(path))
    try:
        vis_full = pin.buildGeomFromUrdf(full, str(path), pin.GeometryType.VISUAL,
                                         package_dirs=_package_dirs(path))
    except Exception as exc:  # a mesh not found, or not readable: the certificate's shapes
        notes.append(f"the URDF's visual meshes could not be read ({exc}); every link is "
                     "drawn with the certificate's shapes")
        return [], set()
    reduced, vis = reduced_geometry(robot, full, vis_full)
    parts, links = [], set()
    order: list[str] = []
    for go in vis.geometryObjects:
        link = reduced.frames[go.parentFrame].name
        if link not in order:
            order.append(link)
        V, F, kind = _shape_mesh(go.geometry)
        colour = (_colour(go.meshColor) if go.overrideMaterial
                  else LINK_COLOURS[order.index(link) % len(LINK_COLOURS)])
        parts.append(_Part(link, int(go.parentJoint), "link", _placed(V, go.placement), F,
                           colour, 1.0, f"visual {kind}"))
        links.add(link)
    return parts, links


def _certificate_parts(geo, body, role: str, colour: str, opacity: float = 1.0,
                       slab: float | None = None) -> list[_Part]:
    """A body of the certificate's geometry (its collision shapes), as parts; a planar
    arm's obstacle boxes ``slab`` thick across the plane."""
    import coal

    out = []
    for k in body.objects:
        go = geo.geometry.geometryObjects[k]
        g = go.geometry
        if isinstance(g, coal.Halfspace):  # the floor: drawn by the page
            continue
            continue
        if slab is not None and isinstance(g, coal.Box):
            half = np.asarray(g.halfSide, float).copy()
            half[2] = min(half[2], slab / 2)
            V, F, kind = (*_box(half), "box")
        else:
            V, F, kind = _shape_mesh(g)
        out.append(_Part(body.name, int(go.parentJoint), role, _placed(V, go.placement), F,
                         colour, opacity, f"certificate {kind}"))
    return out


def _planar_parts(robot, scene) -> list[_Part]:
    """A built-in planar arm: a box along each link, a disc at each joint, a base block."""
    import trimesh

    parts = []
    widths = [scene.width_of(f"link{j}") for j in range(1, len(robot.links) + 1)]
    w0 = max(widths)
    V, F = _box([0.6 * w0] * 3)
    parts.append(_Part("base", 0, "link", V, F, JOINT_COLOUR, 1.0, "base block"))
    for j, (link, w) in enumerate(zip(robot.links, widths, strict=True), start=1):
        name = f"link{j}"
        V, F = _box([link.length / 2, w / 2, w / 2])
        parts.append(_Part(name, j, "link", V + [link.length / 2, 0.0, 0.0], F,
                           LINK_COLOURS[(j - 1) % 2], 1.0, "box along the link"))
        disc = trimesh.creation.cylinder(radius=0.8 * w, height=1.4 * w, sections=32)
        parts.append(_Part(name, j, "link", np.asarray(disc.vertices), np.asarray(disc.faces),
                           JOINT_COLOUR, 1.0, "joint"))
    return parts


def _payload_point(robot, model):
    """(joint, position in its frame) of the payload's centre of mass, or None."""
    from ..model.robots.planar import PlanarArm, PlanarRR

    payload = getattr(robot, "payload", None)
    if isinstance(robot, PlanarArm):
        loaded = robot.payload_mass > 0 if isinstance(robot, PlanarRR) else payload is not None
        if not loaded:
            return None
        off = 0.0 if payload is None else float(payload.offset[0])
        return model.njoints - 1, np.array([robot.links[-1].length + off, 0.0, 0.0])
    if payload is None or getattr(robot, "payload_frame", None) is None:
        return None
    if not model.existFrame(robot.payload_frame):
        return None
    fr = model.frames[model.getFrameId(robot.payload_frame)]
    return int(fr.parentJoint), fr.placement.act(np.asarray(payload.offset, float))


@dataclass
class _Rig:
    model: object
    parts: list[_Part]
    up: np.ndarray
    floor: float | None
    planar: bool
    notes: list[str]


def _rig(robot, scene) -> _Rig:
    """The kinematic model and every shape to draw."""
    import trimesh

    from ..model.robots.planar import PlanarArm
    from ..model.scene.arm import arm_geometry
    from ..model.scene.scene import Scene

    geo = arm_geometry(robot, scene if scene is not None else Scene(self_collision=False))
    model = geo.model
    notes: list[str] = []
    if isinstance(robot, PlanarArm):
        parts = _planar_parts(robot, geo.scene)
        drawn = {p.name for p in parts}
    else:
        parts, drawn = _visual_parts(robot, notes)
    bodies = [b for b in geo.bodies if not b.obstacle]
    fallback = []
    for b in bodies:
        if b.name in drawn or b.name == "payload":
            continue
        fallback += _certificate_parts(geo, b, "link", CERTIFICATE_COLOUR)
    if fallback:
        notes.append("drawn with the certificate's shapes (no visual geometry): "
                     + ", ".join(sorted({p.name for p in fallback})))
    parts += fallback
    pay = [b for b in bodies if b.name == "payload"]
    if pay:
        parts += _certificate_parts(geo, pay[0], "payload", PAYLOAD_COLOUR)
    else:
        point = _payload_point(robot, model)
        if point is not None:
            m = trimesh.creation.icosphere(subdivisions=2, radius=PAYLOAD_MARK)
            parts.append(_Part("payload", point[0], "payload", np.asarray(m.vertices) + point[1],
                               np.asarray(m.faces), PAYLOAD_COLOUR, 1.0,
                               "its centre of mass (the scene gives it no shape)"))
            notes.append("the payload is marked at its centre of mass: the scene gives it "
                         "no shape")
    slab = PLANAR_THICKNESS if geo.planar else None
    for b in geo.bodies:
        if b.obstacle and b.name != "floor":
            parts += _certificate_parts(geo, b, "obstacle", OBSTACLE_COLOUR, 0.85, slab)
    floor = None if geo.scene.floor is None else float(geo.scene.floor)
    return _Rig(model, parts, np.asarray(geo.up, float), floor, bool(geo.planar), notes)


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
    rig = _rig(robot, scene)
    _thin([p for p in rig.parts], MAX_TRIANGLES)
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
        "glb": base64.b64encode(_glb(rig.parts)).decode("ascii"),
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
