"""The hand driven into a rigid surface, through the engine: the arm's plant block, the
wrist sensor against the surface as a contact mode (:mod:`hydroservo.sim.arm_contact`) and
the computer's hand-coordinate accommodation as its controller block
(:mod:`hydroservo.sim.hand_controller`), at the computer's update rate.

The computer's units (stated, as FEEL's are on the rig): a joint's rate word is the rig's
COMRAT count (:func:`~hydroservo.computer.scaling.rate_per_comrat`, rad/s); a hand rate word
is that rate as a turn of the hand, and that rate times the reach goal (36 in) as a
translation. The gains are the FG rule's per direction at the pose on the sampled contact
loop with the joint servos' dynamics
(:func:`~hydroservo.design.accommodation_gains.sampled_contact_limits`), as words at
``GAIN_SHIFT``; a gain matrix at or beyond a direction's limit is refused. RMRC is the
damped least-squares inverse of the Jacobian in those words (damping ``RMRC_DAMPING``: the
extended pose is singular). The joint servos' gains are designed where the coupled arm is
stable (:func:`~hydroservo.design.arm_bandwidth.arm_servos`, ``gains_at``: at ``M_ii`` the
extended arm is unstable by itself, +3.4 rad/s, popeye-gains).

The joint's command (``command_word``): POPEYE's resolver word (UPCOM at
``joint_lsb_rad``, 16 bits a turn: 0.0035 in at the 36 in reach, Table 2-1's LSB), or
the rig's 10-bit D/A (6.9e-4 rad a count: 0.018 in at the wrist point from the shoulder,
about 5 lbf through the contact, which the integrator toggles between: the hunting of
the first table). ``docs/popeye-fine-motion.md``.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..arm import JOINTS, ArmDescription
from ..computer import feel as f
from ..computer.accommodation import fixed_point_matrix
from ..computer.scaling import LIMITR_COUNTS, feel_memory, rate_per_comrat
from ..errors import SettingError
from ..model.arm_dynamics import mass_matrix, pack_arm
from ..model.wrist_sensor import sensor_stiffness, sensor_units_per_count
from ..params import ParameterSet
from ..progress import track
from ..sim.arm_contact import arm_with_surface
from ..sim.arm_model import build_arm_model
from ..sim.hand_controller import HandController, hand_memory
from ..sim.hybrid import Mode
from ..sim.simulate import simulate
from .accommodation_gains import (
    HAND_DIRECTIONS,
    arm_accommodation,
    check_gain_limits,
    hand_jacobian_in_hand,
    sampled_contact_gains,
    sampled_contact_limits,
)
from .arm_bandwidth import arm_servos

__all__ = ["GAIN_SHIFT", "RMRC_DAMPING", "RESOLVER_LSB_RAD", "collision_rows", "word_shift",
           "hand_collision", "steady_window"]

#: The gain matrix's binary point (the peg's).
GAIN_SHIFT = 12
#: The damped least-squares RMRC's damping, in hand-rate words per joint-rate word.
RMRC_DAMPING = 0.01
#: A 16-bit resolver's LSB, rad: 0.0035 in at the 36 in reach (Table 2-1's azimuth LSB).
RESOLVER_LSB_RAD = 2 * math.pi / 2 ** 16


def word_shift(values, largest: int = 12) -> int:
    """The largest binary point <= ``largest`` at which every entry fits an 18-bit word."""
    top = float(np.max(np.abs(values)))
    if top == 0.0:
        return largest
    return int(min(largest, 16 - math.ceil(math.log2(top))))


def steady_window(t, F, contact_s: float, settle_fraction: float):
    """The window after the transient (the last ``1 - settle_fraction`` of the time in
    contact): its mean and peak-to-peak ripple, lbf."""
    start = contact_s + settle_fraction * (t[-1] - contact_s)
    w = F[t >= start]
    return float(np.mean(w)), float(np.max(w) - np.min(w))


def hand_collision(arm: ArmDescription, p: ParameterSet, q0_rad, direction: str,
                   accommodation: bool, speed: float, approach_s: float, duration_s: float,
                   zeta: float, settle_fraction: float = 0.5, pose: str = "",
                   gain_scale: float = 1.0, command_word: bool = True,
                   joint_lsb_rad: float = RESOLVER_LSB_RAD, gains_at: str = "free") -> dict:
    """One collision of the hand with a rigid surface normal to ``direction``.

    Parameters
    ----------
    arm : ArmDescription
    p : ParameterSet
        The servo template (its interface: the computer's words, update rate, D/A).
    q0_rad : sequence of float
        The pose.
    direction : str
        One of :data:`~hydroservo.design.accommodation_gains.HAND_DIRECTIONS`.
    accommodation : bool
        FEEL's law on (the FG rule's gain) or off (gain zero: the command moves on).
    speed : float
        The commanded hand speed into the surface, in/s (a turn: speed / reach, rad/s).
    approach_s : float
        The free approach: the surface is ``speed x approach_s`` ahead of the hand.
    duration_s : float
    zeta : float
        The joint servos' damping rule (:func:`~hydroservo.design.arm_gains.joint_gains`).
    settle_fraction : float
        Share of the time in contact skipped before the steady window.
    pose : str
        The pose's name (for a refusal).
    gain_scale : float
        The FG rule's gains times this.
    command_word : bool
        The joint commands as POPEYE's resolver words at ``joint_lsb_rad`` (else the
        rig's 10-bit D/A).
    joint_lsb_rad : float
    gains_at : str
        Where the joint servos' gains are designed (:data:`~.arm_bandwidth.GAINS_AT`).

    Returns
    -------
    dict
        ``metrics`` and ``trace`` (``t_s``, ``force``).

    Raises
    ------
    DesignError
        A gain matrix that makes contact unstable (the pose, the direction), or servos
        that do not hold the arm at the pose.
    """
    if direction not in HAND_DIRECTIONS:
        raise SettingError(f"direction = {direction!r}: one of {', '.join(HAND_DIRECTIONS)}")
    d = HAND_DIRECTIONS.index(direction)
    q0 = np.asarray(q0_rad, float)
    iface = p.interface
    a = pack_arm(arm)
    sets = arm_servos(arm, p, zeta, gains_at, q0)
    limits = np.array(contact_limits(arm, p, zeta, gains_at, tuple(float(x) for x in q0),
                                     pose))
    G = sampled_contact_gains(limits) * gain_scale
    if accommodation:
        check_gain_limits(G, limits, pose, "(the sampled contact loop with the joint "
                          f"servos' dynamics at {p.update_hz:g} updates/s)")
    model = build_arm_model(sets, a, JOINTS)
    J = hand_jacobian_in_hand(a, q0)
    k_n = float(sensor_stiffness(arm)[d, d])
    reach = float(arm.reach_max_goal_in)
    linear = d < 3
    v = speed if linear else speed / reach
    gap = v * approach_s
    contact = arm_with_surface(model, J, mass_matrix(a, q0), q0, np.eye(6)[d], k_n, gap)

    # The words.
    rpc = (p.update_hz * joint_lsb_rad / 2 ** iface.shftp if command_word
           else rate_per_comrat(iface))  # joint rate of one rate word, rad/s
    unit = np.array([rpc * reach] * 3 + [rpc] * 3)  # hand rate of one hand-rate word
    upc = sensor_units_per_count(arm)
    kc, G_static = arm_accommodation(arm, p, zeta, tuple(q0))  # the static rule's, shown
    G = G if accommodation else np.zeros((6, 6))
    G_words = G * upc[None, :] / unit[:, None]  # rate words per count
    gain_words = fixed_point_matrix(G_words, GAIN_SHIFT)
    Jw = J * rpc / unit[:, None]  # hand words per joint word
    jinv = Jw.T @ np.linalg.inv(Jw @ Jw.T + RMRC_DAMPING ** 2 * np.eye(6))
    jinv_shift = word_shift(jinv)
    jinv_words = fixed_point_matrix(jinv, jinv_shift)
    word = int(round(v / unit[d]))  # the hand-rate word
    if word == 0:
        raise SettingError(f"speed_in_s: {v:g} rounds to a zero hand-rate word (one word "
                           f"is {unit[d]:.4g} a second): the hand would never move")
    if word > LIMITR_COUNTS:
        raise SettingError(f"speed_in_s: {v:g} is {word} hand-rate words, above FEEL's rate "
                           f"limit LIMITR = {LIMITR_COUNTS} ({LIMITR_COUNTS * unit[d]:.4g} "
                           "a second; UPRATE is clamped there)")
    mem = feel_memory(word, duration_s, iface)
    n = len(JOINTS)

    def axis(name):
        out = np.zeros(6, dtype=np.int64)
        out[d] = mem[getattr(f, name)]
        return out

    comrat = np.zeros(6, dtype=np.int64)
    comrat[d] = word
    words = hand_memory(comrat, gain_words, jinv_words, axis("BIAS"), axis("FEDBND"),
                        axis("LIMITF") if accommodation else np.zeros(6, np.int64),
                        axis("DEDBND"), np.full(6, mem[f.LIMITR], np.int64),
                        np.full(n, mem[f.LIMITC], np.int64))
    normal = np.zeros(6)
    normal[d] = 1.0
    converter = dict(rad_per_count=float(joint_lsb_rad)) if command_word else {}
    ctrl = HandController(iface.replace(lb_per_count=float(upc[d]), adc_offset_counts=0.0,
                                        adc_bits=int(arm.sensor_adc_bits), noise_lb=0.0,
                                        **converter),
                          words, GAIN_SHIFT, jinv_shift, tuple(normal),
                          tuple(f"{j}.thc" for j in JOINTS), offsets=tuple(q0),
                          command_word=command_word)
    z0 = contact.initial_z()
    for j, name in enumerate(JOINTS):
        z0[contact.index(f"{name}.th")] = q0[j]
        z0[contact.index(f"{name}.thc")] = q0[j]
    sim = simulate(contact, duration_s, z0=z0, mode=Mode(), controller=ctrl)
    t, F = sim.t, sim.output("F")
    touching = np.flatnonzero(F > 0)
    g_real = gain_words[d, d] / 2 ** GAIN_SHIFT * unit[d] / upc[d]
    m = {"direction": direction, "accommodation": accommodation,
         "speed": float(v), "gain": float(G[d, d]), "gain_realised": float(g_real),
         "contact_stiffness_lb_per_unit": float(kc[d]),
         "stability_limit": float(limits[d]) if math.isfinite(limits[d]) else None,
         "static_rule_limit": float(p.update_hz / kc[d]),
         "static_rule_gain": float(G_static[d, d]),
         "command": "resolver word" if command_word else "rig D/A",
         "command_lsb_in": float(np.max(np.abs(J[:3])) * (joint_lsb_rad if command_word
                                                          else iface.rad_per_count)),
         "sensor_stiffness_lb_per_unit": k_n, "comrat": int(word),
         "speed_realised": float(word * unit[d]), "jinv_shift": jinv_shift,
         "predicted_steady_force_lb": float(word * unit[d] / g_real) if g_real > 0 else None}
    if touching.size == 0:
        m.update(contact=False, contact_time_s=None, peak_force_lb=0.0,
                 steady_force_lb=None, ripple_lb=None, time_to_steady_s=None, stable=None,
                 hunting=None, units_per_count=float(upc[d]))
        return {"metrics": m, "trace": {"t_s": t, "force": F}}
    t_c = float(t[touching[0]])
    steady, ripple = steady_window(t, F, t_c, settle_fraction)
    band = max(0.05 * abs(steady), ripple, 2 * upc[d])
    off = np.flatnonzero((np.abs(F - steady) > band) & (t >= t_c))
    t_steady = float(t[off[-1]] - t_c) if off.size else 0.0
    # Settled: the force's last change in the window is within the A/D's few counts and
    # the window is not still climbing (without accommodation the command moves on).
    w = F[t >= t_c + settle_fraction * (t[-1] - t_c)]
    half = w.size // 2
    drift = abs(float(np.mean(w[half:]) - np.mean(w[:half])))
    m.update(contact=True, contact_time_s=t_c, peak_force_lb=float(np.max(F)),
             steady_force_lb=steady, ripple_lb=ripple,
             time_to_steady_s=t_steady,
             stable=bool(np.all(np.isfinite(F))
                         and drift <= max(2 * upc[d], 0.05 * abs(steady))),
             hunting=bool(ripple > 2 * upc[d]),
             units_per_count=float(upc[d]))
    return {"metrics": m, "trace": {"t_s": t, "force": F}}


@functools.lru_cache(maxsize=32)
def contact_limits(arm: ArmDescription, p: ParameterSet, zeta: float, gains_at: str,
                   q0: tuple, pose: str = "") -> tuple[float, ...]:
    """:func:`~.accommodation_gains.sampled_contact_limits` of the arm's servos at a pose
    (cached: a table asks for each pose twelve times)."""
    sets = arm_servos(arm, p, zeta, gains_at, q0)
    return tuple(sampled_contact_limits(sets, pack_arm(arm), np.asarray(q0),
                                        sensor_stiffness(arm), p.update_hz, pose))


def collision_rows(arm: ArmDescription, p: ParameterSet, poses_deg: dict, directions,
                   speed: float, approach_s: float, duration_s: float, zeta: float,
                   settle_fraction: float, gain_scale: float = 1.0,
                   command_word: bool = True, gains_at: str = "free"
                   ) -> tuple[list[dict], dict]:
    """Every pose x direction, with and without accommodation: the rows (one dict each,
    ``pose`` added; force in lbf on the force directions, lbf in on the turns) and the
    traces by ``"<pose> <direction> <on|off>"``. The gain matrix is checked at every
    pose before any case runs (a refusal names the pose and the direction)."""
    for pose, q_deg in poses_deg.items():
        q0 = tuple(math.radians(x) for x in q_deg)
        limits = np.array(contact_limits(arm, p, zeta, gains_at, q0, pose))
        check_gain_limits(sampled_contact_gains(limits) * gain_scale, limits, pose,
                          "(the sampled contact loop with the joint servos' dynamics at "
                          f"{p.update_hz:g} updates/s)")
    cases = [(pose, d, acc) for pose in poses_deg for d in directions for acc in (True, False)]
    rows, traces = [], {}
    for pose, d, acc in track(cases, "hand collisions", len(cases), "case"):
        q0 = [math.radians(x) for x in poses_deg[pose]]
        r = hand_collision(arm, p, q0, d, acc, speed, approach_s, duration_s, zeta,
                           settle_fraction, pose=pose, gain_scale=gain_scale,
                           command_word=command_word, gains_at=gains_at)
        rows.append({"pose": pose, **r["metrics"]})
        traces[f"{pose} {d} {'on' if acc else 'off'}"] = {"t_s": r["trace"]["t_s"],
                                                          "force": r["trace"]["force"]}
    return rows, traces
