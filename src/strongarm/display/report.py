"""A self-contained HTML report of one trajectory result.

:func:`write_report` writes a single ``.html`` file that needs nothing else: the CSS,
the data (as inline JSON) and a small vanilla-JavaScript canvas plotter and arm
animation (package data in ``assets/``) are all inline, and a Content-Security-Policy
``<meta>`` (``default-src 'none'``) forbids the page from loading anything, so it opens
offline and makes no network request. It shows the task, the limits, summary figures,
interactive plots of q, qd, qdd and tau with their limits (hover for a read-out, click
to move the animation there), an animation of the arm (play/pause, speed, scrubber),
and, when available, the comparison with the time-optimal (Bang-bang) trajectory, the
payload interval a plan is certified for and a tracking check of it.

This module does not import matplotlib; the arm's drawing coordinates come from
:func:`strongarm.display.animation.arm_geometry` (plain NumPy).
"""

from __future__ import annotations

import functools
import html
import json
import math
from collections.abc import Sequence
from importlib import resources

import numpy as np

from ..files.atomic import write_text
from .animation import arm_geometry, check_samples, torque_bounds

MAX_SAMPLES = 2001  # longer results are thinned (evenly) for the page

# one entry per plotted quantity: key, title, unit, limit keys (lower, upper) or symmetric
_QUANTITIES = (
    ("q", "Joint positions q", "rad", ("position_lower", "position_upper"), None),
    ("qd", "Joint velocities qd", "rad/s", None, "max_velocity"),
    ("qdd", "Joint accelerations qdd", "rad/s²", None, "max_acceleration"),
    ("tau", "Joint torques tau", "N·m", ("lower", "upper"), None),
)


# ------------------------------------------------------------------ helpers
def _num(x: float | None, digits: int = 7) -> float | None:
    """A JSON-safe float rounded to ``digits`` significant digits (None for inf/NaN)."""
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        return None
    return float(f"{x:.{digits}g}")


