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
from ..design import rules
from ..errors import SettingError, VacuousResultError
from ..model.control_laws import FORCE_LAWS
from ..model.loops import servo_loop
from ..params import ParameterSet
from ..sim.simulate import Simulation, simulate
from .registry import OVERRIDDEN_PARAMETERS, ExperimentResult, register
from .settings import approach_scenario, fine_settings, force_law_from, pairs

GROUP = "fine motion"

#: The columns of a fine-motion trace and the signals they hold.
FINE_TRACE = {"th_rad": "th", "thc_rad": "thc", "th_dot_rad_s": "th_dot", "force_lb": "F",
              "dP_psi": "dP", "i_mA": "i", "contact": "contact"}


def fine_trace(sim: Simulation) -> dict[str, np.ndarray]:
    """The time trace a fine-motion experiment stores: position, command, rate, force..."""
    return sim.trace(FINE_TRACE)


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
        "contact-poles",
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


register(name="contact-poles",
         description="Poles with the sensor on a rigid barrier; root loci against FG1 and FG",
         group=GROUP)(run_contact_poles)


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
        raise SettingError(f"collision-passive runs without force feedback (FG = FG1 = 0): "
                           f"drop --set {', '.join(sorted(given))}, or run "
                           "collision-accommodation")
    q = p.replace(FG=0.0, FG1=0.0)
    sim = simulate(approach_scenario(q, settings))
    m = response.contact_metrics(sim)
    require_contact("collision-passive", m, settings)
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
    return ExperimentResult("collision-passive", parameters=q.to_dict(), metrics=m,
                            traces={"collision": fine_trace(sim)}, notes=notes)


def run_collision_accommodation(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Collision with force feedback: forces, ringing, contact time."""
    law = force_law_from(settings)
    sim = simulate(approach_scenario(p, settings, law))
    m = response.contact_metrics(sim)
    require_contact("collision-accommodation", m, settings)
    m["ringing_hz"] = response.ringing_hz(sim.t, sim.output("F"), m["contact_time_s"])
    # At rest in contact the computer's integrator stops: rate = FG phi(F - F_set).
    m["steady_force_lb"] = statics.static_force(p, settings["rate"],
                                                settings["force_setpoint_lb"], law)
    return ExperimentResult(
        "collision-accommodation", metrics=m, traces={"collision": fine_trace(sim)},
        notes=[f"FG = {p.FG:g}, FG1 = {p.FG1:g}, {law.kind} law: at rest in contact "
               f"rate = FG phi(F - F_set), so the steady force is {m['steady_force_lb']:.4g} "
               "lbf (rate/FG for the linear law)."])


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
        "load-steady", metrics=m, traces={"load": fine_trace(sim)},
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
        "touch", metrics=metrics, traces=traces,
        notes=["Touch with a commanded force: with thc_rate = 0 the setpoint alone drives the "
               "approach (rate FG phi(F_set)) and the integrator settles where F = F_set.",
               "Local gains at the setpoint: linear 1, square 2|e|/ref (0 at e = 0: slow "
               "final approach), sqrt sqrt(ref/|e|)/2 (unbounded at e = 0: stiff, prone to "
               "chatter once sampled). The first law's metrics carry no suffix."])


_COLLISION = fine_settings(rate=0.25, barrier=0.05)
register(name="collision-passive",
         description="Collision at 0.25 rad/s with no force feedback, with and without the "
                     "set's pressure limit (pressure_limit_psi)", settings=_COLLISION,
         group=GROUP)(run_collision_passive)
register(name="collision-accommodation",
         nullable_metrics=("ringing_hz",),
         description="Collision at 0.25 rad/s with force feedback FG and FG1 (active "
                     "accommodation)", settings=_COLLISION,
         group=GROUP)(run_collision_accommodation)
register(name="load-steady",
         nullable_metrics=("contact_time_s", "ringing_hz"),
         description="Constant 50 lbf load on the sensor at rest in free space, then released",
         settings=fine_settings(rate=0.0, barrier=None, load=50.0, load_on=0.05,
                                load_off=0.35),
         group=GROUP)(run_load_steady)
register(name="worn-collision",
         nullable_metrics=("ringing_hz",),
         description="Collision at 0.0324 rad/s with the worn-seal parameter set",
         settings=fine_settings(rate=0.0324, barrier=0.005, duration=3.0, dt=5e-4),
         default_params="worn", group=GROUP)(run_collision_accommodation)
register(name="worn-load",
         nullable_metrics=("contact_time_s", "ringing_hz"),
         description="Constant 50 lbf load on the sensor with the worn-seal parameter set",
         settings=fine_settings(rate=0.0, barrier=None, load=50.0, load_on=0.05,
                                load_off=1.05, duration=1.5, dt=5e-4),
         default_params="worn",
         group=GROUP)(run_load_steady)
register(name="touch",
         nullable_metrics=("ringing_hz",),
         description="Approach and hold a commanded force, linear / square / sqrt force laws",
         settings=fine_settings(rate=0.0, barrier=0.02, duration=1.0, setpoint=10.0,
                                law="all"), group=GROUP)(run_touch)
