"""The compiled stepping loop: exact transitions, located guard crossings, FEEL in the loop.

The only stepping loop there is (:func:`run_steps`); ``docs/engine.md`` explains it.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numba
import numpy as np
from numba.core import cgutils, types
from numba.extending import intrinsic

from ..computer.interface import feel_update
from ..model.control_laws import force_law_scalar
from .blocks import (
    CONTROLLER_FEEL,
    CONTROLLER_FEEL2,
    CONTROLLER_NONE,
    PLANT_LINEAR,
    WROTE_STATES,
    WROTE_UNCHECKED,
    Plant,
    add_plant_rhs,
    controller_update,
    plant_advance,
    plant_shown,
    plant_steps_itself,
    plant_substeps,
    plant_violation,
    row_dot,
)

__all__ = ["CONTROLLER_FEEL", "CONTROLLER_FEEL2", "CONTROLLER_NONE", "DIVERGED", "RK4_NORM",
           "TAYLOR_TERMS", "is_compiled", "plant_rhs", "plant_tables", "row_terms",
           "run_steps", "settle_mode"]

TAYLOR_TERMS = 24


RK4_NORM = 0.05  # ||M_balanced|| * RK4 step for the non-linear fallback


DIVERGED = 1e12  # |state| beyond this is not physics any more


@intrinsic
def _borrowed(typingctx, array):
    """A view of ``array`` that holds no reference to its memory (a null meminfo).

    numba counts a reference each time an array is handed on: to a call, to an inlined
    helper's argument, to a field of a named tuple, to a row view. The count is an atomic
    operation on the array's meminfo, and the loop's RK4 path hands a dozen arrays through
    four layers of helpers four times an update: measured with perf, those counts were
    half of a nonlinear update's time. A view with a null meminfo makes each count a test
    of a null pointer. numba has no such view of its own (``numba.carray`` wants a
    pointer type the loop cannot make from an array), hence this intrinsic.

    Only for arrays whose owner outlives every use of the view: :func:`run_steps`'s
    arguments (the caller holds them for the call) and the scratch it allocates and holds
    to its end (:func:`_held`). The data, shape and strides are the array's, so every
    value read or written is the same: results are bitwise those of the array itself.
    """
    if not isinstance(array, types.Array):
        return None

    def codegen(context, builder, signature, args):
        src = context.make_array(array)(context, builder, value=args[0])
        view = context.make_array(array)(context, builder)
        view.meminfo = cgutils.get_null_value(view.meminfo.type)
        view.parent = cgutils.get_null_value(view.parent.type)
        for name in ("nitems", "itemsize", "data", "shape", "strides"):
            setattr(view, name, getattr(src, name))
        return view._getvalue()

    return array(array), codegen


@numba.njit(cache=True)
def _held(a, b, c):
    """Nothing: a use of the owners of :func:`run_steps`'s borrowed scratch at its end, so
    numba keeps them alive while the views are in use."""
    return None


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
def _rhs(M, z, nl_b, nl_c, law, plant, out):
    """z' = M z (+ the non-linear force-law correction FG (e - phi(e))) (+ the plant
    block's right-hand side, :func:`hydroservo.sim.blocks.add_plant_rhs`)."""
    _matvec(M, z, out)
    if law[4] != 0.0:
        e = _dot(nl_c, z)
        corr = law[4] * (e - force_law_scalar(e, int(law[0]), law[1], law[2], law[3]))
        for r in range(z.shape[0]):
            out[r] += nl_b[r] * corr
    if plant.kind != PLANT_LINEAR:
        add_plant_rhs(plant, z, out)


@numba.njit(cache=True, inline="always")
def _rhs_terms(m_code, m_coef, mode, z, nl_b, nl_c, law, plant, out):
    """:func:`_rhs` with the mode's ``M`` read by its non-zero terms (:func:`row_terms` of
    ``M``): the RK4 path's right-hand side. Bitwise the dense sum for a finite ``z``
    (a zero coefficient's term is a signed zero); ``M`` is mostly zeros (the servo's 12 x 12
    has about a quarter of its terms), and this product was most of an evaluation."""
    p = m_code[mode]
    for r in range(z.shape[0]):
        acc, p = row_dot(m_code, m_coef, p, z)
        out[r] = acc
    if law[4] != 0.0:
        e = _dot(nl_c, z)
        corr = law[4] * (e - force_law_scalar(e, int(law[0]), law[1], law[2], law[3]))
        for r in range(z.shape[0]):
            out[r] += nl_b[r] * corr
    if plant.kind != PLANT_LINEAR:
        add_plant_rhs(plant, z, out)


