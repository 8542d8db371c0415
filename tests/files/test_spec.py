"""Payloads, richer limits, spec files (URDF arms)."""

import json

import numpy as np
import pinocchio as pin
import pytest

from strongarm.certify.verification import check_limits, verify_x
from strongarm.cli import main
from strongarm.files.spec import load_spec
from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarArm, PlanarLink, PlanarRR
from strongarm.model.task import Task, get_task
from strongarm.nlp.options import ProblemOptions
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.planning.planner import solve
from strongarm.questions.payload import static_capacity, with_payload_mass


def test_static_capacity_of_paper_limits_is_zero():
    # At 50 %/75 % of static effort the bare arm cannot hold itself horizontally, and
    # T1's straight path passes within 0.09 rad of that posture.
    robot = PlanarRR()
    cap, why = static_capacity(robot, get_task("T1"), Limits.symmetric([0.409, 0.121]))
    assert cap == 0.0 and "unloaded arm needs" in why


def test_static_capacity_closed_form():
    # One horizontal-start link, rest to rest from -90 deg to 0 deg: the worst posture is
    # horizontal, where holding m at the tip (L = 0.3 m) with a massless link needs
    # m g L <= tau_max  ->  m = tau_max / (g L).
    arm = PlanarArm([PlanarLink(0.3, 0.0, 0.15, 0.0)])
    task = Task([-np.pi / 2], [0.0])
    cap, _ = static_capacity(arm, task, Limits.symmetric([1.0]))
    assert cap == pytest.approx(1.0 / (9.81 * 0.3), rel=1e-9)


def test_payload_changes_dynamics_like_pinocchio():
    robot = with_payload_mass(PlanarRR(), 0.2)
    model = robot.pinocchio_model()
    data = model.createData()
    q, qd, qdd = np.array([0.3, -0.7]), np.array([1.0, 2.0]), np.array([-3.0, 4.0])
    assert robot(q, qd, qdd) == pytest.approx(pin.rnea(model, data, q, qd, qdd), abs=1e-10)
    assert robot.gravity_torque([0, 0])[1] == pytest.approx(
        9.81 * (0.115 * 0.143 + 0.2 * 0.286), rel=1e-12)


def test_torque_speed_line_rejects_fast_trajectory():
    robot = PlanarRR()
    lim = Limits.symmetric([1.0, 1.0], stall_torque=[1.0, 1.0], no_load_speed=[2.0, 2.0])
    pb = TrajectoryProblem(robot, get_task("T1"), lim, 6)
    x = pb.straight_line_guess(0.5)  # ~6 rad/s on joint 1: far past the 2 rad/s line
    check = check_limits(pb, x)
    assert check.by_kind["torque_speed"] > 0.5
    rep = verify_x(pb, x)
    assert not rep.passed and any("torque_speed limit exceeded" in r for r in rep.reasons)


def test_single_joint_with_torque_speed_and_jerk_limits_solves():
    arm = PlanarArm([PlanarLink(0.3, 0.0, 0.0, 0.01)], gravity=0.0)
    lim = Limits.symmetric([1.0], stall_torque=[1.2], no_load_speed=[6.0], max_jerk=[2000.0],
                           max_velocity=[5.0])
    pb = TrajectoryProblem(arm, Task([0.0], [1.0]), lim, 4, ProblemOptions(n_points=40))
    res = solve(pb, starts=2, seed=0, init="random")
    assert res.success, res.message
    s = res.sample(501)
    line = np.abs(s["tau"][:, 0] + 1.2 * s["qd"][:, 0] / 6.0)
    assert np.all(line <= 1.2 * (1 + 1e-6))
    assert np.all(np.abs(s["qd"]) <= 5.0 * (1 + 1e-6))
    assert np.all(np.abs(res.trajectory.segment_jerk()[0]) <= 2000.0 * (1 + 1e-9))
    # Minimum time for bang-bang torque 1 N*m on I = 0.01 kg m^2 is 2 sqrt(1 * 0.01 / 1)
    # = 0.2 s; the speed line and smoothness can only make it slower.
    assert res.duration > 0.2


def test_energy_objective_differs_from_time():
    arm = PlanarArm([PlanarLink(0.3, 0.0, 0.0, 0.01)], gravity=0.0)
    lim = Limits.symmetric([1.0])
    task = Task([0.0], [1.0])
    fast = solve(TrajectoryProblem(arm, task, lim, 3, ProblemOptions(n_points=30)), starts=1)
    slow = solve(TrajectoryProblem(arm, task, lim, 3, ProblemOptions(
        n_points=30, objective="weighted", time_weight=1.0, energy_weight=10.0)), starts=1)
    assert fast.success and slow.success
    # The effort term penalises torque, so the weighted optimum is slower and cheaper.
    assert slow.duration > fast.duration
    assert slow.problem.energy(slow.x) < fast.problem.energy(fast.x)


