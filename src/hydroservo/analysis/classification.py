"""Limit cycle or not, per (rate, FG) setting of the digital rig: the setting's collisions
at barrier placements over one D/A step, summarised (:func:`classify_cases`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import UnstableDesignError
from ..params import ParameterSet
from .collisions import CollisionCase, placement_barriers, run_collisions
from .limitcycle import limit_cycle_verdict

__all__ = ["classify_case", "classify_cases"]


def classify_cases(p: ParameterSet, pairs: Sequence[tuple[float, float]], barrier_rad: float,
                   n_placements: int, duration_s: float, settle_fraction: float = 0.5
                   ) -> list[dict]:
    """Classify (rate, FG) cases, each at several barrier placements within one D/A step.

    The thesis: whether the arm limit-cycles "also depends on where, within an increment, the
    arm sits when it meets the barrier"; the rig's placements are unknown, so a case counts
    as limit-cycling by :func:`~.limitcycle.limit_cycle_verdict` (some placement hunts).
    Every placement of every case runs in one :func:`~.collisions.run_collisions`.

    Parameters
    ----------
    p : ParameterSet
        The servo and its interface.
    pairs : sequence of (float, float)
        The (rate rad/s, FG rad/(s lbf)) settings.
    barrier_rad : float
        The first barrier placement; the others follow it over one D/A step
        (:func:`~.collisions.placement_barriers`).
    n_placements : int
        Placements per setting.
    duration_s : float
        Simulated time per run.
    settle_fraction : float
        Share of the time in contact skipped as transient.

    Returns
    -------
    list of dict
        Per pair: ``limit_cycle`` (any placement), ``fraction`` (share of placements),
        ``amplitude_lb`` (largest), ``period_s`` (median of the cycling ones), the rule's
        ``delta_thF_lsb`` and ``rule``, the map's ``map_fraction``, ``fg_realised``,
        ``fg_shift``, ``comrat``, ``rate_realised``, ``diverged`` (any placement) and
        ``placements`` (each placement's metrics).
    """
    barriers = placement_barriers(barrier_rad, p.interface.rad_per_count, n_placements)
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
    """One (rate, FG) setting of :func:`classify_cases`.

    Returns
    -------
    dict
        As an item of :func:`classify_cases`.
    """
    return classify_cases(p, [(rate, FG)], barrier_rad, n_placements, duration_s,
                          settle_fraction)[0]
