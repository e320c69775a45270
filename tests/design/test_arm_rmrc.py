"""RMRC's identities: in exact float arithmetic the commands follow the line to the
integration's error (first order in the update period); damped least squares is the
inverse far from singularities and bounded at one; the cost grows with the joints."""

from __future__ import annotations

import numpy as np

from hydroservo.arm import POPEYE
from hydroservo.design.accommodation_gains import hand_jacobian_in_hand
from hydroservo.design.arm_rmrc import (
    DampingRule,
    dls_inverse,
    path_errors,
    rmrc_commands,
    rmrc_cycle_cost,
)
from hydroservo.model.arm_dynamics import hand_pose, pack_arm

RULE = DampingRule(0.05, 0.05, 36.0)
ELBOW_90 = np.radians([0.0, 0.0, 90.0, 0.0, 0.0, 0.0])
LINE = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]


def test_float_rmrc_follows_the_line_to_the_integration_error():
    a = pack_arm(POPEYE)
    R0, p0 = hand_pose(a, ELBOW_90)
    err = [path_errors(a, rmrc_commands(a, ELBOW_90, LINE, 1.0, hz, RULE).q, p0, R0,
                       LINE).max() for hz in (100.0, 200.0)]
    # Euler's error halves with the step
    assert 1.8 < err[0] / err[1] < 2.2
    end = rmrc_commands(a, ELBOW_90, LINE, 1.0, 400.0, RULE).q[-1]
    np.testing.assert_allclose(hand_pose(a, end)[1] - p0, R0 @ np.array(LINE[:3]),
                               atol=5 * err[1])


def test_dls_is_the_inverse_far_from_singularities():
    J = hand_jacobian_in_hand(pack_arm(POPEYE), ELBOW_90)
    inv, lam, _ = dls_inverse(J, RULE)
    assert lam == 0.0
    np.testing.assert_allclose(inv, np.linalg.inv(J), rtol=1e-9, atol=1e-12)


def test_dls_is_bounded_at_a_singularity():
    J = hand_jacobian_in_hand(pack_arm(POPEYE), np.zeros(6))  # extended: reach singular
    inv, lam, s = dls_inverse(J, RULE)
    assert s < RULE.eps and 0.0 < lam <= RULE.l_max and np.all(np.isfinite(inv))


def test_cycle_cost_grows_with_the_joints_and_the_timing():
    six, three = (rmrc_cycle_cost(n, 1.85, 10.0, 12.0, 20.0) for n in (6, 3))
    assert six["multiplies"] > three["multiplies"] and six["cycle_us"] > three["cycle_us"]
    assert six["max_update_hz"] == 1e6 / six["cycle_us"]


def _words_of_rule(a, q, scale, shift):
    inv, _, _ = dls_inverse(hand_jacobian_in_hand(a, q), RULE)
    return np.rint(inv * scale[None, :] * 2.0 ** shift)


def test_the_engines_inverse_words_are_the_rules_at_the_resolvers_angles():
    # The hand controller's compiled damped inverse (the closed loop's) is the design
    # rule's, word for word up to the last word's rounding, regular and singular.
    from hydroservo.sim.hand_controller import dls_inverse_words

    a = pack_arm(POPEYE)
    scale = np.array([36.5] * 3 + [1.0] * 3)
    rng = np.random.default_rng(1)
    for q in (ELBOW_90, np.zeros(6), rng.uniform(-1.0, 1.0, 6)):
        out = np.zeros((6, 6), dtype=np.int64)
        dls_inverse_words(a, q, RULE.length_in, RULE.eps, RULE.l_max, scale, 10, out)
        assert np.max(np.abs(out - _words_of_rule(a, q, scale, 10))) <= 1


def test_the_closed_loop_takes_the_jacobian_where_the_resolvers_read_the_arm():
    # One update of the hand controller with the arm away from its command: the inverse
    # Jacobian in memory is the rule's at the resolvers' words of the arm's angles, the
    # operator's table row is the rate, and the command is the pose plus UPCOM's LSBs.
    from types import SimpleNamespace

    from hydroservo.computer.pdp9 import to_signed
    from hydroservo.computer.rig_interface import RigInterface
    from hydroservo.sim.hand_controller import HandController, hand_engine_update, hand_memory

    a = pack_arm(POPEYE)
    lsb = 2 * np.pi / 2 ** 16
    scale = np.array([0.0035 / lsb] * 3 + [1.0] * 3)
    names = [f"j{k}.{s}" for s in ("th", "thc") for k in range(6)]
    model = SimpleNamespace(index=names.index)
    big = np.full(6, 2 ** 17 - 1, dtype=np.int64)
    z6 = np.zeros(6, dtype=np.int64)
    profile = np.array([[40, 0, 0, 0, 0, 0], [0, 40, 0, 0, 0, 0]], dtype=np.int64)
    mem0 = hand_memory(z6, np.zeros((6, 6), np.int64), np.zeros((6, 6), np.int64), z6, z6,
                       big, z6, big, big, profile)
    ctrl = HandController(RigInterface(update_hz=200.0, rad_per_count=lsb), mem0, 0, 10,
                          (0.0,) * 6, tuple(f"j{k}.thc" for k in range(6)),
                          offsets=tuple(ELBOW_90), command_word=True,
                          resolver=(tuple(f"j{k}.th" for k in range(6)), lsb, RULE.length_in,
                                    RULE.eps, RULE.l_max, scale, a), profile_updates=2)
    ints, reals, mem, _, _ = ctrl.engine_arrays(model, 10)
    q_arm = ELBOW_90 + np.array([0.0, 0.01, -0.02, 0.0, 0.003, 0.0])
    z = np.concatenate([q_arm, ELBOW_90, [1.0]])
    hand_engine_update(ints, reals, mem, 0.0, 0.0, z)
    jinv = mem[42:78].reshape(6, 6)
    read = np.rint(q_arm / lsb) * lsb
    assert np.max(np.abs(jinv - _words_of_rule(a, read, scale, 10))) <= 1
    assert np.max(np.abs(jinv - _words_of_rule(a, ELBOW_90, scale, 10))) > 10
    assert mem[0] == 40  # COMRAT: the table's first row
    upcom = [to_signed(w) for w in mem[6 + 36 + 36 + 30 + 6 + 6:6 + 36 + 36 + 30 + 6 + 12]]
    assert any(upcom)
    np.testing.assert_allclose(z[6:12], ELBOW_90 + np.array(upcom) * lsb, rtol=0,
                               atol=1e-15)
