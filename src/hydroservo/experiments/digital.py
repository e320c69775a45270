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

Collisions have one path: :func:`run_collisions` sets up every case (FG by the force shift,
the rate by the COMRAT word, the rule and the static map), runs them all through
:func:`hydroservo.batch.simulate_batch` and classifies each recorded trace with the one
compiled classifier (:func:`hydroservo.analysis.limitcycle.classify_collision_traces`).
``rig-collision`` runs one case through it, ``limit-cycle-map`` a grid of cases and
placements, and a sweep of ``rig-collision`` whole chunks (:func:`collision_batch`, its
``batch`` hook).

What they find with the defaults (worn set, inferred interface, no hum or noise)
---------------------------------------------------------------------------------
* A limit cycle hunts between two D/A counts; whether a case hunts depends on where the
  barrier sits within a D/A step, so a case is classified over several placements.
* Runs A, B, D, E come out as observed; C (FG 0.0048) settles, because the worn set's zH
  (1.921) leaves the servo too soft in contact: its static contact stiffness lies outside
  the interval the calibration table implies (:func:`calibration_stiffness_interval`).
* Hum and noise on the force signal (``--set hum_lb=...``, ``noise_lb=...``) dither RFORCE;
  the detector averages them over one hum period.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..analysis import limitcycle as lc
from ..analysis import rootlocus as rl
from ..batch import model_for, simulate_batch
from ..engine import simulate
from ..errors import SettingError, SimulationDivergedError, UnstableDesignError
from ..interfaces import (
    CALIBRATION_RATE_PER_COUNT,
    CALIBRATION_RUNS,
    DEFAULT_INTERFACE,
    LIMITR_COUNTS,
    RigInterface,
    comrat_for_rate,
    feel_memory,
    feel_response,
    interface_notes,
    limitc_rad,
    physical_fg,
    rate_hold_updates,
    rate_per_comrat,
    shift_for_fg,
    static_contact_stiffness,
)
from ..loops import fg_loop_open
from ..parameters import ParameterSet, load_parameters
from ..plots.time import time_traces_plot
from .registry import ExperimentResult, Setting, get, register, resolve_settings

__all__ = ["CALIBRATION_RUNS", "CollisionCase", "calibration_stiffness_interval",
           "calibration_zh_interval", "classify_case", "classify_cases", "collision_batch",
           "collision_case", "detection_threshold_lb", "digital_stable", "run_collisions",
           "run_rig", "sampled_max_stable_fg"]

GROUP = "digital computer"

_FAR = 1e3  # rad: a barrier never reached

#: The largest commanded rate FEEL realises with the inferred interface at 2000 updates/s:
#: LIMITR COMRAT counts (the bound of the rate settings; the exact limit for other scales
#: is checked by :func:`hydroservo.interfaces.comrat_for_rate`).
RATE_SETTING_MAX = LIMITR_COUNTS * CALIBRATION_RATE_PER_COUNT

# Detection threshold (:func:`detection_threshold_lb`); the reasoning is in the comments.
#: A limit cycle moves the command by whole D/A steps, so its force swing is of the order of
#: one step's force K_static q; a tenth of that is far below any hunting and above what the
#: contact transient still rings with after ``settle_fraction`` of the time in contact.
DA_STEP_FRACTION = 0.1
#: White noise averaged over ``n`` samples has a standard deviation ``noise_lb / sqrt(n)``;
#: a window of a few hundred samples stays inside +-3 of them (6 peak-to-peak) but for a
#: chance of order 1e-3 per sample pair at the extremes.
NOISE_SIGMAS = 6.0
#: Hum left after averaging over one period rounded to whole updates: for 60 Hz at 2000
#: updates/s (33 samples for 33.3) the residue is about 2 % of the amplitude peak-to-peak;
#: a fifth leaves a tenfold margin for hum frequencies further off the update grid.
HUM_RESIDUE_AVERAGED = 0.2
#: Without averaging (hum period shorter than two updates) the hum passes in full: twice its
#: amplitude peak-to-peak.
HUM_RESIDUE_RAW = 2.0
#: Barrier placements within one D/A step for the static map's share of hunting placements
#: (:func:`hydroservo.analysis.limitcycle.limit_cycle_fraction`): the share is about
#: ``1 - 2/dthF``, resolved to 1/32 (3 %) for 32 walks of at most 128 counts each.
MAP_PLACEMENTS = 32
#: A quantisation limit cycle hunts the D/A: after the transient the count must reverse at
#: least twice (up, down, up) besides the force trace oscillating.
HUNTING_REVERSALS = 2
#: The kick of :func:`digital_stable`: the barrier starts this share of the held force's
#: sensor deflection closer, a step of this share of the force at t = 0.
KICK_FRACTION = 0.1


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


_INTERFACE_KEYS = ("adc_bits", "lb_per_count", "adc_offset_counts", "rad_per_count",
                   "noise_lb", "hum_lb", "hum_hz", "shftp", "delay")


@functools.lru_cache(maxsize=256)
def _interface(values: tuple) -> RigInterface:
    return DEFAULT_INTERFACE.replace(**dict(zip(_INTERFACE_KEYS, values, strict=True)))


def interface_from(settings: dict) -> RigInterface:
    """A :class:`RigInterface` from the shared settings (force shift still the default)."""
    return _interface(tuple(settings[k] for k in _INTERFACE_KEYS))


def _hum_window(p: ParameterSet, interface: RigInterface) -> int:
    """Samples in one hum period: the detector's averaging window (1: clean signal).

    Also used with noise alone: one mains period (16.7 ms at 60 Hz) is short against the
    limit cycles (tens of ms) and cuts the noise by its square root.
    """
    if (interface.hum_lb <= 0 and interface.noise_lb <= 0) or interface.hum_hz <= 0:
        return 1
    return max(1, int(round(p.update_hz / interface.hum_hz)))


def detection_threshold_lb(p: ParameterSet, interface: RigInterface) -> float:
    """Peak-to-peak force above which a post-contact oscillation counts, lbf.

    The larger of :data:`~hydroservo.analysis.limitcycle.SETTLED_ADC_COUNTS` A/D counts and
    :data:`DA_STEP_FRACTION` of the force of one D/A step, plus what noise and hum alone
    would leave: the detector sees the force averaged over one hum period
    (:func:`_hum_window`), so :data:`NOISE_SIGMAS` standard deviations of the averaged noise
    and :data:`HUM_RESIDUE_AVERAGED` of the hum amplitude (:data:`HUM_RESIDUE_RAW` when
    nothing is averaged).
    """
    step = static_contact_stiffness(p) * interface.rad_per_count
    n = _hum_window(p, interface)
    return (max(lc.SETTLED_ADC_COUNTS * interface.lb_per_count, DA_STEP_FRACTION * step)
            + NOISE_SIGMAS * interface.noise_lb / math.sqrt(n)
            + (HUM_RESIDUE_AVERAGED if n > 1 else HUM_RESIDUE_RAW) * interface.hum_lb)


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
    model = model_for(_servo_params(p))
    barrier = _FAR if barrier_rad is None else barrier_rad
    z0 = model.initial_z(inputs={"thB": barrier})
    schedule = [(load_on_s, "F_load", load_lb)] if load_lb else None
    controller = interface.controller(feel_memory(comrat, duration_s, p.update_hz), seed=seed)
    return simulate(model, duration_s, 1.0 / p.update_hz, z0, schedule=schedule,
                    controller=controller)


