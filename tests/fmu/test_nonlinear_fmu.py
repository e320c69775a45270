"""The nonlinear plant's FMU (RK4 by the engine's step rule, the chambers, friction and
stops in C): a collision with FEEL in the loop equals the engine's, the chambers' pressures
as the engine records them (floored at the vapour pressure)."""

import shutil

import numpy as np
import pytest

from hydroservo.fmu.export import export_fmu
from hydroservo.sim import scenarios
from hydroservo.sim.simulate import simulate

from .runs import engine_traces, largest_differences

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

# Each module compiles one FMU (seconds): the slow tier.
pytestmark = [pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler"),
              pytest.mark.slow]

COMRAT, BARRIER, DURATION = 37, 0.01, 0.5


@pytest.fixture(scope="module")
def nonlinear(tmp_path_factory, worn):
    done = export_fmu(tmp_path_factory.mktemp("fmu") / "nonlinear.fmu", worn, "feel",
                      "nonlinear")
    scenario = scenarios.rig(worn, COMRAT, DURATION, barrier_rad=BARRIER, plant="nonlinear")
    return done, scenario, simulate(scenario)


def test_fmpy_finds_no_problem(nonlinear):
    assert validate_fmu(str(nonlinear[0].path)) == []


def test_a_collision_on_the_nonlinear_plant_is_the_engine_s(nonlinear):
    done, scenario, sim = nonlinear
    got = fmpy.simulate_fmu(str(done.path), stop_time=DURATION,
                            output_interval=scenario.step_s,
                            start_values={"rate_command": COMRAT, "barrier_position": BARRIER},
                            output=["angle", "rate", "load_pressure", "force", "valve_current",
                                    "position_command", "chamber_pressure_1",
                                    "chamber_pressure_2", "mode", "in_contact"])
    assert sim.in_contact().any()
    want = engine_traces(sim, controller=True)
    want["chamber_pressure_1"] = sim.output("P1")
    want["chamber_pressure_2"] = sim.output("P2")
    # The issue asks for the tolerance the engine meets against solve_ivp (docs/nonlinear.md,
    # some 1e-6); the port is the engine's arithmetic, so the linear plant's 1e-9 holds too.
    worst = largest_differences(got, want)
    assert max(worst.values()) <= 1e-9, worst
    assert np.array_equal(got["mode"], want["mode"])
