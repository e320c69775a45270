"""POPEYE's gross-motion task (question 2): the fully extended, unloaded arm swept 90 deg
in elevation, stop to stop, with gravity, by a step command and by a trajectory planned
within the actuators' limits; and a lower bound from physics.

The sweep runs from ``-45`` to ``+45`` deg of shoulder elevation (the joint's excursion is
+-60 deg, so a 90 deg sweep centred on the horizontal, where gravity's torque is largest,
is the one that fits), every other joint held at zero (extended, wrist straight). Each
joint's servo is sized (:mod:`hydroservo.model.arm_servos`) and its gains set
(:mod:`hydroservo.design.arm_gains`) at the design pose, at the inertia ``gains_at`` names
(:data:`hydroservo.design.arm_bandwidth.GAINS_AT`; default ``free``, ``1/(M^-1)_ii``: the
coupled arm designed at ``M_ii`` is unstable, popeye-gains); the arm runs through the
engine (:mod:`hydroservo.sim.arm_model`) on the template's plant: ``linear`` (no supply
limit: a run beyond the supply is flagged) or ``nonlinear`` (the rig's nonlinear servo on
every joint: the orifices, the valve's opening and the vapour floor; a braking chamber can
still rise above the supply, bounded only by a relief). ``docs/popeye.md`` and
``docs/engine.md`` have the reasoning.

The planned trajectory is a quintic (rest to rest, zero acceleration at both ends) whose
duration is the least for which the rigid arm's inverse dynamics ``tau = M(q) qdd +
b(q, qd)`` keeps every joint within its rated torque (equivalently its rated load
pressure ``T / D``, the supply less the valve's drop) and its rate within the rated speed
(the rated flow ``D w_r``); the limit that is tight at that duration binds.

The lower bound: no motion of the joint does better than bang-bang at the largest
acceleration any admissible torque can give, ``(T_rated + max|g|) / I`` (gravity helping),
with the rate limited to the rated speed: so the bound holds for every trajectory. The
figure "bang-bang at rated torque against gravity", ``(T_rated - max|g|) / I`` each way,
is given beside it (the issue's reading; it is not a bound, gravity helps half the way).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis import arm_linear
from ..arm import ACTUATOR_GROUP, JOINTS, ArmDescription
from ..errors import SettingError
from ..model.arm_dynamics import bias_torques, mass_matrix, pack_arm
from ..params import ParameterSet
from ..sim.arm_model import build_arm_model
from ..sim.arm_nonlinear import arm_servo_torques
from ..sim.arm_plant import arm_joint_torques
from ..sim.simulate import simulate
from .arm_bandwidth import arm_servos

__all__ = ["ELEVATION", "SETTLED_SHARE", "SWEEP_DEG", "TaskRun", "bang_bang_times", "plan_sweep",
           "quintic", "run_task", "task_time"]

#: The swept joint, and the sweep's ends, deg.
ELEVATION = "shoulder_elevation"
SWEEP_DEG = (-45.0, 45.0)


def quintic(tau):
    """The rest-to-rest quintic ``s(tau)``, its first and second derivatives, ``tau`` in
    [0, 1]."""
    t = np.clip(tau, 0.0, 1.0)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    ds = 30 * t**2 - 60 * t**3 + 30 * t**4
    dds = 60 * t - 180 * t**2 + 120 * t**3
    return s, ds, dds


def _rated(arm: ArmDescription):
    torque = np.array([getattr(arm, f"{ACTUATOR_GROUP[j]}_torque_lb_in") for j in JOINTS])
    D = np.array([getattr(arm, f"{ACTUATOR_GROUP[j]}_D") for j in JOINTS])
    return torque, D, arm.rated_speed_rad_s


def _plan_peaks(a, q0, dq, T, n=201):
    """Peak |torque| per joint and peak |rate| of the quintic of duration T."""
    s, ds, dds = quintic(np.linspace(0.0, 1.0, n))
    peak_tau = np.zeros(len(q0))
    peak_rate = float(np.max(np.abs(dq)) * np.max(np.abs(ds)) / T)
    for k in range(n):
        q = q0 + dq * s[k]
        qd = dq * ds[k] / T
        qdd = dq * dds[k] / T**2
        tau = mass_matrix(a, q) @ qdd + bias_torques(a, q, qd)
        peak_tau = np.maximum(peak_tau, np.abs(tau))
    return peak_tau, peak_rate


def plan_sweep(arm: ArmDescription, q0: np.ndarray, q1: np.ndarray):
    """The least duration of the quintic from ``q0`` to ``q1`` within the rated torques
    and speed, the limit that binds there, and the peaks at it.

    Raises
    ------
    SettingError
        When no duration holds the arm within its rated torque (gravity alone exceeds it).
    """
    a = pack_arm(arm)
    torque, _, speed = _rated(arm)
    dq = q1 - q0

    def ok(T):
        tau, rate = _plan_peaks(a, q0, dq, T)
        return bool(np.all(tau <= torque) and rate <= speed)

    hi = 0.05
    while not ok(hi):
        hi *= 2.0
        if hi > 1e3:
            raise SettingError("the planned sweep: no duration up to 1000 s keeps the arm "
                               "within its rated torques (gravity alone exceeds them)")
    lo = hi / 2.0
    while lo > 1e-3 and ok(lo):
        lo /= 2.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    tau, rate = _plan_peaks(a, q0, dq, hi)
    use_torque = tau / torque
    use_rate = rate / speed
    if use_rate >= use_torque.max():
        binding = f"flow ({ELEVATION.replace('_', ' ')} at its rated speed)"
    else:
        j = int(np.argmax(use_torque))
        binding = f"torque ({JOINTS[j].replace('_', ' ')} at its rated torque)"
    return hi, binding, tau, rate


def bang_bang_times(arm: ArmDescription, q_mid: np.ndarray, sweep_rad: float):
    """The lower bound and the against-gravity bang-bang time of the elevation's sweep,
    s, and the joint's inertia about its axis (lbf in s^2)."""
    a = pack_arm(arm)
    k = JOINTS.index(ELEVATION)
    inertia = float(mass_matrix(a, q_mid)[k, k])
    torque, _, speed = _rated(arm)
    g_max = 0.0
    for x in np.linspace(-0.5, 0.5, 101) * sweep_rad:
        q = q_mid.copy()
        q[k] += x
        g_max = max(g_max, abs(float(bias_torques(a, q, np.zeros(len(q)))[k])))

    def bang(acc):
        if acc <= 0:
            return math.inf
        t_acc = math.sqrt(sweep_rad / acc)
        if acc * t_acc <= speed:
            return 2.0 * t_acc
        return sweep_rad / speed + speed / acc

    return (bang((torque[k] + g_max) / inertia), bang((torque[k] - g_max) / inertia),
            inertia, g_max)


