"""The likelihood curve of a calibration, and its surface over several unknowns, drawn
from their arrays."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .canvas import new_figure

__all__ = ["plot_likelihood", "plot_likelihood_surface"]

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


def plot_likelihood_surface(names, axes, log_likelihood, estimate, threshold: float,
                            title: str = "") -> Figure:
    """The profile log-likelihood over each pair of free parameters, with the confidence
    region (``2 (l_max - l) <= threshold``) outlined and the estimate marked.

    Parameters
    ----------
    names : sequence of str
        The free parameters (two or more).
    axes : sequence of array_like
        Each one's scanned values.
    log_likelihood : array_like
        One axis per name (-inf: impossible or inadmissible, left blank).
    estimate : mapping of str to float
    threshold : float
        The region's bound on ``2 (l_max - l)``.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = list(names)
    ll = np.asarray(log_likelihood, dtype=float)
    top = float(np.max(ll))
    pairs = [(i, j) for i in range(len(names)) for j in range(i + 1, len(names))]
    fig = new_figure(figsize=(4.2 * len(pairs), 3.8), layout="constrained")
    panels = np.atleast_1d(fig.subplots(1, len(pairs)))
    floor = -1.5 * threshold  # the colour scale's floor: the region is its top two thirds
    for ax, (i, j) in zip(panels, pairs, strict=True):
        drop = tuple(k for k in range(len(names)) if k not in (i, j))
        prof = ll.max(axis=drop) if drop else ll
        rel = np.where(np.isfinite(prof), np.maximum(prof - top, floor), np.nan)
        x, y = np.asarray(axes[i], dtype=float), np.asarray(axes[j], dtype=float)
        mesh = ax.pcolormesh(np.arange(x.size), np.arange(y.size), rel.T, shading="nearest",
                             vmin=floor, vmax=0.0, cmap="viridis")
        inside = np.where(np.isfinite(prof), 2.0 * (top - prof) <= threshold, False)
        for a, b in np.argwhere(inside):
            ax.add_patch(_cell(a, b))
        bad = ~np.isfinite(prof)
        for a, b in np.argwhere(bad):
            ax.plot(a, b, "x", color="0.6", ms=4)
        ax.plot(list(x).index(estimate[names[i]]), list(y).index(estimate[names[j]]), "*",
                color="C3", ms=12, label="estimate")
        ax.set_xticks(np.arange(x.size), [f"{v:.4g}" for v in x], rotation=90, fontsize=7)
        ax.set_yticks(np.arange(y.size), [f"{v:.4g}" for v in y], fontsize=7)
        ax.set_xlabel(names[i])
        ax.set_ylabel(names[j])
        fig.colorbar(mesh, ax=ax, label="profile log-likelihood - max")
    panels[0].legend(fontsize=7, loc="upper right",
                     title="outlined: region; x: impossible or inadmissible", title_fontsize=7)
    fig.suptitle(title or f"calibration of {', '.join(names)}")
    return fig


def _cell(a: int, b: int):
    """The outline of one grid cell of the confidence region."""
    from matplotlib.patches import Rectangle

    return Rectangle((a - 0.5, b - 0.5), 1.0, 1.0, fill=False, edgecolor="white", lw=1.2)
