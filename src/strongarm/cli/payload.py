"""``strongarm payload``: the heaviest payload a task can be done with (kg)."""

from __future__ import annotations

import argparse

import numpy as np

from .. import defaults
from ..files.outputs import check_output, writing
from .summary import fragile_words, robustness_lines, scene_lines


def register(sub) -> None:
    from ._args import add_limit_args, add_moveit_args, add_problem_args, add_scene_args

    p = sub.add_parser(
        "payload", help="largest payload (kg) for which the task is feasible",
        description="Largest payload mass (kg) for which a verified smooth trajectory "
                    "performs the task under absolute torque limits (N*m), beside the "
                    "static capacity (largest mass held at rest at every posture of the "
                    "straight joint-space path). By default the mass is a decision variable "
                    "of one optimisation (--method nlp); --durations gives the payload-time "
                    "trade-off curve. The plan found is then tracked (strongarm track's "
                    "default controller) with its payload 5 % lighter and 5 % heavier than "
                    "found (--around: at the interval's two ends, with the midpoint's "
                    "feed-forward); the largest tracking error (rad) and the saturated "
                    "samples are printed and stored (robustness in the JSON). A spec's "
                    "[scene] (and the scene options) hold for every plan tried: the "
                    "answer's plan is certified clear of it.")
    p.add_argument("spec", nargs="?", help="optional TOML spec file (robot with payload "
                                           "frame, limits, task, [solve] settings)")
    add_problem_args(p, None)
    from ._args import add_pose_args

    add_pose_args(p)
    p.add_argument("--payload-frame", help="frame carrying the payload: the built-in arm "
                                           "carries it at the tip; URDF arms say it in a spec")
    p.add_argument("--method", choices=("nlp", "bisect", "path"), default=None,
                   help="nlp (default without a scene): maximise the mass over knots, T and "
                        "mass in one optimisation per start; bisect: bisection on the mass, "
                        "one feasibility search per probe; path (default for a URDF arm in "
                        "a scene): bisection on the mass, each probe a request in the scene "
                        "at that mass (collision-free paths the part can be held along, "
                        "timed, slowed and certified)")
    p.add_argument("--durations", metavar="LIST",
                   help="trade-off curve: upper bounds on T, comma separated, in s or as "
                        "multiples of the unloaded time-optimal T with an x suffix "
                        "(e.g. 1,1.5,2,4 or 1.5x,2x,4x); at most 50")
    p.add_argument("--around", type=float, metavar="KG",
                   help="the dual question: the widest payload interval [KG - w, KG + w] "
                        "that one verified plan holds for (its torque limits imposed at "
                        "both ends), by bisection on w to --resolution x KG")
    p.add_argument("--splines", default=str(defaults.N_SPLINES),
                   help=f"cubic splines per joint (default {defaults.N_SPLINES})")
    p.add_argument("--points", type=int, default=None,
                   help="N constraint points (default: 100 up to 10 splines, 10 per spline "
                        "beyond)")
    from ..planning.budget import rule

    p.add_argument("--starts", type=int, default=defaults.PAYLOAD_STARTS,
                   help="random starts (nlp: of the unloaded problem and of the payload NLP; "
                        f"bisect: per probe when the warm start fails; default "
                        f"{defaults.PAYLOAD_STARTS}); {rule()}")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: cores)")
    p.add_argument("--resolution", type=float, default=defaults.RESOLUTION,
                   help="bisect: relative resolution of the answer (default 0.01 = 1%%)")
    p.add_argument("--max-mass", type=float, default=defaults.MAX_MASS,
                   help=f"search cap, kg (default {defaults.MAX_MASS:g})")
    p.add_argument("--max-duration", type=float, default=None,
                   help="upper bound on T, s (default 60)")
    p.add_argument("--samples", type=int, default=201, help="samples of the trajectory in JSON")
    p.add_argument("--out", help="write the result as JSON (.json)")
    p.add_argument("--csv", help="with --durations: write the curve as CSV (.csv)")
    p.add_argument("--plot", help="with --durations: plot payload against the bound on T "
                                  "(.png/.pdf/.svg)")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--no-robustness", action="store_true",
                   help="skip the tracking check at -5 %% / +5 %% payload mass")
    from ._args import add_reserve_arg

    add_reserve_arg(p, "the heaviest payload found is the heaviest with the reserve kept")
    add_scene_args(p)
    add_moveit_args(p)
    add_limit_args(p)
    p.set_defaults(func=cmd_payload, objective="time", time_weight=1.0, energy_weight=1.0)


