"""Calibration from categorical observations: maximum likelihood over the barrier placement.

More in ``docs/calibration.md``.
"""

from __future__ import annotations

import csv
import itertools
import math
import time
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.stats

from ..computer.interface import INTERFACE_KEYS
from ..computer.scaling import CALIBRATION_RUNS
from ..errors import (
    HydroservoError,
    LimitError,
    ParameterError,
    SettingError,
    UnstableDesignError,
    VacuousResultError,
)
from ..files import check_unique_columns
from ..model.physics import RATED_TORQUE
from ..params import DERIVED, ParameterSet, parameter_fields, parameter_keys
from ..progress import track
from ..units import parse_value
from .collisions import CollisionCase, placed_collisions
from .limitcycle import COLLISION_PLACEMENTS, PLACEMENT_START_RAD
from .poles import contact_poles, min_damping

__all__ = ["FLAT_TOLERANCE", "MAX_CALIBRATION_RUNS", "MAX_SCAN_POINTS", "PREDICTION_FGS",
           "PREDICTION_RATES", "TORQUE_SHARES", "Calibration", "GridCalibration",
           "ModelComparison", "Observation", "calibrate", "calibrate_grid",
           "calibration_summary", "calibration_table", "compare_nested", "flat_directions",
           "free_overrides", "friction_comparison", "grid_summary", "hunting_shares",
           "hunting_shares_at", "likelihood_interval", "log_likelihood", "predicted_shares",
           "prediction_rows", "prediction_summary", "read_observations", "region_threshold",
           "scan_values"]

#: How often each run of the calibration table was seen (spec/experiments.md: run E
#: "limit cycle (two runs)"; every other row once).
CALIBRATION_REPEATS = {"E": 2}

#: Simulated time of each calibration collision, s (the digital rig's collision default).
CALIBRATION_DURATION_S = 3.0

#: Level of the likelihood-ratio interval, and its threshold on 2 (l_max - l): the 0.95
#: quantile of chi-square with one degree of freedom (Wilks), scipy.stats.chi2.ppf(0.95, 1).
LR_LEVEL = 0.95
LR_THRESHOLD = 3.841458820694124

#: Default scan of each parameter calibrate knows a range for (else a factor of two either
#: side of the set's value, log-spaced).
DEFAULT_RANGES = {"zH": (1.0, 2.5)}
DEFAULT_POINTS = 31

#: Free names that stand for a torque of the set as a share of the actuator's rated torque
#: (1680 lbf in at 1000 psi): the vane seal's Coulomb and breakaway friction.
TORQUE_SHARES = {"Tc_share": "Tc", "Ts_share": "Ts"}
#: Default scan of each friction share (explicit values: zero, the model without friction,
#: and a few tenths of a percent). Measured on the worn set's nonlinear plant, 2 % Coulomb
#: and 3 % breakaway (the nonlinear-effects experiment's plausible seal) already stop
#: every run from hunting at every zH from 1.25 to 2 (the observations become
#: impossible), and 0.5 % / 0.75 % leaves only runs D and E hunting, at 1 and 3
#: placements of 16 (zH 1.25): the shares that matter are small.
DEFAULT_GRIDS = {"Tc_share": (0.0, 0.001, 0.002, 0.005),
                 "Ts_share": (0.0, 0.001, 0.002, 0.003, 0.0075)}
#: Two log-likelihoods closer than this are equal (a flat direction, :func:`flat_directions`).
FLAT_TOLERANCE = 1e-9
#: The longest scan ``calibrate --points`` takes, and the most simulated collisions a
#: calibration may run (observed runs x scan points x placements; the default table's
#: 5 x 31 x 16 is 2,480, a 3 s collision each): both refused before anything runs.
MAX_SCAN_POINTS = 1000
MAX_CALIBRATION_RUNS = 100_000

#: Columns of an observation table (CSV header, keys of a TOML ``[[run]]``); any other
#: column is a parameter set for that run.
RUN_COLUMNS = ("run", "rate_rad_s", "FG", "limit_cycle", "count")


@dataclass(frozen=True)
class Observation:
    """One run of the rig: its settings and whether it limit-cycled.

    Attributes
    ----------
    run : str
        Its label.
    rate : float
        Commanded rate, rad/s.
    FG : float
        Force gain, rad/(s lbf) (realised by the nearest force shift).
    limit_cycle : bool
        What was seen.
    count : int
        How many times it was run with that outcome.
    overrides : tuple of (str, object)
        Parameters set for this run only.
    source : str
        Where it was read (``file:line``).
    """

    run: str
    rate: float
    FG: float
    limit_cycle: bool
    count: int = 1
    overrides: tuple[tuple[str, object], ...] = ()
    source: str = ""


def calibration_table() -> tuple[Observation, ...]:
    """The calibration rows A-E of spec/experiments.md (run E counted twice)."""
    return tuple(Observation(run, rate, fg, seen, CALIBRATION_REPEATS.get(run, 1), (),
                             "spec/experiments.md, calibration table")
                 for run, rate, fg, seen in CALIBRATION_RUNS)


