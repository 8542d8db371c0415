"""The world around the arm: a floor, obstacles, and which bodies may touch.

A :class:`Scene` is plain data, checked when it is made (sizes > 0, finite numbers,
consistent vector lengths) and again when it meets a robot
(:func:`strongarm.model.scene.arm.arm_geometry`: 3 numbers per vector for a URDF arm, 2 for a
built-in planar arm, known link names in ``mount``, ``allow`` and ``widths``). Every
error names the entry.

Coordinates are the robot's base frame (m, rad). The floor is the plane perpendicular to
gravity at height ``floor`` along -gravity; a planar arm's scene lives in its plane
(boxes are rectangles, spheres circles, the floor a line).
"""

from __future__ import annotations

import math
import reprlib
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from ...defaults import MAX_LENGTH_M, MAX_SCENE_OBJECTS
from ...errors import InputError

DEFAULT_MARGIN = 0.01  # m, clearance every checked body keeps
DEFAULT_WIDTH = 0.04  # m, capsule diameter of a link without collision geometry


def _vector(v, label: str, lengths: Sequence[int] = (2, 3)) -> tuple[float, ...]:
    if isinstance(v, str | bytes) or not isinstance(v, Iterable):
        raise InputError(f"{label} must be a list of {' or '.join(map(str, lengths))} numbers "
                         f"(m), got {_show(v)}")
    try:
        out = tuple(float(a) for a in v)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{label} must be numbers, got {_show(v)}") from None
    if len(out) not in lengths:
        raise InputError(f"{label} needs {' or '.join(map(str, lengths))} values, got "
                         f"{len(out)}")
    if not all(math.isfinite(a) for a in out):
        raise InputError(f"{label} must be finite, got {list(out)}")
    _bounded(out, label)
    return out


def _show(v) -> str:
    """A value for a message, shortened (a list of a million numbers is not printed)."""
    try:
        return reprlib.repr(v)
    except ValueError:  # an integer of more than 4300 digits
        return f"a {type(v).__name__}"


def _bounded(values: Sequence[float], label: str) -> None:
    """Lengths beyond MAX_LENGTH_M are typing errors, and their squares overflow in the
    distance computations (a 1e300 m box "penetrated by inf mm")."""
    for k, a in enumerate(values):
        if abs(a) > MAX_LENGTH_M:
            which = f"{label}[{k}]" if len(values) > 1 else label
            raise InputError(f"{which} = {a:.3g} m is beyond the {MAX_LENGTH_M:g} m a scene "
                             "may have (strongarm.defaults.MAX_LENGTH_M)")


def _positive(v, label: str) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{label} must be a number (m), got {_show(v)}") from None
    if isinstance(v, bool) or not (math.isfinite(x) and x > 0):
        raise InputError(f"{label} must be finite and > 0 m, got {_show(v)}")
    _bounded((x,), label)
    return x


def _angles(v, label: str) -> tuple[float, ...] | None:
    if v is None:
        return None
    if isinstance(v, int | float) and not isinstance(v, bool):
        v = (v,)
    return _vector(v, label, (1, 3))


@dataclass(frozen=True)
class Box:
    """A box obstacle (or the payload's shape): a rectangle for a planar arm.

    Parameters
    ----------
    center : sequence of float
        Centre (m), 3 values (2 for a planar arm).
    size : sequence of float
        Full edge lengths (m), > 0, as many as ``center``.
    rpy : sequence of float, optional
        Roll, pitch, yaw (rad) of the box axes; one angle (about the plane normal) for a
        planar arm. Default: aligned with the base frame.
    name : str, optional
        Name used in messages and in ``Scene.allow`` (default ``box1``, ``box2``, ...).
    """

    center: tuple[float, ...]
    size: tuple[float, ...]
    rpy: tuple[float, ...] | None = None
    name: str | None = None

    def __post_init__(self):
        c = _vector(self.center, "box center")
        s = _vector(self.size, "box size")
        if len(s) != len(c):
            raise InputError(f"box size has {len(s)} values, its center {len(c)}")
        if any(a <= 0 for a in s):
            raise InputError(f"box size must be > 0 m along every axis, got {list(s)}")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "size", s)
        object.__setattr__(self, "rpy", _angles(self.rpy, "box rpy"))

    @property
    def dim(self) -> int:
        """2 (planar) or 3."""
        return len(self.center)


