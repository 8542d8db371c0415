"""A self-contained HTML report of one trajectory result.

:func:`write_report` writes a single ``.html`` file that needs nothing else: the CSS,
the data (as inline JSON) and a small vanilla-JavaScript canvas plotter and arm
animation are all inline, and a Content-Security-Policy ``<meta>`` (``default-src
'none'``) forbids the page from loading anything, so it opens offline and makes no
network request. It shows the task, the limits, summary figures, interactive plots of
q, qd, qdd and tau with their limits (hover for a read-out, click to move the
animation there), an animation of the arm (play/pause, speed, scrubber), and, when
available, the comparison with the time-optimal (Bang-bang) trajectory.

This module does not import matplotlib; the arm's drawing coordinates come from
:func:`strongarm.animation.arm_geometry` (plain NumPy).
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Sequence

import numpy as np

from .animation import arm_geometry, check_samples, torque_bounds
from .jsonio import write_text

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
                       ("max_jerk", "|qddd| max (rad/s³)"), ("stall_torque", "stall (N·m)"),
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
        ("final state error", _fmt(data.get("final_state_error"), "(rad, rad/s)", 3), ""),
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


# ------------------------------------------------------------------ entry point
def build_report(data: dict, bangbang: dict | None = None, projection: str = "xz") -> str:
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
    plots_html = "".join(
        f'<div class="plot" id="plot-{p["key"]}"><div class="ptitle">'
        f'{html.escape(p["title"])} ({html.escape(p["unit"])})</div>'
        f'<div class="readout"></div><canvas></canvas><div class="legend"></div></div>'
        for p in page["plots"])
    body = (
        f"<h1>{html.escape(title)}</h1>"
        f"<section id=\"summary\"><h2>Summary</h2>{_summary_html(data, t_opt)}</section>"
        f"<section id=\"animation\"><h2>Animation</h2>{anim_html}</section>"
        "<section id=\"plots\"><h2>Trajectory</h2><p class=\"note\">Hover a plot for the "
        "values at that time, click to move the animation there. Dashed lines: limits; "
        f"thin grey lines: spline knot times.</p>{plots_html}</section>"
        f"{_compare_html(data, bb, t_opt)}"
        f"<section id=\"task\"><h2>Task</h2>{_task_html(data, names)}</section>"
        f"<section id=\"limits\"><h2>Limits</h2>{_limits_html(data, names)}</section>")
    return (_TEMPLATE.replace("%TITLE%", html.escape(title)).replace("%CSS%", _CSS)
            .replace("%BODY%", body).replace("%DATA%", blob).replace("%JS%", _JS))


def write_report(data: dict, out: str, bangbang: dict | None = None,
                 projection: str = "xz") -> str:
    """Write a self-contained, offline HTML report of a trajectory result.

    Parameters
    ----------
    data : dict
        A trajectory result (JSON form, see :meth:`strongarm.solve.TrajectoryResult.to_dict`).
    out : str
        Output ``.html`` file, written atomically (temp file + rename).
    bangbang : dict, optional
        A Bang-bang (time-optimal) result with ``t``, ``q``, ``tau`` and ``duration``;
        adds the comparison plots and a ghost arm to the animation. Without it, the
        comparison uses ``data["time_optimal_duration"]`` when present.
    projection : {"xz", "xy", "yz"}
        Drawing plane of URDF arms in the animation (planar arms use their own plane).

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
    text = build_report(data, bangbang, projection)
    write_text(out, text)
    return out


