"""Resolved motion rate control for POPEYE (question 5): a hand velocity in hand
coordinates to joint rates through the Jacobian, at the computer's update rate,
integrated as FEEL integrates its rate, and the joint commands through the engine.

**The computer's side.** At each update ``k`` (period ``T``) the computer takes the hand
displacement the operator asks for over the update, ``dx_k = x(t_{k+1}) - x(t_k)`` in the
hand frame (rows ``[reach, sweep, lift, twist, tilt, turn]``, in and rad), the Jacobian
at its own joint command ``q_k`` (the integrator's value: the computer never reads the
resolvers for this, as FEEL never reads the arm's angle), and integrates
``q_{k+1} = q_k + J^#(q_k) dx_k``. ``float``: in double precision. ``quantized``: in
FEEL's words (:func:`hydroservo.computer.accommodation.hand_accommodation_update`, no
force): the displacement a word per hand axis (``round(dx 2**SHFTP / lsb)``, the
translations' LSB ``hand_lsb_in``, the rotations' and the joints' ``joint_lsb_rad``), the
inverse Jacobian as words at a fixed binary point, each joint's rate word into its
18-bit integrator (INTGRL, saturating), SHFTP and CLIMIT to the D/A count, the joint's
position command ``q_start + count lsb``. The integrator starts at zero at the start
pose, so it spans ``+-2**17 / 2**SHFTP`` counts (at SHFTP 7, 1024 counts).

**Damped least squares.** ``J^# = J_s^T (J_s J_s^T + l^2 I)^-1 S`` with ``S`` scaling
the translation rows by ``1 / reach_max`` (``J_s = S J``: singular values without
units) and the damping by the rule of Nakamura and Hanafusa (1986): ``l^2 = 0`` while the
smallest singular value ``s`` of ``J_s`` is at least ``eps``, else
``l_max^2 (1 - (s / eps)^2)``. Far from singularities ``J^#`` is ``J^-1`` exactly.

**The arm's side.** The commands ``q_k`` go to the engine as each joint's ``thc`` held
over the update (``simulate``'s schedule), the six servos and the arm's dynamics with
gravity (:mod:`hydroservo.sim.arm_model`): the one engine, not a second integrator. The
kinematic loop does not read the engine (the Jacobian is at the command), so the
commands are computed first and then played (:func:`run_rmrc`, "open").

**Closed through the arm** (:func:`run_rmrc_closed`): the same words run in the engine as
its hand controller (``CONTROLLER_HAND`` with ``resolver``,
:mod:`hydroservo.sim.hand_controller`): at each update the computer reads every joint's
resolver (the engine's angle rounded to ``joint_lsb_rad``), takes the Jacobian and its
damped inverse there, and integrates the operator's hand-displacement words through it.
Where the servo lags or droops, the Jacobian is the arm's, not the command's.

**What it costs on the PDP-9** (:func:`rmrc_cycle_cost`): operation counts of the
update above for ``n`` joints (written out by part), priced at FEEL's timing
(``docs/feel2.md``: mean instruction 1.85 us, EAE multiply 10 us, divide 12 us, A/D
20 us). Estimates, not counted on SIMH: no such code was written.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..arm import JOINTS, ArmDescription
from ..computer.accommodation import fixed_point_matrix, hand_accommodation_update
from ..computer.pdp9 import SIGN_BIT, WORD_MASK, to_signed
from ..errors import SettingError
from ..model.arm_dynamics import hand_pose, pack_arm
from ..params import ParameterSet
from ..sim.arm_model import build_arm_model
from ..sim.hand_controller import HandController, hand_memory
from ..sim.simulate import simulate
from .accommodation_gains import hand_jacobian_in_hand
from .arm_task import quintic

__all__ = ["DampingRule", "damping", "dls_inverse", "hand_line", "RmrcCommands",
           "rmrc_commands", "path_errors", "run_rmrc", "run_rmrc_closed", "RMRC_PARTS",
           "rmrc_cycle_cost", "rmrc_summary", "near_singularity_runs"]


@dataclass(frozen=True)
class DampingRule:
    """The damped least squares rule: ``eps`` the smallest singular value of the scaled
    Jacobian below which damping starts, ``l_max`` the damping at a singularity,
    ``length_in`` the translation rows' scale."""

    eps: float
    l_max: float
    length_in: float


