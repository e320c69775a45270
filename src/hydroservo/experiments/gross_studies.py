"""Gross-motion comparisons the thesis draws (Sections 3.2 and 5.1), as named experiments.

``gross-strategies``
    The four gross-motion strategies the thesis simulated, each with its gains chosen by a
    rule computed from the model (see :func:`design_strategies`): step responses, closed-loop
    frequency responses, the static droop under a load, and the thesis's conclusion (lead on
    the rate signal performs about as well as pressure feedback) as a computed comparison.
``tach-quality``
    A better tachometer (higher tach lag ``wF``) lets the lead zero ``wD`` move left: the
    sweep re-chooses ``wD`` by a computed rule (:func:`wD_limit`), re-designs TG and PG by
    the standard rules, and reports the bandwidth against ``wF`` and the ``wF`` that reaches
    the POPEYE 10 Hz goal (:func:`tach_design`).

Every strategy is a parameter set of the one analog servo (:func:`strategy_params`): its
loops are those of :mod:`hydroservo.loops` (:func:`~hydroservo.loops.rate_loop_open`,
:func:`~hydroservo.loops.position_loop_open`, :func:`~hydroservo.loops.servo_loop`) at that
set, and the engine (:func:`hydroservo.engine.build_model` ``"servo"``) runs the same set,
so the loop a gain rule designs on is the loop that is simulated. The one loop
:mod:`hydroservo.loops` has no builder for, the open load-pressure loop of strategy (d)
(:func:`pressure_loop_open`), is wired from the same blocks of :mod:`hydroservo.plant` and
:mod:`hydroservo.control_laws`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
import scipy.optimize

from .. import design, loops
from ..analysis import metrics as response_metrics
from ..analysis import rootlocus as rl
from ..control_laws import position_controller, rate_feedback
from ..engine import build_model, simulate
from ..errors import SettingError, UnstableDesignError
from ..parameters import ParameterSet
from ..plant import NO_BARRIER_RAD, actuator, servovalve
from ..plots.bode import bode_plot
from ..plots.time import time_traces_plot
from .gross import _ZETA, _designed
from .registry import OVERRIDDEN_PARAMETERS, ExperimentResult, Setting, register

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
#: Frequencies of the closed-loop responses, Hz.
_F_STRATEGIES_HZ = np.logspace(-1, np.log10(50.0), 500)
_F_TACH_HZ = np.logspace(-1, 2, 600)
#: Relative tolerance of the group of slowest poles (equal decay rates at the PG optimum).
_DOMINANT_RTOL = 0.02


# ------------------------------------------------------------------------------ strategies as sets

def _tach_only_params(p: ParameterSet, TG: float) -> ParameterSet:
    """The rig's rate path set to the tachometer lag alone: iv = TG wF/(s + wF) th'.

    The rig's rate path (:func:`hydroservo.control_laws.rate_feedback`) is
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
    (:func:`hydroservo.control_laws.position_controller`).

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
        Its :func:`hydroservo.loops.servo_loop` is the strategy's closed loop, its
        :func:`hydroservo.loops.position_loop_open` (at PG = 1) the loop of the PG rule, and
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

    :func:`hydroservo.loops.servo_loop` of :func:`strategy_params` (free space: the sensor
    reads ``F_load``, a load on it).

    Returns
    -------
    control.StateSpace
        Inputs ``thc`` (rad), ``thB`` (rad, no effect in free space), ``F_load`` (lbf);
        outputs ``th, th_dot, dP, F, i, xs, iv``.
    """
    return loops.servo_loop(strategy_params(p, rate, TG, PG, PF))


def tach_rate_loop_open(p: ParameterSet) -> ct.StateSpace:
    """Open rate loop through the tach lag alone, TG = 1 (strategy (b)), no pressure feedback.

    :func:`hydroservo.loops.rate_loop_open` of the tach-only set: hydraulics, servovalve,
    tach lag (the decoupled lag of :func:`_tach_only_params` removed: order 5, no zero).
    """
    return _without_unseen_lag(loops.rate_loop_open(strategy_params(p, "tach", 1.0)))


def pressure_loop_open(p: ParameterSet, TG: float) -> ct.StateSpace:
    """Open load-pressure loop u -> dP, PF = 1, with the tach rate loop closed at TG.

    i = u - iv (:func:`hydroservo.control_laws.position_controller` with PG = PF = FG1 = 0
    and ``u`` as its open-loop input); negative feedback u = -PF dP closes strategy (d)'s
    pressure loop. The hydraulics give dP/xs a zero at the origin (a held pressure needs
    no motion).
    """
    q = strategy_params(p, "tach", TG)
    blocks = [actuator(q), servovalve(q), rate_feedback(q),
              position_controller(q, PG=0.0, FG1=0.0, PF=0.0, extra="u")]
    return _without_unseen_lag(loops._connect(blocks, ["u"], ["dP"], "pressure_loop_open",
                                              ignore=["T_ext", "thc", "F"], drop=("th",)))


def strategy_position_loop_open(p: ParameterSet, rate: str, TG: float, PF: float = 0.0
                                ) -> ct.StateSpace:
    """Open position loop e -> th (PG = 1) with the strategy's inner loops closed.

    :func:`hydroservo.loops.position_loop_open` of :func:`strategy_params` (rate loop at
    TG, load-pressure feedback PF), without the lag state no signal sees.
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
    return loops._clean(sys, [sys], sys.input_labels, sys.output_labels, sys.name,
                        drop=("iL",))


