"""Convex primitives in a frame of their own, and their poses (numeric or CasADi).

Every primitive is centred at its frame's origin with its axis along the frame's z:

* ``sphere``: radius ``r``;
* ``capsule``: the points within ``r`` of the segment from -l z to +l z (``l`` its half
  length);
* ``box``: half edge lengths ``(hx, hy, hz)``;
* ``cylinder``: radius ``r``, half length ``l`` along z;
* ``plane``: the half-space z <= 0 (the floor: its frame's z points up).

:class:`Prim` is the shape and its pose in a parent frame (a joint frame, or the world
for obstacles); :meth:`Prim.placed` gives its pose in the world as CasADi expressions of
the parent frame's pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

KINDS = ("sphere", "capsule", "box", "cylinder", "plane")


def rpy_matrix(rpy) -> np.ndarray:
    """Rotation matrix of roll, pitch, yaw (rad), URDF convention ``Rz(y) Ry(p) Rx(r)``;
    one angle is a yaw (planar)."""
    if rpy is None:
        return np.eye(3)
    rpy = tuple(float(a) for a in rpy)
    r, p, y = (0.0, 0.0, rpy[0]) if len(rpy) == 1 else rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def z_to(axis) -> np.ndarray:
    """A rotation taking the z axis to the unit vector ``axis``."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    z = np.array([0.0, 0.0, 1.0])
    v, c = np.cross(z, a), float(z @ a)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


@dataclass(frozen=True, eq=False)
class Prim:
    """A convex primitive and its pose in a parent frame.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    dims : tuple of float
        ``(r,)`` sphere, ``(r, l)`` capsule and cylinder (l: half length), ``(hx, hy, hz)``
        box, ``()`` plane (m).
    R : ndarray
        Orientation (3 x 3) in the parent frame.
    p : ndarray
        Origin (3,) in the parent frame (m).
    """

    kind: str
    dims: tuple
    R: np.ndarray
    p: np.ndarray

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown primitive kind {self.kind!r}")
        object.__setattr__(self, "R", np.asarray(self.R, float).reshape(3, 3))
        object.__setattr__(self, "p", np.asarray(self.p, float).reshape(3))
        object.__setattr__(self, "dims", tuple(float(d) for d in self.dims))

    @staticmethod
    def capsule(a, b, r: float) -> Prim:
        """The capsule of radius ``r`` around the segment ``a``-``b`` (a sphere if a = b)."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        half = 0.5 * float(np.linalg.norm(b - a))
        if half < 1e-9:
            return Prim("sphere", (r,), np.eye(3), 0.5 * (a + b))
        return Prim("capsule", (r, half), z_to(b - a), 0.5 * (a + b))

    def radius(self) -> float:
        """Radius (m) of a sphere about the origin containing the primitive (inf: plane)."""
        d = self.dims
        if self.kind == "sphere":
            return d[0]
        if self.kind == "capsule":
            return d[0] + d[1]
        if self.kind == "box":
            return float(np.linalg.norm(d))
        if self.kind == "cylinder":
            return math.hypot(d[0], d[1])
        return math.inf

    def moved(self, R: np.ndarray, p: np.ndarray) -> Prim:
        """The same primitive with its pose expressed in a frame where the current parent
        frame has pose (R, p) (numeric)."""
        R, p = np.asarray(R, float), np.asarray(p, float)
        return Prim(self.kind, self.dims, R @ self.R, R @ self.p + p)

    def placed(self, R, p) -> Placed:
        """World pose as CasADi expressions, given the parent frame's world pose (R, p)."""
        if isinstance(R, np.ndarray):
            R, p = ca.DM(R), ca.DM(p)
        return Placed(self, ca.mtimes(R, ca.DM(self.R)), ca.mtimes(R, ca.DM(self.p)) + p)

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"kind": self.kind, "dims_m": list(self.dims), "R": self.R.tolist(),
                "p_m": self.p.tolist()}

    @staticmethod
    def from_dict(d: dict) -> Prim:
        """Inverse of :meth:`to_dict`."""
        return Prim(d["kind"], tuple(d["dims_m"]), np.array(d["R"]), np.array(d["p_m"]))


@dataclass(frozen=True, eq=False)
class Placed:
    """A primitive at a world pose given by CasADi expressions (R 3 x 3, p 3 x 1)."""

    prim: Prim
    R: ca.SX
    p: ca.SX

    @property
    def kind(self) -> str:
        return self.prim.kind

    @property
    def dims(self) -> tuple:
        return self.prim.dims

    def axis(self, i: int = 2):
        """The i-th axis of the primitive's frame in the world."""
        return self.R[:, i]

    def ends(self):
        """Segment end points (a sphere: its centre twice)."""
        if self.kind == "sphere":
            return self.p, self.p
        half = self.dims[1] * self.axis(2)
        return self.p - half, self.p + half
