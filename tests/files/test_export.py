"""``strongarm export``: a verified plan at a controller's rate, as CSV, ROS 2 YAML and a
rosbag2 -- every point defined by t = k / rate (then T), every value the spline's own,
every file read back by an independent reader (numpy, PyYAML, rosbags)."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from locations import DATA as DATA_DIR
from locations import EXAMPLES

import strongarm as sa
from strongarm.cli import main
from strongarm.files.exports import controller_times, retimed_duration

DATA = DATA_DIR / "t1_result.json"  # a verified planar RR plan (T1)


def _csv(path: Path) -> tuple[list[str], list[str], np.ndarray]:
    lines = path.read_text().splitlines()
    head = [ln for ln in lines if ln.startswith("#")]
    cols = lines[len(head)].split(",")
    return head, cols, np.loadtxt(path, delimiter=",", comments="#", skiprows=len(head) + 1)


def _expected_times(T: float, rate: float) -> np.ndarray:
    """The definition, written out independently of the module: k / rate for
    k = 0 .. floor(T rate), then T unless T rate is whole."""
    n = T * rate
    if abs(n - round(n)) <= 1e-9 * max(1.0, n):
        t = [k / rate for k in range(round(n) + 1)]
        t[-1] = T
        return np.array(t)
    return np.array([k / rate for k in range(math.floor(n) + 1)] + [T])


def _check_points(plan_traj, robot, t, q, qd, qdd, tau, task):
    """Every value is the spline's at its time; torques match Pinocchio's RNEA; the last
    point is the task's end state."""
    import pinocchio as pin

    np.testing.assert_array_equal(q, plan_traj.evaluate(t, 0))
    np.testing.assert_array_equal(qd, plan_traj.evaluate(t, 1))
    np.testing.assert_array_equal(qdd, plan_traj.evaluate(t, 2))
    model = robot.pinocchio_model()
    data = model.createData()
    ref = np.array([pin.rnea(model, data, *row) for row in zip(q, qd, qdd, strict=True)])
    np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-9 * max(1.0, np.abs(ref).max()))
    assert np.max(np.abs(q[-1] - task.end_position)) <= 1e-9
    assert np.max(np.abs(qd[-1] - task.end_velocity)) <= 1e-9


@pytest.fixture(scope="module")
def saved():
    return sa.load_result(str(DATA))


@pytest.fixture(scope="module")
def velocity_bound():
    """A planar plan bound by its velocity limit with a wide torque margin, so that
    slowing it down (retiming) keeps it within every limit."""
    robot = sa.PlanarRR()
    limits = sa.Limits.percent_of_static(robot, [400, 400], max_velocity=[4.0, 4.0])
    res = sa.solve(sa.Request(robot, sa.paper_task("T1"), limits, n_splines=4), starts=2,
                   jobs=1, init="random", transcription=False)
    assert res.success
    return res


@pytest.mark.parametrize("T, rate", [(0.7592400197336592, 500.0), (1.0, 125.0), (0.93, 500.0),
                                     (0.0031, 500.0), (2.4615884, 125.0), (1e-3, 1e4)])
def test_controller_times_follow_the_definition(T, rate):
    t, whole = controller_times(T, rate)
    np.testing.assert_array_equal(t, _expected_times(T, rate))
    assert t[0] == 0.0 and t[-1] == T and np.all(np.diff(t) > 0)
    assert np.all(np.diff(t)[:-1] == pytest.approx(1.0 / rate, rel=1e-12))
    assert 0 < t[-1] - t[-2] <= 1.0 / rate * (1 + 1e-9)
    assert whole == (abs(T * rate - round(T * rate)) <= 1e-9 * max(1.0, T * rate))
    Tr = retimed_duration(T, rate)
    assert Tr >= T and Tr - T < 1.0 / rate
    assert abs(Tr * rate - round(Tr * rate)) <= 1e-9 * Tr * rate


