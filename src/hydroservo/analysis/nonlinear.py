"""The nonlinear plant's effects: describing functions by simulated sines, and the thesis's
runs with each physical effect switched on alone and together.

The reasoning (why a Fourier projection, which effects, which values) is in
``docs/nonlinear-effects.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..computer.scaling import CALIBRATION_RUNS
from ..errors import PhysicalRangeError, SimulationDivergedError, UnstableDesignError
from ..model.loops import servo_loop
from ..model.physics import RATED_TORQUE, air_ratio, physics_coefficients
from ..params import ATMOSPHERE_PSI, ParameterSet
from ..progress import track
from ..sim import scenarios
from ..sim.simulate import simulate
from .classification import classify_cases
from .measured import measured_position_response
from .response import (
    contact_metrics,
    frequency_response,
    position_response,
    step_metrics,
)

__all__ = ["BACKLASH_RAD", "CHAMBER_METRICS", "CHAMBERS", "EFFECTS", "FRICTION_SCAN",
           "FRICTION_SHARES", "RELIEF_SHARE", "STEP_CASES", "Effect", "amplitude_response",
           "chamber_metrics", "collision_ringing", "effect_params", "friction_overrides",
           "pressure_verdict", "rig_limit_cycles", "step_chambers", "step_effect",
           "wear_clearance_ratio", "worn_contact"]

#: Vane-seal friction at a plausible value, as shares of the rated torque (1680 lbf in at
#: 1000 psi): Coulomb 2 %, breakaway 3 %. Assumed (the thesis gives no number): elastomer
#: vane seals of small rotary actuators are usually quoted at 1-5 % of rated torque.
FRICTION_SHARES = (0.02, 0.03)
#: Coulomb shares of the worn-seal friction scan (breakaway 1.5 times Coulomb, as above).
FRICTION_SCAN = (0.005, 0.01, 0.02, 0.05)
#: Cross-port relief cracking at the actuator's rated operating pressure, as a share of the
#: supply: 1000 psi of 1200 (the ROTAC's rating, thesis Section 3).
RELIEF_SHARE = 1000.0 / 1200.0
#: Backlash from seal flexion at a plausible value, rad (total dead band between vane and
#: bar). Assumed (the thesis names the backlash, gives no number): 1 mrad, about one and a
#: half counts of the rig's position A/D (0.69 mrad), a play the rig's own records would
#: just resolve; a seal lip flexing 0.001 in at the vane's inch-scale radius gives as much.
BACKLASH_RAD = 1e-3
#: Volume factor of the "volumes held constant" plant: V0 this many times beta_null C (the
#: liquid then a hundred times stiffer, the free air a hundredth per liquid volume: the oil
#: spring at null is unchanged; D th / V0 shrinks by the factor).
CONSTANT_VOLUME_FACTOR = 100.0


def wear_clearance_ratio(nominal: ParameterSet, worn: ParameterSet) -> float:
    """The seal clearance ratio that the thesis's wear (nominal -> worn zH) stands for.

    Laminar leakage grows with the cube of the clearance and zH with the leakage
    (``2 zH wH = 2/(RL C)``), so the ratio is ``(zH_worn / zH_nominal)**(1/3)``.
    """
    return float((worn.zH / nominal.zH) ** (1.0 / 3.0))


@dataclass(frozen=True)
class Effect:
    """One physical effect of the nonlinear plant, switched on over the plain orifice plant.

    Attributes
    ----------
    name : str
    doc : str
        What it is and the value used, in words.
    overrides : callable
        ``overrides(p, clearance_ratio) -> dict`` of physics parameters for the effect.
    """

    name: str
    doc: str
    overrides: Callable[[ParameterSet, float], dict]


def _constant_volumes(p: ParameterSet) -> dict:
    """V0 a hundred times the chambers' (``beta_null C``), the oil spring at null kept:
    the free air a hundredth per liquid volume too, so that the mixture's compliance
    scales with the volume and the chambers hold the same free air as before."""
    ratio = air_ratio(p.air_fraction) / CONSTANT_VOLUME_FACTOR
    return {"V0": CONSTANT_VOLUME_FACTOR * physics_coefficients(p).beta_null * p.C,
            "air_fraction": ratio / (1.0 + ratio)}


def friction_overrides(coulomb_share: float = FRICTION_SHARES[0],
                       breakaway_share: float = FRICTION_SHARES[1]) -> dict:
    """Seal friction ``Tc``, ``Ts`` at shares of the rated torque."""
    return {"Tc": coulomb_share * RATED_TORQUE, "Ts": breakaway_share * RATED_TORQUE}


def _friction(p: ParameterSet) -> dict:
    return friction_overrides()


def _relief(p: ParameterSet) -> dict:
    return {"relief_crack_psi": RELIEF_SHARE * (p.Ps - p.Pr)}


#: The effects, in table order. ``linear`` is the thesis's plant (with the set's ideal
#: clamp); ``orifices`` the nonlinear plant with nothing but orifices between the supply
#: and return and chambers of constant volume; each other row adds one effect to it;
#: ``all`` adds every one.
EFFECTS: tuple[Effect, ...] = (
    Effect("linear", "the thesis's linear plant (the set's ideal pressure clamp)",
           lambda p, c: {}),
    Effect("orifices", "square-root orifices between Ps and Pr; chamber volumes held constant",
           lambda p, c: _constant_volumes(p)),
    Effect("chambers", "+ chamber volumes V0 +- D th (V0 = beta_eff C at null)",
           lambda p, c: {}),
    Effect("wear", "+ seal wear: the thesis's wear step again as a clearance ratio "
           "(leakage x ratio**3)", lambda p, c: {**_constant_volumes(p), "clearance_ratio": c}),
    Effect("friction", f"+ seal friction: Coulomb {FRICTION_SHARES[0]:.0%}, breakaway "
           f"{FRICTION_SHARES[1]:.0%} of rated torque",
           lambda p, c: {**_constant_volumes(p), **_friction(p)}),
    Effect("relief", f"+ cross-port relief cracking at {RELIEF_SHARE:.0%} of the supply",
           lambda p, c: {**_constant_volumes(p), **_relief(p)}),
    Effect("backlash", f"+ backlash from seal flexion: a {BACKLASH_RAD * 1e3:g} mrad dead "
           "band between vane and bar",
           lambda p, c: {**_constant_volumes(p), "backlash_rad": BACKLASH_RAD}),
    Effect("all", "every effect above together",
           lambda p, c: {"clearance_ratio": c, **_friction(p), **_relief(p)}),
)


def effect_params(p: ParameterSet, effect: Effect, clearance_ratio: float
                  ) -> tuple[ParameterSet, str]:
    """The set and plant (``"linear"`` or ``"nonlinear"``) of one effect on ``p``."""
    if effect.name == "linear":
        return p, "linear"
    return p.replace(**effect.overrides(p, clearance_ratio)), "nonlinear"


# ------------------------------------------------------------------ describing functions

def amplitude_response(p: ParameterSet, amplitudes_rad: Sequence[float],
                       f_hz: Sequence[float], plant: str = "nonlinear",
                       progress: bool = True) -> dict:
    """Bandwidth, -90 deg frequency and roll-off of th/thc against command amplitude.

    Each amplitude is a sine response measured through the engine at every frequency
    (:func:`hydroservo.analysis.measured.measured_position_response`); its metrics are
    :func:`~hydroservo.analysis.response.frequency_metrics` (NaN where not reached in the
    range). The linear model's transfer function at the same frequencies is the
    small-amplitude reference, and its load pressure per radian of command,
    ``max |dP/thc|`` over the frequencies, times an amplitude is what the linear model
    would ask of the supply at that amplitude.

    Returns
    -------
    dict
        ``gain`` (complex, amplitudes x frequencies), ``metrics`` (one dict per amplitude),
        ``failure`` (per amplitude None, or how its run left the physical range: its gains
        and metrics are then NaN, never numbers), ``linear_gain``, ``linear_metrics`` and
        ``linear_demand_psi`` (per amplitude).
    """
    amps = [float(a) for a in amplitudes_rad]
    f = np.asarray(f_hz, dtype=float)
    gain = np.full((len(amps), len(f)), np.nan, dtype=complex)
    failure: list[str | None] = [None] * len(amps)
    nan = dict.fromkeys(("bandwidth_hz", "phase90_hz", "rolloff_db_per_decade", "dc_gain_db",
                         "peak_db", "resonant_hz"), math.nan)
    metrics = []
    items = track(amps, "amplitudes", len(amps), "amplitude") if progress else amps
    for i, a in enumerate(items):
        try:
            mag, phase, m = measured_position_response(p, f, a, plant)
        except (PhysicalRangeError, SimulationDivergedError) as exc:
            failure[i] = str(exc)
            metrics.append(nan)
            continue
        gain[i] = mag * np.exp(1j * phase)
        metrics.append(m)
    loop = servo_loop(p, contact=False)
    lin_mag, lin_phase, linear = position_response(loop, f)
    _, dp_mag, _ = frequency_response(loop["dP", "thc"], f)
    return {"gain": gain, "metrics": metrics, "failure": failure,
            "linear_gain": lin_mag * np.exp(1j * lin_phase), "linear_metrics": linear,
            "linear_demand_psi": [a * float(np.max(dp_mag)) for a in amps]}


# ------------------------------------------------------------------ the chambers' range

#: The chambers, by the outputs that give their pressures.
CHAMBERS = ("P1", "P2")
#: What :func:`chamber_metrics` gives per chamber (each key after the chamber's name).
CHAMBER_METRICS = ("cavitating_s", "min_abs_psia", "max_psi", "over_supply_psi",
                   "over_rating_psi", "above_supply_s", "above_rating_s")


def chamber_metrics(sim) -> dict:
    """How far a nonlinear run's chambers went out of the range, per chamber.

    From the records (the chambers' floored pressures, gauge), counted on the record
    interval: ``P1_cavitating_s`` the time at the vapour floor (absolute pressure below
    ``vapour_pressure_psia + vapour_band_psi``), ``P1_min_abs_psia`` the lowest absolute
    pressure, ``P1_max_psi`` the highest, ``P1_over_supply_psi`` and ``P1_over_rating_psi``
    how far it rose above the supply ``Ps`` and the actuator's rating
    (``actuator_rating_psi``; negative: it stayed below), ``P1_above_supply_s`` and
    ``P1_above_rating_s`` for how long; the same for ``P2``.

    Parameters
    ----------
    sim : Simulation
        A run of the nonlinear plant, every step recorded (``record_every`` 1 or more).

    Returns
    -------
    dict of str to float

    Raises
    ------
    ValueError
        For a run of the linear plant (its load pressure is one state, no chambers).
    """
    physics = sim.model.physics
    if physics is None:
        raise ValueError("chamber_metrics: the linear plant has no chambers (plant=nonlinear)")
    p = physics.params
    step = float(sim.t[1] - sim.t[0]) if len(sim.t) > 1 else 0.0
    floor = p.vapour_pressure_psia + p.vapour_band_psi
    out = {}
    for name in CHAMBERS:
        P = sim.output(name)
        high = float(np.max(P))
        out.update({
            f"{name}_cavitating_s": step * np.count_nonzero(P + ATMOSPHERE_PSI < floor),
            f"{name}_min_abs_psia": float(np.min(P)) + ATMOSPHERE_PSI,
            f"{name}_max_psi": high,
            f"{name}_over_supply_psi": high - p.Ps,
            f"{name}_over_rating_psi": high - p.actuator_rating_psi,
            f"{name}_above_supply_s": step * np.count_nonzero(P > p.Ps),
            f"{name}_above_rating_s": step * np.count_nonzero(P > p.actuator_rating_psi)})
    return {k: float(v) for k, v in out.items()}


def pressure_verdict(m: dict, p: ParameterSet) -> str:
    """The chambers' excursions of :func:`chamber_metrics` in words: which chamber
    cavitates and for how long, which rises above the supply and how far; or that both
    stayed within the supply and above the vapour floor."""
    parts = []
    for name in CHAMBERS:
        if m[f"{name}_cavitating_s"] > 0:
            parts.append(f"{name} cavitates {m[f'{name}_cavitating_s']:.3g} s")
    for name in CHAMBERS:
        if m[f"{name}_over_supply_psi"] > 0:
            parts.append(f"{name} peaks at {m[f'{name}_max_psi'] / p.Ps:.2f} x the supply")
    return "; ".join(parts) if parts else "within the supply"


# ------------------------------------------------------------------ the thesis's runs

def _outcome(run: Callable[[], dict]) -> dict:
    """A run's metrics, or its failure as a verdict (never as numbers)."""
    try:
        return run()
    except PhysicalRangeError as exc:
        what = str(exc).split(";")[0].replace("the nonlinear plant stopped ", "")
        return {"verdict": f"leaves the range {what}", "failure": str(exc)}
    except SimulationDivergedError as exc:
        return {"verdict": "diverges", "failure": str(exc)}
    except UnstableDesignError as exc:
        return {"verdict": "unstable in contact (linear mode)", "failure": str(exc)}


def _method(plant: str) -> str:
    """The engine's method: RK4 sub-steps for the nonlinear plant, exact transitions else."""
    return "rk4" if plant == "nonlinear" else "exact"


def _approach(p: ParameterSet, plant: str, rate: float, barrier_rad: float, t_end: float,
              dt: float):
    return simulate(scenarios.approach(p, rate, barrier_rad, t_end, dt, plant=plant),
                    method=_method(plant))


def _ripple(t: np.ndarray, y: np.ndarray, t0: float, t1: float) -> float:
    """Peak to peak of ``y`` over ``[t0, t1]`` about its straight-line fit: the ringing,
    not the slow creep of the force toward its stall value."""
    sel = (t >= t0) & (t <= t1)
    if np.count_nonzero(sel) < 3:
        return math.nan
    slope, offset = np.polyfit(t[sel], y[sel], 1)
    return float(np.ptp(y[sel] - (slope * t[sel] + offset)))


def collision_ringing(p: ParameterSet, plant: str, rate: float = 0.25,
                      barrier_rad: float = 0.05, t_end: float = 0.8, dt: float = 1e-4,
                      window_s: float = 0.1) -> dict:
    """The passive collision (FG = FG1 = 0) held at the pressure limit: does it ring on?

    Returns
    -------
    dict
        ``peak_force_lb``, ``end_min_lb``, ``end_max_lb``, ``end_pp_lb`` (peak to peak over
        the last ``window_s`` about a straight-line fit, so that the force's slow creep is
        not counted as ringing), ``early_pp_lb`` (over the ``window_s`` before), ``decay``
        (their ratio), ``verdict``: ``rings on`` (decay > 0.9), ``decays`` or ``damped``
        (end_pp below 1 % of the end mean), and ``trace``.
    """
    def run():
        sim = _approach(p.replace(FG=0.0, FG1=0.0), plant, rate, barrier_rad, t_end, dt)
        F = sim.output("F")
        m = contact_metrics(sim)
        if not np.isfinite(m["contact_time_s"]):
            raise ValueError("collision_ringing: no contact within the run")
        t = sim.t
        end = t >= t[-1] - window_s
        mean_end = float(np.mean(F[end]))
        early = _ripple(t, F, t[-1] - 2 * window_s, t[-1] - window_s)
        late = _ripple(t, F, t[-1] - window_s, t[-1])
        decay = late / early if early > 0 else 0.0
        verdict = ("damped" if late <= 0.01 * abs(mean_end)
                   else "rings on" if decay > 0.9 else "decays")
        return {"peak_force_lb": float(np.max(F)), "end_min_lb": float(np.min(F[end])),
                "end_max_lb": float(np.max(F[end])), "end_mean_lb": mean_end,
                "early_pp_lb": early, "end_pp_lb": late, "decay": decay,
                "peak_pressure_psi": float(np.max(np.abs(sim.state("dP")))),
                "verdict": verdict, "trace": {"t_s": t, "force_lb": F}}
    return _outcome(run)


def worn_contact(p: ParameterSet, plant: str, rate: float = 0.0324,
                 barrier_rad: float = 0.005, t_end: float = 1.0, dt: float = 5e-4,
                 window_s: float = 0.2) -> dict:
    """The worn-seal collision at the set's own gains: stable in contact, or not?

    The linear plant is judged by its contact mode's poles (the engine refuses an unstable
    one); the nonlinear plant by the run: ``stable`` when the force's ripple (peak to peak
    about its straight-line fit: the force may still creep toward its steady value) over
    the last ``window_s`` is under 2 % of its mean, ``limit cycle`` otherwise.

    Returns
    -------
    dict
        ``end_mean_lb``, ``end_pp_lb``, ``peak_force_lb``, ``verdict``, ``trace``.
    """
    def run():
        sim = _approach(p, plant, rate, barrier_rad, t_end, dt)
        F = sim.output("F")
        end = sim.t >= sim.t[-1] - window_s
        mean, pp = float(np.mean(F[end])), _ripple(sim.t, F, sim.t[-1] - window_s, sim.t[-1])
        if not np.any(sim.in_contact()):
            raise ValueError("worn_contact: no contact within the run")
        return {"peak_force_lb": float(np.max(F)), "end_mean_lb": mean, "end_pp_lb": pp,
                "verdict": "stable" if pp <= 0.02 * abs(mean) else "limit cycle",
                "trace": {"t_s": sim.t, "force_lb": F}}
    return _outcome(run)


def step_effect(p: ParameterSet, plant: str, amplitude_rad: float = 1.047,
                t_end: float = 0.5, dt: float = 1e-3) -> dict:
    """The gross step (1.047 rad): peak pressure, rise, overshoot, against the supply.

    Returns
    -------
    dict
        ``peak_pressure_psi`` (the load pressure's), ``pressure_over_supply`` (peak over
        ``Ps - Pr``), ``rise_time_s``, ``overshoot_pct``, ``final_value_rad``, ``verdict``;
        on the nonlinear plant also :func:`chamber_metrics` and the run's longest
        ``cavitating_s``, lowest ``min_abs_psia`` and highest ``max_chamber_psi`` of the two
        chambers, its verdict :func:`pressure_verdict`. The linear plant's verdict: ``within
        the supply`` or ``asks N x the supply``.
    """
    def run():
        sim = simulate(scenarios.step(p, amplitude_rad, t_end, dt, plant=plant),
                       method=_method(plant))
        th, dP = sim.state("th"), sim.state("dP")
        sm = step_metrics(sim.t, th, final_value=amplitude_rad)
        peak = float(np.max(np.abs(dP)))
        share = peak / (p.Ps - p.Pr)
        out = {"peak_pressure_psi": peak, "pressure_over_supply": share,
               "rise_time_s": sm["rise_time_s"], "overshoot_pct": sm["overshoot_pct"],
               "final_value_rad": float(th[-1]),
               "verdict": ("within the supply" if share <= 1.0 + 1e-6
                           else f"asks {share:.1f} x the supply"),
               "trace": {"t_s": sim.t, "th_rad": th, "dP_psi": dP}}
        if plant == "nonlinear":
            m = chamber_metrics(sim)
            out.update(m)
            out.update({"cavitating_s": max(m[f"{c}_cavitating_s"] for c in CHAMBERS),
                        "min_abs_psia": min(m[f"{c}_min_abs_psia"] for c in CHAMBERS),
                        "max_chamber_psi": max(m[f"{c}_max_psi"] for c in CHAMBERS),
                        "verdict": pressure_verdict(m, p)})
            out["trace"].update({"P1_psi": sim.output("P1"), "P2_psi": sim.output("P2")})
        return out
    return _outcome(run)


#: The step's cases with and without cavitation (the nonlinear effects' chamber table):
#: the default free air, none (the chamber then holds liquid only), and each with the
#: cross-port relief at the actuator's rating. Name, what it is, the overrides of ``p``.
STEP_CASES = (
    ("free air", "the default free air (air_fraction)", lambda p: {}),
    ("no free air", "no free air (air_fraction 0): liquid only", lambda p: {"air_fraction": 0.0}),
    ("free air, relief", "the default free air, a cross-port relief at the rating",
     lambda p: {"relief_crack_psi": p.actuator_rating_psi}),
    ("no free air, relief", "no free air, a cross-port relief at the rating",
     lambda p: {"air_fraction": 0.0, "relief_crack_psi": p.actuator_rating_psi}),
)


def step_chambers(p: ParameterSet, amplitude_rad: float = 1.047) -> tuple[list[dict], dict]:
    """The gross step on the nonlinear plant in each of :data:`STEP_CASES`: its chambers.

    Returns
    -------
    rows : list of dict
        One per case and chamber: ``case``, ``chamber``, and :data:`CHAMBER_METRICS`
        (NaN, and the run's ``verdict``, for a run that diverges or overruns a stop).
    traces : dict
        Per case, ``t_s``, ``P1_psi``, ``P2_psi``.
    """
    rows, traces = [], {}
    for case, _, overrides in STEP_CASES:
        got = step_effect(p.replace(**overrides(p)), "nonlinear", amplitude_rad)
        for name in CHAMBERS:
            row = {"case": case, "chamber": name}
            row.update({k: float(got.get(f"{name}_{k}", math.nan)) for k in CHAMBER_METRICS})
            if "failure" in got:
                row["verdict"] = got["verdict"]
            rows.append(row)
        if "trace" in got:
            traces[case] = {k: got["trace"][k] for k in ("t_s", "P1_psi", "P2_psi")}
    return rows, traces


def rig_limit_cycles(p: ParameterSet, plant: str, barrier_rad: float = 0.005,
                     n_placements: int = 2, duration_s: float = 1.5) -> dict:
    """The thesis's calibration collisions A-E on the digital rig (FEEL in the loop).

    Each run is classified by :func:`hydroservo.analysis.classification.classify_cases` (a
    limit cycle at any of ``n_placements`` barrier placements within one D/A step).

    Returns
    -------
    dict
        ``limit_cycle_runs`` (the runs that cycle, e.g. ``"C D E"``), ``agreement`` (runs
        that match the rig's observation, of 5), ``max_amplitude_lb``, ``verdict``.
    """
    def run():
        pairs = [(rate, fg) for _, rate, fg, _ in CALIBRATION_RUNS]
        got = classify_cases(p.replace(plant=plant), pairs, barrier_rad, n_placements,
                             duration_s)
        cycling = [name for (name, *_), g in zip(CALIBRATION_RUNS, got, strict=True)
                   if g["limit_cycle"]]
        agree = sum(g["limit_cycle"] == seen for (*_, seen), g in
                    zip(CALIBRATION_RUNS, got, strict=True))
        return {"limit_cycle_runs": " ".join(cycling) or "none", "agreement": agree,
                "max_amplitude_lb": float(max(g["amplitude_lb"] for g in got)),
                "verdict": f"agrees with the rig on {agree} of {len(CALIBRATION_RUNS)}"}
    return _outcome(run)
