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
