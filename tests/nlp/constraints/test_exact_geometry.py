"""The planner's clearance rows of a URDF arm against coal on the URDF's meshes (issue 26).

What is compared with what:

* **planner**: ``MeshClearance(robot, scene).distances(q)`` (strongarm.nlp.constraints.clearance, on
  strongarm.model.scene.exact.PairDistances: hulls of convex meshes, meshes of non-convex
  ones while apart, a broad phase), one value per body pair of
  ``ArmGeometry.pairs``;
* **reference**: ``tests/mesh_reference.py`` -- the URDF's collision geometry built here
  with Pinocchio (``pin.buildModelFromUrdf``, ``pin.buildGeomFromUrdf(..., COLLISION)``,
  ``pin.buildReducedModel`` with the locked joints at their positions), the obstacles
  built here as coal shapes from the scene's numbers, and ``coal.distance`` on the meshes
  themselves (BVH models: exact triangle distances); a body pair's distance is the
  smallest over its objects' pairs, matched to the planner's rows by body name
  (``ArmGeometry.pair_names``).

The property: wherever coal puts a pair's meshes 0 to 50 mm apart, the planner's value is
never above coal's and within 3 mm of it; where they are in contact -- touching by coal, or
one body wholly inside the other (coal's mesh distance is then the positive distance
between the surfaces; told by ray parity on the closed meshes) -- the planner's is <= 0.
Cases: random postures of the UR5, the Panda and the Unitree Z1 in a floor with a box, a
sphere and a cylinder in reach, self-collision on; and the Z1 holding a small part between
its jaws, inside its gripper mesh's convex hull. Further: postures the posture checks must
accept or refuse, and the distances' gradients against finite differences.
"""

from __future__ import annotations

import functools
import zlib

import numpy as np
import pytest
from locations import EXAMPLES

coal = pytest.importorskip("coal")
pin = pytest.importorskip("pinocchio")

from mesh_reference import MeshReference, scene_obstacles  # noqa: E402

import strongarm as sa  # noqa: E402
from strongarm.certify.clearance import check_postures  # noqa: E402
from strongarm.errors import InputError  # noqa: E402
from strongarm.model.robots.urdf import URDFRobot, example_robot_urdf  # noqa: E402
from strongarm.nlp.constraints.clearance import MeshClearance  # noqa: E402

NEAR = 0.05  # m: the pairs the property is about: coal puts them 0 to 50 mm apart
CLOSE = 0.003  # m: the planner's value within this of coal's there
ABOVE = 1e-6  # m: coal's GJK tolerance on curved shapes (both sides ask for 1e-9)


def _z1() -> URDFRobot:
    path = example_robot_urdf("ur5").parents[2] / "z1_description" / "urdf" / "z1.urdf"
    return URDFRobot(path, joints=[f"joint{i}" for i in range(1, 7)],
                     fixed_positions={"jointGripper": 0.0}, name="z1")


# Each arm in a floor and a box, a sphere and a cylinder inside its reach (base at the
# origin; UR5 reach 0.85 m, Panda 0.855 m, Z1 0.7 m), self-collision on (the default).
SCENES = {
    "ur5": sa.Scene(floor=-0.1, boxes=[sa.Box((0.45, 0.15, 0.1), (0.15, 0.3, 0.25),
                                              rpy=(0.0, 0.0, 0.4))],
                    spheres=[sa.Sphere((-0.3, 0.4, 0.45), 0.1)],
                    cylinders=[sa.Cylinder((0.0, -0.45, 0.25), 0.06, 0.6, rpy=(0.3, 0.0, 0.0))]),
    "panda": sa.Scene(floor=-0.05, boxes=[sa.Box((0.5, 0.1, 0.2), (0.15, 0.3, 0.25),
                                                 rpy=(0.0, 0.0, 0.4))],
                      spheres=[sa.Sphere((-0.2, 0.4, 0.6), 0.1)],
                      cylinders=[sa.Cylinder((0.2, -0.45, 0.35), 0.06, 0.6,
                                             rpy=(0.3, 0.0, 0.0))]),
    "z1": sa.Scene(floor=-0.05, boxes=[sa.Box((0.3, 0.05, 0.1), (0.1, 0.15, 0.15),
                                              rpy=(0.0, 0.0, 0.4))],
                   spheres=[sa.Sphere((-0.15, 0.25, 0.35), 0.06)],
                   cylinders=[sa.Cylinder((0.1, -0.3, 0.2), 0.04, 0.4, rpy=(0.3, 0.0, 0.0))]),
}
# The Z1 holding a part (a 5 mm sphere) between its jaws: a point in joint6's frame (m)
# that coal puts 10 mm from the gripperStator's mesh, inside that mesh's convex hull (the
# jaw's opening), against the gripperMover's jaw (allowed to touch it), at Z1_HOLD.
Z1_HOLD = (0.0, 1.2, -1.0, -0.2, 0.0, 0.0)
Z1_JAW = (0.1522, -0.0035, -0.0018)

