"""The thesis's gross-motion strategies as loops of the one servo: the parameter set of each
(position only, + rate through the tach lag, + rate through the lead/lag, + load pressure),
its closed loop and the open loops its gain rules close
(:mod:`hydroservo.design.strategies`).
"""

from __future__ import annotations

import numpy as np

from ..lazy import lazy_import
from ..params import ParameterSet
from . import loops
from .control_laws import position_controller, rate_feedback
from .plant import actuator, servovalve

__all__ = ["STRATEGIES", "STRATEGY_LABELS", "STRATEGY_RATE", "pressure_loop_open",
           "strategy_loop", "strategy_params", "strategy_position_loop_open",
           "tach_rate_loop_open"]

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")

#: The gross-motion strategies, in the thesis's order, and their labels.
STRATEGIES = ("position", "rate", "leadlag", "pressure")
STRATEGY_LABELS = {
    "position": "(a) position only",
    "rate": "(b) position + rate (tach lag only)",
    "leadlag": "(c) position + rate through the lead/lag (rig)",
    "pressure": "(d) position + rate + load pressure",
}
#: The rate feedback path of each strategy (the ``rate`` argument of :func:`strategy_params`).
STRATEGY_RATE = {"position": "none", "rate": "tach", "leadlag": "leadlag", "pressure": "tach"}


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
