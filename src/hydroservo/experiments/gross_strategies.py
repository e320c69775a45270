"""The gross-motion comparisons the thesis draws (Sections 3.2 and 5.1): ``gross-strategies``
and ``tach-quality``. The strategies, their gain rules and the tach sweep are in
:mod:`hydroservo.design.strategies`."""

from __future__ import annotations

import math

import numpy as np

from ..design.strategies import StrategyDesign, design_strategies, tach_own_rule
from ..design.strategy_evaluation import (
    AS_WELL_TOL,
    LeadLagVsPressure,
    StrategyResponse,
    evaluate_strategy,
    leadlag_vs_pressure,
)
from ..design.tach_quality import TachSweep, tach_sweep
from ..model.strategy_loops import STRATEGIES, STRATEGY_LABELS
from ..params import ParameterSet
from ..plots import gross as gross_plots
from ..thesis import RIG_BANDWIDTH_HZ
from .evidence import READ_TOL_PCT, Comparison, Results, fact_row, not_run_rows, number_row
from .layout import SHARED_LABELS, Pivot, TableLayout
from .registry import OVERRIDDEN_PARAMETERS, Experiment, ExperimentResult, Setting
from .settings import STEP_AMPLITUDE, ZETA, designed, number_list, step_amplitude

__all__ = ["run_gross_strategies", "run_tach_quality", "GROSS_STRATEGIES", "TACH_QUALITY",
           "EXPERIMENTS"]

# ------------------------------------------------------------------------------ gross-strategies


def _strategy_metrics(key: str, s: StrategyDesign, r: StrategyResponse) -> dict:
    sm, fm = r.step_metrics, r.frequency_metrics
    return {
        f"TG_{key}": s.TG, f"PG_{key}": s.PG, f"PF_{key}": s.PF,
        f"dominant_zeta_{key}": r.dominant_zeta,
        f"dominant_wn_rad_s_{key}": r.dominant_wn_rad_s,
        f"stability_degree_rad_s_{key}": r.stability_degree_rad_s,
        f"bandwidth_hz_{key}": fm["bandwidth_hz"], f"phase90_hz_{key}": fm["phase90_hz"],
        f"peak_db_{key}": fm["peak_db"],
        f"rise_time_s_{key}": sm["rise_time_s"], f"overshoot_pct_{key}": sm["overshoot_pct"],
        f"settling_time_s_{key}": sm["settling_time_s"],
        f"peak_pressure_psi_{key}": r.peak_pressure_psi,
        f"peak_current_mA_{key}": r.peak_current_mA,
        f"droop_rad_per_lb_{key}": r.droop_rad_per_lb,
    }


def _strategy_note(key: str, s: StrategyDesign, r: StrategyResponse) -> str:
    sm, fm = r.step_metrics, r.frequency_metrics
    rules = "; ".join(f"{g} by {rule}" for g, rule in s.rules.items())
    return (f"{STRATEGY_LABELS[key]}: TG = {s.TG:.4g} mA s/rad, PF = {s.PF:.4g} mA/psi, "
            f"PG = {s.PG:.4g} mA/rad | dominant zeta {r.dominant_zeta:.3f}, bandwidth "
            f"{fm['bandwidth_hz']:.3g} Hz, -90 deg {fm['phase90_hz']:.3g} Hz, overshoot "
            f"{sm['overshoot_pct']:.3g} %, 2 % settling {sm['settling_time_s']:.3g} s, droop "
            f"{1e3 * r.droop_rad_per_lb:.3g} mrad/lb | {rules}.")


def _comparison_metrics(c: LeadLagVsPressure) -> dict:
    return {"leadlag_over_pressure_bandwidth": c.bandwidth_ratio,
            "leadlag_over_pressure_settling_time": c.settling_ratio,
            "pressure_over_leadlag_droop": c.droop_ratio,
            "leadlag_vs_pressure": c.verdict,
            "leadlag_at_least_about_as_good_as_pressure": c.verdict in ("better",
                                                                        "about as well"),
            "PF_pressure_max_bandwidth": c.best["PF"],
            "PG_pressure_max_bandwidth": c.best["PG"],
            "bandwidth_hz_pressure_max_bandwidth": c.best["bandwidth_hz"],
            "droop_rad_per_lb_pressure_max_bandwidth": c.best["droop_rad_per_lb"],
            "leadlag_over_pressure_max_bandwidth": c.bandwidth_best_ratio}


