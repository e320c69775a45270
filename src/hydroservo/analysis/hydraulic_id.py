"""The thesis's identification redone: the valve-current impulse test, read by least squares
and by eye, and the single parameter that would give the rig's frequency response.

More in ``docs/identification.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import scipy.optimize

from ..errors import ResultError, UnstableDesignError
from ..model.loops import servo_loop
from ..params import ParameterSet
from . import identify as ident
from .response import position_response

__all__ = ["PLAUSIBLE_REL", "RIG_FIT_PARAMETERS", "bandwidth_of", "impulse_record",
           "eye_reading", "reading_error_bandwidths", "single_parameter_fit"]

#: Record columns of the impulse test: the valve current, the tachometer after its lag,
#: the arm angle.
IMPULSE_COLUMNS = {"i_mA": "i", "tach_rad_s": "iL", "th_rad": "th"}
#: The parameters :func:`single_parameter_fit` tries, one at a time.
RIG_FIT_PARAMETERS = ("wV", "zV", "wH", "zH", "KS")
#: A fitted value is plausible within this share of the set's value: the thesis states no
#: uncertainty, and a strip-chart reading or an unchecked catalogue figure off by more
#: than 30 % would have been noticed (the impulse test's reading errors of 10 % move the
#: bandwidth by a few per cent only, ``hydraulic-impulse``).
PLAUSIBLE_REL = 0.3
#: Frequencies of the closed-loop response the fits read, Hz.
FIT_FREQUENCIES_HZ = np.logspace(np.log10(0.3), np.log10(30.0), 300)


def impulse_record(p: ParameterSet, amplitude_mA: float, width_s: float, duration_s: float,
                   dt_s: float, noise_rad_s: float = 0.0, seed: int = 0
                   ) -> dict[str, np.ndarray]:
    """The record of the thesis's impulse test: a short valve-current pulse, the arm free.

    Every loop open (the valve driven directly); the tachometer read after its lag wF, as
    the strip chart saw it, with white noise of ``noise_rad_s`` (seeded) added.

    Returns
    -------
    dict of str to np.ndarray
        Trace columns ``t_s, i_mA, tach_rad_s, th_rad``.
    """
    n = int(round(duration_s / dt_s)) + 1
    t = np.arange(n) * dt_s
    i = np.zeros(n)
    width = max(1, int(round(width_s / dt_s)))
    i[1:1 + width] = amplitude_mA
    columns = {"t_s": t, "i_mA": i, "tach_rad_s": np.zeros(n), "th_rad": np.zeros(n)}
    rec = ident.record_from_columns(columns, ["i_mA"], ["tach_rad_s", "th_rad"])
    y, failed = ident.simulate_record([p], rec)
    if failed[0]:
        raise ResultError("the impulse test diverged with these parameters")
    columns["tach_rad_s"] = y[0, 0]
    columns["th_rad"] = y[0, 1]
    if noise_rad_s > 0:
        rng = np.random.default_rng(seed)
        columns["tach_rad_s"] = y[0, 0] + rng.normal(0.0, noise_rad_s, n)
    return columns


def eye_reading(columns: dict[str, np.ndarray]) -> dict[str, float]:
    """wH, zH by the log decrement of the tachometer trace, KH by the final angle over the
    pulse's area (what one reads off a strip chart)."""
    reading = ident.log_decrement(columns["t_s"], columns["tach_rad_s"])
    area = float(np.sum(columns["i_mA"][:-1]) * (columns["t_s"][1] - columns["t_s"][0]))
    reading["KH"] = float(columns["th_rad"][-1] / area)
    return reading


def bandwidth_of(p: ParameterSet) -> dict[str, float]:
    """Closed-loop bandwidth and -90 deg frequency of th/thc with the set's own gains, Hz."""
    sys = servo_loop(p, contact=False)
    poles = np.linalg.eigvals(np.asarray(sys.A, dtype=float))
    if np.any(poles.real > 0):
        raise UnstableDesignError(f"the closed loop with {p.name} is unstable in free space: "
                                  "it has no frequency response")
    _mag, _phase, fm = position_response(sys, FIT_FREQUENCIES_HZ)
    return {"bandwidth_hz": float(fm["bandwidth_hz"]), "phase90_hz": float(fm["phase90_hz"])}


