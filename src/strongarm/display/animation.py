"""Animations of a planned swing: the arm over time, its tip path and torque bars.

The geometry helpers (:func:`arm_geometry`, :func:`torque_bounds`) are plain NumPy and
are shared with :mod:`strongarm.display.report`; matplotlib is imported only inside
:func:`animate` (this module and :mod:`strongarm.display.plotting` are the only ones that use it).

All quantities SI: rad, s, m, N*m.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..files.atomic import atomic_path

PROJECTIONS = ("xy", "xz", "yz")
FORMATS = (".gif", ".mp4")
MIN_PLAYBACK_S = 2.0  # default playback length of short swings (slow motion)
MAX_FRAMES = 1500


@dataclass
class ArmGeometry:
    """2-D drawing coordinates of an arm over time.

    Attributes
    ----------
    points : ndarray, ``(K, n_points, 2)``
        Base, joints and tip (m), in the drawing plane.
    payload : ndarray ``(K, 2)`` or None
        Payload centre (m), or ``None`` when the robot carries no payload.
    axes : tuple of str
        Names of the two drawing axes, e.g. ``("x", "y")``.
    planar : bool
        True for a planar arm (drawn in its own plane), False for a URDF arm projection.
    """

    points: np.ndarray
    payload: np.ndarray | None
    axes: tuple[str, str]
    planar: bool

    def bounds(self, pad: float = 0.08) -> tuple[float, float, float, float]:
        """Square-ish drawing box ``(xmin, xmax, ymin, ymax)`` around every point (m)."""
        pts = self.points.reshape(-1, 2)
        if self.payload is not None:
            pts = np.vstack([pts, self.payload])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        span = float(max(np.max(hi - lo), 1e-3))
        lo, hi = lo - pad * span, hi + pad * span
        return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


def _samples(data: dict, key: str) -> np.ndarray:
    arr = np.asarray(data.get(key) or [], dtype=float)
    if arr.ndim == 1 and arr.size and key != "t":
        arr = arr[:, None]
    return arr


def check_samples(data: dict) -> tuple[np.ndarray, np.ndarray]:
    """The result's ``t`` (K,) and ``q`` (K, dof), checked.

    Raises
    ------
    ValueError
        If the result has no trajectory samples or they are inconsistent.
    """
    if not isinstance(data, dict):
        raise ValueError("result must be a JSON object (a strongarm trajectory result)")
    t = _samples(data, "t")
    q = _samples(data, "q")
    if t.size < 2 or q.size == 0:
        raise ValueError("result has no trajectory samples (t, q are empty: the solve found "
                         "no trajectory)")
    if t.ndim != 1 or q.ndim != 2 or q.shape[0] != t.size:
        raise ValueError(f"result samples are inconsistent: t has shape {t.shape}, q has "
                         f"shape {q.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise ValueError("result samples t, q contain non-finite values")
    if np.any(np.diff(t) < 0):
        raise ValueError("result times t must be non-decreasing")
    return t, q


def _planar_geometry(robot: dict, q: np.ndarray) -> ArmGeometry:
    lengths = np.array([float(link["length"]) for link in robot["links"]])
    if lengths.size != q.shape[1]:
        raise ValueError(f"robot has {lengths.size} links but q has {q.shape[1]} joints")
    phi = np.cumsum(q, axis=1)  # absolute link angles from the x axis
    pts = np.zeros((q.shape[0], lengths.size + 1, 2))
    pts[:, 1:, 0] = np.cumsum(lengths * np.cos(phi), axis=1)
    pts[:, 1:, 1] = np.cumsum(lengths * np.sin(phi), axis=1)
    payload = None
    pay = robot.get("payload")
    if pay:
        off = float((pay.get("offset_m") or [0.0])[0])
        payload = pts[:, -1, :].copy()
        payload[:, 0] += off * np.cos(phi[:, -1])
        payload[:, 1] += off * np.sin(phi[:, -1])
    return ArmGeometry(pts, payload, ("x", "y"), True)


def _urdf_robot(robot: dict):
    from ..model.robots import URDFRobot

    path = robot.get("urdf")
    if not path:
        raise ValueError(f"cannot draw robot {robot.get('name')!r}: the result has neither "
                         "planar 'links' nor a 'urdf' path")
    if not os.path.isfile(path):
        raise ValueError(f"cannot draw robot {robot.get('name')!r}: its URDF {path!r} does "
                         "not exist on this machine")
    kwargs: dict = {"joints": robot.get("joint_names") or None, "name": robot.get("name"),
                    "fixed_positions": robot.get("fixed_positions") or None}
    pay = robot.get("payload")
    if pay:
        from ..model.robots.planar import Payload

        try:
            kwargs["payload"] = Payload(mass=float(pay.get("mass_kg", 0.0)),
                                        offset=tuple(pay.get("offset_m") or (0.0, 0.0, 0.0)),
                                        inertia=pay.get("inertia_kg_m2") or 0.0,
                                        frame=pay.get("frame"))
            return URDFRobot(path, **kwargs)
        except (KeyError, ValueError, TypeError):
            kwargs.pop("payload")  # draw the bare arm; the tip is still marked
    return URDFRobot(path, **kwargs)


def arm_geometry(data: dict, projection: str = "xz", q: np.ndarray | None = None
                 ) -> ArmGeometry:
    """Drawing coordinates of the arm of a result at each sample.

    Parameters
    ----------
    data : dict
        A trajectory result (JSON form): ``robot`` and ``q``.
    projection : {"xz", "xy", "yz"}
        Drawing plane of a URDF arm (ignored for planar arms, drawn in their own plane).
    q : ndarray ``(K, dof)``, optional
        Joint positions to use instead of ``data["q"]`` (rad).

    Returns
    -------
    ArmGeometry

    Raises
    ------
    ValueError
        For an unknown projection or a robot that cannot be reconstructed.
    """
    if projection not in PROJECTIONS:
        raise ValueError(f"projection must be one of {', '.join(PROJECTIONS)}, got "
                         f"{projection!r}")
    if q is None:
        q = check_samples(data)[1]
    q = np.atleast_2d(np.asarray(q, dtype=float))
    robot = data.get("robot") or {}
    if robot.get("links"):
        return _planar_geometry(robot, q)
    model = _urdf_robot(robot)
    if model.dof != q.shape[1]:
        raise ValueError(f"robot {model.name!r} has {model.dof} joints but q has "
                         f"{q.shape[1]}")
    idx = ["xyz".index(c) for c in projection]
    pts = np.asarray(model.joint_positions(q))[:, :, idx]
    base = np.zeros((pts.shape[0], 1, 2))
    pts = np.concatenate([base, pts], axis=1)
    pay = model.payload_position(q)
    payload = None if pay is None else np.asarray(pay)[:, idx]
    return ArmGeometry(pts, payload, (projection[0], projection[1]), False)


def torque_bounds(data: dict, dof: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper torque limits (N*m) per joint; NaN where the result has none."""
    lim = data.get("limits") or {}
    lo = lim.get("lower") or lim.get("torque_lower") or [None] * dof
    hi = lim.get("upper") or lim.get("torque_upper") or [None] * dof

    def arr(v: Sequence) -> np.ndarray:
        out = np.full(dof, np.nan)
        for j, x in enumerate(list(v)[:dof]):
            if x is not None and np.isfinite(float(x)):
                out[j] = float(x)
        return out

    return arr(lo), arr(hi)


