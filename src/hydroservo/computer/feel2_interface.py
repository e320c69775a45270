"""FEEL2's interface: physical gains and converters to words, and what the PDP-9 cannot run.

:class:`SuccessorInterface` turns FG1, the force law, the loop gains and the converter
scalings into FEEL2's table (:mod:`hydroservo.computer.feel2`), and refuses a combination
the computer cannot run: a shift outside the word, a gain that overflows 18 bits at full
scale, an update rate its cycle cannot meet. Reasoning and defaults: ``docs/feel2.md``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..validated_fields import check_fields, check_value, field_spec, range_text
from . import feel2
from .interface import DEFAULT_INTERFACE, RigInterface

__all__ = ["CYCLE_COSTS", "SuccessorInterface", "WordGain", "gain_word"]

WORD_BITS = 18
MAX_WORD = 2 ** (WORD_BITS - 1) - 1
MAX_SHIFT = WORD_BITS - 1

#: The valve D/A: FEEL's SCALCM field (10 bits, quarter-count units) on a channel of its
#: own; its limit keeps SCALCM from wrapping (``-2044 .. 2051`` is what it maps in order).
VALVE_WORD_LIMIT = 0o3774

#: A shift of the 18-bit word, as a field's spec (:func:`gain_word`'s fixed shift).
WORD_SHIFT = field_spec("", "a shift of the 18-bit word", 0, MAX_SHIFT, kind="int")

#: Cycle cost of each part, as (instructions, multiplies, divides, A/D conversions). FEEL's
#: own is counted on SIMH (the most instructions a cycle ran over random runs, 227, rounded
#: up to 230, plus the 10 device IOTs of a turn-around cycle, which the harness serves); the
#: additions' are the instructions of routines written the way FEEL's are (estimates made
#: before FEEL2 was written out as code; SIMH counts more for feel2_code's routines, see
#: docs/pdp9-code.md, and which to refuse by is still to be decided).
CYCLE_COSTS = {
    "FEEL": (240, 0, 0, 1),
    "FG1": (25, 1, 0, 0),
    "law linear": (6, 0, 0, 0),
    "law square": (30, 1, 1, 0),
    "law sqrt": (270, 1, 0, 0),  # 17 steps of a bit-by-bit square root
    "loops": (180, 6, 0, 2),     # two reads, six gains, the sums, the valve word
}


@dataclass(frozen=True)
class WordGain:
    """A gain as the program applies it: ``multiplier / 2**shift`` (sign-magnitude)."""

    requested: float
    multiplier: int
    shift: int

    @property
    def realised(self) -> float:
        """The gain the words realise."""
        return self.multiplier / 2**self.shift


def gain_word(name: str, gain: float, full_scale_input: int, shift: int | None = None
              ) -> WordGain:
    """The multiplier and shift of a gain, checked against the 18-bit word.

    Parameters
    ----------
    name : str
        The parameter the gain comes from (for the message).
    gain : float
        Output units per input unit (both integer word units).
    full_scale_input : int
        The largest input magnitude the gain can see.
    shift : int, optional
        A fixed shift; default the largest (finest) whose multiplier fits a word and whose
        output at full scale still fits.

    Raises
    ------
    ParameterError
        A shift outside the word (0 .. 17), a multiplier that does not fit 17 bits and a
        sign, an output that overflows 18 bits at full-scale input, or a gain that rounds
        to a zero multiplier.
    """
    if not math.isfinite(gain):
        raise ParameterError(name, gain, "must be a finite gain")
    if shift is not None:
        check_value(f"{name} shift", shift, WORD_SHIFT)
    if abs(gain) * full_scale_input > MAX_WORD:
        raise ParameterError(name, gain, f"overflows 18 bits at full scale: {gain:.4g} x "
                             f"{full_scale_input} = {abs(gain) * full_scale_input:.0f} > "
                             f"{MAX_WORD}")
    shifts = [shift] if shift is not None else range(MAX_SHIFT, -1, -1)
    s = next((s for s in shifts if abs(round(gain * 2**s)) <= MAX_WORD), None)
    if s is None:
        raise ParameterError(f"{name} shift", shift, f"gives a multiplier "
                             f"{round(gain * 2**shift)} beyond the 18-bit word")
    m = round(gain * 2**s)
    if m == 0:
        raise ParameterError(name, gain, f"rounds to a zero multiplier at shift {s}: the "
                             "18-bit word cannot represent so small a gain")
    if (full_scale_input * abs(m)) >> s > MAX_WORD:
        raise ParameterError(name, gain, f"overflows 18 bits at full scale: "
                             f"{full_scale_input} x {m} / 2**{s} > {MAX_WORD}")
    return WordGain(gain, int(m), s)


def _f(unit, doc, low=None, high=None, kind="float", **spec):
    """Field metadata (:func:`~hydroservo.validated_fields.field_spec`)."""
    return field_spec(unit, doc, low, high, kind=kind, **spec)


def _physical(word_of, name, value, unit, gain, full_scale, shift):
    """``word_of(name, gain, ...)``, its refusal naming the physical gain the user gave."""
    try:
        return word_of(name, gain, full_scale, shift)
    except ParameterError as exc:
        if exc.key != name:  # a shift's refusal names the shift
            raise
        raise ParameterError(name, value, f"({gain:.4g} valve word units in the computer, "
                             f"{unit} given) {exc.rule}") from None




@dataclass(frozen=True)
class SuccessorInterface:
    """FEEL2's switches, gains and converters (physical units), on FEEL's interface.

    Attributes
    ----------
    rig : RigInterface
        FEEL's interface: force A/D, position D/A, shifts, update rate.
    fg1_software : bool
        FG1 in software (force to a D/A word).
    FG1 : float
        Direct force feedback to the valve current, mA/lbf.
    force_law : str or None
        None (off: FEEL's linear path, no setpoint) or ``"linear"``, ``"square"``,
        ``"sqrt"`` (``hydroservo.model.control_laws.ForceLaw``).
    force_setpoint_lb : float
        Force setpoint, lbf (the law acts on ``F - setpoint``).
    force_ref_lb : float
        The laws' normalising force, lbf.
    software_loops : bool
        Position and rate loops in software, valve current through the D/A.
    PG : float
        Position gain, mA/rad.
    TG : float
        Rate gain, mA/(rad/s).
    wF, wD, wG : float
        Tach lag, lead zero, lag pole, rad/s.
    valve_mA_per_count : float
        Valve current per count of the 10-bit valve D/A, mA.
    tach_rad_s_per_count : float
        Rate per count of the tachometer A/D (12-bit equivalent), rad/s.
    pos_adc_bits, tach_adc_bits : int
        Resolution of the position and tachometer A/Ds (left-justified; the program reads
        the top 12 bits, so more bits only refine nothing, fewer leave low bits zero).
    coefficient_bits : int or None
        Fraction bits of the filter coefficients (None: the most that fit).
    guard_bits : int
        Extra low bits of the filter states.
    fg1_shift, pg_shift : int or None
        Fixed shifts for FG1 and PG (None: the finest that fit).
    instruction_us, multiply_us, divide_us, adc_conversion_us : float
        The machine's timing, us: the mean instruction time of FEEL's executed mix
        (``docs/feel2.md``), an EAE multiply, an EAE divide, one A/D conversion.
    """

    rig: RigInterface = DEFAULT_INTERFACE
    fg1_software: bool = False
    FG1: float = field(default=0.00167, metadata=_f("mA/lbf", "direct force feedback"))
    force_law: str | None = field(default=None, metadata=_f(
        "", "the force law (none: FEEL's linear path)", kind="str", optional=True,
        choices=feel2.LAW_CODES))
    force_setpoint_lb: float = field(default=0.0, metadata=_f("lbf", "force setpoint"))
    force_ref_lb: float = field(default=10.0, metadata=_f("lbf", "force law reference",
                                                          low=1e-9))
    software_loops: bool = False
    PG: float = field(default=14.6, metadata=_f("mA/rad", "position gain"))
    TG: float = field(default=0.5, metadata=_f("mA/(rad/s)", "rate gain"))
    wF: float = field(default=490.0, metadata=_f("rad/s", "tach lag", low=1e-9))
    wD: float = field(default=29.53, metadata=_f("rad/s", "lead zero", low=1e-9))
    wG: float = field(default=628.3, metadata=_f("rad/s", "lag pole", low=1e-9))
    valve_mA_per_count: float = field(default=14.6 * 6.912e-4, metadata=_f(
        "mA", "valve current per valve D/A count", low=1e-12))
    tach_rad_s_per_count: float = field(default=0.0027, metadata=_f(
        "rad/s", "rate per tach A/D count", low=1e-12))
    pos_adc_bits: int = field(default=12, metadata=_f("", "position A/D bits", 1, 18, "int"))
    tach_adc_bits: int = field(default=12, metadata=_f("", "tach A/D bits", 1, 18, "int"))
    coefficient_bits: int | None = field(default=None, metadata=_f(
        "", "fraction bits of the filter coefficients (none: the most that fit)", 0,
        MAX_SHIFT, kind="int", optional=True))
    guard_bits: int = field(default=4, metadata=_f("", "filter guard bits", 0, 4, "int"))
    fg1_shift: int | None = field(default=None, metadata=_f(
        "", "shift of FG1's word (none: the finest that fits)", 0, MAX_SHIFT, kind="int",
        optional=True))
    pg_shift: int | None = field(default=None, metadata=_f(
        "", "shift of PG's word (none: the finest that fits)", 0, MAX_SHIFT, kind="int",
        optional=True))
    instruction_us: float = field(default=1.85, metadata=_f("us", "mean instruction time",
                                                            low=1e-6))
    multiply_us: float = field(default=10.0, metadata=_f("us", "EAE multiply", low=0.0))
    divide_us: float = field(default=12.0, metadata=_f("us", "EAE divide", low=0.0))
    adc_conversion_us: float = field(default=20.0, metadata=_f("us", "A/D conversion",
                                                               low=0.0))

    def __post_init__(self):
        if not isinstance(self.rig, RigInterface):
            raise ParameterError("rig", self.rig, "must be a RigInterface")
        check_fields(self)

    def replace(self, **values) -> SuccessorInterface:
        """A copy with some fields replaced (validated)."""
        return dataclasses.replace(self, **values)

    # --- units -----------------------------------------------------------------------
    @property
    def valve_mA_per_unit(self) -> float:
        """Valve current per valve word unit (a quarter D/A count), mA."""
        return self.valve_mA_per_count / 4.0

    @property
    def intfor_lb(self) -> float:
        """Force per INTFOR unit, lbf: ``lb_per_count * 2**force_shift``."""
        return self.rig.lb_per_count * 2**self.rig.force_shift

    @property
    def full_scale_force_counts(self) -> int:
        """The largest A/D count magnitude (the A/D's negative full scale)."""
        return 2 ** (self.rig.adc_bits - 1)

    # --- words -----------------------------------------------------------------------
    def fg1_word(self) -> WordGain:
        """FG1 as valve word units per A/D count: multiplier and shift."""
        gain = self.FG1 * self.rig.lb_per_count / self.valve_mA_per_unit
        return _physical(gain_word, "FG1", self.FG1, "mA/lbf", gain,
                         self.full_scale_force_counts, self.fg1_shift)

    def pg_word(self) -> WordGain:
        """PG as valve word units per UPCOM unit (error = UPCOM - position read)."""
        gain = self.PG * self.rig.rad_per_upcom / self.valve_mA_per_unit
        # |UPCOM| <= LIMITC's largest sensible value, the position read <= 2048.
        return _physical(gain_word, "PG", self.PG, "mA/rad", gain, 0o777 + 2048,
                         self.pg_shift)

    def filter_coefficients(self) -> dict[str, float]:
        """The tach lag and the lead/lag by Tustin's rule (no prewarping), real-valued.

        ``IL[k] = a IL[k-1] + b (x[k] + x[k-1])``,
        ``IV[k] = c IV[k-1] + d0 IL[k] + d1 IL[k-1]``, from ``s = (2/T)(z-1)/(z+1)``
        applied to ``wF/(s+wF)`` and ``g (s+wD)/(s+wG)``, ``g = TG wG/wD`` in valve
        units per tach count.
        """
        T = self.rig.period_s
        g = self.TG * (self.wG / self.wD) * self.tach_rad_s_per_count / self.valve_mA_per_unit
        return {
            "a": (2 - self.wF * T) / (2 + self.wF * T),
            "b": self.wF * T / (2 + self.wF * T),
            "c": (2 - self.wG * T) / (2 + self.wG * T),
            "d0": g * (2 + self.wD * T) / (2 + self.wG * T),
            "d1": -g * (2 - self.wD * T) / (2 + self.wG * T),
        }

    def coefficient_words(self) -> tuple[int, dict[str, int]]:
        """(fraction bits, coefficient words) for the filters; refused when none fit."""
        coefs = self.filter_coefficients()
        biggest = max(abs(v) for v in coefs.values())
        if self.coefficient_bits is not None:
            bits = self.coefficient_bits
        else:
            bits = max((b for b in range(MAX_SHIFT + 1) if round(biggest * 2**b) <= MAX_WORD),
                       default=None)
            if bits is None:
                raise ParameterError("TG", self.TG, f"the lead/lag gain {biggest:.4g} valve "
                                     "units per tach count does not fit an 18-bit word")
        words = {k: round(v * 2**bits) for k, v in coefs.items()}
        for k, w in words.items():
            if abs(w) > MAX_WORD:
                raise ParameterError("coefficient_bits", bits, f"coefficient {k} = "
                                     f"{coefs[k]:.4g} x 2**{bits} = {w} overflows 18 bits")
        return bits, words

    def law_words(self) -> tuple[int, int, int]:
        """(law code, setpoint, reference) in INTFOR units."""
        if self.force_law is None:
            return 0, 0, 1
        setpoint = round(self.force_setpoint_lb / self.intfor_lb)
        ref = round(self.force_ref_lb / self.intfor_lb)
        if abs(setpoint) > MAX_WORD:
            raise ParameterError("force_setpoint_lb", self.force_setpoint_lb,
                                 "overflows the 18-bit word in INTFOR units")
        if not 1 <= ref <= MAX_WORD:
            raise ParameterError("force_ref_lb", self.force_ref_lb,
                                 f"is {ref} INTFOR units ({self.intfor_lb:.4g} lbf each): "
                                 f"it must be {range_text(1, MAX_WORD)} INTFOR units")
        return feel2.LAW_CODES[self.force_law], setpoint, ref

    # --- the machine's time ------------------------------------------------------------
    def cycle_parts(self) -> list[str]:
        """The parts one cycle runs (keys of :data:`CYCLE_COSTS`)."""
        parts = ["FEEL"]
        if self.fg1_software:
            parts.append("FG1")
        if self.force_law is not None:
            parts.append(f"law {self.force_law}")
        if self.software_loops:
            parts.append("loops")
        return parts

    def cycle_time_us(self) -> float:
        """The longest cycle of the program, us (from :data:`CYCLE_COSTS`)."""
        total = 0.0
        for part in self.cycle_parts():
            n, mul, div, adc = CYCLE_COSTS[part]
            total += (n * self.instruction_us + mul * self.multiply_us
                      + div * self.divide_us + adc * self.adc_conversion_us)
        return total

    def max_update_hz(self) -> float:
        """The highest update rate the cycle can meet, updates/s."""
        return 1e6 / self.cycle_time_us()

    def check_update_rate(self) -> None:
        """Refuse an update rate the cycle cannot meet (ParameterError naming update_hz)."""
        need = self.cycle_time_us()
        have = 1e6 / self.rig.update_hz
        if need > have:
            parts = " + ".join(self.cycle_parts())
            raise ParameterError("update_hz", self.rig.update_hz,
                                 f"the loop cannot meet it: one cycle of {parts} takes "
                                 f"{need:.0f} us on the PDP-9 and the period is {have:.0f} us "
                                 f"(at most {self.max_update_hz():.0f} updates/s)")

    # --- FEEL2's table -------------------------------------------------------------------
    def ext(self) -> np.ndarray:
        """FEEL2's table for these switches and gains, checked.

        Raises
        ------
        ParameterError
            A shift outside the word, a gain that overflows 18 bits at full scale, a gain
            too small for the word, an update rate the cycle cannot meet.
        """
        mode = 0
        values: dict[str, int] = {}
        if self.fg1_software:
            mode |= feel2.SW_FG1
            g = self.fg1_word()
            values.update(FG1M=g.multiplier, FG1S=g.shift)
        if self.force_law is not None:
            mode |= feel2.SW_LAW
            law, setpoint, ref = self.law_words()
            values.update(LAWK=law, FSET=setpoint, FREF=ref)
        if self.software_loops:
            mode |= feel2.SW_LOOPS
            g = self.pg_word()
            bits, k = self.coefficient_words()
            values.update(PGM=g.multiplier, PGS=g.shift, LIMITV=VALVE_WORD_LIMIT,
                          KLA=k["a"], KLB=k["b"], KVC=k["c"], KVD0=k["d0"], KVD1=k["d1"],
                          CSHFT=bits, GUARD=self.guard_bits)
        self.check_update_rate()
        return feel2.initial_ext(MODE=mode, **values)
