"""The residual tests and the intervals that allow for correlated residuals, on series
whose truth is known by construction (white noise, AR(1) noise, a linear regression):
the false-alarm rate of the whiteness verdict, its power, and the sandwich's coverage."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.stats

from hydroservo.analysis import residuals as rs
from hydroservo.errors import ParameterError


def ar1(rng, n, rho):
    """Stationary AR(1) noise of unit innovation."""
    w = rng.normal(size=n)
    e = np.empty(n)
    e[0] = w[0] / np.sqrt(1.0 - rho**2)
    for k in range(1, n):
        e[k] = rho * e[k - 1] + w[k]
    return e


def test_correlations_are_the_textbook_sums():
    rng = np.random.default_rng(0)
    e, u = rng.normal(size=50), rng.normal(size=50)
    ec, uc = e - e.mean(), u - u.mean()
    r = rs.autocorrelation(e, 5)
    assert r[2] == pytest.approx(ec[:-3] @ ec[3:] / (ec @ ec))
    c = rs.cross_correlation(e, u, 5)
    assert c[0] == pytest.approx(np.corrcoef(e, u)[0, 1])
    assert c[4] == pytest.approx(ec[4:] @ uc[:-4] / np.sqrt((ec @ ec) * (uc @ uc)))
    # The residual now against the input before: a residual that copies the input two
    # samples late correlates at lag 2.
    assert np.argmax(rs.cross_correlation(np.roll(u, 2), u, 5)) == 2
    assert np.all(np.isnan(rs.cross_correlation(e, np.ones(50), 3)))


def test_the_bound_shares_the_false_alarm_rate_among_the_lags():
    n = 400
    one = rs.whiteness_bound(n, 1, 0.05)
    assert one == pytest.approx(scipy.stats.norm.isf(0.025) / np.sqrt(n))
    many = rs.whiteness_bound(n, 51, 0.05)
    per_test = 2 * scipy.stats.norm.sf(many * np.sqrt(n))
    assert 1 - (1 - per_test) ** 51 == pytest.approx(0.05)


@pytest.mark.parametrize("input_kind", ["white", "step"])
def test_white_residuals_are_called_white_at_the_stated_false_alarm_rate(input_kind):
    """White noise independent of the input fails at most at the stated rate (the bound
    assumes each correlation's variance 1/N; the sample's is (N - k)/N^2, so the test is
    a little conservative: about 4 % with a white input, 3.5 % with a step; measured
    over 4000 records in docs/identification.md)."""
    rng = np.random.default_rng(1)
    n, trials = 300, 800
    u = (rng.normal(size=n) if input_kind == "white"
         else np.where(np.arange(n) >= 10, 1.0, 0.0))
    alarms = sum(not rs.residual_tests({"y": rng.normal(size=n)}, {"u": u}, 25)["y"].white
                 for _ in range(trials))
    assert alarms <= scipy.stats.binom.ppf(0.999, trials, rs.FALSE_ALARM_RATE), alarms
    # ... and not a test that never fires: the false alarms do happen.
    assert alarms > 0


def test_the_rate_is_for_all_outputs_together():
    rng = np.random.default_rng(2)
    tests = rs.residual_tests({"a": rng.normal(size=200), "b": rng.normal(size=200)},
                              {"u": rng.normal(size=200), "still": np.zeros(200)}, 10)
    assert tests["a"].bound == tests["b"].bound == rs.whiteness_bound(200, 2 * (10 + 11))
    assert 1 - (1 - tests["a"].rate) ** 2 == pytest.approx(rs.FALSE_ALARM_RATE)
    assert set(tests["a"].cross_correlation) == {"u"}  # an input that never changes: none
    d = tests["a"].to_dict()
    assert {"max_autocorrelation", "max_cross_correlation", "bound", "white"} <= set(d)


def test_correlated_residuals_and_residuals_that_follow_the_input_are_not_white():
    rng = np.random.default_rng(3)
    n = 300
    u = rng.normal(size=n)
    for _ in range(20):
        colored = rs.residual_tests({"y": ar1(rng, n, 0.5)}, {"u": u}, 25)["y"]
        assert not colored.white and colored.autocorrelation_lag == 1
    late = 0.4 * np.roll(u, 3) + rng.normal(size=n)  # the input's effect left out
    test = rs.residual_tests({"y": late}, {"u": u}, 25)["y"]
    assert not test.white and test.cross_correlation_at == ("u", 3)


def test_a_record_too_short_for_the_lags_is_refused():
    assert rs.check_lags(1000, None) == rs.DEFAULT_LAGS
    assert rs.check_lags(40, None) == 40 // rs.SAMPLES_PER_LAG
    with pytest.raises(ParameterError, match=r"60 samples is too short.*25 lags.*100"):
        rs.check_lags(60, 25, "rec.csv")
    with pytest.raises(ParameterError, match="at least one lag"):
        rs.check_lags(60, 0)


def test_correlation_length_is_short_for_white_noise_and_long_for_correlated():
    rng = np.random.default_rng(4)
    n = 1000
    # White: the estimated rho is about N(0, 1/N), alpha N about 4 rho^2 N; three standard
    # deviations of rho give the most.
    assert rs.correlation_length(rng.normal(size=(n, 2))) < 1.1447 * (4 * 9) ** (1 / 3)
    rho = 0.9  # Andrews's formula for one AR(1) column, rho known
    alpha = 4 * rho**2 / ((1 - rho) ** 2 * (1 + rho) ** 2)
    assert rs.correlation_length(ar1(rng, n, rho)) == pytest.approx(
        1.1447 * (alpha * n) ** (1 / 3), rel=0.3)


def regression_coverage(rho: float, trials: int = 300, n: int = 300, seed: int = 5):
    """How often the slope's 95 % intervals cover the truth in ``y = 1 + 2 x + e`` with
    AR(1) noise ``e``: the least-squares (white) interval's and the sandwich's."""
    rng = np.random.default_rng(seed)
    t = np.arange(n)
    q = scipy.stats.t.ppf(0.975, n - 2)
    white = sandwich = 0
    for _ in range(trials):
        x = np.sin(2 * np.pi * t / 100.0) + 0.3 * rng.normal(size=n)
        X = np.column_stack([np.ones(n), x])
        y = 1.0 + 2.0 * x + (ar1(rng, n, rho) if rho else rng.normal(size=n))
        beta = np.linalg.lstsq(X, y, rcond=None)[0]
        r = X @ beta - y
        sd = np.sqrt(r @ r / (n - 2) * np.linalg.inv(X.T @ X)[1, 1])
        g = rs.scores(X, r, 1)
        cov = rs.sandwich_covariance(X, g, min(rs.correlation_length(g), n / 4))
        white += abs(beta[1] - 2.0) <= q * sd
        sandwich += abs(beta[1] - 2.0) <= q * np.sqrt(cov[1, 1])
    return white, sandwich


def test_sandwich_intervals_cover_like_the_jacobians_when_the_residuals_are_white():
    trials = 300
    white, sandwich = regression_coverage(0.0, trials)
    low, high = scipy.stats.binom.ppf([0.0005, 0.9995], trials, 0.95)
    assert low <= white <= high and low <= sandwich <= high, (white, sandwich)


def test_sandwich_intervals_allow_for_correlated_residuals_the_white_ones_do_not():
    """AR(1) noise, rho 0.7: the white interval covers far less than 95 %; the sandwich
    much more (it still falls short in a record this short: about 90 %, the known
    small-sample bias of the Newey-West estimator, docs/identification.md)."""
    trials = 300
    white, sandwich = regression_coverage(0.7, trials)
    low = scipy.stats.binom.ppf(0.0005, trials, 0.95)
    assert white < low  # the white interval fails
    assert sandwich > white + (trials - white) / 2  # the sandwich closes most of the gap


def test_circular_blocks_are_runs_of_consecutive_samples():
    rng = np.random.default_rng(6)
    idx = rs.circular_block_indices(rng, 103, 10)
    assert idx.shape == (103,) and idx.min() >= 0 and idx.max() < 103
    steps = np.diff(idx.reshape(-1)[:100].reshape(10, 10), axis=1) % 103
    assert np.all(steps == 1)
    assert len(set(rs.circular_block_indices(rng, 50, 1))) < 50  # 1: with replacement
