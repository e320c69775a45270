"""Whether a fit's residuals are white, and intervals that do not assume they are.

The residual tests of system identification (Ljung, *System Identification*, 2nd ed.,
section 16.6): the residuals' autocorrelation and their cross-correlation with each input
over a stated range of lags, against the bound white noise stays within. And, for a fit
whose residuals are correlated, a sandwich (heteroscedasticity and autocorrelation
consistent, Newey-West) covariance of the estimates and the block length of a block
bootstrap. statsmodels has these but is not a dependency: they are written here with
numpy and scipy.stats, a few lines each. Reasoning in ``docs/identification.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

# scipy loads its submodules when first read (docs/sweeps.md).
import scipy

from ..errors import ParameterError

__all__ = ["DEFAULT_LAGS", "FALSE_ALARM_RATE", "RHO_CAP", "SAMPLES_PER_LAG", "ResidualTest",
           "autocorrelation", "check_lags", "circular_block_indices", "correlation_length",
           "cross_correlation", "residual_tests", "sandwich_covariance", "scores",
           "whiteness_bound"]

#: Lags tested when none are asked (System Identification Toolbox's ``resid`` default),
#: fewer on a record too short for them (:data:`SAMPLES_PER_LAG`).
DEFAULT_LAGS = 25
#: A correlation at lag ``M`` needs at least this many samples per lag (Box and Jenkins:
#: autocorrelations up to a quarter of the record); also the longest sandwich bandwidth
#: and bootstrap block, as a share of the record.
SAMPLES_PER_LAG = 4
#: The rate at which a fit whose structure is right is called inadequate: all the lags of
#: all its outputs together (Sidak's correction shares it among them).
FALSE_ALARM_RATE = 0.05
#: The largest first-order autocorrelation the bandwidth rule takes (Andrews's AR(1)
#: plug-in grows without bound as it nears 1).
RHO_CAP = 0.99


def check_lags(n_samples: int, lags: int | None, source: str = "record") -> int:
    """The lags to test: those asked, or :data:`DEFAULT_LAGS` (fewer on a short record).

    Parameters
    ----------
    n_samples : int
    lags : int, optional
        The lags asked (``--lags``); None for the default.
    source : str
        Where the record came from, for the message.

    Returns
    -------
    int

    Raises
    ------
    ParameterError
        On fewer than one lag, or a record with fewer than :data:`SAMPLES_PER_LAG` samples
        per lag asked.

    Examples
    --------
    >>> check_lags(500, None), check_lags(60, None), check_lags(60, 10)
    (25, 15, 10)
    """
    asked = lags is not None
    m = int(lags) if asked else min(DEFAULT_LAGS, n_samples // SAMPLES_PER_LAG)
    if asked and m < 1:
        raise ParameterError("lags", lags, "test at least one lag", "--lags")
    if n_samples < SAMPLES_PER_LAG * max(m, 1):
        need = SAMPLES_PER_LAG * max(m, 1)
        raise ParameterError("lags", m, f"a record of {n_samples} samples is too short "
                             f"for residual correlations over {max(m, 1)} lag"
                             f"{'s' if max(m, 1) > 1 else ''}: they need at least "
                             f"{SAMPLES_PER_LAG} samples a lag ({need}); ask fewer with "
                             "--lags or record longer", source)
    return m


def autocorrelation(e: np.ndarray, lags: int) -> np.ndarray:
    """The sample autocorrelation of ``e`` (its mean removed) at lags 1 to ``lags``.

    ``r(k) = sum_t e_t e_{t+k} / sum_t e_t^2``; white noise gives values of mean about
    ``-1/N`` and standard deviation about ``1/sqrt(N)``.

    Examples
    --------
    >>> autocorrelation(np.array([1.0, -1.0, 1.0, -1.0]), 2).round(3).tolist()
    [-0.75, 0.5]
    """
    e = np.asarray(e, dtype=float) - np.mean(e)
    n = e.size
    power = float(e @ e)
    if power == 0.0:
        return np.zeros(lags)
    return np.array([e[:n - k] @ e[k:] for k in range(1, lags + 1)]) / power


def cross_correlation(e: np.ndarray, u: np.ndarray, lags: int) -> np.ndarray:
    """The sample cross-correlation of residual ``e`` with input ``u`` at lags 0 to ``lags``.

    ``r(k) = sum_t e_t u_{t-k} / sqrt(sum e^2 sum u^2)`` (means removed): the residual
    now against the input ``k`` samples before, the direction a model explains. When ``e``
    is white and independent of ``u`` each value has standard deviation about
    ``1/sqrt(N)`` whatever ``u``'s own correlation. An input that never changes gives NaN.
    """
    e = np.asarray(e, dtype=float) - np.mean(e)
    u = np.asarray(u, dtype=float) - np.mean(u)
    n = e.size
    scale = math.sqrt(float(e @ e) * float(u @ u))
    if scale == 0.0:
        return np.full(lags + 1, np.nan)
    return np.array([e[k:] @ u[:n - k] for k in range(lags + 1)]) / scale


def whiteness_bound(n_samples: int, n_tests: int, rate: float = FALSE_ALARM_RATE) -> float:
    """The bound on ``|r|`` that white noise passes at ``n_tests`` lags at once.

    Each correlation of white noise is about normal, standard deviation ``1/sqrt(N)``;
    Sidak's correction gives each of ``n_tests`` the rate ``1 - (1 - rate)^(1/n_tests)``,
    so that all pass together with probability ``1 - rate`` when they are independent
    (and more often when they are not: the test is then conservative).

    Examples
    --------
    >>> round(whiteness_bound(500, 1), 4)  # one lag: the familiar 1.96/sqrt(N)
    0.0877
    """
    per_test = -math.expm1(math.log1p(-rate) / n_tests)
    return float(scipy.stats.norm.isf(per_test / 2.0)) / math.sqrt(n_samples)


@dataclass(frozen=True)
class ResidualTest:
    """The residual test of one output.

    Attributes
    ----------
    lags : int
        Autocorrelations at lags 1 to ``lags``, cross-correlations at 0 to ``lags``.
    autocorrelation : np.ndarray
        ``(lags,)``, lags 1 to ``lags``.
    cross_correlation : dict of str to np.ndarray
        Input (its column name) -> ``(lags + 1,)``, lags 0 to ``lags``; only inputs that
        change in the record.
    bound : float
        White noise keeps every value within ``+-bound`` (:func:`whiteness_bound`).
    rate : float
        The false-alarm rate of this output's verdict.
    """

    lags: int
    autocorrelation: np.ndarray
    cross_correlation: dict[str, np.ndarray]
    bound: float
    rate: float

    @property
    def max_autocorrelation(self) -> float:
        return float(np.max(np.abs(self.autocorrelation)))

    @property
    def autocorrelation_lag(self) -> int:
        """The lag of the largest autocorrelation."""
        return int(np.argmax(np.abs(self.autocorrelation))) + 1

    @property
    def max_cross_correlation(self) -> float | None:
        """The largest cross-correlation with any input (None: no input changes)."""
        if not self.cross_correlation:
            return None
        return float(max(np.max(np.abs(c)) for c in self.cross_correlation.values()))

    @property
    def cross_correlation_at(self) -> tuple[str, int] | None:
        """(input, lag) of the largest cross-correlation."""
        if not self.cross_correlation:
            return None
        name = max(self.cross_correlation,
                   key=lambda k: np.max(np.abs(self.cross_correlation[k])))
        return name, int(np.argmax(np.abs(self.cross_correlation[name])))

    @property
    def white(self) -> bool:
        """Every autocorrelation and cross-correlation within the bound."""
        cross = self.max_cross_correlation
        return self.max_autocorrelation <= self.bound and (cross is None or cross <= self.bound)

    def to_dict(self) -> dict:
        """The verdict and its numbers, for ``--json``."""
        at = self.cross_correlation_at
        return {"max_autocorrelation": self.max_autocorrelation,
                "autocorrelation_lag": self.autocorrelation_lag,
                "max_cross_correlation": self.max_cross_correlation,
                "cross_correlation_input": at[0] if at else None,
                "cross_correlation_lag": at[1] if at else None,
                "bound": self.bound, "white": self.white, "lags": self.lags,
                "false_alarm_rate": self.rate}


def residual_tests(residuals: Mapping[str, np.ndarray], inputs: Mapping[str, np.ndarray],
                   lags: int, rate: float = FALSE_ALARM_RATE) -> dict[str, ResidualTest]:
    """The residual test of each output, all of them together at the false-alarm ``rate``.

    Parameters
    ----------
    residuals : mapping of str to np.ndarray
        Output -> measured minus fitted, each of ``N`` samples.
    inputs : mapping of str to np.ndarray
        Input name -> values (an input that never changes is left out).
    lags : int
    rate : float
        The probability that white residuals, independent of the inputs, fail somewhere.

    Returns
    -------
    dict of str to ResidualTest
    """
    n = len(next(iter(residuals.values())))
    moving = {k: np.asarray(u, dtype=float) for k, u in inputs.items() if np.ptp(u) > 0}
    per_output = lags + (lags + 1) * len(moving)
    bound = whiteness_bound(n, per_output * len(residuals), rate)
    per_test = -math.expm1(math.log1p(-rate) / (per_output * len(residuals)))
    output_rate = -math.expm1(per_output * math.log1p(-per_test))
    return {name: ResidualTest(lags, autocorrelation(e, lags),
                               {k: cross_correlation(e, u, lags) for k, u in moving.items()},
                               bound, output_rate)
            for name, e in residuals.items()}


def correlation_length(series: np.ndarray) -> float:
    """How many samples apart a series' values stay correlated: Andrews's bandwidth.

    Andrews (1991, Econometrica 59, 817) for the Bartlett kernel with an AR(1) fitted to
    each column: ``1.1447 (alpha N)^(1/3)``, ``alpha = sum 4 rho^2 s^4 / ((1 - rho)^6
    (1 + rho)^2) / sum s^4 / (1 - rho)^4``. White columns give a sample or two (their
    estimated ``rho`` is about ``1/sqrt(N)``); each ``rho`` is capped at :data:`RHO_CAP`.
    The caller caps the length at a share of the record.

    Parameters
    ----------
    series : np.ndarray
        ``(N,)`` or ``(N, m)``.

    Returns
    -------
    float

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> round(correlation_length(rng.normal(size=2000)))  # white
    1
    >>> x = np.convolve(rng.normal(size=2000), np.ones(20), "same")  # a moving sum
    >>> correlation_length(x) > 20
    True
    """
    x = np.asarray(series, dtype=float)
    x = x[:, None] if x.ndim == 1 else x
    num = den = 0.0
    for a in range(x.shape[1]):
        c = x[:, a] - np.mean(x[:, a])
        lagged = float(c[:-1] @ c[:-1])
        if lagged == 0.0:
            continue
        rho = min(float(c[1:] @ c[:-1]) / lagged, RHO_CAP)
        s4 = float(np.mean((c[1:] - rho * c[:-1]) ** 2)) ** 2
        num += 4.0 * rho**2 * s4 / ((1.0 - rho) ** 6 * (1.0 + rho) ** 2)
        den += s4 / (1.0 - rho) ** 4
    if den == 0.0:
        return 0.0
    return 1.1447 * (num / den * x.shape[0]) ** (1.0 / 3.0)


def scores(jacobian: np.ndarray, residual: np.ndarray, n_outputs: int) -> np.ndarray:
    """Each sample's share of the normal equations: ``g_t = sum_k J_kt^T r_kt``.

    Parameters
    ----------
    jacobian : np.ndarray
        ``(n_outputs * N, p)``, rows output by output (the fit's residual order).
    residual : np.ndarray
        ``(n_outputs * N,)``, the same order.
    n_outputs : int

    Returns
    -------
    np.ndarray
        ``(N, p)``; their sum is zero at a least-squares estimate.
    """
    p = jacobian.shape[1]
    J = jacobian.reshape(n_outputs, -1, p)
    return np.einsum("knp,kn->np", J, residual.reshape(n_outputs, J.shape[1]))


def sandwich_covariance(jacobian: np.ndarray, score: np.ndarray, bandwidth: float
                        ) -> np.ndarray:
    """The Newey-West covariance of least-squares estimates with correlated residuals.

    ``cov = (J^T J)^-1 S (J^T J)^-1 N / (N - p)``, ``S = sum_l w_l sum_t g_t g_{t-l}^T``
    over the per-sample scores ``g_t`` (:func:`scores`), Bartlett weights
    ``w_l = 1 - |l| / (L + 1)`` for ``|l| <= L`` (Newey and West, 1987, Econometrica 55,
    703). With white residuals of equal variance it tends to ``s^2 (J^T J)^-1``, the
    Jacobian's.

    Parameters
    ----------
    jacobian : np.ndarray
        ``(n_outputs * N, p)``.
    score : np.ndarray
        ``(N, p)``.
    bandwidth : float
        ``L``, samples (0: the residuals' own variance, no correlation).

    Returns
    -------
    np.ndarray
        ``(p, p)``.
    """
    n, p = score.shape
    s = score.T @ score
    for lag in range(1, min(int(bandwidth), n - 1) + 1):
        gamma = score[lag:].T @ score[:-lag]
        s += (1.0 - lag / (bandwidth + 1.0)) * (gamma + gamma.T)
    bread = np.linalg.inv(jacobian.T @ jacobian)
    return bread @ s @ bread * (n / (n - p) if n > p else 1.0)


def circular_block_indices(rng: np.random.Generator, n: int, block: int) -> np.ndarray:
    """Sample indices of one circular block bootstrap resample (Politis and Romano, 1992).

    Blocks of ``block`` consecutive samples, each starting anywhere (wrapping round the
    end), laid end to end and cut to ``n``; ``block = 1`` is the ordinary bootstrap.

    Examples
    --------
    >>> idx = circular_block_indices(np.random.default_rng(1), 10, 4)
    >>> len(idx), bool(np.all(np.diff(idx[:4]) % 10 == 1))
    (10, True)
    """
    starts = rng.integers(0, n, size=-(-n // block))
    return ((starts[:, None] + np.arange(block)[None, :]) % n).ravel()[:n]
