"""The robot model interface every arm implements.

A robot is its inverse dynamics ``tau = A(q) qdd + b(q, qd) + c(q)`` (paper eq. 2),
available both symbolically (CasADi, for exact derivatives in the optimiser) and
numerically on batches of samples (for verification). Everything else -- mass matrix,
bias forces, forward dynamics, static effort -- is derived from it here, so a new robot
only implements :meth:`RobotModel._inverse_dynamics_expr`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import casadi as ca
import numpy as np

Array = np.ndarray


# the dynamics' CasADi functions per robot description (a URDF arm read again, as every
# spec of a warm process's requests does, or with another payload mass and back)
_DYNAMICS: dict = {}


class RobotModel(ABC):
    """A serial robot arm described by its inverse dynamics.

    Subclasses set :attr:`name`, :attr:`joint_names` and :attr:`gravity` and implement
    :meth:`_inverse_dynamics_expr`. All quantities are SI: rad, rad/s, rad/s^2, N*m.
    """

    name: str = "robot"

    def __init__(self, joint_names: Sequence[str], gravity: Sequence[float]):
        self.joint_names: tuple[str, ...] = tuple(joint_names)
        if len(set(self.joint_names)) != len(self.joint_names):
            raise ValueError(f"joint names must be unique, got {self.joint_names}")
        self.gravity = np.asarray(gravity, dtype=float).reshape(3)
        key = self._dynamics_key()
        built = _DYNAMICS.get(key) if key is not None else None
        if built is None:
            built = self._dynamics_functions()
            if key is not None:
                if len(_DYNAMICS) > 256:
                    _DYNAMICS.clear()
                _DYNAMICS[key] = built
        self._id, self._mass, self._bias, self._fd = built
        self._maps: dict[int, ca.Function] = {}

    def _dynamics_key(self):
        """What the dynamics depend on, for robots built again with the same description
        (the functions are shared then); None: not shared."""
        return None

    def _dynamics_functions(self) -> tuple[ca.Function, ...]:
        """Inverse dynamics, mass matrix, bias and forward dynamics as CasADi functions."""
        n = self.dof
        q, qd, qdd = (ca.SX.sym(s, n) for s in ("q", "qd", "qdd"))
        tau = self._inverse_dynamics_expr(q, qd, qdd)
        id_ = ca.Function("inverse_dynamics", [q, qd, qdd], [tau], ["q", "qd", "qdd"], ["tau"])
        mass = ca.jacobian(tau, qdd)  # exact: tau is affine in qdd
        bias = ca.substitute(tau, qdd, ca.DM.zeros(n))
        mass_f = ca.Function("mass_matrix", [q], [ca.substitute(mass, qd, ca.DM.zeros(n))])
        bias_f = ca.Function("bias", [q, qd], [bias])
        tau_in = ca.SX.sym("tau", n)
        qdd_fd = ca.solve(ca.substitute(mass, qd, ca.DM.zeros(n)), tau_in - bias)
        return id_, mass_f, bias_f, ca.Function("forward_dynamics", [q, qd, tau_in], [qdd_fd])

    # ------------------------------------------------------------------ interface
    @property
    def dof(self) -> int:
        """Number of actuated joints."""
        return len(self.joint_names)

    @abstractmethod
    def _inverse_dynamics_expr(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> ca.SX:
        """Symbolic joint torques (dof x 1) for symbolic joint states."""

    # ------------------------------------------------------------------ symbolic
    def inverse_dynamics_sym(self, q, qd, qdd):
        """Symbolic inverse dynamics.

        Parameters
        ----------
        q, qd, qdd : casadi.SX or casadi.MX
            Either ``dof x 1`` or ``dof x K`` (K samples as columns).

        Returns
        -------
        casadi.SX or casadi.MX
            Joint torques in N*m, same shape as the inputs.
        """
        k = q.shape[1]
        if k == 1:
            return self._id(q, qd, qdd)
        return self._mapped(k)(q, qd, qdd)

    def _mapped(self, k: int) -> ca.Function:
        if k not in self._maps:
            self._maps[k] = self._id.map(k)
        return self._maps[k]

    @property
    def inverse_dynamics_function(self) -> ca.Function:
        """The CasADi function ``(q, qd, qdd) -> tau`` for one sample."""
        return self._id

    # ------------------------------------------------------------------ numeric
    def inverse_dynamics(self, q: Array, qd: Array, qdd: Array) -> Array:
        """Joint torques in N*m for states given as ``(dof,)`` or ``(K, dof)`` arrays.

        Parameters
        ----------
        q : ndarray
            Joint positions (rad), ``(dof,)`` or ``(K, dof)``.
        qd : ndarray
            Joint velocities (rad/s), same shape as ``q``.
        qdd : ndarray
            Joint accelerations (rad/s^2), same shape as ``q``.
        """
        q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
        single = q.ndim == 1
        q2, qd2, qdd2 = (np.atleast_2d(a) for a in (q, qd, qdd))
        for label, a in (("q", q2), ("qd", qd2), ("qdd", qdd2)):
            if a.shape[1] != self.dof:
                raise ValueError(f"{label} must have {self.dof} columns, got shape {a.shape}")
        tau = np.asarray(self._mapped(q2.shape[0])(q2.T, qd2.T, qdd2.T)).T
        return tau[0] if single else tau

    __call__ = inverse_dynamics  # toppra-style callable: robot(q, qd, qdd) -> tau

    def mass_matrix(self, q: Array) -> Array:
        """Joint-space inertia matrix A(q) in kg*m^2.

        Parameters
        ----------
        q : ndarray
            Joint positions (rad), ``(dof,)``.
        """
        return np.asarray(self._mass(np.asarray(q, dtype=float)))

    def bias(self, q: Array, qd: Array) -> Array:
        """Coriolis, centrifugal and gravity torques b(q, qd) + c(q) in N*m.

        Parameters
        ----------
        q : ndarray
            Joint positions (rad), ``(dof,)``.
        qd : ndarray
            Joint velocities (rad/s), ``(dof,)``.
        """
        return np.asarray(self._bias(q, qd)).ravel()

    def gravity_torque(self, q: Array) -> Array:
        """Torques c(q) that hold the arm still at posture ``q`` (N*m).

        Parameters
        ----------
        q : ndarray
            Joint positions (rad), ``(dof,)``.
        """
        return self.bias(q, np.zeros(self.dof))

    def forward_dynamics(self, q: Array, qd: Array, tau: Array) -> Array:
        """Joint accelerations (rad/s^2) produced by torques ``tau`` at state (q, qd).

        Parameters
        ----------
        q : ndarray
            Joint positions (rad), ``(dof,)``.
        qd : ndarray
            Joint velocities (rad/s), ``(dof,)``.
        tau : ndarray
            Joint torques (N*m), ``(dof,)``.
        """
        return np.asarray(self._fd(q, qd, tau)).ravel()

    def static_effort(self, q: Array | None = None) -> Array:
        """Absolute holding torques at a posture (N*m), the paper's *static effort*.

        The default posture is the robot's :meth:`reference_posture` (for the planar
        RR arm: both links horizontal, theta1 = theta2 = 0, paper section 3.2.4).

        Parameters
        ----------
        q : ndarray, optional
            Posture (rad); default :meth:`reference_posture`.
        """
        if q is None:
            q = self.reference_posture()
        return np.abs(self.gravity_torque(np.asarray(q, dtype=float)))

    def reference_posture(self) -> Array:
        """Posture at which percentages of static effort are taken (default all zeros)."""
        return np.zeros(self.dof)

    def joint_index(self, name: str) -> int:
        """Index of a joint by name; raises ``KeyError`` naming the unknown joint.

        Parameters
        ----------
        name : str
            Joint name.
        """
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise KeyError(f"unknown joint {name!r}; this robot has {list(self.joint_names)}")\
                from None

    def describe(self) -> dict:
        """JSON-ready description of the robot (name, joints, gravity)."""
        return {"name": self.name, "joint_names": list(self.joint_names),
                "gravity_m_s2": self.gravity.tolist()}

    def forward_dynamics_reference(self):
        """An independent forward-dynamics callable ``(q, qd, tau) -> qdd`` for verification.

        Robots that have a Pinocchio model return its ABA here, so the forward simulation
        in :mod:`strongarm.certify.verification` does not reuse the planner's own
        equations. The default falls back to :meth:`forward_dynamics`.
        """
        return self.forward_dynamics
