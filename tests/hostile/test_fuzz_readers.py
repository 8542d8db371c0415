"""Property tests (hypothesis) of the readers added after issue 14 (issue 36), beside those
of ``tests/hostile/test_fuzz.py``: a MoveIt scene (YAML), a MoveIt request (YAML), a spec's
pose / line / via tables (TOML) and a saved result (JSON). Any input either loads to
finite, validated objects or raises :class:`strongarm.errors.InputError` (or the
ValueError the API documents), within a second (the spec's, which solves inverse
kinematics for up to three poses, within two), never another exception.

Inputs are valid messages with hostile parts: NaN, infinities, 10**400 (an integer no
float holds), 1e300 m, strings, booleans, wrong lengths, missing and unknown keys,
aliases, nesting, truncated text. Through the command line (``solve --moveit-scene``,
``export``, ``view``, ``track``; the planner stubbed), the same inputs exit 0, 1 or 2 with
one line and leave no file on exit 2, never 3.
"""

from __future__ import annotations

import copy
import json
import math
import time
import warnings

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, currently_in_test_context, event, given, note, settings
from hypothesis import strategies as st
from locations import DATA

import strongarm as sa
from strongarm.errors import InputError

MBM = DATA / "mbm" / "box_panda"
BIG = 10**400
SECOND = 1.0


def fuzz(examples: int) -> settings:
    """Modest runs (the whole file well under a minute), no example database; the time
    limit is the test's own assertion (a deadline would flake on a loaded machine)."""
    return settings(max_examples=examples, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow, HealthCheck.data_too_large])


HOSTILE = st.sampled_from([math.nan, math.inf, -math.inf, BIG, -BIG, 1e300, -1e300, 1e7, 0,
                           -1, 0.0, 5e-324, True, None, "x", "1e400", "nan", "", [], {},
                           [1.0], {"x": 1}])


def hostile_vector(n: int, scale: float = 1.0):
    """n numbers with one hostile among them, a list of the wrong length, or a hostile
    value in place of the list."""
    good = st.floats(-scale, scale, allow_nan=False)
    one_bad = st.tuples(st.lists(good, min_size=n, max_size=n), st.integers(0, n - 1),
                        HOSTILE).map(lambda t: t[0][:t[1]] + [t[2]] + t[0][t[1] + 1:])
    return st.one_of(one_bad, one_bad, st.lists(good, min_size=0, max_size=n + 2), HOSTILE)


def maybe(strategy, value):
    """Mostly the valid ``value``, sometimes what ``strategy`` draws."""
    return st.one_of(st.just(value), st.just(value), st.just(value), strategy)


def _timed(fn, *args, limit: float = SECOND):
    """``fn(*args)``, or the InputError/ValueError it raises; never anything else, and
    within ``limit`` seconds (timed twice when the first exceeds it: a pause of a shared
    machine is not the reader's), with no RuntimeWarning (numpy's overflow) on the way."""
    took = math.inf
    for _ in range(2):
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():  # no overflow on the way to an answer either
                warnings.simplefilter("error", RuntimeWarning)
                out, err = fn(*args), None
        except ValueError as e:  # InputError is one; the API documents ValueError
            out, err = None, e
            msg = str(e)
            assert msg and "\n" not in msg.strip() and len(msg) < 2000, msg
        took = min(took, time.perf_counter() - t0)
        if took < limit:
            if currently_in_test_context():  # hypothesis' statistics: both must occur
                event("loaded" if err is None else "refused")
            return out, err
    raise AssertionError(f"{took:.2f} s, more than {limit:g} s")


def _finite(*values) -> None:
    for v in values:
        if v is None:
            continue
        a = np.asarray(v, float)
        assert np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1e7), v


