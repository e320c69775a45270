"""One simulation (hydroservo.sim.simulate): what a Simulation reads from its records, the
recording, the step and the size checks, the initial mode."""

import numpy as np
import pytest

from hydroservo.catalog import NOMINAL
from hydroservo.computer import feel
from hydroservo.computer.interface import DEFAULT_INTERFACE, FeelController
from hydroservo.errors import LimitError
from hydroservo.sim.hybrid import CONTACT, FREE, Mode, build_model
from hydroservo.sim.simulate import (
    MAX_TRACE_BYTES,
    Scenario,
    check_trace_memory,
    initial_mode,
    simulate,
    step_of,
)


@pytest.fixture(scope="module")
def model():
    return build_model(NOMINAL)


@pytest.fixture(scope="module")
def run(model):
    """A step of the command towards a barrier it reaches."""
    z0 = model.initial_z(inputs={"thc": 0.02, "thB": 0.005})
    return simulate(model, 0.2, 1e-3, z0)


def test_a_simulation_reads_states_inputs_and_outputs_from_its_records(model, run):
    assert run.t[0] == 0.0 and run.t[-1] == pytest.approx(0.2) and len(run.t) == 201
    np.testing.assert_array_equal(run.state("th"), run.z[:, model.index("th")])
    # a held input is carried along in z (by the transitions, to rounding)
    np.testing.assert_allclose(run.signal("thc"), 0.02, rtol=1e-9)
    np.testing.assert_allclose(run.output("th"), run.state("th"), rtol=1e-12, atol=1e-15)
    # the force is the sensor's spring in contact and nothing out of it
    gap = run.state("th") - 0.005
    want = np.where(run.in_contact(), NOMINAL.KC * gap, 0.0)
    np.testing.assert_allclose(run.signal("F"), want, rtol=1e-9, atol=1e-9)
    assert run.in_contact().any() and not run.in_contact()[0]
    clear = np.abs(gap) > 1e-9  # the mode is the gap's sign (away from a crossing)
    np.testing.assert_array_equal(run.in_contact()[clear], gap[clear] > 0)


def test_a_trace_is_time_then_the_named_columns(run):
    trace = run.trace({"angle_rad": "th", "in_contact": "contact"})
    assert list(trace) == ["t_s", "angle_rad", "in_contact"]
    np.testing.assert_array_equal(trace["in_contact"], run.in_contact().astype(float))
    frame = run.to_pandas()
    assert {"t_s", "th", "thc", "F", "i_cmd"} <= set(frame.columns)
    np.testing.assert_array_equal(frame["th"].to_numpy(), run.state("th"))


def test_recording_every_nth_step_keeps_those_records_bitwise(model, run):
    z0 = run.z[0]
    every = simulate(model, 0.2, 1e-3, z0, record_every=4)
    np.testing.assert_array_equal(every.z, run.z[::4])
    np.testing.assert_array_equal(every.t, run.t[::4])
    end = simulate(model, 0.2, 1e-3, z0, record_every=0)
    assert end.t.tolist() == [pytest.approx(0.2)]
    np.testing.assert_array_equal(end.z[0], run.z[-1])


def test_a_scenario_runs_as_its_fields_say(model, run):
    s = Scenario(model, 0.2, 1e-3, run.z[0])
    assert s.step_s == 1e-3
    np.testing.assert_array_equal(s.simulate().z, run.z)
    with pytest.raises(ValueError, match="come from the scenario"):
        simulate(s, z0=run.z[0])


def test_the_step_is_the_controllers_period_or_dt():
    c = FeelController(DEFAULT_INTERFACE.replace(update_hz=500.0), feel.initial_memory())
    assert step_of(None, 1e-3) == 1e-3 and step_of(c, None) == step_of(c, 2e-3) == 2e-3
    with pytest.raises(ValueError, match="dt is needed"):
        step_of(None, None)
    with pytest.raises(ValueError, match="disagrees"):
        step_of(c, 1e-3)


@pytest.mark.parametrize("options, says", [
    ({"method": "euler"}, "method"), ({"record_every": -1}, "record_every"),
    ({"t_end": -1.0}, "positive"), ({"rk4_step_s": 2e-3}, "rk4_step_s"),
])
def test_bad_options_are_refused(model, options, says):
    args = {"t_end": 0.1, "dt": 1e-3, **options}
    with pytest.raises(ValueError, match=says):
        simulate(model, **args)


def test_the_trace_memory_limit_is_checked_before_anything_runs():
    most = MAX_TRACE_BYTES // 8 // 10
    check_trace_memory(most, 10)
    with pytest.raises(LimitError, match=f"about {most:,} steps"):
        check_trace_memory(most + 1, 10)


def test_the_initial_mode_follows_the_gap_and_clamps_the_pressure(model):
    z = model.initial_z(states={"th": 0.02}, inputs={"thB": 0.01})
    assert model.modes[initial_mode(model, z)] == Mode(CONTACT)
    z = model.initial_z(states={"dP": -2 * NOMINAL.pressure_limit_psi})
    assert model.modes[initial_mode(model, z)] == Mode(FREE, pressure=-1)
    assert z[model.index("dP")] == -NOMINAL.pressure_limit_psi  # clamped to its limit
    assert initial_mode(model, z, Mode(CONTACT)) == model.mode_index(Mode(CONTACT))