# Postures per case: uniform in the URDF's joint limits (the Z1's gripper meshes have
# 66,000 triangles: fewer), or Z1_HOLD + N(0, 0.01 rad); and the least the property must
# see: pairs 0 to 50 mm apart, of how many body pairs, how many of them against obstacles
# (about half of what these seeds give).
POSTURES = {"ur5": 300, "panda": 300, "z1": 120, "z1-jaws": 40}
AT_LEAST = {"ur5": (200, 20, 80), "panda": (120, 25, 75), "z1": (250, 20, 30),
            "z1-jaws": (100, 4, 30)}


def _jaws_scene() -> sa.Scene:
    robot = _z1()
    ref = MeshReference(robot.urdf_path, robot.joint_names, robot.fixed_positions)
    ref.place(np.array(Z1_HOLD))
    centre = ref.data.oMi[robot.joint_names.index("joint6") + 1].act(np.array(Z1_JAW))
    return sa.Scene(floor=-0.05, spheres=[sa.Sphere(tuple(centre), 0.005, name="part")],
                    allow=[("gripperMover", "part")])


@functools.cache
def _case(name: str):
    robot = {"ur5": lambda: sa.example_robot("ur5"), "panda": lambda: sa.example_robot("panda"),
             "z1": _z1, "z1-jaws": _z1}[name]()
    scene = _jaws_scene() if name == "z1-jaws" else SCENES[name]
    planner = MeshClearance(robot, scene)
    names = [planner.geometry.pair_names(k) for k in range(planner.n_rows)]
    ref = MeshReference(robot.urdf_path, robot.joint_names, robot.fixed_positions,
                        scene_obstacles(scene), width=scene.width)
    ref.set_pairs(names)
    return robot, scene, planner, ref, names


def _postures(name: str, ref: MeshReference, k: int) -> np.ndarray:
    """``k`` postures (crc32 seeds: the same in every process, unlike ``hash()``)."""
    rng = np.random.default_rng(zlib.crc32(f"exact-geometry-{name}".encode()))
    if name == "z1-jaws":
        return np.array(Z1_HOLD) + rng.normal(0.0, 0.01, (k, ref.model.nq))
    return rng.uniform(ref.model.lowerPositionLimit, ref.model.upperPositionLimit,
                       (k, ref.model.nq))


@functools.cache
def _planned(name: str):
    """The random postures and the planner's distances there."""
    robot, scene, planner, ref, names = _case(name)
    Q = _postures(name, ref, POSTURES[name])
    return Q, planner.distances(Q)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "panda", "z1", "z1-jaws"])
