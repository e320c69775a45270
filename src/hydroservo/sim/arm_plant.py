"""The arm as a plant of the engine: a joint servo per joint (the rig's loop, its own
sized numbers) whose vane torques drive the arm's rigid-body dynamics.

Each joint's loop is the rig's (:func:`hydroservo.sim.hybrid.build_model` of the joint's
parameter set, the analog servo, free of any barrier): valve, load pressure, position
and rate feedback, all linear and in ``M``. Only the mechanics is the arm's: the rows of
``th_dot`` are taken out of ``M`` and the plant block (``PLANT_ARM``,
:func:`arm_rhs`) puts the arm's forward dynamics there, with gravity,
``qdd = M(q)^-1 (tau - b(q, qd))``, ``tau_i`` the torque the joint's own loop row gave
its rig inertia (``I_i`` times the row: the vane torque ``D dP`` and whatever the row
holds besides). The arm's joint rate ``th_dot_i`` is the state the joint's flow equation
reads (its ``- D th_dot`` term in ``M``), so the coupling goes both ways. The dynamics is
:func:`hydroservo.model.arm_dynamics.forward_dynamics_into` (compiled, checked against
pinocchio there); ``docs/engine.md`` has the block protocol this plugs into.

The engine steps the arm by its own step (:func:`arm_advance`, tables from
:func:`arm_step_tables`): the joint loops exact, the rest by exponential time
differencing, ETD3RK (below, and ``docs/engine.md``); :func:`arm_rhs` is the right-hand
side the loop's plain RK4 integrates when a block has no tables.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np

from ..errors import SettingError
from ..model.arm_dynamics import (
    BODY_SCRATCH,
    bias_into,
    cholesky_into,
    cholesky_solve_into,
    forward_dynamics_into,
    forward_dynamics_scratch,
    kinematics_into,
    mass_into,
    mass_matrix,
)

__all__ = ["ARM_COLUMN_SETS", "ARM_PAR_HEAD", "ARM_RATE_STEP", "ARM_RUNAWAY_RAD",
           "ARM_WORK_ROWS", "arm_advance", "arm_joint_torques", "arm_layout", "arm_rhs",
           "arm_step_tables", "arm_steps_itself", "arm_substeps", "arm_violation"]

#: The parameter array of the arm block: ``par[0] = n`` joints, ``par[1] =`` where the
#: packed arm starts, ``par[2] =`` the RK4 step rule's rate bound (1/s); then per joint its
#: rig inertia ``I_i`` (lbf in s^2); then the ``n`` torque rows (``nz`` each: the joint
#: loop's ``th_dot`` row, whose ``I_i`` times ``. z`` is the joint's torque); then the
#: packed arm (:func:`hydroservo.model.arm_dynamics.pack_arm`). ``idx``: the joints'
#: ``th`` indices, then their ``th_dot`` indices.
ARM_PAR_HEAD = 3

#: The step rule of the arm's RK4 sub-steps (as the nonlinear servo's,
#: :data:`hydroservo.sim.servo.RK4_RATE_STEP`): ``h * rate <= 0.5``.
ARM_RATE_STEP = 0.5

#: |joint angle| beyond this, rad, is no arm any more (a joint spun round: the loop lost it).
ARM_RUNAWAY_RAD = 100.0


@numba.njit(cache=True)
def arm_joint_torques(z, idx, par):
    """The joints' torques ``tau_i = I_i (row_i . z)`` at ``z``, lbf in."""
    n = int(par[0])
    nz = z.shape[0]
    tau = np.empty(n)
    rows = ARM_PAR_HEAD + n
    for i in range(n):
        acc = 0.0
        base = rows + i * nz
        for c in range(nz):
            acc += par[base + c] * z[c]
        tau[i] = par[ARM_PAR_HEAD + i] * acc
    return tau


