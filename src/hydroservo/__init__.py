"""hydroservo: model, design, simulate and run a force-feedback electrohydraulic servo.

The one-joint bench rig of Jilani (MIT, 1974) for the Draper Laboratory POPEYE arm. The
user API, one import away (``import hydroservo as hs``):

Parameter sets
    load_parameters -- a built-in set ("nominal", "worn", "worn-as-read") or a TOML file.
    ParameterSet -- the servo's constants (plant, gains, computer), validated, with units.
    RigInterface -- the computer as the servo sees it: A/D, D/A, shifts, update rate.

Model (python-control named blocks)
    servo_loop -- the analog servo (rate and position loops closed), free or in contact.
    fine_loop -- the servo plus the continuous model of the computer (9 states).
    rate_loop_open, position_loop_open -- open loops of the TG and PG root loci.
    fg1_loop_open, fg_loop_open -- open loops of the FG1 and FG root loci.

Design (gains by stated rules)
    gross_design -- TG by the breakaway rule, PG by the dominant damping.
    rate_gain, position_gain -- the two gross-motion rules alone.
    direct_force_gain, computer_force_gain -- FG1 and FG by a gain margin.
    worn_seal -- the worn-seal set made consistent (smallest stable zH).

Simulation (one engine)
    build_model -- the hybrid servo model (modes, guards) the engine advances.
    simulate -- one case: exact transitions, located guard crossings, FEEL in the loop.
    simulate_batch -- many cases through the same compiled loop, in parallel.
    simulate_reference -- the same case by scipy's solve_ivp (the independent check).
    Scenario, Simulation -- what to simulate, and what a simulation returns.
    FeelController -- the digital computer in the loop (FEEL behind the interface).
    scenarios -- builders of the thesis's runs: step, approach, rig, computer_failure.

Analysis
    step_metrics -- rise, overshoot, settling of a step response.
    frequency_metrics, frequency_response, position_response -- bandwidth, -90 deg, roll-off.
    root_locus_data, closed_loop_poles -- root loci sorted into branches.
    breakaway_gain, gain_for_damping, max_stable_gain -- root-locus gain rules.
    damping_ratio, natural_frequency, pole_table, contact_poles -- poles in words.
    static_contact_stiffness -- the servo's DC contact stiffness F/thc.
    detect_limit_cycle, rule_predicts_limit_cycle -- limit cycles from quantisation.

Experiments, figures
    run_experiment -- run a named experiment of the thesis with --set style overrides.
    figures_for -- the figures of an experiment's result.
    (``hydroservo.experiments.experiments()`` lists them.)
"""

from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path

from .version import __version__ as __version__


def numba_cache_dir() -> Path:
    """Where the compiled engine is cached: ``NUMBA_CACHE_DIR``, else the user's cache folder.

    numba's default writes beside the sources, which a site-packages install may not allow;
    a per-version folder in the user's cache works for any install and is dropped with it.
    """
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given:
        return Path(given)
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "hydroservo" / f"numba-{__version__}"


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
    "servo_loop": "model.loops", "fine_loop": "model.loops",
    "rate_loop_open": "model.loops", "position_loop_open": "model.loops",
    "fg1_loop_open": "model.loops", "fg_loop_open": "model.loops",
    "gross_design": "design.rules", "rate_gain": "design.rules",
    "position_gain": "design.rules", "direct_force_gain": "design.rules",
    "computer_force_gain": "design.rules", "worn_seal": "design.rules",
    "build_model": "sim.hybrid", "simulate": "sim.simulate", "Scenario": "sim.simulate",
    "Simulation": "sim.simulate", "simulate_batch": "sim.batch",
    "simulate_reference": "sim.reference",
    "step_metrics": "analysis.response", "frequency_metrics": "analysis.response",
    "frequency_response": "analysis.response", "position_response": "analysis.response",
    "root_locus_data": "analysis.rootlocus", "closed_loop_poles": "analysis.rootlocus",
    "breakaway_gain": "analysis.rootlocus", "gain_for_damping": "analysis.rootlocus",
    "max_stable_gain": "analysis.rootlocus", "damping_ratio": "analysis.poles",
    "natural_frequency": "analysis.poles", "pole_table": "analysis.poles",
    "contact_poles": "analysis.poles", "static_contact_stiffness": "analysis.statics",
    "detect_limit_cycle": "analysis.limitcycle",
    "rule_predicts_limit_cycle": "analysis.limitcycle",
    "run_experiment": "experiments", "figures_for": "plots.figures",
}
_MODULES = {"scenarios": "sim.scenarios"}

__all__ = sorted([*_HOMES, *_MODULES, "__version__", "numba_cache_dir"])


def __getattr__(name: str):
    if name in _MODULES:
        return importlib.import_module(f"{__name__}.{_MODULES[name]}")
    if name in _HOMES:
        return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return __all__