@numba.njit(cache=True)
def plant_rhs(M, z, nl_b, nl_c, law, plant, out):
    """The right-hand side the RK4 path integrates, for one mode's ``M``, the force law
    ``nl_b, nl_c, law`` (:class:`~hydroservo.sim.blocks.Coupling`) and the plant block
    ``plant`` (:class:`~hydroservo.sim.blocks.Plant`): what
    :func:`hydroservo.sim.reference.simulate_reference` hands ``solve_ivp`` (the same
    equations)."""
    _rhs(M, z, nl_b, nl_c, law, plant, out)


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


@numba.njit(cache=True, inline="always")
def _guard_stage(G, m, k, z0, z1, s0, h):
    """:func:`_guard_fires` for guard k of mode m, RK4's, as far as it goes without the
    slope at the step's end: 0 (does not fire), 1 (fires), or 2 (the slope at the end
    decides: :func:`_guard_end`), with the guard's values and start slope. The decisions
    are :func:`_crossing`'s, reordered: the right-hand side at the end is evaluated only
    when a guard needs it."""
    g0 = g1 = dg0 = scale = 0.0
    for c in range(z0.shape[0]):
        a = G[m, k, c]
        g0 += a * z0[c]
        g1 += a * z1[c]
        dg0 += a * s0[c]
        scale += abs(a * z0[c])
    if g1 < 0.0 and dg0 <= 0.0:
        return 0, g0, g1, dg0
    if not _armed(g0, dg0, max(scale, 1e-300)):
        return 0, g0, g1, dg0
    if g1 >= 0.0:
        return 1, g0, g1, dg0
    return 2, g0, g1, dg0


@numba.njit(cache=True, inline="always")
def _guard_end(G, m, k, g0, g1, dg0, s1, h):
    """The rest of :func:`_guard_stage`'s decision 2 (``g1 < 0``, rising at the start,
    armed), with the slope at the end from the right-hand side ``s1``."""
    dg1 = 0.0
    for c in range(s1.shape[0]):
        dg1 += G[m, k, c] * s1[c]
    if dg1 >= 0.0:
        return False
    return _hermite_peak(g0, dg0, g1, dg1, h) >= 0.0


# Inlined into _advance_linear; run_steps' own matvec is _matvec_blocks (the transposed
# layout, docs/engine.md).
@numba.njit(cache=True, inline="always")
def _matvec_mode(E, m, z, out):
    """out = E[m] z, indexing E directly (no view).

    Four rows at a time: four independent sums keep the floating-point units busy where one
    row's sum waits on each addition. Each row is still summed over ``c`` in order, so the
    result is bitwise the plain loop's.
    """
    nz = z.shape[0]
    r = 0
    while r + 4 <= nz:
        a0 = a1 = a2 = a3 = 0.0
        for c in range(nz):
            zc = z[c]
            a0 += E[m, r, c] * zc
            a1 += E[m, r + 1, c] * zc
            a2 += E[m, r + 2, c] * zc
            a3 += E[m, r + 3, c] * zc
        out[r] = a0
        out[r + 1] = a1
        out[r + 2] = a2
        out[r + 3] = a3
        r += 4
    while r < nz:
        acc = 0.0
        for c in range(nz):
            acc += E[m, r, c] * z[c]
        out[r] = acc
        r += 1


@numba.njit(cache=True)
def transposed_transitions(E):
    """The transitions ``E`` ``(modes, nz, nz)`` laid out for :func:`_matvec_blocks`: one
    flat array, each mode's matrix transposed, its rows padded to ``width`` (a multiple of
    four): ``flat[(m nz + c) width + r] = E[m, r, c]``."""
    n_m, nz, _ = E.shape
    width = (nz + 3) // 4 * 4
    flat = np.zeros(n_m * nz * width)
    for m in range(n_m):
        for c in range(nz):
            for r in range(nz):
                flat[(m * nz + c) * width + r] = E[m, r, c]
    return flat, width


