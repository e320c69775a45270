"""Identification: round trips through the engine, interval coverage, identifiability,
non-convergence and the record's rules. No value here is a thesis number: every truth is
a set made up for the test and checked against what the fit computes from it."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from hydroservo.analysis import identify as idf
from hydroservo.analysis import records
from hydroservo.analysis.residuals import FALSE_ALARM_RATE
from hydroservo.catalog import load_parameters, parameters_toml
from hydroservo.errors import ParameterError, ResultError

ROOT = Path(__file__).resolve().parents[2]
#: A servo unlike the built-in sets: stiffer oil, more leakage, a stronger valve.
TRUTH_VALUES = {"wH": 47.0, "zH": 0.63, "KH": 1.8}


@pytest.fixture(scope="module")
def truth(nominal):
    return idf.apply_free(nominal, TRUTH_VALUES)


def pulse_columns(n=400, dt=1e-3, amplitude=15.0, width=3):
    t = np.arange(n) * dt
    i = np.zeros(n)
    i[1:1 + width] = amplitude
    return {"t_s": t, "i_mA": i}


def noisy_record(p, columns, inputs, outputs, rel_noise, seed):
    """The record ``p`` gives on ``columns``' inputs, white noise of ``rel_noise`` of each
    output's peak added; returns the record and the noise levels."""
    blank = {**columns, **{c: np.zeros(len(columns["t_s"])) for c in outputs}}
    rec = records.record_from_columns(blank, inputs, outputs)
    y, failed = idf.simulate_record([p], rec)
    assert not failed[0]
    rng = np.random.default_rng(seed)
    out = dict(columns)
    for k, c in enumerate(outputs):
        out[c] = y[0, k] + rng.normal(0.0, rel_noise * np.max(np.abs(y[0, k])), y.shape[2])
    return records.record_from_columns(out, inputs, outputs)


# --------------------------------------------------------------------------- identities

def test_derived_quantities_move_their_base_parameters(nominal):
    q = idf.apply_free(nominal, {"wH": 50.0})
    assert math.isclose(q.wH, 50.0, rel_tol=1e-12)
    assert math.isclose(q.zH, nominal.zH, rel_tol=1e-12)  # wH holds zH (RL follows)
    assert (q.D, q.I, q.KS) == (nominal.D, nominal.I, nominal.KS)
    q = idf.apply_free(nominal, {"zH": 0.7, "KH": 3.0})
    assert math.isclose(q.zH, 0.7, rel_tol=1e-12) and math.isclose(q.KH, 3.0, rel_tol=1e-12)
    assert (q.C, q.D, q.wH) == (nominal.C, nominal.D, nominal.wH)


def test_scaling_round_trips_and_bounds_follow_the_rules(nominal):
    for fp in [*idf.free_parameters(nominal, ["C", "TG", "zV"]),
               *idf.free_parameters(nominal, ["wH"])]:
        for v in (fp.start * 0.5, fp.start * 2.0):
            assert math.isclose(fp.from_scaled(fp.to_scaled(v)), v, rel_tol=1e-12)
    tg = idf.free_parameters(nominal, ["TG"])[0]
    assert not tg.log and tg.from_scaled(tg.bounds()[0]) == 0.0  # TG may be 0: linear
    c = idf.free_parameters(nominal, ["C"])[0]
    assert c.log and math.isclose(c.from_scaled(c.bounds()[1]), 1.0)  # C's rule, <= 1


def test_free_parameter_mechanism_is_generic_over_the_fields(nominal):
    names = [fp.name for fp in idf.free_parameters(nominal, ["KC", "R", "update_hz"])]
    assert names == ["KC", "R", "update_hz"]
    with pytest.raises(ParameterError, match="'wHH'.*did you mean 'wH'"):
        idf.free_parameters(nominal, ["wHH"])
    with pytest.raises(ParameterError, match="'wH'.*defined from C"):
        idf.free_parameters(nominal, ["wH", "C"])
    with pytest.raises(ParameterError, match="current_limit_mA.*no value"):
        idf.free_parameters(nominal, ["current_limit_mA"])


def test_parameters_toml_reads_back_to_an_equal_set(tmp_path, truth):
    path = tmp_path / "fitted.toml"
    path.write_text(parameters_toml(truth, "a comment\nover two lines"))
    back = load_parameters(path)
    assert back == truth and back.name == "fitted"