@dataclass(frozen=True)
class Sphere:
    """A sphere obstacle (or the payload's shape): a circle for a planar arm.

    Parameters
    ----------
    center : sequence of float
        Centre (m), 3 values (2 for a planar arm).
    radius : float
        Radius (m), > 0.
    name : str, optional
        Name (default ``sphere1``, ...).
    """

    center: tuple[float, ...]
    radius: float
    name: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "center", _vector(self.center, "sphere center"))
        object.__setattr__(self, "radius", _positive(self.radius, "sphere radius"))

    @property
    def dim(self) -> int:
        """2 (planar) or 3."""
        return len(self.center)


@dataclass(frozen=True)
class Cylinder:
    """A cylinder obstacle, its axis along z unless ``rpy`` turns it (URDF arms only).

    Parameters
    ----------
    center : sequence of float
        Centre (m), 3 values.
    radius : float
        Radius (m), > 0.
    length : float
        Length along its axis (m), > 0.
    rpy : sequence of float, optional
        Roll, pitch, yaw (rad).
    name : str, optional
        Name (default ``cylinder1``, ...).
    """

    center: tuple[float, ...]
    radius: float
    length: float
    rpy: tuple[float, ...] | None = None
    name: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "center", _vector(self.center, "cylinder center", (3,)))
        object.__setattr__(self, "radius", _positive(self.radius, "cylinder radius"))
        object.__setattr__(self, "length", _positive(self.length, "cylinder length"))
        object.__setattr__(self, "rpy", _angles(self.rpy, "cylinder rpy"))

    @property
    def dim(self) -> int:
        """Always 3."""
        return 3


def _named(items, kind: str, cls) -> tuple:
    out = []
    for i, item in enumerate(items or (), start=1):
        if not isinstance(item, cls):
            raise InputError(f"scene {kind}s[{i}] must be a strongarm.{cls.__name__}, got "
                             f"{type(item).__name__}")
        if item.name is None:
            item = type(item)(**{**vars(item), "name": f"{kind}{i}"})
        out.append(item)
    return tuple(out)


