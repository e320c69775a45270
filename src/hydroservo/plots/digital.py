"""Figures of the digital-computer experiments, drawn from their metrics and traces only
(so a result read back from its JSON, with NaN as null, draws the same)."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from ..experiments.registry import ExperimentResult
from .time import time_traces_plot


def _floats(values) -> np.ndarray:
    """A metric's list as floats (a JSON null, NaN saved, back to NaN)."""
    return np.array([math.nan if v is None else v for v in values], dtype=float)


def plot_rig(result: ExperimentResult):
    """Force, and position command against arm angle, against time."""
    return [time_traces_plot(tr, columns=["force_lb", ("thc_rad", "th_rad")],
                             title=f"digital rig: {name}")
            for name, tr in result.traces.items()]


def plot_limit_cycle_map(result: ExperimentResult):
    """The limit-cycle map with the rule's boundary and runs A-E."""
    m = result.metrics
    rates = np.array(m["rates_rad_s"], dtype=float)
    fgs = np.array(m["fg_values"], dtype=float)
    frac = np.array(m["limit_cycle_fraction"], dtype=float)
    fig = Figure(figsize=(8.0, 5.5), layout="constrained")
    ax = fig.subplots()

    def edges(v, log):
        v = np.log(v) if log else np.asarray(v, float)
        if len(v) == 1:
            e = np.array([v[0] - 0.5, v[0] + 0.5]) if not log else np.array([v[0] - 0.35,
                                                                              v[0] + 0.35])
        else:
            mid = 0.5 * (v[1:] + v[:-1])
            e = np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])
        return np.exp(e) if log else e

    order = np.argsort(fgs)
    mesh = ax.pcolormesh(edges(rates, False), edges(fgs[order], True), frac[:, order].T,
                         vmin=0.0, vmax=1.0, cmap="magma_r", shading="flat")
    fig.colorbar(mesh, ax=ax, label="share of barrier placements that limit-cycle")
    ax.set_yscale("log")
    ax.axhline(m["rule_boundary_fg"], color="tab:blue", ls="--",
               label=f"rule: dthF = 2 LSB (FG {m['rule_boundary_fg']:.3g})")
    for c in m["calibration"]:
        agree = c["simulated"] == c["observed"]
        ax.scatter([c["rate"]], [c["FG"]], marker="X" if c["observed"] else "o", s=140,
                   facecolor="tab:green" if agree else "tab:red", edgecolor="white", zorder=3)
        ax.annotate(c["run"], (c["rate"], c["FG"]), textcoords="offset points", xytext=(8, 6),
                    color="tab:blue", fontsize=11, weight="bold")
    ax.scatter([], [], marker="X", c="gray", label="run: limit cycle observed")
    ax.scatter([], [], marker="o", c="gray", label="run: none observed")
    ax.scatter([], [], marker="s", c="tab:green", label="simulation agrees")
    ax.scatter([], [], marker="s", c="tab:red", label="simulation disagrees")
    ax.set_xlabel("commanded rate [rad/s]")
    ax.set_ylabel("FG [rad/(s lbf)]")
    ax.set_title("Limit cycles against a barrier, FEEL in the loop")
    ax.legend(loc="lower center", fontsize="small", framealpha=0.8)
    return [fig]


def plot_update_rate_stability(result: ExperimentResult):
    """The stability limits against update rate."""
    m = result.metrics
    fig = Figure(figsize=(7.5, 4.5), layout="constrained")
    ax = fig.subplots()
    rates = _floats(m["update_rates_hz"])
    ax.loglog(rates, _floats(m["fg_limit_continuous"]), "o-",
              label="continuous model (update lag)")
    ax.loglog(rates, _floats(m["fg_limit_sampled_linear"]), "^-.",
              label="sampled-data linear (ZOH, no quantisation)")
    ax.loglog(rates, _floats(m["fg_limit_digital"]), "s--",
              label="digital simulation (FEEL, ZOH)")
    ax.set_xlabel("update rate [updates/s]")
    ax.set_ylabel("largest stable FG [rad/(s lbf)]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title("Stability against computer update rate")
    return [fig]


#: Experiment name -> figure function.
FIGURES = {"rig-collision": plot_rig, "rig-load": plot_rig,
           "limit-cycle-map": plot_limit_cycle_map,
           "update-rate-stability": plot_update_rate_stability}
