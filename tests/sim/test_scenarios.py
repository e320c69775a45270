"""The scenario builders and the engine's entry points: what each builds, from typed arguments."""

import numpy as np
import pytest

import hydroservo as hs
from hydroservo.computer import feel
from hydroservo.computer.interface import FeelController
from hydroservo.computer.scaling import physical_fg, shift_for_fg
from hydroservo.errors import SettingError
from hydroservo.model.plant import NO_BARRIER_RAD
from hydroservo.sim import scenarios
from hydroservo.sim.hybrid import CONTACT, Mode, build_model
from hydroservo.sim.simulate import simulate


def test_step_holds_the_command_and_keeps_the_barrier_out_of_reach(nominal):
    s = scenarios.step(nominal, 0.5, 0.2, 1e-3)
    assert s.z0[s.model.index("thc")] == 0.5
    assert s.z0[s.model.index("thB")] == NO_BARRIER_RAD
    # the thesis's linear model: the step drops the set's limits
    assert s.model.params.pressure_limit_psi is None
    assert scenarios.step(nominal, 0.5, 0.2, 1e-3, limits=True).model.params \
        .pressure_limit_psi == nominal.pressure_limit_psi


def test_approach_schedules_a_load_on_and_off(nominal):
    s = scenarios.approach(nominal, 0.0, None, 0.5, 1e-3, load_lb=20.0, load_on_s=0.1,
                           load_off_s=0.3)
    assert s.schedule == [(0.1, "F_load", 20.0), (0.3, "F_load", 0.0)]
    assert s.model.loop == "fine"


def test_rig_takes_feel_s_force_shift_from_the_set_s_FG(nominal):
    p = nominal.replace(update_hz=2000.0)
    s = scenarios.rig(p, 5, 0.1)
    expected = shift_for_fg(p.FG, p.interface).setting
    assert s.controller.interface.force_shift == expected
    realised = physical_fg(s.controller.interface)
    assert s.controller.interface == scenarios.digital_interface(p)
    assert abs(np.log(realised / p.FG)) <= np.log(2) / 2  # the nearest shift: within sqrt 2


def test_the_step_of_a_digital_run_is_the_controller_s_update_period(worn):
    s = scenarios.rig(worn, 5, 0.05)
    assert s.step_s == pytest.approx(1 / worn.update_hz)
    sim = simulate(s)
    assert np.allclose(np.diff(sim.t), 1 / worn.update_hz)
    with pytest.raises(ValueError, match="disagrees with the controller"):
        simulate(s.model, 0.05, 1e-3, controller=s.controller)


def test_simulate_refuses_arguments_the_scenario_already_gives(worn):
    s = scenarios.rig(worn, 5, 0.05)
    with pytest.raises(ValueError, match="z0 come from the scenario"):
        simulate(s, z0=s.z0)
    with pytest.raises(ValueError, match="controllers come from the scenarios"):
        hs.simulate_batch([s, s], controllers=[s.controller] * 2)


def test_a_batch_of_scenarios_equals_each_scenario_simulated(worn):
    cases = [scenarios.rig(worn, c, 0.1, 0.002) for c in (5, 12)]
    batch = hs.simulate_batch(cases, record=("F",))
    for k, s in enumerate(cases):
        np.testing.assert_array_equal(batch.signals["F"][k], simulate(s).output("F"))


def test_sets_that_differ_only_in_the_interface_share_one_servo_model(worn):
    noisy = worn.replace(hum_lb=0.3, shftp=6)
    assert build_model(noisy) is build_model(worn)
    # the fine loop's update lag depends on the update rate, and only on it
    assert build_model(noisy, "fine") is build_model(worn, "fine")
    assert build_model(worn.replace(update_hz=500.0), "fine") is not build_model(worn, "fine")


def test_contact_equilibrium_is_at_rest(worn):
    model = build_model(worn)
    z = model.equilibrium(Mode(CONTACT), {"thB": -0.001})
    M = model.M[model.mode_index(Mode(CONTACT))]
    n = len(model.states)
    assert np.max(np.abs((M @ z)[:n])) < 1e-9 * np.max(np.abs(M[:n] * z))


def test_a_frozen_computer_holds_its_command(nominal):
    s = scenarios.approach(nominal, 0.25, 0.05, 0.6, 1e-3)
    before, after = scenarios.computer_failure(nominal, "frozen", 0.4, s)
    assert before.t[-1] == pytest.approx(0.4)
    thc = after.signal("thc")
    # held to round-off (the integrator state is advanced by the exact transition)
    assert np.ptp(thc) < 1e-11 * abs(thc[0]) and thc[0] == before.signal("thc")[-1]
    with pytest.raises(ValueError, match="failure must be one of"):
        scenarios.computer_failure(nominal, "melted", 0.4, s)


def test_feel_controller_checks_its_memory(worn):
    with pytest.raises(ValueError, match="18-bit words"):
        FeelController(worn.interface, np.full(feel.N_VARIABLES, -1))


def test_digital_interface_takes_the_shift_from_FG_at_the_interface_s_own_rate(worn):
    iface = scenarios.digital_interface(worn)
    assert iface == worn.interface.replace(
        force_shift=shift_for_fg(worn.FG, worn.interface).setting)
    assert scenarios.digital_interface(worn, 0.0096).force_shift == \
        shift_for_fg(0.0096, worn.interface).setting
    # another rate is another interface: the set at that rate, not a rate beside it
    slow = worn.replace(update_hz=worn.update_hz / 10)
    assert scenarios.digital_interface(slow).update_hz == slow.update_hz
    shifted = scenarios.digital_interface(slow)
    assert shifted.force_shift == shift_for_fg(worn.FG, slow.interface).setting
    assert shifted.force_shift != iface.force_shift
    assert abs(np.log(physical_fg(shifted) / worn.FG)) <= np.log(2) / 2
    with pytest.raises(SettingError, match="FG = 0"):
        scenarios.digital_interface(worn, 0.0)
