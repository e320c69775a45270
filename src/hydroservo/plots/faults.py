"""The fault campaign's figures: one per dangerous fault, unprotected against protected."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .canvas import Result, new_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["plot_dangerous_faults"]


def plot_dangerous_faults(result: Result) -> list[Figure]:
    """For each fault that ends unsafe without protection: force, rate and valve current
    against time, and the force with protection.

    Parameters
    ----------
    result : Result
        A fault campaign's result (:mod:`hydroservo.experiments.fault_campaign`), or one
        read back from its JSON.

    Returns
    -------
    list of matplotlib.figure.Figure
    """
    m = result.metrics
    figs = []
    for name, trace in result.traces.items():
        fig = new_figure(figsize=(8.0, 6.0), layout="constrained")
        top, mid, low = fig.subplots(3, 1, sharex=True)
        top.plot(trace["t_s"], trace["force_lb"], label="unprotected")
        top.plot(trace["t_s"], trace["protected_force_lb"], label="protected")
        top.axhline(m["sensor_rating_lb"], color="tab:red", ls="--", label="sensor rating")
        top.axhline(m["force_limit_lb"], color="tab:orange", ls=":", label="force limit")
        top.set_ylabel("force [lbf]")
        top.legend(fontsize="small", ncol=2)
        mid.plot(trace["t_s"], trace["rate_rad_s"], color="tab:green")
        mid.set_ylabel("rate [rad/s]")
        low.plot(trace["t_s"], trace["valve_mA"], color="tab:purple")
        low.set_ylabel("valve current [mA]")
        low.set_xlabel("t [s]")
        for ax in (top, mid, low):
            ax.grid(True, alpha=0.3)
        fig.suptitle(f"Fault: {name}")
        figs.append(fig)
    return figs

