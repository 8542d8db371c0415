"""Hostile input on the surfaces added after issue 14 (issue 36): MoveIt files, poses, lines,
vias, saved results for ``view``/``export``/``track``. Each case is one that once gave a wrong
answer; the expected behaviour is a clear error (exit 2 from the CLI) or the right answer."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from locations import DATA as DATA_DIR
from locations import EXAMPLES

import strongarm as sa
from strongarm.cli import main
from strongarm.errors import InputError
from strongarm.files.messages import quaternion_matrix
from strongarm.model.frames import FrameKinematics
from strongarm.model.scene.primitives import rpy_matrix

DATA = DATA_DIR / "t1_result.json"  # a verified planar RR plan (T1)


# ---------------------------------------------------------------------- silent wrong answers
@pytest.mark.parametrize("big", [1e200, 1e300, 1.7e308])
def test_huge_quaternion_is_the_rotation_it_names(big):
    # [s, 0, 0, s] is 90 degrees about x for any s > 0; squaring 1e200 overflows to inf, and
    # the old normalisation turned it into no rotation at all
    R = quaternion_matrix([big, 0.0, 0.0, big])
    np.testing.assert_allclose(R, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)


def test_huge_quaternion_in_a_moveit_scene_turns_the_plate(tmp_path):
    import yaml

    robot = sa.example_robot("panda")
    plate = {"id": "plate", "primitives": [{"type": "box", "dimensions": [0.4, 0.02, 0.3]}],
             "primitive_poses": [{"position": [0.6, 0.0, 0.4],
                                  "orientation": [1e200, 0.0, 0.0, 1e200]}]}
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump({"world": {"collision_objects": [plate]}}))
    box = sa.read_moveit_scene(path, robot).scene.obstacles[0]
    # turned 90 degrees about x: the thin (y) side now stands along z
    R = rpy_matrix(box.rpy)
    np.testing.assert_allclose(np.abs(R @ [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0], atol=1e-12)


def test_saved_result_with_nan_gravity_is_refused_by_export_and_view(tmp_path, capsys):
    t1 = json.loads(DATA.read_text())
    robot = t1["robot"] | {"gravity_m_s2": [0.0, float("nan"), 0.0]}
    src = tmp_path / "in.json"
    src.write_text(json.dumps(t1 | {"robot": robot}))
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["export", str(src), "--rate", "500", "--out", str(tmp_path / "o.csv")]) == 2
    assert re.search(r"field 'robot'.*gravity_m_s2\[1\] must be finite", capsys.readouterr().err)
    assert main(["view", str(src), "--out", str(tmp_path / "o.html")]) == 2
    assert "gravity_m_s2[1] must be finite" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_saved_result_whose_torques_are_nan_is_refused(tmp_path, capsys):
    t1 = json.loads(DATA.read_text())
    tau = np.asarray(t1["tau"], float)
    tau[3, 0] = float("nan")
    src = tmp_path / "in.json"
    doc = json.dumps(t1 | {"tau": tau.tolist()})
    src.write_text(doc)
    assert main(["export", str(src), "--rate", "500", "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert "tau" in err and ("finite" in err or "reproduce" in err)


def test_pose_of_a_frame_no_joint_moves_is_refused():
    ur5 = sa.example_robot("ur5")
    with pytest.raises(ValueError, match="frame 'base_link' of robot 'ur5' is not moved by any"):
        FrameKinematics(ur5, "base_link")
    FrameKinematics(ur5, "tool0")  # the arm's own tool frame is fine


def test_pose_on_the_built_in_arm_says_it_needs_a_urdf():
    with pytest.raises(ValueError, match="needs a URDF robot.*'planar_rr' has no frames"):
        FrameKinematics(sa.PlanarRR(), "tip")


def test_start_pose_of_base_link_exits_2(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text("""[robot]
urdf = "example:ur5"