def _trace(sim) -> dict[str, np.ndarray]:
    return {"t_s": sim.t, "force_lb": sim.output("F"), "thc_rad": sim.signal("thc"),
            "th_rad": sim.signal("th")}


# ------------------------------------------------------------------ collisions (one path)

@functools.lru_cache(maxsize=256)
def _servo_params(p: ParameterSet) -> ParameterSet:
    """``p`` with FG at 0: the analog servo's model does not hold FG (FEEL applies it), so
    cases that differ only in FG share one model and one static stiffness."""
    return p if p.FG == 0.0 else p.replace(FG=0.0)


@dataclass(frozen=True)
class CollisionCase:
    """One barrier collision of the digital rig.

    ``FG`` is set by the nearest force shift, ``rate`` by the nearest COMRAT word; the
    interface's own ``force_shift`` is replaced.
    """

    p: ParameterSet
    interface: RigInterface
    rate: float
    FG: float
    barrier_rad: float
    duration_s: float
    settle_fraction: float = 0.5
    seed: int = 0


@functools.lru_cache(maxsize=1024)
def _shifted(interface: RigInterface, FG: float, update_hz: float):
    """The force shift nearest to FG and the interface with it."""
    q = shift_for_fg(FG, interface, update_hz)
    return q, interface.replace(force_shift=q.setting)


@functools.lru_cache(maxsize=4096)
def _predicted(servo: ParameterSet, interface: RigInterface, fg_realised: float, comrat: int,
               barrier_rad: float):
    """Rule, static map and detection threshold of a case (``interface`` with its shift)."""
    rule = lc.rule_predicts_limit_cycle(servo, interface, FG=fg_realised)
    k = rule.static_stiffness_lb_rad
    smap = lc.static_map_prediction(servo, interface, comrat, barrier_rad, k_static=k)
    fraction = lc.limit_cycle_fraction(servo, interface, comrat, barrier_rad,
                                       n_placements=MAP_PLACEMENTS, k_static=k)
    metrics = {
        "delta_thF_lsb": rule.delta_thF_lsb,
        "rule_predicts_limit_cycle": rule.limit_cycle,
        "map_predicts_limit_cycle": smap.limit_cycle,
        "map_limit_cycle_fraction": fraction,
        "static_stiffness_lb_rad": k,
        "force_per_da_step_lb": rule.force_per_da_step_lb,
    }
    return metrics, detection_threshold_lb(servo, interface), _hum_window(servo, interface)


def _prepare(case: CollisionCase):
    """Everything about a case before it runs: (servo set, interface with the shift, COMRAT,
    predicted metrics, detection threshold, averaging window). Raises SettingError on a case
    FEEL cannot run."""
    hz = float(case.p.update_hz)
    rate_hold_updates(case.duration_s, hz)
    servo = _servo_params(case.p)
    q, iface = _shifted(case.interface, float(case.FG), hz)
    cr = comrat_for_rate(float(case.rate), iface, hz)
    if cr.setting <= 0:
        raise SettingError(f"rate = {case.rate:g} rad/s gives COMRAT {cr.setting}: a collision "
                           "needs a positive rate of at least half a COMRAT count "
                           f"({0.5 * rate_per_comrat(iface, hz):.4g} rad/s)")
    predicted, threshold, n_avg = _predicted(servo, iface, q.realised, cr.setting,
                                             float(case.barrier_rad))
    metrics = {"fg_requested": case.FG, "fg_shift": q.setting, "fg_realised": q.realised,
               "comrat": cr.setting, "rate_requested": case.rate, "rate_realised": cr.realised,
               **predicted}
    return servo, iface, cr.setting, metrics, threshold, n_avg


def _unstable_message(model) -> str:
    try:
        model.check_stable()
    except UnstableDesignError as exc:
        return str(exc)
    return "the closed loop is unstable"  # pragma: no cover - simulate_batch flagged it


def run_collisions(cases: Sequence[CollisionCase], keep_traces: bool = False) -> list[dict]:
    """Run barrier collisions through :func:`hydroservo.batch.simulate_batch` and classify.

    Every case is set up first (so a bad one is refused before anything runs), then the
    cases run in batches of equal duration and update rate, each trace classified by
    :func:`hydroservo.analysis.limitcycle.classify_collision_traces` as its chunk finishes.

    Parameters
    ----------
    cases : sequence of CollisionCase
    keep_traces : bool
        Keep each case's force, command and arm traces.

    Returns
    -------
    list of dict
        Per case ``metrics`` (JSON-able), ``trace`` (or None), ``detection``
        (:class:`~hydroservo.analysis.limitcycle.LimitCycle`, None when it diverged), and
        ``unstable`` (None, or why the loop was not run: an unstable linear mode).

    Raises
    ------
    SettingError
        On a case FEEL cannot run (FG <= 0, a rate outside 0.5 .. LIMITR COMRAT counts, a run
        longer than the rate hold) or a window after the transient too short to judge.
    """
    cases = list(cases)
    prepared = [_prepare(c) for c in cases]
    out: list[dict | None] = [None] * len(cases)
    memories: dict[int, np.ndarray] = {}  # one FEEL memory per COMRAT word (the engine copies)
    groups: dict[tuple[float, float], list[int]] = {}
    for i, c in enumerate(cases):
        groups.setdefault((float(c.duration_s), float(c.p.update_hz)), []).append(i)
    for (duration, hz), members in groups.items():
        models, z0s, ctrls = [], [], []
        for i in members:
            servo, iface, comrat = prepared[i][:3]
            model = model_for(servo)
            models.append(model)
            z0s.append(model.initial_z(inputs={"thB": float(cases[i].barrier_rad)}))
            if comrat not in memories:
                memories[comrat] = feel_memory(comrat)
            ctrls.append(iface.controller(memories[comrat], seed=int(cases[i].seed)))

        def classify(chunk, members=members):
            idx = [members[j] for j in chunk.cases]
            s = chunk.signals
            rows = lc.classify_collision_traces(
                chunk.t, s["F"], s["contact"], s["thc"], s["th"],
                [cases[i].settle_fraction for i in idx], [prepared[i][4] for i in idx],
                [prepared[i][5] for i in idx], [prepared[i][1].rad_per_count for i in idx],
                run=~chunk.diverged)
            for j, i in enumerate(idx):
                trace = None
                if keep_traces:
                    keep = np.isfinite(s["F"][j])
                    trace = {"t_s": chunk.t[keep], "force_lb": s["F"][j][keep],
                             "thc_rad": s["thc"][j][keep], "th_rad": s["th"][j][keep]}
                out[i] = {"row": rows[j], "trace": trace}
            return {}

        res = simulate_batch(models, duration, 1.0 / hz, np.stack(z0s), ctrls, metric=classify,
                             record=("F", "contact", "thc", "th"))
        for j, i in enumerate(members):
            if res.unstable[j]:
                out[i] = {"unstable": _unstable_message(models[j])}
            elif res.diverged[j]:
                out[i]["diverged_at_s"] = float(res.steps[j] / hz)
    return [_collision_result(prepared[i], out[i]) for i in range(len(cases))]


