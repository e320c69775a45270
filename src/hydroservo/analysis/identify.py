"""Gray-box identification from a time record: least squares through the one engine.

The record itself (columns, units, the loop its inputs drive) is :mod:`.records`. More in
``docs/identification.md``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

# scipy loads its submodules when first read (scipy.optimize.brentq): importing the
# package alone costs nothing here (docs/sweeps.md).
import scipy

from ..computer.interface import INTERFACE_KEYS
from ..errors import (
    ParameterError,
    PhysicalRangeError,
    ResultError,
    SimulationDivergedError,
    did_you_mean,
)
from ..model.plant import NO_BARRIER_RAD
from ..params import DERIVED, ParameterSet, interface_fields, parameter_fields
from ..progress import progress_bar, track
from ..sim.batch import simulate_batch
from ..sim.hybrid import build_model

# The record a fit reads (its home is .records; Record and record_from_columns stay
# importable from here, where the fit's callers have found them).
from .records import Record, record_from_columns
from .residuals import (
    FALSE_ALARM_RATE,
    SAMPLES_PER_LAG,
    ResidualTest,
    check_lags,
    circular_block_indices,
    correlation_length,
    residual_tests,
    sandwich_covariance,
    scores,
)

__all__ = ["COND_LIMIT", "DERIVED_MOVES", "Identification", "Record", "apply_free",
           "free_parameters", "identify", "log_decrement", "record_from_columns",
           "residual_correlations", "simulate_record"]

#: The base parameters each derived quantity moves when it is freed (and those it is
#: defined from, which may not be freed beside it).
DERIVED_MOVES = {"wH": ("C", "RL"), "zH": ("RL",), "KH": ("KS",)}
DERIVED_FROM = {"wH": ("C", "D", "I"), "zH": ("RL", "C", "D", "I"), "KH": ("KS", "D")}
#: Refuse a fit whose column-equilibrated Jacobian has a larger condition number: the
#: worst-determined combination of the parameters would then be known this many times
#: less well than the best one, and round-off in the simulation alone moves it.
COND_LIMIT = 1e6
#: Relative step of the central differences of the Jacobian, in the scaled parameters.
JAC_STEP = 1e-6
#: A component of the weakest direction at least this share of its largest one names a
#: parameter that trades off.
TRADE_OFF_SHARE = 0.2
#: Weighted residual that stands for a trial point the engine refuses (unstable, out of
#: range): far worse than any fit, finite so that the optimizer steps back.
PENALTY = 1e3


# --------------------------------------------------------------------------- simulation

def _scenario_arrays(record: Record, model):
    z0 = model.initial_z(inputs={"thB": NO_BARRIER_RAD,
                                 **{name: float(u[0]) for name, u in record.inputs.items()}})
    schedule = []
    for name, u in record.inputs.items():
        changes = np.flatnonzero(np.diff(u) != 0.0) + 1
        schedule += [(float(record.t[k]), name, float(u[k])) for k in changes]
    schedule.sort(key=lambda e: e[0])  # the inputs' events in time order (a stable sort)
    return z0, schedule


def simulate_record(sets: Sequence[ParameterSet], record: Record,
                    signals: Sequence[str] | None = None, on_divergence: str = "flag"
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Simulate the record's inputs on each parameter set through the one engine.

    The arm starts at rest at the origin, free of the barrier; the inputs are held between
    samples. Each set runs its own ``plant``: on the linear one the set's ideal pressure and
    current limits are dropped (the linear model); the nonlinear plant keeps its physics
    (supply, spool travel, friction, stops), and a run that leaves its physical range
    (cavitation, past the supply, a stop overrun) counts as failed.

    Parameters
    ----------
    on_divergence : {"flag", "raise"}
        ``"raise"``: a failed case raises (with what left the range, and when).

    Returns
    -------
    outputs : np.ndarray
        ``(len(sets), len(signals), n_samples)``; NaN where a case diverged.
    failed : np.ndarray
        Whether each case diverged, left the physical range or its loop is unstable.
    """
    signals = list(record.outputs) if signals is None else list(signals)
    linear = [p.replace(pressure_limit_psi=None, current_limit_mA=None)
              if p.plant == "linear" and (p.pressure_limit_psi is not None
                                          or p.current_limit_mA is not None) else p
              for p in sets]
    models = [build_model(p, record.loop, allow_unstable=True) for p in linear]
    stable = np.array([not m.unstable_poles() for m in models])
    z0, schedule = _scenario_arrays(record, models[0])
    t_end = record.dt * (record.n_samples - 1)
    out = np.full((len(sets), len(signals), record.n_samples), np.nan)
    run = [k for k in range(len(sets)) if stable[k]]
    if run:
        res = simulate_batch([models[k] for k in run], t_end, record.dt,
                             z0s=np.tile(z0, (len(run), 1)), record=signals,
                             schedule=schedule, on_divergence=on_divergence)
        for s, name in enumerate(signals):
            out[run, s, :] = res.signals[name][:, :record.n_samples]
    failed = ~stable | np.any(~np.isfinite(out), axis=(1, 2))
    return out, failed