def damping(J: np.ndarray, rule: DampingRule) -> tuple[float, float]:
    """The damping ``l`` and the smallest singular value of the scaled ``J``."""
    Js = J.copy()
    Js[:3] /= rule.length_in
    s = float(np.linalg.svd(Js, compute_uv=False)[-1])
    if s >= rule.eps:
        return 0.0, s
    return rule.l_max * math.sqrt(1.0 - (s / rule.eps) ** 2), s


def dls_inverse(J: np.ndarray, rule: DampingRule) -> tuple[np.ndarray, float, float]:
    """``J^#`` (n, 6): hand displacements (in, rad) to joint displacements (rad), the
    damping used and the smallest scaled singular value."""
    lam, s = damping(J, rule)
    S = np.ones(J.shape[0])
    S[:3] = 1.0 / rule.length_in
    Js = S[:, None] * J
    inv = Js.T @ np.linalg.solve(Js @ Js.T + lam ** 2 * np.eye(J.shape[0]),
                                 np.eye(J.shape[0]))
    return inv * S[None, :], lam, s


def hand_line(displacement, move_s: float, t):
    """The hand's commanded displacement from the start (hand frame, 6 rows) at ``t``:
    the quintic rest-to-rest profile along the straight line."""
    s, _, _ = quintic(np.asarray(t, float) / move_s)
    return np.outer(s, np.asarray(displacement, float))


@dataclass
class RmrcCommands:
    """The computer's joint commands at every update and what it saw on the way."""

    t: np.ndarray            # (K+1,) the updates' times from the motion's start, s
    q: np.ndarray            # (K+1, n) the joint commands, rad
    damping_max: float
    sigma_min: float
    integrator_saturated: bool
    jinv_largest: float


def rmrc_commands(a: np.ndarray, q_start, displacement, move_s: float, update_hz: float,
                  rule: DampingRule, quantized: bool = False, hand_lsb_in: float = 0.0035,
                  joint_lsb_rad: float = 2 * np.pi / 2 ** 16, shftp: int = 7,
                  jinv_shift: int = 10) -> RmrcCommands:
    """The computer's RMRC loop over the straight line (see the module's docstring).

    Raises
    ------
    SettingError
        When an inverse Jacobian entry does not fit an 18-bit word at ``jinv_shift``.
    """
    q_start = np.asarray(q_start, float)
    n = q_start.size
    T = 1.0 / update_hz
    K = int(math.ceil(move_s * update_hz))
    t = np.arange(K + 1) * T
    x = hand_line(displacement, move_s, t)
    dx = np.diff(x, axis=0)
    q = np.empty((K + 1, n))
    q[0] = q_start
    lam_max, s_min, jmax = 0.0, math.inf, 0.0
    scale = np.ones(6)
    scale[:3] = hand_lsb_in / joint_lsb_rad  # a hand word in joint words, translations
    eiteen = np.zeros(n, dtype=np.int64)
    upcom = np.zeros(n, dtype=np.int64)
    uprate = np.zeros(6, dtype=np.int64)
    zeros6 = np.zeros(6, dtype=np.int64)
    zeros66 = np.zeros((6, 6), dtype=np.int64)
    big6 = np.full(6, SIGN_BIT - 1, dtype=np.int64)
    limitc = np.full(n, SIGN_BIT - 1, dtype=np.int64)
    unit = np.where(np.arange(6) < 3, hand_lsb_in, joint_lsb_rad) / 2.0 ** shftp
    saturated = False
    q_c = q_start.copy()
    for k in range(K):
        J = hand_jacobian_in_hand(a, q_c)
        inv, lam, s = dls_inverse(J, rule)
        lam_max, s_min = max(lam_max, lam), min(s_min, s)
        if not quantized:
            q_c = q_c + inv @ dx[k]
            q[k + 1] = q_c
            jmax = max(jmax, float(np.max(np.abs(inv))))
            continue
        scaled = inv * scale[None, :]
        jmax = max(jmax, float(np.max(np.abs(scaled))))
        try:
            words = fixed_point_matrix(scaled, jinv_shift)
        except ValueError as exc:
            raise SettingError(f"jinv_shift = {jinv_shift}: {exc}") from None
        comrat = np.rint(dx[k] / unit).astype(np.int64) & WORD_MASK
        hand_accommodation_update(zeros6, comrat, zeros66, 0, words, jinv_shift, zeros6,
                                  zeros6, big6, zeros6, big6, eiteen, 0, shftp, limitc,
                                  upcom, uprate, True)
        e = np.array([to_signed(w) for w in eiteen])
        saturated |= bool(np.any(np.abs(e) >= SIGN_BIT - 1))
        # the computer's own angle is its integrator's (finer than the D/A's count)
        q_c = q_start + e * joint_lsb_rad / 2.0 ** shftp
        q[k + 1] = q_start + np.array([to_signed(w) for w in upcom]) * joint_lsb_rad
    return RmrcCommands(t, q, lam_max, s_min, saturated, jmax)


