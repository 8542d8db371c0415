"""Fragility (issue 40 item 3): the tracking check's verdict on a plan's headroom
(:func:`strongarm.certify.tracking.fragility`, :data:`FRAGILE_CRITERION`), and a plan made
with a torque reserve: certified within the reduced limits, tracked by a controller that
saturates at the full ones. The UR5 example's cases are in test_robustness.py."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest
from locations import DATA

import strongarm as sa
from strongarm.certify import tracking
from strongarm.cli import main


def _entry(**kw):
    base = {"mass_error": 0.05, "mass_kg": 1.05, "feed_forward_mass_kg": 1.0, "end": None,
            "max_tracking_error_rad": 0.001, "max_tracking_error_joint": "j1",
            "saturated_fraction": 0.0, "saturated_joint": None, "peak_torque_use": 0.9,
            "samples": 201, "bandwidth_hz": 5.0, "success": True, "message": ""}
    return base | kw


def test_the_criterion():
    calm = _entry(mass_error=-0.05, mass_kg=0.95)
    assert tracking.fragility([calm, _entry()]) == (False, "")
    # one saturated sample is enough, whatever the error
    frag, why = tracking.fragility([calm, _entry(saturated_fraction=1 / 201,
                                                 saturated_joint="j0")])
    assert frag and why == ("+5 % mass saturates on 0.498 % of the samples (j0 most), "
                            "0.001 rad off the plan (j1)")
    # no saturation, but beyond ROBUSTNESS_LIMIT_RAD off the path
    frag, why = tracking.fragility([calm, _entry(max_tracking_error_rad=0.02)])
    assert frag and why == "+5 % mass puts the plan 0.02 rad off its path (more than 0.01 rad)"
    assert not tracking.fragility([_entry(max_tracking_error_rad=tracking.
                                          ROBUSTNESS_LIMIT_RAD)])[0]  # at the bound: not
    # a failed simulation is the worst case, and the lighter side counts too
    frag, why = tracking.fragility([_entry(mass_error=-0.05, success=False),
                                    _entry(saturated_fraction=0.5)])
    assert frag and why == "-5 % mass: the tracking simulation fails"
    frag, why = tracking.fragility([_entry(end="upper", mass_kg=8.5, mass_error=0.0625,
                                           max_tracking_error_rad=0.5)])
    assert why.startswith("the interval's upper end (8.5 kg, +6.25 %) puts the plan 0.5 rad")


RR = ["solve", "--task", "T1", "--splines", "6", "--limits", "50%", "75%", "--starts", "4",
      "--jobs", "1", "--seed", "0", "--init", "random", "--transcription", "off",
      "--no-progress", "--payload", "1.0"]


def _solve(path, *extra):
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        assert main([*RR, *extra, "--out", str(path)]) == 0
    return json.loads(path.read_text()), text.getvalue()


@pytest.fixture(scope="module")
def reserved(tmp_path_factory):
    """1 kg at the RR arm's tip at 50 %/75 % of its static torque, 20 % kept in reserve."""
    return _solve(tmp_path_factory.mktemp("reserve") / "r.json", "--reserve", "20%")


def test_a_reserve_is_certified_within_the_reduced_limits(reserved):
    data, text = reserved
    lim = data["limits"]
    full = np.array(lim["actuator"]["torque_upper"])
    np.testing.assert_allclose(lim["torque_upper"], 0.8 * full, rtol=1e-12)
    assert data["success"] and data["verification"]["passed"]
    tau = np.abs(np.array(data["tau"]))
    assert np.all(tau <= 0.8 * full * (1 + 1e-6)), (tau.max(axis=0), full)
    assert lim["description"].endswith(", 20 % torque reserve kept")
    assert "; 20 % torque reserve kept (--reserve): planned and certified within 80 % of " \
           "these torque limits" in text


