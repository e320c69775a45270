"""The loops (hydroservo.model.loops): each open loop, closed by its gain, is the closed
loop the servo runs with that gain; the signals pass where the blocks say."""

import control as ct
import numpy as np
import pytest

from hydroservo.catalog import NOMINAL
from hydroservo.errors import SettingError
from hydroservo.model import loops
from hydroservo.model.plant import actuator, servovalve

S = 1j * np.logspace(-1, 3, 15)


def _poles(sys):
    return np.sort_complex(np.linalg.eigvals(np.asarray(sys.A)))


def _closed(open_loop, gain):
    """Negative feedback u = -gain y around a SISO open loop."""
    return ct.feedback(open_loop, gain)


def test_the_position_loop_closed_at_pg_is_the_servo_in_free_space():
    p = NOMINAL
    for pg in (5.0, p.PG, 40.0):
        closed = _closed(loops.position_loop_open(p), pg)
        np.testing.assert_allclose(_poles(closed), _poles(loops.servo_loop(p.replace(PG=pg))),
                                   rtol=1e-8)


def test_the_direct_force_loop_closed_at_fg1_is_the_servo_in_contact():
    p = NOMINAL
    assert loops.fg1_loop_open(p).nstates == 7
    for fg1 in (0.0005, p.FG1, 0.004):
        closed = _closed(loops.fg1_loop_open(p), fg1)
        want = loops.servo_loop(p.replace(FG1=fg1), contact=True)
        np.testing.assert_allclose(_poles(closed), _poles(want), rtol=1e-8)


def test_the_force_to_rate_loop_closed_at_fg_is_the_fine_loop():
    p = NOMINAL
    assert loops.fg_loop_open(p).nstates == 9
    for fg in (0.003, p.FG):
        closed = _closed(loops.fg_loop_open(p), fg)
        np.testing.assert_allclose(_poles(closed), _poles(loops.fine_loop(p.replace(FG=fg))),
                                   rtol=1e-8)


def test_the_free_servo_follows_a_held_command_and_a_held_barrier_means_nothing():
    sys = loops.servo_loop(NOMINAL)
    assert sys.state_labels == ["th", "th_dot", "dP", "xs", "xs_dot", "iv", "iL"]
    assert ct.dcgain(sys["th", "thc"]) == pytest.approx(1.0, rel=1e-9)
    np.testing.assert_allclose(ct.tf(sys["th", "thB"])(S), 0.0, atol=1e-12)


def test_the_valve_loop_drives_the_plant_with_its_input_current():
    p = NOMINAL
    sys = loops.valve_loop(p)
    np.testing.assert_allclose(ct.tf(sys["i", "i_da"])(S), 1.0, rtol=1e-12)
    plant = ct.series(servovalve(p), actuator(p)["th_dot", "xs"])
    np.testing.assert_allclose(ct.tf(sys["th_dot", "i_da"])(S), ct.tf(plant)(S), rtol=1e-9)


def test_a_state_others_depend_on_is_not_dropped():
    p = NOMINAL
    blocks = [actuator(p)]
    sys = loops.connect(blocks, ["xs"], ["th_dot"], "a", ignore=["T_ext"])
    with pytest.raises(ValueError, match="th_dot cannot be dropped"):
        loops.drop_states(sys, blocks, ["xs"], ["th_dot"], "a", drop=("th_dot",))
    kept = loops.connect(blocks, ["xs"], ["th_dot"], "a", ignore=["T_ext"], drop=("th",))
    assert kept.state_labels == ["th_dot", "dP"]
    np.testing.assert_allclose(ct.tf(kept)(S), ct.tf(sys)(S), rtol=1e-10)


def test_the_engine_reads_its_loops_by_name_bitwise():
    p = NOMINAL
    m = loops.loop_matrices(p, "servo", contact=True)
    sys = loops.servo_loop(p, True)
    for got, want in zip((m.A, m.B, m.C, m.D), (sys.A, sys.B, sys.C, sys.D), strict=True):
        assert np.array_equal(got, np.asarray(want))
    with pytest.raises(SettingError, match="servo, valve, fine"):
        loops.loop_matrices(p, "rate", contact=False)
