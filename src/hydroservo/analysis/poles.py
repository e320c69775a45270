"""Poles: damping, natural frequency, tables, dominant and least damped pairs, contact modes.

Numpy arrays in and out; :func:`control.damp` where it fits.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..model.loops import fine_loop
from ..params import ParameterSet

__all__ = ["ContactModes", "contact_poles", "contact_resonance", "damping_ratio",
           "dominant_poles", "frequency_scale", "hydraulic_poles", "least_damped_pair",
           "min_damping", "natural_frequency", "pole_hz", "pole_table", "pole_text", "pole_zeta",
           "sensor_and_oil_rad_s",
           "slowest_poles", "stability_degree", "track_contact_mode"]


def frequency_scale(*arrays):
    """A frequency scale (rad/s) for tolerances: the largest magnitude, at least 1."""
    vals = [np.abs(np.asarray(a, dtype=complex)).ravel() for a in arrays]
    vals = [v[np.isfinite(v)] for v in vals]
    m = max((v.max() for v in vals if v.size), default=0.0)
    return max(1.0, float(m))


def dominant_poles(poles, zeros=None, cancel_tol=None, rtol=1e-6):
    """The slowest poles: the rightmost real part, with its complex conjugate.

    Rule: the dominant poles are those with the largest real part (for a stable set, the
    smallest ``|Re|``, the slowest decay); poles whose real parts are within
    ``rtol * max(1, max|p|)`` of it are returned together, so a complex pair comes back as the
    pair and a double real root as both poles. A pole that is nearly cancelled by a zero hardly
    shows in the response; to leave such poles out pass `zeros` and `cancel_tol`: each zero
    removes the nearest remaining pole if it is within `cancel_tol`.

    Parameters
    ----------
    poles : array_like of complex
        Poles, rad/s.
    zeros : array_like of complex, optional
        Zeros that may cancel poles (for a unity-feedback loop, the zeros of L), rad/s.
    cancel_tol : float, optional
        Distance (rad/s) within which a zero cancels a pole. Needed with `zeros`.
    rtol : float, optional
        Relative tolerance for equal real parts (default 1e-6).

    Returns
    -------
    ndarray of complex
        The dominant pole(s), positive imaginary part first.

    Examples
    --------
    >>> print(dominant_poles([-10, -2 + 3j, -2 - 3j, -5]))
    [-2.+3.j -2.-3.j]
    >>> print(dominant_poles([-1.01, -20, -5 + 5j, -5 - 5j], zeros=[-1.0], cancel_tol=0.05))
    [-5.+5.j -5.-5.j]
    """
    p = np.asarray(poles, dtype=complex).reshape(-1)
    if (zeros is None) != (cancel_tol is None):
        raise ValueError("pole-zero cancellation needs both zeros and cancel_tol")
    if zeros is not None:
        keep = np.ones(p.size, dtype=bool)
        for z in np.asarray(zeros, dtype=complex).reshape(-1):
            d = np.where(keep, np.abs(p - z), np.inf)
            j = int(np.argmin(d)) if d.size else 0
            if d.size and d[j] <= float(cancel_tol):
                keep[j] = False
        p = p[keep]
    if p.size == 0:
        raise ValueError("no poles left to choose from")
    re_max = p.real.max()
    group = p[p.real >= re_max - rtol * frequency_scale(p)]
    return group[np.argsort(-group.imag, kind="stable")]


def damping_ratio(p):
    """Damping ratio ``zeta = -Re(p) / |p|`` of a pole (1 for a stable real pole).

    Parameters
    ----------
    p : complex or array_like of complex
        Pole(s), rad/s.

    Returns
    -------
    float or ndarray
        Damping ratio (negative for an unstable pole; NaN for a pole at the origin).

    Examples
    --------
    >>> print(f"{damping_ratio(-3 + 4j):.2f}")
    0.60
    """
    p = np.asarray(p, dtype=complex)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = -p.real / np.abs(p)
    return float(z) if z.ndim == 0 else z


def natural_frequency(p):
    """Natural frequency ``wn = |p|`` of a pole, rad/s.

    Parameters
    ----------
    p : complex or array_like of complex
        Pole(s), rad/s.

    Returns
    -------
    float or ndarray
        Natural frequency, rad/s.

    Examples
    --------
    >>> natural_frequency(-3 + 4j)
    5.0
    """
    w = np.abs(np.asarray(p, dtype=complex))
    return float(w) if w.ndim == 0 else w


def pole_hz(s: complex | None) -> float:
    """Natural frequency of one pole, ``|s| / 2 pi``, Hz; NaN for no pole.

    The scalar form of :func:`natural_frequency` for a pole that may be missing (a study's
    least damped pair, a tracked mode). ``|s|`` is Python's complex ``abs``, which can
    differ from numpy's in the last bit: the studies' metrics were always computed so.

    Parameters
    ----------
    s : complex or None
        Pole, rad/s.

    Returns
    -------
    float
        NaN for None or a non-finite pole.

    Examples
    --------
    >>> round(pole_hz(-3 + 4j), 4)
    0.7958
    >>> pole_hz(None)
    nan
    """
    return math.nan if s is None or not np.isfinite(s) else abs(s) / (2 * math.pi)


def pole_zeta(s: complex | None) -> float:
    """Damping ratio of one pole, ``-Re(s) / |s|``; NaN for no pole.

    The scalar form of :func:`damping_ratio` for a pole that may be missing, with
    Python's complex ``abs`` (:func:`pole_hz`).

    Parameters
    ----------
    s : complex or None
        Pole, rad/s.

    Returns
    -------
    float
        NaN for None or a non-finite pole.

    Examples
    --------
    >>> pole_zeta(-3 + 4j)
    0.6
    """
    return math.nan if s is None or not np.isfinite(s) else -s.real / abs(s)


def pole_table(poles):
    """One row per pole: real and imaginary part, natural frequency, damping, time constant.

    Rows are sorted by ``|Re|`` (slowest first; for equal ``|Re|`` positive imaginary part
    first). ``tau_s = -1/Re``: the decay time constant in s, negative for a growing mode
    (its growth time constant), infinite on the imaginary axis.

    Parameters
    ----------
    poles : array_like of complex
        Poles, rad/s.

    Returns
    -------
    list of dict
        Keys ``re``, ``im`` (rad/s), ``wn_rad_s``, ``zeta``, ``tau_s``; values are floats.

    Examples
    --------
    >>> rows = pole_table([-10, -3 + 4j, -3 - 4j])
    >>> [round(rows[0][k], 3) for k in ("re", "im", "wn_rad_s", "zeta", "tau_s")]
    [-3.0, 4.0, 5.0, 0.6, 0.333]
    """
    p = np.asarray(poles, dtype=complex).reshape(-1)
    order = np.lexsort((-p.imag, np.abs(p.real)))
    rows = []
    for q in p[order]:
        with np.errstate(divide="ignore"):
            tau = -1.0 / q.real if q.real != 0 else np.inf
        rows.append(
            {
                "re": float(q.real),
                "im": float(q.imag),
                "wn_rad_s": natural_frequency(q),
                "zeta": damping_ratio(q),
                "tau_s": float(tau),
            }
        )
    return rows


def min_damping(poles: np.ndarray) -> float:
    """Smallest damping ratio of a set of poles (negative: unstable)."""
    poles = np.asarray(poles)
    mags = np.abs(poles)
    mags[mags == 0] = 1.0
    return float(np.min(-poles.real / mags))


def contact_poles(p: ParameterSet) -> np.ndarray:
    """Closed-loop poles with the sensor against a rigid barrier (9 states, computer model)."""
    return np.asarray(fine_loop(p, contact=True).poles())


def hydraulic_poles(p: ParameterSet) -> np.ndarray:
    """The hydraulic pair -zH wH +- j wH sqrt(1 - zH^2) (rad/s)."""
    return np.roots([1.0, 2.0 * p.zH * p.wH, p.wH**2])


#: Imaginary part (relative to the modulus) below which a pole counts as real.
_REAL_TOL = 1e-6


#: Step ratio of the KC grid along which the contact mode is followed.
_TRACK_RATIO = 1.03


def least_damped_pair(poles: np.ndarray) -> complex | None:
    """The complex pole (positive imaginary part) with the smallest damping ratio.

    Parameters
    ----------
    poles : np.ndarray
        Poles, rad/s.

    Returns
    -------
    complex or None
        None when every pole is real (imaginary part below ``1e-6`` of its modulus).

    Examples
    --------
    >>> least_damped_pair(np.array([-1.0, -2 + 20j, -2 - 20j, -5 + 5j, -5 - 5j]))
    (-2+20j)
    >>> least_damped_pair(np.array([-1.0, -3.0])) is None
    True
    """
    poles = np.asarray(poles, dtype=complex)
    upper = poles[poles.imag > _REAL_TOL * np.maximum(np.abs(poles), 1.0)]
    if upper.size == 0:
        return None
    return complex(upper[np.argmin(-upper.real / np.abs(upper))])


class ContactModes(NamedTuple):
    """The contact-resonance pole along a KC sweep (:func:`track_contact_mode`).

    Attributes
    ----------
    modes : list of complex or None
        The contact mode's pole with positive imaginary part (rad/s) at each KC asked for;
        None where the mode is overdamped (its pair has split into two real poles).
    split_kc : float
        The smallest KC of the continuation grid at which the pair is still complex, when it
        splits inside the grid (resolution: the grid's step ratio), lbf/rad; NaN when it
        never does.
    """

    modes: list
    split_kc: float


def track_contact_mode(p: ParameterSet, kcs: np.ndarray | None = None,
                       ratio: float = _TRACK_RATIO,
                       poles_of: Callable[[ParameterSet], np.ndarray] = contact_poles
                       ) -> ContactModes:
    """The contact-resonance pole at each KC, followed from a stiff sensor down.

    The contact resonance is the mode the sensor spring creates. With a stiff sensor it is
    the least damped pair of the contact loop; with a compliant one the servovalve pair is
    less damped and the contact mode merges with the position-loop poles, so it is
    identified by continuation: start at the top of the sweep, or at
    ``KC = 10 I wH^2 / R`` (sensor spring ten times the oil spring) if that is stiffer,
    take the least damped pair there (:func:`least_damped_pair`), and follow it down a log
    grid of step ``ratio`` by the nearest pole. Where it reaches the real axis the pair
    has split into two real poles: the contact mode is overdamped from there down.

    Parameters
    ----------
    p : ParameterSet
        The loop gains used at every KC.
    kcs : np.ndarray, optional
        The stiffnesses wanted, lbf/rad (default: the set's ``KC`` alone, so that
        ``track_contact_mode(p).modes[0]`` is the set's contact mode).
    ratio : float
        Grid step ratio of the continuation (> 1).
    poles_of : callable, optional
        ``poles_of(q)``: the contact loop's poles for a parameter set ``q`` (rad/s).
        Default :func:`hydroservo.contact_poles`, the 9-state loop with the
        computer; e.g. ``lambda q: servo_loop(q, contact=True).poles()`` for the 7-state
        servo.

    Returns
    -------
    ContactModes
        ``modes`` (one per KC of ``kcs``) and ``split_kc``; unpacks as
        ``modes, split_kc = track_contact_mode(...)``.
    """
    kcs = np.atleast_1d(np.asarray([p.KC] if kcs is None else kcs, dtype=float))
    if not ratio > 1:
        raise ValueError(f"ratio must be > 1, not {ratio!r}")
    top = max(float(kcs.max()), 10.0 * p.I * p.wH**2 / p.R)
    n = int(math.ceil(math.log(top / kcs.min()) / math.log(ratio))) + 1
    grid = np.unique(np.concatenate([np.geomspace(kcs.min(), top, n), kcs]))[::-1]
    s: complex | None = None
    split_kc = math.nan
    found: dict[float, complex | None] = {}
    for k, kc in enumerate(grid):
        poles = np.asarray(poles_of(p.replace(KC=float(kc))), dtype=complex)
        if k == 0:
            s = least_damped_pair(poles)
        elif s is not None:
            candidates = poles[poles.imag >= -_REAL_TOL * np.abs(poles)]
            s = complex(candidates[np.argmin(np.abs(candidates - s))])
            if abs(s.imag) <= _REAL_TOL * abs(s):
                s, split_kc = None, float(grid[k - 1])
        found[float(kc)] = s
    return ContactModes([found[float(kc)] for kc in kcs], split_kc)


#: Relative tolerance of the group of slowest poles (equal decay rates at the PG optimum).
_DOMINANT_RTOL = 0.02


def stability_degree(poles) -> float:
    """Decay rate of the slowest closed-loop mode, ``min(-Re p)``, rad/s (negative: unstable).

    Parameters
    ----------
    poles : array_like of complex
        Closed-loop poles, rad/s.

    Returns
    -------
    float

    Examples
    --------
    >>> stability_degree([-3 + 4j, -3 - 4j, -10])
    3.0
    """
    return float(-np.max(np.asarray(poles, dtype=complex).real))


def slowest_poles(poles, rtol: float = _DOMINANT_RTOL) -> np.ndarray:
    """The poles whose decay rate is within ``rtol`` of the slowest one (stable poles).

    At the stability-degree optimum of the PG rule a real pole and a complex pair decay
    equally fast; both belong to the dominant group. Elsewhere this is
    :func:`hydroservo.analysis.rootlocus.dominant_poles`.

    Parameters
    ----------
    poles : array_like of complex
        Poles, rad/s.
    rtol : float
        Relative tolerance on the decay rate.

    Returns
    -------
    ndarray of complex

    Examples
    --------
    >>> slowest_poles([-10.0, -10.1 + 5j, -10.1 - 5j, -50.0]).size
    3
    """
    p = np.asarray(poles, dtype=complex).reshape(-1)
    sigma = stability_degree(p)
    return p[-p.real <= sigma * (1.0 + rtol)]


def sensor_and_oil_rad_s(p: ParameterSet) -> float:
    """The contact frequency of the sensor and oil springs alone, rad/s.

    ``sqrt((R KC + I wH^2) / I)``: the sensor spring (``R KC`` at the axis) in parallel with
    the oil's (``I wH^2``) on the arm's inertia, with no servo around them.

    Parameters
    ----------
    p : ParameterSet

    Returns
    -------
    float
    """
    return math.sqrt((p.R * p.KC + p.I * p.wH**2) / p.I)


def contact_resonance(poles, p: ParameterSet) -> complex | None:
    """The contact resonance among a contact loop's poles: the mode the sensor spring makes.

    Of the complex pairs, the one nearest :func:`sensor_and_oil_rad_s` (the least damped
    pair can be the servovalve's when the sensor is soft).

    Parameters
    ----------
    poles : array_like of complex
        Poles of a loop in contact, rad/s.
    p : ParameterSet

    Returns
    -------
    complex or None
        The pole with positive imaginary part; None when no pole oscillates (an
        overdamped contact).
    """
    poles = np.asarray(poles, dtype=complex)
    cplx = poles[poles.imag > 1e-9]
    if cplx.size == 0:
        return None
    return complex(cplx[np.argmin(np.abs(np.abs(cplx) - sensor_and_oil_rad_s(p)))])


def pole_text(z: complex) -> str:
    """A pole as a person reads it: its real part, or ``re ± imj`` (4 significant digits).

    Parameters
    ----------
    z : complex
        A pole, rad/s. Its imaginary part counts as zero below ``1e-9 max(1, |z|)``; the
        sign of the imaginary part is not shown (a pair prints as its upper pole).

    Returns
    -------
    str

    Examples
    --------
    >>> pole_text(-12.5 + 0j), pole_text(complex(-3.0, -40.25))
    ('-12.5', '-3 ± 40.25j')
    """
    if abs(z.imag) < 1e-9 * max(1.0, abs(z)):
        return f"{z.real:.4g}"
    return f"{z.real:.4g} ± {abs(z.imag):.4g}j"
