"""FEEL port, checked path by path against hand-computed expectations from spec/feel.md.

Most tests start the program (START), pin COMRAT with INC = 0 and a large APL, and drive one
UPDATE with a chosen INTFOR. With ``read_shift = force_shift = 0`` READ gives INTFOR = -ADRB,
so ``cycle(..., intfor=x)`` feeds ADRB = -x. One property test compares whole cycles with an
independent signed-integer formulation of the listing.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hydroservo.computer import feel as f
from hydroservo.computer.pdp9 import da_channel, to_signed, to_word

settings.register_profile("feel", deadline=None, max_examples=150)
settings.load_profile("feel")

SHIFTS = (f.DEFAULT_FORCE_SHIFT, f.DEFAULT_READ_SHIFT, f.DEFAULT_SHFTP)


def value(mem, name):
    return to_signed(int(mem[f.VARIABLE_NAMES.index(name)]))


def put(mem, name, v):
    mem[f.VARIABLE_NAMES.index(name)] = to_word(v)


def started(**overrides):
    """Memory and io just after START; COMRAT is held constant by INC = 0 unless overridden."""
    kw = {"INC": 0, "APL": 1000, "LIMITR": 1000, "LIMITF": 1000}
    kw.update(overrides)
    mem = f.initial_memory(**kw)
    io = f.initial_io()
    f.feel_start(mem, io)
    return mem, io


def cycle(mem, io, intfor=0, switches=0, shftp=f.DEFAULT_SHFTP, ones=True):
    """One cycle with INTFOR = intfor (before BIAS): shifts 0 make READ give FORCE = -ADRB."""
    return f.feel_cycle_gsm(mem, io, to_word(-intfor), switches, 0, 0, shftp, ones)


def run_comrat(mem, io, n, ones=True):
    """Run n cycles with no force; return COMRAT after each and COMRAT as UPDATE saw it.

    The second needs DEDBND = 0, FEDBND >= 1, a large LIMITR and the two's complement GSM:
    then UPRATE = INTRAT = COMRAT exactly.
    """
    after, seen = [], []
    for _ in range(n):
        cycle(mem, io, ones=ones)
        after.append(value(mem, "COMRAT"))
        seen.append(value(mem, "UPRATE"))
    return after, seen


# --- memory layout and initial values ------------------------------------------------------


def test_memory_follows_the_listing_variable_table_order():
    assert f.VARIABLE_NAMES[0] == "COMRAT" and f.COMRAT == 0
    assert f.VARIABLE_NAMES[28] == "FEDBND" and f.FEDBND == 28
    assert f.N_VARIABLES == 29
    for i, name in enumerate(f.VARIABLE_NAMES):
        assert getattr(f, name) == i


def test_initial_memory_has_the_listing_octal_values_and_deadbands_of_one():
    mem = f.initial_memory()
    expected = dict.fromkeys(f.VARIABLE_NAMES, 0)
    expected.update(
        TIMER=0o777, RATDLY=1, UPDDLY=1, LIMITR=0o1000, LIMITF=0o10000, LIMITC=0o777,
        DEDBND=1, FEDBND=1,
    )  # fmt: skip
    assert f.signed_variables(mem) == expected
    assert mem.dtype == np.int64


def test_initial_memory_overrides_are_signed_and_stored_as_words():
    mem = f.initial_memory(APL=20, INC=1, DEDBND=1, BIAS=-3)
    assert value(mem, "APL") == 20
    assert mem[f.BIAS] == 0o777775


@pytest.mark.parametrize(
    ("overrides", "named"),
    [
        ({"APLL": 1}, "APLL"),
        ({"BIAS": 2**17}, "BIAS"),
        ({"BIAS": -(2**17) - 1}, "BIAS"),
        ({"LIMITC": -1}, "LIMITC"),
        ({"FEDBND": -2}, "FEDBND"),
        ({"RATDLY": 0}, "RATDLY"),
        ({"UPDDLY": 0}, "UPDDLY"),
        ({"APL": 2.0}, "APL"),
        ({"INC": True}, "INC"),
    ],
)
def test_initial_memory_rejects_bad_overrides_naming_the_variable(overrides, named):
    with pytest.raises(ValueError, match=named):
        f.initial_memory(**overrides)


def test_initial_memory_accepts_the_signed_word_extremes():
    mem = f.initial_memory(BIAS=-(2**17), TIMER=2**17 - 1)
    assert mem[f.BIAS] == 0o400000 and mem[f.TIMER] == 0o377777


# --- START and the main loop ---------------------------------------------------------------


def test_first_cycle_on_a_fresh_io_runs_start():
    mem = f.initial_memory(APL=10, INC=2)
    mem[f.EITEEN] = 123
    mem[f.COMRAT] = 7
    io = f.initial_io()
    f.feel_cycle(mem, io, 0, 0, *SHIFTS)
    # START zeroed COMRAT and EITEEN and set RATCNT = UPDCNT = 1, so this first cycle steps
    # COMRAT to INC and updates.
    assert value(mem, "COMRAT") == 2
    assert value(mem, "RATCNT") == 1  # reloaded from RATDLY
    assert value(mem, "UPDCNT") == 1
    assert value(mem, "EITEEN") == 1  # INTRAT 2 - DEDBND 1
    assert io[f.IO_SLOPE] == f.SLOPE_POSITIVE and io[f.IO_CYCLE] == 1


def test_invalid_slope_in_io_is_refused():
    mem, io = started()
    io[f.IO_SLOPE] = 5
    with pytest.raises(ValueError):
        f.feel_cycle(mem, io, 0, 0, *SHIFTS)


def test_triangle_turns_around_at_plus_and_minus_apl():
    mem, io = started(APL=3, INC=1)
    after = []
    slopes = []
    for _ in range(12):
        cycle(mem, io)
        after.append(value(mem, "COMRAT"))
        slopes.append(int(io[f.IO_SLOPE]))
    assert after == [1, 3, 2, 1, 0, -1, -3, -2, -1, 0, 1, 3]
    assert slopes == [1, -1, -1, -1, -1, -1, 1, 1, 1, 1, 1, -1]
    assert value(mem, "VMAX") == 3 and value(mem, "VMIN") == -3


def test_turn_around_rewrites_scope_channel_0_with_apl():
    mem, io = started(APL=3, INC=1)
    cycle(mem, io)
    cycle(mem, io)  # COMRAT 2, TINC 3 >= APL: COMRAT := 3
    assert f.decode_da(io, 0) == 3
    assert io[f.IO_DA0] == 0o4010  # SCALCM(3 << 2) = (14 + 3774) AND 7774
    for _ in range(5):
        cycle(mem, io)  # down to -2, then INC - COMRAT - APL = 0: COMRAT := -3
    assert f.decode_da(io, 0) == -3


def test_tinc_is_next_value_on_stp_and_its_negative_on_stn():
    mem, io = started(APL=3, INC=1)
    cycle(mem, io)
    assert value(mem, "TINC") == 2  # COMRAT 1 + INC
    cycle(mem, io)
    cycle(mem, io)  # STN, COMRAT 2
    assert value(mem, "TINC") == -1  # INC - COMRAT


def test_integrator_never_sees_apl_when_ratdly_is_one():
    mem, io = started(APL=3, INC=1, DEDBND=0)
    _after, seen = run_comrat(mem, io, 12, ones=False)
    assert seen == [1, 2, 2, 1, 0, -1, -2, -2, -1, 0, 1, 2]


def test_triangle_with_ratdly_three_holds_each_step_three_cycles():
    mem, io = started(APL=3, INC=1, RATDLY=3, DEDBND=0)
    after, seen = run_comrat(mem, io, 22, ones=False)
    assert after == [1, 1, 1, 3, 3, 3, 2, 2, 2, 1, 1, 1, 0, 0, 0, -1, -1, -1, -3, -3, -3, -2]
    # The step to 2 turns around in the same cycle; APL is then seen for the two cycles left
    # of the RATCNT countdown.
    assert seen == [1, 1, 1, 2, 3, 3, 2, 2, 2, 1, 1, 1, 0, 0, 0, -1, -1, -1, -2, -3, -3, -2]


def test_inc_equal_to_apl_gives_a_square_wave_with_zero_between():
    mem, io = started(APL=5, INC=5, DEDBND=0)
    after, seen = run_comrat(mem, io, 6, ones=False)
    assert after == [5, -5, 5, -5, 5, -5]
    assert seen == [5, 0, 0, 0, 0, 0]  # RATDLY = 1: each step lands on 0 before UPDATE


def test_inc_equal_to_apl_with_ratdly_two_is_square_ish():
    mem, io = started(APL=5, INC=5, RATDLY=2, DEDBND=0)
    after, seen = run_comrat(mem, io, 9, ones=False)
    assert after == [5, 5, -5, -5, 5, 5, -5, -5, 5]
    assert seen == [5, 5, 0, -5, 0, 5, 0, -5, 0]


def test_count_is_a_no_op_that_keeps_cnt():
    a_mem, a_io = started(APL=4, INC=1)
    b_mem, b_io = started(APL=4, INC=1, CNT=100)
    for k in range(20):
        cycle(a_mem, a_io, intfor=k)
        cycle(b_mem, b_io, intfor=k)
    assert value(b_mem, "CNT") == 100
    b_mem[f.CNT] = 0
    np.testing.assert_array_equal(a_mem, b_mem)
    np.testing.assert_array_equal(a_io, b_io)


# --- READ and the shifts -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("adrb", "force"),
    [(0, 0), (1, -1), (64, -1), (65, -2), (to_word(-64), 1), (to_word(-640), 10)],
)
def test_read_negates_then_shifts_right_six(adrb, force):
    mem, io = started()
    f.feel_cycle(mem, io, adrb, 0, *SHIFTS)
    assert value(mem, "FORCE") == force


def test_force_shift_sets_the_force_gain():
    results = {}
    for force_shift in (6, 3):
        mem, io = started(FEDBND=0)
        f.feel_cycle(mem, io, to_word(-640 * 64), 0, force_shift, 6, 7)  # FORCE = 640
        results[force_shift] = value(mem, "RFORCE")
    assert results == {6: 10, 3: 80}


def test_intfor_adds_bias_after_the_arithmetic_shift():
    mem, io = started(BIAS=-3, FEDBND=0)
    f.feel_cycle(mem, io, to_word(-640 * 64), 0, *SHIFTS)
    assert value(mem, "INTFOR") == 10 - 3
    mem, io = started()
    f.feel_cycle(mem, io, 64, 0, *SHIFTS)  # FORCE = -1: -1 >> 6 stays -1
    assert value(mem, "INTFOR") == -1


def test_scope_channel_3_shows_intfor_before_flimit_overwrites_it():
    mem, io = started(FEDBND=8)
    cycle(mem, io, intfor=50)
    assert value(mem, "INTFOR") == 42
    assert f.decode_da(io, 3) == 50 >> 2


# --- FLIMIT -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("intfor", "after", "rforce"),
    [
        (50, 49, 49),  # positive: soft deadband subtracted
        (101, 100, 100),  # reaches the limit exactly
        (150, 149, 100),  # beyond: clamped, INTFOR keeps the reduced value
        (-50, -49, -49),  # negative: deadband added
        (-101, -100, -100),
        (-150, -149, -100),
    ],
)
def test_flimit_soft_deadband_and_force_limit(intfor, after, rforce):
    mem, io = started(FEDBND=1, LIMITF=100)
    cycle(mem, io, intfor=intfor)
    assert value(mem, "INTFOR") == after
    assert value(mem, "RFORCE") == rforce


@pytest.mark.parametrize("intfor", [0, 1, 2, 3, -1, -2, -3])
def test_flimit_inside_deadband_zeroes_rforce_and_keeps_intfor(intfor):
    # |x| - FEDBND > 0 fails for |x| <= 3 (and, with the hardware GSM, also for -4).
    mem, io = started(FEDBND=3)
    put(mem, "RFORCE", 77)
    cycle(mem, io, intfor=intfor)
    assert value(mem, "RFORCE") == 0
    assert value(mem, "INTFOR") == intfor


def test_flimit_deadband_edge_just_outside_is_one():
    mem, io = started(FEDBND=3)
    cycle(mem, io, intfor=4)
    assert value(mem, "RFORCE") == 1


def test_hardware_gsm_widens_the_negative_deadband_by_one_count():
    # GSM complements a negative AC: |-4| reads 3, and 3 - 3 is not > 0.
    mem, io = started(FEDBND=3)
    cycle(mem, io, intfor=-4, ones=True)
    assert value(mem, "RFORCE") == 0
    cycle(mem, io, intfor=-5, ones=True)
    assert value(mem, "RFORCE") == -2
    # The two's complement reading |x| is symmetric.
    mem, io = started(FEDBND=3)
    cycle(mem, io, intfor=-4, ones=False)
    assert value(mem, "RFORCE") == -1


# --- RLIMIT -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("comrat", "intrat", "uprate"),
    [(10, 9, 9), (21, 20, 20), (30, 29, 20), (-10, -9, -9), (-21, -20, -20), (-30, -29, -20)],
)
def test_rlimit_soft_deadband_and_rate_limit(comrat, intrat, uprate):
    mem, io = started(DEDBND=1, LIMITR=20)
    put(mem, "COMRAT", comrat)
    cycle(mem, io)  # INTFOR 0 is inside FEDBND: RFORCE = 0, INTRAT = COMRAT
    assert value(mem, "INTRAT") == intrat
    assert value(mem, "UPRATE") == uprate


@pytest.mark.parametrize(("comrat", "ones"), [(0, True), (1, True), (-1, True), (-2, True)])
def test_rlimit_inside_deadband_zeroes_uprate(comrat, ones):
    mem, io = started(DEDBND=1)
    put(mem, "UPRATE", 55)
    put(mem, "COMRAT", comrat)
    cycle(mem, io, ones=ones)
    assert value(mem, "UPRATE") == 0
    assert value(mem, "INTRAT") == comrat


def test_rlimit_twos_complement_gsm_passes_minus_two_through_deadband_one():
    mem, io = started(DEDBND=1)
    put(mem, "COMRAT", -2)
    cycle(mem, io, ones=False)
    assert value(mem, "UPRATE") == -1


def test_intrat_is_comrat_minus_rforce():
    mem, io = started(DEDBND=1, FEDBND=1)
    put(mem, "COMRAT", 10)
    cycle(mem, io, intfor=5)  # RFORCE 4
    assert value(mem, "RFORCE") == 4
    assert value(mem, "INTRAT") == 10 - 4 - 1  # then RLIMIT's soft deadband
    assert value(mem, "UPRATE") == 5


# --- INTGRL -------------------------------------------------------------------------------


def test_intgrl_accumulates_uprate_and_copies_to_compos():
    mem, io = started(DEDBND=1)
    put(mem, "COMRAT", 6)
    for _ in range(4):
        cycle(mem, io)
    assert value(mem, "EITEEN") == 4 * 5
    assert value(mem, "COMPOS") == 20


@pytest.mark.parametrize(
    ("eiteen", "comrat", "result"),
    [
        (131069, 6, 0o377777),  # 131069 + 5 overflows: saturate at +max
        (131066, 6, 131071),  # lands exactly on +max, no saturation needed
        (-131070, -6, -131072),  # -131070 - 5 underflows: saturate at 400000
        (131071, -6, 131066),  # mixed signs never saturate
        (-131072, 6, -131067),
    ],
)
def test_intgrl_saturates_instead_of_wrapping(eiteen, comrat, result):
    mem, io = started(DEDBND=1)
    put(mem, "EITEEN", eiteen)
    put(mem, "COMRAT", comrat)
    cycle(mem, io)
    assert value(mem, "EITEEN") == to_signed(to_word(result))
    assert mem[f.COMPOS] == mem[f.EITEEN]


def test_intgrl_saturated_words_are_377777_and_400000():
    mem, io = started(DEDBND=0, LIMITR=0o1000)
    put(mem, "EITEEN", 0o377777)
    put(mem, "COMRAT", 1)
    cycle(mem, io)
    assert mem[f.EITEEN] == 0o377777
    put(mem, "EITEEN", -(2**17))
    put(mem, "COMRAT", -2)
    cycle(mem, io)
    assert mem[f.EITEEN] == 0o400000


# --- UPDCNT / UPDDLY ------------------------------------------------------------------------


def test_upddly_above_one_holds_rforce_and_uprate_and_the_integrator_between_updates():
    mem, io = started(UPDDLY=3, DEDBND=1, FEDBND=1)
    put(mem, "COMRAT", 20)
    cycle(mem, io, intfor=5)  # update: RFORCE 4, INTRAT 16 -> UPRATE 15
    assert (value(mem, "RFORCE"), value(mem, "UPRATE"), value(mem, "EITEEN")) == (4, 15, 15)
    for k, intfor in enumerate((9, 11)):  # two cycles without an update
        cycle(mem, io, intfor=intfor)
        assert value(mem, "UPDCNT") == 2 - k
        assert value(mem, "INTFOR") == intfor  # computed every cycle, not overwritten
        assert f.decode_da(io, 3) == intfor >> 2
        assert value(mem, "RFORCE") == 4
        assert value(mem, "UPRATE") == 15
        assert value(mem, "EITEEN") == 15
    cycle(mem, io, intfor=11)  # next update uses the new force
    assert (value(mem, "RFORCE"), value(mem, "UPRATE"), value(mem, "EITEEN")) == (10, 9, 24)
    assert value(mem, "UPDCNT") == 3


# --- switch reset, SHFTP, CLIMIT, channel 2 -----------------------------------------------------


def test_switch_bit_0_resets_eiteen_and_compos_after_the_update():
    mem, io = started(DEDBND=1)
    put(mem, "EITEEN", 500)
    put(mem, "COMRAT", 6)
    word = cycle(mem, io, switches=0o400000)
    assert value(mem, "UPRATE") == 5  # the update ran
    assert value(mem, "EITEEN") == 0 and value(mem, "COMPOS") == 0
    assert value(mem, "UPCOM") == 0
    assert word == io[f.IO_DA2] == 0o23774


def test_switch_reset_holds_on_cycles_without_an_update():
    mem, io = started(UPDDLY=2)
    put(mem, "EITEEN", 500)
    put(mem, "COMPOS", 500)
    cycle(mem, io)  # update
    put(mem, "COMPOS", 300)
    cycle(mem, io, switches=0o400000)  # no update, reset still applies
    assert value(mem, "COMPOS") == 0 and value(mem, "EITEEN") == 0


@pytest.mark.parametrize(
    ("eiteen", "shftp", "intco2"),
    [(1000, 7, 7), (1000, 3, 125), (1000, 0, 1000), (-1000, 7, -8), (-1, 7, -1)],
)
def test_shftp_shifts_compos_right_arithmetically(eiteen, shftp, intco2):
    mem, io = started()
    put(mem, "EITEEN", eiteen)  # COMRAT 0, no force: UPRATE 0, EITEEN unchanged
    cycle(mem, io, shftp=shftp)
    assert value(mem, "COMPOS") == eiteen
    assert value(mem, "INTCO2") == intco2


@pytest.mark.parametrize(
    ("intco2", "upcom"),
    [(100, 100), (511, 511), (512, 511), (600, 511), (-100, -100), (-511, -511), (-600, -511)],
)
def test_climit_clamps_to_plus_minus_limitc(intco2, upcom):
    mem, io = started()
    put(mem, "EITEEN", intco2)
    cycle(mem, io, shftp=0)
    assert value(mem, "INTCO2") == intco2
    assert value(mem, "UPCOM") == upcom
    assert f.position_command_count(io) == upcom >> 2
    assert io[f.IO_DA2] == 0o20000 | (((upcom + 0o3774) % 4096) & 0o7774)


def test_climit_uses_limitc_from_memory():
    mem, io = started(LIMITC=40)
    put(mem, "EITEEN", -100)
    cycle(mem, io, shftp=0)
    assert value(mem, "UPCOM") == -40


# --- D/A words, timing pulse, RELAY --------------------------------------------------------------


def test_da_words_carry_their_channel_bits():
    mem, io = started(APL=3, INC=1)
    cycle(mem, io, intfor=37)
    assert da_channel(io[f.IO_DA0]) == 0
    assert da_channel(io[f.IO_DA2]) == 2
    assert da_channel(io[f.IO_DA3]) == 3
    assert da_channel(io[f.IO_DA4]) == 4
    assert da_channel(io[f.IO_DA4_PULSE]) == 4


def test_timing_pulse_sign_follows_the_slope_and_returns_to_zero():
    mem, io = started(APL=2, INC=1)
    cycle(mem, io)  # STP
    assert io[f.IO_DA4_PULSE] == 0o47770  # SCALCM(777 << 2) + 40000
    assert io[f.IO_DA4] == 0o43774  # SCALCM(0) + 40000
    assert f.decode_da(io, 4) == 0
    cycle(mem, io)  # COMRAT 2 turns around; the pulse of that trip was still positive
    cycle(mem, io)  # first STN trip
    assert io[f.IO_DA4_PULSE] == 0o40000  # SCALCM(-777 << 2) + 40000
    assert io[f.IO_DA4] == 0o43774


def test_decode_da_refuses_channels_feel_does_not_write():
    with pytest.raises(ValueError):
        f.decode_da(f.initial_io(), 1)


def test_relay_shows_the_variable_selected_by_the_low_nine_switches():
    mem, io = started(APL=77)
    cycle(mem, io, switches=f.APL)
    assert value(mem, "ADREL") == f.APL
    assert io[f.IO_RELAY] == 77


def test_relay_shows_a_negative_variable_in_sign_magnitude():
    mem, io = started()
    put(mem, "EITEEN", -10)  # no rate: stays -10
    cycle(mem, io, switches=f.EITEEN, ones=True)
    assert io[f.IO_RELAY] == 0o400000 + 9  # hardware GSM: one's complement magnitude
    cycle(mem, io, switches=f.EITEEN, ones=False)
    assert io[f.IO_RELAY] == 0o400000 + 10


def test_relay_with_reset_switch_shows_the_reset_integrator():
    mem, io = started()
    put(mem, "EITEEN", 123)
    cycle(mem, io, switches=0o400000 | f.EITEEN)
    assert value(mem, "ADREL") == f.EITEEN
    assert io[f.IO_RELAY] == 0


def test_relay_past_the_variable_table_shows_dark_lamps_unless_memory_is_longer():
    mem, io = started(APL=77)
    cycle(mem, io, switches=0o777)
    assert value(mem, "ADREL") == 0o777
    assert io[f.IO_RELAY] == 0
    long_mem = np.zeros(64, dtype=np.int64)
    long_mem[: f.N_VARIABLES] = mem
    long_mem[40] = 7
    cycle(long_mem, io, switches=40)
    assert io[f.IO_RELAY] == 7


def test_relay_reads_memory_before_the_amplitude_test_of_the_same_trip():
    mem, io = started(APL=3, INC=1)
    cycle(mem, io, switches=f.TINC)
    assert io[f.IO_RELAY] == 0  # TINC of the previous trip (none yet)
    cycle(mem, io, switches=f.TINC)
    assert io[f.IO_RELAY] == 2


# --- the steady force balance ---------------------------------------------------------------


def test_constant_force_balancing_comrat_stops_the_integrator():
    # Default shifts: INTFOR = floor(-ADRB / 4096). With FEDBND 1, INTFOR = COMRAT + 1 gives
    # RFORCE = COMRAT, INTRAT = 0, inside DEDBND: UPRATE = 0 and the arm holds.
    c = 10
    mem, io = started(DEDBND=1, FEDBND=1)
    put(mem, "COMRAT", c)
    for _ in range(20):  # free motion first: the integrator ramps at c - DEDBND per cycle
        f.feel_cycle(mem, io, 0, 0, *SHIFTS)
    assert value(mem, "EITEEN") == 20 * (c - 1)
    held = value(mem, "EITEEN")
    balance = to_word(-(c + 1) * 4096)
    for _ in range(50):
        word = f.feel_cycle(mem, io, balance, 0, *SHIFTS)
        assert value(mem, "RFORCE") == c
        assert value(mem, "UPRATE") == 0
        assert value(mem, "EITEEN") == held
        assert word == io[f.IO_DA2]
    assert value(mem, "UPCOM") == held >> 7


def test_deadband_makes_the_balance_hold_over_a_band_of_force_words():
    c = 10
    holds = {}
    for intfor in (c - 2, c - 1, c, c + 1, c + 2, c + 3, c + 4):
        mem, io = started(DEDBND=1, FEDBND=1)
        put(mem, "COMRAT", c)
        for _ in range(5):
            f.feel_cycle(mem, io, to_word(-intfor * 4096), 0, *SHIFTS)
        holds[intfor] = value(mem, "EITEEN")
    # RFORCE = INTFOR - 1 and INTRAT = c - RFORCE: 3, 2, 1, 0, -1, -2, -3. UPRATE = 0 while
    # |INTRAT| <= 1 and, with the hardware GSM (|-2| reads 1), also for INTRAT = -2; outside,
    # RLIMIT's soft deadband takes one count off: UPRATE 2, 1, ..., -2 per cycle.
    assert holds == {8: 10, 9: 5, 10: 0, 11: 0, 12: 0, 13: 0, 14: -10}


# --- feel_run and a signed-integer reference ---------------------------------------------------


def test_feel_run_records_the_same_cycles_as_repeated_feel_cycle():
    adrb = np.array([to_word(-k * 4096) for k in range(-30, 30)], dtype=np.int64)
    a_mem, a_io = f.initial_memory(APL=6, INC=1, RATDLY=2), f.initial_io()
    b_mem, b_io = a_mem.copy(), f.initial_io()
    trace = f.feel_run(a_mem, a_io, adrb, 5, 6, 6, 7, True)
    for k, word in enumerate(adrb):
        f.feel_cycle(b_mem, b_io, int(word), 5, *SHIFTS)
        np.testing.assert_array_equal(trace[k], b_io)
    np.testing.assert_array_equal(a_mem, b_mem)
    assert trace.shape == (len(adrb), f.IO_SIZE)


def _wrap(x):
    return ((x + 2**17) % 2**18) - 2**17


def _field(x):
    return ((x + 2044) % 4096) & 0o7774


def _reference_cycle(v, slope, adrb, switches, fs, rs, shftp, ones):
    """The listing in plain signed integers: exact min/max/clamp, wrap only where TAD would."""
    v = dict(v)
    out = {}
    if slope == 0:
        v.update(COMRAT=0, EITEEN=0, RATCNT=1, UPDCNT=1)
        slope = 1

    def mag(x):
        return (-x - 1 if ones else _wrap(-x)) if x < 0 else x

    def soft(x, band, limit):
        if x >= 0:
            x -= band
            return x, min(x, limit)
        x += band
        return x, max(x, -limit)

    v["RATCNT"] = _wrap(v["RATCNT"] - 1)
    if v["RATCNT"] == 0:
        v["COMRAT"] = _wrap(v["COMRAT"] + slope * v["INC"])
        v["RATCNT"] = v["RATDLY"]
    out["da0"] = _field(4 * v["COMRAT"])
    v["FORCE"] = _wrap(-_wrap(adrb)) >> rs
    v["INTFOR"] = _wrap((v["FORCE"] >> fs) + v["BIAS"])
    out["da3"] = 0o30000 | _field(v["INTFOR"])
    v["UPDCNT"] = _wrap(v["UPDCNT"] - 1)
    if v["UPDCNT"] == 0:
        v["UPDCNT"] = v["UPDDLY"]
        if _wrap(mag(v["INTFOR"]) - v["FEDBND"]) > 0:
            v["INTFOR"], v["RFORCE"] = soft(v["INTFOR"], v["FEDBND"], v["LIMITF"])
        else:
            v["RFORCE"] = 0
        v["INTRAT"] = _wrap(v["COMRAT"] - v["RFORCE"])
        if _wrap(mag(v["INTRAT"]) - v["DEDBND"]) > 0:
            v["INTRAT"], v["UPRATE"] = soft(v["INTRAT"], v["DEDBND"], v["LIMITR"])
        else:
            v["UPRATE"] = 0
        v["EITEEN"] = min(max(v["EITEEN"] + v["UPRATE"], -(2**17)), 2**17 - 1)
        v["COMPOS"] = v["EITEEN"]
    if switches & 0o400000:
        v["EITEEN"] = v["COMPOS"] = 0
    v["INTCO2"] = v["COMPOS"] >> shftp
    v["UPCOM"] = min(max(v["INTCO2"], -v["LIMITC"]), v["LIMITC"])
    out["da2"] = 0o20000 | _field(v["UPCOM"])
    out["pulse"] = 0o40000 | _field(4 * slope * v["TIMER"])
    v["ADREL"] = switches & 0o777
    shown = v[f.VARIABLE_NAMES[v["ADREL"]]] if v["ADREL"] < f.N_VARIABLES else 0
    out["relay"] = shown if shown >= 0 else 0o400000 + mag(shown) % 2**17
    if slope == 1:
        v["TINC"] = _wrap(v["COMRAT"] + v["INC"])
        if v["TINC"] - v["APL"] >= 0:
            v["COMRAT"] = v["VMAX"] = v["APL"]
            out["da0"] = _field(4 * v["COMRAT"])
            slope = -1
    else:
        v["TINC"] = _wrap(v["INC"] - v["COMRAT"])
        if v["TINC"] - v["APL"] >= 0:
            v["COMRAT"] = v["VMIN"] = -v["APL"]
            out["da0"] = _field(4 * v["COMRAT"])
            slope = 1
    return v, slope, out


small = st.integers(-3000, 3000)
magnitude = st.integers(0, 3000)
signed_word = st.integers(-(2**17), 2**17 - 1)


@given(
    state=st.fixed_dictionaries(
        {
            "COMRAT": small,
            "INTRAT": small,
            "UPRATE": small,
            "RFORCE": small,
            "EITEEN": signed_word,
            "COMPOS": signed_word,
            "BIAS": small,
            "TIMER": small,
            "APL": magnitude,
            "INC": st.integers(0, 50),
            "RATCNT": st.integers(1, 4),
            "RATDLY": st.integers(1, 4),
            "UPDCNT": st.integers(1, 4),
            "UPDDLY": st.integers(1, 4),
            "LIMITR": magnitude,
            "LIMITF": magnitude,
            "LIMITC": magnitude,
            "DEDBND": st.integers(0, 20),
            "FEDBND": st.integers(0, 20),
        }
    ),
    slope=st.sampled_from([0, 1, -1]),
    adrb=st.integers(0, 2**18 - 1),
    switches=st.integers(0, 2**18 - 1),
    fs=st.integers(0, 8),
    rs=st.integers(0, 8),
    shftp=st.integers(0, 9),
    ones=st.booleans(),
)
def test_feel_cycle_matches_a_signed_integer_reference(
    state, slope, adrb, switches, fs, rs, shftp, ones
):
    mem = f.initial_memory()
    for name, v in state.items():
        put(mem, name, v)
    io = f.initial_io()
    io[f.IO_SLOPE] = slope
    word = f.feel_cycle_gsm(mem, io, adrb, switches, fs, rs, shftp, ones)

    # Names not drawn keep their listing values in both.
    v, new_slope, out = _reference_cycle(
        {**f.signed_variables(f.initial_memory()), **state},
        slope, adrb, switches, fs, rs, shftp, ones,
    )  # fmt: skip
    assert f.signed_variables(mem) == v
    assert io[f.IO_SLOPE] == new_slope
    assert io[f.IO_DA0] == out["da0"]
    assert io[f.IO_DA2] == word == out["da2"]
    assert io[f.IO_DA3] == out["da3"]
    assert io[f.IO_DA4_PULSE] == out["pulse"]
    assert io[f.IO_DA4] == 0o43774
    assert io[f.IO_RELAY] == out["relay"]
