"""Gross motion (thesis Section 3): loop design, step response, frequency response.

Every experiment computes TG and PG by the rules of :mod:`hydroservo.design` unless the
user gives them (``--set TG=0.5 --set PG=14.6``): then it evaluates those gains.
"""

from __future__ import annotations

import numpy as np

from ..analysis import poles as pl
from ..analysis import response
from ..analysis import rootlocus as rl
from ..analysis.measured import measured_position_response
from ..design import rules
from ..errors import SettingError
from ..model.loops import servo_loop
from ..params import ParameterSet
from ..sim import scenarios
from ..sim.simulate import simulate
from .registry import ExperimentResult, Setting, register
from .settings import ZETA, designed, pairs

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
        "gross-design",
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
    amp, t_end, dt = settings["amplitude_rad"], settings["duration_s"], settings["dt_s"]
    if amp == 0:
        raise SettingError("amplitude_rad = 0: a step response needs a non-zero step")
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
    return ExperimentResult(
        "gross-step", parameters=q.to_dict(),
        metrics={"rise_time_s": m["rise_time_s"], "overshoot_pct": m["overshoot_pct"],
                 "settling_time_s": m["settling_time_s"], "final_value_rad": float(th[-1]),
                 "peak_time_s": m["peak_time_s"], "rk4_vs_exact_max_rel": diff,
                 "peak_pressure_psi": float(np.max(np.abs(dP))),
                 "peak_current_mA": float(np.max(np.abs(exact.output("i")))), **flags},
        traces={"step": {"t_s": exact.t, "thc_rad": np.full_like(th, amp), "th_rad": th,
                         "th_rk4_rad": th_rk4, "th_dot_rad_s": exact.state("th_dot"),
                         "dP_psi": dP, "i_mA": exact.output("i")}},
        notes=_step_notes(q, settings, rk4_step, diff, beyond_note),
    )


def _step_notes(q: ParameterSet, settings: dict, rk4_step, diff: float, beyond_note: list
                ) -> list[str]:
    """The notes of gross-step: how it was integrated, and which plant."""
    if q.plant == "nonlinear":
        return [f"TG = {q.TG:.4g}, PG = {q.PG:.4g}. Nonlinear plant (docs/nonlinear.md): "
                "RK4 by its step rule in both runs"
                + ("" if rk4_step is None else f" (the second at most {rk4_step:g} s)")
                + f", which agree to {diff:.1e} of the step; the pressure is bounded by the "
                "supply, not clamped.",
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
    missing = [k for k in ("bandwidth_hz", "phase90_hz", "rolloff_db_per_decade")
               if not np.isfinite(fm[k])]
    if missing:
        notes.append(f"Not reached in {settings['f_min_hz']:g}-{settings['f_max_hz']:g} Hz: "
                     f"{', '.join(missing)} (widen the range).")
    return ExperimentResult(
        "gross-frequency", parameters=q.to_dict(),
        metrics={"bandwidth_hz": fm["bandwidth_hz"], "phase90_hz": fm["phase90_hz"],
                 "rolloff_db_per_decade": fm["rolloff_db_per_decade"],
                 "dc_gain_db": fm["dc_gain_db"], "peak_db": fm["peak_db"]},
        traces={"bode": {"f_hz": f, "mag": mag, "mag_db": 20 * np.log10(mag),
                         "phase_deg": np.degrees(phase)}},
        notes=notes,
    )


register(name="gross-design",
         description="Rate loop TG by the breakaway rule, position loop PG by target damping "
                     "(root loci, pole tables)",
         settings=(ZETA,), group=GROUP)(run_gross_design)
register(name="gross-step",
         nullable_metrics=("settling_time_s",),
         description="Step of the position command (1.047 rad), RK4 as the thesis and exact",
         group=GROUP,
         settings=(ZETA,
                   Setting("amplitude_rad", 1.047, "rad", "position command step",
                           low=-3.2, high=3.2),
                   Setting("duration_s", 0.5, "s", "simulated time", low=0.01, high=100.0),
                   Setting("dt_s", 1e-3, "s", "output step", low=1e-6, high=0.1),
                   Setting("limits", False, "", "keep the pressure/current limits",
                           kind="bool"),
                   Setting("rk4_step_s", None, "s", "fixed RK4 step ('none': fine enough to "
                           "be exact to round-off)", kind="optional_float", low=1e-7)))(
    run_gross_step)
register(name="gross-frequency",
         description="Closed-loop frequency response th/thc: bandwidth, -90 deg, roll-off",
         group=GROUP,
         settings=(ZETA,
                   Setting("f_min_hz", 0.1, "Hz", "lowest frequency", low=1e-3, high=1e3),
                   Setting("f_max_hz", 20.0, "Hz", "highest frequency", low=1e-2,
                           high=1e4),
                   Setting("amplitude_rad", 0.01, "rad", "sine command amplitude (the "
                           "nonlinear plant's measured response)", low=1e-6, high=3.2),
                   Setting("n_measured", 30, "", "frequencies measured (nonlinear plant)",
                           kind="int", low=4, high=400)))(run_gross_frequency)
