"""The nonlinear plant linearized at null: the check that it is the thesis's linear model.

``docs/nonlinear.md`` states the result.
"""

from __future__ import annotations

import numpy as np

from ..lazy import lazy_import
from ..model.physics import physics_coefficients
from ..model.plant import actuator, servovalve
from ..params import ParameterSet
from .blocks import PLANT_SERVO, Plant
from .kernel import plant_rhs

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")

__all__ = ["PLANT_INPUTS", "PLANT_STATES", "linearize_physics"]

#: The open-loop plant's states and inputs as :func:`linearize_physics` orders them.
PLANT_STATES = ("th", "th_dot", "dP", "xs", "xs_dot", "P_mean")
PLANT_INPUTS = ("i", "T_ext")
#: Difference steps of the central quotients, per state and input (in their units: rad,
#: rad/s, psi, mA, mA/s, psi, mA, lbf in): small against the null's scales (600 psi, a
#: fraction of a radian), large against round-off.
_STEPS = np.array([1e-6, 1e-6, 1e-3, 1e-6, 1e-3, 1e-3, 1e-6, 1e-3])


def _open_loop(p: ParameterSet):
    """``M`` of the open plant in ``z = [PLANT_STATES; PLANT_INPUTS; 1]`` (the valve and the
    arm's rows from the linear blocks, the chambers' rows left to the nonlinear plant)."""
    nz = len(PLANT_STATES) + len(PLANT_INPUTS) + 1
    M = np.zeros((nz, nz))
    act, valve = actuator(p), servovalve(p)
    a_idx = [PLANT_STATES.index(s) for s in ("th", "th_dot", "dP")]
    M[np.ix_(a_idx[:2], a_idx)] = np.asarray(act.A)[:2]
    M[a_idx[1], len(PLANT_STATES) + 1] = np.asarray(act.B)[1, 1]
    v_idx = [PLANT_STATES.index(s) for s in ("xs", "xs_dot")]
    M[np.ix_(v_idx, v_idx)] = np.asarray(valve.A)
    M[v_idx, len(PLANT_STATES)] = np.asarray(valve.B)[:, 0]
    return M


def linearize_physics(p: ParameterSet) -> ct.StateSpace:
    """The nonlinear servo plant linearized at null, as a python-control system.

    At ``xs = 0``, ``P1 = P2 = (Ps + Pr)/2``, ``th = th' = 0``, no load: central
    differences of the engine's own right-hand side
    (:func:`hydroservo.sim.kernel.plant_rhs`, with the nonlinear plant).

    Parameters
    ----------
    p : ParameterSet
        Friction off for the comparison with the linear model (its stick band is a steep
        viscous slope at zero speed).

    Returns
    -------
    control.StateSpace
        Inputs ``i`` (mA), ``T_ext`` (lbf in); outputs ``th``, ``dP``; states
        :data:`PLANT_STATES` (``P_mean``: the mean chamber pressure's offset from
        mid-supply, the mode neither input excites at null).

    Examples
    --------
    >>> import hydroservo as hs
    >>> sys = hs.linearize_physics(hs.load_parameters("nominal"))
    >>> sys.nstates
    6
    """
    c = physics_coefficients(p)
    M = _open_loop(p)
    nz = M.shape[0]
    idx = np.array([PLANT_STATES.index(s) for s in ("th", "th_dot", "dP", "xs", "P_mean")],
                   dtype=np.int64)
    none, law = np.zeros(nz), np.array([0, 1.0, 0.0, np.inf, 0.0])
    plant = Plant(PLANT_SERVO, idx, c.array)

    def f(z):
        out = np.empty(nz)
        plant_rhs(M, z, none, none, law, plant, out)
        return out

    z0 = np.zeros(nz)
    z0[-1] = 1.0
    n = len(PLANT_STATES)
    J = np.zeros((n, nz - 1))
    for col in range(nz - 1):
        h = _STEPS[col]
        up, down = z0.copy(), z0.copy()
        up[col] += h
        down[col] -= h
        J[:, col] = (f(up)[:n] - f(down)[:n]) / (2.0 * h)
    outputs = [PLANT_STATES.index("th"), PLANT_STATES.index("dP")]
    C = np.eye(n)[outputs]
    return ct.ss(J[:, :n], J[:, n:], C, np.zeros((2, 2)), inputs=list(PLANT_INPUTS),
                 outputs=["th", "dP"], states=list(PLANT_STATES), name="nonlinear_plant")
