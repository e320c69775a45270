"""The digital computer in the loop: FEEL, its A/D and D/A, quantisation and limit cycles.

Every run here is the analog servo (:func:`hydroservo.engine.build_model` with
``loop="servo"``) stepped between computer updates at ``p.update_hz`` with the D/A output
held, and FEEL (:mod:`hydroservo.feel`, 18-bit arithmetic) run at every update on the A/D
sample. The interface scaling (A/D lbf per count, D/A rad per count, shifts) is inferred in
:mod:`hydroservo.interfaces`; FG in physical units is mapped to the nearest force shift, the
commanded rate to the nearest COMRAT word, and both requested and realised values are
reported.

Experiments: ``rig-collision`` (barrier contact, limit cycle or not), ``rig-load`` (constant
load in free space), ``limit-cycle-map`` (rate x FG grid with the calibration runs A-E of
``spec/experiments.md`` overlaid), ``update-rate-stability`` (largest stable FG against the
update rate, continuous lag model and digital simulation).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..analysis import limitcycle as lc
from ..engine import build_model, simulate
from ..errors import SettingError, SimulationDivergedError
from ..interfaces import (
    DEFAULT_INTERFACE,
    RigInterface,
    comrat_for_rate,
    feel_memory,
    interface_notes,
    physical_fg,
    shift_for_fg,
    static_contact_stiffness,
)
from ..parameters import ParameterSet
from ..plots.time import time_traces_plot
from .registry import ExperimentResult, Setting, register

GROUP = "digital computer"

#: The calibration runs of spec/experiments.md: (run, rate rad/s, FG, limit cycle observed).
CALIBRATION_RUNS = (
    ("A", 0.0324, 0.0012, False),
    ("B", 0.0324, 0.0024, False),
    ("C", 0.0324, 0.0048, True),
    ("D", 0.0324, 0.0096, True),
    ("E", 0.0135, 0.0096, True),
)

_FAR = 1e3  # rad: a barrier never reached


def interface_settings() -> tuple[Setting, ...]:
    """The A/D, D/A and FEEL settings every digital experiment shares."""
    d = DEFAULT_INTERFACE
    return (
        Setting("adc_bits", d.adc_bits, "", "A/D resolution", kind="int", low=2, high=12),
        Setting("lb_per_count", d.lb_per_count, "lbf", "force per A/D count", low=1e-6),
        Setting("adc_offset_counts", d.adc_offset_counts, "", "A/D offset, counts",
                low=-100.0, high=100.0),
        Setting("rad_per_count", d.rad_per_count, "rad", "position command per D/A count "
                "(four UPCOM units)", low=1e-9),
        Setting("noise_lb", d.noise_lb, "lbf", "white noise on the force signal (std)",
                low=0.0),
        Setting("hum_lb", d.hum_lb, "lbf", "mains hum amplitude on the force signal", low=0.0),
        Setting("hum_hz", d.hum_hz, "Hz", "mains hum frequency", low=0.0),
        Setting("shftp", d.shftp, "", "SHFTP, right shift of COMPOS", kind="int", low=0,
                high=17),
        Setting("delay", d.delay, "", "one-update computation delay on the D/A", kind="bool"),
        Setting("seed", 0, "", "noise seed", kind="int", low=0),
    )


def interface_from(settings: dict) -> RigInterface:
    """A :class:`RigInterface` from the shared settings (force shift still the default)."""
    return DEFAULT_INTERFACE.replace(
        adc_bits=settings["adc_bits"], lb_per_count=settings["lb_per_count"],
        adc_offset_counts=settings["adc_offset_counts"], rad_per_count=settings["rad_per_count"],
        noise_lb=settings["noise_lb"], hum_lb=settings["hum_lb"], hum_hz=settings["hum_hz"],
        shftp=settings["shftp"], delay=settings["delay"])


@functools.lru_cache(maxsize=16)
def _servo_model(p: ParameterSet):
    return build_model(p, "servo")


def detection_threshold_lb(p: ParameterSet, interface: RigInterface) -> float:
    """Peak-to-peak force above which a post-contact oscillation counts, lbf.

    The larger of 1.5 A/D counts and a tenth of the force of one D/A step (the limit cycle
    hunts between two D/A counts, so its size is of the order of a D/A step's force), plus
    what noise and hum alone would show (six standard deviations, twice the hum amplitude).
    """
    step = static_contact_stiffness(p) * interface.rad_per_count
    return (max(1.5 * interface.lb_per_count, 0.1 * step) + 6.0 * interface.noise_lb
            + 2.0 * interface.hum_lb)


def run_rig(p: ParameterSet, interface: RigInterface, comrat: int, duration_s: float,
            barrier_rad: float | None = None, load_lb: float = 0.0, load_on_s: float = 0.0,
            seed: int = 0):
    """One digital run: FEEL at ``p.update_hz`` driving the analog servo.

    Parameters
    ----------
    p : ParameterSet
    interface : RigInterface
        With the force shift to use.
    comrat : int
        Constant COMRAT word (:func:`hydroservo.interfaces.feel_memory`).
    duration_s : float
    barrier_rad : float, optional
        None: no barrier.
    load_lb, load_on_s : float
        Constant load on the sensor from ``load_on_s``.
    seed : int

    Returns
    -------
    hydroservo.engine.Simulation
    """
    model = _servo_model(p)
    barrier = _FAR if barrier_rad is None else barrier_rad
    z0 = model.initial_z(inputs={"thB": barrier})
    schedule = [(load_on_s, "F_load", load_lb)] if load_lb else None
    controller = interface.controller(feel_memory(comrat), seed=seed)
    return simulate(model, duration_s, 1.0 / p.update_hz, z0, schedule=schedule,
                    controller=controller)


def _trace(sim) -> dict[str, np.ndarray]:
    return {"t_s": sim.t, "force_lb": sim.output("F"), "thc_rad": sim.signal("thc"),
            "th_rad": sim.signal("th")}


def collision_case(p: ParameterSet, interface: RigInterface, rate: float, FG: float,
                   barrier_rad: float, duration_s: float, settle_fraction: float = 0.5,
                   seed: int = 0, keep_trace: bool = True) -> dict:
    """Run one barrier collision and classify it (simulation, rule, static map).

    Returns
    -------
    dict
        ``metrics`` (JSON-able), ``trace`` (or None), ``detection`` (:class:`LimitCycle`).
    """
    hz = p.update_hz
    q = shift_for_fg(FG, interface, hz)
    iface = interface.replace(force_shift=q.setting)
    cr = comrat_for_rate(rate, iface, hz)
    if cr.setting <= 0:
        raise SettingError(f"rate = {rate} rad/s gives COMRAT {cr.setting}: a collision needs "
                           f"a positive rate of at least half a count "
                           f"({0.5 * cr.realised / max(cr.setting, 1) if cr.setting else 0:g})")
    rule = lc.rule_predicts_limit_cycle(p, iface, FG=q.realised)
    smap = lc.static_map_prediction(p, iface, cr.setting, barrier_rad)
    fraction = lc.limit_cycle_fraction(p, iface, cr.setting, barrier_rad, n_placements=32)
    metrics: dict[str, object] = {
        "fg_requested": FG, "fg_shift": q.setting, "fg_realised": q.realised,
        "comrat": cr.setting, "rate_requested": rate, "rate_realised": cr.realised,
        "delta_thF_lsb": rule.delta_thF_lsb,
        "rule_predicts_limit_cycle": rule.limit_cycle,
        "map_predicts_limit_cycle": smap.limit_cycle,
        "map_limit_cycle_fraction": fraction,
        "static_stiffness_lb_rad": rule.static_stiffness_lb_rad,
        "force_per_da_step_lb": rule.force_per_da_step_lb,
    }
    try:
        sim = run_rig(p, iface, cr.setting, duration_s, barrier_rad, seed=seed)
    except SimulationDivergedError as exc:
        metrics.update({"diverged": True, "limit_cycle": False,
                        "limit_cycle_amplitude_lb": math.nan, "limit_cycle_period_s": math.nan,
                        "final_force_lb": math.nan, "note": str(exc)})
        return {"metrics": metrics, "trace": None, "detection": None}
    F = sim.output("F")
    contact = sim.in_contact()
    t_contact = float(sim.t[np.argmax(contact)]) if contact.any() else math.nan
    det = lc.detect_limit_cycle(sim.t, F, t_contact, settle_fraction=settle_fraction,
                                tol_lb=detection_threshold_lb(p, iface),
                                position=sim.signal("th"))
    thc = sim.signal("thc")
    window = sim.t >= det.window_start_s if np.isfinite(det.window_start_s) else sim.t > 0
    counts = np.unique(np.round(thc[window] / iface.rad_per_count))
    metrics.update({
        "diverged": False,
        "limit_cycle": det.limit_cycle,
        "limit_cycle_amplitude_lb": det.amplitude_lb if det.limit_cycle else 0.0,
        "limit_cycle_amplitude_rad": det.amplitude_rad if det.limit_cycle else 0.0,
        "limit_cycle_period_s": det.period_s,
        "final_force_lb": float(F[-1]),
        "mean_force_after_transient_lb": det.mean_force_lb,
        "peak_force_lb": float(F.max()),
        "contact_time_s": t_contact,
        "da_counts_after_transient": int(len(counts)),
        "detection_threshold_lb": det.threshold_lb,
    })
    return {"metrics": metrics, "trace": _trace(sim) if keep_trace else None, "detection": det}


# ------------------------------------------------------------------ rig-collision

def run_rig_collision(p: ParameterSet, settings: dict) -> ExperimentResult:
    iface = interface_from(settings)
    if p.FG <= 0:
        raise SettingError(f"FG = {p.FG}: the digital rig sets FG by a shift; it must be > 0")
    case = collision_case(p, iface, settings["rate"], p.FG, settings["barrier_rad"],
                          settings["duration_s"], settings["settle_fraction"], settings["seed"])
    m = case["metrics"]
    this = "this one hunts" if m["map_predicts_limit_cycle"] else "not this one"
    notes = [
        f"FG {p.FG:g} -> force shift {m['fg_shift']} (realised {m['fg_realised']:.4g}); "
        f"rate {settings['rate']:g} rad/s -> COMRAT {m['comrat']} (realised "
        f"{m['rate_realised']:.4g} rad/s).",
        f"Rule: one D/A step changes thF by {m['delta_thF_lsb']:.3g} LSB "
        f"({'>=' if m['rule_predicts_limit_cycle'] else '<'} 2: "
        f"{'may limit-cycle' if m['rule_predicts_limit_cycle'] else 'settles'}); the static "
        f"map hunts for {100 * m['map_limit_cycle_fraction']:.0f}% of barrier placements "
        f"within a D/A step ({this}).",
    ]
    if m.get("diverged"):
        notes.append(f"The simulation diverged: {m['note']}")
    else:
        notes.append(
            f"Simulation: {'limit cycle' if m['limit_cycle'] else 'settles'} after contact at "
            f"{m['contact_time_s']:.3g} s (force peak-to-peak after the transient "
            f"{2 * case['detection'].amplitude_lb:.3g} lbf against a threshold of "
            f"{m['detection_threshold_lb']:.3g} lbf; {m['da_counts_after_transient']} D/A "
            "count(s) in use).")
    notes += interface_notes(iface.replace(force_shift=m["fg_shift"]), p)
    return ExperimentResult("rig-collision", metrics=m,
                            traces={"collision": case["trace"]} if case["trace"] else {},
                            notes=notes)


def plot_rig(result: ExperimentResult):
    return [time_traces_plot(tr, columns=["force_lb", ("thc_rad", "th_rad")],
                             title=f"{result.experiment}: {name}")
            for name, tr in result.traces.items()]


register(
    name="rig-collision",
    description="Barrier collision with FEEL in the loop (worn-seal gains, 2000 updates/s): "
                "limit cycle or not, against the thesis's 2-LSB rule",
    settings=(
        Setting("rate", 0.0324, "rad/s", "commanded rate (nearest COMRAT word)", low=0.0,
                high=10.0),
        Setting("barrier_rad", 0.005, "rad", "barrier angle", low=1e-6, high=0.08),
        Setting("duration_s", 3.0, "s", "simulated time", low=0.01, high=60.0),
        Setting("settle_fraction", 0.5, "", "share of the time in contact skipped as transient",
                low=0.0, high=0.95),
        *interface_settings(),
    ),
    plot=plot_rig, default_params="worn", group=GROUP,
)(run_rig_collision)


# ------------------------------------------------------------------ rig-load

def _outside(x: int) -> bool:
    # FEEL's "|x| - band > 0" with band 0 and the hardware GSM: -1 counts as inside.
    return x > 0 or x < -1


def _feel_uprate(comrat: int, intfor: int, limit: int = 0o1000) -> int:
    """UPRATE for a held INTFOR (FEDBND = DEDBND = 0, listing limits)."""
    rforce = max(min(intfor, 0o10000), -0o10000) if _outside(intfor) else 0
    intrat = comrat - rforce
    return max(min(intrat, limit), -limit) if _outside(intrat) else 0


def run_rig_load(p: ParameterSet, settings: dict) -> ExperimentResult:
    iface = interface_from(settings)
    hz = p.update_hz
    q = shift_for_fg(p.FG, iface, hz)
    iface = iface.replace(force_shift=q.setting)
    load = settings["load_lb"]
    sim = run_rig(p, iface, 0, settings["duration_s"], None, load_lb=load,
                  load_on_s=settings["load_on_s"], seed=settings["seed"])
    t, th, thc = sim.t, sim.signal("th"), sim.signal("thc")
    on = settings["load_on_s"]
    steady = t > on + 0.4 * (t[-1] - on)
    rate = float(np.polyfit(t[steady], th[steady], 1)[0])
    unit = physical_fg(iface, hz) * iface.lb_per_count * 2 ** iface.force_shift
    count = math.floor(load / iface.lb_per_count + iface.adc_offset_counts + 0.5)
    uprate = _feel_uprate(0, count >> iface.force_shift)
    rforce = count >> iface.force_shift
    m = {"rate_rad_s": rate, "expected_rate_rad_s": -q.realised * load,
         "expected_rate_quantised_rad_s": uprate * unit,
         "command_rate_rad_s": float(np.polyfit(t[steady], thc[steady], 1)[0]),
         "fg_shift": q.setting, "fg_realised": q.realised, "load_lb": load,
         "rforce_counts": int(rforce)}
    notes = [f"A {load:g} lbf load reads {count} A/D counts; RFORCE = {rforce} COMRAT LSB, so "
             f"the arm moves away at {m['expected_rate_quantised_rad_s']:.4g} rad/s (the "
             f"unquantised -FG x load = {m['expected_rate_rad_s']:.4g} rad/s); simulated "
             f"{rate:.4g} rad/s.", *interface_notes(iface, p)]
    return ExperimentResult("rig-load", metrics=m, traces={"load": _trace(sim)}, notes=notes)


register(
    name="rig-load",
    description="Constant load on the sensor in free space with FEEL in the loop: the rate",
    settings=(
        Setting("load_lb", 10.0, "lbf", "constant load on the sensor", low=-140.0, high=140.0),
        Setting("load_on_s", 0.05, "s", "load applied at", low=0.0),
        Setting("duration_s", 1.0, "s", "simulated time", low=0.05, high=60.0),
        *interface_settings(),
    ),
    plot=plot_rig, default_params="worn", group=GROUP,
)(run_rig_load)
