"""The nonlinear plant's experiments: identities and physics, not numbers from the thesis."""

from __future__ import annotations

import math

import numpy as np
import pytest
from typer.testing import CliRunner

from hydroservo.analysis import nonlinear as nl
from hydroservo.catalog import load_parameters
from hydroservo.cli import app
from hydroservo.comparison import side_by_side
from hydroservo.computer.scaling import CALIBRATION_RUNS
from hydroservo.design import rules
from hydroservo.experiments import ExperimentResult, figures_for, run_experiment
from hydroservo.model.physics import physics_coefficients
from hydroservo.params import ATMOSPHERE_PSI
from hydroservo.report import build_report
from hydroservo.tables import result_tables

F_HZ = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 12.0, 20.0])


@pytest.fixture(scope="module")
def gains():
    return rules.gross_design(load_parameters("nominal")).params


def test_vanishing_amplitude_bandwidth_tends_to_the_linear_one(gains):
    r = nl.amplitude_response(gains, [1e-4, 1e-2], F_HZ, progress=False)
    lin = r["linear_metrics"]
    small, larger = r["metrics"]
    err_small = abs(small["bandwidth_hz"] / lin["bandwidth_hz"] - 1)
    err_large = abs(larger["bandwidth_hz"] / lin["bandwidth_hz"] - 1)
    assert err_small < 5e-3 and err_small < err_large
    assert abs(small["phase90_hz"] / lin["phase90_hz"] - 1) < 5e-3


def test_a_run_that_leaves_the_physical_range_gives_no_numbers(gains):
    # Cavitation and over-pressure are integrated through; a vane driven through its stops
    # (here at 0.3 rad, commanded 1 rad) still leaves the range.
    r = nl.amplitude_response(gains.replace(vane_stop_rad=0.3), [1.0],
                              np.array([2.0, 4.0, 8.0, 16.0]), progress=False)
    assert "stop was overrun" in r["failure"][0]
    assert math.isnan(r["metrics"][0]["bandwidth_hz"])
    assert np.all(np.isnan(r["gain"][0]))


def test_wear_clearance_is_the_cube_root_of_the_zH_ratio():
    nom, worn = load_parameters("nominal"), load_parameters("worn-as-read")
    c = nl.wear_clearance_ratio(nom, worn)
    assert c**3 == pytest.approx(worn.zH / nom.zH)


def test_each_effect_changes_only_its_own_parameters():
    p = load_parameters("nominal")
    for effect in nl.EFFECTS:
        q, plant = nl.effect_params(p, effect, 1.2)
        assert plant == ("linear" if effect.name == "linear" else "nonlinear")
        changed = {k for k, v in q.to_dict().items() if p.to_dict().get(k) != v}
        allowed = {"V0", "clearance_ratio", "Tc", "Ts", "relief_crack_psi", "beta", "zH",
                   "RL", "wH", "KH", "backlash_rad", "air_fraction"}
        assert changed <= allowed, (effect.name, changed)


def test_the_chambers_row_is_the_default_nonlinear_plant():
    p = load_parameters("nominal")
    chambers = next(e for e in nl.EFFECTS if e.name == "chambers")
    assert nl.effect_params(p, chambers, 1.2) == (p, "nonlinear")


@pytest.mark.parametrize("air", [0.0, 0.005])
def test_constant_volumes_keep_the_oil_spring_at_null_and_the_free_air(air):
    p = load_parameters("nominal").replace(air_fraction=air)
    orifices = next(e for e in nl.EFFECTS if e.name == "orifices")
    q, _ = nl.effect_params(p, orifices, 1.0)
    c, d = physics_coefficients(p), physics_coefficients(q)
    assert q.V0 == pytest.approx(nl.CONSTANT_VOLUME_FACTOR * c.V0)
    # The spring at null 2 beta_null / V0 = 2 / C is kept, and the volume of free air.
    assert d.beta_null / q.V0 == pytest.approx(c.beta_null / c.V0, rel=1e-12)
    assert d.air * q.V0 == pytest.approx(c.air * c.V0, rel=1e-12)


