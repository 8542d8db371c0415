"""``strongarm payload``: the heaviest payload a task can be done with (kg)."""

from __future__ import annotations

import argparse

import numpy as np


def register(sub) -> None:
    from ._args import add_problem_args

    p = sub.add_parser(
        "payload", help="largest payload (kg) for which the task is feasible",
        description="Largest payload mass (kg) for which a verified smooth trajectory "
                    "performs the task under absolute torque limits (N*m), beside the "
                    "static capacity (largest mass held at rest at every posture of the "
                    "straight joint-space path).")
    p.add_argument("spec", nargs="?", help="optional TOML spec file (robot with payload "
                                           "frame, limits, task)")
    add_problem_args(p, None)
    p.add_argument("--payload-frame", help="frame carrying the payload (URDF arms via spec); "
                                           "the built-in arm carries it at the tip")
    p.add_argument("--splines", default="6", help="cubic splines per joint (default 6)")
    p.add_argument("--points", type=int, default=100, help="N constraint points (default 100)")
    p.add_argument("--starts", type=int, default=8,
                   help="random starts per probe when the warm start fails (default 8)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: cores)")
    p.add_argument("--resolution", type=float, default=0.01,
                   help="relative resolution of the answer (default 0.01 = 1%%)")
    p.add_argument("--max-mass", type=float, default=100.0, help="search cap, kg")
    p.add_argument("--max-duration", type=float, default=60.0, help="upper bound on T, s")
    p.add_argument("--samples", type=int, default=201, help="samples of the trajectory in JSON")
    p.add_argument("--out", help="write the result as JSON (.json)")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=cmd_payload, objective="time", time_weight=1.0, energy_weight=1.0)


def cmd_payload(args: argparse.Namespace) -> int:
    from ..jsonio import write_json
    from ..multistart import default_jobs
    from ..payload import max_payload
    from ..problem import ProblemOptions
    from ._args import (
        EXIT_NOT_FOUND,
        InputError,
        build_robot,
        build_task,
        check_out,
        parse_limits,
        parse_splines,
        positive_int,
    )

    if args.payload:
        raise InputError("--payload is what this command finds; do not give it")
    if args.spec:
        from ..spec import load_spec

        spec = load_spec(args.spec)
        robot, task, limits = spec.robot, spec.task, spec.limits
    else:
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
        limits = parse_limits(args.limits, robot)
    positive_int("--points", args.points, 2)
    positive_int("--starts", args.starts)
    positive_int("--samples", args.samples, 2)
    if not 0 < args.resolution < 1:
        raise InputError(f"--resolution must be in (0, 1), got {args.resolution}")
    if not (np.isfinite(args.max_mass) and args.max_mass > 0):
        raise InputError(f"--max-mass must be > 0 kg, got {args.max_mass}")
    check_out(args.out, "--out", (".json",))
    jobs = positive_int("--jobs", args.jobs) if args.jobs is not None else default_jobs()
    opts = ProblemOptions(n_points=args.points, max_duration=args.max_duration)
    res = max_payload(robot, task, limits, parse_splines(args.splines, robot.dof), opts,
                      starts=args.starts, seed=args.seed, jobs=jobs,
                      resolution=args.resolution, max_mass=args.max_mass,
                      progress=not args.no_progress)
    data = res.to_dict(args.samples)
    if args.out:
        write_json(args.out, data)
    ratio = "null (static capacity is 0)" if res.ratio is None else f"{res.ratio:.3f}"
    print(f"max payload        {res.max_payload_kg:.4g} kg (resolution "
          f"{100 * res.resolution:g} %)")
    print(f"static capacity    {res.static_capacity_kg:.4g} kg: {res.static_reason}")
    print(f"ratio              {ratio}")
    if res.trajectory is not None:
        print(f"trajectory         T = {res.trajectory.duration:.4f} s, verified "
              f"{bool(res.trajectory.success)}")
    print(f"wall time          {res.wall_time_s:.1f} s, {len(res.probes)} probes")
    if args.out:
        print(f"result             {args.out}")
    return 0 if data["success"] else EXIT_NOT_FOUND
