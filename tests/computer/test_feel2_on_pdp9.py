"""FEEL2's gain primitive on SIMH's PDP-9: the EAE's multiply-and-shift equals mul_shift."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hydroservo.computer import feel2, feel2_code, simh9
from hydroservo.computer.pdp9 import to_word

needs_pdp9 = pytest.mark.skipif(
    simh9.find_pdp9() is None,
    reason="SIMH's PDP-9 simulator is absent (apt-get install simh gives /usr/bin/pdp9)")

EDGES = [0, 1, 0o777777, 0o377777, 0o400000, 0o400001]


@needs_pdp9
@settings(max_examples=25, deadline=None)
@given(m=st.integers(-(2**17) + 1, 2**17 - 1).filter(lambda v: v != 0),
       s=st.integers(0, 17), seed=st.integers(0, 2**32 - 1))
def test_mulsh_on_the_eae_equals_mul_shift(m, s, seed):
    """Every gain FEEL2 applies (FG1, PG, the filter coefficients) is this product. The
    interface never asks for a zero multiplier (gain_word refuses it)."""
    xs = np.concatenate([np.random.default_rng(seed).integers(0, 2**18, 200), EDGES])
    got = feel2_code.run_mulsh_on_pdp9(xs, m, s)
    want = [feel2.mul_shift(int(x), to_word(m), s) for x in xs]
    np.testing.assert_array_equal(got, want)


@needs_pdp9
def test_mulsh_at_the_fg1_and_lead_lag_words_of_the_default_interface():
    from hydroservo.computer.feel2_interface import SuccessorInterface

    iface = SuccessorInterface()
    bits, k = iface.coefficient_words()
    g = iface.fg1_word()
    xs = np.arange(-2048, 2048, 7) & 0o777777
    for m, s in [(g.multiplier, g.shift), (k["d0"], bits), (k["d1"], bits), (k["a"], bits)]:
        got = feel2_code.run_mulsh_on_pdp9(xs, m, s)
        np.testing.assert_array_equal(got, [feel2.mul_shift(int(x), to_word(m), s)
                                            for x in xs])
