"""The scene in every question (issue 27): the payload question, the effort objective and the
direct baselines keep a planar arm's scene.

Every clearance here is measured independently of strongarm's scene code: the planar arm's
links are capsules along them (``[scene] width`` in diameter, as the spec and the output say),
the post a circle, and the distance of a sampled posture to the post is the distance from the
post's centre to the two link segments (joint positions from ``robot.joint_positions``, the
arm's forward kinematics), minus the post's radius and the capsule's.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from locations import EXAMPLES, TESTS

import strongarm as sa
from strongarm.baselines import cache
from strongarm.baselines.timeoptimal import solve_time_optimal
from strongarm.files.spec import load_spec

POST_SPEC = EXAMPLES / "planar_obstacle.toml"  # T1 at 50 %/75 %, a post of radius 0.03 m


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def post_clearance(robot, q: np.ndarray, centre, radius: float, width: float) -> float:
    """Smallest distance (m) between the arm's link capsules and the post over postures q."""
    c = np.asarray(centre, float)
    worst = np.inf
    for qq in np.atleast_2d(q):
        P = robot.joint_positions(qq)[0][:, :2]  # base, elbow, tip (m)
        d = min(_segment_distance(c, P[k], P[k + 1]) for k in range(len(P) - 1))
        worst = min(worst, d - radius - 0.5 * width)
    return worst


def _post(spec):
    (post,) = spec.scene.spheres
    return post.center[:2], post.radius, spec.scene.width, spec.scene.margin


def _moved_post(spec, centre, radius):
    """The spec's scene with its post moved (the fast swing's way)."""
    post = dataclasses.replace(spec.scene.spheres[0], center=tuple(centre), radius=radius)
    return dataclasses.replace(spec.scene, spheres=(post,))


class TestTimeOptimalInAScene:
    """The time-optimal baseline goes round a post on its swing (a post placed where the
    free time-optimal swing passes 5 mm from it, inside the 10 mm margin: the distances are
    measured here)."""

    def test_post_on_the_swing_is_gone_round(self):
        spec = load_spec(POST_SPEC)
        scene = _moved_post(spec, (-0.1, -0.5), 0.025)
        free = solve_time_optimal(sa.Request(spec.robot, spec.task, spec.limits), guesses=16,
                                  jobs=2)
        assert free.success, free.message
        width, margin = spec.scene.width, spec.scene.margin
        q_free = np.asarray(free.to_dict(801)["q"])
        assert post_clearance(spec.robot, q_free, (-0.1, -0.5), 0.025, width) < margin
        kept = solve_time_optimal(sa.Request(spec.robot, spec.task, spec.limits, scene=scene),
                                  guesses=16, jobs=2)
        assert kept.success, kept.message
        q = np.asarray(kept.to_dict(801)["q"])
        assert post_clearance(spec.robot, q, (-0.1, -0.5), 0.025, width) >= margin
        assert kept.duration > free.duration  # going round costs time
        np.testing.assert_allclose(kept.final_state, np.r_[spec.task.end_position,
                                                           spec.task.end_velocity], atol=1e-3)


def test_effort_objective_keeps_post_margin():
    """``--objective effort`` around the post: certified, and the measured clearance of a
    dense sampling of the plan is at least the margin."""
    spec = load_spec(POST_SPEC)
    res = sa.solve(sa.Request(spec.robot, spec.task, spec.limits, objective="effort",
                              scene=spec.scene), starts=4, init="continuation", jobs=2)
    assert res.success, res.message
    traj = res.trajectory
    q = traj.states(np.linspace(0.0, traj.duration, 2001))[0]
    centre, radius, width, margin = _post(spec)
    assert post_clearance(spec.robot, q, centre, radius, width) >= margin


def test_effort_bound_keeps_post_margin():
    spec = load_spec(POST_SPEC)
    # 8 guesses: with 4, none of the direct solves converged on one machine (the bound is
    # the best of its guesses, and which guesses converge differs with the floating point)
    data = cache.effort_bound(spec.robot, spec.task, spec.limits, 5.0, guesses=8, jobs=2,
                              use_cache=False, scene=spec.scene, samples=801)
    assert data["success"], data["message"]
    centre, radius, width, margin = _post(spec)
    assert post_clearance(spec.robot, np.asarray(data["q"]), centre, radius, width) >= margin


