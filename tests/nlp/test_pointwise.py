"""The point-by-point (compiled) NLP functions against CasADi's functions of the whole NLP."""


import casadi as ca
import numpy as np
import pytest
from affine_reference import casadi_affine
from locations import EXAMPLES

from strongarm.model.limits import Limits
from strongarm.model.robots import PlanarRR
from strongarm.model.task import Task, get_task
from strongarm.nlp import compiled
from strongarm.nlp.pointwise import PointwiseNLP
from strongarm.nlp.problem import TrajectoryProblem
from strongarm.nlp.sqp import CasadiFunctions

EXTRA = [{}, {"max_jerk": [300.0, 300.0], "max_velocity": [5.0, 5.0],
              "max_acceleration": [60.0, 80.0], "stall_torque": [2.0, 1.0],
              "no_load_speed": [20.0, 30.0]}]


def _problem(extra, accelerations=False, n=6):
    robot = PlanarRR()
    task = get_task("T1")
    if accelerations:  # adds the boundary-acceleration rows after the point rows
        task = Task(task.start_position, task.end_position, task.start_velocity,
                    task.end_velocity, start_acceleration=[0.0, 0.0],
                    end_acceleration=[1.0, -1.0])
    return TrajectoryProblem(robot, task, Limits.percent_of_static(robot, [50, 75], **extra),
                             n)


@pytest.mark.parametrize("compile_", [True, False], ids=["compiled", "vm"])
@pytest.mark.parametrize("extra,acc", [(EXTRA[0], False), (EXTRA[1], True)],
                         ids=["torque", "all-limits+acc"])
def test_functions_equal_casadi_nlp(extra, acc, compile_):
    # Reference: CasADi's own f, grad f, g and dg/dx of the problem's NLP dict.
    pb = _problem(extra, acc)
    pw = PointwiseNLP(pb, compile=compile_)
    ref = CasadiFunctions(pb.nlp())
    assert (pw.n, pw.m) == (ref.n, ref.m)
    assert pw.n_rest == (pb.lbg.size - pw.rest_from)
    rng = np.random.default_rng(7)
    for k in range(3):
        x = np.r_[rng.uniform(-2, 2, pb.n_x - 1), rng.uniform(0.5, 2.0)]
        # some slots in use (k of them), the others off
        p = pb.parameters(rng.uniform(0, 1, 3 * k), rng.uniform(0.8, 2.0), 0.97)
        for mine, theirs in zip(pw.first(x, p), ref.first(x, p), strict=True):
            theirs = np.asarray(theirs).reshape(np.shape(mine))
            tol = 1e-12 * (1 + np.abs(theirs).max())
            np.testing.assert_allclose(mine, theirs, rtol=1e-12, atol=tol)
        for mine, theirs in zip(pw.values(x, p), ref.values(x, p), strict=True):
            np.testing.assert_allclose(np.ravel(mine), np.ravel(theirs), rtol=1e-12,
                                       atol=1e-12)


@pytest.mark.parametrize("count", [1, 31, 32, 33, 600, 1100])
def test_values_at_any_number_of_points(count):
    # Reference: the problem's point function mapped by CasADi (no chunking, no padding).
    pb = _problem(EXTRA[1])
    pw = pb.pointwise()
    rng = np.random.default_rng(count)
    x = np.r_[rng.uniform(-2, 2, pb.n_x - 1), 1.1]
    s = rng.uniform(0, 1, count)
    rows = pb._point_rows(s).T
    ref = np.asarray(pb._c_point.map(count)(x, rows, 1.4, 1.0)).T
    np.testing.assert_allclose(pw.values_at(x, rows, 1.4), ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pb.constraint_values(x, s, 1.4), ref, rtol=1e-12, atol=1e-12)


def test_compilation_off_uses_the_vm(monkeypatch):
    monkeypatch.setenv("STRONGARM_COMPILE", "0")
    assert compiled.compiler() is None
    assert not PointwiseNLP(_problem({})).compiled


def test_broken_compiler_falls_back_with_a_warning(monkeypatch, tmp_path):
    monkeypatch.setenv("STRONGARM_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", "false")  # exits 1 without compiling anything
    if compiled.compiler() is None:
        pytest.skip("no 'false' program on this machine")
    with pytest.warns(RuntimeWarning, match="compiling strongarm_points failed"):
        pw = PointwiseNLP(_problem({}))
    assert not pw.compiled
    assert not list((tmp_path / "kernels").glob("*.so"))  # no partial library left behind
    x = np.r_[np.zeros(pw.n - 1), 1.0]
    assert np.all(np.isfinite(pw.first(x, _problem({}).parameters())[2]))


