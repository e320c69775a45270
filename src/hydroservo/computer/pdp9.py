"""PDP-9 18-bit word arithmetic, as FEEL used it.

More in ``docs/pdp9-words.md``.
"""

from __future__ import annotations

import numba

__all__ = ["WORD_BITS", "WORD_MASK", "SIGN_BIT", "DA_FIELD_MASK", "DA_CHANNEL_UNIT",
           "SCALCM_OFFSET", "SCALCM_MASK", "DA_ZERO_LEVEL", "to_word", "to_signed", "tad",
           "cma", "negate", "and_word", "is_negative", "gsm", "lrss", "llss", "scalcm",
           "da_word", "da_channel", "da_field_to_count", "sign_magnitude"]

WORD_BITS = 18
WORD_MASK = 0o777777
SIGN_BIT = 0o400000

# Offset-binary layout of the D/A word written by the LOAD routine.
DA_FIELD_MASK = 0o7777  # low 12 bits: the data field
DA_CHANNEL_UNIT = 0o10000  # channel number sits in bits 12-14 (PDP numbering: bit 0 = MSB)
SCALCM_OFFSET = 0o3774  # SCALCM's additive constant
SCALCM_MASK = 0o7774  # SCALCM's mask: 12-bit field, two lowest bits dropped (10-bit D/A)
# D/A level (field >> 2) that SCALCM(0) produces, taken as the zero of the signed count.
DA_ZERO_LEVEL = SCALCM_OFFSET >> 2  # 511


@numba.njit(cache=True)
def to_word(x):
    """Reduce an integer to an 18-bit word (modulo 2**18).

    Parameters
    ----------
    x : int
        Any integer that fits in an int64, signed or not.

    Returns
    -------
    int
        ``x mod 2**18`` in ``0 .. 0o777777``; negative ``x`` gives its two's complement word.
    """
    return x & WORD_MASK


@numba.njit(cache=True)
def to_signed(w):
    """Interpret a word as a signed two's complement integer.

    Parameters
    ----------
    w : int
        An 18-bit word (higher bits are ignored).

    Returns
    -------
    int
        The value in ``-2**17 .. 2**17 - 1``.
    """
    w = w & WORD_MASK
    if w & SIGN_BIT:
        return w - (WORD_MASK + 1)
    return w


@numba.njit(cache=True)
def tad(a, b):
    """TAD: two's complement add, modulo 2**18.

    Parameters
    ----------
    a, b : int
        Words (or any integers: both are reduced modulo 2**18 first).

    Returns
    -------
    int
        ``(a + b) mod 2**18``. The carry (which TAD would send to the link) is not modelled:
        FEEL never tests the link after a TAD.
    """
    return ((a & WORD_MASK) + (b & WORD_MASK)) & WORD_MASK


@numba.njit(cache=True)
def cma(w):
    """CMA: one's complement of the AC.

    Parameters
    ----------
    w : int
        A word.

    Returns
    -------
    int
        ``w XOR 0o777777``.
    """
    return (w & WORD_MASK) ^ WORD_MASK


@numba.njit(cache=True)
def negate(w):
    """NGTIVE: two's complement negation, CMA then TAD 1.

    Parameters
    ----------
    w : int
        A word.

    Returns
    -------
    int
        ``-w mod 2**18``. ``0`` maps to ``0`` and ``0o400000`` to itself (no representable
        opposite), exactly as CMA, TAD 1 does on the machine.
    """
    return tad(cma(w), 1)


@numba.njit(cache=True)
def and_word(a, b):
    """AND: bitwise and of two words.

    Parameters
    ----------
    a, b : int
        Words.

    Returns
    -------
    int
        ``a AND b`` restricted to 18 bits.
    """
    return a & b & WORD_MASK


@numba.njit(cache=True)
def is_negative(w):
    """Sign test of the AC, as SMA (skip if AC < 0) and SPA (skip if AC >= 0) see it.

    Parameters
    ----------
    w : int
        A word.

    Returns
    -------
    bool
        True when the sign bit (0o400000) is set; SMA skips then, SPA does not.
    """
    return (w & SIGN_BIT) != 0


@numba.njit(cache=True)
def gsm(w, ones_complement=True):
    """EAE GSM (get sign and magnitude): link := sign of AC, AC := magnitude.

    Parameters
    ----------
    w : int
        The AC word.
    ones_complement : bool, optional
        True (default) is the PDP-9 hardware: GSM is the EAE instruction 664000, whose
        micro-bits copy AC bit 0 to the link and *complement* a negative AC, giving its one's
        complement magnitude (``-5`` gives ``4``; the EAE was built for one's complement and
        sign-magnitude operands). False is the two's complement reading of ``spec/feel.md``,
        "AC := |AC|" (``-5`` gives ``5``).

    Returns
    -------
    magnitude : int
        The new AC word. With ``ones_complement`` it is always in ``0 .. 0o377777``, so
        ``0o400000`` gives ``0o377777``. In the two's complement reading ``0o400000`` has no
        representable magnitude: CMA, TAD 1 gives ``0o400000`` back, which read as an unsigned
        word is the true 2**17 but read as a signed word is negative. We keep that machine
        result rather than saturating, because a TAD that follows sees exactly this word.
    link : int
        1 when ``w`` was negative, else 0.
    """
    w = w & WORD_MASK
    if w & SIGN_BIT:
        if ones_complement:
            return w ^ WORD_MASK, 1
        return negate(w), 1
    return w, 0


