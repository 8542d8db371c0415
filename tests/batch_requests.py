"""A small folder of request files for the batch tests (the built-in RR arm, few starts).

``easy``: T1 at 200 %/200 % of the static effort, certified with 2 random starts (as
``strongarm solve`` finds); ``impossible``: T1 at 50 %/75 % within 0.1 s, which no torque
history can do (its time-optimal T is 0.6475 s, README "Measured results"); ``pick``: the
easy request as ``sa.Request`` JSON; ``bad``: three torque percentages for two joints;
``broken``: truncated JSON.
"""

from __future__ import annotations

import json
import os

SPEC = """[robot]
builtin = "planar_rr"
[limits]
percent_of_static = {limits}
[task]
name = "T1"
start_position = [-2.09, 0.0]
end_position = [1.01, 0.26]
[solve]
splines = 3
points = 30
starts = 2
init = "random"
{extra}"""
OUTCOMES = {"easy": "certified", "impossible": "not-found", "pick": "certified",
            "bad": "bad-input", "broken": "bad-input"}
WALL = ("wall_time_s",)  # what differs between two runs of one request


def write_requests(d, names=tuple(OUTCOMES)) -> str:
    """Write the request files ``names`` into folder ``d``; returns it."""
    import strongarm as sa

    d = str(d)
    os.makedirs(d, exist_ok=True)
    texts = {"easy.toml": SPEC.format(limits="[200, 200]", extra=""),
             "impossible.toml": SPEC.format(limits="[50, 75]", extra="max_duration = 0.1\n"),
             "bad.toml": SPEC.format(limits="[50, 75, 20]", extra="")}
    robot = sa.PlanarRR()
    task = sa.Task(start_position=[-2.09, 0.0], end_position=[1.01, 0.26], name="T1")
    texts["pick.json"] = sa.Request(robot, task, sa.Limits.percent_of_static(
        robot, [200, 200]), n_splines=3, n_points=30).to_json()
    texts["broken.json"] = texts["pick.json"][:40]
    for f, text in texts.items():
        if os.path.splitext(f)[0] in names:
            with open(os.path.join(d, f), "w") as fh:
                fh.write(text)
    return d


def without_wall_times(doc):
    """``doc`` without its wall times (every key ending in one of :data:`WALL`)."""
    if isinstance(doc, dict):
        return {k: without_wall_times(v) for k, v in doc.items() if not k.endswith(WALL)}
    if isinstance(doc, list):
        return [without_wall_times(v) for v in doc]
    return doc


def read(path):
    with open(path) as f:
        return json.load(f)
