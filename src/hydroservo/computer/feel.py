"""FEEL, the PDP-9 fine-motion program of the thesis, ported by behaviour.

More in ``docs/feel-port.md``.
"""

from __future__ import annotations

from numbers import Integral

import numba
import numpy as np

from .pdp9 import (
    SIGN_BIT,
    WORD_MASK,
    da_field_to_count,
    da_word,
    gsm,
    is_negative,
    llss,
    lrss,
    negate,
    scalcm,
    sign_magnitude,
    tad,
    to_signed,
    to_word,
)

__all__ = ["VARIABLE_NAMES", "N_VARIABLES", "COMRAT", "INTRAT", "UPRATE", "UPCOM", "INTCO2",
           "EITEEN", "COMPOS", "FORCE", "RFORCE", "INTFOR", "CHAN", "APL", "INC", "CNT",
           "TIMER", "VMAX", "VMIN", "TINC", "BIAS", "ADREL", "RATCNT", "RATDLY", "UPDCNT",
           "UPDDLY", "LIMITR", "LIMITF", "LIMITC", "DEDBND", "FEDBND",
           "LISTING_INITIAL_VALUES", "DEFAULT_READ_SHIFT", "DEFAULT_FORCE_SHIFT",
           "DEFAULT_SHFTP", "IO_DA0", "IO_DA2", "IO_DA3", "IO_DA4", "IO_DA4_PULSE",
           "IO_RELAY", "IO_SLOPE", "IO_CYCLE", "IO_SIZE", "SLOPE_START", "SLOPE_POSITIVE",
           "SLOPE_NEGATIVE", "initial_memory", "initial_io", "signed_variables",
           "feel_start", "scope_command", "slope_turn", "outside_deadband", "soft_limit",
           "clamp_word", "saturating_add",
           "feel_cycle",
           "feel_cycle_gsm", "feel_run", "decode_da", "position_command_count"]

# --- memory layout: the listing's variable table, in order -------------------------------------
VARIABLE_NAMES = (
    "COMRAT",
    "INTRAT",
    "UPRATE",
    "UPCOM",
    "INTCO2",
    "EITEEN",
    "COMPOS",
    "FORCE",
    "RFORCE",
    "INTFOR",
    "CHAN",
    "APL",
    "INC",
    "CNT",
    "TIMER",
    "VMAX",
    "VMIN",
    "TINC",
    "BIAS",
    "ADREL",
    "RATCNT",
    "RATDLY",
    "UPDCNT",
    "UPDDLY",
    "LIMITR",
    "LIMITF",
    "LIMITC",
    "DEDBND",
    "FEDBND",
)
N_VARIABLES = len(VARIABLE_NAMES)

# Named addresses (offsets from COMRAT). Spelled out, not generated, so that numba sees them as
# plain global constants and linters can check their use.
COMRAT = 0
INTRAT = 1
UPRATE = 2
UPCOM = 3
INTCO2 = 4
EITEEN = 5
COMPOS = 6
FORCE = 7
RFORCE = 8
INTFOR = 9
CHAN = 10
APL = 11
INC = 12
CNT = 13
TIMER = 14
VMAX = 15
VMIN = 16
TINC = 17
BIAS = 18
ADREL = 19
RATCNT = 20
RATDLY = 21
UPDCNT = 22
UPDDLY = 23
LIMITR = 24
LIMITF = 25
LIMITC = 26
DEDBND = 27
FEDBND = 28

# Initial values of the listing (octal), for the variables that are not 0. DEDBND and FEDBND
# read "1?" in the scan (second digit unclear): we take 1, the smallest deadband that still
# ignores zero, and the thesis says they were not used in the final experiments anyway.
LISTING_INITIAL_VALUES = {
    "TIMER": 0o777,
    "RATDLY": 1,
    "UPDDLY": 1,
    "LIMITR": 0o1000,
    "LIMITF": 0o10000,
    "LIMITC": 0o777,
    "DEDBND": 1,
    "FEDBND": 1,
}

