"""The elastic trust-region SQP on textbook problems with known optima."""

import casadi as ca
import numpy as np
import pytest

from strongarm.nlp.sqp import ElasticSQP


class HS71:
    """Hock & Schittkowski (1981), *Test Examples for Nonlinear Programming Codes*,
    problem 71 (also IPOPT's tutorial problem): an inequality, an equality and bounds."""

    x0 = [1.0, 5.0, 5.0, 1.0]
    lbx, ubx = [1.0] * 4, [5.0] * 4
    lbg, ubg = [25.0, 40.0], [np.inf, 40.0]
    f_opt = 17.0140173
    x_opt = [1.0, 4.7429994, 3.8211503, 1.3794082]

    @staticmethod
    def nlp():
        x = ca.SX.sym("x", 4)
        f = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]
        g = ca.vertcat(x[0] * x[1] * x[2] * x[3], ca.sumsqr(x))
        return {"x": x, "p": ca.SX.sym("p", 0), "f": f, "g": g}


class HS35:
    """Hock & Schittkowski (1981), problem 35: convex QP, optimum (4/3, 7/9, 4/9), f = 1/9."""

    x0 = [0.5, 0.5, 0.5]
    lbx, ubx = [0.0] * 3, [np.inf] * 3
    lbg, ubg = [-np.inf], [3.0]
    f_opt = 1.0 / 9.0
    x_opt = [4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0]

    @staticmethod
    def nlp():
        x = ca.SX.sym("x", 3)
        f = (9 - 8 * x[0] - 6 * x[1] - 4 * x[2] + 2 * x[0] ** 2 + 2 * x[1] ** 2 + x[2] ** 2
             + 2 * x[0] * x[1] + 2 * x[0] * x[2])
        return {"x": x, "p": ca.SX.sym("p", 0), "f": f, "g": x[0] + x[1] + 2 * x[2]}


