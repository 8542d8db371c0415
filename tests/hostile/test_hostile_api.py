"""Hostile input through the Python API (``import strongarm as sa``): arguments of the wrong
type or size, and requests no plan can meet (limits too slow, a via outside the position
limits, an end posture the arm cannot hold) -- an error naming the quantity before solving,
or a note, never an error from deep inside."""

from __future__ import annotations

from pathlib import Path

import pytest
from hostile_helpers import DATA, MBM, _panda_spec, _yaml

import strongarm as sa
from strongarm.cli import main


def test_the_python_api_names_a_wrong_limits_task_or_inertia():
    robot, task = sa.PlanarRR(), sa.paper_task("T1")
    with pytest.raises(ValueError, match="limits must be a strongarm.Limits"):
        sa.solve(sa.Request(robot, task, [1.0, 1.0]))  # was an AttributeError deep inside
    with pytest.raises(ValueError, match="task must be a strongarm.Task"):
        sa.solve(sa.Request(robot, {"start_position": [0, 0]}, sa.Limits.symmetric([1.0, 1.0])))
    traj = sa.load_result(DATA).trajectory
    with pytest.raises(sa.InputError, match="limits are given for 3 joints, robot 'planar_rr' "
                                            "has 2"):  # numpy broadcast
        sa.verify(sa.Request(robot, task, sa.Limits.symmetric([1.0, 1.0, 1.0])), trajectory=traj)
    with pytest.raises(sa.InputError, match="solve.request.: request must be a strongarm.Request"):
        sa.solve(robot)
    with pytest.raises(ValueError, match="payload inertia must be finite"):
        sa.Payload(1.0, inertia=float("nan"))  # was Pinocchio's "should be symmetric"


def test_what_no_plan_can_do_is_refused_before_solving():
    robot, task = sa.PlanarRR(), sa.paper_task("T1")
    slow = sa.Limits.percent_of_static(robot, [100, 100], max_velocity=[0.01, 0.01])
    # joint 1 moves 3.1 rad at 0.01 rad/s: at least 310 s, beyond max_duration
    with pytest.raises(ValueError, match=r"joint1 moves 3\.1 rad .* at least 310 s"):
        sa.solve(sa.Request(robot, task, slow, max_duration=10.0))
    tight = sa.Limits.percent_of_static(robot, [100, 100], position_lower=[-2.0, -3.0],
                                        position_upper=[3.0, 3.0])
    with pytest.raises(ValueError, match="task start_position: joint1 = -2.09 is outside"):
        sa.solve(sa.Request(robot, task, tight))


def test_a_via_posture_outside_the_position_limits_is_refused_before_solving():
    robot = sa.PlanarRR()
    lim = sa.Limits.symmetric([1.0, 1.0], position_lower=[-3, -3], position_upper=[3, 3])
    with pytest.raises(ValueError, match="via 1 position: joint1 = 3.5 is outside"):
        sa.solve(sa.Request(robot, sa.Task([-2, 0], [1, 0], via=[sa.Via([3.5, 0])]), lim))


def _heavy_request(folder: Path) -> Path:
    """box_panda's request with the goal's panda_joint2 at 0.91 rad: the arm reaches out
    level, and 5 kg at the hand need 1.12x that joint's torque limit to hold it there."""
    import yaml

    req = yaml.safe_load((MBM / "request0001.yaml").read_text())
    for c in req["goal_constraints"][0]["joint_constraints"]:
        if c["joint_name"] == "panda_joint2":
            c["position"] = 0.91
    return _yaml(folder / "heavy.yaml", req)


def test_an_unholdable_goal_is_named_with_joint_and_ratio():
    from strongarm.model.limits import holding_ratios, unheld_notes

    panda = sa.example_robot("panda", payload=sa.Payload(5.0, frame="panda_hand_tcp"))
    limits = sa.Limits.from_urdf(panda)
    goal = [0.4534, 0.91, 0.1941, -0.8668, -0.3799, 2.6069, -0.1899]
    ratio = holding_ratios(panda, limits, goal)
    assert ratio[1] == pytest.approx(1.12, abs=0.01) and ratio.argmax() == 1
    task = sa.Task([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785], goal)
    notes = unheld_notes(panda, task, limits)
    assert len(notes) == 1 and notes[0].startswith(
        "panda_joint2 needs 1.12x and panda_joint6 1.09x their torque limits to hold the end "
        "posture at rest"), notes
    light = sa.example_robot("panda", payload=sa.Payload(0.5, frame="panda_hand_tcp"))
    assert unheld_notes(light, task, sa.Limits.from_urdf(light)) == []
    moving = sa.Task(task.start_position, goal, end_velocity=[0.1] * 7)  # not held at rest
    assert unheld_notes(panda, moving, limits) == []


class _Stop(BaseException):
    """Raised by the stubbed planner: the test only needs what comes before it."""


def test_an_unholdable_goal_is_said_before_solving_and_not_refused(tmp_path, capsys,
                                                                   monkeypatch):
    from strongarm.planning import planner

    spec = _panda_spec(tmp_path, _heavy_request(tmp_path), mass=5.0)

    def stub(request, **kwargs):
        raise _Stop(request.task.end_position)

    monkeypatch.setattr(planner, "solve", stub)
    with pytest.raises(_Stop):  # the request reached the planner: not refused
        main(["solve", str(spec), "--no-progress", "--out", str(tmp_path / "r.json")])
    err = capsys.readouterr().err
    assert "strongarm solve: note: panda_joint2 needs 1.12x and panda_joint6 1.09x their " \
        "torque limits to hold the end posture at rest" in err, err


def test_a_failure_with_an_unholdable_goal_names_it_not_the_scene():
    from types import SimpleNamespace

    from scipy.optimize import OptimizeResult

    from strongarm.nlp.options import ProblemOptions
    from strongarm.planning.bounds import explain_failure

    panda = sa.example_robot("panda", payload=sa.Payload(5.0, frame="panda_hand_tcp"))
    limits = sa.Limits.from_urdf(panda)
    start = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    scene = sa.Scene(boxes=[sa.Box((0.5, 0.5, 0.5), (0.1, 0.1, 0.1), name="crate")])

    def why(goal):
        pb = SimpleNamespace(robot=panda, task=sa.Task(start, goal), limits=limits,
                             n_splines=[6] * 7, effort=False,
                             options=ProblemOptions(scene=scene, max_duration=10.0))
        return explain_failure(OptimizeResult(success=False, problem=pb, starts=[]),
                               compute=False)

    held = why([0.5, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    assert "may be what blocks this task" in held  # the reason before, where nothing else
    unheld = why([0.4534, 0.91, 0.1941, -0.8668, -0.3799, 2.6069, -0.1899])
    assert "panda_joint2 needs 1.12x" in unheld and "to hold the end posture at rest: a " \
        "plan must arrive there still accelerating" in unheld, unheld
    assert "may be what blocks" not in unheld, unheld
