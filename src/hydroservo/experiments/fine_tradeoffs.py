"""Fine-motion trade-offs by name: ``sensor-stiffness``, ``fg1-tradeoff``, ``collision-safety``.

Each declares its settings, runs the studies of :mod:`hydroservo.analysis.contact` on the
approach scenario (:func:`.settings.approach_scenario`), names the metrics and writes the notes.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis import contact
from ..design import rules
from ..errors import SettingError
from ..params import ParameterSet
from ..plots import fine as fine_plots
from ..sim import scenarios
from .evidence import Comparison, Results, fact_row, not_run_rows
from .layout import SHARED_LABELS, Pivot, TableLayout
from .registry import Experiment, ExperimentResult, Setting
from .settings import (
    FINE_TRACE,
    approach_scenario,
    collision_barrier,
    fine_settings,
    fine_trace,
    force_law_from,
    number_list,
)

__all__ = ["GROUP", "pressure_note", "parse_kc_values", "run_sensor_stiffness",
           "SENSOR_STIFFNESS", "run_fg1_tradeoff", "FG1_TRADEOFF", "run_collision_safety",
           "COLLISION_SAFETY", "EXPERIMENTS"]

GROUP = "fine motion"


def pressure_note(p: ParameterSet, force_lb: float) -> list[str]:
    """A warning when ``force_lb`` is more than the pressure limit lets the actuator push.

    Parameters
    ----------
    p : ParameterSet
    force_lb : float
        The force the scenario settles to without the limit (the static force), lbf.

    Returns
    -------
    list of str
        Empty, or one sentence for the notes.
    """
    if not contact.exceeds_pressure_limit(p, force_lb):
        return []
    return [f"The static force {force_lb:.4g} lbf is more than the {p.pressure_limit_psi:g} psi "
            f"pressure limit lets the actuator push (D P/R = "
            f"{contact.pressure_limited_force(p):.4g} lbf): the collisions end at the limit, "
            "not at rest, and their force metrics measure that."]


def _collision_of(settings: dict) -> dict:
    """The collision of the settings, as keyword arguments of :func:`.contact.collision_study`."""
    return {"scenario_of": lambda q: approach_scenario(q, settings), "rate": settings["rate"],
            "force_setpoint_lb": settings["force_setpoint_lb"], "law": force_law_from(settings)}


# ----------------------------------------------------------------------------- sensor-stiffness

def parse_kc_values(text: str, n: int) -> np.ndarray:
    """The KC values of a sweep, lbf/rad, ascending.

    Parameters
    ----------
    text : str
        ``"a..b"``: ``n`` values spaced evenly in log from ``a`` to ``b``; or a comma list
        ``"1000,5000,48165"``.
    n : int
        Number of values of a range (the setting ``n_kc``).

    Returns
    -------
    np.ndarray

    Raises
    ------
    SettingError
        On a value that is not a positive number, or a range with ``n < 2``.
    """
    return number_list(text, "kc_lb_rad", "stiffnesses in lbf/rad", unique=True, n_range=n,
                       count_setting="n_kc")


def run_sensor_stiffness(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Sweep KC: contact poles and a collision at each, and the optimal KC.

    The optimal KC minimises the collision's IAE, ``int |F - F_static| dt`` from first
    contact (:func:`.contact.iae_optimum`); the largest minimum damping (a plateau) and the
    peak force (monotonic in KC) are reported too.

    Parameters
    ----------
    p : ParameterSet
        The loop gains (PG, TG, FG, FG1) are kept at every KC.
    settings : dict
        :func:`.settings.fine_settings` plus ``kc_lb_rad``, ``n_kc``, ``settle_band``.

    Returns
    -------
    ExperimentResult
    """
    kcs = parse_kc_values(settings["kc_lb_rad"], settings["n_kc"])
    collision_barrier(settings, SENSOR_STIFFNESS.name)
    collision = {**_collision_of(settings), "band": settings["settle_band"]}
    sweep = contact.kc_sweep(p, kcs, **collision)
    c = sweep.columns
    m: dict[str, object] = {
        "kc_lb_rad": c["kc"], "min_damping_9state": c["min_damping"],
        "least_damped_hz": c["least_hz"], "least_damped_zeta": c["least_zeta"],
        "contact_mode_hz": c["mode_hz"], "contact_mode_zeta": c["mode_zeta"],
        "least_damped_is_contact_mode": c["least_is_contact"],
        "stable": c["stable"], "peak_force_lb": c["peak_force_lb"],
        "final_force_lb": c["final_force_lb"], "ringing_hz": c["ringing_hz"],
        "settling_time_s": c["settling_time_s"], "iae_lb_s": c["iae_lb_s"],
        "static_deflection_rad": c["static_deflection_rad"],
        "static_force_lb": c["static_force_lb"][0],
        "criterion": "minimum IAE of the collision force from first contact",
    }
    traces = {}
    opt = contact.iae_optimum(p, kcs, c["iae_lb_s"], c["stable"], **collision)
    if opt is None:
        m["optimal_KC_lb_rad"] = math.nan
    else:
        m.update({"optimal_KC_lb_rad": opt.kc, "optimal_iae_lb_s": opt.iae_lb_s,
                  "optimal_peak_force_lb": opt.study["peak_force_lb"],
                  "optimal_settling_time_s": opt.study["settling_time_s"],
                  "optimal_min_damping": opt.min_damping,
                  "optimal_contact_mode_hz": opt.mode_hz,
                  "optimal_contact_mode_zeta": opt.mode_zeta})
        traces["optimal"] = fine_trace(opt.study["sim"])
    nominal = contact.collision_study(p, **collision)
    if nominal["sim"] is not None:
        traces["set_KC"] = fine_trace(nominal["sim"])
    m.update({"set_KC_lb_rad": p.KC, "set_KC_iae_lb_s": nominal["iae_lb_s"],
              "set_KC_peak_force_lb": nominal["peak_force_lb"],
              "stability_limit_KC_lb_rad": contact.stability_limit_kc(p, c["kc"], c["stable"])})
    m["max_min_damping"], m["max_min_damping_stiffest_KC_lb_rad"] = contact.damping_plateau(
        c["kc"], c["min_damping"])
    m["contact_mode_split_KC_lb_rad"] = sweep.split_kc
    notes = _stiffness_notes(p, settings, m, opt)
    return ExperimentResult(metrics=m, traces=traces, notes=notes)


