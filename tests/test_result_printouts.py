"""What ``run`` and ``sweep`` print: a result's heading, settings, tables and notes; a
sweep's cases, failures by message, yes/no counts and head."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hydroservo.experiments.registry import ExperimentResult
from hydroservo.result_printouts import print_result, print_sweep_summary


@pytest.fixture(autouse=True)
def _eighty_columns(monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")


def test_a_result_prints_its_heading_settings_metrics_and_notes(capsys):
    result = ExperimentResult("toy-printout", parameters={"name": "nominal"},
                              settings={"PG": 20.0, "duration_s": 0.5},
                              metrics={"peak_force_lb": 12.5, "settled": True},
                              notes=["a note"])
    print_result(result)
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "toy-printout (parameters: nominal)"
    assert lines[1] == "settings: PG=20, duration_s=0.5"
    assert lines[-1] == "note: a note"
    text = "\n".join(lines)
    assert "│ peak_force_lb │  12.5 │   lb │" in text and "│ settled       │   yes │" in text
    assert max(map(len, lines)) <= 80


def test_settings_left_to_the_parameters_are_counted_not_listed(capsys):
    result = ExperimentResult("toy-printout", parameters={"name": "popeye"},
                              settings={"arm": "popeye", "upper_arm_in": None,
                                        "forearm_in": None, "zeta": 0.75})
    print_result(result)
    lines = capsys.readouterr().out.splitlines()
    assert lines[1] == "settings: arm=popeye, zeta=0.75 (2 more from the parameters)"


def test_a_sweep_summary_counts_cases_failures_and_flags(capsys):
    errors = np.array([None, "unstable: the loop has a pole at +3 rad/s", None,
                       "unstable: the loop has a pole at +3 rad/s"], dtype=object)
    table = {"rate": np.array([0.01, 0.01, 0.02, 0.02]), "FG": np.array([1.0, 2.0, 1.0, 2.0]),
             "peak_force_lb": np.array([1.5, np.nan, 2.5, np.nan]),
             "limit_cycle": np.array([True, False, False, True]), "error": errors}
    print_sweep_summary(table, ["rate=0.01,0.02", " FG = 1,2"], Path("out/m.csv"))
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "4 cases over rate, FG; 2 failed"
    assert lines[1] == "  2 x unstable: the loop has a pole at +3 rad/s"
    assert lines[2] == "  limit_cycle: 2 yes, 2 no"
    assert lines[3].startswith("first 4 of 4 cases")
    head = "\n".join(lines[4:])
    for column in ("rate", "FG", "peak_force_lb", "limit_cycle"):
        assert column in head
    assert "error" not in head
    assert lines[-1] == "the whole table (4 rows, 5 columns): out/m.csv"


def test_a_long_failure_is_cut_at_its_first_clause_and_no_out_says_how_to_get_it(capsys):
    message = "simulation diverged: " + "the state left its range " * 5
    table = {"a": np.arange(3), "error": np.array([message, message, np.nan], dtype=object)}
    print_sweep_summary(table, ["a=0:2:3"], None)
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "3 cases over a; 2 failed"
    assert lines[1] == "  2 x simulation diverged"
    assert lines[-1] == "the whole table: --out FILE.parquet|.csv, or --json"


def test_an_object_column_of_bools_with_gaps_is_a_flag(capsys):
    table = {"k": np.array([1, 2, 3]),
             "hunts": np.array([True, None, False], dtype=object),
             "label": np.array(["x", "y", "z"], dtype=object)}
    print_sweep_summary(table, ["k=1,2,3"], None)
    lines = capsys.readouterr().out.splitlines()
    assert "  hunts: 1 yes, 1 no" in lines
    assert not any(line.startswith("  label:") for line in lines)
