"""A dense trust-region SQP for small NLPs with many inequality rows (Fletcher's Sl-inf-QP).

Why a solver of our own: the trajectory NLP has about ten variables and a few hundred
inequality rows. IPOPT spends most of each iteration in its own sparse machinery (about
2 ms for an NLP whose functions take 0.4 ms), and CasADi's ``sqpmethod`` stops as soon as a
linearisation from a random guess is infeasible, which is almost always. This method:

* evaluates f, its gradient, g, its Jacobian and the exact Hessian of the Lagrangian
  with CasADi (exact derivatives, no finite differences);
* makes the Hessian positive definite (it is only n x n): near a solution by adding
  sigma Ja'Ja over the rows with multipliers, which keeps its curvature on their null
  space and so the superlinear convergence of the tail; otherwise, or if no sigma up to
  1e5 times its norm works, by reflecting negative eigenvalues and flooring tiny ones;
* takes each step from an *elastic* QP solved by DAQP (a dense dual active-set solver)::

      min_{d, t}  1/2 d'Hd + grad_f'd + rho t
      s.t.        lbg - g - t <= J d <= ubg - g + t,   t >= 0,
                  lbx - x <= d <= ubx - x,   |d_i| <= Delta s_i

  which is always feasible, so a start far from feasibility still moves towards it;
* accepts or rejects the step by the ratio of actual to predicted decrease of the exact
  penalty ``phi = f + rho * max(0, max violation)`` and adapts the trust region Delta,
  with a second-order correction against the Maratos effect;
* raises rho (up to ``rho_max``) when the multipliers call for it, or when the step
  does not reduce the linearised violation by a fair share of what the trust region
  allows (the steering rule);
* gives up early when still infeasible and the violation has stalled.

Success means: the violation of every row is at most ``constr_viol_tol`` and the step
(or the predicted decrease) is negligible -- or, when the method stops otherwise (stall,
iteration cap, ...), that it passed a feasible iterate, which is then returned (the
best such one). It is a solver's claim only; strongarm re-checks every trajectory
(:mod:`strongarm.certify.verification`).

References: R. Fletcher, *Practical Methods of Optimization*, 2nd ed., Wiley 1987, §14.5
(the Sl1QP method; here with the l-infinity norm, so one elastic variable suffices);
J. Nocedal and S. Wright, *Numerical Optimization*, 2nd ed., Springer 2006, §18.5 and
§15.6 (second-order correction); R. H. Byrd, J. Nocedal and R. A. Waltz, "Steering exact
penalty methods for nonlinear programming", *Optim. Methods Softw.* 23 (2008) 197-213.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import daqp
import numpy as np
from scipy.linalg.lapack import dpotrf, dsyevd

from .._blas import single_threaded
from .._deadline import expired
from .._interrupt import check as check_interrupt
from ._casadi import Buffered

_BIG = 1e30  # DAQP's "no bound"
QP_CHECK_TOL = 1e-7  # a QP answer beyond its box by more (relative to 1 + |bound|): refused
# ... or beyond a row by more, relative to the row's own scale (1 + |bound| + |A||z|): DAQP's
# "optimal" answers on the 40-spline elastic subproblems miss rows by up to 1.5e-4 of it, and
# the merit line search takes such a step well (issue 29's T4 at 12 %/18 % certifies on them);
# a box miss is refused tightly, as it would evaluate the model outside its variable bounds
QP_ROW_TOL = 1e-3
REFUSED = "outside its bounds"  # the QP failure of an answer the check refused
_T_TOL = 1e-12  # elastic variable below this counts as zero (DAQP returns ~1e-25)


class _AnswerCheck:
    """Whether a QP answer z lies within the QP's own box (``bl[:nb] <= z <= bu[:nb]``) and
    rows (``bl[nb:] <= A z <= bu[nb:]``), with the tolerances of :data:`QP_CHECK_TOL` and
    :data:`QP_ROW_TOL`. A solver's "solved" is not enough: DAQP has returned points 0.19
    outside its box with flag 4, and "optimal" answers tens of units outside it on T3's
    subproblems (``tests/data/qp/``; their cause: the elastic weight rho = 1e8 against a
    fixed curvature, :class:`SQPSettings` ``t_reg_with_rho``). The
    bounds are computed once per subproblem (the steering rule re-solves it), and ndarray
    methods stand for numpy's functions, whose dispatch was half the cost of a check."""

    def __init__(self, A: np.ndarray, bl: np.ndarray, bu: np.ndarray, nb: int):
        near = np.minimum(np.abs(bl), np.abs(bu))
        self.nb, self.A, self.abs_a = nb, A, np.abs(A)
        self.box_lo = bl[:nb] - QP_CHECK_TOL * (1.0 + near[:nb])
        self.box_hi = bu[:nb] + QP_CHECK_TOL * (1.0 + near[:nb])
        self.row_lo, self.row_hi = bl[nb:], bu[nb:]
        self.row_slack = QP_ROW_TOL * (1.0 + near[nb:])

    def __call__(self, z) -> bool:
        z = np.asarray(z, float)
        if z.shape != (self.nb,) or not np.isfinite(z).all():
            return False
        if (z < self.box_lo).any() or (z > self.box_hi).any():
            return False
        rows = self.A @ z
        tol = self.abs_a @ np.abs(z)
        tol *= QP_ROW_TOL
        tol += self.row_slack
        return not ((rows < self.row_lo - tol).any() or (rows > self.row_hi + tol).any())


