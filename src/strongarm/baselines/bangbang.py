"""The Bang-bang form of a time-optimal solution (:mod:`strongarm.baselines.timeoptimal`).

A direct solution's piecewise-constant torques give, per joint, its switching structure:
arcs at the upper or lower torque limit, or interior (singular) ones
(:func:`extract_structure`). The joints' arcs merged into one sequence of constant-torque
segments (:func:`merge`) fix the torque pattern; :func:`refine_switch_times` then
minimises T over the segment durations, i.e. the switch times of every joint (the paper's
optimisation vector, Gallant & Gosselin 2016, §3.3), and
:func:`structures_from_segments` reads the joints' arcs back, dropping vanished ones.
All quantities SI: s, rad, rad/s, N*m.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .._interrupt import watching
from ..model.limits import Limits
from ..model.robots.base import RobotModel
from .transcription import CONVERGED, MIN_DURATION, DirectSolution, ipopt_settings, rk4_function

Arc = tuple[float, float, str]
REFINEMENTS = 3  # solves of the refinement at most (again while an arc outgrows its steps)


@dataclass
class Structure:
    """Switching structure of one joint from a direct solution."""

    arcs: list[Arc]
    switch_times: list[float]
    first: str  # "upper" or "lower": the limit of the first arc
    interior: bool  # some arc is interior (singular)


def extract_structure(torques: np.ndarray, duration: float, lower: float, upper: float,
                      tol: float, max_transition: int = 2) -> Structure:
    """Arcs and switch times of one joint's piecewise-constant torques (N intervals).

    An interval is at a limit when within ``tol * (upper - lower)`` of it. Runs of at
    most ``max_transition`` off-limit intervals next to limit arcs are switches inside
    those intervals (the interval average gives the switch time: a piecewise-constant
    control on a grid averages a bang-bang one); longer runs are interior arcs.

    Parameters
    ----------
    torques : ndarray (N,)
        The joint's torque in each interval (N*m).
    duration : float
        T (s) of the N equal intervals.
    lower, upper : float
        The joint's constant torque limits (N*m).
    tol : float
        Fraction of the torque range within which a torque is at a limit.
    max_transition : int
        Longest run of off-limit intervals read as a switch inside them.

    Returns
    -------
    Structure
    """
    n = torques.size
    h = duration / n
    span = upper - lower
    label = np.where(torques >= upper - tol * span, 1,
                     np.where(torques <= lower + tol * span, -1, 0))
    frac_up = np.clip((torques - lower) / span, 0.0, 1.0)  # time fraction at upper
    runs: list[list[int]] = []  # [label, start, stop)
    for k in range(n):
        if runs and runs[-1][0] == label[k]:
            runs[-1][2] = k + 1
        else:
            runs.append([int(label[k]), k, k + 1])
    # A piecewise "bang" description: list of (kind, t_start, t_end), kinds +1/-1/0.
    pieces: list[list] = []

    def push(kind, a, b):
        if b - a <= 0:
            return
        if pieces and pieces[-1][0] == kind:
            pieces[-1][2] = b
        else:
            pieces.append([kind, a, b])

    for i, (lab, a, b) in enumerate(runs):
        t0, t1 = a * h, b * h
        if lab != 0:
            push(lab, t0, t1)
            continue
        prev = runs[i - 1][0] if i > 0 else None
        nxt = runs[i + 1][0] if i + 1 < len(runs) else None
        up = float(np.sum(frac_up[a:b])) * h  # time at upper within the run
        lo = (t1 - t0) - up
        if b - a > max_transition or (prev in (None, 0) and nxt in (None, 0)):
            push(0, t0, t1)
        elif prev == 1 and nxt == -1:
            push(1, t0, t0 + up)
            push(-1, t0 + up, t1)
        elif prev == -1 and nxt == 1:
            push(-1, t0, t0 + lo)
            push(1, t0 + lo, t1)
        elif prev == nxt:  # a short arc of the other limit inside
            other_time = lo if prev == 1 else up
            if other_time <= tol * h:  # barely off the limit: no arc
                push(prev, t0, t1)
                continue
            c = 0.5 * (t0 + t1)
            push(prev, t0, c - other_time / 2)
            push(-prev, c - other_time / 2, c + other_time / 2)
            push(prev, c + other_time / 2, t1)
        else:  # at the start or the end, or next to an interior arc
            side = nxt if prev in (None, 0) else prev
            other_time = lo if side == 1 else up
            if other_time <= tol * h and 0 not in (prev, nxt):
                push(side, t0, t1)
                continue
            if prev in (None, 0):  # short arc of the other limit first, then `side`
                if prev == 0:
                    push(0, t0, t1)
                    continue
                push(-side, t0, t0 + other_time)
                push(side, t0 + other_time, t1)
            else:
                if nxt == 0:
                    push(0, t0, t1)
                    continue
                push(side, t0, t1 - other_time)
                push(-side, t1 - other_time, t1)
    names = {1: "upper", -1: "lower", 0: "interior"}
    arcs = [(float(a), float(b), names[k]) for k, a, b in pieces]
    arcs[0] = (0.0, arcs[0][1], arcs[0][2])
    arcs[-1] = (arcs[-1][0], float(duration), arcs[-1][2])
    interior = any(kind == "interior" for _, _, kind in arcs)
    switches = [arcs[i][1] for i in range(len(arcs) - 1)]
    first = arcs[0][2] if arcs[0][2] != "interior" else "upper"
    return Structure(arcs=arcs, switch_times=switches, first=first, interior=interior)


# ============================================================================ refinement
@dataclass
class Segments:
    """Constant-torque segments of the merged switching sequence of all joints."""

    durations: np.ndarray  # (K,)
    torques: np.ndarray  # (K, dof)
    owners: list[int]  # joint whose switch ends segment i (len K - 1)

    @property
    def boundaries(self) -> np.ndarray:
        return np.r_[0.0, np.cumsum(self.durations)]


def merge(structures: Sequence[Structure], duration: float, limits: Limits) -> Segments:
    """The joints' arcs as one sequence of constant-torque segments (every joint at its
    upper or lower limit in each), split at every joint's switch times.

    Parameters
    ----------
    structures : sequence of Structure
        Per joint, its switch times and the limit of its first arc.
    duration : float
        T (s).
    limits : Limits
        The constant torque limits (N*m).

    Returns
    -------
    Segments
    """
    events = sorted((t, j) for j, st in enumerate(structures) for t in st.switch_times)
    times = [0.0] + [t for t, _ in events] + [duration]
    durations = np.diff(times)
    dof = len(structures)
    state = [1.0 if st.first == "upper" else -1.0 for st in structures]
    torques = []
    for i in range(len(durations)):
        torques.append([limits.torque_upper[j] if state[j] > 0 else limits.torque_lower[j]
                        for j in range(dof)])
        if i < len(events):
            state[events[i][1]] *= -1
    return Segments(durations=np.maximum(durations, 0.0), torques=np.asarray(torques),
                    owners=[j for _, j in events])


def solve_switching(robot: RobotModel, seg: Segments, x0: np.ndarray, xf: np.ndarray,
                    states: np.ndarray, steps_total: int, ipopt_options: Mapping | None,
                    max_duration: float) -> tuple[Segments, str, int, np.ndarray]:
    """Minimise T over the segment durations (switch times) with a fixed torque pattern.

    Multiple shooting at the switch times; inside a segment ``m_i`` fixed RK4 steps of
    length ``duration_i / m_i`` (``m_i`` proportional to the warm-start duration).
    ``states`` are warm-start states at the inner boundaries, ``(K - 1, 2 dof)``; T lies
    in [``MIN_DURATION``, ``max_duration``] (s).

    Returns
    -------
    tuple
        ``(segments, status, iterations, states)``: the segments with the solved
        durations (s), IPOPT's return status and iteration count, and the solved states
        at the inner boundaries (rad, rad/s).
    """
    k = seg.durations.size
    t0 = float(np.sum(seg.durations))
    h_target = t0 / steps_total
    steps = [max(4, math.ceil(d / h_target)) for d in seg.durations]
    step1 = rk4_function(robot, 1)
    accum: dict[int, ca.Function] = {}
    nx = x0.size
    D = ca.MX.sym("D", k)
    S = ca.MX.sym("S", nx, k - 1)
    g = []
    xi = ca.DM(x0)
    for i in range(k):
        m = steps[i]
        if m not in accum:
            accum[m] = step1.mapaccum(f"acc_{m}", m)
        traj = accum[m](xi, ca.repmat(ca.DM(seg.torques[i]), 1, m), ca.repmat(D[i] / m, 1, m))
        xe = traj[:, -1]
        if i < k - 1:
            g.append(xe - S[:, i])
            xi = S[:, i]
        else:
            g.append(xe - xf)
    total = ca.sum1(D)
    g.append(total)
    w = ca.vertcat(D, ca.vec(S))
    solver = ca.nlpsol("time_optimal_switching", "ipopt", {"x": w, "f": total,
                                                           "g": ca.vertcat(*g)},
                       ipopt_settings(ipopt_options))
    nS = nx * (k - 1)
    lbw = np.r_[np.zeros(k), np.full(nS, -np.inf)]
    ubw = np.r_[np.full(k, max_duration), np.full(nS, np.inf)]
    lbg = np.r_[np.zeros(nx * k), MIN_DURATION]
    ubg = np.r_[np.zeros(nx * k), max_duration]
    w0 = np.r_[seg.durations, np.asarray(states, float).ravel()]
    with watching():  # IPOPT swallows Ctrl-C: raised here instead of a failed solve
        sol = solver(x0=w0, lbx=lbw, ubx=ubw, lbg=lbg, ubg=ubg)
    stats = solver.stats()
    w = np.asarray(sol["x"]).ravel()
    durations = np.maximum(w[:k], 0.0)
    new = Segments(durations=durations, torques=seg.torques, owners=seg.owners)
    return new, str(stats["return_status"]), int(stats["iter_count"]), \
        w[k:].reshape(k - 1, nx) if k > 1 else np.zeros((0, nx))


def structures_from_segments(seg: Segments, dof: int, limits: Limits,
                             min_arc: float) -> list[Structure]:
    """Per-joint arcs of a segment sequence, dropping arcs shorter than ``min_arc`` s.

    Returns
    -------
    list of Structure
        One per joint (none interior).
    """
    bounds = seg.boundaries
    out = []
    for j in range(dof):
        kinds = ["upper" if seg.torques[i, j] == limits.torque_upper[j] else "lower"
                 for i in range(seg.durations.size)]
        arcs: list[list] = []
        for i, kind in enumerate(kinds):
            a, b = bounds[i], bounds[i + 1]
            if arcs and arcs[-1][2] == kind:
                arcs[-1][1] = b
            else:
                arcs.append([a, b, kind])
        # drop vanishing arcs (two switches of the same joint coinciding)
        changed = True
        while changed and len(arcs) > 1:
            changed = False
            for i, (a, b, _) in enumerate(arcs):
                if b - a < min_arc:
                    if i == 0:
                        arcs[1][0] = a
                    elif i == len(arcs) - 1:
                        arcs[-2][1] = b
                    else:
                        arcs[i - 1][1] = arcs[i + 1][1]
                        del arcs[i + 1]
                    del arcs[i]
                    changed = True
                    break
        tup = [(float(a), float(b), kind) for a, b, kind in arcs]
        out.append(Structure(arcs=tup, switch_times=[a[1] for a in tup[:-1]],
                             first=tup[0][2], interior=False))
    return out


def refine_switch_times(robot: RobotModel, structures: Sequence[Structure],
                        direct: DirectSolution, limits: Limits, x0: np.ndarray,
                        xf: np.ndarray, steps_total: int, ipopt_options: Mapping | None,
                        max_duration: float, say: Callable[[str], None]
                        ) -> tuple[Segments | None, str, int]:
    """The switch times of the direct solution's structure, refined for minimum T.

    Warm-started from the direct solution's states at the switch times; solved again (up
    to :data:`REFINEMENTS` times in all) while an arc grew so much that its RK4 steps
    became coarse (longer than twice the mean step).

    Parameters
    ----------
    robot : RobotModel
    structures : sequence of Structure
        Per joint, its arcs in the direct solution (none interior).
    direct : DirectSolution
        The direct solution (nodes, states, T).
    limits : Limits
        The constant torque limits (N*m) the arcs ride.
    x0, xf : ndarray
        Start and end states ``[q, qd]`` (rad, rad/s).
    steps_total : int
        RK4 steps over [0, T], shared among arcs in proportion to their durations.
    ipopt_options : mapping, optional
        Extra IPOPT options.
    max_duration : float
        Upper bound on T (s).
    say : callable
        Called with a short text after every solve.

    Returns
    -------
    tuple
        ``(segments, status, iterations)``: the refined segments (None if IPOPT did not
        converge), IPOPT's last status and the iterations of the last converged solve
        (the direct solution's if none converged).
    """
    dof = robot.dof
    seg = merge(structures, direct.duration, limits)
    t_grid = np.linspace(0.0, direct.duration, direct.n + 1)
    inner = seg.boundaries[1:-1]
    warm = np.column_stack([np.interp(inner, t_grid, direct.states[:, c])
                            for c in range(2 * dof)]) if inner.size else \
        np.zeros((0, 2 * dof))
    status, nit = "", direct.iterations
    for _attempt in range(REFINEMENTS):
        new_seg, status, iters, warm_new = solve_switching(
            robot, seg, x0, xf, warm, steps_total, ipopt_options, max_duration)
        say(f"bang-bang refinement ({seg.durations.size} arcs): {status}, "
            f"T={new_seg.durations.sum():.6f} s")
        if status not in CONVERGED:
            break
        # re-solve if an arc grew so much that its RK4 steps became coarse
        h_target = new_seg.durations.sum() / steps_total
        old_steps = [max(4, math.ceil(d / (seg.durations.sum() / steps_total)))
                     for d in seg.durations]
        coarse = any(d / m > 2 * h_target for d, m in
                     zip(new_seg.durations, old_steps, strict=True))
        seg, warm = new_seg, warm_new
        nit = iters
        if not coarse:
            break
    return (seg if status in CONVERGED else None), status, nit