@numba.njit(cache=True)
def arm_rhs(z, idx, par, out):
    """Add the arm's joint accelerations to ``out`` (which holds ``M z``, zero in the
    ``th_dot`` rows)."""
    n = int(par[0])
    nz = z.shape[0]
    # the dynamics on two allocations, not forward_dynamics's twenty (25 ns each, four
    # times an RK4 sub-step; the peg's arm takes 45 sub-steps an update at its
    # wrist-and-sensor rate)
    buf, q, qd, tau, qdd, b, M = forward_dynamics_scratch(n)
    rows = ARM_PAR_HEAD + n
    for i in range(n):
        q[i] = z[idx[i]]
        qd[i] = z[idx[n + i]]
        acc = 0.0
        base = rows + i * nz
        for c in range(nz):
            acc += par[base + c] * z[c]
        tau[i] = par[ARM_PAR_HEAD + i] * acc
    forward_dynamics_into(par[int(par[1]):], q, qd, tau, qdd, buf, M, b)
    for i in range(n):
        out[idx[n + i]] += qdd[i]


@numba.njit(cache=True)
def arm_substeps(z, idx, par, h):
    """RK4 sub-steps of a held-input step ``h``: the step rule on the loops' stiffest
    rate (``par[2]``)."""
    return max(1, int(math.ceil(h * par[2] / ARM_RATE_STEP)))


@numba.njit(cache=True)
def arm_violation(z, idx, par):
    """0 while every joint angle is finite and within :data:`ARM_RUNAWAY_RAD`, else 1."""
    n = int(par[0])
    for i in range(n):
        if not abs(z[idx[i]]) < ARM_RUNAWAY_RAD:
            return 1
    return 0


def arm_layout(joint_models: Sequence, names: Sequence[str]):
    """Where each joint loop's ``z`` goes in the arm's: ``(states, inputs, where)``,
    ``where[j][k]`` the arm's index of joint ``j``'s local index ``k`` (the constant 1 at
    the end of both)."""
    if len(joint_models) != len(names):
        raise SettingError(f"{len(joint_models)} joint loops for {len(names)} joint names")
    states, inputs = [], []
    for name, m in zip(names, joint_models, strict=True):
        states += [f"{name}.{s}" for s in m.states]
    for name, m in zip(names, joint_models, strict=True):
        inputs += [f"{name}.{u}" for u in m.inputs]
    n_s, n_u = len(states), len(inputs)
    where = []
    s_off = u_off = 0
    for m in joint_models:
        ns, nu = len(m.states), len(m.inputs)
        w = np.empty(ns + nu + 1, dtype=np.int64)
        w[:ns] = np.arange(s_off, s_off + ns)
        w[ns:ns + nu] = n_s + np.arange(u_off, u_off + nu)
        w[-1] = n_s + n_u
        where.append(w)
        s_off += ns
        u_off += nu
    return tuple(states), tuple(inputs), where