def path_errors(a: np.ndarray, q: np.ndarray, p0: np.ndarray, R0: np.ndarray,
                displacement) -> np.ndarray:
    """Each pose's wrist point's distance from the straight line through ``p0`` along the
    hand displacement's translation (``R0``: the hand frame it is given in), in."""
    u = R0 @ np.asarray(displacement, float)[:3]
    u = u / np.linalg.norm(u)
    out = np.empty(len(q))
    for k, qk in enumerate(q):
        d = hand_pose(a, qk)[1] - p0
        out[k] = float(np.linalg.norm(d - (d @ u) * u))
    return out


def run_rmrc(arm: ArmDescription, servos: list[ParameterSet], q_start, displacement,
             move_s: float, update_hz: float, rule: DampingRule, quantized: bool,
             settle_s: float, tail_s: float, **words) -> dict:
    """The computer's commands over the line, played through the engine.

    The arm starts at rest at ``q_start`` with its commands there and holds for
    ``settle_s`` (the servos droop under gravity and settle); the line then runs for
    ``move_s``, and ``tail_s`` after it. The path error is the wrist point's distance
    from the line through its position at the motion's start along the commanded
    direction (so the droop before the motion is not counted, its change along the
    line is), over the motion and the tail.

    Returns
    -------
    dict
        ``commands`` (:class:`RmrcCommands`), ``t``, ``error_in`` (the engine's arm),
        ``command_error_in`` (the commands' own kinematics), ``rate_rad_s`` (the
        commands' joint rates, per update).
    """
    a = pack_arm(arm)
    cmd = rmrc_commands(a, q_start, displacement, move_s, update_hz, rule, quantized,
                        **words)
    model = build_arm_model(servos, a, JOINTS)
    dt = 1.0 / update_hz
    settle = int(math.ceil(settle_s * update_hz))
    z0 = model.initial_z()
    for j, name in enumerate(JOINTS):
        z0[model.index(f"{name}.th")] = cmd.q[0, j]
        z0[model.index(f"{name}.thc")] = cmd.q[0, j]
    schedule = [(float((settle + k) * dt), f"{name}.thc", float(cmd.q[k, j]))
                for k in range(1, len(cmd.t)) for j, name in enumerate(JOINTS)]
    t_end = (settle + len(cmd.t) - 1) * dt + tail_s
    sim = simulate(model, t_end, dt, z0, schedule=schedule)
    th = np.stack([sim.state(f"{name}.th") for name in JOINTS], axis=1)
    start = int(np.argmin(np.abs(sim.t - settle * dt)))
    R0, _ = hand_pose(a, np.asarray(q_start, float))
    p0 = hand_pose(a, th[start])[1]
    err = path_errors(a, th[start:], p0, R0, displacement)
    p0_cmd = hand_pose(a, cmd.q[0])[1]
    cmd_err = path_errors(a, cmd.q, p0_cmd, R0, displacement)
    rate = np.diff(cmd.q, axis=0) * update_hz
    return {"commands": cmd, "t": sim.t[start:] - sim.t[start], "error_in": err,
            "command_error_in": cmd_err, "rate_rad_s": rate,
            "final_hand_in": hand_pose(a, th[-1])[1] - p0,
            "target_hand_in": R0 @ np.asarray(displacement, float)[:3]}


