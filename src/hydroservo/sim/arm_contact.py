"""A rigid surface at the arm's hand, as a contact mode of the engine (as the rig's barrier).

The surface stops the hand along one hand direction ``n`` (a force direction or a turn):
the wrist sensor's spring is the only compliance between them (as the rig's strain-gauge
bar is against its barrier), so the contact force is ``F = k_n p``, ``k_n = n^T K_s n``
the sensor's stiffness along ``n`` and ``p = n^T J (q - q0) - gap`` the penetration, with
``J`` the hand Jacobian in the hand frame at the pose ``q0``. The joints feel ``J^T n F``:
in the contact mode the joints' acceleration rows get ``- M(q0)^-1 J^T n k_n p`` (the
arm's plant block adds its own ``M(q)^-1 (tau - b)`` to them). Both the kinematics and the
mass matrix are taken at the pose: a collision moves the joints by thousandths of a
radian, the linearisation's error is of that order. On one joint (``J = R``, ``M = I``)
this is the rig's barrier contact exactly.

Two modes, free and in contact, and a guard each way (``p`` turns positive, ``F`` turns
negative), so the engine locates touch and lift-off as it does the rig's (Hermite on the
RK4 path); ``F`` is the model's output ``"F"``, the row the controller's A/D reads.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .hybrid import CONTACT, HybridModel, Mode

__all__ = ["arm_with_surface"]


def arm_with_surface(model: HybridModel, jacobian: np.ndarray, mass: np.ndarray, q0,
                     normal, stiffness: float, gap: float) -> HybridModel:
    """The arm model (:func:`~hydroservo.sim.arm_model.build_arm_model`) with a rigid
    surface at the hand.

    Parameters
    ----------
    model : HybridModel
        The arm (one free mode, no guards).
    jacobian : np.ndarray
        ``(6, n)`` the hand Jacobian in the hand frame at ``q0`` (in/rad; rad/rad).
    mass : np.ndarray
        ``(n, n)`` the arm's mass matrix at ``q0`` (lbf in s^2).
    q0 : sequence of float
        The pose, rad (the joints' ``th`` in joint order).
    normal : sequence of 6 float
        The surface's direction in the hand frame (a unit vector).
    stiffness : float
        ``k_n``, the sensor's stiffness along ``normal`` (lbf/in, or lbf in/rad).
    gap : float
        The hand's distance to the surface at ``q0`` along ``normal`` (in, or rad).

    Returns
    -------
    HybridModel
        Modes ``(free, in contact)``, output ``"F"`` appended (zero when free).
    """
    if model.M.shape[0] != 1:
        raise ValueError("arm_with_surface takes the arm's one-mode model")
    n = len(q0)
    nz = model.nz
    th = model.phys_idx[:n]
    w = model.phys_idx[n:]
    row = np.zeros(nz)  # the penetration p . z
    jn = np.asarray(normal, float) @ np.asarray(jacobian, float)
    row[th] = jn
    row[-1] = -(jn @ np.asarray(q0, float)) - gap
    accel = np.linalg.solve(np.asarray(mass, float), jn)  # M^-1 J^T n
    M = np.repeat(model.M, 2, axis=0)
    M[1][w, :] -= stiffness * np.outer(accel, row)
    C = np.concatenate([np.repeat(model.C, 2, axis=0), np.zeros((2, 1, nz))], axis=1)
    C[1, -1, :] = stiffness * row
    guards = np.stack([row, -row])[:, None, :]
    # The RK4 step rule (the plant block's par[2]) must see the contact's own rate too:
    # the sensor's spring against the arm's inertia along n.
    par = model.phys_par.copy()
    rate = float(np.sqrt(stiffness * (jn @ accel)))
    par[2] = max(par[2], rate)
    norm = float(max(np.max(np.sum(np.abs(m), axis=0)) for m in M))
    return dataclasses.replace(
        model, outputs=model.outputs + ("F",), modes=(Mode(), Mode(contact=CONTACT)), M=M,
        C=C, guards=guards, n_guards=np.ones(2, dtype=np.int64),
        guard_target=np.array([[1], [0]], dtype=np.int64),
        guard_clamp=np.full((2, 1), -1, dtype=np.int64), guard_value=np.zeros((2, 1)),
        scale=np.ones((2, nz)), M_balanced=M.copy(), norm=norm, phys_par=par,
        stiffest_rate=max(model.stiffest_rate, rate), _tables={})
