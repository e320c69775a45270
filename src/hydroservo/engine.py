"""The one simulation engine: a piecewise-affine hybrid system advanced exactly.

Every experiment, continuous or with the computer in the loop, runs through
:func:`simulate` (one case) or :func:`simulate_batch` (many). Written here because no
library fits: scipy's ``solve_ivp`` restarted at every computer update costs about
0.1 ms per restart, and python-control has no hybrid (contact) simulation.

How it works
------------
Between two steps (two computer updates, or two output instants) the inputs are held
(zero-order hold), and in each *mode* (free / in contact / barrier broken, load pressure
at its limit or not, valve current at its limit or not) the servo is linear. With the
augmented state ``z = [x; u; 1]`` it obeys ``z' = M_m z``, whose exact transition over a
step ``h`` is ``expm(M_m h)``, computed once per mode (scipy) before the run.

Mode changes are *guards*: linear functions ``g . z`` whose upward zero crossing switches
the mode (contact when ``th - thB`` turns positive, and so on). When a step's end shows a
crossing (or the cubic through both ends' values and slopes shows a graze), the step is
replayed in sub-steps ``h/N`` (also exact), and inside the sub-step the crossing time is
found by a root search on the Taylor polynomial of the exactly known trajectory (the
sub-step is short enough for the series to converge to round-off). The step then
continues from the crossing in the new mode. Non-linear force laws make the system
non-linear: those runs fall back to fixed-step RK4 inside the step, with the same guards.

The stepping loop is compiled with numba and dispatches on ``controller`` kind: none
(continuous experiments) or FEEL (the PDP-9 with A/D and D/A, :mod:`hydroservo.feel`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np
import scipy.linalg

from . import feel as feel_program
from .control_laws import ForceLaw, force_law_scalar
from .errors import SimulationDivergedError, UnstableDesignError
from .interfaces import DEFAULT_INTERFACE, adc_count, adrb_word
from .loops import fine_loop, servo_loop
from .parameters import ParameterSet

FREE, CONTACT, BROKEN = 0, 1, 2
_TAYLOR_TERMS = 24
_SUBSTEP_NORM = 0.5  # ||M_balanced|| * substep: the Taylor series then converges fast
_RK4_NORM = 0.05  # ||M_balanced|| * RK4 step for the non-linear fallback
_DIVERGED = 1e12  # |state| beyond this is not physics any more


@dataclass(frozen=True)
class Mode:
    """One linear regime of the servo.

    Attributes
    ----------
    contact : int
        0 free, 1 in contact with the barrier, 2 barrier broken away (free for good).
    pressure : int
        -1, 0, +1: load pressure at its negative limit, free, at its positive limit.
    current : int
        -1, 0, +1: valve current saturated low, free, saturated high.
    """

    contact: int = FREE
    pressure: int = 0
    current: int = 0


@dataclass
class HybridModel:
    """The servo as a set of affine modes with guards, ready for the compiled loop.

    Build it with :func:`build_model`. ``z = [states; inputs; 1]``.
    """

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    modes: tuple[Mode, ...]
    M: np.ndarray  # (modes, nz, nz)
    C: np.ndarray  # (modes, outputs, nz)
    guards: np.ndarray  # (modes, max_guards, nz)
    n_guards: np.ndarray  # (modes,)
    guard_target: np.ndarray  # (modes, max_guards) mode index after the crossing
    guard_clamp: np.ndarray  # (modes, max_guards) state index set on crossing, or -1
    guard_value: np.ndarray  # (modes, max_guards) value it is set to
    nl_b: np.ndarray  # (nz,) where the non-linear term enters (zeros: linear model)
    nl_c: np.ndarray  # (nz,) the law's argument c . z
    nl_law: tuple[int, float, float, float, float]  # code, ref, deadband, limit, gain
    scale: np.ndarray  # (modes, nz) diagonal balancing for the Taylor series
    M_balanced: np.ndarray
    norm: float  # max over modes of ||M_balanced||_1
    params: ParameterSet | None = None
    allow_unstable: bool = False
    _tables: dict = field(default_factory=dict, repr=False)

    @property
    def nz(self) -> int:
        return self.M.shape[1]

    @property
    def is_linear(self) -> bool:
        return not np.any(self.nl_b)

    def index(self, name: str) -> int:
        """Position of a state or input in ``z``."""
        names = self.states + self.inputs
        if name not in names:
            raise KeyError(f"{name!r} is neither a state nor an input ({', '.join(names)})")
        return names.index(name)

    def mode_index(self, mode: Mode) -> int:
        return self.modes.index(mode)

    def tables(self, h: float) -> tuple[np.ndarray, np.ndarray, int]:
        """Exact transitions over a step ``h`` and its sub-step ``h/N``, cached by ``h``."""
        key = round(h, 15)
        if key not in self._tables:
            n_sub = max(1, 2 ** math.ceil(math.log2(max(h * self.norm / _SUBSTEP_NORM, 1.0))))
            step = np.stack([scipy.linalg.expm(m * h) for m in self.M])
            sub = np.stack([scipy.linalg.expm(m * (h / n_sub)) for m in self.M])
            self._tables[key] = (step, sub, n_sub)
        return self._tables[key]

    @property
    def guard_slopes(self) -> np.ndarray:
        """Rows ``G M`` per mode: a guard's time derivative is ``guard_slopes . z``."""
        if "guard_slopes" not in self._tables:
            self._tables["guard_slopes"] = np.einsum("mgk,mkl->mgl", self.guards, self.M)
        return self._tables["guard_slopes"]

    def unstable_poles(self) -> dict[Mode, np.ndarray]:
        """Poles with positive real part of each unsaturated mode (free, contact).

        Saturated modes are left out: there the clamped state gives a zero pole and the arm
        may ring undamped on the sensor spring, which is the physics of an ideal limit.
        """
        n = len(self.states)
        found = {}
        for k, mode in enumerate(self.modes):
            if mode.pressure or mode.current or mode.contact == BROKEN:
                continue
            poles = np.linalg.eigvals(self.M[k][:n, :n])
            tol = 1e-7 * max(1.0, float(np.max(np.abs(poles))))
            bad = poles[poles.real > tol]
            if bad.size:
                found[mode] = bad
        return found

    def check_stable(self) -> None:
        """Raise :class:`UnstableDesignError` if a linear mode of the loop is unstable."""
        if self.allow_unstable or self._tables.get("stable"):
            return
        bad = self.unstable_poles()
        if bad:
            words = "; ".join(
                f"{'in contact' if m.contact == CONTACT else 'in free space'}: "
                + ", ".join(f"{p.real:.3g}{p.imag:+.3g}j" for p in poles)
                for m, poles in bad.items())
            name = self.params.name if self.params is not None else "these parameters"
            raise UnstableDesignError(
                f"the closed loop with {name} is unstable ({words} rad/s): its simulation "
                "would only show a growing oscillation. Change the gains or the parameter "
                "set (for the worn seal, 'worn' is the set made consistent by the stated "
                "rule). In the Python API, build_model(..., allow_unstable=True) simulates it "
                "anyway")
        self._tables["stable"] = True

    def initial_z(self, states: dict[str, float] | None = None,
                  inputs: dict[str, float] | None = None) -> np.ndarray:
        z = np.zeros(self.nz)
        z[-1] = 1.0
        for name, value in {**(states or {}), **(inputs or {})}.items():
            z[self.index(name)] = value
        return z

    def output_rows(self, name: str) -> np.ndarray:
        """The rows (one per mode) that give output ``name`` from ``z``."""
        return self.C[:, self.outputs.index(name), :]


