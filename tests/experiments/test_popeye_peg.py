"""popeye-peg: bad input refused; the insertion's physics and Whitney's verdicts."""

from __future__ import annotations

import numpy as np
import pytest

from hydroservo.errors import DesignError, ParameterError, SettingError
from hydroservo.experiments import run_experiment

pytest.importorskip("mujoco")


def test_a_peg_larger_than_its_hole_and_negative_friction_are_refused():
    with pytest.raises(SettingError, match="setting .peg_diameter_in.*smaller than the hole"):
        run_experiment("popeye-peg", overrides={"peg_diameter_in": "1.01"})
    with pytest.raises(SettingError, match="setting .chamfer_in"):
        run_experiment("popeye-peg", overrides={"chamfer_in": "2.0"})
    with pytest.raises(SettingError, match="friction"):
        run_experiment("popeye-peg", overrides={"friction": "-0.1"})
    with pytest.raises(ParameterError, match="sensor_force_full_scale_lb"):
        run_experiment("popeye-peg", overrides={"sensor_force_full_scale_lb": "0"})
    # The rule keeps 10 dB (a factor 3.16) below each direction's limit: 4x crosses it.
    with pytest.raises(DesignError, match="elbow_90.*unstable"):
        run_experiment("popeye-peg", overrides={"gain_scale": "4"})


def test_whitneys_wedging_boundary_separates_wedged_from_inserted_at_one_tilt():
    # The same start tilt either side of Whitney's wedging condition theta = c/mu
    # (c = 0.00398, theta = 0.015: mu = 0.27 on the boundary). With Coulomb friction at the
    # contacts (tests/sim/test_peg_contact.py) the outcome must follow friction.
    # On the lag stand-in and its static-rule gains: the engine's arm takes the sampled
    # rule's (a lateral gain 2.3 times lower, an angular one 1.8 times higher), under
    # which this case goes in at mu 0.6 (docs/popeye-fine-motion.md: the outcome changes
    # are the gains', 98 of 100 agree at the same gains).
    case = {"angle_error_rad": "0.015", "lateral_error_in": "0.0", "duration_s": "3.0",
            "servos": "lag"}
    high = run_experiment("popeye-peg", overrides={**case, "friction": "0.6"}).metrics
    assert high["whitney_wedging_predicted"]
    assert high["wedged"] and not high["inserted"]
    # Wedged where two-point contact began: the rigid geometry's depth below the chamfer,
    # (D - d cos theta) / sin theta, within the soft contacts' give (the contacts
    # penetrate micrometres; over the tilt's lever that is hundredths of an inch).
    theta, d, D = 0.015, 1.0, 1.004
    l2 = (D - d * np.cos(theta)) / np.sin(theta)
    assert abs(high["first_two_point_depth_in"] - (0.05 + l2)) < 0.02
    assert high["final_depth_in"] - high["first_two_point_depth_in"] < 0.02
    assert (high["final_depth_in"] - 0.05) / d < 0.6  # Whitney's l/d < mu
    # Low friction: neither Whitney's wedging nor the damper's stall in two-point contact.
    low = run_experiment("popeye-peg", overrides={**case, "friction": "0.05"}).metrics
    assert not low["whitney_wedging_predicted"] and not low["damper_stall_predicted"]
    assert low["inserted"] and not low["wedged"]
    # The hand cannot be faster than its commanded speed over the travel.
    assert low["insertion_time_s"] >= (low["final_depth_in"] + 0.05) / 1.0


def test_without_friction_two_point_contact_lasts_as_long_as_turning_the_damper_takes():
    # Frictionless, the damper still slows the peg in two-point contact: turning its hand
    # at theta v'/l takes a moment, and the push pays for that power (analysis.whitney's
    # damper_two_point_speed_ratio). Integrated over the depth, dt = dl / v'(l) with
    # theta = c D / l, the quasi-static time must be the simulated one.
    m = run_experiment("popeye-peg", overrides={
        "angle_error_rad": "0.03", "lateral_error_in": "0.0", "friction": "0.0"}).metrics
    assert m["inserted"]
    c, D, lc, v, chamfer = m["clearance_ratio"], 1.004, 4.0, 1.0, 0.05
    g_eff = 1 / (1 / m["gain_angular_rad_s_per_lb_in"] + lc ** 2 / m["gain_lateral_in_s_per_lb"])
    k = (c * D) ** 2 * m["gain_axial_in_s_per_lb"] / g_eff
    l0 = m["first_two_point_depth_in"] - chamfer
    l1 = m["final_depth_in"] - chamfer
    quasi_static = ((l1 - l0) + k / 3 * (l0 ** -3 - l1 ** -3)) / v
    assert m["two_point_time_s"] == pytest.approx(quasi_static, rel=0.1)


def test_on_the_engines_arm_a_wedging_case_wedges_where_whitney_puts_two_point_contact():
    # The default hand (the engine's six-joint arm, its sampled-rule gains): a start tilt
    # above c/mu (theta 0.03 > 0.00398 / 0.6) wedges, Whitney predicting it, at the rigid
    # geometry's two-point depth below the chamfer, (D - d cos theta) / sin theta, within
    # the soft contacts' give.
    m = run_experiment("popeye-peg", overrides={"angle_error_rad": "0.03",
                                                "friction": "0.6"}).metrics
    assert m["servos"] == "arm" and m["whitney_wedging_predicted"]
    assert m["wedged"] and not m["inserted"]
    theta, d, D = 0.03, 1.0, 1.004
    l2 = (D - d * np.cos(theta)) / np.sin(theta)
    assert abs(m["first_two_point_depth_in"] - (0.05 + l2)) < 0.02
    assert (m["final_depth_in"] - 0.05) / d < 0.6  # Whitney's l/d < mu
