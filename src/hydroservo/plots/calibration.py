"""The likelihood curve of a calibration, drawn from its arrays."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .canvas import new_figure

__all__ = ["plot_likelihood"]

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def plot_likelihood(values, log_likelihood, estimate: float, interval: tuple[float, float],
                    name: str, threshold: float, title: str = "") -> Figure:
    """Relative log-likelihood against the free parameter, with the estimate and interval.

    Parameters
    ----------
    values, log_likelihood : array_like
        The scan; -inf (impossible or inadmissible) is drawn as a marker on the floor.
    estimate : float
    interval : (float, float)
    name : str
        The parameter's name, for the axis.
    threshold : float
        The interval's bound on ``2 (l_max - l)``; drawn at ``-threshold / 2``.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    v = np.asarray(values, dtype=float)
    ll = np.asarray(log_likelihood, dtype=float)
    rel = ll - np.max(ll)
    finite = np.isfinite(rel)
    floor = min(float(rel[finite].min()) if finite.any() else 0.0, -threshold) - 1.0
    fig = new_figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.subplots()
    ax.plot(v[finite], rel[finite], "o-", ms=3, label="log-likelihood - max")
    if (~finite).any():
        ax.plot(v[~finite], np.full((~finite).sum(), floor), "x", color="0.5",
                label="impossible or inadmissible")
    ax.axhline(-threshold / 2, color="0.4", ls="--", lw=0.8, label="interval bound")
    ax.axvspan(interval[0], interval[1], color="C1", alpha=0.15, label="interval")
    ax.axvline(estimate, color="C3", lw=1.0, label=f"estimate {estimate:.4g}")
    ax.set_xlabel(name)
    ax.set_ylabel("relative log-likelihood")
    ax.set_ylim(floor - 0.5, 0.5)
    ax.set_title(title or f"calibration of {name}")
    ax.legend(fontsize=8, loc="upper right")
    return fig