# --------------------------------------------------------------------------- parameters

@dataclass(frozen=True)
class FreeParameter:
    """One parameter the fit moves: its unit, range and scaling.

    ``log``: the fit moves ``ln(value / start)`` (a positive quantity, relative steps);
    else ``(value - start) / scale`` (a gain that may be zero).
    """

    name: str
    unit: str
    start: float
    low: float
    high: float
    log: bool
    scale: float = 1.0

    def to_scaled(self, value: float) -> float:
        return math.log(value / self.start) if self.log else (value - self.start) / self.scale

    def from_scaled(self, u: float) -> float:
        return self.start * math.exp(u) if self.log else self.start + u * self.scale

    def bounds(self) -> tuple[float, float]:
        if self.log:
            lo = math.log(self.low / self.start) if self.low > 0 else -np.inf
            hi = math.log(self.high / self.start) if math.isfinite(self.high) else np.inf
            return lo, hi
        return self.to_scaled(self.low), (self.to_scaled(self.high)
                                          if math.isfinite(self.high) else np.inf)


def free_parameters(base: ParameterSet, names: Sequence[str]) -> list[FreeParameter]:
    """The free parameters by name, with ranges from the parameter rules of ``base``.

    Any float field of :class:`~hydroservo.params.ParameterSet` (and of its interface)
    that has a value, and the derived ``wH``, ``zH``, ``KH`` (:data:`DERIVED_MOVES`).

    Raises
    ------
    ParameterError
        On an unknown name, a name given twice, an optional limit without a value, a
        whole-number or boolean field, or a derived quantity freed beside a parameter it is
        defined from.
    """
    fields = {f.name: f for f in (*parameter_fields(), *interface_fields())}
    known = [*fields, *DERIVED_MOVES]
    out = []
    for name in names:
        if names.count(name) > 1:
            raise ParameterError(name, name, "freed twice", "--free")
        if name in DERIVED_MOVES:
            clash = [b for b in DERIVED_FROM[name] if b in names]
            if clash:
                raise ParameterError(name, name, f"defined from {', '.join(clash)}, free "
                                     f"too: free one or the other ({name} moves "
                                     f"{', '.join(DERIVED_MOVES[name])})", "--free")
            value = getattr(base, name)
            out.append(FreeParameter(name, DERIVED[name][0], value, value * 1e-3,
                                     value * 1e3, True))
            continue
        if name not in fields:
            raise ParameterError(name, name, f"no such parameter{did_you_mean(name, known)} "
                                 f"(parameters: {', '.join(known)})", "--free")
        meta = fields[name].metadata
        if meta.get("kind", "float") != "float":
            raise ParameterError(name, name, f"a {meta['kind']} setting of the interface: "
                                 "least squares moves real numbers only", "--free")
        value = getattr(base.interface if name in INTERFACE_KEYS else base, name)
        if value is None:
            raise ParameterError(name, value, "has no value in the base set (an optional "
                                 "limit that is off): give it one with --set first", "--free")
        low = meta["low"] if meta["low"] is not None else -np.inf
        high = meta["high"] if meta["high"] is not None else np.inf
        log = value > 0 and (low > 0 or (low == 0 and meta["low_open"]))
        out.append(FreeParameter(name, meta["unit"], float(value), low, high, log,
                                 scale=abs(value) if value else 1.0))
    return out


