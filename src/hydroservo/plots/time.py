"""Time traces: stacked subplots sharing the time axis.

Trace columns carry their unit in the name (``th_rad``, ``force_lb``, ``dP_psi``,
``w_rad_s``); :func:`label_from_name` turns that into an axis label (``th [rad]``,
``w [rad/s]``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from .canvas import new_figure

__all__ = ["UNIT_TOKENS", "label_from_name", "time_traces_plot", "mark_pressure_limit"]

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: Unit suffixes of column names and how they are printed.
UNIT_TOKENS = {
    "s": "s", "ms": "ms", "us": "µs", "hz": "Hz", "Hz": "Hz",
    "rad": "rad", "deg": "deg", "mrad": "mrad",
    "in": "in", "inch": "in", "mm": "mm", "m": "m", "in3": "in³",
    "lb": "lb", "lbf": "lbf", "N": "N", "inlb": "in·lb", "lbin": "lb·in", "Nm": "N·m",
    "psi": "psi", "MPa": "MPa", "bar": "bar",
    "mA": "mA", "A": "A", "V": "V", "mV": "mV",
    "db": "dB", "dB": "dB", "pct": "%", "counts": "counts", "lsb": "LSB", "LSB": "LSB",
}


def label_from_name(name: str) -> str:
    """An axis label from a column name that ends with its unit.

    Parameters
    ----------
    name : str
        ``quantity_unit``: ``th_rad`` -> ``th [rad]``. Two trailing unit tokens read as a
        quotient (``w_rad_s`` -> ``w [rad/s]``, ``q_in3_s`` -> ``q [in³/s]``), as does
        ``a_per_b`` (``rate_rad_per_s``). A name whose last part is not a known unit
        (:data:`UNIT_TOKENS`) is returned as is.

    Returns
    -------
    str

    Examples
    --------
    >>> label_from_name("dP_psi"), label_from_name("w_rad_s"), label_from_name("mode")
    ('dP [psi]', 'w [rad/s]', 'mode')
    """
    parts = name.split("_")
    if len(parts) >= 4 and parts[-2] == "per" and parts[-3] in UNIT_TOKENS \
            and parts[-1] in UNIT_TOKENS:
        unit = f"{UNIT_TOKENS[parts[-3]]}/{UNIT_TOKENS[parts[-1]]}"
        return f"{'_'.join(parts[:-3])} [{unit}]"
    if len(parts) >= 3 and parts[-2] in UNIT_TOKENS and parts[-1] in UNIT_TOKENS:
        unit = f"{UNIT_TOKENS[parts[-2]]}/{UNIT_TOKENS[parts[-1]]}"
        return f"{'_'.join(parts[:-2])} [{unit}]"
    if len(parts) >= 2 and parts[-1] in UNIT_TOKENS:
        return f"{'_'.join(parts[:-1])} [{UNIT_TOKENS[parts[-1]]}]"
    return name


def _quantity(name: str) -> str:
    label = label_from_name(name)
    return label.split(" [")[0] if label != name else name


def time_traces_plot(trace: Mapping[str, np.ndarray],
                     columns: Sequence[str | Sequence[str]] | None = None,
                     title: str | None = None, units_from_names: bool = True) -> Figure:
    """Stacked plots of a trace's columns against time, one axis per column.

    Parameters
    ----------
    trace : mapping of str to ndarray
        Columns of equal length; time is ``t_s`` (else the first column).
    columns : sequence, optional
        The columns to draw, top to bottom (default: all but time). An entry that is a
        list or tuple of names draws those columns on one axis, with a legend (a command
        and its response, say).
    title : str, optional
        The figure title.
    units_from_names : bool, optional
        Label axes ``th [rad]`` from ``th_rad`` (:func:`label_from_name`); otherwise
        with the raw names.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    KeyError
        If a requested column is not in the trace.
    ValueError
        If there is nothing to draw.
    """
    time_key = "t_s" if "t_s" in trace else next(iter(trace))
    t = np.asarray(trace[time_key])
    if columns is None:
        columns = [name for name in trace if name != time_key]
    groups = [[c] if isinstance(c, str) else list(c) for c in columns]
    if not groups:
        raise ValueError("time_traces_plot: no columns to draw besides time")
    for group in groups:
        for name in group:
            if name not in trace:
                raise KeyError(f"column {name!r} not in trace (columns: {', '.join(trace)})")

    label = label_from_name if units_from_names else str
    fig = new_figure(figsize=(8.0, 1.2 + 1.9 * len(groups)), layout="constrained")
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    for ax, group in zip(axes, groups, strict=True):
        for name in group:
            ax.plot(t, np.asarray(trace[name]),
                    label=_quantity(name) if units_from_names else name)
        ax.set_ylabel(label(group[0]))
        ax.legend(loc="best", fontsize="small")  # every trace named, even alone
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel(label(time_key))
    if len(t) > 1 and t[-1] > t[0]:
        axes[-1].set_xlim(float(t[0]), float(t[-1]))
    if title:
        fig.suptitle(title)
    return fig


def mark_pressure_limit(fig: Figure, limit_psi: float | None, column_axis: int,
                        peak_psi: float | None = None) -> None:
    """Draw the rig's pressure limit (dashed, both signs) on a pressure axis, and say so
    when the trace goes beyond it.

    Parameters
    ----------
    fig : Figure
        From :func:`time_traces_plot`.
    limit_psi : float or None
        The supply / relief pressure; None draws nothing.
    column_axis : int
        The index of the pressure axis in ``fig.axes``.
    peak_psi : float, optional
        The trace's peak |dP|: beyond the limit, the axis says by how many times.
    """
    if limit_psi is None:
        return
    ax = fig.axes[column_axis]
    ax.axhline(limit_psi, color="tab:red", ls="--", lw=1.0,
               label=f"rig limit ±{limit_psi:.0f} psi")
    ax.axhline(-limit_psi, color="tab:red", ls="--", lw=1.0)
    if peak_psi is not None and peak_psi > limit_psi:
        ax.text(0.99, 0.04, f"peak {peak_psi:,.0f} psi = {peak_psi / limit_psi:.1f} × the "
                f"{limit_psi:.0f} psi limit: beyond the rig (linear model)",
                transform=ax.transAxes, ha="right", va="bottom", color="tab:red",
                fontsize="small", weight="bold")
    ax.legend(loc="best", fontsize="small")
