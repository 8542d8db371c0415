"""The bodies of an arm in a scene, each with two descriptions: the planner's convex
primitives and the certificate's geometry objects (coal). Links (a URDF's collision meshes,
reduced like the robot's model; a planar arm's capsules), the payload's shape and the
obstacles; :mod:`strongarm.model.scene.arm` pairs them."""

from __future__ import annotations

import math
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


def coal_placement(go):
    """A geometry object's placement (in its joint's frame) as coal's transform."""
    import coal

    M = go.placement
    return coal.Transform3s(np.asarray(M.rotation), np.asarray(M.translation))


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


def package_dirs(urdf: Path) -> list[str]:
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


def urdf_bodies(robot, scene: Scene):
    import pinocchio as pin

    path = Path(robot.urdf_path)
    full = pin.buildModelFromUrdf(str(path))
    try:
        geom_full = pin.buildGeomFromUrdf(full, str(path), pin.GeometryType.COLLISION,
                                          package_dirs=package_dirs(path))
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


def planar_bodies(robot, scene: Scene):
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


def payload_body(robot, shape, model, planar: bool, geom) -> Body:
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


def obstacle_bodies(scene: Scene, up: np.ndarray, planar: bool, geom) -> list[Body]:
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
