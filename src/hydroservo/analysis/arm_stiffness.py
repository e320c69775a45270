"""The arm's stiffness at the wrist point from its joint servos, static and dynamic, and
its droop under gravity (a linear analysis about a still pose).

A joint servo's stiffness is the torque per radian it resists with: from its closed loop
(:func:`hydroservo.model.loops.servo_loop`), the load torque ``T = R F_load`` to the angle
``th``. Static (s = 0, the position loop against the leakage): ``D RL KS PG`` with no
pressure feedback. Dynamic: the oil column ``2 D^2 / C``, the spring the trapped fluid is
before the valve acts, and the smallest ``|T / th|(jw)`` over frequency (the compliance
peak). With integral action on the position error (gain ``w_i`` on the error's integral
added to the command, as a software loop would) the static stiffness is unbounded: no
steady load moves the joint.

At the wrist point, with ``K_q = diag(k_joint) + K_g`` (the gravity stiffness) and ``Jv``
the wrist point's translational Jacobian, the compliance is ``Jv K_q^-1 Jv'`` and the
stiffness in a direction its inverse's diagonal; the droop is ``Jv K_q^-1 g(q0)`` down.
"""

from __future__ import annotations

import numpy as np

from ..model.arm_dynamics import gravity_torques, hand_jacobian
from ..model.loops import loop_matrices
from ..params import ParameterSet
from .arm_linear import gravity_stiffness

__all__ = ["joint_static_stiffness", "oil_column_stiffness", "joint_dynamic_stiffness",
           "integral_stiffness", "hand_compliance", "hand_stiffness", "gravity_droop"]


def _load_to_angle(p: ParameterSet, integral_rad_s: float = 0.0):
    """The servo loop's matrices from the load torque to the angle; with an integrator of
    the position error into the command when ``integral_rad_s > 0``."""
    sys = loop_matrices(p, "servo", contact=False)  # from the cache: bitwise control's
    A, B, C = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C))
    b = B[:, sys.inputs.index("F_load")] / p.R  # per lbf in of torque
    c = C[sys.outputs.index("th")]
    if integral_rad_s > 0.0:
        b_thc = B[:, sys.inputs.index("thc")]
        n = A.shape[0]
        Aa = np.zeros((n + 1, n + 1))
        Aa[:n, :n] = A
        Aa[:n, n] = integral_rad_s * b_thc  # thc = w_i * integral of (0 - th)
        Aa[n, :n] = -c
        return Aa, np.append(b, 0.0), np.append(c, 0.0)
    return A, b, c


def joint_static_stiffness(p: ParameterSet) -> float:
    """The closed servo's static stiffness, lbf in/rad: ``-T / th`` at s = 0."""
    A, b, c = _load_to_angle(p)
    return float(-1.0 / (c @ np.linalg.solve(-A, b)))


def oil_column_stiffness(p: ParameterSet) -> float:
    """The trapped fluid's spring, ``2 D^2 / C`` (= ``I wH^2``), lbf in/rad."""
    return 2.0 * p.D**2 / p.C


def joint_dynamic_stiffness(p: ParameterSet, f_hz: np.ndarray,
                            integral_rad_s: float = 0.0) -> np.ndarray:
    """``|T / th|(j 2 pi f)`` of the closed servo, lbf in/rad, at each frequency."""
    A, b, c = _load_to_angle(p, integral_rad_s)
    n = A.shape[0]
    out = np.empty(len(f_hz))
    for k, f in enumerate(np.asarray(f_hz, float)):
        g = c @ np.linalg.solve(2j * np.pi * f * np.eye(n) - A, b)
        out[k] = 1.0 / abs(g)
    return out


def integral_stiffness(p: ParameterSet, integral_rad_s: float) -> float:
    """The static stiffness with integral action: the DC gain from load to angle, whose
    inverse is infinite when the integrator holds (returned as ``inf``)."""
    A, b, c = _load_to_angle(p, integral_rad_s)
    g = c @ np.linalg.solve(-A, b)
    without = 1.0 / joint_static_stiffness(p)
    return float("inf") if abs(g) <= 1e-12 * abs(without) else float(-1.0 / g)


def hand_compliance(a: np.ndarray, q0, joint_stiffness) -> np.ndarray:
    """The wrist point's translational compliance (3, 3), in/lbf."""
    q0 = np.asarray(q0, float)
    Kq = np.diag(np.asarray(joint_stiffness, float)) + gravity_stiffness(a, q0)
    Jv = hand_jacobian(a, q0)[:3]
    return Jv @ np.linalg.solve(Kq, Jv.T)


def hand_stiffness(a: np.ndarray, q0, joint_stiffness) -> np.ndarray:
    """The wrist point's stiffness along base x, y, z, lbf/in: ``1 / compliance_ii``
    (``inf`` along a direction the joints cannot move the wrist point: a singularity)."""
    Cx = hand_compliance(a, q0, joint_stiffness)
    d = np.diag(Cx)
    scale = np.max(np.abs(d)) or 1.0
    return np.where(np.abs(d) <= 1e-12 * scale, np.inf, 1.0 / np.where(d == 0, 1.0, d))


def gravity_droop(a: np.ndarray, q0, joint_stiffness) -> float:
    """How far the wrist point sags under the arm's own weight, in (positive down)."""
    q0 = np.asarray(q0, float)
    Kq = np.diag(np.asarray(joint_stiffness, float)) + gravity_stiffness(a, q0)
    dq = -np.linalg.solve(Kq, gravity_torques(a, q0))
    return float(-(hand_jacobian(a, q0)[:3] @ dq)[2])
