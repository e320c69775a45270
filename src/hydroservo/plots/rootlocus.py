"""Root-locus and pole-zero drawings.

Drawing only: the data come from :mod:`hydroservo.analysis.rootlocus`. The functions draw on a
given `matplotlib.axes.Axes` or on a new `matplotlib.figure.Figure` (never pyplot's global
state, so they work headless) and return the figure. Axes are in rad/s.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from hydroservo.analysis.rootlocus import closed_loop_poles

from .canvas import new_figure

if TYPE_CHECKING:
    pass

__all__ = ["root_locus_plot", "pole_zero_plot"]


def _axes(ax):
    if ax is None:
        fig = new_figure(figsize=(6.4, 4.8), layout="constrained")
        return fig, fig.add_subplot()
    return ax.figure, ax


def _window(points):
    """Axis limits around the given points (and the origin), with a margin."""
    p = np.asarray(points, dtype=complex).reshape(-1)
    p = p[np.isfinite(p)]
    re = np.concatenate([p.real, [0.0]])
    xmin, xmax = float(re.min()), float(re.max())
    span = max(xmax - xmin, float(np.abs(p.imag).max()) if p.size else 0.0, 1e-12)
    if span <= 1e-12:
        span = 1.0
    pad = 0.15 * span
    ytop = max(1.2 * float(np.abs(p.imag).max()) if p.size else 0.0, 0.5 * span)
    return (xmin - pad, xmax + pad), (-ytop, ytop)


def _zeta_rays(ax, zetas, xlim, ylim):
    """Rays of constant damping ratio from the origin, labelled inside the window."""
    radius = 4.0 * float(np.hypot(max(abs(xlim[0]), abs(xlim[1])), ylim[1]))
    for zeta in np.atleast_1d(np.asarray(zetas, dtype=float)):
        if not 0.0 <= zeta <= 1.0:
            raise ValueError(f"damping-ratio lines need 0 <= zeta <= 1, not {zeta!r}")
        d = complex(-zeta, np.sqrt(1.0 - zeta * zeta))
        for ray in (d, d.conjugate()):
            ax.plot(
                [0.0, radius * ray.real],
                [0.0, radius * ray.imag],
                color="0.5",
                lw=0.8,
                ls=":",
                zorder=1,
            )
        # label where the upper ray leaves the window, pulled a little inside
        limits = []
        if d.imag > 0:
            limits.append(0.9 * ylim[1] / d.imag)
        if d.real < 0:
            limits.append(0.9 * abs(xlim[0]) / -d.real)
        r = min(limits)
        ax.annotate(
            f"ζ = {zeta:g}",
            (r * d.real, r * d.imag),
            color="0.35",
            fontsize=8,
            ha="center",
            va="bottom",
        )


def _draw_zeros(ax, z):
    """Open circles at the zeros (nothing when there are none)."""
    if z.size:
        ax.plot(z.real, z.imag, "o", mfc="none", mec="k", ms=8, mew=1.4, ls="none", zorder=4,
                label="zeros")


def _marked(marked_gains, gain_label, gain_format):
    if marked_gains is None:
        return []
    if isinstance(marked_gains, Mapping):
        return [(str(k), float(v)) for k, v in marked_gains.items()]
    gains = np.atleast_1d(np.asarray(marked_gains, dtype=float))
    return [(f"{gain_label} = {g:{gain_format}}", float(g)) for g in gains]


def _finish(ax, title, xlim, ylim, auto_xlim, auto_ylim):
    ax.axhline(0.0, color="0.8", lw=0.8, zorder=0)
    ax.axvline(0.0, color="0.8", lw=0.8, zorder=0)
    ax.set_xlim(*(auto_xlim if xlim is None else xlim))
    ax.set_ylim(*(auto_ylim if ylim is None else ylim))
    ax.set_xlabel("Real part (rad/s)")
    ax.set_ylabel("Imaginary part (rad/s)")
    if title is not None:
        ax.set_title(title)
    ax.grid(True, color="0.92", lw=0.6)
    ax.legend(loc="best", fontsize=8)


def root_locus_plot(
    data,
    marked_gains=None,
    ax=None,
    title=None,
    *,
    zeta_lines=None,
    gain_label="K",
    gain_format=".3g",
    xlim=None,
    ylim=None,
    marked_poles=None,
):
    """Draw a root locus: branches, open-loop poles (x), zeros (o) and marked gains.

    Parameters
    ----------
    data : hydroservo.analysis.rootlocus.RootLocusData
        From `hydroservo.analysis.rootlocus.root_locus_data`.
    marked_gains : sequence of float or mapping of str to float, optional
        Gains whose closed-loop poles are drawn as filled markers, one legend entry each:
        "``gain_label`` = value" for a sequence, the keys for a mapping. The poles are exact
        (`hydroservo.analysis.rootlocus.closed_loop_poles` on ``data.sys``), not read off
        the grid.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. Default: a new `matplotlib.figure.Figure`.
    title : str, optional
        Axes title.
    zeta_lines : float or sequence of float, optional
        Damping ratios (0 to 1) to draw as dotted rays from the origin, e.g. ``(0.7, 0.8)``.
    gain_label : str, optional
        Name of the gain in the legend (default "K"; "TG" gives "TG = 0.5").
    gain_format : str, optional
        Format spec of the gain value in the legend (default ".3g").
    xlim, ylim : (float, float), optional
        Axis limits, rad/s. Default: the open-loop poles, zeros and marked poles with a
        margin (branches running off toward the asymptotes are cut at the frame).
    marked_poles : mapping of str to array_like of complex, optional
        Closed-loop poles already computed, drawn as ``marked_gains`` draws its own (a
        saved result has no ``data.sys``).

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.

    Examples
    --------
    >>> import control as ct
    >>> from hydroservo.analysis.rootlocus import root_locus_data
    >>> data = root_locus_data(ct.tf([1], [1, 3, 2, 0]))
    >>> fig = root_locus_plot(data, marked_gains=[0.385, 6.0], zeta_lines=(0.7,))
    >>> [t.get_text() for t in fig.axes[0].get_legend().get_texts()][-2:]
    ['K = 0.385', 'K = 6']
    """
    marks = _marked(marked_gains, gain_label, gain_format)
    if marks and data.sys is None:
        raise ValueError("marked_gains needs data.sys (root_locus_data stores it)")
    marked = [(label, closed_loop_poles(data.sys, g)) for label, g in marks]
    marked += [(label, np.asarray(q, dtype=complex)) for label, q in (marked_poles or {}).items()]

    fig, ax = _axes(ax)
    loci = np.asarray(data.loci)
    for j in range(loci.shape[1]):
        branch = loci[:, j]
        ok = np.isfinite(branch)
        ax.plot(
            branch[ok].real,
            branch[ok].imag,
            color="C0",
            lw=1.2,
            zorder=2,
            label="root locus" if j == 0 else None,
        )
    p = np.asarray(data.open_loop_poles)
    z = np.asarray(data.zeros)
    ax.plot(
        p.real, p.imag, "x", color="k", ms=8, mew=1.6, ls="none", zorder=4, label="open-loop poles"
    )
    _draw_zeros(ax, z)
    for i, (label, poles) in enumerate(marked):
        ax.plot(
            poles.real, poles.imag, "o", color=f"C{i + 1}", ms=6, ls="none", zorder=5, label=label
        )

    every = [p, z] + [q for _, q in marked]
    auto_x, auto_y = _window(np.concatenate([np.asarray(a, dtype=complex) for a in every]))
    if zeta_lines is not None:
        _zeta_rays(
            ax, zeta_lines, auto_x if xlim is None else xlim, auto_y if ylim is None else ylim
        )
    _finish(ax, title, xlim, ylim, auto_x, auto_y)
    return fig


def pole_zero_plot(
    poles, zeros=None, ax=None, title=None, *, zeta_lines=None, label="poles", xlim=None, ylim=None
):
    """Draw poles (x) and zeros (o) in the s-plane.

    Parameters
    ----------
    poles : array_like of complex
        Poles, rad/s.
    zeros : array_like of complex, optional
        Zeros, rad/s.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. Default: a new `matplotlib.figure.Figure`.
    title : str, optional
        Axes title.
    zeta_lines : float or sequence of float, optional
        Damping ratios (0 to 1) to draw as dotted rays from the origin.
    label : str, optional
        Legend entry of the poles (default "poles").
    xlim, ylim : (float, float), optional
        Axis limits, rad/s. Default: the poles and zeros with a margin.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.

    Examples
    --------
    >>> fig = pole_zero_plot([-1 + 2j, -1 - 2j, -5], zeros=[-3], zeta_lines=0.5)
    >>> fig.axes[0].get_xlabel()
    'Real part (rad/s)'
    """
    p = np.asarray(poles, dtype=complex).reshape(-1)
    z = np.zeros(0, complex) if zeros is None else np.asarray(zeros, dtype=complex).reshape(-1)
    fig, ax = _axes(ax)
    ax.plot(p.real, p.imag, "x", color="k", ms=8, mew=1.6, ls="none", zorder=4, label=label)
    _draw_zeros(ax, z)
    auto_x, auto_y = _window(np.concatenate([p, z]))
    if zeta_lines is not None:
        _zeta_rays(
            ax, zeta_lines, auto_x if xlim is None else xlim, auto_y if ylim is None else ylim
        )
    _finish(ax, title, xlim, ylim, auto_x, auto_y)
    return fig
