"""The arm's model for the engine: :func:`build_arm_model`, six joint servos and the arm's
dynamics as one :class:`~hydroservo.sim.hybrid.HybridModel` (``plant = "arm"``).

It goes through :func:`~hydroservo.sim.simulate.simulate` and
:func:`~hydroservo.sim.batch.simulate_batch` as the rig's models do (the same loop, guards,
batches); ``sim/arm_plant.py`` holds its compiled right-hand side with linear joints,
``sim/arm_nonlinear.py`` with the rig's nonlinear servo on every joint.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import SettingError
from ..lazy import lazy_import
from ..model.arm_pinocchio import pin
from ..model.physics import PHYSICS_FIELDS, STOP_OVERRUN_TORQUES
from ..params import ParameterSet
from .arm_nonlinear import arm_servo_par
from .arm_plant import ARM_PAR_HEAD, arm_joint_torques, arm_layout
from .blocks import PLANT_ARM, PLANT_ARM_SERVO
from .hybrid import HybridModel, Mode, build_model

# the reference run only (scipy loads its integrate, and with it optimize, when first
# read): a sweep of the arm imports neither
scipy = lazy_import("scipy")

__all__ = ["arm_reference", "build_arm_model", "joint_rows"]


def joint_rows(model: HybridModel, joint: str) -> dict[str, int]:
    """The arm's ``z`` indices of one joint's states and inputs, by their loop names."""
    prefix = f"{joint}."
    return {n[len(prefix):]: k for k, n in enumerate(model.states + model.inputs)
            if n.startswith(prefix)}


def build_arm_model(joint_sets: Sequence[ParameterSet], packed_arm: np.ndarray,
                    joint_names: Sequence[str],
                    rated_torque_lb_in: Sequence[float] | None = None) -> HybridModel:
    """The arm with a servo on each joint, for the engine.

    Parameters
    ----------
    joint_sets : sequence of ParameterSet
        Each joint's servo, sized (its ``I`` the joint's inertia the loop was designed
        for; its ``D``, ``KS``, ``RL``, ``C``, valve and gains its own), all of one
        ``plant``. ``"linear"``: the thesis's plant, without the ideal pressure and
        current limits (one mode, no guards). ``"nonlinear"``: the rig's nonlinear servo
        on every joint (:mod:`hydroservo.sim.arm_nonlinear`: orifices between ``Ps`` and
        ``Pr``, the spool's opening capped at ``current_limit_mA``, chambers floored at the
        vapour pressure, leakage, relief, the vane's stops; no backlash), each joint's
        states then with its ``P_mean`` and its outputs with ``P1, P2``.
    packed_arm : np.ndarray
        :func:`hydroservo.model.arm_dynamics.pack_arm` of the arm (and its load).
    joint_names : sequence of str
        The joints' names, in the chain's order: the states are ``"<joint>.th"`` and so on.
    rated_torque_lb_in : sequence of float, optional
        Each joint's rated torque, for the nonlinear plant's broken stop: a vane pressed
        into its stop by more than ``STOP_OVERRUN_TORQUES`` of the joint's own rated
        torques has left its travel (default: the rig's actuator's, as its servo has it).

    Returns
    -------
    HybridModel
        One free mode, no guards; ``z = [every joint's states; every joint's inputs; 1]``.

    Raises
    ------
    SettingError
        If the sets are not one per joint of the packed arm, of different plants, or
        nonlinear with backlash.
    """
    n = int(packed_arm[0])
    if len(joint_sets) != n or len(joint_names) != n:
        raise SettingError(f"the arm has {n} joints but {len(joint_sets)} servo parameter "
                           f"sets and {len(joint_names)} names were given: one per joint")
    plants = {p.plant for p in joint_sets}
    if len(plants) != 1:
        raise SettingError(f"the arm's joints are of one plant, not {sorted(plants)}")
    if plants == {"nonlinear"}:
        return _nonlinear_arm(joint_sets, packed_arm, joint_names, rated_torque_lb_in)
    loops = []
    for p in joint_sets:
        # One mode: free, no barrier, no ideal limits (the arm's travel has no barrier).
        loops.append(build_model(p.replace(pressure_limit_psi=None, current_limit_mA=None),
                                 "servo"))
    blocks = _joint_blocks(loops, joint_names)
    nz = len(blocks.states) + len(blocks.inputs) + 1
    rates = [float(np.max(np.abs(np.linalg.eigvals(m.M[free][:len(m.states), :len(m.states)]))))
             for m, free in zip(loops, blocks.free, strict=True)]
    inertias = np.array([p.I for p in joint_sets], dtype=float)
    stiffest = max(rates)
    head = np.array([n, 0.0, stiffest])
    par = np.concatenate([head, inertias, blocks.torque_rows.ravel(), packed_arm])
    par[1] = ARM_PAR_HEAD + n + n * nz
    return _free_arm_model(blocks, PLANT_ARM, np.concatenate([blocks.th_idx, blocks.w_idx]),
                           par, stiffest)


def _nonlinear_arm(joint_sets: Sequence[ParameterSet], packed_arm: np.ndarray,
                   joint_names: Sequence[str],
                   rated_torque_lb_in: Sequence[float] | None) -> HybridModel:
    """:func:`build_arm_model` with the rig's nonlinear servo on every joint: each joint's
    loop is the rig's nonlinear model's free mode (its ``dP`` and ``P_mean`` rows the
    plant's), its physics parameters the rig's, the column reading its ``dP`` moved to
    the arm's ``z``."""
    n = int(packed_arm[0])
    loops = []
    for name, p in zip(joint_names, joint_sets, strict=True):
        if p.backlash_rad > 0.0:
            raise SettingError(f"joint {name}: backlash_rad = {p.backlash_rad:g}; the arm's "
                               "nonlinear joints model none (POPEYE's actuators have no "
                               "internal seals, Table 2-1: no vane-seal backlash)")
        loops.append(build_model(p, "servo", plant="nonlinear"))
    blocks = _joint_blocks(loops, joint_names)
    nz = len(blocks.states) + len(blocks.inputs) + 1
    phys_idx = np.empty((n, 5), dtype=np.int64)
    n_fields = loops[0].physics.array.shape[0]
    servo_pars = np.zeros((n, n_fields + nz))
    for j, (m, w) in enumerate(zip(loops, blocks.where, strict=True)):
        phys_idx[j] = w[m.phys_idx]
        servo_pars[j, :n_fields] = m.phys_par[:n_fields]
        if rated_torque_lb_in is not None:  # the joint's own rated torque breaks its stop
            servo_pars[j, PHYSICS_FIELDS.index("stop_overrun")] = (
                STOP_OVERRUN_TORQUES * rated_torque_lb_in[j] / m.physics.K_stop)
        servo_pars[j, n_fields + w] = m.phys_par[n_fields:]  # the rows that read its dP
    inertias = np.array([p.I for p in joint_sets], dtype=float)
    idx, par = arm_servo_par(inertias, blocks.torque_rows, servo_pars, packed_arm,
                             blocks.th_idx, blocks.w_idx, phys_idx)
    return _free_arm_model(blocks, PLANT_ARM_SERVO, idx, par,
                           max(m.stiffest_rate for m in loops))


@dataclass(frozen=True)
class _JointBlocks:
    """The joints' loops laid side by side in the arm's ``z``: the states, inputs and
    each loop's place ``where``; the free mode's matrix with the joints' accelerations
    left to the arm's dynamics; the outputs and their rows; each joint's torque row (its
    ``th_dot`` row: ``I`` times the joint's own acceleration), angle and rate indices."""

    states: tuple
    inputs: tuple
    where: list
    free: list
    M: np.ndarray
    outputs: tuple
    C_rows: list
    torque_rows: np.ndarray
    th_idx: np.ndarray
    w_idx: np.ndarray


def _joint_blocks(loops, joint_names) -> _JointBlocks:
    """The part both builders share (:class:`_JointBlocks`)."""
    n = len(loops)
    states, inputs, where = arm_layout(loops, joint_names)
    nz = len(states) + len(inputs) + 1
    M = np.zeros((1, nz, nz))
    outputs, C_rows, frees = [], [], []
    torque_rows = np.zeros((n, nz))
    th_idx = np.empty(n, dtype=np.int64)
    w_idx = np.empty(n, dtype=np.int64)
    for j, (name, m, w) in enumerate(zip(joint_names, loops, where, strict=True)):
        free = m.mode_index(Mode())
        frees.append(free)
        Mj = m.M[free]
        M[0][np.ix_(w, w)] += Mj
        td = m.index("th_dot")
        th_idx[j], w_idx[j] = w[m.index("th")], w[td]
        torque_rows[j, w] = Mj[td]
        for o, out in enumerate(m.outputs):
            outputs.append(f"{name}.{out}")
            row = np.zeros(nz)
            row[w] = m.C[free, o]
            C_rows.append(row)
    M[0, w_idx, :] = 0.0  # the arm's dynamics gives the joints' accelerations
    M[0, -1, -1] = 0.0
    return _JointBlocks(states, inputs, where, frees, M, tuple(outputs), C_rows,
                        torque_rows, th_idx, w_idx)


def _free_arm_model(blocks: _JointBlocks, plant_kind: int, phys_idx: np.ndarray,
                    phys_par: np.ndarray, stiffest: float) -> HybridModel:
    """The arm as the engine's model: one free mode, no guards, the plant's block."""
    M = blocks.M
    nz = M.shape[1]
    norm = float(np.max(np.sum(np.abs(M[0]), axis=0)))
    return HybridModel(
        states=blocks.states, inputs=blocks.inputs, outputs=blocks.outputs,
        modes=(Mode(),), M=M, C=np.array(blocks.C_rows)[None], guards=np.zeros((1, 0, nz)),
        n_guards=np.zeros(1, dtype=np.int64), guard_target=np.zeros((1, 0), dtype=np.int64),
        guard_clamp=np.zeros((1, 0), dtype=np.int64), guard_value=np.zeros((1, 0)),
        nl_b=np.zeros(nz), nl_c=np.zeros(nz), nl_law=(0, 1.0, 0.0, np.inf, 0.0),
        scale=np.ones((1, nz)), M_balanced=M.copy(), norm=norm, params=None,
        loop="servo", plant_kind=plant_kind, phys_idx=phys_idx, phys_par=phys_par,
        stiffest_rate=stiffest)


def arm_reference(model: HybridModel, pin_model, t_end: float, dt: float, z0: np.ndarray,
                  schedule: Sequence[tuple[float, str, float]] = (), rtol: float = 1e-10,
                  atol: float = 1e-12, method: str = "DOP853"):
    """The arm's run by ``scipy.integrate.solve_ivp`` restarted at every step, on the same
    equations with pinocchio's forward dynamics (``pin.aba``) in place of the compiled one:
    the engine's independent check (as :mod:`hydroservo.sim.reference` is the rig's).

    Parameters
    ----------
    model : HybridModel
        From :func:`build_arm_model`.
    pin_model : pinocchio.Model
        The same arm (:func:`hydroservo.model.arm_pinocchio.build_model`).
    t_end, dt : float
        Duration and step, s (the held inputs change only at steps).
    z0 : np.ndarray
    schedule : list of (time_s, input_name, value)
        Held inputs written at the steps (rounded to the grid), as the engine writes them.
    rtol, atol : float
    method : str
        solve_ivp's method.

    Returns
    -------
    t : np.ndarray
        The steps' times, s.
    z : np.ndarray
        ``z`` at every step, ``(n_steps + 1, nz)``.
    seconds : float
        The integration's wall time (the restarts included, the set-up not).
    """
    M = model.M[0]
    idx, par = model.phys_idx, model.phys_par
    n = int(par[0])
    data = pin_model.createData()

    def rhs(t, y):
        out = M @ y
        tau = arm_joint_torques(np.ascontiguousarray(y), idx, par)
        qdd = pin.aba(pin_model, data, y[idx[:n]], y[idx[n:]], tau)
        out[idx[n:]] += qdd
        return out

    n_steps = int(round(t_end / dt))
    events = sorted(schedule, key=lambda e: e[0])
    at = {}
    for t_s, name, value in events:
        at.setdefault(int(round(t_s / dt)), []).append((model.index(name), value))
    z = np.array(z0, dtype=float)
    out = np.empty((n_steps + 1, model.nz))
    start = time.perf_counter()
    for k in range(n_steps + 1):
        for i, v in at.get(k, ()):
            z[i] = v
        out[k] = z
        if k == n_steps:
            break
        sol = scipy.integrate.solve_ivp(rhs, (k * dt, (k + 1) * dt), z, method=method, rtol=rtol,
                                  atol=atol)
        z = sol.y[:, -1].copy()
    return np.arange(n_steps + 1) * dt, out, time.perf_counter() - start
