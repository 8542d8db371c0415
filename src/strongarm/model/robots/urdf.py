"""Serial arms loaded from URDF files, with symbolic Newton-Euler inverse dynamics.

The kinematic and inertial data come from Pinocchio (``pin.buildModelFromUrdf``); the
symbolic inverse dynamics used by the optimiser are a recursive Newton-Euler algorithm
written here in CasADi (Pinocchio's own CasADi bindings are not part of the PyPI wheel).
Pinocchio itself is kept as the numeric reference: :meth:`URDFRobot.pinocchio_model`
returns the model (payload included) for ``pin.rnea`` / ``pin.aba`` checks, and
:meth:`URDFRobot.forward_dynamics_reference` is its ABA.

Conventions follow Pinocchio: spatial vectors are ``(linear, angular)``, every body's
quantities are expressed in its joint frame, and ``liMi = jointPlacement * M_joint(q)``
maps child-frame coordinates to parent-frame coordinates.
"""

from __future__ import annotations

import importlib.metadata
import math
import os
import site
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

from .base import RobotModel
from .joints import PRISMATIC_AXES, REVOLUTE_AXES, UNALIGNED, Array, Joint, snap, sx
from .planar import Payload

_CONTINUOUS = ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ",
               "JointModelRevoluteUnboundedUnaligned")

#: URDFs shipped by the ``example-robot-data`` wheel, relative to its ``robots`` folder.
EXAMPLE_ROBOTS: dict[str, str] = {
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
}

#: Actuated joints used by :func:`example_robot` (``None``: every 1-dof joint).
EXAMPLE_JOINTS: dict[str, tuple[str, ...] | None] = {
    "ur3": None,
    "ur5": None,
    "ur10": None,
    "panda": tuple(f"panda_joint{i}" for i in range(1, 8)),  # fingers locked (closed)
}


def _payload_inertia(inertia) -> Array:
    a = np.asarray(inertia, dtype=float)
    if a.ndim == 0:
        return float(a) * np.eye(3)  # scalar: isotropic
    if a.shape != (3, 3):
        raise ValueError(f"payload inertia must be a scalar or a 3x3 matrix (kg*m^2), "
                         f"got shape {a.shape}")
    if not np.all(np.isfinite(a)) or not np.allclose(a, a.T, atol=1e-12):
        raise ValueError("payload inertia must be a finite symmetric 3x3 matrix (kg*m^2)")
    if np.any(np.linalg.eigvalsh(a) < -1e-12):
        raise ValueError("payload inertia must be positive semi-definite")
    return a


def _load_urdf(path: Path) -> pin.Model:
    if not path.is_file():
        raise ValueError(f"could not parse URDF {str(path)!r}: no such file")
    _check_inertials(path)
    try:
        return pin.buildModelFromUrdf(str(path))
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError on bad XML
        raise ValueError(f"could not parse URDF {str(path)!r}: {exc}") from exc


