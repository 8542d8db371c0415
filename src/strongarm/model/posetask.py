"""Poses to postures: the inverse-kinematics branches of each pose of a task, the ones
the scene and the torque limits allow, and the choice among them.

A pose is solved from :data:`SEEDS` seeds (fixed random postures within the joint limits,
plus the task's other postures) by damped Newton (:meth:`FrameKinematics.solve`); a
solution is a *branch* when its residual is below :data:`POSE_TOL` and it lies within
the joint limits. Branches that the scene's bodies come closer to than its margin (coal,
on the URDF's collision geometry, as the planner measures it) are dropped: no trajectory
can start or end there. So are those whose static torques with the payload exceed the
torque limits, when another branch can hold the arm (a plan may still arrive at a
posture it cannot hold, accelerating, so with none they are kept). A line's far end
outside the ball its frame never leaves (:meth:`FrameKinematics.workspace`) is refused
before any inverse kinematics, one no branch comes near after it.
Among the rest, the pair of start and end branches nearest each other in joint
space is taken (each revolute joint's multiple of 2 pi too): the swing the optimiser
starts from is the shortest. A redundant arm's pose has a continuum of solutions; the
seeds sample it and the same rule picks one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import InputError
from .frames import BRANCH_TOL, FrameKinematics
from .pose import POSE_TOL, Line, Pose, Via, check_reach, check_via
from .task import Task, as_vector

SEEDS = 48  # random IK seeds per pose


class _Branches:
    """The admissible postures of one robot for poses: IK, limits, scene, statics."""

    def __init__(self, robot, limits=None, scene=None):
        self.robot, self.scene = robot, scene
        lim = limits if limits is not None else getattr(robot, "default_limits",
                                                        lambda: None)()
        self.limits = lim
        if lim is not None:
            self.lower = np.asarray(lim.position_lower, float)
            self.upper = np.asarray(lim.position_upper, float)
        else:
            self.lower = np.full(robot.dof, -np.inf)
            self.upper = np.full(robot.dof, np.inf)
        self._pairs = None
        self._kin: dict[str, FrameKinematics] = {}

    def kinematics(self, frame: str) -> FrameKinematics:
        if frame not in self._kin:
            self._kin[frame] = FrameKinematics(self.robot, frame)
        return self._kin[frame]

    def seeds(self, extra: Sequence[np.ndarray]) -> np.ndarray:
        # fixed random numbers: the same pose gives the same branches on every run
        rng = np.random.default_rng(0)
        lo, hi = np.maximum(self.lower, -np.pi), np.minimum(self.upper, np.pi)
        return np.vstack([*(np.asarray(e, float) for e in extra),
                          rng.uniform(lo, hi, size=(SEEDS, self.robot.dof))])

    def solve(self, pose: Pose, extra: Sequence[np.ndarray] = (), first: bool = False
              ) -> tuple[list, float]:
        """Distinct branches of ``pose`` within the joint limits, and the smallest
        residual seen (m and rad); with ``first``, stop at the first branch."""
        kin = self.kinematics(pose.frame)
        found: list[np.ndarray] = []
        best = np.inf
        for seed in self.seeds(extra):
            q, err = kin.solve(pose.rotation, pose.position, seed, self.lower, self.upper)
            R, p = kin.placement(q)
            dp, da = pose.error(R, p)
            err = max(dp, da)
            best = min(best, err)
            inside = np.all(q >= self.lower - 1e-12) and np.all(q <= self.upper + 1e-12)
            if err < POSE_TOL and inside and not any(
                    np.max(np.abs(q - f)) < BRANCH_TOL for f in found):
                found.append(q)
                if first:
                    break
        return found, best

    def within_reach(self, frame: str, position: np.ndarray, what: str) -> None:
        """``InputError`` naming ``what`` when ``position`` is out of the frame's reach
        (:func:`strongarm.model.pose.check_reach`)."""
        check_reach(self.kinematics(frame), position, what, self.robot.name)

    def clear(self, Q: list[np.ndarray]) -> tuple[list[bool], str]:
        """Which postures keep every checked pair at least the margin apart, and the
        closest pair seen (for the message)."""
        if self.scene is None or not Q:
            return [True] * len(Q), ""
        if self._pairs is None:
            from .scene.arm import arm_geometry
            from .scene.exact import CUTOFF, PairDistances

            geo = arm_geometry(self.robot, self.scene)
            self._pairs = (geo, PairDistances(geo, max(CUTOFF, geo.margin + 0.05)))
        geo, pairs = self._pairs
        D = pairs.evaluate(np.vstack(Q))
        if D.shape[1] == 0:
            return [True] * len(Q), ""
        k, i = np.unravel_index(np.argmin(D), D.shape)
        a, b = geo.pair_names(int(i))
        return list(D.min(axis=1) >= geo.margin), (
            f"closest: {a} / {b} {1000 * D[k, i]:.1f} mm apart, margin "
            f"{1000 * geo.margin:g} mm")

    def holdable(self, Q: list[np.ndarray]) -> list[bool]:
        """Which postures the arm can hold at rest (with its payload) within the torque
        limits."""
        if self.limits is None or not Q:
            return [True] * len(Q)
        Z = np.zeros((len(Q), self.robot.dof))
        tau = np.atleast_2d(self.robot.inverse_dynamics(np.vstack(Q), Z, Z))
        lim = self.limits
        return list(np.all((tau >= lim.torque_lower) & (tau <= lim.torque_upper), axis=1))

    def admissible(self, pose: Pose, label: str, extra: Sequence[np.ndarray] = ()) -> list:
        """The branches of ``pose`` the scene and the torque limits allow; ``InputError``
        naming the pose and why when there is none."""
        found, best = self.solve(pose, extra)
        where = f"{label} {pose.label()}"
        if not found:
            raise InputError(
                f"{where} is out of reach: the inverse-kinematics residual stays above "
                f"{POSE_TOL:g} (m, rad) from each of its {SEEDS + len(extra)} seeds within the "
                f"joint limits (smallest {best:.3g}); move the pose or check its frame and "
                "units (m, rad)")
        ok, closest = self.clear(found)
        if not any(ok):
            raise InputError(
                f"{where} is in collision: each of its {len(found)} inverse-kinematics "
                f"branches brings the arm closer to the scene (or to itself) than the margin "
                f"({closest}); move the pose or change the scene")
        found = [q for q, k in zip(found, ok, strict=True) if k]
        held = self.holdable(found)
        if not any(held):  # not refused: a plan may arrive there still accelerating (the
            return found  # paper's low torque levels do); the CLI says it up front
        return [q for q, k in zip(found, held, strict=True) if k]

    def check_line(self, line: Line, pose: Pose, q: np.ndarray, label: str) -> None:
        """``InputError`` naming the line when its far end (the pose moved ``distance``
        along it, or back for an approach) is out of reach: outside the frame's ball, or
        with no inverse-kinematics branch within the line's tolerances of it (from the
        end's own posture ``q`` and the seeds)."""
        sign = 1.0 if label == "retreat" else -1.0
        target = pose.position + sign * line.distance * line.direction
        what = (f"the {label}'s far end ({pose.frame} moved {line.distance:g} m "
                f"{'along' if sign > 0 else 'back against'} {line.direction.tolist()} "
                f"from its {'start' if sign > 0 else 'end'} pose)")
        self.within_reach(pose.frame, target, what)
        far = Pose(pose.frame, target, quaternion=_quaternion(pose.rotation))
        found, best = self.solve(far, [q], first=True)
        if not found and best > max(line.tolerance, line.angle_tolerance):
            raise InputError(
                f"{what} is out of reach with the pose's orientation: inverse kinematics "
                f"from {SEEDS + 1} seeds within the joint limits comes no nearer than "
                f"{best:.3g} (m, rad), more than the line's tolerances ({line.tolerance:g} m, "
                f"{line.angle_tolerance:g} rad); shorten the line or move the pose")

    def nearest(self, q: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """``q`` with each angle shifted by the multiple of 2 pi (within the limits) that
        brings it nearest ``ref``."""
        two_pi = 2.0 * np.pi
        k = np.round((ref - q) / two_pi)
        out = q + k * two_pi
        return np.where((out >= self.lower) & (out <= self.upper), out, q)


def _quaternion(R: np.ndarray) -> np.ndarray:
    """``[x, y, z, w]`` of a rotation matrix (Pinocchio's conversion)."""
    import pinocchio as pin

    return np.asarray(pin.Quaternion(np.asarray(R, float)).coeffs(), float)


def _ends(value, label: str, dof: int) -> Pose | np.ndarray:
    if isinstance(value, Pose | dict):
        return Pose.from_dict(value, label)
    return as_vector(value, dof, f"{label} position")


def pose_task(robot, start, end, *, limits=None, scene=None, retreat: Line | dict | None = None,
              approach: Line | dict | None = None, via: Sequence = (),
              start_velocity=None, end_velocity=None, name: str = "pose-task") -> Task:
    """A task stated with tool poses, turned into postures by inverse kinematics.

    Parameters
    ----------
    robot : URDFRobot
    start, end : Pose, dict or sequence of float
        A pose (:class:`~strongarm.model.pose.Pose` or its table) or a posture (rad).
    limits : Limits, optional
        Joint limits the branches must keep (rad) and torque limits they must hold the
        arm at rest within (N*m); default the robot's own.
    scene : Scene, optional
        Branches closer to it (or the arm to itself) than its margin are dropped.
    retreat, approach : Line or dict, optional
        Straight moves after the start and before the end (need a pose at that end).
    via : sequence of Via, dict or posture
        Points the motion passes through, in order: postures (rad) or poses.
    start_velocity, end_velocity : sequence of float, optional
        Joint velocities (rad/s); default zero.
    name : str
        The task's label.

    Returns
    -------
    Task
        Its postures meet the poses within 1e-6 m and 1e-6 rad; it keeps the poses, lines
        and vias for the planner and the verification.

    Raises
    ------
    InputError
        A pose no branch reaches (the residual stays above 1e-6 from every seed), one
        whose every branch is in
        collision with the scene, a line whose far end is out of reach, a via whose
        posture does not meet its own pose; the message names the pose, line or via. A
        pose no branch of which the arm can hold at rest within the torque limits is not
        refused (a plan may arrive there still accelerating): its branches are kept.
    """
    dof = robot.dof
    s, e = _ends(start, "start_pose", dof), _ends(end, "end_pose", dof)
    br = _Branches(robot, limits, scene)
    given = [q for q in (s, e) if isinstance(q, np.ndarray)]
    qs = [s] if isinstance(s, np.ndarray) else br.admissible(s, "start_pose", given)
    qe = [e] if isinstance(e, np.ndarray) else br.admissible(e, "end_pose", given)
    # the pair nearest each other, each end's angles shifted towards the other's
    best = min(((np.linalg.norm(br.nearest(b, a) - a), i, j) for i, a in enumerate(qs)
                for j, b in enumerate(qe)))
    q0, qT = qs[best[1]], qe[best[2]]
    if not isinstance(e, np.ndarray):  # the end's branch turned towards the start
        qT = br.nearest(qT, q0)
    elif not isinstance(s, np.ndarray):  # a start pose towards a given end posture
        q0 = br.nearest(q0, qT)
    vias = []
    items = via if isinstance(via, list | tuple) else [via]
    for i, v in enumerate(items):
        v = v if isinstance(v, Via) else Via.from_dict(
            v if isinstance(v, dict) else {"position": v}, f"via {i + 1}")
        if v.position is not None:
            if v.pose is not None:  # both: the posture must be that pose's
                as_vector(v.position, dof, f"via {i + 1} position")
                check_via(br.kinematics(v.pose.frame), v, f"via {i + 1}")
            vias.append(v)
            continue
        prev = vias[-1].position if vias else q0
        mid = 0.5 * (prev + qT)
        cands = br.admissible(v.pose, f"via {i + 1} pose", [prev, qT, mid])
        pick = min(cands, key=lambda q: np.linalg.norm(br.nearest(q, mid) - mid))
        vias.append(Via(br.nearest(pick, mid), v.pose))
    task = Task(q0, qT, start_velocity, end_velocity, name=name,
                start_pose=None if isinstance(s, np.ndarray) else s,
                end_pose=None if isinstance(e, np.ndarray) else e,
                retreat=retreat, approach=approach, via=tuple(vias))
    for label, line, pose, q in (("retreat", task.retreat, task.start_pose, q0),
                                 ("approach", task.approach, task.end_pose, qT)):
        if line is not None:
            br.check_line(line, pose, q, label)
    return task



def line_postures(robot, task: Task, limits=None) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The postures at the far ends of the task's lines: where the retreat ends (the start
    pose moved ``distance`` along its direction) and where the approach begins, each
    solved from the task's own posture at that end (the branch the line stays on); None
    for a line the task lacks or one that does not converge. What a starting guess goes
    through; the NLP's rows, not these postures, hold the motion to the lines."""
    br = _Branches(robot, limits)
    out = []
    for line, pose, q in ((task.retreat, task.start_pose, task.start_position),
                          (task.approach, task.end_pose, task.end_position)):
        if line is None:
            out.append(None)
            continue
        sign = 1.0 if line is task.retreat else -1.0
        kin = br.kinematics(pose.frame)
        target = pose.position + sign * line.distance * line.direction
        qe, err = kin.solve(pose.rotation, target, q, br.lower, br.upper)
        out.append(qe if err < POSE_TOL else None)
    return out[0], out[1]

