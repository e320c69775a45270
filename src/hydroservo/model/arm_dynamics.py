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
``forward_dynamics_into(a, q, qd, tau, qdd, buf, M, b)``
    The same into given arrays, allocating nothing (the engine's step calls it four times
    an update): ``M`` by composite bodies, ``b`` by Newton-Euler, both in the world frame
    (:func:`dynamics_into`), then :func:`cholesky_into` and :func:`cholesky_solve_into`.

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

__all__ = ["BODY_SCRATCH", "JOINT_STRIDE", "pack_arm", "joint_frames", "hand_pose",
           "hand_jacobian", "mass_matrix", "bias_torques", "gravity_torques",
           "forward_dynamics", "forward_dynamics_into", "forward_dynamics_scratch",
           "dynamics_into", "kinematics_into",
           "bias_into", "mass_into", "cholesky_into", "cholesky_solve_into", "body_layout",
           "skeleton_points"]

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


# The engine's dynamics: the same model without an allocation. numba allocates every array
# from the heap (about 25 ns each, a dozen a call in the functions above), and the
# Jacobian-sum mass matrix costs n^3 / 6 products of three-vectors; the composite-body
# algorithm (CRBA) takes n^2 / 2. Both sums are the rigid-body model's, so the two agree
# to round-off (checked against pinocchio in tests/model/test_arm_dynamics.py).

#: Floats of scratch per joint that :func:`dynamics_into` needs in ``buf``: the joint's
#: origin ``o``, axis ``z``, centre of mass ``c``, ``o x z``, the Newton-Euler force ``F``
#: and moment ``N`` (3 each), its world inertia about the centre of mass (6) and mass.
BODY_SCRATCH = 25
_O, _Z, _C, _V, _F, _N, _IW, _M = 0, 3, 6, 9, 12, 15, 18, 24


