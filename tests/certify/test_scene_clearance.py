"""The clearance certificate (strongarm.certify.clearance): plans that collide are
rejected, the bound between samples catches what the samples miss, postures in
collision are bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from locations import DATA, EXAMPLES, TESTS

pytest.importorskip("coal")

import strongarm as sa  # noqa: E402
from strongarm.certify.clearance import check_clearance, check_postures  # noqa: E402
from strongarm.model.robots import PlanarArm, PlanarLink  # noqa: E402
from strongarm.model.spline import SplineTrajectory  # noqa: E402


def _known_plan():
    """The UR5 example's plan from before the scene existed (tests/data: its source)."""
    d = json.loads((DATA / "ur5_payload_no_scene.json").read_text())
    t = d["task"]
    traj = SplineTrajectory(t["start_position"], t["start_velocity"], t["end_position"],
                            t["end_velocity"], [np.array(k) for k in d["knots"]],
                            d["duration"])
    task = sa.Task(t["start_position"], t["end_position"])
    return traj, task


def _ur5():
    return sa.load_spec(EXAMPLES / "ur5_payload.toml")


def test_known_colliding_plan_is_rejected():
    """Issue 19 found, with the UR5's collision meshes on 2,001 samples, that this plan
    takes the wrist far below the mounting plane and the flange box 7 mm into the forearm
    at t = 1.36 s: the certificate finds both, and verification fails on them."""
    spec = _ur5()
    traj, task = _known_plan()
    own = check_clearance(spec.robot, sa.Scene(), traj)  # self-collision only
    assert not own.passed
    assert set(own.pair) == {"forearm_link", "ee_link"}
    assert own.sampled_min_m == pytest.approx(-0.007, abs=0.001)  # issue 19: -7 mm
    assert own.time_s == pytest.approx(1.36, abs=0.02)
    assert "penetrate" in own.reason
    cc = check_clearance(spec.robot, sa.Scene(floor=-0.35), traj)
    assert not cc.passed and cc.clearance_m < -0.3
    assert "floor" in cc.pair


def test_verification_fails_a_colliding_plan():
    """verify of a request with a scene adds the certificate: a swing through an obstacle
    fails."""
    arm, traj = _swing()
    scene = sa.Scene(boxes=[sa.Box((0.2, 0.0), (0.01, 0.004), name="slab")], mount=(),
                     width=0.02)
    task = sa.Task([-0.5], [0.5])
    report = sa.verify(sa.Request(arm, task, sa.Limits.symmetric([100.0]), scene=scene),
                       trajectory=traj, simulate_dynamics=False)
    assert not report.passed
    assert any("link1 and slab penetrate" in r for r in report.reasons)
    assert report.clearance["clearance_m"] < 0


def _swing(theta0=-0.5, theta1=0.5, duration=1.0):
    """One planar link (0.25 m, capsule 0.02 m wide) swinging through theta = 0."""
    arm = PlanarArm([PlanarLink(0.25, 1.0, 0.125, 0.01)])
    traj = SplineTrajectory([theta0], [0.0], [theta1], [0.0], [np.array([0.0])], duration)
    return arm, traj


def test_thin_obstacle_between_samples_is_caught():
    """A 4 mm slab that the link only meets between two samples: at the samples it is
    clear by more than the margin, yet the bound between them does not let it pass and
    bisection finds the contact."""
    arm, traj = _swing()
    slab = sa.Box(center=(0.2, 0.0), size=(0.01, 0.004), name="slab")
    scene = sa.Scene(boxes=[slab], margin=0.005, mount=(), width=0.02)
    times = np.linspace(0.0, 1.0, 6)  # theta = -0.5, -0.26, -0.05, 0.05, 0.26, 0.5 ...
    q = traj.evaluate(times, 0)[:, 0]
    assert np.min(np.abs(q)) > 0.03  # no sample near theta = 0
    at_samples = check_clearance(arm, scene, traj, times=times, max_depth=0)
    assert at_samples.sampled_min_m > scene.margin  # the samples alone look fine
    assert not at_samples.passed  # ...but the bound between them does not close
    cc = check_clearance(arm, scene, traj, times=times)
    assert not cc.passed and cc.sampled_min_m < 0  # the contact, found in between
    assert cc.time_s == pytest.approx(0.5, abs=0.01)


