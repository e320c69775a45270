"""The arm with nonlinear joints as a plant of the engine (``PLANT_ARM_SERVO``): each joint
the rig's nonlinear servo (:mod:`hydroservo.sim.servo`: orifices between supply and return,
the spool's opening capped at the rated current, two chambers with the fluid's bulk
modulus, floored at the vapour pressure, leakage, a cross-port relief, the vane's stops),
its vane torque driving the arm's rigid-body dynamics.

It is the linear arm (:mod:`hydroservo.sim.arm_plant`) with each joint's linear
``dP`` row replaced by the rig's nonlinear plant, called as it is, per joint: the joint's
loop (valve, feedback) stays in ``M``; :func:`~hydroservo.sim.servo.servo_rhs` adds the
joint's chamber rates and takes its resisting torques (stops, friction) off the
``th_dot`` row, which holds the joint loop's own row ``(D dP - T_ext) / I_i`` first; the
torque ``tau_i = I_i`` times that row then drives ``qdd = M(q)^-1 (tau - b(q, qd))``
(:func:`~hydroservo.model.arm_dynamics.forward_dynamics_into`). The engine integrates it by
its general RK4 path (no step of its own), sub-steps by each joint's step rule
(:func:`~hydroservo.sim.servo.servo_substeps`). ``docs/popeye.md`` has the reasoning.

Layout of the block (``Plant(kind, idx, par)``): ``idx`` the joints' ``th`` indices, their
``th_dot`` indices, then each joint's :data:`~hydroservo.sim.servo.PHYSICS_STATES`
indices (5 each); ``par[0] = n``, ``par[1] =`` where the packed arm starts, ``par[2] =``
the length ``L`` of one joint's servo parameters, then the ``n`` inertias ``I_i``, the
``n`` torque rows (``nz`` each), the ``n`` joints' servo parameters (``L`` each: the
physics fields and the column of ``M`` reading the joint's ``dP``, in the arm's ``z``),
then the packed arm.
"""

from __future__ import annotations

import numba
import numpy as np

from ..model.arm_dynamics import forward_dynamics_into, forward_dynamics_scratch
from ..model.physics import PHYSICS_FIELDS
from .arm_plant import ARM_RUNAWAY_RAD
from .servo import (
    PHYSICS_STATES,
    floored_pressures,
    servo_rhs,
    servo_substeps,
    servo_violation,
)

__all__ = ["ARM_SERVO_PAR_HEAD", "arm_servo_par", "arm_servo_rhs", "arm_servo_shown",
           "arm_servo_substeps", "arm_servo_torques", "arm_servo_violation"]

#: Where the inertias start in the block's ``par`` (after ``n``, the arm's offset, ``L``).
ARM_SERVO_PAR_HEAD = 3
_NPHYS = len(PHYSICS_STATES)
_PS, _PR = PHYSICS_FIELDS.index("Ps"), PHYSICS_FIELDS.index("Pr")



