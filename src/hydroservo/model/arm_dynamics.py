"""The arm's kinematics and rigid-body dynamics, compiled for the engine's hot loop.

pinocchio (:mod:`.arm_pinocchio`) is the oracle; it cannot be called from a numba loop, so
these are our own, written for a serial chain of revolute joints and checked against it to
round-off over random poses (``tests/model/test_arm_dynamics.py``). Everything works on one
flat float array packed from an :class:`~hydroservo.arm.ArmDescription` by
:func:`pack_arm`; nothing else reads the description.

Signatures (``a`` the packed array, ``q``, ``qd``, ``tau`` float64 arrays of length
``n = int(a[0])``, all results new float64 arrays; world frame: base z up, gravity in ``a``):

``pack_arm(arm, load_kg=0.0) -> a``
    Not compiled: the one packing function (layout below).
``joint_frames(a, q) -> (R (n,3,3), o (n,3))``
    Each joint frame's rotation and origin in the world.
``hand_pose(a, q) -> (R (3,3), p (3,))``
    The wrist-point frame (forward kinematics).
``hand_jacobian(a, q) -> J (6,n)``
    Rows ``[v; omega]`` of the wrist point in world-aligned axes (pinocchio's
    ``LOCAL_WORLD_ALIGNED``).
``mass_matrix(a, q) -> M (n,n)``
``bias_torques(a, q, qd) -> b (n,)``
    Coriolis, centrifugal and gravity torques: ``M qdd + b = tau``.
``gravity_torques(a, q) -> g (n,)``
``forward_dynamics(a, q, qd, tau) -> qdd (n,)``
    ``M^-1 (tau - b)`` by a Cholesky factorisation.

Layout of ``a``: ``a[0] = n``; then per joint ``JOINT_STRIDE`` floats at ``1 + k *
JOINT_STRIDE``: axis (3, in the joint frame), origin in the parent joint's frame (3), fixed
rotation from the parent frame (9, row-major), body mass (1, lbf s^2/in), centre of mass
in the joint frame (3), inertia about the centre of mass in the joint frame (9); then the
tool (wrist-point) offset in the last joint's frame (3) and gravity (3, in/s^2).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..arm import G_IN_S2, JOINT_AXES, LB_PER_KG, ArmDescription

__all__ = ["JOINT_STRIDE", "pack_arm", "joint_frames", "hand_pose", "hand_jacobian",
           "mass_matrix", "bias_torques", "gravity_torques", "forward_dynamics",
           "body_layout", "skeleton_points"]

#: Floats per joint in the packed array.
JOINT_STRIDE = 28
_AXIS, _ORIGIN, _ROT, _MASS, _COM, _INERTIA = 0, 3, 6, 15, 16, 19


def body_layout(arm: ArmDescription, load_kg: float = 0.0):
    """Each joint's placement and body, from the description: the one reading of it.

    Returns
    -------
    list of dict
        Per joint: ``axis``, ``origin`` (in the parent joint's frame, in), ``mass``
        (lbf s^2/in), ``com`` (in), ``inertia`` (3x3 about the centre of mass, lbf in
        s^2), all in the joint's frame; and the tool offset (the wrist point in the last
        joint's frame).
    """
    L2, L3 = arm.upper_arm_in, arm.forearm_in
    g = G_IN_S2

    def rod(mass_lb, length, com_frac):
        m = mass_lb / g
        k_t = arm.link_gyration * length
        k_a = arm.link_axial_gyration_in
        return m, np.array([com_frac * length, 0.0, 0.0]), m * np.diag([k_a**2, k_t**2, k_t**2])

    def ball(mass_lb):
        m = mass_lb / g
        return m, np.zeros(3), m * arm.wrist_gyration_in**2 * np.eye(3)

    bodies = [(0.0, np.zeros(3), np.zeros((3, 3))),  # the azimuth link: shoulder actuators
              rod(arm.upper_arm_lb, L2, arm.upper_arm_com),
              rod(arm.forearm_lb, L3, arm.forearm_com),
              ball(arm.wrist_lb / 3.0), ball(arm.wrist_lb / 3.0), ball(arm.wrist_lb / 3.0)]
    # The load: a point mass at the wrist point, carried by the last link.
    m6, c6, I6 = bodies[5]
    bodies[5] = (m6 + load_kg * LB_PER_KG / g, c6, I6)
    origins = [np.zeros(3), np.zeros(3), np.array([L2, 0.0, 0.0]), np.array([L3, 0.0, 0.0]),
               np.zeros(3), np.zeros(3)]
    joints = [{"axis": np.array(JOINT_AXES[k]), "origin": origins[k], "rotation": np.eye(3),
               "mass": bodies[k][0], "com": bodies[k][1], "inertia": bodies[k][2]}
              for k in range(6)]
    return joints, np.zeros(3)


def pack_arm(arm: ArmDescription, load_kg: float = 0.0) -> np.ndarray:
    """The flat float64 array the compiled functions read (layout: the module docstring).

    Parameters
    ----------
    arm : ArmDescription
    load_kg : float
        A point load at the wrist point, kg.
    """
    joints, tool = body_layout(arm, load_kg)
    n = len(joints)
    out = np.zeros(1 + n * JOINT_STRIDE + 6)
    out[0] = n
    for k, j in enumerate(joints):
        base = 1 + k * JOINT_STRIDE
        out[base + _AXIS:base + _AXIS + 3] = j["axis"]
        out[base + _ORIGIN:base + _ORIGIN + 3] = j["origin"]
        out[base + _ROT:base + _ROT + 9] = j["rotation"].ravel()
        out[base + _MASS] = j["mass"]
        out[base + _COM:base + _COM + 3] = j["com"]
        out[base + _INERTIA:base + _INERTIA + 9] = j["inertia"].ravel()
    tail = 1 + n * JOINT_STRIDE
    out[tail:tail + 3] = tool
    out[tail + 3:tail + 6] = (0.0, 0.0, -G_IN_S2)
    return out


# The compiled core: every product written out on scalars and every array allocated once
# per call (numba sends ``@`` to BLAS and allocates each small temporary, and either costs
# more than a 3x3 product itself: the engine calls these at every update).


@numba.njit(cache=True)
def _kinematics(a, q):
    """Per joint, in the world: rotation R, origin o, axis z, centre of mass c, inertia
    about the centre of mass Iw (world axes), mass m."""
    n = int(a[0])
    R = np.empty((n, 3, 3))
    o = np.empty((n, 3))
    z = np.empty((n, 3))
    c = np.empty((n, 3))
    Iw = np.empty((n, 3, 3))
    m = np.empty(n)
    Rp = np.eye(3)
    T = np.empty((3, 3))
    Q = np.empty((3, 3))
    op0 = op1 = op2 = 0.0
    for k in range(n):
        b = 1 + k * JOINT_STRIDE
        ux, uy, uz = a[b + _AXIS], a[b + _AXIS + 1], a[b + _AXIS + 2]
        px, py, pz = a[b + _ORIGIN], a[b + _ORIGIN + 1], a[b + _ORIGIN + 2]
        o[k, 0] = op0 + Rp[0, 0] * px + Rp[0, 1] * py + Rp[0, 2] * pz
        o[k, 1] = op1 + Rp[1, 0] * px + Rp[1, 1] * py + Rp[1, 2] * pz
        o[k, 2] = op2 + Rp[2, 0] * px + Rp[2, 1] * py + Rp[2, 2] * pz
        # T = Rp Rfix
        for i in range(3):
            for j in range(3):
                T[i, j] = (Rp[i, 0] * a[b + _ROT + j] + Rp[i, 1] * a[b + _ROT + 3 + j]
                           + Rp[i, 2] * a[b + _ROT + 6 + j])
        # Q = the rotation about the axis (Rodrigues)
        cq, sq = math.cos(q[k]), math.sin(q[k])
        t = 1.0 - cq
        Q[0, 0] = cq + ux * ux * t
        Q[0, 1] = ux * uy * t - uz * sq
        Q[0, 2] = ux * uz * t + uy * sq
        Q[1, 0] = uy * ux * t + uz * sq
        Q[1, 1] = cq + uy * uy * t
        Q[1, 2] = uy * uz * t - ux * sq
        Q[2, 0] = uz * ux * t - uy * sq
        Q[2, 1] = uz * uy * t + ux * sq
        Q[2, 2] = cq + uz * uz * t
        for i in range(3):
            for j in range(3):
                R[k, i, j] = T[i, 0] * Q[0, j] + T[i, 1] * Q[1, j] + T[i, 2] * Q[2, j]
        cx, cy, cz = a[b + _COM], a[b + _COM + 1], a[b + _COM + 2]
        for i in range(3):
            z[k, i] = R[k, i, 0] * ux + R[k, i, 1] * uy + R[k, i, 2] * uz
            c[k, i] = o[k, i] + R[k, i, 0] * cx + R[k, i, 1] * cy + R[k, i, 2] * cz
        # Iw = R Ic R'
        for i in range(3):
            for j in range(3):
                T[i, j] = (R[k, i, 0] * a[b + _INERTIA + j] + R[k, i, 1] * a[b + _INERTIA + 3 + j]
                           + R[k, i, 2] * a[b + _INERTIA + 6 + j])
        for i in range(3):
            for j in range(3):
                Iw[k, i, j] = T[i, 0] * R[k, j, 0] + T[i, 1] * R[k, j, 1] + T[i, 2] * R[k, j, 2]
        m[k] = a[b + _MASS]
        for i in range(3):
            for j in range(3):
                Rp[i, j] = R[k, i, j]
        op0, op1, op2 = o[k, 0], o[k, 1], o[k, 2]
    return R, o, z, c, Iw, m


@numba.njit(cache=True)
def joint_frames(a, q):
    """Each joint frame's world rotation ``R[k]`` and origin ``o[k]`` at the pose ``q``."""
    R, o, _, _, _, _ = _kinematics(a, q)
    return R, o


@numba.njit(cache=True)
def _tool_point(a, R, o):
    n = int(a[0])
    t = 1 + n * JOINT_STRIDE
    p = np.empty(3)
    for i in range(3):
        p[i] = o[n - 1, i] + R[n - 1, i, 0] * a[t] + R[n - 1, i, 1] * a[t + 1] \
            + R[n - 1, i, 2] * a[t + 2]
    return p


@numba.njit(cache=True)
def hand_pose(a, q):
    """The wrist-point frame in the world: rotation (3,3) and position (3,)."""
    n = int(a[0])
    R, o, _, _, _, _ = _kinematics(a, q)
    return R[n - 1].copy(), _tool_point(a, R, o)


@numba.njit(cache=True)
def hand_jacobian(a, q):
    """The wrist point's Jacobian (6, n): rows ``[v; omega]``, world-aligned axes."""
    n = int(a[0])
    R, o, z, _, _, _ = _kinematics(a, q)
    p = _tool_point(a, R, o)
    J = np.zeros((6, n))
    for k in range(n):
        dx, dy, dz = p[0] - o[k, 0], p[1] - o[k, 1], p[2] - o[k, 2]
        J[0, k] = z[k, 1] * dz - z[k, 2] * dy
        J[1, k] = z[k, 2] * dx - z[k, 0] * dz
        J[2, k] = z[k, 0] * dy - z[k, 1] * dx
        J[3, k] = z[k, 0]
        J[4, k] = z[k, 1]
        J[5, k] = z[k, 2]
    return J


@numba.njit(cache=True)
def _mass_from(o, z, c, Iw, m):
    """``sum_i m_i Jv_i' Jv_i + Jw_i' I_i Jw_i`` from the world kinematics."""
    n = m.shape[0]
    M = np.zeros((n, n))
    Jv = np.empty((n, 3))
    for i in range(n):
        for j in range(i + 1):
            dx, dy, dz = c[i, 0] - o[j, 0], c[i, 1] - o[j, 1], c[i, 2] - o[j, 2]
            Jv[j, 0] = z[j, 1] * dz - z[j, 2] * dy
            Jv[j, 1] = z[j, 2] * dx - z[j, 0] * dz
            Jv[j, 2] = z[j, 0] * dy - z[j, 1] * dx
        for j in range(i + 1):
            I0 = Iw[i, 0, 0] * z[j, 0] + Iw[i, 0, 1] * z[j, 1] + Iw[i, 0, 2] * z[j, 2]
            I1 = Iw[i, 1, 0] * z[j, 0] + Iw[i, 1, 1] * z[j, 1] + Iw[i, 1, 2] * z[j, 2]
            I2 = Iw[i, 2, 0] * z[j, 0] + Iw[i, 2, 1] * z[j, 1] + Iw[i, 2, 2] * z[j, 2]
            for k in range(j, i + 1):
                M[j, k] += m[i] * (Jv[j, 0] * Jv[k, 0] + Jv[j, 1] * Jv[k, 1]
                                   + Jv[j, 2] * Jv[k, 2]) \
                    + z[k, 0] * I0 + z[k, 1] * I1 + z[k, 2] * I2
    for j in range(n):
        for k in range(j + 1, n):
            M[k, j] = M[j, k]
    return M


@numba.njit(cache=True)
def mass_matrix(a, q):
    """The joint-space mass matrix (n, n): ``sum_i m_i Jv_i' Jv_i + Jw_i' I_i Jw_i``."""
    _, o, z, c, Iw, m = _kinematics(a, q)
    return _mass_from(o, z, c, Iw, m)


@numba.njit(cache=True)
def _cross3(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@numba.njit(cache=True)
def _rnea_from(a, o, z, c, Iw, m, qd, qdd, with_gravity):
    """Recursive Newton-Euler in the world frame: the torques for ``qd, qdd``."""
    n = m.shape[0]
    tail = 1 + n * JOINT_STRIDE
    w0 = w1 = w2 = 0.0
    e0 = e1 = e2 = 0.0  # the angular acceleration
    # The joint origin's acceleration; the base "accelerates" up: minus gravity.
    g0 = g1 = g2 = 0.0
    if with_gravity:
        g0, g1, g2 = -a[tail + 3], -a[tail + 4], -a[tail + 5]
    F = np.empty((n, 3))
    N = np.empty((n, 3))
    p0 = p1 = p2 = 0.0
    for k in range(n):
        d0, d1, d2 = o[k, 0] - p0, o[k, 1] - p1, o[k, 2] - p2
        x0, x1, x2 = _cross3(e0, e1, e2, d0, d1, d2)
        y0, y1, y2 = _cross3(w0, w1, w2, d0, d1, d2)
        y0, y1, y2 = _cross3(w0, w1, w2, y0, y1, y2)
        g0, g1, g2 = g0 + x0 + y0, g1 + x1 + y1, g2 + x2 + y2
        zq0, zq1, zq2 = z[k, 0] * qd[k], z[k, 1] * qd[k], z[k, 2] * qd[k]
        x0, x1, x2 = _cross3(w0, w1, w2, zq0, zq1, zq2)
        e0 = e0 + z[k, 0] * qdd[k] + x0
        e1 = e1 + z[k, 1] * qdd[k] + x1
        e2 = e2 + z[k, 2] * qdd[k] + x2
        w0, w1, w2 = w0 + zq0, w1 + zq1, w2 + zq2
        r0, r1, r2 = c[k, 0] - o[k, 0], c[k, 1] - o[k, 1], c[k, 2] - o[k, 2]
        x0, x1, x2 = _cross3(e0, e1, e2, r0, r1, r2)
        y0, y1, y2 = _cross3(w0, w1, w2, r0, r1, r2)
        y0, y1, y2 = _cross3(w0, w1, w2, y0, y1, y2)
        F[k, 0] = m[k] * (g0 + x0 + y0)
        F[k, 1] = m[k] * (g1 + x1 + y1)
        F[k, 2] = m[k] * (g2 + x2 + y2)
        Iw0 = Iw[k, 0, 0] * w0 + Iw[k, 0, 1] * w1 + Iw[k, 0, 2] * w2
        Iw1 = Iw[k, 1, 0] * w0 + Iw[k, 1, 1] * w1 + Iw[k, 1, 2] * w2
        Iw2 = Iw[k, 2, 0] * w0 + Iw[k, 2, 1] * w1 + Iw[k, 2, 2] * w2
        x0, x1, x2 = _cross3(w0, w1, w2, Iw0, Iw1, Iw2)
        N[k, 0] = Iw[k, 0, 0] * e0 + Iw[k, 0, 1] * e1 + Iw[k, 0, 2] * e2 + x0
        N[k, 1] = Iw[k, 1, 0] * e0 + Iw[k, 1, 1] * e1 + Iw[k, 1, 2] * e2 + x1
        N[k, 2] = Iw[k, 2, 0] * e0 + Iw[k, 2, 1] * e1 + Iw[k, 2, 2] * e2 + x2
        p0, p1, p2 = o[k, 0], o[k, 1], o[k, 2]
    tau = np.empty(n)
    f0 = f1 = f2 = 0.0
    n0 = n1 = n2 = 0.0  # the moment about the current joint's origin
    for k in range(n - 1, -1, -1):
        if k < n - 1:
            x0, x1, x2 = _cross3(o[k + 1, 0] - o[k, 0], o[k + 1, 1] - o[k, 1],
                                 o[k + 1, 2] - o[k, 2], f0, f1, f2)
            n0, n1, n2 = n0 + x0, n1 + x1, n2 + x2
        x0, x1, x2 = _cross3(c[k, 0] - o[k, 0], c[k, 1] - o[k, 1], c[k, 2] - o[k, 2],
                             F[k, 0], F[k, 1], F[k, 2])
        n0, n1, n2 = n0 + N[k, 0] + x0, n1 + N[k, 1] + x1, n2 + N[k, 2] + x2
        f0, f1, f2 = f0 + F[k, 0], f1 + F[k, 1], f2 + F[k, 2]
        tau[k] = z[k, 0] * n0 + z[k, 1] * n1 + z[k, 2] * n2
    return tau


@numba.njit(cache=True)
def _rnea(a, q, qd, qdd, with_gravity):
    _, o, z, c, Iw, m = _kinematics(a, q)
    return _rnea_from(a, o, z, c, Iw, m, qd, qdd, with_gravity)


@numba.njit(cache=True)
def bias_torques(a, q, qd):
    """Coriolis, centrifugal and gravity torques ``b(q, qd)``: ``M qdd + b = tau``."""
    return _rnea(a, q, qd, np.zeros(q.shape[0]), True)


@numba.njit(cache=True)
def gravity_torques(a, q):
    """The torques that hold the arm still at ``q`` against gravity."""
    zero = np.zeros(q.shape[0])
    return _rnea(a, q, zero, zero, True)


@numba.njit(cache=True)
def _cholesky_solve(M, rhs):
    """``M^-1 rhs`` for a symmetric positive definite ``M`` (its Cholesky factor)."""
    n = M.shape[0]
    L = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                L[i, i] = math.sqrt(s) if s > 0.0 else math.nan
            else:
                L[i, j] = s / L[j, j]
    y = np.empty(n)
    for i in range(n):
        s = rhs[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    return x


@numba.njit(cache=True)
def forward_dynamics(a, q, qd, tau):
    """Joint accelerations ``qdd = M(q)^-1 (tau - b(q, qd))`` (NaN if M is not positive
    definite, which a physical arm's never is)."""
    _, o, z, c, Iw, m = _kinematics(a, q)
    b = _rnea_from(a, o, z, c, Iw, m, qd, np.zeros(q.shape[0]), True)
    return _cholesky_solve(_mass_from(o, z, c, Iw, m), tau - b)


def skeleton_points(a, q) -> np.ndarray:
    """The arm drawn as a line: each joint's origin from the base, then the wrist point,
    ``(n + 1, 3)``, inches (what a 3-D view of the pose draws)."""
    q = np.asarray(q, float)
    _, o = joint_frames(a, q)
    _, p = hand_pose(a, q)
    return np.vstack([o, p[None, :]])
