"""Refresh the mesh covers shipped in ``covers/`` for example-robot-data's arms:
``python -m strongarm.model.scene.shipped ur3 ur5 ur10 panda`` fits (or reads from the
cache) every mesh cover of those robots and copies the fits beside
:mod:`strongarm.model.scene.cover`."""

from __future__ import annotations

import sys
from pathlib import Path

from ..robots.urdf import example_robot
from .arm import arm_geometry
from .cover import SHIPPED, cache_dir, mesh_key
from .scene import Scene


def ship(names: list[str]) -> None:
    """Fit and copy the covers of the example robots ``names`` into ``covers/``.

    Parameters
    ----------
    names : list of str
        Example robot names (``"ur5"``, ``"panda"``, ...).
    """
    SHIPPED.mkdir(exist_ok=True)
    for name in names:
        geo = arm_geometry(example_robot(name), Scene())
        for body in geo.bodies:
            body.prims  # noqa: B018 - fits and caches
        for go in geo.geometry.geometryObjects:
            if go.meshPath and Path(go.meshPath).is_file():
                src = cache_dir() / f"{mesh_key(go.meshPath, go.meshScale)}.json"
                if src.is_file():
                    (SHIPPED / src.name).write_text(src.read_text())
                    print(name, go.name, src.name)


if __name__ == "__main__":
    ship(sys.argv[1:])