# ------------------------------------------------------------------ page template
_TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="default-src 'none'; \
script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:">
<meta name="viewport" content="width=device-width, initial-scale=1">
<link rel="icon" href="data:,">
<title>%TITLE%</title>
<style>%CSS%</style>
</head>
<body>
<noscript><p>The plots and the animation need JavaScript; the tables below do not.</p>
</noscript>
%BODY%
<script type="application/json" id="sa-data">%DATA%</script>
<script>%JS%</script>
</body>
</html>
"""

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0 auto;
max-width:960px;padding:12px 20px 40px;color:#222;background:#fff}
h1{font-size:1.5em;margin:.4em 0}h2{font-size:1.15em;border-bottom:1px solid #ddd;
padding-bottom:3px;margin-top:1.6em}
.cards{display:flex;flex-wrap:wrap;gap:8px}.card{border:1px solid #ddd;border-radius:6px;
padding:6px 10px;min-width:130px;background:#fafafa}.card .k{font-size:.78em;color:#666}
.card .v{font-size:1.02em;font-weight:600}.card.ok{border-color:#2ca02c;background:#eefaee}
.card.bad{border-color:#d62728;background:#fdeeee}
.note{color:#555;font-size:.88em}.msg{font-family:monospace;font-size:.85em}
table{border-collapse:collapse;font-size:.9em;margin:6px 0}th,td{border:1px solid #ddd;
padding:3px 8px;text-align:right}th:first-child,td:first-child{text-align:left}
th{background:#f3f3f3}
.plot{margin:10px 0 18px}.plot canvas{width:100%;height:230px;display:block;cursor:crosshair;
border:1px solid #eee}.ptitle{font-weight:600;font-size:.95em}
.readout{font-family:monospace;font-size:.8em;color:#333;min-height:1.3em;white-space:pre}
.legend{font-size:.8em}.legend span{margin-right:14px;white-space:nowrap}
.legend i{display:inline-block;width:18px;height:3px;vertical-align:middle;margin-right:4px}
.legend i.dash{background:repeating-linear-gradient(90deg,currentColor 0 5px,transparent 5px 8px)
!important}
#anim{width:100%;max-width:900px;height:auto;border:1px solid #eee;display:block}
.controls{margin:6px 0}.controls input[type=range]{width:260px;vertical-align:middle}
.durbars{display:block;margin:6px 0}
"""