def _observation(row: dict, where, label: str) -> Observation:
    """One run from a row of strings or TOML values; ``where(key)`` says where it was."""
    missing = [c for c in RUN_COLUMNS[1:4] if c not in row or row[c] in ("", None)]
    if missing:
        raise SettingError(f"{where(missing[0])}: run {label}: no value for "
                           f"{', '.join(missing)} (columns: {', '.join(RUN_COLUMNS)})")
    rate = parse_value(row["rate_rad_s"], "rad/s", "rate_rad_s", where("rate_rad_s"),
                       low=0.0, low_open=True)
    fg = parse_value(row["FG"], "rad/(s*lbf)", "FG", where("FG"), low=0.0, low_open=True)
    seen = parse_value(row["limit_cycle"], "", "limit_cycle", where("limit_cycle"),
                       kind="bool")
    count = row.get("count")
    count = 1 if count in (None, "") else parse_value(count, "", "count", where("count"),
                                                      kind="int", low=1)
    known = parameter_keys()
    overrides = []
    for key, value in row.items():
        if key in RUN_COLUMNS or value in ("", None):
            continue
        if key not in known:
            raise SettingError(f"{where(key)}: column {key!r} is neither a run column "
                               f"({', '.join(RUN_COLUMNS)}) nor a parameter")
        overrides.append((key, value))
    return Observation(str(row.get("run") or label), float(rate), float(fg), bool(seen),
                       int(count), tuple(overrides), where("run"))


def read_observations(path: str | Path) -> tuple[Observation, ...]:
    """Runs of the rig from a CSV (header row) or TOML (``[[run]]`` tables) file.

    Columns: ``run`` (label), ``rate_rad_s``, ``FG`` (rad/(s lbf)), ``limit_cycle``
    (yes/no), optionally ``count`` (times seen) and any parameter of the set for that run
    (``update_hz``, ``KC`` ...). Values may carry units (``"32.4 mrad/s"``).

    Raises
    ------
    SettingError
        Naming the file, the line and the column of a bad or missing value.
    ParameterError
        A bad parameter value of a run (checked when the run is set up).
    """
    path = Path(path)
    if not path.is_file():
        raise SettingError(f"runs file {path}: does not exist")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SettingError(f"runs file {path}: cannot read it as UTF-8 text ({exc})") from None
    runs: list[Observation] = []
    if path.suffix.lower() == ".toml":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise SettingError(f"runs file {path}: not valid TOML: {exc}") from None
        tables = data.get("run")
        if not isinstance(tables, list) or not tables or set(data) - {"run"}:
            raise SettingError(f"runs file {path}: expected [[run]] tables only (keys "
                               f"{', '.join(RUN_COLUMNS)} and parameters)")
        headers = [n for n, line in enumerate(text.splitlines(), 1)
                   if line.strip().startswith("[[run]]")]
        for i, table in enumerate(tables):
            line = headers[i] if i < len(headers) else 0

            def where(key, line=line, i=i):
                return f"{path}:{line}: [[run]] {i + 1}, key {key!r}"

            runs.append(_observation(table, where, str(i + 1)))
    else:
        lines = text.splitlines()
        reader = csv.reader(lines)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise SettingError(f"runs file {path}: empty (a header row "
                               f"{','.join(RUN_COLUMNS)} first)") from None
        try:
            check_unique_columns(header, f"runs file {path}:1")
        except HydroservoError as exc:
            raise SettingError(str(exc)) from None
        for i, row in enumerate(reader, start=2):
            if not any(c.strip() for c in row):
                continue
            if len(row) != len(header):
                raise SettingError(f"{path}:{i}: {len(row)} fields, the header has "
                                   f"{len(header)}")
            values = dict(zip(header, (c.strip() for c in row), strict=True))

            def where(key, i=i):
                col = header.index(key) + 1 if key in header else 0
                return f"{path}:{i}:{col} (column {key!r})" if col else f"{path}:{i}"

            runs.append(_observation(values, where, str(i - 1)))
    if not runs:
        raise SettingError(f"runs file {path}: holds no runs")
    return tuple(runs)


def _free_value_checked(p: ParameterSet, name: str) -> float:
    """The set's value of the free parameter; refuse one calibrate cannot vary."""
    fields = {f.name for f in parameter_fields()}
    if name in TORQUE_SHARES:
        return float(getattr(p, TORQUE_SHARES[name]) / RATED_TORQUE)
    if name == "zH" or name in fields or name in INTERFACE_KEYS:
        value = getattr(p, name) if name in fields or name in DERIVED else \
            getattr(p.interface, name)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(name, value, "calibrate varies a number; this one is not")
        return float(value)
    raise ParameterError(name, "", "not a parameter calibrate can free (a field of the set, "
                         "an interface field, zH, or a friction share Tc_share, Ts_share)")


def free_overrides(values: Mapping[str, float]) -> dict[str, float]:
    """The set's overrides for values of free names (a torque share becomes its torque).

    >>> free_overrides({"zH": 1.3, "Tc_share": 0.01})
    {'zH': 1.3, 'Tc': 16.8}
    """
    return {TORQUE_SHARES.get(k, k): (float(v) * RATED_TORQUE if k in TORQUE_SHARES
                                       else float(v)) for k, v in values.items()}


def hunting_shares(p: ParameterSet, observations: Sequence[Observation], name: str,
                   values, n_placements: int = COLLISION_PLACEMENTS,
                   duration_s: float = CALIBRATION_DURATION_S,
                   first_barrier_rad: float = PLACEMENT_START_RAD, progress: bool = True,
                   admit_unstable_contact: bool = False
                   ) -> tuple[np.ndarray, list[str | None]]:
    """Each run's share of hunting barrier placements at each value of one parameter.

    Every run is the rig collision's verdict (:func:`~.collisions.placed_collisions`) at
    ``n_placements`` placements spread over one D/A step.

    Returns
    -------
    shares : np.ndarray
        ``(len(values), len(observations))``; NaN rows where the set is inadmissible.
    reasons : list of str or None
        Per value, why it is inadmissible (an unstable loop, a diverged run) or None.
    """
    return hunting_shares_at(p, observations, [{name: float(v)} for v in values],
                             n_placements, duration_s, first_barrier_rad,
                             f"likelihood over {name}" if progress else None,
                             admit_unstable_contact=admit_unstable_contact)


