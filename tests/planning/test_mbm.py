"""MotionBenchMaker problems planned with default settings, and the plans checked on the
URDF's meshes without strongarm's scene code.

Posed as ``benchmarks/bench_mbm.py`` poses them: the example-robot-data Panda with its
fingers locked at 0.04 m (the requests' 0.065 m clamped to the URDF's limit), a 3 kg
payload at ``panda_hand_tcp``, the MoveIt scene and request of ``tests/data/mbm/``, margin 0
(the benchmark's meaning of collision-free), otherwise ``sa.solve``'s defaults.

What is compared with what: the planned trajectory (``result.trajectory.states``) on a
dense grid, against ``tests/mesh_reference.py`` -- the Panda's collision geometry built
here with Pinocchio (``buildGeomFromUrdf``, ``buildReducedModel`` with the fingers at
0.04 m), the scene's boxes and cylinders as coal shapes built here, coal's distance on the
meshes (BVH) and coal's collision test. The pairs: every moving link against every
obstacle but, for the first moving link, what the base stands on and what it cannot
reach; derived here and required to be
the planner's; the self pairs as ``ArmGeometry`` lists them (the SRDF's and the scene's
allowed pairs left out). Not used: ``strongarm.certify.clearance`` (the certificate) and
``strongarm.model.scene.exact`` (the planner's distances).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest
import yaml
from locations import DATA

coal = pytest.importorskip("coal")
pin = pytest.importorskip("pinocchio")

from mesh_reference import MeshReference, scene_obstacles  # noqa: E402

import strongarm as sa  # noqa: E402
from strongarm.certify.clearance import check_postures  # noqa: E402
from strongarm.errors import InputError  # noqa: E402
from strongarm.model.robots.planar import Payload  # noqa: E402
from strongarm.model.scene.arm import arm_geometry  # noqa: E402

MBM = DATA / "mbm"
FINGERS = {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}
SAMPLES = 4001  # grid of the check (a 1.3 s plan: every 0.33 ms)
TOL = 1e-9  # m


def _problem(scenario: str):
    """Robot (fingers at the request's 0.065 m clamped to 0.04 m), request, scene."""
    robot = sa.example_robot("panda", payload=Payload(3.0, frame="panda_hand_tcp"),
                             fixed_positions=FINGERS)
    folder = MBM / f"{scenario}_panda"
    req = sa.read_moveit_request(folder / "request0001.yaml", robot)
    robot = req.apply(robot)
    scene = sa.read_moveit_scene(folder / "scene0001.yaml", robot).scene
    return robot, req, dataclasses.replace(scene, margin=0.0)


def _request_postures(scenario: str, joints) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal positions of the arm's joints, read from the request's YAML here."""
    msg = yaml.safe_load((MBM / f"{scenario}_panda" / "request0001.yaml").read_text())
    js = msg["start_state"]["joint_state"]
    start = dict(zip(js["name"], js["position"], strict=True))
    goal = {c["joint_name"]: c["position"]
            for c in msg["goal_constraints"][0]["joint_constraints"]}
    return (np.array([float(start[j]) for j in joints]),
            np.array([float(goal[j]) for j in joints]))


def _reference(robot, scene):
    """The reference geometry with its pairs: arm vs obstacles derived here, self pairs as
    ArmGeometry lists them."""
    ref = MeshReference(robot.urdf_path, robot.joint_names, robot.fixed_positions,
                        scene_obstacles(scene), width=scene.width)
    obstacles = [o.name for o in scene.obstacles] + (["floor"] if scene.floor is not None
                                                       else [])
    model = ref.model
    links, firsts, roots = [], set(), []
    for i, o in enumerate(ref.gm.geometryObjects):
        if ref.body[i] in obstacles:
            continue
        j = int(o.parentJoint)
        if j == 0:
            roots.append(i)
        elif ref.body[i] not in links:
            links.append(ref.body[i])
            if int(model.parents[j]) == 0:
                firsts.add(ref.body[i])
    # the first moving links skip what the base stands on: the floor and the obstacles
    # within the margin + 1 cm of a fixed body (coal's distance at any posture, here)
    near = {"floor"}
    for i in roots:
        for k, name in enumerate(ref.body):
            if name in obstacles:
                a, b = ref.gm.geometryObjects[i], ref.gm.geometryObjects[k]
                r = coal.DistanceResult()
                d = coal.distance(
                    a.geometry, coal.Transform3s(a.placement.rotation, a.placement.translation),
                    b.geometry, coal.Transform3s(b.placement.rotation, b.placement.translation),
                    coal.DistanceRequest(), r)
                if d <= scene.margin + 0.01:
                    near.add(name)
    # and the obstacles a first link cannot reach: farther from its (fixed) joint origin
    # than its shapes' bounding-box radius about it + the margin + 5 cm
    far = set()
    for i, o in enumerate(ref.gm.geometryObjects):
        if ref.body[i] not in firsts:
            continue
        o.geometry.computeLocalAABB()
        lo, hi = np.asarray(o.geometry.aabb_local.min_), np.asarray(o.geometry.aabb_local.max_)
        C = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                      for z in (lo[2], hi[2])])
        reach = np.linalg.norm(C @ o.placement.rotation.T + o.placement.translation, axis=1)
        origin = model.jointPlacements[int(o.parentJoint)].translation
        for k, name in enumerate(ref.body):
            if name in obstacles:
                b = ref.gm.geometryObjects[k]
                d = coal.distance(
                    coal.Sphere(1e-9), coal.Transform3s(np.eye(3), origin),
                    b.geometry, coal.Transform3s(b.placement.rotation, b.placement.translation),
                    coal.DistanceRequest(), coal.DistanceResult())
                far.add((ref.body[i], name, bool(d > reach.max() + scene.margin + 0.05)))
    unreached = {(a, b) for a, b, f in far if f} - {(a, b) for a, b, f in far if not f}
    allow = {tuple(p) for p in scene.allow} | {tuple(reversed(p)) for p in scene.allow}
    mine = [(a, b) for a in links for b in obstacles
            if (a, b) not in allow and not (a in firsts and (b in near or (a, b) in unreached))]
    geo = arm_geometry(robot, scene)
    names = [geo.pair_names(k) for k in range(len(geo.pairs))]
    theirs = [p for p in names if p[1] in obstacles]
    assert sorted(theirs) == sorted(mine), "the planner checks other arm/obstacle pairs"
    own = [p for p in names if p[1] not in obstacles]
    assert own, "no self pairs"
    ref.set_pairs(mine + own)
    return ref


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["box", "bookshelf_small"])  # table_pick: bench_mbm
def test_mbm_problem_is_planned_clear_of_the_meshes(scenario, record_property):
    """The problem is planned and verified (``result.success``); the plan starts and ends
    at the request's postures; on 4,001 samples no checked pair comes closer than the
    margin (0) on the URDF's meshes -- coal's distance >= -1e-9 m, and no contact by
    coal's collision test or one body inside another where a pair comes within 0.1 mm."""
    robot, req, scene = _problem(scenario)
    assert robot.fixed_positions == FINGERS
    t0 = time.perf_counter()
    result = sa.solve(sa.Request(robot, req.task, scene=scene), jobs=2)
    wall = time.perf_counter() - t0
    record_property("solve_wall_s", round(wall, 1))
    print(f"{scenario}: {result!r}, solve {wall:.1f} s")
    assert result.success, result.message

    traj = result.trajectory
    start, goal = _request_postures(scenario, robot.joint_names)
    ends = traj.states(np.array([0.0, traj.duration]))
    np.testing.assert_allclose(ends[0][0], start, atol=1e-9)
    np.testing.assert_allclose(ends[0][1], goal, atol=1e-9)
    np.testing.assert_allclose(ends[1], 0.0, atol=1e-9)  # at rest at both ends

    t = np.linspace(0.0, traj.duration, SAMPLES)
    q = traj.states(t)[0]
    assert np.abs(np.diff(q, axis=0)).max() < 2e-3  # rad between samples: dense
    ref = _reference(robot, scene)
    # object pairs whose bounding spheres are over 50 mm apart are that far apart at least
    D = ref.distances(q, within=0.05)
    k, p = np.unravel_index(np.argmin(D), D.shape)
    print(f"{scenario}: smallest mesh distance {1000 * D[k, p]:.3f} mm, "
          f"{ref.pairs[p][0]} / {ref.pairs[p][1]} at t = {t[k]:.4f} s "
          f"({len(ref.pairs)} pairs)")
    assert D.min() >= scene.margin - TOL, \
        f"{ref.pairs[p]} {1000 * D[k, p]:.4f} mm apart at t = {t[k]:.4f} s"
    for k, p in zip(*np.nonzero(D < scene.margin + 1e-4), strict=True):
        assert not ref.touching(q[k], p), f"{ref.pairs[p]} in contact at t = {t[k]:.4f} s"
    for k in {0, SAMPLES - 1, *np.argmin(D, axis=0).tolist()}:
        for p in range(len(ref.pairs)):
            if D[k, p] < 0.05:
                assert not ref.contained(q[k], p), \
                    f"{ref.pairs[p]}: one inside the other at t = {t[k]:.4f} s"


def test_mbm_cage_goal_is_refused():
    """cage 0001's goal posture puts the Panda into the cage (coal's collision test on the
    meshes, here): the certificate's posture check refuses the problem as in collision,
    naming a pair the reference finds in contact; the start posture is clear."""
    robot, req, scene = _problem("cage")
    ref = _reference(robot, scene)
    start, goal = _request_postures("cage", robot.joint_names)
    touching = {ref.pairs[p] for p in range(len(ref.pairs)) if ref.touching(goal, p)}
    assert touching
    assert not any(ref.touching(start, p) for p in range(len(ref.pairs)))
    assert ref.distances(start).min() > 0
    with pytest.raises(InputError, match="the end posture is in collision") as err:
        check_postures(robot, scene, req.task)
    assert any(f"{a} and {b} penetrate" in str(err.value) for a, b in touching), \
        f"{err.value} names none of {sorted(touching)}"
