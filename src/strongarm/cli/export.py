"""``strongarm export``: a verified plan at the controller's rate (CSV, ROS 2, rosbag2)."""

from __future__ import annotations

import argparse
import sys

from ._args import EXIT_NOT_FOUND


def register(sub) -> None:
    from ..files.exports import FORMATS, MAX_RATE_HZ, TOPIC

    p = sub.add_parser(
        "export", help="write a verified plan at a controller's rate (CSV, ROS 2 YAML, bag)",
        description="Sample a verified plan at a controller's rate: a point at every "
                    "t = k/rate s, k = 0 .. floor(T*rate), and a last one at T when T*rate "
                    "is not whole (or, with --retime, T stretched to the next whole period "
                    "and the plan re-verified). Every value is the spline's own at its time; "
                    "torques are the inverse dynamics (N*m). csv: t, q (rad), qd (rad/s), "
                    "qdd (rad/s^2), tau (N*m) per joint; ros2: a "
                    "trajectory_msgs/msg/JointTrajectory in YAML (for ros2 topic pub); mcap: "
                    "that message in a rosbag2 directory with MCAP storage (for ros2 bag "
                    "play).")
    p.add_argument("result", metavar="RESULT.json",
                   help="a verified result of strongarm solve (or strongarm payload)")
    p.add_argument("--rate", type=float, required=True,
                   help=f"controller rate, Hz, in (0, {MAX_RATE_HZ:g}]")
    p.add_argument("--format", choices=FORMATS, default=None,
                   help="csv, ros2 (YAML) or mcap (a bag directory); default from the "
                        "suffix of --out (.csv, .yaml)")
    p.add_argument("--out", required=True,
                   help="output file (.csv, .yaml) or, for mcap, a new bag directory")
    p.add_argument("--retime", action="store_true",
                   help="stretch T to the next whole period of the rate and re-verify the "
                        "plan (default: keep T, the last period is shorter)")
    p.add_argument("--topic", default=TOPIC, help=f"the bag's topic (default {TOPIC})")
    p.set_defaults(func=cmd_export)


def cmd_export(args: argparse.Namespace) -> int:
    from ..certify.verification import verify
    from ..errors import InputError
    from ..files.exports import RetimeError, check_output, check_rate, format_of, sample, write
    from ..files.outputs import writing
    from ..files.results import load_result

    try:
        rate = check_rate(args.rate)
    except ValueError as err:
        raise InputError(f"--{err}") from None
    try:
        fmt = format_of(args.out, args.format)
    except ValueError:
        raise InputError(f"--format: cannot tell it from --out {args.out!r}; give --format "
                         "csv, ros2 or mcap") from None
    check_output(args.out, fmt, "--out")
    if not args.topic.startswith("/") or any(c.isspace() for c in args.topic):
        raise InputError(f"--topic must be an absolute ROS name (/name), got {args.topic!r}")
    res = load_result(args.result)
    try:
        s = sample(res, rate, args.retime, verify)
    except RetimeError as err:  # a valid request without a verified plan: exit 1
        print(f"strongarm export: {err}", file=sys.stderr)
        return EXIT_NOT_FOUND
    with writing(args.out, "--out"):
        write(s, args.out, fmt, args.topic)
    n = s.t.size
    grid = ("whole periods" if s.whole else
            f"a shorter last period of {s.t[-1] - s.t[-2]:.6g} s")
    print(f"exported     {n} points at {rate:g} Hz, T = {s.duration:.9g} s ({grid})"
          + (f"; retimed from {s.original_duration:.9g} s, re-verified" if s.retimed else ""))
    if s.payload_range is not None:
        print(f"payload      certified for {s.payload_range[0]:g} .. {s.payload_range[1]:g} "
              f"kg: torques of the midpoint {s.payload_kg:g} kg, with the envelope of both "
              "ends" + (" (CSV)" if fmt == "csv" else ""))
    print(f"{fmt:<12} {args.out}")
    return 0