def _stiffness_notes(p: ParameterSet, settings: dict, m: dict,
                     opt: contact.IAEOptimum | None) -> list[str]:
    if opt is None:
        notes = ["No KC of the sweep gives a stable contact loop: no optimum."]
    elif opt.at_sweep_end:
        notes = ["The IAE is smallest at an end of the sweep: widen kc_lb_rad to bracket the "
                 "optimum."]
    else:
        notes = []
    stat, split_kc = m["static_force_lb"], m["contact_mode_split_KC_lb_rad"]
    notes += [
        f"Criterion for the optimal compliance: the KC minimising the collision's IAE, "
        f"int |F - {stat:.4g} lbf| dt from first contact to {settings['duration_s']:g} s "
        "(the static force is where the integrator rests, rate/FG for the linear law). It "
        "penalises a stiff sensor's lightly damped ringing and overshoot and a compliant "
        "sensor's slow force build-up; the sweep's minimum is refined by a bounded search "
        "in log KC. Loop gains are the set's at every KC (not redesigned).",
        "The contact mode is followed by continuation from a stiff sensor (its pole at "
        "each KC: contact_mode_hz, contact_mode_zeta); "
        + (f"below KC = {split_kc:.4g} lbf/rad (3% grid) it is overdamped (two real poles, "
           "NaN in the lists). " if math.isfinite(split_kc) else
           "it stays complex over the whole sweep. ")
        + "The least damped pair of the 9-state loop (least_damped_*) is the "
        "contact mode only where least_damped_is_contact_mode is true; elsewhere it is the "
        "servovalve pair, which caps the minimum damping at "
        f"{m['max_min_damping']:.3g} for KC up to about "
        f"{m['max_min_damping_stiffest_KC_lb_rad']:.4g} lbf/rad: maximising the minimum "
        "damping gives a plateau, not an optimum.",
    ]
    if math.isfinite(m["optimal_KC_lb_rad"]):
        notes.append(
            f"Optimal KC {m['optimal_KC_lb_rad']:.4g} lbf/rad (IAE "
            f"{m['optimal_iae_lb_s']:.3g} lbf s, peak {m['optimal_peak_force_lb']:.3g} lbf, "
            f"contact mode {m['optimal_contact_mode_hz']:.3g} Hz at damping "
            f"{m['optimal_contact_mode_zeta']:.3g}); the set's KC {p.KC:.6g} lbf/rad gives "
            f"IAE {m['set_KC_iae_lb_s']:.3g} lbf s and peak {m['set_KC_peak_force_lb']:.3g} "
            f"lbf. The optimum deflects {stat / m['optimal_KC_lb_rad'] * p.R:.3g} in at the "
            f"tip under the static force ({stat / p.KC * p.R:.3g} in at the set's KC).")
    notes += pressure_note(p, stat)
    if math.isfinite(m["stability_limit_KC_lb_rad"]):
        notes.append(f"With these gains the contact loop goes unstable above KC = "
                     f"{m['stability_limit_KC_lb_rad']:.4g} lbf/rad (no collision is run "
                     "there: its metrics are NaN).")
    return notes