def test_the_tracking_check_saturates_at_the_full_limits(reserved, tmp_path):
    data, _ = reserved
    path = tmp_path / "r.json"
    path.write_text(json.dumps(data))
    # the planned torque tracked with the planned mass: its use of the FULL limits, at most
    # the reduced limits' 80 % (against the reduced limits it would reach 1 somewhere)
    tr = sa.track(sa.load_result(str(path)), 0.0)
    full = np.array(data["limits"]["actuator"]["torque_upper"])
    planned = np.max(np.abs(np.array(data["tau"])) / full)
    assert tr.peak_torque_use == pytest.approx(planned, abs=0.01)
    assert 0.7 < tr.peak_torque_use <= 0.8 + 1e-6 and tr.saturated_fraction == 0.0
    for r in data["robustness"]:
        assert r["peak_torque_use"] < 1.0 and r["saturated_fraction"] == 0.0, r
    assert data["fragile"] is False


def test_without_the_reserve_the_same_plan_is_fragile(tmp_path):
    """The same request without a reserve rides its limits: +5 % drifts beyond 0.01 rad
    (test_robustness.py's real case) and the first line says it."""
    data, text = _solve(tmp_path / "r.json")
    assert data["fragile"] is True and data["fragile_reason"]
    assert text.startswith(f"SUCCESS (fragile: {data['fragile_reason']}; see --reserve): ")


def test_the_payload_question_keeps_the_reserve(tmp_path, capsys):
    """``strongarm payload --reserve 10%``: the heaviest payload with 10 % of every torque
    limit kept, its plan certified within 90 % of them."""
    out = tmp_path / "p.json"
    assert main(["payload", "--task", "T1", "--limits", "0.409", "0.121", "--starts", "2",
                 "--jobs", "1", "--no-progress", "--reserve", "10%", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    data = json.loads(out.read_text())
    plan = data["trajectory"]
    assert data["success"] and plan["limits"]["torque_reserve"] == 0.1
    tau = np.abs(np.array(plan["tau"]))
    assert np.all(tau <= 0.9 * np.array([0.409, 0.121]) * (1 + 1e-6)), tau.max(axis=0)
    assert text.startswith(f"max payload        {data['max_payload_kg']:.4g} kg (")
    assert ", 10 % torque reserve kept)" in text.splitlines()[0]
    assert "fragile" in data  # the plan's verdict, lifted to the answer


# ------------------------------------------------------- the clearance of the tracked motion
def test_tracked_clearance_of_an_exact_feed_forward_is_the_plans(tmp_path):
    """Tracked with its own mass, the simulated arm follows the plan to 1e-12 rad: the
    clearance of the tracked motion is the plan's, measured by the spline's own check on
    the same grid (the planar obstacle fixture, 0.5 kg, written before this check)."""
    import dataclasses

    from strongarm.certify.clearance import check_clearance, default_times
    from strongarm.certify.tracked import tracked_clearance
    from strongarm.files.plans import plan_of
    from strongarm.files.results import scene_of

    res = sa.load_result(str(DATA / "documents" / "trajectory_scene.json"))
    plan = dataclasses.replace(plan_of(res), scene=scene_of(res.data))
    tr = sa.track(res, 0.0)
    assert tr.max_tracking_error < 1e-9
    got = tracked_clearance(plan, tr)
    want = check_clearance(plan.robot, plan.scene, plan.trajectory,
                           times=default_times(plan.trajectory))
    assert got.sampled_min_m == pytest.approx(want.sampled_min_m, abs=1e-9)
    assert got.clearance_m == pytest.approx(want.clearance_m, abs=1e-6)
    assert got.pair == want.pair and got.passed
    # the tracking check at +-5 % says it per mass, from the saved document's scene
    rob = sa.robustness(res)
    for r in rob:
        assert r["clearance_margin_m"] == 0.01 and r["clearance_pair"] == ["link2", "post"]
        assert 0.01 < r["clearance_m"] <= r["clearance_sampled_min_m"]
    assert not tracking.fragility(rob)[0] or "collides" not in tracking.fragility(rob)[1]
    assert all("clearance_m" not in r for r in sa.robustness(res, clearance=False))
