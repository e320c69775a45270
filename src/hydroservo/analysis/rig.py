"""The digital rig's runs: collisions set up, run as one batch and classified (limit cycle
or not), the limit-cycle map over COMRAT words and force shifts, and the rate a held load
drives.

One path for every collision: :func:`run_collisions` sets up each case (FG by the force
shift, the rate by the COMRAT word, the rule and the static map), runs them through
:func:`hydroservo.simulate_batch` and classifies each trace with the one compiled
classifier (:func:`.limitcycle.classify_collision_traces`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..computer.interface import RigInterface
from ..computer.scaling import (
    CALIBRATION_RUNS,
    comrat_for_rate,
    feel_memory,
    feel_response,
    limitc_rad,
    physical_fg,
    rate_hold_updates,
    rate_per_comrat,
)
from ..distinct import in_order_of_appearance
from ..errors import SettingError, UnstableDesignError
from ..model.loops import ENGINE_LOOPS
from ..params import ParameterSet
from ..sim import scenarios
from ..sim.batch import simulate_batch
from ..sim.hybrid import build_model
from ..sim.scenarios import digital_interface, servo_params
from ..sim.simulate import Simulation, simulate
from .limitcycle import (
    HUNTING_REVERSALS,
    MAP_PLACEMENTS,
    RULE_THRESHOLD_LSB,
    LimitCycle,
    calibration_stiffness_interval,
    calibration_zh_interval,
    classify_collision_arrays,
    classify_collision_traces,
    delta_thF_lsb,
    detection_threshold_lb,
    hum_window,
    limit_cycle_fraction,
    limit_cycle_verdict,
    limit_cycle_verdicts,
    rule_predicts_limit_cycle,
    static_map_prediction,
    static_map_verdicts,
)
from .statics import static_contact_stiffness

__all__ = ["CollisionArrays", "CollisionColumns", "CollisionCase", "LimitCycleMap",
           "LoadResponse", "classify_case", "classify_cases", "loop_cache_steps",
           "collision_case", "limit_cycle_map", "load_response", "map_grid",
           "placed_collision_columns", "placed_collisions", "prepare_collision",
           "prepare_collision_arrays", "run_collisions", "warmup_steps"]


@dataclass(frozen=True)
class CollisionCase:
    """One barrier collision of the digital rig.

    The computer is ``p.interface``; ``FG`` is set by the nearest force shift, ``rate`` by
    the nearest COMRAT word.
    """

    p: ParameterSet
    rate: float
    FG: float
    barrier_rad: float
    duration_s: float
    settle_fraction: float = 0.5
    seed: int = 0


@functools.lru_cache(maxsize=1024)
def _ruled(servo: ParameterSet, interface: RigInterface, fg_realised: float):
    """The rule, detection threshold and averaging window of a servo and interface (with
    its shift): shared by every COMRAT word and barrier."""
    rule = rule_predicts_limit_cycle(servo, interface, FG=fg_realised)
    return rule, detection_threshold_lb(servo, interface), hum_window(interface)


@functools.lru_cache(maxsize=4096)
def _mapped(servo: ParameterSet, interface: RigInterface, k_static: float, comrat: int,
            barrier_rad: float) -> tuple[bool, float]:
    """The static map's verdict at the barrier, and its share over a D/A step."""
    smap = static_map_prediction(servo, interface, comrat, barrier_rad, k_static=k_static)
    fraction = limit_cycle_fraction(servo, interface, comrat, barrier_rad,
                                    n_placements=MAP_PLACEMENTS, k_static=k_static)
    return smap.limit_cycle, fraction


def _predicted(servo: ParameterSet, interface: RigInterface, fg_realised: float, comrat: int,
               barrier_rad: float):
    """Rule, static map and detection threshold of a case (``interface`` with its shift)."""
    rule, threshold, n_avg = _ruled(servo, interface, fg_realised)
    return _prediction(rule, *_mapped(servo, interface, rule.static_stiffness_lb_rad, comrat,
                                      barrier_rad)), threshold, n_avg


def _prediction(rule, map_hunts: bool, fraction: float) -> dict:
    """The set-up's predicted metrics: the rule's and the static map's."""
    return {
        "delta_thF_lsb": rule.delta_thF_lsb,
        "rule_predicts_limit_cycle": rule.limit_cycle,
        "map_predicts_limit_cycle": map_hunts,
        "map_limit_cycle_fraction": fraction,
        "static_stiffness_lb_rad": rule.static_stiffness_lb_rad,
        "force_per_da_step_lb": rule.force_per_da_step_lb,
    }


