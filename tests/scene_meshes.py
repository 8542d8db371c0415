"""Check a planned motion against a URDF arm's collision meshes, independently of
strongarm's scene code: Pinocchio's geometry model and coal's distances on evenly
spaced samples (2,001 by default).

    strongarm solve examples/ur5_payload.toml --out ur5.json
    python tests/scene_meshes.py ur5.json

The robot (URDF, actuated joints) and the scene (floor, boxes, spheres, cylinders,
margin, mount, allow) are read from the result file (``strongarm solve --out`` writes
them); ``--floor`` and ``--box`` add to them. Pairs: the links two or more moving joints
apart, less those the SRDF beside the URDF disables and ``allow``; every link but the
mount against every obstacle. The payload's shape is not checked here (it is not a URDF
body). Prints the smallest distance, its pair and time; exits 1 on a penetration or a
distance below the margin.
"""

from __future__ import annotations

import argparse
import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin


def _urdf(name: str) -> Path:
    if name.startswith("example:"):
        from strongarm.model.robots.urdf import example_robot_urdf

        return example_robot_urdf(name.split(":", 1)[1])
    return Path(name)


def _rotation(rpy) -> np.ndarray:
    if not rpy:
        return np.eye(3)
    r, p, y = (0.0, 0.0, rpy[0]) if len(rpy) == 1 else rpy
    return pin.rpy.rpyToMatrix(r, p, y)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("result", help="a strongarm result (.json) of a URDF arm")
    ap.add_argument("--samples", type=int, default=2001)
    ap.add_argument("--floor", type=float, default=None, help="floor height, m")
    ap.add_argument("--box", action="append", default=[], help="cx,cy,cz,sx,sy,sz (m)")
    args = ap.parse_args(argv)
    d = json.loads(Path(args.result).read_text())
    scene = d.get("scene") or {}
    path = _urdf(d["robot"]["urdf"])
    full = pin.buildModelFromUrdf(str(path))
    share = str(path).split("example-robot-data")[0]
    gm_full = pin.buildGeomFromUrdf(full, str(path), pin.GeometryType.COLLISION,
                                    package_dirs=[share, str(path.parent.parent)])
    joints = d["robot"]["joint_names"]
    fixed = d["robot"].get("fixed_positions") or {}
    q_ref = pin.neutral(full)
    for name, v in fixed.items():
        q_ref[full.joints[full.getJointId(name)].idx_q] = v
    lock = [i for i in range(1, full.njoints) if full.names[i] not in joints]
    model, (gm,) = pin.buildReducedModel(full, [gm_full], lock, q_ref) if lock else \
        (full, (gm_full,))
    links = [model.frames[g.parentFrame].name for g in gm.geometryObjects]
    n_robot = len(links)
    up = -np.asarray(d["robot"]["gravity_m_s2"], float)
    up /= np.linalg.norm(up)
    floor = args.floor if args.floor is not None else scene.get("floor_m")
    obstacles = []
    if floor is not None:
        obstacles.append(("floor", coal.Halfspace(up, floor), pin.SE3.Identity()))
    boxes = [dict(shape="box", center=v[:3], size=v[3:], name=f"arg_box{i}")
             for i, v in enumerate([list(map(float, b.split(","))) for b in args.box])]
    for o in scene.get("obstacles", []) + boxes:
        M = pin.SE3(_rotation(o.get("rpy")), np.asarray(o["center"], float))
        g = {"box": lambda o: coal.Box(*o["size"]), "sphere": lambda o: coal.Sphere(o["radius"]),
             "cylinder": lambda o: coal.Cylinder(o["radius"], o["length"])}[o["shape"]](o)
        obstacles.append((o["name"], g, M))
    for name, g, M in obstacles:
        gm.addGeometryObject(pin.GeometryObject(name, 0, 0, M, g))
        links.append(name)
    # pairs
    depth = [0] * model.njoints
    for i in range(1, model.njoints):
        depth[i] = depth[model.parents[i]] + 1

    def apart(a, b):
        n = 0
        while a != b:
            if depth[a] >= depth[b]:
                a = model.parents[a]
            else:
                b = model.parents[b]
            n += 1
        return n

    disabled = set()
    robot_name = ET.parse(path).getroot().get("name")
    for srdf in (path.parent.parent / "srdf" / f"{path.stem}.srdf",
                 path.parent.parent / "srdf" / f"{robot_name}.srdf"):
        if srdf.is_file():
            for e in ET.parse(srdf).getroot().iter("disable_collisions"):
                disabled |= {(e.get("link1"), e.get("link2")), (e.get("link2"), e.get("link1"))}
            break
    disabled |= {tuple(p) for p in scene.get("allow", [])}
    disabled |= {tuple(reversed(p)) for p in scene.get("allow", [])}
    mount = scene.get("mount")
    if mount is None:
        mount = {model.frames[g.parentFrame].name for g in gm.geometryObjects[:n_robot]
                 if g.parentJoint == 0 or model.parents[g.parentJoint] == 0}
    objs = gm.geometryObjects
    for i in range(n_robot):
        for j in range(i + 1, len(links)):
            pair = (links[i], links[j])
            if pair in disabled:
                continue
            if j >= n_robot:
                if links[i] in mount:
                    continue
            elif not scene.get("self_collision", True) or \
                    apart(objs[i].parentJoint, objs[j].parentJoint) < 2:
                continue
            gm.addCollisionPair(pin.CollisionPair(i, j))
    data, gd = model.createData(), pin.GeometryData(gm)
    from strongarm.model.spline import SplineTrajectory

    task = d["task"]
    traj = SplineTrajectory(task["start_position"], task["start_velocity"],
                            task["end_position"], task["end_velocity"],
                            [np.asarray(k) for k in d["knots"]], d["duration"])
    t = np.linspace(0.0, d["duration"], args.samples)
    best = (np.inf, None, 0.0)
    for tk, qk in zip(t, traj.evaluate(t, 0), strict=True):
        pin.computeDistances(model, data, gm, gd, qk)
        for k, r in enumerate(gd.distanceResults):
            if r.min_distance < best[0]:
                cp = gm.collisionPairs[k]
                best = (r.min_distance, (links[cp.first], links[cp.second]), float(tk))
    margin = scene.get("margin_m", 0.0)
    print(f"{len(gm.collisionPairs)} pairs, {args.samples} samples: smallest distance "
          f"{1000 * best[0]:.2f} mm, {best[1][0]} / {best[1][1]} at t = {best[2]:.4f} s "
          f"(margin {1000 * margin:g} mm)")
    return 0 if best[0] >= margin else 1


if __name__ == "__main__":
    sys.exit(main())