def test_log_decrement_of_a_second_order_impulse_response_is_exact():
    wn, zeta = 40.0, 0.3
    t = np.arange(4000) * 1e-4
    wd = wn * math.sqrt(1 - zeta**2)
    y = np.exp(-zeta * wn * t) * np.sin(wd * t)
    r = idf.log_decrement(t, y)
    assert r["zH"] == pytest.approx(zeta, rel=1e-4)
    assert r["wH_rad_s"] == pytest.approx(wn, rel=1e-4)
    with pytest.raises(ResultError, match="does not ring"):
        idf.log_decrement(t, np.exp(-t))


# --------------------------------------------------------------------------- round trips

@pytest.mark.slow  # a three-parameter fit, seconds by itself
def test_valve_impulse_round_trip_lies_within_its_intervals(nominal, truth):
    rec = noisy_record(truth, pulse_columns(), ["i_mA"], ["tach_rad_s"], 0.01, seed=3)
    fit = idf.identify(rec, nominal, ["wH", "zH", "KH"])
    for name, value in TRUTH_VALUES.items():
        _, lo, hi = fit.estimate(name)
        assert lo <= value <= hi, (name, lo, value, hi)
    assert fit.params.wH == pytest.approx(fit.estimate("wH")[0], rel=1e-12)
    assert fit.condition < idf.COND_LIMIT
    assert np.allclose(np.diag(fit.correlation), 1.0)
    # The residual RMS is the noise put in (1 % of the peak), to within its own scatter.
    peak = np.max(np.abs(fit.fitted["iL"]))
    assert fit.rms["iL"] == pytest.approx(0.01 * peak, rel=0.15)
    d = fit.to_dict()
    assert set(d) == {"estimates", "fit", "parameters"}
    assert d["estimates"]["zH"]["unit"] == "" and len(d["estimates"]["KH"]["ci95"]) == 2
    assert set(d["fit"]["residual_rms"]) == {"tach_rad_s"}


def test_closed_loop_round_trip_with_two_outputs(nominal):
    truth = nominal.replace(KS=5.1, RL=520.0)
    n, dt = 300, 1e-3
    cols = {"t_s": np.arange(n) * dt, "thc_rad": np.where(np.arange(n) >= 5, 0.2, 0.0)}
    rec = noisy_record(truth, cols, ["thc_rad"], ["th_rad", "dP_psi"], 0.005, seed=11)
    assert rec.loop == "servo"
    fit = idf.identify(rec, nominal, ["KS", "RL"])
    for name in ("KS", "RL"):
        _, lo, hi = fit.estimate(name)
        assert lo <= getattr(truth, name) <= hi, name
    assert set(fit.rms) == {"th", "dP"}


def test_a_force_on_the_sensor_loads_the_closed_loop(nominal):
    truth = nominal.replace(PG=18.0)
    n = 300
    t = np.arange(n) * 1e-3
    cols = {"t_s": t, "thc_rad": np.zeros(n), "F_lb": np.where(t > 0.05, 20.0, 0.0)}
    rec = noisy_record(truth, cols, ["thc_rad", "F_lb"], ["th_rad"], 0.01, seed=6)
    assert rec.loop == "servo" and set(rec.inputs) == {"thc", "F_load"}
    _, lo, hi = idf.identify(rec, nominal, ["PG"]).estimate("PG")
    assert lo <= 18.0 <= hi


@pytest.mark.slow  # ten refits
def test_bootstrap_intervals_bracket_the_estimate(nominal, truth):
    rec = noisy_record(truth, pulse_columns(n=150), ["i_mA"], ["tach_rad_s"], 0.02, seed=5)
    fit = idf.identify(rec, nominal, ["zH"], bootstrap=10, seed=1)
    lo, hi = fit.ci95_bootstrap[0]
    assert lo < fit.values[0] < hi
    assert fit.bootstrap_values.shape == (10, 1)
    assert "ci95_bootstrap" in fit.to_dict()["estimates"]["zH"]


