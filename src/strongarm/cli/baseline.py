"""``strongarm bangbang`` and ``strongarm compare``: the unrestricted baselines.

``bangbang`` answers the time question (the time-optimal Bang-bang trajectory) or, with
``--objective effort``, the effort question (the least limit scale at which any torque
history does the task within ``--max-duration``).
"""

from __future__ import annotations

import argparse

from .. import defaults
from ..files.outputs import check_output, writing


def register(sub) -> None:
    from ._args import add_problem_args, add_scene_args, add_solver_args

    p = sub.add_parser("bangbang", help="time-optimal (Bang-bang) trajectory under the torque "
                                        "limits, or the least effort of any torque history",
                       description="Minimum-time trajectory under the torque limits (N*m), "
                                   "by direct multiple shooting with mesh refinement, then "
                                   "refined in Bang-bang form (switch times as variables) "
                                   "and verified by forward simulation. With --objective "
                                   "effort: the least scale s of the torque limits at which "
                                   "a piecewise-constant torque history does the task within "
                                   "--max-duration, the bound for `strongarm solve "
                                   "--objective effort`. A planar arm's scene (a spec's "
                                   "[scene], the scene options) is kept clear by its "
                                   "margin; a URDF arm's is not (said in the output).")
    p.add_argument("spec", nargs="?", help="optional TOML spec file (robot, limits, task, "
                                           "[scene])")
    add_problem_args(p, None)
    add_scene_args(p)
    p.add_argument("--objective", choices=("time", "effort"), default="time",
                   help="time: minimise T (s); effort: minimise the limit scale s")
    p.add_argument("--max-duration", type=float, default=None,
                   help="effort: horizon, s (T free up to it; default 5)")
    p.add_argument("--intervals", type=int, default=defaults.INTERVALS,
                   help="initial shooting intervals (time: doubled until T changes < 0.1%%)")
    p.add_argument("--guesses", type=int, default=None,
                   help="initial guesses of the direct method (default 64 for time: the "
                        "problem has several local minima and 8 miss the best for T2 and T4; "
                        "32 for effort)")
    p.add_argument("--jobs", type=int, default=None,
                   help="worker processes for the guesses (default: cores)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--samples", type=int, default=201, help="samples written to the JSON")
    p.add_argument("--out", help="write the result as JSON (.json)")
    p.add_argument("--plot", help="write q, qd, qdd, tau against time (.png)")
    p.set_defaults(func=cmd_bangbang)

    c = sub.add_parser("compare", help="smooth trajectory vs Bang-bang (paper Fig. 5)",
                       description="Plan the smooth trajectory and the time-optimal one for "
                                   "the same task and limits and plot both over normalised "
                                   "time (q, qdd, tau).")
    add_problem_args(c, None)
    add_solver_args(c)
    c.set_defaults(starts=20)
    c.add_argument("--samples", type=int, default=501)
    c.add_argument("--plot", required=True, help="figure file (.png/.pdf/.svg)")
    c.add_argument("--out", help="write both results as JSON (.json)")
    c.set_defaults(func=cmd_compare)


def _setup(args):
    from ._args import positive_int, problem_inputs

    robot, task, limits = problem_inputs(args)
    positive_int("--samples", args.samples, 2)
    return robot, task, limits


def _bangbang_inputs(args):
    """Robot, task, limits and the scene the baselines keep (with the note of what they
    leave out) of ``strongarm bangbang``: from a spec or the options."""
    from ..baselines.cache import baseline_scene
    from ._args import build_scene, positive_int, spec_inputs

    spec = None
    if getattr(args, "spec", None):
        spec = spec_inputs(args, {})
        robot, task, limits = spec.robot, spec.task, spec.limits
        positive_int("--samples", args.samples, 2)
    else:
        robot, task, limits = _setup(args)
    scene = build_scene(args, robot, spec.scene if spec is not None else None)
    kept, note = baseline_scene(robot, scene)
    return robot, task, limits, kept, note


def _scene_line(data: dict, note: str | None) -> list[str]:
    """The summary's clearance line (a kept scene) or the note (one left out)."""
    if note:
        return [f"  scene                {note}"]
    cc = data.get("clearance")
    if not cc:
        return []
    return [f"  clearance            {1000 * cc['clearance_m']:.3g} mm (margin "
            f"{1000 * cc['margin_m']:g} mm), {cc['pair']} at t = {cc['time_s']:.4g} s, at "
            f"{cc['samples']} times of the simulated motion (planner's shapes)"]