@numba.njit(cache=True)
def kinematics_into(a, q, buf):
    """Each joint's frame and body in the world at ``q`` into ``buf`` (``n *
    BODY_SCRATCH`` floats: origin, axis, centre of mass, ``o x z``, the inertia about the
    centre of mass in world axes, the mass), the pass out along the chain that
    :func:`bias_into` and :func:`mass_into` read. Nothing allocated."""
    n = int(a[0])
    # Rp: the previous joint's rotation; T = Rp Rfix
    rp00, rp01, rp02, rp10, rp11, rp12, rp20, rp21, rp22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, \
        0.0, 0.0, 1.0
    op0 = op1 = op2 = 0.0
    for k in range(n):
        j = 1 + k * JOINT_STRIDE
        s = k * BODY_SCRATCH
        ux, uy, uz = a[j + _AXIS], a[j + _AXIS + 1], a[j + _AXIS + 2]
        px, py, pz = a[j + _ORIGIN], a[j + _ORIGIN + 1], a[j + _ORIGIN + 2]
        o0 = op0 + rp00 * px + rp01 * py + rp02 * pz
        o1 = op1 + rp10 * px + rp11 * py + rp12 * pz
        o2 = op2 + rp20 * px + rp21 * py + rp22 * pz
        f = j + _ROT
        if (a[f] == 1.0 and a[f + 1] == 0.0 and a[f + 2] == 0.0 and a[f + 3] == 0.0
                and a[f + 4] == 1.0 and a[f + 5] == 0.0 and a[f + 6] == 0.0
                and a[f + 7] == 0.0 and a[f + 8] == 1.0):
            # no fixed rotation (POPEYE's every joint): T = Rp, which the product gives too
            t00, t01, t02, t10, t11, t12, t20, t21, t22 = rp00, rp01, rp02, rp10, rp11, \
                rp12, rp20, rp21, rp22
        else:
            t00 = rp00 * a[f] + rp01 * a[f + 3] + rp02 * a[f + 6]
            t01 = rp00 * a[f + 1] + rp01 * a[f + 4] + rp02 * a[f + 7]
            t02 = rp00 * a[f + 2] + rp01 * a[f + 5] + rp02 * a[f + 8]
            t10 = rp10 * a[f] + rp11 * a[f + 3] + rp12 * a[f + 6]
            t11 = rp10 * a[f + 1] + rp11 * a[f + 4] + rp12 * a[f + 7]
            t12 = rp10 * a[f + 2] + rp11 * a[f + 5] + rp12 * a[f + 8]
            t20 = rp20 * a[f] + rp21 * a[f + 3] + rp22 * a[f + 6]
            t21 = rp20 * a[f + 1] + rp21 * a[f + 4] + rp22 * a[f + 7]
            t22 = rp20 * a[f + 2] + rp21 * a[f + 5] + rp22 * a[f + 8]
        cq, sq = math.cos(q[k]), math.sin(q[k])
        # R = T Q, Q the rotation about the axis. About a principal axis (POPEYE's every
        # joint: z, -y, -y, x, -y, z) Q moves two of T's columns: 12 products instead of
        # Rodrigues' 27 and 9 more for Q; the axis in the world is T's column.
        if uy == 0.0 and uz == 0.0 and abs(ux) == 1.0:
            sg = ux * sq
            r00, r10, r20 = t00, t10, t20
            r01, r11, r21 = t01 * cq + t02 * sg, t11 * cq + t12 * sg, t21 * cq + t22 * sg
            r02, r12, r22 = t02 * cq - t01 * sg, t12 * cq - t11 * sg, t22 * cq - t21 * sg
            z0, z1, z2 = ux * t00, ux * t10, ux * t20
        elif ux == 0.0 and uz == 0.0 and abs(uy) == 1.0:
            sg = uy * sq
            r00, r10, r20 = t00 * cq - t02 * sg, t10 * cq - t12 * sg, t20 * cq - t22 * sg
            r01, r11, r21 = t01, t11, t21
            r02, r12, r22 = t02 * cq + t00 * sg, t12 * cq + t10 * sg, t22 * cq + t20 * sg
            z0, z1, z2 = uy * t01, uy * t11, uy * t21
        elif ux == 0.0 and uy == 0.0 and abs(uz) == 1.0:
            sg = uz * sq
            r00, r10, r20 = t00 * cq + t01 * sg, t10 * cq + t11 * sg, t20 * cq + t21 * sg
            r01, r11, r21 = t01 * cq - t00 * sg, t11 * cq - t10 * sg, t21 * cq - t20 * sg
            r02, r12, r22 = t02, t12, t22
            z0, z1, z2 = uz * t02, uz * t12, uz * t22
        else:
            t = 1.0 - cq
            q00 = cq + ux * ux * t
            q01 = ux * uy * t - uz * sq
            q02 = ux * uz * t + uy * sq
            q10 = uy * ux * t + uz * sq
            q11 = cq + uy * uy * t
            q12 = uy * uz * t - ux * sq
            q20 = uz * ux * t - uy * sq
            q21 = uz * uy * t + ux * sq
            q22 = cq + uz * uz * t
            r00 = t00 * q00 + t01 * q10 + t02 * q20
            r01 = t00 * q01 + t01 * q11 + t02 * q21
            r02 = t00 * q02 + t01 * q12 + t02 * q22
            r10 = t10 * q00 + t11 * q10 + t12 * q20
            r11 = t10 * q01 + t11 * q11 + t12 * q21
            r12 = t10 * q02 + t11 * q12 + t12 * q22
            r20 = t20 * q00 + t21 * q10 + t22 * q20
            r21 = t20 * q01 + t21 * q11 + t22 * q21
            r22 = t20 * q02 + t21 * q12 + t22 * q22
            # the axis in the world (the rotation about it leaves it be)
            z0 = t00 * ux + t01 * uy + t02 * uz
            z1 = t10 * ux + t11 * uy + t12 * uz
            z2 = t20 * ux + t21 * uy + t22 * uz
        cx, cy, cz = a[j + _COM], a[j + _COM + 1], a[j + _COM + 2]
        c0 = o0 + r00 * cx + r01 * cy + r02 * cz
        c1 = o1 + r10 * cx + r11 * cy + r12 * cz
        c2 = o2 + r20 * cx + r21 * cy + r22 * cz
        # Iw = R Ic R' (symmetric: six terms); an isotropic body's (POPEYE's wrist, or
        # none) is Ic itself
        i = j + _INERTIA
        if (a[i + 1] == 0.0 and a[i + 2] == 0.0 and a[i + 3] == 0.0 and a[i + 5] == 0.0
                and a[i + 6] == 0.0 and a[i + 7] == 0.0 and a[i] == a[i + 4]
                and a[i] == a[i + 8]):
            ixx = iyy = izz = a[i]
            ixy = ixz = iyz = 0.0
        elif (a[i + 1] == 0.0 and a[i + 2] == 0.0 and a[i + 3] == 0.0 and a[i + 5] == 0.0
                and a[i + 6] == 0.0 and a[i + 7] == 0.0):
            # a diagonal Ic (POPEYE's links: rods along their axis): R Ic R' is the sum of
            # d_k r_k r_k' over R's columns r_k, 18 products instead of 54
            d0, d1, d2 = a[i], a[i + 4], a[i + 8]
            ixx = d0 * r00 * r00 + d1 * r01 * r01 + d2 * r02 * r02
            ixy = d0 * r00 * r10 + d1 * r01 * r11 + d2 * r02 * r12
            ixz = d0 * r00 * r20 + d1 * r01 * r21 + d2 * r02 * r22
            iyy = d0 * r10 * r10 + d1 * r11 * r11 + d2 * r12 * r12
            iyz = d0 * r10 * r20 + d1 * r11 * r21 + d2 * r12 * r22
            izz = d0 * r20 * r20 + d1 * r21 * r21 + d2 * r22 * r22
        else:
            a00 = r00 * a[i] + r01 * a[i + 3] + r02 * a[i + 6]
            a01 = r00 * a[i + 1] + r01 * a[i + 4] + r02 * a[i + 7]
            a02 = r00 * a[i + 2] + r01 * a[i + 5] + r02 * a[i + 8]
            a10 = r10 * a[i] + r11 * a[i + 3] + r12 * a[i + 6]
            a11 = r10 * a[i + 1] + r11 * a[i + 4] + r12 * a[i + 7]
            a12 = r10 * a[i + 2] + r11 * a[i + 5] + r12 * a[i + 8]
            a20 = r20 * a[i] + r21 * a[i + 3] + r22 * a[i + 6]
            a21 = r20 * a[i + 1] + r21 * a[i + 4] + r22 * a[i + 7]
            a22 = r20 * a[i + 2] + r21 * a[i + 5] + r22 * a[i + 8]
            ixx = a00 * r00 + a01 * r01 + a02 * r02
            ixy = a00 * r10 + a01 * r11 + a02 * r12
            ixz = a00 * r20 + a01 * r21 + a02 * r22
            iyy = a10 * r10 + a11 * r11 + a12 * r12
            iyz = a10 * r20 + a11 * r21 + a12 * r22
            izz = a20 * r20 + a21 * r21 + a22 * r22
        m = a[j + _MASS]
        buf[s + _O], buf[s + _O + 1], buf[s + _O + 2] = o0, o1, o2
        buf[s + _Z], buf[s + _Z + 1], buf[s + _Z + 2] = z0, z1, z2
        buf[s + _C], buf[s + _C + 1], buf[s + _C + 2] = c0, c1, c2
        v0, v1, v2 = _cross3(o0, o1, o2, z0, z1, z2)
        buf[s + _V], buf[s + _V + 1], buf[s + _V + 2] = v0, v1, v2
        buf[s + _IW], buf[s + _IW + 1], buf[s + _IW + 2] = ixx, ixy, ixz
        buf[s + _IW + 3], buf[s + _IW + 4], buf[s + _IW + 5] = iyy, iyz, izz
        buf[s + _M] = m
        rp00, rp01, rp02, rp10, rp11, rp12, rp20, rp21, rp22 = r00, r01, r02, r10, r11, \
            r12, r20, r21, r22
        op0, op1, op2 = o0, o1, o2


