"""Planar serial arms with revolute joints, gravity in the plane of motion.

Joint angles are relative (theta_j measured from link j-1), theta_1 from the
horizontal x axis; gravity acts along -y. Dynamics come from the Lagrangian,
differentiated exactly by CasADi.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .base import RobotModel

STANDARD_GRAVITY = 9.81  # m/s^2, the value that reproduces the paper's static efforts


@dataclass(frozen=True)
class PlanarLink:
    """One link of a planar arm.

    Attributes
    ----------
    length : float
        Distance from this link's joint to the next joint (m).
    mass : float
        Link mass (kg).
    com : float
        Distance from this link's joint to its centre of mass, along the link (m).
    inertia : float
        Moment of inertia about the centre of mass, normal to the plane (kg*m^2).
    """

    length: float
    mass: float
    com: float
    inertia: float

    def __post_init__(self):
        for label in ("length", "mass", "inertia"):
            v = getattr(self, label)
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"link {label} must be finite and >= 0, got {v}")
        if not np.isfinite(self.com):
            raise ValueError(f"link com must be finite, got {self.com}")


@dataclass(frozen=True)
class Payload:
    """A point mass (optionally with its own inertia) rigidly attached to a frame.

    Attributes
    ----------
    mass : float
        Payload mass (kg), >= 0.
    offset : tuple of float
        Position of the payload's centre of mass in the frame it is attached to (m).
    inertia : float or 3x3 array
        Rotational inertia about the payload's centre of mass (kg*m^2); planar arms take
        the scalar about the plane normal.
    frame : str or None
        Name of the frame (URDF arms); ``None`` means the arm's tip.
    """

    mass: float
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: float | tuple = 0.0
    frame: str | None = None

    def __post_init__(self):
        if not np.isfinite(self.mass) or self.mass < 0:
            raise ValueError(f"payload mass must be finite and >= 0 kg, got {self.mass}")
        if not np.all(np.isfinite(np.asarray(self.offset, dtype=float))):
            raise ValueError(f"payload offset must be finite, got {self.offset}")
        if not np.all(np.isfinite(np.asarray(self.inertia, dtype=float))):
            raise ValueError(f"payload inertia must be finite (kg*m^2), got {self.inertia}")
        if np.any(np.linalg.eigvalsh(np.atleast_2d(np.asarray(self.inertia, float))) < -1e-12):
            raise ValueError("payload inertia must be positive semi-definite")


class PlanarArm(RobotModel):
    """A planar serial arm of revolute joints.

    Parameters
    ----------
    links : sequence of PlanarLink
        Links from the base outwards.
    payload : Payload, optional
        Point mass at the tip of the last link (offset along the last link's axis is
        ``payload.offset[0]``, measured from the tip).
    gravity : float
        Magnitude of gravity along -y (m/s^2).
    joint_names : sequence of str, optional
        Defaults to ``joint1``, ``joint2``, ...
    name : str
        Robot name.
    """

    def __init__(self, links: Sequence[PlanarLink], payload: Payload | None = None,
                 gravity: float = STANDARD_GRAVITY, joint_names: Sequence[str] | None = None,
                 name: str = "planar"):
        if len(links) < 1:
            raise ValueError("a planar arm needs at least one link")
        self.links = tuple(links)
        self.payload = payload
        self.name = name
        self._init_args = (self.links, payload, gravity,
                           None if joint_names is None else tuple(joint_names), name)
        self._g = float(gravity)
        names = joint_names or [f"joint{i + 1}" for i in range(len(links))]
        if len(names) != len(links):
            raise ValueError(f"joint_names has {len(names)} names for {len(links)} links")
        super().__init__(names, (0.0, -self._g, 0.0))

    def __reduce__(self):
        # Rebuild from the constructor arguments (CasADi functions are made in __init__).
        return (type(self), self._init_args)

    def effective_links(self) -> tuple[PlanarLink, ...]:
        """Links with the payload folded into the last one (mass, centre, inertia)."""
        if self.payload is None or self.payload.mass == 0.0:
            return self.links
        last = self.links[-1]
        mp = self.payload.mass
        xp = last.length + float(self.payload.offset[0])
        m = last.mass + mp
        com = (last.mass * last.com + mp * xp) / m
        ip = float(np.asarray(self.payload.inertia, float).reshape(-1)[-1])
        inertia = last.inertia + last.mass * (last.com - com) ** 2 + mp * (xp - com) ** 2 + ip
        return (*self.links[:-1], PlanarLink(last.length, m, com, inertia))

    def _inverse_dynamics_expr(self, q, qd, qdd):
        links = self.effective_links()
        n = len(links)
        # Kinetic and potential energy, then Euler-Lagrange with exact CasADi derivatives.
        kin = 0
        pot = 0
        x = y = 0
        phi = 0
        phid = 0
        vx = vy = 0
        for j, link in enumerate(links):
            phi = phi + q[j]
            phid = phid + qd[j]
            cx = x + link.com * ca.cos(phi)
            cy = y + link.com * ca.sin(phi)
            cvx = vx - link.com * ca.sin(phi) * phid
            cvy = vy + link.com * ca.cos(phi) * phid
            kin += 0.5 * link.mass * (cvx**2 + cvy**2) + 0.5 * link.inertia * phid**2
            pot += link.mass * self._g * cy
            x = x + link.length * ca.cos(phi)
            y = y + link.length * ca.sin(phi)
            vx = vx - link.length * ca.sin(phi) * phid
            vy = vy + link.length * ca.cos(phi) * phid
        del cx
        lag = kin - pot
        dl_dqd = ca.gradient(lag, qd)
        dl_dq = ca.gradient(lag, q)
        # d/dt (dL/dqd) = d(dL/dqd)/dq * qd + d(dL/dqd)/dqd * qdd
        ddt = ca.jtimes(dl_dqd, q, qd) + ca.jtimes(dl_dqd, qd, qdd)
        tau = ddt - dl_dq
        return ca.simplify(tau) if n <= 2 else tau

    # -------------------------------------------------------------- kinematics
    def joint_positions(self, q: np.ndarray) -> np.ndarray:
        """Positions (m) of every joint and the tip: ``(K, dof + 1, 3)`` for ``q`` of (K, dof).

        Parameters
        ----------
        q : ndarray
            Joint positions (rad), ``(dof,)`` or ``(K, dof)``.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        phi = np.cumsum(q, axis=1)
        lengths = np.array([link.length for link in self.links])
        dx = lengths * np.cos(phi)
        dy = lengths * np.sin(phi)
        pts = np.zeros((q.shape[0], self.dof + 1, 3))
        pts[:, 1:, 0] = np.cumsum(dx, axis=1)
        pts[:, 1:, 1] = np.cumsum(dy, axis=1)
        return pts

    def payload_position(self, q: np.ndarray) -> np.ndarray | None:
        """Payload position (m), ``(K, 3)``, or ``None`` without a payload.

        Parameters
        ----------
        q : ndarray
            Joint positions (rad), ``(dof,)`` or ``(K, dof)``.
        """
        if self.payload is None:
            return None
        q = np.atleast_2d(np.asarray(q, dtype=float))
        pts = self.joint_positions(q)
        phi = np.sum(q, axis=1)
        off = float(self.payload.offset[0])
        out = pts[:, -1, :].copy()
        out[:, 0] += off * np.cos(phi)
        out[:, 1] += off * np.sin(phi)
        return out

    def pinocchio_model(self):
        """An equivalent Pinocchio model (revolute-z joints, gravity along -y).

        Used as an independent reference in tests and for forward simulation.
        """
        import pinocchio as pin

        model = pin.Model()
        model.gravity.linear = np.array([0.0, -self._g, 0.0])
        parent = 0
        placement = pin.SE3.Identity()
        for j, link in enumerate(self.effective_links()):
            parent = model.addJoint(parent, pin.JointModelRZ(), placement, self.joint_names[j])
            inertia = pin.Inertia(link.mass, np.array([link.com, 0.0, 0.0]),
                                  np.diag([0.0, 0.0, link.inertia]))
            model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
            placement = pin.SE3(np.eye(3), np.array([link.length, 0.0, 0.0]))
        return model

    def forward_dynamics_reference(self):
        import pinocchio as pin

        model = self.pinocchio_model()
        data = model.createData()

        def aba(q, qd, tau):
            return pin.aba(model, data, np.asarray(q, float), np.asarray(qd, float),
                           np.asarray(tau, float)).copy()

        return aba

    def describe(self) -> dict:
        d = super().describe()
        d["links"] = [vars(link) | {} for link in self.links]
        d["payload"] = None if self.payload is None else {
            "mass_kg": self.payload.mass, "offset_m": list(map(float, self.payload.offset)),
            "frame": self.payload.frame or "tip"}
        return d


