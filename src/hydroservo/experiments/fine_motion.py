"""Fine motion (thesis Section 4) in continuous time: contact, collisions, loads, touch.

The computer is the thesis's continuous model (update lag, software integrator, FG);
:mod:`.digital_rig` runs the same scenarios with FEEL in 18-bit arithmetic.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis import poles as pl
from ..analysis import response, statics
from ..analysis import rootlocus as rl
from ..analysis.contact import gain_at_margin
from ..design import rules
from ..design.rules import FORCE_GAIN_MARGIN_DB
from ..errors import SettingError, VacuousResultError
from ..model.control_laws import FORCE_LAWS
from ..model.loops import servo_loop
from ..params import ParameterSet
from ..plots import fine as fine_plots
from ..sim.simulate import simulate
from ..thesis import (
    COLLISION_FF_PEAK_LB,
    COLLISION_FF_STEADY_LB,
    CONTACT_POLES_FG1_0,
    LOAD_50LB_RATE_RAD_S,
    SENSOR_FULL_SCALE_LB,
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
from .fine_tradeoffs import COLLISION_SAFETY, FG1_TRADEOFF
from .layout import SHARED_LABELS, Pivot, TableLayout, ThesisMark
from .registry import OVERRIDDEN_PARAMETERS, Experiment, ExperimentResult
from .settings import (
    approach_scenario,
    fine_settings,
    fine_trace,
    force_law_from,
    pairs,
)

__all__ = ["GROUP", "run_contact_poles", "require_contact", "run_collision_passive",
           "run_collision_accommodation", "run_load_steady", "run_touch", "CONTACT_POLES",
           "COLLISION_PASSIVE", "COLLISION_ACCOMMODATION", "LOAD_STEADY", "WORN_COLLISION",
           "WORN_LOAD", "TOUCH", "EXPERIMENTS"]

GROUP = "fine motion"



def run_contact_poles(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Poles in contact (7 states, FG1 = 0; and 9 states) and the FG1/FG rules."""
    poles7 = np.asarray(servo_loop(p.replace(FG1=0.0), contact=True).poles())
    poles9 = pl.contact_poles(p)
    resonance = pl.contact_resonance(poles7, p)
    if resonance is None:
        raise SettingError("no oscillatory mode in contact: the contact is overdamped with "
                           "these parameters (no contact resonance)")
    springs = pl.sensor_and_oil_rad_s(p)
    fg1 = rules.direct_force_gain(p)
    fg = rules.computer_force_gain(p)
    return ExperimentResult(
        metrics={"poles": pairs(poles7), "contact_resonance_rad_s": float(abs(resonance)),
                 "contact_resonance_hz": float(abs(resonance) / (2 * math.pi)),
                 "contact_damping": float(-resonance.real / abs(resonance)),
                 "sensor_plus_hydraulic_rad_s": springs,
                 "poles_9state": pairs(poles9),
                 "min_damping_9state": pl.min_damping(poles9),
                 "FG1_rule": fg1.value, "FG_rule": fg.value,
                 # The closed-loop poles at the rules' gains and at the set's, for the loci.
                 "FG1_rule_poles": pairs(fg1.closed_loop_poles),
                 "FG1_set_poles": pairs(rl.closed_loop_poles(fg1.open_loop, p.FG1)),
                 "FG_rule_poles": pairs(fg.closed_loop_poles),
                 "FG_set_poles": pairs(rl.closed_loop_poles(fg.open_loop, p.FG)),
                 "fg1_loop_open_poles": pairs(fg1.open_loop.poles()),
                 "fg1_loop_zeros": pairs(fg1.open_loop.zeros()),
                 "fg_loop_open_poles": pairs(fg.open_loop.poles()),
                 "fg_loop_zeros": pairs(fg.open_loop.zeros())},
        traces={"fg1_locus": rl.locus_columns(rl.root_locus_data(fg1.open_loop)),
                "fg_locus": rl.locus_columns(rl.root_locus_data(fg.open_loop))},
        notes=[f"Contact resonance {abs(resonance):.4g} rad/s against "
               f"sqrt((R KC + I wH^2)/I) = {springs:.4g} rad/s from the sensor "
               "and oil springs alone: the position loop stiffens it further.",
               f"FG1 by rule: {fg1.value:.4g} mA/lbf ({fg1.rule}); the thesis: 0.00167.",
               f"FG by rule: {fg.value:.4g} rad/(s lbf) ({fg.rule}); the thesis: 0.0099."],
    )




