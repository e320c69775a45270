"""Response metrics from plain arrays: step response and closed-loop frequency response.

Times are in s, frequencies in Hz where a name ends in ``_hz`` and in rad/s where it ends in
``_rad_s``, gains in dB, phases in rad on input. Every crossing is interpolated linearly between
the two samples that bracket it (in time for the step response, in ``log10 f`` for the frequency
response), so the metrics do not move in steps of the sample spacing.
"""

from __future__ import annotations

import math

import numpy as np

from ..lazy import lazy_import

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")

__all__ = [
    "step_metrics",
    "frequency_metrics",
    "bandwidth_hz",
    "phase_crossing_hz",
    "rolloff_db_per_decade",
    "slope_between",
    "frequency_response",
    "position_response",
    "first_reach",
    "settling_time",
    "time_to_reach",
    "ringing_hz",
    "end_window",
    "STEADY_WINDOW_SHARE",
    "contact_metrics",
    "load_release_metrics",
    "setpoint_metrics",
]


def _as_1d(name, x):
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"{name} must be 1-D, not of shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} holds non-finite values")
    return a


def _interp_x(x0, x1, y0, y1, level):
    """x where the segment (x0, y0)-(x1, y1) reaches level."""
    if y1 == y0:
        return x0
    return x0 + (level - y0) * (x1 - x0) / (y1 - y0)


def first_reach(t, u, level):
    """First time u reaches level from below, interpolated; NaN if it never does."""
    idx = np.nonzero(u >= level)[0]
    if idx.size == 0:
        return np.nan
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    return float(_interp_x(t[i - 1], t[i], u[i - 1], u[i], level))


# --------------------------------------------------------------------------------------------
# step response


def step_metrics(t, y, final_value=None, rise=(0.1, 0.9), settling_band=0.02):
    """Rise time, overshoot, settling time and peak of a step response.

    The step is taken to start at ``t[0]`` from ``y[0]``; all times are measured from ``t[0]``.
    The response is normalised as ``u = (y - y[0]) / (final_value - y[0])``, so the rules below
    hold for steps of either sign.

    - rise time: from the first time u reaches ``rise[0]`` to the first time it reaches
      ``rise[1]`` (each crossing interpolated linearly between samples);
    - overshoot: ``100 (max u - 1)`` in percent of the step, 0 when u never exceeds 1;
    - peak time: time of the sample where u is largest (the first one if several);
    - settling time: the last time u is outside ``1 +- settling_band``, i.e. the time at which
      it enters the band for good, interpolated between the last sample outside and the next.

    Parameters
    ----------
    t : array_like of float, shape (n,)
        Times, s, strictly increasing.
    y : array_like of float, shape (n,)
        Response samples (any unit).
    final_value : float, optional
        The value the response settles to. Default: the last sample ``y[-1]``; pass the known
        value (e.g. the DC gain times the step) when the record is short.
    rise : (float, float), optional
        Fractions of the step that bound the rise time (default 10 % to 90 %).
    settling_band : float, optional
        Half-width of the settling band as a fraction of the step (default 0.02).

    Returns
    -------
    dict
        ``rise_time_s``, ``overshoot_pct``, ``settling_time_s``, ``peak_time_s``,
        ``final_value`` and ``peak_value`` (in y's unit). A time the record does not reach (a
        rise that is not completed, a response still outside the band at the last sample) is
        NaN.

    Raises
    ------
    ValueError
        If the arrays are not 1-D of equal length >= 2, t is not increasing, or the response
        has no step (final value equal to the initial value).

    Examples
    --------
    >>> t = np.linspace(0.0, 10.0, 10001)
    >>> m = step_metrics(t, 1.0 - np.exp(-t), final_value=1.0)    # first order, tau = 1 s
    >>> print(f"{m['rise_time_s']:.4f} {np.log(9):.4f}")          # tau ln 9
    2.1972 2.1972
    >>> print(f"{m['settling_time_s']:.3f} {np.log(50):.3f}")     # tau ln 50
    3.912 3.912
    """
    t = _as_1d("t", t)
    y = _as_1d("y", y)
    if t.size != y.size or t.size < 2:
        raise ValueError(f"t and y must have the same length >= 2 (got {t.size} and {y.size})")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    lo, hi = (float(v) for v in rise)
    if not 0.0 <= lo < hi <= 1.0:
        raise ValueError(f"rise must be (low, high) with 0 <= low < high <= 1, not {rise!r}")
    if not settling_band > 0:
        raise ValueError(f"settling_band must be positive, not {settling_band!r}")
    y0 = float(y[0])
    yf = float(y[-1]) if final_value is None else float(final_value)
    step = yf - y0
    if abs(step) <= 1e-12 * max(abs(yf), abs(y0), np.finfo(float).tiny):
        raise ValueError(
            f"the response has no step: final value {yf!r} equals the initial value {y0!r}"
        )
    u = (y - y0) / step
    t_rel = t - t[0]

    rise_time = first_reach(t_rel, u, hi) - first_reach(t_rel, u, lo)

    i_pk = int(np.argmax(u))
    overshoot = max(0.0, 100.0 * (float(u[i_pk]) - 1.0))

    outside = np.abs(u - 1.0) > settling_band
    if not outside.any():
        settling = 0.0
    else:
        j = int(np.nonzero(outside)[0][-1])
        if j == u.size - 1:
            settling = np.nan
        else:
            edge = 1.0 + np.sign(u[j] - 1.0) * settling_band
            settling = float(_interp_x(t_rel[j], t_rel[j + 1], u[j], u[j + 1], edge))

    return {
        "rise_time_s": float(rise_time),
        "overshoot_pct": float(overshoot),
        "settling_time_s": float(settling),
        "peak_time_s": float(t_rel[i_pk]),
        "final_value": yf,
        "peak_value": float(y[i_pk]),
    }


