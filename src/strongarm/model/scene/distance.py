"""Signed distances between placed primitives as CasADi expressions.

:func:`distance_terms` returns a short list of expressions whose minimum is the signed
distance (m; negative: penetration depth) or a lower bound of it:

* exact where the distance is smooth or a minimum of smooth pieces -- sphere and
  capsule against a plane, a sphere or a capsule (the closest points of two segments,
  clamped; a capsule against a plane gives one term per end);
* a *conservative* smooth lower bound where it is not -- any pair with a box or a
  cylinder. For two convex sets, the separation along any unit direction n,
  ``min_A n.x - max_B n.y``, is at most their signed distance, with equality for the
  best n; the bound is the largest separation over candidate directions that contain
  the best one in the common cases (face normals, axes, edge-edge cross products, the
  direction from the closest point of a box or cylinder to a sphere centre or capsule
  end), each support function smoothed from above and the maximum smoothed from below.
  A candidate direction that may vanish is normalised softly and pays for it (see
  :func:`_support_term`), so the bound holds for every pose, in contact or not.

:func:`smooth_min` combines terms into one constraint row, never above their minimum.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .primitives import Placed

EPS_DIST = 1e-6  # m: sqrt(d^2 + eps^2) - eps keeps the segment distance smooth at 0
EPS_ABS = 1e-3  # |x| <= sqrt(x^2 + eps^2) in support functions (x: cosine, |n| <= 1)
ETA_MAX = 1e-4  # m: smooth maxima of candidate separations, from below
ETA_MIN = 5e-4  # m: smooth minimum of a pair's terms, from below
DELTA_POINT = 1e-4  # m: soft normalisation of directions between points
DELTA_AXIS = 1e-3  # soft normalisation of cross products of unit axes


# ---------------------------------------------------------------------- smooth pieces
def _sabs(x, eps=EPS_ABS):
    return ca.sqrt(x * x + eps * eps)  # >= |x|, by at most eps


def smooth_max_above(x, y, eta=ETA_MAX):
    """A smooth upper bound of max(x, y) (by at most ``eta``)."""
    return 0.5 * (x + y) + ca.sqrt(0.25 * (x - y) ** 2 + eta * eta)


def smooth_max_below(x, y, eta=ETA_MAX):
    """A smooth lower bound of max(x, y), exact at a tie and as |x - y| grows."""
    a = 0.5 * (x - y)
    return 0.5 * (x + y) + a * a / ca.sqrt(a * a + eta * eta)


def smooth_min(terms, eta=ETA_MIN):
    """A smooth lower bound of ``min(terms)``: pairwise ``(x + y)/2 - sqrt(((x - y)/2)^2 +
    eta^2)``, which is below the minimum by at most eta at a tie and tends to it as the
    terms separate.

    Parameters
    ----------
    terms : sequence of casadi.SX
        Scalar expressions.
    eta : float
        Smoothing length (m).
    """
    terms = list(terms)
    while len(terms) > 1:
        nxt = [0.5 * (x + y) - ca.sqrt(0.25 * (x - y) ** 2 + eta * eta)
               for x, y in zip(terms[::2], terms[1::2], strict=False)]
        if len(terms) % 2:
            nxt.append(terms[-1])
        terms = nxt
    return terms[0]


def _tree(terms, op):
    terms = list(terms)
    while len(terms) > 1:
        nxt = [op(x, y) for x, y in zip(terms[::2], terms[1::2], strict=False)]
        if len(terms) % 2:
            nxt.append(terms[-1])
        terms = nxt
    return terms[0]


# ---------------------------------------------------------------------- exact pieces
def _clamp01(x):
    return ca.fmin(ca.fmax(x, 0.0), 1.0)


def segment_distance(a1, b1, a2, b2, len1: float, len2: float):
    """Distance between segments a1-b1 and a2-b2 (lengths given: rigid bodies), exact,
    with sqrt(d^2 + eps^2) - eps (<= d by at most 1e-6 m) so it stays smooth at 0."""
    if len1 == 0 and len2 == 0:
        w = a1 - a2
    elif len1 == 0 or len2 == 0:
        p, a, b, e = (a1, a2, b2, len2) if len1 == 0 else (a2, a1, b1, len1)
        d = b - a
        t = _clamp01(ca.dot(p - a, d) / (e * e))
        w = p - (a + t * d)
    else:
        d1, d2, r = b1 - a1, b2 - a2, a1 - a2
        A, E = len1 * len1, len2 * len2  # |d1|^2, |d2|^2: constants
        B, C, F = ca.dot(d1, d2), ca.dot(d1, r), ca.dot(d2, r)
        denom = A * E - B * B  # >= 0; 0 for parallel segments
        s = ca.if_else(denom > 1e-12 * A * E,
                       _clamp01((B * F - C * E) / ca.fmax(denom, 1e-300)), 0.0)
        t = (B * s + F) / E
        s = ca.if_else(t < 0, _clamp01(-C / A), ca.if_else(t > 1, _clamp01((B - C) / A), s))
        t = _clamp01(t)
        w = (a1 + s * d1) - (a2 + t * d2)
    return ca.sqrt(ca.dot(w, w) + EPS_DIST ** 2) - EPS_DIST


def _round_terms(A: Placed, B: Placed) -> list:
    """Sphere/capsule against sphere/capsule: one exact term."""
    a1, b1 = A.ends()
    a2, b2 = B.ends()
    la = 0.0 if A.kind == "sphere" else 2 * A.dims[1]
    lb = 0.0 if B.kind == "sphere" else 2 * B.dims[1]
    return [segment_distance(a1, b1, a2, b2, la, lb) - A.dims[0] - B.dims[0]]


def _plane_terms(A: Placed, P: Placed) -> list:
    """Any primitive against the half-space below plane P: exact for spheres and
    capsules (one term per end), a tight lower bound for boxes and cylinders."""
    n = P.axis(2)
    o = ca.dot(n, P.p)
    if A.kind in ("sphere", "capsule"):
        ends = A.ends() if A.kind == "capsule" else (A.p,)
        return [ca.dot(n, e) - A.dims[0] - o for e in ends]
    return [ca.dot(n, A.p) - _width(A, n) - o]


# ---------------------------------------------------------------------- support functions
def _width(X: Placed, n):
    """A smooth upper bound of max over X of n.(x - c) for |n| <= 1: X is centrally
    symmetric, so this half width is the same for n and -n."""
    k, d = X.kind, X.dims
    if k == "sphere":
        return d[0] * ca.sqrt(ca.dot(n, n) + EPS_ABS ** 2)
    if k == "capsule":
        return d[1] * _sabs(ca.dot(n, X.axis(2))) + d[0] * ca.sqrt(ca.dot(n, n) + EPS_ABS ** 2)
    if k == "box":
        return sum(d[i] * _sabs(ca.dot(n, X.axis(i))) for i in range(3))
    if k == "cylinder":
        u = ca.dot(n, X.axis(2))
        return d[1] * _sabs(u) + d[0] * ca.sqrt(ca.dot(n, n) - u * u + EPS_ABS ** 2)
    raise ValueError(f"no support function for {k}")


def _abs_below(x, eta=ETA_MAX):
    return x * x / ca.sqrt(x * x + eta * eta)  # <= |x|, exact as |x| grows


def _support_term(A: Placed, B: Placed, v, delta: float | None, K: float):
    """A lower bound of the signed distance from the separation along +-v. Both bodies
    are centrally symmetric, so the better sign gives ``|n.(cA - cB)| - wA(n) - wB(n)``.
    ``delta=None``: v is a unit vector. Otherwise n = v / sqrt(|v|^2 + delta^2), |n| < 1,
    and the term subtracts (1 - |v|^2 / (|v|^2 + delta^2)) K, with K at least the overlap
    of A and B along any direction (the sum of their diameters): the separation along
    n/|n| times |n| is then never above the signed distance, whether they are apart or
    not."""
    if delta is None:
        n, pay = v, 0.0
    else:
        den = ca.dot(v, v) + delta * delta
        n, pay = v / ca.sqrt(den), (delta * delta / den) * K
    return _abs_below(ca.dot(n, A.p - B.p)) - _width(A, n) - _width(B, n) - pay


def _axes(X: Placed) -> list:
    """Edge directions: a box's axes, a cylinder's or capsule's axis, none for a sphere."""
    if X.kind == "box":
        return [X.axis(i) for i in range(3)]
    if X.kind in ("cylinder", "capsule"):
        return [X.axis(2)]
    return []