# ------------------------------------------------------------------ collisions

def require_contact(experiment: str, m: dict, settings: dict) -> None:
    """Refuse a collision run whose sensor never meets the barrier: its forces would be
    the free-space zeros, an answer to nothing."""
    t_c = m.get("contact_time_s")
    if settings.get("barrier_rad") is not None and (t_c is None or math.isnan(t_c)):
        raise VacuousResultError(
            f"{experiment}: no contact within the window (the sensor never reaches the "
            f"barrier at {settings['barrier_rad']:g} rad in duration_s = "
            f"{settings['duration_s']:g} s at rate {settings['rate']:g} rad/s): lengthen "
            "duration_s, raise the rate or move the barrier closer (barrier_rad)")


def run_collision_passive(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Collision with FG = FG1 = 0, with the pressure limit and without it."""
    given = {"FG", "FG1"} & set(settings.get(OVERRIDDEN_PARAMETERS, ()))
    if given:
        raise SettingError(f"{COLLISION_PASSIVE.name} runs without force feedback "
                           "(FG = FG1 = 0): "
                           f"drop --set {', '.join(sorted(given))}, or run "
                           f"{COLLISION_ACCOMMODATION.name}")
    q = p.replace(FG=0.0, FG1=0.0)
    sim = simulate(approach_scenario(q, settings))
    m = response.contact_metrics(sim)
    require_contact(COLLISION_PASSIVE.name, m, settings)
    unlimited = response.contact_metrics(simulate(approach_scenario(
        q.replace(pressure_limit_psi=None), settings)))
    limit = q.pressure_limit_psi
    m.update({"peak_force_unlimited_lb": unlimited["peak_force_lb"],
              "peak_pressure_unlimited_psi": unlimited["peak_pressure_psi"]})
    notes = ["No active accommodation (FG = FG1 = 0): the integrator keeps pushing."]
    if limit is not None:
        notes.append(f"With the {limit:g} psi pressure limit the force stops at "
                     f"{m['peak_force_lb']:.4g} lbf (R F = D dP gives "
                     f"{limit * p.D / p.R:.4g} lbf); without it, as in the thesis's run, it "
                     f"reaches {unlimited['peak_force_lb']:.4g} lbf in the same time.")
    return ExperimentResult(parameters=q.to_dict(), metrics=m,
                            traces={"collision": fine_trace(sim)}, notes=notes)


def run_collision_accommodation(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Collision with force feedback: forces, ringing, contact time."""
    law = force_law_from(settings)
    sim = simulate(approach_scenario(p, settings, law))
    m = response.contact_metrics(sim)
    require_contact(COLLISION_ACCOMMODATION.name, m, settings)
    m["ringing_hz"] = response.ringing_hz(sim.t, sim.output("F"), m["contact_time_s"])
    # "steady" on a force still ringing at the end: the window's mean, with its ripple
    end = response.end_window(sim.t, sim.output("F"))
    m["end_mean_force_lb"], m["end_ripple_lb"] = end["mean"], end["ripple"]
    # At rest in contact the computer's integrator stops: rate = FG phi(F - F_set).
    m["steady_force_lb"] = statics.static_force(p, settings["rate"],
                                                settings["force_setpoint_lb"], law)
    return ExperimentResult(
        metrics=m, traces={"collision": fine_trace(sim)},
        notes=[f"FG = {p.FG:g}, FG1 = {p.FG1:g}, {law.kind} law: at rest in contact "
               f"rate = FG phi(F - F_set), so the steady force is {m['steady_force_lb']:.4g} "
               "lbf (rate/FG for the linear law).",
               f"Over the last {100 * response.STEADY_WINDOW_SHARE:g} % of the run "
               f"({end['from_s']:.3g} to {end['to_s']:.3g} s) the force averages "
               f"{end['mean']:.4g} lbf, ripple ±{end['ripple']:.2g} lbf; its last sample is "
               f"{m['final_force_lb']:.4g} lbf."])


def run_load_steady(p: ParameterSet, settings: dict) -> ExperimentResult:
    """A load on the sensor in free space: the steady rate, then its release."""
    on, off, end = settings["load_on_s"], settings["load_off_s"], settings["duration_s"]
    off = end if off is None else off
    if not on < off <= end:
        raise SettingError(f"load_on_s = {on}, load_off_s = {settings['load_off_s']}, "
                           f"duration_s = {end}: need load_on_s < load_off_s <= duration_s")
    if settings["load_lb"] == 0:
        raise SettingError("load_lb = 0: a steady-load run needs a load")
    sim = simulate(approach_scenario(p, settings))
    released = response.load_release_metrics(sim.t, sim.signal("th"), sim.signal("th_dot"),
                                              on, off)
    rate = released["rate_rad_s"]
    m = {"rate_rad_s": rate, "expected_rate_rad_s": -p.FG * settings["load_lb"],
         **{k: v for k, v in released.items() if k != "rate_rad_s"}}
    return ExperimentResult(
        metrics=m, traces={"load": fine_trace(sim)},
        notes=[f"A {settings['load_lb']:g} lbf load drives the arm away at "
               f"{abs(rate):.4g} rad/s, against FG x load = {p.FG * settings['load_lb']:.4g} "
               "rad/s (damper-like accommodation).",
               f"After release the arm moves {m['drift_after_release_rad']:+.3g} rad by the end "
               "of the run (the thesis: it stays where it is); for scale, the static leakage "
               "droop of the position loop under this load is (R F/D)/(RL KS PG) = "
               f"{p.R * settings['load_lb'] / p.D / (p.RL * p.KS * p.PG):.3g} rad."])


def run_touch(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Approach and hold a force setpoint, one run per force law."""
    target = settings["force_setpoint_lb"]
    if target <= 0:
        raise SettingError(f"force_setpoint_lb = {target}: touch needs a positive force")
    metrics, traces = {}, {}
    laws = FORCE_LAWS if settings["force_law"] == "all" else (settings["force_law"],)
    for kind in laws:
        sim = simulate(approach_scenario(p, settings, force_law_from(settings, kind)))
        suffix = "" if kind == laws[0] else f"_{kind}"
        ends = response.setpoint_metrics(sim.output("F"), sim.in_contact(), target)
        metrics.update({f"{name}{suffix}": value for name, value in ends.items()})
        traces[kind] = fine_trace(sim)
    return ExperimentResult(
        metrics=metrics, traces=traces,
        notes=["Touch with a commanded force: with thc_rate = 0 the setpoint alone drives the "
               "approach (rate FG phi(F_set)) and the integrator settles where F = F_set.",
               "Local gains at the setpoint: linear 1, square 2|e|/ref (0 at e = 0: slow "
               "final approach), sqrt sqrt(ref/|e|)/2 (unbounded at e = 0: stiff, prone to "
               "chatter once sampled). The first law's metrics carry no suffix."])


_COLLISION = fine_settings(rate=0.25, barrier=0.05)

#: The headings of a collision's and a held load's metrics.
_CONTACT_TABLE = TableLayout(labels={
    **SHARED_LABELS,
    "peak_force_lb": ("peak force", "lb"),
    "position_at_release_rad": ("position when the load is removed", "rad"),
    "position_after_release_rad": ("position at the end, load removed", "rad"),
    "end_mean_force_lb": (f"steady force: mean of the last "
                          f"{100 * response.STEADY_WINDOW_SHARE:g} % of the run", "lb"),
    "end_ripple_lb": ("its ripple (half peak to peak)", "lb"),
    "steady_force_lb": ("steady force by the law (rate/FG)", "lb"),
    "ringing_hz": ("ringing frequency", "Hz"),
    "peak_force_unlimited_lb": ("peak force without the pressure limit", "lb"),
    "peak_pressure_unlimited_psi": ("peak pressure without the pressure limit", "psi"),
    "rate_rad_s": ("rate while loaded", "rad/s"),
    "expected_rate_rad_s": ("FG × load (the law)", "rad/s"),
    "drift_after_release_rad": ("drift after the load is removed", "rad")})

# ------------------------------------------------------------------ rows of the summary

def _thesis_rows_contact(r: ExperimentResult | None, results: Results) -> list[Comparison]:
    if r is None:
        return not_run_rows(CONTACT_POLES.name, [("poles in contact (7 states, FG1 = 0)",
                                                  "rad/s", "thesis-arithmetic")])
    fg1 = results.get(FG1_TRADEOFF.name)
    fg1_limit = fg1.metrics.get("FG1_stability_limit") if fg1 else None
    m, s = r.metrics, r.experiment
    poles, p = m["poles"], r.parameters
    fg1_arith = ""
    if fg1_limit:
        fg1_arith = (f"the FG1 locus crosses into the right half-plane at {fg1_limit:.4g} "
                     f"mA/lb: the thesis's 0.00167 leaves a gain margin of "
                     f"{20 * math.log10(fg1_limit / 0.00167):.3g} dB, the rule's "
                     f"{m['FG1_rule']:.3g} one of "
                     f"{20 * math.log10(fg1_limit / m['FG1_rule']):.3g} dB")
    # the loop gain is proportional to FG: the limit sits the rule's margin above its FG
    fg_limit = gain_at_margin(m["FG_rule"], FORCE_GAIN_MARGIN_DB)
    fg_margin = 20 * math.log10(fg_limit / 0.0099)
    return [
        pole_row("poles in contact (7 states, FG1 = 0): lag of the lead/lag", complex(-704.0, 0),
                 poles, COMPUTED_TOL_PCT, s, evidence="thesis-arithmetic"),
        pole_row("poles in contact (7 states, FG1 = 0): servovalve",
                 complex(-292.0, 418.4), poles, COMPUTED_TOL_PCT, s, evidence="thesis-arithmetic"),
        pole_row("poles in contact (7 states, FG1 = 0): hydraulics",
                 complex(-18.4, 192.7), poles, COMPUTED_TOL_PCT, s, evidence="thesis-arithmetic"),
        pole_row("poles in contact (7 states, FG1 = 0): lag of the rate filter",
                 complex(-292.7, 0), poles, COMPUTED_TOL_PCT, s, evidence="thesis-arithmetic"),
        pole_row("poles in contact (7 states, FG1 = 0): lead of the rate lead/lag",
                 complex(-40.27, 0), poles, COMPUTED_TOL_PCT, s, evidence="thesis-arithmetic"),
        number_row("contact natural frequency", 193.58, m["contact_resonance_rad_s"], "rad/s",
                   COMPUTED_TOL_PCT, s, "the hydraulic pair in contact",
                   evidence="thesis-arithmetic"),
        fact_row("contact natural frequency: damping", "very low damping",
                 f"ζ = {m['contact_damping']:.3g}", m["contact_damping"] < 0.2, "ζ < 0.2", s,
                 "the sensor's stiffness makes a lightly damped contact resonance",
                 evidence="qualitative"),
        number_row("FG1 (root locus, Fig 4-4, order 7)", p.get("FG1", 0.00167) or 0.00167,
                   m["FG1_rule"], "mA/lb", READ_TOL_PCT, s,
                   "the model's rule: a 10 dB gain margin; the thesis chose \"very low\" by eye",
                   fg1_arith, evidence="thesis-arithmetic"),
        number_row("FG (root locus, Fig 4-5, order 9)", 0.0099, m["FG_rule"], "rad/(s lb)",
                   READ_TOL_PCT, s, f"the model's rule: a {FORCE_GAIN_MARGIN_DB:g} dB gain "
                   f"margin; the thesis's FG 0.0099 leaves {fg_margin:.3g} dB",
                   f"the FG locus crosses into the right half-plane at {fg_limit:.4g} "
                   f"rad/(s lb) (the rule's FG {FORCE_GAIN_MARGIN_DB:g} dB below it): the "
                   f"thesis's FG 0.0099 leaves a gain margin of {fg_margin:.3g} dB, the "
                   f"rule's {m['FG_rule']:.3g} one of {FORCE_GAIN_MARGIN_DB:g} dB",
                   evidence="thesis-arithmetic"),
    ]


def _thesis_rows_passive(r: ExperimentResult | None, results: Results) -> list[Comparison]:
    if r is None:
        return not_run_rows(COLLISION_PASSIVE.name, [
            ("collision, no force feedback, 0.25 rad/s, KC 48165.37 lb/rad", "lb", "qualitative")])
    contact = results.get(CONTACT_POLES.name)
    resonance_hz = contact.metrics["contact_resonance_hz"] if contact else None
    safety = results.get(COLLISION_SAFETY.name)
    safety_lb = safety.metrics.get("safety_load_lb") if safety else None
    m, s = r.metrics, r.experiment
    q = "collision, no force feedback, 0.25 rad/s, KC 48165.37 lb/rad"
    unlimited, limited = m["peak_force_unlimited_lb"], m["peak_force_lb"]
    p = r.parameters
    limit = p.get("pressure_limit_psi") or 1200.0
    f_lim = (p["D"] * limit / p["R"]) if "D" in p and "R" in p else math.nan
    arith = (f"the thesis's run forgot the {limit:.0f} psi limit: R F = D ΔP caps the "
             f"static force at D × {limit:.0f} psi / R = {f_lim:.3g} lb; without the limit "
             f"the model reaches {unlimited:.4g} lb by 0.5 s, with it {limited:.4g} lb")
    rows = [Comparison(f"{q}: force keeps building (pressure limit forgotten)",
                       "keeps building", f"{unlimited:.4g} lb at 0.5 s without the limit; "
                       f"{limited:.4g} lb with it", "", None,
                       "agrees" if unlimited > limited else "differs",
                       "grows past the pressure-limited force",
                       "the thesis's run had no pressure limit; the model runs both", s,
                       arith, evidence="qualitative")]
    if resonance_hz is not None:
        rows.append(number_row(f"{q}: about 30 Hz ringing of the sensor", 30.0, resonance_hz,
                               "Hz", 10.0, CONTACT_POLES.name, "the contact resonance of the "
                               "7-state loop", tol_words="±10 % (\"about\")",
                               evidence="thesis-arithmetic"))
    if safety_lb is not None:
        rows.append(fact_row(f"{q}: contact forces within the sensor's safe limits",
                             "within safe limits", f"peak {unlimited:.4g} lb against "
                             f"{safety_lb:.4g} lb", unlimited < safety_lb,
                             "peak below full scale × factor of safety", s,
                             "the sensor's safety load from the parameter set",
                             evidence="qualitative"))
    return rows


def _thesis_rows_accommodation(r: ExperimentResult | None, results: Results
                               ) -> list[Comparison]:
    if r is None:
        return not_run_rows(COLLISION_ACCOMMODATION.name, [
            ("collision with force feedback, barrier 0.05 rad, 0.25 rad/s", "lb",
             "thesis-arithmetic")])
    m, s, p = r.metrics, r.experiment, r.parameters
    q = "collision with force feedback, barrier 0.05 rad, 0.25 rad/s"
    rate, fg = r.settings.get("rate", 0.25), p.get("FG", 0.0099)
    law = rate / fg
    return [
        number_row(f"{q}: peak", COLLISION_FF_PEAK_LB, m["peak_force_lb"], "lb",
                   READ_TOL_PCT, s, "the first impact, before the integrator backs off",
                   evidence="thesis-arithmetic"),
        number_row(f"{q}: steady", COLLISION_FF_STEADY_LB, m["end_mean_force_lb"], "lb",
                   READ_TOL_PCT, s, "the mean over the last "
                   f"{100 * response.STEADY_WINDOW_SHARE:g} % of the run, ripple "
                   f"±{m['end_ripple_lb']:.2g} lb; the integrator rests where FG × F = rate",
                   f"the law rests at F = rate/FG = {rate:g}/{fg:g} = {law:.4g} lb; the thesis's "
                   f"{COLLISION_FF_STEADY_LB:g} lb is "
                   f"{(law - COLLISION_FF_STEADY_LB) / law * 100:.2g} % below its own "
                   "law", evidence="thesis-arithmetic"),
        fact_row(f"{q}: high-frequency ringing", "high-frequency ringing",
                 f"{m['ringing_hz']:.3g} Hz" if m.get("ringing_hz") else "none",
                 bool(m.get("ringing_hz")), "ringing present", s, "the contact resonance",
                 evidence="qualitative"),
    ]


def _thesis_rows_load(r: ExperimentResult | None, results: Results) -> list[Comparison]:
    if r is None:
        return not_run_rows(LOAD_STEADY.name, [("50 lb load on the sensor, arm at rest",
                                                "rad/s", "thesis-arithmetic")])
    m, s, p = r.metrics, r.experiment, r.parameters
    q = "50 lb load on the sensor, arm at rest"
    return [_load_rate_row(q, m, s, p), _stays_row(q, m, s)]


def _thesis_rows_worn_load(r: ExperimentResult | None, results: Results
                           ) -> list[Comparison]:
    q = "50 lb load on the sensor, worn seal (Fig 4-11)"
    if r is None:
        return not_run_rows(WORN_LOAD.name, [(q, "rad", "qualitative")])
    return [_stays_row(q, r.metrics, r.experiment)]


def _stays_row(q: str, m: dict, s: str) -> Comparison:
    """The thesis: when the load is removed the arm stays where it is."""
    travel = abs(m["position_at_release_rad"])
    drift = abs(m["drift_after_release_rad"])
    return fact_row(f"{q}: stays where it is when the load is removed", "stays",
                    f"springs back {drift:.2g} rad ({drift / travel * 100:.2g} % of its "
                    f"{travel:.3g} rad travel)", drift < 0.1 * travel,
                    "drift < 10 % of the travel", s,
                    "the position loop droops under the load (leakage) and springs back when "
                    "it goes; the model's plant has no seal friction to hold it",
                    evidence="qualitative")


def _load_rate_row(q: str, m: dict, s: str, p: dict) -> Comparison:
    fg = p.get("FG", 0.0099)
    law = abs(m["expected_rate_rad_s"])
    return number_row(f"{q}: moves away at constant rate", LOAD_50LB_RATE_RAD_S,
                      abs(m["rate_rad_s"]), "rad/s", READ_TOL_PCT, s,
                      "the damper law gives FG × F; the thesis's 0.39 is below it",
                      f"FG × F = {fg:g} × 50 lb = {law:.3g} rad/s; the thesis's 0.39 rad/s "
                      f"is {(law - 0.39) / law * 100:.2g} % below its own law",
                      evidence="thesis-arithmetic")


def _thesis_rows_worn(coll: ExperimentResult | None, results: Results) -> list[Comparison]:
    rows = []
    p = coll.parameters if coll else {}
    q = "worn seal"
    if p:
        gains = ", ".join(f"{k} {p[k]:g}" for k in ("TG", "PG", "FG", "FG1", "KC"))
        rows.append(fact_row(f"{q}: gains re-set", "TG 2.5, PG 30.1, FG 0.0024, FG1 0, KC 30000",
                             gains, all(math.isclose(p[k], v) for k, v in
                                     (("TG", 2.5), ("PG", 30.1), ("FG", 0.0024),
                                      ("FG1", 0.0), ("KC", 30000.0))),
                             "equal (an input)", WORN_COLLISION.name,
                             "the worn set carries the thesis's gains as read", evidence="input"))
        rows.append(number_row(f"{q}: the figures print zH 0.9", 0.9, p["zH"], "", READ_TOL_PCT,
                               WORN_COLLISION.name, "with zH 0.9 the contact loop is unstable; "
                               "the set takes the smallest zH with contact damping 0.05",
                               "the worn-as-read set (zH 0.9) is refused as unstable in contact: "
                               f"the model needs zH ≥ {p['zH']:.4g} for damping 0.05",
                               evidence="input"))
        m = coll.metrics
        rows.append(info_row("worn-seal simulated collision", "curve only (Fig 4-10)",
                             f"peak {m['peak_force_lb']:.4g} lb, final "
                             f"{m['final_force_lb']:.4g} lb", "curve only", WORN_COLLISION.name,
                             "the thesis gives the curve at 0.0324 rad/s", evidence="qualitative"))
    return rows or not_run_rows(WORN_COLLISION.name, [
        ("worn seal", "", "input"), ("worn-seal simulated collision", "lb", "qualitative")])



# ------------------------------------------------------------------ the declarations

#: The headings of the contact poles' metrics.
_POLES_LABELS = {
    **SHARED_LABELS,
    "poles": ("poles in contact (7 states, FG1 = 0)", "rad/s"),
    "contact_resonance_rad_s": ("contact resonance", "rad/s"),
    "contact_resonance_hz": ("contact resonance", "Hz"),
    "contact_damping": ("damping ratio ζ of the contact resonance", ""),
    "sensor_plus_hydraulic_rad_s": ("resonance of the sensor and oil springs alone",
                                    "rad/s"),
    "poles_9state": ("poles in contact (9 states)", "rad/s"),
    "FG1_rule": ("direct force gain FG1 by the rule", "mA/lb"),
    "FG_rule": ("computer force gain FG by the rule", "rad/(s lb)"),
    "FG1_rule_poles": ("poles at the rule's FG1", "rad/s"),
    "FG1_set_poles": ("poles at the set's FG1", "rad/s"),
    "FG_rule_poles": ("poles at the rule's FG", "rad/s"),
    "FG_set_poles": ("poles at the set's FG", "rad/s"),
    "fg1_loop_open_poles": ("FG1 loop's poles, loop open", "rad/s"),
    "fg1_loop_zeros": ("FG1 loop's zeros", "rad/s"),
    "fg_loop_open_poles": ("FG loop's poles, loop open", "rad/s"),
    "fg_loop_zeros": ("FG loop's zeros", "rad/s")}
CONTACT_POLES = Experiment(
    name="contact-poles", run=run_contact_poles,
    table=TableLayout(labels=_POLES_LABELS),
    description="Poles with the sensor on a rigid barrier; root loci against FG1 and FG",
    group=GROUP,
    figures=fine_plots.plot_contact_poles,
    captions=("Root locus against the direct force gain FG1, sensor in contact "
         "(order 7): the rule's and the set's FG1 marked.",
         "Root locus against the computer's force gain FG (order 9): the rule's "
         "and the set's FG marked."),
    thesis_figures=("Fig 4-4", "Fig 4-5"),
    thesis_marks=(ThesisMark(0, 0, "points", CONTACT_POLES_FG1_0,
                             "thesis (4.2.2): the 7-state poles at FG1 = 0"),),
    thesis_rows=_thesis_rows_contact)
COLLISION_PASSIVE = Experiment(
    name="collision-passive", run=run_collision_passive,
    description="Collision at 0.25 rad/s with no force feedback, with and without the "
                "set's pressure limit (pressure_limit_psi)", settings=_COLLISION,
    group=GROUP, table=_CONTACT_TABLE, figures=fine_plots.plot_fine,
    captions=("Collision without force feedback at 0.25 rad/s ({trace}): "
              "position, rate, contact force and load pressure.",),
    thesis_figures=("Fig 4-7",), thesis_rows=_thesis_rows_passive,
    thesis_marks=(ThesisMark(0, 2, "hline", SENSOR_FULL_SCALE_LB,
                             f"rig's sensor (2.2): full scale {SENSOR_FULL_SCALE_LB:g} lb",
                             source="rig"),))
COLLISION_ACCOMMODATION = Experiment(
    name="collision-accommodation", run=run_collision_accommodation,
    nullable_metrics=("ringing_hz",),
    description="Collision at 0.25 rad/s with force feedback FG and FG1 (active "
                "accommodation)", settings=_COLLISION,
    group=GROUP, table=_CONTACT_TABLE, figures=fine_plots.plot_fine,
    captions=("Collision with force feedback (FG 0.0099, FG1 0.00167), "
              "barrier at 0.05 rad, 0.25 rad/s ({trace}).",),
    thesis_figures=("Fig 4-8",), thesis_rows=_thesis_rows_accommodation,
    thesis_marks=(ThesisMark(0, 2, "hline", COLLISION_FF_PEAK_LB,
                             f"thesis, Fig 4-8: peak {COLLISION_FF_PEAK_LB:g} lb"),
                  ThesisMark(0, 2, "hline", COLLISION_FF_STEADY_LB,
                             f"thesis, Fig 4-8: steady {COLLISION_FF_STEADY_LB:g} lb")))
LOAD_STEADY = Experiment(
    name="load-steady", run=run_load_steady,
    nullable_metrics=("contact_time_s", "ringing_hz"),
    description="Constant 50 lbf load on the sensor at rest in free space, then released",
    settings=fine_settings(rate=0.0, barrier=None, load=50.0, load_on=0.05,
                           load_off=0.35),
    group=GROUP, table=_CONTACT_TABLE, figures=fine_plots.plot_fine,
    captions=("A 50 lb load on the sensor, arm at rest in free space ({trace}): the "
              "arm moves away at FG × F and stops when the load goes.",),
    thesis_figures=("Fig 4-9",), thesis_rows=_thesis_rows_load,
    thesis_marks=(ThesisMark(0, 1, "hline", -LOAD_50LB_RATE_RAD_S,
                             f"thesis, Fig 4-9: moves away at {LOAD_50LB_RATE_RAD_S:g} rad/s"),))
WORN_COLLISION = Experiment(
    name="worn-collision", run=run_collision_accommodation,
    nullable_metrics=("ringing_hz",),
    description="Collision at 0.0324 rad/s with the worn-seal parameter set",
    settings=fine_settings(rate=0.0324, barrier=0.005, duration=3.0, dt=5e-4),
    default_params="worn", group=GROUP, table=_CONTACT_TABLE, figures=fine_plots.plot_fine,
    captions=("Collision with the worn-seal set at 0.0324 rad/s ({trace}).",),
    thesis_figures=("Fig 4-10",), thesis_rows=_thesis_rows_worn)
WORN_LOAD = Experiment(
    name="worn-load", run=run_load_steady,
    nullable_metrics=("contact_time_s", "ringing_hz"),
    description="Constant 50 lbf load on the sensor with the worn-seal parameter set",
    settings=fine_settings(rate=0.0, barrier=None, load=50.0, load_on=0.05,
                           load_off=1.05, duration=1.5, dt=5e-4),
    default_params="worn",
    group=GROUP, table=_CONTACT_TABLE, figures=fine_plots.plot_fine,
    captions=("A steady load on the sensor with the worn-seal set ({trace}).",),
    thesis_figures=("Fig 4-11",), thesis_rows=_thesis_rows_worn_load)
#: The headings of a touch's metrics.
_TOUCH_LABELS = {
    **SHARED_LABELS,
    "force_error_lb": ("force error, last sample (force minus setpoint)", "lb"),
    "overshoot_lb": ("overshoot over the setpoint", "lb")}
TOUCH = Experiment(
    name="touch", run=run_touch,
    nullable_metrics=("ringing_hz",),
    description="Approach and hold a commanded force, linear / square / sqrt force laws",
    settings=fine_settings(rate=0.0, barrier=0.02, duration=1.0, setpoint=10.0,
                           law="all"), group=GROUP,
    table=TableLayout(labels=_TOUCH_LABELS, pivot=Pivot("suffix", ("square", "sqrt"),
                                  {"linear": "linear", "square": "square",
                                   "sqrt": "square root"}, ("force law",),
                                  bare="linear")),
    figures=fine_plots.plot_fine,
    captions=("Touching with a commanded force, the {trace} force law.",))

#: This module's experiments, in the order of ``hydroservo list`` and of the report.
EXPERIMENTS = (CONTACT_POLES, COLLISION_PASSIVE, COLLISION_ACCOMMODATION, LOAD_STEADY,
               WORN_COLLISION, WORN_LOAD, TOUCH)
