"""Limit cycles from quantisation: a trace detector, the thesis's rule, a static map.

Three ways of deciding whether the arm limit-cycles against a barrier with the digital
controller:

:func:`detect_limit_cycle`
    From a simulated (or measured) force trace: after the contact transient, is there a
    sustained, periodic oscillation larger than the quantisation noise floor?
:func:`rule_predicts_limit_cycle`
    The thesis's analytic rule (its Section 4.3): one D/A step into the barrier changes the
    force-derived rate thF = FG F by ``dthF`` LSB of COMRAT; ``dthF >= 2`` may limit-cycle.
:func:`static_map_prediction`
    The quantisation map behind the rule, walked count by count: the arm creeps into the
    barrier one D/A count at a time while ``COMRAT - RFORCE > 0``; it settles if the first
    count with ``COMRAT - RFORCE <= 0`` leaves INTRAT inside FEEL's deadband window (0, and
    -1 because the hardware GSM takes the one's complement magnitude: with DEDBND = 0 the
    window is two LSB wide, ``-1 <= INTRAT <= 0``). Otherwise the next count overshoots the
    window and the integrator hunts between two D/A counts. Whether it does depends on where
    the barrier sits within a D/A step ("where, within an increment, the arm sits when it
    meets the barrier"): :func:`limit_cycle_fraction` averages over that placement. Two LSB
    of window is why the rule's threshold is 2: with ``dthF < 2`` some count always lands in
    the window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..interfaces import (
    LIMITC_UNITS,
    RigInterface,
    adc_count,
    physical_fg,
    rate_per_comrat,
    shift_for_fg,
    static_contact_stiffness,
)
from ..parameters import ParameterSet

#: dthF at or above which the thesis's rule says the arm may limit-cycle, LSB.
RULE_THRESHOLD_LSB = 2.0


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


def _upward_crossings(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Times where x crosses 0 upward (linear interpolation)."""
    s = np.signbit(x)
    k = np.flatnonzero(s[:-1] & ~s[1:])
    return t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])


