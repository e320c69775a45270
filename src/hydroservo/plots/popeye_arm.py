"""Figures of POPEYE's fine-motion bandwidth per hand direction and of resolved motion rate
control's straight-line path (all from arrays)."""

from __future__ import annotations

import numpy as np

from .canvas import new_figure

__all__ = ["plot_hand_bandwidth", "plot_rmrc_path"]


def plot_hand_bandwidth(f_hz, curves_db, goal_hz=10.0, structural_hz=30.0):
    """The hand's magnitude per direction (dB from DC) against frequency, one panel per
    pose; ``curves_db`` maps ``"pose:direction"`` to its curve on ``f_hz``."""
    f_hz = np.asarray(f_hz, float)
    poses = list(dict.fromkeys(k.split(":")[0] for k in curves_db))
    fig = new_figure(figsize=(8.0, 3.6 * max(1, len(poses))), layout="constrained")
    axes = np.atleast_1d(fig.subplots(max(1, len(poses)), 1, sharex=True))
    for ax, pose in zip(axes, poses, strict=False):
        for key, db in curves_db.items():
            name, direction = key.split(":")
            if name == pose:
                ax.semilogx(f_hz, np.asarray(db, float), label=direction)
        ax.axhline(-3.0, color="k", lw=0.8, ls=":")
        ax.axvline(goal_hz, color="tab:green", lw=1.0, ls="--", label=f"goal {goal_hz:g} Hz")
        ax.axvline(structural_hz, color="tab:red", lw=1.0, ls="--",
                   label=f"structure {structural_hz:g} Hz")
        ax.set_ylim(-30, 10)
        ax.set_ylabel("hand / command, dB")
        ax.set_title(f"hand response per direction: {pose}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, ncol=3, loc="lower left")
    axes[-1].set_xlabel("frequency, Hz")
    return fig


def plot_rmrc_path(t, runs, rate_hz, path_error_in):
    """Above: the hand's distance from the straight line against time per run (``runs``
    maps a label to its error trace, in); below: the max path error against the update
    rate, float and quantized (``path_error_in`` maps a label to its values on
    ``rate_hz``)."""
    fig = new_figure(figsize=(8.0, 7.0), layout="constrained")
    trace, rates = fig.subplots(2, 1)
    t = np.asarray(t, float)
    for label, err in runs.items():
        trace.plot(t[:len(err)], 1e3 * np.asarray(err, float), label=label)
    trace.set_xlabel("time, s")
    trace.set_ylabel("distance from the line, 0.001 in")
    trace.set_title("RMRC straight line through the arm's servos")
    trace.grid(True, alpha=0.3)
    trace.legend(fontsize=8)
    for label, values in path_error_in.items():
        rates.loglog(np.asarray(rate_hz, float), 1e3 * np.asarray(values, float), "o-",
                     label=label)
    rates.set_xlabel("computer update rate, updates/s")
    rates.set_ylabel("max path error, 0.001 in")
    rates.grid(True, which="both", alpha=0.3)
    rates.legend(fontsize=8)
    return fig
