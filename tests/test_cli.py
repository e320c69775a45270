"""The ``hydroservo`` command line, on a toy experiment registered here."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from hydroservo.cli import app
from hydroservo.experiments.registry import Experiment, ExperimentResult, Setting, register
from hydroservo.plots.time import time_traces_plot

runner = CliRunner()


def _step(params, settings):
    """First-order step y = K (1 - exp(-t/tau)), K = PG/(1+PG); optional error trace."""
    tau = settings["tau_s"]
    t = np.linspace(0.0, settings["duration_s"], 41)
    y = params.PG / (1.0 + params.PG) * (1.0 - np.exp(-t / tau))
    traces = {"step": {"t_s": t, "y_rad": y}}
    if settings["two_traces"]:
        traces["error"] = {"t_s": t, "e_rad": 1.0 - y}
    return ExperimentResult(
        "cli-step",
        metrics={"final_rad": float(y[-1]), "poles": [complex(-1 / tau, 0.0), complex(-2, 3)],
                 "limit_psi": params.pressure_limit_psi},
        traces=traces, notes=["a toy first-order lag"])


def _plot(result):
    return [time_traces_plot(trace, title=name) for name, trace in result.traces.items()]


TOY = Experiment(
    "cli-step", "toy first-order step (tests only)", _step,
    settings=(Setting("tau_s", 0.05, "s", "time constant", low=1e-3),
     Setting("duration_s", 0.5, "s", "simulated time", low=0.0),
     Setting("two_traces", False, "", "also an error trace", kind="bool")),
    group="toy group", nullable_metrics=("limit_psi",), figures=_plot,
)


@pytest.fixture(autouse=True)
def toy_registry(experiment_registry, monkeypatch):
    """Only the toy experiment is registered while these tests run."""
    register(TOY)


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def run_json(*args):
    result = invoke("run", "cli-step", "--json", *args)
    assert result.exit_code == 0, result.stderr
    return json.loads(result.stdout)


def assert_input_error(result, *fragments):
    assert result.exit_code == 2, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr and "Traceback" not in result.stdout
    for fragment in fragments:
        assert fragment in result.stderr, result.stderr


# --------------------------------------------------------------------------- list, params


def test_help_mentions_units_and_examples():
    result = invoke("--help")
    assert result.exit_code == 0
    assert "unit" in result.stdout and "hydroservo run" in result.stdout
    run_help = invoke("run", "--help")
    assert run_help.exit_code == 0 and "--set" in run_help.stdout and "--json" in run_help.stdout


def test_list_shows_the_toy_with_description_and_list_name_its_group():
    result = invoke("list")
    assert result.exit_code == 0
    assert "cli-step" in result.stdout and "toy first-order step" in result.stdout
    detail = invoke("list", "cli-step")
    assert detail.exit_code == 0 and "toy group" in detail.stdout


def test_list_json_gives_names_groups_and_settings():
    result = invoke("list", "--json")
    data = json.loads(result.stdout)
    (exp,) = data["experiments"]
    assert exp["name"] == "cli-step" and exp["group"] == "toy group"
    assert [s["name"] for s in exp["settings"]] == ["tau_s", "duration_s", "two_traces"]


def test_list_name_shows_settings_with_units():
    result = invoke("list", "cli-step")
    assert result.exit_code == 0 and "tau_s" in result.stdout and "time constant" in result.stdout


def test_params_shows_values_units_and_derived_hydraulic_resonance():
    result = invoke("params", "nominal")
    assert result.exit_code == 0
    assert "inch**3/psi" in result.stdout and "wH" in result.stdout and "39.2887" in result.stdout


def test_params_json_has_values_units_and_derived_values():
    data = json.loads(invoke("params", "--json").stdout)
    assert data["name"] == "nominal"
    assert math.isclose(data["parameters"]["wH"], 39.29, rel_tol=1e-3)
    assert data["units"]["C"] == "inch**3/psi" and "zH" in data["descriptions"]


# --------------------------------------------------------------------------- run


def test_run_json_prints_one_object_with_the_documented_keys():
    data = run_json()
    assert set(data) == {"experiment", "parameters", "settings", "metrics", "notes"}
    assert data["experiment"] == "cli-step"
    assert data["parameters"]["name"] == "nominal"
    assert data["metrics"]["poles"] == [[-20.0, 0.0], [-2.0, 3.0]]
    assert data["notes"] == ["a toy first-order lag"]


def test_run_without_json_prints_a_metrics_table():
    result = invoke("run", "cli-step")
    assert result.exit_code == 0
    assert "final_rad" in result.stdout and "-2 + 3j" in result.stdout


def test_set_of_a_setting_changes_the_setting():
    data = run_json("--set", "tau_s=0.2", "--set", "duration_s=200 ms")
    assert data["settings"]["tau_s"] == 0.2
    assert math.isclose(data["settings"]["duration_s"], 0.2)
    assert data["metrics"]["poles"][0] == [-5.0, 0.0]


def test_set_of_a_parameter_changes_the_loop_gain():
    data = run_json("--set", "PG=20", "--set", "duration_s=5")
    assert data["parameters"]["PG"] == 20.0
    assert math.isclose(data["metrics"]["final_rad"], 20 / 21, rel_tol=1e-6)


def test_set_of_a_parameter_with_unit_is_converted_to_psi():
    data = run_json("--set", "pressure_limit_psi=8.3 MPa")
    assert math.isclose(data["metrics"]["limit_psi"], 1203.81, rel_tol=1e-4)


def test_set_none_clears_the_optional_pressure_limit():
    assert run_json("--set", "pressure_limit_psi=none")["metrics"]["limit_psi"] is None


def test_params_option_reads_a_toml_file(tmp_path):
    path = tmp_path / "rig.toml"
    path.write_text('base = "nominal"\nPG = 25\n', encoding="utf-8")
    data = run_json("--params", path)
    assert data["parameters"]["PG"] == 25.0 and data["parameters"]["name"] == "rig"


# --------------------------------------------------------------------------- bad input


def test_unknown_set_key_exits_2_naming_the_key_and_the_known_ones():
    assert_input_error(invoke("run", "cli-step", "--set", "taus=1"), "'taus'", "tau_s", "PG")


def test_parameter_with_wrong_unit_exits_2_naming_the_key():
    assert_input_error(invoke("run", "cli-step", "--set", "PG=3 psi"), "'PG'", "psi")


def test_negative_sensor_stiffness_exits_2_naming_the_key():
    assert_input_error(invoke("run", "cli-step", "--set", "KC=-1"), "'KC'", "must be >")


def test_setting_out_of_range_exits_2_naming_the_rule():
    assert_input_error(invoke("run", "cli-step", "--set", "tau_s=0"), "'tau_s'", ">= 0.001")


def test_set_without_equals_sign_exits_2_naming_the_argument():
    assert_input_error(invoke("run", "cli-step", "--set", "PG20"), "--set", "PG20")


def test_set_key_given_twice_exits_2():
    assert_input_error(invoke("run", "cli-step", "--set", "PG=1", "--set", "PG=2"),
                       "--set", "twice")


def test_unknown_experiment_exits_2_listing_the_known_ones():
    assert_input_error(invoke("run", "nope"), "'nope'", "cli-step")


def test_bad_line_in_params_file_exits_2_with_file_and_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('base = "nominal"\nPG = 20\nKC = "3 psi"\n', encoding="utf-8")
    assert_input_error(invoke("run", "cli-step", "--params", path), f"{path}:3", "'KC'")


def test_params_file_that_is_not_toml_exits_2(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("PG = = 3\n", encoding="utf-8")
    assert_input_error(invoke("params", path), "not valid TOML", "line 1")


def test_plot_with_unknown_suffix_exits_2_before_running(tmp_path):
    assert_input_error(invoke("run", "cli-step", "--plot", tmp_path / "x.gif"), ".png")
    assert not list(tmp_path.iterdir())


# --------------------------------------------------------------------------- output files


def test_plot_writes_a_png(tmp_path):
    out = tmp_path / "x.png"
    result = invoke("run", "cli-step", "--plot", out)
    assert result.exit_code == 0, result.stderr
    assert out.read_bytes().startswith(b"\x89PNG")
    assert [p.name for p in tmp_path.iterdir()] == ["x.png"]  # no temporary file left


def test_plot_with_two_figures_writes_numbered_files(tmp_path):
    result = invoke("run", "cli-step", "--set", "two_traces=true", "--plot", tmp_path / "x.svg")
    assert result.exit_code == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x-1.svg", "x-2.svg"]
    assert b"<svg" in (tmp_path / "x-1.svg").read_bytes()


def test_csv_writes_the_trace_with_time_first(tmp_path):
    out = tmp_path / "step.csv"
    assert invoke("run", "cli-step", "--csv", out).exit_code == 0
    frame = pd.read_csv(out)
    assert list(frame.columns) == ["t_s", "y_rad"] and len(frame) == 41


def test_parquet_with_two_traces_writes_one_file_per_trace(tmp_path):
    out = tmp_path / "run.parquet"
    result = invoke("run", "cli-step", "--set", "two_traces=yes", "--parquet", out,
                    "--json")
    assert result.exit_code == 0, result.stderr
    json.loads(result.stdout)  # file messages went to stderr, stdout is pure JSON
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run-error.parquet",
                                                          "run-step.parquet"]
    assert list(pd.read_parquet(tmp_path / "run-error.parquet").columns) == ["t_s", "e_rad"]
