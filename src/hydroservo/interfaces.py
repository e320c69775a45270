"""The rig's A/D and D/A converters and FEEL's shifts, as named interface parameters.

The thesis does not give the converters' scaling nor the shifts used in each run
(``spec/feel.md``, "What the listing does not say"). :class:`RigInterface` carries them, and
the functions here turn them into the physical quantities they imply: the force gain FG per
shift setting, the rate per COMRAT count, the position per D/A step, the force per A/D count.

How a count becomes a rate (FEEL, ``spec/feel.md``)
--------------------------------------------------
* The A/D count ``c`` (``lb_per_count`` lbf per count) is left-justified in the 18-bit buffer;
  READ negates it and shifts it right by ``read_shift``: ``FORCE = c``.
* ``INTFOR = FORCE >> force_shift``; with ``FEDBND = 0`` RFORCE = INTFOR, and the integrator
  adds ``COMRAT - RFORCE`` to EITEEN once per update.
* ``UPCOM = EITEEN >> shftp`` (clamped to +-LIMITC); SCALCM masks UPCOM's two low bits, so the
  10-bit D/A count is ``floor(UPCOM / 4)`` and one D/A count is ``rad_per_count`` rad of
  position command. One UPCOM unit is ``rad_per_count / 4``.

Hence one COMRAT count held for a second moves the command by
``update_hz * (rad_per_count / 4) / 2**shftp`` rad (:func:`rate_per_comrat`), and

    FG = rate_per_comrat / (lb_per_count * 2**force_shift)        [rad/(s lbf)]

Inferred defaults (the reasoning)
---------------------------------
1. **Rate per COMRAT count 0.0027 rad/s.** The commanded rates of the calibration table,
   0.0324 and 0.0135 rad/s, are "small binary words"; their ratio is exactly 12 : 5, so the
   largest rate per count that makes both integers is 0.0324 / 12 = 0.0135 / 5 = 0.0027 rad/s
   (COMRAT words 12 and 5). (Any 0.0027/n would do as well; the largest is the simplest
   reading and keeps the words small, as the thesis says.)
2. **Position per D/A step.** With SHFTP = 7 (the listing's assembly constant) and 2000
   updates/s, one UPCOM unit = 0.0027 * 2**7 / 2000 = 1.728e-4 rad, so one D/A count (four
   UPCOM units, SCALCM's mask) = 6.912e-4 rad. The excursion limit LIMITC = 511 UPCOM units is
   then D/A count 127 = 0.0878 rad (5.0 deg) of command over the starting point.
3. **A/D: 12 bits, 0.0703125 lbf per count.** READ shifts the 18-bit buffer right by 6: a
   12-bit converter left-justified. The calibration FGs are a factor of two apart (set by the
   force shift): putting the largest, 0.0096, at force shift 2 gives
   lb_per_count = 0.0027 / (0.0096 * 4) = 0.0703125 lbf (= 9/128) and a full scale of
   +-144 lbf, just above the sensor's 110 lbf full scale (a plausible gain setting: the
   sensor's range uses most of the converter). Shifts 3, 4, 5 then give 0.0048, 0.0024 and
   0.0012 exactly. (Force shift 3 for 0.0096 would put the full scale at +-72 lbf, below the
   sensor's rated range; shift 1 at +-288 lbf, wasting a bit.)
4. **No A/D offset, noise or hum by default**; they are settings (``noise_lb``, ``hum_lb``,
   ``hum_hz`` = 60 Hz mains).
5. **No computation delay by default** (FEEL reads and writes within one cycle); ``delay``
   holds the D/A output one update.

What the rule then says
-----------------------
The thesis's limit-cycle rule (one D/A step into the barrier must change the force-derived
rate thF = FG F by less than 2 LSB) becomes, with ``K_static`` the static stiffness F/thc of
the servo in contact (:func:`static_contact_stiffness`: sensor spring in series with the
leakage droop of the position servo),

    dthF [LSB] = FG * K_static * rad_per_count / rate_per_comrat
               = FG * K_static * 4 * 2**shftp / update_hz,

independent of the A/D and D/A scales. The A/D and D/A scales only matter to the rule through
``rate_per_comrat`` (the calibration) and the realised FG (the shift). With SHFTP 7 at 2000
updates/s that is ``dthF = 0.256 FG K_static``.

* The built-in ``worn`` set (zH raised to 1.921 by its stability rule) has K_static =
  1290 lbf/rad: dthF = 330 FG, the 2-LSB boundary at FG = 0.0061, between the table's 0.0048
  and 0.0096, so run C (0.0048, limit cycle observed) is predicted to settle.
* ``worn-as-read`` (zH 0.9, less leakage) has K_static = 2624 lbf/rad: the boundary at
  FG = 0.0030, between 0.0024 and 0.0048 as observed, but that set is unstable in contact.
* The table (B settles, C cycles) needs K_static in [1628, 3255) lbf/rad: with the other
  worn-seal values, zH in (0.709, 1.504]; the contact loop is stable above zH 1.23.
The interface defaults are not adjusted to close that gap (no physical reason to); the
digital experiments report it.

Droop headroom
--------------
Leakage makes the position servo droop under load: holding F at the sensor needs a command
lead over the arm of ``(1/K_static - 1/KC) F`` rad (:func:`droop_lead_rad`, from the servo's
DC gain: with ``PF = FG1 = 0`` that is ``(R F / D) / RL / KS / PG``; load-pressure feedback
``PF`` and the direct force path ``FG1`` add to it). The command must stay inside LIMITC:
:func:`describe_interface` reports the largest contact force reachable inside LIMITC with the
barrier where the experiment puts it.

FEEL's other limits
-------------------
* **LIMITR** (listing: 0o1000 = 512 COMRAT counts) clamps UPRATE: a commanded rate above
  ``LIMITR x rate_per_comrat`` is not realised in free space, so :func:`comrat_for_rate`
  refuses it.
* **RATDLY**: :func:`feel_memory` holds the rate with the largest word, 131071 updates
  (65 s at 2000 updates/s); after that START's step of COMRAT repeats and the rate doubles,
  so a run of ``duration_s x update_hz >= RATDLY`` updates is refused.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
from dataclasses import dataclass
from fractions import Fraction

import numba
import numpy as np

from . import feel
from .errors import SettingError
from .parameters import ParameterSet

#: The calibration runs of spec/experiments.md: (run, rate rad/s, FG rad/(s lbf), limit
#: cycle observed). The interface's scaling is inferred from this table (module docstring).
CALIBRATION_RUNS = (
    ("A", 0.0324, 0.0012, False),
    ("B", 0.0324, 0.0024, False),
    ("C", 0.0324, 0.0048, True),
    ("D", 0.0324, 0.0096, True),
    ("E", 0.0135, 0.0096, True),
)


def _largest_common_step(values) -> float:
    """The largest step of which every value (a decimal as written) is a whole multiple."""
    fractions = [Fraction(repr(float(v))) for v in values]
    den = math.lcm(*(f.denominator for f in fractions))
    num = math.gcd(*(int(f * den) for f in fractions))
    return float(Fraction(num, den))


#: The inferred rate per COMRAT count at 2000 updates/s, rad/s: the largest rate of which
#: every commanded rate of the calibration table is a whole number of counts ("small binary
#: words"; docstring, item 1).
CALIBRATION_RATE_PER_COUNT = _largest_common_step(rate for _, rate, _, _ in CALIBRATION_RUNS)
#: FEEL's initial LIMITC (octal 777), UPCOM units.
LIMITC_UNITS = feel.LISTING_INITIAL_VALUES["LIMITC"]
#: FEEL's rate limit LIMITR (octal 1000): UPRATE is clamped to +-LIMITR COMRAT counts.
LIMITR_COUNTS = feel.LISTING_INITIAL_VALUES["LIMITR"]
#: The largest 18-bit positive word, used to hold the rate-command generator still.
_MAX_WORD = 0o377777
#: RATDLY as :func:`feel_memory` sets it: updates for which the commanded rate is held.
RATE_HOLD_UPDATES = _MAX_WORD


@dataclass(frozen=True)
class RigInterface:
    """A/D, D/A and FEEL's shifts: what turns lbf into counts and counts into rad.

    Attributes
    ----------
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
        Right shift of FORCE into INTFOR (sets FG).
    read_shift : int
        READ's right shift of the negated A/D buffer (6: a 12-bit A/D in an 18-bit buffer).
    shftp : int
        SHFTP, right shift of COMPOS into INTCO2.
    delay : bool
        One-update computation delay on the D/A output.
    """

    adc_bits: int = 12
    lb_per_count: float = 0.0703125
    adc_offset_counts: float = 0.0
    noise_lb: float = 0.0
    hum_lb: float = 0.0
    hum_hz: float = 60.0
    rad_per_count: float = 6.912e-4
    force_shift: int = 4
    read_shift: int = 6
    shftp: int = 7
    delay: bool = False

    def __post_init__(self):
        for name in ("read_shift", "force_shift", "shftp", "adc_bits"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise SettingError(f"{name} = {value!r}: must be a whole number (a shift or a "
                                   "bit count of the 18-bit machine)")
        for name in ("force_shift", "read_shift", "shftp"):
            if not 0 <= getattr(self, name) <= 17:
                raise SettingError(f"{name} = {getattr(self, name)}: must lie in 0 .. 17 (a "
                                   "shift of an 18-bit word)")
        if not 1 <= self.adc_bits <= 18 - self.read_shift:
            raise SettingError(f"adc_bits = {self.adc_bits}: must lie in 1 .. "
                               f"{18 - self.read_shift} (the count, shifted left by read_shift "
                               f"= {self.read_shift}, must fit the 18-bit A/D buffer)")
        for name in ("lb_per_count", "rad_per_count"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise SettingError(f"{name} = {value!r}: must be a finite number > 0")
        for name in ("noise_lb", "hum_lb", "hum_hz"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise SettingError(f"{name} = {value!r}: must be a finite number >= 0")
        if not math.isfinite(self.adc_offset_counts):
            raise SettingError(f"adc_offset_counts = {self.adc_offset_counts!r}: must be a "
                               "finite number of counts")
        if not isinstance(self.delay, bool | np.bool_):
            raise SettingError(f"delay = {self.delay!r}: must be true or false")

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

    def controller(self, memory: np.ndarray, seed: int = 0):
        """The engine's :class:`hydroservo.engine.Controller` for this interface.

        Parameters
        ----------
        memory : numpy.ndarray
            FEEL's initial memory (:func:`feel_memory`).
        seed : int
            Noise seed.

        Returns
        -------
        hydroservo.engine.Controller
        """
        from .engine import Controller

        return Controller(memory=memory, force_shift=self.force_shift,
                          read_shift=self.read_shift, shftp=self.shftp, adc_bits=self.adc_bits,
                          lb_per_count=self.lb_per_count, rad_per_count=self.rad_per_count,
                          adc_offset_counts=self.adc_offset_counts, hum_lb=self.hum_lb,
                          hum_hz=self.hum_hz, noise_lb=self.noise_lb, delay=self.delay,
                          seed=seed)


@numba.njit(cache=True)
def adc_count(force_lb, lb_per_count, offset_counts, bits):
    """The A/D converter: force (lbf) to a two's complement count, rounded and clipped.

    The one definition of the converter, used by the engine's compiled loop, the
    reference simulation and the static analyses alike.
    """
    count = math.floor(force_lb / lb_per_count + offset_counts + 0.5)
    top = 2 ** (bits - 1)
    return int(min(max(count, -top), top - 1))


@numba.njit(cache=True)
def adrb_word(count, read_shift):
    """The 18-bit A/D buffer word READ sees for a count.

    READ negates the buffer and shifts it right by ``read_shift``: the count sits
    left-justified in the 18-bit buffer with the inverted sign READ undoes.
    """
    return (-(count << read_shift)) & 0o777777


#: The inferred defaults (see the module docstring).
DEFAULT_INTERFACE = RigInterface()


def rate_per_comrat(interface: RigInterface, update_hz: float) -> float:
    """Commanded rate of one COMRAT count, rad/s.

    Parameters
    ----------
    interface : RigInterface
    update_hz : float
        Computer updates per second.

    Returns
    -------
    float
        ``update_hz * (rad_per_count / 4) / 2**shftp``.
    """
    return update_hz * interface.rad_per_upcom / 2 ** interface.shftp


def physical_fg(interface: RigInterface, update_hz: float, force_shift: int | None = None
                ) -> float:
    """The force gain FG the interface realises, rad/(s lbf).

    Parameters
    ----------
    interface : RigInterface
    update_hz : float
        Computer updates per second.
    force_shift : int, optional
        Overrides ``interface.force_shift``.

    Returns
    -------
    float
        ``rate_per_comrat / (lb_per_count * 2**force_shift)``.
    """
    shift = interface.force_shift if force_shift is None else force_shift
    return rate_per_comrat(interface, update_hz) / (interface.lb_per_count * 2 ** shift)


@dataclass(frozen=True)
class Quantised:
    """A physical value mapped to the nearest machine setting."""

    requested: float
    setting: int
    realised: float


def shift_for_fg(FG: float, interface: RigInterface, update_hz: float,
                 shifts: range = range(0, 18)) -> Quantised:
    """The force shift whose FG is nearest (in ratio) to a requested FG.

    Parameters
    ----------
    FG : float
        Requested force gain, rad/(s lbf), > 0.
    interface : RigInterface
    update_hz : float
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
    best = min(shifts, key=lambda s: abs(math.log(physical_fg(interface, update_hz, s) / FG)))
    return Quantised(FG, int(best), physical_fg(interface, update_hz, best))


