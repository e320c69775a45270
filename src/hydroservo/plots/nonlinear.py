"""Figures of the nonlinear plant's experiments, drawn from their metrics and traces."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..params import ATMOSPHERE_PSI
from ..thesis import RIG_BANDWIDTH_HZ, RIG_PHASE90_HZ
from .canvas import Result, new_figure

__all__ = ["amplitude_plot", "chamber_pressures_plot", "describing_function_plot",
           "force_traces_plot", "plot_amplitude_response", "plot_nonlinear_effects"]

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def amplitude_plot(amplitude_rad, bandwidth_hz, phase90_hz, linear_bandwidth_hz: float,
                   linear_phase90_hz: float, rig_hz: tuple[float, float] | None = None,
                   title: str | None = None) -> Figure:
    """Bandwidth and -90 deg frequency against command amplitude (log amplitude axis).

    Parameters
    ----------
    amplitude_rad, bandwidth_hz, phase90_hz : array_like
        One value per amplitude (NaN: not reached, or the run left the physical range).
    linear_bandwidth_hz, linear_phase90_hz : float
        The linear model's values, drawn as horizontal lines.
    rig_hz : (float, float), optional
        The rig's bandwidth and -90 deg frequency, a comparison (dotted).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    a = np.asarray(amplitude_rad, dtype=float)
    fig = new_figure(figsize=(7.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    ax.semilogx(a, np.asarray(bandwidth_hz, dtype=float), "o-", color="C0",
                label="bandwidth, nonlinear")
    ax.semilogx(a, np.asarray(phase90_hz, dtype=float), "s-", color="C1",
                label="-90 deg, nonlinear")
    ax.axhline(linear_bandwidth_hz, color="C0", ls="--", lw=1, label="bandwidth, linear")
    ax.axhline(linear_phase90_hz, color="C1", ls="--", lw=1, label="-90 deg, linear")
    if rig_hz is not None:
        ax.axhline(rig_hz[0], color="C0", ls=":", lw=1, label="bandwidth, rig")
        ax.axhline(rig_hz[1], color="C1", ls=":", lw=1, label="-90 deg, rig")
    ax.set_xlabel("command amplitude (rad)")
    ax.set_ylabel("frequency (Hz)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    if title:
        ax.set_title(title)
    return fig


def describing_function_plot(f_hz, amplitude_rad, mag_db, phase_deg, linear_f_hz,
                             linear_mag_db, linear_phase_deg, title: str | None = None
                             ) -> Figure:
    """First-harmonic gain and phase of th/thc, one curve per amplitude, linear dashed.

    Parameters
    ----------
    f_hz, amplitude_rad, mag_db, phase_deg : array_like
        Long format: one row per (amplitude, frequency).
    linear_f_hz, linear_mag_db, linear_phase_deg : array_like
        The linear model's response.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    f, a = np.asarray(f_hz, dtype=float), np.asarray(amplitude_rad, dtype=float)
    fig = new_figure(figsize=(7.0, 5.5), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    for amp in np.unique(a):
        sel = a == amp
        ax_m.semilogx(f[sel], np.asarray(mag_db)[sel], "o-", ms=3, label=f"{amp:g} rad")
        ax_p.semilogx(f[sel], np.asarray(phase_deg)[sel], "o-", ms=3)
    ax_m.semilogx(linear_f_hz, linear_mag_db, "k--", lw=1, label="linear")
    ax_p.semilogx(linear_f_hz, linear_phase_deg, "k--", lw=1)
    ax_m.set_ylabel("gain (dB)")
    ax_p.set_ylabel("phase (deg)")
    ax_p.set_xlabel("frequency (Hz)")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize="small")
    if title:
        ax_m.set_title(title)
    return fig


def force_traces_plot(traces: dict[str, dict[str, np.ndarray]], title: str | None = None
                      ) -> Figure:
    """Contact force against time, one curve per labelled trace (``t_s``, ``force_lb``)."""
    fig = new_figure(figsize=(7.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    for label, tr in traces.items():
        ax.plot(tr["t_s"], tr["force_lb"], lw=1, label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("contact force (lbf)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    if title:
        ax.set_title(title)
    return fig


def chamber_pressures_plot(traces: dict[str, dict[str, np.ndarray]], supply_psi: float,
                           rating_psi: float, vapour_psia: float, title: str | None = None
                           ) -> Figure:
    """The chamber pressures P1 (top) and P2 (bottom) against time, one curve per labelled
    trace (``t_s``, ``P1_psi``, ``P2_psi``, gauge); the supply, the actuator's rating and
    the vapour floor (``vapour_psia`` absolute) dashed."""
    fig = new_figure(figsize=(7.0, 5.5), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    for ax, name in zip(axes, ("P1", "P2"), strict=True):
        for label, tr in traces.items():
            ax.plot(tr["t_s"], tr[f"{name}_psi"], lw=1, label=label)
        for level, words, style in ((supply_psi, "supply", "--"), (rating_psi, "rating", ":"),
                                    (vapour_psia - ATMOSPHERE_PSI, "vapour floor", "-.")):
            ax.axhline(level, color="k", ls=style, lw=0.8, label=words)
        ax.set_ylabel(f"{name} (psi gauge)")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    axes[0].legend(fontsize="small", ncol=2)
    if title:
        axes[0].set_title(title)
    return fig


def plot_amplitude_response(result: Result):
    """Bandwidth and -90 deg against amplitude; the describing functions."""
    m, tr = result.metrics, result.traces
    f1 = amplitude_plot(m["amplitude_rad"], m["bandwidth_hz"], m["phase90_hz"],
                        m["linear_bandwidth_hz"], m["linear_phase90_hz"],
                        (RIG_BANDWIDTH_HZ, RIG_PHASE90_HZ),
                        title="Bandwidth and -90 deg against command amplitude")
    d, lin = tr["describing_function"], tr["linear"]
    f2 = describing_function_plot(d["f_hz"], d["amplitude_rad"], d["mag_db"], d["phase_deg"],
                                  lin["f_hz"], lin["mag_db"], lin["phase_deg"],
                                  title="First-harmonic response th/thc")
    return [f1, f2]


def plot_nonlinear_effects(result: Result):
    """The ringing at the pressure limit and the worn-seal contact, one curve per effect;
    the gross step's chamber pressures, one curve per case."""
    figs = []
    for run, title in (("ringing", "Passive collision held at the pressure limit"),
                       ("worn-contact", "Worn-seal set as printed (zH 0.9) in contact")):
        group = {k[len(run) + 1:]: v for k, v in result.traces.items()
                 if k.startswith(run + "_")}
        if group:
            figs.append(force_traces_plot(group, title=title))
    m = result.metrics
    group = {k[len("step_"):]: v for k, v in result.traces.items() if k.startswith("step_")}
    if group and "supply_psi" in m:
        figs.append(chamber_pressures_plot(
            group, m["supply_psi"], m["actuator_rating_psi"], m["vapour_pressure_psia"],
            title="The gross step's chambers: free air, none, and a relief"))
    return figs

