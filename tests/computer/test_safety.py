"""The safety layer: watchdog, plausibility checks, force limit and stop categories.

Each check trips at the threshold its parameters give (in A/D counts, as the computer compares
them) and not one count before; each stop category reacts as IEC 60204-1 defines it.
"""

import math

import numpy as np
import pytest

from hydroservo.computer import safety as sf
from hydroservo.computer.interface import DEFAULT_INTERFACE, adrb_word
from hydroservo.errors import ParameterError

RIG = DEFAULT_INTERFACE
REST = 0o23774  # SCALCM(0) on channel 2


def word(force_counts):
    return adrb_word(force_counts, RIG.read_shift)


def cmd(upcom):
    return 0o20000 | ((upcom + 0o3774) & 0o7774)


def run(cfg, steps):
    """steps: (ran, force counts, finite, command UPCOM); returns (word, valve) per update
    and the final state."""
    state = sf.initial_safety_state()
    out = [sf.safety_update(state, cfg, ran, word(f), finite, cmd(u))
           for ran, f, finite, u in steps]
    return out, state


def test_unprotected_passes_the_program_word_through_and_holds_the_latch_on_a_miss():
    cfg = sf.SafetyConfig(enabled=False).cfg()
    out, state = run(cfg, [(True, 0, True, 40), (False, 5000, False, 80), (True, 0, True, 44)])
    assert out == [(cmd(40), 1), (cmd(40), 1), (cmd(44), 1)]
    assert state[sf.S_FAULT] == sf.FAULT_NONE


@pytest.mark.parametrize("n", [1, 3, 7])
def test_watchdog_trips_at_the_nth_consecutive_missed_deadline(n):
    cfg = sf.SafetyConfig(watchdog_misses=n).cfg()
    steps = [(True, 10, True, 40)] + [(False, 10, True, 40)] * n
    out, state = run(cfg, steps)
    assert [v for _, v in out[:n]] == [1] * n
    assert out[n] == (cmd(40), 0)  # category 0: valve nulled, latch holds
    assert state[sf.S_FAULT] == sf.FAULT_WATCHDOG


def test_dropping_every_second_update_never_trips_a_watchdog_of_two():
    cfg = sf.SafetyConfig(watchdog_misses=2).cfg()
    steps = [(k % 2 == 0, 10, True, k) for k in range(200)]
    out, state = run(cfg, steps)
    assert state[sf.S_FAULT] == sf.FAULT_NONE and all(v == 1 for _, v in out)


def test_watchdog_category_2_holds_position_with_the_valve_powered():
    cfg = sf.SafetyConfig(watchdog_misses=1, categories={"watchdog": sf.STOP_2}).cfg()
    out, _ = run(cfg, [(True, 0, True, 40), (False, 0, True, 99), (True, 0, True, 60)])
    assert out[1:] == [(cmd(40), 1), (cmd(40), 1)]


def test_force_limit_trips_one_count_above_the_limit_and_below_the_rating():
    c = sf.SafetyConfig()
    limit = int(c.cfg()[sf.C_LIMIT])
    assert limit * RIG.lb_per_count <= 0.8 * 110 < (limit + 1) * RIG.lb_per_count
    assert c.limit_lb < c.sensor_rating_lb
    ramp = [(True, f, True, 40) for f in range(limit - 3, limit + 1, 1)]
    _, state = run(c.cfg(), ramp)
    assert state[sf.S_FAULT] == sf.FAULT_NONE
    _, state = run(c.cfg(), ramp + [(True, limit + 1, True, 40)])
    assert state[sf.S_FAULT] == sf.FAULT_FORCE_LIMIT


