"""A torque reserve kept for feedback (issue 40 item 3): :meth:`Limits.reserved` and
:meth:`Limits.actuator`, and the request that carries one (``Request(reserve=)``) through
its JSON form, :meth:`Request.replace` and its key."""

from __future__ import annotations

import numpy as np
import pytest

import strongarm as sa
from strongarm import defaults


def _limits():
    # a torque-speed line on joint 0 only: the stall torque is reduced with the rest
    return sa.Limits([-2.0, -1.0], [3.0, 1.0], stall_torque=[4.0, np.inf],
                     no_load_speed=[10.0, np.inf], max_velocity=[5.0, 6.0],
                     description="test limits", sources={"torque": "given"})


def test_reserved_scales_the_torques_and_keeps_the_actuators():
    full = _limits()
    r = full.reserved(0.05)
    assert r.torque_reserve == 0.05
    np.testing.assert_allclose(r.torque_lower, [-1.9, -0.95], rtol=1e-15)
    np.testing.assert_allclose(r.torque_upper, [2.85, 0.95], rtol=1e-15)
    np.testing.assert_allclose(r.stall_torque, [3.8, np.inf], rtol=1e-15)
    np.testing.assert_array_equal(r.no_load_speed, full.no_load_speed)  # not a torque
    np.testing.assert_array_equal(r.max_velocity, full.max_velocity)
    assert r.description == "test limits, 5 % torque reserve kept"
    assert r.sources == {"torque": "given"} and r.sources is not full.sources
    a = r.actuator()
    assert a.torque_reserve == 0.0 and a.description == "test limits"
    np.testing.assert_allclose(a.torque_upper, full.torque_upper, rtol=1e-15)
    np.testing.assert_allclose(a.stall_torque, full.stall_torque, rtol=1e-15)
    # a reserve replaces the one kept, never adds to it
    assert r.reserved(0.05) is r
    np.testing.assert_allclose(r.reserved(0.2).torque_upper, [2.4, 0.8], rtol=1e-15)
    np.testing.assert_allclose(r.reserved(0.0).torque_upper, full.torque_upper, rtol=1e-15)
    assert full.reserved(0.0) is full and full.actuator() is full


def test_reserve_in_the_limits_json_form():
    r = _limits().reserved(0.1)
    d = r.to_dict()
    assert d["torque_reserve"] == 0.1
    assert d["actuator"]["torque_upper"] == pytest.approx([3.0, 1.0], rel=1e-15)
    assert d["actuator"]["stall_torque"] == [pytest.approx(4.0, rel=1e-15), None]
    back = sa.Limits.from_dict(d)
    assert back.torque_reserve == 0.1
    np.testing.assert_array_equal(back.torque_upper, r.torque_upper)
    assert "torque_reserve" not in _limits().to_dict()  # old documents: unchanged
    assert sa.Limits.from_dict(_limits().to_dict()).torque_reserve == 0.0


def _request(**kw):
    robot = sa.PlanarRR()
    task = sa.Task(start_position=[-2.09, 0.0], end_position=[1.01, 0.26])
    return sa.Request(robot, task, sa.Limits.symmetric([0.409, 0.121]), **kw)


def test_request_plans_within_the_reduced_limits():
    plain = _request()
    assert plain.reserve == defaults.RESERVE == 0.0  # the command line's default
    req = _request(reserve=0.05)
    assert req.reserve == 0.05 and req.limits.torque_reserve == 0.05
    np.testing.assert_allclose(req.limits.torque_upper, [0.95 * 0.409, 0.95 * 0.121],
                               rtol=1e-15)
    np.testing.assert_allclose(req.limits.actuator().torque_upper, [0.409, 0.121],
                               rtol=1e-15)
    # JSON and replace keep one reserve, not two
    again = sa.Request.from_json(req.to_json())
    assert again == req and again.key == req.key
    np.testing.assert_allclose(again.limits.torque_upper, req.limits.torque_upper,
                               rtol=1e-15)
    other = req.replace(n_splines=4)
    np.testing.assert_allclose(other.limits.torque_upper, req.limits.torque_upper,
                               rtol=1e-15)
    assert req.replace(reserve=0.0).limits.torque_reserve == 0.0
    # limits that keep a reserve, given without one, keep theirs (None: the limits' own)
    kept = sa.Request(req.robot, req.task, req.limits)
    assert kept.reserve == 0.05 and kept.key == req.key
    # a request without a reserve writes none: its key is as before
    assert "reserve" not in plain.to_dict() and plain.key != req.key


def test_spec_reserve_in_percent(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('[robot]\nbuiltin = "planar_rr"\n[limits]\ntorque = [0.409, 0.121]\n'
                    '[task]\nstart_position = [-2.09, 0.0]\nend_position = [1.01, 0.26]\n'
                    '[solve]\nreserve = 5\n')
    req = sa.load_spec(spec).request()
    assert req.reserve == pytest.approx(0.05)
    np.testing.assert_allclose(req.limits.torque_upper, [0.95 * 0.409, 0.95 * 0.121])