def run_rmrc_closed(arm: ArmDescription, servos: list[ParameterSet], q_start,
                    displacement, move_s: float, update_hz: float, rule: DampingRule,
                    settle_s: float, tail_s: float, hand_lsb_in: float = 0.0035,
                    joint_lsb_rad: float = 2 * np.pi / 2 ** 16, shftp: int = 7,
                    jinv_shift: int = 10) -> dict:
    """The line in FEEL's words with the Jacobian at the resolvers' angles, the computer
    in the engine (the module's docstring). Returns what :func:`run_rmrc` does (the
    ``commands`` those the computer wrote, ``damping_max`` and ``sigma_min`` at the
    resolvers' angles of each update)."""
    a = pack_arm(arm)
    q_start = np.asarray(q_start, float)
    n = q_start.size
    T = 1.0 / update_hz
    K = int(math.ceil(move_s * update_hz))
    settle = int(math.ceil(settle_s * update_hz))
    x = hand_line(displacement, move_s, np.arange(K + 1) * T)
    unit = np.where(np.arange(6) < 3, hand_lsb_in, joint_lsb_rad) / 2.0 ** shftp
    dx = np.rint(np.diff(x, axis=0) / unit).astype(np.int64)
    if np.any(np.abs(dx) > SIGN_BIT - 1):
        raise SettingError(f"move_s = {move_s:g}: a hand word per update does not fit 18 "
                           "bits (the line is too fast for its LSB)")
    profile = np.vstack([np.zeros((settle, 6), np.int64), dx]) & WORD_MASK
    scale = np.ones(6)
    scale[:3] = hand_lsb_in / joint_lsb_rad
    big6 = np.full(6, SIGN_BIT - 1, dtype=np.int64)
    z6 = np.zeros(6, dtype=np.int64)
    words = hand_memory(z6, np.zeros((6, 6), np.int64), np.zeros((n, 6), np.int64), z6,
                        z6, big6, z6, big6, np.full(n, SIGN_BIT - 1, np.int64), profile)
    iface = servos[0].interface.replace(update_hz=float(update_hz), shftp=int(shftp),
                                        rad_per_count=float(joint_lsb_rad), delay=False,
                                        noise_lb=0.0)
    ctrl = HandController(iface, words, 0, jinv_shift, (0.0,) * 6,
                          tuple(f"{j}.thc" for j in JOINTS), offsets=tuple(q_start),
                          command_word=True,
                          resolver=(tuple(f"{j}.th" for j in JOINTS), joint_lsb_rad,
                                    rule.length_in, rule.eps, rule.l_max, scale, a),
                          profile_updates=len(profile))
    model = build_arm_model(servos, a, JOINTS)
    z0 = model.initial_z()
    for j, name in enumerate(JOINTS):
        z0[model.index(f"{name}.th")] = q_start[j]
        z0[model.index(f"{name}.thc")] = q_start[j]
    sim = simulate(model, (settle + K) * T + tail_s, z0=z0, controller=ctrl)
    th = np.stack([sim.state(f"{name}.th") for name in JOINTS], axis=1)
    thc = np.stack([sim.state(f"{name}.thc") for name in JOINTS], axis=1)
    start = int(np.argmin(np.abs(sim.t - settle * T)))
    R0, _ = hand_pose(a, q_start)
    p0 = hand_pose(a, th[start])[1]
    err = path_errors(a, th[start:], p0, R0, displacement)
    lam_max, s_min = 0.0, math.inf
    for qk in th[start:start + K + 1]:
        lam, sv = damping(hand_jacobian_in_hand(a, np.rint(qk / joint_lsb_rad)
                                                * joint_lsb_rad), rule)
        lam_max, s_min = max(lam_max, lam), min(s_min, sv)
    span = (SIGN_BIT - 1) / 2.0 ** shftp * joint_lsb_rad
    cmd = RmrcCommands(sim.t[start:] - sim.t[start], thc[start:], lam_max, s_min,
                       bool(np.any(np.abs(thc - q_start) >= span)), math.nan)
    cmd_err = path_errors(a, thc[start:], hand_pose(a, thc[start])[1], R0, displacement)
    return {"commands": cmd, "t": sim.t[start:] - sim.t[start], "error_in": err,
            "command_error_in": cmd_err,
            "rate_rad_s": np.diff(thc[start:], axis=0) * update_hz,
            "final_hand_in": hand_pose(a, th[-1])[1] - p0,
            "target_hand_in": R0 @ np.asarray(displacement, float)[:3]}


