"""Lists of records as tables a person reads: split by a field, keyed, units in the
headings, a repeated explanation said once; and printed within 80 columns."""

from __future__ import annotations

import re

import pytest
from typer.testing import CliRunner

from hydroservo.cli import app
from hydroservo.experiments import registry
from hydroservo.experiments.layout import Records, TableLayout
from hydroservo.experiments.registry import Experiment, ExperimentResult, register
from hydroservo.tables import format_cell, result_tables

WHY = " (a chamber pressure fell below vacuum, the return less one atmosphere)"
ROWS = [
    {"run": run, "case": case, "verdict": verdict, "flag": flag, "peak_force_lb": force,
     "time_to_safe_s": time, "peak_pressure_psi": 10.0 * force}
    for run in ("first", "second")
    for case, verdict, flag, force, time in (
        ("alpha", "leaves the range at t = 0.213 s: cavitation" + WHY, True, 1.5, None),
        ("beta", "leaves the range at t = 0.218 s: cavitation" + WHY, False, 2.5, 0.25),
        ("gamma", "within the supply", True, 3.5, 0.5))]
LAYOUT = Records(by=("run",), keys=("case", "flag"), labels={"run": {"first": "the first"}},
                 headings={"peak_pressure_psi": ("peak |dP|", "psi")}, wrap=("verdict",))


@pytest.fixture
def laid_out():
    return result_tables(ExperimentResult("toy-records", metrics={"rows": ROWS}),
                         TableLayout(records={"rows": LAYOUT}))


def test_records_split_into_one_table_per_value_of_the_by_field(laid_out):
    assert [t.title.split(";")[0] for t in laid_out] == ["the first", "run second"]
    for table in laid_out:
        assert len(table.rows) == 3
        assert "run" not in table.columns


def test_the_key_fields_come_first_and_are_never_verdicts(laid_out):
    for table in laid_out:
        assert table.columns[:2] == ["case", "flag"] and table.keys == 2
        assert table.verdicts == set()  # "flag" is bool, but it names the row
        assert table.columns[table.keys:] == ["verdict", "peak force", "time to safe",
                                              "peak |dP|"]


def test_headings_carry_the_unit_of_the_field(laid_out):
    units = dict(zip(laid_out[0].columns, laid_out[0].units, strict=True))
    assert units["peak force"] == "lb" and units["time to safe"] == "s"
    assert units["peak |dP|"] == "psi"


def test_every_value_of_every_record_is_in_its_cell(laid_out):
    for table, run in zip(laid_out, ("first", "second"), strict=True):
        rows = [r for r in ROWS if r["run"] == run]
        for row, cells in zip(rows, table.rows, strict=True):
            assert cells[0] == row["case"] and cells[1] == format_cell(row["flag"])
            assert cells[3] == format_cell(row["peak_force_lb"])
            assert cells[4] == format_cell(row["time_to_safe_s"], "time_to_safe_s")
            assert row["verdict"].startswith(cells[2])


def test_an_explanation_repeated_in_a_text_column_is_said_once_in_the_title(laid_out):
    table = laid_out[0]
    assert table.title == "the first; cavitation: " + WHY[2:-1]
    assert [r[2] for r in table.rows] == ["leaves the range at t = 0.213 s: cavitation",
                                          "leaves the range at t = 0.218 s: cavitation",
                                          "within the supply"]
    assert table.wrap == {2}


def test_a_short_tag_in_parentheses_stays_in_its_cells():
    rows = [{"joint": j, "rule": "breakaway of the pair (thesis)"} for j in ("a", "b")]
    layout = Records(keys=("joint",), wrap=("rule",))
    (table,) = result_tables(ExperimentResult("toy-tags", metrics={"rows": rows}),
                             TableLayout(records={"rows": layout}))
    assert table.title == "rows"
    assert [r[1] for r in table.rows] == ["breakaway of the pair (thesis)"] * 2


