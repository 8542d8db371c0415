"""The arm's bodies in a scene: what is checked against what, with which shapes.

:func:`arm_geometry` binds a :class:`~strongarm.model.scene.scene.Scene` to a robot and
returns an :class:`ArmGeometry`:

* **bodies**: every link with collision geometry (the URDF's ``<collision>`` elements,
  read with Pinocchio's geometry model and reduced like the robot's model), the payload
  (its shape from the scene), and the obstacles (the floor, boxes, spheres, cylinders).
  Each body carries two descriptions: the *planner's* convex primitives (meshes covered
  by a few capsules or cylinders, :mod:`strongarm.model.scene.cover`; primitives as they
  are) and the *certificate's* geometry objects (the exact meshes, for coal). Links
  without collision geometry (and the built-in planar arms' links) get a capsule along
  the link, from its origin to each child link's origin, ``width`` wide.
* **pairs**: each body that is not part of the mount against each obstacle (by default
  the mount is the fixed base, and the first moving links skip only the floor and the
  obstacles within :data:`MOUNT_GAP` of the margin from the base: what the arm stands
  on); and, with
  ``self_collision``, the arm's bodies two or more (moving) joints apart, minus the pairs
  the robot's SRDF disables (found beside the URDF) and the scene's ``allow``.
"""

from __future__ import annotations

import math
import weakref
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import InputError
from .cover import cached_cover, fit_capsule
from .primitives import Prim, rpy_matrix, z_to
from .scene import Box, Scene, Sphere

PLANAR_SLAB = 1.0  # m: half thickness (normal to the plane) of a planar arm's obstacles


@dataclass
class Body:
    """One rigid body: a link, the payload or an obstacle.

    Attributes
    ----------
    name : str
        Link name, ``"payload"``, an obstacle's name or ``"floor"``.
    joint : int
        Joint of the (reduced) kinematic model it moves with; 0: fixed to the base.
    parts : list
        The planner's convex shapes (:attr:`prims`), in that joint's frame (the world for
        obstacles).
    objects : list of int
        Indices of its objects in :attr:`ArmGeometry.geometry` (the certificate's shapes).
    source : str
        Where the shapes come from (said in the output).
    obstacle : bool
        Part of the scene rather than the arm.
    """

    name: str
    joint: int
    parts: list = field(default_factory=list)  # Prims, or callables giving lists of them
    objects: list[int] = field(default_factory=list)
    source: str = ""
    obstacle: bool = False

    @property
    def prims(self) -> list[Prim]:
        """The planner's shapes (mesh covers are fitted on first use: the certificate
        does not need them)."""
        if any(callable(p) for p in self.parts):
            flat = []
            for p in self.parts:
                flat += p() if callable(p) else [p]
            self.parts = flat
        return self.parts


@dataclass
class ArmGeometry:
    """A robot's bodies in a scene and the pairs to keep apart (see the module docstring).

    Attributes
    ----------
    model : pinocchio.Model
        Kinematic model, its joints in the order of the robot's ``q``.
    geometry : pinocchio.GeometryModel
        The certificate's geometry objects (exact meshes, primitives, obstacles).
    bodies : list of Body
    pairs : list of (int, int)
        Indices into :attr:`bodies`, the first an arm body.
    margin : float
        Clearance to keep (m).
    up : ndarray
        Unit vector against gravity.
    planar : bool
        A built-in planar arm (scene in its x-y plane).
    notes : list of str
        What was assumed (capsules along links, pairs left out), for the output.
    """

    model: object
    geometry: object
    bodies: list[Body]
    pairs: list[tuple[int, int]]
    margin: float
    up: np.ndarray
    planar: bool
    scene: Scene
    notes: list[str] = field(default_factory=list)
    srdf: str | None = None

    def pair_names(self, k: int) -> tuple[str, str]:
        """Names of the bodies of pair ``k``.

        Parameters
        ----------
        k : int
            Pair index.
        """
        i, j = self.pairs[k]
        return self.bodies[i].name, self.bodies[j].name

    def describe(self) -> dict:
        """JSON-ready summary: bodies, their shapes' sources, pairs, notes."""
        return {"bodies": {b.name: b.source for b in self.bodies},
                "pairs": [list(self.pair_names(k)) for k in range(len(self.pairs))],
                "margin_m": self.margin, "srdf": self.srdf, "notes": list(self.notes),
                "self_collision": self.scene.self_collision}


