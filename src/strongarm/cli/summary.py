"""The summaries ``strongarm solve`` and ``strongarm payload`` print, read from the typed
result document (:mod:`strongarm.files.schema`), never from string keys.

A document is typed as the file would hold it (:func:`as_written`: non-finite numbers
become null, as the writer stores them), so the summary says what the file says. The
command line's own words (option names) are added here, not in the library.
"""

from __future__ import annotations

import math

from ..files.schema import (
    Anytime,
    Geometry,
    PayloadInterval,
    TrajectoryDocument,
    given,
    schema_of,
    typed,
)


def as_written(data, schema=None):
    """``data`` (a result document, or already a typed one) as its typed document, with
    what the writer stores as null (inf, NaN) null.

    Parameters
    ----------
    data : dict or Struct
    schema : type, optional
        The struct (default: by the document's ``format``).
    """
    if not isinstance(data, dict):
        return data
    from ..files.atomic import json_values

    return typed(json_values(data), "result", schema or schema_of(data))


def fragile_words(data) -> str:
    """`` (fragile: why; see --reserve)`` where the tracking check found the plan fragile
    (the document's ``fragile``), else "": said on the summary's first line."""
    doc = as_written(data)
    if not given(doc.fragile):
        return ""
    return f" (fragile: {given(doc.fragile_reason) or 'see the tracking check'}; see --reserve)"


def reserve_words(limits: dict | None) -> str:
    """``; 5 % torque reserve kept: ...`` for limits (a document's) that keep one."""
    r = (limits or {}).get("torque_reserve")
    if not r:
        return ""
    return (f"; {100 * r:g} % torque reserve kept (--reserve): planned and certified within "
            f"{100 * (1 - r):g} % of these torque limits, the tracking check saturating at "
            f"the full ones")


def robustness_lines(data, indent: str = "  ", width: int = 20) -> list[str]:
    """The summary's lines of the tracking check at the mass errors (none when skipped
    for want of a payload or of a plan): of a plan or of a question's answer (whose plan's
    check is lifted to its top level)."""
    doc = as_written(data)
    rob = given(doc.robustness)
    skipped = given(doc.robustness_skipped) or ""
    if not rob:
        return ([f"{indent}{'tracking check':<{width}} {skipped}"]
                if skipped.startswith("the tracking check failed") else [])
    first = rob[0]
    mid = " (the interval's midpoint)" if first.end else ""
    out = [f"{indent}{'tracking check':<{width}} feed-forward for "
           f"{first.feed_forward_mass_kg:.4g} kg{mid} + PD at {first.bandwidth_hz:g} Hz, "
           f"saturated at the torque limits (the default of strongarm track; "
           f"{given(doc.robustness_wall_time_s) or 0.0:.2f} s)"]
    for r in rob:
        pct = f"{100 * r.mass_error:+.3g} %"
        which = f"{r.end} end, {pct}" if r.end else pct
        state = (f"max error {r.max_tracking_error_rad:.3g} rad "
                 f"({r.max_tracking_error_joint}), saturated at "
                 f"{100 * r.saturated_fraction:.3g} % of {r.samples} samples")
        state += _tracked_clearance_words(r)
        if not r.success:
            state = f"SIMULATION FAILED: {r.message}"
        out.append(f"{indent}{'  at ' + format(r.mass_kg, '.4g') + ' kg':<{width}} "
                   f"({which}) {state}")
    hint = given(doc.robustness_hint)
    if hint:
        interval = given(doc.robustness_interval_kg)
        if interval:  # the command line's way to ask for it
            lo, hi = interval
            hint += f" (--payload-range {lo:.4g},{hi:.4g} on the command line)"
        out.append(f"{indent}{'robustness':<{width}} {hint}")
    return out


def _tracked_clearance_words(r) -> str:
    """``; tracked motion clear by >= X mm (pair)`` (or COLLIDES) of a tracking entry
    measured in a scene, else ""."""
    c, low = given(r.clearance_m), given(r.clearance_sampled_min_m)
    if c is None and low is None:
        return ""
    pair = " / ".join(given(r.clearance_pair) or [])
    if low is not None and low < 0:
        return (f"; tracked motion COLLIDES ({pair} at t = "
                f"{given(r.clearance_time_s) or 0.0:.4g} s)")
    if c is None:  # no pair ever within the cutoff
        return "; tracked motion clear of the scene"
    if c < 0:
        return f"; tracked motion NOT certified clear (closest sample {1000 * low:.3g} mm)"
    return f"; tracked motion clear by >= {1000 * c:.3g} mm ({pair})"