def _nums(a, digits: int = 7):
    """Nested lists of rounded floats from an array-like."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        return _num(arr, digits)
    return [_nums(v, digits) for v in arr]


def _fmt(x, unit: str = "", digits: int = 4) -> str:
    if x is None:
        return "–"
    try:
        v = float(x)
    except (TypeError, ValueError):
        return html.escape(str(x))
    if not math.isfinite(v):
        return "–"
    text = f"{v:.{digits}g}"
    return f"{text} {unit}".strip()


def _per_joint(values, dof: int) -> list:
    vals = list(values) if isinstance(values, Sequence) and not isinstance(values, str) else []
    return (vals + [None] * dof)[:dof]


def _thin(n: int) -> np.ndarray:
    if n <= MAX_SAMPLES:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, MAX_SAMPLES).round().astype(int))


def _check_bangbang(bangbang: dict, dof: int) -> dict:
    """The parts of a Bang-bang result the page uses, checked."""
    if not isinstance(bangbang, dict):
        raise ValueError("bangbang must be a JSON object (a Bang-bang result)")
    try:
        t, q = check_samples(bangbang)
    except ValueError as err:
        raise ValueError(f"bangbang: {err}") from None
    if q.shape[1] != dof:
        raise ValueError(f"bangbang: q has {q.shape[1]} joints but the result has {dof}")
    tau = np.asarray(bangbang.get("tau") or [], dtype=float)
    if tau.shape != q.shape:
        raise ValueError(f"bangbang: tau must have the shape of q {q.shape}, got {tau.shape}")
    duration = bangbang.get("duration")
    duration = float(t[-1]) if duration is None else float(duration)
    if not math.isfinite(duration) or duration <= 0:
        raise ValueError(f"bangbang: duration must be > 0 s, got {duration}")
    return {"t": t, "q": q, "tau": tau, "duration": duration,
            "switch_times": bangbang.get("switch_times")}


def _plot_data(data: dict, idx: np.ndarray, dof: int) -> list[dict]:
    lim = data.get("limits") or {}
    out = []
    for key, title, unit, pair, sym in _QUANTITIES:
        y = np.asarray(data.get(key) or [], dtype=float)
        if y.ndim != 2 or y.shape[1] != dof:
            continue
        if key == "tau":
            lo, hi = torque_bounds(data, dof)
        elif pair:
            lo = np.array([np.nan if v is None else v for v in _per_joint(lim.get(pair[0]), dof)],
                          float)
            hi = np.array([np.nan if v is None else v for v in _per_joint(lim.get(pair[1]), dof)],
                          float)
        else:
            m = np.array([np.nan if v is None else v for v in _per_joint(lim.get(sym), dof)],
                         float)
            lo, hi = -m, m
        out.append({"key": key, "title": title, "unit": unit, "y": _nums(y[idx].T),
                    "lower": [_num(v) for v in lo], "upper": [_num(v) for v in hi]})
    return out


def _animation_data(data: dict, idx: np.ndarray, projection: str,
                    bb: dict | None) -> tuple[dict | None, str]:
    """Arm drawing coordinates for the page, or ``None`` and the reason."""
    try:
        geo = arm_geometry(data, projection)
    except (ValueError, KeyError, TypeError, ImportError) as err:
        return None, str(err)
    x0, x1, y0, y1 = geo.bounds()
    anim: dict = {"points": _nums(geo.points[idx], 6),
                  "payload": None if geo.payload is None else _nums(geo.payload[idx], 6),
                  "axes": list(geo.axes), "planar": geo.planar}
    if bb is not None:
        try:
            bgeo = arm_geometry(data, projection, q=bb["q"])
        except (ValueError, KeyError, TypeError, ImportError):
            bgeo = None
        if bgeo is not None:
            bidx = _thin(bb["t"].size)
            anim["bb_t"] = _nums(bb["t"][bidx])
            anim["bb_points"] = _nums(bgeo.points[bidx], 6)
            b = bgeo.bounds()
            x0, x1, y0, y1 = min(x0, b[0]), max(x1, b[1]), min(y0, b[2]), max(y1, b[3])
    anim["bounds"] = [x0, x1, y0, y1]
    return anim, ""


def _table(header: Sequence[str], rows: Sequence[Sequence[str]], cls: str = "") -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _task_html(data: dict, names: list[str]) -> str:
    task = data.get("task") or {}
    dof = len(names)
    cols = [("start_position", "start q (rad)"), ("start_velocity", "start qd (rad/s)"),
            ("end_position", "end q (rad)"), ("end_velocity", "end qd (rad/s)"),
            ("start_acceleration", "start qdd (rad/s²)"), ("end_acceleration",
                                                           "end qdd (rad/s²)")]
    cols = [c for c in cols if task.get(c[0]) is not None]
    rows = [[html.escape(names[j])] + [_fmt(_per_joint(task[k], dof)[j]) for k, _ in cols]
            for j in range(dof)]
    return (f"<p>Task <b>{html.escape(str(task.get('name', 'custom')))}</b></p>"
            + _table(["joint"] + [c[1] for c in cols], rows))


def _limits_html(data: dict, names: list[str]) -> str:
    lim = data.get("limits") or {}
    dof = len(names)
    lo, hi = torque_bounds(data, dof)
    cols = [("torque lower (N·m)", list(lo)), ("torque upper (N·m)", list(hi))]
    for key, label in (("position_lower", "q min (rad)"), ("position_upper", "q max (rad)"),
                       ("max_velocity", "|qd| max (rad/s)"),
                       ("max_acceleration", "|qdd| max (rad/s²)"),
                       ("max_jerk", "|qddd| max (rad/s³)"),
                       ("max_torque_rate", "|dτ/dt| max (N·m/s)"), ("stall_torque", "stall (N·m)"),
                       ("no_load_speed", "no-load speed (rad/s)")):
        vals = _per_joint(lim.get(key), dof)
        if any(v is not None for v in vals):
            cols.append((label, vals))
    rows = [[html.escape(names[j])] + [_fmt(c[1][j]) for c in cols] for j in range(dof)]
    desc = lim.get("description")
    note = f"<p>{html.escape(str(desc))}</p>" if desc else ""
    return note + _table(["joint"] + [c[0] for c in cols], rows)


def _summary_html(data: dict, t_opt: float | None) -> str:
    st = data.get("starts") or {}
    ver = data.get("verification") or {}
    viol = data.get("max_violation")
    ok = bool(data.get("success"))
    cards = [
        ("result", "verified" if ok else "not verified", "ok" if ok else "bad"),
        ("duration T", _fmt(data.get("duration"), "s", 6), ""),
        ("energy ∫Στ² dt", _fmt(data.get("energy"), "N²·m²·s"), ""),
        ("max limit violation",
         "–" if viol is None else f"{100 * float(viol):.3g} % of limit", ""),
        ("simulation defect", _fmt(ver.get("simulation_defect_rate"), "(rad, rad/s) per s",
                                   3), ""),
        ("open-loop drift", _fmt(data.get("final_state_error"), "(rad, rad/s)", 3), ""),
        ("starts", f"{st.get('tried', '–')} tried, {st.get('converged', '–')} converged, "
                   f"{st.get('succeeded', '–')} feasible", ""),
    ]
    if t_opt:
        cards.append(("time-optimal T", _fmt(t_opt, "s", 6), ""))
        if data.get("duration"):
            cards.append(("T / T_opt", _fmt(float(data["duration"]) / t_opt, "", 4), ""))
    body = "".join(f'<div class="card {c}"><div class="k">{html.escape(k)}</div>'
                   f'<div class="v">{html.escape(v)}</div></div>' for k, v, c in cards)
    extra = []
    if data.get("message"):
        extra.append(f"<p class=\"msg\">{html.escape(str(data['message']))}</p>")
    if viol is not None:
        extra.append("<p class=\"note\">Violation is the largest excess over any limit as a "
                     "fraction of that limit on a dense grid"
                     + (f" of {int(ver['dense_points'])} points" if ver.get("dense_points")
                        else "") + "; negative means every limit keeps a margin.</p>")
    meta = [("objective", data.get("objective")), ("solver", data.get("solver")),
            ("splines per joint", data.get("n_splines")), ("points N", data.get("n_points")),
            ("init", st.get("init")), ("seed", st.get("seed")),
            ("wall time", _fmt(data.get("wall_time_s"), "s", 3))]
    meta_txt = " · ".join(f"{k}: {html.escape(str(v))}" for k, v in meta if v is not None)
    return f'<div class="cards">{body}</div>{"".join(extra)}<p class="note">{meta_txt}</p>'


def _compare_html(data: dict, bb: dict | None, t_opt: float | None) -> str:
    if t_opt is None:
        return ""
    dur = data.get("duration")
    rows = [["smooth (this result)", _fmt(dur, "s", 6), "1" if dur else "–"],
            ["time-optimal Bang-bang", _fmt(t_opt, "s", 6),
             _fmt(t_opt / float(dur), "", 4) if dur else "–"]]
    parts = [_table(["trajectory", "duration T", "relative to smooth"], rows)]
    if dur:
        ratio = float(dur) / t_opt
        parts.append(f"<p>The smooth trajectory takes <b>{ratio:.4g}×</b> the time-optimal "
                     f"duration ({100 * (ratio - 1):+.3g} %).</p>")
        longest = max(float(dur), t_opt)
        w_s, w_b = 100.0 * float(dur) / longest, 100.0 * t_opt / longest
        parts.append(
            '<svg class="durbars" viewBox="0 0 420 64" width="420" height="64" role="img" '
            'aria-label="durations">'
            f'<rect x="150" y="6" width="{2.6 * w_s:.1f}" height="20" fill="#1f77b4"/>'
            f'<rect x="150" y="36" width="{2.6 * w_b:.1f}" height="20" fill="#9467bd"/>'
            '<text x="0" y="21" font-size="12">smooth</text>'
            '<text x="0" y="51" font-size="12">Bang-bang</text></svg>')
    if bb is None:
        parts.append('<p class="note">Only the time-optimal duration is known (no Bang-bang '
                     'trajectory given: <code>strongarm report --bangbang bb.json</code> adds '
                     'its plots).</p>')
    else:
        sw = bb.get("switch_times")
        if sw:
            parts.append(f'<p class="note">Bang-bang switch times (s): '
                         f'{html.escape(json.dumps(_nums(sw, 5)))}</p>')
        parts.append('<p class="note">Solid: smooth; dashed: Bang-bang; time normalised by '
                     'each trajectory\'s own duration.</p>'
                     '<div class="plot" id="cmp-q"><div class="ptitle">Positions q vs t/T'
                     '</div><div class="readout"></div><canvas></canvas>'
                     '<div class="legend"></div></div>'
                     '<div class="plot" id="cmp-tau"><div class="ptitle">Torques tau vs t/T'
                     '</div><div class="readout"></div><canvas></canvas>'
                     '<div class="legend"></div></div>')
    return '<section id="compare"><h2>Time-optimal comparison</h2>' + "".join(parts) + \
        "</section>"


def _payload_html(payload: dict | None) -> str:
    """The payload answer and, when present, the payload-time trade-off as a table and an
    inline SVG chart (payload against the bound on T, static capacity dashed)."""
    if payload is None:
        return ""
    cap = payload.get("static_capacity_kg")
    m = payload.get("max_payload_kg")
    ratio = payload.get("ratio")
    parts = [_table(["quantity", "value"], [
        ["heaviest certified payload", _fmt(m, "kg", 5)],
        ["static capacity (held at rest along the straight path)", _fmt(cap, "kg", 5)],
        ["ratio", "null (static capacity 0)" if ratio is None else _fmt(ratio, "", 4)],
        ["method", html.escape(str(payload.get("method", "")))]])]
    curve = payload.get("curve") or []
    pts = [(float(r["max_duration_s"]), float(r["max_payload_kg"])) for r in curve
           if isinstance(r, dict) and isinstance(r.get("max_duration_s"), int | float)
           and isinstance(r.get("max_payload_kg"), int | float)]
    if curve:
        parts.append(_table(["bound on T (s)", "max payload (kg)", "T (s)", "verified"], [
            [_fmt(r.get("max_duration_s"), "", 5), _fmt(r.get("max_payload_kg"), "", 5),
             _fmt(r.get("duration_s"), "", 5), html.escape(str(r.get("verified")))]
            for r in curve if isinstance(r, dict)]))
    if pts:
        top = max([p[1] for p in pts] + ([cap] if isinstance(cap, int | float)
                                         and math.isfinite(cap) else [])) or 1.0
        right = max(p[0] for p in pts) or 1.0
        X = lambda d: 50 + 360 * d / right  # noqa: E731 - tiny local mapping
        Y = lambda v: 190 - 170 * v / top  # noqa: E731
        line = " ".join(f"{X(d):.1f},{Y(v):.1f}" for d, v in pts)
        svg = [f'<svg class="curve" viewBox="0 0 420 220" width="420" height="220" role="img" '
               f'aria-label="payload against the bound on T">'
               f'<line x1="50" y1="190" x2="410" y2="190" stroke="#999"/>'
               f'<line x1="50" y1="20" x2="50" y2="190" stroke="#999"/>'
               f'<polyline points="{line}" fill="none" stroke="#1f77b4" stroke-width="2"/>']
        svg += [f'<circle cx="{X(d):.1f}" cy="{Y(v):.1f}" r="3" fill="#1f77b4"/>'
                for d, v in pts]
        if isinstance(cap, int | float) and math.isfinite(cap) and cap > 0:
            svg.append(f'<line x1="50" y1="{Y(cap):.1f}" x2="410" y2="{Y(cap):.1f}" '
                       f'stroke="#d62728" stroke-dasharray="5,4"/>')
        svg.append(f'<text x="52" y="14" font-size="11">{top:.3g} kg</text>'
                   f'<text x="360" y="208" font-size="11">{right:.3g} s</text></svg>')
        parts.append("".join(svg))
        parts.append('<p class="note">Heaviest certified payload against the upper bound on '
                     'the duration T; dashed: static capacity.</p>')
    return '<section id="payload"><h2>Payload</h2>' + "".join(parts) + "</section>"


_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")


def _svg_chart(x, ys, labels, ylabel: str, xlabel: str, hlines=()) -> str:
    """A small inline SVG line chart: one polyline per row of ``ys`` against ``x``."""
    x = np.asarray(x, dtype=float)
    ys = np.atleast_2d(np.asarray(ys, dtype=float))
    y0 = min(float(np.nanmin(ys)), *hlines) if hlines else float(np.nanmin(ys))
    y1 = max(float(np.nanmax(ys)), *hlines) if hlines else float(np.nanmax(ys))
    if not y1 > y0:
        y0, y1 = y0 - 1.0, y1 + 1.0
    x0, x1 = float(x.min()), float(x.max()) if x.max() > x.min() else float(x.min()) + 1.0
    X = lambda v: 60 + 380 * (v - x0) / (x1 - x0)  # noqa: E731 - tiny local mapping
    Y = lambda v: 170 - 150 * (v - y0) / (y1 - y0)  # noqa: E731
    idx = np.unique(np.linspace(0, x.size - 1, min(x.size, 400)).round().astype(int))
    out = [f'<svg class="curve" viewBox="0 0 560 200" width="560" height="200" role="img" '
           f'aria-label="{html.escape(ylabel)}">'
           '<line x1="60" y1="170" x2="440" y2="170" stroke="#999"/>'
           '<line x1="60" y1="20" x2="60" y2="170" stroke="#999"/>']
    for h in hlines:
        out.append(f'<line x1="60" y1="{Y(h):.1f}" x2="440" y2="{Y(h):.1f}" stroke="#000" '
                   f'stroke-dasharray="5,4"/>')
    for k, (y, label) in enumerate(zip(ys, labels, strict=True)):
        pts = " ".join(f"{X(a):.1f},{Y(b):.1f}" for a, b in zip(x[idx], y[idx], strict=True))
        colour = _COLOURS[k % len(_COLOURS)]
        out.append(f'<polyline points="{pts}" fill="none" stroke="{colour}" '
                   f'stroke-width="1.5"/>'
                   f'<text x="450" y="{30 + 14 * k}" font-size="11" fill="{colour}">'
                   f'{html.escape(str(label))}</text>')
    out.append(f'<text x="2" y="16" font-size="11">{html.escape(ylabel)}: {y0:.3g} .. '
               f'{y1:.3g}</text><text x="380" y="190" font-size="11">'
               f'{html.escape(xlabel)} {x1:.3g}</text></svg>')
    return "".join(out)


def _interval_html(data: dict) -> str:
    """A plan certified for a payload interval: both ends' checks and the margins beyond."""
    pi = data.get("payload_interval")
    if not isinstance(pi, dict) or not pi.get("interval_kg"):
        return ""
    lo, hi = pi["interval_kg"]
    rows = []
    for label in ("lower", "upper"):
        e = (pi.get("ends") or {}).get(label) or {}
        ver = e.get("verification") or {}
        rows.append([label, _fmt(e.get("mass_kg"), "kg", 5),
                     "passed" if e.get("passed") else "failed",
                     "–" if ver.get("max_violation") is None
                     else f"{100 * float(ver['max_violation']):.3g} %",
                     _fmt(ver.get("final_state_error"), "", 3),
                     _fmt(e.get("rnea_error_nm"), "N·m", 3)])
    parts = [f"<p>Certified for every payload mass from <b>{_fmt(lo, 'kg', 5)}</b> to "
             f"<b>{_fmt(hi, 'kg', 5)}</b>: the torques are affine in the mass, so the limits "
             f"hold between the ends when they hold at both; the trajectory's torques above "
             f"are the midpoint's.</p>",
             _table(["end", "mass", "verification", "max limit violation",
                     "final state error (rad, rad/s)", "inverse dynamics vs RNEA"], rows)]
    holds = pi.get("holds_kg") or [None, None]
    parts.append(f'<p class="note">On the dense grid the torque limits hold for '
                 f'{_fmt(holds[0], "kg", 5)} .. {_fmt(holds[1], "kg", 5)}.</p>')
    at = [p for p in pi.get("at") or [] if isinstance(p, dict)]
    if at:
        parts.append(_table(["mass", "torque margin (fraction of the limit)"],
                            [[_fmt(p.get("mass_kg"), "kg", 5),
                              _fmt(p.get("torque_margin"), "", 4)] for p in at]))
        parts.append(_svg_chart([p["mass_kg"] for p in at],
                                [[p["torque_margin"] for p in at]], ["margin"],
                                "torque margin", "kg", hlines=(0.0,)))
    return '<section id="payload-interval"><h2>Payload interval</h2>' + "".join(parts) + \
        "</section>"