def comrat_for_rate(rate: float, interface: RigInterface, update_hz: float,
                    setting: str = "rate") -> Quantised:
    """The COMRAT word nearest to a commanded rate.

    Parameters
    ----------
    rate : float
        Commanded rate, rad/s.
    interface : RigInterface
    update_hz : float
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
    unit = rate_per_comrat(interface, update_hz)
    top = LIMITR_COUNTS * unit
    if not math.isfinite(rate) or abs(rate) > top:
        raise SettingError(f"{setting} = {rate!r} rad/s: above FEEL's rate limit LIMITR = "
                           f"{LIMITR_COUNTS} COMRAT counts x {unit:.4g} rad/s per count = "
                           f"{top:.4g} rad/s (UPRATE is clamped there)")
    word = int(round(rate / unit))
    return Quantised(rate, word, word * unit)


def rate_hold_updates(duration_s: float, update_hz: float) -> int:
    """Updates a run of ``duration_s`` takes, checked against the rate hold RATDLY.

    Raises
    ------
    SettingError
        When ``duration_s x update_hz >= RATDLY`` (:data:`RATE_HOLD_UPDATES`): after that many
        updates START's step of COMRAT repeats and the commanded rate doubles.
    """
    n = duration_s * update_hz
    if not n < RATE_HOLD_UPDATES:
        raise SettingError(
            f"duration_s = {duration_s:g} s at update_hz = {update_hz:g} updates/s is "
            f"{n:.0f} updates: FEEL holds the commanded rate for RATDLY = {RATE_HOLD_UPDATES} "
            "updates only (then COMRAT steps again and the rate doubles); keep duration_s x "
            f"update_hz below {RATE_HOLD_UPDATES}")
    return int(round(n))


def feel_memory(comrat: int, duration_s: float | None = None, update_hz: float | None = None,
                **overrides: int) -> np.ndarray:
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
    duration_s, update_hz : float, optional
        The run the memory is for: refused (:func:`rate_hold_updates`) when it outlasts the
        rate hold.
    **overrides : int
        Other FEEL variables (:func:`hydroservo.feel.initial_memory`).

    Returns
    -------
    numpy.ndarray
    """
    if comrat < 0:
        raise SettingError(f"comrat = {comrat}: the rate generator starts on the positive "
                           "slope; a negative constant rate needs a negative INC, which FEEL "
                           "refuses")
    if duration_s is not None and update_hz is not None:
        rate_hold_updates(duration_s, update_hz)
    values = {"APL": _MAX_WORD, "INC": int(comrat), "RATDLY": RATE_HOLD_UPDATES, "DEDBND": 0,
              "FEDBND": 0}
    values.update(overrides)
    return feel.initial_memory(**values)


