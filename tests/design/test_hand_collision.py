"""The arm's hand collision through the engine: at rest in contact, FEEL's identity
(rate = COMRAT - G F) holds per hand direction."""

import math

import pytest

from hydroservo.arm import ArmDescription
from hydroservo.catalog import load_parameters
from hydroservo.design import rules
from hydroservo.design.hand_collision import hand_collision


@pytest.mark.slow
@pytest.mark.parametrize("direction", ["reach", "lift", "turn"])
def test_steady_force_is_rate_over_gain(direction):
    q0 = [0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0]
    m = hand_collision(ArmDescription(), load_parameters("nominal"), q0, direction, True,
                       1.0, 0.1, 1.0, rules.PG_TARGET_ZETA)["metrics"]
    assert m["contact"]
    # The window's mean of a hunt about the equilibrium lies within its half ripple (and
    # the A/D's two counts).
    tol = max(0.5 * m["ripple_lb"], 2 * m["units_per_count"])
    assert abs(m["steady_force_lb"] - m["predicted_steady_force_lb"]) <= tol