def checked_qp(H, f, A, bu, bl, check, primal_tol: float, warm: dict | None = None):
    """The elastic QP by DAQP, every answer checked (``check``, an :class:`_AnswerCheck`): a
    cycle or an answer outside the QP's own bounds is tried again with DAQP's proximal
    iterations; ``(z, info, flag)``, or ``(None, None, flag)`` for a failure (DAQP's flag <
    1) or :data:`REFUSED` (the retry's answer outside its bounds too: never stepped on).
    ``tests/data/qp/`` keeps T3's subproblems whose first answers DAQP gave outside their
    box."""
    z, _, flag, info = daqp.solve(H, f, A, bu, bl, primal_tol=primal_tol, **(warm or {}))
    inside = flag >= 1 and check(z)
    if not inside:  # cycling, or an answer outside its own box: once more, proximal
        z, _, flag, info = daqp.solve(H, f, A, bu, bl, primal_tol=primal_tol,
                                      eps_prox=1e-8, cycle_tol=50)
        if flag < 1:
            return None, None, flag
        if not check(z):
            return None, None, REFUSED
    return np.asarray(z), info, flag


def _positive_definite(M: np.ndarray) -> bool:
    """Whether the symmetric ``M`` is positive definite (a Cholesky factorisation exists)."""
    return dpotrf(M, lower=1, clean=0, overwrite_a=0)[1] == 0


@dataclass
class SQPResult:
    """Outcome of :meth:`ElasticSQP.solve`: the last iterate, the multipliers of g (the
    Lagrangian is f + lam_g . g), whether it converged, why it stopped, iterations,
    wall time (s), the largest row violation at ``x`` and the final penalty weight."""

    x: np.ndarray
    lam_g: np.ndarray
    success: bool
    status: str
    iterations: int
    wall_time_s: float
    violation: float
    rho: float


