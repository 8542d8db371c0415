"""A worker process of the service: answers one job at a time, keeping its worlds warm.

A worker receives ``(job_id, kind, body, seconds)`` on its pipe -- ``kind`` one of
``"plan"``, ``"payload"``, ``"verify"``, ``"warm"``; ``body`` the request body already
checked by :mod:`strongarm.serve.access` (no path in it names the server's disk);
``seconds`` what is left of the request's time limit -- and sends back
``(job_id, status, answer)``: ``"ok"`` with the document, ``"bad"`` with the message the
command line would print with exit 2, or ``"error"`` with a one-line description of an
internal error. It plans with ``jobs=1`` (the pool of workers is the parallelism).

Warm by design: a world -- the robot (its Pinocchio model and CasADi dynamics), the scene
and, through them, the geometry built for the pair (cached per robot object by
:func:`strongarm.model.scene.arm.arm_geometry`) and the compiled kernels (loaded per
process) -- is kept by :func:`world_key` in a bounded LRU (:class:`Worlds`). A request
whose world is cached reuses the robot and scene objects, so it pays no build. The
process-wide caches below (the NLP solvers of :mod:`strongarm.planning.multistart`, the
kernels' libraries) are keyed by content and stay warm as long as the process lives.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import time
from collections import OrderedDict
from collections.abc import Mapping
from pathlib import Path

from ..files.atomic import json_values  # what write_json writes: NaN and inf as null
from ..files.inline import URDF_TEXT  # the robot field that carries a URDF's text


def world_key(request: Mapping) -> str:
    """SHA-256 of what makes a request's world: its robot (URDF text included) and scene.

    Parameters
    ----------
    request : mapping
        The JSON form of a request (``strongarm.request/1``).

    Returns
    -------
    str
    """
    part = {"robot": request.get("robot"),
            "scene": request.get("scene", request.get("planning_scene"))}
    text = json.dumps(part, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


class Worlds:
    """The robots and scenes a worker has built, by :func:`world_key`, at most ``size``
    (least recently used dropped first).

    Parameters
    ----------
    size : int
        Worlds kept (>= 1).
    urdf_dir : str
        The server's private folder where URDF texts are written (one folder each,
        named by the text's hash, so nothing of the request names a path).
    """

    def __init__(self, size: int, urdf_dir: str):
        self.size = max(1, int(size))
        self.urdf_dir = Path(urdf_dir)
        self._kept: OrderedDict[str, tuple] = OrderedDict()  # world -> (robot key, scene)
        self._robots: OrderedDict[str, object] = OrderedDict()  # robot key -> robot

    def __contains__(self, key: str) -> bool:
        return key in self._kept

    def keys(self) -> list[str]:
        """The keys held, least recently used first."""
        return list(self._kept)

    def _urdf_path(self, text: str) -> str:
        digest = hashlib.sha256(text.encode()).hexdigest()
        folder = self.urdf_dir / digest[:32]
        path = folder / "robot.urdf"
        if not path.is_file():
            folder.mkdir(parents=True, exist_ok=True)
            tmp = folder / f".robot.{os.getpid()}.tmp"
            tmp.write_text(text)
            tmp.replace(path)
        return str(path)

    def request(self, d: Mapping):
        """The :class:`~strongarm.model.request.Request` of ``d``, its robot and scene
        taken from the cache when held. Returns ``(request, hit)``: whether its world was.

        Robots are kept apart from worlds: a new scene for a robot held builds no robot.
        """
        from ..model.request import Request, robot_from_dict

        key = world_key(d)
        d = dict(d)
        robot_d = dict(d.get("robot") or {})
        if URDF_TEXT in robot_d:  # written once, under the server's own folder
            robot_d["urdf"] = self._urdf_path(robot_d.pop(URDF_TEXT))
        d["robot"] = robot_d
        rkey = world_key({"robot": d["robot"]})
        robot = self._robots.get(rkey)
        hit = key in self._kept and robot is not None
        scene = self._kept[key][1] if hit else None
        if robot is None:
            request = Request.from_dict(d)  # every field checked
            robot = request.robot if d.get("payload") is None else robot_from_dict(robot_d)
        else:
            request = Request.from_dict(d, robot=robot, scene=scene)
        self._robots[rkey] = robot
        self._robots.move_to_end(rkey)
        self._kept[key] = (rkey, request.scene)
        self._kept.move_to_end(key)
        self._trim()
        return request, hit

    def _trim(self) -> None:
        from ..model.scene.arm import forget_geometry

        while len(self._kept) > self.size:
            _, (rkey, scene) = self._kept.popitem(last=False)
            robot = self._robots.get(rkey)
            if robot is not None and scene is not None:
                forget_geometry(robot, scene)
        held = {rkey for rkey, _ in self._kept.values()}
        for rkey in [k for k in self._robots if k not in held]:
            del self._robots[rkey]


def from_moveit(worlds: Worlds, m: Mapping) -> dict:
    """The request (its JSON form) of a MoveIt ``MotionPlanRequest`` and ``PlanningScene``
    sent as JSON (``body["moveit"]``: ``robot``, ``motion_plan_request``, optional
    ``planning_scene``, ``margin`` m and ``payload`` kg), read as the MoveIt YAML files
    are (:mod:`strongarm.files.moveit`)."""
    from dataclasses import replace

    from ..files.moveit import read_moveit_request, read_moveit_scene
    from ..model.request import Request, robot_from_dict

    robot_d = dict(m["robot"])
    if URDF_TEXT in robot_d:
        robot_d["urdf"] = worlds._urdf_path(robot_d.pop(URDF_TEXT))
    robot = robot_from_dict(robot_d)
    mr = read_moveit_request(m["motion_plan_request"], robot)
    robot = mr.apply(robot)
    scene = None
    if m.get("planning_scene") is not None:
        scene = read_moveit_scene(m["planning_scene"], robot).scene
        if m.get("margin") is not None:
            scene = replace(scene, margin=m["margin"])
    req = Request(robot, mr.task, scene=scene, payload=m.get("payload"),
                  inputs={"moveit": {"request": "MotionPlanRequest (JSON body)",
                                     **({"scene": "PlanningScene (JSON body)"}
                                        if scene is not None else {})},
                          "notes": list(mr.notes)})
    return req.to_dict()


# ---------------------------------------------------------------------- the jobs
def plan(worlds: Worlds, body: Mapping, seconds: float) -> tuple[dict, bool]:
    """The result document of a plan request (as ``strongarm solve --out`` writes it)."""
    from ..planning.planner import solve

    opts = body.get("options") or {}
    if body.get("moveit") is not None:
        body = {**body, "request": from_moveit(worlds, body["moveit"])}
    request, hit = worlds.request(body["request"])
    t0 = time.perf_counter()
    res = solve(request, seed=opts.get("seed", 0), jobs=1, starts=opts.get("starts"),
                time_limit=_limit(opts, seconds), improve=opts.get("improve", "auto"))
    res.wall_time_s = time.perf_counter() - t0
    if not opts.get("robustness", True):
        res.skip_robustness("options.robustness = false")
    return json_values(res.to_dict(samples=opts.get("samples", 201))), hit


def payload(worlds: Worlds, body: Mapping, seconds: float) -> tuple[dict, bool]:
    """The payload answer (``strongarm.questions.payload/1``) of a request."""
    from ..questions.payload import max_payload

    opts = body.get("options") or {}
    request, hit = worlds.request(body["request"])
    kw = {"starts": opts["starts"]} if opts.get("starts") is not None else {}
    res = max_payload(request, seed=opts.get("seed", 0), jobs=1,
                      time_limit=_limit(opts, seconds), **kw)
    return json_values(res.to_dict(samples=opts.get("samples", 201))), hit


def verify(worlds: Worlds, body: Mapping, seconds: float) -> tuple[dict, bool]:
    """The certificate (a :class:`~strongarm.certify.verification.VerificationReport`'s
    JSON) of the document ``body["document"]`` against ``body["request"]``."""
    from ..certify.verification import verify as certify
    from ..errors import InputError
    from ..files.results import result_of_document

    request, hit = worlds.request(body["request"])
    saved = result_of_document(body["document"], "document")
    if saved.trajectory is None:
        raise InputError("document: it holds no trajectory (fields 'knots', 'duration' "
                         "and 'task') to verify")
    report = certify(request, trajectory=saved.trajectory)
    return json_values(report.to_dict()), hit


def warm(worlds: Worlds, body: Mapping, seconds: float) -> tuple[dict, bool]:
    """Build a request's world and plan it once (kernels loaded, caches filled)."""
    doc, hit = plan(worlds, body, seconds)
    return {"warmed": True, "success": doc.get("success")}, hit