# --------------------------------------------------------------------------------------------
# frequency response


def _freq_arrays(omega_rad_s, mag):
    w = _as_1d("omega_rad_s", omega_rad_s)
    m = _as_1d("mag", mag)
    if w.size != m.size or w.size < 2:
        raise ValueError(
            f"omega_rad_s and mag must have the same length >= 2 (got {w.size} and {m.size})"
        )
    if w[0] <= 0 or np.any(np.diff(w) <= 0):
        raise ValueError("omega_rad_s must be positive and strictly increasing")
    if np.any(m <= 0):
        raise ValueError("mag must be positive (a linear amplitude ratio, not dB)")
    return w / (2 * np.pi), 20.0 * np.log10(m)


def bandwidth_hz(omega_rad_s, mag, drop_db=3.0):
    """Frequency where the gain first falls `drop_db` below its low-frequency value.

    The low-frequency gain is the gain at the lowest frequency supplied; the crossing is
    interpolated linearly in dB against ``log10 f``.

    Parameters
    ----------
    omega_rad_s : array_like of float
        Frequencies, rad/s, positive and increasing.
    mag : array_like of float
        Amplitude ratio (linear) at those frequencies.
    drop_db : float, optional
        Drop that defines the bandwidth (default 3 dB).

    Returns
    -------
    float
        Bandwidth, Hz.

    Raises
    ------
    ValueError
        If the gain does not fall that far within the frequencies given.

    Examples
    --------
    >>> w = np.logspace(-4, 2, 2001)                   # 1 / (s + 1): half power at 1 rad/s
    >>> print(f"{bandwidth_hz(w, 1 / np.abs(1j * w + 1), drop_db=10 * np.log10(2)):.5f}")
    0.15915
    """
    f, db = _freq_arrays(omega_rad_s, mag)
    level = db[0] - float(drop_db)
    idx = np.nonzero(db <= level)[0]
    if idx.size == 0:
        raise ValueError(
            f"the gain does not fall {drop_db:g} dB below its low-frequency value between "
            f"{f[0]:.4g} and {f[-1]:.4g} Hz (lowest gain {db.min() - db[0]:.3g} dB): extend the "
            "frequency range upward"
        )
    i = int(idx[0])
    x = _interp_x(np.log10(f[i - 1]), np.log10(f[i]), db[i - 1], db[i], level)
    return float(10.0**x)