def feel_response(interface: RigInterface, comrat: int, force_lb: float) -> dict[str, int]:
    """FEEL's variables after one update with a held force on the sensor.

    Runs :func:`hydroservo.feel.feel_cycle` once (START, then the update) on the A/D word of
    ``force_lb`` (no hum or noise) with :func:`feel_memory` of ``comrat``: RFORCE, INTRAT and
    UPRATE are what FEEL derives from that force, deadbands and limits included.

    Returns
    -------
    dict of str to int
        :func:`hydroservo.feel.signed_variables` after the cycle.
    """
    i = interface
    mem, io = feel_memory(comrat), feel.initial_io()
    word = adrb_word(adc_count(force_lb, i.lb_per_count, i.adc_offset_counts, i.adc_bits),
                     i.read_shift)
    feel.feel_cycle(mem, io, word, 0, i.force_shift, i.read_shift, i.shftp)
    return feel.signed_variables(mem)


@functools.lru_cache(maxsize=256)
def static_contact_stiffness(p: ParameterSet) -> float:
    """Static contact force per rad of position command, F/thc, lbf/rad.

    The DC gain from ``thc`` to ``F`` of :func:`hydroservo.loops.servo_loop` in contact: the
    sensor spring KC in series with the servo's leakage droop,
    ``1 / (1/KC + R / (D RL KS PG))``.

    Parameters
    ----------
    p : ParameterSet

    Returns
    -------
    float
    """
    from .loops import servo_loop

    sys = servo_loop(p, contact=True)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    dc = D - C @ np.linalg.solve(A, B)
    return float(dc[sys.output_labels.index("F"), sys.input_labels.index("thc")])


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


