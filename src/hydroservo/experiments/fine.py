"""Fine motion (thesis Section 4) in continuous time: contact, collisions, loads, touch.

The computer is the thesis's continuous model (update lag, software integrator, FG);
:mod:`.digital` runs the same scenarios with FEEL in 18-bit arithmetic.
"""

from __future__ import annotations

import math

import numpy as np

from .. import design
from ..analysis import rootlocus as rl
from ..control_laws import FORCE_LAWS, ForceLaw
from ..engine import CONTACT, build_model, simulate
from ..errors import SettingError
from ..loops import servo_loop
from ..parameters import ParameterSet
from ..plant import NO_BARRIER_RAD
from ..plots.rootlocus import root_locus_plot
from ..plots.time import time_traces_plot
from .gross import _pairs
from .registry import ExperimentResult, Setting, register


def fine_settings(rate=0.25, barrier=0.05, duration=0.5, load=0.0, load_on=0.0,
                  load_off=None, setpoint=0.0, law="linear", dt=1e-4):
    """The settings every fine-motion scenario shares, with per-scenario defaults."""
    return (
        Setting("rate", rate, "rad/s", "commanded rate (thc_rate)", low=-10, high=10),
        Setting("barrier_rad", barrier, "rad", "barrier angle ('none': no barrier)",
                kind="optional_float"),
        Setting("breakaway_lb", None, "lbf", "breakaway load of the barrier ('none': rigid)",
                kind="optional_float", low=0.0),
        Setting("start_in_contact", False, "", "allow a barrier at or behind the sensor at t=0",
                kind="bool"),
        Setting("load_lb", load, "lbf", "external load on the sensor", low=-1e4, high=1e4),
        Setting("load_on_s", load_on, "s", "load applied at", low=0.0),
        Setting("load_off_s", load_off, "s", "load removed at ('none': never)",
                kind="optional_float", low=0.0),
        Setting("force_setpoint_lb", setpoint, "lbf", "force setpoint F_set", low=-1e4,
                high=1e4),
        Setting("force_law", law, "", "force-feedback law", kind="str",
                choices=FORCE_LAWS + (("all",) if law == "all" else ())),
        Setting("force_ref_lb", None, "lbf", "normalising force of the square/sqrt laws "
                "('none': the setpoint, or 10 lbf)", kind="optional_float", low=0.0),
        Setting("force_deadband_lb", 0.0, "lbf", "soft deadband of the force law", low=0.0),
        Setting("force_limit_lb", None, "lbf", "limit of the force law ('none')",
                kind="optional_float", low=0.0),
        Setting("duration_s", duration, "s", "simulated time", low=1e-3, high=100.0),
        Setting("dt_s", dt, "s", "output step (the engine is exact between steps)",
                low=1e-6, high=0.01),
    )


def force_law_from(settings: dict, kind: str | None = None) -> ForceLaw:
    """The force law the settings describe (``kind`` overrides ``force_law``)."""
    ref = settings.get("force_ref_lb")
    if ref is None and settings["force_setpoint_lb"] > 0:
        ref = settings["force_setpoint_lb"]  # normalise the laws at the commanded force
    extra = {} if ref is None else {"ref_lb": ref}  # else ForceLaw's own default
    return ForceLaw(kind or settings["force_law"], deadband_lb=settings["force_deadband_lb"],
                    limit_lb=settings["force_limit_lb"], **extra)


def check_barrier(settings: dict) -> float:
    """The barrier angle; a barrier at or behind the sensor at t = 0 must be asked for."""
    barrier = settings["barrier_rad"]
    if barrier is None:
        return NO_BARRIER_RAD
    if barrier <= 0 and not settings["start_in_contact"]:
        raise SettingError(
            f"barrier_rad = {barrier}: the barrier is at or inside the sensor at t = 0 "
            "(the arm starts at 0 rad); give a positive angle, or --set start_in_contact=true "
            "to start pressed against it")
    return barrier


def run_fine(p: ParameterSet, settings: dict, law: ForceLaw | None = None):
    """Simulate one fine-motion scenario with the continuous computer model."""
    barrier = check_barrier(settings)
    law = law or force_law_from(settings)
    model = build_model(p, "fine", breakaway_lb=settings["breakaway_lb"], force_law=law)
    z0 = model.initial_z(inputs={"thc_rate": settings["rate"], "thB": barrier,
                                 "F_set": settings["force_setpoint_lb"]})
    schedule = []
    if settings["load_lb"]:
        schedule.append((settings["load_on_s"], "F_load", settings["load_lb"]))
        if settings["load_off_s"] is not None:
            schedule.append((settings["load_off_s"], "F_load", 0.0))
    return simulate(model, settings["duration_s"], settings["dt_s"], z0, schedule=schedule)