def _collision_result(prepared, got: dict) -> dict:
    metrics, threshold = dict(prepared[3]), prepared[4]
    if "unstable" in got:
        return {"metrics": metrics, "trace": None, "detection": None,
                "unstable": got["unstable"]}
    if "diverged_at_s" in got:
        metrics.update({"diverged": True, "limit_cycle": False,
                        "limit_cycle_amplitude_lb": math.nan, "limit_cycle_period_s": math.nan,
                        "final_force_lb": math.nan,
                        "note": f"the simulation diverged at t = {got['diverged_at_s']:.4g} s: "
                                "the loop is unstable with these parameters"})
        return {"metrics": metrics, "trace": got["trace"], "detection": None, "unstable": None}
    r = got["row"]
    det = lc.LimitCycle(r["force_trace_oscillates"], r["amplitude_lb"], r["peak_to_peak_lb"],
                        r["amplitude_rad"], r["period_s"], r["mean_force_lb"], threshold,
                        r["decaying"], r["window_start_s"], r["creeping"])
    cycling = bool(det.limit_cycle and r["da_reversals"] >= HUNTING_REVERSALS)
    metrics.update({
        "diverged": False,
        # A quantisation limit cycle hunts the D/A: the trace detector must agree with the
        # D/A count reversing after the transient.
        "limit_cycle": cycling,
        "force_trace_oscillates": det.limit_cycle,
        "limit_cycle_amplitude_lb": det.amplitude_lb if cycling else 0.0,
        "limit_cycle_amplitude_rad": det.amplitude_rad if cycling else 0.0,
        "limit_cycle_period_s": det.period_s if cycling else math.nan,
        "final_force_lb": r["final_force_lb"],
        "mean_force_after_transient_lb": det.mean_force_lb,
        "force_peak_to_peak_after_transient_lb": det.peak_to_peak_lb,
        "peak_force_lb": r["peak_force_lb"],
        "contact_time_s": r["contact_time_s"],
        "da_counts_after_transient": r["da_counts"],
        "da_reversals_after_transient": r["da_reversals"],
        "still_creeping": det.creeping,
        "detection_threshold_lb": threshold,
    })
    return {"metrics": metrics, "trace": got["trace"], "detection": det, "unstable": None}


def collision_case(p: ParameterSet, interface: RigInterface, rate: float, FG: float,
                   barrier_rad: float, duration_s: float, settle_fraction: float = 0.5,
                   seed: int = 0, keep_trace: bool = True) -> dict:
    """Run one barrier collision and classify it (simulation, rule, static map).

    One case of :func:`run_collisions`.

    Returns
    -------
    dict
        ``metrics`` (JSON-able), ``trace`` (or None), ``detection`` (:class:`LimitCycle`).

    Raises
    ------
    UnstableDesignError
        When the servo has an unstable linear mode (it is not simulated).
    """
    res = run_collisions([CollisionCase(p, interface, rate, FG, barrier_rad, duration_s,
                                        settle_fraction, seed)], keep_traces=keep_trace)[0]
    if res["unstable"]:
        raise UnstableDesignError(res["unstable"])
    return res


def _scalar(metrics: Mapping[str, object]) -> dict[str, object]:
    from ..sweep import scalar_metrics

    return scalar_metrics(metrics)


def _collision_specs(params, cases: Sequence[Mapping]) -> list[CollisionCase]:
    """The cases of a ``rig-collision`` sweep chunk (``--set`` dicts) as CollisionCases."""
    exp = get("rig-collision")
    base = load_parameters(exp.default_params if params is None else params)
    sets: dict[tuple, ParameterSet] = {}
    specs = []
    for case in cases:
        settings, overrides = resolve_settings(exp, case)
        key = tuple(sorted((k, repr(v)) for k, v in overrides.items()))
        if key not in sets:
            sets[key] = base.with_overrides(overrides, source="--set") if overrides else base
        p = sets[key]
        specs.append(CollisionCase(p, interface_from(settings), settings["rate"], p.FG,
                                   settings["barrier_rad"], settings["duration_s"],
                                   settings["settle_fraction"], settings["seed"]))
    return specs


def collision_batch(params, cases: Sequence[Mapping]) -> list[dict]:
    """``rig-collision``'s batch hook: a chunk of a sweep through :func:`run_collisions`.

    Parameters
    ----------
    params : str, PathLike, ParameterSet or None
        The parameter set (None: the experiment's default, ``worn``).
    cases : sequence of mapping
        ``--set`` style values per case: the experiment's settings and parameter overrides.

    Returns
    -------
    list of dict
        Per case the scalar metrics ``run_experiment("rig-collision", params, case)`` gives;
        a case whose loop is unstable gets ``error`` (as a per-case sweep records it).
    """
    rows = []
    for res in run_collisions(_collision_specs(params, cases)):
        rows.append({"error": res["unstable"]} if res["unstable"] else _scalar(res["metrics"]))
    return rows


def _validate_collision_cases(params, cases: Sequence[Mapping]) -> None:
    """Refuse a bad case of a sweep before anything runs (setup only, no simulation)."""
    for spec in _collision_specs(params, cases):
        _prepare(spec)


collision_batch.validate = _validate_collision_cases


# ------------------------------------------------------------------ rig-collision