@numba.njit(cache=True, inline="always")
def _matvec_blocks(ET, width, m, z, out):
    """``out[:nz] = E[m] z`` from :func:`transposed_transitions` (``out`` has ``width``).

    Four rows at a time, their coefficients of one column adjacent in memory; each row is
    still summed over ``c`` in order from +0.0, so the result is bitwise the plain loop's
    (:func:`_matvec_mode`). The offsets are unsigned: numba tests every signed index for
    wrap-around, which here cost a third of the matvec (``docs/engine.md``).
    """
    one, two, three = numba.uint64(1), numba.uint64(2), numba.uint64(3)
    nz = numba.uint64(z.shape[0])
    step = numba.uint64(width)
    base = numba.uint64(m) * nz * step
    r = numba.uint64(0)
    while r < step:
        a0 = a1 = a2 = a3 = 0.0
        off = base + r
        for c in range(nz):
            zc = z[c]
            a0 += ET[off] * zc
            a1 += ET[off + one] * zc
            a2 += ET[off + two] * zc
            a3 += ET[off + three] * zc
            off += step
        out[r] = a0
        out[r + one] = a1
        out[r + two] = a2
        out[r + three] = a3
        r += numba.uint64(4)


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


@numba.njit(cache=True, inline="always")
def _rk4(m_code, m_coef, mode, z, h, nl_b, nl_c, law, plant, out, k1, k2, k3, k4, tmp):
    """One RK4 step of ``h`` from ``z`` into ``out``; ``k1`` is left holding the
    right-hand side at ``z`` (the guards' slope there)."""
    nz = z.shape[0]
    _rhs_terms(m_code, m_coef, mode, z, nl_b, nl_c, law, plant, k1)
    for c in range(nz):
        tmp[c] = z[c] + 0.5 * h * k1[c]
    _rhs_terms(m_code, m_coef, mode, tmp, nl_b, nl_c, law, plant, k2)
    for c in range(nz):
        tmp[c] = z[c] + 0.5 * h * k2[c]
    _rhs_terms(m_code, m_coef, mode, tmp, nl_b, nl_c, law, plant, k3)
    for c in range(nz):
        tmp[c] = z[c] + h * k3[c]
    _rhs_terms(m_code, m_coef, mode, tmp, nl_b, nl_c, law, plant, k4)
    for c in range(nz):
        out[c] = z[c] + h / 6.0 * (k1[c] + 2 * k2[c] + 2 * k3[c] + k4[c])


@numba.njit(cache=True)
def _switch(z, mode, j, g_target, g_clamp, g_value):
    ci = g_clamp[mode, j]
    if ci >= 0:
        z[ci] = g_value[mode, j]
    return g_target[mode, j]


@numba.njit(cache=True, error_model="numpy")
def _advance_linear(z, mode, Estep, Esub, n_sub, hsub, M, Mb, S, G, GM, n_g, g_target,
                    g_clamp, g_value, work, fires):
    """One held-input step of the exact transition, with guard crossings located.

    The guards' slopes come from the rows ``GM = G M`` (one dot product each), so the
    common step, with no crossing near, costs one transition matvec and a few dots.
    ``fires``: the caller has found that a guard may fire over the step (from the same
    sums :func:`_guard_fires` makes, on a finite ``z``), so the whole-step check is not
    made again.
    """
    nz = z.shape[0]
    z1 = work[0]
    if not fires:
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


