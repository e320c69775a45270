"""Figures of the gross-motion experiments, drawn from their metrics and traces."""

from __future__ import annotations

import math

import numpy as np

from ..analysis import rootlocus as rl
from ..design import rules
from ..design.tach_quality import POPEYE_BANDWIDTH_HZ
from ..model.strategy_loops import STRATEGIES, STRATEGY_LABELS
from ..thesis import (
    ANALYSIS_BANDWIDTH_HZ,
    ANALYSIS_PHASE90_HZ,
    ANALYSIS_ROLLOFF_DB_PER_DECADE,
    RIG_BANDWIDTH_HZ,
    RIG_PHASE90_HZ,
)
from .bode import bode_plot
from .canvas import Result, new_figure
from .rootlocus import root_locus_plot
from .time import mark_pressure_limit, time_traces_plot

__all__ = ["plot_gross_design", "plot_gross_step", "plot_gross_frequency",
           "plot_gross_strategies", "plot_tach_quality"]


def plot_gross_design(result: Result):
    """Root loci of the rate loop (TG) and the position loop (PG), gains marked."""
    m, tr = result.metrics, result.traces
    rate = rl.locus_from_columns(tr["rate_locus"], m["rate_loop_open_poles"],
                                 m["rate_loop_zeros"])
    pos = rl.locus_from_columns(tr["position_locus"], m["position_loop_open_poles"],
                                m["position_loop_zeros"])
    f1 = root_locus_plot(rate, marked_poles={f"TG = {m['TG']:.3g}": rl.as_complex(
                             m["rate_loop_closed_poles"])},
                         title="Rate loop root locus against TG (position loop open)",
                         xlim=(-800, 50), ylim=(-500, 500))
    f2 = root_locus_plot(pos, marked_poles={f"PG = {m['PG']:.3g}": rl.as_complex(
                             m["closed_loop_poles"])},
                         zeta_lines=rules.PG_ZETA_WINDOW,
                         title="Position loop root locus against PG (rate loop closed at TG)",
                         xlim=(-250, 20), ylim=(-150, 150))
    return [f1, f2]


def plot_gross_step(result: Result):
    """Command, position (exact and RK4), rate, pressure and current."""
    tr = result.traces["step"]
    if "P1_psi" not in tr:
        fig = time_traces_plot(tr, columns=[("thc_rad", "th_rad", "th_rk4_rad"),
                                            "th_dot_rad_s", "dP_psi", "i_mA"],
                               title="Step response of the position servo")
        mark_pressure_limit(fig, result.parameters.get("pressure_limit_psi"), 2,
                            float(np.max(np.abs(tr["dP_psi"]))))
        return [fig]
    # The nonlinear plant: its chambers, against the supply and the actuator's rating (no
    # ideal limit: the pressures come from the orifices and may pass both).
    fig = time_traces_plot(tr, columns=[("thc_rad", "th_rad", "th_rk4_rad"), "th_dot_rad_s",
                                        ("P1_psi", "P2_psi"), "i_mA"],
                           title="Step response of the position servo (nonlinear plant)")
    ax = fig.axes[2]
    for key, words, style in (("Ps", "supply", "--"), ("actuator_rating_psi", "rating", ":")):
        if result.parameters.get(key) is not None:
            ax.axhline(result.parameters[key], color="tab:red", ls=style, lw=1.0,
                       label=f"{words} {result.parameters[key]:.0f} psi")
    ax.set_ylabel("P1, P2 [psi]")
    ax.legend(fontsize="small")
    return [fig]


def plot_gross_frequency(result: Result):
    """Bode plot of th/thc with the bandwidth and -90 deg marked."""
    m, bode = result.metrics, result.traces["bode"]
    fig = bode_plot(bode["f_hz"], bode["mag"], np.radians(bode["phase_deg"]),
                    markers={"model bandwidth": m["bandwidth_hz"],
                             "model -90 deg": m["phase90_hz"]},
                    title="Closed-loop frequency response th/thc")
    ax_mag, ax_ph = fig.axes[:2]
    ax_mag.lines[0].set_label("model |th/thc|")
    ax_ph.lines[0].set_label("model phase")
    for freq, label, color, style in (
            (RIG_BANDWIDTH_HZ, "rig bandwidth", "k", "-"),
            (RIG_PHASE90_HZ, "rig -90 deg", "k", ":"),
            (ANALYSIS_BANDWIDTH_HZ, "thesis analysis bandwidth", "0.55", "-"),
            (ANALYSIS_PHASE90_HZ, "thesis analysis -90 deg", "0.55", ":")):
        for ax in (ax_mag, ax_ph):
            ax.axvline(freq, color=color, ls=style, lw=1.2,
                       label=f"{label}: {freq:g} Hz" if ax is ax_mag else None)
    ax_mag.axhline(-3.0, color="0.7", lw=0.8, label="-3 dB")
    ax_ph.axhline(-90.0, color="0.7", lw=0.8, label="-90 deg")
    ax_mag.legend(loc="lower left", fontsize="small")
    ax_ph.legend(loc="lower left", fontsize="small")
    return [fig, _slope_figure(bode["f_hz"], bode["mag_db"], m)]


