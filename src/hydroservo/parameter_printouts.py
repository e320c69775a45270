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

__all__ = ["interval_legend", "interval_rows", "misfit_warning", "print_calibration",
           "print_comparison", "print_grid_calibration", "print_identification",
           "print_predictions",
           "print_retune", "residual_verdict"]


def residual_verdict(column: str, test) -> str:
    """One output's residual test in words: white or not, and the largest correlations.

    Parameters
    ----------
    column : str
        The output's column name.
    test : hydroservo.analysis.residuals.ResidualTest
    """
    verdict = "white" if test.white else "NOT white"
    parts = [f"autocorrelation {test.max_autocorrelation:.3g} at lag "
             f"{test.autocorrelation_lag}"]
    if test.cross_correlation_at is not None:
        name, lag = test.cross_correlation_at
        parts.append(f"cross-correlation with {name} {test.max_cross_correlation:.3g} at "
                     f"lag {lag}")
    return (f"residuals of {column}: {verdict} (largest {', '.join(parts)}; white noise "
            f"stays within {test.bound:.3g})")


def misfit_warning(fit) -> str | None:
    """The words that come first when the residuals are not white (None when they are).

    Parameters
    ----------
    fit : hydroservo.analysis.identify.Identification
    """
    bad = [(fit.record.columns[s], t) for s, t in fit.residuals.items() if not t.white]
    if not bad:
        return None
    which = "; ".join(f"{c}: autocorrelation {t.max_autocorrelation:.3g} at lag "
                      f"{t.autocorrelation_lag}, white noise stays within {t.bound:.3g}"
                      for c, t in bad)
    boot = " and the block bootstrap's" if fit.ci95_bootstrap is not None else ""
    return ("The model does not explain the record: the intervals below assume it does. "
            f"Its residuals are not white ({which}). The Jacobian's intervals assume "
            f"white residuals; the sandwich's{boot} allow for correlated ones. None "
            "includes the error of a model that lacks part of what made the record.")


def interval_rows(fit, k: int) -> list[tuple[str, np.ndarray]]:
    """Estimate ``k``'s intervals, each labelled by how it was made."""
    rows = [("Jacobian", fit.ci95[k])]
    if fit.ci95_sandwich is not None:
        rows.append((f"sandwich L={fit.sandwich_bandwidth:.0f}", fit.ci95_sandwich[k]))
    if fit.ci95_bootstrap is not None:
        rows.append((f"block boot b={fit.bootstrap_block}", fit.ci95_bootstrap[k]))
    return rows


def interval_legend(fit) -> str:
    """How the intervals of :func:`interval_rows` were made, in one sentence."""
    parts = ["Jacobian: assumes white residuals",
             "sandwich: Newey-West over L lags of correlation"]
    if fit.ci95_bootstrap is not None:
        parts.append(f"block boot: {fit.bootstrap_values.shape[0]} refits, residuals "
                     "resampled in blocks of b samples")
    return "; ".join(parts) + "."


def print_identification(fit) -> None:
    """Print an identification: first, when its residuals are not white, that the model
    does not explain the record; each estimate with its 95 % intervals, labelled by how
    they were made, and unit; the residuals and their whiteness; the cost and
    conditioning; the correlations of the estimates.

    Parameters
    ----------
    fit : hydroservo.analysis.identify.Identification
    """
    out = console()
    warning = misfit_warning(fit)
    if warning:
        out.print(Text(warning, style="bold"))
        out.print()
    table = Table("name", "value", "interval", "95 % low", "95 % high", "unit",
                  title=f"identified from {fit.record.source} ({fit.record.n_samples} "
                        "samples)", title_justify="left")
    for k, name in enumerate(fit.names):
        for j, (label, (lo, hi)) in enumerate(interval_rows(fit, k)):
            table.add_row(Text(name, style="bold") if j == 0 else "",
                          f"{fit.values[k]:.5g}" if j == 0 else "", label, f"{lo:.5g}",
                          f"{hi:.5g}", Text(fit.units[k]) if j == 0 else "")
    out.print(table)
    out.print(Text(interval_legend(fit)))
    for signal, rms in fit.rms.items():
        out.print(Text(f"residual RMS {fit.record.columns[signal]}: {rms:.4g}"))
    tests = fit.residuals
    for signal, test in tests.items():
        out.print(Text(residual_verdict(fit.record.columns[signal], test)))
    if tests:
        lags = next(iter(tests.values())).lags
        out.print(Text(f"(lags 1-{lags}, cross-correlations 0-{lags}; a right model "
                       f"fails this in {100 * fit.false_alarm_rate:.3g} % of fits)"))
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


