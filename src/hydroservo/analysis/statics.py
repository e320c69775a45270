"""Static (DC) facts of the loops: contact stiffness, droop, the force a loop rests at."""

from __future__ import annotations

import functools
import math

import numpy as np

from ..lazy import lazy_import
from ..model.control_laws import ForceLaw
from ..model.loops import loop_matrices
from ..params import ParameterSet

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")

__all__ = ["droop_lead_rad", "droop_rad_per_lb", "resting_force", "static_contact_stiffness",
           "static_force"]


@functools.lru_cache(maxsize=256)
def static_contact_stiffness(p: ParameterSet) -> float:
    """Static contact force per rad of position command, F/thc, lbf/rad.

    The DC gain from ``thc`` to ``F`` of :func:`hydroservo.model.loops.servo_loop` in contact: the
    sensor spring KC in series with the servo's leakage droop,
    ``1 / (1/KC + R / (D RL KS PG))``.

    Parameters
    ----------
    p : ParameterSet

    Returns
    -------
    float
    """
    sys = loop_matrices(p, "servo", contact=True)
    dc = sys.D - sys.C @ np.linalg.solve(sys.A, sys.B)
    return float(dc[sys.outputs.index("F"), sys.inputs.index("thc")])


def droop_lead_rad(p: ParameterSet, force_lb: float) -> float:
    """Position-command lead over the arm needed to hold a force at the sensor, rad.

    In steady contact ``thc = F / K_static`` and the arm sits ``F / KC`` into the sensor
    spring, so the lead is ``(1/K_static - 1/KC) F`` with K_static the servo's DC gain
    (:func:`static_contact_stiffness`): every path of the model that makes the servo droop
    (seal leakage, load-pressure feedback ``PF``, the direct force path ``FG1``) is in it.

    Parameters
    ----------
    p : ParameterSet
    force_lb : float

    Returns
    -------
    float
    """
    return (1.0 / static_contact_stiffness(p) - 1.0 / p.KC) * force_lb


def droop_rad_per_lb(sys: ct.StateSpace) -> float:
    """Static deflection of the servoed arm per lbf held at the sensor, rad/lbf (>= 0).

    The DC gain th/F_load of a closed servo loop (a strategy's of
    :mod:`hydroservo.design.strategies`, or
    :func:`hydroservo.model.loops.servo_loop`): leakage, and load pressure fed back against the
    valve, make the position servo give way under a load.
    """
    return float(abs(ct.dcgain(sys["th", "F_load"])))


def static_force(p: ParameterSet, rate: float, force_setpoint_lb: float = 0.0,
                 law: ForceLaw | None = None) -> float:
    """The force at which the computer's integrator rests (``thc' = 0``), lbf.

    ``thc' = thc_rate - FG phi(iF - F_set)`` vanishes at ``F = F_set + phi^-1(rate/FG)``
    whatever the plant: for the linear law ``rate/FG + F_set``. Infinite with ``FG = 0``
    or a law whose limit is below ``rate/FG`` (no equilibrium: the force keeps growing).

    Parameters
    ----------
    p : ParameterSet
    rate : float
        Commanded rate, rad/s.
    force_setpoint_lb : float
        Force setpoint ``F_set``, lbf.
    law : ForceLaw, optional
        The force-feedback law (default linear).

    Returns
    -------
    float
    """
    return resting_force(rate, p.FG, force_setpoint_lb, law)


def resting_force(rate: float, fg: float, force_setpoint_lb: float = 0.0,
                  law: ForceLaw | None = None) -> float:
    """:func:`static_force` at a given force gain ``fg`` (rad/(s lbf)), e.g. the one a
    fixed-point force shift realises rather than the set's ``FG``.

    Examples
    --------
    >>> resting_force(0.0324, 0.0024)
    13.5
    """
    if fg <= 0:
        return math.inf if rate > 0 else math.nan
    law = ForceLaw() if law is None else law
    return force_setpoint_lb + law.inverse(rate / fg)
