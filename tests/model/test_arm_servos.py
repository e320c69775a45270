"""Each joint's servo follows the sizing rules from the table (identities), and the
nonlinear plant built from it has the linear servo's null behaviour."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydroservo.arm import ACTUATOR_GROUP, EXCURSION_DEG, JOINTS, POPEYE
from hydroservo.errors import ParameterError
from hydroservo.model.arm_dynamics import mass_matrix, pack_arm
from hydroservo.model.arm_servos import DESIGN_POSE, size_arm, sizing_checks
from hydroservo.model.physics import physics_coefficients
from hydroservo.params import NOMINAL


@pytest.mark.parametrize("reading", ["rated-flow", "no-load-flow"])
def test_each_joint_follows_the_sizing_rules(reading):
    arm = POPEYE.replace(leakage_reading=reading)
    rows = size_arm(arm, NOMINAL)
    M = mass_matrix(pack_arm(arm), DESIGN_POSE)
    opening = math.sqrt(arm.supply_psi / arm.valve_drop_psi)
    for k, (joint, r) in enumerate(zip(JOINTS, rows, strict=True)):
        g = ACTUATOR_GROUP[joint]
        T, D = getattr(arm, f"{g}_torque_lb_in"), getattr(arm, f"{g}_D")
        assert r.rated_load_pressure_psi == pytest.approx(T / D)
        assert r.rated_flow_in3_s == pytest.approx(D * arm.rated_speed_rad_s)
        assert r.KS == pytest.approx(r.rated_flow_in3_s * opening / arm.valve_rated_current_mA)
        full = r.rated_flow_in3_s * (opening if reading == "no-load-flow" else 1.0)
        assert r.RL == pytest.approx(T / D / (arm.leakage_fraction * full))
        # The other reading's leakage is sqrt(Ps/drop) larger or smaller.
        ratio = r.RL / r.RL_other_reading
        assert ratio == pytest.approx(opening if reading == "rated-flow" else 1 / opening)
        V0 = D * math.radians(EXCURSION_DEG[joint]) / 2 + getattr(arm, f"{g}_line_in3")
        assert r.C == pytest.approx(V0 / arm.bulk_modulus_psi)
        assert r.I == M[k, k]
        assert r.wH == pytest.approx(math.sqrt(2 * D**2 / (r.I * r.C)))
        assert r.zH == pytest.approx(1 / (r.RL * r.C * r.wH))
        # The nonlinear plant of the same set: the orifice gives KS at null, V0/C = beta.
        c = physics_coefficients(r.params.replace(plant="nonlinear"))
        assert c.k * math.sqrt(arm.supply_psi / 2) == pytest.approx(r.KS)
        assert c.V0 == pytest.approx(V0) and c.leakage_resistance == pytest.approx(r.RL)
    assert all(c["ok"] for c in sizing_checks(arm, rows))


def test_a_torque_the_supply_cannot_hold_is_refused():
    arm = POPEYE.replace(wrist_torque_lb_in=0.38 * 2400)
    with pytest.raises(ParameterError, match="exceeds the supply"):
        size_arm(arm, NOMINAL)


def test_a_servo_outside_the_rigs_ranges_names_the_joint():
    with pytest.raises(ParameterError, match="wrist roll's sized servo"):
        size_arm(POPEYE.replace(wrist_lb=0.002, wrist_gyration_in=0.002), NOMINAL)


def test_loaded_shoulder_inertia_adds_the_point_load():
    a0, a1 = pack_arm(POPEYE), pack_arm(POPEYE, POPEYE.load_kg)
    reach = POPEYE.upper_arm_in + POPEYE.forearm_in
    added = POPEYE.load_kg * 2.20462 / 386.089 * reach**2
    assert np.isclose(mass_matrix(a1, DESIGN_POSE)[1, 1] - mass_matrix(a0, DESIGN_POSE)[1, 1],
                      added)


def test_static_stiffness_is_the_position_loop_against_the_leakage():
    from hydroservo.analysis.arm_stiffness import joint_static_stiffness

    for r in size_arm(POPEYE, NOMINAL):
        p = r.params
        assert joint_static_stiffness(p) == pytest.approx(p.D * p.RL * p.KS * p.PG, rel=1e-9)
