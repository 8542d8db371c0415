"""One frame of a URDF arm: its placement (Pinocchio), its Jacobian, the same placement as
a CasADi expression, a speed bound, and inverse kinematics to a pose.

The numeric placement is ``pinocchio.updateFramePlacement`` on the robot's reduced model
(payload and locked joints as the robot has them); the symbolic one is built from the
same joint placements (:func:`strongarm.model.scene.kinematics.joint_poses`, compared with
Pinocchio by a test), for the NLP's rows. Inverse kinematics is damped Newton on
``log6`` of the pose error with the frame Jacobian (Pinocchio's own recipe), from many
seeds, so that every branch a pose has is found.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from .scene.kinematics import joint_poses

IK_TOL = 1e-10  # |log6| (m, rad) at which Newton stops: far below the 1e-6 promised
IK_ITERATIONS = 100
IK_DAMPING = 1e-10
BRANCH_TOL = 1e-3  # rad: two solutions closer than this (max norm) are one branch


class FrameKinematics:
    """Placement of one frame of a URDF robot.

    Parameters
    ----------
    robot : URDFRobot
        The arm (anything with ``pinocchio_model()``).
    frame : str
        A frame of its model (a link or joint name).

    Raises
    ------
    ValueError
        For a robot without a Pinocchio model or an unknown frame (the message lists the
        frames).
    """

    def __init__(self, robot, frame: str):
        get = getattr(robot, "pinocchio_model", None)
        if get is None:
            raise ValueError(f"a pose of frame {frame!r} needs a URDF robot ([robot] urdf); "
                             f"{getattr(robot, 'name', robot)!r} has no frames")
        if getattr(robot, "urdf_path", None) is None:
            raise ValueError(f"a pose of frame {frame!r} needs a URDF robot ([robot] urdf); "
                             f"the built-in {getattr(robot, 'name', 'arm')!r} has no frames")
        self.model = get()
        if not isinstance(frame, str) or not self.model.existFrame(frame):
            names = [f.name for f in self.model.frames]
            raise ValueError(f"unknown frame {frame!r} of robot {robot.name!r}; its frames "
                             f"are {names}")
        self.frame = frame
        self.fid = self.model.getFrameId(frame)
        if int(self.model.frames[self.fid].parentJoint) == 0:
            # every posture would meet a pose of it: the plan would start or end anywhere
            moved = [f.name for f in self.model.frames if int(f.parentJoint) > 0]
            raise ValueError(f"frame {frame!r} of robot {robot.name!r} is not moved by any of "
                             f"its joints, so a pose of it fixes no posture; give a frame "
                             f"the arm moves (e.g. {moved[-1]!r})")
        self.data = self.model.createData()
        self.dof = self.model.nq

    def placement(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(R, p)``: the frame's axes and origin (m) in the base frame at ``q`` (rad)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, float))
        M = self.data.oMf[self.fid]
        return M.rotation.copy(), M.translation.copy()

    def placements(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Placements at every row of ``Q`` (K, dof): ``R`` (K, 3, 3), ``p`` (K, 3)."""
        Q = np.atleast_2d(np.asarray(Q, float))
        R, p = np.empty((len(Q), 3, 3)), np.empty((len(Q), 3))
        for k, q in enumerate(Q):
            R[k], p[k] = self.placement(q)
        return R, p

    def symbolic(self, q) -> tuple[ca.SX, ca.SX]:
        """``(R, p)`` as CasADi expressions of symbolic joint positions ``q``."""
        poses = joint_poses(self.model, q)
        f = self.model.frames[self.fid]
        R, p = poses[int(f.parentJoint)]
        M = f.placement
        return ca.mtimes(R, ca.DM(M.rotation)), p + ca.mtimes(R, ca.DM(M.translation))

    def reach(self) -> np.ndarray:
        """Per joint j, a bound (m) on the distance from joint j's axis to the frame's
        origin at any posture: the lengths of the joint placements between them plus the
        frame's offset (revolute joints; a prismatic joint's stroke is not bounded here,
        so such chains get ``inf``)."""
        m, f = self.model, self.model.frames[self.fid]
        out = np.zeros(self.dof)
        for j in range(1, m.njoints):
            length, k = float(np.linalg.norm(f.placement.translation)), int(f.parentJoint)
            while k > j:  # walk up from the frame's joint to joint j
                length += float(np.linalg.norm(m.jointPlacements[k].translation))
                if m.joints[k].shortname().startswith("JointModelP"):
                    length = np.inf
                k = int(m.parents[k])
            out[m.joints[j].idx_q] = length if k == j else 0.0
        return out

    def workspace(self) -> tuple[np.ndarray, float, str]:
        """A ball that holds the frame's origin at every posture: a point outside it is
        out of reach whatever the posture.

        Returns
        -------
        ndarray (3,), float, str
            The origin of the root-most joint that moves the frame (fixed in the base
            frame, m), the :meth:`reach` from it (m; ``inf`` with a prismatic joint in
            the chain) and that joint's name.
        """
        m, k = self.model, int(self.model.frames[self.fid].parentJoint)
        while int(m.parents[k]) > 0:
            k = int(m.parents[k])
        radius = float(self.reach()[m.joints[k].idx_q])
        if m.joints[k].shortname().startswith("JointModelP"):
            radius = np.inf  # its origin slides
        return m.jointPlacements[k].translation.copy(), radius, str(m.names[k])

    def speed_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """Per joint, the factors on its speed in bounds on the frame's linear (m per rad,
        or 1 for a prismatic joint) and angular speed (1 for a revolute joint): zero for
        the joints that do not carry the frame. A revolute joint moves the origin at most
        at its :meth:`reach` times its speed."""
        m, k = self.model, int(self.model.frames[self.fid].parentJoint)
        r = self.reach()
        lin, ang = np.zeros(self.dof), np.zeros(self.dof)
        while k > 0:
            i = m.joints[k].idx_q
            if m.joints[k].shortname().startswith("JointModelP"):
                lin[i] = 1.0
            else:
                lin[i], ang[i] = r[i], 1.0
            k = int(m.parents[k])
        return lin, ang

    def speed_bound(self, qd_max: np.ndarray) -> tuple[float, float]:
        """Bounds on the frame's linear (m/s) and angular (rad/s) speed when every joint
        j moves at most ``qd_max[j]`` (rad/s, m/s); for (K, dof) speeds, (K,) bounds."""
        lin, ang = self.speed_coefficients()
        qd = np.abs(np.asarray(qd_max, float))
        return qd @ lin, qd @ ang

    def solve(self, rotation: np.ndarray, position: np.ndarray, seed: np.ndarray,
              lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, float]:
        """Damped Newton from ``seed`` to the placement ``(rotation, position)``.

        Revolute joints are wrapped by 2 pi into [lower, upper] where that fits; the
        iterate is clipped to the bounds otherwise (a solution outside them is not one).

        Returns
        -------
        ndarray, float
            The posture (rad) and its residual ``|log6|`` (m and rad together).
        """
        target = pin.SE3(np.asarray(rotation, float), np.asarray(position, float))
        q = np.clip(np.asarray(seed, float).copy(), lower, upper)
        err = np.inf
        for _ in range(IK_ITERATIONS):
            pin.framesForwardKinematics(self.model, self.data, q)
            dM = target.actInv(self.data.oMf[self.fid])
            e = pin.log6(dM).vector
            err = float(np.linalg.norm(e))
            if err < IK_TOL:
                break
            J = pin.computeFrameJacobian(self.model, self.data, q, self.fid, pin.LOCAL)
            J = pin.Jlog6(dM) @ J
            step = -J.T @ np.linalg.solve(J @ J.T + IK_DAMPING * np.eye(6), e)
            q = _wrap(q + step, lower, upper)
        return q, err


def _wrap(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Each angle shifted by a multiple of 2 pi into [lower, upper] if that fits (else
    clipped): a revolute joint reaches the same placement there."""
    two_pi = 2.0 * np.pi
    k = np.ceil((lower - q) / two_pi)
    shifted = q + np.where(np.isfinite(k), k, 0.0) * two_pi
    return np.clip(np.where(shifted <= upper, shifted, q), lower, upper)