# ---------------------------------------------------------------------- MoveIt scene
@st.composite
def scene_messages(draw):
    """A PlanningScene of a few primitives with hostile parts."""
    objects = []
    for k in range(draw(st.integers(0, 3))):
        kind = draw(st.sampled_from(["box", "sphere", "cylinder", 1, 2, 3, 4, "cone", "mesh",
                                     None, True]))
        n = {"box": 3, 1: 3, "sphere": 1, 2: 1, "cylinder": 2, 3: 2}.get(kind, 2)
        prim = {"type": kind, "dimensions": draw(maybe(hostile_vector(n), [0.1] * n))}
        pose = {"position": draw(maybe(hostile_vector(3, 2.0), [0.5, 0.0, 0.3])),
                "orientation": draw(maybe(hostile_vector(4), [0.0, 0.0, 0.0, 1.0]))}
        obj = {"id": draw(maybe(st.sampled_from(["", None, 5, "b0"]), f"b{k}")),
               "primitives": draw(maybe(st.sampled_from([[], None, "x", [prim, prim]]),
                                        [prim])),
               "primitive_poses": draw(maybe(st.sampled_from([[], [pose, pose], {}]), [pose]))}
        if draw(st.booleans()):
            obj["pose"] = draw(maybe(st.sampled_from([{"position": [BIG, 0, 0]}, "x", {}]),
                                     {"position": [0.0, 0.1, 0.0],
                                      "orientation": [0.0, 0.0, 0.0, 1.0]}))
        if draw(st.integers(0, 9)) == 0:
            obj["header"] = {"frame_id": draw(st.sampled_from(["world", "elsewhere", 5]))}
        objects.append(obj)
    msg = {"world": {"collision_objects": objects}}
    if draw(st.integers(0, 4)) == 0:
        names = [o.get("id") for o in objects] + ["panda_link0"]
        msg["allowed_collision_matrix"] = {
            "entry_names": names,
            "entry_values": draw(maybe(st.sampled_from([[[True]], "x", [[BIG]]]),
                                       [[True] * len(names)] * len(names)))}
    return msg