# the options a spec's [solve] section may set for this command, at their defaults
SPEC_OPTIONS = {"splines": str(defaults.N_SPLINES), "points": None,
                "starts": defaults.PAYLOAD_STARTS, "seed": defaults.SEED, "max_duration": None,
                "init": None}


def _num(v) -> str:
    return "-" if v is None else f"{v:.4g}"


def cmd_payload(args: argparse.Namespace) -> int:
    from ..model.request import Request
    from ..planning.multistart import default_jobs
    from ..questions.curve import payload_curve
    from ..questions.payload import max_payload
    from ._args import EXIT_NOT_FOUND, build_scene, parse_splines, positive_int, reserve_of

    spec, robot, task, limits = _world(args)
    _check_numbers(args)
    durations = _method_and_durations(args, robot, spec)
    check_output(args.out, "--out", (".json",))
    check_output(args.csv, "--csv", (".csv",))
    check_output(args.plot, "--plot", (".png", ".pdf", ".svg"))
    jobs = positive_int("--jobs", args.jobs) if args.jobs is not None else default_jobs()
    splines = parse_splines(str(args.splines), robot.dof)
    scene = build_scene(args, robot, spec.scene if spec is not None else None)
    args.reserve = reserve_of(args.reserve, spec)
    request = Request(robot, task, limits, scene=scene,
                      n_splines=tuple(splines) if isinstance(splines, list) else splines,
                      n_points=args.points, max_duration=args.max_duration,
                      reserve=args.reserve)
    init = args.init or defaults.INIT
    progress = not args.no_progress
    if args.around is not None:
        return _interval(args, request, jobs, init, progress)
    res = max_payload(request, starts=args.starts, seed=args.seed, jobs=jobs,
                      resolution=args.resolution, max_mass=args.max_mass, progress=progress,
                      method=args.method, init=init)
    if args.no_robustness and res.trajectory is not None:
        res.trajectory.skip_robustness("--no-robustness")
    data = res.to_dict(args.samples)
    data["method"] = args.method
    curve = None
    if durations is not None:
        curve = payload_curve(request, durations=durations, starts=args.starts,
                              seed=args.seed, jobs=jobs, max_mass=args.max_mass,
                              progress=progress, init=init)
        data["curve"] = curve.to_list()
        data["curve_time_optimal_duration_s"] = curve.time_optimal_duration
        if curve.time_optimal_note:
            data["curve_time_optimal_note"] = curve.time_optimal_note
    _print_answer(args, res, data, scene, request.horizon)
    if curve is not None:
        _print_curve(curve)
    _write(args, data, curve, f"{robot.name} {task.name}: payload against time allowed")
    return 0 if data["success"] else EXIT_NOT_FOUND


