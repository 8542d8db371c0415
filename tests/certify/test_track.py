"""``strongarm track``: the plan under feed-forward + PD with a payload of the wrong mass,
on the arm's reference (Pinocchio) dynamics, the command saturated at the limits."""

from __future__ import annotations

import json

import numpy as np
import pytest
from locations import DATA, EXAMPLES

import strongarm as sa
from strongarm.cli import main

ERRORS = (0.0, 0.05, 0.10, 0.20)


@pytest.fixture(scope="module")
def planar():
    """A time-optimal planar RR plan carrying 50 g at the tip (its torques ride the
    limits, so any extra mass must show)."""
    robot = sa.PlanarRR(payload_mass=0.05)
    limits = sa.Limits.percent_of_static(robot, [100, 150])
    res = sa.solve(sa.Request(robot, sa.paper_task("T2"), limits, n_splines=4), starts=2,
                   jobs=1, init="random", transcription=False)
    assert res.success
    return res


def test_errors_never_decrease_with_the_mass_error(planar):
    runs = [sa.track(planar, e) for e in ERRORS]
    errs = [r.max_tracking_error for r in runs]
    assert all(b >= a for a, b in zip(errs, errs[1:], strict=False)), errs
    # the planned mass tracks to integration accuracy (rtol = atol = 1e-10)
    assert runs[0].success and errs[0] < 1e-8 and runs[0].final_state_error < 1e-8
    assert runs[0].saturated_fraction == 0.0
    assert errs[1] > 1e3 * errs[0]  # a wrong mass is seen
    for r in runs:
        assert r.peak_torque_use <= 1.0 + 1e-12  # saturation holds the command
        assert r.mass_true_kg == pytest.approx(0.05 * (1 + r.mass_error))
    lighter = sa.track(planar, -0.10)
    assert lighter.max_tracking_error > 1e3 * errs[0]


def test_simulated_torques_are_the_saturated_command(planar):
    """Recompute the command at the stored samples from its definition: planned torque
    (the planner's inverse dynamics) + PD, clipped at the limits."""
    tr = sa.track(planar, 0.10)
    robot, lim = planar.problem.robot, planar.problem.limits
    q_d, qd_d, qdd_d = planar.trajectory.states(tr.t)
    ff = robot.inverse_dynamics(q_d, qd_d, qdd_d)
    cmd = ff + tr.kp * (q_d - tr.q) + tr.kd * (qd_d - tr.qd)
    np.testing.assert_allclose(tr.tau_command, np.clip(cmd, lim.torque_lower, lim.torque_upper),
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr.error, tr.q - q_d, atol=0)
    # default gains: critically damped at 5 Hz on the inertia at the start posture
    a = np.diag(robot.mass_matrix(planar.problem.task.start_position))
    w = 2 * np.pi * 5.0
    np.testing.assert_allclose(tr.kp, a * w**2, rtol=1e-12)
    np.testing.assert_allclose(tr.kd, 2 * a * w, rtol=1e-12)


def test_stiffer_gains_track_closer(planar):
    soft = sa.track(planar, 0.05, bandwidth_hz=2.0)
    stiff = sa.track(planar, 0.05, bandwidth_hz=20.0)
    assert stiff.max_tracking_error < soft.max_tracking_error


def test_cli_track_writes_json_and_plot(tmp_path, planar, capsys):
    src, out, fig = tmp_path / "p.json", tmp_path / "tr.json", tmp_path / "tr.png"
    planar.save(str(src))
    assert main(["track", str(src), "--mass-error", "10%", "--out", str(out),
                 "--plot", str(fig)]) == 0
    text = capsys.readouterr().out
    assert "gains              from the inertia at the start posture" in text
    assert "kp (N*m/rad)" in text and "max tracking error" in text
    data = json.loads(out.read_text())
    again = sa.track(planar, 0.10)
    assert data["format"] == "strongarm.tracking/1"
    assert data["max_tracking_error"] == pytest.approx(again.max_tracking_error, rel=1e-9)
    assert data["units"]["error"] == "rad" and fig.stat().st_size > 1000
    assert main(["track", str(src), "--mass-error=-5%", "--kp", "2", "--kd", "0.1"]) == 0
    assert "kp and kd given" in capsys.readouterr().out


