"""``strongarm solve``: plan a verified smooth trajectory."""

from __future__ import annotations

import sys
import time

from ..defaults import MAX_PAYLOAD_KG
from ..files.outputs import check_output, writing
from ._args import (
    EXIT_NOT_FOUND,
    InputError,
    add_answer_args,
    add_limit_args,
    add_moveit_args,
    add_pose_args,
    add_problem_args,
    add_reserve_arg,
    add_scene_args,
    add_solver_args,
    build_scene,
    check_moveit_args,
    floats,
    make_request,
    positive_int,
    problem_inputs,
    reserve_of,
)
from .summary import summary


def register(sub) -> None:
    from ..planning.walk import rule

    p = sub.add_parser("solve", help="plan a verified smooth trajectory",
                       description="Plan a smooth (C2) trajectory that performs the task and "
                                   "keeps every joint within its limits everywhere. "
                                   f"With --init seeded, {rule()} (--starts), each step "
                                   "warm-started from the last; a trajectory is returned "
                                   "only if verified at the requested limits, else the "
                                   "lowest level certified on the way is said.")
    p.add_argument("spec", nargs="?", help="optional TOML spec file (robot, limits, task)")
    add_problem_args(p, None)
    add_solver_args(p)
    p.add_argument("--payload-range", metavar="LO,HI",
                   help="certify the plan for every payload mass in [LO, HI] kg (the torque "
                        "limits imposed at both ends; the arm carries the midpoint); a spec "
                        "says it as [robot.payload] mass = [LO, HI] (this option replaces "
                        "the spec's mass, keeping its frame, offset and inertia shape)")
    add_reserve_arg(p, "the fragility the tracking check finds is said on the summary's "
                       "first line")
    add_scene_args(p)
    add_moveit_args(p)
    add_limit_args(p)
    add_pose_args(p)
    add_answer_args(p)
    p.add_argument("--server", metavar="URL",
                   help="ask a strongarm serve at URL (http://HOST:PORT) instead of planning "
                        "here: the request goes with its files inline and the answer is "
                        "written and printed like a local run's")
    p.add_argument("--out", help="write the result as JSON (.json)")
    p.add_argument("--plot", help="write q, qd, qdd, tau against time (.png/.pdf/.svg)")
    p.add_argument("--report", help="write a self-contained HTML report (.html)")
    p.add_argument("--no-robustness", action="store_true",
                   help="skip the robustness check. By default, " + ROBUSTNESS_HELP)
    p.set_defaults(func=cmd_solve)


ROBUSTNESS_HELP = (
    "after a verified plan with a payload, the default tracking check (strongarm track: "
    "the planned torque plus PD feedback at 5 Hz, saturated at the torque limits) runs with "
    "the payload 5%% lighter and 5%% heavier than planned, and the largest tracking error "
    "(rad) and the fraction of saturated samples are printed and stored (robustness in the "
    "JSON; null without a payload). A plan for a payload interval carries its midpoint: it "
    "is tracked at the interval's two ends with the midpoint's feed-forward. When the error "
    "at +5%% exceeds 0.01 rad, a payload interval ([robot.payload] mass = [LO, HI]) is "
    "suggested.")


TRANSCRIPTION = {"auto": None, "on": True, "off": False}


def payload_range(text: str | None) -> tuple[float, float] | None:
    """``--payload-range 7.5,8.5`` -> (7.5, 8.5) kg; errors name the option."""
    if text is None:
        return None
    vals = floats(text, "--payload-range")
    if len(vals) != 2 or not 0 <= vals[0] <= vals[1] <= MAX_PAYLOAD_KG:
        raise InputError(f"--payload-range needs two masses 0 <= LO <= HI <= "
                         f"{MAX_PAYLOAD_KG:g} (kg), got {text!r}")
    return vals[0], vals[1]


