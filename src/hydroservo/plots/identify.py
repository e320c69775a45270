"""Figures of identification: measured against fitted with residuals, the residuals'
correlations against the white-noise bound, the impulse test, the single-parameter fits
to the rig's frequency response. Arrays in, figures out."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from .canvas import Result, new_figure
from .time import label_from_name

__all__ = ["fit_plot", "plot_hydraulic_impulse", "residual_plot", "scan_plot",
           "plot_rig_frequency_fit"]

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def fit_plot(t: np.ndarray, measured: Mapping[str, np.ndarray],
             fitted: Mapping[str, np.ndarray], title: str = "Measured and fitted") -> Figure:
    """Each output measured (dots) and fitted (line), with its residual beneath.

    Parameters
    ----------
    t : np.ndarray
        Time, s.
    measured, fitted : mapping of str to np.ndarray
        Column name (with its unit) -> values, the same keys.
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = list(measured)
    fig = new_figure(figsize=(8, 2.6 * len(names) + 0.8), layout="constrained")
    axes = fig.subplots(2 * len(names), 1, sharex=True,
                        gridspec_kw={"height_ratios": [3, 1] * len(names)})
    for k, name in enumerate(names):
        top, bottom = axes[2 * k], axes[2 * k + 1]
        top.plot(t, measured[name], ".", ms=2, color="0.5", label="measured")
        top.plot(t, fitted[name], "-", lw=1.2, color="C0", label="fitted")
        top.set_ylabel(label_from_name(name))
        top.legend(loc="upper right", fontsize=8)
        bottom.plot(t, np.asarray(measured[name]) - np.asarray(fitted[name]), lw=0.8,
                    color="C3")
        bottom.axhline(0.0, color="k", lw=0.5)
        bottom.set_ylabel("residual")
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(title)
    return fig