def build_model(p: ParameterSet, loop: str = "servo", breakaway_lb: float | None = None,
                force_law: ForceLaw | None = None, allow_unstable: bool = False
                ) -> HybridModel:
    """The hybrid servo model for the engine.

    Parameters
    ----------
    p : ParameterSet
        ``pressure_limit_psi`` and ``current_limit_mA`` (None: no limit) enable those modes.
    loop : {"servo", "fine"}
        ``"servo"``: the analog servo with input ``thc`` (the digital rig: the computer
        sets ``thc`` through the D/A). ``"fine"``: the servo plus the continuous model of
        the computer (inputs ``thc_rate, thB, F_load, F_set``).
    breakaway_lb : float, optional
        The barrier falls away when the contact force exceeds it.
    force_law : ForceLaw, optional
        Non-linear force law of the continuous computer model (``loop="fine"`` only).
    allow_unstable : bool
        Simulate even when a linear mode is unstable (default: refuse, with the poles).

    Returns
    -------
    HybridModel
    """
    build = {"servo": servo_loop, "fine": fine_loop}[loop]
    systems = {c: build(p, contact=bool(c == CONTACT)) for c in (FREE, CONTACT)}
    base = systems[FREE]
    states = tuple(base.state_labels)
    inputs = tuple(base.input_labels)
    outputs = tuple(base.output_labels) + ("i_cmd",)
    n, m = len(states), len(inputs)
    nz = n + m + 1
    one = nz - 1
    idx = {name: k for k, name in enumerate(states + inputs)}

    def augmented(sys):
        M = np.zeros((nz, nz))
        M[:n, :n] = sys.A
        M[:n, n:n + m] = sys.B
        C = np.zeros((len(outputs), nz))
        C[:-1, :n] = sys.C
        C[:-1, n:n + m] = sys.D
        C[-1] = C[outputs.index("i")]
        return M, C

    pressure_levels = (0, 1, -1) if p.pressure_limit_psi is not None else (0,)
    current_levels = (0, 1, -1) if p.current_limit_mA is not None else (0,)
    contact_levels = (FREE, CONTACT, BROKEN) if breakaway_lb is not None else (FREE, CONTACT)
    modes = tuple(Mode(c, pr, cu) for c in contact_levels for pr in pressure_levels
                  for cu in current_levels)
    i_out = outputs.index("i")
    F_out = outputs.index("F")
    v_row, dP = idx["xs_dot"], idx["dP"]
    wV2 = p.wV**2

    Ms, Cs = [], []
    for mode in modes:
        M, C = augmented(systems[CONTACT if mode.contact == CONTACT else FREE])
        if mode.current:
            # Saturated valve current: the valve sees +-limit instead of the loops' command.
            c_i = C[i_out].copy()
            M[v_row] -= wV2 * c_i
            M[v_row, one] += wV2 * mode.current * p.current_limit_mA
            C[i_out] = 0.0
            C[i_out, one] = mode.current * p.current_limit_mA
        if mode.pressure:
            # Pressure at the hardware maximum: the excess flow goes over relief, dP' = 0.
            M[dP] = 0.0
        Ms.append(M)
        Cs.append(C)

    raw_dP = augmented(systems[FREE])[0][dP]  # flow balance, the same in every mode
    guard_lists = []
    for mode in modes:
        C = Cs[modes.index(mode)]
        g = []  # (row, target mode, clamp index, clamp value)
        gap = np.zeros(nz)
        gap[idx["th"]], gap[idx["thB"]] = 1.0, -1.0
        if mode.contact == FREE:
            g.append((gap, Mode(CONTACT, mode.pressure, mode.current), -1, 0.0))
        elif mode.contact == CONTACT:
            g.append((-gap, Mode(FREE, mode.pressure, mode.current), -1, 0.0))
            if breakaway_lb is not None:
                row = C[F_out].copy()
                row[one] -= breakaway_lb
                g.append((row, Mode(BROKEN, mode.pressure, mode.current), -1, 0.0))
        if p.pressure_limit_psi is not None:
            P = p.pressure_limit_psi
            if mode.pressure == 0:
                for sign in (1, -1):
                    row = np.zeros(nz)
                    row[dP], row[one] = sign, -P
                    g.append((row, Mode(mode.contact, sign, mode.current), dP, sign * P))
            else:
                g.append((-mode.pressure * raw_dP, Mode(mode.contact, 0, mode.current), -1, 0.0))
        if p.current_limit_mA is not None:
            lim = p.current_limit_mA
            c_i = Cs[modes.index(Mode(mode.contact, mode.pressure, 0))][i_out]
            if mode.current == 0:
                for sign in (1, -1):
                    row = sign * c_i
                    row = row.copy()
                    row[one] -= lim
                    g.append((row, Mode(mode.contact, mode.pressure, sign), -1, 0.0))
            else:
                row = -mode.current * c_i
                row = row.copy()
                row[one] += lim
                g.append((row, Mode(mode.contact, mode.pressure, 0), -1, 0.0))
        guard_lists.append(g)

    max_g = max(len(g) for g in guard_lists)
    guards = np.zeros((len(modes), max_g, nz))
    n_guards = np.zeros(len(modes), dtype=np.int64)
    target = np.zeros((len(modes), max_g), dtype=np.int64)
    clamp = -np.ones((len(modes), max_g), dtype=np.int64)
    value = np.zeros((len(modes), max_g))
    for k, g in enumerate(guard_lists):
        n_guards[k] = len(g)
        for j, (row, tgt, ci, cv) in enumerate(g):
            guards[k, j], target[k, j], clamp[k, j], value[k, j] = row, modes.index(tgt), ci, cv

    nl_b, nl_c = np.zeros(nz), np.zeros(nz)
    law = (0, 1.0, 0.0, math.inf, 0.0)
    if force_law is not None and not force_law.is_linear:
        if loop != "fine":
            raise ValueError("a non-linear force law in the analog loop needs loop='fine'; "
                             "the digital computer applies its own law")
        nl_b[idx["thc"]] = 1.0
        nl_c[idx["iF"]], nl_c[idx["F_set"]] = 1.0, -1.0
        law = (force_law.code, force_law.ref_lb, force_law.deadband_lb,
               math.inf if force_law.limit_lb is None else force_law.limit_lb, p.FG)

    M = np.stack(Ms)
    scale = np.ones((len(modes), nz))
    Mb = np.empty_like(M)
    for k in range(len(modes)):
        _, (s, _perm) = scipy.linalg.matrix_balance(M[k], permute=False, separate=True)
        scale[k] = s
        Mb[k] = M[k] * s[None, :] / s[:, None]
    norm = float(max(np.abs(mb).sum(axis=0).max() for mb in Mb))
    return HybridModel(states, inputs, outputs, modes, M, np.stack(Cs), guards, n_guards,
                       target, clamp, value, nl_b, nl_c, law, scale, Mb, norm, params=p,
                       allow_unstable=allow_unstable)


