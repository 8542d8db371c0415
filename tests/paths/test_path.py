"""Collision-free seed paths (paths/path.py): the Panda around a wall, checked on the
exact meshes with Pinocchio's own distance loop, not the planner's checker."""

import dataclasses
import json
import os
import signal
import threading
import time

import numpy as np
import pinocchio as pin
import pytest
from locations import DATA

import strongarm as sa
from strongarm.errors import InputError
from strongarm.model.scene.arm import arm_geometry
from strongarm.model.scene.scene import Box, Scene
from strongarm.paths.path import plan_path
from strongarm.paths.timing import time_path
from strongarm.paths.types import PathNotFound

MARGIN = 0.01
# the hand 0.49 m to the left of the base, then to the right; the wall stands between
START = np.array([0.9, 0.3, 0.0, -1.8, 0.0, 2.0, 0.785])
GOAL = np.array([-0.9, 0.3, 0.0, -1.8, 0.0, 2.0, 0.785])


def _req(robot, scene=None, start=START, goal=GOAL, limits=None):
    """The request of a path from ``start`` to ``goal`` (a time_path request without a
    scene checks the path in the scene it was planned in)."""
    return sa.Request(robot, sa.Task(start, goal), limits, scene=scene)


@pytest.fixture(scope="module")
def robot():
    # fingers open, as the MotionBenchMaker problems have them
    return sa.example_robot("panda", fixed_positions={"panda_finger_joint1": 0.04,
                                                      "panda_finger_joint2": 0.04})


@pytest.fixture(scope="module")
def scene():
    return Scene(margin=MARGIN, boxes=[Box((0.6, 0.0, 0.25), (0.5, 0.04, 0.5), name="wall")])


@pytest.fixture(scope="module")
def exact(robot, scene):
    """Pinocchio's distances and collisions on the certificate's meshes and pairs."""
    geo = arm_geometry(robot, scene)
    gm = pin.GeometryModel(geo.geometry)
    for i, j in geo.pairs:
        for a in geo.bodies[i].objects:
            for b in geo.bodies[j].objects:
                gm.addCollisionPair(pin.CollisionPair(a, b))
    gd = pin.GeometryData(gm)
    model = geo.model
    data = model.createData()

    class Exact:
        @staticmethod
        def distance(q) -> float:
            pin.computeDistances(model, data, gm, gd, np.asarray(q, float))
            return min(r.min_distance for r in gd.distanceResults)

        @staticmethod
        def collides(q) -> bool:
            return pin.computeCollisions(model, data, gm, gd, np.asarray(q, float), True)

    return Exact


@pytest.fixture(scope="module")
def path(robot, scene):
    return plan_path(_req(robot, scene), seed=0, time_limit=20.0)


def _fine(W, step):
    out = [W[:1]]
    for a, b in zip(W[:-1], W[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        out.append(a + np.linspace(0, 1, n + 1)[1:, None] * (b - a))
    return np.vstack(out)


def test_the_straight_line_collides_and_the_path_is_clear(robot, scene, exact, path):
    line = START + np.linspace(0, 1, 101)[:, None] * (GOAL - START)
    assert any(exact.collides(q) for q in line)
    assert not path.direct
    W = path.waypoints
    np.testing.assert_array_equal(W[0], START)
    np.testing.assert_array_equal(W[-1], GOAL)
    lim = robot.default_limits()
    assert np.all(W >= lim.position_lower) and np.all(W <= lim.position_upper)
    assert min(exact.distance(q) for q in W) >= MARGIN
    fine = _fine(W, 0.01)
    assert len(fine) > 100
    assert min(exact.distance(q) for q in fine) >= MARGIN
    # what the caller prints
    assert path.plan_s > 0 and path.states_checked > 0 and path.length <= path.planned_length
    assert "path found in" in path.summary() and path.margin_m == MARGIN
    assert json.loads(json.dumps(path.to_dict()))["waypoints"][0] == START.tolist()


def test_timing_respects_the_limits_at_rest_at_both_ends(robot, exact, path):
    lim = robot.default_limits()
    tp = time_path(_req(robot, limits=lim), path=path)
    t, q, qd = tp.samples()
    assert t[0] == 0.0 and np.all(np.diff(t) > 0) and t[-1] == pytest.approx(tp.duration)
    np.testing.assert_allclose(q[0], START, atol=1e-9)
    np.testing.assert_allclose(q[-1], GOAL, atol=1e-9)
    assert np.all(qd[0] == 0) and np.all(qd[-1] == 0)
    np.testing.assert_array_equal(tp.max_velocity, lim.max_velocity)  # the URDF's
    assert np.all(np.abs(qd) <= lim.max_velocity * (1 + 1e-9))
    assert np.all(np.abs(tp.qdd) <= tp.max_acceleration * (1 + 1e-9))
    assert np.all(np.isfinite(tp.max_acceleration))  # the Panda's URDF has none: defaults
    assert tp.torque and tp.clear
    # the torques stay within the limits (TOP-RA aims 2 % below them)
    model = robot.pinocchio_model()
    data = model.createData()
    tau = np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, tp.qdd,
                                                                      strict=True)])
    assert np.all(tau <= lim.torque_upper * 1.01) and np.all(tau >= lim.torque_lower * 1.01)
    # the timed samples are clear too
    assert min(exact.distance(x) for x in q) >= MARGIN
    assert "T =" in tp.summary()
    # plain waypoints: timed, not checked (no scene known)
    bare = time_path(_req(robot, limits=lim), path=path.waypoints, torque=False)
    assert bare.clear is None and not bare.torque
    assert np.all(np.abs(bare.qd) <= lim.max_velocity * (1 + 1e-9))
    with pytest.raises(ValueError, match="zero length"):
        time_path(_req(robot, limits=lim), path=np.vstack([START, START]))


