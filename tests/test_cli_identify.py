"""``hydroservo identify``: a record in, estimates out; each bad input exits 2 naming the
column or parameter; the identified set is a file ``--params`` reads back."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from hydroservo.analysis import identify as idf
from hydroservo.analysis import records
from hydroservo.catalog import NOMINAL, load_parameters
from hydroservo.cli import app
from hydroservo.files import write_trace

runner = CliRunner()
TRUTH = idf.apply_free(NOMINAL, {"wH": 44.0, "zH": 0.58, "KH": 2.1})


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """A valve-current pulse into TRUTH's plant, the tachometer with 1 % noise."""
    n = 300
    t = np.arange(n) * 1e-3
    i = np.zeros(n)
    i[1:4] = 15.0
    blank = {"t_s": t, "i_mA": i, "tach_rad_s": np.zeros(n)}
    rec = records.record_from_columns(blank, ["i_mA"], ["tach_rad_s"])
    y = idf.simulate_record([TRUTH], rec)[0][0, 0]
    y = y + np.random.default_rng(8).normal(0.0, 0.01 * np.max(np.abs(y)), n)
    path = tmp_path_factory.mktemp("rec") / "impulse.csv"
    write_trace(path, {"t_s": t, "i_mA": i, "tach_rad_s": y})
    return path


def run(*args):
    return runner.invoke(app, ["identify", *map(str, args)])


