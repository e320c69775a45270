"""Parameter sets of the servo: plain validated data with units.

A :class:`ParameterSet` holds floats in the internal unit system (inch, lbf, second, mA,
radian, psi; :mod:`hydroservo.units`) and the computer's :class:`RigInterface`. ``wH``, ``zH``
and ``KH`` are derived, never stored. The built-in sets are in :mod:`hydroservo.catalog`;
the two that need no design rule are defined here, so that reading them (``hydroservo
params``) loads no numerics.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from .computer.rig_interface import INTERFACE_KEYS, RigInterface
from .errors import ParameterError, did_you_mean
from .units import parse_value
from .validated_fields import check_fields, field_spec

__all__ = ["ATMOSPHERE_PSI", "MAX_AIR_FRACTION", "IDENTITY_RTOL", "ParameterSet",
           "parameter_fields", "interface_fields",
           "parameter_keys", "describe", "validate", "DERIVED", "DERIVED_INPUTS",
           "apply_values", "NOMINAL", "WORN_AS_READ", "PLAIN_SETS"]

#: One atmosphere, psi: the pressures of the product are gauge (``Pr`` a tank at
#: atmosphere); absolute is gauge plus this (the vapour pressure, the free air's law).
ATMOSPHERE_PSI = 14.696
#: The most free air a set may name (a volume fraction at atmospheric pressure): beyond a
#: fifth the fluid is a foam, not a liquid with entrained air.
MAX_AIR_FRACTION = 0.2

#: Relative tolerance of the thesis identities (wH^2 = 2 D^2/(I C), ...) when a file
#: gives a derived value as well; the thesis's printed digits agree to about 1e-4.
IDENTITY_RTOL = 2e-3


def _p(unit: str, doc: str, low: float | None = 0.0, high: float | None = None,
       low_open: bool = True, optional: bool = False, group: str = "plant", **kind: object):
    """Field metadata (:func:`~hydroservo.validated_fields.field_spec`): internal unit,
    description, allowed range, and the group the field is listed in.

    Every range is finite: decades either side of Table 3-1, wide enough for every study
    of the thesis and its variations, narrow enough that no product, power or inverse
    downstream overflows or divides by zero (``docs/units.md``).
    """
    return field_spec(unit, doc, low, high, low_open=low_open, optional=optional,
                      group=group, **kind)


@dataclass(frozen=True)
class ParameterSet:
    """The constants of one servo: plant, loop gains, computer and interface.

    All values are floats in the internal units given in each field's metadata
    (:func:`describe` lists them). Use :func:`load_parameters` or
    :meth:`with_overrides` to build one from user input with units.
    """

    # --- hydraulics and load (thesis Table 3-1)
    C: float = field(metadata=_p("inch**3/psi", "fluid capacitance of the actuator volume",
                                  1e-9, 1.0))
    D: float = field(metadata=_p("inch**3/radian", "vane displacement", 1e-3, 1e3))
    I: float = field(metadata=_p("lbf*inch*s**2", "inertia of arm and sensor about the axis",
                                  1e-3, 1e5))
    RL: float = field(metadata=_p("psi*s/inch**3", "leakage resistance of the vane seal",
                                   1e-2, 1e13))
    KS: float = field(metadata=_p("inch**3/(mA*s)", "servovalve flow gain", 1e-3, 1e3))
    # --- servovalve
    wV: float = field(metadata=_p("rad/s", "servovalve resonance", 1.0, 1e5))
    zV: float = field(metadata=_p("", "servovalve damping ratio", 1e-3, 10.0))
    # --- rate and position loops (analog on the rig)
    wF: float = field(metadata=_p("rad/s", "tachometer lag filter", 1.0, 1e5, group="loops"))
    wD: float = field(metadata=_p("rad/s", "lead (zero) of the rate lead/lag", 1e-2, 1e5,
                                   group="loops"))
    wG: float = field(metadata=_p("rad/s", "lag (pole) of the rate lead/lag", 1e-2, 1e5,
                                   group="loops"))
    TG: float = field(metadata=_p("mA*s/rad", "rate feedback gain", 0.0, 1e3, low_open=False,
                                  group="loops"))
    PG: float = field(metadata=_p("mA/rad", "position feedback gain", 0.0, 1e4, low_open=False,
                                  group="loops"))
    # --- force sensor and force loops
    KC: float = field(metadata=_p("lbf/rad", "force sensor stiffness (tip force per rad)",
                                  1.0, 1e9, group="force"))
    R: float = field(metadata=_p("inch", "radius of the sensor tip", 1e-2, 1e3, group="force"))
    FG1: float = field(metadata=_p("mA/lbf", "direct force feedback gain to the valve",
                                   0.0, 10.0, low_open=False, group="force"))
    FG: float = field(metadata=_p("rad/(s*lbf)", "force-to-rate gain in the computer",
                                  0.0, 10.0, low_open=False, group="force"))
    PF: float = field(default=0.0, metadata=_p(
        "mA/psi", "load-pressure feedback gain (0 on the rig; the thesis compared it)",
        0.0, 10.0, low_open=False, group="loops"))
    update_lag_factor: float = field(default=1.0, metadata=_p(
        "", "lag pole wUP = factor * update_hz (rad/s) in the continuous analysis; "
        "the thesis uses 1", 1e-3, 1e3, group="computer"))
    # --- force sensor rating (thesis: 1000 microstrain at 100 lb, full scale 110 lb, FS 3)
    sensor_full_scale_lb: float = field(default=110.0, metadata=_p(
        "lbf", "force sensor full scale", 1e-3, 1e6, group="force"))
    sensor_safety_factor: float = field(default=3.0, metadata=_p(
        "", "force sensor factor of safety (its load limit is full scale times this)",
        low=1.0, high=1e3, low_open=False, group="force"))
    # --- physical limits (None: no limit)
    pressure_limit_psi: float | None = field(default=None, metadata=_p(
        "psi", "load pressure limit (hardware maximum)", 0.0, 1e6, optional=True,
        group="limits"))
    current_limit_mA: float | None = field(default=None, metadata=_p(
        "mA", "servovalve current limit (rated current)", 0.0, 1e5, optional=True,
        group="limits"))

    # --- the servo's own physics: the nonlinear plant (docs/nonlinear.md has every source)
    plant: str = field(default="linear", metadata=_p(
        "", "the plant simulations use: 'linear' (the thesis's model, with its ideal "
        "limits) or 'nonlinear' (orifices, chambers, friction, stops)", None,
        group="physics", kind="str", choices=("linear", "nonlinear")))
    Ps: float = field(default=1200.0, metadata=_p(
        "psi", "supply pressure (the rig's stated maximum; a valve cannot exceed it)",
        1.0, 1e6, group="physics"))
    Pr: float = field(default=0.0, metadata=_p(
        "psi", "return pressure (gauge; the tank)", 0.0, 1e6, low_open=False,
        group="physics"))
    beta: float = field(default=378e3, metadata=_p(
        "psi", "effective bulk modulus of the fluid (FYRQUEL 220)", 1e2, 1e8,
        group="physics"))
    V0: float | None = field(default=None, metadata=_p(
        "inch**3", "chamber volume at null ('none': beta C, which fixes C)", 1e-9, 1e6,
        optional=True, group="physics"))
    leak_external_share: float = field(default=0.0, metadata=_p(
        "", "share of the leakage 1/RL through the shaft seals (0: all across the vane)",
        0.0, 1.0, low_open=False, group="physics"))
    clearance_ratio: float = field(default=1.0, metadata=_p(
        "", "vane seal clearance over the nominal (wear; leakage grows as its cube)",
        0.0, 100.0, group="physics"))
    Tc: float = field(default=0.0, metadata=_p(
        "lbf*inch", "Coulomb friction torque of the vane seal (0: none)", 0.0, 1e6,
        low_open=False, group="physics"))
    Ts: float = field(default=0.0, metadata=_p(
        "lbf*inch", "breakaway (static) friction torque of the vane seal, >= Tc", 0.0, 1e6,
        low_open=False, group="physics"))
    ws: float = field(default=0.05, metadata=_p(
        "rad/s", "Stribeck speed: breakaway falls to Coulomb over about this speed",
        1e-6, 1e3, group="physics"))
    b_viscous: float = field(default=0.0, metadata=_p(
        "lbf*inch*s/radian", "viscous friction of the vane seal", 0.0, 1e7, low_open=False,
        group="physics"))
    w_stick: float = field(default=1e-3, metadata=_p(
        "rad/s", "stick band: below this speed the seal holds (creep at most this fast)",
        1e-7, 1.0, group="physics"))
    vane_stop_rad: float = field(default=2.443, metadata=_p(
        "rad", "hard stops at +- this angle (140 deg: the ROTAC single vane's 280 deg)",
        1e-3, 3.2, group="physics"))
    stop_stiffness: float = field(default=1.68e6, metadata=_p(
        "lbf*inch/radian", "stiffness of the vane stops (rated torque over 1 mrad)", 1.0,
        1e10, group="physics"))
    stop_damping_ratio: float = field(default=0.5, metadata=_p(
        "", "damping ratio of the arm on a stop", 0.0, 10.0, low_open=False,
        group="physics"))
    relief_crack_psi: float | None = field(default=None, metadata=_p(
        "psi", "cracking load pressure of a cross-port relief ('none': no relief)", 0.0,
        1e6, optional=True, group="physics"))
    relief_slope: float = field(default=0.1, metadata=_p(
        "inch**3/(psi*s)", "relief flow per psi above cracking", 1e-9, 1e3,
        group="physics"))
    # --- the fluid at low and high pressure: cavitation and over-pressure, integrated
    # through (docs/nonlinear.md, "Cavitation and over-pressure")
    air_fraction: float = field(default=0.005, metadata=_p(
        "", "volume fraction of free (entrained) air in the fluid at atmospheric pressure "
        "(0: none; the effective bulk modulus then is beta at every pressure)", 0.0,
        MAX_AIR_FRACTION, low_open=False, group="physics"))
    polytropic_index: float = field(default=1.0, metadata=_p(
        "", "polytropic index of the free air (1: isothermal, 1.4: adiabatic)", 1.0, 1.4,
        low_open=False, group="physics"))
    vapour_pressure_psia: float = field(default=0.1, metadata=_p(
        "psi", "vapour pressure of the fluid, absolute: a chamber's absolute pressure is "
        "floored there (cavitation); below the return's absolute pressure", 1e-6, 1e3,
        low_open=False, group="physics"))
    vapour_band_psi: float = field(default=0.1, metadata=_p(
        "psi", "width of the vapour floor's smooth blend: a chamber within this of the "
        "vapour pressure is cavitating", 1e-6, 100.0, low_open=False, group="physics"))
    actuator_rating_psi: float = field(default=1000.0, metadata=_p(
        "psi", "the actuator's rated operating pressure (ROTAC RN-32-1V: 1000 psi); runs "
        "report their chamber pressures against it", 1.0, 1e6, group="physics"))
    orifice_laminar_psi: float = field(default=10.0, metadata=_p(
        "psi", "orifice drop below which the square-root law turns laminar (regularised)",
        1e-3, 1e4, group="physics"))
    backlash_rad: float = field(default=0.0, metadata=_p(
        "rad", "backlash from seal flexion: total dead band between vane and bar (0: a "
        "rigid vane-bar coupling, the plant without the vane's own state)", 0.0, 0.5,
        low_open=False, group="physics"))
    seal_stiffness: float = field(default=1.68e6, metadata=_p(
        "lbf*inch/radian", "vane-bar coupling stiffness outside the backlash band (rated "
        "torque over 1 mrad)", 1.0, 1e10, group="physics"))
    seal_damping_ratio: float = field(default=0.5, metadata=_p(
        "", "damping ratio of the vane-bar coupling outside the backlash band", 0.0, 10.0,
        low_open=False, group="physics"))
    vane_inertia_share: float = field(default=0.1, metadata=_p(
        "", "share of the inertia I on the vane's side of the backlash (the rest: bar and "
        "sensor)", 1e-3, 0.999, group="physics"))

    #: The computer: A/D, D/A, FEEL's shifts and the update rate (its fields are parameters
    #: too: ``--set shftp=7``, a TOML ``[interface]`` table). Its ``force_shift`` is not
    #: FG's: a digital run takes the shift from FG
    #: (:func:`hydroservo.sim.scenarios.digital_interface`).
    interface: RigInterface = field(default_factory=RigInterface)

    name: str = field(default="custom", compare=False)

    def __post_init__(self):
        validate(self)

    # --- derived quantities: computed, never stored
    @property
    def wH(self) -> float:
        """Hydraulic resonance, rad/s: wH^2 = 2 D^2 / (I C)."""
        return math.sqrt(2.0 * self.D**2 / (self.I * self.C))

    @property
    def zH(self) -> float:
        """Hydraulic damping ratio: 2 zH wH = 2 / (RL C)."""
        return 1.0 / (self.RL * self.C * self.wH)

    @property
    def KH(self) -> float:
        """Actuator rate gain, rad/(s mA): KH = KS / D."""
        return self.KS / self.D

    @property
    def update_hz(self) -> float:
        """Computer program update rate, Hz (``interface.update_hz``)."""
        return self.interface.update_hz

    @property
    def wUP(self) -> float:
        """Update-rate lag pole of the continuous analysis, rad/s."""
        return self.update_lag_factor * self.update_hz

    def replace(self, **values: object) -> ParameterSet:
        """A copy with some values replaced (internal units; interface fields too); validated."""
        iface = {k: values.pop(k) for k in list(values) if k in INTERFACE_KEYS}
        if iface:
            values["interface"] = self.interface.replace(**iface)
        return dataclasses.replace(self, **values)

    def with_overrides(self, overrides: Mapping[str, object], source: str = "--set"
                       ) -> ParameterSet:
        """A copy with values from user input (numbers or strings with units).

        Accepts every field name and the derived ``zH`` (sets RL) and ``wH`` is rejected
        (it follows from C, D and I). ``"none"`` clears an optional limit.
        """
        return apply_values(self, overrides, source)

    def to_dict(self) -> dict[str, float | None | str]:
        """Plain values (internal units) plus the derived wH, zH, KH, for JSON."""
        out: dict[str, float | None | str] = {"name": self.name}
        for f in parameter_fields():
            out[f.name] = getattr(self, f.name)
        out.update({key: getattr(self.interface, key) for key in INTERFACE_KEYS})
        out.update({key: getattr(self, key) for key in DERIVED})
        return out


def parameter_fields() -> tuple[dataclasses.Field, ...]:
    """The fields of :class:`ParameterSet` that are physical values (not ``name``, not the
    ``interface``, whose fields :func:`interface_fields` gives)."""
    return tuple(f for f in dataclasses.fields(ParameterSet)
                 if f.name not in ("name", "interface"))


def interface_fields() -> tuple[dataclasses.Field, ...]:
    """The fields of :class:`RigInterface` that are parameters (all but ``force_shift``)."""
    return tuple(f for f in dataclasses.fields(RigInterface) if f.name in INTERFACE_KEYS)


def parameter_keys() -> tuple[str, ...]:
    """Every key a user may set: the fields, the interface's, and wH, zH, KH.

    Returns
    -------
    tuple of str
    """
    return (*(f.name for f in parameter_fields()), *INTERFACE_KEYS, *DERIVED_INPUTS)


def describe() -> list[dict[str, object]]:
    """One row per parameter: name, internal unit, description, range."""
    return [{"name": f.name, **f.metadata} for f in (*parameter_fields(), *interface_fields())]


def validate(params: ParameterSet, source: str | None = None) -> None:
    """Check every value's kind and range (:func:`~hydroservo.validated_fields.check_fields`)
    and the loop's structural rules.

    Parameters
    ----------
    params : ParameterSet
    source : str, optional
        Where the values came from (default the set's name), for the message.

    Raises
    ------
    ParameterError
        Naming the parameter, its value and the rule it breaks.
    """
    source = source or params.name
    check_fields(params, ParameterError, source)
    if not params.Ps > params.Pr:
        raise ParameterError("Ps", params.Ps, f"the supply must lie above the return "
                             f"pressure Pr = {params.Pr} psi", source)
    if not params.vapour_pressure_psia < params.Pr + ATMOSPHERE_PSI:
        raise ParameterError("vapour_pressure_psia", params.vapour_pressure_psia,
                             f"the vapour pressure must lie below the return's absolute "
                             f"pressure, Pr + 1 atm = {params.Pr + ATMOSPHERE_PSI:.6g} psi (a "
                             "fluid that boils at the tank is no hydraulic fluid)", source)
    if not params.Ts >= params.Tc:
        raise ParameterError("Ts", params.Ts, f"the breakaway torque must be at least the "
                             f"Coulomb torque Tc = {params.Tc} lbf in", source)
    if not params.wD < params.wG:
        raise ParameterError("wD", params.wD,
                             f"the lead zero must lie below the lag pole wG = {params.wG} "
                             "rad/s (a lead/lag filter)", source)


# --------------------------------------------------------------------------- building

#: The derived quantities: unit and description (computed from the fields, never stored).
DERIVED = {
    "wH": ("rad/s", "hydraulic resonance, wH^2 = 2 D^2/(I C) (derived)"),
    "zH": ("", "hydraulic damping ratio, 2 zH wH = 2/(RL C) (derived)"),
    "KH": ("rad/(s*mA)", "actuator rate gain, KH = KS/D (derived)"),
    "wUP": ("rad/s", "update-rate lag pole, update_lag_factor * update_hz (derived)"),
}
#: Derived quantities a user may give: zH sets RL; wH and KH are checked against the rest.
DERIVED_INPUTS = ("wH", "zH", "KH")


def apply_values(base: ParameterSet, values: Mapping[str, object], source: str,
                 lines: Mapping[str, int] | None = None, name: str | None = None
                 ) -> ParameterSet:
    """Apply user values (numbers or strings with units) to ``base``.

    Parameters
    ----------
    base : ParameterSet
    values : mapping of str to object
        Parameter and interface keys (:func:`parameter_keys`); ``zH`` sets RL, ``wH`` and
        ``KH`` are checked against the rest.
    source : str
        Where the values come from (``"--set"``, a file name), for the error message.
    lines : mapping of str to int, optional
        The line of each key in the file.
    name : str, optional
        The new set's name (default the base's).

    Returns
    -------
    ParameterSet

    Raises
    ------
    ParameterError
        Naming the key, the value, the rule and ``source:line``.
    """
    lines = lines or {}
    fields = {f.name: f for f in (*parameter_fields(), *interface_fields())}

    def where(key):
        return f"{source}:{lines[key]}" if key in lines else source

    new: dict[str, float | None] = {}
    derived: dict[str, float] = {}
    for key, raw in values.items():
        if key in DERIVED_INPUTS:
            derived[key] = parse_value(raw, DERIVED[key][0], key, where(key), low=0.0,
                                       low_open=True, doc=DERIVED[key][1])
            continue
        if key not in fields:
            known = ", ".join(sorted([*fields, *DERIVED_INPUTS]))
            hint = did_you_mean(key, [*fields, *DERIVED_INPUTS])
            raise ParameterError(key, raw, f"unknown parameter{hint} (known: {known})",
                                 where(key))
        meta = fields[key].metadata
        new[key] = parse_value(raw, meta["unit"], key, where(key), kind=meta["kind"],
                               low=meta["low"], high=meta["high"], low_open=meta["low_open"],
                               optional=meta["optional"], doc=meta["doc"])
    try:
        params = base.replace(name=name or base.name, **new)
    except ParameterError as exc:
        raise ParameterError(exc.key, exc.value, exc.rule, where(exc.key)) from None
    if "zH" in derived:
        # zH is the seal leakage in disguise: 2 zH wH = 2/(RL C) fixes RL.
        zH = derived.pop("zH")
        if not zH > 0:
            raise ParameterError("zH", zH, "must be > 0", where("zH"))
        if "RL" in new:
            _check_identity("zH", zH, params.zH, "2 zH wH = 2/(RL C)", where("zH"))
        else:
            params = params.replace(RL=1.0 / (zH * params.wH * params.C))
    if "wH" in derived:
        _check_identity("wH", derived["wH"], params.wH, "wH^2 = 2 D^2/(I C)", where("wH"))
    if "KH" in derived:
        _check_identity("KH", derived["KH"], params.KH, "KH = KS/D", where("KH"))
    return params


def _check_identity(key, given, computed, rule, source):
    if not math.isclose(given, computed, rel_tol=IDENTITY_RTOL):
        raise ParameterError(key, given,
                             f"disagrees with the identity {rule}, which gives {computed:.6g} "
                             f"from the other parameters (tolerance {IDENTITY_RTOL:.0e})", source)


# --------------------------------------------------------------------------- built-in sets


#: Thesis Table 3-1, the bench rig as designed.
NOMINAL = ParameterSet(
    C=8.02e-5, D=1.88, I=57.1, RL=634.7, KS=4.324,
    wV=502.0, zV=0.5,
    wF=490.0, wD=29.53, wG=628.3, TG=0.5, PG=14.6,
    KC=48165.37, R=30.0, FG1=0.00167, FG=0.0099,
    pressure_limit_psi=1200.0, interface=RigInterface(update_hz=200.0),
    name="nominal",
)


#: The worn-seal set exactly as read from the figure legends (zH about 0.9).
WORN_AS_READ = apply_values(
    NOMINAL,
    {"zH": 0.9, "PG": 30.1, "TG": 2.5, "FG1": 0.0, "FG": 0.0024, "KC": 30000.0,
     "update_hz": 2000.0},
    "worn-as-read", name="worn-as-read",
)


#: The built-in sets defined without a design rule (``worn`` needs one: the catalog).
PLAIN_SETS = {"nominal": NOMINAL, "worn-as-read": WORN_AS_READ}