def apply_free(base: ParameterSet, values: Mapping[str, float]) -> ParameterSet:
    """``base`` with the free parameters set; derived ones move their base parameters.

    ``KH`` sets ``KS = KH D``; ``wH`` sets ``C = 2 D^2 / (I wH^2)`` and then ``RL`` so that
    zH keeps its value (the base's, or the free zH); ``zH`` sets ``RL = 1/(zH wH C)``.

    Raises
    ------
    ParameterError
        When a value breaks a parameter rule.
    """
    plain = {k: v for k, v in values.items() if k not in DERIVED_MOVES}
    q = base.replace(**plain) if plain else base
    if "KH" in values:
        q = q.replace(KS=values["KH"] * q.D)
    zH = values.get("zH", base.zH if "wH" in values else None)
    if "wH" in values:
        q = q.replace(C=2.0 * q.D**2 / (q.I * values["wH"] ** 2))
    if zH is not None:
        q = q.replace(RL=1.0 / (zH * q.wH * q.C))
    return q


# --------------------------------------------------------------------------- the fit

@dataclass
class Identification:
    """What :func:`identify` returns: estimates, intervals, the fit and the new set.

    Attributes
    ----------
    names, units : list of str
    values : np.ndarray
        The estimates, internal units.
    ci95 : np.ndarray
        ``(n, 2)`` 95 % intervals from the Jacobian: they assume white residuals.
    ci95_sandwich : np.ndarray
        ``(n, 2)`` 95 % intervals from the Newey-West sandwich covariance over
        ``sandwich_bandwidth`` lags: they allow for correlated residuals.
    ci95_bootstrap : np.ndarray or None
        ``(n, 2)`` percentile intervals of the block bootstrap (blocks of
        ``bootstrap_block`` samples).
    correlation : np.ndarray
        Correlation of the estimates.
    condition : float
        Condition number of the column-equilibrated Jacobian at the estimate.
    rms : dict of str to float
        Residual RMS per output, in the record's column unit.
    cost, nfev : float, int
        Final cost (half the sum of squared weighted residuals), evaluations.
    refused : int
        Trial points the engine could not run (unstable, outside the parameter rules, or
        outside the nonlinear plant's physical range): penalized, the fit stepped back.
    params : ParameterSet
        The identified set.
    record : Record
    fitted : dict of str to np.ndarray
        Simulated outputs of the identified set, internal units.
    residuals : dict of str to ResidualTest
        The residual test of each output (its whiteness), at the false-alarm rate
        ``false_alarm_rate`` for all outputs together.
    """

    names: list[str]
    units: list[str]
    values: np.ndarray
    ci95: np.ndarray
    correlation: np.ndarray
    condition: float
    rms: dict[str, float]
    cost: float
    nfev: int
    params: ParameterSet
    record: Record
    fitted: dict[str, np.ndarray]
    ci95_sandwich: np.ndarray | None = None
    sandwich_bandwidth: float = 0.0
    residuals: dict[str, ResidualTest] = field(default_factory=dict)
    false_alarm_rate: float = FALSE_ALARM_RATE
    ci95_bootstrap: np.ndarray | None = None
    bootstrap_values: np.ndarray | None = field(default=None, repr=False)
    bootstrap_block: int = 1
    refused: int = 0

    @property
    def adequate(self) -> bool:
        """Every output's residuals white: nothing in the record the model leaves out."""
        return all(t.white for t in self.residuals.values())

    @property
    def n_parameters(self) -> int:
        return len(self.names)

    @property
    def bic(self) -> float:
        """The Bayesian information criterion of the fit, Gaussian residuals.

        ``N sum_k ln(RSS_k / N) + (p + K) ln(K N)`` over the ``K`` outputs (each with a
        noise variance of its own, estimated): the fit's misfit plus ``ln(K N)`` for each
        fitted parameter. Lower is better; only differences between fits of the same
        record mean anything.
        """
        n, k = self.record.n_samples, len(self.fitted)
        misfit = sum(n * math.log(max(float(np.mean((self.fitted[s] - y) ** 2)), 1e-300))
                     for s, y in self.record.outputs.items())
        return misfit + (self.n_parameters + k) * math.log(k * n)

    def interval_methods(self) -> dict[str, str]:
        """How each kind of interval was made, by its key in :meth:`to_dict`."""
        out = {"ci95": "Jacobian: s^2 (J^T J)^-1, Student t; assumes white residuals",
               "ci95_sandwich": f"Newey-West sandwich, Bartlett weights over "
                                f"{self.sandwich_bandwidth:.3g} lags; allows correlated "
                                "residuals"}
        if self.bootstrap_values is not None:
            out["ci95_bootstrap"] = (f"circular block bootstrap, blocks of "
                                     f"{self.bootstrap_block} samples, "
                                     f"{self.bootstrap_values.shape[0]} refits; "
                                     "2.5 and 97.5 percentiles")
        return out

    def estimate(self, name: str) -> tuple[float, float, float]:
        """``(value, low, high)`` of one estimate (the Jacobian interval)."""
        k = self.names.index(name)
        return float(self.values[k]), float(self.ci95[k, 0]), float(self.ci95[k, 1])

    def to_dict(self) -> dict:
        """``{"estimates": ..., "fit": ..., "parameters": ...}`` for ``--json``."""
        estimates = {}
        for k, name in enumerate(self.names):
            row = {"value": float(self.values[k]), "ci95": [float(x) for x in self.ci95[k]],
                   "unit": self.units[k]}
            if self.ci95_sandwich is not None:
                row["ci95_sandwich"] = [float(x) for x in self.ci95_sandwich[k]]
            if self.ci95_bootstrap is not None:
                row["ci95_bootstrap"] = [float(x) for x in self.ci95_bootstrap[k]]
            estimates[name] = row
        fit = {"residual_rms": {self.record.columns[s]: v for s, v in self.rms.items()},
               "cost": self.cost, "nfev": self.nfev, "condition": self.condition,
               "correlation": {a: {b: float(self.correlation[i, j])
                                   for j, b in enumerate(self.names)}
                               for i, a in enumerate(self.names)},
               "n_samples": self.record.n_samples, "loop": self.record.loop,
               "plant": self.params.plant, "refused_trials": self.refused,
               "converged": True,
               "residuals": {self.record.columns[s]: t.to_dict()
                             for s, t in self.residuals.items()},
               "adequate": self.adequate, "false_alarm_rate": self.false_alarm_rate,
               "bic": self.bic, "intervals": self.interval_methods()}
        if self.bootstrap_values is not None:
            fit["bootstrap_resamples"] = int(self.bootstrap_values.shape[0])
            fit["bootstrap_block"] = self.bootstrap_block
        return {"estimates": estimates, "fit": fit, "parameters": self.params.to_dict()}