# ----------------------------------------------------------------------------- the step
# The joint loops are linear and hold the arm's stiffest rates (valve, pressure, the
# hydraulic resonance with each joint's own rig inertia ``I_i``); the arm's dynamics differ
# from those loops only by the inertia coupling, gravity and the velocity terms. So a step
# integrates ``z' = L z + N(z)`` with ``L`` the joint loops as the rig has them (``M`` with
# each ``th_dot`` row back to its loop's row, the arm's inertia coupling at the zero pose
# in it: below) taken exactly, ``exp(L h)``, and the rest, ``N_i(z) = qdd_i(z) - (K s)_i``
# in the ``th_dot`` rows, by Cox and Matthews' exponential time-differencing third-order
# Runge-Kutta method (ETD3RK, J. Comput. Phys. 176, 2002, eq. 25 to 27):
#
#     a = exp(L h/2) z + h/2 phi1(L h/2) N(z)
#     b = exp(L h) z + h phi1(L h) (2 N(a) - N(z))
#     z+ = exp(L h) z + h [(phi1 - 3 phi2 + 4 phi3) N(z) + 4 (phi2 - 2 phi3) N(a)
#                          + (4 phi3 - phi2) N(b)]               (phi_k at L h)
#
# Three forward dynamics a step, order 3, no step rule from the loops' rates (they are in
# the exact part); two with the last stage carried to the next step (arm_advance), order
# 2. Measured against DOP853 at rtol 1e-10 (docs/engine.md) it is more
# accurate than the integrating-factor (Lawson) RK4 it replaces, with four: the phi
# functions integrate N's variation over the step against the loops' own response, where
# Lawson's weights only sample it; no library integrator can be called from the compiled
# loop, so the scheme is written here for this split. (Two-stage ETD2RK, and the
# multistep exponential Adams methods, which take N's fast part, the pressure through
# the pose's change of M, from past steps: 8 to 40 times less accurate than RK45 on
# the benchmark's run.)
#
# Where its time goes: the forward dynamics, by the allocation-free parts of
# :func:`~hydroservo.model.arm_dynamics.forward_dynamics_into` (:func:`_residual`), and
# the two transitions. ``L`` falls apart into groups of joints that ``M(0)`` couples (for
# POPEYE: azimuth and wrist yaw; elevation, elbow and wrist pitch; wrist roll), and the
# held inputs' rows are the identity. With the states ordered group by group, each column
# of ``exp(L h)`` is one contiguous run of rows, so a transition is a column-by-column
# ``axpy`` over those runs (which the compiler vectorises: a row-by-row sparse dot cannot
# be, its sum is one chain of additions) and the held inputs are copied. Two things make
# the transitions cheaper still:
#
# * The held inputs' columns (the commands, the loads: 196 of the 882 values for POPEYE)
#   give the same vector at every step until an input changes: it is kept (``work``'s
#   rows ``hE``, ``hE2``) with the inputs it was made from, and made again only when one
#   differs bitwise (a schedule's or a controller's write).
# * The stages ``a`` and ``b`` are read only through the poses, the rates and the torque
#   rows' states (``th``, ``th_dot``, ``dP``: 18 of the 42 moving rows). Within each
#   group those states come first, and ``exp(L h/2)``, ``h/2 phi1(L h/2)`` and ``h phi1``
#   are kept at those rows only (their own column runs, "the read runs"); the step's end
#   needs every row (``exp(L h)`` and the last three sets: "the full runs").
#
# The tables (:func:`arm_step_tables`) follow the arm block's ``idx`` and ``par``:
# ``idx[2n] =`` where they start in ``par`` (``pb``), ``idx[2n + 1] = ns`` (the moving
# states, first in the step's order), ``idx[2n + 2] = nv`` and ``idx[2n + 3] = nvr`` (the
# values of the full and of the read runs), ``idx[2n + 4] = nt`` (the torque rows'
# terms), ``idx[2n + 5] = nw`` and ``idx[2n + 6] = nwr`` (the values of a set of
# ``th_dot`` columns over the full and the read runs); then from ``2n + 7``: the order
# ``perm`` (``nz``: the step's ``x[i] = z[perm[i]]``), each column's first row, length and
# offset over the full runs and over the read runs (``nz`` each, six arrays), the joints'
# ``th`` and ``th_dot`` in the step's order (``n`` each), the torque rows' pointers (``n +
# 1``) and columns (``nt``, step's order), each ``th_dot`` column's offset in a full and in
# a read set (``n`` each). ``par[pb] =`` the sub-step ``hs``, ``par[pb + 1] =`` the
# sub-steps a step, then ``exp(L hs)`` (``nv``, full runs) and ``exp(L hs / 2)`` (``nvr``,
# read runs), the two read sets ``h/2 phi1(L h/2)`` and ``h phi1`` (``nwr`` each), the
# three full sets ``h (phi1 - 3 phi2 + 4 phi3)``, ``h (4 phi2 - 8 phi3)``, ``h (4 phi3 -
# phi2)`` (``nw`` each), the torque rows' coefficients (``nt``) and ``K = M(q_e)^-1
# diag(I)`` (``n x n``, row-major).

ARM_STEP_HEAD = 7  # the ints after the joints' indices: pb, ns, nv, nvr, nt, nw, nwr
#: The rows of ``nz`` the engine's scratch has (``run_steps``' ``work``: 8 +
#: ``TAYLOR_TERMS``): the step's vectors (10 rows), the dynamics' scratch (4), ``M``'s
#: factor (``n``), the held inputs' vectors and the inputs they were made from (3), and
#: the step's memory from one step to the next (the last ``n + 1``).
ARM_WORK_ROWS = 32
#: The column sets of the step (above), in ``par`` after the two transitions.
ARM_COLUMN_SETS = 5


