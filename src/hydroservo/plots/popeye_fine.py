"""Figures of POPEYE's fine motion: the peg's force traces and phases, the success map
beside Whitney's boundary, a strip of frames of the insertion (all from arrays)."""

from __future__ import annotations

import numpy as np

from .canvas import new_figure

__all__ = ["plot_peg_traces", "plot_success_map", "plot_insertion_frames",
           "plot_jamming_diagram"]

_OUTCOME_COLOURS = {"inserted": "tab:green", "wedged": "tab:red", "jammed": "tab:orange",
                    "missed": "tab:gray", "not inserted (creeping)": "tab:blue"}


def plot_peg_traces(t, depth_in, fx_lb, fz_lb, my_lb_in, phase, title="peg-in-hole"):
    """Depth, contact forces and moment against time, the contact phase shaded."""
    fig = new_figure(figsize=(8, 6))
    axes = fig.subplots(3, 1, sharex=True)
    t = np.asarray(t)
    phase = np.asarray(phase)
    axes[0].plot(t, depth_in, "k")
    axes[0].set_ylabel("tip depth, in")
    axes[1].plot(t, fx_lb, label="F lateral")
    axes[1].plot(t, fz_lb, label="F axial")
    axes[1].set_ylabel("force, lb")
    axes[1].legend(loc="upper left", fontsize=8)
    axes[2].plot(t, my_lb_in, "tab:purple")
    axes[2].set_ylabel("moment, lb in")
    axes[2].set_xlabel("time, s")
    for ax in axes:
        for code, colour in ((1, "tab:blue"), (2, "tab:red")):
            on = phase == code
            if on.any():
                ax.fill_between(t, 0, 1, where=on, color=colour, alpha=0.12,
                                transform=ax.get_xaxis_transform(), linewidth=0)
    axes[0].set_title(f"{title} (shaded: blue one-point, red two-point contact)")
    return fig


def plot_success_map(angle_rad, friction, outcome, clearance, title="peg-in-hole",
                     boundaries=()):
    """Each case's outcome over start tilt x friction, with Whitney's wedging boundary
    ``theta = c / mu`` drawn; ``boundaries``: more ``(mu, theta, label)`` curves."""
    fig = new_figure(figsize=(7, 5))
    ax = fig.subplots()
    angle_rad, friction = np.asarray(angle_rad, float), np.asarray(friction, float)
    outcome = np.asarray(outcome)
    for name, colour in _OUTCOME_COLOURS.items():
        on = outcome == name
        if on.any():
            ax.scatter(friction[on], angle_rad[on], c=colour, label=name, s=60)
    mu = np.linspace(max(1e-3, friction.min() * 0.8), friction.max() * 1.1, 200)
    ax.plot(mu, clearance / mu, "k--", label="Whitney: wedging above theta = c/mu")
    for mu_b, theta_b, label in boundaries:
        ax.plot(mu_b, theta_b, "k:", label=label)
    if friction.max() > 10 * friction.min() > 0:
        ax.set_xscale("log")  # a friction grid over decades (the sweep's is geometric)
    ax.set_ylim(0, angle_rad.max() * 1.15)
    ax.set_xlabel("friction coefficient mu")
    ax.set_ylabel("start tilt, rad")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return fig


def plot_insertion_frames(t, depth_in, tip_x_in, tilt_rad, peg_diameter_in,
                          hole_diameter_in, chamfer_in, times, peg_length_in=2.0):
    """A strip of frames: the section through the hole and the peg at ``times``
    (the lateral scale exaggerated 10x so the clearance shows)."""
    times = list(times)
    fig = new_figure(figsize=(2.0 * len(times), 3.5))
    axes = np.atleast_1d(fig.subplots(1, len(times), sharey=True))
    t = np.asarray(t)
    ex = 10.0
    R, r = hole_diameter_in / 2, peg_diameter_in / 2
    for ax, when in zip(axes, times, strict=True):
        k = int(np.clip(np.searchsorted(t, when), 0, t.size - 1))
        for side in (-1, 1):
            ax.fill([side * R * ex, side * (R + 0.3) * ex, side * (R + 0.3) * ex,
                     side * (R + chamfer_in) * ex, side * R * ex],
                    [-1.2, -1.2, 0.0, 0.0, -chamfer_in], color="0.7")
        tip = np.array([tip_x_in[k], -depth_in[k]])
        axis = np.array([np.sin(tilt_rad[k]), np.cos(tilt_rad[k])])
        across = np.array([axis[1], -axis[0]])
        corners = [tip + r * across, tip + r * across + peg_length_in * axis,
                   tip - r * across + peg_length_in * axis, tip - r * across]
        xs = [c[0] * ex for c in corners]
        ys = [c[1] for c in corners]
        ax.fill(xs, ys, color="tab:orange", alpha=0.8)
        ax.set_title(f"t = {t[k]:.2f} s", fontsize=9)
        ax.set_xlim(-(R + 0.35) * ex, (R + 0.35) * ex)
        ax.set_ylim(-1.2, 1.2)
        ax.set_xticks([])
    axes[0].set_ylabel("height, in (lateral x10)")
    return fig


def plot_jamming_diagram(corners, fx_over_fz=(), m_over_rfz=(), labels=(),
                         title="Whitney's jamming diagram"):
    """The parallelogram (``corners``, (4, 2), from
    :func:`hydroservo.analysis.whitney.jamming_parallelogram`) and wrenches marked."""
    fig = new_figure(figsize=(6, 5))
    ax = fig.subplots()
    c = np.vstack([corners, corners[:1]])
    ax.plot(c[:, 0], c[:, 1], "k-", label="two-point and one-point lines")
    ax.fill(c[:, 0], c[:, 1], color="tab:green", alpha=0.15, label="slides in")
    for x, y, name in zip(fx_over_fz, m_over_rfz, labels, strict=True):
        ax.plot([x], [y], "o", label=name)
    ax.axhline(0, color="0.7", lw=0.5)
    ax.axvline(0, color="0.7", lw=0.5)
    ax.set_xlabel("F_x / F_z")
    ax.set_ylabel("M / (r F_z)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return fig