@dataclass(frozen=True)
class Scene:
    """What surrounds the arm, and what the arm's own bodies may touch.

    Parameters
    ----------
    floor : float, optional
        Height (m, base frame, along -gravity) of the plane under the arm; None: no floor.
    margin : float
        Clearance (m, >= 0) every checked body keeps from the scene and from the arm's
        other bodies; default 0.01.
    mount : sequence of str, optional
        Links that stand on the scene and are not checked against it. Default: the
        fixed root link; the first moving links are then checked against every obstacle
        but the floor and those within 1 cm of the margin from the root (what the arm
        stands on, e.g. a pedestal).
    allow : sequence of (str, str)
        Pairs never checked (links, ``"payload"``, obstacle names or ``"floor"``).
    boxes, spheres, cylinders : sequence of Box, Sphere, Cylinder
        Obstacles (base frame).
    payload : Box or Sphere, optional
        The carried part's shape, placed at the payload's frame and offset (its ``center``
        is relative to that point, its ``rpy`` to the frame's axes); it counts like a link.
    self_collision : bool
        Check the arm's bodies against each other (links two or more joints apart, minus
        the pairs its SRDF disables and ``allow``); default True.
    width : float
        Diameter (m) of the capsule along a link that has no collision geometry (the
        built-in planar arms, URDF links without ``<collision>``); default 0.04.
    widths : mapping of str to float, optional
        That diameter per link name.

    Raises
    ------
    InputError
        For negative or zero sizes, NaN, vectors of mixed lengths or duplicate names.

    See Also
    --------
    strongarm.read_moveit_scene : a scene from a MoveIt PlanningScene (YAML), in the files
        layer since model/ parses no file format.
    """

    floor: float | None = None
    margin: float = DEFAULT_MARGIN
    mount: tuple[str, ...] | None = None
    allow: tuple[tuple[str, str], ...] = ()
    boxes: tuple[Box, ...] = ()
    spheres: tuple[Sphere, ...] = ()
    cylinders: tuple[Cylinder, ...] = ()
    payload: Box | Sphere | None = None
    self_collision: bool = True
    width: float = DEFAULT_WIDTH
    widths: tuple[tuple[str, float], ...] | Mapping[str, float] = field(default=())

    def __post_init__(self):
        if self.floor is not None:
            try:
                f = float(self.floor)
            except (TypeError, ValueError, OverflowError):
                raise InputError(f"scene floor must be a height in m, got "
                                 f"{_show(self.floor)}") from None
            if isinstance(self.floor, bool) or not math.isfinite(f):
                raise InputError(f"scene floor must be a finite height (m), got "
                                 f"{_show(self.floor)}")
            _bounded((f,), "scene floor")
            object.__setattr__(self, "floor", f)
        try:
            margin = float(self.margin)
        except (TypeError, ValueError, OverflowError):
            raise InputError(f"scene margin must be a distance in m, got "
                             f"{_show(self.margin)}") from None
        if isinstance(self.margin, bool) or not (math.isfinite(margin) and margin >= 0):
            raise InputError(f"scene margin must be finite and >= 0 m, got "
                             f"{_show(self.margin)}")
        _bounded((margin,), "scene margin")
        object.__setattr__(self, "margin", margin)
        if self.mount is not None:
            if isinstance(self.mount, str):
                raise InputError(f"scene mount must be a list of link names, got "
                                 f"{_show(self.mount)}")
            object.__setattr__(self, "mount", tuple(str(m) for m in self.mount))
        pairs = []
        for i, p in enumerate(self.allow or (), start=1):
            if isinstance(p, str) or len(tuple(p)) != 2:
                raise InputError(f"scene allow[{i}] must be a pair of names, got {_show(p)}")
            pairs.append(tuple(str(a) for a in p))
        object.__setattr__(self, "allow", tuple(pairs))
        count = sum(len(tuple(k or ())) for k in (self.boxes, self.spheres, self.cylinders))
        if count > MAX_SCENE_OBJECTS:  # the clearance check's pairs grow with it
            raise InputError(f"scene has {count:,} obstacles, more than the "
                             f"{MAX_SCENE_OBJECTS:,} a scene may have "
                             "(strongarm.defaults.MAX_SCENE_OBJECTS)")
        object.__setattr__(self, "boxes", _named(self.boxes, "box", Box))
        object.__setattr__(self, "spheres", _named(self.spheres, "sphere", Sphere))
        object.__setattr__(self, "cylinders", _named(self.cylinders, "cylinder", Cylinder))
        names = [o.name for o in self.obstacles]
        dup = sorted(n for n, c in Counter(names).items() if c > 1)  # linear: 10,000 boxes
        if dup:
            raise InputError(f"scene obstacle names must be unique, {dup} repeat")
        if "floor" in names or "payload" in names:
            raise InputError("scene obstacles may not be named 'floor' or 'payload'")
        dims = {o.dim for o in self.obstacles}
        if len(dims) > 1:
            raise InputError("scene obstacles mix 2-value (planar) and 3-value vectors: "
                             + ", ".join(f"{o.name} has {o.dim}" for o in self.obstacles))
        if self.payload is not None and not isinstance(self.payload, Box | Sphere):
            raise InputError(f"scene payload shape must be a Box or a Sphere, got "
                             f"{type(self.payload).__name__}")
        if not isinstance(self.self_collision, bool):
            raise InputError(f"scene self_collision must be true or false, got "
                             f"{_show(self.self_collision)}")
        object.__setattr__(self, "width", _positive(self.width, "scene width"))
        widths = self.widths.items() if isinstance(self.widths, Mapping) else self.widths
        object.__setattr__(self, "widths", tuple(sorted(
            (str(k), _positive(v, f"scene widths[{k!r}]")) for k, v in widths)))

    @property
    def obstacles(self) -> tuple:
        """Every box, sphere and cylinder, in that order."""
        return (*self.boxes, *self.spheres, *self.cylinders)

    @property
    def dim(self) -> int | None:
        """2 or 3 if the obstacles or the payload shape say it, else None."""
        for o in (*self.obstacles, self.payload):
            if o is not None:
                return o.dim
        return None

    def width_of(self, link: str) -> float:
        """Capsule diameter (m) of ``link`` when it has no collision geometry.

        Parameters
        ----------
        link : str
            Link name.
        """
        return dict(self.widths).get(link, self.width)

    def to_dict(self) -> dict:
        """JSON-ready form (m, rad)."""
        def shape(o):
            d = {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(o).items()
                 if v is not None}
            d["shape"] = type(o).__name__.lower()
            return d

        return {"floor_m": self.floor, "margin_m": self.margin,
                "mount": None if self.mount is None else list(self.mount),
                "allow": [list(p) for p in self.allow],
                "obstacles": [shape(o) for o in self.obstacles],
                "payload_shape": None if self.payload is None else shape(self.payload),
                "self_collision": self.self_collision, "width_m": self.width,
                "widths_m": dict(self.widths)}

    @classmethod
    def from_dict(cls, d: Mapping, where: str = "[scene]", payload=None) -> Scene:
        """A scene from a spec's ``[scene]`` table (errors name ``where`` and the entry).

        Parameters
        ----------
        d : mapping
            Keys ``floor``, ``margin``, ``mount``, ``allow``, ``boxes``, ``spheres``,
            ``cylinders``, ``self_collision``, ``width``, ``widths``.
        where : str
            Prefix of error messages.
        payload : Box or Sphere, optional
            The payload's shape.

        Returns
        -------
        Scene
        """
        if not isinstance(d, Mapping):
            raise InputError(f"{where} must be a table, got {_show(d)}")
        keys = {"floor", "margin", "mount", "allow", "boxes", "spheres", "cylinders",
                "self_collision", "width", "widths"}
        unknown = set(d) - keys
        if unknown:
            raise InputError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: "
                             f"{sorted(keys)}")
        kinds = {"boxes": (Box, {"center", "size", "rpy", "name"}),
                 "spheres": (Sphere, {"center", "radius", "name"}),
                 "cylinders": (Cylinder, {"center", "radius", "length", "rpy", "name"})}
        args = {k: v for k, v in d.items() if k not in kinds}
        for key, (cls_, allowed) in kinds.items():
            items = d.get(key, [])
            if not isinstance(items, list):
                raise InputError(f"{where} {key} must be an array of tables ([[scene.{key}]])")
            made = []
            for i, item in enumerate(items, start=1):
                label = f"{where} {key}[{i}]"
                if not isinstance(item, Mapping):
                    raise InputError(f"{label} must be a table, got {_show(item)}")
                bad = set(item) - allowed
                if bad:
                    raise InputError(f"{label}: unknown key(s) {sorted(bad)}; allowed: "
                                     f"{sorted(allowed)}")
                need = allowed - {"rpy", "name"}
                missing = need - set(item)
                if missing:
                    raise InputError(f"{label}: missing {sorted(missing)}")
                try:
                    made.append(cls_(**item))
                except InputError as err:
                    raise InputError(f"{label}: {err}") from None
            args[key] = tuple(made)
        if "widths" in args and not isinstance(args["widths"], Mapping):
            raise InputError(f"{where} widths must be a table of link = diameter (m)")
        try:
            return cls(payload=payload, **args)
        except InputError as err:
            raise InputError(f"{where}: {err}") from None


