"""``strongarm solve``: plan a verified smooth trajectory."""

from __future__ import annotations

import sys
import time

from .. import defaults
from ..defaults import MAX_PAYLOAD_KG
from ._args import (
    EXIT_NOT_FOUND,
    InputError,
    add_moveit_args,
    add_pose_args,
    add_problem_args,
    add_scene_args,
    add_solver_args,
    build_scene,
    check_moveit_args,
    check_out,
    floats,
    make_request,
    positive_int,
    problem_inputs,
)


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
    add_scene_args(p)
    add_moveit_args(p)
    add_pose_args(p)
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help="seconds the whole request may take (default: "
                        f"{defaults.SCENE_TIME_LIMIT:g} s for a URDF arm in a scene, where the "
                        "first certified plan comes from a collision-free path timed under "
                        "the limits; none elsewhere)")
    p.add_argument("--improve", action="store_true", default=defaults.IMPROVE,
                   help="in a scene: after the first certified plan, spend the rest of "
                        "--time-limit minimising T with the NLP; the lower certified T is "
                        "returned")
    p.add_argument("--samples", type=int, default=201,
                   help="K evenly spaced samples from 0 to T written to the JSON (default 201)")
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


def robustness_lines(data: dict, indent: str = "  ", width: int = 20) -> list[str]:
    """The summary's lines of the tracking check at the mass errors (none when skipped
    for want of a payload or of a plan)."""
    rob = data.get("robustness")
    skipped = data.get("robustness_skipped") or ""
    if not rob:
        return ([f"{indent}{'tracking check':<{width}} {skipped}"]
                if skipped.startswith("the tracking check failed") else [])
    ff = rob[0]["feed_forward_mass_kg"]
    mid = " (the interval's midpoint)" if rob[0]["end"] else ""
    out = [f"{indent}{'tracking check':<{width}} feed-forward for {ff:.4g} kg{mid} + PD at "
           f"{rob[0]['bandwidth_hz']:g} Hz, saturated at the torque limits (the default of "
           f"strongarm track; {data.get('robustness_wall_time_s', 0.0):.2f} s)"]
    for r in rob:
        pct = f"{100 * r['mass_error']:+.3g} %"
        which = f"{r['end']} end, {pct}" if r["end"] else pct
        state = (f"max error {r['max_tracking_error_rad']:.3g} rad "
                 f"({r['max_tracking_error_joint']}), saturated at "
                 f"{100 * r['saturated_fraction']:.3g} % of {r['samples']} samples")
        if not r["success"]:
            state = f"SIMULATION FAILED: {r['message']}"
        out.append(f"{indent}{'  at ' + format(r['mass_kg'], '.4g') + ' kg':<{width}} "
                   f"({which}) {state}")
    if data.get("robustness_hint"):
        hint = data["robustness_hint"]
        if data.get("robustness_interval_kg"):  # the command line's way to ask for it
            lo, hi = data["robustness_interval_kg"]
            hint += f" (--payload-range {lo:.4g},{hi:.4g} on the command line)"
        out.append(f"{indent}{'robustness':<{width}} {hint}")
    return out


def payload_interval_lines(pi: dict | None) -> list[str]:
    """The summary's lines of a plan certified for a payload interval."""
    if not pi:
        return []
    lo, hi = pi["interval_kg"]
    a, b = pi["holds_kg"]
    out = [f"  payload interval     certified for {lo:g} .. {hi:g} kg: both ends verified "
           f"(dense grid, simulation, RNEA); torque limits hold on the grid for "
           f"{a:.4g} .. {b:.4g} kg"]
    beyond = [p for p in pi["at"] if p["mass_kg"] < lo or p["mass_kg"] > hi]
    if beyond:
        out.append("  beyond the interval  torque margin " + ", ".join(
            f"{100 * p['torque_margin']:+.3g} % at {p['mass_kg']:.4g} kg" for p in beyond))
    return out


