"""The nonlinear servo's coefficients, derived from the linear model, and its closed forms.

The equations, constraints and defaults are in ``docs/nonlinear.md`` (spec: physics.md).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..params import ParameterSet

__all__ = ["PHYSICS_FIELDS", "PhysicsCoefficients", "equivalent_linear", "loaded_speed",
           "no_load_speed", "physics_coefficients", "stall_pressure"]

#: The order of the kernel's float parameter array (:attr:`PhysicsCoefficients.array`).
PHYSICS_FIELDS = ("Ps", "Pr", "beta", "V0", "D", "k", "G_int", "G_ext", "Tc", "Ts", "ws",
                  "b_viscous", "w_stick", "stop", "K_stop", "B_stop", "relief", "relief_slope",
                  "xs_max", "p_laminar", "I", "p_vacuum", "p_over", "stop_overrun",
                  "backlash", "K_seal", "B_seal", "I_vane", "I_bar")

#: Rated torque of the ROTAC RN-32-1V at 1000 psi, lbf in (the thesis's actuator data).
RATED_TORQUE = 1680.0
#: One atmosphere, psi: Pr is a gauge pressure, and a chamber cannot fall below vacuum,
#: ``Pr - 14.7 psi`` for a tank at atmosphere (the fluid cavitates, the law of the chambers
#: no longer holds).
ATMOSPHERE_PSI = 14.696
#: A stop pressed by more than this many rated torques has broken: the vane left its travel.
STOP_OVERRUN_TORQUES = 10.0


class PhysicsCoefficients:
    """The nonlinear plant's coefficients of one parameter set, derived once.

    Attributes
    ----------
    k : float
        Orifice coefficient, in**3/(s mA psi**0.5): ``k sqrt((Ps - Pr)/2) = KS``.
    V0 : float
        Chamber volume at null, in**3 (``beta C`` unless given).
    beta : float
        Bulk modulus in use, psi (``V0 / C`` when V0 is given).
    G_int, G_ext : float
        Leakage conductances across the vane and per chamber at the shaft, in**3/(s psi):
        ``G_int + G_ext/2 = clearance_ratio**3 / RL`` for the internal share.
    array : np.ndarray
        The values in :data:`PHYSICS_FIELDS` order, for the compiled right-hand side.
    I_vane, I_bar, K_seal, B_seal : float
        With backlash (``backlash_rad > 0``): the inertias either side of the dead band,
        lbf in s**2, and the coupling's stiffness and damping outside it.
    """

    def __init__(self, p: ParameterSet):
        span = p.Ps - p.Pr
        self.k = p.KS / math.sqrt(span / 2.0)
        self.V0 = p.beta * p.C if p.V0 is None else p.V0
        self.beta = p.beta if p.V0 is None else p.V0 / p.C
        if not self.V0 - p.D * p.vane_stop_rad > 0.0:
            key = "vane_stop_rad" if p.V0 is None else "V0"
            raise ParameterError(key, getattr(p, key),
                                 f"a chamber volume V0 - D th turns negative inside the travel "
                                 f"(V0 = {self.V0:.4g} in**3, D = {p.D:.4g} in**3/rad, stops at "
                                 f"+-{p.vane_stop_rad:.4g} rad): V0 must exceed D times the stop "
                                 "angle", p.name)
        conductance = 1.0 / p.RL
        wear = p.clearance_ratio**3  # laminar leakage through a gap grows with its cube
        self.G_int = (1.0 - p.leak_external_share) * conductance * wear
        # Each chamber leaks P/RLe to the drain; the load pressure sees half of each.
        self.G_ext = 2.0 * p.leak_external_share * conductance
        self.K_stop = p.stop_stiffness
        self.B_stop = 2.0 * p.stop_damping_ratio * math.sqrt(p.stop_stiffness * p.I)
        # Backlash (off at 0): the vane (share of I, the chambers, friction and stops) and
        # the bar (the rest, the sensor and the load) coupled by a dead-band spring-damper
        # damped at seal_damping_ratio on the two inertias' reduced inertia.
        self.I_vane = p.vane_inertia_share * p.I
        self.I_bar = p.I - self.I_vane
        reduced = self.I_vane * self.I_bar / p.I
        self.K_seal = p.seal_stiffness
        self.B_seal = 2.0 * p.seal_damping_ratio * math.sqrt(p.seal_stiffness * reduced)
        self.params = p
        values = {
            "Ps": p.Ps, "Pr": p.Pr, "beta": self.beta, "V0": self.V0, "D": p.D, "k": self.k,
            "G_int": self.G_int, "G_ext": self.G_ext, "Tc": p.Tc, "Ts": p.Ts, "ws": p.ws,
            "b_viscous": p.b_viscous, "w_stick": p.w_stick, "stop": p.vane_stop_rad,
            "K_stop": self.K_stop, "B_stop": self.B_stop,
            "relief": math.inf if p.relief_crack_psi is None else p.relief_crack_psi,
            "relief_slope": p.relief_slope,
            "xs_max": math.inf if p.current_limit_mA is None else p.current_limit_mA,
            "p_laminar": p.orifice_laminar_psi, "I": p.I,
            "p_vacuum": p.Pr - ATMOSPHERE_PSI, "p_over": p.Ps + p.overpressure_margin_psi,
            "stop_overrun": STOP_OVERRUN_TORQUES * RATED_TORQUE / p.stop_stiffness,
            "backlash": p.backlash_rad, "K_seal": self.K_seal, "B_seal": self.B_seal,
            "I_vane": self.I_vane, "I_bar": self.I_bar,
        }
        self.array = np.array([values[name] for name in PHYSICS_FIELDS], dtype=float)

    @property
    def leakage_resistance(self) -> float:
        """The load pressure's leakage resistance at null, psi s/in**3 (RL when unworn)."""
        return 1.0 / (self.G_int + self.G_ext / 2.0)


