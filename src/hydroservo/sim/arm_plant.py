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
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np

from ..errors import SettingError
from ..model.arm_dynamics import forward_dynamics

__all__ = ["ARM_PAR_HEAD", "ARM_RATE_STEP", "ARM_RUNAWAY_RAD", "arm_joint_torques",
           "arm_layout", "arm_rhs", "arm_substeps", "arm_violation"]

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