@dataclass(frozen=True)
class SQPSettings:
    """Tuning constants of :class:`ElasticSQP` (defaults measured on the paper's tasks).

    Attributes
    ----------
    delta0 : float
        Initial trust-region radius (infinity norm, in the variables' units: rad and s).
    warm_delta : float
        Initial radius for a warm start (near a solution, e.g. a refinement round).
    rho0, rho_max : float
        Initial and largest exact-penalty weight. A small rho0 lets the objective shape
        the path from a random guess (better local optima); rho grows as needed.
    eig_min : float
        Floor of the convexified Hessian's eigenvalues, relative to max(1, largest).
    t_reg : float
        Quadratic weight on the elastic variable (the QP's term is ``t_reg t^2 / 2``; DAQP
        needs a positive definite QP).
    t_reg_with_rho : bool
        The weight in proportion to the penalty weight rho (``t_reg max(1, rho)``): the
        unconstrained minimum of t then stays at ``-1 / t_reg`` instead of ``-rho /
        t_reg``, where DAQP's dual iterations lose the digits that keep its answer inside
        the box (all 12 of ``tests/data/qp/``'s T3 cases inside with it). Off: with it the
        NLP from a collision-free path failed (QP failure -2) on MotionBenchMaker problems
        where it converges without (bookshelf_tall 6, box 6, cage 19, table_pick 15: their
        returned T 1.10-2.23x longer); an answer outside the box is refused either way.
    expand_ratio : float
        Actual/predicted decrease above which a step on the boundary doubles the radius.
    tol_pred : float
        Stop when feasible and the predicted decrease is below tol_pred (1 + |f|).
    qp_primal_tol : float
        DAQP's primal feasibility tolerance (its default, 1e-6, is looser than ours).
    creep_ratio : float or None
        With piecewise-smooth rows (distances between meshes, whose witness features
        switch) the model's ratio seldom reaches ``expand_ratio`` and the region would
        creep at a fixed small radius: a step that hits the region with at least this
        ratio grows it by half (TrajOpt's rule, Schulman et al. 2014). None: off.
    flat_iterations, flat_decrease : int or None, float
        With such rows the tail is slow too: a feasible iterate that has improved the
        objective by less than ``flat_decrease`` (relative) over ``flat_iterations``
        iterations is taken as converged. None: off.
    stall_iterations, stall_decrease : int, float
        Give up when still infeasible, the violation fell by less than the fraction
        ``stall_decrease`` over the last ``stall_iterations`` iterations and the
        objective by less than ``stall_decrease * max(1, |f|)`` (a local method in such a
        basin has as good as failed; stopping saves the start's time). A path that
        hovers near feasibility while the objective falls is not a stall.
    """

    delta0: float = 0.3
    warm_delta: float = 0.015
    rho0: float = 1.0
    rho_max: float = 1e8
    eig_min: float = 1e-6
    t_reg: float = 1e-2
    t_reg_with_rho: bool = False
    expand_ratio: float = 0.75
    tol_pred: float = 1e-9
    qp_primal_tol: float = 1e-11
    creep_ratio: float | None = None
    flat_iterations: int | None = None
    flat_decrease: float = 1e-6
    stall_iterations: int = 80
    stall_decrease: float = 0.01


class CasadiFunctions:
    """The functions :class:`ElasticSQP` calls, from a CasADi NLP dict ``{x, p, f, g}``.

    Any object with the same members can stand in for it (strongarm's trajectory
    problems use :class:`strongarm.nlp.pointwise.PointwiseNLP`): ``n`` and ``m`` (variables,
    rows of g), ``first(x, p) -> (f, grad f, g, dg/dx)``, ``values(x, p) -> (f, g)``
    and ``hessian(x, p, mu) -> H``, the Hessian of ``f + mu . g``; optionally
    ``first_for_trials`` (True: ``first``'s f and g are bitwise ``values``' and cost little
    more, so the SQP evaluates its trial points with ``first``).

    Parameters
    ----------
    nlp : dict
        SX or MX expressions; expanded to SX.
    """

    def __init__(self, nlp: dict):
        x, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
        dense = ca.densify
        self.first = Buffered(ca.Function(
            "sqp_first", [x, p], [f, dense(ca.gradient(f, x)), dense(g),
                                  dense(ca.jacobian(g, x))]).expand())
        self.values = Buffered(ca.Function("sqp_values", [x, p], [f, dense(g)]).expand())
        lam = type(x).sym("lam", g.shape[0])
        full = Buffered(ca.Function("sqp_hess", [x, p, lam],
                                    [dense(ca.hessian(f + ca.dot(lam, g), x)[0])]).expand())

        def hessian(x_, p_, mu_):
            return full(x_, p_, mu_)[0]
        self.hessian = hessian
        self.n, self.m = x.shape[0], g.shape[0]


