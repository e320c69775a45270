"""The digital computer in the loop: FEEL, its A/D and D/A, quantisation and limit cycles.

Every run is the analog servo stepped between updates at ``p.update_hz`` with FEEL in
18-bit arithmetic behind ``p.interface`` (:func:`hydroservo.sim.scenarios.rig`). The numbers
come from :mod:`hydroservo.analysis.collisions`, :mod:`~hydroservo.analysis.rig_map` (the
limit-cycle map), :mod:`~hydroservo.analysis.held_load` (a held load) and
:mod:`hydroservo.analysis.sampled` (stability against the update rate); this module declares
the settings, names the metrics and writes the notes. What the defaults find is in
``docs/findings.md``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..analysis import limitcycle as lc
from ..analysis.collisions import (
    DIVERGED,
    UNSTABLE,
    CollisionArrays,
    CollisionCase,
    placed_collision_columns,
    placed_collisions,
    prepare_collision_arrays,
)
from ..analysis.held_load import load_response
from ..analysis.rig_map import limit_cycle_map, map_grid
from ..analysis.sampled import KICK_FRACTION, stability_limits
from ..catalog import load_parameters
from ..computer.interface import RigInterface
from ..computer.scaling import CALIBRATION_RATE_PER_COUNT, CALIBRATION_RUNS, LIMITR_COUNTS
from ..design import rules
from ..errors import SimulationDivergedError, UnstableDesignError
from ..params import ParameterSet
from ..plots import digital as digital_plots
from ..progress import track
from ..thesis import RIG_UPDATE_HZ
from .evidence import Comparison, Results, fact_row, info_row, not_run_row, number_row
from .layout import SHARED_LABELS, Matrix, TableLayout
from .registry import (
    Experiment,
    ExperimentResult,
    Setting,
    get,
    metric_columns,
    overridden,
    resolve_columns,
)
from .settings import UPDATE_RATES, number_list

__all__ = ["GROUP", "RATE_SETTING_MAX", "SEED", "RIG_TRACE", "interface_notes",
           "collision_batch", "run_rig_collision", "RIG_COLLISION", "run_rig_load",
           "RIG_LOAD", "run_limit_cycle_map", "LIMIT_CYCLE_MAP",
           "run_update_rate_stability", "UPDATE_RATE_STABILITY", "EXPERIMENTS"]

GROUP = "digital computer"

#: The largest commanded rate FEEL realises with the inferred interface at 2000 updates/s:
#: LIMITR COMRAT counts (the bound of the rate settings; the exact limit for other scales
#: is checked by :func:`hydroservo.computer.scaling.comrat_for_rate`).
RATE_SETTING_MAX = LIMITR_COUNTS * CALIBRATION_RATE_PER_COUNT

#: The noise seed, a setting of every digital experiment.
SEED = Setting("seed", 0, "", "noise seed", kind="int", low=0)

#: The columns of a digital-rig trace and the signals they hold.
RIG_TRACE = {"force_lb": "F", "thc_rad": "thc", "th_rad": "th"}


def interface_notes(interface: RigInterface, p: ParameterSet, barrier_rad: float | None = None
                    ) -> list[str]:
    """Sentences for the report: the inferred scaling and what it implies.

    Parameters
    ----------
    interface : RigInterface
    p : ParameterSet
    barrier_rad : float, optional
        The experiment's barrier (None: no barrier, no headroom sentence).
    """
    d = lc.interface_summary(interface, p, barrier_rad=barrier_rad)
    fgs = ", ".join(f"{s}: {v:.4g}" for s, v in d["fg_per_shift"].items() if 1 <= s <= 6)
    notes = [
        f"Interface (inferred): {interface.adc_bits}-bit A/D at {interface.lb_per_count:g} "
        f"lbf/count (full scale {d['adc_full_scale_lb']:.4g} lbf); 10-bit D/A at "
        f"{interface.rad_per_count:.4g} rad/count; SHFTP {interface.shftp}; "
        f"{d['rate_per_comrat_rad_s']:.4g} rad/s per COMRAT count at {d['update_hz']:g} "
        f"updates/s (rate limit LIMITR: {d['rate_limit_rad_s']:.4g} rad/s); LIMITC = "
        f"{d['limitc_rad']:.4g} rad.",
        f"FG per force shift (rad/(s lbf)): {fgs}.",
        f"Static contact stiffness F/thc = {d['static_contact_stiffness_lb_rad']:.4g} lbf/rad "
        f"(sensor in series with the servo's droop): one D/A step is "
        f"{d['force_per_da_step_lb']:.3g} lbf, dthF = {d['delta_thF_lsb_per_fg']:.4g} x FG LSB.",
    ]
    if barrier_rad is not None:
        run, rate, fg, _ = max(CALIBRATION_RUNS, key=lambda r: r[1] / r[2])
        notes.append(
            f"Droop headroom: the largest force inside LIMITC with the barrier at "
            f"{barrier_rad:g} rad is {d['max_force_inside_limitc_lb']:.4g} lbf; the "
            f"calibration runs need at most {rate:g}/{fg:g} = {rate / fg:.4g} lbf (run {run}).")
    return notes


def _placement_plan(settings: Mapping) -> tuple[float, int]:
    """The first barrier and the placement count of a ``rig-collision`` case: the barrier
    given (one placement), or :data:`~.limitcycle.COLLISION_PLACEMENTS`-style spread over
    one D/A step from :data:`~.limitcycle.PLACEMENT_START_RAD` (``barrier_rad`` none)."""
    if settings["barrier_rad"] is not None:
        return float(settings["barrier_rad"]), 1
    return lc.PLACEMENT_START_RAD, int(settings["n_placements"])


def _collision_arrays(params, cases: Sequence[Mapping]) -> CollisionArrays:
    """The cases of a ``rig-collision`` sweep chunk (``--set`` dicts) as arrays: settings
    parsed once per distinct value, one parameter set per distinct combination of
    overrides, the barrier plan of :func:`_placement_plan` per case."""
    exp = get(RIG_COLLISION.name)
    base = load_parameters(exp.default_params if params is None else params)
    resolved = resolve_columns(exp, cases)
    sets = tuple(overridden(base, o) if o else base for o in resolved.parameter_overrides)
    barriers, codes = resolved.settings["barrier_rad"]
    given = np.array([b is not None for b in barriers])[codes]
    first = np.array([lc.PLACEMENT_START_RAD if b is None else float(b)
                      for b in barriers])[codes]
    n = np.where(given, 1, resolved.column("n_placements", np.int64))
    return CollisionArrays(sets, resolved.parameter_index, resolved.column("rate"), first,
                           resolved.column("duration_s"), resolved.column("settle_fraction"),
                           resolved.column("seed", np.int64), n)


def collision_batch(params, cases: Sequence[Mapping]) -> dict[str, np.ndarray]:
    """``rig-collision``'s batch hook: a chunk of a sweep as columns, through
    :func:`~hydroservo.analysis.collisions.placed_collision_columns` (no loop over the cases).

    Parameters
    ----------
    params : str, PathLike, ParameterSet or None
        The parameter set (None: the experiment's default, ``worn-calibrated``).
    cases : sequence of mapping
        ``--set`` style values per case: the experiment's settings and parameter overrides.

    Returns
    -------
    dict of str to np.ndarray
        One column per metric, one entry a case (a columnar chunk of
        :func:`hydroservo.sweep.run_sweep`): per case the scalar metrics
        ``run_experiment(RIG_COLLISION.name, params, case)`` gives, and only ``error`` for a
        case whose loop is unstable or whose run diverged (as a per-case sweep records
        it: ``run_experiment`` refuses both); a column that some cases lack is masked
        there (``numpy.ma``).
    """
    got = placed_collision_columns(_collision_arrays(params, cases))
    # a run that diverged holds no numbers: its error, as run_experiment refuses it
    error = got.unstable.copy()
    for i in np.flatnonzero(got.kind == DIVERGED):
        error[i] = _diverged_message(got.values["note"][i], got.values["barrier_rad"][i])
    layouts = list(got.layouts)
    layouts[UNSTABLE] = layouts[DIVERGED] = ("error",)
    return metric_columns(got.kind, layouts, {**got.values, "error": error})


def _diverged_message(note: str, barrier_rad: float) -> str:
    """Why a collision is refused: it diverged (the placement that did)."""
    return f"{note} (barrier at {barrier_rad:.6g} rad)"


def _validate_collision_cases(params, cases: Sequence[Mapping]) -> None:
    """Refuse a bad case of a sweep before anything runs (setup only, no simulation)."""
    prepare_collision_arrays(_collision_arrays(params, cases))


# ------------------------------------------------------------------ rig-collision

def run_rig_collision(p: ParameterSet, settings: dict) -> ExperimentResult:
    """A barrier collision with FEEL in the loop, at spread barrier placements (or one):
    can it limit-cycle, and the 2-LSB rule."""
    iface = p.interface
    first, n = _placement_plan(settings)
    case = placed_collisions([CollisionCase(p, settings["rate"], p.FG, first,
                                            settings["duration_s"],
                                            settings["settle_fraction"], settings["seed"])],
                             [n], keep_traces=True)[0]
    if case["unstable"]:
        raise UnstableDesignError(case["unstable"])
    m = case["metrics"]
    if m["diverged"]:
        raise SimulationDivergedError(_diverged_message(m["note"], m["barrier_rad"]))
    this = "this one hunts" if m["map_predicts_limit_cycle"] else "not this one"
    if n > 1:
        verdict = (f"Verdict: {'may limit-cycle' if m['limit_cycle'] else 'no limit cycle'}"
                   f" on contact: {m['n_hunting_placements']} of {n} barrier placements "
                   f"spread evenly over one D/A step from {first:g} rad hunt (share "
                   f"{100 * m['limit_cycle_share']:.0f} %; the rule: some placement hunts, "
                   f"resolved to 1/{n}). The rig's user does not choose the placement. "
                   f"Shown: the placement at {m['barrier_rad']:.6g} rad.")
    else:
        verdict = (f"One barrier placement, {first:g} rad (--set barrier_rad=none spreads "
                   "them over a D/A step).")
    notes = [
        verdict,
        f"FG {p.FG:g} -> force shift {m['fg_shift']} (realised {m['fg_realised']:.4g}); "
        f"rate {settings['rate']:g} rad/s -> COMRAT {m['comrat']} (realised "
        f"{m['rate_realised']:.4g} rad/s).",
        f"Rule: one D/A step changes thF by {m['delta_thF_lsb']:.3g} LSB "
        f"({'>=' if m['rule_predicts_limit_cycle'] else '<'} {lc.RULE_THRESHOLD_LSB:g}: "
        f"{'may limit-cycle' if m['rule_predicts_limit_cycle'] else 'settles'}); the static "
        f"map hunts for {100 * m['map_limit_cycle_fraction']:.0f}% of barrier placements "
        f"within a D/A step ({this}).",
    ]
    notes.append(
        f"Simulation{' (the placement shown)' if n > 1 else ''}: "
        f"{'limit cycle' if m['limit_cycle'] else 'settles'} after contact at "
        f"{m['contact_time_s']:.3g} s (force peak-to-peak after the transient "
        f"{m['force_peak_to_peak_after_transient_lb']:.3g} lbf against a threshold of "
        f"{m['detection_threshold_lb']:.3g} lbf; {m['da_counts_after_transient']} D/A "
        "count(s) in use).")
    notes += interface_notes(iface.replace(force_shift=m["fg_shift"]), p,
                             barrier_rad=m["barrier_rad"])
    return ExperimentResult(metrics=m,
                            traces={"collision": case["trace"]} if case["trace"] else {},
                            notes=notes)


#: The headings of a collision with FEEL in the loop.
_RIG_COLLISION_LABELS = {
    **SHARED_LABELS,
    "fg_requested": ("force gain FG asked for", "rad/(s lb)"),
    "fg_shift": ("FEEL's force shift for that FG", "bits"),
    "fg_realised": ("FG the force shift gives", "rad/(s lb)"),
    "comrat": ("COMRAT word for the rate", "counts"),
    "rate_requested": ("commanded rate asked for", "rad/s"),
    "rate_realised": ("rate the COMRAT word gives", "rad/s"),
    "rule_predicts_limit_cycle": ("the 2-LSB rule predicts a limit cycle", ""),
    "map_predicts_limit_cycle": ("this placement hunts", ""),
    "map_limit_cycle_fraction": ("share of placements that hunt", ""),
    "force_per_da_step_lb": ("force per D/A step", "lb"),
    "diverged": ("the run diverged", ""),
    "limit_cycle": ("may limit-cycle on contact", ""),
    "force_trace_oscillates": ("the shown force oscillates", ""),
    "limit_cycle_amplitude_lb": ("limit cycle's amplitude, force", "lb"),
    "limit_cycle_amplitude_rad": ("limit cycle's amplitude, angle", "rad"),
    "limit_cycle_period_s": ("limit cycle's period", "s"),
    "mean_force_after_transient_lb": ("mean force after the transient", "lb"),
    "force_peak_to_peak_after_transient_lb": ("force peak to peak after the transient",
                                              "lb"),
    "peak_force_lb": ("peak force", "lb"),
    "da_counts_after_transient": ("D/A counts visited after the transient", ""),
    "da_reversals_after_transient": ("D/A reversals after the transient", ""),
    "still_creeping": ("still creeping at the end", ""),
    "detection_threshold_lb": ("smallest force the rig detects", "lb"),
    "limit_cycle_share": ("share of placements that hunt", ""),
    "n_placements": ("barrier placements within a D/A step", ""),
    "n_hunting_placements": ("placements that hunt", ""),
    "placement_step_rad": ("step between placements", "rad"),
    "first_barrier_rad": ("first barrier placement", "rad"),
    "barrier_rad": ("barrier of the shown run", "rad")}
RIG_COLLISION = Experiment(
    name="rig-collision", run=run_rig_collision,
    table=TableLayout(labels=_RIG_COLLISION_LABELS),
    nullable_metrics=("limit_cycle_period_s",),
    description="Barrier collision with FEEL in the loop (worn-seal gains, 2000 updates/s), "
                "over barrier placements within a D/A step: can it limit-cycle, against the "
                "thesis's 2-LSB rule",
    settings=(
        Setting("rate", 0.0324, "rad/s", "commanded rate (nearest COMRAT word, at most "
                "LIMITR counts)", low=0.0, high=RATE_SETTING_MAX),
        Setting("barrier_rad", None, "rad", "barrier angle of a single run ('none': "
                "n_placements spread over one D/A step)", kind="optional_float", low=1e-6,
                high=0.08),
        Setting("n_placements", lc.COLLISION_PLACEMENTS, "", "barrier placements within one "
                "D/A step when barrier_rad is none", kind="int", low=1, high=64),
        Setting("duration_s", 3.0, "s", "simulated time", low=0.01, high=60.0),
        Setting("settle_fraction", 0.5, "", "share of the time in contact skipped as transient",
                low=0.0, high=0.95),
        SEED,
    ),
    default_params="worn-calibrated", group=GROUP, batch=collision_batch,
    validate_batch=_validate_collision_cases,
    figures=digital_plots.plot_rig,
    captions=(
        "Collision on the digital rig, FEEL in the loop at 2000 updates/s ({trace}): "
        "force, command and arm angle.",),
    thesis_figures=("Figs 4-12 to 4-20",))


# ------------------------------------------------------------------ rig-load

def run_rig_load(p: ParameterSet, settings: dict) -> ExperimentResult:
    """A constant load on the sensor with FEEL in the loop: the rate it drives."""
    load = settings["load_lb"]
    r = load_response(p, load, settings["load_on_s"], settings["duration_s"],
                      seed=settings["seed"])
    m = {"rate_rad_s": r.rate_rad_s, "expected_rate_rad_s": r.expected_rate_rad_s,
         "expected_rate_quantised_rad_s": r.expected_rate_quantised_rad_s,
         "command_rate_rad_s": r.command_rate_rad_s,
         "fg_shift": r.fg_shift, "fg_realised": r.fg_realised, "load_lb": load,
         "rforce_counts": r.rforce_counts, "uprate_counts": r.uprate_counts,
         "reached_limitc": r.reached_limitc, "rate_read_until_s": r.rate_read_until_s}
    notes = [f"A {load:g} lbf load reads {r.force_counts} A/D counts; RFORCE = "
             f"{r.rforce_counts} COMRAT LSB and UPRATE = {r.uprate_counts}, so the arm moves at "
             f"{m['expected_rate_quantised_rad_s']:.4g} rad/s (the unquantised -FG x load = "
             f"{m['expected_rate_rad_s']:.4g} rad/s); simulated {r.rate_rad_s:.4g} rad/s.",
             "FEEL's shifts are arithmetic (they floor): a small positive load below "
             f"2**{r.interface.force_shift} counts gives RFORCE 0, a small negative one -1, "
             "which the hardware GSM then treats as inside the zero deadband."]
    if r.reached_limitc:
        notes.append(f"The command reached LIMITC at {r.rate_read_until_s:.3g} s; the rate is "
                     "read before.")
    notes += interface_notes(r.interface, p)
    return ExperimentResult(metrics=m, traces={"load": r.simulation.trace(RIG_TRACE)},
                            notes=notes)


#: The headings of a held load with FEEL in the loop.
_RIG_LOAD_LABELS = {
    **SHARED_LABELS,
    "rate_rad_s": ("rate while loaded", "rad/s"),
    "expected_rate_rad_s": ("FG × load (the law)", "rad/s"),
    "expected_rate_quantised_rad_s": ("FG × load in whole COMRAT counts", "rad/s"),
    "command_rate_rad_s": ("rate of the position command", "rad/s"),
    "fg_shift": ("FEEL's force shift for FG", "bits"),
    "fg_realised": ("FG the force shift gives", "rad/(s lb)"),
    "load_lb": ("load on the sensor", "lb"),
    "rforce_counts": ("RFORCE (the shifted force)", "COMRAT counts"),
    "uprate_counts": ("UPRATE (the command's step per update)", "counts"),
    "reached_limitc": ("the command reached LIMITC", ""),
    "rate_read_until_s": ("rate read until", "s")}
RIG_LOAD = Experiment(
    name="rig-load", run=run_rig_load,
    table=TableLayout(labels=_RIG_LOAD_LABELS),
    description="Constant load on the sensor in free space with FEEL in the loop: the rate",
    settings=(
        Setting("load_lb", 10.0, "lbf", "constant load on the sensor", low=-140.0, high=140.0),
        Setting("load_on_s", 0.05, "s", "load applied at", low=0.0),
        Setting("duration_s", 1.0, "s", "simulated time", low=0.05, high=60.0),
        SEED,
    ),
    default_params="worn-calibrated", group=GROUP,
    figures=digital_plots.plot_rig,
    captions=(
        "A steady load on the digital rig ({trace}): the rate the arm moves at.",),
    thesis_figures=("Figs 4-21, 4-22",))


# ------------------------------------------------------------------ limit-cycle map


def run_limit_cycle_map(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Collisions over a grid of rate and FG, with calibration runs A-E."""
    words, shifts = map_grid(p, settings["rate_min"], settings["rate_max"], settings["n_rates"],
                             settings["fg_shift_max"], settings["n_fg"])
    n_pl, dur, bar = settings["n_placements"], settings["duration_s"], settings["barrier_rad"]
    g = limit_cycle_map(p, words, shifts, bar, n_pl, dur)
    k, fg_rule, calib = g.static_stiffness_lb_rad, g.rule_boundary_fg, g.calibration
    (lo_k, hi_k), (z_lo, z_hi) = g.calibration_stiffness_range, g.calibration_zh_range
    m = {
        "rates_rad_s": g.rates_rad_s, "comrat_words": g.words,
        "fg_values": g.fg_values, "fg_shifts": g.shifts,
        "limit_cycle_fraction": g.fraction.tolist(),
        "limit_cycle_amplitude_lb": g.amplitude_lb.tolist(),
        "n_cells": g.n_cells, "n_limit_cycle_cells": g.n_limit_cycle_cells,
        "n_rule_limit_cycle_cells": g.n_rule_limit_cycle_cells,
        "agreement_with_calibration": g.agreement_with_calibration,
        "rule_agreement_with_calibration": g.rule_agreement_with_calibration,
        "calibration": calib,
        "rule_boundary_fg": fg_rule,
        "boundary_fg_per_rate": {f"{rate:.4g}": fg for rate, fg in zip(g.rates_rad_s,
                                                                       g.boundary_fg,
                                                                       strict=True)},
        "static_stiffness_lb_rad": k,
        # Which stiffness the table implies under the rule, which leakage (zH, all else as in
        # this set) gives it, and where the contact loop of this set loses stability as zH
        # falls.
        "calibration_stiffness_range_lb_rad": [lo_k, hi_k],
        "calibration_zH_range": [z_lo, z_hi],
        "zH_contact_stability_limit": rules.zh_stability_limit(p),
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
        f"{p.interface.shftp} at {p.update_hz:g} updates/s; this set has {k:.4g}. With "
        f"everything else as in this set that is zH in ({z_lo:.3g}, {z_hi:.3g}]; the contact "
        f"loop is stable above zH {m['zH_contact_stability_limit']:.3g} (this set: "
        f"{p.zH:.4g}).",
    ]
    return ExperimentResult(metrics=m, notes=notes)


# ------------------------------------------------------------------ rows of the summary

def _thesis_rows_rig(lc: ExperimentResult | None, results: Results) -> list[Comparison]:
    rows = []
    if lc is not None:
        cal = lc.metrics["calibration"]
        n_rule = sum(c["rule"] == c["observed"] for c in cal)
        # a set whose zH was fitted to runs A-E cannot predict them: consistency only
        fitted = lc.parameters.get("name") == "worn-calibrated"
        rig_kind = "fitted" if fitted else "rig"
        rows.append(fact_row("rig: limit cycle on contact: the 2-LSB rule against runs A-E",
                             f"rule holds on {len(cal)} runs", f"holds on {n_rule} of {len(cal)}",
                             n_rule == len(cal), "every run", LIMIT_CYCLE_MAP.name,
                             "the rule with the inferred interface scaling", evidence=rig_kind))
        for c in cal:
            word = {True: "limit cycle", False: "no limit cycle"}
            rows.append(fact_row(
                f"rig: limit-cycle runs: run {c['run']} (rate {c['rate']:g} rad/s, FG "
                f"{c['FG']:g})", word[c["observed"]],
                word[bool(c["simulated"])] + f" ({c['fraction'] * 100:.0f} % of placements)",
                bool(c["simulated"]) == c["observed"], "same outcome", LIMIT_CYCLE_MAP.name,
                "FEEL in the loop at 2000 updates/s, worn-seal gains"
                + ("; zH fitted to these runs (worn-calibrated): consistency, not a "
                   "prediction" if fitted else ""), evidence=rig_kind))
    else:
        rows.append(not_run_row("rig: limit-cycle runs", "calibration rows A-E", "",
                                LIMIT_CYCLE_MAP.name, evidence="rig"))
    rows.append(info_row("rig: a slight force pulse at contact", "a jolt of the barrier",
                         "the model's barrier is rigid from the first contact", "not modelled",
                         RIG_COLLISION.name, "the barrier's own compliance is not a parameter",
                         evidence="qualitative"))
    load = results.get(RIG_LOAD.name)
    if load is not None:
        m = load.metrics
        rows.append(info_row("rig: steady-state loading", "withheld",
                             f"{abs(m['rate_rad_s']):.3g} rad/s under {m['load_lb']:g} lb "
                             "(a prediction)", "withheld", RIG_LOAD.name,
                             "the thesis's figures are withheld; the model predicts",
                             unit="rad/s", evidence="rig"))
    digital = load or lc
    update = digital.parameters.get("update_hz") if digital else None
    if update is not None:
        rows.append(number_row("update rate of all rig runs", RIG_UPDATE_HZ, update,
                               "updates/s", 0.0, RIG_COLLISION.name, "the rig set's update rate",
                               tol_words="equal", evidence="input"))
    return rows



LIMIT_CYCLE_MAP = Experiment(
    name="limit-cycle-map", run=run_limit_cycle_map,
    nullable_metrics=("boundary_fg_per_rate", "calibration"),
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
    ),
    default_params="worn-calibrated", group=GROUP,
    table=TableLayout(matrix=Matrix(("limit_cycle_fraction", "limit_cycle_amplitude_lb"),
                                      "rates_rad_s", "fg_values"),
                      labels={**SHARED_LABELS,
                              "rates_rad_s": ("commanded rate", "rad/s"),
                              "fg_values": ("force gain FG", "rad/(s lb)"),
                              "limit_cycle_fraction": ("share of placements that hunt", ""),
                              "limit_cycle_amplitude_lb": ("limit cycle's amplitude", "lb"),
                              "n_cells": ("cells of the grid", ""),
                              "n_limit_cycle_cells": ("cells that limit-cycle", ""),
                              "rule_boundary_fg": ("FG where the 2-LSB rule's boundary is",
                                                   "rad/(s lb)"),
                              "calibration_stiffness_range_lb_rad": (
                                  "static stiffness the rule's table allows", "lb/rad"),
                              "calibration_zH_range": ("zH the rule's table allows", ""),
                              "boundary_fg_per_rate": ("FG at the limit-cycle boundary",
                                                       "rad/(s lb)"),
                              "run": ("run", ""), "rate": ("commanded rate", "rad/s"),
                              "FG": ("force gain FG", "rad/(s lb)"),
                              "observed": ("limit cycle on the rig", ""),
                              "simulated": ("limit cycle simulated", ""),
                              "fraction": ("share of placements that hunt", ""),
                              "rule": ("limit cycle by the 2-LSB rule", ""),
                              "map_fraction": ("share of placements that hunt (the map)", ""),
                              "amplitude_lb": ("limit cycle's amplitude", "lb"),
                              "period_s": ("limit cycle's period", "s"),
                              "agreement_with_calibration":
                              ("runs A-E the simulation gets right", "of 5"),
                              "rule_agreement_with_calibration":
                              ("runs A-E the 2-LSB rule gets right", "of 5"),
                              "zH_contact_stability_limit":
                              ("zH below which contact is unstable", ""),
                              "n_rule_limit_cycle_cells":
                              ("cells the 2-LSB rule says limit-cycle", "")}),
    figures=digital_plots.plot_limit_cycle_map,
    captions=(
        "Limit cycles against commanded rate and FG, FEEL in the loop; the 2-LSB rule "
        "dashed; the thesis's calibration runs A-E marked (X: limit cycle observed on "
        "the rig).",),
    thesis_figures=("Figs 4-12 to 4-20",),
    thesis_rows=_thesis_rows_rig)