def _reach(pattern: np.ndarray) -> np.ndarray:
    """``reach[r, c]``: ``z_r`` depends on ``z_c`` through ``L``'s pattern, directly or
    not (``exp(L t)[r, c]`` is zero unless it does)."""
    reach = pattern | np.eye(pattern.shape[0], dtype=bool)
    while True:
        grown = (reach.astype(np.int64) @ reach.astype(np.int64)) > 0
        if np.array_equal(grown, reach):
            return reach
        reach = grown


def _phi_columns(L: np.ndarray, w: np.ndarray, t: float):
    """``t phi_k(L t)`` at the columns ``w``, ``k = 1, 2, 3``
    (``phi_1(x) = (e^x - 1)/x``, ``phi_{k+1}(x) = (phi_k(x) - 1/k!)/x``), from the
    exponential of the block matrix ``[[L t, W, 0, 0], [0, 0, I, 0], [0, 0, 0, I], 0]``
    whose first block row holds ``exp(L t)`` and ``phi_k(L t) W`` (Higham, Functions of
    Matrices, 10.7.4): no division by ``L``, which is singular (the held inputs)."""
    from scipy.linalg import expm

    nz, n = L.shape[0], w.shape[0]
    A = np.zeros((nz + 3 * n, nz + 3 * n))
    A[:nz, :nz] = L * t
    A[w, nz + np.arange(n)] = 1.0
    A[nz:nz + 2 * n, nz + n:] += np.eye(2 * n)
    X = expm(A)
    return tuple(X[:nz, nz + k * n:nz + (k + 1) * n] * t for k in range(3))


def _column_runs(T: np.ndarray, sets: Sequence[np.ndarray], wp: np.ndarray, rows: np.ndarray):
    """The column runs of the matrix ``T`` and the column sets ``sets`` (``th_dot``
    columns ``wp``) at the rows ``rows`` (a mask): each column's first row, length and
    offset, ``T``'s values run by run, and the sets' values over the same runs with each
    ``th_dot`` column's offset in a set."""
    nz = T.shape[1]
    first, length, offset = (np.zeros(nz, dtype=np.int64) for _ in range(3))
    nv = 0
    for c in range(nz):
        pattern = (T[:, c] != 0.0) & rows
        if c in wp:
            j = int(np.flatnonzero(wp == c)[0])
            for C in sets:
                pattern |= (C[:, j] != 0.0) & rows
        nonzero = np.flatnonzero(pattern)
        if nonzero.shape[0]:
            first[c], length[c], offset[c] = nonzero[0], nonzero[-1] + 1 - nonzero[0], nv
            nv += int(length[c])
    vals = np.zeros(nv)
    for c in range(nz):
        r0, r1, o = first[c], first[c] + length[c], offset[c]
        vals[o:o + r1 - r0] = T[r0:r1, c]
    w_off = np.concatenate([[0], np.cumsum(length[wp])[:-1]]).astype(np.int64)
    nw = int(np.sum(length[wp]))
    set_vals = np.zeros(len(sets) * nw)
    for k, C in enumerate(sets):
        for j in range(wp.shape[0]):
            r0, r1 = first[wp[j]], first[wp[j]] + length[wp[j]]
            set_vals[k * nw + w_off[j]:k * nw + w_off[j] + r1 - r0] = C[r0:r1, j]
    return first, length, offset, vals, w_off, nw, set_vals


