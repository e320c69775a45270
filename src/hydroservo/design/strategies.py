"""The thesis's gross-motion strategies as parameter sets of the one servo, and their rules.

Pure position feedback, position + rate (tach), position + rate through the lead/lag (the
rig), position + rate + load-pressure feedback; what ``gross-strategies`` measures of them
(:func:`evaluate_strategy`, :func:`leadlag_vs_pressure`); and the tachometer-quality design
and its sweep (:func:`tach_design`, :func:`tach_sweep`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

# scipy loads its submodules when first read (scipy.optimize.brentq): importing the
# package alone costs nothing here (docs/sweeps.md).
import scipy

from ..analysis import poles as pl
from ..analysis import rootlocus as rl
from ..analysis.poles import hydraulic_poles, min_damping, stability_degree
from ..analysis.response import position_response, step_metrics
from ..analysis.statics import droop_rad_per_lb
from ..errors import UnstableDesignError
from ..lazy import lazy_import
from ..model import loops
from ..model.control_laws import position_controller, rate_feedback
from ..model.plant import actuator, servovalve
from ..params import ParameterSet
from ..sim import scenarios
from ..sim.simulate import simulate
from . import rules

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")

#: Frequencies of the strategies' and the tachometer study's responses, Hz.
STRATEGY_F_HZ = np.logspace(-1, np.log10(50.0), 500)
TACH_F_HZ = np.logspace(-1, 2, 600)

#: The strategies of ``gross-strategies``, in the thesis's order, and their labels.
STRATEGIES = ("position", "rate", "leadlag", "pressure")
STRATEGY_LABELS = {
    "position": "(a) position only",
    "rate": "(b) position + rate (tach lag only)",
    "leadlag": "(c) position + rate through the lead/lag (rig)",
    "pressure": "(d) position + rate + load pressure",
}
#: The rate feedback path of each strategy (the ``rate`` argument of :func:`strategy_params`).
STRATEGY_RATE = {"position": "none", "rate": "tach", "leadlag": "leadlag", "pressure": "tach"}
POPEYE_BANDWIDTH_HZ = 10.0
"""The POPEYE arm's fine-motion bandwidth goal, Hz: the target ``tach-quality`` reports.