def _robustness_html(data: dict, payload: dict | None) -> str:
    """The tracking check that solve and payload run after a plan (``robustness``): one
    row per simulated payload mass, and the suggestion of a payload interval."""
    src = data if data.get("robustness") else payload or {}
    rob = [r for r in src.get("robustness") or [] if isinstance(r, dict)]
    if not rob:
        return ""
    rows = [[_fmt(r.get("mass_kg"), "kg", 5)
             + (f" ({html.escape(str(r['end']))} end)" if r.get("end") else ""),
             f"{100 * float(r.get('mass_error', 0.0)):+.3g} %",
             _fmt(r.get("max_tracking_error_rad"), "rad", 3)
             + f" ({html.escape(str(r.get('max_tracking_error_joint', '')))})",
             _fmt(100 * float(r.get("saturated_fraction", 0.0)), "%", 3)] for r in rob]
    hint = src.get("robustness_hint")
    return ('<section id="robustness"><h2>Robustness to the payload mass</h2>'
            f'<p class="note">The plan under its default controller (the torques planned for '
            f'{_fmt(rob[0].get("feed_forward_mass_kg"), "kg", 5)}'
            + (" (the interval's midpoint)" if rob[0].get("end") else "")
            + ' plus PD feedback at '
            f'{_fmt(rob[0].get("bandwidth_hz"), "Hz", 3)}, saturated at the torque limits; '
            '<code>strongarm track</code>) carrying another payload mass.</p>'
            + _table(["payload simulated", "vs feed-forward", "max tracking error",
                      "saturated samples"], rows)
            + (f'<p><b>Suggestion:</b> {html.escape(str(hint))}</p>' if hint else "")
            + "</section>")