# ------------------------------------------------------------------------------ gain rules

def _hydraulic_branch_gain(name: str, L, p: ParameterSet) -> design.GainChoice:
    """Gain placing the hydraulic pair as far from the imaginary axis as the inner loop allows.

    Where the hydraulic branches meet on the real axis, that is the breakaway gain (the
    thesis's TG rule; the smallest-gain meeting point, as :func:`hydroservo.design.rate_gain`).
    Where they never meet, the gain that maximises the decay rate ``-Re`` of the slower of
    the two branches leaving the hydraulic poles (0 if every gain slows it).
    """
    points = rl.breakaway_points(L)
    if len(points):
        k = int(np.argmin(points["gain"]))
        s = float(points["s"][k])
        gain = rl.breakaway_gain(L, near=s)
        return design.GainChoice(name, float(gain), "breakaway: the hydraulic poles meet on "
                                 f"the real axis at s = {s:.4g} rad/s", L,
                                 rl.closed_loop_poles(L, gain))
    data = rl.root_locus_data(L)
    branches = _hydraulic_branches(data, p)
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
    return design.GainChoice(name, float(gain), rule, L, rl.closed_loop_poles(L, gain))


def _hydraulic_branches(data: rl.RootLocusData, p: ParameterSet) -> list[int]:
    """Indices of the two root-locus branches that start at the hydraulic poles."""
    row = data.loci[0]
    first = int(np.argmin(np.abs(row - design.hydraulic_poles(p)[0])))
    rest = np.abs(row - design.hydraulic_poles(p)[1])
    rest[first] = np.inf
    return [first, int(np.argmin(rest))]


def stability_degree(poles) -> float:
    """Decay rate of the slowest closed-loop mode, ``min(-Re p)``, rad/s (negative: unstable).

    Parameters
    ----------
    poles : array_like of complex
        Closed-loop poles, rad/s.

    Returns
    -------
    float

    Examples
    --------
    >>> stability_degree([-3 + 4j, -3 - 4j, -10])
    3.0
    """
    return float(-np.max(np.asarray(poles, dtype=complex).real))


def slowest_poles(poles, rtol: float = _DOMINANT_RTOL) -> np.ndarray:
    """The poles whose decay rate is within ``rtol`` of the slowest one (stable poles).

    At the stability-degree optimum of the PG rule a real pole and a complex pair decay
    equally fast; both belong to the dominant group. Elsewhere this is
    :func:`hydroservo.analysis.rootlocus.dominant_poles`.

    Parameters
    ----------
    poles : array_like of complex
        Poles, rad/s.
    rtol : float
        Relative tolerance on the decay rate.

    Returns
    -------
    ndarray of complex

    Examples
    --------
    >>> slowest_poles([-10.0, -10.1 + 5j, -10.1 - 5j, -50.0]).size
    3
    """
    p = np.asarray(poles, dtype=complex).reshape(-1)
    sigma = stability_degree(p)
    return p[-p.real <= sigma * (1.0 + rtol)]


