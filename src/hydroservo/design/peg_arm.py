"""The peg's hand as the engine's arm (:mod:`hydroservo.sim.peg_arm`): the joint servos,
the accommodation gains and the computer's words at the peg's pose, by the rules
popeye-collision uses.

* The joint servos: :func:`~hydroservo.design.arm_bandwidth.arm_servos` at the pose
  (``gains_at``, default ``free``: popeye-bandwidth's free-inertia design, under which the
  arm is stable at both poses).
* The accommodation gains: the FG rule on the sampled contact loop with those servos in
  it (:func:`~hydroservo.design.hand_collision.contact_limits`), per direction, 10 dB
  below its limit; the peg's three (sweep lateral, reach axial, turn in the plane). The
  static rule the lag stand-in uses would put the reach gain at elbow 90 deg at 1.57
  times its true limit with these servos (``docs/popeye-fine-motion.md``).
* The computer's words: popeye-collision's (the hand-rate word a joint's resolver word
  rate at the reach goal, the gain matrix at ``GAIN_SHIFT``, the damped inverse
  Jacobian at the pose), the joints commanded in resolver words, the limits and deadbands
  the lag stand-in's computer has (:class:`~hydroservo.sim.peg_contact.PegAccommodation`).
"""

from __future__ import annotations

import functools

import numpy as np

from ..arm import JOINTS, ArmDescription
from ..computer.accommodation import fixed_point_matrix
from ..errors import SettingError
from ..model.arm_dynamics import pack_arm
from ..model.wrist_sensor import sensor_units_per_count
from ..params import ParameterSet
from ..sim.arm_model import build_arm_model
from ..sim.hand_controller import HandController, hand_memory
from ..sim.peg_arm import ArmHand
from ..sim.peg_contact import PegAccommodation
from .accommodation_gains import (
    HAND_DIRECTIONS,
    check_gain_limits,
    hand_jacobian_in_hand,
    sampled_contact_gains,
)
from .arm_bandwidth import arm_servos
from .hand_collision import (
    GAIN_SHIFT,
    RESOLVER_LSB_RAD,
    RMRC_DAMPING,
    contact_limits,
    word_shift,
)

__all__ = ["PEG_DIRECTIONS", "peg_arm_gains", "peg_arm_hand"]

#: The peg's planar axes as hand directions: lateral, axial (into the hole), the tilt.
PEG_DIRECTIONS = ("sweep", "reach", "turn")


def peg_arm_gains(arm: ArmDescription, p: ParameterSet, zeta: float, gains_at: str,
                  q0, pose: str, gain_scale: float = 1.0, angular: bool = True):
    """The accommodation gains (6, 6) for the peg on the arm's servos and the limits (6,):
    the sampled rule's on the peg's directions (zero on the others; the turn zero without
    ``angular``), times ``gain_scale``, refused at or beyond a limit.

    Raises
    ------
    DesignError
        A gain at or beyond its direction's limit (the pose and the direction), or servos
        that do not hold the arm at the pose.
    """
    limits = np.array(contact_limits(arm, p, zeta, gains_at, tuple(float(x) for x in q0),
                                     pose))
    G = sampled_contact_gains(limits) * gain_scale
    keep = [HAND_DIRECTIONS.index(d) for d in PEG_DIRECTIONS[:3 if angular else 2]]
    mask = np.zeros(6)
    mask[keep] = 1.0
    G = G * mask[:, None] * mask[None, :]
    check_gain_limits(G, limits, pose, "(the sampled contact loop with the joint servos' "
                      f"dynamics at {p.update_hz:g} updates/s)")
    return G, limits


