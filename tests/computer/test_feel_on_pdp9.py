"""FEEL's PDP-9 code on SIMH's PDP-9 equals the compiled port, word for word.

The independent check of "bit-exact": the code is a second reading of spec/feel.md, in
instructions, and the machine is SIMH's. The A/D, D/A and relay IOTs are served by the
harness (breakpoints). Tests that need the emulator skip where it is absent.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hydroservo.computer import feel, feel_code, simh9
from hydroservo.computer.interface import adrb_word

_NO_PDP9 = pytest.mark.skipif(
    simh9.find_pdp9() is None,
    reason="SIMH's PDP-9 simulator is absent (apt-get install simh gives /usr/bin/pdp9)")


def needs_pdp9(test):
    """A test that runs SIMH's PDP-9: skipped where it is absent, and in the slow tier (each
    run of the machine is a process of its own)."""
    return pytest.mark.slow(_NO_PDP9(test))

COLLISION = json.loads((Path(__file__).with_name("data") / "collision_run_d.json").read_text())


def port_run(mem0, adrb, switches, read_shift, force_shift, shftp, ones=True):
    """The compiled port, recording io and memory after every cycle."""
    mem, io = mem0.copy(), feel.initial_io()
    ios, mems = [], []
    for k, word in enumerate(adrb):
        s = int(switches[k]) if np.ndim(switches) else int(switches)
        feel.feel_cycle_gsm(mem, io, int(word), s, force_shift, read_shift, shftp, ones)
        ios.append(io.copy())
        mems.append(mem.copy())
    return np.array(ios), np.array(mems)


def random_switches(rng, n):
    """Relay selections over the table (not ADREL, whose word is an address on the machine
    and an offset in the port) and past it, with the reset switch down now and then."""
    select = rng.integers(0, 40, n)
    select[select == feel.ADREL] = feel.COMRAT
    return select | np.where(rng.random(n) < 0.02, 0o400000, 0)


def test_the_code_holds_the_octal_words_the_listing_prints():
    program = feel_code.assemble_feel()
    for symbol, word in feel_code.LISTING_OCTAL.items():
        assert program.words[program.address(symbol)] == word, symbol
    assert program.address("SHFTP") == feel.DEFAULT_SHFTP == 0o7


def test_the_variable_table_is_in_the_listing_order_and_last_in_core():
    program = feel_code.assemble_feel()
    base = program.address("COMRAT")
    for i, name in enumerate(feel.VARIABLE_NAMES):
        assert program.address(name) == base + i
    assert max(program.words) == base + feel.N_VARIABLES - 1


def test_the_assembly_constant_shifts_are_the_step_counts_of_the_eae_shifts():
    program = feel_code.assemble_feel(read_shift=3, force_shift=5, shftp=9)
    lrss = sorted(w & 0o77 for w in program.words.values() if w & 0o777700 == 0o660500)
    assert lrss == [3, 5, 9]


def test_a_missing_emulator_is_reported_by_package_name(monkeypatch):
    monkeypatch.setenv("HYDROSERVO_PDP9", "/nonexistent/pdp9")
    assert simh9.find_pdp9() is None
    with pytest.raises(simh9.EmulatorError, match="simh"):
        feel_code.run_feel_on_pdp9(feel.initial_memory(), [0])


@needs_pdp9
@pytest.mark.parametrize(("memory", "shifts"), [
    ({"APL": 300, "INC": 3, "RATDLY": 2}, (6, 6, 7)),
    ({"APL": 1000, "INC": 37, "BIAS": -5, "LIMITF": 200, "LIMITR": 100, "LIMITC": 300,
      "DEDBND": 3, "FEDBND": 2, "UPDDLY": 3}, (2, 3, 1)),
    ({"APL": 5, "INC": 5, "DEDBND": 0, "FEDBND": 0}, (0, 0, 0)),
], ids=["listing-shifts", "limits-and-deadbands", "square-wave-no-shifts"])
def test_pdp9_code_equals_the_port_over_long_random_force_sequences(memory, shifts):
    rng = np.random.default_rng(sum(shifts) + len(memory))
    n = 20000
    # Half the cycles any 18-bit word, half a random walk of 12-bit A/D counts as READ sees
    # them (the force a sensor gives).
    walk = np.clip(np.cumsum(rng.integers(-40, 41, n // 2)), -2048, 2047)
    adrb = np.concatenate([rng.integers(0, 2**18, n // 2),
                           [adrb_word(int(c), 6) for c in walk]])
    switches = random_switches(rng, n)
    mem0 = feel.initial_memory(**memory)
    io_m, mem_m = feel_code.run_feel_on_pdp9(mem0, adrb, switches, *shifts)
    io_p, mem_p = port_run(mem0, adrb, switches, *shifts)
    np.testing.assert_array_equal(io_m[:, feel.IO_DA2], io_p[:, feel.IO_DA2])
    np.testing.assert_array_equal(io_m, io_p)
    np.testing.assert_array_equal(mem_m, mem_p)


@needs_pdp9
def test_pdp9_code_equals_the_port_over_a_recorded_collision():
    c = COLLISION
    mem0 = feel.initial_memory(APL=0o377777, INC=c["comrat"], RATDLY=0o377777, DEDBND=0,
                               FEDBND=0)
    shifts = (c["read_shift"], c["force_shift"], c["shftp"])
    io_p, mem_p = port_run(mem0, c["adrb_words"], 0, *shifts)
    # The recording is the collision the engine ran: the port replays its commands.
    counts = [feel.position_command_count(row) for row in io_p]
    assert counts == c["position_counts"]
    assert max(counts) > min(counts)  # the arm moved and hit the barrier
    io_m, mem_m = feel_code.run_feel_on_pdp9(mem0, c["adrb_words"], 0, *shifts)
    np.testing.assert_array_equal(io_m, io_p)
    np.testing.assert_array_equal(mem_m, mem_p)


@needs_pdp9
def test_the_machine_tells_the_two_gsm_readings_apart():
    """The check can fail: the two's complement reading of GSM (spec/feel.md's |AC|) differs
    from the machine where a deadband test meets a negative value; the hardware reading
    (one's complement magnitude, the port's default) does not."""
    rng = np.random.default_rng(7)
    n = 3000
    adrb = [adrb_word(int(c), 6) for c in rng.integers(-400, 400, n)]
    mem0 = feel.initial_memory(APL=40, INC=1, FEDBND=3, DEDBND=2)
    io_m, _ = feel_code.run_feel_on_pdp9(mem0, adrb, 0, 6, 2, 3, dump_memory=False)
    io_hw, _ = port_run(mem0, adrb, 0, 6, 2, 3, ones=True)
    io_twos, _ = port_run(mem0, adrb, 0, 6, 2, 3, ones=False)
    np.testing.assert_array_equal(io_m, io_hw)
    assert np.any(io_m[:, feel.IO_DA2] != io_twos[:, feel.IO_DA2])


signed = st.integers(-(2**17), 2**17 - 1)
small = st.integers(0, 3000)


@needs_pdp9
@settings(max_examples=25, deadline=None)
@given(memory=st.fixed_dictionaries({
    "APL": small, "INC": st.integers(0, 60), "BIAS": st.integers(-500, 500),
    "RATDLY": st.integers(1, 4), "UPDDLY": st.integers(1, 4), "LIMITR": small,
    "LIMITF": small, "LIMITC": small, "DEDBND": st.integers(0, 20),
    "FEDBND": st.integers(0, 20), "TIMER": signed}),
    shifts=st.tuples(st.integers(0, 12), st.integers(0, 12), st.integers(0, 17)),
    seed=st.integers(0, 2**32 - 1))
def test_pdp9_code_equals_the_port_for_any_constants_and_shifts(memory, shifts, seed):
    rng = np.random.default_rng(seed)
    adrb = rng.integers(0, 2**18, 300)
    switches = random_switches(rng, 300)
    mem0 = feel.initial_memory(**memory)
    io_m, mem_m = feel_code.run_feel_on_pdp9(mem0, adrb, switches, *shifts)
    io_p, mem_p = port_run(mem0, adrb, switches, *shifts)
    np.testing.assert_array_equal(io_m, io_p)
    np.testing.assert_array_equal(mem_m, mem_p)


@needs_pdp9
def test_feel2s_cycle_budget_holds_the_most_instructions_a_feel_cycle_runs_on_simh():
    """The FEEL part of FEEL2's cycle time (docs/feel2.md) is what the machine counts."""
    from hydroservo.computer.feel2_interface import CYCLE_COSTS

    rng = np.random.default_rng(11)
    n = 2000
    adrb = rng.integers(0, 2**18, n)
    mem0 = feel.initial_memory(APL=20, INC=1, DEDBND=1, FEDBND=1)
    _, counts = feel_code.run_feel_on_pdp9(mem0, adrb, random_switches(rng, n),
                                           count_instructions=True)
    # A/D select, done flag and read; five D/A words in a cycle (six when it turns around);
    # the relay word.
    served_iots = 10
    assert counts.max() + served_iots <= CYCLE_COSTS["FEEL"][0]
    assert counts.max() + served_iots >= CYCLE_COSTS["FEEL"][0] - 15