def detect_limit_cycle(t, force, contact_time: float, settle_fraction: float = 0.5,
                       tol_lb: float = 0.15, position=None, min_cycles: int = 3
                       ) -> LimitCycle:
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
    tol_lb : float
        Peak-to-peak force below which the arm counts as settled, lbf. Tie it to the
        quantisation: 1.5 A/D counts, or a fraction of the force of one D/A step (the
        default 0.15 lbf is about two counts of the inferred A/D, a sixth of a D/A step).
    position : array_like, optional
        Arm angle, rad, for ``amplitude_rad``.
    min_cycles : int
        Upward crossings of the force through its window mean needed to call it periodic
        (the peak-to-peak test uses the linearly detrended force).

    Returns
    -------
    LimitCycle
    """
    t = np.asarray(t, dtype=float)
    force = np.asarray(force, dtype=float)
    if t.shape != force.shape or t.ndim != 1:
        raise ValueError("t and force must be 1-D arrays of the same length")
    if not 0.0 <= settle_fraction < 1.0:
        raise ValueError(f"settle_fraction = {settle_fraction} must lie in [0, 1)")
    nan = math.nan
    if not np.isfinite(contact_time) or contact_time >= t[-1]:
        return LimitCycle(False, 0.0, 0.0, nan, nan, float(force[-1]), tol_lb, False, nan)
    start = contact_time + settle_fraction * (t[-1] - contact_time)
    sel = t >= start
    if sel.sum() < 8:
        raise ValueError("too few samples after the transient to judge a limit cycle")
    tw, fw = t[sel], force[sel]
    # Detrend (a slow creep into the barrier is not an oscillation).
    coef = np.polyfit(tw - tw[0], fw, 1)
    x = fw - np.polyval(coef, tw - tw[0])
    pp = float(fw.max() - fw.min())
    pp_detrended = float(x.max() - x.min())
    half = len(x) // 2
    pp1, pp2 = float(np.ptp(x[:half])), float(np.ptp(x[half:]))
    decaying = pp1 > tol_lb and pp2 < 0.5 * pp1
    # Periodicity from the crossings of the raw force through its mean: an arm still
    # creeping into the barrier (a staircase, one D/A step after another) crosses it once,
    # however periodic its detrended steps look; a limit cycle goes back and forth.
    ups = _upward_crossings(tw, fw - fw.mean())
    period = float(np.mean(np.diff(ups))) if len(ups) >= 2 else nan
    # Sustained: the crossings spread over at least half the window (ringing after one step
    # of a creeping arm bunches them together).
    periodic = len(ups) >= min_cycles and (ups[-1] - ups[0]) >= 0.5 * (tw[-1] - tw[0])
    cycling = bool(pp_detrended > tol_lb and periodic and not decaying)
    amp_rad = nan
    if position is not None:
        pw = np.asarray(position, dtype=float)[sel]
        amp_rad = 0.5 * float(pw.max() - pw.min())
    creeping = bool(abs(coef[0]) * (tw[-1] - tw[0]) > tol_lb)
    return LimitCycle(cycling, 0.5 * pp, pp, amp_rad, period if cycling else nan,
                      float(fw.mean()), tol_lb, bool(decaying), float(start), creeping)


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


def delta_thF_lsb(FG: float, k_static: float, interface: RigInterface, update_hz: float
                  ) -> float:
    """Change of the force-derived rate for one D/A step into the barrier, COMRAT LSB.

    ``FG * K_static * rad_per_count / rate_per_comrat = FG K_static 4 2**shftp / update_hz``.
    """
    return FG * k_static * interface.rad_per_count / rate_per_comrat(interface, update_hz)


def rule_predicts_limit_cycle(p: ParameterSet, interface: RigInterface,
                              FG: float | None = None, update_hz: float | None = None
                              ) -> RulePrediction:
    """The thesis's analytic rule from the interface parameters.

    Parameters
    ----------
    p : ParameterSet
        The servo (static contact stiffness) and, by default, FG and the update rate.
    interface : RigInterface
        Its ``force_shift`` is replaced by the shift nearest to FG.
    FG : float, optional
        Requested force gain (default ``p.FG``); the rule uses the realised one.
    update_hz : float, optional
        Default ``p.update_hz``.

    Returns
    -------
    RulePrediction
        ``limit_cycle`` is ``delta_thF_lsb >= 2``.
    """
    hz = p.update_hz if update_hz is None else update_hz
    q = shift_for_fg(p.FG if FG is None else FG, interface, hz)
    k = static_contact_stiffness(p)
    d = delta_thF_lsb(q.realised, k, interface, hz)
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


def _adc_count(force_lb: float, interface: RigInterface) -> int:
    return adc_count(force_lb, interface.lb_per_count, interface.adc_offset_counts,
                     interface.adc_bits)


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
    q = interface.rad_per_count
    n_max = LIMITC_UNITS // 4
    shift = interface.force_shift
    for n in range(0, n_max + 1):
        force = max(k * (n * q - barrier_rad), 0.0)
        rforce = _adc_count(force, interface) >> shift
        intrat = comrat - rforce
        if intrat <= dedbnd:
            return MapPrediction(bool(intrat < -dedbnd - 1), n, int(rforce), int(intrat), False)
    return MapPrediction(False, n_max, int(rforce), int(intrat), True)


def limit_cycle_fraction(p: ParameterSet, interface: RigInterface, comrat: int,
                         barrier_rad: float, n_placements: int = 64, dedbnd: int = 0) -> float:
    """Share of barrier placements within one D/A step for which the map predicts hunting.

    Parameters
    ----------
    p, interface, comrat, barrier_rad, dedbnd
        As for :func:`static_map_prediction`; the barrier is moved over
        ``barrier_rad + [0, q)`` in ``n_placements`` steps.
    n_placements : int

    Returns
    -------
    float
        In [0, 1]. About ``max(0, 1 - 2 / dthF)`` for a window of two LSB.
    """
    k = static_contact_stiffness(p)
    q = interface.rad_per_count
    hits = [static_map_prediction(p, interface, comrat, barrier_rad + q * j / n_placements,
                                  dedbnd, k).limit_cycle for j in range(n_placements)]
    return float(np.mean(hits))


def realised_fg(p: ParameterSet, interface: RigInterface) -> float:
    """FG realised by the interface's own force shift at ``p.update_hz``."""
    return physical_fg(interface, p.update_hz)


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