def yaml_texts(messages):
    """The message as YAML text, sometimes damaged: cut short, an alias added, nested."""
    def damage(pair):
        text, how = pair
        if how == 1:
            return text[: len(text) // 2]
        if how == 2:
            return "base: &b [1, 2]\nagain: *b\n" + text
        if how == 3:
            return "deep: " + "[" * 80 + "]" * 80 + "\n" + text
        return text
    return st.tuples(messages.map(lambda m: yaml.safe_dump(m, sort_keys=False)),
                     st.integers(0, 12)).map(damage)


def _check_scene(read) -> None:
    for o in read.scene.obstacles:
        _finite(o.center, getattr(o, "size", None), getattr(o, "radius", None),
                getattr(o, "length", None), getattr(o, "rpy", None))
    assert len(read.scene.obstacles) <= 10_000


@fuzz(60)
@given(text=yaml_texts(scene_messages()))
def test_fuzz_moveit_scene(text, tmp_path_factory):
    path = tmp_path_factory.mktemp("scene") / "scene.yaml"
    path.write_text(text)
    note(text[:2000])
    read, err = _timed(sa.read_moveit_scene, path)
    if err is None:
        _check_scene(read)
    else:
        assert isinstance(err, InputError), repr(err)
        assert str(err).startswith(str(path)) or "PlanningScene file" in str(err), str(err)


@fuzz(30)
@given(msg=scene_messages())
def test_fuzz_moveit_scene_as_a_mapping(msg):
    read, err = _timed(sa.read_moveit_scene, copy.deepcopy(msg))
    if err is None:
        _check_scene(read)
    else:
        assert isinstance(err, InputError), repr(err)


# ---------------------------------------------------------------------- MoveIt request
PANDA = None


def panda():
    global PANDA
    if PANDA is None:
        PANDA = sa.example_robot("panda")
    return PANDA


REQUEST = yaml.safe_load((MBM / "request0001.yaml").read_text())


@st.composite
def request_messages(draw):
    msg = copy.deepcopy(REQUEST)
    js = msg["start_state"]["joint_state"]
    n = len(js["name"])
    js["position"] = draw(maybe(hostile_vector(n), js["position"]))
    if draw(st.integers(0, 5)) == 0:
        js["name"] = draw(st.sampled_from([js["name"][:3], js["name"] + ["extra"], "x",
                                           [js["name"][0]] * n]))
    if draw(st.integers(0, 5)) == 0:
        js["velocity"] = draw(hostile_vector(n))
    goal = msg["goal_constraints"][0]["joint_constraints"]
    for c in goal:
        if draw(st.integers(0, 12)) == 0:
            c["position"] = draw(HOSTILE)
        if draw(st.integers(0, 12)) == 0:
            c["joint_name"] = draw(st.sampled_from(["panda_finger_joint1", "nope", 7, ""]))
    if draw(st.integers(0, 8)) == 0:
        msg["goal_constraints"] = draw(st.sampled_from([[], "x", [{}], None]))
    if draw(st.integers(0, 8)) == 0:
        msg["start_state"]["multi_dof_joint_state"]["transforms"] = [
            {"rotation": draw(hostile_vector(4)), "translation": draw(hostile_vector(3))}]
    if draw(st.integers(0, 8)) == 0:
        msg["allowed_planning_time"] = draw(HOSTILE)
    return msg


@fuzz(60)
@given(text=yaml_texts(request_messages()))
def test_fuzz_moveit_request(text, tmp_path_factory):
    path = tmp_path_factory.mktemp("request") / "request.yaml"
    path.write_text(text)
    note(text[:2000])
    robot = panda()
    read, err = _timed(sa.read_moveit_request, path, robot)
    if err is None:
        t = read.task
        _finite(t.start_position, t.end_position, list(read.fixed.values()))
        assert t.dof == robot.dof
    else:
        assert isinstance(err, InputError), repr(err)


# ---------------------------------------------------------------------- spec pose / line / via
UR5_START = {"frame": "tool0", "position": [-0.364074, 0.109216, 0.301841],
             "rpy": [0.057611, -0.000795, -1.570842]}
UR5_END = {"frame": "tool0", "position": [-0.112496, 0.110715, -0.153735],
           "rpy": [1.140796, -0.000332, 0.02848]}
UR5_POSTURE = [0.8, -1.2, 0.0, -1.57, -1.57, 0.0]


def toml_value(v) -> str:
    """A Python value as TOML (inline tables; TOML's own nan and inf)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
            else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(e)}" for k, e in v.items()) + " }"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(toml_value(e) for e in v) + "]"
    return '"None"'  # TOML has no null: a string where a number belongs


def poses(base: dict):
    frames = st.sampled_from(["tool0", "tool0", "base_link", "nope", "", 5])
    return st.one_of(
        st.just(base), st.just(base),
        st.fixed_dictionaries({"frame": maybe(frames, base["frame"]),
                               "position": maybe(hostile_vector(3, 1.5), base["position"]),
                               "rpy": maybe(hostile_vector(3, 4.0), base["rpy"])}),
        st.fixed_dictionaries({"frame": st.just("tool0"),
                               "position": maybe(hostile_vector(3, 1.5), base["position"]),
                               "quaternion": hostile_vector(4)}),
        st.builds(lambda extra: base | extra, st.sampled_from([{"nope": 1}, {"quaternion": [
            0.0, 0.0, 0.0, 1.0]}, {"position": BIG}])),
        HOSTILE)


def lines(direction):
    return st.one_of(
        st.fixed_dictionaries({"direction": maybe(hostile_vector(3), direction),
                               "distance": maybe(st.one_of(HOSTILE, st.sampled_from(
                                   [3.0, 2.0, 0.9, 1e9])), 0.05)}),
        st.builds(lambda extra: {"direction": direction, "distance": 0.05} | extra,
                  st.sampled_from([{"tolerance": 0.0}, {"angle_tolerance": math.nan},
                                   {"tolerance": BIG}, {"speed": 1}])),
        HOSTILE)


vias = st.lists(st.one_of(
    st.fixed_dictionaries({"position": maybe(hostile_vector(6, 3.0), UR5_POSTURE)}),
    st.fixed_dictionaries({"position": st.just(UR5_POSTURE), "pose": poses(UR5_END)}),
    st.fixed_dictionaries({"pose": poses(UR5_START)}), HOSTILE), max_size=2)


@st.composite
def pose_tables(draw):
    table = {"start_pose": draw(poses(UR5_START)), "end_pose": draw(poses(UR5_END))}
    if draw(st.booleans()):
        table["retreat"] = draw(lines([0.0, 0.0, 1.0]))
    if draw(st.booleans()):
        table["approach"] = draw(lines([0.0, 0.0, -1.0]))
    if draw(st.integers(0, 2)) == 0:
        table["via"] = draw(vias)
    return table


SPEC_HEAD = """[robot]
urdf = "example:ur5"
[robot.payload]
mass = 8.0
frame = "tool0"
[limits]
torque = [150.0, 60.0, 45.0, 15.0, 15.0, 15.0]
"""


@fuzz(40)
@given(table=pose_tables())
def test_fuzz_spec_poses_lines_and_vias(table, tmp_path_factory):
    lines_ = [f"{k} = {toml_value(v)}" for k, v in table.items() if k != "via"]
    vias_ = table.get("via", [])
    text = SPEC_HEAD + "[task]\n" + "\n".join(lines_) + "\n"
    if isinstance(vias_, list) and all(isinstance(v, dict) for v in vias_):
        for v in vias_:
            text += "[[task.via]]\n" + "".join(f"{k} = {toml_value(e)}\n" for k, e in v.items())
    else:
        text += f"via = {toml_value(vias_)}\n"
    path = tmp_path_factory.mktemp("spec") / "spec.toml"
    path.write_text(text)
    note(text)
    spec, err = _timed(sa.load_spec, path, limit=2 * SECOND)
    if err is None:
        t = spec.task
        _finite(t.start_position, t.end_position, *(v.position for v in t.via))
        for pose in (t.start_pose, t.end_pose, *(v.pose for v in t.via)):
            if pose is not None:
                _finite(pose.position, pose.rotation)
        for line in (t.retreat, t.approach):
            if line is not None:
                _finite(line.direction, line.distance, line.tolerance)


# ---------------------------------------------------------------------- saved results
T1 = json.loads((DATA / "t1_result.json").read_text())


def _leaves(v, path=()):
    """Paths to every value of a document (lists sampled: the first and last items)."""
    yield path
    if isinstance(v, dict):
        for k, e in v.items():
            yield from _leaves(e, (*path, k))
    elif isinstance(v, list) and v:
        for k in sorted({0, len(v) - 1}):
            yield from _leaves(v[k], (*path, k))


def _walk(doc, path):
    for k in path:
        doc = doc[k]
    return doc


@st.composite
def result_documents(draw):
    """t1_result.json with one to three parts changed: a hostile value, a part dropped, a
    list one item shorter or longer, a number scaled."""
    doc = copy.deepcopy(T1)
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _leaves(doc) if p and p[0] != "start_outcomes"]
        path = draw(st.sampled_from(paths))
        parent, key = _walk(doc, path[:-1]), path[-1]
        how = draw(st.integers(0, 3))
        if how == 0:
            parent[key] = draw(HOSTILE)
        elif how == 1:
            del parent[key]
        elif how == 2 and isinstance(parent[key], list) and parent[key]:
            v = parent[key]
            parent[key] = v[:-1] if draw(st.booleans()) else v + v[-1:]
        elif how == 3 and isinstance(parent[key], float):
            parent[key] *= draw(st.sampled_from([1e300, -1.0, 0.0, 1 + 1e-6]))
    return doc


@fuzz(60)
@given(doc=result_documents())
def test_fuzz_saved_result(doc, tmp_path_factory):
    from strongarm.files.plans import plan_of

    path = tmp_path_factory.mktemp("result") / "result.json"
    path.write_text(json.dumps(doc))  # NaN, Infinity: JSON's extension, a hand edit

    def load():
        res = sa.load_result(str(path))
        return res, plan_of(res)

    out, err = _timed(load)
    if err is None:
        res, plan = out
        _finite(res.t, res.q, res.qd, res.qdd, res.tau, res.duration, plan.trajectory.knots,
                plan.trajectory.duration, plan.task.start_position, plan.task.end_position)
        assert plan.robot.dof == plan.trajectory.dof == plan.task.dof
        assert res.q.size == 0 or res.q.shape[1] == plan.robot.dof  # samples are optional
        q, qd, qdd = plan.trajectory.states(np.linspace(0, plan.trajectory.duration, 5))
        _finite(plan.robot.inverse_dynamics(q, qd, qdd))
    else:
        assert isinstance(err, InputError), repr(err)
        assert "result file" in str(err) or "result:" in str(err), str(err)


@pytest.mark.parametrize("text", ["", "{", "[]", "1" * 5000, "[" * 100_000, '{"t": NaN}',
                                  '{"duration": ' + "9" * 401 + "}"])
def test_a_result_file_that_is_no_json_object_is_refused(text, tmp_path):
    path = tmp_path / "r.json"
    path.write_text(text)
    _, err = _timed(sa.load_result, str(path))
    assert isinstance(err, InputError), repr(err)


# ---------------------------------------------------------------------- the same through the CLI
class _Reached(BaseException):
    """Raised by the stubbed planner: the input was valid (not caught by ``main``)."""


def _main(argv, capsys) -> tuple[int | None, str]:
    """Exit code of ``main(argv)`` (None: it reached the planner) and stderr; never 3."""
    from unittest import mock

    from strongarm.cli import main

    def stub(*args, **kwargs):
        raise _Reached

    with mock.patch("strongarm.planning.planner.solve", stub), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            code = main([str(a) for a in argv])
        except _Reached:
            code = None
    err = capsys.readouterr().err
    assert code in (None, 0, 1, 2), f"exit {code}: {err}"
    assert "Traceback" not in err and "internal error" not in err, err
    if code == 2:
        assert len(err.strip().splitlines()) == 1, err
    return code, err


@fuzz(20)
@given(text=yaml_texts(scene_messages()))
def test_fuzz_cli_moveit_scene(text, tmp_path_factory, capsys):
    folder = tmp_path_factory.mktemp("cli")
    (folder / "scene.yaml").write_text(text)
    spec = folder / "panda.toml"
    spec.write_text('[robot]\nurdf = "example:panda"\njoints = ['
                    + ", ".join(f'"panda_joint{k}"' for k in range(1, 8)) + "]\n[task]\n"
                    "start_position = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]\n"
                    "end_position = [0.5, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]\n")
    before = sorted(p.name for p in folder.iterdir())
    code, _ = _main(["solve", spec, "--moveit-scene", folder / "scene.yaml", "--out",
                     folder / "r.json"], capsys)
    assert code in (None, 2)
    assert sorted(p.name for p in folder.iterdir()) == before


@fuzz(30)
@given(doc=result_documents(), command=st.sampled_from(["export", "view", "track"]))
def test_fuzz_cli_saved_result(doc, command, tmp_path_factory, capsys):
    folder = tmp_path_factory.mktemp("cli")
    src = folder / "in.json"
    src.write_text(json.dumps(doc))
    argv = {"export": ["export", src, "--rate", "500", "--out", folder / "o.csv"],
            "view": ["view", src, "--out", folder / "o.html", "--no-clearance"],
            "track": ["track", src, "--out", folder / "o.json"]}[command]
    code, _ = _main(argv, capsys)
    assert code in (0, 1, 2)
    if code == 2:
        assert sorted(p.name for p in folder.iterdir()) == ["in.json"]