def _comparison_note(c: LeadLagVsPressure, zeta: float, tol: float, pf: float) -> str:
    unsettled = "" if math.isfinite(c.settling_ratio) else \
        " (NaN: a response has not settled within the record; lengthen duration_s)"
    return (
        f"Thesis conclusion, computed: with the like-for-like rules, lead on the rate signal "
        f"(c) has {c.bandwidth_ratio:.3g} times the bandwidth of pressure feedback (d) and "
        f"{c.settling_ratio:.3g} times its 2 % settling time{unsettled}; verdict at tolerance "
        f"{tol:g}: '{c.verdict}'. With PF instead chosen for (d)'s largest bandwidth at the "
        f"same dominant damping {zeta:g} (PF = {c.best['PF']:.3g} mA/psi, same TG) (d) "
        f"reaches {c.best['bandwidth_hz']:.3g} Hz and (c) has {c.bandwidth_best_ratio:.3g} "
        f"times that: '{c.verdict_best}' on bandwidth. Under a load on the sensor (d) "
        f"droops {c.droop_ratio:.3g} times as much as (c) ({c.droop_best_ratio:.3g} times at "
        "the bandwidth-best PF)"
        + ("; fed back against the valve, load pressure acts as extra leakage across the "
           "vane." if pf > 0 else "."))


def run_gross_strategies(p: ParameterSet, settings: dict) -> ExperimentResult:
    """The four gross-motion strategies compared: step, frequency response, droop.

    Gains by the rules of :func:`~hydroservo.design.strategies.design_strategies` (the
    rig's TG and PG as given with ``--set TG=... PG=...``, else by its rules; (d)'s PF as
    given with ``--set PF=...``, else by its rule). "Lead on the rate signal performs about
    as well as pressure feedback" is computed
    (:func:`~hydroservo.design.strategies.leadlag_vs_pressure`): (c)'s bandwidth is at
    least ``1 - as_well_tol`` times (d)'s and its 2 % settling time at most
    ``1 + as_well_tol`` times (d)'s.
    """
    zeta, tol = settings["zeta"], settings["as_well_tol"]
    given = settings.get(OVERRIDDEN_PARAMETERS, ())
    rig = designed(p.replace(PF=0.0), settings)  # (c) has no pressure feedback
    designs = design_strategies(p, zeta, rig, PF=p.PF if "PF" in given else None)
    amp = step_amplitude(settings)
    responses = {key: evaluate_strategy(designs[key], amp, settings["duration_s"],
                                        settings["dt_s"]) for key in STRATEGIES}
    first = responses[STRATEGIES[0]]
    step = {"t_s": first.step["t_s"], "thc_rad": np.full_like(first.step["t_s"], amp)}
    bode = {"f_hz": first.f_hz}
    metrics: dict = {}
    notes = []
    for key, r in responses.items():
        metrics.update(_strategy_metrics(key, designs[key], r))
        step[f"th_{key}_rad"] = r.step["th_rad"]
        step[f"dP_{key}_psi"] = r.step["dP_psi"]
        bode[f"mag_db_{key}"] = r.mag_db
        bode[f"phase_deg_{key}"] = r.phase_deg
        notes.append(_strategy_note(key, designs[key], r))

    tg = designs["leadlag"].TG
    own = tach_own_rule(p, tg)
    metrics["TG_rate_own_loop_rule"] = own.choice.value
    notes.append(
        f"(b) keeps the rig's TG. The hydraulic-pole rule (as for PF) on (b)'s own rate "
        f"loop, tach lag only, would give TG = {own.choice.value:.3g} ({own.choice.rule}); "
        f"at TG = {tg:.3g} the slower hydraulic pole sits at {own.hydraulic_pole.real:.3g} "
        f"{abs(own.hydraulic_pole.imag):+.3g}j rad/s against "
        f"{own.open_hydraulic_re:.3g} open.")

    comparison = leadlag_vs_pressure(p, designs, responses, zeta, tol)
    metrics.update(_comparison_metrics(comparison))
    notes.append(_comparison_note(comparison, zeta, tol, designs["pressure"].PF))
    notes.append("Linear model (no pressure or current limits), free space, the step of "
                 f"{amp:g} rad; the FG1 force path is left out (gross motion, Figure 3-4).")
    return ExperimentResult(
        parameters=p.to_dict(), metrics=metrics,
        traces={"step": step, "bode": bode}, notes=notes)


