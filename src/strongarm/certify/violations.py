"""What a failed request's closest iterate still broke, by constraint kind, in words.

A request that certifies nothing says which of its rows stayed violated at the iterate that
came closest (the start with the smallest worst violation): a straight line, a via, the
torque at one joint, a clearance pair. That names the constraint to relax, or the pieces to
add, instead of a generic sentence.
"""

from __future__ import annotations

import numpy as np

# rows violated by less than this (in their own scaled units) count as met: the SQP's own
# feasibility tolerance is 1e-6
TOL = 1e-5
MOST = 4  # kinds named at most, worst first
CANDIDATES = 8  # starts' iterates compared at most

def _excess(problem, x: np.ndarray) -> np.ndarray | None:
    """How far each row of ``problem`` is outside its bounds at ``x`` (None: unknown)."""
    if x.size != problem.n_x:
        return None
    try:
        # one evaluation: the VM's functions (0.1 s to build for a 7-joint arm in a scene)
        # unless this process built the compiled ones already (generating their C source
        # alone took 2-6 s after a failed request)
        built = getattr(problem, "_pointwise", None)
        if built is None:
            from ..nlp.pointwise import PointwiseNLP

            built = PointwiseNLP(problem, compile=False)
        _, g = built.values(x, problem.parameters())
    except Exception:  # noqa: BLE001 - an explanation never turns a failure into a crash
        return None
    if len(problem.constraint_kinds) != g.size:
        return None
    e = np.maximum(problem.lbg - g, g - problem.ubg)
    return e if np.all(np.isfinite(e)) else None


def _name(problem, kind, label) -> str:
    """A row kind in words, as the part that owns it says it
    (:meth:`strongarm.nlp.constraints.Constraint.name`: the joint's name, the line's label,
    the pair's bodies)."""
    for part in getattr(problem, "constraints", ()):
        if kind in part.kinds:
            return part.name(kind, label, problem.robot)
    return f"{kind} {label}"


def stayed_violated(res) -> str:
    """Which constraint kinds the closest iterate of the failed ``res`` broke, in one
    phrase (empty when none is known: no iterate, or every row met at the samples).

    Parameters
    ----------
    res : TrajectoryResult
        A result without a verified trajectory.
    """
    pb = res.problem
    if pb is None:
        return ""
    closest = None  # the iterate with the smallest worst excess (solvers' own is often nan)
    for o in [o for o in res.starts if o.x][:CANDIDATES]:
        e = _excess(pb, np.asarray(o.x, float))
        if e is not None and (closest is None or e.max() < closest.max()):
            closest = e
    if closest is None:
        return ""
    excess, kinds = closest, pb.constraint_kinds
    worst: dict[str, float] = {}
    for i in np.flatnonzero(excess > TOL):
        name = _name(pb, *kinds[i])
        worst[name] = max(worst.get(name, 0.0), float(excess[i]))
    if not worst:
        return ""
    named = sorted(worst, key=worst.get, reverse=True)
    more = f" and {len(named) - MOST} more" if len(named) > MOST else ""
    return (f"the closest iterate still broke (its worst row {excess.max():.3g} beyond its bound) "
            + ", ".join(named[:MOST]) + more)