def limit_fraction(tau: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """How close each torque is to its limit: ``tau / upper`` above 0, ``tau / lower``
    below (1 = at the limit, > 1 = beyond); 0 where the limit is missing."""
    tau = np.asarray(tau, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(tau >= 0, tau / upper, tau / lower)
    return np.nan_to_num(np.abs(frac), nan=0.0, posinf=0.0, neginf=0.0)


def _closeness_colour(frac: float) -> tuple[float, float, float]:
    """Green (far) -> amber -> red (at or beyond the limit)."""
    f = float(np.clip(frac, 0.0, 1.0))
    green, amber, red = np.array([0.2, 0.65, 0.3]), np.array([0.95, 0.7, 0.1]), \
        np.array([0.85, 0.1, 0.1])
    c = green + (amber - green) * f / 0.7 if f < 0.7 else amber + (red - amber) * (f - 0.7) / 0.3
    return tuple(float(v) for v in c)


def _frame_times(t: np.ndarray, fps: float, duration_s: float | None) -> tuple[np.ndarray,
                                                                               float]:
    total = float(t[-1] - t[0])
    play = duration_s if duration_s is not None else max(total, MIN_PLAYBACK_S)
    n = int(min(max(round(play * fps) + 1, 2), MAX_FRAMES))
    return np.linspace(t[0], t[-1], n), play


def _interp(t: np.ndarray, y: np.ndarray, tf: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(tf, t, y[:, j]) for j in range(y.shape[1])], axis=1)


def _writer(out: str, fps: float):
    from matplotlib import animation

    ext = os.path.splitext(out)[1].lower()
    if ext == ".gif":
        return animation.PillowWriter(fps=fps), ext
    if ext == ".mp4":
        if not animation.writers.is_available("ffmpeg"):
            raise ValueError(f"cannot write {out!r}: the .mp4 format needs ffmpeg, which is "
                             "not installed; write a .gif instead")
        return animation.FFMpegWriter(fps=fps, codec="h264", extra_args=["-pix_fmt",
                                                                          "yuv420p"]), ext
    raise ValueError(f"unsupported animation format {ext or '(none)'!r} for {out!r}: use "
                     f"{' or '.join(FORMATS)}")


def _arm_axes(ax, geo, pts: np.ndarray, pay: np.ndarray | None) -> tuple:
    """The stick figure's axes: the start and end postures, the base, and the artists a
    frame moves (arm, tip path, tip, payload and its link to the tip; None without one)."""
    x0, x1, y0, y1 = geo.bounds()
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel(f"{geo.axes[0]} (m)")
    ax.set_ylabel(f"{geo.axes[1]} (m)")
    ax.plot(pts[0, :, 0], pts[0, :, 1], "-", color="0.75", lw=2, zorder=1, label="start")
    ax.plot(pts[-1, :, 0], pts[-1, :, 1], "--", color="0.75", lw=1.5, zorder=1, label="end")
    ax.plot([0], [0], marker="s", color="k", ms=10, zorder=5)
    (path_line,) = ax.plot([], [], "-", color="tab:orange", lw=1.5, zorder=2, label="tip path")
    (arm_line,) = ax.plot([], [], "-o", color="tab:blue", lw=4, ms=7, mfc="white", mew=2,
                          zorder=3)
    (tip_mark,) = ax.plot([], [], marker="X", color="tab:red", ms=10, ls="", zorder=6,
                          label="tip")
    pay_mark = None
    if pay is not None:
        (pay_mark,) = ax.plot([], [], marker="o", color="tab:purple", ms=15, ls="", zorder=7,
                              label="payload")
    (link_line,) = ax.plot([], [], "-", color="tab:purple", lw=1, zorder=6)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=5, fontsize=7,
              frameon=False, handlelength=1.5)

    return arm_line, path_line, tip_mark, pay_mark, link_line


