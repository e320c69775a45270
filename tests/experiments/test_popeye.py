"""popeye-sizing's JSON: the keys the issue names, each row the sizing of its joint, and the
reach and inertias from the layout."""

from __future__ import annotations

import numpy as np
import pytest

from hydroservo.analysis import arm_stiffness
from hydroservo.arm import JOINTS, POPEYE, arm_weight_lb, reach_extremes
from hydroservo.errors import ParameterError
from hydroservo.experiments import run_experiment
from hydroservo.model.arm_dynamics import hand_jacobian, mass_matrix, pack_arm
from hydroservo.model.arm_servos import DESIGN_POSE, size_arm
from hydroservo.params import NOMINAL

ROW_KEYS = ("joint", "rated_torque_lb_in", "D_in3_per_rad", "rated_load_pressure_psi",
            "rated_flow_in3_s", "KS", "RL", "C", "wH", "zH")


def test_sizing_json_rows_and_metrics():
    m = run_experiment("popeye-sizing").summary()["metrics"]
    assert [r["joint"] for r in m["rows"]] == list(JOINTS)
    for row, ref in zip(m["rows"], size_arm(POPEYE, NOMINAL), strict=True):
        assert all(row[k] == ref.row()[k] for k in ROW_KEYS)
    assert (m["reach_min_in"], m["reach_max_in"]) == reach_extremes(POPEYE)
    assert m["arm_weight_lb"] == arm_weight_lb(POPEYE)
    loaded = mass_matrix(pack_arm(POPEYE, POPEYE.load_kg), DESIGN_POSE)[1, 1]
    assert m["shoulder_inertia_loaded_lb_in_s2"] == loaded


def test_an_arm_setting_overrides_the_description_and_a_bad_one_is_refused():
    m = run_experiment("popeye-sizing", overrides={"bulk_modulus_psi": "1e5"}).metrics
    assert m["rows"][0]["C"] == pytest.approx(2 * size_arm(POPEYE, NOMINAL)[0].C)
    with pytest.raises(ParameterError, match="excursion"):
        run_experiment("popeye-sizing", overrides={"wrist_pitch_max": 150})


def test_stiffness_at_the_wrist_point_is_the_joints_through_the_jacobian():
    a = pack_arm(POPEYE)
    q = np.radians([0.0, 0.0, 90.0, 0.0, 0.0, 0.0])
    k = np.full(6, 1e5)
    # The compliance is Jv (K + K_g)^-1 Jv', K_g the gravity stiffness.
    Jv = hand_jacobian(a, q)[:3]
    Kg = arm_stiffness.gravity_stiffness(a, q)
    expected = Jv @ np.linalg.solve(np.diag(k) + Kg, Jv.T)
    np.testing.assert_allclose(arm_stiffness.hand_compliance(a, q, k), expected)
    # Doubling every joint's stiffness about halves the droop (K_g is small beside K).
    d1 = arm_stiffness.gravity_droop(a, q, k)
    d2 = arm_stiffness.gravity_droop(a, q, 2 * k)
    assert 0.49 < d2 / d1 < 0.51



def test_table_2_1_rows_are_goals_as_statements_and_the_layout_as_inputs():
    # without results every row is "not run"; the goals are statements (qualitative), the
    # figures the layout is built from are inputs read back (docs/report.md)
    from hydroservo.experiments.popeye_task import table_2_1_rows

    rows = table_2_1_rows(None, {})
    # the hand's bandwidth, computed by none of these, is "not modelled" even then
    assert rows and all(r.verdict == ("not modelled" if "bandwidth" in r.quantity else
                                      "not run") for r in rows)
    kind = {r.quantity.removeprefix("Table 2-1: "): r.evidence for r in rows}
    goals = [q for q in kind if q.startswith(("gross-motion", "fine-motion", "stiffness",
                                              "droop"))]
    inputs = ["weight", "shoulder inertia, extended, 10 kg load", "reach, extended",
              "reach, folded"]
    assert len(goals) == 5 and {kind[q] for q in goals} == {"qualitative"}
    assert {kind[q] for q in inputs} == {"input"}
    assert kind["reach, folded within the elbow's 135 deg"] == "qualitative"