_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


MOUNT_GAP = 0.01  # m beyond the margin: an obstacle this close to the fixed base holds it
REACH_GAP = 0.05  # m beyond the margin: pairs a first link can never come closer than this


def arm_geometry(robot, scene: Scene) -> ArmGeometry:
    """The bodies and pairs of ``robot`` in ``scene`` (cached per robot and scene).

    Parameters
    ----------
    robot : RobotModel
        A :class:`~strongarm.model.robots.URDFRobot` or a built-in planar arm.
    scene : Scene
        The scene.

    Returns
    -------
    ArmGeometry

    Raises
    ------
    InputError
        For vectors of the wrong length for this arm, unknown link names in ``mount``,
        ``allow`` or ``widths``, or a payload shape without a payload.
    """
    if not isinstance(scene, Scene):
        raise InputError(f"scene must be a strongarm.Scene, got {type(scene).__name__}")
    per_robot = _CACHE.setdefault(robot, {})
    if scene not in per_robot:
        per_robot[scene] = _build(robot, scene)
    return per_robot[scene]


# ---------------------------------------------------------------------- building
def _build(robot, scene: Scene) -> ArmGeometry:
    from ..robots.planar import PlanarArm
    from ..robots.urdf import URDFRobot

    if isinstance(robot, PlanarArm):
        model, geom, bodies, links, notes = _planar_bodies(robot, scene)
        planar, srdf = True, None
    elif isinstance(robot, URDFRobot):
        model, geom, bodies, links, notes, srdf = _urdf_bodies(robot, scene)
        planar = False
    else:
        raise InputError(f"robot {robot.name!r} ({type(robot).__name__}) has no geometry for "
                         "a scene: use a URDFRobot or a built-in planar arm")
    dim = 2 if planar else 3
    if scene.dim is not None and scene.dim != dim:
        what = "a built-in planar arm (x, y in its plane)" if planar else "a URDF arm (x, y, z)"
        bad = [o for o in (*scene.obstacles, scene.payload) if o is not None and o.dim != dim]
        raise InputError(f"scene {bad[0].name!r}: vectors have {bad[0].dim} values; {what} "
                         f"needs {dim}")
    # a 3-D shape's rpy has 3 angles, a planar one's 1 (its yaw): one number for a 3-D
    # box would silently be read as a yaw
    need = 1 if planar else 3
    for o in (*scene.obstacles, scene.payload):
        rpy = getattr(o, "rpy", None)
        if rpy is not None and len(rpy) != need:
            what = "1 angle (rad) for a built-in planar arm (its yaw)" if planar else \
                "3 angles (rad) for a URDF arm (roll, pitch, yaw)"
            raise InputError(f"scene {o.name!r}: rpy needs {what}, got {list(rpy)}")
    if planar and scene.cylinders:
        raise InputError(f"scene cylinder {scene.cylinders[0].name!r}: a planar arm's scene "
                         "has boxes (rectangles) and spheres (circles) only")
    g = np.asarray(robot.gravity, float)
    if not np.linalg.norm(g) > 0:
        if scene.floor is not None:
            raise InputError("scene floor: the robot has no gravity, so 'up' is undefined")
        up = np.array([0.0, 0.0, 1.0])
    else:
        up = -g / np.linalg.norm(g)
    for name, _w in scene.widths:
        if name not in links:
            raise InputError(f"scene widths names unknown link {name!r}; links: "
                             f"{sorted(links)}")
    if scene.payload is not None:
        bodies.append(_payload_body(robot, scene.payload, model, planar, geom))
    obstacles = _obstacles(scene, up, planar, geom)
    arm = [b for b in bodies]
    names = {b.name for b in arm} | set(links) | {b.name for b in obstacles}
    # what the first moving links are not checked against (default mount only): the
    # floor and what the arm stands on; every other obstacle is checked
    skipped: set[tuple[str, str]] = set()  # (first moving link, obstacle)
    if scene.mount is None:
        first = {int(i) for i in range(1, model.njoints) if int(model.parents[i]) == 0}
        mount = {name for name, j in links.items() if j == 0}
        firsts = {name for name, j in links.items() if j in first}
        stands_on = _supports(geom, [b for b in bodies if b.joint == 0], obstacles,
                              scene.margin + MOUNT_GAP, planar,
                              [b for b in bodies if b.name in firsts])
        skipped = {(f, o) for f in firsts for o in stands_on} | _beyond_reach(
            model, geom, [b for b in bodies if b.name in firsts], obstacles,
            scene.margin + REACH_GAP)
        if firsts and stands_on:
            notes.append(f"{', '.join(sorted(firsts))} not checked against "
                         f"{', '.join(sorted(stands_on))} (what the arm stands on)")
    else:
        for m in scene.mount:
            if m not in links:
                raise InputError(f"scene mount names unknown link {m!r}; links: "
                                 f"{sorted(links)}")
        mount = set(scene.mount)
    allow = set()
    for a, b in scene.allow:
        for n in (a, b):
            if n not in names:
                raise InputError(f"scene allow names unknown body {n!r}; known: "
                                 f"{sorted(names)}")
        allow |= {(a, b), (b, a)}
    srdf_pairs = _srdf_pairs(srdf) if srdf else set()
    all_bodies = arm + obstacles
    unchecked = allow | skipped
    pairs = []
    for i, body in enumerate(arm):
        if body.name in mount and body.name != "payload":
            continue
        for j, obs in enumerate(obstacles, start=len(arm)):
            if (body.name, obs.name) not in unchecked:
                pairs.append((i, j))
    left_srdf = 0
    if scene.self_collision:
        depth = _depths(model)
        for i, a in enumerate(arm):
            for j in range(i + 1, len(arm)):
                b = arm[j]
                if _joint_distance(model, depth, a.joint, b.joint) < 2:
                    continue
                if (a.name, b.name) in allow:
                    continue
                if (a.name, b.name) in srdf_pairs:
                    left_srdf += 1
                    continue
                pairs.append((i, j))
    else:
        notes.append("self-collision not checked")
    if left_srdf:
        notes.append(f"{left_srdf} pairs disabled by {Path(srdf).name}")
    return ArmGeometry(model, geom, all_bodies, pairs, scene.margin, up, planar, scene,
                       notes, srdf)