# Variables that are magnitudes (limits, deadbands, amplitude, step, delay count): a negative
# value would turn the min/max tests of the listing inside out, so initial_memory refuses it.
_NONNEGATIVE = frozenset({"APL", "INC", "CNT", "LIMITR", "LIMITF", "LIMITC", "DEDBND", "FEDBND"})
# Countdown reloads: 0 would make the next countdown wrap through 2**18 cycles.
_AT_LEAST_ONE = frozenset({"RATDLY", "UPDDLY"})

# Assembly constants of the listing.
DEFAULT_READ_SHIFT = 6
DEFAULT_FORCE_SHIFT = 6
DEFAULT_SHFTP = 7

# --- io layout --------------------------------------------------------------------------------
IO_DA0 = 0  # scope: SCALCM(COMRAT << 2) + 00000
IO_DA2 = 1  # position command to the servo: SCALCM(UPCOM) + 20000
IO_DA3 = 2  # scope: SCALCM(INTFOR) + 30000
IO_DA4 = 3  # timing pulse channel, last word (always back to SCALCM(0) + 40000)
IO_DA4_PULSE = 4  # the timing pulse word itself, SCALCM(+-TIMER << 2) + 40000
IO_RELAY = 5  # relay lamp word (sign-magnitude)
IO_SLOPE = 6  # where the main loop resumes: SLOPE_START, SLOPE_POSITIVE (STP), SLOPE_NEGATIVE
IO_CYCLE = 7  # cycles run since START
IO_SIZE = 8

SLOPE_START = 0
SLOPE_POSITIVE = 1
SLOPE_NEGATIVE = -1

# The address of COMRAT, base of RELAY's address arithmetic, in our array.
_COMRAT_ADDRESS = COMRAT
_RELAY_SELECT_MASK = 0o777
_MAX_POSITIVE = 0o377777
_MIN_NEGATIVE = 0o400000


def initial_memory(**overrides: int) -> np.ndarray:
    """FEEL's memory with the listing's initial values, optionally overridden.

    Parameters
    ----------
    **overrides : int
        Variable name (as in ``VARIABLE_NAMES``) to its initial value as a *signed* integer,
        e.g. ``initial_memory(APL=20, INC=1, DEDBND=1)``. Values must lie in
        ``-131072 .. 131071``; limits, deadbands, APL, INC and CNT must be >= 0, RATDLY and
        UPDDLY >= 1.

    Returns
    -------
    numpy.ndarray
        ``np.int64`` array of ``N_VARIABLES`` words (unsigned 18-bit form), index = address
        relative to COMRAT.

    Raises
    ------
    ValueError
        On an unknown name, a non-integer value or a value out of range; the message names the
        variable.

    Notes
    -----
    These are the values assembled into core, before START runs. START (run by the first
    :func:`feel_cycle`) then sets COMRAT and EITEEN to 0 and RATCNT and UPDCNT to 1, so
    overriding those four has no effect on a run.
    """
    mem = np.zeros(N_VARIABLES, dtype=np.int64)
    for name, value in LISTING_INITIAL_VALUES.items():
        mem[VARIABLE_NAMES.index(name)] = value
    for name, value in overrides.items():
        if name not in VARIABLE_NAMES:
            raise ValueError(
                f"unknown FEEL variable {name!r}; the variables are {', '.join(VARIABLE_NAMES)}"
            )
        if isinstance(value, bool) or not isinstance(value, Integral):
            raise ValueError(f"{name} must be an integer, got {value!r}")
        value = int(value)
        if not -(SIGN_BIT) <= value <= SIGN_BIT - 1:
            raise ValueError(
                f"{name} = {value} does not fit an 18-bit signed word (-131072 .. 131071)"
            )
        if name in _NONNEGATIVE and value < 0:
            raise ValueError(f"{name} = {value} must be >= 0 (it is a magnitude)")
        if name in _AT_LEAST_ONE and value < 1:
            raise ValueError(f"{name} = {value} must be >= 1 (cycles between updates)")
        mem[VARIABLE_NAMES.index(name)] = value & WORD_MASK
    return mem


