"""The engine's step and work bounded before a run starts: a step that does not resolve the
plant, and an integration longer than a run may take, are refused with the numbers; the
update rate within what the model represents."""

from __future__ import annotations

import time

import pytest

from hydroservo.computer.rig_interface import MAX_UPDATE_HZ, RigInterface
from hydroservo.errors import LimitError, ParameterError
from hydroservo.experiments import run_experiment
from hydroservo.sim.simulate import MAX_NONLINEAR_SUBSTEPS, MAX_RUN_SUBSTEPS, MAX_STEP_SUBSTEPS


@pytest.mark.parametrize("hz", [1e9, 1e20, MAX_UPDATE_HZ * 1.0001])
def test_an_update_rate_beyond_what_the_model_represents_is_refused(hz):
    """At 1e9 a collision missed its contact (and said so as if it were the physics); at
    1e20 the run never ended."""
    with pytest.raises(ParameterError, match=r"update_hz.*must be > 0 and <= 100000 Hz"):
        RigInterface(update_hz=hz)
    with pytest.raises(ParameterError, match="update_hz"):
        run_experiment("collision-passive", None, {"update_hz": str(hz)})


def test_the_fastest_update_rate_still_finds_the_contact():
    at_top = run_experiment("collision-passive", None, {"update_hz": str(MAX_UPDATE_HZ),
                                                        "update_lag_factor": "1000"})
    default = run_experiment("collision-passive")
    assert at_top.metrics["contact_time_s"] == pytest.approx(
        default.metrics["contact_time_s"], rel=1e-3)


def test_a_step_that_does_not_resolve_the_plant_is_refused_at_once():
    """An oil column of 1.4e9 rad/s (in the parameters' ranges) on a 0.1 ms step: 2**19
    exact sub-steps a step, 40 s, and a missed contact. Refused before the run."""
    started = time.monotonic()
    with pytest.raises(LimitError, match=rf"does not resolve the plant.*524,288 sub-steps a "
                                         rf"step.*at most {MAX_STEP_SUBSTEPS:,}"):
        run_experiment("collision-passive", None, {"C": "2e-9", "D": "1000", "I": "2e-3"})
    assert time.monotonic() - started < 15


def test_a_friction_torque_beyond_what_the_step_resolves_is_refused_with_the_bound():
    """Ts = Tc = 1e6 lbf in (inside their ranges): the stick band's rate Ts / (w_stick I)
    needed 35,000 RK4 sub-steps a step, a minute a run. Refused, naming the stick band and
    the largest Ts that fits."""
    started = time.monotonic()
    with pytest.raises(LimitError, match=rf"17,513,500 RK4 sub-steps.*stick band Ts / "
                                         rf"\(w_stick I\).*at most {MAX_NONLINEAR_SUBSTEPS:,}"
                                         rf".*Ts up to about 2.28e\+05 lbf in"):
        run_experiment("gross-step", None, {"plant": "nonlinear", "Ts": "1e6", "Tc": "1e6"})
    assert time.monotonic() - started < 15


def test_an_rk4_run_longer_than_a_run_may_take_is_refused():
    with pytest.raises(LimitError, match=rf"50,000,000 RK4 sub-steps.*at most "
                                         rf"{MAX_RUN_SUBSTEPS:,}"):
        run_experiment("gross-step", None, {"rk4_step_s": "1e-7", "duration_s": "5"})


# --------------------------------------------------------------------------- schedules

@pytest.fixture(scope="module")
def fine_model():
    from hydroservo.catalog import load_parameters
    from hydroservo.sim.hybrid import build_model

    return build_model(load_parameters("nominal"), "fine")


def _load_at(model, schedule):
    from hydroservo.model.plant import NO_BARRIER_RAD
    from hydroservo.sim.simulate import simulate

    z0 = model.initial_z(inputs={"thB": NO_BARRIER_RAD})
    sim = simulate(model, 0.5, 1e-3, z0, schedule=schedule)
    return [float(sim.state("F_load")[k]) for k in (50, 150, 250)]


def test_a_schedule_in_time_order_runs_as_before(fine_model):
    assert _load_at(fine_model, [(0.1, "F_load", 5.0), (0.2, "F_load", 0.0)]) == \
        [0.0, 5.0, 0.0]
    # an event after the end is never reached: allowed
    assert _load_at(fine_model, [(0.1, "F_load", 5.0), (0.7, "F_load", 0.0)]) == \
        [0.0, 5.0, 5.0]


@pytest.mark.parametrize("schedule, words", [
    # the engine waited for step -100 and applied none of the later events, silently
    ([(-0.1, "F_load", 1.0), (0.1, "F_load", 5.0)], r"event 1 .*t >= 0"),
    ([(0.2, "F_load", 0.0), (0.1, "F_load", 5.0)], r"event 2 .*comes before.*time order"),
    ([(float("nan"), "F_load", 5.0)], r"event 1 .*time must be a finite number"),
    ([(0.1, "F_load", float("inf"))], r"event 1 .*value must be a finite number"),
    ([(0.1, "nope", 1.0)], r"'nope' is neither a state nor an input"),
    ([(0.1, "F_load")], r"must be \(time_s, name, value\)"),
])
def test_a_schedule_the_engine_would_misread_is_refused(fine_model, schedule, words):
    from hydroservo.errors import SettingError

    with pytest.raises(SettingError, match=words):
        _load_at(fine_model, schedule)


def test_a_load_removed_before_it_is_applied_is_refused():
    from hydroservo.catalog import load_parameters
    from hydroservo.errors import SettingError
    from hydroservo.sim.scenarios import approach

    with pytest.raises(SettingError, match="load_off_s = 0.1 s comes before load_on_s = 0.3"):
        approach(load_parameters("nominal"), 0.0, None, 0.5, 1e-3, load_lb=5.0,
                 load_on_s=0.3, load_off_s=0.1)