def _coal_placement(go):
    """A geometry object's placement (in its joint's frame) as coal's transform."""
    import coal

    M = go.placement
    return coal.Transform3s(np.asarray(M.rotation), np.asarray(M.translation))


def _supports(geom, roots: list[Body], obstacles: list[Body], gap: float, planar: bool,
              firsts: list[Body]) -> set[str]:
    """Names of the obstacles the arm stands on: the floor, and those within ``gap`` (m)
    of a fixed body (of the base point, for a planar arm: within ``gap`` plus the first
    links' half width)."""
    import coal

    tf = _coal_placement
    out = {o.name for o in obstacles if o.name == "floor"}
    if planar:
        half = max((max(p.dims[0] for p in b.prims) for b in firsts), default=0.0)
        point = coal.Sphere(max(half, 1e-6))
        refs = [(point, coal.Transform3s())]
    else:
        refs = [(geom.geometryObjects[k].geometry, tf(geom.geometryObjects[k]))
                for b in roots for k in b.objects]
    for o in obstacles:
        if o.name in out:
            continue
        for k in o.objects:
            go = geom.geometryObjects[k]
            for g, M in refs:
                req, res = coal.DistanceRequest(), coal.DistanceResult()
                if coal.distance(g, M, go.geometry, tf(go), req, res) <= gap:
                    out.add(o.name)
                    break
            if o.name in out:
                break
    return out


