"""POPEYE's fine-motion bandwidth (question 3): the hand's small-signal response per hand
direction at stated poses, each joint its sized servo with its designed gains.

The hand directions are :data:`hydroservo.design.accommodation_gains.HAND_DIRECTIONS`, in
the hand frame (the wrist point's frame, which turns with every joint): ``reach`` along
its x (along the forearm with the wrist straight), ``sweep`` along y (horizontal, to the
side), ``lift`` along z; ``twist``, ``tilt`` and ``turn`` the rotations about x, y and
z. The numbers come from :mod:`hydroservo.analysis.arm_bandwidth`; the gains from
:func:`arm_servos` (the rules of :mod:`hydroservo.design.arm_gains`), at the inertia the
``gains_at`` choice names. ``docs/popeye.md`` has the reasoning.
"""

from __future__ import annotations

import functools

import numpy as np

from ..analysis import arm_bandwidth as bw
from ..analysis.arm_linear import gravity_stiffness, summarise_poles
from ..arm import JOINTS, ArmDescription
from ..errors import SettingError
from ..model.arm_dynamics import mass_matrix, pack_arm
from ..model.arm_servos import DESIGN_POSE, joint_servo, size_arm
from ..params import ParameterSet
from .accommodation_gains import HAND_DIRECTIONS, hand_jacobian_in_hand
from .arm_gains import joint_gains

__all__ = ["GAINS_AT", "FINE_GOAL_HZ", "STRUCTURAL_MODE_HZ", "arm_servos", "bandwidth_rows"]

#: Where each joint's gains are designed: ``free``, at the design pose's inertia with the
#: other joints free, ``1/(M^-1)_ii`` (the coupled arm is stable there, popeye-gains);
#: ``own``, at ``M_ii`` of the design pose (popeye-gains' first design: the coupled arm is
#: slightly unstable); ``pose``, at each pose's own free inertias (gains scheduled).
GAINS_AT = ("free", "own", "pose")

#: Table 2-1's fine-motion operating bandwidth, and its lowest structural mode, Hz.
FINE_GOAL_HZ = 10.0
STRUCTURAL_MODE_HZ = 30.0


@functools.lru_cache(maxsize=16)
def _designed(arm: ArmDescription, p: ParameterSet, zeta: float, gains_at: str,
              q: tuple[float, ...]) -> tuple[ParameterSet, ...]:
    a = pack_arm(arm)
    pose = np.array(DESIGN_POSE if gains_at != "pose" else q, dtype=float)
    M = mass_matrix(a, pose)
    inertia = np.diag(M) if gains_at == "own" else 1.0 / np.diag(np.linalg.inv(M))
    rows = size_arm(arm, p)
    return tuple(joint_gains(joint_servo(r, float(i)), zeta).params
                 for r, i in zip(rows, inertia, strict=True))


def arm_servos(arm: ArmDescription, p: ParameterSet, zeta: float, gains_at: str,
               q=DESIGN_POSE) -> list[ParameterSet]:
    """Each joint's servo, sized from the table, its gains by the rules at the inertia
    ``gains_at`` names (:data:`GAINS_AT`); cached (the rules take seconds).

    Raises
    ------
    SettingError
        On an unknown ``gains_at``.
    """
    if gains_at not in GAINS_AT:
        raise SettingError(f"gains_at = {gains_at!r}: one of {', '.join(GAINS_AT)}")
    return list(_designed(arm, p, float(zeta), gains_at,
                          tuple(float(x) for x in np.asarray(q, float))))


def _verdict(bandwidth: float | None) -> str:
    if bandwidth is None:
        return "no -3 dB point on the grid"
    if bandwidth >= STRUCTURAL_MODE_HZ:
        return (f"meets {FINE_GOAL_HZ:g} Hz but reaches the {STRUCTURAL_MODE_HZ:g} Hz "
                "structural mode (the servo would excite it)")
    if bandwidth >= FINE_GOAL_HZ:
        return f"meets {FINE_GOAL_HZ:g} Hz, below the {STRUCTURAL_MODE_HZ:g} Hz mode"
    return f"short of {FINE_GOAL_HZ:g} Hz"


def bandwidth_rows(arm: ArmDescription, p: ParameterSet, zeta: float, gains_at: str,
                   poses: dict[str, tuple[float, ...]], f_hz: np.ndarray):
    """One row per pose and hand direction, the joints' own closed loops (at the first
    pose's gains, or per pose when scheduled), each pose's coupled poles summary and the
    magnitude curves (dB from DC) for the figure.

    Parameters
    ----------
    poses : dict
        Pose name to its joint angles, deg.
    f_hz : np.ndarray
        The frequency grid, Hz.
    """
    a = pack_arm(arm)
    rows, curves, stability = [], {}, {}
    joints = []
    for name, q_deg in poses.items():
        q = np.radians(np.asarray(q_deg, float))
        servos = arm_servos(arm, p, zeta, gains_at, q)
        if not joints or gains_at == "pose":
            joints += [{"pose": name, "joint": j, "I": s.I, "TG": s.TG, "PG": s.PG,
                        "wH_hz": s.wH / (2 * np.pi), "zH": s.zH,
                        **dict(zip(("own_bandwidth_hz", "own_phase90_hz"),
                                   bw.bandwidth_and_phase90(bw.joint_closed_loop(s),
                                                            f_hz)[:2], strict=True))}
                       for j, s in zip(JOINTS, servos, strict=True)]
        own_bw = {r["joint"]: r["own_bandwidth_hz"] for r in joints}
        M, K = mass_matrix(a, q), gravity_stiffness(a, q)
        A, B, C = bw.coupled_command_matrices(servos, M, K)
        summary = summarise_poles(np.linalg.eigvals(A))
        stability[name] = {"stable": summary["stable"],
                           "max_real_rad_s": summary["max_real_rad_s"],
                           "min_damping": summary["min_damping"]}
        J = hand_jacobian_in_hand(a, q)
        singular = bw.singular_directions(J)
        for k, direction in enumerate(HAND_DIRECTIONS):
            row = {"direction": direction, "pose": name, "bandwidth_hz": None,
                   "phase90_hz": None, "limiting_joint": None, "limiting_mode_hz": None,
                   "limiting_mode_damping": None, "limiting_joint_wH_hz": None,
                   "limiting_joint_own_bandwidth_hz": None, "meets_10hz": False}
            if k in singular:
                row["verdict"] = (f"singular: the pose cannot move the hand in {direction} "
                                  "alone (outside the Jacobian's range)")
            elif not summary["stable"]:
                row["verdict"] = ("the coupled arm is unstable at this pose (largest real "
                                  f"part {summary['max_real_rad_s']:.3g} rad/s): no "
                                  "frequency response")
            else:
                sys = bw.hand_direction_system(A, B, C, J, k)
                b, ph, _ = bw.bandwidth_and_phase90(sys, f_hz)
                curves[f"{name}:{direction}"] = bw.magnitude_db(sys, f_hz)
                row.update(bandwidth_hz=b, phase90_hz=ph, meets_10hz=bool(
                    b is not None and b >= FINE_GOAL_HZ), verdict=_verdict(b))
                if b is not None:
                    j, mode_hz, mode_zeta = bw.limiting_mode(sys, C, b)
                    row.update(limiting_joint=JOINTS[j], limiting_mode_hz=mode_hz,
                               limiting_mode_damping=mode_zeta,
                               limiting_joint_wH_hz=servos[j].wH / (2 * np.pi),
                               limiting_joint_own_bandwidth_hz=own_bw.get(JOINTS[j]))
            rows.append(row)
    return rows, joints, stability, curves
