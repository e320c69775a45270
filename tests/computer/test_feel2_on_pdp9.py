"""FEEL2's PDP-9 code on SIMH's PDP-9 equals the compiled port, word for word.

FEEL2's program is FEEL's code with the additions at its seams (feel2_code), each behind
its bit of the core word MODE, which the harness deposits. For every switch combination the
D/A words, the relay word, FEEL's table and FEEL2's table after every cycle equal
feel2.feel2_cycle's, over long random force, position and tach words and over a recorded
engine run of the all-software loops; with MODE 0 the machine gives FEEL's words. Tests
that need the emulator skip where it is absent.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from hydroservo.computer import feel, feel2, feel2_code, feel_code, simh9
from hydroservo.computer.feel2_interface import SuccessorInterface
from hydroservo.computer.interface import DEFAULT_INTERFACE, adrb_word
from hydroservo.computer.pdp9 import da_field_to_count, to_word

_NO_PDP9 = pytest.mark.skipif(
    simh9.find_pdp9() is None,
    reason="SIMH's PDP-9 simulator is absent (apt-get install simh gives /usr/bin/pdp9)")


def needs_pdp9(test):
    """A test that runs SIMH's PDP-9: skipped where it is absent, and in the slow tier (each
    run of the machine is a process of its own)."""
    return pytest.mark.slow(_NO_PDP9(test))

EDGES = [0, 1, 0o777777, 0o377777, 0o400000, 0o400001]
COLLISION = json.loads((Path(__file__).with_name("data") / "feel2_collision.json").read_text())
# Slow enough for every switch at once on the PDP-9 (the interface refuses faster ones).
SLOW_RIG = DEFAULT_INTERFACE.replace(update_hz=500.0)


def port_run(mem0, ext0, adrb, pos, tach, switches, read_shift, force_shift, shftp):
    """The compiled port: io, FEEL's table and FEEL2's table after every cycle."""
    mem, ext, io = mem0.copy(), ext0.copy(), feel2.initial_io()
    ios, mems, exts = [], [], []
    for k in range(len(adrb)):
        s = int(switches[k]) if np.ndim(switches) else int(switches)
        feel2.feel2_cycle(mem, ext, io, int(adrb[k]), int(pos[k]), int(tach[k]), s,
                          force_shift, read_shift, shftp, True)
        ios.append(io.copy())
        mems.append(mem.copy())
        exts.append(ext.copy())
    return np.array(ios), np.array(mems), np.array(exts)


def random_switches(rng, n):
    """Relay selections over FEEL's table and past it (not ADREL, an address on the machine
    and an offset in the port), with the reset switch down now and then."""
    select = rng.integers(0, 40, n)
    select[select == feel.ADREL] = feel.COMRAT
    return select | np.where(rng.random(n) < 0.02, 0o400000, 0)


def ad_words(rng, n, step, shift=feel.DEFAULT_READ_SHIFT):
    """Half any 18-bit word, half a random walk of 12-bit A/D counts as READ sees them."""
    walk = np.clip(np.cumsum(rng.integers(-step, step + 1, n - n // 2)), -2048, 2047)
    return np.concatenate([rng.integers(0, 2**18, n // 2),
                           [adrb_word(int(c), shift) for c in walk]])


def assert_machine_equals_port(mem0, ext0, adrb, pos, tach, switches, shifts):
    io_m, mem_m, ext_m = feel2_code.run_feel2_on_pdp9(mem0, ext0, adrb, pos, tach, switches,
                                                      *shifts)
    io_p, mem_p, ext_p = port_run(mem0, ext0, adrb, pos, tach, switches, *shifts)
    for slot in (feel.IO_DA2, feel2.IO_DA1, feel2.IO_DA5):  # the servo's words first
        np.testing.assert_array_equal(io_m[:, slot], io_p[:, slot])
    np.testing.assert_array_equal(io_m, io_p)
    np.testing.assert_array_equal(mem_m, mem_p)
    np.testing.assert_array_equal(ext_m, ext_p)
    return io_p, mem_p


# --- the code ----------------------------------------------------------------------------


def test_feel2s_code_is_feels_with_the_additions_at_its_seams():
    """FEEL's source with no additions is FEEL's (its octal is checked in
    test_feel_on_pdp9.py); FEEL2's holds every FEEL routine, and its own table adjoins
    FEEL's, which stays last in core."""
    assert feel_code.feel_source(additions=feel_code.Additions()) == feel_code.feel_source()
    feel_prog, prog = feel_code.assemble_feel(), feel2_code.assemble_feel2()
    for label in ("START", "STP", "STN", "UPDATE", "READ", "FLIMIT", "RLIMIT", "CLIMIT",
                  "INTGRL", "RELAY", "COUNT", "SCOPE0", "PULSE", "SCALCM", "NGTIVE", "LOAD"):
        assert label in prog.symbols, label
    base = prog.address("COMRAT")
    assert [prog.address(n) - base for n in feel.VARIABLE_NAMES] == list(range(feel.N_VARIABLES))
    assert [base - prog.address(n) for n in feel2.EXT_NAMES] == list(range(feel2.N_EXT, 0, -1))
    assert max(prog.words) == base + feel.N_VARIABLES - 1
    # The listing's octal words are where FEEL's code has them.
    for symbol, word in feel_code.LISTING_OCTAL.items():
        assert prog.words[prog.address(symbol)] == word, symbol
    assert len(prog.words) > len(feel_prog.words)