def _beyond_reach(model, geom, firsts: list[Body], obstacles: list[Body], gap: float
                  ) -> set[tuple[str, str]]:
    """(link, obstacle) pairs a first moving link can never bring within ``gap`` (m): the
    link turns about a fixed joint, so its points stay within the radius of its shapes'
    bounding boxes about that joint's origin; an obstacle farther than that radius plus
    ``gap`` from the origin is out of its reach at every posture."""
    import coal

    out = set()
    for b in firsts:
        M = model.jointPlacements[b.joint]  # its parent is the base: fixed in the world
        radius = 0.0
        for k in b.objects:
            go = geom.geometryObjects[k]
            go.geometry.computeLocalAABB()
            box = go.geometry.aabb_local
            lo, hi = np.asarray(box.min_), np.asarray(box.max_)
            corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                                for z in (lo[2], hi[2])])
            P = corners @ np.asarray(go.placement.rotation).T + go.placement.translation
            radius = max(radius, float(np.linalg.norm(P, axis=1).max()))
        if not b.objects:
            continue
        point = coal.Sphere(1e-9)
        at = coal.Transform3s(np.eye(3), np.asarray(M.translation, float))
        for o in obstacles:
            far = True
            for k in o.objects:
                go = geom.geometryObjects[k]
                d = coal.distance(point, at, go.geometry, _coal_placement(go),
                                  coal.DistanceRequest(), coal.DistanceResult())
                far &= d > radius + gap
            if far:
                out.add((b.name, o.name))
    return out


def has_collision_geometry(robot) -> bool:
    """Whether a URDF robot's file has any ``<collision>`` element.

    Parameters
    ----------
    robot : RobotModel
        Any robot (False unless it has a ``urdf_path``).
    """
    path = getattr(robot, "urdf_path", None)
    if path is None:
        return False
    try:
        return any(True for _ in ET.parse(path).getroot().iter("collision"))
    except (OSError, ET.ParseError):
        return False


def _depths(model) -> list[int]:
    d = [0] * model.njoints
    for i in range(1, model.njoints):
        d[i] = d[int(model.parents[i])] + 1
    return d


def _joint_distance(model, depth, a: int, b: int) -> int:
    """Moving joints on the tree path between the frames of joints a and b."""
    n = 0
    while a != b:
        if depth[a] >= depth[b]:
            a = int(model.parents[a])
        else:
            b = int(model.parents[b])
        n += 1
    return n


def _srdf_pairs(path: str) -> set[tuple[str, str]]:
    root = ET.parse(path).getroot()
    out = set()
    for e in root.iter("disable_collisions"):
        a, b = e.get("link1"), e.get("link2")
        if a and b:
            out |= {(a, b), (b, a)}
    return out


def find_srdf(urdf: Path, robot_name: str | None) -> Path | None:
    """The SRDF beside a URDF (``../srdf/`` or its own folder), named like the URDF file
    or the robot, or None.

    Parameters
    ----------
    urdf : Path
        The URDF file.
    robot_name : str, optional
        The URDF's robot name.
    """
    names = [urdf.stem] + ([robot_name] if robot_name else [])
    for folder in (urdf.parent.parent / "srdf", urdf.parent):
        for n in names:
            p = folder / f"{n}.srdf"
            if p.is_file():
                return p
    return None


def _se3(R, p):
    import pinocchio as pin

    return pin.SE3(np.asarray(R, float), np.asarray(p, float))


def _coal_of(prim: Prim):
    import coal

    d = prim.dims
    if prim.kind == "sphere":
        return coal.Sphere(d[0])
    if prim.kind == "capsule":
        return coal.Capsule(d[0], 2 * d[1])
    if prim.kind == "box":
        return coal.Box(*(2 * np.asarray(d)))
    if prim.kind == "cylinder":
        return coal.Cylinder(d[0], 2 * d[1])
    raise ValueError(prim.kind)