def payload_shape(d, where: str = "[robot.payload] shape") -> Box | Sphere:
    """The payload's shape from ``{ box = [sx, sy, sz] }`` or ``{ sphere = r }`` (m).

    Parameters
    ----------
    d : mapping
        One key, ``box`` (full edge lengths) or ``sphere`` (radius), and optionally
        ``center`` (m) and ``rpy`` (rad) relative to the payload frame and offset.
    where : str
        Prefix of error messages.

    Returns
    -------
    Box or Sphere
    """
    if not isinstance(d, Mapping):
        raise InputError(f"{where} must be a table: {{ box = [sx, sy, sz] }} or "
                         f"{{ sphere = r }} (m), got {_show(d)}")
    kinds = [k for k in ("box", "sphere") if k in d]
    bad = set(d) - {"box", "sphere", "center", "rpy"}
    if bad or len(kinds) != 1:
        raise InputError(f"{where}: give exactly one of box = [sx, sy, sz] or sphere = r (m), "
                         f"optionally center and rpy; got keys {sorted(d)}")
    try:
        if kinds[0] == "box":
            size = d["box"]
            n = len(size) if isinstance(size, list) else 3
            return Box(d.get("center", (0.0,) * n), size, d.get("rpy"), name="payload")
        if "rpy" in d:
            raise InputError("a sphere has no rpy")
        return Sphere(d.get("center", (0.0, 0.0, 0.0)), d["sphere"], name="payload")
    except InputError as err:
        raise InputError(f"{where}: {err}") from None