def hunting_shares_at(p: ParameterSet, observations: Sequence[Observation],
                      points: Sequence[Mapping[str, float]],
                      n_placements: int = COLLISION_PLACEMENTS,
                      duration_s: float = CALIBRATION_DURATION_S,
                      first_barrier_rad: float = PLACEMENT_START_RAD,
                      progress: str | None = None, refusals_inadmissible: bool = False,
                      admit_unstable_contact: bool = False
                      ) -> tuple[np.ndarray, list[str | None]]:
    """Each run's share of hunting placements at each point (free names to values).

    :func:`hunting_shares` at points of several free parameters (:func:`free_overrides`:
    a friction share is set as its torque). A point whose values the set refuses (a
    breakaway below the Coulomb friction) is inadmissible with the refusal as its reason,
    and is not simulated.

    Parameters
    ----------
    progress : str, optional
        The progress bar's label (None: no bar).
    refusals_inadmissible : bool
        A point the set refuses is inadmissible (default: the refusal is raised).
    admit_unstable_contact : bool
        On the nonlinear plant, run a point whose contact loop is unstable in its
        linearization at null (default: inadmissible, the rule the engine applies to the
        linear plant; the nonlinear plant's orifices bound that mode's growth, so it runs
        and oscillates at the contact resonance, ``docs/calibration.md``).

    Returns
    -------
    shares : np.ndarray
        ``(len(points), len(observations))``; NaN rows where the set is inadmissible.
    reasons : list of str or None
    """
    points = list(points)
    shares = np.full((len(points), len(observations)), np.nan)
    reasons: list[str | None] = []
    items = track(points, progress, len(points), unit="point") if progress else points
    for i, point in enumerate(items):
        try:
            q = p.with_overrides(free_overrides(point), source=f"calibrate {', '.join(point)}")
        except ParameterError as exc:
            if not refusals_inadmissible:
                raise
            reasons.append(f"refused: {exc}")
            continue
        if q.plant == "nonlinear" and not admit_unstable_contact:
            damping = min_damping(contact_poles(q))
            if damping <= 0:
                reasons.append(f"the contact loop is unstable in its linearization at null "
                               f"(damping {damping:.3g}), as the linear plant's engine "
                               "refuses it")
                continue
        cases = []
        for ob in observations:
            po = q.with_overrides(dict(ob.overrides), source=ob.source) if ob.overrides else q
            cases.append(CollisionCase(po, ob.rate, ob.FG, first_barrier_rad, duration_s))
        got = placed_collisions(cases, [n_placements] * len(cases))
        bad = next((r["unstable"] for r in got if r["unstable"]), None)
        if bad is None and any(r["metrics"].get("diverged") for r in got):
            bad = "a collision diverged"
        reasons.append(bad)
        if bad is None:
            shares[i] = [r["metrics"]["limit_cycle_share"] for r in got]
    return shares, reasons


def log_likelihood(shares, observations: Sequence[Observation]) -> np.ndarray:
    """Log-likelihood of the observations per row of shares.

    Each run hunts with the probability of its share (the placement is unknown and
    uniform over a D/A step); runs are independent. A NaN row (inadmissible) and an outcome
    of probability 0 give -inf.
    """
    s = np.atleast_2d(np.asarray(shares, dtype=float))
    seen = np.array([ob.limit_cycle for ob in observations])
    count = np.array([ob.count for ob in observations], dtype=float)
    prob = np.where(seen, s, 1.0 - s)
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = count * np.log(prob)
    ll = terms.sum(axis=1)
    return np.where(np.isnan(ll), -np.inf, ll)


@dataclass(frozen=True)
class Calibration:
    """What :func:`calibrate` found.

    Attributes
    ----------
    name : str
        The free parameter.
    values, log_likelihood : np.ndarray
        The scan and the log-likelihood at each value (-inf: impossible or inadmissible).
    shares : np.ndarray
        ``(values, runs)``: each run's share of hunting placements.
    reasons : list of str or None
        Per value, why it is inadmissible.
    estimate : float
        The maximum-likelihood value of the scan (the smallest if several tie).
    interval : (float, float)
        The likelihood-ratio interval: the scan values with ``2 (l_max - l) <= LR_THRESHOLD``
        (their smallest and largest).
    interval_open : (bool, bool)
        The interval reaches the scan's low or high end (widen the scan to close it).
    at_admissible_edge : bool
        The estimate is next to an inadmissible value (its likelihood still rises there).
    observations : tuple of Observation
    n_placements : int
    base : ParameterSet
        The set with every other parameter.
    """

    name: str
    values: np.ndarray
    log_likelihood: np.ndarray
    shares: np.ndarray
    reasons: list
    estimate: float
    interval: tuple[float, float]
    interval_open: tuple[bool, bool]
    at_admissible_edge: bool
    observations: tuple
    n_placements: int
    base: ParameterSet
    level: float = LR_LEVEL

    @property
    def estimate_index(self) -> int:
        """Index of the estimate in ``values``."""
        return int(np.argmax(self.log_likelihood))

    @property
    def params(self) -> ParameterSet:
        """The base set with the estimate."""
        return self.base.with_overrides({self.name: self.estimate}, source="calibrate")


