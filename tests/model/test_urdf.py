"""URDFRobot: symbolic Newton-Euler vs Pinocchio, payloads, errors, pickling."""

from __future__ import annotations

import pickle
import types

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from locations import EXAMPLES

from strongarm.model.robots import Payload, PlanarArm, PlanarLink, URDFRobot, example_robot
from strongarm.model.robots import urdf as urdf_mod
from strongarm.model.robots.urdf import example_robot_urdf

PLANAR3 = EXAMPLES / "planar3.urdf"
N_STATES = 25
TOL = 1e-9

PAYLOADS = {
    "none": None,
    "point_default_frame": Payload(1.5, offset=(0.0, 0.0, 0.08)),
    "inertia_named_frame": None,  # filled per robot below (frame names differ)
}
NAMED_FRAME = {"ur5": "tool0", "panda": "panda_hand_tcp"}


def _payload(robot: str, kind: str) -> Payload | None:
    if kind == "inertia_named_frame":
        inertia = ((0.012, 0.001, -0.002), (0.001, 0.020, 0.003), (-0.002, 0.003, 0.015))
        return Payload(2.5, offset=(0.03, -0.05, 0.12), inertia=inertia,
                       frame=NAMED_FRAME[robot])
    return PAYLOADS[kind]


_CACHE: dict = {}


def robot(name: str, kind: str = "none") -> URDFRobot:
    key = (name, kind)
    if key not in _CACHE:
        _CACHE[key] = example_robot(name, payload=_payload(name, kind))
    return _CACHE[key]


def states(dof: int, n: int = N_STATES, seed: int = 0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (n, dof))
    qd = rng.uniform(-2.0, 2.0, (n, dof))
    qdd = rng.uniform(-5.0, 5.0, (n, dof))
    return q, qd, qdd


CASES = [(r, k) for r in ("ur5", "panda") for k in ("none", "point_default_frame",
                                                    "inertia_named_frame")]
SEEDS = {"none": 0, "point_default_frame": 1, "inertia_named_frame": 2}


# ------------------------------------------------------------------ vs Pinocchio
@pytest.mark.parametrize(("name", "kind"), CASES)
def test_inverse_dynamics_matches_rnea(name, kind):
    r = robot(name, kind)
    model = r.pinocchio_model()
    data = model.createData()
    q, qd, qdd = states(r.dof, seed=SEEDS[kind])
    ref = np.array([pin.rnea(model, data, *s) for s in zip(q, qd, qdd, strict=True)])
    batch = r.inverse_dynamics(q, qd, qdd)
    single = np.array([np.asarray(r.inverse_dynamics_function(*s)).ravel()
                       for s in zip(q, qd, qdd, strict=True)])
    err = max(np.abs(batch - ref).max(), np.abs(single - ref).max())
    assert err < TOL
    assert np.abs(ref).max() > 1.0  # the comparison is not trivially zero


@pytest.mark.parametrize(("name", "kind"), CASES)
def test_mass_matrix_gravity_and_forward_dynamics(name, kind):
    r = robot(name, kind)
    model = r.pinocchio_model()
    data = model.createData()
    q, qd, qdd = states(r.dof, n=5, seed=7)
    aba = r.forward_dynamics_reference()
    for qk, qdk, qddk in zip(q, qd, qdd, strict=True):
        m_ref = pin.crba(model, data, qk)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        assert np.abs(r.mass_matrix(qk) - m_ref).max() < TOL
        g_ref = pin.computeGeneralizedGravity(model, data, qk)
        assert np.abs(r.gravity_torque(qk) - g_ref).max() < TOL
        tau = r.inverse_dynamics(qk, qdk, qddk)
        # symbolic forward dynamics, Pinocchio ABA and the sampled qdd all agree
        assert np.abs(r.forward_dynamics(qk, qdk, tau) - qddk).max() < 1e-7
        assert np.abs(aba(qk, qdk, tau) - qddk).max() < 1e-7
    batch = aba(q, qd, r.inverse_dynamics(q, qd, qdd))
    assert batch.shape == q.shape and np.abs(batch - qdd).max() < 1e-7


def test_payload_is_in_pinocchio_model():
    bare = robot("ur5")
    loaded = robot("ur5", "inertia_named_frame")
    m0, m1 = loaded.pinocchio_model(with_payload=False), loaded.pinocchio_model()
    total = sum(i.mass for i in m1.inertias) - sum(i.mass for i in m0.inertias)
    assert total == pytest.approx(2.5)
    assert sum(i.mass for i in bare.pinocchio_model().inertias) == pytest.approx(
        sum(i.mass for i in m0.inertias))