def test_bound_between_samples_is_tight_and_safe():
    """A sphere just beyond the tip's reach at theta = 0: the true smallest distance
    (0.30 - 0.01 - 0.25 - 0.01 = 30 mm, between samples) is bracketed by the certified
    clearance and the sampled minimum, within the accuracy."""
    arm, traj = _swing()
    scene = sa.Scene(spheres=[sa.Sphere((0.30, 0.0), 0.01)], margin=0.01, mount=(),
                     width=0.02)
    cc = check_clearance(arm, scene, traj, times=np.linspace(0.0, 1.0, 6))
    assert cc.passed
    assert cc.clearance_m <= 0.03 + 1e-12
    assert cc.sampled_min_m >= 0.03 - 1e-12
    assert cc.clearance_m >= 0.03 - 2e-4
    assert cc.extra_samples > 0


def test_start_posture_in_collision_is_bad_input():
    arm, _ = _swing()
    scene = sa.Scene(boxes=[sa.Box((0.15, -0.08), (0.05, 0.05), name="fixture")], mount=(),
                     width=0.02)
    task = sa.Task([-0.5], [0.5])
    with pytest.raises(sa.InputError, match="start posture is in collision: link1 and "
                                             "fixture penetrate by"):
        check_postures(arm, scene, task)
    limits = sa.Limits.symmetric([10.0])
    with pytest.raises(sa.InputError, match="start posture is in collision"):
        sa.solve(sa.Request(arm, task, limits, scene=scene), starts=1, init="random", jobs=1)


@pytest.mark.slow
def test_planar_swing_goes_around_an_obstacle():
    """The paper's RR arm, task T1, with a circle where the tip hangs during the swing-up
    (examples/planar_obstacle.toml): the unconstrained plan goes through it, the planned
    one keeps the margin, certified."""
    robot = sa.PlanarRR()
    task = sa.paper_task("T1")
    limits = sa.Limits.percent_of_static(robot, [50, 75])
    scene = sa.Scene(spheres=[sa.Sphere((-0.08, -0.53), 0.03)], margin=0.01, width=0.02)
    free = sa.solve(sa.Request(robot, task, limits), starts=4, init="continuation", jobs=1,
                    seed=0)
    assert free.success
    assert not check_clearance(robot, scene, free.trajectory).passed
    res = sa.solve(sa.Request(robot, task, limits, scene=scene), starts=4,
                   init="continuation", jobs=1, seed=0)
    assert res.success, res.message
    cc = res.verification.clearance
    assert cc["passed"] and cc["clearance_m"] >= 0.01
    assert cc["clearance_m"] <= cc["sampled_min_m"]


def test_independent_mesh_check_finds_the_floor(tmp_path):
    """tests/scene_meshes.py (Pinocchio + coal on 2,001 samples, none of strongarm's scene
    code) agrees with the certificate on the known plan: the wrist 411 mm into a floor
    0.35 m below the mounting plane (exit 1)."""
    import subprocess
    import sys

    script = TESTS / "scene_meshes.py"
    r = subprocess.run([sys.executable, str(script), str(DATA / "ur5_payload_no_scene.json"),
                        "--floor", "-0.35", "--samples", "401"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 1, r.stderr
    assert "wrist_1_link / floor" in r.stdout
    d = float(r.stdout.split("smallest distance ")[1].split(" mm")[0])
    cc = check_clearance(_ur5().robot, sa.Scene(floor=-0.35), _known_plan()[0])
    assert d == pytest.approx(1000 * cc.sampled_min_m, abs=5.0)  # 401 vs the dense grid
