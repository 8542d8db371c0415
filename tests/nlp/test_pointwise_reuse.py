"""PointwiseNLP's reuse of compiled point functions by their exact key (compiled.compile_keyed):
problems that differ in anything the functions hold never share them, problems that differ
in the task only do, and a shared or found library never changes a value."""

import subprocess
import sys
from collections import OrderedDict
from pathlib import Path

import numpy as np
import pytest

from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.scene import Scene, Sphere
from strongarm.model.task import get_task
from strongarm.nlp import compiled, pointwise
from strongarm.nlp.options import ProblemOptions
from strongarm.nlp.pointwise import PointwiseNLP
from strongarm.nlp.problem import TrajectoryProblem

# a planar arm's clearance rows are CasADi expressions (stage Q_ONLY): in the functions
SCENE = Scene(spheres=[Sphere((1.2, 1.5), 0.2)])
BASE = {"mass": 0.5, "percent": (50.0, 75.0), "n": 6, "options": {"scene": SCENE},
        "task": "T1"}
# one ingredient of the compiled functions changed at a time
CHANGES = {"payload mass": {"mass": 0.6}, "limit value": {"percent": (50.0, 76.0)},
           "spline count": {"n": 7}, "n_points": {"options": {"n_points": 31}},
           "objective": {"options": {"objective": "effort"}},
           "refine_slots": {"options": {"refine_slots": 10}},
           "obstacle": {"options": {"scene": Scene(spheres=[Sphere((1.2, 1.501), 0.2)])}}}


def _problem(**change):
    spec = {**BASE, **change}
    spec["options"] = {**BASE["options"], **change.get("options", {})}
    robot = PlanarRR(payload_mass=spec["mass"])
    limits = Limits.percent_of_static(robot, list(spec["percent"]))
    return TrajectoryProblem(robot, get_task(spec["task"]), limits, spec["n"],
                             ProblemOptions(**spec["options"]))


@pytest.fixture
def fresh(monkeypatch, tmp_path):
    """An empty memo and cache: as a new process on a new machine would start."""
    monkeypatch.setattr(compiled, "_MEMO", OrderedDict())
    monkeypatch.setenv("STRONGARM_CACHE", str(tmp_path))
    return tmp_path


def _point(pb, seed):
    rng = np.random.default_rng(seed)
    x = np.r_[rng.uniform(-2, 2, pb.t_index), rng.uniform(0.5, 2.0, pb.n_x - pb.t_index)]
    return x, pb.parameters(rng.uniform(0, 1, 3), rng.uniform(0.8, 2.0), 0.97), rng


def _outputs(pw, pb, seed):
    """Everything PointwiseNLP evaluates, at a random x, p and multipliers."""
    x, p, rng = _point(pb, seed)
    out = [np.asarray(v) for v in pw.values(x, p)[1:]]
    if pw.objective_index is not None:
        out += [np.asarray(v) for v in pw.first(x, p)]
        out.append(pw.hessian(x, p, rng.normal(size=pw.m)))
    out.append(pw.values_at(x, pb.grid(50)[1], 1.3, 0.95))
    return out


def _compile_modes():
    return [True, False] if compiled.compiler() is not None else [False]


@pytest.mark.parametrize("compile_", _compile_modes(), ids=lambda c: "compiled" if c else "vm")
@pytest.mark.parametrize("ingredient", sorted(CHANGES))
def test_problems_differing_in_one_ingredient_do_not_share(fresh, ingredient, compile_):
    # Reference: the same problem's functions built afresh (reuse=False): equal values.
    first = PointwiseNLP(_problem(), compile=compile_)
    pb = _problem(**CHANGES[ingredient])
    pw = PointwiseNLP(pb, compile=compile_)
    assert pw.compiled == first.compiled == compile_
    assert pb.n_plain_rows < pb.n_symbolic_rows  # clearance rows: q, d(q) in the key
    assert pw.key is not None and pw.key != first.key
    assert all(pw.functions[n] is not first.functions[n] for n in pw.functions)
    ref = PointwiseNLP(pb, compile=compile_, reuse=False)
    for mine, theirs in zip(_outputs(pw, pb, 3), _outputs(ref, pb, 3), strict=True):
        np.testing.assert_array_equal(mine, theirs)
    # the ingredient is in the point function itself: the first problem's functions give
    # other values here (the others change the variables or the point counts: shapes)
    if ingredient in ("payload mass", "limit value", "obstacle"):
        x, rows = _point(pb, 4)[0], pb.grid(40)[1]
        assert not np.allclose(first.values_at(x, rows), pw.values_at(x, rows))


