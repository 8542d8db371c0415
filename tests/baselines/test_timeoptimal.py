"""Tests of the time-optimal (Bang-bang) baseline, strongarm.baselines.timeoptimal."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from strongarm.baselines.timeoptimal import (
    PAPER_BANGBANG_DURATIONS,
    TimeOptimalResult,
    extract_structure,
    paper_duration,
    solve_time_optimal,
)
from strongarm.model.limits import Limits
from strongarm.model.request import Request
from strongarm.model.robots.planar import PlanarArm, PlanarLink, PlanarRR
from strongarm.model.task import Task, get_task

INERTIA = 0.02  # kg*m^2
TAU_MAX = 0.5  # N*m
DQ = 1.2  # rad


@pytest.fixture(scope="module")
def single_joint():
    """A single joint without gravity: a double integrator I*qdd = tau."""
    robot = PlanarArm([PlanarLink(length=0.3, mass=0.0, com=0.0, inertia=INERTIA)],
                      gravity=0.0, name="single")
    task = Task(start_position=[0.3], end_position=[0.3 + DQ], name="rest-to-rest")
    limits = Limits.symmetric([TAU_MAX])
    return robot, task, limits, solve_time_optimal(Request(robot, task, limits), guesses=3)


@pytest.fixture(scope="module")
def rr_t1():
    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, [50, 75])
    task = get_task("T1")
    return robot, task, limits, solve_time_optimal(Request(robot, task, limits), guesses=8)


def test_closed_form_single_joint(single_joint):
    _, _, _, res = single_joint
    expected = 2.0 * math.sqrt(DQ * INERTIA / TAU_MAX)  # accelerate half way, brake
    assert isinstance(res, TimeOptimalResult)
    assert res.success, res.message
    assert res.method == "bang-bang"
    assert res.duration == pytest.approx(expected, rel=1e-3)
    assert len(res.switch_times) == 1 and len(res.switch_times[0]) == 1
    assert res.switch_times[0][0] == pytest.approx(expected / 2, rel=1e-3)
    kinds = [kind for _, _, kind in res.arcs[0]]
    assert kinds == ["upper", "lower"]
    assert res.final_state_error <= 1e-6
    np.testing.assert_allclose(res.x, [res.switch_times[0][0], res.duration])


def test_sample_and_to_dict(single_joint):
    robot, task, limits, res = single_joint
    s = res.sample(11)
    assert s["t"][0] == 0.0 and s["t"][-1] == pytest.approx(res.duration)
    for key in ("q", "qd", "qdd", "tau"):
        assert np.asarray(s[key]).shape == (11, 1)
    tau = np.asarray(s["tau"])[:, 0]
    np.testing.assert_allclose(np.abs(tau), TAU_MAX)
    np.testing.assert_allclose(np.asarray(s["qdd"])[:, 0], tau / INERTIA, rtol=1e-9)
    assert s["q"][0][0] == pytest.approx(0.3)
    assert s["q"][-1][0] == pytest.approx(0.3 + DQ, abs=1e-6)
    d = res.to_dict(samples=7)
    json.dumps(d)
    for key in ("success", "message", "duration", "t", "q", "qd", "qdd", "tau",
                "switch_times", "arcs", "final_state_error", "direct_duration", "limits",
                "task", "robot", "paper_duration", "units"):
        assert key in d
    assert d["paper_duration"] is None
    assert d["task"] == task.to_dict()
    assert d["robot"]["name"] == robot.name
    assert len(d["t"]) == 7
    with pytest.raises(ValueError, match="k must be"):
        res.sample(1)


def test_rr_t1_against_paper(rr_t1):
    robot, task, limits, res = rr_t1
    assert res.success, res.message
    assert res.final_state_error <= 1e-3
    tau = np.asarray(res.sample(400)["tau"])
    span = limits.torque_upper - limits.torque_lower
    assert np.all(tau <= limits.torque_upper + 1e-9 * span)
    assert np.all(tau >= limits.torque_lower - 1e-9 * span)
    # Measured 0.6475 s: shorter than the paper's 0.7 s (§3.3), which this method also
    # finds as a *local* minimum (~0.7005 s, two switches per joint) from some guesses.
    assert np.isfinite(res.duration) and res.duration > 0
    assert res.duration <= PAPER_BANGBANG_DURATIONS["T1"] * 1.05
    assert res.duration <= res.direct_duration * (1 + 1e-3)
    assert res.to_dict(20)["paper_duration"] == 0.7
    assert paper_duration(robot, task, limits) == 0.7
    for arcs, switches in zip(res.arcs, res.switch_times, strict=True):
        assert [a[1] for a in arcs[:-1]] == pytest.approx(switches)
        assert arcs[0][0] == 0.0 and arcs[-1][1] == pytest.approx(res.duration)
        assert all(kind in ("upper", "lower") for _, _, kind in arcs)


def test_wrong_joint_count_raises():
    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, [50, 75])
    task = Task(start_position=[0.0, 0.0, 0.0], end_position=[1.0, 0.0, 0.0], name="three")
    with pytest.raises(ValueError, match="task 'three' has 3 joints"):
        solve_time_optimal(Request(robot, task, limits))
    with pytest.raises(ValueError, match="limits are given for 1 joints"):
        solve_time_optimal(Request(robot, get_task("T1"), Limits.symmetric([1.0])))
    with pytest.raises(ValueError, match="n_intervals"):
        solve_time_optimal(Request(robot, get_task("T1"), limits), n_intervals=1)


def test_paper_durations_table():
    assert PAPER_BANGBANG_DURATIONS == {"T1": 0.7, "T2": 0.64, "T3": 0.9, "T4": 0.85}
    robot = PlanarRR()
    other = Limits.percent_of_static(robot, [60, 90])
    assert paper_duration(robot, get_task("T2"), other) is None
    assert paper_duration(robot, get_task("T2"),
                          Limits.percent_of_static(robot, [50, 75])) == 0.64


def test_extract_structure_grid_switches():
    # 10 intervals of 0.1 s: upper, a switch 30 % into interval 4, lower, then an
    # interval that is 50 % upper again at the very end.
    tau = np.array([1, 1, 1, 1, 0.3 * 1 + 0.7 * -1, -1, -1, -1, -1, 0.0])
    st = extract_structure(tau, 1.0, -1.0, 1.0, tol=1e-3)
    assert not st.interior
    assert [k for _, _, k in st.arcs] == ["upper", "lower", "upper"]
    assert st.switch_times == pytest.approx([0.43, 0.95])
    # a long run off the limits is an interior (singular) arc
    tau = np.array([1, 1, 0.2, 0.1, 0.0, -0.1, 0.2, -1, -1, -1])
    st = extract_structure(tau, 1.0, -1.0, 1.0, tol=1e-3)
    assert st.interior
    assert [k for _, _, k in st.arcs] == ["upper", "interior", "lower"]


def test_singular_arc_falls_back_to_direct():
    # Joint 2 is ten times stronger than it needs to be: its torque is not at a limit
    # on the time-optimal solution (a singular arc), so the Bang-bang form does not apply.
    robot = PlanarArm([PlanarLink(0.3, 0.0, 0.0, 0.02), PlanarLink(0.2, 0.0, 0.0, 0.002)],
                      gravity=0.0)
    task = Task(start_position=[0.0, 0.0], end_position=[1.2, 0.1], name="strong-wrist")
    limits = Limits.symmetric([0.5, 5.0])
    res = solve_time_optimal(Request(robot, task, limits), guesses=2)
    assert res.success, res.message
    assert res.method == "direct"
    assert "interior (singular) arcs" in res.message and "direct solution is kept" in res.message
    assert any(kind == "interior" for _, _, kind in res.arcs[1])
    assert [kind for _, _, kind in res.arcs[0]] == ["upper", "lower"]
    assert res.final_state_error <= 1e-3
    assert res.x.size == res.n_intervals * 2 + 1
