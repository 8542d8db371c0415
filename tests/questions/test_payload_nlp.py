"""The payload question as one optimisation (mass as a decision variable) and the
payload-time trade-off curve."""

import json

import numpy as np
import pinocchio as pin
import pytest

from strongarm.cli import main
from strongarm.model.limits import Limits
from strongarm.model.request import Request
from strongarm.model.robots import Payload, PlanarRR, example_robot
from strongarm.model.robots.payload import payload_mass, with_payload_mass
from strongarm.model.task import Task, get_task
from strongarm.nlp.options import ProblemOptions
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.questions.curve import parse_durations, payload_curve
from strongarm.questions.payload import max_payload

# Limits of the README's payload example (N*m): the unloaded RR arm cannot hold T1's
# straight path at rest with them (static capacity 0), yet a swing carries a payload.
T1_LIMITS = [0.409, 0.121]


def _tau_of_problem(pb, x, s):
    rows = pb._point_rows(np.atleast_1d(s))
    return np.array([np.asarray(pb.point_function(x, r, 1.0, 1.0)[1]).ravel() for r in rows])


def test_payload_dynamics_are_affine_in_the_mass_rr():
    # tau(m) of the payload NLP equals the RR arm built with that payload (independent
    # model: PlanarRR's own closed form with the point mass at the tip)
    robot = PlanarRR()
    pb = TrajectoryProblem(robot, get_task("T1"), Limits.symmetric(T1_LIMITS), 4,
                           ProblemOptions(objective="payload", payload_scale=0.05))
    rng = np.random.default_rng(3)
    for m in (0.0, 0.013, 0.2, 3.0):
        x = pb.random_guess(rng)
        x[-1] = m / 0.05
        s = np.linspace(0.0, 1.0, 9)
        q, qd, qdd = pb.trajectory(x).states(s * pb.duration_of(x))
        ref = PlanarRR(payload_mass=m).inverse_dynamics(q, qd, qdd)
        assert _tau_of_problem(pb, x, s) == pytest.approx(ref, abs=1e-11)
        assert pb.payload_of(x) == pytest.approx(m)


def test_payload_dynamics_match_pinocchio_on_the_ur5():
    robot = example_robot("ur5", payload=Payload(2.0, offset=(0.0, 0.0, 0.05), frame="tool0",
                                                 inertia=0.01))
    task = Task(start_position=[0, -1.57, 1.57, -1.57, -1.57, 0],
                end_position=[0.3, -1.4, 1.4, -1.57, -1.57, 0])
    pb = TrajectoryProblem(robot, task, robot.default_limits(), 3,
                           ProblemOptions(objective="payload", n_points=20))
    x = pb.random_guess(np.random.default_rng(0))
    x[pb.t_index] = 2.0
    x[-1] = 7.5  # kg (payload_scale 1): the inertia scales to 0.01 * 7.5 / 2
    heavy = pb.robot_at(x)
    assert payload_mass(heavy) == pytest.approx(7.5)
    model = heavy.pinocchio_model()
    data = model.createData()
    s = np.array([0.1, 0.5, 0.9])
    q, qd, qdd = pb.trajectory(x).states(s * 2.0)
    ref = np.array([pin.rnea(model, data, q[i], qd[i], qdd[i]) for i in range(3)])
    assert _tau_of_problem(pb, x, s) == pytest.approx(ref, abs=1e-8)


def test_inertia_scales_with_the_mass():
    robot = example_robot("ur5", payload=Payload(2.0, frame="tool0", inertia=0.02))
    assert with_payload_mass(robot, 4.0)._init_args[3].inertia == pytest.approx(0.04)
    assert with_payload_mass(robot, 0.0)._init_args[3].inertia == pytest.approx(0.0)
    with pytest.raises(ValueError, match="payload mass must be finite and >= 0 kg"):
        with_payload_mass(robot, -1.0)


