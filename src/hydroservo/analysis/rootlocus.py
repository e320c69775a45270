"""Root-locus computations python-control does not provide.

More in ``docs/root-locus.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# scipy loads its submodules when first read (scipy.optimize.brentq): importing the
# package alone costs nothing here (docs/sweeps.md).
import scipy

from ..lazy import lazy_import
from .poles import damping_ratio, dominant_poles, frequency_scale

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")

__all__ = [
    "RootLocusData",
    "closed_loop_poles",
    "root_locus_data",
    "breakaway_points",
    "breakaway_gain",
    "is_double_root",
    "gain_for_damping",
    "max_stable_gain",
]

#: Decades of gain the default grids extend below and above the characteristic gains of a loop.
_GAIN_MARGIN_DECADES = 3.0


@dataclass(frozen=True, eq=False)
class RootLocusData:
    """Closed-loop poles of ``1 + K L(s) = 0`` over a grid of gains, sorted into branches.

    Attributes
    ----------
    gains : ndarray, shape (n,)
        Feedback gains K, increasing. The first is 0 when the grid was chosen automatically.
    loci : ndarray of complex, shape (n, order)
        ``loci[i, j]`` is the pole on branch ``j`` at ``gains[i]`` (rad/s). Columns are
        continuous branches: each row is matched to the previous one by minimum total distance.
    open_loop_poles : ndarray of complex
        Poles of L (rad/s): where the branches start (K = 0).
    zeros : ndarray of complex
        Finite zeros of L (rad/s): where branches end as K grows without bound.
    sys : control.LTI or None
        The open loop the data was computed from, so that a plot can compute exact
        closed-loop poles at other gains.
    """

    gains: np.ndarray
    loci: np.ndarray
    open_loop_poles: np.ndarray
    zeros: np.ndarray
    sys: ct.LTI | None = None


# --------------------------------------------------------------------------------------------
# internals


def _check_loop(L):
    if not isinstance(L, ct.LTI):
        raise TypeError(f"L must be a control.LTI system (ss or tf), not {type(L).__name__}")
    if not L.issiso():
        raise ValueError(f"L must be SISO; it has {L.ninputs} inputs and {L.noutputs} outputs")
    if L.isdtime(strict=True):
        raise ValueError("L must be continuous-time (dt = 0); discrete-time loops are not handled")


def _abcd(L):
    """State-space matrices of SISO L, with B and C as 1-D arrays and D a float."""
    _check_loop(L)
    S = L if isinstance(L, ct.StateSpace) else ct.ss(L)
    A = np.asarray(S.A, dtype=float)
    B = np.asarray(S.B, dtype=float).reshape(-1)
    C = np.asarray(S.C, dtype=float).reshape(-1)
    D = float(np.asarray(S.D, dtype=float).reshape(()))
    return A, B, C, D


def _eigs_at(abcd, gains):
    """Closed-loop eigenvalues (unsorted rows) for each gain in a 1-D array."""
    A, B, C, D = abcd
    BC = np.outer(B, C)
    out = np.empty((len(gains), A.shape[0]), dtype=complex)
    for i, k in enumerate(gains):
        den = 1.0 + k * D
        if abs(den) <= 1e-12 * max(1.0, abs(k * D)):
            raise ValueError(
                f"the closed loop is not proper at gain {k!r}: 1 + K D = 0 with D = {D!r}, "
                "so its poles are at infinity"
            )
        out[i] = np.linalg.eigvals(A - (k / den) * BC)
    return out


def _num_den(L):
    """Numerator and denominator coefficients of L (highest power first, monic denominator).

    `control.tf` of a state-space system returns leading numerator coefficients that should be
    zero but are rounding noise (``-3.6e-15 s^2`` for a system with one zero). Each would put a
    spurious root near infinity, so the numerator is cut to the degree given by the zeros that
    `control.zeros` computes from the state-space pencil.
    """
    _check_loop(L)
    T = ct.tf(L)
    num = np.trim_zeros(np.atleast_1d(np.asarray(T.num[0][0], dtype=float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(T.den[0][0], dtype=float)), "f")
    if not isinstance(L, ct.TransferFunction):
        nz = len(ct.zeros(L))
        if num.size > nz + 1:
            num = num[num.size - (nz + 1) :]
    lead = den[0]
    return num / lead, den / lead


def _sort_branches(rows):
    """Reorder each row of ``rows`` to continue the branches of the row before it."""
    out = np.array(rows, dtype=complex, copy=True)
    for i in range(1, out.shape[0]):
        prev = out[i - 1]
        cost = np.abs(prev[:, None] - out[i][None, :])
        _, cols = scipy.optimize.linear_sum_assignment(cost)
        out[i] = out[i][cols]
    return out


def _characteristic_gains(L, abcd, poles, zeros):
    """Gains at which the loop's features happen: breakaway gains, and for each pole, zero or
    breakaway magnitude w the gain 1/|L(s)| on the circle |s| = w in the left half-plane (the
    gain that moves the locus a distance of the order of w). The value is the median over four
    points of the circle, so that one point falling on a pole or zero does not matter."""
    try:
        bp = breakaway_points(L)
    except (ValueError, np.linalg.LinAlgError):
        bp = np.zeros(0, dtype=_BREAKAWAY_DTYPE)
    freqs = np.concatenate([np.abs(poles), np.abs(zeros), np.abs(bp["s"])])
    freqs = np.unique(freqs[np.isfinite(freqs) & (freqs > 0)])
    if freqs.size == 0:
        freqs = np.array([1.0])
    A, B, C, D = abcd
    n = A.shape[0]
    gains = list(bp["gain"])
    for w in freqs:
        inv = []
        for angle_deg in (97.0, 113.0, 131.0, 149.0):
            s = w * np.exp(1j * np.deg2rad(angle_deg))
            try:
                val = C @ np.linalg.solve(s * np.eye(n) - A, B) + D if n else D
            except np.linalg.LinAlgError:
                continue
            if np.isfinite(val) and abs(val) > 0:
                inv.append(1.0 / abs(val))
        if inv:
            gains.append(float(np.median(inv)))
    gains = np.asarray(gains, dtype=float)
    gains = gains[np.isfinite(gains) & (gains > 0)]
    if gains.size == 0:
        gains = np.array([1.0])
    return gains


def _default_gain_range(L, abcd=None):
    abcd = _abcd(L) if abcd is None else abcd
    poles = np.linalg.eigvals(abcd[0]) if abcd[0].size else np.zeros(0, complex)
    zeros = np.asarray(ct.zeros(L), dtype=complex)
    g = _characteristic_gains(L, abcd, poles, zeros)
    f = 10.0**_GAIN_MARGIN_DECADES
    return float(g.min() / f), float(g.max() * f)


def _check_gain_range(gain_range):
    lo, hi = (float(v) for v in gain_range)
    if not (0 < lo < hi and np.isfinite(hi)):
        raise ValueError(
            f"gain_range must be (low, high) with 0 < low < high < inf, not {gain_range!r}"
        )
    return lo, hi


def _singular_gain(D):
    """The positive gain at which 1 + K D = 0, or None."""
    return -1.0 / D if D < 0 else None


# --------------------------------------------------------------------------------------------
# public API


def closed_loop_poles(L, gain):
    """Closed-loop poles of ``1 + K L(s) = 0`` (negative feedback ``u = -K y``).

    Computed as the eigenvalues of ``A - K B C / (1 + K D)`` from the state-space form of L
    (converted with `control.ss` when L is a transfer function), which stays accurate for
    high-order loops where the roots of ``den + K num`` do not.

    Parameters
    ----------
    L : control.LTI
        SISO continuous-time open loop (state space or transfer function).
    gain : float or array_like of float
        Feedback gain K (a negative K means positive feedback).

    Returns
    -------
    poles : ndarray of complex
        Shape (order,) for a scalar gain, (n, order) for n gains; each row sorted with
        `numpy.sort_complex` (by real part, then imaginary part), in rad/s.

    Raises
    ------
    ValueError
        If ``1 + K D = 0`` (a biproper loop whose closed loop is improper at that gain).

    Examples
    --------
    >>> import control as ct
    >>> L = ct.tf([1], [1, 3, 2, 0])       # 1 / (s (s + 1) (s + 2))
    >>> p = closed_loop_poles(L, 6.0)      # the Routh limit: a pair on the imaginary axis
    >>> print(np.round(p, 6) + 0.0)
    [-3.+0.j        0.-1.414214j  0.+1.414214j]
    """
    abcd = _abcd(L)
    g = np.asarray(gain, dtype=float)
    rows = _eigs_at(abcd, g.reshape(-1))
    rows = np.array([np.sort_complex(r) for r in rows]).reshape(rows.shape)
    return rows[0] if g.ndim == 0 else rows.reshape(g.shape + (rows.shape[1],))


def root_locus_data(L, gains=None, *, num=200, max_points=4000):
    """Root locus of ``1 + K L(s) = 0``: closed-loop poles over gains, sorted into branches.

    Parameters
    ----------
    L : control.LTI
        SISO continuous-time open loop.
    gains : array_like of float, optional
        Gains to evaluate, used as given (sorted). If omitted, the grid is K = 0 followed by
        `num` log-spaced gains spanning three decades below the smallest and three above the
        largest characteristic gain of L (the breakaway gains, and for each pole, zero and
        breakaway magnitude w, the median of ``1/|L(s)|`` over four points of the circle
        ``|s| = w`` in the left half-plane: the gain that moves the locus a distance of order
        w), plus the breakaway gains themselves so that branches meet exactly. The grid is
        then refined (geometric midpoints) wherever a pole moves more than 2 % of
        ``max(|pole|, scale)`` between neighbouring gains (scale: the largest open-loop pole
        or zero magnitude), up to `max_points` gains.
    num : int, optional
        Number of log-spaced gains in the automatic grid (default 200).
    max_points : int, optional
        Cap on the refined automatic grid (default 4000).

    Returns
    -------
    RootLocusData
        Gains, loci (n, order) in continuous branches, open-loop poles and zeros, and L.

    Notes
    -----
    `control.root_locus_map` computes the same loci as roots of ``den + K num`` with a greedy
    nearest-neighbour sort and a linear default grid; this function uses the state-space
    eigenvalues and an optimal assignment between successive gains instead, and keeps
    `control.root_locus_map`'s conventions (``loci[gain_index, branch_index]``).

    Examples
    --------
    >>> import control as ct
    >>> data = root_locus_data(ct.tf([1], [1, 2, 0]))    # 1 / (s (s + 2))
    >>> data.loci.shape[1], float(data.gains[0])
    (2, 0.0)
    >>> bool(np.any(np.isclose(data.gains, 1.0)))         # the breakaway gain is on the grid
    True
    """
    abcd = _abcd(L)
    n = abcd[0].shape[0]
    poles = np.linalg.eigvals(abcd[0]) if n else np.zeros(0, complex)
    zeros = np.asarray(ct.zeros(L), dtype=complex)
    if gains is not None:
        g = np.sort(np.asarray(gains, dtype=float).reshape(-1))
        if g.size == 0:
            raise ValueError("gains is empty")
        rows = _sort_branches(_eigs_at(abcd, g))
        return RootLocusData(g, rows, poles, zeros, L)

    char = _characteristic_gains(L, abcd, poles, zeros)
    f = 10.0**_GAIN_MARGIN_DECADES
    grid = np.concatenate([[0.0], np.geomspace(char.min() / f, char.max() * f, num), char])
    grid = np.unique(grid)
    ks = _singular_gain(abcd[3])
    if ks is not None:
        grid = grid[np.abs(grid - ks) > 1e-9 * ks]
    rows = _eigs_at(abcd, grid)
    rows = _sort_branches(rows)
    scale = frequency_scale(poles, zeros)
    for _ in range(12):
        if grid.size >= max_points:
            break
        step = np.abs(np.diff(rows, axis=0))
        size = np.maximum(np.maximum(np.abs(rows[:-1]), np.abs(rows[1:])), scale)
        bad = np.nonzero(np.any(step > 0.02 * size, axis=1))[0]
        if bad.size == 0:
            break
        bad = bad[: max_points - grid.size]
        lo, hi = grid[bad], grid[bad + 1]
        mid = np.where(lo > 0, np.sqrt(lo * hi), 0.5 * hi)
        if ks is not None:
            mid = mid[np.abs(mid - ks) > 1e-9 * ks]
        grid = np.unique(np.concatenate([grid, mid]))
        rows = _sort_branches(_eigs_at(abcd, grid))
    return RootLocusData(grid, rows, poles, zeros, L)


_BREAKAWAY_DTYPE = np.dtype([("s", float), ("gain", float)])


def breakaway_points(L):
    """Real-axis points where root-locus branches meet (breakaway and break-in points).

    Solves ``N D' - N' D = 0`` for ``L = N/D`` (polynomials from `control.tf`) and keeps the
    real roots s at which ``K = -D(s)/N(s)`` is real and positive, i.e. the points of the
    positive-gain locus where ``dK/ds = 0``. Open-loop multiple poles (K = 0) are left out.

    Parameters
    ----------
    L : control.LTI
        SISO continuous-time open loop.

    Returns
    -------
    points : structured ndarray, dtype ``[("s", float), ("gain", float)]``
        One entry per point, sorted by s: ``points["s"]`` in rad/s, ``points["gain"]`` the
        gain K at which the branches meet there. Empty if there is none.

    Examples
    --------
    >>> import control as ct
    >>> bp = breakaway_points(ct.tf([1], [1, 2, 0]))     # 1 / (s (s + 2))
    >>> print(f"{bp['s'][0]:.4f} {bp['gain'][0]:.4f}")
    -1.0000 1.0000
    """
    num, den = _num_den(L)
    empty = np.zeros(0, dtype=_BREAKAWAY_DTYPE)
    if num.size == 0 or den.size < 2:
        return empty
    P = np.polysub(np.polymul(num, np.polyder(den)), np.polymul(np.polyder(num), den))
    P = np.trim_zeros(P, "f")
    if P.size < 2:
        return empty
    roots = np.roots(P)
    real = roots[np.abs(roots.imag) <= 1e-5 * np.maximum(1.0, np.abs(roots))].real
    found = []
    for s in np.sort(real):
        n_s, d_s = np.polyval(num, s), np.polyval(den, s)
        n_mag = np.polyval(np.abs(num), abs(s))
        d_mag = np.polyval(np.abs(den), abs(s))
        if abs(n_s) <= 1e-12 * n_mag or abs(d_s) <= 1e-10 * d_mag:
            continue  # a zero (K infinite) or an open-loop pole (K = 0)
        k = -d_s / n_s
        if k <= 0:
            continue
        if found and abs(s - found[-1][0]) <= 1e-6 * max(1.0, abs(s)):
            continue  # a multiple root of N D' - N' D, found twice
        found.append((float(s), float(k)))
    return np.array(found, dtype=_BREAKAWAY_DTYPE) if found else empty


def is_double_root(poles, at=None, rtol=1e-5):
    """Whether two of `poles` coincide on the real axis (a double real root).

    Two poles count as one double root when they are within ``tol = rtol * max(1, max|p|)``
    of each other and both have ``|Im| <= tol``; with `at`, their mean must also be within
    `tol` of `at`. (At an exact double root the computed eigenvalues split by about the
    square root of machine precision, which is why the test needs a tolerance.)

    Parameters
    ----------
    poles : array_like of complex
        Poles, rad/s.
    at : float, optional
        Where the double root must be, rad/s.
    rtol : float, optional
        Relative tolerance (default 1e-5).

    Returns
    -------
    bool

    Examples
    --------
    >>> is_double_root([-1 + 1e-9j, -1 - 1e-9j, -3])
    True
    >>> is_double_root([-1.0, -1.1], at=-1.0)
    False
    """
    p = np.asarray(poles, dtype=complex).reshape(-1)
    tol = rtol * frequency_scale(p)
    for i in range(p.size):
        for j in range(i + 1, p.size):
            a, b = p[i], p[j]
            if abs(a - b) > tol or abs(a.imag) > tol or abs(b.imag) > tol:
                continue
            if at is None or abs(0.5 * (a + b).real - float(at)) <= tol:
                return True
    return False


def breakaway_gain(L, between=None, near=None, *, rtol=1e-5):
    """Gain at which two branches meet on the real axis, in a segment or near a point.

    Give exactly one of `between` (a real-axis segment, e.g. two real open-loop poles whose
    branches run toward each other) or `near` (a point; the meeting point closest to it is
    taken, e.g. near the real part of the complex hydraulic pair, whose branches come down to
    the real axis and meet there). The closed-loop poles at the returned gain are checked
    to contain a double real root at the meeting point (`is_double_root`).

    Parameters
    ----------
    L : control.LTI
        SISO continuous-time open loop.
    between : (float, float), optional
        Ends of the real-axis segment, rad/s (either order). If it holds several meeting
        points, the one with the smallest gain is taken.
    near : float, optional
        A real-axis point, rad/s.
    rtol : float, optional
        Tolerance of the double-root check (see `is_double_root`).

    Returns
    -------
    float
        The gain K at which the two poles meet.

    Raises
    ------
    ValueError
        If neither or both of `between` and `near` are given, if the segment or the locus
        holds no meeting point.
    RuntimeError
        If the closed-loop poles at the computed gain do not show a double root (numerical
        trouble: report it with the system).

    Examples
    --------
    >>> import control as ct
    >>> L = ct.tf([1], [1, 3, 2, 0])               # 1 / (s (s + 1) (s + 2))
    >>> print(f"{breakaway_gain(L, between=(-1, 0)):.4f}")
    0.3849
    """
    if (between is None) == (near is None):
        raise ValueError("give exactly one of between=(s1, s2) or near=s0")
    bp = breakaway_points(L)
    if between is not None:
        ends = np.asarray(between, dtype=complex).reshape(-1)
        if ends.size != 2 or np.any(np.abs(ends.imag) > 1e-12 * frequency_scale(ends)):
            raise ValueError(
                f"between must be two real-axis points, not {between!r}; for a complex pair "
                "coming down to the real axis use near=<real part>"
            )
        a, b = np.sort(ends.real)
        tol = 1e-9 * max(1.0, abs(a), abs(b))
        inside = bp[(bp["s"] >= a - tol) & (bp["s"] <= b + tol)]
        if inside.size == 0:
            raise ValueError(
                f"no branches meet on the real axis between {a:g} and {b:g} rad/s; "
                f"meeting points of this locus: {_describe(bp)}"
            )
        pick = inside[np.argmin(inside["gain"])]
    else:
        if bp.size == 0:
            raise ValueError("no branches of this locus meet on the real axis")
        pick = bp[np.argmin(np.abs(bp["s"] - float(near)))]
    s, k = float(pick["s"]), float(pick["gain"])
    poles = closed_loop_poles(L, k)
    if not is_double_root(poles, at=s, rtol=rtol):
        raise RuntimeError(
            f"closed-loop poles at the breakaway gain {k:.6g} show no double root at s = {s:.6g}:"
            f" {poles}"
        )
    return k


def _describe(bp):
    if bp.size == 0:
        return "none"
    return ", ".join(f"s = {s:.4g} (K = {k:.4g})" for s, k in zip(bp["s"], bp["gain"], strict=True))


def _dominant_zeta(abcd, k, zeros, cancel_tol):
    p = _eigs_at(abcd, [k])[0]
    if cancel_tol is None:
        dom = dominant_poles(p)
    else:
        dom = dominant_poles(p, zeros=zeros, cancel_tol=cancel_tol)
    z = damping_ratio(dom)
    z = z[np.isfinite(z)]
    return float(z.min()) if z.size else np.nan


def gain_for_damping(L, zeta, gain_range=None, *, which="smallest", cancel_tol=None, num=400):
    """Gain K at which the dominant closed-loop poles have damping ratio `zeta`.

    The dominant damping (the smallest damping ratio among `dominant_poles` of the closed
    loop; 1 while the slowest pole is real and stable) is scanned over `num` log-spaced gains
    in `gain_range`; each sign change of ``dominant damping - zeta`` is refined with
    `scipy.optimize.brentq`. Sign changes where the damping jumps, because dominance passes
    from one pole to another, are not solutions and are discarded.

    Parameters
    ----------
    L : control.LTI
        SISO continuous-time open loop.
    zeta : float
        Target damping ratio, -1 < zeta < 1 (for zeta = 1, the meeting point on the real axis,
        use `breakaway_gain`).
    gain_range : (float, float), optional
        Positive gains to search. Default: the range `root_locus_data` uses.
    which : {"smallest", "largest"}, optional
        Which gain to return when several reach `zeta` (default the smallest).
    cancel_tol : float, optional
        If given, closed-loop poles within this distance (rad/s) of a zero of L are not
        candidates for dominance (see `dominant_poles`).
    num : int, optional
        Number of scan points (default 400).

    Returns
    -------
    float
        The gain.

    Raises
    ------
    ValueError
        If no gain in the range gives the dominant poles that damping ratio.

    Examples
    --------
    >>> import control as ct
    >>> L = ct.tf([1], [1, 4, 0])                  # 1 / (s (s + 4)): K = (a / (2 zeta))^2
    >>> print(f"{gain_for_damping(L, 0.5):.4f}")
    16.0000
    """
    zeta = float(zeta)
    if not -1.0 < zeta < 1.0:
        raise ValueError(f"zeta must be in (-1, 1), not {zeta!r}; for zeta = 1 use breakaway_gain")
    if which not in ("smallest", "largest"):
        raise ValueError(f"which must be 'smallest' or 'largest', not {which!r}")
    abcd = _abcd(L)
    lo, hi = _default_gain_range(L, abcd) if gain_range is None else _check_gain_range(gain_range)
    zeros = np.asarray(ct.zeros(L), dtype=complex)
    ks = _singular_gain(abcd[3])
    grid = np.geomspace(lo, hi, num)
    if ks is not None:
        grid = grid[np.abs(grid - ks) > 1e-6 * ks]

    def f(k):
        return _dominant_zeta(abcd, k, zeros, cancel_tol) - zeta

    vals = np.array([f(k) for k in grid])
    found = []
    for i in range(grid.size - 1):
        a, b = vals[i], vals[i + 1]
        if not (np.isfinite(a) and np.isfinite(b)):
            continue
        if a == 0:
            found.append(grid[i])
            continue
        if a * b > 0:
            continue
        if ks is not None and grid[i] < ks < grid[i + 1]:
            continue
        k = scipy.optimize.brentq(f, grid[i], grid[i + 1], xtol=1e-14 * grid[i], rtol=1e-12)
        if abs(f(k)) <= 1e-6:
            found.append(k)
    if vals.size and vals[-1] == 0:
        found.append(grid[-1])
    if not found:
        seen = vals[np.isfinite(vals)] + zeta
        span = f"{seen.min():.3g} to {seen.max():.3g}" if seen.size else "undefined"
        raise ValueError(
            f"no gain in [{lo:.4g}, {hi:.4g}] gives the dominant closed-loop poles damping "
            f"ratio {zeta:g}; over that range the dominant damping runs {span}"
        )
    return float(min(found) if which == "smallest" else max(found))


def max_stable_gain(L, gain_range=None, *, num=400):
    """Smallest gain above the stable range at which a closed-loop pole reaches the jw axis.

    The largest real part of the closed-loop poles is scanned over `num` log-spaced gains; from
    the first stable gain on, the first gain where it becomes non-negative is refined with
    `scipy.optimize.brentq`. A stable closed loop is one with every real part below
    ``-1e-9 * max(1, max|p|)``, p the open-loop poles.

    Parameters
    ----------
    L : control.LTI
        SISO continuous-time open loop.
    gain_range : (float, float), optional
        Positive gains to search. Default: the range `root_locus_data` uses.
    num : int, optional
        Number of scan points (default 400). A pole that dips into the right half-plane and
        back between two scan points is missed.

    Returns
    -------
    float
        The gain at which stability is lost, or ``inf`` if the closed loop stays stable up to
        the top of the range.

    Raises
    ------
    ValueError
        If the closed loop is unstable at every scanned gain.

    Examples
    --------
    >>> import control as ct
    >>> L = ct.tf([1], [1, 3, 2, 0])               # 1 / (s (s + 1) (s + 2)): Routh gives 6
    >>> print(f"{max_stable_gain(L):.4f}")
    6.0000
    >>> max_stable_gain(ct.tf([1], [1, 2, 0]))     # second order: stable for every K > 0
    inf
    """
    abcd = _abcd(L)
    lo, hi = _default_gain_range(L, abcd) if gain_range is None else _check_gain_range(gain_range)
    A = abcd[0]
    atol = 1e-9 * frequency_scale(np.linalg.eigvals(A) if A.size else [])
    ks = _singular_gain(abcd[3])
    grid = np.geomspace(lo, hi, num)
    if ks is not None:
        grid = grid[np.abs(grid - ks) > 1e-6 * ks]

    def f(k):
        return float(_eigs_at(abcd, [k])[0].real.max()) if A.size else -np.inf

    vals = np.array([f(k) for k in grid])
    stable = vals < -atol
    if not stable.any():
        raise ValueError(f"the closed loop is unstable at every gain in [{lo:.4g}, {hi:.4g}]")
    first = int(np.argmax(stable))
    for i in range(first, grid.size - 1):
        if vals[i + 1] >= -atol:
            if ks is not None and grid[i] < ks < grid[i + 1]:
                return float(ks)  # poles leave through infinity
            if vals[i + 1] < 0:
                return float(grid[i + 1])  # on the axis to within rounding
            return float(scipy.optimize.brentq(f, grid[i], grid[i + 1], xtol=1e-14 * grid[i],
                                               rtol=1e-12))
    return np.inf


def locus_columns(data: RootLocusData) -> dict[str, np.ndarray]:
    """A root locus as plain columns (for an experiment's traces and saved results).

    Parameters
    ----------
    data : RootLocusData

    Returns
    -------
    dict of str to ndarray
        ``gain`` then ``b{j}_re``, ``b{j}_im`` per branch ``j``.
    """
    out = {"gain": np.asarray(data.gains, dtype=float)}
    for j in range(data.loci.shape[1]):
        out[f"b{j}_re"] = data.loci[:, j].real
        out[f"b{j}_im"] = data.loci[:, j].imag
    return out


def locus_from_columns(columns, open_loop_poles, zeros) -> RootLocusData:
    """The :class:`RootLocusData` that :func:`locus_columns` wrote (without ``sys``).

    Parameters
    ----------
    columns : mapping of str to array_like
    open_loop_poles, zeros : array_like of complex, or of [re, im] pairs

    Returns
    -------
    RootLocusData
    """
    n = sum(1 for k in columns if k.endswith("_re"))
    loci = np.stack([np.asarray(columns[f"b{j}_re"]) + 1j * np.asarray(columns[f"b{j}_im"])
                     for j in range(n)], axis=1)
    return RootLocusData(np.asarray(columns["gain"], dtype=float), loci,
                         as_complex(open_loop_poles), as_complex(zeros))


def as_complex(values) -> np.ndarray:
    """Complex numbers from complex values or ``[re, im]`` pairs (as JSON stores them)."""
    a = np.asarray(values)
    if a.ndim == 2 and a.shape[1] == 2 and not np.iscomplexobj(a):
        return a[:, 0] + 1j * a[:, 1]
    return a.astype(complex).reshape(-1)