def phase_crossing_hz(omega_rad_s, phase_rad, phase_deg=-90.0):
    """First frequency where the phase falls through `phase_deg`.

    The phase is taken as unwrapped (`numpy.unwrap`) and shifted by a multiple of 360 deg so
    that it starts in (-180, 180] deg; the crossing is interpolated linearly against
    ``log10 f``.

    Parameters
    ----------
    omega_rad_s : array_like of float
        Frequencies, rad/s, positive and increasing.
    phase_rad : array_like of float
        Phase, rad, at those frequencies.
    phase_deg : float, optional
        Phase to cross, deg (default -90).

    Returns
    -------
    float
        Frequency of the crossing, Hz.

    Raises
    ------
    ValueError
        If the phase starts at or below `phase_deg`, or does not reach it in the range.

    Examples
    --------
    >>> w = np.logspace(0, 2, 501)
    >>> h = 100 / ((1j * w) ** 2 + 2 * 0.3 * 10 * (1j * w) + 100)     # wn = 10 rad/s
    >>> print(f"{phase_crossing_hz(w, np.angle(h)) * 2 * np.pi:.4f}")
    10.0000
    """
    w = _as_1d("omega_rad_s", omega_rad_s)
    ph = _as_1d("phase_rad", phase_rad)
    if w.size != ph.size or w.size < 2:
        raise ValueError("omega_rad_s and phase_rad must have the same length >= 2")
    if w[0] <= 0 or np.any(np.diff(w) <= 0):
        raise ValueError("omega_rad_s must be positive and strictly increasing")
    f = w / (2 * np.pi)
    deg = np.rad2deg(np.unwrap(ph))
    deg = deg - 360.0 * np.ceil((deg[0] - 180.0) / 360.0)
    level = float(phase_deg)
    if deg[0] <= level:
        raise ValueError(
            f"the phase starts at {deg[0]:.4g} deg, already at or below {level:g} deg: extend "
            "the frequency range downward"
        )
    idx = np.nonzero(deg <= level)[0]
    if idx.size == 0:
        raise ValueError(
            f"the phase does not reach {level:g} deg between {f[0]:.4g} and {f[-1]:.4g} Hz "
            f"(it ends at {deg[-1]:.4g} deg)"
        )
    i = int(idx[0])
    x = _interp_x(np.log10(f[i - 1]), np.log10(f[i]), deg[i - 1], deg[i], level)
    return float(10.0**x)


def rolloff_db_per_decade(omega_rad_s, mag, band_hz):
    """Least-squares slope of the gain in dB against ``log10 f`` over a frequency band.

    Parameters
    ----------
    omega_rad_s : array_like of float
        Frequencies, rad/s, positive and increasing.
    mag : array_like of float
        Amplitude ratio (linear).
    band_hz : (float, float)
        Band to fit, Hz; the samples with ``f1 <= f <= f2`` are used.

    Returns
    -------
    float
        Slope, dB/decade (negative for a roll-off).

    Raises
    ------
    ValueError
        If the band holds fewer than 3 samples.

    Examples
    --------
    >>> w = np.logspace(-1, 4, 501)
    >>> print(f"{rolloff_db_per_decade(w, 1 / np.abs(1j * w + 1), (100, 1000)):.2f}")
    -20.00
    """
    f, db = _freq_arrays(omega_rad_s, mag)
    f1, f2 = sorted(float(v) for v in band_hz)
    sel = (f >= f1 * (1 - 1e-12)) & (f <= f2 * (1 + 1e-12))
    if np.count_nonzero(sel) < 3:
        raise ValueError(
            f"the roll-off band {f1:.4g} to {f2:.4g} Hz holds {np.count_nonzero(sel)} samples "
            f"of the response ({f[0]:.4g} to {f[-1]:.4g} Hz); at least 3 are needed"
        )
    slope, _ = np.polyfit(np.log10(f[sel]), db[sel], 1)
    return float(slope)


def slope_between(f_hz, mag_db, band_hz) -> float:
    """The gain's slope between the two ends of a band, dB/decade: the chord of the
    curve in dB against ``log10 f``, each end interpolated (what a reader takes off a plot
    between two frequencies; any sampling, unlike the least-squares fit of
    :func:`rolloff_db_per_decade`).

    Parameters
    ----------
    f_hz : array_like of float
        Frequencies, Hz, increasing.
    mag_db : array_like of float
        Gain, dB.
    band_hz : (float, float)
        The band's ends, Hz, within ``f_hz``.

    Returns
    -------
    float
        NaN when an end lies outside ``f_hz``.

    Examples
    --------
    >>> f = np.logspace(0, 3, 301)
    >>> round(slope_between(f, -20 * np.log10(f), (10.0, 20.0)), 6)
    -20.0
    """
    f = np.asarray(f_hz, dtype=float)
    db = np.asarray(mag_db, dtype=float)
    lo, hi = sorted(float(v) for v in band_hz)
    if not (f[0] <= lo < hi <= f[-1]):
        return math.nan
    x = np.log10(f)
    return float((np.interp(math.log10(hi), x, db) - np.interp(math.log10(lo), x, db))
                 / (math.log10(hi) - math.log10(lo)))