def residual_plot(autocorrelation: Mapping[str, np.ndarray],
                  cross_correlation: Mapping[str, Mapping[str, np.ndarray]], bound: float,
                  white: Mapping[str, bool] | None = None,
                  title: str = "Residual test") -> Figure:
    """Each output's residual autocorrelation (lags 1..M) and cross-correlation with each
    input (lags 0..M), the white-noise bound shaded.

    Parameters
    ----------
    autocorrelation : mapping of str to np.ndarray
        Output column -> ``(M,)``, lags 1 to M.
    cross_correlation : mapping of str to mapping of str to np.ndarray
        Output column -> input column -> ``(M + 1,)``, lags 0 to M (may be empty).
    bound : float
        White noise stays within ``+-bound``.
    white : mapping of str to bool, optional
        Each output's verdict, for its panel's title.
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = list(autocorrelation)
    fig = new_figure(figsize=(9, 2.4 * len(names) + 0.8), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(names), 2, sharey=True, squeeze=False))
    for k, name in enumerate(names):
        left, right = axes[k]
        acf = np.asarray(autocorrelation[name])
        lags = np.arange(1, acf.size + 1)
        verdict = "" if white is None else (" (white)" if white[name] else " (NOT white)")
        left.stem(lags, acf, basefmt="k-")
        left.set_title(f"{name}: autocorrelation{verdict}", fontsize=9)
        left.set_ylabel("correlation")
        for j, (inp, ccf) in enumerate(cross_correlation.get(name, {}).items()):
            ccf = np.asarray(ccf)
            right.plot(np.arange(ccf.size), ccf, "o-", ms=3, lw=0.8, color=f"C{j}",
                       label=inp)
        if cross_correlation.get(name):
            right.legend(loc="upper right", fontsize=8)
        right.set_title(f"{name}: cross-correlation with the inputs", fontsize=9)
        for ax in (left, right):
            ax.axhspan(-bound, bound, color="0.88", zorder=0)
            ax.axhline(0.0, color="k", lw=0.5)
    axes[-1, 0].set_xlabel("lag [samples]")
    axes[-1, 1].set_xlabel("lag [samples] (the input before the residual)")
    fig.suptitle(f"{title}; shaded: white noise stays within +-{bound:.3g}", fontsize=10)
    return fig


def plot_hydraulic_impulse(result: Result) -> list[Figure]:
    """The impulse record against the least-squares fit; bandwidth against reading error."""
    m, tr = result.metrics, result.traces
    imp = tr["impulse"]
    f1 = fit_plot(imp["t_s"], {"tach_rad_s": imp["tach_rad_s"]},
                  {"tach_rad_s": imp["tach_fit_rad_s"]},
                  title=f"Valve-current impulse, tachometer record\nleast squares: wH "
                        f"{m['ls_wH_rad_s']:.3g} rad/s, zH {m['ls_zH']:.3g}; by eye: wH "
                        f"{m['eye_wH_rad_s']:.3g} rad/s, zH {m['eye_zH']:.3g}")
    rd = tr["reading"]
    f2 = new_figure(figsize=(7, 4), layout="constrained")
    ax = f2.subplots()
    ax.plot(rd["error_pct"], rd["bandwidth_decrement_hz"], "o-", label="decrement misread")
    ax.plot(rd["error_pct"], rd["bandwidth_period_hz"], "s-", label="period misread")
    ax.axhline(m["bandwidth_hz"], color="k", ls=":", lw=1, label="the set's own")
    ax.set_xlabel("reading error [%]")
    ax.set_ylabel("closed-loop bandwidth [Hz]")
    ax.set_title("Bandwidth predicted from a misread strip chart (gains held)")
    ax.legend(fontsize=8)
    return [f1, f2]


def scan_plot(ratio: np.ndarray, curves: Mapping[str, tuple[np.ndarray, np.ndarray]],
              targets: Sequence[float], fitted: Mapping[str, float],
              plausible_rel: float | None = None) -> Figure:
    """Bandwidth and -90 deg frequency against each parameter's ratio to its set value.

    Parameters
    ----------
    ratio : np.ndarray
        Value over the set's value.
    curves : mapping of str to (bandwidth_hz, phase90_hz)
    targets : (bandwidth_hz, phase90_hz)
        The measured pair, drawn dashed.
    fitted : mapping of str to float
        Each parameter's fitted ratio, marked.
    plausible_rel : float, optional
        The plausible band ``1 +- plausible_rel``, shaded.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = new_figure(figsize=(8, 6), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    for k, (name, (bw, f90)) in enumerate(curves.items()):
        color = f"C{k}"
        for ax, y in zip(axes, (bw, f90), strict=True):
            ax.semilogx(ratio, y, color=color, label=name)
            if name in fitted:
                ax.semilogx([fitted[name]], [np.interp(np.log(fitted[name]), np.log(ratio),
                                                       y)], "o", color=color)
    for ax, target, label in zip(axes, targets, ("bandwidth [Hz]", "-90 deg at [Hz]"),
                                 strict=True):
        ax.axhline(target, color="k", ls="--", lw=1, label="rig")
        if plausible_rel is not None:
            ax.axvspan(1 - plausible_rel, 1 + plausible_rel, color="0.9", zorder=0)
        ax.set_ylabel(label)
    axes[0].legend(fontsize=8, ncol=3)
    axes[1].set_xlabel("parameter / its value in the set (shaded: plausible)")
    axes[0].set_title("One parameter at a time against the rig's frequency response")
    return fig


def plot_rig_frequency_fit(result: Result) -> list[Figure]:
    """The scan of each candidate with its fitted value and the rig's two numbers."""
    m, scan = result.metrics, result.traces["scan"]
    names = [c[:-len("_bandwidth_hz")] for c in scan if c.endswith("_bandwidth_hz")]
    curves = {n: (scan[f"{n}_bandwidth_hz"], scan[f"{n}_phase90_hz"]) for n in names}
    fitted = {n: m[f"{n}_ratio"] for n in names if f"{n}_ratio" in m}
    return [scan_plot(scan["ratio"], curves, (m["rig_bandwidth_hz"], m["rig_phase90_hz"]),
                      fitted, m.get("plausible_rel"))]

