"""A plan certified for a payload interval: torque limits imposed at both ends (the
inverse dynamics are affine in the mass), both ends verified independently, margins
beyond the interval reported, the envelope exported; and the dual question."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from locations import EXAMPLES

import strongarm as sa
from strongarm.cli import main
from strongarm.model.robots.payload import with_payload_mass

LO, HI = 0.04, 0.06  # kg at the planar arm's tip


def _rnea(robot, q, qd, qdd) -> np.ndarray:
    import pinocchio as pin

    model = robot.pinocchio_model()
    data = model.createData()
    return np.array([pin.rnea(model, data, *row) for row in zip(q, qd, qdd, strict=True)])


@pytest.fixture(scope="module")
def planar():
    """The planar RR arm's T2 under absolute limits, certified for 40 .. 60 g."""
    robot = sa.PlanarRR(payload_mass=0.05)
    limits = sa.Limits.percent_of_static(robot, [100, 150])
    res = sa.solve(sa.Request(robot, sa.paper_task("T2"), limits, n_splines=4,
                              payload=(LO, HI)), starts=2, jobs=1, init="random",
                   transcription=False)
    assert res.success, res.message
    return res


def test_both_ends_verify_and_a_heavier_mass_breaks_the_bound_limit(planar):
    pb, traj = planar.problem, planar.trajectory
    pi = planar.payload_interval
    assert pi["interval_kg"] == [LO, HI]
    assert pi["ends"]["lower"]["passed"] and pi["ends"]["upper"]["passed"]
    # independently: each mass of the interval passes the public check, with the arm built
    # afresh at that mass (not through with_payload_mass)
    for m in (LO, 0.05, HI):
        assert sa.verify(sa.Request(sa.PlanarRR(payload_mass=m), pb.task, pb.limits),
                         trajectory=traj).passed, m
    # the time-optimal plan rides a torque limit at the upper end: a little heavier breaks it
    upper = pi["ends"]["upper"]["verification"]
    assert -1e-3 < upper["violation_by_kind"]["torque"] <= 1e-6
    heavier = sa.verify(sa.Request(sa.PlanarRR(payload_mass=1.05 * HI), pb.task, pb.limits),
                        trajectory=traj)
    assert not heavier.passed and "torque limit exceeded" in heavier.reasons[0]
    # ... and the result said so: negative margins beyond the upper end, on the grid
    lo_m, hi_m = pi["holds_kg"]
    assert lo_m <= LO and HI <= hi_m < 1.05 * HI
    above = [p for p in pi["at"] if p["mass_kg"] > hi_m]
    assert above and all(p["torque_margin"] < 0 for p in above)
    inside = [p for p in pi["at"] if LO <= p["mass_kg"] <= HI]
    assert all(p["torque_margin"] >= -1e-6 for p in inside)


def test_torques_at_the_ends_match_rnea_and_bound_every_mass_between(planar):
    traj = planar.trajectory
    t = np.linspace(0.0, traj.duration, 301)
    q, qd, qdd = traj.states(t)
    lim = planar.problem.limits
    ends = [_rnea(sa.PlanarRR(payload_mass=m), q, qd, qdd) for m in (LO, HI)]
    for m, ref in zip((LO, HI), ends, strict=True):  # the planner's model at each end
        np.testing.assert_allclose(with_payload_mass(planar.problem.robot, m)
                                   .inverse_dynamics(q, qd, qdd), ref, atol=1e-12)
    lo, hi = np.minimum(*ends), np.maximum(*ends)
    rng = np.random.default_rng(0)
    for m in rng.uniform(LO, HI, 5):  # affine in the mass: inside the envelope
        tau = _rnea(sa.PlanarRR(payload_mass=m), q, qd, qdd)
        assert np.all(tau >= lo - 1e-12) and np.all(tau <= hi + 1e-12)
        assert np.all(tau <= lim.torque_upper * (1 + 1e-6))
        assert np.all(tau >= lim.torque_lower * (1 + 1e-6))