def coverage_study(n_seeds: int, free: tuple[str, ...] = ("zH",), n: int = 120,
                   rel_noise: float = 0.03) -> dict[str, int]:
    """How often the 95 % intervals of ``n_seeds`` noisy records cover the truth, and how
    often the residual test calls the right model inadequate (a false alarm).

    Each record: a valve-current pulse into the plant of :data:`TRUTH_VALUES`, the
    tachometer with white noise of ``rel_noise`` of its peak, a seed of its own. Returns
    each free parameter's count of Jacobian intervals covering the truth, ``NAME_sandwich``
    the sandwich's, and ``false_alarms``.
    """
    nominal = load_parameters("nominal")
    truth = idf.apply_free(nominal, TRUTH_VALUES)
    cols = pulse_columns(n=n, dt=2e-3, width=2)
    blank = {**cols, "tach_rad_s": np.zeros(n)}
    rec0 = records.record_from_columns(blank, ["i_mA"], ["tach_rad_s"])
    y = idf.simulate_record([truth], rec0)[0][0, 0]
    sigma = rel_noise * np.max(np.abs(y))
    # The parameters not freed are the truth's; the fit starts at the nominal set's values.
    start = idf.apply_free(truth, {k: getattr(nominal, k) for k in free})
    covered = dict.fromkeys([*free, *(f"{k}_sandwich" for k in free), "false_alarms"], 0)
    for seed in range(n_seeds):
        noise = np.random.default_rng(1000 + seed).normal(0.0, sigma, y.size)
        rec = records.record_from_columns({**cols, "tach_rad_s": y + noise}, ["i_mA"],
                                      ["tach_rad_s"])
        fit = idf.identify(rec, start, list(free))
        for k in free:
            _, lo, hi = fit.estimate(k)
            covered[k] += lo <= TRUTH_VALUES[k] <= hi
            lo, hi = fit.ci95_sandwich[fit.names.index(k)]
            covered[f"{k}_sandwich"] += bool(lo <= TRUTH_VALUES[k] <= hi)
        covered["false_alarms"] += not fit.adequate
    return covered


@pytest.mark.slow  # a new interpreter, about two thousand models
def test_interval_coverage_and_false_alarms_over_200_seeds():
    """A 95 % Jacobian interval covers the truth about 95 % of the time: binomial
    tolerance. The sandwich's, which does not lean on white residuals, pays for it with a
    noisier variance: at least 90 % (over seeds 1000-1999, 92.0 % against the Jacobian's
    94.4 %; docs/identification.md). The residual test calls the right model inadequate
    at most at its stated rate.

    The study runs in a child process with one BLAS thread: on a loaded machine
    OpenBLAS's threads make each of the engine's small matrix exponentials a hundred times
    slower, and this study builds about two thousand models.
    """
    n_seeds = 200
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    code = ("import json; from tests.analysis.test_identify import coverage_study; "
            f"print(json.dumps(coverage_study({n_seeds})))")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, done.stderr
    counts = json.loads(done.stdout.strip().splitlines()[-1])
    # Two-sided 99.9 % acceptance band of a binomial(200, 0.95).
    low, high = scipy.stats.binom.ppf([0.0005, 0.9995], n_seeds, 0.95)
    assert low <= counts["zH"] <= high, f"{counts['zH']} of {n_seeds} cover"
    assert counts["zH_sandwich"] >= scipy.stats.binom.ppf(0.0005, n_seeds, 0.90), counts
    # At most the stated rate (the test is conservative: fewer is right too).
    most = scipy.stats.binom.ppf(0.999, n_seeds, FALSE_ALARM_RATE)
    assert counts["false_alarms"] <= most, counts


# --------------------------------------------------------------------------- refusals

def test_parameters_that_trade_off_are_refused_by_name(nominal, truth):
    # From the tachometer alone, KS, D and I reach the outputs only as KS/D and D/sqrt(I).
    rec = noisy_record(truth, pulse_columns(n=200), ["i_mA"], ["tach_rad_s"], 0.01, seed=2)
    with pytest.raises(ResultError, match=r"cannot identify KS, D, I.*trade off"):
        idf.identify(rec, nominal, ["KS", "D", "I"])


def test_a_parameter_the_outputs_do_not_see_is_refused(nominal, truth):
    rec = noisy_record(truth, pulse_columns(n=200), ["i_mA"], ["tach_rad_s"], 0.01, seed=2)
    with pytest.raises(ResultError, match="cannot identify PG.*do not depend"):
        idf.identify(rec, nominal, ["zH", "PG"])  # the loops are open