def scan_values(p: ParameterSet, name: str, low: float | None = None,
                high: float | None = None, points: int = DEFAULT_POINTS) -> np.ndarray:
    """The default scan of ``name``: :data:`DEFAULT_RANGES`, else the set's value / 2 to x 2.

    Linear for a known range, log-spaced otherwise.
    """
    value = _free_value_checked(p, name)
    if points < 2:
        raise SettingError(f"points = {points}: a scan needs at least 2")
    _check_scan_points(points)
    if name in TORQUE_SHARES:
        if low is None and high is None:
            return np.array(DEFAULT_GRIDS[name])
        lo = 0.0 if low is None else low
        hi = max(DEFAULT_GRIDS[name]) if high is None else high
        if not 0 <= lo < hi:
            raise SettingError(f"scan of {name}: need 0 <= low < high (got {lo:g}, {hi:g})")
        return np.round(np.linspace(lo, hi, points), 12)
    lo, hi = DEFAULT_RANGES.get(name, (value / 2, value * 2))
    lo = lo if low is None else low
    hi = hi if high is None else high
    if not 0 < lo < hi:
        raise SettingError(f"scan of {name}: need 0 < low < high (got {lo:g}, {hi:g})")
    if name in DEFAULT_RANGES:
        return np.round(np.linspace(lo, hi, points), 12)  # 1.7, not 1.7000000000000002
    return np.geomspace(lo, hi, points)


def _check_scan_points(points: int) -> None:
    if points > MAX_SCAN_POINTS:
        raise LimitError(f"points = {points:,}: a scan takes at most {MAX_SCAN_POINTS:,} "
                         "values (each is a simulation of every observed run)")


def likelihood_interval(log_likelihood) -> tuple[int, int, int]:
    """The maximum and the likelihood-ratio interval of a scanned log-likelihood.

    Returns
    -------
    (int, int, int)
        Indices of the estimate (the first maximum) and of the smallest and largest scan
        values with ``2 (l_max - l) <= LR_THRESHOLD``.
    """
    ll = np.asarray(log_likelihood, dtype=float)
    k = int(np.argmax(ll))
    inside = np.flatnonzero(2.0 * (ll[k] - ll) <= LR_THRESHOLD)
    return k, int(inside.min()), int(inside.max())


def calibrate(p: ParameterSet, observations: Sequence[Observation] | None = None,
              name: str = "zH", values=None, n_placements: int = COLLISION_PLACEMENTS,
              duration_s: float = CALIBRATION_DURATION_S, progress: bool = True,
              admit_unstable_contact: bool = False) -> Calibration:
    """Fit one parameter to yes/no limit-cycle observations by maximum likelihood.

    Each run's probability of hunting is the share of barrier placements, spread over one
    D/A step, at which the simulated rig hunts (:func:`hunting_shares`); the likelihood is
    their product over the runs (:func:`log_likelihood`), scanned over ``values``. A value
    at which the loop is unstable or a run diverges is inadmissible (the rig ran).

    Parameters
    ----------
    p : ParameterSet
        Everything but the free parameter.
    observations : sequence of Observation, optional
        Default :func:`calibration_table`.
    name : str
        The free parameter (``zH``; any number of the set or of its interface).
    values : array_like, optional
        The scan (default :func:`scan_values`).
    n_placements : int
        Placements per run.
    duration_s : float
    progress : bool
        Show a bar over the scan.
    admit_unstable_contact : bool
        As :func:`hunting_shares_at` (the nonlinear plant only).

    Returns
    -------
    Calibration

    Raises
    ------
    VacuousResultError
        When no value of the scan makes the observations possible, or the likelihood is
        the same at every admissible value (the runs cannot separate the parameter).
    """
    obs = tuple(calibration_table() if observations is None else observations)
    if not obs:
        raise SettingError("calibrate needs at least one observed run")
    _free_value_checked(p, name)
    vals = scan_values(p, name) if values is None else np.asarray(values, dtype=float)
    if vals.ndim != 1 or vals.size < 2 or not np.all(np.diff(vals) > 0):
        raise SettingError(f"scan of {name}: need at least 2 increasing values")
    if not 1 <= int(n_placements) <= 256:
        raise SettingError(f"n_placements = {n_placements}: must lie in 1 .. 256")
    _check_scan_points(vals.size)
    runs = len(obs) * vals.size * int(n_placements)
    if runs > MAX_CALIBRATION_RUNS:
        raise LimitError(f"calibrate would simulate {runs:,} collisions ({len(obs)} observed "
                         f"runs x {vals.size} scan points x {int(n_placements)} placements); "
                         f"a calibration runs at most {MAX_CALIBRATION_RUNS:,}: fewer points "
                         "(--points), placements (--placements) or runs")
    shares, reasons = hunting_shares(p, obs, name, vals, int(n_placements), duration_s,
                                     progress=progress,
                                     admit_unstable_contact=admit_unstable_contact)
    ll = log_likelihood(shares, obs)
    if not np.isfinite(ll).any():
        why = sorted({r for r in reasons if r}) or ["an observed outcome has share 0 (or 1) "
                                                    "at every value"]
        raise VacuousResultError(
            f"calibrate {name}: no value in [{vals[0]:.4g}, {vals[-1]:.4g}] makes the "
            f"observations possible ({'; '.join(why)[:300]}); widen the scan")
    if flat_directions(ll, [name], [r is None for r in reasons]):
        raise VacuousResultError(
            f"calibrate: the runs cannot separate {name}: the likelihood is flat along it "
            f"(equal at every value in [{vals[0]:.4g}, {vals[-1]:.4g}])"
            + (" (friction acts on the nonlinear plant only: --set plant=nonlinear)"
               if name in ("Tc", "Ts", *TORQUE_SHARES) and p.plant != "nonlinear" else ""))
    k, lo, hi = likelihood_interval(ll)
    edge = (k > 0 and not np.isfinite(ll[k - 1]) and reasons[k - 1] is not None) or \
        (k < len(vals) - 1 and not np.isfinite(ll[k + 1]) and reasons[k + 1] is not None)
    return Calibration(name, vals, ll, shares, reasons, float(vals[k]),
                       (float(vals[lo]), float(vals[hi])), (lo == 0, hi == len(vals) - 1),
                       bool(edge), obs, int(n_placements), p)