@numba.njit(cache=True)
def bias_into(a, qd, buf, b):
    """``b(q, qd)`` (Coriolis, centrifugal, gravity) into ``b`` from
    :func:`kinematics_into`'s ``buf`` at ``q``: Newton-Euler in the world frame at ``qdd =
    0``, out (velocities, accelerations, each body's force and moment, kept in ``buf``)
    and back (the joints' torques)."""
    n = int(a[0])
    tail = 1 + n * JOINT_STRIDE
    op0 = op1 = op2 = 0.0
    w0 = w1 = w2 = 0.0
    e0 = e1 = e2 = 0.0
    g0, g1, g2 = -a[tail + 3], -a[tail + 4], -a[tail + 5]
    for k in range(n):
        s = k * BODY_SCRATCH
        o0, o1, o2 = buf[s + _O], buf[s + _O + 1], buf[s + _O + 2]
        z0, z1, z2 = buf[s + _Z], buf[s + _Z + 1], buf[s + _Z + 2]
        c0, c1, c2 = buf[s + _C], buf[s + _C + 1], buf[s + _C + 2]
        ixx, ixy, ixz = buf[s + _IW], buf[s + _IW + 1], buf[s + _IW + 2]
        iyy, iyz, izz = buf[s + _IW + 3], buf[s + _IW + 4], buf[s + _IW + 5]
        m = buf[s + _M]
        # Newton-Euler outward, qdd = 0: the origin's acceleration (gravity in it), the
        # angular acceleration and velocity
        d0, d1, d2 = o0 - op0, o1 - op1, o2 - op2
        x0, x1, x2 = _cross3(e0, e1, e2, d0, d1, d2)
        y0, y1, y2 = _cross3(w0, w1, w2, d0, d1, d2)
        y0, y1, y2 = _cross3(w0, w1, w2, y0, y1, y2)
        g0, g1, g2 = g0 + x0 + y0, g1 + x1 + y1, g2 + x2 + y2
        zq0, zq1, zq2 = z0 * qd[k], z1 * qd[k], z2 * qd[k]
        x0, x1, x2 = _cross3(w0, w1, w2, zq0, zq1, zq2)
        e0, e1, e2 = e0 + x0, e1 + x1, e2 + x2
        w0, w1, w2 = w0 + zq0, w1 + zq1, w2 + zq2
        rr0, rr1, rr2 = c0 - o0, c1 - o1, c2 - o2
        x0, x1, x2 = _cross3(e0, e1, e2, rr0, rr1, rr2)
        y0, y1, y2 = _cross3(w0, w1, w2, rr0, rr1, rr2)
        y0, y1, y2 = _cross3(w0, w1, w2, y0, y1, y2)
        buf[s + _F] = m * (g0 + x0 + y0)
        buf[s + _F + 1] = m * (g1 + x1 + y1)
        buf[s + _F + 2] = m * (g2 + x2 + y2)
        h0 = ixx * w0 + ixy * w1 + ixz * w2
        h1 = ixy * w0 + iyy * w1 + iyz * w2
        h2 = ixz * w0 + iyz * w1 + izz * w2
        x0, x1, x2 = _cross3(w0, w1, w2, h0, h1, h2)
        buf[s + _N] = ixx * e0 + ixy * e1 + ixz * e2 + x0
        buf[s + _N + 1] = ixy * e0 + iyy * e1 + iyz * e2 + x1
        buf[s + _N + 2] = ixz * e0 + iyz * e1 + izz * e2 + x2
        op0, op1, op2 = o0, o1, o2
    f0 = f1 = f2 = 0.0
    n0 = n1 = n2 = 0.0  # the moment about the joint's origin
    for k in range(n - 1, -1, -1):
        s = k * BODY_SCRATCH
        o0, o1, o2 = buf[s + _O], buf[s + _O + 1], buf[s + _O + 2]
        if k < n - 1:
            s1 = s + BODY_SCRATCH
            x0, x1, x2 = _cross3(buf[s1 + _O] - o0, buf[s1 + _O + 1] - o1,
                                 buf[s1 + _O + 2] - o2, f0, f1, f2)
            n0, n1, n2 = n0 + x0, n1 + x1, n2 + x2
        F0, F1, F2 = buf[s + _F], buf[s + _F + 1], buf[s + _F + 2]
        x0, x1, x2 = _cross3(buf[s + _C] - o0, buf[s + _C + 1] - o1, buf[s + _C + 2] - o2,
                             F0, F1, F2)
        n0 = n0 + buf[s + _N] + x0
        n1 = n1 + buf[s + _N + 1] + x1
        n2 = n2 + buf[s + _N + 2] + x2
        f0, f1, f2 = f0 + F0, f1 + F1, f2 + F2
        b[k] = buf[s + _Z] * n0 + buf[s + _Z + 1] * n1 + buf[s + _Z + 2] * n2