def _sp(x, eta=ETA_MAX):
    return 0.5 * (x + ca.sqrt(x * x + eta * eta))  # smooth max(x, 0) from above


def _sclamp(x, h, eta=ETA_MAX):
    """Smoothly clamp x to [-h, h] (any nearby point serves: only directions come of it)."""
    return x - _sp(x - h, eta) + _sp(-x - h, eta)


def _project(X: Placed, point):
    """Approximately the closest point of X's core (a box or cylinder itself, a capsule's
    segment, a sphere's centre) to ``point``."""
    if X.kind == "sphere":
        return X.p
    loc = ca.mtimes(X.R.T, point - X.p)
    d = X.dims
    if X.kind == "box":
        out = ca.vertcat(*[_sclamp(loc[i], d[i]) for i in range(3)])
    elif X.kind == "capsule":
        out = ca.vertcat(0.0, 0.0, _sclamp(loc[2], d[1]))
    else:  # cylinder
        rho = ca.sqrt(loc[0] ** 2 + loc[1] ** 2 + DELTA_POINT ** 2)
        shrink = 1.0 - _sp(rho - d[0]) / rho
        out = ca.vertcat(loc[0] * shrink, loc[1] * shrink, _sclamp(loc[2], d[1]))
    return ca.mtimes(X.R, out) + X.p


