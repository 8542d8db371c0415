"""The Python front door: ``import strongarm as sa`` reaches what a user needs."""

from __future__ import annotations

import inspect
import json
import re
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import strongarm as sa


def test_the_readme_snippet_runs(tmp_path):
    robot = sa.PlanarRR()
    task = sa.Task(start_position=[-2.09, 0.0], end_position=[1.01, 0.26])
    limits = sa.Limits.percent_of_static(robot, [50, 75])
    result = sa.solve(sa.Request(robot, task, limits, n_splines=6), starts=20, seed=0, jobs=1,
                      transcription=False)
    assert result.success
    k = result.SAMPLES
    assert result.t.shape == (k,) and result.q.shape == (k, 2)
    for a in (result.qd, result.qdd, result.tau):
        assert a.shape == (k, 2)
    assert result.t[-1] == pytest.approx(result.duration) and result.fun == result.duration
    # the torques are the robot's inverse dynamics of the samples (not read back)
    np.testing.assert_allclose(result.tau, robot(result.q, result.qd, result.qdd), atol=1e-12)
    fig = sa.plot(result)
    assert len(fig.axes) == 4
    path = tmp_path / "t1.json"
    result.save(str(path))
    again = sa.load_result(str(path))
    assert again.success and again.duration == pytest.approx(result.duration)
    np.testing.assert_allclose(again.q, result.q)
    np.testing.assert_allclose(again.trajectory.evaluate([0.3], 0),
                               result.trajectory.evaluate([0.3], 0), atol=1e-12)
    assert len(sa.plot(again).axes) == 4
    # the result verifies the same through the public check
    assert sa.verify(sa.Request(robot, task, limits), trajectory=result).passed
    assert sa.verify(sa.Request(robot, task, limits), trajectory=again.trajectory).passed
    assert "verified" in repr(result) and len(repr(result)) < 200


def test_plot_draws_on_given_axes():
    from matplotlib.figure import Figure

    robot = sa.PlanarRR()
    task = sa.paper_task("T2")
    res = sa.solve(sa.Request(robot, task, sa.Limits.percent_of_static(robot, [100, 150]),
                              n_splines=4), starts=3, jobs=1, init="random")
    assert res.success
    fig = Figure()
    ax = fig.subplots()
    assert sa.plot(res, ax=ax) is fig and len(ax.lines) >= 2
    with pytest.raises(ValueError, match="ax: give one Axes"):
        sa.plot(res, ax=[ax, ax])


