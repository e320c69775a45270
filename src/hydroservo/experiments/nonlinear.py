"""The nonlinear plant against the linear one and the rig: the describing-function view
(``amplitude-response``) and each physical effect on the thesis's runs
(``nonlinear-effects``). Numerics: :mod:`hydroservo.analysis.nonlinear`; reasoning:
``docs/nonlinear-effects.md``.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis import nonlinear as nl
from ..catalog import load_parameters
from ..computer.scaling import CALIBRATION_RUNS
from ..errors import SettingError
from ..params import ParameterSet
from ..plots import nonlinear as nonlinear_plots
from .evidence import Comparison, Results, fact_row, not_run_rows
from .layout import SHARED_LABELS, Records, TableLayout
from .registry import (
    OVERRIDDEN_PARAMETERS,
    Experiment,
    ExperimentResult,
    Setting,
    resolve_cases,
)
from .settings import ZETA, designed, name_list, number_list

__all__ = ["GROUP", "AMPLITUDE_METRICS", "SATURATION_DROP", "frequency_settings",
           "run_amplitude_response", "AMPLITUDE_RESPONSE", "RUNS", "RUN_SETS",
           "RUN_METRICS", "run_nonlinear_effects", "NONLINEAR_EFFECTS", "EXPERIMENTS"]

GROUP = "nonlinear plant"

#: The metrics of one amplitude, listed per amplitude (NaN where its run left the range).
AMPLITUDE_METRICS = ("bandwidth_hz", "phase90_hz", "rolloff_db_per_decade", "dc_gain_db")

#: Relative bandwidth drop that marks the onset of saturation.
SATURATION_DROP = 0.1


def frequency_settings(of: str) -> tuple[Setting, ...]:
    """The sine runs' frequency grid: lowest, highest, how many (log spaced)."""
    return (Setting("f_min_hz", 1.0, "Hz", f"lowest frequency{of}", low=0.05, high=100.0),
            Setting("f_max_hz", 20.0, "Hz", f"highest frequency{of}", low=0.5, high=200.0),
            Setting("n_frequencies", 9, "", f"frequencies{of} (log spaced)", kind="int",
                    low=4, high=200))


def _frequencies(settings: dict) -> np.ndarray:
    lo, hi, n = settings["f_min_hz"], settings["f_max_hz"], settings["n_frequencies"]
    if not lo * 5 <= hi:
        raise SettingError(f"f_min_hz = {lo}, f_max_hz = {hi}: the range must span at least a "
                           "factor of 5 (the bandwidth, -90 deg and roll-off lie in it)")
    return np.geomspace(lo, hi, n)


def _amplitudes(settings: dict) -> np.ndarray:
    return number_list(settings["amplitudes_rad"], "amplitudes_rad", "amplitudes in rad",
                       unique=True)


def _runs(settings: dict) -> tuple[str, ...]:
    runs = RUNS if settings["runs"] == "all" else name_list(settings["runs"], "runs")
    bad = [r for r in runs if r not in RUNS]
    if bad or not runs:
        raise SettingError(f"setting 'runs' = {settings['runs']!r}: unknown run(s) "
                           f"{', '.join(bad) or 'none given'} (runs: {', '.join(RUNS)}, or "
                           "all)")
    return runs


def _check_cases(name: str, cases, *checks) -> None:
    """Each case's settings of a sweep of ``name`` through ``checks`` (no runs)."""
    for settings, _ in resolve_cases(name, cases):
        for check in checks:
            check(settings)


def _validate_amplitude_cases(params, cases) -> None:
    """``amplitude-response``'s ``validate_batch``: amplitudes and frequencies."""
    _check_cases(AMPLITUDE_RESPONSE.name, cases, _amplitudes, _frequencies)