def run_rig_collision(p: ParameterSet, settings: dict) -> ExperimentResult:
    """One barrier collision with FEEL in the loop: limit cycle or not, and the 2-LSB rule."""
    iface = interface_from(settings)
    case = collision_case(p, iface, settings["rate"], p.FG, settings["barrier_rad"],
                          settings["duration_s"], settings["settle_fraction"], settings["seed"])
    m = case["metrics"]
    this = "this one hunts" if m["map_predicts_limit_cycle"] else "not this one"
    notes = [
        f"FG {p.FG:g} -> force shift {m['fg_shift']} (realised {m['fg_realised']:.4g}); "
        f"rate {settings['rate']:g} rad/s -> COMRAT {m['comrat']} (realised "
        f"{m['rate_realised']:.4g} rad/s).",
        f"Rule: one D/A step changes thF by {m['delta_thF_lsb']:.3g} LSB "
        f"({'>=' if m['rule_predicts_limit_cycle'] else '<'} {lc.RULE_THRESHOLD_LSB:g}: "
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
            f"{m['force_peak_to_peak_after_transient_lb']:.3g} lbf against a threshold of "
            f"{m['detection_threshold_lb']:.3g} lbf; {m['da_counts_after_transient']} D/A "
            "count(s) in use).")
    notes += interface_notes(iface.replace(force_shift=m["fg_shift"]), p,
                             barrier_rad=settings["barrier_rad"])
    return ExperimentResult("rig-collision", metrics=m,
                            traces={"collision": case["trace"]} if case["trace"] else {},
                            notes=notes)


def plot_rig(result: ExperimentResult):
    """Force, and position command against arm angle, against time."""
    return [time_traces_plot(tr, columns=["force_lb", ("thc_rad", "th_rad")],
                             title=f"{result.experiment}: {name}")
            for name, tr in result.traces.items()]


register(
    name="rig-collision",
    description="Barrier collision with FEEL in the loop (worn-seal gains, 2000 updates/s): "
                "limit cycle or not, against the thesis's 2-LSB rule",
    settings=(
        Setting("rate", 0.0324, "rad/s", "commanded rate (nearest COMRAT word, at most "
                "LIMITR counts)", low=0.0, high=RATE_SETTING_MAX),
        Setting("barrier_rad", 0.005, "rad", "barrier angle", low=1e-6, high=0.08),
        Setting("duration_s", 3.0, "s", "simulated time", low=0.01, high=60.0),
        Setting("settle_fraction", 0.5, "", "share of the time in contact skipped as transient",
                low=0.0, high=0.95),
        *interface_settings(),
    ),
    plot=plot_rig, default_params="worn", group=GROUP, batch=collision_batch,
)(run_rig_collision)


# ------------------------------------------------------------------ rig-load

def run_rig_load(p: ParameterSet, settings: dict) -> ExperimentResult:
    """A constant load on the sensor with FEEL in the loop: the rate it drives."""
    iface = interface_from(settings)
    hz = p.update_hz
    on, duration = settings["load_on_s"], settings["duration_s"]
    if not on < duration:
        raise SettingError(f"load_on_s = {on:g} s: the load must come on before the end of the "
                           f"run (duration_s = {duration:g} s)")
    q = shift_for_fg(p.FG, iface, hz)
    iface = iface.replace(force_shift=q.setting)
    load = settings["load_lb"]
    sim = run_rig(p, iface, 0, duration, None, load_lb=load, load_on_s=on,
                  seed=settings["seed"])
    t, th, thc = sim.t, sim.signal("th"), sim.signal("thc")
    # The rate is read before the command reaches the excursion limit LIMITC, if it does
    # (within a D/A step and a half of it: the last step before the clamp).
    free = np.abs(thc) < limitc_rad(iface) - 1.5 * iface.rad_per_count
    at_limit = not bool(free.all())
    end = t[np.argmin(free)] if at_limit else t[-1]
    steady = (t > on + 0.4 * (end - on)) & (t <= end)
    if steady.sum() < 10:
        raise SettingError(f"load_lb = {load}: the command reaches LIMITC before a steady rate "
                           "can be read; use a smaller load or a shorter duration_s")
    rate = float(np.polyfit(t[steady], th[steady], 1)[0])
    unit = rate_per_comrat(iface, hz)
    # What FEEL makes of the held load: one cycle of the program on its A/D word.
    feel_vars = feel_response(iface, 0, load)
    rforce, uprate = feel_vars["RFORCE"], feel_vars["UPRATE"]
    m = {"rate_rad_s": rate, "expected_rate_rad_s": -q.realised * load,
         "expected_rate_quantised_rad_s": uprate * unit,
         "command_rate_rad_s": float(np.polyfit(t[steady], thc[steady], 1)[0]),
         "fg_shift": q.setting, "fg_realised": q.realised, "load_lb": load,
         "rforce_counts": int(rforce), "uprate_counts": int(uprate),
         "reached_limitc": at_limit, "rate_read_until_s": float(end)}
    notes = [f"A {load:g} lbf load reads {feel_vars['FORCE']} A/D counts; RFORCE = {rforce} "
             f"COMRAT LSB and UPRATE = {uprate}, so the arm moves at "
             f"{m['expected_rate_quantised_rad_s']:.4g} rad/s (the unquantised -FG x load = "
             f"{m['expected_rate_rad_s']:.4g} rad/s); simulated {rate:.4g} rad/s.",
             "FEEL's shifts are arithmetic (they floor): a small positive load below "
             f"2**{iface.force_shift} counts gives RFORCE 0, a small negative one -1, which "
             "the hardware GSM then treats as inside the zero deadband."]
    if at_limit:
        notes.append(f"The command reached LIMITC at {end:.3g} s; the rate is read before.")
    notes += interface_notes(iface, p)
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


# ------------------------------------------------------------------ limit-cycle map

def _placements(barrier_rad: float, q: float, n: int) -> list[float]:
    """``n`` barrier angles spread over one D/A step from ``barrier_rad``."""
    return [barrier_rad + q * j / n for j in range(n)]


def classify_cases(p: ParameterSet, interface: RigInterface, pairs: Sequence[tuple[float, float]],
                   barrier_rad: float, n_placements: int, duration_s: float,
                   settle_fraction: float = 0.5) -> list[dict]:
    """Classify (rate, FG) cases, each at several barrier placements within one D/A step.

    The thesis: whether the arm limit-cycles "also depends on where, within an increment, the
    arm sits when it meets the barrier"; the rig's placements are unknown, so a case counts
    as limit-cycling when any placement does. Every placement of every case runs in one
    :func:`run_collisions`.

    Returns
    -------
    list of dict
        Per pair: ``limit_cycle`` (any placement), ``fraction`` (share of placements),
        ``amplitude_lb`` (largest), ``period_s`` (median of the cycling ones), the rule's
        ``delta_thF_lsb`` and ``rule``, the map's ``map_fraction``, ``fg_realised``,
        ``fg_shift``, ``comrat``, ``rate_realised``, ``diverged`` (any placement) and
        ``placements`` (each placement's metrics).
    """
    barriers = _placements(barrier_rad, interface.rad_per_count, n_placements)
    specs = [CollisionCase(p, interface, rate, FG, b, duration_s, settle_fraction)
             for rate, FG in pairs for b in barriers]
    results = run_collisions(specs)
    out = []
    for k in range(len(pairs)):
        chunk = results[k * n_placements:(k + 1) * n_placements]
        if any(r["unstable"] for r in chunk):
            raise UnstableDesignError(chunk[0]["unstable"])
        cases = [r["metrics"] for r in chunk]
        cyc = [m["limit_cycle"] for m in cases]
        periods = [m["limit_cycle_period_s"] for m in cases if m["limit_cycle"]]
        m0 = cases[0]
        out.append({
            "limit_cycle": bool(any(cyc)), "fraction": float(np.mean(cyc)),
            "amplitude_lb": float(max(m["limit_cycle_amplitude_lb"] for m in cases)),
            "period_s": float(np.median(periods)) if periods else math.nan,
            "delta_thF_lsb": m0["delta_thF_lsb"], "rule": m0["rule_predicts_limit_cycle"],
            "map_fraction": m0["map_limit_cycle_fraction"], "fg_realised": m0["fg_realised"],
            "fg_shift": m0["fg_shift"], "comrat": m0["comrat"],
            "rate_realised": m0["rate_realised"],
            "diverged": bool(any(m.get("diverged") for m in cases)), "placements": cases})
    return out


