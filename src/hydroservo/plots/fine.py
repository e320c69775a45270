"""Figures of the fine-motion experiments, drawn from their metrics and traces."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..analysis import rootlocus as rl
from ..sim import scenarios
from .canvas import Result, new_figure
from .rootlocus import root_locus_plot
from .time import mark_pressure_limit, time_traces_plot

__all__ = ["plot_fine", "plot_contact_poles", "plot_sensor_stiffness", "plot_fg1_tradeoff",
           "plot_collision_safety"]

if TYPE_CHECKING:
    pass


def plot_fine(result: Result):
    """Position, rate, force and pressure against time, one figure per trace.

    Parameters
    ----------
    result : Result
        A run's result, or one read back from its JSON: its traces.

    Returns
    -------
    list of matplotlib.figure.Figure
    """
    figs = []
    limit = result.parameters.get("pressure_limit_psi")
    for name, tr in result.traces.items():
        fig = time_traces_plot(tr, columns=[("th_rad", "thc_rad"), "th_dot_rad_s",
                                            "force_lb", "dP_psi"],
                               title=f"{result.experiment}: {name}")
        mark_pressure_limit(fig, limit, 3, float(np.max(np.abs(tr["dP_psi"]))))
        figs.append(fig)
    return figs


def plot_contact_poles(result: Result):
    """Root loci against FG1 and FG, with the rules' and the set's gains marked.

    Parameters
    ----------
    result : Result
        A run's result, or one read back from its JSON: its metrics, traces and parameters.

    Returns
    -------
    list of matplotlib.figure.Figure
    """
    m, tr, p = result.metrics, result.traces, result.parameters
    f1 = root_locus_plot(rl.locus_from_columns(tr["fg1_locus"], m["fg1_loop_open_poles"],
                                               m["fg1_loop_zeros"]),
                         marked_poles={f"rule: FG1 = {m['FG1_rule']:.3g}":
                                       rl.as_complex(m["FG1_rule_poles"]),
                                       f"set: FG1 = {p['FG1']:.3g}":
                                       rl.as_complex(m["FG1_set_poles"])},
                         title="Root locus against FG1 (sensor in contact)",
                         xlim=(-400, 100), ylim=(-350, 350))
    f2 = root_locus_plot(rl.locus_from_columns(tr["fg_locus"], m["fg_loop_open_poles"],
                                               m["fg_loop_zeros"]),
                         marked_poles={f"rule: FG = {m['FG_rule']:.3g}":
                                       rl.as_complex(m["FG_rule_poles"]),
                                       f"set: FG = {p['FG']:.3g}":
                                       rl.as_complex(m["FG_set_poles"])},
                         title="Root locus against FG (9 states, in contact)",
                         xlim=(-300, 60), ylim=(-300, 300))
    return [f1, f2]


def plot_sensor_stiffness(result: Result):
    """Damping and resonance against KC; peak force and IAE against KC; the collisions.

    Parameters
    ----------
    result : Result
        A run's result, or one read back from its JSON: its metrics and traces.

    Returns
    -------
    list of matplotlib.figure.Figure
    """
    m = result.metrics
    kc = np.array(m["kc_lb_rad"], dtype=float)

    def marks(ax):
        if m["optimal_KC_lb_rad"] is not None and math.isfinite(m["optimal_KC_lb_rad"]):
            ax.axvline(m["optimal_KC_lb_rad"], color="tab:green", ls="--",
                       label="optimal KC (min IAE)")
        ax.axvline(m["set_KC_lb_rad"], color="gray", ls=":", label="the set's KC")
        ax.grid(True, which="both", alpha=0.3)

    f1 = new_figure(figsize=(8.0, 6.0), layout="constrained")
    a1, a2 = f1.subplots(2, 1, sharex=True)
    a1.semilogx(kc, m["min_damping_9state"], "o-", label="min damping (9-state loop)")
    a1.semilogx(kc, m["contact_mode_zeta"], "s--", label="contact mode")
    a1.axhline(0.0, color="k", lw=0.8)
    a1.set_ylabel("damping ratio")
    marks(a1)
    a1.legend(fontsize="small")
    a2.semilogx(kc, m["contact_mode_hz"], "s--", label="contact mode")
    a2.semilogx(kc, m["least_damped_hz"], "o-", label="least damped pair")
    a2.semilogx(kc, m["ringing_hz"], "^:", label="collision ringing")
    a2.set_ylabel("frequency [Hz]")
    a2.set_xlabel("sensor stiffness KC [lbf/rad]")
    marks(a2)
    a2.legend(fontsize="small")
    f1.suptitle("Contact resonance against sensor stiffness")

    f2 = new_figure(figsize=(8.0, 6.0), layout="constrained")
    b1, b2 = f2.subplots(2, 1, sharex=True)
    b1.semilogx(kc, m["peak_force_lb"], "o-", label="peak force")
    b1.semilogx(kc, m["final_force_lb"], "s--", label="final force")
    b1.set_ylabel("force [lbf]")
    marks(b1)
    b1.legend(fontsize="small")
    b2.semilogx(kc, m["iae_lb_s"], "o-", label="IAE of the force")
    b2.set_ylabel("IAE [lbf s]")
    b2.set_xlabel("sensor stiffness KC [lbf/rad]")
    marks(b2)
    b2.legend(fontsize="small")
    f2.suptitle("Collision force against sensor stiffness")
    return [f1, f2, *plot_fine(result)]


def plot_fg1_tradeoff(result: Result):
    """Damping and forces against FG1, and the collisions at its two ends.

    Parameters
    ----------
    result : Result
        A run's result, or one read back from its JSON: its metrics and traces.

    Returns
    -------
    list of matplotlib.figure.Figure
    """
    m = result.metrics
    fg1 = np.array(m["fg1_mA_lb"])
    fig = new_figure(figsize=(8.0, 7.5), layout="constrained")
    a1, a2, a3 = fig.subplots(3, 1, sharex=True)
    a1.plot(fg1, m["min_damping_9state"], "o-")
    a1.set_ylabel("min damping (9-state)")
    a2.plot(fg1, m["peak_force_lb"], "o-")
    a2.set_ylabel("peak force [lbf]")
    for key, style in (("final_force_lb", "s--"), ("plateau_force_lb", "^:"),
                       ("static_force_lb", "k-")):
        a3.plot(fg1, m[key], style, label=key.removesuffix("_lb").replace("_", " "))
    a3.set_ylabel("steady force [lbf]")
    a3.set_xlabel("FG1 [mA/lbf]")
    a3.legend(fontsize="small")
    for ax in (a1, a2, a3):
        ax.grid(True, alpha=0.3)
    fig.suptitle("FG1: contact damping against collision and steady force")
    return [fig, *plot_fine(result)]


def plot_collision_safety(result: Result):
    """Force against time for every failure scenario, frozen command above, lost below.

    Parameters
    ----------
    result : Result
        A run's result, or one read back from its JSON: its metrics and traces.

    Returns
    -------
    list of matplotlib.figure.Figure
    """
    m = result.metrics
    fig = new_figure(figsize=(8.0, 7.0), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    for ax, failure, title in zip(axes, scenarios.FAILURES, ("computer stops: command frozen",
                                                   "force reading lost: integrator drives "
                                                   "on"), strict=True):
        for name, trace in result.traces.items():
            if name.startswith(failure):
                ax.plot(trace["t_s"], trace["force_lb"],
                        label=name.removeprefix(failure + "_").replace("_", ", "))
        ax.axvline(m["fail_s"], color="k", ls=":", label="failure")
        ax.axhline(m["full_scale_lb"], color="tab:orange", ls="--", label="sensor full scale")
        ax.axhline(m["safety_load_lb"], color="tab:red", ls="--", label="safety-factor load")
        ax.axhline(m["pressure_limited_force_lb"], color="gray", ls="-.",
                   label="pressure-limited force")
        ax.set_ylabel("force [lbf]")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", ncol=2)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Collision safety when the computer fails")
    return [fig]

