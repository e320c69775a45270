"""TG and PG for each POPEYE joint by the thesis's rules at the joint's own inertia, and
the stated alternatives where a rule does not apply.

The rules are :func:`~hydroservo.design.rules.rate_gain` (TG at the breakaway of the
hydraulic pair on the rate loop's root locus) and
:func:`~hydroservo.design.rules.position_gain` (PG for a dominant damping ratio), applied
to each joint's servo (:mod:`hydroservo.model.arm_servos`) with ``I = M_ii(q)``. Where one
raises (overdamped hydraulics, zH >= 1; or a rate loop whose branches never meet because
the joint's hydraulic resonance is not the slowest pair, as for the elbow and the wrist
with the rig's loop filters), the alternative is used and named, with the reason:

- TG: the TG (a golden-section search over log TG within :data:`TG_SEARCH_RANGE`) that
  maximises the rate loop's least damping ratio: the purpose the breakaway rule serves,
  the hydraulic pair as damped as the rate loop can make it;
- PG: the PG that keeps a gain margin of :data:`PG_MARGIN_DB` below the position loop's
  stability limit (the margin the force-gain rules keep).

Nothing falls back silently: each joint's result names the rule that chose each gain and,
for an alternative, why the thesis's rule did not apply. More in ``docs/popeye.md``.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.metadata
import math
from dataclasses import dataclass

import numpy as np
import scipy

from ..analysis import rootlocus as rl
from ..analysis.poles import min_damping
from ..errors import DesignError
from ..model.loops import position_loop_open, rate_loop_open
from ..model.matrix_cache import cached_values, parameter_text, sources_digest
from ..params import ParameterSet
from .rules import FORCE_GAIN_MARGIN_DB, PG_SEARCH_RANGE, PG_TARGET_ZETA, position_gain, rate_gain

__all__ = ["GAIN_SOURCES", "TG_SEARCH_RANGE", "PG_MARGIN_DB", "JointGains", "joint_gains",
           "best_damping_rate_gain", "margin_position_gain"]

#: Where the alternative TG rule searches, mA s/rad.
TG_SEARCH_RANGE = (1e-5, 1e2)
#: The gain margin of the alternative PG rule, dB.
PG_MARGIN_DB = FORCE_GAIN_MARGIN_DB


@dataclass(frozen=True)
class JointGains:
    """One joint's TG and PG, the rules that chose them and the closed loop's damping."""

    TG: float
    PG: float
    TG_rule: str
    PG_rule: str
    TG_why_not_thesis: str
    PG_why_not_thesis: str
    min_damping: float
    params: ParameterSet


def best_damping_rate_gain(p: ParameterSet) -> tuple[float, float]:
    """The TG that maximises the rate loop's least damping ratio, and that damping."""
    L = rate_loop_open(p)

    def cost(log_tg):
        return -min_damping(rl.closed_loop_poles(L, 10.0 ** log_tg))

    lo, hi = (math.log10(v) for v in TG_SEARCH_RANGE)
    grid = np.linspace(lo, hi, 57)
    values = [cost(x) for x in grid]
    k = int(np.argmin(values))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    best = scipy.optimize.minimize_scalar(cost, bounds=(a, b), method="bounded",
                                          options={"xatol": 1e-4})
    x = best.x if best.fun <= values[k] else grid[k]
    return float(10.0 ** x), -float(cost(x))


def margin_position_gain(p: ParameterSet, TG: float, margin_db: float = PG_MARGIN_DB
                         ) -> float:
    """PG a gain margin ``margin_db`` below the position loop's stability limit.

    Raises
    ------
    DesignError
        When the position loop is stable at no PG, or at every PG of the search.
    """
    L = position_loop_open(p, TG)
    try:
        k_max = rl.max_stable_gain(L, gain_range=PG_SEARCH_RANGE)
    except ValueError as exc:
        raise DesignError(f"PG margin rule: {exc}") from None
    if not np.isfinite(k_max):
        raise DesignError(f"PG margin rule: the position loop is stable at every PG in "
                          f"{PG_SEARCH_RANGE}: no margin to keep")
    return float(k_max / 10 ** (margin_db / 20.0))


#: What a joint's gains follow from besides its values: the loops, the root loci and the
#: rules (patterns in the package folder, as the loops' matrix cache files them).
GAIN_SOURCES = ("model/*.py", "analysis/*.py", "design/*.py", "params.py",
                "validated_fields.py", "computer/rig_interface.py")


#: What the cache keeps of a joint's gains: every field but the designed set.
_GAIN_NAMES = tuple(f.name for f in dataclasses.fields(JointGains) if f.name != "params")


@functools.cache
def _gain_inputs() -> tuple[str, str]:
    # once a process: the sources' digest and python-control's version (not its import)
    return (sources_digest(patterns=GAIN_SOURCES), importlib.metadata.version("control"))


def joint_gains(p: ParameterSet, zeta: float = PG_TARGET_ZETA) -> JointGains:
    """TG and PG of one joint's servo: the thesis's rules, else the stated alternatives.

    Kept in the loops' cache folder (:func:`~hydroservo.model.matrix_cache.cached_values`:
    the rules take about a second an arm and import python-control, which every worker of
    a sweep would pay again); a refusal is not kept.

    Raises
    ------
    DesignError
        When even the alternatives find no gain (the message says which and why).
    """
    sources, control = _gain_inputs()
    got = cached_values("joint-gains", {"params": parameter_text(p), "zeta": float(zeta),
                                        "sources": sources, "control": control},
                        lambda: _designed_gains(p, zeta), _GAIN_NAMES)
    return JointGains(**got, params=p.replace(TG=got["TG"], PG=got["PG"]))


def _designed_gains(p: ParameterSet, zeta: float) -> dict:
    """:func:`joint_gains`'s values, by the rules."""
    try:
        tg = rate_gain(p).value
        tg_rule, tg_why = "breakaway of the hydraulic pair (thesis)", ""
    except DesignError as exc:
        tg, _ = best_damping_rate_gain(p)
        tg_rule, tg_why = "alternative: the rate loop's least damping at its largest", \
            str(exc).split("; give TG")[0]
        if tg <= TG_SEARCH_RANGE[0] * 1.01:
            tg_rule += (f" (at the search's low end, {TG_SEARCH_RANGE[0]:g}: rate feedback "
                        "adds no damping here)")
    try:
        pg = position_gain(p, tg, zeta).value
        pg_rule, pg_why = f"dominant damping {zeta} (thesis)", ""
    except DesignError as exc:
        pg = margin_position_gain(p, tg)
        pg_rule, pg_why = (f"alternative: gain margin {PG_MARGIN_DB:g} dB",
                           str(exc).split("; change TG")[0])
    L = position_loop_open(p.replace(TG=tg, PG=pg), tg)
    return {"TG": float(tg), "PG": float(pg), "TG_rule": tg_rule, "PG_rule": pg_rule,
            "TG_why_not_thesis": tg_why, "PG_why_not_thesis": pg_why,
            "min_damping": float(min_damping(rl.closed_loop_poles(L, pg)))}