def run_amplitude_response(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Bandwidth, -90 deg and roll-off against command amplitude (sine responses)."""
    q = designed(p, settings).params
    amps = _amplitudes(settings)
    f = _frequencies(settings)
    # The nonlinear plant is the point of this experiment: it runs on it unless the user
    # asks for the other with --set plant=linear (then the sine runs check the method).
    plant = q.plant if "plant" in settings.get(OVERRIDDEN_PARAMETERS, ()) else "nonlinear"
    r = nl.amplitude_response(q, amps, f, plant)
    lin = r["linear_metrics"]
    per = {k: [float(m[k]) for m in r["metrics"]] for k in AMPLITUDE_METRICS}
    left = [fail is not None for fail in r["failure"]]
    bw = np.array(per["bandwidth_hz"])
    ran = ~np.array(left)
    drop = [a for a, b, ok in zip(amps, bw, ran, strict=True)
            if ok and b < (1.0 - SATURATION_DROP) * lin["bandwidth_hz"]]
    out_of_range = [a for a, bad in zip(amps, left, strict=True) if bad]
    metrics = {
        "amplitude_rad": [float(a) for a in amps], **per,
        "linear_demand_psi": r["linear_demand_psi"], "left_physical_range": left,
        "linear_bandwidth_hz": lin["bandwidth_hz"], "linear_phase90_hz": lin["phase90_hz"],
        "linear_rolloff_db_per_decade": lin["rolloff_db_per_decade"],
        "small_amplitude_bandwidth_hz": per["bandwidth_hz"][0],
        "small_amplitude_phase90_hz": per["phase90_hz"][0],
        "fastest_bandwidth_hz": float(np.nanmax(bw)) if ran.any() else math.nan,
        "fastest_phase90_hz": (float(np.nanmax(np.array(per["phase90_hz"])[ran]))
                               if ran.any() else math.nan),
        "saturation_amplitude_rad": float(drop[0]) if drop else math.nan,
        "first_out_of_range_amplitude_rad": float(out_of_range[0]) if out_of_range
        else math.nan,
    }
    n_a, n_f = len(amps), len(f)
    gain = r["gain"]
    traces = {
        "describing_function": {
            "f_hz": np.tile(f, n_a), "amplitude_rad": np.repeat(amps, n_f),
            "mag_db": 20 * np.log10(np.abs(gain)).ravel(),
            "phase_deg": np.degrees(np.unwrap(np.angle(gain), axis=1)).ravel()},
        "linear": {"f_hz": f, "mag_db": 20 * np.log10(np.abs(r["linear_gain"])),
                   "phase_deg": np.degrees(np.unwrap(np.angle(r["linear_gain"])))},
    }
    notes = [f"TG = {q.TG:.4g}, PG = {q.PG:.4g}; plant {plant}. Each point is a "
             "simulated sine, its first harmonic after the transient "
             "(analysis/measured.py, docs/nonlinear-effects.md).",
             f"The linear model at the same {n_f} frequencies: bandwidth "
             f"{lin['bandwidth_hz']:.3g} Hz, -90 deg at {lin['phase90_hz']:.3g} Hz."]
    for a, fail in zip(amps, r["failure"], strict=True):
        if fail:
            notes.append(f"Amplitude {a:g} rad left the physical range {fail} (no numbers "
                         "for it).")
    if drop:
        notes.append(f"From {drop[0]:g} rad the bandwidth is more than "
                     f"{SATURATION_DROP:.0%} below the linear one: the supply saturates.")
    return ExperimentResult(parameters=q.to_dict(), metrics=metrics,
                            traces=traces, notes=notes)


#: The headings of the frequency response against amplitude.
_AMPLITUDE_LABELS = {
    **SHARED_LABELS,
    "amplitude_rad": ("command amplitude", "rad"),
    "bandwidth_hz": ("bandwidth (-3 dB)", "Hz"),
    "rolloff_db_per_decade": ("roll-off", "dB/decade"),
    "linear_demand_psi": ("load pressure the linear model demands", "psi"),
    "left_physical_range": ("left the plant's physical range", ""),
    "linear_bandwidth_hz": ("bandwidth of the linear model", "Hz"),
    "linear_phase90_hz": ("-90 deg frequency of the linear model", "Hz"),
    "linear_rolloff_db_per_decade": ("roll-off of the linear model", "dB/decade"),
    "small_amplitude_bandwidth_hz": ("bandwidth at the smallest amplitude", "Hz"),
    "small_amplitude_phase90_hz": ("-90 deg frequency at the smallest amplitude", "Hz"),
    "fastest_bandwidth_hz": ("largest bandwidth over the amplitudes", "Hz"),
    "fastest_phase90_hz": ("largest -90 deg frequency over the amplitudes", "Hz"),
    "saturation_amplitude_rad": ("smallest amplitude whose bandwidth drops", "rad"),
    "first_out_of_range_amplitude_rad": ("smallest amplitude out of the physical range",
                                         "rad")}
AMPLITUDE_RESPONSE = Experiment(
    name="amplitude-response", run=run_amplitude_response,
    table=TableLayout(labels=_AMPLITUDE_LABELS),
    description="Bandwidth, -90 deg and roll-off against command amplitude on the "
                "nonlinear plant (sine responses, first harmonic)",
    group=GROUP,
    validate_batch=_validate_amplitude_cases,
    nullable_metrics=(*AMPLITUDE_METRICS, "saturation_amplitude_rad",
                      "first_out_of_range_amplitude_rad", "fastest_*", "small_amplitude_*",
                      "linear_*"),
    settings=(ZETA,
              Setting("amplitudes_rad", "0.001,0.01,0.03,0.06,0.1", "",
                      "command amplitudes, rad (comma-separated)", kind="str"),
              *frequency_settings(""),
              ),
    figures=nonlinear_plots.plot_amplitude_response,
    captions=(
        "Bandwidth and -90 deg frequency of th/thc against command amplitude, nonlinear "
        "plant; the linear model dashed, the rig's oscilloscope values dotted (a "
        "comparison, not a target).",
        "First-harmonic gain and phase of th/thc per amplitude; the linear model "
        "dashed."))


# ------------------------------------------------------------------ nonlinear-effects

#: The runs of nonlinear-effects and the parameter set each starts from.
RUNS = ("ringing", "worn-contact", "worn-friction", "step", "bandwidth", "rig")
RUN_SETS = {"ringing": "nominal", "worn-contact": "worn-as-read",
            "worn-friction": "worn-as-read", "step": "nominal", "bandwidth": "nominal",
            "rig": "worn"}
#: The numbers kept per row of each run (the rest of a run's output is its trace).
RUN_METRICS = {
    "ringing": ("peak_force_lb", "end_min_lb", "end_max_lb", "end_pp_lb", "decay",
                "peak_pressure_psi"),
    "worn-contact": ("peak_force_lb", "end_mean_lb", "end_pp_lb"),
    "worn-friction": ("peak_force_lb", "end_mean_lb", "end_pp_lb", "coulomb_share"),
    "step": ("peak_pressure_psi", "max_chamber_psi", "min_abs_psia", "cavitating_s",
             "rise_time_s", "overshoot_pct", "final_value_rad"),
    "bandwidth": ("bandwidth_hz", "phase90_hz", "rolloff_db_per_decade"),
    "rig": ("agreement", "max_amplitude_lb"),
}


def _bandwidth_run(p: ParameterSet, plant: str, amplitude: float, f: np.ndarray) -> dict:
    r = nl.amplitude_response(p, [amplitude], f, plant, progress=False)
    if r["failure"][0]:
        return {"verdict": "leaves the physical range", "failure": r["failure"][0]}
    m = r["metrics"][0]
    return {"bandwidth_hz": m["bandwidth_hz"], "phase90_hz": m["phase90_hz"],
            "rolloff_db_per_decade": m["rolloff_db_per_decade"], "verdict": "ran"}


def run_nonlinear_effects(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Each effect alone over the plain orifice plant, and all together, on the runs."""
    runs = _runs(settings)
    sets = {name: load_parameters(name) for name in set(RUN_SETS.values())}
    nominal, worn = sets["nominal"], sets["worn-as-read"]
    clearance = nl.wear_clearance_ratio(nominal, worn)
    gains = designed(nominal, settings).params
    f = _frequencies(settings)
    rows, traces = [], {}
    for run in runs:
        base = gains if run in ("step", "bandwidth") else sets[RUN_SETS[run]]
        if run == "worn-friction":
            # How much friction the printed worn set needs to sit still in contact.
            for share in nl.FRICTION_SCAN:
                got = nl.worn_contact(base.replace(**nl.friction_overrides(
                    share, 1.5 * share)), "nonlinear")
                rows.append({"run": run, "effect": f"friction {share:.1%}",
                             "verdict": got["verdict"], "coulomb_share": share,
                             **{k: float(got.get(k, math.nan)) for k in RUN_METRICS[run]
                                if k != "coulomb_share"}})
            continue
        for effect in nl.EFFECTS:
            q, plant = nl.effect_params(base, effect, clearance)
            if run == "ringing":
                got = nl.collision_ringing(q, plant)
            elif run == "worn-contact":
                got = nl.worn_contact(q, plant)
            elif run == "step":
                got = nl.step_effect(q, plant)
            elif run == "rig":
                got = nl.rig_limit_cycles(q, plant)
            else:
                got = _bandwidth_run(q, plant, settings["amplitude_rad"], f)
            row = {"run": run, "effect": effect.name, "verdict": got["verdict"],
                   **{k: float(got.get(k, math.nan)) for k in RUN_METRICS[run]}}
            if run == "rig":
                row["limit_cycle_runs"] = got.get("limit_cycle_runs", "")
            rows.append(row)
            if "trace" in got and run in ("ringing", "worn-contact"):
                traces[f"{run}_{effect.name}"] = got["trace"]
    if "step" in runs:
        # The step with and without cavitation, and with a relief: both chambers.
        chambers, pressure_traces = nl.step_chambers(gains)
        traces.update({f"step_{case}": tr for case, tr in pressure_traces.items()})
    metrics = {"rows": rows, "clearance_ratio": clearance,
               "friction_coulomb_share": nl.FRICTION_SHARES[0],
               "friction_breakaway_share": nl.FRICTION_SHARES[1],
               "relief_share": nl.RELIEF_SHARE, "amplitude_rad": settings["amplitude_rad"],
               "backlash_rad": nl.BACKLASH_RAD, "air_fraction": gains.air_fraction}
    if "step" in runs:
        metrics.update({"step_chambers": chambers, "supply_psi": gains.Ps,
                        "actuator_rating_psi": gains.actuator_rating_psi,
                        "vapour_pressure_psia": gains.vapour_pressure_psia})
    metrics.update(_answers(rows))
    notes = [f"{e.name}: {e.doc}." for e in nl.EFFECTS]
    if "step" in runs:
        notes.append(
            "The step's chambers (nonlinear plant, the chambers row's plant): "
            + "; ".join(f"{name}: {doc}" for name, doc, _ in nl.STEP_CASES)
            + f". Free air {gains.air_fraction:g} of the volume at one atmosphere; vapour "
            f"pressure {gains.vapour_pressure_psia:g} psi absolute; a chamber within "
            f"{gains.vapour_band_psi:g} psi of it is cavitating; rating "
            f"{gains.actuator_rating_psi:g} psi. Cavitation and over-pressure are integrated "
            "through (docs/nonlinear.md).")
    notes.append(f"Wear: clearance ratio {clearance:.3g} = (zH worn-as-read / zH nominal)"
                 "^(1/3), the thesis's own wear step once more.")
    notes.append("Backlash is not in the 'all' row: 'all' stays the effects it had before "
                 "backlash was modelled.")
    return ExperimentResult(metrics=metrics, traces=traces, notes=notes)


def _answers(rows: list[dict]) -> dict:
    """The scalar answers the report states (computed from the rows)."""
    def verdict(run, effect):
        return next((r["verdict"] for r in rows if r["run"] == run and r["effect"] == effect),
                    "not run")

    out = {}
    ringing = [r["effect"] for r in rows if r["run"] == "ringing" and r["effect"] != "linear"
               and r["verdict"] in ("damped", "decays")]
    out["ringing_damped_by"] = ", ".join(ringing) if ringing else "none"
    out["ringing_linear_verdict"] = verdict("ringing", "linear")
    out["worn_linear_verdict"] = verdict("worn-contact", "linear")
    out["worn_friction_verdict"] = verdict("worn-contact", "friction")
    out["worn_all_verdict"] = verdict("worn-contact", "all")
    stable = [r["coulomb_share"] for r in rows
              if r["run"] == "worn-friction" and r["verdict"] == "stable"]
    out["worn_stable_from_coulomb_share"] = min(stable) if stable else math.nan
    bw = [r for r in rows if r["run"] == "bandwidth" and np.isfinite(r["bandwidth_hz"])]
    if bw:
        best = max(bw, key=lambda r: r["bandwidth_hz"])
        out["fastest_effect"] = best["effect"]
        out["fastest_effect_bandwidth_hz"] = best["bandwidth_hz"]
        out["fastest_effect_phase90_hz"] = best["phase90_hz"]
    return out


def _validate_effects_cases(params, cases) -> None:
    """``nonlinear-effects``'s ``validate_batch``: runs and frequencies."""
    _check_cases(NONLINEAR_EFFECTS.name, cases, _runs, _frequencies)


def _thesis_rows_effects(r: ExperimentResult | None, results: Results) -> list[Comparison]:
    """The calibration runs A-E on the nonlinear plant (its rig run): the runs that cycle,
    against the rig's, for the linear plant and for every effect together."""
    q = f"rig: runs A-E that limit-cycle, set {RUN_SETS['rig']}"
    if r is None:
        return not_run_rows(NONLINEAR_EFFECTS.name, [(q, "", "rig")])
    rig = [row for row in r.metrics["rows"] if row["run"] == "rig"]
    if not rig:  # run without its rig run (--set runs=...)
        return []
    observed = " ".join(name for name, *_, seen in CALIBRATION_RUNS if seen)
    others = "; ".join(f"{row['effect']}: {row['limit_cycle_runs']}" for row in rig
                       if row["effect"] not in ("linear", "all"))
    out = []
    for row in rig:
        if row["effect"] not in ("linear", "all"):
            continue
        n = int(row["agreement"])
        plant = ("the linear plant" if row["effect"] == "linear" else
                 "the nonlinear plant, every effect but backlash")
        cycling = row["limit_cycle_runs"]
        out.append(fact_row(
            f"{q}: {plant}", f"runs {observed}",
            "no run" if cycling in ("", "none") else f"runs {cycling}",
            n == len(CALIBRATION_RUNS),
            "the same runs cycle", r.experiment,
            f"agrees on {n} of {len(CALIBRATION_RUNS)} with the set {RUN_SETS['rig']!r}, whose "
            "zH comes from the contact-damping rule, not from these runs (the 5 of 5 of the "
            "digital rig's rows is the set fitted to them); the other effects: " + others,
            # the set was not fitted to runs A-E: a prediction of the rig's observation
            evidence="rig"))
    return out


#: The headings of the nonlinear effects' metrics and of their records' fields.
_EFFECTS_LABELS = {
    **SHARED_LABELS,
    "clearance_ratio": ("seal clearance ratio the wear stands for", "× nominal"),
    "friction_coulomb_share": ("Coulomb friction", "of rated torque"),
    "friction_breakaway_share": ("breakaway friction", "of rated torque"),
    "relief_share": ("relief cracking pressure", "of supply"),
    "amplitude_rad": ("command amplitude of the bandwidth run", "rad"),
    "backlash_rad": ("backlash (total dead band)", "rad"),
    "air_fraction": ("free air at one atmosphere", "of the volume"),
    "supply_psi": ("supply pressure", "psi"),
    "actuator_rating_psi": ("actuator's rated pressure", "psi"),
    "vapour_pressure_psia": ("vapour pressure of the oil", "psi abs"),
    "ringing_damped_by": ("effects that damp the ringing", ""),
    "ringing_linear_verdict": ("ringing, linear plant", ""),
    "worn_linear_verdict": ("worn seal in contact, linear plant", ""),
    "worn_friction_verdict": ("worn seal in contact, with friction", ""),
    "worn_all_verdict": ("worn seal in contact, every effect", ""),
    "worn_stable_from_coulomb_share": ("least Coulomb friction that holds the worn seal",
                                       "of rated torque"),
    "fastest_effect": ("effect with the largest bandwidth", ""),
    "fastest_effect_bandwidth_hz": ("its bandwidth", "Hz"),
    "fastest_effect_phase90_hz": ("its -90 deg frequency", "Hz"),
    "effect": ("effect", ""), "verdict": ("verdict", ""),
    "peak_force_lb": ("peak force", "lb"),
    "end_min_lb": ("least force at the end", "lb"),
    "end_max_lb": ("largest force at the end", "lb"),
    "end_mean_lb": ("mean force at the end", "lb"),
    "rise_time_s": ("rise time (10 to 90 %)", "s"),
    "overshoot_pct": ("overshoot", "%"),
    "bandwidth_hz": ("bandwidth (-3 dB)", "Hz"),
    "rolloff_db_per_decade": ("roll-off", "dB/decade"),
    "max_amplitude_lb": ("largest limit-cycle amplitude", "lb"),
    "case": ("case", ""), "chamber": ("chamber", ""),
    "max_psi": ("highest pressure", "psi"),
    "over_supply_psi": ("highest over the supply", "psi"),
    "over_rating_psi": ("highest over the rating", "psi"),
    "above_supply_s": ("time above the supply", "s"),
    "above_rating_s": ("time above the rating", "s")}
NONLINEAR_EFFECTS = Experiment(
    name="nonlinear-effects", run=run_nonlinear_effects,
    description="What each effect of the nonlinear plant (orifices, chambers, wear, "
                "friction, relief, backlash) changes on the thesis's runs, one at a time and "
                "together",
    group=GROUP,
    validate_batch=_validate_effects_cases,
    nullable_metrics=("rows", "step_chambers", "fastest_effect*",
                      "worn_stable_from_coulomb_share"),
    settings=(ZETA,
              Setting("runs", "all", "", "runs, comma-separated: ringing, worn-contact, "
                      "worn-friction, step, bandwidth, rig (or all)", kind="str"),
              Setting("amplitude_rad", 0.01, "rad", "command amplitude of the bandwidth run",
                      low=1e-6, high=1.0),
              *frequency_settings(" of the bandwidth run")),
    table=TableLayout(labels=_EFFECTS_LABELS, records={"rows": Records(
        by=("run",), keys=("effect",),
        labels={"run": {
            "ringing": "ringing: the passive collision held at the pressure limit",
            "worn-contact": "worn-contact: the worn-seal set as printed, in contact",
            "worn-friction": "worn-friction: the worn seal in contact against the friction",
            "step": "step: the gross step",
            "bandwidth": "bandwidth: the first-harmonic frequency response",
            "rig": "rig: the calibration collisions A-E on the digital rig"}},
        headings={"end_pp_lb": ("end ripple", "lb"), "decay": ("ripple ratio", ""),
                  "peak_pressure_psi": ("peak |dP|", "psi"),
                  "max_chamber_psi": ("highest chamber", "psi"),
                  "min_abs_psia": ("lowest chamber", "psi abs"),
                  "cavitating_s": ("cavitating", "s"),
                  "coulomb_share": ("Coulomb share", ""),
                  "agreement": ("runs agreeing", "of 5"),
                  "limit_cycle_runs": ("cycling runs", "")},
        wrap=("verdict",), never=False),
        "step_chambers": Records(
            keys=("case", "chamber"),
            headings={"cavitating_s": ("cavitating", "s"),
                      "min_abs_psia": ("lowest", "psi abs"),
                      "max_psi": ("highest", "psi"),
                      "over_supply_psi": ("over supply", "psi"),
                      "over_rating_psi": ("over rating", "psi"),
                      "above_supply_s": ("above supply", "s"),
                      "above_rating_s": ("above rating", "s")},
            wrap=("verdict",), never=False)}),
    figures=nonlinear_plots.plot_nonlinear_effects,
    captions=(
        "The passive collision (0.25 rad/s) held at the pressure limit, one curve per "
        "effect.",
        "The worn-seal set as printed (zH 0.9) in contact at 0.0324 rad/s, one curve "
        "per effect.",
        "The 1.047 rad gross step on the nonlinear plant: the chamber pressures P1 and P2 "
        "with the default free air, with none, and with a cross-port relief at the "
        "actuator's rating; the supply, the rating and the vapour floor marked."),
    thesis_rows=_thesis_rows_effects)

#: This module's experiments, in the order of ``hydroservo list`` and of the report.
EXPERIMENTS = (AMPLITUDE_RESPONSE, NONLINEAR_EFFECTS)