class _Problem:
    """The weighted residual of a record and a set of free parameters."""

    def __init__(self, base, record, free, measured=None):
        self.base, self.record, self.free = base, record, free
        self.signals = list(record.outputs)
        self.measured = (np.stack([record.outputs[s] for s in self.signals])
                         if measured is None else measured)
        spread = [float(np.std(m)) or float(np.max(np.abs(m))) or 1.0 for m in self.measured]
        self.sigma = np.array(spread)
        self.nfev = 0
        #: Trial points the engine refused (unstable, out of the rules or, on the nonlinear
        #: plant, out of its physical range): each got the penalty and the fit stepped back.
        self.n_refused = 0
        #: Called with the number of simulations each evaluation ran (a progress bar).
        self.on_simulations = None
        self.last_failed = None

    def params_at(self, u) -> ParameterSet:
        return apply_free(self.base, {f.name: f.from_scaled(x)
                                      for f, x in zip(self.free, u, strict=True)})

    def outputs(self, us) -> tuple[np.ndarray, np.ndarray]:
        sets, ok = [], []
        for u in us:
            try:
                sets.append(self.params_at(u))
                ok.append(True)
            except ParameterError:
                sets.append(self.base)
                ok.append(False)
        y, failed = simulate_record(sets, self.record, self.signals)
        self.nfev += len(us)
        if self.on_simulations is not None:
            self.on_simulations(len(us))
        failed = failed | ~np.array(ok)
        self.n_refused += int(np.count_nonzero(failed))
        self.last_failed = failed  # which of the last trial points the engine refused
        return y, failed

    def weighted(self, y, failed):
        r = (y - self.measured[None]) / self.sigma[None, :, None]
        r[failed] = PENALTY
        return r.reshape(len(y), -1)

    def residual(self, u):
        y, failed = self.outputs([u])
        return self.weighted(y, failed)[0]

    def jacobian(self, u, central: bool = False):
        """Finite differences of the weighted residual: one batch of perturbed cases.

        Forward differences while the optimizer walks (one case per parameter), central
        ones for the intervals (two per parameter; the engine is exact, so only round-off
        and the step's curvature limit them).
        """
        n = len(u)
        steps = JAC_STEP * np.maximum(1.0, np.abs(u))
        signs = (1.0, -1.0) if central else (1.0,)
        us = [] if central else [np.array(u, dtype=float)]
        for j in range(n):
            for sign in signs:
                v = np.array(u, dtype=float)
                v[j] += sign * steps[j]
                us.append(v)
        r = self.weighted(*self.outputs(us))
        if central:
            cols = [(r[2 * j] - r[2 * j + 1]) / (2 * steps[j]) for j in range(n)]
        else:
            cols = [(r[j + 1] - r[0]) / steps[j] for j in range(n)]
        return np.stack(cols, axis=1)