# ------------------------------------------------------------------ update-rate stability

def run_update_rate_stability(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Largest stable FG against update rate: lag model, sampled, FEEL."""
    iface = p.interface
    rates = [float(v) for v in number_list(settings["update_rates"], "update_rates",
                                           "update rates in Hz")]
    limits = [stability_limits(p, hz, settings["force_lb"], settings["duration_s"],
                               settings["fg_max"], retune_shftp=settings["retune_shftp"])
              for hz in track(rates, "update rates", len(rates), unit="rate")]
    shftps = [r.shftp for r in limits]
    m = {"update_rates_hz": rates, "fg_limit_continuous": [r.continuous for r in limits],
         "fg_limit_digital": [r.digital for r in limits],
         "fg_limit_sampled_linear": [r.sampled for r in limits], "shftp": shftps,
         "ratio_digital_to_continuous": [r.digital_to_continuous for r in limits]}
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
    return ExperimentResult(metrics=m, notes=notes)


#: The headings of the largest stable FG against update rate.
_UPDATE_RATE_LABELS = {
    **SHARED_LABELS,
    "fg_limit_continuous": ("largest stable FG, continuous with the update lag",
                            "rad/(s lb)"),
    "fg_limit_digital": ("largest stable FG, FEEL in the loop", "rad/(s lb)"),
    "fg_limit_sampled_linear": ("largest stable FG, sampled linear loop", "rad/(s lb)"),
    "shftp": ("SHFTP (FEEL's position shift)", "bits"),
    "ratio_digital_to_continuous": ("FEEL's limit over the continuous one", "")}
UPDATE_RATE_STABILITY = Experiment(
    name="update-rate-stability", run=run_update_rate_stability,
    description="Largest stable FG against computer update rate: continuous lag model and "
                "digital simulation",
    settings=(
        UPDATE_RATES,
        Setting("force_lb", 20.0, "lbf", "contact force held at the start", low=0.1,
                high=100.0),
        Setting("fg_max", 0.2, "rad/(s*lbf)", "top of the digital FG scan", low=1e-3,
                high=10.0),
        Setting("retune_shftp", True, "", "retune SHFTP with the update rate", kind="bool"),
        Setting("duration_s", 1.0, "s", "simulated time per run", low=0.05, high=20.0),
    ),
    default_params="worn-calibrated", group=GROUP,
    table=TableLayout(labels=_UPDATE_RATE_LABELS, index="update_rates_hz"),
    figures=digital_plots.plot_update_rate_stability,
    captions=(
        "The largest stable FG against the computer's update rate: continuous, "
        "sampled-data and digital models.",))


#: This module's experiments, in the order of ``hydroservo list`` and of the report.
EXPERIMENTS = (RIG_COLLISION, RIG_LOAD, LIMIT_CYCLE_MAP, UPDATE_RATE_STABILITY)