def write(tmp_path, text, name="spec.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


GOOD = """
[robot]
urdf = "example:ur5"
[robot.payload]
mass = 2.0
frame = "tool0"
[limits]
torque = [150, 150, 150, 28, 28, 28]
[task]
start_position = [0, -1.57, 1.57, -1.57, -1.57, 0]
end_position = [0.3, -1.4, 1.4, -1.57, -1.57, 0]
"""


@pytest.mark.parametrize("old, new, match", [
    ('frame = "tool0"', 'frame = "gripper"', "gripper"),
    ("mass = 2.0", "mass = -2.0", "mass must be >= 0 kg"),
    ('urdf = "example:ur5"', 'urdf = "example:ur5"\njoints = ["shoulder_pan_joint", "hand"]',
     "hand"),
    ("torque = [150, 150, 150, 28, 28, 28]", "torque = [150, 150]", "must have 6 values"),
    ("torque = [150, 150, 150, 28, 28, 28]", "torque = [150, 150, 150, 28, 28, -28]",
     "max_torque must be > 0"),
    ("[task]", "[task]\nspeed = 3", "unknown key"),
    ('urdf = "example:ur5"', 'urdf = "missing.urdf"', "does not exist"),
    ("end_position = [0.3, -1.4, 1.4, -1.57, -1.57, 0]", "end_position = [0.3, nan, 1.4, -1.57, "
     "-1.57, 0]", "end_position must be finite"),
])
def test_bad_spec_files(tmp_path, old, new, match):
    p = write(tmp_path, GOOD.replace(old, new))
    with pytest.raises((ValueError, KeyError), match=match):
        load_spec(p)


def test_bad_toml_and_missing_section(tmp_path):
    with pytest.raises(ValueError, match="not valid TOML"):
        load_spec(write(tmp_path, "[robot\n"))
    # a URDF arm may leave out [limits] (its URDF's serve); the built-in arm may not
    with pytest.raises(ValueError, match=r"section \[limits\] is missing"):
        load_spec(write(tmp_path, '[robot]\nbuiltin = "planar_rr"\n[task]\n'
                        'start_position = [0, 0]\nend_position = [1, 1]\n'))
    with pytest.raises(ValueError, match=r"section \[task\] is missing"):
        load_spec(write(tmp_path, '[robot]\nurdf = "example:ur5"\n'))
    bad = tmp_path / "robot.urdf"
    bad.write_text("<robot name='x'><link name=")
    with pytest.raises(ValueError, match="URDF"):
        load_spec(write(tmp_path, GOOD.replace('"example:ur5"', '"robot.urdf"')))


def test_cli_bad_spec_exits_2_and_writes_nothing(tmp_path, capsys):
    p = write(tmp_path, GOOD.replace("mass = 2.0", "mass = -1.0"))
    out = tmp_path / "out.json"
    assert main(["solve", str(p), "--out", str(out), "--no-progress"]) == 2
    assert "mass" in capsys.readouterr().err
    assert not out.exists()


def test_ur5_spec_solve_matches_pinocchio(tmp_path):
    p = write(tmp_path, GOOD + "\n[solve]\nsplines = 3\npoints = 30\nstarts = 2\n"
              "init = \"random\"\nmax_duration = 10.0\n")
    out = tmp_path / "ur5.json"
    code = main(["solve", str(p), "--samples", "101", "--out", str(out), "--jobs", "1",
                 "--no-progress"])
    d = json.loads(out.read_text())
    assert code == 0 and d["success"], d["message"]
    spec = load_spec(p)
    model = spec.robot.pinocchio_model()
    data = model.createData()
    q, qd, qdd, tau = (np.array(d[k]) for k in ("q", "qd", "qdd", "tau"))
    ref = np.array([pin.rnea(model, data, q[i], qd[i], qdd[i]) for i in range(len(q))])
    assert np.max(np.abs(ref - tau)) < 1e-8  # includes the 2 kg payload on tool0
    assert np.all(np.abs(tau) <= np.array(d["limits"]["upper"]) * (1 + 1e-6))
    assert d["robot"]["payload"]["mass_kg"] == 2.0
    assert d["robot"]["joint_names"][0] == "shoulder_pan_joint"


@pytest.mark.parametrize("line, match", [
    ('points = "abc"', r"\[solve\] points must be an integer >= 2, got 'abc'"),
    ("seed = 1.5", r"\[solve\] seed must be an integer >= 0"),
    ("starts = true", r"\[solve\] starts must be an integer >= 0, got True"),
    ('init = "warm"', r"\[solve\] init must be one of"),
    ("max_duration = -1", r"\[solve\] max_duration must be a finite number > 0 s"),
    ("splines = [3, 0]", r"\[solve\] splines must be an integer >= 1"),
])
def test_bad_solve_section_values(tmp_path, line, match):
    with pytest.raises(ValueError, match=match):
        load_spec(write(tmp_path, GOOD + "\n[solve]\n" + line + "\n"))


def test_spec_solve_section_is_applied(tmp_path):
    from strongarm.cli._args import SOLVE_DEFAULTS, spec_inputs

    p = write(tmp_path, GOOD + '\n[solve]\ninit = "random"\nsplines = 4\npoints = 30\n')

    class Args:
        spec, task, start_position, limits = str(p), None, None, None

    args = Args()
    for k, v in SOLVE_DEFAULTS.items():
        setattr(args, k, v)
    spec_inputs(args)
    assert (args.init, args.splines, args.points) == ("random", "4", 30)
