"""Limit cycles from quantisation: a trace detector, the thesis's rule, a static map.

More in ``docs/limit-cycles.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from ..computer.interface import DEFAULT_INTERFACE, RigInterface, adc_count
from ..computer.scaling import (
    CALIBRATION_RUNS,
    LIMITC_UNITS,
    LIMITR_COUNTS,
    calibration_forces_lb,
    limitc_rad,
    physical_fg,
    rate_per_comrat,
    shift_for_fg,
)
from ..errors import SettingError
from ..params import ParameterSet
from ..sim.batch import PARALLEL_LAUNCH
from ..sim.scenarios import servo_params
from .statics import droop_lead_rad, static_contact_stiffness

__all__ = ["RULE_THRESHOLD_LSB", "MIN_WINDOW_SAMPLES", "MIN_CYCLES", "DECAY_RATIO",
           "SUSTAINED_SPAN", "SETTLED_ADC_COUNTS", "DEFAULT_TOL_LB", "LimitCycle",
           "detect_limit_cycle", "classify_collision_arrays", "classify_collision_traces",
           "RulePrediction", "delta_thF_lsb", "rule_predicts_limit_cycle", "MapPrediction",
           "static_map_prediction", "limit_cycle_fraction", "static_map_verdicts",
           "zh_for_stiffness", "DA_STEP_FRACTION", "NOISE_SIGMAS", "HUM_RESIDUE_AVERAGED",
           "HUM_RESIDUE_RAW", "MAP_PLACEMENTS", "HUNTING_REVERSALS", "COLLISION_PLACEMENTS",
           "PLACEMENT_START_RAD", "PlacementVerdict", "limit_cycle_verdict",
           "limit_cycle_verdicts", "hum_window", "detection_threshold_lb",
           "calibration_stiffness_interval", "calibration_zh_interval", "interface_summary"]

#: dthF at or above which the thesis's rule says the arm may limit-cycle, LSB.
RULE_THRESHOLD_LSB = 2.0

# Detector constants. A limit cycle is a sustained, periodic oscillation after the transient:
#: Fewest samples in the analysed window: the linear detrend, the two half-window
#: peak-to-peaks and three upward crossings need a handful of samples to mean anything.
MIN_WINDOW_SAMPLES = 8
#: Upward crossings of the window mean needed to call the force periodic: two crossings give
#: one period, three show that it repeats.
MIN_CYCLES = 3
#: Decaying: the second half of the window swings less than this share of the first (a
#: transient ringing down loses half its size over half a window; a limit cycle does not).
DECAY_RATIO = 0.5
#: Sustained: the crossings span at least this share of the window (ringing after one step
#: of an arm still creeping into the barrier bunches its crossings together).
SUSTAINED_SPAN = 0.5
#: A/D counts of peak-to-peak force below which the arm counts as settled: FEEL cannot be
#: hunting on a swing its converter sees as one count of flicker; half a count more puts the
#: line between one and two counts.
SETTLED_ADC_COUNTS = 1.5
#: Default settled threshold of :func:`detect_limit_cycle`: :data:`SETTLED_ADC_COUNTS` counts
#: of the inferred A/D (:data:`hydroservo.computer.interface.DEFAULT_INTERFACE`).
DEFAULT_TOL_LB = SETTLED_ADC_COUNTS * DEFAULT_INTERFACE.lb_per_count

# Columns of the float and integer outputs of the compiled collision classifier.
_F_CONTACT, _F_AMP, _F_PP, _F_AMP_RAD, _F_PERIOD, _F_MEAN, _F_START, _F_PEAK, _F_FINAL = range(9)
_N_FLOAT = 9
_I_WINDOW, _I_CYCLING, _I_DECAYING, _I_CREEPING, _I_DA_COUNTS, _I_REVERSALS = range(6)
_N_INT = 6


@dataclass(frozen=True)
class LimitCycle:
    """What :func:`detect_limit_cycle` found.

    Attributes
    ----------
    limit_cycle : bool
        A sustained periodic oscillation above the threshold after the transient.
    amplitude_lb : float
        Half the peak-to-peak force in the analysed window, lbf.
    peak_to_peak_lb : float
        Peak-to-peak force in the window, lbf.
    amplitude_rad : float
        Half the peak-to-peak arm angle in the window (NaN without a position trace), rad.
    period_s : float
        Mean period from the upward crossings of the detrended force (NaN: none).
    mean_force_lb : float
        Mean force in the window, lbf.
    threshold_lb : float
        The peak-to-peak threshold used, lbf.
    decaying : bool
        The oscillation in the second half of the window is less than half that of the
        first (a transient still dying out, not a limit cycle).
    creeping : bool
        The force still drifts over the window by more than the threshold (the arm is still
        being driven into the barrier, step by step: not settled, not a limit cycle).
    window_start_s : float
        Start of the analysed window, s.
    """

    limit_cycle: bool
    amplitude_lb: float
    peak_to_peak_lb: float
    amplitude_rad: float
    period_s: float
    mean_force_lb: float
    threshold_lb: float
    decaying: bool
    window_start_s: float
    creeping: bool = False


@numba.njit(cache=True)
def _ptp(x):
    return x.max() - x.min() if x.shape[0] else 0.0


@numba.njit(cache=True)
def _detect_core(t, force, position, has_position, contact_time, settle_fraction, tol,
                 min_cycles):
    """The detector on arrays: ``(n_window, cycling, amplitude, peak_to_peak, amplitude_rad,
    period, mean, decaying, window_start, creeping)``; ``n_window`` -1 without contact."""
    nan = np.nan
    n = t.shape[0]
    if not np.isfinite(contact_time) or contact_time >= t[n - 1]:
        return -1, False, 0.0, 0.0, nan, nan, force[n - 1], False, nan, False
    start = contact_time + settle_fraction * (t[n - 1] - contact_time)
    i0 = np.searchsorted(t, start)
    m = n - i0
    if m < MIN_WINDOW_SAMPLES:
        return m, False, 0.0, 0.0, nan, nan, nan, False, start, False
    tw = t[i0:]
    fw = force[i0:]
    # Detrend by a least-squares line (a slow creep into the barrier is not an oscillation).
    x = tw - tw[0]
    xm = x.mean()
    fm = fw.mean()
    sxx = 0.0
    sxy = 0.0
    for k in range(m):
        sxx += (x[k] - xm) * (x[k] - xm)
        sxy += (x[k] - xm) * (fw[k] - fm)
    slope = sxy / sxx if sxx > 0 else 0.0
    resid = fw - (fm + slope * (x - xm))
    pp = _ptp(fw)
    pp_detrended = _ptp(resid)
    half = m // 2
    pp1 = _ptp(resid[:half])
    pp2 = _ptp(resid[half:])
    decaying = pp1 > tol and pp2 < DECAY_RATIO * pp1
    # Periodicity from the crossings of the raw force through its mean: an arm still creeping
    # into the barrier (a staircase, one D/A step after another) crosses it once, however
    # periodic its detrended steps look; a limit cycle goes back and forth.
    n_up = 0
    first_up = nan
    last_up = nan
    for k in range(m - 1):
        a = fw[k] - fm
        b = fw[k + 1] - fm
        if math.copysign(1.0, a) < 0 and not math.copysign(1.0, b) < 0:
            tc = tw[k] - a * (tw[k + 1] - tw[k]) / (b - a)
            if n_up == 0:
                first_up = tc
            last_up = tc
            n_up += 1
    period = (last_up - first_up) / (n_up - 1) if n_up >= 2 else nan
    periodic = n_up >= min_cycles and (last_up - first_up) >= SUSTAINED_SPAN * (tw[m - 1]
                                                                                 - tw[0])
    cycling = pp_detrended > tol and periodic and not decaying
    amp_rad = 0.5 * _ptp(position[i0:]) if has_position else nan
    creeping = abs(slope) * (tw[m - 1] - tw[0]) > tol
    return (m, cycling, 0.5 * pp, pp, amp_rad, period if cycling else nan, fm, decaying,
            start, creeping)


def _too_few_samples(n_window: int, contact_time: float, start: float, t_end: float,
                     settle_fraction: float) -> SettingError:
    return SettingError(
        f"duration_s = {t_end:g} s: contact at {contact_time:.4g} s leaves {n_window} "
        f"sample(s) after the transient (the window from {start:.4g} s, settle_fraction = "
        f"{settle_fraction:g} of the time in contact skipped), fewer than the "
        f"{MIN_WINDOW_SAMPLES} needed to judge a limit cycle: lengthen duration_s or lower "
        "settle_fraction")


def detect_limit_cycle(t, force, contact_time: float, settle_fraction: float = 0.5,
                       tol_lb: float | None = None, position=None,
                       min_cycles: int = MIN_CYCLES) -> LimitCycle:
    """Decide from a trace whether the arm settles or limit-cycles after contact.

    Parameters
    ----------
    t : array_like
        Time, s.
    force : array_like
        Contact force, lbf.
    contact_time : float
        First contact, s (NaN: never touched, so no limit cycle).
    settle_fraction : float
        The analysed window is the last ``1 - settle_fraction`` of the record after contact
        (0.5: the second half of the time in contact), which skips the transient.
    tol_lb : float, optional
        Peak-to-peak force below which the arm counts as settled, lbf (default
        :data:`DEFAULT_TOL_LB`). Tie it to the quantisation, as
        :func:`hydroservo.analysis.limitcycle.detection_threshold_lb` does.
    position : array_like, optional
        Arm angle, rad, for ``amplitude_rad``.
    min_cycles : int
        Upward crossings of the force through its window mean needed to call it periodic
        (the peak-to-peak test uses the linearly detrended force).

    Returns
    -------
    LimitCycle

    Raises
    ------
    SettingError
        When the window after the transient holds fewer than :data:`MIN_WINDOW_SAMPLES`
        samples (the run ends too soon after contact).
    """
    t = np.ascontiguousarray(t, dtype=float)
    force = np.ascontiguousarray(force, dtype=float)
    if t.shape != force.shape or t.ndim != 1 or t.shape[0] < 2:
        raise ValueError("t and force must be 1-D arrays of the same length (at least 2)")
    if not 0.0 <= settle_fraction < 1.0:
        raise SettingError(f"settle_fraction = {settle_fraction}: must lie in [0, 1)")
    tol = DEFAULT_TOL_LB if tol_lb is None else float(tol_lb)
    pos = t if position is None else np.ascontiguousarray(position, dtype=float)
    if pos.shape != t.shape:
        raise ValueError("position must have the shape of t")
    (n_window, cycling, amp, pp, amp_rad, period, mean, decaying, start,
     creeping) = _detect_core(t, force, pos, position is not None, float(contact_time),
                              float(settle_fraction), tol, int(min_cycles))
    if 0 <= n_window < MIN_WINDOW_SAMPLES:
        raise _too_few_samples(n_window, contact_time, start, float(t[-1]), settle_fraction)
    return LimitCycle(bool(cycling), amp, pp, amp_rad, period, mean, tol, bool(decaying),
                      start, bool(creeping))


@numba.njit(cache=True)
def _hum_average(force, n, first=0):
    """The force averaged over ``n`` samples (the first sample repeated before the start),
    from sample ``first`` on (before it, the force as it is)."""
    if n <= 1:
        return force
    out = force.copy()
    for i in range(first, force.shape[0]):
        acc = 0.0
        for j in range(i - n + 1, i + 1):
            acc += force[j] if j >= 0 else force[0]
        out[i] = acc / n
    return out


@numba.njit(cache=True)
def _collision_core(t, F, contact, thc, th, settle_fraction, tol, n_avg, rad_per_count,
                    out_f, out_i):
    n = t.shape[0]
    first = -1
    for k in range(n):
        if contact[k] > 0.5:
            first = k
            break
    contact_time = t[first] if first >= 0 else np.nan
    # The detector reads the averaged force only in its window after the transient (or
    # the last sample, without contact): average from a sample before the window's start,
    # each sample by the same sum as over the whole record.
    needed = n - 1
    if np.isfinite(contact_time) and contact_time < t[n - 1]:
        needed = min(needed, np.searchsorted(
            t, contact_time + settle_fraction * (t[n - 1] - contact_time)))
    (n_window, cycling, amp, pp, amp_rad, period, mean, decaying, start,
     creeping) = _detect_core(t, _hum_average(F, n_avg, max(needed - 1, 0)), th, True,
                              contact_time, settle_fraction, tol, MIN_CYCLES)
    out_f[_F_CONTACT] = contact_time
    out_f[_F_AMP] = amp
    out_f[_F_PP] = pp
    out_f[_F_AMP_RAD] = amp_rad
    out_f[_F_PERIOD] = period
    out_f[_F_MEAN] = mean
    out_f[_F_START] = start
    out_f[_F_PEAK] = F.max()
    out_f[_F_FINAL] = F[n - 1]
    out_i[_I_WINDOW] = n_window
    out_i[_I_CYCLING] = cycling
    out_i[_I_DECAYING] = decaying
    out_i[_I_CREEPING] = creeping
    # The D/A count after the transient: how many counts it visits and how often its steps
    # change direction (a quantisation limit cycle hunts the D/A back and forth).
    i0 = np.searchsorted(t, start) if np.isfinite(start) else np.searchsorted(t, 0.0, "right")
    m = n - i0
    da = np.empty(m)
    for k in range(m):
        da[k] = np.round(thc[i0 + k] / rad_per_count)
    distinct = 0
    if m:
        s = np.sort(da)
        distinct = 1
        for k in range(1, m):
            if s[k] != s[k - 1]:
                distinct += 1
    reversals = 0
    last = 0.0
    for k in range(1, m):
        step = da[k] - da[k - 1]
        if step != 0:
            if last != 0 and (step > 0) != (last > 0):
                reversals += 1
            last = step
    out_i[_I_DA_COUNTS] = distinct
    out_i[_I_REVERSALS] = reversals


@numba.njit(cache=True)
def _classify_rows(t, F, contact, thc, th, settle_fraction, tol, n_avg, rad_per_count, run,
                   out_f, out_i):
    for i in range(F.shape[0]):
        if run[i]:
            _collision_core(t, F[i], contact[i], thc[i], th[i], settle_fraction[i], tol[i],
                            n_avg[i], rad_per_count[i], out_f[i], out_i[i])


@numba.njit(cache=True, parallel=True)
def _classify_rows_parallel(t, F, contact, thc, th, settle_fraction, tol, n_avg,
                            rad_per_count, run, out_f, out_i):
    # the rows are independent: each is classified by the same serial code, so the
    # results are bitwise those of _classify_rows
    for j in numba.prange(F.shape[0]):
        i = np.int64(j)
        if run[i]:
            _collision_core(t, F[i], contact[i], thc[i], th[i], settle_fraction[i], tol[i],
                            n_avg[i], rad_per_count[i], out_f[i], out_i[i])


def classify_collision_arrays(t, F, contact, thc, th, settle_fraction, tol_lb, n_average,
                              rad_per_count, run=None) -> dict[str, np.ndarray]:
    """:func:`classify_collision_traces` as columns: one array per quantity, one entry a case.

    Returns
    -------
    dict of str to np.ndarray
        The quantities of :func:`classify_collision_traces`, shape ``(n,)`` each (floats,
        ints and bools); a case not run has NaN and zeros.

    Raises
    ------
    SettingError
        As :func:`classify_collision_traces` (the first case with too short a window).
    """
    t = np.ascontiguousarray(t, dtype=float)
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (F, contact, thc, th)]
    n = arrays[0].shape[0]
    run = np.ones(n, dtype=np.bool_) if run is None else np.asarray(run, dtype=np.bool_)
    out_f = np.full((n, _N_FLOAT), np.nan)
    out_i = np.zeros((n, _N_INT), dtype=np.int64)
    sf = np.broadcast_to(np.asarray(settle_fraction, dtype=float), (n,)).copy()
    rows = (t, *arrays, sf, np.broadcast_to(np.asarray(tol_lb, dtype=float), (n,)).copy(),
            np.broadcast_to(np.asarray(n_average, dtype=np.int64), (n,)).copy(),
            np.broadcast_to(np.asarray(rad_per_count, dtype=float), (n,)).copy(),
            run, out_f, out_i)
    if n < 2 or numba.get_num_threads() < 2:
        _classify_rows(*rows)
    else:
        with PARALLEL_LAUNCH:
            _classify_rows_parallel(*rows)
    window = out_i[:, _I_WINDOW]
    short = run & (window >= 0) & (window < MIN_WINDOW_SAMPLES)
    if short.any():
        i = int(np.argmax(short))
        raise _too_few_samples(int(window[i]), float(out_f[i, _F_CONTACT]),
                               float(out_f[i, _F_START]), float(t[-1]), float(sf[i]))
    return {"contact_time_s": out_f[:, _F_CONTACT], "amplitude_lb": out_f[:, _F_AMP],
            "peak_to_peak_lb": out_f[:, _F_PP], "amplitude_rad": out_f[:, _F_AMP_RAD],
            "period_s": out_f[:, _F_PERIOD], "mean_force_lb": out_f[:, _F_MEAN],
            "window_start_s": out_f[:, _F_START], "peak_force_lb": out_f[:, _F_PEAK],
            "final_force_lb": out_f[:, _F_FINAL], "n_window": window,
            "force_trace_oscillates": out_i[:, _I_CYCLING].astype(bool),
            "decaying": out_i[:, _I_DECAYING].astype(bool),
            "creeping": out_i[:, _I_CREEPING].astype(bool),
            "da_counts": out_i[:, _I_DA_COUNTS], "da_reversals": out_i[:, _I_REVERSALS]}


def classify_collision_traces(t, F, contact, thc, th, settle_fraction, tol_lb, n_average,
                              rad_per_count, run=None) -> list[dict | None]:
    """Classify recorded barrier collisions, one row per case (compiled).

    Per case: the first contact, :func:`detect_limit_cycle` on the force averaged over
    ``n_average`` samples (one hum period) with the arm angle for the amplitude in rad, and
    the D/A count (``thc / rad_per_count``) after the transient: how many counts it visits
    and how often its steps reverse.

    Parameters
    ----------
    t : array_like
        Record times, s, ``(n_rec,)``.
    F, contact, thc, th : array_like
        Force (lbf), contact (1 in contact), command and arm angle (rad), ``(n, n_rec)``.
    settle_fraction, tol_lb, n_average, rad_per_count : array_like
        Per case, ``(n,)``.
    run : array_like of bool, optional
        Cases to classify (None: all); the others (diverged runs) give None.

    Returns
    -------
    list of dict or None
        Per case: ``contact_time_s``, ``amplitude_lb``, ``peak_to_peak_lb``,
        ``amplitude_rad``, ``period_s``, ``mean_force_lb``, ``window_start_s``,
        ``peak_force_lb``, ``final_force_lb``, ``n_window``, ``force_trace_oscillates``,
        ``decaying``, ``creeping``, ``da_counts``, ``da_reversals``
        (:func:`classify_collision_arrays`, as Python numbers).

    Raises
    ------
    SettingError
        When a case's window after the transient is too short
        (:data:`MIN_WINDOW_SAMPLES`).
    """
    columns = classify_collision_arrays(t, F, contact, thc, th, settle_fraction, tol_lb,
                                        n_average, rad_per_count, run)
    n = len(columns["n_window"])
    run = np.ones(n, dtype=np.bool_) if run is None else np.asarray(run, dtype=np.bool_)
    values = {k: v.tolist() for k, v in columns.items()}
    return [{k: v[i] for k, v in values.items()} if run[i] else None for i in range(n)]


@dataclass(frozen=True)
class RulePrediction:
    """The thesis's rule evaluated for one case."""

    limit_cycle: bool
    delta_thF_lsb: float
    fg_realised: float
    fg_shift: int
    static_stiffness_lb_rad: float
    force_per_da_step_lb: float
    threshold_lsb: float = RULE_THRESHOLD_LSB


