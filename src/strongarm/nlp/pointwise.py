"""The trajectory NLP evaluated point by point: what strongarm's SQP and checks call.

Every torque (and velocity, acceleration, ...) constraint of the NLP is one small
function ``c(x, rows)`` of one sample point, where ``rows`` are the spline rows of that
point's normalised time (:meth:`strongarm.nlp.problem.TrajectoryProblem._point_rows`). This
module evaluates the NLP's ``g``, its Jacobian and the Hessian of its Lagrangian from
that function *mapped over points* and compiled to machine code
(:mod:`strongarm.nlp.compiled`), then puts the rows together with numpy. It is the same
NLP as :meth:`~strongarm.nlp.problem.TrajectoryProblem.nlp` (a test checks every output
against CasADi's own functions of it), only cheaper to evaluate:

* the fixed points (N evenly spaced ones and the knots) and the refinement slots are
  one mapped call of a compiled function that returns ``c`` and ``dc/dx``;
* the few remaining rows (jerk, boundary accelerations) are a small CasADi function;
* the Hessian of the Lagrangian sums point Hessians over the points that carry a
  multiplier only (at an SQP iterate, about as many as there are variables);
* :meth:`PointwiseNLP.values_at` evaluates the point constraints at any times, in
  compiled chunks (the checks between points, :mod:`strongarm.certify.verification`);
* rows measured outside CasADi (a URDF arm's clearance: exact mesh distances,
  :class:`strongarm.nlp.constraints.clearance.MeshClearance`) follow each point's
  compiled rows; they depend on x through q only, and q is affine in x at a point
  (``q = A x + b``, A and b from the point's spline rows), so their Jacobian is their
  q-gradient times A. A point whose q does not depend on x (t = 0 and T) gets in-bounds
  constants there, as an unused refinement slot does: the postures themselves are
  checked before any solve.

The compiled functions hold the robot, payload, limits, splines and options, not the
task (its boundary values are inputs): a problem whose :func:`point_key` (a hash of the
serialized point function) equals an earlier one's reuses that one's functions, kept in
this process or recorded beside their library on disk, without differentiating or
writing C again (:func:`strongarm.nlp.compiled.compile_keyed`; 1.0 s -> 0.03 s for a
7-joint arm in a scene).

Only the linear objectives are evaluated here (time, ``f = T``, and effort, ``f = s``);
the SQP falls back to CasADi's functions of the whole NLP for the energy objectives.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import casadi as ca
import numpy as np

from . import compiled
from ._casadi import Buffered
from .compiled import compile_keyed


def _mapped(name: str, fn: ca.Function, count: int) -> ca.Function:
    """``fn`` over ``count`` points (the rows input: one column per point; the others shared)."""
    x = ca.MX.sym("x", fn.sparsity_in(0).shape)
    rows = ca.MX.sym("rows", fn.sparsity_in(1).shape[0], count)
    ks, sh = ca.MX.sym("torque_scale"), ca.MX.sym("shrink")
    out = fn.map(count)(x, rows, ks, sh)
    return ca.Function(name, [x, rows, ks, sh], list(out) if isinstance(out, tuple) else [out])


def _derivatives(pb, c, xs, rs, w):
    """dc/dx and the Hessian of w.c. Rows past ``pb.n_plain_rows`` (clearance) depend on x
    only through the positions q, which are linear in x: their Jacobian is taken in q (a
    handful of joints instead of every knot) and mapped with the constant dq/dx. Their
    curvature is left out of the Hessian (an SQP step still sees them to first order;
    their second derivatives would be most of the compiled code)."""
    n_plain = getattr(pb, "n_plain_rows", c.shape[0])
    if n_plain == c.shape[0]:
        return ca.jacobian(c, xs), ca.hessian(ca.dot(w, c), xs)[0]
    q = pb._q_point(xs, rs)
    Q = ca.jacobian(q, xs)
    qs = ca.SX.sym("q", q.shape[0])
    d = ca.vertcat(*[e.q_function(qs) for e in pb.extra_constraints])
    jq = ca.Function("jq", [qs], [ca.jacobian(d, qs)])
    plain, wp = c[:n_plain], w[:n_plain]
    jac = ca.vertcat(ca.jacobian(plain, xs), ca.mtimes(jq(q), Q))
    return jac, ca.hessian(ca.dot(wp, plain), xs)[0]


def _code_digest() -> bytes | None:
    """A hash of the code that turns the point function into the compiled functions
    (this module and :mod:`strongarm.nlp.compiled`), read as they are imported: an edit
    gives other keys. None when the files cannot be read (no reuse)."""
    try:
        h = hashlib.sha256()
        for path in (Path(__file__), Path(compiled.__file__)):
            h.update(path.read_bytes())
    except (OSError, TypeError):
        return None
    return h.digest()


_CODE = _code_digest()


def point_key(pb, n_points: int, chunks: tuple[int, ...], hess_chunk: int) -> str | None:
    """An exact key of the compiled point functions of problem ``pb``: equal keys, equal
    functions (None when it cannot be had: no reuse).

    The functions are derived (:func:`_derivatives`, ``PointwiseNLP._point_functions``)
    from the problem's SX point function ``c(x, rows, torque_scale, shrink)`` only, plus,
    with clearance rows, its positions ``q(x, rows)`` and their rows ``d(q)``; CasADi's
    serialization of an SX function is its instructions and its constants bit for bit,
    so it holds everything the robot, payload, limits, splines and options put in them,
    and nothing of the task (its boundary values are inputs). The key hashes those
    serializations, the point counts, CasADi's version and this code.
    """
    if _CODE is None:
        return None
    try:
        h = hashlib.sha256(_CODE)
        parts = [ca.__version__, repr((n_points, tuple(chunks), hess_chunk, pb.n_x,
                                       pb.n_params_per_slot, pb.n_plain_rows,
                                       pb.n_symbolic_rows)), pb._c_point.serialize()]
        if pb.n_plain_rows != pb.n_symbolic_rows:  # _derivatives' rows in q
            qs = ca.SX.sym("q", pb._q_point.size1_out(0))
            d = ca.vertcat(*[e.q_function(qs) for e in pb.extra_constraints])
            parts += [pb._q_point.serialize(), ca.Function("d", [qs], [d]).serialize()]
        for part in parts:
            data = part.encode("utf-8", "surrogateescape")
            h.update(len(data).to_bytes(8, "little"))
            h.update(data)
    except (OSError, RuntimeError, AttributeError, TypeError):
        return None
    return h.hexdigest()


class PointwiseNLP:
    """Point-by-point evaluation of a :class:`~strongarm.nlp.problem.TrajectoryProblem`.

    Parameters
    ----------
    problem : TrajectoryProblem
    compile : bool
        Compile the point functions to machine code (see :mod:`strongarm.nlp.compiled`);
        False: CasADi's VM (same values).
    reuse : bool
        Reuse the functions of an earlier problem with the same :attr:`key` (this
        process's, or a library another process recorded for it); False: build them
        afresh (the same functions, slower).

    Attributes
    ----------
    n, m : int
        Number of variables and of rows of g.
    compiled : bool
        Whether the point functions run as compiled code.
    key : str or None
        The exact key of the point functions (:func:`point_key`): the problems of one
        robot, payload, limits, splines and options share it, whatever their task. None
        without ``reuse``.
    functions : dict of str to casadi.Function
        The mapped point functions by name (shared by the problems of one key).
    """

    CHUNKS = (32, 512)  # points per compiled call in values_at: few, many
    HESS_CHUNK = 16  # points per call of the summed point-Hessian function

    def __init__(self, problem, compile: bool = True, reuse: bool = True):
        pb = self.problem = problem
        x, p, rest = pb._point_symbols[4:]
        self.n, self.m = pb.n_x, pb.lbg.size
        self.n_pc = len(pb.point_kinds)
        self.n_sym = pb.n_symbolic_rows  # rows of the compiled point functions
        self.external = list(pb.external_constraints)
        self.n_ext = self.n_pc - self.n_sym
        self.n_base, self.n_slots = pb.sample_s.size, pb.options.refine_slots
        self.slot_size = pb.n_params_per_slot
        n_points = self.n_base + self.n_slots  # the NLP's points: fixed ones, then slots
        self.key = point_key(pb, n_points, self.CHUNKS, self.HESS_CHUNK) if reuse else None
        fns, self.compiled = compile_keyed(
            self.key, lambda: self._point_functions(n_points), "strongarm_points", compile,
            lambda found: self._matches(found, n_points))
        self.functions = fns  # by name; shared with the problems of the same key
        self._fn = {name: Buffered(fn) for name, fn in fns.items()}
        self.n_rest = rest.shape[0]
        self.rest_from = (self.n_base + self.n_slots) * self.n_pc
        if self.n_rest:
            mu_rest = ca.MX.sym("mu_rest", self.n_rest)
            self._rest_vj = Buffered(ca.Function(
                "rest_vj", [x, p], [rest, ca.densify(ca.jacobian(rest, x))]).expand())
            self._rest_v = Buffered(ca.Function("rest_v", [x, p], [rest]).expand())
            # a linear f contributes no curvature: the rest rows' term is the whole of it
            self._hess_rest = Buffered(ca.Function(
                "hess_rest", [x, p, mu_rest],
                [ca.densify(ca.hessian(ca.dot(mu_rest, rest), x)[0])]).expand())
        # rows of every NLP point, one column each: the fixed points', then the slots'
        # (rewritten from p at each call); column-major, as CasADi reads them
        self._rows = np.zeros((self.slot_size, n_points), order="F")
        self._rows[:, :self.n_base] = pb._base_rows
        self._hess_rows = np.zeros((self.slot_size, self.HESS_CHUNK), order="F")
        self._hess_w = np.zeros((self.n_sym, self.HESS_CHUNK), order="F")
        # ... which the compiled functions read where they are (no copy per call)
        self._fn["vj_points"].bind(1, self._rows)
        self._fn["v_points"].bind(1, self._rows)
        self._fn["hess_chunk"].bind(1, self._hess_rows)
        self._fn["hess_chunk"].bind(4, self._hess_w)
        # index of x that is the (linear) objective: T, or the effort's limit scale
        obj = pb.objective_part
        self.objective_index = obj.index(pb) if obj.linear else None
        self.objective_sign = obj.sign
        self._centre = pb._slot_centre
        # the SQP may evaluate trial points with first(): its g is bitwise values' (the same
        # compiled rows: 800 of 800 random points on T1-T4, 200 of 200 with the effort
        # objective or jerk and torque-rate rows), the Jacobian comes cheap; not
        # with rows measured on meshes, whose gradients cost more than their values
        self.first_for_trials = not self.n_ext
        self._affine_base = self._affine(pb._base_rows) if self.n_ext else None

    def _point_functions(self, n_points: int) -> list[ca.Function]:
        """The point functions of the problem, mapped: what is compiled (see the module)."""
        pb = self.problem
        xs, rs, ks, sh = pb._point_symbols[:4]
        c = ca.densify(pb._c_point(xs, rs, ks, sh))  # Buffered reads dense outputs
        pt_v = ca.Function("pt_v", [xs, rs, ks, sh], [c])
        w = ca.SX.sym("w", self.n_sym)
        jac, hess_w = _derivatives(pb, c, xs, rs, w)
        pt_vj = ca.Function("pt_vj", [xs, rs, ks, sh], [c, ca.densify(jac)])
        pt_h = ca.Function("pt_h", [xs, rs, ks, sh, w], [ca.densify(hess_w)])
        # the Hessians of HESS_CHUNK points, summed (x and the scales shared)
        hx, hks, hsh = ca.MX.sym("x", self.n), ca.MX.sym("torque_scale"), ca.MX.sym("shrink")
        hr = ca.MX.sym("rows", self.slot_size, self.HESS_CHUNK)
        hw = ca.MX.sym("w", self.n_sym, self.HESS_CHUNK)
        hsum = pt_h.map("pt_h_sum", "serial", self.HESS_CHUNK, [0, 2, 3], [0])
        hess = ca.Function("hess_chunk", [hx, hr, hks, hsh, hw], [hsum(hx, hr, hks, hsh, hw)])
        return [_mapped("vj_points", pt_vj, n_points), _mapped("v_points", pt_v, n_points),
                *(_mapped(f"v_chunk{k}", pt_v, k) for k in self.CHUNKS), hess]

    def _matches(self, fns: dict[str, ca.Function], n_points: int) -> bool:
        """Whether functions found by key (a library on disk) are this problem's: their
        names and shapes, and the values of the smaller chunk at random points against
        CasADi's VM. Only a second guard: the key is exact."""
        n, m, s, k = self.n, self.n_sym, self.slot_size, self.CHUNKS[0]
        scalar = [(1, 1), (1, 1)]
        shapes = {"vj_points": ([(n, 1), (s, n_points), *scalar], [(m, n_points),
                                                                   (m, n * n_points)]),
                  "v_points": ([(n, 1), (s, n_points), *scalar], [(m, n_points)]),
                  "hess_chunk": ([(n, 1), (s, self.HESS_CHUNK), *scalar,
                                  (m, self.HESS_CHUNK)], [(n, n)])}
        shapes.update({f"v_chunk{c}": ([(n, 1), (s, c), *scalar], [(m, c)])
                       for c in self.CHUNKS})
        if set(fns) != set(shapes):
            return False
        for name, (ins, outs) in shapes.items():
            f = fns[name]
            if ([f.sparsity_in(i).shape for i in range(f.n_in())] != ins
                    or [f.sparsity_out(i).shape for i in range(f.n_out())] != outs):
                return False
        pb, rng = self.problem, np.random.default_rng(40)
        x = rng.uniform(-1.0, 1.0, n)
        x[pb.t_index:] = rng.uniform(0.5, 2.0, n - pb.t_index)  # T and the scales > 0
        rows = pb._point_rows(rng.uniform(0.0, 1.0, k)).T
        ks, sh = rng.uniform(0.8, 1.5), rng.uniform(0.9, 1.0)
        mine = np.asarray(fns[f"v_chunk{k}"](x, rows, ks, sh))
        ref = np.asarray(pb._c_point.map(k)(x, rows, ks, sh))
        return bool(np.allclose(mine, ref, rtol=1e-9, atol=1e-9 * (1.0 + np.abs(ref).max()),
                                equal_nan=True))

    # ------------------------------------------------------------------ external rows
    def _affine(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A (K, dof, n), b (K, dof) of q = A x + b at the points of ``rows`` (one column
        each), and which of them have a q that moves with x. Read off the spline rows:
        joint j's q is ``r . [q0, knots, qT, T qd0, T qdT]`` (see the problem's _v_expr),
        so its knots' columns are the rows' middle entries, T's the boundary velocities'
        (a test checks it against CasADi's Jacobian of q)."""
        pb, count = self.problem, rows.shape[1]
        A = np.zeros((count, pb.robot.dof, self.n))
        b = np.zeros((count, pb.robot.dof))
        task = pb.task
        i = col = 0
        for j, (basis, nk) in enumerate(zip(pb.bases, pb.n_knots, strict=True)):
            m = basis.n + 3
            r0 = rows[i:i + m]
            A[:, j, col:col + nk] = r0[1:nk + 1].T
            A[:, j, pb.t_index] = (r0[nk + 2] * task.start_velocity[j]
                                   + r0[nk + 3] * task.end_velocity[j])
            b[:, j] = r0[0] * task.start_position[j]
            if getattr(pb, "free_end", False):  # the end posture is variable j after the knots
                A[:, j, pb.end_index + j] = r0[nk + 1]
            else:
                b[:, j] += r0[nk + 1] * task.end_position[j]
            i += 3 * m
            col += nk
        return A, b, np.abs(A).reshape(count, -1).max(axis=1) > 1e-12

    def _external(self, x: np.ndarray, affine, shrink: float, gradient: bool,
                  fixed_constant: bool):
        """Values (K, n_ext) of the external rows and, with ``gradient``, their Jacobian
        (K, n_ext, n). ``fixed_constant``: points whose q does not move get in-bounds
        constants (the NLP), else their true values (the checks)."""
        A, b, moves = affine
        # the NLP's points whose q cannot move (t = 0 and T, unused slots) are constants:
        # not measured
        idx = np.flatnonzero(moves) if fixed_constant else np.arange(A.shape[0])
        Q = np.einsum("kdn,n->kd", A[idx], x) + b[idx]
        vals, jacs = [], []
        for e in self.external:
            out = e.evaluate(Q, shrink, gradient)
            d, G = out if gradient else (out, None)
            vals.append(d)
            if gradient:
                jacs.append(np.einsum("krd,kdn->krn", G, A[idx]))
        v = np.tile(self._centre[self.n_sym:], (A.shape[0], 1))
        v[idx] = np.concatenate(vals, axis=1)
        J = None
        if gradient:
            J = np.zeros((A.shape[0], self.n_ext, self.n))
            J[idx] = np.concatenate(jacs, axis=1)
        return v, J

    def _point_affine(self, p: np.ndarray):
        """The affine maps of every NLP point (the fixed ones cached, the slots' from p)."""
        A, b, mv = self._affine_base
        if not self.n_slots:
            return A, b, mv
        rows, on = self._slots(p)
        As, bs, ms = self._affine(rows)
        return (np.concatenate([A, As]), np.concatenate([b, bs]),
                np.concatenate([mv, ms & (on > 0.5)]))

    def _with_external(self, c: np.ndarray, x, p, jac=None):
        """The compiled rows ``c`` (n_sym, P) and their Jacobian (P, n_sym, n) with the
        external rows after each point's: (n_pc, P) and (P, n_pc, n)."""
        if not self.n_ext:
            return c, jac
        v, J = self._external(x, self._point_affine(p), p[1], jac is not None, True)
        c = np.concatenate([c, v.T], axis=0)
        if jac is not None:
            jac = np.concatenate([jac, J], axis=1)
        return c, jac

    # ------------------------------------------------------------------ layout
    def _slots(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows (slot_size, R) of the refinement slots and their on/off flags (R,)."""
        r, m = self.n_slots, self.slot_size
        return p[2:2 + r * m].reshape(r, m).T, p[2 + r * m:2 + r * m + r]

    def _per_point(self, jac: np.ndarray, count: int) -> np.ndarray:
        # the map returns [dc_1/dx, dc_2/dx, ...] side by side: (count, n_sym, n)
        return jac.reshape(self.n_sym, count, self.n).transpose(1, 0, 2)

    # ------------------------------------------------------------------ NLP functions
    def _linear_only(self) -> int:
        if self.objective_index is None:
            raise NotImplementedError(
                f"PointwiseNLP evaluates the time and effort objectives only, not "
                f"{self.problem.options.objective!r}: use the problem's nlp()")
        return self.objective_index

    def _nlp_rows(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Rows of every NLP point for parameters ``p``, and the slots' on/off flags."""
        if not self.n_slots:
            return self._rows, None
        rows, on = self._slots(p)
        self._rows[:, self.n_base:] = rows
        return self._rows, on

    def _mask_slots(self, c: np.ndarray, on: np.ndarray | None) -> np.ndarray:
        # an unused slot is a constant strictly inside the bounds (as in the NLP)
        if on is not None:
            c[:, self.n_base:] = (c[:, self.n_base:] * on
                                  + self._centre[:, None] * (1.0 - on))
        return c.ravel(order="F")

    def first(self, x: np.ndarray, p: np.ndarray):
        """``f, grad f, g, dg/dx`` at ``x`` (f = T, or the limit scale s)."""
        k = self._linear_only()
        p = np.asarray(p, float)
        rows, on = self._nlp_rows(p)
        g, J = np.empty(self.m), np.empty((self.m, self.n))
        c, jac = self._fn["vj_points"].views(x, rows, p[0], p[1])  # used before the next
        count = self.n_base + self.n_slots
        c, jac = self._with_external(np.asarray(c), x, p, self._per_point(jac, count))
        g[:self.rest_from] = self._mask_slots(c, on)
        J[:self.rest_from] = jac.reshape(-1, self.n)
        if on is not None:
            J[self.n_base * self.n_pc:self.rest_from] *= np.repeat(on, self.n_pc)[:, None]
        if self.n_rest:
            gr, jrest = self._rest_vj(x, p)
            g[self.rest_from:] = gr.ravel()
            J[self.rest_from:] = jrest
        grad = np.zeros(self.n)
        grad[k] = self.objective_sign
        return np.asarray(self.objective_sign * x[k], float), grad, g, J

    def values(self, x: np.ndarray, p: np.ndarray):
        """``f, g`` at ``x``."""
        k = self._linear_only()
        p = np.asarray(p, float)
        rows, on = self._nlp_rows(p)
        g = np.empty(self.m)
        c = self._fn["v_points"].views(x, rows, p[0], p[1])[0]
        c = self._with_external(c, x, p)[0]
        g[:self.rest_from] = self._mask_slots(c, on)
        if self.n_rest:
            g[self.rest_from:] = self._rest_v(x, p)[0].ravel()
        return np.asarray(self.objective_sign * x[k], float), g

    def hessian(self, x: np.ndarray, p: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """Exact Hessian of ``f + mu . g``, summed over the points with a multiplier
        (without the curvature of clearance rows, see :func:`_derivatives`)."""
        self._linear_only()
        p, mu = np.asarray(p, float), np.asarray(mu, float)
        if self.n_rest:
            H = self._hess_rest(x, p, mu[self.rest_from:])[0]
        else:  # f is linear: no term besides the points'
            H = np.zeros((self.n, self.n))
        rows, w = self.active_points(p, mu)
        k = self.HESS_CHUNK
        rbuf, wbuf = self._hess_rows, self._hess_w
        for i in range(0, w.shape[1], k):
            r_, w_ = rows[:, i:i + k], w[:, i:i + k]
            used = w_.shape[1]
            rbuf[:, :used], wbuf[:, :used] = r_, w_
            if used < k:  # pad with zero-weight copies of a real point
                rbuf[:, used:] = r_[:, :1]
                wbuf[:, used:] = 0.0
            H = H + self._fn["hess_chunk"].views(x, rbuf, p[0], p[1], wbuf)[0]
        return H

    def active_points(self, p: np.ndarray, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows (slot_size, K) and weights (n_pc, K) of the points with multipliers.

        ``p`` is the NLP parameter vector, ``mu`` the multipliers of every g row.
        """
        rows, on = self._nlp_rows(p)
        # one row per point, as in rows; the external rows carry no curvature
        w = mu[:self.rest_from].reshape(-1, self.n_pc)[:, :self.n_sym]
        if on is not None:
            w = w.copy()
            w[self.n_base:] *= on[:, None]  # an unused slot is a constant row
        act = np.flatnonzero(np.any(w != 0.0, axis=1))
        return rows[:, act], w[act].T

    # ------------------------------------------------------------------ checks
    def values_at(self, x: np.ndarray, rows: np.ndarray, torque_scale: float = 1.0,
                  shrink: float = 1.0) -> np.ndarray:
        """Point-constraint values at the points whose spline rows are the columns of
        ``rows`` (slot_size, K): an array (K, n_point_constraints)."""
        rows = np.asarray(rows, float)
        count = rows.shape[1]
        ch = next((k for k in self.CHUNKS if count <= k), self.CHUNKS[-1])
        fn = self._fn[f"v_chunk{ch}"]
        out = np.empty((count, self.n_pc))
        for i in range(0, count, ch):
            block = rows[:, i:i + ch]
            w = block.shape[1]
            if w < ch:  # pad with copies of a real point
                block = np.concatenate([block, np.repeat(block[:, :1], ch - w, axis=1)], axis=1)
            out[i:i + w, :self.n_sym] = fn(x, block, torque_scale, shrink)[0][:, :w].T
        if self.n_ext:
            out[:, self.n_sym:] = self._external(np.asarray(x, float), self._affine(rows),
                                                 shrink, False, False)[0]
        return out
