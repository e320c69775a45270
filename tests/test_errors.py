"""The errors (hydroservo.errors): what a message carries, how the classes nest, the hint."""

import pytest

from hydroservo import errors as e


def test_a_parameter_error_names_the_source_key_value_and_rule():
    err = e.ParameterError("zH", -0.5, "must be >= 0", "my.toml:4")
    assert (err.key, err.value, err.rule, err.source) == ("zH", -0.5, "must be >= 0", "my.toml:4")
    assert str(err) == "my.toml:4: parameter 'zH' = -0.5: must be >= 0"
    assert str(e.ParameterError("zH", "x", "rule")) == "parameter 'zH' = 'x': rule"


@pytest.mark.parametrize("cls", [
    e.ParameterError, e.SettingError, e.InterfaceError, e.UnstableDesignError, e.DesignError,
    e.SimulationDivergedError, e.ResultError, e.PhysicalRangeError, e.LimitError,
    e.VacuousResultError,
])
def test_every_error_is_one_the_command_line_reports_as_a_message(cls):
    # the CLI catches HydroservoError; a ValueError for the Python API
    assert issubclass(cls, e.HydroservoError) and issubclass(cls, ValueError)


def test_the_errors_that_are_two_kinds_are_caught_as_either():
    assert issubclass(e.InterfaceError, e.ParameterError)
    assert issubclass(e.InterfaceError, e.SettingError)
    assert issubclass(e.VacuousResultError, e.ResultError)
    assert issubclass(e.VacuousResultError, e.SettingError)
    assert issubclass(e.PhysicalRangeError, e.ResultError)
    with pytest.raises(e.SettingError):
        raise e.InterfaceError("shftp", 18, "must be from 0 to 17", "interface")


def test_did_you_mean_offers_the_close_names_else_nothing():
    known = ["gross-step", "gross-design", "gross-frequency", "touch"]
    assert e.did_you_mean("gross-stepp", known).startswith("; did you mean 'gross-step'")
    assert "'gross-design'" in e.did_you_mean("gross-desing", known)
    assert e.did_you_mean("TOUCH", ["touch", "abc"]) == "; did you mean 'touch'?"
    assert e.did_you_mean("zzz", known) == ""
    several = e.did_you_mean("gross", ["gross1", "gross2", "touch"])
    assert "'gross1'" in several and "'gross2'" in several and " or " in several
    assert "touch" not in several