# ----------------------------------------------------------------------------- compiled core

@numba.njit(cache=True)
def _matvec(E, z, out):
    nz = z.shape[0]
    for r in range(nz):
        acc = 0.0
        for c in range(nz):
            acc += E[r, c] * z[c]
        out[r] = acc


@numba.njit(cache=True)
def _dot(a, b):
    acc = 0.0
    for k in range(a.shape[0]):
        acc += a[k] * b[k]
    return acc


@numba.njit(cache=True)
def _rhs(M, z, nl_b, nl_c, law, out):
    """z' = M z (+ the non-linear force-law correction FG (e - phi(e)))."""
    _matvec(M, z, out)
    if law[4] != 0.0:
        e = _dot(nl_c, z)
        corr = law[4] * (e - force_law_scalar(e, int(law[0]), law[1], law[2], law[3]))
        for r in range(z.shape[0]):
            out[r] += nl_b[r] * corr


@numba.njit(cache=True)
def _taylor_terms(Mb, s, z, W):
    """W[k] = Mb^k (z / s) / k!  (balanced coordinates)."""
    nz = z.shape[0]
    for c in range(nz):
        W[0, c] = z[c] / s[c]
    for k in range(1, W.shape[0]):
        for r in range(nz):
            acc = 0.0
            for c in range(nz):
                acc += Mb[r, c] * W[k - 1, c]
            W[k, r] = acc / k


