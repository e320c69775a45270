"""Gain design by root locus, each gain picked by a stated rule (never typed in).

More in ``docs/design-rules.md``.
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
from ..analysis.poles import contact_poles, hydraulic_poles, min_damping
from ..errors import DesignError, UnstableDesignError
from ..model.loops import fg1_loop_open, fg_loop_open, position_loop_open, rate_loop_open
from ..params import ParameterSet

__all__ = ["FORCE_GAIN_MARGIN_DB", "FORCE_GAIN_MARGIN_RANGE_DB", "FORCE_GAIN_SEARCH_RANGE",
           "PG_SEARCH_RANGE", "PG_TARGET_ZETA", "PG_ZETA_RANGE", "PG_ZETA_WINDOW",
           "CONTACT_DAMPING_MARGIN", "WORN_SEAL_MIN_DAMPING", "ContactMargin", "GainChoice",
           "GrossDesign", "WornSeal", "computer_force_gain", "contact_margin",
           "direct_force_gain", "gross_design", "position_gain", "rate_gain", "worn_seal",
           "zh_stability_limit"]

#: Dominant damping ratio the PG rule aims at, and the thesis's acceptable window.
PG_TARGET_ZETA = 0.75
#: The dominant damping the PG rule may be asked for (a ``zeta`` setting, ``retune --zeta``):
#: at 0 the pair would sit on the axis, at 1 and above the pair is no longer a pair.
PG_ZETA_RANGE = (0.05, 0.99)
PG_ZETA_WINDOW = (0.7, 0.8)
#: Where the PG rule searches, mA/rad.
PG_SEARCH_RANGE = (1e-3, 1e4)
#: Where the gain-margin rules search for the stability limit (FG1 mA/lbf, FG rad/(s lbf)).
FORCE_GAIN_SEARCH_RANGE = (1e-9, 1e4)
#: Gain margin kept by the FG1 and FG rules, dB (a common design margin; factor 3.16).
FORCE_GAIN_MARGIN_DB = 10.0
#: The gain margins the force-gain rules keep, dB: at 0 the gain sits on the stability
#: limit (below 0 beyond it); at 60 it is a thousandth of it.
FORCE_GAIN_MARGIN_RANGE_DB = (0.0, 60.0)
#: Smallest damping ratio in contact that the consistent worn-seal set must reach.
WORN_SEAL_MIN_DAMPING = 0.05


@dataclass(frozen=True)
class GainChoice:
    """A gain and the facts of the rule that chose it."""

    name: str
    value: float
    rule: str
    open_loop: object  # control.StateSpace with the gain set to 1
    closed_loop_poles: np.ndarray


def rate_gain(p: ParameterSet) -> GainChoice:
    """TG by the breakaway rule on the rate loop (position loop open).

    Returns
    -------
    GainChoice
        ``value`` is TG (mA s/rad); the closed-loop poles at TG contain a double real
        root at the breakaway point of the hydraulic branches.
    """
    if p.zH >= 1.0:
        raise DesignError(
            f"TG rule: the hydraulic poles are already real (zH = {p.zH:.3g} >= 1), so "
            "there is no breakaway of the hydraulic pair to place; give TG with --set TG=...")
    L = rate_loop_open(p)
    points = rl.breakaway_points(L)
    if len(points) == 0:
        raise DesignError("TG rule: the rate loop's branches never meet on the real axis "
                          "(no breakaway point); give TG with --set TG=...")
    # The hydraulic pair is the slowest open-loop pair: its branches come down to the real
    # axis first, at the smallest positive gain of all the meeting points. Check that the
    # meeting point is the one the hydraulic branch reaches.
    k = int(np.argmin(points["gain"]))
    data = rl.root_locus_data(L, gains=np.linspace(0.0, float(points["gain"][k]), 400))
    start = np.argmin(np.abs(data.loci[0] - hydraulic_poles(p).max()))
    end = data.loci[-1, start]
    if abs(end - points["s"][k]) > 1e-3 * abs(points["s"][k]):
        raise DesignError("TG rule: the first meeting point on the real axis is not the "
                          "hydraulic pair's; give TG with --set TG=...")
    tg = rl.breakaway_gain(L, near=float(points["s"][k]))
    poles = rl.closed_loop_poles(L, tg)
    return GainChoice("TG", float(tg),
                      f"hydraulic poles meet on the real axis at s = {points['s'][k]:.4g} rad/s",
                      L, poles)


def position_gain(p: ParameterSet, TG: float | None = None,
                  zeta: float = PG_TARGET_ZETA) -> GainChoice:
    """PG giving the dominant closed-loop pair the damping ratio ``zeta``.

    Parameters
    ----------
    p : ParameterSet
    TG : float, optional
        Rate gain of the inner loop (default ``p.TG``).
    zeta : float
        Target dominant damping (default :data:`PG_TARGET_ZETA`).
    """
    L = position_loop_open(p, TG)
    try:
        pg = rl.gain_for_damping(L, zeta, gain_range=PG_SEARCH_RANGE)
    except ValueError as exc:
        tg = p.TG if TG is None else TG
        raise DesignError(f"PG rule: no PG in {PG_SEARCH_RANGE} mA/rad gives the dominant "
                          f"poles damping {zeta} with TG = {tg:.4g} ({exc}); change TG or "
                          "zeta, or give PG with --set PG=...") from None
    poles = rl.closed_loop_poles(L, pg)
    return GainChoice("PG", float(pg), f"dominant damping ratio {zeta}", L, poles)


def _gain_margin_rule(name: str, L, margin_db: float) -> GainChoice:
    low, high = FORCE_GAIN_MARGIN_RANGE_DB
    if not low <= margin_db <= high:  # NaN too
        raise DesignError(f"{name} rule: margin_db = {margin_db!r}: the gain margin must be "
                          f"from {low:g} to {high:g} dB")
    try:
        k_max = rl.max_stable_gain(L, gain_range=FORCE_GAIN_SEARCH_RANGE)
    except ValueError as exc:
        raise DesignError(f"{name} rule: {exc}") from None
    if not np.isfinite(k_max):
        raise DesignError(f"{name} rule: the loop is stable at every gain in "
                          f"{FORCE_GAIN_SEARCH_RANGE}: no gain margin to keep")
    k = k_max / 10 ** (margin_db / 20.0)
    return GainChoice(name, float(k),
                      f"gain margin {margin_db:g} dB below the stability limit {k_max:.4g}",
                      L, rl.closed_loop_poles(L, k))


def direct_force_gain(p: ParameterSet, margin_db: float = FORCE_GAIN_MARGIN_DB) -> GainChoice:
    """FG1 (mA/lbf) in contact by the gain-margin rule (7-state loop, FG path open)."""
    return _gain_margin_rule("FG1", fg1_loop_open(p), margin_db)


def computer_force_gain(p: ParameterSet, margin_db: float = FORCE_GAIN_MARGIN_DB
                        ) -> GainChoice:
    """FG (rad/(s lbf)) in contact by the gain-margin rule (9-state loop, FG1 = p.FG1)."""
    return _gain_margin_rule("FG", fg_loop_open(p), margin_db)


@dataclass(frozen=True)
class WornSeal:
    """The worn-seal set made consistent, and the evidence."""

    params: ParameterSet
    zH_as_read: float
    zH: float
    min_damping_as_read: float
    min_damping: float
    rule: str


def worn_seal(as_read: ParameterSet, min_damping_ratio: float = WORN_SEAL_MIN_DAMPING
              ) -> WornSeal:
    """The smallest zH >= the read value at which the contact loop is damped enough.

    zH is raised by lowering the leakage resistance RL (2 zH wH = 2/(RL C)); nothing else
    changes. The contact loop is the 9-state fine-motion loop at the set's own gains.
    """
    def margin(zH):
        return min_damping(contact_poles(as_read.with_overrides({"zH": zH}))) - min_damping_ratio

    z0 = as_read.zH
    d0 = margin(z0) + min_damping_ratio
    if d0 >= min_damping_ratio:
        zH = z0
    else:
        hi = z0
        while margin(hi) < 0:
            hi *= 1.5
            if hi > 50:
                raise UnstableDesignError("no zH below 50 makes the worn-seal contact loop "
                                          f"reach damping {min_damping_ratio}")
        zH = scipy.optimize.brentq(margin, z0, hi, xtol=1e-6)
        zH = float(np.ceil(zH * 1000) / 1000)  # round up: the margin holds at the value shown
    params = as_read.with_overrides({"zH": zH})
    params = params.replace(name="worn")
    return WornSeal(params, z0, zH, d0, min_damping(contact_poles(params)),
                    f"smallest zH with contact damping >= {min_damping_ratio}")


@dataclass(frozen=True)
class GrossDesign:
    """TG and PG with the loops and poles the gross-motion report shows."""

    TG: GainChoice
    PG: GainChoice
    params: ParameterSet  # with TG and PG set

    @property
    def dominant(self) -> np.ndarray:
        return pl.dominant_poles(self.PG.closed_loop_poles)


def gross_design(p: ParameterSet, zeta: float = PG_TARGET_ZETA, TG: float | None = None,
                 PG: float | None = None) -> GrossDesign:
    """Design (or evaluate, when TG/PG are given) the gross-motion loops.

    Parameters
    ----------
    p : ParameterSet
    zeta : float
        Target dominant damping for the PG rule.
    TG, PG : float, optional
        Given gains to evaluate instead of the rules.

    Returns
    -------
    GrossDesign
    """
    if TG is None:
        tg = rate_gain(p)
    else:
        L = rate_loop_open(p)
        tg = GainChoice("TG", TG, "given", L, rl.closed_loop_poles(L, TG))
    if PG is None:
        pg = position_gain(p, tg.value, zeta)
    else:
        L = position_loop_open(p, tg.value)
        pg = GainChoice("PG", PG, "given", L, rl.closed_loop_poles(L, PG))
    designed = p.replace(TG=tg.value, PG=pg.value)
    if min_damping(pg.closed_loop_poles) <= 0:
        raise UnstableDesignError(
            f"the position loop is unstable at TG = {tg.value:.4g}, PG = {pg.value:.4g}")
    return GrossDesign(tg, pg, designed)


#: Bottom of the zH search for the contact loop's stability limit (:func:`_zh_stability_limit`).
ZH_SEARCH_LOW = 0.05


def zh_stability_limit(p: ParameterSet) -> float:
    """Smallest zH (RL varied) at which the 9-state contact loop of ``p`` is stable.

    :func:`hydroservo.design.worn_seal`'s search (the smallest zH with contact damping
    >= a margin), with a margin of zero, from :data:`ZH_SEARCH_LOW` up. NaN when no zH
    makes it stable.
    """
    try:
        return worn_seal(p.with_overrides({"zH": ZH_SEARCH_LOW}), min_damping_ratio=0.0).zH
    except UnstableDesignError:
        return math.nan


#: The stated margin of the contact mode: a set whose least damping ratio in contact is
#: below this is flagged as near its contact-stability edge. The worn-seal rule's own
#: requirement (:data:`WORN_SEAL_MIN_DAMPING`, 0.05): the damping the consistent worn set
#: was made to reach, so a set below it is less damped in contact than the rule accepts.
CONTACT_DAMPING_MARGIN = WORN_SEAL_MIN_DAMPING


@dataclass(frozen=True)
class ContactMargin:
    """How far a set's contact mode is from instability (:func:`contact_margin`).

    Attributes
    ----------
    damping : float
        Least damping ratio of the 9-state contact loop's poles (negative: unstable).
    frequency_rad_s : float
        Modulus of the least damped pole (NaN when every pole is real).
    zH, zH_limit : float
        The set's zH and the smallest zH (RL varied) at which the contact loop is stable
        (:func:`zh_stability_limit`; NaN when none is).
    zH_margin : float
        ``zH / zH_limit - 1``: the share by which the seal may still tighten (less
        leakage) before the contact mode goes unstable (NaN when the loop is stable down
        to the search's bottom, :data:`ZH_SEARCH_LOW`, or at no zH).
    required : float
        The margin on the damping (:data:`CONTACT_DAMPING_MARGIN`).
    near_instability : bool
        ``damping < required``: unstable, or within the margin of instability.
    """

    damping: float
    frequency_rad_s: float
    zH: float
    zH_limit: float
    zH_margin: float
    required: float
    near_instability: bool

    @property
    def verdict(self) -> str:
        """The check in words."""
        where = (f"damping {self.damping:.3g} at {self.frequency_rad_s:.4g} rad/s"
                 if math.isfinite(self.frequency_rad_s) else f"damping {self.damping:.3g}")
        if self.zH_limit <= ZH_SEARCH_LOW:
            limit = f"zH {self.zH:.4g}, stable at every zH down to {ZH_SEARCH_LOW:g}"
        elif math.isfinite(self.zH_limit):
            limit = (f"zH {self.zH:.4g} against the stability limit {self.zH_limit:.4g} "
                     f"({100 * self.zH_margin:+.1f} %)")
        else:
            limit = f"zH {self.zH:.4g}, no zH stabilises it"
        if self.damping <= 0:
            state = "UNSTABLE in contact"
        elif self.near_instability:
            state = (f"NEAR INSTABILITY (below the stated margin {self.required:g}: the "
                     "worn-seal rule's contact damping)")
        else:
            state = f"within the margin (damping >= {self.required:g})"
        return f"contact mode: {where}; {limit}: {state}"

    def summary(self) -> dict[str, object]:
        """The JSON object."""
        return {"damping": self.damping, "frequency_rad_s": self.frequency_rad_s,
                "zH": self.zH, "zH_limit": self.zH_limit, "zH_margin": self.zH_margin,
                "required_damping": self.required, "near_instability": self.near_instability,
                "verdict": self.verdict}


def contact_margin(p: ParameterSet, required: float = CONTACT_DAMPING_MARGIN
                   ) -> ContactMargin:
    """The contact mode's damping and its distance from instability (9-state loop).

    The linear loop at the set's own gains, the sensor against a rigid barrier: what it
    says of the nonlinear plant holds at null (its linearization); friction, which the
    linear loop has none of, is not in it.

    >>> from hydroservo.catalog import load_parameters
    >>> m = contact_margin(load_parameters("worn"))
    >>> round(m.damping, 3), m.near_instability
    (0.05, False)
    """
    poles = contact_poles(p)
    damping = min_damping(poles)
    worst = pl.least_damped_pair(poles)
    frequency = abs(worst) if worst is not None else math.nan
    limit = zh_stability_limit(p)
    margin = p.zH / limit - 1.0 if math.isfinite(limit) and limit > ZH_SEARCH_LOW else math.nan
    return ContactMargin(float(damping), float(frequency), float(p.zH), float(limit),
                         float(margin), float(required), bool(damping < required))
