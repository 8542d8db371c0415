"""Figures (the only module that imports matplotlib)."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from .jsonio import atomic_path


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


def plot_trajectory(data: dict, path: str, title: str | None = None) -> None:
    """q, qd, qdd and tau (with the torque limits) against time, from a result dict.

    ``data`` is the JSON form of a trajectory result (``t``, ``q``, ``qd``, ``qdd``,
    ``tau``, ``limits``, ``robot``).
    """
    plt = _mpl()
    t = np.asarray(data["t"])
    names = data.get("robot", {}).get("joint_names") or [f"joint {j + 1}" for j in
                                                         range(np.asarray(data["q"]).shape[1])]
    fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    rows = [("q", "position (rad)"), ("qd", "velocity (rad/s)"),
            ("qdd", "acceleration (rad/s$^2$)"), ("tau", "torque (N·m)")]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, (key, label) in zip(axes, rows, strict=True):
        y = np.asarray(data[key])
        for j in range(y.shape[1]):
            ax.plot(t, y[:, j], color=colors[j % len(colors)], label=names[j])
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    lim = data.get("limits") or {}
    for j, (lo, hi) in enumerate(zip(lim.get("lower", []), lim.get("upper", []), strict=False)):
        for v in (lo, hi):
            if v is not None:
                axes[3].axhline(v, color=colors[j % len(colors)], ls="--", lw=0.8)
    for t_knot in (data.get("knot_times") or [[]])[0]:
        for ax in axes:
            ax.axvline(t_knot, color="0.8", lw=0.6, zorder=0)
    axes[0].legend(loc="best")
    axes[3].set_xlabel("time (s)")
    dur = data.get("duration")
    fig.suptitle(title or f"{data.get('task', {}).get('name', '')}: T = "
                 f"{dur:.4f} s" if dur else (title or ""))
    save_figure(fig, path)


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
