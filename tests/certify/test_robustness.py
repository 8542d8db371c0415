"""Robustness in the summary (issue 27, item 3): ``solve`` and ``payload`` track every
verified plan with the default controller at -5 % and +5 % of its payload mass (an
interval plan at its two ends, with the midpoint's feed-forward), print and store the
largest tracking error and the saturated fraction, and suggest a payload interval when
the +5 % error exceeds 0.01 rad."""

from __future__ import annotations

import contextlib
import io
import json
import re

import numpy as np
import pytest
from locations import EXAMPLES

import strongarm as sa
from strongarm.certify import tracking
from strongarm.cli import main

RR = ["solve", "--task", "T1", "--splines", "6", "--limits", "50%", "75%", "--starts", "4",
      "--jobs", "1", "--seed", "0", "--init", "random", "--transcription", "off",
      "--no-progress"]


def _solve(tmp_path, capsys, *extra, name="r.json"):
    out = tmp_path / name
    assert main([*RR, *extra, "--out", str(out)]) == 0
    return capsys.readouterr().out, json.loads(out.read_text()), out


@pytest.fixture(scope="module")
def light(tmp_path_factory):
    """The RR arm carrying 50 g on T1: its +5 % error stays below 0.01 rad."""
    out = tmp_path_factory.mktemp("light") / "r.json"
    assert main([*RR, "--payload", "0.05", "--out", str(out)]) == 0
    return out


def test_lines_printed_and_stored(light, capsys):
    capsys.readouterr()
    assert main(["report", str(light), "--out", str(light.with_suffix(".html"))]) == 0
    data = json.loads(light.read_text())
    rob = data["robustness"]
    assert [r["mass_error"] for r in rob] == [-0.05, 0.05]
    assert [r["end"] for r in rob] == [None, None]
    for r in rob:
        assert r["feed_forward_mass_kg"] == pytest.approx(0.05)
        assert r["mass_kg"] == pytest.approx(0.05 * (1 + r["mass_error"]))
        assert 0 < r["max_tracking_error_rad"] < 0.01 and 0 <= r["saturated_fraction"] <= 1
        assert r["success"] and r["samples"] > tracking.ROBUSTNESS_SAMPLES
    assert "robustness_hint" not in data and "robustness_skipped" not in data
    assert data["units"]["robustness"].startswith("mass_error: fraction")
    # the library gives the same numbers from the saved result
    again = sa.robustness(sa.load_result(str(light)))
    for a, b in zip(again, rob, strict=True):
        assert a["max_tracking_error_rad"] == pytest.approx(b["max_tracking_error_rad"],
                                                            rel=1e-9)
        assert a["saturated_fraction"] == b["saturated_fraction"]
    # ... and close to track's own (tighter) integration
    full = sa.track(sa.load_result(str(light)), 0.05, samples=tracking.ROBUSTNESS_SAMPLES)
    assert abs(full.max_tracking_error - rob[1]["max_tracking_error_rad"]) < 1e-5
    page = light.with_suffix(".html").read_text()
    section = page[page.index('<section id="robustness">'):]
    section = section[:section.index("</section>")]
    assert "+5 %" in section and "-5 %" in section and "Suggestion" not in section


def test_summary_lines(tmp_path, capsys):
    text, data, _ = _solve(tmp_path, capsys, "--payload", "0.05")
    assert "tracking check       feed-forward for 0.05 kg + PD at 5 Hz" in text
    for r in data["robustness"]:
        line = next(s for s in text.splitlines() if f"at {r['mass_kg']:.4g} kg" in s)
        assert f"({100 * r['mass_error']:+.3g} %)" in line
        assert f"max error {r['max_tracking_error_rad']:.3g} rad" in line
        assert f"saturated at {100 * r['saturated_fraction']:.3g} % of" in line
    assert "robustness  " not in text