def initial_io() -> np.ndarray:
    """A fresh I/O array: nothing written yet, START pending.

    Returns
    -------
    numpy.ndarray
        ``np.int64`` zeros of length ``IO_SIZE`` (``IO_SLOPE == SLOPE_START``).
    """
    return np.zeros(IO_SIZE, dtype=np.int64)


def signed_variables(mem: np.ndarray) -> dict[str, int]:
    """The FEEL variables as signed integers, by name (for reports and debugging).

    Parameters
    ----------
    mem : numpy.ndarray
        FEEL memory (at least ``N_VARIABLES`` words).

    Returns
    -------
    dict of str to int
        ``{name: to_signed(mem[address])}`` for the names of ``VARIABLE_NAMES``.
    """
    return {name: int(to_signed(int(mem[i]))) for i, name in enumerate(VARIABLE_NAMES)}


# --- pieces of the program ------------------------------------------------------------------


@numba.njit(cache=True, inline="always")
def feel_start(mem, io):
    """START: COMRAT := 0; EITEEN := 0; RATCNT := 1; UPDCNT := 1; then the loop is at STP.

    Parameters
    ----------
    mem : numpy.ndarray
        FEEL memory, modified in place.
    io : numpy.ndarray
        I/O array, modified in place: ``IO_SLOPE`` := ``SLOPE_POSITIVE``, ``IO_CYCLE`` := 0.
    """
    mem[COMRAT] = 0
    mem[EITEEN] = 0
    mem[RATCNT] = 1
    mem[UPDCNT] = 1
    io[IO_SLOPE] = SLOPE_POSITIVE
    io[IO_CYCLE] = 0


@numba.njit(cache=True)
def outside_deadband(x, deadband, ones_complement_gsm):
    """The listing's test "|x| - deadband > 0": GSM, TAD the negated deadband; a zero
    difference counts as inside the band (FEEL and FEEL2 share it)."""
    mag, _link = gsm(x, ones_complement_gsm)
    d = tad(mag, negate(deadband))
    return d != 0 and not is_negative(d)


@numba.njit(cache=True)
def soft_limit(x, deadband, limit):
    """FLIMIT / RLIMIT: ``(x less the deadband towards zero, that clamped to +-limit)``
    (FEEL's, and the arm's accommodation per hand axis)."""
    # FLIMIT / RLIMIT: subtract the deadband towards zero (a soft deadband, and the caller
    # stores the reduced x back), then clamp to +-limit. Compares are TAD-and-test-sign.
    if not is_negative(x):
        x = tad(x, negate(deadband))
        if is_negative(tad(x, negate(limit))):
            return x, x
        return x, to_word(limit)
    x = tad(x, deadband)
    if is_negative(tad(x, limit)):
        return x, negate(limit)
    return x, x


@numba.njit(cache=True)
def clamp_word(x, limit):
    """CLIMIT: clamp a word to +-limit, compares by TAD-and-test-sign (FEEL and FEEL2)."""
    if not is_negative(x):
        if is_negative(tad(x, negate(limit))):
            return to_word(x)
        return to_word(limit)
    if is_negative(tad(x, limit)):
        return negate(limit)
    return to_word(x)


@numba.njit(cache=True)
def saturating_add(eiteen, uprate):
    """INTGRL: add, but saturate instead of wrapping when two operands of one sign give a
    sum of the other sign (FEEL and FEEL2)."""
    s = tad(eiteen, uprate)
    e_neg = is_negative(eiteen)
    u_neg = is_negative(uprate)
    if not e_neg and not u_neg and is_negative(s):
        return _MAX_POSITIVE
    if e_neg and u_neg and not is_negative(s):
        return _MIN_NEGATIVE
    return s


# The helpers FEEL's cycle calls with the memory and I/O arrays are inlined (numba IR):
# a compiled call with array arguments costs their reference counts, a quarter of the
# engine's update before (docs/engine.md). Inlining changes no operation: results are bitwise.
@numba.njit(cache=True, inline="always")
def scope_command(mem, io):
    """D/A channel 0, the scope's commanded rate (FEEL and FEEL2 alike)."""
    # D/A ch 0 <- SCALCM(COMRAT << 2): LLSS 2 makes COMRAT one D/A count per unit; the two MQ
    # bits it shifts in are dropped by SCALCM's mask.
    io[IO_DA0] = da_word(0, scalcm(llss(mem[COMRAT], 2)))