def test_force_limit_controlled_stop_holds_then_nulls_the_valve():
    c = sf.SafetyConfig(stop_s=0.002)  # 4 updates at 2000/s
    limit = int(c.cfg()[sf.C_LIMIT])
    steps = [(True, limit - 1, True, 40), (True, limit + 1, True, 44)]
    steps += [(True, limit, True, 48 + 4 * k) for k in range(8)]
    out, _ = run(c.cfg(), steps)
    stop = round(c.stop_s * RIG.update_hz)
    assert all(w == cmd(40) for w, _ in out[1:])  # the command is held from the trip on
    # Powered for stop_s from the trip (the trip's own update included), then nulled.
    assert [v for _, v in out[1:]] == [1] * stop + [0] * (len(out) - 1 - stop)


@pytest.mark.parametrize(("force", "fault"), [
    (2047, sf.FAULT_SATURATED), (-2048, sf.FAULT_SATURATED),
    (int(110 / RIG.lb_per_count) + 1, sf.FAULT_OUT_OF_RANGE),
])
def test_readings_at_the_rail_or_beyond_the_sensor_range_are_implausible(force, fault):
    c = sf.SafetyConfig(jump_lb=1000.0)
    _, state = run(c.cfg(), [(True, 0, True, 40), (True, force, True, 40)])
    assert state[sf.S_FAULT] == fault


def test_the_rail_and_range_checks_pass_the_sensor_full_scale():
    c = sf.SafetyConfig(jump_lb=1000.0, limit_fraction=0.999)
    top = int(c.cfg()[sf.C_RANGE])
    assert top * RIG.lb_per_count <= 110.0
    _, state = run(c.cfg(), [(True, 0, True, 40), (True, top, True, 40)])
    # Only the force limit (below the rating) may trip at the sensor's full scale.
    assert state[sf.S_FAULT] == sf.FAULT_FORCE_LIMIT


def test_a_non_finite_force_signal_trips():
    _, state = run(sf.SafetyConfig().cfg(), [(True, 0, True, 0), (True, 0, False, 0)])
    assert state[sf.S_FAULT] == sf.FAULT_NOT_FINITE


def test_a_jump_larger_than_the_plausible_step_trips_and_a_smaller_one_does_not():
    c = sf.SafetyConfig()
    j = int(c.cfg()[sf.C_JUMP])
    _, state = run(c.cfg(), [(True, 300, True, 0), (True, 300 - j, True, 0)])
    assert state[sf.S_FAULT] == sf.FAULT_NONE
    _, state = run(c.cfg(), [(True, 300, True, 0), (True, 300 - j - 1, True, 0)])
    assert state[sf.S_FAULT] == sf.FAULT_JUMP
    # A lost reading in contact (the force word drops to zero) is such a jump.
    _, state = run(c.cfg(), [(True, 300, True, 0), (True, 0, True, 0)])
    assert state[sf.S_FAULT] == sf.FAULT_JUMP


def test_a_reading_stuck_while_the_command_moves_trips_after_the_window():
    c = sf.SafetyConfig()
    cfg = c.cfg()
    n, motion = int(cfg[sf.C_STUCK_UPDATES]), int(cfg[sf.C_STUCK_MOTION])
    per = math.ceil(motion / n) + 4
    steps = [(True, 200, True, 0)] + [(True, 200, True, per * (k + 1)) for k in range(n + 2)]
    out, state = run(cfg, steps)
    assert state[sf.S_FAULT] == sf.FAULT_STUCK
    assert state[sf.S_TRIP_UPDATE] >= n
    # Held command, no motion: a steady contact force is plausible.
    _, state = run(cfg, [(True, 200, True, 0)] * (3 * n))
    assert state[sf.S_FAULT] == sf.FAULT_NONE
    # Free motion: zero force while moving is plausible (below the floor).
    _, state = run(cfg, [(True, 0, True, 4 * k) for k in range(3 * n)])
    assert state[sf.S_FAULT] == sf.FAULT_NONE