def _tracking_html(tracking: dict | None) -> str:
    """The tracking check (``strongarm track --out``): its figures and error plots."""
    if tracking is None:
        return ""
    try:
        t = np.asarray(tracking["t"], dtype=float)
        err = np.asarray(tracking["error"], dtype=float)
        use = np.asarray(tracking["torque_use"], dtype=float)
    except (KeyError, TypeError, ValueError):
        raise ValueError("tracking: not a tracking result (strongarm track --out): needs "
                         "t, error and torque_use") from None
    if err.ndim != 2 or err.shape != use.shape or err.shape[0] != t.size:
        raise ValueError("tracking: error and torque_use must have one row per time")
    names = tracking.get("joint_names") or [f"joint {j + 1}" for j in range(err.shape[1])]
    me = float(tracking.get("mass_error", 0.0))
    rows = [["payload simulated / planned",
             f"{_fmt(tracking.get('mass_true_kg'), 'kg', 5)} / "
             f"{_fmt(tracking.get('mass_planned_kg'), 'kg', 5)} ({100 * me:+.3g} %)"],
            ["max tracking error", f"{_fmt(tracking.get('max_tracking_error'), 'rad', 4)} "
             f"({html.escape(str(tracking.get('max_tracking_error_joint', '')))})"],
            ["peak torque use", f"{_fmt(tracking.get('peak_torque_use'), '', 4)} of the limit"],
            ["saturated samples", _fmt(100 * float(tracking.get("saturated_fraction", 0.0)),
                                       "%", 3)],
            ["gains", html.escape(str(tracking.get("gains", "")))]]
    return ('<section id="tracking"><h2>Tracking check</h2>'
            '<p class="note">Feed-forward (the planned torques) plus PD feedback, saturated at '
            'the torque limits, on the arm with the simulated payload (Pinocchio ABA).</p>'
            + _table(["quantity", "value"], rows)
            + _svg_chart(t, err.T, names, "tracking error q - q_d (rad)", "t (s)")
            + _svg_chart(t, use.T, names, "torque use (fraction of limit)", "t (s)",
                         hlines=(1.0,))
            + "</section>")