class ElasticSQP:
    """Trust-region Sl-inf-QP for ``min f(x, p)  s.t.  lbg <= g(x, p) <= ubg, lbx <= x <= ubx``.

    Parameters
    ----------
    nlp : dict or CasadiFunctions-like
        CasADi NLP ``{"x", "p", "f", "g"}`` (SX or MX; expanded to SX here), or an object
        with the members of :class:`CasadiFunctions`.
    max_iter : int
        Iteration cap (one QP and one trial evaluation per iteration).
    tol : float
        Stationarity tolerance on the step (infinity norm of d, scaled), for steps the
        trust region does not cut short.
    constr_viol_tol : float
        Largest accepted violation of a row of g (in g's units).
    step_scale : array_like, optional
        Per-variable scale of the trust region (default 1).
    settings : SQPSettings, optional
    verbose : bool
        Print one line per iteration.
    """

    def __init__(self, nlp, max_iter: int = 300, tol: float = 1e-8,
                 constr_viol_tol: float = 1e-9, step_scale=None,
                 settings: SQPSettings | None = None, verbose: bool = False):
        funcs = CasadiFunctions(nlp) if isinstance(nlp, dict) else nlp
        self._first, self._values, self._hess = funcs.first, funcs.values, funcs.hessian
        # a trial point's f and g from ``first`` (its Jacobian kept for the next iteration if
        # the step is taken, most are) where the functions say it gives bitwise the values
        # of ``values`` and costs little more
        self._trial_first = bool(getattr(funcs, "first_for_trials", False))
        self.n, self.m = int(funcs.n), int(funcs.m)
        self.max_iter, self.tol, self.constr_viol_tol = int(max_iter), tol, constr_viol_tol
        self.step_scale = (np.ones(self.n) if step_scale is None
                           else np.asarray(step_scale, float).ravel())
        self.settings = settings or SQPSettings()
        self.verbose = verbose
        self.last_qp_flag = 0
        self.monitor = None  # (iteration, worst violation, objective) -> None, each iteration
        self.qp_rejected = 0  # subproblems DAQP did not solve within their bounds: no step

    # ------------------------------------------------------------------ pieces
    @staticmethod
    def _violation(g, lbg, ubg) -> float:
        v = np.maximum(lbg - g, g - ubg)
        return float(max(0.0, v.max())) if v.size else 0.0

    def _convexify(self, H: np.ndarray, J: np.ndarray | None = None,
                   mu: np.ndarray | None = None) -> np.ndarray:
        """A positive definite stand-in for the Lagrangian's Hessian ``H``.

        ``H`` itself if it is positive definite (eigenvalues above the floor); else, with
        the Jacobian ``J`` and multipliers ``mu`` (given near a solution),
        ``H + sigma Ja'Ja`` over the rows with multipliers, if a sigma makes it positive
        definite; else ``H`` with its eigenvalues reflected and floored.
        """
        H = 0.5 * (H + H.T)
        top = max(1.0, float(np.sqrt(np.vdot(H, H))))  # Frobenius >= largest |eigenvalue|
        floor = self.settings.eig_min * top
        act = np.flatnonzero(mu) if J is not None and mu is not None else ()
        if len(act):
            shift = floor * np.eye(H.shape[0])
            if _positive_definite(H - shift):
                return H
            Ja = J[act]
            # the rows' norms as numpy.linalg.norm(axis=1) computes them, without its wrapper
            Ja /= np.maximum(np.sqrt(np.add.reduce(Ja * Ja, axis=1)), 1e-300)[:, None]
            # Near a minimiser the Hessian is positive definite on the null space of the
            # active rows; H + sigma Ja'Ja is then positive definite for a large enough
            # sigma and has the same curvature on that null space, where reflecting H's
            # negative eigenvalues would distort it (measured: the tails then converge
            # linearly, at ~0.8 per iteration). The QP's multipliers are kept as they are:
            # moving the added term's gradient sigma Ja'Ja d into them (so that they fit
            # the unmodified H) made them large far from convergence and measured worse
            # (success from random guesses fell from 55-78 to 45-52 of 100).
            G = Ja.T @ Ja
            sigmas = [top]
            for _ in range(5):
                sigmas.append(sigmas[-1] * 10.0)
            # G is positive semidefinite, so if the largest sigma fails every smaller one
            # does: tried first (on T3 it fails in 4 of 5 local iterations, which then cost
            # one factorisation instead of six); else the smallest sigma that works
            Hs = H + sigmas[-1] * G
            if _positive_definite(Hs - shift):
                for sigma in sigmas[:-1]:
                    Hs_small = H + sigma * G
                    if _positive_definite(Hs_small - shift):
                        return Hs_small
                return Hs
        # LAPACK's dsyevd, which numpy.linalg.eigh calls too (bitwise the same answers on
        # 200 random matrices), without numpy's wrapper (a third of the call at this size)
        w, V, info = dsyevd(H, compute_v=1, lower=1)
        if info != 0:  # not converged: numpy's own call (it raises, as before)
            w, V = np.linalg.eigh(H)
        if w[0] >= floor:
            return H
        w = np.maximum(np.abs(w), floor)  # reflect negative curvature, floor tiny ones
        return (V * w) @ V.T

    def _step_box(self, x, lbx, ubx, delta, J):
        """Bounds on the step (the trust region within the variable bounds) and, per row
        of g, the most a step inside them can change it (``|J| @ max(|lb|, |ub|)``)."""
        box = delta * self.step_scale
        lb_d = np.maximum(-box, lbx - x)
        ub_d = np.minimum(box, ubx - x)
        ub_d = np.maximum(ub_d, lb_d)  # x already on a bound: zero-width interval
        return lb_d, ub_d, np.abs(J) @ np.maximum(np.abs(lb_d), np.abs(ub_d))

    def _subproblem(self, H, grad, g, J, lbg, ubg, step_box, mu_prev=None):
        """The elastic QP, assembled once; returns ``solve(rho)``.

        ``lbg`` and ``ubg`` are the row bounds with ``-inf`` and ``inf`` for "none" (also
        where the caller had NaN), ``step_box`` is :meth:`_step_box` at the iterate.
        ``solve(rho)`` gives (d, t, multipliers of g, model value), or None if DAQP fails or
        its answer lies outside the QP's own bounds (``last_qp_flag`` says which). Only the
        elastic variable's cost and curvature depend on rho, so the steering rule's
        re-solves share the assembly.
        """
        cfg = self.settings
        n = self.n
        Hq = np.zeros((n + 1, n + 1))
        Hq[:n, :n] = H
        lb_d, ub_d, reach = step_box
        # Rows that no step inside the box can bring to their bound are left out: exact,
        # and most rows far from the optimum's active set drop out (no bound: an infinite
        # gap; a NaN compares false)
        gap_lo, gap_up = g - lbg, ubg - g
        lo_rows = np.flatnonzero(gap_lo <= reach)
        up_rows = np.flatnonzero(gap_up <= reach)
        nl, nh = lo_rows.size, up_rows.size
        A = np.empty((nl + nh, n + 1))
        A[:nl, :n] = J[lo_rows]
        A[:nl, n] = 1.0
        A[nl:, :n] = J[up_rows]
        A[nl:, n] = -1.0
        bl = np.empty(n + 1 + nl + nh)
        bu = np.empty_like(bl)
        bl[:n], bu[:n] = lb_d, ub_d
        bl[n], bu[n] = 0.0, _BIG
        bl[n + 1:n + 1 + nl] = -gap_lo[lo_rows]  # lbg - g, exactly (IEEE negation)
        bu[n + 1:n + 1 + nl] = _BIG
        bl[n + 1 + nl:] = -_BIG
        bu[n + 1 + nl:] = gap_up[up_rows]

        warm = {}
        if mu_prev is not None:
            # the last QP's active rows as DAQP's starting working set (by multiplier sign)
            ds = np.zeros(n + 1 + nl + nh)
            ds[n + 1:n + 1 + nl] = np.minimum(mu_prev[lo_rows], 0.0)
            ds[n + 1 + nl:] = np.maximum(mu_prev[up_rows], 0.0)
            if np.any(ds):
                warm["dual_start"] = ds

        feasible = _AnswerCheck(A, bl, bu, n + 1)
        fq = np.empty(n + 1)  # DAQP reads its arguments only (checked: none is changed)
        fq[:n] = grad

        def solve(rho):
            fq[n] = rho
            # SQPSettings.t_reg_with_rho: the curvature in proportion to rho, off by default
            Hq[n, n] = cfg.t_reg * (max(1.0, rho) if cfg.t_reg_with_rho else 1.0)
            z, info, flag = checked_qp(Hq, fq, A, bu, bl, feasible, cfg.qp_primal_tol, warm)
            if z is None:  # an honest failure (the trust region's to handle), or refused
                self.qp_rejected += flag == REFUSED
                self.last_qp_flag = flag
                return None
            lam = np.asarray(info["lam"])[n + 1:]
            mu = np.zeros(self.m)
            mu[lo_rows] += lam[:nl]  # rows are unique within each set
            mu[up_rows] += lam[nl:]
            d, t = z[:n], max(0.0, float(z[n]))
            # the model of the merit function (the QP's t_reg term is only a regulariser)
            model = float(grad @ d + 0.5 * d @ H @ d) + rho * t
            return d, t, mu, model

        return solve

    # ------------------------------------------------------------------ solve
    @single_threaded()  # small matrices: OpenBLAS's threads only wait (strongarm._blas)
    def solve(self, x0, p, lbx, ubx, lbg, ubg, lam_g0=None, warm: bool = False
              ) -> SQPResult:
        """Solve from ``x0`` (``warm``: near a solution, so start with a small region).

        Long because it is the one iteration loop of the method (steering, the penalty
        update, the second-order correction, the region update and the stopping tests all
        read and change the same iterate, region and penalty). The numpy between its
        compiled calls (CasADi's functions, DAQP, LAPACK) is about two thirds of its time
        (docs/benchmarks/per_start.md): what a compiled loop would save.
        """
        t_start = time.perf_counter()
        cfg = self.settings
        lbx = np.asarray(lbx, float)
        ubx = np.asarray(ubx, float)
        lbg = np.asarray(lbg, float)
        ubg = np.asarray(ubg, float)
        x = np.clip(np.asarray(x0, float).ravel(), lbx, ubx)
        lo_bound = np.where(np.isfinite(lbg), lbg, -np.inf)  # the QP's rows: finite sides
        up_bound = np.where(np.isfinite(ubg), ubg, np.inf)
        mu = np.zeros(self.m) if lam_g0 is None else np.asarray(lam_g0, float).ravel()
        delta, rho = (cfg.warm_delta if warm else cfg.delta0), cfg.rho0
        f, grad, g, J = (np.asarray(a, float) for a in self._first(x, p))
        f, grad, g = float(f.item()), grad.ravel(), g.ravel()
        viol = self._violation(g, lbg, ubg)
        status, success = "maximum iterations", False
        it = 0
        history = [(viol, f)]  # violation and objective at each iterate: infeasible stall
        # the best feasible iterate, returned if the method stops elsewhere without success
        best = (f, x.copy(), mu.copy(), viol) if viol <= self.constr_viol_tol else None
        local = False
        moves, h_at = 0, None  # accepted steps; (moves, local) of the convexified H
        while it < self.max_iter:
            it += 1
            check_interrupt()  # one that CasADi or DAQP swallowed in the last iteration
            if expired():  # the request's time limit (strongarm._deadline)
                status = "time limit"
                break
            if h_at != (moves, local):  # else x, mu and J are those of the last H
                H = self._convexify(self._hess(x, p, mu), *((J, mu) if local else ()))
                h_at = (moves, local)
            step_box = self._step_box(x, lbx, ubx, delta, J)
            qp = self._subproblem(H, grad, g, J, lo_bound, up_bound, step_box, mu)
            sol = qp(rho)
            if sol is None:
                status = f"QP failure {self.last_qp_flag}"
                break
            d, t, mu_qp, model = sol
            local = t <= _T_TOL and viol < 1e-2
            if t > _T_TOL and viol - t < 0.3 * viol:
                # Steering (Byrd, Nocedal & Waltz 2008): the step must reduce the
                # linearised violation by a fair share of what the trust region allows.
                # (A step that removes 30 % of the violation passes whatever the best
                # is, so the best is computed only when needed.)
                feas = qp(cfg.rho_max)
                # the least linearised violation: unknown when that QP failed or its answer
                # was refused; the current one then (no steering), as 0 would raise rho on
                # a guess (on T3 that cost 28 % more iterations at the same optimum)
                t_best = feas[1] if feas is not None else t
                for _ in range(8):
                    if t <= 1e-12 + t_best or viol - t >= 0.3 * (viol - t_best):
                        break
                    if rho >= cfg.rho_max:
                        break
                    rho = min(cfg.rho_max, 10.0 * rho)
                    retry = qp(rho)
                    if retry is None:  # keep the last good subproblem solution
                        break
                    d, t, mu_qp, model = retry
            elif t <= _T_TOL:
                # exact penalty: rho above the l1 norm of the multipliers
                need = 1.2 * float(np.abs(mu_qp).sum())
                if need > rho:
                    rho = min(cfg.rho_max, max(need, 2.0 * rho))
            step = float(np.max(np.abs(d) / self.step_scale)) if d.size else 0.0
            inside = step < 0.99 * delta  # the trust region does not limit the step
            if viol <= self.constr_viol_tol and t <= _T_TOL and step <= self.tol and inside:
                status, success = "converged", True
                mu = mu_qp
                break
            phi = f + rho * viol
            pred = phi - (f + model)
            if (viol <= self.constr_viol_tol and (inside or delta >= 1e-6)
                    and pred <= cfg.tol_pred * (1.0 + abs(f))):
                # Feasible and the model promises (relatively) less than tol_pred from a
                # step that the region does not cut short, or from a region of at least
                # 1e-6 (the reduced gradient is then below ~1e-3): done. Near-flat
                # directions otherwise cost many tiny trust-region steps.
                status, success = "converged (predicted decrease below tolerance)", True
                mu = mu_qp
                break
            if pred <= 1e-16 * max(1.0, abs(phi)):
                if viol <= self.constr_viol_tol:
                    status, success = "converged (no predicted decrease)", True
                    mu = mu_qp
                    break
                if rho >= cfg.rho_max:
                    status = "stationary point of the violation"
                    break
                rho = min(cfg.rho_max, 10.0 * rho)  # weigh feasibility more and retry
                continue
            x_try = x + d
            if self._trial_first:  # g and its Jacobian at once: kept if the step is taken
                at_try = [np.asarray(a, float) for a in self._first(x_try, p)]
                f_new, g_new = float(at_try[0].item()), at_try[2].ravel()
            else:
                at_try = None
                f_new, g_new = (np.asarray(a, float) for a in self._values(x_try, p))
                f_new, g_new = float(f_new.item()), g_new.ravel()
            v_new = self._violation(g_new, lbg, ubg)
            ratio = (phi - (f_new + rho * v_new)) / pred
            if ratio < 0.1 and viol < 1e-2:
                # second-order correction: same QP with the constraints re-linearised at
                # x + d (removes the Maratos effect near a feasible point)
                sol2 = self._subproblem(H, grad, g_new - J @ d, J, lo_bound, up_bound,
                                        step_box)(rho)
                if sol2 is not None:
                    d2 = sol2[0]
                    f2, g2 = (np.asarray(a, float) for a in self._values(x + d2, p))
                    f2, g2 = float(f2.item()), g2.ravel()
                    v2 = self._violation(g2, lbg, ubg)
                    ratio2 = (phi - (f2 + rho * v2)) / pred
                    if ratio2 >= 0.1:
                        ratio, x_try, f_new, g_new, v_new = ratio2, x + d2, f2, g2, v2
                        at_try = None
            if self.verbose:
                print(f"{it:4d} f={f:.8g} viol={viol:.2e} t={t:.2e} rho={rho:.0e} "
                      f"radius={delta:.2e} step={step:.2e} ratio={ratio:.3f} pred={pred:.2e}")
            if ratio >= 0.1:
                x = np.clip(x_try, lbx, ubx)
                mu = mu_qp
                moves += 1
                if at_try is None or not np.array_equal(x, x_try):  # else evaluated there
                    at_try = [np.asarray(a, float) for a in self._first(x, p)]
                f, grad, g, J = at_try
                f, grad, g = float(f.item()), grad.ravel(), g.ravel()
                viol = self._violation(g, lbg, ubg)
                if viol <= self.constr_viol_tol and (best is None or f < best[0]):
                    best = (f, x.copy(), mu.copy(), viol)
                if ratio >= cfg.expand_ratio and step >= 0.99 * delta:
                    delta = min(2.0 * delta, 1e3)
                elif (cfg.creep_ratio is not None and ratio >= cfg.creep_ratio
                      and step >= 0.99 * delta):
                    delta = min(1.5 * delta, 1e3)
            else:
                delta = 0.25 * min(delta, step)
                if delta < 1e-12:
                    status = "trust region collapsed"
                    break
            history.append((viol, f))
            if self.monitor is not None:  # where the iteration is (strongarm.progress)
                self.monitor(it, viol, f)
            k = cfg.flat_iterations
            if (k is not None and viol <= self.constr_viol_tol and len(history) > k
                    and history[-1 - k][0] <= self.constr_viol_tol
                    and f > history[-1 - k][1] - cfg.flat_decrease * (1.0 + abs(f))):
                status, success = "converged (objective flat)", True
                break
            window = cfg.stall_iterations
            if (viol > self.constr_viol_tol and len(history) > window
                    and viol > (1.0 - cfg.stall_decrease) * history[-1 - window][0]
                    and f > history[-1 - window][1] - cfg.stall_decrease
                    * max(1.0, abs(f))):
                status = "stalled while infeasible"
                break
        if not success and best is not None and np.all(np.isfinite(best[1])):
            # e.g. a degenerate problem (the effort objective) that crept along the
            # boundary until the stall rule fired: the feasible point it passed is kept
            status = f"best feasible iterate kept ({status})"
            success, (f, x, mu, viol) = True, best
        success = success and bool(np.all(np.isfinite(x)))
        return SQPResult(x, mu, success, status, it, time.perf_counter() - t_start, viol, rho)
