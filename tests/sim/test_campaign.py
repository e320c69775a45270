"""The fault campaign's cases (hydroservo.sim.campaign): the shared run, the protection,
one case as a scenario (built, not run: the runs are tests/experiments/test_fault_campaign)."""

import pytest

from hydroservo.catalog import NOMINAL
from hydroservo.computer import feel
from hydroservo.computer.safety import SafetyConfig
from hydroservo.computer.scaling import physical_fg, rate_per_comrat
from hydroservo.errors import ParameterError
from hydroservo.sim.campaign import SITUATIONS, CampaignSetup, campaign_protection, fault_scenario


def test_each_situation_has_its_fault_time():
    setup = CampaignSetup(contact_fault_s=0.9, free_fault_s=0.05)
    assert [setup.fault_s(s) for s in SITUATIONS] == [0.9, 0.05]
    with pytest.raises(ParameterError, match="situation"):
        setup.fault_s("in the air")


@pytest.mark.parametrize("fields, key", [
    ({"update_hz": 0.0}, "update_hz"), ({"barrier_rad": float("inf")}, "barrier_rad"),
    ({"contact_fault_s": 3.0}, "contact_fault_s"), ({"free_fault_s": -0.1}, "free_fault_s"),
])
def test_a_bad_setup_is_refused_naming_the_field(fields, key):
    with pytest.raises(ParameterError) as got:
        CampaignSetup(**fields)
    assert got.value.key == key


def test_the_following_error_limit_holds_the_force_limit_against_the_leakage():
    p, setup = NOMINAL, CampaignSetup(rate_rad_s=0.05)
    guard = campaign_protection(p, setup)
    base = SafetyConfig()
    # error PG -> valve flow KS PG e balances the leakage at the limit's pressure F R / D
    flow = p.KS * p.PG * guard.following_error_rad
    assert flow == pytest.approx(base.limit_lb * p.R / p.D / p.RL)
    assert guard.overspeed_rad_s == pytest.approx(3 * 0.05)
    assert guard.categories["jump"] == guard.categories["overspeed"] == 0
    assert {k: v for k, v in guard.categories.items() if k not in ("jump", "overspeed")} == \
        {k: v for k, v in base.categories.items() if k not in ("jump", "overspeed")}


@pytest.mark.parametrize("protected", [False, True])
def test_a_case_is_feel2_with_its_loops_in_software_driving_the_valve(protected):
    p, setup = NOMINAL, CampaignSetup()
    s = fault_scenario(p, "A/D stuck", "contact", protected, setup)
    ctrl = s.controller
    assert s.model.inputs[0] == "i_da" and ctrl.da_input == "i_da"
    assert s.t_end == setup.duration_s and s.step_s == 1 / setup.update_hz
    assert s.z0[s.model.index("thB")] == setup.barrier_rad
    assert ctrl.fault.name == "A/D stuck" and ctrl.fault.at_s == setup.contact_fault_s
    assert ctrl.fault_step() == round(setup.contact_fault_s * setup.update_hz)
    assert ctrl.safety.enabled is protected
    # FEEL's force shift realises the set's FG within a factor sqrt 2 (the nearest shift),
    # and its rate word the commanded rate within half a count
    rig = ctrl.interface
    assert 2**-0.5 <= physical_fg(rig) / p.FG <= 2**0.5
    unit = rate_per_comrat(rig)
    assert abs(ctrl.memory[feel.INC] * unit - setup.rate_rad_s) <= unit / 2
