"""The fine-motion comparison studies: sensor stiffness, FG1 trade-off, collision safety."""

import doctest
import json
import math

import numpy as np
import pytest

from hydroservo import design
from hydroservo.analysis import contact
from hydroservo.analysis.poles import contact_poles, min_damping, track_contact_mode
from hydroservo.analysis.response import time_to_reach
from hydroservo.analysis.statics import static_contact_stiffness
from hydroservo.catalog import NOMINAL
from hydroservo.errors import SettingError
from hydroservo.experiments import ExperimentResult, figures_for, get, run_experiment
from hydroservo.experiments.fine_tradeoffs import parse_kc_values
from hydroservo.experiments.settings import FINE_TRACE, approach_scenario, fine_trace
from hydroservo.files import to_jsonable
from hydroservo.model.loops import servo_loop
from hydroservo.sim import scenarios
from hydroservo.sim.simulate import simulate


@pytest.fixture(scope="module")
def stiffness():
    return run_experiment("sensor-stiffness", overrides={"n_kc": 15})


@pytest.fixture(scope="module")
def fg1():
    return run_experiment("fg1-tradeoff", overrides={"n_fg1": 5})


@pytest.fixture(scope="module")
def safety():
    return run_experiment("collision-safety")


SCENARIOS = [f"{f}_{lim}_{g}" for f in ("frozen", "lost") for lim in ("limit", "nolimit")
             for g in ("fg1", "nofg1")]

REQUIRED = {
    "stiffness": ["kc_lb_rad", "min_damping_9state", "contact_mode_hz", "contact_mode_zeta",
                  "least_damped_hz", "peak_force_lb", "ringing_hz", "settling_time_s",
                  "iae_lb_s", "optimal_KC_lb_rad", "stability_limit_KC_lb_rad"],
    "fg1": ["fg1_mA_lb", "min_damping_9state", "peak_force_lb", "final_force_lb",
            "plateau_force_lb", "static_force_lb", "ringing_hz", "damping_falls_with_FG1",
            "thesis_steady_force_statement_holds"],
    "safety": [f"{name}_{k}" for name in SCENARIOS
               for k in ("peak_force_lb", "time_to_full_scale_s", "time_to_safety_load_s",
                         "below_full_scale", "below_safety_load")],
}


@pytest.mark.parametrize("which", sorted(REQUIRED))
def test_each_study_returns_its_metrics(which, request):
    result = request.getfixturevalue(which)
    assert not [k for k in REQUIRED[which] if k not in result.metrics]
    assert get(result.experiment).group == "fine motion"
    assert result.notes