@numba.njit(cache=True, inline="always")
def _advance_rk4(z, mode, h, n_rk, m_code, m_coef, G, n_g, g_target, g_clamp, g_value, nl_b,
                 nl_c, law, plant, z1, dz1, k1, k2, k3, k4, tmp, tmp2):
    """One held-input step of fixed-step RK4 (non-linear force law, nonlinear plant), guards
    by Hermite. ``m_code, m_coef``: the modes' ``M`` by their terms (:func:`row_terms`).
    ``z1`` ... ``tmp2``: the run's scratch vectors.

    Inlined into :func:`run_steps` with the stage and guard helpers it calls, and handed
    whole vectors rather than rows of a work array: a compiled call, and a row view,
    take and release a reference to each array (atomic operations), which were half an
    update's time on this path (``docs/engine.md``)."""
    nz = z.shape[0]
    hs = h / n_rk
    for _ in range(n_rk):
        remaining = hs
        while remaining > 0.0:
            _rk4(m_code, m_coef, mode, z, remaining, nl_b, nl_c, law, plant, z1, k1, k2, k3,
                 k4, tmp)
            best_t, best_j = 2.0 * remaining, -1
            if n_g[mode] == 0:  # no guard to check (the arm): no slopes to compute
                for c in range(nz):
                    z[c] = z1[c]
                break
            # The slope at z is RK4's first stage, k1 (the same sum); the one at z1 is
            # evaluated only when a guard's decision needs it (one approaching from below
            # that ends below): bitwise _guard_fires' decisions, one or two right-hand
            # sides fewer a step
            have_dz1 = False
            for k in range(n_g[mode]):
                stage, g0, g1, dg0 = _guard_stage(G, mode, k, z, z1, k1, remaining)
                if stage == 0:
                    continue
                if not have_dz1:
                    _rhs_terms(m_code, m_coef, mode, z1, nl_b, nl_c, law, plant, dz1)
                    have_dz1 = True
                if stage == 2 and not _guard_end(G, mode, k, g0, g1, dg0, dz1, remaining):
                    continue
                g0, g1 = _dot(G[mode, k], z), _dot(G[mode, k], z1)
                d0, d1 = _dot(G[mode, k], k1) * remaining, _dot(G[mode, k], dz1) * remaining
                coef = np.array([g0, d0, -3 * g0 - 2 * d0 + 3 * g1 - d1,
                                 2 * g0 + d0 - 2 * g1 + d1])
                t = _first_root(coef, 1.0, abs(g0) + abs(g1) + 1e-300)
                if t >= 0.0 and t * remaining < best_t:
                    best_t, best_j = t * remaining, k
            if best_j < 0:
                for c in range(nz):
                    z[c] = z1[c]
                break
            _rk4(m_code, m_coef, mode, z, best_t, nl_b, nl_c, law, plant, tmp, k1, k2, k3, k4,
                 tmp2)
            for c in range(nz):
                z[c] = tmp[c]
            mode = _switch(z, mode, best_j, g_target, g_clamp, g_value)
            remaining -= best_t
            if remaining <= 1e-14 * hs:
                break
    return mode


@numba.njit(cache=True, error_model="numpy", inline="always")
def settle_mode(z, mode, G, n_g, g_target, g_clamp, g_value):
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


@numba.njit(cache=True)
def row_terms(rows):
    """The non-zero coefficients of the rows ``rows`` ``(n_a, n_b, nz)``, as one flat
    program the loop reads front to back: ``code[a]`` is where the rows ``(a, 0)``,
    ``(a, 1)``, ... start, one after another; each is the count of its non-zero terms,
    then their columns (increasing), each term's coefficient in ``coef`` at its column's
    position (0 at the counts and the header). :func:`_row_dot` reads one row.

    The loop reads a mode's rows in this order (its guards' value and slope rows, its
    recorded signals), so one offset walks them: two arrays indexed once a term, where
    per-row counts, columns and values were three arrays of three indices
    (``docs/engine.md``, fifth pass).

    A sum over these terms is bitwise the sum over the whole row, in the same order, for
    a finite ``z``: a zero coefficient's term is a signed zero, and a sum started at +0.0
    that adds a signed zero keeps its bits.
    """
    n_a, n_b, nz = rows.shape
    size = n_a
    for a in range(n_a):
        for b in range(n_b):
            size += 1
            for c in range(nz):
                size += rows[a, b, c] != 0.0
    code = np.zeros(size, dtype=np.uint64)  # unsigned: no wrap-around test
    coef = np.zeros(size)
    p = n_a
    for a in range(n_a):
        code[a] = p
        for b in range(n_b):
            head = p
            p += 1
            for c in range(nz):
                if rows[a, b, c] != 0.0:
                    code[p] = c
                    coef[p] = rows[a, b, c]
                    p += 1
            code[head] = p - head - 1
    return code, coef


def guard_program(G, GM):
    """The guard rows ``G`` and their slope rows ``GM`` ``(modes, k, nz)`` as the
    :func:`row_terms` of mode by mode, guard by guard: ``G[m, 0]``, ``GM[m, 0]``,
    ``G[m, 1]``, ... (the order :func:`_guard_rows` reads them)."""
    n_m, n_k, nz = G.shape
    rows = np.empty((n_m, 2 * n_k, nz))
    rows[:, 0::2] = G
    rows[:, 1::2] = GM
    return row_terms(rows)