def classify_case(p: ParameterSet, interface: RigInterface, rate: float, FG: float,
                  barrier_rad: float, n_placements: int, duration_s: float,
                  settle_fraction: float = 0.5) -> dict:
    """One (rate, FG) case of :func:`classify_cases`."""
    return classify_cases(p, interface, [(rate, FG)], barrier_rad, n_placements, duration_s,
                          settle_fraction)[0]


def calibration_stiffness_interval(interface: RigInterface, update_hz: float
                                   ) -> tuple[float, float]:
    """The static contact stiffness for which the rule classifies A-E as observed, lbf/rad.

    The rule says a run may limit-cycle when ``dthF = FG K_static q / rate_per_comrat`` is
    at least :data:`~hydroservo.analysis.limitcycle.RULE_THRESHOLD_LSB`, so each run of
    :data:`CALIBRATION_RUNS` (FG realised by its force shift) bounds K_static: from below if
    it cycled, from above if it did not.

    Returns
    -------
    (float, float)
        ``[lo, hi)``; empty (``lo >= hi``) if no stiffness reproduces the table.
    """
    lo, hi = 0.0, math.inf
    for _, _, fg, observed in CALIBRATION_RUNS:
        realised = shift_for_fg(fg, interface, update_hz).realised
        edge = lc.RULE_THRESHOLD_LSB / lc.delta_thF_lsb(realised, 1.0, interface, update_hz)
        if observed:
            lo = max(lo, edge)
        else:
            hi = min(hi, edge)
    return lo, hi


def calibration_zh_interval(p: ParameterSet, interface: RigInterface) -> tuple[float, float]:
    """The zH (seal leakage, all else as in ``p``) whose stiffness the table implies.

    More leakage (higher zH) makes the servo softer: the stiffness interval ``[lo, hi)`` of
    :func:`calibration_stiffness_interval` is the zH interval ``(zH(hi), zH(lo)]``
    (:func:`hydroservo.analysis.limitcycle.zh_for_stiffness`; NaN where no zH gives it).
    """
    lo_k, hi_k = calibration_stiffness_interval(interface, p.update_hz)
    servo = _servo_params(p)
    return lc.zh_for_stiffness(servo, hi_k), lc.zh_for_stiffness(servo, lo_k)


def _track(iterable, description: str, total: int):
    """A rich progress bar on stderr when it is a terminal, else the plain iterable."""
    import sys

    if not sys.stderr.isatty():
        return iterable
    from rich.progress import track

    return track(iterable, description=description, total=total, transient=True)


