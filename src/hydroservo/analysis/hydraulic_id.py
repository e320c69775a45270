"""The thesis's identification redone: the valve-current impulse test, read by least squares
and by eye, and the single parameter that would give the rig's frequency response.

More in ``docs/identification.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

# scipy loads its submodules when first read (scipy.optimize.brentq): importing the
# package alone costs nothing here (docs/sweeps.md).
import scipy

from ..errors import PhysicalRangeError, ResultError, UnstableDesignError
from ..model.loops import servo_loop
from ..model.physics import RATED_TORQUE, equivalent_linear
from ..params import ParameterSet
from . import identify as ident
from .measured import measured_position_response
from .response import position_response

__all__ = ["NONLINEAR_FIT_PARAMETERS", "NONLINEAR_PLAUSIBLE", "PLAUSIBLE_REL",
           "RIG_FIT_PARAMETERS", "bandwidth_of", "impulse_record", "eye_reading",
           "nonlinear_parameter_fit", "reading_error_bandwidths", "single_parameter_fit"]

#: Record columns of the impulse test: the valve current, the tachometer after its lag,
#: the arm angle.
IMPULSE_COLUMNS = {"i_mA": "i", "tach_rad_s": "iL", "th_rad": "th"}
#: The parameters :func:`single_parameter_fit` tries, one at a time.
RIG_FIT_PARAMETERS = ("wV", "zV", "wH", "zH", "KS")
#: A fitted value is plausible within this share of the set's value: the thesis states no
#: uncertainty, and a strip-chart reading or an unchecked catalogue figure off by more
#: than 30 % would have been noticed (the impulse test's reading errors of 10 % move the
#: bandwidth by a few per cent only: :mod:`hydroservo.experiments.identification`).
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


# --------------------------------------------------------------------------- nonlinear effects

#: The nonlinear plant's effects :func:`nonlinear_parameter_fit` tries, one at a time.
NONLINEAR_FIT_PARAMETERS = ("clearance_ratio", "Tc", "Ps", "beta")
#: Plausible range of each, ``(low, high, rule)``: its source or reason.
NONLINEAR_PLAUSIBLE = {
    "clearance_ratio": (1.0, 1.5, "a seal wears open, never tighter than new (>= 1); 1.5 "
                        "leaks 3.4 times the nominal, beyond the thesis's worn seal (1.29, "
                        "docs/nonlinear.md)"),
    "Tc": (0.0, 0.05 * RATED_TORQUE, "elastomer vane seals of small rotary actuators are "
           "quoted at 1-5 % of rated torque (1680 lbf in), as in nonlinear-effects"),
    "Ps": (1000.0, 1200.0, "between the actuator's rated operating 1000 psi and the rig's "
           "stated maximum supply 1200 psi"),
    "beta": (0.3 * 378e3, 378e3, "FYRQUEL 220's 378e3 psi at most; hoses and entrained air "
             "lower the effective value, to 30 % of it at the very worst"),
}
#: Search range of each (the plausible range widened), and the grid it is scanned on.
NONLINEAR_SEARCH = {"clearance_ratio": (0.5, 3.0), "Tc": (0.0, 0.15 * RATED_TORQUE),
                    "Ps": (300.0, 3000.0), "beta": (0.05 * 378e3, 2.0 * 378e3)}
NONLINEAR_GRID = 7
#: The friction candidate's scan is measured (a sine per frequency, about 1-2 s a value):
#: fewer values.
MEASURED_GRID = 4
#: Breakaway over Coulomb friction of the friction candidate (nonlinear-effects' ratio).
BREAKAWAY_OVER_COULOMB = 1.5
#: Frequencies of the measured (amplitude-dependent) response, Hz.
MEASURED_FREQUENCIES_HZ = np.logspace(0.0, np.log10(15.0), 12)
#: A response that moves less than this share over the whole search does not move.
NO_EFFECT_REL = 1e-9


def _nonlinear_set(p: ParameterSet, name: str, value: float) -> ParameterSet:
    if name == "Tc":
        return p.replace(Tc=value, Ts=max(p.Ts, BREAKAWAY_OVER_COULOMB * value))
    return p.replace(**{name: value})


def nonlinear_response(p: ParameterSet, name: str, value: float, amplitude_rad: float
                       ) -> dict[str, float]:
    """Bandwidth and -90 deg frequency of the nonlinear plant with one effect at ``value``.

    Friction (``Tc``, breakaway ``BREAKAWAY_OVER_COULOMB`` times it) acts only in motion,
    at any amplitude: the response is measured with a sine of ``amplitude_rad`` through the
    engine. The others act at null through the equivalent linear set (the orifice
    constraint ties the valve's flow gain to KS whatever the supply, the volume one C to
    ``V0/beta``): the small-signal response.
    """
    q = _nonlinear_set(p.replace(plant="nonlinear"), name, value)
    if name == "Tc":
        _mag, _phase, fm = measured_position_response(q, MEASURED_FREQUENCIES_HZ,
                                                      amplitude_rad, plant="nonlinear")
        return {"bandwidth_hz": float(fm["bandwidth_hz"]),
                "phase90_hz": float(fm["phase90_hz"])}
    return bandwidth_of(equivalent_linear(q))


def nonlinear_parameter_fit(p: ParameterSet, name: str, bandwidth_hz: float,
                            phase90_hz: float, amplitude_rad: float = 0.01
                            ) -> dict[str, object]:
    """The value of one nonlinear effect that best gives the rig's two frequencies, or why
    none does.

    The effect is scanned over :data:`NONLINEAR_SEARCH` (``NONLINEAR_GRID`` values); when
    the response does not move (``finding = "no effect"``), or both frequencies stay on
    one side of the targets over the whole scan (``"wrong way"``: they move, but never to
    the rig's), no value is fitted. Otherwise the RMS of the two relative errors is
    minimized between the best scan point's neighbours (``"fit"``).

    Returns
    -------
    dict
        ``name``, ``unit``, ``start``, ``finding``, ``reason``, ``rule``,
        ``plausible_low``, ``plausible_high``, ``scan_value``, ``scan_bandwidth_hz``,
        ``scan_phase90_hz``; with ``finding = "fit"`` also ``value``, ``bandwidth_hz``,
        ``phase90_hz``, ``residual_rms``, ``plausible``, ``at_bound``.
    """
    fp = ident.free_parameters(p, [name])[0]
    lo, hi = NONLINEAR_SEARCH[name]
    n_grid = MEASURED_GRID if name == "Tc" else NONLINEAR_GRID
    grid = np.linspace(lo, hi, n_grid) if lo == 0.0 else np.geomspace(lo, hi, n_grid)
    target = np.array([bandwidth_hz, phase90_hz])

    def response(value):
        try:
            m = nonlinear_response(p, name, float(value), amplitude_rad)
        except (ValueError, np.linalg.LinAlgError, PhysicalRangeError):
            return np.array([math.nan, math.nan])  # unstable, out of range: no response
        return np.array([m["bandwidth_hz"], m["phase90_hz"]])

    scan = np.array([response(v) for v in grid])
    p_low, p_high, rule = NONLINEAR_PLAUSIBLE[name]
    out = {"name": name, "unit": fp.unit, "start": fp.start, "rule": rule,
           "plausible_low": p_low, "plausible_high": p_high, "scan_value": grid,
           "scan_bandwidth_hz": scan[:, 0], "scan_phase90_hz": scan[:, 1]}
    ok = np.all(np.isfinite(scan), axis=1)
    if not np.any(ok):
        return out | {"finding": "no response", "reason": "no value in the search gives a "
                      "stable response inside the physical range"}
    spread = np.ptp(scan[ok], axis=0) / np.abs(scan[ok]).max(axis=0)
    if np.all(spread <= NO_EFFECT_REL):
        return out | {"finding": "no effect", "reason": (
            f"the response does not move with {name} over {lo:.4g}-{hi:.4g} {fp.unit}: "
            + ("the orifice constraint holds the valve's flow gain at KS whatever the "
               "supply; it acts only at large signals" if name == "Ps" else
               "the volume constraint V0 = beta C holds C (give V0 to let beta move it)"
               if name == "beta" else "at null the plant does not depend on it"))}
    above = scan[ok] > target[None, :]
    if np.all(above) or not np.any(above):
        side = "above" if np.all(above) else "below"
        return out | {"finding": "wrong way", "reason": (
            f"over {lo:.4g}-{hi:.4g} {fp.unit} the bandwidth stays {side} the rig's "
            f"({np.nanmin(scan[:, 0]):.3g}-{np.nanmax(scan[:, 0]):.3g} Hz against "
            f"{bandwidth_hz:g}), and so does the -90 deg frequency: no value reaches it")}
    costs = np.where(ok, np.sqrt(np.mean((scan / target[None, :] - 1.0) ** 2, axis=1)),
                     np.inf)
    k = int(np.argmin(costs))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]

    def cost(v):
        got = response(v)
        return float(np.sqrt(np.mean((got / target - 1.0) ** 2))) if np.all(
            np.isfinite(got)) else ident.PENALTY

    res = scipy.optimize.minimize_scalar(cost, bounds=(a, b), method="bounded",
                                         options={"xatol": 1e-4 * (b - a)})
    value = float(res.x) if res.fun <= costs[k] else float(grid[k])
    got = response(value)
    edge = 1e-3 * (hi - lo)
    return out | {"finding": "fit", "reason": "", "value": value,
                  "bandwidth_hz": float(got[0]), "phase90_hz": float(got[1]),
                  "residual_rms": float(np.sqrt(np.mean((got / target - 1.0) ** 2))),
                  "plausible": bool(p_low <= value <= p_high),
                  "at_bound": bool(value - lo <= edge or hi - value <= edge)}