def test_the_contact_resonance_rises_with_sensor_stiffness(stiffness):
    m = stiffness.metrics
    hz = np.array(m["contact_mode_hz"])
    followed = ~np.isnan(hz)
    assert followed.sum() >= 8 and np.all(np.diff(hz[followed]) > 0)
    # Overdamped (NaN) only at the compliant end, below the split.
    assert np.all(followed[np.argmax(followed):])
    kc = np.array(m["kc_lb_rad"])
    assert np.all(kc[~followed] < m["contact_mode_split_KC_lb_rad"])
    # Where the least damped pair is the contact mode its damping falls as KC rises.
    is_mode = np.array(m["least_damped_is_contact_mode"])
    zeta = np.array(m["min_damping_9state"])[is_mode]
    assert np.all(np.diff(zeta) < 0)
    # The least damped pair is what poles.min_damping reports.
    for k in (0, len(kc) // 2, len(kc) - 1):
        poles = contact_poles(NOMINAL.replace(KC=float(kc[k])))
        assert m["min_damping_9state"][k] == pytest.approx(min_damping(poles))


@pytest.mark.slow  # two continuations, seconds
def test_the_contact_mode_continuation_does_not_depend_on_its_step():
    kcs = np.array([3000.0, 8000.0, NOMINAL.KC])
    coarse, _ = track_contact_mode(NOMINAL, kcs, ratio=1.03)
    fine, _ = track_contact_mode(NOMINAL, kcs, ratio=1.005)
    for a, b in zip(coarse, fine, strict=True):
        assert a == pytest.approx(b, rel=1e-9)


def test_the_sets_contact_mode_is_a_pole_of_the_contact_loop_it_is_asked_of():
    mode = track_contact_mode(NOMINAL).modes[0]
    assert mode == track_contact_mode(NOMINAL, [NOMINAL.KC]).modes[0]
    assert np.min(np.abs(contact_poles(NOMINAL) - mode)) < 1e-9 * abs(mode)
    # The 7-state servo in contact (no computer): its own contact mode, one of its poles.
    def servo_poles(q):
        return servo_loop(q, contact=True).poles()

    p7 = NOMINAL.replace(FG1=0.0)
    mode7 = track_contact_mode(p7, poles_of=servo_poles).modes[0]
    assert mode7.imag > 0 and np.min(np.abs(servo_poles(p7) - mode7)) < 1e-9 * abs(mode7)
    # The sensor spring makes it: stiffer sensor, higher mode.
    stiffer = track_contact_mode(p7, [2 * NOMINAL.KC], poles_of=servo_poles).modes[0]
    assert abs(stiffer) > abs(mode7)


def test_module_docstring_examples_hold():
    result = doctest.testmod(contact, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 2 and result.failed == 0


def test_the_optimal_compliance_is_interior_and_minimises_the_iae(stiffness):
    m = stiffness.metrics
    iae = np.array(m["iae_lb_s"], dtype=float)
    kc = np.array(m["kc_lb_rad"])
    opt = m["optimal_KC_lb_rad"]
    assert kc[0] < opt < NOMINAL.KC
    assert m["optimal_iae_lb_s"] <= np.nanmin(iae) + 1e-12
    # Both ends are worse: the trade the thesis names.
    assert iae[0] > 2 * m["optimal_iae_lb_s"]
    assert m["set_KC_iae_lb_s"] > 2 * m["optimal_iae_lb_s"]
    # Peak force falls monotonically with compliance: no optimum there.
    peak = np.array(m["peak_force_lb"], dtype=float)
    stable = np.array(m["stable"])
    assert np.all(np.diff(peak[stable]) > 0)


def test_the_stability_limit_is_where_the_contact_loop_loses_its_damping(stiffness):
    m = stiffness.metrics
    limit = m["stability_limit_KC_lb_rad"]
    assert NOMINAL.KC < limit < max(m["kc_lb_rad"])  # found inside the sweep
    poles = contact_poles(NOMINAL.replace(KC=limit))
    assert abs(min_damping(poles)) < 1e-3
    for k, stable in zip(m["kc_lb_rad"], m["stable"], strict=True):
        assert stable == (k < limit)


def test_kc_values_parse_ranges_and_lists():
    assert parse_kc_values("1000..100000", 3) == pytest.approx([1000, 10000, 100000])
    assert list(parse_kc_values("5000, 1000", 0)) == [1000, 5000]
    for bad in ("abc", "-1,2", "1..2..3"):
        with pytest.raises(SettingError, match="kc_lb_rad"):
            parse_kc_values(bad, 5)


def test_a_kc_range_with_fewer_than_two_values_is_refused_by_n_kc():
    with pytest.raises(SettingError, match="n_kc = 1"):
        parse_kc_values("1000..100000", 1)


def test_the_time_to_a_force_level_is_interpolated_from_the_start_time():
    t = np.linspace(0.0, 1.0, 11)
    force = 10.0 * t
    assert time_to_reach(t, force, 0.1, 5.0) == pytest.approx(0.4)
    assert time_to_reach(t, force, 0.6, 5.0) == pytest.approx(0.0, abs=1e-12)
    assert math.isnan(time_to_reach(t, force, 0.0, 20.0))


def test_fg1_sweep_runs_from_zero_to_the_gain_margin_rule(fg1):
    m = fg1.metrics
    assert m["fg1_mA_lb"][0] == 0.0
    assert m["fg1_mA_lb"][-1] == pytest.approx(design.direct_force_gain(NOMINAL).value)
    zero = min_damping(contact_poles(NOMINAL.replace(FG1=0.0)))
    assert m["min_damping_9state"][0] == pytest.approx(zero, rel=1e-12)
    assert m["damping_falls_with_FG1"] and np.all(np.diff(m["min_damping_9state"]) < 0)


def test_the_static_force_is_rate_over_fg_whatever_fg1(fg1):
    m = fg1.metrics
    rate = get("fg1-tradeoff").defaults()["rate"]
    assert m["static_force_lb"] == pytest.approx([rate / NOMINAL.FG] * len(m["fg1_mA_lb"]),
                                                 rel=1e-9)
    # The force at the end of the 0.5 s window is near it, within the slow transient.
    assert m["final_force_lb"] == pytest.approx(m["static_force_lb"], rel=0.05)
    assert not m["thesis_steady_force_statement_holds"]


def test_servo_contact_stiffness_is_the_leakage_droop_formula():
    for fg1 in (0.0, NOMINAL.FG1):
        p = NOMINAL.replace(FG1=fg1)
        droop = (fg1 + p.R / (p.D * p.RL * p.KS)) / p.PG
        assert static_contact_stiffness(p) == pytest.approx(1.0 / (1.0 / p.KC + droop),
                                                           rel=1e-9)


def test_a_frozen_command_bounds_the_force_by_servo_stiffness_times_lead(safety):
    m = safety.metrics
    for lim in ("limit", "nolimit"):
        for g in ("fg1", "nofg1"):
            name = f"frozen_{lim}_{g}"
            bound = m[f"servo_stiffness_{g}_lb_rad"] * m[f"{name}_command_lead_rad"]
            assert m[f"{name}_static_bound_lb"] == pytest.approx(bound)
            assert m[f"{name}_final_force_lb"] == pytest.approx(bound, rel=1e-3)
            trace = safety.traces[name]
            late = trace["t_s"] >= 0.5 * (trace["t_s"][-1] + m["fail_s"])
            assert trace["force_lb"][late].max() <= 1.01 * bound
            assert m[f"{name}_below_full_scale"]
            # The computer's command holds from the failure on.
            after = trace["t_s"] >= m["fail_s"]
            assert np.ptp(trace["thc_rad"][after]) < 1e-12


def test_a_lost_force_reading_without_pressure_limit_grows_without_bound(safety):
    m = safety.metrics
    rate = get("collision-safety").defaults()["rate"]
    for g in ("fg1", "nofg1"):
        name = f"lost_nolimit_{g}"
        slope = rate * m[f"servo_stiffness_{g}_lb_rad"]
        assert m[f"{name}_force_slope_lb_s"] == pytest.approx(slope, rel=1e-3)
        assert not m[f"{name}_below_full_scale"] and not m[f"{name}_below_safety_load"]
        assert 0 < m[f"{name}_time_to_full_scale_s"] < m[f"{name}_time_to_safety_load_s"]
    # FG1 softens the servo: slower growth, later full scale, still unbounded.
    assert m["lost_nolimit_fg1_time_to_full_scale_s"] > m["lost_nolimit_nofg1_time_to_full_scale_s"]


def test_the_pressure_limit_keeps_a_lost_reading_below_full_scale(safety):
    m = safety.metrics
    limit = NOMINAL.pressure_limit_psi
    assert m["relief_psi"] == limit
    assert m["pressure_limited_force_lb"] == pytest.approx(limit * NOMINAL.D / NOMINAL.R)
    for g in ("fg1", "nofg1"):
        name = f"lost_limit_{g}"
        assert m[f"{name}_peak_pressure_psi"] == pytest.approx(limit)
        assert m[f"{name}_below_full_scale"]
        assert math.isnan(m[f"{name}_time_to_full_scale_s"])


def test_the_sensor_rating_is_the_parameter_sets(safety):
    m = safety.metrics
    assert m["full_scale_lb"] == NOMINAL.sensor_full_scale_lb
    assert m["safety_load_lb"] == NOMINAL.sensor_full_scale_lb * NOMINAL.sensor_safety_factor
    assert not {"full_scale_lb", "safety_factor"} & set(get("collision-safety").defaults())
    weak = run_experiment("collision-safety",
                          overrides={"sensor_full_scale_lb": 40.0, "sensor_safety_factor": 2.0})
    w = weak.metrics
    assert (w["full_scale_lb"], w["safety_load_lb"]) == (40.0, 80.0)
    for name in SCENARIOS:
        peak = w[f"{name}_peak_force_lb"]
        assert w[f"{name}_below_full_scale"] == (peak < 40.0)
        assert w[f"{name}_below_safety_load"] == (peak < 80.0)


def test_the_failure_run_joins_the_run_before_it_without_a_jump():
    settings = dict(get("collision-safety").defaults())
    whole = fine_trace(simulate(approach_scenario(NOMINAL, {**settings, "duration_s": 0.4})))
    before, after = scenarios.computer_failure(NOMINAL, "lost", 0.3,
                                               approach_scenario(NOMINAL, settings))
    trace = contact.join_runs(before, after, FINE_TRACE)
    k = len(before.t)
    for col in ("th_rad", "thc_rad", "force_lb", "dP_psi"):
        assert trace[col][:k] == pytest.approx(whole[col][:k], rel=1e-12, abs=1e-12)
    assert np.all(np.diff(trace["t_s"]) > 0)
    assert abs(trace["force_lb"][k] - trace["force_lb"][k - 1]) < 2.0


def test_a_failure_outside_the_run_is_refused():
    with pytest.raises(SettingError, match="fail_s"):
        run_experiment("collision-safety", overrides={"fail_s": 2.0})
    # Less than one output step in: it would be a failure at t = 0.
    dt = get("collision-safety").defaults()["dt_s"]
    with pytest.raises(SettingError, match="'fail_s' = 4e-05 s.*dt_s"):
        run_experiment("collision-safety", overrides={"fail_s": 0.4 * dt})


def test_a_failure_before_the_sensor_touches_the_barrier_is_refused():
    with pytest.raises(SettingError, match="'fail_s' = 0.3 s: the computer must fail in contact"):
        run_experiment("collision-safety", overrides={"barrier_rad": 1.0})
    first = simulate(approach_scenario(NOMINAL, dict(get("collision-safety").defaults())))
    t_contact = first.t[np.argmax(first.in_contact())]
    with pytest.raises(SettingError, match="fail_s"):
        run_experiment("collision-safety", overrides={"fail_s": 0.9 * t_contact})


@pytest.mark.parametrize("experiment", ["collision-safety", "sensor-stiffness", "fg1-tradeoff"])
def test_a_collision_study_without_a_barrier_is_refused(experiment):
    with pytest.raises(SettingError, match="'barrier_rad' = none"):
        run_experiment(experiment, overrides={"barrier_rad": "none"})


def test_a_relief_pressure_is_refused_by_its_own_name_unless_positive():
    with pytest.raises(SettingError, match="'relief_psi' = 0 psi: must be > 0"):
        run_experiment("collision-safety", overrides={"relief_psi": 0.0})


def test_every_study_plots(stiffness, fg1, safety):
    for result in (stiffness, fg1, safety):
        figures = figures_for(result)
        assert figures and all(f.axes for f in figures)


@pytest.mark.slow  # draws every figure of three studies again: seconds
def test_every_study_plots_from_its_saved_json(stiffness, fg1, safety):
    # The figures read only metrics, traces and parameters: a result read back draws too.
    for result in (stiffness, fg1, safety):
        saved = json.loads(json.dumps(result.summary()))
        traces = json.loads(json.dumps(to_jsonable(result.traces)))
        again = ExperimentResult(saved["experiment"], saved["parameters"], saved["settings"],
                                 saved["metrics"],
                                 {name: {col: np.array(v, dtype=float) for col, v in tr.items()}
                                  for name, tr in traces.items()}, saved["notes"])
        figures = figures_for(again)
        assert len(figures) == len(figures_for(result)) and all(f.axes for f in figures)