@numba.njit(cache=True, inline="always")
def slope_turn(mem, io, positive):
    """The slope's turn at the end of a cycle (FEEL and FEEL2 alike): once the next
    increment would carry the commanded rate ``COMRAT`` past ``APL``, hold it at +/-APL,
    record it in ``VMAX`` or ``VMIN`` and reverse the slope.

    Parameters
    ----------
    mem, io : np.ndarray of int64
        The program's memory and I/O words (changed in place).
    positive : bool
        Whether the slope is rising.
    """
    if positive:
        tinc = tad(mem[COMRAT], mem[INC])
        mem[TINC] = tinc
        if not is_negative(tad(tinc, negate(mem[APL]))):
            mem[COMRAT] = to_word(mem[APL])
            scope_command(mem, io)
            mem[VMAX] = mem[COMRAT]
            io[IO_SLOPE] = SLOPE_NEGATIVE
    else:
        tinc = tad(mem[INC], negate(mem[COMRAT]))
        mem[TINC] = tinc
        if not is_negative(tad(tinc, negate(mem[APL]))):
            mem[COMRAT] = negate(mem[APL])
            scope_command(mem, io)
            mem[VMIN] = mem[COMRAT]
            io[IO_SLOPE] = SLOPE_POSITIVE


@numba.njit(cache=True, inline="always")
def _read(mem, adrb, read_shift):
    # READ: the A/D buffer word, negated, shifted right; stored in FORCE.
    mem[FORCE] = lrss(negate(to_word(adrb)), read_shift)


@numba.njit(cache=True, inline="always")
def _update(mem, io, switches, force_shift, shftp, ones_complement_gsm):
    # Subroutine UPDATE, in the order of the flow chart (Figure B-1).
    intfor = tad(lrss(mem[FORCE], force_shift), mem[BIAS])
    mem[INTFOR] = intfor
    # Scope shows INTFOR before FLIMIT may overwrite it.
    io[IO_DA3] = da_word(3, scalcm(intfor))

    count = tad(mem[UPDCNT], WORD_MASK)  # UPDCNT - 1
    mem[UPDCNT] = count
    if count == 0:
        mem[UPDCNT] = to_word(mem[UPDDLY])
        if outside_deadband(intfor, mem[FEDBND], ones_complement_gsm):
            intfor, rforce = soft_limit(intfor, mem[FEDBND], mem[LIMITF])
            mem[INTFOR] = intfor
            mem[RFORCE] = rforce
        else:
            mem[RFORCE] = 0
        intrat = tad(mem[COMRAT], negate(mem[RFORCE]))
        mem[INTRAT] = intrat
        if outside_deadband(intrat, mem[DEDBND], ones_complement_gsm):
            # RLIMIT is "the same" as FLIMIT, so it overwrites INTRAT as FLIMIT does INTFOR.
            intrat, uprate = soft_limit(intrat, mem[DEDBND], mem[LIMITR])
            mem[INTRAT] = intrat
            mem[UPRATE] = uprate
        else:
            mem[UPRATE] = 0
        eiteen = saturating_add(mem[EITEEN], mem[UPRATE])
        mem[EITEEN] = eiteen
        mem[COMPOS] = eiteen
    # Between updates RFORCE, INTRAT, UPRATE keep their last values and the integrator holds;
    # the output path below still runs every cycle.

    if is_negative(switches):  # console switch 0 (the sign bit) resets the integrator
        mem[EITEEN] = 0
        mem[COMPOS] = 0
    intco2 = lrss(mem[COMPOS], shftp)
    mem[INTCO2] = intco2
    upcom = clamp_word(intco2, mem[LIMITC])
    mem[UPCOM] = upcom
    io[IO_DA2] = da_word(2, scalcm(upcom))