def test_export_gives_the_midpoint_with_the_envelope(planar, tmp_path):
    src, out = tmp_path / "r.json", tmp_path / "r.csv"
    planar.save(str(src))
    assert json.loads(src.read_text())["payload_range_kg"] == [LO, HI]
    assert main(["export", str(src), "--rate", "500", "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    head = [ln for ln in lines if ln.startswith("#")]
    assert any("payload certified for 0.04 .. 0.06 kg: tau at the midpoint 0.05 kg" in h
               for h in head)
    cols = lines[len(head)].split(",")
    a = np.loadtxt(out, delimiter=",", comments="#", skiprows=len(head) + 1)
    c = {name: a[:, i] for i, name in enumerate(cols)}
    t = c["t"]
    q, qd, qdd = planar.trajectory.states(t)
    ends = [_rnea(sa.PlanarRR(payload_mass=m), q, qd, qdd) for m in (LO, HI)]
    mid = _rnea(sa.PlanarRR(payload_mass=0.5 * (LO + HI)), q, qd, qdd)
    for j in (1, 2):
        np.testing.assert_allclose(c[f"tau_joint{j}"], mid[:, j - 1], atol=1e-12)
        np.testing.assert_allclose(c[f"tau_min_joint{j}"], np.minimum(*ends)[:, j - 1],
                                   atol=1e-12)
        np.testing.assert_allclose(c[f"tau_max_joint{j}"], np.maximum(*ends)[:, j - 1],
                                   atol=1e-12)
    s = planar.sample(rate=500)
    assert np.all(s["tau_min"] <= s["tau"]) and np.all(s["tau"] <= s["tau_max"])


@pytest.mark.parametrize("rng, match", [
    ((0.06, 0.04), "0 <= lower <= upper"), ((-1.0, 1.0), "0 <= lower <= upper"),
    ((np.nan, 1.0), "0 <= lower <= upper"), ((1.0,), "two masses"),
])
def test_bad_payload_range(rng, match):
    with pytest.raises(ValueError, match=match):
        sa.ProblemOptions(payload_range=rng)
    with pytest.raises(ValueError, match="payload objective"):
        sa.ProblemOptions(objective="payload", payload_range=(1.0, 2.0))


def _spec(tmp_path: Path, mass: str, name: str = "ur5.toml") -> Path:
    """The UR5 example with ``mass``, without its scene (the interval is the point here;
    the scene's own tests plan it on the pedestal)."""
    text = (EXAMPLES / "ur5_payload.toml").read_text()
    text = re.sub(r"(?ms)^\[+scene[^\n]*\n.*?(?=^\[(?!\[?scene))", "", text)
    assert "scene" not in text.split("[solve]")[0].split("[task]")[1]
    out = tmp_path / name
    out.write_text(re.sub(r"(?m)^mass = 8\.0$", f"mass = {mass}", text))
    return out


@pytest.mark.parametrize("mass, match", [
    ("[8.5, 7.5]", r"\[robot.payload\]: mass interval must satisfy 0 <= lower <= upper"),
    ("[1.0, 2.0, 3.0]", r"\[robot.payload\]: mass must be a number \(kg\) or an interval"),
    ('["a", 2.0]', r"\[robot.payload\]: mass must be a number \(kg\) or an interval"),
])
def test_bad_spec_interval(tmp_path, mass, match):
    with pytest.raises(ValueError, match=match):
        sa.load_spec(_spec(tmp_path, mass))


def test_spec_interval_is_read(tmp_path):
    spec = sa.load_spec(_spec(tmp_path, "[7.5, 8.5]"))
    assert spec.payload_range == (7.5, 8.5)
    assert spec.robot.describe()["payload"]["mass_kg"] == 8.0


@pytest.mark.parametrize("argv, match", [
    (["--payload-range", "7.5"], "--payload-range needs two masses"),
    (["--payload-range", "8,7"], "--payload-range needs two masses"),
    (["--payload-range", "0.1,x"], "--payload-range: expected numbers"),
    (["--payload-range", "0.04,0.06", "--payload", "0.05"], "not both"),
])
def test_bad_payload_range_option(argv, match, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main(["solve", "--task", "T2", "--limits", "100%", "150%", "--no-progress",
                 "--out", "x.json", *argv])
    assert code == 2 and match in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_dual_widest_interval_around_a_nominal_mass():
    """Widest interval around 50 g under T <= 0.62 s: certified at both ends, and the next
    wider probe failed (bisection to 2 % of the nominal)."""
    robot = sa.PlanarRR(payload_mass=0.05)
    limits = sa.Limits.percent_of_static(robot, [100, 150])
    res = sa.max_payload_interval(sa.Request(robot, sa.paper_task("T2"), limits, n_splines=4,
                                             max_duration=0.62), nominal=0.05, starts=2,
                                  jobs=1, resolution=0.02, init="random")
    assert res.trajectory is not None and res.trajectory.success
    lo, hi = res.interval_kg
    assert lo == pytest.approx(0.05 - res.half_width_kg) and hi == pytest.approx(
        0.05 + res.half_width_kg)
    ends = res.trajectory.payload_interval["ends"]
    assert ends["lower"]["passed"] and ends["upper"]["passed"]
    failed = [p for p in res.probes if not p["success"]]
    assert failed and min(p["half_width_kg"] for p in failed) <= res.half_width_kg + 0.02 * 0.05
    assert res.trajectory.duration <= 0.62
    from strongarm.files.plans import plan_of  # the answer's document exports as a plan

    assert plan_of(res.to_dict()).payload_range == pytest.approx(res.interval_kg)


@pytest.mark.slow
def test_ur5_example_certified_for_7_5_to_8_5_kg(tmp_path, capsys):
    spec = _spec(tmp_path, "[7.5, 8.5]")
    out = tmp_path / "r.json"
    assert main(["solve", str(spec), "--starts", "2", "--jobs", "1", "--no-progress",
                 "--no-self-collision", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "certified for 7.5 .. 8.5 kg: both ends verified" in text
    data = json.loads(out.read_text())
    pi = data["payload_interval"]
    assert data["payload_range_kg"] == [7.5, 8.5]
    assert pi["ends"]["lower"]["passed"] and pi["ends"]["upper"]["passed"]
    assert any(p["mass_kg"] > 8.5 for p in pi["at"])  # the margin beyond is reported
    # torques at both ends vs pinocchio.rnea of arms built afresh from a spec at that mass
    saved = sa.load_result(str(out))
    traj = saved.trajectory
    t = np.linspace(0.0, traj.duration, 101)
    q, qd, qdd = traj.states(t)
    for m in (7.5, 8.5):
        fresh = sa.load_spec(_spec(tmp_path, f"{m}", f"ur5_{m}.toml")).robot
        ref = _rnea(fresh, q, qd, qdd)
        ours = with_payload_mass(sa.load_spec(spec).robot, m).inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(ours, ref, atol=1e-9)
        if m == 8.5:  # the end whose torque limit binds, re-checked with the fresh arm
            assert sa.verify(sa.Request(fresh, saved.task, saved.limits), trajectory=traj).passed


@pytest.mark.parametrize("argv, match", [
    (["--around", "-1"], "--around must be a mass > 0 kg"),
    (["--around", "0.05", "--durations", "1,2"], "--around answers its own question"),
])
def test_bad_dual_option(argv, match, capsys):
    code = main(["payload", "--task", "T2", "--limits", "0.6", "0.2", "--no-progress", *argv])
    assert code == 2 and match in capsys.readouterr().err


def test_report_shows_the_payload_interval(planar, tmp_path):
    from strongarm.display.report import write_report

    out = tmp_path / "r.html"
    write_report(planar, str(out))
    page = out.read_text()
    section = page[page.index('<section id="payload-interval">'):]
    section = section[:section.index("</section>")]
    assert "0.04 kg" in section and "0.06 kg" in section
    assert section.count("passed") == 2 and "<svg" in section


def test_the_masses_held_count_a_torque_rate_limit(planar):
    """``holds_kg`` is where every torque limit holds, a torque-rate limit included (its
    rate is affine in the mass too): with a rate limit set at the plan's own peak rate at
    the upper mass, masses beyond the range its rate grows with break it. Reference: the
    rates differentiated here in time from pinocchio.rnea on a fine grid (not the
    certificate's central differences along the state)."""
    import dataclasses

    from strongarm.certify.payloadrange import payload_margins

    traj = planar.trajectory
    t = np.linspace(0.0, traj.duration, 20001)
    q, qd, qdd = traj.states(t)

    def peak_rate(m):
        tau = _rnea(sa.PlanarRR(payload_mass=m), q, qd, qdd)
        return np.max(np.abs(np.gradient(tau, t, axis=0)), axis=0)

    rate = peak_rate(HI)
    lim = dataclasses.replace(planar.problem.limits, max_torque_rate=rate * (1 + 1e-6))
    pb = planar.problem.variant(limits=lim)
    lo_m, hi_m = payload_margins(pb, planar.x)["holds_kg"]
    without = payload_margins(planar.problem, planar.x)["holds_kg"]
    assert hi_m < without[1], (hi_m, without)  # the rate binds before the torques do
    assert hi_m == pytest.approx(HI, rel=0.02)  # the grids differ: the 1 % check's scale
    assert np.all(peak_rate(0.97 * hi_m) <= rate * (1 + 1e-3))
    assert np.any(peak_rate(1.03 * hi_m) > rate)