[task]
start_pose = { frame = "base_link", position = [0.0, 0.0, 0.0], rpy = [0.0, 0.0, 0.0] }
end_position = [0.0, -1.2, 1.0, -1.4, -1.57, 0.0]
""")
    assert main(["solve", str(spec), "--out", str(tmp_path / "r.json")]) == 2
    assert "is not moved by any of its joints" in capsys.readouterr().err
    assert not (tmp_path / "r.json").exists()


def test_quaternion_of_zero_or_nan_is_refused():
    for q in ([0.0, 0.0, 0.0, 0.0], [math.nan, 0.0, 0.0, 1.0], [math.inf, 0.0, 0.0, 1.0]):
        with pytest.raises(InputError, match="quaternion"):
            quaternion_matrix(q)


def test_nan_free_copy_of_the_data_still_exports(tmp_path):
    src = tmp_path / "ok.json"
    shutil.copy(DATA, src)
    assert main(["export", str(src), "--rate", "500", "--out", str(tmp_path / "o.csv")]) == 0


# ---------------------------------------------------------------------- helpers
MBM = DATA_DIR / "mbm" / "box_panda"
BIG = 10**400  # an integer Python keeps, but no float holds
PANDA_JOINTS = [f"panda_joint{k}" for k in range(1, 8)]


def _cli(argv, capsys, folder: Path) -> tuple[int, str, str]:
    """``main(argv)``: exit code, stdout, stderr; the folder must be left unchanged."""
    before = sorted(p.name for p in folder.iterdir())
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert sorted(p.name for p in folder.iterdir()) == before, "a file was left behind"
    assert "Traceback" not in err and "internal error" not in err, err
    return code, out, err


def _one_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("strongarm")]
    assert len(lines) == 1 and len(err.strip().splitlines()) == 1, err
    return lines[0]


def _yaml(path: Path, msg: dict) -> Path:
    import yaml

    path.write_text(yaml.safe_dump(msg))
    return path


def _panda_spec(folder: Path, request: Path | None = None, mass: float = 2.0) -> Path:
    spec = folder / "panda.toml"
    task = f'moveit = "{request}"' if request else \
        "start_position = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]\n" \
        "end_position = [0.5, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]"
    spec.write_text(f'[robot]\nurdf = "example:panda"\njoints = {json.dumps(PANDA_JOINTS)}\n'
                    f'[robot.payload]\nmass = {mass}\nframe = "panda_hand_tcp"\n'
                    f"[task]\n{task}\n[solve]\nstarts = 1\n")
    return spec


def _plate(dims, orientation=(0.0, 0.0, 0.0, 1.0)) -> dict:
    return {"world": {"collision_objects": [
        {"id": "plate", "primitives": [{"type": "box", "dimensions": list(dims)}],
         "primitive_poses": [{"position": [0.6, 0.0, 0.4], "orientation": list(orientation)}]}]}}


# ---------------------------------------------------------------------- impossible requests
@pytest.mark.parametrize("line, match", [
    ("0,0,1,3", r"the retreat's far end \(tool0 moved 3 m along \[0.0, 0.0, 1.0\].* is out "
                r"of reach of 'ur5': it lies 3.\d+ m from shoulder_pan_joint.*at most 1.24 m"),
    ("0,0,1,1e9", r"retreat: line distance 1e\+09 m is beyond the 1e\+06 m"),
    ("0,0,1,0.9", r"the retreat's far end .* is out of reach with the pose's orientation: "
                  r"inverse kinematics from 49 seeds .* comes no nearer than"),
])
def test_a_retreat_out_of_reach_exits_2_before_solving(line, match, tmp_path, capsys):
    spec = EXAMPLES / "ur5_pick_place_poses.toml"
    code, _, err = _cli(["solve", spec, "--retreat", line, "--out", tmp_path / "r.json"],
                        capsys, tmp_path)
    assert code == 2 and re.search(match, _one_line(err)), err


def test_a_2_m_approach_of_the_panda_exits_2(tmp_path, capsys):
    spec = EXAMPLES / "panda_hand_pose.toml"
    code, _, err = _cli(["solve", spec, "--approach", "0,0,-1,2", "--out", tmp_path / "r.json"],
                        capsys, tmp_path)
    assert code == 2 and re.search(r"the approach's far end \(panda_hand_tcp moved 2 m back "
                                   r"against \[0.0, 0.0, -1.0\] from its end pose\) at .* is "
                                   r"out of reach of 'panda'", err), err


def test_a_via_whose_posture_misses_its_own_pose_exits_2(tmp_path, capsys):
    spec = tmp_path / "via.toml"
    spec.write_text('[robot]\nurdf = "example:ur5"\n[task]\n'
                    "start_position = [0.0, -1.2, 1.0, -1.4, -1.57, 0.0]\n"
                    "end_position = [1.0, -1.2, 1.0, -1.4, -1.57, 0.0]\n[[task.via]]\n"
                    "position = [0.5, -1.2, 1.0, -1.4, -1.57, 0.0]\n"
                    'pose = { frame = "tool0", position = [0.3, 0.3, 0.3], rpy = [0.0, 0.0, '
                    "0.0] }\n")
    code, _, err = _cli(["solve", spec, "--out", tmp_path / "r.json"], capsys, tmp_path)
    assert code == 2 and re.search(r"via 1: its posture does not meet its own pose tool0 at "
                                   r"\[0.3, 0.3, 0.3\] m: forward kinematics puts tool0 "
                                   r"0.\d+ m and \d.\d+ rad from it", err), err


def test_a_task_built_in_python_is_checked_against_the_arm():
    ur5 = sa.example_robot("ur5")
    q = np.array([0.0, -1.2, 1.0, -1.4, -1.57, 0.0])
    far = sa.Pose("tool0", [0.3, 0.3, 0.3], rpy=[0.0, 0.0, 0.0])
    task = sa.Task(q, q + 0.5, via=[sa.Via(q + 0.2, far)])
    with pytest.raises(InputError, match="via 1: its posture does not meet its own pose"):
        task.check_robot(ur5)
    task = sa.Task(q, q + 0.5, start_pose=far)
    with pytest.raises(InputError, match="task start_position does not meet its pose"):
        task.check_robot(ur5)


def test_option_vectors_of_the_wrong_length_exit_2(tmp_path, capsys):
    spec = EXAMPLES / "ur5_pick_place_poses.toml"
    for argv, match in (
            (["solve", spec, "--retreat", "0,0,1"], "--retreat must be DX,DY,DZ,DIST"),
            (["solve", spec, "--start-pose", "tool0:1,2:0,0,0"], "3 position values"),
            (["solve", spec, "--box", "1,2,3"], "--box needs 6 values"),
            (["solve", spec, "--splines", "3,3"], "--splines needs 1 or 6 values"),
            (["solve", "--task", "T1", "--limits", "50%"], "--limits needs 2 values")):
        code, _, err = _cli([*argv, "--out", tmp_path / "r.json"], capsys, tmp_path)
        assert code == 2 and match in err, (argv, err)


def test_a_moveit_request_beside_start_pose_says_what_conflicts(tmp_path, capsys):
    spec = _panda_spec(tmp_path, MBM / "request0001.yaml")
    code, _, err = _cli(["solve", spec, "--start-pose", "panda_hand_tcp:0.5,0,0.4:3.14,0,0",
                         "--out", tmp_path / "r.json"], capsys, tmp_path)
    line = _one_line(err)
    assert code == 2 and "--start-pose and the start state of the MoveIt request " \
        "'request0001.yaml' both give the start of the motion" in line, err
    assert "start_position" not in line  # the user gave none


# ---------------------------------------------------------------------- unholdable ends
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


# ---------------------------------------------------------------------- hangs and blow-ups
def test_a_50_mb_scene_is_refused_at_once(tmp_path, capsys):
    import time

    box = ("  - id: b{k}\n    primitives: [{{type: 1, dimensions: [0.1, 0.1, 0.1]}}]\n"
           "    primitive_poses: [{{position: [1.0, 1.0, 1.0], orientation: [0, 0, 0, 1]}}]\n")
    text = "world:\n  collision_objects:\n" + "".join(box.format(k=k) for k in range(320_000))
    path = tmp_path / "huge.yaml"
    path.write_text(text)
    assert path.stat().st_size > 40e6
    t0 = time.perf_counter()
    with pytest.raises(InputError, match=r"huge.yaml: \d+.\d MB is more than the 20 MB a "
                                         r"PlanningScene file may have"):
        sa.read_moveit_scene(path)
    assert time.perf_counter() - t0 < 1.0
    spec = _panda_spec(tmp_path)
    code, _, err = _cli(["solve", spec, "--moveit-scene", path], capsys, tmp_path)
    assert code == 2 and "MB is more than the 20 MB" in _one_line(err)


def test_more_than_10000_objects_are_refused_before_they_are_built(tmp_path):
    obj = ("  - {{id: b{k}, primitives: [{{type: 1, dimensions: [1, 1, 1]}}], "
           "primitive_poses: [{{}}]}}\n")
    import time

    import yaml

    path = tmp_path / "many.yaml"
    path.write_text("world:\n  collision_objects:\n"
                    + "".join(obj.format(k=k) for k in range(10_001)))
    t0 = time.perf_counter()  # counted on the parser's events: PyYAML would take seconds
    with pytest.raises(InputError, match=r"many.yaml: world collision_objects: more than "
                                         r"10,000 objects at line 10003, column 5"):
        sa.read_moveit_scene(path)
    assert time.perf_counter() - t0 < 2.0
    with pytest.raises(InputError, match=r"PlanningScene: world collision_objects: 10,001 "
                                         r"objects with 10,001 primitives; a scene may have at "
                                         r"most 10,000 obstacles"):
        sa.read_moveit_scene(yaml.safe_load(path.read_text()))  # a mapping: counted too
    boxes = [sa.Box((0.0, 0.0, float(k)), (0.1, 0.1, 0.1)) for k in range(10_001)]
    with pytest.raises(InputError, match="scene has 10,001 obstacles, more than the 10,000"):
        sa.Scene(boxes=boxes)


def _laughs(levels: int = 9) -> str:
    """The "billion laughs": each anchor nine aliases of the one before (9**9 leaves)."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, levels):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]")
    return "\n".join(lines) + f"\nworld: *a{levels - 1}\n"


