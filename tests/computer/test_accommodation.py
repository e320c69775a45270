"""The hand-coordinate accommodation reduces to FEEL on one axis, word for word."""

import numpy as np
import pytest

from hydroservo.computer import feel as f
from hydroservo.computer.accommodation import (
    fixed_point_matrix,
    hand_accommodation_update,
    saturate_word,
)
from hydroservo.computer.interface import adrb_word
from hydroservo.computer.pdp9 import to_signed

SHIFTS = (f.DEFAULT_FORCE_SHIFT, f.DEFAULT_READ_SHIFT, f.DEFAULT_SHFTP)


@pytest.mark.parametrize("axis", [0, 4])
def test_one_axis_is_feel_cycle_by_cycle(axis):
    rng = np.random.default_rng(axis)
    # APL far above the ramp: COMRAT climbs by INC each cycle and never turns round, so the
    # COMRAT FEEL's UPDATE used is the one it holds after the cycle.
    mem = f.initial_memory(APL=0o2000, INC=1, BIAS=3)
    io = f.initial_io()
    gain_shift, jinv_shift = 10, 8
    G = np.zeros((6, 6), dtype=np.int64)
    G[axis, axis] = 2 ** (gain_shift - f.DEFAULT_FORCE_SHIFT)
    Jinv = np.zeros((1, 6), dtype=np.int64)
    Jinv[0, axis] = 2 ** jinv_shift
    ones = np.ones(6, dtype=np.int64)
    bias = np.zeros(6, dtype=np.int64)
    bias[axis] = 3
    limitf, limitr = ones * 0o10000, ones * 0o1000
    eiteen = np.zeros(1, dtype=np.int64)
    upcom = np.zeros(1, dtype=np.int64)
    uprate = np.zeros(6, dtype=np.int64)
    counts = np.zeros(6, dtype=np.int64)
    comrat = np.zeros(6, dtype=np.int64)
    for n in range(300):
        c = int(rng.integers(-2048, 2048)) if n % 3 else int(rng.integers(-200, 200))
        f.feel_cycle(mem, io, adrb_word(c, f.DEFAULT_READ_SHIFT), 0, *SHIFTS)
        counts[:] = rng.integers(-2048, 2048, 6)  # the other axes carry forces: no effect
        counts[axis] = c
        comrat[:] = 0
        comrat[axis] = mem[f.COMRAT]
        hand_accommodation_update(counts, comrat, G, gain_shift, Jinv, jinv_shift, bias,
                                  ones, limitf, ones, limitr, eiteen, f.DEFAULT_READ_SHIFT,
                                  f.DEFAULT_SHFTP, np.array([0o777]), upcom, uprate, True)
        assert uprate[axis] == mem[f.UPRATE], n
        assert eiteen[0] == mem[f.EITEEN], n
        assert upcom[0] == mem[f.UPCOM], n


def test_words_saturate_and_matrices_refuse_overflow():
    assert to_signed(int(saturate_word(10 ** 9))) == 2 ** 17 - 1
    assert to_signed(int(saturate_word(-10 ** 9))) == -(2 ** 17)
    np.testing.assert_array_equal(fixed_point_matrix([[0.5, -0.25]], 4), [[8, -4]])
    with pytest.raises(ValueError, match="18-bit"):
        fixed_point_matrix([[3.0]], 17)