def cmd_solve(args) -> int:
    from ..nlp.solvers import SolverOptions
    from ..planning.multistart import default_jobs
    from ..planning.planner import solve

    if args.time_limit is not None and not (args.time_limit > 0 and args.time_limit < 1e9):
        raise InputError(f"--time-limit must be a number of seconds > 0, got {args.time_limit}")
    spec = None
    given_range = args.payload_range
    args.payload_range = payload_range(given_range)
    check_moveit_args(args)
    if not args.spec:
        from ._args import pose_overrides

        pose_overrides(args)  # the pose options need a spec's URDF robot: says so
    if args.spec:
        from ._args import spec_inputs

        spec = spec_inputs(args)
        robot, task, limits = spec.robot, spec.task, spec.limits
        if given_range is None:  # else the option replaces the spec's mass (frame, offset
            args.payload_range = spec.payload_range  # and inertia shape are the spec's)
    else:
        if args.payload_range is not None:
            if args.payload:
                raise InputError("give --payload (kg) or --payload-range (LO,HI kg), not "
                                 "both")
            args.payload = 0.5 * sum(args.payload_range)  # the arm carries the midpoint
        robot, task, limits = problem_inputs(args)
    scene = build_scene(args, robot, spec.scene if spec is not None else None)
    request = make_request(args, robot, task, limits, scene,
                           spec.inputs() if spec is not None else None,
                           reserve=reserve_of(args.reserve, spec))
    if args.starts is not None:
        positive_int("--starts", args.starts)
    positive_int("--seed", args.seed, 0)
    positive_int("--samples", args.samples, 2)
    jobs = positive_int("--jobs", args.jobs) if args.jobs is not None else default_jobs()
    check_output(args.out, "--out", (".json",))
    check_output(args.plot, "--plot", (".png", ".pdf", ".svg"))
    check_output(getattr(args, "report", None), "--report", (".html",))
    from ..model.limits import unheld_notes

    unheld = unheld_notes(robot, task, request.limits)  # said up front, not refused (README)
    for note in unheld:
        print(f"strongarm solve: note: {note}; a plan must arrive there still accelerating",
              file=sys.stderr, flush=True)
    if args.server:
        return solve_remote(args, request)
    t0 = time.perf_counter()
    res = solve(request, starts=args.starts, seed=args.seed, jobs=jobs,
                solver=SolverOptions(method=args.solver, jit=args.jit), init=args.init,
                progress=not args.no_progress,
                transcription=TRANSCRIPTION[getattr(args, "transcription", "auto")],
                time_limit=args.time_limit, improve=args.improve)
    res.wall_time_s = time.perf_counter() - t0
    if args.no_robustness:
        res.skip_robustness("--no-robustness")
    data = res.to_dict(samples=args.samples)  # the library's document, as result.save writes
    return emit(res, data, args)


def solve_remote(args, request) -> int:
    """``--server URL``: the plan asked of a service (:mod:`strongarm.cli.remote`)."""
    from . import EXIT_INTERNAL  # the server could not answer: exit 3, one line
    from .remote import Unanswered, check_remote_args, plan_remote

    check_remote_args(args)
    try:
        res = plan_remote(args, request)
    except Unanswered as err:
        print(f"strongarm solve: error: {err}", file=sys.stderr)
        return EXIT_NOT_FOUND if err.status == 504 else EXIT_INTERNAL
    return emit(res, res.data, args)


def emit(res, data: dict, args) -> int:
    from ..files.atomic import write_json

    if args.out:
        with writing(args.out, "--out"):
            write_json(args.out, data)
    if args.plot and data.get("t"):
        from ..display.plotting import plot_trajectory

        with writing(args.plot, "--plot"):
            plot_trajectory(data, args.plot)
    if getattr(args, "report", None) and data.get("t"):
        from ..display.report import write_report

        with writing(args.report, "--report"):
            write_report(data, args.report)
    print(summary(res, data))
    for label, path in (("result", args.out), ("figure", args.plot),
                        ("report", getattr(args, "report", None))):
        if path:
            print(f"  {label:<20} {path}")
    return 0 if res.success else EXIT_NOT_FOUND