@numba.njit(cache=True)
def _taylor_eval(W, s, tau, out):
    nz = out.shape[0]
    for c in range(nz):
        acc = 0.0
        for k in range(W.shape[0] - 1, -1, -1):
            acc = acc * tau + W[k, c]
        out[c] = acc * s[c]


@numba.njit(cache=True)
def _poly_eval(coef, tau):
    acc = 0.0
    for k in range(coef.shape[0] - 1, -1, -1):
        acc = acc * tau + coef[k]
    return acc


@numba.njit(cache=True)
def _armed(g0, dg0, scale):
    """A guard can fire only from below; at zero, only if it is moving down (just entered)."""
    tol = 1e-12 * scale
    return g0 < -tol or (g0 <= tol and dg0 < 0.0)


@numba.njit(cache=True)
def _hermite_peak(g0, dg0, g1, dg1, h):
    """Largest value of the cubic through (0, g0, dg0) and (h, g1, dg1), sampled."""
    best = max(g0, g1)
    for k in range(1, 16):
        t = k / 16.0
        h00 = 2 * t**3 - 3 * t**2 + 1
        h10 = t**3 - 2 * t**2 + t
        h01 = -2 * t**3 + 3 * t**2
        h11 = t**3 - t**2
        v = h00 * g0 + h10 * h * dg0 + h01 * g1 + h11 * h * dg1
        best = max(best, v)
    return best


@numba.njit(cache=True)
def _crossing(g0, g1, dg0, dg1, scale, h):
    """Whether a guard with values g0, g1 and slopes dg0, dg1 at a step's ends may cross
    upward inside it (at the end, or in a graze that rises and falls back)."""
    if g1 < 0.0 and (dg0 <= 0.0 or dg1 >= 0.0):
        return False
    if not _armed(g0, dg0, max(scale, 1e-300)):
        return False
    if g1 >= 0.0:
        return True
    return _hermite_peak(g0, dg0, g1, dg1, h) >= 0.0


@numba.njit(cache=True)
def _guard_fires(G, S, m, k, z0, z1, s0, s1, h):
    """:func:`_crossing` for guard k of mode m between states z0 and z1.

    The guard's slopes are ``S[m, k] . s0`` and ``S[m, k] . s1``: the exact path passes the
    rows ``GM = G M`` and the states themselves; RK4 passes ``G`` and the right-hand side
    values (which include the non-linear force law). Indexes the tables directly: array
    views in the hot loop cost reference counting.
    """
    g0 = g1 = dg0 = dg1 = scale = 0.0
    for c in range(z0.shape[0]):
        a, b = G[m, k, c], S[m, k, c]
        g0 += a * z0[c]
        g1 += a * z1[c]
        dg0 += b * s0[c]
        dg1 += b * s1[c]
        scale += abs(a * z0[c])
    return _crossing(g0, g1, dg0, dg1, scale, h)


@numba.njit(cache=True)
def _matvec_mode(E, m, z, out):
    """out = E[m] z, indexing E directly (no view)."""
    nz = z.shape[0]
    for r in range(nz):
        acc = 0.0
        for c in range(nz):
            acc += E[m, r, c] * z[c]
        out[r] = acc


@numba.njit(cache=True)
def _first_root(coef, length, scale):
    """First tau in (0, length] where the polynomial turns >= 0 after being < 0; -1 if none."""
    n = 64
    t_prev = 0.0
    v_prev = _poly_eval(coef, 0.0)
    seen_negative = v_prev < 0.0 or (v_prev <= 1e-12 * scale)
    for k in range(1, n + 1):
        t = length * k / n
        v = _poly_eval(coef, t)
        if v < 0.0:
            seen_negative = True
        elif seen_negative:
            lo, hi = t_prev, t
            for _ in range(80):  # bisection to round-off: robust, and the interval is tiny
                mid = 0.5 * (lo + hi)
                if _poly_eval(coef, mid) >= 0.0:
                    hi = mid
                else:
                    lo = mid
                if hi - lo <= 1e-16 * max(length, 1e-300):
                    break
            return hi
        t_prev, v_prev = t, v
    return -1.0


@numba.njit(cache=True)
def _rk4(M, z, h, nl_b, nl_c, law, out, k1, k2, k3, k4, tmp):
    nz = z.shape[0]
    _rhs(M, z, nl_b, nl_c, law, k1)
    for c in range(nz):
        tmp[c] = z[c] + 0.5 * h * k1[c]
    _rhs(M, tmp, nl_b, nl_c, law, k2)
    for c in range(nz):
        tmp[c] = z[c] + 0.5 * h * k2[c]
    _rhs(M, tmp, nl_b, nl_c, law, k3)
    for c in range(nz):
        tmp[c] = z[c] + h * k3[c]
    _rhs(M, tmp, nl_b, nl_c, law, k4)
    for c in range(nz):
        out[c] = z[c] + h / 6.0 * (k1[c] + 2 * k2[c] + 2 * k3[c] + k4[c])


