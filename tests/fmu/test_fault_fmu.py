"""A fault in the FMU: the barrier breaks away under FEEL's push (FAULTS' "barrier breaks
away", the engine's BROKEN mode) equals the engine's, D/A words bit for bit."""

import shutil

import numpy as np
import pytest

from hydroservo.computer.interface import FeelController
from hydroservo.computer.scaling import feel_memory
from hydroservo.fmu.export import export_fmu
from hydroservo.sim import scenarios
from hydroservo.sim.hybrid import BROKEN, build_model
from hydroservo.sim.simulate import Scenario, simulate

from .runs import DA_OUTPUTS, engine_traces, largest_differences, replayed_da_words

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

# Each module compiles one FMU (seconds): the slow tier.
pytestmark = [pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler"),
              pytest.mark.slow]

COMRAT, BARRIER, DURATION = 37, 0.01, 0.5


@pytest.fixture(scope="module")
def breakaway(tmp_path_factory, worn):
    # The barrier gives way at half the contact force it would have held.
    held = simulate(scenarios.rig(worn, COMRAT, DURATION, barrier_rad=BARRIER))
    limit = 0.5 * float(held.output("F").max())
    done = export_fmu(tmp_path_factory.mktemp("fmu") / "breakaway.fmu", worn, "feel",
                      breakaway_lb=limit)
    rig = scenarios.rig(worn, COMRAT, DURATION, barrier_rad=BARRIER)
    model = build_model(scenarios.servo_params(worn), breakaway_lb=limit)
    iface = rig.controller.interface
    scenario = Scenario(model, DURATION, None, model.initial_z(inputs={"thB": BARRIER}),
                        controller=FeelController(iface, feel_memory(COMRAT)))
    return done, simulate(scenario), iface


def test_fmpy_finds_no_problem(breakaway):
    assert validate_fmu(str(breakaway[0].path)) == []


def test_the_barrier_breaking_away_is_the_engine_s(breakaway):
    done, sim, iface = breakaway
    got = fmpy.simulate_fmu(str(done.path), stop_time=DURATION, output_interval=iface.period_s,
                            start_values={"rate_command": COMRAT, "barrier_position": BARRIER},
                            output=["angle", "rate", "load_pressure", "force",
                                    "valve_current", "position_command", "mode",
                                    *DA_OUTPUTS])
    broken = [k for k, m in enumerate(sim.model.modes) if m.contact == BROKEN]
    assert np.isin(sim.mode, broken).any()  # the fault happened
    assert np.array_equal(got["mode"], sim.mode)
    worst = largest_differences(got, engine_traces(sim, controller=True))
    assert max(worst.values()) <= 1e-9, worst
    words = replayed_da_words(sim, iface, feel_memory(COMRAT))
    for name, slot in DA_OUTPUTS.items():
        assert np.array_equal(got[name], words[:, slot]), name

