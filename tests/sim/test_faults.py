"""The faults and FEEL2's controller for the engine (hydroservo.sim.faults): declarations,
refusals and the arrays the engine gets (the runs are tests/sim/test_feel2_engine.py)."""

import numpy as np
import pytest

from hydroservo.catalog import NOMINAL
from hydroservo.computer import feel
from hydroservo.computer.feel2_interface import SuccessorInterface
from hydroservo.computer.interface import DEFAULT_INTERFACE, FeelController
from hydroservo.errors import ParameterError
from hydroservo.sim.faults import (
    FAULTS,
    I_FAULT,
    I_FAULT_STEP,
    VALVE_FAULTS,
    Fault,
    Feel2Controller,
)
from hydroservo.sim.hybrid import build_model

RIG = DEFAULT_INTERFACE.replace(update_hz=1000.0)


def test_a_faults_code_is_its_place_in_the_list():
    assert [Fault(name).code for name in FAULTS] == list(range(len(FAULTS)))


@pytest.mark.parametrize("fields, key", [
    ({"name": "gremlins"}, "fault"), ({"at_s": -1.0}, "fault at_s"),
    ({"every": 0}, "fault every"), ({"every": True}, "fault every"),
    ({"burst_lb": float("nan")}, "fault burst_lb"),
])
def test_a_bad_fault_is_refused_naming_what(fields, key):
    with pytest.raises(ParameterError) as got:
        Fault(**fields)
    assert got.value.key == key


def test_the_da_drives_the_valve_with_the_loops_in_software_else_the_command():
    soft = Feel2Controller(RIG, feel.initial_memory(),
                           successor=SuccessorInterface(software_loops=True))
    analog = Feel2Controller(RIG, feel.initial_memory())
    assert (soft.da_input, soft.model_loop) == ("i_da", "valve")
    assert (analog.da_input, analog.model_loop) == ("thc", "servo")
    assert soft.successor.rig == RIG  # the successor runs on the controller's interface
    with pytest.raises(ValueError, match="it needs build_model"):
        soft.engine_arrays(build_model(NOMINAL), 10)
    for name in VALVE_FAULTS:
        with pytest.raises(ParameterError, match="loops in software"):
            Feel2Controller(RIG, feel.initial_memory(), fault=Fault(name))
    with pytest.raises(ParameterError, match="delay"):
        Feel2Controller(RIG.replace(delay=True), feel.initial_memory())


def test_a_noise_burst_adds_to_feels_noise_only_for_its_duration():
    fault = Fault("noise burst", at_s=0.01, burst_s=0.005, burst_lb=5.0)
    noisy = RIG.replace(noise_lb=0.5)
    ctrl = Feel2Controller(noisy, feel.initial_memory(), fault=fault, seed=3)
    plain = FeelController(noisy, feel.initial_memory(), seed=3).noise(40)
    got = ctrl.noise(40)
    k0, k1 = ctrl.fault_step(), ctrl.fault_step() + 5
    assert (k0, k1) == (10, 15)
    np.testing.assert_array_equal(got[:k0], plain[:k0])
    np.testing.assert_array_equal(got[k1:], plain[k1:])
    assert np.all(got[k0:k1] != plain[k0:k1])


def test_the_engine_arrays_pack_feels_memory_then_feel2s_table():
    p = NOMINAL
    ctrl = Feel2Controller(RIG, feel.initial_memory(APL=9),
                           successor=SuccessorInterface(software_loops=True),
                           fault=Fault("A/D zero", at_s=0.02))
    model = build_model(p, "valve")
    ctrl_int, ctrl_real, mem, io, noise = ctrl.engine_arrays(model, 100)
    started, _ = ctrl.started()
    np.testing.assert_array_equal(mem[:len(started)], started)
    ext = ctrl.successor.ext()
    np.testing.assert_array_equal(mem[len(started):len(started) + len(ext)], ext)
    assert ctrl_int[0] == model.index("i_da") and len(noise) == 101
    assert ctrl_int[I_FAULT] == Fault("A/D zero").code and ctrl_int[I_FAULT_STEP] == 20
    assert ctrl_real[-1] == ctrl.successor.valve_mA_per_count