def _limit(opts: Mapping, seconds: float) -> float | None:
    """The time left for the planner (s): what the request asked, less its wait."""
    return None if opts.get("time_limit") is None else max(1e-3, float(seconds))


JOBS = {"plan": plan, "payload": payload, "verify": verify, "warm": warm}
# Fault injection for the service's own tests and benchmark (never set in production):
# every job first sleeps this long (s), so a job is certainly running when a test kills
# its worker, fills the queue or passes a time limit.
TEST_SLEEP = "STRONGARM_SERVE_TEST_SLEEP"


def main(conn, worlds_size: int, urdf_dir: str) -> None:
    """The worker's loop: one job at a time until the pipe closes (see the module notes)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the server decides; SIGTERM ends us
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from ..errors import InputError

    worlds = Worlds(worlds_size, urdf_dir)
    sleep = float(os.environ.get(TEST_SLEEP, "0") or 0)
    conn.send(("ready", os.getpid(), None))
    while True:
        try:
            job_id, kind, body, seconds = conn.recv()
        except (EOFError, OSError):
            return
        deadline = time.monotonic() + seconds
        if sleep > 0 and kind != "warm":
            time.sleep(sleep)
        t0 = time.perf_counter()
        try:
            answer, hit = JOBS[kind](worlds, body, deadline - time.monotonic())
            conn.send((job_id, "ok", {"answer": answer, "cache_hit": hit,
                                      "worlds": worlds.keys(),
                                      "compute_s": time.perf_counter() - t0}))
        except (InputError, ValueError, KeyError, FileNotFoundError) as err:  # CLI's exit 2
            msg = err.args[0] if isinstance(err, KeyError) and err.args else str(err)
            conn.send((job_id, "bad", {"message": str(msg), "worlds": worlds.keys()}))
        except Exception as err:  # noqa: BLE001 - reported as a 500 naming it; we live on
            conn.send((job_id, "error", {"message": f"{type(err).__name__}: {err}"[:500],
                                         "worlds": worlds.keys()}))