def test_a_fit_that_does_not_converge_says_so_without_numbers(nominal, truth):
    rec = noisy_record(truth, pulse_columns(), ["i_mA"], ["tach_rad_s"], 0.01, seed=4)
    with pytest.raises(ResultError, match=r"did not converge.*last cost [0-9.e+-]+.*"
                                          r"No estimates"):
        idf.identify(rec, nominal, ["wH", "zH", "KH"], max_nfev=1)


def test_a_start_set_that_cannot_run_the_record_is_refused(nominal, truth):
    n = 200
    cols = {"t_s": np.arange(n) * 1e-3, "thc_rad": np.where(np.arange(n) > 5, 0.1, 0.0)}
    rec = noisy_record(nominal, cols, ["thc_rad"], ["th_rad"], 0.01, seed=1)
    unstable = nominal.replace(PG=5000.0)
    with pytest.raises(ResultError, match="cannot simulate this record"):
        idf.identify(rec, unstable, ["zH"])


def test_a_freed_quantity_that_drives_another_parameter_to_its_rule_is_reported(nominal):
    """wH moves C = 2 D^2 / (I wH^2): a record slower than C's rule allows (C <= 1) drove
    the fit to C = 1, where every step beyond is refused; the interval came out of the
    penalty's jump, zero wide, and the fit said "converged"."""
    truth = nominal.replace(C=1.0, KS=nominal.KS / 2)  # at C's rule, and slower still
    rec = noisy_record(truth, pulse_columns(n=300), ["i_mA"], ["tach_rad_s"], 0.01, seed=3)
    with pytest.raises(ResultError, match=r"edge of what the model can run: wH = 0.3518.*"
                                          r"puts C \(which wH moves\) at the edge of its "
                                          r"rule, C = 1.*No estimates"):
        idf.identify(rec, nominal, ["wH"])


def test_an_estimate_at_its_own_bound_is_reported_even_unflagged(nominal):
    """An output that never moves: the fit drives KH to its bound (a thousandth of the
    start), where the optimizer's at-bound flag stayed off, and reported an interval."""
    cols = {"t_s": np.arange(300) * 1e-3, "thc_rad": np.where(np.arange(300) > 5, 0.1, 0.0),
            "th_rad": np.zeros(300)}
    rec = records.record_from_columns(cols, ["thc_rad"], ["th_rad"])
    with pytest.raises(ResultError, match=r"KH = 0.0023.* is at its bound 0.0023"):
        idf.identify(rec, nominal, ["KH"])


def test_an_interval_beyond_the_parameters_range_is_no_estimate(nominal):
    """A position that never moves under a force on the sensor tells nothing of zH: the
    fit used to give a finite interval of 37 decades. An interval that reaches beyond what
    the model allows is refused as undetermined."""
    cols = {"t_s": np.arange(300) * 1e-3, "F_lb": np.where(np.arange(300) > 5, 5.0, 0.0),
            "th_rad": np.zeros(300)}
    rec = records.record_from_columns(cols, ["F_lb"], ["th_rad"])
    with pytest.raises(ResultError, match=r"does not determine zH|at its bound"):
        idf.identify(rec, nominal, ["zH"])
    fp = idf.free_parameters(nominal, ["zH"])
    with pytest.raises(ResultError, match=r"does not determine zH: its 95 % interval "
                                          r"\[1.03e-22, 2.44e\+15\] around 0.0005 reaches beyond"):
        idf._check_determined(fp, [0.0005], [[fp[0].to_scaled(1.0255e-22),
                                              fp[0].to_scaled(2.4379e15)]])
    with pytest.raises(ResultError, match=r"does not determine zH: its 95 % interval "
                                          r"\[0, inf\]"):  # once an OverflowError
        idf._check_determined(fp, [0.0005], [[-1e6, 1e6]])


def test_fewer_samples_than_parameters_are_refused(nominal):
    cols = {"t_s": [0.0, 1e-3, 2e-3], "i_mA": [0.0, 1.0, 0.0], "tach_rad_s": [0.0, 0.1, 0.2]}
    rec = records.record_from_columns(cols, ["i_mA"], ["tach_rad_s"])
    with pytest.raises(ParameterError, match="3 samples for 3 free parameters"):
        idf.identify(rec, nominal, ["wH", "zH", "KH"])


# --------------------------------------------------------------------------- nonlinear plant

