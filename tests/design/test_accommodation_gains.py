"""Accommodation gains by the FG rule per hand direction: the sampled contact loop."""

import numpy as np
import pytest

from hydroservo.arm import POPEYE
from hydroservo.design import accommodation_gains as ag
from hydroservo.design.rules import FORCE_GAIN_MARGIN_DB
from hydroservo.errors import DesignError
from hydroservo.model.arm_dynamics import pack_arm
from hydroservo.model.wrist_sensor import sensor_stiffness

A = pack_arm(POPEYE)
JOINT_K = np.array([4e5, 4e5, 2e5, 3e4, 3e4, 3e4])  # lbf in/rad, of the servos' order
POSES = {"extended": np.zeros(6), "elbow_90": np.radians([0, 0, 90, 0, 0, 0])}


def contact_loop_grows(a: float, n: int = 4000) -> bool:
    # x[n+1] = x[n] - a x[n-1]: the loop the rule's limit comes from, stepped.
    x0, x1 = 1.0, 1.0
    for _ in range(n):
        x0, x1 = x1, x1 - a * x0
    return abs(x1) > 1.0


def test_limit_is_where_the_stepped_contact_loop_turns_unstable():
    assert not contact_loop_grows(0.99)
    assert contact_loop_grows(1.01)


@pytest.mark.parametrize("pose", POSES)
def test_rule_keeps_the_margin_and_a_gain_at_the_limit_is_refused(pose):
    C = ag.arm_compliance_in_hand(A, POSES[pose], JOINT_K)
    kc = ag.contact_stiffness(sensor_stiffness(POPEYE), C)
    # In series with the arm, contact is softer than the sensor alone.
    assert np.all(kc <= np.diag(sensor_stiffness(POPEYE)) * (1 + 1e-12))
    T = 1 / 200.0
    G = ag.accommodation_gains(kc, 200.0)
    np.testing.assert_allclose(np.diag(G) * kc * T, 10 ** (-FORCE_GAIN_MARGIN_DB / 20))
    ag.check_gain_matrix(G, kc, 200.0, pose)
    bad = G.copy()
    bad[2, 2] = ag.stability_limit(kc, 200.0)[2]
    with pytest.raises(DesignError, match=f"lift.*{pose}|{pose}.*lift"):
        ag.check_gain_matrix(bad, kc, 200.0, pose)


def test_pose_changes_the_gain_through_the_arms_compliance():
    ks = sensor_stiffness(POPEYE)
    g = {p: np.diag(ag.accommodation_gains(ag.contact_stiffness(
        ks, ag.arm_compliance_in_hand(A, q, JOINT_K)), 200.0)) for p, q in POSES.items()}
    assert not np.allclose(g["extended"], g["elbow_90"])


def test_rmrc_inverse_is_the_inverse_away_from_singularities():
    J = ag.hand_jacobian_in_hand(A, np.radians([10, 20, 60, 10, 30, 10]))
    np.testing.assert_allclose(ag.rmrc_inverse(J, 0.0) @ J, np.eye(6), atol=1e-9)
