"""The hand's small-signal response per hand direction: the linearised coupled arm
(:mod:`hydroservo.analysis.arm_linear`) driven through the inverse Jacobian.

A small hand command ``dx_c`` in hand direction ``k`` (hand frame, ``e_k``) becomes the
joints' commands ``dthc = J^-1 e_k dx_c`` (``J`` the wrist point's Jacobian in the hand
frame, rows ``[v; omega]``; where ``J`` is singular, its pseudo-inverse: the least joint
motion that moves the hand in ``e_k`` alone, where one does); the hand answers ``dx =
e_k^T J dth``. The transfer ``dx / dx_c`` is the coupled arm's ``e_k^T J C_th (sI - A)^-1
B_thc J^-1 e_k`` with ``A`` the coupled state matrix and ``B_thc`` each joint's own
command input. Its -3 dB bandwidth (from its DC gain) and the first frequency at which
its phase reaches -90 deg are read off a frequency grid (python-control's
``frequency_response``), interpolated on log frequency. With ``M`` diagonal, no gravity
and ``J`` the identity, direction ``k`` is joint ``k``'s own closed loop (a test). A
direction the pose cannot move the hand in alone (``e_k`` outside ``J``'s range: the
extended arm's reach) is reported as such (:func:`singular_directions`), never given a
number.

What limits a direction (:func:`limiting_mode`): the transfer is a sum over the coupled
arm's modes, ``sum_m r_m / (s - p_m)``; the mode whose term is the largest at the
direction's bandwidth frequency dominates the roll-off there, and the joint whose angle
carries most of that mode's eigenvector (the ``th`` states, all in rad) is the joint
that limits the direction; the mode's natural frequency ``|p_m|`` is its resonance.
"""

from __future__ import annotations

import numpy as np

from ..lazy import lazy_import
from ..model.loops import servo_loop
from ..params import ParameterSet
from .arm_linear import coupled_state_matrix

ct = lazy_import("control")

__all__ = ["SINGULAR_RATIO", "coupled_command_matrices", "hand_direction_system",
           "frequency_grid_hz", "bandwidth_and_phase90", "joint_closed_loop",
           "singular_directions", "direction_joint_shares", "limiting_mode", "magnitude_db"]

#: A hand direction counts as singular when the pseudo-inverse's joint motion misses it by
#: more than this fraction (``|J J^+ e_k - e_k|``).
SINGULAR_RATIO = 1e-6