@pytest.mark.slow
def test_nlp_payload_is_certified_and_at_least_the_bisection():
    robot, task, lim = PlanarRR(), get_task("T1"), Limits.symmetric(T1_LIMITS)
    nlp = max_payload(Request(robot, task, lim, n_splines=6), starts=16, seed=0, jobs=2,
                      max_mass=1e3)
    assert nlp.trajectory.success and nlp.trajectory.verification.passed
    m = nlp.max_payload_kg
    assert m > 0 and nlp.static_capacity_kg == 0 and nlp.ratio is None
    # certified with the payload attached: the JSON's robot carries it, and its torques
    # are those of an independently built arm with that payload
    d = nlp.to_dict()
    assert d["trajectory"]["payload_kg"] == pytest.approx(m)
    t = nlp.trajectory
    ref = PlanarRR(payload_mass=m).inverse_dynamics(t.q, t.qd, t.qdd)
    assert t.tau == pytest.approx(ref, abs=1e-10)
    assert np.all(np.abs(t.tau) <= np.array(T1_LIMITS) * (1 + 1e-6))
    bis = max_payload(Request(robot, task, lim, n_splines=6), starts=4, seed=0, jobs=2,
                      method="bisect", resolution=0.02, max_mass=1e3)
    assert m >= bis.max_payload_kg * (1 - 0.02)


@pytest.mark.slow
def test_trade_off_curve_never_falls():
    robot, task, lim = PlanarRR(), get_task("T1"), Limits.symmetric(T1_LIMITS)
    curve = payload_curve(Request(robot, task, lim, n_splines=6), durations=[3.0, 1.0, 1.5],
                          starts=8, seed=0, jobs=2, max_mass=1e3)
    bounds = [p["max_duration_s"] for p in curve.points]
    assert bounds == [1.0, 1.5, 3.0]  # sorted
    masses = [p["max_payload_kg"] or 0.0 for p in curve.points]
    assert masses == sorted(masses)
    for p, r in zip(curve.points, curve.results, strict=True):
        if p["verified"]:
            assert p["duration_s"] <= p["max_duration_s"] + 1e-9
            assert r.trajectory.success


def test_parse_durations():
    assert parse_durations("1, 1.5,2x") == [(1.0, False), (1.5, False), (2.0, True)]
    with pytest.raises(ValueError, match="'abc' is not a number of seconds"):
        parse_durations("1,abc")
    with pytest.raises(ValueError, match="durations must be finite and > 0"):
        parse_durations("0")
    with pytest.raises(ValueError, match="give 1 to 50 values"):
        parse_durations(",".join(["1"] * 51))


@pytest.mark.parametrize("extra, match", [
    (["--csv", "c.csv"], "--csv and --plot draw the trade-off curve"),
    (["--durations", "1,abc"], "--durations:"),
    (["--durations", "1", "--method", "bisect"], "--durations needs --method nlp"),
    (["--durations", "1", "--csv", "c.txt"], "must end with .csv"),
    (["--limits", "50%", "75%"], "absolute torques in N*m"),
])
def test_bad_payload_input(extra, match, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = ["payload", "--task", "T1", "--no-progress"]
    if "--limits" not in extra:
        argv += ["--limits", "0.409", "0.121"]
    assert main(argv + extra) == 2
    assert match in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_payload_spec_refuses_command_line_limits(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text('[robot]\nbuiltin = "planar_rr"\n[limits]\ntorque = [1, 1]\n[task]\n'
                    'start_position = [0, 0]\nend_position = [1, 1]\n')
    assert main(["payload", str(spec), "--limits", "1", "1", "--no-progress"]) == 2
    assert "--limits in the file" in capsys.readouterr().err
    assert main(["payload", str(spec), "--payload-frame", "tool0", "--no-progress"]) == 2


@pytest.mark.slow
def test_cli_payload_curve_writes_table_csv_figure_json(tmp_path, capsys):
    out, csv, png = tmp_path / "p.json", tmp_path / "c.csv", tmp_path / "c.png"
    code = main(["payload", "--task", "T1", "--limits", "0.409", "0.121", "--starts", "8",
                 "--durations", "1.5,3", "--out", str(out), "--csv", str(csv), "--plot",
                 str(png), "--no-progress", "--jobs", "2"])
    assert code == 0
    d = json.loads(out.read_text())
    assert [p["max_duration_s"] for p in d["curve"]] == [1.5, 3.0]
    assert d["curve"][1]["max_payload_kg"] >= d["curve"][0]["max_payload_kg"]
    assert csv.read_text().splitlines()[1].startswith("max_duration_s,")
    assert png.stat().st_size > 0
    assert "bound on T (s)" in capsys.readouterr().out
    # the HTML report of a payload result shows the answer and the curve
    page = tmp_path / "r.html"
    assert main(["report", str(out), "--out", str(page)]) == 0
    html = page.read_text()
    assert 'id="payload"' in html and "bound on T (s)" in html and "<polyline" in html
