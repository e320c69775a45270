"""The nonlinear servo's coefficients, derived from the linear model, and its closed forms.

The equations, constraints and defaults are in ``docs/nonlinear.md`` (spec: physics.md).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..params import ATMOSPHERE_PSI, ParameterSet

__all__ = ["PHYSICS_FIELDS", "PhysicsCoefficients", "air_ratio",
           "equivalent_linear", "loaded_speed", "mixture_bulk_modulus", "no_load_speed",
           "null_pressure_abs", "physics_coefficients", "stall_pressure", "vapour_floor"]

#: The order of the kernel's float parameter array (:attr:`PhysicsCoefficients.array`).
PHYSICS_FIELDS = ("Ps", "Pr", "beta", "V0", "D", "k", "G_int", "G_ext", "Tc", "Ts", "ws",
                  "b_viscous", "w_stick", "stop", "K_stop", "B_stop", "relief", "relief_slope",
                  "xs_max", "p_laminar", "I", "air", "n_air", "p_vapour", "vapour_band",
                  "stop_overrun", "backlash", "K_seal", "B_seal", "I_vane", "I_bar")

#: Rated torque of the ROTAC RN-32-1V at 1000 psi, lbf in (the thesis's actuator data).
RATED_TORQUE = 1680.0
#: A stop pressed by more than this many rated torques has broken: the vane left its travel.
STOP_OVERRUN_TORQUES = 10.0


def air_ratio(air_fraction: float) -> float:
    """Free air per volume of liquid at atmospheric pressure, ``a / (1 - a)``, from its
    volume fraction ``a`` of the mixture (what the mixture law reads)."""
    return air_fraction / (1.0 - air_fraction)


def mixture_bulk_modulus(p_abs: float, beta: float, air: float, n: float) -> float:
    """The effective bulk modulus of liquid with free air at absolute pressure ``p_abs``.

    ``beta (1 + g) / (1 + g beta / (n P))`` with ``g = air (P0 / P)**(1/n)`` the free air's
    volume per liquid volume at ``P`` (``air``: :func:`air_ratio`, at ``P0`` one
    atmosphere; ``n`` the polytropic index): the mixture's volume over its compliance,
    ``(V_l + V_g) / (V_l / beta + V_g / (n P))``. It tends to ``beta`` at high pressure and
    is ``beta`` itself, exactly, without air; it collapses toward ``n P`` as the air
    expands at low pressure. Plain arithmetic on floats: the kernel compiles this same
    function (:mod:`hydroservo.sim.servo`).
    """
    if air == 0.0:
        return beta
    ratio = ATMOSPHERE_PSI / p_abs
    # (x**1.0 is x exactly: the isothermal default skips the power, not a bit changes.)
    gas = air * (ratio if n == 1.0 else ratio ** (1.0 / n))
    return beta * (1.0 + gas) / (1.0 + gas * beta / (n * p_abs))


def vapour_floor(p: float, p_vapour: float, band: float) -> float:
    """A chamber's gauge pressure floored smoothly at the vapour pressure (absolute).

    ``p`` is the chamber's state (gauge); at or above ``p_vapour + band`` absolute it is the
    pressure itself (returned unchanged, bit for bit); below, ``p_vapour + band exp((P -
    p_vapour - band) / band)`` absolute, which meets it with value and slope and never
    reaches the vapour pressure. The state below the floor is the cavity: how much more
    fluid the chamber must take in before its pressure rises again.
    """
    top = p_vapour + band
    x = p + ATMOSPHERE_PSI
    if x >= top:
        return p
    return p_vapour + band * math.exp((x - top) / band) - ATMOSPHERE_PSI


def null_pressure_abs(p: ParameterSet) -> float:
    """The chambers' absolute pressure at null, mid-supply, psi."""
    return 0.5 * (p.Ps + p.Pr) + ATMOSPHERE_PSI