def _resonance(f, db):
    """Peak gain (dB) and, if it is an interior maximum above the first sample, its frequency
    (parabolic interpolation in log10 f); NaN frequency otherwise."""
    i = int(np.argmax(db))
    if i == 0 or i == db.size - 1 or db[i] <= db[0]:
        return float(db[i]), np.nan
    x = np.log10(f[i - 1 : i + 2])
    y = db[i - 1 : i + 2]
    a, b, c = np.polyfit(x - x[1], y, 2)
    if a >= 0:
        return float(db[i]), float(f[i])
    xv = -b / (2 * a)
    return float(c - b * b / (4 * a)), float(10.0 ** (x[1] + xv))


def frequency_metrics(
    omega_rad_s, mag, phase_rad, *, rolloff_band=None, drop_db=3.0, errors="raise"
):
    """Bandwidth, -90 deg frequency, roll-off, DC gain and resonance of a closed-loop response.

    Meant for a closed-loop response such as th/thc whose gain is flat at low frequency.

    - ``dc_gain_db``: the gain at the lowest frequency given;
    - ``bandwidth_hz``: first frequency where the gain is `drop_db` (3 dB) below
      ``dc_gain_db``, interpolated on log-frequency (`bandwidth_hz`);
    - ``phase90_hz``: first frequency where the phase falls through -90 deg, interpolated on
      log-frequency (`phase_crossing_hz`);
    - ``rolloff_db_per_decade``: least-squares slope of the gain in dB against ``log10 f``
      (`rolloff_db_per_decade`). Rule: over the decade above the bandwidth,
      ``[f_bw, 10 f_bw]``, cut at the highest frequency given, which must leave at least a
      quarter of a decade; `rolloff_band` overrides the band. Near the bandwidth the slope has
      not reached its asymptote (a first-order lag gives about -16.6 dB/decade over
      ``[f_bw, 10 f_bw]``, -20 only well above it): pass a band well above the bandwidth for
      the asymptotic roll-off;
    - ``peak_db`` and ``resonant_hz``: the largest gain and its frequency (parabolic
      interpolation in log-frequency); ``resonant_hz`` is NaN when the largest gain is at
      either end of the range or not above ``dc_gain_db`` (no resonant peak).

    Parameters
    ----------
    omega_rad_s : array_like of float
        Frequencies, rad/s, positive and increasing.
    mag : array_like of float
        Amplitude ratio (linear).
    phase_rad : array_like of float
        Phase, rad (unwrapped or not).
    rolloff_band : (float, float), optional
        Band for the roll-off fit, Hz (default: the rule above).
    drop_db : float, optional
        Gain drop that defines the bandwidth, dB (default 3).
    errors : {"raise", "nan"}, optional
        With "raise" (default) a crossing that the range does not contain raises
        `ValueError`; with "nan" that metric is NaN (and the roll-off, if its default band
        depends on a missing bandwidth).

    Returns
    -------
    dict
        ``bandwidth_hz``, ``phase90_hz``, ``rolloff_db_per_decade``, ``dc_gain_db``,
        ``peak_db``, ``resonant_hz``.

    Raises
    ------
    ValueError
        If a crossing or the roll-off band is not within the frequencies given (with
        ``errors="raise"``), or the inputs are malformed.

    Examples
    --------
    >>> f = np.logspace(-2, np.log10(20), 400)                   # 0.01 to 20 Hz
    >>> w = 2 * np.pi * f
    >>> h = 1 / (1j * w / (2 * np.pi * 2.0) + 1)                 # first order, corner 2 Hz
    >>> m = frequency_metrics(w, np.abs(h), np.angle(h), errors="nan")
    >>> print(f"{m['bandwidth_hz']:.2f} Hz, phase90 {m['phase90_hz']}")   # never reaches -90
    2.00 Hz, phase90 nan
    """
    if errors not in ("raise", "nan"):
        raise ValueError(f"errors must be 'raise' or 'nan', not {errors!r}")
    f, db = _freq_arrays(omega_rad_s, mag)

    def attempt(fn, *args):
        try:
            return fn(*args)
        except ValueError:
            if errors == "raise":
                raise
            return np.nan

    bw = attempt(bandwidth_hz, omega_rad_s, mag, drop_db)
    ph90 = attempt(phase_crossing_hz, omega_rad_s, phase_rad, -90.0)

    if rolloff_band is not None:
        rolloff = attempt(rolloff_db_per_decade, omega_rad_s, mag, rolloff_band)
    elif not np.isfinite(bw):
        rolloff = np.nan
    else:
        top = min(10.0 * bw, float(f[-1]))
        if np.log10(top / bw) < 0.25:
            msg = (
                f"the response ends at {f[-1]:.4g} Hz, less than a quarter decade above the "
                f"bandwidth {bw:.4g} Hz: extend the range or pass rolloff_band"
            )
            if errors == "raise":
                raise ValueError(msg)
            rolloff = np.nan
        else:
            rolloff = attempt(rolloff_db_per_decade, omega_rad_s, mag, (bw, top))

    peak_db, resonant_hz = _resonance(f, db)
    return {
        "bandwidth_hz": float(bw),
        "phase90_hz": float(ph90),
        "rolloff_db_per_decade": float(rolloff),
        "dc_gain_db": float(db[0]),
        "peak_db": peak_db,
        "resonant_hz": resonant_hz,
    }


