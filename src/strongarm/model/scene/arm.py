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

import weakref
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import InputError
from .bodies import Body, coal_placement, obstacle_bodies, payload_body, planar_bodies, urdf_bodies
from .scene import Scene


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


def forget_geometry(robot, scene: Scene) -> None:
    """Drop what :func:`arm_geometry` keeps for ``robot`` in ``scene`` (a cache of worlds
    above it, the planning service's, bounds its memory so)."""
    per_robot = _CACHE.get(robot)
    if per_robot is not None:
        per_robot.pop(scene, None)


# ---------------------------------------------------------------------- building
def _build(robot, scene: Scene) -> ArmGeometry:
    from ..robots.planar import PlanarArm
    from ..robots.urdf import URDFRobot

    if isinstance(robot, PlanarArm):
        model, geom, bodies, links, notes = planar_bodies(robot, scene)
        planar, srdf = True, None
    elif isinstance(robot, URDFRobot):
        model, geom, bodies, links, notes, srdf = urdf_bodies(robot, scene)
        planar = False
    else:
        raise InputError(f"robot {robot.name!r} ({type(robot).__name__}) has no geometry for "
                         "a scene: use a URDFRobot or a built-in planar arm")
    _check_scene(scene, planar, links)
    up = _up(robot, scene)
    if scene.payload is not None:
        bodies.append(payload_body(robot, scene.payload, model, planar, geom))
    obstacles = obstacle_bodies(scene, up, planar, geom)
    arm = list(bodies)
    names = {b.name for b in arm} | set(links) | {b.name for b in obstacles}
    mount, skipped = _mount(scene, model, geom, links, bodies, obstacles, planar, notes)
    allow = _allowed(scene, names)
    unchecked = allow | skipped
    pairs = [(i, j) for i, body in enumerate(arm)
             if not (body.name in mount and body.name != "payload")
             for j, obs in enumerate(obstacles, start=len(arm))
             if (body.name, obs.name) not in unchecked]
    if scene.self_collision:
        pairs += _self_pairs(model, arm, allow, srdf, notes)
    else:
        notes.append("self-collision not checked")
    return ArmGeometry(model, geom, arm + obstacles, pairs, scene.margin, up, planar, scene,
                       notes, srdf)


def _check_scene(scene: Scene, planar: bool, links: dict) -> None:
    """Refuse what the arm's kind of scene cannot hold, naming the object."""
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
    for name, _w in scene.widths:
        if name not in links:
            raise InputError(f"scene widths names unknown link {name!r}; links: "
                             f"{sorted(links)}")


def _up(robot, scene: Scene) -> np.ndarray:
    """The world's up: against gravity (a scene with a floor needs gravity)."""
    g = np.asarray(robot.gravity, float)
    if not np.linalg.norm(g) > 0:
        if scene.floor is not None:
            raise InputError("scene floor: the robot has no gravity, so 'up' is undefined")
        return np.array([0.0, 0.0, 1.0])
    return -g / np.linalg.norm(g)


def _mount(scene: Scene, model, geom, links: dict, bodies: list[Body], obstacles: list[Body],
           planar: bool, notes: list[str]) -> tuple[set[str], set[tuple[str, str]]]:
    """The mount's links (never checked against obstacles) and the (first moving link,
    obstacle) pairs left unchecked: with the default mount, the floor and what the arm
    stands on, and what a first link can never reach; every other obstacle is checked."""
    if scene.mount is not None:
        for m in scene.mount:
            if m not in links:
                raise InputError(f"scene mount names unknown link {m!r}; links: "
                                 f"{sorted(links)}")
        return set(scene.mount), set()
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
    return mount, skipped


def _allowed(scene: Scene, names: set[str]) -> set[tuple[str, str]]:
    """The scene's allowed pairs, both ways round; an unknown name is refused."""
    allow = set()
    for a, b in scene.allow:
        for n in (a, b):
            if n not in names:
                raise InputError(f"scene allow names unknown body {n!r}; known: "
                                 f"{sorted(names)}")
        allow |= {(a, b), (b, a)}
    return allow


def _self_pairs(model, arm: list[Body], allow: set, srdf, notes: list[str]
                ) -> list[tuple[int, int]]:
    """The arm's own pairs two or more joints apart, less the allowed and the SRDF's."""
    srdf_pairs = _srdf_pairs(srdf) if srdf else set()
    depth = _depths(model)
    pairs, left_srdf = [], 0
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
    if left_srdf:
        notes.append(f"{left_srdf} pairs disabled by {Path(srdf).name}")
    return pairs


def _supports(geom, roots: list[Body], obstacles: list[Body], gap: float, planar: bool,
              firsts: list[Body]) -> set[str]:
    """Names of the obstacles the arm stands on: the floor, and those within ``gap`` (m)
    of a fixed body (of the base point, for a planar arm: within ``gap`` plus the first
    links' half width)."""
    import coal

    tf = coal_placement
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
                d = coal.distance(point, at, go.geometry, coal_placement(go),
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