def _add_object(geom, name: str, joint: int, frame: int, prim: Prim) -> int:
    """Add ``prim`` (in the joint's frame) to a Pinocchio geometry model as a coal shape."""
    import pinocchio as pin

    go = pin.GeometryObject(name, joint, frame, _se3(prim.R, prim.p), _coal_of(prim))
    return geom.addGeometryObject(go)


def _package_dirs(urdf: Path) -> list[str]:
    from ..robots.urdf import _example_robot_data_roots

    dirs = [str(r.parent.parent) for r in _example_robot_data_roots() if r.is_dir()]
    return dirs + [str(p) for p in (urdf.parent, urdf.parent.parent, urdf.parent.parent.parent)]


class BoxCorners(np.ndarray):
    """The 8 corners of a URDF box (m, in its frame): a link's boxes are planned as one
    capsule containing all their corners."""

    def __new__(cls, a):
        return np.asarray(a, float).view(cls)


def _prims_of(go) -> tuple[list[Prim], str]:
    """The planner's primitives of a geometry object, in its own frame."""
    import coal

    g = go.geometry
    eye, zero = np.eye(3), np.zeros(3)
    if isinstance(g, coal.Box):  # corners, merged per link into one covering capsule
        half = np.asarray(g.halfSide, float)
        corners = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
        return BoxCorners(corners * half), "URDF boxes covered by a capsule"
    if isinstance(g, coal.Sphere):
        return [Prim("sphere", (g.radius,), eye, zero)], "URDF sphere"
    if isinstance(g, coal.Capsule):
        return [Prim("capsule", (g.radius, g.halfLength), eye, zero)], "URDF capsule"
    if isinstance(g, coal.Cylinder):  # the capsule of the same axis and radius contains it
        return [Prim("capsule", (g.radius, g.halfLength), eye, zero)], \
            "URDF cylinder covered by a capsule"
    if isinstance(g, coal.BVHModelBase):
        V = np.array(g.vertices(), dtype=float)
        T = np.array([[t[0], t[1], t[2]] for t in (g.tri_indices(i) for i in range(g.num_tris))],
                     dtype=int)
        return (lambda: cached_cover(go.meshPath, go.meshScale, V, T)), "mesh covered by capsules"
    raise InputError(f"collision geometry {go.name!r} is a {type(g).__name__}, which the scene "
                     "does not support (boxes, spheres, cylinders, capsules and meshes)")


def reduced_geometry(robot, full, geom_full):
    """The robot's Pinocchio model and a geometry model of its URDF, reduced alike: the
    joints it does not actuate locked at its ``fixed_positions`` (else their neutral
    value).

    Parameters
    ----------
    robot : URDFRobot
        Its ``joint_names`` and ``fixed_positions``.
    full : pinocchio.Model
        The URDF's whole model.
    geom_full : pinocchio.GeometryModel
        A geometry model of ``full`` (collision or visual).

    Returns
    -------
    pinocchio.Model, pinocchio.GeometryModel
    """
    import pinocchio as pin

    ids = [full.getJointId(j) for j in robot.joint_names]
    q_ref = pin.neutral(full)
    for j, value in robot.fixed_positions.items():
        jm = full.joints[full.getJointId(j)]
        if jm.nq == 2:
            q_ref[jm.idx_q:jm.idx_q + 2] = (math.cos(value), math.sin(value))
        else:
            q_ref[jm.idx_q] = value
    lock = [i for i in range(1, full.njoints) if i not in ids]
    if not lock:
        return pin.Model(full), geom_full
    model, geoms = pin.buildReducedModel(full, [geom_full], lock, q_ref)
    return model, geoms[0]