# ------------------------------------------------------------------ entry point
def build_report(data: dict, bangbang: dict | None = None, projection: str = "xz",
                 payload: dict | None = None, tracking: dict | None = None,
                 clearance: dict | None = None, view3d: bool | None = None) -> str:
    """The report as one HTML string (see :func:`write_report`)."""
    t, q = check_samples(data)
    dof = q.shape[1]
    robot = data.get("robot") or {}
    names = [str(n) for n in (robot.get("joint_names") or [])][:dof]
    names += [f"joint {j + 1}" for j in range(len(names), dof)]
    bb = None if bangbang is None else _check_bangbang(bangbang, dof)
    t_opt = bb["duration"] if bb is not None else data.get("time_optimal_duration")
    t_opt = float(t_opt) if t_opt and math.isfinite(float(t_opt)) and t_opt > 0 else None

    idx = _thin(t.size)
    anim, anim_reason = _animation_data(data, idx, projection, bb)
    lo, hi = torque_bounds(data, dof)
    tau = np.asarray(data.get("tau") or [], dtype=float)
    page: dict = {
        "t": _nums(t[idx]), "names": names, "duration": _num(data.get("duration") or t[-1]),
        "plots": _plot_data(data, idx, dof),
        "tau": _nums(tau[idx]) if tau.shape == q.shape else None,
        "tau_lower": [_num(v) for v in lo], "tau_upper": [_num(v) for v in hi],
        "knot_times": _nums((data.get("knot_times") or [[]])[0] or []),
        "anim": anim, "robot": str(robot.get("name", "arm")),
        "task": str((data.get("task") or {}).get("name", "")),
    }
    if bb is not None:
        bidx = _thin(bb["t"].size)
        page["bb"] = {"t": _nums(bb["t"][bidx]), "q": _nums(bb["q"][bidx].T),
                      "tau": _nums(bb["tau"][bidx].T), "duration": bb["duration"]}
    blob = json.dumps(page, separators=(",", ":"), allow_nan=False)
    # safe inside <script>: no "</script>" or "<!--" can appear (valid JSON escapes)
    blob = blob.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")

    task_name = str((data.get("task") or {}).get("name", ""))
    title = f"strongarm report: {page['robot']} {task_name}".strip()
    if anim is None:
        anim_html = (f'<p class="note" id="anim-missing">The arm cannot be drawn: '
                     f'{html.escape(anim_reason)}</p>')
    else:
        view = ("in its plane" if anim["planar"]
                else f"projected on the {anim['axes'][0]}-{anim['axes'][1]} plane")
        ghost = (" The dashed grey arm follows the time-optimal Bang-bang trajectory on the "
                 "same clock." if "bb_points" in anim else "")
        anim_html = (
            f'<p class="note">The arm drawn {view}; the orange line is the path of the tip, '
            f'the bars are each joint\'s torque as a percentage of its limit (green: far, '
            f'red: at the limit).{ghost}</p>'
            '<div class="controls"><button id="anim-play" type="button">Pause</button> '
            '<label>speed <select id="anim-speed"></select></label> '
            '<input id="anim-scrub" type="range" min="0" max="1000" value="0" '
            'aria-label="time"> <span id="anim-time"></span></div>'
            '<canvas id="anim" width="900" height="420"></canvas>')
    view3d_html = ""
    if robot.get("urdf") if view3d is None else view3d:  # URDF arms' meshes, in 3-D
        from .view3d import report_section

        view3d_html = report_section(data, clearance)
    plots_html = "".join(
        f'<div class="plot" id="plot-{p["key"]}"><div class="ptitle">'
        f'{html.escape(p["title"])} ({html.escape(p["unit"])})</div>'
        f'<div class="readout"></div><canvas></canvas><div class="legend"></div></div>'
        for p in page["plots"])
    body = (
        f"<h1>{html.escape(title)}</h1>"
        f"<section id=\"summary\"><h2>Summary</h2>{_summary_html(data, t_opt)}</section>"
        f"{_robustness_html(data, payload)}"
        f"<section id=\"animation\"><h2>Animation</h2>{anim_html}</section>{view3d_html}"
        "<section id=\"plots\"><h2>Trajectory</h2><p class=\"note\">Hover a plot for the "
        "values at that time, click to move the animation there. Dashed lines: limits; "
        f"thin grey lines: spline knot times.</p>{plots_html}</section>"
        f"{_payload_html(payload)}{_interval_html(data)}{_tracking_html(tracking)}"
        f"{_compare_html(data, bb, t_opt)}"
        f"<section id=\"task\"><h2>Task</h2>{_task_html(data, names)}</section>"
        f"<section id=\"limits\"><h2>Limits</h2>{_limits_html(data, names)}</section>")
    return (_asset("report.html").replace("%TITLE%", html.escape(title))
            .replace("%CSS%", _asset("report.css")).replace("%BODY%", body)
            .replace("%DATA%", blob).replace("%JS%", _asset("report.js")))