@numba.njit(cache=True, inline="always")
def _timing_pulse(mem, io, positive):
    # D/A ch 4: a pulse of +-TIMER (scaled like COMRAT) then back to zero, so the scope can be
    # triggered on the cycle; its sign tells the slope.
    amplitude = mem[TIMER] if positive else negate(mem[TIMER])
    io[IO_DA4_PULSE] = da_word(4, scalcm(llss(amplitude, 2)))
    io[IO_DA4] = da_word(4, scalcm(0))


@numba.njit(cache=True, inline="always")
def _relay(mem, io, switches, ones_complement_gsm):
    # RELAY: the lamps show the word at COMRAT + (switches AND 777), in sign-magnitude.
    address = tad(_COMRAT_ADDRESS, switches & _RELAY_SELECT_MASK)
    mem[ADREL] = address
    value = mem[address] if address < mem.shape[0] else 0
    io[IO_RELAY] = sign_magnitude(value, ones_complement_gsm)


@numba.njit(cache=True, inline="always")
def feel_cycle(mem, io, adrb, switches, force_shift, read_shift, shftp):
    """One update of the computer: one trip around STP or STN, with the amplitude test.

    Parameters
    ----------
    mem : numpy.ndarray
        FEEL memory (``np.int64`` words, at least ``N_VARIABLES`` of them), modified in place.
    io : numpy.ndarray
        I/O array of length ``IO_SIZE``, modified in place. If ``io[IO_SLOPE]`` is
        ``SLOPE_START`` (a fresh array), START runs first.
    adrb : int
        The 18-bit A/D buffer word READ sees this cycle (reduced modulo 2**18).
    switches : int
        The console switch register (reduced modulo 2**18): bit 0 (the sign, 400000) held
        down resets the integrator; the low 9 bits select what the relay lamps show.
    force_shift : int
        Right shift of FORCE into INTFOR (the listing's: ``DEFAULT_FORCE_SHIFT`` = 6).
    read_shift : int
        Right shift READ applies to the negated A/D word (``DEFAULT_READ_SHIFT`` = 6).
    shftp : int
        SHFTP, right shift of COMPOS into INTCO2 (``DEFAULT_SHFTP`` = 7).

    Returns
    -------
    int
        The word written to D/A channel 2 (the position command), also in ``io[IO_DA2]``.

    Notes
    -----
    Uses the hardware (one's complement) GSM; :func:`feel_cycle_gsm` lets the caller choose.
    The shifts have no Python defaults on purpose: numba dispatches a call that omits a
    defaulted argument through a slow path (tens of microseconds per call from Python).

    Order of one trip (STP shown; STN mirrors it): RATCNT := RATCNT - 1 and, when it reaches 0,
    COMRAT := COMRAT + INC and RATCNT := RATDLY; D/A ch 0; READ; UPDATE; timing pulse on ch 4;
    RELAY; COUNT (no-op); then TINC := COMRAT + INC and, unless TINC - APL < 0, COMRAT := APL,
    D/A ch 0 again, VMAX := APL and the next trip is STN. On STN, TINC := INC - COMRAT (the
    listing's test is "INC - COMRAT - APL < 0") and the turn-around sets COMRAT := -APL,
    VMIN := -APL. Because the step comes before UPDATE, with RATDLY = 1 the integrator never
    sees +-APL itself: the turn-around value is stepped away from before the next UPDATE.
    """
    return feel_cycle_gsm(mem, io, adrb, switches, force_shift, read_shift, shftp, True)


