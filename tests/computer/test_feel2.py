"""FEEL2: FEEL with its additions off, and each addition against its definition.

``test_feel2_is_feel.py`` runs FEEL's whole suite on FEEL2; here FEEL2 (off, and with
additions that must leave FEEL's words alone) is compared with FEEL over random states and a
recorded collision, and each addition is checked against the arithmetic it states.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hydroservo.computer import feel, feel2
from hydroservo.computer.feel2_interface import (
    CYCLE_COSTS,
    SuccessorInterface,
    gain_word,
)
from hydroservo.computer.interface import DEFAULT_INTERFACE, adrb_word
from hydroservo.computer.pdp9 import to_signed, to_word
from hydroservo.errors import ParameterError
from hydroservo.model.control_laws import ForceLaw

COLLISION = json.loads((Path(__file__).with_name("data") / "collision_run_d.json").read_text())
SLOW_RIG = DEFAULT_INTERFACE.replace(update_hz=500.0)


def run_both(mem0, ext, adrb, switches, fs, rs, shftp, ones=True, pos=None, tach=None):
    """FEEL and FEEL2 side by side: (FEEL io, FEEL mem, FEEL2 io, FEEL2 mem) per cycle."""
    n = len(adrb)
    pos = np.zeros(n, dtype=np.int64) if pos is None else pos
    tach = np.zeros(n, dtype=np.int64) if tach is None else tach
    a_mem, a_io = mem0.copy(), feel.initial_io()
    b_mem, b_io, b_ext = mem0.copy(), feel2.initial_io(), ext.copy()
    out = [], [], [], []
    for k in range(n):
        s = int(switches[k]) if np.ndim(switches) else int(switches)
        feel.feel_cycle_gsm(a_mem, a_io, int(adrb[k]), s, fs, rs, shftp, ones)
        feel2.feel2_cycle(b_mem, b_ext, b_io, int(adrb[k]), int(pos[k]), int(tach[k]), s, fs,
                          rs, shftp, ones)
        for lst, v in zip(out, (a_io, a_mem, b_io, b_mem), strict=True):
            lst.append(v.copy())
    return tuple(np.array(v) for v in out)


# --- with the additions off FEEL2 is FEEL -----------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(memory=st.fixed_dictionaries({
    "APL": st.integers(0, 3000), "INC": st.integers(0, 60), "BIAS": st.integers(-500, 500),
    "RATDLY": st.integers(1, 4), "UPDDLY": st.integers(1, 4), "LIMITR": st.integers(0, 3000),
    "LIMITF": st.integers(0, 3000), "LIMITC": st.integers(0, 3000),
    "DEDBND": st.integers(0, 20), "FEDBND": st.integers(0, 20)}),
    shifts=st.tuples(st.integers(0, 12), st.integers(0, 12), st.integers(0, 17)),
    ones=st.booleans(), seed=st.integers(0, 2**32 - 1))
def test_feel2_with_additions_off_is_feel_word_for_word(memory, shifts, ones, seed):
    rng = np.random.default_rng(seed)
    adrb = rng.integers(0, 2**18, 200)
    switches = rng.integers(0, 2**18, 200)
    a_io, a_mem, b_io, b_mem = run_both(feel.initial_memory(**memory), feel2.initial_ext(),
                                        adrb, switches, *shifts, ones)
    np.testing.assert_array_equal(b_io[:, : feel.IO_SIZE], a_io)
    np.testing.assert_array_equal(b_mem, a_mem)
    assert not b_io[:, feel.IO_SIZE:].any()  # the added D/A channels stay unwritten


def _collision_memory():
    return feel.initial_memory(APL=0o377777, INC=COLLISION["comrat"], RATDLY=0o377777,
                               DEDBND=0, FEDBND=0)


def _collision_shifts():
    return COLLISION["force_shift"], COLLISION["read_shift"], COLLISION["shftp"]


@pytest.mark.parametrize("ext", [
    feel2.initial_ext(),
    # The linear law with a zero setpoint is FEEL's force path.
    feel2.initial_ext(MODE=feel2.SW_LAW, LAWK=feel2.LAW_LINEAR, FSET=0),
], ids=["off", "linear-law-zero-setpoint"])
def test_feel2_is_feel_over_a_recorded_collision(ext):
    a_io, a_mem, b_io, b_mem = run_both(_collision_memory(), ext, COLLISION["adrb_words"], 0,
                                        *_collision_shifts())
    np.testing.assert_array_equal(b_io[:, : feel.IO_SIZE], a_io)
    np.testing.assert_array_equal(b_mem, a_mem)
    assert [feel.position_command_count(r) for r in b_io] == COLLISION["position_counts"]


def test_software_fg1_with_analog_loops_leaves_feel_alone_and_writes_channel_1():
    iface = SuccessorInterface(rig=SLOW_RIG, fg1_software=True)
    ext = iface.ext()
    a_io, a_mem, b_io, b_mem = run_both(_collision_memory(), ext, COLLISION["adrb_words"], 0,
                                        *_collision_shifts())
    np.testing.assert_array_equal(b_io[:, : feel.IO_SIZE], a_io)
    np.testing.assert_array_equal(b_mem, a_mem)
    g = iface.fg1_word()
    for row, mem in zip(b_io, b_mem, strict=True):
        force = to_signed(int(mem[feel.FORCE]))
        term = int(math.copysign((abs(force) * g.multiplier) >> g.shift, force))
        assert feel2.fg1_count(row) == (-term) >> 2
    assert min(feel2.fg1_count(r) for r in b_io) < 0  # in contact FG1 backs the valve off


# --- the arithmetic of the additions ------------------------------------------------------------


@given(x=st.integers(-(2**17) + 1, 2**17 - 1), m=st.integers(-(2**17) + 1, 2**17 - 1),
       s=st.integers(0, 17))
def test_mul_shift_is_sign_magnitude_and_rounds_towards_zero(x, m, s):
    exact = x * m / 2**s
    got = to_signed(feel2.mul_shift(to_word(x), to_word(m), s))
    want = max(min(int(exact), 2**17 - 1), -(2**17) + 1)  # int() truncates towards zero
    assert got == want


@given(n=st.integers(0, 2**36 - 1))
def test_isqrt_is_the_floor_of_the_square_root(n):
    assert feel2.isqrt(n) == math.isqrt(n)


@pytest.mark.parametrize("kind", ["linear", "square", "sqrt"])
@given(x=st.integers(-40000, 40000), ref=st.integers(1, 500))
def test_force_laws_are_forcelaws_in_integers(kind, x, ref):
    """phi in words equals ForceLaw's phi at the same (integer) force, truncated towards
    zero: the same law, normalised at the same reference (phi(ref) = ref)."""
    got = to_signed(feel2.force_law(to_word(x), feel2.LAW_CODES[kind], ref))
    if kind == "sqrt":
        want = int(math.copysign(math.isqrt(abs(x) * ref), x))
    else:
        phi = float(ForceLaw(kind, ref_lb=float(ref))(float(x)))
        want = int(math.copysign(abs(x) * abs(x) // ref, x)) if kind == "square" else int(phi)
        assert abs(want - phi) < 1
    want = max(min(want, 2**17 - 1), -(2**17) + 1)
    assert got == want
    r = to_signed(feel2.force_law(to_word(ref), feel2.LAW_CODES[kind], ref))
    assert r == ref


def test_force_setpoint_moves_the_held_force_by_the_setpoint():
    """In contact the integrator holds where RFORCE = COMRAT: with the linear law on
    F - setpoint the held force word moves up by the setpoint."""
    c, setpoint = 10, 25
    held = {}
    for ext in (feel2.initial_ext(),
                feel2.initial_ext(MODE=feel2.SW_LAW, LAWK=feel2.LAW_LINEAR, FSET=setpoint)):
        stops = []
        for intfor in range(0, 60):
            mem = feel.initial_memory(APL=1000, INC=0, DEDBND=0, FEDBND=0)
            io = feel2.initial_io()
            feel.feel_start(mem, io)
            mem[feel.COMRAT] = c
            feel2.feel2_cycle(mem, ext.copy(), io, to_word(-intfor), 0, 0, 0, 0, 0, 7, False)
            if to_signed(int(mem[feel.UPRATE])) == 0:
                stops.append(intfor)
        held[int(ext[feel2.FSET])] = stops
    assert held[setpoint] == [v + setpoint for v in held[0]]


def test_software_position_loop_is_pg_times_the_error_without_rate():
    iface = SuccessorInterface(rig=SLOW_RIG, software_loops=True)
    ext = iface.ext()
    g = iface.pg_word()
    mem = feel.initial_memory(APL=1000, INC=0)
    io = feel2.initial_io()
    feel.feel_start(mem, io)
    mem[feel.EITEEN] = 300 << 7  # UPCOM 300
    position = 120
    feel2.feel2_cycle(mem, ext, io, 0, adrb_word(position, 6), 0, 0, 0, 6, 7, True)
    assert to_signed(int(mem[feel.UPCOM])) == 300
    assert to_signed(int(ext[feel2.POS])) == position
    assert to_signed(int(ext[feel2.PGW])) == ((300 - position) * g.multiplier) >> g.shift
    assert feel2.valve_count(io) == to_signed(int(ext[feel2.VALVE])) >> 2


def test_rate_feedback_settles_at_tg_on_a_steady_tach_reading():
    """A steady rate gives the lead/lag's DC gain: iv = TG x rate (the lag and the lead/lag
    both have unit-normalised DC gains, g wD/wG = TG in word units)."""
    iface = SuccessorInterface(rig=SLOW_RIG, software_loops=True)
    ext = iface.ext()
    mem = feel.initial_memory(APL=1000, INC=0)
    io = feel2.initial_io()
    tach = 400  # counts
    for _ in range(400):
        feel2.feel2_cycle(mem, ext, io, 0, 0, adrb_word(tach, 6), 0, 0, 6, 7, True)
    iv = to_signed(int(ext[feel2.IVG])) / 2 ** int(ext[feel2.GUARD])
    want = iface.TG * tach * iface.tach_rad_s_per_count / iface.valve_mA_per_unit
    assert abs(iv - want) <= 0.01 * want
    assert to_signed(int(ext[feel2.VALVE])) == -round(iv) or \
        abs(to_signed(int(ext[feel2.VALVE])) + iv) <= 1


def test_software_filters_follow_their_tustin_difference_equations():
    """The words track the real-coefficient Tustin recursion to within their rounding."""
    iface = SuccessorInterface(rig=SLOW_RIG, software_loops=True)
    ext = iface.ext()
    k = iface.filter_coefficients()
    mem = feel.initial_memory(APL=1000, INC=0)
    io = feel2.initial_io()
    rng = np.random.default_rng(3)
    tach = np.clip(np.cumsum(rng.integers(-30, 31, 600)), -1500, 1500)
    il = ilp = iv = xp = 0.0
    worst = 0.0
    for x in tach:
        feel2.feel2_cycle(mem, ext, io, 0, 0, adrb_word(int(x), 6), 0, 0, 6, 7, True)
        il = k["a"] * ilp + k["b"] * (x + xp)
        iv = k["c"] * iv + k["d0"] * il + k["d1"] * ilp
        ilp, xp = il, x
        got = to_signed(int(ext[feel2.IVG])) / 2 ** int(ext[feel2.GUARD])
        worst = max(worst, abs(got - iv))
    # Bound: the gain of the lead/lag at high frequency times the coefficient rounding.
    assert worst < 0.02 * max(abs(k["d0"]) * 1500, 1)


# --- what the computer cannot run ------------------------------------------------------------


def test_a_shift_outside_the_word_is_refused():
    with pytest.raises(ParameterError, match=r"'fg1_shift' = 18: must be from 0 to 17"):
        SuccessorInterface(rig=SLOW_RIG, fg1_software=True, fg1_shift=18).ext()
    with pytest.raises(ParameterError, match=r"'coefficient_bits' = -1: must be from 0 to 17"):
        SuccessorInterface(coefficient_bits=-1)
    with pytest.raises(ParameterError, match=r"'FG1 shift' = 18: must be from 0 to 17 \(a "
                       r"shift of the 18-bit word\)"):
        gain_word("FG1", 0.5, 100, shift=18)


def test_a_gain_that_overflows_18_bits_at_full_scale_force_is_refused():
    iface = SuccessorInterface(rig=SLOW_RIG, fg1_software=True)
    # The FG1 whose term at the A/D's full scale is one more than the largest word.
    fs = iface.full_scale_force_counts
    too_big = (2**17) / fs * iface.valve_mA_per_unit / iface.rig.lb_per_count
    with pytest.raises(ParameterError, match="overflows 18 bits at full scale"):
        iface.replace(FG1=too_big * 1.01).ext()
    iface.replace(FG1=too_big * 0.99).ext()


def test_a_gain_too_small_for_the_word_is_refused():
    with pytest.raises(ParameterError, match="zero multiplier"):
        SuccessorInterface(rig=SLOW_RIG, fg1_software=True, FG1=1e-12).ext()


def test_an_update_rate_the_cycle_cannot_meet_is_refused_naming_it():
    iface = SuccessorInterface(software_loops=True)
    top = iface.max_update_hz()
    with pytest.raises(ParameterError, match="update_hz.*cannot meet"):
        iface.replace(rig=DEFAULT_INTERFACE.replace(update_hz=top * 1.01)).ext()
    iface.replace(rig=DEFAULT_INTERFACE.replace(update_hz=top * 0.99)).ext()


def test_cycle_time_adds_the_parts_it_runs():
    base = SuccessorInterface()
    n, _, _, adc = CYCLE_COSTS["FEEL"]
    assert base.cycle_time_us() == n * base.instruction_us + adc * base.adc_conversion_us
    both = base.replace(fg1_software=True, software_loops=True)
    n1, m1, _, _ = CYCLE_COSTS["FG1"]
    n2, m2, _, a2 = CYCLE_COSTS["loops"]
    assert both.cycle_time_us() == pytest.approx(
        base.cycle_time_us() + (n1 + n2) * base.instruction_us
        + (m1 + m2) * base.multiply_us + a2 * base.adc_conversion_us)


def test_feel_alone_meets_the_thesis_update_rate():
    assert SuccessorInterface().max_update_hz() > 2000.0


@pytest.mark.parametrize(("gain", "full"), [(0.0465, 2048), (1.0, 2559), (28.8, 1500)])
def test_gain_word_is_the_finest_multiplier_that_fits(gain, full):
    g = gain_word("g", gain, full)
    assert abs(g.multiplier) <= 2**17 - 1
    assert abs(g.multiplier - gain * 2**g.shift) <= 0.5
    assert g.shift == 17 or abs(round(gain * 2 ** (g.shift + 1))) > 2**17 - 1


def test_defaults_make_the_software_position_gain_one_word_unit_per_upcom_unit():
    """The valve D/A's count is the current PG (nominal) gives for one D/A count of position
    error, so the software position loop's gain is exactly 1 at the nominal PG."""
    assert SuccessorInterface().pg_word().realised == 1.0
