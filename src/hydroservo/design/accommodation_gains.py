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
9-state loop has its servo; here the servo is one update of delay), so the limit is not a
bound: with the servos' dynamics the contact loop's limit is lower in some directions
(the reach at the elbow at 90 deg, the lift extended) and higher in others.

:func:`sampled_contact_limits` is the loop with the servos in it, as the rig's
:func:`~hydroservo.analysis.sampled.sampled_max_stable_fg` has its servo: the coupled arm
linearised at the pose (each joint's analog servo loop,
:func:`~hydroservo.analysis.arm_linear.coupled_state_matrix`) with the sensor's spring
against the surface along ``n`` (``- M^-1 J^T n k_n n^T J dq`` in the accelerations),
the joint commands held between updates (zero-order hold, exact discretisation), the
force sampled at the update and integrated through RMRC as the computer does,
``u_k = u_{k-1} + T J^+ n (v - g F_k)``. The limit per direction is where the spectral
radius of the closed loop's transition reaches 1; :func:`sampled_contact_gains` keeps the
FG rule's margin below it. The hand's collision through the engine takes its gains and
its refusal from these; the peg in MuJoCo (its hand a lag, not the engine's servos) keeps
the static rule.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import scipy.linalg

from ..analysis.arm_linear import coupled_state_matrix, gravity_stiffness
from ..analysis.arm_stiffness import joint_static_stiffness
from ..errors import DesignError
from ..model.arm_dynamics import hand_jacobian, hand_pose, mass_matrix, pack_arm
from ..model.arm_servos import size_arm
from ..model.loops import loop_matrices
from ..model.wrist_sensor import sensor_stiffness
from .arm_gains import joint_gains
from .rules import FORCE_GAIN_MARGIN_DB

__all__ = ["HAND_DIRECTIONS", "hand_jacobian_in_hand", "arm_compliance_in_hand",
           "contact_stiffness", "stability_limit", "accommodation_gains",
           "check_gain_matrix", "check_gain_limits", "rmrc_inverse", "arm_joint_stiffness",
           "arm_accommodation", "sampled_contact_limits", "sampled_contact_gains"]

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
    check_gain_limits(G, stability_limit(k_contact, update_hz), pose,
                      "(1/(k_c T), k_c = {k})", np.asarray(k_contact, float))


def check_gain_limits(G, limit, pose: str, how: str = "", detail=None) -> None:
    """Refuse a gain matrix whose diagonal reaches a direction's stability ``limit`` (6,)
    at ``pose``; ``how`` says where the limit comes from (``{k}`` is ``detail[k]``).

    Raises
    ------
    DesignError
        Naming the pose, the direction, the gain and its stability limit.
    """
    G = np.asarray(G, float)
    limit = np.asarray(limit, float)
    for k, name in enumerate(HAND_DIRECTIONS):
        g = G[k, k]
        if not (np.isfinite(g) and g >= 0.0):
            raise DesignError(f"accommodation gain G[{name}] = {g!r} at pose {pose}: must "
                              "be a finite number >= 0 (a negative gain pushes harder)")
        if g >= limit[k]:
            raise DesignError(f"accommodation gain G[{name}] = {g:.4g} at pose {pose} "
                              f"makes contact unstable: the loop against a rigid surface "
                              f"in the {name} direction is stable below {limit[k]:.4g}"
                              + (" " + how.format(k=f"{detail[k]:.4g}") if detail is not None
                                 else " " + how if how else ""))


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


def _sampled_loop(servos, a, q, normal, stiffness: float, update_hz: float):
    """The contact loop's pieces: ``Ad, Bd j, c`` (the held servo-arm transition, the
    input direction ``J^+ n`` through it, the force row) for :func:`sampled_contact_limits`."""
    q = np.asarray(q, float)
    M = mass_matrix(a, q)
    A, _ = coupled_state_matrix(servos, M, gravity_stiffness(a, q))
    # the loops' matrices from the cache (bitwise python-control's): no import of it
    blocks = [loop_matrices(p, "servo", contact=False) for p in servos]
    offsets = np.cumsum([0] + [len(b.states) for b in blocks])
    th = [int(offsets[k]) + b.states.index("th") for k, b in enumerate(blocks)]
    thd = [int(offsets[k]) + b.states.index("th_dot") for k, b in enumerate(blocks)]
    N = A.shape[0]
    B = np.zeros((N, len(servos)))
    for k, b in enumerate(blocks):
        B[offsets[k]:offsets[k + 1], k] = np.asarray(b.B, float)[
            :, b.inputs.index("thc")]
    J = hand_jacobian_in_hand(a, q)
    jn = np.asarray(normal, float) @ J
    A[np.ix_(thd, th)] -= stiffness * np.outer(np.linalg.solve(M, jn), jn)
    c = np.zeros(N)
    c[th] = stiffness * jn
    # J^+ n: the joint rates of a unit hand rate along n (least squares at a singularity)
    jd = np.linalg.lstsq(J, np.asarray(normal, float), rcond=None)[0]
    T = 1.0 / update_hz
    big = np.zeros((N + B.shape[1], N + B.shape[1]))
    big[:N, :N] = A * T
    big[:N, N:] = B * T
    E = scipy.linalg.expm(big)
    return E[:N, :N], E[:N, N:] @ jd, c


def _radius(Ad, bj, c, gain: float, T: float) -> float:
    # State [x_k; s]: the joint commands are u0 + s J^+ n, s integrated as the computer
    # does and applied at once over the update (no computation delay).
    n = Ad.shape[0]
    X = np.zeros((n + 1, n + 1))
    X[:n, :n] = Ad - T * gain * np.outer(bj, c)
    X[:n, n] = bj
    X[n, :n] = -T * gain * c
    X[n, n] = 1.0
    return float(np.max(np.abs(np.linalg.eigvals(X))))


def sampled_contact_limits(servos, a, q, sensor_K, update_hz: float, pose: str = "",
                           hi: float = 1e3) -> np.ndarray:
    """Per hand direction (6,) the largest stable gain of the sampled contact loop with
    the joint servos' dynamics (the module's docstring), ``inf`` where the hand cannot
    move along the direction (a singular direction: no contact force to feed back). The
    search starts at ``hi`` and goes up by tens where the loop is still stable there.

    Raises
    ------
    DesignError
        When the arm's servos at the pose are unstable with no gain at all (the coupled
        arm itself, or against the surface), or a direction's loop is stable for every
        gain up to a million times ``hi``, naming the pose and the direction.
    """
    T = 1.0 / update_hz
    J = hand_jacobian_in_hand(a, q)
    top = float(np.max(np.abs(J)))
    out = np.empty(len(HAND_DIRECTIONS))
    for k, name in enumerate(HAND_DIRECTIONS):
        normal = np.eye(len(HAND_DIRECTIONS))[k]
        if np.linalg.norm(J[k]) <= 1e-9 * top:
            out[k] = math.inf
            continue
        Ad, bj, c = _sampled_loop(servos, a, q, normal, float(sensor_K[k, k]), update_hz)
        r0 = float(np.max(np.abs(np.linalg.eigvals(Ad))))  # the arm with no computer
        if r0 >= 1.0:
            raise DesignError(f"at pose {pose} the arm against a surface in the {name} "
                              f"direction is unstable with no accommodation at all "
                              f"(spectral radius {r0:.4f}): the joint servos' gains do "
                              "not hold the coupled arm there")
        lo, up = 0.0, hi
        # a loop still stable at ``hi``: search further up (x10) before giving up, and
        # never call "stable up to the search's end" a direction without a limit
        while _radius(Ad, bj, c, up, T) < 1.0:
            if up >= hi * 1e6:
                raise DesignError(f"at pose {pose} the sampled contact loop in the {name} "
                                  f"direction is stable for every gain up to {up:g}: the "
                                  "FG rule finds no limit to keep its margin from")
            lo, up = up, up * 10.0
        for _ in range(60):
            mid = 0.5 * (lo + up) if lo == 0.0 else math.sqrt(lo * up)
            if _radius(Ad, bj, c, mid, T) < 1.0:
                lo = mid
            else:
                up = mid
        out[k] = lo
    return out


def sampled_contact_gains(limits, margin_db: float = FORCE_GAIN_MARGIN_DB) -> np.ndarray:
    """The diagonal gain matrix (6, 6) by the FG rule on the sampled loop: each
    direction's limit less the margin (zero where the direction has no limit)."""
    limits = np.asarray(limits, float)
    g = np.where(np.isfinite(limits), limits / 10 ** (margin_db / 20.0), 0.0)
    return np.diag(g)
