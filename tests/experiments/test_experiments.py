"""Every experiment the issues name runs and returns the documented metric keys."""

import json
import math

import pytest
from typer.testing import CliRunner

from hydroservo.catalog import NOMINAL
from hydroservo.cli import app
from hydroservo.experiments import experiments, run_experiment

REQUIRED = {
    "gross-design": ["TG", "PG", "rate_loop_open_poles", "rate_loop_zeros",
                     "rate_loop_closed_poles", "closed_loop_poles", "dominant_zeta",
                     "dominant_wn_rad_s", "time_constant_s"],
    "gross-step": ["rise_time_s", "overshoot_pct", "settling_time_s", "final_value_rad"],
    "gross-frequency": ["bandwidth_hz", "phase90_hz", "rolloff_db_per_decade"],
    "contact-poles": ["poles", "contact_resonance_rad_s"],
    "collision-passive": ["peak_force_lb", "final_force_lb", "peak_pressure_psi",
                          "contact_time_s"],
    "collision-accommodation": ["peak_force_lb", "final_force_lb", "ringing_hz",
                                "contact_time_s"],
    "load-steady": ["rate_rad_s", "position_after_release_rad"],
    "worn-collision": ["peak_force_lb", "final_force_lb", "ringing_hz", "contact_time_s"],
    "worn-load": ["rate_rad_s", "position_after_release_rad"],
    "touch": ["final_force_lb", "force_error_lb", "overshoot_lb"],
}


@pytest.mark.parametrize("name", sorted(REQUIRED))
def test_experiment_returns_its_documented_metrics(name):
    result = run_experiment(name)
    missing = [k for k in REQUIRED[name] if k not in result.metrics]
    assert not missing
    for key in REQUIRED[name]:
        value = result.metrics[key]
        # A collision that does not ring has no ringing frequency (NaN, null in JSON).
        if isinstance(value, float) and key != "ringing_hz":
            assert math.isfinite(value), key


def test_every_registered_experiment_has_a_description_and_group():
    for exp in experiments():
        assert exp.description and exp.group


def test_design_computes_gains_unless_given():
    runner = CliRunner()
    computed = json.loads(runner.invoke(app, ["run", "gross-design", "--json"]).stdout)
    given = json.loads(runner.invoke(app, ["run", "gross-design", "--json", "--set", "TG=0.5",
                                           "--set", "PG=14.6"]).stdout)
    assert given["metrics"]["TG"] == 0.5 and given["metrics"]["PG"] == 14.6
    assert computed["metrics"]["dominant_zeta"] == pytest.approx(0.75, abs=1e-6)


def test_passive_collision_force_is_bounded_by_the_pressure_limit_only_when_set():
    limited = run_experiment("collision-passive")
    unlimited = run_experiment("collision-passive", overrides={"pressure_limit_psi": "none"})
    limit = NOMINAL.pressure_limit_psi
    assert limited.metrics["peak_pressure_psi"] == pytest.approx(limit)
    assert unlimited.metrics["peak_pressure_psi"] > limit
    assert unlimited.metrics["peak_force_lb"] > limited.metrics["peak_force_lb"]


def test_accommodation_settles_at_rate_over_FG():
    r = run_experiment("collision-accommodation", overrides={"duration_s": "2.0",
                                                             "pressure_limit_psi": "none"})
    rate = r.settings["rate"]
    assert r.metrics["final_force_lb"] == pytest.approx(rate / NOMINAL.FG, rel=1e-3)
    assert r.metrics["steady_force_lb"] == pytest.approx(rate / NOMINAL.FG)


def test_barrier_inside_the_sensor_at_start_is_rejected_unless_asked():
    runner = CliRunner()
    out = runner.invoke(app, ["run", "collision-passive", "--set", "barrier_rad=-0.01"])
    assert out.exit_code == 2 and "barrier_rad" in out.stderr
    ok = runner.invoke(app, ["run", "collision-passive", "--set", "barrier_rad=-0.001",
                             "--set", "start_in_contact=true", "--json"])
    assert ok.exit_code == 0, ok.stderr


def test_touch_linear_law_holds_the_commanded_force():
    r = run_experiment("touch", overrides={"force_setpoint_lb": "15", "duration_s": "2"})
    assert r.metrics["final_force_lb"] == pytest.approx(15.0, rel=1e-3)