def test_a_missing_time_reads_never_unless_the_layout_says_the_run_gave_no_numbers():
    result = ExperimentResult("toy-records", metrics={"rows": ROWS})
    assert result_tables(result, TableLayout(records={"rows": LAYOUT}))[0].rows[0][4] == "never"
    gave_none = Records(by=LAYOUT.by, keys=LAYOUT.keys, never=False)
    assert result_tables(result, TableLayout(records={"rows": gave_none}))[0].rows[0][4] == "—"


def test_records_without_a_layout_stay_one_table_of_their_fields_in_order():
    (table,) = result_tables(ExperimentResult("no-layout", metrics={"rows": ROWS}))
    assert table.title == "rows" and table.keys == 1
    assert table.columns == ["run", "case", "verdict", "flag", "peak force", "time to safe",
                             "peak pressure"]
    assert len(table.rows) == len(ROWS) and table.verdicts == {3}
    assert table.rows[0][2] == ROWS[0]["verdict"]


@pytest.fixture
def toy_cli(experiment_registry):
    register(Experiment("toy-records", "records (tests only)",
                        lambda p, s: ExperimentResult("toy-records", metrics={"rows": ROWS}),
                        table=TableLayout(records={"rows": LAYOUT})))


def test_the_command_line_prints_the_tables_within_80_columns_with_units(toy_cli):
    got = CliRunner().invoke(app, ["run", "toy-records"], env={"COLUMNS": "80"})
    assert got.exit_code == 0, got.output
    assert max(map(len, got.output.splitlines())) <= 80
    for unit in ("[lb]", "[s]", "[psi]"):  # rich must not read a unit as a style
        assert unit in got.output
    assert got.output.count("cavitation:") == 2  # once per table, in its title
    assert "0.218 s:" in got.output and "within the supply" in got.output  # wrapped, whole


def test_a_label_naming_a_parameter_the_result_lacks_reads_without_its_value():
    layout = TableLayout(records={"rows": Records(
        by=("limit",), keys=("case",),
        labels={"limit": {True: "with the {relief_psi} psi limit"}})})
    rows = [{"limit": True, "case": "a", "peak_force_lb": 1.0}]
    given = result_tables(ExperimentResult("toy-records", metrics={"rows": rows},
                                           parameters={"relief_psi": 900.0}), layout)
    bare = result_tables(ExperimentResult("toy-records", metrics={"rows": rows}), layout)
    assert "with the 900 psi limit" in given[-1].title
    assert "with the limit" in bare[-1].title


def _safety_result(**metrics) -> ExperimentResult:
    names = [f"{f}_{lim}_{g}" for f in ("frozen", "lost") for lim in ("limit", "nolimit")
             for g in ("fg1", "nofg1")]
    runs = {f"{n}_{k}": v for n in names for k, v in (("peak_force_lb", 1.0),
                                                      ("below_safety_load", True))}
    return ExperimentResult("collision-safety", metrics={**metrics, **runs},
                            traces={n: {} for n in names})


def test_the_collision_safety_table_names_the_pressure_limit_it_ran_with():
    cells = [c for t in result_tables(_safety_result(relief_psi=900.0)) for r in t.rows
             for c in r]
    assert cells.count("900 psi") == 4 and not any("1200" in c for c in cells)
    bare = [c for t in result_tables(_safety_result()) for r in t.rows for c in r]
    assert bare.count("limit") == 4  # a result without the value: the scenario's name


def test_no_description_names_a_pressure_that_a_parameter_sets():
    assert not [e.name for e in registry.experiments() if re.search(r"\d psi", e.description)]


def test_a_yes_no_field_the_layout_calls_a_fact_is_not_a_verdict():
    result = ExperimentResult("toy-records", metrics={"rows": ROWS})
    verdicts = result_tables(result, TableLayout(records={"rows": Records(keys=("case",))}))
    facts = result_tables(result, TableLayout(records={"rows": Records(
        keys=("case",), facts=("flag",))}))
    flag = verdicts[0].columns.index("flag")
    assert flag in verdicts[0].verdicts and facts[0].verdicts == set()
