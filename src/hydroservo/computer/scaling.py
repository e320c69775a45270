"""What a count means: FEEL's words and shifts as rates, gains and angles.

The count arithmetic of the inferred interface (``docs/interface.md``): the rate per COMRAT
count, FG per force shift, the COMRAT word for a rate, FEEL's memory for a held rate, LIMITC.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..errors import SettingError
from . import feel
from .interface import RigInterface, adc_count, adrb_word

__all__ = ["CALIBRATION_RUNS", "largest_common_step", "CALIBRATION_RATE_PER_COUNT",
           "LIMITC_UNITS", "LIMITR_COUNTS", "MAX_WORD", "RATE_HOLD_UPDATES",
           "rate_per_comrat", "physical_fg", "Quantised", "shift_for_fg", "comrat_for_rate",
           "rate_hold_updates", "feel_memory", "feel_response", "limitc_rad",
           "calibration_forces_lb", "shftp_for_update_rate"]

#: The calibration runs of spec/experiments.md: (run, rate rad/s, FG rad/(s lbf), limit
#: cycle observed). The interface's scaling is inferred from this table (module docstring).
CALIBRATION_RUNS = (
    ("A", 0.0324, 0.0012, False),
    ("B", 0.0324, 0.0024, False),
    ("C", 0.0324, 0.0048, True),
    ("D", 0.0324, 0.0096, True),
    ("E", 0.0135, 0.0096, True),
)


def largest_common_step(values) -> float:
    """The largest step of which every value (a decimal as written) is a whole multiple."""
    fractions = [Fraction(repr(float(v))) for v in values]
    den = math.lcm(*(f.denominator for f in fractions))
    num = math.gcd(*(int(f * den) for f in fractions))
    return float(Fraction(num, den))


#: The inferred rate per COMRAT count at 2000 updates/s, rad/s: the largest rate of which
#: every commanded rate of the calibration table is a whole number of counts ("small binary
#: words"; docstring, item 1).
CALIBRATION_RATE_PER_COUNT = largest_common_step(rate for _, rate, _, _ in CALIBRATION_RUNS)


#: FEEL's initial LIMITC (octal 777), UPCOM units.
LIMITC_UNITS = feel.LISTING_INITIAL_VALUES["LIMITC"]


#: FEEL's rate limit LIMITR (octal 1000): UPRATE is clamped to +-LIMITR COMRAT counts.
LIMITR_COUNTS = feel.LISTING_INITIAL_VALUES["LIMITR"]


#: The largest 18-bit positive word, used to hold the rate-command generator still.
MAX_WORD = 0o377777


#: RATDLY as :func:`feel_memory` sets it: updates for which the commanded rate is held.
RATE_HOLD_UPDATES = MAX_WORD


def rate_per_comrat(interface: RigInterface) -> float:
    """Commanded rate of one COMRAT count, rad/s.

    Parameters
    ----------
    interface : RigInterface
        Its update rate, D/A scale and SHFTP.

    Returns
    -------
    float
        ``update_hz * (rad_per_count / 4) / 2**shftp``.
    """
    return interface.update_hz * interface.rad_per_upcom / 2 ** interface.shftp


def physical_fg(interface: RigInterface, force_shift: int | None = None) -> float:
    """The force gain FG the interface realises, rad/(s lbf).

    Parameters
    ----------
    interface : RigInterface
    force_shift : int, optional
        Overrides ``interface.force_shift``.

    Returns
    -------
    float
        ``rate_per_comrat / (lb_per_count * 2**force_shift)``.
    """
    shift = interface.force_shift if force_shift is None else force_shift
    return rate_per_comrat(interface) / (interface.lb_per_count * 2 ** shift)


@dataclass(frozen=True)
class Quantised:
    """A physical value mapped to the nearest machine setting."""

    requested: float
    setting: int
    realised: float


def shift_for_fg(FG: float, interface: RigInterface, shifts: range = range(0, 18)
                 ) -> Quantised:
    """The force shift whose FG is nearest (in ratio) to a requested FG.

    The one conversion of a force gain to FEEL's force shift (a digital run's interface
    takes it: :func:`hydroservo.sim.scenarios.digital_interface`).

    Parameters
    ----------
    FG : float
        Requested force gain, rad/(s lbf), > 0.
    interface : RigInterface
        Its update rate and scales (its own ``force_shift`` is not read).
    shifts : range
        Allowed shift settings.

    Returns
    -------
    Quantised
        ``setting`` is the shift, ``realised`` its FG.
    """
    if not (math.isfinite(FG) and FG > 0):
        raise SettingError(f"FG = {FG!r}: the digital rig sets the force gain by FEEL's force "
                           "shift, so it must be a finite number > 0 rad/(s lbf)")
    best = min(shifts, key=lambda s: abs(math.log(physical_fg(interface, s) / FG)))
    return Quantised(FG, int(best), physical_fg(interface, best))


def comrat_for_rate(rate: float, interface: RigInterface, setting: str = "rate") -> Quantised:
    """The COMRAT word nearest to a commanded rate.

    Parameters
    ----------
    rate : float
        Commanded rate, rad/s.
    interface : RigInterface
        Its update rate, D/A scale and SHFTP (:func:`rate_per_comrat`).
    setting : str
        The name of the setting the rate comes from (for the error message).

    Returns
    -------
    Quantised
        ``setting`` is the signed COMRAT integer, ``realised`` its rate (rad/s).

    Raises
    ------
    SettingError
        When ``|rate|`` exceeds FEEL's rate limit, ``LIMITR x rate_per_comrat``: UPRATE is
        clamped to +-LIMITR counts, so a larger rate would not be the one commanded.
    """
    unit = rate_per_comrat(interface)
    top = LIMITR_COUNTS * unit
    if not math.isfinite(rate) or abs(rate) > top:
        raise SettingError(f"{setting} = {rate!r} rad/s: above FEEL's rate limit LIMITR = "
                           f"{LIMITR_COUNTS} COMRAT counts x {unit:.4g} rad/s per count = "
                           f"{top:.4g} rad/s (UPRATE is clamped there)")
    word = int(round(rate / unit))
    return Quantised(rate, word, word * unit)


def rate_hold_updates(duration_s: float, interface: RigInterface) -> int:
    """Updates a run of ``duration_s`` takes, checked against the rate hold RATDLY.

    Parameters
    ----------
    duration_s : float
        The run's length, s.
    interface : RigInterface
        Its update rate.

    Returns
    -------
    int
        ``duration_s x update_hz``, rounded.

    Raises
    ------
    SettingError
        When ``duration_s x update_hz >= RATDLY`` (:data:`RATE_HOLD_UPDATES`): after that many
        updates START's step of COMRAT repeats and the commanded rate doubles.
    """
    update_hz = interface.update_hz
    n = duration_s * update_hz
    if not n < RATE_HOLD_UPDATES:
        raise SettingError(
            f"duration_s = {duration_s:g} s at update_hz = {update_hz:g} updates/s is "
            f"{n:.0f} updates: FEEL holds the commanded rate for RATDLY = {RATE_HOLD_UPDATES} "
            "updates only (then COMRAT steps again and the rate doubles); keep duration_s x "
            f"update_hz below {RATE_HOLD_UPDATES}")
    return int(round(n))


def feel_memory(comrat: int, duration_s: float | None = None,
                interface: RigInterface | None = None, **overrides: int) -> np.ndarray:
    """FEEL's memory for a constant commanded rate of ``comrat`` counts, deadbands off.

    The triangle generator cannot hold a rate with ``INC = APL``: with ``RATDLY = 1`` it
    turns around every cycle and the integrator sees ``APL, 0, 0, ...`` (the turn-around value
    is stepped away from before the next UPDATE). Instead START's first cycle steps COMRAT
    from 0 by ``INC = |comrat|`` and ``RATDLY`` (the largest word, 131071 cycles: 65 s at 2000
    updates/s) holds it there, while ``APL`` (the largest word) keeps the turn-around test
    from firing. A negative rate uses the negative slope: it is reached by the same trick with
    the slope started at STN, which the listing cannot do, so it is refused.

    ``DEDBND = FEDBND = 0``: the thesis did not use the deadbands in the final experiments.
    With the hardware GSM (one's complement magnitude) a zero deadband still treats -1 as
    inside the band, so INTRAT = -1 (RFORCE one above COMRAT) stops the integrator as 0 does.

    Parameters
    ----------
    comrat : int
        The rate word, >= 0.
    duration_s : float, optional
        The length of the run the memory is for.
    interface : RigInterface, optional
        The interface it runs on (its update rate). With ``duration_s``, a run that outlasts
        the rate hold is refused (:func:`rate_hold_updates`).
    **overrides : int
        Other FEEL variables (:func:`hydroservo.computer.feel.initial_memory`).

    Returns
    -------
    numpy.ndarray
    """
    if comrat < 0:
        raise SettingError(f"comrat = {comrat}: the rate generator starts on the positive "
                           "slope; a negative constant rate needs a negative INC, which FEEL "
                           "refuses")
    if duration_s is not None and interface is not None:
        rate_hold_updates(duration_s, interface)
    values = {"APL": MAX_WORD, "INC": int(comrat), "RATDLY": RATE_HOLD_UPDATES, "DEDBND": 0,
              "FEDBND": 0}
    values.update(overrides)
    return feel.initial_memory(**values)


def feel_response(interface: RigInterface, comrat: int, force_lb: float) -> dict[str, int]:
    """FEEL's variables after one update with a held force on the sensor.

    Runs :func:`hydroservo.computer.feel.feel_cycle` once (START, then the update) on the
    A/D word of ``force_lb`` (no hum or noise) with :func:`feel_memory` of ``comrat``:
    RFORCE, INTRAT and UPRATE are what FEEL derives from that force, deadbands and limits
    included.

    Returns
    -------
    dict of str to int
        :func:`hydroservo.computer.feel.signed_variables` after the cycle.
    """
    i = interface
    mem, io = feel_memory(comrat), feel.initial_io()
    word = adrb_word(adc_count(force_lb, i.lb_per_count, i.adc_offset_counts, i.adc_bits),
                     i.read_shift)
    feel.feel_cycle(mem, io, word, 0, i.force_shift, i.read_shift, i.shftp)
    return feel.signed_variables(mem)


def limitc_rad(interface: RigInterface, limitc_units: int = LIMITC_UNITS) -> float:
    """The excursion limit LIMITC as a position command, rad (positive side).

    ``floor(LIMITC / 4)`` D/A counts times ``rad_per_count``.
    """
    return (limitc_units // 4) * interface.rad_per_count


def calibration_forces_lb() -> tuple[float, ...]:
    """Steady contact force of each calibration run, ``rate / FG`` (lbf), ascending.

    In steady contact FEEL's integrator stops where RFORCE cancels COMRAT, that is where
    ``FG F`` equals the commanded rate.
    """
    return tuple(sorted({rate / fg for _, rate, fg, _ in CALIBRATION_RUNS}))


def shftp_for_update_rate(interface: RigInterface,
                          rate_per_count: float = CALIBRATION_RATE_PER_COUNT) -> int:
    """The SHFTP that keeps the rate per COMRAT count nearest (in ratio) to its 2000 Hz value.

    The programmer retunes SHFTP with the update rate (the rate per count is
    ``update_hz * rad_per_upcom / 2**SHFTP``), so the FG per force shift stays about the same
    and the converters keep their ranges.

    Parameters
    ----------
    interface : RigInterface
        At the update rate to retune for (``interface.replace(update_hz=...)``); its own
        SHFTP is not read.
    rate_per_count : float
        The rate per COMRAT count to keep, rad/s.

    Returns
    -------
    int
    """
    def err(s):
        return abs(math.log(rate_per_comrat(interface.replace(shftp=s)) / rate_per_count))

    return min(range(0, 18), key=err)
