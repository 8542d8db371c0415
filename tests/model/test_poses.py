"""Tool poses, straight lines and via points: parsing, inverse kinematics, bad input, and
the plans checked with Pinocchio's forward kinematics (not the NLP's expressions)."""


import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from affine_reference import casadi_affine
from locations import EXAMPLES

from strongarm.cli import main
from strongarm.errors import InputError
from strongarm.files.spec import load_spec
from strongarm.model.frames import FrameKinematics
from strongarm.model.pose import Line, Pose, Via, quaternion_matrix
from strongarm.model.posetask import pose_task
from strongarm.model.robots.urdf import URDFRobot, example_robot_urdf
from strongarm.model.scene.scene import Box, Scene
from strongarm.model.task import Task

UR5_START = np.array([0.0, -1.57, -2.4, -0.8, -1.57, 0.0])
UR5_END = np.array([1.6, -0.4, 2.4, -1.57, -1.57, 0.0])


@pytest.fixture(scope="module")
def ur5():
    return URDFRobot(example_robot_urdf("ur5"))


def pin_pose(robot, q, frame):
    """Pinocchio's own placement of ``frame`` (the reference the tests compare with)."""
    model = robot.pinocchio_model()
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(q, float))
    M = data.oMf[model.getFrameId(frame)]
    return M.rotation.copy(), M.translation.copy()


def pose_of(robot, q, frame="tool0"):
    R, p = pin_pose(robot, q, frame)
    return Pose(frame, p, quaternion=pin.Quaternion(R).coeffs())


def pin_error(robot, q, pose):
    R, p = pin_pose(robot, q, pose.frame)
    angle = np.linalg.norm(pin.log3(pose.rotation.T @ R))
    return np.linalg.norm(p - pose.position), angle


def test_rpy_and_quaternion_agree_with_pinocchio():
    rpy = np.array([0.3, -0.7, 2.1])
    R = pin.rpy.rpyToMatrix(rpy)
    a = Pose("tool0", [0.1, 0.2, 0.3], rpy=rpy)
    b = Pose("tool0", [0.1, 0.2, 0.3], quaternion=pin.Quaternion(R).coeffs())
    assert np.allclose(a.rotation, R, atol=1e-12)
    assert np.allclose(b.rotation, R, atol=1e-12)
    q = pin.Quaternion(R).coeffs()
    assert np.allclose(quaternion_matrix(q), R, atol=1e-12)
    assert Pose.from_dict(a.to_dict()).rotation == pytest.approx(R)