@numba.njit(cache=True)
def lrss(w, n):
    """LRSS n: arithmetic (sign-filling) right shift of the AC.

    Parameters
    ----------
    w : int
        The AC word.
    n : int
        Shift count, ``n >= 0``. Counts of 18 or more leave only sign bits.

    Returns
    -------
    int
        ``floor(to_signed(w) / 2**n)`` as a word (rounds towards minus infinity, as the
        hardware does: ``-1 >> n`` stays ``-1``).

    Raises
    ------
    ValueError
        If ``n`` is negative.
    """
    if n < 0:
        raise ValueError("lrss: shift count must be >= 0")
    if n > WORD_BITS:
        n = WORD_BITS
    return to_word(to_signed(w) >> n)


@numba.njit(cache=True)
def llss(w, n, mq=0):
    """LLSS n: long left shift of AC:MQ; the AC's low bits are filled from the MQ's high bits.

    Parameters
    ----------
    w : int
        The AC word.
    n : int
        Shift count, ``0 <= n``; counts of 36 or more empty the AC of both registers' bits.
    mq : int, optional
        The MQ word (default 0). FEEL only ever follows LLSS with SCALCM, whose mask drops the
        two bits LLSS 2 brings in from the MQ, so the MQ value never shows in its output.

    Returns
    -------
    int
        The new AC word: bits of ``w`` shifted left by ``n`` (high bits lost), low bits from the
        top of ``mq``. The new MQ is not returned (nothing in FEEL reads it). For ``n >= 36``
        the hardware fills the AC with the link (the old sign); we return that fill.

    Raises
    ------
    ValueError
        If ``n`` is negative.
    """
    if n < 0:
        raise ValueError("llss: shift count must be >= 0")
    w = w & WORD_MASK
    mq = mq & WORD_MASK
    if n <= WORD_BITS:
        return ((w << n) | (mq >> (WORD_BITS - n))) & WORD_MASK
    if n < 2 * WORD_BITS:
        sign_fill = WORD_MASK if (w & SIGN_BIT) else 0
        return ((mq << (n - WORD_BITS)) | (sign_fill >> (2 * WORD_BITS - n))) & WORD_MASK
    return WORD_MASK if (w & SIGN_BIT) else 0


@numba.njit(cache=True)
def scalcm(w):
    """SCALCM: signed AC to the 12-bit offset-binary D/A field, ``(AC + 3774) AND 7774``.

    Parameters
    ----------
    w : int
        The AC word.

    Returns
    -------
    int
        A field in ``0 .. 0o7774`` with the two low bits zero (the D/A resolves 10 bits).
        The add is a TAD, so values outside ``-2044 .. 2051`` wrap around the field rather
        than clip: that is what the machine sent to the D/A.
    """
    return and_word(tad(w, SCALCM_OFFSET), SCALCM_MASK)


@numba.njit(cache=True)
def da_word(channel, field):
    """The word LOAD sends to the D/A: ``channel * 10000 (octal) + field``, added with TAD.

    Parameters
    ----------
    channel : int
        D/A channel number (0-7), placed in bits 12-14.
    field : int
        The data word, normally a :func:`scalcm` result.

    Returns
    -------
    int
        ``TAD(channel * 0o10000, field)``. The listing writes "SCALCM(x) + 20000": because a
        SCALCM field never exceeds ``0o7774`` the add never carries into the channel bits and
        equals an OR. A field wider than 12 bits would carry into them, as the TAD would.
    """
    return tad(to_word(channel * DA_CHANNEL_UNIT), field)


@numba.njit(cache=True)
def da_channel(word):
    """Channel number carried in bits 12-14 of a D/A word.

    Parameters
    ----------
    word : int
        A D/A word as built by :func:`da_word`.

    Returns
    -------
    int
        ``(word >> 12) AND 7``.
    """
    return (word >> 12) & 0o7


@numba.njit(cache=True)
def da_field_to_count(field):
    """Decode a D/A data field to the signed count of the 10-bit converter.

    Parameters
    ----------
    field : int
        A D/A word or field; only its low 12 bits are used, and of those the two lowest are
        ignored (the converter resolves 10 bits).

    Returns
    -------
    int
        ``(field AND 7777) >> 2`` minus 511, in ``-511 .. 512``.

    Notes
    -----
    Mapping: the 10-bit level is ``field >> 2`` (0-1023) and level 511, which is what
    ``SCALCM(0) = 3774`` produces, is taken as zero. With that zero, SCALCM followed by this
    decoding is exactly an arithmetic right shift by 2, ``count = floor(x / 4)`` for every
    ``x`` in ``-2044 .. 2051``, and the listing's timing pulse ``+-TIMER << 2`` with
    ``TIMER = 777`` lands on levels 1022 and 0, symmetric about 511. The standard offset-binary
    zero (level 512) would make SCALCM(0) a -1 count, which the program's author clearly did
    not intend.
    """
    return ((field & DA_FIELD_MASK) >> 2) - DA_ZERO_LEVEL


@numba.njit(cache=True)
def sign_magnitude(w, ones_complement=True):
    """The RELAY display of a word: GSM magnitude, with 400000 added when negative.

    Parameters
    ----------
    w : int
        The word to show.
    ones_complement : bool, optional
        Passed to :func:`gsm` (default: the hardware's one's complement magnitude).

    Returns
    -------
    int
        Non-negative ``w`` unchanged; negative ``w`` as ``TAD(magnitude, 0o400000)``, so the
        sign lamp is lit and the other 17 lamps show the magnitude. With the hardware GSM,
        ``-1`` shows as ``400000`` (one's complement "-0") and ``400000`` as ``777777``. With
        the two's complement reading ``-1`` shows as ``400001`` and ``400000`` wraps to
        ``000000`` (the add overflows), which we keep because it is what "added" does.
    """
    mag, link = gsm(w, ones_complement)
    if link:
        return tad(mag, SIGN_BIT)
    return mag