def delta_thF_lsb(FG: float, k_static: float, interface: RigInterface) -> float:
    """Change of the force-derived rate for one D/A step into the barrier, COMRAT LSB.

    ``FG * K_static * rad_per_count / rate_per_comrat = FG K_static 4 2**shftp / update_hz``
    (the interface's update rate).
    """
    return FG * k_static * interface.rad_per_count / rate_per_comrat(interface)


def rule_predicts_limit_cycle(p: ParameterSet, interface: RigInterface,
                              FG: float | None = None) -> RulePrediction:
    """The thesis's analytic rule from the interface parameters.

    Parameters
    ----------
    p : ParameterSet
        The servo (static contact stiffness) and, by default, FG.
    interface : RigInterface
        The update rate and scales; its ``force_shift`` is replaced by the shift nearest
        to FG.
    FG : float, optional
        Requested force gain (default ``p.FG``); the rule uses the realised one.

    Returns
    -------
    RulePrediction
        ``limit_cycle`` is ``delta_thF_lsb >= 2``.
    """
    q = shift_for_fg(p.FG if FG is None else FG, interface)
    k = static_contact_stiffness(p)
    d = delta_thF_lsb(q.realised, k, interface)
    return RulePrediction(bool(d >= RULE_THRESHOLD_LSB), float(d), q.realised, q.setting, k,
                          k * interface.rad_per_count)


