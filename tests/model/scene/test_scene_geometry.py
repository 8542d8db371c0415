"""The scene's geometry against independent implementations: coal's distances, Pinocchio's
forward kinematics, and the mesh cover against the mesh it must contain."""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

coal = pytest.importorskip("coal")
pin = pytest.importorskip("pinocchio")

from strongarm.model.scene.cover import contains, fit_cover  # noqa: E402
from strongarm.model.scene.distance import distance_function, is_exact  # noqa: E402

KINDS = ("sphere", "capsule", "box", "cylinder", "plane")


def _coal_shape(kind, dims):
    if kind == "sphere":
        return coal.Sphere(dims[0])
    if kind == "capsule":
        return coal.Capsule(dims[0], 2 * dims[1])
    if kind == "box":
        return coal.Box(*(2 * np.asarray(dims)))
    if kind == "cylinder":
        return coal.Cylinder(dims[0], 2 * dims[1])
    return coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)  # z <= 0, as Prim("plane")


def _dims(kind, rng):
    if kind == "sphere":
        return (rng.uniform(0.02, 0.2),)
    if kind in ("capsule", "cylinder"):
        return (rng.uniform(0.02, 0.15), rng.uniform(0.02, 0.3))
    if kind == "box":
        return tuple(rng.uniform(0.02, 0.3, 3))
    return ()


def _pose(kind, rng):
    if kind == "plane":
        return np.eye(3), np.zeros(3)
    return Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3) * 0.3


def _sphere_cylinder_exact(pa, r, Rb, pb, radius, half_length):
    """Signed distance of a sphere and a cylinder (axis z, half-length), exactly: the
    cylinder's signed distance function at the sphere's centre, minus its radius."""
    p = Rb.T @ (pa - pb)
    a, b = np.hypot(p[0], p[1]) - radius, abs(p[2]) - half_length
    return min(max(a, b), 0.0) + np.hypot(max(a, 0.0), max(b, 0.0)) - r


PAIRS = [(a, b) for i, a in enumerate(KINDS) for b in KINDS[i:] if (a, b) != ("plane", "plane")]


@pytest.mark.parametrize("ka,kb", PAIRS)
def test_distance_against_coal(ka, kb):
    """Random poses, apart and penetrating: the exact pairs (sphere, capsule, plane) equal
    coal's signed distance (up to the 1e-6 m smoothing at zero); the others (box,
    cylinder) are never above it and, apart, within a few mm of it on most poses."""
    # crc32, not hash(): str hashes change from process to process
    rng = np.random.default_rng(zlib.crc32(f"{ka}-{kb}".encode()))
    req = coal.DistanceRequest()
    gaps = []
    for trial in range(120):
        if trial % 20 == 0:  # 6 shapes per kind, 20 poses each
            da, db = _dims(ka, rng), _dims(kb, rng)
            f = distance_function(ka, da, kb, db)
        (Ra, pa), (Rb, pb) = _pose(ka, rng), _pose(kb, rng)
        d = float(f(Ra, pa, Rb, pb))
        ref = coal.distance(_coal_shape(ka, da), coal.Transform3s(Ra, pa), _coal_shape(kb, db),
                            coal.Transform3s(Rb, pb), req, coal.DistanceResult())
        if (ka, kb) == ("sphere", "cylinder"):
            # coal's EPA is off by up to 7 cm deep inside a cylinder (measured): there
            # the reference is the exact signed distance, equal to coal's when apart
            exact = _sphere_cylinder_exact(pa, da[0], Rb, pb, *db)
            if ref > 0:
                assert exact == pytest.approx(ref, abs=1e-9)
            ref = exact
        if is_exact(ka, kb):
            assert d == pytest.approx(ref, abs=2e-6)
        else:
            assert d <= ref + 1e-6  # coal's GJK/EPA tolerance
        if ref > 0:
            gaps.append(ref - d)
    if not is_exact(ka, kb) and gaps:
        assert np.median(gaps) < 2e-3


def _mesh(robot_name: str, link: str):
    from strongarm.model.robots.urdf import example_robot_urdf

    path = str(example_robot_urdf(robot_name))
    share = path.split("example-robot-data")[0]
    model = pin.buildModelFromUrdf(path)
    geom = pin.buildGeomFromUrdf(model, path, pin.GeometryType.COLLISION, package_dirs=[share])
    go = next(g for g in geom.geometryObjects if g.name.startswith(link))
    g = go.geometry
    V = np.asarray(g.vertices(), float)
    T = np.array([[t[0], t[1], t[2]] for t in (g.tri_indices(i) for i in range(g.num_tris))])
    return V, T


@pytest.mark.parametrize("link", ["forearm_link", "wrist_1_link"])
def test_cover_contains_mesh(link):
    """Every vertex and points sampled on every face of the UR5's collision mesh lie in
    the union of the fitted capsules."""
    V, T = _mesh("ur5", link)
    prims = fit_cover(V, T)
    assert 1 <= len(prims) <= 3
    assert contains(prims, V).all()
    rng = np.random.default_rng(0)
    u = rng.uniform(size=(len(T), 20, 2))
    flip = u.sum(axis=2) > 1
    u[flip] = 1 - u[flip]  # uniform on each triangle
    a, b, c = (V[T[:, i]][:, None, :] for i in range(3))
    pts = a + u[..., :1] * (b - a) + u[..., 1:] * (c - a)
    assert contains(prims, pts.reshape(-1, 3)).all()
    # and it is a cover, not a balloon: its capsules are at most a few cm thicker
    extent = np.ptp(V, axis=0)
    assert max(p.dims[0] for p in prims) < 0.6 * np.linalg.norm(extent)


def test_cover_of_long_triangles():
    """A box-like link made of few long triangles: the cover still contains every face
    point (long triangles are subdivided before the triangles are grouped)."""
    # a 0.4 m long square tube, 0.05 m half width, 8 long triangles plus caps
    x = np.array([0.0, 0.4])
    sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * 0.05
    V = np.array([[xi, y, z] for xi in x for y, z in sq])
    T = []
    for k in range(4):
        a, b = k, (k + 1) % 4
        T += [[a, b, 4 + b], [a, 4 + b, 4 + a]]
    T += [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]]
    T = np.array(T)
    prims = fit_cover(V, T)
    rng = np.random.default_rng(1)
    u = rng.uniform(size=(len(T), 200, 2))
    flip = u.sum(axis=2) > 1
    u[flip] = 1 - u[flip]
    a, b, c = (V[T[:, i]][:, None, :] for i in range(3))
    pts = (a + u[..., :1] * (b - a) + u[..., 1:] * (c - a)).reshape(-1, 3)
    assert contains(prims, np.vstack([V, pts])).all()


def test_kinematics_match_pinocchio():
    """The symbolic joint poses equal pinocchio.forwardKinematics on random postures."""
    from strongarm.model.robots.urdf import example_robot
    from strongarm.model.scene.kinematics import joint_pose_function

    robot = example_robot("panda")
    model = robot.pinocchio_model(with_payload=False)
    data = model.createData()
    f = joint_pose_function(model)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-2, 2, robot.dof)
        pin.forwardKinematics(model, data, q)
        out = f(q)
        for i in range(model.njoints):
            assert np.allclose(np.asarray(out[2 * i]), data.oMi[i].rotation, atol=1e-12)
            assert np.allclose(np.asarray(out[2 * i + 1]).ravel(), data.oMi[i].translation,
                               atol=1e-12)