def _torque_axes(axb, lower: np.ndarray, upper: np.ndarray, scale: np.ndarray,
                 names: list[str]) -> tuple[list, list]:
    """One bar per joint, in % of its limit, with the limits drawn: the bars and the
    value labels a frame updates."""
    dof = len(names)
    xs = np.arange(dof)
    bars = axb.bar(xs, np.zeros(dof), width=0.6, color="tab:green", edgecolor="k", zorder=2)
    for j in range(dof):
        for v in (lower[j], upper[j]):
            if np.isfinite(v):
                axb.plot([j - 0.4, j + 0.4], [100 * v / scale[j]] * 2, color="k", lw=2,
                         zorder=3)
    axb.axhline(0, color="0.4", lw=0.8)
    many = dof > 3
    axb.set_xticks(xs, names, fontsize=7 if many else 8, rotation=35 if many else 0,
                   ha="right" if many else "center")
    axb.set_ylim(-125, 125)
    axb.set_ylabel("torque (% of limit)")
    axb.grid(axis="y", alpha=0.3)
    labels = [axb.text(j, 112, "", ha="center", fontsize=6 if many else 7)
              for j in range(dof)]
    return bars, labels


def animate(data: dict, out: str, fps: float = 30, duration_s: float | None = None,
            projection: str = "xz", dpi: int = 80) -> str:
    """Write an animation of the arm following the trajectory of a result.

    Left: the arm as a stick figure (base, joints, tip marked; payload as a filled
    circle; the path of the tip traced so far). Right: one bar per joint with the
    torque as a percentage of its limit, coloured green -> red as it nears the limit,
    the limits drawn as lines. The title shows the trajectory time.

    Parameters
    ----------
    data : TrajectoryResult or dict
        A trajectory result, or its JSON form (:meth:`TrajectoryResult.to_dict`).
    out : str
        Output file, ``.gif`` (Pillow) or ``.mp4`` (needs ffmpeg). Written atomically.
    fps : float
        Frames per second of the animation.
    duration_s : float, optional
        Playback length (s). Default: the trajectory duration, but at least 2 s (short
        swings play in slow motion).
    projection : {"xz", "xy", "yz"}
        Drawing plane of URDF arms (planar arms are drawn in their own plane).
    dpi : int
        Resolution of the frames.

    Returns
    -------
    str
        ``out``.

    Raises
    ------
    ValueError
        For an unsupported format (or ``.mp4`` without ffmpeg), bad ``fps`` or
        ``duration_s``, a missing output directory, or a result without samples.
    """
    if hasattr(data, "to_dict"):
        from ..files.results import as_document

        data = as_document(data)
    if not np.isfinite(fps) or fps <= 0 or fps > 120:
        raise ValueError(f"fps must be in (0, 120], got {fps}")
    if duration_s is not None and (not np.isfinite(duration_s) or duration_s <= 0):
        raise ValueError(f"duration_s must be > 0 s, got {duration_s}")
    d = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(d):
        raise ValueError(f"output directory {d!r} does not exist")
    t, q = check_samples(data)
    tau = _samples(data, "tau")
    if tau.shape != q.shape:
        tau = np.zeros_like(q)
    geo = arm_geometry(data, projection)
    writer, ext = _writer(out, fps)  # fails before any drawing for a bad format

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tf, _ = _frame_times(t, fps, duration_s)
    pts = np.stack([_interp(t, geo.points[:, i, :], tf) for i in range(geo.points.shape[1])],
                   axis=1)
    pay = None if geo.payload is None else _interp(t, geo.payload, tf)
    tauf = _interp(t, tau, tf)
    dof = q.shape[1]
    lower, upper = torque_bounds(data, dof)
    scale = np.fmax(np.abs(lower), np.abs(upper))
    scale = np.where(np.isfinite(scale) & (scale > 0), scale,
                     np.maximum(np.max(np.abs(tau), axis=0), 1e-9))
    names = (data.get("robot") or {}).get("joint_names") or [f"joint {j + 1}"
                                                              for j in range(dof)]
    robot_name = (data.get("robot") or {}).get("name", "arm")
    task_name = (data.get("task") or {}).get("name", "")

    fig, (ax, axb) = plt.subplots(1, 2, figsize=(8.4, 4.6),
                                  gridspec_kw={"width_ratios": [3, min(max(1.2, 0.5 * dof), 2.4)]})
    arm_line, path_line, tip_mark, pay_mark, link_line = _arm_axes(ax, geo, pts, pay)
    many = dof > 3
    bars, labels = _torque_axes(axb, lower, upper, scale, names)
    title = fig.suptitle("")
    fig.tight_layout()

    def draw(k: int) -> None:
        arm_line.set_data(pts[k, :, 0], pts[k, :, 1])
        path_line.set_data(pts[: k + 1, -1, 0], pts[: k + 1, -1, 1])
        tip_mark.set_data([pts[k, -1, 0]], [pts[k, -1, 1]])
        if pay_mark is not None:
            pay_mark.set_data([pay[k, 0]], [pay[k, 1]])
            link_line.set_data([pts[k, -1, 0], pay[k, 0]], [pts[k, -1, 1], pay[k, 1]])
        frac = limit_fraction(tauf[k], lower, upper)
        for j, bar in enumerate(bars):
            bar.set_height(100 * tauf[k, j] / scale[j])
            bar.set_color(_closeness_colour(frac[j]))
            bar.set_edgecolor("k")
            labels[j].set_text(f"{tauf[k, j]:+.2g}" if many else f"{tauf[k, j]:+.3g} N·m")
        title.set_text(f"{robot_name} {task_name}   t = {tf[k]:.3f} s of {t[-1]:.3f} s")

    mask = os.umask(0o022)
    os.umask(mask)
    try:
        with atomic_path(out, ext, 0o666 & ~mask) as tmp, writer.saving(fig, tmp, dpi):
            for k in range(tf.size):
                draw(k)
                writer.grab_frame()
    finally:
        plt.close(fig)
    return out
