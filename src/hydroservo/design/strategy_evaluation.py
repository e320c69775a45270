"""What the gross-motion strategies' comparison measures of the designed strategies: each
one's step, closed-loop frequency response, dominant poles and droop
(:func:`evaluate_strategy`), and the thesis's conclusion computed, lead on the rate signal
against pressure feedback (:func:`leadlag_vs_pressure`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis import poles as pl
from ..analysis.poles import min_damping, stability_degree
from ..analysis.response import position_response, step_metrics
from ..analysis.statics import droop_rad_per_lb
from ..errors import UnstableDesignError
from ..params import ParameterSet
from ..sim import scenarios
from ..sim.simulate import simulate
from . import rules
from .strategies import STRATEGY_F_HZ, StrategyDesign, pressure_gain_for_bandwidth

__all__ = ["AS_WELL_TOL", "LeadLagVsPressure", "StrategyResponse", "compare",
           "evaluate_strategy", "leadlag_vs_pressure", "strategy_step"]

#: Relative tolerance within which two designs "perform about as well" (default setting).
AS_WELL_TOL = 0.2


def compare(bandwidth_ratio: float, settling_ratio: float, tol: float = AS_WELL_TOL) -> str:
    """Verdict on design X against design Y from X/Y bandwidth and settling-time ratios.

    Parameters
    ----------
    bandwidth_ratio : float
        Bandwidth of X over that of Y (more is better).
    settling_ratio : float
        Settling time of X over that of Y (less is better); pass 1 to judge by bandwidth.
    tol : float
        Relative tolerance of "about as well".

    Returns
    -------
    str
        ``"about as well"`` when both ratios are within ``tol`` of 1; ``"better"`` when
        neither is worse by more than ``tol`` and one is better by more; ``"worse"`` when
        neither is better by more than ``tol`` and one is worse by more; ``"mixed"`` when
        one is better and the other worse by more than ``tol``; ``"undetermined"`` when a
        ratio is NaN (a response that did not settle within the record).

    Examples
    --------
    >>> compare(1.1, 0.95), compare(1.3, 1.0), compare(0.7, 1.1), compare(1.3, 1.5)
    ('about as well', 'better', 'worse', 'mixed')
    >>> compare(1.0, float("nan"))
    'undetermined'
    """
    if not (math.isfinite(bandwidth_ratio) and math.isfinite(settling_ratio)):
        return "undetermined"
    better = bandwidth_ratio > 1 + tol or settling_ratio < 1 - tol
    worse = bandwidth_ratio < 1 - tol or settling_ratio > 1 + tol
    if better and worse:
        return "mixed"
    return "better" if better else "worse" if worse else "about as well"


def strategy_step(s: StrategyDesign, amplitude_rad: float, t_end: float, dt: float
                  ) -> dict[str, np.ndarray]:
    """Linear step of the position command for a strategy (free space, no limits).

    :func:`hydroservo.sim.scenarios.step` of the strategy's parameter set
    (``s.engine_params``), simulated by exact transitions with the barrier out of reach.
    The engine's stability check is skipped (``allow_unstable=True``): it also checks the
    contact mode, which is unstable for (a) and never entered here; free-space stability
    is checked first.

    Parameters
    ----------
    s : StrategyDesign
    amplitude_rad : float
        Command step, rad.
    t_end, dt : float
        Duration and output step, s.

    Returns
    -------
    dict of str to np.ndarray
        ``t_s``, ``th_rad``, ``dP_psi``, ``i_mA``.

    Raises
    ------
    UnstableDesignError
        If the strategy's closed loop is unstable in free space.
    """
    if min_damping(s.poles) <= 0:
        raise UnstableDesignError(f"strategy {s.key} is unstable in free space at TG = "
                                  f"{s.TG:.4g}, PG = {s.PG:.4g}, PF = {s.PF:.4g}")
    sim = simulate(scenarios.step(s.engine_params, amplitude_rad, t_end, dt,
                                  allow_unstable=True))
    return {"t_s": sim.t, "th_rad": sim.state("th"), "dP_psi": sim.state("dP"),
            "i_mA": sim.output("i")}


@dataclass(frozen=True)
class StrategyResponse:
    """What the strategies' comparison measures of one strategy (:func:`evaluate_strategy`).

    Attributes
    ----------
    step : dict of str to np.ndarray
        The step of :func:`strategy_step`: ``t_s``, ``th_rad``, ``dP_psi``, ``i_mA``.
    step_metrics : dict
        :func:`hydroservo.analysis.response.step_metrics` of ``th_rad`` against the step.
    f_hz, mag, phase_rad : np.ndarray
        Closed-loop ``th/thc``: frequencies (Hz), amplitude ratio, unwrapped phase (rad).
    frequency_metrics : dict
        :func:`hydroservo.analysis.response.frequency_metrics` of it (NaN where absent).
    dominant_pole : complex
        The least damped of the slowest closed-loop poles
        (:func:`hydroservo.analysis.poles.slowest_poles`), rad/s.
    dominant_zeta, dominant_wn_rad_s : float
        Its damping ratio and natural frequency (rad/s).
    stability_degree_rad_s : float
        :func:`hydroservo.analysis.poles.stability_degree` of the closed-loop poles.
    peak_pressure_psi, peak_current_mA : float
        Largest ``|dP|`` and ``|i|`` of the step.
    droop_rad_per_lb : float
        :func:`hydroservo.analysis.statics.droop_rad_per_lb` of the closed loop.
    """

    step: dict
    step_metrics: dict
    f_hz: np.ndarray
    mag: np.ndarray
    phase_rad: np.ndarray
    frequency_metrics: dict
    dominant_pole: complex
    dominant_zeta: float
    dominant_wn_rad_s: float
    stability_degree_rad_s: float
    peak_pressure_psi: float
    peak_current_mA: float
    droop_rad_per_lb: float

    @property
    def mag_db(self) -> np.ndarray:
        """Amplitude ratio, dB."""
        return 20 * np.log10(self.mag)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase, degrees."""
        return np.degrees(self.phase_rad)