def calibration_summary(c: Calibration) -> dict[str, object]:
    """The JSON object of a calibration (``hydroservo calibrate --json``)."""
    k = c.estimate_index
    return {
        "parameter": c.name, "estimate": c.estimate, "interval": list(c.interval),
        "interval_level": c.level, "interval_rule": f"likelihood ratio: 2 (l_max - l) <= "
        f"{LR_THRESHOLD:.4g} (chi-square 1 dof, {c.level:g})",
        "interval_open": list(c.interval_open), "at_admissible_edge": c.at_admissible_edge,
        "n_placements": c.n_placements, "log_likelihood_max": float(c.log_likelihood[k]),
        "scan": {"values": c.values.tolist(), "log_likelihood": c.log_likelihood.tolist(),
                 "inadmissible": [r for r in c.reasons]},
        "runs": [{"run": ob.run, "rate_rad_s": ob.rate, "FG": ob.FG,
                  "limit_cycle": ob.limit_cycle, "count": ob.count,
                  "overrides": dict(ob.overrides), "source": ob.source,
                  "share_at_estimate": float(c.shares[k, j])}
                 for j, ob in enumerate(c.observations)],
        "base": c.base.name,
    }



# --------------------------------------------------------------------------- several unknowns


def region_threshold(k: int, level: float = LR_LEVEL) -> float:
    """The likelihood-ratio region's bound on ``2 (l_max - l)`` for ``k`` free parameters:
    the ``level`` quantile of chi-square with ``k`` degrees of freedom (Wilks).

    >>> round(region_threshold(1), 4), round(region_threshold(2), 4)
    (3.8415, 5.9915)
    """
    return float(scipy.stats.chi2.ppf(level, int(k)))


def flat_directions(log_likelihood, names: Sequence[str], admissible=None,
                    tol: float = FLAT_TOLERANCE) -> tuple[str, ...]:
    """The free parameters along which a gridded log-likelihood does not change.

    Axis ``j`` is flat when, at every combination of the other axes, every two admissible
    cells along ``j`` have equal log-likelihoods (within ``tol``; two impossible cells,
    -inf, are equal) and at least one such pair exists: the runs cannot tell its values
    apart, so no estimate of it means anything.

    Parameters
    ----------
    log_likelihood : array_like
        One axis per name.
    names : sequence of str
    admissible : array_like of bool, optional
        Cells that could be run (default: all).
    tol : float

    Returns
    -------
    tuple of str

    >>> ll = np.array([[-1.0, -1.0, -1.0], [-2.0, -2.0, -2.0]])
    >>> flat_directions(ll, ["zH", "Tc_share"])
    ('Tc_share',)
    """
    ll = np.asarray(log_likelihood, dtype=float)
    ok = np.ones(ll.shape, dtype=bool) if admissible is None else np.asarray(admissible, bool)
    if ll.ndim != len(names):
        raise ValueError(f"log_likelihood has {ll.ndim} axes for {len(names)} names")
    flat = []
    for j, name in enumerate(names):
        a = np.moveaxis(ll, j, 0)
        m = np.moveaxis(ok, j, 0)
        compared, equal = False, True
        for i in range(1, a.shape[0]):
            both = m[0] & m[i]
            if not both.any():
                continue
            x, y = a[0][both], a[i][both]
            with np.errstate(invalid="ignore"):  # -inf - -inf: equal, by x == y
                same = (x == y) | (np.abs(x - y) <= tol)
            compared = True
            if not same.all():
                equal = False
                break
        if compared and equal:
            flat.append(name)
    return tuple(flat)