def _points(X: Placed) -> list:
    if X.kind == "capsule":
        return list(X.ends())
    return [X.p]


def _closest_pair(A: Placed, B: Placed, rounds: int = 3) -> list:
    """The direction between A's and B's cores after ``rounds`` alternating projections
    (they approach the closest points of two disjoint convex sets), and the centres'."""
    x = A.p
    for _ in range(rounds):
        y = _project(B, x)
        x = _project(A, y)
    return [x - y, A.p - B.p]


def _support_terms(A: Placed, B: Placed) -> list:
    """Pairs with a box or a cylinder: the smoothed largest separation over candidates."""
    K = 2.0 * (A.prim.radius() + B.prim.radius())
    cands = []
    for X in (A, B):
        if X.kind == "box":
            cands += [(ax, None) for ax in _axes(X)]
        elif X.kind == "cylinder":
            cands.append((X.axis(2), None))
    # from the closest point of one body's box/cylinder to the other's points, and
    # between the (approximately) closest points of the two
    if B.kind in ("box", "cylinder"):
        cands += [(e - _project(B, e), DELTA_POINT) for e in _points(A)]
    if A.kind in ("box", "cylinder"):
        cands += [(_project(A, e) - e, DELTA_POINT) for e in _points(B)]
    cands += [(v, DELTA_POINT) for v in _closest_pair(A, B)]
    for ea in _axes(A):
        for eb in _axes(B):
            cands.append((ca.cross(ea, eb), DELTA_AXIS))
    terms = [_support_term(A, B, v, delta, K) for v, delta in cands]
    return [_tree(terms, smooth_max_below)]


# ---------------------------------------------------------------------- entry points
def distance_terms(A: Placed, B: Placed) -> list:
    """Expressions whose minimum is the signed distance between A and B (m), or a
    lower bound of it where the distance is not smooth (see the module docstring).

    Parameters
    ----------
    A, B : Placed
        Placed primitives; a plane may be either.

    Returns
    -------
    list of casadi.SX
    """
    if A.kind == "plane" and B.kind == "plane":
        raise ValueError("two planes have no distance")
    if B.kind == "plane":
        return _plane_terms(A, B)
    if A.kind == "plane":
        return _plane_terms(B, A)
    round_ = ("sphere", "capsule")
    if A.kind in round_ and B.kind in round_:
        return _round_terms(A, B)
    return _support_terms(A, B)


def is_exact(kind_a: str, kind_b: str) -> bool:
    """Whether :func:`distance_terms` is exact for this pair of kinds (else a lower
    bound).

    Parameters
    ----------
    kind_a, kind_b : str
        Primitive kinds.
    """
    round_ = {"sphere", "capsule", "plane"}
    return kind_a in round_ and kind_b in round_


def distance_function(kind_a, dims_a, kind_b, dims_b) -> ca.Function:
    """A CasADi function ``(Ra, pa, Rb, pb) -> min of the terms`` for two primitives
    (for tests and numeric checks).

    Parameters
    ----------
    kind_a, kind_b : str
        Primitive kinds.
    dims_a, dims_b : tuple of float
        Their dimensions (see :class:`~strongarm.model.scene.primitives.Prim`).
    """
    from .primitives import Prim

    syms = [ca.SX.sym(n, *s) for n, s in (("Ra", (3, 3)), ("pa", (3, 1)), ("Rb", (3, 3)),
                                            ("pb", (3, 1)))]
    A = Prim(kind_a, dims_a, np.eye(3), np.zeros(3)).placed(syms[0], syms[1])
    B = Prim(kind_b, dims_b, np.eye(3), np.zeros(3)).placed(syms[2], syms[3])
    terms = distance_terms(A, B)
    out = terms[0]
    for t in terms[1:]:
        out = ca.fmin(out, t)
    return ca.Function("distance", syms, [out])