def _check_identifiable(J, names, where):
    norms = np.linalg.norm(J, axis=0)
    dead = [n for n, v in zip(names, norms, strict=True) if not v > 0]
    if dead:
        raise ResultError(f"cannot identify {', '.join(dead)} from this record: the "
                          f"outputs do not depend on {'it' if len(dead) == 1 else 'them'} "
                          f"({where})")
    s, vt = np.linalg.svd(J / norms, full_matrices=False)[1:]
    cond = float(s[0] / s[-1]) if s[-1] > 0 else math.inf
    if cond > COND_LIMIT:
        v = np.abs(vt[-1])
        trade = [n for n, x in zip(names, v, strict=True) if x >= TRADE_OFF_SHARE * v.max()]
        raise ResultError(f"cannot identify {', '.join(names)} from this record: "
                          f"{' and '.join(trade)} trade off against each other (the "
                          f"Jacobian's condition number is {cond:.3g} {where}, limit "
                          f"{COND_LIMIT:.0e}); fix one of them or record an output that "
                          "tells them apart")
    return cond


def _solve(problem, u0, bounds, max_nfev):
    res = scipy.optimize.least_squares(problem.residual, u0, jac=problem.jacobian,
                                       bounds=bounds, x_scale=1.0, max_nfev=max_nfev,
                                       xtol=1e-9, ftol=1e-9, gtol=1e-9)
    at_bound = [f"{f.name} = {f.from_scaled(x):.6g} {f.unit}".rstrip()
                for f, x, a in zip(problem.free, res.x, res.active_mask, strict=True) if a]
    if res.status <= 0 or at_bound:
        why = (f"did not converge ({res.message})" if res.status <= 0 else
               "ended at the edge of the parameter rules")
        bound = (f"; at a bound: {', '.join(at_bound)}" if at_bound else
                 "; no parameter at a bound")
        raise ResultError(f"the fit {why} after {res.nfev} evaluations; last cost "
                          f"{res.cost:.6g}{bound}. No estimates are reported")
    return res


