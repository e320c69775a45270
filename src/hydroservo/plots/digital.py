"""Figures of the digital-computer experiments, drawn from their metrics and traces only
(so a result read back from its JSON, with NaN as null, draws the same)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .canvas import Result, new_figure
from .time import time_traces_plot

__all__ = ["plot_rig", "plot_limit_cycle_map", "plot_update_rate_stability",
           "plot_software_loop_stability"]

if TYPE_CHECKING:
    pass


def _floats(values) -> np.ndarray:
    """A metric's list as floats (a JSON null, NaN saved, back to NaN)."""
    return np.array([math.nan if v is None else v for v in values], dtype=float)


def plot_rig(result: Result):
    """Force, and position command against arm angle, against time."""
    return [time_traces_plot(tr, columns=["force_lb", ("thc_rad", "th_rad")],
                             title=f"digital rig: {name}")
            for name, tr in result.traces.items()]


def plot_limit_cycle_map(result: Result):
    """The limit-cycle map with the rule's boundary and runs A-E."""
    m = result.metrics
    rates = np.array(m["rates_rad_s"], dtype=float)
    fgs = np.array(m["fg_values"], dtype=float)
    frac = np.array(m["limit_cycle_fraction"], dtype=float)
    fig = new_figure(figsize=(8.0, 5.5), layout="constrained")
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


def plot_update_rate_stability(result: Result):
    """The stability limits against update rate."""
    m = result.metrics
    fig = new_figure(figsize=(7.5, 4.5), layout="constrained")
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


def plot_software_loop_stability(result: Result):
    """The largest stable PG and TG factors and the bandwidth of the all-software servo
    against the update rate, sampled-data (solid) and through the engine (dashed), the
    analog loops dotted, and the update rate that matches the analog bandwidth."""
    m = result.metrics
    rates = _floats(m["update_rates_hz"])
    fig = new_figure(figsize=(7.5, 7.0), layout="constrained")
    gains, speed = fig.subplots(2, 1, sharex=True)
    for gain, color in (("pg", "tab:blue"), ("tg", "tab:orange")):
        name = gain.upper()
        gains.semilogx(rates, _floats(m[f"{gain}_factor_sampled"]), "o-", color=color,
                       label=f"{name}: sampled-data (exact ZOH, no quantisation)")
        gains.semilogx(rates, _floats(m[f"{gain}_factor_engine"]), "s--", color=color,
                       mfc="white", label=f"{name}: engine (FEEL2, steps of x1.12)")
        gains.axhline(m[f"{gain}_factor_analog"], color=color, ls=":",
                      label=f"{name}: analog loops ({m[f'{gain}_factor_analog']:.3g})")
    gains.set_ylabel("largest stable factor\n(of the set's gain)")
    gains.set_ylim(bottom=0.0)
    gains.grid(True, which="both", alpha=0.3)
    gains.legend(fontsize="small", ncol=2, loc="lower right")
    gains.set_title("All loops in software: stability and bandwidth against update rate")
    analog = m["bandwidth_analog_hz"]
    speed.semilogx(rates, _floats(m["bandwidth_software_hz"]), "o-", color="tab:green",
                   label="software servo (sampled-data)")
    speed.axhline(analog, color="tab:green", ls=":", label=f"analog loops ({analog:.4g} Hz)")
    tol = result.settings.get("match_tolerance")
    if tol is not None:
        speed.axhspan(analog * (1 - tol), analog * (1 + tol), color="tab:green", alpha=0.1,
                      label=f"within {100 * tol:g} % of the analog")
    need = m.get("update_rate_to_match_analog_hz")
    if need is not None and math.isfinite(need):
        speed.axvline(need, color="tab:red", ls="--",
                      label=f"matches the analog from {need:.4g} updates/s")
    speed.set_xticks(rates, [f"{r:g}" for r in rates])
    speed.minorticks_off()
    speed.set_xlabel("update rate [updates/s]")
    speed.set_ylabel("bandwidth (-3 dB of th/thc) [Hz]")
    speed.grid(True, which="both", alpha=0.3)
    speed.legend(fontsize="small")
    return [fig]