#: A worn, rubbing seal on the nonlinear plant, unlike every built-in set (whose seal is
#: nominal and frictionless): the fit starts from the nominal seal.
NL_TRUTH = {"clearance_ratio": 1.25, "Tc": 35.0}
NL_BREAKAWAY = 60.0


@pytest.fixture(scope="module")
def nl_start(nominal):
    return nominal.replace(plant="nonlinear", Ts=NL_BREAKAWAY, Tc=20.0)


def test_nonlinear_round_trip_lies_within_its_intervals(nl_start):
    truth = nl_start.replace(**NL_TRUTH)
    rec = noisy_record(truth, pulse_columns(n=300, amplitude=20.0), ["i_mA"],
                       ["tach_rad_s"], 0.01, seed=3)
    # One seed: a 95 % interval misses 1 in 20 (over seeds 0-29 these covered the truth
    # 29 and 27 times of 30; docs/identification.md).
    fit = idf.identify(rec, nl_start, list(NL_TRUTH))
    for name, value in NL_TRUTH.items():
        _, lo, hi = fit.estimate(name)
        assert lo <= value <= hi, (name, lo, value, hi)
    assert fit.params.plant == "nonlinear"
    assert fit.params.clearance_ratio == fit.estimate("clearance_ratio")[0]
    assert fit.to_dict()["fit"]["plant"] == "nonlinear"
    assert fit.condition < idf.COND_LIMIT


def test_nonlinear_trials_out_of_the_physical_range_are_penalized(nl_start):
    rec = noisy_record(nl_start, pulse_columns(n=300, amplitude=20.0), ["i_mA"],
                       ["tach_rad_s"], 0.01, seed=6)
    free = idf.free_parameters(nl_start, ["Ps"])
    problem = idf._Problem(nl_start, rec, free)
    # The plant integrates through cavitation now (issue 24): a trial is out of the range
    # when it is no set at all, a supply below its least (1 psi).
    starved = free[0].to_scaled(0.5)
    y, failed = problem.outputs([np.zeros(1), np.array([starved])])
    assert list(failed) == [False, True] and problem.n_refused == 1
    assert np.all(problem.weighted(y, failed)[1] == idf.PENALTY)
    # A 2 psi supply with the default free air: V0 = beta_eff(null) C would not fit the
    # vane's travel; the start is refused naming the parameter.
    with pytest.raises(ParameterError, match="air_fraction"):
        idf.identify(rec, nl_start.replace(Ps=2.0), ["clearance_ratio"])


# --------------------------------------------------------------------------- model checks

def step_columns(n=300, dt=1e-3, amplitude=0.05, at=10):
    """A position step of ``amplitude`` rad at sample ``at``."""
    return {"t_s": np.arange(n) * dt, "thc_rad": np.where(np.arange(n) >= at, amplitude, 0.0)}


@pytest.fixture(scope="module")
def nonlinear_step_record(nominal):
    """The issue's record: a 0.05 rad step on the nominal nonlinear servo (orifices and
    chambers), 2e-5 rad of noise on the angle."""
    blank = {**step_columns(), "th_rad": np.zeros(300)}
    rec = records.record_from_columns(blank, ["thc_rad"], ["th_rad"])
    y, failed = idf.simulate_record([nominal.replace(plant="nonlinear")], rec)
    assert not failed[0]
    noise = np.random.default_rng(0).normal(0.0, 2e-5, 300)
    return records.record_from_columns({**step_columns(), "th_rad": y[0, 0] + noise},
                                       ["thc_rad"], ["th_rad"])


def test_nonlinear_data_fitted_with_the_linear_plant_is_called_inadequate(
        nominal, nonlinear_step_record):
    fit = idf.identify(nonlinear_step_record, nominal, ["wH", "zH"])
    test = fit.residuals["th"]
    assert not test.white and not fit.adequate
    assert test.max_autocorrelation > test.bound and test.autocorrelation_lag == 1
    d = fit.to_dict()["fit"]
    assert d["adequate"] is False and d["residuals"]["th_rad"]["white"] is False
    assert set(d["residuals"]["th_rad"]) >= {"max_autocorrelation", "max_cross_correlation",
                                              "bound", "white"}
    # The sandwich interval allows for the correlation: wider than the Jacobian's.
    for k in range(2):
        assert np.ptp(fit.ci95_sandwich[k]) > np.ptp(fit.ci95[k])