# ------------------------------------------------------------------------------ tach-quality

#: The columns of the sweep reported as metrics (lists, one value per wF).
_TACH_COLUMNS = ("wF_rad_s", "wD_limit_rad_s", "wD_rad_s", "TG", "PG", "bandwidth_hz",
                 "phase90_hz", "dominant_zeta")


def _reach_note(sweep: TachSweep, wFs) -> str:
    goal, wF_goal, bw = sweep.goal_hz, sweep.wF_for_goal_rad_s, sweep.column("bandwidth_hz")
    if bw[0] >= goal:
        return (f"The bandwidth is {bw[0]:.3g} Hz, at or above {goal:g} Hz, already at "
                f"the lowest wF of the sweep ({wFs[0]:g} rad/s): extend it downward.")
    if math.isfinite(wF_goal):
        return (f"The bandwidth reaches the POPEYE {goal:g} Hz goal at wF = "
                f"{wF_goal:.4g} rad/s ({wF_goal / (2 * np.pi):.4g} Hz tach lag).")
    return (f"The bandwidth does not reach {goal:g} Hz within the sweep: "
            f"{bw[-1]:.3g} Hz at wF = {wFs[-1]:g} rad/s (wF_for_10hz_rad_s has no value).")


def _tach_notes(p: ParameterSet, sweep: TachSweep, zeta: float, frac: float) -> list[str]:
    r0, margin = sweep.rows[0], sweep.set_wD_fraction
    rises = sweep.bandwidth_rises_toward_wD_rule
    return [
        f"wD rule: wD_fraction = {frac:g} times the largest wD at which the rate loop's "
        "hydraulic poles still meet on the real axis (the lead zero as far left as the tach "
        "lag allows: beyond it the breakaway TG rule has no solution). At every wF of the "
        "sweep the bandwidth at this wD is " + ("above" if rises else "NOT above") +
        f" that at {sweep.check_fraction:g} of it. The set's wF and wD are replaced by the "
        f"sweep and the rule; wG = {p.wG:g} rad/s and the plant are held; TG by breakaway, "
        f"PG by dominant damping {zeta:g}; linear model (no current or pressure limits).",
        f"At wF = {r0['wF_rad_s']:g} rad/s the limit is wD = {r0['wD_limit_rad_s']:.4g} "
        f"rad/s; the set's wD = {p.wD:g} rad/s is {margin:.3g} of it "
        f"(--set wD_fraction={margin:.4g} keeps that margin).",
        "Bandwidth " + ("rises" if sweep.bandwidth_nondecreasing
                        else "does not rise monotonically") +
        " with wF: " + ", ".join(f"{r['wF_rad_s']:g} rad/s -> {r['bandwidth_hz']:.3g} Hz "
                                 f"(wD {r['wD_rad_s']:.3g}, TG {r['TG']:.3g}, PG "
                                 f"{r['PG']:.3g})" for r in sweep.rows) + ".",
        f"The {sweep.goal_hz:g} Hz goal is POPEYE's stated fine-motion bandwidth goal "
        "(parameters.md); the thesis points the better tach at it.",
    ]


