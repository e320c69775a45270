"""The hand-coordinate controller on one joint is FEEL: the rig's collision, bit for bit;
and a one-joint arm against a surface at its hand is the rig's collision to round-off."""

import dataclasses

import numpy as np

from hydroservo.catalog import load_parameters
from hydroservo.computer import feel as f
from hydroservo.computer.scaling import feel_memory
from hydroservo.model.arm_dynamics import JOINT_STRIDE
from hydroservo.sim import scenarios
from hydroservo.sim.arm_contact import arm_with_surface
from hydroservo.sim.arm_model import build_arm_model
from hydroservo.sim.hand_controller import HandController, hand_memory
from hydroservo.sim.hybrid import Mode
from hydroservo.sim.simulate import simulate


def one_joint_hand(feel_ctrl, axis, gain_shift=10, jinv_shift=8):
    """FEEL's words on hand axis ``axis``: gain 2**(gain_shift - force_shift), the
    identity Jacobian, the surface normal along that axis."""
    mem, _ = feel_ctrl.started()
    iface = feel_ctrl.interface
    G = np.zeros((6, 6), dtype=np.int64)
    G[axis, axis] = 2 ** (gain_shift - iface.force_shift)
    jinv = np.zeros((1, 6), dtype=np.int64)
    jinv[0, axis] = 2 ** jinv_shift

    def on_axis(name):
        w = np.zeros(6, dtype=np.int64)
        w[axis] = mem[getattr(f, name)]
        return w

    comrat = on_axis("COMRAT")
    # FEEL's first cycle steps COMRAT from 0 to its held word (feel_memory): the word held
    comrat[axis] = mem[f.INC]
    words = hand_memory(comrat, G, jinv, on_axis("BIAS"), on_axis("FEDBND"), on_axis("LIMITF"),
                        on_axis("DEDBND"), on_axis("LIMITR"), [mem[f.LIMITC]])
    normal = np.zeros(6)
    normal[axis] = 1.0
    return HandController(iface, words, gain_shift, jinv_shift, tuple(normal), ("thc",),
                          seed=feel_ctrl.seed)


def test_one_joint_is_the_rigs_collision_bitwise():
    p = load_parameters("worn-calibrated")
    s = scenarios.rig(p, 20, 0.4, 0.01, seed=3,
                      memory=feel_memory(20, 0.4, p.interface))
    rig = simulate(s)
    assert np.max(rig.output("F")) > 0  # it reached the barrier
    for axis in (0, 3):
        hand = simulate(s.model, s.t_end, z0=s.z0, schedule=s.schedule,
                        controller=one_joint_hand(s.controller, axis))
        np.testing.assert_array_equal(hand.z, rig.z)
        np.testing.assert_array_equal(hand.mode, rig.mode)


def test_one_joint_arm_at_a_surface_is_the_rigs_collision():
    # Same physics: the pressure and current limits off (the arm's joints have none), the
    # hand at the rig's radius R (J = R), the sensor KC/R along it, the link's inertia the
    # rig's I, no gravity; both integrated by RK4 at the same sub-step.
    p = load_parameters("worn-calibrated").replace(pressure_limit_psi=None,
                                                   current_limit_mA=None)
    barrier = 0.01
    s = scenarios.rig(p, 20, 0.4, barrier, seed=3, memory=feel_memory(20, 0.4, p.interface))
    servo = s.model.params
    # One revolute joint about z (the packed layout: axis at 0, rotation at 6, inertia at 19)
    a = np.zeros(1 + JOINT_STRIDE + 6)
    a[0] = 1
    a[1 + 2] = 1.0
    a[1 + 6:1 + 15] = np.eye(3).ravel()
    a[1 + 19:1 + 28] = np.diag([servo.I] * 3).ravel()
    J = np.zeros((6, 1))
    J[0, 0] = servo.R
    arm = arm_with_surface(build_arm_model([servo], a, ["j"]), J, np.array([[servo.I]]),
                           [0.0], np.eye(6)[0], servo.KC / servo.R, servo.R * barrier)
    hand = dataclasses.replace(one_joint_hand(s.controller, 0), da_inputs=("j.thc",))
    step = p.interface.period_s / 8
    got = simulate(arm, s.t_end, z0=arm.initial_z(), mode=Mode(), controller=hand,
                   method="rk4", rk4_step_s=step)
    rig = simulate(s.model, s.t_end, z0=s.z0, schedule=s.schedule, controller=s.controller,
                   method="rk4", rk4_step_s=step)
    F = rig.output("F")
    assert np.max(F) > 0
    np.testing.assert_array_equal(got.mode, rig.mode)
    np.testing.assert_allclose(got.output("F"), F, rtol=0, atol=1e-12 * np.max(F))
    np.testing.assert_allclose(got.state("j.th"), rig.state("th"), rtol=0,
                               atol=1e-12 * np.max(np.abs(rig.state("th"))))
