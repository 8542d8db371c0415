"""One 1-dof joint of a URDF arm as the symbolic Newton-Euler recursion sees it (its parent, kind,
axis, placement and inertia, exactly from Pinocchio's model), and the CasADi constants it is
built from."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

Array = np.ndarray


REVOLUTE_AXES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}


PRISMATIC_AXES = {"JointModelPX": 0, "JointModelPY": 1, "JointModelPZ": 2}


UNALIGNED = {"JointModelRevoluteUnaligned": "R", "JointModelPrismaticUnaligned": "P"}


SNAP = 1e-14  # URDF rpy round-off (cos(pi/2) = 6e-17) is snapped to exact 0 / +-1


# ---------------------------------------------------------------------- helpers
def snap(a: Array) -> Array:
    a = np.array(a, dtype=float)
    a[np.abs(a) < SNAP] = 0.0
    a[np.abs(a - 1.0) < SNAP] = 1.0
    a[np.abs(a + 1.0) < SNAP] = -1.0
    return a


def sx(a: Array) -> ca.SX:
    """A numeric 3-vector or 3x3 matrix as an SX constant (exact zeros stay cheap)."""
    return ca.SX(ca.DM(np.asarray(a, dtype=float)))


class Joint:
    """What the Newton-Euler recursion needs to know about one 1-dof joint."""

    def __init__(self, name: str, parent: int, kind: str, axis: Array, placement: pin.SE3,
                 inertia: pin.Inertia):
        self.name = name
        self.parent = parent  # 0: the fixed base
        self.kind = kind  # "R" revolute or "P" prismatic
        self.axis = snap(axis / np.linalg.norm(axis))
        aligned = np.flatnonzero(self.axis)
        # +-e_k axes get the cheap closed-form rotation, others Rodrigues' formula
        self.k = int(aligned[0]) if aligned.size == 1 else None
        self.sign = float(self.axis[self.k]) if self.k is not None else 1.0
        self.R0 = sx(snap(placement.rotation))
        self.R0T = sx(snap(placement.rotation.T))
        self.p0 = sx(snap(placement.translation))
        self.mass = float(inertia.mass)
        self.lever = sx(snap(inertia.lever))
        self.Ic = sx(inertia.inertia)
        self.a = sx(self.axis)

    # rotation of a 3-vector by the joint rotation (transpose=True: by its inverse)
    def rotate(self, v: ca.SX, c: ca.SX, s: ca.SX, transpose: bool) -> ca.SX:
        if transpose:
            s = -s
        if self.k is not None:
            s = self.sign * s
            i, j = (self.k + 1) % 3, (self.k + 2) % 3
            out = [None, None, None]
            out[self.k] = v[self.k]
            out[i] = c * v[i] - s * v[j]
            out[j] = s * v[i] + c * v[j]
            return ca.vertcat(*out)
        a = self.a
        return c * v + s * ca.cross(a, v) + (1 - c) * ca.dot(a, v) * a

    def motion_to_child(self, lin: ca.SX, ang: ca.SX, q: ca.SX, c, s):
        """``liMi^{-1}`` acting on a parent-frame motion vector."""
        lin = ca.mtimes(self.R0T, lin - ca.cross(self.p0, ang))
        ang = ca.mtimes(self.R0T, ang)
        if self.kind == "R":
            return self.rotate(lin, c, s, True), self.rotate(ang, c, s, True)
        return lin - ca.cross(q * self.a, ang), ang

    def force_to_parent(self, f: ca.SX, n: ca.SX, q: ca.SX, c, s):
        """``liMi`` acting on a child-frame force vector."""
        if self.kind == "R":
            f, n = self.rotate(f, c, s, False), self.rotate(n, c, s, False)
        else:
            n = n + ca.cross(q * self.a, f)
        f = ca.mtimes(self.R0, f)
        n = ca.mtimes(self.R0, n) + ca.cross(self.p0, f)
        return f, n

    def apply_inertia(self, lin: ca.SX, ang: ca.SX):
        """Spatial inertia times a motion vector: momentum (linear, angular about origin)."""
        h = self.mass * (lin - ca.cross(self.lever, ang))
        return h, ca.mtimes(self.Ic, ang) + ca.cross(self.lever, h)
