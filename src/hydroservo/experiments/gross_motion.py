"""Gross motion (thesis Section 3): loop design, step response, frequency response.

Every experiment computes TG and PG by the rules of :mod:`hydroservo.design` unless the
user gives them (``--set TG=0.5 --set PG=14.6``): then it evaluates those gains.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis import nonlinear as nl
from ..analysis import poles as pl
from ..analysis import response
from ..analysis import rootlocus as rl
from ..analysis.measured import measured_position_response
from ..design import rules
from ..errors import SettingError
from ..model.loops import servo_loop
from ..params import ParameterSet
from ..plots import gross as gross_plots
from ..sim import scenarios
from ..sim.simulate import simulate
from ..thesis import (
    ANALYSIS_BANDWIDTH_HZ,
    ANALYSIS_PHASE90_HZ,
    ANALYSIS_ROLLOFF_DB_PER_DECADE,
    DOMINANT_WN_RAD_S,
    DOMINANT_ZETA,
    RIG_BANDWIDTH_HZ,
    RIG_PHASE90_HZ,
    RIG_ROLLOFF_DB_PER_DECADE,
    TG_MEETING_POINT_RAD_S,
    THESIS_BANDWIDTH_ERROR_PCT,
    TIME_CONSTANT_S,
)
from .evidence import (
    COMPUTED_TOL_PCT,
    READ_TOL_PCT,
    Comparison,
    Results,
    fact_row,
    info_row,
    not_run_rows,
    number_row,
    pole_row,
)
from .layout import SHARED_LABELS, TableLayout, ThesisMark
from .registry import Experiment, ExperimentResult, Setting
from .settings import STEP_AMPLITUDE, ZETA, designed, pairs, step_amplitude

__all__ = ["GROUP", "run_gross_design", "run_gross_step", "run_gross_frequency",
           "GROSS_DESIGN", "GROSS_STEP", "GROSS_FREQUENCY", "EXPERIMENTS"]

GROUP = "gross motion"


def run_gross_design(p: ParameterSet, settings: dict) -> ExperimentResult:
    """TG and PG by the rules (or as given), with the loops' poles and zeros."""
    g = designed(p, settings)
    dom = g.dominant
    wn = float(pl.natural_frequency(dom[0]))
    zeta = float(pl.damping_ratio(dom[0]))
    L_rate = g.TG.open_loop
    table = pl.pole_table(g.PG.closed_loop_poles)
    notes = [f"TG = {g.TG.value:.4g} mA s/rad: {g.TG.rule}.",
             f"PG = {g.PG.value:.4g} mA/rad: {g.PG.rule}.",
             "The thesis picked TG = 0.5 and PG = 14.6 by the same rules, read off plots."]
    lo, hi = rules.PG_ZETA_WINDOW
    if not lo <= zeta <= hi:
        notes.append(f"The dominant damping {zeta:.3f} lies outside the thesis window "
                     f"{lo}-{hi}.")
    L_pos = g.PG.open_loop
    return ExperimentResult(
        parameters=g.params.to_dict(),
        metrics={
            "TG": g.TG.value, "PG": g.PG.value,
            "rate_loop_open_poles": pairs(L_rate.poles()),
            "rate_loop_zeros": pairs(L_rate.zeros()),
            "rate_loop_closed_poles": pairs(g.TG.closed_loop_poles),
            # The pole table, slowest first: poles, wn, zeta, time constant.
            "closed_loop_poles": [[r["re"], r["im"]] for r in table],
            "closed_loop_wn_rad_s": [r["wn_rad_s"] for r in table],
            "closed_loop_zeta": [r["zeta"] for r in table],
            "closed_loop_tau_s": [r["tau_s"] for r in table],
            "dominant_zeta": zeta, "dominant_wn_rad_s": wn,
            "time_constant_s": float(1.0 / (zeta * wn)),
            "position_loop_open_poles": pairs(L_pos.poles()),
            "position_loop_zeros": pairs(L_pos.zeros()),
        },
        traces={"rate_locus": rl.locus_columns(rl.root_locus_data(L_rate)),
                "position_locus": rl.locus_columns(rl.root_locus_data(L_pos))},
        notes=notes,
    )