def summary(res, data: dict) -> str:
    lines = []
    st = data["starts"]
    state = "SUCCESS" if res.success else "FAILED"
    lines.append(f"{state}: {res.message}")
    if data.get("why"):
        lines.append(f"  why                  {data['why']}")
    if data.get("duration") is not None:
        if data.get("limit_scale") is not None:
            lines.append(f"  limit scale s        {data['limit_scale']:.6g} of the given limits "
                         f"(T <= {data['max_duration_s']:g} s)")
            if data.get("effort_bound"):
                lines.append(f"  effort bound         {data['effort_bound']:.6g} for any torque "
                             f"history (ratio {data['effort_bound_ratio']:.4f})")
        lines.append(f"  duration T           {data['duration']:.6f} s")
        if data.get("time_optimal_duration"):
            lines.append(f"  time-optimal T       {data['time_optimal_duration']:.6f} s "
                         f"(ratio {data['time_optimal_ratio']:.4f})")
        if data.get("bounds_note") and (data.get("time_optimal_duration")
                                        or data.get("effort_bound")):
            lines.append(f"  bounds               {data['bounds_note']}")
        lines.append(f"  energy               {data['energy']:.6g} N^2*m^2*s")
        lines.append(f"  max limit violation  {100 * data['max_violation']:.3g} % of the limit"
                     f" (negative = margin), dense grid of "
                     f"{data['verification']['dense_points']} points")
        ver = data["verification"] or {}
        if ver.get("simulation_windows"):
            lines.append(f"  forward simulation   defect {ver['simulation_defect_rate']:.3g} "
                         f"(rad, rad/s) per s over {ver['simulation_windows']} windows of at "
                         f"most {ver['simulation_window_s']:.3g} s")
        if data.get("final_state_error") is not None:
            lines.append(f"  open-loop drift      {data['final_state_error']:.3g} (rad, rad/s) "
                         f"at T without feedback (information)")
        elif ver.get("open_loop_horizon_s") is not None:
            lines.append(f"  open-loop drift      beyond 1 (rad, rad/s) after "
                         f"{ver['open_loop_horizon_s']:.3g} s without feedback (information)")
        if ver.get("inverse_dynamics_error_nm") is not None:
            lines.append(f"  inverse dynamics     within {ver['inverse_dynamics_error_nm']:.3g} "
                         f"N*m of pinocchio.rnea")
        lines += _geometry_lines(ver.get("geometry"))
        lines += payload_interval_lines(data.get("payload_interval"))
        lines += robustness_lines(data)
    lines += _clearance_lines(data)
    for k, note in enumerate(data.get("input_notes") or ()):
        lines.append(f"  {'input' if k == 0 else '':<20} {note}")
    src = (data.get("limits") or {}).get("sources") or {}
    if src:
        given = ", ".join(f"{k} from {v}" for k, v in src.items() if k != "absent")
        lines.append(f"  limits               {given}"
                     + (f"; not given by the URDF: {', '.join(src['absent'])}"
                        if src.get("absent") else ""))
    lines += _anytime_lines(data.get("anytime"), data.get("plan_kind"))
    lines.append(f"  starts               {st['tried']} tried, {st['converged']} converged, "
                 f"{st['succeeded']} feasible"
                 + (f"; best from a {st['winner_family']} start" if st.get("winner_family")
                    else ""))
    lines.append(f"  wall time            {data['wall_time_s']:.2f} s")
    return "\n".join(lines)



def _anytime_lines(any_: dict | None, kind: str | None) -> list[str]:
    """Which plan a request in clutter returned, and what T each phase reached."""
    if not any_:
        return []
    pt, opt = any_.get("path_timed_duration_s"), any_.get("optimised_duration_s")
    ph = any_.get("phases_s") or {}
    what = {"path-timed": "path-timed (TOPP-RA along a collision-free path, slowed to the "
                          "limits; not optimised)",
            "optimised": "optimised by the NLP"}.get(kind or "", "none certified")
    out = [f"  plan                 {what}"]
    pt_s, opt_s = (f"{v:.4g} s" if v else "-" for v in (pt, opt))
    out.append(f"  {'':<20} path-timed T {pt_s} (paths {ph.get('paths_s', 0):.2f} s, timing "
               f"and certifying {ph.get('path_timed_s', 0):.2f} s); NLP T {opt_s}"
               + (f" ({ph['nlp_s']:.2f} s)" if ph.get("nlp_s") else
                  " (not run: --improve spends the rest of --time-limit on it)"
                  if pt else ""))
    return out


def scene_lines(data: dict) -> list[str]:
    """The scene's lines of ``strongarm payload``'s summary (its plan under
    ``trajectory``), in its 19-column layout."""
    plan = data.get("trajectory") or {}
    lines = _clearance_lines({"scene": data.get("scene"),
                              "verification": plan.get("verification")})
    return [f"{line[2:23].strip():<19}{line[23:]}" for line in lines]


