"""Constraint kinds as parts (strongarm.nlp.constraints): a kind defined here, outside the
package, joins a problem in one place (``ProblemOptions(constraints=...)``); the NLP keeps
it, the certificate measures its excess, the failure explanation names it."""

from types import SimpleNamespace

import numpy as np
import pytest

import strongarm as sa
from strongarm.certify.verification import verify_x
from strongarm.certify.violations import stayed_violated
from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import get_task
from strongarm.nlp.constraints import (
    AccelerationLimit,
    BoundaryAcceleration,
    JerkLimit,
    PointConstraint,
    PositionLimit,
    Rows,
    TorqueLimit,
    TorqueSpeedLimit,
    VelocityLimit,
)
from strongarm.nlp.options import ProblemOptions
from strongarm.nlp.problem import TrajectoryProblem


class SpeedSum(PointConstraint):
    """A toy kind: ``|qd_1 + qd_2| <= bound`` (rad/s), normalised by the bound as the
    velocity rows are (and divided by the refinement's safety factor like them)."""

    kinds = ("speed_sum",)

    def __init__(self, bound: float):
        self.bound = bound

    def rows(self, point):
        s = (point.qd[0] + point.qd[1]) / point.shrink / self.bound
        return Rows([s], [-1.0], [1.0], [("speed_sum", 0)])

    def values(self, point):
        s = (point.qd[:, 0] + point.qd[:, 1]) / self.bound
        return Rows([s], [-1.0], [1.0], [("speed_sum", 0)])

    def name(self, kind, label, robot):
        return "the joints' speed sum"


def _peak_speed_sum(traj, samples: int = 200_001) -> float:
    """Reference: the largest |qd_1 + qd_2| (rad/s) on a fine even grid of the spline
    itself (its own derivative, none of the parts' code)."""
    qd = traj.evaluate(np.linspace(0.0, traj.duration, samples), 1)
    return float(np.max(np.abs(qd[:, 0] + qd[:, 1])))


@pytest.fixture(scope="module")
def plain():
    """T1 on the RR arm at 50 % / 75 % of its static torques, without the toy kind."""
    robot = PlanarRR()
    task, limits = get_task("T1"), Limits.percent_of_static(robot, [50, 75])
    res = sa.solve(TrajectoryProblem(robot, task, limits, 6), starts=4, seed=0, jobs=1)
    assert res.success, res.message
    return robot, task, limits, res


def test_a_kind_from_outside_is_one_part_of_the_problem(plain):
    robot, task, limits, res = plain
    toy = SpeedSum(1.0)
    pb = TrajectoryProblem(robot, task, limits, 6, ProblemOptions(constraints=(toy,)))
    assert pb.constraints[-1] is toy
    # one row per point, after the limits' rows; the bare problem's rows are unchanged
    bare = res.problem
    assert pb.point_kinds == [*bare.point_kinds, ("speed_sum", 0)]
    n = pb.sample_s.size + pb.options.refine_slots
    assert pb.lbg.size == bare.lbg.size + n
    with pytest.raises(ValueError, match="constraints must be a tuple of"):
        ProblemOptions(constraints=("speed_sum",))


def test_parts_follow_the_limits():
    robot = PlanarRR()
    full = Limits.percent_of_static(robot, [50, 75], max_jerk=[300.0, 300.0],
                                    max_velocity=[5.0, 5.0], max_acceleration=[60.0, 80.0],
                                    stall_torque=[2.0, 1.0], no_load_speed=[20.0, 30.0])
    pb = TrajectoryProblem(robot, get_task("T1"), full, 6)
    # the jerk limit: T1's ends at rest get zero accelerations (Task.from_rest_smoothly)
    assert [type(c) for c in pb.constraints] == [TorqueLimit, TorqueSpeedLimit,
                                                  VelocityLimit, AccelerationLimit, JerkLimit,
                                                  BoundaryAcceleration]
    assert PositionLimit not in [type(c) for c in pb.constraints]  # T1's limits: no positions
    assert [k for k, _ in pb.point_kinds] == ["torque"] * 2 + ["torque_speed"] * 2 + [
        "velocity"] * 2 + ["acceleration"] * 2


def test_certificate_and_explanation_report_the_excess(plain):
    robot, task, limits, res = plain
    peak = _peak_speed_sum(res.trajectory)
    toy = SpeedSum(0.7 * peak)  # the plain plan is 1 / 0.7 - 1 = 42.9 % over it
    want = peak / toy.bound - 1.0
    # the certificate of a trajectory: the part's numeric twin on the dense grid
    rep = sa.verify(sa.Request(robot, task, limits), trajectory=res.trajectory,
                    simulate_dynamics=False, constraints=(toy,))
    assert not rep.passed
    assert rep.violation_by_kind["speed_sum"] == pytest.approx(want, rel=1e-6)
    assert any(r.startswith("speed_sum limit exceeded by 42.9%") for r in rep.reasons)
    without = sa.verify(sa.Request(robot, task, limits), trajectory=res.trajectory,
                        simulate_dynamics=False)
    assert "speed_sum" not in without.violation_by_kind and without.max_violation <= 1e-6
    # the certificate of a decision vector: the problem's own rows, between the points
    pb = TrajectoryProblem(robot, task, limits, 6, ProblemOptions(constraints=(toy,)))
    x = pb.with_x_of(res.problem, np.asarray(res.x, float))
    rep_x = verify_x(pb, x, simulate_dynamics=False)
    assert not rep_x.passed
    assert rep_x.violation_by_kind["speed_sum"] == pytest.approx(want, rel=1e-6)
    # the failure explanation names the part's rows, in the part's words
    failed = SimpleNamespace(problem=pb, starts=[SimpleNamespace(x=list(x))])
    said = stayed_violated(failed)
    assert said.startswith("the closest iterate still broke") and \
        "the joints' speed sum" in said, said


def test_the_nlp_respects_the_part(plain):
    robot, task, limits, res = plain
    toy = SpeedSum(0.7 * _peak_speed_sum(res.trajectory))
    pb = TrajectoryProblem(robot, task, limits, 6, ProblemOptions(constraints=(toy,)))
    held = sa.solve(pb, starts=4, seed=0, jobs=1)
    assert held.success, held.message
    assert held.verification.violation_by_kind["speed_sum"] <= 1e-6
    # independently of the parts' code: the spline's own speeds on a fine grid
    assert _peak_speed_sum(held.trajectory) <= toy.bound * (1 + 1e-6)