@pytest.mark.parametrize("argv, match", [
    (["--mass-error", "x"], "--mass-error: expected a percentage"),
    (["--mass-error=-150%"], "--mass-error must be between -100% and"),
    (["--kp", "1,2,3"], "--kp needs 1 or 2 values"),
    (["--kd", "-1"], "--kd must be >= 0"),
    (["--bandwidth", "0"], "--bandwidth must be in"),
    (["--out", "/no/such/dir/x.json"], "--out: directory .* does not exist"),
    (["--plot", "x.txt"], "--plot: file name must end with"),
])
def test_bad_track_input(argv, match, tmp_path, planar, capsys, monkeypatch):
    import re

    monkeypatch.chdir(tmp_path)
    src = tmp_path / "p.json"
    planar.save(str(src))
    assert main(["track", str(src), *argv]) == 2
    assert re.search(match, capsys.readouterr().err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json"]


def test_plan_without_payload_or_unverified_is_refused(tmp_path, capsys):
    data = json.loads((DATA / "t1_result.json").read_text())
    src = tmp_path / "t1.json"
    src.write_text(json.dumps(data))
    assert main(["track", str(src)]) == 2
    assert "carries no payload" in capsys.readouterr().err
    assert main(["track", str(src), "--mass-error", "0%"]) == 0  # nothing to scale: fine
    src.write_text(json.dumps(data | {"success": False}))
    assert main(["track", str(src), "--mass-error", "0%"]) == 2
    assert "did not pass verification" in capsys.readouterr().err


@pytest.mark.slow
def test_ur5_example_tracking(tmp_path, capsys):
    """The UR5 plan (optimised: two NLP starts after the path-timed plan) at 0, 5, 10,
    20 % extra payload. (The path-timed plan alone holds the part at 98 % of a limit along
    its path: 5 % more and the arm falls whatever the mass error beyond, so the errors stop
    growing.)"""
    result = tmp_path / "ur5.json"
    assert main(["solve", str(EXAMPLES / "ur5_payload.toml"), "--starts", "2", "--jobs", "1",
                 "--improve", "--time-limit", "300", "--no-progress", "--out",
                 str(result)]) == 0
    errs = []
    for e in ERRORS:
        out = tmp_path / f"tr{e:g}.json"
        assert main(["track", str(result), "--mass-error", f"{100 * e:g}%",
                     "--out", str(out)]) == 0
        errs.append(json.loads(out.read_text())["max_tracking_error"])
    assert all(b >= a for a, b in zip(errs, errs[1:], strict=False)), errs
    assert errs[0] < 1e-8


def test_report_shows_the_tracking_check(planar, tmp_path, capsys):
    import xml.etree.ElementTree as ET

    src, trk, out = tmp_path / "p.json", tmp_path / "tr.json", tmp_path / "r.html"
    planar.save(str(src))
    assert main(["track", str(src), "--mass-error", "10%", "--out", str(trk)]) == 0
    assert main(["report", str(src), "--tracking", str(trk), "--out", str(out)]) == 0
    page = out.read_text()
    section = page[page.index('<section id="tracking">'):]
    section = section[:section.index("</section>")]
    assert "+10 %" in section and "max tracking error" in section
    svgs = [s[:s.index("</svg>") + 6] for s in section.split("<svg")[1:]]
    assert len(svgs) == 2
    for svg in svgs:  # well-formed, one line per joint
        assert len(ET.fromstring("<svg" + svg).findall("polyline")) == 2
    capsys.readouterr()
    assert main(["report", str(src), "--tracking", str(src), "--out", str(out)]) == 2
    assert "--tracking: " in capsys.readouterr().err