def test_same_seed_same_path(robot, scene, path):
    again = plan_path(_req(robot, scene), seed=0, time_limit=20.0)
    np.testing.assert_array_equal(again.waypoints, path.waypoints)
    np.testing.assert_array_equal(again.planned, path.planned)


def test_the_padded_search_stops_at_a_count_of_postures_not_a_time(robot, scene,
                                                                     monkeypatch):
    """Its budget is postures checked (the path does not depend on the machine's load):
    with a budget of 1, the padded search ends at once and the path is planned without
    the padding, the same path for the same seed."""
    import strongarm.paths.path as path_mod

    monkeypatch.setattr(path_mod, "PADDED_STATES", 1)
    a = plan_path(_req(robot, scene), seed=0, time_limit=20.0)
    b = plan_path(_req(robot, scene), seed=0, time_limit=20.0)
    assert a.padding_m == 0.0
    assert "no path with 5 mm padding in 1 postures checked: planned without it" in a.notes
    np.testing.assert_array_equal(a.waypoints, b.waypoints)


def _boxed(robot, half=0.02):
    """Joint limits that keep joints 2-7 near their start values: the hand can only swing
    through the wall, so there is no path."""
    lim = robot.default_limits()
    lo, hi = lim.position_lower.copy(), lim.position_upper.copy()
    lo[1:], hi[1:] = START[1:] - half, START[1:] + half
    return dataclasses.replace(lim, position_lower=lo, position_upper=hi)


def test_no_path_in_the_time_limit(robot, scene):
    t0 = time.perf_counter()
    with pytest.raises(PathNotFound, match=r"no collision-free path found in 0.5 s") as err:
        plan_path(_req(robot, scene, limits=_boxed(robot)), time_limit=0.5)
    assert time.perf_counter() - t0 < 3.0
    assert err.value.stats["states_checked"] > 0


def test_ctrl_c_stops_the_planner(robot, scene):
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    t0 = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            plan_path(_req(robot, scene, limits=_boxed(robot)), time_limit=30.0)
    finally:
        timer.cancel()
    assert time.perf_counter() - t0 < 2.0