def payload_interval_lines(pi: PayloadInterval | None) -> list[str]:
    """The summary's lines of a plan certified for a payload interval."""
    if not pi:
        return []
    lo, hi = pi.interval_kg
    a, b = pi.holds_kg
    out = [f"  payload interval     certified for {lo:g} .. {hi:g} kg: both ends verified "
           f"(dense grid, simulation, RNEA); torque limits hold on the grid for "
           f"{a:.4g} .. {b:.4g} kg"]
    beyond = [p for p in pi.at if p.mass_kg < lo or p.mass_kg > hi]
    if beyond:
        out.append("  beyond the interval  torque margin " + ", ".join(
            f"{100 * p.torque_margin:+.3g} % at {p.mass_kg:.4g} kg" for p in beyond))
    return out


def _bound_lines(doc: TrajectoryDocument) -> list[str]:
    """The limit scale and the baselines' bounds (effort bound, time-optimal T)."""
    out = []
    scale, bound = given(doc.limit_scale), given(doc.effort_bound)
    if scale is not None:
        out.append(f"  limit scale s        {scale:.6g} of the given limits "
                   f"(T <= {doc.max_duration_s:g} s)")
        if bound:
            out.append(f"  effort bound         {bound:.6g} for any torque history (ratio "
                       f"{given(doc.effort_bound_ratio):.4f})")
    out.append(f"  duration T           {doc.duration:.6f} s")
    t_opt = given(doc.time_optimal_duration)
    if t_opt:
        out.append(f"  time-optimal T       {t_opt:.6f} s (ratio "
                   f"{given(doc.time_optimal_ratio):.4f})")
    if given(doc.bounds_note) and (t_opt or bound):
        out.append(f"  bounds               {doc.bounds_note}")
    return out


def _certificate_lines(doc: TrajectoryDocument) -> list[str]:
    """What the certificate checked: the dense grid, the simulation, the drift, RNEA."""
    ver = doc.verification
    out = [f"  max limit violation  {100 * doc.max_violation:.3g} % of the limit (negative = "
           f"margin), dense grid of {ver.dense_points} points"]
    if ver.simulation_windows:
        out.append(f"  forward simulation   defect {ver.simulation_defect_rate:.3g} "
                   f"(rad, rad/s) per s over {ver.simulation_windows} windows of at most "
                   f"{ver.simulation_window_s:.3g} s")
    if doc.final_state_error is not None:
        out.append(f"  open-loop drift      {doc.final_state_error:.3g} (rad, rad/s) at T "
                   f"without feedback (information)")
    elif ver.open_loop_horizon_s is not None:
        out.append(f"  open-loop drift      beyond 1 (rad, rad/s) after "
                   f"{ver.open_loop_horizon_s:.3g} s without feedback (information)")
    if ver.inverse_dynamics_error_nm is not None:
        out.append(f"  inverse dynamics     within {ver.inverse_dynamics_error_nm:.3g} N*m of "
                   f"pinocchio.rnea")
    return out


def summary(res, data) -> str:
    """The summary ``strongarm solve`` prints of a plan.

    Parameters
    ----------
    res : TrajectoryResult
        Its ``success`` and ``message``.
    data : dict or TrajectoryDocument
        Its document (:meth:`TrajectoryResult.to_dict`).

    Returns
    -------
    str
    """
    doc = as_written(data, TrajectoryDocument)
    lines = [f"{'SUCCESS' if res.success else 'FAILED'}{fragile_words(doc)}: {res.message}"]
    if given(doc.why):
        lines.append(f"  why                  {doc.why}")
    if doc.duration is not None:
        lines += _bound_lines(doc)
        lines.append(f"  energy               {given(doc.energy):.6g} N^2*m^2*s")
        lines += _certificate_lines(doc)
        lines += _geometry_lines(doc.verification.geometry if doc.verification else None)
        lines += payload_interval_lines(given(doc.payload_interval))
        lines += robustness_lines(doc)
    lines += _clearance_lines(doc)
    for k, note in enumerate(given(doc.input_notes) or ()):
        lines.append(f"  {'input' if k == 0 else '':<20} {note}")
    src = (doc.limits or {}).get("sources") or {}
    if src or reserve_words(doc.limits):
        kinds: dict[str, list[str]] = {}  # one source, the kinds it gave
        for k, v in src.items():
            if k != "absent":
                kinds.setdefault(str(v), []).append(k)
        known = ", ".join(f"{_and(ks)} from {v}" for v, ks in kinds.items()) or \
            (doc.limits or {}).get("description", "")
        if any("profile" in v for v in kinds):
            known += " ([limits] profile = \"none\" or --limit-profile none: without it)"
        lines.append(f"  limits               {known}"
                     + (f"; not given by the URDF: {', '.join(src['absent'])}"
                        if src.get("absent") else "") + reserve_words(doc.limits))
    lines += _anytime_lines(given(doc.anytime), given(doc.plan_kind))
    st = doc.starts
    lines.append(f"  starts               {st.tried} tried, {st.converged} converged, "
                 f"{st.succeeded} feasible"
                 + (f"; best from a {st.winner_family} start" if st.winner_family else ""))
    lines.append(f"  wall time            {doc.wall_time_s:.2f} s")
    return "\n".join(lines)


