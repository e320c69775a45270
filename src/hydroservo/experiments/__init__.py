"""The experiments of the thesis, run by name.

Importing this package imports the registry API (:mod:`.registry`) and the modules that
declare the experiments; each registers its experiments at import, in the order of
``hydroservo list`` and of the report.

Examples
--------
>>> from hydroservo.experiments import experiments, run_experiment
>>> [e.name for e in experiments()][:2]
['gross-design', 'gross-step']
"""

from __future__ import annotations

# The order of registration is the order of `hydroservo list` and of the report.
# isort: off
from . import gross_motion, gross_strategies  # noqa: F401
from . import fine_motion, fine_tradeoffs  # noqa: F401
from . import digital_rig  # noqa: F401
from . import nonlinear  # noqa: F401
from . import fault_campaign, software_loops  # noqa: F401
from . import identification  # noqa: F401
# isort: on
from .registry import (
    OVERRIDDEN_PARAMETERS,
    SETTING_KINDS,
    Experiment,
    ExperimentResult,
    Setting,
    experiments,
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
    "scalar_metrics", "unregister",
]