def test_postures_in_collision_and_a_clear_line(robot, scene):
    inside = np.array([0.0, 0.3, 0.0, -1.8, 0.0, 2.0, 0.785])  # the hand in the wall
    with pytest.raises(InputError, match="the goal posture is in collision: .* wall"):
        plan_path(_req(robot, scene, goal=inside))
    with pytest.raises(InputError, match="task 'custom' has 6 joints, robot 'panda' has 7"):
        plan_path(_req(robot, scene, start=START[:6], goal=GOAL[:6]))
    near = START + np.array([0.2, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    direct = plan_path(_req(robot, scene, goal=near))
    assert direct.direct and len(direct.waypoints) == 2 and "straight" in direct.summary()


def test_timing_along_the_polyline_when_the_spline_strays(robot, path, monkeypatch):
    import strongarm.paths.timing as module

    monkeypatch.setattr(module, "_follow", lambda checker, W, lo, hi: (W, False))
    lim = robot.default_limits()
    tp = time_path(_req(robot, limits=lim), path=path, torque=False)
    assert tp.clear and "at rest at each waypoint" in tp.notes[-1]
    W = path.waypoints
    for w in W:  # passes every waypoint, at rest there
        k = int(np.argmin(np.linalg.norm(tp.q - w, axis=1)))
        np.testing.assert_allclose(tp.q[k], w, atol=1e-9)
        np.testing.assert_allclose(tp.qd[k], 0.0, atol=1e-9)
    assert np.all(np.diff(tp.t) > 0)
    assert np.all(np.abs(tp.qd) <= lim.max_velocity * (1 + 1e-9))
    # every sample on the polyline: on some segment, between its ends
    on = [min(np.linalg.norm((q - a) - np.clip((q - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
                             * (b - a)) for a, b in zip(W[:-1], W[1:], strict=True))
          for q in tp.q]
    assert max(on) < 1e-9


def test_joints_that_turn_more_than_a_full_turn_are_searched_near_their_ends_first():
    # A UR5 (joints +-2 pi) in MotionBenchMaker's box scene 0001, its ends the Panda
    # problem's tool poses at tool0 (as benchmarks/bench_mbm.py --robot ur5 poses them,
    # rounded to 1 mrad). Searched in the whole box, RRT-Connect's simplified paths wound
    # the wrists through 10-16 rad (range -5.4..1.0 rad on wrist 1); within pi of each
    # joint's start-goal span they take 1-2 rad.
    from strongarm.paths.checker import narrowed_bounds as _narrowed

    lo, hi = np.full(3, -2 * np.pi), np.full(3, 2 * np.pi)
    lo[0], hi[0] = -2.9, 2.9  # a Panda-like joint keeps its box
    nlo, nhi = _narrowed(lo, hi, np.array([0.0, -4.0, 1.0]), np.array([1.0, -5.0, 1.0]))
    np.testing.assert_allclose(nlo, [-2.9, -2 * np.pi, 1.0 - np.pi])  # within the box
    np.testing.assert_allclose(nhi, [2.9, -4.0 + np.pi, 1.0 + np.pi])
    ur5 = sa.example_robot("ur5")
    data = os.path.join(DATA, "mbm", "box_panda", "scene0001.yaml")
    scene = sa.read_moveit_scene(data, ur5).scene
    q0 = np.array([-0.363, -1.455, 0.897, -4.154, -4.712, -5.076])
    q1 = np.array([0.419, -0.175, 0.824, -5.366, -4.713, -6.014])
    path = plan_path(_req(ur5, scene, q0, q1), seed=0)
    assert not path.direct  # the box's wall is between them
    W = path.waypoints
    assert np.all(W >= np.minimum(q0, q1) - np.pi - 1e-9)
    assert np.all(W <= np.maximum(q0, q1) + np.pi + 1e-9)
    assert path.length < 2.5 * np.linalg.norm(q1 - q0)


def test_a_path_at_the_ends_capacity_is_held_along_its_whole_length():
    """examples/ur5_payload.toml at the mass its end postures hold at rest, exactly: the
    straight line between them is clear of the pedestal but not holdable (Pinocchio's
    gravity torque needs up to 1.6x a limit halfway), so the held path must leave it; every
    posture of the returned path, 0.05 rad apart, is held within the limits."""
    from locations import EXAMPLES

    from strongarm.files.spec import load_spec
    from strongarm.model.robots.payload import with_payload_mass
    from strongarm.paths.path import plan_joint_path
    from strongarm.questions.capacity import end_capacity

    pb = load_spec(EXAMPLES / "ur5_payload.toml").problem()
    top, _ = end_capacity(pb.robot, pb.task, pb.limits)
    robot = with_payload_mass(pb.robot, top)
    q0, q1 = (np.asarray(v, float) for v in (pb.task.start_position, pb.task.end_position))
    model = robot.pinocchio_model()
    data = model.createData()
    lo, hi = np.asarray(pb.limits.torque_lower), np.asarray(pb.limits.torque_upper)

    def ratio(q):
        g = pin.computeGeneralizedGravity(model, data, q)
        return float(np.max(np.where(g >= 0, g / hi, g / lo)))

    assert max(ratio(q0), ratio(q1)) == pytest.approx(1.0, abs=1e-6)  # what "top" means
    assert ratio(0.5 * (q0 + q1)) > 1.2
    path = plan_joint_path(robot, pb.options.scene, q0, q1, pb.limits, hold=0.98,
                           time_limit=2.0, seed=0)
    assert not path.direct
    W = path.waypoints
    for a, b in zip(W[:-1], W[1:], strict=True):
        k = max(1, int(np.ceil(np.linalg.norm(b - a) / 0.05)))
        assert max(ratio(a + (b - a) * s) for s in np.linspace(0, 1, k + 1)) <= 1.0 + 1e-6
