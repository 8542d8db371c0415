"""strongarm: smooth joint trajectories that let a robot arm carry more than its rating.

After Gallant & Gosselin, *Parametric trajectory optimisation for increased payload*
(Trans. CSME, 2016). Every name a user needs is here (loaded on first use, so that
``strongarm --help`` stays fast)::

    import strongarm as sa

    robot = sa.PlanarRR()
    task = sa.Task(start_position=[-2.09, 0.0], end_position=[1.01, 0.26])
    limits = sa.Limits.percent_of_static(robot, [50, 75])
    result = sa.solve(robot, task, limits, n_splines=6, starts=20, seed=0)
    result.success, result.duration, result.t, result.q, result.tau
    fig = sa.plot(result)
    result.save("t1.json")
    again = sa.load_result("t1.json")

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
    "RobotModel": ("robots.base", "RobotModel"),
    "PlanarRR": ("robots.planar", "PlanarRR"),
    "PlanarArm": ("robots.planar", "PlanarArm"),
    "PlanarLink": ("robots.planar", "PlanarLink"),
    "Payload": ("robots.planar", "Payload"),
    "URDFRobot": ("robots.urdf", "URDFRobot"),
    "example_robot": ("robots.urdf", "example_robot"),
    "Task": ("task", "Task"),
    "paper_task": ("task", "get_task"),
    "Limits": ("limits", "Limits"),
    # the problem and its solver settings
    "TrajectoryProblem": ("problem", "TrajectoryProblem"),
    "ProblemOptions": ("problem", "ProblemOptions"),
    "SolverOptions": ("solvers", "SolverOptions"),
    "Tolerances": ("verification", "Tolerances"),
    # planning and its results
    "solve": ("planner", "solve"),
    "TrajectoryResult": ("result", "TrajectoryResult"),
    "verify": ("verification", "verify"),
    "VerificationReport": ("verification", "VerificationReport"),
    "load_result": ("resultio", "load_result"),
    "SavedResult": ("resultio", "SavedResult"),
    # the questions
    "solve_time_optimal": ("timeoptimal", "solve_time_optimal"),
    "TimeOptimalResult": ("timeoptimal", "TimeOptimalResult"),
    "solve_effort_bound": ("effortbound", "solve_effort_bound"),
    "EffortBoundResult": ("effortbound", "EffortBoundResult"),
    "max_payload": ("payload", "max_payload"),
    "PayloadResult": ("payload", "PayloadResult"),
    "payload_curve": ("payload", "payload_curve"),
    "PayloadCurve": ("payload", "PayloadCurve"),
    "plot_payload_curve": ("plotting", "plot_payload_curve"),
    "load_spec": ("spec", "load_spec"),
    # display
    "plot": ("plotting", "plot"),
    "animate": ("animation", "animate"),
    "write_report": ("report", "write_report"),
    # errors
    "InputError": ("errors", "InputError"),
}

__all__ = [
    "EffortBoundResult",
    "InputError",
    "Limits",
    "Payload",
    "PayloadCurve",
    "PayloadResult",
    "PlanarArm",
    "PlanarLink",
    "PlanarRR",
    "ProblemOptions",
    "RobotModel",
    "SavedResult",
    "SolverOptions",
    "Task",
    "TimeOptimalResult",
    "Tolerances",
    "TrajectoryProblem",
    "TrajectoryResult",
    "URDFRobot",
    "VerificationReport",
    "animate",
    "example_robot",
    "load_result",
    "load_spec",
    "max_payload",
    "paper_task",
    "payload_curve",
    "plot",
    "plot_payload_curve",
    "solve",
    "solve_effort_bound",
    "solve_time_optimal",
    "verify",
    "write_report",
]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .animation import animate
    from .effortbound import EffortBoundResult, solve_effort_bound
    from .errors import InputError
    from .limits import Limits
    from .payload import PayloadCurve, PayloadResult, max_payload, payload_curve
    from .planner import solve
    from .plotting import plot, plot_payload_curve
    from .problem import ProblemOptions, TrajectoryProblem
    from .report import write_report
    from .result import TrajectoryResult
    from .resultio import SavedResult, load_result
    from .robots.base import RobotModel
    from .robots.planar import Payload, PlanarArm, PlanarLink, PlanarRR
    from .robots.urdf import URDFRobot, example_robot
    from .solvers import SolverOptions
    from .spec import load_spec
    from .task import Task
    from .task import get_task as paper_task
    from .timeoptimal import TimeOptimalResult, solve_time_optimal
    from .verification import Tolerances, VerificationReport, verify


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
