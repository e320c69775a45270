"""FEEL2's FMU (its loops in software driving the valve, the fault campaign's FEEL2, no
safety layer and no fault): a collision equals the engine's, the valve D/A bit for bit at
every update and every D/A word at the end; FG1 in software switched on by its MODE bit;
the fault campaign's faults, with and without the safety layer."""

import dataclasses
import shutil

import numpy as np
import pytest

from hydroservo.computer import feel, feel2, safety
from hydroservo.fmu.export import export_fmu
from hydroservo.sim.campaign import CampaignSetup, fault_scenario
from hydroservo.sim.faults import FAULTS, X_SIZE
from hydroservo.sim.simulate import Scenario, simulate

from .runs import engine_traces, largest_differences

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

# The module compiles one FMU (seconds): the slow tier.
pytestmark = [pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler"),
              pytest.mark.slow]

#: The campaign's run, shortened; its update rate (the all-software loops' PDP-9 limit).
SETUP = CampaignSetup(duration_s=0.5, contact_fault_s=0.4)
DA_WORDS = {"da0_word": feel.IO_DA0, "da2_word": feel.IO_DA2, "da3_word": feel.IO_DA3,
            "da4_word": feel.IO_DA4, "da5_word": feel2.IO_DA5, "relay_word": feel.IO_RELAY}


@pytest.fixture(scope="module")
def campaign(tmp_path_factory, worn):
    p = worn.with_overrides({"update_hz": SETUP.update_hz}, source="test")
    scenario = fault_scenario(p, "none", "contact", False, SETUP)
    done = export_fmu(tmp_path_factory.mktemp("fmu") / "feel2.fmu", p, "feel2")
    return done, scenario


def _compare(done, scenario, sim, mode=None):
    comrat = int(feel.to_signed(int(scenario.controller.memory[feel.INC])))
    start = {"rate_command": comrat, "barrier_position": SETUP.barrier_rad}
    if mode is not None:
        start["FEEL2_MODE"] = mode
    got = fmpy.simulate_fmu(str(done.path), stop_time=SETUP.duration_s,
                            output_interval=scenario.step_s, start_values=start,
                            output=["angle", "rate", "load_pressure", "force", "valve_current",
                                    "valve_command", "mode", *DA_WORDS])
    assert sim.in_contact().any()
    want = engine_traces(sim, controller=False)
    want["valve_command"] = sim.state("i_da")
    worst = largest_differences(got, want)
    assert max(worst.values()) <= 1e-9, worst
    assert np.array_equal(got["mode"], want["mode"])
    per_count = scenario.controller.successor.valve_mA_per_count
    counts = ((got["da5_word"] & 0o7777) >> 2) - 511
    assert np.array_equal(counts * per_count, want["valve_command"])  # every update
    for name, slot in DA_WORDS.items():  # the engine keeps its last I/O words
        assert got[name][-1] == sim.io[slot], name


def test_fmpy_finds_no_problem(campaign):
    assert validate_fmu(str(campaign[0].path)) == []


def test_feel2_with_its_loops_in_software_is_the_engine_s(campaign):
    done, scenario = campaign
    _compare(done, scenario, simulate(scenario))


def test_fg1_in_software_switched_on_is_the_engine_s(campaign):
    done, scenario = campaign
    ctrl = scenario.controller
    on = dataclasses.replace(ctrl, successor=dataclasses.replace(ctrl.successor,
                                                                 fg1_software=True))
    sim = simulate(Scenario(scenario.model, scenario.t_end, None, scenario.z0, [], on))
    _compare(done, scenario, sim, mode=feel2.SW_LOOPS | feel2.SW_FG1)


#: The campaign's faults the FMU models (the noise burst's draws are numpy's).
MODELLED = [f for f in FAULTS if f not in ("none", "noise burst")]


@pytest.mark.parametrize(("situation", "protected"), [("contact", True), ("contact", False),
                                                      ("free motion", True)],
                         ids=["contact-protected", "contact-unprotected", "free-protected"])
def test_the_fault_campaign_is_the_engine_s(campaign, worn, situation, protected):
    done, _ = campaign
    p = worn.with_overrides({"update_hz": SETUP.update_hz}, source="test")
    setup = CampaignSetup(duration_s=0.8, contact_fault_s=0.5)
    tripped = 0
    for fault in MODELLED:
        scenario = fault_scenario(p, fault, situation, protected, setup)
        sim = simulate(scenario)
        ctrl = scenario.controller
        start = {"rate_command": int(feel.to_signed(int(ctrl.memory[feel.INC]))),
                 "barrier_position": setup.barrier_rad, "fault": FAULTS.index(fault),
                 "fault_update": ctrl.fault_step(), "fault_every": ctrl.fault.every,
                 "SAFETY_ENABLED": int(protected)}
        got = fmpy.simulate_fmu(str(done.path), stop_time=setup.duration_s,
                                output_interval=scenario.step_s, start_values=start,
                                output=["angle", "rate", "load_pressure", "force",
                                        "valve_current", "valve_command", "mode", "da5_word"])
        want = engine_traces(sim, controller=False)
        want["valve_command"] = sim.state("i_da")
        worst = largest_differences(got, want)
        assert max(worst.values()) <= 1e-9, (fault, worst)
        assert np.array_equal(got["mode"], want["mode"]), fault
        # the engine's packed memory ends with the safety state and its scratch words
        state = sim.memory[-(safety.STATE_SIZE + X_SIZE):-X_SIZE]
        tripped += int(state[safety.S_FAULT] != 0)
    if protected:
        assert tripped  # the layer acted in some of them: the comparison covers its stops
