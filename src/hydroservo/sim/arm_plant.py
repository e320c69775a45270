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
:func:`hydroservo.model.arm_dynamics.forward_dynamics` (compiled, checked against
pinocchio there); ``docs/engine.md`` has the block protocol this plugs into.

The engine steps the arm by its own step (:func:`arm_advance`, tables from
:func:`arm_step_tables`): the joint loops exact, the rest by integrating-factor RK4
(below, and ``docs/engine.md``); :func:`arm_rhs` is the right-hand side the loop's plain
RK4 integrates when a block has no tables.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np

from ..errors import SettingError
from ..model.arm_dynamics import forward_dynamics, mass_matrix

__all__ = ["ARM_PAR_HEAD", "ARM_RATE_STEP", "ARM_RUNAWAY_RAD", "arm_advance",
           "arm_joint_torques", "arm_layout", "arm_rhs", "arm_step_tables",
           "arm_steps_itself", "arm_substeps", "arm_violation"]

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
    q = np.empty(n)
    qd = np.empty(n)
    for i in range(n):
        q[i] = z[idx[i]]
        qd[i] = z[idx[n + i]]
    tau = arm_joint_torques(z, idx, par)
    qdd = forward_dynamics(par[int(par[1]):], q, qd, tau)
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
# each ``th_dot`` row back to its loop's row) taken exactly, ``exp(L h)``, and the rest,
# ``N_i(z) = qdd_i(z) - row_i . z`` in the ``th_dot`` rows, by the integrating-factor
# (Lawson) fourth-order Runge-Kutta method: order 4, four forward dynamics a step, and no
# step rule from the loops' rates (they are inside the exact part).
#
# The tables (:func:`arm_step_tables`) follow the arm block's ``idx`` and ``par``:
# ``idx[2n] =`` where they start in ``par`` (``pb``), ``idx[2n + 1] = nnz``, then the
# transitions' row pointers (``nz + 1``) and columns (``nnz``), then the torque rows' row
# pointers (``n + 1``) and columns; ``par[pb] =`` the sub-step ``hs``, ``par[pb + 1] =``
# the sub-steps a step, then ``exp(L hs)`` and ``exp(L hs / 2)`` by their non-zero terms,
# their ``th_dot`` columns (``n`` rows of ``nz``), then the torque rows' coefficients, then
# ``K = M(0)^-1 diag(I)`` (``n x n``, row-major).

def arm_step_tables(M0: np.ndarray, idx: np.ndarray, par: np.ndarray, h: float,
                    n_sub: int) -> tuple[np.ndarray, np.ndarray]:
    """The arm block's ``(idx, par)`` with the tables of its step for sub-steps
    ``h / n_sub`` (layout above); ``M0`` the model's one mode's ``M``."""
    from scipy.linalg import expm

    n = int(par[0])
    nz = M0.shape[0]
    rows = par[ARM_PAR_HEAD + n:ARM_PAR_HEAD + n + n * nz].reshape(n, nz)
    w = idx[n:2 * n]
    # The loops' accelerations the arm's at the zero pose, M(0)^-1 diag(I) (row_i . z): the
    # arm's inertia coupling between joints (the elbow's 30 of the elevation's 128 and the
    # elbow's own 10 lbf in s^2) is then inside the exact part, and RK4 is left with the
    # change of M with the pose, gravity and the velocity terms.
    inertia = par[ARM_PAR_HEAD:ARM_PAR_HEAD + n]
    coupling = np.linalg.solve(mass_matrix(par[int(par[1]):], np.zeros(n)), np.diag(inertia))
    L = M0.copy()
    L[w] = coupling @ rows
    hs = h / n_sub
    E, E2 = expm(L * hs), expm(L * (hs / 2.0))
    nonzero = (E != 0.0) | (E2 != 0.0)
    ptr = np.zeros(nz + 1, dtype=np.int64)
    ptr[1:] = np.cumsum(nonzero.sum(axis=1))
    rr, cc = np.nonzero(nonzero)
    t_nonzero = rows != 0.0
    tptr = np.zeros(n + 1, dtype=np.int64)
    tptr[1:] = np.cumsum(t_nonzero.sum(axis=1))
    tr, tc = np.nonzero(t_nonzero)
    pb = par.shape[0]
    new_idx = np.concatenate([idx[:2 * n], [pb, cc.shape[0]], ptr, cc, tptr, tc]).astype(
        np.int64)
    new_par = np.concatenate([par, [hs, float(n_sub)], E[rr, cc], E2[rr, cc],
                              E[:, w].T.ravel(), E2[:, w].T.ravel(), rows[tr, tc],
                              coupling.ravel()])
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
def _residual(z, idx, par, tptr0, tcol0, tval0, coupling0, out):
    """``out[i] = N_i(z) = qdd_i(z) - (K s)_i``, ``s_j = row_j . z``, ``K`` the
    tables' ``M(0)^-1 diag(I)``."""
    n = int(par[0])
    q = np.empty(n)
    qd = np.empty(n)
    s = np.empty(n)
    tau = np.empty(n)
    for i in range(n):
        q[i] = z[idx[i]]
        qd[i] = z[idx[n + i]]
        acc = 0.0
        for p in range(idx[tptr0 + i], idx[tptr0 + i + 1]):
            acc += par[tval0 + p] * z[idx[tcol0 + p]]
        s[i] = acc
        tau[i] = par[ARM_PAR_HEAD + i] * acc
    qdd = forward_dynamics(par[int(par[1]):], q, qd, tau)
    for i in range(n):
        acc = qdd[i]
        for j in range(n):
            acc -= par[coupling0 + i * n + j] * s[j]
        out[i] = acc