def plant_tables(Estep, G, GM, F_row):
    """The tables :func:`run_steps` reads in place of ``Estep``, ``G``, ``GM`` and the
    force row: ``ET, width`` (:func:`transposed_transitions`; the tail of the
    :class:`~hydroservo.sim.blocks.LinearPart`), the guards' program ``code, coef``
    (:func:`guard_program`; the tail of the :class:`~hydroservo.sim.blocks.Guards`), then
    the force rows' (:func:`row_terms`; the A/D's rows of the
    :class:`~hydroservo.sim.blocks.Coupling`).

    Built once per model and step with the model's blocks
    (:func:`hydroservo.sim.simulate.kernel_arguments`), not once per run: a batch's cases
    share them.
    """
    ET, width = transposed_transitions(Estep)
    F_rows = np.ascontiguousarray(F_row).reshape((F_row.shape[0], 1, F_row.shape[1]))
    return (ET, int(width)) + guard_program(G, GM) + row_terms(F_rows)


@numba.njit(cache=True, inline="always")
def _guard_rows(code, coef, m, n, z, g, dg, scale):
    """Value, slope and magnitude (the tolerance's scale) of mode ``m``'s ``n`` guards at
    ``z``: ``g = G z``, ``dg = G M z``, ``scale = sum |G_c z_c|``, from the guards'
    program (:func:`guard_program`), summed in the order :func:`_guard_fires` and
    :func:`settle_mode` sum them: the values are bitwise theirs (``docs/engine.md``)."""
    one = numba.uint64(1)
    p = code[m]
    for k in range(n):
        a = s = 0.0
        end = p + one + code[p]
        p += one
        while p < end:
            t = coef[p] * z[code[p]]
            a += t
            s += abs(t)
            p += one
        d, p = row_dot(code, coef, p, z)
        g[k] = a
        dg[k] = d
        scale[k] = s


@numba.njit(cache=True, error_model="numpy")
def _guard_rows_afresh(code, coef, m, n, z, g, dg, scale):
    """:func:`_guard_rows` as a call, for the loop's rare paths (after a jump, a crossing, a
    write a guard reads): inlined only where every step passes, the loop compiles in less
    time (``docs/engine.md``)."""
    _guard_rows(code, coef, m, n, z, g, dg, scale)


@numba.njit(cache=True, error_model="numpy")
def _settle_known(z, mode, code, coef, n_g, g_target, g_clamp, g_value, g, dg, scale):
    """:func:`settle_mode` with the guards' values at ``z`` already in ``g``, ``scale``
    (kept up to date for the mode returned)."""
    for _ in range(8):  # as settle_mode: at most one guard per limit
        moved = False
        for k in range(n_g[mode]):
            if g[k] > 1e-12 * scale[k]:
                mode = _switch(z, mode, k, g_target, g_clamp, g_value)
                _guard_rows_afresh(code, coef, mode, n_g[mode], z, g, dg, scale)
                moved = True
                break
        if not moved:
            break
    return mode