def run_tach_quality(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Bandwidth and -90 deg frequency against the tach lag wF, wD by the wD rule.

    For each wF of the sweep (:func:`~hydroservo.design.strategies.tach_sweep`): wD at
    ``wD_fraction`` of the largest wD at which the rate loop's hydraulic poles still meet
    on the real axis ("as far left as the tach lag allows", computed), then TG by
    breakaway and PG by dominant damping (the rig's rules), wG and the plant unchanged.
    ``wF_for_10hz_rad_s``: the wF at which the bandwidth reaches 10 Hz, found between the
    swept values (NaN if the sweep does not reach it).
    """
    zeta, frac = settings["zeta"], settings["wD_fraction"]
    wFs = number_list(settings["wF_values_rad_s"], "wF_values_rad_s", "tach lags in rad/s",
                      sort=True)
    sweep = tach_sweep(p, wFs, zeta, frac)
    metrics = {c: sweep.column(c) for c in _TACH_COLUMNS}
    metrics.update({"wF_for_10hz_rad_s": sweep.wF_for_goal_rad_s, "wG_rad_s": p.wG,
                    "bandwidth_nondecreasing_in_wF": sweep.bandwidth_nondecreasing,
                    "bandwidth_hz_at_95pct_wD": sweep.bandwidth_hz_below,
                    "bandwidth_rises_toward_wD_rule": sweep.bandwidth_rises_toward_wD_rule})
    notes = [*_tach_notes(p, sweep, zeta, frac), _reach_note(sweep, wFs)]
    if sweep.wF_at_wG:
        notes.append("At wF = " + ", ".join(f"{w:g}" for w in sweep.wF_at_wG) + " rad/s "
                     "the hydraulic poles meet on the real axis for every wD below the lag "
                     f"pole wG = {p.wG:g} rad/s: the rule puts wD at wG, where the lead/lag "
                     "cancels to a plain gain.")
    trace = {c: np.asarray(metrics[c], dtype=float) for c in
             ("wF_rad_s", "bandwidth_hz", "phase90_hz", "wD_rad_s", "TG", "PG")}
    trace["PG_mA_rad"] = trace.pop("PG")
    return ExperimentResult(parameters=p.to_dict(), metrics=metrics,
                            traces={"sweep": trace}, notes=notes)


# ------------------------------------------------------------------------------ registration


# ------------------------------------------------------------------ rows of the summary

def _thesis_rows_tach(r: ExperimentResult | None, results: Results) -> list[Comparison]:
    if r is None:
        return not_run_rows(TACH_QUALITY.name, [("the tachometer limit", "Hz",
                                                 "thesis-arithmetic")])
    m, s = r.metrics, r.experiment
    wf = list(m["wF_rad_s"])
    bw490 = m["bandwidth_hz"][wf.index(490.0)] if 490.0 in wf else math.nan
    goal = m["wF_for_10hz_rad_s"]
    return [
        number_row("the tachometer limit: the best bandwidth with the tach lag at 490 rad/s",
                   RIG_BANDWIDTH_HZ, bw490, "Hz", READ_TOL_PCT, s,
                   "the loops re-designed with the lead zero as far left as the tach allows",
                   evidence="thesis-arithmetic"),
        fact_row("the tachometer limit: a better tach would allow 10 Hz", "10 Hz possible",
                 f"10 Hz at wF = {goal:.4g} rad/s" if math.isfinite(goal) else "never",
                 math.isfinite(goal), "10 Hz reached in the sweep", s,
                 "the bandwidth rises with the tach's bandwidth wF", evidence="qualitative"),
    ]



# ------------------------------------------------------------------ the declarations

#: The headings of the strategies' metrics ((c) the lead/lag, (d) load pressure).
_STRATEGY_METRIC_LABELS = {
    **SHARED_LABELS,
    "TG_rate_own_loop_rule": ("TG of (b) by the breakaway rule on its own loop",
                              "mA s/rad"),
    "leadlag_over_pressure_bandwidth": ("bandwidth of (c) over that of (d)", "× (d)"),
    "leadlag_over_pressure_settling_time": ("settling time of (c) over that of (d)",
                                            "× (d)"),
    "pressure_over_leadlag_droop": ("droop under load of (d) over that of (c)", "× (c)"),
    "leadlag_vs_pressure": ("(c) against (d)", ""),
    "leadlag_at_least_about_as_good_as_pressure": ("(c) at least about as good as (d)", ""),
    "leadlag_over_pressure_max_bandwidth": ("bandwidth of (c) over (d)'s largest", "× (d)"),
    "stability_degree_rad_s": ("stability degree (decay rate of the slowest mode)", "rad/s"),
    "bandwidth_hz": ("bandwidth (-3 dB)", "Hz"),
    "peak_db": ("largest gain", "dB"),
    "rise_time_s": ("rise time (10 to 90 %)", "s"),
    "settling_time_s": ("settling time (within 2 %)", "s"),
    "droop_rad_per_lb": ("droop under a load", "rad/lb")}
GROSS_STRATEGIES = Experiment(
    name="gross-strategies", run=run_gross_strategies,
    nullable_metrics=("*settling_time*",),
    description="The four gross-motion strategies (position; + rate; + rate through the "
                "lead/lag; + rate and load pressure), gains by rules, compared",
    group="gross motion",
    settings=(ZETA,
              STEP_AMPLITUDE,
              Setting("duration_s", 0.5, "s", "simulated time", low=0.01, high=100.0),
              Setting("dt_s", 1e-3, "s", "output step", low=1e-6, high=0.1),
              Setting("as_well_tol", AS_WELL_TOL, "", "relative tolerance of 'performs "
                      "about as well' (bandwidth and settling time)", low=0.0,
                      high=1.0)),
    table=TableLayout(labels=_STRATEGY_METRIC_LABELS, pivot=Pivot(
        "suffix", ("position", "rate", "leadlag", "pressure", "pressure_max_bandwidth"),
        {**STRATEGY_LABELS,
         "pressure_max_bandwidth": "(d) with PF for the largest bandwidth"},
        ("strategy",))),
    figures=gross_plots.plot_gross_strategies,
    captions=("Step responses of the four gross-motion strategies: position and "
              "load pressure.",
              "Closed-loop frequency responses of the strategies."))
#: The headings of the tachometer sweep's metrics.
_TACH_LABELS = {
    **SHARED_LABELS,
    "wF_for_10hz_rad_s": ("tach lag wF for a 10 Hz bandwidth", "rad/s"),
    "wG_rad_s": ("lead/lag pole wG (held)", "rad/s"),
    "bandwidth_nondecreasing_in_wF": ("bandwidth never falls as wF rises", ""),
    "bandwidth_rises_toward_wD_rule": ("bandwidth rises toward the wD rule's", ""),
    "wF_rad_s": ("tach lag wF", "rad/s"),
    "wD_limit_rad_s": ("largest lead zero wD with a breakaway", "rad/s"),
    "wD_rad_s": ("lead zero wD", "rad/s"),
    "bandwidth_hz": ("bandwidth (-3 dB)", "Hz"),
    "bandwidth_hz_at_95pct_wD": ("bandwidth with wD at 0.95 of its limit", "Hz")}
TACH_QUALITY = Experiment(
    name="tach-quality", run=run_tach_quality,
    nullable_metrics=("wF_for_10hz_rad_s",),
    description="Bandwidth against the tach lag wF, wD as far left as the tach allows, "
                "TG and PG re-designed; the wF for the 10 Hz POPEYE goal",
    group="gross motion",
    settings=(ZETA,
              Setting("wF_values_rad_s", "490,1000,2000,5000,10000", "",
                      "tach lags swept, rad/s, comma-separated", kind="str"),
              Setting("wD_fraction", 1.0, "", "lead zero wD as a fraction of the "
                      "largest wD with a breakaway", low=0.05, high=1.0)),
    table=TableLayout(labels=_TACH_LABELS, index="wF_rad_s"),
    figures=gross_plots.plot_tach_quality,
    captions=("Bandwidth, -90 deg frequency, lead zero wD and PG against the "
              "tachometer's bandwidth wF, the loops re-designed at each wF; POPEYE's "
              "10 Hz goal dashed.",),
    thesis_rows=_thesis_rows_tach)

#: This module's experiments, in the order of ``hydroservo list`` and of the report.
EXPERIMENTS = (GROSS_STRATEGIES, TACH_QUALITY)