def arm_servo_par(inertias: np.ndarray, torque_rows: np.ndarray, servo_pars: np.ndarray,
                  packed_arm: np.ndarray, th_idx: np.ndarray, w_idx: np.ndarray,
                  phys_idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The block's ``(idx, par)`` (layout above) from each joint's inertia, torque row
    ``(n, nz)``, servo parameters ``(n, L)`` and physics indices ``(n, 5)`` in the arm's
    ``z``."""
    n, L = servo_pars.shape
    head = np.array([n, 0.0, L])
    par = np.concatenate([head, inertias, torque_rows.ravel(), servo_pars.ravel(),
                          packed_arm])
    par[1] = ARM_SERVO_PAR_HEAD + n + torque_rows.size + servo_pars.size
    idx = np.concatenate([th_idx, w_idx, phys_idx.ravel()]).astype(np.int64)
    return idx, par


@numba.njit(cache=True, inline="always")
def _joint_accelerations(z, idx, par, out):
    """``out`` (holding ``M z``) with the joints' chamber rates added and each ``th_dot``
    row the joint's net torque over its ``I_i``: the loop's row less the stops' and the
    seal's torques (:func:`~hydroservo.sim.servo.servo_rhs`, per joint)."""
    n = int(par[0])
    L = int(par[2])
    nz = z.shape[0]
    rows = ARM_SERVO_PAR_HEAD + n
    servos = rows + n * nz
    for i in range(n):
        acc = 0.0
        base = rows + i * nz
        for c in range(nz):
            acc += par[base + c] * z[c]
        out[idx[n + i]] = acc
        servo_rhs(z, idx[2 * n + _NPHYS * i:2 * n + _NPHYS * (i + 1)],
                  par[servos + L * i:servos + L * (i + 1)], out)


@numba.njit(cache=True)
def arm_servo_rhs(z, idx, par, out):
    """Add the arm with its nonlinear joints to ``out`` (which holds ``M z``, zero in the
    ``th_dot``, ``dP`` and ``P_mean`` rows)."""
    n = int(par[0])
    _joint_accelerations(z, idx, par, out)
    # the dynamics on two allocations, not forward_dynamics's twenty (25 ns each, four
    # times an RK4 step)
    buf, q, qd, tau, qdd, b, M = forward_dynamics_scratch(n)
    for i in range(n):
        q[i] = z[idx[i]]
        qd[i] = z[idx[n + i]]
        tau[i] = par[ARM_SERVO_PAR_HEAD + i] * out[idx[n + i]]
    forward_dynamics_into(par[int(par[1]):], q, qd, tau, qdd, buf, M, b)
    for i in range(n):
        out[idx[n + i]] = qdd[i]


@numba.njit(cache=True)
def arm_servo_torques(z, idx, par):
    """The joints' net torques at ``z``, lbf in: the vane's ``D dP`` (the floored load
    pressure) and whatever the loop's row holds, less the stops' and the seal's."""
    n = int(par[0])
    out = np.zeros(z.shape[0])
    _joint_accelerations(z, idx, par, out)
    tau = np.empty(n)
    for i in range(n):
        tau[i] = par[ARM_SERVO_PAR_HEAD + i] * out[idx[n + i]]
    return tau


@numba.njit(cache=True)
def arm_servo_substeps(z, idx, par, h):
    """RK4 sub-steps of a held-input step ``h``: the most any joint's step rule asks
    (:func:`~hydroservo.sim.servo.servo_substeps`)."""
    n = int(par[0])
    L = int(par[2])
    servos = ARM_SERVO_PAR_HEAD + n + n * z.shape[0]
    most = 1
    for i in range(n):
        most = max(most, servo_substeps(z, idx[2 * n + _NPHYS * i:2 * n + _NPHYS * (i + 1)],
                                        par[servos + L * i:servos + L * (i + 1)], h))
    return most


@numba.njit(cache=True)
def arm_servo_violation(z, idx, par):
    """0 while physical, else the first joint's :func:`~hydroservo.sim.servo.servo_violation`
    code (a vane past its stop), or 1 for a joint angle past :data:`ARM_RUNAWAY_RAD`."""
    n = int(par[0])
    L = int(par[2])
    servos = ARM_SERVO_PAR_HEAD + n + n * z.shape[0]
    for i in range(n):
        if not abs(z[idx[i]]) < ARM_RUNAWAY_RAD:
            return 1
        code = servo_violation(z, idx[2 * n + _NPHYS * i:2 * n + _NPHYS * (i + 1)],
                               par[servos + L * i:servos + L * (i + 1)])
        if code:
            return code
    return 0


@numba.njit(cache=True)
def arm_servo_shown(z, idx, par, out):
    """Whether a chamber of some joint is below its vapour floor; if so ``out`` is ``z``
    with every joint's ``dP`` and ``P_mean`` at the floored pressures (as the rig's
    :func:`~hydroservo.sim.servo.physical_state`), else ``out`` is left alone."""
    n = int(par[0])
    L = int(par[2])
    servos = ARM_SERVO_PAR_HEAD + n + n * z.shape[0]
    shown = False
    for i in range(n):
        jidx = idx[2 * n + _NPHYS * i:2 * n + _NPHYS * (i + 1)]
        jpar = par[servos + L * i:servos + L * (i + 1)]
        p1, p2 = floored_pressures(z, jidx, jpar)
        dP = p1 - p2
        mean = 0.5 * (p1 + p2) - 0.5 * (jpar[_PS] + jpar[_PR])
        if dP == z[jidx[2]] and mean == z[jidx[4]]:
            continue
        if not shown:
            for c in range(z.shape[0]):
                out[c] = z[c]
            shown = True
        out[jidx[2]] = dP
        out[jidx[4]] = mean
    return shown