def _check_inertials(path: Path) -> None:
    """Every link's ``<inertial>``: a finite mass >= 0 kg and a finite, symmetric positive
    semi-definite inertia (kg*m^2). Read from the XML itself, because Pinocchio turns a
    ``nan`` mass into a massless link without a word."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"could not parse URDF {str(path)!r}: {exc}") from None
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        where = f"URDF {str(path)!r}, link {link.get('name')!r}"
        mass = inertial.find("mass")
        try:
            m = float(mass.get("value")) if mass is not None else 0.0
        except (TypeError, ValueError):
            raise ValueError(f"{where}: mass is not a number") from None
        if not (math.isfinite(m) and m >= 0):
            raise ValueError(f"{where}: mass must be finite and >= 0 kg, got {m}")
        ine = inertial.find("inertia")
        if ine is None:
            continue
        try:
            v = {k: float(ine.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        except ValueError:
            raise ValueError(f"{where}: inertia values must be numbers (kg*m^2)") from None
        I = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                      [v["ixz"], v["iyz"], v["izz"]]])
        if not np.all(np.isfinite(I)):
            raise ValueError(f"{where}: inertia must be finite (kg*m^2)")
        if np.linalg.eigvalsh(I).min() < -1e-9 * max(1.0, np.abs(I).max()):
            raise ValueError(f"{where}: inertia must be positive semi-definite (kg*m^2), "
                             f"eigenvalues {np.linalg.eigvalsh(I).round(9).tolist()}")


# ---------------------------------------------------------------------- robot
def _actuated(full: pin.Model, joints: Sequence[str] | None) -> tuple[list[str], list[int]]:
    """The actuated joints (default: every 1-dof joint) and their ids in ``full``, refused
    when unknown, repeated, continuous, multi-dof or out of kinematic-tree order."""
    all_joints = list(full.names)[1:]
    if joints is None:
        joints = [full.names[i] for i in range(1, full.njoints) if full.joints[i].nv == 1]
    joints = [str(j) for j in joints]
    if not joints:
        raise ValueError("a URDFRobot needs at least one actuated joint")
    seen = set()
    for j in joints:
        if j in seen:
            raise ValueError(f"joint {j!r} is listed more than once in joints={joints}")
        seen.add(j)
        if not full.existJointName(j):
            raise KeyError(f"unknown joint {j!r}; the URDF has joints {all_joints}")
    ids = [full.getJointId(j) for j in joints]
    for j, jid in zip(joints, ids, strict=True):
        jm = full.joints[jid]
        if jm.shortname() in _CONTINUOUS:
            raise ValueError(f"joint {j!r} is continuous (nq=2), which is not supported "
                             "as an actuated joint; lock it with fixed_positions")
        if jm.nv != 1 or jm.nq != 1:
            raise ValueError(f"joint {j!r} ({jm.shortname()}) is not a 1-dof joint")
    if ids != sorted(ids):
        expected = [full.names[i] for i in sorted(ids)]
        raise ValueError(f"joints must be listed in kinematic-tree order: got {joints}, "
                         f"expected {expected}")
    return joints, ids


def _locked_posture(full: pin.Model, fixed: Mapping[str, float], actuated: set[str]
                    ) -> np.ndarray:
    """``full``'s neutral configuration with the locked joints at their given positions
    (each checked: known, not actuated, finite, 1-dof, within its URDF limits)."""
    all_joints = list(full.names)[1:]
    q_ref = pin.neutral(full)
    for j, value in fixed.items():
        if not full.existJointName(j):
            raise KeyError(f"fixed_positions names unknown joint {j!r}; the URDF has "
                           f"joints {all_joints}")
        if j in actuated:
            raise ValueError(f"joint {j!r} is actuated and cannot also be in "
                             "fixed_positions")
        value = float(value)
        if not np.isfinite(value):
            raise ValueError(f"fixed_positions[{j!r}] must be finite, got {value}")
        jm = full.joints[full.getJointId(j)]
        if jm.nv != 1:
            raise ValueError(f"fixed_positions[{j!r}]: joint {j!r} has {jm.nv} dof, only "
                             "1-dof joints can be given a position")
        if jm.nq == 2:  # continuous: (cos, sin)
            q_ref[jm.idx_q:jm.idx_q + 2] = (np.cos(value), np.sin(value))
        else:
            lo = float(full.lowerPositionLimit[jm.idx_q])
            hi = float(full.upperPositionLimit[jm.idx_q])
            if lo <= hi and not (lo - 1e-9 <= value <= hi + 1e-9):  # a posture the
                raise ValueError(  # arm cannot take; MoveIt requests clamp with a note
                    f"fixed_positions[{j!r}] = {value:.6g} is outside the joint's URDF "
                    f"limits [{lo:.6g}, {hi:.6g}] (rad or m)")
            q_ref[jm.idx_q] = value
    return q_ref


class URDFRobot(RobotModel):
    """A fixed-base serial (or tree) arm read from a URDF file.

    Parameters
    ----------
    urdf_path : str or path-like
        The URDF file. Only kinematics and inertias are read (meshes are not needed).
    joints : sequence of str, optional
        The actuated joints, by URDF joint name, in kinematic-tree order (the order of
        ``q``). Default: every 1-dof joint of the model.
    fixed_positions : dict of str to float, optional
        Positions (rad or m) at which the non-actuated joints are locked; unlisted ones
        are locked at 0. The reduced model is built with ``pin.buildReducedModel``.
    payload : Payload, optional
        A point mass (with optional inertia about its centre, a scalar meaning isotropic
        or a 3x3 matrix in the frame's axes) at ``payload.offset`` metres in the Pinocchio
        frame ``payload.frame`` (a link or joint name). ``frame=None`` means the child link
        of the last actuated joint. It is added to the inertia of that frame's parent joint.
    gravity : sequence of 3 floats, optional
        Gravity in the base frame (m/s^2); default Pinocchio's ``[0, 0, -9.81]``.
    name : str, optional
        Robot name; default the URDF's robot name.

    Raises
    ------
    ValueError
        If the URDF is missing or unreadable, a joint is listed twice, out of tree order,
        not a revolute/prismatic 1-dof joint (continuous joints are rejected), a locked
        joint's position is not finite, or the payload is invalid.
    KeyError
        For an unknown joint, ``fixed_positions`` key or payload frame.
    """

    def __init__(self, urdf_path, joints: Sequence[str] | None = None,
                 fixed_positions: Mapping[str, float] | None = None,
                 payload: Payload | None = None, gravity: Sequence[float] | None = None,
                 name: str | None = None):
        path = Path(urdf_path).expanduser().resolve()
        full = _load_urdf(path)
        self.urdf_path = str(path)
        self._init_args = (self.urdf_path, None if joints is None else tuple(joints),
                           None if fixed_positions is None else dict(fixed_positions),
                           payload, None if gravity is None else tuple(map(float, gravity)),
                           name)
        self.name = name if name is not None else (full.name or path.stem)

        joints, ids = _actuated(full, joints)
        fixed = dict(fixed_positions or {})
        q_ref = _locked_posture(full, fixed, set(joints))
        self.fixed_positions = fixed
        lock = [i for i in range(1, full.njoints) if i not in ids]
        model = pin.buildReducedModel(full, lock, q_ref) if lock else pin.Model(full)
        if gravity is not None:
            g = np.asarray(gravity, dtype=float)
            if g.shape != (3,) or not np.all(np.isfinite(g)):
                raise ValueError(f"gravity must be a finite 3-vector (m/s^2), got {gravity}")
            model.gravity.linear = g
        assert list(model.names)[1:] == joints, (list(model.names), joints)
        self._model_bare = pin.Model(model)

        self._attach_payload(model, payload)
        self._model = model
        self._data = model.createData()
        self._joints = self._extract_joints(model)
        super().__init__(joints, model.gravity.linear.copy())

    def _attach_payload(self, model: pin.Model, payload: Payload | None) -> None:
        """The payload as a body on its frame's joint (and a frame at its centre), checked."""
        self.payload = payload
        last = model.njoints - 1
        self.tip_frame = next(f.name for f in reversed(model.frames) if f.parentJoint == last)
        self.payload_frame: str | None = None
        self._payload_placement: pin.SE3 | None = None
        if payload is not None:
            mass = float(payload.mass)
            if not np.isfinite(mass) or mass < 0:
                raise ValueError(f"payload mass must be finite and >= 0 kg, got {mass}")
            offset = np.asarray(payload.offset, dtype=float)
            if offset.shape != (3,) or not np.all(np.isfinite(offset)):
                raise ValueError(f"payload offset must be a finite 3-vector (m), got "
                                 f"{payload.offset}")
            ic = _payload_inertia(payload.inertia)
            if payload.frame is None:
                frame = self._child_body(model, last)
            else:
                frame = str(payload.frame)
                if not model.existFrame(frame):
                    raise KeyError(f"unknown payload frame {frame!r}; available frames: "
                                   f"{[f.name for f in model.frames]}")
            fid = model.getFrameId(frame)
            fr = model.frames[fid]
            placement = fr.placement * pin.SE3(np.eye(3), offset)
            model.appendBodyToJoint(fr.parentJoint, pin.Inertia(mass, np.zeros(3), ic),
                                    placement)
            pname = "payload" if not model.existFrame("payload") else "strongarm_payload"
            model.addFrame(pin.Frame(pname, fr.parentJoint, fid, placement,
                                     pin.FrameType.OP_FRAME), False)
            self.payload_frame = frame
            self._payload_frame_name = pname
            self._payload_mass = mass
            self._payload_offset = offset
            self._payload_inertia = ic

    # ------------------------------------------------------------------ limits
    def urdf_limits(self) -> dict[str, np.ndarray]:
        """The URDF's limits of the actuated joints: ``effort`` (N*m), ``velocity``
        (rad/s or m/s), ``position_lower``/``position_upper`` (rad or m); NaN (effort,
        velocity) or -inf/inf (positions) where the URDF gives none or 0."""
        m = self._model_bare
        eff, vel, lo, hi = (np.empty(self.dof) for _ in range(4))
        for j in range(self.dof):
            jm = m.joints[j + 1]
            e, v = float(m.effortLimit[jm.idx_v]), float(m.velocityLimit[jm.idx_v])
            eff[j] = e if 0 < e < 1e300 else np.nan
            vel[j] = v if 0 < v < 1e300 else np.nan
            a, b = float(m.lowerPositionLimit[jm.idx_q]), float(m.upperPositionLimit[jm.idx_q])
            ok = np.isfinite(a) and np.isfinite(b) and a < b and max(abs(a), abs(b)) < 1e300
            lo[j], hi[j] = (a, b) if ok else (-np.inf, np.inf)
        return {"effort": eff, "velocity": np.where(np.isfinite(vel), vel, np.inf),
                "position_lower": lo, "position_upper": hi}

    def default_limits(self):
        """:meth:`Limits.from_urdf` of this robot: the URDF's effort, velocity and
        position limits.

        Returns
        -------
        Limits
        """
        from ..limits import Limits

        return Limits.from_urdf(self)

    # ------------------------------------------------------------------ model data
    @staticmethod
    def _child_body(model: pin.Model, jid: int) -> str:
        """The link frame directly attached to joint ``jid`` (its URDF child link)."""
        jframe = next(i for i, f in enumerate(model.frames)
                      if f.type == pin.FrameType.JOINT and f.parentJoint == jid)
        for f in model.frames:
            if f.type == pin.FrameType.BODY and f.parentFrame == jframe:
                return f.name
        return model.frames[jframe].name

    @staticmethod
    def _extract_joints(model: pin.Model) -> list[Joint]:
        out = []
        for i in range(1, model.njoints):
            jm = model.joints[i]
            short = jm.shortname()
            if short in REVOLUTE_AXES:
                kind, axis = "R", np.eye(3)[REVOLUTE_AXES[short]]
            elif short in PRISMATIC_AXES:
                kind, axis = "P", np.eye(3)[PRISMATIC_AXES[short]]
            elif short in UNALIGNED:
                kind, axis = UNALIGNED[short], np.asarray(jm.extract().axis, dtype=float)
            else:
                raise ValueError(f"joint {model.names[i]!r} has unsupported type {short}; "
                                 "only revolute and prismatic joints are supported")
            out.append(Joint(model.names[i], int(model.parents[i]), kind, axis,
                              model.jointPlacements[i], model.inertias[i]))
        return out

    def pinocchio_model(self, with_payload: bool = True) -> pin.Model:
        """A copy of the (reduced) Pinocchio model.

        Parameters
        ----------
        with_payload : bool
            Include the payload in the inertia of its parent joint (default) or not.

        Returns
        -------
        pinocchio.Model
            Joints in the order of :attr:`joint_names`; gravity as :attr:`gravity`.
        """
        return pin.Model(self._model if with_payload else self._model_bare)

    # ------------------------------------------------------------------ dynamics
    def _dynamics_key(self):
        """The URDF file (and when it last changed), joints, locked positions, payload,
        gravity: all the dynamics depend on."""
        try:
            stamp = os.stat(self.urdf_path).st_mtime_ns
        except OSError:
            return None
        return (repr(self._init_args), stamp, tuple(self.gravity.tolist()))

    def _inverse_dynamics_expr(self, q, qd, qdd):
        """Recursive Newton-Euler algorithm (Featherstone), joint-frame spatial algebra."""
        joints = self._joints
        n = len(joints)
        zero3 = ca.SX.zeros(3)
        g = sx(snap(self._model.gravity.linear))
        vel: list = [None] * (n + 1)  # (linear, angular) per body; index 0 = base
        acc: list = [None] * (n + 1)
        acc[0] = (-g, zero3)  # base accelerates upwards: gravity for free
        trig = [(ca.cos(q[i]), ca.sin(q[i])) if jt.kind == "R" else (None, None)
                for i, jt in enumerate(joints)]
        force: list = [None] * (n + 1)
        for i, jt in enumerate(joints, start=1):
            qi, qdi, qddi = q[i - 1], qd[i - 1], qdd[i - 1]
            c, s = trig[i - 1]
            p = jt.parent
            a_lin, a_ang = jt.motion_to_child(*acc[p], qi, c, s)
            sq = jt.a * qdi  # S * qd, in the joint's part of the spatial vector
            if vel[p] is None:  # parent is the fixed base
                v_lin, v_ang = (zero3, sq) if jt.kind == "R" else (sq, zero3)
            else:
                v_lin, v_ang = jt.motion_to_child(*vel[p], qi, c, s)
                # a += (X v_parent) x (S qd)
                if jt.kind == "R":
                    a_lin = a_lin + ca.cross(v_lin, sq)
                    a_ang = a_ang + ca.cross(v_ang, sq)
                else:
                    a_lin = a_lin + ca.cross(v_ang, sq)
                if jt.kind == "R":
                    v_ang = v_ang + sq
                else:
                    v_lin = v_lin + sq
            if jt.kind == "R":
                a_ang = a_ang + jt.a * qddi
            else:
                a_lin = a_lin + jt.a * qddi
            vel[i] = (v_lin, v_ang)
            acc[i] = (a_lin, a_ang)
            # f = I a + v x* (I v)
            f_lin, f_ang = jt.apply_inertia(a_lin, a_ang)
            h_lin, h_ang = jt.apply_inertia(v_lin, v_ang)
            force[i] = [f_lin + ca.cross(v_ang, h_lin),
                        f_ang + ca.cross(v_ang, h_ang) + ca.cross(v_lin, h_lin)]
        tau = [None] * n
        for i in range(n, 0, -1):
            jt = joints[i - 1]
            f_lin, f_ang = force[i]
            tau[i - 1] = ca.dot(jt.a, f_ang if jt.kind == "R" else f_lin)
            p = jt.parent
            if p > 0:
                c, s = trig[i - 1]
                pf_lin, pf_ang = jt.force_to_parent(f_lin, f_ang, q[i - 1], c, s)
                force[p] = [force[p][0] + pf_lin, force[p][1] + pf_ang]
        return ca.vertcat(*tau)

    def forward_dynamics_reference(self) -> Callable[[Array, Array, Array], Array]:
        """Pinocchio's ABA on the model with the payload: ``(q, qd, tau) -> qdd``.

        Returns
        -------
        callable
            Accepts ``(dof,)`` arrays (returns ``(dof,)``) or ``(K, dof)`` batches.
        """
        model = pin.Model(self._model)
        data = model.createData()

        def aba(q, qd, tau):
            if isinstance(q, np.ndarray) and q.ndim == 1:  # the ODE's hot path: no copies in
                return pin.aba(model, data, q, qd, np.asarray(tau, dtype=float)).copy()
            q, qd, tau = (np.asarray(a, dtype=float) for a in (q, qd, tau))
            if q.ndim == 1:
                return pin.aba(model, data, q, qd, tau).copy()
            return np.array([pin.aba(model, data, *row).copy()
                             for row in zip(q, qd, tau, strict=True)])

        return aba

    # ------------------------------------------------------------------ kinematics
    def _frame_points(self, q: Array) -> tuple[Array, Array | None]:
        q = np.atleast_2d(np.asarray(q, dtype=float))
        if q.shape[1] != self.dof:
            raise ValueError(f"q must have {self.dof} columns, got shape {q.shape}")
        model, data = self._model, self._data
        loaded = self.payload is not None
        tip_id = model.getFrameId(self.payload_frame if loaded else self.tip_frame)
        pay_id = model.getFrameId(self._payload_frame_name) if loaded else None
        pts = np.zeros((q.shape[0], self.dof + 1, 3))
        pay = np.zeros((q.shape[0], 3)) if loaded else None
        for k, qk in enumerate(q):
            pin.forwardKinematics(model, data, qk)
            pin.updateFramePlacements(model, data)
            for j in range(1, model.njoints):
                pts[k, j - 1] = data.oMi[j].translation
            pts[k, -1] = data.oMf[tip_id].translation
            if loaded:
                pay[k] = data.oMf[pay_id].translation
        return pts, pay

    def joint_positions(self, q: Array) -> Array:
        """World positions (m) of the actuated joints' origins and of the tip.

        Parameters
        ----------
        q : array, ``(dof,)`` or ``(K, dof)``
            Joint positions.

        Returns
        -------
        array, ``(K, dof + 1, 3)``
            Origins of the actuated joints' frames, then the origin of the frame the
            payload is attached to (:attr:`payload_frame`) if there is a payload, otherwise
            of :attr:`tip_frame` (the last frame attached to the last actuated joint, e.g.
            ``tool0`` on a UR5). The payload itself is :meth:`payload_position`.
        """
        return self._frame_points(q)[0]

    def payload_position(self, q: Array) -> Array | None:
        """World position (m) of the payload's centre of mass, ``(K, 3)``, or ``None``.

        Parameters
        ----------
        q : ndarray
            Joint positions (rad), ``(dof,)`` or ``(K, dof)``.
        """
        return self._frame_points(q)[1]

    # ------------------------------------------------------------------ misc
    def describe(self) -> dict:
        """JSON-ready description: base fields plus ``urdf``, ``joint_names``, ``payload``."""
        d = super().describe()
        d["urdf"] = self.urdf_path
        d["joint_names"] = list(self.joint_names)
        d["fixed_positions"] = {k: float(v) for k, v in self.fixed_positions.items()}
        d["payload"] = None if self.payload is None else {
            "mass_kg": self._payload_mass, "frame": self.payload_frame,
            "offset_m": self._payload_offset.tolist(),
            "inertia_kg_m2": self._payload_inertia.tolist()}
        return d

    def __reduce__(self):
        return (type(self), self._init_args)

    def __repr__(self) -> str:
        pay = "" if self.payload is None else f", payload={self._payload_mass} kg"
        return f"URDFRobot({self.name!r}, dof={self.dof}{pay})"


# ---------------------------------------------------------------------- examples
def _example_robot_data_roots() -> list[Path]:
    """Candidate ``.../share/example-robot-data/robots`` folders, most likely first."""
    rel = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"
    roots: list[Path] = []
    try:
        dist = importlib.metadata.distribution("example-robot-data")
        roots.append(Path(str(dist.locate_file(""))) / rel)
    except importlib.metadata.PackageNotFoundError:
        pass
    dirs = list(sys.path)
    try:
        dirs += site.getsitepackages()
    except AttributeError:  # some virtualenv flavours lack it
        pass
    for d in dirs:
        if d:
            roots.append(Path(d) / rel)
    for prefix in {sys.prefix, sys.exec_prefix}:
        roots.append(Path(prefix) / "share" / "example-robot-data" / "robots")
    return roots


def example_robot_urdf(name: str) -> Path:
    """Path of a URDF shipped by the ``example-robot-data`` wheel (no download).

    Parameters
    ----------
    name : str
        One of :data:`EXAMPLE_ROBOTS` (``"ur3"``, ``"ur5"``, ``"ur10"``, ``"panda"``).

    Returns
    -------
    pathlib.Path
        The URDF file.

    Raises
    ------
    KeyError
        For an unknown robot name.
    FileNotFoundError
        If the ``example-robot-data`` wheel is not installed.
    """
    if name not in EXAMPLE_ROBOTS:
        raise KeyError(f"unknown example robot {name!r}; choose from {sorted(EXAMPLE_ROBOTS)}")
    for root in _example_robot_data_roots():
        path = root / EXAMPLE_ROBOTS[name]
        if path.is_file():
            return path
    raise FileNotFoundError(f"URDF for example robot {name!r} not found: the example-robot-data "
                            "wheel is not installed (pip install example-robot-data)")


def example_robot(name: str, payload: Payload | None = None,
                  gravity: Sequence[float] | None = None, **kwargs) -> URDFRobot:
    """A :class:`URDFRobot` for one of the ``example-robot-data`` arms.

    Parameters
    ----------
    name : str
        ``"ur5"``, ``"panda"``, ... (see :data:`EXAMPLE_ROBOTS`). The Panda is actuated
        by ``panda_joint1..7`` with its two finger joints locked at 0.
    payload : Payload, optional
        Payload, as for :class:`URDFRobot`.
    gravity : sequence of 3 floats, optional
        Gravity (m/s^2); default ``[0, 0, -9.81]``.
    **kwargs
        Further :class:`URDFRobot` arguments (``joints``, ``fixed_positions``, ``name``).

    Returns
    -------
    URDFRobot
    """
    path = example_robot_urdf(name)
    kwargs.setdefault("joints", EXAMPLE_JOINTS[name])
    kwargs.setdefault("name", name)
    return URDFRobot(path, payload=payload, gravity=gravity, **kwargs)
