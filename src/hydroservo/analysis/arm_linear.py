"""The arm linearised at a pose, each joint its own analog servo: the coupled loop's poles.

Each joint ``k`` is the rig's servo loop (:func:`hydroservo.model.loops.servo_loop`:
states ``th, th_dot, dP, xs, xs_dot, iv, iL``) with its own parameters; alone, its
mechanics are ``I_k th_k'' = D_k dP_k - T_ext``. Coupled, the arm's linearised mechanics
about a still pose ``q0`` replace every joint's ``th_dot`` row:

    M(q0) dq'' = diag(D) dP - K_g dq,    K_g = d g / d q at q0

(at rest the Coriolis terms are second order). The rest of each loop (valve, pressure,
rate and position feedback) stays its own joint's. ``coupled_poles`` gives the
eigenvalues; with ``M`` diagonal and ``K_g = 0`` they are the joints' own poles, exactly.
"""

from __future__ import annotations

import numpy as np

from ..model.arm_dynamics import gravity_torques, mass_matrix
from ..model.loops import loop_matrices
from ..params import ParameterSet
from .poles import min_damping

__all__ = ["gravity_stiffness", "coupled_state_matrix", "coupled_poles", "joint_poles",
           "summarise_poles", "inertia_over_workspace",
           "least_damped_mode_joint", "workspace_poses", "coupled_over_poses"]

#: Step of the central difference of the gravity torques, rad.
GRAVITY_STEP_RAD = 1e-6


def gravity_stiffness(a: np.ndarray, q0) -> np.ndarray:
    """``K_g = d g / d q`` at ``q0`` (n, n), lbf in/rad, by central differences."""
    q0 = np.asarray(q0, dtype=float)
    n = q0.size
    K = np.empty((n, n))
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = GRAVITY_STEP_RAD
        K[:, k] = (gravity_torques(a, q0 + dq) - gravity_torques(a, q0 - dq)) / (
            2 * GRAVITY_STEP_RAD)
    return K


def coupled_state_matrix(servos: list[ParameterSet], M: np.ndarray, K_g: np.ndarray
                         ) -> tuple[np.ndarray, list[str]]:
    """The coupled arm's state matrix and its state names (``joint:state``).

    Parameters
    ----------
    servos : list of ParameterSet
        One per joint, with its gains (its ``I`` is not used: ``M`` is).
    M, K_g : ndarray (n, n)
        The mass matrix and the gravity stiffness at the pose.
    """
    # the loops' matrices from the cache (bitwise python-control's): no import of it
    blocks = [loop_matrices(p, "servo", contact=False) for p in servos]
    sizes = [len(b.states) for b in blocks]
    N = sum(sizes)
    A = np.zeros((N, N))
    names, th, thd, dP = [], [], [], []
    offset = 0
    for k, b in enumerate(blocks):
        labels = list(b.states)
        A[offset:offset + sizes[k], offset:offset + sizes[k]] = np.asarray(b.A, float)
        names += [f"{k}:{s}" for s in labels]
        th.append(offset + labels.index("th"))
        thd.append(offset + labels.index("th_dot"))
        dP.append(offset + labels.index("dP"))
        offset += sizes[k]
    Minv = np.linalg.inv(M)
    D = np.array([p.D for p in servos])
    stiff = Minv @ K_g
    for i in range(len(servos)):
        row = A[thd[i]].copy()
        row[dP[i]] = 0.0
        if np.any(row != 0.0):
            raise ValueError(f"joint {i}: its angular acceleration depends on more than its "
                             "load pressure; the coupling would drop those terms")
        A[thd[i], :] = 0.0
        for k in range(len(servos)):
            A[thd[i], dP[k]] = Minv[i, k] * D[k]
            A[thd[i], th[k]] = -stiff[i, k]
    return A, names


def coupled_poles(servos: list[ParameterSet], a: np.ndarray, q0) -> np.ndarray:
    """The eigenvalues of the coupled arm at the still pose ``q0``."""
    A, _ = coupled_state_matrix(servos, mass_matrix(a, np.asarray(q0, float)),
                                gravity_stiffness(a, q0))
    return np.linalg.eigvals(A)


def least_damped_mode_joint(servos: list[ParameterSet], a: np.ndarray, q0) -> int:
    """The joint whose states carry the largest share of the coupled arm's least damped
    mode (its eigenvector's squared magnitude summed over each joint's scaled states)."""
    A, names = coupled_state_matrix(servos, mass_matrix(a, np.asarray(q0, float)),
                                    gravity_stiffness(a, q0))
    w, V = np.linalg.eig(A)
    mags = np.where(np.abs(w) == 0, 1.0, np.abs(w))
    k = int(np.argmin(-w.real / mags))
    # Each joint's largest component of the mode's eigenvector. The states' units differ
    # (rad, rad/s, psi, mA), so this is a rough attribution: the pressures usually carry
    # the mode, and every joint's pressure is in psi.
    joint_of = np.array([int(n.split(":")[0]) for n in names])
    vec = np.abs(V[:, k])
    share = np.zeros(len(servos))
    for j in range(len(servos)):
        own = vec[joint_of == j]
        share[j] = np.max(own) / (np.max(vec) or 1.0)
    return int(np.argmax(share))


def joint_poles(p: ParameterSet) -> np.ndarray:
    """One joint's own closed-loop poles (its servo loop at its ``I``)."""
    return np.linalg.eigvals(np.asarray(loop_matrices(p, "servo", contact=False).A, float))


def summarise_poles(poles: np.ndarray) -> dict[str, object]:
    """Stable or not, the largest real part, the least damping ratio and its pole."""
    poles = np.asarray(poles)
    worst = poles[np.argmax(poles.real)]
    mags = np.where(np.abs(poles) == 0, 1.0, np.abs(poles))
    k = int(np.argmin(-poles.real / mags))
    return {"stable": bool(np.all(poles.real < 0)), "max_real_rad_s": float(worst.real),
            "min_damping": min_damping(poles), "least_damped_pole": complex(poles[k])}


def workspace_poses(limits, n_poses: int, seed: int = 0) -> np.ndarray:
    """``n_poses`` poses drawn uniformly within the joint limits (``limits``: a list of
    ``(low, high)``, rad), shape ``(n_poses, n)``."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array(limits, dtype=float).T
    return np.array([rng.uniform(lo, hi) for _ in range(n_poses)])


def inertia_over_workspace(a: np.ndarray, limits, n_poses: int, seed: int = 0
                           ) -> np.ndarray:
    """Each joint's own inertia ``M_ii`` at the poses of :func:`workspace_poses`, shape
    ``(n_poses, n)``."""
    return np.array([np.diag(mass_matrix(a, q)) for q in workspace_poses(limits, n_poses,
                                                                           seed)])


def coupled_over_poses(servos: list[ParameterSet], a: np.ndarray, poses) -> dict:
    """The coupled arm with fixed servos at many still poses: how many are stable, and the
    largest real part over all of them (rad/s) with its pose."""
    worst, where, stable = -np.inf, None, 0
    for q in poses:
        s = summarise_poles(coupled_poles(servos, a, q))
        stable += s["stable"]
        if s["max_real_rad_s"] > worst:
            worst, where = s["max_real_rad_s"], np.asarray(q, float)
    return {"stable_poses": int(stable), "poses": len(poses), "max_real_rad_s": float(worst),
            "worst_pose_deg": np.degrees(where).tolist()}