@numba.njit(cache=True)
def mass_into(a, buf, M):
    """``M(q)`` into ``M`` ``(n, n)`` from :func:`kinematics_into`'s ``buf`` at ``q``: the
    composite-body algorithm in the world frame, back along the chain. The composite of
    the joints beyond (mass, first moment and inertia about the joint's origin) turning
    about joint ``k``'s axis has a momentum whose work on every joint before it is
    column ``k`` of ``M``."""
    n = int(a[0])
    # the composite body beyond the joint (mass mc, first moment h and inertia J about the
    # joint's origin: about the world origin the wrist's small inertias would be the
    # difference of terms 36 in away, and lose their digits)
    mc = 0.0
    h0 = h1 = h2 = 0.0
    jxx = jxy = jxz = jyy = jyz = jzz = 0.0
    for k in range(n - 1, -1, -1):
        s = k * BODY_SCRATCH
        o0, o1, o2 = buf[s + _O], buf[s + _O + 1], buf[s + _O + 2]
        z0, z1, z2 = buf[s + _Z], buf[s + _Z + 1], buf[s + _Z + 2]
        c0, c1, c2 = buf[s + _C], buf[s + _C + 1], buf[s + _C + 2]
        if k < n - 1:
            s1 = s + BODY_SCRATCH
            d0, d1, d2 = buf[s1 + _O] - o0, buf[s1 + _O + 1] - o1, buf[s1 + _O + 2] - o2
            # the composite moved from the next joint's origin to this one's
            hd = 2.0 * (h0 * d0 + h1 * d1 + h2 * d2) + mc * (d0 * d0 + d1 * d1 + d2 * d2)
            jxx += hd - 2.0 * h0 * d0 - mc * d0 * d0
            jyy += hd - 2.0 * h1 * d1 - mc * d1 * d1
            jzz += hd - 2.0 * h2 * d2 - mc * d2 * d2
            jxy -= h0 * d1 + d0 * h1 + mc * d0 * d1
            jxz -= h0 * d2 + d0 * h2 + mc * d0 * d2
            jyz -= h1 * d2 + d1 * h2 + mc * d1 * d2
            h0, h1, h2 = h0 + mc * d0, h1 + mc * d1, h2 + mc * d2
        rr0, rr1, rr2 = c0 - o0, c1 - o1, c2 - o2
        m = buf[s + _M]
        rr = rr0 * rr0 + rr1 * rr1 + rr2 * rr2
        jxx += buf[s + _IW] + m * (rr - rr0 * rr0)
        jxy += buf[s + _IW + 1] - m * rr0 * rr1
        jxz += buf[s + _IW + 2] - m * rr0 * rr2
        jyy += buf[s + _IW + 3] + m * (rr - rr1 * rr1)
        jyz += buf[s + _IW + 4] - m * rr1 * rr2
        jzz += buf[s + _IW + 5] + m * (rr - rr2 * rr2)
        h0, h1, h2 = h0 + m * rr0, h1 + m * rr1, h2 + m * rr2
        mc += m
        # the composite turning about joint k's axis: linear momentum p, angular momentum
        # about the joint's origin J z; about joint j's origin that plus (o_k - o_j) x p,
        # whose dot with z_j is z_j . (o_k x p) + (o_j x z_j) . p
        p0, p1, p2 = _cross3(z0, z1, z2, h0, h1, h2)
        x0, x1, x2 = _cross3(o0, o1, o2, p0, p1, p2)
        A0 = jxx * z0 + jxy * z1 + jxz * z2 + x0
        A1 = jxy * z0 + jyy * z1 + jyz * z2 + x1
        A2 = jxz * z0 + jyz * z1 + jzz * z2 + x2
        for jj in range(k + 1):
            t = jj * BODY_SCRATCH
            mjk = (buf[t + _Z] * A0 + buf[t + _Z + 1] * A1 + buf[t + _Z + 2] * A2
                   + buf[t + _V] * p0 + buf[t + _V + 1] * p1 + buf[t + _V + 2] * p2)
            M[jj, k] = mjk
            M[k, jj] = mjk