def test_full_panda_tree_with_fingers():
    """Default joints of the Panda URDF: all 9 (two finger branches), a tree RNEA."""
    r = URDFRobot(example_robot_urdf("panda"))
    assert r.dof == 9 and r.joint_names[-2:] == ("panda_finger_joint1", "panda_finger_joint2")
    model = r.pinocchio_model()
    data = model.createData()
    q, qd, qdd = states(9, n=N_STATES, seed=3)
    ref = np.array([pin.rnea(model, data, *s) for s in zip(q, qd, qdd, strict=True)])
    err = np.abs(r.inverse_dynamics(q, qd, qdd) - ref).max()
    assert err < TOL


def test_fixed_positions_and_gravity():
    g = [0.0, 1.0, -9.7]
    r = URDFRobot(example_robot_urdf("ur5"), joints=["shoulder_lift_joint", "elbow_joint"],
                  fixed_positions={"shoulder_pan_joint": 0.4, "wrist_1_joint": -1.0}, gravity=g)
    assert r.dof == 2 and np.allclose(r.gravity, g)
    full = pin.buildModelFromUrdf(str(example_robot_urdf("ur5")))
    full.gravity.linear = np.array(g)
    data = full.createData()
    q, qd, qdd = states(2, n=N_STATES, seed=5)
    for s in zip(q, qd, qdd, strict=True):
        qf, vf, af = np.zeros(6), np.zeros(6), np.zeros(6)
        qf[[0, 3]] = (0.4, -1.0)
        qf[1:3], vf[1:3], af[1:3] = s
        ref = pin.rnea(full, data, qf, vf, af)[1:3]
        assert np.abs(r.inverse_dynamics(*s) - ref).max() < TOL


def test_symbolic_expression_is_compact():
    r = robot("ur5")
    assert r.inverse_dynamics_function.n_instructions() < 2000
    q, qd, qdd = (ca.SX.sym(s, 6) for s in ("q", "qd", "qdd"))
    tau = r._inverse_dynamics_expr(q, qd, qdd)
    assert tau.shape == (6, 1) and isinstance(tau, ca.SX)


# ------------------------------------------------------------------ planar equivalence
PLANAR_LINKS = [PlanarLink(0.3, 0.5, 0.15, 0.5 * 0.3**2 / 12),
                PlanarLink(0.25, 0.3, 0.125, 0.3 * 0.25**2 / 12),
                PlanarLink(0.2, 0.2, 0.1, 0.2 * 0.2**2 / 12)]


@pytest.mark.parametrize("with_payload", [False, True])
def test_planar3_matches_planar_arm(with_payload):
    pay_planar = Payload(0.7, offset=(0.04, 0.0, 0.0), inertia=3e-4) if with_payload else None
    pay_urdf = (Payload(0.7, offset=(0.04, 0.0, 0.0), inertia=3e-4, frame="tip")
                if with_payload else None)
    u = URDFRobot(PLANAR3, gravity=[0, -9.81, 0], payload=pay_urdf)
    p = PlanarArm(PLANAR_LINKS, payload=pay_planar, joint_names=["joint1", "joint2", "joint3"])
    assert u.joint_names == p.joint_names
    q, qd, qdd = states(3, seed=11)
    err = np.abs(u.inverse_dynamics(q, qd, qdd) - p.inverse_dynamics(q, qd, qdd)).max()
    assert err < 1e-10
    assert np.abs(u.joint_positions(q) - p.joint_positions(q)).max() < 1e-12
    if with_payload:
        assert np.abs(u.payload_position(q) - p.payload_position(q)).max() < 1e-12
    else:
        assert u.payload_position(q) is None
    assert np.abs(u.static_effort() - p.static_effort()).max() < 1e-10