@functools.cache
def _asset(name: str) -> str:
    """A page template, style sheet or script shipped as package data (``assets/``)."""
    return (resources.files("strongarm.display") / "assets" / name).read_text(encoding="utf-8")


def write_report(data: dict, out: str, bangbang: dict | None = None,
                 projection: str = "xz", tracking: dict | None = None,
                 clearance: dict | None = None, view3d: bool | None = None) -> str:
    """Write a self-contained, offline HTML report of a trajectory result.

    Parameters
    ----------
    data : TrajectoryResult, PayloadResult or dict
        A trajectory result, or its JSON form (:meth:`TrajectoryResult.to_dict`); a
        payload result (``strongarm payload --out``) adds its answer and trade-off curve.
    out : str
        Output ``.html`` file, written atomically (temp file + rename).
    bangbang : dict, optional
        A Bang-bang (time-optimal) result with ``t``, ``q``, ``tau`` and ``duration``;
        adds the comparison plots and a ghost arm to the animation. Without it, the
        comparison uses ``data["time_optimal_duration"]`` when present.
    projection : {"xz", "xy", "yz"}
        Drawing plane of URDF arms in the animation (planar arms use their own plane).
    tracking : TrackingResult or dict, optional
        A tracking check of this plan (:func:`strongarm.track`, ``strongarm track
        --out``): adds its figures and the error and torque-use plots.
    clearance : dict, optional
        Sampled exact distances along the plan for the 3-D view's clearance plot (see
        :func:`strongarm.display.view3d.view_data`; ``strongarm report`` computes them).
    view3d : bool, optional
        Add the 3-D view (:mod:`strongarm.display.view3d`); default: for URDF arms.

    Returns
    -------
    str
        ``out``.

    Raises
    ------
    ValueError
        If the result has no trajectory samples, ``bangbang`` is malformed, or the
        output directory does not exist.
    """
    if hasattr(data, "to_dict"):
        data = data.to_dict()
    payload = None
    if isinstance(data, dict) and data.get("format") == "strongarm.questions.payload/1":
        payload, data = data, data.get("trajectory")
        if not isinstance(data, dict):
            raise ValueError("the payload result has no trajectory (no payload was found)")
    if hasattr(data, "to_dict") or payload is not None:
        from ..files.results import as_document

        data = as_document(data)
    if hasattr(bangbang, "to_dict"):
        bangbang = bangbang.to_dict()
    if hasattr(tracking, "to_dict"):
        tracking = tracking.to_dict()
    text = build_report(data, bangbang, projection, payload, tracking, clearance, view3d)
    write_text(out, text)
    return out
