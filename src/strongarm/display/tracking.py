"""The tracking check's figure: tracking error and torque use against time."""

from __future__ import annotations

import numpy as np

from .plotting import _mpl, save_figure


def plot_tracking(data, path: str | None = None, title: str | None = None):
    """Tracking error ``q - q_d`` (rad) and torque use (fraction of the limit) per joint.

    Parameters
    ----------
    data : TrackingResult or dict
        A result of :func:`strongarm.track`, or its JSON form (``t``, ``error``,
        ``torque_use``, ``joint_names``, ...).
    path : str, optional
        Write the figure there (.png, .pdf, .svg), atomically.
    title : str, optional
        Figure title (default: the mass error and the largest error).

    Returns
    -------
    matplotlib.figure.Figure
    """
    d = data.to_dict() if hasattr(data, "to_dict") else data
    t = np.asarray(d["t"], dtype=float)
    err = np.asarray(d["error"], dtype=float)
    use = np.asarray(d["torque_use"], dtype=float)
    names = d.get("joint_names") or [f"joint{j + 1}" for j in range(err.shape[1])]
    plt = _mpl()
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for j, name in enumerate(names):
        ax1.plot(t, err[:, j], label=name)
        ax2.plot(t, use[:, j], label=name)
    ax1.set_ylabel("tracking error q - q_d (rad)")
    ax1.axhline(0.0, color="0.6", lw=0.8)
    ax2.axhline(1.0, color="k", ls="--", lw=1.0, label="limit")
    ax2.set_ylim(0.0, 1.1)
    ax2.set_ylabel("torque use (fraction of limit)")
    ax2.set_xlabel("t (s)")
    ax1.legend(fontsize="small", ncol=min(3, len(names)))
    fig.suptitle(title or (f"{d.get('robot', '')} {d.get('task', '')}: payload "
                           f"{100 * d.get('mass_error', 0.0):+.3g} % of the planned; max "
                           f"error {d.get('max_tracking_error', float('nan')):.3g} rad, "
                           f"peak torque use {d.get('peak_torque_use', float('nan')):.3g}"))
    if path:
        save_figure(fig, path)
    return fig
