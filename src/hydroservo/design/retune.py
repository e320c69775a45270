"""Re-tuning an identified or calibrated set by the design rules: TG, PG, FG.

More in ``docs/calibration.md`` (re-tuning).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.limitcycle import RULE_THRESHOLD_LSB, delta_thF_lsb
from ..analysis.poles import contact_poles, min_damping
from ..analysis.rootlocus import closed_loop_poles
from ..analysis.statics import static_contact_stiffness
from ..computer.scaling import physical_fg
from ..errors import DesignError
from ..model.loops import position_loop_open
from ..params import ParameterSet
from .rules import (
    FORCE_GAIN_MARGIN_DB,
    PG_TARGET_ZETA,
    computer_force_gain,
    position_gain,
    rate_gain,
)

__all__ = ["GainChange", "Retuned", "free_poles", "retune", "retune_summary"]

#: Force shifts FEEL can be given (an 18-bit word).
FORCE_SHIFTS = range(0, 18)


@dataclass(frozen=True)
class GainChange:
    """One gain before and after, and the rule that set it (or why it was kept)."""

    name: str
    before: float
    after: float
    rule: str


@dataclass(frozen=True)
class Retuned:
    """What :func:`retune` did.

    Attributes
    ----------
    before, after : ParameterSet
    gains : tuple of GainChange
        TG, PG, FG.
    fg_margin : float
        FG by the gain-margin rule on the 9-state contact loop, rad/(s lbf).
    fg_two_lsb : float
        FG at which one D/A step changes the force-derived rate by the rule's 2 LSB.
    fg_shift : int
        The force shift of the new FG (FEEL realises FG by shifts).
    free_before, free_after, contact_before, contact_after : np.ndarray
        Closed-loop poles: position loop in free motion, and the 9-state loop in contact.
    """

    before: ParameterSet
    after: ParameterSet
    gains: tuple[GainChange, ...]
    fg_margin: float
    fg_two_lsb: float
    fg_shift: int
    free_before: np.ndarray
    free_after: np.ndarray
    contact_before: np.ndarray
    contact_after: np.ndarray


def free_poles(p: ParameterSet) -> np.ndarray:
    """Closed-loop poles of the position loop in free motion at the set's TG and PG."""
    return closed_loop_poles(position_loop_open(p, p.TG), p.PG)


def retune(p: ParameterSet, zeta: float = PG_TARGET_ZETA,
           margin_db: float = FORCE_GAIN_MARGIN_DB) -> Retuned:
    """Apply the design rules to a set: TG by breakaway, PG by damping, FG by margin and 2 LSB.

    TG: the rate loop's hydraulic poles meet on the real axis
    (:func:`~hydroservo.design.rules.rate_gain`); when they are real already (zH >= 1, a
    worn seal) there is no breakaway and TG is kept, as the thesis kept the hand-set one.
    PG: the dominant pair gets the damping ``zeta``. FG: the largest force shift whose FG is
    at most the gain-margin FG of the contact loop and below the FG at which one D/A step
    makes the rule's 2 LSB (``dthF < 2``: the 2-LSB rule says no limit cycle).

    Returns
    -------
    Retuned

    Raises
    ------
    DesignError
        When a rule finds no gain (PG, the FG margin) or no force shift meets both FG limits.
    """
    try:
        tg = rate_gain(p)
        tg_change = GainChange("TG", p.TG, tg.value, tg.rule)
    except DesignError:
        if p.zH < 1.0:
            raise
        tg_change = GainChange("TG", p.TG, p.TG, f"kept: the hydraulic poles are real (zH "
                               f"= {p.zH:.3g} >= 1), no breakaway to place")
    pg = position_gain(p, tg_change.after, zeta)
    gross = p.replace(TG=tg_change.after, PG=pg.value)
    margin = computer_force_gain(gross, margin_db)
    iface = gross.interface
    fg_lsb = RULE_THRESHOLD_LSB / delta_thF_lsb(1.0, static_contact_stiffness(gross), iface)
    allowed = [(physical_fg(iface, s), s) for s in FORCE_SHIFTS
               if physical_fg(iface, s) <= margin.value and physical_fg(iface, s) < fg_lsb]
    if not allowed:
        raise DesignError(f"FG rule: no force shift gives FG <= {margin.value:.4g} (gain "
                          f"margin {margin_db:g} dB) and < {fg_lsb:.4g} (2 LSB); change the "
                          "interface or give FG with --set FG=...")
    fg, shift = max(allowed)
    after = gross.replace(FG=fg, name=f"{p.name}-retuned")
    gains = (tg_change,
             GainChange("PG", p.PG, pg.value, pg.rule),
             GainChange("FG", p.FG, fg, f"force shift {shift}: <= {margin.value:.4g} "
                        f"({margin_db:g} dB margin) and < {fg_lsb:.4g} (2 LSB)"))
    return Retuned(p, after, gains, float(margin.value), float(fg_lsb), int(shift),
                   free_poles(p), free_poles(after), contact_poles(p), contact_poles(after))


def retune_summary(r: Retuned) -> dict[str, object]:
    """The JSON object of a re-tuning (``hydroservo retune --json``)."""
    def poles(x):
        return [[float(z.real), float(z.imag)] for z in np.sort_complex(x)]

    return {
        "base": r.before.name,
        "gains": {g.name: {"before": g.before, "after": g.after, "rule": g.rule}
                  for g in r.gains},
        "fg_margin": r.fg_margin, "fg_two_lsb": r.fg_two_lsb, "fg_shift": r.fg_shift,
        "poles": {"free_before": poles(r.free_before), "free_after": poles(r.free_after),
                  "contact_before": poles(r.contact_before),
                  "contact_after": poles(r.contact_after)},
        "min_damping": {"free_before": min_damping(r.free_before),
                        "free_after": min_damping(r.free_after),
                        "contact_before": min_damping(r.contact_before),
                        "contact_after": min_damping(r.contact_after)},
        "parameters": r.after.to_dict(),
    }