# Paper, Table 2 (SI units). The paper folds the payload into m2, a2, I2 and gives no
# length for link 2; L2 below is only used to place an *extra* payload and to draw the arm.
PAPER_TABLE2 = {"L1": 0.250, "a1": 0.198, "a2": 0.143, "m1": 0.193, "m2": 0.115,
                "I1": 1.149e-3, "I2": 4.993e-4}
DEFAULT_L2 = 2 * PAPER_TABLE2["a2"]  # 0.286 m: a uniform link has its centre at mid-length


class PlanarRR(PlanarArm):
    """The paper's planar RR manipulator (Gallant & Gosselin 2016, Table 2, Fig. 2).

    Parameters
    ----------
    payload_mass : float
        Extra point mass (kg) at the tip of link 2, on top of the paper's link 2 (which
        already includes the paper's payload).
    link2_length : float
        Distance from joint 2 to the tip where the extra payload sits (m); default
        ``2 * a2 = 0.286`` m, since Table 2 gives no length for link 2.
    gravity : float
        Gravity (m/s^2) along -y, in the plane of motion; angles are measured from the
        horizontal, so the static effort is the holding torque at theta1 = theta2 = 0.
    """

    name = "planar_rr"

    def __init__(self, payload_mass: float = 0.0, link2_length: float = DEFAULT_L2,
                 gravity: float = STANDARD_GRAVITY, payload_inertia: float = 0.0):
        p = PAPER_TABLE2
        if not np.isfinite(link2_length) or link2_length <= 0:
            raise ValueError(f"link2_length must be > 0 m, got {link2_length}")
        links = [PlanarLink(p["L1"], p["m1"], p["a1"], p["I1"]),
                 PlanarLink(link2_length, p["m2"], p["a2"], p["I2"])]
        payload = Payload(payload_mass, inertia=payload_inertia) if payload_mass else None
        super().__init__(links, payload=payload, gravity=gravity, name="planar_rr")
        self.payload_mass = float(payload_mass)
        self._init_args = (payload_mass, link2_length, gravity, payload_inertia)

    def _inverse_dynamics_expr(self, q, qd, qdd):
        # Closed form of the two-link equations (the generic Lagrangian is ~4x larger as
        # an expression, and the NLP's derivatives scale with it).
        l1, l2 = self.effective_links()
        g = self._g
        c2, s2 = ca.cos(q[1]), ca.sin(q[1])
        h = l2.mass * l1.length * l2.com
        m22 = l2.inertia + l2.mass * l2.com**2
        m12 = m22 + h * c2
        m11 = l1.inertia + l1.mass * l1.com**2 + l2.mass * l1.length**2 + m12 + h * c2
        grav2 = g * l2.mass * l2.com * ca.cos(q[0] + q[1])
        grav1 = g * (l1.mass * l1.com + l2.mass * l1.length) * ca.cos(q[0]) + grav2
        tau1 = m11 * qdd[0] + m12 * qdd[1] - h * s2 * (2 * qd[0] * qd[1] + qd[1]**2) + grav1
        tau2 = m12 * qdd[0] + m22 * qdd[1] + h * s2 * qd[0]**2 + grav2
        return ca.vertcat(tau1, tau2)

    def with_payload(self, mass: float) -> PlanarRR:
        """The same arm carrying an extra ``mass`` kg at the tip of link 2.

        Parameters
        ----------
        mass : float
            Payload mass (kg, >= 0) at the tip.
        """
        return PlanarRR(mass, self.links[1].length, self._g)
