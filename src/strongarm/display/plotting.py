"""Figures (the only module that imports matplotlib)."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from ..files.atomic import atomic_path


def _mpl():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str, dpi: int = 120) -> None:
    """Write a figure atomically (no partial file if anything fails)."""
    try:
        with atomic_path(path, os.path.splitext(path)[1] or ".png") as tmp:
            fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    finally:
        _mpl().close(fig)


def _as_data(result) -> dict:
    """A result object's JSON form, or the dict itself (checked: strongarm.files.results)."""
    from ..files.results import as_document

    return as_document(result)


_ROWS = (("q", "position (rad)"), ("qd", "velocity (rad/s)"),
         ("qdd", "acceleration (rad/s$^2$)"), ("tau", "torque (N·m)"))


def plot(result, ax=None, path: str | None = None, title: str | None = None):
    """q, qd, qdd and tau (with the torque limits and knot times) against time.

    Parameters
    ----------
    result : TrajectoryResult, SavedResult, TimeOptimalResult or dict
        A result object, or its JSON form (``t``, ``q``, ``qd``, ``qdd``, ``tau``,
        ``limits``, ``robot``).
    ax : matplotlib Axes or sequence of 4 Axes, optional
        Draw there: four Axes get q, qd, qdd, tau; a single Axes the torques only.
        Default: a new figure with four panels.
    path : str, optional
        Also save the figure there (atomically; .png, .pdf, .svg).
    title : str, optional
        Figure title (default: the task and T).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    data = _as_data(result)
    t = np.asarray(data["t"])
    q = np.asarray(data["q"])
    names = (data.get("robot") or {}).get("joint_names") or [f"joint {j + 1}" for j in
                                                            range(q.shape[1])]
    if ax is None:
        fig = Figure(figsize=(8, 10), layout="constrained")
        axes = list(fig.subplots(4, 1, sharex=True))
        rows = list(_ROWS)
    elif isinstance(ax, Sequence) or isinstance(ax, np.ndarray):
        axes = list(np.ravel(ax))
        if len(axes) != 4:
            raise ValueError(f"ax: give one Axes (torques) or four (q, qd, qdd, tau), got "
                             f"{len(axes)}")
        fig, rows = axes[0].figure, list(_ROWS)
    else:
        axes, fig, rows = [ax], ax.figure, [_ROWS[3]]
    colors = ["C0", "C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C9"]
    for a, (key, label) in zip(axes, rows, strict=True):
        y = np.asarray(data[key])
        for j in range(y.shape[1]):
            a.plot(t, y[:, j], color=colors[j % len(colors)], label=names[j])
        a.set_ylabel(label)
        a.grid(alpha=0.3)
    lim = data.get("limits") or {}
    for j, (lo, hi) in enumerate(zip(lim.get("lower", []), lim.get("upper", []), strict=False)):
        for v in (lo, hi):
            if v is not None:
                axes[-1].axhline(v, color=colors[j % len(colors)], ls="--", lw=0.8)
    for t_knot in (data.get("knot_times") or [[]])[0]:
        for a in axes:
            a.axvline(t_knot, color="0.8", lw=0.6, zorder=0)
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("time (s)")
    if ax is None:
        dur = data.get("duration")
        name = (data.get("task") or {}).get("name", "")
        fig.suptitle(title or (f"{name}: T = {dur:.4f} s" if dur else ""))
    if path is not None:
        with atomic_path(path, os.path.splitext(path)[1] or ".png") as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
    return fig


def plot_payload_curve(curve, ax=None, path: str | None = None, title: str | None = None):
    """Heaviest certified payload (kg) against the bound on T (s), with the static capacity.

    Parameters
    ----------
    curve : PayloadCurve or list of dict
        :func:`strongarm.payload_curve`'s result, or its rows (``max_duration_s``,
        ``max_payload_kg``).
    ax : matplotlib.axes.Axes, optional
        Draw here (default: a new figure).
    path : str, optional
        Also write the figure (``.png``, ``.pdf``, ``.svg``), atomically.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    rows = curve.to_list() if hasattr(curve, "to_list") else list(curve)
    cap = getattr(curve, "static_capacity_kg", None)
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(6.4, 4.0))
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    d = [r["max_duration_s"] for r in rows if r.get("max_payload_kg") is not None]
    m = [r["max_payload_kg"] for r in rows if r.get("max_payload_kg") is not None]
    ax.plot(d, m, "o-", color="C0", label="heaviest certified payload")
    if cap is not None and np.isfinite(cap):
        ax.axhline(cap, color="C3", ls="--", label=f"static capacity {cap:.3g} kg")
    ax.set_xlabel("upper bound on the duration T (s)")
    ax.set_ylabel("payload (kg)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    if title:
        ax.set_title(title)
    if path:
        save_figure(fig, path)
    return fig


def plot_trajectory(data, path: str, title: str | None = None) -> None:
    """Write :func:`plot`'s figure of ``data`` (a result or its JSON form) to ``path``."""
    plot(data, path=path, title=title)


def plot_comparison(smooth: dict, bangbang: dict, path: str) -> None:
    """Smooth vs Bang-bang over normalised time (q, qdd, tau), like the paper's Fig. 5."""
    plt = _mpl()
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for data, style, label in ((smooth, "-", "smooth splines"), (bangbang, "--", "Bang-bang")):
        t = np.asarray(data["t"])
        s = t / t[-1]
        for ax, key in zip(axes, ("q", "qdd", "tau"), strict=True):
            y = np.asarray(data[key])
            for j in range(y.shape[1]):
                ax.plot(s, y[:, j], style, color=colors[j % len(colors)],
                        label=f"{label}, joint {j + 1} (T = {t[-1]:.4f} s)" if key == "q"
                        else None)
    for ax, lab in zip(axes, ("position (rad)", "acceleration (rad/s$^2$)", "torque (N·m)"),
                       strict=True):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[2].set_xlabel("normalised time t / T")
    fig.suptitle("Smooth trajectory vs time-optimal Bang-bang")
    save_figure(fig, path)


def bar_panels(path: str, panels: Sequence[dict], xlabel: str, title: str) -> None:
    """Grouped line panels: each panel dict has ``title``, ``ylabel``, ``x``, ``series``
    (label -> y values) and optional ``hline``."""
    plt = _mpl()
    n = len(panels)
    cols = 2 if n > 1 else 1
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(6 * cols, 4 * rows), squeeze=False,
                             layout="constrained")  # keeps x labels clear of titles
    for ax, p in zip(axes.ravel(), panels, strict=False):
        for label, y in p["series"].items():
            ax.plot(p["x"], y, marker="o", label=label)
        if p.get("hline") is not None:
            ax.axhline(p["hline"], color="k", lw=0.8, ls=":")
        ax.set_title(p["title"])
        ax.set_ylabel(p["ylabel"])
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    fig.suptitle(title)
    save_figure(fig, path)