def _anytime_lines(any_: Anytime | None, kind: str | None) -> list[str]:
    """Which plan a request in clutter returned, and what T each phase reached."""
    if not any_:
        return []
    pt, opt = any_.path_timed_duration_s, any_.optimised_duration_s
    ph = any_.phases_s
    what = {"path-timed": "path-timed (TOPP-RA along a collision-free path, slowed to the "
                          "limits; not optimised)",
            "optimised": "optimised by the NLP"}.get(kind or "", "none certified")
    out = [f"  plan                 {what}"]
    pt_s, opt_s = (f"{v:.4g} s" if v else "-" for v in (pt, opt))
    out.append(f"  {'':<20} path-timed T {pt_s} (paths {ph.get('paths_s', 0):.2f} s, timing "
               f"and certifying {ph.get('path_timed_s', 0):.2f} s); NLP T {opt_s}"
               + (f" ({ph['nlp_s']:.2f} s)" if ph.get("nlp_s") else
                  (" (not run: --no-improve)" if any_.improve is False else
                   " (not run: too little of --time-limit left)") if pt else ""))
    return out


def scene_lines(data) -> list[str]:
    """The scene's lines of ``strongarm payload``'s summary (its plan under
    ``trajectory``), in its 19-column layout."""
    doc = as_written(data)
    plan = getattr(doc, "trajectory", None)  # a plan document: its scene alone
    lines = _clearance_lines(TrajectoryDocument(
        scene=doc.scene, verification=plan.verification if plan is not None else None))
    return [f"{line[2:23].strip():<19}{line[23:]}" for line in lines]


def _geometry_lines(geo: Geometry | None) -> list[str]:
    """The poses, lines and via points as Pinocchio's forward kinematics found them."""
    if not geo:
        return []
    out = []
    for label, (dp, da) in geo.pose_errors.items():
        out.append(f"  {label:<20} met within {dp:.2g} m and {da:.2g} rad (Pinocchio FK)")
    for label, c in geo.lines.items():
        if c.interval_s is None:
            continue
        t0, t1 = c.interval_s
        out.append(f"  {label:<20} {1000 * c.distance_bound_m:.3g} mm from the line and "
                   f"{c.angle_bound_rad:.3g} rad from the pose, certified between samples "
                   f"over [{t0:.4g}, {t1:.4g}] s (tolerances {1000 * c.tolerance_m:g} mm, "
                   f"{c.angle_tolerance_rad:g} rad)")
    for i, v in enumerate(geo.vias):
        out.append(f"  {'via ' + str(i + 1):<20} passed within {v.posture_error_rad:.2g} "
                   f"rad at t = {v.time_s:.4g} s")
    return out


def _clearance_lines(doc: TrajectoryDocument) -> list[str]:
    """The scene's lines of the summary: certified clearance, closest pair, what was not
    checked."""
    sc = given(doc.scene)
    if sc is None:
        return []
    cc = doc.verification.clearance if doc.verification is not None else None
    out = []
    if cc is not None and cc.clearance_m is not None:
        state = "certified" if cc.passed else "NOT certified"
        count = f"({cc.samples + cc.extra_samples} samples, exact meshes)"
        from ..model.scene.exact import CUTOFF

        low = cc.sampled_min_m
        if low is None or not math.isfinite(low):  # no pair ever within the cutoff
            out.append(f"  clearance            > {1000 * CUTOFF:g} mm {state} over the whole "
                       f"motion (margin {1000 * cc.margin_m:g} mm): no checked pair comes "
                       f"within {1000 * CUTOFF:g} mm at any sample {count}")
        else:
            out.append(f"  clearance            >= {1000 * cc.clearance_m:.3g} mm {state} "
                       f"over the whole motion (margin {1000 * cc.margin_m:g} mm); closest "
                       f"sample {1000 * low:.3g} mm, {' / '.join(cc.pair)} "
                       f"at t = {cc.time_s:.4g} s {count}")
    geo = sc.geometry
    checks = "self-collision checked" if sc.self_collision else \
        "self-collision UNCHECKED (--no-self-collision)"
    n = len(geo.pairs) if geo is not None else 0
    out.append(f"  scene                {n} pair{'s' if n != 1 else ''} kept apart, {checks}")
    for note in geo.notes if geo is not None else []:
        if not note.startswith("self-collision not"):
            out.append(f"                       {note}")
    return out


def _and(words: list[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]
