"""FEEL2 and the safety layer in the engine: FEEL's traces with the switches off, the
software loops' servo, faults and stops as the words say."""

from __future__ import annotations

import numpy as np
import pytest

from hydroservo.catalog import NOMINAL
from hydroservo.computer import safety
from hydroservo.computer.feel2_interface import SuccessorInterface
from hydroservo.computer.scaling import comrat_for_rate
from hydroservo.errors import ParameterError
from hydroservo.sim.batch import simulate_batch
from hydroservo.sim.campaign import CampaignSetup, fault_scenario
from hydroservo.sim.faults import Fault, Feel2Controller
from hydroservo.sim.hybrid import build_model
from hydroservo.sim.scenarios import rig
from hydroservo.sim.simulate import Scenario, simulate


def as_feel2(scenario, **fields):
    c = scenario.controller
    ctrl = Feel2Controller(c.interface, c.memory, c.switches, c.seed, **fields)
    return Scenario(scenario.model, scenario.t_end, scenario.dt, scenario.z0,
                    scenario.schedule, ctrl)


@pytest.fixture(scope="module")
def collision(worn):
    """A barrier collision with FEEL at 2000 updates/s, noise and hum on the force."""
    s = rig(worn, 12, 0.4, barrier_rad=0.005)
    iface = s.controller.interface.replace(noise_lb=0.2, hum_lb=0.3)
    s.controller = type(s.controller)(iface, s.controller.memory, seed=3)
    return s


def test_feel2_with_switches_off_is_feel_in_the_engine(collision):
    a = simulate(collision)
    b = simulate(as_feel2(collision))
    assert np.any(a.in_contact())
    assert np.array_equal(a.z, b.z)
    assert np.array_equal(a.mode, b.mode)
    assert np.array_equal(a.memory, b.memory[:len(a.memory)])


def test_feel2_with_an_idle_safety_layer_is_feel_in_the_engine(collision):
    """Protection that never trips changes nothing (the collision stays below its limits)."""
    a = simulate(collision)
    b = simulate(as_feel2(collision, safety=safety.SafetyConfig(jump_lb=50.0)))
    assert np.array_equal(a.z, b.z)


def test_a_batch_of_feel2_cases_is_each_case_simulated():
    cases = [fault_scenario(NOMINAL, f, sit, prot, CampaignSetup(duration_s=0.5,
                                                                 contact_fault_s=0.4))
             for f, sit, prot in (("A/D zero", "contact", True), ("computer stall",
                                                                    "free motion", False),
                                  ("supply lost", "contact", False))]
    res = simulate_batch(cases, record="full")
    for k, s in enumerate(cases):
        one = simulate(s)
        assert np.array_equal(res.z[k], one.z)


def test_software_servo_moves_at_the_commanded_rate_in_free_motion():
    """FEEL's ramp through the software position and rate loops: a type-1 loop follows a
    ramp at its rate (the tach reads the arm, the position A/D the angle)."""
    setup = CampaignSetup(barrier_rad=1.0, duration_s=0.6, contact_fault_s=0.5)
    s = fault_scenario(NOMINAL, "none", "free motion", False, setup)
    r = simulate(s)
    i = s.controller.interface
    unit = i.rad_per_upcom * i.update_hz / 2**i.shftp  # rad/s per COMRAT count
    q = comrat_for_rate(setup.rate_rad_s, i)
    late = r.t > 0.4
    slope = np.polyfit(r.t[late], r.state("th")[late], 1)[0]
    assert slope == pytest.approx(q.setting * unit, rel=0.02)


def test_a_stalled_computer_trips_the_watchdog_and_the_valve_is_nulled():
    setup = CampaignSetup(duration_s=0.3, contact_fault_s=0.2)
    s = fault_scenario(NOMINAL, "computer stall", "free motion", True, setup)
    r = simulate(s)
    k0 = s.controller.fault_step()
    misses = s.controller.safety.watchdog_misses
    i_da = r.signal("i_da")
    assert np.all(i_da[k0 + misses - 1:] == 0.0)
    assert i_da[k0 + misses - 2] != 0.0
    # The supply is dumped: no flow, the spool at null.
    assert np.max(np.abs(r.state("xs")[k0 + misses:])) < 1e-12


def test_unprotected_stall_holds_the_valve_word():
    setup = CampaignSetup(duration_s=0.3, contact_fault_s=0.2)
    s = fault_scenario(NOMINAL, "computer stall", "free motion", False, setup)
    r = simulate(s)
    k0 = s.controller.fault_step()
    i_da = r.signal("i_da")
    assert np.all(i_da[k0:] == i_da[k0 - 1])


def test_what_the_engine_refuses(worn):
    s = rig(worn, 12, 0.1)
    c = s.controller
    with pytest.raises(ParameterError, match="delay"):
        Feel2Controller(c.interface.replace(delay=True), c.memory)
    with pytest.raises(ParameterError, match="valve current"):
        Feel2Controller(c.interface, c.memory, fault=Fault("valve stuck open", 0.05))
    with pytest.raises(ParameterError, match="fault"):
        Fault("gremlins", 0.1)
    loops = fault_scenario(NOMINAL, "none", "contact", False).controller
    with pytest.raises(ValueError, match="valve"):
        simulate(build_model(NOMINAL.replace(FG=0.0)), 0.01, controller=loops)


def test_what_the_computer_cannot_run_is_refused_with_the_physical_gain():
    with pytest.raises(ParameterError, match=r"'PG' = 3000.*overflows 18 bits at full scale"):
        SuccessorInterface(software_loops=True, PG=3000.0).ext()
    with pytest.raises(ParameterError, match=r"'FG1' = 5.0.*overflows 18 bits"):
        SuccessorInterface(fg1_software=True, FG1=5.0).ext()
    with pytest.raises(ParameterError, match=r"'pg_shift' = 18: must be from 0 to 17"):
        SuccessorInterface(software_loops=True, pg_shift=18).ext()
    with pytest.raises(ParameterError, match="update_hz.*cannot meet"):
        SuccessorInterface(software_loops=True).ext()  # FEEL's 2000 updates/s