@pytest.mark.parametrize("rate", [125.0, 500.0])
def test_planar_csv_holds_the_spline(tmp_path, saved, rate):
    out = tmp_path / "t1.csv"
    assert main(["export", str(DATA), "--rate", f"{rate:g}", "--out", str(out)]) == 0
    head, cols, a = _csv(out)
    assert cols == ["t"] + [f"{k}_joint{j}" for k in ("q", "qd", "qdd", "tau") for j in (1, 2)]
    assert any("joints: joint1, joint2" in h for h in head)
    assert any("units: t s; q rad; qd rad/s; qdd rad/s^2; tau N*m" in h for h in head)
    assert any("a shorter last period" in h for h in head)
    t = a[:, 0]
    T = saved.trajectory.duration
    np.testing.assert_array_equal(t, _expected_times(T, rate))
    robot = sa.PlanarRR()
    _check_points(saved.trajectory, robot, t, a[:, 1:3], a[:, 3:5], a[:, 5:7], a[:, 7:9],
                  saved.task)
    # the Python API gives the same numbers
    s = saved.sample(rate=rate)
    np.testing.assert_array_equal(np.column_stack([s[k] for k in ("t", "q", "qd", "qdd",
                                                                   "tau")]), a)


def test_ros2_yaml_is_the_same_message(tmp_path, saved):
    yaml = pytest.importorskip("yaml")
    out, csv = tmp_path / "t1.yaml", tmp_path / "t1.csv"
    assert main(["export", str(DATA), "--rate", "500", "--format", "ros2",
                 "--out", str(out)]) == 0
    assert main(["export", str(DATA), "--rate", "500", "--out", str(csv)]) == 0
    _, _, a = _csv(csv)
    msg = yaml.safe_load(out.read_text())
    assert msg["joint_names"] == ["joint1", "joint2"]
    assert msg["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    pts = msg["points"]
    assert len(pts) == a.shape[0]
    for p, row in zip(pts, a, strict=True):
        assert p["positions"] == row[1:3].tolist() and p["velocities"] == row[3:5].tolist()
        assert p["accelerations"] == row[5:7].tolist() and p["effort"] == row[7:9].tolist()
        ns = round(row[0] * 1e9)
        assert p["time_from_start"] == {"sec": ns // 10**9, "nanosec": ns % 10**9}


def _read_bag(path: Path) -> list:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(path) as reader:
        conns = list(reader.connections)
        assert [c.msgtype for c in conns] == ["trajectory_msgs/msg/JointTrajectory"]
        return [store.deserialize_cdr(raw, conns[0].msgtype)
                for _c, _ts, raw in reader.messages()]


def test_bag_reads_back_with_rosbags(tmp_path, saved):
    bag, csv = tmp_path / "t1_bag", tmp_path / "t1.csv"
    assert main(["export", str(DATA), "--rate", "500", "--format", "mcap",
                 "--out", str(bag)]) == 0
    assert main(["export", str(DATA), "--rate", "500", "--out", str(csv)]) == 0
    assert (bag / "metadata.yaml").is_file() and (bag / "t1_bag.mcap").is_file()
    assert "storage_identifier: mcap" in (bag / "metadata.yaml").read_text()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".tmp")]
    _, _, a = _csv(csv)
    (msg,) = _read_bag(bag)
    assert list(msg.joint_names) == ["joint1", "joint2"]
    assert len(msg.points) == a.shape[0]
    for p, row in zip(msg.points, a, strict=True):
        for field, cols in (("positions", slice(1, 3)), ("velocities", slice(3, 5)),
                            ("accelerations", slice(5, 7)), ("effort", slice(7, 9))):
            np.testing.assert_array_equal(getattr(p, field), row[cols])
        ns = p.time_from_start.sec * 10**9 + p.time_from_start.nanosec
        assert ns == round(row[0] * 1e9)


