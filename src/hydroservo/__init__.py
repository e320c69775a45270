"""hydroservo: model, design, simulate and run a force-feedback electrohydraulic servo.

The one-joint bench rig of Jilani (MIT, 1974) for the Draper Laboratory POPEYE arm. The
user API, one import away (``import hydroservo as hs``):

Parameter sets
    load_parameters -- a built-in set ("nominal", "worn", "worn-calibrated"...) or a TOML file.
    parameters_toml -- a set as a TOML file that load_parameters reads back.
    ParameterSet -- the servo's constants (plant, gains, computer), validated, with units.
    RigInterface -- the computer as the servo sees it: A/D, D/A, shifts, update rate.

Model (python-control named blocks)
    servo_loop -- the analog servo (rate and position loops closed), free or in contact.
    fine_loop -- the servo plus the continuous model of the computer (9 states).
    valve_loop -- the plant with no analog loops: the valve current is an input.
    rate_loop_open -- the open rate loop of the TG root locus.
    position_loop_open -- the open position loop of the PG root locus.
    fg1_loop_open -- the open direct-force loop of the FG1 root locus.
    fg_loop_open -- the open computer force loop of the FG root locus.
    loop_matrices -- a loop's matrices and signal names, from the on-disk cache when it has them.

Design (gains by stated rules)
    gross_design -- TG by the breakaway rule, PG by the dominant damping.
    rate_gain -- TG alone: the hydraulic poles meet on the real axis.
    position_gain -- PG alone: the dominant pair has the target damping.
    direct_force_gain -- FG1 by a gain margin on the contact loop.
    computer_force_gain -- FG by a gain margin on the 9-state loop.
    worn_seal -- the worn-seal set made consistent (smallest stable zH).
    retune -- TG, PG and FG of a set re-set by the rules (FG also by the 2-LSB rule).

Simulation (one engine)
    build_model -- the hybrid servo model (modes, guards) the engine advances.
    simulate -- one case: exact transitions, located guard crossings, FEEL in the loop.
    simulate_batch -- many cases through the same compiled loop, in parallel.
    simulate_reference -- the same case by scipy's solve_ivp (the independent check).
    Scenario -- what to simulate: model, start, inputs, controller, duration.
    Simulation -- what a simulation returns: time, states, modes, outputs.
    FeelController -- the digital computer in the loop (FEEL behind the interface).
    Feel2Controller -- FEEL2 in the loop, with the safety layer and an injected fault.
    Fault -- a fault injected at a stated time (stall, A/D, D/A, valve, supply, barrier).
    fault_scenario -- one case of the fault campaign (all loops in software).
    feel_memory -- FEEL's memory for a held commanded rate (COMRAT word).
    scenarios -- builders of the thesis's runs: step, approach, rig, computer_failure.

The nonlinear servo (orifices, chambers, friction, stops: build_model(..., plant="nonlinear"))
    physics_coefficients -- the nonlinear plant's coefficients derived from KS, C, RL.
    equivalent_linear -- the linear set with the nonlinear plant's null behaviour.
    stall_pressure -- load pressure with the valve open and the arm held, Ps - Pr.
    no_load_speed -- arm speed at a held spool opening, KS i / D.
    loaded_speed -- steady speed against a load pressure (the square-root law).
    linearize_physics -- the nonlinear plant linearized at null (python-control).
    measured_position_response -- th/thc measured with a sine command through the engine.

Analysis
    step_metrics -- rise, overshoot, settling of a step response.
    frequency_metrics -- bandwidth, -90 deg and roll-off of a frequency response.
    position_response -- th/thc of a servo loop at given frequencies, with its metrics.
    root_locus_data -- closed-loop poles over a grid of gains, sorted into branches.
    closed_loop_poles -- the closed-loop poles at one gain.
    breakaway_gain -- the gain where two branches meet on the real axis.
    gain_for_damping -- the gain that gives the dominant poles a damping ratio.
    max_stable_gain -- the largest gain before a pole crosses the imaginary axis.
    damping_ratio -- the damping ratio of a pole.
    natural_frequency -- the natural frequency of a pole, rad/s.
    pole_table -- poles with their natural frequency, damping and time constant.
    contact_poles -- the 9-state loop's poles with the sensor on a rigid barrier.
    static_contact_stiffness -- the servo's DC contact stiffness F/thc.
    detect_limit_cycle -- is a force trace a sustained oscillation after contact?
    amplitude_response -- describing functions of th/thc against command amplitude.
    rule_predicts_limit_cycle -- the thesis's 2-LSB rule.
    limit_cycle_verdict -- can a setting limit-cycle? some barrier placement hunts.
    limit_cycle_verdicts -- the same rule for many cases at once, from their counts.
    calibrate -- fit a parameter to yes/no limit-cycle runs by maximum likelihood.
    calibrate_grid -- the same over a grid of several unknowns (friction shares too).
    compare_nested -- likelihood-ratio test (and AIC) of a restricted model in a fuller one.
    contact_margin -- a set's contact damping and margin, flagged near instability.
    read_observations -- the rig's runs (settings, limit cycle seen) from CSV or TOML.
    calibration_table -- the calibration runs A-E of the thesis as observations.
    run_fault_campaign -- every fault, with and without protection, as one batch; verdicts.
    software_loop_closed -- the all-software servo as a sampled-data system th/thc.

Identification
    identify -- fit free parameters to a measured record by least squares through the engine.
    read_record -- a CSV/Parquet trace as a record: inputs and outputs in internal units.
    record_from_columns -- a record from columns (t_s first, units in the names).
    Identification -- what identify returns: estimates, 95 % intervals, fit, the new set.

Experiments, figures
    run_experiment -- run a named experiment of the thesis with --set style overrides.
    figures_for -- the figures of an experiment's result.

Set-up
    numba_cache_dir -- where the compiled engine is cached (``hydroservo warmup`` fills it).
    model_cache_dir -- where the loops' matrices are cached (HYDROSERVO_MODEL_CACHE; None: off).

``hydroservo.experiments.experiments()`` lists the experiments.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import sys
from pathlib import Path

from .caches import user_cache_dir
from .version import __version__ as __version__


def numba_cache_dir() -> Path:
    """Where the compiled engine is cached: ``NUMBA_CACHE_DIR``, else the user's cache folder.

    numba's default writes beside the sources, which a site-packages install may not allow;
    a folder in the user's cache works for any install. The folder is named by the version
    and a digest of the compiled layers' sources: numba checks only the timestamp of a
    function's own file, so a cached engine would keep the code of a changed module it calls
    (FEEL, the plant's right-hand side) -- with the digest, any change compiles afresh.
    """
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given:
        return Path(given)
    return user_cache_dir() / f"numba-{__version__}-{_compiled_sources_digest()}"


def _compiled_sources_digest() -> str:
    """A short digest of the sources of the layers that hold numba code (about 1 ms)."""
    digest = hashlib.blake2b(digest_size=6)
    root = Path(__file__).parent
    for layer in ("computer", "model", "sim", "analysis"):
        for path in sorted((root / layer).glob("*.py")):
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


# Before any module compiles (every submodule import runs this file first). numba reads the
# variable when it is imported; if the caller imported it already, its config is set too.
os.environ["NUMBA_CACHE_DIR"] = str(numba_cache_dir())
if "numba" in sys.modules:
    sys.modules["numba"].config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]

#: Public name -> the module that defines it (imported on first use: ``import hydroservo``
#: stays quick, and the command line starts without the numerics).
_HOMES = {
    "load_parameters": "catalog", "ParameterSet": "params",
    "RigInterface": "computer.interface", "FeelController": "computer.interface",
    "servo_loop": "model.loops", "fine_loop": "model.loops", "valve_loop": "model.loops",
    "Feel2Controller": "sim.faults", "Fault": "sim.faults", "fault_scenario": "sim.campaign",
    "rate_loop_open": "model.loops", "position_loop_open": "model.loops",
    "fg1_loop_open": "model.loops", "fg_loop_open": "model.loops",
    "loop_matrices": "model.loops", "model_cache_dir": "caches",
    "gross_design": "design.rules", "rate_gain": "design.rules",
    "position_gain": "design.rules", "direct_force_gain": "design.rules",
    "computer_force_gain": "design.rules", "worn_seal": "design.rules",
    "build_model": "sim.hybrid", "simulate": "sim.simulate", "Scenario": "sim.simulate",
    "Simulation": "sim.simulate", "simulate_batch": "sim.batch",
    "simulate_reference": "sim.reference",
    "physics_coefficients": "model.physics", "equivalent_linear": "model.physics",
    "stall_pressure": "model.physics", "no_load_speed": "model.physics",
    "loaded_speed": "model.physics", "linearize_physics": "sim.linearize",
    "measured_position_response": "analysis.measured",
    "step_metrics": "analysis.response", "frequency_metrics": "analysis.response",
    "amplitude_response": "analysis.nonlinear",
    "position_response": "analysis.response", "feel_memory": "computer.scaling",
    "root_locus_data": "analysis.rootlocus", "closed_loop_poles": "analysis.rootlocus",
    "breakaway_gain": "analysis.rootlocus", "gain_for_damping": "analysis.rootlocus",
    "max_stable_gain": "analysis.rootlocus", "damping_ratio": "analysis.poles",
    "natural_frequency": "analysis.poles", "pole_table": "analysis.poles",
    "contact_poles": "analysis.poles", "static_contact_stiffness": "analysis.statics",
    "detect_limit_cycle": "analysis.limitcycle",
    "rule_predicts_limit_cycle": "analysis.limitcycle",
    "limit_cycle_verdict": "analysis.limitcycle",
    "limit_cycle_verdicts": "analysis.limitcycle",
    "calibrate": "analysis.calibration", "read_observations": "analysis.calibration",
    "calibrate_grid": "analysis.calibration", "compare_nested": "analysis.calibration",
    "contact_margin": "design.rules",
    "calibration_table": "analysis.calibration", "retune": "design.retune",
    "parameters_toml": "catalog",
    "run_fault_campaign": "analysis.faults", "software_loop_closed": "analysis.sampled",
    "run_experiment": "experiments", "figures_for": "experiments",
    "identify": "analysis.identify", "read_record": "analysis.records",
    "record_from_columns": "analysis.records", "Identification": "analysis.identify",
}
_MODULES = {"scenarios": "sim.scenarios"}

__all__ = sorted([*_HOMES, *_MODULES, "__version__", "numba_cache_dir"])


def __getattr__(name: str):
    if name in _MODULES:
        value = importlib.import_module(f"{__name__}.{_MODULES[name]}")
    elif name in _HOMES:
        value = getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # once resolved, an ordinary attribute (pdoc, IDEs see it)
    return value


def __dir__():
    return __all__
