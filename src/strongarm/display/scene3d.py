"""The 3-D view's parts: meshes of the arm's links (the URDF's visual meshes, thinned to a
triangle budget; the certificate's shapes where a link has none), the payload and the
obstacles, packed as one glTF binary, and the rig that places them at every pose."""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError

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


def thin(parts: list[_Part], budget: int) -> None:
    """Thin the meshes of ``parts`` (in place) to ``budget`` triangles in all."""
    total = sum(len(p.faces) for p in parts)
    if total <= budget:
        return
    for p in parts:
        share = max(MIN_MESH_TRIANGLES, int(budget * len(p.faces) / total))
        p.vertices, p.faces = cluster_decimate(p.vertices, p.faces, share)


def glb(parts: list[_Part]) -> bytes:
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

    from ..model.scene.bodies import package_dirs, reduced_geometry

    path = Path(robot.urdf_path)
    full = pin.buildModelFromUrdf(str(path))
    try:
        vis_full = pin.buildGeomFromUrdf(full, str(path), pin.GeometryType.VISUAL,
                                         package_dirs=package_dirs(path))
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


def build_rig(robot, scene) -> _Rig:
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