def run_gross_step(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Step response by exact transitions and by RK4, with its metrics."""
    q = designed(p, settings).params
    amp, t_end, dt = step_amplitude(settings), settings["duration_s"], settings["dt_s"]
    if t_end < 10 * dt:
        raise SettingError(f"duration_s = {t_end} with dt_s = {dt}: fewer than 10 samples; "
                           "lengthen the run or shorten the step")
    rk4_step = settings["rk4_step_s"]
    if rk4_step is not None and rk4_step > dt:
        raise SettingError(f"rk4_step_s = {rk4_step}: must not exceed dt_s = {dt}")
    scenario = scenarios.step(q, amp, t_end, dt, settings["limits"])
    exact = simulate(scenario)
    rk4 = simulate(scenario, method="rk4", rk4_step_s=rk4_step)
    th, th_rk4 = exact.state("th"), rk4.state("th")
    m = response.step_metrics(exact.t, th, final_value=amp)
    diff = float(np.max(np.abs(th - th_rk4)) / amp)
    dP = exact.state("dP")
    peak_dP = float(np.max(np.abs(dP)))
    limit = q.pressure_limit_psi
    beyond = limit is not None and peak_dP > limit
    flags = {} if limit is None else {"peak_pressure_over_limit": peak_dP / limit,
                                      "beyond_rig_limits": beyond}
    beyond_note = ([f"Beyond the rig: the linear step asks {peak_dP:,.0f} psi, "
                    f"{peak_dP / limit:.1f} times the {limit:g} psi supply; the rig would "
                    "saturate, so its response would be slower than this one."]
                   if beyond else [])
    metrics = {"rise_time_s": m["rise_time_s"], "overshoot_pct": m["overshoot_pct"],
               "settling_time_s": m["settling_time_s"], "final_value_rad": float(th[-1]),
               "peak_time_s": m["peak_time_s"], "rk4_vs_exact_max_rel": diff,
               "peak_pressure_psi": float(np.max(np.abs(dP))),
               "peak_current_mA": float(np.max(np.abs(exact.output("i")))), **flags}
    trace = {"t_s": exact.t, "thc_rad": np.full_like(th, amp), "th_rad": th,
             "th_rk4_rad": th_rk4, "th_dot_rad_s": exact.state("th_dot"), "dP_psi": dP,
             "i_mA": exact.output("i")}
    notes = _step_notes(q, settings, rk4_step, diff, beyond_note)
    if q.plant == "nonlinear":
        # Cavitation and over-pressure, integrated through: how far each chamber went.
        chambers = nl.chamber_metrics(exact)
        metrics.update(chambers)
        trace.update({"P1_psi": exact.output("P1"), "P2_psi": exact.output("P2")})
        notes.append(_chamber_note(q, chambers))
    return ExperimentResult(parameters=q.to_dict(), metrics=metrics, traces={"step": trace},
                            notes=notes)


def _chamber_note(q: ParameterSet, m: dict) -> str:
    """The chambers' excursions of a nonlinear step, in words."""
    words = []
    for name in nl.CHAMBERS:
        cav = m[f"{name}_cavitating_s"]
        words.append(f"{name} from {m[f'{name}_min_abs_psia']:.4g} psi absolute to "
                     f"{m[f'{name}_max_psi']:,.0f} psi"
                     + (f", cavitating {cav:.3g} s" if cav > 0 else ""))
    return (f"Chambers ({nl.pressure_verdict(m, q)}): " + "; ".join(words)
            + f". Supply {q.Ps:g} psi, the actuator's rating {q.actuator_rating_psi:g} psi, "
            f"free air {q.air_fraction:g}, vapour pressure {q.vapour_pressure_psia:g} psi "
            "absolute: the plant integrates through cavitation and over-pressure "
            "(docs/nonlinear.md).")


def _step_notes(q: ParameterSet, settings: dict, rk4_step, diff: float, beyond_note: list
                ) -> list[str]:
    """The notes of gross-step: how it was integrated, and which plant."""
    if q.plant == "nonlinear":
        return [f"TG = {q.TG:.4g}, PG = {q.PG:.4g}. Nonlinear plant (docs/nonlinear.md): "
                "RK4 by its step rule in both runs"
                + ("" if rk4_step is None else f" (the second at most {rk4_step:g} s)")
                + f", which agree to {diff:.1e} of the step; the pressures come from the "
                "orifices, not from a clamp.",
                "With the spool travel limit (current_limit_mA) of the parameter set."
                if settings["limits"] else "No spool travel limit (--set limits=true keeps "
                "the set's current_limit_mA)."]
    return [f"TG = {q.TG:.4g}, PG = {q.PG:.4g}. RK4 (the thesis's integrator; step "
            + ("chosen fine enough for round-off" if rk4_step is None
               else f"{rk4_step:g} s") +
            f") and the exact transition agree to {diff:.1e} of the step.",
            "With the pressure and current limits of the parameter set."
            if settings["limits"] else
            "Linear model, as the thesis simulated it: the peak pressure and current show "
            "how far a real rig would saturate on this step (--set limits=true keeps the "
            "pressure limit).", *beyond_note]


#: The band of the roll-off rows: from the bandwidth to this multiple of it (an octave).
ROLLOFF_OCTAVES = 2.0


def run_gross_frequency(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Closed-loop th/thc frequency response: bandwidth, -90 deg, roll-off."""
    q = designed(p, settings).params
    if not settings["f_min_hz"] * 10 <= settings["f_max_hz"]:
        raise SettingError(f"f_min_hz = {settings['f_min_hz']}, f_max_hz = "
                           f"{settings['f_max_hz']}: the range must span at least a decade")
    if q.plant == "nonlinear":
        # The nonlinear plant's response depends on the amplitude: measured, as on the rig.
        f = np.logspace(np.log10(settings["f_min_hz"]), np.log10(settings["f_max_hz"]),
                        settings["n_measured"])
        amp = settings["amplitude_rad"]
        mag, phase, fm = measured_position_response(q, f, amp)
        how = [f"Nonlinear plant: measured with a {amp:g} rad sine command at {len(f)} "
               "frequencies (the engine's simulated response, not a linearization)."]
    else:
        f = np.logspace(np.log10(settings["f_min_hz"]), np.log10(settings["f_max_hz"]), 400)
        mag, phase, fm = response.position_response(servo_loop(q, contact=False), f)
        how = []
    notes = [f"TG = {q.TG:.4g}, PG = {q.PG:.4g}.", *how,
             "The rig measured a 5.2 Hz bandwidth, -90 deg at 4.5 Hz and -20 dB/decade "
             "roll-off; the thesis blames unchecked valve data and a strip-chart reading of "
             "wH and zH for the model being slower."]
    # The roll-off both of the thesis's rows are read over: the octave above the bandwidth,
    # the only stretch of a 0.1-20 Hz plot (or a scope sweep to 10 Hz) past the -3 dB point
    # where a slope can be read; a decade out the model's pair gives its -40 asymptote.
    band = (fm["bandwidth_hz"], ROLLOFF_OCTAVES * fm["bandwidth_hz"])
    octave = response.slope_between(f, 20 * np.log10(mag), band)
    missing = [k for k in ("bandwidth_hz", "phase90_hz", "rolloff_db_per_decade")
               if not np.isfinite(fm[k])] + ([] if np.isfinite(octave) else
                                             ["rolloff_octave_db_per_decade"])
    if missing:
        notes.append(f"Not reached in {settings['f_min_hz']:g}-{settings['f_max_hz']:g} Hz: "
                     f"{', '.join(missing)} (widen the range).")
    return ExperimentResult(
        parameters=q.to_dict(),
        metrics={"bandwidth_hz": fm["bandwidth_hz"], "phase90_hz": fm["phase90_hz"],
                 "rolloff_db_per_decade": fm["rolloff_db_per_decade"],
                 "rolloff_octave_db_per_decade": octave,
                 "rolloff_range_hz": [float(band[0]), float(band[1])],
                 "dc_gain_db": fm["dc_gain_db"], "peak_db": fm["peak_db"]},
        traces={"bode": {"f_hz": f, "mag": mag, "mag_db": 20 * np.log10(mag),
                         "phase_deg": np.degrees(phase)}},
        notes=notes,
    )



# ------------------------------------------------------------------ rows of the summary

def _thesis_rows_design(r: ExperimentResult | None, results: Results) -> list[Comparison]:
    if r is None:
        return not_run_rows(GROSS_DESIGN.name,
                            [("rate-loop open-loop poles: hydraulics", "rad/s", "input")])
    m, s = r.metrics, r.experiment
    open_poles = m["rate_loop_open_poles"]
    zeta, wn = m["dominant_zeta"], m["dominant_wn_rad_s"]
    dominant = max((complex(re, im) for re, im in m["closed_loop_poles"]),
                   key=lambda z: (z.real, z.imag))
    meet = max(re for re, im in m["rate_loop_closed_poles"] if re > -200)
    wd_thesis = 29.62 * math.sqrt(1 - 0.746 ** 2)
    return [
        pole_row("rate-loop open-loop poles: hydraulics", complex(-19.6, 34.0), open_poles,
                 COMPUTED_TOL_PCT, s, evidence="input"),
        pole_row("rate-loop open-loop poles: servovalve",
                 complex(-251, 435), open_poles, COMPUTED_TOL_PCT, s, evidence="input"),
        pole_row("rate-loop open-loop poles: tachometer lag filter",
                 complex(-490.0, 0), open_poles, COMPUTED_TOL_PCT, s, evidence="input"),
        pole_row("rate-loop open-loop poles: lead zero of the rate lead/lag",
                 complex(-29.5, 0), m["rate_loop_zeros"],
                 COMPUTED_TOL_PCT, s, evidence="input"),
        pole_row("rate-loop open-loop poles: lag pole of the rate lead/lag",
                 complex(-628.0, 0), open_poles,
                 COMPUTED_TOL_PCT, s, evidence="input"),
        fact_row("order of the rate loop", "6", str(len(open_poles)), len(open_poles) == 6,
                 "equal", s, "six open-loop poles: hydraulics, valve, tach lag, lead/lag lag",
                 evidence="thesis-arithmetic"),
        number_row("TG chosen where the hydraulic poles meet on the real axis", 0.5, m["TG"],
                   "mA s/rad", COMPUTED_TOL_PCT, s, "the same breakaway rule, solved instead "
                   "of read off the locus", evidence="thesis-arithmetic"),
        number_row("TG chosen where the hydraulic poles meet on the real axis: the meeting "
                   "point", -83.2, meet, "rad/s", COMPUTED_TOL_PCT, s,
                   "the double real pole at the breakaway gain", evidence="thesis-arithmetic"),
        pole_row("lag pole of the lead/lag with TG 0.5 (rate loop closed)", complex(-706.0, 0),
                 m["rate_loop_closed_poles"], COMPUTED_TOL_PCT, s, evidence="thesis-arithmetic"),
        number_row("PG for a dominant damping between 0.7 and 0.8", 14.6, m["PG"], "mA/rad",
                   COMPUTED_TOL_PCT, s, "PG for damping 0.75 exactly, the middle of the "
                   "thesis's window", evidence="thesis-arithmetic"),
        number_row("dominant damping ratio, natural frequency: damping", 0.746, zeta, "",
                   COMPUTED_TOL_PCT, s, "the rule aims at 0.75; the thesis's PG 14.6 gives "
                   "0.746", evidence="thesis-arithmetic"),
        number_row("dominant damping ratio, natural frequency: natural frequency", 29.62, wn,
                   "rad/s", COMPUTED_TOL_PCT, s, "the dominant pair at the rule's PG",
                   evidence="thesis-arithmetic"),
        number_row("time constant", 0.05, m["time_constant_s"], "s", 10.0, s,
                   "1/(ζ ωn) of the dominant pair; the thesis prints one digit",
                   "1/(ζ ωn) = 1/(0.746 × 29.62 rad/s) = 0.0453 s: the thesis's own numbers "
                   "give 0.045 s, printed as 0.05 s", "±10 % (one printed digit)",
                   evidence="thesis-arithmetic"),
        # 3.2.5 prints 22.1 rad/s under a symbol the scan lost: it is zeta x wn (the decay
        # rate: tau = 1/22.1 = 0.045 s), not the damped frequency wn sqrt(1 - zeta^2)
        number_row("a frequency whose symbol the scan lost: ζ ωn of the dominant pair", 22.1,
                   -dominant.real, "rad/s", COMPUTED_TOL_PCT, s,
                   "the thesis's 22.1 rad/s is ζ ωn of its own ζ and ωn, the rate the "
                   "time constant inverts",
                   f"ζ ωn = 0.746 × 29.62 = {0.746 * 29.62:.2f} rad/s (τ = 1/22.1 = 0.045 s, "
                   f"printed 0.05 s); the damped frequency ωn √(1-ζ²) would be "
                   f"{wd_thesis:.2f} rad/s, the model's {abs(dominant.imag):.4g} rad/s",
                   evidence="thesis-arithmetic"),
    ]


def _thesis_rows_step(r: ExperimentResult | None, results: Results) -> list[Comparison]:
    if r is None:
        return not_run_rows(GROSS_STEP.name, [("step response", "", "qualitative")])
    m = r.metrics
    return [info_row("step response", "curve only (Fig 3-10)",
                     f"overshoot {m['overshoot_pct']:.3g} %, peak at {m['peak_time_s']:.3g} s, "
                     f"2 % settling {m['settling_time_s']:.3g} s", "curve only", r.experiment,
                     "the thesis gives the curve, no number to compare", evidence="qualitative")]


def _thesis_rows_frequency(r: ExperimentResult | None, results: Results) -> list[Comparison]:
    if r is None:
        return not_run_rows(GROSS_FREQUENCY.name, [
            ("frequency response, analysis", "Hz", "thesis-arithmetic"),
            ("frequency response, rig (oscilloscope)", "Hz", "rig"),
            ("analysis against rig", "%", "thesis-arithmetic"),
            ("reasons offered", "", "qualitative")])
    m, s = r.metrics, r.experiment
    bw, p90, far = m["bandwidth_hz"], m["phase90_hz"], m["rolloff_db_per_decade"]
    near = m["rolloff_octave_db_per_decade"]
    lo, hi = m["rolloff_range_hz"]
    band = f"over the octave above the model's bandwidth, {lo:.3g} to {hi:.3g} Hz"
    rolloff_arith = (f"both roll-off rows are read over one band, the octave above the "
                     f"bandwidth ({lo:.3g} to {hi:.3g} Hz), where the model falls at "
                     f"{near:.3g} dB/decade; a decade out it falls at {far:.3g} dB/decade, "
                     "the -40 of the dominant second-order pair. Nowhere past the bandwidth "
                     "is the model's slope as shallow as -20 (the figure of the slope "
                     "against frequency)")
    err_model = (RIG_BANDWIDTH_HZ - bw) / RIG_BANDWIDTH_HZ * 100
    return [
        number_row("frequency response, analysis: bandwidth", ANALYSIS_BANDWIDTH_HZ, bw,
                   "Hz", READ_TOL_PCT, s, "the -3 dB point of the same linear model",
                   evidence="thesis-arithmetic"),
        number_row("frequency response, analysis: -90 deg", ANALYSIS_PHASE90_HZ, p90, "Hz",
                   READ_TOL_PCT, s, "read off the thesis's phase plot",
                   evidence="thesis-arithmetic"),
        number_row("frequency response, analysis: roll-off",
                   ANALYSIS_ROLLOFF_DB_PER_DECADE, near, "dB/decade", 10.0, s,
                   f"the model's slope {band}, the band the rig's row reads too",
                   rolloff_arith, "±10 %", evidence="thesis-arithmetic"),
        number_row("frequency response, rig (oscilloscope): bandwidth", RIG_BANDWIDTH_HZ,
                   bw, "Hz", READ_TOL_PCT, s, "the rig was faster than the model; the thesis "
                   "blames valve data and a strip-chart reading of wH, zH", evidence="rig"),
        number_row("frequency response, rig (oscilloscope): -90 deg", RIG_PHASE90_HZ, p90,
                   "Hz", READ_TOL_PCT, s, "the same gap as the bandwidth", evidence="rig"),
        number_row("frequency response, rig (oscilloscope): roll-off",
                   RIG_ROLLOFF_DB_PER_DECADE, near, "dB/decade", 10.0, s,
                   f"the model's slope {band}, against the scope's", rolloff_arith, "±10 %",
                   evidence="rig"),
        number_row("analysis against rig", THESIS_BANDWIDTH_ERROR_PCT, err_model, "%",
                   READ_TOL_PCT, s, "the model's bandwidth short of the rig's 5.2 Hz",
                   f"(5.2 - 4.3)/5.2 = 17.3 % (the thesis); (5.2 - {bw:.3g})/5.2 = "
                   f"{err_model:.3g} % (the model)",
                   # the thesis's own error figure: it checks the model's bandwidth against
                   # the thesis's analysis, not against the rig
                   evidence="thesis-arithmetic"),
        info_row("reasons offered", "servovalve data unchecked; wH and zH read by eye",
                 f"the model uses the set's wH {r.parameters.get('wH', math.nan):.4g} rad/s and "
                 f"zH {r.parameters.get('zH', math.nan):.3g} as printed", "not modelled", s,
                 "the thesis's explanations, not numbers: a sweep over zH or wV tests them",
                 evidence="qualitative"),
    ]



# ------------------------------------------------------------------ the declarations

#: The headings of the loop design's metrics.
_DESIGN_LABELS = {
    **SHARED_LABELS,
    "rate_loop_zeros": ("zeros of the rate loop", "rad/s"),
    "rate_loop_open_poles": ("poles of the rate loop, open", "rad/s"),
    "rate_loop_closed_poles": ("poles of the rate loop, closed at TG", "rad/s"),
    "time_constant_s": ("time constant of the dominant poles", "s"),
    "closed_loop_poles": ("poles of the position loop, closed at PG", "rad/s"),
    "closed_loop_wn_rad_s": ("natural frequency ωn, loop closed", "rad/s"),
    "closed_loop_zeta": ("damping ratio ζ, loop closed", ""),
    "closed_loop_tau_s": ("time constant, loop closed", "s"),
    "position_loop_open_poles": ("poles of the position loop, open", "rad/s"),
    "position_loop_zeros": ("zeros of the position loop", "rad/s")}
GROSS_DESIGN = Experiment(
    name="gross-design", run=run_gross_design,
    table=TableLayout(labels=_DESIGN_LABELS),
    description="Rate loop TG by the breakaway rule, position loop PG by target damping "
                "(root loci, pole tables)",
    settings=(ZETA,), group=GROUP,
    figures=gross_plots.plot_gross_design,
    captions=(
        "Root locus of the rate loop against TG (position loop open): TG is where the "
        "hydraulic poles meet on the real axis.",
        "Root locus of the position loop against PG (rate loop closed at TG): PG gives "
        "the dominant pair the rule's damping; the rays are the damping window."),
    thesis_figures=("Fig 3-6", "Fig 3-8"),
    thesis_rows=_thesis_rows_design,
    thesis_marks=(
        ThesisMark(0, 0, "points", (complex(TG_MEETING_POINT_RAD_S, 0.0),),
                   f"thesis (3.3): the poles meet at {TG_MEETING_POINT_RAD_S:g} rad/s, "
                   "TG 0.5"),
        ThesisMark(1, 0, "points", (complex(-DOMINANT_ZETA * DOMINANT_WN_RAD_S,
                                            DOMINANT_WN_RAD_S * math.sqrt(
                                                1 - DOMINANT_ZETA ** 2)),),
                   f"thesis (3.3): dominant pair ζ {DOMINANT_ZETA:g}, ωn "
                   f"{DOMINANT_WN_RAD_S:g} rad/s, PG 14.6")))
GROSS_STEP = Experiment(
    name="gross-step", run=run_gross_step,
    nullable_metrics=("settling_time_s",),
    description="Step of the position command (1.047 rad), RK4 as the thesis and exact",
    group=GROUP,
    settings=(ZETA,
              STEP_AMPLITUDE,
              Setting("duration_s", 0.5, "s", "simulated time", low=0.01, high=100.0),
              Setting("dt_s", 1e-3, "s", "output step", low=1e-6, high=0.1),
              Setting("limits", False, "", "keep the pressure/current limits",
                      kind="bool"),
              Setting("rk4_step_s", None, "s", "fixed RK4 step ('none': fine enough to "
                      "be exact to round-off)", kind="optional_float", low=1e-7)),
    table=TableLayout(labels={
        **SHARED_LABELS,
        "rise_time_s": ("rise time (10 to 90 %)", "s"),
        "settling_time_s": ("settling time (within 2 %)", "s"),
        "peak_time_s": ("time of the peak", "s"),
        "rk4_vs_exact_max_rel": ("RK4 against exact, largest difference", "of the step"),
        "peak_pressure_over_limit": ("peak pressure over the rig's limit", "× limit"),
        "beyond_rig_limits": ("beyond the rig's limits", "")}),
    figures=gross_plots.plot_gross_step,
    captions=("Step response to a 1.047 rad command, 0 to 0.5 s, exact and RK4: "
              "command and position, rate, load pressure (the rig's supply pressure "
              "dashed; on the nonlinear plant the chamber pressures P1 and P2) and valve "
              "current.",),
    thesis_figures=("Fig 3-10",),
    thesis_marks=(ThesisMark(0, 0, "vline", TIME_CONSTANT_S,
                             f"thesis (3.3): time constant {TIME_CONSTANT_S:g} s"),),
    thesis_rows=_thesis_rows_step)
GROSS_FREQUENCY = Experiment(
    name="gross-frequency", run=run_gross_frequency,
    nullable_metrics=("rolloff_octave_db_per_decade",),
    description="Closed-loop frequency response th/thc: bandwidth, -90 deg, roll-off",
    group=GROUP,
    settings=(ZETA,
              Setting("f_min_hz", 0.1, "Hz", "lowest frequency", low=1e-3, high=1e3),
              Setting("f_max_hz", 20.0, "Hz", "highest frequency", low=1e-2,
                      high=1e4),
              Setting("amplitude_rad", 0.01, "rad", "sine command amplitude (the "
                      "nonlinear plant's measured response)", low=1e-6, high=3.2),
              Setting("n_measured", 30, "", "frequencies measured (nonlinear plant)",
                      kind="int", low=4, high=400)),
    table=TableLayout(labels={
        **SHARED_LABELS,
        "bandwidth_hz": ("bandwidth (-3 dB)", "Hz"),
        "rolloff_db_per_decade": ("roll-off, the decade above the bandwidth", "dB/decade"),
        "rolloff_octave_db_per_decade": ("roll-off, the octave above the bandwidth",
                                         "dB/decade"),
        "rolloff_range_hz": ("the octave above the bandwidth", "Hz"),
        "peak_db": ("largest gain", "dB")}),
    figures=gross_plots.plot_gross_frequency,
    captions=("Closed-loop frequency response th/thc, 0.1 to 20 Hz: the model's "
              "bandwidth and -90 deg frequency, beside the thesis's analysis and "
              "the rig's oscilloscope measurement.",
              "The slope of the model's gain against frequency (dB/decade, each point the "
              "local slope of the curve): how a roll-off figure depends on the band it is "
              "read over. The band both summary rows read (the octave above the bandwidth) "
              "shaded, the thesis's -20 dB/decade (analysis and rig) dashed.",),
    thesis_figures=("Figs 3-11, 3-12", None),
    thesis_rows=_thesis_rows_frequency)

#: This module's experiments, in the order of ``hydroservo list`` and of the report.
EXPERIMENTS = (GROSS_DESIGN, GROSS_STEP, GROSS_FREQUENCY)
