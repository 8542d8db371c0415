"""strongarm: smooth joint trajectories that let a robot arm carry more than its rating.

After Gallant & Gosselin, *Parametric trajectory optimisation for increased payload*
(Trans. CSME, 2016). Every name a user needs is here (loaded on first use, so that
``strongarm --help`` stays fast)::

    import strongarm as sa

    robot = sa.PlanarRR()
    task = sa.Task(start_position=[-2.09, 0.0], end_position=[1.01, 0.26])
    limits = sa.Limits.percent_of_static(robot, [50, 75])
    request = sa.Request(robot, task, limits, n_splines=6)   # also scene=, payload=
    result = sa.solve(request, starts=20, seed=0)
    result.success, result.duration, result.t, result.q, result.tau
    fig = sa.plot(result)
    result.save("t1.json")
    again = sa.load_result("t1.json")

MoveIt's files (a MotionBenchMaker problem, say) come in through the files layer::

    robot = sa.example_robot("panda")
    request = sa.read_moveit_request("request0001.yaml", robot)   # .task, .fixed, .notes
    robot = request.apply(robot)                   # the fingers at the request's opening
    scene = sa.read_moveit_scene("scene0001.yaml", robot).scene
    limits = sa.read_moveit_limits("joint_limits.yaml", robot).limits  # over the URDF's

All quantities are SI: rad, rad/s, rad/s^2, s, N*m, kg, m. The defaults are the command
line's (:mod:`strongarm.defaults`).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.2.0"

# public name -> (module, attribute)
_API: dict[str, tuple[str, str]] = {
    # robots, tasks, limits
    "RobotModel": ("model.robots.base", "RobotModel"),
    "PlanarRR": ("model.robots.planar", "PlanarRR"),
    "PlanarArm": ("model.robots.planar", "PlanarArm"),
    "PlanarLink": ("model.robots.planar", "PlanarLink"),
    "Payload": ("model.robots.planar", "Payload"),
    "URDFRobot": ("model.robots.urdf", "URDFRobot"),
    "example_robot": ("model.robots.urdf", "example_robot"),
    "Task": ("model.task", "Task"),
    "Pose": ("model.pose", "Pose"),
    "Line": ("model.pose", "Line"),
    "Via": ("model.pose", "Via"),
    "pose_task": ("model.posetask", "pose_task"),
    "paper_task": ("model.task", "get_task"),
    "Limits": ("model.limits", "Limits"),
    "Request": ("model.request", "Request"),
    # the world around the arm
    "Scene": ("model.scene.scene", "Scene"),
    "Box": ("model.scene.scene", "Box"),
    "Sphere": ("model.scene.scene", "Sphere"),
    "Cylinder": ("model.scene.scene", "Cylinder"),
    # the problem and its solver settings
    "TrajectoryProblem": ("nlp.problem", "TrajectoryProblem"),
    "ProblemOptions": ("nlp.options", "ProblemOptions"),
    "SolverOptions": ("nlp.solvers", "SolverOptions"),
    "Tolerances": ("certify.verification", "Tolerances"),
    "Budget": ("planning.budget", "Budget"),
    # planning and its results
    "solve": ("planning.planner", "solve"),
    "TrajectoryResult": ("planning.result", "TrajectoryResult"),
    "verify": ("certify.verification", "verify"),
    "VerificationReport": ("certify.verification", "VerificationReport"),
    "LevelWalk": ("planning.walk", "LevelWalk"),
    "load_result": ("files.results", "load_result"),
    "SavedResult": ("files.results", "SavedResult"),
    "ControllerSamples": ("files.exports", "ControllerSamples"),
    "track": ("certify.tracking", "track"),
    "TrackingResult": ("certify.tracking", "TrackingResult"),
    "robustness": ("certify.tracking", "robustness"),
    "plan_path": ("paths.path", "plan_path"),
    "time_path": ("paths.timing", "time_path"),
    "JointPath": ("paths.types", "JointPath"),
    "TimedPath": ("paths.types", "TimedPath"),
    "PathNotFound": ("paths.types", "PathNotFound"),
    "plot_tracking": ("display.tracking", "plot_tracking"),
    # the questions
    "solve_time_optimal": ("baselines.timeoptimal", "solve_time_optimal"),
    "TimeOptimalResult": ("baselines.timeoptimal", "TimeOptimalResult"),
    "solve_effort_bound": ("baselines.effortbound", "solve_effort_bound"),
    "EffortBoundResult": ("baselines.effortbound", "EffortBoundResult"),
    "max_payload": ("questions.payload", "max_payload"),
    "max_payload_interval": ("questions.interval", "max_payload_interval"),
    "PayloadIntervalResult": ("questions.answers", "PayloadIntervalResult"),
    "PayloadResult": ("questions.answers", "PayloadResult"),
    "payload_curve": ("questions.curve", "payload_curve"),
    "PayloadCurve": ("questions.answers", "PayloadCurve"),
    "plot_payload_curve": ("display.plotting", "plot_payload_curve"),
    # many requests
    "solve_batch": ("analysis.batch", "solve_batch"),
    "BatchSummary": ("analysis.batch", "BatchSummary"),
    "load_spec": ("files.spec", "load_spec"),
    "read_moveit_scene": ("files.moveit", "read_moveit_scene"),
    "read_moveit_request": ("files.moveit", "read_moveit_request"),
    "MoveItScene": ("files.moveit", "MoveItScene"),
    "MoveItRequest": ("files.moveit", "MoveItRequest"),
    "read_moveit_limits": ("files.moveit_limits", "read_moveit_limits"),
    "MoveItLimits": ("files.moveit_limits", "MoveItLimits"),
    # display
    "plot": ("display.plotting", "plot"),
    "animate": ("display.animation", "animate"),
    "write_report": ("display.report", "write_report"),
    "view": ("display.viewer", "view"),
    # errors
    "InputError": ("errors", "InputError"),
    "WorkerError": ("_pool", "WorkerError"),
    # the planning service's client (strongarm serve)
    "Client": ("serve.client", "Client"),
    "ServiceError": ("serve.client", "ServiceError"),
}

__all__ = [
    "BatchSummary",
    "Box",
    "Budget",
    "Client",
    "ControllerSamples",
    "Cylinder",
    "EffortBoundResult",
    "InputError",
    "LevelWalk",
    "Limits",
    "Line",
    "MoveItLimits",
    "MoveItRequest",
    "MoveItScene",
    "Payload",
    "PayloadCurve",
    "PayloadIntervalResult",
    "PayloadResult",
    "PlanarArm",
    "PlanarLink",
    "PlanarRR",
    "Pose",
    "Request",
    "ProblemOptions",
    "RobotModel",
    "SavedResult",
    "Scene",
    "ServiceError",
    "SolverOptions",
    "Sphere",
    "Task",
    "TimeOptimalResult",
    "Tolerances",
    "TrackingResult",
    "TrajectoryProblem",
    "TrajectoryResult",
    "URDFRobot",
    "VerificationReport",
    "Via",
    "WorkerError",
    "animate",
    "example_robot",
    "load_result",
    "load_spec",
    "max_payload",
    "max_payload_interval",
    "paper_task",
    "payload_curve",
    "plan_path",
    "pose_task",
    "JointPath",
    "TimedPath",
    "PathNotFound",
    "plot",
    "plot_payload_curve",
    "plot_tracking",
    "read_moveit_limits",
    "read_moveit_request",
    "read_moveit_scene",
    "robustness",
    "solve",
    "solve_batch",
    "solve_effort_bound",
    "solve_time_optimal",
    "time_path",
    "track",
    "verify",
    "view",
    "write_report",
]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from ._pool import WorkerError
    from .analysis.batch import BatchSummary, solve_batch
    from .baselines.effortbound import EffortBoundResult, solve_effort_bound
    from .baselines.timeoptimal import TimeOptimalResult, solve_time_optimal
    from .certify.tracking import TrackingResult, robustness, track
    from .certify.verification import Tolerances, VerificationReport, verify
    from .display.animation import animate
    from .display.plotting import plot, plot_payload_curve
    from .display.report import write_report
    from .display.tracking import plot_tracking
    from .display.viewer import view
    from .errors import InputError
    from .files.exports import ControllerSamples
    from .files.moveit import MoveItRequest, MoveItScene, read_moveit_request, read_moveit_scene
    from .files.moveit_limits import MoveItLimits, read_moveit_limits
    from .files.results import SavedResult, load_result
    from .files.spec import load_spec
    from .model.limits import Limits
    from .model.pose import Line, Pose, Via
    from .model.posetask import pose_task
    from .model.request import Request
    from .model.robots.base import RobotModel
    from .model.robots.planar import Payload, PlanarArm, PlanarLink, PlanarRR
    from .model.robots.urdf import URDFRobot, example_robot
    from .model.scene.scene import Box, Cylinder, Scene, Sphere
    from .model.task import Task
    from .model.task import get_task as paper_task
    from .nlp.options import ProblemOptions
    from .nlp.problem import TrajectoryProblem
    from .nlp.solvers import SolverOptions
    from .paths.path import plan_path
    from .paths.timing import time_path
    from .paths.types import JointPath, PathNotFound, TimedPath
    from .planning.budget import Budget
    from .planning.planner import solve
    from .planning.result import TrajectoryResult
    from .planning.walk import LevelWalk
    from .questions.answers import PayloadCurve, PayloadIntervalResult, PayloadResult
    from .questions.curve import payload_curve
    from .questions.interval import max_payload_interval
    from .questions.payload import max_payload
    from .serve.client import Client, ServiceError


def __getattr__(name: str):
    """Load a public name on first use (PEP 562)."""
    try:
        module, attr = _API[name]
    except KeyError:
        raise AttributeError(f"module 'strongarm' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f".{module}", __name__), attr)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))