def test_planner_distances_against_coal_on_the_meshes(name):
    """Random postures of each arm in its scene: every body pair that coal's distance on
    the URDF's meshes puts 0 to 50 mm apart gets a planner's distance never above coal's
    and within 3 mm of it; every pair whose meshes touch gets a planner's distance <= 0.
    Enough pairs come that near for this to mean something (counted)."""
    robot, scene, planner, ref, names = _case(name)
    Q, P = _planned(name)
    # object pairs whose bounding spheres are over 100 mm apart are not measured by coal
    # (their sphere distance, > 100 mm, stands in): the property is about 0 to 50 mm
    C = ref.distances(Q, within=2 * NEAR)
    assert P.shape == C.shape == (len(Q), len(names))
    contact = C <= 0
    near = (C > 0) & (C <= NEAR)
    # meshes apart by coal yet one inside the other (coal measures surfaces): contact
    for k, p in zip(*np.nonzero(near), strict=True):
        if ref.contained(Q[k], p):
            near[k, p], contact[k, p] = False, True
    n_near, kinds = int(near.sum()), {names[p] for p in np.nonzero(near)[1]}
    obstacle = sum(int(near[:, p].sum()) for p, (_a, b) in enumerate(names)
                   if b == "floor" or b in {o.name for o in scene.obstacles})
    least = AT_LEAST[name]
    assert n_near >= least[0] and len(kinds) >= least[1] and obstacle >= least[2], \
        f"{name}: only {n_near} pairs ({len(kinds)} body pairs, {obstacle} with obstacles) " \
        f"0 to {1000 * NEAR:g} mm apart"

    def worst(mask, err, what):
        kk, pp = np.nonzero(mask)
        order = np.argsort(-err[kk, pp])[:5]
        return f"{name}: {int(mask.sum())} of {n_near} pairs {what}; worst:\n" + "\n".join(
            f"  {names[pp[i]][0]} / {names[pp[i]][1]}: coal {1000 * C[kk[i], pp[i]]:.3f} mm, "
            f"planner {1000 * P[kk[i], pp[i]]:.3f} mm at q = "
            f"{np.round(Q[kk[i]], 4).tolist()}" for i in order)

    above = near & (P > C + ABOVE)
    assert not above.any(), worst(above, P - C, "above coal's distance")
    off = near & (C - P > CLOSE)
    assert not off.any(), worst(off, C - P, f"more than {1000 * CLOSE:g} mm below coal's")
    touching = contact & (P > ABOVE)
    assert not touching.any(), worst(touching, P, "in contact (coal: touching, or one "
                                     "inside the other), apart by the planner")


def test_z1_start_posture_is_accepted():
    """The Z1 at [-1.2, 0.6, -1.0, -0.2, 0, 0]: coal on the URDF's geometry puts link04 and
    link06 14.7 mm apart, the nearest pair; both posture checks accept it with the default
    10 mm margin (and the planner's distance there is coal's)."""
    robot = _z1()
    q = np.array([-1.2, 0.6, -1.0, -0.2, 0.0, 0.0])
    scene = sa.Scene(floor=-0.01)
    assert scene.margin == pytest.approx(0.01)
    planner = MeshClearance(robot, scene)
    names = [planner.geometry.pair_names(k) for k in range(planner.n_rows)]
    ref = MeshReference(robot.urdf_path, robot.joint_names, robot.fixed_positions,
                        scene_obstacles(scene), width=scene.width)
    ref.set_pairs(names)
    c = ref.distances(q)[0]
    k = int(np.argmin(c))
    assert names[k] == ("link04", "link06")
    assert c[k] == pytest.approx(0.0147, abs=5e-5)
    assert planner.distances(q)[0][k] == pytest.approx(c[k], abs=1e-6)
    task = sa.Task(q, q)
    planner.check_postures(task)
    check_postures(robot, scene, task)


def test_ur5_example_end_posture_with_wider_pedestal_is_accepted():
    """examples/ur5_payload.toml with the pedestal 0.18 m wide: at the end posture coal
    puts wrist_3_link 11.7 mm from the pedestal (margin 10 mm); both checks accept it."""
    import dataclasses

    spec = sa.load_spec(EXAMPLES / "ur5_payload.toml")
    (pedestal,) = spec.scene.boxes
    scene = dataclasses.replace(spec.scene, boxes=(dataclasses.replace(
        pedestal, size=(0.18, 0.18, 0.34)),))
    planner = MeshClearance(spec.robot, scene)
    names = [planner.geometry.pair_names(k) for k in range(planner.n_rows)]
    ref = MeshReference(spec.robot.urdf_path, spec.robot.joint_names,
                        spec.robot.fixed_positions, scene_obstacles(scene), width=scene.width)
    ref.set_pairs(names)
    c = ref.distances(spec.task.end_position)[0]
    k = int(np.argmin(c))
    assert names[k] == ("wrist_3_link", "pedestal")
    assert scene.margin < c[k] < scene.margin + 0.003
    planner.check_postures(spec.task)
    check_postures(spec.robot, scene, spec.task)