class RosenbrockDisk:
    """Rosenbrock's function on the disk x^2 + y^2 <= 2 (the unconstrained optimum (1, 1)
    lies on its boundary), from an infeasible start: non-convex objective, active
    constraint at the solution. Optimum f = 0 at (1, 1)."""

    x0 = [-1.5, 1.5]
    lbx, ubx = [-np.inf] * 2, [np.inf] * 2
    lbg, ubg = [-np.inf], [2.0]
    f_opt = 0.0
    x_opt = [1.0, 1.0]

    @staticmethod
    def nlp():
        x = ca.SX.sym("x", 2)
        f = (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2
        return {"x": x, "p": ca.SX.sym("p", 0), "f": f, "g": ca.sumsqr(x)}


@pytest.mark.parametrize("case", [HS71, HS35, RosenbrockDisk], ids=lambda c: c.__name__)
def test_textbook_optimum(case):
    nlp = case.nlp()
    solver = ElasticSQP(nlp)
    r = solver.solve(case.x0, [], case.lbx, case.ubx, case.lbg, case.ubg)
    assert r.success, r.status
    assert r.violation <= 1e-9
    f = float(ca.Function("f", [nlp["x"]], [nlp["f"]])(r.x))
    assert f == pytest.approx(case.f_opt, abs=1e-6)
    np.testing.assert_allclose(r.x, case.x_opt, atol=1e-5)


def test_kkt_multipliers_hs71():
    # Stationarity of the Lagrangian at the returned point, with the returned multipliers
    # (bounds x1 = 1 active: its multiplier is the residual in that coordinate).
    nlp = HS71.nlp()
    solver = ElasticSQP(nlp)
    r = solver.solve(HS71.x0, [], HS71.lbx, HS71.ubx, HS71.lbg, HS71.ubg)
    grad = ca.Function("gl", [nlp["x"]], [ca.gradient(nlp["f"], nlp["x"]),
                                          ca.jacobian(nlp["g"], nlp["x"])])
    gf, jg = (np.asarray(a) for a in grad(r.x))
    residual = gf.ravel() + jg.T @ r.lam_g
    np.testing.assert_allclose(residual[1:], 0.0, atol=1e-6)
    assert residual[0] > 0  # pushes against the active lower bound x1 >= 1


def test_infeasible_problem_is_not_success():
    x = ca.SX.sym("x", 2)
    nlp = {"x": x, "p": ca.SX.sym("p", 0), "f": x[0], "g": ca.sumsqr(x)}
    r = ElasticSQP(nlp).solve([1.0, 2.0], [], [-np.inf] * 2, [np.inf] * 2, [-np.inf], [-1.0])
    assert not r.success
    assert r.violation == pytest.approx(1.0, abs=1e-6)  # the least violation: x = 0


def test_parameters_reach_the_functions():
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    nlp = {"x": x, "p": p, "f": (x - p) ** 2, "g": x}
    solver = ElasticSQP(nlp)
    for target in (-2.0, 0.5, 3.0):
        r = solver.solve([0.0], [target], [-10.0], [10.0], [-1.0], [1.0])
        assert r.success
        assert r.x[0] == pytest.approx(np.clip(target, -1.0, 1.0), abs=1e-8)


@pytest.mark.parametrize("extra", [{}, {"max_jerk": [300.0, 300.0], "max_velocity": [5.0, 5.0]}],
                         ids=["torque", "jerk+velocity"])
def test_active_point_hessian_is_the_full_hessian(extra):
    # The problem's Hessian over points with multipliers only must equal CasADi's Hessian
    # of the whole Lagrangian (same multipliers), with refinement slots in use.
    from strongarm.model.limits import Limits
    from strongarm.model.robots import PlanarRR
    from strongarm.model.task import get_task
    from strongarm.nlp.problem import TrajectoryProblem

    robot = PlanarRR()
    pb = TrajectoryProblem(robot, get_task("T1"),
                           Limits.percent_of_static(robot, [50, 75], **extra), 6)
    nlp = pb.nlp()
    lam = ca.MX.sym("lam", nlp["g"].shape[0])
    full = ca.Function("h", [nlp["x"], nlp["p"], lam],
                       [ca.hessian(nlp["f"] + ca.dot(lam, nlp["g"]), nlp["x"])[0]]).expand()
    fast = pb.pointwise().hessian
    rng = np.random.default_rng(3)
    for _ in range(3):
        x = np.r_[rng.uniform(-2, 2, pb.n_x - 1), 0.8]
        p = pb.parameters(rng.uniform(0, 1, 5), 1.3, 0.97)
        mu = np.zeros(nlp["g"].shape[0])
        idx = rng.choice(mu.size, 40, replace=False)  # spread over > one 16-point chunk
        mu[idx] = rng.normal(size=idx.size)
        ref = np.asarray(full(x, p, mu))
        np.testing.assert_allclose(fast(x, p, mu), ref, atol=1e-9 * np.abs(ref).max())


def _bad_daqp(real):
    """DAQP as it once behaved on a hard subproblem: "solved" (flag 4) at a point 0.19
    outside its own box."""
    def solve(H, f, A, bu, bl, **kw):
        z, fval, flag, info = real(H, f, A, bu, bl, **kw)
        return np.asarray(z) + 0.19, fval, 4, info
    return solve


def test_a_qp_answer_outside_its_bounds_is_never_stepped_on(monkeypatch):
    """DAQP's answers all moved outside the QP's box (and its proximal retry's): each is
    refused, and the SQP stops with a QP failure where it stands (the start, clipped to
    its bounds), taking no step."""
    import strongarm.nlp.sqp as sqp

    monkeypatch.setattr(sqp.daqp, "solve", _bad_daqp(sqp.daqp.solve))
    case = HS71
    solver = ElasticSQP(case.nlp())
    r = solver.solve(case.x0, [], case.lbx, case.ubx, case.lbg, case.ubg)
    assert not r.success and r.status.startswith("QP failure")
    np.testing.assert_array_equal(r.x, np.clip(case.x0, case.lbx, case.ubx))
    assert solver.qp_rejected == 1


def _within(z, A, bl, bu) -> bool:
    """Whether ``z`` lies within the QP's box and rows by the SQP's tolerances, measured
    here independently of :class:`strongarm.nlp.sqp._AnswerCheck`."""
    from strongarm.nlp.sqp import QP_CHECK_TOL, QP_ROW_TOL

    nb = z.size
    near = np.minimum(np.abs(bl), np.abs(bu))
    box = QP_CHECK_TOL * (1 + near[:nb])
    rows, scale = A @ z, 1 + near[nb:] + np.abs(A) @ np.abs(z)
    return bool(np.all(np.isfinite(z)) and np.all(z >= bl[:nb] - box)
                and np.all(z <= bu[:nb] + box)
                and np.all(rows >= bl[nb:] - QP_ROW_TOL * scale)
                and np.all(rows <= bu[nb:] + QP_ROW_TOL * scale))


def _saved(name: str):
    """The subproblems of ``tests/data/qp/<name>`` (README.md there): H, f, A, bu, bl, the
    first DAQP answer, DAQP's primal tolerance and warm start."""
    from locations import DATA

    d = np.load(DATA / "qp" / name)
    for i in range(len({k.split("_")[0] for k in d.files})):
        H, f, A, bu, bl, z0 = (d[f"{i}_{k}"] for k in ("H", "f", "A", "bu", "bl", "z"))
        warm = {"dual_start": d[f"{i}_dual_start"]} if f"{i}_dual_start" in d.files else {}
        yield H, f, A, bu, bl, z0, float(d[f"{i}_primal_tol"]), warm


@pytest.mark.parametrize("name, count", [("t3_outside_box.npz", 12),
                                         ("t4_first_answer_outside.npz", 1)])
def test_real_subproblems_answered_outside_their_box_are_never_stepped_on(name, count):
    """Real subproblems whose first DAQP answers lie outside their own box (saved from
    solves, tests/data/qp/README.md: T3's as the SQP assembled them at 668ad20, T4's as it
    assembles them now): the saved answers are refused by the SQP's check, and whatever
    the QP path returns for them lies within the box and rows, measured independently."""
    from strongarm.nlp.sqp import REFUSED, _AnswerCheck, checked_qp

    saved = list(_saved(name))
    assert len(saved) == count
    refused = 0
    for H, f, A, bu, bl, z0, tol, warm in saved:
        nb = H.shape[0]
        check = _AnswerCheck(A, bl, bu, nb)
        assert np.max(np.r_[bl[:nb] - z0, z0 - bu[:nb]]) > 1e-6 and not check(z0)
        z, info, flag = checked_qp(H, f, A, bu, bl, check, tol, warm)
        if z is None:
            refused += flag == REFUSED
            continue
        assert _within(z, A, bl, bu)
    assert refused < count  # the proximal retry answers most of them within bounds


def test_the_elastic_curvature_in_proportion_to_rho_keeps_daqp_in_its_box():
    """The cause of T3's answers outside the box: the elastic variable's cost rho = 1e8
    against its fixed curvature t_reg = 1e-2 (the unconstrained t at -1e10). With the
    curvature SQPSettings(t_reg_with_rho=True) gives it (t_reg max(1, rho)), DAQP's first
    answer to each of the 12 lies within the box and rows (measured with daqp 0.11.0)."""
    import daqp

    from strongarm.nlp.sqp import SQPSettings

    t_reg = SQPSettings().t_reg
    for H, f, A, bu, bl, _, tol, warm in _saved("t3_outside_box.npz"):
        assert H[-1, -1] == t_reg and f[-1] == 1e8  # as the SQP assembled them then
        H = H.copy()
        H[-1, -1] = t_reg * max(1.0, f[-1])
        z, _, flag, _ = daqp.solve(H, f, A, bu, bl, primal_tol=tol, **warm)
        assert flag >= 1 and _within(np.asarray(z), A, bl, bu)


def test_the_sqp_takes_no_step_on_a_real_answer_outside_its_box(monkeypatch):
    """The SQP's own QP (``ElasticSQP._subproblem``) on T4's saved subproblem, its DAQP
    answers (first try and the proximal retry) replaced by the saved one, outside its
    box: the subproblem gives no step at all (None, the answer refused and counted)."""
    import strongarm.nlp.sqp as sqp

    H, f, A, bu, bl, z0, _, _ = next(_saved("t4_first_answer_outside.npz"))
    n = H.shape[0] - 1
    real = sqp.daqp.solve

    asked = []

    def saved_answer(*args, **kw):
        asked.append(args)
        _, fval, _, info = real(*args, **kw)
        return z0.copy(), fval, 1, info

    monkeypatch.setattr(sqp.daqp, "solve", saved_answer)
    solver = ElasticSQP.__new__(ElasticSQP)  # only what _subproblem reads
    solver.n, solver.m = n, A.shape[0]
    # saved with the curvature in proportion to rho
    solver.settings = sqp.SQPSettings(t_reg_with_rho=True)
    solver.qp_rejected, solver.last_qp_flag = 0, 0
    # the QP as the SQP states it: rows g + J d - t <= ubg (J = A's rows; g = 0, ubg = bu)
    lower = bl[n + 1:] > -1e29
    J = A[:, :n]
    g = np.zeros(A.shape[0])
    lbg = np.where(lower, bl[n + 1:], -np.inf)
    ubg = np.where(lower, np.inf, bu[n + 1:])
    box = (bl[:n], bu[:n], np.full(A.shape[0], 1e300))  # every row within reach
    qp = solver._subproblem(H[:n, :n], f[:n], g, J, lbg, ubg, box)
    assert qp(f[-1]) is None
    assert solver.qp_rejected == 1 and solver.last_qp_flag == sqp.REFUSED
    for got, want in zip(asked[0], (H, f, A, bu, bl), strict=True):  # the saved QP itself
        np.testing.assert_array_equal(got, want)
    assert len(asked) == 2  # the first try and the proximal retry, both refused