def frequency_response(sys, f_hz):
    """Amplitude ratio and unwrapped phase of a SISO system at given frequencies.

    A thin wrapper over `control.frequency_response` that returns plain arrays.

    Parameters
    ----------
    sys : control.LTI
        SISO system.
    f_hz : array_like of float
        Frequencies, Hz.

    Returns
    -------
    omega_rad_s : ndarray
        Frequencies, rad/s.
    mag : ndarray
        Amplitude ratio (linear).
    phase_rad : ndarray
        Phase, rad, unwrapped along frequency (`numpy.unwrap`) from its value in (-pi, pi] at
        the first frequency. Unwrapping needs the phase to change by less than pi between
        neighbouring frequencies: sample densely (and in increasing order).

    Examples
    --------
    >>> import control as ct
    >>> w, mag, ph = frequency_response(ct.tf([1], [1, 3, 3, 1]), np.logspace(-2, 1, 200))
    >>> print(np.round(np.rad2deg(ph[[0, -1]]), 1))      # (s + 1)^-3 passes -180 deg
    [ -10.8 -267.3]
    """
    if not sys.issiso():
        raise ValueError("sys must be SISO")
    omega = 2 * np.pi * np.atleast_1d(np.asarray(f_hz, dtype=float))
    resp = ct.frequency_response(sys, omega, squeeze=True)
    h = np.atleast_1d(np.asarray(resp.complex)).reshape(-1)
    return np.asarray(resp.omega, dtype=float), np.abs(h), np.unwrap(np.angle(h))


def contact_metrics(sim) -> dict[str, float]:
    """Peak and final force, peak pressure and the first contact time of a run."""
    F = sim.output("F")
    contact = sim.in_contact()
    k0 = int(np.argmax(contact)) if contact.any() else None
    return {"peak_force_lb": float(F.max()), "final_force_lb": float(F[-1]),
            "peak_pressure_psi": float(np.max(np.abs(sim.signal("dP")))),
            "contact_time_s": float(sim.t[k0]) if k0 is not None else math.nan}


#: The share of a run at its end whose mean is its "steady" value (fg1-tradeoff's plateau
#: too): a force still ringing at the end has no steady sample, only a mean and a ripple.
STEADY_WINDOW_SHARE = 0.2


def end_window(t, x, share: float = STEADY_WINDOW_SHARE) -> dict[str, float]:
    """The mean of ``x`` over the last ``share`` of the run and its ripple about it.

    Parameters
    ----------
    t, x : array_like of float
        Times (increasing) and the signal.
    share : float, optional
        The share of the run's duration at its end (default :data:`STEADY_WINDOW_SHARE`).

    Returns
    -------
    dict
        ``mean``, ``ripple`` (half the peak-to-peak in the window), ``from_s`` and
        ``to_s`` (the window).

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 1001)
    >>> w = end_window(t, 24.0 + 3.0 * np.sin(2 * np.pi * 30 * t))
    >>> round(w["mean"], 2), round(w["ripple"], 2), w["from_s"]
    (24.0, 3.0, 0.8)
    """
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    start = t[-1] - share * (t[-1] - t[0])
    sel = t >= start - 1e-12 * max(1.0, abs(t[-1]))
    window = x[sel]
    return {"mean": float(np.mean(window)),
            "ripple": float((window.max() - window.min()) / 2.0),
            "from_s": float(start), "to_s": float(t[-1])}


def ringing_hz(t: np.ndarray, force: np.ndarray, t0: float, window: float = 0.15) -> float:
    """Frequency of the force oscillation after contact, from the spacing of its peaks."""
    sel = (t >= t0) & (t <= t0 + window)
    f, tt = force[sel], t[sel]
    if len(f) < 5:
        return math.nan
    peaks = np.flatnonzero((f[1:-1] > f[:-2]) & (f[1:-1] >= f[2:])) + 1
    if len(peaks) < 3:  # two peaks are an overshoot and a wobble, not a ringing
        return math.nan
    return float(1.0 / np.mean(np.diff(tt[peaks])))