@pytest.mark.parametrize("gap", [0.004, -0.002])
def test_posture_closer_than_the_margin_is_refused(gap):
    """A Panda posture reaching down, the floor placed ``gap`` under the nearest body's
    lowest mesh vertex (a mesh's signed distance to a plane is its lowest vertex's
    height; coal's distance agrees while apart): with the 10 mm margin the planner's check
    refuses the posture and names that pair; 2 mm into the floor the certificate's check
    refuses it too, and 4 mm above it accepts it (it refuses contact only)."""
    robot = sa.example_robot("panda")
    q = np.array([0.3, 1.2, 0.0, -1.0, 1.0, 1.6, 0.8])  # the hand 34 mm below the rest
    probe = sa.Scene(floor=-1.0)
    geo = MeshClearance(robot, probe).geometry
    names = [geo.pair_names(k) for k in range(len(geo.pairs))]
    ref = MeshReference(robot.urdf_path, robot.joint_names, robot.fixed_positions,
                        scene_obstacles(probe), width=probe.width)
    ref.set_pairs(names)
    c = ref.distances(q)[0]
    k = min((r for r, (_a, b) in enumerate(names) if b == "floor"), key=lambda r: c[r])
    body = names[k][0]
    assert body == "panda_hand"
    T = ref.place(q)
    lowest = min(float(np.min(np.asarray(o.geometry.vertices()) @ T[i].getRotation()[2]
                              + T[i].getTranslation()[2]))
                 for i, o in enumerate(ref.gm.geometryObjects) if ref.body[i] == body)
    scene = sa.Scene(floor=lowest - gap)
    ref = MeshReference(robot.urdf_path, robot.joint_names, robot.fixed_positions,
                        scene_obstacles(scene), width=scene.width)
    ref.set_pairs(names)
    c = ref.distances(q)[0]
    if gap > 0:
        assert c[k] == pytest.approx(gap, abs=1e-9)
    else:
        assert c[k] < 0  # coal: touching (its depth on a mesh is not the vertex's)
    assert np.all(np.delete(c, k) > scene.margin), "another pair is nearer"
    task = sa.Task(q, q)
    with pytest.raises(InputError, match=rf"the start posture leaves {body} / floor "
                       rf"{1000 * gap:.1f} mm apart"):
        MeshClearance(robot, scene).check_postures(task)
    if gap < 0:
        with pytest.raises(InputError, match=rf"the start posture is in collision: {body} "
                           rf"and floor penetrate by {-1000 * gap:.3g} mm"):
            check_postures(robot, scene, task)
    else:
        check_postures(robot, scene, task)


def _pebble_in_upper_arm():
    """The UR5 at a posture, a 1 cm sphere ("pebble") wholly inside its upper arm's
    (non-convex) mesh -- the first point inside it (ray parity) along the mesh's longest
    axis through its box centre --, and the reference with that pair."""
    robot = sa.example_robot("ur5")
    q = np.array([0.0, -1.57, 0.0, -1.57, 0.0, 0.0])
    ref = MeshReference(robot.urdf_path, robot.joint_names, robot.fixed_positions)
    T = ref.place(q)
    i = ref.body.index("upper_arm_link")
    g = ref.gm.geometryObjects[i].geometry
    V = np.asarray(g.vertices(), float)
    lo, hi = V.min(axis=0), V.max(axis=0)
    axis = int(np.argmax(hi - lo))
    for s in np.linspace(-0.4, 0.4, 41):
        p = 0.5 * (lo + hi)
        p[axis] += s * (hi - lo)[axis]
        world = T[i].getRotation() @ p + T[i].getTranslation()
        if ref.inside(i, T[i], world):
            break
    scene = sa.Scene(spheres=[sa.Sphere(tuple(world), 0.01, name="pebble")],
                     self_collision=False)
    ref = MeshReference(robot.urdf_path, robot.joint_names, robot.fixed_positions,
                        scene_obstacles(scene))
    ref.set_pairs([("upper_arm_link", "pebble")])
    assert ref.contained(q, 0) and not ref.touching(q, 0)
    assert ref.distances(q)[0, 0] > 0.01  # coal: the surfaces are 17 mm apart (inside)
    return robot, q, scene