@pytest.mark.parametrize("reader", ["scene", "request"])
def test_a_billion_laughs_is_refused_in_well_under_a_second(reader, tmp_path, capsys):
    import time

    path = tmp_path / "laughs.yaml"
    path.write_text(_laughs())
    assert path.stat().st_size < 1200
    read = sa.read_moveit_scene if reader == "scene" else \
        (lambda p: sa.read_moveit_request(p, sa.example_robot("panda")))
    t0 = time.perf_counter()
    with pytest.raises(InputError) as err:
        read(path)
    assert time.perf_counter() - t0 < 0.5 + (2.0 if reader == "request" else 0.0)
    msg = str(err.value)
    assert re.match(r".*laughs.yaml: YAML alias \*a0 at line 2, column \d+ repeats an "
                    r"anchored value: aliases are refused", msg), msg
    assert "lol" not in msg and len(msg) < 300 and "\n" not in msg
    # a mapping already loaded (PyYAML shares the repeated parts): bounded walk, short message
    import yaml

    doc = yaml.safe_load(path.read_text())
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="more than 1,000,000 values") as err:
        sa.read_moveit_scene(doc)
    assert time.perf_counter() - t0 < 5.0 and len(str(err.value)) < 300


# ---------------------------------------------------------------------- internal errors
def test_an_integer_too_large_for_a_float_exits_2_naming_the_entry(tmp_path, capsys):
    import yaml

    spec = _panda_spec(tmp_path)
    scene = _yaml(tmp_path / "s.yaml", _plate([BIG, 0.02, 0.3]))
    code, _, err = _cli(["solve", spec, "--moveit-scene", scene], capsys, tmp_path)
    assert code == 2 and re.search(r"s.yaml: world collision_objects\[0\] 'plate' "
                                   r"primitives\[0\] dimensions\[0\] is an integer of 401 "
                                   r"digits, too large for a float", _one_line(err)), err
    req = yaml.safe_load((MBM / "request0001.yaml").read_text())
    req["goal_constraints"][0]["joint_constraints"][1]["position"] = BIG
    request = _yaml(tmp_path / "r.yaml", req)
    code, _, err = _cli(["solve", spec, "--moveit-request", request], capsys, tmp_path)
    assert code == 2 and re.search(r"r.yaml: goal_constraints\[0\] joint_constraints\[1\] "
                                   r"\(panda_joint2\) position is an integer of 401 digits",
                                   err), err
    for table, entry in (("[[scene.boxes]]\ncenter = [0.5, 0.5, 0.5]\nsize = [BIG, 0.1, "
                          "0.1]\n", r"\[scene\] boxes\[0\].size is an integer of 401 "
                                     r"digits at \[0\]"),
                         ('[task.start_pose]\nframe = "tool0"\nposition = [0.3, BIG, 0.3]\n'
                          "rpy = [0.0, 0.0, 0.0]\n", r"\[task\] start_pose.position is an "
                                                      r"integer of 401 digits at \[1\]")):
        ur5 = tmp_path / "ur5.toml"
        ur5.write_text('[robot]\nurdf = "example:ur5"\n[task]\n'
                       "end_position = [0.0, -1.2, 1.0, -1.4, -1.57, 0.0]\n"
                       + table.replace("BIG", str(BIG)))
        code, _, err = _cli(["solve", ur5], capsys, tmp_path)
        assert code == 2 and re.search(f"spec file '.*ur5.toml': {entry}, too large for a "
                                       "float", err), err
    t1 = json.loads(DATA.read_text())
    result = tmp_path / "big.json"
    result.write_text(json.dumps(t1 | {"duration": 0.5}).replace('"duration": 0.5',
                                                                 f'"duration": {BIG}'))
    for argv in (["export", result, "--rate", "500", "--out", tmp_path / "o.csv"],
                 ["view", result, "--out", tmp_path / "o.html"], ["track", result]):
        code, _, err = _cli(argv, capsys, tmp_path)
        assert code == 2 and "field 'duration' is an integer of 401 digits, too large for " \
            "a float" in err, (argv, err)


