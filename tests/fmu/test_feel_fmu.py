"""The digital rig's FMU (FEEL behind the rig's interface): a collision with FEEL in the loop
equals the engine's, its D/A words bit for bit those of the Python port on the engine's A/D
words; an input set at an update acts at that update, as an engine schedule event does."""

import shutil

import numpy as np
import pytest

from hydroservo.computer.scaling import feel_memory
from hydroservo.fmu.export import export_fmu
from hydroservo.sim import scenarios
from hydroservo.sim.scenarios import digital_interface
from hydroservo.sim.simulate import simulate

from .runs import DA_OUTPUTS, engine_traces, largest_differences, replayed_da_words

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

# Each module compiles one FMU (seconds): the slow tier.
pytestmark = [pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler"),
              pytest.mark.slow]

#: The benchmark's collision: the worn rig, 10 mrad from the barrier, COMRAT 37, 0.5 s.
COMRAT, BARRIER, DURATION = 37, 0.01, 0.5
OUTPUTS = ["angle", "rate", "load_pressure", "force", "valve_current", "position_command",
           "position_command_count", "adc_count", "mode", "in_contact", *DA_OUTPUTS]


@pytest.fixture(scope="module")
def rig(tmp_path_factory, worn):
    done = export_fmu(tmp_path_factory.mktemp("fmu") / "rig.fmu", worn, "feel")
    return worn, done


def _fmu_run(done, interval, **options):
    return fmpy.simulate_fmu(str(done.path), stop_time=DURATION, output_interval=interval,
                             start_values={"rate_command": COMRAT, "barrier_position": BARRIER},
                             output=OUTPUTS, **options)


def test_fmpy_finds_no_problem(rig):
    assert validate_fmu(str(rig[1].path)) == []


def test_a_collision_with_feel_in_the_loop_is_the_engine_s(rig):
    p, done = rig
    scenario = scenarios.rig(p, COMRAT, DURATION, barrier_rad=BARRIER)
    sim = simulate(scenario)
    got = _fmu_run(done, scenario.step_s)
    want = engine_traces(sim, controller=True)
    assert sim.in_contact().any() and not sim.in_contact().all()  # a collision, not a rest
    worst = largest_differences(got, want)
    assert max(worst.values()) <= 1e-9, worst
    assert np.array_equal(got["mode"], want["mode"])
    iface = scenario.controller.interface
    counts = np.round(want["position_command"] / iface.rad_per_count).astype(int)
    assert np.array_equal(got["position_command_count"], counts)
    # FEEL's D/A words: the Python port fed the engine's A/D words, bit for bit
    assert not np.any(sim.model.output_rows("F")[:, sim.model.index("thc")])
    words = replayed_da_words(sim, iface, feel_memory(COMRAT))
    for name, slot in DA_OUTPUTS.items():
        assert np.array_equal(got[name], words[:, slot]), name


def test_a_load_set_at_an_update_acts_at_that_update(rig):
    p, done = rig
    on_s, load = 0.1, 4.0
    scenario = scenarios.rig(p, COMRAT, DURATION, barrier_rad=BARRIER, load_lb=load,
                             load_on_s=on_s)
    sim = simulate(scenario)
    signal = np.array([(0.0, 0.0), (on_s, 0.0), (on_s, load), (DURATION, load)],
                      dtype=[("time", float), ("external_load", float)])
    got = _fmu_run(done, scenario.step_s, input=signal)
    want = engine_traces(sim, controller=True)
    # fmpy samples the outputs at on_s before it sets the load there: that row shows the
    # update at on_s as made without it (the force, which reads the load directly, too);
    # the next step makes that update again with the load, as the engine's event does
    event = int(round(on_s / scenario.step_s))
    assert got["force"][event] == pytest.approx(want["force"][event] - load)
    rows = np.arange(len(got)) != event
    worst = largest_differences(got[rows], want, rows)
    assert max(worst.values()) <= 1e-9, worst
    assert np.array_equal(got["mode"], want["mode"])


def test_the_tunable_hum_is_the_engine_s(rig):
    p, done = rig
    hum = dict(hum_lb=1.5, hum_hz=60.0)
    iface = digital_interface(p).replace(**hum)
    scenario = scenarios.rig(p, COMRAT, DURATION, barrier_rad=BARRIER, interface=iface)
    sim = simulate(scenario)
    got = fmpy.simulate_fmu(str(done.path), stop_time=DURATION,
                            output_interval=scenario.step_s,
                            start_values={"rate_command": COMRAT, "barrier_position": BARRIER,
                                          **hum}, output=OUTPUTS)
    worst = largest_differences(got, engine_traces(sim, controller=True))
    assert max(worst.values()) <= 1e-9, worst
    assert np.array_equal(got["da3_word"],
                          replayed_da_words(sim, iface, feel_memory(COMRAT), hum=True)[:, 2])


def test_constants_and_fixed_parameters_are_refused_where_they_cannot_change(rig):
    _, done = rig
    md = fmpy.read_model_description(str(done.path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(done.path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
    fmu.instantiate()
    try:
        with pytest.raises(Exception, match="failed with status 3"):
            fmu.setReal([vr["KS"]], [1.0])  # baked into the transitions
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setInteger([vr["rate_command"], vr["FEEL_LIMITC"]], [COMRAT, 300])
        fmu.exitInitializationMode()
        with pytest.raises(Exception, match="failed with status 3"):
            fmu.setInteger([vr["FEEL_LIMITC"]], [200])  # fixed: before the start only
        fmu.setInteger([vr["shftp"]], [8])  # tunable
        fmu.doStep(0.0, 0.01)
        first = fmu.getReal([vr["angle"]])
        fmu.reset()  # back to the start values: the same run again
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setInteger([vr["rate_command"], vr["FEEL_LIMITC"]], [COMRAT, 300])
        fmu.exitInitializationMode()
        fmu.setInteger([vr["shftp"]], [8])
        fmu.doStep(0.0, 0.01)
        assert fmu.getReal([vr["angle"]]) == first
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_the_computation_delay_is_the_engine_s(rig):
    p, done = rig
    iface = digital_interface(p).replace(delay=True)
    scenario = scenarios.rig(p, COMRAT, DURATION, barrier_rad=BARRIER, interface=iface)
    sim = simulate(scenario)
    got = fmpy.simulate_fmu(str(done.path), stop_time=DURATION,
                            output_interval=scenario.step_s,
                            start_values={"rate_command": COMRAT, "barrier_position": BARRIER,
                                          "delay": True}, output=OUTPUTS)
    worst = largest_differences(got, engine_traces(sim, controller=True))
    assert max(worst.values()) <= 1e-9, worst
    assert np.array_equal(got["mode"], sim.mode)