def test_ringing_verdict_follows_the_decay_of_the_force():
    p = load_parameters("nominal")
    linear = nl.collision_ringing(p, "linear")
    # The ideal clamp leaves the sensor spring undamped: each window rings as the last.
    assert linear["verdict"] == "rings on" and linear["decay"] > 0.9
    assert linear["end_max_lb"] > linear["end_min_lb"]


def test_worn_set_as_printed_is_refused_by_the_linear_engine():
    got = nl.worn_contact(load_parameters("worn-as-read"), "linear")
    assert got["verdict"].startswith("unstable") and "trace" not in got


def test_nonlinear_step_with_relief_stays_within_the_supply(gains):
    q = gains.replace(relief_crack_psi=1000.0)
    got = nl.step_effect(q, "nonlinear")
    assert got["verdict"] == "within the supply"
    assert got["peak_pressure_psi"] <= q.Ps - q.Pr


def test_the_step_with_and_without_cavitation_and_with_a_relief(gains):
    rows, traces = nl.step_chambers(gains)
    got = {(r["case"], r["chamber"]): r for r in rows}
    assert set(traces) == {case for case, *_ in nl.STEP_CASES}
    for r in rows:
        assert r["min_abs_psia"] >= gains.vapour_pressure_psia - 1e-12
        assert r["over_supply_psi"] == r["max_psi"] - gains.Ps
    # Liquid alone: the expanding chamber (P1, the step is positive) cavitates; the free
    # air's compliance keeps it above the liquid's floor.
    assert got["no free air", "P1"]["cavitating_s"] > 0
    assert got["free air", "P1"]["min_abs_psia"] > got["no free air", "P1"]["min_abs_psia"]
    # The relief passes the squeezed chamber's fluid into the other: lower peaks, and
    # the expanding chamber refilled.
    for air in ("free air", "no free air"):
        relieved = f"{air}, relief"
        assert got[relieved, "P2"]["max_psi"] < got[air, "P2"]["max_psi"]
        assert got[relieved, "P1"]["cavitating_s"] <= got[air, "P1"]["cavitating_s"]
        assert got[relieved, "P1"]["min_abs_psia"] > got[air, "P1"]["min_abs_psia"]
    tr = traces["no free air"]
    assert np.min(tr["P1_psi"]) + ATMOSPHERE_PSI >= gains.vapour_pressure_psia - 1e-12


@pytest.fixture(scope="module")
def step_result():
    return run_experiment("nonlinear-effects", overrides={"runs": "step"})


def test_nonlinear_effects_and_the_report_show_the_steps_chambers(step_result, tmp_path):
    m = step_result.metrics
    cases = {r["case"] for r in m["step_chambers"]}
    assert cases == {case for case, *_ in nl.STEP_CASES}
    steps = [r for r in m["rows"] if r["run"] == "step"]
    assert all("leaves the range" not in r["verdict"] for r in steps)
    assert len(figures_for(step_result)) == 1  # the chambers' pressures
    page = build_report([step_result], tmp_path).path.read_text()
    assert "step chambers" in page and "no free air, relief" in page


@pytest.fixture(scope="module")
def amplitude_result():
    return run_experiment("amplitude-response")


@pytest.fixture(scope="module")
def effects_result():
    return run_experiment("nonlinear-effects", overrides={"runs": "ringing,worn-contact"})


def test_amplitude_response_runs_with_its_defaults(amplitude_result):
    m = amplitude_result.metrics
    assert len(m["bandwidth_hz"]) == len(m["amplitude_rad"]) == len(m["left_physical_range"])
    assert m["small_amplitude_bandwidth_hz"] == pytest.approx(m["linear_bandwidth_hz"],
                                                              rel=5e-3)
    ran = [b for b, bad in zip(m["bandwidth_hz"], m["left_physical_range"], strict=True)
           if not bad]
    # The supply only takes away: the bandwidth never rises with the amplitude.
    assert all(b1 <= b0 * (1 + 1e-3) for b0, b1 in zip(ran, ran[1:], strict=False))


