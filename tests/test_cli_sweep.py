"""The sweep command: a table of metrics over a grid, input errors exit 2."""

import json

import pandas as pd
from typer.testing import CliRunner

from hydroservo.cli import app


def test_sweep_writes_one_row_per_case_with_the_grid_columns(tmp_path):
    out = tmp_path / "fg.parquet"
    res = CliRunner().invoke(app, ["sweep", "collision-accommodation", "--grid",
                                   "FG=0.005,0.01", "--grid", "rate=0.1:0.2:2", "--set",
                                   "duration_s=0.4", "--out", str(out), "--no-progress"])
    assert res.exit_code == 0, res.stderr
    table = pd.read_parquet(out)
    assert len(table) == 4
    assert list(table["FG"]) == [0.005, 0.005, 0.01, 0.01]  # the last key varies fastest
    assert {"peak_force_lb", "final_force_lb"} <= set(table.columns)


def test_sweep_json_matches_single_runs():
    runner = CliRunner()
    res = runner.invoke(app, ["sweep", "load-steady", "--grid", "load_lb=10,20", "--json",
                              "--no-progress"])
    rows = json.loads(res.stdout)
    single = json.loads(runner.invoke(app, ["run", "load-steady", "--set", "load_lb=20",
                                            "--json"]).stdout)
    assert rows[1]["rate_rad_s"] == single["metrics"]["rate_rad_s"]


def test_sweep_bad_grid_names_the_argument():
    res = CliRunner().invoke(app, ["sweep", "load-steady", "--grid", "load_lb=1:2"])
    assert res.exit_code == 2 and "--grid" in res.stderr