def run_limit_cycle_map(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Collisions over a grid of rate and FG, with calibration runs A-E."""
    iface = interface_from(settings)
    hz = p.update_hz
    unit = rate_per_comrat(iface, hz)
    lo, hi = settings["rate_min"], settings["rate_max"]
    if not 0 < lo <= hi:
        raise SettingError(f"rate_min = {lo}, rate_max = {hi}: need 0 < rate_min <= rate_max")
    if round(lo / unit) < 1:
        raise SettingError(f"rate_min = {lo:g} rad/s is below half a COMRAT count "
                           f"({0.5 * unit:.4g} rad/s at {unit:.4g} rad/s per count): it would "
                           "command no rate at all; raise rate_min")
    comrat_for_rate(hi, iface, hz, setting="rate_max")  # refused above LIMITR
    words = sorted({int(round(w)) for w in np.linspace(lo / unit, hi / unit, settings["n_rates"])})
    shifts = list(range(settings["fg_shift_max"], settings["fg_shift_max"] - settings["n_fg"],
                        -1))
    if shifts[-1] < 0:
        raise SettingError(f"n_fg = {settings['n_fg']} with fg_shift_max = "
                           f"{settings['fg_shift_max']} needs negative shifts")
    fgs = [physical_fg(iface, hz, s) for s in shifts]
    n_pl, dur, bar = settings["n_placements"], settings["duration_s"], settings["barrier_rad"]
    grid = [(i, j) for i in range(len(words)) for j in range(len(fgs))]
    pairs = [(words[i] * unit, fgs[j]) for i, j in grid]
    calib_pairs = [(rate, FG) for _, rate, FG, _ in CALIBRATION_RUNS]
    classified = classify_cases(p, iface, pairs + calib_pairs, bar, n_pl, dur)
    frac = np.zeros((len(words), len(fgs)))
    amp = np.zeros_like(frac)
    period = np.full_like(frac, math.nan)
    rule = np.zeros_like(frac, dtype=bool)
    map_frac = np.zeros_like(frac)
    for (i, j), c in zip(grid, classified[:len(grid)], strict=True):
        frac[i, j], amp[i, j], period[i, j] = c["fraction"], c["amplitude_lb"], c["period_s"]
        rule[i, j], map_frac[i, j] = c["rule"], c["map_fraction"]
    calib = []
    for (run, rate, FG, observed), c in zip(CALIBRATION_RUNS, classified[len(grid):],
                                            strict=True):
        calib.append({"run": run, "rate": rate, "FG": FG, "observed": observed,
                      "simulated": c["limit_cycle"], "fraction": c["fraction"],
                      "rule": c["rule"], "delta_thF_lsb": c["delta_thF_lsb"],
                      "map_fraction": c["map_fraction"], "amplitude_lb": c["amplitude_lb"],
                      "period_s": c["period_s"]})
    k = static_contact_stiffness(_servo_params(p))
    fg_rule = lc.RULE_THRESHOLD_LSB / lc.delta_thF_lsb(1.0, k, iface, hz)
    boundary = {}
    for i, w in enumerate(words):
        cyc = [fgs[j] for j in range(len(fgs)) if frac[i, j] > 0]
        boundary[f"{w * unit:.4g}"] = float(min(cyc)) if cyc else math.nan
    lo_k, hi_k = calibration_stiffness_interval(iface, hz)
    z_lo, z_hi = calibration_zh_interval(p, iface)
    m = {
        "rates_rad_s": [w * unit for w in words], "comrat_words": words,
        "fg_values": fgs, "fg_shifts": shifts,
        "limit_cycle_fraction": frac.tolist(), "limit_cycle_amplitude_lb": amp.tolist(),
        "n_cells": len(grid), "n_limit_cycle_cells": int((frac > 0).sum()),
        "n_rule_limit_cycle_cells": int(rule.sum()),
        "agreement_with_calibration": int(sum(c["simulated"] == c["observed"] for c in calib)),
        "rule_agreement_with_calibration": int(sum(c["rule"] == c["observed"] for c in calib)),
        "calibration": calib,
        "rule_boundary_fg": fg_rule,
        "boundary_fg_per_rate": boundary,
        "static_stiffness_lb_rad": k,
        # Which stiffness the table implies under the rule, which leakage (zH, all else as in
        # this set) gives it, and where the contact loop of this set loses stability as zH
        # falls.
        "calibration_stiffness_range_lb_rad": [lo_k, hi_k],
        "calibration_zH_range": [z_lo, z_hi],
        "zH_contact_stability_limit": _zh_stability_limit(p),
    }
    notes = [
        f"Each cell: {n_pl} barrier placements within one D/A step from {bar:g} rad; a cell "
        "limit-cycles when any placement does (the thesis: it depends on where within an "
        "increment the arm meets the barrier).",
        f"Rule boundary: dthF = {lc.RULE_THRESHOLD_LSB:g} LSB at FG = {fg_rule:.4g} "
        f"rad/(s lbf) for every rate (K_static = {k:.4g} lbf/rad).",
        "Calibration runs (observed / simulated / rule): " + "; ".join(
            f"{c['run']} {'LC' if c['observed'] else 'none'} / "
            f"{'LC' if c['simulated'] else 'none'} ({100 * c['fraction']:.0f}%) / "
            f"{'LC' if c['rule'] else 'none'} (dthF {c['delta_thF_lsb']:.3g})" for c in calib),
        f"The table puts K_static in [{lo_k:.4g}, {hi_k:.4g}) lbf/rad for the rule with SHFTP "
        f"{iface.shftp} at {hz:g} updates/s; this set has {k:.4g}. With everything else as in "
        f"this set that is zH in ({z_lo:.3g}, {z_hi:.3g}]; the contact loop is stable above "
        f"zH {m['zH_contact_stability_limit']:.3g} (this set: {p.zH:.4g}).",
    ]
    return ExperimentResult("limit-cycle-map", metrics=m, notes=notes,
                            data={"frac": frac, "amp": amp, "words": words, "unit": unit,
                                  "fgs": fgs, "calib": calib, "fg_rule": fg_rule})


#: Bottom of the zH search for the contact loop's stability limit (:func:`_zh_stability_limit`).
_ZH_SEARCH_LOW = 0.05


def _zh_stability_limit(p: ParameterSet) -> float:
    """Smallest zH (RL varied) at which the 9-state contact loop of ``p`` is stable.

    :func:`hydroservo.design.worn_seal`'s search (the smallest zH with contact damping
    >= a margin), with a margin of zero, from :data:`_ZH_SEARCH_LOW` up. NaN when no zH
    makes it stable.
    """
    from ..design import worn_seal

    try:
        return worn_seal(p.with_overrides({"zH": _ZH_SEARCH_LOW}), min_damping_ratio=0.0).zH
    except UnstableDesignError:
        return math.nan


def plot_limit_cycle_map(result: ExperimentResult):
    """The limit-cycle map with the rule's boundary and runs A-E."""
    from matplotlib.figure import Figure

    d = result.data
    rates = np.array(d["words"]) * d["unit"]
    fgs = np.array(d["fgs"])
    fig = Figure(figsize=(8.0, 5.5), layout="constrained")
    ax = fig.subplots()

    def edges(v, log):
        v = np.log(v) if log else np.asarray(v, float)
        if len(v) == 1:
            e = np.array([v[0] - 0.5, v[0] + 0.5]) if not log else np.array([v[0] - 0.35,
                                                                              v[0] + 0.35])
        else:
            mid = 0.5 * (v[1:] + v[:-1])
            e = np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])
        return np.exp(e) if log else e

    order = np.argsort(fgs)
    mesh = ax.pcolormesh(edges(rates, False), edges(fgs[order], True), d["frac"][:, order].T,
                         vmin=0.0, vmax=1.0, cmap="magma_r", shading="flat")
    fig.colorbar(mesh, ax=ax, label="share of barrier placements that limit-cycle")
    ax.set_yscale("log")
    ax.axhline(d["fg_rule"], color="tab:blue", ls="--",
               label=f"rule: dthF = 2 LSB (FG {d['fg_rule']:.3g})")
    for c in d["calib"]:
        agree = c["simulated"] == c["observed"]
        ax.scatter([c["rate"]], [c["FG"]], marker="X" if c["observed"] else "o", s=140,
                   facecolor="tab:green" if agree else "tab:red", edgecolor="white", zorder=3)
        ax.annotate(c["run"], (c["rate"], c["FG"]), textcoords="offset points", xytext=(8, 6),
                    color="tab:blue", fontsize=11, weight="bold")
    ax.scatter([], [], marker="X", c="gray", label="run: limit cycle observed")
    ax.scatter([], [], marker="o", c="gray", label="run: none observed")
    ax.scatter([], [], marker="s", c="tab:green", label="simulation agrees")
    ax.scatter([], [], marker="s", c="tab:red", label="simulation disagrees")
    ax.set_xlabel("commanded rate [rad/s]")
    ax.set_ylabel("FG [rad/(s lbf)]")
    ax.set_title("Limit cycles against a barrier, FEEL in the loop")
    ax.legend(loc="lower center", fontsize="small", framealpha=0.8)
    return [fig]


