"""fault-campaign: every fault, protected and not, as one batch; the verdicts follow the
definition of safe; protection ends every fault safe; a lost reading needs the limit."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from hydroservo.analysis.faults import CAMPAIGN_FAULTS, campaign_cases, fault_outcome
from hydroservo.cli import app
from hydroservo.errors import SettingError, UnstableDesignError
from hydroservo.experiments import get, run_experiment
from hydroservo.files import to_jsonable
from hydroservo.tables import result_tables


@pytest.fixture(scope="module")
def campaign():
    return run_experiment("fault-campaign")


def test_every_fault_meets_both_situations_with_and_without_protection(campaign):
    rows = campaign.metrics["rows"]
    assert len(rows) == len(campaign_cases())
    seen = {(r["fault"], r["situation"], r["protected"], r["pressure_limit"]) for r in rows}
    assert len(seen) == len(rows)
    for fault in CAMPAIGN_FAULTS:
        situations = ("contact",) if fault == "barrier breaks away" else ("contact",
                                                                         "free motion")
        for s in situations:
            for prot in (True, False):
                assert (fault, s, prot, True) in seen and (fault, s, prot, False) in seen


def test_with_protection_every_fault_ends_safe(campaign):
    protected = [r for r in campaign.metrics["rows"] if r["protected"]]
    assert protected and all(r["safe"] for r in protected), [
        (r["fault"], r["situation"]) for r in protected if not r["safe"]]
    rating = campaign.metrics["sensor_rating_lb"]
    assert all(r["peak_force_lb"] < rating and r["time_to_safe_s"] is not None
               for r in protected)


def test_a_lost_force_reading_is_unsafe_without_the_pressure_limit(campaign):
    rows = campaign.metrics["rows"]
    rating = campaign.metrics["sensor_rating_lb"]
    for fault in ("A/D zero", "broken wire"):
        bare = {(r["situation"], r["pressure_limit"]): r for r in rows
                if r["fault"] == fault and not r["protected"]}
        assert not bare["contact", False]["safe"]
        assert bare["contact", False]["peak_force_lb"] >= rating
        assert bare["contact", False]["time_to_safe_s"] is None
        # With the limit the force stops where the limited pressure holds it: safe.
        assert bare["contact", True]["safe"]


def test_verdicts_follow_the_definition(campaign):
    rating = campaign.metrics["sensor_rating_lb"]
    for r in campaign.metrics["rows"]:
        if r["safe"]:
            assert r["peak_force_lb"] < rating and r["time_to_safe_s"] is not None
        assert (r["time_to_safe_s"] is None) == ("moving on" in r["final_state"]
                                                 or "over rating" in r["final_state"])


def test_json_rows_carry_the_promised_keys(campaign):
    text = json.dumps(to_jsonable(campaign.summary()), allow_nan=False)
    rows = json.loads(text)["metrics"]["rows"]
    for row in rows:
        assert {"fault", "protected", "peak_force_lb", "time_to_safe_s", "safe"} <= set(row)
    assert any(row["time_to_safe_s"] is None for row in rows)
    assert "rows" in get("fault-campaign").nullable_metrics


def test_tables_are_one_per_situation_and_pressure_limit_keyed_by_fault_and_protection(
        campaign):
    got = result_tables(campaign)[1:]
    rows = campaign.metrics["rows"]
    assert len(got) == len({(r["situation"], r["pressure_limit"]) for r in rows}) == 4
    assert sum(len(t.rows) for t in got) == len(rows)
    for table in got:
        assert table.codes[:2] == ["fault", "protected"] and table.keys == 2
        units = dict(zip(table.codes, table.units, strict=True))  # headed in words
        assert units["peak_force_lb"] == "lb" and units["time_to_safe_s"] == "s"
        assert units["peak_pressure_psi"] == "psi"


def test_a_table_with_the_pressure_limit_names_its_value(campaign):
    limit = campaign.parameters["pressure_limit_psi"]
    titles = [t.title for t in result_tables(campaign)[1:]]
    with_limit = [t for t in titles if "with the" in t]
    assert with_limit and all(f"with the {limit:g} psi pressure limit" in t
                              for t in with_limit)
    assert all("psi" not in t for t in titles if t not in with_limit)


@pytest.fixture(scope="module")
def printed():
    got = CliRunner().invoke(app, ["run", "fault-campaign"], env={"COLUMNS": "80"})
    assert got.exit_code == 0, got.output
    return got.output


def test_the_command_line_table_fits_80_columns_with_units_in_its_headings(printed):
    assert max(map(len, printed.splitlines())) <= 80
    assert all(unit in printed for unit in ("[lb]", "[psi]", "[s]"))
    assert printed.count("┏") == 5  # the metrics, and one table per condition


def test_a_final_state_breaks_only_after_its_commas_at_80_columns(campaign, printed):
    # the final-state column's cells, line by line ("moving away, over rating" in 11
    # columns broke inside "moving away")
    cells = [line.split("│")[-3].strip() for line in printed.splitlines()
             if line.count("│") == 8]
    states = {r["final_state"] for r in campaign.metrics["rows"]}
    phrases = {p for s in states for p in s.split(", ")}
    assert "moving away, over rating" in states and "moving on, over rating" in states
    for cell in filter(None, cells):
        assert cell.rstrip(",") in phrases or cell in states, cell


def test_a_figure_trace_per_dangerous_fault(campaign):
    dangerous = [r for r in campaign.metrics["rows"] if not r["protected"] and not r["safe"]]
    assert len(campaign.traces) == len(dangerous) > 0
    for trace in campaign.traces.values():
        assert len({len(v) for v in trace.values()}) == 1


def test_outcome_of_made_up_traces():
    t = np.arange(6) * 0.1
    force = np.array([1.0, 1.0, 200.0, 50.0, 5.0, 5.0])
    rate = np.array([0.0, 0.0, 0.2, -0.1, 0.0, 0.0])
    out = fault_outcome(t, force, rate, np.zeros(6), 0.1, 110.0, 0.005)
    assert out["peak_force_lb"] == 200.0 and not out["safe"]
    assert out["time_to_safe_s"] == pytest.approx(0.2)  # from 0.3 s on, every record is safe
    assert out["final_state"] == "at rest, in contact"
    ok = fault_outcome(t, np.ones(6), -np.ones(6), np.zeros(6), 0.0, 110.0, 0.005)
    assert ok["safe"] and ok["time_to_safe_s"] == 0.0 and ok["final_state"].startswith(
        "moving away")
    never = fault_outcome(t, np.ones(6), np.ones(6), np.zeros(6), 0.0, 110.0, 0.005)
    assert never["time_to_safe_s"] is None and not never["safe"]


def test_refusals():
    with pytest.raises(SettingError, match="in contact"):
        run_experiment("fault-campaign", None, {"contact_fault_s": "0.05"})
    with pytest.raises(SettingError, match="pressure_limit_psi"):
        run_experiment("fault-campaign", None, {"pressure_limit_psi": "none"})
    with pytest.raises(Exception, match="update_hz"):
        run_experiment("fault-campaign", None, {"software_update_hz": "2000"})


def test_unstable_software_loops_are_refused():
    with pytest.raises(UnstableDesignError, match="spectral radius"):
        run_experiment("fault-campaign", None, {"TG": "400"})
