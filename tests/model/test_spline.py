"""Spline parametrisation (paper §2.2): boundary conditions and C2 continuity."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from strongarm.model.spline import SplineBasis, SplineTrajectory

finite = st.floats(-4.0, 4.0, allow_nan=False)


@settings(max_examples=150, deadline=None)
@given(n=st.integers(1, 20), data=st.data(), duration=st.floats(0.05, 20.0),
       q0=finite, qT=finite, v0=finite, vT=finite)
def test_boundary_conditions_and_c2_continuity(n, data, duration, q0, qT, v0, vT):
    knots = data.draw(st.lists(finite, min_size=n - 1, max_size=n - 1))
    traj = SplineTrajectory([q0], [v0], [qT], [vT], [knots], duration)
    ends = np.array([0.0, duration])
    q = traj.evaluate(ends, 0)[:, 0]
    qd = traj.evaluate(ends, 1)[:, 0]
    assert q == pytest.approx([q0, qT], abs=1e-9)
    assert qd == pytest.approx([v0, vT], abs=1e-9)
    # The trajectory passes through every knot...
    tk = traj.knot_times(0)
    if n > 1:
        assert traj.evaluate(tk, 0)[:, 0] == pytest.approx(knots, abs=1e-9)
    # ...and position, velocity, acceleration match from both sides of each knot.
    basis = traj.bases[0]
    v = traj._v[0]
    for k in range(1, n):
        left, right = basis.coefficients[k - 1], basis.coefficients[k]
        h = 1.0 / n
        for order in range(3):
            powers = np.array([h**m for m in range(4)])
            dl = sum(np.prod(range(m - order + 1, m + 1)) * left[m] * h ** (m - order)
                     for m in range(order, 4))
            dr = right[order] * np.prod(range(1, order + 1))
            scale = max(1.0, np.abs(v).max()) * n**order
            assert abs((dl - dr) @ v) <= 1e-9 * scale, (k, order)
            del powers


def test_two_joints_with_different_spline_counts():
    traj = SplineTrajectory([0, 1], [0, 0], [1, 0], [0, 2], [[0.5], [0.1, 0.2, 0.3]], 2.0)
    assert traj.n_splines == [2, 4]
    assert traj.evaluate([2.0], 1)[0] == pytest.approx([0, 2])


def test_single_cubic_matches_hermite():
    # n = 1: the cubic Hermite polynomial through (0, 0, v0=0) and (1, 1, v1=0) is 3s^2-2s^3.
    traj = SplineTrajectory([0], [0], [1], [0], [[]], 1.0)
    s = np.linspace(0, 1, 11)
    assert traj.evaluate(s)[:, 0] == pytest.approx(3 * s**2 - 2 * s**3, abs=1e-12)
    assert traj.segment_jerk()[0] == pytest.approx([-12.0])


def test_jerk_rows_agree_with_third_derivative():
    traj = SplineTrajectory([0], [0.3], [1], [-0.2], [[0.4, -1.0, 2.0]], 1.7)
    jerk = traj.segment_jerk()[0]
    mids = (np.arange(4) + 0.5) / 4 * 1.7
    assert traj.evaluate(mids, 3)[:, 0] == pytest.approx(jerk, rel=1e-12)


def test_bad_input_is_rejected():
    with pytest.raises(ValueError, match="n_splines"):
        SplineBasis(0)
    with pytest.raises(ValueError, match="duration"):
        SplineTrajectory([0], [0], [1], [0], [[0.5]], -1.0)
    with pytest.raises(ValueError, match="duration"):
        SplineTrajectory([0], [0], [1], [0], [[0.5]], float("nan"))
    with pytest.raises(ValueError, match="knots given for 1 joints"):
        SplineTrajectory([0, 0], [0, 0], [1, 1], [0, 0], [[0.5]], 1.0)
    traj = SplineTrajectory([0], [0], [1], [0], [[0.5]], 1.0)
    with pytest.raises(ValueError, match="times must lie"):
        traj.evaluate([1.5])