@pytest.mark.parametrize("command", ["solve", "export", "view", "track", "bag"])
def test_an_output_name_too_long_for_the_file_system_exits_2(command, tmp_path, capsys):
    shutil.copy(DATA, tmp_path / "t1.json")
    name = str(tmp_path / ("a" * 300))
    argv = {"solve": ["solve", "--task", "T1", "--limits", "50%", "75%", "--out",
                      name + ".json"],
            "export": ["export", tmp_path / "t1.json", "--rate", "500", "--out", name + ".csv"],
            "view": ["view", tmp_path / "t1.json", "--out", name + ".html"],
            "track": ["track", tmp_path / "t1.json", "--out", name + ".json"],
            "bag": ["export", tmp_path / "t1.json", "--rate", "500", "--format", "mcap",
                    "--out", str(tmp_path / ("b" * 252))]}[command]
    code, _, err = _cli(argv, capsys, tmp_path)
    assert code == 2 and re.search(r"--out: the file name is \d+ bytes long.*; the file "
                                   r"system takes at most 255", _one_line(err)), err


def test_a_payload_beyond_any_arm_exits_2(tmp_path, capsys):
    for argv, match in ((["--payload", "1e300"], "--payload must be >= 0 kg and at most 10000"),
                        (["--payload-range", "1,1e300"], "--payload-range needs two masses"),
                        (["--link2-length", "1e300"], "--link2-length must be > 0 m")):
        code, _, err = _cli(["solve", "--task", "T1", "--limits", "50%", "75%", *argv],
                            capsys, tmp_path)
        assert code == 2 and match in err, (argv, err)


