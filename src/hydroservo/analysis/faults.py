"""The fault campaign: every fault in contact and in free motion, with and without the
safety layer, as one batch through the engine; each case judged safe or not.

``docs/safety.md`` explains the faults, how each is modelled and what "safe" means.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, UnstableDesignError
from ..params import ParameterSet
from ..sim.batch import simulate_batch
from ..sim.campaign import SITUATIONS, CampaignSetup, campaign_protection, fault_scenario
from ..sim.faults import FAULTS
from .sampled import software_loop_closed, spectral_radius

__all__ = ["CAMPAIGN_FAULTS", "CampaignCase", "fault_outcome", "run_fault_campaign"]

#: The faults of the campaign (every one but "none"); the barrier breaks away only in
#: contact (in free motion there is nothing to break).
CAMPAIGN_FAULTS = FAULTS[1:]

#: The signals each case records (force, rate, load pressure, valve current).
CAMPAIGN_SIGNALS = ("F", "th_dot", "dP", "i_da")


@dataclass(frozen=True)
class CampaignCase:
    """One row of the campaign: which fault, where, with what."""

    fault: str
    situation: str
    protected: bool
    pressure_limit: bool


def fault_outcome(t: np.ndarray, force_lb: np.ndarray, rate_rad_s: np.ndarray,
                  pressure_psi: np.ndarray, fault_s: float, rating_lb: float,
                  rest_rad_s: float) -> dict:
    """Peak force and pressure from the fault on, the time to a safe state, the verdict.

    A state is safe while the force is below ``rating_lb`` and the arm is at rest
    (``|rate| <= rest_rad_s``) or moving away from the barrier (``rate < 0``: the barrier
    lies at positive angles). The time to a safe state is from the fault to the first
    record from which every later record is safe; None when the run ends unsafe.

    Returns
    -------
    dict
        ``peak_force_lb``, ``peak_pressure_psi``, ``time_to_safe_s`` (None: never),
        ``final_state`` (``"at rest"``, ``"moving away"``, ``"moving on"``, with ``", in
        contact"`` or ``", over rating"``), ``safe``.
    """
    after = t >= fault_s - 1e-12
    f, v, dp, tt = force_lb[after], rate_rad_s[after], pressure_psi[after], t[after]
    ok = (f < rating_lb) & ((np.abs(v) <= rest_rad_s) | (v < 0.0))
    bad = np.flatnonzero(~ok)
    if bad.size == 0:
        time_to_safe = 0.0
    elif bad[-1] == len(ok) - 1:
        time_to_safe = None
    else:
        time_to_safe = round(float(tt[bad[-1] + 1] - fault_s), 9)  # records are on a grid
    v_end, f_end = float(v[-1]), float(f[-1])
    motion = ("at rest" if abs(v_end) <= rest_rad_s else "moving away" if v_end < 0
              else "moving on")
    where = ", over rating" if f_end >= rating_lb else ", in contact" if f_end > 0 else ""
    before = force_lb[~after]
    return {"peak_force_lb": float(np.max(f)), "peak_pressure_psi": float(np.max(np.abs(dp))),
            "time_to_safe_s": time_to_safe, "final_state": motion + where,
            "final_force_lb": f_end,
            "force_at_fault_lb": float(before[-1]) if before.size else 0.0,
            "safe": bool(time_to_safe is not None and np.max(f) < rating_lb)}


def campaign_cases(faults: Sequence[str] = CAMPAIGN_FAULTS,
                   pressure_limits: Sequence[bool] = (True, False)) -> list[CampaignCase]:
    """Every fault x situation x protection x pressure limit (the barrier in contact only)."""
    return [CampaignCase(f, s, prot, lim) for lim in pressure_limits for f in faults
            for s in SITUATIONS if not (f == "barrier breaks away" and s != "contact")
            for prot in (False, True)]


def run_fault_campaign(p: ParameterSet, setup: CampaignSetup | None = None,
                       cases: Sequence[CampaignCase] | None = None,
                       rest_rad_s: float = 0.005, record_every: int = 1,
                       keep_traces: bool = False) -> tuple[list[dict], dict]:
    """Run the campaign as one batch through the engine and judge every case.

    Parameters
    ----------
    p : ParameterSet
        The plant; ``pressure_limit`` cases off run it with ``pressure_limit_psi=None``
        (a case with the limit on needs the set to have one).
    setup : CampaignSetup, optional
    cases : sequence of CampaignCase, optional
        Default :func:`campaign_cases`.
    rest_rad_s : float
        The rate below which the arm is at rest, rad/s.
    record_every : int
        Record every n-th update.
    keep_traces : bool
        Also return each case's force, rate, pressure and valve current.

    Returns
    -------
    rows : list of dict
        One per case: ``fault``, ``situation``, ``protected``, ``pressure_limit``, the fault's
        time, and :func:`fault_outcome`'s keys.
    traces : dict
        ``{index: {"t_s": ..., "force_lb": ..., ...}}`` when ``keep_traces`` (else empty).
    """
    setup = CampaignSetup() if setup is None else setup
    cases = campaign_cases() if cases is None else list(cases)
    if any(c.pressure_limit for c in cases) and p.pressure_limit_psi is None:
        raise ParameterError("pressure_limit_psi", None, "the campaign's cases with the "
                             "pressure limit need the set to have one")
    radius = spectral_radius(software_loop_closed(p, setup.update_hz))
    if radius >= 1.0:
        raise UnstableDesignError(
            f"the loops in software are unstable at {setup.update_hz:g} updates/s with PG = "
            f"{p.PG:g} mA/rad and TG = {p.TG:g} mA s/rad (sampled-data spectral radius "
            f"{radius:.4g} >= 1): a campaign would only show the loop diverge")
    sets = {True: p, False: p.replace(pressure_limit_psi=None)}
    protection = {lim: campaign_protection(q, setup) for lim, q in sets.items()}
    scenarios = [fault_scenario(sets[c.pressure_limit], c.fault, c.situation, c.protected,
                                setup, protection[c.pressure_limit]) for c in cases]
    res = simulate_batch(scenarios, record=CAMPAIGN_SIGNALS, record_every=record_every,
                         on_divergence="raise")
    rating = scenarios[0].controller.safety.sensor_rating_lb
    rows, traces = [], {}
    for k, c in enumerate(cases):
        fault_s = setup.fault_s(c.situation)
        sig = {name: res.signals[name][k] for name in CAMPAIGN_SIGNALS}
        row = {"fault": c.fault, "situation": c.situation, "protected": c.protected,
               "pressure_limit": c.pressure_limit, "fault_s": fault_s}
        row.update(fault_outcome(res.t, sig["F"], sig["th_dot"], sig["dP"], fault_s, rating,
                                 rest_rad_s))
        rows.append(row)
        if keep_traces:
            traces[k] = {"t_s": res.t, "force_lb": sig["F"], "rate_rad_s": sig["th_dot"],
                         "pressure_psi": sig["dP"], "valve_mA": sig["i_da"]}
    return rows, traces