def test_a_more_severe_category_overrides_a_milder_one_acting():
    c = sf.SafetyConfig(categories={"force limit": sf.STOP_2, "not finite": sf.STOP_0})
    limit = int(c.cfg()[sf.C_LIMIT])
    out, state = run(c.cfg(), [(True, limit, True, 40), (True, limit + 1, True, 44),
                               (True, limit, True, 48), (True, limit, False, 52)])
    assert out[1:3] == [(cmd(40), 1), (cmd(40), 1)]
    assert out[3] == (cmd(40), 0)
    assert state[sf.S_FAULT] == sf.FAULT_FORCE_LIMIT and state[sf.S_CATEGORY] == sf.STOP_0


@pytest.mark.parametrize(("kw", "says"), [
    ({"limit_fraction": 1.0}, "below the rating"),
    ({"limit_fraction": 1.2}, r"'limit_fraction' = 1.2: must be >= 1e-09 and < 1"),
    ({"watchdog_misses": 0}, r"'watchdog_misses' = 0: must be from 1 to 1e\+06"),
    ({"categories": {"watchdog": 1}}, "needs the computer"),
    ({"categories": {"force limit": 3}}, "stop category"),
    ({"categories": {"smoke": 0}}, "not a fault"),
    ({"jump_lb": float("nan")}, "jump_lb"),
])
def test_protection_the_computer_cannot_give_is_refused_with_the_reason(kw, says):
    with pytest.raises(ParameterError, match=says):
        sf.SafetyConfig(**kw)


def test_the_checks_compare_the_word_read_makes_of_the_buffer():
    """A/D buffer words as the converter writes them (count left-justified, sign inverted):
    the limit is the same count whatever the READ shift."""
    for shift in (4, 6):
        iface = RIG.replace(read_shift=shift, adc_bits=min(12, 18 - shift))
        c = sf.SafetyConfig(interface=iface)
        limit = int(c.cfg()[sf.C_LIMIT])
        state = sf.initial_safety_state()
        cfg = c.cfg()
        sf.safety_update(state, cfg, True, adrb_word(limit, shift), True, REST)
        assert state[sf.S_FAULT] == sf.FAULT_NONE
        sf.safety_update(state, cfg, True, adrb_word(limit + 1, shift), True, REST)
        assert state[sf.S_FAULT] == sf.FAULT_FORCE_LIMIT
    assert np.all(cfg >= 0)


def test_a_lost_force_reading_in_a_recorded_collision_stops_the_command_when_protected():
    """Replay the recorded collision into FEEL with the A/D reading zero from mid-contact:
    unprotected, FEEL's command climbs on into the barrier (it sees no force); protected,
    the jump check trips at the next update and the command is held."""
    import json
    from pathlib import Path

    from hydroservo.computer import feel

    rec = json.loads((Path(__file__).with_name("data") / "collision_run_d.json").read_text())
    words = list(rec["adrb_words"])
    cut = len(words) // 2
    words[cut:] = [0] * (len(words) - cut)
    seen = {}
    for enabled in (False, True):
        mem = feel.initial_memory(APL=0o377777, INC=rec["comrat"], RATDLY=0o377777,
                                  DEDBND=0, FEDBND=0)
        io, state = feel.initial_io(), sf.initial_safety_state()
        cfg = sf.SafetyConfig(enabled=enabled).cfg()
        applied = []
        for w in words:
            da = feel.feel_cycle(mem, io, w, 0, rec["force_shift"], rec["read_shift"],
                                 rec["shftp"])
            out, _valve = sf.safety_update(state, cfg, True, w, True, da)
            applied.append(feel.position_command_count(np.array([0, out] + [0] * 6)))
        seen[enabled] = (applied, int(state[sf.S_FAULT]), int(state[sf.S_TRIP_UPDATE]))
    unprotected, _, _ = seen[False]
    protected, fault, trip = seen[True]
    assert unprotected[-1] > unprotected[cut] + 20  # climbing into the barrier
    assert fault == sf.FAULT_JUMP and trip == cut + 1
    assert protected[-1] == protected[cut - 1]  # held at the last good command