@numba.njit(cache=True)
def _switch(z, mode, j, g_target, g_clamp, g_value):
    ci = g_clamp[mode, j]
    if ci >= 0:
        z[ci] = g_value[mode, j]
    return g_target[mode, j]


@numba.njit(cache=True)
def _advance_linear(z, mode, Estep, Esub, n_sub, hsub, M, Mb, S, G, GM, n_g, g_target,
                    g_clamp, g_value, work):
    """One held-input step of the exact transition, with guard crossings located.

    The guards' slopes come from the rows ``GM = G M`` (one dot product each), so the
    common step, with no crossing near, costs one transition matvec and a few dots.
    """
    nz = z.shape[0]
    z1 = work[0]
    _matvec_mode(Estep, mode, z, z1)
    fired = False
    for k in range(n_g[mode]):
        if _guard_fires(G, GM, mode, k, z, z1, z, z1, hsub * n_sub):
            fired = True
            break
    if not fired:
        for c in range(nz):
            z[c] = z1[c]
        return mode
    zt, W = work[3], work[8:]
    coef = np.empty(W.shape[0])
    for _ in range(n_sub):
        remaining = hsub
        full = True
        while remaining > 0.0:
            if full:
                _matvec(Esub[mode], z, z1)
            else:
                _taylor_terms(Mb[mode], S[mode], z, W)
                _taylor_eval(W, S[mode], remaining, z1)
            best_t, best_j = 2.0 * remaining, -1
            first = True
            for k in range(n_g[mode]):
                if not _guard_fires(G, GM, mode, k, z, z1, z, z1, remaining):
                    continue
                if first:
                    _taylor_terms(Mb[mode], S[mode], z, W)
                    first = False
                scale = 0.0
                for c in range(nz):
                    scale += abs(G[mode, k, c] * z[c])
                for q in range(W.shape[0]):
                    coef[q] = _dot(G[mode, k] * S[mode], W[q])
                t = _first_root(coef, remaining, max(scale, 1e-300))
                if t >= 0.0 and t < best_t:
                    best_t, best_j = t, k
            if best_j < 0:
                for c in range(nz):
                    z[c] = z1[c]
                break
            _taylor_eval(W, S[mode], best_t, zt)
            for c in range(nz):
                z[c] = zt[c]
            mode = _switch(z, mode, best_j, g_target, g_clamp, g_value)
            remaining -= best_t
            full = False
            if remaining <= 1e-14 * hsub:
                break
    return mode


@numba.njit(cache=True)
def _advance_rk4(z, mode, h, n_rk, M, G, n_g, g_target, g_clamp, g_value, nl_b, nl_c, law,
                 work):
    """One held-input step of fixed-step RK4 (non-linear force law), guards by Hermite."""
    nz = z.shape[0]
    z1, dz0, dz1, k1, k2, k3, k4, tmp = (work[0], work[1], work[2], work[4], work[5],
                                         work[6], work[7], work[8])
    hs = h / n_rk
    for _ in range(n_rk):
        remaining = hs
        while remaining > 0.0:
            _rk4(M[mode], z, remaining, nl_b, nl_c, law, z1, k1, k2, k3, k4, tmp)
            _rhs(M[mode], z, nl_b, nl_c, law, dz0)
            _rhs(M[mode], z1, nl_b, nl_c, law, dz1)
            best_t, best_j = 2.0 * remaining, -1
            for k in range(n_g[mode]):
                if not _guard_fires(G, G, mode, k, z, z1, dz0, dz1, remaining):
                    continue
                g0, g1 = _dot(G[mode, k], z), _dot(G[mode, k], z1)
                d0, d1 = _dot(G[mode, k], dz0) * remaining, _dot(G[mode, k], dz1) * remaining
                coef = np.array([g0, d0, -3 * g0 - 2 * d0 + 3 * g1 - d1,
                                 2 * g0 + d0 - 2 * g1 + d1])
                t = _first_root(coef, 1.0, abs(g0) + abs(g1) + 1e-300)
                if t >= 0.0 and t * remaining < best_t:
                    best_t, best_j = t * remaining, k
            if best_j < 0:
                for c in range(nz):
                    z[c] = z1[c]
                break
            _rk4(M[mode], z, best_t, nl_b, nl_c, law, tmp, k1, k2, k3, k4, work[3])
            for c in range(nz):
                z[c] = tmp[c]
            mode = _switch(z, mode, best_j, g_target, g_clamp, g_value)
            remaining -= best_t
            if remaining <= 1e-14 * hs:
                break
    return mode


@numba.njit(cache=True)
def _settle_mode(z, mode, G, n_g, g_target, g_clamp, g_value):
    """The mode a held-input jump puts the state in.

    A mode's domain is where all its guards are negative. Guards fire on crossings while
    the state moves; a jump of an input (a schedule, the D/A) can move a guard past zero
    at once, so after a jump every guard already positive takes its transition.
    """
    for _ in range(8):  # a jump crosses at most one guard per limit (contact, pressure, current)
        moved = False
        for k in range(n_g[mode]):
            g = scale = 0.0
            for c in range(z.shape[0]):
                g += G[mode, k, c] * z[c]
                scale += abs(G[mode, k, c] * z[c])
            if g > 1e-12 * scale:
                mode = _switch(z, mode, k, g_target, g_clamp, g_value)
                moved = True
                break
        if not moved:
            break
    return mode