def describe_interface(interface: RigInterface, p: ParameterSet, update_hz: float | None = None,
                       forces_lb: tuple[float, ...] | None = None,
                       barrier_rad: float | None = None) -> dict[str, object]:
    """The physical quantities an interface implies, for the report.

    Parameters
    ----------
    interface : RigInterface
    p : ParameterSet
        The servo (for the static contact stiffness and the droop).
    update_hz : float, optional
        Default ``p.update_hz``.
    forces_lb : tuple of float, optional
        Forces at which to report the droop lead (and the headroom against LIMITC); default
        the calibration runs' steady forces (:func:`calibration_forces_lb`).
    barrier_rad : float, optional
        Barrier angle for the force reachable inside LIMITC and the headroom; None (no
        barrier) leaves those out.

    Returns
    -------
    dict
        Plain numbers (JSON-able).
    """
    hz = p.update_hz if update_hz is None else update_hz
    forces = calibration_forces_lb() if forces_lb is None else tuple(forces_lb)
    k_static = static_contact_stiffness(p)
    limit = limitc_rad(interface)
    unit = rate_per_comrat(interface, hz)
    out: dict[str, object] = {
        "update_hz": hz,
        "rate_per_comrat_rad_s": unit,
        "rate_limit_rad_s": LIMITR_COUNTS * unit,
        "rad_per_upcom": interface.rad_per_upcom,
        "rad_per_da_step": interface.rad_per_count,
        "lb_per_force_count": interface.lb_per_count,
        "adc_full_scale_lb": interface.adc_full_scale_lb,
        "limitc_rad": limit,
        "fg_per_shift": {int(s): physical_fg(interface, hz, s) for s in range(0, 8)},
        "static_contact_stiffness_lb_rad": k_static,
        "force_per_da_step_lb": k_static * interface.rad_per_count,
        "delta_thF_lsb_per_fg": k_static * interface.rad_per_count / unit,
    }
    out["droop_lead_rad"] = {float(f): droop_lead_rad(p, f) for f in forces}
    if barrier_rad is not None:
        out["barrier_rad"] = barrier_rad
        out["max_force_inside_limitc_lb"] = max(limit - barrier_rad, 0.0) * k_static
        out["headroom_rad"] = {float(f): limit - barrier_rad - f / k_static for f in forces}
    return out