def evaluate_strategy(s: StrategyDesign, amplitude_rad: float, t_end: float, dt: float,
                      f_hz: np.ndarray = STRATEGY_F_HZ) -> StrategyResponse:
    """Step, closed-loop frequency response, dominant poles and droop of a strategy.

    Parameters
    ----------
    s : StrategyDesign
    amplitude_rad : float
        Command step, rad.
    t_end, dt : float
        Duration and output step of the step, s.
    f_hz : np.ndarray
        Frequencies of the response, Hz, increasing.

    Returns
    -------
    StrategyResponse
    """
    run = strategy_step(s, amplitude_rad, t_end, dt)
    sm = step_metrics(run["t_s"], run["th_rad"], final_value=amplitude_rad)
    mag, phase, fm = position_response(s.closed_loop, f_hz)
    dom = pl.slowest_poles(s.poles)
    lead = dom[int(np.argmin(pl.damping_ratio(dom)))]  # least damped of the slowest
    return StrategyResponse(
        step=run, step_metrics=sm, f_hz=f_hz, mag=mag, phase_rad=phase, frequency_metrics=fm,
        dominant_pole=complex(lead), dominant_zeta=float(pl.damping_ratio(lead)),
        dominant_wn_rad_s=float(pl.natural_frequency(lead)),
        stability_degree_rad_s=stability_degree(s.poles),
        peak_pressure_psi=float(np.max(np.abs(run["dP_psi"]))),
        peak_current_mA=float(np.max(np.abs(run["i_mA"]))),
        droop_rad_per_lb=droop_rad_per_lb(s.closed_loop))


@dataclass(frozen=True)
class LeadLagVsPressure:
    """Strategy (c), lead on the rate signal, against (d), pressure feedback.

    Attributes
    ----------
    bandwidth_ratio, settling_ratio : float
        (c) over (d): bandwidth, 2 % settling time.
    droop_ratio : float
        (d) over (c): droop under a load on the sensor.
    verdict : str
        :func:`compare` of the two ratios.
    best : dict
        :func:`pressure_gain_for_bandwidth`: (d) with its bandwidth-best PF.
    bandwidth_best_ratio : float
        (c)'s bandwidth over that of ``best``.
    droop_best_ratio : float
        ``best``'s droop over (c)'s.
    verdict_best : str
        :func:`compare` of ``bandwidth_best_ratio`` alone (settling ratio 1).
    """

    bandwidth_ratio: float
    settling_ratio: float
    droop_ratio: float
    verdict: str
    best: dict
    bandwidth_best_ratio: float
    droop_best_ratio: float
    verdict_best: str


def leadlag_vs_pressure(p: ParameterSet, designs: dict[str, StrategyDesign],
                        responses: dict[str, StrategyResponse],
                        zeta: float = rules.PG_TARGET_ZETA, tol: float = AS_WELL_TOL
                        ) -> LeadLagVsPressure:
    """The thesis's conclusion, computed: does (c) perform about as well as (d)?

    Parameters
    ----------
    p : ParameterSet
        The rig's set.
    designs : dict of str to StrategyDesign
        :func:`hydroservo.design.strategies.design_strategies`.
    responses : dict of str to StrategyResponse
        :func:`evaluate_strategy` of ``"leadlag"`` and ``"pressure"`` at least.
    zeta : float
        Dominant damping of the bandwidth-best (d) (:func:`pressure_gain_for_bandwidth`).
    tol : float
        Relative tolerance of "about as well" (:func:`compare`).

    Returns
    -------
    LeadLagVsPressure
    """
    c, d = responses["leadlag"], responses["pressure"]
    bw_ratio = c.frequency_metrics["bandwidth_hz"] / d.frequency_metrics["bandwidth_hz"]
    settle_ratio = c.step_metrics["settling_time_s"] / d.step_metrics["settling_time_s"]
    droop_ratio = d.droop_rad_per_lb / c.droop_rad_per_lb
    best = pressure_gain_for_bandwidth(p, designs["pressure"].TG, zeta)
    bw_best_ratio = c.frequency_metrics["bandwidth_hz"] / best["bandwidth_hz"]
    return LeadLagVsPressure(
        float(bw_ratio), float(settle_ratio), float(droop_ratio),
        compare(bw_ratio, settle_ratio, tol), best, float(bw_best_ratio),
        float(best["droop_rad_per_lb"] / c.droop_rad_per_lb),
        compare(bw_best_ratio, 1.0, tol))