#: One RMRC update for ``n`` joints, by part: (name, multiplies, divides, square roots,
#: other instructions, A/D conversions); ``n`` is replaced by its value in
#: :func:`rmrc_cycle_cost`. Each multiply or divide also costs the instructions around
#: it (load, the EAE operation, the binary point's shift, accumulate, store:
#: :data:`INSTRUCTIONS_PER_OPERATION`).
RMRC_PARTS = (
    # the operator's six hand-rate inputs, read as FEEL reads its force
    ("hand-rate A/D reads", lambda n: (0, 0, 0, 6 * 8, 6)),
    # sin and cos of each angle by a table and a linear interpolation
    ("sin, cos by table", lambda n: (2 * n, 0, 0, 2 * n * 12, 0)),
    # each joint's frame: a rotation about one axis changes 6 entries (2 products
    # each), the origin steps along one axis of the previous frame (3 products)
    ("frames (forward kinematics)", lambda n: (15 * n, 0, 0, 10 * n, 0)),
    # each column z_i x (p - o_i); then into the hand frame (R^T J, 2 x 3 x 3 x n)
    ("Jacobian columns", lambda n: (6 * n, 0, 0, 6 * n, 0)),
    ("Jacobian into the hand frame", lambda n: (18 * n, 0, 0, 0, 0)),
    ("scale translation rows", lambda n: (3 * n, 0, 0, 0, 0)),
    # J J^T, symmetric 6 x 6: 21 entries of n products
    ("J J^T", lambda n: (21 * n, 0, 0, 21 * 2, 0)),
    # the damping rule's smallest singular value: three steps of inverse iteration on
    # J J^T (two triangular solves, a normalisation)
    ("smallest singular value", lambda n: (3 * (36 + 6), 3 * 6, 3, 3 * 20, 0)),
    # Cholesky of J J^T + l^2 I (6^3 / 6 products, 15 divides, 6 roots), twice at most
    # (undamped, then damped)
    ("Cholesky (twice at most)", lambda n: (2 * 36, 2 * 15, 2 * 6, 2 * 30, 0)),
    ("triangular solves", lambda n: (36, 12, 0, 24, 0)),
    ("J^T y", lambda n: (6 * n, 0, 0, 0, 0)),
    # FEEL's INTGRL, SHFTP, CLIMIT and the D/A per joint (FEEL's own path, about 25)
    ("integrate, clamp, D/A per joint", lambda n: (0, 0, 0, 25 * n, 0)),
    ("loop overhead", lambda n: (0, 0, 0, 40, 0)),
)

#: Instructions around each EAE multiply or divide (load, operate, shift, add, store).
INSTRUCTIONS_PER_OPERATION = 5
#: Divides and instructions of one square root by Newton's steps from a table guess.
SQRT_DIVIDES, SQRT_INSTRUCTIONS = 3, 12