def print_comparison(comparison) -> None:
    """Print a comparison of structures: per structure its residual RMS per output,
    whiteness, parameter count, BIC above the best and estimates; then the preferred one.

    Parameters
    ----------
    comparison : hydroservo.analysis.model_comparison.Comparison
    """
    out = console()
    first = comparison.fits[0]
    columns = [first.record.columns[k] for k in first.rms]
    table = Table("structure", *(f"RMS {c}" for c in columns), "white", "p", "ΔBIC",
                  "estimates", title=f"structures fitted to {first.record.source} "
                                     f"({first.record.n_samples} samples)",
                  title_justify="left")
    bic = comparison.bic
    best = comparison.preferred
    for k, (s, fit) in enumerate(zip(comparison.structures, comparison.fits, strict=True)):
        white = ", ".join("yes" if t.white else "no" for t in fit.residuals.values())
        estimates = "\n".join(f"{n} {v:.5g}" for n, v in zip(fit.names, fit.values,
                                                               strict=True))
        table.add_row(Text(s.label + (" *" if k == best else ""),
                           style="bold" if k == best else ""),
                      *(f"{fit.rms[key]:.4g}" for key in fit.rms), white,
                      str(fit.n_parameters), f"{bic[k] - bic[best]:.4g}", estimates)
    out.print(table)
    win = comparison.fits[best]
    runner_up = int(np.argsort(bic)[1])
    line = (f"preferred (*): {comparison.structures[best].label}, the lowest BIC "
            f"(the misfit, plus ln N for each fitted parameter), {comparison.margin:.4g} "
            "below "
            f"{comparison.structures[runner_up].label}; ")
    line += ("its residuals are white." if win.adequate else
             "but its residuals are not white either: none of these structures explains "
             "the record.")
    out.print(Text(line))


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
    if summary.get("contact"):
        lines.append(f"At the estimate, {summary['contact']['verdict']}.")
    for line in lines:
        out_console.print(line)


def print_grid_calibration(summary: dict) -> None:
    """Print a calibration over several unknowns: the runs' shares at the estimate, the
    estimate with its region's extent, the comparison of the models with and without the
    friction and its criterion, the contact check and the time it took.

    Parameters
    ----------
    summary : dict
        :func:`hydroservo.analysis.calibration.grid_summary`, with ``contact``.
    """
    table = Table("run", "rate rad/s", "FG", "seen", "times", "share at est.",
                  title=f"runs used ({len(summary['runs'])})")
    for r in summary["runs"]:
        table.add_row(r["run"], f"{r['rate_rad_s']:.4g}", f"{r['FG']:.4g}",
                      "limit cycle" if r["limit_cycle"] else "none", str(r["count"]),
                      f"{r['share_at_estimate']:.3g}")
    out = console()
    out.print(table)
    est = ", ".join(f"{n} = {v:.6g}" for n, v in summary["estimate"].items())
    out.print(f"{est} (maximum likelihood over {summary['cells']} grid points, "
              f"{summary['n_placements']} placements per run, {summary['plant']} plant; "
              f"log-likelihood {summary['log_likelihood_max']:.4g}).")
    bounds = ", ".join(f"{n} [{lo:.4g}, {hi:.4g}]" for n, (lo, hi) in
                       summary["region_bounds"].items())
    out.print(f"95 % region ({summary['region_rule']}): {summary['region_cells']} of "
              f"{summary['cells']} points, spanning {bounds}.")
    c = summary.get("comparison")
    if c is not None:
        models = Table("model", "free", "k", "max log-lik.", "AIC",
                       title="with friction against without")
        for label in ("restricted", "full"):
            m = c[label]
            models.add_row("without friction" if label == "restricted" else "with friction",
                           ", ".join(m["free"]), str(m["k"]), f"{m['log_likelihood_max']:.4g}",
                           f"{m['aic']:.4g}")
        out.print(models)
        won = "with friction" if c["winner"] == "full" else "without friction"
        out.print(f"Criterion: {c['criterion']}: LR = {c['lr']:.3g}, p = {c['p_value']:.3g}; "
                  f"the model {won} wins (AIC prefers the model "
                  f"{'with' if c['aic_winner'] == 'full' else 'without'} friction).")
    if summary.get("chosen"):
        chosen = ", ".join(f"{n} = {v:.6g}" for n, v in summary["chosen"].items())
        out.print(f"Chosen set (--out, --predict, the contact check): {chosen}.")
    if summary.get("contact"):
        out.print(f"With the chosen set, {summary['contact']['verdict']}.")
    out.print(f"The grid took {summary['seconds']:.1f} s.")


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


def print_predictions(rows: list[dict], n_placements: int) -> None:
    """Print the hunting share at the calibration rows and the held-out cells, one row
    per FG and one column per commanded rate (a held-out share marked ``*``: predicted).

    Parameters
    ----------
    rows : list of dict
        :func:`hydroservo.analysis.calibration.prediction_summary`.
    n_placements : int
    """
    rates = sorted({r["rate_rad_s"] for r in rows}, reverse=True)
    fgs = sorted({r["FG"] for r in rows})
    table = Table("FG", *(f"{rate:.4g} rad/s" for rate in rates),
                  title=f"hunting share ({n_placements} placements; * held out)")
    cell = {(r["rate_rad_s"], r["FG"]): r for r in rows}
    for fg in fgs:
        texts = []
        for rate in rates:
            r = cell.get((rate, fg))
            if r is None:
                texts.append("")
                continue
            mark = "*" if r["kind"] == "held out" else \
                f" {r['row']} ({'yes' if r['seen'] else 'no'})"
            texts.append(f"{r['share']:.3g}{mark}")
        table.add_row(f"{fg:.4g}", *texts)
    console().print(table)