def test_the_same_record_on_the_right_plant_is_adequate(nominal, nonlinear_step_record):
    fit = idf.identify(nonlinear_step_record, nominal.replace(plant="nonlinear"),
                       ["wH", "zH"])
    assert fit.adequate, {s: t.to_dict() for s, t in fit.residuals.items()}
    for name in ("wH", "zH"):
        _, lo, hi = fit.estimate(name)
        assert lo <= getattr(nominal, name) <= hi, name


@pytest.fixture(scope="module")
def friction_record(nl_start):
    """A valve pulse into the nonlinear plant with a rubbing seal (Tc 35 lbf in)."""
    return noisy_record(nl_start.replace(Tc=35.0), pulse_columns(n=300, amplitude=20.0),
                        ["i_mA"], ["tach_rad_s"], 0.01, seed=0)


@pytest.mark.slow  # two fits on the nonlinear plant, about 5 s
def test_friction_in_the_record_and_not_in_the_fit_is_called_inadequate(
        nominal, nl_start, friction_record):
    frictionless = nominal.replace(plant="nonlinear")
    assert frictionless.Tc == 0.0
    without = idf.identify(friction_record, frictionless, ["wH", "zH", "KH"])
    assert not without.adequate
    with_ = idf.identify(friction_record, nl_start, ["wH", "zH", "KH", "Tc"])
    assert with_.adequate
    assert with_.bic < without.bic


@pytest.mark.slow  # two three-parameter fits
def test_a_delay_the_fit_lacks_is_called_inadequate(nominal, truth):
    """The tachometer recorded 2 ms late (a transport delay the model lacks), against the
    same record on time."""
    delay = 2
    cols = pulse_columns()
    rec = noisy_record(truth, cols, ["i_mA"], ["tach_rad_s"], 0.0, seed=0)
    late = np.concatenate([np.zeros(delay), rec.outputs["iL"][:-delay]])
    noise = np.random.default_rng(3).normal(0.0, 0.01 * np.max(np.abs(late)), late.size)
    rec = records.record_from_columns({**cols, "tach_rad_s": late + noise}, ["i_mA"],
                                      ["tach_rad_s"])
    fit = idf.identify(rec, nominal, ["wH", "zH", "KH"])
    assert not fit.adequate
    on_time = noisy_record(truth, cols, ["i_mA"], ["tach_rad_s"], 0.01, seed=3)
    assert idf.identify(on_time, nominal, ["wH", "zH", "KH"]).adequate


def nonlinear_false_alarms(n_seeds: int) -> int:
    """How many of ``n_seeds`` records of the nonlinear step (the issue's, noise seeded
    2000 on) the residual test calls inadequate when fitted on the right plant."""
    base = load_parameters("nominal").replace(plant="nonlinear")
    blank = {**step_columns(), "th_rad": np.zeros(300)}
    y = idf.simulate_record([base], records.record_from_columns(blank, ["thc_rad"],
                                                                ["th_rad"]))[0][0, 0]
    alarms = 0
    for seed in range(n_seeds):
        noise = np.random.default_rng(2000 + seed).normal(0.0, 2e-5, y.size)
        rec = records.record_from_columns({**step_columns(), "th_rad": y + noise},
                                          ["thc_rad"], ["th_rad"])
        alarms += not idf.identify(rec, base, ["wH", "zH"]).adequate
    return alarms


@pytest.mark.slow  # 60 fits on the nonlinear plant
def test_right_structure_on_the_nonlinear_plant_is_white_at_the_stated_rate():
    n_seeds = 60
    alarms = nonlinear_false_alarms(n_seeds)
    assert alarms <= scipy.stats.binom.ppf(0.999, n_seeds, FALSE_ALARM_RATE), alarms


def test_a_record_too_short_for_the_lags_is_refused(nominal, truth):
    rec = noisy_record(truth, pulse_columns(n=60), ["i_mA"], ["tach_rad_s"], 0.01, seed=2)
    with pytest.raises(ParameterError, match="60 samples is too short.*40 lags"):
        idf.identify(rec, nominal, ["zH"], lags=40)
    fit = idf.identify(rec, nominal, ["zH"])  # the default: as many lags as it can test
    assert next(iter(fit.residuals.values())).lags == 60 // 4