CONTROLLER_NONE = 0
CONTROLLER_FEEL = 1


@numba.njit(cache=True)
def _run(z, mode, n_steps, h, Estep, Esub, n_sub, n_rk, M, Mb, S, G, GM, n_g, g_target,
         g_clamp, g_value, nl_b, nl_c, law, sched_step, sched_index, sched_value,
         controller, ctrl_int, ctrl_real, mem, io, noise, F_row,
         rec_every, rec_z, rec_mode, use_rk4):
    """The stepping loop. Returns the number of steps done (< n_steps: diverged)."""
    nz = z.shape[0]
    work = np.zeros((8 + _TAYLOR_TERMS, nz))
    linear = law[4] == 0.0 and not use_rk4
    q = 0
    n_rec = 0
    pending = 0.0  # D/A value computed, applied one update later (computation delay)
    for k in range(n_steps + 1):
        jumped = False
        while q < sched_step.shape[0] and sched_step[q] == k:
            z[sched_index[q]] = sched_value[q]
            q += 1
            jumped = True
        if jumped:
            mode = _settle_mode(z, mode, G, n_g, g_target, g_clamp, g_value)
        if controller == CONTROLLER_FEEL:
            # ctrl_int: thc index, force_shift, read_shift, shftp, switches, adc_bits, delay
            # ctrl_real: lb per count, rad per D/A count, hum lb, hum Hz, adc offset counts
            force = 0.0
            for c in range(nz):
                force += F_row[mode, c] * z[c]
            t = k * h
            force += ctrl_real[2] * math.sin(2.0 * math.pi * ctrl_real[3] * t) + noise[k]
            count = adc_count(force, ctrl_real[0], ctrl_real[4], ctrl_int[5])
            adrb = adrb_word(count, ctrl_int[2])
            feel_program.feel_cycle(mem, io, adrb, ctrl_int[4], ctrl_int[1], ctrl_int[2],
                                    ctrl_int[3])
            value = feel_program.position_command_count(io) * ctrl_real[1]
            if ctrl_int[6] > 0:
                z[ctrl_int[0]] = pending
                pending = value
            else:
                z[ctrl_int[0]] = value
            mode = _settle_mode(z, mode, G, n_g, g_target, g_clamp, g_value)
        if rec_every > 0 and k % rec_every == 0 and n_rec < rec_z.shape[0]:
            for c in range(nz):
                rec_z[n_rec, c] = z[c]
            rec_mode[n_rec] = mode
            n_rec += 1
        if k == n_steps:
            break
        if linear:
            mode = _advance_linear(z, mode, Estep, Esub, n_sub, h / n_sub, M, Mb, S, G, GM,
                                   n_g, g_target, g_clamp, g_value, work)
        else:
            mode = _advance_rk4(z, mode, h, n_rk, M, G, n_g, g_target, g_clamp, g_value,
                                nl_b, nl_c, law, work)
        for c in range(nz):
            if not abs(z[c]) < _DIVERGED:
                return k + 1, mode, n_rec
    return n_steps, mode, n_rec


# ----------------------------------------------------------------------------- Python API

