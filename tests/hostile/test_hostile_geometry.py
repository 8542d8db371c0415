"""Hostile scenes (strongarm.model.scene): obstacles beyond any size a scene may have are refused
up front, from the command line, a MoveIt scene and Python alike; an obstacle the first link
reaches is checked against it."""

from __future__ import annotations

import pytest
from hostile_helpers import _cli, _panda_spec, _plate, _yaml
from locations import EXAMPLES

import strongarm as sa
from strongarm.errors import InputError
from strongarm.model.scene.arm import arm_geometry


def test_the_built_in_arms_first_link_is_checked_against_a_post_it_reaches():
    # with the old default mount (root and first moving link) link1 was never checked: a
    # plan through this post by 48.7 mm was certified. A post beyond link 1's reach (the
    # example's, 0.54 m from the base) is left to link 2 alone.
    robot = sa.PlanarRR()
    near = sa.Scene(spheres=[sa.Sphere((0.124, -0.085), 0.03, name="post")])
    geo = arm_geometry(robot, near)
    assert ("link1", "post") in [geo.pair_names(k) for k in range(len(geo.pairs))]
    far = sa.load_spec(EXAMPLES / "planar_obstacle.toml").scene
    geo = arm_geometry(robot, far)
    assert [geo.pair_names(k) for k in range(len(geo.pairs))] == [("link2", "post")]


def test_a_box_of_1e300_m_is_refused_up_front(tmp_path, capsys):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow on the way
        with pytest.raises(InputError, match=r"'plate' primitives\[0\]: box size\[0\] = 1e\+300 "
                                             r"m is beyond the 1e\+06 m a scene may have"):
            sa.read_moveit_scene(_plate([1e300, 0.02, 0.3]))
        with pytest.raises(InputError, match=r"sphere radius = 1e\+07 m is beyond"):
            sa.Sphere((0.0, 0.0, 0.0), 1e7)
    code, _, err = _cli(["solve", "--task", "T1", "--limits", "50%", "75%", "--box",
                         "0.5,0.5,1e300,0.1"], capsys, tmp_path)
    assert code == 2 and "box size[0] = 1e+300 m is beyond the 1e+06 m" in err, err
    code, _, err = _cli(["solve", _panda_spec(tmp_path), "--moveit-scene",
                         _yaml(tmp_path / "s.yaml", _plate([1e300, 0.02, 0.3]))],
                        capsys, tmp_path)
    assert code == 2 and "box size[0] = 1e+300 m is beyond" in err and "inf mm" not in err