def test_message_round_trips_through_the_ros2_typestore(saved):
    """Serialised with rosbags' own ROS 2 type definitions (another distribution's than
    the bag's) and read back: every field survives."""
    from rosbags.typesys import Stores, get_typestore

    from strongarm.files.exports import MSGTYPE, ros_message, sample

    s = sample(saved, 250.0)
    for store in (get_typestore(Stores.ROS2_HUMBLE), get_typestore(Stores.ROS2_JAZZY)):
        raw = store.serialize_cdr(ros_message(s, store), MSGTYPE)
        back = store.deserialize_cdr(raw, MSGTYPE)
        assert list(back.joint_names) == list(s.joint_names)
        got = np.array([np.concatenate([p.positions, p.velocities, p.accelerations,
                                        p.effort]) for p in back.points])
        np.testing.assert_array_equal(got, np.hstack([s.q, s.qd, s.qdd, s.tau]))


def test_retime_stretches_to_whole_periods_and_reverifies(tmp_path, velocity_bound):
    res = velocity_bound
    rate = 128.0
    T = res.duration
    assert abs(T * rate - round(T * rate)) > 1e-6  # not whole already
    s = res.export(str(tmp_path / "r.csv"), rate, retime=True)
    assert s.retimed and s.whole and s.original_duration == T
    Tr = math.ceil(T * rate) / rate
    assert s.duration == pytest.approx(Tr, rel=1e-12)
    _, _, a = _csv(tmp_path / "r.csv")
    np.testing.assert_allclose(np.diff(a[:, 0]), 1.0 / rate, rtol=1e-12)
    # the stretched spline: the same knots over Tr, and it passes an independent verify
    pb = res.problem
    from strongarm.model.spline import SplineTrajectory

    stretched = SplineTrajectory(pb.task.start_position, pb.task.start_velocity,
                                 pb.task.end_position, pb.task.end_velocity,
                                 res.trajectory.knots, s.duration)
    _check_points(stretched, pb.robot, a[:, 0], a[:, 1:3], a[:, 3:5], a[:, 5:7], a[:, 7:9],
                  pb.task)
    assert sa.verify(sa.Request(pb.robot, pb.task, pb.limits), trajectory=stretched).passed
    # a time-optimal plan rides its torque limits: slowed, it breaks them -> exit 1
    code = main(["export", str(DATA), "--rate", "500", "--retime", "--out",
                 str(tmp_path / "t1.csv")])
    assert code == 1 and not (tmp_path / "t1.csv").exists()


def test_saved_result_retime_needs_verify(saved, tmp_path):
    with pytest.raises(ValueError, match="pass verify=strongarm.verify"):
        saved.export(str(tmp_path / "x.csv"), 500, retime=True)
    with pytest.raises(ValueError, match="not both|k or a rate"):
        saved.sample(5, rate=500)


def _baseline_like(t1: dict) -> dict:
    """The fields of a time-optimal (bang-bang) result's JSON (TimeOptimalResult.to_dict):
    samples and switch times, no knots and no format."""
    return {"success": True, "status": 0, "method": "direct", "duration": t1["duration"],
            **{k: t1[k] for k in ("t", "q", "qd", "qdd", "tau", "limits", "task", "robot")},
            "switch_times": [[0.3], [0.4]], "arcs": []}


