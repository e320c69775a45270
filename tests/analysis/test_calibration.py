"""Calibration from yes/no limit-cycle observations (hydroservo.analysis.calibration).

The expectations are the estimator's own definitions (the likelihood by hand, the interval
by its rule), a round trip on observations drawn from the model at a known zH, and the
fixed result of the rule that the built-in ``worn-calibrated`` set keeps.
"""

import math

import numpy as np
import pytest

from hydroservo.analysis import calibration as cal
from hydroservo.catalog import WORN_CALIBRATED_ZH, load_parameters
from hydroservo.computer.scaling import CALIBRATION_RUNS
from hydroservo.errors import HydroservoError, ParameterError, SettingError


def test_log_likelihood_by_hand():
    obs = [cal.Observation("a", 0.03, 0.001, False), cal.Observation("b", 0.03, 0.002, True, 2)]
    shares = np.array([[0.25, 0.5], [0.0, 0.0], [np.nan, 0.5]])
    ll = cal.log_likelihood(shares, obs)
    assert ll[0] == pytest.approx(math.log(0.75) + 2 * math.log(0.5))
    assert ll[1] == -np.inf  # b was seen hunting: impossible with share 0
    assert ll[2] == -np.inf  # inadmissible


def test_the_table_is_the_specs_rows_with_run_e_twice():
    table = cal.calibration_table()
    assert [(o.run, o.rate, o.FG, o.limit_cycle) for o in table] == \
        [tuple(r) for r in CALIBRATION_RUNS]
    assert [o.count for o in table] == [1, 1, 1, 1, 2]


@pytest.mark.slow  # the whole calibration, tens of seconds
def test_worn_calibrated_is_the_rules_result():
    """The built-in set keeps the rule's result: recompute it (about ten seconds)."""
    worn = load_parameters("worn")
    c = cal.calibrate(worn, progress=False)
    assert c.estimate == WORN_CALIBRATED_ZH
    assert load_parameters("worn-calibrated").zH == pytest.approx(c.estimate, rel=1e-12)
    # the interval by its rule, and the estimate inside it
    k = c.estimate_index
    inside = c.values[2 * (c.log_likelihood[k] - c.log_likelihood) <= cal.LR_THRESHOLD]
    assert c.interval == (inside.min(), inside.max())
    assert c.interval[0] <= c.estimate <= c.interval[1]
    # every inadmissible value of the scan says why, and has no likelihood
    for r, ll in zip(c.reasons, c.log_likelihood, strict=True):
        assert r is None or ll == -np.inf


TRUTH = 1.6  # not a built-in value
SCAN = np.round(np.arange(1.3, 2.21, 0.1), 10)
SETTINGS = [(rate, fg) for rate in (0.0135, 0.0324) for fg in (0.0024, 0.0048, 0.0096)]
REPEATS, N_PL = 20, 8


def _draw(shares, rng):
    """Observations of each setting REPEATS times, hunting with its share as probability."""
    obs = []
    for (r, f), share in zip(SETTINGS, shares, strict=True):
        hunted = int(rng.binomial(REPEATS, share))
        obs += [cal.Observation(f"{r}/{f} yes", r, f, True, hunted)] if hunted else []
        obs += [cal.Observation(f"{r}/{f} no", r, f, False, REPEATS - hunted)] \
            if hunted < REPEATS else []
    return obs


@pytest.fixture(scope="module")
def scan_shares():
    probe = [cal.Observation(f"{r}/{f}", r, f, True) for r, f in SETTINGS]
    shares, reasons = cal.hunting_shares(load_parameters("worn"), probe, "zH", SCAN, N_PL,
                                         progress=False)
    assert not any(reasons)
    return shares


@pytest.mark.slow  # scan_shares simulates the whole scan: seconds
def test_round_trip_recovers_a_known_zh(scan_shares):
    """Observations drawn from the model at a known zH: the fit's interval holds it."""
    k = list(SCAN).index(TRUTH)
    obs = _draw(scan_shares[k], np.random.default_rng(0))
    c = cal.calibrate(load_parameters("worn"), obs, "zH", SCAN, n_placements=N_PL,
                      progress=False)
    assert c.interval[0] <= TRUTH <= c.interval[1]
    idx = [SETTINGS.index((o.rate, o.FG)) for o in obs]
    assert np.array_equal(c.shares[k], scan_shares[k, idx])  # the same simulation


@pytest.mark.slow  # scan_shares simulates the whole scan: seconds
def test_interval_coverage_over_many_draws(scan_shares):
    """Over 300 draws the 95 % likelihood-ratio interval holds the truth about 95 % of the
    time (the shares move in steps of 1/8, so not exactly: at least 88 %, 3 standard errors
    of 300 draws below 95 %)."""
    k = list(SCAN).index(TRUTH)
    rng = np.random.default_rng(1)
    hits = 0
    for _ in range(300):
        obs = _draw(scan_shares[k], rng)
        idx = [SETTINGS.index((o.rate, o.FG)) for o in obs]
        _, lo, hi = cal.likelihood_interval(cal.log_likelihood(scan_shares[:, idx], obs))
        hits += lo <= k <= hi
    assert hits / 300 >= 0.88


def test_read_observations_csv_and_toml(tmp_path):
    csv = tmp_path / "runs.csv"
    csv.write_text("run,rate_rad_s,FG,limit_cycle,count\nA,0.0324,0.0012,no,\n"
                   "E,13.5 mrad/s,0.0096,yes,2\n")
    got = cal.read_observations(csv)
    assert [(o.run, o.limit_cycle, o.count) for o in got] == [("A", False, 1), ("E", True, 2)]
    assert got[1].rate == pytest.approx(0.0135)
    toml = tmp_path / "runs.toml"
    toml.write_text('[[run]]\nrun = "C"\nrate_rad_s = 0.0324\nFG = 0.0048\nlimit_cycle = true\n'
                    'update_hz = 1000\n')
    (c,) = cal.read_observations(toml)
    assert c.limit_cycle and c.overrides == (("update_hz", 1000),)


@pytest.mark.parametrize("text, where", [
    ("run,rate_rad_s,FG,limit_cycle\nA,0.03,0.001,maybe\n", ":2:4"),
    ("run,rate_rad_s,FG,limit_cycle\nA,-1,0.001,no\n", ":2:2"),
    ("run,rate_rad_s,FG,limit_cycle\nA,0.03,0.001\n", ":2: 3 fields"),
    ("run,rate_rad_s,limit_cycle\nA,0.03,no\n", "FG"),
    ("run,rate_rad_s,FG,limit_cycle,zHH\nA,0.03,0.001,no,1\n", "'zHH'"),
    # two columns of one name: the last used to win, silently
    ("run,rate_rad_s,FG,limit_cycle,FG\nA,0.03,0.001,no,0.002\n",
     ":1: columns 3 and 5 are both named 'FG'"),
    ("", "empty"),
])
def test_read_observations_names_the_line_and_column(tmp_path, text, where):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(HydroservoError, match=str(path)) as exc:  # exit 2 in the CLI
        cal.read_observations(path)
    assert where in str(exc.value)


def test_calibrate_refuses_what_it_cannot_vary():
    worn = load_parameters("worn")
    with pytest.raises(ParameterError, match="not a parameter"):
        cal.calibrate(worn, name="nope", progress=False)
    with pytest.raises(SettingError, match="increasing"):
        cal.calibrate(worn, values=[1.5, 1.4], progress=False)
