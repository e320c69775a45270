"""Bode plots: magnitude (dB) and phase (deg) against log frequency in Hz."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from .canvas import new_figure

__all__ = ["bode_plot"]

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def bode_plot(f_hz: np.ndarray, mag: np.ndarray, phase_rad: np.ndarray,
              markers: Mapping[str, float] | None = None, title: str | None = None,
              ) -> Figure:
    """Magnitude and phase of a frequency response against frequency.

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz (positive, increasing).
    mag : array_like
        Magnitude as a ratio (not dB), e.g. ``abs(th / thc)``; drawn as ``20 log10(mag)``.
    phase_rad : array_like
        Phase, rad; unwrapped before drawing, so jumps of 2 pi do not show.
    markers : mapping of str to float, optional
        Label -> frequency in Hz, drawn as vertical lines on both axes and named with
        their frequency in the legend, e.g.
        ``{"bandwidth": 4.1, "-90 deg": 3.2}``. NaN or None values are skipped.
    title : str, optional
        The figure title.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If the arrays differ in length or a frequency is not positive.
    """
    f = np.asarray(f_hz, dtype=float)
    m = np.asarray(mag, dtype=float)
    ph = np.asarray(phase_rad, dtype=float)
    if not (f.shape == m.shape == ph.shape) or f.ndim != 1:
        raise ValueError(f"bode_plot: f_hz, mag and phase_rad must be 1-D of one length, got "
                         f"{f.shape}, {m.shape}, {ph.shape}")
    if np.any(f <= 0):
        raise ValueError("bode_plot: frequencies must be positive (log axis)")
    with np.errstate(divide="ignore"):
        mag_db = 20.0 * np.log10(m)
    phase_deg = np.degrees(np.unwrap(ph))

    fig = new_figure(figsize=(8.0, 6.0), layout="constrained")
    ax_mag, ax_ph = fig.subplots(2, 1, sharex=True)
    ax_mag.semilogx(f, mag_db)
    ax_mag.set_ylabel("magnitude [dB]")
    ax_ph.semilogx(f, phase_deg)
    ax_ph.set_ylabel("phase [deg]")
    ax_ph.set_xlabel("frequency [Hz]")
    for ax in (ax_mag, ax_ph):
        ax.grid(True, which="both", alpha=0.3)
    if len(f) > 1:
        ax_ph.set_xlim(float(f.min()), float(f.max()))

    colors = ("C1", "C2", "C3", "C4", "C5", "C6")
    drawn = 0
    for label, freq in (markers or {}).items():
        if freq is None or not math.isfinite(float(freq)):
            continue
        color = colors[drawn % len(colors)]
        drawn += 1
        ax_mag.axvline(float(freq), color=color, linestyle="--", linewidth=1.0,
                       label=f"{label}: {float(freq):.3g} Hz")
        ax_ph.axvline(float(freq), color=color, linestyle="--", linewidth=1.0)
    if drawn:
        ax_mag.legend(loc="lower left", fontsize="small")
    if title:
        fig.suptitle(title)
    return fig