def reading_error_bandwidths(p: ParameterSet, decrement: float, period_s: float,
                             errors: Sequence[float]) -> dict[str, np.ndarray]:
    """The bandwidth the model predicts when the decrement or the period is misread.

    Parameters
    ----------
    p : ParameterSet
        The set (its gains are kept; only wH and zH follow the reading).
    decrement, period_s : float
        The correct reading.
    errors : sequence of float
        Relative reading errors (0.1: read 10 % high).

    Returns
    -------
    dict of str to np.ndarray
        ``error``, and for a misread decrement and a misread period the ``wH``, ``zH`` read
        and the predicted ``bandwidth_hz``.
    """
    out = {"error": np.asarray(errors, dtype=float)}
    for what in ("decrement", "period"):
        wH, zH, bw = [], [], []
        for e in errors:
            r = ident.decrement_reading(decrement * (1 + e) if what == "decrement"
                                        else decrement,
                                        period_s * (1 + e) if what == "period" else period_s)
            q = ident.apply_free(p, {"wH": r["wH_rad_s"], "zH": r["zH"]})
            wH.append(r["wH_rad_s"])
            zH.append(r["zH"])
            bw.append(bandwidth_of(q)["bandwidth_hz"])
        out[f"{what}_wH"], out[f"{what}_zH"] = np.array(wH), np.array(zH)
        out[f"{what}_bandwidth_hz"] = np.array(bw)
    return out


def single_parameter_fit(p: ParameterSet, name: str, bandwidth_hz: float, phase90_hz: float
                         ) -> dict[str, object]:
    """The value of one parameter that best gives a measured bandwidth and -90 deg frequency.

    Least squares of the two relative errors over ``ln(value)``, within a decade either
    side of the set's value and the parameter rules; the set's gains held.

    Returns
    -------
    dict
        ``value``, ``start``, ``ratio`` (value / start), ``bandwidth_hz``, ``phase90_hz``,
        ``residual_rms`` (RMS of the two relative errors), ``plausible``
        (within :data:`PLAUSIBLE_REL` of the set's value), ``at_bound``.
    """
    fp = ident.free_parameters(p, [name])[0]
    lo = max(fp.low, fp.start / 10.0) if fp.low > 0 else fp.start / 10.0
    hi = min(fp.high, fp.start * 10.0)
    target = np.array([bandwidth_hz, phase90_hz])

    def errors(u):
        try:
            q = ident.apply_free(p, {name: fp.start * math.exp(u[0])})
            m = bandwidth_of(q)
        except (ValueError, np.linalg.LinAlgError):  # unstable or out of range: step back
            return np.array([ident.PENALTY, ident.PENALTY])
        got = np.array([m["bandwidth_hz"], m["phase90_hz"]])
        return np.where(np.isfinite(got), got / target - 1.0, ident.PENALTY)

    # A coarse scan first: the response is not monotonic in every parameter.
    grid = np.linspace(math.log(lo / fp.start), math.log(hi / fp.start), 25)
    costs = [float(np.sum(errors([u]) ** 2)) for u in grid]
    u0 = grid[int(np.argmin(costs))]
    res = scipy.optimize.least_squares(errors, [u0], bounds=([grid[0]], [grid[-1]]),
                                       diff_step=1e-4, xtol=1e-10, ftol=1e-12)
    value = fp.start * math.exp(res.x[0])
    q = ident.apply_free(p, {name: value})
    m = bandwidth_of(q)
    return {"name": name, "value": value, "start": fp.start, "ratio": value / fp.start,
            "unit": fp.unit, **m,
            "residual_rms": float(np.sqrt(np.mean(res.fun ** 2))),
            "plausible": bool(abs(value / fp.start - 1.0) <= PLAUSIBLE_REL),
            "at_bound": bool(res.active_mask[0] != 0)}


def scan_parameter(p: ParameterSet, name: str, ratios: Sequence[float]) -> dict[str, np.ndarray]:
    """Bandwidth and -90 deg frequency as one parameter moves by ``ratios`` of its value."""
    fp = ident.free_parameters(p, [name])[0]
    bw, f90 = [], []
    for r in ratios:
        try:
            m = bandwidth_of(ident.apply_free(p, {name: fp.start * r}))
        except (ValueError, np.linalg.LinAlgError):  # unstable or outside the rules
            m = {"bandwidth_hz": math.nan, "phase90_hz": math.nan}
        bw.append(m["bandwidth_hz"])
        f90.append(m["phase90_hz"])
    return {"bandwidth_hz": np.array(bw), "phase90_hz": np.array(f90)}