def identify(record: Record, base: ParameterSet, free: Sequence[str],
             bootstrap: int = 0, seed: int = 0, max_nfev: int | None = 100,
             progress: bool = False, lags: int | None = None,
             block: int | None = None) -> Identification:
    """Fit the free parameters so that the simulated outputs match the record.

    Weighted least squares (:func:`scipy.optimize.least_squares`) of the simulated outputs
    to the measured ones, each output weighted by its residual noise (estimated from a
    first fit), through the one engine; parameters scaled (logarithms of positive ones),
    bounded by the parameter rules. Then the residual test of each output
    (:mod:`.residuals`: whiteness, at :data:`~.residuals.FALSE_ALARM_RATE` for the fit)
    and, beside the Jacobian's intervals, sandwich intervals that allow for correlated
    residuals.

    Parameters
    ----------
    record : Record
        From :func:`hydroservo.analysis.records.read_record` or :func:`record_from_columns`.
    base : ParameterSet
        The set the fit starts from; the parameters not freed keep its values.
    free : sequence of str
        The parameters to fit (:func:`free_parameters`).
    bootstrap : int
        Block-bootstrap resamples for percentile intervals (0: none).
    seed : int
        Seed of the bootstrap.
    max_nfev : int, optional
        Most iterations of the optimizer.
    progress : bool
        Show bars for the fit (simulations run) and the bootstrap on a terminal.
    lags : int, optional
        Lags of the residual test (:func:`~.residuals.check_lags`: 25, fewer on a short
        record).
    block : int, optional
        The bootstrap's block length, samples; by default the residuals' correlation
        length (:func:`~.residuals.correlation_length`: a sample or two when they are white).

    Returns
    -------
    Identification

    Raises
    ------
    ParameterError
        On an unknown free parameter, fewer samples than parameters, or a record too
        short for the lags asked.
    ResultError
        When the record cannot identify the free set (naming the parameters that trade
        off), or the fit does not converge (with its last cost and any parameter at a
        bound).
    """
    free = list(free)
    if not free:
        raise ParameterError("free", "", "name at least one parameter to fit", "--free")
    fp = free_parameters(base, free)
    n_data = record.n_samples * len(record.outputs)
    if record.n_samples <= len(fp):
        raise ParameterError("t_s", record.n_samples, f"{record.n_samples} samples for "
                             f"{len(fp)} free parameters: a fit needs more samples than "
                             "parameters", record.source)
    lags = check_lags(record.n_samples, lags, record.source)
    problem = _Problem(base, record, fp)
    lo, hi = zip(*(f.bounds() for f in fp), strict=True)
    u0 = np.zeros(len(fp))
    show = progress and sys.stderr.isatty()
    with progress_bar("sim", enabled=show, transient=True) as bar:
        # The total is unknown: each solver evaluation runs one case, each Jacobian one per
        # parameter (two for the intervals'); the bar counts simulations as they run.
        task = bar.add_task("least squares", total=None)
        problem.on_simulations = lambda n: bar.advance(task, n)
        res = _fit(problem, record, base, free, u0, (np.array(lo), np.array(hi)), max_nfev)
        J = problem.jacobian(res.x, central=True)
        problem.on_simulations = None
    _check_interior(problem, res.x, problem.last_failed)
    cond = _check_identifiable(J, free, "at the estimate")
    dof = n_data - len(fp)
    s2 = 2.0 * res.cost / dof
    cov = s2 * np.linalg.inv(J.T @ J)
    sd = np.sqrt(np.diag(cov))
    q = float(scipy.stats.t.ppf(0.975, dof))
    values = np.array([f.from_scaled(x) for f, x in zip(fp, res.x, strict=True)])
    _check_determined(fp, values, [[x - q * s, x + q * s] for x, s in zip(res.x, sd,
                                                                          strict=True)])
    ci = np.array([[f.from_scaled(x - q * s), f.from_scaled(x + q * s)]
                   for f, x, s in zip(fp, res.x, sd, strict=True)])
    corr = cov / np.outer(sd, sd)
    params = problem.params_at(res.x).replace(name=f"{base.name}-identified")
    y, failed = simulate_record([params], record, problem.signals)
    if failed[0]:
        raise ResultError(f"the fit ended on a set that cannot simulate this record "
                          f"({_why_failed(params, record)}). No estimates are reported")
    fitted = {s: y[0, k] for k, s in enumerate(problem.signals)}
    rms = {s: float(np.sqrt(np.mean((fitted[s] - record.outputs[s]) ** 2))
                    / record.factors[s]) for s in problem.signals}
    tests = residual_tests({s: record.outputs[s] - fitted[s] for s in problem.signals},
                           {record.columns[k]: u for k, u in record.inputs.items()}, lags)
    # The sandwich: the scores' correlation length, at most a quarter of the record.
    g = scores(J, res.fun, len(problem.signals))
    longest = record.n_samples / SAMPLES_PER_LAG
    bandwidth = min(correlation_length(g), longest)
    sd_hac = np.sqrt(np.diag(sandwich_covariance(J, g, bandwidth)))
    ci_hac = np.array([[f.from_scaled(x - q * s), f.from_scaled(x + q * s)]
                       for f, x, s in zip(fp, res.x, sd_hac, strict=True)])
    out = Identification(free, [f.unit for f in fp], values, ci, corr, cond, rms,
                         float(res.cost), int(problem.nfev), params, record, fitted,
                         ci95_sandwich=ci_hac, sandwich_bandwidth=float(bandwidth),
                         residuals=tests, refused=problem.n_refused)
    if bootstrap:
        weighted = res.fun.reshape(len(problem.signals), -1).T
        out.bootstrap_block = (int(block) if block else
                               max(1, round(min(correlation_length(weighted), longest))))
        out.bootstrap_values = _bootstrap(problem, res.x, y[0], bootstrap, seed,
                                          (np.array(lo), np.array(hi)), max_nfev, progress,
                                          out.bootstrap_block)
        out.ci95_bootstrap = np.percentile(out.bootstrap_values, [2.5, 97.5], axis=0).T
    return out


