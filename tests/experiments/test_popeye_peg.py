"""popeye-peg: bad input refused; the insertion's physics and Whitney's verdicts."""

from __future__ import annotations

import pytest

from hydroservo.errors import DesignError, ParameterError, SettingError
from hydroservo.experiments import run_experiment

pytest.importorskip("mujoco")


def test_a_peg_larger_than_its_hole_and_negative_friction_are_refused():
    with pytest.raises(ParameterError, match="smaller than the hole"):
        run_experiment("popeye-peg", overrides={"peg_diameter_in": "1.01"})
    with pytest.raises(SettingError, match="friction"):
        run_experiment("popeye-peg", overrides={"friction": "-0.1"})
    with pytest.raises(ParameterError, match="sensor_force_full_scale_lb"):
        run_experiment("popeye-peg", overrides={"sensor_force_full_scale_lb": "0"})
    # The rule keeps 10 dB (a factor 3.16) below each direction's limit: 4x crosses it.
    with pytest.raises(DesignError, match="elbow_90.*unstable"):
        run_experiment("popeye-peg", overrides={"gain_scale": "4"})


@pytest.mark.slow
def test_a_support_that_cannot_turn_stalls_in_two_point_contact_feels_law_turns_it_in():
    # theta0 = 0.05 rad is beyond c/mu (0.0066 at mu = 0.6), so Whitney predicts wedging.
    # Held at its tilt, the peg stalls in two-point contact at l/d < mu (the classifier's
    # "wedged"). Caveat (docs/popeye-fine-motion.md): MuJoCo's friction here is far below
    # mu N, so the stall comes from the stiff angular support, not from friction holding
    # it; the test checks the stall and the classification, not Coulomb wedging. FEEL's
    # law on the moment turns the hand and the same case goes in.
    case = {"angle_error_rad": "0.05", "friction": "0.6", "duration_s": "3.0"}
    still = run_experiment("popeye-peg", overrides={**case,
                                                    "angular_accommodation": "false"})
    m = still.metrics
    assert m["whitney_wedging_predicted"]
    assert m["wedged"] and not m["inserted"]
    assert m["final_depth_in"] / 1.0 < 0.6  # stalled where l/d < mu
    # The stiff angular support's couple is beyond the sensor's torque full scale.
    assert m["sensor_overloaded"] == (m["peak_moment_lb_in"] > 732.0
                                      or m["peak_force_lb"] > 110.0)
    turned = run_experiment("popeye-peg", overrides=case).metrics
    assert turned["inserted"] and not turned["wedged"]
    # The hand cannot be faster than its commanded speed over the travel.
    travel = turned["final_depth_in"] + 0.05
    assert turned["insertion_time_s"] >= travel / 1.0
    # Two-point contact came where the small-angle geometry puts it for the tilt the peg
    # had then: l2 >= c D / theta0 (the peg straightens in one-point contact first).
    assert turned["first_two_point_depth_in"] >= turned["whitney_two_point_depth_in"]