def test_obstacle_inside_a_mesh_is_contact_for_the_planner():
    """A pebble wholly inside the UR5's upper arm: no surfaces touch, so coal's mesh
    distance is positive, yet the bodies overlap. The planner's distance says contact
    (<= 0: the hull's signed distance) and its posture check refuses the posture."""
    robot, q, scene = _pebble_in_upper_arm()
    planner = MeshClearance(robot, scene)
    k = [planner.geometry.pair_names(r) for r in range(planner.n_rows)].index(
        ("upper_arm_link", "pebble"))
    assert planner.distances(q)[0, k] <= 0
    with pytest.raises(InputError, match="upper_arm_link / pebble"):
        planner.check_postures(sa.Task(q, q))


def test_obstacle_inside_a_mesh_is_refused_by_the_certificate():
    """The same pebble: the certificate's posture check refuses the posture as in
    collision (coal's surface distance alone reads it as apart; the certificate tests
    containment by ray parity, the planner by winding numbers)."""
    robot, q, scene = _pebble_in_upper_arm()
    with pytest.raises(InputError, match="in collision: upper_arm_link and pebble"):
        check_postures(robot, scene, sa.Task(q, q))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "panda", "z1"])
def test_gradients_against_finite_differences(name):
    """PairDistances.evaluate(Q, gradient=True) against central differences of its own
    values (h = 1e-5 rad), for pairs 2 to 50 mm apart at postures where the one-sided
    differences agree (the distance is smooth there): relative error < 1e-3, give or take
    1e-5 m/rad (on curved shapes GJK's witness points are good to ~sqrt(2 R tol) = 6 um
    for tol = 1e-9 m, R = 2 cm, and so is a gradient's rotational part: the Z1's
    cylinder / capsule pairs, gradients ~0.002 m/rad, are off by 5e-6 m/rad)."""
    robot, scene, planner, ref, names = _case(name)
    pd = planner.pairs
    Q, P = _planned(name)
    kk, pp = np.nonzero((P > 0.002) & (P <= NEAR))
    rng = np.random.default_rng(zlib.crc32(f"fd-{name}".encode()))
    pick = rng.permutation(kk.size)[:60]
    kk, pp = kk[pick], pp[pick]
    h, dof = 1e-5, robot.dof
    base = Q[kk]
    D0, G = pd.evaluate(base, gradient=True)
    step = np.eye(dof) * h
    plus = pd.evaluate((base[:, None, :] + step).reshape(-1, dof)).reshape(len(kk), dof, -1)
    minus = pd.evaluate((base[:, None, :] - step).reshape(-1, dof)).reshape(len(kk), dof, -1)
    checked, bad = 0, []
    for i, (k, p) in enumerate(zip(kk, pp, strict=True)):
        fwd = (plus[i, :, p] - D0[i, p]) / h
        bwd = (D0[i, p] - minus[i, :, p]) / h
        central = 0.5 * (fwd + bwd)
        scale = np.linalg.norm(central)
        if scale < 1e-3 or np.linalg.norm(fwd - bwd) > 1e-3 * scale:
            continue  # a kink (witness points or nearest objects switch): not smooth here
        checked += 1
        err = np.linalg.norm(G[i, p] - central) / scale
        if err >= 1e-3 + 1e-5 / scale:
            bad.append(f"{names[p]} at q = {np.round(Q[k], 4).tolist()}: analytic "
                       f"{np.round(G[i, p], 5).tolist()}, differences "
                       f"{np.round(central, 5).tolist()} (relative error {err:.2e})")
    assert checked >= 20, f"{name}: only {checked} smooth rows"
    assert not bad, f"{name}: {len(bad)} of {checked} gradients off:\n" + "\n".join(bad[:5])
