"""What a body may be (strongarm.serve.access) and the worker's cache of worlds, without a
server: pure functions, cheap."""

from __future__ import annotations

import pytest

import strongarm as sa
from strongarm.model.robots.urdf import example_robot_urdf
from strongarm.serve.access import BadBody, check, check_meshes, parse
from strongarm.serve.worker import Worlds, world_key


def rr() -> dict:
    robot = sa.PlanarRR()
    return sa.Request(robot, sa.paper_task("T1"), sa.Limits.percent_of_static(robot, [50, 75]),
                      n_splines=6).to_dict()


def test_the_installed_packages_meshes_are_accepted():
    check_meshes(example_robot_urdf("panda").read_text())  # package://example-robot-data/...


@pytest.mark.parametrize("mesh", ["/etc/passwd", "file:///etc/passwd", "meshes/x.stl",
                                  "package://example-robot-data/../../../../etc/passwd",
                                  "package://example-robot-data/robots/no_such.stl",
                                  "package:///etc/passwd", "http://example.com/x.stl"])
def test_any_other_mesh_is_refused_naming_it(mesh):
    with pytest.raises(BadBody, match="request.robot.urdf_text: mesh") as err:
        check_meshes(f'<robot name="r"><mesh filename="{mesh}"/></robot>')
    assert err.value.status == 400 and mesh[:40] in str(err.value)


def test_an_entity_that_could_name_a_file_is_refused():
    text = '<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot name="&x;"/>'
    with pytest.raises(BadBody, match="DOCTYPE or ENTITY"):
        check_meshes(text)


def test_numbers_no_float_holds_and_nan_are_400():
    with pytest.raises(BadBody, match="not valid JSON") as err:
        parse(b'{"request": {"x": Infinity}}')
    assert err.value.status == 400
    with pytest.raises(BadBody, match="body"):
        parse(b'{"request": {"x": 1' + b"0" * 400 + b"}}")


def test_an_id_must_be_a_plain_token():
    with pytest.raises(BadBody, match="id: must be") as err:
        check("plan", {"request": rr(), "id": "a b"}, 60.0)
    assert err.value.status == 422


def test_a_world_held_gives_back_its_robot_and_scene(tmp_path):
    worlds = Worlds(2, str(tmp_path))
    first, hit = worlds.request(rr())
    again, hit2 = worlds.request({**rr(), "n_splines": 7})  # same robot and scene
    assert (hit, hit2) == (False, True) and again.robot is first.robot
    assert again.n_splines == 7 and world_key(rr()) in worlds
    for mass in (1.0, 2.0, 3.0):  # three more worlds: the first is dropped (LRU of 2)
        d = rr()
        d["robot"] = {**d["robot"], "payload_mass": mass}
        worlds.request(d)
    assert world_key(rr()) not in worlds and len(worlds.keys()) == 2