def test_import_is_lazy_and_fast():
    code = textwrap.dedent("""
        import sys, strongarm as sa
        heavy = [m for m in ("casadi", "matplotlib", "pinocchio") if m in sys.modules]
        print(",".join(heavy))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == ""


def test_every_public_name_is_reachable():
    for name in sa.__all__:
        assert getattr(sa, name) is not None, name
    assert set(sa.__all__) <= set(dir(sa))
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        sa.nonexistent  # noqa: B018


def test_percent_given_as_fractions_warns():
    robot = sa.PlanarRR()
    with pytest.warns(UserWarning, match="all <= 1.5: these are percent"):
        sa.Limits.percent_of_static(robot, [0.5, 0.75])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sa.Limits.percent_of_static(robot, [50, 75])


def test_urdf_limits_by_default():
    robot = sa.example_robot("ur5")
    lim = sa.Limits.from_urdf(robot)
    # ur5_robot.urdf (example-robot-data): effort 150, 150, 150, 28, 28, 28 N*m;
    # velocity 3.15 rad/s (joints 1-3) and 3.2 rad/s (wrist)
    np.testing.assert_allclose(lim.torque_upper, [150, 150, 150, 28, 28, 28])
    np.testing.assert_allclose(lim.max_velocity, [3.15, 3.15, 3.15, 3.2, 3.2, 3.2])
    assert lim.sources["torque"].startswith("URDF effort")
    assert lim.sources["velocity"] == "URDF velocity"
    assert np.all(np.isfinite(lim.position_lower))
    half = sa.Limits.from_urdf(robot, torque_scale=0.5, velocity=False)
    np.testing.assert_allclose(half.torque_upper, [75, 75, 75, 14, 14, 14])
    assert not half.has_velocity
    assert robot.default_limits().to_dict() == lim.to_dict()
    with pytest.raises(ValueError, match="needs a robot read from a URDF"):
        sa.Limits.from_urdf(sa.PlanarRR())
    with pytest.raises(ValueError, match="limits are needed"):
        sa.Request(sa.PlanarRR(), sa.paper_task("T1"))


def test_urdf_without_effort_limits_is_reported(tmp_path):
    src = (sa.example_robot("ur5").urdf_path)
    text = open(src).read()
    text = re.sub(r'effort="[0-9.]+"', 'effort="0"', text, count=1)
    urdf = tmp_path / "no_effort.urdf"
    urdf.write_text(text)
    robot = sa.URDFRobot(str(urdf))
    with pytest.raises(ValueError, match=r"no effort limit \(absent or 0\) for joint"):
        sa.Limits.from_urdf(robot)


# ---------------------------------------------------------------- numpydoc
_SECTION = re.compile(r"^\s*Parameters\s*\n\s*-{3,}\s*$", re.M)


def _documented(doc: str) -> set[str]:
    """Parameter names of a numpydoc 'Parameters' section."""
    m = _SECTION.search(doc)
    if not m:
        return set()
    names = set()
    for line in doc[m.end():].splitlines():
        if re.match(r"^\s*[A-Z][a-z]+\s*$", line) and names:
            break  # next section title
        if re.match(r"^\s*-{3,}\s*$", line):
            break
        hit = re.match(r"^\s{0,8}(\*{0,2}[A-Za-z_][\w, *]*?)\s*(:|$)", line)
        if hit and not line.startswith(" " * 9):
            for n in hit.group(1).split(","):
                names.add(n.strip().lstrip("*"))
    return names


def _callables():
    for name in sa.__all__:
        obj = getattr(sa, name)
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj):
            yield name, obj
            for attr, member in vars(obj).items():
                if inspect.isfunction(member) and not attr.startswith("_"):
                    yield f"{name}.{attr}", member
                elif isinstance(member, classmethod) and not attr.startswith("_"):
                    yield f"{name}.{attr}", member.__func__


@pytest.mark.parametrize("name,obj", list(_callables()), ids=lambda v: v if
                         isinstance(v, str) else "")
def test_public_names_have_numpydoc_docstrings(name, obj):
    doc = inspect.getdoc(obj)
    assert doc and len(doc.strip()) > 20, f"{name} has no docstring"
    if inspect.isclass(obj):
        return
    params = [p for p in inspect.signature(obj).parameters.values()
              if p.name not in ("self", "cls")]
    if not params:
        return
    documented = _documented(doc)
    missing = [p.name for p in params if p.name not in documented
               and not (p.kind == p.VAR_KEYWORD and "kwargs" in documented)
               and not (p.kind == p.VAR_KEYWORD and f"**{p.name}" in doc)]
    assert not missing, f"{name}: parameters not in its numpydoc 'Parameters' section: " \
                        f"{missing}"


def test_one_progress_convention():
    # False/None silent, True prints on stderr, a callable receives the messages
    from strongarm.progress import reporter, shows_bar

    got = []
    reporter(got.append)("hello")
    assert got == ["hello"]
    reporter(False)("silent")
    reporter(None)("silent")
    assert shows_bar(True) and not shows_bar(got.append) and not shows_bar(False)


def test_ur5_spec_without_limits_plans_within_the_urdf_limits(tmp_path, capsys):
    # issue "one front door": a spec with a payload and a task but no [limits] plans a
    # move within the URDF's effort, velocity and position limits, and says so
    import json

    from strongarm.cli import main

    spec = tmp_path / "ur5.toml"
    spec.write_text('[robot]\nurdf = "example:ur5"\n[robot.payload]\nmass = 2.0\n'
                    'frame = "tool0"\n[task]\nstart_position = [0, -1.57, 1.57, -1.57, -1.57, 0]'
                    '\nend_position = [0.3, -1.4, 1.4, -1.57, -1.57, 0]\n[solve]\nsplines = 3\n'
                    'points = 30\nstarts = 2\ninit = "random"\n')
    out = tmp_path / "r.json"
    assert main(["solve", str(spec), "--jobs", "1", "--no-progress", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "torque from URDF effort" in printed and "velocity from URDF velocity" in printed
    d = json.loads(out.read_text())
    lim = sa.example_robot("ur5").default_limits()
    qd, tau, q = (np.array(d[k]) for k in ("qd", "tau", "q"))
    assert np.all(np.abs(qd) <= lim.max_velocity * (1 + 1e-6))
    assert np.all(np.abs(tau) <= lim.torque_upper * (1 + 1e-6))
    assert np.all((q >= lim.position_lower - 1e-9) & (q <= lim.position_upper + 1e-9))
    assert d["limits"]["sources"]["position"] == "URDF lower/upper"


# Every question takes the request as its only positional parameter; every option is
# keyword-only, with the command line's default, defined once in strongarm.defaults (issue
# 39 item 1), under the option's own name in capitals or the name below.
QUESTIONS = ("solve", "max_payload", "max_payload_interval", "payload_curve",
             "solve_time_optimal", "solve_effort_bound", "verify", "plan_path", "time_path")
PAYLOAD = {"starts": "PAYLOAD_STARTS", "method": "PAYLOAD_METHOD"}
DEFAULT_NAMES = {
    "max_payload": PAYLOAD, "max_payload_interval": PAYLOAD, "payload_curve": PAYLOAD,
    "solve_time_optimal": {"n_intervals": "INTERVALS", "guesses": "TIME_OPTIMAL_GUESSES"},
    "solve_effort_bound": {"n_intervals": "INTERVALS", "guesses": "BOUND_GUESSES",
                           "search_step": "BOUND_SEARCH_STEP"},
    "plan_path": {"time_limit": "PATH_TIME_LIMIT", "resolution": "PATH_RESOLUTION",
                  "padding": "PATH_PADDING", "planner": "PATH_PLANNER"},
}
# what the command line does not set: the direct transcription's solver settings
SOLVER_KNOBS = {"solve_time_optimal": {"rel_tol", "max_intervals", "switch_tol",
                                       "bangbang_steps"},
                "solve_effort_bound": {"rel_tol", "max_intervals"}}
# what each question shares with its command (strongarm solve, payload, bangbang)
COMMAND_OPTIONS = {
    "solve": {"starts": None, "seed": 0, "jobs": None, "init": "seeded", "improve": "auto",
              "time_limit": None},
    "max_payload": {"starts": 16, "seed": 0, "jobs": None, "resolution": 0.01,
                    "max_mass": 100.0, "method": None, "init": "seeded"},
    "max_payload_interval": {"starts": 16, "seed": 0, "jobs": None, "resolution": 0.01},
    "payload_curve": {"starts": 16, "seed": 0, "jobs": None, "max_mass": 100.0},
    "solve_time_optimal": {"n_intervals": 100, "guesses": 64, "seed": 0, "jobs": None},
    "solve_effort_bound": {"n_intervals": 100, "guesses": 32, "seed": 0, "jobs": None},
}


@pytest.mark.parametrize("name", QUESTIONS)
def test_questions_take_the_request_then_keyword_only_options(name):
    import inspect

    from strongarm import defaults

    params = list(inspect.signature(getattr(sa, name)).parameters.values())
    kind = inspect.Parameter
    assert [(p.name, p.kind) for p in params[:1]] == [("request", kind.POSITIONAL_OR_KEYWORD)]
    assert all(p.kind == kind.KEYWORD_ONLY for p in params[1:]), params
    names = DEFAULT_NAMES.get(name, {})
    for p in params[1:]:
        d = p.default
        if d is p.empty or d is None or d == () or isinstance(d, bool) or \
                p.name in SOLVER_KNOBS.get(name, ()):
            continue  # required (the trajectory, the path ...), a rule, none, a switch, a knob
        const = names.get(p.name, p.name.upper())
        assert hasattr(defaults, const), f"{name}({p.name}={d!r}): not in defaults.py"
        assert d == getattr(defaults, const), (name, p.name)
    for option, value in COMMAND_OPTIONS.get(name, {}).items():  # the command line's
        p = inspect.signature(getattr(sa, name)).parameters[option]
        assert p.default == value, (name, option)
        if value is not None:  # None: a rule (strongarm solve's starts, say)
            assert getattr(defaults, names.get(option, option.upper())) == value
    with pytest.raises(TypeError, match="positional argument"):
        getattr(sa, name)(None, None)


def test_a_request_round_trips_through_json_with_its_key():
    robot = sa.PlanarRR(link2_length=0.3)
    limits = sa.Limits.percent_of_static(robot, [50, 75], max_velocity=[8.0, 9.0])
    scene = sa.Scene(margin=0.005, boxes=[sa.Box((0.2, 0.1), (0.05, 0.02), name="post")],
                     spheres=[sa.Sphere((0.0, 0.3), 0.02)], allow=[("link1", "post")])
    req = sa.Request(robot, sa.paper_task("T2"), limits, scene=scene, payload=(0.05, 0.1),
                     objective="effort", n_splines=[4, 5], n_points=60, inputs={"spec": "x"})
    again = sa.Request.from_json(req.to_json())
    assert again.key == req.key and len(req.key) == 64 and again == req
    assert again.to_dict() == req.to_dict()
    from strongarm import defaults

    assert again.horizon == 5.0 == defaults.EFFORT_HORIZON  # the effort horizon rule
    assert again.payload_range == (0.05, 0.1) and again.n_splines == (4, 5)
    assert again.robot.payload.mass == pytest.approx(0.075)  # it carries the midpoint
    assert again.scene == scene and again.task.name == "T2"
    # what states the problem changes the key; where it was read from does not
    assert req.replace(max_duration=4.0).key != req.key
    assert req.replace(payload=0.1).key != req.key
    assert req.replace(inputs=None).key == req.key
    # the same request built twice has the same key (a canonical form, not the object)
    twice = sa.Request(sa.PlanarRR(link2_length=0.3), sa.paper_task("T2"), limits,
                       scene=scene, payload=(0.05, 0.1), objective="effort",
                       n_splines=(4, 5), n_points=60)
    assert twice.key == req.key


def test_a_urdf_request_writes_its_arm_by_example_name():
    ur5 = sa.example_robot("ur5", payload=sa.Payload(2.0, frame="tool0", inertia=0.01))
    task = sa.Task([0, -1.57, 1.57, -1.57, -1.57, 0], [0.3, -1.4, 1.4, -1.57, -1.57, 0])
    req = sa.Request(ur5, task, scene=sa.Scene(floor=-0.3), max_duration=8.0)
    d = json.loads(req.to_json())
    assert d["robot"]["urdf"] == "example:ur5" and d["robot"]["payload"]["mass"] == 2.0
    assert d["limits"]["sources"]["torque"].startswith("URDF effort")  # the robot's own
    again = sa.Request.from_json(req.to_json())
    assert again.key == req.key and again.horizon == 8.0
    assert again.robot.dof == 6 and again.robot.payload_frame == "tool0"


@pytest.mark.parametrize("change, match", [
    ({"objective": "payload"}, "objective must be one of"),
    ({"n_splines": 1}, "n_splines must be an integer >= 2"),
    ({"n_splines": [4, 4, 4]}, "n_splines needs 1 or 2 values"),
    ({"n_points": 1}, "n_points must be an integer >= 2"),
    ({"max_duration": 0.01}, "max_duration must be a finite time > 0.02 s"),
    ({"max_duration": float("inf")}, "max_duration must be a finite number"),
    ({"payload": -1.0}, "payload must be >= 0 kg"),
    ({"payload": (2.0, 1.0)}, "payload interval must satisfy 0 <= lower <= upper"),
    ({"time_weight": -1.0}, "time_weight must be finite and >= 0"),
    ({"objective": "weighted", "time_weight": 0.0, "energy_weight": 0.0},
     "weighted objective needs time_weight or energy_weight > 0"),
    ({"scene": "floor"}, "scene must be a strongarm.Scene"),
])
def test_a_request_names_what_is_wrong(change, match):
    robot = sa.PlanarRR()
    base = {"robot": robot, "task": sa.paper_task("T1"),
            "limits": sa.Limits.percent_of_static(robot, [50, 75])}
    with pytest.raises(sa.InputError, match=match):
        sa.Request(**base | change)
    with pytest.raises(sa.InputError, match="format must be 'strongarm.request/1'"):
        sa.Request.from_json('{"format": "strongarm.result/1"}')
    d = sa.Request(**base).to_dict()
    with pytest.raises(sa.InputError, match="a field is missing: 'link2_length'"):
        sa.Request.from_dict(d | {"robot": {"kind": "planar_rr", "payload_mass": 0.0}})
    with pytest.raises(sa.InputError, match="unknown field.*'splines'"):
        sa.Request.from_dict(d | {"splines": 6})
    with pytest.raises(sa.InputError, match="not valid JSON"):
        sa.Request.from_json("{")