# ------------------------------------------------------------------ kinematics
def test_joint_positions_and_payload_position():
    r = robot("ur5", "inertia_named_frame")
    model = r.pinocchio_model()
    data = model.createData()
    q = states(6, n=4, seed=2)[0]
    pts = r.joint_positions(q)
    assert pts.shape == (4, 7, 3)
    pay = r.payload_position(q)
    assert pay.shape == (4, 3)
    fid = model.getFrameId("tool0")
    for k, qk in enumerate(q):
        pin.forwardKinematics(model, data, qk)
        pin.updateFramePlacements(model, data)
        for j in range(6):
            assert np.allclose(pts[k, j], data.oMi[j + 1].translation, atol=1e-12)
        expect = data.oMf[fid].act(np.array([0.03, -0.05, 0.12]))
        assert np.allclose(pay[k], expect, atol=1e-12)
        assert np.allclose(pts[k, -1], data.oMf[fid].translation, atol=1e-12)
    # without payload the last point is the tool flange
    assert robot("ur5").tip_frame == "tool0"
    assert robot("ur5").payload_position(q) is None
    assert robot("ur5").joint_positions(q[0]).shape == (1, 7, 3)


def test_payload_increases_static_torque():
    """UR5 at q = 0 is stretched out horizontally: a tool payload loads the shoulder."""
    bare = robot("ur5")
    mass = 3.0
    loaded = example_robot("ur5", payload=Payload(mass, frame="tool0"))
    q = np.zeros(6)
    t0, t1 = bare.static_effort(q), loaded.static_effort(q)
    i = bare.joint_index("shoulder_lift_joint")
    assert t1[i] > t0[i] + 1.0
    # the change is exactly J_p^T (-m g) for the point mass
    model = loaded.pinocchio_model()
    data = model.createData()
    fid = model.getFrameId("tool0")
    jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    dtau = jac.T @ (-mass * loaded.gravity)
    assert np.allclose(loaded.gravity_torque(q) - bare.gravity_torque(q), dtau, atol=1e-10)
    # the horizontal lever of tool0 about the (horizontal) shoulder-lift axis sets it
    pts = bare.joint_positions(q)[0]
    pin.forwardKinematics(model, data, q)
    axis = data.oMi[i + 1].rotation @ np.array([0.0, 1.0, 0.0])  # shoulder lift is RY
    assert abs(axis[2]) < 1e-12
    reach = abs(np.dot(pts[-1] - pts[i], np.cross(axis, [0.0, 0.0, 1.0])))
    assert reach > 0.5
    assert abs(dtau[i]) == pytest.approx(mass * 9.81 * reach, rel=1e-9)


# ------------------------------------------------------------------ pickling & describe
def test_pickle_round_trip():
    for r in (robot("panda", "inertia_named_frame"), URDFRobot(PLANAR3, gravity=[0, -9.81, 0])):
        r2 = pickle.loads(pickle.dumps(r))
        assert type(r2) is URDFRobot and r2.joint_names == r.joint_names
        q, qd, qdd = states(r.dof, n=5, seed=9)
        assert np.array_equal(r2.inverse_dynamics(q, qd, qdd), r.inverse_dynamics(q, qd, qdd))
        assert r2.describe() == r.describe()


def test_pickle_planar_arms():
    from strongarm.model.robots import PlanarRR

    q, qd, qdd = states(2, n=5, seed=1)
    for r in (PlanarRR(0.3, payload_inertia=1e-4),
              PlanarArm(PLANAR_LINKS[:2], payload=Payload(0.2), gravity=9.7, name="x")):
        r2 = pickle.loads(pickle.dumps(r))
        assert type(r2) is type(r) and r2.name == r.name
        assert np.array_equal(r2.inverse_dynamics(q, qd, qdd), r.inverse_dynamics(q, qd, qdd))


def test_describe():
    d = robot("ur5", "inertia_named_frame").describe()
    assert d["urdf"].endswith("ur5_robot.urdf")
    assert d["joint_names"][0] == "shoulder_pan_joint"
    assert d["payload"]["mass_kg"] == 2.5 and d["payload"]["frame"] == "tool0"
    assert d["payload"]["offset_m"] == [0.03, -0.05, 0.12]
    assert robot("panda", "point_default_frame").describe()["payload"]["frame"] == "panda_link7"
    assert robot("ur5").describe()["payload"] is None


# ------------------------------------------------------------------ examples
def test_example_robot_urdf():
    for name in ("ur5", "panda"):
        path = example_robot_urdf(name)
        assert path.is_file() and path.suffix == ".urdf"
        assert "example-robot-data" in str(path)
    with pytest.raises(KeyError, match="unknown example robot 'r2d2'"):
        example_robot_urdf("r2d2")


def test_example_robot_urdf_missing_wheel(monkeypatch):
    monkeypatch.setattr(urdf_mod, "_example_robot_data_roots", lambda: [])
    with pytest.raises(FileNotFoundError, match="example-robot-data wheel is not installed"):
        example_robot_urdf("ur5")


