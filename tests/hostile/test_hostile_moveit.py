"""Hostile MoveIt files (strongarm.files.moveit): huge, deeply aliased, malformed or with numbers
no float holds -- refused at once naming the entry on one line; what a request asks that is
not applied is said; a quaternion of huge entries is still the rotation it names."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from hostile_helpers import DATA, MBM, _cli, _one_line, _panda_spec, _plate, _yaml
from locations import DATA as DATA_DIR

import strongarm as sa
from strongarm.errors import InputError
from strongarm.model.scene.primitives import rpy_matrix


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


BIG = 10**400  # an integer Python keeps, but no float holds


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


def test_a_moveit_requests_velocity_scaling_is_said_not_silently_ignored():
    import yaml

    path = DATA_DIR / "mbm" / "box_panda" / "request0001.yaml"
    msg = yaml.safe_load(path.read_text())
    robot = sa.example_robot("panda", fixed_positions={"panda_finger_joint1": 0.04,
                                                       "panda_finger_joint2": 0.04})
    assert not any("scaling" in n for n in sa.read_moveit_request(msg, robot).notes)  # 0: 1
    msg["max_velocity_scaling_factor"] = 0.1
    notes = sa.read_moveit_request(msg, robot).notes
    assert any("max_velocity_scaling_factor 0.1 not applied" in n for n in notes), notes