def trace_of(sim) -> dict[str, np.ndarray]:
    """The time trace an experiment stores: position, command, rate, force, pressure."""
    return {"t_s": sim.t, "th_rad": sim.signal("th"), "thc_rad": sim.signal("thc"),
            "th_dot_rad_s": sim.signal("th_dot"), "force_lb": sim.output("F"),
            "dP_psi": sim.signal("dP"), "i_mA": sim.output("i"),
            "contact": sim.in_contact().astype(float)}


def contact_metrics(sim) -> dict[str, float]:
    """Peak and final force, peak pressure and the first contact time of a run."""
    F = sim.output("F")
    contact = sim.in_contact()
    k0 = int(np.argmax(contact)) if contact.any() else None
    return {"peak_force_lb": float(F.max()), "final_force_lb": float(F[-1]),
            "peak_pressure_psi": float(np.max(np.abs(sim.signal("dP")))),
            "contact_time_s": float(sim.t[k0]) if k0 is not None else math.nan}


def ringing_hz(t: np.ndarray, force: np.ndarray, t0: float, window: float = 0.15) -> float:
    """Frequency of the force oscillation after contact, from the spacing of its peaks."""
    sel = (t >= t0) & (t <= t0 + window)
    f, tt = force[sel], t[sel]
    if len(f) < 5:
        return math.nan
    peaks = np.flatnonzero((f[1:-1] > f[:-2]) & (f[1:-1] >= f[2:])) + 1
    if len(peaks) < 3:  # two peaks are an overshoot and a wobble, not a ringing
        return math.nan
    return float(1.0 / np.mean(np.diff(tt[peaks])))


def plot_fine(result: ExperimentResult):
    """Position, rate, force and pressure against time, one figure per trace."""
    return [time_traces_plot(tr, columns=[("th_rad", "thc_rad"), "th_dot_rad_s", "force_lb",
                                          "dP_psi"], title=f"{result.experiment}: {name}")
            for name, tr in result.traces.items()]


# ------------------------------------------------------------------ contact poles, root loci

def run_contact_poles(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Poles in contact (7 states, FG1 = 0; and 9 states) and the FG1/FG rules."""
    poles7 = np.asarray(servo_loop(p.replace(FG1=0.0), contact=True).poles())
    poles9 = design.contact_poles(p)
    stiff = p.R * p.KC + p.I * p.wH**2
    # The contact resonance is the mode the sensor spring creates: of the complex pairs,
    # the one nearest the sensor-and-oil frequency sqrt((R KC + I wH^2) / I) (the least
    # damped pair can be the servovalve's when the sensor is soft).
    cplx = poles7[poles7.imag > 1e-9]
    if cplx.size == 0:
        raise SettingError("no oscillatory mode in contact: the contact is overdamped with "
                           "these parameters (no contact resonance)")
    resonance = cplx[np.argmin(np.abs(np.abs(cplx) - math.sqrt(stiff / p.I)))]
    fg1 = design.direct_force_gain(p)
    fg = design.computer_force_gain(p)
    return ExperimentResult(
        "contact-poles",
        metrics={"poles": _pairs(poles7), "contact_resonance_rad_s": float(abs(resonance)),
                 "contact_resonance_hz": float(abs(resonance) / (2 * math.pi)),
                 "contact_damping": float(-resonance.real / abs(resonance)),
                 "sensor_plus_hydraulic_rad_s": float(math.sqrt(stiff / p.I)),
                 "poles_9state": _pairs(poles9),
                 "min_damping_9state": design.min_damping(poles9),
                 "FG1_rule": fg1.value, "FG_rule": fg.value},
        notes=[f"Contact resonance {abs(resonance):.4g} rad/s against "
               f"sqrt((R KC + I wH^2)/I) = {math.sqrt(stiff / p.I):.4g} rad/s from the sensor "
               "and oil springs alone: the position loop stiffens it further.",
               f"FG1 by rule: {fg1.value:.4g} mA/lbf ({fg1.rule}); the thesis: 0.00167.",
               f"FG by rule: {fg.value:.4g} rad/(s lbf) ({fg.rule}); the thesis: 0.0099."],
        data={"fg1": fg1, "fg": fg, "p": p},
    )


def plot_contact_poles(result: ExperimentResult):
    """Root loci against FG1 and FG, with the rules' and the set's gains marked."""
    d = result.data
    f1 = root_locus_plot(rl.root_locus_data(d["fg1"].open_loop),
                         marked_gains={f"rule: FG1 = {d['fg1'].value:.3g}": d["fg1"].value,
                                       f"set: FG1 = {d['p'].FG1:.3g}": d["p"].FG1},
                         title="Root locus against FG1 (sensor in contact)",
                         xlim=(-400, 100), ylim=(-350, 350))
    f2 = root_locus_plot(rl.root_locus_data(d["fg"].open_loop),
                         marked_gains={f"rule: FG = {d['fg'].value:.3g}": d["fg"].value,
                                       f"set: FG = {d['p'].FG:.3g}": d["p"].FG},
                         title="Root locus against FG (9 states, in contact)",
                         xlim=(-300, 60), ylim=(-300, 300))
    return [f1, f2]


register(name="contact-poles",
         description="Poles with the sensor on a rigid barrier; root loci against FG1 and FG",
         plot=plot_contact_poles, group="fine motion")(run_contact_poles)


# ------------------------------------------------------------------ collisions

def run_collision_passive(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Collision with FG = FG1 = 0, with the pressure limit and without it."""
    given = {"FG", "FG1"} & set(settings.get("overridden_parameters", ()))
    if given:
        raise SettingError(f"collision-passive runs without force feedback (FG = FG1 = 0): "
                           f"drop --set {', '.join(sorted(given))}, or run "
                           "collision-accommodation")
    q = p.replace(FG=0.0, FG1=0.0)
    sim = run_fine(q, settings)
    m = contact_metrics(sim)
    unlimited = contact_metrics(run_fine(q.replace(pressure_limit_psi=None), settings))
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
                            traces={"collision": trace_of(sim)}, notes=notes)