def interface_notes(interface: RigInterface, p: ParameterSet, barrier_rad: float | None = None
                    ) -> list[str]:
    """Sentences for the report: the inferred scaling and what it implies.

    Parameters
    ----------
    interface : RigInterface
    p : ParameterSet
    barrier_rad : float, optional
        The experiment's barrier (None: no barrier, no headroom sentence).
    """
    d = describe_interface(interface, p, barrier_rad=barrier_rad)
    fgs = ", ".join(f"{s}: {v:.4g}" for s, v in d["fg_per_shift"].items() if 1 <= s <= 6)
    notes = [
        f"Interface (inferred): {interface.adc_bits}-bit A/D at {interface.lb_per_count:g} "
        f"lbf/count (full scale {d['adc_full_scale_lb']:.4g} lbf); 10-bit D/A at "
        f"{interface.rad_per_count:.4g} rad/count; SHFTP {interface.shftp}; "
        f"{d['rate_per_comrat_rad_s']:.4g} rad/s per COMRAT count at {d['update_hz']:g} "
        f"updates/s (rate limit LIMITR: {d['rate_limit_rad_s']:.4g} rad/s); LIMITC = "
        f"{d['limitc_rad']:.4g} rad.",
        f"FG per force shift (rad/(s lbf)): {fgs}.",
        f"Static contact stiffness F/thc = {d['static_contact_stiffness_lb_rad']:.4g} lbf/rad "
        f"(sensor in series with the servo's droop): one D/A step is "
        f"{d['force_per_da_step_lb']:.3g} lbf, dthF = {d['delta_thF_lsb_per_fg']:.4g} x FG LSB.",
    ]
    if barrier_rad is not None:
        run, rate, fg, _ = max(CALIBRATION_RUNS, key=lambda r: r[1] / r[2])
        notes.append(
            f"Droop headroom: the largest force inside LIMITC with the barrier at "
            f"{barrier_rad:g} rad is {d['max_force_inside_limitc_lb']:.4g} lbf; the "
            f"calibration runs need at most {rate:g}/{fg:g} = {rate / fg:.4g} lbf (run {run}).")
    return notes