#: The headings of the sensor-stiffness sweep's metrics.
_STIFFNESS_LABELS = {
    **SHARED_LABELS,
    "static_force_lb": ("static force (DC gain of the loop)", "lb"),
    "criterion": ("what the optimum minimises", ""),
    "optimal_KC_lb_rad": ("optimal sensor stiffness KC", "lb/rad"),
    "optimal_iae_lb_s": ("IAE at the optimal KC", "lb s"),
    "optimal_peak_force_lb": ("peak force at the optimal KC", "lb"),
    "optimal_settling_time_s": ("settling time at the optimal KC", "s"),
    "optimal_min_damping": ("least damping ratio at the optimal KC", ""),
    "optimal_contact_mode_hz": ("contact mode's frequency at the optimal KC", "Hz"),
    "optimal_contact_mode_zeta": ("contact mode's damping ratio ζ at the optimal KC", ""),
    "set_KC_lb_rad": ("the set's sensor stiffness KC", "lb/rad"),
    "set_KC_iae_lb_s": ("IAE at the set's KC", "lb s"),
    "set_KC_peak_force_lb": ("peak force at the set's KC", "lb"),
    "stability_limit_KC_lb_rad": ("stiffest stable KC", "lb/rad"),
    "max_min_damping": ("largest least damping ratio over KC", ""),
    "max_min_damping_stiffest_KC_lb_rad": ("stiffest KC with that damping", "lb/rad"),
    "contact_mode_split_KC_lb_rad": ("KC where the contact mode splits", "lb/rad"),
    "kc_lb_rad": ("sensor stiffness KC", "lb/rad"),
    "contact_mode_hz": ("contact mode's frequency", "Hz"),
    "contact_mode_zeta": ("contact mode's damping ratio ζ", ""),
    "least_damped_is_contact_mode": ("the least damped mode is the contact mode", ""),
    "stable": ("stable", ""),
    "peak_force_lb": ("peak force", "lb"),
    "settling_time_s": ("settling time of the force", "s"),
    "static_deflection_rad": ("static deflection of the sensor", "rad")}
SENSOR_STIFFNESS = Experiment(
    name="sensor-stiffness", run=run_sensor_stiffness,
    nullable_metrics=("contact_mode_*", "ringing_hz", "settling_time_s", "optimal_*",
                      "peak_force_lb", "final_force_lb", "iae_lb_s", "set_KC_*"),
    description="Sensor stiffness sweep: contact resonance and damping, collision forces, "
                "and the optimal compliance (minimum IAE of the collision force)",
    settings=fine_settings(rate=0.25, barrier=0.05, duration=1.0) + (
        Setting("kc_lb_rad", "1000..200000", "", "KC values, lbf/rad: 'low..high' (log "
                "spaced, n_kc values) or a comma list", kind="str"),
        Setting("n_kc", 25, "", "number of KC values of a range", kind="int", low=2,
                high=400),
        Setting("settle_band", 0.05, "", "settling band, fraction of the static force",
                low=1e-4, high=1.0),
    ),
    group=GROUP,
    table=TableLayout(labels=_STIFFNESS_LABELS, index="kc_lb_rad"),
    figures=fine_plots.plot_sensor_stiffness,
    captions=(
        "Contact damping and resonance against the sensor's stiffness KC.",
        "Collision peak force and IAE against KC.",
        "The collision: {trace}."))


# ----------------------------------------------------------------------------- fg1-tradeoff