def test_example_robot_defaults():
    assert robot("panda").joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert robot("ur5").dof == 6 and robot("ur5").name == "ur5"


# ------------------------------------------------------------------ errors
CONTINUOUS_URDF = """<?xml version="1.0"?>
<robot name="c">
  <link name="base"/>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
  </joint>
  <link name="l1"><inertial><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="hinge" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0.2 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
</robot>
"""


@pytest.fixture
def continuous_urdf(tmp_path):
    path = tmp_path / "cont.urdf"
    path.write_text(CONTINUOUS_URDF)
    return path


def test_error_missing_and_bad_urdf(tmp_path):
    with pytest.raises(ValueError, match="could not parse URDF .*no such file"):
        URDFRobot(tmp_path / "nope.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot")
    with pytest.raises(ValueError, match="could not parse URDF"):
        URDFRobot(bad)


def test_error_joints():
    with pytest.raises(KeyError, match=r"unknown joint 'elbow'; the URDF has joints \["
                                       r"'shoulder_pan_joint'"):
        URDFRobot(example_robot_urdf("ur5"), joints=["elbow"])
    with pytest.raises(ValueError, match="joint 'joint2' is listed more than once"):
        URDFRobot(PLANAR3, joints=["joint1", "joint2", "joint2"])
    with pytest.raises(ValueError, match="kinematic-tree order"):
        URDFRobot(PLANAR3, joints=["joint2", "joint1"])
    with pytest.raises(ValueError, match="at least one actuated joint"):
        URDFRobot(PLANAR3, joints=[])


def test_error_fixed_positions():
    with pytest.raises(KeyError, match="fixed_positions names unknown joint 'tip'"):
        URDFRobot(PLANAR3, joints=["joint1"], fixed_positions={"tip": 0.1})
    with pytest.raises(ValueError, match="'joint1' is actuated"):
        URDFRobot(PLANAR3, joints=["joint1"], fixed_positions={"joint1": 0.1})
    with pytest.raises(ValueError, match=r"fixed_positions\['joint2'\] must be finite"):
        URDFRobot(PLANAR3, joints=["joint1"], fixed_positions={"joint2": np.nan})


def test_error_payload():
    with pytest.raises(KeyError, match="unknown payload frame 'hand'; available frames"):
        URDFRobot(PLANAR3, payload=Payload(1.0, frame="hand"))
    with pytest.raises(ValueError, match="payload mass must be finite and >= 0"):
        URDFRobot(PLANAR3, payload=Payload(-1.0))
    fake = types.SimpleNamespace(mass=-0.5, offset=(0, 0, 0), inertia=0.0, frame=None)
    with pytest.raises(ValueError, match="payload mass must be finite and >= 0 kg, got -0.5"):
        URDFRobot(PLANAR3, payload=fake)
    with pytest.raises(ValueError, match="payload inertia must be a scalar or a 3x3"):
        URDFRobot(PLANAR3, payload=Payload(1.0, inertia=((1e-3, 0.0), (0.0, 1e-3))))
    fake = types.SimpleNamespace(mass=0.5, offset=(0, 0), inertia=0.0, frame=None)
    with pytest.raises(ValueError, match="payload offset must be a finite 3-vector"):
        URDFRobot(PLANAR3, payload=fake)


def test_error_gravity():
    with pytest.raises(ValueError, match="gravity must be a finite 3-vector"):
        URDFRobot(PLANAR3, gravity=[0.0, -9.81])


def test_continuous_joint(continuous_urdf):
    with pytest.raises(ValueError, match="joint 'spin' is continuous"):
        URDFRobot(continuous_urdf)
    # locked, it is fine (its angle is stored as cos/sin in Pinocchio's configuration)
    r = URDFRobot(continuous_urdf, joints=["hinge"], fixed_positions={"spin": 0.3})
    assert r.dof == 1
    assert r.gravity_torque(np.zeros(1))[0] == pytest.approx(-0.5 * 9.81 * 0.1, rel=1e-12)
    full = pin.buildModelFromUrdf(str(continuous_urdf))
    q_full = np.array([np.cos(0.3), np.sin(0.3), 0.4])
    ref = pin.rnea(full, full.createData(), q_full, np.array([0.0, 0.7]), np.array([0.0, 2.0]))
    assert r.inverse_dynamics([0.4], [0.7], [2.0])[0] == pytest.approx(ref[1], abs=TOL)