# --- the gain primitive ----------------------------------------------------------------


@needs_pdp9
@settings(max_examples=25, deadline=None)
@given(m=st.integers(-(2**17) + 1, 2**17 - 1), s=st.integers(0, 17),
       seed=st.integers(0, 2**32 - 1))
@example(m=0, s=3, seed=1)
@example(m=2**17 - 1, s=0, seed=2)
@example(m=-(2**17) + 1, s=17, seed=3)
def test_mulsh_on_the_eae_equals_mul_shift(m, s, seed):
    """Every gain FEEL2 applies (FG1, PG, the filter coefficients, the guard bits) is this
    product, a zero multiplier included."""
    xs = np.concatenate([np.random.default_rng(seed).integers(0, 2**18, 200), EDGES])
    got = feel2_code.run_mulsh_on_pdp9(xs, m, s)
    want = [feel2.mul_shift(int(x), to_word(m), s) for x in xs]
    np.testing.assert_array_equal(got, want)


@needs_pdp9
@settings(max_examples=10, deadline=None)
@given(y=st.integers(0, 2**18 - 1), seed=st.integers(0, 2**32 - 1))
@example(y=0o600000, seed=1)  # -2**16: with x = -2**16 the sum is 400000, no overflow
@example(y=0o377777, seed=2)
@example(y=0o400000, seed=3)
def test_satadd_on_the_machine_equals_sat_add(y, seed):
    """Every sum of FEEL2's loops saturates at +-377777: an overflow, or a sum of exactly
    400000 (no opposite), gives the bound."""
    near = [(y ^ 0o400000) + d for d in range(-3, 4)] + [(-y) + d for d in range(-3, 4)]
    xs = np.concatenate([np.random.default_rng(seed).integers(0, 2**18, 200), EDGES,
                         np.array(near) & 0o777777, [0o600000]])
    got = feel2_code.run_satadd_on_pdp9(xs, y)
    np.testing.assert_array_equal(got, [feel2.sat_add(int(x), y) for x in xs])


@needs_pdp9
def test_mulsh_at_the_fg1_and_lead_lag_words_of_the_default_interface():
    iface = SuccessorInterface()
    bits, k = iface.coefficient_words()
    g = iface.fg1_word()
    xs = np.arange(-2048, 2048, 7) & 0o777777
    for m, s in [(g.multiplier, g.shift), (k["d0"], bits), (k["d1"], bits), (k["a"], bits)]:
        got = feel2_code.run_mulsh_on_pdp9(xs, m, s)
        np.testing.assert_array_equal(got, [feel2.mul_shift(int(x), to_word(m), s)
                                            for x in xs])


# --- the whole program -------------------------------------------------------------------

SWITCHES = [(fg1, law, loops) for loops in (False, True) for law in (None, "linear", "square",
                                                                      "sqrt")
            for fg1 in (False, True)]


def _id(combo):
    fg1, law, loops = combo
    parts = (["fg1"] if fg1 else []) + ([f"law-{law}"] if law else []) + \
        (["loops"] if loops else [])
    return "+".join(parts) or "off"