def run_fg1_tradeoff(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Sweep FG1 from 0 to the gain-margin rule: contact damping against forces.

    "Steady force" has three readings, all reported: the static force where the integrator
    rests (the DC gain of the 9-state loop: rate/FG whatever FG1), the force at the end of
    the run (the thesis's 0.5 s window), and the mean force over the last
    ``plateau_fraction`` of the window (:func:`.contact.fg1_sweep`).

    Parameters
    ----------
    p : ParameterSet
    settings : dict
        :func:`.settings.fine_settings` plus ``n_fg1``, ``fg1_max_mA_lb``,
        ``plateau_fraction``.

    Returns
    -------
    ExperimentResult
    """
    collision_barrier(settings, FG1_TRADEOFF.name)
    rule = rules.direct_force_gain(p)
    top = settings["fg1_max_mA_lb"] if settings["fg1_max_mA_lb"] is not None else rule.value
    sweep = contact.fg1_sweep(p, top, settings["n_fg1"], **_collision_of(settings),
                              plateau_fraction=settings["plateau_fraction"])
    c = sweep.columns
    traces = {f"FG1_{c['fg1'][k]:.4g}": fine_trace(sweep.sims[k]) for k in (0, -1)
              if sweep.sims[k] is not None}
    m = {
        "fg1_mA_lb": c["fg1"], "min_damping_9state": c["min_damping"],
        "least_damped_hz": c["least_hz"], "peak_force_lb": c["peak_force_lb"],
        "final_force_lb": c["final_force_lb"], "plateau_force_lb": c["plateau"],
        "ringing_hz": c["ringing_hz"], "static_force_lb": c["dc"],
        "FG1_rule": rule.value,
        "FG1_stability_limit": contact.gain_at_margin(rule.value, rules.FORCE_GAIN_MARGIN_DB),
        "damping_falls_with_FG1": sweep.damping_falls,
        "end_force_higher_without_FG1": sweep.end_force_higher_at_zero,
        "plateau_force_higher_without_FG1": sweep.plateau_force_higher_at_zero,
        "static_force_spread_lb": sweep.static_force_spread_lb,
        "thesis_damping_statement_holds": sweep.damping_falls,
        "thesis_steady_force_statement_holds": sweep.steady_force_higher_at_zero,
    }
    notes = _fg1_notes(p, settings, m, top, rule)
    return ExperimentResult(metrics=m, traces=traces, notes=notes)


def _fg1_notes(p: ParameterSet, settings: dict, m: dict, top: float,
               rule: rules.GainChoice) -> list[str]:
    md, final, plat = m["min_damping_9state"], m["final_force_lb"], m["plateau_force_lb"]
    frac = settings["plateau_fraction"]
    t_end = settings["duration_s"]
    notes = [
        f"FG1 from 0 to {top:.4g} mA/lbf ("
        + (f"the rule: {rule.rule}" if top == rule.value else "given")
        + f"); the other gains are the set's (FG {p.FG:g}).",
        f"Contact damping (least damping ratio of the 9-state loop) goes from {md[0]:.3g} at "
        f"FG1 = 0 to {md[-1]:.3g} at FG1 = {top:.4g}: "
        + ("it falls steadily with FG1, as the thesis says (without FG1 the collision is "
           "more damped)." if m["damping_falls_with_FG1"] else
           "it does not fall steadily with FG1, unlike the thesis's statement."),
        f"Peak collision force {m['peak_force_lb'][0]:.4g} lbf at FG1 = 0 and "
        f"{m['peak_force_lb'][-1]:.4g} lbf at FG1 = {top:.4g}.",
        f"Static force (DC gain of the 9-state loop, thc_rate -> F): {m['static_force_lb'][0]:.5g} "
        f"lbf at every FG1 (spread {m['static_force_spread_lb']:.2g} lbf): the computer's "
        "integrator rests only where FG F = rate, so FG1 cannot change the steady force of "
        "the linear model.",
        f"Force at the end of the {t_end:g} s window: {final[0]:.4g} lbf without FG1, "
        f"{final[-1]:.4g} lbf at FG1 = {top:.4g}"
        + (" (higher without FG1, as the thesis says)" if m["end_force_higher_without_FG1"]
           else " (not higher without FG1)")
        + f"; mean over the last {100 * frac:g}% of the window: {plat[0]:.4g} and "
        f"{plat[-1]:.4g} lbf"
        + (" (higher without FG1)." if m["plateau_force_higher_without_FG1"] else
           " (lower without FG1)."),
        "What the model shows: the damping half of the thesis's statement "
        + ("holds" if m["thesis_damping_statement_holds"] else "does not hold")
        + "; the steady-force half "
        + ("holds." if m["thesis_steady_force_statement_holds"] else
           "does not: any difference in 'steady' force is the residue of the slow "
           "transient where the window ends, whose sign depends on the window, not a "
           "steady effect."),
    ]
    notes += pressure_note(p, m["static_force_lb"][0])
    return notes


def _thesis_rows_fg1(r: ExperimentResult | None, results: Results) -> list[Comparison]:
    """The thesis's statement on FG1 (4.2.3), in its two halves."""
    q = "FG1 trade-off: without FG1 the collision is more damped but the steady force higher"
    if r is None:
        return not_run_rows(FG1_TRADEOFF.name, [(q, "", "qualitative")])
    m, s = r.metrics, r.experiment
    md, static = m["min_damping_9state"], m["static_force_lb"]
    final, plat = m["final_force_lb"], m["plateau_force_lb"]
    return [
        fact_row(f"{q}: damping", "more damped without FG1",
                 f"ζ {md[0]:.3g} at FG1 = 0, {md[-1]:.3g} at the rule's FG1",
                 m["thesis_damping_statement_holds"], "the least damping falls as FG1 rises",
                 s, "FG1 feeds the force straight to the valve: it stiffens the contact loop",
                 evidence="qualitative", metric="thesis_damping_statement_holds"),
        fact_row(f"{q}: steady force", "higher without FG1",
                 f"static {static[0]:.4g} lb at every FG1; mean of the last "
                 f"{100 * r.settings.get('plateau_fraction', 0.2):g} % {plat[0]:.4g} lb "
                 f"without FG1, {plat[-1]:.4g} lb with it (last sample {final[0]:.4g}, "
                 f"{final[-1]:.4g})", m["thesis_steady_force_statement_holds"],
                 "the steady force higher at FG1 = 0", s,
                 "the computer's integrator rests only where FG F = rate, so FG1 cannot move "
                 "the steady force; a difference at the window's end is the slow transient",
                 evidence="qualitative", metric="thesis_steady_force_statement_holds"),
    ]


#: The headings of the FG1 sweep's metrics.
_FG1_LABELS = {
    **SHARED_LABELS,
    "FG1_rule": ("direct force gain FG1 by the gain-margin rule", "mA/lb"),
    "FG1_stability_limit": ("largest stable FG1", "mA/lb"),
    "damping_falls_with_FG1": ("damping falls as FG1 rises", ""),
    "end_force_higher_without_FG1": ("force at the end higher without FG1", ""),
    "plateau_force_higher_without_FG1": ("plateau force higher without FG1", ""),
    "static_force_spread_lb": ("spread of the static force over FG1", "lb"),
    "thesis_damping_statement_holds": ("the thesis's statement on damping holds", ""),
    "thesis_steady_force_statement_holds": ("the thesis's statement on the steady force "
                                            "holds", ""),
    "fg1_mA_lb": ("direct force gain FG1", "mA/lb"),
    "peak_force_lb": ("peak force", "lb"),
    "plateau_force_lb": ("plateau force (mean of the window's end)", "lb"),
    "static_force_lb": ("static force (DC gain of the loop)", "lb")}
FG1_TRADEOFF = Experiment(
    name="fg1-tradeoff", run=run_fg1_tradeoff,
    nullable_metrics=("ringing_hz", "contact_time_s"),
    description="Direct force gain FG1 from 0 to its gain-margin rule: contact damping "
                "against collision peak and steady force",
    settings=fine_settings(rate=0.25, barrier=0.05, duration=0.5) + (
        Setting("n_fg1", 9, "", "number of FG1 values", kind="int", low=2, high=200),
        Setting("fg1_max_mA_lb", None, "mA/lbf", "largest FG1 ('none': the gain-margin "
                "rule, rules.direct_force_gain)", kind="optional_float", low=0.0),
        Setting("plateau_fraction", 0.2, "", "share of the window at its end averaged as "
                "the quasi-steady force", low=0.01, high=1.0),
    ),
    group=GROUP,
    table=TableLayout(labels=_FG1_LABELS, index="fg1_mA_lb"),
    figures=fine_plots.plot_fg1_tradeoff,
    captions=(
        "Contact damping, peak force and steady force against FG1.",
        "The collision at {trace}."),
    thesis_rows=_thesis_rows_fg1)


# ----------------------------------------------------------------------------- collision-safety

def run_collision_safety(p: ParameterSet, settings: dict) -> ExperimentResult:
    """The computer fails in contact; is the sensor (and barrier) safe?

    Eight runs (:func:`.contact.failure_study`): failure ``frozen`` or ``lost`` x the
    pressure limit on or off x the analog FG1 path on or off. Metrics per scenario
    ``<failure>_<limit|nolimit>_<fg1|nofg1>_...`` (:class:`.contact.FailureRun`), and the
    bounds: static contact stiffness x command lead (frozen), rate x stiffness (lost), and
    ``D P_limit / R``.

    Parameters
    ----------
    p : ParameterSet
        Its ``sensor_full_scale_lb`` and ``sensor_safety_factor`` rate the sensor (the
        safety load is their product).
    settings : dict
        :func:`.settings.fine_settings` plus ``fail_s``, ``fg1_mA_lb``, ``relief_psi``.

    Returns
    -------
    ExperimentResult
    """
    barrier, fail_s, limit, t_contact = _failure_settings(p, settings)
    fg1_on = settings["fg1_mA_lb"]
    if fg1_on is None:
        fg1_on = p.FG1 if p.FG1 > 0 else rules.direct_force_gain(p).value
    full = p.sensor_full_scale_lb
    safe = full * p.sensor_safety_factor
    m: dict[str, object] = {"fail_s": fail_s, "full_scale_lb": full,
                            "safety_factor": p.sensor_safety_factor, "safety_load_lb": safe,
                            "FG1_on_mA_lb": fg1_on, "relief_psi": limit,
                            "pressure_limited_force_lb": contact.pressure_limited_force(p, limit)}
    groups = contact.failure_study(p, (fg1_on, 0.0), (limit, None), fail_s,
                                   lambda q: approach_scenario(q, settings), settings["rate"],
                                   barrier, full, safe, FINE_TRACE)
    traces = {}
    for fg1_name, group in zip(("fg1", "nofg1"), groups, strict=True):
        m[f"servo_stiffness_{fg1_name}_lb_rad"] = group.stiffness_lb_rad
        m[f"lost_slope_predicted_{fg1_name}_lb_s"] = group.lost_slope_lb_s
        for lim_name, runs in zip(("limit", "nolimit"), group.runs, strict=True):
            for failure, run in zip(scenarios.FAILURES, runs, strict=True):
                name = f"{failure}_{lim_name}_{fg1_name}"
                m.update({f"{name}_{k}": v for k, v in run.metrics.items()})
                traces[name] = run.trace
    notes = _safety_notes(p, settings, m, t_contact)
    return ExperimentResult(metrics=m, traces=traces, notes=notes)


def _failure_settings(p: ParameterSet, settings: dict) -> tuple[float, float, float, float]:
    """The barrier, failure time and pressure limit of collision-safety, checked; first contact."""
    barrier = collision_barrier(settings, COLLISION_SAFETY.name)
    fail_s, dt, end = settings["fail_s"], settings["dt_s"], settings["duration_s"]
    if not dt <= fail_s <= end - dt:
        raise SettingError(
            f"setting 'fail_s' = {fail_s:g} s: the failure must come at least one output step "
            f"after the start and before the end of the run (dt_s = {dt:g} s <= fail_s <= "
            f"duration_s - dt_s = {end - dt:g} s)")
    relief = settings["relief_psi"]
    if relief is not None and not relief > 0:
        raise SettingError(f"setting 'relief_psi' = {relief:g} psi: must be > 0 psi (the "
                           "pressure limit of the limited scenarios; 'none': the set's "
                           "pressure_limit_psi)")
    limit = relief if relief is not None else p.pressure_limit_psi
    if limit is None:
        raise SettingError("setting 'relief_psi' = none, and the set has no "
                           "pressure_limit_psi: give relief_psi (psi, > 0) for the limited "
                           "scenarios")
    # The computer is to fail in contact: the sensor must touch the barrier before.
    in_contact, t_contact = contact.first_contact(approach_scenario(p, settings), fail_s)
    if not in_contact:
        when = (f"at {t_contact:.4g} s" if math.isfinite(t_contact)
                else f"not within duration_s = {end:g} s")
        raise SettingError(
            f"setting 'fail_s' = {fail_s:g} s: the computer must fail in contact, and the "
            f"sensor first touches the barrier (barrier_rad = {barrier:g} rad, rate = "
            f"{settings['rate']:g} rad/s) {when}; give a later fail_s, a nearer barrier or "
            "a faster approach")
    return barrier, fail_s, limit, t_contact


def _safety_notes(p: ParameterSet, settings: dict, m: dict, t_contact: float) -> list[str]:
    fail_s, fg1_on, limit = m["fail_s"], m["FG1_on_mA_lb"], m["relief_psi"]
    full, safe = m["full_scale_lb"], m["safety_load_lb"]

    def verdict(name):
        if m[f"{name}_below_full_scale"]:
            return (f"stays below full scale within the run (peak "
                    f"{m[f'{name}_peak_force_lb']:.4g} lbf)")
        t1, t3 = m[f"{name}_time_to_full_scale_s"], m[f"{name}_time_to_safety_load_s"]
        return (f"reaches full scale {t1:.3g} s after the failure and "
                + (f"the safety load {t3:.3g} s after it" if math.isfinite(t3)
                   else f"stays below the safety load (peak {m[f'{name}_peak_force_lb']:.4g} lbf)"))

    rate = settings["rate"]
    notes = [
        f"The computer fails at {fail_s:g} s (first contact at {t_contact:.3g} s without a "
        "failure). "
        "Frozen: its command thc holds. Lost: it reads the force as 0 and its integrator "
        f"drives on at {rate:g} rad/s. FG1 ({fg1_on:.4g} mA/lbf) and the pressure limit "
        f"({limit:g} psi) are the analog path and the hardware, set (or not) from the start. "
        f"The sensor's rating is the parameter set's: full scale {full:g} lbf, factor of "
        f"safety {p.sensor_safety_factor:g} (safety load {safe:g} lbf).",
        f"Static contact stiffness of the position servo (DC gain thc -> F, leakage droop "
        f"included): {m['servo_stiffness_fg1_lb_rad']:.4g} lbf/rad with FG1, "
        f"{m['servo_stiffness_nofg1_lb_rad']:.4g} without (the sensor alone: {p.KC:.6g}).",
        f"Frozen command: the force settles to the servo stiffness times the command lead "
        f"(with FG1, {m['frozen_limit_fg1_command_lead_rad']:.4g} rad -> "
        f"{m['frozen_limit_fg1_static_bound_lb']:.4g} lbf); with FG1 and the limit it "
        + verdict("frozen_limit_fg1") + "; without either it " + verdict("frozen_nolimit_nofg1")
        + ". "
        + ("A frozen command is a safe failure in every configuration: the force stays "
           "below the sensor's full scale."
           if all(m[f"frozen_{a}_{b}_below_full_scale"] for a in ("limit", "nolimit")
                  for b in ("fg1", "nofg1"))
           else "A frozen command takes the force past the full scale in some "
                "configurations (see frozen_*_below_full_scale)."),
        f"Force reading lost, no pressure limit: the force grows without bound at "
        f"{m['lost_nolimit_fg1_force_slope_lb_s']:.4g} lbf/s with FG1 (rate x stiffness "
        f"{m['lost_slope_predicted_fg1_lb_s']:.4g}) and "
        f"{m['lost_nolimit_nofg1_force_slope_lb_s']:.4g} lbf/s without "
        f"({m['lost_slope_predicted_nofg1_lb_s']:.4g}); with FG1 it "
        + verdict("lost_nolimit_fg1") + "; without FG1 it " + verdict("lost_nolimit_nofg1")
        + ". FG1 only softens the servo: it slows the growth, it does not bound it.",
        f"Force reading lost, with the {limit:g} psi limit: the force stops near D P/R = "
        f"{m['pressure_limited_force_lb']:.4g} lbf; with FG1 it " + verdict("lost_limit_fg1")
        + "; without FG1 it " + verdict("lost_limit_nofg1") + ". "
        + ("At the limit the ideal relief removes the oil's damping and the arm rings on "
           "the sensor spring (end of the run with FG1: "
           f"{m['lost_limit_fg1_tail_force_range_lb'][0]:.4g} to "
           f"{m['lost_limit_fg1_tail_force_range_lb'][1]:.4g} lbf). "
           if m["lost_limit_fg1_peak_pressure_psi"] >= limit * (1 - 1e-9) else "")
        + ("The pressure limit alone keeps the sensor below full scale, with or without FG1."
           if m["lost_limit_fg1_below_full_scale"] and m["lost_limit_nofg1_below_full_scale"]
           else "The pressure limit does not keep the sensor below full scale."),
        "The valve current is not limited here (current_limit_mA "
        + ("none" if p.current_limit_mA is None else f"{p.current_limit_mA:g} mA")
        + "); after a lost reading the command runs away, so a real valve would saturate. "
        f"Without the limit the load pressure reaches "
        f"{m['lost_nolimit_nofg1_peak_pressure_psi']:.4g} psi, which no supply gives: the "
        "unlimited runs bound what the linear model allows, not what the rig would do.",
    ]
    return notes


COLLISION_SAFETY = Experiment(
    name="collision-safety", run=run_collision_safety,
    nullable_metrics=("*_time_to_full_scale_s", "*_time_to_safety_load_s"),
    description="The computer fails in contact (command frozen, or force reading lost), "
                "with and without the pressure limit and FG1: is the sensor safe?",
    settings=fine_settings(rate=0.25, barrier=0.05, duration=1.3) + (
        Setting("fail_s", 0.3, "s", "failure time (default: during the collision "
                "transient)", low=0.0),
        Setting("fg1_mA_lb", None, "mA/lbf", "FG1 of the 'with FG1' scenarios ('none': the "
                "set's, or the rule's if the set has none)", kind="optional_float", low=0.0),
        Setting("relief_psi", None, "psi", "pressure limit of the limited scenarios "
                "('none': the set's pressure_limit_psi)", kind="optional_float", low=0.0),
    ),
    group=GROUP,
    table=TableLayout(pivot=Pivot("prefix", None, {
        "frozen": "command frozen", "lost": "force reading lost",
        "limit": "{relief_psi} psi", "nolimit": "none", "fg1": "on", "nofg1": "off"},
        ("failure", "pressure limit", "FG1"), split=True,
        verdict=("below_safety_load", "safe", "UNSAFE")),
        labels={**SHARED_LABELS,
                "fail_s": ("the computer fails at", "s"),
                "full_scale_lb": ("sensor's full scale", "lb"),
                "safety_factor": ("sensor's safety factor", "× full scale"),
                "safety_load_lb": ("sensor's safety load", "lb"),
                "pressure_limited_force_lb": ("force the pressure limit allows", "lb"),
                "servo_stiffness_nofg1_lb_rad": ("servo stiffness without FG1", "lb/rad"),
                "force_at_failure_lb": ("force when the computer fails", "lb"),
                "peak_force_lb": ("peak force after the failure", "lb"),
                "peak_pressure_psi": ("peak load pressure after the failure", "psi"),
                "time_to_full_scale_s": ("full scale reached after the failure", "s"),
                "time_to_safety_load_s": ("safety load reached after the failure", "s"),
                "below_full_scale": ("below the full scale", ""),
                "tail_force_range_lb": ("force range at the end", "lb"),
                "force_slope_lb_s": ("force slope at the end", "lb/s"),
                "FG1_on_mA_lb": ("FG1 where it is on", "mA/lb"),
                "relief_psi": ("pressure limit where it is on", "psi"),
                "servo_stiffness_fg1_lb_rad": ("servo stiffness with FG1", "lb/rad"),
                "lost_slope_predicted_fg1_lb_s": (
                    "force slope after a lost reading, predicted, with FG1", "lb/s"),
                "lost_slope_predicted_nofg1_lb_s": (
                    "force slope after a lost reading, predicted, without FG1", "lb/s"),
                "command_lead_rad": ("command lead at the failure", "rad"),
                "static_bound_lb": ("static bound on the force", "lb")}),
    figures=fine_plots.plot_collision_safety,
    captions=(
        "Contact force when the computer fails during a collision: the command frozen "
        "(top) and the force reading lost (bottom).",))

#: This module's experiments, in the order of ``hydroservo list`` and of the report.
EXPERIMENTS = (SENSOR_STIFFNESS, FG1_TRADEOFF, COLLISION_SAFETY)