register(
    name="limit-cycle-map",
    description="Grid of collisions over commanded rate and FG (FEEL in the loop): where the "
                "arm limit-cycles, with the calibration runs A-E and the rule's boundary",
    settings=(
        Setting("rate_min", 0.0135, "rad/s", "smallest commanded rate (at least half a "
                "COMRAT count)", low=1e-6, high=RATE_SETTING_MAX),
        Setting("rate_max", 0.0324, "rad/s", "largest commanded rate (at most LIMITR counts)",
                low=1e-6, high=RATE_SETTING_MAX),
        Setting("n_rates", 6, "", "rates in the grid (distinct COMRAT words)", kind="int",
                low=1, high=64),
        Setting("fg_shift_max", 5, "", "force shift of the smallest FG", kind="int", low=0,
                high=17),
        Setting("n_fg", 4, "", "FG values (force shifts downwards from fg_shift_max)",
                kind="int", low=1, high=18),
        Setting("n_placements", 4, "", "barrier placements within one D/A step per cell",
                kind="int", low=1, high=64),
        Setting("barrier_rad", 0.005, "rad", "first barrier placement", low=1e-6, high=0.08),
        Setting("duration_s", 3.0, "s", "simulated time per run", low=0.1, high=60.0),
        *interface_settings(),
    ),
    plot=plot_limit_cycle_map, default_params="worn", group=GROUP,
)(run_limit_cycle_map)


# ------------------------------------------------------------------ update-rate stability

def contact_equilibrium(model, barrier_rad: float) -> np.ndarray:
    """The augmented state at rest in contact with ``thc = 0`` and the barrier behind.

    Parameters
    ----------
    model : hydroservo.engine.HybridModel
        The ``servo`` model.
    barrier_rad : float
        Barrier angle (< 0: the arm presses it with ``thc = 0``).

    Returns
    -------
    numpy.ndarray
    """
    from ..engine import CONTACT, Mode

    M = model.M[model.mode_index(Mode(CONTACT))]
    n = len(model.states)
    z = model.initial_z(inputs={"thB": barrier_rad})
    x = np.linalg.solve(M[:n, :n], -M[:n, n:] @ z[n:])
    z[:n] = x
    return z


def digital_stable(p: ParameterSet, interface: RigInterface, FG: float, force_lb: float,
                   duration_s: float, growth_steps: float = 4.0) -> tuple[bool, float]:
    """Is the sampled loop stable at FG? Start at rest in contact and watch the force.

    The arm starts at the static equilibrium holding ``force_lb`` with the D/A at zero and
    COMRAT equal to the RFORCE FEEL derives from that force (:func:`feel_response`), so FEEL
    is balanced, and the barrier is moved in by :data:`KICK_FRACTION` of the sensor
    deflection (a step of that share of the force at t = 0) to excite the loop.
    Unstable: the run diverges, loses contact, or the force oscillation in the last quarter
    exceeds both ``growth_steps`` D/A steps' worth of force and a quarter of the held force
    (below the linear limit the quantisation limit cycles stay within a few D/A steps).

    FG is realised exactly: the nearest force shift, with the A/D scale trimmed to make up
    the rest (by at most a factor sqrt(2) inside the shifts' range; above shift 0's FG the
    A/D scale is made finer).

    Returns
    -------
    (bool, float)
        Stable, and the force peak-to-peak in the last quarter (lbf).

    Raises
    ------
    SettingError
        When the kicked force, ``(1 + KICK_FRACTION) force_lb``, exceeds the trimmed A/D's
        full scale or the force the load-pressure limit allows, ``D pressure_limit / R``.
    """
    hz = p.update_hz
    s = shift_for_fg(FG, interface, hz)
    lb = interface.lb_per_count * s.realised / FG
    iface = interface.replace(force_shift=s.setting, lb_per_count=lb)
    kicked = (1.0 + KICK_FRACTION) * force_lb
    if kicked > iface.adc_full_scale_lb:
        raise SettingError(
            f"force_lb = {force_lb:g} lbf: the kicked force {kicked:.4g} lbf exceeds the A/D "
            f"full scale {iface.adc_full_scale_lb:.4g} lbf at FG = {FG:.4g} rad/(s lbf) (the "
            f"A/D scale trimmed to {lb:.4g} lbf/count to realise it); lower force_lb or fg_max")
    if p.pressure_limit_psi is not None and kicked > p.D * p.pressure_limit_psi / p.R:
        raise SettingError(
            f"force_lb = {force_lb:g} lbf: the kicked force {kicked:.4g} lbf exceeds what the "
            f"load-pressure limit holds, D x pressure_limit_psi / R = "
            f"{p.D * p.pressure_limit_psi / p.R:.4g} lbf; lower force_lb")
    servo = _servo_params(p)
    k = static_contact_stiffness(servo)
    model = model_for(servo)
    z0 = contact_equilibrium(model, -force_lb / k)
    # The kick: the barrier sits KICK_FRACTION of the held force's sensor deflection closer,
    # so every mode of the contact loop is excited.
    z0[model.index("thB")] -= KICK_FRACTION * force_lb / p.KC
    comrat = feel_response(iface, 0, force_lb)["RFORCE"]
    try:
        sim = simulate(model, duration_s, 1.0 / hz, z0, controller=iface.controller(
            feel_memory(comrat, duration_s, hz)))
    except SimulationDivergedError:
        return False, math.inf
    F = sim.output("F")
    w = sim.t >= 0.75 * sim.t[-1]
    pp = float(np.ptp(F[w]))
    lost = not bool(sim.in_contact()[sim.t >= 0.1 * sim.t[-1]].all())
    return (not lost) and pp < max(growth_steps * k * iface.rad_per_count,
                                   0.25 * force_lb), pp


def sampled_max_stable_fg(p: ParameterSet, delay: bool = False, fg_hi: float = 10.0) -> float:
    """Largest FG of the sampled-data loop without quantisation (exact discretisation).

    The servo in contact (7 states) with the command held between updates (zero-order hold),
    the force sampled at the update and integrated as FEEL does:
    ``u[k] = u[k-1] - T FG F[k]`` applied over ``[kT, (k+1)T]`` (``delay``: applied one
    update later). Stability: every eigenvalue of the closed-loop transition inside the unit
    circle; the boundary is found by bisection.

    Returns
    -------
    float
        The FG where the spectral radius reaches 1 (``inf`` if stable up to ``fg_hi``).
    """
    import scipy.linalg

    from ..loops import servo_loop

    sys = servo_loop(p, contact=True)
    A = np.asarray(sys.A, float)
    b = np.asarray(sys.B, float)[:, sys.input_labels.index("thc")]
    c = np.asarray(sys.C, float)[sys.output_labels.index("F")]
    n = A.shape[0]
    T = 1.0 / p.update_hz
    big = np.zeros((n + 1, n + 1))
    big[:n, :n], big[:n, n] = A, b
    E = scipy.linalg.expm(big * T)
    Ad, Bd = E[:n, :n], E[:n, n]

    def radius(fg):
        # State [x_k; u]: without delay u = u_{k-1} and the update u_k = u_{k-1} - T FG F[k]
        # is applied at once; with delay the value applied over [kT, (k+1)T] is u_{k-1}.
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = Ad - (T * fg * np.outer(Bd, c) if not delay else 0.0)
        M[:n, n] = Bd
        M[n, :n] = -T * fg * c
        M[n, n] = 1.0
        return float(np.max(np.abs(np.linalg.eigvals(M))))

    lo, hi = 1e-6, fg_hi
    if radius(hi) < 1.0:
        return math.inf
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        if radius(mid) < 1.0:
            lo = mid
        else:
            hi = mid
    return float(lo)