#: A run's task time counts only if it stays within the tolerance for its last tenth at
#: least (else the run ended before the motion settled: no time is given).
SETTLED_SHARE = 0.1


def task_time(t: np.ndarray, x: np.ndarray, target: float, tol: float) -> float | None:
    """The time from which ``|x - target| <= tol`` to the end of the run; None if it is
    not within the tolerance over the run's last :data:`SETTLED_SHARE` at least."""
    outside = np.abs(x - target) > tol
    if np.any(outside[t >= t[-1] * (1.0 - SETTLED_SHARE)]):
        return None
    if not outside.any():
        return 0.0
    last = int(np.nonzero(outside)[0][-1])
    return float(t[last + 1])


@dataclass
class TaskRun:
    """One run of the sweep: its task time, peaks per joint and the traces
    (``peak_pressure_psi`` the load pressure's ``|dP|``; the chambers' highest and lowest
    gauge pressures with the nonlinear plant, None with the linear one, which has none)."""

    task_time_s: float | None
    peak_torque_lb_in: np.ndarray
    peak_flow_in3_s: np.ndarray
    peak_pressure_psi: np.ndarray
    t: np.ndarray
    elevation_rad: np.ndarray
    command_rad: np.ndarray
    elevation_torque_lb_in: np.ndarray
    elevation_dP_psi: np.ndarray
    chamber_max_psi: np.ndarray | None = None
    chamber_min_psi: np.ndarray | None = None