@pytest.mark.parametrize("case, match", [
    ("rate0", r"--rate must be in \(0, 10000\] Hz"),
    ("rate-", r"--rate must be in \(0, 10000\] Hz"),
    ("rate+", r"--rate must be in \(0, 10000\] Hz"),
    ("ratenan", r"--rate must be in \(0, 10000\] Hz"),
    ("unverified", "did not pass verification"),
    ("baseline", r"is not a spline plan \(a time-optimal \(bang-bang\) baseline\)"),
    ("nodir", "--out: directory .* does not exist"),
    ("suffix", "--out: a csv file name must end with .csv"),
    ("bagexists", "--out: .* already exists"),
    ("noformat", "--format: cannot tell it from --out"),
    ("missing", "does not exist"),
    ("wrongrobot", "the robot rebuilt from field 'robot' does not reproduce the stored "
                   "torques"),
    ("nourdf", "the robot's URDF '/no/such.urdf' does not exist on this machine"),
])
def test_bad_export_input(case, match, tmp_path, capsys):
    t1 = json.loads(DATA.read_text())
    src = tmp_path / "in.json"
    shutil.copy(DATA, src)
    out = tmp_path / "out.csv"
    args = {"rate": "500", "out": str(out), "format": None}
    if case.startswith("rate"):
        args["rate"] = {"rate0": "0", "rate-": "-5", "rate+": "20000", "ratenan": "nan"}[case]
    elif case == "unverified":
        src.write_text(json.dumps(t1 | {"success": False}))
    elif case == "baseline":
        src.write_text(json.dumps(_baseline_like(t1)))
    elif case == "nodir":
        args["out"] = str(tmp_path / "no" / "x.csv")
    elif case == "suffix":
        args["out"], args["format"] = str(tmp_path / "x.txt"), "csv"
    elif case == "bagexists":
        (tmp_path / "bag").mkdir()
        args["out"], args["format"] = str(tmp_path / "bag"), "mcap"
    elif case == "noformat":
        args["out"] = str(tmp_path / "x.dat")
    elif case == "missing":
        src = tmp_path / "none.json"
    elif case == "wrongrobot":  # a heavier link 2 than the plan was made for
        robot = t1["robot"] | {"links": [t1["robot"]["links"][0],
                                         t1["robot"]["links"][1] | {"mass": 0.2}]}
        src.write_text(json.dumps(t1 | {"robot": robot}))
    elif case == "nourdf":
        src.write_text(json.dumps(t1 | {"robot": {"name": "ur5", "urdf": "/no/such.urdf",
                                                  "joint_names": ["a", "b"]}}))
    before = sorted(p.name for p in tmp_path.iterdir())
    argv = ["export", str(src), "--rate", args["rate"], "--out", args["out"]]
    if args["format"]:
        argv += ["--format", args["format"]]
    assert main(argv) == 2
    assert re.search(match, capsys.readouterr().err)
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


@pytest.mark.slow
def test_ur5_example_at_125_and_500_hz(tmp_path):
    """The UR5 example solved once (two starts), exported at both rates in all formats."""
    from strongarm.files.plans import plan_of

    result = tmp_path / "ur5.json"
    assert main(["solve", str(EXAMPLES / "ur5_payload.toml"), "--starts", "2", "--jobs", "1",
                 "--no-progress", "--out", str(result)]) == 0
    saved = sa.load_result(str(result))
    plan = plan_of(saved)
    names = list(plan.robot.joint_names)
    assert names[0] == "shoulder_pan_joint" and len(names) == 6
    for rate in (125.0, 500.0):
        csv, yml, bag = (tmp_path / f"u{rate:g}.csv", tmp_path / f"u{rate:g}.yaml",
                         tmp_path / f"u{rate:g}_bag")
        for fmt, out in (("csv", csv), ("ros2", yml), ("mcap", bag)):
            assert main(["export", str(result), "--rate", f"{rate:g}", "--format", fmt,
                         "--out", str(out)]) == 0
        _, cols, a = _csv(csv)
        assert cols[1] == "q_shoulder_pan_joint"
        t = a[:, 0]
        np.testing.assert_array_equal(t, _expected_times(plan.trajectory.duration, rate))
        d = 6
        q, qd, qdd, tau = (a[:, 1 + i * d:1 + (i + 1) * d] for i in range(4))
        _check_points(plan.trajectory, plan.robot, t, q, qd, qdd, tau, plan.task)
        import yaml

        msg = yaml.safe_load(yml.read_text())
        assert msg["joint_names"] == names and len(msg["points"]) == t.size
        assert all(p["positions"] == row.tolist() for p, row in zip(msg["points"], q,
                                                                    strict=True))
        (bmsg,) = _read_bag(bag)
        got = np.array([np.concatenate([p.positions, p.velocities, p.accelerations,
                                        p.effort]) for p in bmsg.points])
        np.testing.assert_array_equal(got, np.hstack([q, qd, qdd, tau]))