def settling_time(t: np.ndarray, force: np.ndarray, t0: float, target: float,
                  band: float) -> float:
    """Time from ``t0`` until the force settles within ``band`` of the step to ``target``, s.

    The 2 %-style settling time of :func:`hydroservo.analysis.response.step_metrics` for the
    record from ``t0`` on, read as a step from the force at ``t0`` to ``target``. NaN when
    it is still outside the band at the end of the run, or when there is no finite step.
    """
    sel = t >= t0
    if sel.sum() < 2 or not math.isfinite(target):
        return math.nan
    try:
        return step_metrics(t[sel], force[sel], final_value=target,
                                             settling_band=band)["settling_time_s"]
    except ValueError:  # no step: the force at t0 is already the target
        return math.nan


def time_to_reach(t: np.ndarray, force: np.ndarray, t0: float, level: float) -> float:
    """Time from ``t0`` until the force first reaches ``level``, s (NaN: never).

    The crossing helper of :mod:`hydroservo.analysis.response` (interpolated between the
    samples that bracket it; 0 if the force is at or above ``level`` at ``t0``).
    """
    sel = t >= t0
    return float(first_reach(t[sel] - t0, force[sel], level))


def position_response(sys, f_hz):
    """The closed-loop response ``th/thc`` of a servo loop and its metrics.

    Parameters
    ----------
    sys : control.StateSpace
        A loop with input ``thc`` and output ``th`` (:func:`hydroservo.servo_loop`), or a
        SISO system.
    f_hz : array_like of float
        Frequencies, Hz, increasing.

    Returns
    -------
    mag, phase_rad : ndarray
        :func:`frequency_response` of ``th/thc``.
    metrics : dict
        :func:`frequency_metrics` (``errors="nan"``: a metric the response lacks is NaN).
    """
    siso = sys["th", "thc"] if getattr(sys, "ninputs", 1) > 1 or getattr(sys, "noutputs", 1) > 1 \
        else sys
    _w, mag, phase = frequency_response(siso, f_hz)
    fm = frequency_metrics(2 * np.pi * np.asarray(f_hz, dtype=float), mag, phase, errors="nan")
    return mag, phase, fm


def load_release_metrics(t, th, th_dot, on_s: float, off_s: float) -> dict[str, float]:
    """The steady rate under a load held from ``on_s`` to ``off_s``, and the drift after.

    Parameters
    ----------
    t, th, th_dot : array_like
        Time (s), angle (rad) and rate (rad/s).
    on_s, off_s : float
        When the load came on and off, s (``off_s`` at the end: no release).

    Returns
    -------
    dict
        ``rate_rad_s`` (mean rate over the last 40 % of the load), ``position_at_release_rad``,
        ``position_after_release_rad`` (at the end) and ``drift_after_release_rad`` (NaN
        without a release).
    """
    t, th, v = (np.asarray(a, dtype=float) for a in (t, th, th_dot))
    steady = (t > on_s + 0.6 * (off_s - on_s)) & (t < off_s)
    after = t >= off_s
    at_release = float(np.interp(off_s, t, th))
    return {"rate_rad_s": float(np.mean(v[steady])),
            "position_at_release_rad": at_release,
            "position_after_release_rad": float(th[-1]),
            "drift_after_release_rad": float(th[-1] - at_release) if after.any() else math.nan}


def setpoint_metrics(force, contact, target_lb: float) -> dict[str, float]:
    """How a force run ends against its setpoint, and how far it overshoots after contact.

    Parameters
    ----------
    force : array_like
        Contact force, lbf.
    contact : array_like of bool
        Whether each sample is in contact.
    target_lb : float
        The force setpoint, lbf.

    Returns
    -------
    dict
        ``final_force_lb``, ``force_error_lb`` (final minus setpoint) and ``overshoot_lb``
        (largest force from first contact above the setpoint, or 0).
    """
    F, contact = np.asarray(force, dtype=float), np.asarray(contact, dtype=bool)
    after = F[np.argmax(contact):] if contact.any() else F
    return {"final_force_lb": float(F[-1]), "force_error_lb": float(F[-1] - target_lb),
            "overshoot_lb": float(max(after.max() - target_lb, 0.0))}
