"""The thesis beside the model: one row per quantity the thesis reports, with the model's
value, the deviation and a verdict at a stated tolerance.

The rows follow the specification's ``thesis-results.md`` (its quantity names, in its
order) and the rig's measurements of ``experiments.md``. The thesis's values come from
:mod:`hydroservo.thesis` or the parameter sets; the model's from experiment results. The
tolerances: 2 % for a number the thesis computed and printed, 5 % for one read off a plot
or an oscilloscope, the printed precision where it prints fewer digits.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from .computer.scaling import CALIBRATION_RUNS
from .experiments.registry import ExperimentResult
from .thesis import (
    ANALYSIS_BANDWIDTH_HZ,
    ANALYSIS_PHASE90_HZ,
    ANALYSIS_ROLLOFF_DB_PER_DECADE,
    COLLISION_FF_PEAK_LB,
    COLLISION_FF_STEADY_LB,
    LOAD_50LB_RATE_RAD_S,
    RIG_BANDWIDTH_HZ,
    RIG_PHASE90_HZ,
    RIG_ROLLOFF_DB_PER_DECADE,
    RIG_UPDATE_HZ,
    THESIS_BANDWIDTH_ERROR_PCT,
)

__all__ = ["Comparison", "compare", "COMPARED_EXPERIMENTS", "VERDICTS", "SideBySide",
           "side_by_side"]

#: The verdicts a row can carry.
VERDICTS = ("agrees", "differs", "curve only", "withheld", "not modelled", "not run")

#: Printed values (2 %) and values read off a figure or a scope (5 %).
COMPUTED_TOL_PCT = 2.0
READ_TOL_PCT = 5.0


@dataclass(frozen=True)
class Comparison:
    """One row of the summary: a quantity of the thesis beside the model's.

    Parameters
    ----------
    quantity : str
        The quantity, as ``thesis-results.md`` names it (a part after a colon).
    thesis, model : float, int, str or None
        The values: numbers where both are numbers, else words. None: not run.
    unit : str
        The unit of both values ("" for a ratio, a count or words).
    deviation : float or None
        ``(model - thesis) / |thesis|`` in percent (for a pole, ``|model - thesis| /
        |thesis|``); None where the values are not numbers.
    verdict : str
        One of :data:`VERDICTS`.
    tolerance : str
        The tolerance the verdict used, in words.
    reason : str
        One line: why they agree or differ.
    section : str
        The experiment whose report section explains it.
    arithmetic : str
        The thesis's own arithmetic where it explains a difference ("" if none).
    """

    quantity: str
    thesis: float | int | str | None
    model: float | int | str | None
    unit: str
    deviation: float | None
    verdict: str
    tolerance: str
    reason: str
    section: str
    arithmetic: str = ""

    def to_dict(self) -> dict[str, object]:
        """The row as JSON-able data (the keys of ``summary.json``)."""
        return asdict(self)


# --------------------------------------------------------------------------- row builders


def _deviation(model: float, ref: float) -> float:
    return (model - ref) / abs(ref) * 100.0


def _number(quantity, ref, model, unit, tol_pct, section, reason, arithmetic="",
            tol_words=None) -> Comparison:
    dev = _deviation(model, ref)
    ok = abs(dev) <= tol_pct
    return Comparison(quantity, ref, model, unit, dev, "agrees" if ok else "differs",
                      tol_words or f"±{tol_pct:g} %", reason, section, arithmetic)


def _pole_text(z: complex) -> str:
    if abs(z.imag) < 1e-9 * max(1.0, abs(z)):
        return f"{z.real:.4g}"
    return f"{z.real:.4g} ± {abs(z.imag):.4g}j"


def _pole(quantity, ref: complex, poles, tol_pct, section, reason="") -> Comparison:
    """The model's pole nearest the thesis's (upper half-plane), as ``a ± bj``."""
    zs = [complex(re, abs(im)) for re, im in poles]
    near = min(zs, key=lambda z: abs(z - ref))
    dev = abs(near - ref) / abs(ref) * 100.0
    ok = dev <= tol_pct
    return Comparison(quantity, _pole_text(ref), _pole_text(near), "rad/s", dev,
                      "agrees" if ok else "differs", f"±{tol_pct:g} % of |s|",
                      reason or "the model's pole nearest the thesis's", section)


def _fact(quantity, ref: str, model: str, holds: bool, criterion: str, section, reason
          ) -> Comparison:
    return Comparison(quantity, ref, model, "", None, "agrees" if holds else "differs",
                      criterion, reason, section)


def _info(quantity, ref: str, model: str, verdict: str, section, reason, unit="") -> Comparison:
    return Comparison(quantity, ref, model, unit, None, verdict, "—", reason, section)


def _not_run(quantity, ref, unit, section) -> Comparison:
    return Comparison(quantity, ref, None, unit, None, "not run", "—",
                      f"the experiment {section!r} was not run", section)


# --------------------------------------------------------------------------- the rows

Results = Mapping[str, ExperimentResult]


def _rows_gross_design(r: ExperimentResult) -> list[Comparison]:
    m, s = r.metrics, "gross-design"
    open_poles = m["rate_loop_open_poles"]
    zeta, wn = m["dominant_zeta"], m["dominant_wn_rad_s"]
    dominant = max((complex(re, im) for re, im in m["closed_loop_poles"]),
                   key=lambda z: (z.real, z.imag))
    meet = max(re for re, im in m["rate_loop_closed_poles"] if re > -200)
    wd_thesis = 29.62 * math.sqrt(1 - 0.746 ** 2)
    return [
        _pole("rate-loop open-loop poles: hydraulics", complex(-19.6, 34.0), open_poles,
              COMPUTED_TOL_PCT, s),
        _pole("rate-loop open-loop poles: servovalve",
              complex(-251, 435), open_poles, COMPUTED_TOL_PCT, s),
        _pole("rate-loop open-loop poles: tachometer lag filter",
              complex(-490.0, 0), open_poles, COMPUTED_TOL_PCT, s),
        _pole("rate-loop open-loop poles: lead zero of the rate lead/lag",
              complex(-29.5, 0), m["rate_loop_zeros"],
              COMPUTED_TOL_PCT, s),
        _pole("rate-loop open-loop poles: lag pole of the rate lead/lag",
              complex(-628.0, 0), open_poles,
              COMPUTED_TOL_PCT, s),
        _fact("order of the rate loop", "6", str(len(open_poles)), len(open_poles) == 6,
              "equal", s, "six open-loop poles: hydraulics, valve, tach lag, lead/lag lag"),
        _number("TG chosen where the hydraulic poles meet on the real axis", 0.5, m["TG"],
                "mA s/rad", COMPUTED_TOL_PCT, s, "the same breakaway rule, solved instead "
                "of read off the locus"),
        _number("TG chosen where the hydraulic poles meet on the real axis: the meeting "
                "point", -83.2, meet, "rad/s", COMPUTED_TOL_PCT, s,
                "the double real pole at the breakaway gain"),
        _pole("lag pole of the lead/lag with TG 0.5 (rate loop closed)", complex(-706.0, 0),
              m["rate_loop_closed_poles"], COMPUTED_TOL_PCT, s),
        _number("PG for a dominant damping between 0.7 and 0.8", 14.6, m["PG"], "mA/rad",
                COMPUTED_TOL_PCT, s, "PG for damping 0.75 exactly, the middle of the "
                "thesis's window"),
        _number("dominant damping ratio, natural frequency: damping", 0.746, zeta, "",
                COMPUTED_TOL_PCT, s, "the rule aims at 0.75; the thesis's PG 14.6 gives "
                "0.746"),
        _number("dominant damping ratio, natural frequency: natural frequency", 29.62, wn,
                "rad/s", COMPUTED_TOL_PCT, s, "the dominant pair at the rule's PG"),
        _number("time constant", 0.05, m["time_constant_s"], "s", 10.0, s,
                "1/(ζ ωn) of the dominant pair; the thesis prints one digit",
                "1/(ζ ωn) = 1/(0.746 × 29.62 rad/s) = 0.0453 s: the thesis's own numbers "
                "give 0.045 s, printed as 0.05 s", "±10 % (one printed digit)"),
        _number("damped frequency", 22.1, abs(dominant.imag), "rad/s", COMPUTED_TOL_PCT, s,
                "the thesis's 22.1 rad/s is not ωn √(1-ζ²) of its own ζ and ωn",
                f"ωn √(1-ζ²) = 29.62 × √(1 - 0.746²) = {wd_thesis:.2f} rad/s "
                f"= {wd_thesis / (2 * math.pi):.2f} Hz, not 22.1 rad/s = 3.52 Hz: the "
                "thesis's damped frequency does not follow from its own damping and "
                "natural frequency; the model's agrees with the former"),
    ]


def _rows_step(r: ExperimentResult) -> list[Comparison]:
    m = r.metrics
    return [_info("step response", "curve only (Fig 3-10)",
                  f"overshoot {m['overshoot_pct']:.3g} %, peak at {m['peak_time_s']:.3g} s, "
                  f"2 % settling {m['settling_time_s']:.3g} s", "curve only", "gross-step",
                  "the thesis gives the curve, no number to compare")]


def _slope_near_bandwidth(r: ExperimentResult) -> float:
    """dB/decade of |th/thc| from the bandwidth to one octave above it (the Bode trace)."""
    bode, bw = r.traces["bode"], r.metrics["bandwidth_hz"]
    logf = np.log10(np.asarray(bode["f_hz"], dtype=float))
    db = np.asarray(bode["mag_db"], dtype=float)
    lo, hi = math.log10(bw), math.log10(2 * bw)
    return float((np.interp(hi, logf, db) - np.interp(lo, logf, db)) / (hi - lo))


def _rows_frequency(r: ExperimentResult) -> list[Comparison]:
    m, s = r.metrics, "gross-frequency"
    bw, p90, far = m["bandwidth_hz"], m["phase90_hz"], m["rolloff_db_per_decade"]
    near = _slope_near_bandwidth(r)
    rolloff_arith = (f"just above the bandwidth (from {bw:.3g} to {2 * bw:.3g} Hz) the model "
                     f"falls at {near:.3g} dB/decade; a decade out at {far:.3g} dB/decade, "
                     "the -40 of the dominant second-order pair. A slope read just above "
                     "the bandwidth is shallower than the asymptote")
    err_model = (RIG_BANDWIDTH_HZ - bw) / RIG_BANDWIDTH_HZ * 100
    return [
        _number("frequency response, analysis: bandwidth", ANALYSIS_BANDWIDTH_HZ, bw,
                "Hz", READ_TOL_PCT, s, "the -3 dB point of the same linear model"),
        _number("frequency response, analysis: -90 deg", ANALYSIS_PHASE90_HZ, p90, "Hz",
                READ_TOL_PCT, s, "read off the thesis's phase plot"),
        _number("frequency response, analysis: roll-off",
                ANALYSIS_ROLLOFF_DB_PER_DECADE, far, "dB/decade", 10.0, s,
                "the thesis's slope is read just above the bandwidth, the model's a decade "
                "out", rolloff_arith, "±10 %"),
        _number("frequency response, rig (oscilloscope): bandwidth", RIG_BANDWIDTH_HZ,
                bw, "Hz", READ_TOL_PCT, s, "the rig was faster than the model; the thesis "
                "blames valve data and a strip-chart reading of wH, zH"),
        _number("frequency response, rig (oscilloscope): -90 deg", RIG_PHASE90_HZ, p90,
                "Hz", READ_TOL_PCT, s, "the same gap as the bandwidth"),
        _number("frequency response, rig (oscilloscope): roll-off",
                RIG_ROLLOFF_DB_PER_DECADE, near, "dB/decade", 10.0, s,
                "the model's slope over the octave above the bandwidth, against the "
                "scope's", rolloff_arith, "±10 %"),
        _number("analysis against rig", THESIS_BANDWIDTH_ERROR_PCT, err_model, "%",
                READ_TOL_PCT, s, "the model's bandwidth short of the rig's 5.2 Hz",
                f"(5.2 - 4.3)/5.2 = 17.3 % (the thesis); (5.2 - {bw:.3g})/5.2 = "
                f"{err_model:.3g} % (the model)"),
        _info("reasons offered", "servovalve data unchecked; wH and zH read by eye",
              f"the model uses the set's wH {r.parameters.get('wH', math.nan):.4g} rad/s and "
              f"zH {r.parameters.get('zH', math.nan):.3g} as printed", "not modelled", s,
              "the thesis's explanations, not numbers: a sweep over zH or wV tests them"),
    ]


def _rows_tach(r: ExperimentResult) -> list[Comparison]:
    m, s = r.metrics, "tach-quality"
    wf = list(m["wF_rad_s"])
    bw490 = m["bandwidth_hz"][wf.index(490.0)] if 490.0 in wf else math.nan
    goal = m["wF_for_10hz_rad_s"]
    return [
        _number("the tachometer limit: the best bandwidth with the tach lag at 490 rad/s",
                RIG_BANDWIDTH_HZ, bw490, "Hz", READ_TOL_PCT, s,
                "the loops re-designed with the lead zero as far left as the tach allows"),
        _fact("the tachometer limit: a better tach would allow 10 Hz", "10 Hz possible",
              f"10 Hz at wF = {goal:.4g} rad/s" if math.isfinite(goal) else "never",
              math.isfinite(goal), "10 Hz reached in the sweep", s,
              "the bandwidth rises with the tach's bandwidth wF"),
    ]


def _rows_contact(r: ExperimentResult, fg1_limit: float | None) -> list[Comparison]:
    m, s = r.metrics, "contact-poles"
    poles, p = m["poles"], r.parameters
    fg1_arith = ""
    if fg1_limit:
        fg1_arith = (f"the FG1 locus crosses into the right half-plane at {fg1_limit:.4g} "
                     f"mA/lb: the thesis's 0.00167 leaves a gain margin of "
                     f"{20 * math.log10(fg1_limit / 0.00167):.3g} dB, the rule's "
                     f"{m['FG1_rule']:.3g} one of "
                     f"{20 * math.log10(fg1_limit / m['FG1_rule']):.3g} dB")
    return [
        _pole("poles in contact (7 states, FG1 = 0): lag of the lead/lag", complex(-704.0, 0),
              poles, COMPUTED_TOL_PCT, s),
        _pole("poles in contact (7 states, FG1 = 0): servovalve",
              complex(-292.0, 418.4), poles, COMPUTED_TOL_PCT, s),
        _pole("poles in contact (7 states, FG1 = 0): hydraulics",
              complex(-18.4, 192.7), poles, COMPUTED_TOL_PCT, s),
        _pole("poles in contact (7 states, FG1 = 0): lag of the rate filter",
              complex(-292.7, 0), poles, COMPUTED_TOL_PCT, s),
        _pole("poles in contact (7 states, FG1 = 0): lead of the rate lead/lag",
              complex(-40.27, 0), poles, COMPUTED_TOL_PCT, s),
        _number("contact natural frequency", 193.58, m["contact_resonance_rad_s"], "rad/s",
                COMPUTED_TOL_PCT, s, "the hydraulic pair in contact"),
        _fact("contact natural frequency: damping", "very low damping",
              f"ζ = {m['contact_damping']:.3g}", m["contact_damping"] < 0.2, "ζ < 0.2", s,
              "the sensor's stiffness makes a lightly damped contact resonance"),
        _number("FG1 (root locus, Fig 4-4, order 7)", p.get("FG1", 0.00167) or 0.00167,
                m["FG1_rule"], "mA/lb", READ_TOL_PCT, s,
                "the model's rule: a 10 dB gain margin; the thesis chose \"very low\" by eye",
                fg1_arith),
        _number("FG (root locus, Fig 4-5, order 9)", 0.0099, m["FG_rule"], "rad/(s lb)",
                READ_TOL_PCT, s, "the model's rule: a 10 dB gain margin; the thesis's FG "
                "keeps more"),
    ]


def _rows_passive(r: ExperimentResult, resonance_hz: float | None, safety_lb: float | None
                  ) -> list[Comparison]:
    m, s = r.metrics, "collision-passive"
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
                       arith)]
    if resonance_hz is not None:
        rows.append(_number(f"{q}: about 30 Hz ringing of the sensor", 30.0, resonance_hz,
                            "Hz", 10.0, "contact-poles", "the contact resonance of the "
                            "7-state loop", tol_words="±10 % (\"about\")"))
    if safety_lb is not None:
        rows.append(_fact(f"{q}: contact forces within the sensor's safe limits",
                          "within safe limits", f"peak {unlimited:.4g} lb against "
                          f"{safety_lb:.4g} lb", unlimited < safety_lb,
                          "peak below full scale × factor of safety", s,
                          "the sensor's safety load from the parameter set"))
    return rows


def _rows_accommodation(r: ExperimentResult) -> list[Comparison]:
    m, s, p = r.metrics, "collision-accommodation", r.parameters
    q = "collision with force feedback, barrier 0.05 rad, 0.25 rad/s"
    rate, fg = r.settings.get("rate", 0.25), p.get("FG", 0.0099)
    law = rate / fg
    return [
        _number(f"{q}: peak", COLLISION_FF_PEAK_LB, m["peak_force_lb"], "lb",
                READ_TOL_PCT, s, "the first impact, before the integrator backs off"),
        _number(f"{q}: steady", COLLISION_FF_STEADY_LB, m["final_force_lb"], "lb",
                READ_TOL_PCT, s, "the integrator rests where FG × F = rate",
                f"the law rests at F = rate/FG = {rate:g}/{fg:g} = {law:.4g} lb; the thesis's "
                f"{COLLISION_FF_STEADY_LB:g} lb is "
                f"{(law - COLLISION_FF_STEADY_LB) / law * 100:.2g} % below its own "
                "law"),
        _fact(f"{q}: high-frequency ringing", "high-frequency ringing",
              f"{m['ringing_hz']:.3g} Hz" if m.get("ringing_hz") else "none",
              bool(m.get("ringing_hz")), "ringing present", s, "the contact resonance"),
    ]


def _rows_load(r: ExperimentResult) -> list[Comparison]:
    m, s, p = r.metrics, "load-steady", r.parameters
    q = "50 lb load on the sensor, arm at rest"
    fg = p.get("FG", 0.0099)
    law = abs(m["expected_rate_rad_s"])
    travel = abs(m["position_at_release_rad"])
    drift = abs(m["drift_after_release_rad"])
    return [
        _number(f"{q}: moves away at constant rate", LOAD_50LB_RATE_RAD_S,
                abs(m["rate_rad_s"]), "rad/s", READ_TOL_PCT, s,
                "the damper law gives FG × F; the thesis's 0.39 is below it",
                f"FG × F = {fg:g} × 50 lb = {law:.3g} rad/s; the thesis's 0.39 rad/s is "
                f"{(law - 0.39) / law * 100:.2g} % below its own law"),
        _fact(f"{q}: stays where it is when the load is removed", "stays",
              f"drifts {drift:.2g} rad ({drift / travel * 100:.2g} % of its {travel:.3g} rad "
              "travel)", drift < 0.1 * travel, "drift < 10 % of the travel", s,
              "the leakage droop of the position loop moves it a little"),
    ]


def _rows_worn(results: Results) -> list[Comparison]:
    rows = []
    coll = results.get("worn-collision")
    p = coll.parameters if coll else {}
    q = "worn seal"
    if p:
        gains = ", ".join(f"{k} {p[k]:g}" for k in ("TG", "PG", "FG", "FG1", "KC"))
        rows.append(_fact(f"{q}: gains re-set", "TG 2.5, PG 30.1, FG 0.0024, FG1 0, KC 30000",
                          gains, all(math.isclose(p[k], v) for k, v in
                                     (("TG", 2.5), ("PG", 30.1), ("FG", 0.0024),
                                      ("FG1", 0.0), ("KC", 30000.0))),
                          "equal (an input)", "worn-collision",
                          "the worn set carries the thesis's gains as read"))
        rows.append(_number(f"{q}: the figures print zH 0.9", 0.9, p["zH"], "", READ_TOL_PCT,
                            "worn-collision", "with zH 0.9 the contact loop is unstable; "
                            "the set takes the smallest zH with contact damping 0.05",
                            "the worn-as-read set (zH 0.9) is refused as unstable in contact: "
                            f"the model needs zH ≥ {p['zH']:.4g} for damping 0.05"))
        m = coll.metrics
        rows.append(_info("worn-seal simulated collision", "curve only (Fig 4-10)",
                          f"peak {m['peak_force_lb']:.4g} lb, final "
                          f"{m['final_force_lb']:.4g} lb", "curve only", "worn-collision",
                          "the thesis gives the curve at 0.0324 rad/s"))
    return rows


def _rows_rig(results: Results) -> list[Comparison]:
    rows = []
    lc = results.get("limit-cycle-map")
    if lc is not None:
        cal = lc.metrics["calibration"]
        n_rule = sum(c["rule"] == c["observed"] for c in cal)
        rows.append(_fact("rig: limit cycle on contact: the 2-LSB rule against runs A-E",
                          f"rule holds on {len(cal)} runs", f"holds on {n_rule} of {len(cal)}",
                          n_rule == len(cal), "every run", "limit-cycle-map",
                          "the rule with the inferred interface scaling"))
        fitted = lc.parameters.get("name") == "worn-calibrated"
        for c in cal:
            word = {True: "limit cycle", False: "no limit cycle"}
            rows.append(_fact(
                f"rig: limit-cycle runs: run {c['run']} (rate {c['rate']:g} rad/s, FG "
                f"{c['FG']:g})", word[c["observed"]],
                word[bool(c["simulated"])] + f" ({c['fraction'] * 100:.0f} % of placements)",
                bool(c["simulated"]) == c["observed"], "same outcome", "limit-cycle-map",
                "FEEL in the loop at 2000 updates/s, worn-seal gains"
                + ("; zH fitted to these runs (worn-calibrated): consistency, not a "
                   "prediction" if fitted else "")))
    else:
        rows.append(_not_run("rig: limit-cycle runs", "calibration rows A-E", "",
                             "limit-cycle-map"))
    rows.append(_info("rig: a slight force pulse at contact", "a jolt of the barrier",
                      "the model's barrier is rigid from the first contact", "not modelled",
                      "rig-collision", "the barrier's own compliance is not a parameter"))
    load = results.get("rig-load")
    if load is not None:
        m = load.metrics
        rows.append(_info("rig: steady-state loading", "withheld",
                          f"{abs(m['rate_rad_s']):.3g} rad/s under {m['load_lb']:g} lb "
                          "(a prediction)", "withheld", "rig-load",
                          "the thesis's figures are withheld; the model predicts",
                          unit="rad/s"))
    digital = load or lc
    update = digital.parameters.get("update_hz") if digital else None
    if update is not None:
        rows.append(_number("update rate of all rig runs", RIG_UPDATE_HZ, update,
                            "updates/s", 0.0, "rig-collision", "the rig set's update rate",
                            tol_words="equal"))
    return rows


#: The experiments whose results the summary reads.
COMPARED_EXPERIMENTS = ("gross-design", "gross-step", "gross-frequency", "tach-quality",
                        "contact-poles", "fg1-tradeoff", "collision-passive",
                        "collision-accommodation", "load-steady", "collision-safety",
                        "worn-collision", "limit-cycle-map", "rig-load")

_NOT_RUN: dict[str, Sequence[tuple[str, str]]] = {
    "gross-design": [("rate-loop open-loop poles: hydraulics", "rad/s")],
    "gross-step": [("step response", "")],
    "gross-frequency": [("frequency response, analysis", "Hz"),
                        ("frequency response, rig (oscilloscope)", "Hz"),
                        ("analysis against rig", "%"), ("reasons offered", "")],
    "tach-quality": [("the tachometer limit", "Hz")],
    "contact-poles": [("poles in contact (7 states, FG1 = 0)", "rad/s")],
    "collision-passive": [("collision, no force feedback, 0.25 rad/s, KC 48165.37 lb/rad",
                           "lb")],
    "collision-accommodation": [("collision with force feedback, barrier 0.05 rad, "
                                 "0.25 rad/s", "lb")],
    "load-steady": [("50 lb load on the sensor, arm at rest", "rad/s")],
    "worn-collision": [("worn seal", ""), ("worn-seal simulated collision", "lb")],
}


def compare(results: Sequence[object] | Results) -> list[Comparison]:
    """The summary rows: every quantity the thesis reports beside the model's value.

    Parameters
    ----------
    results : sequence of ExperimentResult (failures are skipped), or mapping by name
        The report's results; a quantity whose experiment is missing gets a row with the
        verdict ``"not run"``.

    Returns
    -------
    list of Comparison
        In the order of ``thesis-results.md``.
    """
    if isinstance(results, Mapping):
        by_name = dict(results)
    else:
        by_name = {r.experiment: r for r in results if isinstance(r, ExperimentResult)}

    def section(name: str, build: Callable[[ExperimentResult], list[Comparison]]):
        r = by_name.get(name)
        if r is None:
            return [_not_run(q, None, u, name) for q, u in _NOT_RUN.get(name, ())]
        return build(r)

    fg1 = by_name.get("fg1-tradeoff")
    fg1_limit = fg1.metrics.get("FG1_stability_limit") if fg1 else None
    contact = by_name.get("contact-poles")
    resonance = contact.metrics["contact_resonance_hz"] if contact else None
    safety = by_name.get("collision-safety")
    safety_lb = safety.metrics.get("safety_load_lb") if safety else None
    rows = [*section("gross-design", _rows_gross_design),
            *section("gross-step", _rows_step),
            *section("gross-frequency", _rows_frequency),
            *section("tach-quality", _rows_tach),
            *section("contact-poles", lambda r: _rows_contact(r, fg1_limit)),
            *section("collision-passive", lambda r: _rows_passive(r, resonance, safety_lb)),
            *section("collision-accommodation", _rows_accommodation),
            *section("load-steady", _rows_load),
            *(_rows_worn(by_name) or [_not_run(q, None, u, "worn-collision")
                                      for q, u in _NOT_RUN["worn-collision"]]),
            *_rows_rig(by_name)]
    return rows


# ------------------------------------------------------------------ linear, nonlinear, rig

#: How close a model value must come to the rig's to "account for" it, %: the 5 % of a
#: value read off an oscilloscope.
RIG_MATCH_PCT = READ_TOL_PCT


@dataclass(frozen=True)
class SideBySide:
    """The rig beside the linear and the nonlinear model, with the answers in words.

    Attributes
    ----------
    header : tuple of str
    rows : list of tuple of str
        Quantity, rig, linear, nonlinear (each effect or amplitude named in the cell).
    answers : list of str
        The issue's two questions answered from the metrics, plainly.
    """

    header: tuple[str, ...]
    rows: list[tuple[str, ...]]
    answers: list[str]


def _row(rows: list[dict], run: str, effect: str) -> dict:
    return next((r for r in rows if r["run"] == run and r["effect"] == effect), {})


def _hz(x) -> str:
    return f"{x:.3g} Hz" if x is not None and math.isfinite(x) else "not reached"


def side_by_side(results: Sequence[object] | Results) -> SideBySide | None:
    """Linear, nonlinear and rig side by side, from ``amplitude-response`` and
    ``nonlinear-effects`` (None when neither ran).

    The rig's values are a comparison column, never a target: the answers say whether a
    stated effect at its plausible value comes within :data:`RIG_MATCH_PCT` of them.
    """
    by_name = dict(results) if isinstance(results, Mapping) else {
        r.experiment: r for r in results if isinstance(r, ExperimentResult)}
    amp, eff = by_name.get("amplitude-response"), by_name.get("nonlinear-effects")
    if amp is None and eff is None:
        return None
    rows_out: list[tuple[str, ...]] = []
    answers: list[str] = []
    effect_rows = eff.metrics["rows"] if eff else []
    bw_rows = [r for r in effect_rows if r["run"] == "bandwidth"]
    if amp is not None:
        m = amp.metrics
        ran = [(a, b, p) for a, b, p, bad in zip(m["amplitude_rad"], m["bandwidth_hz"],
                                                  m["phase90_hz"], m["left_physical_range"],
                                                  strict=True) if not bad]
        for label, rig, lin, k in (("bandwidth", RIG_BANDWIDTH_HZ, m["linear_bandwidth_hz"], 1),
                                   ("-90 deg", RIG_PHASE90_HZ, m["linear_phase90_hz"], 2)):
            cells = "; ".join(f"{r[0]:g} rad: {_hz(r[k])}" for r in ran) or "no amplitude ran"
            rows_out.append((f"{label} against amplitude", f"{rig:g} Hz", _hz(lin), cells))
    for label, rig, key in (("bandwidth, each effect", RIG_BANDWIDTH_HZ, "bandwidth_hz"),
                            ("-90 deg, each effect", RIG_PHASE90_HZ, "phase90_hz")):
        if bw_rows:
            lin = _row(effect_rows, "bandwidth", "linear").get(key, math.nan)
            cells = "; ".join(f"{r['effect']}: {_hz(r[key])}" for r in bw_rows
                              if r["effect"] != "linear")
            rows_out.append((label, f"{rig:g} Hz", _hz(lin), cells))
    if eff is not None:
        lin = _row(effect_rows, "ringing", "linear")
        if lin:
            cells = "; ".join(f"{r['effect']}: {r['verdict']} ({r['end_pp_lb']:.3g} lbf p-p)"
                              for r in effect_rows if r["run"] == "ringing"
                              and r["effect"] != "linear")
            rows_out.append(("collision at the pressure limit, force at the end", "not stated",
                             f"{lin['verdict']} ({lin['end_min_lb']:.3g} to "
                             f"{lin['end_max_lb']:.3g} lbf)", cells))
        worn = [r for r in effect_rows if r["run"] in ("worn-contact", "worn-friction")]
        if worn:
            cells = "; ".join(f"{r['effect']}: {r['verdict']}" for r in worn
                              if r["effect"] != "linear")
            rows_out.append(("worn set as printed (zH 0.9) in contact", "ran (stable)",
                             _row(effect_rows, "worn-contact", "linear").get("verdict", ""),
                             cells))
        rig = [r for r in effect_rows if r["run"] == "rig"]
        if rig:
            lin = _row(effect_rows, "rig", "linear")
            observed = " ".join(name for name, *_, seen in CALIBRATION_RUNS if seen)
            cells = "; ".join(f"{r['effect']}: {r.get('limit_cycle_runs') or r['verdict']}"
                              for r in rig if r["effect"] != "linear")
            rows_out.append(("limit cycles in calibration runs A-E (FEEL in the loop)",
                             observed, lin.get("limit_cycle_runs") or lin.get("verdict", ""),
                             cells))
        step = [r for r in effect_rows if r["run"] == "step"]
        if step:
            lin = _row(effect_rows, "step", "linear")
            cells = "; ".join(
                f"{r['effect']}: {r['verdict']}" + (
                    f" (rise {r['rise_time_s']:.3g} s, overshoot {r['overshoot_pct']:.3g} %)"
                    if math.isfinite(r["rise_time_s"]) else "")
                for r in step if r["effect"] != "linear")
            rows_out.append(("step of 1.047 rad", "not stated",
                             f"{lin.get('verdict', '')} ({lin.get('peak_pressure_psi', 0):,.0f}"
                             " psi)", cells))
    answers += _speed_answer(amp, eff, bw_rows)
    answers += _worn_answer(eff)
    return SideBySide(("quantity", "rig", "linear", "nonlinear"), rows_out, answers)


def _speed_answer(amp, eff, bw_rows) -> list[str]:
    """Does a stated effect at a plausible value account for the rig's 5.2 / 4.5 Hz?"""
    candidates = [(r["effect"], r["bandwidth_hz"], r["phase90_hz"]) for r in bw_rows
                  if r["effect"] != "linear"]
    if amp is not None:
        m = amp.metrics
        candidates += [(f"amplitude {a:g} rad", b, p) for a, b, p, bad in zip(
            m["amplitude_rad"], m["bandwidth_hz"], m["phase90_hz"], m["left_physical_range"],
            strict=True) if not bad]
    candidates = [c for c in candidates if math.isfinite(c[1]) and math.isfinite(c[2])]
    if not candidates:
        return ["Whether an effect accounts for the rig's speed: not run."]
    match = [c for c in candidates
             if abs(_deviation(c[1], RIG_BANDWIDTH_HZ)) <= RIG_MATCH_PCT
             and abs(_deviation(c[2], RIG_PHASE90_HZ)) <= RIG_MATCH_PCT]
    best = max(candidates, key=lambda c: c[1])
    linear = (_row(bw_rows, "bandwidth", "linear").get("bandwidth_hz")
              or (amp.metrics["linear_bandwidth_hz"] if amp is not None else math.nan))
    source = ("seal friction at {:.0%}/{:.0%} of rated torque (assumed: 1-5 % is usual for "
              "elastomer vane seals), wear as the thesis's own wear step, a relief at the "
              "1000 psi rating").format(*(eff.metrics["friction_coulomb_share"],
                                          eff.metrics["friction_breakaway_share"])) \
        if eff else "the plant's defaults"
    if eff and "backlash_rad" in eff.metrics:
        source += f", backlash of {eff.metrics['backlash_rad'] * 1e3:g} mrad (assumed)"
    if match:
        names = ", ".join(c[0] for c in match)
        return [f"Does a stated effect account for the rig's {RIG_BANDWIDTH_HZ:g} Hz / "
                f"{RIG_PHASE90_HZ:g} Hz? Yes, within {RIG_MATCH_PCT:g} %: {names} "
                f"(values: {source})."]
    return [f"Does a stated effect account for the rig's {RIG_BANDWIDTH_HZ:g} Hz bandwidth "
            f"and -90 deg at {RIG_PHASE90_HZ:g} Hz? No. The fastest case is {best[0]}, at "
            f"{best[1]:.3g} Hz and {best[2]:.3g} Hz; no effect at its plausible value "
            f"({source}) and no command amplitude comes within {RIG_MATCH_PCT:g} % of the "
            "rig" + (f"; none is faster than the linear model's {linear:.3g} Hz"
                     if best[1] <= linear * (1 + 1e-3) else "")
            + ". The rig's speed must come from something outside these effects (the "
            "thesis's own suspects: unchecked valve data, wH and zH read by eye off a strip "
            "chart)."]


