"""FEEL2, a successor to FEEL in the same 18-bit arithmetic: FG1, force laws, software loops.

FEEL's memory and cycle are kept word for word; FEEL2's own words live in a second table
(``ext``). Each addition is behind a bit of ``ext[MODE]``; with ``MODE = 0`` a cycle is
FEEL's. More in ``docs/feel2.md``.
"""

from __future__ import annotations

import numba
import numpy as np

from . import feel
from .feel import (
    BIAS,
    COMPOS,
    COMRAT,
    DEDBND,
    EITEEN,
    FEDBND,
    FORCE,
    INC,
    INTCO2,
    INTFOR,
    INTRAT,
    IO_CYCLE,
    IO_DA2,
    IO_DA3,
    IO_SLOPE,
    LIMITC,
    LIMITF,
    LIMITR,
    RATCNT,
    RATDLY,
    RFORCE,
    SLOPE_NEGATIVE,
    SLOPE_POSITIVE,
    SLOPE_START,
    UPCOM,
    UPDCNT,
    UPDDLY,
    UPRATE,
    clamp_word,
    outside_deadband,
    saturating_add,
)
from .pdp9 import (
    WORD_MASK,
    da_field_to_count,
    da_word,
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

__all__ = ["EXT_NAMES", "N_EXT", "SW_FG1", "SW_LAW", "SW_LOOPS", "LAW_CODES", "IO_DA1",
           "IO_DA5", "IO_SIZE", "initial_ext", "initial_io", "signed_ext", "magnitude",
           "saturate", "sat_add", "mul_shift", "isqrt", "force_law", "feel2_cycle",
           "feel2_run", "valve_count", "fg1_count"]

# --- FEEL2's own table ----------------------------------------------------------------------
EXT_NAMES = (
    "MODE",    # switches of the additions: SW_FG1 | SW_LAW | SW_LOOPS
    "FSET",    # force setpoint, INTFOR units
    "LAWK",    # force law: 0 linear, 1 square, 2 sqrt
    "FREF",    # the laws' normalising force, INTFOR units (>= 1)
    "FG1M",    # FG1 multiplier (valve quarter-counts per A/D count, times 2**FG1S)
    "FG1S",    # FG1 shift
    "PGM",     # position gain multiplier (valve quarter-counts per UPCOM unit, x 2**PGS)
    "PGS",     # position gain shift
    "LIMITV",  # valve word limit, quarter-counts
    "KLA",     # tach lag: pole coefficient (x 2**CSHFT)
    "KLB",     # tach lag: input coefficient (x 2**CSHFT)
    "KVC",     # lead/lag: pole coefficient (x 2**CSHFT)
    "KVD0",    # lead/lag: coefficient of IL now (quarter-counts per tach count x 2**CSHFT)
    "KVD1",    # lead/lag: coefficient of IL one update ago
    "CSHFT",   # coefficient fraction bits
    "GUARD",   # guard bits of the filter states
    "POS",     # position read (UPCOM units)
    "TACH",    # tachometer read (tach counts)
    "TACHP",   # TACH one update ago
    "ILG",     # lagged tach, tach counts x 2**GUARD
    "ILGP",    # ILG one update ago
    "IVG",     # rate feedback, valve quarter-counts x 2**GUARD
    "FG1W",    # FG1 term, valve quarter-counts
    "PGW",     # position term, valve quarter-counts
    "VALVE",   # valve word written to the D/A, quarter-counts
)
N_EXT = len(EXT_NAMES)
MODE, FSET, LAWK, FREF, FG1M, FG1S, PGM, PGS, LIMITV = range(9)
KLA, KLB, KVC, KVD0, KVD1, CSHFT, GUARD = range(9, 16)
POS, TACH, TACHP, ILG, ILGP, IVG, FG1W, PGW, VALVE = range(16, 25)

#: MODE bits.
SW_FG1 = 1    # FG1 in software: force to a D/A word (channel 1, or into the valve word)
SW_LAW = 2    # force setpoint and force law on the force error
SW_LOOPS = 4  # position and rate loops in software, valve current through D/A channel 5

LAW_LINEAR, LAW_SQUARE, LAW_SQRT = 0, 1, 2
LAW_CODES = {"linear": LAW_LINEAR, "square": LAW_SQUARE, "sqrt": LAW_SQRT}

# io: FEEL's slots, then FEEL2's two D/A words.
IO_DA1 = feel.IO_SIZE       # FG1 term for the analog valve amplifier: SCALCM(-FG1W) + 10000
IO_DA5 = feel.IO_SIZE + 1   # valve current word (software loops): SCALCM(VALVE) + 50000
IO_SIZE = feel.IO_SIZE + 2

_MAX = 0o377777
_MIN = 0o400000


def initial_ext(**values: int) -> np.ndarray:
    """FEEL2's table, every addition off; ``values`` set words by name (signed integers).

    Raises
    ------
    ValueError
        On an unknown name or a value that is not an 18-bit signed integer.
    """
    ext = np.zeros(N_EXT, dtype=np.int64)
    ext[FREF] = 1
    for name, v in values.items():
        if name not in EXT_NAMES:
            raise ValueError(f"unknown FEEL2 variable {name!r}; they are {', '.join(EXT_NAMES)}")
        v = int(v)
        if not -(2**17) <= v < 2**17:
            raise ValueError(f"{name} = {v} does not fit an 18-bit signed word")
        ext[EXT_NAMES.index(name)] = v & WORD_MASK
    return ext


def initial_io() -> np.ndarray:
    """A fresh FEEL2 I/O array (FEEL's slots first)."""
    return np.zeros(IO_SIZE, dtype=np.int64)


def signed_ext(ext: np.ndarray) -> dict[str, int]:
    """FEEL2's table as signed integers, by name."""
    return {n: int(to_signed(int(ext[i]))) for i, n in enumerate(EXT_NAMES)}


# --- arithmetic of the additions ------------------------------------------------------------


@numba.njit(cache=True)
def magnitude(w):
    """True magnitude of a word (SPA, then CMA TAD 1): 400000 gives 400000 (2**17)."""
    s = to_signed(w)
    return -s if s < 0 else s


@numba.njit(cache=True)
def saturate(v):
    """A signed integer clipped to +-377777 (symmetric: sign-magnitude results), as a word."""
    if v > _MAX:
        return _MAX
    if v < -_MAX:
        return to_word(-_MAX)
    return to_word(v)


@numba.njit(cache=True)
def sat_add(a, b):
    """Add two words, saturating at +-377777 (for every sum of FEEL2's loops)."""
    return saturate(to_signed(a) + to_signed(b))


@numba.njit(cache=True)
def mul_shift(x, m, s):
    """Gain by a multiplier and a shift, in sign-magnitude: ``sign(x m) (|x| |m| >> s)``.

    The EAE's MUL of the two magnitudes (a 36-bit product in AC:MQ), a long right shift, the
    sign put back: it rounds towards zero, so a gain has no bias between signs. The result is
    saturated to 18 bits (the interface's checks keep full-scale inputs from reaching it).
    """
    p = (magnitude(x) * magnitude(m)) >> s
    if is_negative(x) != is_negative(m):
        p = -p
    return saturate(p)


@numba.njit(cache=True)
def isqrt(n):
    """Integer square root, ``floor(sqrt(n))`` for ``0 <= n < 2**36`` (bit by bit)."""
    root = 0
    bit = 1 << 34
    while bit > n:
        bit >>= 2
    while bit != 0:
        if n >= root + bit:
            n -= root + bit
            root = (root >> 1) + bit
        else:
            root >>= 1
        bit >>= 2
    return root


@numba.njit(cache=True)
def force_law(x, law, ref):
    """phi(x): ``x``, ``sign(x) floor(x**2 / ref)`` or ``sign(x) floor(sqrt(|x| ref))``.

    ``hydroservo.model.control_laws.ForceLaw``'s three laws in integer words, normalised at
    ``ref`` (phi(ref) = ref); saturated to 18 bits.
    """
    if law == LAW_LINEAR:
        return to_word(x)
    mag = magnitude(x)
    r = to_signed(ref)
    if law == LAW_SQUARE:
        q = (mag * mag) // r
    else:
        q = isqrt(mag * r)
    if is_negative(x):
        q = -q
    return saturate(q)


# --- the cycle --------------------------------------------------------------------------------


@numba.njit(cache=True)
def _soft(x, deadband):
    # FLIMIT's deadband step: towards zero by the band.
    if not is_negative(x):
        return tad(x, negate(deadband))
    return tad(x, deadband)


@numba.njit(cache=True)
def _read(adrb, read_shift):
    return lrss(negate(to_word(adrb)), read_shift)


@numba.njit(cache=True)
def _software_loops(mem, ext, io):
    # Position error, the tach lag and the lead/lag (Tustin), the valve word; every cycle.
    cs = ext[CSHFT]
    g = ext[GUARD]
    err = tad(mem[UPCOM], negate(ext[POS]))
    ext[PGW] = mul_shift(err, ext[PGM], ext[PGS])
    tach_sum = saturate((to_signed(ext[TACH]) + to_signed(ext[TACHP])) << g)
    ilg = sat_add(mul_shift(ext[ILGP], ext[KLA], cs), mul_shift(tach_sum, ext[KLB], cs))
    ivg = sat_add(mul_shift(ext[IVG], ext[KVC], cs),
                  sat_add(mul_shift(ilg, ext[KVD0], cs), mul_shift(ext[ILGP], ext[KVD1], cs)))
    ext[ILG] = ilg
    ext[IVG] = ivg
    ext[ILGP] = ilg
    ext[TACHP] = ext[TACH]
    valve = sat_add(ext[PGW], negate(lrss(ivg, g)))
    if ext[MODE] & SW_FG1:
        valve = sat_add(valve, negate(ext[FG1W]))
    valve = clamp_word(valve, ext[LIMITV])
    ext[VALVE] = valve
    io[IO_DA5] = da_word(5, scalcm(valve))


@numba.njit(cache=True)
def _update(mem, ext, io, switches, force_shift, shftp, ones):
    mode = ext[MODE]
    intfor = tad(lrss(mem[FORCE], force_shift), mem[BIAS])
    mem[INTFOR] = intfor
    io[IO_DA3] = da_word(3, scalcm(intfor))
    if mode & SW_LAW:
        # The force error: the setpoint is subtracted after the scope shows the force.
        intfor = tad(intfor, negate(ext[FSET]))
        mem[INTFOR] = intfor

    count = tad(mem[UPDCNT], WORD_MASK)
    mem[UPDCNT] = count
    if count == 0:
        mem[UPDCNT] = to_word(mem[UPDDLY])
        if outside_deadband(intfor, mem[FEDBND], ones):
            intfor = _soft(intfor, mem[FEDBND])
            mem[INTFOR] = intfor
            phi = force_law(intfor, ext[LAWK], ext[FREF]) if mode & SW_LAW else intfor
            mem[RFORCE] = clamp_word(phi, mem[LIMITF])
        else:
            mem[RFORCE] = 0
        intrat = tad(mem[COMRAT], negate(mem[RFORCE]))
        mem[INTRAT] = intrat
        if outside_deadband(intrat, mem[DEDBND], ones):
            intrat = _soft(intrat, mem[DEDBND])
            mem[INTRAT] = intrat
            mem[UPRATE] = clamp_word(intrat, mem[LIMITR])
        else:
            mem[UPRATE] = 0
        eiteen = saturating_add(mem[EITEEN], mem[UPRATE])
        mem[EITEEN] = eiteen
        mem[COMPOS] = eiteen

    if is_negative(switches):
        mem[EITEEN] = 0
        mem[COMPOS] = 0
    intco2 = lrss(mem[COMPOS], shftp)
    mem[INTCO2] = intco2
    upcom = clamp_word(intco2, mem[LIMITC])
    mem[UPCOM] = upcom
    io[IO_DA2] = da_word(2, scalcm(upcom))

    if mode & SW_FG1:
        ext[FG1W] = mul_shift(mem[FORCE], ext[FG1M], ext[FG1S])
        if not mode & SW_LOOPS:
            io[IO_DA1] = da_word(1, scalcm(negate(ext[FG1W])))
    if mode & SW_LOOPS:
        _software_loops(mem, ext, io)


@numba.njit(cache=True)
def feel2_cycle(mem, ext, io, adrb, adrb_pos, adrb_tach, switches, force_shift, read_shift,
                shftp, ones_complement_gsm):
    """One FEEL2 update: FEEL's cycle with the additions ``ext[MODE]`` switches on.

    Parameters
    ----------
    mem : numpy.ndarray
        FEEL's memory (:func:`hydroservo.computer.feel.initial_memory`), modified in place.
    ext : numpy.ndarray
        FEEL2's table (:func:`initial_ext`), modified in place.
    io : numpy.ndarray
        I/O array of length ``IO_SIZE`` (FEEL's slots first), modified in place; a fresh one
        runs START first.
    adrb : int
        The force A/D buffer word.
    adrb_pos, adrb_tach : int
        The position and tachometer A/D buffer words (read only with ``SW_LOOPS``).
    switches, force_shift, read_shift, shftp, ones_complement_gsm
        As for :func:`hydroservo.computer.feel.feel_cycle_gsm`.

    Returns
    -------
    int
        The position command word (D/A channel 2), as FEEL returns it.
    """
    slope = io[IO_SLOPE]
    if slope == SLOPE_START:
        feel.feel_start(mem, io)
    elif slope != SLOPE_POSITIVE and slope != SLOPE_NEGATIVE:
        raise ValueError("feel2_cycle: io[IO_SLOPE] must be SLOPE_START, _POSITIVE or _NEGATIVE")
    positive = io[IO_SLOPE] == SLOPE_POSITIVE
    switches = to_word(switches)

    count = tad(mem[RATCNT], WORD_MASK)
    mem[RATCNT] = count
    if count == 0:
        if positive:
            mem[COMRAT] = tad(mem[COMRAT], mem[INC])
        else:
            mem[COMRAT] = tad(mem[COMRAT], negate(mem[INC]))
        mem[RATCNT] = to_word(mem[RATDLY])
    feel.scope_command(mem, io)
    mem[FORCE] = _read(adrb, read_shift)
    if ext[MODE] & SW_LOOPS:
        ext[POS] = _read(adrb_pos, feel.DEFAULT_READ_SHIFT)
        ext[TACH] = _read(adrb_tach, feel.DEFAULT_READ_SHIFT)
    _update(mem, ext, io, switches, force_shift, shftp, ones_complement_gsm)
    _pulse_and_relay(mem, io, switches, positive, ones_complement_gsm)
    feel.slope_turn(mem, io, positive)
    io[IO_CYCLE] += 1
    return io[IO_DA2]


@numba.njit(cache=True)
def _pulse_and_relay(mem, io, switches, positive, ones):
    amplitude = mem[feel.TIMER] if positive else negate(mem[feel.TIMER])
    io[feel.IO_DA4_PULSE] = da_word(4, scalcm(llss(amplitude, 2, 0)))
    io[feel.IO_DA4] = da_word(4, scalcm(0))
    address = tad(0, switches & 0o777)
    mem[feel.ADREL] = address
    value = mem[address] if address < mem.shape[0] else 0
    io[feel.IO_RELAY] = sign_magnitude(value, ones)


@numba.njit(cache=True)
def feel2_run(mem, ext, io, adrb_words, pos_words, tach_words, switches, force_shift,
              read_shift, shftp, ones_complement_gsm):
    """One :func:`feel2_cycle` per A/D word, recording ``io`` after each (as ``feel_run``)."""
    n = adrb_words.shape[0]
    trace = np.empty((n, IO_SIZE), dtype=np.int64)
    for k in range(n):
        feel2_cycle(mem, ext, io, adrb_words[k], pos_words[k], tach_words[k], switches,
                    force_shift, read_shift, shftp, ones_complement_gsm)
        trace[k, :] = io
    return trace


@numba.njit(cache=True)
def valve_count(io):
    """Signed count of the valve D/A (channel 5) written by the last cycle."""
    return da_field_to_count(io[IO_DA5])


@numba.njit(cache=True)
def fg1_count(io):
    """Signed count of the FG1 D/A (channel 1) written by the last cycle."""
    return da_field_to_count(io[IO_DA1])