def _world(args):
    """The spec (or None), robot, task and limits of ``strongarm payload``, refused where
    the payload question cannot take them (a given payload, percentages of static effort)."""
    from ._args import (
        InputError,
        build_robot,
        build_task,
        check_moveit_args,
        parse_limits,
        spec_inputs,
    )

    if args.payload:
        raise InputError("--payload is what this command finds; do not give it")
    args.init = None
    check_moveit_args(args)
    if args.spec:
        spec = spec_inputs(args, SPEC_OPTIONS)
        return spec, spec.robot, spec.task, spec.limits
    from ._args import pose_overrides

    pose_overrides(args)  # the pose options need a spec's URDF robot: says so
    if args.payload_frame not in (None, "tip"):
        raise InputError(f"--payload-frame: unknown frame {args.payload_frame!r}; the "
                         "built-in arm carries its payload at the tip")
    robot = build_robot(args)
    task = build_task(args, robot)
    if not args.limits:
        raise InputError("--limits is required, in N*m (e.g. --limits 0.409 0.121)")
    if any(t.endswith("%") for t in args.limits):
        raise InputError("--limits: give absolute torques in N*m for the payload "
                         "question (percentages of static effort change with the payload)")
    return None, robot, task, parse_limits(args.limits, robot)


def _check_numbers(args) -> None:
    """The numeric options, each refused naming itself (``--starts`` defaulted)."""
    from ..model.request import MIN_DURATION
    from ._args import InputError, positive_int

    if args.points is not None:
        positive_int("--points", args.points, 2)
    if args.starts is None:
        args.starts = defaults.STARTS
    positive_int("--starts", args.starts, 0)
    positive_int("--seed", args.seed, 0)
    positive_int("--samples", args.samples, 2)
    if not 0 < args.resolution < 1:
        raise InputError(f"--resolution must be in (0, 1), got {args.resolution}")
    if not (np.isfinite(args.max_mass) and args.max_mass > 0):
        raise InputError(f"--max-mass must be > 0 kg, got {args.max_mass}")
    if args.max_duration is not None and not (np.isfinite(args.max_duration)
                                              and args.max_duration > MIN_DURATION):
        raise InputError(f"--max-duration must be a finite time > {MIN_DURATION:g} s, got "
                         f"{args.max_duration}")


def _method_and_durations(args, robot, spec):
    """``args.method`` settled (a URDF arm in a scene: the path-timed bisection) and the
    curve's durations, if asked for."""
    from ..questions.curve import parse_durations
    from ._args import InputError

    if args.method is None:
        in_clutter = getattr(robot, "urdf_path", None) is not None and (
            spec is not None and spec.scene is not None or _scene_asked(args))
        args.method = "path" if in_clutter and args.durations is None \
            and args.around is None else "nlp"
    if args.durations is not None:
        if args.method != "nlp":
            raise InputError("--durations needs --method nlp")
        try:
            return parse_durations(args.durations)
        except ValueError as err:
            raise InputError(f"--durations: {err}") from None
    if args.csv or args.plot:
        raise InputError("--csv and --plot draw the trade-off curve: give --durations too")
    return None


def _print_answer(args, res, data: dict, scene, max_duration: float) -> None:
    """The answer's summary lines."""
    ratio = "null (static capacity is 0)" if res.ratio is None else f"{res.ratio:.3f}"
    how = ("payload mass as a decision variable" if args.method == "nlp"
           else f"bisection on path-timed plans in the scene, resolution "
                f"{100 * res.resolution:g} %" if args.method == "path"
           else f"bisection, resolution {100 * res.resolution:g} %")
    capped = "search cap" in (res.message or "")  # heavier was never tried
    reserve = f", {100 * args.reserve:g} % torque reserve kept" if args.reserve else ""
    print(f"max payload        {res.max_payload_kg:.4g} kg ({how}, T <= {max_duration:g} s"
          f"{reserve}){fragile_words(data)}"
          + (f"; at the search cap --max-mass {args.max_mass:g} kg: heavier was not tried"
             if capped else ""))
    print(f"static capacity    {res.static_capacity_kg:.4g} kg: {res.static_reason}"
          + (" (at rest along the straight joint-space path, which the scene does not "
             "constrain)" if scene is not None else ""))
    print(f"ratio              {ratio}")
    if res.trajectory is not None:
        print(f"trajectory         T = {res.trajectory.duration:.4f} s, verified "
              f"{bool(res.trajectory.success)} (with the payload attached)")
    print(f"wall time          {res.wall_time_s:.1f} s, {len(res.probes)} "
          f"{'stages' if args.method == 'nlp' else 'probes'}")
    for line in scene_lines(data):
        print(line)
    for line in robustness_lines(data, "", 18):
        print(line)


