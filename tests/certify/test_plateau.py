"""A motion that rides a limit on a straight stretch: every grid point there is a local
maximum of the violation, and the check between samples searches the plateau's two ends,
not each of its points (a UR5 plan's 803 such points took 4 s a round)."""

from __future__ import annotations

import numpy as np
import pytest

import strongarm as sa
import strongarm.certify.verification as verification
from strongarm.certify.verification import _plateau_ends, check_trajectory_limits
from strongarm.model.spline import SplineTrajectory


def test_plateau_ends_keeps_the_ends_of_each_flat_run_and_every_other_maximum():
    v = np.array([0.0, 1.0, 1.0, 1.0, 1.0, 0.5, 0.7, 0.2, 0.9, 0.9, 0.1])
    left = np.concatenate([[-np.inf], v[:-1]])
    right = np.concatenate([v[1:], [-np.inf]])
    idx = np.flatnonzero((v >= left) & (v >= right))
    assert idx.tolist() == [1, 2, 3, 4, 6, 8, 9]
    assert _plateau_ends(v, idx).tolist() == [1, 4, 6, 8, 9]  # 2, 3 inside the run


def _cruise(w: float = 1.5, T: float = 2.0, n: int = 12) -> SplineTrajectory:
    """Joint 1 at constant velocity ``w`` rad/s over [0, T] (straight pieces), joint 2 at
    rest: every grid point of joint 1's velocity lies on the plateau."""
    q0 = np.array([0.1, -0.3])
    q1 = q0 + np.array([w * T, 0.0])
    knots = [q0[0] + w * T * np.arange(1, n) / n, np.full(n - 1, q0[1])]
    return SplineTrajectory(q0, np.array([w, 0.0]), q1, np.array([w, 0.0]), knots, T)


def test_a_velocity_at_its_limit_on_a_plateau_is_checked_at_its_ends(monkeypatch):
    robot = sa.PlanarRR()
    traj = _cruise()
    t = np.linspace(0.0, traj.duration, 4001)
    assert np.ptp(traj.evaluate(t, 1)[:, 0]) < 1e-12  # a plateau, computed independently
    big = np.full(2, 1e3)
    lim = sa.Limits(-big, big, max_velocity=np.array([1.5, 3.0]))
    searched = []
    real = verification._bracket_search

    def spy(values_at, grid, v0, t0, col, *args):
        searched.append(col.copy())
        return real(values_at, grid, v0, t0, col, *args)

    monkeypatch.setattr(verification, "_bracket_search", spy)
    check = check_trajectory_limits(robot, lim, traj)
    assert check.by_kind["velocity"] == pytest.approx(0.0, abs=1e-12)  # at the limit, not past
    assert len(searched) == 1 and searched[0].size <= 4, searched  # not ~2000 grid points
    # a limit 1 % lower is broken, by the difference (rad/s: the rows' units)
    fast = sa.Limits(-big, big, max_velocity=np.array([1.5 / 1.01, 3.0]))
    assert check_trajectory_limits(robot, fast, traj).by_kind["velocity"] == pytest.approx(
        1.5 - 1.5 / 1.01, rel=1e-9)