class PhysicsCoefficients:
    """The nonlinear plant's coefficients of one parameter set, derived once.

    Attributes
    ----------
    k : float
        Orifice coefficient, in**3/(s mA psi**0.5): ``k sqrt((Ps - Pr)/2) = KS``.
    V0 : float
        Chamber volume at null, in**3 (``beta_null C`` unless given).
    beta : float
        The liquid's bulk modulus in use, psi (``p.beta``; when V0 is given, the one whose
        mixture with the set's free air has ``beta_null = V0 / C``).
    beta_null : float
        The effective bulk modulus at the null pressure (:func:`mixture_bulk_modulus` at
        mid-supply), psi: the linear model's ``C`` is ``V0 / beta_null``. Without free air
        it is ``beta``.
    air : float
        Free air per liquid volume at one atmosphere (:func:`air_ratio`).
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
        self.air = air_ratio(p.air_fraction)
        n, null = p.polytropic_index, null_pressure_abs(p)
        if p.V0 is None:
            self.beta = p.beta
            self.beta_null = mixture_bulk_modulus(null, p.beta, self.air, n)
            # V0 = beta_null C: the oil spring at null is the linear model's 2/C (without
            # air beta_null is beta itself, so V0 = beta C as before, bit for bit).
            self.V0 = self.beta_null * p.C
        else:
            self.V0, self.beta_null = p.V0, p.V0 / p.C
            self.beta = self._liquid_modulus(p, null)
        if not self.V0 - p.D * p.vane_stop_rad > 0.0:
            key = "vane_stop_rad" if p.V0 is None else "V0"
            why = ""
            if p.V0 is None and self.air and p.beta * p.C - p.D * p.vane_stop_rad > 0.0:
                # The liquid alone would do: the free air at a low null pressure makes the
                # mixture so soft that C asks for a small volume.
                key = "air_fraction"
                why = (f"; the free air brings the modulus at the null pressure "
                       f"{null:.4g} psi absolute down to {self.beta_null:.4g} psi, and V0 = "
                       "beta_null C: less air, a higher supply Ps, or V0 given")
            raise ParameterError(key, getattr(p, key),
                                 f"a chamber volume V0 - D th turns negative inside the travel "
                                 f"(V0 = {self.V0:.4g} in**3, D = {p.D:.4g} in**3/rad, stops at "
                                 f"+-{p.vane_stop_rad:.4g} rad): V0 must exceed D times the stop "
                                 f"angle{why}", p.name)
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
            "air": self.air, "n_air": p.polytropic_index,
            "p_vapour": p.vapour_pressure_psia, "vapour_band": p.vapour_band_psi,
            "stop_overrun": STOP_OVERRUN_TORQUES * RATED_TORQUE / p.stop_stiffness,
            "backlash": p.backlash_rad, "K_seal": self.K_seal, "B_seal": self.B_seal,
            "I_vane": self.I_vane, "I_bar": self.I_bar,
        }
        self.array = np.array([values[name] for name in PHYSICS_FIELDS], dtype=float)

    def _liquid_modulus(self, p: ParameterSet, null: float) -> float:
        """The liquid's modulus whose mixture with the free air has ``V0 / C`` at null (the
        mixture law solved for ``beta``); ``V0 / C`` itself without air."""
        target = self.beta_null
        if not self.air:
            return target
        gas = self.air * (ATMOSPHERE_PSI / null) ** (1.0 / p.polytropic_index)
        room = 1.0 + gas - target * gas / (p.polytropic_index * null)
        if not room > 0.0:
            most = p.polytropic_index * null * (1.0 + gas) / gas
            raise ParameterError("V0", p.V0, f"V0 / C = {target:.4g} psi is stiffer than "
                                 f"any liquid with air_fraction = {p.air_fraction:g} can be at "
                                 f"the null pressure (at most {most:.4g} psi): less free air, "
                                 "or a smaller V0", p.name)
        return target / room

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