@numba.njit(cache=True)
def _transition(idx, par, ptr0, col0, val0, z, out):
    nz = z.shape[0]
    for r in range(nz):
        acc = 0.0
        for p in range(idx[ptr0 + r], idx[ptr0 + r + 1]):
            acc += par[val0 + p] * z[idx[col0 + p]]
        out[r] = acc


@numba.njit(cache=True)
def arm_advance(z, idx, par, work):
    """One held-input step of the arm (the tables' ``n_sub`` sub-steps of integrating-factor
    RK4, above); ``work`` at least 9 rows of ``nz``."""
    n = int(par[0])
    nz = z.shape[0]
    pb = idx[2 * n]
    nnz = idx[2 * n + 1]
    ptr0 = 2 * n + 2
    col0 = ptr0 + nz + 1
    tptr0 = col0 + nnz
    tcol0 = tptr0 + n + 1
    hs = par[pb]
    n_sub = int(par[pb + 1])
    e_val, e2_val = pb + 2, pb + 2 + nnz
    ew, e2w = pb + 2 + 2 * nnz, pb + 2 + 2 * nnz + n * nz
    tval0 = e2w + n * nz
    coupling0 = tval0 + idx[tptr0 + n]  # after the torque rows' coefficients
    eu2, eu, tmp = work[0], work[1], work[2]
    k1, k2, k3, k4 = work[3], work[4], work[5], work[6]
    for _ in range(n_sub):
        _residual(z, idx, par, tptr0, tcol0, tval0, coupling0, k1)
        _transition(idx, par, ptr0, col0, e2_val, z, eu2)
        for r in range(nz):
            acc = eu2[r]
            for j in range(n):
                acc += 0.5 * hs * par[e2w + j * nz + r] * k1[j]
            tmp[r] = acc
        _residual(tmp, idx, par, tptr0, tcol0, tval0, coupling0, k2)
        for r in range(nz):
            tmp[r] = eu2[r]
        for j in range(n):
            tmp[idx[n + j]] += 0.5 * hs * k2[j]
        _residual(tmp, idx, par, tptr0, tcol0, tval0, coupling0, k3)
        _transition(idx, par, ptr0, col0, e_val, z, eu)
        for r in range(nz):
            acc = eu[r]
            for j in range(n):
                acc += hs * par[e2w + j * nz + r] * k3[j]
            tmp[r] = acc
        _residual(tmp, idx, par, tptr0, tcol0, tval0, coupling0, k4)
        for r in range(nz):
            acc = 0.0
            for j in range(n):
                acc += par[ew + j * nz + r] * k1[j] + 2.0 * par[e2w + j * nz + r] * (k2[j] + k3[j])
            z[r] = eu[r] + hs / 6.0 * acc
        for j in range(n):
            z[idx[n + j]] += hs / 6.0 * k4[j]
