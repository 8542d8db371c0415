"""The scene as input: Scene/Box/Sphere/Cylinder, the [scene] section of a spec and the
command line's scene options refuse bad input naming the entry."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest
from locations import ROOT

import strongarm as sa
from strongarm.model.scene.arm import arm_geometry


@pytest.mark.parametrize("make,match", [
    (lambda: sa.Box((0, 0, 0), (0.1, 0.0, 0.1)), "box size must be > 0"),
    (lambda: sa.Box((0, 0, 0), (0.1, -1, 0.1)), "box size must be > 0"),
    (lambda: sa.Box((0, math.nan, 0), (0.1, 0.1, 0.1)), "box center must be finite"),
    (lambda: sa.Box((0, 0, 0), (0.1, 0.1)), "box size has 2 values, its center 3"),
    (lambda: sa.Box((0, 0, 0, 0), (0.1, 0.1, 0.1, 1)), "box center needs 2 or 3 values"),
    (lambda: sa.Sphere((0, 0, 0), -0.1), "sphere radius must be finite and > 0"),
    (lambda: sa.Sphere((0, 0, 0), math.inf), "sphere radius must be finite and > 0"),
    (lambda: sa.Cylinder((0, 0), 0.1, 0.2), "cylinder center needs 3 values"),
    (lambda: sa.Cylinder((0, 0, 0), 0.1, 0.0), "cylinder length must be finite and > 0"),
    (lambda: sa.Scene(margin=-0.01), "scene margin must be finite and >= 0"),
    (lambda: sa.Scene(floor=math.nan), "scene floor must be a finite height"),
    (lambda: sa.Scene(boxes=[sa.Box((0, 0), (1, 1)), sa.Sphere((0, 0, 0), 1)]),
     r"scene boxs\[2\] must be a strongarm.Box"),
    (lambda: sa.Scene(boxes=[sa.Box((0, 0), (1, 1), name="a")],
                      spheres=[sa.Sphere((0, 0), 1, name="a")]), r"names must be unique"),
    (lambda: sa.Scene(boxes=[sa.Box((0, 0), (1, 1))], spheres=[sa.Sphere((0, 0, 0), 1)]),
     "mix 2-value"),
    (lambda: sa.Scene(allow=[("a", "b", "c")]), r"allow\[1\] must be a pair"),
    (lambda: sa.Scene(width=0), "scene width must be finite and > 0"),
])
def test_bad_scene_values(make, match):
    with pytest.raises(sa.InputError, match=match):
        make()


def test_scene_meets_the_robot():
    """Vectors of the wrong length for the arm and unknown link names are refused."""
    rr = sa.PlanarRR()
    with pytest.raises(sa.InputError, match="'box1': vectors have 3 values; a built-in planar"):
        arm_geometry(rr, sa.Scene(boxes=[sa.Box((0, 0, 0), (1, 1, 1))]))
    with pytest.raises(sa.InputError, match="mount names unknown link 'elbow'"):
        arm_geometry(rr, sa.Scene(mount=["elbow"]))
    with pytest.raises(sa.InputError, match="allow names unknown body 'hand'"):
        arm_geometry(rr, sa.Scene(allow=[("link1", "hand")]))
    with pytest.raises(sa.InputError, match="widths names unknown link 'link7'"):
        arm_geometry(rr, sa.Scene(widths={"link7": 0.05}))
    with pytest.raises(sa.InputError, match="the robot carries no payload"):
        arm_geometry(rr, sa.Scene(payload=sa.Sphere((0, 0), 0.05)))
    geo = arm_geometry(rr, sa.Scene(boxes=[sa.Box((0.3, 0.0), (0.1, 0.1))], mount=[]))
    assert [geo.pair_names(k) for k in range(len(geo.pairs))] == [("link1", "box1"),
                                                                   ("link2", "box1")]
    # planar links two joints apart: none for two links, so no self pair
    urdf = sa.URDFRobot(ROOT / "examples" / "planar3.urdf", gravity=[0, -9.81, 0])
    with pytest.raises(sa.InputError, match="'sphere1': vectors have 2 values; a URDF arm"):
        arm_geometry(urdf, sa.Scene(spheres=[sa.Sphere((0.1, 0.2), 0.05)]))
    geo = arm_geometry(urdf, sa.Scene())
    assert [geo.pair_names(k) for k in range(len(geo.pairs))] == [("link1", "link3")]
    assert any("capsules along them" in n for n in geo.notes)


def test_srdf_pairs_and_allow():
    """The UR5's SRDF disables pairs two joints apart (forearm/wrist 2, wrist 1/wrist 3);
    allow removes more; the mount is not checked against the scene."""
    ur5 = sa.example_robot("ur5")
    geo = arm_geometry(ur5, sa.Scene(floor=-0.5))
    pairs = {frozenset(geo.pair_names(k)) for k in range(len(geo.pairs))}
    assert frozenset({"forearm_link", "wrist_2_link"}) not in pairs  # ur5.srdf
    assert frozenset({"wrist_1_link", "wrist_3_link"}) not in pairs  # ur5.srdf
    assert frozenset({"base_link", "forearm_link"}) in pairs
    assert frozenset({"upper_arm_link", "forearm_link"}) not in pairs  # adjacent
    assert frozenset({"shoulder_link", "floor"}) not in pairs  # the mount
    assert frozenset({"upper_arm_link", "floor"}) in pairs
    fewer = arm_geometry(ur5, sa.Scene(floor=-0.5, allow=[("base_link", "forearm_link")]))
    assert len(fewer.pairs) == len(geo.pairs) - 1
    alone = arm_geometry(ur5, sa.Scene(floor=-0.5, self_collision=False))
    assert all(alone.bodies[j].obstacle for _, j in alone.pairs)


def _spec(tmp_path, scene: str, payload: str = "") -> Path:
    text = (ROOT / "examples" / "planar3.toml").read_text()
    text = text.replace('urdf = "planar3.urdf"', f'urdf = "{ROOT / "examples" / "planar3.urdf"}"')
    text = text.replace('frame = "tip"', 'frame = "tip"\n' + payload)
    path = tmp_path / "s.toml"
    path.write_text(text + "\n" + scene)
    return path


@pytest.mark.parametrize("scene,payload,match", [
    ("[scene]\nfloor = -0.4\n[[scene.boxes]]\ncenter = [0.1, 0.2]\nsize = [0.1, 0.1]\n", "",
     r"\[scene\]: scene 'box1': vectors have 2 values; a URDF arm"),
    ("[scene]\n[[scene.boxes]]\ncenter = [0.1, 0.2, 0]\nsize = [0.1, 0, 0.1]\n", "",
     r"\[scene\] boxes\[1\]: box size must be > 0"),
    ("[scene]\n[[scene.spheres]]\ncenter = [0.1, 0.2, 0]\n", "",
     r"\[scene\] spheres\[1\]: missing \['radius'\]"),
    ("[scene]\nmount = [\"base\"]\n", "", "mount names unknown link 'base'"),
    ("[scene]\nallow = [[\"link1\", \"link9\"]]\n", "", "allow names unknown body 'link9'"),
    ("[scene]\nfloors = 1\n", "", r"\[scene\]: unknown key\(s\) \['floors'\]"),
    # a URDF arm's box with one rpy number (a planar yaw) is refused, not read as a yaw
    ("[scene]\n[[scene.boxes]]\ncenter = [0.1, 0.2, 0]\nsize = [0.1, 0.1, 0.1]\nrpy = [0.1]\n",
     "", r"\[scene\]: scene 'box1': rpy needs 3 angles \(rad\) for a URDF arm"),
    ("", "shape = { cube = 0.1 }", r"shape: give exactly one of box"),
    ("", "shape = { sphere = -0.1 }", r"shape: sphere radius must be finite and > 0"),
])
def test_spec_scene_errors(tmp_path, scene, payload, match):
    with pytest.raises(ValueError, match=match):
        sa.load_spec(_spec(tmp_path, scene, payload))


def test_spec_scene_read(tmp_path):
    spec = sa.load_spec(_spec(tmp_path, "[scene]\nfloor = -0.7\nmargin = 0.02\n"
                                        "[[scene.boxes]]\nname = \"table\"\n"
                                        "center = [0.4, -0.6, 0]\nsize = [0.2, 0.1, 0.3]\n",
                              "shape = { sphere = 0.03 }"))
    sc = spec.scene
    assert sc.floor == -0.7 and sc.margin == 0.02 and sc.boxes[0].name == "table"
    assert isinstance(sc.payload, sa.Sphere) and sc.payload.radius == 0.03
    assert sa.load_spec(ROOT / "examples" / "planar3.toml").scene is None


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "strongarm.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)


def test_cli_scene_options_refused():
    r = _cli("solve", "--task", "T1", "--limits", "50%", "75%", "--box", "0,0,0,1,1,1")
    assert r.returncode == 2 and "--box needs 4 values" in r.stderr
    r = _cli("solve", "--task", "T1", "--limits", "50%", "75%", "--sphere", "0,0,-1")
    assert r.returncode == 2 and "sphere radius must be finite and > 0" in r.stderr
    r = _cli("solve", "--task", "T1", "--limits", "50%", "75%", "--floor", "nan")
    assert r.returncode == 2 and "--floor must be finite" in r.stderr


def test_cli_one_rpy_angle_for_a_urdf_box_exits_2(tmp_path):
    spec = _spec(tmp_path, "[scene]\n[[scene.boxes]]\nname = \"shelf\"\ncenter = [0.4, 0, 0]\n"
                           "size = [0.1, 0.1, 0.1]\nrpy = [0.1]\n")
    out = tmp_path / "r.json"
    r = _cli("solve", str(spec), "--out", str(out), "--no-progress")
    assert r.returncode == 2, r.stdout + r.stderr
    assert "scene 'shelf': rpy needs 3 angles" in r.stderr and not out.exists()


def test_cli_start_in_collision_exits_2():
    r = _cli("solve", "--task", "T1", "--limits", "50%", "75%", "--sphere=-0.12,-0.21,0.05",
             "--starts", "1", "--init", "random", "--no-progress")
    assert r.returncode == 2, r.stdout + r.stderr
    # link 1 is checked too (not part of the mount: the sphere is 0.24 m from the base);
    # the deepest pair is named
    assert "start posture is in collision: link1 and sphere1 penetrate by" in r.stderr