def _print_curve(curve) -> None:
    """The trade-off curve's table."""
    if curve.time_optimal_note:
        print(f"\nnote: {curve.time_optimal_note}")
    print("\nbound on T (s)  x T_opt   max payload (kg)   T (s)    verified")
    for pnt in curve.points:
        rel = pnt["max_duration_x_time_optimal"]
        mp = pnt["max_payload_kg"]
        print(f"{pnt['max_duration_s']:14.4g}  {'' if rel is None else f'{rel:6.3g}':>6}   "
              f"{_num(mp):>16}   "
              f"{_num(pnt['duration_s']):>6}"
              f"   {pnt['verified']}")


def _write(args, data: dict, curve, title: str) -> None:
    """The answer (``--out``), the curve's CSV and plot, each said once written."""
    from ..files.atomic import write_json, write_text

    if args.out:
        with writing(args.out, "--out"):
            write_json(args.out, data)
    if curve is not None and args.csv:
        cols = ["max_duration_s", "max_duration_x_time_optimal", "max_payload_kg",
                "duration_s", "ratio_to_static", "verified"]
        lines = ["# strongarm payload trade-off; units: s, kg", ",".join(cols)]
        lines += [",".join("" if p[c] is None else str(p[c]) for c in cols)
                  for p in curve.points]
        with writing(args.csv, "--csv"):
            write_text(args.csv, "\n".join(lines) + "\n")
    if curve is not None and args.plot:
        from ..display.plotting import plot_payload_curve

        with writing(args.plot, "--plot"):
            plot_payload_curve(curve, path=args.plot, title=title)
    for label, path in (("result", args.out), ("curve CSV", args.csv),
                        ("curve plot", args.plot)):
        if path:
            print(f"{label:<18} {path}")


def _interval(args, request, jobs, init, progress) -> int:
    """``strongarm payload --around KG``: the widest certified interval around KG."""
    from ..files.atomic import write_json
    from ..questions.interval import max_payload_interval
    from ._args import EXIT_NOT_FOUND, InputError

    if not (np.isfinite(args.around) and args.around > 0):
        raise InputError(f"--around must be a mass > 0 kg, got {args.around}")
    if args.durations is not None or args.method != "nlp":
        raise InputError("--around answers its own question: give neither --durations nor "
                         "--method")
    res = max_payload_interval(request, nominal=args.around, starts=args.starts,
                               seed=args.seed, jobs=jobs, resolution=args.resolution,
                               progress=progress, init=init)
    if args.no_robustness and res.trajectory is not None:
        res.trajectory.skip_robustness("--no-robustness")
    data = res.to_dict(args.samples)
    print(f"payload interval   {res.message}")
    if res.trajectory is not None:
        print(f"trajectory         T = {res.trajectory.duration:.4f} s, verified "
              f"{bool(res.trajectory.success)} at both ends of the interval")
    print(f"wall time          {res.wall_time_s:.1f} s, {len(res.probes)} probes")
    for line in scene_lines(data):
        print(line)
    for line in robustness_lines(data, "", 18):
        print(line)
    if args.out:
        with writing(args.out, "--out"):
            write_json(args.out, data)
        print(f"{'result':<18} {args.out}")
    return 0 if data["success"] else EXIT_NOT_FOUND


def _scene_asked(args) -> bool:
    """Whether the command line itself gives a scene (floor, boxes, spheres, MoveIt)."""
    return any(getattr(args, k, None) for k in ("floor", "box", "sphere", "moveit_scene"))