def _urdf_bodies(robot, scene: Scene):
    import pinocchio as pin

    path = Path(robot.urdf_path)
    full = pin.buildModelFromUrdf(str(path))
    try:
        geom_full = pin.buildGeomFromUrdf(full, str(path), pin.GeometryType.COLLISION,
                                          package_dirs=_package_dirs(path))
    except Exception as exc:  # a mesh that is not found, or cannot be read
        raise InputError(f"URDF {str(path)!r}: could not load its collision geometry: "
                         f"{exc}") from None
    model, geom_robot = reduced_geometry(robot, full, geom_full)
    assert list(model.names)[1:] == list(robot.joint_names), list(model.names)
    links = {f.name: int(f.parentJoint) for f in model.frames
             if f.type == pin.FrameType.BODY}
    geom = pin.GeometryModel()
    by_link: dict[str, Body] = {}
    order: list[str] = []
    corners: dict[str, list[np.ndarray]] = {}
    for go in geom_robot.geometryObjects:
        link = model.frames[go.parentFrame].name
        prims, source = _prims_of(go)
        M = go.placement
        R, t = M.rotation.copy(), M.translation.copy()
        k = geom.addGeometryObject(pin.GeometryObject(go))
        if link not in by_link:
            by_link[link] = Body(link, int(go.parentJoint), [], [], source)
            order.append(link)
            corners[link] = []
        body = by_link[link]
        if isinstance(prims, BoxCorners):
            corners[link].append(prims @ R.T + t)
        elif callable(prims):
            body.parts.append(lambda f=prims, R=R, t=t: [p.moved(R, t) for p in f()])
        else:
            body.parts += [p.moved(R, t) for p in prims]
        body.objects.append(k)
        if source not in body.source:
            body.source += f"; {source}"
    for link, pts in corners.items():
        if pts:  # one capsule about all of a link's boxes (cheaper than box distances)
            by_link[link].parts.append(fit_capsule(np.vstack(pts), refine=False)[1])
    notes = []
    capsuled = []
    for link, segs in _link_segments(path, model).items():
        if link in by_link or not segs:
            continue
        frame = model.frames[model.getFrameId(link)]
        w = scene.width_of(link)
        body = Body(link, int(frame.parentJoint), [], [], f"capsule along the link, {w:g} m")
        for a, b in segs:
            M = frame.placement
            pr = Prim.capsule(M.act(np.asarray(a)), M.act(np.asarray(b)), 0.5 * w)
            body.parts.append(pr)
            body.objects.append(_add_object(geom, f"{link}_capsule{len(body.objects)}",
                                            body.joint, model.getFrameId(link), pr))
        by_link[link] = body
        order.append(link)
        capsuled.append(f"{link} ({w:g} m)")
    if capsuled:
        notes.append("links without collision geometry get capsules along them: "
                     + ", ".join(capsuled))
    srdf = find_srdf(path, full.name)
    return model, geom, [by_link[n] for n in order], links, notes, \
        None if srdf is None else str(srdf)


def _link_segments(path: Path, model) -> dict[str, list[tuple[np.ndarray, np.ndarray]]]:
    """Per URDF link, the segments from its origin to each child link's origin (m, in the
    link's frame), from the URDF's joint origins."""
    root = ET.parse(path).getroot()
    out: dict[str, list] = {link.get("name"): [] for link in root.iter("link")}
    for j in root.iter("joint"):
        parent, child = j.find("parent"), j.find("child")
        if parent is None or child is None:
            continue
        origin = j.find("origin")
        xyz = np.zeros(3)
        if origin is not None and origin.get("xyz"):
            xyz = np.array([float(v) for v in origin.get("xyz").split()])
        if np.linalg.norm(xyz) > 1e-9 and parent.get("link") in out:
            out[parent.get("link")].append((np.zeros(3), xyz))
    return {k: v for k, v in out.items() if model.existFrame(k)}