@dataclass(frozen=True)
class GridCalibration:
    """What :func:`calibrate_grid` found: the likelihood over a grid of several unknowns.

    Attributes
    ----------
    names : tuple of str
        The free parameters (a friction share: of the rated torque).
    axes : tuple of np.ndarray
        The values scanned of each.
    log_likelihood : np.ndarray
        One axis per name (-inf: impossible or inadmissible).
    shares : np.ndarray
        The grid's shape plus one axis over the runs.
    reasons : np.ndarray of object
        Per cell, why it is inadmissible, or None.
    observations : tuple of Observation
    n_placements : int
    base : ParameterSet
    seconds : float
        Wall time the grid took.
    level : float
    """

    names: tuple
    axes: tuple
    log_likelihood: np.ndarray
    shares: np.ndarray
    reasons: np.ndarray
    observations: tuple
    n_placements: int
    base: ParameterSet
    seconds: float = math.nan
    level: float = LR_LEVEL

    @property
    def index(self) -> tuple[int, ...]:
        """The estimate's cell (the first maximum)."""
        return tuple(int(i) for i in np.unravel_index(int(np.argmax(self.log_likelihood)),
                                                      self.log_likelihood.shape))

    @property
    def estimate(self) -> dict[str, float]:
        """The maximum-likelihood value of each free name."""
        return {n: float(a[i]) for n, a, i in zip(self.names, self.axes, self.index,
                                                  strict=True)}

    @property
    def log_likelihood_max(self) -> float:
        return float(self.log_likelihood[self.index])

    @property
    def admissible(self) -> np.ndarray:
        """Cells that ran (no unstable loop, no diverged run, values the set accepts)."""
        return np.vectorize(lambda r: r is None, otypes=[bool])(self.reasons)

    @property
    def threshold(self) -> float:
        """The confidence region's bound on ``2 (l_max - l)`` (:func:`region_threshold`)."""
        return region_threshold(len(self.names), self.level)

    @property
    def region(self) -> np.ndarray:
        """The likelihood-ratio confidence region: cells with ``2 (l_max - l) <=``
        :attr:`threshold`."""
        with np.errstate(invalid="ignore"):
            return 2.0 * (self.log_likelihood_max - self.log_likelihood) <= self.threshold

    def region_bounds(self) -> dict[str, tuple[float, float]]:
        """Per name, the smallest and largest value of the region's cells."""
        cells = np.argwhere(self.region)
        return {n: (float(a[cells[:, j].min()]), float(a[cells[:, j].max()]))
                for j, (n, a) in enumerate(zip(self.names, self.axes, strict=True))}

    def profile(self, keep: Sequence[str]) -> np.ndarray:
        """The profile log-likelihood over ``keep`` (maximised over the other names)."""
        drop = tuple(j for j, n in enumerate(self.names) if n not in keep)
        return self.log_likelihood.max(axis=drop) if drop else self.log_likelihood

    def at(self, fixed: Mapping[str, float]) -> tuple[tuple[str, ...], np.ndarray]:
        """The names left free and the log-likelihood with ``fixed`` names at their values
        (the nested model; each value must be on its axis)."""
        ll, names = self.log_likelihood, list(self.names)
        for name, value in fixed.items():
            j = names.index(name)
            hit = np.flatnonzero(np.isclose(self.axes[self.names.index(name)], value,
                                            rtol=0, atol=1e-15))
            if hit.size == 0:
                raise SettingError(f"{name} = {value:g} is not on the scanned grid of {name}")
            ll = np.take(ll, int(hit[0]), axis=j)
            names.pop(j)
        return tuple(names), ll

    @property
    def params(self) -> ParameterSet:
        """The base set with the estimate."""
        return self.base.with_overrides(free_overrides(self.estimate), source="calibrate")


def calibrate_grid(p: ParameterSet, axes: Mapping[str, Sequence[float]],
                   observations: Sequence[Observation] | None = None,
                   n_placements: int = COLLISION_PLACEMENTS,
                   duration_s: float = CALIBRATION_DURATION_S, progress: bool = True,
                   check_separable: bool = True, admit_unstable_contact: bool = False
                   ) -> GridCalibration:
    """Fit several parameters at once to yes/no limit-cycle observations.

    The likelihood of :func:`calibrate` at every cell of the grid ``axes`` (each run's
    share of hunting placements at the cell's values): maximum likelihood over the grid,
    the confidence region by the likelihood ratio with as many degrees of freedom as
    names. A cell the set refuses (a breakaway below the Coulomb friction), an unstable
    loop or a diverged run is inadmissible.

    Parameters
    ----------
    p : ParameterSet
        Everything but the free parameters (``plant = "nonlinear"`` for friction).
    axes : mapping of str to array_like
        Each free name (a field, zH, an interface field, ``Tc_share``, ``Ts_share``) and
        its increasing values (at least two).
    observations : sequence of Observation, optional
        Default :func:`calibration_table`.
    n_placements : int
    duration_s : float
    progress : bool
    check_separable : bool
        Refuse a grid along which the likelihood is flat (:func:`flat_directions`).
    admit_unstable_contact : bool
        As :func:`hunting_shares_at`.

    Returns
    -------
    GridCalibration

    Raises
    ------
    VacuousResultError
        When no cell makes the observations possible, or (``check_separable``) the
        likelihood is flat along a free parameter: the runs cannot separate it; the
        message names it.
    """
    obs = tuple(calibration_table() if observations is None else observations)
    if not obs:
        raise SettingError("calibrate needs at least one observed run")
    names = tuple(axes)
    if not names:
        raise SettingError("calibrate needs at least one free parameter")
    if len(set(names)) != len(names):
        raise SettingError(f"free parameters named twice: {', '.join(names)}")
    vals = []
    for name in names:
        _free_value_checked(p, name)
        v = np.asarray(axes[name], dtype=float)
        if v.ndim != 1 or v.size < 2 or not np.all(np.diff(v) > 0):
            raise SettingError(f"scan of {name}: need at least 2 increasing values")
        _check_scan_points(v.size)
        vals.append(v)
    if not 1 <= int(n_placements) <= 256:
        raise SettingError(f"n_placements = {n_placements}: must lie in 1 .. 256")
    shape = tuple(v.size for v in vals)
    cells = int(np.prod(shape))
    runs = len(obs) * cells * int(n_placements)
    if runs > MAX_CALIBRATION_RUNS:
        raise LimitError(f"calibrate would simulate {runs:,} collisions ({len(obs)} observed "
                         f"runs x {cells} grid points x {int(n_placements)} placements); a "
                         f"calibration runs at most {MAX_CALIBRATION_RUNS:,}: fewer values or "
                         "placements")
    points = [dict(zip(names, (float(x) for x in combo), strict=True))
              for combo in itertools.product(*vals)]
    start = time.perf_counter()
    shares, reasons = hunting_shares_at(
        p, obs, points, int(n_placements), duration_s,
        progress=f"likelihood over {', '.join(names)}" if progress else None,
        refusals_inadmissible=True, admit_unstable_contact=admit_unstable_contact)
    seconds = time.perf_counter() - start
    ll = log_likelihood(shares, obs).reshape(shape)
    why = np.empty(cells, dtype=object)
    why[:] = reasons
    g = GridCalibration(names, tuple(vals), ll, shares.reshape(*shape, len(obs)),
                        why.reshape(shape), obs, int(n_placements), p, seconds)
    if not np.isfinite(ll).any():
        found = sorted({r for r in reasons if r}) or ["an observed outcome has share 0 (or 1) "
                                                      "at every point"]
        raise VacuousResultError(f"calibrate {', '.join(names)}: no point of the grid makes "
                                 f"the observations possible ({'; '.join(found)[:300]})")
    if check_separable:
        flat = flat_directions(ll, names, g.admissible)
        if flat:
            raise VacuousResultError(
                f"calibrate: the runs cannot separate {', '.join(flat)}: the likelihood is "
                f"flat along {'it' if len(flat) == 1 else 'them'} (equal at every value "
                "scanned, the other parameters held); free fewer parameters"
                + (" (friction acts on the nonlinear plant only: --set plant=nonlinear)"
                   if set(flat) & set(TORQUE_SHARES) and p.plant != "nonlinear" else ""))
    return g


