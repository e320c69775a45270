"""What the commands that make a parameter set print: ``identify`` (estimates and their
intervals), ``calibrate`` (the runs used, the estimate and its interval) and ``retune``
(the gains and the closed-loop poles before and after).
"""

from __future__ import annotations

import numpy as np
from rich.table import Table
from rich.text import Text

from .analysis.poles import pole_text
from .terminal import console

__all__ = ["print_calibration", "print_identification", "print_retune"]


def print_identification(fit) -> None:
    """Print an identification: each estimate with its 95 % intervals and unit, the
    residuals, the cost and conditioning, and the correlations of the estimates.

    Parameters
    ----------
    fit : hydroservo.analysis.identify.Identification
    """
    out = console()
    boot = fit.ci95_bootstrap is not None
    table = Table("name", "value", "95 % low", "95 % high", *(["boot low", "boot high"]
                                                               if boot else []), "unit",
                  title=f"identified from {fit.record.source} ({fit.record.n_samples} "
                        "samples)", title_justify="left")
    for k, name in enumerate(fit.names):
        extra = [f"{x:.5g}" for x in fit.ci95_bootstrap[k]] if boot else []
        table.add_row(Text(name, style="bold"), f"{fit.values[k]:.5g}",
                      f"{fit.ci95[k, 0]:.5g}", f"{fit.ci95[k, 1]:.5g}", *extra,
                      Text(fit.units[k]))
    out.print(table)
    for signal, rms in fit.rms.items():
        out.print(Text(f"residual RMS {fit.record.columns[signal]}: {rms:.4g}"))
    out.print(Text(f"cost {fit.cost:.4g}, {fit.nfev} simulations, condition number "
                   f"{fit.condition:.3g}"))
    if fit.refused:
        out.print(Text(f"{fit.refused} trial sets could not run the record (unstable, "
                       "outside the rules or the plant's physical range): stepped back"))
    if len(fit.names) > 1:
        corr = Table("correlation", *fit.names, title_justify="left")
        for i, name in enumerate(fit.names):
            corr.add_row(name, *(f"{fit.correlation[i, j]:+.3f}"
                                 for j in range(len(fit.names))))
        out.print(corr)


def print_calibration(c, summary: dict, lr_threshold: float) -> None:
    """Print a calibration: the runs used, then the estimate, its likelihood-ratio interval
    and what the scan's edges say of it.

    Parameters
    ----------
    c : hydroservo.analysis.calibration.Calibration
    summary : dict
        :func:`hydroservo.analysis.calibration.calibration_summary` of ``c``.
    lr_threshold : float
        The likelihood-ratio threshold of the interval
        (:data:`hydroservo.analysis.calibration.LR_THRESHOLD`).
    """
    table = Table("run", "rate rad/s", "FG", "seen", "times", "share at est.",
                  title=f"runs used ({len(c.observations)})")
    for r in summary["runs"]:
        table.add_row(r["run"], f"{r['rate_rad_s']:.4g}", f"{r['FG']:.4g}",
                      "limit cycle" if r["limit_cycle"] else "none", str(r["count"]),
                      f"{r['share_at_estimate']:.3g}")
    out_console = console()
    out_console.print(table)
    lo, hi = c.interval
    lines = [f"{c.name} = {c.estimate:.6g} (maximum likelihood over {len(c.values)} "
             f"values, {c.n_placements} placements per run); 95 % likelihood-ratio "
             f"interval [{lo:.6g}, {hi:.6g}] (2 (l_max - l) <= {lr_threshold:.3g})."]
    if c.at_admissible_edge:
        lines.append("The estimate is next to an inadmissible value (an unstable loop): "
                     "the likelihood still rises toward it, so the data put the value at "
                     "the edge of what the model can run.")
    for end, is_open in zip(("low", "high"), c.interval_open, strict=True):
        if is_open:
            lines.append(f"The interval reaches the scan's {end} end: widen the scan "
                         f"(--{end}) to close it.")
    for line in lines:
        out_console.print(line)


def _pole_rows(poles) -> list[str]:
    """The poles in the upper half-plane (a pair once), sorted, as text."""
    return [pole_text(z) for z in np.sort_complex(np.asarray(poles)) if z.imag >= 0]


def print_retune(r, name: str) -> None:
    """Print a re-tuning: the gains before and after with their rules, and the closed-loop
    poles before and after, in free motion and in contact.

    Parameters
    ----------
    r : hydroservo.design.retune.Retuned
    name : str
        The name of the set re-tuned, for the title.
    """
    out_console = console()
    gains = Table("gain", "before", "after", "rule", title=f"gains of {name}",
                  width=min(80, out_console.width))
    for g in r.gains:
        gains.add_row(g.name, f"{g.before:.5g}", f"{g.after:.5g}", g.rule)
    out_console.print(gains)
    for label, before, after in (("free motion", r.free_before, r.free_after),
                                 ("in contact", r.contact_before, r.contact_after)):
        table = Table("before (rad/s)", "after (rad/s)",
                      title=f"closed-loop poles, {label}")
        rows_b, rows_a = _pole_rows(before), _pole_rows(after)
        for i in range(max(len(rows_b), len(rows_a))):
            table.add_row(rows_b[i] if i < len(rows_b) else "",
                          rows_a[i] if i < len(rows_a) else "")
        out_console.print(table)
