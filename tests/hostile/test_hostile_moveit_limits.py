"""Hostile MoveIt joint_limits.yaml files (strongarm.files.moveit_limits): not YAML, not a
mapping, negative, NaN, a typo'd joint or key, a has_* that is no bool, a scaling factor
outside (0, 1] -- refused naming the file, the joint and the key; ``solve --moveit-limits``
exits 2 on one line and writes nothing."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from hostile_helpers import PANDA_JOINTS, _cli, _one_line, _panda_spec
from hypothesis import given, settings
from hypothesis import strategies as st

import strongarm as sa
from strongarm.errors import InputError
from strongarm.files.moveit_limits import _JOINT_KEYS


@pytest.fixture(scope="module")
def panda():
    return sa.example_robot("panda")


def _limits(tmp_path, joints, name="jl.yaml", **top):
    path = tmp_path / name
    path.write_text(yaml.safe_dump({**top, "joint_limits": joints}))
    return path


BAD = [  # (joint_limits, top-level keys, the message)
    ({"panda_joint2": {"has_velocity_limits": True, "max_velocity": -1.0}}, {},
     r"jl.yaml: joint_limits 'panda_joint2': max_velocity must be > 0 rad/s \(m/s\), got -1"),
    ({"panda_joint2": {"has_velocity_limits": False, "max_velocity": -1.0}}, {},
     r"max_velocity must be > 0 rad/s \(m/s\), got -1.0? \(or 0 with has_velocity_limits: "
     r"false\)"),
    ({"panda_joint1": {"has_acceleration_limits": True, "max_acceleration": 0}}, {},
     r"'panda_joint1': max_acceleration must be > 0 rad/s\^2"),
    ({"panda_joint3": {"max_jerk": float("nan")}}, {},
     r"'panda_joint3': max_jerk must be finite, got nan"),
    ({"panda_joint1": {"has_velocity_limits": "yes", "max_velocity": 1.0}}, {},
     r"'panda_joint1': has_velocity_limits must be true or false, got 'yes'"),
    ({"panda_joint1": {"has_position_limits": 1, "min_position": 0.0}}, {},
     r"'panda_joint1': has_position_limits must be true or false, got 1"),
    ({"panda_joint1": {"max_velocity": "fast"}}, {},
     r"'panda_joint1': max_velocity must be a number, got 'fast'"),
    ({"panda_jiont2": {"max_velocity": 1.0}}, {},
     r"joint_limits 'panda_jiont2' is no joint of the robot's URDF \(did you mean "
     r"'panda_joint2'\?\)"),
    ({"panda_joint1": {"max_velocty": 1.0}}, {},
     r"'panda_joint1': unknown key\(s\) \['max_velocty'\]"),
    ({"panda_joint1": [1.0]}, {}, r"'panda_joint1' must be a mapping of limits"),
    ({"panda_joint1": {"min_position": 1.0, "max_position": -1.0}}, {},
     r"'panda_joint1': min_position 1 must be below max_position -1"),
    ({"panda_joint4": {"min_position": 0.5, "max_position": 1.0}}, {},
     r"'panda_joint4': its position range does not meet the limits it applies to"),
    ({"default_velocity_scaling_factor": 0.5}, {},
     r"a scaling factor belongs at the top level of the file"),
    ({}, {"default_velocity_scaling_factor": 1.5},
     r"jl.yaml: default_velocity_scaling_factor must be in \(0, 1\]"),
    ({}, {"default_acceleration_sacling_factor": 0.1},
     r"jl.yaml: unknown top-level key\(s\) \['default_acceleration_sacling_factor'\]"),
]


@pytest.mark.parametrize(("joints", "top", "match"), BAD)
def test_bad_values_are_refused_naming_the_file_joint_and_key(panda, tmp_path, joints, top,
                                                              match):
    with pytest.raises(InputError, match=match):
        sa.read_moveit_limits(_limits(tmp_path, joints, **top), panda)


def test_a_file_that_is_no_joint_limits_yaml_is_refused(panda, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("joint_limits:\n  panda_joint1: {max_velocity: [1\n")
    with pytest.raises(InputError, match=r"bad.yaml: not valid YAML at line \d+, column \d+"):
        sa.read_moveit_limits(bad, panda)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(InputError, match=r"bad.yaml: expected a joint_limits.yaml \(a YAML "
                                         r"mapping\), got list"):
        sa.read_moveit_limits(bad, panda)
    bad.write_text("default_velocity_scaling_factor: 0.1\n")
    with pytest.raises(InputError, match=r"bad.yaml: joint_limits must be a mapping of joint "
                                         r"names to their limits, got None"):
        sa.read_moveit_limits(bad, panda)
    with pytest.raises(InputError, match=r"joint_limits.yaml file '.*absent.yaml' does not "
                                         r"exist"):
        sa.read_moveit_limits(tmp_path / "absent.yaml", panda)
    with pytest.raises(InputError, match=r"a MoveIt joint_limits.yaml needs a URDF robot"):
        sa.read_moveit_limits(bad, sa.PlanarRR())


def test_the_setup_assistants_zeros_with_has_false_are_no_error(panda, tmp_path):
    # has_acceleration_limits: false, max_acceleration: 0 is what the Setup Assistant writes
    path = _limits(tmp_path, {"panda_joint1": {"has_velocity_limits": True, "max_velocity": 1.0,
                                               "has_acceleration_limits": False,
                                               "max_acceleration": 0}})
    assert sa.read_moveit_limits(path, panda).limits.max_velocity[0] == 1.0


def test_spec_keys_that_are_wrong_are_refused(tmp_path):
    _limits(tmp_path, {"panda_joint1": {"max_velocity": 1.0}})
    spec = _panda_spec(tmp_path)
    text = spec.read_text()
    for table, match in (('moveit_scaling = "yes"\nmoveit = "jl.yaml"',
                          r"\[limits\] moveit_scaling must be true or false, got 'yes'"),
                         ("moveit_scaling = true",
                          r"\[limits\] moveit_scaling needs moveit"),
                         ("moveit = 3", r"\[limits\] moveit must be the path of a YAML file"),
                         ('moveit = "absent.yaml"', r"joint_limits.yaml file '.*absent.yaml' "
                                                    r"does not exist")):
        spec.write_text(text.replace("[task]", f"[limits]\n{table}\n[task]"))
        with pytest.raises(InputError, match=match):
            sa.load_spec(spec)
    planar = tmp_path / "planar.toml"
    planar.write_text('[robot]\nbuiltin = "planar_rr"\n[limits]\ntorque = [1, 1]\n'
                      'moveit = "jl.yaml"\n[task]\nstart_position = [0, 0]\n'
                      "end_position = [1, 0]\n")
    with pytest.raises(InputError, match=r"\[limits\] moveit: MoveIt joint limits need a URDF"):
        sa.load_spec(planar)


def test_cli_bad_moveit_limits_exit_2_on_one_line_and_write_nothing(tmp_path, capsys,
                                                                    monkeypatch):
    monkeypatch.chdir(tmp_path)
    spec = _panda_spec(tmp_path)
    out = ["--out", "r.json", "--report", "r.html", "--no-progress"]
    for joints, match in (({"panda_joint2": {"max_velocity": -1.0}},
                           "'panda_joint2': max_velocity must be > 0"),
                          ({"panda_joint1": {"has_velocity_limits": "yes"}},
                           "has_velocity_limits must be true or false, got 'yes'"),
                          ({"panda_jiont2": {}}, "is no joint of the robot's URDF")):
        bad = _limits(tmp_path, joints)
        code, _, err = _cli(["solve", spec, "--moveit-limits", bad, *out], capsys, tmp_path)
        assert code == 2 and match in _one_line(err), err
    code, _, err = _cli(["solve", spec, "--moveit-limits", "absent.yaml", *out], capsys,
                        tmp_path)
    assert code == 2 and "--moveit-limits: file 'absent.yaml' does not exist" in _one_line(err)
    code, _, err = _cli(["solve", "--task", "T1", "--limits", "50%", "75%", "--moveit-limits",
                         bad, *out], capsys, tmp_path)
    assert code == 2 and "--moveit-limits needs a spec file giving a URDF robot" in err


# ---------------------------------------------------------------------- property
HOSTILE = st.sampled_from([math.nan, math.inf, -math.inf, 10**400, -1, 0, 0.0, 5e-324, 1e300,
                           True, False, None, "x", "1e400", "nan", "", [], {}, [1.0],
                           {"x": 1}])
VALUE = st.one_of(HOSTILE, st.booleans(), st.floats(0.01, 10.0), st.floats(-5.0, 5.0))
ENTRY = st.dictionaries(st.sampled_from([*sorted(_JOINT_KEYS), "max_velocty"]), VALUE,
                        max_size=6)
NAMES = st.sampled_from([*PANDA_JOINTS, "panda_finger_joint1", "panda_joint8", "nope", 7, ""])
FILES = st.fixed_dictionaries(
    {"joint_limits": st.dictionaries(NAMES, st.one_of(ENTRY, ENTRY, HOSTILE), max_size=5)},
    optional={"default_velocity_scaling_factor": VALUE,
              "default_acceleration_scaling_factor": VALUE})


@settings(max_examples=150, deadline=None, database=None)
@given(msg=FILES)
def test_any_file_is_read_never_looser_than_the_urdf_or_refused(panda, msg):
    # the module-scoped panda: hypothesis runs every example on the same robot
    try:
        lim = sa.read_moveit_limits(msg, panda).limits
    except InputError as err:
        assert str(err).startswith(("joint_limits.yaml: ", "joint_limits.yaml file")), err
        return
    u = panda.urdf_limits()
    for arr in (lim.max_velocity, lim.max_acceleration, lim.max_jerk, lim.torque_upper):
        assert not np.isnan(arr).any() and np.all(arr > 0)
    assert np.all(lim.max_velocity <= u["velocity"]) and np.all(lim.torque_upper <= u["effort"])
    assert np.all(lim.torque_lower >= -u["effort"])
    assert np.all(lim.position_lower >= u["position_lower"])
    assert np.all(lim.position_upper <= u["position_upper"])
    assert np.all(lim.position_lower < lim.position_upper)
