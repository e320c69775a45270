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
           "body_layout"]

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


@numba.njit(cache=True)
def _axis_rotation(u, angle):
    """Rodrigues: the rotation by ``angle`` about the unit vector ``u``."""
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    x, y, z = u[0], u[1], u[2]
    R = np.empty((3, 3))
    R[0, 0] = c + x * x * t
    R[0, 1] = x * y * t - z * s
    R[0, 2] = x * z * t + y * s
    R[1, 0] = y * x * t + z * s
    R[1, 1] = c + y * y * t
    R[1, 2] = y * z * t - x * s
    R[2, 0] = z * x * t - y * s
    R[2, 1] = z * y * t + x * s
    R[2, 2] = c + z * z * t
    return R


@numba.njit(cache=True)
def _cross(a, b):
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


# Small products written out: numba sends ``@`` on arrays to BLAS, whose call costs more
# than a 3x3 product itself.
@numba.njit(cache=True)
def _mat_mat(A, B):
    C = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            C[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
    return C


@numba.njit(cache=True)
def _mat_vec(A, v):
    out = np.empty(3)
    for i in range(3):
        out[i] = A[i, 0] * v[0] + A[i, 1] * v[1] + A[i, 2] * v[2]
    return out


@numba.njit(cache=True)
def _packed_mat(a, start):
    """The 3x3 matrix stored row-major at ``a[start:start + 9]``."""
    M = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            M[i, j] = a[start + 3 * i + j]
    return M


@numba.njit(cache=True)
def _world_inertia(a, base, R):
    """A body's inertia about its centre of mass in world axes, ``R Ic R'``."""
    Ic = _packed_mat(a, base + _INERTIA)
    return _mat_mat(_mat_mat(R, Ic), R.T.copy())


@numba.njit(cache=True)
def joint_frames(a, q):
    """Each joint frame's world rotation ``R[k]`` and origin ``o[k]`` at the pose ``q``."""
    n = int(a[0])
    R = np.empty((n, 3, 3))
    o = np.empty((n, 3))
    Rp = np.eye(3)
    op = np.zeros(3)
    for k in range(n):
        base = 1 + k * JOINT_STRIDE
        axis = a[base + _AXIS:base + _AXIS + 3]
        origin = a[base + _ORIGIN:base + _ORIGIN + 3]
        o[k] = op + _mat_vec(Rp, origin)
        Rk = _mat_mat(_mat_mat(Rp, _packed_mat(a, base + _ROT)), _axis_rotation(axis, q[k]))
        R[k] = Rk
        Rp = Rk
        op = o[k].copy()
    return R, o


@numba.njit(cache=True)
def _world_axes_and_coms(a, R, o):
    n = int(a[0])
    z = np.empty((n, 3))
    c = np.empty((n, 3))
    for k in range(n):
        base = 1 + k * JOINT_STRIDE
        z[k] = _mat_vec(R[k], a[base + _AXIS:base + _AXIS + 3])
        c[k] = o[k] + _mat_vec(R[k], a[base + _COM:base + _COM + 3])
    return z, c


@numba.njit(cache=True)
def hand_pose(a, q):
    """The wrist-point frame in the world: rotation (3,3) and position (3,)."""
    n = int(a[0])
    R, o = joint_frames(a, q)
    tail = 1 + n * JOINT_STRIDE
    return R[n - 1].copy(), o[n - 1] + _mat_vec(R[n - 1], a[tail:tail + 3])


@numba.njit(cache=True)
def hand_jacobian(a, q):
    """The wrist point's Jacobian (6, n): rows ``[v; omega]``, world-aligned axes."""
    n = int(a[0])
    R, o = joint_frames(a, q)
    z, _ = _world_axes_and_coms(a, R, o)
    tail = 1 + n * JOINT_STRIDE
    p = o[n - 1] + _mat_vec(R[n - 1], a[tail:tail + 3])
    J = np.zeros((6, n))
    for k in range(n):
        v = _cross(z[k], p - o[k])
        for r in range(3):
            J[r, k] = v[r]
            J[3 + r, k] = z[k, r]
    return J


@numba.njit(cache=True)
def mass_matrix(a, q):
    """The joint-space mass matrix (n, n): ``sum_i m_i Jv_i' Jv_i + Jw_i' I_i Jw_i``."""
    n = int(a[0])
    R, o = joint_frames(a, q)
    z, c = _world_axes_and_coms(a, R, o)
    M = np.zeros((n, n))
    for i in range(n):
        base = 1 + i * JOINT_STRIDE
        m = a[base + _MASS]
        Iw = _world_inertia(a, base, R[i])
        Jv = np.zeros((3, i + 1))
        for j in range(i + 1):
            Jv[:, j] = _cross(z[j], c[i] - o[j])
        for j in range(i + 1):
            Iz = _mat_vec(Iw, z[j])
            for k in range(j, i + 1):
                value = m * (Jv[0, j] * Jv[0, k] + Jv[1, j] * Jv[1, k] + Jv[2, j] * Jv[2, k]) \
                    + z[k, 0] * Iz[0] + z[k, 1] * Iz[1] + z[k, 2] * Iz[2]
                M[j, k] += value
    for j in range(n):
        for k in range(j + 1, n):
            M[k, j] = M[j, k]
    return M


@numba.njit(cache=True)
def _rnea(a, q, qd, qdd, with_gravity):
    """Recursive Newton-Euler in the world frame: the torques for ``q, qd, qdd``."""
    n = int(a[0])
    R, o = joint_frames(a, q)
    z, c = _world_axes_and_coms(a, R, o)
    tail = 1 + n * JOINT_STRIDE
    w = np.zeros(3)
    wd = np.zeros(3)
    acc = np.zeros(3)  # the joint origin's acceleration; the base "accelerates" up: -gravity
    if with_gravity:
        acc = -a[tail + 3:tail + 6].copy()
    F = np.empty((n, 3))
    N = np.empty((n, 3))
    o_prev = np.zeros(3)
    for k in range(n):
        d = o[k] - o_prev
        acc = acc + _cross(wd, d) + _cross(w, _cross(w, d))
        w_new = w + z[k] * qd[k]
        wd = wd + z[k] * qdd[k] + _cross(w, z[k] * qd[k])
        w = w_new
        r = c[k] - o[k]
        ac = acc + _cross(wd, r) + _cross(w, _cross(w, r))
        base = 1 + k * JOINT_STRIDE
        Iw = _world_inertia(a, base, R[k])
        F[k] = a[base + _MASS] * ac
        N[k] = _mat_vec(Iw, wd) + _cross(w, _mat_vec(Iw, w))
        o_prev = o[k].copy()
    tau = np.empty(n)
    f = np.zeros(3)
    m = np.zeros(3)  # the moment about the current joint's origin
    for k in range(n - 1, -1, -1):
        if k < n - 1:
            m = m + _cross(o[k + 1] - o[k], f)
        m = m + N[k] + _cross(c[k] - o[k], F[k])
        f = f + F[k]
        tau[k] = z[k, 0] * m[0] + z[k, 1] * m[1] + z[k, 2] * m[2]
    return tau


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
    return _cholesky_solve(mass_matrix(a, q), tau - bias_torques(a, q, qd))