@numba.njit(cache=True, inline="always")
def feel_cycle_gsm(mem, io, adrb, switches, force_shift, read_shift, shftp, ones_complement_gsm):
    """:func:`feel_cycle` with the GSM semantics as an argument.

    Parameters
    ----------
    mem, io, adrb, switches, force_shift, read_shift, shftp
        As for :func:`feel_cycle`.
    ones_complement_gsm : bool
        GSM semantics for the deadband tests and RELAY: True is the PDP-9 hardware (one's
        complement magnitude), False the two's complement reading |x| of ``spec/feel.md``
        (see :func:`hydroservo.computer.pdp9.gsm`). They differ by one count for negative values.

    Returns
    -------
    int
        The word written to D/A channel 2, also in ``io[IO_DA2]``.
    """
    slope = io[IO_SLOPE]
    if slope == SLOPE_START:
        feel_start(mem, io)
    elif slope != SLOPE_POSITIVE and slope != SLOPE_NEGATIVE:
        raise ValueError("feel_cycle: io[IO_SLOPE] must be SLOPE_START, _POSITIVE or _NEGATIVE")
    positive = io[IO_SLOPE] == SLOPE_POSITIVE
    switches = to_word(switches)

    count = tad(mem[RATCNT], WORD_MASK)  # RATCNT - 1
    mem[RATCNT] = count
    if count == 0:
        if positive:
            mem[COMRAT] = tad(mem[COMRAT], mem[INC])
        else:
            mem[COMRAT] = tad(mem[COMRAT], negate(mem[INC]))
        mem[RATCNT] = to_word(mem[RATDLY])
    scope_command(mem, io)
    _read(mem, adrb, read_shift)
    _update(mem, io, switches, force_shift, shftp, ones_complement_gsm)
    _timing_pulse(mem, io, positive)
    _relay(mem, io, switches, ones_complement_gsm)
    # COUNT: busy loop of CNT iterations, only sets the cycle time: nothing to do here.
    slope_turn(mem, io, positive)
    io[IO_CYCLE] += 1
    return io[IO_DA2]


@numba.njit(cache=True)
def feel_run(mem, io, adrb_words, switches, force_shift, read_shift, shftp, ones_complement_gsm):
    """Run one :func:`feel_cycle_gsm` per A/D word, with fixed switches, recording ``io``.

    Parameters
    ----------
    mem, io : numpy.ndarray
        As for :func:`feel_cycle`, modified in place.
    adrb_words : numpy.ndarray
        1-D ``np.int64`` array: the A/D buffer word of each cycle.
    switches : int
        Console switch register, held for the whole run.
    force_shift, read_shift, shftp, ones_complement_gsm
        As for :func:`feel_cycle_gsm`.

    Returns
    -------
    numpy.ndarray
        ``(len(adrb_words), IO_SIZE)`` ``np.int64`` array, row ``k`` = ``io`` after cycle ``k``.
    """
    n = adrb_words.shape[0]
    trace = np.empty((n, IO_SIZE), dtype=np.int64)
    for k in range(n):
        feel_cycle_gsm(
            mem, io, adrb_words[k], switches, force_shift, read_shift, shftp, ones_complement_gsm
        )
        trace[k, :] = io
    return trace


@numba.njit(cache=True)
def decode_da(io, channel):
    """Signed D/A count of the last word written to a channel.

    Parameters
    ----------
    io : numpy.ndarray
        I/O array filled by :func:`feel_cycle`.
    channel : int
        0 (COMRAT scope), 2 (position command), 3 (INTFOR scope) or 4 (timing, last word).

    Returns
    -------
    int
        The 10-bit converter's signed count, ``-511 .. 512``
        (see :func:`hydroservo.computer.pdp9.da_field_to_count`).

    Raises
    ------
    ValueError
        For a channel FEEL does not write.
    """
    if channel == 0:
        word = io[IO_DA0]
    elif channel == 2:
        word = io[IO_DA2]
    elif channel == 3:
        word = io[IO_DA3]
    elif channel == 4:
        word = io[IO_DA4]
    else:
        raise ValueError("decode_da: FEEL writes D/A channels 0, 2, 3 and 4 only")
    return da_field_to_count(word)


@numba.njit(cache=True, inline="always")
def position_command_count(io):
    """Signed D/A count of the position command (channel 2) written by the last cycle.

    Parameters
    ----------
    io : numpy.ndarray
        I/O array filled by :func:`feel_cycle`.

    Returns
    -------
    int
        ``floor(UPCOM / 4)`` for UPCOM within the D/A range, i.e. the count in ``-511 .. 512``.
    """
    return da_field_to_count(io[IO_DA2])
