"""NLP solvers behind one call: strongarm's SQP (default), IPOPT, CasADi's SQP method.

:class:`NLPSolver` wraps strongarm's trust-region SQP (:mod:`strongarm.nlp.sqp`, the default),
IPOPT, or CasADi's own SQP method, built once per problem; exact first and second
derivatives come from CasADi in every case.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .._interrupt import watching
from .problem import TrajectoryProblem
from .sqp import ElasticSQP, SQPSettings

METHODS = ("sqp", "ipopt", "casadi-sqp")


@dataclass(frozen=True)
class SolverOptions:
    """Options of :class:`NLPSolver`.

    Attributes
    ----------
    method : {"sqp", "ipopt", "casadi-sqp"}
        ``"sqp"``: :class:`strongarm.nlp.sqp.ElasticSQP` (dense elastic trust-region SQP with
        DAQP subproblems); ``"ipopt"``: IPOPT with MUMPS; ``"casadi-sqp"``: CasADi's
        ``sqpmethod`` with qpOASES (kept for comparison: it fails from random guesses).
    max_iter : int
        Iteration cap per NLP solve.
    tol : float
        Optimality tolerance: IPOPT's ``tol``; CasADi sqpmethod's ``tol_du``; for
        ``"sqp"`` the step-length tolerance (see :class:`strongarm.nlp.sqp.ElasticSQP`).
    constr_viol_tol : float
        Constraint violation tolerance on the scaled constraints (fraction of a limit).
    jit : bool
        Compile the NLP functions with the system C compiler (faster iterations, a few
        seconds to build).
    """

    method: str = "sqp"
    max_iter: int = 300
    tol: float = 1e-8
    constr_viol_tol: float = 1e-9
    jit: bool = False

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"solver method must be one of {METHODS}, got {self.method!r}")
        if int(self.max_iter) != self.max_iter or self.max_iter < 1:
            raise ValueError(f"max_iter must be an integer >= 1, got {self.max_iter}")


@dataclass
class RawSolution:
    x: np.ndarray
    converged: bool
    status: str
    iterations: int
    wall_time_s: float
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None


class NLPSolver:
    """A CasADi NLP solver for a :class:`~strongarm.nlp.problem.TrajectoryProblem`."""

    def __init__(self, problem: TrajectoryProblem, options: SolverOptions | None = None):
        self.problem = problem
        self.options = opt = options or SolverOptions()
        common: dict = {"print_time": False}
        if opt.jit:
            common |= {"jit": True, "compiler": "shell",
                       "jit_options": {"flags": ["-O1"], "verbose": False}}
        else:
            common["expand"] = True
        self._sqp = None
        if opt.method == "sqp":
            # linear objectives: the point-by-point (compiled) functions; else CasADi's
            linear = problem.options.objective in ("time", "effort", "payload")
            funcs = problem.pointwise() if linear else problem.nlp()
            # rows measured on meshes (a URDF arm's scene) are only piecewise smooth
            settings = SQPSettings(creep_ratio=0.4, flat_iterations=10) \
                if problem.external_constraints else None
            self._sqp = ElasticSQP(funcs, max_iter=opt.max_iter, tol=opt.tol,
                                   constr_viol_tol=opt.constr_viol_tol, settings=settings)
        elif opt.method == "ipopt":
            settings = common | {
                "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": opt.max_iter,
                "ipopt.tol": opt.tol, "ipopt.constr_viol_tol": opt.constr_viol_tol,
                "ipopt.mu_strategy": "adaptive"}
            self._solver = ca.nlpsol("strongarm_ipopt", "ipopt", problem.nlp(), settings)
        else:
            settings = common | {
                "qpsol": "qpoases",
                "qpsol_options": {"printLevel": "none", "error_on_fail": False,
                                  "sparse": False},
                "hessian_approximation": "exact", "convexify_strategy": "eigen-clip",
                "max_iter": opt.max_iter, "tol_pr": opt.constr_viol_tol, "tol_du": opt.tol,
                "print_header": False, "print_iteration": False, "print_status": False,
                "error_on_fail": False}
            self._solver = ca.nlpsol("strongarm_sqp", "sqpmethod", problem.nlp(), settings)

    def monitor(self, fn) -> None:
        """Call ``fn(iteration, worst violation, objective)`` at each SQP iteration (None:
        stop); the other methods report nothing."""
        if self._sqp is not None:
            self._sqp.monitor = fn

    @property
    def warm_starts_duals(self) -> bool:
        """Whether passing the previous multipliers helps (the SQP's Hessian uses them)."""
        return self._sqp is not None

    def __call__(self, x0: np.ndarray, params: np.ndarray, lam_x0=None, lam_g0=None
                 ) -> RawSolution:
        pb = self.problem
        if self._sqp is not None:
            r = self._sqp.solve(x0, params, pb.lbx, pb.ubx, pb.lbg, pb.ubg, lam_g0=lam_g0,
                                warm=lam_g0 is not None)
            return RawSolution(r.x, r.success, r.status, r.iterations, r.wall_time_s,
                               None, r.lam_g)
        args = {"x0": x0, "p": params, "lbx": pb.lbx, "ubx": pb.ubx, "lbg": pb.lbg,
                "ubg": pb.ubg}
        if lam_x0 is not None:
            args["lam_x0"] = lam_x0
        if lam_g0 is not None:
            args["lam_g0"] = lam_g0
        t0 = time.perf_counter()
        try:
            with watching():  # IPOPT swallows Ctrl-C: raised here, not a failed start
                sol = self._solver(**args)
        except RuntimeError as err:  # the SQP's QP solver can throw on a bad subproblem
            return RawSolution(np.asarray(x0, float), False, f"error: {err}".splitlines()[0],
                               0, time.perf_counter() - t0)
        wall = time.perf_counter() - t0
        try:
            st = self._solver.stats()
            status = str(st.get("return_status", "unknown"))
            converged = bool(st.get("success", False))
            nit = int(st.get("iter_count", 0))
        except RuntimeError:  # CasADi's SQP cannot always report stats after a QP failure
            status, converged, nit = "unknown", False, 0
        x = np.asarray(sol["x"], dtype=float).ravel()
        return RawSolution(x, converged and bool(np.all(np.isfinite(x))), status, nit, wall,
                           np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