def peg_arm_hand(arm: ArmDescription, p: ParameterSet, q0, zeta: float, gains_at: str,
                 G: np.ndarray, speed_in_s: float, acc: PegAccommodation,
                 joint_lsb_rad: float = RESOLVER_LSB_RAD) -> ArmHand:
    """The arm, its computer and its pose for :func:`~hydroservo.sim.peg_contact.run_peg`.

    Parameters
    ----------
    arm, p : ArmDescription, ParameterSet
    q0 : sequence of float
        The pose, rad.
    zeta : float
        The joint servos' damping rule.
    gains_at : str
        Where the joint servos' gains are designed.
    G : np.ndarray
        The accommodation gains (6, 6) in hand directions (:func:`peg_arm_gains`).
    speed_in_s : float
        The commanded insertion speed (along reach).
    acc : PegAccommodation
        The limits and deadbands of the peg's computer.
    joint_lsb_rad : float
        The joints' resolver LSB (the command word's).

    Raises
    ------
    SettingError
        A speed that rounds to a zero hand-rate word or passes FEEL's rate limit.
    """
    G = np.asarray(G, float)
    return _arm_hand(arm, p, tuple(float(x) for x in q0), float(zeta), gains_at,
                     G.tobytes(), float(speed_in_s), acc, float(joint_lsb_rad))


@functools.lru_cache(maxsize=8)
def _arm_hand(arm, p, q0, zeta, gains_at, G_bytes, speed_in_s, acc, joint_lsb_rad):
    """:func:`peg_arm_hand`, cached: a sweep's cases share one hand (its model's step
    tables and its settled state are built once)."""
    G = np.frombuffer(G_bytes).reshape(6, 6)
    q0 = np.asarray(q0, float)
    iface = p.interface
    a = pack_arm(arm)
    sets = arm_servos(arm, p, zeta, gains_at, q0)
    model = build_arm_model(sets, a, JOINTS)
    J = hand_jacobian_in_hand(a, q0)
    reach = float(arm.reach_max_goal_in)
    rpc = p.update_hz * joint_lsb_rad / 2 ** iface.shftp  # a joint rate word, rad/s
    unit = np.array([rpc * reach] * 3 + [rpc] * 3)  # a hand rate word
    upc = sensor_units_per_count(arm)
    gain_words = fixed_point_matrix(np.asarray(G, float) * upc[None, :] / unit[:, None],
                                    GAIN_SHIFT)
    Jw = J * rpc / unit[:, None]
    jinv = Jw.T @ np.linalg.inv(Jw @ Jw.T + RMRC_DAMPING ** 2 * np.eye(6))
    jinv_shift = word_shift(jinv)
    word = int(round(speed_in_s / unit[0]))
    if word == 0:
        raise SettingError(f"insertion_speed_in_s: {speed_in_s:g} rounds to a zero hand-rate "
                           f"word (one word is {unit[0]:.4g} in/s): the hand would never move")
    if word > acc.limitr:
        raise SettingError(f"insertion_speed_in_s: {speed_in_s:g} is {word} hand-rate "
                           f"words, above the rate limit LIMITR = {acc.limitr} "
                           f"({acc.limitr * unit[0]:.4g} in/s)")
    comrat = np.zeros(6, dtype=np.int64)
    comrat[HAND_DIRECTIONS.index("reach")] = word
    ones = np.ones(6, dtype=np.int64)
    n = len(JOINTS)
    words = hand_memory(comrat, gain_words, fixed_point_matrix(jinv, jinv_shift),
                        np.zeros(6, np.int64), ones, ones * acc.limitf, ones,
                        ones * acc.limitr, np.full(n, acc.limitc, np.int64))
    ctrl = HandController(iface.replace(lb_per_count=float(upc[0]), adc_offset_counts=0.0,
                                        adc_bits=int(arm.sensor_adc_bits), noise_lb=0.0,
                                        rad_per_count=float(joint_lsb_rad)),
                          words, GAIN_SHIFT, jinv_shift, (0.0,) * 6,
                          tuple(f"{j}.thc" for j in JOINTS), offsets=tuple(q0),
                          command_word=True, wrench_units=tuple(float(u) for u in upc))
    return ArmHand(model, ctrl, a, tuple(q0), tuple(JOINTS),
                   tuple(float(s.R) for s in sets))
