"""RigInterface: the digital computer as the servo sees it (A/D, D/A, shifts, update rate).

Plain validated data, apart from the compiled FEEL update (:mod:`.interface`), so that a
parameter set is read without loading numba. The reasoning behind the inferred defaults
is in ``docs/interface.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..errors import InterfaceError
from ..validated_fields import check_fields, field_spec, range_text

__all__ = ["DEFAULT_INTERFACE", "INTERFACE_KEYS", "MAX_UPDATE_HZ", "RigInterface"]

#: The fastest program update the model represents, Hz: a 10 us cycle, ten of the PDP-9's
#: 1 us memory cycles (FEEL's own takes about 460 us). The engine steps once an update and
#: the continuous analysis puts a lag pole at ``update_lag_factor * update_hz`` (up to
#: 1e8 rad/s here); faster, the step no longer resolves the plant beside it (at 1e9 a
#: collision missed its contact, at 1e20 the exact sub-steps never ended).
MAX_UPDATE_HZ = 1e5


def _f(unit: str, doc: str, low: float | None = None, high: float | None = None,
       kind: str = "float", low_open: bool = False):
    """Field metadata (:func:`~hydroservo.validated_fields.field_spec`), listed in the
    parameter set's ``interface`` group."""
    return field_spec(unit, doc, low, high, low_open=low_open, kind=kind, group="interface")


@dataclass(frozen=True)
class RigInterface:
    """The digital computer as the servo sees it: A/D, D/A, FEEL's shifts, update rate.

    Part of every :class:`~hydroservo.params.ParameterSet` (``p.interface``); its fields are
    parameters (``--set shftp=7``, a TOML ``[interface]`` table) except ``force_shift``,
    which a digital run sets from FG (the nearest shift:
    :func:`hydroservo.sim.scenarios.digital_interface`). The update rate lives here only:
    the count arithmetic (:mod:`hydroservo.computer.scaling`) reads it from the interface.

    Attributes
    ----------
    update_hz : float
        Computer program updates per second.
    adc_bits : int
        A/D resolution (two's complement counts in ``-2**(bits-1) .. 2**(bits-1) - 1``).
    lb_per_count : float
        Force per A/D count, lbf.
    adc_offset_counts : float
        A/D offset (bias), counts.
    noise_lb : float
        Standard deviation of white noise on the force signal, lbf.
    hum_lb : float
        Amplitude of mains hum on the force signal, lbf.
    hum_hz : float
        Hum frequency, Hz.
    rad_per_count : float
        Position command per count of the 10-bit D/A (four UPCOM units), rad.
    force_shift : int
        Right shift of FORCE into INTFOR (sets FG; not a parameter).
    read_shift : int
        READ's right shift of the negated A/D buffer (6: a 12-bit A/D in an 18-bit buffer).
    shftp : int
        SHFTP, right shift of COMPOS into INTCO2.
    delay : bool
        One-update computation delay on the D/A output.
    """

    update_hz: float = field(default=2000.0, metadata=_f(
        "Hz", "computer program update rate", low=0.0, high=MAX_UPDATE_HZ, low_open=True))
    adc_bits: int = field(default=12, metadata=_f("", "A/D resolution, bits", 2, 18, "int"))
    lb_per_count: float = field(default=0.0703125, metadata=_f(
        "lbf", "force per A/D count", low=1e-6, high=1e3))
    adc_offset_counts: float = field(default=0.0, metadata=_f(
        "", "A/D offset, counts", -100.0, 100.0))
    noise_lb: float = field(default=0.0, metadata=_f(
        "lbf", "white noise on the force signal (std)", low=0.0, high=1e4))
    hum_lb: float = field(default=0.0, metadata=_f(
        "lbf", "mains hum amplitude on the force signal", low=0.0, high=1e4))
    hum_hz: float = field(default=60.0, metadata=_f("Hz", "mains hum frequency", low=0.0,
                                                          high=1e6))
    rad_per_count: float = field(default=6.912e-4, metadata=_f(
        "rad", "position command per D/A count (four UPCOM units)", low=1e-9,
        high=1.0))
    force_shift: int = field(default=4, metadata=_f(
        "", "right shift of FORCE into INTFOR (set from FG)", 0, 17, "int"))
    read_shift: int = field(default=6, metadata=_f(
        "", "READ's right shift of the A/D buffer", 0, 17, "int"))
    shftp: int = field(default=7, metadata=_f(
        "", "SHFTP, right shift of COMPOS", 0, 17, "int"))
    delay: bool = field(default=False, metadata=_f(
        "", "one-update computation delay on the D/A", kind="bool"))

    def __post_init__(self):
        check_fields(self, InterfaceError, "interface")
        if not self.adc_bits <= 18 - self.read_shift:
            low = RigInterface.__dataclass_fields__["adc_bits"].metadata["low"]
            raise InterfaceError("adc_bits", self.adc_bits,
                                 f"must be {range_text(low, 18 - self.read_shift)} (the count, "
                                 f"shifted left by read_shift = {self.read_shift}, must fit the "
                                 "18-bit A/D buffer)", "interface")

    @property
    def period_s(self) -> float:
        """Time between two updates, s."""
        return 1.0 / self.update_hz

    @property
    def rad_per_upcom(self) -> float:
        """Position command per UPCOM unit (a quarter of a D/A count), rad."""
        return self.rad_per_count / 4.0

    @property
    def adc_full_scale_lb(self) -> float:
        """Largest positive force the A/D represents, lbf."""
        return (2 ** (self.adc_bits - 1) - 1) * self.lb_per_count

    def replace(self, **values) -> RigInterface:
        """A copy with some fields replaced (validated)."""
        return dataclasses.replace(self, **values)


#: The interface fields that are parameters of a set (``force_shift`` follows FG).
INTERFACE_KEYS = tuple(f.name for f in dataclasses.fields(RigInterface)
                       if f.name != "force_shift")

#: The inferred defaults (``docs/interface.md``).
DEFAULT_INTERFACE = RigInterface()