@pytest.mark.parametrize("kwargs, match", [
    ({"frame": "tool0", "position": [0, np.nan, 0], "rpy": [0, 0, 0]}, "position must be finite"),
    ({"frame": "tool0", "position": [0, 0], "rpy": [0, 0, 0]}, "position must be 3 numbers"),
    ({"frame": "tool0", "position": [0, 0, 0], "rpy": [0, 0, 0], "quaternion": [0, 0, 0, 1]},
     "exactly one of the two"),
    ({"frame": "tool0", "position": [0, 0, 0]}, "exactly one of the two"),
    ({"frame": "tool0", "position": [0, 0, 0], "quaternion": [0, 0, 0, 2]}, "norm 1"),
    ({"frame": "", "position": [0, 0, 0], "rpy": [0, 0, 0]}, "frame must be a frame name"),
])
def test_bad_poses(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Pose(**kwargs)


@pytest.mark.parametrize("kwargs, match", [
    ({"direction": [0, 0, 2], "distance": 0.05}, "unit vector"),
    ({"direction": [0, 0, 1], "distance": 0.0}, "distance must be a finite number > 0"),
    ({"direction": [0, 0, 1], "distance": 0.05, "tolerance": -1e-3},
     "tolerance must be a finite number > 0"),
    ({"direction": [0, 0, 1], "distance": 0.05, "angle_tolerance": np.inf},
     "angle_tolerance must be a finite number > 0"),
    ({"direction": [0, np.nan, 1], "distance": 0.05}, "direction must be finite"),
])
def test_bad_lines(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Line(**kwargs)


def test_line_needs_its_pose_and_via_needs_a_posture():
    with pytest.raises(ValueError, match="retreat needs start_pose"):
        Task([0.0] * 6, [1.0] * 6, retreat={"direction": [0, 0, 1], "distance": 0.05})
    with pytest.raises(ValueError, match="via point needs a posture"):
        Via()
    with pytest.raises(ValueError, match="via 1 position must have 6 values"):
        Task([0.0] * 6, [1.0] * 6, via=[{"position": [0.0, 1.0]}])


def test_task_round_trip_keeps_poses_lines_vias(ur5):
    t = Task(UR5_START, UR5_END, start_pose=pose_of(ur5, UR5_START),
             end_pose=pose_of(ur5, UR5_END),
             retreat=Line([0, 0, 1], 0.05), approach={"direction": [0, 0, -1], "distance": 0.05},
             via=[{"position": (UR5_START + UR5_END) / 2}])
    back = Task.from_dict(t.to_dict())
    assert back.retreat.to_dict() == t.retreat.to_dict() and back.approach.distance == 0.05
    assert np.allclose(back.end_pose.rotation, t.end_pose.rotation)
    assert np.allclose(back.via[0].position, t.via[0].position)


def test_frame_kinematics_match_pinocchio(ur5):
    kin = FrameKinematics(ur5, "tool0")
    qs = ca.SX.sym("q", 6)
    f = ca.Function("f", [qs], list(kin.symbolic(qs)))
    rng = np.random.default_rng(3)
    for q in rng.uniform(-np.pi, np.pi, (5, 6)):
        R, p = pin_pose(ur5, q, "tool0")
        Rs, ps = f(q)
        assert np.allclose(np.asarray(Rs), R, atol=1e-12)
        assert np.allclose(np.asarray(ps).ravel(), p, atol=1e-12)
    with pytest.raises(ValueError, match="unknown frame 'tool9'"):
        FrameKinematics(ur5, "tool9")


def test_ik_meets_poses_to_1e6(ur5):
    a, b = pose_of(ur5, UR5_START), pose_of(ur5, UR5_END)
    task = pose_task(ur5, a, b)
    for q, pose in ((task.start_position, a), (task.end_position, b)):
        dp, da = pin_error(ur5, q, pose)
        assert dp < 1e-6 and da < 1e-6


def test_pose_out_of_reach_and_in_collision(ur5):
    far = Pose("tool0", [2.0, 0.0, 0.3], rpy=[0.0, 0.0, 0.0])
    with pytest.raises(InputError, match=r"start_pose tool0 at \[2, 0, 0.3\] m is out of reach"):
        pose_task(ur5, far, UR5_END)
    box = Scene(boxes=(Box(center=(0.4, 0.0, 0.3), size=(0.2, 0.2, 0.2), name="fixture"),),
                margin=0.01)
    inside = Pose("tool0", [0.4, 0.0, 0.3], rpy=[np.pi, 0.0, 0.0])
    with pytest.raises(InputError, match="end_pose tool0 .* is in collision"):
        pose_task(ur5, UR5_START, inside, scene=box)


def _pose_arg(pose):
    p = ",".join(f"{v:.9f}" for v in pose.position)
    q = ",".join(f"{v:.12f}" for v in pin.Quaternion(pose.rotation).coeffs())
    return f"{pose.frame}:{p}:{q}"


def test_cli_pose_errors_exit_2(tmp_path, capsys):
    spec = EXAMPLES / "ur5_pick_place_poses.toml"
    out = tmp_path / "r.json"
    assert main(["solve", str(spec), "--start-pose", "tool0:2.0,0,0.3:0,0,0", "--out",
                 str(out)]) == 2
    assert "out of reach" in capsys.readouterr().err
    boxed = tmp_path / "boxed.toml"  # a fixture box round a reachable pose
    boxed.write_text(spec.read_text() + '\n[[scene.boxes]]\nname = "fixture"\n'
                     'center = [0.4, 0.0, 0.3]\nsize = [0.2, 0.2, 0.2]\n')
    assert main(["solve", str(boxed), "--end-pose", "tool0:0.4,0.0,0.3:3.14159265,0,0",
                 "--out", str(out)]) == 2
    assert "end_pose tool0 at [0.4, 0, 0.3] m is in collision" in capsys.readouterr().err
    assert main(["solve", str(spec), "--start-pose", "tool0:0,0:0,0,0"]) == 2
    assert "3 position values" in capsys.readouterr().err
    assert main(["solve", "--start-pose", "tool0:0,0,0:0,0,0", "--task", "T1",
                 "--limits", "50%", "75%"]) == 2
    assert not out.exists()


def test_spec_pose_keys(tmp_path):
    text = (EXAMPLES / "ur5_pick_place_poses.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('start_pose = {', 'start_position = [0.0, -1.57, -2.4, -0.8, '
                                '-1.57, 0.0]\nstart_pose = {'))
    with pytest.raises(ValueError, match="start_position .* or start_pose .*not both"):
        load_spec(bad)
    bad.write_text(text.replace('distance = 0.05 }    #', 'distance = 0.0 }    #'))
    with pytest.raises(ValueError, match="retreat: line distance must be"):
        load_spec(bad)


def test_via_posture_is_passed():
    """A via posture of the planar arm (joint-space rows, no frame needed): the plan
    passes it within 1e-6 rad, measured on the trajectory itself."""
    import strongarm as sa

    robot = sa.PlanarRR()
    base = sa.paper_task("T1")
    via = np.array([-0.5, 0.5])
    task = Task(base.start_position, base.end_position, via=[{"position": via}])
    limits = sa.Limits.percent_of_static(robot, [100, 100])
    res = sa.solve(sa.Request(robot, task, limits, n_splines=4), starts=4, init="random",
                   jobs=1)
    assert res.success, res.message
    traj = res.trajectory
    t = np.linspace(0.0, traj.duration, 20001)
    gap = np.max(np.abs(traj.evaluate(t, 0) - via), axis=1).min()
    assert gap < 1e-3  # the grid's own spacing; the exact time below
    s_via = traj.knot_times(0)[1]  # the middle knot holds it
    assert np.max(np.abs(traj.evaluate([s_via], 0)[0] - via)) < 1e-6
    assert res.verification.geometry["vias"][0]["posture_error_rad"] < 1e-6


def _line_excess(robot, traj, pose, direction, distance, forward, samples=20001):
    """Pinocchio FK on a dense grid: the largest distance (m) from the line and angle
    (rad) from the pose while the frame has not yet travelled ``distance`` along it."""
    t = np.linspace(0.0, traj.duration, samples)
    Q = traj.evaluate(t, 0)
    worst_d = worst_a = 0.0
    travelled = False
    order = range(samples) if forward else range(samples - 1, -1, -1)
    sign = 1.0 if forward else -1.0
    for k in order:
        R, p = pin_pose(robot, Q[k], pose.frame)
        off = p - pose.position
        along = sign * off @ direction
        worst_d = max(worst_d, np.linalg.norm(off - (off @ direction) * direction))
        worst_a = max(worst_a, np.linalg.norm(pin.log3(pose.rotation.T @ R)))
        if along >= distance:
            travelled = True
            break
    return travelled, worst_d, worst_a


@pytest.mark.slow
def test_ur5_pick_place_poses_certified():
    """Done-when 1: the UR5 example stated as tool0 poses, retreat up and approach down
    5 cm, with the 8 kg part on its pedestal, certifies; the poses (1e-6 m, 1e-6 rad) and
    the 1 mm line are checked here with Pinocchio's forward kinematics on a dense grid."""
    import strongarm as sa

    spec = load_spec(EXAMPLES / "ur5_pick_place_poses.toml")
    res = sa.solve(sa.Request(spec.robot, spec.task, spec.limits, n_splines=6, n_points=60,
                              scene=spec.scene, max_duration=10.0), starts=1, jobs=1)
    assert res.success, res.message
    traj, task = res.trajectory, spec.task
    for t, pose in ((0.0, task.start_pose), (traj.duration, task.end_pose)):
        dp, da = pin_error(spec.robot, traj.evaluate([t], 0)[0], pose)
        assert dp < 1e-6 and da < 1e-6
    for line, pose, forward in ((task.retreat, task.start_pose, True),
                                (task.approach, task.end_pose, False)):
        travelled, d, a = _line_excess(spec.robot, traj, pose, line.direction, line.distance,
                                       forward)
        assert travelled
        assert d <= 1e-3 and a <= 0.0175
    geo = res.verification.geometry
    assert geo["passed"] and geo["lines"]["retreat"]["distance_bound_m"] <= 1e-3



@pytest.mark.slow
def test_lines_on_too_few_splines_go_up_the_ladder():
    """Issue 35: the same task on 4 splines (no start certifies there: 0 of 4 converged in
    the issue's run) is solved again on 8 from the best iterates; the result says so and the
    lift stays on its line (Pinocchio FK on a dense grid, as above)."""
    import strongarm as sa

    spec = load_spec(EXAMPLES / "ur5_pick_place_poses.toml")
    res = sa.solve(sa.Request(spec.robot, spec.task, spec.limits, n_splines=4, n_points=60,
                              scene=spec.scene, max_duration=10.0), starts=2, jobs=1)
    assert res.success, res.message
    lad = res["ladder"]
    assert [s["n_splines"] for s in lad["tried"]] == [4] and lad["certified_n_splines"] == 8
    assert max(res.problem.n_splines) == 8 and "on 8 splines" in res.message
    travelled, d, a = _line_excess(spec.robot, res.trajectory, spec.task.start_pose,
                                   spec.task.retreat.direction, spec.task.retreat.distance,
                                   True)
    assert travelled and d <= 1e-3 and a <= 0.0175

def test_via_pose_and_spec_via(ur5, tmp_path):
    mid = np.array([0.8, -1.2, -1.0, -1.2, -1.57, 0.0])
    task = pose_task(ur5, UR5_START, UR5_END, via=[{"pose": pose_of(ur5, mid).to_dict()},
                                                    {"position": mid}])
    dp, da = pin_error(ur5, task.via[0].position, task.via[0].pose)
    assert dp < 1e-6 and da < 1e-6
    assert np.allclose(task.via[1].position, mid)
    text = (EXAMPLES / "ur5_pick_place_poses.toml").read_text().replace(
        "[scene]", "[[task.via]]\nposition = [0.8, -1.2, -1.0, -1.2, -1.57, 0.0]\n\n[scene]")
    f = tmp_path / "via.toml"
    f.write_text(text)
    spec = load_spec(f)
    assert np.allclose(spec.task.via[0].position, mid)
    f.write_text(text.replace("position = [0.8, -1.2, -1.0, -1.2, -1.57, 0.0]",
                              "position = [0.8, -1.2]"))
    with pytest.raises(ValueError, match="via 1 position must have 6 values"):
        load_spec(f)


def test_via_posture_in_collision_is_refused(ur5):
    import strongarm as sa

    scene = Scene(floor=-0.35, margin=0.01)
    down = np.array([0.0, 0.5, 0.5, 0.0, 0.0, 0.0])  # the arm folded into the floor
    task = Task(UR5_START, UR5_END, via=[{"position": down}])
    with pytest.raises(InputError, match="via 1 posture"):
        sa.solve(sa.Request(ur5, task, n_splines=4, scene=scene), starts=0, jobs=1)


@pytest.mark.slow
def test_panda_reaches_hand_pose():
    """Done-when 2: the Panda's panda_hand_tcp at [0.5, 0.2, 0.4] m pointing down, set
    down straight, its end posture the NLP's variables held to the pose (the null space
    the optimiser's); the pose checked with Pinocchio's forward kinematics."""
    import strongarm as sa

    spec = load_spec(EXAMPLES / "panda_hand_pose.toml")
    pose = spec.task.end_pose
    assert np.allclose(pose.rotation[:, 2], [0.0, 0.0, -1.0])  # pointing down
    # the URDF's limits: under libfranka's jerk and torque-rate limits (the Panda's default
    # profile) a pose task's ends keep their accelerations free, which the certificate
    # refuses from rest (tests/certify/test_verify.py), so it is not solved there yet
    lim = sa.Limits.from_urdf(spec.robot, profile="none")
    res = sa.solve(sa.Request(spec.robot, spec.task, lim, n_splines=6, n_points=60,
                              scene=spec.scene, max_duration=10.0), starts=1, jobs=1)
    assert res.success, res.message
    assert res.problem.free_end  # 7 joints, an end pose: the end posture is variable
    q_end = res.trajectory.evaluate([res.trajectory.duration], 0)[0]
    dp, da = pin_error(spec.robot, q_end, pose)
    assert dp < 1e-6 and da < 1e-6
    assert res.verification.geometry["passed"]
    saved = res.to_dict()["task"]["end_position"]  # the result says the posture it reached
    assert np.allclose(saved, q_end, atol=1e-12)


def test_frame_speed_bound_holds(ur5):
    """The between-samples bound of the line check: the frame's speed from Pinocchio
    (getFrameVelocity) never exceeds the bound from the joint speeds."""
    kin = FrameKinematics(ur5, "tool0")
    model = ur5.pinocchio_model()
    data = model.createData()
    fid = model.getFrameId("tool0")
    rng = np.random.default_rng(1)
    for _ in range(500):
        q, v = rng.uniform(-3, 3, 6), rng.uniform(-2, 2, 6)
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        vel = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        lin, ang = kin.speed_bound(np.abs(v))
        assert np.linalg.norm(vel.linear) <= lin * (1 + 1e-12)
        assert np.linalg.norm(vel.angular) <= ang * (1 + 1e-12)


def test_free_end_affine_positions_match_casadi():
    """With a free end posture (a redundant arm's end pose) q = A x + b, read off the
    spline rows for the mesh rows, still equals CasADi's Jacobian of the problem's q, and
    the end pose rows hold at the IK branch the guess starts from."""
    from strongarm.nlp.options import ProblemOptions
    from strongarm.nlp.problem import TrajectoryProblem

    sp = load_spec(EXAMPLES / "panda_crate.toml")
    end = pose_of(sp.robot, sp.task.end_position, "panda_hand_tcp")
    task = Task(sp.task.start_position, sp.task.end_position, end_pose=end,
                approach=Line([0, 0, -1], 0.05))
    pb = TrajectoryProblem(sp.robot, task, sp.limits, [4, 5, 3, 4, 6, 4, 4],
                           ProblemOptions(scene=sp.scene, n_points=30))
    assert pb.free_end and pb.n_x == sum(pb.n_knots) + 7 + 1
    pw = pb.pointwise()
    rows = pb._point_rows(np.linspace(0.0, 1.0, 17)).T
    A, b, moves = pw._affine(rows)
    assert moves[-1]  # the end posture moves with x now
    A2, b2 = casadi_affine(pb, rows)
    np.testing.assert_allclose(A, A2, atol=1e-12)
    np.testing.assert_allclose(b, b2, atol=1e-12)
    x = pb.straight_line_guess(2.0)
    assert np.allclose(pb.end_of(x), task.end_position)
    assert np.allclose(pb.trajectory(x).evaluate([2.0], 0)[0], task.end_position)
    g = pw.values(x, pb.parameters())[1]
    rows_end = [i for i, k in enumerate(pb.constraint_kinds) if k[0] == "end_pose"]
    assert len(rows_end) == 7
    assert np.all(g[rows_end[:6]] == pytest.approx(0.0, abs=1e-9))