def _check_interior(problem, u, failed):
    """Refuse an estimate at the edge of what the model runs: a central-difference step of
    the interval's Jacobian (``failed``: which of those trial points were refused) leaves
    a free parameter's bounds, breaks another parameter's rule (a freed wH moves C), or
    makes the loop unstable. Its interval would come from the penalty's jump, zero wide,
    and the optimizer's own at-bound flag misses a bound it stops just short of."""
    steps = JAC_STEP * np.maximum(1.0, np.abs(u))
    for j, f in enumerate(problem.free):
        lo, hi = f.bounds()
        for k, sign in enumerate((1.0, -1.0)):
            v = np.array(u, dtype=float)
            v[j] += sign * steps[j]
            value = f.from_scaled(float(u[j]))
            at = f"{f.name} = {value:.6g} {f.unit}".rstrip()
            if not lo <= v[j] <= hi:
                edge = f.low if sign < 0 else f.high
                why = f"{at} is at its bound {edge:.6g}"
            elif not failed[2 * j + k]:
                continue
            else:
                try:
                    q = problem.params_at(v)
                except ParameterError as exc:
                    held = getattr(problem.params_at(u), exc.key, None)
                    moved = "" if exc.key == f.name else f" (which {f.name} moves)"
                    why = (f"{at} puts {exc.key}{moved} at the edge of its rule"
                           + (f", {exc.key} = {held:.6g}" if isinstance(held, float) else "")
                           + f" ({exc.rule})")
                else:
                    step = "up" if sign > 0 else "down"
                    why = f"{at}: a step {step} fails ({_why_failed(q, problem.record)})"
            raise ResultError(f"the fit ended at the edge of what the model can run: {why}. "
                              "The record asks for a value beyond it, so the estimate and "
                              "its interval would say nothing. No estimates are reported")


def _check_determined(free, values, scaled_ci):
    """Refuse an interval that reaches beyond the free parameter's range: the record leaves
    the parameter undetermined (a flat direction of the fit, an output that does not
    move with it), however finite the numbers look. Checked in the fit's own (scaled)
    units, before the interval is turned into values (an exponent past the float range
    overflowed there)."""
    for f, value, (low, high) in zip(free, values, scaled_ci, strict=True):
        lo, hi = f.bounds()
        if low < lo or high > hi or not (math.isfinite(low) and math.isfinite(high)):
            unit = f" {f.unit}" if f.unit else ""
            raise ResultError(
                f"the record does not determine {f.name}: its 95 % interval "
                f"[{_value_of(f, low):.3g}, {_value_of(f, high):.3g}]{unit} around "
                f"{value:.6g} reaches beyond the range the model allows it, "
                f"[{f.low:.3g}, {f.high:.3g}] (the outputs hardly move with it). "
                "Record an output that does, or fix it. No estimates are reported")


def _value_of(f, u: float) -> float:
    """A scaled value as the parameter's, infinite where it overflows."""
    try:
        return f.from_scaled(u)
    except OverflowError:
        return math.inf


def _fit(problem, record, base, free, u0, bounds, max_nfev):
    """The least-squares fit from ``u0``: checked start, then reweighted per output."""
    if problem.outputs([u0])[1][0]:
        raise ResultError(f"the start set {base.name!r} cannot simulate this record "
                          f"({_why_failed(base, record)}): start from another set")
    _check_identifiable(problem.jacobian(u0), free, "at the start")
    res = _solve(problem, u0, bounds, max_nfev)
    if len(record.outputs) > 1:
        # Weight each output by its own residual noise, then fit again from there.
        r = res.fun.reshape(len(problem.signals), -1) * problem.sigma[:, None]
        # A floor far below any real noise keeps a noise-free output's weight finite.
        problem.sigma = np.maximum(np.sqrt(np.mean(r**2, axis=1)), 1e-12 * problem.sigma)
        res = _solve(problem, res.x, bounds, max_nfev)
    return res


def _why_failed(p: ParameterSet, record: Record) -> str:
    """Why the record's simulation on ``p`` fails, for a message."""
    try:
        failed = simulate_record([p], record, on_divergence="raise")[1][0]
    except PhysicalRangeError as exc:
        return f"the nonlinear plant leaves its physical range: {exc}"
    except SimulationDivergedError:
        failed = True
    return "its loop is unstable or the run diverges" if failed else "it ran this time"