@dataclass(frozen=True)
class ModelComparison:
    """Two nested models compared on the same runs (:func:`compare_nested`).

    Attributes
    ----------
    ll_restricted, ll_full : float
        Maximum log-likelihoods.
    k_restricted, k_full : int
        Free parameters of each.
    lr : float
        The likelihood-ratio statistic ``2 (ll_full - ll_restricted)``.
    dof : int
        ``k_full - k_restricted``.
    p_value : float
        Chi-square (``dof``) tail of ``lr``.
    aic_restricted, aic_full : float
        ``2 k - 2 ll``.
    level : float
    winner : str
        ``"full"`` when the test rejects the restricted model at ``1 - level``, else
        ``"restricted"``.
    """

    ll_restricted: float
    ll_full: float
    k_restricted: int
    k_full: int
    lr: float
    dof: int
    p_value: float
    aic_restricted: float
    aic_full: float
    level: float
    winner: str

    @property
    def aic_winner(self) -> str:
        """The model of the smaller AIC (the restricted one on a tie)."""
        return "full" if self.aic_full < self.aic_restricted else "restricted"


def compare_nested(ll_restricted: float, k_restricted: int, ll_full: float, k_full: int,
                   level: float = LR_LEVEL) -> ModelComparison:
    """The likelihood-ratio test of a restricted model inside a fuller one, with AIC.

    The criterion: the fuller model wins only when ``2 (ll_full - ll_restricted)`` exceeds
    the ``level`` quantile of chi-square with the extra parameters' count (Wilks). A
    parameter on the edge of its range in the restricted model (friction zero) makes the
    true null distribution a mixture with less weight in the tail (Self and Liang 1987):
    the plain chi-square is conservative, so a fuller model that passes it passes that too.

    >>> c = compare_nested(-3.0, 1, -1.5, 3)
    >>> c.lr, c.dof, c.winner, c.aic_restricted, c.aic_full
    (3.0, 2, 'restricted', 8.0, 9.0)
    """
    k_restricted, k_full = int(k_restricted), int(k_full)
    if k_full <= k_restricted:
        raise SettingError(f"the full model must free more parameters ({k_full} <= "
                           f"{k_restricted})")
    lr = 2.0 * (float(ll_full) - float(ll_restricted))
    dof = k_full - k_restricted
    p = float(scipy.stats.chi2.sf(max(lr, 0.0), dof)) if math.isfinite(lr) else \
        (0.0 if lr > 0 else 1.0)
    winner = "full" if p < 1.0 - level else "restricted"
    return ModelComparison(float(ll_restricted), float(ll_full), k_restricted, k_full, lr,
                           dof, p, 2.0 * k_restricted - 2.0 * float(ll_restricted),
                           2.0 * k_full - 2.0 * float(ll_full), level, winner)


def friction_comparison(g: GridCalibration, level: float = LR_LEVEL
                        ) -> tuple[ModelComparison | None, tuple[str, ...], dict[str, float]]:
    """The model with the grid's friction shares against the one without, and the set the
    criterion chooses.

    The model without friction is the grid's slice at zero friction (nested: the same
    simulations); :func:`compare_nested` decides. With no friction share free, or zero
    not on a share's scan, or nothing else free, there is no comparison and the choice is
    the grid's estimate.

    Returns
    -------
    comparison : ModelComparison or None
    restricted : tuple of str
        The names the model without friction frees.
    chosen : dict of str to float
        Every free name's value in the chosen model (the shares 0 when it is the one
        without friction).
    """
    shares = [n for n in g.names if n in TORQUE_SHARES]
    if not shares or len(shares) == len(g.names) or \
            not all(np.any(g.axes[g.names.index(n)] == 0.0) for n in shares):
        return None, (), g.estimate
    restricted, ll = g.at(dict.fromkeys(shares, 0.0))
    c = compare_nested(float(ll.max()), len(restricted), g.log_likelihood_max,
                       len(g.names), level)
    if c.winner == "full":
        return c, restricted, g.estimate
    at = np.unravel_index(int(np.argmax(ll)), ll.shape)
    chosen = {n: float(g.axes[g.names.index(n)][i]) for n, i in
              zip(restricted, at, strict=True)}
    return c, restricted, {n: chosen.get(n, 0.0) for n in g.names}