def _geometry_lines(geo: dict | None) -> list[str]:
    """The poses, lines and via points as Pinocchio's forward kinematics found them."""
    if not geo:
        return []
    out = []
    for label, (dp, da) in (geo.get("pose_errors") or {}).items():
        out.append(f"  {label:<20} met within {dp:.2g} m and {da:.2g} rad (Pinocchio FK)")
    for label, c in (geo.get("lines") or {}).items():
        if c.get("interval_s") is None:
            continue
        t0, t1 = c["interval_s"]
        out.append(f"  {label:<20} {1000 * c['distance_bound_m']:.3g} mm from the line and "
                   f"{c['angle_bound_rad']:.3g} rad from the pose, certified between samples "
                   f"over [{t0:.4g}, {t1:.4g}] s (tolerances {1000 * c['tolerance_m']:g} mm, "
                   f"{c['angle_tolerance_rad']:g} rad)")
    for i, v in enumerate(geo.get("vias") or []):
        out.append(f"  {'via ' + str(i + 1):<20} passed within {v['posture_error_rad']:.2g} "
                   f"rad at t = {v['time_s']:.4g} s")
    return out


def _clearance_lines(data: dict) -> list[str]:
    """The scene's lines of the summary: certified clearance, closest pair, what was not
    checked."""
    sc = data.get("scene")
    if sc is None:
        return []
    cc = (data.get("verification") or {}).get("clearance")
    out = []
    if cc is not None and cc.get("clearance_m") is not None:
        state = "certified" if cc["passed"] else "NOT certified"
        count = f"({cc['samples'] + cc['extra_samples']} samples, exact meshes)"
        import math

        from ..model.scene.exact import CUTOFF

        low = cc.get("sampled_min_m")
        if low is None or not math.isfinite(low):  # no pair ever within the cutoff
            out.append(f"  clearance            > {1000 * CUTOFF:g} mm {state} over the whole "
                       f"motion (margin {1000 * cc['margin_m']:g} mm): no checked pair comes "
                       f"within {1000 * CUTOFF:g} mm at any sample {count}")
        else:
            out.append(f"  clearance            >= {1000 * cc['clearance_m']:.3g} mm {state} "
                       f"over the whole motion (margin {1000 * cc['margin_m']:g} mm); closest "
                       f"sample {1000 * cc['sampled_min_m']:.3g} mm, {' / '.join(cc['pair'])} "
                       f"at t = {cc['time_s']:.4g} s {count}")
    geo = sc.get("geometry") or {}
    checks = "self-collision checked" if sc.get("self_collision") else \
        "self-collision UNCHECKED (--no-self-collision)"
    n = len(geo.get("pairs", []))
    out.append(f"  scene                {n} pair{'s' if n != 1 else ''} kept apart, {checks}")
    for note in geo.get("notes", []):
        if not note.startswith("self-collision not"):
            out.append(f"                       {note}")
    return out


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
                           spec.inputs() if spec is not None else None)
    if args.starts is not None:
        positive_int("--starts", args.starts)
    positive_int("--seed", args.seed, 0)
    positive_int("--samples", args.samples, 2)
    jobs = positive_int("--jobs", args.jobs) if args.jobs is not None else default_jobs()
    check_out(args.out, "--out", (".json",))
    check_out(args.plot, "--plot", (".png", ".pdf", ".svg"))
    check_out(getattr(args, "report", None), "--report", (".html",))
    from ..model.limits import unheld_notes

    unheld = unheld_notes(robot, task, limits)  # said up front, not refused (README)
    for note in unheld:
        print(f"strongarm solve: note: {note}; a plan must arrive there still accelerating",
              file=sys.stderr, flush=True)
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


def emit(res, data: dict, args) -> int:
    from ..files.atomic import write_json

    if args.out:
        write_json(args.out, data)
    if args.plot and data.get("t"):
        from ..display.plotting import plot_trajectory

        plot_trajectory(data, args.plot)
    if getattr(args, "report", None) and data.get("t"):
        from ..display.report import write_report

        write_report(data, args.report)
    print(summary(res, data))
    for label, path in (("result", args.out), ("figure", args.plot),
                        ("report", getattr(args, "report", None))):
        if path:
            print(f"  {label:<20} {path}")
    return 0 if res.success else EXIT_NOT_FOUND