def cmd_bangbang(args: argparse.Namespace) -> int:
    from ..baselines.cache import time_optimal
    from ..files.atomic import write_json
    from ._args import EXIT_NOT_FOUND, InputError, positive_int

    robot, task, limits, scene, note = _bangbang_inputs(args)
    positive_int("--intervals", args.intervals, 4)
    positive_int("--seed", args.seed, 0)
    if args.guesses is not None:
        positive_int("--guesses", args.guesses)
    jobs = positive_int("--jobs", args.jobs) if args.jobs is not None else None
    check_output(args.out, "--out", (".json",))
    check_output(args.plot, "--plot", (".png", ".pdf", ".svg"))
    if args.objective == "effort":
        return _effort_bound(args, robot, task, limits, jobs, scene, note)
    if args.max_duration is not None:
        raise InputError("--max-duration applies to --objective effort only (the time-optimal "
                         "T is searched up to 20 s)")
    data = time_optimal(robot, task, limits, args.intervals,
                        args.guesses or defaults.TIME_OPTIMAL_GUESSES, args.seed,
                        args.samples, use_cache=False, jobs=jobs, scene=scene)
    if note:
        data["scene_note"] = note
    if args.out:
        with writing(args.out, "--out"):
            write_json(args.out, data)
    if args.plot and data.get("t"):
        from ..display.plotting import plot_trajectory

        with writing(args.plot, "--plot"):
            plot_trajectory(data, args.plot, title=f"{task.name}: Bang-bang, T = "
                                                  f"{data['duration']:.4f} s")
    state = "SUCCESS" if data["success"] else "FAILED"
    print(f"{state}: {data.get('message', '')}")
    if data.get("duration"):
        print(f"  time-optimal T       {data['duration']:.6f} s")
    if data.get("paper_duration"):
        print(f"  paper (§3.3)         {data['paper_duration']:.2f} s")
    print(f"  final state error    {data.get('final_state_error')}")
    for line in _scene_line(data, note):
        print(line)
    for j, sw in enumerate(data.get("switch_times") or []):
        print(f"  switches, joint {j + 1}   " + ", ".join(f"{t:.4f}" for t in sw) + " s")
    if args.out:
        print(f"  result               {args.out}")
    return 0 if data["success"] else EXIT_NOT_FOUND


def _effort_bound(args, robot, task, limits, jobs, scene=None, note=None) -> int:
    from ..baselines.cache import effort_bound
    from ..files.atomic import write_json
    from ..model.request import default_horizon
    from ..planning.bounds import BOUND_GUESSES
    from ._args import EXIT_NOT_FOUND, InputError

    horizon = default_horizon("effort") if args.max_duration is None else args.max_duration
    if not (horizon == horizon and 0.02 < horizon < float("inf")):
        raise InputError(f"--max-duration must be a finite time > 0.02 s, got {horizon}")
    data = effort_bound(robot, task, limits, horizon, args.guesses or BOUND_GUESSES,
                        args.seed, args.intervals, args.samples, use_cache=False, jobs=jobs,
                        scene=scene)
    if note:
        data["scene_note"] = note
    if args.out:
        with writing(args.out, "--out"):
            write_json(args.out, data)
    if args.plot and data.get("t"):
        from ..display.plotting import plot_trajectory

        with writing(args.plot, "--plot"):
            plot_trajectory(data, args.plot, title=f"{task.name}: least effort, s = "
                                                  f"{data['limit_scale']:.4f}")
    print(f"{'SUCCESS' if data['success'] else 'FAILED'}: {data.get('message', '')}")
    print(f"  limit scale s        {data['limit_scale']:.6g} of the given torque limits, for "
          f"any torque history found (T = {data['duration']:.4f} s <= {horizon:g} s)")
    print(f"  node mismatch        {data['max_defect']:.3g} (rad, rad/s), interval by interval")
    for line in _scene_line(data, note):
        print(line)
    if args.out:
        print(f"  result               {args.out}")
    return 0 if data["success"] else EXIT_NOT_FOUND


def cmd_compare(args: argparse.Namespace) -> int:
    from ..baselines.cache import time_optimal
    from ..display.plotting import plot_comparison
    from ..files.atomic import write_json
    from ..nlp.solvers import SolverOptions
    from ..planning.multistart import default_jobs
    from ..planning.planner import solve
    from ._args import EXIT_NOT_FOUND, make_request, positive_int

    robot, task, limits = _setup(args)
    check_output(args.plot, "--plot", (".png", ".pdf", ".svg"))
    check_output(args.out, "--out", (".json",))
    request = make_request(args, robot, task, limits)
    jobs = positive_int("--jobs", args.jobs) if args.jobs is not None else default_jobs()
    bb = time_optimal(robot, task, limits, samples=args.samples)
    positive_int("--seed", args.seed, 0)
    starts = defaults.STARTS if args.starts is None else args.starts
    res = solve(request, starts=positive_int("--starts", starts), seed=args.seed,
                jobs=jobs, solver=SolverOptions(method=args.solver), init=args.init,
                progress=not args.no_progress)
    if bb.get("success") and res.trajectory is not None:
        res["time_optimal_duration"] = bb["duration"]
        res["time_optimal_ratio"] = res.trajectory.duration / bb["duration"]
    smooth = res.to_dict(args.samples)
    if not (res.success and bb.get("success")):
        print("FAILED: " + ("smooth: " + res.message if not res.success else "")
              + ("; Bang-bang: " + bb.get("message", "") if not bb.get("success") else ""))
        return EXIT_NOT_FOUND
    with writing(args.plot, "--plot"):
        plot_comparison(smooth, bb, args.plot)
    if args.out:
        with writing(args.out, "--out"):
            write_json(args.out, {"smooth": smooth, "bangbang": bb})
    print(f"smooth T = {res.duration:.6f} s, Bang-bang T = {bb['duration']:.6f} s, ratio "
          f"{res.duration / bb['duration']:.4f}")
    print(f"  figure               {args.plot}")
    return 0