@dataclass
class Controller:
    """The digital computer in the loop: FEEL with its A/D and D/A.

    Attributes
    ----------
    memory : np.ndarray
        FEEL's initial memory (:func:`hydroservo.feel.initial_memory`).
    force_shift, read_shift, shftp : int
        FEEL's shifts (FG is set by ``force_shift`` and ``shftp``).
    switches : int
        Console switch register (bit 0 resets the integrator).
    adc_bits : int
        A/D converter resolution.
    lb_per_count : float
        Force per A/D count, lbf.
    rad_per_count : float
        Position command per D/A count (four units of FEEL's UPCOM word), rad.
    adc_offset_counts : float
        A/D offset, counts.
    hum_lb, hum_hz : float
        Mains hum on the force signal (amplitude lbf, frequency Hz).
    noise_lb : float
        Standard deviation of white noise on the force signal, lbf.
    delay : bool
        One-update computation delay (the D/A takes the previous cycle's value).
    seed : int
        Noise seed (the runs are reproducible).
    """

    memory: np.ndarray
    # The converters' scales and the shifts used on the rig are not in the thesis: the
    # defaults are the ones inferred, with their reasoning, in hydroservo.interfaces.
    force_shift: int = DEFAULT_INTERFACE.force_shift
    read_shift: int = DEFAULT_INTERFACE.read_shift
    shftp: int = DEFAULT_INTERFACE.shftp
    switches: int = 0
    adc_bits: int = DEFAULT_INTERFACE.adc_bits
    lb_per_count: float = DEFAULT_INTERFACE.lb_per_count
    rad_per_count: float = DEFAULT_INTERFACE.rad_per_count
    adc_offset_counts: float = DEFAULT_INTERFACE.adc_offset_counts
    hum_lb: float = DEFAULT_INTERFACE.hum_lb
    hum_hz: float = DEFAULT_INTERFACE.hum_hz
    noise_lb: float = DEFAULT_INTERFACE.noise_lb
    delay: bool = DEFAULT_INTERFACE.delay
    seed: int = 0

    def __post_init__(self):
        mem = np.asarray(self.memory)
        if mem.ndim != 1 or mem.shape[0] < feel_program.N_VARIABLES \
                or not np.issubdtype(mem.dtype, np.integer):
            raise ValueError(f"Controller.memory must be FEEL's memory, {feel_program.N_VARIABLES}"
                             " integer words (feel.initial_memory())")
        if np.any((mem < 0) | (mem > 0o777777)):
            raise ValueError("Controller.memory holds 18-bit words, 0 .. 0o777777")
        for name in ("force_shift", "read_shift", "shftp"):
            value = getattr(self, name)
            if not isinstance(value, int | np.integer) or not 0 <= value <= 17:
                raise ValueError(f"Controller.{name} = {value!r}: a whole shift count 0 .. 17")
        if not isinstance(self.adc_bits, int | np.integer) \
                or not 1 <= self.adc_bits <= 18 - self.read_shift:
            raise ValueError(f"Controller.adc_bits = {self.adc_bits!r}: 1 .. "
                             f"{18 - self.read_shift} (the count, shifted by read_shift, must "
                             "fit the 18-bit A/D buffer)")
        if not (self.lb_per_count > 0 and self.rad_per_count > 0):
            raise ValueError("Controller.lb_per_count and rad_per_count must be > 0")
        if not (self.noise_lb >= 0 and self.hum_lb >= 0 and np.isfinite(self.adc_offset_counts)):
            raise ValueError("Controller: noise_lb and hum_lb must be >= 0, the A/D offset "
                             "finite")


@dataclass
class Simulation:
    """What :func:`simulate` returns: time, the recorded ``z``, modes and outputs."""

    model: HybridModel
    t: np.ndarray
    z: np.ndarray
    mode: np.ndarray
    memory: np.ndarray | None = None
    io: np.ndarray | None = None

    def state(self, name: str) -> np.ndarray:
        return self.z[:, self.model.index(name)]

    def output(self, name: str) -> np.ndarray:
        rows = self.model.output_rows(name)[self.mode]
        return np.einsum("ij,ij->i", rows, self.z)

    def signal(self, name: str) -> np.ndarray:
        """A state, an input or an output by name."""
        if name in self.model.outputs:
            return self.output(name)
        return self.z[:, self.model.index(name)]

    def in_contact(self) -> np.ndarray:
        return np.array([self.model.modes[m].contact == CONTACT for m in self.mode])


def simulate(model: HybridModel, t_end: float, dt: float, z0: np.ndarray | None = None,
             mode: Mode | None = None, schedule: list[tuple[float, str, float]] | None = None,
             controller: Controller | None = None, record_every: int = 1,
             method: str = "exact", rk4_step_s: float | None = None) -> Simulation:
    """Simulate one case.

    Parameters
    ----------
    model : HybridModel
        From :func:`build_model`.
    t_end : float
        Duration, s.
    dt : float
        Step, s: the computer's update period with a controller, else the output interval
        (the engine is exact between steps, so ``dt`` sets only where results are seen).
    z0 : np.ndarray, optional
        Initial augmented state (:meth:`HybridModel.initial_z`); default all zero.
    mode : Mode, optional
        Initial mode; default: from the sign of the contact gap at ``z0``.
    schedule : list of (time_s, input_name, value)
        Held inputs changed at given times (rounded to the step grid).
    controller : Controller, optional
        The digital computer; it sets ``thc`` at every step.
    record_every : int
        Keep every n-th step (0: keep nothing but the end).
    method : {"exact", "rk4"}
        ``"exact"``: matrix-exponential transitions (the default; a non-linear force law
        forces RK4). ``"rk4"``: fixed-step 4th-order Runge-Kutta inside each step, as the
        thesis integrated (sub-steps keep ``||M|| h`` below 0.05).
    rk4_step_s : float, optional
        The RK4 step instead of that automatic one (rounded to divide ``dt``): to see what
        a coarser fixed step, such as the thesis's, does to the answer.

    Returns
    -------
    Simulation

    Raises
    ------
    SimulationDivergedError
        When the state leaves the physical range (an unstable loop).
    """
    if not (dt > 0 and t_end > 0):
        raise ValueError("t_end and dt must be positive")
    if method not in ("exact", "rk4"):
        raise ValueError(f"method must be 'exact' or 'rk4', not {method!r}")
    if record_every < 0:
        raise ValueError(f"record_every = {record_every}: 0 (the end only) or more")
    if controller is not None and "thc" not in model.inputs:
        raise ValueError("the digital controller sets the position command thc: it needs the "
                         "analog servo model, build_model(p, 'servo')")
    n_steps = int(round(t_end / dt))
    z = model.initial_z() if z0 is None else np.array(z0, dtype=float)
    m0 = _initial_mode(model, z, mode)
    if rk4_step_s is not None and not 0 < rk4_step_s <= dt:
        raise ValueError(f"rk4_step_s = {rk4_step_s}: must lie in (0, dt = {dt}]")
    plant, sched, F_row = _run_arrays(model, dt, schedule, rk4_step_s)
    rec_every = max(record_every, 0)
    n_rec = n_steps // rec_every + 1 if rec_every else 1
    rec_z = np.zeros((n_rec, model.nz))
    rec_mode = np.zeros(n_rec, dtype=np.int64)
    ctrl_int, ctrl_real, mem, io, noise = _controller_arrays(model, controller, n_steps)
    done, mode_end, n_got = _run(
        z, m0, n_steps, dt, *plant, *sched,
        CONTROLLER_FEEL if controller else CONTROLLER_NONE, ctrl_int, ctrl_real, mem, io,
        noise, F_row, rec_every, rec_z, rec_mode, method == "rk4")
    if done < n_steps:
        raise SimulationDivergedError(
            f"the simulation diverged at t = {done * dt:.4g} s (a state passed "
            f"{_DIVERGED:.0e}): the loop is unstable with these parameters")
    if not rec_every:
        rec_z[0], rec_mode[0] = z, mode_end
    t = np.arange(n_got) * dt * rec_every if rec_every else np.array([n_steps * dt])
    return Simulation(model, t, rec_z[:n_got] if rec_every else rec_z, rec_mode[:len(t)],
                      memory=mem if controller else None, io=io if controller else None)