def _bootstrap(problem, u_hat, y_hat, n, seed, bounds, max_nfev, progress, block):
    """Refit ``n`` records made of the fit plus its residuals resampled in blocks.

    A circular block bootstrap: blocks of ``block`` consecutive samples, the same samples
    for every output (their correlation in time and with each other kept); ``block = 1``
    is the ordinary residual bootstrap.
    """
    rng = np.random.default_rng(seed)
    resid = problem.measured - y_hat
    fp = problem.free
    values = np.empty((n, len(fp)))
    rows = track(range(n), "bootstrap", n, "fit") if progress else range(n)
    for b in rows:
        fake = y_hat + resid[:, circular_block_indices(rng, resid.shape[1], block)]
        sub = _Problem(problem.base, problem.record, fp, measured=fake)
        sub.sigma = problem.sigma
        res = _solve(sub, u_hat, bounds, max_nfev)
        values[b] = [f.from_scaled(x) for f, x in zip(fp, res.x, strict=True)]
    return values


# --------------------------------------------------------------------------- by eye

def log_decrement(t: np.ndarray, y: np.ndarray) -> dict[str, float]:
    """wH and zH read as the thesis read them off a strip chart: the logarithmic decrement.

    The first peak of the impulse response and the trough after it: their ratio gives the
    half-period decrement ``delta/2 = ln |y1 / y2|`` and their spacing the half damped
    period; ``zH = delta / sqrt(4 pi^2 + delta^2)``, ``wH = wd / sqrt(1 - zH^2)``.

    Returns
    -------
    dict
        ``decrement``, ``period_s``, ``zH``, ``wH_rad_s``, ``peak_s``, ``trough_s``.

    Raises
    ------
    ResultError
        When the trace has no peak followed by a trough (nothing rings).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    k1 = int(np.argmax(y))
    k2 = k1 + int(np.argmin(y[k1:]))
    if not 0 < k1 < k2 < len(y) - 1 or not y[k2] < 0:
        raise ResultError("the impulse response does not ring (no peak followed by an "
                          "undershoot): the log-decrement reading needs an oscillation")
    # The eye reads the middle of the trace's band: a parabola through a tenth of the half
    # period either side of each extremum.
    half = max(1, (k2 - k1) // 10)
    t1, y1 = _vertex(t, y, k1, half)
    t2, y2 = _vertex(t, y, k2, half)
    return decrement_reading(2.0 * math.log(abs(y1 / y2)), 2.0 * (t2 - t1)) | {
        "peak_s": t1, "trough_s": t2}


def decrement_reading(decrement: float, period_s: float) -> dict[str, float]:
    """zH and wH from a decrement per period and a damped period (the by-eye formulas)."""
    zH = decrement / math.sqrt(4.0 * math.pi**2 + decrement**2)
    wH = 2.0 * math.pi / period_s / math.sqrt(1.0 - zH**2)
    return {"decrement": decrement, "period_s": period_s, "zH": zH, "wH_rad_s": wH}


def _vertex(t, y, k, half):
    """The extremum near sample ``k``: a least-squares parabola over ``k +- half``."""
    lo, hi = max(0, k - half), min(len(y), k + half + 1)
    if hi - lo < 3:
        return float(t[k]), float(y[k])
    x = t[lo:hi] - t[k]
    c2, c1, c0 = np.polyfit(x, y[lo:hi], 2)
    if c2 == 0:
        return float(t[k]), float(y[k])
    x0 = float(np.clip(-c1 / (2 * c2), x[0], x[-1]))
    return float(t[k] + x0), float(c0 + c1 * x0 + c2 * x0**2)


# --------------------------------------------------------------------------- files

def fitted_columns(fit: Identification) -> dict[str, np.ndarray]:
    """Time, each measured output and its fit, in the record's column units (for plots)."""
    rec = fit.record
    out = {"t_s": rec.t}
    for s in rec.outputs:
        col = rec.columns[s]
        out[col] = rec.outputs[s] / rec.factors[s]
        out[f"{col}_fit"] = fit.fitted[s] / rec.factors[s]
    return out



def residual_correlations(fit: Identification) -> dict:
    """The residual test's arrays by column name, for :func:`~hydroservo.plots.identify.
    residual_plot`: ``autocorrelation``, ``cross_correlation``, ``bound``, ``white``."""
    cols = fit.record.columns
    tests = fit.residuals
    return {"autocorrelation": {cols[s]: t.autocorrelation for s, t in tests.items()},
            "cross_correlation": {cols[s]: t.cross_correlation for s, t in tests.items()},
            "bound": max(t.bound for t in tests.values()),
            "white": {cols[s]: t.white for s, t in tests.items()}}
