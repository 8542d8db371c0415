"""Planning in clutter at the speed of a request (issue 33): the compiled geometry batch, the
batched certificate, the path-timed plan and the anytime request.

References: the compiled batch is compared with its Python twin and with coal called here
directly; the path-timed plan's torques with ``pinocchio.rnea`` and its clearance with
``tests/mesh_reference.py`` (coal on the URDF's meshes, built without strongarm's scene code).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from locations import DATA

coal = pytest.importorskip("coal")
pin = pytest.importorskip("pinocchio")

import strongarm as sa  # noqa: E402
from strongarm import _deadline  # noqa: E402
from strongarm.certify.clearance import check_clearance  # noqa: E402
from strongarm.certify.verification import (  # noqa: E402
    Tolerances,
    check_limits,
    check_trajectory_limits,
    trajectory_times,
)
from strongarm.cli import main  # noqa: E402
from strongarm.model.robots.planar import Payload  # noqa: E402
from strongarm.model.scene.arm import arm_geometry  # noqa: E402
from strongarm.model.scene.batch import GeometryBatch  # noqa: E402
from strongarm.model.spline import SplineTrajectory, fit_spline  # noqa: E402
from strongarm.paths.pathtimed import path_timed, slow_down_factor, slowed  # noqa: E402

MBM = DATA / "mbm"
FINGERS = {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}


@pytest.fixture(scope="module")
def box():
    """MotionBenchMaker box 0001 as bench_mbm poses it: Panda, 3 kg, margin 0."""
    robot = sa.example_robot("panda", payload=Payload(3.0, frame="panda_hand_tcp"),
                             fixed_positions=FINGERS)
    folder = MBM / "box_panda"
    req = sa.read_moveit_request(folder / "request0001.yaml", robot)
    robot = req.apply(robot)
    scene = dataclasses.replace(sa.read_moveit_scene(folder / "scene0001.yaml", robot).scene,
                                margin=0.0)
    return robot, req.task, robot.default_limits(), scene


@pytest.fixture(scope="module")
def batches(box):
    robot, _, _, scene = box
    geo = arm_geometry(robot, scene)
    return geo, GeometryBatch(geo), GeometryBatch(geo, native=False)


@pytest.fixture(scope="module")
def postures(box):
    robot, _, lim, _ = box
    return np.random.default_rng(7).uniform(lim.position_lower, lim.position_upper,
                                            size=(40, robot.dof))


# ---------------------------------------------------------------------- the compiled batch
def test_the_extension_is_built_and_used(batches):
    # make setup builds it; a machine where it cannot be built is slower, never wrong, but
    # this project's CI must have it
    assert batches[1].compiled
    assert not batches[2].compiled


def test_compiled_batch_equals_its_python_twin(batches, postures):
    _, fast, slow = batches
    P, P2 = fast.place(postures), slow.place(postures)
    np.testing.assert_allclose(P, P2, atol=1e-12)
    K, n = len(postures), fast.n_pairs
    k = np.repeat(np.arange(K), n)
    a, b = np.tile(fast.pair_a, K), np.tile(fast.pair_b, K)
    for layer in ("hull", "exact"):
        sel = slice(None) if layer == "hull" else slice(0, 4 * n)  # meshes are slow in Python
        d, W = fast.distances(P, k[sel], a[sel], b[sel], layer, witness=True)
        d2, W2 = slow.distances(P, k[sel], a[sel], b[sel], layer, witness=True)
        np.testing.assert_allclose(d, d2, atol=1e-12)
        np.testing.assert_allclose(W, W2, atol=1e-12)
    margin = np.full(k.size, 0.01)
    np.testing.assert_array_equal(fast.collide(P, k, a, b, margin), slow.collide(P, k, a, b,
                                                                                margin))
    np.testing.assert_array_equal(fast.first_collision(postures, 0.005),
                                  slow.first_collision(postures, 0.005))
    np.testing.assert_allclose(fast.cheap_bounds(P, fast.pair_a, fast.pair_b),
                               slow.cheap_bounds(P, fast.pair_a, fast.pair_b), atol=1e-12)
    for (x, y) in zip(fast.joints(postures[:5], True), slow.joints(postures[:5], True),
                      strict=True):
        np.testing.assert_allclose(x, y, atol=1e-12)


def test_batch_distances_are_coals_and_the_cheap_bounds_lie_below(batches, postures):
    """Every hull distance is coal's own (called here on the hulls placed by Pinocchio), and
    the cheap bounds never exceed the exact distance."""
    geo, fast, _ = batches
    model, data = geo.model, geo.model.createData()
    gm = fast.layer_models[0]
    gd = pin.GeometryData(gm)
    P = fast.place(postures)
    cheap = fast.cheap_bounds(P, fast.pair_a, fast.pair_b)
    for k in range(0, len(postures), 8):
        pin.updateGeometryPlacements(model, data, gm, gd, postures[k])
        Ms = [coal.Transform3s(M.rotation, M.translation) for M in gd.oMg]
        rows = np.full(fast.n_pairs, k)
        d, _ = fast.distances(P, rows, fast.pair_a, fast.pair_b, "hull")
        de, _ = fast.distances(P, rows, fast.pair_a, fast.pair_b, "exact")
        req = coal.DistanceRequest()
        req.gjk_tolerance = 1e-9  # the batch's (curved shapes' witness points to ~1e-9 m)
        for i, (x, y) in enumerate(zip(fast.pair_a, fast.pair_b, strict=True)):
            ref = coal.distance(gm.geometryObjects[int(x)].geometry, Ms[x],
                                gm.geometryObjects[int(y)].geometry, Ms[y], req,
                                coal.DistanceResult())
            assert d[i] == pytest.approx(ref, abs=1e-9)
        assert np.all(cheap[k] <= np.maximum(d, de) + 1e-9)


def test_first_collision_agrees_with_coal_on_the_meshes(batches, postures):
    """first_collision says -1 exactly where no checked pair's meshes come within the
    threshold (coal's collision test with that security margin, on the exact layer)."""
    _, fast, _ = batches
    thr = 0.002
    hits = fast.first_collision(postures, thr)
    P = fast.place(postures)
    K, n = len(postures), fast.n_pairs
    k = np.repeat(np.arange(K), n)
    exact = fast.collide(P, k, np.tile(fast.pair_a, K), np.tile(fast.pair_b, K),
                         np.full(k.size, thr), "exact").reshape(K, n)
    np.testing.assert_array_equal(hits >= 0, exact.any(axis=1))
    assert 0 < np.count_nonzero(hits >= 0) < K  # both kinds of posture are present


# ---------------------------------------------------------------------- certificate, plan
@pytest.fixture(scope="module")
def timed(box):
    robot, task, lim, scene = box
    path = sa.plan_path(sa.Request(robot, task, lim, scene=scene), seed=0)
    return path, sa.time_path(sa.Request(robot, task, lim), path=path, torque=True)


def test_slowing_down_meets_the_binding_limit_exactly(box, timed):
    """The factor is the least one: slowed by it the fit touches a limit on the grid (0 to
    1e-3 of it), slowed 2 % less it breaks one (torques scale with 1/a^2 but gravity)."""
    robot, task, lim, _ = box
    fit = fit_spline(task, timed[1].t, timed[1].q, 16, timed[1].qd)
    grid = trajectory_times(fit)
    a, why = slow_down_factor(robot, lim, fit, grid)
    assert math.isfinite(a) and why == ""
    worst = _grid_violation(robot, lim, slowed(fit, a), grid)
    assert -1e-3 <= worst <= 1e-9
    if a > 1.0:
        assert _grid_violation(robot, lim, slowed(fit, a / 1.02), grid) > 0


def _grid_violation(robot, lim, traj, t) -> float:
    """Worst relative excess of torque, velocity and acceleration at times t, computed here
    with pinocchio.rnea."""
    q, qd, qdd = traj.states(t * traj.duration / t[-1])
    model = robot.pinocchio_model()
    data = model.createData()
    tau = np.array([pin.rnea(model, data, *row) for row in zip(q, qd, qdd, strict=True)])
    rel = [np.max(np.maximum(tau - lim.torque_upper, lim.torque_lower - tau)
                  / lim.torque_range())]
    rel.append(np.max(np.abs(qd) - lim.max_velocity))
    if lim.has_acceleration:
        rel.append(np.max(np.abs(qdd) - lim.max_acceleration))
    return float(max(rel))


def test_path_timed_plan_is_certified_and_holds_by_independent_checks(box, timed):
    from mesh_reference import MeshReference, scene_obstacles

    robot, task, lim, scene = box
    plan = path_timed(robot, task, lim, scene, timed[0])
    assert plan.certified, plan.summary()
    traj = plan.trajectory
    assert plan.duration >= timed[1].duration * (1 - 1e-9)  # never faster than TOPP-RA
    t = np.linspace(0.0, traj.duration, 4001)
    assert _grid_violation(robot, lim, traj, t) <= 1e-6 * lim.torque_range().max()
    q = traj.states(t)[0]
    np.testing.assert_allclose(q[0], task.start_position, atol=1e-12)
    np.testing.assert_allclose(q[-1], task.end_position, atol=1e-12)
    ref = MeshReference(robot.urdf_path, robot.joint_names, robot.fixed_positions,
                        scene_obstacles(scene), width=scene.width)
    geo = arm_geometry(robot, scene)
    ref.set_pairs([geo.pair_names(k) for k in range(len(geo.pairs))])
    assert ref.distances(q, within=0.05).min() >= -1e-9


def test_certificate_refuses_a_fit_that_cuts_into_the_box(box, timed):
    """Two pieces cannot follow the path: their spline runs through the box, and both the
    quick and the full check say so (a collision, exact meshes)."""
    robot, task, _, scene = box
    fit = fit_spline(task, timed[1].t, timed[1].q, 2, timed[1].qd)
    for quick in (True, False):
        cc = check_clearance(robot, scene, fit, quick=quick)
        assert not cc.passed and cc.reason.startswith("collision:")


def test_certified_clearance_lies_below_the_sampled_distance(box, timed):
    robot, task, _, scene = box
    fit = fit_spline(task, timed[1].t, timed[1].q, 16, timed[1].qd)
    cc = check_clearance(robot, scene, fit)
    assert cc.passed
    assert cc.clearance_m <= cc.sampled_min_m <= cc.clearance_m + 2e-4


def test_trajectory_limits_agree_with_the_problems_rows():
    """check_trajectory_limits (no problem: the robot's dynamics on the spline) finds the
    worst excess of every kind that check_limits (the NLP's compiled rows) finds."""
    robot = sa.PlanarRR()
    lim = sa.Limits.percent_of_static(robot, [50, 75], max_velocity=[6.0, 6.0])
    problem = sa.TrajectoryProblem(robot, sa.paper_task("T1"), lim, 6)
    x = problem.random_guess(np.random.default_rng(3), np.pi, 1.5)
    a = check_limits(problem, x, Tolerances())
    b = check_trajectory_limits(robot, lim, problem.trajectory(x), Tolerances())
    for kind in ("torque", "velocity"):
        assert b.by_kind[kind] == pytest.approx(a.by_kind[kind], rel=1e-6, abs=1e-9)


# ---------------------------------------------------------------------- the request
def test_without_improve_a_request_in_clutter_returns_the_path_timed_plan(box):
    robot, task, lim, scene = box
    res = sa.solve(sa.Request(robot, task, lim, scene=scene), improve=False)
    assert res.success, res.message
    assert res["plan_kind"] == "path-timed"
    assert res.verification.passed and res.verification.clearance["passed"]
    any_ = res["anytime"]
    assert any_["path_timed_duration_s"] == pytest.approx(res.duration)
    assert any_["optimised_duration_s"] is None  # not asked to improve
    assert any_["phases_s"]["nlp_s"] == 0.0
    d = res.to_dict()
    assert d["plan_kind"] == "path-timed" and d["n_splines"][0] in (16, 32, 64)


def test_by_default_the_nlp_starts_once_from_the_direct_path(box):
    robot, task, lim, scene = box
    res = sa.solve(sa.Request(robot, task, lim, scene=scene))
    assert res.success, res.message
    any_ = res["anytime"]
    assert any_["improve"] == "auto" and any_["phases_s"]["nlp_s"] > 0.0
    # the path-timed attempts (indices < 0, family path-timed) and one NLP start, path 0
    nlp = [s for s in res.starts if s.family != "path-timed"]
    assert [s.index for s in nlp] == [0], res.starts
    assert all(s.index < 0 for s in res.starts if s.family == "path-timed")
    if res["plan_kind"] == "optimised":  # returned only when it beats the first plan
        assert res.duration < any_["path_timed_duration_s"]
    else:
        assert res.duration == pytest.approx(any_["path_timed_duration_s"])
    with pytest.raises(ValueError, match="improve must be True, False or 'auto'"):
        sa.solve(sa.Request(robot, task, lim, scene=scene), improve="yes")


def test_nlp_starts_no_shorter_than_the_plan_are_not_verified(monkeypatch):
    """finish(shorter_than=T): a feasible start at T or above is not verified (the plan in
    hand is shorter), and the message says none was shorter."""
    from strongarm.planning import result as result_mod
    from strongarm.planning.start import StartOutcome

    robot = sa.PlanarRR()
    pb = sa.TrajectoryProblem(robot, sa.paper_task("T1"), sa.Limits.percent_of_static(
        robot, [50, 75]), 4)
    x = pb.random_guess(np.random.default_rng(0), np.pi, 1.0)
    T = pb.duration_of(x)
    o = StartOutcome(0, True, True, T, T, 3, 0.1, "converged", 0.0, 0, x=list(x))
    monkeypatch.setattr(result_mod, "verify_x", lambda *a, **k: pytest.fail("verified"))
    res = result_mod.finish(pb, [o], None, 0.1, shorter_than=T)
    assert not res.success
    assert res.message == f"no start out of 1 reached a feasible trajectory shorter than {T:.6g} s"


def test_sqp_stops_at_the_deadline():
    """An expired deadline stops the SQP before its first iteration ("time limit")."""
    robot = sa.PlanarRR()
    lim = sa.Limits.percent_of_static(robot, [50, 75])
    problem = sa.TrajectoryProblem(robot, sa.paper_task("T1"), lim, 4)
    from strongarm.nlp.solvers import NLPSolver

    solver = NLPSolver(problem)
    x0 = problem.random_guess(np.random.default_rng(0), np.pi, 1.0)
    with _deadline.until(_deadline.Deadline.after(-1.0)):
        raw = solver(x0, problem.parameters())
    assert "time limit" in raw.status and raw.iterations <= 1


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_bad_time_limit_exits_2(value, tmp_path, capsys):
    out = tmp_path / "r.json"
    code = main(["solve", "--task", "T1", "--limits", "50%", "75%", "--starts", "1",
                 f"--time-limit={value}", "--out", str(out)])
    assert code == 2
    assert "--time-limit must be a number of seconds > 0" in capsys.readouterr().err
    assert not out.exists()


def test_spline_time_scaling_is_exact():
    """Slowing a spline at rest at both ends by a keeps its path: q_a(a t) = q(t),
    qd_a(a t) = qd(t) / a, qdd_a(a t) = qdd(t) / a^2."""
    rng = np.random.default_rng(1)
    traj = SplineTrajectory(np.zeros(3), np.zeros(3), np.ones(3), np.zeros(3),
                            rng.normal(size=(3, 7)), 1.3)
    a = 1.7
    s = slowed(traj, a)
    t = np.linspace(0.0, traj.duration, 57)
    q, qd, qdd = traj.states(t)
    qs, qds, qdds = s.states(a * t)
    np.testing.assert_allclose(qs, q, atol=1e-12)
    np.testing.assert_allclose(qds, qd / a, atol=1e-12)
    np.testing.assert_allclose(qdds, qdd / a**2, atol=1e-12)


def _gravity(robot, q):
    """Gravity torques (N*m) at ``q`` by ``pinocchio.rnea`` (zero velocity, acceleration)."""
    import pinocchio as pin

    model = robot.pinocchio_model()
    return pin.rnea(model, model.createData(), q, 0 * q, 0 * q)


@pytest.mark.slow
def test_heaviest_payload_in_the_cell_is_certified_on_the_meshes(box):
    """The payload question in clutter (method "path"): the answer's plan carries that mass
    within the torque limits (pinocchio.rnea with the mass attached, 4001 samples) and clear
    of the meshes (tests/mesh_reference.py), and the answer is more than the Panda's rated
    3 kg (the end postures hold up to about 6.3 kg)."""
    from mesh_reference import MeshReference, scene_obstacles

    from strongarm.model.robots.payload import with_payload_mass

    robot, task, lim, scene = box
    ans = sa.max_payload(sa.Request(robot, task, lim, scene=scene), method="path",
                         resolution=0.05, jobs=1, starts=8, max_mass=1e3)
    assert ans.trajectory is not None and ans.trajectory.success, ans.message
    m = ans.max_payload_kg
    assert m > 3.0
    # no plan that starts and ends at rest carries more than both ends hold at rest:
    # gravity by pinocchio.rnea at zero velocity and acceleration, affine in the mass
    ends = np.inf
    for q in (task.start_position, task.end_position):
        g0, g1 = (_gravity(with_payload_mass(robot, mass), q) for mass in (0.0, 1.0))
        slope, up, down = g1 - g0, lim.torque_upper - g0, lim.torque_lower - g0
        with np.errstate(divide="ignore"):
            ends = min(ends, np.min(np.where(slope > 0, up / slope,
                                             np.where(slope < 0, down / slope, np.inf))))
    assert 0.95 * ends <= m <= ends * (1 + 1e-9), (m, ends)  # resolution 5 %: within it
    # found along one path that holds the top mass (questions/alongpath.py), no new path
    # per probe; every probe's mass a certified plan's or a failure
    assert ans.probes and all(p["along_path"] for p in ans.probes), ans.probes
    assert m == max(p["mass_kg"] for p in ans.probes if p["success"])
    heavy = with_payload_mass(robot, m)
    traj = ans.trajectory.trajectory
    t = np.linspace(0.0, traj.duration, 4001)
    assert _grid_violation(heavy, lim, traj, t) <= 1e-6 * lim.torque_range().max()
    ref = MeshReference(robot.urdf_path, robot.joint_names, robot.fixed_positions,
                        scene_obstacles(scene), width=scene.width)
    geo = arm_geometry(robot, scene)
    ref.set_pairs([geo.pair_names(k) for k in range(len(geo.pairs))])
    assert ref.distances(traj.states(t)[0], within=0.05).min() >= -1e-9


def test_a_path_that_does_not_certify_is_followed_by_another(box, monkeypatch):
    """A path whose plan fails its certificate is not the end of the request: the next path
    (through a via posture) is planned and timed in the time left, and the result says what
    happened to each. The failure is forced here (the first path's plan reported not
    certified, as a segment that collides would), so the test does not depend on finding
    such a path by chance."""
    import strongarm.planning.anytime as anytime
    from strongarm.paths.pathtimed import PathTimedPlan

    real, calls = anytime.path_timed, []

    def first_fails(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            return PathTimedPlan(None, None, 0, math.nan, 1.0, math.nan,
                                 [{"n": 16, "outcome": "not clear",
                                   "why": "collision: forced by the test"}], 0.0)
        return real(*args, **kwargs)

    monkeypatch.setattr(anytime, "path_timed", first_fails)
    robot, task, lim, scene = box
    res = sa.solve(sa.Request(robot, task, lim, scene=scene), improve=False)
    assert res.success and res["plan_kind"] == "path-timed", res.message
    paths = res["anytime"]["paths"]
    assert len(paths) == 2 and len(calls) == 2
    assert not paths[0]["certified"] and paths[0]["attempts"][0]["outcome"] == "not clear"
    assert paths[1]["certified"] and "via posture" in paths[1]["path"]
    assert res.duration == pytest.approx(paths[1]["duration_s"])


def test_an_end_no_plan_can_reach_is_answered_at_once(box):
    """Under libfranka's jerk and torque-rate limits an end at rest has zero acceleration,
    so every plan has exactly the gravity torque there: with 12 kg the Panda's end posture
    needs more than a joint's limit (pinocchio.rnea, below), and the request fails at once
    with that reason -- no path planned, no NLP -- instead of after its 10 s."""
    from strongarm.model.robots.payload import with_payload_mass

    robot, task, lim, scene = box
    heavy = with_payload_mass(robot, 12.0)
    assert lim.continuous_acceleration  # the profile's jerk limits
    g = _gravity(heavy, task.end_position)
    assert np.any((g > lim.torque_upper) | (g < lim.torque_lower))
    res = sa.solve(sa.Request(heavy, task, lim, scene=scene))
    assert not res.success
    assert "the end state is at rest with zero acceleration" in res.message, res.message
    assert "no plan can end there" in res.message
    assert res["anytime"]["paths"] == [] and res["anytime"]["phases_s"]["nlp_s"] == 0.0
    assert res.wall_time_s < res["anytime"]["paths_time_limit_s"]  # not the time limit
