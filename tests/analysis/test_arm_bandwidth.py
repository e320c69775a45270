"""The hand's bandwidth per direction: with the joints decoupled it is each joint's own
closed loop's; a direction outside the Jacobian's range is singular, not a number."""

from __future__ import annotations

import numpy as np

from hydroservo.analysis import arm_bandwidth as bw
from hydroservo.arm import POPEYE
from hydroservo.model.arm_servos import size_arm
from hydroservo.params import NOMINAL


def test_decoupled_joint_direction_is_the_joints_own_closed_loop():
    servos = [r.params for r in size_arm(POPEYE, NOMINAL)][:2]
    M = np.diag([p.I for p in servos])
    A, B, C = bw.coupled_command_matrices(servos, M, np.zeros((2, 2)))
    f = bw.frequency_grid_hz(0.1, 1000.0, 400)
    for k, p in enumerate(servos):
        hand = bw.bandwidth_and_phase90(bw.hand_direction_system(A, B, C, np.eye(2), k), f)
        own = bw.bandwidth_and_phase90(bw.joint_closed_loop(p), f)
        np.testing.assert_allclose(hand, own, rtol=1e-9)


def test_a_zero_row_is_a_singular_direction():
    J = np.array([[0.0, 0.0], [1.0, 2.0]])
    assert bw.singular_directions(J) == [0]
    assert bw.singular_directions(np.eye(2)) == []
