"""Forward kinematics of every joint frame as CasADi expressions of q.

Written from a Pinocchio model's joint placements and joint types (Pinocchio's own
CasADi bindings are not in the PyPI wheel): ``oMi = oMparent * jointPlacement_i *
M_joint(q_i)``. The numeric reference is ``pinocchio.forwardKinematics`` (a test compares
them).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

_REVOLUTE = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}
_PRISMATIC = {"JointModelPX": 0, "JointModelPY": 1, "JointModelPZ": 2}


def joint_axes(model) -> list[tuple[str, np.ndarray]]:
    """Per joint 1..n of a Pinocchio model: ``("R" | "P", unit axis in its own frame)``."""
    out = []
    for i in range(1, model.njoints):
        jm = model.joints[i]
        short = jm.shortname()
        if short in _REVOLUTE:
            out.append(("R", np.eye(3)[_REVOLUTE[short]]))
        elif short in _PRISMATIC:
            out.append(("P", np.eye(3)[_PRISMATIC[short]]))
        elif short == "JointModelRevoluteUnaligned":
            out.append(("R", np.asarray(jm.extract().axis, float)))
        elif short == "JointModelPrismaticUnaligned":
            out.append(("P", np.asarray(jm.extract().axis, float)))
        else:
            raise ValueError(f"joint {model.names[i]!r} has unsupported type {short} for the "
                             "scene's kinematics (revolute and prismatic joints only)")
    return out


def _rotation(axis: np.ndarray, c, s):
    """Rotation by angle (cos c, sin s) about a unit axis (Rodrigues), exact zeros kept."""
    k = np.flatnonzero(np.abs(axis) > 0)
    if k.size == 1:
        i = int(k[0])
        j, m = (i + 1) % 3, (i + 2) % 3
        s = s * float(np.sign(axis[i]))
        R = ca.SX.zeros(3, 3)
        R[i, i] = 1.0
        R[j, j], R[j, m], R[m, j], R[m, m] = c, -s, s, c
        return R
    a = ca.DM(axis)
    K = ca.skew(a)
    return ca.DM.eye(3) + s * K + (1 - c) * ca.mtimes(K, K)


def joint_poses(model, q) -> list[tuple[ca.SX, ca.SX]]:
    """World pose ``(R, p)`` of every joint frame (index 0: the base) for symbolic ``q``.

    Parameters
    ----------
    model : pinocchio.Model
        Revolute and prismatic 1-dof joints, ``q[i - 1]`` the position of joint i.
    q : casadi.SX
        Joint positions (rad, m), ``(model.nq, 1)``.

    Returns
    -------
    list of (casadi.SX 3 x 3, casadi.SX 3 x 1)
    """
    axes = joint_axes(model)
    poses: list = [(ca.SX.eye(3), ca.SX.zeros(3, 1))]
    for i in range(1, model.njoints):
        kind, axis = axes[i - 1]
        M = model.jointPlacements[i]
        Rp, pp = poses[int(model.parents[i])]
        R0 = ca.mtimes(Rp, ca.DM(_clean(M.rotation)))
        p0 = pp + ca.mtimes(Rp, ca.DM(_clean(M.translation)))
        qi = q[model.joints[i].idx_q]
        if kind == "R":
            poses.append((ca.mtimes(R0, _rotation(axis, ca.cos(qi), ca.sin(qi))), p0))
        else:
            poses.append((R0, p0 + ca.mtimes(R0, ca.DM(axis)) * qi))
    return poses


def _clean(a: np.ndarray) -> np.ndarray:
    """Round-off of URDF rpy (cos(pi/2) = 6e-17) snapped to exact 0 / +-1."""
    a = np.array(a, dtype=float)
    for v in (0.0, 1.0, -1.0):
        a[np.abs(a - v) < 1e-14] = v
    return a


def joint_pose_function(model) -> ca.Function:
    """``q -> [R_0, p_0, R_1, p_1, ...]`` numerically (tests, boundary checks)."""
    q = ca.SX.sym("q", model.nq)
    out = []
    for R, p in joint_poses(model, q):
        out += [R, p]
    return ca.Function("joint_poses", [q], out)