def test_nonlinear_effects_rows_and_answers(effects_result):
    rows = effects_result.metrics["rows"]
    assert {r["run"] for r in rows} == {"ringing", "worn-contact"}
    assert {r["effect"] for r in rows} == {e.name for e in nl.EFFECTS}
    assert effects_result.metrics["ringing_linear_verdict"] == "rings on"


def test_side_by_side_answers_are_computed_from_the_metrics(effects_result):
    got = side_by_side([effects_result])
    assert got is not None and len(got.answers) == 2
    verdict = effects_result.metrics["worn_friction_verdict"]
    assert got.answers[1].split("?")[1].strip().startswith(
        "Yes" if verdict == "stable" else "No")
    # The bandwidth question was not run here: it says so instead of answering.
    assert "not run" in got.answers[0]


def test_side_by_side_says_no_when_no_effect_reaches_the_rig():
    rows = [{"run": "bandwidth", "effect": "linear", "verdict": "ran", "bandwidth_hz": 4.0,
             "phase90_hz": 3.5, "rolloff_db_per_decade": -40.0},
            {"run": "bandwidth", "effect": "friction", "verdict": "ran", "bandwidth_hz": 3.0,
             "phase90_hz": 2.5, "rolloff_db_per_decade": -40.0}]
    fake = ExperimentResult("nonlinear-effects", metrics={
        "rows": rows, "friction_coulomb_share": 0.02, "friction_breakaway_share": 0.03})
    answer = side_by_side([fake]).answers[0]
    assert "No." in answer and "friction" in answer
    rows[1].update(bandwidth_hz=5.2, phase90_hz=4.5)
    assert "Yes" in side_by_side([fake]).answers[0]


def test_rig_calibration_agreement_counts_the_matching_runs():
    got = nl.rig_limit_cycles(load_parameters("worn"), "nonlinear")
    cycling = set(got["limit_cycle_runs"].split()) - {"none"}
    expected = sum((name in cycling) == seen for name, *_, seen in CALIBRATION_RUNS)
    assert got["agreement"] == expected


def test_rows_are_one_table_per_run_keyed_by_effect_with_only_that_runs_fields(
        effects_result):
    rows = effects_result.metrics["rows"]
    got = [t for t in result_tables(effects_result) if t.columns[:1] == ["effect"]]
    assert [t.title.split(":")[0] for t in got] == ["ringing", "worn-contact"]
    for table, run in zip(got, ("ringing", "worn-contact"), strict=True):
        mine = [r for r in rows if r["run"] == run]
        assert [r[0] for r in table.rows] == [r["effect"] for r in mine]
        assert len(table.columns) == len(set().union(*mine)) - 1  # "run" is the title
        units = dict(zip(table.columns, table.units, strict=True))
        assert units["peak force"] == "lb" and units["end ripple"] == "lb"


def test_the_command_line_tables_fit_80_columns():
    got = CliRunner().invoke(app, ["run", "nonlinear-effects", "--set", "runs=step"],
                             env={"COLUMNS": "80"})
    assert got.exit_code == 0, got.output
    assert max(map(len, got.output.splitlines())) <= 80
    assert "[psi]" in got.output and "psi abs" in got.output
    # Cavitation and over-pressure are integrated through: every run gives numbers.
    assert "leaves the range" not in got.output
    assert "cavitating" in got.output and "no free air, relief" in got.output


def test_report_carries_the_side_by_side_section(effects_result, tmp_path):
    page = build_report([effects_result], tmp_path).path.read_text()
    assert "Linear, nonlinear and rig side by side" in page
    assert "Does friction make the printed worn set" in page