@dataclass(frozen=True)
class MapPrediction:
    """The static quantisation map walked from the barrier inwards."""

    limit_cycle: bool
    da_count: int  # first D/A count with INTRAT <= 0 (or the LIMITC count)
    rforce: int
    intrat: int
    at_limit: bool


@numba.njit(cache=True)
def _map_walk(k, q, barrier_rad, comrat, lb_per_count, offset, bits, shift, dedbnd, n_max):
    # The static map count by count, through the engine's own A/D converter.
    rforce = 0
    intrat = comrat
    for n in range(0, n_max + 1):
        force = max(k * (n * q - barrier_rad), 0.0)
        rforce = adc_count(force, lb_per_count, offset, bits) >> shift
        intrat = comrat - rforce
        if intrat <= dedbnd:
            return intrat < -dedbnd - 1, n, rforce, intrat, False
    return False, n_max, rforce, intrat, True


@numba.njit(cache=True)
def _map_fraction(k, q, barrier_rad, comrat, lb_per_count, offset, bits, shift, dedbnd, n_max,
                  n_placements):
    hits = 0
    for j in range(n_placements):
        if _map_walk(k, q, barrier_rad + q * j / n_placements, comrat, lb_per_count, offset,
                     bits, shift, dedbnd, n_max)[0]:
            hits += 1
    return hits / n_placements