def physics_coefficients(p: ParameterSet) -> PhysicsCoefficients:
    """The nonlinear plant's coefficients of ``p``, derived from its linear ones.

    Parameters
    ----------
    p : ParameterSet

    Returns
    -------
    PhysicsCoefficients

    Raises
    ------
    ParameterError
        When a chamber volume would turn negative inside the vane's travel.
    """
    return PhysicsCoefficients(p)


def equivalent_linear(p: ParameterSet) -> ParameterSet:
    """The linear model's set with the nonlinear plant's null behaviour.

    ``C = V0 / beta`` (C itself unless V0 is given with a beta of its own, which the
    nonlinear plant then overrides by ``V0/C``: the same C) and ``RL`` from the worn
    leakage (``clearance_ratio**3`` times the internal conductance): at
    ``clearance_ratio = 1`` this is ``p`` itself.

    Returns
    -------
    ParameterSet
    """
    c = physics_coefficients(p)
    rl = c.leakage_resistance
    return p if math.isclose(rl, p.RL, rel_tol=1e-15) else p.replace(RL=rl)


def stall_pressure(p: ParameterSet) -> float:
    """Load pressure with the valve open and the arm held, psi: ``Ps - Pr``.

    With the arm still and no leakage, the open orifice lets chamber 1 reach the supply and
    chamber 2 the return.
    """
    return p.Ps - p.Pr


def no_load_speed(p: ParameterSet, current_mA: float) -> float:
    """Arm speed with the spool held at ``current_mA`` and no load, rad/s: ``KS i / D``.

    The spool travel limit (``current_limit_mA``) caps the opening.
    """
    return loaded_speed(p, current_mA, 0.0)


def loaded_speed(p: ParameterSet, current_mA: float, load_psi: float) -> float:
    """Steady arm speed at spool opening ``current_mA`` against a load pressure, rad/s.

    ``(KS i sqrt(1 - dP/(Ps - Pr)) - G_int dP) / D`` for ``i dP >= 0`` with no external
    leakage: both orifices pass the same flow, so each drops ``(Ps - Pr - dP)/2``.

    Raises
    ------
    ParameterError
        For a load pressure beyond the stall pressure, or external leakage (which breaks
        the two orifices' symmetry: no closed form).
    """
    if p.leak_external_share:
        raise ParameterError("leak_external_share", p.leak_external_share,
                             "the closed form holds without external leakage", p.name)
    span = p.Ps - p.Pr
    if not abs(load_psi) <= span:
        raise ParameterError("load_psi", load_psi, f"beyond the stall pressure {span} psi",
                             p.name)
    lim = p.current_limit_mA
    i = current_mA if lim is None else max(-lim, min(lim, current_mA))
    c = physics_coefficients(p)
    sign = 1.0 if i >= 0 else -1.0
    flow = p.KS * i * math.sqrt(1.0 - sign * load_psi / span)
    return (flow - c.G_int * load_psi) / p.D
