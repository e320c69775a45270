"""FEEL's damper law in hand coordinates: the POPEYE arm's accommodation, in PDP-9 words.

On the rig FEEL computes, at each update, ``rate = COMRAT - RFORCE`` with
``RFORCE = FLIMIT((FORCE >> force_shift) + BIAS)`` and integrates the rate into the
position command (:mod:`hydroservo.computer.feel`). On the arm the same steps run per
hand axis (reach, lift, sweep and the three turns): the six A/D counts of the wrist
sensor, a 6 x 6 gain matrix in fixed point (a word per entry and one shift for all:
``(sum_j G_kj FORCE_j) >> gain_shift``, the PDP-9's EAE multiply of two 18-bit words
into the 36-bit AC-MQ, then the shift; the result saturates to an 18-bit word), FEEL's
FLIMIT and RLIMIT with their deadbands and limits, then resolved motion rate control:
the hand-rate words times the inverse Jacobian in fixed point (words and a shift, as the
gains) give each joint's rate word, which FEEL's INTGRL integrates, SHFTP scales and
CLIMIT clamps into that joint's position command.

With the gain matrix diagonal ``2**(gain_shift - force_shift)`` on one axis and zero
elsewhere, and the inverse Jacobian the identity ``2**jinv_shift`` (one joint at the
rig's radius), every word equals FEEL's on that axis: ``floor(x 2**m / 2**(m + s)) =
floor(x / 2**s)`` (``tests/computer/test_accommodation.py`` shows it cycle by cycle).
What FEEL does not have: the multiply (FEEL's gain is its shift), the Jacobian.
"""

from __future__ import annotations

import numba
import numpy as np

from .feel import clamp_word, outside_deadband, saturating_add, soft_limit
from .interface import adrb_word
from .pdp9 import SIGN_BIT, lrss, negate, tad, to_signed, to_word

__all__ = ["HAND_AXES", "saturate_word", "fixed_point_matrix", "hand_accommodation_update"]

#: The hand axes, in the order of the sensor (forces, then torques).
HAND_AXES = 6


@numba.njit(cache=True)
def saturate_word(x):
    """A signed integer to an 18-bit word, saturating at +-(2**17 - 1) / -2**17."""
    if x > SIGN_BIT - 1:
        x = SIGN_BIT - 1
    elif x < -SIGN_BIT:
        x = -SIGN_BIT
    return to_word(x)


def fixed_point_matrix(values, shift: int) -> np.ndarray:
    """Real matrix entries to signed 18-bit words ``round(v 2**shift)``.

    Raises
    ------
    ValueError
        If an entry does not fit an 18-bit word at this shift (choose a smaller shift).
    """
    w = np.rint(np.asarray(values, dtype=float) * 2.0 ** shift)
    if not np.all(np.isfinite(w)) or np.any(np.abs(w) > SIGN_BIT - 1):
        raise ValueError(f"a matrix entry does not fit an 18-bit word at shift {shift} "
                         f"(largest |entry| {np.max(np.abs(values)):.4g}); use a smaller "
                         "shift")
    return w.astype(np.int64)


@numba.njit(cache=True)
def hand_accommodation_update(counts, comrat, gain_words, gain_shift, jinv_words,
                              jinv_shift, bias, fedbnd, limitf, dedbnd, limitr, eiteen,
                              read_shift, shftp, limitc, upcom, uprate,
                              ones_complement_gsm):
    """One update of the hand-coordinate accommodation.

    Parameters
    ----------
    counts : int64 array (6,)
        The wrist sensor's A/D counts this update.
    comrat : int64 array (6,)
        The commanded hand rate, one word per hand axis (FEEL's COMRAT per axis).
    gain_words : int64 array (6, 6)
        The gain matrix (hand frame), signed words; ``gain_shift`` its binary point.
    jinv_words : int64 array (n, 6)
        The inverse Jacobian (hand rates to joint rates), signed words; ``jinv_shift``.
    bias, fedbnd, limitf, dedbnd, limitr : int64 arrays (6,)
        FEEL's BIAS, FEDBND, LIMITF, DEDBND, LIMITR per hand axis (words).
    eiteen : int64 array (n,)
        Each joint's integrator (EITEEN), modified in place.
    read_shift, shftp : int
        FEEL's READ shift and SHFTP.
    limitc : int64 array (n,)
        CLIMIT per joint.
    upcom : int64 array (n,)
        Out: each joint's position command word (UPCOM).
    uprate : int64 array (6,)
        Out: the hand-rate words after RLIMIT (UPRATE per axis).
    ones_complement_gsm : bool
        The GSM FEEL's deadband tests use (the hardware's: True).
    """
    force = np.empty(HAND_AXES, dtype=np.int64)
    for k in range(HAND_AXES):
        # READ: the buffer word negated and shifted back, exactly as FEEL reads its one axis.
        force[k] = lrss(negate(to_word(adrb_word(counts[k], read_shift))), read_shift)
    for k in range(HAND_AXES):
        acc = 0
        for j in range(HAND_AXES):
            acc += gain_words[k, j] * to_signed(force[j])
        intfor = tad(saturate_word(acc >> gain_shift), bias[k])
        rforce = 0
        if outside_deadband(intfor, fedbnd[k], ones_complement_gsm):
            intfor, rforce = soft_limit(intfor, fedbnd[k], limitf[k])
        intrat = tad(comrat[k], negate(rforce))
        rate = 0
        if outside_deadband(intrat, dedbnd[k], ones_complement_gsm):
            intrat, rate = soft_limit(intrat, dedbnd[k], limitr[k])
        uprate[k] = rate
    for i in range(eiteen.shape[0]):
        acc = 0
        for k in range(HAND_AXES):
            acc += jinv_words[i, k] * to_signed(uprate[k])
        eiteen[i] = saturating_add(eiteen[i], saturate_word(acc >> jinv_shift))
        upcom[i] = clamp_word(lrss(eiteen[i], shftp), limitc[i])