def test_identify_json_holds_estimates_within_their_intervals(record):
    res = run(record, "--input", "i_mA", "--output", "tach_rad_s", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert set(out) == {"estimates", "fit", "parameters"}
    for name in ("wH", "zH", "KH"):
        est = out["estimates"][name]
        assert est["ci95"][0] <= getattr(TRUTH, name) <= est["ci95"][1], name
    assert out["estimates"]["wH"]["unit"] == "rad/s"
    fit = out["fit"]
    assert set(fit["residual_rms"]) == {"tach_rad_s"} and fit["converged"]
    assert fit["nfev"] > 0 and fit["condition"] >= 1.0
    assert fit["correlation"]["wH"]["wH"] == pytest.approx(1.0)
    # The residual test of the one output: the right structure, white.
    test = fit["residuals"]["tach_rad_s"]
    assert test["white"] is True and fit["adequate"] is True
    assert test["max_autocorrelation"] <= test["bound"]
    assert test["max_cross_correlation"] <= test["bound"] and test["lags"] == 25
    assert set(fit["intervals"]) == {"ci95", "ci95_sandwich"}
    assert len(out["estimates"]["zH"]["ci95_sandwich"]) == 2


def test_identify_table_and_out_dir_round_trip(record, tmp_path):
    out = tmp_path / "fit"
    res = run(record, "-i", "i_mA", "-y", "tach_rad_s", "--free", "zH", "--out", out)
    assert res.exit_code == 0, res.output
    assert "zH" in res.stdout and "residual RMS tach_rad_s" in res.stdout
    assert all(len(line) <= 80 for line in res.stdout.splitlines())
    for name in ("identified.toml", "fit.png", "fit.svg", "residuals.png", "residuals.svg"):
        assert (out / name).stat().st_size > 0
    back = load_parameters(out / "identified.toml")
    assert back.wH == pytest.approx(NOMINAL.wH) and back.zH != pytest.approx(NOMINAL.zH)
    again = runner.invoke(app, ["params", str(out / "identified.toml"), "--json"])
    assert again.exit_code == 0, again.output


def _bad_record(tmp_path, change):
    frame = {"t_s": [0.0, 1e-3, 2e-3, 3e-3, 4e-3], "i_mA": [0.0, 5.0, 0.0, 0.0, 0.0],
             "tach_rad_s": [0.0, 0.0, 0.1, 0.2, 0.1]}
    change(frame)
    path = tmp_path / "bad.csv"
    pd.DataFrame(frame).to_csv(path, index=False)
    return path


@pytest.mark.parametrize("change, args, words", [
    (lambda f: f["t_s"].__setitem__(2, np.nan), (), ["'t_s'", "row 3"]),
    (lambda f: f["t_s"].__setitem__(2, 0.5e-3), (), ["'t_s'", "increase"]),
    (lambda f: None, ("--output", "th_rad"), ["'th_rad'", "no such column"]),
    (lambda f: f.update(tach_psi=f.pop("tach_rad_s")), ("--output", "tach_psi"),
     ["'tach_psi'", "does not convert"]),
    (lambda f: None, ("--free", "wH,zH,KH,wV,zV"), ["5 samples for 5 free parameters"]),
    (lambda f: None, ("--free", "zHH"), ["'zHH'", "no such parameter"]),
    (lambda f: None, ("--input", "thc_rad"), ["'thc_rad'", "no such column"]),
    (lambda f: None, ("--input", "tach_rad_s"), ["'tach_rad_s'", "not an input"]),
])
def test_bad_input_exits_2_naming_the_column_or_parameter(tmp_path, change, args, words):
    path = _bad_record(tmp_path, change)
    options = {"--input": "i_mA", "--output": "tach_rad_s", "--free": "zH"}
    for flag, value in zip(args[::2], args[1::2], strict=True):
        options[flag] = value
    res = run(path, *[x for kv in options.items() for x in kv])
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    for word in words:
        assert word in res.stderr, (word, res.stderr)


def test_a_missing_record_and_an_unreadable_one_exit_2(tmp_path):
    res = run(tmp_path / "none.csv", "-i", "i_mA", "-y", "tach_rad_s")
    assert res.exit_code == 2 and "no such file" in res.stderr
    bad = tmp_path / "text.parquet"
    bad.write_text("not parquet")
    res = run(bad, "-i", "i_mA", "-y", "tach_rad_s")
    assert res.exit_code == 2 and "cannot read it as parquet" in res.stderr


def test_non_convergence_exits_2_with_the_last_cost(record):
    res = run(record, "-i", "i_mA", "-y", "tach_rad_s", "--max-iterations", "1")
    assert res.exit_code == 2
    assert "did not converge" in res.stderr and "last cost" in res.stderr
    assert res.stdout == ""


def test_parameters_that_trade_off_exit_2_naming_them(record):
    res = run(record, "-i", "i_mA", "-y", "tach_rad_s", "--free", "KS,D,I")
    assert res.exit_code == 2
    assert "trade off" in res.stderr and "KS" in res.stderr


def test_identify_on_the_nonlinear_plant_with_set_and_a_nonlinear_free_parameter(tmp_path):
    base = NOMINAL.replace(plant="nonlinear")
    truth = base.replace(clearance_ratio=1.3)
    n = 300
    t = np.arange(n) * 1e-3
    i = np.zeros(n)
    i[1:4] = 15.0
    rec = records.record_from_columns({"t_s": t, "i_mA": i, "tach_rad_s": np.zeros(n)},
                                  ["i_mA"], ["tach_rad_s"])
    y = idf.simulate_record([truth], rec)[0][0, 0]
    y = y + np.random.default_rng(2).normal(0.0, 0.01 * np.max(np.abs(y)), n)
    path = tmp_path / "nl.csv"
    write_trace(path, {"t_s": t, "i_mA": i, "tach_rad_s": y})
    res = run(path, "-i", "i_mA", "-y", "tach_rad_s", "--set", "plant=nonlinear",
              "--free", "clearance_ratio", "--out", tmp_path / "fit", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    lo, hi = out["estimates"]["clearance_ratio"]["ci95"]
    assert lo <= truth.clearance_ratio <= hi
    assert out["fit"]["plant"] == "nonlinear" and out["parameters"]["plant"] == "nonlinear"
    back = load_parameters(tmp_path / "fit" / "identified.toml")
    assert back.plant == "nonlinear"
    assert back.clearance_ratio == out["estimates"]["clearance_ratio"]["value"]


# --------------------------------------------------------------------------- model checks

@pytest.fixture(scope="module")
def step_records(tmp_path_factory):
    """The issue's record, a 0.05 rad step on the nominal nonlinear servo with 2e-5 rad of
    noise, and the same step at 0.001 rad (where the plants agree)."""
    folder = tmp_path_factory.mktemp("steps")
    n = 300
    t = np.arange(n) * 1e-3
    paths = {}
    for name, amplitude in (("step", 0.05), ("small", 0.001)):
        thc = np.where(np.arange(n) >= 10, amplitude, 0.0)
        rec = records.record_from_columns({"t_s": t, "thc_rad": thc, "th_rad": np.zeros(n)},
                                          ["thc_rad"], ["th_rad"])
        y = idf.simulate_record([NOMINAL.replace(plant="nonlinear")], rec)[0][0, 0]
        y = y + np.random.default_rng(0).normal(0.0, 2e-5, n)
        paths[name] = folder / f"{name}.csv"
        write_trace(paths[name], {"t_s": t, "thc_rad": thc, "th_rad": y})
    return paths


def test_a_fit_of_the_wrong_plant_says_so_first(step_records):
    res = run(step_records["step"], "-i", "thc_rad", "-y", "th_rad", "--free", "wH,zH")
    assert res.exit_code == 0, res.output
    flat = " ".join(res.stdout.split())
    assert flat.startswith("The model does not explain the record: the intervals below "
                           "assume it does.")
    assert "residuals of th_rad: NOT white" in flat and "sandwich" in flat
    assert all(len(line) <= 80 for line in res.stdout.splitlines())


def test_compare_prefers_the_plant_that_made_the_record(step_records):
    args = (step_records["step"], "-i", "thc_rad", "-y", "th_rad", "--free", "wH,zH",
            "--compare", "plant=linear,plant=nonlinear")
    res = run(*args, "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["preferred"] == "plant=nonlinear" and out["criterion"] == "BIC"
    rows = {r["structure"]: r for r in out["comparison"]}
    assert list(rows) == ["plant=linear", "plant=nonlinear"]
    assert rows["plant=nonlinear"]["fit"]["adequate"] is True
    assert rows["plant=linear"]["fit"]["adequate"] is False
    assert rows["plant=nonlinear"]["delta_bic"] == 0.0 < rows["plant=linear"]["delta_bic"]
    assert rows["plant=linear"]["fit"]["plant"] == "linear"
    table = run(*args)
    assert table.exit_code == 0, table.output
    assert "preferred (*): plant=nonlinear" in " ".join(table.stdout.split())
    assert all(len(line) <= 80 for line in table.stdout.splitlines())


@pytest.mark.parametrize("compare, words", [
    ("plant=nonlinear", ["1 structure", "at least two"]),
    ("plant=linear,plant=linear", ["the same structure"]),
    ("Tc=0,Tc=0 lbf*in", ["the same structure"]),
    ("plant", ["'plant'", "key=value"]),
    ("plant=linear,plant=bogus", ["'plant'", "'bogus'"]),
    # the linear plant has no supply pressure: the record cannot tell these apart
    ("Ps=1000,Ps=1100", ["cannot separate Ps=1000 and Ps=1100", "simulate it the same"]),
])
def test_compare_bad_input_exits_2_with_what_and_why(step_records, compare, words):
    res = run(step_records["step"], "-i", "thc_rad", "-y", "th_rad", "--free", "wH,zH",
              "--compare", compare)
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output and res.stdout == ""
    for word in words:
        assert word in res.stderr, (word, res.stderr)


def test_structures_the_record_cannot_separate_exit_2(step_records):
    res = run(step_records["small"], "-i", "thc_rad", "-y", "th_rad", "--free", "wH,zH",
              "--compare", "plant=linear,plant=nonlinear")
    assert res.exit_code == 2, res.output
    assert "cannot separate plant=linear and plant=nonlinear" in res.stderr
    assert "BIC differ by" in res.stderr and res.stdout == ""


def test_a_record_too_short_for_the_lags_exits_2(record):
    res = run(record, "-i", "i_mA", "-y", "tach_rad_s", "--free", "zH", "--lags", "100")
    assert res.exit_code == 2, res.output
    assert "'lags'" in res.stderr and "300 samples is too short" in res.stderr
    assert "400" in res.stderr