def test_suggestion_when_the_threshold_is_passed(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(tracking, "ROBUSTNESS_LIMIT_RAD", 1e-4)
    text, data, out = _solve(tmp_path, capsys, "--payload", "0.05", "--report",
                             str(tmp_path / "r.html"))
    hint = data["robustness_hint"]
    assert "more than 0.0001 rad" in hint
    # the document names the spec key (no flag: the library writes it); the summary adds
    # the option
    assert "[robot.payload] mass = [0.0475, 0.0525] in a spec" in hint
    assert data["robustness_interval_kg"] == [0.0475, 0.0525]
    assert "(--payload-range 0.0475,0.0525 on the command line)" in text
    assert re.search(r"^  robustness +\+5 % of the payload puts the plan", text, re.M)
    page = (tmp_path / "r.html").read_text()
    assert "<b>Suggestion:</b>" in page and "mass = [0.0475, 0.0525]" in page


def test_a_real_case_past_the_threshold_and_its_interval(tmp_path, capsys):
    """1 kg at the RR arm's tip at 50 %/75 % of its static torque: the time-optimal plan
    drifts beyond 0.01 rad at +5 %; the interval the hint suggests absorbs it."""
    _, data, _ = _solve(tmp_path, capsys, "--payload", "1.0")
    heavy = data["robustness"][1]
    assert heavy["max_tracking_error_rad"] > tracking.ROBUSTNESS_LIMIT_RAD, heavy
    assert "mass = [0.95, 1.05]" in data["robustness_hint"]
    text, data, out = _solve(tmp_path, capsys, "--payload-range", "0.95,1.05",
                             name="range.json")
    rob = data["robustness"]
    assert [r["end"] for r in rob] == ["lower", "upper"]
    assert [r["mass_kg"] for r in rob] == pytest.approx([0.95, 1.05])
    assert all(r["feed_forward_mass_kg"] == pytest.approx(1.0) for r in rob)
    assert "feed-forward for 1 kg (the interval's midpoint)" in text
    assert "(upper end, +5 %)" in text
    assert rob[1]["max_tracking_error_rad"] < 0.01 and "robustness_hint" not in data


def test_interval_end_past_the_threshold_blames_the_feedback(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(tracking, "ROBUSTNESS_LIMIT_RAD", 1e-5)
    _, data, _ = _solve(tmp_path, capsys, "--payload-range", "0.045,0.055")
    assert [r["mass_error"] for r in data["robustness"]] == pytest.approx([-0.1, 0.1])
    assert "the interval's upper end (0.055 kg) exceeds 1e-05 rad although the torque " \
           "limits hold there" in data["robustness_hint"]


def test_without_payload_or_with_the_flag_it_is_null(tmp_path, capsys):
    text, data, _ = _solve(tmp_path, capsys)
    assert data["robustness"] is None
    assert data["robustness_skipped"] == "the plan carries no payload"
    assert "tracking check" not in text
    text, data, _ = _solve(tmp_path, capsys, "--payload", "0.05", "--no-robustness")
    assert data["robustness"] is None and data["robustness_skipped"] == "--no-robustness"
    assert "tracking check" not in text


def test_library_checks_its_input(light):
    res = sa.load_result(str(light))
    with pytest.raises(ValueError, match="mass_error must be a fraction in"):
        sa.robustness(res, 0.0)
    rob = sa.robustness(res, 0.10)
    assert [r["mass_error"] for r in rob] == [-0.10, 0.10]
    data = json.loads(light.read_text())
    with pytest.raises(ValueError, match="did not pass verification"):
        sa.robustness(data | {"success": False})


def test_payload_prints_the_lines_and_suggests_a_range_below(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(tracking, "ROBUSTNESS_LIMIT_RAD", 1e-6)
    out = tmp_path / "p.json"
    assert main(["payload", "--task", "T1", "--limits", "0.409", "0.121", "--starts", "2",
                 "--jobs", "1", "--no-progress", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    data = json.loads(out.read_text())
    m = data["max_payload_kg"]
    rob = data["robustness"]
    assert [r["mass_error"] for r in rob] == [-0.05, 0.05]
    assert rob[0]["feed_forward_mass_kg"] == pytest.approx(m, rel=1e-9)
    assert re.search(r"^tracking check +feed-forward for", text, re.M)
    assert re.search(r"^  at .* kg +\(\+5 %\) max error", text, re.M)
    hint = data["robustness_hint"]
    assert f"mass = [{m * 0.95 / 1.05:.4g}, {m:.4g}] in a spec for strongarm solve" in hint
    assert "strongarm payload around it" in hint
    assert f"(--payload-range {m * 0.95 / 1.05:.4g},{m:.4g} on the command line)" in text
    page = tmp_path / "p.html"
    assert main(["report", str(out), "--out", str(page)]) == 0
    assert '<section id="robustness">' in page.read_text()


# ----------------------------------------------------------------------- the UR5 example
def _ur5(tmp_path, *extra, name="ur5.json"):
    out = tmp_path / name
    assert main(["solve", str(EXAMPLES / "ur5_payload.toml"), "--starts", "2", "--jobs", "1",
                 "--no-progress", *extra, "--out", str(out)]) == 0
    return json.loads(out.read_text()), out


def _ur5_run(path, *extra) -> tuple[dict, str]:
    """``strongarm solve examples/ur5_payload.toml`` (2 starts, 1 job): its document and
    what it printed."""
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        assert main(["solve", str(EXAMPLES / "ur5_payload.toml"), "--starts", "2", "--jobs",
                     "1", "--no-progress", *extra, "--out", str(path)]) == 0
    return json.loads(path.read_text()), text.getvalue()


@pytest.fixture(scope="module")
def ur5_default(tmp_path_factory):
    """The UR5 example as asked (8 kg, default settings: the path-timed plan; 30 s rather
    than 10 for it on a loaded machine, where 3 paths whose fits cannot be held at rest
    took the 10 s once: the first certified plan is returned either way)."""
    return _ur5_run(tmp_path_factory.mktemp("ur5") / "ur5.json", "--time-limit", "30")


@pytest.mark.slow
def test_ur5_example_prints_the_lines(ur5_default):
    data, text = ur5_default
    assert "at 7.6 kg          (-5 %) max error" in text
    assert "at 8.4 kg          (+5 %) max error" in text
    rob = data["robustness"]
    assert [r["mass_kg"] for r in rob] == pytest.approx([7.6, 8.4])
    # the 8 kg plan rides its torque limits (path-timed along a path held at rest within 95 %
    # of the limits: +5 % saturates wrist_1 on 14.7 % of the samples, 0.0093 rad off)
    assert rob[1]["max_tracking_error_rad"] > 1e-3 and rob[1]["saturated_fraction"] > 0.05
    # the hint of a payload range comes only past the error threshold (its wording: the RR
    # cases above, 1 kg and the heaviest payload)
    past = rob[1]["max_tracking_error_rad"] > tracking.ROBUSTNESS_LIMIT_RAD
    assert ("robustness_hint" in data) == (past or not rob[1]["success"])
    assert ("--payload-range 7.6,8.4 on the command line" in text) == ("robustness_hint" in data)


@pytest.mark.slow
def test_ur5_default_plan_is_said_fragile_first(ur5_default):
    """Issue 40 item 3: the default plan (certified, at 99.97 % of a limit) saturates at
    +5 % of its payload: the summary's first line says so, the document says it in a field
    a program can test, and success stays the certificate's."""
    data, text = ur5_default
    first = text.splitlines()[0]
    heavy = data["robustness"][1]
    assert data["success"] and heavy["saturated_fraction"] > 0.05
    assert data["fragile"] is True
    assert first.startswith("SUCCESS (fragile: +5 % mass saturates on "
                            f"{100 * heavy['saturated_fraction']:.3g} % of the samples ("
                            f"{heavy['saturated_joint']} most), "), first
    assert first.endswith("see --reserve): " + data["message"]), first
    assert data["fragile_reason"] in first
    assert data["units"]["fragile"] == tracking.FRAGILE_CRITERION
    assert "torque_reserve" not in data["limits"]
    # the tracked motions measured against the scene, and said as measured (this plan's
    # keep clear; one that falls onto the pedestal: test_a_tracked_collision_is_said)
    for r, mass in zip(data["robustness"], ("7.6", "8.4"), strict=True):
        assert r["clearance_m"] > 0 and r["clearance_sampled_min_m"] > 0
        line = next(s for s in text.splitlines() if f"at {mass} kg" in s)
        assert (f"tracked motion clear by >= {1000 * r['clearance_m']:.3g} mm "
                f"({' / '.join(r['clearance_pair'])})") in line


@pytest.mark.slow
def test_ur5_with_a_5_percent_reserve_is_not_fragile(tmp_path):
    """``--reserve 5%``: planned and certified within 95 % of the torque limits, the +5 %
    tracking check (the controller saturating at the full limits) saturates on no sample,
    at the T the summary reports; checked again by strongarm track's own, tighter
    simulation of the saved plan. (The default 10 s may go to the path-timed plans, which
    at 95 % cannot hold 8 kg at rest along their paths: 60 s leaves the NLP its turn.)"""
    out = tmp_path / "ur5_reserve.json"
    data, text = _ur5_run(out, "--reserve", "5%", "--time-limit", "60")
    full = np.array([150.0, 60.0, 45.0, 15.0, 15.0, 15.0])  # examples/ur5_payload.toml
    lim = data["limits"]
    assert lim["torque_reserve"] == 0.05
    assert lim["actuator"]["torque_upper"] == pytest.approx(full.tolist(), rel=1e-12)
    assert lim["torque_upper"] == pytest.approx((0.95 * full).tolist(), rel=1e-12)
    tau = np.abs(np.array(data["tau"]))
    assert data["success"] and np.all(tau <= 0.95 * full * (1 + 1e-6)), tau.max(axis=0)
    heavy = data["robustness"][1]
    assert heavy["mass_kg"] == pytest.approx(8.4) and heavy["success"]
    assert heavy["saturated_fraction"] == 0.0 and heavy["max_tracking_error_rad"] < 0.01
    assert data["fragile"] is False and data["fragile_reason"] == ""
    assert 0 < heavy["clearance_m"] <= heavy["clearance_sampled_min_m"], heavy
    assert heavy["clearance_m"] >= heavy["clearance_margin_m"] - 1e-3  # < 1 mm off the plan
    lines = text.splitlines()
    assert lines[0].startswith("SUCCESS: verified") and "fragile" not in lines[0]
    assert f"  duration T           {data['duration']:.6f} s" in lines
    assert re.search(r"^  limits .*; 5 % torque reserve kept \(--reserve\): planned and "
                     r"certified within 95 % of these torque limits", text, re.M)
    tr = sa.track(sa.load_result(str(out)), 0.05)
    assert tr.success and tr.saturated_fraction == 0.0 and tr.max_tracking_error < 0.01, tr
    assert tr.peak_torque_use < 1.0
    print(f"UR5 8 kg, 5 % reserve: T = {data['duration']:.4f} s ({data.get('plan_kind')}); "
          f"+5 %: {heavy['max_tracking_error_rad']:.3g} rad, peak torque use "
          f"{tr.peak_torque_use:.4f} of the full limits, tracked clearance "
          f"{1000 * heavy['clearance_m']:.3g} mm")


@pytest.mark.slow
def test_ur5_interval_tracks_a_wrong_mass(tmp_path, capsys):
    """Issue 27's done-when: planned for mass = [7.5, 8.5], tracked at 8.4 kg with the
    feed-forward for 8.0 kg, the error stays below 0.01 rad."""
    data, out = _ur5(tmp_path, "--payload-range", "7.5,8.5", name="range.json")
    tr = sa.track(sa.load_result(str(out)), 0.05)
    assert tr.mass_planned_kg == pytest.approx(8.0) and tr.mass_true_kg == pytest.approx(8.4)
    assert tr.success and tr.max_tracking_error < 0.01, tr
    rob = data["robustness"]
    assert [r["mass_kg"] for r in rob] == pytest.approx([7.5, 8.5])
    assert rob[1]["max_tracking_error_rad"] < 0.01, rob
    print(f"UR5 [7.5, 8.5] at 8.4 kg: {tr.max_tracking_error:.4g} rad, saturated "
          f"{100 * tr.saturated_fraction:.3g} %; ends {rob}")


def test_a_tracked_collision_is_said():
    """A tracked motion whose sampled distance goes below 0 is said to collide, with the
    pair and the time (the wording of the robustness lines; values from the 3.79 s UR5
    plan of 1ec81c0, whose +5 % motion fell onto the pedestal)."""
    from types import SimpleNamespace

    from strongarm.cli.summary import _tracked_clearance_words

    hit = SimpleNamespace(clearance_m=-0.0123, clearance_sampled_min_m=-0.0121,
                          clearance_pair=["wrist_3_link", "pedestal"], clearance_time_s=2.345)
    assert _tracked_clearance_words(hit) == (
        "; tracked motion COLLIDES (wrist_3_link / pedestal at t = 2.345 s)")
    near = SimpleNamespace(clearance_m=-0.001, clearance_sampled_min_m=0.002,
                           clearance_pair=["a", "b"], clearance_time_s=1.0)
    assert _tracked_clearance_words(near) == (
        "; tracked motion NOT certified clear (closest sample 2 mm)")
