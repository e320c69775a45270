"""Accommodation gains in hand coordinates by the rig's FG rule, per hand direction and pose.

The rig's FG rule (:func:`hydroservo.design.rules.computer_force_gain`) keeps a gain
margin of :data:`~hydroservo.design.rules.FORCE_GAIN_MARGIN_DB` below the contact loop's
stability limit. Here the contact loop of hand direction ``k`` against a rigid surface
normal to it is: the sensor reads ``f = k_c x`` (``x`` the hand's travel into the
surface), the computer integrates ``x_c += T (v - g f)``, and the joint servos bring the
hand to ``x_c`` over the next update (one update of transport). So
``x[n+1] = x[n] - g k_c T x[n-1]``: ``z^2 - z + g k_c T = 0``, stable while
``g k_c T < 1``. The contact stiffness ``k_c`` is the sensor's axis in series with the
arm's own compliance in that direction at the pose, ``C = J K_q^-1 J^T`` (the joint
servos' static stiffness and gravity's, hand frame): the pose enters through it.

What this loop leaves out (stated, not hidden): the joint servos' dynamics (the rig's
9-state loop has its servo; here the servo is one update of delay), so the limit is an
upper bound where the servo's bandwidth is below the update rate.
"""

from __future__ import annotations

import functools

import numpy as np

from ..analysis.arm_linear import gravity_stiffness
from ..analysis.arm_stiffness import joint_static_stiffness
from ..errors import DesignError
from ..model.arm_dynamics import hand_jacobian, hand_pose, pack_arm
from ..model.arm_servos import size_arm
from ..model.wrist_sensor import sensor_stiffness
from .arm_gains import joint_gains
from .rules import FORCE_GAIN_MARGIN_DB

__all__ = ["HAND_DIRECTIONS", "hand_jacobian_in_hand", "arm_compliance_in_hand",
           "contact_stiffness", "stability_limit", "accommodation_gains",
           "check_gain_matrix", "rmrc_inverse", "arm_joint_stiffness", "arm_accommodation"]

#: The hand directions (hand frame): reach, lift, sweep, then twist, turn, tilt about them.
HAND_DIRECTIONS = ("reach", "sweep", "lift", "twist", "tilt", "turn")


def hand_jacobian_in_hand(a, q) -> np.ndarray:
    """The wrist point's Jacobian (6, n) with rows in the hand frame ``[v; omega]``."""
    R, _ = hand_pose(a, np.asarray(q, float))
    J = hand_jacobian(a, np.asarray(q, float))
    return np.vstack([R.T @ J[:3], R.T @ J[3:]])


def arm_compliance_in_hand(a, q, joint_stiffness) -> np.ndarray:
    """The arm's compliance at the wrist point (6, 6), hand frame: ``J K_q^-1 J^T`` with
    ``K_q`` the joints' stiffness plus gravity's (in/lbf, rad/(lbf in))."""
    q = np.asarray(q, float)
    Kq = np.diag(np.asarray(joint_stiffness, float)) + gravity_stiffness(a, q)
    J = hand_jacobian_in_hand(a, q)
    return J @ np.linalg.solve(Kq, J.T)


def contact_stiffness(sensor_K, arm_compliance) -> np.ndarray:
    """Per hand direction (6,): the sensor's axis in series with the arm's compliance."""
    return 1.0 / (1.0 / np.diag(sensor_K) + np.diag(arm_compliance))


def stability_limit(k_contact, update_hz: float) -> np.ndarray:
    """The largest stable gain per direction, ``1 / (k_c T)`` (hand rate per force)."""
    return np.asarray(update_hz, float) / np.asarray(k_contact, float)


def accommodation_gains(k_contact, update_hz: float,
                        margin_db: float = FORCE_GAIN_MARGIN_DB) -> np.ndarray:
    """The diagonal gain matrix (6, 6) by the FG rule: each direction's limit less the
    margin (in/s per lbf on the force axes, rad/s per lbf in on the torque axes)."""
    return np.diag(stability_limit(k_contact, update_hz) / 10 ** (margin_db / 20.0))


def check_gain_matrix(G, k_contact, update_hz: float, pose: str) -> None:
    """Refuse a gain matrix whose contact loop is unstable in some direction at a pose.

    Raises
    ------
    DesignError
        Naming the pose, the direction, the gain and its stability limit.
    """
    G = np.asarray(G, float)
    limit = stability_limit(k_contact, update_hz)
    for k, name in enumerate(HAND_DIRECTIONS):
        g = G[k, k]
        if not (np.isfinite(g) and g >= 0.0):
            raise DesignError(f"accommodation gain G[{name}] = {g!r} at pose {pose}: must "
                              "be a finite number >= 0 (a negative gain pushes harder)")
        if g >= limit[k]:
            raise DesignError(f"accommodation gain G[{name}] = {g:.4g} at pose {pose} "
                              f"makes contact unstable: the loop against a rigid surface "
                              f"in the {name} direction is stable below {limit[k]:.4g} "
                              f"(1/(k_c T), k_c = {update_hz / limit[k]:.4g})")


def rmrc_inverse(J, damping: float) -> np.ndarray:
    """Hand rates to joint rates by damped least squares: ``J^T (J J^T + d^2 I)^-1``
    (the exact inverse where ``damping`` is 0 and ``J`` is square and regular)."""
    J = np.asarray(J, float)
    return J.T @ np.linalg.inv(J @ J.T + damping ** 2 * np.eye(J.shape[0]))


@functools.lru_cache(maxsize=16)
def arm_joint_stiffness(arm, p, zeta: float) -> tuple[float, ...]:
    """Each joint servo's static stiffness (lbf in/rad), its gains by the thesis's rules
    at its own inertia (:func:`hydroservo.design.arm_gains.joint_gains`); cached, since a
    sweep asks for the same arm at every case (the rules take seconds)."""
    rows = size_arm(arm, p)
    return tuple(joint_static_stiffness(joint_gains(r.params, zeta).params) for r in rows)


def arm_accommodation(arm, p, zeta: float, q, margin_db: float = FORCE_GAIN_MARGIN_DB):
    """The contact stiffness per hand direction (6,) and the FG-rule gains (6, 6) of the
    arm at pose ``q``, at the computer's update rate ``p.update_hz``."""
    a = pack_arm(arm)
    C = arm_compliance_in_hand(a, q, arm_joint_stiffness(arm, p, zeta))
    kc = contact_stiffness(sensor_stiffness(arm), C)
    return kc, accommodation_gains(kc, p.update_hz, margin_db)
