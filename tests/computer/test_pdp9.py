"""PDP-9 word arithmetic checked against Python integer arithmetic.

Property tests cover the full 18-bit range; where the space is small (or one pass over all
2**18 words is cheap) the tests are exhaustive.
"""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hydroservo.computer import pdp9 as m

MOD = 2**18
HALF = 2**17
words = st.integers(0, MOD - 1)
int64s = st.integers(-(2**63), 2**63 - 1)
ALL_WORDS = range(MOD)

settings.register_profile("machine18", deadline=None, max_examples=200)
settings.load_profile("machine18")


def signed(w):
    """Reference: the signed value of an 18-bit word, by Python arithmetic."""
    return ((w + HALF) % MOD) - HALF


def test_word_constants_match_an_18_bit_twos_complement_machine():
    assert m.WORD_BITS == 18
    assert m.WORD_MASK == MOD - 1 == 0o777777
    assert m.SIGN_BIT == HALF == 0o400000


@given(int64s)
def test_to_word_is_the_integer_modulo_2_18(x):
    assert m.to_word(x) == x % MOD


def test_to_signed_inverts_to_word_over_every_word():
    for w in ALL_WORDS:
        s = m.to_signed(w)
        assert s == signed(w)
        assert m.to_word(s) == w


def test_to_signed_range_ends():
    assert m.to_signed(0o377777) == HALF - 1
    assert m.to_signed(0o400000) == -HALF
    assert m.to_signed(0o777777) == -1


@given(words, words)
def test_tad_is_signed_addition_wrapped_to_18_bits(a, b):
    assert signed(m.tad(a, b)) == signed(signed(a) + signed(b))
    assert m.tad(a, b) == (a + b) % MOD


def test_negate_is_minus_w_modulo_2_18_over_every_word():
    for w in ALL_WORDS:
        assert m.negate(w) == (-w) % MOD


def test_negate_fixes_zero_and_the_most_negative_word():
    assert m.negate(0) == 0
    assert m.negate(0o400000) == 0o400000


@given(words)
def test_cma_is_ones_complement_and_negate_is_cma_then_add_one(w):
    assert m.cma(w) == MOD - 1 - w
    assert m.cma(m.cma(w)) == w
    assert m.negate(w) == m.tad(m.cma(w), 1)


@given(words, words)
def test_and_word_is_bitwise_and(a, b):
    assert m.and_word(a, b) == a & b


def test_is_negative_is_the_sign_test_of_sma_and_spa_over_every_word():
    for w in ALL_WORDS:
        assert m.is_negative(w) == (signed(w) < 0)


@given(words)
def test_gsm_hardware_gives_link_sign_and_ones_complement_magnitude(w):
    mag, link = m.gsm(w, True)
    assert link == (1 if signed(w) < 0 else 0)
    expected = -signed(w) - 1 if signed(w) < 0 else w
    assert mag == expected
    assert 0 <= mag <= HALF - 1


@given(words)
def test_gsm_twos_complement_reading_gives_abs_modulo_2_18(w):
    mag, link = m.gsm(w, False)
    assert link == (1 if signed(w) < 0 else 0)
    assert mag == abs(signed(w)) % MOD


def test_gsm_of_most_negative_word_in_each_reading():
    # Hardware: complement, 400000 -> 377777. Two's complement: no representable |x|, the
    # machine's CMA,TAD 1 gives 400000 back (2**17 when read unsigned).
    assert m.gsm(0o400000, True) == (0o377777, 1)
    assert m.gsm(0o400000, False) == (0o400000, 1)


def test_gsm_default_is_the_hardware_one():
    assert m.gsm(0o777773) == (4, 1)
    assert m.gsm(0o777773, False) == (5, 1)


@given(words, st.integers(0, 40))
def test_lrss_is_floor_division_by_a_power_of_two(w, n):
    assert signed(m.lrss(w, n)) == signed(w) >> n


def test_lrss_rounds_towards_minus_infinity():
    assert m.lrss(0o777777, 6) == 0o777777  # -1 >> 6 stays -1
    assert signed(m.lrss(m.to_word(-65), 6)) == -2


def test_shifts_refuse_negative_counts():
    with pytest.raises(ValueError):
        m.lrss(5, -1)
    with pytest.raises(ValueError):
        m.llss(5, -1, 0)