def test_compiled_library_is_cached_and_reused(monkeypatch, tmp_path):
    if compiled.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("STRONGARM_CACHE", str(tmp_path))
    assert PointwiseNLP(_problem({})).compiled
    libs = list((tmp_path / "kernels").glob("*.so"))
    assert len(libs) == 1
    inode = libs[0].stat().st_ino
    assert PointwiseNLP(_problem({})).compiled  # same problem: same source, same file
    assert [p.stat().st_ino for p in (tmp_path / "kernels").glob("*.so")] == [inode]
    PointwiseNLP(_problem({}, n=5))  # another problem: another library
    assert len(list((tmp_path / "kernels").glob("*.so"))) == 2


def test_duplicate_function_names_are_refused():
    x = ca.SX.sym("x")
    f = ca.Function("same", [x], [2 * x])
    with pytest.raises(ValueError, match="function names must be unique"):
        compiled.compile_functions([f, f])


def _hessian_reference(pb):
    nlp = pb.nlp()
    lam = ca.MX.sym("lam", nlp["g"].shape[0])
    return ca.Function("h", [nlp["x"], nlp["p"], lam],
                       [ca.hessian(nlp["f"] + ca.dot(lam, nlp["g"]), nlp["x"])[0]]).expand()


def test_three_joint_arm_without_slots_equals_casadi_nlp():
    # A 3-link planar arm, no refinement slots, torque and velocity limits, different n
    # per joint. Reference: CasADi's functions of the problem's NLP dict.
    from strongarm.model.robots.planar import PlanarArm, PlanarLink
    from strongarm.nlp.options import ProblemOptions

    robot = PlanarArm([PlanarLink(0.4, 1.0, 0.2, 0.02), PlanarLink(0.3, 0.8, 0.15, 0.01),
                       PlanarLink(0.2, 0.5, 0.1, 0.004)])
    task = Task([0.0, 0.1, -0.2], [1.0, -0.5, 0.3], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    limits = Limits.percent_of_static(robot, [60, 70, 80], max_velocity=[4.0, 5.0, 6.0])
    pb = TrajectoryProblem(robot, task, limits, [4, 5, 3], ProblemOptions(refine_slots=0))
    pw = PointwiseNLP(pb)
    assert pw.n_slots == 0 and pw.n_rest == 0
    ref, href = CasadiFunctions(pb.nlp()), _hessian_reference(pb)
    rng = np.random.default_rng(11)
    for _ in range(3):
        x = np.r_[rng.uniform(-2, 2, pb.n_x - 1), rng.uniform(0.5, 2.0)]
        p = pb.parameters((), rng.uniform(0.8, 2.0), 0.98)
        for mine, theirs in zip(pw.first(x, p), ref.first(x, p), strict=True):
            theirs = np.asarray(theirs).reshape(np.shape(mine))
            np.testing.assert_allclose(mine, theirs, rtol=1e-12,
                                       atol=1e-12 * (1 + np.abs(theirs).max()))
        mu = np.zeros(pw.m)
        idx = rng.choice(mu.size, 30, replace=False)  # more than one 16-point chunk
        mu[idx] = rng.normal(size=idx.size)
        h = np.asarray(href(x, p, mu))
        np.testing.assert_allclose(pw.hessian(x, p, mu), h, rtol=1e-12,
                                   atol=1e-12 * np.abs(h).max())


def test_energy_objective_is_refused_by_the_pointwise_functions():
    from strongarm.nlp.options import ProblemOptions

    robot = PlanarRR()
    pb = TrajectoryProblem(robot, get_task("T1"), Limits.percent_of_static(robot, [50, 75]),
                           6, ProblemOptions(objective="energy"))
    pw = pb.pointwise()
    x = np.r_[np.zeros(pb.n_x - 1), 1.0]
    with pytest.raises(NotImplementedError, match="time and effort objectives only, not 'energy'"):
        pw.first(x, pb.parameters())
    # the checks between points do not depend on the objective
    assert pw.values_at(x, pb.grid(2)[1]).shape[1] == len(pb.point_kinds)


def test_buffered_accepts_matrices_lists_and_dm():
    from strongarm.nlp.sqp import Buffered

    a = ca.SX.sym("a", 2, 3)
    b = ca.SX.sym("b")
    fn = Buffered(ca.Function("f", [a, b], [a * b, ca.sum1(a)]))
    m = np.arange(6.0).reshape(2, 3)
    expect = [m * 2.0, m.sum(axis=0, keepdims=True)]
    for arg in (m, m.tolist(), ca.DM(m), np.asfortranarray(m)):
        out = fn(arg, 2.0)
        for o, e in zip(out, expect, strict=True):
            np.testing.assert_array_equal(o, e)


def test_cache_keeps_the_most_recently_used_libraries(monkeypatch, tmp_path):
    if compiled.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("STRONGARM_CACHE", str(tmp_path))
    monkeypatch.setattr(compiled, "MAX_LIBRARIES", 2)
    x = ca.SX.sym("x")
    for k in range(4):  # four different sources: four libraries, the last two kept
        compiled.compile_functions([ca.Function("f", [x], [x * (k + 2)])], "t")
    left = list((tmp_path / "kernels").glob("*.so"))
    assert len(left) == 2
    fns, ok = compiled.compile_functions([ca.Function("f", [x], [x * 5])], "t")
    assert ok and float(fns["f"](2.0)) == 10.0  # the newest is still there: loaded as is


def test_sqp_gives_the_same_starts_compiled_or_not(monkeypatch):
    # End to end: the compiled point functions change speed only. Same guesses, same
    # outcomes (durations to 1e-9 s) with compilation off.
    from strongarm.nlp.solvers import NLPSolver, SolverOptions
    from strongarm.planning.multistart import initial_guess
    from strongarm.planning.start import optimise_start

    def outcomes():
        pb = _problem({})
        solver = NLPSolver(pb, SolverOptions(method="sqp"))
        return pb, [optimise_start(pb, solver, initial_guess(pb, 0, i), i) for i in range(4)]

    pb_c, fast = outcomes()
    assert pb_c.pointwise().compiled
    monkeypatch.setenv("STRONGARM_COMPILE", "0")
    pb_v, slow = outcomes()
    assert not pb_v.pointwise().compiled
    assert any(o.feasible for o in fast)
    for a, b in zip(fast, slow, strict=True):
        assert (a.feasible, a.iterations) == (b.feasible, b.iterations)
        assert a.duration == pytest.approx(b.duration, abs=1e-9)


def test_affine_positions_of_external_rows_match_casadi():
    """PointwiseNLP._affine reads q = A x + b off the spline rows (what the exact mesh rows
    use); it must equal CasADi's Jacobian of the problem's own q expression, also with
    boundary velocities and different spline counts per joint."""
    import strongarm as sa
    from strongarm.files.spec import load_spec
    from strongarm.nlp.options import ProblemOptions
    from strongarm.nlp.problem import TrajectoryProblem

    sp = load_spec(EXAMPLES / "panda_crate.toml")
    task = sa.Task(sp.task.start_position, sp.task.end_position,
                   start_velocity=np.full(7, 0.1), end_velocity=np.full(7, -0.2))
    pb = TrajectoryProblem(sp.robot, task, sp.limits, [4, 5, 3, 4, 6, 4, 4],
                           ProblemOptions(scene=sp.scene, n_points=30))
    pw = pb.pointwise()
    rows = pb._point_rows(np.linspace(0.0, 1.0, 17)).T
    A, b, _ = pw._affine(rows)
    A2, b2 = casadi_affine(pb, rows)
    np.testing.assert_allclose(A, A2, atol=1e-12)
    np.testing.assert_allclose(b, b2, atol=1e-12)


def test_tasks_share_one_library_and_keep_their_boundary_values(monkeypatch, tmp_path):
    # The task's boundary values are inputs of the compiled point functions (the rows'
    # tail), so another task of the same robot, limits and splines loads T1's library.
    # Reference for the values: the spline trajectory built from the task's own numbers
    # (strongarm.model.spline), not from the rows.
    if compiled.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("STRONGARM_CACHE", str(tmp_path))
    t1 = get_task("T1")
    moving = Task(t1.start_position, t1.end_position, start_velocity=[0.3, -0.2],
                  end_velocity=[-0.1, 0.4])
    robot = PlanarRR()
    limits = Limits.percent_of_static(robot, [50, 75])
    pbs = [TrajectoryProblem(robot, task, limits, 5) for task in (t1, moving)]
    assert all(pb.pointwise().compiled for pb in pbs)
    assert len(list((tmp_path / "kernels").glob("*.so"))) == 1
    pb = pbs[1]
    x = np.r_[np.random.default_rng(3).uniform(-2, 2, pb.n_x - 1), 1.3]
    s = np.array([0.0, 0.17, 0.5, 0.83, 1.0])
    traj = pb.trajectory(x)
    for k, row in enumerate(pb._point_rows(s)):
        _, _, q, qd, qdd = pb.point_function(x, row, 1.0, 1.0)
        for order, got in enumerate((q, qd, qdd)):
            want = traj.evaluate([s[k] * 1.3], order)[0]
            np.testing.assert_allclose(np.asarray(got).ravel(), want, rtol=1e-10, atol=1e-10)
    c = pb.pointwise().values_at(x, pb._point_rows(s).T)
    np.testing.assert_allclose(c, pb.constraint_values(x, s), rtol=1e-12, atol=1e-12)
    # the compiled rows at the ends carry the task's velocities: not T1's
    c1 = pbs[0].pointwise().values_at(x, pbs[0]._point_rows(s).T)
    assert np.max(np.abs(c - c1)) > 1e-3