@numba.njit(cache=True)
def dynamics_into(a, q, qd, buf, M, b):
    """``M(q)`` into ``M`` ``(n, n)`` and ``b(q, qd)`` (Coriolis, centrifugal, gravity)
    into ``b`` ``(n,)``; ``buf`` at least ``n * BODY_SCRATCH`` floats. Nothing allocated:
    :func:`kinematics_into`, :func:`bias_into`, :func:`mass_into`."""
    kinematics_into(a, q, buf)
    bias_into(a, qd, buf, b)
    mass_into(a, buf, M)


@numba.njit(cache=True)
def _cholesky6_into(M):
    """:func:`cholesky_into` for ``n = 6`` (bitwise the same): with the sizes constants
    the compiler unrolls the loops, 60 ns against 100 with the factor's solve (the
    arm's step factors twice and solves three times an update)."""
    for j in range(6):
        s = M[j, j]
        for k in range(j):
            s -= M[j, k] * M[j, k]
        r = 1.0 / math.sqrt(s) if s > 0.0 else math.nan
        M[j, j] = r
        for i in range(j + 1, 6):
            s = M[i, j]
            for k in range(j):
                s -= M[i, k] * M[j, k]
            M[i, j] = s * r


@numba.njit(cache=True)
def _cholesky6_solve_into(L, rhs, out):
    """:func:`cholesky_solve_into` for ``n = 6`` (bitwise the same, unrolled)."""
    for i in range(6):
        s = rhs[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s * L[i, i]
    for i in range(5, -1, -1):
        s = out[i]
        for k in range(i + 1, 6):
            s -= L[k, i] * out[k]
        out[i] = s * L[i, i]


@numba.njit(cache=True)
def cholesky_into(M):
    """Overwrite the lower triangle of the symmetric ``M`` with its Cholesky factor ``L``,
    the diagonal holding ``1 / L_jj`` (NaN where ``M`` is not positive definite): the
    solves multiply where they would divide. Nothing allocated."""
    n = M.shape[0]
    if n == 6:
        _cholesky6_into(M)
        return
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= M[j, k] * M[j, k]
        r = 1.0 / math.sqrt(s) if s > 0.0 else math.nan
        M[j, j] = r
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= M[i, k] * M[j, k]
            M[i, j] = s * r


@numba.njit(cache=True)
def cholesky_solve_into(L, rhs, out):
    """``out = M^-1 rhs`` from :func:`cholesky_into`'s factor ``L`` (``out`` may be
    ``rhs``)."""
    n = L.shape[0]
    if n == 6:
        _cholesky6_solve_into(L, rhs, out)
        return
    for i in range(n):
        s = rhs[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s * L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s * L[i, i]


@numba.njit(cache=True)
def forward_dynamics_into(a, q, qd, tau, qdd, buf, M, b):
    """:func:`forward_dynamics` into ``qdd``, allocating nothing: ``buf``, ``M``, ``b``
    the scratch of :func:`dynamics_into` (``M`` is left holding the Cholesky factor).
    The vectors' first ``n`` entries are read and written (they may be longer)."""
    dynamics_into(a, q, qd, buf, M, b)
    cholesky_into(M)
    for i in range(int(a[0])):
        b[i] = tau[i] - b[i]
    cholesky_solve_into(M, b, qdd)


@numba.njit(cache=True)
def forward_dynamics_scratch(n):
    """The arrays :func:`forward_dynamics_into` works in, for ``n`` joints, on two
    allocations (:func:`forward_dynamics` makes about twenty, at 25 ns each): ``(buf, q,
    qd, tau, qdd, b, M)``, the vectors ``n`` long, ``buf`` ``n * BODY_SCRATCH``, ``M``
    ``(n, n)``."""
    scratch = np.empty(n * (BODY_SCRATCH + 5))
    buf = scratch[:n * BODY_SCRATCH]
    q = scratch[n * BODY_SCRATCH:n * (BODY_SCRATCH + 1)]
    qd = scratch[n * (BODY_SCRATCH + 1):n * (BODY_SCRATCH + 2)]
    tau = scratch[n * (BODY_SCRATCH + 2):n * (BODY_SCRATCH + 3)]
    qdd = scratch[n * (BODY_SCRATCH + 3):n * (BODY_SCRATCH + 4)]
    b = scratch[n * (BODY_SCRATCH + 4):]
    return buf, q, qd, tau, qdd, b, np.empty((n, n))


def skeleton_points(a, q) -> np.ndarray:
    """The arm drawn as a line: each joint's origin from the base, then the wrist point,
    ``(n + 1, 3)``, inches (what a 3-D view of the pose draws)."""
    q = np.asarray(q, float)
    _, o = joint_frames(a, q)
    _, p = hand_pose(a, q)
    return np.vstack([o, p[None, :]])
