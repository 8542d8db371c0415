"""``strongarm track``: simulate a plan under feed-forward + PD with a wrong payload."""

from __future__ import annotations

import argparse
import math
import sys

from ..files.outputs import check_output, writing
from ._args import EXIT_NOT_FOUND, InputError, floats


def register(sub) -> None:
    from ..certify.tracking import DEFAULT_BANDWIDTH_HZ

    p = sub.add_parser(
        "track", help="simulate a plan under feed-forward + PD control with a payload of "
                      "the wrong mass",
        description="Simulate the plan as a robot runs it: the planned torque (for the "
                    "planned payload) plus PD feedback, saturated at the actuators' torque "
                    "limits, on an arm whose payload is heavier (or lighter) than planned, "
                    "moving by its reference forward dynamics (Pinocchio ABA). Prints and "
                    "stores the largest tracking error (rad) and the peak torque use "
                    "(fraction of the limit). strongarm solve and strongarm payload run this "
                    "check with the default gains at -5 % and +5 % of the planned mass after "
                    "every plan (a payload interval's plan at the interval's ends).")
    p.add_argument("result", metavar="RESULT.json",
                   help="a verified result of strongarm solve (or strongarm payload)")
    p.add_argument("--mass-error", default="5%",
                   help="payload heavier than planned by this fraction of the planned mass: "
                        "5%% or 0.05 (negative: lighter, written --mass-error=-5%%; default "
                        "5%%)")
    p.add_argument("--kp", help="proportional gains, N*m/rad: one value or one per joint "
                                "(default: from the inertia at the start posture)")
    p.add_argument("--kd", help="derivative gains, N*m*s/rad: one value or one per joint "
                                "(default: from the inertia at the start posture)")
    p.add_argument("--bandwidth", type=float, default=DEFAULT_BANDWIDTH_HZ,
                   help="natural frequency of the default gains, Hz (default "
                        f"{DEFAULT_BANDWIDTH_HZ:g}; critically damped)")
    p.add_argument("--out", help="write the simulation as JSON (.json)")
    p.add_argument("--plot", help="plot tracking error and torque use against time "
                                  "(.png/.pdf/.svg)")
    p.set_defaults(func=cmd_track)


def mass_error(text: str) -> float:
    """``"5%"`` -> 0.05, ``"-0.1"`` -> -0.1; errors name ``--mass-error``."""
    s = str(text).strip()
    pct = s.endswith("%")
    try:
        v = float(s[:-1] if pct else s)
    except ValueError:
        raise InputError(f"--mass-error: expected a percentage (5%) or a fraction (0.05), "
                         f"got {text!r}") from None
    v = v / 100.0 if pct else v
    if not math.isfinite(v) or v < -1.0 or v > 10.0:
        raise InputError(f"--mass-error must be between -100% and +1000% of the planned "
                         f"mass, got {text!r}")
    return v


def _gains(text: str | None, label: str):
    if text is None:
        return None
    vals = floats(text, label)
    if any(v < 0 for v in vals):
        raise InputError(f"{label} must be >= 0, got {text!r}")
    return vals


def cmd_track(args: argparse.Namespace) -> int:
    from ..certify.tracking import track
    from ..files.atomic import write_json
    from ..files.results import load_result

    e = mass_error(args.mass_error)
    kp, kd = _gains(args.kp, "--kp"), _gains(args.kd, "--kd")
    if not (math.isfinite(args.bandwidth) and 0 < args.bandwidth <= 1e3):
        raise InputError(f"--bandwidth must be in (0, 1000] Hz, got {args.bandwidth}")
    check_output(args.out, "--out", (".json",))
    check_output(args.plot, "--plot", (".png", ".pdf", ".svg"))
    res = load_result(args.result)
    try:
        tr = track(res, e, kp, kd, bandwidth_hz=args.bandwidth)
    except ValueError as err:  # the gains' length, a plan without payload: name the option
        msg = str(err)
        for name in ("kp", "kd"):
            if msg.startswith(name + " "):
                msg = "--" + msg
        if msg.startswith("mass error"):
            msg = "--" + msg.replace(" ", "-", 1)
        raise InputError(msg) from None
    data = tr.to_dict()
    data["result"] = str(args.result)
    print(f"tracking           {tr.robot} {tr.task}: payload {tr.mass_true_kg:.6g} kg "
          f"simulated for a plan of {tr.mass_planned_kg:.6g} kg ({100 * e:+.3g} %)")
    print(f"gains              {tr.gains}")
    print("  kp (N*m/rad)     " + ", ".join(f"{v:.4g}" for v in tr.kp))
    print("  kd (N*m*s/rad)   " + ", ".join(f"{v:.4g}" for v in tr.kd))
    if not tr.success:
        print(f"FAILED: {tr.message}", file=sys.stderr)
    print(f"max tracking error {tr.max_tracking_error:.4g} rad ({tr.max_tracking_error_joint}, "
          f"t = {tr.max_tracking_error_time:.4g} s)")
    print(f"peak torque use    {tr.peak_torque_use:.4g} of the limit ({tr.peak_torque_joint}); "
          f"saturated at {100 * tr.saturated_fraction:.3g} % of the samples")
    print(f"final state error  {tr.final_state_error:.4g} (rad, rad/s) at T")
    if args.out:
        with writing(args.out, "--out"):
            write_json(args.out, data)
    if args.plot:
        from ..display.tracking import plot_tracking

        with writing(args.plot, "--plot"):
            plot_tracking(data, args.plot)
    for label, path in (("result", args.out), ("figure", args.plot)):
        if path:
            print(f"{label:<18} {path}")
    return 0 if tr.success else EXIT_NOT_FOUND
