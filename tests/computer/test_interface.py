"""The computer's converters and one FEEL update (hydroservo.computer.interface)."""

import math

import numpy as np
import pytest

from hydroservo.computer import feel
from hydroservo.computer.interface import (
    DEFAULT_INTERFACE,
    FeelController,
    adc_count,
    adc_reading,
    adrb_word,
    feel_update,
)
from hydroservo.computer.pdp9 import lrss, negate, to_signed


def test_the_ad_rounds_to_the_nearest_count_and_clips_to_its_bits():
    lb = 0.25
    for k in range(-8, 8):
        assert adc_count(k * lb, lb, 0.0, 4) == k
        assert adc_count((k + 0.4) * lb, lb, 0.0, 4) == k       # nearest
        assert adc_count((k - 0.4) * lb, lb, 0.0, 4) == k
    assert adc_count(1e6, lb, 0.0, 4) == 7 and adc_count(-1e6, lb, 0.0, 4) == -8
    assert adc_count(0.0, lb, 3.0, 12) == 3                     # the offset adds counts


@pytest.mark.parametrize("force, count", [
    (math.inf, 2047), (-math.inf, -2048), (1e300, 2047), (-1e300, -2048),
    (1e19, 2047), (-1e19, -2048),  # beyond int64: the conversion once wrapped to -2048
    (143.9, 2047), (-144.0, -2048), (-144.1, -2048),
])
def test_the_ad_saturates_at_full_scale_like_the_hardware(force, count):
    """+inf, +1e300 and a NaN all read -2048, a valid-looking word; the hardware reads an
    overload as its full scale of that sign."""
    lb = 0.0703125
    assert adc_count(force, lb, 0.0, 12) == count
    assert adc_reading(force, lb, 0.0, 12) == (count, True)


def test_a_nan_force_is_no_reading_a_clear_fault():
    assert adc_reading(math.nan, 0.0703125, 0.0, 12) == (0, False)
    with pytest.raises(ValueError, match="NaN"):
        adc_count(math.nan, 0.0703125, 0.0, 12)


def test_the_safety_layer_reads_a_nan_force_as_not_finite():
    """FEEL2's update reads the force through adc_reading: its flag is what the safety
    layer's plausibility checks act on (a NaN once passed as the count -2048, 'saturated')."""
    from hydroservo.computer import safety

    cfg = safety.SafetyConfig().cfg()
    state = safety.initial_safety_state()
    count, valid = adc_reading(math.nan, 0.0703125, 0.0, 12)
    safety.safety_update(state, cfg, True, adrb_word(count, 6), valid, 0)
    assert state[safety.S_FAULT] == safety.FAULT_NAMES.index("not finite")


def test_read_undoes_the_ad_buffer_word_for_every_count():
    """READ negates the buffer and shifts it right by read_shift: it gets the count back."""
    i = DEFAULT_INTERFACE
    top = 2 ** (i.adc_bits - 1)
    for count in range(-top + 1, top):  # -top is the one count whose negation overflows
        word = adrb_word(count, i.read_shift)
        assert 0 <= word <= 0o777777
        assert to_signed(lrss(negate(word), i.read_shift)) == count


def test_a_controller_takes_its_period_and_constants_from_the_interface():
    i = DEFAULT_INTERFACE.replace(update_hz=500.0, hum_lb=0.5, delay=True)
    c = FeelController(i, feel.initial_memory(), switches=1)
    assert c.period_s == 1.0 / 500.0
    thc, force_shift, read_shift, shftp, switches, bits, delay = c.int_row(3)
    assert (thc, force_shift, read_shift, shftp, switches, bits, delay) == \
        (3, i.force_shift, i.read_shift, i.shftp, 1, i.adc_bits, 1)
    assert c.real_row().tolist() == [i.lb_per_count, i.rad_per_count, i.hum_lb, i.hum_hz,
                                     i.adc_offset_counts]


def test_the_noise_follows_the_seed_and_is_zero_without_a_sigma():
    quiet = FeelController(DEFAULT_INTERFACE, feel.initial_memory())
    assert not quiet.noise(5).any()
    noisy = DEFAULT_INTERFACE.replace(noise_lb=2.0)
    a = FeelController(noisy, feel.initial_memory(), seed=7).noise(1000)
    assert np.array_equal(a, FeelController(noisy, feel.initial_memory(), seed=7).noise(1000))
    assert not np.array_equal(a, FeelController(noisy, feel.initial_memory(), seed=8).noise(1000))
    assert a.std() == pytest.approx(2.0, rel=0.1)


def test_started_leaves_the_controllers_memory_as_given():
    mem = feel.initial_memory(APL=20)
    c = FeelController(DEFAULT_INTERFACE, mem)
    started, io = c.started()
    assert np.array_equal(c.memory, mem) and started is not c.memory
    assert io[feel.IO_SLOPE] != feel.SLOPE_START  # START ran


@pytest.mark.parametrize("memory, says", [
    (np.zeros(3, dtype=np.int64), "FEEL's memory"),
    (np.zeros(feel.N_VARIABLES), "integer"),
    (np.full(feel.N_VARIABLES, 0o1000000), "18-bit"),
])
def test_a_controller_refuses_what_is_not_feels_memory(memory, says):
    with pytest.raises(ValueError, match=says):
        FeelController(DEFAULT_INTERFACE, memory)
    with pytest.raises(TypeError, match="RigInterface"):
        FeelController(object(), feel.initial_memory())


def _update(force_lb, t, interface, noise_lb=0.0):
    c = FeelController(interface, feel.initial_memory(APL=6, INC=1))
    mem, io = c.started()
    return feel_update(mem, io, force_lb, t, noise_lb, c.int_row(0), c.real_row()), mem, io


def test_an_update_is_the_ad_then_a_feel_cycle_then_the_da():
    i = DEFAULT_INTERFACE
    force = 37.3 * i.lb_per_count
    command, mem, io = _update(force, 0.0, i)
    c = FeelController(i, feel.initial_memory(APL=6, INC=1))
    by_hand, io2 = c.started()
    word = adrb_word(adc_count(force, i.lb_per_count, i.adc_offset_counts, i.adc_bits),
                     i.read_shift)
    feel.feel_cycle(by_hand, io2, word, 0, i.force_shift, i.read_shift, i.shftp)
    assert np.array_equal(mem, by_hand) and np.array_equal(io, io2)
    assert command == feel.position_command_count(io2) * i.rad_per_count


def test_hum_and_noise_add_to_the_force_the_ad_sees():
    i = DEFAULT_INTERFACE.replace(hum_lb=3.0 * DEFAULT_INTERFACE.lb_per_count, hum_hz=50.0)
    force = 20.3 * i.lb_per_count
    quarter = 1.0 / (4 * i.hum_hz)  # sin = 1
    assert math.isclose(math.sin(2 * math.pi * i.hum_hz * quarter), 1.0)
    plain = DEFAULT_INTERFACE.replace(hum_hz=50.0)
    for got, want in [(_update(force, quarter, i), _update(force + i.hum_lb, quarter, plain)),
                      (_update(force, 0.0, i), _update(force, 0.0, plain)),
                      (_update(force, 0.0, plain, noise_lb=i.hum_lb),
                       _update(force + i.hum_lb, 0.0, plain))]:
        assert got[0] == want[0] and np.array_equal(got[1], want[1])
    # and the hum is seen: FEEL's FORCE differs from the run without it
    assert not np.array_equal(_update(force, quarter, i)[1], _update(force, quarter, plain)[1])