def _payload_cli(spec: Path, out: Path) -> dict:
    proc = subprocess.run([sys.executable, "-m", "strongarm.cli", "payload", str(spec),
                           "--no-progress", "--jobs", "2", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads(out.read_text()) | {"stdout": proc.stdout}


@pytest.mark.slow
def test_payload_answer_keeps_the_scene(tmp_path):
    """The example's heaviest-payload plan without its [scene] swings through the post (the
    distance measured here is negative); with it, the plan keeps the margin, and the output
    says so."""
    text = POST_SPEC.read_text()
    bare = tmp_path / "no_scene.toml"
    head, rest = text.split("[scene]", 1)
    bare.write_text(head + "[solve]" + rest.split("[solve]", 1)[1])
    spec = load_spec(POST_SPEC)
    centre, radius, width, margin = _post(spec)
    without = _payload_cli(bare, tmp_path / "without.json")
    q = np.asarray(without["trajectory"]["q"])
    assert post_clearance(spec.robot, q, centre, radius, width) < 0.0
    assert "scene" not in without
    with_scene = _payload_cli(POST_SPEC, tmp_path / "with.json")
    assert with_scene["success"]
    plan = with_scene["trajectory"]
    q = np.asarray(plan["q"])
    assert post_clearance(spec.robot, q, centre, radius, width) >= margin
    assert with_scene["clearance_m"] >= margin
    assert plan["verification"]["clearance"]["passed"]
    assert "clearance" in with_scene["stdout"] and "certified" in with_scene["stdout"]


def test_bangbang_cli_keeps_the_example_post(tmp_path):
    """``strongarm bangbang SPEC`` keeps the spec's post: the clearance measured here on the
    verified motion's samples is at least the margin, and at least what it reports (the
    planner's capsules are the measured ones)."""
    out = tmp_path / "bb.json"
    proc = subprocess.run([sys.executable, "-m", "strongarm.cli", "bangbang", str(POST_SPEC),
                           "--guesses", "8", "--jobs", "2", "--samples", "801",
                           "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "clearance" in proc.stdout and "margin 10 mm" in proc.stdout
    data = json.loads(out.read_text())
    spec = load_spec(POST_SPEC)
    centre, radius, width, margin = _post(spec)
    gap = post_clearance(spec.robot, np.asarray(data["q"]), centre, radius, width)
    assert gap >= margin
    assert margin <= data["clearance"]["clearance_m"] <= gap + 1e-6


class TestBaselineScene:
    def test_planar_scene_is_kept_and_keyed(self):
        spec = load_spec(POST_SPEC)
        kept, note = cache.baseline_scene(spec.robot, spec.scene)
        assert kept is spec.scene and note is None
        assert cache.scene_key(None) == {}
        plain = cache.key(spec.robot, spec.task, spec.limits, intervals=100, seed=0)
        scened = cache.key(spec.robot, spec.task, spec.limits, intervals=100, seed=0,
                           **cache.scene_key(spec.scene))
        moved = cache.key(spec.robot, spec.task, spec.limits, intervals=100, seed=0,
                          **cache.scene_key(_moved_post(spec, (0.0, -0.5), 0.03)))
        assert len({plain, scened, moved}) == 3

    def test_urdf_scene_is_left_out_in_words(self):
        robot = sa.example_robot("ur5")
        kept, note = cache.baseline_scene(robot, sa.Scene(floor=-0.3))
        assert kept is None
        assert "ignore" in note and "URDF" in note

    def test_urdf_scene_is_refused_by_the_direct_baselines(self):
        robot = sa.example_robot("ur5")
        task = sa.Task(np.zeros(6), np.full(6, 0.1))
        with pytest.raises(ValueError, match="planar arm's scene only"):
            solve_time_optimal(sa.Request(robot, task, robot.default_limits(),
                                          scene=sa.Scene(floor=-0.3)), guesses=1)


@pytest.mark.slow
def test_ur5_payload_answer_is_clear_of_its_pedestal(tmp_path):
    """``strongarm payload examples/ur5_payload.toml`` (1 start): the answer's plan is
    certified, and tests/scene_meshes.py -- Pinocchio + coal on the URDF's collision meshes,
    none of strongarm's scene code -- finds it clear of the pedestal, the floor and the
    arm's own body by the margin on 2,001 samples."""
    out = tmp_path / "ur5_payload.json"
    proc = subprocess.run([sys.executable, "-m", "strongarm.cli", "payload",
                           str(EXAMPLES / "ur5_payload.toml"), "--starts", "1", "--jobs", "2",
                           "--no-progress", "--no-robustness", "--out", str(out)],
                          capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    data = json.loads(out.read_text())
    # beyond what the arm holds at rest along the straight path (1.79 kg): the answer
    # along one held path is 9.45 kg (2 probes; the ends hold 9.50 kg), but probes have
    # time limits beside a full test run, so the example's own 8 kg is not asked here
    assert data["success"] and data["max_payload_kg"] > 2 * data["static_capacity_kg"]
    assert data["clearance_m"] >= 0.01
    plan = tmp_path / "plan.json"  # the plan as a solve result, with the payload's scene
    plan.write_text(json.dumps(data["trajectory"] | {"scene": data["scene"]}))
    check = subprocess.run([sys.executable, str(TESTS / "scene_meshes.py"),
                            str(plan)], capture_output=True, text=True, timeout=600)
    assert check.returncode == 0, check.stdout + check.stderr
    d = float(check.stdout.split("smallest distance ")[1].split(" mm")[0])
    assert d >= 10.0 - 1e-6