_JS = r"""
"use strict";
(function () {
const D = JSON.parse(document.getElementById("sa-data").textContent);
const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
                "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"];
const col = (j) => COLORS[j % COLORS.length];
const isNum = (v) => typeof v === "number" && isFinite(v);

function fmt(v, p) {
  if (!isNum(v)) return "–";
  p = p || 4;
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(p - 1);
  return String(+v.toPrecision(p));
}
function niceTicks(lo, hi, n) {
  const span = hi - lo;
  if (!(span > 0)) return [lo];
  const raw = span / n, mag = Math.pow(10, Math.floor(Math.log10(raw))), r = raw / mag;
  const step = (r < 1.5 ? 1 : r < 3 ? 2 : r < 7 ? 5 : 10) * mag;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step)
    out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}
function nearest(xs, x) {
  let lo = 0, hi = xs.length - 1;
  if (x <= xs[0]) return 0;
  if (x >= xs[hi]) return hi;
  while (hi - lo > 1) { const m = (lo + hi) >> 1; if (xs[m] <= x) lo = m; else hi = m; }
  return (x - xs[lo] <= xs[hi] - x) ? lo : hi;
}
function bracket(xs, x) {  // index i and weight w with x = (1-w) xs[i] + w xs[i+1]
  const n = xs.length;
  if (x <= xs[0]) return [0, 0];
  if (x >= xs[n - 1]) return [n - 2 < 0 ? 0 : n - 2, n - 2 < 0 ? 0 : 1];
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) { const m = (lo + hi) >> 1; if (xs[m] <= x) lo = m; else hi = m; }
  const d = xs[lo + 1] - xs[lo];
  return [lo, d > 0 ? (x - xs[lo]) / d : 0];
}

// ------------------------------------------------------------ line plots
const GROUPS = {};
class Plot {
  // opt: {series: [{x, y, color, dash, label}], hlines: [{y, color, label}],
  //       vlines: [x], xlabel, unit, group, onclick}
  constructor(el, opt) {
    this.el = el; this.opt = opt;
    this.canvas = el.querySelector("canvas");
    this.readout = el.querySelector(".readout");
    this.base = document.createElement("canvas");
    this.cursor = null;
    (GROUPS[opt.group] = GROUPS[opt.group] || []).push(this);
    this.canvas.addEventListener("mousemove", (e) => {
      const r = this.canvas.getBoundingClientRect();
      const x = this.xinv(e.clientX - r.left);
      for (const p of GROUPS[opt.group]) p.setCursor(x);
    });
    this.canvas.addEventListener("mouseleave", () => {
      for (const p of GROUPS[opt.group]) p.setCursor(null);
    });
    this.canvas.addEventListener("click", (e) => {
      const r = this.canvas.getBoundingClientRect();
      if (opt.onclick) opt.onclick(this.xinv(e.clientX - r.left));
    });
    const leg = el.querySelector(".legend");
    if (leg) {
      leg.innerHTML = "";
      for (const s of opt.series) {
        const sp = document.createElement("span");
        const sw = document.createElement("i");
        sw.style.background = s.color; sw.style.color = s.color;
        if (s.dash) sw.className = "dash";
        sp.appendChild(sw); sp.appendChild(document.createTextNode(s.label));
        leg.appendChild(sp);
      }
      if (opt.hlines.length) {
        const sp = document.createElement("span");
        sp.textContent = "- - limits";
        leg.appendChild(sp);
      }
    }
    this.layout();
  }
  layout() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(200, this.canvas.clientWidth);
    const h = Math.max(120, this.canvas.clientHeight);
    this.w = w; this.h = h; this.dpr = dpr;
    for (const c of [this.canvas, this.base]) {
      c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
    }
    this.m = {l: 62, r: 14, t: 8, b: 30};
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (const s of this.opt.series) {
      for (const v of s.x) { if (v < x0) x0 = v; if (v > x1) x1 = v; }
      for (const v of s.y) { if (isNum(v)) { if (v < y0) y0 = v; if (v > y1) y1 = v; } }
    }
    // show the limits if they are within reach of the data (always for torque)
    const span0 = Math.max(y1 - y0, 1e-9);
    for (const hl of this.opt.hlines) {
      if (this.opt.alwaysLimits || (hl.y > y0 - span0 && hl.y < y1 + span0)) {
        y0 = Math.min(y0, hl.y); y1 = Math.max(y1, hl.y);
      }
    }
    if (!(y1 > y0)) { y0 -= 1; y1 += 1; }
    const pad = 0.06 * (y1 - y0);
    this.x0 = x0; this.x1 = x1 > x0 ? x1 : x0 + 1; this.y0 = y0 - pad; this.y1 = y1 + pad;
    this.drawBase();
    this.drawOverlay();
  }
  xs(v) {
    return this.m.l + (v - this.x0) / (this.x1 - this.x0) * (this.w - this.m.l - this.m.r);
  }
  ys(v) {
    const hh = this.h - this.m.t - this.m.b;
    return this.h - this.m.b - (v - this.y0) / (this.y1 - this.y0) * hh;
  }
  xinv(px) {
    return this.x0 + (px - this.m.l) / (this.w - this.m.l - this.m.r) * (this.x1 - this.x0);
  }
  drawBase() {
    const c = this.base.getContext("2d");
    c.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    c.fillStyle = "#fff"; c.fillRect(0, 0, this.w, this.h);
    const L = this.m.l, R = this.w - this.m.r, T = this.m.t, B = this.h - this.m.b;
    c.font = "11px sans-serif"; c.fillStyle = "#444"; c.strokeStyle = "#e6e6e6"; c.lineWidth = 1;
    c.textAlign = "right"; c.textBaseline = "middle";
    for (const v of niceTicks(this.y0, this.y1, 5)) {
      const y = this.ys(v); c.beginPath(); c.moveTo(L, y); c.lineTo(R, y); c.stroke();
      c.fillText(fmt(v, 3), L - 5, y);
    }
    c.textAlign = "center"; c.textBaseline = "top";
    for (const v of niceTicks(this.x0, this.x1, 8)) {
      const x = this.xs(v); c.beginPath(); c.moveTo(x, T); c.lineTo(x, B); c.stroke();
      c.fillText(fmt(v, 3), x, B + 4);
    }
    c.fillText(this.opt.xlabel, (L + R) / 2, B + 16);
    c.save(); c.translate(12, (T + B) / 2); c.rotate(-Math.PI / 2); c.textBaseline = "middle";
    c.fillText(this.opt.unit, 0, 0); c.restore();
    c.strokeStyle = "#ccc";
    for (const v of this.opt.vlines) {
      const x = this.xs(v); c.beginPath(); c.moveTo(x, T); c.lineTo(x, B); c.stroke();
    }
    c.save(); c.beginPath(); c.rect(L, T, R - L, B - T); c.clip();
    c.lineWidth = 1.2; c.setLineDash([6, 4]);
    for (const hl of this.opt.hlines) {
      c.strokeStyle = hl.color; const y = this.ys(hl.y);
      c.beginPath(); c.moveTo(L, y); c.lineTo(R, y); c.stroke();
    }
    c.lineWidth = 1.8;
    for (const s of this.opt.series) {
      c.strokeStyle = s.color; c.setLineDash(s.dash ? [7, 4] : []);
      c.beginPath();
      let pen = false;
      for (let i = 0; i < s.x.length; i++) {
        if (!isNum(s.y[i])) { pen = false; continue; }
        const x = this.xs(s.x[i]), y = this.ys(s.y[i]);
        if (pen) c.lineTo(x, y); else { c.moveTo(x, y); pen = true; }
      }
      c.stroke();
    }
    c.restore();
    c.setLineDash([]); c.strokeStyle = "#888"; c.lineWidth = 1; c.strokeRect(L, T, R - L, B - T);
  }
  setCursor(x) { this.cursor = x; this.drawOverlay(); }
  drawOverlay() {
    const c = this.canvas.getContext("2d");
    c.setTransform(1, 0, 0, 1, 0, 0);
    c.drawImage(this.base, 0, 0);
    c.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    const x = this.cursor;
    if (x === null || x < this.x0 || x > this.x1) {
      this.readout.textContent = "hover for values";
      return;
    }
    const px = this.xs(x);
    c.strokeStyle = "#333"; c.lineWidth = 1; c.setLineDash([]);
    c.beginPath(); c.moveTo(px, this.m.t); c.lineTo(px, this.h - this.m.b); c.stroke();
    const xu = this.opt.xunit ? " " + this.opt.xunit : "";
    const parts = [this.opt.xname + " = " + fmt(x, 4) + xu];
    for (const s of this.opt.series) {
      const i = nearest(s.x, x), v = s.y[i];
      if (!isNum(v)) continue;
      c.fillStyle = s.color; c.beginPath();
      c.arc(this.xs(s.x[i]), this.ys(v), 3.5, 0, 2 * Math.PI); c.fill();
      parts.push(s.label + " " + fmt(v, 4) + " " + this.opt.unit);
    }
    this.readout.textContent = parts.join("   ");
  }
}

// ------------------------------------------------------------ arm animation
const anim = {frames: 0, t: 0, playing: false};
window.strongarmAnimation = anim;
function setupAnimation() {
  const A = D.anim, canvas = document.getElementById("anim");
  if (!A || !canvas) return null;
  const ctx = canvas.getContext("2d");
  const T = D.t[D.t.length - 1], n = D.names.length;
  const btn = document.getElementById("anim-play"), sel = document.getElementById("anim-speed");
  const scrub = document.getElementById("anim-scrub"), label = document.getElementById("anim-time");
  const speeds = [0.05, 0.1, 0.25, 0.5, 1];
  let speed = 0.05;
  for (const s of speeds) if (T / s >= 2) speed = s;  // at least 2 s of playback
  for (const s of speeds) {
    const o = document.createElement("option"); o.value = String(s); o.textContent = s + "×";
    if (s === speed) o.selected = true; sel.appendChild(o);
  }
  sel.addEventListener("change", () => { speed = parseFloat(sel.value); });
  let hold = 0, last = null;
  const W = canvas.width, H = canvas.height, barW = Math.max(150, 70 * n);
  const [bx0, bx1, by0, by1] = A.bounds;
  const aw = W - barW - 30, ah = H - 64;
  const sc = Math.min(aw / (bx1 - bx0), ah / (by1 - by0));
  const ox = 15 + (aw - sc * (bx1 - bx0)) / 2, oy = 35 + (ah - sc * (by1 - by0)) / 2;
  const X = (p) => ox + (p[0] - bx0) * sc, Y = (p) => oy + (by1 - p[1]) * sc;
  const lerp = (arr, i, w) => {
    const a = arr[i], b = arr[Math.min(i + 1, arr.length - 1)];
    if (typeof a === "number") return a + (b - a) * w;
    return a.map((v, k) => lerp([v, b[k]], 0, w));
  };
  const scale = D.names.map((_, j) => {
    const lo = D.tau_lower[j], hi = D.tau_upper[j];
    let s = Math.max(isNum(lo) ? Math.abs(lo) : 0, isNum(hi) ? Math.abs(hi) : 0);
    if (!(s > 0) && D.tau) for (const r of D.tau) s = Math.max(s, Math.abs(r[j]));
    return s > 0 ? s : 1;
  });
  const closeness = (tau, j) => {
    const lim = tau >= 0 ? D.tau_upper[j] : D.tau_lower[j];
    return isNum(lim) && lim !== 0 ? Math.abs(tau / lim) : 0;
  };
  const barColour = (f) => {
    f = Math.max(0, Math.min(1, f));
    const g = [51, 166, 77], a = [242, 179, 26], r = [217, 26, 26];
    const m = f < 0.7 ? g.map((v, k) => v + (a[k] - v) * f / 0.7)
                      : a.map((v, k) => v + (r[k] - v) * (f - 0.7) / 0.3);
    return "rgb(" + m.map(Math.round).join(",") + ")";
  };
  function stick(pts, colour, width, dash) {
    ctx.strokeStyle = colour; ctx.lineWidth = width; ctx.setLineDash(dash || []);
    ctx.lineCap = "round"; ctx.lineJoin = "round";
    ctx.beginPath(); ctx.moveTo(X(pts[0]), Y(pts[0]));
    for (const p of pts.slice(1)) ctx.lineTo(X(p), Y(p));
    ctx.stroke(); ctx.setLineDash([]);
  }
  function fitText(text, x, y, width, size) {  // shrink, then truncate, to fit width
    let s = size;
    ctx.font = s + "px sans-serif";
    while (s > 8 && ctx.measureText(text).width > width) { s -= 1; ctx.font = s + "px sans-serif"; }
    let t = text;
    while (t.length > 2 && ctx.measureText(t).width > width) t = t.slice(0, -2) + "…";
    ctx.fillText(t, x, y);
  }
  function legend(x, y) {
    const items = [["#c8c8c8", [], "start"], ["#c8c8c8", [6, 5], "end"],
                   ["#ff7f0e", [], "tip path"], ["#1f77b4", [], "arm"]];
    if (A.bb_points) items.push(["rgba(120,120,120,0.7)", [8, 5], "Bang-bang"]);
    ctx.font = "11px sans-serif"; ctx.textBaseline = "middle";
    for (const [c, dash, text] of items) {
      ctx.strokeStyle = c; ctx.lineWidth = 3; ctx.setLineDash(dash);
      ctx.beginPath(); ctx.moveTo(x, y); ctx.lineTo(x + 18, y); ctx.stroke(); ctx.setLineDash([]);
      ctx.fillStyle = "#555"; ctx.fillText(text, x + 22, y); x += 30 + ctx.measureText(text).width;
    }
    ctx.fillStyle = "#d62728"; ctx.beginPath(); ctx.arc(x + 5, y, 4.5, 0, 2 * Math.PI); ctx.fill();
    ctx.fillStyle = "#555"; ctx.fillText("tip", x + 13, y); x += 40;
    if (A.payload) {
      ctx.fillStyle = "#9467bd"; ctx.beginPath(); ctx.arc(x + 6, y, 6, 0, 2 * Math.PI); ctx.fill();
      ctx.fillStyle = "#555"; ctx.fillText("payload", x + 16, y);
    }
    ctx.textBaseline = "alphabetic";
  }
  function draw(t) {
    const [i, w] = bracket(D.t, t);
    const pts = lerp(A.points, i, w);
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
    ctx.font = "15px sans-serif"; ctx.fillStyle = "#222"; ctx.textAlign = "left";
    ctx.textBaseline = "alphabetic";
    ctx.fillText(D.robot + " " + D.task + "   t = " + t.toFixed(3) + " s of " +
                 T.toFixed(3) + " s", 15, 22);
    // grid, start and end poses
    ctx.strokeStyle = "#eee"; ctx.lineWidth = 1;
    ctx.font = "10px sans-serif"; ctx.fillStyle = "#999";
    for (const v of niceTicks(bx0, bx1, 6)) {
      ctx.beginPath(); ctx.moveTo(X([v, 0]), Y([0, by0])); ctx.lineTo(X([v, 0]), Y([0, by1]));
      ctx.stroke();
      ctx.fillText(fmt(v, 2), X([v, 0]) + 2, Y([0, by0]) - 3);
    }
    for (const v of niceTicks(by0, by1, 6)) {
      ctx.beginPath(); ctx.moveTo(X([bx0, 0]), Y([0, v])); ctx.lineTo(X([bx1, 0]), Y([0, v]));
      ctx.stroke();
      ctx.fillText(fmt(v, 2), X([bx0, 0]) + 2, Y([0, v]) - 3);
    }
    ctx.font = "11px sans-serif"; ctx.fillStyle = "#777";
    ctx.fillText(A.axes[0] + " →  " + A.axes[1] + " ↑  (m)", 15, H - 8);
    legend(15 + 90, H - 11);
    stick(A.points[0], "#c8c8c8", 3);
    stick(A.points[A.points.length - 1], "#c8c8c8", 2, [6, 5]);
    // time-optimal ghost
    if (A.bb_points) {
      const [bi, bw] = bracket(A.bb_t, Math.min(t, A.bb_t[A.bb_t.length - 1]));
      stick(lerp(A.bb_points, bi, bw), "rgba(120,120,120,0.7)", 4, [8, 5]);
    }
    // tip path so far
    const tip = pts.length - 1;
    ctx.strokeStyle = "#ff7f0e"; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(X(A.points[0][tip]), Y(A.points[0][tip]));
    for (let k = 1; k <= i; k++) ctx.lineTo(X(A.points[k][tip]), Y(A.points[k][tip]));
    ctx.lineTo(X(pts[tip]), Y(pts[tip])); ctx.stroke();
    // the arm
    stick(pts, "#1f77b4", 7);
    ctx.fillStyle = "#222"; ctx.fillRect(X(pts[0]) - 7, Y(pts[0]) - 7, 14, 14);
    for (let k = 1; k < tip; k++) {
      ctx.beginPath(); ctx.arc(X(pts[k]), Y(pts[k]), 5, 0, 2 * Math.PI);
      ctx.fillStyle = "#fff"; ctx.fill();
      ctx.strokeStyle = "#1f77b4"; ctx.lineWidth = 2.5; ctx.stroke();
    }
    ctx.fillStyle = "#d62728"; ctx.beginPath();
    ctx.arc(X(pts[tip]), Y(pts[tip]), 5.5, 0, 2 * Math.PI); ctx.fill();
    if (A.payload) {
      const pp = lerp(A.payload, i, w);
      ctx.strokeStyle = "#9467bd"; ctx.lineWidth = 1.5; ctx.beginPath();
      ctx.moveTo(X(pts[tip]), Y(pts[tip])); ctx.lineTo(X(pp), Y(pp)); ctx.stroke();
      ctx.fillStyle = "#9467bd"; ctx.beginPath();
      ctx.arc(X(pp), Y(pp), 10, 0, 2 * Math.PI); ctx.fill();
      ctx.strokeStyle = "#222"; ctx.lineWidth = 1; ctx.stroke();
    }
    // torque bars, % of limit
    const bl = W - barW, top = 60, bot = H - 40, zero = (top + bot) / 2;
    const hgt = (bot - top) / 2 / 1.25;
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1; ctx.beginPath();
    ctx.moveTo(bl, zero); ctx.lineTo(W - 10, zero); ctx.stroke();
    ctx.font = "11px sans-serif"; ctx.textAlign = "center";
    const cw = (barW - 10) / n;
    for (let j = 0; j < n; j++) {
      const cx = bl + cw * (j + 0.5);
      const tau = D.tau ? lerp(D.tau, i, w)[j] : 0;
      const h = tau / scale[j] * hgt;
      ctx.fillStyle = barColour(closeness(tau, j));
      ctx.fillRect(cx - cw * 0.3, Math.min(zero, zero - h), cw * 0.6, Math.abs(h));
      ctx.strokeStyle = "#222"; ctx.lineWidth = 2.5;
      for (const lim of [D.tau_lower[j], D.tau_upper[j]]) {
        if (!isNum(lim)) continue;
        const y = zero - lim / scale[j] * hgt;
        ctx.beginPath(); ctx.moveTo(cx - cw * 0.4, y); ctx.lineTo(cx + cw * 0.4, y); ctx.stroke();
      }
      ctx.fillStyle = "#222";
      fitText(D.names[j], cx, bot + 16, cw * 0.95, 11);
      fitText(fmt(tau, 3) + " N·m", cx, top - 8, cw * 0.95, 11);
    }
    ctx.textAlign = "left"; ctx.font = "12px sans-serif";
    ctx.fillText("torque (bar) / limits (lines)", bl, 22);
    label.textContent = "t = " + t.toFixed(3) + " s";
    scrub.value = String(Math.round(1000 * t / T));
  }
  function frame(ts) {
    if (anim.playing && last !== null) {
      const dt = Math.min(0.1, (ts - last) / 1000);
      if (anim.t >= T) { hold += dt; if (hold > 0.8) { anim.t = 0; hold = 0; } }
      else anim.t = Math.min(T, anim.t + dt * speed);
    }
    last = ts;
    draw(anim.t);
    anim.frames += 1;
    canvas.dataset.frame = String(anim.frames);
    requestAnimationFrame(frame);
  }
  btn.addEventListener("click", () => {
    anim.playing = !anim.playing; btn.textContent = anim.playing ? "Pause" : "Play";
    if (anim.playing && anim.t >= T) anim.t = 0;
  });
  scrub.addEventListener("input", () => {
    anim.playing = false; btn.textContent = "Play"; anim.t = T * scrub.value / 1000;
  });
  anim.playing = true;
  draw(0);
  requestAnimationFrame(frame);
  return {seek: (t) => {
    anim.t = Math.max(0, Math.min(T, t)); anim.playing = false; btn.textContent = "Play";
  }};
}

// ------------------------------------------------------------ wire everything up
const player = setupAnimation();
const plots = [];
for (const p of D.plots) {
  const el = document.getElementById("plot-" + p.key);
  if (!el) continue;
  const series = p.y.map((y, j) => ({x: D.t, y: y, color: col(j), label: D.names[j]}));
  const hlines = [];
  p.y.forEach((_, j) => {
    for (const v of [p.lower[j], p.upper[j]]) if (isNum(v)) hlines.push({y: v, color: col(j)});
  });
  plots.push(new Plot(el, {series, hlines, vlines: D.knot_times, xlabel: "t (s)", xname: "t",
    xunit: "s", unit: p.unit, group: "time", alwaysLimits: p.key === "tau",
    onclick: (t) => player && player.seek(t)}));
}
if (D.bb) {
  const T = D.t[D.t.length - 1], Tb = D.bb.t[D.bb.t.length - 1];
  const s1 = D.t.map((v) => v / T), s2 = D.bb.t.map((v) => v / Tb);
  const mk = (key, bbkey, unit, id) => {
    const el = document.getElementById(id);
    const src = D.plots.find((p) => p.key === key);
    if (!el || !src) return;
    const series = [];
    src.y.forEach((y, j) => series.push({x: s1, y: y, color: col(j),
      label: D.names[j] + " smooth"}));
    D.bb[bbkey].forEach((y, j) => series.push({x: s2, y: y, color: col(j), dash: true,
      label: D.names[j] + " Bang-bang"}));
    const hlines = [];
    if (key === "tau") src.y.forEach((_, j) => {
      for (const v of [src.lower[j], src.upper[j]]) {
        if (isNum(v)) hlines.push({y: v, color: col(j)});
      }
    });
    plots.push(new Plot(el, {series, hlines, vlines: [], xlabel: "t/T", xname: "t/T",
      xunit: "", unit: unit, group: "cmp", alwaysLimits: true}));
  };
  mk("q", "q", "rad", "cmp-q");
  mk("tau", "tau", "N·m", "cmp-tau");
}
let resizeTimer = null;
window.addEventListener("resize", () => {
  clearTimeout(resizeTimer);
  resizeTimer = setTimeout(() => plots.forEach((p) => p.layout()), 100);
});
window.strongarmReport = {plots: plots.length, animation: !!player};
})();
"""
