"""The thesis beside the model: the summary's rows, gathered from the experiments'
declarations (:mod:`hydroservo.experiments.evidence`), and the rig beside the linear and
the nonlinear model.

The rows follow the specification's ``thesis-results.md`` (its quantity names, in its
order) and the rig's measurements of ``experiments.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .computer.scaling import CALIBRATION_RUNS
from .experiments import (
    digital_rig,
    fine_motion,
    fine_tradeoffs,
    gross_motion,
    gross_strategies,
    nonlinear,
    popeye,
    popeye_task,
)
from .experiments.evidence import (
    READ_TOL_PCT,
    VERDICTS,
    Comparison,
    Results,
    deviation_pct,
    fact_row,
)
from .experiments.registry import ExperimentResult, experiments
from .thesis import (
    RIG_BANDWIDTH_HZ,
    RIG_PHASE90_HZ,
)

__all__ = ["Comparison", "compare", "COMPARED_EXPERIMENTS", "VERDICTS", "SideBySide",
           "side_by_side", "THESIS_CHECK_PREFIX", "thesis_checks", "unclaimed_checks"]

#: The experiments whose results the summary reads (their own rows, or numbers that other
#: rows quote).
COMPARED_EXPERIMENTS = tuple(e.name for e in (
    gross_motion.GROSS_DESIGN, gross_motion.GROSS_STEP, gross_motion.GROSS_FREQUENCY,
    gross_strategies.TACH_QUALITY, fine_motion.CONTACT_POLES, fine_tradeoffs.FG1_TRADEOFF,
    fine_motion.COLLISION_PASSIVE, fine_motion.COLLISION_ACCOMMODATION,
    fine_motion.LOAD_STEADY, fine_tradeoffs.COLLISION_SAFETY, fine_motion.WORN_COLLISION,
    digital_rig.LIMIT_CYCLE_MAP, digital_rig.RIG_LOAD, fine_motion.WORN_LOAD,
    nonlinear.NONLINEAR_EFFECTS, popeye.POPEYE_SIZING, popeye.POPEYE_STIFFNESS,
    popeye_task.POPEYE_TASK))


def _by_name(results: Sequence[object] | Results) -> dict[str, ExperimentResult]:
    if isinstance(results, Mapping):
        return dict(results)
    return {r.experiment: r for r in results if isinstance(r, ExperimentResult)}


def compare(results: Sequence[object] | Results) -> list[Comparison]:
    """The summary rows: every quantity the thesis reports beside the model's value.

    Each experiment declares its own rows
    (:attr:`~hydroservo.experiments.registry.Experiment.thesis_rows`); they come in the
    order of the experiments, which is the order of ``thesis-results.md``.

    Parameters
    ----------
    results : sequence of ExperimentResult (failures are skipped), or mapping by name
        The report's results; a quantity whose experiment is missing gets a row with the
        verdict ``"not run"``.

    Returns
    -------
    list of Comparison
    """
    by_name = _by_name(results)
    rows: list[Comparison] = []
    for exp in experiments():
        own = [] if exp.thesis_rows is None else exp.thesis_rows(by_name.get(exp.name),
                                                                 by_name)
        result = by_name.get(exp.name)
        rows += own + ([] if result is None else unclaimed_checks(result, own))
    return rows


#: The prefix of a metric that is a section's own check of a statement of the thesis (a
#: bool: whether it holds in the model).
THESIS_CHECK_PREFIX = "thesis_"


def thesis_checks(result: ExperimentResult) -> list[str]:
    """The metrics of ``result`` that check a statement of the thesis (``thesis_*``
    booleans)."""
    return [k for k, v in result.metrics.items()
            if k.startswith(THESIS_CHECK_PREFIX) and isinstance(v, bool)]


def unclaimed_checks(result: ExperimentResult, rows: Sequence[Comparison]) -> list[Comparison]:
    """A row for each of a section's thesis checks that its declared rows do not report:
    a disagreement found in a section's metrics reaches the summary even when its
    declaration forgot it (or an experiment added later declares no rows)."""
    claimed = {r.metric for r in rows}
    out = []
    for key in thesis_checks(result):
        if key in claimed:
            continue
        holds = result.metrics[key]
        words = key[len(THESIS_CHECK_PREFIX):].removesuffix("_holds").replace("_", " ")
        out.append(fact_row(f"{result.experiment}: the thesis's {words}", "holds",
                            "holds" if holds else "does not hold", holds,
                            "the section's own check", result.experiment,
                            "checked in the section's metrics (its notes say how)",
                            evidence="qualitative", metric=key))
    return out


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
    """Linear, nonlinear and rig side by side, from the amplitude response and the
    nonlinear effects (:mod:`hydroservo.experiments.nonlinear`; None when neither ran).

    The rig's values are a comparison column, never a target: the answers say whether a
    stated effect at its plausible value comes within :data:`RIG_MATCH_PCT` of them.
    """
    by_name = _by_name(results)
    amp = by_name.get(nonlinear.AMPLITUDE_RESPONSE.name)
    eff = by_name.get(nonlinear.NONLINEAR_EFFECTS.name)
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
             if abs(deviation_pct(c[1], RIG_BANDWIDTH_HZ)) <= RIG_MATCH_PCT
             and abs(deviation_pct(c[2], RIG_PHASE90_HZ)) <= RIG_MATCH_PCT]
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