def _llss_reference(w, n, mq):
    # AC:MQ as one 36-bit register shifted left; vacated MQ bits take the old AC sign (LLSS
    # copies AC bit 0 to the link first, EAE shifts fill from the link).
    fill = (1 << n) - 1 if w & HALF else 0
    return ((((w << 18) | mq) << n | fill) >> 18) & (MOD - 1)


@given(words, st.integers(0, 40), words)
def test_llss_shifts_ac_mq_left_as_one_36_bit_register(w, n, mq):
    assert m.llss(w, n, mq) == _llss_reference(w, n, mq)


@given(words)
def test_llss_default_mq_is_zero(w):
    assert m.llss(w, 2) == (w << 2) % MOD


@given(words, words)
def test_scalcm_after_llss_2_ignores_the_mq_bits(w, mq):
    assert m.scalcm(m.llss(w, 2, mq)) == m.scalcm(m.llss(w, 2, 0))


def test_scalcm_over_a_13_bit_window_is_offset_add_then_mask():
    for x in range(-4096, 4096):
        field = m.scalcm(m.to_word(x))
        assert field == ((x + 0o3774) % 4096) & 0o7774
        assert field & 0o3 == 0
        assert 0 <= field <= 0o7774


def test_scalcm_then_decode_is_a_right_shift_by_two_inside_the_da_range():
    for x in range(-2044, 2052):
        assert m.da_field_to_count(m.scalcm(m.to_word(x))) == x >> 2


def test_scalcm_wraps_outside_the_da_range_as_tad_does():
    # One past the top of the range wraps to the bottom of the converter, not a clip.
    assert m.scalcm(2052) == 0
    assert m.scalcm(m.to_word(-2045)) == 0o7774


def test_scalcm_of_zero_and_of_the_timing_pulse():
    assert m.scalcm(0) == 0o3774
    assert m.scalcm(m.llss(0o777, 2, 0)) == 0o7770
    assert m.scalcm(m.llss(m.negate(0o777), 2, 0)) == 0


def test_da_word_puts_the_channel_in_bits_12_to_14_for_every_scalcm_field():
    for channel in range(8):
        for field in range(0, 0o7775, 4):
            w = m.da_word(channel, field)
            assert w == (channel << 12) | field
            assert m.da_channel(w) == channel
            assert w & 0o7777 == field


def test_da_word_matches_the_listing_scalcm_plus_channel_constants():
    assert m.da_word(2, m.scalcm(0)) == m.tad(m.scalcm(0), 0o20000) == 0o23774
    assert m.da_word(3, m.scalcm(0)) == 0o33774
    assert m.da_word(4, m.scalcm(0)) == 0o43774
    assert m.da_word(0, m.scalcm(0)) == 0o3774


def test_da_word_field_wider_than_12_bits_carries_into_the_channel_as_tad():
    assert m.da_word(2, 0o10000) == 0o30000


def test_da_field_to_count_over_every_field():
    for field in range(4096):
        count = m.da_field_to_count(field)
        assert count == (field >> 2) - 511
        assert -511 <= count <= 512
    assert m.da_field_to_count(0o3774) == 0
    assert m.da_field_to_count(0) == -511
    assert m.da_field_to_count(0o7774) == 512
    # The two low bits are below the converter's resolution, channel bits are not data.
    assert m.da_field_to_count(0o3777) == 0
    assert m.da_field_to_count(0o23774) == 0


def _sign_magnitude_reference(w, ones_complement):
    s = signed(w)
    if s >= 0:
        return w
    magnitude = -s - 1 if ones_complement else -s
    return (magnitude + HALF) % MOD


def test_sign_magnitude_over_every_word_in_both_gsm_readings():
    for w in ALL_WORDS:
        assert m.sign_magnitude(w, True) == _sign_magnitude_reference(w, True)
        assert m.sign_magnitude(w, False) == _sign_magnitude_reference(w, False)


def test_sign_magnitude_edge_words():
    assert m.sign_magnitude(5, True) == 5
    assert m.sign_magnitude(m.to_word(-5), False) == 0o400005
    assert m.sign_magnitude(m.to_word(-5), True) == 0o400004
    assert m.sign_magnitude(0o777777, True) == 0o400000  # one's complement "-0"
    assert m.sign_magnitude(0o400000, True) == 0o777777
    assert m.sign_magnitude(0o400000, False) == 0  # 400000 + 400000 overflows the word
