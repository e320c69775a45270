"""The limit-cycle map of the digital rig: collisions over COMRAT words x force shifts,
beside the calibration runs A-E, with the rule's and the static map's predictions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..computer.scaling import CALIBRATION_RUNS, comrat_for_rate, physical_fg, rate_per_comrat
from ..errors import SettingError
from ..params import ParameterSet
from ..sim.scenarios import servo_params
from .classification import classify_cases
from .limitcycle import (
    RULE_THRESHOLD_LSB,
    calibration_stiffness_interval,
    calibration_zh_interval,
    delta_thF_lsb,
)
from .statics import static_contact_stiffness

__all__ = ["LimitCycleMap", "limit_cycle_map", "map_grid"]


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
