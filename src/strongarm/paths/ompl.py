"""OMPL, the only module that imports it: a box of joint positions as its state space, the
batched checker as its state and motion validity, RRT-Connect or LBKPIECE under a deadline,
and its simplifier."""

from __future__ import annotations

import math

import numpy as np

from .._deadline import Deadline, expired
from .._interrupt import interrupted
from .checker import RANGE, Checker

# OMPL planners plan_path may use: RRT-Connect first (fastest on most MotionBenchMaker
# problems); KPIECE's lazy bidirectional variant where RRT-Connect finds no path (under the
# tables of table_under_pick 0013 it needs 0.3-0.7 s, RRT-Connect 0.9-4.3 s, same checker)
PLANNERS = {"RRT-Connect": "RRTConnect", "LBKPIECE": "LBKPIECE1"}

SIMPLIFY_ROUNDS = 5  # of OMPL's simplifier


# ---------------------------------------------------------------------- OMPL
class Ompl:
    """One joint box and motion resolution in OMPL: solve and simplify between postures."""

    def __init__(self, checker: Checker, lo: np.ndarray, hi: np.ndarray, resolution: float):
        from ompl import base as ob

        self.ob = ob
        self.checker = checker
        self.dof = dof = lo.size
        self.space = ob.RealVectorStateSpace(dof)
        bounds = ob.RealVectorBounds(dof)
        for j in range(dof):
            bounds.setLow(j, float(lo[j]))
            bounds.setHigh(j, float(hi[j]))
        self.space.setBounds(bounds)
        self.si = ob.SpaceInformation(self.space)

        def valid(state) -> bool:
            return checker.valid(np.array(state[0:dof]))

        class Motions(ob.MotionValidator):
            """A motion's postures every ``resolution`` rad, checked in one compiled call
            (OMPL's discrete validator calls back into Python once per posture)."""

            def checkMotion(self, s1, s2, *last) -> bool:
                a, b = np.array(s1[0:dof]), np.array(s2[0:dof])
                n = max(1, math.ceil(float(np.linalg.norm(b - a)) / resolution))
                return bool(checker.valid_many(a + (np.arange(1, n + 1) / n)[:, None]
                                               * (b - a)).all())

        self.si.setStateValidityChecker(valid)
        # OMPL's resolution is a fraction of the space's extent (largest distance in it)
        self.si.setStateValidityCheckingResolution(
            min(1.0, resolution / self.space.getMaximumExtent()))
        self._motions = Motions(self.si)  # kept: OMPL holds it by reference
        self.si.setMotionValidator(self._motions)
        self.si.setup()

    def state(self, q: np.ndarray):
        s = self.si.allocState()
        for j in range(self.dof):
            s[j] = float(q[j])
        return s

    def array(self, path) -> np.ndarray:
        return np.array([s[0:self.dof] for s in path.getStates()], float)

    def ptc(self, deadline: Deadline, states: float = math.inf):
        """Stop at ``deadline``, the request's (:mod:`strongarm._deadline`), Ctrl-C, or
        after ``states`` more postures checked (a budget the machine's load does not
        change, unlike a time)."""
        top = self.checker.states + states
        return self.ob.PlannerTerminationCondition(
            lambda: deadline.expired() or interrupted() or expired()
            or self.checker.states >= top)

    def solve(self, qa: np.ndarray, qb: np.ndarray, deadline: Deadline,
              planner: str = "RRT-Connect", states: float = math.inf):
        """An OMPL path qa -> qb, or None (no exact solution by the deadline or within
        ``states`` postures checked)."""
        from ompl import geometric as og

        pdef = self.ob.ProblemDefinition(self.si)
        pdef.setStartAndGoalStates(self.state(qa), self.state(qb))
        name = planner
        planner = getattr(og, PLANNERS[name])(self.si)
        if name == "RRT-Connect":
            planner.setRange(RANGE)
        planner.setProblemDefinition(pdef)
        planner.setup()
        status = planner.solve(self.ptc(deadline, states))
        if interrupted():
            raise KeyboardInterrupt
        exact = self.ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION
        if status.getStatus() != exact:
            return None
        return og.PathGeometric(pdef.getSolutionPath())

    def simplify(self, path, deadline: Deadline) -> None:
        """Shorten ``path`` in place: vertex reduction and partial shortcuts until neither
        helps (OMPL's simplify without its B-spline smoothing; deterministic when it ends
        before the deadline)."""
        from ompl import geometric as og

        ps = og.PathSimplifier(self.si)
        ptc = self.ptc(deadline)
        for _ in range(SIMPLIFY_ROUNDS):
            if ptc():
                break
            changed = ps.reduceVertices(path)
            changed |= ps.partialShortcutPath(path)
            changed |= ps.collapseCloseVertices(path)
            if not changed:
                break
        if interrupted():
            raise KeyboardInterrupt


class session:
    """OMPL's log quiet (strongarm's own messages say what failed) and its random number
    generator seeded, for one planning request; the log level is restored after."""

    def __init__(self, seed: int):
        self.seed = int(seed)

    def __enter__(self):
        from ompl import util as ou

        self._level = ou.getLogLevel()
        ou.setLogLevel(ou.LOG_NONE)
        # OMPL seeds every generator made after this from this seed (0 means "none")
        ou.RNG.setSeed(self.seed % (2**32 - 1) + 1)
        return self

    def __exit__(self, *exc):
        from ompl import util as ou

        ou.setLogLevel(self._level)
        return False
