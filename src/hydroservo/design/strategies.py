"""The thesis's gross-motion strategies designed: each strategy's gains by a rule computed
from the model (:func:`design_strategies`), and the rules' pieces (the hydraulic branches'
gain, the PG rule where the damping target is out of reach, the bandwidth-best PF).

The strategies' loops are :mod:`hydroservo.model.strategy_loops`; what the strategies'
comparison measures of them, :mod:`hydroservo.design.strategy_evaluation`; the tachometer-quality
design and its sweep, :mod:`hydroservo.design.tach_quality`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

# scipy loads its submodules when first read (scipy.optimize.brentq): importing the
# package alone costs nothing here (docs/sweeps.md).
import scipy

from ..analysis import rootlocus as rl
from ..analysis.poles import hydraulic_poles, min_damping, stability_degree
from ..analysis.response import position_response
from ..analysis.statics import droop_rad_per_lb
from ..errors import UnstableDesignError
from ..lazy import lazy_import
from ..model import loops
from ..model.strategy_loops import (
    STRATEGY_RATE,
    pressure_loop_open,
    strategy_loop,
    strategy_params,
    strategy_position_loop_open,
    tach_rate_loop_open,
)
from ..params import ParameterSet
from . import rules

__all__ = ["STRATEGY_F_HZ", "StrategyDesign", "TachOwnRule", "design_strategies",
           "hydraulic_branch_gain", "hydraulic_branches", "hydraulic_pole_at",
           "pressure_gain_for_bandwidth", "strategy_position_gain", "tach_own_rule"]

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")

#: Frequencies of the strategies' responses, Hz.
STRATEGY_F_HZ = np.logspace(-1, np.log10(50.0), 500)


def hydraulic_branch_gain(name: str, L, p: ParameterSet) -> rules.GainChoice:
    """Gain placing the hydraulic pair as far from the imaginary axis as the inner loop allows.

    Where the hydraulic branches meet on the real axis, that is the breakaway gain (the
    thesis's TG rule; the smallest-gain meeting point, as
    :func:`hydroservo.design.rules.rate_gain`). Where they never meet, the gain that
    maximises the decay rate ``-Re`` of the slower of the two branches leaving the
    hydraulic poles (0 if every gain slows it).

    Parameters
    ----------
    name : str
        The gain's name (``"TG"``, ``"PF"``), for the choice and the messages.
    L : control.LTI
        The open loop the gain closes (gain 1), whose poles include the hydraulic pair.
    p : ParameterSet
        The set whose hydraulic poles (:func:`hydroservo.analysis.poles.hydraulic_poles`)
        mark the branches.

    Returns
    -------
    hydroservo.design.rules.GainChoice

    Raises
    ------
    UnstableDesignError
        With no breakaway, if the decay rate rises over the whole root locus.
    """
    points = rl.breakaway_points(L)
    if len(points):
        k = int(np.argmin(points["gain"]))
        s = float(points["s"][k])
        gain = rl.breakaway_gain(L, near=s)
        return rules.GainChoice(name, float(gain), "breakaway: the hydraulic poles meet on "
                                 f"the real axis at s = {s:.4g} rad/s", L,
                                 rl.closed_loop_poles(L, gain))
    data = rl.root_locus_data(L)
    branches = hydraulic_branches(data, p)
    decay = np.min(-data.loci[:, branches].real, axis=1)  # the slower of the two
    i = int(np.argmax(decay))
    if i == 0:
        gain = 0.0
        rule = "no breakaway, and the hydraulic poles' decay rate falls with every gain > 0"
    elif i == data.gains.size - 1:
        raise UnstableDesignError(f"the {name} rule fails: no breakaway, and the hydraulic "
                                  "poles' decay rate rises over the whole root locus")
    else:
        lo, hi = np.log(max(data.gains[i - 1], 1e-300)), np.log(data.gains[i + 1])
        near = data.loci[i, branches]

        def slower(x):
            poles = rl.closed_loop_poles(L, math.exp(x))
            return max(float(poles[np.argmin(np.abs(poles - z))].real) for z in near)

        gain = math.exp(scipy.optimize.minimize_scalar(
            slower, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10}).x)
        rule = "no breakaway; the gain maximising the hydraulic poles' decay rate"
    return rules.GainChoice(name, float(gain), rule, L, rl.closed_loop_poles(L, gain))


def hydraulic_branches(data: rl.RootLocusData, p: ParameterSet) -> list[int]:
    """Indices of the two root-locus branches that start at the hydraulic poles.

    Parameters
    ----------
    data : hydroservo.analysis.rootlocus.RootLocusData
        A root locus whose first row is at gain 0 (the open-loop poles).
    p : ParameterSet
        The set whose hydraulic poles the branches start at.

    Returns
    -------
    list of int
        Column indices into ``data.loci``: the branch nearest the first hydraulic pole,
        then the other branch nearest the second.
    """
    row = data.loci[0]
    first = int(np.argmin(np.abs(row - hydraulic_poles(p)[0])))
    rest = np.abs(row - hydraulic_poles(p)[1])
    rest[first] = np.inf
    return [first, int(np.argmin(rest))]


def strategy_position_gain(L, zeta: float = rules.PG_TARGET_ZETA) -> rules.GainChoice:
    """PG by the rig's rule where reachable, else by the largest stability degree.

    1. The PG giving the dominant closed-loop poles the damping ratio ``zeta``
       (:func:`hydroservo.analysis.rootlocus.gain_for_damping`, the rule of
       :func:`hydroservo.design.rules.position_gain`).
    2. If no PG reaches it (the lightly damped hydraulic pair takes over dominance before
       the pole from the origin pairs with anything): the PG maximising the decay rate of
       the slowest closed-loop mode (:func:`stability_degree`). There the real pole from
       the origin and the hydraulic pair decay equally fast: it is the largest PG at which
       the dominant pole is still the real one. ("Maximise the dominant damping" is no rule
       here: the damping is 1 at every PG below that point.)

    Parameters
    ----------
    L : control.LTI
        Open position loop e -> th (PG = 1).
    zeta : float
        Target dominant damping ratio.

    Returns
    -------
    hydroservo.design.rules.GainChoice
    """
    try:
        pg = rl.gain_for_damping(L, zeta, gain_range=rules.PG_SEARCH_RANGE)
    except ValueError:
        pg = None
    if pg is not None:
        rule = f"dominant damping ratio {zeta}"
    else:
        k_max = rl.max_stable_gain(L, gain_range=rules.PG_SEARCH_RANGE)
        top = k_max if np.isfinite(k_max) else rules.PG_SEARCH_RANGE[1]
        grid = np.geomspace(rules.PG_SEARCH_RANGE[0], top, 400)[:-1]
        sigma = np.array([stability_degree(rl.closed_loop_poles(L, k)) for k in grid])
        i = int(np.argmax(sigma))
        if i in (0, grid.size - 1):
            raise UnstableDesignError("the stability degree has no interior maximum in PG "
                                      f"{grid[0]:.3g} to {grid[-1]:.3g}: PG rule fails")
        res = scipy.optimize.minimize_scalar(
            lambda x: -stability_degree(rl.closed_loop_poles(L, math.exp(x))),
            bounds=(math.log(grid[i - 1]), math.log(grid[i + 1])), method="bounded",
            options={"xatol": 1e-10})
        pg = math.exp(res.x)
        rule = (f"dominant damping {zeta} unreachable; PG maximising the slowest mode's "
                "decay rate")
    return rules.GainChoice("PG", float(pg), rule, L, rl.closed_loop_poles(L, pg))


@dataclass(frozen=True)
class StrategyDesign:
    """One gross-motion strategy with its gains, the rules that chose them and its loops.

    Attributes
    ----------
    key : str
        One of :data:`hydroservo.model.strategy_loops.STRATEGIES`.
    rate : {"none", "tach", "leadlag"}
        Its rate feedback path.
    TG, PG, PF : float
        Rate (mA s/rad), position (mA/rad), load-pressure (mA/psi) gains.
    rules : dict of str to str
        Gain name -> the rule, in words.
    PG_choice : hydroservo.design.rules.GainChoice
        The PG rule's open loop (:func:`strategy_position_loop_open`) and closed-loop poles.
    engine_params : ParameterSet
        :func:`strategy_params` at these gains: the set whose analog servo
        (:func:`hydroservo.model.loops.servo_loop`, and the engine's ``"servo"`` model) is the
        strategy.
    """

    key: str
    rate: str
    TG: float
    PG: float
    PF: float
    rules: dict
    PG_choice: rules.GainChoice
    engine_params: ParameterSet

    @property
    def poles(self) -> np.ndarray:
        """Closed-loop poles, rad/s."""
        return self.PG_choice.closed_loop_poles

    @property
    def closed_loop(self) -> ct.StateSpace:
        """The closed loop in free space, :func:`hydroservo.model.loops.servo_loop` of the set."""
        return loops.servo_loop(self.engine_params)


def design_strategies(p: ParameterSet, zeta: float = rules.PG_TARGET_ZETA,
                      rig: rules.GrossDesign | None = None, PF: float | None = None
                      ) -> dict[str, StrategyDesign]:
    """The four strategies, each with its gains chosen by a rule computed from the model.

    Rules:

    ``TG``  (c), the rig: :func:`hydroservo.design.rules.gross_design` (breakaway of the hydraulic
            poles in the rate loop with the lead/lag). (b) and (d) use the *same* TG, so that
            (b), (c) and (d) differ only in how the hydraulics are compensated (none, lead
            on the rate signal, load-pressure feedback): the thesis's question. The rule on
            (b)'s own rate loop is no alternative: for the nominal rig, through the tach lag
            alone the hydraulic branches never meet on the real axis and move right with
            every TG > 0, so the decay-rate fallback of the breakaway rule gives TG = 0 and
            (b) would be (a) (:func:`tach_rate_loop_open`; the experiment reports the rule's
            value as ``TG_rate_own_loop_rule``). (a): TG = 0.
    ``PF``  (d): the breakaway rule on the hydraulic poles of the pressure loop
            (:func:`pressure_loop_open`, tach rate loop closed at TG), where they meet on
            the real axis; else the PF maximising their decay rate. It is the criterion the
            rig's TG rule applies to the lead/lag, so (c) and (d) are designed alike.
            (a) to (c): PF = 0.
    ``PG``  every strategy: dominant damping ``zeta`` where reachable, else the PG of the
            largest stability degree (:func:`strategy_position_gain`); (c) by
            :func:`hydroservo.design.rules.position_gain`, which is the first half of that rule.

    Parameters
    ----------
    p : ParameterSet
        The rig's set; its ``PF`` and ``FG1`` are not used (each strategy sets its own PF,
        and gross motion leaves the FG1 force path out).
    zeta : float
        Target dominant damping of the PG rule.
    rig : hydroservo.design.rules.GrossDesign, optional
        The rig's design (c), e.g. with gains the user gave; default
        ``rules.gross_design(p.replace(PF=0), zeta)``.
    PF : float, optional
        (d)'s load-pressure gain, mA/psi, instead of its rule.

    Returns
    -------
    dict of str to StrategyDesign
        Keyed by :data:`hydroservo.model.strategy_loops.STRATEGIES`.
    """
    rig = rules.gross_design(p.replace(PF=0.0), zeta) if rig is None else rig
    tg = rig.TG.value
    out = {}

    def add(key, TG, PF, rules, pg=None):
        rate = STRATEGY_RATE[key]
        if pg is None:
            pg = strategy_position_gain(strategy_position_loop_open(p, rate, TG, PF), zeta)
        out[key] = StrategyDesign(key, rate, TG, pg.value, PF, {**rules, "PG": pg.rule}, pg,
                                  strategy_params(p, rate, TG, pg.value, PF))

    add("position", 0.0, 0.0, {"TG": "no rate feedback"})
    add("rate", tg, 0.0, {"TG": "the rig's TG (c), lead/lag removed"})
    add("leadlag", tg, 0.0, {"TG": f"breakaway: {rig.TG.rule}" if rig.TG.rule != "given"
                             else "given"}, rig.PG)
    if PF is None:
        pf = hydraulic_branch_gain("PF", pressure_loop_open(p, tg), p)
        pf_value, pf_rule = pf.value, pf.rule
    else:
        pf_value, pf_rule = float(PF), "given"
    add("pressure", tg, pf_value, {"TG": "the rig's TG (c), lead/lag removed", "PF": pf_rule})
    return out


def pressure_gain_for_bandwidth(p: ParameterSet, TG: float,
                                zeta: float = rules.PG_TARGET_ZETA) -> dict:
    """The PF that gives strategy (d) its largest bandwidth at dominant damping ``zeta``.

    A check on the PF rule of :func:`design_strategies`. For each PF, PG gives the dominant
    poles the damping ``zeta`` (as the rig's design (c) has); PF where no PG does are
    skipped, so that every design compared is damped alike (below that range the PG
    fallback gives lightly damped, faster designs that are not comparable). PF = 0 and 60
    log-spaced PF from 1e-5 to 1e-2 mA/psi; the best is refined between its neighbours.

    Parameters
    ----------
    p : ParameterSet
    TG : float
        Rate gain through the tach lag, mA s/rad.
    zeta : float
        Dominant damping ratio of every design compared.

    Returns
    -------
    dict
        ``PF`` (mA/psi), ``PG`` (mA/rad), ``bandwidth_hz``, ``droop_rad_per_lb``; NaN
        values if no PF in the range reaches ``zeta``.
    """
    def evaluate(pf):
        L = strategy_position_loop_open(p, "tach", TG, pf)
        try:
            pg = rl.gain_for_damping(L, zeta, gain_range=rules.PG_SEARCH_RANGE)
        except ValueError:
            return None
        sys = strategy_loop(p, "tach", TG, pg, pf)
        if min_damping(sys.poles()) <= 0:
            return None
        bw = position_response(sys, STRATEGY_F_HZ)[2]["bandwidth_hz"]
        return {"PF": float(pf), "PG": float(pg), "bandwidth_hz": bw,
                "droop_rad_per_lb": droop_rad_per_lb(sys)} if np.isfinite(bw) else None

    grid = np.concatenate([[0.0], np.geomspace(1e-5, 1e-2, 60)])
    runs = [evaluate(pf) for pf in grid]
    bws = np.array([r["bandwidth_hz"] if r else -np.inf for r in runs])
    i = int(np.argmax(bws))
    if not np.isfinite(bws[i]):
        return dict.fromkeys(("PF", "PG", "bandwidth_hz", "droop_rad_per_lb"), math.nan)
    best = runs[i]
    lo = grid[i - 1] if i > 1 and runs[i - 1] else grid[i]  # not across PF = 0
    hi = grid[i + 1] if i + 1 < grid.size and runs[i + 1] else grid[i]
    if hi > lo > 0:
        res = scipy.optimize.minimize_scalar(
            lambda x: -((evaluate(math.exp(x)) or {}).get("bandwidth_hz", 0.0)),
            bounds=(math.log(lo), math.log(hi)), method="bounded", options={"xatol": 1e-4})
        refined = evaluate(math.exp(res.x))
        if refined and refined["bandwidth_hz"] > best["bandwidth_hz"]:
            best = refined
    return best


def hydraulic_pole_at(L, p: ParameterSet, gain: float) -> complex:
    """The slower closed-loop pole of the hydraulic branches of ``L`` at ``gain``.

    Followed along the root locus from gain 0 (200 log-spaced gains from 1e-4 to
    ``gain``), so that the pole is the one on a hydraulic branch.

    Parameters
    ----------
    L : control.LTI
        Open loop (gain 1) whose poles include the hydraulic pair.
    p : ParameterSet
        The set whose hydraulic poles mark the branches (:func:`hydraulic_branches`).
    gain : float
        Loop gain, > 1e-4.

    Returns
    -------
    complex
        The branch end with the larger real part, rad/s (the upper one of a pair).
    """
    data = rl.root_locus_data(L, gains=[0.0, *np.geomspace(1e-4, gain, 200)])
    ends = data.loci[-1, hydraulic_branches(data, p)]
    return complex(ends[np.argmax(ends.real)])  # the slower one (upper one of a pair)


class TachOwnRule(NamedTuple):
    """The hydraulic-pole rule on strategy (b)'s own rate loop (:func:`tach_own_rule`).

    Attributes
    ----------
    choice : hydroservo.design.rules.GainChoice
        :func:`hydraulic_branch_gain` of TG on :func:`tach_rate_loop_open`.
    hydraulic_pole : complex
        The slower hydraulic pole of that loop at the TG in use (:func:`hydraulic_pole_at`).
    open_hydraulic_re : float
        The larger real part of the open-loop hydraulic poles, rad/s.
    """

    choice: rules.GainChoice
    hydraulic_pole: complex
    open_hydraulic_re: float


def tach_own_rule(p: ParameterSet, TG: float) -> TachOwnRule:
    """What the TG rule of (c) would give on (b)'s rate loop (tach lag only), and at ``TG``.

    Parameters
    ----------
    p : ParameterSet
        The rig's set.
    TG : float
        The rate gain (b) uses, mA s/rad.

    Returns
    -------
    TachOwnRule
    """
    own = hydraulic_branch_gain("TG", tach_rate_loop_open(p), p)
    at_tg = hydraulic_pole_at(tach_rate_loop_open(p), p, TG)
    return TachOwnRule(own, at_tg, np.max(hydraulic_poles(p).real))