A performance goal from the specification, not a property of the rig, so it is not in the
parameter set: the POPEYE arm's "Performance goals: fine-motion bandwidth 10 Hz" (thesis
Table 2-1; spec ``parameters.md``, section "POPEYE arm"), which the thesis's tachometer
comparison points the better tach at ("the bandwidth rise toward the 10 Hz POPEYE goal",
spec ``experiments.md``, "Comparisons the thesis draws").
"""

#: Relative tolerance within which two designs "perform about as well" (default setting).
AS_WELL_TOL = 0.2


def _tach_only_params(p: ParameterSet, TG: float) -> ParameterSet:
    """The rig's rate path set to the tachometer lag alone: iv = TG wF/(s + wF) th'.

    The rig's rate path (:func:`hydroservo.model.control_laws.rate_feedback`) is
    wF/(s+wF) (wG/wD)(s+wD)/(s+wG). With wD = wF its zero cancels the first lag exactly
    (the ``iL`` term of ``iv'`` has the factor 1 - wF/wD = 0, so ``iL`` is a decoupled
    mode, unobservable in ``iv``), and the path is wG/(s+wG): setting wG to the tach's wF
    gives TG wF/(s+wF), the tach lag alone. The decoupled lag is put at wF/2 (< wG, as the
    parameter rules require); it is a closed-loop pole at -wF/2 at every gain and affects
    no signal.

    This is the only realisation of the tach-only path: the design loops and the engine
    both use it (through :func:`strategy_params`).

    Parameters
    ----------
    p : ParameterSet
        Its ``wF`` is the tach lag, rad/s.
    TG : float
        Rate gain, mA s/rad.

    Returns
    -------
    ParameterSet
    """
    return p.replace(wF=0.5 * p.wF, wD=0.5 * p.wF, wG=p.wF, TG=TG)


def strategy_params(p: ParameterSet, rate: str, TG: float, PG: float = 0.0, PF: float = 0.0
                    ) -> ParameterSet:
    """The parameter set whose analog servo is a gross-motion strategy.

    The FG1 force path is left out (``FG1 = 0``: gross motion, thesis Figure 3-4); the
    valve current is i = PG (thc - th) - iv - PF dP
    (:func:`hydroservo.model.control_laws.position_controller`).

    Parameters
    ----------
    p : ParameterSet
        The rig's set (plant, tach lag ``wF``, lead/lag ``wD``, ``wG``).
    rate : {"none", "tach", "leadlag"}
        No rate feedback (TG = 0), the tach lag alone (:func:`_tach_only_params`), or the
        rig's tach lag and lead/lag.
    TG, PG, PF : float
        Rate (mA s/rad), position (mA/rad) and load-pressure (mA/psi) gains. ``TG`` is
        ignored with ``rate="none"``.

    Returns
    -------
    ParameterSet
        Its :func:`hydroservo.model.loops.servo_loop` is the strategy's closed loop, its
        :func:`hydroservo.model.loops.position_loop_open` (at PG = 1) the loop of the PG rule, and
        the engine runs it.
    """
    base = p.replace(PG=PG, PF=PF, FG1=0.0)
    if rate == "none":
        return base.replace(TG=0.0)
    if rate == "tach":
        return _tach_only_params(base, TG)
    if rate == "leadlag":
        return base.replace(TG=TG)
    raise ValueError(f"rate must be 'none', 'tach' or 'leadlag', not {rate!r}")


def strategy_loop(p: ParameterSet, rate: str, TG: float, PG: float, PF: float = 0.0
                  ) -> ct.StateSpace:
    """Closed gross-motion loop of a strategy in free space: the servo of its set.

    :func:`hydroservo.model.loops.servo_loop` of :func:`strategy_params` (free space: the sensor
    reads ``F_load``, a load on it).

    Parameters
    ----------
    p : ParameterSet
        The rig's set.
    rate : {"none", "tach", "leadlag"}
        The strategy's rate feedback path (:func:`strategy_params`).
    TG, PG, PF : float
        Rate (mA s/rad), position (mA/rad) and load-pressure (mA/psi) gains.

    Returns
    -------
    control.StateSpace
        Inputs ``thc`` (rad), ``thB`` (rad, no effect in free space), ``F_load`` (lbf);
        outputs ``th, th_dot, dP, F, i, xs, iv``.
    """
    return loops.servo_loop(strategy_params(p, rate, TG, PG, PF))


def tach_rate_loop_open(p: ParameterSet) -> ct.StateSpace:
    """Open rate loop through the tach lag alone, TG = 1 (strategy (b)), no pressure feedback.

    :func:`hydroservo.model.loops.rate_loop_open` of the tach-only set: hydraulics, servovalve,
    tach lag (the decoupled lag of :func:`_tach_only_params` removed: order 5, no zero).

    Parameters
    ----------
    p : ParameterSet
        The rig's set; its ``wF`` is the tach lag.

    Returns
    -------
    control.StateSpace
        The open loop th' -> iv at TG = 1.
    """
    return _without_unseen_lag(loops.rate_loop_open(strategy_params(p, "tach", 1.0)))


def pressure_loop_open(p: ParameterSet, TG: float) -> ct.StateSpace:
    """Open load-pressure loop u -> dP, PF = 1, with the tach rate loop closed at TG.

    i = u - iv (:func:`hydroservo.model.control_laws.position_controller` with PG = PF = FG1 = 0
    and ``u`` as its open-loop input); negative feedback u = -PF dP closes strategy (d)'s
    pressure loop. The hydraulics give dP/xs a zero at the origin (a held pressure needs
    no motion).

    Parameters
    ----------
    p : ParameterSet
        The rig's set.
    TG : float
        Rate gain through the tach lag, mA s/rad.

    Returns
    -------
    control.StateSpace
        The open loop u -> dP (PF = 1).
    """
    q = strategy_params(p, "tach", TG)
    blocks = [actuator(q), servovalve(q), rate_feedback(q),
              position_controller(q, PG=0.0, FG1=0.0, PF=0.0, extra="u")]
    return _without_unseen_lag(loops.connect(blocks, ["u"], ["dP"], "pressure_loop_open",
                                              ignore=["T_ext", "thc", "F"], drop=("th",)))


def strategy_position_loop_open(p: ParameterSet, rate: str, TG: float, PF: float = 0.0
                                ) -> ct.StateSpace:
    """Open position loop e -> th (PG = 1) with the strategy's inner loops closed.

    :func:`hydroservo.model.loops.position_loop_open` of :func:`strategy_params` (rate loop at
    TG, load-pressure feedback PF), without the lag state no signal sees.

    Parameters
    ----------
    p : ParameterSet
        The rig's set.
    rate : {"none", "tach", "leadlag"}
        The strategy's rate feedback path (:func:`strategy_params`).
    TG, PF : float
        Rate (mA s/rad) and load-pressure (mA/psi) gains.

    Returns
    -------
    control.StateSpace
        The open loop e -> th at PG = 1.
    """
    return _without_unseen_lag(loops.position_loop_open(strategy_params(p, rate, TG, PF=PF)))


def _without_unseen_lag(sys: ct.StateSpace) -> ct.StateSpace:
    """The open loop without the tach-lag state ``iL`` where no other signal depends on it.

    In the tach-only set (:func:`_tach_only_params`) and with TG = 0, ``iL`` is a decoupled
    mode: a pole of the open loop cancelled exactly by a zero, and a closed-loop pole at
    ``-wF`` of the set at every gain. Left in, the cancelled pair is not cancelled in the
    polynomials of a root locus, and the breakaway condition finds a meeting point there
    that no branch reaches. The servo the engine runs keeps the state (it changes no
    signal).
    """
    k = list(sys.state_labels).index("iL")
    A, C = np.asarray(sys.A), np.asarray(sys.C)
    others = [j for j in range(A.shape[0]) if j != k]
    if np.any(A[others, k] != 0) or np.any(C[:, k] != 0):
        return sys
    return loops.drop_states(sys, [sys], sys.input_labels, sys.output_labels, sys.name,
                        drop=("iL",))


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
        One of :data:`STRATEGIES`.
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
        Keyed by :data:`STRATEGIES`.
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
    """What ``gross-strategies`` measures of one strategy (:func:`evaluate_strategy`).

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
        :func:`design_strategies`.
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


def _has_breakaway(p: ParameterSet) -> bool:
    return len(rl.breakaway_points(loops.rate_loop_open(p))) > 0


def wD_limit(p: ParameterSet, rtol: float = 1e-6) -> float:
    """The lead zero "as far left as the tach lag allows": the largest wD with a breakaway.

    The rig's TG rule needs the hydraulic branches of the rate loop to meet on the real
    axis. As the lead zero wD moves left the two meeting points close up, merge and vanish:
    beyond that wD the rule has nothing to work with. This returns that limit (bisection
    in log wD, to ``rtol``, on the side where the breakaway exists), below the lag pole wG.
    In this model the closed-loop bandwidth with TG and PG by the rules rises with wD up to
    the limit, so the limit is also the bandwidth-maximising wD (``tach-quality`` checks the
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
