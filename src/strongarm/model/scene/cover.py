"""A few capsules that contain a triangle mesh: the planner's model of a mesh link.

The mesh's triangles are split into k groups (k-means on their centres, k = 1 ..
``max_parts``); each group gets the capsule of least volume that contains its triangles'
vertices, searched over the axis direction (principal and coordinate axes, then
Nelder-Mead), its line through the centre of the smallest circle about the projected
vertices (Badoiu-Clarkson) and its radius and end points computed *exactly* from the
vertices. A capsule is convex, so containing a triangle's three vertices it contains the
triangle: the union contains the whole surface, whatever the search found. The k with
the least total volume (each extra capsule must save 10 %) wins.

Fits are cached under ``$STRONGARM_CACHE/covers`` (default ``~/.cache/strongarm/covers``),
named by the SHA-256 of the mesh file's content, its scale and this algorithm's version;
the fits of the ``example-robot-data`` arms' meshes ship in ``covers/`` beside this file
(made by the same function: ``python -m strongarm.model.scene.shipped ur5 panda ...``).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from .primitives import Prim, z_to

VERSION = 2  # bump when the fit changes: old cache entries are then ignored
MAX_PARTS = 3
PAD = 1e-6  # m added to every radius: round-off of the containment
EDGE = 0.02  # m: longest triangle edge when grouping triangles
PART_COST = 0.15  # an extra capsule must cut the cover's mean stand-off by 15 %


SHIPPED = Path(__file__).parent / "covers"  # fits of example-robot-data's meshes


def cache_dir() -> Path:
    """Folder of the cached fits."""
    root = Path(os.environ.get("STRONGARM_CACHE", Path.home() / ".cache" / "strongarm"))
    return root / "covers"


# ---------------------------------------------------------------------- one capsule
def _basis(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    e1 = np.cross(u, [1.0, 0.0, 0.0])
    if np.linalg.norm(e1) < 0.5:
        e1 = np.cross(u, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(u, e1)


def _circle_centre(xy: np.ndarray, rounds: int = 30) -> np.ndarray:
    """Approximate centre of the smallest circle containing 2-D points (Badoiu-Clarkson;
    the radius is then measured exactly, so only tightness depends on it)."""
    c = 0.5 * (xy.min(axis=0) + xy.max(axis=0))
    for i in range(1, rounds + 1):
        far = xy[np.argmax(np.sum((xy - c) ** 2, axis=1))]
        c = c + (far - c) / (i + 1)
    return c


def _capsule(P: np.ndarray, u: np.ndarray, c: np.ndarray
             ) -> tuple[float, np.ndarray, np.ndarray, float]:
    """The capsule of axis u through point c containing the points P, its radius and
    end points computed from them: (volume, end a, end b, radius)."""
    u = u / np.linalg.norm(u)
    d = P - c
    t = d @ u
    rho2 = np.sum(d * d, axis=1) - t * t
    r = math.sqrt(max(float(rho2.max()), 0.0)) + PAD
    s = np.sqrt(np.maximum(r * r - rho2, 0.0))
    lo, hi = float(np.min(t + s)), float(np.max(t - s))  # the segment must span [lo, hi]
    if lo > hi:  # a sphere about a point of the axis suffices
        lo = hi = 0.5 * (lo + hi)
    a, b = c + lo * u, c + hi * u
    return math.pi * r * r * (hi - lo) + 4.0 / 3.0 * math.pi * r ** 3, a, b, r


def _cylinder(P: np.ndarray, u: np.ndarray, c: np.ndarray) -> tuple[float, Prim]:
    """The cylinder of axis u through point c containing the points P."""
    u = u / np.linalg.norm(u)
    d = P - c
    t = d @ u
    r = math.sqrt(max(float(np.max(np.sum(d * d, axis=1) - t * t)), 0.0)) + PAD
    lo, hi = float(t.min()) - PAD, float(t.max()) + PAD
    return (math.pi * r * r * (hi - lo),
            Prim("cylinder", (r, 0.5 * (hi - lo)), z_to(u), c + 0.5 * (lo + hi) * u))


def _volume(kind: str, P, u, c) -> float:
    return _capsule(P, u, c)[0] if kind == "capsule" else _cylinder(P, u, c)[0]


def _along(P: np.ndarray, u: np.ndarray, kind: str = "capsule") -> tuple[float, np.ndarray]:
    """Volume of the capsule (cylinder) of axis u about P's projected smallest circle,
    and the point it passes through."""
    u = u / np.linalg.norm(u)
    e1, e2 = _basis(u)
    cc = _circle_centre(np.stack([P @ e1, P @ e2], axis=1))
    c = cc[0] * e1 + cc[1] * e2
    return _volume(kind, P, u, c), c


def _direction(theta: float, phi: float) -> np.ndarray:
    return np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi),
                     math.cos(theta)])


def _hull(P: np.ndarray) -> np.ndarray:
    """The vertices of the convex hull of points P (a convex set containing them contains
    all of P)."""
    P = np.asarray(P, float)
    if P.shape[0] >= 5:
        try:
            from scipy.spatial import ConvexHull

            return P[ConvexHull(P).vertices]  # a convex set containing these contains all
        except Exception:  # flat or degenerate point sets: keep them all
            pass
    return P


def fit_prim(P: np.ndarray, kind: str = "capsule", refine: bool = True) -> tuple[float, Prim]:
    """The capsule or cylinder (volume m^3, :class:`Prim`) of least volume found that
    contains the points ``P`` (n x 3; best their hull's vertices, :func:`_hull`): the
    best of the coordinate and principal axes, then (``refine``) Nelder-Mead over the
    axis direction and the point it passes through. Radius and extent are always
    measured from the points."""
    P = np.asarray(P, float)
    cands = list(np.eye(3))
    if P.shape[0] >= 3:
        cands += list(np.linalg.svd(P - P.mean(axis=0), full_matrices=False)[2])
    vol, c, u = min(((*_along(P, u, kind), u) for u in cands), key=lambda r: r[0])
    if refine:
        from scipy.optimize import minimize

        th0, ph0 = math.acos(float(np.clip(u[2], -1, 1))), math.atan2(u[1], u[0])

        def f(a):
            return _volume(kind, P, _direction(a[0], a[1]), a[2:])

        res = minimize(f, np.r_[th0, ph0, c], method="Nelder-Mead",
                       options={"xatol": 1e-5, "fatol": 1e-10, "maxiter": 600})
        if res.fun < vol:
            u, c = _direction(res.x[0], res.x[1]), res.x[2:]
    if kind == "cylinder":
        return _cylinder(P, u, c)
    vol, a, b, r = _capsule(P, u, c)
    return vol, Prim.capsule(a, b, r)


def fit_capsule(P: np.ndarray, refine: bool = True) -> tuple[float, Prim]:
    """:func:`fit_prim` with a capsule."""
    return fit_prim(P, "capsule", refine)


def _fit_part(P: np.ndarray, refine: bool = True) -> Prim:
    """The capsule fitted to P (capsules, not cylinders: their distances are exact and
    ten times cheaper in the NLP, :mod:`strongarm.model.scene.distance`)."""
    return fit_prim(P, "capsule", refine)[1]


# ---------------------------------------------------------------------- a cover
def fit_cover(vertices: np.ndarray, triangles: np.ndarray, max_parts: int = MAX_PARTS
              ) -> list[Prim]:
    """Capsules whose union contains the triangle mesh (see the module docstring).

    Parameters
    ----------
    vertices : ndarray
        (n, 3) vertex positions (m).
    triangles : ndarray
        (m, 3) vertex indices.
    max_parts : int
        Most capsules.

    Returns
    -------
    list of Prim
        Capsules (or spheres) in the mesh's frame.
    """
    tri = subdivide(np.asarray(vertices, float), np.asarray(triangles, int))
    pts = _hull(tri.reshape(-1, 3))
    one = _fit_part(pts)
    best, best_cost = [one], _slack([one], [pts])
    # cut the mesh across the single primitive's axis (link housings sit at the ends)
    t = tri.mean(axis=1) @ one.R[:, 2]
    lo, hi = float(t.min()), float(t.max())
    grid = np.linspace(lo, hi, int(np.clip((hi - lo) / EDGE, 4, 24)) + 1)[1:-1]

    def groups_of(cut):
        labels = np.searchsorted(np.asarray(cut), t)
        return [_hull(tri[labels == j].reshape(-1, 3)) for j in range(len(cut) + 1)
                if np.any(labels == j)]

    def cost(prims, groups):
        return _slack(prims, groups) * (1.0 + PART_COST * (len(prims) - 1))

    def trial(cut):
        groups = groups_of(cut)
        if len(groups) != len(cut) + 1 or min(len(g) for g in groups) < 4:
            return math.inf
        return cost([_fit_part(g, False) for g in groups], groups)

    singles = sorted((trial((c,)), c) for c in grid) if max_parts >= 2 else []
    trials = list(singles)
    if max_parts >= 3 and singles:
        mid = 0.5 * (lo + hi)
        low = [c for _, c in singles if c < mid][:4]
        high = [c for _, c in singles if c >= mid][:4]
        trials += [(trial((a, b)), (a, b)) for a in low for b in high]
    for _, cut in sorted((c, k if isinstance(k, tuple) else (k,)) for c, k in trials)[:2]:
        groups = groups_of(cut)
        prims = [_fit_part(g) for g in groups]
        c = cost(prims, groups)
        if c < best_cost:
            best, best_cost = prims, c
    return best


def subdivide(vertices: np.ndarray, triangles: np.ndarray, longest: float = EDGE
              ) -> np.ndarray:
    """The mesh's triangles, each halved across its longest edge until no edge is longer
    than ``longest`` (m): (m', 3, 3) corner coordinates. The halves tile the original
    triangles, so a cover of their corners' groups covers the surface; without this, one
    long triangle would tie a capsule to both ends of a link."""
    T = np.asarray(triangles, int).reshape(-1, 3)
    tri = np.asarray(vertices, float)[T] if T.size else \
        np.repeat(np.asarray(vertices, float)[:, None, :], 3, axis=1)
    for _ in range(40):
        edges = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2)  # edge i: i -> i+1
        k = np.argmax(edges, axis=1)
        long_ = edges[np.arange(len(tri)), k] > longest
        if not np.any(long_):
            break
        t, kk = tri[long_], k[long_]
        idx = np.arange(len(t))
        a, b, c = t[idx, kk], t[idx, (kk + 1) % 3], t[idx, (kk + 2) % 3]
        m = 0.5 * (a + b)
        tri = np.concatenate([tri[~long_], np.stack([a, m, c], axis=1),
                              np.stack([m, b, c], axis=1)])
    return tri


def _slack(prims: list[Prim], groups: list[np.ndarray]) -> float:
    """Mean depth (m) of the groups' hull vertices inside their primitive: how far the
    cover stands off the mesh."""
    gaps = [-inside_distance(pr, g) for pr, g in zip(prims, groups, strict=True)]
    return float(np.mean(np.concatenate(gaps)))


def inside_distance(pr: Prim, P: np.ndarray) -> np.ndarray:
    """Signed distance (m) of points P (n x 3) to a capsule, sphere or cylinder (exact
    outside a sphere or capsule and inside all three; a lower bound outside a cylinder's
    rim), in the primitive's parent frame."""
    if pr.kind == "sphere":
        return np.linalg.norm(P - pr.p, axis=1) - pr.dims[0]
    u = pr.R[:, 2]
    t = (P - pr.p) @ u
    if pr.kind == "capsule":
        tc = np.clip(t, -pr.dims[1], pr.dims[1])
        return np.linalg.norm(P - (pr.p + tc[:, None] * u), axis=1) - pr.dims[0]
    rho = np.linalg.norm(P - pr.p - t[:, None] * u, axis=1)
    return np.maximum(rho - pr.dims[0], np.abs(t) - pr.dims[1])


def contains(prims: list[Prim], points: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Whether each point (n x 3) lies in the union of ``prims`` (capsules, spheres,
    cylinders)."""
    P = np.atleast_2d(np.asarray(points, float))
    inside = np.zeros(len(P), dtype=bool)
    for pr in prims:
        inside |= inside_distance(pr, P) <= tol
    return inside


def mesh_key(path: str, scale) -> str:
    """Cache key of a mesh file: SHA-256 of its bytes, its scale and :data:`VERSION`."""
    h = hashlib.sha256(Path(path).read_bytes())
    h.update(np.asarray(scale, float).tobytes())
    h.update(f"cover-v{VERSION}-parts{MAX_PARTS}".encode())
    return h.hexdigest()[:32]


def cached_cover(path: str, scale, vertices: np.ndarray, triangles: np.ndarray) -> list[Prim]:
    """:func:`fit_cover` of a mesh file, from the cache when it was fitted before.

    Parameters
    ----------
    path : str
        The mesh file (its content names the cache entry).
    scale : sequence of float
        The mesh scale the vertices already include.
    vertices, triangles : ndarray
        The mesh as loaded (scaled).
    """
    try:
        key = mesh_key(path, scale)
    except OSError:
        return fit_cover(vertices, triangles)
    file = cache_dir() / f"{key}.json"
    for known in (SHIPPED / f"{key}.json", file):  # the example robots' fits ship as data
        try:
            return [Prim.from_dict(d) for d in json.loads(known.read_text())["prims"]]
        except (OSError, ValueError, KeyError, TypeError):
            pass
    prims = fit_cover(vertices, triangles)
    try:
        file.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=file.parent, delete=False,
                                         suffix=".tmp") as f:
            json.dump({"mesh": str(path), "prims": [p.to_dict() for p in prims]}, f)
        os.replace(f.name, file)
    except OSError:
        pass  # a read-only cache only costs a refit next time
    return prims