def _initial_mode(model, z, mode=None):
    """Index of the initial mode: ``mode``, or the one the state ``z`` is in.

    Contact from the sign of the gap; the pressure and current limits from the initial
    pressure and the loops' initial current command (a step command saturates at once).
    A pressure beyond its limit is clamped to it in ``z``.
    """
    if mode is None:
        gap = z[model.index("th")] - z[model.index("thB")]
        contact = CONTACT if gap > 0 else FREE
        pressure = current = 0
        p = model.params
        if p is not None and p.pressure_limit_psi is not None:
            dP = model.index("dP")
            if abs(z[dP]) >= p.pressure_limit_psi:
                pressure = 1 if z[dP] > 0 else -1
                z[dP] = pressure * p.pressure_limit_psi
        if p is not None and p.current_limit_mA is not None:
            row = model.output_rows("i_cmd")[model.mode_index(Mode(contact))]
            i_cmd = float(row @ z)
            if abs(i_cmd) > p.current_limit_mA:
                current = 1 if i_cmd > 0 else -1
        mode = Mode(contact, pressure, current)
    return model.mode_index(mode)


def _run_arrays(model, dt, schedule=None, rk4_step_s=None):
    """The arguments of :func:`_run` that depend on the model, the step and the schedule.

    Shared by :func:`simulate` and :func:`hydroservo.batch.simulate_batch`, so that both
    hand the one stepping loop the same arrays.

    Returns
    -------
    plant : tuple
        ``Estep, Esub, n_sub, n_rk, M, Mb, S, G, GM, n_g, g_target, g_clamp, g_value,
        nl_b, nl_c, law`` in the order of :func:`_run` (``GM``: the guards' slope rows).
    sched : tuple
        ``sched_step, sched_index, sched_value``.
    F_row : np.ndarray
        The force output row of every mode (what the controller's A/D converts).
    """
    model.check_stable()
    Estep, Esub, n_sub = model.tables(dt)
    n_rk = (max(1, math.ceil(dt * model.norm / _RK4_NORM)) if rk4_step_s is None
            else max(1, round(dt / rk4_step_s)))
    plant = (Estep, Esub, n_sub, n_rk, model.M, model.M_balanced, model.scale, model.guards,
             model.guard_slopes, model.n_guards, model.guard_target, model.guard_clamp,
             model.guard_value, model.nl_b, model.nl_c, np.array(model.nl_law, dtype=float))
    events = sorted(schedule or [], key=lambda e: e[0])
    sched = (np.array([int(round(t / dt)) for t, _, _ in events], dtype=np.int64),
             np.array([model.index(name) for _, name, _ in events], dtype=np.int64),
             np.array([v for _, _, v in events], dtype=float))
    return plant, sched, model.output_rows("F").copy()


def _controller_arrays(model, controller, n_steps):
    if controller is None:
        return (np.zeros(7, dtype=np.int64), np.zeros(5), np.zeros(1, dtype=np.int64),
                np.zeros(feel_program.IO_SIZE, dtype=np.int64), np.zeros(n_steps + 1))
    c = controller
    ctrl_int = np.array([model.index("thc"), c.force_shift, c.read_shift, c.shftp, c.switches,
                         c.adc_bits, int(c.delay)], dtype=np.int64)
    ctrl_real = np.array([c.lb_per_count, c.rad_per_count, c.hum_lb, c.hum_hz,
                          c.adc_offset_counts])
    noise = (np.random.default_rng(c.seed).normal(0.0, c.noise_lb, n_steps + 1)
             if c.noise_lb > 0 else np.zeros(n_steps + 1))
    mem = np.array(c.memory, dtype=np.int64)
    io = feel_program.initial_io()
    feel_program.feel_start(mem, io)
    return ctrl_int, ctrl_real, mem, io, noise
