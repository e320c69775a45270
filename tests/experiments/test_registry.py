"""The experiment registry: declaring, finding and running experiments by name."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hydroservo.catalog import NOMINAL
from hydroservo.errors import ParameterError, SettingError
from hydroservo.experiments import registry
from hydroservo.experiments.registry import (
    Experiment,
    ExperimentResult,
    Setting,
    experiments,
    get,
    register,
    resolve_settings,
    run_experiment,
    scoped_registry,
    unregister,
)


def _first_order(params, settings):
    """A first-order lag y = 1 - exp(-t/tau), scaled by PG/(1+PG) (a toy closed loop)."""
    tau = settings["tau_s"]
    t = np.linspace(0.0, settings["duration_s"], settings["n_points"])
    gain = params.PG / (1.0 + params.PG)
    y = gain * (1.0 - np.exp(-t / tau))
    return ExperimentResult(
        "ignored-name",
        metrics={"final_value": float(y[-1]), "pole": complex(-1.0 / tau, 0.0),
                 "undefined_hz": float("nan")},
        traces={"step": {"t_s": t, "y_rad": y}},
    )


SETTINGS = (
    Setting("tau_s", 0.1, "s", "time constant", low=1e-3),
    Setting("duration_s", 0.5, "s", "simulated time", low=0.0, high=10.0),
    Setting("n_points", 51, "", "samples", kind="int", low=2),
    Setting("method", "exact", "", "solution method", kind="str", choices=("exact", "euler")),
    Setting("verbose", False, "", "say more", kind="bool"),
    Setting("limit_lb", None, "lbf", "force limit", kind="optional_float", low=0.0),
)


@pytest.fixture(autouse=True)
def isolated_registry(experiment_registry):
    """Each test sees a registry holding only what it registers."""


@pytest.fixture
def toy():
    return register(Experiment("toy-lag", "first-order lag step", _first_order,
                               settings=SETTINGS, nullable_metrics=("undefined_hz",)))


# --------------------------------------------------------------------------- declaring


def test_register_plain_returns_the_experiment_and_get_finds_it(toy):
    assert get("toy-lag") is toy


def test_register_as_decorator_returns_the_run_function_unchanged():
    @register(name="toy-deco", description="decorated", settings=SETTINGS[:1])
    def run(params, settings):
        return ExperimentResult("toy-deco")

    assert callable(run)
    assert get("toy-deco").run is run
    assert get("toy-deco").settings == SETTINGS[:1]


def test_duplicate_experiment_name_is_rejected(toy):
    with pytest.raises(ValueError, match="already registered"):
        register(Experiment("toy-lag", "again", _first_order))


def test_setting_named_like_a_parameter_is_rejected():
    with pytest.raises(ValueError, match="names of parameters"):
        register(Experiment("toy-shadow", "x", _first_order,
                            settings=(Setting("PG", 1.0, "mA/rad", "shadows PG"),)))


def test_setting_whose_default_breaks_its_range_is_rejected():
    with pytest.raises(ValueError, match="default"):
        Setting("tau_s", -1.0, "s", "time constant", low=0.0)


def test_experiments_are_listed_in_registration_order():
    for name in ("b-second", "a-first", "c-third"):
        register(Experiment(name, name, _first_order))
    assert [e.name for e in experiments()] == ["b-second", "a-first", "c-third"]


def test_unknown_experiment_error_lists_the_known_ones(toy):
    with pytest.raises(SettingError, match="unknown experiment 'nope'.*toy-lag"):
        get("nope")


# --------------------------------------------------------------------------- settings


@pytest.mark.parametrize(("setting", "raw", "expected"), [
    (SETTINGS[0], "0.25", 0.25),
    (SETTINGS[0], "200 ms", 0.2),          # a unit converts to the setting's unit
    (SETTINGS[0], 2, 2.0),
    (SETTINGS[2], "100", 100),
    (SETTINGS[2], "1e3", 1000),
    (SETTINGS[3], "euler", "euler"),
    (SETTINGS[4], "yes", True),
    (SETTINGS[4], "off", False),
    (SETTINGS[5], "none", None),
    (SETTINGS[5], "50", 50.0),
])
def test_setting_parses_strings_by_kind(setting, raw, expected):
    assert setting.parse(raw) == expected


@pytest.mark.parametrize(("setting", "raw", "rule"), [
    (SETTINGS[0], "0", ">= 0.001"),
    (SETTINGS[0], "nan", "finite"),
    (SETTINGS[0], "3 psi", "does not convert"),
    (SETTINGS[1], "11", "from 0 to 10"),
    (SETTINGS[2], "2.5", "an integer"),
    (SETTINGS[3], "rk9", "one of exact, euler"),
    (SETTINGS[4], "maybe", "true or false"),
    (SETTINGS[5], "-1", ">= 0"),
])
def test_setting_rejects_bad_values_naming_key_value_and_rule(setting, raw, rule):
    with pytest.raises(SettingError) as info:
        setting.parse(raw, "toy-lag")
    message = str(info.value)
    assert repr(setting.name) in message and repr(raw) in message and rule in message


def test_resolve_settings_splits_settings_from_parameters(toy):
    settings, params = resolve_settings("toy-lag", {"tau_s": "0.2", "PG": "20", "zH": 0.7})
    assert settings["tau_s"] == 0.2 and settings["n_points"] == 51
    assert params == {"PG": "20", "zH": 0.7}


def test_unknown_override_key_lists_settings_and_parameters(toy):
    with pytest.raises(SettingError) as info:
        resolve_settings("toy-lag", {"taus": "1"})
    message = str(info.value)
    assert "'taus'" in message and "tau_s" in message and "PG" in message and "KC" in message


# --------------------------------------------------------------------------- running


def test_run_experiment_fills_in_name_parameters_and_settings(toy):
    result = run_experiment("toy-lag")
    assert result.experiment == "toy-lag"
    assert result.parameters == NOMINAL.to_dict()
    assert result.settings["tau_s"] == 0.1


def test_parameter_override_changes_the_closed_loop_gain(toy):
    low = run_experiment("toy-lag", overrides={"PG": "1", "duration_s": "5"})
    high = run_experiment("toy-lag", overrides={"PG": "20", "duration_s": "5"})
    assert low.parameters["PG"] == 1.0 and high.parameters["PG"] == 20.0
    assert math.isclose(low.metrics["final_value"], 0.5, rel_tol=1e-6)
    assert math.isclose(high.metrics["final_value"], 20 / 21, rel_tol=1e-6)


def test_parameter_override_with_unit_is_converted_to_internal_unit(toy):
    result = run_experiment("toy-lag", overrides={"pressure_limit_psi": "8.3 MPa"})
    assert math.isclose(result.parameters["pressure_limit_psi"], 8.3e6 / 6894.757, rel_tol=1e-6)


def test_negative_parameter_override_is_a_parameter_error_from_set(toy):
    with pytest.raises(ParameterError, match="--set.*'KC'"):
        run_experiment("toy-lag", overrides={"KC": "-1"})


def test_run_function_is_told_which_parameters_the_user_set(toy):
    seen = {}

    def run(params, settings):
        seen.update(settings)
        return ExperimentResult("toy-seen")

    register(Experiment("toy-seen", "records its settings", run, settings=SETTINGS[:1]))
    result = run_experiment("toy-seen", overrides={"PG": "20", "tau_s": "0.2"})
    assert seen[registry.OVERRIDDEN_PARAMETERS] == ("PG",)
    assert result.settings == {"tau_s": 0.2}  # the marker is not a setting


def test_setting_may_not_use_the_reserved_overridden_parameters_name():
    with pytest.raises(ValueError, match="reserved"):
        register(Experiment("toy-reserved", "x", _first_order,
                            settings=(Setting(registry.OVERRIDDEN_PARAMETERS, "", "", "x",
                                              kind="str"),)))


def test_params_argument_accepts_a_parameter_set_object(toy):
    result = run_experiment("toy-lag", NOMINAL.replace(PG=3.0))
    assert result.parameters["PG"] == 3.0


def test_result_summary_is_strict_json_with_complex_pairs_and_nan_as_null(toy):
    summary = run_experiment("toy-lag").summary()
    assert set(summary) == {"experiment", "parameters", "settings", "metrics", "notes"}
    text = json.dumps(summary, allow_nan=False)
    back = json.loads(text)
    assert back["metrics"]["pole"] == [-10.0, 0.0]
    assert back["metrics"]["undefined_hz"] is None


def test_run_function_returning_another_type_is_a_type_error():
    register(Experiment("toy-bad", "returns a dict", lambda p, s: {"x": 1}))
    with pytest.raises(TypeError, match="not an ExperimentResult"):
        run_experiment("toy-bad")


def test_trace_columns_of_unequal_length_are_rejected():
    def run(params, settings):
        return ExperimentResult("x", traces={"bad": {"t_s": np.arange(3), "y": np.arange(2)}})

    register(Experiment("toy-ragged", "ragged trace", run))
    with pytest.raises(ValueError, match="unequal length"):
        run_experiment("toy-ragged")




# --------------------------------------------------------------------------- scoped registry


def test_a_scoped_registry_undoes_what_its_block_did_however_the_block_ends(toy):
    other = Experiment("toy-other", "another", _first_order, settings=SETTINGS)
    with pytest.raises(RuntimeError), scoped_registry(empty=False):
        assert experiments() == (toy,)  # empty=False: what was registered before
        register(other)
        unregister("toy-lag")
        assert experiments() == (other,)
        raise RuntimeError
    assert experiments() == (toy,)
    with scoped_registry():
        assert experiments() == ()
        register(other)
        with scoped_registry(empty=False):  # blocks nest
            unregister("toy-other")
            assert experiments() == ()
        assert experiments() == (other,)
    assert experiments() == (toy,) and get("toy-lag") is toy