def prepare_collision(case: CollisionCase):
    """Everything about a case before it runs: (servo set, interface with the shift, COMRAT,
    predicted metrics, detection threshold, averaging window). Raises SettingError on a case
    FEEL cannot run."""
    rate_hold_updates(case.duration_s, case.p.interface)
    servo = servo_params(case.p)
    iface = digital_interface(case.p, float(case.FG))
    fg_realised = physical_fg(iface)
    cr = comrat_for_rate(float(case.rate), iface)
    if cr.setting <= 0:
        raise SettingError(f"rate = {case.rate:g} rad/s gives COMRAT {cr.setting}: a collision "
                           "needs a positive rate of at least half a COMRAT count "
                           f"({0.5 * rate_per_comrat(iface):.4g} rad/s)")
    predicted, threshold, n_avg = _predicted(servo, iface, fg_realised, cr.setting,
                                             float(case.barrier_rad))
    metrics = {"fg_requested": case.FG, "fg_shift": iface.force_shift, "fg_realised": fg_realised,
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
    """Run barrier collisions through :func:`hydroservo.sim.batch.simulate_batch` and classify.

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
    prepared = [prepare_collision(c) for c in cases]
    out: list[dict | None] = [None] * len(cases)
    memories: dict[int, np.ndarray] = {}  # one FEEL memory per COMRAT word (the engine copies)
    groups: dict[tuple[float, float], list[int]] = {}
    for i, c in enumerate(cases):
        groups.setdefault((float(c.duration_s), float(c.p.update_hz)), []).append(i)
    for (duration, hz), members in groups.items():
        models, z0s, ctrls = [], [], []
        for i in members:
            servo, iface, comrat = prepared[i][:3]
            if comrat not in memories:
                memories[comrat] = feel_memory(comrat)
            s = scenarios.rig(servo, comrat, duration, float(cases[i].barrier_rad),
                              seed=int(cases[i].seed), interface=iface,
                              memory=memories[comrat])
            models.append(s.model)
            z0s.append(s.z0)
            ctrls.append(s.controller)

        def classify(chunk, members=members):
            idx = [members[j] for j in chunk.cases]
            s = chunk.signals
            rows = classify_collision_traces(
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

        res = simulate_batch(models, duration, z0s=np.stack(z0s), controllers=ctrls,
                             metric=classify, record=("F", "contact", "thc", "th"))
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
    det = LimitCycle(r["force_trace_oscillates"], r["amplitude_lb"], r["peak_to_peak_lb"],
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


def collision_case(p: ParameterSet, rate: float, FG: float, barrier_rad: float,
                   duration_s: float, settle_fraction: float = 0.5, seed: int = 0,
                   keep_trace: bool = True) -> dict:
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
    res = run_collisions([CollisionCase(p, rate, FG, barrier_rad, duration_s,
                                        settle_fraction, seed)], keep_traces=keep_trace)[0]
    if res["unstable"]:
        raise UnstableDesignError(res["unstable"])
    return res


def _placements(barrier_rad: float, q: float, n: int) -> list[float]:
    """``n`` barrier angles spread over one D/A step from ``barrier_rad``."""
    return [barrier_rad + q * j / n for j in range(n)]


def placed_collisions(cases: Sequence[CollisionCase], n_placements: Sequence[int],
                      keep_traces: bool = False) -> list[dict]:
    """Run each collision at barrier placements spread over one D/A step, and judge it.

    Case ``i`` runs at ``n_placements[i]`` barriers ``barrier_rad + q j / n`` (q the D/A
    step; 1: the case's own barrier only), all in one :func:`run_collisions`. The verdict is
    :func:`~.limitcycle.limit_cycle_verdict`; the other metrics are those of one placement
    shown: the first that diverged, else the first that hunts, else the first.

    Returns
    -------
    list of dict
        Per case, as :func:`run_collisions`, the metrics with ``limit_cycle`` (the verdict),
        ``limit_cycle_share``, ``n_placements``, ``n_hunting_placements``,
        ``placement_step_rad`` (q / n), ``barrier_rad`` (the placement shown) and
        ``first_barrier_rad``.
    """
    cases, counts = list(cases), [int(n) for n in n_placements]
    expanded = [dataclasses.replace(c, barrier_rad=b) for c, n in zip(cases, counts, strict=True)
                for b in _placements(c.barrier_rad, c.p.interface.rad_per_count, n)]
    results = run_collisions(expanded, keep_traces=keep_traces)
    out, start = [], 0
    for case, n in zip(cases, counts, strict=True):
        chunk, barriers = results[start:start + n], expanded[start:start + n]
        start += n
        unstable = next((r["unstable"] for r in chunk if r["unstable"]), None)
        if unstable:
            out.append({"metrics": dict(chunk[0]["metrics"]), "trace": None,
                        "detection": None, "unstable": unstable})
            continue
        ms = [r["metrics"] for r in chunk]
        verdict = limit_cycle_verdict([m["limit_cycle"] for m in ms])
        shown = next((j for j, m in enumerate(ms) if m.get("diverged")),
                     next((j for j, m in enumerate(ms) if m["limit_cycle"]), 0))
        metrics = dict(ms[shown])
        metrics.update({
            "limit_cycle": verdict.limit_cycle, "limit_cycle_share": verdict.share,
            "n_placements": n, "n_hunting_placements": verdict.n_hunting,
            "placement_step_rad": case.p.interface.rad_per_count / n,
            "first_barrier_rad": float(case.barrier_rad),
            "barrier_rad": float(barriers[shown].barrier_rad)})
        out.append({**chunk[shown], "metrics": metrics})
    return out


# ------------------------------------------------------------------ collisions as columns

@dataclass(frozen=True)
class CollisionArrays:
    """Barrier collisions as arrays, one entry a case: the columnar form of a list of
    :class:`CollisionCase` with their barrier placements (:func:`placed_collisions`).

    Attributes
    ----------
    params : tuple of ParameterSet
        The distinct parameter sets (each case's FG is its set's).
    param_index : np.ndarray of int
        Per case, its set in ``params``.
    rate, barrier_rad, duration_s, settle_fraction : np.ndarray of float
        Per case: commanded rate, the first barrier placement, simulated time, transient
        share.
    seed, n_placements : np.ndarray of int
        Per case: noise seed, barrier placements over one D/A step from ``barrier_rad``.
    """

    params: tuple[ParameterSet, ...]
    param_index: np.ndarray
    rate: np.ndarray
    barrier_rad: np.ndarray
    duration_s: np.ndarray
    settle_fraction: np.ndarray
    seed: np.ndarray
    n_placements: np.ndarray

    def __len__(self) -> int:
        return len(self.rate)


@dataclass(frozen=True)
class CollisionColumns:
    """What :func:`placed_collision_columns` returns: the cases' metrics as columns.

    Attributes
    ----------
    kind : np.ndarray of int
        Per case: :data:`UNSTABLE`, :data:`DIVERGED` or :data:`SETTLED_OR_CYCLING` (an
        index into ``layouts``).
    layouts : tuple of tuple of str
        Per kind, the metrics its cases hold, in the order of :func:`placed_collisions`'s
        metrics dict (an unstable case: the set-up's metrics).
    values : dict of str to np.ndarray
        Every metric, one entry a case (meaningless where the case's kind lacks it).
    unstable : np.ndarray of object
        Per case, why its loop was not run (None: it ran).
    """

    kind: np.ndarray
    layouts: tuple[tuple[str, ...], ...]
    values: dict[str, np.ndarray]
    unstable: np.ndarray


#: The kinds of :class:`CollisionColumns`.
UNSTABLE, DIVERGED, SETTLED_OR_CYCLING = 0, 1, 2
#: The metrics every collision's set-up gives (:func:`prepare_collision`).
PREPARED_METRICS = ("fg_requested", "fg_shift", "fg_realised", "comrat", "rate_requested",
                    "rate_realised", "delta_thF_lsb", "rule_predicts_limit_cycle",
                    "map_predicts_limit_cycle", "map_limit_cycle_fraction",
                    "static_stiffness_lb_rad", "force_per_da_step_lb")
#: What :func:`placed_collisions` adds (``limit_cycle`` is already there).
PLACEMENT_METRICS = ("limit_cycle_share", "n_placements", "n_hunting_placements",
                     "placement_step_rad", "first_barrier_rad", "barrier_rad")
DIVERGED_METRICS = ("diverged", "limit_cycle", "limit_cycle_amplitude_lb",
                    "limit_cycle_period_s", "final_force_lb", "note")
RUN_METRICS = ("diverged", "limit_cycle", "force_trace_oscillates", "limit_cycle_amplitude_lb",
               "limit_cycle_amplitude_rad", "limit_cycle_period_s", "final_force_lb",
               "mean_force_after_transient_lb", "force_peak_to_peak_after_transient_lb",
               "peak_force_lb", "contact_time_s", "da_counts_after_transient",
               "da_reversals_after_transient", "still_creeping", "detection_threshold_lb")


def _distinct(*columns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first case of each distinct combination of the columns (floats by their bits),
    and per case the index of its combination."""
    keys = np.stack([np.ascontiguousarray(c, dtype=np.float64).view(np.int64)
                     if c.dtype.kind == "f" else c.astype(np.int64)
                     for c in (np.asarray(c) for c in columns)], axis=1)
    return in_order_of_appearance(keys)


class _Checks:
    """Set-up errors per case, stage by stage: the first case's first error is raised, as
    a loop over the cases calling :func:`prepare_collision` would raise it."""

    def __init__(self, n: int):
        self.bad = np.zeros(n, dtype=bool)
        self.found: list[tuple[int, int, SettingError]] = []
        self.stage = 0

    def each(self, fn, first: np.ndarray, inverse: np.ndarray, skip=None) -> list:
        """``fn(case)`` for each distinct combination's first case (None where it fails or
        its first case failed an earlier stage that ``fn`` needs: ``skip``)."""
        self.stage += 1
        out = []
        for k, i in enumerate(first):
            if skip is not None and skip[i]:
                out.append(None)
                continue
            try:
                out.append(fn(int(i)))
            except SettingError as exc:
                members = inverse == k
                self.bad |= members
                self.found.append((int(np.argmax(members)), self.stage, exc))
                out.append(None)
        return out

    def raise_first(self) -> None:
        if self.found:
            raise min(self.found, key=lambda f: f[:2])[2]


def prepare_collision_arrays(cases: CollisionArrays, barrier_rad: np.ndarray | None = None,
                             case_of: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """:func:`prepare_collision` of every case at once (each distinct value computed once).

    Parameters
    ----------
    cases : CollisionArrays
    barrier_rad : np.ndarray, optional
        The barriers (default each case's first); with ``case_of``, one per run.
    case_of : np.ndarray of int, optional
        Per run, its case (default one run a case).

    Returns
    -------
    dict of str to np.ndarray
        Per run: the set-up metrics (:data:`PREPARED_METRICS`), ``threshold_lb``,
        ``n_average``, ``rad_per_count`` (the D/A step), ``hz``, ``servo_key`` and
        ``iface_key`` (its analog servo in ``servos``, its interface with the force shift in
        ``interfaces``: lists of the distinct ones).

    Raises
    ------
    SettingError
        The error :func:`prepare_collision` raises for the first case that has one.
    """
    n = len(cases)
    case_of = np.arange(n) if case_of is None else np.asarray(case_of)
    barrier = cases.barrier_rad[case_of] if barrier_rad is None else np.asarray(barrier_rad,
                                                                               dtype=float)
    g = np.asarray(cases.param_index, dtype=np.int64)
    sets = cases.params
    hz_set = np.array([float(p.update_hz) for p in sets])
    hz = hz_set[g]
    checks = _Checks(n)
    # the stages of prepare_collision, in its order
    first, inverse = _distinct(cases.duration_s, hz)
    checks.each(lambda i: rate_hold_updates(float(cases.duration_s[i]), sets[g[i]].interface),
                first, inverse)
    first, gi = _distinct(g)
    shifted = checks.each(lambda i: digital_interface(sets[g[i]], float(sets[g[i]].FG)),
                          first, gi)
    no_shift = np.array([s is None for s in shifted])[gi]
    # equal servos and equal shifted interfaces (sets that differ in FG alone) share one
    # set-up: keys by value
    servos, servo_key = _by_value([servo_params(sets[g[i]]) for i in first])
    interfaces, iface_key = _by_value(shifted)
    servo_key, iface_key = servo_key[gi], iface_key[gi]

    def comrat(i):
        iface = interfaces[iface_key[i]]
        cr = comrat_for_rate(float(cases.rate[i]), iface)
        if cr.setting <= 0:
            raise SettingError(f"rate = {cases.rate[i]:g} rad/s gives COMRAT {cr.setting}: a "
                               "collision needs a positive rate of at least half a COMRAT "
                               f"count ({0.5 * rate_per_comrat(iface):.4g} rad/s)")
        return cr

    first, ri = _distinct(iface_key, hz, cases.rate)
    words = checks.each(comrat, first, ri, skip=no_shift)
    checks.raise_first()
    # per run (a case's placements share its set-up but the barrier)
    word = np.array([w.setting for w in words], dtype=np.int64)[ri][case_of]
    servo_run, iface_run = servo_key[case_of], iface_key[case_of]
    gr = gi[case_of]
    realised = np.array([physical_fg(i) for i in shifted])[gr]
    # the rule, threshold and window once per servo and shifted interface, the static map
    # once per word and barrier of each
    first, ki = _distinct(servo_run, iface_run, realised)
    ruled = [_ruled(servos[servo_run[j]], interfaces[iface_run[j]], float(realised[j]))
             for j in first]
    first, pi = _distinct(servo_run, iface_run, word, barrier)
    stiffness = np.array([rule.static_stiffness_lb_rad for rule, _, _ in ruled])
    hunts, fraction = static_map_verdicts(stiffness[ki[first]], interfaces, iface_run[first],
                                          word[first], barrier[first], MAP_PLACEMENTS)
    # the rule's metrics per servo and interface, the map's per run
    map_metrics = {"map_predicts_limit_cycle": hunts[pi], "map_limit_cycle_fraction": fraction[pi]}
    rule_metrics = [_prediction(rule, False, 0.0) for rule, _, _ in ruled]
    out = {"fg_requested": np.array([float(p.FG) for p in sets])[g][case_of],
           "fg_shift": np.array([i.force_shift for i in shifted], dtype=np.int64)[gr],
           "fg_realised": realised,
           "comrat": word,
           "rate_requested": cases.rate[case_of],
           "rate_realised": np.array([w.realised for w in words])[ri][case_of]}
    for key in PREPARED_METRICS[6:]:
        out[key] = map_metrics[key] if key in map_metrics else \
            np.array([m[key] for m in rule_metrics])[ki]
    out["threshold_lb"] = np.array([t for _, t, _ in ruled], dtype=float)[ki]
    out["n_average"] = np.array([a for _, _, a in ruled], dtype=np.int64)[ki]
    out["rad_per_count"] = np.array([i.rad_per_count for i in interfaces])[iface_run]
    out["servo_key"], out["iface_key"], out["hz"] = servo_run, iface_run, hz[case_of]
    out["servos"], out["interfaces"] = servos, interfaces
    return out


def _by_value(items: list) -> tuple[list, np.ndarray]:
    """The distinct items (equal ones once, in order) and each item's index among them."""
    first, keys = in_order_of_appearance(items)
    return [items[i] for i in first], keys


def _segment_first(flag: np.ndarray, local: np.ndarray, starts: np.ndarray, big: int
                   ) -> np.ndarray:
    """Per segment, the local index of its first flagged run (``big``: none)."""
    return np.minimum.reduceat(np.where(flag, local, big), starts)


def placed_collision_columns(cases: CollisionArrays) -> CollisionColumns:
    """:func:`placed_collisions` of every case, as columns, without a loop over the cases.

    The same runs, through the same :func:`~hydroservo.sim.batch.simulate_batch` and the
    same compiled classifier (:func:`~.limitcycle.classify_collision_arrays`): the set-up
    once per distinct value (:func:`prepare_collision_arrays`), one scenario per distinct
    controller (set, force shift, COMRAT word, seed) whose state the cases share, the
    barriers as a column of the initial states, each distinct run once (runs the rig
    cannot tell apart, ``docs/sweeps.md``), the verdict over each case's placements by
    segment reductions. Every value is the one :func:`placed_collisions` gives.

    Returns
    -------
    CollisionColumns

    Raises
    ------
    SettingError
        As :func:`placed_collisions`.
    """
    n = len(cases)
    layouts = (PREPARED_METRICS,
               PREPARED_METRICS + DIVERGED_METRICS + PLACEMENT_METRICS,
               PREPARED_METRICS + RUN_METRICS + PLACEMENT_METRICS)
    if n == 0:
        return CollisionColumns(np.zeros(0, dtype=np.int64), layouts,
                                {k: np.zeros(0) for k in layouts[2]}, np.zeros(0, object))
    counts = np.asarray(cases.n_placements, dtype=np.int64)
    if np.any(counts < 1):  # the segment reductions below need one placement a case
        raise ValueError("limit_cycle_verdict needs at least one placement")
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    case_of = np.repeat(np.arange(n), counts)
    local = np.arange(len(case_of)) - starts[case_of]
    q = np.array([p.interface.rad_per_count for p in cases.params])[cases.param_index]
    barrier = cases.barrier_rad[case_of] + q[case_of] * local / counts[case_of]
    prep = prepare_collision_arrays(cases, barrier, case_of)
    runs = len(case_of)
    duration = cases.duration_s[case_of]
    seed = np.asarray(cases.seed, dtype=np.int64)[case_of]
    cls = {}
    steps = np.zeros(runs, dtype=np.int64)
    unstable = np.full(runs, None, dtype=object)
    ran = np.zeros(runs, dtype=bool)
    n_steps_of = np.zeros(runs, dtype=np.int64)
    # Runs whose inputs are all the same (the simulation's: rate, set-up, controller, seed,
    # barrier; the classifier's: transient share, threshold, averaging) are one run: the
    # engine is deterministic, so each is simulated and classified once and its results
    # copied to the others. A grid of requested values that the rig realises alike (FG by
    # a force shift, a rate by a COMRAT word) repeats runs: the 10,000-case map is
    # 400 runs (docs/sweeps.md, "Runs the rig cannot tell apart").
    run_first, run_of = _distinct(duration, prep["hz"], prep["servo_key"], prep["iface_key"],
                                  prep["comrat"], seed, barrier,
                                  cases.settle_fraction[case_of], prep["threshold_lb"],
                                  prep["n_average"])
    first, groups = _distinct(duration[run_first], prep["hz"][run_first])
    for k in range(len(first)):
        members = run_first[groups == k]
        dur = float(duration[members[0]])
        # one scenario per distinct controller: its model, initial state and FEEL memory
        cfirst, ci = _distinct(prep["servo_key"][members], prep["iface_key"][members],
                               prep["comrat"][members], seed[members])
        memories: dict[int, np.ndarray] = {}
        scen = []
        for j in members[cfirst]:
            word = int(prep["comrat"][j])
            if word not in memories:
                memories[word] = feel_memory(word)
            scen.append(scenarios.rig(prep["servos"][prep["servo_key"][j]], word, dur,
                                      float(barrier[j]), seed=int(seed[j]),
                                      interface=prep["interfaces"][prep["iface_key"][j]],
                                      memory=memories[word]))
        model_of = [s.model for s in scen]
        z0s = np.stack([s.z0 for s in scen])[ci]
        z0s[:, model_of[0].index("thB")] = barrier[members]
        models = [model_of[c] for c in ci.tolist()]

        def classify(chunk, members=members):
            idx = members[chunk.cases]
            s = chunk.signals
            got = classify_collision_arrays(
                chunk.t, s["F"], s["contact"], s["thc"], s["th"],
                cases.settle_fraction[case_of[idx]], prep["threshold_lb"][idx],
                prep["n_average"][idx], prep["rad_per_count"][idx], run=~chunk.diverged)
            for name, values in got.items():
                if name not in cls:
                    cls[name] = np.zeros(runs, dtype=values.dtype)
                    if values.dtype.kind == "f":
                        cls[name][:] = np.nan
                cls[name][idx] = values
            return {}

        res = simulate_batch(models, dur, z0s=z0s, controllers=[s.controller for s in scen],
                             controller_index=ci, metric=classify,
                             record=("F", "contact", "thc", "th"))
        steps[members], n_steps_of[members] = res.steps, res.n_steps
        ran[members] = ~res.unstable
        for j in np.flatnonzero(res.unstable):
            unstable[members[j]] = _unstable_message(models[j])
    rep = run_first[run_of]  # per run, the run simulated for it
    steps, n_steps_of, ran, unstable = steps[rep], n_steps_of[rep], ran[rep], unstable[rep]
    cls = {name: values[rep] for name, values in cls.items()}
    diverged = ran & (steps < n_steps_of)
    kind_run = np.where(~ran, UNSTABLE, np.where(diverged, DIVERGED, SETTLED_OR_CYCLING))
    c = {name: cls.get(name, np.zeros(runs, dtype=bool)) for name in
         ("force_trace_oscillates", "creeping")}
    c |= {name: cls.get(name, np.zeros(runs, dtype=np.int64)) for name in
          ("da_reversals", "da_counts")}
    c |= {name: cls.get(name, np.full(runs, np.nan)) for name in
          ("amplitude_lb", "amplitude_rad", "period_s", "final_force_lb", "mean_force_lb",
           "peak_to_peak_lb", "peak_force_lb", "contact_time_s")}
    oscillates = c["force_trace_oscillates"] & (kind_run == SETTLED_OR_CYCLING)
    cycling = oscillates & (c["da_reversals"] >= HUNTING_REVERSALS)
    values = {key: prep[key] for key in PREPARED_METRICS}
    values.update({
        "diverged": diverged,
        "limit_cycle": cycling,
        "force_trace_oscillates": oscillates,
        "limit_cycle_amplitude_lb": np.where(diverged, np.nan,
                                             np.where(cycling, c["amplitude_lb"], 0.0)),
        "limit_cycle_amplitude_rad": np.where(cycling, c["amplitude_rad"], 0.0),
        "limit_cycle_period_s": np.where(cycling, c["period_s"], np.nan),
        "final_force_lb": np.where(diverged, np.nan, c["final_force_lb"]),
        "mean_force_after_transient_lb": c["mean_force_lb"],
        "force_peak_to_peak_after_transient_lb": c["peak_to_peak_lb"],
        "peak_force_lb": c["peak_force_lb"],
        "contact_time_s": c["contact_time_s"],
        "da_counts_after_transient": c["da_counts"],
        "da_reversals_after_transient": c["da_reversals"],
        "still_creeping": c["creeping"],
        "detection_threshold_lb": prep["threshold_lb"],
    })
    note = np.full(runs, None, dtype=object)
    for j in np.flatnonzero(diverged):
        note[j] = (f"the simulation diverged at t = {float(steps[j] / prep['hz'][j]):.4g} s: "
                   "the loop is unstable with these parameters")
    values["note"] = note
    # the verdict over each case's placements, and the placement shown: the first that
    # diverged, else the first that hunts, else the first
    big = int(counts.max())
    n_hunting = np.add.reduceat(cycling.astype(np.int64), starts)
    first_div = _segment_first(diverged, local, starts, big)
    first_hunt = _segment_first(cycling, local, starts, big)
    any_unstable = np.maximum.reduceat(kind_run == UNSTABLE, starts)
    # an unstable case shows its first placement's set-up (as placed_collisions)
    shown = starts + np.where(any_unstable | (first_div >= big) & (first_hunt >= big), 0,
                              np.where(first_div < big, first_div, first_hunt))
    out = {key: v[shown] for key, v in values.items()}
    limit_cycle, share = limit_cycle_verdicts(n_hunting, counts)
    out.update({
        "limit_cycle": limit_cycle, "limit_cycle_share": share,
        "n_placements": counts, "n_hunting_placements": n_hunting,
        "placement_step_rad": q / counts, "first_barrier_rad": cases.barrier_rad,
        "barrier_rad": barrier[shown]})
    kind = np.where(any_unstable, UNSTABLE, kind_run[shown])
    return CollisionColumns(kind, layouts, out, unstable[starts])


def classify_cases(p: ParameterSet, pairs: Sequence[tuple[float, float]], barrier_rad: float,
                   n_placements: int, duration_s: float, settle_fraction: float = 0.5
                   ) -> list[dict]:
    """Classify (rate, FG) cases, each at several barrier placements within one D/A step.

    The thesis: whether the arm limit-cycles "also depends on where, within an increment, the
    arm sits when it meets the barrier"; the rig's placements are unknown, so a case counts
    as limit-cycling by :func:`~.limitcycle.limit_cycle_verdict` (some placement hunts).
    Every placement of every case runs in one :func:`run_collisions`.

    Returns
    -------
    list of dict
        Per pair: ``limit_cycle`` (any placement), ``fraction`` (share of placements),
        ``amplitude_lb`` (largest), ``period_s`` (median of the cycling ones), the rule's
        ``delta_thF_lsb`` and ``rule``, the map's ``map_fraction``, ``fg_realised``,
        ``fg_shift``, ``comrat``, ``rate_realised``, ``diverged`` (any placement) and
        ``placements`` (each placement's metrics).
    """
    barriers = _placements(barrier_rad, p.interface.rad_per_count, n_placements)
    specs = [CollisionCase(p, rate, FG, b, duration_s, settle_fraction)
             for rate, FG in pairs for b in barriers]
    results = run_collisions(specs)
    out = []
    for k in range(len(pairs)):
        chunk = results[k * n_placements:(k + 1) * n_placements]
        if any(r["unstable"] for r in chunk):
            raise UnstableDesignError(chunk[0]["unstable"])
        cases = [r["metrics"] for r in chunk]
        cyc = [m["limit_cycle"] for m in cases]
        verdict = limit_cycle_verdict(cyc)
        periods = [m["limit_cycle_period_s"] for m in cases if m["limit_cycle"]]
        m0 = cases[0]
        out.append({
            "limit_cycle": verdict.limit_cycle, "fraction": verdict.share,
            "amplitude_lb": float(max(m["limit_cycle_amplitude_lb"] for m in cases)),
            "period_s": float(np.median(periods)) if periods else math.nan,
            "delta_thF_lsb": m0["delta_thF_lsb"], "rule": m0["rule_predicts_limit_cycle"],
            "map_fraction": m0["map_limit_cycle_fraction"], "fg_realised": m0["fg_realised"],
            "fg_shift": m0["fg_shift"], "comrat": m0["comrat"],
            "rate_realised": m0["rate_realised"],
            "diverged": bool(any(m.get("diverged") for m in cases)), "placements": cases})
    return out


def classify_case(p: ParameterSet, rate: float, FG: float, barrier_rad: float,
                  n_placements: int, duration_s: float, settle_fraction: float = 0.5) -> dict:
    """One (rate, FG) case of :func:`classify_cases`."""
    return classify_cases(p, [(rate, FG)], barrier_rad, n_placements, duration_s,
                          settle_fraction)[0]


# ------------------------------------------------------------------ the limit-cycle map


def map_grid(p: ParameterSet, rate_min: float, rate_max: float, n_rates: int,
             fg_shift_max: int, n_fg: int) -> tuple[list[int], list[int]]:
    """The COMRAT words and force shifts of a limit-cycle map.

    Parameters
    ----------
    p : ParameterSet
        Its interface and update rate set what a COMRAT count means.
    rate_min, rate_max : float
        The commanded rates spanned, rad/s.
    n_rates : int
        Rates spaced evenly between them, each rounded to its COMRAT word (duplicates
        dropped).
    fg_shift_max : int
        The force shift of the smallest FG.
    n_fg : int
        Force shifts downwards from ``fg_shift_max``.

    Returns
    -------
    words : list of int
        Distinct COMRAT words, ascending.
    shifts : list of int
        Force shifts, descending (FG ascending).

    Raises
    ------
    SettingError
        When ``rate_min`` is not in ``(0, rate_max]`` or below half a COMRAT count,
        ``rate_max`` is above LIMITR, or the shifts would go negative.
    """
    iface = p.interface
    unit = rate_per_comrat(iface)
    lo, hi = rate_min, rate_max
    if not 0 < lo <= hi:
        raise SettingError(f"rate_min = {lo}, rate_max = {hi}: need 0 < rate_min <= rate_max")
    if round(lo / unit) < 1:
        raise SettingError(f"rate_min = {lo:g} rad/s is below half a COMRAT count "
                           f"({0.5 * unit:.4g} rad/s at {unit:.4g} rad/s per count): it would "
                           "command no rate at all; raise rate_min")
    comrat_for_rate(hi, iface, setting="rate_max")  # refused above LIMITR
    words = sorted({int(round(w)) for w in np.linspace(lo / unit, hi / unit, n_rates)})
    shifts = list(range(fg_shift_max, fg_shift_max - n_fg, -1))
    if shifts[-1] < 0:
        raise SettingError(f"n_fg = {n_fg} with fg_shift_max = {fg_shift_max} needs negative "
                           "shifts")
    return words, shifts


@dataclass(frozen=True)
class LimitCycleMap:
    """Collisions over COMRAT words x force shifts, and the calibration runs A-E.

    Attributes
    ----------
    words, shifts : list of int
        The grid's COMRAT words and force shifts.
    rates_rad_s, fg_values : list of float
        The rates and FGs they realise.
    fraction, amplitude_lb, period_s, map_fraction : np.ndarray
        Per cell ``(word, shift)``: the share of barrier placements that limit-cycle, the
        largest amplitude, the median period of the cycling placements, the static map's
        share (:func:`classify_cases`).
    rule : np.ndarray of bool
        Per cell: the 2-LSB rule predicts a limit cycle.
    calibration : list of dict
        Per run of :data:`~hydroservo.computer.scaling.CALIBRATION_RUNS`: ``run``, ``rate``,
        ``FG``, ``observed``, ``simulated``, ``fraction``, ``rule``, ``delta_thF_lsb``,
        ``map_fraction``, ``amplitude_lb``, ``period_s``.
    static_stiffness_lb_rad : float
        The set's static contact stiffness.
    rule_boundary_fg : float
        The FG where the rule's dthF reaches 2 LSB (the same for every rate).
    boundary_fg : list of float
        Per rate: the smallest FG of the grid that limit-cycles (NaN: none).
    calibration_stiffness_range : (float, float)
        :func:`~.limitcycle.calibration_stiffness_interval`.
    calibration_zh_range : (float, float)
        :func:`~.limitcycle.calibration_zh_interval`.
    limit_cycle : np.ndarray of bool
        Per cell: the verdict (:func:`~.limitcycle.limit_cycle_verdict`).
    """

    words: list[int]
    rates_rad_s: list[float]
    shifts: list[int]
    fg_values: list[float]
    fraction: np.ndarray
    amplitude_lb: np.ndarray
    period_s: np.ndarray
    rule: np.ndarray
    map_fraction: np.ndarray
    calibration: list[dict]
    static_stiffness_lb_rad: float
    rule_boundary_fg: float
    boundary_fg: list[float]
    calibration_stiffness_range: tuple[float, float]
    calibration_zh_range: tuple[float, float]
    limit_cycle: np.ndarray | None = None

    @property
    def n_cells(self) -> int:
        """Cells of the grid."""
        return len(self.words) * len(self.fg_values)

    @property
    def n_limit_cycle_cells(self) -> int:
        """Cells where the verdict is a limit cycle (some placement hunts in simulation)."""
        return int(np.asarray(self.limit_cycle).sum())

    @property
    def n_rule_limit_cycle_cells(self) -> int:
        """Cells where the rule predicts a limit cycle."""
        return int(self.rule.sum())

    @property
    def agreement_with_calibration(self) -> int:
        """Calibration runs the simulation classifies as observed."""
        return int(sum(c["simulated"] == c["observed"] for c in self.calibration))

    @property
    def rule_agreement_with_calibration(self) -> int:
        """Calibration runs the rule classifies as observed."""
        return int(sum(c["rule"] == c["observed"] for c in self.calibration))


def limit_cycle_map(p: ParameterSet, words: Sequence[int], shifts: Sequence[int],
                    barrier_rad: float, n_placements: int, duration_s: float) -> LimitCycleMap:
    """Classify collisions over a grid of COMRAT words x force shifts, with runs A-E.

    Every cell and every calibration run is a case of :func:`classify_cases` (all in one
    batch): ``n_placements`` barrier placements within one D/A step from ``barrier_rad``.

    Parameters
    ----------
    p : ParameterSet
        The servo and its interface.
    words, shifts : sequence of int
        The grid (:func:`map_grid`).
    barrier_rad : float
        The first barrier placement.
    n_placements : int
        Placements per cell.
    duration_s : float
        Simulated time per run.

    Returns
    -------
    LimitCycleMap
    """
    iface = p.interface
    unit = rate_per_comrat(iface)
    words, shifts = list(words), list(shifts)
    fgs = [physical_fg(iface, s) for s in shifts]
    grid = [(i, j) for i in range(len(words)) for j in range(len(fgs))]
    pairs = [(words[i] * unit, fgs[j]) for i, j in grid]
    calib_pairs = [(rate, FG) for _, rate, FG, _ in CALIBRATION_RUNS]
    classified = classify_cases(p, pairs + calib_pairs, barrier_rad, n_placements, duration_s)
    frac = np.zeros((len(words), len(fgs)))
    amp = np.zeros_like(frac)
    period = np.full_like(frac, math.nan)
    rule = np.zeros_like(frac, dtype=bool)
    map_frac = np.zeros_like(frac)
    hunts = np.zeros_like(frac, dtype=bool)
    for (i, j), c in zip(grid, classified[:len(grid)], strict=True):
        frac[i, j], amp[i, j], period[i, j] = c["fraction"], c["amplitude_lb"], c["period_s"]
        hunts[i, j] = c["limit_cycle"]
        rule[i, j], map_frac[i, j] = c["rule"], c["map_fraction"]
    calib = []
    for (run, rate, FG, observed), c in zip(CALIBRATION_RUNS, classified[len(grid):],
                                            strict=True):
        calib.append({"run": run, "rate": rate, "FG": FG, "observed": observed,
                      "simulated": c["limit_cycle"], "fraction": c["fraction"],
                      "rule": c["rule"], "delta_thF_lsb": c["delta_thF_lsb"],
                      "map_fraction": c["map_fraction"], "amplitude_lb": c["amplitude_lb"],
                      "period_s": c["period_s"]})
    k = static_contact_stiffness(servo_params(p))
    fg_rule = RULE_THRESHOLD_LSB / delta_thF_lsb(1.0, k, iface)
    boundary = []
    for i in range(len(words)):
        cyc = [fgs[j] for j in range(len(fgs)) if hunts[i, j]]
        boundary.append(float(min(cyc)) if cyc else math.nan)
    return LimitCycleMap(
        words=words, rates_rad_s=[w * unit for w in words], shifts=shifts, fg_values=fgs,
        fraction=frac, amplitude_lb=amp, period_s=period, rule=rule, map_fraction=map_frac,
        calibration=calib, static_stiffness_lb_rad=k, rule_boundary_fg=fg_rule,
        boundary_fg=boundary,
        calibration_stiffness_range=calibration_stiffness_interval(iface),
        calibration_zh_range=calibration_zh_interval(p, iface), limit_cycle=hunts)


# ------------------------------------------------------------------ a held load


@dataclass(frozen=True)
class LoadResponse:
    """The rate a constant load on the sensor drives, FEEL in the loop (:func:`load_response`).

    Attributes
    ----------
    interface : RigInterface
        The interface with the force shift that realises FG.
    fg_shift : int
    fg_realised : float
        FG of that shift, rad/(s lbf).
    rate_rad_s, command_rate_rad_s : float
        The arm's and the command's rate, a straight-line fit over the steady part.
    expected_rate_rad_s : float
        ``-FG x load`` with the realised FG.
    expected_rate_quantised_rad_s : float
        FEEL's UPRATE on the held load's A/D word, in rad/s.
    force_counts, rforce_counts, uprate_counts : int
        FEEL's FORCE, RFORCE and UPRATE for the held load (one cycle, :func:`feel_response`).
    reached_limitc : bool
        Whether the command reached the excursion limit LIMITC.
    rate_read_until_s : float
        The end of the fit: where the command reaches LIMITC, else the end of the run.
    simulation : Simulation
    """

    interface: RigInterface
    fg_shift: int
    fg_realised: float
    rate_rad_s: float
    command_rate_rad_s: float
    expected_rate_rad_s: float
    expected_rate_quantised_rad_s: float
    force_counts: int
    rforce_counts: int
    uprate_counts: int
    reached_limitc: bool
    rate_read_until_s: float
    simulation: Simulation


def load_response(p: ParameterSet, load_lb: float, load_on_s: float, duration_s: float,
                  seed: int = 0) -> LoadResponse:
    """A constant load on the sensor in free space, FEEL in the loop: the rate it drives.

    FG is set by the nearest force shift. The rate is fitted (a straight line) from 40 % of
    the way between ``load_on_s`` and the end of the read, which is the end of the run or,
    if the command gets there, within a D/A step and a half of LIMITC (the last step before
    the clamp).

    Parameters
    ----------
    p : ParameterSet
        The servo and its interface.
    load_lb : float
        The load, lbf (from ``load_on_s``).
    load_on_s, duration_s : float
    seed : int
        Noise seed.

    Returns
    -------
    LoadResponse

    Raises
    ------
    SettingError
        When the load comes on at or after the end, or the command reaches LIMITC before a
        steady rate can be read.
    """
    on, duration = load_on_s, duration_s
    if not on < duration:
        raise SettingError(f"load_on_s = {on:g} s: the load must come on before the end of the "
                           f"run (duration_s = {duration:g} s)")
    iface = digital_interface(p)
    fg_realised = physical_fg(iface)
    load = load_lb
    sim = simulate(scenarios.rig(p, 0, duration, None, load_lb=load, load_on_s=on,
                                 seed=seed, interface=iface))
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
    unit = rate_per_comrat(iface)
    # What FEEL makes of the held load: one cycle of the program on its A/D word.
    feel_vars = feel_response(iface, 0, load)
    rforce, uprate = feel_vars["RFORCE"], feel_vars["UPRATE"]
    return LoadResponse(
        interface=iface, fg_shift=iface.force_shift, fg_realised=fg_realised, rate_rad_s=rate,
        command_rate_rad_s=float(np.polyfit(t[steady], thc[steady], 1)[0]),
        expected_rate_rad_s=-fg_realised * load, expected_rate_quantised_rad_s=uprate * unit,
        force_counts=feel_vars["FORCE"], rforce_counts=int(rforce), uprate_counts=int(uprate),
        reached_limitc=at_limit, rate_read_until_s=float(end), simulation=sim)


# ------------------------------------------------------------------ compiling ahead


def loop_cache_steps(sets: Mapping[str, ParameterSet]) -> list[tuple[str, Callable[[], object]]]:
    """What ``hydroservo warmup`` runs to file the loops of parameter sets in the matrix
    cache (:func:`hydroservo.model.loops.loop_matrices`): (label, call) pairs, one a set.

    Per set: the models the engine builds for it (the servo, valve and fine loops, free and
    in contact, of the set and of its analog servo under the computer, FG at 0) and the
    static contact stiffness the digital rig's rule reads.
    """
    def cache(p: ParameterSet) -> None:
        servo = servo_params(p)
        for q in dict.fromkeys((p, servo)):
            for loop in ENGINE_LOOPS:
                build_model(q, loop)
        static_contact_stiffness(servo)

    return [(f"loops of {name!r} (matrix cache)", functools.partial(cache, p))
            for name, p in sets.items()]


def warmup_steps(p: ParameterSet) -> list[tuple[str, Callable[[], object]]]:
    """What ``hydroservo warmup`` runs to fill numba's cache: (label, call) pairs.

    Each call compiles (or loads) one entry of the engine: :func:`simulate` (the stepping
    loop, FEEL, the A/D), a one-case and a two-case collision batch (the serial and the
    parallel loop over cases, the serial and the parallel classifier) and a sweep's
    static map of many cases (:func:`~.limitcycle.static_map_verdicts`).
    """
    case = CollisionCase(p, 0.0324, p.FG, 0.005, 0.05)
    other = dataclasses.replace(case, barrier_rad=0.006)  # two runs: the parallel loop
    rig = scenarios.rig(servo_params(p), 37, 0.05, 0.005)
    two = np.zeros(2, dtype=np.int64)
    return [
        ("engine: one simulation (stepping loop, FEEL)", lambda: simulate(rig)),
        ("one collision classified (serial batch)", lambda: run_collisions([case])),
        ("two collisions (parallel batch)", lambda: run_collisions([case, other])),
        ("a sweep's set-up (the static map of many cases)",
         lambda: static_map_verdicts(np.full(2, 2000.0), [p.interface], two, two + 37,
                                     np.full(2, 0.005), MAP_PLACEMENTS)),
    ]
