"""Barrier collisions of the digital rig: set up, run as one batch, classified.

One path for every collision: :func:`run_collisions` sets up each case
(:func:`prepare_collision`: FG by the force shift, the rate by the COMRAT word, the rule and
the static map), runs them through :func:`hydroservo.sim.batch.simulate_batch` and
classifies each trace with the one compiled classifier
(:func:`.limitcycle.classify_collision_traces`). :func:`placed_collisions` runs each case at
barrier placements over one D/A step; :func:`placed_collision_columns` is the same for
cases given as columns (:class:`CollisionArrays`), without a loop over the cases.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..computer.interface import RigInterface
from ..computer.scaling import (
    comrat_for_rate,
    feel_memory,
    physical_fg,
    rate_hold_updates,
    rate_per_comrat,
)
from ..distinct import in_order_of_appearance
from ..errors import SettingError, UnstableDesignError
from ..params import ParameterSet
from ..sim import scenarios
from ..sim.batch import simulate_batch
from ..sim.scenarios import digital_interface, servo_params
from .limitcycle import (
    HUNTING_REVERSALS,
    MAP_PLACEMENTS,
    LimitCycle,
    classify_collision_arrays,
    classify_collision_traces,
    detection_threshold_lb,
    hum_window,
    limit_cycle_fraction,
    limit_cycle_verdict,
    limit_cycle_verdicts,
    rule_predicts_limit_cycle,
    static_map_prediction,
    static_map_verdicts,
)

__all__ = ["DIVERGED", "DIVERGED_METRICS", "PLACEMENT_METRICS", "PREPARED_METRICS",
           "RUN_METRICS", "SETTLED_OR_CYCLING", "UNSTABLE", "CollisionArrays",
           "CollisionCase", "CollisionColumns", "collision_case", "placed_collision_columns",
           "placed_collisions", "placement_barriers", "prepare_collision",
           "prepare_collision_arrays", "run_collisions"]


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


def placement_barriers(barrier_rad: float, q: float, n: int) -> list[float]:
    """``n`` barrier angles spread over one D/A step ``q`` from ``barrier_rad``:
    ``barrier_rad + q j / n``, ``j = 0 .. n - 1``.

    Parameters
    ----------
    barrier_rad : float
        The first placement, rad.
    q : float
        The D/A step, rad.
    n : int
        Placements.

    Returns
    -------
    list of float
    """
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
                for b in placement_barriers(c.barrier_rad, c.p.interface.rad_per_count, n)]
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