def grid_summary(g: GridCalibration, comparison: ModelComparison | None = None,
                 restricted_names: Sequence[str] = ()) -> dict[str, object]:
    """The JSON object of a calibration over several unknowns."""
    k = g.index
    out = {
        "parameters": list(g.names), "estimate": g.estimate,
        "log_likelihood_max": g.log_likelihood_max, "interval_level": g.level,
        "region_rule": f"likelihood ratio: 2 (l_max - l) <= {g.threshold:.4g} (chi-square "
                       f"{len(g.names)} dof, {g.level:g})",
        "region_bounds": {n: list(b) for n, b in g.region_bounds().items()},
        "region_cells": int(g.region.sum()), "cells": int(g.region.size),
        "n_placements": g.n_placements, "seconds": g.seconds,
        "scan": {"axes": {n: a.tolist() for n, a in zip(g.names, g.axes, strict=True)},
                 "log_likelihood": np.where(np.isfinite(g.log_likelihood), g.log_likelihood,
                                            None).tolist()},
        "runs": [{"run": ob.run, "rate_rad_s": ob.rate, "FG": ob.FG,
                  "limit_cycle": ob.limit_cycle, "count": ob.count,
                  "share_at_estimate": float(g.shares[k][j])}
                 for j, ob in enumerate(g.observations)],
        "base": g.base.name, "plant": g.base.plant,
    }
    if comparison is not None:
        c = comparison
        out["comparison"] = {
            "restricted": {"free": list(restricted_names), "log_likelihood_max":
                           c.ll_restricted, "k": c.k_restricted, "aic": c.aic_restricted},
            "full": {"free": list(g.names), "log_likelihood_max": c.ll_full, "k": c.k_full,
                     "aic": c.aic_full},
            "lr": c.lr, "dof": c.dof, "p_value": c.p_value,
            "criterion": f"likelihood-ratio test at {1 - c.level:.2g} (chi-square {c.dof} dof)",
            "winner": c.winner, "aic_winner": c.aic_winner}
    return out


# --------------------------------------------------------------------------- predictions

#: The grid the rig's limit-cycle runs were taken on (spec/experiments.md, item 12: a grid
#: of commanded rate and FG, FG by shifts a factor of two apart, rates small binary words):
#: the calibration table's FGs and rates, and half its smaller rate (the next word down).
#: Only A-E are given; every other cell is held out, and is predicted here, never fitted.
PREDICTION_RATES = (0.0324, 0.0135, 0.0068)
PREDICTION_FGS = (0.0012, 0.0024, 0.0048, 0.0096)


def prediction_rows() -> tuple[tuple[str, float, float], ...]:
    """The grid's cells that are not calibration rows: ``(label, rate, FG)``, labelled by
    rate and FG (their outcomes are withheld: predict them)."""
    given = {(rate, fg) for _, rate, fg, _ in CALIBRATION_RUNS}
    return tuple((f"{rate:g}/{fg:g}", rate, fg) for rate in PREDICTION_RATES
                 for fg in PREDICTION_FGS if (rate, fg) not in given)


def predicted_shares(p: ParameterSet, rows: Sequence[tuple[str, float, float]],
                     n_placements: int = COLLISION_PLACEMENTS,
                     duration_s: float = CALIBRATION_DURATION_S,
                     progress: bool = False, admit_unstable_contact: bool = False
                     ) -> np.ndarray:
    """Each row's share of hunting barrier placements with the set ``p``: the
    probability that the rig hunts there, as the calibration reads its runs.

    Parameters
    ----------
    p : ParameterSet
    rows : sequence of (label, rate, FG)
    n_placements, duration_s, progress, admit_unstable_contact
        As :func:`calibrate`.

    Returns
    -------
    np.ndarray
        One share per row (NaN when the set is inadmissible).

    Raises
    ------
    UnstableDesignError
        When the set cannot run the collisions.
    """
    obs = [Observation(label, rate, fg, False) for label, rate, fg in rows]
    shares, reasons = hunting_shares_at(p, obs, [{}], int(n_placements), duration_s,
                                        progress="predictions" if progress else None,
                                        admit_unstable_contact=admit_unstable_contact)
    if reasons[0] is not None:
        raise UnstableDesignError(f"predictions with {p.name}: {reasons[0]}")
    return shares[0]


def prediction_summary(p: ParameterSet, n_placements: int = COLLISION_PLACEMENTS,
                       progress: bool = False, admit_unstable_contact: bool = False
                       ) -> list[dict[str, object]]:
    """The hunting share with ``p`` at every calibration row and every held-out cell of
    the grid (:func:`prediction_rows`), as JSON rows: ``row``, ``rate_rad_s``, ``FG``,
    ``kind`` (``calibration`` with what was ``seen``, or ``held out``: predicted) and
    ``share``."""
    given = [(run, rate, fg) for run, rate, fg, _ in CALIBRATION_RUNS]
    seen = {run: s for run, _, _, s in CALIBRATION_RUNS}
    rows = given + list(prediction_rows())
    shares = predicted_shares(p, rows, n_placements, progress=progress,
                              admit_unstable_contact=admit_unstable_contact)
    return [{"row": label, "rate_rad_s": rate, "FG": fg,
             "kind": "calibration" if label in seen else "held out",
             "seen": seen.get(label), "share": float(s)}
            for (label, rate, fg), s in zip(rows, shares, strict=True)]