def max_stable_fg_digital(p: ParameterSet, interface: RigInterface, force_lb: float,
                          duration_s: float, fg_lo: float = 1e-3, fg_hi: float = 0.5,
                          iterations: int = 8) -> float:
    """Largest stable FG of the sampled loop, by a scan then bisection in log FG.

    Returns
    -------
    float
        NaN if already unstable at ``fg_lo``; ``fg_hi`` if stable there.
    """
    grid = np.geomspace(fg_lo, fg_hi, 12)
    ok = [digital_stable(p, interface, g, force_lb, duration_s)[0] for g in grid]
    if not ok[0]:
        return math.nan
    if all(ok):
        return float(fg_hi)
    first_bad = ok.index(False)
    lo, hi = grid[first_bad - 1], grid[first_bad]
    for _ in range(iterations):
        mid = math.sqrt(lo * hi)
        if digital_stable(p, interface, mid, force_lb, duration_s)[0]:
            lo = mid
        else:
            hi = mid
    return float(lo)


def shftp_for_update_rate(interface: RigInterface, update_hz: float,
                          rate_per_count: float = CALIBRATION_RATE_PER_COUNT) -> int:
    """The SHFTP that keeps the rate per COMRAT count nearest (in ratio) to its 2000 Hz value.

    The programmer retunes SHFTP with the update rate (the rate per count is
    ``update_hz * rad_per_upcom / 2**SHFTP``), so the FG per force shift stays about the same
    and the converters keep their ranges.
    """
    def err(s):
        return abs(math.log(rate_per_comrat(interface.replace(shftp=s), update_hz)
                            / rate_per_count))

    return min(range(0, 18), key=err)


def _rates(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.replace(";", ",").split(",") if v.strip()]
    except ValueError:
        raise SettingError(f"update_rates = {text!r}: give comma-separated numbers in Hz"
                           ) from None
    if not values or any(v <= 0 for v in values):
        raise SettingError(f"update_rates = {text!r}: need positive update rates")
    return values


def run_update_rate_stability(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Largest stable FG against update rate: lag model, sampled, FEEL."""
    iface = interface_from(settings)
    rates = _rates(settings["update_rates"])
    cont, dig, shftps, samp = [], [], [], []
    for hz in _track(rates, "update rates", len(rates)):
        q = p.replace(update_hz=hz)
        try:
            cont.append(float(rl.max_stable_gain(fg_loop_open(q), gain_range=(1e-6, 10.0))))
        except ValueError:
            cont.append(math.nan)
        it = iface.replace(shftp=shftp_for_update_rate(iface, hz)) if settings[
            "retune_shftp"] else iface
        shftps.append(it.shftp)
        samp.append(sampled_max_stable_fg(q, delay=it.delay))
        dig.append(max_stable_fg_digital(q, it, settings["force_lb"], settings["duration_s"],
                                         fg_hi=settings["fg_max"]))
    m = {"update_rates_hz": rates, "fg_limit_continuous": cont, "fg_limit_digital": dig,
         "fg_limit_sampled_linear": samp, "shftp": shftps,
         "ratio_digital_to_continuous": [d / c if c and np.isfinite(c) else math.nan
                                         for d, c in zip(dig, cont, strict=True)]}
    notes = [
        f"Continuous: the 9-state FG loop with the update lag wUP = "
        f"{p.update_lag_factor:g} x update_hz ("
        + ", ".join(f"{p.replace(update_hz=hz).wUP:g}" for hz in rates)
        + " rad/s; the thesis's model), largest FG before a pole crosses the imaginary axis.",
        "Sampled linear: the exact zero-order-hold discretisation of the contact loop with "
        "FEEL's integrator, no quantisation" + (", one-update delay" if iface.delay else "")
        + ": spectral radius 1.",
        f"Digital: FEEL at each update rate, started at rest in contact holding "
        f"{settings['force_lb']:g} lbf and kicked by {100 * KICK_FRACTION:g} %; unstable "
        "when it diverges, loses contact or the force "
        "oscillation grows past four D/A steps' worth; FG set by the nearest shift with the A/D "
        "scale trimmed to realise it exactly (bisection in log FG).",
        f"D/A scale held at {iface.rad_per_count:g} rad/count; SHFTP "
        + (f"retuned per update rate ({', '.join(map(str, shftps))}) to keep the rate per "
           f"COMRAT count near {CALIBRATION_RATE_PER_COUNT:g} rad/s" if settings["retune_shftp"]
           else
           f"held at {iface.shftp}: the rate per COMRAT count scales with the update rate")
        + f". A digital limit equal to fg_max = {settings['fg_max']:g} means stable up to "
        "the top of the scan; NaN, unstable at its bottom.",
    ]
    return ExperimentResult("update-rate-stability", metrics=m, notes=notes)


def plot_update_rate_stability(result: ExperimentResult):
    """The stability limits against update rate."""
    from matplotlib.figure import Figure

    m = result.metrics
    fig = Figure(figsize=(7.5, 4.5), layout="constrained")
    ax = fig.subplots()
    ax.loglog(m["update_rates_hz"], m["fg_limit_continuous"], "o-",
              label="continuous model (update lag)")
    ax.loglog(m["update_rates_hz"], m["fg_limit_sampled_linear"], "^-.",
              label="sampled-data linear (ZOH, no quantisation)")
    ax.loglog(m["update_rates_hz"], m["fg_limit_digital"], "s--",
              label="digital simulation (FEEL, ZOH)")
    ax.set_xlabel("update rate [updates/s]")
    ax.set_ylabel("largest stable FG [rad/(s lbf)]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title("Stability against computer update rate")
    return [fig]


register(
    name="update-rate-stability",
    description="Largest stable FG against computer update rate: continuous lag model and "
                "digital simulation",
    settings=(
        Setting("update_rates", "100,200,500,1000,2000,5000", "", "update rates, Hz, "
                "comma-separated", kind="str"),
        Setting("force_lb", 20.0, "lbf", "contact force held at the start", low=0.1,
                high=100.0),
        Setting("fg_max", 0.2, "rad/(s*lbf)", "top of the digital FG scan", low=1e-3,
                high=10.0),
        Setting("retune_shftp", True, "", "retune SHFTP with the update rate", kind="bool"),
        Setting("duration_s", 1.0, "s", "simulated time per run", low=0.05, high=20.0),
        *interface_settings(),
    ),
    plot=plot_update_rate_stability, default_params="worn", group=GROUP,
)(run_update_rate_stability)