def coupled_command_matrices(servos: list[ParameterSet], M: np.ndarray, K_g: np.ndarray
                             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The coupled arm's ``A``, its input matrix from each joint's ``thc`` (N, n) and its
    output matrix to each joint's ``th`` (n, N)."""
    A, names = coupled_state_matrix(servos, M, K_g)
    n = len(servos)
    B = np.zeros((A.shape[0], n))
    C = np.zeros((n, A.shape[0]))
    offset = 0
    for k, p in enumerate(servos):
        loop = servo_loop(p)
        labels = list(loop.state_labels)
        u = list(loop.input_labels).index("thc")
        b = np.asarray(loop.B, float)[:, u]
        if b[labels.index("th_dot")] != 0.0:
            raise ValueError(f"joint {k}: its command enters its acceleration directly; the "
                             "coupled arm's mechanics would drop that term")
        B[offset:offset + len(labels), k] = b
        C[k, offset + labels.index("th")] = 1.0
        offset += len(labels)
    return A, B, C


def hand_direction_system(A, B, C, J: np.ndarray, k: int) -> ct.StateSpace:
    """The hand's response in direction ``k`` to a command in that direction (SISO)."""
    e = np.zeros(J.shape[0])
    e[k] = 1.0
    w = np.linalg.pinv(J) @ e
    return ct.ss(A, (B @ w)[:, None], (e @ J @ C)[None, :], 0.0)


def frequency_grid_hz(low_hz: float = 0.1, high_hz: float = 1000.0, points: int = 1200
                      ) -> np.ndarray:
    """The log-spaced grid the crossings are read from, Hz."""
    return np.logspace(np.log10(low_hz), np.log10(high_hz), points)


def _crossing(f, y, level):
    """The first ``f`` where ``y`` falls to ``level`` (linear in log f), None if never."""
    below = np.nonzero(y <= level)[0]
    if below.size == 0:
        return None
    i = int(below[0])
    if i == 0:
        return float(f[0])
    x0, x1 = np.log10(f[i - 1]), np.log10(f[i])
    t = (y[i - 1] - level) / (y[i - 1] - y[i])
    return float(10 ** (x0 + t * (x1 - x0)))


def bandwidth_and_phase90(sys: ct.StateSpace, f_hz: np.ndarray
                          ) -> tuple[float | None, float | None, float]:
    """-3 dB bandwidth (from the DC gain) and the first -90 deg frequency, Hz (None:
    not on the grid), and the DC gain."""
    resp = ct.frequency_response(sys, 2 * np.pi * f_hz)
    h = np.asarray(resp.complex).ravel()
    dc = float(np.real(np.asarray(ct.dcgain(sys), dtype=complex)))
    mag_db = 20 * np.log10(np.abs(h) / abs(dc))
    phase = np.degrees(np.unwrap(np.angle(h)))
    if dc < 0:
        phase = phase - 180.0
    # the phase at the grid's low end is taken as the DC phase's branch (0 deg)
    phase = phase - 360.0 * np.round(phase[0] / 360.0)
    return _crossing(f_hz, mag_db, -3.0), _crossing(f_hz, phase, -90.0), dc


def magnitude_db(sys: ct.StateSpace, f_hz: np.ndarray) -> np.ndarray:
    """``|G(j 2 pi f)|`` in dB from its DC gain."""
    h = np.asarray(ct.frequency_response(sys, 2 * np.pi * f_hz).complex).ravel()
    return 20 * np.log10(np.abs(h) / abs(float(np.real(np.asarray(ct.dcgain(sys),
                                                                    dtype=complex)))))


def joint_closed_loop(p: ParameterSet) -> ct.StateSpace:
    """One joint's own closed loop, ``thc`` to ``th``, at its own ``I``."""
    loop = servo_loop(p)
    return loop[list(loop.output_labels).index("th"), list(loop.input_labels).index("thc")]


def singular_directions(J: np.ndarray) -> list[int]:
    """The hand directions the pose cannot move the hand in alone: ``e_k`` outside
    ``J``'s range (``|J J^+ e_k - e_k| > SINGULAR_RATIO``)."""
    P = J @ np.linalg.pinv(J)
    return [k for k in range(J.shape[0])
            if np.linalg.norm(P[:, k] - np.eye(J.shape[0])[:, k]) > SINGULAR_RATIO]


def direction_joint_shares(J: np.ndarray, k: int) -> np.ndarray:
    """Each joint's share of the hand's motion in direction ``k`` under ``J^-1 e_k``:
    ``|J_ki w_i| / sum_j |J_kj w_j|`` (with decoupled joints, the weights of their own
    closed loops in the hand's response)."""
    e = np.zeros(J.shape[0])
    e[k] = 1.0
    contrib = np.abs(J[k] * (np.linalg.pinv(J) @ e))
    return contrib / contrib.sum()


def limiting_mode(sys: ct.StateSpace, C_th: np.ndarray, f_hz: float
                  ) -> tuple[int, float, float]:
    """The mode that dominates ``sys`` at ``f_hz``: the joint whose angle carries most of
    it (index), its natural frequency (Hz) and its damping ratio."""
    A = np.asarray(sys.A, float)
    w, V = np.linalg.eig(A)
    left = np.linalg.solve(V, np.asarray(sys.B, float)).ravel()
    right = (np.asarray(sys.C, float) @ V).ravel()
    term = np.abs(right * left / (2j * np.pi * f_hz - w))
    m = int(np.argmax(term))
    joint = int(np.argmax(np.abs(C_th @ V[:, m])))
    wn = float(abs(w[m]))
    return joint, wn / (2 * np.pi), float(-w[m].real / wn) if wn > 0 else 1.0
