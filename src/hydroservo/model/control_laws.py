"""The control laws as named-signal blocks: rate feedback, position feedback, force paths.

On the rig the rate and position loops are analog; the force-to-rate path runs in the
computer (:mod:`hydroservo.computer.feel` in the digital simulation, the first-order model
:func:`computer_model` in the continuous analysis of the thesis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from ..errors import SettingError
from ..lazy import lazy_import
from ..params import ParameterSet

__all__ = ["ct", "rate_feedback", "position_controller", "computer_model", "FORCE_LAWS",
           "ForceLaw", "force_law_scalar"]

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")


def rate_feedback(p: ParameterSet, TG: float | None = None) -> ct.StateSpace:
    """Tachometer lag wF/(s+wF), then the lead/lag TG (wG/wD)(s+wD)/(s+wG).

    Realised as the thesis writes it (model.md), with states ``iv`` (rate feedback
    current) and ``iL`` (lagged tachometer signal)::

        iL' = wF (th' - iL)
        iv' = -wG iv + TG wG (wF/wD) th' + TG wG (1 - wF/wD) iL

    Parameters
    ----------
    p : ParameterSet
        Uses ``wF``, ``wD``, ``wG`` (rad/s) and ``TG`` (mA s/rad).
    TG : float, optional
        Rate gain to use instead of ``p.TG`` (``1`` gives the loop for a root locus in TG).

    Returns
    -------
    control.StateSpace
        Input ``th_dot`` (rad/s), output ``iv`` (mA), states ``iv, iL``.
    """
    tg = p.TG if TG is None else TG
    A = [[-p.wG, tg * p.wG * (1.0 - p.wF / p.wD)], [0.0, -p.wF]]
    B = [[tg * p.wG * p.wF / p.wD], [p.wF]]
    return ct.ss(A, B, [[1.0, 0.0]], [[0.0]], inputs="th_dot", outputs="iv",
                 states=["iv", "iL"], name="rate_feedback")


def position_controller(p: ParameterSet, PG: float | None = None, FG1: float | None = None,
                        PF: float | None = None, extra: str | None = None) -> ct.StateSpace:
    """Valve current from the analog loops: i = PG (thc - th) - iv - FG1 F - PF dP.

    Parameters
    ----------
    p : ParameterSet
        Uses ``PG`` (mA/rad), ``FG1`` (mA/lbf, the direct force feedback) and ``PF``
        (mA/psi, load-pressure feedback; 0 on the rig).
    PG, FG1, PF : float, optional
        Overrides of the gains (for a root locus, set the swept one to 0 and open it with
        ``extra``).
    extra : str, optional
        Name of one more input added to the current with gain +1 (an open loop's input).

    Returns
    -------
    control.StateSpace
        Static block: inputs ``thc, th, iv, F, dP`` (and ``extra``); output ``i`` (mA).
    """
    pg = p.PG if PG is None else PG
    fg1 = p.FG1 if FG1 is None else FG1
    pf = p.PF if PF is None else PF
    inputs, gains = ["thc", "th", "iv", "F", "dP"], [pg, -pg, -1.0, -fg1, -pf]
    if extra is not None:
        inputs, gains = inputs + [extra], gains + [1.0]
    return ct.ss([], [], [], [gains], inputs=inputs, outputs="i", name="position_controller")


def computer_model(p: ParameterSet, FG: float | None = None) -> ct.StateSpace:
    """The computer as the thesis's continuous analysis sees it (Figure 4-1).

    The force passes a lag for the program cycle, then reduces the commanded rate, and
    the result is integrated into the position command::

        iF'  = wUP (F - iF)
        thc' = thc_rate - FG (iF - F_set)

    ``F_set`` is the force setpoint: with ``thc_rate = 0`` the arm approaches at
    ``FG F_set`` and settles where the sensed force equals ``F_set`` (integral action).
    A non-linear force law replaces ``FG (iF - F_set)`` by ``FG phi(iF - F_set)``; the
    simulation engine adds that difference (see :class:`ForceLaw`).

    Returns
    -------
    control.StateSpace
        Inputs ``F, thc_rate, F_set``; outputs ``thc`` (rad), ``iF`` (lbf);
        states ``iF, thc``.
    """
    fg = p.FG if FG is None else FG
    A = [[-p.wUP, 0.0], [-fg, 0.0]]
    B = [[p.wUP, 0.0, 0.0], [0.0, 1.0, fg]]
    C = [[0.0, 1.0], [1.0, 0.0]]
    return ct.ss(A, B, C, np.zeros((2, 3)), inputs=["F", "thc_rate", "F_set"],
                 outputs=["thc", "iF"], states=["iF", "thc"], name="computer")


FORCE_LAWS = ("linear", "square", "sqrt")


@dataclass(frozen=True)
class ForceLaw:
    """A force-feedback law phi(e) on the force error e = F - F_set, lbf -> lbf.

    The computer's rate is reduced by ``FG * phi(e)``. The laws are normalised at the
    reference force ``ref_lb`` so that every law gives the same rate there:

    ``linear``  phi(e) = e                              local gain dphi/de = 1
    ``square``  phi(e) = sign(e) e^2 / ref              local gain 2 |e| / ref
    ``sqrt``    phi(e) = sign(e) sqrt(|e| ref)          local gain sqrt(ref / |e|) / 2

    A soft deadband (as FEEL's FLIMIT: the band is subtracted) acts on e first; a limit
    clamps phi to +-``limit_lb``.

    Parameters
    ----------
    kind : {"linear", "square", "sqrt"}
    ref_lb : float
        Normalising force, lbf (> 0).
    deadband_lb : float
        Soft deadband, lbf (>= 0).
    limit_lb : float or None
        Clamp on phi, lbf (None: no limit).
    """

    kind: str = "linear"
    ref_lb: float = 10.0
    deadband_lb: float = 0.0
    limit_lb: float | None = None

    def __post_init__(self):
        if self.kind not in FORCE_LAWS:
            raise SettingError(f"force_law = {self.kind!r}: must be one of {FORCE_LAWS}")
        if not self.ref_lb > 0:
            raise SettingError(f"force_ref_lb = {self.ref_lb}: must be > 0 lbf")
        if not self.deadband_lb >= 0:
            raise SettingError(f"force_deadband_lb = {self.deadband_lb}: must be >= 0 lbf")
        if self.limit_lb is not None and not self.limit_lb > 0:
            raise SettingError(f"force_limit_lb = {self.limit_lb}: must be > 0 lbf or none")

    @property
    def code(self) -> int:
        """Integer code of the law for compiled code."""
        return FORCE_LAWS.index(self.kind)

    @property
    def is_linear(self) -> bool:
        """True when phi(e) = e exactly (no deadband, no limit)."""
        return self.kind == "linear" and self.deadband_lb == 0 and self.limit_lb is None

    def __call__(self, e):
        """phi(e), vectorised over numpy arrays."""
        return _force_law_array(np.asarray(e, dtype=float), self.code, self.ref_lb,
                                self.deadband_lb,
                                math.inf if self.limit_lb is None else self.limit_lb)

    def local_gain(self, e):
        """dphi/de at e (the law's incremental gain, multiplies FG)."""
        e = np.asarray(e, dtype=float)
        h = 1e-6 * max(self.ref_lb, 1.0)
        return (self(e + h) - self(e - h)) / (2 * h)

    def inverse(self, value: float) -> float:
        """The error e >= 0 with phi(e) = value >= 0 (steady state of a touch)."""
        if value < 0:
            return -self.inverse(-value)
        if self.limit_lb is not None and value >= self.limit_lb:
            return math.inf
        if self.kind == "linear":
            core = value
        elif self.kind == "square":
            core = math.sqrt(value * self.ref_lb)
        else:
            core = value**2 / self.ref_lb
        return core + self.deadband_lb if value > 0 else 0.0


@numba.njit(cache=True)
def force_law_scalar(e, code, ref, deadband, limit):
    """phi(e) for the law with integer ``code`` (0 linear, 1 square, 2 sqrt).

    Compiled, so that the simulation engine's inner loop calls this same definition.
    """
    mag = max(abs(e) - deadband, 0.0)
    if mag == 0.0:
        return 0.0
    if code == 0:
        core = mag
    elif code == 1:
        core = mag * mag / ref
    else:
        core = math.sqrt(mag * ref)
    return math.copysign(min(core, limit), e)


_force_law_array = np.vectorize(force_law_scalar, otypes=[float])