@numba.njit(cache=True, error_model="numpy")
def run_steps(z, mode, n_steps, h, linear_part, guards, plant, coupling, schedule, controller,
              recorder, use_rk4):
    """The stepping loop, the only one: ``n_steps`` held-input steps of length ``h``.

    Its arguments are the engine's blocks (:mod:`hydroservo.sim.blocks`):
    :func:`hydroservo.sim.simulate.kernel_arguments` packs the model's (the linear part,
    the guards, the plant block, the coupling) and the schedule;
    :func:`~hydroservo.sim.simulate.controller_arrays` gives the controller's arrays.

    Parameters
    ----------
    z : float array (nz,)
        The augmented state, advanced in place.
    mode : int
        Initial mode index.
    n_steps : int
    h : float
        The step, s.
    linear_part : LinearPart
        The mode matrices and their exact transitions (:class:`~hydroservo.sim.blocks.
        LinearPart`).
    guards : Guards
        The mode switches (:class:`~hydroservo.sim.blocks.Guards`).
    plant : Plant
        The non-linear plant block (:class:`~hydroservo.sim.blocks.Plant`; ``PLANT_LINEAR``:
        none). Its right-hand side, sub-step rule, range check and records are those
        :mod:`hydroservo.sim.blocks` registers for its kind.
    coupling : Coupling
        The force law's correction and the rows the A/D reads
        (:class:`~hydroservo.sim.blocks.Coupling`).
    schedule : Schedule
        Held inputs written at given steps.
    controller : Controller
        The computer (:class:`~hydroservo.sim.blocks.Controller`), updated at every step
        through :func:`~hydroservo.sim.blocks.controller_update` (FEEL:
        :func:`hydroservo.computer.interface.feel_update`; FEEL2:
        :func:`hydroservo.sim.faults.feel2_engine_update`, its arrays packed by
        :meth:`~hydroservo.sim.faults.Feel2Controller.engine_arrays`).
    recorder : Recorder
        At every ``every``-th step (0: none) keep ``z`` in ``recorder.z``, the mode in
        ``recorder.mode``, and signal ``s`` (``sig_rows[s, mode] . z``, summed over its
        non-zero terms ``sig_code, sig_coef``) in ``sig_out[s, case]``; each as far as its
        length goes (a zero-length array keeps nothing). ``sig_code, sig_coef`` are the
        :func:`row_terms` of ``sig_rows`` mode by mode, ``sig_rows.transpose(1, 0, 2)``: the
        loop reads a mode's signals one after another (``sig_rows`` itself serves a
        non-finite ``z``).
    use_rk4 : bool
        Fixed-step RK4 instead of the exact transitions.

    Returns
    -------
    (int, int, int)
        Steps done (< n_steps: diverged, or the plant left its range:
        :func:`~hydroservo.sim.blocks.plant_violation` of the final ``z`` tells), final
        mode, records written. The records show what the plant's
        :func:`~hydroservo.sim.blocks.plant_shown` gives (the nonlinear servo's chambers at
        their floored pressures); ``z`` keeps the states.

    A recorded signal is bitwise the dense row's sum (the argument of
    :func:`row_terms`) wherever ``z`` is finite, which the divergence test after every
    step guarantees; at a record it does not (the first, after a scheduled jump, a write
    the controller flags :data:`~hydroservo.sim.blocks.WROTE_UNCHECKED`) ``z`` is tested
    and a non-finite one summed over the dense row.

    Notes
    -----
    The exact path carries each guard's value, slope and scale from the end of one step to
    the start of the next (``known``): they are what the step's end computed, on the same
    state, unless a scheduled input jumped, the D/A wrote an input a guard reads, the
    controller wrote a state (:data:`~hydroservo.sim.blocks.WROTE_STATES`), or a crossing
    was located. So the common step costs one transition matvec and one pass over the
    guard rows at its end; the mode settling after the D/A write reads the carried values.
    The sums are the ones the guard checks always made, in the same order: the results
    are bitwise those of checking every guard afresh.
    """
    Estep, Esub, n_sub, n_rk, M, Mb, S, ET, width = linear_part
    G, GM, n_g, g_target, g_clamp, g_value, g_code, g_coef = guards
    nl_b, nl_c, law = coupling.nl_b, coupling.nl_c, coupling.law
    physics = plant.kind != PLANT_LINEAR
    sched_step, sched_index, sched_value = schedule
    kind = controller.kind
    ctrl_int, ctrl_real, mem, io, noise = (controller.ints, controller.reals, controller.mem,
                                           controller.io, controller.noise)
    f_code, f_coef = coupling.read_code, coupling.read_coef
    pending = 0.0  # FEEL's D/A value waiting out the computation delay
    rec_every, rec_z, rec_mode = recorder.every, recorder.z, recorder.mode
    sig_rows, sig_code, sig_coef = recorder.sig_rows, recorder.sig_code, recorder.sig_coef
    sig_out, case = recorder.sig_out, recorder.case
    # The arrays the loop hands on, as views without reference counts (_borrowed): the
    # caller holds every argument for the call
    z, ET = _borrowed(z), _borrowed(ET)
    G, GM, n_g, g_code, g_coef = (_borrowed(G), _borrowed(GM), _borrowed(n_g),
                                  _borrowed(g_code), _borrowed(g_coef))
    g_target, g_clamp, g_value = _borrowed(g_target), _borrowed(g_clamp), _borrowed(g_value)
    nl_b, nl_c, law = _borrowed(nl_b), _borrowed(nl_c), _borrowed(law)
    plant = Plant(plant.kind, _borrowed(plant.idx), _borrowed(plant.par))
    ctrl_int, ctrl_real, mem, io, noise = (_borrowed(ctrl_int), _borrowed(ctrl_real),
                                           _borrowed(mem), _borrowed(io), _borrowed(noise))
    f_code, f_coef = _borrowed(f_code), _borrowed(f_coef)
    rec_z, rec_mode, sig_out = _borrowed(rec_z), _borrowed(rec_mode), _borrowed(sig_out)
    sig_rows, sig_code, sig_coef = _borrowed(sig_rows), _borrowed(sig_code), _borrowed(sig_coef)
    n_cap = max(rec_z.shape[0], rec_mode.shape[0], sig_out.shape[2])
    n_sig = sig_out.shape[0]
    finite = False  # z has passed the divergence test since it was last written
    nz = z.shape[0]
    work = np.zeros((8 + TAYLOR_TERMS, nz))
    # the plant's own step takes its rows as views many times a step: without reference
    # counts (the rig's paths are handed work itself)
    plant_work = _borrowed(work)
    # the RK4 path's scratch: borrowed rows, held to the end (no views made in the loop)
    rk = np.zeros((8, nz))
    rk_z1, rk_dz1, rk_k1, rk_k2 = (_borrowed(rk[0]), _borrowed(rk[1]), _borrowed(rk[2]),
                                   _borrowed(rk[3]))
    rk_k3, rk_k4, rk_tmp, rk_tmp2 = (_borrowed(rk[4]), _borrowed(rk[5]), _borrowed(rk[6]),
                                     _borrowed(rk[7]))
    linear = law[4] == 0.0 and not use_rk4 and not physics
    # a plant that steps itself (the arm with its tables) never takes the RK4 path
    own_step = physics and plant_steps_itself(plant, h)
    # The RK4 path reads M by its non-zero terms (a few microseconds a run to build)
    m_code_held, m_coef_held = (row_terms(M) if not (linear or own_step)
                                else row_terms(M[:0]))
    m_code, m_coef = _borrowed(m_code_held), _borrowed(m_coef_held)
    max_g = G.shape[1]
    g0, dg0, s0 = np.empty(max_g), np.empty(max_g), np.empty(max_g)
    g1, dg1, s1 = np.empty(max_g), np.empty(max_g), np.empty(max_g)
    unz = numba.uint64(nz)  # unsigned loop indices: numba tests signed ones for wrap-around
    z1 = np.zeros(width)
    z_shown = np.empty(nz)  # a record of what the plant shows (the floored chambers)
    carry = np.zeros(4)  # the controller's scratch (controller_update's kinds)
    # The guard rows by their non-zero terms (g_code, g_coef: the servo's guards read two
    # or three states each, so the checks cost a few products instead of two dense rows,
    # bitwise the same).
    known = False  # g0, dg0, s0 hold the guards of `mode` at `z`
    h_step = h / n_sub * n_sub  # the span the guard checks use (as _advance_linear's)
    thc = controller.ints[0]
    # Whether a guard reads the D/A's input: the servo's guards (contact, pressure, current)
    # read states only, so the write leaves their carried values exact. (A zero column adds
    # a signed zero to each sum, which may flip only the sign of a zero sum: no comparison
    # the guard checks make tells the two apart.)
    thc_read = False
    for m in range(G.shape[0]):
        for j in range(G.shape[1]):
            if G[m, j, thc] != 0.0 or GM[m, j, thc] != 0.0:
                thc_read = True
    q = 0
    n_rec = 0
    rec_next = 0  # the next step recorded (a counter, not k % rec_every: a division a step)
    for k in range(n_steps + 1):
        jumped = False
        while q < sched_step.shape[0] and sched_step[q] == k:
            z[sched_index[q]] = sched_value[q]
            q += 1
            jumped = True
        if jumped:
            known = False
            finite = False
            mode = settle_mode(z, mode, G, n_g, g_target, g_clamp, g_value)
        if kind == CONTROLLER_FEEL:
            # FEEL, the rig's hot path, is written out here: through controller_update
            # (inlined or called) the loop took 300 ns an update against 180 written out,
            # measured alternately (docs/engine.md, "The block protocol")
            force, _ = row_dot(f_code, f_coef, f_code[mode], z)
            value = feel_update(mem, io, force, k * h, noise[k], ctrl_int, ctrl_real)
            if ctrl_int[6] > 0:  # the computation delay: the D/A writes one update late
                written = pending
                pending = value
            else:
                written = value
            z[thc] = written
            wrote = 0
        elif kind != CONTROLLER_NONE:
            wrote = controller_update(controller, coupling, z, mode, k, h, carry)
        if kind != CONTROLLER_NONE:
            if wrote & WROTE_STATES or thc_read:
                known = False
            if wrote & WROTE_UNCHECKED:
                finite = False
            if linear:
                if not known:
                    _guard_rows_afresh(g_code, g_coef, mode, n_g[mode], z, g0, dg0, s0)
                    known = True
                inside = True  # the common case, checked here: a call costs its arrays'
                for j in range(n_g[mode]):  # reference counts
                    if g0[j] > 1e-12 * s0[j]:
                        inside = False
                if not inside:
                    mode = _settle_known(z, mode, g_code, g_coef, n_g, g_target, g_clamp,
                                         g_value, g0, dg0, s0)
            else:
                mode = settle_mode(z, mode, G, n_g, g_target, g_clamp, g_value)
        if rec_every > 0 and k == rec_next and n_rec < n_cap:
            # A record shows what the plant shows (the nonlinear servo's chambers at their
            # floored pressures); z itself wherever that is z.
            zr = z
            if physics and plant_shown(plant, z, z_shown):
                zr = z_shown
            if n_rec < rec_z.shape[0]:
                for c in range(unz):
                    rec_z[n_rec, c] = zr[c]
            if n_rec < rec_mode.shape[0]:
                rec_mode[n_rec] = mode
            if n_sig and n_rec < sig_out.shape[2]:
                if not finite:
                    finite = True
                    for c in range(unz):
                        if not math.isfinite(z[c]):
                            finite = False
                p = sig_code[mode]  # the mode's signals, one row after another
                for s in range(n_sig):
                    acc, p = row_dot(sig_code, sig_coef, p, zr)
                    if not finite:
                        acc = 0.0
                        for c in range(unz):
                            acc += sig_rows[s, mode, c] * zr[c]
                    sig_out[s, case, n_rec] = acc
            n_rec += 1
            rec_next += rec_every
        if k == n_steps:
            break
        if linear:
            if not known:
                _guard_rows_afresh(g_code, g_coef, mode, n_g[mode], z, g0, dg0, s0)
            _matvec_blocks(ET, width, mode, z, z1)
            n = n_g[mode]
            _guard_rows(g_code, g_coef, mode, n, z1, g1, dg1, s1)
            fired = False
            for j in range(n):
                if _crossing(g0[j], g1[j], dg0[j], dg1[j], s0[j], h_step):
                    fired = True
                    break
            if fired:
                # run_steps' sums are _guard_fires' on a finite z (docs/engine.md): the
                # whole step need not be checked again
                mode = _advance_linear(z, mode, Estep, Esub, n_sub, h / n_sub, M, Mb, S, G,
                                       GM, n_g, g_target, g_clamp, g_value, work, finite)
                known = False
            else:
                for c in range(unz):
                    z[c] = z1[c]
                g0, g1 = g1, g0
                dg0, dg1 = dg1, dg0
                s0, s1 = s1, s0
                known = True
        else:
            if own_step:  # the arm: its own step
                plant_advance(plant, z, plant_work)
            else:
                n_here = plant_substeps(plant, z, h, n_rk) if physics else n_rk
                mode = _advance_rk4(z, mode, h, n_here, m_code, m_coef, G, n_g, g_target,
                                    g_clamp, g_value, nl_b, nl_c, law, plant, rk_z1, rk_dz1,
                                    rk_k1, rk_k2, rk_k3, rk_k4, rk_tmp, rk_tmp2)
            if physics and plant_violation(plant, z):
                return k + 1, mode, n_rec
        for c in range(unz):
            if not abs(z[c]) < DIVERGED:
                return k + 1, mode, n_rec
        finite = True
    _held(rk, m_code_held, m_coef_held)
    _held(work, work, work)
    return n_steps, mode, n_rec


def is_compiled() -> bool:
    """Whether numba's cache holds the compiled stepping loop (else the first run compiles).

    Looks for :func:`run_steps`'s index file (named by numba from the function and its first
    line) in ``NUMBA_CACHE_DIR``, which :mod:`hydroservo` sets to a user cache folder.
    """
    root = os.environ.get("NUMBA_CACHE_DIR")
    if not root:
        return False
    line = run_steps.py_func.__code__.co_firstlineno
    pattern = f"kernel.run_steps-{line}.py{sys.version_info.major}{sys.version_info.minor}.nbi"
    return any(Path(root).rglob(pattern))