def static_map_prediction(p: ParameterSet, interface: RigInterface, comrat: int,
                          barrier_rad: float, dedbnd: int = 0,
                          k_static: float | None = None) -> MapPrediction:
    """Walk the static map F(D/A count) into the barrier and see where the integrator stops.

    In steady contact the force at D/A count ``n`` is ``K_static (n q - thB)`` (q the D/A
    step). The integrator creeps up while ``INTRAT = COMRAT - RFORCE`` is outside the deadband
    window; the first count where ``INTRAT <= dedbnd`` stops it if ``INTRAT >= -dedbnd - 1``
    (one's complement GSM), otherwise it hunts.

    Parameters
    ----------
    p : ParameterSet
    interface : RigInterface
        Its ``force_shift`` is used as is.
    comrat : int
        Commanded rate word (> 0: into the barrier).
    barrier_rad : float
        Barrier angle, rad.
    dedbnd : int
        FEEL's DEDBND (0 in the final experiments).
    k_static : float, optional
        Default :func:`static_contact_stiffness`.

    Returns
    -------
    MapPrediction
    """
    k = static_contact_stiffness(p) if k_static is None else k_static
    i = interface
    hunt, n, rforce, intrat, at_limit = _map_walk(
        float(k), i.rad_per_count, float(barrier_rad), int(comrat), i.lb_per_count,
        float(i.adc_offset_counts), i.adc_bits, i.force_shift, int(dedbnd), LIMITC_UNITS // 4)
    return MapPrediction(bool(hunt), int(n), int(rforce), int(intrat), bool(at_limit))


def limit_cycle_fraction(p: ParameterSet, interface: RigInterface, comrat: int,
                         barrier_rad: float, n_placements: int = 64, dedbnd: int = 0,
                         k_static: float | None = None) -> float:
    """Share of barrier placements within one D/A step for which the map predicts hunting.

    Parameters
    ----------
    p, interface, comrat, barrier_rad, dedbnd, k_static
        As for :func:`static_map_prediction`; the barrier is moved over
        ``barrier_rad + [0, q)`` in ``n_placements`` steps.
    n_placements : int

    Returns
    -------
    float
        In [0, 1]. About ``max(0, 1 - 2 / dthF)`` for a window of two LSB.
    """
    k = static_contact_stiffness(p) if k_static is None else k_static
    i = interface
    return float(_map_fraction(float(k), i.rad_per_count, float(barrier_rad), int(comrat),
                               i.lb_per_count, float(i.adc_offset_counts), i.adc_bits,
                               i.force_shift, int(dedbnd), LIMITC_UNITS // 4,
                               int(n_placements)))


@numba.njit(cache=True, parallel=True)
def _map_verdicts(k, q, barrier_rad, comrat, lb_per_count, offset, bits, shift, dedbnd, n_max,
                  n_placements):
    n = k.shape[0]
    hunts = np.zeros(n, dtype=np.bool_)
    fraction = np.zeros(n)
    for i in numba.prange(n):
        hunts[i] = _map_walk(k[i], q[i], barrier_rad[i], comrat[i], lb_per_count[i], offset[i],
                             bits[i], shift[i], dedbnd, n_max)[0]
        fraction[i] = _map_fraction(k[i], q[i], barrier_rad[i], comrat[i], lb_per_count[i],
                                    offset[i], bits[i], shift[i], dedbnd, n_max, n_placements)
    return hunts, fraction


def static_map_verdicts(k_static: np.ndarray, interfaces: Sequence[RigInterface],
                        interface_index: np.ndarray, comrat: np.ndarray,
                        barrier_rad: np.ndarray, n_placements: int = 64, dedbnd: int = 0
                        ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`static_map_prediction`'s verdict and :func:`limit_cycle_fraction` of many
    cases, in one compiled loop.

    Parameters
    ----------
    k_static : np.ndarray of float
        Per case, the static contact stiffness, lbf/rad.
    interfaces : sequence of RigInterface
        The distinct interfaces (each ``force_shift`` used as is).
    interface_index : np.ndarray of int
        Per case, its interface in ``interfaces``.
    comrat : np.ndarray of int
        Per case, the commanded rate word.
    barrier_rad : np.ndarray of float
        Per case, the barrier angle, rad.
    n_placements, dedbnd : int
        As for :func:`limit_cycle_fraction`.

    Returns
    -------
    hunts : np.ndarray of bool
        Per case, ``static_map_prediction(...).limit_cycle``.
    fraction : np.ndarray of float
        Per case, ``limit_cycle_fraction(...)``: the same values, bit for bit.

    Raises
    ------
    ValueError
        When the per-case arrays differ in length, ``interface_index`` is not an index
        into ``interfaces``, ``comrat`` holds a number that is not a whole one, or
        ``n_placements < 1``.
    """
    # contiguous float64 and int64: the one signature warmup compiles
    k_static = np.ascontiguousarray(k_static, dtype=float)
    index = np.asarray(interface_index)
    word = np.asarray(comrat)
    barrier_rad = np.ascontiguousarray(barrier_rad, dtype=float)
    n = len(k_static)
    if any(a.shape != (n,) for a in (index, word, barrier_rad)):
        raise ValueError("static_map_verdicts: k_static, interface_index, comrat and "
                         "barrier_rad must be 1-D arrays of one length, got shapes "
                         f"{[a.shape for a in (k_static, index, word, barrier_rad)]}")
    if n and (index.dtype.kind not in "iu" or index.min() < 0 or
              index.max() >= len(interfaces)):
        raise ValueError(f"static_map_verdicts: interface_index must index the "
                         f"{len(interfaces)} interfaces")
    if word.dtype.kind not in "iu" and not np.array_equal(word, np.round(word)):
        raise ValueError("static_map_verdicts: comrat must hold whole COMRAT words")
    if int(n_placements) < 1:
        raise ValueError(f"static_map_verdicts: n_placements = {n_placements}: must be >= 1")

    def column(name, dtype):
        return np.array([getattr(i, name) for i in interfaces], dtype=dtype)[index]

    with PARALLEL_LAUNCH:  # its cases over the cores, each by the serial walks
        return _map_verdicts(k_static, column("rad_per_count", float), barrier_rad,
                             word.astype(np.int64), column("lb_per_count", float),
                             column("adc_offset_counts", float), column("adc_bits", np.int64),
                             column("force_shift", np.int64), int(dedbnd), LIMITC_UNITS // 4,
                             int(n_placements))


def zh_for_stiffness(p: ParameterSet, k_static: float, bracket: tuple[float, float] = (0.05, 20.0)
                     ) -> float:
    """The hydraulic damping zH (seal leakage, through RL) that gives a static stiffness.

    More leakage (higher zH) means more droop and a softer servo in contact. Everything but
    RL is kept from ``p``.

    Parameters
    ----------
    p : ParameterSet
    k_static : float
        Target F/thc in contact, lbf/rad (below KC).
    bracket : (float, float)
        zH search interval.

    Returns
    -------
    float
        NaN when no zH in the bracket gives it.
    """
    import scipy.optimize

    def f(z):
        return static_contact_stiffness(p.with_overrides({"zH": z})) - k_static

    lo, hi = bracket
    if f(lo) * f(hi) > 0:
        return math.nan
    return float(scipy.optimize.brentq(f, lo, hi, xtol=1e-6))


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


#: Barrier placements within one D/A step that the rig collision runs when no barrier is
#: given: the verdict resolves a share of hunting placements down to 1/16 (6 %).
COLLISION_PLACEMENTS = 16

#: Where the spread of barrier placements starts, rad (the rig collision and the
#: limit-cycle map): the static map is periodic in the barrier angle with the period of
#: one D/A step, so any start gives the same shares.
PLACEMENT_START_RAD = 0.005


@dataclass(frozen=True)
class PlacementVerdict:
    """Whether a setting can limit-cycle on contact, from barrier placements it was run at.

    Attributes
    ----------
    limit_cycle : bool
        Some placement hunts (:func:`limit_cycle_verdict`).
    share : float
        Share of the placements that hunt.
    n_placements, n_hunting : int
    resolution : float
        ``1 / n_placements``: a share below it can be missed.
    """

    limit_cycle: bool
    share: float
    n_placements: int
    n_hunting: int
    resolution: float


def limit_cycle_verdict(hunting) -> PlacementVerdict:
    """"Can this setting limit-cycle on contact?" from runs at spread barrier placements.

    The rig's user does not control where within a D/A step the barrier sits (the thesis:
    a limit cycle "may occur" depending on it). The rule: the setting limit-cycles when at
    least one placement hunts, share > 0, resolved to one placement in ``n``. The one
    verdict of the rig collision, the limit-cycle map and their sweeps
    (:mod:`hydroservo.experiments.digital_rig`).

    Parameters
    ----------
    hunting : array_like of bool
        Per placement, whether it hunts (placements spread evenly over one D/A step).

    Returns
    -------
    PlacementVerdict
    """
    h = np.asarray(hunting, dtype=bool).ravel()
    n_hunting = int(h.sum())
    limit_cycle, share = limit_cycle_verdicts(n_hunting, h.size)
    return PlacementVerdict(bool(limit_cycle), float(share), int(h.size), n_hunting,
                            1.0 / h.size)


def limit_cycle_verdicts(n_hunting, n_placements) -> tuple[np.ndarray, np.ndarray]:
    """:func:`limit_cycle_verdict`'s rule for many cases at once, from their counts.

    Parameters
    ----------
    n_hunting, n_placements : array_like of int
        Per case, the placements that hunt and the placements run.

    Returns
    -------
    limit_cycle : numpy.ndarray of bool
        Some placement hunts.
    share : numpy.ndarray of float
        The share of placements that hunt.

    Raises
    ------
    ValueError
        If a case has no placement.
    """
    n_hunting = np.asarray(n_hunting, dtype=np.int64)
    n = np.asarray(n_placements, dtype=np.int64)
    if np.any(n < 1):
        raise ValueError("limit_cycle_verdict needs at least one placement")
    return n_hunting > 0, n_hunting / n


def hum_window(interface: RigInterface) -> int:
    """Updates in one hum period: the detector's averaging window (1: clean signal).

    Also used with noise alone: one mains period (16.7 ms at 60 Hz) is short against the
    limit cycles (tens of ms) and cuts the noise by its square root.
    """
    if (interface.hum_lb <= 0 and interface.noise_lb <= 0) or interface.hum_hz <= 0:
        return 1
    return max(1, int(round(interface.update_hz / interface.hum_hz)))


def detection_threshold_lb(p: ParameterSet, interface: RigInterface) -> float:
    """Peak-to-peak force above which a post-contact oscillation counts, lbf.

    The larger of :data:`~hydroservo.analysis.limitcycle.SETTLED_ADC_COUNTS` A/D counts and
    :data:`DA_STEP_FRACTION` of the force of one D/A step, plus what noise and hum alone
    would leave: the detector sees the force averaged over one hum period
    (:func:`hum_window`), so :data:`NOISE_SIGMAS` standard deviations of the averaged noise
    and :data:`HUM_RESIDUE_AVERAGED` of the hum amplitude (:data:`HUM_RESIDUE_RAW` when
    nothing is averaged).
    """
    step = static_contact_stiffness(p) * interface.rad_per_count
    n = hum_window(interface)
    return (max(SETTLED_ADC_COUNTS * interface.lb_per_count, DA_STEP_FRACTION * step)
            + NOISE_SIGMAS * interface.noise_lb / math.sqrt(n)
            + (HUM_RESIDUE_AVERAGED if n > 1 else HUM_RESIDUE_RAW) * interface.hum_lb)


def calibration_stiffness_interval(interface: RigInterface) -> tuple[float, float]:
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
        realised = shift_for_fg(fg, interface).realised
        edge = RULE_THRESHOLD_LSB / delta_thF_lsb(realised, 1.0, interface)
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
    lo_k, hi_k = calibration_stiffness_interval(interface)
    servo = servo_params(p)
    return zh_for_stiffness(servo, hi_k), zh_for_stiffness(servo, lo_k)


def interface_summary(interface: RigInterface, p: ParameterSet,
                      forces_lb: tuple[float, ...] | None = None,
                      barrier_rad: float | None = None) -> dict[str, object]:
    """The physical quantities an interface implies, for the report.

    Parameters
    ----------
    interface : RigInterface
        Its update rate, scales and shifts.
    p : ParameterSet
        The servo (for the static contact stiffness and the droop).
    forces_lb : tuple of float, optional
        Forces at which to report the droop lead (and the headroom against LIMITC); default
        the calibration runs' steady forces (:func:`calibration_forces_lb`).
    barrier_rad : float, optional
        Barrier angle for the force reachable inside LIMITC and the headroom; None (no
        barrier) leaves those out.

    Returns
    -------
    dict
        Plain numbers (JSON-able).
    """
    hz = interface.update_hz
    forces = calibration_forces_lb() if forces_lb is None else tuple(forces_lb)
    k_static = static_contact_stiffness(p)
    limit = limitc_rad(interface)
    unit = rate_per_comrat(interface)
    out: dict[str, object] = {
        "update_hz": hz,
        "rate_per_comrat_rad_s": unit,
        "rate_limit_rad_s": LIMITR_COUNTS * unit,
        "rad_per_upcom": interface.rad_per_upcom,
        "rad_per_da_step": interface.rad_per_count,
        "lb_per_force_count": interface.lb_per_count,
        "adc_full_scale_lb": interface.adc_full_scale_lb,
        "limitc_rad": limit,
        "fg_per_shift": {int(s): physical_fg(interface, s) for s in range(0, 8)},
        "static_contact_stiffness_lb_rad": k_static,
        "force_per_da_step_lb": k_static * interface.rad_per_count,
        "delta_thF_lsb_per_fg": k_static * interface.rad_per_count / unit,
    }
    out["droop_lead_rad"] = {float(f): droop_lead_rad(p, f) for f in forces}
    if barrier_rad is not None:
        out["barrier_rad"] = barrier_rad
        out["max_force_inside_limitc_lb"] = max(limit - barrier_rad, 0.0) * k_static
        out["headroom_rad"] = {float(f): limit - barrier_rad - f / k_static for f in forces}
    return out