def _run(model, D, z0, schedule, t_end, dt, target, tol, command):
    sim = simulate(model, t_end, dt, z0, schedule=schedule)
    nonlinear = "P1" in {o.split(".")[-1] for o in model.outputs}
    torques = arm_servo_torques if nonlinear else arm_joint_torques
    tau = np.array([torques(z, model.phys_idx, model.phys_par) for z in sim.z])
    dP = np.stack([sim.state(f"{j}.dP") for j in JOINTS], axis=1)
    rate = np.stack([sim.state(f"{j}.th_dot") for j in JOINTS], axis=1)
    el = sim.state(f"{ELEVATION}.th")
    k = JOINTS.index(ELEVATION)
    chambers = {}
    if nonlinear:  # the records show the chambers at their floored pressures
        both = np.stack([np.stack([sim.output(f"{j}.P1"), sim.output(f"{j}.P2")], axis=1)
                         for j in JOINTS], axis=2)  # (t, chamber, joint)
        chambers = {"chamber_max_psi": both.max(axis=(0, 1)),
                    "chamber_min_psi": both.min(axis=(0, 1))}
    return TaskRun(task_time(sim.t, el, target, tol), np.max(np.abs(tau), axis=0),
                   np.max(np.abs(rate * D), axis=0), np.max(np.abs(dP), axis=0), sim.t, el,
                   command(sim.t), tau[:, k], dP[:, k], **chambers)


def run_task(arm: ArmDescription, template: ParameterSet, tolerance_deg: float,
             duration_s: float, update_hz: float, zeta: float, gains_at: str = "free"):
    """The step and the planned sweep through the engine, and the bounds.

    ``template.plant`` chooses the joints' plant; ``gains_at`` where their gains are
    designed (:func:`hydroservo.design.arm_bandwidth.arm_servos`).

    Returns
    -------
    dict
        ``step`` and ``planned`` (:class:`TaskRun`), ``plan_s``, ``binding_limit``,
        ``lower_bound_s``, ``against_gravity_s``, ``inertia``, ``gravity_max_lb_in``, and
        ``coupled``: the linearised coupled arm with these gains, at rest at the sweep's
        two ends (:func:`hydroservo.analysis.arm_linear.summarise_poles` of the less
        stable end, with ``pose_deg``).
    """
    k = JOINTS.index(ELEVATION)
    q_mid = np.zeros(len(JOINTS))
    start, end = (math.radians(x) for x in SWEEP_DEG)
    q0, q1 = q_mid.copy(), q_mid.copy()
    q0[k], q1[k] = start, end
    sets = arm_servos(arm, template, zeta, gains_at)
    torque, D, _ = _rated(arm)
    model = build_arm_model(sets, pack_arm(arm), JOINTS, torque)
    dt = 1.0 / update_hz
    tol = math.radians(tolerance_deg)
    name = f"{ELEVATION}.thc"
    z0 = model.initial_z()
    z0[model.index(f"{ELEVATION}.th")] = start
    # at rest against gravity: each joint's command and its pressure hold the arm
    # (the servos' droop then settles within the first steps)
    z0[model.index(name)] = start
    step = _run(model, D, z0, [(0.0, name, end)], duration_s, dt, end, tol,
                lambda t: np.full_like(t, end))
    plan_s, binding, plan_tau, plan_rate = plan_sweep(arm, q0, q1)
    n_plan = int(math.ceil(plan_s / dt))
    times = np.arange(n_plan + 1) * dt
    s, _, _ = quintic(times / plan_s)
    schedule = [(float(t), name, float(start + (end - start) * x)) for t, x in zip(
        times, s, strict=True)]

    def planned_command(t):
        return start + (end - start) * quintic(t / plan_s)[0]

    planned = _run(model, D, z0, schedule, duration_s, dt, end, tol, planned_command)
    lower, against, inertia, g_max = bang_bang_times(arm, q_mid, end - start)
    # Whether the arm these gains close is stable where the sweep starts and ends: an
    # unstable arm's times are not the arm's (reported as such, not as numbers).
    linear_sets = [s if s.plant == "linear" else s.replace(plant="linear") for s in sets]
    ends = []
    for q in (q0, q1):
        summary = arm_linear.summarise_poles(arm_linear.coupled_poles(linear_sets,
                                                                      pack_arm(arm), q))
        ends.append({**summary, "pose_deg": [float(x) for x in np.degrees(q)]})
    coupled = max(ends, key=lambda e: e["max_real_rad_s"])
    return {"step": step, "planned": planned, "plan_s": plan_s, "binding_limit": binding,
            "coupled": coupled,
            "plan_peak_torque_lb_in": plan_tau, "plan_peak_rate_rad_s": plan_rate,
            "lower_bound_s": lower, "against_gravity_s": against, "inertia": inertia,
            "gravity_max_lb_in": g_max}
