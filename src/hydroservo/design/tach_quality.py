"""The tachometer-quality study: the rig's loops re-designed for a
tachometer of each lag, the lead zero as far left as the lag allows (:func:`wD_limit`), and
the sweep over tach lags with its checks (:func:`tach_sweep`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# scipy loads its submodules when first read (scipy.optimize.brentq): importing the
# package alone costs nothing here (docs/sweeps.md).
import scipy

from ..analysis import poles as pl
from ..analysis import rootlocus as rl
from ..analysis.response import position_response
from ..errors import UnstableDesignError
from ..model import loops
from ..params import ParameterSet
from . import rules

__all__ = ["POPEYE_BANDWIDTH_HZ", "TACH_F_HZ", "TachSweep", "tach_design", "tach_sweep",
           "wD_limit", "wF_for_bandwidth"]

#: Frequencies of the tachometer study's responses, Hz.
TACH_F_HZ = np.logspace(-1, 2, 600)
POPEYE_BANDWIDTH_HZ = 10.0
"""The POPEYE arm's fine-motion bandwidth goal, Hz: the target the tachometer study reports.

A performance goal from the specification, not a property of the rig, so it is not in the
parameter set: the POPEYE arm's "Performance goals: fine-motion bandwidth 10 Hz" (thesis
Table 2-1; spec ``parameters.md``, section "POPEYE arm"), which the thesis's tachometer
comparison points the better tach at ("the bandwidth rise toward the 10 Hz POPEYE goal",
spec ``experiments.md``, "Comparisons the thesis draws").
"""


def _has_breakaway(p: ParameterSet) -> bool:
    return len(rl.breakaway_points(loops.rate_loop_open(p))) > 0


def wD_limit(p: ParameterSet, rtol: float = 1e-6) -> float:
    """The lead zero "as far left as the tach lag allows": the largest wD with a breakaway.

    The rig's TG rule needs the hydraulic branches of the rate loop to meet on the real
    axis. As the lead zero wD moves left the two meeting points close up, merge and vanish:
    beyond that wD the rule has nothing to work with. This returns that limit (bisection
    in log wD, to ``rtol``, on the side where the breakaway exists), below the lag pole wG.
    In this model the closed-loop bandwidth with TG and PG by the rules rises with wD up to
    the limit, so the limit is also the bandwidth-maximising wD (the tachometer study checks the
    limit against 0.95 of it at every wF; the tests scan wD at the rig's wF).

    Parameters
    ----------
    p : ParameterSet
        Uses the plant, ``wF`` and ``wG``; its ``wD`` is the first guess.
    rtol : float
        Relative tolerance of the limit.

    Returns
    -------
    float
        wD, rad/s.

    Raises
    ------
    UnstableDesignError
        If no wD down to 1e-6 wG gives a breakaway.
    """
    hi = p.wG * (1.0 - 1e-9)
    if _has_breakaway(p.replace(wD=hi)):
        return hi
    lo = min(p.wD, 0.5 * hi)
    while not _has_breakaway(p.replace(wD=lo)):
        hi, lo = lo, 0.5 * lo
        if lo < 1e-6 * p.wG:
            raise UnstableDesignError("the rate loop has no breakaway at any wD: no wD rule")
    while hi / lo - 1.0 > rtol:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if _has_breakaway(p.replace(wD=mid)) else (lo, mid)
    return lo


def tach_design(p: ParameterSet, wF: float, zeta: float = rules.PG_TARGET_ZETA,
                wD_fraction: float = 1.0) -> dict:
    """The rig's loops re-designed for a tachometer with lag ``wF``.

    wD = ``wD_fraction`` times :func:`wD_limit` (wG and the plant as in ``p``); TG by the
    breakaway rule and PG by dominant damping ``zeta``
    (:func:`hydroservo.design.rules.gross_design`); the closed-loop th/thc bandwidth and
    -90 deg frequency of :func:`hydroservo.model.loops.servo_loop`.

    Parameters
    ----------
    p : ParameterSet
    wF : float
        Tach lag, rad/s.
    zeta : float
        Target dominant damping of the PG rule.
    wD_fraction : float
        Fraction of the limit the lead zero is put at (1: at the limit).

    Returns
    -------
    dict
        ``wF_rad_s``, ``wD_limit_rad_s``, ``wD_rad_s``, ``TG``, ``PG``, ``bandwidth_hz``,
        ``phase90_hz``, ``dominant_zeta``, ``design`` (the GrossDesign).
    """
    q = p.replace(wF=float(wF))
    limit = wD_limit(q)
    q = q.replace(wD=wD_fraction * limit)
    g = rules.gross_design(q, zeta)
    _mag, _phase, fm = position_response(loops.servo_loop(g.params), TACH_F_HZ)
    return {"wF_rad_s": float(wF), "wD_limit_rad_s": limit, "wD_rad_s": q.wD,
            "TG": g.TG.value, "PG": g.PG.value, "bandwidth_hz": fm["bandwidth_hz"],
            "phase90_hz": fm["phase90_hz"],
            "dominant_zeta": float(pl.damping_ratio(g.dominant[0])), "design": g}


def wF_for_bandwidth(p: ParameterSet, wF_values, bandwidth_hz, goal_hz: float,
                     zeta: float = rules.PG_TARGET_ZETA, wD_fraction: float = 1.0) -> float:
    """The tach lag at which the re-designed loop's bandwidth reaches ``goal_hz``.

    Found by :func:`tach_design` (root in log wF, to 1e-5) between the first two swept
    values that straddle the goal.

    Parameters
    ----------
    p : ParameterSet
    wF_values : sequence of float
        The swept tach lags, rad/s, increasing.
    bandwidth_hz : sequence of float
        The bandwidth at each (:func:`tach_design`), Hz.
    goal_hz : float
        The bandwidth sought, Hz.
    zeta, wD_fraction : float
        As :func:`tach_design`.

    Returns
    -------
    float
        wF, rad/s; NaN if the goal is reached at the first value already, or nowhere.
    """
    bw = np.array(bandwidth_hz)
    up = np.nonzero((bw[:-1] < goal_hz) & (bw[1:] >= goal_hz))[0]
    if bw[0] >= goal_hz or not up.size:
        return math.nan
    k = int(up[0])
    return math.exp(scipy.optimize.brentq(
        lambda x: tach_design(p, math.exp(x), zeta, wD_fraction)["bandwidth_hz"] - goal_hz,
        math.log(wF_values[k]), math.log(wF_values[k + 1]), xtol=1e-5))


@dataclass(frozen=True)
class TachSweep:
    """The loops re-designed for each tach lag of a sweep (:func:`tach_sweep`).

    Attributes
    ----------
    rows : list of dict
        :func:`tach_design` at each wF, in the order swept.
    bandwidth_hz_below : list of float
        The bandwidth with wD at ``check_fraction`` of the rule's, at each wF.
    check_fraction : float
        That fraction of the rule's wD.
    goal_hz : float
        The bandwidth goal, Hz.
    wF_for_goal_rad_s : float
        :func:`wF_for_bandwidth` of the goal (NaN: not reached within the sweep).
    bandwidth_nondecreasing : bool
        The bandwidth does not fall from one wF to the next.
    bandwidth_rises_toward_wD_rule : bool
        At every wF the bandwidth at the rule's wD is at least that below it.
    wF_at_wG : list of float
        The wF at which the limit of :func:`wD_limit` is the lag pole wG itself.
    set_wD_fraction : float
        The set's wD as a fraction of the limit at the first wF.
    """

    rows: list
    bandwidth_hz_below: list
    check_fraction: float
    goal_hz: float
    wF_for_goal_rad_s: float
    bandwidth_nondecreasing: bool
    bandwidth_rises_toward_wD_rule: bool
    wF_at_wG: list
    set_wD_fraction: float

    def column(self, name: str) -> list:
        """One key of every row, in the order swept (``"bandwidth_hz"``, ``"TG"``, ...).

        Parameters
        ----------
        name : str
            A key of :func:`tach_design`'s rows.

        Returns
        -------
        list
        """
        return [r[name] for r in self.rows]


def tach_sweep(p: ParameterSet, wF_values, zeta: float = rules.PG_TARGET_ZETA,
               wD_fraction: float = 1.0, goal_hz: float = POPEYE_BANDWIDTH_HZ,
               check_fraction: float = 0.95) -> TachSweep:
    """:func:`tach_design` over tach lags, with the checks of the wD rule and the goal.

    Parameters
    ----------
    p : ParameterSet
    wF_values : sequence of float
        Tach lags, rad/s, increasing.
    zeta, wD_fraction : float
        As :func:`tach_design`.
    goal_hz : float
        The bandwidth goal (default the POPEYE goal), Hz.
    check_fraction : float
        The claim of the wD rule is checked against wD at this fraction of it.

    Returns
    -------
    TachSweep
    """
    rows = [tach_design(p, wF, zeta, wD_fraction) for wF in wF_values]
    # The claim of the wD rule, checked at every wF: the limit beats check_fraction of it.
    below = [tach_design(p, wF, zeta, check_fraction * wD_fraction)["bandwidth_hz"]
             for wF in wF_values]
    bw = [r["bandwidth_hz"] for r in rows]
    return TachSweep(
        rows=rows, bandwidth_hz_below=below, check_fraction=check_fraction, goal_hz=goal_hz,
        wF_for_goal_rad_s=wF_for_bandwidth(p, wF_values, bw, goal_hz, zeta, wD_fraction),
        bandwidth_nondecreasing=bool(np.all(np.diff(np.array(bw)) >= 0)),
        bandwidth_rises_toward_wD_rule=bool(all(
            b <= r["bandwidth_hz"] for b, r in zip(below, rows, strict=True))),
        wF_at_wG=[r["wF_rad_s"] for r in rows if r["wD_limit_rad_s"] >= p.wG * (1 - 1e-6)],
        set_wD_fraction=p.wD / rows[0]["wD_limit_rad_s"])