@needs_pdp9
@pytest.mark.parametrize("combo", SWITCHES, ids=_id)
def test_pdp9_code_equals_the_port_for_every_switch_combination(combo):
    fg1, law, loops = combo
    i = SWITCHES.index(combo)
    shifts = [(6, 6, 7), (6, 2, 5), (6, 0, 3), (4, 3, 7)][i % 4]
    rig = SLOW_RIG.replace(read_shift=shifts[0], force_shift=shifts[1], shftp=shifts[2])
    iface = SuccessorInterface(rig=rig, fg1_software=fg1, force_law=law,
                               force_setpoint_lb=(-3.0, 5.0)[i % 2], force_ref_lb=4.0,
                               software_loops=loops)
    ext0 = iface.ext()
    rng = np.random.default_rng(100 + i)
    n = 2000
    adrb, pos, tach = (ad_words(rng, n, 40, shifts[0]), ad_words(rng, n, 30),
                       ad_words(rng, n, 60))
    mem0 = feel.initial_memory(APL=600, INC=7, RATDLY=2, BIAS=-3, LIMITF=2500, LIMITR=400,
                               LIMITC=500, DEDBND=2, FEDBND=1, UPDDLY=1 + i % 3)
    switches = random_switches(rng, n)
    io, mem = assert_machine_equals_port(mem0, ext0, adrb, pos, tach, switches, shifts)
    # The additions did something the machine had to match.
    ch1, ch5 = io[:, feel2.IO_DA1], io[:, feel2.IO_DA5]
    assert len(set(ch1)) > 20 if fg1 and not loops else set(ch1) == {0}
    assert len(set(ch5)) > 20 if loops else set(ch5) == {0}
    if law in ("square", "sqrt"):
        off = ext0.copy()
        off[feel2.LAWK] = feel2.LAW_LINEAR
        _, mem_linear, _ = port_run(mem0, off, adrb, pos, tach, switches, *shifts)
        assert np.any(mem[:, feel.RFORCE] != mem_linear[:, feel.RFORCE])


@needs_pdp9
@pytest.mark.parametrize("law", [feel2.LAW_SQUARE, feel2.LAW_SQRT])
def test_the_force_laws_on_the_machine_at_the_edges_of_the_word(law):
    """No shifts, so INTFOR is any word: the square law's quotient past 17 and 18 bits (it
    saturates), the root of products up to 2**34, the references 1 and 377777."""
    rng = np.random.default_rng(law)
    n = 600
    adrb = np.concatenate([rng.integers(0, 2**18, n - len(EDGES)), EDGES])
    rforce = []
    for fref in (1, 2**12, 2**17 - 1):
        ext0 = feel2.initial_ext(MODE=feel2.SW_LAW, LAWK=law, FREF=fref, FSET=rng.integers(
            -500, 500))
        mem0 = feel.initial_memory(APL=50, INC=1, LIMITF=0o377777, LIMITR=0o377777,
                                   LIMITC=0o377777, FEDBND=0, DEDBND=0)
        zeros = np.zeros(n, dtype=np.int64)
        _, mem = assert_machine_equals_port(mem0, ext0, adrb, zeros, zeros, 0, (0, 0, 7))
        rforce.append(mem[:, feel.RFORCE])
    rforce = np.concatenate(rforce)
    assert len(set(rforce)) > n
    if law == feel2.LAW_SQUARE:  # the quotient beyond the word saturated, both signs
        assert {0o377777, 0o400001} <= set(rforce)


signed = st.integers(-(2**17) + 1, 2**17 - 1)
small = st.integers(0, 3000)


@needs_pdp9
@settings(max_examples=10, deadline=None)
@given(memory=st.fixed_dictionaries({
    "APL": small, "INC": st.integers(0, 60), "BIAS": st.integers(-500, 500),
    "RATDLY": st.integers(1, 4), "UPDDLY": st.integers(1, 4), "LIMITR": small,
    "LIMITF": small, "LIMITC": small, "DEDBND": st.integers(0, 20),
    "FEDBND": st.integers(0, 20), "TIMER": signed}),
    ext=st.fixed_dictionaries({
        "MODE": st.integers(0, 7), "LAWK": st.integers(0, 2), "FSET": signed,
        "FREF": st.integers(1, 2**17 - 1), "FG1M": signed, "FG1S": st.integers(0, 17),
        "PGM": signed, "PGS": st.integers(0, 17), "LIMITV": st.integers(0, 0o3774),
        "KLA": signed, "KLB": signed, "KVC": signed, "KVD0": signed, "KVD1": signed,
        "CSHFT": st.integers(0, 17), "GUARD": st.integers(0, 4)}),
    shifts=st.tuples(st.integers(0, 12), st.integers(0, 12), st.integers(0, 17)),
    seed=st.integers(0, 2**32 - 1))