def run_collision_accommodation(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Collision with force feedback: forces, ringing, contact time."""
    sim = run_fine(p, settings)
    m = contact_metrics(sim)
    m["ringing_hz"] = ringing_hz(sim.t, sim.output("F"), m["contact_time_s"])
    law = force_law_from(settings)
    # At rest in contact the computer's integrator stops: rate = FG phi(F - F_set).
    m["steady_force_lb"] = (settings["force_setpoint_lb"] + law.inverse(settings["rate"] / p.FG)
                            if p.FG > 0 else math.inf)
    return ExperimentResult(
        "collision-accommodation", metrics=m, traces={"collision": trace_of(sim)},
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
    sim = run_fine(p, settings)
    t, v, th = sim.t, sim.signal("th_dot"), sim.signal("th")
    steady = (t > on + 0.6 * (off - on)) & (t < off)
    after = t >= off
    rate = float(np.mean(v[steady]))
    m = {"rate_rad_s": rate, "expected_rate_rad_s": -p.FG * settings["load_lb"],
         "position_at_release_rad": float(np.interp(off, t, th)),
         "position_after_release_rad": float(th[-1]),
         "drift_after_release_rad": float(th[-1] - np.interp(off, t, th)) if after.any()
         else math.nan}
    return ExperimentResult(
        "load-steady", metrics=m, traces={"load": trace_of(sim)},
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
        sim = run_fine(p, settings, force_law_from(settings, kind))
        F = sim.output("F")
        contact = sim.in_contact()
        after = F[np.argmax(contact):] if contact.any() else F
        suffix = "" if kind == laws[0] else f"_{kind}"
        metrics.update({f"final_force_lb{suffix}": float(F[-1]),
                        f"force_error_lb{suffix}": float(F[-1] - target),
                        f"overshoot_lb{suffix}": float(max(after.max() - target, 0.0))})
        traces[kind] = trace_of(sim)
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
                     "1200 psi pressure limit", settings=_COLLISION, plot=plot_fine,
         group="fine motion")(run_collision_passive)
register(name="collision-accommodation",
         description="Collision at 0.25 rad/s with force feedback FG and FG1 (active "
                     "accommodation)", settings=_COLLISION, plot=plot_fine,
         group="fine motion")(run_collision_accommodation)
register(name="load-steady",
         description="Constant 50 lbf load on the sensor at rest in free space, then released",
         settings=fine_settings(rate=0.0, barrier=None, load=50.0, load_on=0.05,
                                load_off=0.35), plot=plot_fine,
         group="fine motion")(run_load_steady)
register(name="worn-collision",
         description="Collision at 0.0324 rad/s with the worn-seal parameter set",
         settings=fine_settings(rate=0.0324, barrier=0.005, duration=3.0, dt=5e-4),
         plot=plot_fine,
         default_params="worn", group="fine motion")(run_collision_accommodation)
register(name="worn-load",
         description="Constant 50 lbf load on the sensor with the worn-seal parameter set",
         settings=fine_settings(rate=0.0, barrier=None, load=50.0, load_on=0.05,
                                load_off=1.05, duration=1.5, dt=5e-4), plot=plot_fine,
         default_params="worn",
         group="fine motion")(run_load_steady)
register(name="touch",
         description="Approach and hold a commanded force, linear / square / sqrt force laws",
         settings=fine_settings(rate=0.0, barrier=0.02, duration=1.0, setpoint=10.0,
                                law="all"), plot=plot_fine, group="fine motion")(run_touch)

__all__ = ["CONTACT"]