def strategy_position_gain(L, zeta: float = design.PG_TARGET_ZETA) -> design.GainChoice:
    """PG by the rig's rule where reachable, else by the largest stability degree.

    1. The PG giving the dominant closed-loop poles the damping ratio ``zeta``
       (:func:`hydroservo.analysis.rootlocus.gain_for_damping`, the rule of
       :func:`hydroservo.design.position_gain`).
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
    hydroservo.design.GainChoice
    """
    try:
        pg = rl.gain_for_damping(L, zeta, gain_range=design.PG_SEARCH_RANGE)
    except ValueError:
        pg = None
    if pg is not None:
        rule = f"dominant damping ratio {zeta}"
    else:
        k_max = rl.max_stable_gain(L, gain_range=design.PG_SEARCH_RANGE)
        top = k_max if np.isfinite(k_max) else design.PG_SEARCH_RANGE[1]
        grid = np.geomspace(design.PG_SEARCH_RANGE[0], top, 400)[:-1]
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
    return design.GainChoice("PG", float(pg), rule, L, rl.closed_loop_poles(L, pg))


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
    PG_choice : hydroservo.design.GainChoice
        The PG rule's open loop (:func:`strategy_position_loop_open`) and closed-loop poles.
    engine_params : ParameterSet
        :func:`strategy_params` at these gains: the set whose analog servo
        (:func:`hydroservo.loops.servo_loop`, and the engine's ``"servo"`` model) is the
        strategy.
    """

    key: str
    rate: str
    TG: float
    PG: float
    PF: float
    rules: dict
    PG_choice: design.GainChoice
    engine_params: ParameterSet

    @property
    def poles(self) -> np.ndarray:
        """Closed-loop poles, rad/s."""
        return self.PG_choice.closed_loop_poles

    @property
    def closed_loop(self) -> ct.StateSpace:
        """The closed loop in free space, :func:`hydroservo.loops.servo_loop` of the set."""
        return loops.servo_loop(self.engine_params)


def design_strategies(p: ParameterSet, zeta: float = design.PG_TARGET_ZETA,
                      rig: design.GrossDesign | None = None, PF: float | None = None
                      ) -> dict[str, StrategyDesign]:
    """The four strategies, each with its gains chosen by a rule computed from the model.

    Rules:

    ``TG``  (c), the rig: :func:`hydroservo.design.gross_design` (breakaway of the hydraulic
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
            :func:`hydroservo.design.position_gain`, which is the first half of that rule.

    Parameters
    ----------
    p : ParameterSet
        The rig's set; its ``PF`` and ``FG1`` are not used (each strategy sets its own PF,
        and gross motion leaves the FG1 force path out).
    zeta : float
        Target dominant damping of the PG rule.
    rig : hydroservo.design.GrossDesign, optional
        The rig's design (c), e.g. with gains the user gave; default
        ``design.gross_design(p.replace(PF=0), zeta)``.
    PF : float, optional
        (d)'s load-pressure gain, mA/psi, instead of its rule.

    Returns
    -------
    dict of str to StrategyDesign
        Keyed by :data:`STRATEGIES`.
    """
    rig = design.gross_design(p.replace(PF=0.0), zeta) if rig is None else rig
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
        pf = _hydraulic_branch_gain("PF", pressure_loop_open(p, tg), p)
        pf_value, pf_rule = pf.value, pf.rule
    else:
        pf_value, pf_rule = float(PF), "given"
    add("pressure", tg, pf_value, {"TG": "the rig's TG (c), lead/lag removed", "PF": pf_rule})
    return out


# ------------------------------------------------------------------------------ responses

def strategy_step(s: StrategyDesign, amplitude_rad: float, t_end: float, dt: float):
    """Linear step of the position command for a strategy (free space, no limits).

    By the engine, as :func:`hydroservo.experiments.gross.step_response`: the analog servo
    of :func:`hydroservo.engine.build_model` with the strategy's parameter set
    (``s.engine_params``), exact transitions, the barrier out of reach.

    Parameters
    ----------
    s : StrategyDesign
    amplitude_rad : float
        Command step, rad.
    t_end, dt : float
        Duration and output step, s.

    Returns
    -------
    dict
        ``t_s``, ``th_rad``, ``dP_psi``, ``i_mA`` arrays.
    """
    if design.min_damping(s.poles) <= 0:
        raise UnstableDesignError(f"strategy {s.key} is unstable in free space at TG = "
                                  f"{s.TG:.4g}, PG = {s.PG:.4g}, PF = {s.PF:.4g}")
    # As gross.step_response, but the engine's stability check is skipped: it also checks
    # the contact mode, which is unstable for (a) and is never entered here (the barrier is
    # out of reach); free-space stability is checked above.
    q = s.engine_params.replace(pressure_limit_psi=None, current_limit_mA=None)
    model = build_model(q, "servo", allow_unstable=True)
    z0 = model.initial_z(inputs={"thc": amplitude_rad, "thB": NO_BARRIER_RAD})
    sim = simulate(model, t_end, dt, z0)
    return {"t_s": sim.t, "th_rad": sim.state("th"), "dP_psi": sim.state("dP"),
            "i_mA": sim.output("i")}


def _freq(sys, f_hz):
    _w, mag, phase = response_metrics.frequency_response(sys["th", "thc"], f_hz)
    fm = response_metrics.frequency_metrics(2 * np.pi * f_hz, mag, phase, errors="nan")
    return mag, phase, fm


def droop_rad_per_lb(sys: ct.StateSpace) -> float:
    """Static deflection of the servoed arm per lbf held at the sensor, rad/lbf (>= 0).

    The DC gain th/F_load of a closed loop of :func:`strategy_loop` (or
    :func:`hydroservo.loops.servo_loop`): leakage, and load pressure fed back against the
    valve, make the position servo give way under a load.
    """
    return float(abs(ct.dcgain(sys["th", "F_load"])))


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
                                zeta: float = design.PG_TARGET_ZETA) -> dict:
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
            pg = rl.gain_for_damping(L, zeta, gain_range=design.PG_SEARCH_RANGE)
        except ValueError:
            return None
        sys = strategy_loop(p, "tach", TG, pg, pf)
        if design.min_damping(sys.poles()) <= 0:
            return None
        bw = _freq(sys, _F_STRATEGIES_HZ)[2]["bandwidth_hz"]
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


# ------------------------------------------------------------------------------ gross-strategies

def run_gross_strategies(p: ParameterSet, settings: dict) -> ExperimentResult:
    """The four gross-motion strategies compared: step, frequency response, droop.

    Gains by the rules of :func:`design_strategies` (the rig's TG and PG as given with
    ``--set TG=... PG=...``, else by its rules; (d)'s PF as given with ``--set PF=...``,
    else by its rule). "Lead on the rate signal performs about as well as pressure
    feedback" is computed: (c)'s bandwidth is at least ``1 - as_well_tol`` times (d)'s and
    its 2 % settling time at most ``1 + as_well_tol`` times (d)'s.
    """
    zeta, tol = settings["zeta"], settings["as_well_tol"]
    given = settings.get(OVERRIDDEN_PARAMETERS, ())
    rig = _designed(p.replace(PF=0.0), settings)  # (c) has no pressure feedback
    designs = design_strategies(p, zeta, rig, PF=p.PF if "PF" in given else None)
    amp, t_end, dt = settings["amplitude_rad"], settings["duration_s"], settings["dt_s"]
    f = _F_STRATEGIES_HZ
    metrics: dict = {}
    step = {}
    bode = {"f_hz": f}
    notes = []
    for key in STRATEGIES:
        s = designs[key]
        run = strategy_step(s, amp, t_end, dt)
        sm = response_metrics.step_metrics(run["t_s"], run["th_rad"], final_value=amp)
        mag, _phase, fm = _freq(s.closed_loop, f)
        dom = slowest_poles(s.poles)
        lead = dom[int(np.argmin(rl.damping_ratio(dom)))]  # least damped of the slowest
        zeta_dom = float(rl.damping_ratio(lead))
        metrics.update({
            f"TG_{key}": s.TG, f"PG_{key}": s.PG, f"PF_{key}": s.PF,
            f"dominant_zeta_{key}": zeta_dom,
            f"dominant_wn_rad_s_{key}": float(rl.natural_frequency(lead)),
            f"stability_degree_rad_s_{key}": stability_degree(s.poles),
            f"bandwidth_hz_{key}": fm["bandwidth_hz"], f"phase90_hz_{key}": fm["phase90_hz"],
            f"peak_db_{key}": fm["peak_db"],
            f"rise_time_s_{key}": sm["rise_time_s"], f"overshoot_pct_{key}": sm["overshoot_pct"],
            f"settling_time_s_{key}": sm["settling_time_s"],
            f"peak_pressure_psi_{key}": float(np.max(np.abs(run["dP_psi"]))),
            f"peak_current_mA_{key}": float(np.max(np.abs(run["i_mA"]))),
            f"droop_rad_per_lb_{key}": droop_rad_per_lb(s.closed_loop),
        })
        if not step:
            step = {"t_s": run["t_s"], "thc_rad": np.full_like(run["t_s"], amp)}
        step[f"th_{key}_rad"] = run["th_rad"]
        step[f"dP_{key}_psi"] = run["dP_psi"]
        bode[f"mag_db_{key}"] = 20 * np.log10(mag)
        bode[f"phase_deg_{key}"] = np.degrees(_phase)
        rules = "; ".join(f"{g} by {r}" for g, r in s.rules.items())
        notes.append(
            f"{STRATEGY_LABELS[key]}: TG = {s.TG:.4g} mA s/rad, PF = {s.PF:.4g} mA/psi, "
            f"PG = {s.PG:.4g} mA/rad | dominant zeta {zeta_dom:.3f}, bandwidth "
            f"{fm['bandwidth_hz']:.3g} Hz, -90 deg {fm['phase90_hz']:.3g} Hz, overshoot "
            f"{sm['overshoot_pct']:.3g} %, 2 % settling {sm['settling_time_s']:.3g} s, droop "
            f"{1e3 * metrics[f'droop_rad_per_lb_{key}']:.3g} mrad/lb | {rules}.")

    own = _hydraulic_branch_gain("TG", tach_rate_loop_open(p), p)
    metrics["TG_rate_own_loop_rule"] = own.value
    tg = designs["leadlag"].TG
    hyd_at_tg = _hydraulic_pole_at(tach_rate_loop_open(p), p, tg)
    notes.append(
        f"(b) keeps the rig's TG. The hydraulic-pole rule (as for PF) on (b)'s own rate "
        f"loop, tach lag only, would give TG = {own.value:.3g} ({own.rule}); at "
        f"TG = {tg:.3g} the slower hydraulic pole sits at {hyd_at_tg.real:.3g} "
        f"{abs(hyd_at_tg.imag):+.3g}j rad/s against "
        f"{np.max(design.hydraulic_poles(p).real):.3g} open.")

    bw_ratio = metrics["bandwidth_hz_leadlag"] / metrics["bandwidth_hz_pressure"]
    settle_ratio = metrics["settling_time_s_leadlag"] / metrics["settling_time_s_pressure"]
    droop_ratio = metrics["droop_rad_per_lb_pressure"] / metrics["droop_rad_per_lb_leadlag"]
    verdict = compare(bw_ratio, settle_ratio, tol)
    best = pressure_gain_for_bandwidth(p, designs["pressure"].TG, zeta)
    bw_best_ratio = metrics["bandwidth_hz_leadlag"] / best["bandwidth_hz"]
    metrics.update({"leadlag_over_pressure_bandwidth": float(bw_ratio),
                    "leadlag_over_pressure_settling_time": float(settle_ratio),
                    "pressure_over_leadlag_droop": float(droop_ratio),
                    "leadlag_vs_pressure": verdict,
                    "leadlag_at_least_about_as_good_as_pressure":
                        verdict in ("better", "about as well"),
                    "PF_pressure_max_bandwidth": best["PF"],
                    "PG_pressure_max_bandwidth": best["PG"],
                    "bandwidth_hz_pressure_max_bandwidth": best["bandwidth_hz"],
                    "droop_rad_per_lb_pressure_max_bandwidth": best["droop_rad_per_lb"],
                    "leadlag_over_pressure_max_bandwidth": float(bw_best_ratio)})
    unsettled = "" if math.isfinite(settle_ratio) else \
        " (NaN: a response has not settled within the record; lengthen duration_s)"
    best_droop = best["droop_rad_per_lb"] / metrics["droop_rad_per_lb_leadlag"]
    notes.append(
        f"Thesis conclusion, computed: with the like-for-like rules, lead on the rate signal "
        f"(c) has {bw_ratio:.3g} times the bandwidth of pressure feedback (d) and "
        f"{settle_ratio:.3g} times its 2 % settling time{unsettled}; verdict at tolerance "
        f"{tol:g}: '{verdict}'. With PF instead chosen for (d)'s largest bandwidth at the "
        f"same dominant damping {zeta:g} (PF = {best['PF']:.3g} mA/psi, same TG) (d) reaches "
        f"{best['bandwidth_hz']:.3g} Hz and (c) has {bw_best_ratio:.3g} times that: "
        f"'{compare(bw_best_ratio, 1.0, tol)}' on bandwidth. Under a load on the sensor (d) "
        f"droops {droop_ratio:.3g} times as much as (c) ({best_droop:.3g} times at the "
        "bandwidth-best PF)"
        + ("; fed back against the valve, load pressure acts as extra leakage across the "
           "vane." if designs["pressure"].PF > 0 else "."))
    notes.append("Linear model (no pressure or current limits), free space, the step of "
                 f"{amp:g} rad; the FG1 force path is left out (gross motion, Figure 3-4).")
    return ExperimentResult(
        "gross-strategies", parameters=p.to_dict(), metrics=metrics,
        traces={"step": step, "bode": bode}, notes=notes,
        data={"designs": designs, "f": f})


def _hydraulic_pole_at(L, p: ParameterSet, gain: float) -> complex:
    data = rl.root_locus_data(L, gains=[0.0, *np.geomspace(1e-4, gain, 200)])
    ends = data.loci[-1, _hydraulic_branches(data, p)]
    return complex(ends[np.argmax(ends.real)])  # the slower one (upper one of a pair)


def plot_gross_strategies(result: ExperimentResult):
    """Step responses overlaid, and the closed-loop Bode magnitudes (and phases) overlaid."""
    step = result.traces["step"]
    fig_step = time_traces_plot(
        step, columns=[("thc_rad", *(f"th_{k}_rad" for k in STRATEGIES)),
                       tuple(f"dP_{k}_psi" for k in STRATEGIES)],
        title="Step response of the four gross-motion strategies")
    ax_th, ax_dp = fig_step.axes[:2]
    ax_th.lines[0].set(color="k", linestyle="--", linewidth=1.0, label="command thc")
    for k, key in enumerate(STRATEGIES):  # the same colour for a strategy on both axes
        for line in (ax_th.lines[k + 1], ax_dp.lines[k]):
            line.set(color=f"C{k}", label=STRATEGY_LABELS[key])
    ax_th.set_ylabel("th [rad]")
    ax_dp.set_ylabel("dP [psi]")
    ax_th.legend(loc="lower right", fontsize="small")
    ax_dp.legend(loc="upper right", fontsize="small")
    bode = result.traces["bode"]
    f = bode["f_hz"]
    first = STRATEGIES[0]
    fig_bode = bode_plot(f, 10 ** (bode[f"mag_db_{first}"] / 20),
                         np.radians(bode[f"phase_deg_{first}"]),
                         title="Closed-loop frequency response th/thc of the strategies")
    ax_mag, ax_ph = fig_bode.axes[:2]
    ax_mag.lines[0].set_label(STRATEGY_LABELS[first])
    for key in STRATEGIES[1:]:
        ax_mag.semilogx(f, bode[f"mag_db_{key}"], label=STRATEGY_LABELS[key])
        ax_ph.semilogx(f, bode[f"phase_deg_{key}"])
    ax_mag.axhline(-3.0, color="0.5", linestyle=":", linewidth=1.0)
    ax_mag.set_ylim(-40, 5)
    ax_mag.legend(loc="lower left", fontsize="small")
    return [fig_step, fig_bode]


# ------------------------------------------------------------------------------ tach-quality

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


def tach_design(p: ParameterSet, wF: float, zeta: float = design.PG_TARGET_ZETA,
                wD_fraction: float = 1.0) -> dict:
    """The rig's loops re-designed for a tachometer with lag ``wF``.

    wD = ``wD_fraction`` times :func:`wD_limit` (wG and the plant as in ``p``); TG by the
    breakaway rule and PG by dominant damping ``zeta`` (:func:`hydroservo.design.gross_design`);
    the closed-loop th/thc bandwidth and -90 deg frequency of :func:`hydroservo.loops.servo_loop`.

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
    g = design.gross_design(q, zeta)
    _mag, _phase, fm = _freq(loops.servo_loop(g.params), _F_TACH_HZ)
    return {"wF_rad_s": float(wF), "wD_limit_rad_s": limit, "wD_rad_s": q.wD,
            "TG": g.TG.value, "PG": g.PG.value, "bandwidth_hz": fm["bandwidth_hz"],
            "phase90_hz": fm["phase90_hz"],
            "dominant_zeta": float(rl.damping_ratio(g.dominant[0])), "design": g}


def _parse_wF_values(text: str) -> list[float]:
    try:
        values = sorted(float(v) for v in text.replace(";", ",").split(",") if v.strip())
    except ValueError:
        values = []
    if not values or any(not (math.isfinite(v) and v > 0) for v in values):
        raise SettingError(f"setting 'wF_values_rad_s' = {text!r}: must be a comma-separated "
                           "list of positive tach lags in rad/s (e.g. 490,1000,2000)")
    return values


def run_tach_quality(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Bandwidth and -90 deg frequency against the tach lag wF, wD by :func:`wD_limit`.

    For each wF of the sweep: wD at ``wD_fraction`` of the largest wD at which the rate
    loop's hydraulic poles still meet on the real axis ("as far left as the tach lag
    allows", computed), then TG by breakaway and PG by dominant damping (the rig's rules),
    wG and the plant unchanged. ``wF_for_10hz_rad_s``: the wF at which the bandwidth
    reaches 10 Hz, found between the swept values (NaN if the sweep does not reach it).
    """
    zeta, frac = settings["zeta"], settings["wD_fraction"]
    wFs = _parse_wF_values(settings["wF_values_rad_s"])
    rows = [tach_design(p, wF, zeta, frac) for wF in wFs]
    # The claim of the wD rule, checked at every wF: the limit beats 0.95 of it.
    below = [tach_design(p, wF, zeta, 0.95 * frac)["bandwidth_hz"] for wF in wFs]
    cols = ("wF_rad_s", "wD_limit_rad_s", "wD_rad_s", "TG", "PG", "bandwidth_hz",
            "phase90_hz", "dominant_zeta")
    metrics = {c: [r[c] for r in rows] for c in cols}
    bw = np.array(metrics["bandwidth_hz"])
    goal = POPEYE_BANDWIDTH_HZ
    notes = []
    wF_goal = math.nan
    up = np.nonzero((bw[:-1] < goal) & (bw[1:] >= goal))[0]
    if bw[0] >= goal:
        notes.append(f"The bandwidth is {bw[0]:.3g} Hz, at or above {goal:g} Hz, already at "
                     f"the lowest wF of the sweep ({wFs[0]:g} rad/s): extend it downward.")
    elif up.size:
        k = int(up[0])
        wF_goal = math.exp(scipy.optimize.brentq(
            lambda x: tach_design(p, math.exp(x), zeta, frac)["bandwidth_hz"] - goal,
            math.log(wFs[k]), math.log(wFs[k + 1]), xtol=1e-5))
        notes.append(f"The bandwidth reaches the POPEYE {goal:g} Hz goal at wF = "
                     f"{wF_goal:.4g} rad/s ({wF_goal / (2 * np.pi):.4g} Hz tach lag).")
    else:
        notes.append(f"The bandwidth does not reach {goal:g} Hz within the sweep: "
                     f"{bw[-1]:.3g} Hz at wF = {wFs[-1]:g} rad/s (wF_for_10hz_rad_s is NaN).")
    metrics["wF_for_10hz_rad_s"] = wF_goal
    metrics["wG_rad_s"] = p.wG
    nondecreasing = bool(np.all(np.diff(bw) >= 0))
    metrics["bandwidth_nondecreasing_in_wF"] = nondecreasing
    metrics["bandwidth_hz_at_95pct_wD"] = below
    rises = bool(all(b <= r["bandwidth_hz"] for b, r in zip(below, rows, strict=True)))
    metrics["bandwidth_rises_toward_wD_rule"] = rises
    r0 = rows[0]
    at_wG = [r["wF_rad_s"] for r in rows if r["wD_limit_rad_s"] >= p.wG * (1 - 1e-6)]
    if at_wG:
        notes.append("At wF = " + ", ".join(f"{w:g}" for w in at_wG) + " rad/s the "
                     "hydraulic poles meet on the real axis for every wD below the lag pole "
                     f"wG = {p.wG:g} rad/s: the rule puts wD at wG, where the lead/lag "
                     "cancels to a plain gain.")
    notes[:0] = [
        f"wD rule: wD_fraction = {frac:g} times the largest wD at which the rate loop's "
        "hydraulic poles still meet on the real axis (the lead zero as far left as the tach "
        "lag allows: beyond it the breakaway TG rule has no solution). At every wF of the "
        "sweep the bandwidth at this wD is "
        + ("above" if rises else "NOT above") +
        f" that at 0.95 of it. The set's wF and wD are replaced by the sweep and the rule; "
        f"wG = {p.wG:g} rad/s and the plant are held; TG by "
        f"breakaway, PG by dominant damping {zeta:g}; linear model (no current or "
        "pressure limits).",
        f"At wF = {r0['wF_rad_s']:g} rad/s the limit is wD = {r0['wD_limit_rad_s']:.4g} "
        f"rad/s; the set's wD = {p.wD:g} rad/s is {p.wD / r0['wD_limit_rad_s']:.3g} of it "
        f"(--set wD_fraction={p.wD / r0['wD_limit_rad_s']:.4g} keeps that margin).",
        "Bandwidth " + ("rises" if nondecreasing else "does not rise monotonically") +
        " with wF: " + ", ".join(f"{r['wF_rad_s']:g} rad/s -> {r['bandwidth_hz']:.3g} Hz "
                                 f"(wD {r['wD_rad_s']:.3g}, TG {r['TG']:.3g}, PG "
                                 f"{r['PG']:.3g})" for r in rows) + ".",
        f"The {goal:g} Hz goal is POPEYE's stated fine-motion bandwidth goal "
        "(parameters.md); the thesis points the better tach at it.",
    ]
    trace = {c: np.asarray(metrics[c], dtype=float) for c in
             ("wF_rad_s", "bandwidth_hz", "phase90_hz", "wD_rad_s", "TG", "PG")}
    trace["PG_mA_rad"] = trace.pop("PG")
    return ExperimentResult("tach-quality", parameters=p.to_dict(), metrics=metrics,
                            traces={"sweep": trace}, notes=notes,
                            data={"rows": rows, "goal_hz": goal})


def plot_tach_quality(result: ExperimentResult):
    """Bandwidth and -90 deg frequency, wD and PG against wF (log axis), 10 Hz marked."""
    fig = time_traces_plot(result.traces["sweep"],
                           columns=[("bandwidth_hz", "phase90_hz"), "wD_rad_s", "PG_mA_rad"],
                           title="Tachometer quality: the loops re-designed for each tach lag")
    axes = fig.axes
    for ax in axes:
        ax.set_xscale("log")
        for line in ax.lines:
            line.set_marker("o")
    axes[0].lines[0].set_label("bandwidth (-3 dB)")
    axes[0].lines[1].set_label("-90 deg phase")
    axes[0].set_ylabel("frequency [Hz]")
    axes[0].axhline(result.data["goal_hz"], color="0.4", linestyle="--", linewidth=1.0,
                    label="POPEYE goal")
    wF_goal = result.metrics["wF_for_10hz_rad_s"]
    if math.isfinite(wF_goal):
        axes[0].axvline(wF_goal, color="0.4", linestyle=":", linewidth=1.0)
    axes[0].legend(loc="best", fontsize="small")
    return [fig]


# ------------------------------------------------------------------------------ registration

register(name="gross-strategies",
         description="The four gross-motion strategies (position; + rate; + rate through the "
                     "lead/lag; + rate and load pressure), gains by rules, compared",
         plot=plot_gross_strategies, group="gross motion",
         settings=(_ZETA,
                   Setting("amplitude_rad", 1.047, "rad", "position command step",
                           low=-3.2, high=3.2),
                   Setting("duration_s", 0.5, "s", "simulated time", low=0.01, high=100.0),
                   Setting("dt_s", 1e-3, "s", "output step", low=1e-6, high=0.1),
                   Setting("as_well_tol", AS_WELL_TOL, "", "relative tolerance of 'performs "
                           "about as well' (bandwidth and settling time)", low=0.0,
                           high=1.0)))(run_gross_strategies)
register(name="tach-quality",
         description="Bandwidth against the tach lag wF, wD as far left as the tach allows, "
                     "TG and PG re-designed; the wF for the 10 Hz POPEYE goal",
         plot=plot_tach_quality, group="gross motion",
         settings=(_ZETA,
                   Setting("wF_values_rad_s", "490,1000,2000,5000,10000", "",
                           "tach lags swept, rad/s, comma-separated", kind="str"),
                   Setting("wD_fraction", 1.0, "", "lead zero wD as a fraction of the "
                           "largest wD with a breakaway", low=0.05, high=1.0)))(run_tach_quality)
