"""The physical plant as named-signal state-space blocks (thesis Section 3.1, model.md).

More in ``docs/plant.md``.
"""

from __future__ import annotations

import numpy as np

from ..lazy import lazy_import
from ..params import ParameterSet

__all__ = ["ct", "NO_BARRIER_RAD", "servovalve", "actuator", "force_sensor"]

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")

#: Barrier angle that stands for "no barrier": far beyond any angle the arm can reach, rad.
NO_BARRIER_RAD = 1e3


def servovalve(p: ParameterSet) -> ct.StateSpace:
    """Second-order servovalve: xs'' = wV^2 (i - xs) - 2 zV wV xs'.

    Parameters
    ----------
    p : ParameterSet
        Uses ``wV`` (resonance, rad/s) and ``zV`` (damping ratio).

    Returns
    -------
    control.StateSpace
        Input ``i`` (mA), output ``xs`` (mA), states ``xs, xs_dot``.
    """
    A = [[0.0, 1.0], [-p.wV**2, -2.0 * p.zV * p.wV]]
    B = [[0.0], [p.wV**2]]
    C = [[1.0, 0.0]]
    return ct.ss(A, B, C, [[0.0]], inputs="i", outputs="xs", states=["xs", "xs_dot"],
                 name="servovalve")


def actuator(p: ParameterSet) -> ct.StateSpace:
    """Vane actuator and load inertia, linearized Merritt model with the pressure state.

    dP' = (2/C) (KS xs - D th' - dP/RL);  I th'' = D dP - T_ext.

    With ``T_ext = 0`` this is th'/xs = KH wH^2 / (s^2 + 2 zH wH s + wH^2).

    Returns
    -------
    control.StateSpace
        Inputs ``xs`` (mA), ``T_ext`` (lbf in); outputs ``th``, ``th_dot``, ``dP``;
        states ``th, th_dot, dP``.
    """
    k = 2.0 / p.C
    A = [[0.0, 1.0, 0.0],
         [0.0, 0.0, p.D / p.I],
         [0.0, -k * p.D, -k / p.RL]]
    B = [[0.0, 0.0],
         [0.0, -1.0 / p.I],
         [k * p.KS, 0.0]]
    return ct.ss(A, B, np.eye(3), np.zeros((3, 2)), inputs=["xs", "T_ext"],
                 outputs=["th", "th_dot", "dP"], states=["th", "th_dot", "dP"],
                 name="actuator")


def force_sensor(p: ParameterSet, contact: bool) -> ct.StateSpace:
    """Strain-gauge sensor at radius R: a unilateral spring against the barrier.

    In contact F = KC (th - thB) + F_load; in free space F = F_load (the sensor reads
    a load applied to it). The torque on the arm is T_ext = R F.

    Parameters
    ----------
    p : ParameterSet
        Uses ``KC`` (lbf/rad) and ``R`` (inch).
    contact : bool
        Whether the sensor touches the barrier (the engine switches this mode).

    Returns
    -------
    control.StateSpace
        Static block: inputs ``th, thB, F_load``; outputs ``F`` (lbf), ``T_ext`` (lbf in).
    """
    kc = p.KC if contact else 0.0
    D = [[kc, -kc, 1.0], [p.R * kc, -p.R * kc, p.R]]
    return ct.ss([], [], [], D, inputs=["th", "thB", "F_load"], outputs=["F", "T_ext"],
                 name="force_sensor")