def rmrc_cycle_cost(n: int, instruction_us: float, multiply_us: float, divide_us: float,
                    adc_us: float) -> dict:
    """The counts of one update for ``n`` joints, per part and in total, and its time on
    a machine of the given timing, us (and the update rate it allows)."""
    parts, total = [], np.zeros(5)
    for name, f in RMRC_PARTS:
        mul, div, sqrt, instr, adc = f(n)
        div_all = div + SQRT_DIVIDES * sqrt
        instr_all = instr + INSTRUCTIONS_PER_OPERATION * (mul + div_all) \
            + SQRT_INSTRUCTIONS * sqrt
        row = np.array([mul, div_all, sqrt, instr_all, adc], float)
        total += row
        parts.append({"part": name, "multiplies": int(mul), "divides": int(div_all),
                      "instructions": int(instr_all), "adc": int(adc)})
    mul, div, _, instr, adc = total
    us = instr * instruction_us + mul * multiply_us + div * divide_us + adc * adc_us
    return {"parts": parts, "multiplies": int(mul), "divides": int(div),
            "instructions": int(instr), "adc": int(adc), "cycle_us": float(us),
            "max_update_hz": float(1e6 / us)}


def rmrc_summary(run: dict, **head) -> dict:
    """A line's figures: the largest and RMS path error of the hand, the computer's own
    command path's largest error, the end's error and whether the integrator saturated.

    Parameters
    ----------
    run : dict
        :func:`run_rmrc` or :func:`run_rmrc_closed`'s result.
    **head
        Fields the row starts with (its update rate, arithmetic, loop).

    Returns
    -------
    dict
    """
    err = run["error_in"]
    return {**head, "path_error_max_in": float(err.max()),
            "path_error_rms_in": float(np.sqrt(np.mean(err ** 2))),
            "command_path_error_max_in": float(run["command_error_in"].max()),
            "end_error_in": float(np.linalg.norm(run["final_hand_in"]
                                                 - run["target_hand_in"])),
            "integrator_saturated": run["commands"].integrator_saturated}


def near_singularity_runs(arm: ArmDescription, servos, start_elbow_deg: float,
                          end_radius_in: float, move_s: float, update_hz: float,
                          rule: DampingRule, settle_s: float, tail_s: float,
                          words: dict) -> list[dict]:
    """The radial line from the elbow at ``start_elbow_deg`` (the arm otherwise at zero)
    out to ``end_radius_in`` from the shoulder, below the reach: toward the straight
    elbow's singularity. Open and closed, damped by ``rule`` and undamped.

    Returns
    -------
    list of dict
        :func:`rmrc_summary` rows with ``damping``, ``loop``, the rule's largest damping,
        the least singular value, and the peak elbow and joint rates (rad/s).

    Raises
    ------
    SettingError
        If ``end_radius_in`` does not lie between the start's radius and the reach.
    """
    a = pack_arm(arm)
    q0 = np.radians([0.0, 0.0, start_elbow_deg, 0.0, 0.0, 0.0])
    R0, pw = hand_pose(a, q0)
    r0 = float(np.linalg.norm(pw))
    reach = arm.upper_arm_in + arm.forearm_in
    if not r0 < end_radius_in < reach:
        raise SettingError(f"singular_end_radius_in = {end_radius_in:g}: must lie between "
                           f"the start's {r0:.4g} in and the reach {reach:g} in")
    d = list(R0.T @ ((end_radius_in - r0) * pw / r0)) + [0.0, 0.0, 0.0]
    out = []
    for lmax in (rule.l_max, 0.0):
        rule_here = DampingRule(rule.eps, lmax, rule.length_in)
        for loop in ("open", "closed"):
            if loop == "open":
                r = run_rmrc(arm, servos, q0, d, move_s, update_hz, rule_here, True,
                             settle_s, tail_s, **words)
            else:
                r = run_rmrc_closed(arm, servos, q0, d, move_s, update_hz, rule_here,
                                    settle_s, tail_s, **words)
            peak = np.max(np.abs(r["rate_rad_s"]), axis=0)
            out.append(rmrc_summary(r, damping="damped" if lmax > 0 else "undamped",
                                    loop=loop, damping_max=r["commands"].damping_max,
                                    sigma_min=r["commands"].sigma_min,
                                    peak_elbow_rate_rad_s=float(peak[JOINTS.index("elbow")]),
                                    peak_joint_rate_rad_s=float(peak.max())))
    return out