# ---------------------------------------------------------------------- misleading messages
def test_a_malformed_yaml_file_is_one_line_with_line_and_column(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("world:\n  collision_objects:\n    - id: [a\n  b: : c\n")
    with pytest.raises(InputError) as err:
        sa.read_moveit_scene(path)
    msg = str(err.value)
    assert "\n" not in msg and re.search(r"bad.yaml: not valid YAML at line 4, column \d+: "
                                         r"did not find expected ',' or '\]' \(while parsing a "
                                         r"flow sequence\)", msg), msg
    code, _, err = _cli(["solve", _panda_spec(tmp_path), "--moveit-scene", path], capsys,
                        tmp_path)
    assert code == 2 and "not valid YAML at line 4" in _one_line(err)


def test_a_box_of_1e300_m_is_refused_up_front(tmp_path, capsys):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow on the way
        with pytest.raises(InputError, match=r"'plate' primitives\[0\]: box size\[0\] = 1e\+300 "
                                             r"m is beyond the 1e\+06 m a scene may have"):
            sa.read_moveit_scene(_plate([1e300, 0.02, 0.3]))
        with pytest.raises(InputError, match=r"sphere radius = 1e\+07 m is beyond"):
            sa.Sphere((0.0, 0.0, 0.0), 1e7)
    code, _, err = _cli(["solve", "--task", "T1", "--limits", "50%", "75%", "--box",
                         "0.5,0.5,1e300,0.1"], capsys, tmp_path)
    assert code == 2 and "box size[0] = 1e+300 m is beyond the 1e+06 m" in err, err
    code, _, err = _cli(["solve", _panda_spec(tmp_path), "--moveit-scene",
                         _yaml(tmp_path / "s.yaml", _plate([1e300, 0.02, 0.3]))],
                        capsys, tmp_path)
    assert code == 2 and "box size[0] = 1e+300 m is beyond" in err and "inf mm" not in err


# ---------------------------------------------------------------------- saved results
@pytest.mark.parametrize("edit, match", [
    (lambda d: d["task"].update(start_position=[0.0, 0.0, 0.0]),
     r"field 'task': start_position gives 3 joints, the samples 'q' 2"),
    (lambda d: d["limits"].update(torque_lower=[-1.0, -1.0, -1.0]),
     r"field 'limits': torque_lower gives 3 joints"),
    (lambda d: d.update(knots=d["knots"][:1]), r"field 'knots' gives 1 joints"),
    (lambda d: d["robot"].update(joint_names=["a", "b", "c"]),
     r"field 'robot': joint_names gives 3 joints"),
    (lambda d: d.update(payload_range_kg=[1.0]), r"field 'payload_range_kg' must be two masses"),
    (lambda d: d.update(payload_range_kg=[5.0, 1.0]), r"'payload_range_kg' must be two masses"),
    (lambda d: d["verification"].update(max_violation=float("nan")),
     r"field 'verification': max_violation must be finite, got nan"),
    (lambda d: d["task"].update(start_pose={"frame": "tip", "position": [0, 0, 0],
                                            "rpy": [0, 0, 0]}),
     r"field 'task' does not fit field 'robot': a pose of frame 'tip' needs a URDF robot"),
])
@pytest.mark.parametrize("command", ["export", "view", "track"])
def test_a_damaged_result_is_refused_before_use(edit, match, command, tmp_path, capsys):
    doc = json.loads(DATA.read_text())
    edit(doc)
    src = tmp_path / "in.json"
    src.write_text(json.dumps(doc))
    argv = {"export": ["export", src, "--rate", "500", "--out", tmp_path / "o.csv"],
            "view": ["view", src, "--out", tmp_path / "o.html"],
            "track": ["track", src, "--out", tmp_path / "o.json"]}[command]
    code, _, err = _cli(argv, capsys, tmp_path)  # track: before "the plan carries no payload"
    assert code == 2 and re.search(match, _one_line(err)), err