def test_pdp9_code_equals_the_port_for_any_words_and_shifts(memory, ext, shifts, seed):
    """Any constants, gains, coefficients and shifts the words can hold (the interface's
    checks not applied), every switch combination."""
    rng = np.random.default_rng(seed)
    n = 300
    words = [rng.integers(0, 2**18, n) for _ in range(3)]
    assert_machine_equals_port(feel.initial_memory(**memory), feel2.initial_ext(**ext),
                               *words, random_switches(rng, n), shifts)


FEEL_COLLISION = json.loads((Path(__file__).with_name("data") / "collision_run_d.json")
                            .read_text())


def _feel_random_run():
    rng = np.random.default_rng(5)
    n = 3000
    mem0 = feel.initial_memory(APL=1000, INC=37, BIAS=-5, LIMITF=200, LIMITR=100, LIMITC=300,
                               DEDBND=3, FEDBND=2, UPDDLY=3)
    return mem0, ad_words(rng, n, 40), random_switches(rng, n), (6, 6, 7)


def _feel_collision_run():
    c = FEEL_COLLISION
    mem0 = feel.initial_memory(APL=0o377777, INC=c["comrat"], RATDLY=0o377777, DEDBND=0,
                               FEDBND=0)
    n = len(c["adrb_words"])
    return mem0, c["adrb_words"], np.zeros(n, dtype=np.int64), (c["read_shift"],
                                                                 c["force_shift"], c["shftp"])


@needs_pdp9
@pytest.mark.parametrize("run", [_feel_random_run, _feel_collision_run],
                         ids=["random-words", "feels-recorded-collision"])
def test_with_its_switches_off_feel2s_code_gives_feels_words(run):
    """MODE 0 with every other word of FEEL2's table set: the machine gives FEEL's D/A
    words, relay words and table (feel.feel_cycle_gsm), over random words and over the
    collision FEEL's own check replays, and writes neither channel 1 nor 5."""
    mem0, adrb, switches, shifts = run()
    n = len(adrb)
    ext0 = SuccessorInterface(rig=SLOW_RIG, fg1_software=True, force_law="sqrt",
                              force_setpoint_lb=5.0, software_loops=True).ext()
    ext0[feel2.MODE] = 0
    rng = np.random.default_rng(6)
    io_m, mem_m, ext_m = feel2_code.run_feel2_on_pdp9(
        mem0, ext0, adrb, ad_words(rng, n, 9), ad_words(rng, n, 9), switches, *shifts)
    mem, io = mem0.copy(), feel.initial_io()
    ios, mems = [], []
    for k in range(n):
        feel.feel_cycle_gsm(mem, io, int(adrb[k]), int(switches[k]), shifts[1], shifts[0],
                            shifts[2], True)
        ios.append(io.copy())
        mems.append(mem.copy())
    np.testing.assert_array_equal(io_m[:, :feel.IO_SIZE], ios)
    np.testing.assert_array_equal(mem_m, mems)
    assert not io_m[:, feel2.IO_DA1].any() and not io_m[:, feel2.IO_DA5].any()
    np.testing.assert_array_equal(ext_m, np.broadcast_to(ext0, ext_m.shape))


@needs_pdp9
def test_pdp9_code_equals_the_port_over_a_recorded_collision_of_the_software_loops():
    c = COLLISION
    mem0 = np.array(c["memory"], dtype=np.int64)
    ext0 = np.array(c["ext"], dtype=np.int64)
    assert ext0[feel2.MODE] == feel2.SW_LOOPS
    words = (c["adrb_words"], c["pos_words"], c["tach_words"])
    shifts = (c["read_shift"], c["force_shift"], c["shftp"])
    io_p, _, _ = port_run(mem0, ext0, *words, 0, *shifts)
    # The recording is the run the engine made: the port replays its valve currents.
    counts = [int(da_field_to_count(row[feel2.IO_DA5])) for row in io_p]
    assert counts == c["valve_counts"]
    assert max(counts) > min(counts) and c["peak_force_lb"] > 1.0  # it pressed on the barrier
    assert_machine_equals_port(mem0, ext0, *words, 0, shifts)
