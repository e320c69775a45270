"""Re-tuning an identified or calibrated set by the design rules: TG, PG, FG.

More in ``docs/calibration.md`` (re-tuning).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.limitcycle import RULE_THRESHOLD_LSB, delta_thF_lsb
from ..analysis.poles import contact_poles, min_damping, pole_text
from ..analysis.rootlocus import closed_loop_poles
from ..analysis.statics import static_contact_stiffness
from ..computer.scaling import physical_fg
from ..errors import DesignError, UnstableDesignError
from ..model.loops import position_loop_open
from ..params import ParameterSet
from .rules import (
    FORCE_GAIN_MARGIN_DB,
    PG_TARGET_ZETA,
    PG_ZETA_RANGE,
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
        When ``zeta`` is outside :data:`~hydroservo.design.rules.PG_ZETA_RANGE`, a rule
        finds no gain (PG, the FG margin) or no force shift meets both FG limits.
    UnstableDesignError
        When the re-tuned set's loop is unstable, in free motion or in contact (its poles
        in the message): a set the engine would refuse is never returned.
    """
    low, high = PG_ZETA_RANGE
    if not low <= zeta <= high:  # NaN too
        raise DesignError(f"zeta = {zeta!r}: the PG rule's target damping must be from "
                          f"{low:g} to {high:g}")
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
    free_after, contact_after = free_poles(after), contact_poles(after)
    _check_retuned_stable(after, free_after, contact_after, zeta, margin_db)
    gains = (tg_change,
             GainChange("PG", p.PG, pg.value, pg.rule),
             GainChange("FG", p.FG, fg, f"force shift {shift}: <= {margin.value:.4g} "
                        f"({margin_db:g} dB margin) and < {fg_lsb:.4g} (2 LSB)"))
    return Retuned(p, after, gains, float(margin.value), float(fg_lsb), int(shift),
                   free_poles(p), free_after, contact_poles(p), contact_after)


def _check_retuned_stable(after: ParameterSet, free: np.ndarray, contact: np.ndarray,
                          zeta: float, margin_db: float) -> None:
    """Refuse a re-tuned set whose loop has a pole in the right half-plane (the engine's
    tolerance: a real part above ``1e-7 max(1, |pole|)``), naming the loop and the poles."""
    bad = []
    for where, poles in (("in free motion", free), ("in contact", contact)):
        poles = np.asarray(poles, dtype=complex)
        tol = 1e-7 * max(1.0, float(np.max(np.abs(poles)))) if poles.size else 0.0
        right = poles[(poles.real > tol) & (poles.imag >= 0)]
        if right.size:
            bad.append(f"{where}: {', '.join(pole_text(z) for z in right)}")
    if bad:
        gains = f"TG {after.TG:.4g}, PG {after.PG:.4g}, FG {after.FG:.4g}"
        raise UnstableDesignError(
            f"the re-tuned set ({gains}; zeta {zeta:g}, margin {margin_db:g} dB) is unstable "
            f"({'; '.join(bad)} rad/s): it is not returned or written. Ask the PG rule for "
            "more damping (--zeta) or the FG rule for more margin (--margin-db)")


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

