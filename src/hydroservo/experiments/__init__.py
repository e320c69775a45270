"""The experiments of the thesis, run by name.

Each module below declares its experiments as :class:`~.registry.Experiment` objects,
one declaration each (name, settings, run, table layout, figures and captions, rows of the
thesis comparison); importing this package registers them, in the order of
``hydroservo list`` and of the report.

Examples
--------
>>> from hydroservo.experiments import experiments
>>> names = [e.name for e in experiments()]
>>> len(names) == len(set(names)) > 20
True
"""

from __future__ import annotations

from . import (
    digital_rig,
    fault_campaign,
    fine_motion,
    fine_tradeoffs,
    gross_motion,
    gross_strategies,
    identification,
    nonlinear,
    popeye,
    popeye_bandwidth,
    popeye_fine,
    popeye_fine_report,
    popeye_rmrc,
    popeye_task,
    software_loops,
)
from .registry import (
    OVERRIDDEN_PARAMETERS,
    SETTING_KINDS,
    Experiment,
    ExperimentResult,
    Setting,
    captions_for,
    experiments,
    figures_for,
    get,
    parameter_keys,
    register,
    resolve_settings,
    run_experiment,
    scalar_metrics,
    unregister,
)

__all__ = [
    "OVERRIDDEN_PARAMETERS", "SETTING_KINDS", "Experiment", "ExperimentResult", "Setting",
    "experiments", "get", "parameter_keys", "register", "resolve_settings", "run_experiment",
    "scalar_metrics", "unregister", "figures_for", "captions_for",
]

# The order of registration is the order of `hydroservo list` and of the report.
for _module in (gross_motion, gross_strategies, fine_motion, fine_tradeoffs, digital_rig,
                nonlinear, fault_campaign, software_loops, identification, popeye,
                popeye_task, popeye_bandwidth, popeye_rmrc, popeye_fine,
                popeye_fine_report):
    for _experiment in _module.EXPERIMENTS:
        register(_experiment)
del _module, _experiment