def arm_step_tables(M0: np.ndarray, idx: np.ndarray, par: np.ndarray, h: float,
                    n_sub: int, pose=None) -> tuple[np.ndarray, np.ndarray]:
    """The arm block's ``(idx, par)`` with the tables of its step for sub-steps
    ``h / n_sub`` (layout above); ``M0`` the model's one mode's ``M``; ``pose`` the joint
    angles whose ``M(q)`` the exact part takes (None: the zero pose). An arm whose step
    the engine's scratch cannot hold (:data:`ARM_WORK_ROWS`) gets none: the loop's RK4
    steps it."""
    from scipy.linalg import expm
    from scipy.sparse.csgraph import connected_components

    n = int(par[0])
    nz = M0.shape[0]
    if 18 + 2 * n > ARM_WORK_ROWS or nz < max(5 * n + 1, n * BODY_SCRATCH // 4):
        return idx, par
    rows = par[ARM_PAR_HEAD + n:ARM_PAR_HEAD + n + n * nz].reshape(n, nz)
    th, w = idx[:n], idx[n:2 * n]
    # The loops' accelerations the arm's at the zero pose, M(0)^-1 diag(I) (row_i . z): the
    # arm's inertia coupling between joints (the elbow's 30 of the elevation's 128 and the
    # elbow's own 10 lbf in s^2) is then inside the exact part, and N is left with the
    # change of M with the pose, gravity and the velocity terms. A stiff load in the rows
    # (the peg's sensor, peg_arm) wants the pose it works at: its mode is then exact there.
    inertia = par[ARM_PAR_HEAD:ARM_PAR_HEAD + n]
    q_exact = np.zeros(n) if pose is None else np.asarray(pose, float)
    coupling = np.linalg.solve(mass_matrix(par[int(par[1]):], q_exact), np.diag(inertia))
    L = M0.copy()
    L[w] = coupling @ rows
    hs = h / n_sub
    E, E2 = expm(L * hs), expm(L * (hs / 2.0))
    half = _phi_columns(L, w, hs / 2.0)
    p1, p2, p3 = _phi_columns(L, w, hs)
    sets = [half[0], p1, p1 - 3.0 * p2 + 4.0 * p3, 4.0 * p2 - 8.0 * p3, 4.0 * p3 - p2]
    # What the exponentials' pattern must be: expm leaves round-off (1e-20) where an exact
    # zero belongs, and a held input's row (a zero row of L) is the identity's.
    reach = _reach(L != 0.0)
    moving = np.flatnonzero((L != 0.0).any(axis=1))
    held = np.flatnonzero(~(L != 0.0).any(axis=1))
    for T in (E, E2):
        T[~reach] = 0.0
        T[held] = 0.0
        T[held, held] = 1.0
    for C in sets:
        C[~reach[:, w]] = 0.0
        C[held] = 0.0
    # the moving states group by group (the joints M(0) couples), in each group the states
    # the stages read first; then the held ones
    t_nonzero = rows != 0.0
    read = np.zeros(nz, dtype=bool)
    read[th] = read[w] = True
    read[np.flatnonzero(t_nonzero.any(axis=0))] = True
    sub = reach[np.ix_(moving, moving)]
    _, label = connected_components(sub | sub.T, directed=False)
    order = np.lexsort((~read[moving], label))
    perm = np.concatenate([moving[order], held]).astype(np.int64)
    ns = moving.shape[0]
    where = np.empty(nz, dtype=np.int64)
    where[perm] = np.arange(nz)
    Ep, E2p = E[np.ix_(perm, perm)], E2[np.ix_(perm, perm)]
    sets = [C[perm] for C in sets]
    wp = where[w]
    moving_rows = np.arange(nz) < ns
    read_rows = moving_rows & read[perm]
    first, length, offset, e_vals, w_off, nw, full_sets = _column_runs(
        Ep, sets[2:], wp, moving_rows)
    first_r, length_r, offset_r, e2_vals, w_off_r, nwr, read_sets = _column_runs(
        E2p, sets[:2], wp, read_rows)
    tptr = np.zeros(n + 1, dtype=np.int64)
    tptr[1:] = np.cumsum(t_nonzero.sum(axis=1))
    tr, tc = np.nonzero(t_nonzero)
    pb = par.shape[0]
    cat = np.concatenate
    new_idx = cat([idx[:2 * n], [pb, ns, e_vals.shape[0], e2_vals.shape[0], tr.shape[0], nw,
                                 nwr],
                   perm, first, length, offset, first_r, length_r, offset_r, where[th], wp,
                   tptr, where[tc], w_off, w_off_r]).astype(np.int64)
    new_par = cat([par, [hs, float(n_sub)], e_vals, e2_vals, read_sets, full_sets,
                   rows[tr, tc], coupling.ravel()])
    return new_idx, new_par


@numba.njit(cache=True)
def arm_steps_itself(idx, par, h):
    """Whether the block carries its step's tables for the step ``h``."""
    n = int(par[0])
    if idx.shape[0] <= 2 * n:
        return False
    pb = idx[2 * n]
    return abs(par[pb] * par[pb + 1] - h) <= 1e-12 * h


@numba.njit(cache=True)
def _columns_times(idx, par, first0, len0, off0, vals0, c0, c1, x, out):
    """``out += T[:, c0:c1] x[c0:c1]`` in the step's order, ``T`` a transition's column
    runs (``vals0``: where its values start in ``par``): column by column over the
    column's run of rows. The offsets are unsigned: numba tests every signed index for
    wrap-around, which kept the loop from being vectorised (half the time)."""
    c = numba.uint64(c0)
    end = numba.uint64(c1)
    one = numba.uint64(1)  # (a signed literal would make the sum a float)
    while c < end:
        xc = x[c]
        r0 = numba.uint64(idx[first0 + c])
        length = numba.uint64(idx[len0 + c])
        p = numba.uint64(vals0 + idx[off0 + c])
        d = c + one
        if (d < end and xc != 0.0 and x[d] != 0.0 and idx[first0 + d] == r0
                and idx[len0 + d] == length):
            # two columns over the same run (a group's columns are): one pass, each
            # row's sum in the order two passes make it (bitwise theirs), half the loads
            # and stores of out
            xd = x[d]
            p1 = numba.uint64(vals0 + idx[off0 + d])
            for i in range(length):
                out[r0 + i] = (out[r0 + i] + par[p + i] * xc) + par[p1 + i] * xd
            c = d + one
            continue
        if xc != 0.0:
            for i in range(length):
                out[r0 + i] += par[p + i] * xc
        c = d


@numba.njit(cache=True)
def _add_columns(idx, par, first0, len0, wp0, woff0, set0, n, k, k0, out):
    """``out += sum_j C[:, j] k[k0 + j]``, ``C`` the column set at ``par[set0]``."""
    for j in range(n):
        c = idx[wp0 + j]
        kj = k[k0 + j]
        r0 = numba.uint64(idx[first0 + c])
        p = numba.uint64(set0 + idx[woff0 + j])
        for i in range(numba.uint64(idx[len0 + c])):
            out[r0 + i] += par[p + i] * kj


@numba.njit(cache=True)
def _add_three_columns(idx, par, first0, len0, wp0, woff0, set0, nw, n, k, k0, k1, k2, out):
    """``out += sum_j (C0[:, j] k[k0 + j] + C1[:, j] k[k1 + j] + C2[:, j] k[k2 + j])``,
    the three column sets at ``par[set0]`` one after another (``nw`` values each, the same
    runs): one pass over each column's run instead of three."""
    unw = numba.uint64(nw)
    for j in range(n):
        c = idx[wp0 + j]
        a0, a1, a2 = k[k0 + j], k[k1 + j], k[k2 + j]
        r0 = numba.uint64(idx[first0 + c])
        p = numba.uint64(set0 + idx[woff0 + j])
        for i in range(numba.uint64(idx[len0 + c])):
            out[r0 + i] = ((out[r0 + i] + par[p + i] * a0) + par[p + unw + i] * a1) \
                + par[p + unw + unw + i] * a2


@numba.njit(cache=True)
def _residual(x, idx, par, th0, w0, tptr0, tcol0, tval0, coupling0, a, k, k0, q, qd, s,
              tau, qdd, b, buf, M):
    """``k[k0 + i] = N_i(x) = qdd_i(x) - (K s)_i``, ``s_j = row_j . x`` (``x`` in the
    step's order), ``K`` the tables' ``M(q_e)^-1 diag(I)`` (``q_e`` their pose, zero
    unless given); ``q`` ... ``M`` scratch (the first ``n`` of each vector)."""
    n = int(par[0])
    for i in range(n):
        q[i] = x[idx[th0 + i]]
        qd[i] = x[idx[w0 + i]]
        acc = 0.0
        for p in range(idx[tptr0 + i], idx[tptr0 + i + 1]):
            acc += par[tval0 + p] * x[idx[tcol0 + p]]
        s[i] = acc
        tau[i] = par[ARM_PAR_HEAD + i] * acc
    kinematics_into(a, q, buf)
    bias_into(a, qd, buf, b)
    mass_into(a, buf, M)
    cholesky_into(M)
    for i in range(n):
        b[i] = tau[i] - b[i]
    cholesky_solve_into(M, b, qdd)
    for i in range(n):
        acc = qdd[i]
        for j in range(n):
            acc -= par[coupling0 + i * n + j] * s[j]
        k[k0 + i] = acc


@numba.njit(cache=True)
def _torques(x, idx, par, tptr0, tcol0, tval0, s):
    """``s_i = row_i . x`` (``x`` in the step's order): the joints' torques over their
    rig inertias."""
    for i in range(int(par[0])):
        acc = 0.0
        for p in range(idx[tptr0 + i], idx[tptr0 + i + 1]):
            acc += par[tval0 + p] * x[idx[tcol0 + p]]
        s[i] = acc


@numba.njit(cache=True)
def arm_advance(z, idx, par, work):
    """One held-input step of the arm (the tables' ``n_sub`` sub-steps of ETD3RK with its
    last stage carried to the next step's first, above). ``work``: :data:`ARM_WORK_ROWS`
    rows of ``nz``; its last ``n + 4`` rows are the step's memory from one step to the
    next (zeros before the run's first: ``run_steps`` allocates it once a run).

    The carried stage: ETD3RK's last stage ``b`` lies within ``O(h^2)`` of the step's
    end, so its ``N`` gives the next step's first, corrected exactly for the change of
    the torques ``s`` (``N`` is linear in them at a given pose and rate: ``M(q_b)^-1
    diag(I) ds - K ds``, by ``b``'s factor of ``M``); the pose and the rates are taken as
    ``b``'s. Two forward dynamics a step instead of three, and the order falls to 2 (the
    measured error at the engine's step is the three-stage scheme's: docs/engine.md).
    Whenever the pose or a rate is not where the last step left it (the run's first
    step, a scheduled or controller's write), the first stage is evaluated afresh.
    The held inputs' part of the transitions is kept the same way, made again whenever
    an input is not what it was made from."""
    n = int(par[0])
    nz = z.shape[0]
    pb, ns, nv, nvr, nt, nw, nwr = (idx[2 * n], idx[2 * n + 1], idx[2 * n + 2],
                                    idx[2 * n + 3], idx[2 * n + 4], idx[2 * n + 5],
                                    idx[2 * n + 6])
    perm0 = 2 * n + ARM_STEP_HEAD
    first0, len0, off0 = perm0 + nz, perm0 + 2 * nz, perm0 + 3 * nz
    firstr0, lenr0, offr0 = perm0 + 4 * nz, perm0 + 5 * nz, perm0 + 6 * nz
    th0 = perm0 + 7 * nz
    w0 = th0 + n
    tptr0 = w0 + n
    tcol0 = tptr0 + n + 1
    woff0 = tcol0 + nt
    woffr0 = woff0 + n
    n_sub = int(par[pb + 1])
    e0, e20 = pb + 2, pb + 2 + nv
    half0 = e20 + nvr  # h/2 phi1(L h/2) and h phi1 (read runs), then the three full sets
    p10 = half0 + nwr
    c00 = half0 + 2 * nwr
    tval0 = c00 + 3 * nw
    coupling0 = tval0 + nt
    a = par[int(par[1]):]
    x, y, eu, k = work[0], work[1], work[2], work[3]
    q, qd, s, tau, qdd, b = work[4], work[5], work[6], work[7], work[8], work[9]
    flat = work[10:].reshape(-1)
    buf = flat[:n * BODY_SCRATCH]
    M = work[14:14 + n, :n]
    # the held inputs' part of exp(L h) x and exp(L h/2) x, and the inputs it is of
    hE, hE2, held = work[14 + n], work[15 + n], work[16 + n]
    # the memory: [carried, N(b), s(b), q and qd where the step ended], then the last
    # stage's factor of M
    last = work.shape[0] - 1
    mem = work[last]
    Mb = work[last - n:last, :n]
    kz, ka, kb, kd = 0, n, 2 * n, 3 * n  # N(z), N(a), N(b), 2 N(a) - N(z)
    uns, unz = numba.uint64(ns), numba.uint64(nz)
    for i in range(nz):
        x[i] = z[idx[perm0 + i]]
    kept = hE[nz - 1] == 1.0  # (hE's held rows are not its own: the last marks it valid)
    for c in range(uns, unz):
        if x[c] != held[c]:
            kept = False
    if not kept:
        for r in range(uns):
            hE[r] = 0.0
            hE2[r] = 0.0
        _columns_times(idx, par, first0, len0, off0, e0, ns, nz, x, hE)
        _columns_times(idx, par, firstr0, lenr0, offr0, e20, ns, nz, x, hE2)
        for c in range(uns, unz):
            held[c] = x[c]
            y[c] = x[c]  # the stages' held inputs: the step's
        hE[nz - 1] = 1.0
    for _ in range(n_sub):
        carried = mem[0] == 1.0
        for i in range(n):
            if not (x[idx[th0 + i]] == mem[1 + 3 * n + i]
                    and x[idx[w0 + i]] == mem[1 + 4 * n + i]):
                carried = False  # a state written since (or the run's first step)
        if carried:
            # N(z) from N(b): exact in the torques (N is linear in them), the pose and
            # the rates taken as b's (they differ by O(h^2): the scheme's order 2)
            _torques(x, idx, par, tptr0, tcol0, tval0, s)
            for i in range(n):
                s[i] -= mem[1 + 2 * n + i]
                tau[i] = par[ARM_PAR_HEAD + i] * s[i]
            cholesky_solve_into(Mb, tau, qdd)
            for i in range(n):
                acc = mem[1 + i] + qdd[i]
                for j in range(n):
                    acc -= par[coupling0 + i * n + j] * s[j]
                k[kz + i] = acc
        else:
            _residual(x, idx, par, th0, w0, tptr0, tcol0, tval0, coupling0, a, k, kz, q, qd,
                      s, tau, qdd, b, buf, M)
        # a: exp(L h/2) x + h/2 phi1(L h/2) N(z), at the rows the stage reads
        for r in range(uns):
            y[r] = hE2[r]
        _columns_times(idx, par, firstr0, lenr0, offr0, e20, 0, ns, x, y)
        _add_columns(idx, par, firstr0, lenr0, w0, woffr0, half0, n, k, kz, y)
        _residual(y, idx, par, th0, w0, tptr0, tcol0, tval0, coupling0, a, k, ka, q, qd, s,
                  tau, qdd, b, buf, M)
        for j in range(n):
            k[kd + j] = 2.0 * k[ka + j] - k[kz + j]
        # b: exp(L h) x + h phi1(L h) (2 N(a) - N(z)), at the rows the stage reads
        for r in range(uns):
            eu[r] = hE[r]
        _columns_times(idx, par, first0, len0, off0, e0, 0, ns, x, eu)
        for r in range(uns):
            y[r] = eu[r]
        _add_columns(idx, par, firstr0, lenr0, w0, woffr0, p10, n, k, kd, y)
        _residual(y, idx, par, th0, w0, tptr0, tcol0, tval0, coupling0, a, k, kb, q, qd, s,
                  tau, qdd, b, buf, Mb)
        for r in range(uns):
            x[r] = eu[r]
        _add_three_columns(idx, par, first0, len0, w0, woff0, c00, nw, n, k, kz, ka, kb, x)
        mem[0] = 1.0
        for i in range(n):
            mem[1 + i] = k[kb + i]
            mem[1 + 2 * n + i] = s[i]
            mem[1 + 3 * n + i] = x[idx[th0 + i]]
            mem[1 + 4 * n + i] = x[idx[w0 + i]]
    for i in range(nz):
        z[idx[perm0 + i]] = x[i]