@pytest.mark.parametrize("compile_", _compile_modes(), ids=lambda c: "compiled" if c else "vm")
@pytest.mark.parametrize("task", ["T2", "T3"])
def test_problems_differing_in_the_task_only_share_with_equal_values(fresh, task, compile_):
    # Reference: the second problem built without reuse, with the same and with the VM
    # (CasADi's own evaluation, to 1e-12 as in test_pointwise.py).
    first = PointwiseNLP(_problem(), compile=compile_)
    pb = _problem(task=task)
    pw = PointwiseNLP(pb, compile=compile_)
    assert pw.key == first.key and pw.compiled == compile_
    assert all(pw.functions[n] is first.functions[n] for n in pw.functions)
    fresh_same = PointwiseNLP(pb, compile=compile_, reuse=False)
    vm = PointwiseNLP(pb, compile=False, reuse=False)
    assert fresh_same.key is None and not vm.compiled
    for seed in (5, 6):
        mine = _outputs(pw, pb, seed)
        for theirs in _outputs(fresh_same, pb, seed):
            np.testing.assert_array_equal(mine.pop(0), theirs)
        for a, b in zip(_outputs(pw, pb, seed), _outputs(vm, pb, seed), strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * (1 + np.abs(b).max()))


def test_library_recorded_by_key_is_loaded_without_building(fresh, monkeypatch):
    if compiled.compiler() is None:
        pytest.skip("no C compiler")
    PointwiseNLP(_problem())  # compiles, records the key beside the library
    assert len(list((fresh / "kernels").glob("*.key"))) == 1
    monkeypatch.setattr(compiled, "_MEMO", OrderedDict())  # a new process
    built = []
    monkeypatch.setattr(compiled, "compile_functions", lambda *a: built.append(a))
    pb = _problem(task="T2")
    pw = PointwiseNLP(pb)
    assert pw.compiled and not built  # neither derivatives nor C source
    ref = PointwiseNLP(pb, compile=False, reuse=False)
    for a, b in zip(_outputs(pw, pb, 8), _outputs(ref, pb, 8), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * (1 + np.abs(b).max()))


def test_record_naming_another_library_is_refused(fresh, monkeypatch):
    # A record that names the library of other functions (same shapes, another payload):
    # the check against the VM refuses it, the functions are built again, values right.
    if compiled.compiler() is None:
        pytest.skip("no C compiler")
    PointwiseNLP(_problem())
    before = {p.name: p.read_text() for p in (fresh / "kernels").glob("*.key")}
    heavier = _problem(mass=0.6)
    PointwiseNLP(heavier)
    (record,) = [p for p in (fresh / "kernels").glob("*.key") if p.name not in before]
    (other,) = before.values()
    record.write_text(other)  # the 0.5 kg library, recorded for the 0.6 kg key
    monkeypatch.setattr(compiled, "_MEMO", OrderedDict())
    with pytest.warns(RuntimeWarning, match="does not load or does not match them"):
        pw = PointwiseNLP(_problem(mass=0.6, task="T2"))
    assert pw.compiled
    pb = _problem(mass=0.6, task="T2")
    ref = PointwiseNLP(pb, compile=False, reuse=False)
    for a, b in zip(_outputs(pw, pb, 9), _outputs(ref, pb, 9), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * (1 + np.abs(b).max()))
    assert record.read_text() != other  # recorded again, right


@pytest.mark.parametrize("content", ["", "not_a_library.so\nv_points\n",
                                     "strongarm_points_0123456789abcdef01234567.so\nvj\n"])
def test_damaged_or_dangling_record_is_ignored(fresh, monkeypatch, content):
    if compiled.compiler() is None:
        pytest.skip("no C compiler")
    PointwiseNLP(_problem())
    (record,) = (fresh / "kernels").glob("*.key")
    record.write_text(content)
    monkeypatch.setattr(compiled, "_MEMO", OrderedDict())
    pw = PointwiseNLP(_problem(task="T2"))
    assert pw.compiled
    assert record.read_text().startswith("strongarm_points_")
    assert "vj_points" in record.read_text()


def test_no_key_without_the_code_digest(fresh, monkeypatch):
    # the key covers this code; when it cannot be read, nothing is reused
    monkeypatch.setattr(pointwise, "_CODE", None)
    first = PointwiseNLP(_problem(), compile=False)
    second = PointwiseNLP(_problem(task="T2"), compile=False)
    assert first.key is None and second.key is None
    assert first.functions["v_points"] is not second.functions["v_points"]


def test_key_is_the_same_in_another_process():
    # what lets another process find the library: serialization is deterministic
    code = (f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
            "from test_pointwise_reuse import PointwiseNLP, _problem\n"
            "print(PointwiseNLP(_problem(), compile=False).key)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[-1] == PointwiseNLP(_problem(), compile=False).key


def test_kept_functions_that_do_not_match_are_refused(fresh):
    # The in-process memo, corrupted: the 0.6 kg key holds the 0.5 kg functions (same
    # shapes). The check against the VM at a point refuses them; values stay right.
    light, heavy = PointwiseNLP(_problem(), compile=False), PointwiseNLP(_problem(mass=0.6),
                                                                          compile=False)
    memo = {k[0]: k for k in compiled._MEMO}
    compiled._MEMO[memo[heavy.key]] = compiled._MEMO[memo[light.key]]
    pb = _problem(mass=0.6, task="T2")
    with pytest.warns(RuntimeWarning, match="kept for this key do not match this problem"):
        pw = PointwiseNLP(pb, compile=False)
    assert pw.functions["v_points"] is not light.functions["v_points"]
    ref = PointwiseNLP(pb, compile=False, reuse=False)
    for a, b in zip(_outputs(pw, pb, 10), _outputs(ref, pb, 10), strict=True):
        np.testing.assert_array_equal(a, b)