def _slope_figure(f_hz, mag_db, m):
    """The local slope of the gain against frequency, the roll-off band shaded and the
    thesis's -20 dB/decade drawn: a roll-off figure depends on where it is read."""
    f = np.asarray(f_hz, dtype=float)
    slope = np.gradient(np.asarray(mag_db, dtype=float), np.log10(f))
    fig = new_figure(figsize=(8, 4), layout="constrained")
    ax = fig.subplots()
    ax.semilogx(f, slope, color="C0", label="model: local slope of |th/thc|")
    band = m.get("rolloff_range_hz")
    if band:
        ax.axvspan(*band, color="C0", alpha=0.12,
                   label=f"band of the summary rows: {band[0]:.3g} to {band[1]:.3g} Hz")
        octave = m.get("rolloff_octave_db_per_decade")
        if octave is not None and math.isfinite(octave):
            ax.plot([band[0], band[1]], [octave, octave], color="C0", lw=2.5,
                    label=f"model over the band: {octave:.3g} dB/decade")
    ax.axhline(ANALYSIS_ROLLOFF_DB_PER_DECADE, color="k", ls="--", lw=1.2,
               label=f"thesis, analysis and rig (3.4): {ANALYSIS_ROLLOFF_DB_PER_DECADE:g} "
                     "dB/decade")
    ax.axvline(RIG_BANDWIDTH_HZ, color="k", lw=0.8, ls=":",
               label=f"rig bandwidth: {RIG_BANDWIDTH_HZ:g} Hz")
    ax.set(xlabel="f [Hz]", ylabel="slope [dB/decade]",
           title="Roll-off: the slope of the gain against frequency")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower left", fontsize="small")
    return fig


def plot_gross_strategies(result: Result):
    """Step responses overlaid, and the closed-loop Bode magnitudes (and phases) overlaid."""
    step = result.traces["step"]
    fig_step = time_traces_plot(
        step, columns=[("thc_rad", *(f"th_{k}_rad" for k in STRATEGIES)),
                       tuple(f"dP_{k}_psi" for k in STRATEGIES)],
        title="Step response of the four gross-motion strategies")
    ax_th, ax_dp = fig_step.axes[:2]
    ax_th.lines[0].set(color="k", linestyle="--", linewidth=1.0, label="command thc")
    for k, key in enumerate(STRATEGIES):  # the same colour for a strategy on both axes
        for line in (ax_th.lines[k + 1], ax_dp.lines[k]):
            line.set(color=f"C{k}", label=STRATEGY_LABELS[key])
    ax_th.set_ylabel("th [rad]")
    ax_dp.set_ylabel("dP [psi]")
    ax_th.legend(loc="lower right", fontsize="small")
    ax_dp.legend(loc="upper right", fontsize="small")
    bode = result.traces["bode"]
    f = bode["f_hz"]
    first = STRATEGIES[0]
    fig_bode = bode_plot(f, 10 ** (bode[f"mag_db_{first}"] / 20),
                         np.radians(bode[f"phase_deg_{first}"]),
                         title="Closed-loop frequency response th/thc of the strategies")
    ax_mag, ax_ph = fig_bode.axes[:2]
    ax_mag.lines[0].set_label(STRATEGY_LABELS[first])
    for key in STRATEGIES[1:]:
        ax_mag.semilogx(f, bode[f"mag_db_{key}"], label=STRATEGY_LABELS[key])
        ax_ph.semilogx(f, bode[f"phase_deg_{key}"])
    ax_mag.axhline(-3.0, color="0.5", linestyle=":", linewidth=1.0)
    ax_mag.set_ylim(-40, 5)
    ax_mag.legend(loc="lower left", fontsize="small")
    return [fig_step, fig_bode]


def plot_tach_quality(result: Result):
    """Bandwidth and -90 deg frequency, wD and PG against wF (log axis), 10 Hz marked."""
    fig = time_traces_plot(result.traces["sweep"],
                           columns=[("bandwidth_hz", "phase90_hz"), "wD_rad_s", "PG_mA_rad"],
                           title="Tachometer quality: the loops re-designed for each tach lag")
    axes = fig.axes
    for ax in axes:
        ax.set_xscale("log")
        for line in ax.lines:
            line.set_marker("o")
    axes[0].lines[0].set_label("bandwidth (-3 dB)")
    axes[0].lines[1].set_label("-90 deg phase")
    axes[0].set_ylabel("frequency [Hz]")
    axes[0].axhline(POPEYE_BANDWIDTH_HZ, color="0.4", linestyle="--", linewidth=1.0,
                    label="POPEYE goal")
    wF_goal = result.metrics["wF_for_10hz_rad_s"]
    if math.isfinite(wF_goal):
        axes[0].axvline(wF_goal, color="0.4", linestyle=":", linewidth=1.0)
    axes[0].legend(loc="best", fontsize="small")
    return [fig]