def _worn_answer(eff) -> list[str]:
    """Does friction make the printed worn set (zH 0.9) stable in contact?"""
    if eff is None or not any(r["run"] == "worn-contact" for r in eff.metrics["rows"]):
        return ["Whether friction makes the printed worn set stable in contact: not run."]
    m, rows = eff.metrics, eff.metrics["rows"]
    plain = _row(rows, "worn-contact", "orifices")
    fr = _row(rows, "worn-contact", "friction")
    together = _row(rows, "worn-contact", "all")
    share = m.get("worn_stable_from_coulomb_share", math.nan)
    yes = fr.get("verdict") == "stable"
    text = (f"Does friction make the printed worn set (zH 0.9) stable in contact, as the rig "
            f"was? {'Yes' if yes else 'No'}: the linear model is "
            f"{m['worn_linear_verdict']}; the nonlinear plant without friction: "
            f"{plain.get('verdict', 'not run')} ({plain.get('end_pp_lb', math.nan):.3g} lbf "
            f"peak to peak); with Coulomb friction at {m['friction_coulomb_share']:.0%} of "
            f"rated torque: {fr.get('verdict', 'not run')} "
            f"({fr.get('end_pp_lb', math.nan):.3g} lbf peak to peak).")
    if math.isfinite(share):
        text += f" In the scan it sits still from a Coulomb share of {share:.1%}."
    others = [r["effect"] for r in rows if r["run"] == "worn-contact"
              and r["effect"] not in ("linear", "friction", "all") and r["verdict"] == "stable"]
    if others:
        text += (f" Friction is not the only way there: {', '.join(others)} alone also "
                 "holds it still.")
    if together and together.get("verdict") != fr.get("verdict"):
        text += (f" With every effect together (wear and relief too): "
                 f"{together['verdict']} ({together.get('end_pp_lb', math.nan):.3g} lbf peak "
                 "to peak): the answer depends on the wear assumed.")
    return [text]