def _planar_bodies(robot, scene: Scene):
    import pinocchio as pin

    model = robot.pinocchio_model()
    geom = pin.GeometryModel()
    bodies, links = [], {"base": 0}
    for j, link in enumerate(robot.links, start=1):
        name = f"link{j}"
        links[name] = j
        w = scene.width_of(name)
        pr = Prim.capsule(np.zeros(3), np.array([link.length, 0.0, 0.0]), 0.5 * w)
        k = _add_object(geom, name, j, 0, pr)
        bodies.append(Body(name, j, [pr], [k], f"capsule along the link, {w:g} m"))
    notes = ["planar links are capsules along them: "
             + ", ".join(f"{b.name} ({2 * b.prims[0].dims[0]:g} m)" for b in bodies)]
    return model, geom, bodies, links, notes


def _payload_body(robot, shape, model, planar: bool, geom) -> Body:
    from ..robots.planar import PlanarRR

    payload = getattr(robot, "payload", None)
    if planar:
        loaded = robot.payload_mass > 0 if isinstance(robot, PlanarRR) else payload is not None
        if not loaded:
            raise InputError("scene payload shape: the robot carries no payload")
        joint = model.njoints - 1
        off = 0.0 if payload is None else float(payload.offset[0])
        base_R, base_p = np.eye(3), np.array([robot.links[-1].length + off, 0.0, 0.0])
        frame = 0
    else:
        if payload is None:
            raise InputError("scene payload shape: the robot carries no payload (give "
                             "[robot.payload] a mass, frame and offset)")
        fname = robot._payload_frame_name
        bare = robot.pinocchio_model(with_payload=True)
        fr = bare.frames[bare.getFrameId(fname)]
        joint = int(fr.parentJoint)
        base_R, base_p = fr.placement.rotation, fr.placement.translation
        frame = model.getFrameId(robot.payload_frame) if model.existFrame(
            robot.payload_frame) else 0
    center = np.zeros(3)
    c = np.asarray(shape.center, float)
    center[:c.size] = c
    if isinstance(shape, Box):
        half = np.ones(3) * 0.5 * min(shape.size)
        half[:len(shape.size)] = 0.5 * np.asarray(shape.size)
        pr = Prim("box", tuple(half), rpy_matrix(shape.rpy), center)
        what = f"box {list(shape.size)} m"
    elif isinstance(shape, Sphere):
        pr = Prim("sphere", (shape.radius,), np.eye(3), center)
        what = f"sphere r = {shape.radius:g} m"
    else:  # pragma: no cover - Scene refuses other shapes
        raise InputError(f"payload shape {type(shape).__name__} is not a box or a sphere")
    pr = pr.moved(base_R, base_p)
    k = _add_object(geom, "payload", joint, frame, pr)
    return Body("payload", joint, [pr], [k], f"payload {what}")


def _obstacles(scene: Scene, up: np.ndarray, planar: bool, geom) -> list[Body]:
    import coal
    import pinocchio as pin

    out = []
    if scene.floor is not None:
        pr = Prim("plane", (), z_to(up), up * scene.floor)
        go = pin.GeometryObject("floor", 0, 0, pin.SE3.Identity(),
                                coal.Halfspace(up, scene.floor))
        out.append(Body("floor", 0, [pr], [geom.addGeometryObject(go)], "scene floor",
                        obstacle=True))
    for o in scene.obstacles:
        c = np.zeros(3)
        c[:len(o.center)] = o.center
        R = rpy_matrix(getattr(o, "rpy", None))
        if isinstance(o, Box):
            half = np.full(3, PLANAR_SLAB)
            half[:len(o.size)] = 0.5 * np.asarray(o.size)
            pr = Prim("box", tuple(half), R, c)
        elif isinstance(o, Sphere):
            pr = Prim("sphere", (o.radius,), np.eye(3), c)
        else:
            pr = Prim("cylinder", (o.radius, 0.5 * o.length), R, c)
        k = _add_object(geom, o.name, 0, 0, pr)
        out.append(Body(o.name, 0, [pr], [k], f"scene {type(o).__name__.lower()}",
                        obstacle=True))
    return out
